//! Timing and callgrind probe for collision queries on the `collision` bench's scene (its
//! height field and boxes, `benches/scene/mod.rs`): 1,000 queries through
//! `CollisionWorld::for_all_intersections` / `first_hit`; prints the number of triangles
//! reported and the best and median time of 20 runs, and the memory the prepared world takes
//! (resident-set growth over `CollisionWorld::new` + `prepare`).
//!
//! * `PROBE_QUERY` = `sphere` (default), `camera-first`, `camera-all`, `random-first` or
//!   `random-all`: the bench's spheres, camera pixel rays or random segments;
//! * `PROBE_N` = the grid size (default 300: 192,000 triangles; 708 is the bench's full
//!   world, 1,014,528 triangles, at the same density);
//! * `PROBE_COLD=1` writes 128 MiB before each timed run, so that it starts from memory;
//! * `PROBE_FRESH=1` (spheres) gives each timed run 1,000 new spheres, so that nothing
//!   repeats between runs (branch predictors cannot learn the set);
//! * `PROBE_DISTINCT=k` (spheres) repeats only `k` distinct spheres to make up the 1,000 (a
//!   working set that stays in the caches);
//! * `PROBE_SEQ=1` also prints six consecutive runs after writing 128 MiB, three times (how
//!   many runs the caches take to warm up).
//!
//! ```sh
//! cargo build --release -p rw-world --example collision_probe
//! PROBE_N=708 PROBE_QUERY=camera-first target/release/examples/collision_probe
//! valgrind --tool=callgrind --toggle-collect='collision_probe::run' \
//!   target/release/examples/collision_probe
//! ```
use rw_core::world_walk::SectorId;
use rw_world::collision::{self, CollisionTriangle, CollisionWorld, Intersection, Line};
use rw_world::simple_bsp::build_world;
use std::ops::ControlFlow;
#[path = "../benches/scene/mod.rs"]
mod scene;

/// The queries of one run.
enum Queries {
    Spheres(Vec<rw_core::types::Sphere>),
    First(Vec<Line>),
    All(Vec<Line>),
}

#[inline(never)]
fn run(cw: &CollisionWorld<'_>, q: &Queries) -> u32 {
    let mut n = 0u32;
    let mut count = |_: SectorId, _: &CollisionTriangle, _: f32| {
        n += 1;
        ControlFlow::Continue(())
    };
    match q {
        Queries::Spheres(v) => {
            for s in v {
                cw.for_all_intersections(&Intersection::Sphere(*s), &mut count)
                    .unwrap();
            }
        }
        Queries::All(v) => {
            for l in v {
                cw.for_all_intersections(&Intersection::Line(*l), &mut count)
                    .unwrap();
            }
        }
        Queries::First(v) => {
            for l in v {
                n += u32::from(cw.first_hit(l).unwrap().is_some());
            }
        }
    }
    n
}

/// This process's resident memory in MiB (Linux `/proc/self/status`), if known.
fn resident_mib() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmRSS:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

/// 1,000 new spheres like the bench's (radius 2–6 near the surface).
fn fresh_spheres(rng: &mut scene::Rng, size: f32) -> Vec<rw_core::types::Sphere> {
    (0..1000)
        .map(|_| {
            let (x, z) = (rng.unit() * size, rng.unit() * size);
            let y = scene::height(x, z) + rng.unit() * 4.0 - 2.0;
            rw_core::types::Sphere {
                center: rw_core::types::V3d::new(x, y, z),
                radius: 2.0 + rng.unit() * 4.0,
            }
        })
        .collect()
}

fn main() {
    let var = |k: &str| std::env::var(k).ok();
    let n: usize = var("PROBE_N").and_then(|v| v.parse().ok()).unwrap_or(300);
    let size = 1000.0 * n as f32 / 708.0;
    let tris = scene::scene_sized(n, size);
    let mut world = build_world(&tris, 8192, None);
    collision::world_build_data(&mut world).unwrap();
    let before = resident_mib();
    let cw = CollisionWorld::new(&world);
    cw.prepare();
    if let (Some(a), Some(b)) = (before, resident_mib()) {
        println!(
            "{} triangles; CollisionWorld::new + prepare: {:.0} MiB resident ({:.0} bytes a triangle)",
            tris.len(),
            b - a,
            (b - a) * 1048576.0 / tris.len() as f64
        );
    }
    let kind = var("PROBE_QUERY").unwrap_or_else(|| "sphere".into());
    let random = || scene::random_rays(&world.bounding_box(), 1000);
    let q = match kind.as_str() {
        "sphere" => {
            // PROBE_DISTINCT=k: only k distinct spheres, repeated to 1,000 (a working set
            // that stays in the caches).
            let k: usize = var("PROBE_DISTINCT")
                .and_then(|v| v.parse().ok())
                .unwrap_or(1000);
            let s = scene::spheres_in(k.clamp(1, 1000), size);
            Queries::Spheres((0..1000).map(|i| s[i % s.len()]).collect())
        }
        "camera-first" => Queries::First(scene::camera_rays()),
        "camera-all" => Queries::All(scene::camera_rays()),
        "random-first" => Queries::First(random()),
        "random-all" => Queries::All(random()),
        other => panic!(
            "PROBE_QUERY {other}: sphere, camera-first, camera-all, random-first or random-all"
        ),
    };
    let a = run(&cw, &q);
    // Best of 20 timings (not for callgrind, which counts every run's instructions the
    // same way every time).
    let cold = var("PROBE_COLD").is_some();
    let mut flush = vec![0u8; if cold { 128 << 20 } else { 0 }];
    let fresh = var("PROBE_FRESH").is_some() && kind == "sphere";
    let mut rng = scene::Rng(99);
    let mut times: Vec<_> = (0..20)
        .map(|i| {
            flush.iter_mut().for_each(|b| *b = i as u8);
            std::hint::black_box(&flush);
            let other = fresh.then(|| Queries::Spheres(fresh_spheres(&mut rng, size)));
            let t = std::time::Instant::now();
            std::hint::black_box(run(&cw, other.as_ref().unwrap_or(&q)));
            t.elapsed()
        })
        .collect();
    if var("PROBE_SEQ").is_some() {
        // Six consecutive runs after writing 128 MiB: how fast the caches warm up.
        let mut flush = vec![0u8; 128 << 20];
        for k in 0..3u8 {
            flush.iter_mut().for_each(|b| *b = k);
            std::hint::black_box(&flush);
            let seq: Vec<_> = (0..6)
                .map(|_| {
                    let t = std::time::Instant::now();
                    std::hint::black_box(run(&cw, &q));
                    format!("{:.2?}", t.elapsed())
                })
                .collect();
            println!("after a flush: {}", seq.join(", "));
        }
    }
    times.sort();
    println!(
        "{kind}: {a} reported; best of 20: {:.2?}, median {:.2?} per 1,000 queries",
        times[0], times[10]
    );
}
