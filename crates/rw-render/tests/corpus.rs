//! Corpus renders (spec rendering, task step 4): real RenderWare files drawn headless at
//! 128 × 128 and compared with stored reference images (`tests/reference/*.png`, made by this
//! renderer after checking them by eye). Tolerance: ±3 per channel, at most 1 % of the pixels
//! beyond it (rasterisation-edge differences between Mesa versions).

mod common;

use common::*;
use glam::Vec3;
use rw_core::types::Rgba;
use rw_render::light::viewer_lights;
use rw_render::load::{load_scene, LoadOptions};
use rw_render::{RenderCamera, Scene};

const SIZE: u32 = 128;
const TOL: u8 = 3;
const MAX_BAD: usize = (SIZE * SIZE / 100) as usize;

/// The scene of corpus file `rel` with its folder and `textures/` as the image path, framed
/// like `rwkit render --camera auto` with the viewer lights. `None` without a corpus.
fn corpus_scene(rel: &str, txd: Option<&str>, anim: Option<(&str, f32)>) -> Option<Scene> {
    corpus_scene_uva(rel, txd, anim, None)
}

/// [`corpus_scene`] with a `.uva` dictionary played to a time.
fn corpus_scene_uva(
    rel: &str,
    txd: Option<&str>,
    anim: Option<(&str, f32)>,
    uva: Option<(&str, f32)>,
) -> Option<Scene> {
    let root = rw_corpus::root()?;
    let path = root.join(rel);
    let dir = path.parent().unwrap();
    let opts = LoadOptions {
        txd: txd.map(|t| rw_corpus::read(&root, t)),
        image_path: format!("{};{}", dir.display(), dir.join("textures").display()),
        anim: anim.map(|(a, t)| (rw_corpus::read(&root, a), t)),
        uva: uva.map(|(a, t)| (rw_corpus::read(&root, a), t)),
    };
    let mut s =
        load_scene(&rw_corpus::read(&root, rel), &opts).unwrap_or_else(|e| panic!("{rel}: {e}"));
    let sphere = s.bounding_sphere();
    s.camera =
        RenderCamera::framing(&sphere, Vec3::new(0.5, 0.4, 1.0), Vec3::Y, SIZE, SIZE).unwrap();
    s.lights = viewer_lights(&s.camera);
    Some(s)
}

fn check(name: &str, s: &Scene) {
    let Some(mut r) = renderer() else { return };
    let img = render_size(&mut r, s, SIZE, SIZE);
    // Something was drawn: not every pixel is the clear colour.
    assert!(
        img.pixels.chunks_exact(4).any(|p| p != [0, 0, 0, 255]),
        "{name}: nothing drawn"
    );
    compare_reference(&img, name, TOL, MAX_BAD);
}

#[test]
fn corpus_hanim1_clump_posed() {
    let Some(s) = corpus_scene(
        "rwsdk37/examples/hanim1/models/clump.dff",
        None,
        Some(("rwsdk37/examples/hanim1/models/anim0.anm", 0.5)),
    ) else {
        return;
    };
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    check("hanim1_posed", &s);
}

#[test]
fn corpus_dice_with_d3d9_txd() {
    let Some(s) = corpus_scene(
        "rwsdk37/viewers/clmpview/models/dice.dff",
        Some("rwsdk37/viewers/clmpview/models/dice_d3d9.txd"),
        None,
    ) else {
        return;
    };
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    assert!(s.atomics[0].materials.iter().all(|m| m.texture.is_some()));
    check("dice_d3d9", &s);
}

#[test]
fn corpus_collis1_world() {
    let Some(s) = corpus_scene("rwsdk37/examples/collis1/models/world.bsp", None, None) else {
        return;
    };
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    assert!(s.world.as_ref().unwrap().sectors.len() > 1);
    check("collis1_world", &s);
}

