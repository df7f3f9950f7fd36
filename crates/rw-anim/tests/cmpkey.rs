//! Acceptance tests of RtCmpKey (§18.6): spec §7 tests 38–39, the rules of §3.10 and §4.3,
//! and the conformance pair of hanim4 (`uncompressed.anm` and `compressed.anm`, the same 3.7
//! animation with standard and compressed keyframes).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{Quat, Vec3, Vec4};
use rw_anim::anim::{AnimRegistry, Animation, Interpolator, KeyFrame};
use rw_anim::cmpkey::{
    self, compress_float, convert_from_std_key, decompress_float, CmpKey, CmpKeyCustom,
    CmpKeyScheme,
};
use rw_anim::stdkey::{self, HAnimInterpFrame, StdKey, StdKeyScheme};

type Frame = HAnimInterpFrame;

fn registry() -> AnimRegistry {
    let mut r = AnimRegistry::new();
    stdkey::register(&mut r).unwrap();
    cmpkey::register(&mut r).unwrap();
    r
}

/// Largest component difference between a and ±b.
fn qdist(a: Quat, b: Quat) -> f32 {
    let m = |q: Quat| Vec4::from(q).abs().max_element();
    m(a - b).min(m(a + b))
}

#[track_caller]
fn assert_same_rotation(a: Quat, b: Quat, eps: f32) {
    let d = qdist(a, b);
    assert!(d <= eps, "{a:?} is not ±{b:?} (off by {d})");
}

fn corpus_dir() -> Option<PathBuf> {
    rw_corpus::root()
}

/// §7-38 / R-CK-1, R-CK-2: every row of the spec's table, both ways; the relative error on
/// [2^−14, 1.999] is at most 2^−12.
#[test]
#[allow(clippy::excessive_precision, clippy::approx_constant)] // the spec's values, verbatim
fn at38_compressed_float_vectors() {
    let rows: [(f32, u16, f32); 13] = [
        (1.0, 0x7800, 1.0),
        (-0.5, 0xF000, -0.5),
        (0.75, 0x7400, 0.75),
        (0.5, 0x7000, 0.5),
        (-1.0, 0xF800, -1.0),
        (0.1, 0x5CCD, 0.100_006_103_515_625),
        (0.707_106_78, 0x7350, 0.707_031_25),
        (2.5, 0x7FFF, 1.999_511_718_75),
        (-3.0, 0xFFFF, -1.999_511_718_75),
        (1e-6, 0x0000, 0.0),
        (-0.0, 0x8000, -0.0),
        (2f32.powi(-15), 0x0000, 0.0),
        (1.5 * 2f32.powi(-15), 0x0400, 1.5 * 2f32.powi(-15)),
    ];
    for (x, enc, dec) in rows {
        assert_eq!(compress_float(x), enc, "compress {x}");
        assert_eq!(
            decompress_float(enc).to_bits(),
            dec.to_bits(),
            "decompress 0x{enc:04X}"
        );
    }
    // Largest and smallest non-zero magnitudes.
    assert_eq!(decompress_float(0x7FFF), 1.999_511_718_75);
    assert_eq!(
        decompress_float(0x0001),
        2f32.powi(-15) * (1.0 + 1.0 / 2048.0)
    );
    // NaN and infinities clamp to the largest magnitude.
    assert_eq!(compress_float(f32::INFINITY), 0x7FFF);
    assert_eq!(compress_float(f32::NEG_INFINITY), 0xFFFF);
    assert_eq!(compress_float(f32::NAN) & 0x7FFF, 0x7FFF);

    let mut s: u32 = 0x1234_5678;
    let lo = 2f32.powi(-14);
    for _ in 0..100_000 {
        s ^= s << 13;
        s ^= s >> 17;
        s ^= s << 5;
        let u = s as f32 / u32::MAX as f32;
        let mag = lo * (1.999 / lo).powf(u);
        let x = if s & 1 == 0 { mag } else { -mag };
        let y = decompress_float(compress_float(x));
        assert!(
            ((y - x) / x).abs() <= 2f32.powi(-12),
            "{x} → {y}: relative error {}",
            ((y - x) / x).abs()
        );
    }
    // Every encoding decodes and re-encodes to itself (except the zero patterns' sign).
    for v in 0..=u16::MAX {
        assert_eq!(compress_float(decompress_float(v)), v, "0x{v:04X}");
    }
}

