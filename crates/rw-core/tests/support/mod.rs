//! An independent chunk-header walker for the acceptance tests: it reads the 12-byte headers
//! of L-1 itself, so the tests can locate chunks, check sizes and offsets, and patch fixtures
//! without going through the code under test.
#![allow(dead_code)]

/// A chunk header found in a byte buffer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct H {
    /// Chunk type.
    pub ty: u32,
    /// Payload size.
    pub size: usize,
    /// Library ID stamp.
    pub stamp: u32,
    /// Offset of the header.
    pub offset: usize,
}

impl H {
    /// Offset of the payload.
    pub fn payload(&self) -> usize {
        self.offset + 12
    }
    /// Offset just after the chunk.
    pub fn end(&self) -> usize {
        self.offset + 12 + self.size
    }
    /// The payload bytes.
    pub fn bytes<'a>(&self, data: &'a [u8]) -> &'a [u8] {
        &data[self.payload()..self.end()]
    }
}

/// Little-endian u32 at `at`.
pub fn u32_at(data: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(data[at..at + 4].try_into().unwrap())
}

/// Little-endian i32 at `at`.
pub fn i32_at(data: &[u8], at: usize) -> i32 {
    i32::from_le_bytes(data[at..at + 4].try_into().unwrap())
}

/// Overwrites the u32 at `at`.
pub fn put_u32(data: &mut [u8], at: usize, v: u32) {
    data[at..at + 4].copy_from_slice(&v.to_le_bytes());
}

/// The header at `at`.
pub fn header(data: &[u8], at: usize) -> H {
    H {
        ty: u32_at(data, at),
        size: u32_at(data, at + 4) as usize,
        stamp: u32_at(data, at + 8),
        offset: at,
    }
}

/// Whole chunks in `data[start..end]`, taken while a header fits and its payload fits.
fn seq(data: &[u8], start: usize, end: usize) -> Vec<H> {
    let mut out = Vec::new();
    let mut at = start;
    while at + 12 <= end {
        let h = header(data, at);
        if h.end() > end {
            break;
        }
        out.push(h);
        at = h.end();
    }
    out
}

/// Top-level chunks (stopping at a type-0 header, P-3).
pub fn top(data: &[u8]) -> Vec<H> {
    let mut v = seq(data, 0, data.len());
    if let Some(i) = v.iter().position(|h| h.ty == 0) {
        v.truncate(i);
    }
    v
}

/// The children of a container chunk.
pub fn children(data: &[u8], parent: &H) -> Vec<H> {
    seq(data, parent.payload(), parent.end())
}

/// The `nth` child of type `ty`.
pub fn child(data: &[u8], parent: &H, ty: u32, nth: usize) -> H {
    children(data, parent)
        .into_iter()
        .filter(|h| h.ty == ty)
        .nth(nth)
        .unwrap_or_else(|| panic!("no child #{nth} of type 0x{ty:X} in {parent:?}"))
}

/// Follows `(type, nth)` steps from the first top-level chunk.
pub fn path(data: &[u8], steps: &[(u32, usize)]) -> H {
    let mut h = top(data)[0];
    for &(ty, nth) in steps {
        h = child(data, &h, ty, nth);
    }
    h
}

/// The container chunk types of the core (§1.1).
pub fn is_container(ty: u32) -> bool {
    matches!(
        ty,
        0x03 | 0x05
            | 0x06
            | 0x07
            | 0x08
            | 0x09
            | 0x0A
            | 0x0B
            | 0x0D
            | 0x0E
            | 0x0F
            | 0x10
            | 0x12
            | 0x14
            | 0x15
            | 0x16
            | 0x1A
            | 0x2B
    )
}

/// Every chunk of the tree, depth first, with the bytes left over after the children of each
/// container (its tail).
pub fn walk(data: &[u8]) -> Vec<(H, usize)> {
    fn rec(data: &[u8], h: H, out: &mut Vec<(H, usize)>) {
        let mut tail = 0;
        let i = out.len();
        out.push((h, 0));
        if is_container(h.ty) {
            let kids = children(data, &h);
            let used = kids.last().map_or(h.payload(), |k| k.end());
            tail = h.end() - used;
            for k in kids {
                rec(data, k, out);
            }
        }
        out[i].1 = tail;
    }
    let mut out = Vec::new();
    for h in top(data) {
        rec(data, h, &mut out);
    }
    out
}
