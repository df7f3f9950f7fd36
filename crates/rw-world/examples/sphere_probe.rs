//! Callgrind probe for sphere queries: the `collision` bench's height field and boxes at a
//! 300 × 300 grid (same triangle density, 192,000 triangles), 1,000 spheres of radius 2–6
//! through `CollisionWorld::for_all_intersections`; prints the number of triangles reported
//! and the best time of 20 runs.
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
    // `SPHERE_PROBE_N=708` gives the bench's full-size world (same density).
    let n: usize = std::env::var("SPHERE_PROBE_N")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(300);
    let size = 1000.0 * n as f32 / 708.0;
    let tris = scene::scene_sized(n, size);
    let mut world = build_world(&tris, 8192, None);
    collision::world_build_data(&mut world).unwrap();
    let cw = CollisionWorld::new(&world);
    cw.prepare();
    let sph = scene::spheres_in(1000, size);
    let a = run(&cw, &sph);
    // Best of 20 timings (not for callgrind, which counts only the first run's
    // instructions the same way every time). `SPHERE_PROBE_COLD=1` writes 128 MiB before
    // each, so that every run starts from memory, not from the caches.
    let cold = std::env::var_os("SPHERE_PROBE_COLD").is_some();
    let mut flush = vec![0u8; if cold { 128 << 20 } else { 0 }];
    let best = (0..20)
        .map(|i| {
            flush.iter_mut().for_each(|b| *b = i as u8);
            std::hint::black_box(&flush);
            let t = std::time::Instant::now();
            std::hint::black_box(run(&cw, &sph));
            t.elapsed()
        })
        .min()
        .unwrap_or_default();
    println!("{a} triangles; best of 20: {:.2?} per 1,000 spheres", best);
}
