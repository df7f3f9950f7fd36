//! `RpDMorphAnimation`: one frame sequence per delta target, and its stream (chunk 0x1E,
//! `.dma`, §4.7).
//!
//! ```text
//! chunk 0x1E
//!   chunk 0x01 STRUCT
//!     u32 version (0x100), u32 flags, u32 numDMorphTargets n, u32 totalNumFrames
//!     n × { u32 numFrames F; F × { f32 start, end, duration, recipDuration; u32 nextFrame } }
//! ```

use std::path::Path;

use rw_core::error::{Error, Result};
use rw_core::stream::chunk::{split_top_level, Chunk};
use rw_core::stream::ids::STRUCT;
use rw_core::stream::{ChunkRef, LibraryId, Writer};

use super::{ANIMATION_STREAM_VERSION, DMORPH_ANIMATION_ID, NULL_FRAME};

/// Bytes of one streamed frame.
const FRAME_SIZE: usize = 20;

/// `rpDMorphFrame`: the value of one target goes linearly from `start_value` to `end_value`
/// over `duration` seconds, then the target moves on to frame `next_frame` of its sequence
/// ([`NULL_FRAME`]: the animation of the target ends).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DMorphFrame {
    /// `RpDMorphAnimationFrameGetStartValue`.
    pub start_value: f32,
    /// `RpDMorphAnimationFrameGetEndValue`.
    pub end_value: f32,
    /// `RpDMorphAnimationFrameGetDuration` (> 0).
    pub duration: f32,
    /// `1 / duration` (as streamed; the setters recompute it).
    pub recip_duration: f32,
    /// `RpDMorphAnimationFrameGetNext`: a frame index of the same sequence, or [`NULL_FRAME`].
    pub next_frame: u32,
}

impl Default for DMorphFrame {
    /// A frame as `RpDMorphAnimationCreateFrames` leaves it: zeroed, next = NULLFRAME.
    fn default() -> Self {
        DMorphFrame {
            start_value: 0.0,
            end_value: 0.0,
            duration: 0.0,
            recip_duration: 0.0,
            next_frame: NULL_FRAME,
        }
    }
}

/// `RpDMorphAnimation`: per target, a sequence of frames (absent = empty).
#[derive(Debug, Clone, PartialEq)]
pub struct DMorphAnimation {
    sequences: Vec<Vec<DMorphFrame>>,
    /// The struct's `flags` word (0 in every known file), written back as read.
    pub flags: u32,
    /// The 0x1E chunk's stamp.
    pub library_id: LibraryId,
    /// The inner STRUCT chunk's stamp.
    pub struct_library_id: LibraryId,
}

fn usage<T>(msg: String) -> Result<T> {
    Err(Error::usage(msg))
}

impl DMorphAnimation {
    /// `RpDMorphAnimationCreate(numDMorphTargets)`: `n` (> 0) absent sequences.
    pub fn create(num_targets: usize) -> Result<DMorphAnimation> {
        if num_targets == 0 {
            return usage("RpDMorphAnimationCreate: numDMorphTargets must be > 0".into());
        }
        Ok(DMorphAnimation {
            sequences: vec![Vec::new(); num_targets],
            flags: 0,
            library_id: LibraryId::DEFAULT,
            struct_library_id: LibraryId::DEFAULT,
        })
    }

    /// `RpDMorphAnimationGetNumDMorphTargets`.
    pub fn num_dmorph_targets(&self) -> usize {
        self.sequences.len()
    }

    fn sequence_mut(&mut self, target: usize) -> Result<&mut Vec<DMorphFrame>> {
        let n = self.sequences.len();
        self.sequences.get_mut(target).ok_or_else(|| {
            Error::usage(format!(
                "DMorph animation: target {target} of {n} sequences"
            ))
        })
    }

