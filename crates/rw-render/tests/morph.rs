//! Morphed and delta-morphed atomics (issue 5, "animated data"): the CPU interpolates morph
//! targets (RpMorph) and applies delta targets (RpDMorph), the renderer draws what it
//! computed. Expected vertices are worked out here from the files' raw morph targets and
//! delta arrays, not taken from the code under test.

mod common;

use std::sync::Arc;

use common::*;
use glam::Vec3;
use rw_anim::dmorph::{self, DMorphAnimation};
use rw_core::clump::Clump;
use rw_core::{Engine, Object, RwFile};
use rw_render::light::viewer_lights;
use rw_render::load::{load_scene, LoadOptions};
use rw_render::skin::{AnimatedClump, Deform};
use rw_render::{RenderCamera, Scene, TextureSource};

const HAND: &str = "rwsdk37/examples/morph/models/hand.dff";
const GLOBE: &str = "rwsdk37/examples/morph/models/world.dff";
const FACE: &str = "rwsdk37/examples/dmorph/models/face.dff";
const FACE_DMA: &str = "rwsdk37/examples/dmorph/models/face.dma";

/// A corpus clump read with the morph and dmorph plugins (`None` without a corpus).
fn clump(rel: &str) -> Option<Clump> {
    let root = rw_corpus::root()?;
    let mut e = Engine::init();
    rw_anim::morph::attach(&mut e).unwrap();
    dmorph::attach(&mut e).unwrap();
    e.open().unwrap();
    e.start().unwrap();
    let r = RwFile::read(&rw_corpus::read(&root, rel), &e).unwrap();
    r.file.objects.into_iter().find_map(|o| match o {
        Object::Clump(c) => Some(*c),
        _ => None,
    })
}

fn load(rel: &str, dma: Option<&str>, time: f32) -> Option<Scene> {
    let root = rw_corpus::root()?;
    let opts = LoadOptions {
        dma: dma.map(|d| rw_corpus::read(&root, d)),
        morph_example: true,
        time,
        ..Default::default()
    };
    Some(load_scene(&rw_corpus::read(&root, rel), &opts).unwrap())
}

fn assert_close(got: &[Vec3], want: &[Vec3], tol: f32, what: &str) {
    assert_eq!(got.len(), want.len(), "{what}: vertex count");
    for (k, (g, w)) in got.iter().zip(want).enumerate() {
        assert!((*g - *w).length() <= tol, "{what}: vertex {k}: {g} vs {w}");
    }
}

/// `a + f·(b − a)` per vertex.
fn lerp(a: &[Vec3], b: &[Vec3], f: f32) -> Vec<Vec3> {
    a.iter().zip(b).map(|(a, b)| *a + f * (*b - *a)).collect()
}

/// The scene atomic of clump atomic `i` (`RpClumpRender` walks atomics in reverse).
fn drawn(s: &Scene, c: &Clump, i: usize) -> Vec<Vec3> {
    s.atomics[c.atomics.len() - 1 - i]
        .geometry
        .positions
        .clone()
}

#[test]
fn morphed_hand_is_drawn_between_its_targets() {
    let Some(c) = clump(HAND) else { return };
    let g = c.atomic_geometry(0).unwrap();
    assert_eq!(c.atomics.len(), 1);
    // AT-16: 13 targets, interpolator i goes i → i+1 over 1/6 s.
    assert_eq!(g.morph_targets.len(), 13);
    let t = |i: usize| &g.morph_targets[i].vertices;
    let tol = 1e-4 * g.morph_targets[0].bounding_sphere.radius;
    // AT-18: at 0.25 s interpolator 1 (1 → 2) is half-way.
    let s = load(HAND, None, 0.25).unwrap();
    assert_close(&drawn(&s, &c, 0), &lerp(t(1), t(2), 0.5), tol, "0.25 s");
    // At 0.6 s = 3.6 × 1/6 s interpolator 3 (3 → 4) is at 0.6.
    let s = load(HAND, None, 0.6).unwrap();
    assert_close(&drawn(&s, &c, 0), &lerp(t(3), t(4), 0.6), tol, "0.6 s");
    // At 0 it is target 0 exactly.
    let s = load(HAND, None, 0.0).unwrap();
    assert_close(&drawn(&s, &c, 0), t(0), 0.0, "0 s");
}

