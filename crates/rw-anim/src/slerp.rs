//! RtSlerp — spherical linear interpolation (User Guide Volume II, §16.3).
//!
//! Two layers:
//! - quaternion slerps with a precomputed cache, [`QuatSlerpCache`] (`RtQuatSlerpCache`,
//!   [`quat_slerp`]) and [`QuatSlerpArgandCache`] (`RtQuatSlerpArgandCache`,
//!   [`quat_slerp_argand`]), both along the shortest arc;
//! - the matrix slerp object [`Slerp`] (`RtSlerp`): two keyframe matrices, copied or
//!   referenced according to the `matRefMask`, interpolated by a rotation about one axis and a
//!   linear blend of the positions (or a plain linear blend of the rows with `useLerp`).
//!
//! A referenced matrix is owned by the application. Rust cannot hold a pointer the application
//! keeps mutating, so a [`Slerp`] stores only its copied matrices and takes the referenced ones
//! as arguments of [`Slerp::get_matrix_with`]: they are read live, at interpolation time, as in
//! RenderWare (spec R-SL-4).

use glam::{Quat, Vec3};
use rw_core::error::{Error, Result};
use rw_core::types::RwMatrix;

use crate::quat;

/// `cos ω` at and above which `RtQuatSetupSlerpCache` marks the cache `nearlyZeroOm` and the
/// slerp falls back to a linear blend (spec R-SL-2 allows any value in [0.999, 0.99999]).
pub const NEARLY_ZERO_OMEGA_COS: f32 = 0.99999;

/// `RtQuatSlerpCache`: the values [`quat_slerp`] needs, computed once per pair of keys.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuatSlerpCache {
    /// `RtQuatSlerpCache` `raFrom`: the start quaternion, pre-scaled by `1/sin ω` unless `nearly_zero_om`.
    pub ra_from: Quat,
    /// `RtQuatSlerpCache` `raTo`: the end quaternion (negated when that gives the shorter arc), pre-scaled by
    /// `1/sin ω` unless `nearly_zero_om`.
    pub ra_to: Quat,
    /// `RtQuatSlerpCache` `omega`: the angle between the two on the 4D sphere, in radians.
    pub omega: f32,
    /// `RtQuatSlerpCache` `nearlyZeroOm`: the two are so close that the slerp is a linear blend.
    pub nearly_zero_om: bool,
}

impl QuatSlerpCache {
    /// `RtQuatSetupSlerpCache(from, to, cache)`: `c = from·to`; if `c < 0`, `to` is negated and
    /// `c = −c` (shortest arc); `c` is clamped to 1 and `ω = acos c`; `nearlyZeroOm` when
    /// `c ≥` [`NEARLY_ZERO_OMEGA_COS`].
    pub fn setup(from: Quat, to: Quat) -> QuatSlerpCache {
        let mut c = quat::dot(from, to);
        let mut to = to;
        if c < 0.0 {
            to = quat::negate(to);
            c = -c;
        }
        let c = c.min(1.0);
        let omega = c.acos();
        if c >= NEARLY_ZERO_OMEGA_COS || c.is_nan() {
            QuatSlerpCache {
                ra_from: from,
                ra_to: to,
                omega,
                nearly_zero_om: true,
            }
        } else {
            let inv = 1.0 / omega.sin();
            QuatSlerpCache {
                ra_from: quat::scale(from, inv),
                ra_to: quat::scale(to, inv),
                omega,
                nearly_zero_om: false,
            }
        }
    }
}

/// `RtQuatSlerp(out, from, to, t, cache)`: `t ≤ 0` gives `from`, `t ≥ 1` gives `to`; otherwise
/// `sin((1−t)ω)·raFrom + sin(tω)·raTo`, or the linear `(1−t)·from + t·to'` (with `to'` the
/// shortest-arc end) when the cache is `nearlyZeroOm`. The result is not renormalised.
pub fn quat_slerp(from: Quat, to: Quat, t: f32, cache: &QuatSlerpCache) -> Quat {
    if t <= 0.0 {
        return from;
    }
    if t >= 1.0 {
        return to;
    }
    if cache.nearly_zero_om {
        quat::add(
            quat::scale(cache.ra_from, 1.0 - t),
            quat::scale(cache.ra_to, t),
        )
    } else {
        quat::add(
            quat::scale(cache.ra_from, ((1.0 - t) * cache.omega).sin()),
            quat::scale(cache.ra_to, (t * cache.omega).sin()),
        )
    }
}