/// Std keys with translations spanning [(−2,0,4), (6,8,4)] for test 39: 2 nodes, 3 keys each.
fn bbox_anim() -> Animation<StdKeyScheme> {
    let k = |deg: f32, axis: Vec3, t: Vec3| StdKey {
        q: Quat::from_axis_angle(axis.normalize(), deg.to_radians()),
        t,
    };
    let tracks = vec![
        vec![
            (0.0, k(0.0, Vec3::Z, Vec3::new(-2.0, 0.0, 4.0))),
            (1.0, k(40.0, Vec3::Z, Vec3::new(1.0, 3.0, 4.0))),
            (2.0, k(100.0, Vec3::Z, Vec3::new(6.0, 1.0, 4.0))),
        ],
        vec![
            (
                0.0,
                k(10.0, Vec3::new(1.0, 1.0, 0.0), Vec3::new(0.0, 8.0, 4.0)),
            ),
            (
                0.5,
                k(-30.0, Vec3::new(1.0, 1.0, 0.0), Vec3::new(2.0, 2.0, 4.0)),
            ),
            (
                2.0,
                k(60.0, Vec3::new(0.0, 1.0, 1.0), Vec3::new(5.0, 7.5, 4.0)),
            ),
        ],
    ];
    Animation::from_tracks(Arc::new(StdKeyScheme), tracks, 0).unwrap()
}

/// §7-39 / R-CK-3, R-CK-4, §4.3: conversion from standard keyframes.
#[test]
fn at39_std_to_compressed_conversion() {
    let std = bbox_anim();
    let cmp = convert_from_std_key(&std, Arc::new(CmpKeyScheme));
    assert_eq!(cmp.custom.offset, Vec3::new(2.0, 4.0, 4.0));
    assert_eq!(cmp.custom.scalar, Vec3::new(4.0, 4.0, 0.0));
    assert_eq!(cmp.type_id(), 2);
    let n = std.num_frames();
    assert_eq!(cmp.stream_size(), 20 + 22 * n + 24);
    assert_eq!(cmp.to_bytes().len(), 12 + 20 + 22 * n + 24);
    assert_eq!(cmp.duration, std.duration);
    assert_eq!(cmp.flags, std.flags);
    for (a, b) in cmp.frames.iter().zip(&std.frames) {
        assert_eq!(a.prev, b.prev);
        assert_eq!(a.time, b.time);
        assert_eq!(
            a.data.translation(&cmp.custom).z,
            4.0,
            "zero-extent axis decodes exactly"
        );
    }

    let (std, cmp) = (Arc::new(std), Arc::new(cmp));
    let mut a = Interpolator::<Frame>::new(2, 36);
    a.set_current_anim(std.clone()).unwrap();
    let mut b = Interpolator::<Frame>::new(2, 36);
    b.set_current_anim(cmp.clone()).unwrap();
    let tol_t = 2e-3 * 4.0 + 1e-6;
    for step in 0..=40 {
        if step > 0 {
            a.add_anim_time(0.05).unwrap();
            b.add_anim_time(0.05).unwrap();
        }
        for node in 0..2 {
            let (x, y) = (a.frames()[node], b.frames()[node]);
            assert!((x.t - y.t).abs().max_element() <= tol_t, "{x:?} vs {y:?}");
            assert_same_rotation(x.q, y.q, 1e-3);
        }
    }
    // The compressed animation reads back equal.
    let back = registry().read_anm(&cmp.to_bytes()).unwrap();
    assert!(back.is::<CmpKeyScheme>());
    let back = back.downcast::<CmpKeyScheme>().unwrap();
    assert_eq!(back.frames, cmp.frames);
    assert_eq!(back.custom, cmp.custom);
    assert_eq!(back.to_bytes(), cmp.to_bytes());
}

