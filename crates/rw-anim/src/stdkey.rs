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
    AnimRegistry, InterpFrame, Interpolator, KeyFrame, PairCache, PrevLinks, Scheme, SchemeInfo,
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

/// `RpHAnimKeyFrameInterpolate` for every node (the interpolation loop of
/// `RpHAnimHierarchyStdKeyFrameAddAnimTime`): `out[n]` = [`interpolate`] of the keyframe pair
/// `pairs[n]` (indices into `frames`) at `time`, bit for bit; nodes whose pair is out of range
/// are left alone.
///
/// The rotation is blended as one 4-lane vector per node (the lanes' products and sums are
/// those of the scalar formula, in the same order); the spherical branch, rare at small time
/// steps, is the scalar [`blend_rotation_translation`].
pub fn interpolate_nodes(
    frames: &[HAnimKeyFrame],
    pairs: &[[u32; 2]],
    time: f32,
    out: &mut [HAnimInterpFrame],
) {
    for (pair, o) in pairs.iter().zip(out.iter_mut()) {
        if let (Some(k1), Some(k2)) = (frames.get(pair[0] as usize), frames.get(pair[1] as usize)) {
            interpolate_lanes(k1, k2, time, o);
        }
    }
}

/// [`interpolate`] into `o`, with the linear branch in vector lanes.
#[inline(always)]
fn interpolate_lanes(k1: &HAnimKeyFrame, k2: &HAnimKeyFrame, time: f32, o: &mut HAnimInterpFrame) {
    let alpha = pair_alpha(k1.time, k2.time, time);
    let q1 = glam::Vec4::from(k1.data.q);
    let q2 = glam::Vec4::from(k2.data.q);
    // `quat::dot`'s products and its left-to-right sum.
    let p = q1 * q2;
    let mut c = ((p.x + p.y) + p.z) + p.w;
    let q2 = if c < 0.0 {
        c = -c;
        -q2
    } else {
        q2
    };
    if c < 1.0 - SLERP_LINEAR_THRESHOLD {
        *o = slerp_cold(k1, k2, alpha);
        return;
    }
    // `t1 + (t2 − t1)·α` per component, as `blend_rotation_translation` does in lanes.
    let (t1, t2) = (k1.data.t, k2.data.t);
    o.q = Quat::from_vec4(q1 * (1.0 - alpha) + q2 * alpha);
    o.t = Vec3::new(
        t1.x + (t2.x - t1.x) * alpha,
        t1.y + (t2.y - t1.y) * alpha,
        t1.z + (t2.z - t1.z) * alpha,
    );
}

/// What [`interpolate_nodes_cached`] derives from one node's keyframe pair: the rotations
/// (the second along the shorter arc), the first translation and the difference, the first
/// keyframe's time and the pair's time span — the values of [`interpolate`] that do not
/// depend on the time, computed by the same operations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct StdPair {
    q1: glam::Vec4,
    q2: glam::Vec4,
    /// `t1` and, in `w`, `k1.time`.
    t1: glam::Vec4,
    /// `t2 − t1` and, in `w`, `k2.time − k1.time`.
    dt: glam::Vec4,
    /// The keyframe pair the entry was made for.
    pair: [u32; 2],
    kind: PairKind,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum PairKind {
    /// `cos θ ≥ 0.999`: the linear blend, from the entry.
    Linear,
    /// As `Linear`, for keyframes at the same time: α = 1 (§8-A38).
    LinearZeroSpan,
    /// The spherical blend, from the keyframes.
    Spherical,
    /// A keyframe index out of range: the node's frame is left alone.
    Missing,
}

impl StdPair {
    const EMPTY: StdPair = StdPair {
        q1: glam::Vec4::ZERO,
        q2: glam::Vec4::ZERO,
        t1: glam::Vec4::ZERO,
        dt: glam::Vec4::ZERO,
        pair: [u32::MAX; 2],
        kind: PairKind::Missing,
    };

