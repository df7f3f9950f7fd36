//! Acceptance tests of RpDMorph (seed chapter 21; spec ch19-21 §3.3 rules R-DM-*, §4.6, §4.7,
//! §4.8 golden data and acceptance tests AT-22 … AT-30), the 0x122 stream over the corpus,
//! and hostile input.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

use proptest::prelude::*;
use rw_anim::dmorph::{
    self, anim::DMorphAnimation, apply_delta_targets, atomic_add_time, atomic_build,
    atomic_get_anim_frame, atomic_get_anim_frame_time, atomic_get_anim_time,
    atomic_get_dmorph_values, atomic_initialize, atomic_is_initialized, atomic_set_anim_frame,
    atomic_set_anim_frame_time, atomic_set_anim_loop_callback, atomic_set_animation, dense_deltas,
    geometry_add_dmorph_target, geometry_create_dmorph_targets, geometry_destroy_dmorph_targets,
    geometry_dmorph, geometry_get_dmorph_target, geometry_get_dmorph_target_mut,
    geometry_get_num_dmorph_targets, geometry_remove_dmorph_target,
    geometry_transform_dmorph_targets, sample_weights, DMorphGeometry, DMorphGeometryCodec,
    DMorphInterpolator, DMorphTarget, DeltaBuffers, TargetArrays, DMORPH_PLUGIN_ID, NULL_FRAME,
};
use rw_core::atomic::Atomic;
use rw_core::geometry::{flags as gf, Geometry};
use rw_core::plugin::{ExtData, StreamCodec};
use rw_core::stream::{LibraryId, ReadCtx, Reader, Writer};
use rw_core::types::{Rgba, RwMatrix, Sphere, TexCoords, V3d};
use rw_core::{Engine, Object, RwFile};

// ---------------------------------------------------------------------------------------
// Helpers

const FACE_DFF: [&str; 2] = [
    "rwsdk37/examples/dmorph/models/face.dff",
    "rwsdk37/examples/dmorph/face.dff",
];
const FACE_DMA: [&str; 2] = [
    "rwsdk37/examples/dmorph/models/face.dma",
    "rwsdk37/examples/dmorph/face.dma",
];

/// A corpus file under the first of its candidate paths that exists (the corpus README and
/// the folder disagree on the `models/` level); `None` (skip) without a corpus.
fn corpus_file(candidates: &[&str]) -> Option<Vec<u8>> {
    let root = rw_corpus::root()?;
    let rel = candidates
        .iter()
        .find(|r| root.join(r).is_file())
        .unwrap_or_else(|| panic!("none of {candidates:?} in the corpus"));
    Some(rw_corpus::read(&root, rel))
}

fn engine() -> Engine {
    let mut e = Engine::init();
    dmorph::attach(&mut e).unwrap();
    e.open().unwrap();
    e.start().unwrap();
    e
}

fn close(a: f32, b: f32, tol: f32) -> bool {
    (a - b).abs() <= tol
}

fn vclose(a: V3d, b: V3d, tol: f32) -> bool {
    (a - b).length() <= tol
}

fn atomic() -> Atomic {
    Atomic::new(0, 0, LibraryId::DEFAULT)
}

/// A geometry of `nv` vertices with positions spread along x in [-10, 10] and normals (0,1,0).
fn base_geometry(nv: usize, format: u32) -> Geometry {
    let mut g = Geometry::new(nv, 0, format | gf::POSITIONS).unwrap();
    for (i, v) in g.morph_targets[0].vertices.iter_mut().enumerate() {
        *v = V3d::new(-10.0 + 20.0 * i as f32 / (nv as f32 - 1.0), 0.0, 0.0);
    }
    if format & gf::NORMALS != 0 {
        for n in &mut g.morph_targets[0].normals {
            *n = V3d::Y;
        }
    }
    g
}

/// The animation of face.dma as §4.8 tabulates it (durations 19/30, 0.4, 11/30, 0.6).
fn face_table_anim() -> DMorphAnimation {
    let d = [19.0 / 30.0, 0.4, 11.0 / 30.0, 0.6];
    let t0 = [(0.0, 1.0), (1.0, 0.0), (0.0, 0.0), (0.0, 0.0)];
    let t1 = [(0.0, 0.0), (0.0, 0.0), (0.0, 1.0), (1.0, 0.0)];
    let mut a = DMorphAnimation::create(2).unwrap();
    for (t, vals) in [t0, t1].iter().enumerate() {
        a.create_frames(t, 4).unwrap();
        for (f, &(s, e)) in vals.iter().enumerate() {
            a.frame_set(t, f, s, e, d[f], ((f + 1) % 4) as u32).unwrap();
        }
    }
    a
}

/// face.dff read with RpDMorph attached, with the index of its DMorph atomic and of that
/// atomic's geometry.
fn read_face(bytes: &[u8], e: &Engine) -> (RwFile, usize, usize) {
    let f = RwFile::read(bytes, e).unwrap().file;
    let clump = f.clump().unwrap();
    let ai = (0..clump.atomics.len())
        .find(|&i| {
            clump
                .atomic_geometry(i)
                .is_some_and(|g| geometry_get_num_dmorph_targets(g) > 0)
        })
        .expect("face.dff has a DMorph atomic");
    let gi = clump.atomics[ai].geometry as usize;
    (f, ai, gi)
}

fn two_target_geometry() -> Geometry {
    let mut g = base_geometry(4, gf::NORMALS);
    geometry_create_dmorph_targets(&mut g, 2).unwrap();
    g
}

// ---------------------------------------------------------------------------------------
// AT-22: face.dma

#[test]
fn at22_parse_and_write_face_dma() {
    let Some(bytes) = corpus_file(&FACE_DMA) else {
        return;
    };
    assert_eq!(bytes.len(), 208);
    assert_eq!(u32::from_le_bytes(bytes[4..8].try_into().unwrap()), 196);
    assert_eq!(u32::from_le_bytes(bytes[16..20].try_into().unwrap()), 184);
    let a = DMorphAnimation::from_bytes(&bytes).unwrap();
    assert_eq!(a.num_dmorph_targets(), 2);
    assert_eq!(a.flags, 0);
    assert_eq!(a.total_num_frames(), 8);
    let table = face_table_anim();
    for t in 0..2 {
        assert_eq!(a.num_frames(t), 4);
        for (f, (got, want)) in a.frames(t).iter().zip(table.frames(t)).enumerate() {
            assert_eq!(got.start_value, want.start_value, "T{t} f{f}");
            assert_eq!(got.end_value, want.end_value, "T{t} f{f}");
            assert!(close(got.duration, want.duration, 1e-5), "T{t} f{f}");
            assert_eq!(got.next_frame, want.next_frame, "T{t} f{f}");
        }
    }
    // "Recips are consistent with 1/duration".
    assert!(a.recip_mismatches().is_empty());
    assert_eq!(a.stream_get_size(), 196);
    assert_eq!(a.to_bytes().unwrap(), bytes);
}

#[test]
fn at22_stream_get_size_formula() {
    // S = 12 + 16 + 4·n + 20·totalNumFrames (§4.7), on a synthetic animation with an absent
    // sequence: n = 3, frames 2 + 0 + 1.
    let mut a = DMorphAnimation::create(3).unwrap();
    a.create_frames(0, 2).unwrap();
    a.create_frames(2, 1).unwrap();
    a.frame_set(0, 0, 0.0, 1.0, 1.0, 1).unwrap();
    a.frame_set(0, 1, 1.0, 0.0, 0.5, NULL_FRAME).unwrap();
    a.frame_set(2, 0, 0.25, 0.75, 2.0, 0).unwrap();
    assert_eq!(a.stream_get_size(), 12 + 16 + 12 + 60);
    let bytes = a.to_bytes().unwrap();
    assert_eq!(bytes.len(), 12 + a.stream_get_size());
    let b = DMorphAnimation::from_bytes(&bytes).unwrap();
    assert_eq!(b, a);
    assert_eq!(b.num_frames(1), 0);
    assert_eq!(b.to_bytes().unwrap(), bytes);
}

#[test]
fn dma_is_a_top_level_object_of_rwfile() {
    let Some(bytes) = corpus_file(&FACE_DMA) else {
        return;
    };
    let e = engine();
    let read = RwFile::read(&bytes, &e).unwrap();
    let Object::Other(c) = &read.file.objects[0] else {
        panic!("0x1E is kept as a chunk tree");
    };
    assert_eq!(c.type_id, dmorph::DMORPH_ANIMATION_ID);
    let a = DMorphAnimation::from_chunk(c).unwrap();
    assert_eq!(a.num_dmorph_targets(), 2);
    assert_eq!(read.file.to_bytes(&e).unwrap(), bytes);
}

// ---------------------------------------------------------------------------------------
// AT-23: playback

