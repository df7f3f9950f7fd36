//! The lossless chunk tree (§1.3): a file as a sequence of chunks, containers holding child
//! chunks and a tail, leaves holding their payload, and the bytes after the last chunk.
//! `ChunkFile::to_bytes(ChunkFile::parse(b)) == b` for every input that parses (R-ST-11).

use crate::error::{Error, ErrorKind, Result};

use super::ids::{chunk_label, chunk_name, is_container, NA_OBJECT};
use super::reader::{ChunkRef, Reader, HEADER_SIZE};
use super::writer::Writer;
use super::LibraryId;

/// Deepest container nesting the generic walker descends into; deeper containers are kept
/// as leaves (P-21).
pub const MAX_DEPTH: usize = 64;

/// One chunk of the tree.
#[derive(Debug, Clone, PartialEq)]
pub struct Chunk {
    /// Chunk type.
    pub type_id: u32,
    /// Stamp, kept raw.
    pub library_id: LibraryId,
    /// Payload.
    pub body: Body,
}

/// The payload of a chunk.
#[derive(Debug, Clone, PartialEq)]
pub enum Body {
    /// Opaque payload.
    Leaf(Vec<u8>),
    /// Child chunks, then the bytes after the last whole child (P-1).
    Container {
        /// Child chunks in order.
        children: Vec<Chunk>,
        /// Stray bytes after the last child.
        tail: Vec<u8>,
    },
}

impl Chunk {
    /// Builds the tree of one chunk found in the input.
    pub fn from_ref(c: &ChunkRef<'_>) -> Chunk {
        Self::from_ref_depth(c, 0)
    }

    fn from_ref_depth(c: &ChunkRef<'_>, depth: usize) -> Chunk {
        let body = if is_container(c.type_id) && depth < MAX_DEPTH {
            let mut kids = c.children();
            let children = kids
                .by_ref()
                .map(|k| Chunk::from_ref_depth(&k, depth + 1))
                .collect();
            Body::Container {
                children,
                tail: kids.tail().to_vec(),
            }
        } else {
            Body::Leaf(c.payload.to_vec())
        };
        Chunk {
            type_id: c.type_id,
            library_id: c.library_id,
            body,
        }
    }

    /// Payload size, computed from the children (R-ST-9).
    pub fn size(&self) -> usize {
        match &self.body {
            Body::Leaf(b) => b.len(),
            Body::Container { children, tail } => {
                children
                    .iter()
                    .map(|c| HEADER_SIZE + c.size())
                    .sum::<usize>()
                    + tail.len()
            }
        }
    }

    /// Writes the chunk with computed sizes.
    pub fn write(&self, w: &mut Writer) {
        match &self.body {
            Body::Leaf(b) => w.leaf(self.type_id, self.library_id, b),
            Body::Container { children, tail } => {
                let m = w.begin(self.type_id, self.library_id);
                for c in children {
                    c.write(w);
                }
                w.bytes(tail);
                w.end(m);
            }
        }
    }
}

/// A whole stream: its top-level chunks and the bytes after them (IMG zero padding or junk,
/// P-2, P-3).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ChunkFile {
    /// Top-level chunks in order (R-ST-12).
    pub chunks: Vec<Chunk>,
    /// Bytes after the last chunk.
    pub trailing: Vec<u8>,
}

/// Splits a stream into its top-level chunks and trailing bytes (R-ST-12, P-3): chunks are
/// taken until fewer than 12 bytes remain, a header of type 0 appears, or a header of an
/// unknown type does not fit (junk). A known chunk that overruns the input (a truncated file)
/// is returned clipped, with [`ChunkRef::missing`] set, as the last chunk.
pub fn split_top_level(data: &[u8]) -> (Vec<ChunkRef<'_>>, &[u8]) {
    let mut r = Reader::new(data, 0);
    let mut out = Vec::new();
    while r.remaining() >= HEADER_SIZE {
        let Ok(c) = r.clone().chunk_clipped() else {
            break;
        };
        if c.type_id == NA_OBJECT || (c.missing > 0 && chunk_name(c.type_id).is_none()) {
            break;
        }
        let _ = r.chunk_clipped();
        out.push(c);
        if c.missing > 0 {
            break;
        }
    }
    (out, r.rest())
}

impl ChunkFile {
    /// `ChunkFile::parse`: the lossless tree of `data`.
    pub fn parse(data: &[u8]) -> Result<ChunkFile> {
        let (chunks, trailing) = split_top_level(data);
        if let Some(c) = chunks.iter().find(|c| c.missing > 0) {
            let kind = ErrorKind::Truncated { needed: c.missing };
            return Err(Error::new(c.offset, kind).within(chunk_label(c.type_id)));
        }
        Ok(ChunkFile {
            chunks: chunks.iter().map(Chunk::from_ref).collect(),
            trailing: trailing.to_vec(),
        })
    }

    /// `ChunkFile::to_bytes`: the stream with computed sizes.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut w = Writer::new();
        for c in &self.chunks {
            c.write(&mut w);
        }
        w.bytes(&self.trailing);
        w.into_bytes()
    }
}
