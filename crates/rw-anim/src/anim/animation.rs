//! `RtAnimAnimation` (User Guide Volume II §17.3): keyframes of one scheme, duration, flags,
//! and their `.anm` stream (chunk 0x1B, spec §4.2).
//!
//! [`Animation<S>`] holds the keyframes in the scheme's own type. [`AnyAnimation`] is an
//! animation of a scheme known only at run time (what a registry reads from a stream); it
//! writes back, plays, and downcasts to the typed animation.

use std::any::{Any, TypeId};
use std::fmt;
use std::path::Path;
use std::sync::Arc;

use rw_core::anim_chunk::AnimChunk;
use rw_core::error::{Error, Result, ResultExt};
use rw_core::stream::ids::ANIM_ANIMATION;
use rw_core::stream::{ChunkRef, LibraryId, Reader, Writer};

use super::order::{self, derive_num_nodes, validate_keyframes, NodeKey};
use super::play::PlayState;
use super::scheme::{
    InterpFrame, KeyFrame, KeyFrameCallbacks, PairCache, PrevLinks, Scheme, SchemeInfo,
};

/// `rtANIMSTREAMCURRENTVERSION`: the version word of every ANM body.
pub const ANIM_STREAM_VERSION: i32 = 0x100;

/// Bytes of the ANM body before the keyframes (`RtAnimAnimationStreamWrite`'s header):
/// version, type ID, keyframe count, flags, duration.
pub const ANIM_HEADER_SIZE: usize = 20;

/// An `RtAnimAnimation` as an `RtAnimInterpolator` plays it: the keyframe headers, the interpolation of one
/// node's pair, and the scheme's frame callbacks. Implemented by every [`Animation<S>`]; an
/// [`Interpolator`](super::Interpolator) holds its current animation as
/// `Arc<dyn PlayableAnimation<F>>` (`pCurrentAnim`).
pub trait PlayableAnimation<F: InterpFrame>: Send + Sync + 'static {
    /// The scheme's ID and sizes (`interpInfo`).
    fn scheme_info(&self) -> SchemeInfo;
    /// The callbacks an interpolator copies when the animation is set.
    fn key_frame_callbacks(&self) -> Arc<dyn KeyFrameCallbacks<F>>;
    /// `duration`.
    fn duration(&self) -> f32;
    /// `numFrames`.
    fn num_frames(&self) -> usize;
    /// The `time` of keyframe `index` (NaN past the end).
    fn key_time(&self, index: usize) -> f32;
    /// The `prevFrame` of keyframe `index` (`None` past the end).
    fn key_prev(&self, index: usize) -> Option<u32>;
    /// `keyFrameInterpolateCB` for every node: `out[n]` = the interpolation of the keyframe
    /// pair `pairs[n]` at `time` (nodes whose pair is out of range are left alone).
    fn interpolate_nodes(&self, pairs: &[[u32; 2]], time: f32, out: &mut [F]);
    /// [`interpolate_nodes`](PlayableAnimation::interpolate_nodes) with the interpolator's
    /// [`PairCache`] (the same results); the default ignores the cache.
    fn interpolate_nodes_cached(
        &self,
        pairs: &[[u32; 2]],
        time: f32,
        out: &mut [F],
        cache: &mut PairCache,
    ) {
        let _ = cache;
        self.interpolate_nodes(pairs, time, out);
    }
    /// Whether an interpolator of `num_nodes` nodes can play the animation
    /// ([`validate_keyframes`]).
    fn validate(&self, num_nodes: usize) -> Result<()>;
    /// The animation as `Any`, to downcast to its [`Animation<S>`].
    fn as_any(&self) -> &dyn Any;
}

/// `RtAnimAnimation`: keyframes of scheme `S`, the duration and the flags.
///
/// The keyframes are public for procedural modification (§17.7.1); an interpolator checks the
/// layout ([`validate_keyframes`]) when the animation is set on it. An animation being played
/// is shared (`Arc`), so it cannot change under an interpolator.
pub struct Animation<S: Scheme> {
    scheme: Arc<S>,
    /// `RtAnimAnimation` `flags`: "for future expansion" (0 in practice); stored and streamed verbatim.
    pub flags: i32,
    /// `RtAnimAnimation` `duration`: time between the first and last keyframes, in seconds.
    pub duration: f32,
    /// `RtAnimAnimation` `pFrames`: the keyframes, in the order of §17.3.3.
    pub frames: Vec<KeyFrame<S::Key>>,
    /// `RtAnimAnimation` `customData` (RenderWare 3.7).
    pub custom: S::Custom,
    links: PrevLinks,
    trailing: Vec<u8>,
    library_id: LibraryId,
}

