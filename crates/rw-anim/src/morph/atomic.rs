//! The atomic side of RpMorph: which interpolator an atomic plays and how far into it
//! (`RpMorphAtomicSetCurrentInterpolator`, `…GetCurrentInterpolator`, `…SetTime`,
//! `…AddTime`), written through to the atomic's core `RpInterpolator`.
//!
//! The per-atomic functions take the atomic and its geometry (the one `Atomic::geometry`
//! refers to); the `clump_atomic_…` ones look the geometry up in a clump.

use rw_core::atomic::Atomic;
use rw_core::clump::Clump;
use rw_core::error::{Error, Result};
use rw_core::geometry::Geometry;

use super::geometry::geometry_morph;
use super::{MorphAtomic, MorphInterpolator, MORPH_PLUGIN_ID};

/// The most callback calls one `RpMorphAtomicAddTime` makes: a step past that many
/// interpolator ends is an error (and changes nothing), so that no time step, however
/// large, and no callback, however wrong, keeps the call from returning.
pub const MAX_CALLBACKS_PER_ADD_TIME: usize = 1_000_000;

/// The RpMorph state of an atomic, if it was ever set.
pub fn atomic_morph(atomic: &Atomic) -> Option<&MorphAtomic> {
    atomic.extension.get::<MorphAtomic>()
}

fn state_mut(atomic: &mut Atomic) -> &mut MorphAtomic {
    if atomic.extension.get::<MorphAtomic>().is_none() {
        atomic
            .extension
            .set(MORPH_PLUGIN_ID, Box::new(MorphAtomic::default()));
    }
    atomic
        .extension
        .get_mut::<MorphAtomic>()
        .expect("morph state was just set")
}

/// Writes an interpolator and a value into the atomic's `RpInterpolator` (start, end,
/// scale = duration, value; each setter marks the instance and sphere dirty).
fn apply(atomic: &mut Atomic, ip: &MorphInterpolator, value: f32) {
    let core = &mut atomic.interpolator;
    core.set_start_morph_target(ip.start_morph_target);
    core.set_end_morph_target(ip.end_morph_target);
    core.scale = ip.time;
    core.set_value(value);
}

/// `RpMorphAtomicSetCurrentInterpolator` (R-MO-5): the atomic plays interpolator `i` of
/// `geometry` (its geometry); its `RpInterpolator` gets the interpolator's targets and
/// duration and value 0. The atomic's position is **not** changed: the next
/// [`atomic_set_time`] or [`atomic_add_time`] sets it (a callback relies on this: the
/// position it returns becomes the value). Errors: no morph interpolators, `i` out of range.
pub fn atomic_set_current_interpolator(
    atomic: &mut Atomic,
    geometry: &Geometry,
    i: usize,
) -> Result<()> {
    let m = geometry_morph(geometry)
        .ok_or_else(|| Error::usage("RpMorphAtomicSetCurrentInterpolator: no interpolators"))?;
    let ip = *m.interpolators.get(i).ok_or_else(|| {
        Error::usage(format!(
            "RpMorphAtomicSetCurrentInterpolator: interpolator {i} out of range (0..{})",
            m.interpolators.len()
        ))
    })?;
    let g = atomic.geometry;
    let s = state_mut(atomic);
    s.current = Some(i);
    s.last_geometry = Some(g);
    apply(atomic, &ip, 0.0);
    Ok(())
}

/// `RpMorphAtomicGetCurrentInterpolator`: the index of the interpolator the atomic plays,
/// `None` (RenderWare: −1) before any was set or after its geometry was swapped.
pub fn atomic_get_current_interpolator(atomic: &Atomic) -> Option<usize> {
    let s = atomic_morph(atomic)?;
    if s.last_geometry == Some(atomic.geometry) {
        s.current
    } else {
        None
    }
}

/// Lazy initialisation (R-MO-6): a fresh or re-geometried atomic starts at interpolator 0.
/// Returns the current interpolator, or `None` when the geometry has none.
fn bind(atomic: &mut Atomic, geometry: &Geometry) -> Result<Option<usize>> {
    let n = geometry_morph(geometry).map_or(0, |m| m.interpolators.len());
    if n == 0 {
        return Ok(None);
    }
    let g = atomic.geometry;
    let s = state_mut(atomic);
    if s.last_geometry != Some(g) || s.current.is_none() {
        s.current = Some(0);
        s.last_geometry = Some(g);
    }
    let cur = s.current.unwrap_or(0);
    if cur >= n {
        return Err(Error::usage(format!(
            "morph: current interpolator {cur} out of range (0..{n})"
        )));
    }
    Ok(Some(cur))
}

