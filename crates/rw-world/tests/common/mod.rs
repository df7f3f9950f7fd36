//! Fixtures shared by the rw-world acceptance tests: a seeded RNG, the spec's "ground quad
//! world" and T13 world, the unit cube geometry, and brute-force references built only on
//! the RtIntersection functions.
#![allow(dead_code)]

use rw_core::geometry::{Geometry, Triangle};
use rw_core::types::{BBox, Sphere, V3d};
use rw_core::world::World;
use rw_world::collision::{Intersection, Line};
use rw_world::simple_bsp::{build_world, Triangle as Tri};

/// xorshift64*.
pub struct Rng(pub u64);
impl Rng {
    pub fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    pub fn unit(&mut self) -> f32 {
        (self.next() >> 40) as f32 / (1u64 << 24) as f32
    }
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.unit()
    }
    pub fn v3(&mut self, lo: f32, hi: f32) -> V3d {
        V3d::new(self.range(lo, hi), self.range(lo, hi), self.range(lo, hi))
    }
}

/// Four 50×50 quads covering x, z ∈ [−50, 50] at y = 0, two triangles each, normals +y.
pub fn ground_quads() -> Vec<Tri> {
    let mut out = Vec::new();
    for (x0, z0) in [(-50.0, -50.0), (0.0, -50.0), (-50.0, 0.0), (0.0, 0.0)] {
        let (x1, z1) = (x0 + 50.0, z0 + 50.0);
        out.push([
            V3d::new(x0, 0.0, z0),
            V3d::new(x0, 0.0, z1),
            V3d::new(x1, 0.0, z0),
        ]);
        out.push([
            V3d::new(x1, 0.0, z0),
            V3d::new(x0, 0.0, z1),
            V3d::new(x1, 0.0, z1),
        ]);
    }
    out
}

/// The ground box of the spec: inf (−50,−20,−50), sup (50,20,50).
pub fn ground_box() -> BBox {
    BBox {
        sup: V3d::new(50.0, 20.0, 50.0),
        inf: V3d::new(-50.0, -20.0, -50.0),
    }
}

/// "Ground quad world": ≥ 2 sectors (at most 2 triangles each).
pub fn ground_world() -> World {
    build_world(&ground_quads(), 2, Some(ground_box()))
}

/// "The T13 world": the ground quads in exactly two sectors, L (x < 0) and R (x ≥ 0).
pub fn t13_world() -> World {
    let w = build_world(&ground_quads(), 4, Some(ground_box()));
    let planes = w.root.plane_sectors();
    assert_eq!(planes.len(), 1);
    assert_eq!((planes[0].plane_type, planes[0].value), (0, 0.0));
    assert_eq!((planes[0].left_value, planes[0].right_value), (0.0, 0.0));
    w
}

/// The unit cube [0,1]³ with 12 outward-facing triangles (morph target 0).
pub fn cube_geometry() -> Geometry {
    let mut g = Geometry::new(8, 12, rw_core::geometry::flags::POSITIONS).unwrap();
    for i in 0..8 {
        g.morph_targets[0].vertices[i] =
            V3d::new((i & 1) as f32, ((i >> 1) & 1) as f32, ((i >> 2) & 1) as f32);
    }
    // Quads counter-clockwise seen from outside.
    let quads: [[u16; 4]; 6] = [
        [0, 2, 3, 1], // z = 0
        [4, 5, 7, 6], // z = 1
        [0, 1, 5, 4], // y = 0
        [2, 6, 7, 3], // y = 1
        [0, 4, 6, 2], // x = 0
        [1, 3, 7, 5], // x = 1
    ];
    for (i, q) in quads.iter().enumerate() {
        g.triangles[2 * i] = Triangle {
            vertices: [q[0], q[1], q[2]],
            material: 0,
        };
        g.triangles[2 * i + 1] = Triangle {
            vertices: [q[0], q[2], q[3]],
            material: 0,
        };
    }
    let s = g.morph_targets[0].calc_bounding_sphere();
    g.morph_targets[0].bounding_sphere = s;
    g
}

/// A geometry of the given triangles (3 vertices each).
pub fn geometry_of(tris: &[Tri]) -> Geometry {
    let mut g = Geometry::new(
        tris.len() * 3,
        tris.len(),
        rw_core::geometry::flags::POSITIONS,
    )
    .unwrap();
    for (i, t) in tris.iter().enumerate() {
        for (k, v) in t.iter().enumerate() {
            g.morph_targets[0].vertices[3 * i + k] = *v;
        }
        g.triangles[i] = Triangle {
            vertices: [3 * i as u16, 3 * i as u16 + 1, 3 * i as u16 + 2],
            material: 0,
        };
    }
    let s = g.morph_targets[0].calc_bounding_sphere();
    g.morph_targets[0].bounding_sphere = s;
    g
}

pub fn assert_close(a: f32, b: f32, what: &str) {
    assert!(
        (a - b).abs() <= 1e-5 * b.abs().max(1.0),
        "{what}: {a} != {b}"
    );
}

pub fn assert_v3_close(a: V3d, b: V3d, what: &str) {
    for k in 0..3 {
        assert_close(a[k], b[k], what);
    }
}

/// Query `k` of a random mix over box `b` (its extent grown by 10 % each way): k mod 3 picks
/// a LINE between two random points, a SPHERE of radius 0.5–10 % of the largest extent, or a
/// BOX of half-size up to 5 % of it.
pub fn query_in(rng: &mut Rng, b: &BBox, k: usize) -> Intersection {
    let e = b.sup - b.inf;
    let p =
        |rng: &mut Rng| b.inf - e * 0.1 + V3d::new(rng.unit(), rng.unit(), rng.unit()) * e * 1.2;
    let size = e.max_element();
    match k % 3 {
        0 => Intersection::Line(Line::new(p(rng), p(rng))),
        1 => Intersection::Sphere(Sphere {
            center: p(rng),
            radius: size * rng.range(0.005, 0.1),
        }),
        _ => {
            let c = p(rng);
            let h = V3d::new(rng.unit(), rng.unit(), rng.unit()) * size * 0.05;
            Intersection::Box(BBox {
                sup: c + h,
                inf: c - h,
            })
        }
    }
}
