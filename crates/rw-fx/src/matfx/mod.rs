//! RpMatFX — the material effects plugin (User Guide Volume II, chapter 22; spec ch22-23
//! §1.1, §2.1, §4.1): per-material effect data, the per-atomic and per-world-sector enable
//! flags, and their streams (plugin 0x120 on materials, atomics and world sectors).
//!
//! A material's effect data lives in its Extension as a typed [`MatFxMaterial`] once
//! [`attach`] has registered the codec (or [`material_set_effects`] created it); an atomic's
//! or world sector's enable flag is a typed [`MatFxObject`]. Drawing is a renderer's job: it
//! reads [`MatFxMaterial::passes`] and, for UV transforms, [`material_get_uv_transform_matrices`].

pub mod bump;
mod stream;
mod uv_matrix;

use rw_core::atomic::Atomic;
use rw_core::error::{Error, Result};
use rw_core::frame::FrameId;
use rw_core::material::Material;
use rw_core::texture::Texture;
use rw_core::world::WorldSector;

pub use bump::{bumped_image, bumped_texture};
pub use stream::{attach, MatFxMaterialCodec, MatFxObjectCodec};
pub use uv_matrix::UvMatrix;

/// `rwID_MATERIALEFFECTSPLUGIN`: the plugin ID (and chunk type) of RpMatFX on materials,
/// atomics and world sectors.
pub const MATFX_PLUGIN_ID: u32 = 0x120;

/// `RpMatFXMaterialFlags`: the effect a material uses (spec §1.1.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Effects {
    /// `rpMATFXEFFECTNULL` (0): no effect.
    #[default]
    Null,
    /// `rpMATFXEFFECTBUMPMAP` (1).
    BumpMap,
    /// `rpMATFXEFFECTENVMAP` (2).
    EnvMap,
    /// `rpMATFXEFFECTBUMPENVMAP` (3).
    BumpEnvMap,
    /// `rpMATFXEFFECTDUAL` (4).
    Dual,
    /// `rpMATFXEFFECTUVTRANSFORM` (5).
    UvTransform,
    /// `rpMATFXEFFECTDUALUVTRANSFORM` (6).
    DualUvTransform,
}

impl Effects {
    /// The `RpMatFXMaterialFlags` value for a stream word, `None` past `rpMATFXEFFECTMAX`.
    pub fn from_raw(v: u32) -> Option<Effects> {
        Some(match v {
            0 => Effects::Null,
            1 => Effects::BumpMap,
            2 => Effects::EnvMap,
            3 => Effects::BumpEnvMap,
            4 => Effects::Dual,
            5 => Effects::UvTransform,
            6 => Effects::DualUvTransform,
            _ => return None,
        })
    }

    /// The stream word of an `RpMatFXMaterialFlags` value.
    pub fn raw(self) -> u32 {
        match self {
            Effects::Null => 0,
            Effects::BumpMap => 1,
            Effects::EnvMap => 2,
            Effects::BumpEnvMap => 3,
            Effects::Dual => 4,
            Effects::UvTransform => 5,
            Effects::DualUvTransform => 6,
        }
    }

    /// The pass kinds of slot 0 and slot 1 that `RpMatFXMaterialSetEffects` sets up for this
    /// effect (spec §1.1.1 table).
    pub fn pass_kinds(self) -> [PassKind; 2] {
        use PassKind as K;
        match self {
            Effects::Null => [K::Null, K::Null],
            Effects::BumpMap => [K::BumpMap, K::Null],
            Effects::EnvMap => [K::EnvMap, K::Null],
            Effects::BumpEnvMap => [K::BumpMap, K::EnvMap],
            Effects::Dual => [K::Dual, K::Null],
            Effects::UvTransform => [K::UvTransform, K::Null],
            Effects::DualUvTransform => [K::UvTransform, K::Dual],
        }
    }
}

