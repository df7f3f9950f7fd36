//! Delta morphing cost (`rw_anim::dmorph::apply_delta_targets`, RpDMorph's vertex update): a
//! 1 M-vertex base (positions + normals) and one target touching 1 %, 10 % or 100 % of it,
//! the touched vertices either clustered (blocks of 1024 consecutive vertices spread evenly, as
//! a face region of a mesh) or scattered (every 100th, every 10th: one-vertex runs, the worst
//! case for the RLE and for the cache).
//! The baseline, in the same run, is the plain dense update `base[k] += d·Δ[k]` over every
//! vertex (what a non-RLE morph does whatever the target touches).
//!
//! `CARGO_TARGET_DIR=/work/target-dmorph cargo bench -p rw-anim --bench dmorph`

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{Criterion, Throughput};
use rw_anim::dmorph::{apply_delta_targets, DMorphTarget, DeltaBuffers, TargetArrays};
use rw_core::geometry::flags;
use rw_core::types::{Sphere, V3d};

const VERTICES: usize = 1 << 20;

struct Case {
    percent: usize,
    clustered: bool,
    target: DMorphTarget,
}

impl Case {
    fn label(&self) -> String {
        let how = if self.percent == 100 {
            ""
        } else if self.clustered {
            " clustered"
        } else {
            " scattered"
        };
        format!("{}%{how}", self.percent)
    }
}

/// Whether vertex `k` is touched.
fn touched(k: usize, percent: usize, clustered: bool) -> bool {
    let step = 100 / percent;
    if clustered {
        (k / 1024).is_multiple_of(step)
    } else {
        k.is_multiple_of(step)
    }
}

fn base() -> (Vec<V3d>, Vec<V3d>) {
    let side = 1024;
    let positions = (0..VERTICES)
        .map(|i| V3d::new((i % side) as f32, 0.0, (i / side) as f32))
        .collect();
    (positions, vec![V3d::Y; VERTICES])
}

fn case(percent: usize, clustered: bool, pos: &[V3d], nrm: &[V3d]) -> Case {
    let mut tp = pos.to_vec();
    let mut tn = nrm.to_vec();
    let mut n = 0;
    for k in (0..VERTICES).filter(|&k| touched(k, percent, clustered)) {
        tp[k].y += 1.0 + (k % 7) as f32;
        tn[k] = V3d::new(0.0, 0.8, 0.6);
        n += 1;
    }
    let arrays = |v, n| TargetArrays {
        vertices: Some(v),
        normals: Some(n),
        ..Default::default()
    };
    let target = DMorphTarget::from_arrays(
        VERTICES,
        arrays(pos, nrm),
        arrays(&tp, &tn),
        flags::POSITIONS | flags::NORMALS,
        Sphere::default(),
    )
    .unwrap();
    assert_eq!(target.num_data(), n);
    Case {
        percent,
        clustered,
        target,
    }
}

/// One application with a value different from the applied one (alternating 0.25 / 0.75).
fn apply(c: &Case, applied: &mut [f32; 1], pos: &mut [V3d], nrm: &mut [V3d]) -> usize {
    let v = if applied[0] == 0.25 { 0.75 } else { 0.25 };
    apply_delta_targets(
        std::slice::from_ref(&c.target),
        applied,
        &[v],
        &mut DeltaBuffers {
            positions: pos,
            normals: nrm,
            ..Default::default()
        },
    )
    .unwrap()
}

/// The plain dense update over every vertex.
fn dense(d: f32, pos: &mut [V3d], nrm: &mut [V3d], dp: &[V3d], dn: &[V3d]) {
    for (b, &x) in pos.iter_mut().zip(dp) {
        *b += d * x;
    }
    for (b, &x) in nrm.iter_mut().zip(dn) {
        *b += d * x;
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
    let (p0, n0) = base();
    let cases: Vec<Case> = [(1, true), (10, true), (1, false), (10, false), (100, true)]
        .iter()
        .map(|&(p, cl)| case(p, cl, &p0, &n0))
        .collect();
    let dense_p = vec![V3d::new(0.0, 1.0, 0.0); VERTICES];
    let dense_n = vec![V3d::new(0.0, -0.2, 0.6); VERTICES];
    let mut pos = p0.clone();
    let mut nrm = n0.clone();

    let mut c = Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3))
        .sample_size(20)
        .configure_from_args();
    let mut g = c.benchmark_group("dmorph 1M vertices, positions + normals");
    g.throughput(Throughput::Elements(VERTICES as u64));
    for case in &cases {
        let mut applied = [0.0f32];
        g.bench_function(
            format!("apply_delta_targets {} touched", case.label()),
            |b| {
                b.iter(|| apply(case, &mut applied, &mut pos, &mut nrm));
                black_box(&pos);
            },
        );
    }
    g.bench_function("baseline dense update (all vertices)", |b| {
        b.iter(|| dense(0.5, &mut pos, &mut nrm, &dense_p, &dense_n));
        black_box(&pos);
    });
    g.finish();
    c.final_summary();

    // Ratios from one more timing of each in this run.
    let base_t = best(15, || dense(0.5, &mut pos, &mut nrm, &dense_p, &dense_n));
    let mut line = format!("dmorph summary: dense baseline {:.3} ms", base_t * 1e3);
    let mut t100 = 0.0;
    let mut rows = Vec::new();
    for case in &cases {
        let mut applied = [0.0f32];
        let t = best(15, || {
            black_box(apply(case, &mut applied, &mut pos, &mut nrm));
        });
        if case.percent == 100 {
            t100 = t;
        }
        rows.push((case.label(), case.target.num_data(), t));
    }
    for (label, n, t) in rows {
        line += &format!(
            "; {label}: {:.3} ms ({:.3}x of 100%, {:.3}x of baseline, {:.1} ns/touched vertex)",
            t * 1e3,
            t / t100,
            t / base_t,
            t * 1e9 / n as f64
        );
    }
    println!("{line}");
}