    /// The entry for `pair` of `frames`.
    #[inline(always)]
    fn new(frames: &[HAnimKeyFrame], pair: [u32; 2]) -> StdPair {
        let (Some(k1), Some(k2)) = (frames.get(pair[0] as usize), frames.get(pair[1] as usize))
        else {
            return StdPair {
                pair,
                ..StdPair::EMPTY
            };
        };
        let q1 = glam::Vec4::from(k1.data.q);
        let q2 = glam::Vec4::from(k2.data.q);
        // `quat::dot`'s products and its left-to-right sum.
        let p = q1 * q2;
        let mut c = ((p.x + p.y) + p.z) + p.w;
        let q2 = if c < 0.0 {
            c = -c;
            -q2
        } else {
            q2
        };
        let (t1, t2) = (k1.data.t, k2.data.t);
        StdPair {
            q1,
            q2,
            t1: t1.extend(k1.time),
            dt: (t2 - t1).extend(k2.time - k1.time),
            pair,
            kind: if c < 1.0 - SLERP_LINEAR_THRESHOLD {
                PairKind::Spherical
            } else if k2.time - k1.time == 0.0 {
                PairKind::LinearZeroSpan
            } else {
                PairKind::Linear
            },
        }
    }
}

/// [`interpolate_nodes`] keeping each node's [`StdPair`] in `cache` (the interpolation loop
/// of `RpHAnimHierarchyStdKeyFrameAddAnimTime`): a node whose keyframe pair is the one its
/// entry was made for only computes `α = (time − t1)/(t2 − t1)` and the two linear blends
/// from the entry; bit for bit the frames of [`interpolate`].
pub fn interpolate_nodes_cached(
    frames: &[HAnimKeyFrame],
    pairs: &[[u32; 2]],
    time: f32,
    out: &mut [HAnimInterpFrame],
    cache: &mut PairCache,
) {
    let source = (frames.as_ptr() as usize, frames.len());
    if cache.source != source || cache.std.len() != pairs.len() {
        cache.std.clear();
        cache.std.resize(pairs.len(), StdPair::EMPTY);
        cache.source = source;
    }
    for ((pair, o), e) in pairs.iter().zip(out.iter_mut()).zip(cache.std.iter_mut()) {
        if e.pair != *pair {
            *e = StdPair::new(frames, *pair);
        }
        // `pair_alpha`, with its zero-span case decided when the entry was made.
        let alpha = match e.kind {
            PairKind::Linear => (time - e.t1.w) / e.dt.w,
            PairKind::LinearZeroSpan => 1.0,
            PairKind::Spherical => {
                if let (Some(k1), Some(k2)) =
                    (frames.get(pair[0] as usize), frames.get(pair[1] as usize))
                {
                    *o = slerp_cold(k1, k2, pair_alpha(k1.time, k2.time, time));
                }
                continue;
            }
            PairKind::Missing => continue,
        };
        o.q = Quat::from_vec4(e.q1 * (1.0 - alpha) + e.q2 * alpha);
        o.t = (e.t1 + e.dt * alpha).truncate();
    }
}

