//! A world-wide acceleration structure for `RpCollisionWorldForAllIntersections` and the
//! first hit along a line on a prepared [`super::CollisionWorld`] (not streamed; RenderWare
//! has no equivalent).
//!
//! One binned-SAH BVH over the triangles of **every** sector with a valid collision tree,
//! so that a query walks one hierarchy instead of one per sector on its path, collapsed
//! into 4-wide nodes whose child boxes are stored lane by lane (struct of arrays), so that
//! one node's four slab or overlap tests are a handful of 4-lane operations; first-hit
//! traversal visits children nearest entry first with a shrinking far clip. Per slot it
//! keeps the line test's `[v0, v1 − v0, v2 − v0]` (the same values the per-sector
//! [`Accel`] holds), the vertices with the sphere test's unit normal
//! ([`sphere_triangle_unit_normal`]), and the owner: sector and slot in that sector's
//! [`Accel`]. The structure only *finds* triangles; `query.rs` puts them in RenderWare's
//! callback order (sector order of the world walk, then the sector's [`Accel`] order key)
//! and keeps the per-sector path wherever that order cannot be settled cheaply (ties at the
//! nearest distance of a first-hit query).

use glam::Vec4;
use rw_core::types::{BBox, V3d};

use super::accel::{build_bvh, Accel, Item, WNode};
use crate::intersection::{line_triangle_edges, sphere_triangle_unit_normal};

/// A 4-wide node: per lane (child) its box, and either a child node (`count == 0`) or
/// `count` triangle slots from `child`. Lanes `n..4` are unused.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
struct QNode {
    lo: [Vec4; 3],
    hi: [Vec4; 3],
    child: [u32; 4],
    count: [u8; 4],
    n: u8,
}

impl QNode {
    const EMPTY: QNode = QNode {
        lo: [Vec4::ZERO; 3],
        hi: [Vec4::ZERO; 3],
        child: [0; 4],
        count: [0; 4],
        n: 0,
    };

    /// Bit `i` set for each used lane.
    #[inline]
    fn used(&self) -> u32 {
        (1u32 << self.n) - 1
    }
}

/// A line prepared for 4-lane slab tests: `start + t·delta`, boxes grown by `pad`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Ray4 {
    /// The line's start and direction (what the triangle test takes).
    pub(crate) start: V3d,
    pub(crate) delta: V3d,
    /// Per axis, splatted: `start + pad`, `start − pad`, `1/delta`.
    lo_org: [Vec4; 3],
    hi_org: [Vec4; 3],
    inv: [Vec4; 3],
}

impl Ray4 {
    pub(crate) fn new(start: V3d, delta: V3d, pad: f32) -> Ray4 {
        let inv = V3d::ONE / delta;
        let lo = start + V3d::splat(pad);
        let hi = start - V3d::splat(pad);
        Ray4 {
            start,
            delta,
            lo_org: [0, 1, 2].map(|a| Vec4::splat(lo[a])),
            hi_org: [0, 1, 2].map(|a| Vec4::splat(hi[a])),
            inv: [0, 1, 2].map(|a| Vec4::splat(inv[a])),
        }
    }

    /// The lanes of `q` whose grown boxes the line meets within `[t0, t1]` (bit mask) and
    /// their entry parameters. As in the per-sector slab test, an axis with delta 0 gives
    /// ±∞ or, for a start exactly on a grown plane, NaN (a miss), which loses no hit because
    /// the padding exceeds the triangle test's tolerance.
    #[inline]
    fn slab(&self, q: &QNode, t0: f32, t1: f32) -> (u32, Vec4) {
        let mut e = Vec4::splat(t0);
        let mut x = Vec4::splat(t1);
        for a in 0..3 {
            let p = (q.lo[a] - self.lo_org[a]) * self.inv[a];
            let r = (q.hi[a] - self.hi_org[a]) * self.inv[a];
            e = e.max(p.min(r));
            x = x.min(p.max(r));
        }
        (e.cmple(x).bitmask() & q.used(), e)
    }
}

/// The lanes of `q` whose boxes overlap `[inf, sup]` (inclusive).
#[inline]
fn overlap4(q: &QNode, inf: &[Vec4; 3], sup: &[Vec4; 3]) -> u32 {
    let m = q.lo[0].cmple(sup[0])
        & q.lo[1].cmple(sup[1])
        & q.lo[2].cmple(sup[2])
        & q.hi[0].cmpge(inf[0])
        & q.hi[1].cmpge(inf[1])
        & q.hi[2].cmpge(inf[2]);
    m.bitmask() & q.used()
}

fn surface(n: &WNode) -> f32 {
    let d = (n.hi() - n.lo()).max(glam::Vec3A::ZERO);
    d.x * d.y + d.y * d.z + d.z * d.x
}

