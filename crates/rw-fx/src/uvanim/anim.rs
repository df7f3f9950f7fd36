//! `RpUVAnim`: an `RtAnimAnimation` of one of the two UV schemes with the UV custom data —
//! name, node-to-channel map — shared through `Arc` (spec ch19 §1.2, §2.1).
//!
//! Reference counting is `Arc`'s: `RpUVAnimAddRef` is `Arc::clone`, `RpUVAnimDestroy` is
//! dropping an `Arc`, and [`ref_count`] is the observable `refCount`. A dictionary holds one
//! reference per entry and every material slot's interpolator one on its animation.

use std::any::Any;
use std::sync::Arc;

use rw_anim::anim::{
    Animation, AnyAnimation, KeyFrame, KeyFrameCallbacks, PlayableAnimation, SchemeInfo,
};
use rw_core::dict::DictEntry;
use rw_core::error::{Error, Result};
use rw_core::stream::{ChunkRef, LibraryId, ReadCtx, Reader, Writer};

use crate::matfx::UvMatrix;

use super::scheme::{
    LinearKeyData, ParamKeyData, UvInterpFrame, UvLinearScheme, UvParamScheme, LINEAR_TYPE_ID,
    PARAM_TYPE_ID,
};
use super::{MAX_SLOTS, NAME_SIZE};

/// `_rpUVAnimCustomData`: what RpUVAnim stores in `RtAnimAnimation::customData`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct UvAnimCustom {
    /// The name, NUL-terminated in 32 bytes (at most 31 characters), as streamed.
    pub name: [u8; NAME_SIZE],
    /// `nodeToUVChannelMap`: the channel of each node; entries past the node count are
    /// unused (junk such as 0xDDDDDDDD in real files, kept for the rewrite; 0 when created).
    pub node_to_channel: [u32; MAX_SLOTS],
    /// The previous-keyframe indices the stream stored for the nodes' first keyframes
    /// (junk written by RenderWare), kept so that a rewrite is byte-identical; empty for
    /// animations built in code.
    pub stream_initial_prev: Vec<i32>,
}

impl UvAnimCustom {
    /// Custom data with `name` (cut to 31 bytes) and `map` (the rest zero).
    pub fn new(name: &str, map: &[u32]) -> Self {
        let mut c = UvAnimCustom::default();
        c.set_name(name);
        for (d, s) in c.node_to_channel.iter_mut().zip(map) {
            *d = *s;
        }
        c
    }

    /// The name up to its NUL.
    pub fn name(&self) -> String {
        name_of(&self.name)
    }

    /// Sets the name as `strncpy` into 32 bytes with byte 31 forced to NUL.
    pub fn set_name(&mut self, name: &str) {
        self.name = name_bytes(name);
    }
}

/// A 32-byte NUL-padded name buffer from `name` (at most 31 bytes kept).
pub fn name_bytes(name: &str) -> [u8; NAME_SIZE] {
    let mut b = [0u8; NAME_SIZE];
    let src = name.as_bytes();
    let n = src.len().min(NAME_SIZE - 1);
    b[..n].copy_from_slice(&src[..n]);
    b
}

/// The string in a 32-byte name buffer, up to its first NUL.
pub fn name_of(b: &[u8]) -> String {
    let end = b.iter().position(|&x| x == 0).unwrap_or(b.len());
    String::from_utf8_lossy(&b[..end]).into_owned()
}

/// `RpUVAnimKeyFrameType`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KeyFrameType {
    /// `rpUVANIMLINEARKEYFRAMES` (0): scheme 0x1C0.
    Linear,
    /// `rpUVANIMPARAMKEYFRAMES` (1): scheme 0x1C1.
    Param,
}

impl KeyFrameType {
    /// The type of an `RpUVAnimKeyFrameType` value, `None` for anything but 0 and 1.
    pub fn from_raw(v: u32) -> Option<KeyFrameType> {
        match v {
            0 => Some(KeyFrameType::Linear),
            1 => Some(KeyFrameType::Param),
            _ => None,
        }
    }
}

/// The keyframes of an `RpUVAnim`, in the scheme's own type.
#[derive(Debug, Clone, PartialEq)]
pub enum UvKeyFrames {
    /// Linear keyframes (0x1C0).
    Linear(Animation<UvLinearScheme>),
    /// Parametric keyframes (0x1C1).
    Param(Animation<UvParamScheme>),
}

