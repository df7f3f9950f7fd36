//! RpCollision against parry3d on a ≥ 1 M-triangle world (docs/PERFORMANCE.md).
//!
//! The scene (`scene/mod.rs`): a 708 × 708-quad height field (1,002,528 triangles over 1000 × 1000 units,
//! heights 0–40) plus 1,000 axis-aligned boxes (12,000 triangles), built into an RpWorld with
//! `simple_bsp::build_world` (median splits, ≤ 8,192 triangles per sector), then
//! `RpCollisionWorldBuildData`. parry3d gets the same triangles as one `TriMesh` (its BVH).
//!
//! Queries, the same for both, 1,000 per iteration:
//! * `ray_random_first` / `ray_random_all`: segments between random points of the world box;
//! * `ray_camera_first` / `ray_camera_all`: a 40 × 25 grid of pixel rays of a camera above the
//!   terrain (`RwCameraCalcPixelRay`), coherent neighbours;
//! * `sphere`: spheres of radius 2–6 centred near the terrain surface, all triangles touched.
//!
//! rwkit: `CollisionWorld::first_hit` (front-to-back walk with far clip) and
//! `for_all_intersections` (every hit, one-sided R-LT test); parry3d, with the same
//! one-sided semantics: `cast_local_ray_with_culling(IgnoreBackfaces)` (nearest front-face
//! hit; `parry3d_first_twosided` is the two-sided `cast_local_ray`, for reference) and a BVH
//! leaf walk with a front-face check and `Triangle::cast_local_ray` per leaf (every hit);
//! spheres: `Bvh::intersect_aabb` + `Triangle::distance_to_local_point ≤ r`.

mod scene;

use std::hint::black_box;
use std::ops::ControlFlow;
use std::time::Instant;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use parry3d::query::{PointQuery, Ray, RayCast, RayCullingMode};
use parry3d::shape::TriMesh;
use rw_core::types::{Sphere, V3d};
use rw_world::collision::{self, CollisionWorld, Intersection, Line};
use rw_world::simple_bsp::build_world;
use scene::{camera_rays, random_rays, scene, spheres};

fn pv(v: V3d) -> parry3d::math::Vector {
    parry3d::math::Vector::new(v.x, v.y, v.z)
}

fn parry_ray(l: &Line) -> Ray {
    Ray::new(pv(l.start), pv(l.delta()))
}

fn parry_all_hits(mesh: &TriMesh, l: &Line) -> usize {
    let ray = parry_ray(l);
    let mut n = 0;
    for leaf in mesh
        .bvh()
        .leaves(|node| node.aabb().intersects_local_ray(&ray, 1.0))
    {
        let t = mesh.triangle(leaf);
        // Front faces only, as RenderWare (R-LT-1) and `RayCullingMode::IgnoreBackfaces`.
        if t.scaled_normal().dot(ray.dir) < 0.0 && t.cast_local_ray(&ray, 1.0, true).is_some() {
            n += 1;
        }
    }
    n
}

/// parry3d's nearest front-face hit (the first hit RenderWare's one-sided test finds).
fn parry_first(mesh: &TriMesh, l: &Line) -> Option<f32> {
    mesh.cast_local_ray_with_culling(&parry_ray(l), 1.0, RayCullingMode::IgnoreBackfaces)
        .map(|h| h.time_of_impact)
}

fn parry_sphere(mesh: &TriMesh, s: &Sphere) -> usize {
    let c = pv(s.center);
    let r = parry3d::math::Vector::splat(s.radius);
    let aabb = parry3d::bounding_volume::Aabb::new(c - r, c + r);
    mesh.bvh()
        .intersect_aabb(&aabb)
        .filter(|&i| mesh.triangle(i).distance_to_local_point(c, true) <= s.radius)
        .count()
}

/// The number of triangles a query reports (`RpCollisionWorldForAllIntersections`).
fn hits(cw: &CollisionWorld<'_>, q: &Intersection) -> usize {
    let mut n = 0;
    cw.for_all_intersections(q, |_, _, _| {
        n += 1;
        ControlFlow::Continue(())
    })
    .unwrap();
    n
}