impl<S: Scheme> Clone for Animation<S> {
    fn clone(&self) -> Self {
        Animation {
            scheme: self.scheme.clone(),
            flags: self.flags,
            duration: self.duration,
            frames: self.frames.clone(),
            custom: self.custom.clone(),
            links: self.links.clone(),
            trailing: self.trailing.clone(),
            library_id: self.library_id,
        }
    }
}

impl<S: Scheme> fmt::Debug for Animation<S> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Animation")
            .field("type_id", &self.type_id())
            .field("flags", &self.flags)
            .field("duration", &self.duration)
            .field("num_frames", &self.frames.len())
            .field("custom", &self.custom)
            .finish_non_exhaustive()
    }
}

impl<S: Scheme> PartialEq for Animation<S> {
    /// Same scheme ID, flags, duration (bitwise), keyframes, custom data, kept stream values
    /// and stamp.
    fn eq(&self, o: &Self) -> bool {
        self.type_id() == o.type_id()
            && self.flags == o.flags
            && self.duration.to_bits() == o.duration.to_bits()
            && self.frames == o.frames
            && self.custom == o.custom
            && self.links == o.links
            && self.trailing == o.trailing
            && self.library_id == o.library_id
    }
}

impl<S: Scheme> Animation<S> {
    /// `RtAnimAnimationCreate(typeID, numFrames, flags, duration)`: an animation of
    /// `num_frames` default keyframes (no links, time 0) of `scheme`.
    pub fn new(scheme: Arc<S>, num_frames: usize, flags: i32, duration: f32) -> Self {
        Self::from_frames(
            scheme,
            vec![KeyFrame::default(); num_frames],
            flags,
            duration,
        )
    }

    /// `RtAnimAnimationCreate` with the keyframes filled in (already in the order of §17.3.3).
    pub fn from_frames(
        scheme: Arc<S>,
        frames: Vec<KeyFrame<S::Key>>,
        flags: i32,
        duration: f32,
    ) -> Self {
        let links = PrevLinks::new(scheme.info().anim_key_frame_size);
        Animation {
            scheme,
            flags,
            duration,
            frames,
            custom: S::Custom::default(),
            links,
            trailing: Vec::new(),
            library_id: LibraryId::DEFAULT,
        }
    }

    /// `RtAnimAnimationCreate` from one track of `(time, keyframe)` per node, in node order (what an
    /// exporter produces): sorted by [`order::sort_keyframes`]. Every track must start at time 0
    /// and end at the same time, which becomes the duration (R-KF-3); times must increase.
    pub fn from_tracks(
        scheme: Arc<S>,
        tracks: Vec<Vec<(f32, S::Key)>>,
        flags: i32,
    ) -> Result<Self> {
        let mut duration = None;
        for (n, track) in tracks.iter().enumerate() {
            let (Some(first), Some(last)) = (track.first(), track.last()) else {
                return Err(Error::invalid(0, format!("node {n} has no keyframes")));
            };
            if first.0 != 0.0 {
                return Err(Error::invalid(
                    0,
                    format!("node {n} starts at time {} instead of 0", first.0),
                ));
            }
            match duration {
                None => duration = Some(last.0),
                Some(d) if d == last.0 => {}
                Some(d) => {
                    return Err(Error::invalid(
                        0,
                        format!("node {n} ends at time {} while node 0 ends at {d}", last.0),
                    ))
                }
            }
        }
        let duration =
            duration.ok_or_else(|| Error::invalid(0, "an animation needs at least one node"))?;
        let keys = tracks
            .into_iter()
            .enumerate()
            .flat_map(|(n, t)| {
                t.into_iter().map(move |(time, data)| NodeKey {
                    node: n as u32,
                    time,
                    data,
                })
            })
            .collect();
        let (frames, _) = order::sort_keyframes(keys)?;
        Ok(Self::from_frames(scheme, frames, flags, duration))
    }

