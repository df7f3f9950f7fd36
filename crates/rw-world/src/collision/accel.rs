//! An in-memory acceleration structure for `RpCollisionWorldForAllIntersections` on a
//! prepared [`super::CollisionWorld`] (not streamed; RenderWare has no equivalent).
//!
//! Per world sector with a collision tree, for lines: a binary bounding-volume hierarchy
//! built with binned SAH over the sector's tree entries: 32-byte nodes with tight boxes, the
//! triangles copied into leaf order with their edges precomputed. It finds the hits; the
//! RenderWare callback order is then restored exactly by sorting the hits on a key that
//! replays the [`CollTree`] walk the plain query would make: at each split of the entry's
//! path the child the line enters first (the tight [`SplitBounds`] boxes, [`line_enter`],
//! ties to the left child) — the order of [`CollTree::for_leaves_on_line_bounded`] — and,
//! inside a leaf, ascending tree entry. Distances come from the same triangle tests on the
//! same vertices, so they are bit-identical.
//!
//! For spheres and boxes, whose order (left child first) is the same for every query, the
//! sector's [`Region`] keeps the triangles in that order instead.

use glam::{Vec3A, Vec4};
use rw_core::types::V3d;

use super::region::{Entry, Region};
use super::tree::{line_enter, CollTree, SplitBounds, CONTENTS_SPLIT};
use crate::intersection::{line_triangle_edges, sphere_triangle_normal};

/// Most triangles in one leaf of a sector's structure.
pub(super) const LEAF_MAX: usize = 8;
/// SAH bins.
const BINS: usize = 12;
/// Depth from which nodes split in halves (see [`build_node`]).
const SAH_DEPTH: usize = 40;

/// One node: its box and either two children at `first`, `first + 1` (`count == 0`) or
/// `count` triangles from slot `first`.
#[derive(Debug, Clone, Copy)]
struct BNode {
    lo: V3d,
    first: u32,
    hi: V3d,
    count: u32,
}

/// A node as queried: 32 bytes, 32-aligned, the box in the xyz lanes; `lo.w` holds `first`
/// and `hi.w` `count` as (exact, < 2^24) floats so that one load brings both.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(32))]
pub(super) struct WNode {
    lo: Vec4,
    hi: Vec4,
}

impl WNode {
    #[inline]
    pub(super) fn first(&self) -> u32 {
        self.lo.w as u32
    }
    #[inline]
    pub(super) fn count(&self) -> u32 {
        self.hi.w as u32
    }
    #[inline]
    pub(super) fn lo(&self) -> Vec3A {
        Vec3A::from_vec4(self.lo)
    }
    #[inline]
    pub(super) fn hi(&self) -> Vec3A {
        Vec3A::from_vec4(self.hi)
    }
}

/// The acceleration structure of one sector (see the module documentation).
#[derive(Debug, Clone)]
pub(crate) struct Accel {
    nodes: Vec<WNode>,
    /// Per slot: `[v0, v1 − v0, v2 − v0]`.
    edges: Vec<[V3d; 3]>,
    /// Per slot: the original triangle index.
    index: Vec<u32>,
    /// Per slot: the tree entry.
    entry: Vec<u16>,
    /// Per slot: the leaf path in the tree (bit `31 − k` set: right child at depth `k`).
    path: Vec<u32>,
    /// Per slot: the depth of the leaf.
    depth: Vec<u8>,
    /// The triangles again in the sphere/box callback order, for those queries.
    region: Region,
}

/// A sector's triangles as the world stores them: its vertices and index triples.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Mesh<'a> {
    pub(crate) verts: &'a [V3d],
    pub(crate) tris: &'a [[u16; 3]],
}

impl Mesh<'_> {
    /// The vertices of triangle `i`. Every slot of an [`Accel`] built over this mesh names
    /// a triangle whose indices are in range (the build skips the others); NaN stands in
    /// for a missing vertex, so that no lookup can fail.
    #[inline]
    pub(crate) fn corners(&self, i: usize) -> [V3d; 3] {
        let t = self.tris.get(i).copied().unwrap_or([u16::MAX; 3]);
        t.map(|k| self.verts.get(usize::from(k)).copied().unwrap_or(V3d::NAN))
    }
}

/// A line hit in one sector: (order key, slot, distance).
pub(crate) type Hit = (u64, u32, f32);