fn bench(c: &mut Criterion) {
    let tris = scene();
    let t0 = Instant::now();
    let mut world = build_world(&tris, 8192, None);
    let t_bsp = t0.elapsed();
    let t0 = Instant::now();
    collision::world_build_data(&mut world).unwrap();
    let t_tree = t0.elapsed();
    let verts: Vec<_> = tris.iter().flatten().map(|&v| pv(v)).collect();
    let idx: Vec<[u32; 3]> = (0..tris.len() as u32)
        .map(|i| [3 * i, 3 * i + 1, 3 * i + 2])
        .collect();
    let t0 = Instant::now();
    let mesh = TriMesh::new(verts, idx).unwrap();
    let t_parry = t0.elapsed();
    let t0 = Instant::now();
    let cw = CollisionWorld::new(&world);
    let t_cw = t0.elapsed();
    let t0 = Instant::now();
    cw.prepare();
    let t_prep = t0.elapsed();
    // The per-sector structures alone (the previous query path), for comparison.
    let mut cws = CollisionWorld::new(&world);
    cws.set_world_accel(false);
    cws.prepare();
    eprintln!(
        "scene: {} triangles, {} sectors; world BSP {:.2?}, RpCollisionWorldBuildData {:.2?}, CollisionWorld::new {:.2?}, prepare (sector + world BVHs) {:.2?}, parry3d TriMesh::new {:.2?}",
        tris.len(),
        cw.walk().sectors().len(),
        t_bsp,
        t_tree,
        t_cw,
        t_prep,
        t_parry
    );
    let rays = [
        ("random", random_rays(&world.bounding_box(), 1000)),
        ("camera", camera_rays()),
    ];
    let sph = spheres(1000);
    // Same answers (hit counts) before timing: a sanity check of the comparison.
    for (name, rs) in &rays {
        let ours: usize = rs.iter().map(|l| hits(&cw, &Intersection::Line(*l))).sum();
        let theirs: usize = rs.iter().map(|l| parry_all_hits(&mesh, l)).sum();
        let firsts = rs
            .iter()
            .filter(|l| cw.first_hit(l).unwrap().is_some())
            .count();
        let pfirsts = rs
            .iter()
            .filter(|l| parry_first(&mesh, l).is_some())
            .count();
        let near = rs
            .iter()
            .filter(
                |l| match (cw.first_hit(l).unwrap(), parry_first(&mesh, l)) {
                    (Some(a), Some(b)) => (a.2 - b).abs() < 1e-4,
                    (None, None) => true,
                    _ => false,
                },
            )
            .count();
        eprintln!("{name} rays: rwkit {ours} front-face hits ({firsts} rays hit), parry3d {theirs} front-face hits ({pfirsts} rays hit); same first-hit distance (±1e-4) for {near} of {} rays", rs.len());
    }
    let ours: usize = sph
        .iter()
        .map(|s| hits(&cw, &Intersection::Sphere(*s)))
        .sum();
    let theirs: usize = sph.iter().map(|s| parry_sphere(&mesh, s)).sum();
    eprintln!("spheres: rwkit {ours} triangles, parry3d {theirs}");

    // Interleaved ratios: on a shared machine the load drifts between criterion's separate
    // measurements, so time rwkit and parry3d in alternation, 31 rounds of the 1,000
    // queries each, and print the median (and range) of the per-round ratios. Each round
    // runs each side four times in a row and times every run: the first starts with the
    // other library's data in the caches ("cold"), the second has run once before
    // ("warm"), the fourth is in the steady state criterion measures ("steady": caches and
    // branch predictors trained on the set).
    let ratio = |name: &str, ours: &dyn Fn(), theirs: &dyn Fn()| {
        let time = |f: &dyn Fn()| {
            let t0 = Instant::now();
            f();
            t0.elapsed().as_secs_f64()
        };
        let runs = |f: &dyn Fn()| [time(f), time(f), time(f), time(f)];
        let (mut cold, mut warm, mut steady) = (Vec::new(), Vec::new(), Vec::new());
        let (mut to, mut tt) = (Vec::new(), Vec::new());
        for _ in 0..31 {
            let (a, b) = (runs(ours), runs(theirs));
            cold.push(b[0] / a[0]);
            warm.push(b[1] / a[1]);
            steady.push(b[3] / a[3]);
            to.push(a[3]);
            tt.push(b[3]);
        }
        for v in [&mut cold, &mut warm, &mut steady, &mut to, &mut tt] {
            v.sort_by(f64::total_cmp);
        }
        let med = |v: &[f64]| format!("{:.2}x (range {:.2}-{:.2})", v[15], v[0], v[30]);
        eprintln!(
            "interleaved {name}: rwkit {:.1} K/s, parry3d {:.1} K/s (steady); rwkit/parry3d median steady {}, warm {}, cold {}",
            1.0 / to[15],
            1.0 / tt[15],
            med(&steady),
            med(&warm),
            med(&cold)
        );
    };
    for (name, rs) in &rays {
        ratio(
            &format!("{name} first hit"),
            &|| {
                for l in rs {
                    black_box(cw.first_hit(l).unwrap());
                }
            },
            &|| {
                for l in rs {
                    black_box(parry_first(&mesh, l));
                }
            },
        );
        ratio(
            &format!("{name} all hits"),
            &|| {
                for l in rs {
                    black_box(hits(&cw, &Intersection::Line(*l)));
                }
            },
            &|| {
                for l in rs {
                    black_box(parry_all_hits(&mesh, l));
                }
            },
        );
    }
    ratio(
        "spheres",
        &|| {
            for s in &sph {
                black_box(hits(&cw, &Intersection::Sphere(*s)));
            }
        },
        &|| {
            for s in &sph {
                black_box(parry_sphere(&mesh, s));
            }
        },
    );

    let mut g = c.benchmark_group("collision");
    g.sample_size(10);
    g.measurement_time(std::time::Duration::from_secs(3));
    g.warm_up_time(std::time::Duration::from_millis(500));
    for (name, rs) in &rays {
        g.throughput(Throughput::Elements(rs.len() as u64));
        g.bench_function(BenchmarkId::new("rwkit_first", name), |b| {
            b.iter(|| {
                for l in rs {
                    black_box(cw.first_hit(l).unwrap());
                }
            })
        });
        g.bench_function(BenchmarkId::new("rwkit_sector_first", name), |b| {
            b.iter(|| {
                for l in rs {
                    black_box(cws.first_hit(l).unwrap());
                }
            })
        });
        g.bench_function(BenchmarkId::new("parry3d_first", name), |b| {
            b.iter(|| {
                for l in rs {
                    black_box(parry_first(&mesh, l));
                }
            })
        });
        // Two-sided (stops at back faces too: less work, a different answer): for reference.
        g.bench_function(BenchmarkId::new("parry3d_first_twosided", name), |b| {
            b.iter(|| {
                for l in rs {
                    black_box(mesh.cast_local_ray(&parry_ray(l), 1.0, true));
                }
            })
        });
        g.bench_function(BenchmarkId::new("rwkit_all", name), |b| {
            b.iter(|| {
                for l in rs {
                    black_box(hits(&cw, &Intersection::Line(*l)));
                }
            })
        });
        g.bench_function(BenchmarkId::new("rwkit_sector_all", name), |b| {
            b.iter(|| {
                for l in rs {
                    black_box(hits(&cws, &Intersection::Line(*l)));
                }
            })
        });
        g.bench_function(BenchmarkId::new("parry3d_all", name), |b| {
            b.iter(|| {
                for l in rs {
                    black_box(parry_all_hits(&mesh, l));
                }
            })
        });
    }
    g.throughput(Throughput::Elements(sph.len() as u64));
    g.bench_function("rwkit_sphere", |b| {
        b.iter(|| {
            for s in &sph {
                black_box(hits(&cw, &Intersection::Sphere(*s)));
            }
        })
    });
    g.bench_function("rwkit_sector_sphere", |b| {
        b.iter(|| {
            for s in &sph {
                black_box(hits(&cws, &Intersection::Sphere(*s)));
            }
        })
    });
    g.bench_function("parry3d_sphere", |b| {
        b.iter(|| {
            for s in &sph {
                black_box(parry_sphere(&mesh, s));
            }
        })
    });
    g.finish();
    // Tree build alone (one 8,192-triangle sector's worth, the unit the world build repeats).
    let sector = cw.walk().sectors()[0];
    let st = collision::sector_triangles(sector);
    c.bench_function("colltree_build_8192", |b| {
        b.iter(|| black_box(collision::tree::build(&sector.vertices, &st)))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