macro_rules! each {
    ($self:expr, $a:ident => $e:expr) => {
        match $self {
            UvKeyFrames::Linear($a) => $e,
            UvKeyFrames::Param($a) => $e,
        }
    };
}

/// `RpUVAnim` (a typedef of `RtAnimAnimation` with UV custom data).
#[derive(Debug, Clone, PartialEq)]
pub struct UvAnim {
    keys: UvKeyFrames,
}

/// `refCount` of an `RpUVAnim`: how many owners (the application's handles, dictionaries,
/// material slots) hold it.
pub fn ref_count(anim: &Arc<UvAnim>) -> usize {
    Arc::strong_count(anim)
}

/// `RpUVAnimAddRef`: another reference to the same animation.
pub fn add_ref(anim: &Arc<UvAnim>) -> Arc<UvAnim> {
    Arc::clone(anim)
}

impl UvAnim {
    /// `RpUVAnimCreate(name, numNodes, numFrames, duration, nodeIndexToUVChannelMap,
    /// keyframeType)`: `num_frames` identity keyframes at time 0 without links, to be filled
    /// with [`UvAnim::key_frame_init`]. `None` for a keyframe type other than 0 or 1, a node
    /// count outside 1..=8, or a map shorter than the node count.
    pub fn create(
        name: &str,
        num_nodes: usize,
        num_frames: usize,
        duration: f32,
        node_to_channel: &[u32],
        key_frame_type: u32,
    ) -> Option<UvAnim> {
        let t = KeyFrameType::from_raw(key_frame_type)?;
        if !(1..=MAX_SLOTS).contains(&num_nodes) || node_to_channel.len() < num_nodes {
            return None;
        }
        let custom = UvAnimCustom::new(name, &node_to_channel[..num_nodes]);
        let keys = match t {
            KeyFrameType::Linear => {
                let mut a = Animation::new(Arc::new(UvLinearScheme), num_frames, 0, duration);
                a.custom = custom;
                UvKeyFrames::Linear(a)
            }
            KeyFrameType::Param => {
                let mut a = Animation::new(Arc::new(UvParamScheme), num_frames, 0, duration);
                a.custom = custom;
                UvKeyFrames::Param(a)
            }
        };
        Some(UvAnim { keys })
    }

    /// An animation from one track of `(time, matrix)` per node (node `n` on channel
    /// `node_to_channel[n]`), sorted into RtAnim order as the SDK's uvanim example does.
    /// Every track must start at 0 and end at the same time (the duration).
    pub fn from_tracks(
        name: &str,
        node_to_channel: &[u32],
        key_frame_type: KeyFrameType,
        tracks: Vec<Vec<(f32, UvMatrix)>>,
    ) -> Result<UvAnim> {
        if !(1..=MAX_SLOTS).contains(&tracks.len()) || node_to_channel.len() < tracks.len() {
            return Err(Error::usage(format!(
                "RpUVAnimCreate: {} nodes with {} channel map entries (1..=8 nodes, one entry each)",
                tracks.len(),
                node_to_channel.len()
            )));
        }
        let custom = UvAnimCustom::new(name, &node_to_channel[..tracks.len()]);
        let keys = match key_frame_type {
            KeyFrameType::Linear => {
                let t = tracks
                    .into_iter()
                    .map(|t| {
                        t.into_iter()
                            .map(|(time, m)| (time, LinearKeyData { uv: m.to_array() }))
                            .collect()
                    })
                    .collect();
                let mut a = Animation::from_tracks(Arc::new(UvLinearScheme), t, 0)?;
                a.custom = custom;
                UvKeyFrames::Linear(a)
            }
            KeyFrameType::Param => {
                let t = tracks
                    .into_iter()
                    .map(|t| {
                        t.into_iter()
                            .map(|(time, m)| (time, ParamKeyData::from_matrix(&m)))
                            .collect()
                    })
                    .collect();
                let mut a = Animation::from_tracks(Arc::new(UvParamScheme), t, 0)?;
                a.custom = custom;
                UvKeyFrames::Param(a)
            }
        };
        Ok(UvAnim { keys })
    }