/// AT-23 on a fresh state: a single AddTime of `dt` gives `values`, `frames`, `loops`.
fn at23_case(
    anim: &DMorphAnimation,
    dt: f32,
    values: [f32; 2],
    frames: Option<[u32; 2]>,
    loops: usize,
) {
    let g = two_target_geometry();
    let mut a = atomic();
    atomic_set_animation(&mut a, &g, Some(Arc::new(anim.clone()))).unwrap();
    assert_eq!(atomic_get_dmorph_values(&mut a, &g), &[0.0, 0.0]);
    let count = Arc::new(AtomicUsize::new(0));
    let c = Arc::clone(&count);
    atomic_set_anim_loop_callback(
        &mut a,
        Some(Arc::new(move |_: &mut Atomic| {
            c.fetch_add(1, Ordering::SeqCst);
        })),
    );
    atomic_add_time(&mut a, dt).unwrap();
    let v = atomic_get_dmorph_values(&mut a, &g).to_vec();
    for i in 0..2 {
        assert!(close(v[i], values[i], 1e-5), "dt {dt}: {v:?} vs {values:?}");
    }
    if let Some(f) = frames {
        assert_eq!(atomic_get_anim_frame(&a, 0), Some(f[0]));
        assert_eq!(atomic_get_anim_frame(&a, 1), Some(f[1]));
    }
    assert_eq!(count.load(Ordering::SeqCst), loops, "dt {dt}");
    assert!(close(atomic_get_anim_time(&a).unwrap(), dt, 1e-6));
}

fn at23_all(anim: &DMorphAnimation) {
    at23_case(anim, 0.3, [0.473684, 0.0], Some([0, 0]), 0);
    at23_case(anim, 0.8, [0.583333, 0.0], Some([1, 1]), 0);
    at23_case(anim, 1.2, [0.0, 0.454546], Some([2, 2]), 0);
    at23_case(anim, 2.1, [0.157895, 0.0], Some([0, 0]), 1);
    at23_case(anim, 4.05, [0.0789474, 0.0], Some([0, 0]), 1);
    // 21 × 0.1: same as 2.1, one callback in total; GetAnimTime keeps accumulating.
    let g = two_target_geometry();
    let mut a = atomic();
    atomic_set_animation(&mut a, &g, Some(Arc::new(anim.clone()))).unwrap();
    let count = Arc::new(AtomicUsize::new(0));
    let c = Arc::clone(&count);
    atomic_set_anim_loop_callback(
        &mut a,
        Some(Arc::new(move |_: &mut Atomic| {
            c.fetch_add(1, Ordering::SeqCst);
        })),
    );
    for _ in 0..21 {
        atomic_add_time(&mut a, 0.1).unwrap();
    }
    let v = atomic_get_dmorph_values(&mut a, &g).to_vec();
    assert!(
        close(v[0], 0.157895, 1e-4) && close(v[1], 0.0, 1e-6),
        "{v:?}"
    );
    assert_eq!(count.load(Ordering::SeqCst), 1);
    assert!(close(atomic_get_anim_time(&a).unwrap(), 2.1, 1e-5));
}

#[test]
fn at23_playback_table_animation() {
    at23_all(&face_table_anim());
}

#[test]
fn at23_playback_face_dma() {
    let Some(bytes) = corpus_file(&FACE_DMA) else {
        return;
    };
    at23_all(&DMorphAnimation::from_bytes(&bytes).unwrap());
}

// ---------------------------------------------------------------------------------------
// AT-24: null frame, absent sequences

#[test]
fn at24_null_frame_keeps_last_value_and_absent_sequence_gets_zero() {
    let mut anim = DMorphAnimation::create(2).unwrap();
    anim.create_frames(0, 1).unwrap();
    anim.frame_set(0, 0, 0.0, 1.0, 1.0, NULL_FRAME).unwrap();
    let g = two_target_geometry();
    let mut a = atomic();
    atomic_get_dmorph_values(&mut a, &g).copy_from_slice(&[0.3, 0.7]);
    atomic_set_animation(&mut a, &g, Some(Arc::new(anim))).unwrap();
    // R-DM-17 / §8 item 39: the target without a sequence is zeroed.
    assert_eq!(atomic_get_dmorph_values(&mut a, &g), &[0.0, 0.0]);
    assert_eq!(atomic_get_anim_frame(&a, 1), Some(NULL_FRAME));
    atomic_add_time(&mut a, 0.5).unwrap();
    assert!(close(atomic_get_dmorph_values(&mut a, &g)[0], 0.5, 1e-6));
    atomic_add_time(&mut a, 1.0).unwrap();
    assert_eq!(atomic_get_anim_frame(&a, 0), Some(NULL_FRAME));
    assert!(close(atomic_get_dmorph_values(&mut a, &g)[0], 0.5, 1e-6));
    // R-DM-21: the value is now procedural.
    atomic_get_dmorph_values(&mut a, &g)[0] = 0.9;
    atomic_add_time(&mut a, 3.0).unwrap();
    assert_eq!(atomic_get_dmorph_values(&mut a, &g)[0], 0.9);
}

// ---------------------------------------------------------------------------------------
// AT-25: RLE generation

#[test]
fn at25_rle_generation_positions() {
    let g = base_geometry(300, 0);
    let base = &g.morph_targets[0].vertices;
    let mut t = base.clone();
    for v in &mut t[5..10] {
        *v += V3d::new(0.0, 1.0, 0.0);
    }
    let d = DMorphTarget::from_arrays(
        300,
        TargetArrays {
            vertices: Some(base),
            ..Default::default()
        },
        TargetArrays {
            vertices: Some(&t),
            ..Default::default()
        },
        gf::POSITIONS,
        Sphere::default(),
    )
    .unwrap();
    assert_eq!(d.rle_code(), &[0x05, 0x85, 0x7F, 0x7F, 0x24]);
    assert_eq!(d.num_data(), 5);
    assert_eq!(d.vertex_deltas(), &[V3d::new(0.0, 1.0, 0.0); 5]);
    assert!(d.normal_deltas().is_empty());
    // R-DM-4: bbox (-10,0,0)..(10,1,0), centre (0,0.5,0), farthest point at sqrt(100.25).
    let s = d.bounding_sphere();
    assert!(vclose(s.center, V3d::new(0.0, 0.5, 0.0), 1e-5));
    assert!(close(s.radius, 100.25f32.sqrt() * 1.001, 1e-4));
    // R-DM-8.
    assert_eq!(d.lock_flags(), 0x02);
    assert_eq!(d.flags(), gf::POSITIONS);
}

#[test]
fn at25_insignificant_position_move() {
    let g = base_geometry(300, 0);
    let base = &g.morph_targets[0].vertices;
    let mut t = base.clone();
    t[20].y += 1e-7;
    assert_ne!(t[20], base[20]);
    let arr = |v| TargetArrays {
        vertices: Some(v),
        ..Default::default()
    };
    let d = DMorphTarget::from_arrays(300, arr(base), arr(&t), gf::POSITIONS, Sphere::default())
        .unwrap();
    assert_eq!(d.num_data(), 0);
    assert_eq!(d.rle_code(), &[0x7F, 0x7F, 0x2E]);
}

#[test]
fn at25_normal_change_is_significant() {
    let g = base_geometry(300, gf::NORMALS);
    let mt = &g.morph_targets[0];
    let mut n = mt.normals.clone();
    n[30].x += 2e-4;
    let d = DMorphTarget::from_arrays(
        300,
        TargetArrays {
            vertices: Some(&mt.vertices),
            normals: Some(&mt.normals),
            ..Default::default()
        },
        TargetArrays {
            vertices: Some(&mt.vertices),
            normals: Some(&n),
            ..Default::default()
        },
        gf::POSITIONS | gf::NORMALS,
        Sphere::default(),
    )
    .unwrap();
    // 30 skip, 1 delta, 269 skip = 127 + 127 + 15.
    assert_eq!(d.rle_code(), &[0x1E, 0x81, 0x7F, 0x7F, 0x0F]);
    assert_eq!(d.num_data(), 1);
    // R-DM-7: every enabled component is stored for a delta vertex, even a zero one.
    assert_eq!(d.vertex_deltas(), &[V3d::ZERO]);
    assert!(close(d.normal_deltas()[0].x, 2e-4, 1e-7));
    assert_eq!(d.lock_flags(), 0x06);
}

#[test]
fn r_dm_5_prelit_and_texcoord_significance() {
    let nv = 4;
    let verts = vec![V3d::ZERO; nv];
    let base_c = vec![Rgba::new(10, 20, 30, 255); nv];
    let mut tc = base_c.clone();
    tc[1].a = 254; // any byte differs: significant; stored wrapping: 254 − 255 = 255.
    let base_uv = vec![TexCoords { u: 0.5, v: 0.5 }; nv];
    let mut tuv = base_uv.clone();
    tuv[2].u += 5e-5; // (5e-5)² < (1e-4)²: not significant
    tuv[3].v += 2e-4; // significant
    let d = DMorphTarget::from_arrays(
        nv,
        TargetArrays {
            vertices: Some(&verts),
            prelit: Some(&base_c),
            tex_coords: Some(&base_uv),
            ..Default::default()
        },
        TargetArrays {
            vertices: Some(&verts),
            prelit: Some(&tc),
            tex_coords: Some(&tuv),
            ..Default::default()
        },
        gf::PRELIT | gf::TEXTURED,
        Sphere {
            center: V3d::ONE,
            radius: 3.0,
        },
    )
    .unwrap();
    assert_eq!(d.rle_code(), &[0x01, 0x81, 0x01, 0x81]);
    assert_eq!(
        d.prelit_deltas(),
        &[Rgba::new(0, 0, 0, 255), Rgba::new(0, 0, 0, 0)]
    );
    assert!(close(d.tex_coord_deltas()[1].v, 2e-4, 1e-7));
    // R-DM-4: without POSITIONS the base sphere is copied.
    assert_eq!(d.bounding_sphere().radius, 3.0);
    assert_eq!(d.lock_flags(), 0x18);
}

