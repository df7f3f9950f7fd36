//! RpCollision line queries against Intel Embree 3 (Debian's `libembree-dev`, through the
//! `embree` crate) on the collision bench's ≥ 1 M-triangle world (`scene/mod.rs`). Off by
//! default: `apt-get install libembree-dev`, then
//! `cargo bench -p rw-world --features embree --bench embree`.
//!
//! The same 1,000 segments per iteration for both: a 40 × 25 grid of camera pixel rays
//! (coherent) and random segments through the world box (incoherent). rwkit:
//! `CollisionWorld::first_hit` (RenderWare's one-sided test, front-to-back walk). Embree:
//! `rtcIntersect1` with `tnear = 0, tfar = 1` over the segment `start + t·delta` (the coherent
//! context flag for camera rays), and `rtcIntersect1M`-style streams
//! (`intersect_stream_aos`) of the 1,000 rays. Embree's test is two-sided (Debian builds it
//! without back-face culling), so before timing the bench prints how many rays get the same
//! first hit from both (downward camera rays meet front faces first).

mod scene;

use std::hint::black_box;
use std::time::Instant;

use cgmath::{Vector3, Vector4};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use embree::{
    CommittedScene, Device, Geometry, IntersectContext, Ray, RayHit, Scene, TriangleMesh,
};
use rw_world::collision::{self, CollisionWorld, Line};
use rw_world::simple_bsp::build_world;
use scene::{camera_rays, random_rays};

fn embree_ray(l: &Line) -> RayHit {
    let d = l.delta();
    RayHit::new(Ray::segment(
        Vector3::new(l.start.x, l.start.y, l.start.z),
        Vector3::new(d.x, d.y, d.z),
        0.0,
        1.0,
    ))
}

fn embree_first(s: &CommittedScene, l: &Line, coherent: bool) -> Option<f32> {
    let mut ctx = if coherent {
        IntersectContext::coherent()
    } else {
        IntersectContext::incoherent()
    };
    let mut r = embree_ray(l);
    s.intersect(&mut ctx, &mut r);
    r.hit.hit().then_some(r.ray.tfar)
}

fn bench(c: &mut Criterion) {
    let tris = scene::scene();
    let mut world = build_world(&tris, 8192, None);
    collision::world_build_data(&mut world).unwrap();
    let t0 = Instant::now();
    let cw = CollisionWorld::new(&world);
    cw.prepare();
    let t_ours = t0.elapsed();
    let device = Device::new();
    let t0 = Instant::now();
    let mut mesh = TriangleMesh::unanimated(&device, tris.len(), 3 * tris.len());
    {
        let mut v = mesh.vertex_buffer.map();
        for (i, p) in tris.iter().flatten().enumerate() {
            v[i] = Vector4::new(p.x, p.y, p.z, 0.0);
        }
    }
    {
        let mut ix = mesh.index_buffer.map();
        for i in 0..tris.len() {
            let k = 3 * i as u32;
            ix[i] = Vector3::new(k, k + 1, k + 2);
        }
    }
    let mut geometry = Geometry::Triangle(mesh);
    geometry.commit();
    let mut es = Scene::new(&device);
    es.attach_geometry(geometry);
    let committed = es.commit();
    let t_embree = t0.elapsed();
    eprintln!(
        "scene: {} triangles; CollisionWorld::new + prepare {t_ours:.2?}, Embree scene build {t_embree:.2?}",
        tris.len()
    );
    let rays = [
        ("camera", camera_rays(), true),
        ("random", random_rays(&world.bounding_box(), 1000), false),
    ];
    for (name, rs, coherent) in &rays {
        let same = rs
            .iter()
            .filter(|l| {
                match (
                    cw.first_hit(l).unwrap(),
                    embree_first(&committed, l, *coherent),
                ) {
                    (Some(a), Some(b)) => (a.2 - b).abs() < 1e-4,
                    (None, None) => true,
                    _ => false,
                }
            })
            .count();
        let hits = rs
            .iter()
            .filter(|l| embree_first(&committed, l, *coherent).is_some())
            .count();
        eprintln!(
            "{name} rays: the same first hit (±1e-4) for {same} of {} rays; Embree hits {hits} (two-sided)",
            rs.len()
        );
    }
    let mut g = c.benchmark_group("embree");
    g.sample_size(20);
    for (name, rs, coherent) in &rays {
        g.throughput(Throughput::Elements(rs.len() as u64));
        g.bench_function(format!("rwkit_ray_{name}_first"), |b| {
            b.iter(|| {
                for l in rs {
                    black_box(cw.first_hit(l).unwrap());
                }
            })
        });
        g.bench_function(format!("embree_ray_{name}_first"), |b| {
            b.iter(|| {
                for l in rs {
                    black_box(embree_first(&committed, l, *coherent));
                }
            })
        });
        let stream: Vec<RayHit> = rs.iter().map(embree_ray).collect();
        g.bench_function(format!("embree_stream_{name}_first"), |b| {
            b.iter(|| {
                let mut v = stream.clone();
                let mut ctx = if *coherent {
                    IntersectContext::coherent()
                } else {
                    IntersectContext::incoherent()
                };
                committed.intersect_stream_aos(&mut ctx, &mut v);
                black_box(v);
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
