//! Bounded little-endian readers over byte slices (`RwStreamRead`, `RwStreamReadInt32`,
//! `RwStreamReadReal`, `RwStreamReadChunkHeaderInfo`), and iteration over the child chunks of
//! a container with RenderWare's find-chunk semantics (R-ST-5, R-ST-6).

use crate::error::{Error, ErrorKind, Result};
use crate::types::{Rgba, Sphere, SurfaceProperties, TexCoords, V3d};

use super::LibraryId;

/// Size of a chunk header (L-1).
pub const HEADER_SIZE: usize = 12;

/// `RwStreamOpen(rwSTREAMMEMORY, rwSTREAMREAD)` … `RwStreamClose`: a cursor over a byte slice that knows the absolute offset of its first byte, so every
/// error names the place in the input. Reading past the end is an error, never a panic.
#[derive(Debug, Clone)]
pub struct Reader<'a> {
    data: &'a [u8],
    pos: usize,
    base: u64,
}

impl<'a> Reader<'a> {
    /// A reader over `data`, whose first byte is at absolute offset `base`.
    pub fn new(data: &'a [u8], base: u64) -> Self {
        Reader { data, pos: 0, base }
    }

    /// Absolute offset of the next byte.
    pub fn offset(&self) -> u64 {
        self.base + self.pos as u64
    }

    /// Bytes left.
    pub fn remaining(&self) -> usize {
        self.data.len() - self.pos
    }

    /// Whether every byte has been read.
    pub fn is_empty(&self) -> bool {
        self.remaining() == 0
    }

    /// An error at the current position.
    pub fn error(&self, kind: ErrorKind) -> Error {
        Error::new(self.offset(), kind)
    }

    /// An "invalid value" error at the current position.
    pub fn invalid(&self, msg: impl Into<String>) -> Error {
        Error::invalid(self.offset(), msg)
    }

    /// `RwStreamRead`: the next `n` bytes.
    pub fn bytes(&mut self, n: usize) -> Result<&'a [u8]> {
        if n > self.remaining() {
            return Err(self.error(ErrorKind::Truncated {
                needed: (n - self.remaining()) as u64,
            }));
        }
        let s = &self.data[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    /// Everything that is left.
    pub fn rest(&mut self) -> &'a [u8] {
        let s = &self.data[self.pos..];
        self.pos = self.data.len();
        s
    }

    /// `RwStreamSkip`.
    pub fn skip(&mut self, n: usize) -> Result<()> {
        self.bytes(n).map(|_| ())
    }

    /// A fixed-size array of bytes.
    pub fn array<const N: usize>(&mut self) -> Result<[u8; N]> {
        let b = self.bytes(N)?;
        let mut a = [0u8; N];
        a.copy_from_slice(b);
        Ok(a)
    }

    /// One byte.
    pub fn u8(&mut self) -> Result<u8> {
        Ok(self.array::<1>()?[0])
    }

    /// `RwStreamReadInt16` (unsigned view).
    pub fn u16(&mut self) -> Result<u16> {
        Ok(u16::from_le_bytes(self.array()?))
    }

    /// `RwStreamReadInt32` (unsigned view).
    pub fn u32(&mut self) -> Result<u32> {
        Ok(u32::from_le_bytes(self.array()?))
    }

    /// `RwStreamReadInt32`.
    pub fn i32(&mut self) -> Result<i32> {
        Ok(i32::from_le_bytes(self.array()?))
    }

    /// `RwStreamReadReal`: an f32 moved as its bit pattern (R-ST-13).
    pub fn f32(&mut self) -> Result<f32> {
        Ok(f32::from_bits(self.u32()?))
    }

    /// An `RwV3d`.
    pub fn v3d(&mut self) -> Result<V3d> {
        let b = self.bytes(12)?;
        Ok(v3d_at(b, 0))
    }