/// `RtQuatSlerpArgandCache`: log-space slerp data.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuatSlerpArgandCache {
    /// `RtQuatSlerpArgandCache` `logTo`: `UnitLog(from⁻¹ ⊗ to')`, the log of the relative rotation along the shortest
    /// arc (`to'` = `to` or `−to`).
    pub log_to: Quat,
    /// `RtQuatSlerpArgandCache` `logBase`: `UnitLog(from)`.
    pub log_base: Quat,
}

impl QuatSlerpArgandCache {
    /// `RtQuatSetupSlerpArgandCache(from, to, cache)`, for unit quaternions: the logs of the
    /// start and of the shortest-arc relative rotation.
    pub fn setup(from: Quat, to: Quat) -> QuatSlerpArgandCache {
        let to = if quat::dot(from, to) < 0.0 {
            quat::negate(to)
        } else {
            to
        };
        let rel = quat::multiply(quat::conjugate(from), to);
        QuatSlerpArgandCache {
            log_to: quat::unit_log(rel),
            log_base: quat::unit_log(from),
        }
    }
}

/// `RtQuatSlerpArgand(out, from, to, t, cache)`: `t ≤ 0` gives `from`, `t ≥ 1` gives `to`;
/// otherwise `UnitExp(logBase) ⊗ UnitExp(t·logTo)` = `from ⊗ (from⁻¹ ⊗ to')^t`, the same
/// rotation as [`quat_slerp`] for unit inputs.
pub fn quat_slerp_argand(from: Quat, to: Quat, t: f32, cache: &QuatSlerpArgandCache) -> Quat {
    if t <= 0.0 {
        return from;
    }
    if t >= 1.0 {
        return to;
    }
    quat::multiply(
        quat::unit_exp(cache.log_base),
        quat::unit_exp(quat::scale(cache.log_to, t)),
    )
}

/// `rtSLERPREFNONE`: both matrices are copied into the slerp.
pub const SLERP_REF_NONE: i32 = 0x00;
/// `rtSLERPREFSTARTMAT`: the start matrix is referenced (owned by the application), the end
/// matrix copied.
pub const SLERP_REF_START_MAT: i32 = 0x01;
/// `rtSLERPREFENDMAT`: the end matrix is referenced, the start matrix copied.
pub const SLERP_REF_END_MAT: i32 = 0x02;
/// `rtSLERPREFALL`: both matrices are referenced.
pub const SLERP_REF_ALL: i32 = !0x00;

/// `RtSlerp`: a slerp between two keyframe matrices.
#[derive(Debug, Clone, PartialEq)]
pub struct Slerp {
    /// `RtSlerp` `matRefMask`: which matrices are referenced rather than copied.
    pub mat_ref_mask: i32,
    start: Option<RwMatrix>,
    end: Option<RwMatrix>,
    /// `RtSlerp` `axis`: the axis of the relative rotation from start to end (unit; zero when the two
    /// rotations are equal), applied after the start rotation (`end = start × R`).
    pub axis: Vec3,
    /// `RtSlerp` `angle`: the relative rotation in degrees, in [0, 180] (shortest arc).
    pub angle: f32,
    /// `RtSlerp` `useLerp`: blend the rows linearly instead of rotating.
    pub use_lerp: bool,
    initialized: bool,
}

fn rotation_part(m: &RwMatrix) -> RwMatrix {
    RwMatrix::new(m.right, m.up, m.at, Vec3::ZERO)
}

impl Slerp {
    /// `RtSlerpCreate(matRefMask)`: an uninitialised slerp.
    pub fn new(mat_ref_mask: i32) -> Slerp {
        Slerp {
            mat_ref_mask,
            start: None,
            end: None,
            axis: Vec3::ZERO,
            angle: 0.0,
            use_lerp: false,
            initialized: false,
        }
    }