// ---------------------------------------------------------------------------------------
// AT-26, AT-27: building and removal

/// A 6-vertex base with 3 targets: target i moves vertex i and i+3 by distinct amounts.
fn three_target_geometry() -> (Geometry, Vec<Vec<V3d>>) {
    let mut g = base_geometry(6, gf::NORMALS);
    geometry_create_dmorph_targets(&mut g, 3).unwrap();
    let base = g.morph_targets[0].vertices.clone();
    let mut deltas = Vec::new();
    for i in 0..3 {
        let mut delta = vec![V3d::ZERO; 6];
        delta[i] = V3d::new(0.0, 1.0 + i as f32, 0.0);
        delta[i + 3] = V3d::new(0.5, 0.0, -(i as f32) - 1.0);
        let t: Vec<V3d> = base.iter().zip(&delta).map(|(b, d)| *b + *d).collect();
        geometry_add_dmorph_target(
            &mut g,
            i,
            TargetArrays {
                vertices: Some(&t),
                ..Default::default()
            },
            gf::POSITIONS,
        )
        .unwrap();
        deltas.push(delta);
    }
    (g, deltas)
}

fn expected(base: &[V3d], deltas: &[Vec<V3d>], values: &[f32]) -> Vec<V3d> {
    (0..base.len())
        .map(|k| {
            base[k]
                + deltas
                    .iter()
                    .zip(values)
                    .map(|(d, &v)| v * d[k])
                    .fold(V3d::ZERO, |a, b| a + b)
        })
        .collect()
}

#[test]
fn at26_build_and_application() {
    let (mut g, deltas) = three_target_geometry();
    let original = g.morph_targets[0].vertices.clone();
    let mut a = atomic();
    atomic_get_dmorph_values(&mut a, &g).copy_from_slice(&[1.0, 0.5, -1.0]);
    // Without RpDMorphAtomicInitialize the build does nothing (R-DM-11).
    assert!(!atomic_is_initialized(&a));
    assert!(!atomic_build(&a, &mut g).unwrap());
    assert_eq!(g.morph_targets[0].vertices, original);
    atomic_initialize(&mut a);
    assert!(atomic_build(&a, &mut g).unwrap());
    let want = expected(&original, &deltas, &[1.0, 0.5, -1.0]);
    for (got, w) in g.morph_targets[0].vertices.iter().zip(&want) {
        assert!(vclose(*got, *w, 1e-4));
    }
    assert_eq!(
        geometry_dmorph(&g).unwrap().applied_values(),
        &[1.0, 0.5, -1.0]
    );
    // Only the difference of target 0 is applied: 2 delta vertices touched.
    atomic_get_dmorph_values(&mut a, &g)[0] = 0.25;
    let vals = atomic_get_dmorph_values(&mut a, &g).to_vec();
    let touched = dmorph::geometry_apply_dmorph_values(&mut g, &vals).unwrap();
    assert_eq!(touched, 2);
    let want = expected(&original, &deltas, &[0.25, 0.5, -1.0]);
    for (got, w) in g.morph_targets[0].vertices.iter().zip(&want) {
        assert!(vclose(*got, *w, 1e-4));
    }
    // Nothing changed: nothing to do.
    assert_eq!(
        dmorph::geometry_apply_dmorph_values(&mut g, &vals).unwrap(),
        0
    );
}

#[test]
fn at26_stream_loaded_atomics_are_initialised() {
    let Some(bytes) = corpus_file(&FACE_DFF) else {
        return;
    };
    let e = engine();
    let (mut f, ai, gi) = read_face(&bytes, &e);
    let clump = f.clump_mut().unwrap();
    assert!(atomic_is_initialized(&clump.atomics[ai]));
    let before = clump.geometries()[gi].morph_targets[0].vertices.clone();
    let g = clump.geometries()[gi].clone();
    atomic_get_dmorph_values(&mut clump.atomics[ai], &g)[0] = 1.0;
    assert!(dmorph::clump_atomic_build(clump, ai).unwrap());
    let after = &clump.geometries()[gi].morph_targets[0].vertices;
    let t0 = geometry_get_dmorph_target(&clump.geometries()[gi], 0).unwrap();
    let mut moved = 0;
    for s in t0.spans() {
        for k in 0..s.count as usize {
            let v = s.first_vertex as usize + k;
            let d = t0.vertex_deltas()[s.first_data as usize + k];
            assert!(vclose(after[v], before[v] + d, 1e-3));
            moved += 1;
        }
    }
    assert_eq!(moved, 1908);
}

#[test]
fn at27_removal_keeps_influence() {
    let (mut g, deltas) = three_target_geometry();
    let original = g.morph_targets[0].vertices.clone();
    let mut a = atomic();
    atomic_initialize(&mut a);
    atomic_get_dmorph_values(&mut a, &g)[0] = 1.0;
    atomic_build(&a, &mut g).unwrap();
    geometry_remove_dmorph_target(&mut g, 0).unwrap();
    assert!(geometry_get_dmorph_target(&g, 0).unwrap().is_empty());
    // The influence stays, whatever the value becomes (faithful mode).
    atomic_get_dmorph_values(&mut a, &g)[0] = 0.0;
    atomic_build(&a, &mut g).unwrap();
    let want = expected(&original, &deltas, &[1.0, 0.0, 0.0]);
    for (got, w) in g.morph_targets[0].vertices.iter().zip(&want) {
        assert!(vclose(*got, *w, 1e-5));
    }

    // Value 0 applied before removal: the base is the original again.
    let (mut g, _) = three_target_geometry();
    let mut a = atomic();
    atomic_initialize(&mut a);
    atomic_get_dmorph_values(&mut a, &g)[0] = 1.0;
    atomic_build(&a, &mut g).unwrap();
    atomic_get_dmorph_values(&mut a, &g)[0] = 0.0;
    atomic_build(&a, &mut g).unwrap();
    geometry_remove_dmorph_target(&mut g, 0).unwrap();
    for (got, w) in g.morph_targets[0].vertices.iter().zip(&original) {
        assert!(vclose(*got, *w, 1e-6));
    }
}

// ---------------------------------------------------------------------------------------
// AT-28: the geometry extension

#[test]
fn at28_face_dff_extension() {
    let Some(bytes) = corpus_file(&FACE_DFF) else {
        return;
    };
    let e = engine();
    let read = RwFile::read(&bytes, &e).unwrap();
    let clump = read.file.clump().unwrap();
    let g = clump
        .geometries()
        .iter()
        .find(|g| geometry_get_num_dmorph_targets(g) > 0)
        .expect("a DMorph geometry");
    assert_eq!(g.format, 0x10075);
    assert_eq!(g.num_vertices, 1908);
    let d = geometry_dmorph(g).unwrap();
    assert_eq!(d.targets().len(), 2);
    for (t, name) in d.targets().iter().zip(["rage01", "smile01"]) {
        assert_eq!(t.name().as_deref(), Some(name));
        assert_eq!(t.name_bytes().len(), name.len() + 1);
        assert_eq!(t.flags(), 0x12);
        assert_eq!(t.lock_flags(), 0x06);
        assert_eq!(t.rle_code().len(), 16);
        assert!(t.rle_code()[..15].iter().all(|&c| c == 0xFE));
        let sum: u32 = t.rle_code().iter().map(|&c| u32::from(c & 0x7F)).sum();
        assert_eq!(sum, 1908);
        assert_eq!(t.num_data(), 1908);
        assert_eq!(t.vertex_deltas().len(), 1908);
        assert_eq!(t.normal_deltas().len(), 1908);
    }
    assert!(close(
        d.targets()[0].bounding_sphere().radius,
        124.54308,
        1e-3
    ));
    assert_eq!(d.stream_size(), 91707);
    let entry = g.extension.entry(DMORPH_PLUGIN_ID).unwrap();
    assert!(matches!(entry.data, ExtData::Typed(_)));
    assert_eq!(read.file.to_bytes(&e).unwrap(), bytes);
}