/// Collapses binary node `b` (and its subtree) into 4-wide nodes appended to `out`: the
/// inner child with the largest surface is opened until there are four children.
fn collapse(bin: &[WNode], b: u32, out: &mut Vec<QNode>) -> u32 {
    let me = out.len();
    out.push(QNode::EMPTY);
    let n = &bin[b as usize];
    let mut kids = [b; 4];
    let mut k = 1;
    if n.count() == 0 {
        kids[0] = n.first();
        kids[1] = n.first() + 1;
        k = 2;
        while k < 4 {
            let open = (0..k)
                .filter(|&i| bin[kids[i] as usize].count() == 0)
                .max_by(|&i, &j| {
                    surface(&bin[kids[i] as usize]).total_cmp(&surface(&bin[kids[j] as usize]))
                });
            let Some(i) = open else { break };
            let f = bin[kids[i] as usize].first();
            kids[i] = f;
            kids[k] = f + 1;
            k += 1;
        }
    }
    let mut q = QNode::EMPTY;
    q.n = k as u8;
    for (i, &c) in kids.iter().take(k).enumerate() {
        let cn = &bin[c as usize];
        let (lo, hi) = (cn.lo(), cn.hi());
        for a in 0..3 {
            q.lo[a][i] = lo[a];
            q.hi[a][i] = hi[a];
        }
        if cn.count() > 0 {
            q.child[i] = cn.first();
            q.count[i] = cn.count() as u8;
        } else {
            q.child[i] = collapse(bin, c, out);
        }
    }
    out[me] = q;
    me as u32
}

/// Most triangles in one leaf (smaller than a sector's: sphere queries test fewer
/// triangles outside the sphere's box).
const LEAF_MAX: usize = 4;

/// Traversal stack depth: three pending siblings per level of a tree no deeper than the
/// binary build's bound (see `accel::build_node`).
const STACK: usize = 256;

/// The world-wide structure (see the module documentation).
#[derive(Debug, Clone)]
pub(crate) struct WorldAccel {
    nodes: Vec<QNode>,
    /// Per slot: `[v0, v1 − v0, v2 − v0]`.
    edges: Vec<[V3d; 3]>,
    /// Per slot: `[v0, v1, v2, unit normal]` (the normal NaN for degenerate triangles).
    tri: Vec<[V3d; 4]>,
    /// Per slot: (sector index, slot in the sector's [`Accel`]).
    owner: Vec<(u32, u32)>,
    /// Per slot: the original triangle index in its sector.
    index: Vec<u32>,
    /// Per slot: the sphere/box order key: the sector's rank in the world's pre-order
    /// (left before right, the order `sectors_in_bbox` lists sectors in) above the sector's
    /// [`Accel::bbox_key`].
    okey: Vec<u128>,
    /// Per sector: every vertex of its triangles lies inside both its cell and its collision
    /// tree's box, so that a triangle the sphere/box test accepts is certainly in a sector
    /// the per-sector path visits.
    contained: Vec<bool>,
}

/// A sector as [`WorldAccel::build`] takes it.
pub(crate) struct SectorInput<'a> {
    pub(crate) accel: &'a Accel,
    /// Rank in the world's pre-order.
    pub(crate) rank: u32,
    /// See [`WorldAccel`]'s `contained`.
    pub(crate) contained: bool,
}