/// The kind of one effect pass (the `RpMatFXMaterialFlags` value a pass slot is tagged with
/// in the stream: 0, 1, 2, 4 or 5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PassKind {
    /// `rpMATFXEFFECTNULL`: an unused slot.
    Null,
    /// `rpMATFXEFFECTBUMPMAP`.
    BumpMap,
    /// `rpMATFXEFFECTENVMAP`.
    EnvMap,
    /// `rpMATFXEFFECTDUAL`.
    Dual,
    /// `rpMATFXEFFECTUVTRANSFORM`.
    UvTransform,
}

impl PassKind {
    /// The stream word of the kind.
    pub fn raw(self) -> u32 {
        match self {
            PassKind::Null => 0,
            PassKind::BumpMap => 1,
            PassKind::EnvMap => 2,
            PassKind::Dual => 4,
            PassKind::UvTransform => 5,
        }
    }

    /// The kind of a stream word; `None` for 3, 6 and values past 6 (no pass has them).
    pub fn from_raw(v: u32) -> Option<PassKind> {
        Some(match v {
            0 => PassKind::Null,
            1 => PassKind::BumpMap,
            2 => PassKind::EnvMap,
            4 => PassKind::Dual,
            5 => PassKind::UvTransform,
            _ => return None,
        })
    }

    /// The default data `RpMatFXMaterialSetEffects` gives a pass of this kind.
    pub fn default_pass(self) -> Pass {
        match self {
            PassKind::Null => Pass::Null,
            PassKind::BumpMap => Pass::BumpMap(BumpMap::default()),
            PassKind::EnvMap => Pass::EnvMap(EnvMap::default()),
            PassKind::Dual => Pass::Dual(Dual::default()),
            PassKind::UvTransform => Pass::UvTransform(UvTransform::default()),
        }
    }
}

/// `RwBlendFunction` values (spec §1.1.2), as streamed by the dual pass.
pub mod blend {
    /// `rwBLENDNABLEND`.
    pub const NA: i32 = 0;
    /// `rwBLENDZERO`: (0, 0, 0, 0).
    pub const ZERO: i32 = 1;
    /// `rwBLENDONE`: (1, 1, 1, 1).
    pub const ONE: i32 = 2;
    /// `rwBLENDSRCCOLOR`: (Rs, Gs, Bs, As).
    pub const SRC_COLOR: i32 = 3;
    /// `rwBLENDINVSRCCOLOR`: 1 − (Rs, Gs, Bs, As).
    pub const INV_SRC_COLOR: i32 = 4;
    /// `rwBLENDSRCALPHA`: (As, As, As, As).
    pub const SRC_ALPHA: i32 = 5;
    /// `rwBLENDINVSRCALPHA`: 1 − As.
    pub const INV_SRC_ALPHA: i32 = 6;
    /// `rwBLENDDESTALPHA`: (Ad, …).
    pub const DEST_ALPHA: i32 = 7;
    /// `rwBLENDINVDESTALPHA`: 1 − Ad.
    pub const INV_DEST_ALPHA: i32 = 8;
    /// `rwBLENDDESTCOLOR`: (Rd, Gd, Bd, Ad).
    pub const DEST_COLOR: i32 = 9;
    /// `rwBLENDINVDESTCOLOR`: 1 − (Rd, Gd, Bd, Ad).
    pub const INV_DEST_COLOR: i32 = 10;
    /// `rwBLENDSRCALPHASAT`: (f, f, f, 1), f = min(As, 1 − Ad).
    pub const SRC_ALPHA_SAT: i32 = 11;
}

/// Bump-map pass data (`rpMATFXEFFECTBUMPMAP`).
#[derive(Debug, Clone, Default)]
pub struct BumpMap {
    /// `RpMatFXMaterialGetBumpMapFrame`: the light-direction frame (not owned, not
    /// streamed); `None` means the current camera.
    pub frame: Option<FrameId>,
    /// `RpMatFXMaterialGetBumpMapBumpedTexture`: the combined texture (base RGB, bump height
    /// in alpha).
    pub bumped_texture: Option<Texture>,
    /// `RpMatFXMaterialGetBumpMapTexture`: the original bump map.
    pub bump_texture: Option<Texture>,
    /// `RpMatFXMaterialGetBumpMapCoefficient`: the user's bumpiness (RenderWare keeps it
    /// negated internally, see [`BumpMap::internal_coefficient`]); the stream stores this value.
    pub coefficient: f32,
    /// 1 / width of the bumped raster (0 while no raster is known: rasters are not loaded by
    /// this crate).
    pub inv_bump_width: f32,
}