#[test]
fn at28_synthetic_round_trip_all_components() {
    let nv = 5;
    let mut g = Geometry::new(
        nv,
        0,
        gf::POSITIONS | gf::NORMALS | gf::PRELIT | gf::TEXTURED,
    )
    .unwrap();
    for (i, v) in g.morph_targets[0].vertices.iter_mut().enumerate() {
        *v = V3d::new(i as f32, 0.0, 0.0);
    }
    let mt = g.morph_targets[0].clone();
    let mut verts = mt.vertices.clone();
    verts[1].z = 2.0;
    let mut normals = mt.normals.clone();
    normals[2] = V3d::X;
    let mut prelit = g.prelit.clone().unwrap();
    prelit[3] = Rgba::new(1, 2, 3, 4);
    let mut uv = g.tex_coords[0].clone();
    uv[4].u = 0.5;
    geometry_create_dmorph_targets(&mut g, 2).unwrap();
    geometry_add_dmorph_target(
        &mut g,
        0,
        TargetArrays {
            vertices: Some(&verts),
            normals: Some(&normals),
            prelit: Some(&prelit),
            tex_coords: Some(&uv),
        },
        gf::POSITIONS | gf::NORMALS | gf::PRELIT | gf::TEXTURED,
    )
    .unwrap();
    geometry_get_dmorph_target_mut(&mut g, 0)
        .unwrap()
        .set_name(Some("all"))
        .unwrap();
    // Target 1: added, then removed (an empty target).
    geometry_add_dmorph_target(
        &mut g,
        1,
        TargetArrays {
            vertices: Some(&verts),
            ..Default::default()
        },
        gf::POSITIONS,
    )
    .unwrap();
    geometry_remove_dmorph_target(&mut g, 1).unwrap();

    let t = geometry_get_dmorph_target(&g, 0).unwrap();
    assert_eq!(t.rle_code(), &[0x01, 0x84]);
    assert_eq!(t.num_data(), 4);
    // §4.6: 4 + (4 + L + 16 + C + D·(12+12+4+8) + 16) + (4 + 0 + 16 + 0 + 0 + 16).
    let want = 4 + (4 + 4 + 16 + 2 + 4 * 36 + 16) + 36;
    let d = geometry_dmorph(&g).unwrap();
    assert_eq!(d.stream_size(), want);

    let mut w = Writer::new();
    assert!(DMorphGeometryCodec.write(d, &g, &mut w).unwrap());
    let bytes = w.into_bytes();
    assert_eq!(bytes.len(), want);
    // Hand-checked fields: count, name length, name, flags, lock flags, C, D.
    assert_eq!(&bytes[0..4], &2u32.to_le_bytes());
    assert_eq!(&bytes[4..8], &4i32.to_le_bytes());
    assert_eq!(&bytes[8..12], b"all\0");
    assert_eq!(&bytes[12..16], &0x1Eu32.to_le_bytes());
    assert_eq!(&bytes[16..20], &0x1Eu32.to_le_bytes());
    assert_eq!(&bytes[20..24], &2u32.to_le_bytes());
    assert_eq!(&bytes[24..28], &4u32.to_le_bytes());
    // The empty target: L=0, flags 0, C=0, D=0, zero sphere.
    assert!(bytes[bytes.len() - 36..].iter().all(|&b| b == 0));

    let e = engine();
    let mut ctx = ReadCtx::new(&e);
    let mut r = Reader::new(&bytes, 0);
    let back = DMorphGeometryCodec.read(&mut r, &g, &mut ctx).unwrap();
    assert!(r.is_empty());
    let back = back.as_any().downcast_ref::<DMorphGeometry>().unwrap();
    assert_eq!(back.targets(), d.targets());
    let mut w2 = Writer::new();
    DMorphGeometryCodec.write(back, &g, &mut w2).unwrap();
    assert_eq!(w2.into_bytes(), bytes);
}

/// Every corpus file carrying a 0x122 chunk reads it typed and writes back byte-identical;
/// every other file is unaffected by the plugin.
#[test]
fn corpus_round_trip_with_dmorph_typed() {
    let Some(root) = rw_corpus::root() else {
        return;
    };
    let e = engine();
    let mut typed = 0;
    for f in rw_corpus::files(&root) {
        let bytes = std::fs::read(&f).unwrap();
        let read = RwFile::read(&bytes, &e).unwrap_or_else(|err| panic!("{}: {err}", f.display()));
        if let Some(c) = read.file.clump() {
            for g in c.geometries() {
                assert!(
                    g.extension.raw(DMORPH_PLUGIN_ID).is_none(),
                    "{}: 0x122 stayed raw",
                    f.display()
                );
                if geometry_dmorph(g).is_some() {
                    typed += 1;
                }
            }
        }
        assert_eq!(read.file.to_bytes(&e).unwrap(), bytes, "{}", f.display());
    }
    assert!(typed >= 1, "face.dff's DMorph geometry was not found typed");
}

// ---------------------------------------------------------------------------------------
// AT-29: TransformDMorphTargets

#[test]
fn at29_transform_dmorph_targets() {
    let (mut g, _) = three_target_geometry();
    // Give target 0 normals too, to check they are transformed as vectors.
    let mt = g.morph_targets[0].clone();
    let mut n = mt.normals.clone();
    n[0] = V3d::new(0.0, 0.0, 1.0);
    geometry_add_dmorph_target(
        &mut g,
        0,
        TargetArrays {
            vertices: Some(&mt.vertices.iter().map(|v| *v + V3d::X).collect::<Vec<_>>()),
            normals: Some(&n),
            ..Default::default()
        },
        gf::POSITIONS | gf::NORMALS,
    )
    .unwrap();
    let before: Vec<DMorphTarget> = geometry_dmorph(&g).unwrap().targets().to_vec();
    let base_before = g.morph_targets[0].vertices.clone();
    let mut m = RwMatrix::scaling(V3d::splat(2.0));
    m.pos = V3d::splat(5.0);
    geometry_transform_dmorph_targets(&mut g, &m).unwrap();
    for (b, a) in before.iter().zip(geometry_dmorph(&g).unwrap().targets()) {
        for (x, y) in b.vertex_deltas().iter().zip(a.vertex_deltas()) {
            assert_eq!(*y, *x * 2.0);
        }
        for (x, y) in b.normal_deltas().iter().zip(a.normal_deltas()) {
            assert_eq!(*y, *x * 2.0);
        }
        assert_eq!(b.bounding_sphere(), a.bounding_sphere());
        assert_eq!(b.rle_code(), a.rle_code());
    }
    assert_eq!(before[0].vertex_deltas()[0], V3d::X);
    assert_eq!(g.morph_targets[0].vertices, base_before);
}

// ---------------------------------------------------------------------------------------
// AT-30: frame access

#[test]
fn at30_frame_access() {
    let g = two_target_geometry();
    let mut a = atomic();
    atomic_set_animation(&mut a, &g, Some(Arc::new(face_table_anim()))).unwrap();
    atomic_set_anim_frame(&mut a, 1, 2).unwrap();
    assert_eq!(atomic_get_dmorph_values(&mut a, &g)[1], 0.0); // frames[2].startValue of T1
    assert_eq!(atomic_get_anim_frame(&a, 1), Some(2));
    assert_eq!(atomic_get_anim_frame_time(&a, 1), Some(0.0));
    atomic_set_anim_frame(&mut a, 1, 3).unwrap();
    assert_eq!(atomic_get_dmorph_values(&mut a, &g)[1], 1.0); // frames[3].startValue of T1
    atomic_set_anim_frame(&mut a, 1, 2).unwrap();
    atomic_set_anim_frame_time(&mut a, 1, 0.18333).unwrap();
    assert!(close(atomic_get_dmorph_values(&mut a, &g)[1], 0.5, 1e-4));
    assert_eq!(atomic_get_anim_frame_time(&a, 1), Some(0.18333));
    // Out of range frame time, frame index: errors.
    assert!(atomic_set_anim_frame_time(&mut a, 1, 0.5).is_err());
    assert!(atomic_set_anim_frame_time(&mut a, 1, -0.1).is_err());
    assert!(atomic_set_anim_frame(&mut a, 1, 4).is_err());
    // NULLFRAME disconnects; AddTime leaves the value.
    atomic_get_dmorph_values(&mut a, &g)[0] = 0.42;
    atomic_set_anim_frame(&mut a, 0, NULL_FRAME).unwrap();
    assert_eq!(atomic_get_dmorph_values(&mut a, &g)[0], 0.42);
    atomic_add_time(&mut a, 1.0).unwrap();
    assert_eq!(atomic_get_dmorph_values(&mut a, &g)[0], 0.42);
    assert_eq!(atomic_get_anim_frame(&a, 0), Some(NULL_FRAME));
    // A disconnected target has no frame time to set.
    assert!(atomic_set_anim_frame_time(&mut a, 0, 0.0).is_err());
}

// ---------------------------------------------------------------------------------------
// Other rules

#[test]
fn r_dm_3_create_and_destroy() {
    let mut g = base_geometry(4, 0);
    assert_eq!(geometry_get_num_dmorph_targets(&g), 0);
    assert!(geometry_create_dmorph_targets(&mut g, 0).is_err());
    geometry_create_dmorph_targets(&mut g, 3).unwrap();
    assert_eq!(geometry_get_num_dmorph_targets(&g), 3);
    assert_eq!(geometry_dmorph(&g).unwrap().applied_values(), &[0.0; 3]);
    assert!(geometry_dmorph(&g)
        .unwrap()
        .targets()
        .iter()
        .all(DMorphTarget::is_empty));
    assert!(geometry_create_dmorph_targets(&mut g, 2).is_err());
    geometry_destroy_dmorph_targets(&mut g).unwrap();
    assert_eq!(geometry_get_num_dmorph_targets(&g), 0);
    assert!(g.extension.entry(DMORPH_PLUGIN_ID).is_none());
    assert!(geometry_destroy_dmorph_targets(&mut g).is_err());
}

