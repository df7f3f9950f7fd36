//! The structure behind sphere and box queries (`RpCollisionWorldForAllIntersections`,
//! `RpCollisionGeometryForAllIntersections` with a SPHERE, ATOMIC or BOX) on a prepared
//! [`super::CollisionWorld`] sector (not streamed; RenderWare has no equivalent).
//!
//! RenderWare reports a sector's sphere and box hits in the order of its collision-tree walk:
//! left child first, and ascending entry inside a leaf ([`super::tree::CollTree`]). This
//! structure keeps the triangles **in that order**, eight to a [`Packet`] (vertices and the
//! R-ST-2 unit normal lane by lane), and builds a 4-wide hierarchy that follows the tree's
//! own subtrees: each node and packet covers a contiguous range of slots, so a depth-first
//! walk that takes children left to right meets the hits already in callback order —
//! nothing is sorted, and the callback runs during the walk (the walk runs a few packets
//! ahead of their tests, `Region::walk`, and sphere hits are reported a small batch at a
//! time, `Region::sphere_walk`).
//!
//! A packet's eight sphere tests (R-ST-2 steps 1, 3 and 5, and with AVX steps 6 and 7) and
//! box rejections (R-BT-2) run lane by lane with the scalar tests' own operations in the
//! same order, so their answers are the scalar answers bit for bit wherever they decide; the
//! rest (without AVX, a sphere that passes step 3 with no vertex inside; a box that the
//! packet test cannot reject; any triangle with a non-finite value) goes through the scalar
//! test itself. Nodes are culled by the query's box and, for spheres, by a sphere–box
//! distance test with a wide margin (see `Region::sphere_walk`). With AVX the whole sphere
//! walk is compiled for AVX (`Region::for_sphere_avx`), so the packet test inlines into it.

use std::ops::ControlFlow;

use glam::{BVec4A, Vec4};
use rw_core::types::{BBox, Sphere, V3d};

use super::accel::Item;
use super::prefetch;
use crate::intersection::{bbox_triangle, sphere_triangle_with_normal};

/// Triangles in a packet (a leaf of the hierarchy).
const LANES: usize = 8;
/// A child lane that is a packet: bit 31 and the packet's index.
const LEAF: u32 = 1 << 31;
/// Packets a walk finds ahead of their tests (see `Region::walk`).
const QUEUE: usize = 24;
/// Sphere hits held before they are reported (see `Region::sphere_walk`).
const HIT_BATCH: usize = 56;

/// For each 8-bit lane mask, its set lanes in ascending order (the rest 0).
const COMPRESS: [[u8; LANES]; 256] = {
    let mut t = [[0u8; LANES]; 256];
    let mut m = 0;
    while m < 256 {
        let (mut l, mut k) = (0, 0);
        while l < LANES {
            if m & (1 << l) != 0 {
                t[m][k] = l as u8;
                k += 1;
            }
            l += 1;
        }
        m += 1;
    }
    t
};

/// Eight triangles lane by lane: `v[k][axis]` is vertex `k`'s coordinate, `n[axis]` the
/// unit normal of R-ST-2 step 2 ([`crate::intersection::sphere_triangle_normal`]).
#[derive(Debug, Clone, Copy)]
#[repr(C, align(32))]
struct Packet {
    v: [[[f32; LANES]; 3]; 3],
    n: [[f32; LANES]; 3],
}

/// A 4-wide node: per lane (child) its box and either a node index or a leaf ([`LEAF`]).
/// Unused lanes have NaN boxes, which no comparison overlaps.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
struct Node {
    lo: [Vec4; 3],
    hi: [Vec4; 3],
    child: [u32; 4],
    /// Every child is a packet: the walk queues them without the stack.
    packets: bool,
}

/// One triangle as given to [`Region::build`].
pub(super) struct Entry {
    /// Its index in the sector's triangle array.
    pub(super) index: u32,
    /// v0, v1, v2.
    pub(super) v: [V3d; 3],
    /// The R-ST-2 unit normal, `None` for a degenerate triangle.
    pub(super) normal: Option<V3d>,
}

/// The collision tree over the sorted entries during the build: the range `first..end`
/// and, unless it is small enough for one packet, its two halves.
struct Split {
    first: usize,
    end: usize,
    kids: Option<Box<[Split; 2]>>,
}

impl Split {
    /// The subtree of `paths[first..end]` (sorted) below depth `depth`: split where bit
    /// `31 − depth` turns to 1; a range whose paths all agree there goes one level down,
    /// and past the deepest level a range too big for a packet is halved.
    fn new(paths: &[u32], first: usize, end: usize, depth: u32) -> Split {
        let mut depth = depth;
        loop {
            if end - first <= LANES {
                return Split {
                    first,
                    end,
                    kids: None,
                };
            }
            let mid = if depth < 32 {
                let bit = 1u32 << (31 - depth);
                first + paths[first..end].partition_point(|p| p & bit == 0)
            } else {
                (first + end) / 2
            };
            if mid == first || mid == end {
                depth += 1;
                continue;
            }
            let next = depth.saturating_add(1);
            return Split {
                first,
                end,
                kids: Some(Box::new([
                    Split::new(paths, first, mid, next),
                    Split::new(paths, mid, end, next),
                ])),
            };
        }
    }
}

