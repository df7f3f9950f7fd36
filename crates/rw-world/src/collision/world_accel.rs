//! A world-wide acceleration structure for `RpCollisionWorldForAllIntersections` and the
//! first hit along a line on a prepared [`super::CollisionWorld`] (not streamed; RenderWare
//! has no equivalent).
//!
//! One binned-SAH BVH over the triangles of **every** sector with a valid collision tree,
//! so that a query walks one hierarchy instead of one per sector on its path. Per slot it
//! keeps the line test's `[v0, v1 − v0, v2 − v0]` (the same values the per-sector
//! [`Accel`] holds), the vertices with the sphere test's unit normal
//! ([`sphere_triangle_unit_normal`]), and the owner: sector and slot in that sector's
//! [`Accel`]. The structure only *finds* triangles; `query.rs` puts them in RenderWare's
//! callback order (sector order of the world walk, then the sector's [`Accel`] order key)
//! and keeps the per-sector path wherever that order cannot be settled cheaply (ties at the
//! nearest distance of a first-hit query).

use rw_core::types::{BBox, V3d};

use super::accel::{build_bvh, overlap, Accel, Item, Ray, WNode};
use crate::intersection::{line_triangle_edges, sphere_triangle_unit_normal};

/// The world-wide structure (see the module documentation).
#[derive(Debug, Clone)]
pub(crate) struct WorldAccel {
    nodes: Vec<WNode>,
    /// Per slot: `[v0, v1 − v0, v2 − v0]`.
    edges: Vec<[V3d; 3]>,
    /// Per slot: `[v0, v1, v2, unit normal]` (the normal NaN for degenerate triangles).
    tri: Vec<[V3d; 4]>,
    /// Per slot: (sector index, slot in the sector's [`Accel`]).
    owner: Vec<(u32, u32)>,
}

impl WorldAccel {
    /// Builds the structure over the sectors' per-sector structures (indexed like the
    /// world's sectors; `None` for sectors without collision data). `None` when there is no
    /// triangle at all.
    pub(crate) fn build(sectors: &[Option<&Accel>]) -> Option<WorldAccel> {
        let total: usize = sectors.iter().flatten().map(|a| a.len()).sum();
        if total == 0 || total >= (1 << 24) {
            // WNode stores slot numbers as exact floats (< 2^24).
            return None;
        }
        let mut edges = Vec::with_capacity(total);
        let mut tri = Vec::with_capacity(total);
        let mut owner = Vec::with_capacity(total);
        let mut items = Vec::with_capacity(total);
        for (si, acc) in sectors.iter().enumerate() {
            let Some(acc) = acc else { continue };
            for local in 0..acc.len() as u32 {
                let (_, [v0, v1, v2]) = acc.triangle(local);
                let lo = v0.min(v1).min(v2);
                let hi = v0.max(v1).max(v2);
                items.push(Item {
                    lo,
                    hi,
                    c: (lo + hi) * 0.5,
                    slot: edges.len() as u32,
                });
                edges.push(acc.edges(local));
                tri.push([v0, v1, v2, sphere_triangle_unit_normal(v0, v1, v2)]);
                owner.push((si as u32, local));
            }
        }
        let (nodes, order) = build_bvh(&mut items);
        let permute = |o: &[u32]| -> (Vec<[V3d; 3]>, Vec<[V3d; 4]>, Vec<(u32, u32)>) {
            (
                o.iter().map(|&s| edges[s as usize]).collect(),
                o.iter().map(|&s| tri[s as usize]).collect(),
                o.iter().map(|&s| owner[s as usize]).collect(),
            )
        };
        let (edges, tri, owner) = permute(&order);
        Some(WorldAccel {
            nodes,
            edges,
            tri,
            owner,
        })
    }

    /// (sector index, slot in the sector's [`Accel`]) of `slot`.
    #[inline]
    pub(crate) fn owner(&self, slot: u32) -> (u32, u32) {
        self.owner[slot as usize]
    }