    /// The scheme (`RtAnimAnimation` `interpInfo`).
    pub fn scheme(&self) -> &Arc<S> {
        &self.scheme
    }

    /// The scheme's ID and sizes (`RtAnimGetInterpolatorInfo` of the animation's type).
    pub fn info(&self) -> SchemeInfo {
        self.scheme.info()
    }

    /// `RtAnimAnimationGetTypeID`.
    pub fn type_id(&self) -> i32 {
        self.scheme.info().type_id
    }

    /// `RtAnimAnimation` `numFrames`.
    pub fn num_frames(&self) -> usize {
        self.frames.len()
    }

    /// `RtAnimAnimationGetNumNodes`: node 0's second keyframe's index (R-KF-7).
    pub fn num_nodes(&self) -> Option<usize> {
        derive_num_nodes(&self.frames)
    }

    /// Checks the keyframe layout for `num_nodes` nodes ([`validate_keyframes`]), as
    /// `RtAnimInterpolatorSetCurrentAnim` does.
    pub fn validate(&self, num_nodes: usize) -> Result<()> {
        validate_keyframes(&self.frames, num_nodes, self.duration)
    }

    /// The chunk stamp `RtAnimAnimationStreamWrite` writes (read from the stream, or 3.7.0.2).
    pub fn library_id(&self) -> LibraryId {
        self.library_id
    }

    /// Sets the chunk stamp `RtAnimAnimationStreamWrite` writes.
    pub fn set_library_id(&mut self, id: LibraryId) {
        self.library_id = id;
    }

    /// The `prevFrame` values `RtAnimAnimationStreamRead` kept for keyframes without a link.
    pub fn prev_links(&self) -> &PrevLinks {
        &self.links
    }

    /// Forgets the kept `prevFrame` stream values (call after reordering keyframes; unlinked
    /// keyframes are then written as `−keyFrameSize`).
    pub fn clear_prev_links(&mut self) {
        self.links.clear();
    }

    /// Bytes after the scheme data in the chunk `RtAnimAnimationStreamRead` read (kept for a
    /// byte-identical rewrite).
    pub fn trailing_bytes(&self) -> &[u8] {
        &self.trailing
    }

    /// `RtAnimAnimationMakeDelta(anim, numNodes, time)`: turns the keyframes, in place, into
    /// deltas from the animation's state at `time` (R-AD-2): the animation is sampled at `time`,
    /// then each node's keyframes, walked from its first one up to the one at `duration`, are
    /// converted by the scheme's `keyFrameMulRecipCB` with that node's sampled frame.
    pub fn make_delta(&mut self, num_nodes: usize, time: f32) -> Result<()> {
        if !time.is_finite() {
            return Err(Error::usage(format!(
                "RtAnimAnimationMakeDelta: time {time} is not finite"
            )));
        }
        self.validate(num_nodes)?;
        let mut st = PlayState::<S::Frame>::new(num_nodes);
        st.start(self);
        if time > 0.0 {
            st.add(self, time, -1.0);
        } else if time < 0.0 {
            st.sub(self, -time, -1.0);
        }
        let mut next = vec![u32::MAX; self.frames.len()];
        for (i, k) in self.frames.iter().enumerate() {
            if let Some(p) = k.prev {
                if let Some(slot) = next.get_mut(p as usize) {
                    *slot = i as u32;
                }
            }
        }
        let mut starts = Vec::with_capacity(self.frames.len());
        for (node, start) in st.frames.iter().enumerate() {
            let mut k = node;
            for _ in 0..self.frames.len() {
                starts.push((k, start.clone()));
                if self.frames[k].time == self.duration {
                    break;
                }
                match next[k] {
                    u32::MAX => break,
                    s => k = s as usize,
                }
            }
        }
        self.scheme
            .make_delta(&mut self.frames, &mut self.custom, &starts);
        Ok(())
    }

    /// `RtAnimAnimationStreamGetSize`: the chunk payload size, 20 + the scheme's data.
    pub fn stream_size(&self) -> usize {
        ANIM_HEADER_SIZE
            + self.scheme.stream_size(self.frames.len(), &self.custom)
            + self.trailing.len()
    }

