//! The standard HAnim keyframe scheme (`rpHANIMSTDKEYFRAMETYPEID` = 1, User Guide Volume II
//! §18.4.4): a rotation quaternion and a translation per keyframe (`RpHAnimKeyFrame`),
//! interpolated into `RpHAnimInterpFrame`s and applied as matrices. Its callbacks follow
//! RenderWare 3.7's stdkey.c (spec §3.7a) without modifying their inputs.
//!
//! Stream layout per keyframe (36 bytes): `f32 time, f32 qx, qy, qz, qw, f32 tx, ty, tz,
//! i32 prevFrameOffset` (previous keyframe index × 36).

use std::sync::Arc;

use glam::{Quat, Vec3};
use rw_core::error::Result;
use rw_core::stream::{Reader, Writer};
use rw_core::types::RwMatrix;

use crate::anim::{
    AnimRegistry, InterpFrame, Interpolator, KeyFrame, PrevLinks, Scheme, SchemeInfo,
};
use crate::quat;

/// `rpHANIMSTDKEYFRAMETYPEID`.
pub const STD_KEY_FRAME_TYPE_ID: i32 = 1;

/// `rpHANIMSTDKEYFRAMESIZE`: bytes of an `RpHAnimKeyFrame` (and of an `RpHAnimInterpFrame`)
/// in 32-bit RenderWare, the stride of streamed previous-frame offsets.
pub const STD_KEY_FRAME_SIZE: i32 = 36;

/// The `1 − cos θ` (`RpHAnimKeyFrameInterpolate`) below which interpolation of rotations is linear instead of spherical.
pub const SLERP_LINEAR_THRESHOLD: f32 = 0.001;

/// The data of an `RpHAnimKeyFrame` after its header (`prevFrame`, `time`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StdKey {
    /// `RpHAnimKeyFrame` `q`: the rotation.
    pub q: Quat,
    /// `RpHAnimKeyFrame` `t`: the translation.
    pub t: Vec3,
}

impl Default for StdKey {
    /// The identity: no rotation, no translation.
    fn default() -> Self {
        StdKey {
            q: Quat::IDENTITY,
            t: Vec3::ZERO,
        }
    }
}

/// `RpHAnimKeyFrame`: header and rotation/translation.
pub type HAnimKeyFrame = KeyFrame<StdKey>;

/// `RpHAnimInterpFrame` (also RtCmpKey's `RtCompressedInterpKeyFrame`): an interpolated
/// rotation and translation. Its header (`keyFrame1`, `keyFrame2`) is kept by the interpolator
/// ([`Interpolator::key_frame_pair`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HAnimInterpFrame {
    /// `RpHAnimInterpFrame` `q`: the rotation (not renormalised, §8-A37).
    pub q: Quat,
    /// `RpHAnimInterpFrame` `t`: the translation.
    pub t: Vec3,
}

impl Default for HAnimInterpFrame {
    /// The identity.
    fn default() -> Self {
        HAnimInterpFrame {
            q: Quat::IDENTITY,
            t: Vec3::ZERO,
        }
    }
}

impl InterpFrame for HAnimInterpFrame {
    /// The node's local matrix.
    type Output = RwMatrix;
}

/// The rotation/translation blend of every HAnim callback (`RpHAnimKeyFrameInterpolate`,
/// `RpHAnimKeyFrameBlend`): translations linearly, rotations
/// spherically along the shorter arc (the second rotation is negated when the 4D dot product
/// is negative), linearly when `cos θ ≥ 1 − 0.001`; no renormalisation.
#[inline]
pub fn blend_rotation_translation(
    q1: Quat,
    t1: Vec3,
    q2: Quat,
    t2: Vec3,
    alpha: f32,
) -> HAnimInterpFrame {
    // In SIMD lanes: the same operations per component as `t1 + (t2 - t1) * alpha`.
    let (a1, a2) = (glam::Vec3A::from(t1), glam::Vec3A::from(t2));
    let t = Vec3::from(a1 + (a2 - a1) * alpha);
    let mut c = quat::dot(q1, q2);
    let mut q2 = q2;
    if c < 0.0 {
        q2 = quat::negate(q2);
        c = -c;
    }
    let mut beta = 1.0 - alpha;
    let mut a = alpha;
    if c < 1.0 - SLERP_LINEAR_THRESHOLD {
        let theta = c.acos();
        let s = theta.sin();
        beta = (beta * theta).sin() / s;
        a = (alpha * theta).sin() / s;
    }
    HAnimInterpFrame {
        q: quat::add(quat::scale(q1, beta), quat::scale(q2, a)),
        t,
    }
}

/// The interpolation parameter `RpHAnimKeyFrameInterpolate` uses for a keyframe pair at `time`:
/// `(time − t1) / (t2 − t1)`, 1 for a pair of keyframes at the same time (§8-A38).
#[inline]
pub fn pair_alpha(t1: f32, t2: f32, time: f32) -> f32 {
    let d = t2 - t1;
    if d == 0.0 {
        1.0
    } else {
        (time - t1) / d
    }
}

/// `RpHAnimKeyFrameInterpolate(out, k1, k2, time, customData)`.
#[inline]
pub fn interpolate(k1: &HAnimKeyFrame, k2: &HAnimKeyFrame, time: f32) -> HAnimInterpFrame {
    let alpha = pair_alpha(k1.time, k2.time, time);
    blend_rotation_translation(k1.data.q, k1.data.t, k2.data.q, k2.data.t, alpha)
}