    /// `RpDMorphAnimationCreateFrames(anim, targetIndex, numFrames)`: `num_frames` (> 0) zeroed
    /// frames with next = NULLFRAME. An error if the sequence already has frames.
    pub fn create_frames(&mut self, target: usize, num_frames: usize) -> Result<()> {
        if num_frames == 0 || num_frames >= NULL_FRAME as usize {
            return usage(format!(
                "RpDMorphAnimationCreateFrames: {num_frames} frames"
            ));
        }
        let s = self.sequence_mut(target)?;
        if !s.is_empty() {
            return usage(format!(
                "RpDMorphAnimationCreateFrames: target {target} already has frames"
            ));
        }
        *s = vec![DMorphFrame::default(); num_frames];
        Ok(())
    }

    /// `RpDMorphAnimationDestroyFrames(anim, targetIndex)`: the sequence becomes absent.
    pub fn destroy_frames(&mut self, target: usize) -> Result<()> {
        self.sequence_mut(target)?.clear();
        Ok(())
    }

    /// `RpDMorphAnimationGetNumFrames(anim, targetIndex)` (0 for an absent sequence or a
    /// target past the animation's).
    pub fn num_frames(&self, target: usize) -> usize {
        self.sequences.get(target).map_or(0, Vec::len)
    }

    /// The frames of a target's sequence (empty when absent or past the animation's targets).
    pub fn frames(&self, target: usize) -> &[DMorphFrame] {
        self.sequences.get(target).map_or(&[], |s| &s[..])
    }

    /// One frame.
    pub fn frame(&self, target: usize, frame: usize) -> Option<&DMorphFrame> {
        self.sequences.get(target)?.get(frame)
    }

    fn frame_mut(&mut self, target: usize, frame: usize) -> Result<&mut DMorphFrame> {
        let s = self.sequence_mut(target)?;
        let n = s.len();
        s.get_mut(frame).ok_or_else(|| {
            Error::usage(format!(
                "DMorph animation: frame {frame} of {n} (target {target})"
            ))
        })
    }

    fn check_duration(duration: f32) -> Result<()> {
        if !(duration > 0.0 && duration.is_finite()) {
            return usage(format!(
                "DMorph frame duration {duration}: must be finite and > 0"
            ));
        }
        Ok(())
    }

    fn check_next(&self, target: usize, next: u32) -> Result<()> {
        let n = self.num_frames(target);
        if next != NULL_FRAME && next as usize >= n {
            return usage(format!(
                "DMorph frame next {next}: not NULLFRAME nor below {n} frames"
            ));
        }
        Ok(())
    }

    /// `RpDMorphAnimationFrameSet(anim, target, frame, startValue, endValue, duration,
    /// nextFrame)`: `duration` must be finite and > 0 and `next` NULLFRAME or a frame of the
    /// sequence; `recipDuration = 1/duration`.
    pub fn frame_set(
        &mut self,
        target: usize,
        frame: usize,
        start_value: f32,
        end_value: f32,
        duration: f32,
        next: u32,
    ) -> Result<()> {
        Self::check_duration(duration)?;
        self.check_next(target, next)?;
        *self.frame_mut(target, frame)? = DMorphFrame {
            start_value,
            end_value,
            duration,
            recip_duration: 1.0 / duration,
            next_frame: next,
        };
        Ok(())
    }

    /// `RpDMorphAnimationFrameSetStartValue`.
    pub fn frame_set_start_value(&mut self, target: usize, frame: usize, v: f32) -> Result<()> {
        self.frame_mut(target, frame)?.start_value = v;
        Ok(())
    }

    /// `RpDMorphAnimationFrameSetEndValue`.
    pub fn frame_set_end_value(&mut self, target: usize, frame: usize, v: f32) -> Result<()> {
        self.frame_mut(target, frame)?.end_value = v;
        Ok(())
    }

    /// `RpDMorphAnimationFrameSetDuration`: also sets `recipDuration` (finite and > 0 only).
    pub fn frame_set_duration(&mut self, target: usize, frame: usize, d: f32) -> Result<()> {
        Self::check_duration(d)?;
        let f = self.frame_mut(target, frame)?;
        f.duration = d;
        f.recip_duration = 1.0 / d;
        Ok(())
    }

    /// `RpDMorphAnimationFrameSetNext`.
    pub fn frame_set_next(&mut self, target: usize, frame: usize, next: u32) -> Result<()> {
        self.check_next(target, next)?;
        self.frame_mut(target, frame)?.next_frame = next;
        Ok(())
    }

