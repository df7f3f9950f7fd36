//! RtPick (User Guide Volume II, ch. 27; spec ch27-29 §2.3, §3.12): pixel rays and picking
//! atomics by bounding sphere and by triangles.

use std::ops::ControlFlow;

use rw_core::frustum::{frustum_corners, CameraView};
use rw_core::types::{RwMatrix, V2d};
use rw_core::world_walk::WorldWalk;

use crate::collision::{
    world_for_all_atomic_intersections, CollisionError, Intersection, Line, Result, WorldAtomic,
};

/// `RwCameraCalcPixelRay` (R-PICK-1): the line through `pixel` from the near to the far
/// clip plane, in world space. `(0, 0)` is the raster's top-left, `(width, height)` its
/// bottom-right; no half-pixel offset, no clamping. The camera is `ltm` + `view`.
pub fn camera_calc_pixel_ray(
    ltm: &RwMatrix,
    view: &CameraView,
    raster: (u32, u32),
    pixel: V2d,
) -> Result<Line> {
    view.validate().map_err(|e| CollisionError::Invalid {
        function: "RwCameraCalcPixelRay",
        reason: e.to_string(),
    })?;
    if raster.0 == 0 || raster.1 == 0 || !pixel.is_finite() {
        return Err(CollisionError::Invalid {
            function: "RwCameraCalcPixelRay",
            reason: format!("raster {}x{}, pixel {pixel}", raster.0, raster.1),
        });
    }
    let nx = pixel.x / raster.0 as f32;
    let ny = pixel.y / raster.1 as f32;
    let c = frustum_corners(ltm, view);
    // Corners: 0 top-left, 1 top-right, 2 bottom-right, 3 bottom-left; 4..8 on the far plane.
    let bilerp = |o: usize| {
        let top = c[o].lerp(c[o + 1], nx);
        let bottom = c[o + 3].lerp(c[o + 2], nx);
        top.lerp(bottom, ny)
    };
    Ok(Line::new(bilerp(0), bilerp(4)))
}

/// Options of [`world_pick_atomic_on_line`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PickOptions {
    /// Stop once a candidate exists and the traversal moves to another sector (the SDK's
    /// early out, R-PICK-2). Off by default: every sector is scanned (A2).
    pub sdk_sector_early_out: bool,
}

/// `RpWorldPickAtomicOnLine` (R-PICK-2): the collision-flagged atomic whose bounding sphere
/// the line meets with the smallest centre projection `((C − S)·D)/|D|²`; `None` if none.
/// Returns (index into `atomics`, distance).
pub fn world_pick_atomic_on_line(
    walk: &WorldWalk<'_>,
    atomics: &[WorldAtomic],
    line: &Line,
    options: PickOptions,
) -> Result<Option<(usize, f32)>> {
    let mut best: Option<(usize, f32)> = None;
    let mut best_sector = None;
    world_for_all_atomic_intersections(walk, atomics, &Intersection::Line(*line), |s, i, d| {
        if options.sdk_sector_early_out && best.is_some() && best_sector != Some(s) {
            return ControlFlow::Break(());
        }
        if best.is_none_or(|(_, bd)| d < bd) {
            best = Some((i, d));
            best_sector = Some(s);
        }
        ControlFlow::Continue(())
    })?;
    Ok(best)
}

/// `RwCameraPickAtomicOnPixel` (R-PICK-3): [`world_pick_atomic_on_line`] on the pixel ray;
/// `None` when the camera is in no world (`walk` is `None`). Bounding spheres only: see
/// [`camera_pick_atomic_on_pixel_precise`] for the atomic really drawn there.
pub fn camera_pick_atomic_on_pixel(
    walk: Option<&WorldWalk<'_>>,
    atomics: &[WorldAtomic],
    ltm: &RwMatrix,
    view: &CameraView,
    raster: (u32, u32),
    pixel: V2d,
) -> Result<Option<(usize, f32)>> {
    let Some(walk) = walk else {
        return Ok(None);
    };
    let line = camera_calc_pixel_ray(ltm, view, raster, pixel)?;
    world_pick_atomic_on_line(walk, atomics, &line, PickOptions::default())
}

/// Picking by triangles (R-PICK-4, the picking example's TRIANGLES mode): for every atomic
/// whose sphere the line meets, `nearest_triangle(index, line)` gives its nearest
/// front-facing triangle distance (e.g. from `RpAtomicForAllIntersections`); the atomic with
/// the global minimum wins. Returns (index, triangle distance).
pub fn pick_atomic_on_line_by_triangles<F>(
    walk: &WorldWalk<'_>,
    atomics: &[WorldAtomic],
    line: &Line,
    mut nearest_triangle: F,
) -> Result<Option<(usize, f32)>>
where
    F: FnMut(usize, &Line) -> Result<Option<f32>>,
{
    let mut candidates = Vec::new();
    world_for_all_atomic_intersections(walk, atomics, &Intersection::Line(*line), |_, i, _| {
        candidates.push(i);
        ControlFlow::Continue(())
    })?;
    let mut best: Option<(usize, f32)> = None;
    for i in candidates {
        if let Some(d) = nearest_triangle(i, line)? {
            if best.is_none_or(|(_, bd)| d < bd) {
                best = Some((i, d));
            }
        }
    }
    Ok(best)
}

/// `camera_pick_atomic_on_pixel_precise` (A1): [`pick_atomic_on_line_by_triangles`] on the
/// pixel ray; `None` when the camera is in no world.
pub fn camera_pick_atomic_on_pixel_precise<F>(
    walk: Option<&WorldWalk<'_>>,
    atomics: &[WorldAtomic],
    ltm: &RwMatrix,
    view: &CameraView,
    raster: (u32, u32),
    pixel: V2d,
    nearest_triangle: F,
) -> Result<Option<(usize, f32)>>
where
    F: FnMut(usize, &Line) -> Result<Option<f32>>,
{
    let Some(walk) = walk else {
        return Ok(None);
    };
    let line = camera_calc_pixel_ray(ltm, view, raster, pixel)?;
    pick_atomic_on_line_by_triangles(walk, atomics, &line, nearest_triangle)
}