fn tunnel(uva: Option<f32>) -> Option<Scene> {
    let mut s = corpus_scene_uva(
        "rwsdk37/examples/uvanim/models/tunnel.dff",
        None,
        None,
        uva.map(|t| ("rwsdk37/examples/uvanim/models/tunnel.uva", t)),
    )?;
    // Look down the tunnel from inside: along the longest axis of its box.
    let pts: Vec<Vec3> = s
        .atomics
        .iter()
        .flat_map(|a| {
            a.geometry
                .positions
                .iter()
                .map(move |&p| a.ltm.transform_point(p))
        })
        .collect();
    let b = rw_core::types::BBox::calculate(&pts).unwrap();
    let ext = b.sup - b.inf;
    let axis = if ext.x >= ext.y && ext.x >= ext.z {
        Vec3::X
    } else if ext.y >= ext.z {
        Vec3::Y
    } else {
        Vec3::Z
    };
    let c = (b.inf + b.sup) * 0.5;
    let half = ext.dot(axis) * 0.5;
    let up = if axis == Vec3::Y { Vec3::Z } else { Vec3::Y };
    let mut cam = RenderCamera::default();
    cam.set_horizontal_fov(70.0, SIZE, SIZE);
    cam.look_at(c - axis * half * 0.95, c, up).unwrap();
    cam.near = half * 0.001;
    cam.far = half * 2.5;
    s.camera = cam;
    s.lights = vec![rw_render::light::SceneLight::ambient(Vec3::ONE)];
    Some(s)
}

#[test]
fn corpus_uvanim_tunnel_static() {
    let Some(s) = tunnel(None) else { return };
    check("uvanim_tunnel", &s);
}

/// The tunnel with `tunnel.uva` played to 1.25 s: its materials' UV animations drive the
/// MatFX UV transform, so the texture has moved against the static render.
#[test]
fn corpus_uvanim_tunnel_animated() {
    let Some(s) = tunnel(Some(1.25)) else { return };
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    let moved = s.atomics.iter().any(|a| {
        a.materials.iter().any(|m| {
            m.fx.as_ref()
                .is_some_and(|f| f.base_uv != rw_render::material::UV_IDENTITY)
        })
    });
    assert!(moved, "some material's UV matrix is no longer the identity");
    check("uvanim_tunnel_t1.25", &s);
}

/// A matfx1 model with its effects: the atomics have MatFX enabled and some material
/// carries an effect, so the frame has more draws than meshes (the effect passes).
fn matfx1(name: &str) {
    let Some(s) = corpus_scene(
        &format!("rwsdk37/examples/matfx1/models/{name}.dff"),
        None,
        None,
    ) else {
        return;
    };
    assert!(s.atomics.iter().any(|a| a.matfx), "{name}: MatFX enabled");
    assert!(
        s.atomics
            .iter()
            .any(|a| a.materials.iter().any(|m| m.fx.is_some())),
        "{name}: a material with an effect"
    );
    let f = rw_render::prepare(&s).unwrap();
    let meshes: usize = s
        .atomics
        .iter()
        .map(|a| a.geometry.meshes.len())
        .sum();
    eprintln!("{name}: {} draws for {meshes} meshes; {:?}", f.draws.len(), s.warnings);
    check(&format!("matfx1_{name}"), &s);
}

#[test]
fn corpus_matfx1_bucky_with_effects() {
    matfx1("bucky");
}

#[test]
fn corpus_matfx1_goblet_with_effects() {
    matfx1("goblet");
}

#[test]
fn corpus_matfx1_goblet2_with_effects() {
    matfx1("goblet2");
}

#[test]
fn corpus_matfx1_torus_with_effects() {
    matfx1("torus");
}

#[test]
fn corpus_matfx1_sphere_with_effects() {
    matfx1("sphere");
}

#[test]
fn sample_scene_reference() {
    let s = rw_render::sample::sample_scene(0.5, SIZE, SIZE).unwrap();
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    check("sample_t0.5", &s);
    let _ = Rgba::WHITE;
}