#[test]
fn r_dm_9_flags_query_and_add_checks() {
    let mut g = base_geometry(4, gf::NORMALS);
    geometry_create_dmorph_targets(&mut g, 1).unwrap();
    let n = g.morph_targets[0].normals.clone();
    // Flags are given back exactly.
    geometry_add_dmorph_target(
        &mut g,
        0,
        TargetArrays {
            normals: Some(&n),
            ..Default::default()
        },
        gf::NORMALS,
    )
    .unwrap();
    assert_eq!(
        geometry_get_dmorph_target(&g, 0).unwrap().flags(),
        gf::NORMALS
    );
    // PRELIT is not in the geometry's flags; the index must exist; arrays must be given.
    let c = vec![Rgba::WHITE; 4];
    let arr = TargetArrays {
        prelit: Some(&c),
        ..Default::default()
    };
    assert!(geometry_add_dmorph_target(&mut g, 0, arr, gf::PRELIT).is_err());
    assert!(geometry_add_dmorph_target(&mut g, 1, TargetArrays::default(), 0).is_err());
    assert!(geometry_add_dmorph_target(&mut g, 0, TargetArrays::default(), gf::POSITIONS).is_err());
    // A wrong-length array.
    let short = vec![V3d::ZERO; 3];
    let arr = TargetArrays {
        vertices: Some(&short),
        ..Default::default()
    };
    assert!(geometry_add_dmorph_target(&mut g, 0, arr, gf::POSITIONS).is_err());
    // Names.
    let t = geometry_get_dmorph_target_mut(&mut g, 0).unwrap();
    assert!(t.set_name(Some("a\0b")).is_err());
    t.set_name(Some("smile")).unwrap();
    assert_eq!(t.name().as_deref(), Some("smile"));
    t.set_name(None).unwrap();
    assert_eq!(t.name(), None);
}

#[test]
fn r_dm_10_values_zero_filled_and_negative_allowed() {
    let (mut g, deltas) = three_target_geometry();
    let original = g.morph_targets[0].vertices.clone();
    let mut a = atomic();
    assert_eq!(atomic_get_dmorph_values(&mut a, &g), &[0.0; 3]);
    atomic_initialize(&mut a);
    atomic_get_dmorph_values(&mut a, &g).copy_from_slice(&[-2.0, 0.0, 3.0]);
    atomic_build(&a, &mut g).unwrap();
    let want = expected(&original, &deltas, &[-2.0, 0.0, 3.0]);
    for (got, w) in g.morph_targets[0].vertices.iter().zip(&want) {
        assert!(vclose(*got, *w, 1e-5));
    }
    // Non-finite values are refused before anything changes.
    let snapshot = g.morph_targets[0].vertices.clone();
    atomic_get_dmorph_values(&mut a, &g)[1] = f32::NAN;
    assert!(atomic_build(&a, &mut g).is_err());
    assert_eq!(g.morph_targets[0].vertices, snapshot);
}

#[test]
fn r_dm_12_all_components_and_texcoord_set_0_only() {
    let nv = 3;
    let mut g = Geometry::new(
        nv,
        0,
        gf::POSITIONS | gf::NORMALS | gf::PRELIT | gf::TEXTURED2,
    )
    .unwrap();
    assert_eq!(g.tex_coords.len(), 2);
    g.prelit.as_mut().unwrap()[1] = Rgba::new(100, 100, 100, 100);
    let mt = g.morph_targets[0].clone();
    let verts: Vec<V3d> = mt
        .vertices
        .iter()
        .map(|v| *v + V3d::new(0.0, 2.0, 0.0))
        .collect();
    let normals: Vec<V3d> = mt.normals.iter().map(|n| *n + V3d::X).collect();
    let mut prelit = g.prelit.clone().unwrap();
    prelit[1] = Rgba::new(110, 90, 100, 100); // +10, −10 (stored 246)
    let uv: Vec<TexCoords> = g.tex_coords[0]
        .iter()
        .map(|t| TexCoords {
            u: t.u + 1.0,
            v: t.v,
        })
        .collect();
    geometry_create_dmorph_targets(&mut g, 1).unwrap();
    geometry_add_dmorph_target(
        &mut g,
        0,
        TargetArrays {
            vertices: Some(&verts),
            normals: Some(&normals),
            prelit: Some(&prelit),
            tex_coords: Some(&uv),
        },
        gf::POSITIONS | gf::NORMALS | gf::PRELIT | gf::TEXTURED,
    )
    .unwrap();
    let set1 = g.tex_coords[1].clone();
    let mut a = atomic();
    atomic_initialize(&mut a);
    atomic_get_dmorph_values(&mut a, &g)[0] = 0.5;
    atomic_build(&a, &mut g).unwrap();
    for k in 0..nv {
        assert_eq!(
            g.morph_targets[0].vertices[k],
            mt.vertices[k] + V3d::new(0.0, 1.0, 0.0)
        );
        assert_eq!(
            g.morph_targets[0].normals[k],
            mt.normals[k] + V3d::new(0.5, 0.0, 0.0)
        );
        assert_eq!(g.tex_coords[0][k].u, 0.5);
    }
    assert_eq!(g.tex_coords[1], set1);
    // Prelit, value 0.5: +trunc(0.5·10) = +5 and +trunc(0.5·246) = +123 (the unsigned quirk).
    assert_eq!(g.prelit.as_ref().unwrap()[1], Rgba::new(105, 223, 100, 100));
    // Value 1: −trunc(0.5·Δ) + trunc(1·Δ): exact target colour.
    atomic_get_dmorph_values(&mut a, &g)[0] = 1.0;
    atomic_build(&a, &mut g).unwrap();
    assert_eq!(g.prelit.as_ref().unwrap()[1], Rgba::new(110, 90, 100, 100));
}

#[test]
fn r_dm_14_applied_state_is_per_geometry() {
    let (mut g, deltas) = three_target_geometry();
    let original = g.morph_targets[0].vertices.clone();
    let mut a = atomic();
    let mut b = atomic();
    atomic_initialize(&mut a);
    atomic_initialize(&mut b);
    atomic_get_dmorph_values(&mut a, &g)[0] = 1.0;
    atomic_get_dmorph_values(&mut b, &g)[0] = 0.5;
    atomic_build(&a, &mut g).unwrap();
    atomic_build(&b, &mut g).unwrap();
    let want = expected(&original, &deltas, &[0.5, 0.0, 0.0]);
    for (got, w) in g.morph_targets[0].vertices.iter().zip(&want) {
        assert!(vclose(*got, *w, 1e-5));
    }
    atomic_build(&a, &mut g).unwrap();
    let want = expected(&original, &deltas, &[1.0, 0.0, 0.0]);
    for (got, w) in g.morph_targets[0].vertices.iter().zip(&want) {
        assert!(vclose(*got, *w, 1e-5));
    }
}

#[test]
fn r_dm_22_negative_nan_and_infinite_time_rejected() {
    let g = two_target_geometry();
    let mut a = atomic();
    assert!(atomic_add_time(&mut a, 0.1).is_err()); // no animation
    atomic_set_animation(&mut a, &g, Some(Arc::new(face_table_anim()))).unwrap();
    for dt in [-0.1, f32::NAN, f32::INFINITY] {
        assert!(atomic_add_time(&mut a, dt).is_err(), "{dt}");
    }
    assert_eq!(atomic_get_anim_time(&a), Some(0.0));
    // SetAnimation needs DMorph targets on the geometry.
    let plain = base_geometry(4, 0);
    let mut b = atomic();
    assert!(atomic_set_animation(&mut b, &plain, Some(Arc::new(face_table_anim()))).is_err());
    // None detaches.
    atomic_set_animation(&mut a, &g, None).unwrap();
    assert!(dmorph::atomic_get_animation(&a).is_none());
}

#[test]
fn r_dm_19_loop_is_a_move_to_a_lower_index() {
    // Sequence 0 → 2 → 1 → 0 "loops" at 2 → 1 and at 1 → 0 (§8 item 38).
    let mut anim = DMorphAnimation::create(1).unwrap();
    anim.create_frames(0, 3).unwrap();
    anim.frame_set(0, 0, 0.0, 1.0, 1.0, 2).unwrap();
    anim.frame_set(0, 2, 0.0, 1.0, 1.0, 1).unwrap();
    anim.frame_set(0, 1, 0.0, 1.0, 1.0, 0).unwrap();
    let anim = Arc::new(anim);
    let mut v = [0.0];
    let mut i = DMorphInterpolator::new(Arc::clone(&anim), &mut v);
    assert!(!i.add_time(1.5, &mut v).unwrap()); // 0 → 2
    assert!(i.add_time(1.0, &mut v).unwrap()); // 2 → 1
    assert!(i.add_time(1.0, &mut v).unwrap()); // 1 → 0
    assert_eq!(i.frame(0), Some(0));
    // A self-loop (0 → 0) never moves to a lower index.
    let mut s = DMorphAnimation::create(1).unwrap();
    s.create_frames(0, 1).unwrap();
    s.frame_set(0, 0, 0.0, 1.0, 1.0, 0).unwrap();
    let mut i = DMorphInterpolator::new(Arc::new(s), &mut v);
    assert!(!i.add_time(2.5, &mut v).unwrap());
    assert!(close(v[0], 0.5, 1e-6));
}

