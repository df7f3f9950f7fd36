//! A writer into memory that computes every chunk size itself (R-ST-9): a chunk is opened with
//! its type and stamp, its payload written, and its size patched when it is closed
//! (`RwStreamWriteChunkHeader`, `RwStreamWriteInt32`, `RwStreamWriteReal`).

use crate::types::{Rgba, Sphere, SurfaceProperties, TexCoords, V3d};

use super::LibraryId;

/// Bytes being written.
#[derive(Debug, Default, Clone)]
pub struct Writer {
    buf: Vec<u8>,
}

/// An open chunk: where its header starts.
#[must_use = "a chunk must be closed with Writer::end"]
#[derive(Debug)]
pub struct Mark(usize);

impl Writer {
    /// An empty writer.
    pub fn new() -> Self {
        Writer::default()
    }

    /// An empty writer with room for `n` bytes.
    pub fn with_capacity(n: usize) -> Self {
        Writer {
            buf: Vec::with_capacity(n),
        }
    }

    /// The bytes written so far.
    pub fn as_bytes(&self) -> &[u8] {
        &self.buf
    }

    /// The written bytes.
    pub fn into_bytes(self) -> Vec<u8> {
        self.buf
    }

    /// Bytes written so far.
    pub fn len(&self) -> usize {
        self.buf.len()
    }

    /// Drops everything written after the first `len` bytes.
    pub fn truncate(&mut self, len: usize) {
        self.buf.truncate(len);
    }

    /// Whether nothing was written.
    pub fn is_empty(&self) -> bool {
        self.buf.is_empty()
    }

    /// Opens a chunk: writes its header with a size to be patched by [`Writer::end`].
    pub fn begin(&mut self, type_id: u32, library_id: LibraryId) -> Mark {
        let at = self.buf.len();
        self.u32(type_id);
        self.u32(0);
        self.u32(library_id.0);
        Mark(at)
    }

    /// Closes a chunk: its size is everything written since its header.
    pub fn end(&mut self, mark: Mark) {
        let size = (self.buf.len() - mark.0 - 12) as u32;
        self.buf[mark.0 + 4..mark.0 + 8].copy_from_slice(&size.to_le_bytes());
    }

    /// A whole leaf chunk.
    pub fn leaf(&mut self, type_id: u32, library_id: LibraryId, payload: &[u8]) {
        self.u32(type_id);
        self.u32(payload.len() as u32);
        self.u32(library_id.0);
        self.bytes(payload);
    }

    /// `RwStreamWrite`.
    pub fn bytes(&mut self, b: &[u8]) {
        self.buf.extend_from_slice(b);
    }

    /// One byte.
    pub fn u8(&mut self, v: u8) {
        self.buf.push(v);
    }

    /// `RwStreamWriteInt16`.
    pub fn u16(&mut self, v: u16) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// `RwStreamWriteInt32`.
    pub fn u32(&mut self, v: u32) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// `RwStreamWriteInt32`.
    pub fn i32(&mut self, v: i32) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    /// `RwStreamWriteReal`: the bit pattern of `v` (R-ST-13).
    pub fn f32(&mut self, v: f32) {
        self.u32(v.to_bits());
    }

    /// An `RwV3d`.
    pub fn v3d(&mut self, v: V3d) {
        self.f32(v.x);
        self.f32(v.y);
        self.f32(v.z);
    }

    /// An `RwSphere`.
    pub fn sphere(&mut self, s: &Sphere) {
        self.v3d(s.center);
        self.f32(s.radius);
    }

    /// `RwSurfaceProperties`.
    pub fn surface_props(&mut self, sp: &SurfaceProperties) {
        self.f32(sp.ambient);
        self.f32(sp.specular);
        self.f32(sp.diffuse);
    }

    /// An `RwRGBA`.
    pub fn rgba(&mut self, c: Rgba) {
        self.buf.extend_from_slice(&[c.r, c.g, c.b, c.a]);
    }

    /// Appends one `N`-byte record per item, encoded by `f`: the hot loop of every array
    /// write, sized once and filled in place.
    #[inline]
    pub fn records<T, const N: usize>(&mut self, items: &[T], f: impl Fn(&T) -> [u8; N]) {
        let start = self.buf.len();
        self.buf.resize(start + items.len() * N, 0);
        for (dst, x) in self.buf[start..].chunks_exact_mut(N).zip(items) {
            dst.copy_from_slice(&f(x));
        }
    }

    /// `RwV3d[n]`.
    pub fn v3d_array(&mut self, v: &[V3d]) {
        self.records(v, |p| {
            let mut a = [0u8; 12];
            a[0..4].copy_from_slice(&p.x.to_bits().to_le_bytes());
            a[4..8].copy_from_slice(&p.y.to_bits().to_le_bytes());
            a[8..12].copy_from_slice(&p.z.to_bits().to_le_bytes());
            a
        });
    }

    /// Texture coordinates.
    pub fn tex_coords_array(&mut self, v: &[TexCoords]) {
        self.records(v, |t| {
            let mut a = [0u8; 8];
            a[0..4].copy_from_slice(&t.u.to_bits().to_le_bytes());
            a[4..8].copy_from_slice(&t.v.to_bits().to_le_bytes());
            a
        });
    }

    /// Colours.
    pub fn rgba_array(&mut self, v: &[Rgba]) {
        self.records(v, |c| [c.r, c.g, c.b, c.a]);
    }

    /// Groups of four u16.
    pub fn u16x4_array(&mut self, v: &[[u16; 4]]) {
        self.records(v, |q| {
            let mut a = [0u8; 8];
            for (d, x) in a.chunks_exact_mut(2).zip(q) {
                d.copy_from_slice(&x.to_le_bytes());
            }
            a
        });
    }

    /// u32 words.
    pub fn u32_array(&mut self, v: &[u32]) {
        self.records(v, |x| x.to_le_bytes());
    }
}