    /// `RtAnimAnimationStreamWrite`: the 0x1B chunk (header and body).
    pub fn write(&self, w: &mut Writer) {
        let m = w.begin(ANIM_ANIMATION, self.library_id);
        w.i32(ANIM_STREAM_VERSION);
        w.i32(self.type_id());
        w.i32(i32::try_from(self.frames.len()).unwrap_or(i32::MAX));
        w.i32(self.flags);
        w.f32(self.duration);
        self.scheme
            .stream_write(&self.frames, &self.custom, &self.links, w);
        w.bytes(&self.trailing);
        w.end(m);
    }

    /// `RtAnimAnimationWrite` to memory: the bytes of an `.anm` file.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut w = Writer::with_capacity(self.stream_size() + 12);
        self.write(&mut w);
        w.into_bytes()
    }

    /// `RtAnimAnimationWrite(anim, filename)`: writes an `.anm` file (through a temporary file
    /// renamed into place).
    pub fn write_file(&self, path: impl AsRef<Path>) -> Result<()> {
        rw_core::file::write_file_atomically(path.as_ref(), &self.to_bytes())
    }

    /// `RtAnimAnimationStreamRead` for a known scheme: reads a 0x1B chunk. The version must be
    /// 0x100 and the type ID the scheme's.
    pub fn stream_read(scheme: Arc<S>, c: &ChunkRef<'_>) -> Result<Self> {
        read_body(scheme, c).within("anim animation")
    }

    /// The animation as a type-erased [`AnyAnimation`] (an `RtAnimAnimation` of any scheme).
    pub fn into_any(self) -> AnyAnimation {
        AnyAnimation(Box::new(self))
    }
}

/// The fields of the ANM body header.
struct Header {
    type_id: i32,
    num_frames: i32,
    flags: i32,
    duration: f32,
}

fn read_header(r: &mut Reader<'_>) -> Result<Header> {
    let version = r.i32()?;
    if version != ANIM_STREAM_VERSION {
        return Err(Error::invalid(
            r.offset() - 4,
            format!("anim stream version 0x{version:X} (expected 0x100)"),
        ));
    }
    let type_id = r.i32()?;
    let num_frames = r.i32()?;
    let flags = r.i32()?;
    let duration = r.f32()?;
    if num_frames < 0 {
        return Err(Error::invalid(
            r.offset() - 12,
            format!("negative keyframe count {num_frames}"),
        ));
    }
    Ok(Header {
        type_id,
        num_frames,
        flags,
        duration,
    })
}

/// The type ID of a 0x1B chunk's body, if it has one.
pub(crate) fn peek_type_id(c: &ChunkRef<'_>) -> Result<i32> {
    let mut r = c.reader();
    read_header(&mut r).map(|h| h.type_id)
}

fn read_body<S: Scheme>(scheme: Arc<S>, c: &ChunkRef<'_>) -> Result<Animation<S>> {
    if c.type_id != ANIM_ANIMATION {
        return Err(Error::invalid(
            c.offset,
            format!("chunk 0x{:X} is not an animation (0x1B)", c.type_id),
        ));
    }
    let mut r = c.reader();
    let h = read_header(&mut r)?;
    let info = scheme.info();
    if h.type_id != info.type_id {
        return Err(Error::invalid(
            c.payload_offset + 4,
            format!(
                "animation of scheme {} read with scheme {}",
                h.type_id, info.type_id
            ),
        ));
    }
    let mut links = PrevLinks::new(info.anim_key_frame_size);
    let (frames, custom) = scheme.stream_read(&mut r, h.num_frames as usize, &mut links)?;
    let trailing = r.rest().to_vec();
    Ok(Animation {
        scheme,
        flags: h.flags,
        duration: h.duration,
        frames,
        custom,
        links,
        trailing,
        library_id: c.library_id,
    })
}