    /// The stand-in RpUVAnim's material reader makes for a name missing from the current
    /// dictionary (R‑UV‑3): linear, 1 node on channel 0, identity keyframes at 0 and 1,
    /// duration 1.
    pub fn placeholder(name: &str) -> UvAnim {
        let id = LinearKeyData::default();
        let frames = vec![
            KeyFrame::new(None, 0.0, id),
            KeyFrame::new(Some(0), 1.0, id),
        ];
        let mut a = Animation::from_frames(Arc::new(UvLinearScheme), frames, 0, 1.0);
        a.custom = UvAnimCustom::new(name, &[0]);
        UvAnim {
            keys: UvKeyFrames::Linear(a),
        }
    }

    /// The keyframes in the scheme's type.
    pub fn keys(&self) -> &UvKeyFrames {
        &self.keys
    }

    /// The keyframes, mutable (before the animation is shared).
    pub fn keys_mut(&mut self) -> &mut UvKeyFrames {
        &mut self.keys
    }

    /// The custom data.
    pub fn custom(&self) -> &UvAnimCustom {
        each!(&self.keys, a => &a.custom)
    }

    /// The custom data, mutable.
    pub fn custom_mut(&mut self) -> &mut UvAnimCustom {
        each!(&mut self.keys, a => &mut a.custom)
    }

    /// `RpUVAnimGetName`.
    pub fn name(&self) -> String {
        self.custom().name()
    }

    /// `RpUVAnimGetUVNodeToChannelMap`: all eight entries (only the first
    /// [`UvAnim::num_nodes`] mean anything).
    pub fn node_to_channel_map(&self) -> &[u32; MAX_SLOTS] {
        &self.custom().node_to_channel
    }

    /// `RtAnimAnimationGetTypeID`: 0x1C0 or 0x1C1.
    pub fn type_id(&self) -> i32 {
        match self.keys {
            UvKeyFrames::Linear(_) => LINEAR_TYPE_ID,
            UvKeyFrames::Param(_) => PARAM_TYPE_ID,
        }
    }

    /// `RtAnimAnimation` `duration`.
    pub fn duration(&self) -> f32 {
        each!(&self.keys, a => a.duration)
    }

    /// `RtAnimAnimation` `numFrames`.
    pub fn num_frames(&self) -> usize {
        each!(&self.keys, a => a.num_frames())
    }

    /// `RtAnimAnimationGetNumNodes`: derived from the keyframe links.
    pub fn num_nodes(&self) -> Option<usize> {
        each!(&self.keys, a => a.num_nodes())
    }

    /// The `time` and `prevFrame` of keyframe `i`.
    pub fn key_header(&self, i: usize) -> Option<(f32, Option<u32>)> {
        each!(&self.keys, a => a.frames.get(i).map(|k| (k.time, k.prev)))
    }

    /// The matrix of keyframe `i` (R‑UV‑12).
    pub fn key_matrix(&self, i: usize) -> Option<UvMatrix> {
        match &self.keys {
            UvKeyFrames::Linear(a) => a.frames.get(i).map(|k| UvMatrix::from_array(k.data.uv)),
            UvKeyFrames::Param(a) => a.frames.get(i).map(|k| k.data.to_matrix()),
        }
    }

    /// `RpUVAnimKeyFrameInit(anim, keyFrame, prevFrame, time, matrix)`: sets keyframe
    /// `index`'s link and time and converts `matrix` with the animation's scheme (R‑UV‑10,
    /// R‑UV‑11).
    pub fn key_frame_init(
        &mut self,
        index: usize,
        prev: Option<u32>,
        time: f32,
        matrix: &UvMatrix,
    ) -> Result<()> {
        let bad = || {
            Error::usage(format!(
                "RpUVAnimKeyFrameInit: keyframe {index} or previous keyframe {prev:?} is out of range"
            ))
        };
        let n = self.num_frames();
        if index >= n || prev.is_some_and(|p| p as usize >= n) {
            return Err(bad());
        }
        match &mut self.keys {
            UvKeyFrames::Linear(a) => {
                a.frames[index] = KeyFrame::new(
                    prev,
                    time,
                    LinearKeyData {
                        uv: matrix.to_array(),
                    },
                );
                a.clear_prev_links();
            }
            UvKeyFrames::Param(a) => {
                a.frames[index] = KeyFrame::new(prev, time, ParamKeyData::from_matrix(matrix));
                a.clear_prev_links();
            }
        }
        self.custom_mut().stream_initial_prev.clear();
        Ok(())
    }

    /// Checks that an interpolator of `num_nodes` nodes can play the animation.
    pub fn validate(&self, num_nodes: usize) -> Result<()> {
        each!(&self.keys, a => a.validate(num_nodes))
    }