/// `RpMorphAtomicSetTime` (R-MO-6): sets the time inside the current interpolator
/// (interpolator 0 for an atomic that has none yet) and writes it to the atomic's
/// `RpInterpolator`. `time` must be within `0 ..= duration` (an error otherwise, NaN too,
/// and nothing changes). Nothing happens when the geometry has no interpolators.
pub fn atomic_set_time(atomic: &mut Atomic, geometry: &Geometry, time: f32) -> Result<()> {
    let before = Saved::of(atomic);
    let Some(cur) = bind(atomic, geometry)? else {
        return Ok(());
    };
    let ip = geometry_morph(geometry).expect("bound").interpolators[cur];
    if !(0.0..=ip.time).contains(&time) {
        before.restore(atomic);
        return Err(Error::usage(format!(
            "RpMorphAtomicSetTime: time {time} outside 0..={} of interpolator {cur}",
            ip.time
        )));
    }
    state_mut(atomic).position = time;
    apply(atomic, &ip, time);
    Ok(())
}

/// The default `RpMorphGeometryCallBack` (R-MO-8): the overflow `position − duration`
/// (at least 0) carried into the current interpolator's `next`.
pub fn default_callback(atomic: &mut Atomic, geometry: &Geometry, position: f32) -> f32 {
    let Some(m) = geometry_morph(geometry) else {
        return position;
    };
    let Some(cur) = atomic_morph(atomic).and_then(|s| s.current) else {
        return position;
    };
    let Some(ip) = m.interpolators.get(cur) else {
        return position;
    };
    let next = ip.next;
    let pos = (position - ip.time).max(0.0);
    state_mut(atomic).current = Some(next);
    pos
}

/// What `AddTime` restores on an error.
struct Saved {
    morph: Option<MorphAtomic>,
    core: rw_core::atomic::Interpolator,
}

impl Saved {
    fn of(atomic: &Atomic) -> Saved {
        Saved {
            morph: atomic_morph(atomic).cloned(),
            core: atomic.interpolator,
        }
    }

    fn restore(self, atomic: &mut Atomic) {
        match self.morph {
            Some(m) => *state_mut(atomic) = m,
            None => {
                atomic.extension.remove(MORPH_PLUGIN_ID);
            }
        }
        atomic.interpolator = self.core;
    }
}

/// `RpMorphAtomicAddTime` (R-MO-7): advances the atomic by `dt` seconds. While the position
/// is past the current interpolator's duration (strictly: at exactly the duration the
/// interpolator is kept, fraction 1) the geometry's callback ([`default_callback`] unless one
/// was set) returns the new position and picks the next interpolator. Then the atomic's
/// `RpInterpolator` gets the current targets, scale = duration and value = position.
/// A negative `dt` moves back inside the current interpolator only (as in RenderWare; the
/// value may go below 0). Nothing happens when the geometry has no interpolators.
///
/// Errors, after which the atomic is as it was before the call: `dt` not finite; a callback
/// returning NaN or choosing an interpolator out of range; a callback that makes no progress
/// (the position does not drop over more consecutive calls than there are interpolators,
/// e.g. on a zero-duration interpolator left unset after `CreateInterpolators`); more than
/// [`MAX_CALLBACKS_PER_ADD_TIME`] calls.
pub fn atomic_add_time(atomic: &mut Atomic, geometry: &Geometry, dt: f32) -> Result<()> {
    if !dt.is_finite() {
        return Err(Error::usage(format!(
            "RpMorphAtomicAddTime: time step {dt} is not finite"
        )));
    }
    let saved = Saved::of(atomic);
    match add_time(atomic, geometry, dt) {
        Ok(()) => Ok(()),
        Err(e) => {
            saved.restore(atomic);
            Err(e)
        }
    }
}