impl BumpMap {
    /// The negated coefficient RenderWare's bump pass multiplies by `inv_bump_width`.
    pub fn internal_coefficient(&self) -> f32 {
        -self.coefficient
    }
}

/// Environment-map pass data (`rpMATFXEFFECTENVMAP`).
#[derive(Debug, Clone, Default)]
pub struct EnvMap {
    /// `RpMatFXMaterialGetEnvMapFrame`: the projection frame (not streamed); `None` means a
    /// frame facing the current camera.
    pub frame: Option<FrameId>,
    /// `RpMatFXMaterialGetEnvMapTexture`.
    pub texture: Option<Texture>,
    /// `RpMatFXMaterialGetEnvMapCoefficient`: reflectivity, normally 0..1.
    pub coefficient: f32,
    /// `RpMatFXMaterialGetEnvMapFrameBufferAlpha`.
    pub use_frame_buffer_alpha: bool,
}

/// Dual-pass data (`rpMATFXEFFECTDUAL`).
#[derive(Debug, Clone)]
pub struct Dual {
    /// `RpMatFXMaterialGetDualTexture`: the second pass's texture.
    pub texture: Option<Texture>,
    /// `RpMatFXMaterialGetDualBlendModes` source ([`blend`]).
    pub src_blend: i32,
    /// `RpMatFXMaterialGetDualBlendModes` destination ([`blend`]).
    pub dst_blend: i32,
}

impl Default for Dual {
    /// What `RpMatFXMaterialSetEffects` sets: (SRCALPHA, INVSRCALPHA), no texture.
    fn default() -> Self {
        Dual {
            texture: None,
            src_blend: blend::SRC_ALPHA,
            dst_blend: blend::INV_SRC_ALPHA,
        }
    }
}

/// UV-transform pass data (`rpMATFXEFFECTUVTRANSFORM`): not streamed.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct UvTransform {
    /// The base-pass matrix; `None` means the identity.
    pub base: Option<UvMatrix>,
    /// The dual-pass matrix (used only by `rpMATFXEFFECTDUALUVTRANSFORM`); `None` means the
    /// identity.
    pub dual: Option<UvMatrix>,
}

/// One of a material's two effect passes. (Two per material with MatFX data: the size of the
/// texture-carrying variants does not matter.)
#[derive(Debug, Clone)]
#[allow(clippy::large_enum_variant)]
pub enum Pass {
    /// An unused slot.
    Null,
    /// Bump mapping.
    BumpMap(BumpMap),
    /// Environment mapping.
    EnvMap(EnvMap),
    /// Dual pass.
    Dual(Dual),
    /// UV transform.
    UvTransform(UvTransform),
}

impl Pass {
    /// The pass's kind.
    pub fn kind(&self) -> PassKind {
        match self {
            Pass::Null => PassKind::Null,
            Pass::BumpMap(_) => PassKind::BumpMap,
            Pass::EnvMap(_) => PassKind::EnvMap,
            Pass::Dual(_) => PassKind::Dual,
            Pass::UvTransform(_) => PassKind::UvTransform,
        }
    }
}

/// RpMatFX's per-material extension (`MatFXMaterialData`): the effect and its two passes.
#[derive(Debug, Clone)]
pub struct MatFxMaterial {
    /// `RpMatFXMaterialGetEffects`.
    pub effects: Effects,
    /// The pass slots, as the stream stores them.
    pub passes: [Pass; 2],
}

impl Default for MatFxMaterial {
    fn default() -> Self {
        MatFxMaterial::new(Effects::Null)
    }
}

impl MatFxMaterial {
    /// The data `RpMatFXMaterialSetEffects(effects)` sets up on a fresh material.
    pub fn new(effects: Effects) -> MatFxMaterial {
        let [a, b] = effects.pass_kinds();
        MatFxMaterial {
            effects,
            passes: [a.default_pass(), b.default_pass()],
        }
    }