/// The sphere and box structure of one sector (see the module documentation).
#[derive(Debug, Clone)]
pub(crate) struct Region {
    nodes: Vec<Node>,
    root: u32,
    packets: Vec<Packet>,
    /// Per packet: the lanes in use (bits 0–7) and, of those, the lanes whose vertices and
    /// normal are all finite (bits 8–15), where the packet tests decide exactly.
    lanes: Vec<u16>,
    /// Per packet lane: the triangle's index in the sector.
    index: Vec<[u32; LANES]>,
}

/// A sphere's values for the packet test, one splat per lane.
struct SphereLanes {
    c: [f32; 3],
    r: f32,
    r2: f32,
}

impl SphereLanes {
    fn new(s: &Sphere) -> SphereLanes {
        SphereLanes {
            c: s.center.to_array(),
            r: s.radius,
            r2: s.radius * s.radius,
        }
    }
}

/// The distance a sphere hit reports (§3.2): R-ST-2's `distance / r`, 0 for `r = 0`.
#[inline]
pub(crate) fn reported_distance(s: &Sphere, distance: f32) -> f32 {
    if s.radius > 0.0 {
        distance / s.radius
    } else {
        0.0
    }
}

/// The packet test's answer: lanes passing R-ST-2 steps 1 and 3, lanes with a vertex inside
/// (step 5), and lanes that steps 6 or 7 separate (when the test ran them).
struct SphereTest {
    pass: u32,
    inside: u32,
    separated: Option<u32>,
}

/// R-ST-2 steps 1, 3 and 5 on a packet, four lanes at a time (SSE2), with the scalar test's
/// operations in its order (`Vec3::dot` is `(x + y) + z`).
#[allow(clippy::needless_range_loop)] // axis `a` of three vertices
fn sphere_lanes_sse(p: &Packet, q: &SphereLanes) -> SphereTest {
    let c = q.c.map(Vec4::splat);
    let (r, nr, r2) = (Vec4::splat(q.r), Vec4::splat(-q.r), Vec4::splat(q.r2));
    let mut t = SphereTest {
        pass: 0,
        inside: 0,
        separated: None,
    };
    for h in 0..2 {
        let at = |x: &[f32; LANES]| Vec4::from_slice(&x[4 * h..4 * h + 4]);
        let vc =
            p.v.map(|v| [at(&v[0]) - c[0], at(&v[1]) - c[1], at(&v[2]) - c[2]]);
        let n = [at(&p.n[0]), at(&p.n[1]), at(&p.n[2])];
        let mut out = BVec4A::FALSE;
        for a in 0..3 {
            let lo = vc[0][a].min(vc[1][a]).min(vc[2][a]);
            let hi = vc[0][a].max(vc[1][a]).max(vc[2][a]);
            out |= lo.cmpgt(r) | hi.cmplt(nr);
        }
        let d = vc[0][0] * n[0] + vc[0][1] * n[1] + vc[0][2] * n[2];
        let near = d.cmpge(nr) & d.cmple(r);
        let l2 = |v: &[Vec4; 3]| v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
        let inside = l2(&vc[0]).cmple(r2) | l2(&vc[1]).cmple(r2) | l2(&vc[2]).cmple(r2);
        t.pass |= (!out & near).bitmask() << (4 * h);
        t.inside |= inside.bitmask() << (4 * h);
    }
    t
}