    /// Whether `RtSlerp` references the start matrix (`matRefMask & rtSLERPREFSTARTMAT`).
    pub fn references_start(&self) -> bool {
        self.mat_ref_mask & SLERP_REF_START_MAT != 0
    }

    /// Whether `RtSlerp` references the end matrix (`matRefMask & rtSLERPREFENDMAT`).
    pub fn references_end(&self) -> bool {
        self.mat_ref_mask & SLERP_REF_END_MAT != 0
    }

    /// `RtSlerpInitialize(slerp, mat1, mat2)`: copies the non-referenced matrices and computes
    /// `axis` and `angle` of the rotation from `start` to `end` (`end = start × R`, R about
    /// `axis` by `angle`). A singular start rotation is an error.
    pub fn initialize(&mut self, start: &RwMatrix, end: &RwMatrix) -> Result<()> {
        let s = rotation_part(start);
        let e = rotation_part(end);
        let inv = s.invert()?;
        let rel = RwMatrix::multiply(&inv, &e);
        let (axis, angle) = quat::query_rotate(quat::convert_from_matrix(&rel));
        self.axis = axis;
        self.angle = angle;
        self.start = (!self.references_start()).then_some(*start);
        self.end = (!self.references_end()).then_some(*end);
        self.initialized = true;
        Ok(())
    }

    /// `RtSlerpSetLerp(slerp, useLerp)`.
    pub fn set_lerp(&mut self, use_lerp: bool) {
        self.use_lerp = use_lerp;
    }

    /// `RtSlerp` `startMat`, when it is copied into the slerp.
    pub fn start_matrix(&self) -> Option<&RwMatrix> {
        self.start.as_ref()
    }

    /// `RtSlerp` `endMat`, when it is copied into the slerp.
    pub fn end_matrix(&self) -> Option<&RwMatrix> {
        self.end.as_ref()
    }

    /// `RtSlerpGetMatrix(slerp, result, delta)` for a slerp that references no matrix. An error
    /// if the slerp is not initialised or references a matrix (use
    /// [`Slerp::get_matrix_with`]).
    pub fn get_matrix(&self, delta: f32) -> Result<RwMatrix> {
        match (&self.start, &self.end) {
            (Some(s), Some(e)) if self.initialized => Ok(self.interpolate(s, e, delta)),
            _ if !self.initialized => Err(Error::usage("RtSlerpGetMatrix: not initialised")),
            _ => Err(Error::usage(
                "RtSlerpGetMatrix: the slerp references a matrix; pass it to get_matrix_with",
            )),
        }
    }

    /// `RtSlerpGetMatrix(slerp, result, delta)`: the interpolated matrix, reading the
    /// referenced matrices from `start` and `end` now (the copied ones come from the slerp and
    /// the arguments for them are ignored). `delta = 0` gives the start, `1` the end: the start
    /// rotation followed by a rotation of `delta·angle` about `axis`, and the positions blended
    /// linearly; with `useLerp` all four rows are blended linearly (not re-orthonormalised).
    pub fn get_matrix_with(
        &self,
        delta: f32,
        start: &RwMatrix,
        end: &RwMatrix,
    ) -> Result<RwMatrix> {
        if !self.initialized {
            return Err(Error::usage("RtSlerpGetMatrix: not initialised"));
        }
        let s = self.start.as_ref().unwrap_or(start);
        let e = self.end.as_ref().unwrap_or(end);
        Ok(self.interpolate(s, e, delta))
    }

    fn interpolate(&self, s: &RwMatrix, e: &RwMatrix, delta: f32) -> RwMatrix {
        let pos = s.pos.lerp(e.pos, delta);
        if self.use_lerp {
            return RwMatrix::new(
                s.right.lerp(e.right, delta),
                s.up.lerp(e.up, delta),
                s.at.lerp(e.at, delta),
                pos,
            );
        }
        let r = match quat::rotation(self.axis, delta * self.angle) {
            Ok(q) => quat::unit_convert_to_matrix(q),
            Err(_) => RwMatrix::IDENTITY,
        };
        let m = RwMatrix::multiply(&rotation_part(s), &r);
        RwMatrix::new(m.right, m.up, m.at, pos)
    }
}
