//! Interpolation schemes (`RtAnimInterpolatorInfo`, User Guide Volume II §17.2): the keyframe
//! and interpolated-frame types of a scheme and its callbacks.
//!
//! A scheme is a Rust type implementing [`Scheme`]. Its associated types are the keyframe data
//! (what follows the `RtAnimKeyFrameHeader` in every keyframe), the interpolated frame (what
//! follows the `RtAnimInterpFrameHeader`), and the per-animation custom data (RenderWare 3.7's
//! `customData`, `()` when the scheme has none). Its methods are the callbacks of
//! `RtAnimInterpolatorInfo`. Schemes with the same interpolated-frame type can be played on the
//! same [`Interpolator`](super::Interpolator) (the standard and compressed HAnim schemes
//! both produce `RpHAnimInterpFrame`s).

use std::fmt::Debug;

use rw_core::error::Result;
use rw_core::stream::{Reader, Writer};

/// An interpolated frame type (the data of an `RtAnimInterpFrameHeader`-headed struct; the
/// header's keyframe pair is kept by the interpolator, see
/// [`Interpolator::key_frame_pair`](super::Interpolator::key_frame_pair)).
pub trait InterpFrame: Clone + Default + Debug + PartialEq + Send + Sync + 'static {
    /// What `keyFrameApplyCB` turns a frame into (an `RwMatrix` for RpHAnim).
    type Output;
}

/// The sizes and ID of a scheme, as RenderWare 3.7's `RtAnimInterpolatorInfo` holds them. The
/// sizes are the canonical 32-bit RenderWare byte sizes: they appear in files (previous-frame
/// offsets are multiples of the keyframe size) and in the `maxKeyFrameSize` checks; the Rust
/// in-memory layout does not depend on them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct SchemeInfo {
    /// `RtAnimInterpolatorInfo` `typeID`: unique per scheme (`MAKECHUNKID(vendorID, id)`; 1..255 belong to RenderWare:
    /// 1 standard HAnim keys, 2 compressed keys).
    pub type_id: i32,
    /// `RtAnimInterpolatorInfo` `animKeyFrameSize` (the seed's `keyFrameSize`): bytes per keyframe of an animation, the
    /// stride of streamed previous-frame offsets.
    pub anim_key_frame_size: i32,
    /// `RtAnimInterpolatorInfo` `interpKeyFrameSize`: bytes per interpolated frame; it must not exceed an interpolator's
    /// `maxKeyFrameSize` for the scheme to play on it (§8-A14).
    pub interp_key_frame_size: i32,
    /// `RtAnimInterpolatorInfo` `customDataSize`: bytes of per-animation custom data.
    pub custom_data_size: i32,
}

/// `RtAnimKeyFrameHeader` + scheme data: one keyframe of an animation.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct KeyFrame<K> {
    /// `RtAnimKeyFrameHeader` `prevFrame`: the index of the previous keyframe of the same node in the animation's
    /// keyframe array, `None` for a node's first keyframe. Streams store it as a byte offset
    /// (index × keyframe size).
    pub prev: Option<u32>,
    /// `RtAnimKeyFrameHeader` `time`: when the keyframe occurs, in seconds.
    pub time: f32,
    /// The scheme's keyframe data (after the `RtAnimKeyFrameHeader`).
    pub data: K,
}

impl<K> KeyFrame<K> {
    /// An `RtAnimKeyFrameHeader` with its data.
    pub fn new(prev: Option<u32>, time: f32, data: K) -> Self {
        KeyFrame { prev, time, data }
    }
}

/// Scratch an interpolator (`RtAnimInterpolator`) keeps for its scheme's interpolation loop
/// ([`Scheme::interpolate_nodes_cached`]): what the standard HAnim scheme derives from the
/// keyframe pairs the nodes play — one entry per second keyframe, made the first time a pair
/// is played — for the animation it was filled from. Cleared when an animation is set.
#[derive(Debug, Clone, Default)]
pub struct PairCache {
    /// The keyframe array the entries were made from (address, length).
    pub(crate) source: (usize, usize),
    /// The standard scheme's pair entries, per second keyframe.
    pub(crate) std: crate::stdkey::StdPairs,
}

impl PairCache {
    /// Forgets every entry.
    pub fn clear(&mut self) {
        self.source = (0, 0);
        self.std.clear();
    }
}

/// The streamed `prevFrame` links of an `RtAnimAnimation` (spec §4.2): linked keyframes store
/// `index × keyframe size`; a node's first keyframe has no previous keyframe, and RenderWare
/// writes junk there (`0 − (RwInt32)pFrames`). The junk read from a stream is kept per keyframe
/// so a rewrite is byte-identical; new keyframes without a link are written as `−size` (never 0,
/// which would read back as a link to keyframe 0).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct PrevLinks {
    stride: i32,
    unlinked: Vec<(u32, i32)>,
}

impl PrevLinks {
    /// Links for keyframes of `stride` bytes (`RtAnimInterpolatorInfo` `animKeyFrameSize`), with
    /// no stored junk.
    pub fn new(stride: i32) -> PrevLinks {
        PrevLinks {
            stride: stride.max(1),
            unlinked: Vec::new(),
        }
    }