/// R-CK-4: compressed frames are standard frames: they blend with a standard interpolator.
#[test]
fn r_ck_4_blends_with_standard_frames() {
    let std = Arc::new(bbox_anim());
    let cmp = Arc::new(convert_from_std_key(&std, Arc::new(CmpKeyScheme)));
    let mut a = Interpolator::<Frame>::new(2, 36);
    a.set_current_anim(std).unwrap();
    let mut b = Interpolator::<Frame>::new(2, 36);
    b.set_current_anim(cmp).unwrap();
    a.add_anim_time(0.7).unwrap();
    b.add_anim_time(0.7).unwrap();
    let mut out = Interpolator::<Frame>::new(2, 36);
    out.set_key_frame_callbacks(&registry(), 2).unwrap();
    out.blend(&a, &b, 0.5).unwrap();
    for n in 0..2 {
        assert!((out.frames()[n].t - a.frames()[n].t).abs().max_element() < 0.01);
    }
    // Compressed keyframes are 24 bytes but interpolate into 36-byte frames.
    let info = registry().interpolator_info(2).unwrap();
    assert_eq!(
        (info.anim_key_frame_size, info.interp_key_frame_size),
        (24, 36)
    );
    assert_eq!(info.custom_data_size, 24);
    assert!(Interpolator::<Frame>::new(2, 24)
        .set_key_frame_callbacks(&registry(), 2)
        .is_err());
}

/// §8-A36: MakeDelta on a compressed animation gives true deltas (RenderWare 3.7 leaves the
/// translation offset in them): the delta at its reference time is the identity within the
/// compression error, and base + delta reproduces the original.
#[test]
fn a36_compressed_make_delta() {
    let std = Arc::new(bbox_anim());
    let original = Arc::new(convert_from_std_key(&std, Arc::new(CmpKeyScheme)));
    let mut delta = (*original).clone();
    delta.make_delta(2, 0.0).unwrap();
    let delta = Arc::new(delta);
    let mut d = Interpolator::<Frame>::new(2, 36);
    d.set_current_anim(delta.clone()).unwrap();
    for f in d.frames() {
        assert_same_rotation(f.q, Quat::IDENTITY, 1e-3);
        assert!(f.t.abs().max_element() <= 8.0 * 2f32.powi(-11), "{:?}", f.t);
    }
    let mut base = Interpolator::<Frame>::new(2, 36);
    base.set_current_anim(original.clone()).unwrap();
    for t in [0.3, 1.2, 1.9] {
        let mut dd = Interpolator::<Frame>::new(2, 36);
        dd.set_current_anim(delta.clone()).unwrap();
        dd.add_anim_time(t).unwrap();
        let mut o = Interpolator::<Frame>::new(2, 36);
        o.set_current_anim(original.clone()).unwrap();
        o.add_anim_time(t).unwrap();
        let mut out = Interpolator::<Frame>::new(2, 36);
        out.set_key_frame_callbacks(&registry(), 2).unwrap();
        out.add_together(&base, &dd).unwrap();
        for n in 0..2 {
            assert_same_rotation(out.frames()[n].q, o.frames()[n].q, 2e-3);
            assert!((out.frames()[n].t - o.frames()[n].t).abs().max_element() < 0.02);
        }
    }

    // The per-keyframe callback keeps RenderWare's semantics: normalised subtraction.
    let custom = CmpKeyCustom {
        offset: Vec3::new(10.0, 0.0, 0.0),
        scalar: Vec3::new(4.0, 4.0, 4.0),
    };
    let mut key = KeyFrame::new(
        None,
        0.0,
        CmpKey::encode(Quat::IDENTITY, custom.normalize(Vec3::new(12.0, 0.0, 0.0))),
    );
    let start = Frame {
        q: Quat::IDENTITY,
        t: Vec3::new(11.0, 0.0, 0.0),
    };
    rw_anim::anim::Scheme::mul_recip(&CmpKeyScheme, &mut key, &start, &custom);
    assert_eq!(
        key.data.translation(&custom),
        Vec3::new(11.0, 0.0, 0.0),
        "T − Ts + offset"
    );
}

/// Truncated compressed data (keyframes or custom data) is an error.
#[test]
fn bad_compressed_truncation() {
    let cmp = convert_from_std_key(&bbox_anim(), Arc::new(CmpKeyScheme));
    let good = cmp.to_bytes();
    let reg = registry();
    assert!(reg.read_anm(&good).is_ok());
    let mut short = good[..good.len() - 4].to_vec();
    let size = (short.len() - 12) as u32;
    short[4..8].copy_from_slice(&size.to_le_bytes());
    assert!(reg.read_anm(&short).is_err(), "custom data cut");
    let mut many = good.clone();
    many[20..24].copy_from_slice(&7i32.to_le_bytes());
    assert!(
        reg.read_anm(&many).is_err(),
        "7 keyframes in a 6-keyframe chunk"
    );
}

