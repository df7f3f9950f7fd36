//! Callgrind probe for sphere queries: the `collision` bench's height field and boxes at a
//! 300 × 300 grid (same triangle density, 192,000 triangles), 1,000 spheres of radius 2–6
//! through `CollisionWorld::for_all_intersections`; prints the number of triangles reported.
//! See docs/perf/sphere4.md for the command.
use rw_core::types::{Sphere, V3d};
use rw_world::collision::{self, CollisionWorld, Intersection};
use rw_world::simple_bsp::{build_world, Triangle};
use std::ops::ControlFlow;
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn unit(&mut self) -> f32 {
        (self.next() >> 40) as f32 / (1u64 << 24) as f32
    }
}

const N: usize = 300;
const SIZE: f32 = 424.0;

fn height(x: f32, z: f32) -> f32 {
    20.0 + 10.0 * (x * 0.013).sin() * (z * 0.017).cos()
        + 8.0 * ((x + z) * 0.041).sin()
        + 2.0 * (x * 0.2).cos()
}

fn scene() -> Vec<Triangle> {
    let mut t = Vec::with_capacity(2 * N * N + 12_000);
    let cell = SIZE / N as f32;
    let p = |i: usize, j: usize| {
        let (x, z) = (i as f32 * cell, j as f32 * cell);
        V3d::new(x, height(x, z), z)
    };
    for i in 0..N {
        for j in 0..N {
            // Normals up: (v1−v0)×(v2−v0) has +y.
            t.push([p(i, j), p(i, j + 1), p(i + 1, j)]);
            t.push([p(i + 1, j), p(i, j + 1), p(i + 1, j + 1)]);
        }
    }
    let mut rng = Rng(0xB0C5);
    for _ in 0..1000 {
        let c = V3d::new(rng.unit() * SIZE, 0.0, rng.unit() * SIZE);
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

fn spheres(n: usize) -> Vec<Sphere> {
    let mut rng = Rng(7);
    (0..n)
        .map(|_| {
            let (x, z) = (rng.unit() * SIZE, rng.unit() * SIZE);
            Sphere {
                center: V3d::new(x, height(x, z) + rng.unit() * 4.0 - 2.0, z),
                radius: 2.0 + rng.unit() * 4.0,
            }
        })
        .collect()
}

#[inline(never)]
fn run(cw: &CollisionWorld<'_>, sph: &[Sphere]) -> u32 {
    let mut n = 0u32;
    for s in sph {
        cw.for_all_intersections(&Intersection::Sphere(*s), |_, _, _| {
            n += 1;
            ControlFlow::Continue(())
        })
        .unwrap();
    }
    n
}
fn main() {
    let tris = scene();
    let mut world = build_world(&tris, 8192, None);
    collision::world_build_data(&mut world).unwrap();
    let cw = CollisionWorld::new(&world);
    cw.prepare();
    let sph = spheres(1000);
    let a = run(&cw, &sph);
    println!("{a}");
}
