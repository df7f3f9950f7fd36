//! The registry of interpolation schemes (`RtAnimInitialize`,
//! `RtAnimRegisterInterpolationScheme`, `RtAnimGetInterpolatorInfo`): schemes by type ID, and
//! the reading of animations whose scheme the stream names. No global state: an application
//! owns its registry, as an engine owns its plugin registries.

use std::any::Any;
use std::fmt;
use std::path::Path;
use std::sync::Arc;

use rw_core::anim_chunk::AnimChunk;
use rw_core::error::{Error, ErrorKind, Result, ResultExt};
use rw_core::stream::ids::ANIM_ANIMATION;
use rw_core::stream::{ChunkRef, Reader};

use super::animation::{peek_type_id, with_anim_chunk_ref, Animation, AnyAnimation};
use super::scheme::{InterpFrame, KeyFrameCallbacks, Scheme, SchemeInfo};

/// The most schemes `RtAnimRegisterInterpolationScheme` accepts, as in RenderWare 3.7.
pub const MAX_SCHEMES: usize = 16;

/// `rwID_ANIMTOOLKIT`: RtAnim's engine plugin ID.
pub const ANIM_TOOLKIT_ID: u32 = 0x1B7;

trait RegisteredScheme: Send + Sync {
    fn info(&self) -> SchemeInfo;
    fn read(&self, c: &ChunkRef<'_>) -> Result<AnyAnimation>;
    fn create(&self, num_frames: usize, flags: i32, duration: f32) -> AnyAnimation;
    /// `Arc<dyn KeyFrameCallbacks<S::Frame>>`.
    fn callbacks(&self) -> &(dyn Any + Send + Sync);
    /// `Arc<S>`.
    fn scheme(&self) -> &(dyn Any + Send + Sync);
}

struct Entry<S: Scheme> {
    scheme: Arc<S>,
    callbacks: Arc<dyn KeyFrameCallbacks<S::Frame>>,
}

impl<S: Scheme> RegisteredScheme for Entry<S> {
    fn info(&self) -> SchemeInfo {
        self.scheme.info()
    }
    fn read(&self, c: &ChunkRef<'_>) -> Result<AnyAnimation> {
        Animation::stream_read(self.scheme.clone(), c).map(Animation::into_any)
    }
    fn create(&self, num_frames: usize, flags: i32, duration: f32) -> AnyAnimation {
        Animation::new(self.scheme.clone(), num_frames, flags, duration).into_any()
    }
    fn callbacks(&self) -> &(dyn Any + Send + Sync) {
        &self.callbacks
    }
    fn scheme(&self) -> &(dyn Any + Send + Sync) {
        &self.scheme
    }
}

/// The interpolation schemes known to an application (`RtAnimInitialize` creates an empty
/// one). Cloning shares the registered schemes.
#[derive(Clone, Default)]
pub struct AnimRegistry {
    schemes: Vec<Arc<dyn RegisteredScheme>>,
}

impl fmt::Debug for AnimRegistry {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_list()
            .entries(self.schemes.iter().map(|s| s.info()))
            .finish()
    }
}

impl AnimRegistry {
    /// `RtAnimInitialize`: a registry without schemes.
    pub fn new() -> AnimRegistry {
        AnimRegistry::default()
    }

    /// `RtAnimRegisterInterpolationScheme(&info)`: adds a scheme. Fails
    /// (`E_RT_ANIM_INTERP_IDINUSE`) if its type ID is taken and
    /// (`E_RT_ANIM_INTERP_BLOCKFULL`) when 16 schemes are registered.
    pub fn register<S: Scheme>(&mut self, scheme: Arc<S>) -> Result<()> {
        let id = scheme.info().type_id;
        if self.entry(id).is_some() {
            return Err(Error::usage(format!(
                "interpolation scheme type ID 0x{id:X} is already registered"
            )));
        }
        if self.schemes.len() >= MAX_SCHEMES {
            return Err(Error::usage(format!(
                "no room for interpolation scheme 0x{id:X}: {MAX_SCHEMES} schemes are registered"
            )));
        }
        let callbacks: Arc<dyn KeyFrameCallbacks<S::Frame>> = scheme.clone();
        self.schemes.push(Arc::new(Entry { scheme, callbacks }));
        Ok(())
    }