/// A chunk reference over the bytes of a core [`AnimChunk`] (header and data re-serialised).
pub(crate) fn with_anim_chunk_ref<T>(
    chunk: &AnimChunk,
    f: impl FnOnce(&ChunkRef<'_>) -> Result<T>,
) -> Result<T> {
    let mut w = Writer::new();
    chunk.write(&mut w);
    let bytes = w.into_bytes();
    let c = Reader::new(&bytes, 0).chunk()?;
    f(&c)
}

impl<S: Scheme> PlayableAnimation<S::Frame> for Animation<S> {
    fn scheme_info(&self) -> SchemeInfo {
        self.scheme.info()
    }
    fn key_frame_callbacks(&self) -> Arc<dyn KeyFrameCallbacks<S::Frame>> {
        self.scheme.clone()
    }
    fn duration(&self) -> f32 {
        self.duration
    }
    fn num_frames(&self) -> usize {
        self.frames.len()
    }
    #[inline]
    fn key_time(&self, index: usize) -> f32 {
        self.frames.get(index).map_or(f32::NAN, |k| k.time)
    }
    #[inline]
    fn key_prev(&self, index: usize) -> Option<u32> {
        self.frames.get(index).and_then(|k| k.prev)
    }
    fn interpolate_nodes(&self, pairs: &[[u32; 2]], time: f32, out: &mut [S::Frame]) {
        self.scheme
            .interpolate_nodes(&self.frames, pairs, time, &self.custom, out);
    }
    fn interpolate_nodes_cached(
        &self,
        pairs: &[[u32; 2]],
        time: f32,
        out: &mut [S::Frame],
        cache: &mut PairCache,
    ) {
        self.scheme
            .interpolate_nodes_cached(&self.frames, pairs, time, &self.custom, out, cache);
    }
    fn validate(&self, num_nodes: usize) -> Result<()> {
        Animation::validate(self, num_nodes)
    }
    fn as_any(&self) -> &dyn Any {
        self
    }
}

/// The type-erased operations of an animation.
trait ErasedAnimation: Send + Sync {
    fn info(&self) -> SchemeInfo;
    fn flags(&self) -> i32;
    fn duration(&self) -> f32;
    fn num_frames(&self) -> usize;
    fn num_nodes(&self) -> Option<usize>;
    fn validate(&self, num_nodes: usize) -> Result<()>;
    fn make_delta(&mut self, num_nodes: usize, time: f32) -> Result<()>;
    fn stream_size(&self) -> usize;
    fn write(&self, w: &mut Writer);
    fn frame_type(&self) -> TypeId;
    fn as_any(&self) -> &dyn Any;
    fn as_any_mut(&mut self) -> &mut dyn Any;
    fn into_any(self: Box<Self>) -> Box<dyn Any>;
    /// `Box<Arc<dyn PlayableAnimation<S::Frame>>>`.
    fn into_playable(self: Box<Self>) -> Box<dyn Any>;
    fn clone_box(&self) -> Box<dyn ErasedAnimation>;
    fn debug(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result;
}

impl<S: Scheme> ErasedAnimation for Animation<S> {
    fn info(&self) -> SchemeInfo {
        self.scheme.info()
    }
    fn flags(&self) -> i32 {
        self.flags
    }
    fn duration(&self) -> f32 {
        self.duration
    }
    fn num_frames(&self) -> usize {
        self.frames.len()
    }
    fn num_nodes(&self) -> Option<usize> {
        Animation::num_nodes(self)
    }
    fn validate(&self, num_nodes: usize) -> Result<()> {
        Animation::validate(self, num_nodes)
    }
    fn make_delta(&mut self, num_nodes: usize, time: f32) -> Result<()> {
        Animation::make_delta(self, num_nodes, time)
    }
    fn stream_size(&self) -> usize {
        Animation::stream_size(self)
    }
    fn write(&self, w: &mut Writer) {
        Animation::write(self, w)
    }
    fn frame_type(&self) -> TypeId {
        TypeId::of::<S::Frame>()
    }
    fn as_any(&self) -> &dyn Any {
        self
    }
    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
    fn into_any(self: Box<Self>) -> Box<dyn Any> {
        self
    }
    fn into_playable(self: Box<Self>) -> Box<dyn Any> {
        let arc: Arc<dyn PlayableAnimation<S::Frame>> = Arc::new(*self);
        Box::new(arc)
    }
    fn clone_box(&self) -> Box<dyn ErasedAnimation> {
        Box::new(self.clone())
    }
    fn debug(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self, f)
    }
}

/// An `RtAnimAnimation` whose scheme is known only at run time (read through an
/// [`AnimRegistry`](super::AnimRegistry)).
pub struct AnyAnimation(Box<dyn ErasedAnimation>);

impl Clone for AnyAnimation {
    fn clone(&self) -> Self {
        AnyAnimation(self.0.clone_box())
    }
}

impl fmt::Debug for AnyAnimation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.debug(f)
    }
}