    /// `RpMatFXMaterialSetEffects` on existing data: clearing (NULL) or changing the effect
    /// drops all old effect data (textures released); setting the same effect keeps it.
    pub fn set_effects(&mut self, effects: Effects) {
        if effects == Effects::Null || effects != self.effects {
            *self = MatFxMaterial::new(effects);
        }
    }

    fn pass(&self, kind: PassKind) -> Option<&Pass> {
        self.passes.iter().find(|p| p.kind() == kind)
    }

    fn pass_mut(&mut self, kind: PassKind) -> Option<&mut Pass> {
        self.passes.iter_mut().find(|p| p.kind() == kind)
    }

    /// The bump-map pass (the first slot of that kind).
    pub fn bump_map(&self) -> Option<&BumpMap> {
        match self.pass(PassKind::BumpMap)? {
            Pass::BumpMap(b) => Some(b),
            _ => None,
        }
    }

    /// The bump-map pass, mutable.
    pub fn bump_map_mut(&mut self) -> Option<&mut BumpMap> {
        match self.pass_mut(PassKind::BumpMap)? {
            Pass::BumpMap(b) => Some(b),
            _ => None,
        }
    }

    /// The environment-map pass.
    pub fn env_map(&self) -> Option<&EnvMap> {
        match self.pass(PassKind::EnvMap)? {
            Pass::EnvMap(e) => Some(e),
            _ => None,
        }
    }

    /// The environment-map pass, mutable.
    pub fn env_map_mut(&mut self) -> Option<&mut EnvMap> {
        match self.pass_mut(PassKind::EnvMap)? {
            Pass::EnvMap(e) => Some(e),
            _ => None,
        }
    }

    /// The dual pass.
    pub fn dual(&self) -> Option<&Dual> {
        match self.pass(PassKind::Dual)? {
            Pass::Dual(d) => Some(d),
            _ => None,
        }
    }

    /// The dual pass, mutable.
    pub fn dual_mut(&mut self) -> Option<&mut Dual> {
        match self.pass_mut(PassKind::Dual)? {
            Pass::Dual(d) => Some(d),
            _ => None,
        }
    }

    /// The UV-transform pass.
    pub fn uv_transform(&self) -> Option<&UvTransform> {
        match self.pass(PassKind::UvTransform)? {
            Pass::UvTransform(u) => Some(u),
            _ => None,
        }
    }

    /// The UV-transform pass, mutable.
    pub fn uv_transform_mut(&mut self) -> Option<&mut UvTransform> {
        match self.pass_mut(PassKind::UvTransform)? {
            Pass::UvTransform(u) => Some(u),
            _ => None,
        }
    }
}

/// RpMatFX's per-atomic and per-world-sector extension (`MatFXAtomicData`,
/// `MatFXWorldSectorData`): whether effects are enabled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct MatFxObject {
    /// `RpMatFXAtomicQueryEffects` / `RpMatFXWorldSectorQueryEffects`.
    pub enabled: bool,
    /// The stream held a chunk with the value 0 (librw writes one for old versions): write it
    /// back as it was.
    pub keep_disabled_chunk: bool,
}

/// The material's MatFX data, if it has any (typed).
pub fn material_data(material: &Material) -> Option<&MatFxMaterial> {
    crate::typed(&material.extension, MATFX_PLUGIN_ID)
}

/// The material's MatFX data, mutable.
pub fn material_data_mut(material: &mut Material) -> Option<&mut MatFxMaterial> {
    crate::typed_mut(&mut material.extension, MATFX_PLUGIN_ID)
}

/// `RpMatFXMaterialSetEffects(material, flags)`: selects the effect (must come before the
/// effect's setters). Clearing or changing it drops the old effect data; the passes get the
/// kinds and defaults of spec §1.1.1.
pub fn material_set_effects(material: &mut Material, effects: Effects) {
    match material_data_mut(material) {
        Some(d) => d.set_effects(effects),
        None => material
            .extension
            .set(MATFX_PLUGIN_ID, Box::new(MatFxMaterial::new(effects))),
    }
}