/// A primitive to place in a BVH: its box, centroid and slot.
pub(super) struct Item {
    pub(super) lo: V3d,
    pub(super) hi: V3d,
    pub(super) c: V3d,
    pub(super) slot: u32,
}

impl Item {
    /// The item of triangle `v` at `slot`. A NaN coordinate makes its axis unbounded
    /// (`±∞`) and its centroid 0: `V3d::min`/`max` return the right operand when either is
    /// NaN, so a NaN box would shrink the boxes of the nodes above it and hide the hits of
    /// other triangles (docs/decisions/sphere4.md).
    pub(super) fn new(v: [V3d; 3], slot: u32) -> Item {
        let nan = |x: V3d| x.cmpne(x);
        let (lo, hi) = (v[0].min(v[1]).min(v[2]), v[0].max(v[1]).max(v[2]));
        let bad = nan(v[0]) | nan(v[1]) | nan(v[2]);
        let lo = V3d::select(bad, V3d::NEG_INFINITY, lo);
        let hi = V3d::select(bad, V3d::INFINITY, hi);
        let c = (lo + hi) * 0.5;
        Item {
            lo,
            hi,
            c: V3d::select(nan(c), V3d::ZERO, c),
            slot,
        }
    }
}

fn grow(lo: &mut V3d, hi: &mut V3d, a: V3d, b: V3d) {
    *lo = lo.min(a);
    *hi = hi.max(b);
}

fn area(lo: V3d, hi: V3d) -> f32 {
    let d = (hi - lo).max(V3d::ZERO);
    d.x * d.y + d.y * d.z + d.z * d.x
}

impl Accel {
    /// Builds the structure for a sector's validated `tree` over its triangles. `None` when
    /// the tree does not validate (the plain walk is used then).
    pub(crate) fn build(tree: &CollTree, verts: &[V3d], tris: &[[u16; 3]]) -> Option<Accel> {
        tree.validate().ok()?;
        let n = usize::from(tree.num_entries);
        // Leaf path of every entry.
        let mut path = vec![(0u32, 0u8); n];
        if !tree.splits.is_empty() {
            let mut stack = vec![(0u16, 0u32, 0u8)];
            while let Some((s, bits, d)) = stack.pop() {
                let sp = tree.splits.get(usize::from(s))?;
                for (right, c) in [(false, &sp.left), (true, &sp.right)] {
                    let b = if right {
                        bits | (1u32 << (31 - u32::from(d)))
                    } else {
                        bits
                    };
                    if c.contents == CONTENTS_SPLIT {
                        stack.push((c.index, b, d + 1));
                    } else {
                        let a = usize::from(c.index);
                        for p in path.get_mut(a..a + usize::from(c.contents))? {
                            *p = (b, d + 1);
                        }
                    }
                }
            }
        }
        let mut a = Accel {
            nodes: Vec::new(),
            edges: Vec::new(),
            index: Vec::new(),
            entry: Vec::new(),
            path: Vec::new(),
            depth: Vec::new(),
            region: Region::build(&[], &[]),
        };
        let mut ordered = Vec::with_capacity(n);
        let mut items = Vec::with_capacity(n);
        for (e, &(bits, d)) in path.iter().enumerate() {
            let i = tree.entry(e);
            let Some(t) = tris.get(i) else { continue };
            let (Some(&v0), Some(&v1), Some(&v2)) = (
                verts.get(usize::from(t[0])),
                verts.get(usize::from(t[1])),
                verts.get(usize::from(t[2])),
            ) else {
                continue;
            };
            items.push(Item::new([v0, v1, v2], a.index.len() as u32));
            a.edges.push([v0, v1 - v0, v2 - v0]);
            // Sphere and box order: left child first (the path, MSB first), then entry.
            let key = (u64::from(bits) << 32) | e as u64;
            let entry = Entry {
                index: i as u32,
                v: [v0, v1, v2],
                normal: sphere_triangle_normal(v0, v1, v2),
            };
            ordered.push((key, entry));
            a.index.push(i as u32);
            a.entry.push(e as u16);
            a.path.push(bits);
            a.depth.push(d);
        }
        if items.is_empty() {
            return None;
        }
        ordered.sort_unstable_by_key(|o| o.0);
        let paths: Vec<u32> = ordered.iter().map(|o| (o.0 >> 32) as u32).collect();
        let ordered: Vec<Entry> = ordered.into_iter().map(|o| o.1).collect();
        a.region = Region::build(&ordered, &paths);
        let (nodes, order) = build_bvh(&mut items, LEAF_MAX);
        a.nodes = nodes;
        // Slots into leaf order.
        a.edges = permute(&a.edges, &order);
        a.index = permute(&a.index, &order);
        a.entry = permute(&a.entry, &order);
        a.path = permute(&a.path, &order);
        a.depth = permute(&a.depth, &order);
        Some(a)
    }