    /// An `RwSphere` (centre, radius).
    pub fn sphere(&mut self) -> Result<Sphere> {
        let center = self.v3d()?;
        let radius = self.f32()?;
        Ok(Sphere { center, radius })
    }

    /// `RwSurfaceProperties` (ambient, specular, diffuse).
    pub fn surface_props(&mut self) -> Result<SurfaceProperties> {
        Ok(SurfaceProperties {
            ambient: self.f32()?,
            specular: self.f32()?,
            diffuse: self.f32()?,
        })
    }

    /// An `RwRGBA`.
    pub fn rgba(&mut self) -> Result<Rgba> {
        let [r, g, b, a] = self.array()?;
        Ok(Rgba { r, g, b, a })
    }

    /// Checks that `count` items of `item_size` bytes fit in what is left, before anything is
    /// allocated for them (R-ST-14). Negative counts are errors.
    pub fn check_count(&self, what: &'static str, count: i64, item_size: usize) -> Result<usize> {
        let available = self.remaining() as u64;
        if count < 0 || (count as u64).saturating_mul(item_size as u64) > available {
            return Err(self.error(ErrorKind::CountTooLarge {
                what,
                count,
                available,
            }));
        }
        Ok(count as usize)
    }

    /// `n` vectors (`RwV3d[n]`).
    pub fn v3d_array(&mut self, n: usize) -> Result<Vec<V3d>> {
        let b = self.bytes(n.checked_mul(12).ok_or_else(|| self.invalid("overflow"))?)?;
        Ok(b.chunks_exact(12).map(|c| v3d_at(c, 0)).collect())
    }

    /// `n` texture coordinates.
    pub fn tex_coords_array(&mut self, n: usize) -> Result<Vec<TexCoords>> {
        let b = self.bytes(n.checked_mul(8).ok_or_else(|| self.invalid("overflow"))?)?;
        Ok(b.chunks_exact(8)
            .map(|c| TexCoords {
                u: f32_at(c, 0),
                v: f32_at(c, 4),
            })
            .collect())
    }

    /// `n` colours.
    pub fn rgba_array(&mut self, n: usize) -> Result<Vec<Rgba>> {
        let b = self.bytes(n.checked_mul(4).ok_or_else(|| self.invalid("overflow"))?)?;
        Ok(b.chunks_exact(4)
            .map(|c| Rgba::new(c[0], c[1], c[2], c[3]))
            .collect())
    }

    /// `n` groups of four u16 (triangles).
    pub fn u16x4_array(&mut self, n: usize) -> Result<Vec<[u16; 4]>> {
        let b = self.bytes(n.checked_mul(8).ok_or_else(|| self.invalid("overflow"))?)?;
        Ok(b.chunks_exact(8)
            .map(|c| {
                [
                    u16::from_le_bytes([c[0], c[1]]),
                    u16::from_le_bytes([c[2], c[3]]),
                    u16::from_le_bytes([c[4], c[5]]),
                    u16::from_le_bytes([c[6], c[7]]),
                ]
            })
            .collect())
    }

    /// `n` u32 words.
    pub fn u32_array(&mut self, n: usize) -> Result<Vec<u32>> {
        let b = self.bytes(n.checked_mul(4).ok_or_else(|| self.invalid("overflow"))?)?;
        Ok(b.chunks_exact(4)
            .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect())
    }