    /// The nearest line hits with distance `≤ *far` (the first hit's candidates): the slot
    /// of one of them and whether another triangle has the same distance. Lowers `*far` to
    /// the nearest distance. `[t0, *far]` bounds the slab tests.
    pub(crate) fn line_nearest(&self, ray: &Ray, t0: f32, far: &mut f32) -> Option<(u32, bool)> {
        let mut best: Option<u32> = None;
        let mut tie = false;
        let mut stack = [(0u32, 0f32); 64];
        let mut sp = 0usize;
        if let Some(te) = ray.slab(&self.nodes[0], t0, *far) {
            stack[0] = (0, te);
            sp = 1;
        }
        while sp > 0 {
            sp -= 1;
            let (ni, te) = stack[sp];
            if te > *far {
                continue;
            }
            let n = &self.nodes[ni as usize];
            if n.count() > 0 {
                for s in n.first()..n.first() + n.count() {
                    let [v0, e1, e2] = self.edges[s as usize];
                    let Some(d) = line_triangle_edges(ray.start, ray.delta, v0, e1, e2) else {
                        continue;
                    };
                    if d > *far {
                        continue;
                    }
                    tie = best.is_some() && d == *far;
                    best = Some(s);
                    *far = d;
                }
                continue;
            }
            let (a, b) = (n.first(), n.first() + 1);
            let ta = ray.slab(&self.nodes[a as usize], t0, *far);
            let tb = ray.slab(&self.nodes[b as usize], t0, *far);
            let mut push = |c: u32, t: f32| {
                if sp < stack.len() {
                    stack[sp] = (c, t);
                    sp += 1;
                }
            };
            match (ta, tb) {
                (Some(x), Some(y)) => {
                    if x <= y {
                        push(b, y);
                        push(a, x);
                    } else {
                        push(a, x);
                        push(b, y);
                    }
                }
                (Some(x), None) => push(a, x),
                (None, Some(y)) => push(b, y),
                (None, None) => {}
            }
        }
        best.map(|s| (s, tie))
    }

    /// Every line hit (slot, distance) within the slab range `[t0, t1]`, into `out`
    /// (unordered).
    pub(crate) fn line_all(&self, ray: &Ray, t0: f32, t1: f32, out: &mut Vec<(u32, f32)>) {
        out.clear();
        let mut stack = [0u32; 64];
        let mut sp = 0usize;
        if ray.slab(&self.nodes[0], t0, t1).is_some() {
            sp = 1;
        }
        while sp > 0 {
            sp -= 1;
            let n = &self.nodes[stack[sp] as usize];
            if n.count() > 0 {
                for s in n.first()..n.first() + n.count() {
                    let [v0, e1, e2] = self.edges[s as usize];
                    if let Some(d) = line_triangle_edges(ray.start, ray.delta, v0, e1, e2) {
                        out.push((s, d));
                    }
                }
                continue;
            }
            for c in [n.first(), n.first() + 1] {
                if ray.slab(&self.nodes[c as usize], t0, t1).is_some() && sp < stack.len() {
                    stack[sp] = c;
                    sp += 1;
                }
            }
        }
    }

    /// Every slot among the leaves whose boxes overlap `b` that `test` accepts (given
    /// `[v0, v1, v2, unit normal]`), with the test's normal and distance, into `out`
    /// (unordered).
    pub(crate) fn bbox_all(
        &self,
        b: &BBox,
        mut test: impl FnMut(&[V3d; 4]) -> Option<(V3d, f32)>,
        out: &mut Vec<(u32, V3d, f32)>,
    ) {
        out.clear();
        let (inf, sup) = (b.inf.into(), b.sup.into());
        if !overlap(&self.nodes[0], inf, sup) {
            return;
        }
        let mut stack = [0u32; 64];
        let mut sp = 1usize;
        while sp > 0 {
            sp -= 1;
            let n = &self.nodes[stack[sp] as usize];
            if n.count() > 0 {
                for s in n.first()..n.first() + n.count() {
                    if let Some((nrm, d)) = test(&self.tri[s as usize]) {
                        out.push((s, nrm, d));
                    }
                }
                continue;
            }
            for c in [n.first(), n.first() + 1] {
                if overlap(&self.nodes[c as usize], inf, sup) && sp < stack.len() {
                    stack[sp] = c;
                    sp += 1;
                }
            }
        }
    }
}
