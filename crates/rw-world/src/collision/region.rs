//! The structure behind sphere and box queries (`RpCollisionWorldForAllIntersections`,
//! `RpCollisionGeometryForAllIntersections` with a SPHERE, ATOMIC or BOX) on a prepared
//! [`super::CollisionWorld`] sector (not streamed; RenderWare has no equivalent).
//!
//! RenderWare reports a sector's sphere and box hits in the order of its collision-tree walk:
//! left child first, and ascending entry inside a leaf ([`super::tree::CollTree`]). This
//! structure keeps the triangles **in that order**, four to a [`Packet`] (vertices and the
//! R-ST-2 unit normal lane by lane), and builds a 4-wide hierarchy bottom-up over runs of
//! consecutive packets: each node covers a contiguous range of slots, so a depth-first walk
//! that takes children left to right meets the hits already in callback order — nothing is
//! collected or sorted, and the callback runs during the walk.
//!
//! A packet's four sphere tests (R-ST-2 steps 1, 3 and 5) and box rejections (R-BT-2) run
//! as four-lane operations with the scalar tests' own operations in the same order, so
//! their answers are the scalar answers bit for bit wherever they decide; the rest (a
//! sphere that passes step 3 with no vertex inside, a box that a packet test cannot
//! reject, any triangle with a non-finite value) goes through the scalar test itself.

use std::ops::ControlFlow;

use glam::{BVec4A, Vec4};
use rw_core::types::{BBox, Sphere, V3d};

use super::accel::Item;
use crate::intersection::{bbox_triangle, sphere_triangle_with_normal, SphereTriangleHit};

/// Packets in one leaf.
const LEAF_PACKETS: usize = 2;
/// A child lane that is a leaf: bit 31, the packet count in bits 24..31, the first packet.
const LEAF: u32 = 1 << 31;

/// Four triangles lane by lane: `v[k][axis]` is vertex `k`'s coordinate, `n[axis]` the
/// unit normal of R-ST-2 step 2 ([`crate::intersection::sphere_triangle_normal`]).
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
struct Packet {
    v: [[Vec4; 3]; 3],
    n: [Vec4; 3],
}