/// `RpHAnimKeyFrameBlend(out, in1, in2, alpha)`.
pub fn blend(in1: &HAnimInterpFrame, in2: &HAnimInterpFrame, alpha: f32) -> HAnimInterpFrame {
    blend_rotation_translation(in1.q, in1.t, in2.q, in2.t, alpha)
}

/// `RpHAnimKeyFrameAdd(out, in1, in2)`: `q = q1 ⊗ q2`, `t = t1 + t2`.
pub fn add(in1: &HAnimInterpFrame, in2: &HAnimInterpFrame) -> HAnimInterpFrame {
    HAnimInterpFrame {
        q: quat::multiply(in1.q, in2.q),
        t: in1.t + in2.t,
    }
}

/// `RpHAnimKeyFrameMulRecip(frame, start)`: `q = recip(qs) ⊗ q`, `t = t − ts`, in place. A
/// zero start rotation (no reciprocal) leaves the rotation alone.
pub fn mul_recip(key: &mut StdKey, start: &HAnimInterpFrame) {
    if let Some(r) = quat::reciprocal(start.q) {
        key.q = quat::multiply(r, key.q);
    }
    key.t -= start.t;
}

/// `RpHAnimKeyFrameApply(matrix, frame)`: `UnitConvertToMatrix(q)` with `pos = t`.
#[inline]
pub fn apply(frame: &HAnimInterpFrame) -> RwMatrix {
    let mut m = quat::unit_convert_to_matrix(frame.q);
    m.pos = frame.t;
    m
}

/// The standard HAnim keyframe scheme (type 1, `rpHANIMSTDKEYFRAMETYPEID`) that
/// `RpHAnimPluginAttach` registers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct StdKeyScheme;

impl Scheme for StdKeyScheme {
    type Key = StdKey;
    type Frame = HAnimInterpFrame;
    type Custom = ();

    fn info(&self) -> SchemeInfo {
        SchemeInfo {
            type_id: STD_KEY_FRAME_TYPE_ID,
            anim_key_frame_size: STD_KEY_FRAME_SIZE,
            interp_key_frame_size: STD_KEY_FRAME_SIZE,
            custom_data_size: 0,
        }
    }

    fn apply(&self, frame: &HAnimInterpFrame) -> RwMatrix {
        apply(frame)
    }

    fn blend(
        &self,
        in1: &HAnimInterpFrame,
        in2: &HAnimInterpFrame,
        alpha: f32,
    ) -> HAnimInterpFrame {
        blend(in1, in2, alpha)
    }

    #[inline]
    fn interpolate(
        &self,
        k1: &HAnimKeyFrame,
        k2: &HAnimKeyFrame,
        time: f32,
        _custom: &(),
    ) -> HAnimInterpFrame {
        interpolate(k1, k2, time)
    }

    fn add(&self, in1: &HAnimInterpFrame, in2: &HAnimInterpFrame) -> HAnimInterpFrame {
        add(in1, in2)
    }

    fn mul_recip(&self, key: &mut HAnimKeyFrame, start: &HAnimInterpFrame, _custom: &()) {
        mul_recip(&mut key.data, start)
    }

    fn stream_read(
        &self,
        r: &mut Reader<'_>,
        num_frames: usize,
        links: &mut PrevLinks,
    ) -> Result<(Vec<HAnimKeyFrame>, ())> {
        let n = r.check_count("keyframes", num_frames as i64, STD_KEY_FRAME_SIZE as usize)?;
        let mut frames = Vec::with_capacity(n);
        for i in 0..n {
            let time = r.f32()?;
            let q = quat::init(r.f32()?, r.f32()?, r.f32()?, r.f32()?);
            let t = Vec3::new(r.f32()?, r.f32()?, r.f32()?);
            let prev = links.decode(i, r.i32()?);
            frames.push(KeyFrame::new(prev, time, StdKey { q, t }));
        }
        Ok((frames, ()))
    }

    fn stream_write(
        &self,
        frames: &[HAnimKeyFrame],
        _custom: &(),
        links: &PrevLinks,
        w: &mut Writer,
    ) {
        for (i, k) in frames.iter().enumerate() {
            w.f32(k.time);
            for c in [k.data.q.x, k.data.q.y, k.data.q.z, k.data.q.w] {
                w.f32(c);
            }
            w.v3d(k.data.t);
            w.i32(links.encode(i, k.prev));
        }
    }

    fn stream_size(&self, num_frames: usize, _custom: &()) -> usize {
        num_frames * STD_KEY_FRAME_SIZE as usize
    }
}

/// Registers the standard scheme (the scheme registration `RpHAnimPluginAttach` does).
pub fn register(registry: &mut AnimRegistry) -> Result<()> {
    registry.register(Arc::new(StdKeyScheme))
}

/// `RpHAnimHierarchyStdKeyFrameAddAnimTime` on an interpolator: the optimised forward step for
/// standard keyframes (keyframe access compiled in), with the results of
/// [`Interpolator::add_anim_time`]; other schemes take the general path.
pub fn add_anim_time(interp: &mut Interpolator<HAnimInterpFrame>, dt: f32) -> Result<()> {
    interp.add_anim_time_as::<StdKeyScheme>(dt)
}