/// [`sphere_lanes_sse`] eight lanes at a time (AVX; the same operations, no FMA).
///
/// # Safety
/// The CPU must have AVX.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
#[inline]
#[allow(unsafe_code, clippy::needless_range_loop)]
unsafe fn sphere_lanes_avx(p: &Packet, q: &SphereLanes) -> SphereTest {
    use std::arch::x86_64::*;
    let c = q.c.map(|x| _mm256_set1_ps(x));
    let (r, nr, r2) = (
        _mm256_set1_ps(q.r),
        _mm256_set1_ps(-q.r),
        _mm256_set1_ps(q.r2),
    );
    // Unaligned loads: `p.v.map` may copy the rows to the stack (unoptimised builds do),
    // where they are only 4-byte aligned; on the packet itself they cost the same.
    // SAFETY: `x` holds 8 f32.
    let ld = |x: &[f32; LANES]| unsafe { _mm256_loadu_ps(x.as_ptr()) };
    let vc = p.v.map(|v| {
        [
            _mm256_sub_ps(ld(&v[0]), c[0]),
            _mm256_sub_ps(ld(&v[1]), c[1]),
            _mm256_sub_ps(ld(&v[2]), c[2]),
        ]
    });
    let mut out = _mm256_setzero_ps();
    for a in 0..3 {
        let lo = _mm256_min_ps(_mm256_min_ps(vc[0][a], vc[1][a]), vc[2][a]);
        let hi = _mm256_max_ps(_mm256_max_ps(vc[0][a], vc[1][a]), vc[2][a]);
        out = _mm256_or_ps(out, _mm256_cmp_ps::<_CMP_GT_OQ>(lo, r));
        out = _mm256_or_ps(out, _mm256_cmp_ps::<_CMP_LT_OQ>(hi, nr));
    }
    let d = _mm256_add_ps(
        _mm256_add_ps(
            _mm256_mul_ps(vc[0][0], ld(&p.n[0])),
            _mm256_mul_ps(vc[0][1], ld(&p.n[1])),
        ),
        _mm256_mul_ps(vc[0][2], ld(&p.n[2])),
    );
    let near = _mm256_and_ps(
        _mm256_cmp_ps::<_CMP_GE_OQ>(d, nr),
        _mm256_cmp_ps::<_CMP_LE_OQ>(d, r),
    );
    let dot = |a: &[__m256; 3], b: &[__m256; 3]| {
        _mm256_add_ps(
            _mm256_add_ps(_mm256_mul_ps(a[0], b[0]), _mm256_mul_ps(a[1], b[1])),
            _mm256_mul_ps(a[2], b[2]),
        )
    };
    let le = |a, b| _mm256_cmp_ps::<_CMP_LE_OQ>(a, b);
    let gt = |a, b| _mm256_cmp_ps::<_CMP_GT_OQ>(a, b);
    let l2 = [
        dot(&vc[0], &vc[0]),
        dot(&vc[1], &vc[1]),
        dot(&vc[2], &vc[2]),
    ];
    let inside = _mm256_or_ps(_mm256_or_ps(le(l2[0], r2), le(l2[1], r2)), le(l2[2], r2));
    let pass = _mm256_andnot_ps(out, near);
    let mut t = SphereTest {
        pass: _mm256_movemask_ps(pass) as u32,
        inside: _mm256_movemask_ps(inside) as u32,
        separated: None,
    };
    if t.pass & !t.inside == 0 {
        return t;
    }
    // 6. Vertex-region separation from the nearest vertex k (ties to the lower index):
    // vc[k]·vc[j] > l2[k] for both others (a product of two values is the same either way
    // round, so each pair's dot is computed once).
    let d01 = dot(&vc[0], &vc[1]);
    let d12 = dot(&vc[1], &vc[2]);
    let d20 = dot(&vc[2], &vc[0]);
    let k0 = _mm256_and_ps(le(l2[0], l2[1]), le(l2[0], l2[2]));
    let k1 = _mm256_andnot_ps(k0, le(l2[1], l2[2]));
    let k2 = _mm256_andnot_ps(
        _mm256_or_ps(k0, k1),
        _mm256_castsi256_ps(_mm256_set1_epi32(-1)),
    );
    let s0 = _mm256_and_ps(gt(d01, l2[0]), gt(d20, l2[0]));
    let s1 = _mm256_and_ps(gt(d12, l2[1]), gt(d01, l2[1]));
    let s2 = _mm256_and_ps(gt(d20, l2[2]), gt(d12, l2[2]));
    let mut sep = _mm256_or_ps(
        _mm256_or_ps(_mm256_and_ps(k0, s0), _mm256_and_ps(k1, s1)),
        _mm256_and_ps(k2, s2),
    );
    let need = t.pass & !t.inside;
    let sep6 = _mm256_movemask_ps(sep) as u32;
    if need & !sep6 == 0 {
        t.separated = Some(sep6);
        return t;
    }
    // 7. Edge separation, each edge (a, b) with the third vertex; an edge of zero length
    // (`ee <= 0`) is skipped.
    for (a, b, third) in [(0, 1, 2), (1, 2, 0), (2, 0, 1)] {
        let e = [
            _mm256_sub_ps(vc[b][0], vc[a][0]),
            _mm256_sub_ps(vc[b][1], vc[a][1]),
            _mm256_sub_ps(vc[b][2], vc[a][2]),
        ];
        let ee = dot(&e, &e);
        let f = _mm256_div_ps(dot(&vc[a], &e), ee);
        let w = [
            _mm256_sub_ps(vc[a][0], _mm256_mul_ps(e[0], f)),
            _mm256_sub_ps(vc[a][1], _mm256_mul_ps(e[1], f)),
            _mm256_sub_ps(vc[a][2], _mm256_mul_ps(e[2], f)),
        ];
        let w2 = dot(&w, &w);
        let edge = _mm256_and_ps(
            gt(w2, r2),
            _mm256_cmp_ps::<_CMP_LT_OQ>(w2, dot(&w, &vc[third])),
        );
        let skip = le(ee, _mm256_setzero_ps());
        sep = _mm256_or_ps(sep, _mm256_andnot_ps(skip, edge));
    }
    t.separated = Some(_mm256_movemask_ps(sep) as u32);
    t
}

/// Whether [`sphere_lanes_avx`] can run here.
fn avx() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        is_x86_feature_detected!("avx")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