#[test]
fn globe_plays_the_morph_example_interpolators_or_stays_rigid() {
    let Some(root) = rw_corpus::root() else {
        return;
    };
    let Some(c) = clump(GLOBE) else { return };
    let g = c.atomic_geometry(0).unwrap();
    let t = |i: usize| &g.morph_targets[i].vertices;
    let tol = 1e-4 * g.morph_targets[0].bounding_sphere.radius;
    // AT-19: with the example's interpolators, 0.75 s is interpolator 1 (1 → 0) at 0.25.
    let s = load(GLOBE, None, 0.75).unwrap();
    assert_close(&drawn(&s, &c, 0), &lerp(t(1), t(0), 0.25), tol, "0.75 s");
    // Without them the globe has no interpolators and is drawn as target 0 at any time.
    let opts = LoadOptions {
        time: 0.75,
        ..Default::default()
    };
    let s = load_scene(&rw_corpus::read(&root, GLOBE), &opts).unwrap();
    assert_close(&drawn(&s, &c, 0), t(0), 0.0, "no interpolators");
    let ac = AnimatedClump::new(c).unwrap();
    assert_eq!(ac.deform(0), Some(Deform::Rigid));
    assert_eq!(ac.deform(1), None);
    let ac = AnimatedClump::new(clump(HAND).unwrap()).unwrap();
    assert_eq!(ac.deform(0), Some(Deform::Morph));
}

/// The face atomics' expected positions at `time`: base + Σ vᵢ·Δᵢ with the values the DMorph
/// animation gives (`RpDMorphAtomicAddTime`, checked against the spec's golden values in
/// rw-anim's tests) and the delta targets expanded from the file's RLE spans; the base for
/// atomics without delta targets.
fn face_expected(c: &Clump, time: f32) -> Option<Vec<Vec<Vec3>>> {
    let root = rw_corpus::root()?;
    let anim = Arc::new(DMorphAnimation::from_bytes(&rw_corpus::read(&root, FACE_DMA)).unwrap());
    let mut out = Vec::new();
    for i in 0..c.atomics.len() {
        let g = c.atomic_geometry(i).unwrap().clone();
        let mut p = g.morph_targets[0].vertices.clone();
        if dmorph::geometry_get_num_dmorph_targets(&g) > 0 {
            let mut a = c.atomics[i].clone();
            dmorph::atomic_set_animation(&mut a, &g, Some(Arc::clone(&anim))).unwrap();
            dmorph::atomic_add_time(&mut a, time).unwrap();
            let values = dmorph::atomic_get_dmorph_values(&mut a, &g).to_vec();
            assert!(
                values.iter().any(|v| *v != 0.0),
                "atomic {i} moves at {time}"
            );
            for (v, t) in values.iter().zip(dmorph::dense_deltas(&g).unwrap()) {
                if let Some(d) = t.positions {
                    for (p, d) in p.iter_mut().zip(d) {
                        *p += *v * d;
                    }
                }
            }
        }
        out.push(p);
    }
    Some(out)
}

#[test]
fn delta_morphed_face_is_drawn_with_the_animation_values() {
    let Some(c) = clump(FACE) else { return };
    let morphing = (0..c.atomics.len())
        .filter(|&i| dmorph::geometry_get_num_dmorph_targets(c.atomic_geometry(i).unwrap()) > 0)
        .count();
    assert!(morphing >= 1, "face.dff has delta-morph atomics");
    for t in [0.5f32, 1.0, 2.5] {
        let s = load(FACE, Some(FACE_DMA), t).unwrap();
        let want = face_expected(&c, t).unwrap();
        for (i, w) in want.iter().enumerate() {
            let g = c.atomic_geometry(i).unwrap();
            let tol = 1e-4 * g.morph_targets[0].bounding_sphere.radius;
            assert_close(&drawn(&s, &c, i), w, tol, &format!("atomic {i} at {t} s"));
        }
    }
    // Without an animation the face is its base.
    let s = load(FACE, None, 1.0).unwrap();
    for i in 0..c.atomics.len() {
        let base = &c.atomic_geometry(i).unwrap().morph_targets[0].vertices;
        assert_close(&drawn(&s, &c, i), base, 0.0, "no animation");
    }
}

