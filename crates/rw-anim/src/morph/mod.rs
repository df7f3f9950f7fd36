//! RpMorph (User Guide Volume II, chapter 20): morph-target animation. A geometry carries an
//! array of morph interpolators (start target, end target, duration, next); an atomic plays
//! them one after another, and its core `RpInterpolator` tells the renderer which two morph
//! targets to blend and how far (`v = S + (E − S)·value/scale`, R-MO-10).
//!
//! * [`MorphGeometry`] is the geometry extension (`RpMorphGeometryAnim`), streamed as the
//!   geometry plugin chunk 0x105 ([`stream`]); [`attach`] is `RpMorphPluginAttach`.
//! * [`MorphAtomic`] is the atomic extension (`RpMorphAtomicAnim`, not streamed): the current
//!   interpolator and position of one atomic ([`atomic_add_time`] and friends).
//! * [`morph_vertices`] is the data-oriented job that blends two targets' positions or
//!   normals; [`interpolated_vertices`] runs it for an atomic's interpolator.
//!
//! Where RenderWare asserts, hangs or reads out of bounds, these functions return errors
//! instead: see `docs/DECISIONS.md`, "RpMorph".

mod atomic;
mod geometry;
mod job;
pub mod stream;

use std::fmt;
use std::sync::Arc;

use rw_core::atomic::Atomic;
use rw_core::geometry::Geometry;

pub use atomic::{
    atomic_add_time, atomic_get_current_interpolator, atomic_morph,
    atomic_set_current_interpolator, atomic_set_time, clump_add_time, clump_atomic_add_time,
    clump_atomic_get_current_interpolator, clump_atomic_get_interpolator,
    clump_atomic_set_current_interpolator, clump_atomic_set_time, default_callback,
    MAX_CALLBACKS_PER_ADD_TIME,
};
pub use geometry::{
    geometry_create_example_interpolators, geometry_create_interpolators, geometry_get_callback,
    geometry_get_interpolator, geometry_get_num_interpolators, geometry_morph,
    geometry_set_callback, geometry_set_interpolator, geometry_set_next_interpolator,
};
pub use job::{interpolated_vertices, morph_vertices, MorphedVertices};
pub use stream::{attach, MorphAtomicCodec, MorphGeometryCodec};

/// `rwID_MORPHPLUGIN`: the plugin ID of RpMorph (geometry extension chunk 0x105; the atomic
/// extension has the same ID and no stream data).
pub const MORPH_PLUGIN_ID: u32 = 0x105;

/// `RpMorphInterpolator`: one step of a morph sequence — blend from `start_morph_target` to
/// `end_morph_target` over `time` seconds, then continue with interpolator `next`.
///
/// Target indices are `RwInt16` in RenderWare (`RwInt32` on disk); here they are
/// `0..=i16::MAX`. `recipTime` is not stored: [`MorphInterpolator::recip_time`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MorphInterpolator {
    /// `flags`: 0 when set by `RpMorphGeometrySetInterpolator`; streamed as read.
    pub flags: i32,
    /// `startMorphTarget`: index of the start morph target.
    pub start_morph_target: u16,
    /// `endMorphTarget`: index of the end morph target.
    pub end_morph_target: u16,
    /// `time`: the duration in seconds (the atomic's `RpInterpolator` scale). 0 in an
    /// interpolator created but not yet set.
    pub time: f32,
    /// `next`: index of the interpolator that follows (always `< numInterpolators`).
    pub next: usize,
}

impl MorphInterpolator {
    /// A zeroed interpolator, as `RpMorphGeometryCreateInterpolators` allocates them.
    pub const ZERO: MorphInterpolator = MorphInterpolator {
        flags: 0,
        start_morph_target: 0,
        end_morph_target: 0,
        time: 0.0,
        next: 0,
    };

    /// `recipTime`: `1 / time` (recomputed, as RenderWare does on read).
    pub fn recip_time(&self) -> f32 {
        1.0 / self.time
    }
}

