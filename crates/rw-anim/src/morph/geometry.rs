//! The geometry side of RpMorph: creating, setting and reading a geometry's interpolators
//! and its callback (`RpMorphGeometry…`).

use rw_core::error::{Error, Result};
use rw_core::geometry::Geometry;

use super::{MorphCallback, MorphGeometry, MorphInterpolator, MORPH_PLUGIN_ID};

/// Checks the fields `RpMorphGeometrySetInterpolator` takes: target indices inside the
/// geometry's `num_targets` morph targets (and `RwInt16`), a finite duration above zero
/// (a zero one would make `recipTime` infinite and `RpMorphAtomicAddTime` loop forever).
pub(crate) fn check_interpolator(
    i: usize,
    start: u16,
    end: u16,
    time: f32,
    num_targets: usize,
) -> Result<()> {
    for (what, t) in [("start", start), ("end", end)] {
        if usize::from(t) >= num_targets || t > i16::MAX as u16 {
            return Err(Error::usage(format!(
                "morph interpolator {i}: {what} target {t} out of range (the geometry has \
                 {num_targets} morph targets)"
            )));
        }
    }
    if !(time.is_finite() && time > 0.0) {
        return Err(Error::usage(format!(
            "morph interpolator {i}: duration {time} (must be finite and above 0)"
        )));
    }
    Ok(())
}

/// The RpMorph extension of a geometry, if it has one (read from a 0x105 chunk or made by
/// [`geometry_create_interpolators`]).
pub fn geometry_morph(geometry: &Geometry) -> Option<&MorphGeometry> {
    geometry.extension.get::<MorphGeometry>()
}

fn morph_mut(geometry: &mut Geometry) -> Result<&mut MorphGeometry> {
    geometry
        .extension
        .get_mut::<MorphGeometry>()
        .ok_or_else(|| Error::usage("the geometry has no morph interpolators"))
}

/// `RpMorphGeometryCreateInterpolators`: discards the geometry's interpolators (R-MO-3) and
/// allocates `num` zeroed ones (the callback is kept). `num` must be above 0.
pub fn geometry_create_interpolators(geometry: &mut Geometry, num: usize) -> Result<()> {
    if num == 0 {
        return Err(Error::usage(
            "RpMorphGeometryCreateInterpolators: at least one interpolator",
        ));
    }
    if num > i32::MAX as usize / 20 {
        return Err(Error::usage(format!(
            "RpMorphGeometryCreateInterpolators: {num} interpolators do not fit a stream"
        )));
    }
    let callback = geometry_morph(geometry).and_then(|m| m.callback.clone());
    geometry.extension.set(
        MORPH_PLUGIN_ID,
        Box::new(MorphGeometry {
            interpolators: vec![MorphInterpolator::ZERO; num],
            callback,
        }),
    );
    Ok(())
}

/// `RpMorphGeometrySetInterpolator`: interpolator `i` blends `start` to `end` over `time`
/// seconds, flags 0, and is followed by `i + 1`, or by 0 when it is the last (R-MO-4).
/// Errors: `i` out of range, a target index past the geometry's morph targets, a duration
/// not finite and above 0.
pub fn geometry_set_interpolator(
    geometry: &mut Geometry,
    i: usize,
    start: u16,
    end: u16,
    time: f32,
) -> Result<()> {
    let targets = geometry.morph_targets.len();
    check_interpolator(i, start, end, time, targets)?;
    let m = morph_mut(geometry)?;
    let n = m.interpolators.len();
    let ip = m
        .interpolators
        .get_mut(i)
        .ok_or_else(|| Error::usage(format!("morph interpolator {i} out of range (0..{n})")))?;
    *ip = MorphInterpolator {
        flags: 0,
        start_morph_target: start,
        end_morph_target: end,
        time,
        next: if i + 1 == n { 0 } else { i + 1 },
    };
    Ok(())
}

/// `RpMorphGeometrySetNextInterpolator`: interpolator `i` is followed by `next`. Both must be
/// in range.
pub fn geometry_set_next_interpolator(
    geometry: &mut Geometry,
    i: usize,
    next: usize,
) -> Result<()> {
    let m = morph_mut(geometry)?;
    let n = m.interpolators.len();
    if next >= n {
        return Err(Error::usage(format!(
            "morph interpolator {i}: next {next} out of range (0..{n})"
        )));
    }
    let ip = m
        .interpolators
        .get_mut(i)
        .ok_or_else(|| Error::usage(format!("morph interpolator {i} out of range (0..{n})")))?;
    ip.next = next;
    Ok(())
}

/// `RpMorphGeometryGetInterpolator`: interpolator `i`, `None` when out of range (or when the
/// geometry has no morph interpolators).
pub fn geometry_get_interpolator(geometry: &Geometry, i: usize) -> Option<&MorphInterpolator> {
    geometry_morph(geometry)?.interpolators.get(i)
}

/// `RpMorphGeometryGetNumInterpolators` (the extension's `numInterpolators`): 0 without one.
pub fn geometry_get_num_interpolators(geometry: &Geometry) -> usize {
    geometry_morph(geometry).map_or(0, |m| m.interpolators.len())
}

/// `RpMorphGeometrySetCallBack`: the callback run at the end of each interpolator. Errors
/// when the geometry has no morph interpolators yet.
pub fn geometry_set_callback(geometry: &mut Geometry, callback: MorphCallback) -> Result<()> {
    morph_mut(geometry)?.callback = Some(callback);
    Ok(())
}

/// `RpMorphGeometryGetCallBack`: the custom callback, `None` for the default one
/// ([`super::default_callback`]) or without morph interpolators.
pub fn geometry_get_callback(geometry: &Geometry) -> Option<MorphCallback> {
    geometry_morph(geometry)?.callback.clone()
}

/// The morph example's interpolators (`examples/morph`, spec §5.2) on a geometry of `n ≥ 2`
/// morph targets that has none: for i = 1..n−1, interpolator `2(i−1)` goes 0 → i over i/2 s
/// and `2(i−1)+1` goes i → 0 over (i+1)/2 s, so the globe goes 0→1→0→2→0→3→0. A geometry
/// with fewer targets or with interpolators already is left alone.
pub fn geometry_create_example_interpolators(g: &mut Geometry) -> Result<()> {
    let n = g.morph_targets.len();
    if n < 2 || geometry_get_num_interpolators(g) > 0 {
        return Ok(());
    }
    geometry_create_interpolators(g, (n - 1) * 2)?;
    for i in 1..n {
        let t = u16::try_from(i)
            .map_err(|_| Error::usage(format!("{n} morph targets: too many for interpolators")))?;
        let k = 2 * (i - 1);
        geometry_set_interpolator(g, k, 0, t, i as f32 / 2.0)?;
        geometry_set_interpolator(g, k + 1, t, 0, (i + 1) as f32 / 2.0)?;
    }
    Ok(())
}