    fn entry(&self, type_id: i32) -> Option<&Arc<dyn RegisteredScheme>> {
        self.schemes.iter().find(|s| s.info().type_id == type_id)
    }

    /// `RtAnimGetInterpolatorInfo(typeID)`: the scheme's ID and sizes, if registered.
    pub fn interpolator_info(&self, type_id: i32) -> Option<SchemeInfo> {
        self.entry(type_id).map(|s| s.info())
    }

    /// The registered schemes' `RtAnimInterpolatorInfo`s, in registration order.
    pub fn schemes(&self) -> impl Iterator<Item = SchemeInfo> + '_ {
        self.schemes.iter().map(|s| s.info())
    }

    /// The scheme registered under `type_id` (`RtAnimGetInterpolatorInfo`), if it is an `S`.
    pub fn scheme<S: Scheme>(&self, type_id: i32) -> Option<Arc<S>> {
        self.entry(type_id)?
            .scheme()
            .downcast_ref::<Arc<S>>()
            .cloned()
    }

    /// The frame callbacks of the scheme registered under `type_id`, if its interpolated
    /// frames are `F` (what `RtAnimInterpolatorSetKeyFrameCallBacks` installs).
    pub fn callbacks<F: InterpFrame>(&self, type_id: i32) -> Option<Arc<dyn KeyFrameCallbacks<F>>> {
        self.entry(type_id)?
            .callbacks()
            .downcast_ref::<Arc<dyn KeyFrameCallbacks<F>>>()
            .cloned()
    }

    /// `RtAnimAnimationCreate(typeID, numFrames, flags, duration)`: an animation of default
    /// keyframes of a registered scheme; `None` if `type_id` is not registered.
    pub fn create_animation(
        &self,
        type_id: i32,
        num_frames: usize,
        flags: i32,
        duration: f32,
    ) -> Option<AnyAnimation> {
        self.entry(type_id)
            .map(|s| s.create(num_frames, flags, duration))
    }

    /// `RtAnimAnimationStreamRead`: reads a 0x1B chunk with the scheme its body names. Fails if
    /// the version is not 0x100, the scheme is not registered, or the data does not fit.
    pub fn stream_read(&self, c: &ChunkRef<'_>) -> Result<AnyAnimation> {
        if c.type_id != ANIM_ANIMATION {
            return Err(Error::invalid(
                c.offset,
                format!("chunk 0x{:X} is not an animation (0x1B)", c.type_id),
            ));
        }
        let type_id = peek_type_id(c).within("anim animation")?;
        let s = self.entry(type_id).ok_or_else(|| {
            Error::invalid(
                c.payload_offset + 4,
                format!("interpolation scheme 0x{type_id:X} is not registered"),
            )
            .within("anim animation")
        })?;
        s.read(c)
    }

    /// `RtAnimAnimationStreamRead` of a core [`AnimChunk`] (e.g. an entry of a UV animation
    /// dictionary). Offsets in errors are relative to the chunk.
    pub fn from_anim_chunk(&self, chunk: &AnimChunk) -> Result<AnyAnimation> {
        with_anim_chunk_ref(chunk, |c| self.stream_read(c))
    }

    /// `RtAnimAnimationRead` on bytes: finds the first top-level animation chunk
    /// (`RwStreamFindChunk(rwID_ANIMANIMATION)`) and reads it.
    pub fn read_anm(&self, bytes: &[u8]) -> Result<AnyAnimation> {
        let mut r = Reader::new(bytes, 0);
        while !r.is_empty() {
            let c = r.chunk()?;
            if c.type_id == ANIM_ANIMATION {
                return self.stream_read(&c);
            }
        }
        Err(Error::new(0, ErrorKind::MissingChunk("anim animation")))
    }

    /// `RtAnimAnimationRead(filename)`: reads an `.anm` file.
    pub fn read_file(&self, path: impl AsRef<Path>) -> Result<AnyAnimation> {
        let bytes = std::fs::read(path)?;
        self.read_anm(&bytes)
    }
}