    /// The sphere and box structure.
    #[inline]
    pub(crate) fn region(&self) -> &Region {
        &self.region
    }

    /// Number of slots (triangles).
    pub(crate) fn len(&self) -> usize {
        self.index.len()
    }

    /// `[v0, v1 − v0, v2 − v0]` of `slot`.
    #[inline]
    pub(crate) fn edges(&self, slot: u32) -> [V3d; 3] {
        self.edges[slot as usize]
    }

    /// The original triangle index of `slot` (its vertices: [`Mesh::corners`] of the
    /// mesh the structure was built over).
    #[inline]
    pub(crate) fn index(&self, slot: u32) -> usize {
        self.index[slot as usize] as usize
    }

    /// The line order key of `slot` (see the module documentation): `t0` is the line's
    /// entry into the tree's box, `inv = 1/delta`.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn line_key(
        &self,
        tree: &CollTree,
        bounds: &SplitBounds,
        slot: usize,
        ray: &Ray,
        t0: f32,
        t1: f32,
    ) -> u64 {
        let bits = self.path[slot];
        let mut key = 0u32;
        let mut s = 0usize;
        for k in 0..u32::from(self.depth[slot]) {
            let (Some(sp), Some(bb)) = (tree.splits.get(s), bounds.get(s)) else {
                break;
            };
            let right = bits & (1u32 << (31 - k)) != 0;
            let l = line_enter(&bb[0], ray.start, ray.delta, ray.inv, ray.pad, t0, t1);
            let r = line_enter(&bb[1], ray.start, ray.delta, ray.inv, ray.pad, t0, t1);
            let first = match (l, r) {
                (Some(a), Some(b)) => {
                    if right {
                        b < a
                    } else {
                        a <= b
                    }
                }
                _ => true,
            };
            if !first {
                key |= 1u32 << (31 - k);
            }
            let c = if right { &sp.right } else { &sp.left };
            s = usize::from(c.index);
        }
        (u64::from(key) << 32) | u64::from(self.entry[slot])
    }

    /// Every slot hit by the line, into `out` in RenderWare order (the tight-box walk of
    /// the sector's `tree`). `t0` is the line's entry into the tree's box.
    pub(crate) fn line_hits(
        &self,
        tree: &CollTree,
        bounds: &SplitBounds,
        ray: &Ray,
        t0: f32,
        t1: f32,
        out: &mut Vec<Hit>,
    ) {
        out.clear();
        let mut stack = [0u32; 64];
        let mut sp = 0usize;
        if ray.slab(&self.nodes[0], t0, t1).is_some() {
            stack[0] = 0;
            sp = 1;
        }
        while sp > 0 {
            sp -= 1;
            let n = &self.nodes[stack[sp] as usize];
            if n.count() > 0 {
                for s in n.first()..n.first() + n.count() {
                    let [v0, e1, e2] = self.edges[s as usize];
                    if let Some(d) = line_triangle_edges(ray.start, ray.delta, v0, e1, e2) {
                        out.push((0, s, d));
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
        if out.len() > 1 {
            for h in out.iter_mut() {
                h.0 = self.line_key(tree, bounds, h.1 as usize, ray, t0, t1);
            }
            out.sort_unstable_by_key(|h| h.0);
        }
    }

    /// The first hit of the line in RenderWare order among the nearest ones with distance
    /// `≤ *far` (the far-clipped walk): lowers `*far` to its distance. `t0` is the line's
    /// entry into the tree's box; `t_max` the unclipped end used by the walk's child order.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn line_first(
        &self,
        tree: &CollTree,
        bounds: &SplitBounds,
        ray: &Ray,
        t0: f32,
        t_max: f32,
        far: &mut f32,
    ) -> Option<(u32, f32)> {
        let mut best: Option<(u32, f32)> = None;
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
                    match best {
                        Some((b, bd)) if d == bd => {
                            let kb = self.line_key(tree, bounds, b as usize, ray, t0, t_max);
                            let ks = self.line_key(tree, bounds, s as usize, ray, t0, t_max);
                            if ks < kb {
                                best = Some((s, d));
                            }
                        }
                        _ => best = Some((s, d)),
                    }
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
        best
    }
}

/// A BVH over `items` (see [`build_node`]): the nodes and the items' slots in leaf order.
pub(super) fn build_bvh(items: &mut [Item], leaf_max: usize) -> (Vec<WNode>, Vec<u32>) {
    let mut nodes = vec![BNode {
        lo: V3d::ZERO,
        first: 0,
        hi: V3d::ZERO,
        count: 0,
    }];
    let mut order = Vec::with_capacity(items.len());
    build_node(items, 0, 0, leaf_max, &mut nodes, &mut order);
    let nodes = nodes
        .iter()
        .map(|n| WNode {
            lo: n.lo.extend(n.first as f32),
            hi: n.hi.extend(n.count as f32),
        })
        .collect();
    (nodes, order)
}

/// `v` in the slot order `order`.
fn permute<T: Copy>(v: &[T], order: &[u32]) -> Vec<T> {
    order.iter().map(|&s| v[s as usize]).collect()
}

/// A line prepared for the slab test: `start + t·delta`, boxes grown by `pad`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Ray {
    pub(crate) start: V3d,
    pub(crate) delta: V3d,
    /// `1/delta` (what [`line_enter`] takes).
    pub(crate) inv: V3d,
    pub(crate) pad: f32,
    /// `1/delta` with ±∞ on axes where delta is 0.
    winv: Vec3A,
    /// `start + pad`, `start − pad`: the grown box's low and high planes relative to it.
    lo_org: Vec3A,
    hi_org: Vec3A,
}

impl Ray {
    pub(crate) fn new(start: V3d, delta: V3d, pad: f32) -> Ray {
        let inv = V3d::ONE / delta;
        Ray {
            start,
            delta,
            inv,
            pad,
            winv: inv.into(),
            lo_org: (start + V3d::splat(pad)).into(),
            hi_org: (start - V3d::splat(pad)).into(),
        }
    }

    /// Entry parameter into the box (grown by `pad`) within `[t0, t1]`. An axis with
    /// delta 0 gives ±∞ (inside: no constraint; outside: a miss); a start exactly on a
    /// grown plane of such an axis may count as a miss, which loses no hit because the
    /// padding exceeds the triangle test's tolerance.
    #[inline]
    pub(super) fn slab(&self, n: &WNode, t0: f32, t1: f32) -> Option<f32> {
        let a = (n.lo() - self.lo_org) * self.winv;
        let c = (n.hi() - self.hi_org) * self.winv;
        let e = a.min(c).max_element().max(t0);
        let x = a.max(c).min_element().min(t1);
        (e <= x).then_some(e)
    }
}

/// Builds node `me` over `items` (binned SAH on centroids, leaves of at most
/// `leaf_max`; below [`SAH_DEPTH`] halves by count, so that no path is longer than
/// `SAH_DEPTH + 16` and the fixed traversal stacks suffice); appends the items' slots to `order` in leaf order.
fn build_node(
    items: &mut [Item],
    me: usize,
    depth: usize,
    leaf_max: usize,
    nodes: &mut Vec<BNode>,
    order: &mut Vec<u32>,
) {
    let (mut lo, mut hi) = (V3d::splat(f32::INFINITY), V3d::splat(f32::NEG_INFINITY));
    let (mut clo, mut chi) = (lo, hi);
    for it in items.iter() {
        grow(&mut lo, &mut hi, it.lo, it.hi);
        grow(&mut clo, &mut chi, it.c, it.c);
    }
    let n = items.len();
    if n <= leaf_max {
        nodes[me] = BNode {
            lo,
            first: order.len() as u32,
            hi,
            count: n as u32,
        };
        order.extend(items.iter().map(|i| i.slot));
        return;
    }
    let ext = chi - clo;
    // Best split over the three axes.
    let mut best: Option<(f32, usize, usize)> = None;
    for axis in 0..3 {
        if depth >= SAH_DEPTH || ext[axis] <= 0.0 || !ext[axis].is_finite() {
            continue;
        }
        let scale = BINS as f32 / ext[axis];
        let bin = |c: V3d| (((c[axis] - clo[axis]) * scale) as usize).min(BINS - 1);
        let mut cnt = [0usize; BINS];
        let mut blo = [V3d::splat(f32::INFINITY); BINS];
        let mut bhi = [V3d::splat(f32::NEG_INFINITY); BINS];
        for it in items.iter() {
            let k = bin(it.c);
            cnt[k] += 1;
            grow(&mut blo[k], &mut bhi[k], it.lo, it.hi);
        }
        let mut right_cost = [0f32; BINS];
        let (mut rl, mut rh, mut rc) =
            (V3d::splat(f32::INFINITY), V3d::splat(f32::NEG_INFINITY), 0);
        for k in (1..BINS).rev() {
            grow(&mut rl, &mut rh, blo[k], bhi[k]);
            rc += cnt[k];
            right_cost[k] = area(rl, rh) * rc as f32;
        }
        let (mut ll, mut lh, mut lc) =
            (V3d::splat(f32::INFINITY), V3d::splat(f32::NEG_INFINITY), 0);
        for k in 0..BINS - 1 {
            grow(&mut ll, &mut lh, blo[k], bhi[k]);
            lc += cnt[k];
            if lc == 0 || lc == n {
                continue;
            }
            let cost = area(ll, lh) * lc as f32 + right_cost[k + 1];
            if best.is_none_or(|b| cost < b.0) {
                best = Some((cost, axis, k + 1));
            }
        }
    }
    let mid = match best {
        Some((_, axis, split)) => {
            let scale = BINS as f32 / ext[axis];
            let bin = |c: V3d| (((c[axis] - clo[axis]) * scale) as usize).min(BINS - 1);
            let mut i = 0;
            for j in 0..n {
                if bin(items[j].c) < split {
                    items.swap(i, j);
                    i += 1;
                }
            }
            i
        }
        None => n / 2,
    };
    let first = nodes.len();
    let blank = BNode {
        lo: V3d::ZERO,
        first: 0,
        hi: V3d::ZERO,
        count: 0,
    };
    nodes.push(blank);
    nodes.push(blank);
    nodes[me] = BNode {
        lo,
        first: first as u32,
        hi,
        count: 0,
    };
    let (l, r) = items.split_at_mut(mid);
    build_node(l, first, depth + 1, leaf_max, nodes, order);
    build_node(r, first + 1, depth + 1, leaf_max, nodes, order);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision::tree::build;
    use crate::intersection::line_triangle;

    /// Hostile vertices (NaN, ±∞, huge, all centroids equal) build a structure without a
    /// panic, and line hits are exactly the brute-force hits (R-LT-3: NaN is never a hit).
    #[test]
    fn hostile_vertices_build_and_match_brute_force() {
        let mut verts = Vec::new();
        let mut tris = Vec::new();
        for i in 0..200u16 {
            let x = f32::from(i) * 0.5;
            let bad = match i % 10 {
                0 => V3d::splat(f32::NAN),
                1 => V3d::new(f32::INFINITY, 0.0, 0.0),
                2 => V3d::new(3e38, -3e38, 0.0),
                _ => V3d::new(x, 0.0, 1.0),
            };
            let b = verts.len() as u16;
            verts.extend([bad, V3d::new(x, 0.0, 0.0), V3d::new(x, 1.0, 0.0)]);
            tris.push([b, b + 1, b + 2]);
            // 50 copies of one triangle: identical centroids.
            if i < 50 {
                tris.push([0, 1, 2]);
            }
        }
        let tree = build(&verts, &tris).unwrap();
        let acc = Accel::build(&tree, &verts, &tris).unwrap();
        let bounds = tree.split_bounds(&verts, &tris);
        let mut total = 0;
        for k in 0..40 {
            let (y, z) = (k as f32 * 0.03, 0.5 - k as f32 * 0.01);
            let x = k as f32 * 2.5;
            let (start, delta) = (V3d::new(x, y, z), V3d::new(-60.0, 0.0, 0.0));
            let ray = Ray::new(start, delta, 1e-3);
            let mut out = Vec::new();
            acc.line_hits(&tree, &bounds, &ray, -1e-5, 1.0 + 1e-5, &mut out);
            let mut got: Vec<usize> = out.iter().map(|h| acc.index(h.1)).collect();
            got.sort_unstable();
            let want: Vec<usize> = (0..tris.len())
                .filter(|&i| {
                    let t = tris[i].map(|j| verts[usize::from(j)]);
                    line_triangle(start, delta, t[0], t[1], t[2]).is_some()
                })
                .collect();
            assert_eq!(got, want, "ray at x = {x}");
            total += got.len();
        }
        assert!(total > 500, "{total} hits");
    }
}
