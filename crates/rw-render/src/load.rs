//! Loading a scene from stream bytes (what `rwkit render` and the corpus tests draw): the clumps
//! (posed by an optional HAnim animation and skinned, morphed by their interpolators and
//! delta-morphed by an optional DMorph animation) and worlds of a RenderWare file, with
//! textures from an optional TXD and an image path (`RwTexDictionaryStreamRead`,
//! `RwImageSetPath`, `RwTextureRead`).

use std::sync::Arc;

use rw_anim::anim::{AnimRegistry, PlayableAnimation};
use rw_anim::dmorph::DMorphAnimation;
use rw_anim::stdkey::HAnimInterpFrame;
use rw_anim::{cmpkey, dmorph, hanim, morph, skin, stdkey};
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
    /// An HAnim `.anm` file's bytes.
    pub anim: Option<Vec<u8>>,
    /// A DMorph `.dma` file's bytes, played on every delta-morph atomic.
    pub dma: Option<Vec<u8>>,
    /// Give geometries with several morph targets and no interpolators the morph example's
    /// (`morph::geometry_create_example_interpolators`).
    pub morph_example: bool,
    /// The time in seconds every animation is played to: the HAnim animation (wrapping into
    /// its duration), the morph interpolators and the DMorph animation (these need ≥ 0).
    pub time: f32,
    /// A `.uva` UV-animation dictionary's bytes: the materials' UV animations play to `time`
    /// (`RpMaterialUVAnimSetCurrentTime` + `RpMaterialUVAnimApplyUpdate`).
    pub uva: Option<Vec<u8>>,
}

fn scene_err(what: &str, e: impl std::fmt::Display) -> RenderError {
    RenderError::Scene(format!("{what}: {e}"))
}

/// An engine with the plugins drawing needs (RpHAnim, RpSkin, RpMorph, RpDMorph, RpMatFX,
/// RpUVAnim).
pub fn engine() -> Result<Engine> {
    let mut e = Engine::init();
    hanim::attach(&mut e).map_err(|e| scene_err("RpHAnimPluginAttach", e))?;
    skin::attach(&mut e).map_err(|e| scene_err("RpSkinPluginAttach", e))?;
    morph::attach(&mut e).map_err(|e| scene_err("RpMorphPluginAttach", e))?;
    dmorph::attach(&mut e).map_err(|e| scene_err("RpDMorphPluginAttach", e))?;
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
    Ok(load_animated(bytes, opts)?.scene)
}

/// A loaded scene that keeps its clumps' animations playing (what `rwkit view` draws each
/// frame).
pub struct AnimatedScene {
    /// The scene.
    pub scene: Scene,
    /// Each clump with the index of its first atomic in `scene.atomics`.
    pub clumps: Vec<(AnimatedClump, usize)>,
    /// The world's materials, kept when UV animations play on them.
    world_materials: Option<MaterialList>,
    /// The UV animations' time, when a `.uva` dictionary was given.
    uv_time: Option<f32>,
}

impl AnimatedScene {
    /// Advances every animation by `dt` seconds (`RpHAnimHierarchyAddAnimTime`,
    /// `RpMorphAtomicAddTime`, `RpDMorphAtomicAddTime`, `RpMaterialUVAnimSetCurrentTime` +
    /// `RpMaterialUVAnimApplyUpdate`) and refreshes the scene's vertices, frames and UV
    /// matrices.
    pub fn advance(&mut self, dt: f32) -> Result<()> {
        let uv_time = self.uv_time.map(|t| t + dt);
        self.uv_time = uv_time;
        for (c, first) in &mut self.clumps {
            c.add_time(dt)?;
            c.update()?;
            c.refresh_scene(&mut self.scene, *first)?;
            if let Some(t) = uv_time {
                for g in c.clump.geometries_mut() {
                    advance_uv_anims(&mut g.materials, t, &mut Vec::new())?;
                }
                let n = c.clump.atomics.len();
                for k in 0..n {
                    let (Some(g), Some(d)) = (
                        c.clump.atomic_geometry(n - 1 - k),
                        self.scene.atomics.get_mut(*first + k),
                    ) else {
                        continue;
                    };
                    crate::matfx::refresh_uv_matrices(&g.materials, &mut d.materials);
                }
            }
        }
        if let (Some(t), Some(list), Some(w)) = (
            uv_time,
            self.world_materials.as_mut(),
            self.scene.world.as_mut(),
        ) {
            advance_uv_anims(list, t, &mut Vec::new())?;
            crate::matfx::refresh_uv_matrices(list, &mut w.materials);
        }
        Ok(())
    }
}

/// [`load_scene`] keeping the clumps for [`AnimatedScene::advance`].
pub fn load_animated(bytes: &[u8], opts: &LoadOptions) -> Result<AnimatedScene> {
    let e = engine()?;
    if let Some(uva) = &opts.uva {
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
    let anim = opts.anim.as_deref().map(read_hanim_animation).transpose()?;
    let dma = match &opts.dma {
        Some(b) => Some(Arc::new(
            DMorphAnimation::from_bytes(b).map_err(|e| scene_err("dma", e))?,
        )),
        None => None,
    };
    let mut found = false;
    let uv_time = opts.uva.as_ref().map(|_| opts.time);
    let mut clumps = Vec::new();
    let mut world_materials = None;
    for o in read.file.objects {
        match o {
            Object::Clump(mut c) => {
                if let Some(t) = uv_time {
                    for g in c.geometries_mut() {
                        advance_uv_anims(&mut g.materials, t, &mut scene.warnings)?;
                    }
                }
                if opts.morph_example {
                    for g in c.geometries_mut() {
                        morph::geometry_create_example_interpolators(g)
                            .map_err(|e| scene_err("morph", e))?;
                    }
                }
                let mut ac = AnimatedClump::new(*c)?;
                if let Some(a) = &anim {
                    ac.set_animation(Arc::clone(a))?;
                }
                if let Some(d) = &dma {
                    ac.set_dmorph_animation(Arc::clone(d))?;
                }
                ac.set_time(opts.time)?;
                ac.update()?;
                let first = scene.atomics.len();
                ac.add_to_scene(&mut scene, &mut textures, true);
                clumps.push((ac, first));
                found = true;
            }
            Object::World(mut w) => {
                if let Some(t) = uv_time {
                    advance_uv_anims(&mut w.materials, t, &mut scene.warnings)?;
                }
                scene.set_world(&w, &mut textures);
                if uv_time.is_some() {
                    world_materials = Some(w.materials.clone());
                }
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
    Ok(AnimatedScene {
        scene,
        clumps,
        world_materials,
        uv_time,
    })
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
