//! Morph-target throughput (`RpMorph`'s interpolated shape, R-MO-10): 1 M vertices, positions
//! and normals, blended between two morph targets with [`morph_vertices`], one core.
//!
//! Baselines timed in the same run: `memcpy` of the output bytes (start target → output, the
//! least a pass that produces the shape can do) and `memcpy` of all the input bytes (both
//! targets, the bytes the morph reads). The summary line prints vertices/s and the ratios.
//!
//! `CARGO_TARGET_DIR=/work/target-morph cargo bench -p rw-anim --bench morph`; with
//! `MORPH_BENCH_ONCE=1` the binary makes one pass of each and exits (for callgrind).

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{Criterion, Throughput};
use glam::Vec3;
use rw_anim::morph::morph_vertices;

const VERTICES: usize = 1 << 20;

/// A small deterministic generator (xorshift), so every run morphs the same data.
struct Rng(u64);

impl Rng {
    fn signed(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 40) as f32 / (1u64 << 23) as f32 - 1.0
    }
    fn v(&mut self) -> Vec3 {
        Vec3::new(self.signed(), self.signed(), self.signed())
    }
}

struct Target {
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
}

fn target(r: &mut Rng) -> Target {
    Target {
        positions: (0..VERTICES).map(|_| r.v() * 10.0).collect(),
        normals: (0..VERTICES).map(|_| r.v().normalize_or(Vec3::Z)).collect(),
    }
}

/// One morph of positions and normals.
fn morph(s: &Target, e: &Target, t: f32, out: &mut Target) {
    morph_vertices(&s.positions, &e.positions, t, &mut out.positions).unwrap();
    morph_vertices(&s.normals, &e.normals, t, &mut out.normals).unwrap();
}

/// The output bytes copied from the start target.
fn copy_out(s: &Target, out: &mut Target) {
    out.positions.copy_from_slice(&s.positions);
    out.normals.copy_from_slice(&s.normals);
}

/// Every byte the morph reads (both targets) copied.
fn copy_in(s: &Target, e: &Target, a: &mut Target, b: &mut Target) {
    copy_out(s, a);
    copy_out(e, b);
}

/// Best of `runs` timings of one pass, in seconds.
fn best(runs: usize, mut f: impl FnMut()) -> f64 {
    let mut best = Duration::MAX;
    for _ in 0..runs {
        let t = Instant::now();
        f();
        best = best.min(t.elapsed());
    }
    best.as_secs_f64()
}

fn main() {
    let mut r = Rng(0x9E37_79B9_7F4A_7C15);
    let (s, e) = (target(&mut r), target(&mut r));
    let blank = || Target {
        positions: vec![Vec3::ZERO; VERTICES],
        normals: vec![Vec3::ZERO; VERTICES],
    };
    let (mut out, mut scratch) = (blank(), blank());
    if std::env::var_os("MORPH_BENCH_ONCE").is_some() {
        // One pass of each, for instruction counts under callgrind
        // (`--toggle-collect='*morph_vertices*'`).
        morph(&s, &e, black_box(0.37), &mut out);
        copy_out(&s, &mut out);
        black_box(&out.positions);
        return;
    }

    let mut c = Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3))
        .sample_size(20)
        .configure_from_args();
    let mut g = c.benchmark_group("morph 1M vertices, positions + normals");
    g.throughput(Throughput::Elements(VERTICES as u64));
    g.bench_function("morph_vertices", |b| {
        b.iter(|| morph(&s, &e, black_box(0.37), &mut out));
        black_box(&out.positions);
    });
    g.bench_function("memcpy output bytes", |b| {
        b.iter(|| copy_out(&s, &mut out));
        black_box(&out.positions);
    });
    g.bench_function("memcpy input bytes", |b| {
        b.iter(|| copy_in(&s, &e, &mut out, &mut scratch));
        black_box(&out.positions);
    });
    g.finish();
    c.final_summary();

    let m = best(20, || morph(&s, &e, black_box(0.37), &mut out));
    let co = best(20, || copy_out(&s, &mut out));
    let ci = best(20, || copy_in(&s, &e, &mut out, &mut scratch));
    let mvs = |t: f64| VERTICES as f64 / t / 1e6;
    // In cache: the same work on 16 K vertices (the first 16 K of each array), repeated.
    const SMALL: usize = 1 << 14;
    let small = best(200, || {
        for k in 0..(VERTICES / SMALL) {
            let _ = k;
            morph_vertices(
                &s.positions[..SMALL],
                &e.positions[..SMALL],
                black_box(0.37),
                &mut out.positions[..SMALL],
            )
            .unwrap();
            morph_vertices(
                &s.normals[..SMALL],
                &e.normals[..SMALL],
                black_box(0.37),
                &mut out.normals[..SMALL],
            )
            .unwrap();
        }
    });
    println!(
        "morph in cache (16 K vertices x {}): {:.1} M vertices/s",
        VERTICES / SMALL,
        mvs(small)
    );
    println!(
        "morph summary: morph_vertices {:.1} M vertices/s ({:.2} ms), memcpy output {:.1} M/s, \
         memcpy input {:.1} M/s; morph / memcpy-output time {:.2}x, morph / memcpy-input \
         time {:.2}x (target >= 150 M vertices/s)",
        mvs(m),
        m * 1e3,
        mvs(co),
        mvs(ci),
        m / co,
        m / ci
    );
}