#[test]
fn r_dm_24_atomic_clone_copies_values_not_animation() {
    let g = two_target_geometry();
    let mut a = atomic();
    atomic_initialize(&mut a);
    atomic_set_animation(&mut a, &g, Some(Arc::new(face_table_anim()))).unwrap();
    atomic_add_time(&mut a, 0.3).unwrap();
    atomic_set_anim_loop_callback(&mut a, Some(Arc::new(|_: &mut Atomic| {})));
    let mut b = a.clone();
    assert!(dmorph::atomic_get_animation(&b).is_none());
    assert!(dmorph::atomic_get_anim_loop_callback(&b).is_none());
    assert!(atomic_is_initialized(&b));
    assert!(close(
        atomic_get_dmorph_values(&mut b, &g)[0],
        0.473684,
        1e-5
    ));
}

/// A loop callback that calls AddTime on its atomic (which loops again): it is not re-entered,
/// so this ends, with one call, and the callback stays installed.
#[test]
fn loop_callback_calling_add_time_does_not_recurse() {
    let g = two_target_geometry();
    let mut a = atomic();
    atomic_set_animation(&mut a, &g, Some(Arc::new(face_table_anim()))).unwrap();
    let count = Arc::new(AtomicUsize::new(0));
    let c = Arc::clone(&count);
    atomic_set_anim_loop_callback(
        &mut a,
        Some(Arc::new(move |at: &mut Atomic| {
            c.fetch_add(1, Ordering::SeqCst);
            atomic_add_time(at, 2.0).unwrap();
        })),
    );
    atomic_add_time(&mut a, 2.1).unwrap();
    assert_eq!(count.load(Ordering::SeqCst), 1);
    assert!(close(atomic_get_anim_time(&a).unwrap(), 4.1, 1e-5));
    assert!(dmorph::atomic_get_anim_loop_callback(&a).is_some());
    atomic_add_time(&mut a, 2.0).unwrap();
    assert_eq!(count.load(Ordering::SeqCst), 2);
}

/// R-DM-1: overlapping targets (both move vertex 1) apply together: the moves add up.
#[test]
fn r_dm_1_overlapping_targets_add_up() {
    let mut g = base_geometry(3, 0);
    let base = g.morph_targets[0].vertices.clone();
    geometry_create_dmorph_targets(&mut g, 2).unwrap();
    for (i, d) in [V3d::new(0.0, 1.0, 0.0), V3d::new(0.0, 0.0, 2.0)]
        .iter()
        .enumerate()
    {
        let mut t = base.clone();
        t[1] += *d;
        if i == 1 {
            t[2] += *d;
        }
        let arr = TargetArrays {
            vertices: Some(&t),
            ..Default::default()
        };
        geometry_add_dmorph_target(&mut g, i, arr, gf::POSITIONS).unwrap();
    }
    let mut a = atomic();
    atomic_initialize(&mut a);
    atomic_get_dmorph_values(&mut a, &g).copy_from_slice(&[0.5, 0.5]);
    atomic_build(&a, &mut g).unwrap();
    let v = &g.morph_targets[0].vertices;
    assert_eq!(v[0], base[0]);
    assert_eq!(v[1], base[1] + V3d::new(0.0, 0.5, 1.0));
    assert_eq!(v[2], base[2] + V3d::new(0.0, 0.0, 1.0));
}

/// A .dma frame sequence that is one long cycle of tiny frames and an enormous time: AddTime
/// skips whole cycles and ends quickly with the value stepping would give.
#[test]
fn add_time_far_past_many_cycles_does_not_hang() {
    let mut anim = DMorphAnimation::create(1).unwrap();
    anim.create_frames(0, 2).unwrap();
    anim.frame_set(0, 0, 0.0, 1.0, 0.25, 1).unwrap();
    anim.frame_set(0, 1, 1.0, 0.0, 0.25, 0).unwrap();
    let anim = Arc::new(anim);
    let mut v = [0.0];
    let mut i = DMorphInterpolator::new(Arc::clone(&anim), &mut v);
    let start = std::time::Instant::now();
    assert!(i.add_time(1.0e7 + 0.125, &mut v).unwrap());
    assert!(start.elapsed().as_secs() < 2);
    // 1e7 + 0.125 in f32 is 10000000.0 (ulp 1) = 2e7 turns of 0.5 s: the end of frame 1
    // (a time equal to a frame's duration stays in that frame, R-DM-18), value 0.
    assert_eq!(i.frame(0), Some(1));
    assert_eq!(i.frame_time(0), Some(0.25));
    assert!(close(v[0], 0.0, 1e-6));
    let mut i = DMorphInterpolator::new(anim, &mut v);
    i.add_time(1000.125, &mut v).unwrap();
    assert_eq!(i.frame(0), Some(0));
    assert!(close(v[0], 0.5, 1e-3));
}

/// A long first frame leading into a cycle of tiny frames, and a time 60 times the first
/// frame: the cycle is skipped in turns once reached (no hang, no error).
#[test]
fn add_time_into_a_tiny_cycle_after_a_long_frame() {
    let mut anim = DMorphAnimation::create(1).unwrap();
    anim.create_frames(0, 3).unwrap();
    anim.frame_set(0, 0, 0.0, 1.0, 1000.0, 1).unwrap();
    anim.frame_set(0, 1, 0.0, 1.0, 0.001, 2).unwrap();
    anim.frame_set(0, 2, 1.0, 0.0, 0.001, 1).unwrap();
    let mut v = [0.0];
    let mut i = DMorphInterpolator::new(Arc::new(anim), &mut v);
    let looped = i.add_time(60000.0005, &mut v).unwrap();
    assert!(looped);
    assert!(matches!(i.frame(0), Some(1 | 2)));
    assert!((0.0..=1.0).contains(&v[0]));
}

/// R-DM-13 with R-DM-16: transforming the base (RpGeometryTransform) and the deltas
/// (TransformDMorphTargets) by the same matrix, then morphing, equals morphing then
/// transforming — the deltas are object-space vectors.
#[test]
fn r_dm_13_transform_commutes_with_morphing() {
    let mut m = RwMatrix::rotation(V3d::new(0.0, 0.0, 1.0), 30.0).unwrap();
    m.scale(
        V3d::new(2.0, 1.0, 0.5),
        rw_core::matrix::CombineOp::Postconcat,
    );
    m.pos = V3d::new(1.0, -2.0, 3.0);
    let values = [0.75, -0.5, 1.0];

    let (mut a, _) = three_target_geometry();
    let mut at = atomic();
    atomic_initialize(&mut at);
    atomic_get_dmorph_values(&mut at, &a).copy_from_slice(&values);
    atomic_build(&at, &mut a).unwrap();
    let morphed_then_moved: Vec<V3d> = a.morph_targets[0]
        .vertices
        .iter()
        .map(|&v| m.transform_point(v))
        .collect();

    let (mut b, _) = three_target_geometry();
    m.transform_points_in_place(&mut b.morph_targets[0].vertices);
    geometry_transform_dmorph_targets(&mut b, &m).unwrap();
    atomic_build(&at, &mut b).unwrap();
    for (x, y) in b.morph_targets[0].vertices.iter().zip(&morphed_then_moved) {
        assert!(vclose(*x, *y, 1e-4));
    }
}

/// §5.3's procedural curved surface: a 12×12 grid over x, z ∈ [−20, 20] as 242 triangles of
/// non-shared vertices (726), target A `y = 75·(rcol/11)²`, target B `y = 75·(rrow/11)²`,
/// `rcol = col − 5.5`; with values [1, 0.5] every vertex is at `yA + 0.5·yB`.
#[test]
fn example_curved_surface() {
    let mut corners = Vec::new();
    for row in 0..11 {
        for col in 0..11 {
            for (r, c) in [(0, 0), (1, 0), (0, 1), (1, 0), (1, 1), (0, 1)] {
                corners.push((row + r, col + c));
            }
        }
    }
    let nv = corners.len();
    assert_eq!(nv, 726);
    let at = |row: usize, col: usize, y: f32| {
        V3d::new(
            -20.0 + 40.0 * col as f32 / 11.0,
            y,
            -20.0 + 40.0 * row as f32 / 11.0,
        )
    };
    let ya = |col: usize| 75.0 * ((col as f32 - 5.5) / 11.0).powi(2);
    let mut g = Geometry::new(
        nv,
        242,
        gf::POSITIONS | gf::LIGHT | gf::NORMALS | gf::PRELIT,
    )
    .unwrap();
    for (k, &(row, col)) in corners.iter().enumerate() {
        g.morph_targets[0].vertices[k] = at(row, col, 0.0);
        g.morph_targets[0].normals[k] = V3d::Y;
    }
    let base = g.morph_targets[0].vertices.clone();
    let normals = g.morph_targets[0].normals.clone();
    let ta: Vec<V3d> = corners.iter().map(|&(r, c)| at(r, c, ya(c))).collect();
    let tb: Vec<V3d> = corners.iter().map(|&(r, c)| at(r, c, ya(r))).collect();
    geometry_create_dmorph_targets(&mut g, 2).unwrap();
    for (i, t) in [&ta, &tb].into_iter().enumerate() {
        geometry_add_dmorph_target(
            &mut g,
            i,
            TargetArrays {
                vertices: Some(t),
                normals: Some(&normals),
                ..Default::default()
            },
            gf::POSITIONS | gf::NORMALS,
        )
        .unwrap();
        assert_eq!(geometry_get_dmorph_target(&g, i).unwrap().num_data(), nv);
    }
    let mut a = atomic();
    atomic_initialize(&mut a);
    atomic_get_dmorph_values(&mut a, &g).copy_from_slice(&[1.0, 0.5]);
    atomic_build(&a, &mut g).unwrap();
    for (k, &(row, col)) in corners.iter().enumerate() {
        let want = at(row, col, ya(col) + 0.5 * ya(row));
        assert!(
            vclose(g.morph_targets[0].vertices[k], want, 1e-4),
            "vertex {k}"
        );
        assert!(vclose(
            g.morph_targets[0].vertices[k] - base[k],
            V3d::new(0.0, want.y, 0.0),
            1e-4
        ));
    }
}