    /// `RpDMorphAnimationFrameGetStartValue`.
    pub fn frame_get_start_value(&self, target: usize, frame: usize) -> Option<f32> {
        self.frame(target, frame).map(|f| f.start_value)
    }

    /// `RpDMorphAnimationFrameGetEndValue`.
    pub fn frame_get_end_value(&self, target: usize, frame: usize) -> Option<f32> {
        self.frame(target, frame).map(|f| f.end_value)
    }

    /// `RpDMorphAnimationFrameGetDuration`.
    pub fn frame_get_duration(&self, target: usize, frame: usize) -> Option<f32> {
        self.frame(target, frame).map(|f| f.duration)
    }

    /// `RpDMorphAnimationFrameGetNext`.
    pub fn frame_get_next(&self, target: usize, frame: usize) -> Option<u32> {
        self.frame(target, frame).map(|f| f.next_frame)
    }

    /// `totalNumFrames`: the frames of every sequence.
    pub fn total_num_frames(&self) -> usize {
        self.sequences.iter().map(Vec::len).sum()
    }

    /// `RpDMorphAnimationStreamGetSize`: the 0x1E chunk's payload size, `12 + 16 + 4·n +
    /// 20·totalNumFrames` (the inner STRUCT header included).
    pub fn stream_get_size(&self) -> usize {
        12 + 16 + 4 * self.sequences.len() + FRAME_SIZE * self.total_num_frames()
    }

    /// The frames whose stored `recipDuration` is not `1/duration` (RW trusts the file, and so
    /// does this reader; §8 item 40), as `(target, frame)`.
    pub fn recip_mismatches(&self) -> Vec<(usize, usize)> {
        let mut out = Vec::new();
        for (t, s) in self.sequences.iter().enumerate() {
            for (i, f) in s.iter().enumerate() {
                let want = 1.0 / f.duration;
                if (f.recip_duration - want).abs() > want.abs() * 1e-5 {
                    out.push((t, i));
                }
            }
        }
        out
    }

    /// `RpDMorphAnimationStreamRead`: decodes a 0x1E chunk. Errors: a version above 0x100,
    /// counts past the chunk, `totalNumFrames` not the sum of the sequences, a duration that
    /// is not finite and > 0 (RenderWare would hang in AddTime), a next index past the
    /// sequence, or bytes left over in the struct or the chunk.
    pub fn stream_read(c: &ChunkRef<'_>) -> Result<DMorphAnimation> {
        if c.type_id != DMORPH_ANIMATION_ID {
            return Err(Error::invalid(
                c.offset,
                format!("chunk 0x{:X} is not a DMorph animation (0x1E)", c.type_id),
            ));
        }
        if c.missing > 0 {
            return Err(Error::invalid(
                c.offset,
                format!("DMorph animation truncated: {} bytes missing", c.missing),
            ));
        }
        let mut outer = c.reader();
        let s = outer.chunk()?;
        if s.type_id != STRUCT {
            return Err(Error::invalid(
                s.offset,
                format!(
                    "DMorph animation: 0x{:X} where the STRUCT was expected",
                    s.type_id
                ),
            ));
        }
        if !outer.is_empty() {
            return Err(outer.invalid(format!(
                "DMorph animation: {} bytes after the STRUCT",
                outer.remaining()
            )));
        }
        let mut r = s.reader();
        let version = r.u32()?;
        if version > ANIMATION_STREAM_VERSION {
            return Err(r.invalid(format!(
                "DMorph animation stream version 0x{version:X} (at most 0x100)"
            )));
        }
        let flags = r.u32()?;
        let n = r.u32()?;
        let total = r.u32()?;
        let n = r.check_count("DMorph animation targets", n.into(), 4)?;
        let mut sequences = Vec::with_capacity(n);
        let mut sum = 0u64;
        for t in 0..n {
            let f = r.u32()?;
            let f = r.check_count("DMorph animation frames", f.into(), FRAME_SIZE)?;
            sum += f as u64;
            let mut frames = Vec::with_capacity(f);
            for i in 0..f {
                let frame = DMorphFrame {
                    start_value: r.f32()?,
                    end_value: r.f32()?,
                    duration: r.f32()?,
                    recip_duration: r.f32()?,
                    next_frame: r.u32()?,
                };
                if !(frame.duration > 0.0 && frame.duration.is_finite()) {
                    return Err(r.invalid(format!(
                        "DMorph animation target {t} frame {i}: duration {} (must be finite \
                         and > 0)",
                        frame.duration
                    )));
                }
                if frame.next_frame != NULL_FRAME && frame.next_frame as usize >= f {
                    return Err(r.invalid(format!(
                        "DMorph animation target {t} frame {i}: next {} of {f} frames",
                        frame.next_frame
                    )));
                }
                frames.push(frame);
            }
            sequences.push(frames);
        }
        if sum != u64::from(total) {
            return Err(r.invalid(format!(
                "DMorph animation: totalNumFrames {total}, the sequences hold {sum}"
            )));
        }
        if !r.is_empty() {
            return Err(r.invalid(format!(
                "DMorph animation: {} bytes after the frames",
                r.remaining()
            )));
        }
        Ok(DMorphAnimation {
            sequences,
            flags,
            library_id: c.library_id,
            struct_library_id: s.library_id,
        })
    }