    /// The keyframe size the offsets are multiples of (`animKeyFrameSize`).
    pub fn stride(&self) -> i32 {
        self.stride
    }

    /// Decodes the stored `prevFrame` offset of keyframe `index` (`keyFrameStreamReadCB`): a link when the offset is a multiple of
    /// the stride naming an earlier keyframe, else no link (the raw value is kept for writing).
    pub fn decode(&mut self, index: usize, raw: i32) -> Option<u32> {
        if raw >= 0 && raw % self.stride == 0 {
            let p = (raw / self.stride) as usize;
            if p < index {
                return Some(p as u32);
            }
        }
        let at = self.unlinked.partition_point(|&(i, _)| i < index as u32);
        match self.unlinked.get(at) {
            Some(&(i, _)) if i == index as u32 => self.unlinked[at].1 = raw,
            _ => self.unlinked.insert(at, (index as u32, raw)),
        }
        None
    }

    /// The `prevFrame` offset `keyFrameStreamWriteCB` writes for keyframe `index` with link
    /// `prev`.
    pub fn encode(&self, index: usize, prev: Option<u32>) -> i32 {
        match prev {
            Some(p) => (i64::from(p) * i64::from(self.stride)) as i32,
            None => self
                .unlinked
                .binary_search_by_key(&(index as u32), |&(i, _)| i)
                .map(|k| self.unlinked[k].1)
                .unwrap_or(-self.stride),
        }
    }

    /// The raw `prevFrame` values kept for keyframes without a link, as (keyframe index, value).
    pub fn unlinked(&self) -> &[(u32, i32)] {
        &self.unlinked
    }

    /// Forgets the kept raw `prevFrame` values (after the keyframes were reordered).
    pub fn clear(&mut self) {
        self.unlinked.clear();
    }
}

/// What [`Scheme::stream_read`] (`keyFrameStreamReadCB`) returns: the keyframes and the custom
/// data.
pub type StreamedKeyFrames<S> = (Vec<KeyFrame<<S as Scheme>::Key>>, <S as Scheme>::Custom);

/// An interpolation scheme: the callbacks of `RtAnimInterpolatorInfo`.
///
/// Register one with [`AnimRegistry::register`](super::AnimRegistry::register)
/// (`RtAnimRegisterInterpolationScheme`). Callbacks return their result instead of writing
/// through an output pointer, and never modify their inputs (RenderWare's own schemes negate
/// input quaternions in place, §8-A22; the results are the same).
pub trait Scheme: Send + Sync + 'static {
    /// The keyframe data after the `RtAnimKeyFrameHeader`.
    type Key: Clone + Debug + PartialEq + Default + Send + Sync + 'static;
    /// The interpolated frame.
    type Frame: InterpFrame;
    /// Per-animation custom data (`RtAnimAnimation::customData`); `()` if the scheme has none.
    type Custom: Clone + Debug + PartialEq + Default + Send + Sync + 'static;

    /// `typeID`, `animKeyFrameSize`, `interpKeyFrameSize`, `customDataSize`.
    fn info(&self) -> SchemeInfo;

    /// `keyFrameApplyCB(result, iFrame)`: converts an interpolated frame into the result type.
    /// RtAnim itself never calls it.
    fn apply(&self, frame: &Self::Frame) -> <Self::Frame as InterpFrame>::Output;

    /// `keyFrameBlendCB(out, in1, in2, alpha)`: the blend from `in1` (alpha 0) to `in2`
    /// (alpha 1).
    fn blend(&self, in1: &Self::Frame, in2: &Self::Frame, alpha: f32) -> Self::Frame;

    /// `keyFrameInterpolateCB(out, in1, in2, time, customData)`: the frame at absolute `time`
    /// between the animation keyframes `k1` and `k2` of one node.
    fn interpolate(
        &self,
        k1: &KeyFrame<Self::Key>,
        k2: &KeyFrame<Self::Key>,
        time: f32,
        custom: &Self::Custom,
    ) -> Self::Frame;

    /// `keyFrameInterpolateCB` for every node of an interpolator (the loop of
    /// `RtAnimInterpolatorAddAnimTime`): `out[n]` = [`interpolate`](Scheme::interpolate) of
    /// the keyframe pair `pairs[n]` (indices into `frames`) at `time`; nodes whose pair is out
    /// of range are left alone. A scheme may override it with a faster loop of the same
    /// results.
    fn interpolate_nodes(
        &self,
        frames: &[KeyFrame<Self::Key>],
        pairs: &[[u32; 2]],
        time: f32,
        custom: &Self::Custom,
        out: &mut [Self::Frame],
    ) {
        for (pair, o) in pairs.iter().zip(out.iter_mut()) {
            if let (Some(k1), Some(k2)) =
                (frames.get(pair[0] as usize), frames.get(pair[1] as usize))
            {
                *o = self.interpolate(k1, k2, time, custom);
            }
        }
    }

    /// [`interpolate_nodes`](Scheme::interpolate_nodes) with the interpolator's
    /// [`PairCache`], where a scheme may keep what it derives from each node's keyframe pair
    /// (rebuilt when the pair changes); the same results. The default ignores the cache.
    fn interpolate_nodes_cached(
        &self,
        frames: &[KeyFrame<Self::Key>],
        pairs: &[[u32; 2]],
        time: f32,
        custom: &Self::Custom,
        out: &mut [Self::Frame],
        cache: &mut PairCache,
    ) {
        let _ = cache;
        self.interpolate_nodes(frames, pairs, time, custom, out);
    }

    /// `keyFrameAddCB(out, in1, in2)`: `in1 + in2` (delta animation).
    fn add(&self, in1: &Self::Frame, in2: &Self::Frame) -> Self::Frame;

    /// `keyFrameMulRecipCB(frame, start)`: turns the keyframe into a delta from `start`, in
    /// place.
    fn mul_recip(&self, key: &mut KeyFrame<Self::Key>, start: &Self::Frame, custom: &Self::Custom);

    /// The keyframe conversion of `RtAnimAnimationMakeDelta`: applies
    /// [`mul_recip`](Scheme::mul_recip) to each listed keyframe with its node's start frame.
    /// A scheme whose custom data depends on the keyframe values (RtCmpKey's translation
    /// range) overrides it to update the custom data too.
    fn make_delta(
        &self,
        frames: &mut [KeyFrame<Self::Key>],
        custom: &mut Self::Custom,
        starts: &[(usize, Self::Frame)],
    ) {
        for (i, start) in starts {
            if let Some(k) = frames.get_mut(*i) {
                self.mul_recip(k, start, custom);
            }
        }
    }

    /// `keyFrameStreamReadCB(stream, anim)`: reads `num_frames` keyframes and the custom data.
    /// Previous-frame offsets go through `links`. The reader is bounded by the chunk: check the
    /// count against what is left before allocating.
    fn stream_read(
        &self,
        r: &mut Reader<'_>,
        num_frames: usize,
        links: &mut PrevLinks,
    ) -> Result<StreamedKeyFrames<Self>>;

    /// `keyFrameStreamWriteCB(anim, stream)`: writes the keyframes and the custom data.
    fn stream_write(
        &self,
        frames: &[KeyFrame<Self::Key>],
        custom: &Self::Custom,
        links: &PrevLinks,
        w: &mut Writer,
    );

    /// `keyFrameStreamGetSizeCB(anim)`: the byte size [`stream_write`](Scheme::stream_write)
    /// produces for `num_frames` keyframes.
    fn stream_size(&self, num_frames: usize, custom: &Self::Custom) -> usize;
}