/// `RpMatFXMaterialGetEffects(material)`: NULL for a material without MatFX data.
pub fn material_get_effects(material: &Material) -> Effects {
    material_data(material).map_or(Effects::Null, |d| d.effects)
}

fn need<'a, T>(v: Option<&'a mut T>, what: &str) -> Result<&'a mut T> {
    v.ok_or_else(|| {
        Error::usage(format!(
            "{what}: the material's MatFX effect has no such pass (call RpMatFXMaterialSetEffects first)"
        ))
    })
}

/// `RpMatFXMaterialSetUVTransformMatrices(material, base, dual)`: the UV transforms of the
/// base and dual passes (`None` = identity; `dual` matters only for
/// `rpMATFXEFFECTDUALUVTRANSFORM`). The values are copied (spec ch19 §8.14). An error if the
/// effect has no UV-transform pass.
pub fn material_set_uv_transform_matrices(
    material: &mut Material,
    base: Option<UvMatrix>,
    dual: Option<UvMatrix>,
) -> Result<()> {
    let uv = need(
        material_data_mut(material).and_then(|d| d.uv_transform_mut()),
        "RpMatFXMaterialSetUVTransformMatrices",
    )?;
    uv.base = base;
    uv.dual = dual;
    Ok(())
}

/// `RpMatFXMaterialGetUVTransformMatrices(material, &base, &dual)`: `None` if the effect has
/// no UV-transform pass.
pub fn material_get_uv_transform_matrices(
    material: &Material,
) -> Option<(Option<UvMatrix>, Option<UvMatrix>)> {
    material_data(material)
        .and_then(|d| d.uv_transform())
        .map(|u| (u.base, u.dual))
}

/// `RpMatFXMaterialSetupBumpMap(material, texture, frame, coef)`: the bump texture, light
/// frame and coefficient (the bumped texture is built by a renderer, which has the rasters;
/// it is left as it is).
pub fn material_setup_bump_map(
    material: &mut Material,
    bump_texture: Option<Texture>,
    frame: Option<FrameId>,
    coefficient: f32,
) -> Result<()> {
    let b = need(
        material_data_mut(material).and_then(|d| d.bump_map_mut()),
        "RpMatFXMaterialSetupBumpMap",
    )?;
    b.bump_texture = bump_texture;
    b.frame = frame;
    b.coefficient = coefficient;
    Ok(())
}

/// `RpMatFXMaterialSetBumpMapCoefficient(material, coef)`.
pub fn material_set_bump_map_coefficient(material: &mut Material, coefficient: f32) -> Result<()> {
    need(
        material_data_mut(material).and_then(|d| d.bump_map_mut()),
        "RpMatFXMaterialSetBumpMapCoefficient",
    )?
    .coefficient = coefficient;
    Ok(())
}

/// `RpMatFXMaterialGetBumpMapCoefficient(material)`: the user value.
pub fn material_get_bump_map_coefficient(material: &Material) -> Option<f32> {
    material_data(material)?.bump_map().map(|b| b.coefficient)
}

/// `RpMatFXMaterialSetupEnvMap(material, texture, frame, useFrameBufferAlpha, coef)`.
pub fn material_setup_env_map(
    material: &mut Material,
    texture: Texture,
    frame: Option<FrameId>,
    use_frame_buffer_alpha: bool,
    coefficient: f32,
) -> Result<()> {
    let e = need(
        material_data_mut(material).and_then(|d| d.env_map_mut()),
        "RpMatFXMaterialSetupEnvMap",
    )?;
    e.texture = Some(texture);
    e.frame = frame;
    e.use_frame_buffer_alpha = use_frame_buffer_alpha;
    e.coefficient = coefficient;
    Ok(())
}