impl Region {
    /// The structure over `entries`, given in RenderWare's sphere/box callback order, with
    /// each entry's leaf path in the collision tree (bit `31 − k`: right child at depth `k`;
    /// the entries are sorted on it). The hierarchy follows the tree: a subtree of at most
    /// [`LANES`] triangles becomes one packet, and each node takes the four grandchildren of
    /// a split, so every node and packet covers a contiguous range of slots and stays as
    /// compact as the tree's own cells.
    pub(super) fn build(entries: &[Entry], paths: &[u32]) -> Region {
        let mut r = Region {
            nodes: Vec::new(),
            root: 0,
            packets: Vec::new(),
            lanes: Vec::new(),
            index: Vec::new(),
        };
        if entries.is_empty() {
            return r;
        }
        let tree = Split::new(paths, 0, entries.len(), 0);
        let (_, root) = r.emit(&tree, entries);
        r.root = match root {
            c if c & LEAF != 0 => {
                // A single packet: give it a node of its own.
                let (lo, hi) = r.packet_box(entries, &tree);
                r.node(&[(lo, hi, c)])
            }
            c => c,
        };
        r
    }

    /// Appends the packet or node for `t`; returns its box and child code.
    fn emit(&mut self, t: &Split, entries: &[Entry]) -> ((V3d, V3d), u32) {
        match &t.kids {
            None => {
                let b = self.packet_box(entries, t);
                let code = LEAF | self.packets.len() as u32;
                self.packet(&entries[t.first..t.end]);
                (b, code)
            }
            Some(kids) => {
                let mut lanes = Vec::with_capacity(4);
                for k in kids.iter() {
                    match &k.kids {
                        Some(g) => lanes.extend(g.iter()),
                        None => lanes.push(k),
                    }
                }
                let mut children = Vec::with_capacity(4);
                for c in lanes {
                    let ((lo, hi), code) = self.emit(c, entries);
                    children.push((lo, hi, code));
                }
                let (mut lo, mut hi) = (V3d::INFINITY, V3d::NEG_INFINITY);
                for &(clo, chi, _) in &children {
                    lo = lo.min(clo);
                    hi = hi.max(chi);
                }
                ((lo, hi), self.node(&children))
            }
        }
    }

    /// The box of `t`'s triangles (a NaN coordinate makes its axis unbounded, [`Item::new`]).
    fn packet_box(&self, entries: &[Entry], t: &Split) -> (V3d, V3d) {
        let (mut lo, mut hi) = (V3d::INFINITY, V3d::NEG_INFINITY);
        for e in &entries[t.first..t.end] {
            let it = Item::new(e.v, 0);
            lo = lo.min(it.lo);
            hi = hi.max(it.hi);
        }
        (lo, hi)
    }

    /// Appends a node over `children` (at most four: box and child code); returns its index.
    fn node(&mut self, children: &[(V3d, V3d, u32)]) -> u32 {
        let mut n = Node {
            lo: [Vec4::NAN; 3],
            hi: [Vec4::NAN; 3],
            child: [0; 4],
            packets: children.iter().all(|c| c.2 & LEAF != 0),
        };
        for (l, &(clo, chi, c)) in children.iter().enumerate() {
            for a in 0..3 {
                n.lo[a][l] = clo[a];
                n.hi[a][l] = chi[a];
            }
            n.child[l] = c;
        }
        self.nodes.push(n);
        self.nodes.len() as u32 - 1
    }

    /// Appends a packet of up to [`LANES`] triangles.
    fn packet(&mut self, chunk: &[Entry]) {
        let mut p = Packet {
            v: [[[0.0; LANES]; 3]; 3],
            n: [[f32::NAN; LANES]; 3],
        };
        let mut bits = 0u16;
        let mut index = [0u32; LANES];
        for (l, e) in chunk.iter().enumerate() {
            for k in 0..3 {
                for a in 0..3 {
                    p.v[k][a][l] = e.v[k][a];
                }
            }
            let n = e.normal.unwrap_or(V3d::NAN);
            for a in 0..3 {
                p.n[a][l] = n[a];
            }
            bits |= 1 << l;
            if e.v.iter().all(|v| v.is_finite()) && n.is_finite() {
                bits |= 0x100 << l;
            }
            index[l] = e.index;
        }
        self.packets.push(p);
        self.lanes.push(bits);
        self.index.push(index);
    }