/// The callbacks an interpolator copies from a scheme (`keyFrameApplyCB`, `keyFrameBlendCB`,
/// `keyFrameAddCB` of `RtAnimInterpolator`): those that work on interpolated frames alone, so
/// they need no animation. Every [`Scheme`] provides them.
pub trait KeyFrameCallbacks<F: InterpFrame>: Send + Sync {
    /// The scheme's ID and sizes.
    fn scheme_info(&self) -> SchemeInfo;
    /// `keyFrameApplyCB` (`RtAnimKeyFrameApply`).
    fn apply_frame(&self, frame: &F) -> F::Output;
    /// `keyFrameBlendCB` (`RtAnimKeyFrameBlend`).
    fn blend_frames(&self, in1: &F, in2: &F, alpha: f32) -> F;
    /// `keyFrameAddCB` (`RtAnimKeyFrameAddTogether`).
    fn add_frames(&self, in1: &F, in2: &F) -> F;
}

impl<S: Scheme> KeyFrameCallbacks<S::Frame> for S {
    fn scheme_info(&self) -> SchemeInfo {
        self.info()
    }
    fn apply_frame(&self, frame: &S::Frame) -> <S::Frame as InterpFrame>::Output {
        self.apply(frame)
    }
    fn blend_frames(&self, in1: &S::Frame, in2: &S::Frame, alpha: f32) -> S::Frame {
        self.blend(in1, in2, alpha)
    }
    fn add_frames(&self, in1: &S::Frame, in2: &S::Frame) -> S::Frame {
        self.add(in1, in2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prev_links_round_trip() {
        let mut l = PrevLinks::new(36);
        assert_eq!(l.decode(0, -211_353_664), None);
        assert_eq!(l.decode(1, -211_353_664), None);
        assert_eq!(l.decode(2, 0), Some(0));
        assert_eq!(l.decode(3, 108), None, "a link must point backwards");
        assert_eq!(
            l.decode(4, 37),
            None,
            "a link must be a multiple of the size"
        );
        assert_eq!(l.encode(0, None), -211_353_664);
        assert_eq!(l.encode(3, None), 108);
        assert_eq!(l.encode(4, None), 37);
        assert_eq!(l.encode(2, Some(0)), 0);
        assert_eq!(l.encode(9, None), -36);
    }
}
