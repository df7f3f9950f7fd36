//! The RtAnimAnimation chunk (0x1B) as the core sees it: the header every keyframe scheme
//! shares (stream version 0x100, scheme type ID, keyframe count, flags, duration), with the
//! scheme's keyframe data kept raw until the scheme's library decodes it (`.anm` files, UV
//! animation dictionary entries).

use crate::error::Result;
use crate::stream::ids::ANIM_ANIMATION;
use crate::stream::{ChunkRef, LibraryId, Writer};

/// `rpHANIMSTDKEYFRAMETYPEID`.
pub const SCHEME_HANIM_STANDARD: i32 = 1;
/// `rtANIMCOMPRESSEDKEYFRAMETYPEID`.
pub const SCHEME_COMPRESSED: i32 = 2;
/// `rpUVANIMLINEARKEYFRAMETYPEID`.
pub const SCHEME_UV_LINEAR: i32 = 0x1C0;
/// `rpUVANIMPARAMKEYFRAMETYPEID`.
pub const SCHEME_UV_PARAM: i32 = 0x1C1;

/// An `RtAnimAnimation` chunk: common header and raw scheme data.
#[derive(Debug, Clone, PartialEq)]
pub struct AnimChunk {
    /// The chunk's stamp.
    pub library_id: LibraryId,
    /// Stream version word (0x100 in every known file).
    pub stream_version: i32,
    /// Keyframe scheme (`RtAnimInterpolatorInfo` type ID).
    pub type_id: i32,
    /// Number of keyframes.
    pub num_frames: i32,
    /// Animation flags.
    pub flags: i32,
    /// Duration in seconds.
    pub duration: f32,
    /// Keyframes and scheme custom data, raw.
    pub data: Vec<u8>,
}

impl AnimChunk {
    /// Reads the header and keeps the rest.
    pub fn read(c: &ChunkRef<'_>) -> Result<AnimChunk> {
        let mut r = c.reader();
        let stream_version = r.i32()?;
        let type_id = r.i32()?;
        let num_frames = r.i32()?;
        let flags = r.i32()?;
        let duration = r.f32()?;
        if num_frames < 0 {
            return Err(r.invalid(format!("negative keyframe count {num_frames}")));
        }
        Ok(AnimChunk {
            library_id: c.library_id,
            stream_version,
            type_id,
            num_frames,
            flags,
            duration,
            data: r.rest().to_vec(),
        })
    }

    /// The animation's name, for UV animations (stored in the scheme's custom data).
    pub fn uv_name(&self) -> Option<String> {
        if self.type_id != SCHEME_UV_LINEAR && self.type_id != SCHEME_UV_PARAM {
            return None;
        }
        let b = self.data.get(4..36)?;
        let end = b.iter().position(|&x| x == 0).unwrap_or(b.len());
        Some(b[..end].iter().map(|&x| x as char).collect())
    }

    /// Writes the chunk.
    pub fn write(&self, w: &mut Writer) {
        let m = w.begin(ANIM_ANIMATION, self.library_id);
        w.i32(self.stream_version);
        w.i32(self.type_id);
        w.i32(self.num_frames);
        w.i32(self.flags);
        w.f32(self.duration);
        w.bytes(&self.data);
        w.end(m);
    }
}