/// A 4-wide node: per lane (child) its box and either a node index or a leaf ([`LEAF`]).
/// Unused lanes have NaN boxes, which no comparison overlaps.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
struct Node {
    lo: [Vec4; 3],
    hi: [Vec4; 3],
    child: [u32; 4],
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

/// The sphere and box structure of one sector (see the module documentation).
#[derive(Debug, Clone)]
pub(crate) struct Region {
    nodes: Vec<Node>,
    root: u32,
    packets: Vec<Packet>,
    /// Per packet: the lanes in use (bits 0–3) and, of those, the lanes whose vertices and
    /// normal are all finite (bits 4–7), where the four-lane tests decide exactly.
    lanes: Vec<u8>,
    /// Per slot: the triangle's index in the sector.
    index: Vec<u32>,
}

impl Region {
    /// The structure over `entries`, given in RenderWare's sphere/box callback order.
    pub(super) fn build(entries: &[Entry]) -> Region {
        let mut packets = Vec::with_capacity(entries.len().div_ceil(4));
        let mut lanes = Vec::with_capacity(packets.capacity());
        for chunk in entries.chunks(4) {
            let mut p = Packet {
                v: [[Vec4::ZERO; 3]; 3],
                n: [Vec4::splat(f32::NAN); 3],
            };
            let mut bits = 0u8;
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
                    bits |= 0x10 << l;
                }
            }
            packets.push(p);
            lanes.push(bits);
        }
        // Leaves of LEAF_PACKETS consecutive packets, then levels of four consecutive
        // children up to one root: every node covers a contiguous range of slots.
        let mut level: Vec<(V3d, V3d, u32)> = entries
            .chunks(4 * LEAF_PACKETS)
            .enumerate()
            .map(|(i, c)| {
                let (mut lo, mut hi) = (V3d::INFINITY, V3d::NEG_INFINITY);
                for e in c {
                    let it = Item::new(e.v, 0);
                    lo = lo.min(it.lo);
                    hi = hi.max(it.hi);
                }
                let first = (i * LEAF_PACKETS) as u32;
                let count = c.len().div_ceil(4) as u32;
                (lo, hi, LEAF | (count << 24) | first)
            })
            .collect();
        let mut nodes = Vec::new();
        loop {
            let mut up = Vec::with_capacity(level.len().div_ceil(4));
            for group in level.chunks(4) {
                let mut n = Node {
                    lo: [Vec4::NAN; 3],
                    hi: [Vec4::NAN; 3],
                    child: [0; 4],
                };
                let (mut lo, mut hi) = (V3d::INFINITY, V3d::NEG_INFINITY);
                for (l, &(clo, chi, c)) in group.iter().enumerate() {
                    for a in 0..3 {
                        n.lo[a][l] = clo[a];
                        n.hi[a][l] = chi[a];
                    }
                    n.child[l] = c;
                    lo = lo.min(clo);
                    hi = hi.max(chi);
                }
                up.push((lo, hi, nodes.len() as u32));
                nodes.push(n);
            }
            if up.len() <= 1 {
                break;
            }
            level = up;
        }
        Region {
            root: nodes.len().saturating_sub(1) as u32,
            nodes,
            packets,
            lanes,
            index: entries.iter().map(|e| e.index).collect(),
        }
    }

    /// Calls `leaf(first, count)` for every leaf whose box overlaps `inf..sup` (faces
    /// included) and passes `keep`, in slot order; stops at `Break`. `keep(lo, hi)` gets a
    /// node's four child boxes lane by lane and returns the lanes to keep.
    #[inline]
    fn walk(
        &self,
        inf: V3d,
        sup: V3d,
        keep: impl Fn(&[Vec4; 3], &[Vec4; 3]) -> u32,
        mut leaf: impl FnMut(usize, usize) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        if self.nodes.is_empty() {
            return ControlFlow::Continue(());
        }
        let (i, s) = (inf.to_array().map(Vec4::splat), sup.to_array().map(Vec4::splat));
        let mut stack = [0u32; 64];
        stack[0] = self.root;
        let mut sp = 1usize;
        while sp > 0 {
            sp -= 1;
            let n = &self.nodes[stack[sp] as usize];
            let mut hit: BVec4A = n.lo[0].cmple(s[0]) & n.hi[0].cmpge(i[0]);
            hit &= n.lo[1].cmple(s[1]) & n.hi[1].cmpge(i[1]);
            hit &= n.lo[2].cmple(s[2]) & n.hi[2].cmpge(i[2]);
            let mut mask = hit.bitmask();
            if mask == 0 {
                continue;
            }
            mask &= keep(&n.lo, &n.hi);
            if n.child[0] & LEAF != 0 {
                // A node's children are all leaves or all nodes (the levels are uniform).
                while mask != 0 {
                    let c = n.child[mask.trailing_zeros() as usize];
                    mask &= mask - 1;
                    leaf((c & 0x00FF_FFFF) as usize, ((c >> 24) & 0x7F) as usize)?;
                }
            } else {
                // Right to left, so that the leftmost is walked next.
                while mask != 0 && sp < stack.len() {
                    let l = 31 - mask.leading_zeros();
                    mask &= !(1 << l);
                    stack[sp] = n.child[l as usize];
                    sp += 1;
                }
            }
        }
        ControlFlow::Continue(())
    }

    /// Slot `slot`'s triangle: its index in the sector and its vertices.
    #[inline]
    fn triangle(&self, p: &Packet, slot: usize) -> (usize, [V3d; 3]) {
        let l = slot & 3;
        let v = |k: usize| V3d::new(p.v[k][0][l], p.v[k][1][l], p.v[k][2][l]);
        (self.index[slot] as usize, [v(0), v(1), v(2)])
    }

    /// Every triangle the sphere hits (`RtIntersectionSphereTriangle`, R-ST-2), in callback
    /// order: `f(index, vertices, hit)`; `cube` is the sphere's padded bounding cube.
    pub(crate) fn for_sphere(
        &self,
        s: &Sphere,
        cube: &BBox,
        mut f: impl FnMut(usize, &[V3d; 3], SphereTriangleHit) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        let c = s.center.to_array().map(Vec4::splat);
        let r = Vec4::splat(s.radius);
        let nr = Vec4::splat(-s.radius);
        let r2 = Vec4::splat(s.radius * s.radius);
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
        self.walk(cube.inf, cube.sup, keep, |first, count| {
            for pi in first..first + count {
                let p = &self.packets[pi];
                let lanes = u32::from(self.lanes[pi]);
                let vc = p.v.map(|v| [v[0] - c[0], v[1] - c[1], v[2] - c[2]]);
                // 1. Axis fast reject.
                let mut out = BVec4A::FALSE;
                for a in 0..3 {
                    let lo = vc[0][a].min(vc[1][a]).min(vc[2][a]);
                    let hi = vc[0][a].max(vc[1][a]).max(vc[2][a]);
                    out |= lo.cmpgt(r) | hi.cmplt(nr);
                }
                // 3. Plane distance, as `Vec3::dot`: (x + y) + z.
                let d = vc[0][0] * p.n[0] + vc[0][1] * p.n[1] + vc[0][2] * p.n[2];
                let near = d.cmpge(nr) & d.cmple(r);
                // 5. A vertex inside.
                let l2 = |v: &[Vec4; 3]| v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
                let inside = l2(&vc[0]).cmple(r2) | l2(&vc[1]).cmple(r2) | l2(&vc[2]).cmple(r2);
                let pass = (!out & near).bitmask();
                let exact = lanes >> 4;
                let hit = pass & inside.bitmask() & exact;
                // Exact lanes that fail step 1 or 3 are rejected here, and those that pass
                // step 5 are hits; the others go to the scalar test.
                let mut todo = (lanes & 0xF) & (!exact | pass);
                while todo != 0 {
                    let l = todo.trailing_zeros() as usize;
                    todo &= todo - 1;
                    let slot = pi * 4 + l;
                    let (index, v) = self.triangle(p, slot);
                    let h = if hit & (1 << l) != 0 {
                        SphereTriangleHit {
                            normal: V3d::new(p.n[0][l], p.n[1][l], p.n[2][l]),
                            distance: -d[l],
                        }
                    } else {
                        let nh = V3d::new(p.n[0][l], p.n[1][l], p.n[2][l]);
                        let nh = (!nh.x.is_nan()).then_some(nh);
                        match sphere_triangle_with_normal(s, &v, nh) {
                            Some(h) => h,
                            None => continue,
                        }
                    };
                    f(index, &v, h)?;
                }
            }
            ControlFlow::Continue(())
        })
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
        self.walk(b.inf, b.sup, |_, _| 0xF, |first, count| {
            for pi in first..first + count {
                let p = &self.packets[pi];
                let lanes = u32::from(self.lanes[pi]);
                // R-BT-2: all three vertices outside one face plane. (No vertex is then
                // inside, so R-BT-1 cannot accept first.)
                let mut out = BVec4A::FALSE;
                for a in 0..3 {
                    let lo = p.v[0][a].min(p.v[1][a]).min(p.v[2][a]);
                    let hi = p.v[0][a].max(p.v[1][a]).max(p.v[2][a]);
                    out |= hi.cmplt(inf[a]) | lo.cmpgt(sup[a]);
                }
                let mut todo = (lanes & 0xF) & !((lanes >> 4) & out.bitmask());
                while todo != 0 {
                    let l = todo.trailing_zeros() as usize;
                    todo &= todo - 1;
                    let (index, v) = self.triangle(p, pi * 4 + l);
                    if bbox_triangle(b, v[0], v[1], v[2]) {
                        f(index, &v)?;
                    }
                }
            }
            ControlFlow::Continue(())
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision::tree::{build, CollTree};
    use crate::collision::accel::Accel;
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
    /// degenerate triangles and tangency included).
    #[test]
    fn sphere_hits_are_the_plain_walk_bit_for_bit() {
        let (verts, tris) = hostile_grid();
        let tree = build(&verts, &tris).unwrap();
        let region = Accel::build(&tree, &verts, &tris).unwrap().region().clone();
        let bits = |h: &SphereTriangleHit| (h.normal.to_array().map(f32::to_bits), h.distance.to_bits());
        let mut total = 0;
        for s in &spheres() {
            let cube = cube(s);
            let want = plain(&tree, &verts, &tris, &cube, |v| {
                sphere_triangle(s, v[0], v[1], v[2]).map(|h| bits(&h))
            });
            let mut got = Vec::new();
            let _ = region.for_sphere(s, &cube, |i, v, h| {
                assert_eq!(v, &tris[i].map(|k| verts[usize::from(k)]));
                got.push((i, bits(&h)));
                ControlFlow::Continue(())
            });
            assert_eq!(got, want, "sphere {s:?}");
            total += got.len();
        }
        assert!(total > 5000, "{total} hits");
    }

    /// The same for boxes (`RtIntersectionBBoxTriangle`).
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

    /// `Break` from the callback stops the walk at once.
    #[test]
    fn break_stops_the_walk() {
        let (verts, tris) = hostile_grid();
        let tree = build(&verts, &tris).unwrap();
        let region = Accel::build(&tree, &verts, &tris).unwrap().region().clone();
        let s = Sphere {
            center: V3d::new(15.0, 0.0, 15.0),
            radius: 40.0,
        };
        let mut calls = 0;
        let flow = region.for_sphere(&s, &cube(&s), |_, _, _| {
            calls += 1;
            if calls == 7 {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        });
        assert!(flow.is_break());
        assert_eq!(calls, 7);
    }
}