    /// Calls `leaf(packet)` for every leaf whose box overlaps `inf..sup` (faces included)
    /// and passes `keep`, in slot order; stops at `Break`. `keep(lo, hi)` gets a node's four
    /// child boxes lane by lane and returns the lanes to keep.
    ///
    /// The walk runs ahead of the tests: packets found go into a queue (in slot order) and
    /// are asked for from memory at once; `leaf` runs on them when the queue is full or the
    /// walk ends, so their data has had the rest of the walk to arrive.
    #[inline]
    fn walk(
        &self,
        inf: V3d,
        sup: V3d,
        keep: impl Fn(&[Vec4; 3], &[Vec4; 3]) -> u32,
        mut leaf: impl FnMut(usize) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        if self.nodes.is_empty() {
            return ControlFlow::Continue(());
        }
        let (i, s) = (
            inf.to_array().map(Vec4::splat),
            sup.to_array().map(Vec4::splat),
        );
        // Child codes: nodes and packets, popped left to right. A walk holds at most three
        // siblings a level plus one: the tree is at most 19 nodes deep (32 path bits, then
        // halving a leaf of up to 239 triangles, two levels a node).
        let mut stack = [0u32; 64];
        stack[0] = self.root;
        let mut sp = 1usize;
        // Packets found, not yet tested; room for one node's four past `QUEUE`.
        let mut queue = [0u32; QUEUE + 4];
        let mut q = 0usize;
        loop {
            let done = sp == 0;
            if !done {
                sp -= 1;
                let code = stack[sp];
                if code & LEAF != 0 {
                    let pi = code & !LEAF;
                    self.prefetch(pi as usize);
                    queue[q] = pi;
                    q += 1;
                } else {
                    let n = &self.nodes[code as usize];
                    let mut hit: BVec4A = n.lo[0].cmple(s[0]) & n.hi[0].cmpge(i[0]);
                    hit &= n.lo[1].cmple(s[1]) & n.hi[1].cmpge(i[1]);
                    hit &= n.lo[2].cmple(s[2]) & n.hi[2].cmpge(i[2]);
                    let mut mask = hit.bitmask();
                    if mask == 0 {
                        continue;
                    }
                    mask &= keep(&n.lo, &n.hi);
                    if n.packets {
                        // Left to right: slot order.
                        while mask != 0 {
                            let l = mask.trailing_zeros() as usize;
                            mask &= mask - 1;
                            let pi = n.child[l] & !LEAF;
                            self.prefetch(pi as usize);
                            queue[q] = pi;
                            q += 1;
                        }
                    } else {
                        // Right to left, so that the leftmost is walked next (and fetched
                        // ahead).
                        while mask != 0 && sp < stack.len() {
                            let l = 31 - mask.leading_zeros();
                            mask &= !(1 << l);
                            let c = n.child[l as usize];
                            if c & LEAF == 0 {
                                prefetch(self.nodes.get(c as usize));
                            }
                            stack[sp] = c;
                            sp += 1;
                        }
                        continue;
                    }
                }
            }
            // One place runs the tests (so that `leaf` inlines): a full queue, or the rest
            // at the end.
            if q >= QUEUE || done {
                for &pi in &queue[..q] {
                    leaf(pi as usize)?;
                }
                q = 0;
            }
            if done {
                break;
            }
        }
        ControlFlow::Continue(())
    }

    /// Asks the CPU to bring packet `pi` into the cache.
    #[inline(always)]
    fn prefetch(&self, pi: usize) {
        prefetch(self.packets.get(pi));
    }

    /// Lane `l` of packet `pi`: the triangle's index in the sector, its vertices and its
    /// R-ST-2 unit normal (NaN for a degenerate triangle).
    #[inline]
    fn lane(&self, pi: usize, l: usize) -> (usize, [V3d; 3], V3d) {
        let l = l % LANES;
        let p = &self.packets[pi];
        let v = |k: usize| V3d::new(p.v[k][0][l], p.v[k][1][l], p.v[k][2][l]);
        let n = V3d::new(p.n[0][l], p.n[1][l], p.n[2][l]);
        (self.index[pi][l] as usize, [v(0), v(1), v(2)], n)
    }

    /// Every triangle the sphere hits (`RtIntersectionSphereTriangle`, R-ST-2), in callback
    /// order: `f(index, vertices, normal, distance)` with the distance a hit reports
    /// ([`reported_distance`]); `cube` is the sphere's padded bounding cube.
    pub(crate) fn for_sphere(
        &self,
        s: &Sphere,
        cube: &BBox,
        f: impl FnMut(usize, &[V3d; 3], V3d, f32) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        self.for_sphere_lanes(s, cube, avx(), f)
    }

    /// [`Region::for_sphere`] with the AVX packet test (`use_avx`, which the CPU must
    /// have) or the SSE2 one.
    fn for_sphere_lanes(
        &self,
        s: &Sphere,
        cube: &BBox,
        use_avx: bool,
        f: impl FnMut(usize, &[V3d; 3], V3d, f32) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        #[cfg(target_arch = "x86_64")]
        if use_avx && avx() {
            // SAFETY: the CPU has AVX (checked just above).
            #[allow(unsafe_code)]
            return unsafe { self.for_sphere_avx(s, cube, f) };
        }
        let q = SphereLanes::new(s);
        self.sphere_walk(s, cube, f, |p| sphere_lanes_sse(p, &q))
    }

