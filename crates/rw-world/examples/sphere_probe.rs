//! Callgrind probe for sphere queries: the `collision` bench's height field and boxes at a
//! 300 × 300 grid (same triangle density, 192,000 triangles), 1,000 spheres of radius 2–6
//! through `CollisionWorld::for_all_intersections`; prints the number of triangles reported.
//! See docs/perf/sphere4.md for the command.
use rw_core::types::Sphere;
use rw_world::collision::{self, CollisionWorld, Intersection};
use rw_world::simple_bsp::build_world;
use std::ops::ControlFlow;
#[path = "../benches/scene/mod.rs"]
mod scene;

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
    let tris = scene::scene_sized(300, 424.0);
    let mut world = build_world(&tris, 8192, None);
    collision::world_build_data(&mut world).unwrap();
    let cw = CollisionWorld::new(&world);
    cw.prepare();
    let sph = scene::spheres_in(1000, 424.0);
    let a = run(&cw, &sph);
    println!("{a}");
}