/// R-DM-25: a clump written after morphing saves the morphed base (the contributions are
/// baked in, and `has_applied_values` tells); atomic values are not saved.
#[test]
fn r_dm_25_what_is_saved() {
    let Some(bytes) = corpus_file(&FACE_DFF) else {
        return;
    };
    let e = engine();
    let (mut f, ai, gi) = read_face(&bytes, &e);
    let clump = f.clump_mut().unwrap();
    let g = clump.geometries()[gi].clone();
    assert!(!geometry_dmorph(&g).unwrap().has_applied_values());
    assert!(!dmorph::geometry_has_morph_conflict(&g));
    atomic_get_dmorph_values(&mut clump.atomics[ai], &g)[1] = 1.0;
    dmorph::clump_atomic_build(clump, ai).unwrap();
    assert!(geometry_dmorph(&clump.geometries()[gi])
        .unwrap()
        .has_applied_values());
    let morphed = clump.geometries()[gi].morph_targets[0].vertices.clone();
    let written = f.to_bytes(&e).unwrap();
    assert_ne!(written, bytes);
    assert_eq!(written.len(), bytes.len());
    let mut back = RwFile::read(&written, &e).unwrap().file;
    let c2 = back.clump_mut().unwrap();
    assert_eq!(c2.geometries()[gi].morph_targets[0].vertices, morphed);
    let g2 = c2.geometries()[gi].clone();
    assert_eq!(
        atomic_get_dmorph_values(&mut c2.atomics[ai], &g2),
        &[0.0, 0.0]
    );
    assert!(!geometry_dmorph(&g2).unwrap().has_applied_values());
}

// ---------------------------------------------------------------------------------------
// Exporter helpers

#[test]
fn dense_deltas_expand_rle() {
    let (g, deltas) = three_target_geometry();
    let dense = dense_deltas(&g).unwrap();
    assert_eq!(dense.len(), 3);
    for (d, want) in dense.iter().zip(&deltas) {
        let p = d.positions.as_ref().unwrap();
        assert_eq!(p.len(), 6);
        for (a, b) in p.iter().zip(want) {
            assert!(vclose(*a, *b, 1e-6));
        }
        assert!(d.normals.is_none());
    }
    assert!(dense_deltas(&base_geometry(3, 0)).unwrap().is_empty());
}

#[test]
fn dense_deltas_of_face_dff() {
    let Some(bytes) = corpus_file(&FACE_DFF) else {
        return;
    };
    let e = engine();
    let read = RwFile::read(&bytes, &e).unwrap();
    let g = read
        .file
        .clump()
        .unwrap()
        .geometries()
        .iter()
        .find(|g| geometry_get_num_dmorph_targets(g) > 0)
        .unwrap()
        .clone();
    let dense = dense_deltas(&g).unwrap();
    assert_eq!(dense.len(), 2);
    assert_eq!(dense[0].name.as_deref(), Some("rage01"));
    assert_eq!(dense[1].name.as_deref(), Some("smile01"));
    let t = geometry_get_dmorph_target(&g, 1).unwrap();
    // Every vertex is a delta vertex in face.dff: dense = stored.
    assert_eq!(dense[1].positions.as_deref().unwrap(), t.vertex_deltas());
    assert_eq!(dense[1].normals.as_deref().unwrap(), t.normal_deltas());
}

#[test]
fn sample_weights_follow_at23() {
    let anim = Arc::new(face_table_anim());
    let w = sample_weights(&anim, 2, &[0.0, 0.3, 1.2, 2.1, 4.05]).unwrap();
    let want = [
        [0.0, 0.0],
        [0.473684, 0.0],
        [0.0, 0.454546],
        [0.157895, 0.0],
        [0.0789474, 0.0],
    ];
    for (row, w) in w.iter().zip(want) {
        assert!(
            close(row[0], w[0], 1e-5) && close(row[1], w[1], 1e-5),
            "{row:?}"
        );
    }
    // A third geometry target without a sequence samples as 0.
    assert_eq!(sample_weights(&anim, 3, &[0.3]).unwrap()[0][2], 0.0);
    assert!(sample_weights(&anim, 2, &[-1.0]).is_err());
    assert!(sample_weights(&anim, 2, &[f32::NAN]).is_err());
}

/// face.dma's sequences last 2.0 s per cycle (§4.8); the boundaries of one cycle are
/// 0, 19/30, 31/30, 42/30, 2.0 for both targets.
#[test]
fn boundary_times_and_sequence_duration() {
    let anim = face_table_anim();
    for t in 0..2 {
        assert!(close(
            dmorph::sequence_duration(&anim, t).unwrap(),
            2.0,
            1e-6
        ));
    }
    let times = dmorph::boundary_times(&anim, 2.0).unwrap();
    let want = [0.0, 19.0 / 30.0, 31.0 / 30.0, 42.0 / 30.0, 2.0];
    assert_eq!(times.len(), want.len(), "{times:?}");
    for (a, b) in times.iter().zip(want) {
        assert!(close(*a, b, 1e-5), "{times:?}");
    }
    // Sampled there, the weights are the frames' start/end values.
    let w = sample_weights(&Arc::new(anim.clone()), 2, &times).unwrap();
    let want_w = [[0.0, 0.0], [1.0, 0.0], [0.0, 0.0], [0.0, 1.0], [0.0, 0.0]];
    for (row, want) in w.iter().zip(want_w) {
        assert!(
            close(row[0], want[0], 1e-5) && close(row[1], want[1], 1e-5),
            "{w:?}"
        );
    }
    // Two cycles: 9 distinct times.
    assert_eq!(dmorph::boundary_times(&anim, 4.0).unwrap().len(), 9);
    // A sequence ending in NULLFRAME stops; absent sequences have no duration.
    let mut a = DMorphAnimation::create(2).unwrap();
    a.create_frames(0, 1).unwrap();
    a.frame_set(0, 0, 0.0, 1.0, 1.5, NULL_FRAME).unwrap();
    assert_eq!(dmorph::sequence_duration(&a, 0), Some(1.5));
    assert_eq!(dmorph::sequence_duration(&a, 1), None);
    assert_eq!(
        dmorph::boundary_times(&a, 10.0).unwrap(),
        vec![0.0, 1.5, 10.0]
    );
    assert!(dmorph::boundary_times(&a, f32::NAN).is_err());
    // Tiny frames over a long time: refused rather than huge.
    let mut tiny = DMorphAnimation::create(1).unwrap();
    tiny.create_frames(0, 1).unwrap();
    tiny.frame_set(0, 0, 0.0, 1.0, 1e-6, 0).unwrap();
    assert!(dmorph::boundary_times(&tiny, 1e6).is_err());
}

// ---------------------------------------------------------------------------------------
// Hostile input

fn codec_read(bytes: &[u8], nv: usize) -> rw_core::Result<()> {
    let g = Geometry::new(nv, 0, gf::POSITIONS).unwrap();
    let e = engine();
    let mut ctx = ReadCtx::new(&e);
    let mut r = Reader::new(bytes, 0);
    DMorphGeometryCodec.read(&mut r, &g, &mut ctx).map(|_| ())
}

fn one_target(code: &[u8], num_data: u32, flags: u32, data: &[u8]) -> Vec<u8> {
    let mut v = Vec::new();
    v.extend(1u32.to_le_bytes());
    v.extend(0i32.to_le_bytes());
    v.extend(flags.to_le_bytes());
    v.extend(super_lock(flags).to_le_bytes());
    v.extend((code.len() as u32).to_le_bytes());
    v.extend(num_data.to_le_bytes());
    v.extend(code);
    v.extend(data);
    v.extend([0u8; 16]);
    v
}

fn super_lock(flags: u32) -> u32 {
    dmorph::lock_flags_for(flags)
}

