//! RpDMorph (User Guide Volume II, chapter 21): delta morphing. A base geometry carries any
//! number of delta-morph targets, each the run-length-encoded difference between a full target
//! shape and the base (positions, normals, prelight colours and texture set 0). Atomics hold
//! one contribution value per target; applying them moves the base vertices in place by
//! `(value − applied) · Δ` ("faithful" RenderWare semantics, §8 item 32). An
//! [`DMorphAnimation`] (`.dma`, chunk 0x1E) drives the values with per-target frame sequences.
//!
//! * [`target`]: `RpDMorphTarget` and its creation from absolute vertex sets (sphere,
//!   significance, RLE, deltas).
//! * [`geometry`]: the geometry API (`RpDMorphGeometry…`) and the data of the 0x122 extension.
//! * [`stream`]: the 0x122 stream codec and [`attach`] (`RpDMorphPluginAttach`).
//! * [`apply`]: the data-oriented [`apply_delta_targets`] job.
//! * [`anim`]: `RpDMorphAnimation` and its `.dma` stream.
//! * [`interp`]: the DMorph interpolator (`RpDMorphAtomicAddTime` and friends), usable with or
//!   without an atomic.
//! * [`atomic`]: the atomic API (`RpDMorphAtomic…`).
//! * [`export`]: dense per-target deltas and sampled weights for exporters (glTF morph targets).

pub mod anim;
pub mod apply;
pub mod atomic;
pub mod export;
pub mod geometry;
pub mod interp;
pub mod rle;
pub mod stream;
pub mod target;

pub use anim::{DMorphAnimation, DMorphFrame};
pub use apply::{apply_delta_targets, DeltaBuffers};
pub use atomic::{
    atomic_add_time, atomic_build, atomic_get_anim_frame, atomic_get_anim_frame_time,
    atomic_get_anim_loop_callback, atomic_get_anim_time, atomic_get_animation,
    atomic_get_dmorph_values, atomic_initialize, atomic_is_initialized, atomic_set_anim_frame,
    atomic_set_anim_frame_time, atomic_set_anim_loop_callback, atomic_set_animation,
    clump_atomic_build, DMorphAtomic, LoopCallback,
};
pub use export::{boundary_times, dense_deltas, sample_weights, sequence_duration, DenseTarget};
pub use geometry::{
    geometry_add_dmorph_target, geometry_apply_dmorph_values, geometry_create_dmorph_targets,
    geometry_destroy_dmorph_targets, geometry_dmorph, geometry_get_dmorph_target,
    geometry_get_dmorph_target_mut, geometry_get_num_dmorph_targets, geometry_has_morph_conflict,
    geometry_remove_dmorph_target, geometry_transform_dmorph_targets, DMorphGeometry,
};
pub use interp::DMorphInterpolator;
pub use stream::{attach, DMorphAtomicCodec, DMorphGeometryCodec};
pub use target::{DMorphTarget, TargetArrays};

/// `rwID_DMORPHPLUGIN`: the plugin ID of RpDMorph and the chunk type of its geometry
/// extension.
pub const DMORPH_PLUGIN_ID: u32 = 0x122;

/// `rwID_DMORPHANIMATION`: the chunk type of a DMorph animation (`.dma`).
pub const DMORPH_ANIMATION_ID: u32 = 0x1E;

/// `rpDMORPHNULLFRAME`: "no next frame" in a frame, and "disconnected" as an atomic's current
/// frame.
pub const NULL_FRAME: u32 = 0xFFFF_FFFF;

/// `rpDMORPHANIMATIONSTREAMCURRVERSION`: the version word of the `.dma` struct.
pub const ANIMATION_STREAM_VERSION: u32 = 0x100;

/// `rpDMORPHRLEMAXPACKETSIZE`: the longest run one RLE code byte holds.
pub const RLE_MAX_PACKET: usize = 127;

/// The position significance tolerance, relative to the target's bounding radius (R-DM-5).
pub const POSITION_FTOL: f32 = 1e-5;
/// The normal significance tolerance (R-DM-5).
pub const NORMAL_TOL: f32 = 1e-4;
/// The texture-coordinate significance tolerance (R-DM-5).
pub const TEXCOORD_TOL: f32 = 1e-4;

/// The geometry flags a delta target may morph: `rpGEOMETRYPOSITIONS`, `…NORMALS`,
/// `…PRELIT`, `…TEXTURED` (R-DM-1).
pub const MORPHABLE_FLAGS: u32 = rw_core::geometry::flags::POSITIONS
    | rw_core::geometry::flags::NORMALS
    | rw_core::geometry::flags::PRELIT
    | rw_core::geometry::flags::TEXTURED;

/// The lock flags a target's component flags imply (R-DM-8): POSITIONS → VERTICES (0x02),
/// NORMALS → NORMALS (0x04), PRELIT → PRELIGHT (0x08), TEXTURED → TEXCOORDS1 (0x10).
pub const fn lock_flags_for(flags: u32) -> u32 {
    use rw_core::geometry::{flags as g, lock as l};
    let mut out = 0;
    if flags & g::POSITIONS != 0 {
        out |= l::VERTICES;
    }
    if flags & g::NORMALS != 0 {
        out |= l::NORMALS;
    }
    if flags & g::PRELIT != 0 {
        out |= l::PRELIGHT;
    }
    if flags & g::TEXTURED != 0 {
        out |= l::TEXCOORDS1;
    }
    out
}
