//! A world-wide acceleration structure for line queries
//! (`RpCollisionWorldForAllIntersections` with a LINE, and the first hit along a line) on a
//! prepared [`super::CollisionWorld`] (not streamed; RenderWare has no equivalent).
//!
//! One binned-SAH BVH over the triangles of **every** sector with a valid collision tree,
//! so that a line walks one hierarchy instead of one per sector on its path, collapsed into
//! 8-wide nodes whose child boxes are stored lane by lane (struct of arrays), so that one
//! node's eight slab tests are a handful of 8-lane (AVX) or two 4-lane (SSE2) operations;
//! first-hit traversal visits
//! children nearest entry first with a shrinking far clip. Each leaf holds at most four
//! triangles as a [`Packet`] (`v0`, `v1 − v0`, `v2 − v0` lane by lane, the same values the
//! per-sector [`Accel`] holds) tested by one four-lane `RtIntersectionLineTriangle`. Per
//! slot it keeps the owner: sector and slot in that sector's [`Accel`]. The structure only
//! *finds* triangles; `query.rs` puts them in RenderWare's callback order (sector order of
//! the world walk, then the sector's [`Accel`] line key) and keeps the per-sector path
//! wherever that order cannot be settled cheaply (ties at the nearest distance of a
//! first-hit query).

use glam::Vec4;
use rw_core::types::{BBox, V3d};

use super::accel::{build_bvh, Accel, Item, Mesh, WNode};
use super::prefetch;
use crate::intersection::{RTINTSECEDGEEPS, RTINTSECEPSILON};

/// Children of a node.
const W: usize = 8;

/// An 8-wide node: per lane (child) its box, and either a child node (`count == 0`) or a
/// leaf of `count` triangles, [`Packet`] `child`. Lanes `n..8` are unused.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(32))]
struct QNode {
    lo: [[f32; W]; 3],
    hi: [[f32; W]; 3],
    child: [u32; W],
    count: [u8; W],
    n: u8,
    /// Bit `i` set when lane `i` is a leaf.
    leaves: u8,
}

impl QNode {
    const EMPTY: QNode = QNode {
        lo: [[0.0; W]; 3],
        hi: [[0.0; W]; 3],
        child: [0; W],
        count: [0; W],
        n: 0,
        leaves: 0,
    };

    /// Bit `i` set for each used lane.
    #[inline]
    fn used(&self) -> u32 {
        (1u32 << self.n) - 1
    }
}

/// A line prepared for the nodes' slab tests: `start + t·delta`, boxes grown by `pad`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SlabRay {
    /// The line's start and direction (what the triangle test takes).
    pub(crate) start: V3d,
    pub(crate) delta: V3d,
    /// Per axis: `start + pad`, `start − pad`, `1/delta`.
    lo_org: [f32; 3],
    hi_org: [f32; 3],
    inv: [f32; 3],
    /// Whether the CPU runs [`slab_avx`].
    avx: bool,
}

impl SlabRay {
    pub(crate) fn new(start: V3d, delta: V3d, pad: f32) -> SlabRay {
        let inv = V3d::ONE / delta;
        let lo = start + V3d::splat(pad);
        let hi = start - V3d::splat(pad);
        SlabRay {
            start,
            delta,
            lo_org: lo.to_array(),
            hi_org: hi.to_array(),
            inv: inv.to_array(),
            avx: avx(),
        }
    }
}

/// Whether this CPU runs [`slab_avx`].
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

/// The lanes of `q` whose grown boxes the line meets within `[t0, t1]` (bit mask) and
/// their entry parameters, four lanes at a time (SSE2). As in the per-sector slab test, an
/// axis with delta 0 gives ±∞ or, for a start exactly on a grown plane, NaN (a miss), which
/// loses no hit because the padding exceeds the triangle test's tolerance.
#[allow(clippy::needless_range_loop)] // axis `a` of both corners
fn slab_sse(r: &SlabRay, q: &QNode, t0: f32, t1: f32) -> (u32, [f32; W]) {
    let mut mask = 0;
    let mut entry = [0.0; W];
    for h in 0..2 {
        let at = |x: &[f32; W]| Vec4::from_slice(&x[4 * h..4 * h + 4]);
        let mut e = Vec4::splat(t0);
        let mut x = Vec4::splat(t1);
        for a in 0..3 {
            let inv = Vec4::splat(r.inv[a]);
            let p = (at(&q.lo[a]) - Vec4::splat(r.lo_org[a])) * inv;
            let s = (at(&q.hi[a]) - Vec4::splat(r.hi_org[a])) * inv;
            e = e.max(p.min(s));
            x = x.min(p.max(s));
        }
        mask |= e.cmple(x).bitmask() << (4 * h);
        e.write_to_slice(&mut entry[4 * h..4 * h + 4]);
    }
    (mask & q.used(), entry)
}