/// `RpMorphGeometryCallBack`: called by `RpMorphAtomicAddTime` whenever the atomic's position
/// runs past the current interpolator's duration, with the atomic, its geometry and the
/// overflowed position; it returns the new position, normally after choosing another
/// interpolator (with [`atomic_set_current_interpolator`]). The default is
/// [`default_callback`].
#[derive(Clone)]
pub struct MorphCallback(Arc<CallbackFn>);

/// The function type of an `RpMorphGeometryCallBack`: `(atomic, geometry, position) -> new
/// position`.
pub type CallbackFn = dyn Fn(&mut Atomic, &Geometry, f32) -> f32 + Send + Sync;

impl MorphCallback {
    /// Wraps a callback function.
    pub fn new(f: impl Fn(&mut Atomic, &Geometry, f32) -> f32 + Send + Sync + 'static) -> Self {
        MorphCallback(Arc::new(f))
    }

    /// Calls the callback.
    pub fn call(&self, atomic: &mut Atomic, geometry: &Geometry, position: f32) -> f32 {
        (self.0)(atomic, geometry, position)
    }

    /// Whether two callbacks are the same function object.
    pub fn ptr_eq(&self, other: &MorphCallback) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }
}

impl fmt::Debug for MorphCallback {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("MorphCallback(..)")
    }
}

/// `RpMorphGeometryAnim`: the RpMorph extension of a geometry — its interpolators and the
/// callback run at the end of each one. Cloning a geometry copies both (R-MO-13; `next` is
/// an index, so the copy's sequence stays inside the copy).
#[derive(Debug, Clone, Default)]
pub struct MorphGeometry {
    /// `allInterps`.
    pub(crate) interpolators: Vec<MorphInterpolator>,
    /// `fpAnimCntrlCB`: `None` is the default callback.
    pub(crate) callback: Option<MorphCallback>,
}

impl MorphGeometry {
    /// The interpolators (`allInterps`, `numInterpolators` long).
    pub fn interpolators(&self) -> &[MorphInterpolator] {
        &self.interpolators
    }

    /// Interpolators from a list, checked: every `next < len`, target indices within
    /// `num_targets` and durations finite and positive (as `RpMorphGeometrySetInterpolator`
    /// requires).
    pub fn from_interpolators(
        interpolators: Vec<MorphInterpolator>,
        num_targets: usize,
    ) -> rw_core::error::Result<MorphGeometry> {
        let n = interpolators.len();
        for (i, ip) in interpolators.iter().enumerate() {
            geometry::check_interpolator(
                i,
                ip.start_morph_target,
                ip.end_morph_target,
                ip.time,
                num_targets,
            )?;
            if ip.next >= n {
                return Err(rw_core::error::Error::usage(format!(
                    "morph interpolator {i}: next {} out of range (0..{n})",
                    ip.next
                )));
            }
        }
        Ok(MorphGeometry {
            interpolators,
            callback: None,
        })
    }
}

/// `RpMorphAtomicAnim`: the RpMorph extension of an atomic (not streamed, R-MO-15) — which
/// interpolator it plays, how far into it, and for which geometry.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MorphAtomic {
    /// `interp`: the current interpolator's index.
    pub(crate) current: Option<usize>,
    /// `position`: the time inside the current interpolator.
    pub(crate) position: f32,
    /// `lastGeom`: the atomic's geometry reference (`Atomic::geometry`) when the state was
    /// set; a different one means the geometry was swapped and playback restarts.
    pub(crate) last_geometry: Option<i32>,
    /// Bytes of a 0x105 chunk found in an atomic's extension (RenderWare writes none), kept
    /// and written back.
    pub(crate) stray: Vec<u8>,
}

impl MorphAtomic {
    /// The current interpolator's index (`interp`), if any.
    pub fn current(&self) -> Option<usize> {
        self.current
    }

    /// The time inside the current interpolator (`position`).
    pub fn position(&self) -> f32 {
        self.position
    }
}