impl WorldAccel {
    /// Builds the structure over the sectors' per-sector structures (indexed like the
    /// world's sectors; `None` for sectors without collision data). `None` when there is no
    /// triangle at all.
    pub(crate) fn build(sectors: &[Option<SectorInput<'_>>]) -> Option<WorldAccel> {
        let total: usize = sectors.iter().flatten().map(|a| a.accel.len()).sum();
        if total == 0 || total >= (1 << 24) {
            // WNode stores slot numbers as exact floats (< 2^24).
            return None;
        }
        let mut edges = Vec::with_capacity(total);
        let mut tri = Vec::with_capacity(total);
        let mut owner = Vec::with_capacity(total);
        let mut index = Vec::with_capacity(total);
        let mut okey = Vec::with_capacity(total);
        let mut items = Vec::with_capacity(total);
        for (si, input) in sectors.iter().enumerate() {
            let Some(input) = input else { continue };
            let acc = input.accel;
            for local in 0..acc.len() as u32 {
                let (i, [v0, v1, v2]) = acc.triangle(local);
                index.push(i as u32);
                okey.push((u128::from(input.rank) << 64) | u128::from(acc.bbox_key(local as usize)));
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
        let (bin, order) = build_bvh(&mut items, LEAF_MAX);
        drop(items);
        let mut nodes = Vec::with_capacity(bin.len() / 2 + 1);
        collapse(&bin, 0, &mut nodes);
        Some(WorldAccel {
            nodes,
            edges: order.iter().map(|&s| edges[s as usize]).collect(),
            tri: order.iter().map(|&s| tri[s as usize]).collect(),
            owner: order.iter().map(|&s| owner[s as usize]).collect(),
            index: order.iter().map(|&s| index[s as usize]).collect(),
            okey: order.iter().map(|&s| okey[s as usize]).collect(),
            contained: sectors
                .iter()
                .map(|s| s.as_ref().is_some_and(|s| s.contained))
                .collect(),
        })
    }

    /// Whether every slot of `hits` lies in a sector whose triangles are inside its cell
    /// and tree box (see [`SectorInput::contained`]).
    pub(crate) fn all_contained(&self, hits: &[(u32, V3d, f32)]) -> bool {
        hits.iter()
            .all(|h| self.contained[self.owner[h.0 as usize].0 as usize])
    }

    /// The sphere/box order key of `slot` (sector pre-order rank, then the sector's key).
    #[inline]
    pub(crate) fn bbox_order(&self, slot: u32) -> u128 {
        self.okey[slot as usize]
    }

    /// (sector index, original triangle index, vertices) of `slot`.
    #[inline]
    pub(crate) fn triangle(&self, slot: u32) -> (u32, usize, [V3d; 3]) {
        let s = slot as usize;
        let t = &self.tri[s];
        (self.owner[s].0, self.index[s] as usize, [t[0], t[1], t[2]])
    }

    /// (sector index, slot in the sector's [`Accel`]) of `slot`.
    #[inline]
    pub(crate) fn owner(&self, slot: u32) -> (u32, u32) {
        self.owner[slot as usize]
    }

    /// The nearest line hits with distance `≤ *far` (the first hit's candidates): the slot
    /// of one of them and whether another triangle has the same distance. Lowers `*far` to
    /// the nearest distance. `[t0, *far]` bounds the slab tests.
    pub(crate) fn line_nearest(&self, ray: &Ray4, t0: f32, far: &mut f32) -> Option<(u32, bool)> {
        let mut best: Option<u32> = None;
        let mut tie = false;
        let mut stack = [(0u32, 0f32); STACK];
        stack[0] = (0, t0);
        let mut sp = 1usize;
        while sp > 0 {
            sp -= 1;
            let (ni, te) = stack[sp];
            if te > *far {
                continue;
            }
            let q = &self.nodes[ni as usize];
            let (mut mask, e) = ray.slab(q, t0, *far);
            // Hit lanes that are nodes, nearest entry last (popped first).
            let mut kids = [(0u32, 0f32); 4];
            let mut k = 0;
            while mask != 0 {
                let i = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                if q.count[i] > 0 {
                    let first = q.child[i];
                    for s in first..first + u32::from(q.count[i]) {
                        let [v0, e1, e2] = self.edges[s as usize];
                        let Some(d) = line_triangle_edges(ray.start, ray.delta, v0, e1, e2)
                        else {
                            continue;
                        };
                        if d > *far {
                            continue;
                        }
                        tie = best.is_some() && d == *far;
                        best = Some(s);
                        *far = d;
                    }
                } else {
                    // Insertion by entry, descending.
                    let t = e[i];
                    let mut j = k;
                    while j > 0 && kids[j - 1].1 < t {
                        kids[j] = kids[j - 1];
                        j -= 1;
                    }
                    kids[j] = (q.child[i], t);
                    k += 1;
                }
            }
            for &c in &kids[..k] {
                if sp < STACK {
                    stack[sp] = c;
                    sp += 1;
                }
            }
        }
        best.map(|s| (s, tie))
    }

    /// Every line hit (slot, distance) within the slab range `[t0, t1]`, into `out`
    /// (unordered).
    pub(crate) fn line_all(&self, ray: &Ray4, t0: f32, t1: f32, out: &mut Vec<(u32, f32)>) {
        out.clear();
        let mut stack = [0u32; STACK];
        let mut sp = 1usize;
        while sp > 0 {
            sp -= 1;
            let q = &self.nodes[stack[sp] as usize];
            let (mut mask, _) = ray.slab(q, t0, t1);
            while mask != 0 {
                let i = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                if q.count[i] > 0 {
                    let first = q.child[i];
                    for s in first..first + u32::from(q.count[i]) {
                        let [v0, e1, e2] = self.edges[s as usize];
                        if let Some(d) = line_triangle_edges(ray.start, ray.delta, v0, e1, e2) {
                            out.push((s, d));
                        }
                    }
                } else if sp < STACK {
                    stack[sp] = q.child[i];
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
        let inf = [0, 1, 2].map(|a| Vec4::splat(b.inf[a]));
        let sup = [0, 1, 2].map(|a| Vec4::splat(b.sup[a]));
        let mut stack = [0u32; STACK];
        let mut sp = 1usize;
        while sp > 0 {
            sp -= 1;
            let q = &self.nodes[stack[sp] as usize];
            let mut mask = overlap4(q, &inf, &sup);
            while mask != 0 {
                let i = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                if q.count[i] > 0 {
                    let first = q.child[i];
                    for s in first..first + u32::from(q.count[i]) {
                        if let Some((nrm, d)) = test(&self.tri[s as usize]) {
                            out.push((s, nrm, d));
                        }
                    }
                } else if sp < STACK {
                    stack[sp] = q.child[i];
                    sp += 1;
                }
            }
        }
    }
}