    /// `RwStreamReadChunkHeaderInfo`: the next chunk, whose payload must fit in what is left.
    pub fn chunk(&mut self) -> Result<ChunkRef<'a>> {
        let offset = self.offset();
        let type_id = self.u32()?;
        let size = self.u32()? as usize;
        let library_id = LibraryId(self.u32()?);
        if size > self.remaining() {
            return Err(Error::new(
                offset,
                ErrorKind::Truncated {
                    needed: (size - self.remaining()) as u64,
                },
            ));
        }
        let payload_offset = self.offset();
        let payload = self.bytes(size)?;
        Ok(ChunkRef {
            type_id,
            library_id,
            payload,
            offset,
            payload_offset,
            missing: 0,
        })
    }

    /// Like [`Reader::chunk`], but a chunk whose payload overruns what is left is returned
    /// clipped, with [`ChunkRef::missing`] telling how many bytes are absent (so a reader can
    /// descend into a truncated container and report the deepest place that breaks).
    pub fn chunk_clipped(&mut self) -> Result<ChunkRef<'a>> {
        let offset = self.offset();
        let type_id = self.u32()?;
        let size = self.u32()? as usize;
        let library_id = LibraryId(self.u32()?);
        let payload_offset = self.offset();
        let available = size.min(self.remaining());
        let payload = self.bytes(available)?;
        Ok(ChunkRef {
            type_id,
            library_id,
            payload,
            offset,
            payload_offset,
            missing: (size - available) as u64,
        })
    }
}

fn f32_at(b: &[u8], at: usize) -> f32 {
    f32::from_bits(u32::from_le_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]]))
}

fn v3d_at(b: &[u8], at: usize) -> V3d {
    V3d::new(f32_at(b, at), f32_at(b, at + 4), f32_at(b, at + 8))
}

/// A chunk inside the input: its header fields and a view of its payload.
#[derive(Debug, Clone, Copy)]
pub struct ChunkRef<'a> {
    /// Chunk type (or plugin ID).
    pub type_id: u32,
    /// Stamp.
    pub library_id: LibraryId,
    /// The payload bytes.
    pub payload: &'a [u8],
    /// Absolute offset of the chunk header.
    pub offset: u64,
    /// Absolute offset of the payload.
    pub payload_offset: u64,
    /// Bytes of the declared payload that are absent (truncated input); 0 for whole chunks.
    pub missing: u64,
}

impl<'a> ChunkRef<'a> {
    /// A reader over the payload.
    pub fn reader(&self) -> Reader<'a> {
        Reader::new(self.payload, self.payload_offset)
    }

    /// The library version that gates this chunk's layout (R-ST-4).
    pub fn version(&self) -> u32 {
        self.library_id.version()
    }

    /// The children of this chunk, read as a container.
    pub fn children(&self) -> Children<'a> {
        Children::new(self.payload, self.payload_offset)
    }
}

/// The child chunks of a container payload (R-ST-6): children are taken while at least 12
/// bytes remain and the next header's size fits; what is left is the container's tail.
#[derive(Debug, Clone)]
pub struct Children<'a> {
    reader: Reader<'a>,
}

impl<'a> Children<'a> {
    /// Children of the container payload `data` starting at absolute offset `base`.
    pub fn new(data: &'a [u8], base: u64) -> Self {
        Children {
            reader: Reader::new(data, base),
        }
    }

    /// The next whole child, or `None` when only a tail is left.
    pub fn peek(&self) -> Option<ChunkRef<'a>> {
        if self.reader.remaining() < HEADER_SIZE {
            return None;
        }
        self.reader.clone().chunk().ok()
    }

    /// The next child even if it overruns the container (clipped), when a whole header is left.
    pub fn peek_clipped(&self) -> Option<ChunkRef<'a>> {
        if self.reader.remaining() < HEADER_SIZE {
            return None;
        }
        self.reader.clone().chunk_clipped().ok()
    }

    /// Consumes everything (after taking a clipped child).
    pub fn consume_all(&mut self) {
        self.reader.rest();
    }

    /// Offset of the next byte.
    pub fn offset(&self) -> u64 {
        self.reader.offset()
    }

    /// The bytes after the last whole child.
    pub fn tail(&self) -> &'a [u8] {
        self.reader.clone().rest()
    }
}

impl<'a> Iterator for Children<'a> {
    type Item = ChunkRef<'a>;
    fn next(&mut self) -> Option<ChunkRef<'a>> {
        let c = self.peek()?;
        // A whole chunk fits: consume it.
        let _ = self.reader.skip(HEADER_SIZE + c.payload.len());
        Some(c)
    }
}
