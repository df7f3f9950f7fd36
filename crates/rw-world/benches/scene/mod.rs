//! The collision benchmarks' scene and queries (shared by `collision.rs` and `embree.rs`): a
//! 708 × 708-quad height field (1,002,528 triangles over 1000 × 1000 units, heights 0–40) plus
//! 1,000 axis-aligned boxes (12,000 triangles), random segments, a grid of camera pixel rays
//! and spheres near the surface, all from fixed seeds.

#![allow(dead_code)]

use rw_core::frustum::{CameraProjection, CameraView};
use rw_core::types::{BBox, RwMatrix, Sphere, V2d, V3d};
use rw_world::collision::Line;
use rw_world::pick::camera_calc_pixel_ray;
use rw_world::simple_bsp::Triangle;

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
}

pub const N: usize = 708;
pub const SIZE: f32 = 1000.0;

pub fn height(x: f32, z: f32) -> f32 {
    20.0 + 10.0 * (x * 0.013).sin() * (z * 0.017).cos()
        + 8.0 * ((x + z) * 0.041).sin()
        + 2.0 * (x * 0.2).cos()
}

/// The bench world: an `N × N`-quad height field over `SIZE × SIZE` units plus 1,000 boxes.
pub fn scene() -> Vec<Triangle> {
    scene_sized(N, SIZE)
}

/// The height field at `n × n` quads over `size × size` units, plus the 1,000 boxes.
pub fn scene_sized(n: usize, size: f32) -> Vec<Triangle> {
    let mut t = Vec::with_capacity(2 * n * n + 12_000);
    let cell = size / n as f32;
    let p = |i: usize, j: usize| {
        let (x, z) = (i as f32 * cell, j as f32 * cell);
        V3d::new(x, height(x, z), z)
    };
    for i in 0..n {
        for j in 0..n {
            // Normals up: (v1−v0)×(v2−v0) has +y.
            t.push([p(i, j), p(i, j + 1), p(i + 1, j)]);
            t.push([p(i + 1, j), p(i, j + 1), p(i + 1, j + 1)]);
        }
    }
    let mut rng = Rng(0xB0C5);
    for _ in 0..1000 {
        let c = V3d::new(rng.unit() * size, 0.0, rng.unit() * size);
        let c = V3d::new(c.x, height(c.x, c.z), c.z);
        let h = V3d::new(
            1.0 + rng.unit() * 4.0,
            2.0 + rng.unit() * 8.0,
            1.0 + rng.unit() * 4.0,
        );
        let v = |k: usize| {
            c + V3d::new(
                if k & 1 != 0 { h.x } else { -h.x },
                if k & 2 != 0 { h.y } else { 0.0 },
                if k & 4 != 0 { h.z } else { -h.z },
            )
        };
        for q in [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ] {
            t.push([v(q[0]), v(q[1]), v(q[2])]);
            t.push([v(q[0]), v(q[2]), v(q[3])]);
        }
    }
    t
}

pub fn random_rays(b: &BBox, n: usize) -> Vec<Line> {
    let mut rng = Rng(1);
    let p = |rng: &mut Rng| b.inf + V3d::new(rng.unit(), rng.unit(), rng.unit()) * (b.sup - b.inf);
    (0..n)
        .map(|_| Line::new(p(&mut rng), p(&mut rng)))
        .collect()
}

pub fn camera_rays() -> Vec<Line> {
    let eye = V3d::new(100.0, 80.0, 100.0);
    let at = (V3d::new(600.0, 10.0, 600.0) - eye).normalize();
    let right = V3d::Y.cross(at).normalize();
    let up = at.cross(right);
    let ltm = RwMatrix::new(right, up, at, eye);
    let view = CameraView {
        view_window: V2d::new(0.5, 0.3125),
        view_offset: V2d::ZERO,
        near: 0.5,
        far: 1500.0,
        projection: CameraProjection::Perspective,
    };
    let mut v = Vec::new();
    for y in 0..25 {
        for x in 0..40 {
            let px = V2d::new(x as f32 * 16.0 + 8.0, y as f32 * 16.0 + 8.0);
            v.push(camera_calc_pixel_ray(&ltm, &view, (640, 400), px).unwrap());
        }
    }
    v
}

/// `n` spheres of radius 2–6 near the surface of the bench world.
pub fn spheres(n: usize) -> Vec<Sphere> {
    spheres_in(n, SIZE)
}

/// `n` spheres of radius 2–6 near the surface of a world `size` units wide.
pub fn spheres_in(n: usize, size: f32) -> Vec<Sphere> {
    let mut rng = Rng(7);
    (0..n)
        .map(|_| {
            let (x, z) = (rng.unit() * size, rng.unit() * size);
            Sphere {
                center: V3d::new(x, height(x, z) + rng.unit() * 4.0 - 2.0, z),
                radius: 2.0 + rng.unit() * 4.0,
            }
        })
        .collect()
}
