//! Pose throughput of RpHAnim playback: the hanim1 example's hierarchy (56 nodes, from
//! `examples/hanim1/models/clump.dff`) playing `anim0.anm` (standard keyframes), advanced by
//! 1/60 s and all world matrices produced, per pose, one core
//! (`RpHAnimHierarchyAddAnimTime` + `RpHAnimHierarchyUpdateMatrices`). Also times the two
//! halves, and the reference path (`stdkey::apply` per node + `Hierarchy::update_matrices`)
//! the pose job replaces. Target: ≤ 0.5 µs per pose.
//!
//! Needs the RenderWare corpus (`RWKIT_CORPUS`, else `../shared/corpus` next to the project);
//! without it the benchmark says so and does nothing.
//!
//! `CARGO_TARGET_DIR=/work/target-play cargo bench -p rw-anim --bench pose`
//!
//! With `POSE_BENCH_ONCE=<poses>` the binary plays that many poses without timing and exits
//! (for instruction counts under callgrind; `POSE_BENCH_ONCE=0` measures the setup alone;
//! `POSE_BENCH_PART=add` or `update` plays only that half).

use std::hint::black_box;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use criterion::Criterion;
use rw_anim::anim::{AnimRegistry, PlayableAnimation};
use rw_anim::hanim::{self, Hierarchy, HierarchyAnim};
use rw_anim::stdkey::{self, HAnimInterpFrame};
use rw_core::frame::Frames;
use rw_core::types::RwMatrix;
use rw_core::{Engine, Object, RwFile};

const STEP: f32 = 1.0 / 60.0;

fn corpus() -> Option<PathBuf> {
    let p = match std::env::var_os("RWKIT_CORPUS") {
        Some(v) => {
            let p = PathBuf::from(v);
            if p.is_relative() {
                PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                    .join("../..")
                    .join(p)
            } else {
                p
            }
        }
        None => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/corpus"),
    };
    p.is_dir().then_some(p)
}

struct Setup {
    frames: Frames,
    hierarchy: Hierarchy,
    anim: Arc<dyn PlayableAnimation<HAnimInterpFrame>>,
}

fn setup(root: &std::path::Path) -> Setup {
    let models = root.join("rwsdk37/examples/hanim1/models");
    let mut e = Engine::init();
    hanim::attach(&mut e).expect("HAnim plugin");
    e.open().expect("engine open");
    e.start().expect("engine start");
    let bytes = std::fs::read(models.join("clump.dff")).expect("hanim1 clump.dff");
    let file = RwFile::read(&bytes, &e).expect("clump.dff reads");
    let Some(Object::Clump(clump)) = file.file.objects.into_iter().next() else {
        panic!("clump.dff holds no clump");
    };
    let hf = hanim::clump_find_hierarchy(&clump).expect("a hierarchy");
    let mut hierarchy = hanim::clump_get_hierarchy(&clump)
        .expect("a hierarchy")
        .clone();
    hierarchy.set_parent_frame(Some(hf));
    let mut registry = AnimRegistry::new();
    stdkey::register(&mut registry).expect("standard scheme");
    let anim = registry
        .read_file(models.join("anim0.anm"))
        .expect("anim0.anm reads")
        .into_playable::<HAnimInterpFrame>()
        .expect("HAnim frames");
    Setup {
        frames: clump.frames,
        hierarchy,
        anim,
    }
}

/// Mean time per call of `f` over `n` calls, best of `runs`.
fn per_call(runs: usize, n: usize, mut f: impl FnMut()) -> f64 {
    let mut best = Duration::MAX;
    for _ in 0..runs {
        let t = Instant::now();
        for _ in 0..n {
            f();
        }
        best = best.min(t.elapsed());
    }
    best.as_secs_f64() / n as f64
}

fn main() {
    let Some(root) = corpus() else {
        eprintln!(
            "\n*** SKIPPED: RenderWare corpus not found (set RWKIT_CORPUS); the pose benchmark \
             needs examples/hanim1 ***\n"
        );
        return;
    };
    let Setup {
        mut frames,
        mut hierarchy,
        anim,
    } = setup(&root);
    let n = hierarchy.num_nodes();
    let mut play = HierarchyAnim::new(&hierarchy).expect("playback state");
    play.set_current_anim(anim.clone()).expect("anim0 plays");

    if let Some(v) = std::env::var_os("POSE_BENCH_ONCE") {
        // A fixed number of poses and no timing, for instruction counts under callgrind
        // (`--toggle-collect='*add_anim_time*'` / `'*update_matrices*'`).
        // `POSE_BENCH_PART=add` or `update` plays only that half.
        let poses: usize = v.to_str().and_then(|s| s.parse().ok()).unwrap_or(20_000);
        let part = std::env::var("POSE_BENCH_PART").unwrap_or_default();
        for _ in 0..poses {
            if part != "update" {
                play.add_anim_time(black_box(STEP)).unwrap();
            }
            if part != "add" {
                play.update_matrices(&mut hierarchy, &mut frames).unwrap();
            }
            black_box(hierarchy.matrix_array());
        }
        return;
    }

    let mut c = Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3))
        .sample_size(30)
        .configure_from_args();
    let mut g = c.benchmark_group(format!("hanim1 pose, {n} nodes"));
    g.bench_function("add_anim_time(1/60) + update_matrices", |b| {
        b.iter(|| {
            play.add_anim_time(black_box(STEP)).unwrap();
            play.update_matrices(&mut hierarchy, &mut frames).unwrap();
            black_box(hierarchy.matrix_array());
        })
    });
    g.bench_function("add_anim_time(1/60)", |b| {
        b.iter(|| {
            play.add_anim_time(black_box(STEP)).unwrap();
            black_box(play.frames());
        })
    });
    g.bench_function("update_matrices", |b| {
        b.iter(|| {
            play.update_matrices(&mut hierarchy, &mut frames).unwrap();
            black_box(hierarchy.matrix_array());
        })
    });
    let mut locals = vec![RwMatrix::IDENTITY; n];
    g.bench_function("reference: apply + Hierarchy::update_matrices", |b| {
        b.iter(|| {
            for (l, f) in locals.iter_mut().zip(play.frames()) {
                *l = stdkey::apply(f);
            }
            hierarchy.update_matrices(&mut frames, &locals).unwrap();
            black_box(hierarchy.matrix_array());
        })
    });
    g.finish();
    c.final_summary();

    // One more timing in this run, for the summary line.
    let pose = per_call(7, 200_000, || {
        play.add_anim_time(STEP).unwrap();
        play.update_matrices(&mut hierarchy, &mut frames).unwrap();
        black_box(hierarchy.matrix_array());
    });
    let add = per_call(7, 200_000, || {
        play.add_anim_time(STEP).unwrap();
        black_box(play.frames());
    });
    let update = per_call(7, 200_000, || {
        play.update_matrices(&mut hierarchy, &mut frames).unwrap();
        black_box(hierarchy.matrix_array());
    });
    println!(
        "pose summary: {:.0} ns per pose ({n} nodes: add_anim_time {:.0} ns, update_matrices \
         {:.0} ns; target <= 500 ns)",
        pose * 1e9,
        add * 1e9,
        update * 1e9
    );
}