/// `RpMatFXMaterialSetupDualTexture(material, texture, srcBlend, dstBlend)`.
pub fn material_setup_dual_texture(
    material: &mut Material,
    texture: Texture,
    src_blend: i32,
    dst_blend: i32,
) -> Result<()> {
    let d = need(
        material_data_mut(material).and_then(|d| d.dual_mut()),
        "RpMatFXMaterialSetupDualTexture",
    )?;
    d.texture = Some(texture);
    d.src_blend = src_blend;
    d.dst_blend = dst_blend;
    Ok(())
}

/// `RpMatFXMaterialGetDualBlendModes(material, &src, &dst)`.
pub fn material_get_dual_blend_modes(material: &Material) -> Option<(i32, i32)> {
    material_data(material)?
        .dual()
        .map(|d| (d.src_blend, d.dst_blend))
}

fn enable(ext: &mut rw_core::plugin::Extension) {
    match ext.get_mut::<MatFxObject>() {
        Some(o) => o.enabled = true,
        None => ext.set(
            MATFX_PLUGIN_ID,
            Box::new(MatFxObject {
                enabled: true,
                keep_disabled_chunk: false,
            }),
        ),
    }
}

/// `RpMatFXAtomicEnableEffects(atomic)`: renders the atomic's materials with their effects
/// (there is no disable in 3.7).
pub fn atomic_enable_effects(atomic: &mut Atomic) {
    enable(&mut atomic.extension);
}

/// `RpMatFXAtomicQueryEffects(atomic)`.
pub fn atomic_query_effects(atomic: &Atomic) -> bool {
    atomic
        .extension
        .get::<MatFxObject>()
        .is_some_and(|o| o.enabled)
}

/// `RpMatFXWorldSectorEnableEffects(sector)`.
pub fn world_sector_enable_effects(sector: &mut WorldSector) {
    enable(&mut sector.extension);
}

/// `RpMatFXWorldSectorQueryEffects(sector)`.
pub fn world_sector_query_effects(sector: &WorldSector) -> bool {
    sector
        .extension
        .get::<MatFxObject>()
        .is_some_and(|o| o.enabled)
}

/// `RpMatFXMaterialSetBumpMapTexture(material, bumpTexture)`: replaces the bump map and drops
/// the old bumped texture (building the combined texture needs rasters: a renderer's job,
/// spec ch22 §3.1.2; [`gen_bumped_texture_name`] gives its name).
pub fn material_set_bump_map_texture(
    material: &mut Material,
    texture: Option<Texture>,
) -> Result<()> {
    let b = need(
        material_data_mut(material).and_then(|d| d.bump_map_mut()),
        "RpMatFXMaterialSetBumpMapTexture",
    )?;
    b.bump_texture = texture;
    b.bumped_texture = None;
    Ok(())
}

/// `RpMatFXMaterialSetBumpMapFrame(material, frame)`: `None` = the current camera.
pub fn material_set_bump_map_frame(material: &mut Material, frame: Option<FrameId>) -> Result<()> {
    need(
        material_data_mut(material).and_then(|d| d.bump_map_mut()),
        "RpMatFXMaterialSetBumpMapFrame",
    )?
    .frame = frame;
    Ok(())
}

/// `RpMatFXMaterialGetBumpMapTexture(material)`.
pub fn material_get_bump_map_texture(material: &Material) -> Option<&Texture> {
    material_data(material)?.bump_map()?.bump_texture.as_ref()
}

/// `RpMatFXMaterialGetBumpMapBumpedTexture(material)`.
pub fn material_get_bump_map_bumped_texture(material: &Material) -> Option<&Texture> {
    material_data(material)?.bump_map()?.bumped_texture.as_ref()
}

/// `RpMatFXMaterialGetBumpMapFrame(material)`.
pub fn material_get_bump_map_frame(material: &Material) -> Option<FrameId> {
    material_data(material)?.bump_map()?.frame
}

fn env_mut<'a>(material: &'a mut Material, what: &str) -> Result<&'a mut EnvMap> {
    need(
        material_data_mut(material).and_then(|d| d.env_map_mut()),
        what,
    )
}

/// `RpMatFXMaterialSetEnvMapTexture(material, texture)`.
pub fn material_set_env_map_texture(material: &mut Material, texture: Texture) -> Result<()> {
    env_mut(material, "RpMatFXMaterialSetEnvMapTexture")?.texture = Some(texture);
    Ok(())
}