    /// `RpUVAnimStreamRead` (`RtAnimAnimationStreamRead`) of a 0x1B chunk with UV keyframes.
    pub fn stream_read(c: &ChunkRef<'_>) -> Result<UvAnim> {
        let mut r = c.reader();
        let _version = r.i32()?;
        let type_id = r.i32()?;
        let keys = match type_id {
            LINEAR_TYPE_ID => {
                UvKeyFrames::Linear(Animation::stream_read(Arc::new(UvLinearScheme), c)?)
            }
            PARAM_TYPE_ID => {
                UvKeyFrames::Param(Animation::stream_read(Arc::new(UvParamScheme), c)?)
            }
            t => {
                return Err(Error::invalid(
                    c.payload_offset + 4,
                    format!("animation scheme 0x{t:X} is not a UV animation scheme"),
                ))
            }
        };
        Ok(UvAnim { keys })
    }

    /// `RpUVAnimStreamRead` on bytes holding one 0x1B chunk.
    pub fn from_bytes(bytes: &[u8]) -> Result<UvAnim> {
        let c = Reader::new(bytes, 0).chunk()?;
        UvAnim::stream_read(&c)
    }

    /// An animation a registry read (`RtAnimAnimationStreamRead` through the registered
    /// schemes), if it has UV keyframes.
    pub fn from_any(a: AnyAnimation) -> Option<UvAnim> {
        if a.is::<UvLinearScheme>() {
            a.downcast::<UvLinearScheme>().map(|a| UvAnim {
                keys: UvKeyFrames::Linear(a),
            })
        } else {
            a.downcast::<UvParamScheme>().map(|a| UvAnim {
                keys: UvKeyFrames::Param(a),
            })
        }
    }

    /// `RpUVAnimStreamWrite` (`RtAnimAnimationStreamWrite`): the 0x1B chunk.
    pub fn write(&self, w: &mut Writer) {
        each!(&self.keys, a => a.write(w))
    }

    /// `RpUVAnimStreamGetSize`: the chunk's payload size.
    pub fn stream_size(&self) -> usize {
        each!(&self.keys, a => a.stream_size())
    }

    /// The chunk's bytes.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut w = Writer::new();
        self.write(&mut w);
        w.into_bytes()
    }

    /// Sets the chunk stamp written.
    pub fn set_library_id(&mut self, id: LibraryId) {
        each!(&mut self.keys, a => a.set_library_id(id))
    }
}

impl PlayableAnimation<UvInterpFrame> for UvAnim {
    fn scheme_info(&self) -> SchemeInfo {
        each!(&self.keys, a => a.info())
    }
    fn key_frame_callbacks(&self) -> Arc<dyn KeyFrameCallbacks<UvInterpFrame>> {
        each!(&self.keys, a => PlayableAnimation::key_frame_callbacks(a))
    }
    fn duration(&self) -> f32 {
        UvAnim::duration(self)
    }
    fn num_frames(&self) -> usize {
        UvAnim::num_frames(self)
    }
    #[inline]
    fn key_time(&self, index: usize) -> f32 {
        each!(&self.keys, a => PlayableAnimation::key_time(a, index))
    }
    #[inline]
    fn key_prev(&self, index: usize) -> Option<u32> {
        each!(&self.keys, a => PlayableAnimation::key_prev(a, index))
    }
    fn interpolate_nodes(&self, pairs: &[[u32; 2]], time: f32, out: &mut [UvInterpFrame]) {
        each!(&self.keys, a => a.interpolate_nodes(pairs, time, out))
    }
    fn validate(&self, num_nodes: usize) -> Result<()> {
        UvAnim::validate(self, num_nodes)
    }
    fn as_any(&self) -> &dyn Any {
        self
    }
}

impl DictEntry for UvAnim {
    /// `RpUVAnimGetName` (the schema's get-name callback).
    fn name(&self) -> String {
        UvAnim::name(self)
    }
    /// `RtAnimAnimationStreamRead` (the schema's stream-read callback).
    fn stream_read(c: &ChunkRef<'_>, _ctx: &mut ReadCtx<'_>) -> Result<Self> {
        UvAnim::stream_read(c)
    }
    /// `RtAnimAnimationStreamWrite` (the schema's stream-write callback).
    fn stream_write(&self, w: &mut Writer) {
        self.write(w);
    }
}