impl AnyAnimation {
    /// The scheme's ID and sizes (`RtAnimGetInterpolatorInfo(RtAnimAnimationGetTypeID(a))`).
    pub fn info(&self) -> SchemeInfo {
        self.0.info()
    }

    /// `RtAnimAnimationGetTypeID`.
    pub fn type_id(&self) -> i32 {
        self.0.info().type_id
    }

    /// `RtAnimAnimation` `flags`.
    pub fn flags(&self) -> i32 {
        self.0.flags()
    }

    /// `RtAnimAnimation` `duration`.
    pub fn duration(&self) -> f32 {
        self.0.duration()
    }

    /// `RtAnimAnimation` `numFrames`.
    pub fn num_frames(&self) -> usize {
        self.0.num_frames()
    }

    /// `RtAnimAnimationGetNumNodes`.
    pub fn num_nodes(&self) -> Option<usize> {
        self.0.num_nodes()
    }

    /// Checks the keyframe layout for `num_nodes` nodes, as `RtAnimInterpolatorSetCurrentAnim`
    /// does.
    pub fn validate(&self, num_nodes: usize) -> Result<()> {
        self.0.validate(num_nodes)
    }

    /// `RtAnimAnimationMakeDelta`.
    pub fn make_delta(&mut self, num_nodes: usize, time: f32) -> Result<()> {
        self.0.make_delta(num_nodes, time)
    }

    /// `RtAnimAnimationStreamGetSize`.
    pub fn stream_size(&self) -> usize {
        self.0.stream_size()
    }

    /// `RtAnimAnimationStreamWrite`.
    pub fn write(&self, w: &mut Writer) {
        self.0.write(w)
    }

    /// `RtAnimAnimationWrite` to memory.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut w = Writer::with_capacity(self.stream_size() + 12);
        self.write(&mut w);
        w.into_bytes()
    }

    /// `RtAnimAnimationWrite(anim, filename)`.
    pub fn write_file(&self, path: impl AsRef<Path>) -> Result<()> {
        rw_core::file::write_file_atomically(path.as_ref(), &self.to_bytes())
    }

    /// The typed `RtAnimAnimation`, if the scheme is `S`.
    pub fn downcast_ref<S: Scheme>(&self) -> Option<&Animation<S>> {
        self.0.as_any().downcast_ref()
    }

    /// The typed `RtAnimAnimation`, mutably, if the scheme is `S`.
    pub fn downcast_mut<S: Scheme>(&mut self) -> Option<&mut Animation<S>> {
        self.0.as_any_mut().downcast_mut()
    }

    /// Whether the animation's scheme (`RtAnimAnimationGetTypeID`) is `S`.
    pub fn is<S: Scheme>(&self) -> bool {
        self.0.as_any().is::<Animation<S>>()
    }

    /// Whether the animation plays on `RtAnimInterpolator`s of frame type `F`.
    pub fn plays_as<F: InterpFrame>(&self) -> bool {
        self.0.frame_type() == TypeId::of::<F>()
    }

    /// The typed `RtAnimAnimation`; `None` (and the animation dropped) if the scheme is not `S` —
    /// check with [`AnyAnimation::is`] first to keep it.
    pub fn downcast<S: Scheme>(self) -> Option<Animation<S>> {
        self.0
            .into_any()
            .downcast::<Animation<S>>()
            .ok()
            .map(|a| *a)
    }

    /// The animation ready for `RtAnimInterpolatorSetCurrentAnim` on frame type `F`; `None` (and the
    /// animation dropped) if its scheme produces another frame type — check with
    /// [`AnyAnimation::plays_as`] first to keep it.
    pub fn into_playable<F: InterpFrame>(self) -> Option<Arc<dyn PlayableAnimation<F>>> {
        self.0
            .into_playable()
            .downcast::<Arc<dyn PlayableAnimation<F>>>()
            .ok()
            .map(|a| *a)
    }
}
