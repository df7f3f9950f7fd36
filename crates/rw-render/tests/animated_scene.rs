//! The per-frame path (`AnimatedScene::advance`, what `rwkit view` runs each frame): advancing
//! a loaded scene frame by frame gives what loading it at the total time gives — UV-animated
//! materials of clumps and worlds (their RpMatFX UV matrices), skinned poses and morphs.

use rw_render::load::{load_animated, AnimatedScene, LoadOptions};

fn load(rel: &str, uva: Option<&str>, anim: Option<&str>, time: f32) -> Option<AnimatedScene> {
    let root = rw_corpus::root()?;
    let opts = LoadOptions {
        uva: uva.map(|u| rw_corpus::read(&root, u)),
        anim: anim.map(|a| rw_corpus::read(&root, a)),
        time,
        ..Default::default()
    };
    Some(load_animated(&rw_corpus::read(&root, rel), &opts).unwrap())
}

/// Every draw material's (base, dual) UV rows, in scene order.
fn uv_rows(s: &AnimatedScene) -> Vec<[[[f32; 3]; 2]; 2]> {
    let mut v = Vec::new();
    let world = s.scene.world.iter().flat_map(|w| w.materials.iter());
    for m in s
        .scene
        .atomics
        .iter()
        .flat_map(|a| a.materials.iter())
        .chain(world)
    {
        if let Some(fx) = &m.fx {
            v.push([fx.base_uv, fx.dual_uv]);
        }
    }
    v
}

fn assert_rows_close(a: &[[[[f32; 3]; 2]; 2]], b: &[[[[f32; 3]; 2]; 2]], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}");
    for (x, y) in a
        .iter()
        .flatten()
        .flatten()
        .flatten()
        .zip(b.iter().flatten().flatten().flatten())
    {
        assert!((x - y).abs() < 1e-4, "{what}: {x} vs {y}");
    }
}

fn steps_match_a_fresh_load(rel: &str, uva: &str) {
    let Some(mut s) = load(rel, Some(uva), None, 0.25) else {
        return;
    };
    let start = uv_rows(&s);
    assert!(!start.is_empty(), "{rel}: UV-animated MatFX materials");
    for _ in 0..6 {
        s.advance(0.125).unwrap();
    }
    let fresh = load(rel, Some(uva), None, 1.0).unwrap();
    assert_rows_close(&uv_rows(&s), &uv_rows(&fresh), rel);
    // And the matrices did move.
    assert!(
        start
            .iter()
            .flatten()
            .flatten()
            .flatten()
            .zip(uv_rows(&s).iter().flatten().flatten().flatten())
            .any(|(a, b)| (a - b).abs() > 1e-3),
        "{rel}: the UV matrices move between 0.25 s and 1 s"
    );
}

#[test]
fn uv_animated_clump_advances_like_a_fresh_load() {
    steps_match_a_fresh_load(
        "rwsdk37/examples/uvanim/models/tunnel.dff",
        "rwsdk37/examples/uvanim/models/tunnel.uva",
    );
}

#[test]
fn uv_animated_world_advances_like_a_fresh_load() {
    steps_match_a_fresh_load(
        "rwsdk37/examples/uvanim/models/lavawrld.bsp",
        "rwsdk37/examples/uvanim/models/lavawrld.uva",
    );
}

#[test]
fn skinned_clump_advances_like_a_fresh_load() {
    let (c, a) = (
        "rwsdk37/examples/hanim1/models/clump.dff",
        "rwsdk37/examples/hanim1/models/anim0.anm",
    );
    let Some(mut s) = load(c, None, Some(a), 0.1) else {
        return;
    };
    for _ in 0..9 {
        s.advance(0.1).unwrap();
    }
    let fresh = load(c, None, Some(a), 1.0).unwrap();
    let tol = 1e-4 * fresh.scene.bounding_sphere().radius;
    for (x, y) in s.scene.atomics.iter().zip(&fresh.scene.atomics) {
        for (p, q) in x.geometry.positions.iter().zip(&y.geometry.positions) {
            assert!((*p - *q).length() < tol, "{p} vs {q}");
        }
    }
}
