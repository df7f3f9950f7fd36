//! Loading a scene from stream bytes (what `rwkit render` and the corpus tests draw): the clumps
//! (posed by an optional HAnim animation and skinned) and worlds of a RenderWare file, with
//! textures from an optional TXD and an image path (`RwTexDictionaryStreamRead`,
//! `RwImageSetPath`, `RwTextureRead`).

use std::sync::Arc;

use rw_anim::anim::{AnimRegistry, PlayableAnimation};
use rw_anim::stdkey::HAnimInterpFrame;
use rw_anim::{cmpkey, hanim, skin, stdkey};
use rw_core::material::MaterialList;
use rw_core::texture_read::TextureDictionary;
use rw_core::{Engine, Object, RwFile};
use rw_fx::{matfx, uvanim};

use crate::camera::RenderCamera;
use crate::error::{RenderError, Result};
use crate::scene::{Scene, TextureSource};
use crate::skin::AnimatedClump;

/// What to load besides the file itself.
#[derive(Debug, Clone, Default)]
pub struct LoadOptions {
    /// A texture dictionary's bytes.
    pub txd: Option<Vec<u8>>,
    /// The `;`-separated image path for textures not in the dictionary.
    pub image_path: String,
    /// An `.anm` file's bytes and the time to play it to.
    pub anim: Option<(Vec<u8>, f32)>,
    /// A `.uva` UV-animation dictionary's bytes and the time to play the materials' UV
    /// animations to (`RpMaterialUVAnimSetCurrentTime` + `RpMaterialUVAnimApplyUpdate`).
    pub uva: Option<(Vec<u8>, f32)>,
}

fn scene_err(what: &str, e: impl std::fmt::Display) -> RenderError {
    RenderError::Scene(format!("{what}: {e}"))
}

/// An engine with the plugins drawing needs (RpHAnim, RpSkin, RpMatFX, RpUVAnim).
pub fn engine() -> Result<Engine> {
    let mut e = Engine::init();
    hanim::attach(&mut e).map_err(|e| scene_err("RpHAnimPluginAttach", e))?;
    skin::attach(&mut e).map_err(|e| scene_err("RpSkinPluginAttach", e))?;
    matfx::attach(&mut e).map_err(|e| scene_err("RpMatFXPluginAttach", e))?;
    uvanim::attach(&mut e).map_err(|e| scene_err("RpUVAnimPluginAttach", e))?;
    e.open().map_err(|e| scene_err("RwEngineOpen", e))?;
    e.start().map_err(|e| scene_err("RwEngineStart", e))?;
    Ok(e)
}

/// `RtAnimAnimationStreamRead` of an HAnim animation (standard or compressed keys).
pub fn read_hanim_animation(bytes: &[u8]) -> Result<Arc<dyn PlayableAnimation<HAnimInterpFrame>>> {
    let mut reg = AnimRegistry::new();
    stdkey::register(&mut reg).map_err(|e| scene_err("anim", e))?;
    cmpkey::register(&mut reg).map_err(|e| scene_err("anim", e))?;
    let a = reg.read_anm(bytes).map_err(|e| scene_err("anim", e))?;
    a.into_playable()
        .ok_or_else(|| RenderError::Scene("anim: not an HAnim animation".into()))
}

/// The scene of a file's clumps and worlds (default camera and no lights: the caller places
/// them). Clumps are added to the world (they get local lights).
pub fn load_scene(bytes: &[u8], opts: &LoadOptions) -> Result<Scene> {
    let e = engine()?;
    if let Some((uva, _)) = &opts.uva {
        let schema = uvanim::dict_schema(&e)
            .ok_or_else(|| RenderError::Scene("RpUVAnim is not attached".into()))?;
        let id = schema.read_uva(uva, &e).map_err(|e| scene_err("uva", e))?;
        schema.set_current_dict(Some(id));
    }
    let read = RwFile::read(bytes, &e).map_err(|e| scene_err("file", e))?;
    let mut textures = TextureSource::with_path(&opts.image_path);
    let mut scene = Scene::new(RenderCamera::default());
    if let Some(txd) = &opts.txd {
        let r = RwFile::read(txd, &e).map_err(|e| scene_err("txd", e))?;
        let d = r
            .file
            .objects
            .iter()
            .find_map(|o| match o {
                Object::TexDictionary(d) => Some(d),
                _ => None,
            })
            .ok_or_else(|| RenderError::Scene("txd: no texture dictionary".into()))?;
        let (dict, skipped) = TextureDictionary::from_stream(d);
        for s in skipped {
            scene.warnings.push(format!(
                "texture '{s}' cannot be decoded (unsupported raster); skipped"
            ));
        }
        textures.reader.current = Some(dict);
    }
    let anim = match &opts.anim {
        Some((b, t)) => Some((read_hanim_animation(b)?, *t)),
        None => None,
    };
    let mut found = false;
    let uv_time = opts.uva.as_ref().map(|(_, t)| *t);
    for o in read.file.objects {
        match o {
            Object::Clump(mut c) => {
                if let Some(t) = uv_time {
                    for g in c.geometries_mut() {
                        advance_uv_anims(&mut g.materials, t, &mut scene.warnings)?;
                    }
                }
                let mut ac = AnimatedClump::new(*c)?;
                if let Some((a, t)) = &anim {
                    ac.set_animation(Arc::clone(a))?;
                    ac.set_time(*t)?;
                }
                ac.update()?;
                ac.add_to_scene(&mut scene, &mut textures, true);
                found = true;
            }
            Object::World(mut w) => {
                if let Some(t) = uv_time {
                    advance_uv_anims(&mut w.materials, t, &mut scene.warnings)?;
                }
                scene.set_world(&w, &mut textures);
                found = true;
            }
            _ => {}
        }
    }
    if !found {
        return Err(RenderError::Scene(
            "the file holds neither a clump nor a world".into(),
        ));
    }
    Ok(scene)
}

/// Plays every UV-animated material of `list` to time `t` (`RpMaterialUVAnimSetCurrentTime`,
/// `RpMaterialUVAnimApplyUpdate`): the composed channel matrices become the material's
/// RpMatFX UV-transform matrices. A material whose effect has no UV-transform pass gets a
/// warning (the matrices have nowhere to go); a non-finite time is an error.
pub fn advance_uv_anims(list: &mut MaterialList, t: f32, warnings: &mut Vec<String>) -> Result<()> {
    if !t.is_finite() {
        return Err(RenderError::Scene(format!("uva: time {t} is not finite")));
    }
    for i in 0..list.len() {
        let Some(m) = list.get_mut(i) else { continue };
        if !uvanim::material_uv_anim_exists(m) {
            continue;
        }
        uvanim::material_uv_anim_set_current_time(m, t).map_err(|e| scene_err("uva", e))?;
        if let Err(e) = uvanim::material_uv_anim_apply_update(m) {
            warnings.push(format!("material {i}: UV animation not applied: {e}"));
        }
    }
    Ok(())
}
