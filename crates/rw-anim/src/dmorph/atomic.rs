//! The atomic side of RpDMorph (`rpDMorphAtomicData`, not streamed): the requested
//! contribution values, the animation interpolator and its loop callback, and whether
//! `RpDMorphAtomicInitialize` hooked the atomic's rendering — with the `RpDMorphAtomic…` API
//! and the render-time vertex update ([`atomic_build`]).

use std::fmt;
use std::sync::Arc;

use rw_core::atomic::Atomic;
use rw_core::error::{Error, Result};
use rw_core::geometry::Geometry;

use super::anim::DMorphAnimation;
use super::geometry::{geometry_apply_dmorph_values, geometry_get_num_dmorph_targets};
use super::interp::DMorphInterpolator;
use super::DMORPH_PLUGIN_ID;

/// `RpAtomicCallBack` for the DMorph loop callback (`RpDMorphAtomicSetAnimLoopCallBack`): called
/// with the atomic at most once per AddTime that looped (R-DM-19). Callback data is what the
/// closure captures; the return value of RenderWare's callback is ignored, so there is none.
pub type LoopCallback = Arc<dyn Fn(&mut Atomic) + Send + Sync>;

/// `rpDMorphAtomicData`, kept in the atomic's plugin data under 0x122 (it writes nothing).
#[derive(Default)]
pub struct DMorphAtomic {
    pub(crate) values: Vec<f32>,
    pub(crate) interpolator: Option<DMorphInterpolator>,
    pub(crate) loop_callback: Option<LoopCallback>,
    /// Whether `RpDMorphAtomicInitialize` ran (the render callback is hooked).
    pub(crate) initialized: bool,
    /// A 0x122 chunk found in an atomic (RenderWare writes none), kept verbatim.
    pub(crate) legacy: Option<Vec<u8>>,
}

impl DMorphAtomic {
    pub(crate) fn with_legacy(b: Vec<u8>) -> DMorphAtomic {
        DMorphAtomic {
            legacy: Some(b),
            ..DMorphAtomic::default()
        }
    }

    /// The contribution values (`RpDMorphAtomicGetDMorphValues` without resizing).
    pub fn values(&self) -> &[f32] {
        &self.values
    }

    /// The interpolator, if an animation is set.
    pub fn interpolator(&self) -> Option<&DMorphInterpolator> {
        self.interpolator.as_ref()
    }
}

impl Clone for DMorphAtomic {
    /// The atomic copy callback (R-DM-24): values and the render hook are copied; the
    /// animation, its interpolator and the loop callback are not.
    fn clone(&self) -> Self {
        DMorphAtomic {
            values: self.values.clone(),
            interpolator: None,
            loop_callback: None,
            initialized: self.initialized,
            legacy: self.legacy.clone(),
        }
    }
}

impl fmt::Debug for DMorphAtomic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("DMorphAtomic")
            .field("values", &self.values)
            .field("interpolator", &self.interpolator)
            .field("loop_callback", &self.loop_callback.as_ref().map(|_| "set"))
            .field("initialized", &self.initialized)
            .field("legacy", &self.legacy.as_ref().map(Vec::len))
            .finish()
    }
}

fn state(atomic: &Atomic) -> Option<&DMorphAtomic> {
    atomic.extension.get::<DMorphAtomic>()
}

fn state_mut(atomic: &mut Atomic) -> &mut DMorphAtomic {
    if atomic.extension.get::<DMorphAtomic>().is_none() {
        atomic
            .extension
            .set(DMORPH_PLUGIN_ID, Box::new(DMorphAtomic::default()));
    }
    atomic
        .extension
        .get_mut::<DMorphAtomic>()
        .expect("DMorph atomic data was just set")
}

fn interp_mut<'a>(
    atomic: &'a mut Atomic,
    what: &str,
) -> Result<(&'a mut DMorphInterpolator, &'a mut Vec<f32>)> {
    let s = state_mut(atomic);
    match s.interpolator.as_mut() {
        Some(i) => Ok((i, &mut s.values)),
        None => Err(Error::usage(format!(
            "{what}: the atomic has no DMorph animation"
        ))),
    }
}

/// `RpDMorphAtomicInitialize`: hooks the atomic's rendering so that [`atomic_build`] applies
/// its values; without it the atomic stays rigid (R-DM-11). Atomics read from a stream with
/// the plugin attached are initialised automatically.
pub fn atomic_initialize(atomic: &mut Atomic) {
    state_mut(atomic).initialized = true;
}

/// Whether `RpDMorphAtomicInitialize` ran for the atomic (or it was stream-loaded).
pub fn atomic_is_initialized(atomic: &Atomic) -> bool {
    state(atomic).is_some_and(|s| s.initialized)
}

/// `RpDMorphAtomicGetDMorphValues`: one contribution per target of `geometry` (the atomic's),
/// created zero-filled on first use (R-DM-10); any real value is allowed, negative included.
pub fn atomic_get_dmorph_values<'a>(atomic: &'a mut Atomic, geometry: &Geometry) -> &'a mut [f32] {
    let n = geometry_get_num_dmorph_targets(geometry);
    let s = state_mut(atomic);
    s.values.resize(n, 0.0);
    &mut s.values
}

/// `RpDMorphAtomicSetAnimation(atomic, anim)` (R-DM-17): starts `animation` on the atomic
/// (values set from the frames, 0 for targets without a sequence), or with `None` removes it.
/// The atomic's geometry must have DMorph targets.
pub fn atomic_set_animation(
    atomic: &mut Atomic,
    geometry: &Geometry,
    animation: Option<Arc<DMorphAnimation>>,
) -> Result<()> {
    let n = geometry_get_num_dmorph_targets(geometry);
    let s = state_mut(atomic);
    match animation {
        None => s.interpolator = None,
        Some(a) => {
            if n == 0 {
                return Err(Error::usage(
                    "RpDMorphAtomicSetAnimation: the atomic's geometry has no DMorph targets",
                ));
            }
            s.values.resize(n, 0.0);
            s.interpolator = Some(DMorphInterpolator::new(a, &mut s.values));
        }
    }
    Ok(())
}