    /// [`Region::for_sphere`] compiled for AVX as a whole, so that the packet test inlines
    /// into the walk.
    ///
    /// # Safety
    /// The CPU must have AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    #[allow(unsafe_code)]
    unsafe fn for_sphere_avx(
        &self,
        s: &Sphere,
        cube: &BBox,
        f: impl FnMut(usize, &[V3d; 3], V3d, f32) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        let q = SphereLanes::new(s);
        // SAFETY: this function runs only where the CPU has AVX.
        self.sphere_walk(s, cube, f, |p| unsafe { sphere_lanes_avx(p, &q) })
    }

    /// The walk of [`Region::for_sphere`] with a packet test (`test`).
    #[inline(always)]
    fn sphere_walk(
        &self,
        s: &Sphere,
        cube: &BBox,
        mut f: impl FnMut(usize, &[V3d; 3], V3d, f32) -> ControlFlow<()>,
        test: impl Fn(&Packet) -> SphereTest,
    ) -> ControlFlow<()> {
        let c = s.center.to_array().map(Vec4::splat);
        // Children whose box is farther from the centre than the cube's half side, with a
        // margin of 1e-4 of the squared distance to the box's farthest corner: far beyond
        // any rounding of R-ST-2 (whose terms are products of `v − c`), so no triangle it
        // accepts is dropped.
        let h = (cube.sup - cube.inf) * 0.5;
        let reach = Vec4::splat(h.max_element() * h.max_element());
        let keep = |lo: &[Vec4; 3], hi: &[Vec4; 3]| {
            let (mut near, mut far) = (Vec4::ZERO, Vec4::ZERO);
            for a in 0..3 {
                let (l, u) = (lo[a] - c[a], c[a] - hi[a]);
                let d = l.max(u).max(Vec4::ZERO);
                let f = l.abs().max(u.abs());
                near += d * d;
                far += f * f;
            }
            (!near.cmpgt(reach + far * 1e-4)).bitmask()
        };
        // Hits wait in `slots` (packet × 8 + lane, in callback order) and are reported in
        // batches: appending a packet's hits takes no branch per hit, and the one loop that
        // reports them runs long, so its exit is mispredicted once a batch rather than once
        // a packet.
        let mut slots = [0u32; HIT_BATCH + LANES];
        let mut n = 0usize;
        self.walk(cube.inf, cube.sup, keep, |pi| {
            let p = &self.packets[pi];
            let lanes = u32::from(self.lanes[pi]);
            let t = test(p);
            let (live, exact) = (lanes & 0xFF, lanes >> 8);
            // Exact lanes are rejected unless they pass steps 1 and 3; they are hits when a
            // vertex is inside or, if the test ran steps 6–7, when those do not separate;
            // otherwise (no steps 6–7) undecided. Undecided and inexact lanes go to the
            // scalar test.
            let (hit, undecided) = match t.separated {
                Some(sep) => (t.pass & (t.inside | !sep), 0),
                None => (t.pass & t.inside, t.pass & !t.inside),
            };
            let hit = hit & exact;
            let slow = live & (undecided | !exact);
            let base = (pi as u32) << 3;
            if slow == 0 {
                // All eight written, the first `count_ones` kept (`n ≤ HIT_BATCH` here).
                for (d, &l) in slots[n..n + LANES].iter_mut().zip(&COMPRESS[hit as usize]) {
                    *d = base | u32::from(l);
                }
                n += hit.count_ones() as usize;
            } else {
                let mut todo = live & (hit | slow);
                while todo != 0 {
                    let l = todo.trailing_zeros();
                    todo &= todo - 1;
                    let take = hit & (1 << l) != 0 || {
                        let (_, v, nh) = self.lane(pi, l as usize);
                        let nh = (!nh.x.is_nan()).then_some(nh);
                        sphere_triangle_with_normal(s, &v, nh).is_some()
                    };
                    slots[n] = base | l;
                    n += usize::from(take);
                }
            }
            if n > HIT_BATCH {
                self.report_sphere_hits(s, &slots[..n], &mut f)?;
                n = 0;
            }
            ControlFlow::Continue(())
        })?;
        self.report_sphere_hits(s, &slots[..n], &mut f)
    }

    /// Reports the sphere hits in `slots` (packet × 8 + lane): `f(index, vertices, normal,
    /// distance)` with the outputs of R-ST-2 step 4, computed as the scalar test computes
    /// them (the normal is step 2's, `d = (v0 − c)·n`, the distance [`reported_distance`]
    /// of `−d`).
    #[inline(always)]
    fn report_sphere_hits(
        &self,
        s: &Sphere,
        slots: &[u32],
        f: &mut impl FnMut(usize, &[V3d; 3], V3d, f32) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        for &slot in slots {
            let (pi, l) = ((slot >> 3) as usize, (slot & 7) as usize);
            let (index, v, nh) = self.lane(pi, l);
            let d = (v[0] - s.center).dot(nh);
            f(index, &v, nh, reported_distance(s, -d))?;
        }
        ControlFlow::Continue(())
    }