/// The spherical branch of [`interpolate_lanes`], out of line.
#[cold]
#[inline(never)]
fn slerp_cold(k1: &HAnimKeyFrame, k2: &HAnimKeyFrame, alpha: f32) -> HAnimInterpFrame {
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

    fn interpolate_nodes(
        &self,
        frames: &[HAnimKeyFrame],
        pairs: &[[u32; 2]],
        time: f32,
        _custom: &(),
        out: &mut [HAnimInterpFrame],
    ) {
        interpolate_nodes(frames, pairs, time, out)
    }

    fn interpolate_nodes_cached(
        &self,
        frames: &[HAnimKeyFrame],
        pairs: &[[u32; 2]],
        time: f32,
        _custom: &(),
        out: &mut [HAnimInterpFrame],
        cache: &mut PairCache,
    ) {
        interpolate_nodes_cached(frames, pairs, time, out, cache)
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

#[cfg(test)]
mod tests {
    use super::*;

    fn key(prev: Option<u32>, time: f32, q: [f32; 4], t: [f32; 3]) -> HAnimKeyFrame {
        KeyFrame::new(
            prev,
            time,
            StdKey {
                q: Quat::from_array(q),
                t: Vec3::from_array(t),
            },
        )
    }

    fn bits(f: &HAnimInterpFrame) -> [u32; 7] {
        [f.q.x, f.q.y, f.q.z, f.q.w, f.t.x, f.t.y, f.t.z].map(f32::to_bits)
    }

    /// §3.7a Interpolate: the batched loops give `interpolate` bit for bit on every branch —
    /// linear (`cos θ ≥ 0.999`), spherical, the shorter-arc flip (negative dot), a pair of
    /// keyframes at the same time (α = 1, §8-A38), −0.0 dot (no flip) — and leave a node whose
    /// pair is out of range alone; the cache follows pair changes and a new keyframe array.
    #[test]
    fn interpolate_nodes_batched_and_cached_are_bit_for_bit_interpolate() {
        let s = 0.5f32.sqrt();
        let frames = vec![
            key(None, 0.0, [0.0, 0.0, 0.0, 1.0], [1.0, 2.0, 3.0]),
            // Slightly turned: linear.
            key(Some(0), 1.0, [0.01, 0.0, 0.0, 0.99995], [2.0, -2.0, 0.5]),
            // 90° about z: spherical from the identity.
            key(None, 0.0, [0.0, 0.0, s, s], [0.0, 0.0, 0.0]),
            // The negated identity: a negative dot with keyframe 0.
            key(Some(2), 2.0, [0.0, 0.0, 0.0, -1.0], [-1.0, 0.25, 7.0]),
            // Same time as keyframe 0.
            key(Some(0), 0.0, [0.0, 0.01, 0.0, 0.99995], [5.0, 5.0, 5.0]),
            // Orthogonal to the identity: dot −0.0 with a negative x-axis quaternion.
            key(None, 0.5, [-1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
        ];
        let pairs_list: [&[[u32; 2]]; 4] = [
            &[[0, 1], [0, 2], [0, 3], [0, 4], [5, 0], [0, 99]],
            &[[0, 1], [2, 3], [0, 3], [1, 4], [5, 0], [99, 0]],
            &[[0, 1], [2, 3], [0, 3], [1, 4], [5, 0], [99, 0]],
            &[[1, 0], [3, 2], [4, 0], [2, 0], [0, 5], [0, 0]],
        ];
        let sentinel = HAnimInterpFrame {
            q: Quat::from_xyzw(9.0, 9.0, 9.0, 9.0),
            t: Vec3::splat(9.0),
        };
        let mut cache = PairCache::default();
        for (step, pairs) in pairs_list.iter().enumerate() {
            for time in [0.0f32, 0.25, 0.5, 0.9, 1.5] {
                let mut batched = vec![sentinel; pairs.len()];
                let mut cached = vec![sentinel; pairs.len()];
                interpolate_nodes(&frames, pairs, time, &mut batched);
                interpolate_nodes_cached(&frames, pairs, time, &mut cached, &mut cache);
                for (n, p) in pairs.iter().enumerate() {
                    let want = match (frames.get(p[0] as usize), frames.get(p[1] as usize)) {
                        (Some(k1), Some(k2)) => interpolate(k1, k2, time),
                        _ => sentinel,
                    };
                    assert_eq!(
                        bits(&batched[n]),
                        bits(&want),
                        "step {step} node {n} t {time}"
                    );
                    assert_eq!(
                        bits(&cached[n]),
                        bits(&want),
                        "step {step} node {n} t {time}"
                    );
                }
            }
        }
        // The same pairs over another keyframe array: the entries are rebuilt.
        let moved: Vec<HAnimKeyFrame> = frames
            .iter()
            .map(|k| KeyFrame {
                data: StdKey {
                    q: k.data.q,
                    t: k.data.t + Vec3::ONE,
                },
                ..*k
            })
            .collect();
        let pairs = pairs_list[3];
        let mut cached = vec![sentinel; pairs.len()];
        interpolate_nodes_cached(&moved, pairs, 0.25, &mut cached, &mut cache);
        for (n, p) in pairs.iter().enumerate() {
            let want = interpolate(&moved[p[0] as usize], &moved[p[1] as usize], 0.25);
            assert_eq!(bits(&cached[n]), bits(&want), "moved node {n}");
        }
        // The spherical branch really is taken (90° halfway: 45°).
        let h = interpolate(&frames[0], &key(None, 1.0, [0.0, 0.0, s, s], [0.0; 3]), 0.5);
        assert!(
            (h.q.z - (std::f32::consts::PI / 8.0).sin()).abs() < 1e-6,
            "{:?}",
            h.q
        );
        // The flip: halfway between q and −q's neighbour is q itself.
        assert_eq!(interpolate(&frames[0], &frames[3], 1.0).q.w, 1.0);
    }
}