/// [`slab_sse`] eight lanes at a time (AVX: the same operations).
///
/// # Safety
/// The CPU must have AVX.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
#[inline]
#[allow(unsafe_code, clippy::needless_range_loop)]
unsafe fn slab_avx(r: &SlabRay, q: &QNode, t0: f32, t1: f32) -> (u32, [f32; W]) {
    use std::arch::x86_64::*;
    // Unaligned loads (the same cost on aligned rows), so that no copy of a row can fault.
    // SAFETY: `x` holds 8 f32.
    let ld = |x: &[f32; W]| unsafe { _mm256_loadu_ps(x.as_ptr()) };
    let mut e = _mm256_set1_ps(t0);
    let mut x = _mm256_set1_ps(t1);
    for a in 0..3 {
        let inv = _mm256_set1_ps(r.inv[a]);
        let p = _mm256_mul_ps(
            _mm256_sub_ps(ld(&q.lo[a]), _mm256_set1_ps(r.lo_org[a])),
            inv,
        );
        let s = _mm256_mul_ps(
            _mm256_sub_ps(ld(&q.hi[a]), _mm256_set1_ps(r.hi_org[a])),
            inv,
        );
        // `Vec4::min`/`max` are `minps`/`maxps` (second operand on NaN): the same here.
        e = _mm256_max_ps(e, _mm256_min_ps(p, s));
        x = _mm256_min_ps(x, _mm256_max_ps(p, s));
    }
    let mask = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(e, x)) as u32;
    let mut entry = [0.0; W];
    // SAFETY: `entry` holds 8 f32.
    unsafe { _mm256_storeu_ps(entry.as_mut_ptr(), e) };
    (mask & q.used(), entry)
}

/// The triangles of one leaf (at most four) lane by lane for the line test: per axis
/// `v0`, `v1 − v0`, `v2 − v0`; unused lanes are zero (a zero determinant, never a hit).
#[derive(Debug, Clone, Copy)]
#[repr(C, align(16))]
struct Packet {
    v0: [Vec4; 3],
    e1: [Vec4; 3],
    e2: [Vec4; 3],
    /// First slot of the leaf (`4 ×` its index).
    first: u32,
    /// Number of triangles (lanes used).
    count: u32,
}

impl Packet {
    fn new(edges: &[[V3d; 3]], first: u32, count: u32) -> Packet {
        let mut p = Packet {
            v0: [Vec4::ZERO; 3],
            e1: [Vec4::ZERO; 3],
            e2: [Vec4::ZERO; 3],
            first,
            count,
        };
        for j in 0..count as usize {
            let [v0, e1, e2] = edges[first as usize + j];
            for a in 0..3 {
                p.v0[a][j] = v0[a];
                p.e1[a][j] = e1[a];
                p.e2[a][j] = e2[a];
            }
        }
        p
    }

    /// [`line_triangle_edges`] (`RtIntersectionLineTriangle`) on the four lanes at once:
    /// the same operations in the same order per lane (IEEE single precision, no fused
    /// multiply-add), so the same answers bit for bit. Returns the mask of lanes hit and the
    /// distances.
    #[inline]
    fn line_test(&self, start: V3d, delta: V3d) -> (u32, Vec4) {
        let [dx, dy, dz] = [0, 1, 2].map(|a| Vec4::splat(delta[a]));
        let [e1x, e1y, e1z] = self.e1;
        let [e2x, e2y, e2z] = self.e2;
        // p = delta × e2
        let px = dy * e2z - e2y * dz;
        let py = dz * e2x - e2z * dx;
        let pz = dx * e2y - e2x * dy;
        let det = e1x * px + e1y * py + e1z * pz;
        let mut ok = det.cmpgt(Vec4::splat(RTINTSECEPSILON));
        let lo = -det * Vec4::splat(RTINTSECEDGEEPS);
        let hi = det - lo;
        let tx = Vec4::splat(start.x) - self.v0[0];
        let ty = Vec4::splat(start.y) - self.v0[1];
        let tz = Vec4::splat(start.z) - self.v0[2];
        let u = tx * px + ty * py + tz * pz;
        ok &= u.cmpge(lo) & u.cmple(hi);
        // q = t × e1
        let qx = ty * e1z - e1y * tz;
        let qy = tz * e1x - e1z * tx;
        let qz = tx * e1y - e1x * ty;
        let v = dx * qx + dy * qy + dz * qz;
        ok &= v.cmpge(lo) & (u + v).cmple(hi);
        let tt = e2x * qx + e2y * qy + e2z * qz;
        ok &= tt.cmpge(lo) & tt.cmple(hi);
        (ok.bitmask() & ((1u32 << self.count) - 1), tt / det)
    }
}