    /// Every triangle the box meets (`RtIntersectionBBoxTriangle`, R-BT-1..3), in callback
    /// order: `f(index, vertices)`.
    pub(crate) fn for_box(
        &self,
        b: &BBox,
        mut f: impl FnMut(usize, &[V3d; 3]) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        let inf = b.inf.to_array().map(Vec4::splat);
        let sup = b.sup.to_array().map(Vec4::splat);
        self.walk(
            b.inf,
            b.sup,
            |_, _| 0xF,
            |pi| {
                let p = &self.packets[pi];
                let lanes = u32::from(self.lanes[pi]);
                // R-BT-2: all three vertices outside one face plane. (No vertex is then
                // inside, so R-BT-1 cannot accept first.)
                let mut out = 0u32;
                for h in 0..2 {
                    let at = |x: &[f32; LANES]| Vec4::from_slice(&x[4 * h..4 * h + 4]);
                    let mut o = BVec4A::FALSE;
                    for a in 0..3 {
                        let (v0, v1, v2) = (at(&p.v[0][a]), at(&p.v[1][a]), at(&p.v[2][a]));
                        let lo = v0.min(v1).min(v2);
                        let hi = v0.max(v1).max(v2);
                        o |= hi.cmplt(inf[a]) | lo.cmpgt(sup[a]);
                    }
                    out |= o.bitmask() << (4 * h);
                }
                let mut todo = (lanes & 0xFF) & !((lanes >> 8) & out);
                while todo != 0 {
                    let l = todo.trailing_zeros() as usize;
                    todo &= todo - 1;
                    let (index, v, _) = self.lane(pi, l);
                    if bbox_triangle(b, v[0], v[1], v[2]) {
                        f(index, &v)?;
                    }
                }
                ControlFlow::Continue(())
            },
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision::accel::Accel;
    use crate::collision::tree::{build, CollTree};
    use crate::intersection::sphere_triangle;

    /// A bumpy 30 × 30 grid with NaN vertices, degenerate triangles and huge coordinates.
    fn hostile_grid() -> (Vec<V3d>, Vec<[u16; 3]>) {
        let mut verts = Vec::new();
        let mut tris = Vec::new();
        for i in 0..30u16 {
            for j in 0..30u16 {
                let (x, z) = (f32::from(i), f32::from(j));
                let y = match (i + j) % 97 {
                    5 => f32::NAN,
                    40 => f32::INFINITY,
                    _ => ((x * 0.7).sin() + (z * 0.3).cos()) * 0.5,
                };
                verts.push(V3d::new(x, y, z));
            }
        }
        verts.push(V3d::new(3e38, -3e38, 1.0));
        let far = verts.len() as u16 - 1;
        for i in 0..29u16 {
            for j in 0..29u16 {
                let a = i * 30 + j;
                tris.push([a, a + 1, a + 30]);
                tris.push([a + 1, a + 31, a + 30]);
                if (i * j) % 13 == 1 {
                    tris.push([a, a, a + 1]); // degenerate
                }
                if (i * j) % 17 == 3 {
                    tris.push([a, far, a + 1]); // huge
                }
            }
        }
        (verts, tris)
    }

    /// The plain tree walk's hits (left child first, ascending entry) with `test`.
    fn plain<T>(
        tree: &CollTree,
        verts: &[V3d],
        tris: &[[u16; 3]],
        cube: &BBox,
        mut test: impl FnMut(&[V3d; 3]) -> Option<T>,
    ) -> Vec<(usize, T)> {
        let mut out = Vec::new();
        tree.for_leaves_in_bbox(cube, |first, count| {
            for e in first..first + count {
                let i = tree.entry(e);
                let v = tris[i].map(|k| verts[usize::from(k)]);
                if let Some(t) = test(&v) {
                    out.push((i, t));
                }
            }
            true
        });
        out
    }

    fn spheres() -> Vec<Sphere> {
        let mut v: Vec<Sphere> = (0..300)
            .map(|k| {
                let kf = k as f32;
                Sphere {
                    center: V3d::new(
                        (kf * 0.37) % 29.0,
                        (kf * 0.11) % 1.5 - 0.5,
                        (kf * 0.73) % 29.0,
                    ),
                    radius: 0.25 + (kf * 0.13) % 3.0,
                }
            })
            .collect();
        // Exactly tangent to the corner vertex (0, 0.5, 0) from below (R-ST-4, step 5).
        v.push(Sphere {
            center: V3d::new(0.0, -0.5, 0.0),
            radius: 1.0,
        });
        // Radius 0 on a vertex, and one sphere over everything.
        v.push(Sphere {
            center: V3d::new(3.0, ((3.0f32 * 0.7).sin() + 1.0) * 0.5, 0.0),
            radius: 0.0,
        });
        v.push(Sphere {
            center: V3d::new(15.0, 0.0, 15.0),
            radius: 40.0,
        });
        v
    }

    fn cube(s: &Sphere) -> BBox {
        let r = s.radius * 1.001 + 1e-6;
        BBox {
            sup: s.center + V3d::splat(r),
            inf: s.center - V3d::splat(r),
        }
    }

    /// The region reports exactly the plain walk's sphere hits with the scalar test: the same
    /// triangles in the same order with the same normal and distance bits (hostile vertices,
    /// degenerate triangles and tangency included), with the SSE2 and the AVX packet test.
    #[test]
    fn sphere_hits_are_the_plain_walk_bit_for_bit() {
        let (verts, tris) = hostile_grid();
        let tree = build(&verts, &tris).unwrap();
        let region = Accel::build(&tree, &verts, &tris).unwrap().region().clone();
        let bits = |n: V3d, d: f32| (n.to_array().map(f32::to_bits), d.to_bits());
        let mut total = 0;
        for s in &spheres() {
            let cube = cube(s);
            // What the plain query reports: the hit's normal and distance / r (§3.2).
            let want = plain(&tree, &verts, &tris, &cube, |v| {
                sphere_triangle(s, v[0], v[1], v[2]).map(|h| {
                    let d = if s.radius > 0.0 {
                        h.distance / s.radius
                    } else {
                        0.0
                    };
                    bits(h.normal, d)
                })
            });
            for use_avx in [false, true] {
                let mut got = Vec::new();
                let _ = region.for_sphere_lanes(s, &cube, use_avx, |i, v, n, d| {
                    assert_eq!(v, &tris[i].map(|k| verts[usize::from(k)]));
                    got.push((i, bits(n, d)));
                    ControlFlow::Continue(())
                });
                assert_eq!(got, want, "sphere {s:?}, AVX {use_avx}");
                total += got.len();
            }
        }
        assert!(total > 10_000, "{total} hits");
    }

    /// The SSE2 and AVX packet tests agree bit for bit on every packet, NaN and ∞ lanes
    /// included, and the AVX test's steps 6–7 decide as the scalar test does.
    #[test]
    fn packet_tests_agree() {
        if !avx() {
            return;
        }
        let (verts, tris) = hostile_grid();
        let tree = build(&verts, &tris).unwrap();
        let region = Accel::build(&tree, &verts, &tris).unwrap().region().clone();
        let mut reached = 0;
        for s in &spheres() {
            let q = SphereLanes::new(s);
            for (pi, p) in region.packets.iter().enumerate() {
                let a = sphere_lanes_sse(p, &q);
                #[allow(unsafe_code)]
                // SAFETY: checked above.
                let b = unsafe { sphere_lanes_avx(p, &q) };
                assert_eq!((a.pass, a.inside), (b.pass, b.inside));
                // Steps 6 and 7 as the scalar test runs them, on lanes that reach them.
                if let Some(sep) = b.separated {
                    for l in 0..LANES {
                        let (finite, reach) = (
                            region.lanes[pi] >> 8 & (1 << l) != 0,
                            b.pass & !b.inside & (1 << l) != 0,
                        );
                        if finite && reach {
                            let (_, v, nh) = region.lane(pi, l);
                            let scalar = sphere_triangle_with_normal(s, &v, Some(nh)).is_some();
                            assert_eq!(sep & (1 << l) == 0, scalar, "sphere {s:?}, lane {l}");
                            reached += 1;
                        }
                    }
                }
            }
        }
        assert!(reached > 1000, "{reached} lanes reached steps 6-7");
    }

    /// The same for boxes, with the scalar box test.
    #[test]
    fn box_hits_are_the_plain_walk() {
        let (verts, tris) = hostile_grid();
        let tree = build(&verts, &tris).unwrap();
        let region = Accel::build(&tree, &verts, &tris).unwrap().region().clone();
        let mut total = 0;
        for s in &spheres() {
            let b = BBox {
                sup: s.center + V3d::new(s.radius, 0.3, s.radius * 0.5),
                inf: s.center - V3d::new(s.radius * 0.5, 0.3, s.radius),
            };
            let want = plain(&tree, &verts, &tris, &b, |v| {
                bbox_triangle(&b, v[0], v[1], v[2]).then_some(())
            });
            let mut got = Vec::new();
            let _ = region.for_box(&b, |i, _| {
                got.push((i, ()));
                ControlFlow::Continue(())
            });
            assert_eq!(got, want, "box {b:?}");
            total += got.len();
        }
        assert!(total > 2000, "{total} hits");
    }

    /// `Break` from the callback stops the walk at once, in the first batch of hits or in a
    /// later one.
    #[test]
    fn break_stops_the_walk() {
        let (verts, tris) = hostile_grid();
        let tree = build(&verts, &tris).unwrap();
        let region = Accel::build(&tree, &verts, &tris).unwrap().region().clone();
        let s = Sphere {
            center: V3d::new(15.0, 0.0, 15.0),
            radius: 40.0,
        };
        for stop in [1, 7, HIT_BATCH, HIT_BATCH + 3, 5 * HIT_BATCH] {
            let mut calls = 0;
            let flow = region.for_sphere(&s, &cube(&s), |_, _, _, _| {
                calls += 1;
                if calls == stop {
                    ControlFlow::Break(())
                } else {
                    ControlFlow::Continue(())
                }
            });
            assert!(flow.is_break());
            assert_eq!(calls, stop);
        }
    }
}