fn add_time(atomic: &mut Atomic, geometry: &Geometry, dt: f32) -> Result<()> {
    let Some(_) = bind(atomic, geometry)? else {
        return Ok(());
    };
    let m = geometry_morph(geometry).expect("bound");
    let n = m.interpolators.len();
    let callback = m.callback.clone();
    let mut position = state_mut(atomic).position + dt;
    let mut calls = 0usize;
    let mut stalled = 0usize;
    let current = |atomic: &Atomic| -> Result<MorphInterpolator> {
        let cur = atomic_morph(atomic).and_then(|s| s.current).unwrap_or(0);
        m.interpolators.get(cur).copied().ok_or_else(|| {
            Error::usage(format!(
                "RpMorphAtomicAddTime: the callback chose interpolator {cur} out of range \
                 (0..{n})"
            ))
        })
    };
    let mut ip = current(atomic)?;
    while position > ip.time {
        calls += 1;
        if calls > MAX_CALLBACKS_PER_ADD_TIME {
            return Err(Error::usage(format!(
                "RpMorphAtomicAddTime: more than {MAX_CALLBACKS_PER_ADD_TIME} interpolator \
                 ends in one step"
            )));
        }
        state_mut(atomic).position = position;
        let new = match &callback {
            Some(cb) => cb.call(atomic, geometry, position),
            None => default_callback(atomic, geometry, position),
        };
        if new.is_nan() {
            return Err(Error::usage(
                "RpMorphAtomicAddTime: the callback returned NaN",
            ));
        }
        if new < position {
            stalled = 0;
        } else {
            stalled += 1;
            if stalled > n {
                return Err(Error::usage(format!(
                    "RpMorphAtomicAddTime: the callback makes no progress (position {new} \
                     after {stalled} calls)"
                )));
            }
        }
        position = new;
        ip = current(atomic)?;
    }
    let s = state_mut(atomic);
    s.position = position;
    if s.current.is_none() {
        s.current = Some(0);
    }
    apply(atomic, &ip, position);
    Ok(())
}

/// The atomic `i` of a clump and its geometry (inline or from the geometry list), as a split
/// borrow, for `f`.
fn with_atomic<T>(
    clump: &mut Clump,
    i: usize,
    f: impl FnOnce(&mut Atomic, &Geometry) -> Result<T>,
) -> Result<T> {
    let n = clump.atomics.len();
    let Clump {
        atomics,
        geometry_list,
        ..
    } = clump;
    let atomic = atomics
        .get_mut(i)
        .ok_or_else(|| Error::usage(format!("atomic {i} out of range (0..{n})")))?;
    if let Some(g) = atomic.inline_geometry.take() {
        let r = f(atomic, &g);
        atomic.inline_geometry = Some(g);
        return r;
    }
    let gi = atomic.geometry;
    let g = usize::try_from(gi)
        .ok()
        .and_then(|gi| geometry_list.as_ref()?.geometries.get(gi))
        .ok_or_else(|| Error::usage(format!("atomic {i} has no geometry ({gi})")))?;
    f(atomic, g)
}

/// [`atomic_set_current_interpolator`] for atomic `i` of a clump.
pub fn clump_atomic_set_current_interpolator(
    clump: &mut Clump,
    i: usize,
    interpolator: usize,
) -> Result<()> {
    with_atomic(clump, i, |a, g| {
        atomic_set_current_interpolator(a, g, interpolator)
    })
}

/// [`atomic_get_current_interpolator`] for atomic `i` of a clump (`None` for no atomic `i`).
pub fn clump_atomic_get_current_interpolator(clump: &Clump, i: usize) -> Option<usize> {
    atomic_get_current_interpolator(clump.atomics.get(i)?)
}

/// `RpMorphAtomicGetInterpolator(atomic, n)` (the legacy macro): interpolator `n` of the
/// geometry of atomic `i` of a clump.
pub fn clump_atomic_get_interpolator(
    clump: &Clump,
    i: usize,
    n: usize,
) -> Option<&MorphInterpolator> {
    super::geometry_get_interpolator(clump.atomic_geometry(i)?, n)
}

/// [`atomic_set_time`] for atomic `i` of a clump.
pub fn clump_atomic_set_time(clump: &mut Clump, i: usize, time: f32) -> Result<()> {
    with_atomic(clump, i, |a, g| atomic_set_time(a, g, time))
}

/// [`atomic_add_time`] for atomic `i` of a clump.
pub fn clump_atomic_add_time(clump: &mut Clump, i: usize, dt: f32) -> Result<()> {
    with_atomic(clump, i, |a, g| atomic_add_time(a, g, dt))
}

/// `RpClumpForAllAtomics` with `RpMorphAtomicAddTime`, as the morph example updates its
/// clump each frame: every atomic with morph interpolators advances by `dt` (the others are
/// left alone). Stops at the first error.
pub fn clump_add_time(clump: &mut Clump, dt: f32) -> Result<()> {
    for i in 0..clump.atomics.len() {
        if clump
            .atomic_geometry(i)
            .is_some_and(|g| geometry_morph(g).is_some())
        {
            clump_atomic_add_time(clump, i, dt)?;
        }
    }
    Ok(())
}
