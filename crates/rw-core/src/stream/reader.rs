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
        let a = self.array::<12>()?;
        Ok(V3d::new(
            f32::from_bits(word(&a, 0)),
            f32::from_bits(word(&a, 4)),
            f32::from_bits(word(&a, 8)),
        ))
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

    /// The bytes of `n` records of `size` bytes each (an error when they overflow or do not
    /// fit).
    fn records(&mut self, n: usize, size: usize) -> Result<&'a [u8]> {
        let len = n
            .checked_mul(size)
            .ok_or_else(|| self.invalid("overflow"))?;
        self.bytes(len)
    }

    /// `n` records of `N` bytes, each decoded by `f`: the hot loop of every array read. Check
    /// the count with [`Reader::check_count`] first; this fails without allocating when the
    /// records do not fit.
    #[inline]
    pub fn records_with<T, const N: usize>(
        &mut self,
        n: usize,
        f: impl Fn(&[u8; N]) -> T,
    ) -> Result<Vec<T>> {
        let b = self.records(n, N)?;
        Ok(decode(b, f))
    }

    /// `n` vectors (`RwV3d[n]`).
    pub fn v3d_array(&mut self, n: usize) -> Result<Vec<V3d>> {
        let b = self.records(n, 12)?;
        Ok(decode(b, |a: &[u8; 12]| {
            V3d::new(
                f32::from_bits(word(a, 0)),
                f32::from_bits(word(a, 4)),
                f32::from_bits(word(a, 8)),
            )
        }))
    }

    /// `n` texture coordinates.
    pub fn tex_coords_array(&mut self, n: usize) -> Result<Vec<TexCoords>> {
        let b = self.records(n, 8)?;
        Ok(decode(b, |a: &[u8; 8]| TexCoords {
            u: f32::from_bits(word(a, 0)),
            v: f32::from_bits(word(a, 4)),
        }))
    }

    /// `n` colours.
    pub fn rgba_array(&mut self, n: usize) -> Result<Vec<Rgba>> {
        let b = self.records(n, 4)?;
        Ok(decode(b, |a: &[u8; 4]| Rgba::new(a[0], a[1], a[2], a[3])))
    }

    /// `n` groups of four u16 (triangles).
    pub fn u16x4_array(&mut self, n: usize) -> Result<Vec<[u16; 4]>> {
        let b = self.records(n, 8)?;
        Ok(decode(b, |a: &[u8; 8]| {
            [
                u16::from_le_bytes([a[0], a[1]]),
                u16::from_le_bytes([a[2], a[3]]),
                u16::from_le_bytes([a[4], a[5]]),
                u16::from_le_bytes([a[6], a[7]]),
            ]
        }))
    }

    /// `n` u32 words.
    pub fn u32_array(&mut self, n: usize) -> Result<Vec<u32>> {
        let b = self.records(n, 4)?;
        Ok(decode(b, |a: &[u8; 4]| u32::from_le_bytes(*a)))
    }

    /// `RwStreamReadChunkHeaderInfo`: the next chunk, whose payload must fit in what is left.
    pub fn chunk(&mut self) -> Result<ChunkRef<'a>> {
        let c = self.chunk_clipped()?;
        if c.missing > 0 {
            return Err(Error::new(
                c.offset,
                ErrorKind::Truncated { needed: c.missing },
            ));
        }
        Ok(c)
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

/// The little-endian word at byte `at` of a record (`at + 4 ≤ N`, checked at compile time
/// where `at` is a constant).
#[inline(always)]
fn word<const N: usize>(a: &[u8; N], at: usize) -> u32 {
    u32::from_le_bytes([a[at], a[at + 1], a[at + 2], a[at + 3]])
}

/// Decodes `b`, a whole number of `N`-byte records, with `f`: the hot loop of every array
/// read, written so that it compiles to straight loads and stores (no bounds checks, no call
/// per element).
#[inline(always)]
fn decode<const N: usize, T>(b: &[u8], f: impl Fn(&[u8; N]) -> T) -> Vec<T> {
    let mut out = Vec::with_capacity(b.len() / N);
    out.extend(b.chunks_exact(N).map(|c| {
        let mut a = [0u8; N];
        a.copy_from_slice(c);
        f(&a)
    }));
    out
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

impl<'a> Children<'a> {
    /// Consumes `c`, which [`Children::peek`] has just returned (saves parsing its header
    /// again).
    pub(crate) fn consume_peeked(&mut self, c: &ChunkRef<'a>) {
        let _ = self.reader.skip(HEADER_SIZE + c.payload.len());
    }
}

impl<'a> Iterator for Children<'a> {
    type Item = ChunkRef<'a>;
    fn next(&mut self) -> Option<ChunkRef<'a>> {
        let c = self.peek()?;
        // A whole chunk fits: consume it.
        self.consume_peeked(&c);
        Some(c)
    }
}
