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
    corpus_scene_edit(rel, txd, anim, None, None)
}

fn corpus_scene_uva(
    rel: &str,
    txd: Option<&str>,
    anim: Option<(&str, f32)>,
    uva: Option<(&str, f32)>,
) -> Option<Scene> {
    corpus_scene_edit(rel, txd, anim, uva, None)
}

/// [`corpus_scene`] with a `.uva` dictionary played to a time, and the file edited by `edit`
/// (read with the loader's engine, edited, written back) before it is loaded.
fn corpus_scene_edit(
    rel: &str,
    txd: Option<&str>,
    anim: Option<(&str, f32)>,
    uva: Option<(&str, f32)>,
    edit: Option<&dyn Fn(&mut rw_core::RwFile)>,
) -> Option<Scene> {
    let root = rw_corpus::root()?;
    let path = root.join(rel);
    let dir = path.parent().unwrap();
    let opts = LoadOptions {
        txd: txd.map(|t| rw_corpus::read(&root, t)),
        image_path: format!("{};{}", dir.display(), dir.join("textures").display()),
        anim: anim.map(|(a, _)| rw_corpus::read(&root, a)),
        uva: uva.map(|(a, _)| rw_corpus::read(&root, a)),
        time: anim.or(uva).map_or(0.0, |(_, t)| t),
        ..Default::default()
    };
    let mut bytes = rw_corpus::read(&root, rel);
    if let Some(edit) = edit {
        let e = rw_render::load::engine().unwrap();
        let mut f = rw_core::RwFile::read(&bytes, &e).unwrap().file;
        edit(&mut f);
        bytes = f.to_bytes(&e).unwrap();
    }
    let mut s = load_scene(&bytes, &opts).unwrap_or_else(|e| panic!("{rel}: {e}"));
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

/// A matfx1 model with an effect, as the matfx1 example sets it up at run time (the files
/// carry no MatFX data): `RpMatFXMaterialSetEffects` + the effect's set-up on every material
/// (textures from the example's `textures/` folder), `RpMatFXAtomicEnableEffects` on every
/// atomic; streamed back and loaded, so the loader's MatFX path (and, for bump maps, the
/// bumped-texture construction) runs. The frame then has more draws than meshes.
fn matfx1(name: &str, setup: &dyn Fn(&mut rw_core::material::Material)) {
    use rw_fx::matfx;
    let edit = |f: &mut rw_core::RwFile| {
        let c = f.clump_mut().unwrap();
        for g in c.geometries_mut() {
            for m in g.materials.materials.iter_mut() {
                setup(m);
            }
        }
        for a in &mut c.atomics {
            matfx::atomic_enable_effects(a);
        }
    };
    let Some(s) = corpus_scene_edit(
        &format!("rwsdk37/examples/matfx1/models/{name}.dff"),
        None,
        None,
        None,
        Some(&edit),
    ) else {
        return;
    };
    // (goblet2's own base texture `envorgnl` is not in the example's folder.)
    assert!(
        !s.warnings.iter().any(|w| w.contains("MatFX")),
        "{name}: {:?}",
        s.warnings
    );
    assert!(s.atomics.iter().all(|a| a.matfx), "{name}: MatFX enabled");
    assert!(
        s.atomics
            .iter()
            .all(|a| a.materials.iter().all(|m| m.fx.is_some())),
        "{name}: every material has its effect"
    );
    let f = rw_render::prepare(&s).unwrap();
    let meshes: usize = s.atomics.iter().map(|a| a.geometry.meshes.len()).sum();
    assert!(
        f.draws.len() > meshes,
        "{name}: {} draws, {meshes} meshes",
        f.draws.len()
    );
    if name == "bucky" {
        // The bumped textures were built by the loader and named GenBumpedTextureName(base,
        // bump): "dai" + "ripples" → d r a i i p p l e s.
        let names: Vec<String> = s.atomics[0]
            .materials
            .iter()
            .filter_map(|m| {
                m.fx.as_ref()?
                    .bump
                    .as_ref()?
                    .bumped
                    .as_ref()
                    .map(|t| t.name.clone())
            })
            .collect();
        assert!(names.contains(&"draiipples".to_string()), "{names:?}");
    }
    check(&format!("matfx1_{name}"), &s);
}

fn tex(name: &str) -> rw_core::texture::Texture {
    let mut t = rw_core::texture::Texture::new(name, rw_core::stream::LibraryId::DEFAULT);
    t.filter_addressing = 0x1102;
    t
}

/// bucky: bump map `ripples`, camera light, coefficient 0.77 (the seed's example value).
#[test]
fn corpus_matfx1_bucky_with_effects() {
    use rw_fx::matfx;
    matfx1("bucky", &|m| {
        matfx::material_set_effects(m, matfx::Effects::BumpMap);
        matfx::material_setup_bump_map(m, Some(tex("ripples")), None, 0.77).unwrap();
    });
}

/// goblet: env map `gloss`, camera frame, coefficient 0.6.
#[test]
fn corpus_matfx1_goblet_with_effects() {
    use rw_fx::matfx;
    matfx1("goblet", &|m| {
        matfx::material_set_effects(m, matfx::Effects::EnvMap);
        matfx::material_setup_env_map(m, tex("gloss"), None, false, 0.6).unwrap();
    });
}

/// goblet2: env map `specular`, coefficient 1.
#[test]
fn corpus_matfx1_goblet2_with_effects() {
    use rw_fx::matfx;
    matfx1("goblet2", &|m| {
        matfx::material_set_effects(m, matfx::Effects::EnvMap);
        matfx::material_setup_env_map(m, tex("specular"), None, false, 1.0).unwrap();
    });
}

/// torus: bump map `ripples` (0.77) then env map `gloss` (0.5): BUMPENVMAP.
#[test]
fn corpus_matfx1_torus_with_effects() {
    use rw_fx::matfx;
    matfx1("torus", &|m| {
        matfx::material_set_effects(m, matfx::Effects::BumpEnvMap);
        matfx::material_setup_bump_map(m, Some(tex("ripples")), None, 0.77).unwrap();
        matfx::material_setup_env_map(m, tex("gloss"), None, false, 0.5).unwrap();
    });
}

/// sphere: dual pass `monet` multiplied over the base (DESTCOLOR, ZERO).
#[test]
fn corpus_matfx1_sphere_with_effects() {
    use rw_fx::matfx;
    matfx1("sphere", &|m| {
        matfx::material_set_effects(m, matfx::Effects::Dual);
        matfx::material_setup_dual_texture(m, tex("monet"), 9, 1).unwrap();
    });
}

#[test]
fn sample_scene_reference() {
    let s = rw_render::sample::sample_scene(0.5, SIZE, SIZE).unwrap();
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
    // Environment-mapped: MatFX enabled, the env texture resolved, an env pass per mesh.
    assert!(s.atomics.iter().all(|a| a.matfx));
    let env = s.atomics[0].materials[0]
        .fx
        .as_ref()
        .unwrap()
        .env
        .clone()
        .unwrap();
    assert!(env.texture.is_some());
    assert_eq!(env.coefficient, rw_render::sample::ENV_COEFFICIENT);
    let f = rw_render::prepare(&s).unwrap();
    assert_eq!(f.draws.len(), 2 * s.atomics[0].geometry.meshes.len());
    assert_eq!(f.draws[1].uniform.fx[0], rw_render::material::fx_mode::ENV);
    check("sample_t0.5", &s);
    let _ = Rgba::WHITE;
}

/// The lava world (uvanim example): its sectors have MatFX enabled in the file and its
/// materials UV animations from `lavawrld.uva`; played to 2 s, some material's UV matrix has
/// moved and the sectors draw through the MatFX path.
#[test]
fn corpus_uvanim_lava_world_sectors() {
    let Some(s) = corpus_scene_uva(
        "rwsdk37/examples/uvanim/models/lavawrld.bsp",
        None,
        None,
        Some(("rwsdk37/examples/uvanim/models/lavawrld.uva", 2.0)),
    ) else {
        return;
    };
    let w = s.world.as_ref().unwrap();
    assert!(
        w.sectors.iter().any(|x| x.matfx),
        "a sector with MatFX enabled"
    );
    assert!(w.materials.iter().any(|m| m
        .fx
        .as_ref()
        .is_some_and(|f| f.base_uv != rw_render::material::UV_IDENTITY)));
    let Some(mut r) = renderer() else { return };
    let img = render_size(&mut r, &s, SIZE, SIZE);
    assert!(img.pixels.chunks_exact(4).any(|p| p != [0, 0, 0, 255]));
}