#[test]
fn hostile_rle_past_vertex_count() {
    // 4 vertices, code covers 5.
    let data = [0u8; 12 * 5];
    let b = one_target(&[0x85], 5, gf::POSITIONS, &data);
    assert!(codec_read(&b, 4).is_err());
    // Delta count disagrees with numData.
    let b = one_target(&[0x82, 0x02], 3, gf::POSITIONS, &data[..36]);
    assert!(codec_read(&b, 4).is_err());
    // Valid: 2 delta + 2 skip, and zero-length packets are no-ops.
    let b = one_target(&[0x80, 0x82, 0x00, 0x02], 2, gf::POSITIONS, &data[..24]);
    codec_read(&b, 4).unwrap();
}

#[test]
fn hostile_counts_past_chunk() {
    // A huge target count with nothing behind it.
    let mut b = u32::MAX.to_le_bytes().to_vec();
    b.extend([0u8; 40]);
    assert!(codec_read(&b, 4).is_err());
    // A huge name length.
    let mut b = 1u32.to_le_bytes().to_vec();
    b.extend(i32::MAX.to_le_bytes());
    b.extend([0u8; 40]);
    assert!(codec_read(&b, 4).is_err());
    // A negative name length.
    let mut b = 1u32.to_le_bytes().to_vec();
    b.extend((-1i32).to_le_bytes());
    b.extend([0u8; 40]);
    assert!(codec_read(&b, 4).is_err());
    // numData past the chunk.
    let b = one_target(&[0xFF, 0xFF], 254, gf::POSITIONS | gf::NORMALS, &[]);
    assert!(codec_read(&b, 254).is_err());
    // No targets: accepted (§8 item 42).
    codec_read(&0u32.to_le_bytes(), 4).unwrap();
}

#[test]
fn hostile_chunk_stays_raw_in_a_file() {
    // A face.dff whose 0x122 count is corrupted reads with the chunk raw and writes back.
    let Some(mut bytes) = corpus_file(&FACE_DFF) else {
        return;
    };
    let mut header = 0x122u32.to_le_bytes().to_vec();
    header.extend(91707u32.to_le_bytes());
    let at = bytes
        .windows(8)
        .position(|w| w == &header[..])
        .expect("the 0x122 header of face.dff (size 91707)");
    // Payload starts 12 bytes after the header's type word.
    bytes[at + 12..at + 16].copy_from_slice(&3u32.to_le_bytes());
    let e = engine();
    let read = RwFile::read(&bytes, &e).unwrap();
    let clump = read.file.clump().unwrap();
    assert!(clump
        .geometries()
        .iter()
        .any(|g| g.extension.raw(DMORPH_PLUGIN_ID).is_some()));
    assert!(clump
        .geometries()
        .iter()
        .all(|g| geometry_dmorph(g).is_none()));
    assert!(!read.diagnostics.is_empty());
    assert_eq!(read.file.to_bytes(&e).unwrap(), bytes);
}

fn dma(frames: &[(f32, f32, f32, f32, u32)], total: u32, version: u32) -> Vec<u8> {
    let mut s = Vec::new();
    s.extend(version.to_le_bytes());
    s.extend(0u32.to_le_bytes());
    s.extend(1u32.to_le_bytes());
    s.extend(total.to_le_bytes());
    s.extend((frames.len() as u32).to_le_bytes());
    for &(a, b, c, d, n) in frames {
        for x in [a, b, c, d] {
            s.extend(x.to_le_bytes());
        }
        s.extend(n.to_le_bytes());
    }
    let mut out = Vec::new();
    out.extend(0x1Eu32.to_le_bytes());
    out.extend(((s.len() + 12) as u32).to_le_bytes());
    out.extend(0x1C02_FFFFu32.to_le_bytes());
    out.extend(1u32.to_le_bytes());
    out.extend((s.len() as u32).to_le_bytes());
    out.extend(0x1C02_FFFFu32.to_le_bytes());
    out.extend(s);
    out
}

#[test]
fn hostile_dma() {
    let ok = dma(&[(0.0, 1.0, 1.0, 1.0, 0)], 1, 0x100);
    DMorphAnimation::from_bytes(&ok).unwrap();
    // Zero, negative, NaN and infinite durations.
    for d in [0.0, -1.0, f32::NAN, f32::INFINITY] {
        let b = dma(&[(0.0, 1.0, d, 1.0, 0)], 1, 0x100);
        assert!(DMorphAnimation::from_bytes(&b).is_err(), "duration {d}");
    }
    // next past the sequence.
    assert!(DMorphAnimation::from_bytes(&dma(&[(0.0, 1.0, 1.0, 1.0, 1)], 1, 0x100)).is_err());
    // Version above 0x100; totalNumFrames disagreeing.
    assert!(DMorphAnimation::from_bytes(&dma(&[(0.0, 1.0, 1.0, 1.0, 0)], 1, 0x101)).is_err());
    assert!(DMorphAnimation::from_bytes(&dma(&[(0.0, 1.0, 1.0, 1.0, 0)], 2, 0x100)).is_err());
    // A recip that disagrees is trusted but reported.
    let b = dma(&[(0.0, 1.0, 1.0, 0.5, NULL_FRAME)], 1, 0x100);
    let a = DMorphAnimation::from_bytes(&b).unwrap();
    assert_eq!(a.recip_mismatches(), vec![(0, 0)]);
    assert_eq!(a.to_bytes().unwrap(), b);
    // Every truncation is an error, never a panic.
    for n in 0..ok.len() {
        assert!(DMorphAnimation::from_bytes(&ok[..n]).is_err(), "{n} bytes");
    }
    // Huge counts.
    let mut b = ok.clone();
    b[32..36].copy_from_slice(&u32::MAX.to_le_bytes());
    assert!(DMorphAnimation::from_bytes(&b).is_err());
    // API misuse.
    assert!(DMorphAnimation::create(0).is_err());
    let mut a = DMorphAnimation::create(1).unwrap();
    assert!(a.create_frames(0, 0).is_err());
    a.create_frames(0, 1).unwrap();
    assert!(a.create_frames(0, 1).is_err());
    assert!(a.frame_set(0, 0, 0.0, 1.0, 0.0, NULL_FRAME).is_err());
    assert!(a.frame_set(0, 0, 0.0, 1.0, 1.0, 1).is_err());
    assert!(a.frame_set_duration(0, 0, f32::NAN).is_err());
    a.frame_set_duration(0, 0, 4.0).unwrap();
    assert_eq!(a.frame(0, 0).unwrap().recip_duration, 0.25);
    a.destroy_frames(0).unwrap();
    assert_eq!(a.num_frames(0), 0);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Arbitrary bytes never panic the 0x122 codec or the .dma reader.
    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..512), nv in 0usize..300) {
        let _ = codec_read(&bytes, nv);
        let _ = DMorphAnimation::from_bytes(&bytes);
        let mut d = dma(&[(0.0, 1.0, 1.0, 1.0, 0)], 1, 0x100);
        d.extend(&bytes);
        let _ = DMorphAnimation::from_bytes(&d);
    }

    /// Random frame graphs (any next links, tiny to long durations) and random times: AddTime
    /// always returns, never errs, and keeps values between the frames' start and end values.
    #[test]
    fn random_animations_always_advance(
        frames in proptest::collection::vec((0.0f32..1.0, 0.0f32..1.0, 1e-4f32..10.0, 0u32..6), 1..6),
        times in proptest::collection::vec(0.0f32..1.0e6, 1..8),
    ) {
        let n = frames.len();
        let mut a = DMorphAnimation::create(1).unwrap();
        a.create_frames(0, n).unwrap();
        for (i, &(s, e, d, next)) in frames.iter().enumerate() {
            let next = if next as usize >= n { NULL_FRAME } else { next };
            a.frame_set(0, i, s, e, d, next).unwrap();
        }
        let mut v = [0.0f32];
        let mut interp = DMorphInterpolator::new(Arc::new(a), &mut v);
        for t in times {
            interp.add_time(t, &mut v).unwrap();
            prop_assert!(v[0].is_finite() && (-1e-3..=1.001).contains(&v[0]), "{}", v[0]);
        }
    }

    /// Whatever a generated target looks like, the application equals base + value·Δ at the
    /// delta vertices and leaves the others.
    #[test]
    fn application_matches_dense_deltas(
        moves in proptest::collection::vec((0usize..400, -5.0f32..5.0), 0..50),
        value in -2.0f32..2.0,
    ) {
        let nv = 400;
        let base: Vec<V3d> = (0..nv).map(|i| V3d::new(i as f32 * 0.05, 0.0, 0.0)).collect();
        let mut t = base.clone();
        for &(k, dy) in &moves {
            t[k].y += dy;
        }
        let arr = |v| TargetArrays { vertices: Some(v), ..Default::default() };
        let target = DMorphTarget::from_arrays(nv, arr(&base), arr(&t), gf::POSITIONS, Sphere::default()).unwrap();
        let dense = dmorph::DenseTarget::from_target(&target, nv).unwrap();
        let mut out = base.clone();
        let mut applied = [0.0];
        let touched = apply_delta_targets(
            std::slice::from_ref(&target),
            &mut applied,
            &[value],
            &mut DeltaBuffers { positions: &mut out, ..Default::default() },
        ).unwrap();
        prop_assert_eq!(touched, target.num_data());
        let dp = dense.positions.unwrap();
        for k in 0..nv {
            prop_assert!(vclose(out[k], base[k] + value * dp[k], 1e-5));
        }
    }
}