fn surface(n: &WNode) -> f32 {
    let d = (n.hi() - n.lo()).max(glam::Vec3A::ZERO);
    d.x * d.y + d.y * d.z + d.z * d.x
}

/// Collapses binary node `b` (and its subtree) into 8-wide nodes appended to `out`: the
/// inner child with the largest surface is opened until there are eight children.
fn collapse(
    bin: &[WNode],
    b: u32,
    edges: &[[V3d; 3]],
    out: &mut Vec<QNode>,
    packets: &mut Vec<Packet>,
    src: &mut Vec<u32>,
) -> u32 {
    let me = out.len();
    out.push(QNode::EMPTY);
    let n = &bin[b as usize];
    let mut kids = [b; W];
    let mut k = 1;
    if n.count() == 0 {
        kids[0] = n.first();
        kids[1] = n.first() + 1;
        k = 2;
        while k < W {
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
            // Leaf `k` gets slots 4k.. (so that its slots follow from the lane alone).
            let k = packets.len() as u32;
            q.child[i] = k;
            q.count[i] = cn.count() as u8;
            q.leaves |= 1 << i;
            let mut pk = Packet::new(edges, cn.first(), cn.count());
            pk.first = 4 * k;
            packets.push(pk);
            for j in 0..4 {
                src.push(if j < cn.count() {
                    cn.first() + j
                } else {
                    u32::MAX
                });
            }
        } else {
            q.child[i] = collapse(bin, c, edges, out, packets, src);
        }
    }
    out[me] = q;
    me as u32
}

/// Most triangles in one leaf: one [`Packet`].
const LEAF_MAX: usize = 4;

/// Traversal stack depths. A walk first runs with [`FAST`] entries on the thread's stack
/// (zeroed per query, so kept small: enough for every real world seen) and, should that
/// overflow, again with [`DEEP`]: seven pending siblings per level, plus one, of any tree
/// the build makes (a node spans at least one level of the binary build, whose paths are at
/// most `SAH_DEPTH + 22 = 62` long for the 2^24 triangles the structure takes,
/// `accel::build_node`).
const FAST: usize = 40;
const DEEP: usize = (W - 1) * 62 + 1;

/// The world-wide structure (see the module documentation).
#[derive(Debug, Clone)]
pub(crate) struct WorldAccel {
    nodes: Vec<QNode>,
    /// Per leaf: its triangles for the line test.
    packets: Vec<Packet>,
    /// Per slot: owner.
    info: Vec<SlotInfo>,
    /// Per slot: the vertices (a hit's report, without touching the sector's data).
    verts: Vec<[V3d; 3]>,
    /// Per sector: its collision tree's box (empty box for sectors without).
    tree_box: Vec<BBox>,
}

/// The owner of a slot.
#[derive(Debug, Clone, Copy)]
struct SlotInfo {
    /// Sector index.
    sector: u32,
    /// Slot in the sector's [`Accel`].
    local: u32,
    /// The original triangle index in its sector.
    index: u32,
}

