//! RtWorldImportCreateWorld on generated terrain: a 708 × 708 height-field grid
//! (1,002,528 triangles, 3 materials), default parameters without conditioning, with the
//! `RwDefault` and `Median` schemes; plus a 200k-triangle terrain (`RwDefault`, `Sah`). The baseline is a plain
//! O(n log n) pass over the same data measured in the same run: sorting the 3·n vertex
//! x-coordinate keys of the triangles.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use rw_core::material::Material;
use rw_core::stream::LibraryId;
use rw_core::types::V3d;
use rw_world::worldimport::{
    build_world, BuildOptions, ImportParams, ImportTriangle, ImportVertex, ImportWorld, Scheme,
};

/// An n × n terrain of unit quads with a rolling height field.
fn terrain(n: usize) -> ImportWorld {
    let mut w = ImportWorld::new();
    for _ in 0..3 {
        w.materials.push(Material::new(LibraryId::DEFAULT));
    }
    for z in 0..=n {
        for x in 0..=n {
            let (fx, fz) = (x as f32, z as f32);
            let h =
                8.0 * (fx * 0.05).sin() * (fz * 0.07).cos() + 2.0 * (fx * 0.31 + fz * 0.17).sin();
            w.vertices.push(ImportVertex::at(V3d::new(fx, h, fz)));
        }
    }
    let id = |x: usize, z: usize| (z * (n + 1) + x) as i32;
    for z in 0..n {
        for x in 0..n {
            let m = ((x / 64 + z / 64) % 3) as i32;
            let (a, b, c, d) = (id(x, z), id(x + 1, z), id(x + 1, z + 1), id(x, z + 1));
            w.triangles.push(ImportTriangle::new([a, d, b], m));
            w.triangles.push(ImportTriangle::new([b, d, c], m));
        }
    }
    w
}

fn params() -> ImportParams {
    ImportParams {
        condition_geometry: false,
        ..ImportParams::default()
    }
}

fn baseline(w: &ImportWorld) -> usize {
    let mut keys: Vec<u32> = w
        .triangles
        .iter()
        .flat_map(|t| {
            t.vert_index
                .map(|k| w.vertices[k as usize].position.x.to_bits())
        })
        .collect();
    keys.sort_unstable();
    keys.len()
}

fn bench(c: &mut Criterion) {
    let big = terrain(708);
    assert!(big.triangles.len() >= 1_000_000);
    let mid = terrain(317);
    let p = params();
    let mut g = c.benchmark_group("worldimport");
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(20));
    g.bench_function("baseline_sort_3M_keys", |b| {
        b.iter(|| black_box(baseline(&big)))
    });
    g.bench_function("rwdefault_1M", |b| {
        b.iter(|| {
            let r = build_world(&big, &p, BuildOptions::default()).unwrap();
            black_box(r.report.sectors)
        })
    });
    g.bench_function("median_1M", |b| {
        b.iter(|| {
            let r = build_world(
                &big,
                &p,
                BuildOptions {
                    scheme: Scheme::Median,
                    ..BuildOptions::default()
                },
            )
            .unwrap();
            black_box(r.report.sectors)
        })
    });
    g.bench_function("rwdefault_200k", |b| {
        b.iter(|| {
            let r = build_world(&mid, &p, BuildOptions::default()).unwrap();
            black_box(r.report.sectors)
        })
    });
    g.bench_function("sah_200k", |b| {
        b.iter(|| {
            let r = build_world(
                &mid,
                &p,
                BuildOptions {
                    scheme: Scheme::Sah,
                    ..BuildOptions::default()
                },
            )
            .unwrap();
            black_box(r.report.sectors)
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
