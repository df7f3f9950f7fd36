//! CPU skinning throughput (`RpSkin`'s generic matrix blend): 1 M vertices with four weights
//! each, positions and normals, 64 bones, one core. Measures [`SkinningJob::run`] (the
//! AVX2 + FMA kernel where the CPU has them) against the portable SSE2 path
//! [`SkinningJob::run_portable`], the plain scalar loop [`SkinningJob::run_scalar`] and a
//! pass that only streams the same bytes (the machine's memory bound for the job) in the
//! same run and prints the ratios.
//!
//! `CARGO_TARGET_DIR=/work/target-skin cargo bench -p rw-anim --bench skinning`

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{Criterion, Throughput};
use glam::{Affine3A, Quat, Vec3};
use rw_anim::skin::{pack_indices, BonePalette, MatrixWeights, SkinningJob};

/// The job size; `SKIN_BENCH_VERTICES` overrides it (e.g. 16384 to measure the
/// kernel in cache).
const VERTICES: usize = 1 << 20;

fn vertices() -> usize {
    std::env::var("SKIN_BENCH_VERTICES")
        .ok()
        .and_then(|v| v.parse().ok())
        .filter(|&n| n > 0)
        .unwrap_or(VERTICES)
}
const BONES: usize = 64;

/// A small deterministic generator (xorshift), so every run skins the same data.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn unit(&mut self) -> f32 {
        (self.next() >> 40) as f32 / (1u64 << 24) as f32
    }
    fn signed(&mut self) -> f32 {
        self.unit() * 2.0 - 1.0
    }
}

struct Data {
    palette: BonePalette,
    weights: Vec<MatrixWeights>,
    indices: Vec<u32>,
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
}

fn data(vertices: usize) -> Data {
    let mut r = Rng(0x9E37_79B9_7F4A_7C15);
    let bones: Vec<Affine3A> = (0..BONES)
        .map(|_| {
            let axis = Vec3::new(r.signed(), r.signed(), r.signed()).normalize_or(Vec3::Z);
            Affine3A::from_rotation_translation(
                Quat::from_axis_angle(axis, r.signed() * 3.0),
                Vec3::new(r.signed(), r.signed(), r.signed()) * 10.0,
            )
        })
        .collect();
    let mut weights = Vec::with_capacity(vertices);
    let mut indices = Vec::with_capacity(vertices);
    let mut positions = Vec::with_capacity(vertices);
    let mut normals = Vec::with_capacity(vertices);
    for _ in 0..vertices {
        let mut w = [
            0.1 + r.unit(),
            0.1 + r.unit(),
            0.1 + r.unit(),
            0.1 + r.unit(),
        ];
        w.sort_by(|a, b| b.total_cmp(a));
        let sum: f32 = w.iter().sum();
        weights.push(MatrixWeights::new(w.map(|x| x / sum)));
        let b = || (r.next() % BONES as u64) as u8;
        let mut b = b;
        indices.push(pack_indices(b(), b(), b(), b()));
        positions.push(Vec3::new(r.signed(), r.signed(), r.signed()) * 5.0);
        normals.push(Vec3::new(r.signed(), r.signed(), r.signed()).normalize_or(Vec3::Y));
    }
    Data {
        palette: BonePalette::new(&bones).unwrap(),
        weights,
        indices,
        positions,
        normals,
    }
}

fn job<'a>(d: &'a Data, op: &'a mut [Vec3], on: &'a mut [Vec3]) -> SkinningJob<'a> {
    SkinningJob {
        palette: &d.palette,
        weights: &d.weights,
        indices: &d.indices,
        positions: &d.positions,
        normals: &d.normals,
        out_positions: op,
        out_normals: on,
    }
}

/// The memory bound of the job on this machine: one pass that reads every input byte the
/// kernel reads (weights, indices, positions, normals: 44 B a vertex) and writes every output
/// byte (24 B), with next to no arithmetic, so that its rate is what the memory system allows
/// (the bones, 3 KB, stay in cache and are left out).
fn stream(d: &Data, op: &mut [Vec3], on: &mut [Vec3]) {
    for (i, (p, n)) in op.iter_mut().zip(on.iter_mut()).enumerate() {
        let w = &d.weights[i];
        let s = w.w0 + w.w1 + w.w2 + w.w3 + d.indices[i] as f32;
        *p = d.positions[i] + Vec3::splat(s);
        *n = d.normals[i];
    }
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
    let n = vertices();
    let d = data(n);
    let mut op = vec![Vec3::ZERO; n];
    let mut on = vec![Vec3::ZERO; n];

    // Defaults first, so that `--warm-up-time` and `--measurement-time` on the command line
    // override them.
    let mut c = Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4))
        .sample_size(20)
        .configure_from_args();
    let mut g = c.benchmark_group("skinning 1M vertices, 4 weights, 64 bones");
    g.throughput(Throughput::Elements(n as u64));
    g.bench_function("SkinningJob::run", |b| {
        b.iter(|| job(&d, &mut op, &mut on).run().unwrap());
        black_box(&op);
    });
    g.bench_function("SkinningJob::run_portable", |b| {
        b.iter(|| job(&d, &mut op, &mut on).run_portable().unwrap());
        black_box(&op);
    });
    g.bench_function("SkinningJob::run_scalar", |b| {
        b.iter(|| job(&d, &mut op, &mut on).run_scalar().unwrap());
        black_box(&op);
    });
    g.bench_function("memory bound (stream the same bytes)", |b| {
        b.iter(|| stream(&d, &mut op, &mut on));
        black_box(&op);
    });
    g.finish();
    c.final_summary();

    // The ratio, from one more timing of each in this run.
    let runs = (15 * VERTICES / n).clamp(15, 2000);
    let fast = best(runs, || job(&d, &mut op, &mut on).run().unwrap());
    let portable = best(runs, || job(&d, &mut op, &mut on).run_portable().unwrap());
    let scalar = best(runs, || job(&d, &mut op, &mut on).run_scalar().unwrap());
    let bound = best(runs, || stream(&d, &mut op, &mut on));
    let mvs = |s: f64| n as f64 / s / 1e6;
    println!(
        "skinning summary: run {:.1} M vertices/s, run_portable {:.1} M vertices/s, run_scalar \
         {:.1} M vertices/s, memory bound {:.1} M vertices/s; run/scalar {:.2}x, run/portable \
         {:.2}x, run/bound {:.2} (target >= 166 M vertices/s)",
        mvs(fast),
        mvs(portable),
        mvs(scalar),
        mvs(bound),
        scalar / fast,
        portable / fast,
        bound / fast
    );
}
