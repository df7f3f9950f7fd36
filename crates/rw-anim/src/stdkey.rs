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

#[cfg(target_arch = "x86_64")]
mod avx;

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

/// What [`interpolate_nodes_cached`] derives from the keyframe pair `(k1, k2)` — the
/// time-independent values of [`interpolate`]'s linear branch, computed by the same
/// operations — kept per second keyframe `k2`: the rotations (the second along the shorter
/// arc), the first translation and the difference, the first keyframe's time and the pair's
/// time span. As two 8-lane rows, `[q1, t1, k1.time]` and `[q2, t2 − t1, k2.time − k1.time]`,
/// the blend of a frame is `first·u + second·v` with `u = (1 − α ×4, 1 ×4)` and `v = α`
/// lane for lane: `q1·(1 − α) + q2·α` and `t1·1 + (t2 − t1)·α`, the products and sums of
/// [`interpolate`] (`t1·1` is `t1`); laid out as an `RpHAnimInterpFrame` (`q`, then `t`; the
/// last lane lands in its padding).
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(32))]
pub(crate) struct BlendLanes {
    pub(crate) q1: glam::Vec4,
    /// `t1` and, in `w`, `k1.time`.
    pub(crate) t1: glam::Vec4,
    pub(crate) q2: glam::Vec4,
    /// `t2 − t1` and, in `w`, `k2.time − k1.time`.
    pub(crate) dt: glam::Vec4,
}

impl BlendLanes {
    const ZERO: BlendLanes = BlendLanes {
        q1: glam::Vec4::ZERO,
        t1: glam::Vec4::ZERO,
        q2: glam::Vec4::ZERO,
        dt: glam::Vec4::ZERO,
    };

    /// The frame at `time`: `pair_alpha` from the lanes (1 for a span of zero, chosen
    /// without a branch), then the blend — bit for bit [`interpolate`]'s linear branch.
    #[inline(always)]
    fn blend(&self, time: f32) -> HAnimInterpFrame {
        let span = self.dt.w;
        let a = (time - self.t1.w) / span;
        let a = if span == 0.0 { 1.0 } else { a };
        HAnimInterpFrame {
            q: Quat::from_vec4(self.q1 * (1.0 - a) + self.q2 * a),
            t: (self.t1 + self.dt * a).truncate(),
        }
    }
}

/// A [`StdPairs::tags`] entry: no entry was made for this second keyframe.
const UNBUILT: u32 = u32::MAX;
/// A [`StdPairs::tags`] entry: the pair the entry was made for is spherical.
const SPHERICAL: u32 = u32::MAX - 1;

/// The standard scheme's [`PairCache`]: per keyframe of the animation, as second keyframe
/// `k2` of a pair, the [`BlendLanes`] of the pair `(tags[k2], k2)` — made the first time a
/// node plays the pair, kept while the animation plays (so a looping animation makes each
/// entry once). A node's pair `(k1, k2)` is blended from the entry when `tags[k2] = k1`;
/// other pairs are interpolated from the keyframes.
#[derive(Debug, Clone, Default)]
pub(crate) struct StdPairs {
    entries: Vec<BlendLanes>,
    /// Per keyframe: the first keyframe its entry was made for, [`UNBUILT`] or [`SPHERICAL`].
    tags: Vec<u32>,
    /// Scratch: the nodes the blend from the entries left to the keyframes.
    slow: Vec<u32>,
}

impl StdPairs {
    /// Forgets every entry.
    pub(crate) fn clear(&mut self) {
        self.entries = Vec::new();
        self.tags = Vec::new();
    }

    /// Entries for `num_frames` keyframes, none made yet.
    fn reset(&mut self, num_frames: usize) {
        self.entries.clear();
        self.entries.resize(num_frames, BlendLanes::ZERO);
        self.tags.clear();
        self.tags.resize(num_frames, UNBUILT);
    }

