//! RpUVAnim — the UV animation plugin (User Guide Volume II, chapter 19; spec ch19-21 §1.1–1.5,
//! §2.1–2.3, §3.1, §4.2–4.4).
//!
//! - [`UvAnim`] (`RpUVAnim`): an RtAnim animation of the linear (0x1C0) or parametric (0x1C1)
//!   UV scheme ([`scheme`]) with a name and a node-to-channel map, shared by `Arc`
//!   ([`ref_count`]).
//! - [`UvAnimDictSchema`] (`RpUVAnimGetDictSchema`): the dictionaries (chunk 0x2B, `.uva`)
//!   and the current one, which the material reader links names against.
//! - [`UvAnimMaterial`] (the material extension, plugin 0x135): eight slots with one
//!   interpolator each; [`material_uv_anim_apply_update`] composes the channel matrices and
//!   hands them to RpMatFX.
//!
//! ```
//! use std::sync::Arc;
//! use rw_core::{material::Material, stream::LibraryId};
//! use rw_fx::matfx::{self, Effects, UvMatrix};
//! use rw_fx::uvanim::{self, KeyFrameType, UvAnim};
//!
//! // A one-node linear animation scrolling v by 1 over 2 seconds, on channel 0.
//! let anim = Arc::new(UvAnim::from_tracks("scroll", &[0], KeyFrameType::Linear, vec![vec![
//!     (0.0, UvMatrix::IDENTITY),
//!     (2.0, UvMatrix::translation(0.0, 1.0)),
//! ]]).unwrap());
//! let mut m = Material::new(LibraryId::DEFAULT);
//! matfx::material_set_effects(&mut m, Effects::UvTransform);
//! uvanim::material_set_uv_anim(&mut m, &anim, 0).unwrap();
//! uvanim::material_uv_anim_add_anim_time(&mut m, 1.0).unwrap();
//! uvanim::material_uv_anim_apply_update(&mut m).unwrap();
//! let (base, _) = matfx::material_get_uv_transform_matrices(&m).unwrap();
//! assert_eq!(base.unwrap().pos, [0.0, 0.5]);
//! ```

mod anim;
mod dict;
mod material;
pub mod scheme;

use std::sync::Arc;

use rw_anim::anim::AnimRegistry;
use rw_core::error::{Error, Result};
use rw_core::Engine;

pub use anim::{
    add_ref, name_bytes, name_of, ref_count, KeyFrameType, UvAnim, UvAnimCustom, UvKeyFrames,
};
pub use dict::{dict_schema, UvAnimDict, UvAnimDictSchema};
pub use material::{
    material_set_uv_anim, material_uv_anim, material_uv_anim_add_anim_time,
    material_uv_anim_apply_update, material_uv_anim_exists, material_uv_anim_mut,
    material_uv_anim_set_current_time, material_uv_anim_sub_anim_time, UvAnimInterpolator,
    UvAnimMaterial, UvAnimMaterialCodec, UvAnimSlot, INTERP_FRAME_SIZE,
};
pub use scheme::{
    LinearKeyData, ParamKeyData, UvInterpFrame, UvLinearScheme, UvParamScheme, LINEAR_TYPE_ID,
    PARAM_TYPE_ID,
};

/// `rwID_UVANIMPLUGIN`: the plugin ID (and chunk type) of the material extension, and the
/// engine plugin that holds the dictionary schema.
pub const UV_ANIM_PLUGIN_ID: u32 = 0x135;
/// `RP_UVANIM_MAXSLOTS`: animation slots per material (and channel map entries).
pub const MAX_SLOTS: usize = 8;
/// `RP_UVANIM_APPLIEDCHANNELS`: the channels the default ApplyUpdate builds.
pub const APPLIED_CHANNELS: usize = 2;
/// `RP_UVANIM_FIRST_PASS_CHANNEL`.
pub const FIRST_PASS_CHANNEL: u32 = 0;
/// `RP_UVANIM_DUAL_PASS_CHANNEL`.
pub const DUAL_PASS_CHANNEL: u32 = 1;
/// `RP_UVANIM_MAXNAME`: bytes of a name, NUL included.
pub const NAME_SIZE: usize = 32;

/// Registers the two UV keyframe schemes (0x1C0, 0x1C1) with an RtAnim registry
/// (`RtAnimRegisterInterpolationScheme`, as `RpUVAnimPluginAttach` does).
pub fn register(registry: &mut AnimRegistry) -> Result<()> {
    registry.register(Arc::new(UvLinearScheme))?;
    registry.register(Arc::new(UvParamScheme))
}

/// `RpUVAnimPluginAttach`: registers the engine plugin 0x135 with the UV dictionary schema
/// ([`dict_schema`]) and the material extension 0x135 with its stream codec. Attach RpMatFX
/// first (R‑UV‑1: world, MatFX, then UV anim); before `RwEngineStart`. The keyframe schemes
/// go into the application's RtAnim registry with [`register`].
pub fn attach(engine: &mut Engine) -> Result<()> {
    if !engine.material.is_registered(crate::matfx::MATFX_PLUGIN_ID) {
        return Err(Error::usage(
            "RpUVAnimPluginAttach: attach RpMatFX (RpMatFXPluginAttach) first",
        ));
    }
    if engine.material.is_registered(UV_ANIM_PLUGIN_ID) {
        return Err(Error::usage("RpUVAnimPluginAttach: already attached"));
    }
    engine.register_global(UV_ANIM_PLUGIN_ID, UvAnimDictSchema::new())?;
    let e = engine.plugins_mut()?;
    e.material.register(UV_ANIM_PLUGIN_ID)?;
    e.material
        .register_stream(UV_ANIM_PLUGIN_ID, Arc::new(UvAnimMaterialCodec))?;
    Ok(())
}