/// The hanim4 pair: file bytes and animations.
struct Hanim4 {
    ub: Vec<u8>,
    u: Animation<StdKeyScheme>,
    cb: Vec<u8>,
    c: Animation<CmpKeyScheme>,
}

fn read_std(dir: &Path) -> Option<Hanim4> {
    let m = dir.join("rwsdk37/examples/hanim4/models");
    let (Ok(ub), Ok(cb)) = (
        std::fs::read(m.join("uncompressed.anm")),
        std::fs::read(m.join("compressed.anm")),
    ) else {
        eprintln!("!!! SKIPPED: hanim4 animations not in the corpus !!!");
        return None;
    };
    let reg = registry();
    let u = reg
        .read_anm(&ub)
        .unwrap()
        .downcast::<StdKeyScheme>()
        .unwrap();
    let c = reg
        .read_anm(&cb)
        .unwrap()
        .downcast::<CmpKeyScheme>()
        .unwrap();
    Some(Hanim4 { ub, u, cb, c })
}

/// hanim4: the compressed and uncompressed animations give the same per-node local poses
/// within the compression error at 100 sample times; the node count comes from the keyframes.
#[test]
fn corpus_hanim4_compressed_matches_uncompressed() {
    let Some(dir) = corpus_dir() else { return };
    let Some(Hanim4 { ub, u, cb, c }) = read_std(&dir) else {
        return;
    };
    assert_eq!(u.to_bytes(), ub);
    assert_eq!(c.to_bytes(), cb);
    let n = u.num_nodes().unwrap();
    assert_eq!(c.num_nodes(), Some(n));
    assert_eq!(u.num_frames(), c.num_frames());
    assert_eq!(u.duration, c.duration);
    let scalar = c.custom.scalar;
    // R-CK-6: |error| ≤ 2^−12·|v| + the flush below 2^−15, per normalised component.
    let tol_t = scalar * (2f32.powi(-12) + 2f32.powi(-15)) + Vec3::splat(1e-4);
    let (u, c) = (Arc::new(u), Arc::new(c));
    let mut a = Interpolator::<Frame>::new(n, 36);
    a.set_current_anim(u.clone()).unwrap();
    let mut b = Interpolator::<Frame>::new(n, 36);
    b.set_current_anim(c.clone()).unwrap();
    let d = u.duration;
    let mut worst_t = Vec3::ZERO;
    let mut worst_q = 0f32;
    for s in 0..100 {
        let t = d * s as f32 / 99.0;
        a.set_current_time(t).unwrap();
        b.set_current_time(t).unwrap();
        for node in 0..n {
            let (x, y) = (a.frames()[node], b.frames()[node]);
            let dt = (x.t - y.t).abs();
            worst_t = worst_t.max(dt);
            assert!(
                dt.cmple(tol_t).all(),
                "t = {t}, node {node}: {:?} vs {:?}",
                x.t,
                y.t
            );
            let dq = qdist(x.q, y.q);
            worst_q = worst_q.max(dq);
            assert!(dq <= 1e-3, "t = {t}, node {node}: {:?} vs {:?}", x.q, y.q);
        }
    }
    eprintln!(
        "hanim4: worst translation error {worst_t:?} (tolerance {tol_t:?}), rotation {worst_q}"
    );
}

/// hanim4: RtCompressedKeyConvertFromStdKey of `uncompressed.anm` reproduces `compressed.anm`
/// byte for byte, except the junk previous-frame values of the initial keyframes (which
/// RenderWare derives from a memory address).
#[test]
fn corpus_hanim4_conversion_reproduces_rw() {
    let Some(dir) = corpus_dir() else { return };
    let Some(Hanim4 { u, cb, c, .. }) = read_std(&dir) else {
        return;
    };
    let converted = convert_from_std_key(&u, Arc::new(CmpKeyScheme));
    assert_eq!(converted.custom, c.custom);
    let mut bytes = converted.to_bytes();
    assert_eq!(bytes.len(), cb.len());
    let n = u.num_nodes().unwrap();
    for k in 0..n {
        let at = 12 + 20 + k * 22 + 18;
        assert_eq!(
            i32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()),
            -24
        );
        bytes[at..at + 4].copy_from_slice(&cb[at..at + 4]);
    }
    assert!(bytes == cb, "converted keyframes differ from RenderWare's");
    assert_eq!(converted.frames, c.frames);
}