    /// `RpDMorphAnimationRead` on bytes: the first top-level 0x1E chunk of a stream
    /// (`RwStreamFindChunk`, other chunks skipped).
    pub fn from_bytes(data: &[u8]) -> Result<DMorphAnimation> {
        let (chunks, _) = split_top_level(data);
        let c = chunks
            .iter()
            .find(|c| c.type_id == DMORPH_ANIMATION_ID)
            .ok_or_else(|| Error::invalid(0, "no DMorph animation chunk (0x1E) in the input"))?;
        Self::stream_read(c)
    }

    /// A DMorph animation from the raw chunk [`rw_core::RwFile::read`] keeps for a 0x1E
    /// top-level object (`Object::Other`).
    pub fn from_chunk(c: &Chunk) -> Result<DMorphAnimation> {
        let mut w = Writer::new();
        c.write(&mut w);
        Self::from_bytes(w.as_bytes())
    }

    /// `RpDMorphAnimationRead(filename)`.
    pub fn read(path: &Path) -> Result<DMorphAnimation> {
        let bytes =
            std::fs::read(path).map_err(|e| Error::usage(format!("{}: {e}", path.display())))?;
        Self::from_bytes(&bytes)
    }

    /// `RpDMorphAnimationStreamWrite`: the 0x1E chunk (sizes from `StreamGetSize`).
    pub fn stream_write(&self, w: &mut Writer) -> Result<()> {
        let total = u32::try_from(self.total_num_frames())
            .map_err(|_| Error::usage("DMorph animation: too many frames to stream"))?;
        let m = w.begin(DMORPH_ANIMATION_ID, self.library_id);
        let s = w.begin(STRUCT, self.struct_library_id);
        w.u32(ANIMATION_STREAM_VERSION);
        w.u32(self.flags);
        w.u32(self.sequences.len() as u32);
        w.u32(total);
        for seq in &self.sequences {
            w.u32(seq.len() as u32);
            for f in seq {
                w.f32(f.start_value);
                w.f32(f.end_value);
                w.f32(f.duration);
                w.f32(f.recip_duration);
                w.u32(f.next_frame);
            }
        }
        w.end(s);
        w.end(m);
        Ok(())
    }

    /// The `.dma` file bytes.
    pub fn to_bytes(&self) -> Result<Vec<u8>> {
        let mut w = Writer::with_capacity(12 + self.stream_get_size());
        self.stream_write(&mut w)?;
        Ok(w.into_bytes())
    }

    /// `RpDMorphAnimationWrite(anim, filename)` (through a temporary file renamed into place).
    pub fn write(&self, path: &Path) -> Result<()> {
        rw_core::file::write_file_atomically(path, &self.to_bytes()?)
    }
}
