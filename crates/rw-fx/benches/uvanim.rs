//! UV animation of 10 000 materials per frame (RpUVAnim): every material advanced by 1/60 s
//! (`RpMaterialUVAnimAddAnimTime`) and its matrices composed and handed to RpMatFX
//! (`RpMaterialUVAnimApplyUpdate`), one core. The materials share four animations (two
//! parametric, like the SDK's lava and tunnel scrolls, two linear), one slot each, started at
//! different times. Also times the two halves and a plain baseline in the same run: a bare
//! loop that keeps a time and keyframe cursor per material, lerps the six numbers and builds
//! the same matrices, with no interpolator, slots or MatFX hand-over. A second group runs
//! 1 000 materials (the working set then stays in cache).
//!
//! `CARGO_TARGET_DIR=/work/target-uv cargo bench -p rw-fx --bench uvanim`

use std::hint::black_box;
use std::sync::Arc;

use criterion::Criterion;
use rw_core::material::Material;
use rw_core::stream::LibraryId;
use rw_fx::matfx::{self, Effects, UvMatrix};
use rw_fx::uvanim::{self, KeyFrameType, ParamKeyData, UvAnim};

const MATERIALS: usize = 10_000;
const STEP: f32 = 1.0 / 60.0;

/// A scroll with a wobble: `n` keyframes over `duration`.
fn track(n: usize, duration: f32, f: impl Fn(f32) -> UvMatrix) -> Vec<(f32, UvMatrix)> {
    (0..n)
        .map(|i| {
            let t = duration * i as f32 / (n - 1) as f32;
            (t, f(t))
        })
        .collect()
}

fn animations() -> Vec<Arc<UvAnim>> {
    let scroll = |t: f32| UvMatrix::translation(0.0, 0.4 * t);
    let spin = |t: f32| {
        UvMatrix::translation(-0.5, -0.5)
            .mul(&UvMatrix::rotation(0.3 * t))
            .mul(&UvMatrix::translation(0.5, 0.5))
    };
    let pulse = |t: f32| UvMatrix::scale(1.0 + 0.1 * t.sin(), 1.0 + 0.1 * t.sin());
    vec![
        Arc::new(
            UvAnim::from_tracks(
                "lava",
                &[0],
                KeyFrameType::Param,
                vec![track(11, 5.0, scroll)],
            )
            .unwrap(),
        ),
        Arc::new(
            UvAnim::from_tracks(
                "spin",
                &[0],
                KeyFrameType::Param,
                vec![track(9, 3.33, spin)],
            )
            .unwrap(),
        ),
        Arc::new(
            UvAnim::from_tracks(
                "pulse",
                &[0],
                KeyFrameType::Linear,
                vec![track(7, 2.0, pulse)],
            )
            .unwrap(),
        ),
        Arc::new(
            UvAnim::from_tracks(
                "slide",
                &[0],
                KeyFrameType::Linear,
                vec![track(2, 1.0, scroll)],
            )
            .unwrap(),
        ),
    ]
}

fn materials(anims: &[Arc<UvAnim>], n: usize) -> Vec<Material> {
    (0..n)
        .map(|i| {
            let mut m = Material::new(LibraryId::DEFAULT);
            matfx::material_set_effects(&mut m, Effects::UvTransform);
            uvanim::material_set_uv_anim(&mut m, &anims[i % anims.len()], 0).unwrap();
            uvanim::material_uv_anim_add_anim_time(&mut m, (i % 97) as f32 * 0.05).unwrap();
            m
        })
        .collect()
}

/// The baseline's state per material: time, cursor, and the keyframes it plays.
struct Plain {
    t: f32,
    k: usize,
    keys: Arc<Vec<(f32, [f32; 6], bool)>>,
    duration: f32,
    out: UvMatrix,
}

fn plain_keys(a: &UvAnim) -> Arc<Vec<(f32, [f32; 6], bool)>> {
    let param = a.type_id() == uvanim::PARAM_TYPE_ID;
    // One node: keyframes 0 and 1 are the node's first two, the rest follow in time order.
    let mut v: Vec<(f32, [f32; 6], bool)> = (0..a.num_frames())
        .map(|i| {
            let m = a.key_matrix(i).unwrap();
            let d = if param {
                ParamKeyData::from_matrix(&m).to_array()
            } else {
                m.to_array()
            };
            (a.key_header(i).unwrap().0, d, param)
        })
        .collect();
    v.sort_by(|x, y| x.0.partial_cmp(&y.0).unwrap());
    Arc::new(v)
}

fn plain_step(p: &mut Plain, dt: f32) {
    p.t += dt;
    if p.t > p.duration {
        p.t %= p.duration;
        p.k = 0;
    }
    while p.k + 2 < p.keys.len() && p.keys[p.k + 1].0 < p.t {
        p.k += 1;
    }
    let (t1, a, param) = p.keys[p.k];
    let (t2, b, _) = p.keys[p.k + 1];
    let s = if t2 > t1 { (p.t - t1) / (t2 - t1) } else { 1.0 };
    let mut d = [0.0; 6];
    for i in 0..6 {
        d[i] = a[i] + s * (b[i] - a[i]);
    }
    p.out = if param {
        ParamKeyData::from_array(d).to_matrix()
    } else {
        UvMatrix::from_array(d)
    };
}

fn bench(c: &mut Criterion, n: usize, group: &str, parts: bool) {
    let anims = animations();
    let mut mats = materials(&anims, n);
    let mut g = c.benchmark_group(group);
    g.bench_function("add_time_and_apply_update", |b| {
        b.iter(|| {
            for m in mats.iter_mut() {
                uvanim::material_uv_anim_add_anim_time(m, STEP).unwrap();
                uvanim::material_uv_anim_apply_update(m).unwrap();
            }
            black_box(&mats);
        })
    });
    if parts {
        g.bench_function("add_time_only", |b| {
            b.iter(|| {
                for m in mats.iter_mut() {
                    uvanim::material_uv_anim_add_anim_time(m, STEP).unwrap();
                }
                black_box(&mats);
            })
        });
        g.bench_function("apply_update_only", |b| {
            b.iter(|| {
                for m in mats.iter_mut() {
                    uvanim::material_uv_anim_apply_update(m).unwrap();
                }
                black_box(&mats);
            })
        });
    }
    let keys: Vec<_> = anims.iter().map(|a| plain_keys(a)).collect();
    let mut plain: Vec<Plain> = (0..n)
        .map(|i| Plain {
            t: (i % 97) as f32 * 0.05 % anims[i % 4].duration(),
            k: 0,
            keys: keys[i % 4].clone(),
            duration: anims[i % 4].duration(),
            out: UvMatrix::IDENTITY,
        })
        .collect();
    g.bench_function("plain_baseline", |b| {
        b.iter(|| {
            for p in plain.iter_mut() {
                plain_step(p, STEP);
            }
            black_box(&plain);
        })
    });
    g.finish();
}

fn main() {
    let mut c = Criterion::default()
        .sample_size(30)
        .warm_up_time(std::time::Duration::from_secs(1))
        .measurement_time(std::time::Duration::from_secs(3))
        .configure_from_args();
    bench(&mut c, MATERIALS, "uvanim_10k_materials", true);
    bench(&mut c, 1_000, "uvanim_1k_materials", false);
    c.final_summary();
}
