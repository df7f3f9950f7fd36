//! RpCollision against parry3d on a ≥ 1 M-triangle world (docs/PERFORMANCE.md).
//!
//! The scene: a 708 × 708-quad height field (1,002,528 triangles over 1000 × 1000 units,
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

use std::hint::black_box;
use std::ops::ControlFlow;
use std::time::Instant;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use parry3d::query::{PointQuery, Ray, RayCast, RayCullingMode};
use parry3d::shape::TriMesh;
use rw_core::frustum::{CameraProjection, CameraView};
use rw_core::types::{BBox, RwMatrix, Sphere, V2d, V3d};
use rw_world::collision::{self, CollisionWorld, Intersection, Line};
use rw_world::pick::camera_calc_pixel_ray;
use rw_world::simple_bsp::{build_world, Triangle};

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

const N: usize = 708;
const SIZE: f32 = 1000.0;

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

fn random_rays(b: &BBox, n: usize) -> Vec<Line> {
    let mut rng = Rng(1);
    let p = |rng: &mut Rng| b.inf + V3d::new(rng.unit(), rng.unit(), rng.unit()) * (b.sup - b.inf);
    (0..n)
        .map(|_| Line::new(p(&mut rng), p(&mut rng)))
        .collect()
}

fn camera_rays() -> Vec<Line> {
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
        let ours: usize = rs
            .iter()
            .map(|l| {
                let mut n = 0;
                cw.for_all_intersections(&Intersection::Line(*l), |_, _, _| {
                    n += 1;
                    ControlFlow::Continue(())
                })
                .unwrap();
                n
            })
            .sum();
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
        .map(|s| {
            let mut n = 0;
            cw.for_all_intersections(&Intersection::Sphere(*s), |_, _, _| {
                n += 1;
                ControlFlow::Continue(())
            })
            .unwrap();
            n
        })
        .sum();
    let theirs: usize = sph.iter().map(|s| parry_sphere(&mesh, s)).sum();
    eprintln!("spheres: rwkit {ours} triangles, parry3d {theirs}");

    // Interleaved ratios: on a shared machine the load drifts between criterion's separate
    // measurements, so time rwkit and parry3d in alternation, 31 rounds of the 1,000
    // queries each, and print the median (and range) of the per-round ratios.
    let ratio = |name: &str, ours: &dyn Fn(), theirs: &dyn Fn()| {
        let mut r = Vec::new();
        let (mut to, mut tt) = (Vec::new(), Vec::new());
        for _ in 0..31 {
            let t0 = Instant::now();
            ours();
            let a = t0.elapsed().as_secs_f64();
            let t0 = Instant::now();
            theirs();
            let b = t0.elapsed().as_secs_f64();
            r.push(b / a);
            to.push(a);
            tt.push(b);
        }
        for v in [&mut r, &mut to, &mut tt] {
            v.sort_by(f64::total_cmp);
        }
        eprintln!(
            "interleaved {name}: rwkit {:.1} K/s, parry3d {:.1} K/s, rwkit/parry3d median {:.2}x (range {:.2}-{:.2})",
            1.0 / to[15],
            1.0 / tt[15],
            r[15],
            r[0],
            r[30]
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
                    let mut n = 0u32;
                    cw.for_all_intersections(&Intersection::Line(*l), |_, _, _| {
                        n += 1;
                        ControlFlow::Continue(())
                    })
                    .unwrap();
                    black_box(n);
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
                let mut n = 0u32;
                cw.for_all_intersections(&Intersection::Sphere(*s), |_, _, _| {
                    n += 1;
                    ControlFlow::Continue(())
                })
                .unwrap();
                black_box(n);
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
                    let mut n = 0u32;
                    cw.for_all_intersections(&Intersection::Line(*l), |_, _, _| {
                        n += 1;
                        ControlFlow::Continue(())
                    })
                    .unwrap();
                    black_box(n);
                }
            })
        });
        g.bench_function(BenchmarkId::new("rwkit_sector_all", name), |b| {
            b.iter(|| {
                for l in rs {
                    let mut n = 0u32;
                    cws.for_all_intersections(&Intersection::Line(*l), |_, _, _| {
                        n += 1;
                        ControlFlow::Continue(())
                    })
                    .unwrap();
                    black_box(n);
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
                let mut n = 0u32;
                cw.for_all_intersections(&Intersection::Sphere(*s), |_, _, _| {
                    n += 1;
                    ControlFlow::Continue(())
                })
                .unwrap();
                black_box(n);
            }
        })
    });
    g.bench_function("rwkit_sector_sphere", |b| {
        b.iter(|| {
            for s in &sph {
                let mut n = 0u32;
                cws.for_all_intersections(&Intersection::Sphere(*s), |_, _, _| {
                    n += 1;
                    ControlFlow::Continue(())
                })
                .unwrap();
                black_box(n);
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