/// `RpDMorphAtomicGetAnimation`.
pub fn atomic_get_animation(atomic: &Atomic) -> Option<&Arc<DMorphAnimation>> {
    state(atomic)?.interpolator.as_ref().map(|i| i.animation())
}

/// `RpDMorphAtomicAddTime(atomic, dt)` (R-DM-18, R-DM-19): advances the animation, then calls
/// the loop callback once if any target looped. Needs an animation; `dt` finite and ≥ 0. An
/// AddTime made by the callback itself does not call it again.
pub fn atomic_add_time(atomic: &mut Atomic, dt: f32) -> Result<()> {
    let (interp, values) = interp_mut(atomic, "RpDMorphAtomicAddTime")?;
    let looped = interp.add_time(dt, values)?;
    if looped {
        // The callback is taken out while it runs, so an AddTime it makes on the atomic cannot
        // call it again (no unbounded recursion); it is put back unless it installed another.
        if let Some(cb) = state_mut(atomic).loop_callback.take() {
            cb(atomic);
            let slot = &mut state_mut(atomic).loop_callback;
            if slot.is_none() {
                *slot = Some(cb);
            }
        }
    }
    Ok(())
}

/// `RpDMorphAtomicGetAnimTime`: the total time added (R-DM-20); `None` without an animation.
pub fn atomic_get_anim_time(atomic: &Atomic) -> Option<f32> {
    Some(state(atomic)?.interpolator.as_ref()?.anim_time())
}

/// `RpDMorphAtomicSetAnimLoopCallBack(atomic, cb, data)`: the callback (closure data included)
/// for loops; `None` removes it. There is no default (R-DM-19).
pub fn atomic_set_anim_loop_callback(atomic: &mut Atomic, cb: Option<LoopCallback>) {
    state_mut(atomic).loop_callback = cb;
}

/// `RpDMorphAtomicGetAnimLoopCallBack`.
pub fn atomic_get_anim_loop_callback(atomic: &Atomic) -> Option<LoopCallback> {
    state(atomic)?.loop_callback.clone()
}

/// `RpDMorphAtomicSetAnimFrame(atomic, target, frame)` (R-DM-23).
pub fn atomic_set_anim_frame(atomic: &mut Atomic, target: usize, frame: u32) -> Result<()> {
    let (interp, values) = interp_mut(atomic, "RpDMorphAtomicSetAnimFrame")?;
    interp.set_frame(target, frame, values)
}

/// `RpDMorphAtomicGetAnimFrame`: NULLFRAME when the target is disconnected; `None` without an
/// animation or for a target past the geometry's.
pub fn atomic_get_anim_frame(atomic: &Atomic, target: usize) -> Option<u32> {
    state(atomic)?.interpolator.as_ref()?.frame(target)
}

/// `RpDMorphAtomicSetAnimFrameTime(atomic, target, t)` (R-DM-23).
pub fn atomic_set_anim_frame_time(atomic: &mut Atomic, target: usize, t: f32) -> Result<()> {
    let (interp, values) = interp_mut(atomic, "RpDMorphAtomicSetAnimFrameTime")?;
    interp.set_frame_time(target, t, values)
}

/// `RpDMorphAtomicGetAnimFrameTime`.
pub fn atomic_get_anim_frame_time(atomic: &Atomic, target: usize) -> Option<f32> {
    state(atomic)?.interpolator.as_ref()?.frame_time(target)
}

/// The vertex update of the render callback `RpDMorphAtomicInitialize` installs (R-DM-12):
/// applies the atomic's values to `geometry` (the atomic's), in place, moving each changed
/// target's contribution by the difference to the geometry's applied values. Returns `false`
/// (and changes nothing) when the atomic was not initialised (R-DM-11) or the geometry has no
/// DMorph targets.
pub fn atomic_build(atomic: &Atomic, geometry: &mut Geometry) -> Result<bool> {
    let Some(s) = state(atomic).filter(|s| s.initialized) else {
        return Ok(false);
    };
    if geometry_get_num_dmorph_targets(geometry) == 0 {
        return Ok(false);
    }
    geometry_apply_dmorph_values(geometry, &s.values)?;
    Ok(true)
}

/// [`atomic_build`] for atomic `index` of a clump, with its geometry from the clump's geometry
/// list (or carried inline by pre-3.4 streams). `Ok(false)` when nothing was applied.
pub fn clump_atomic_build(clump: &mut rw_core::clump::Clump, index: usize) -> Result<bool> {
    let rw_core::clump::Clump {
        atomics,
        geometry_list,
        ..
    } = clump;
    let n = atomics.len();
    let a = atomics
        .get_mut(index)
        .ok_or_else(|| Error::usage(format!("atomic {index} of {n}")))?;
    let gi = a.geometry;
    let geometry = match a.inline_geometry.take() {
        Some(mut g) => {
            let r = atomic_build(a, &mut g);
            a.inline_geometry = Some(g);
            return r;
        }
        None => usize::try_from(gi)
            .ok()
            .and_then(|gi| geometry_list.as_mut()?.geometries.get_mut(gi))
            .ok_or_else(|| Error::usage(format!("atomic {index}: no geometry {gi}")))?,
    };
    atomic_build(a, geometry)
}