/// `RpMatFXMaterialSetEnvMapFrame(material, frame)`: `None` = a frame facing the camera.
pub fn material_set_env_map_frame(material: &mut Material, frame: Option<FrameId>) -> Result<()> {
    env_mut(material, "RpMatFXMaterialSetEnvMapFrame")?.frame = frame;
    Ok(())
}

/// `RpMatFXMaterialSetEnvMapFrameBufferAlpha(material, useFrameBufferAlpha)`.
pub fn material_set_env_map_frame_buffer_alpha(material: &mut Material, on: bool) -> Result<()> {
    env_mut(material, "RpMatFXMaterialSetEnvMapFrameBufferAlpha")?.use_frame_buffer_alpha = on;
    Ok(())
}

/// `RpMatFXMaterialSetEnvMapCoefficient(material, coef)`.
pub fn material_set_env_map_coefficient(material: &mut Material, coefficient: f32) -> Result<()> {
    env_mut(material, "RpMatFXMaterialSetEnvMapCoefficient")?.coefficient = coefficient;
    Ok(())
}

/// `RpMatFXMaterialGetEnvMapTexture(material)`.
pub fn material_get_env_map_texture(material: &Material) -> Option<&Texture> {
    material_data(material)?.env_map()?.texture.as_ref()
}

/// `RpMatFXMaterialGetEnvMapFrame(material)`.
pub fn material_get_env_map_frame(material: &Material) -> Option<FrameId> {
    material_data(material)?.env_map()?.frame
}

/// `RpMatFXMaterialGetEnvMapFrameBufferAlpha(material)`.
pub fn material_get_env_map_frame_buffer_alpha(material: &Material) -> Option<bool> {
    material_data(material)?
        .env_map()
        .map(|e| e.use_frame_buffer_alpha)
}

/// `RpMatFXMaterialGetEnvMapCoefficient(material)`.
pub fn material_get_env_map_coefficient(material: &Material) -> Option<f32> {
    material_data(material)?.env_map().map(|e| e.coefficient)
}

/// `RpMatFXMaterialSetDualTexture(material, texture)`.
pub fn material_set_dual_texture(material: &mut Material, texture: Texture) -> Result<()> {
    need(
        material_data_mut(material).and_then(|d| d.dual_mut()),
        "RpMatFXMaterialSetDualTexture",
    )?
    .texture = Some(texture);
    Ok(())
}

/// `RpMatFXMaterialSetDualBlendModes(material, srcBlend, dstBlend)`.
pub fn material_set_dual_blend_modes(material: &mut Material, src: i32, dst: i32) -> Result<()> {
    let d = need(
        material_data_mut(material).and_then(|d| d.dual_mut()),
        "RpMatFXMaterialSetDualBlendModes",
    )?;
    d.src_blend = src;
    d.dst_blend = dst;
    Ok(())
}

/// `RpMatFXMaterialGetDualTexture(material)`.
pub fn material_get_dual_texture(material: &Material) -> Option<&Texture> {
    material_data(material)?.dual()?.texture.as_ref()
}

/// The name RpMatFX gives a bumped texture (spec ch22 §3.1.2 step 5, the internal
/// `GenBumpedTextureName` of `RpMatFXMaterialSetBumpMapTexture`): the characters of the base
/// and bump names taken in turn, one name continuing alone once the other runs out, until the
/// name reaches 30 characters (checked before each turn) or both are used up. Without a base
/// texture both inputs are the bump name.
pub fn gen_bumped_texture_name(base: Option<&str>, bump: &str) -> String {
    let base = base.unwrap_or(bump);
    let (mut a, mut b) = (base.chars(), bump.chars());
    let mut out = String::new();
    let mut len = 0;
    while len < 30 {
        let (x, y) = (a.next(), b.next());
        if x.is_none() && y.is_none() {
            break;
        }
        for c in [x, y].into_iter().flatten() {
            out.push(c);
            len += 1;
        }
    }
    out
}