/// The per-frame path ([`AnimatedClump::refresh_scene`]) gives what a fresh load gives.
fn refresh_matches_fresh(rel: &str, dma: Option<&str>, example: bool) {
    let Some(root) = rw_corpus::root() else {
        return;
    };
    let mut c = clump(rel).unwrap();
    if example {
        for g in c.geometries_mut() {
            rw_anim::morph::geometry_create_example_interpolators(g).unwrap();
        }
    }
    let mut ac = AnimatedClump::new(c).unwrap();
    if let Some(d) = dma {
        let a = DMorphAnimation::from_bytes(&rw_corpus::read(&root, d)).unwrap();
        ac.set_dmorph_animation(Arc::new(a)).unwrap();
    }
    ac.set_time(0.2).unwrap();
    ac.update().unwrap();
    let mut s = Scene::new(RenderCamera::default());
    ac.add_to_scene(&mut s, &mut TextureSource::default(), true);
    for _ in 0..5 {
        ac.add_time(0.3).unwrap();
        ac.update().unwrap();
        ac.refresh_scene(&mut s, 0).unwrap();
    }
    let fresh = load(rel, dma, 1.7).unwrap();
    let tol = 1e-4 * fresh.bounding_sphere().radius;
    assert_eq!(s.atomics.len(), fresh.atomics.len());
    for (a, b) in s.atomics.iter().zip(&fresh.atomics) {
        let (a, b) = (&a.geometry, &b.geometry);
        assert_close(&a.positions, &b.positions, tol, rel);
        if let (Some(n), Some(m)) = (&a.normals, &b.normals) {
            assert_close(n, m, 1e-3, rel);
        }
        assert_eq!(a.prelit, b.prelit, "{rel}: prelight");
    }
}

#[test]
fn refreshing_a_morph_matches_a_fresh_load() {
    refresh_matches_fresh(HAND, None, true);
}

#[test]
fn refreshing_a_dmorph_matches_a_fresh_load() {
    refresh_matches_fresh(FACE, Some(FACE_DMA), false);
}

#[test]
fn morph_errors_are_reported() {
    let Some(root) = rw_corpus::root() else {
        return;
    };
    // A DMorph animation on a clump without delta targets.
    let opts = LoadOptions {
        dma: Some(rw_corpus::read(&root, FACE_DMA)),
        ..Default::default()
    };
    let e = load_scene(&rw_corpus::read(&root, HAND), &opts).unwrap_err();
    assert!(e.to_string().contains("DMorph"), "{e}");
    // Truncated .dma bytes.
    let mut bad = rw_corpus::read(&root, FACE_DMA);
    bad.truncate(bad.len() / 2);
    let opts = LoadOptions {
        dma: Some(bad),
        ..Default::default()
    };
    assert!(load_scene(&rw_corpus::read(&root, FACE), &opts).is_err());
    // Morphs play forward only.
    let opts = LoadOptions {
        morph_example: true,
        time: -1.0,
        ..Default::default()
    };
    let e = load_scene(&rw_corpus::read(&root, HAND), &opts).unwrap_err();
    assert!(e.to_string().contains("-1"), "{e}");
}

fn framed(mut s: Scene) -> Scene {
    let sphere = s.bounding_sphere();
    s.camera = RenderCamera::framing(&sphere, Vec3::new(0.5, 0.4, 1.0), Vec3::Y, 128, 128).unwrap();
    s.lights = viewer_lights(&s.camera);
    s
}

#[test]
fn morphs_change_the_drawn_image() {
    let Some(mut r) = renderer() else { return };
    let Some(h0) = load(HAND, None, 0.0) else {
        return;
    };
    // The same camera for both times: the t = 0 framing.
    let h0 = framed(h0);
    let mut h1 = load(HAND, None, 0.5).unwrap();
    h1.camera = h0.camera;
    h1.lights = h0.lights.clone();
    let (a, b) = (
        render_size(&mut r, &h0, 128, 128),
        render_size(&mut r, &h1, 128, 128),
    );
    let differ = a
        .pixels
        .chunks(4)
        .zip(b.pixels.chunks(4))
        .filter(|(p, q)| p != q)
        .count();
    assert!(
        differ > 100,
        "hand at 0 s and 0.5 s: {differ} pixels differ"
    );
    compare_reference(&b, "morph_hand_t0.5", 3, 128 * 128 / 100);
    let f = framed(load(FACE, Some(FACE_DMA), 1.0).unwrap());
    let img = render_size(&mut r, &f, 128, 128);
    compare_reference(&img, "dmorph_face_t1", 3, 128 * 128 / 100);
}