    /// The frame of a node whose pair has no entry to blend from: makes the entry if there
    /// is none for `k2` yet, else interpolates from the keyframes; `None` (the frame left
    /// alone) for a pair out of range. Bit for bit [`interpolate`].
    fn slow_frame(
        &mut self,
        frames: &[HAnimKeyFrame],
        pair: [u32; 2],
        time: f32,
    ) -> Option<HAnimInterpFrame> {
        let (k1, k2) = (frames.get(pair[0] as usize)?, frames.get(pair[1] as usize)?);
        let (Some(tag), Some(entry)) = (
            self.tags.get_mut(pair[1] as usize),
            self.entries.get_mut(pair[1] as usize),
        ) else {
            let mut f = HAnimInterpFrame::default();
            interpolate_lanes(k1, k2, time, &mut f);
            return Some(f);
        };
        if *tag != UNBUILT {
            let mut f = HAnimInterpFrame::default();
            interpolate_lanes(k1, k2, time, &mut f);
            return Some(f);
        }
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
            *tag = SPHERICAL;
            return Some(slerp_cold(k1, k2, pair_alpha(k1.time, k2.time, time)));
        }
        let (t1, t2) = (k1.data.t, k2.data.t);
        *entry = BlendLanes {
            q1,
            t1: t1.extend(k1.time),
            q2,
            dt: (t2 - t1).extend(k2.time - k1.time),
        };
        *tag = pair[0];
        Some(entry.blend(time))
    }
}

/// [`interpolate_nodes`] with the entries of `cache` (the interpolation loop of
/// `RpHAnimHierarchyStdKeyFrameAddAnimTime`), bit for bit the frames of [`interpolate`]: a
/// node whose pair has an entry computes `α = (time − t1)/(t2 − t1)` and the linear blend
/// from it (on x86-64 CPUs with AVX, detected at run time, as one 8-lane row per node, stored
/// as the frame); the others — a pair seen for the first time, a spherical pair — are
/// interpolated from the keyframes afterwards, making the entry when there is none.
pub fn interpolate_nodes_cached(
    frames: &[HAnimKeyFrame],
    pairs: &[[u32; 2]],
    time: f32,
    out: &mut [HAnimInterpFrame],
    cache: &mut PairCache,
) {
    interpolate_nodes_cached_with(frames, pairs, time, out, cache, true)
}

/// [`interpolate_nodes_cached`], with or without the CPU-specific blend.
pub(crate) fn interpolate_nodes_cached_with(
    frames: &[HAnimKeyFrame],
    pairs: &[[u32; 2]],
    time: f32,
    out: &mut [HAnimInterpFrame],
    cache: &mut PairCache,
    cpu_specific: bool,
) {
    let source = (frames.as_ptr() as usize, frames.len());
    let c = &mut cache.std;
    if cache.source != source || c.tags.len() != frames.len() {
        c.reset(frames.len());
        cache.source = source;
    }
    let n = pairs.len().min(out.len());
    let (pairs, out) = (&pairs[..n], &mut out[..n]);
    c.slow.clear();
    #[cfg(target_arch = "x86_64")]
    let done = cpu_specific && avx::blend(&c.entries, &c.tags, pairs, time, out, &mut c.slow);
    #[cfg(not(target_arch = "x86_64"))]
    let done = {
        let _ = cpu_specific;
        false
    };
    if !done {
        for (i, (p, o)) in pairs.iter().zip(out.iter_mut()).enumerate() {
            let tag = c.tags.get(p[1] as usize).copied().unwrap_or(UNBUILT);
            match c.entries.get(p[1] as usize) {
                Some(e) if tag == p[0] && p[0] < SPHERICAL => *o = e.blend(time),
                _ => c.slow.push(i as u32),
            }
        }
    }
    for k in 0..c.slow.len() {
        let i = c.slow[k] as usize;
        let (Some(&p), Some(o)) = (pairs.get(i), out.get_mut(i)) else {
            continue;
        };
        if let Some(f) = c.slow_frame(frames, p, time) {
            *o = f;
        }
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
    /// pair is out of range alone, with and without the CPU-specific blend; the entries are
    /// made once per second keyframe and reused (steps 1 and 2), a pair whose entry was made
    /// for another first keyframe is interpolated from the keyframes, and a new keyframe
    /// array starts over.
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
        let mut portable_cache = PairCache::default();
        for (step, pairs) in pairs_list.iter().enumerate() {
            for time in [0.0f32, 0.25, 0.5, 0.9, 1.5] {
                let mut batched = vec![sentinel; pairs.len()];
                let mut cached = vec![sentinel; pairs.len()];
                let mut portable = vec![sentinel; pairs.len()];
                interpolate_nodes(&frames, pairs, time, &mut batched);
                interpolate_nodes_cached(&frames, pairs, time, &mut cached, &mut cache);
                // Without the CPU-specific blend: the same bits.
                interpolate_nodes_cached_with(
                    &frames,
                    pairs,
                    time,
                    &mut portable,
                    &mut portable_cache,
                    false,
                );
                assert_eq!(
                    portable.iter().map(bits).collect::<Vec<_>>(),
                    cached.iter().map(bits).collect::<Vec<_>>(),
                    "step {step} t {time}"
                );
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