impl WorldAccel {
    /// Builds the structure over the sectors' per-sector structures, tree boxes and
    /// triangles (indexed like the world's sectors; `None` for sectors without collision
    /// data). `None` when there is no triangle at all.
    pub(crate) fn build(sectors: &[Option<(&Accel, BBox, Mesh<'_>)>]) -> Option<WorldAccel> {
        let total: usize = sectors.iter().flatten().map(|a| a.0.len()).sum();
        if total == 0 || total >= (1 << 24) {
            // WNode stores slot numbers as exact floats (< 2^24).
            return None;
        }
        let mut edges = Vec::with_capacity(total);
        let mut owner = Vec::with_capacity(total);
        let mut items = Vec::with_capacity(total);
        let mut verts = Vec::with_capacity(total);
        for (si, input) in sectors.iter().enumerate() {
            let Some((acc, _, mesh)) = input else {
                continue;
            };
            for local in 0..acc.len() as u32 {
                let index = acc.index(local);
                let [v0, v1, v2] = mesh.corners(index);
                verts.push([v0, v1, v2]);
                items.push(Item::new([v0, v1, v2], edges.len() as u32));
                edges.push(acc.edges(local));
                owner.push(SlotInfo {
                    sector: si as u32,
                    local,
                    index: index as u32,
                });
            }
        }
        let (bin, order) = build_bvh(&mut items, LEAF_MAX);
        drop(items);
        let edges: Vec<[V3d; 3]> = order.iter().map(|&s| edges[s as usize]).collect();
        let mut nodes = Vec::with_capacity(bin.len() / 2 + 1);
        let mut packets = Vec::with_capacity(bin.len() / 2 + 1);
        // Per final slot: the leaf-order slot it holds (u32::MAX: padding).
        let mut src = Vec::with_capacity(2 * bin.len());
        collapse(&bin, 0, &edges, &mut nodes, &mut packets, &mut src);
        // Final slot -> original slot (padding: any, never reached).
        let orig = |f: u32| order[if f == u32::MAX { 0 } else { f as usize }] as usize;
        Some(WorldAccel {
            nodes,
            packets,
            info: src.iter().map(|&f| owner[orig(f)]).collect(),
            verts: src.iter().map(|&f| verts[orig(f)]).collect(),
            tree_box: sectors
                .iter()
                .map(|s| {
                    s.as_ref().map_or(
                        BBox {
                            sup: V3d::splat(f32::NEG_INFINITY),
                            inf: V3d::splat(f32::INFINITY),
                        },
                        |s| s.1,
                    )
                })
                .collect(),
        })
    }

    /// (original triangle index in its sector, vertices) of `slot`.
    #[inline]
    pub(crate) fn triangle(&self, slot: u32) -> (usize, [V3d; 3]) {
        let s = slot as usize;
        (self.info[s].index as usize, self.verts[s])
    }

    /// The collision tree box of sector `si`.
    #[inline]
    pub(crate) fn tree_box(&self, si: u32) -> &BBox {
        &self.tree_box[si as usize]
    }

    /// (sector index, slot in the sector's [`Accel`]) of `slot`.
    #[inline]
    pub(crate) fn owner(&self, slot: u32) -> (u32, u32) {
        let i = &self.info[slot as usize];
        (i.sector, i.local)
    }

    /// Tests the packets among `q`'s children in `mask` against the line and calls
    /// `hit(slot, distance)` for each triangle hit, in lane and slot order.
    #[inline(always)]
    fn packet_hits(&self, q: &QNode, mask: u32, ray: &SlabRay, mut hit: impl FnMut(u32, f32)) {
        // Ask for every packet first, so that their loads overlap.
        let mut leaves = mask & u32::from(q.leaves);
        while leaves != 0 {
            let i = leaves.trailing_zeros() as usize;
            leaves &= leaves - 1;
            prefetch(self.packets.get(q.child[i] as usize));
        }
        let mut leaves = mask & u32::from(q.leaves);
        while leaves != 0 {
            let i = leaves.trailing_zeros() as usize;
            leaves &= leaves - 1;
            let p = &self.packets[q.child[i] as usize];
            let (mut lanes, d4) = p.line_test(ray.start, ray.delta);
            let d4 = d4.to_array();
            while lanes != 0 {
                let j = lanes.trailing_zeros() as usize;
                lanes &= lanes - 1;
                hit(p.first + j as u32, d4[j]);
            }
        }
    }

    /// The nearest line hits with distance `≤ *far` (the first hit's candidates): the slot
    /// of one of them and whether another triangle has the same distance. Lowers `*far` to
    /// the nearest distance. `[t0, *far]` bounds the slab tests.
    pub(crate) fn line_nearest(
        &self,
        ray: &SlabRay,
        t0: f32,
        far: &mut f32,
    ) -> Option<(u32, bool)> {
        #[cfg(target_arch = "x86_64")]
        if ray.avx {
            // SAFETY: `avx` is set only when the CPU has AVX.
            #[allow(unsafe_code)]
            return unsafe { self.line_nearest_avx(ray, t0, far) };
        }
        self.line_nearest_in(ray, t0, far, slab_sse)
    }

    /// [`WorldAccel::line_nearest`] compiled for AVX as a whole, so that the slab test
    /// inlines into the walk.
    ///
    /// # Safety
    /// The CPU must have AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    #[allow(unsafe_code)]
    unsafe fn line_nearest_avx(
        &self,
        ray: &SlabRay,
        t0: f32,
        far: &mut f32,
    ) -> Option<(u32, bool)> {
        // SAFETY: this function runs only where the CPU has AVX.
        self.line_nearest_in(ray, t0, far, |r, q, a, b| unsafe { slab_avx(r, q, a, b) })
    }

    /// [`WorldAccel::line_nearest`] with the slab test `slab`: the small stack first, the
    /// deep one should it overflow.
    #[inline(always)]
    fn line_nearest_in(
        &self,
        ray: &SlabRay,
        t0: f32,
        far: &mut f32,
        slab: impl Fn(&SlabRay, &QNode, f32, f32) -> (u32, [f32; W]),
    ) -> Option<(u32, bool)> {
        let start = *far;
        if let Some(r) = self.line_nearest_with::<FAST>(ray, t0, far, &slab) {
            return r;
        }
        *far = start;
        self.line_nearest_with::<DEEP>(ray, t0, far, &slab)
            .flatten()
    }

    /// [`WorldAccel::line_nearest`] with a stack of `STACK` entries; `None` when it
    /// overflows (`*far` is then unspecified).
    #[inline(always)]
    fn line_nearest_with<const STACK: usize>(
        &self,
        ray: &SlabRay,
        t0: f32,
        far: &mut f32,
        slab: &impl Fn(&SlabRay, &QNode, f32, f32) -> (u32, [f32; W]),
    ) -> Option<Option<(u32, bool)>> {
        let mut best: Option<u32> = None;
        let mut tie = false;
        // Nodes with their entry parameter; a node's packets are tested when it is reached
        // (cheaper than queueing them, and each lowers the far clip for what follows).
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
            let (mask, e) = slab(ray, q, t0, *far);
            // In slot order, as one test after the other.
            self.packet_hits(q, mask, ray, |slot, d| {
                if d <= *far {
                    tie = best.is_some() && d == *far;
                    best = Some(slot);
                    *far = d;
                }
            });
            // Inner children, nearest entry last (popped first).
            let mut inner = mask & !u32::from(q.leaves);
            let mut kids = [(0u32, 0f32); W];
            let mut k = 0;
            while inner != 0 {
                let i = inner.trailing_zeros() as usize;
                inner &= inner - 1;
                let t = e[i];
                if t > *far {
                    continue;
                }
                // Insertion by entry, descending.
                let mut j = k;
                while j > 0 && kids[j - 1].1 < t {
                    kids[j] = kids[j - 1];
                    j -= 1;
                }
                kids[j] = (q.child[i], t);
                k += 1;
            }
            if sp + k > STACK {
                return None;
            }
            for &c in &kids[..k] {
                prefetch(self.nodes.get(c.0 as usize));
                stack[sp] = c;
                sp += 1;
            }
        }
        Some(best.map(|s| (s, tie)))
    }

    /// Every line hit (slot, distance) within the slab range `[t0, t1]`, into `out`
    /// (unordered).
    pub(crate) fn line_all(&self, ray: &SlabRay, t0: f32, t1: f32, out: &mut Vec<(u32, f32)>) {
        #[cfg(target_arch = "x86_64")]
        if ray.avx {
            // SAFETY: `avx` is set only when the CPU has AVX.
            #[allow(unsafe_code)]
            return unsafe { self.line_all_avx(ray, t0, t1, out) };
        }
        self.line_all_in(ray, t0, t1, out, slab_sse);
    }

    /// [`WorldAccel::line_all`] compiled for AVX as a whole (see
    /// [`WorldAccel::line_nearest_avx`]).
    ///
    /// # Safety
    /// The CPU must have AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    #[allow(unsafe_code)]
    unsafe fn line_all_avx(&self, ray: &SlabRay, t0: f32, t1: f32, out: &mut Vec<(u32, f32)>) {
        // SAFETY: this function runs only where the CPU has AVX.
        self.line_all_in(ray, t0, t1, out, |r, q, a, b| unsafe {
            slab_avx(r, q, a, b)
        });
    }

    /// [`WorldAccel::line_all`] with the slab test `slab`.
    #[inline(always)]
    fn line_all_in(
        &self,
        ray: &SlabRay,
        t0: f32,
        t1: f32,
        out: &mut Vec<(u32, f32)>,
        slab: impl Fn(&SlabRay, &QNode, f32, f32) -> (u32, [f32; W]),
    ) {
        if !self.line_all_with::<FAST>(ray, t0, t1, out, &slab) {
            self.line_all_with::<DEEP>(ray, t0, t1, out, &slab);
        }
    }

    /// [`WorldAccel::line_all`] with a stack of `STACK` entries; `false` when it overflows.
    #[inline(always)]
    fn line_all_with<const STACK: usize>(
        &self,
        ray: &SlabRay,
        t0: f32,
        t1: f32,
        out: &mut Vec<(u32, f32)>,
        slab: &impl Fn(&SlabRay, &QNode, f32, f32) -> (u32, [f32; W]),
    ) -> bool {
        out.clear();
        let mut stack = [0u32; STACK];
        let mut sp = 1usize;
        while sp > 0 {
            sp -= 1;
            let q = &self.nodes[stack[sp] as usize];
            let (mask, _) = slab(ray, q, t0, t1);
            self.packet_hits(q, mask, ray, |slot, d| out.push((slot, d)));
            let mut inner = mask & !u32::from(q.leaves);
            if sp + inner.count_ones() as usize > STACK {
                return false;
            }
            while inner != 0 {
                let i = inner.trailing_zeros() as usize;
                inner &= inner - 1;
                prefetch(self.nodes.get(q.child[i] as usize));
                stack[sp] = q.child[i];
                sp += 1;
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::intersection::line_triangle_edges;

    /// The world structure of one sector holding `tris`.
    fn one_sector(verts: &[V3d], tris: &[[u16; 3]]) -> WorldAccel {
        let tree = crate::collision::tree::build(verts, tris).unwrap();
        let acc = Accel::build(&tree, verts, tris).unwrap();
        WorldAccel::build(&[Some((&acc, tree.bbox, Mesh { verts, tris }))]).unwrap()
    }

    /// Uniform values in [0, 1) from a fixed seed (xorshift64).
    fn unit_rng(mut x: u64) -> impl FnMut() -> f32 {
        move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 40) as f32 / (1u64 << 24) as f32
        }
    }

    /// The four-lane line test gives `line_triangle_edges`' answers bit for bit (hit or
    /// not, distance), on random triangles and on the hard cases: lines in the triangle's
    /// plane (parallel), hits exactly on shared edges and vertices of a unit grid, back
    /// faces, degenerate (zero-area, collinear) triangles, NaN and huge values; and unused
    /// lanes never hit.
    #[test]
    fn packet_line_test_matches_scalar_test() {
        let mut unit = unit_rng(0x2545_F491_4F6C_DD1D);
        let v3 = |s: f32, unit: &mut dyn FnMut() -> f32| V3d::new(unit(), unit(), unit()) * s;
        let (mut hits, mut edge_hits, mut total) = (0, 0, 0);
        for k in 0..20_000 {
            let count = 1 + k % 4;
            let mut tris = Vec::new();
            for j in 0..count {
                let mut t = [v3(4.0, &mut unit), v3(4.0, &mut unit), v3(4.0, &mut unit)];
                match (k / 4 + j) % 9 {
                    // Unit grid squares (shared edges and vertices) in z = 1.
                    0 | 1 => {
                        let (a, b) = ((unit() * 4.0) as i32 as f32, (unit() * 4.0) as i32 as f32);
                        t = if (k + j) % 2 == 0 {
                            [
                                V3d::new(a, b, 1.0),
                                V3d::new(a + 1.0, b, 1.0),
                                V3d::new(a, b + 1.0, 1.0),
                            ]
                        } else {
                            [
                                V3d::new(a + 1.0, b, 1.0),
                                V3d::new(a + 1.0, b + 1.0, 1.0),
                                V3d::new(a, b + 1.0, 1.0),
                            ]
                        };
                    }
                    2 => t[2] = t[1],
                    3 => t[2] = t[0] + (t[1] - t[0]) * 0.5,
                    4 => t[1].y = f32::NAN,
                    5 => t[0] = V3d::splat(3e38),
                    _ => {}
                }
                tris.push(t);
            }
            let (start, delta) = match k % 5 {
                // Through grid vertices / edges, downwards: both faces.
                0 => {
                    let (a, b) = (
                        (unit() * 8.0) as i32 as f32 * 0.5,
                        (unit() * 8.0) as i32 as f32 * 0.5,
                    );
                    let dz = if k % 10 == 0 { -3.0 } else { 3.0 };
                    (V3d::new(a, b, 1.0 - dz * 0.5), V3d::new(0.0, 0.0, dz))
                }
                // In the grid's plane: parallel.
                1 => (
                    V3d::new(unit() * 4.0, unit() * 4.0, 1.0),
                    V3d::new(3.0, 1.0, 0.0),
                ),
                _ => (
                    v3(6.0, &mut unit) - V3d::ONE,
                    v3(8.0, &mut unit) - V3d::splat(4.0),
                ),
            };
            let edges: Vec<[V3d; 3]> = tris
                .iter()
                .map(|t| [t[0], t[1] - t[0], t[2] - t[0]])
                .collect();
            let p = Packet::new(&edges, 0, count as u32);
            let (mask, d4) = p.line_test(start, delta);
            for (j, e) in edges.iter().enumerate() {
                let want = line_triangle_edges(start, delta, e[0], e[1], e[2]);
                let got = (mask & (1 << j) != 0).then(|| d4[j]);
                assert_eq!(
                    want.map(f32::to_bits),
                    got.map(f32::to_bits),
                    "{:?} {start} {delta}",
                    tris[j]
                );
                total += 1;
                if want.is_some() {
                    hits += 1;
                    if k % 5 == 0 {
                        edge_hits += 1;
                    }
                }
            }
            assert_eq!(mask >> count, 0, "unused lanes");
        }
        assert!(
            hits > 300 && edge_hits > 100 && total > 40_000,
            "{hits} {edge_hits} {total}"
        );
    }

    /// Both stack sizes walk the same tree to the same answers, equal to brute force, and a
    /// stack too small for the walk is reported, not silently cut short.
    #[test]
    fn both_stacks_find_every_hit() {
        use crate::intersection::line_triangle;
        let mut verts = Vec::new();
        let mut tris = Vec::new();
        for k in 0..3000u16 {
            // Triangles spaced ever wider along x (an unbalanced tree), facing +z.
            let x = 1.003f32.powi(i32::from(k)) - 1.0;
            let w = 0.001 + x * 0.002;
            let b = verts.len() as u16;
            verts.extend([
                V3d::new(x - w, -1.0, f32::from(k % 7) * 0.1),
                V3d::new(x + w, -1.0, 0.0),
                V3d::new(x, 1.0, 0.0),
            ]);
            tris.push([b, b + 1, b + 2]);
        }
        let wa = one_sector(&verts, &tris);
        let (mut a, mut b) = (Vec::new(), Vec::new());
        let mut overflowed = false;
        let mut total = 0;
        // The public walks take the AVX slab test where the CPU has it: against these.
        let slab = slab_sse;
        for k in (0..3000).step_by(5) {
            let x = 1.003f32.powi(k) - 1.0;
            let (start, delta) = (V3d::new(x, 0.0, 5.0), V3d::new(0.0, 0.01, -10.0));
            let ray = SlabRay::new(start, delta, 1e-3);
            let want: Vec<u32> = (0..tris.len() as u32)
                .filter(|&i| {
                    let t = tris[i as usize].map(|j| verts[usize::from(j)]);
                    line_triangle(start, delta, t[0], t[1], t[2]).is_some()
                })
                .collect();
            assert!(wa.line_all_with::<FAST>(&ray, -1e-5, 1.0 + 1e-5, &mut a, &slab));
            assert!(wa.line_all_with::<DEEP>(&ray, -1e-5, 1.0 + 1e-5, &mut b, &slab));
            assert_eq!(a, b, "ray at x = {x}");
            overflowed |= !wa.line_all_with::<2>(&ray, -1e-5, 1.0 + 1e-5, &mut b, &slab);
            let mut got: Vec<u32> = a.iter().map(|h| wa.info[h.0 as usize].index).collect();
            got.sort_unstable();
            assert_eq!(got, want, "ray at x = {x}");
            let (mut fa, mut fb) = (1.0 + 1e-5, 1.0 + 1e-5);
            let na = wa
                .line_nearest_with::<FAST>(&ray, -1e-5, &mut fa, &slab)
                .unwrap();
            let nb = wa
                .line_nearest_with::<DEEP>(&ray, -1e-5, &mut fb, &slab)
                .unwrap();
            assert_eq!((na, fa.to_bits()), (nb, fb.to_bits()), "ray at x = {x}");
            assert_eq!(na.is_some(), !want.is_empty(), "ray at x = {x}");
            // The public walk retries a stack overflow with the deep stack.
            let mut fc = 1.0 + 1e-5;
            assert_eq!(wa.line_nearest(&ray, -1e-5, &mut fc), na);
            total += want.len();
        }
        // A line through every box (along the strip of triangles) overflows a small stack;
        // the public walks then retry with the deep one and find what the deep one finds.
        let along = SlabRay::new(V3d::new(-1.0, 0.5, 0.05), V3d::new(12.0, 0.0, 0.0), 1e-3);
        overflowed |= !wa.line_all_with::<2>(&along, -1e-5, 1.0 + 1e-5, &mut a, &slab);
        wa.line_all_with::<DEEP>(&along, -1e-5, 1.0 + 1e-5, &mut b, &slab);
        wa.line_all(&along, -1e-5, 1.0 + 1e-5, &mut a);
        assert_eq!(a, b);
        let mut f2 = 1.0 + 1e-5;
        assert!(wa
            .line_nearest_with::<2>(&along, -1e-5, &mut f2, &slab)
            .is_none());
        let (mut fd, mut fp) = (1.0 + 1e-5, 1.0 + 1e-5);
        let deep = wa
            .line_nearest_with::<DEEP>(&along, -1e-5, &mut fd, &slab)
            .unwrap();
        assert_eq!(wa.line_nearest(&along, -1e-5, &mut fp), deep);
        assert_eq!(fp.to_bits(), fd.to_bits());
        assert!(total >= 300, "{total} hits");
        assert!(overflowed, "a 2-entry stack never overflowed");
    }

    /// The SSE2 and AVX slab tests agree on every lane of every node (mask and entry bits),
    /// for random lines, axis-parallel ones (zero deltas) and lines starting on a box face.
    #[test]
    fn slab_tests_agree() {
        if !avx() {
            return;
        }
        let mut verts = Vec::new();
        let mut tris = Vec::new();
        for i in 0..40u16 {
            for j in 0..40u16 {
                let (x, z) = (f32::from(i), f32::from(j));
                verts.push(V3d::new(x, (x * 0.3).sin() + (z * 0.2).cos(), z));
            }
        }
        for i in 0..39u16 {
            for j in 0..39u16 {
                let a = i * 40 + j;
                tris.push([a, a + 1, a + 40]);
                tris.push([a + 1, a + 41, a + 40]);
            }
        }
        let wa = one_sector(&verts, &tris);
        let mut unit = unit_rng(0x9E37_79B9_7F4A_7C15);
        let mut lanes = 0;
        for k in 0..400 {
            let mut start = V3d::new(unit() * 40.0, unit() * 4.0 - 2.0, unit() * 40.0);
            let mut delta = V3d::new(unit() - 0.5, unit() - 0.5, unit() - 0.5) * 60.0;
            match k % 4 {
                1 => delta.x = 0.0,
                2 => (delta.y, delta.z) = (0.0, 0.0),
                3 => start.x = wa.nodes[0].lo[0][0],
                _ => {}
            }
            let ray = SlabRay::new(start, delta, if k % 2 == 0 { 0.0 } else { 1e-3 });
            for q in &wa.nodes {
                let (ms, es) = slab_sse(&ray, q, -1e-5, 1.0);
                #[allow(unsafe_code)]
                // SAFETY: checked above.
                let (ma, ea) = unsafe { slab_avx(&ray, q, -1e-5, 1.0) };
                assert_eq!(ms, ma);
                for l in 0..W {
                    if ms & (1 << l) != 0 {
                        assert_eq!(es[l].to_bits(), ea[l].to_bits());
                        lanes += 1;
                    }
                }
            }
        }
        assert!(lanes > 1000, "{lanes} lanes hit");
    }
}
