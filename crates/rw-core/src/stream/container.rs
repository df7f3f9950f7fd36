//! Typed reading and writing of container chunks with RenderWare's find-chunk semantics
//! (`RwStreamFindChunk`, R-ST-5): expected children are found in order, every chunk skipped on
//! the way is kept at its position, and stray bytes after the last child are kept as the tail,
//! so a rewrite puts everything back where it was (R-ST-6, R-ST-11).

use std::borrow::Cow;

use crate::engine::Engine;
use crate::error::{Diagnostic, Error, ErrorKind, Result};

use super::chunk::Chunk;
use super::ids::{chunk_label, is_container, NA_OBJECT, STRUCT};
use super::reader::{Children, ChunkRef, Reader};
use super::writer::{Mark, Writer};
use super::LibraryId;

/// Chunks of a container that its typed decoder did not expect, with their positions, and the
/// container's tail.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Layout {
    /// `(k, chunk)`: `chunk` came right before the k-th expected child (k = number of expected
    /// children before it).
    pub unknown: Vec<(u32, Chunk)>,
    /// Bytes after the last whole child.
    pub tail: Vec<u8>,
}

/// What a typed container object keeps of its chunks besides its fields: the stamps of the
/// container and of its Struct, the layout of unexpected children, and bytes found after the
/// Struct's known fields (P-17).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Meta {
    /// The container chunk's stamp.
    pub library_id: LibraryId,
    /// The Struct child's stamp (the one that gates the layout, R-ST-4).
    pub struct_id: LibraryId,
    /// Unexpected children and tail.
    pub layout: Layout,
    /// Bytes after the known fields of the Struct.
    pub struct_tail: Vec<u8>,
}

impl Meta {
    /// Meta of an object read from container `c` whose Struct is `s`.
    pub fn read(c: &ChunkRef<'_>, s: &ChunkRef<'_>, struct_tail: Vec<u8>) -> Self {
        Meta {
            library_id: c.library_id,
            struct_id: s.library_id,
            layout: Layout::default(),
            struct_tail,
        }
    }

    /// Meta for a new object: every chunk stamped `library_id`.
    pub fn new(library_id: LibraryId) -> Self {
        Meta {
            library_id,
            struct_id: library_id,
            layout: Layout::default(),
            struct_tail: Vec::new(),
        }
    }
}

/// State of a read: the engine whose plugin registry decodes extensions, the diagnostics
/// collected so far, and the current chunk path.
pub struct ReadCtx<'e> {
    /// The engine with the registered plugins.
    pub engine: &'e Engine,
    /// Non-fatal findings.
    pub diagnostics: Vec<Diagnostic>,
    path: Vec<Cow<'static, str>>,
}

impl<'e> ReadCtx<'e> {
    /// A context reading with `engine`'s plugins.
    pub fn new(engine: &'e Engine) -> Self {
        ReadCtx {
            engine,
            diagnostics: Vec::new(),
            path: Vec::new(),
        }
    }

    /// Runs `f` one path segment deeper; errors get the segment added to their path.
    pub fn scope<T>(
        &mut self,
        segment: impl Into<Cow<'static, str>>,
        f: impl FnOnce(&mut Self) -> Result<T>,
    ) -> Result<T> {
        self.path.push(segment.into());
        let r = f(self);
        let seg = self.path.pop().unwrap_or_default();
        r.map_err(|e| e.within(seg))
    }

    /// The current chunk path.
    pub fn path(&self) -> String {
        self.path.join("/")
    }

    /// Records a note at `offset` under the current path.
    pub fn diag(&mut self, offset: u64, message: impl Into<String>) {
        self.push_diag(offset, message.into(), false);
    }

    /// Records a finding that makes the file invalid (its data is still kept).
    pub fn invalid(&mut self, offset: u64, message: impl Into<String>) {
        self.push_diag(offset, message.into(), true);
    }

    fn push_diag(&mut self, offset: u64, message: String, invalid: bool) {
        let path = self.path();
        self.diagnostics.push(Diagnostic {
            path,
            offset,
            message,
            invalid,
        });
    }

    /// Takes the unread rest of a Struct as its raw tail, with a diagnostic when non-empty
    /// (P-17).
    pub fn struct_tail(&mut self, r: &mut Reader<'_>) -> Vec<u8> {
        let offset = r.offset();
        let rest = r.rest();
        if !rest.is_empty() {
            self.diag(
                offset,
                format!("{} bytes after the struct's fields kept raw", rest.len()),
            );
        }
        rest.to_vec()
    }
}

/// Reads the children of one container in order with find-chunk semantics.
pub struct ContainerReader<'a> {
    kids: Children<'a>,
    found: u32,
    layout: Layout,
    end: u64,
    missing: u64,
}

impl<'a> ContainerReader<'a> {
    /// Starts reading the children of `c`.
    pub fn new(c: &ChunkRef<'a>) -> Self {
        ContainerReader {
            kids: c.children(),
            found: 0,
            layout: Layout::default(),
            end: c.payload_offset + c.payload.len() as u64,
            missing: c.missing,
        }
    }

    /// `RwStreamFindChunk(type)`: the next child of `type_id`, keeping every other chunk on
    /// the way as unexpected; a chunk of type 0 or the end of the container means the chunk
    /// is missing, an error. A sought container that overruns its parent (truncated input) is
    /// returned clipped, so the error names the deepest chunk that breaks.
    pub fn find(&mut self, type_id: u32, what: &'static str) -> Result<ChunkRef<'a>> {
        self.find_any(&[type_id], what)
    }

    /// Like [`ContainerReader::find`], for the first chunk of any of `types`.
    pub fn find_any(&mut self, types: &[u32], what: &'static str) -> Result<ChunkRef<'a>> {
        loop {
            match self.kids.peek() {
                Some(c) if types.contains(&c.type_id) => {
                    self.kids.consume_peeked(&c);
                    self.found += 1;
                    return Ok(c);
                }
                Some(c) if c.type_id == NA_OBJECT => {
                    return Err(Error::new(c.offset, ErrorKind::MissingChunk(what)).within(what));
                }
                Some(c) => {
                    self.kids.consume_peeked(&c);
                    self.layout.unknown.push((self.found, Chunk::from_ref(&c)));
                }
                None => return self.not_found(types, what),
            }
        }
    }

    fn not_found(&mut self, types: &[u32], what: &'static str) -> Result<ChunkRef<'a>> {
        if let Some(c) = self.kids.peek_clipped() {
            if types.contains(&c.type_id) && is_container(c.type_id) {
                self.kids.consume_all();
                self.found += 1;
                return Ok(c);
            }
            let kind = ErrorKind::Truncated { needed: c.missing };
            return Err(Error::new(c.offset, kind).within(what));
        }
        let offset = self.kids.offset();
        if self.missing > 0 {
            let kind = ErrorKind::Truncated {
                needed: self.missing,
            };
            return Err(Error::new(offset, kind).within(what));
        }
        Err(Error::new(offset, ErrorKind::MissingChunk(what)).within(what))
    }

    /// `find(STRUCT)`.
    pub fn find_struct(&mut self) -> Result<ChunkRef<'a>> {
        self.find(STRUCT, "struct")
    }

    /// The type of the next child, if any whole child is left.
    pub fn peek_type(&self) -> Option<u32> {
        self.kids.peek().map(|c| c.type_id)
    }

    /// Ends reading: every remaining child is kept as unexpected, the rest as the tail (with a
    /// diagnostic, P-1). A truncated container is an error here at the latest.
    pub fn finish(mut self, ctx: &mut ReadCtx<'_>) -> Result<Layout> {
        if self.missing > 0 {
            let kind = ErrorKind::Truncated {
                needed: self.missing,
            };
            return Err(Error::new(self.end, kind));
        }
        for c in self.kids.by_ref() {
            self.layout.unknown.push((self.found, Chunk::from_ref(&c)));
        }
        let tail = self.kids.tail();
        if !tail.is_empty() {
            ctx.diag(
                self.kids.offset(),
                format!(
                    "{} stray bytes after the last child kept as tail",
                    tail.len()
                ),
            );
            self.layout.tail = tail.to_vec();
        }
        if !self.layout.unknown.is_empty() {
            let labels: Vec<String> = self
                .layout
                .unknown
                .iter()
                .map(|(_, c)| chunk_label(c.type_id))
                .collect();
            ctx.diag(
                self.end,
                format!("unexpected chunks kept in place: {}", labels.join(", ")),
            );
        }
        Ok(self.layout)
    }
}

/// Writes one container: expected children are announced with [`ContainerWriter::child`], so
/// unexpected chunks of the layout go back before the same child, and the tail at the end.
pub struct ContainerWriter<'l> {
    mark: Mark,
    layout: &'l Layout,
    index: u32,
    next: usize,
}

impl Writer {
    /// Opens a container chunk that will be written with `layout`.
    pub fn container<'l>(
        &mut self,
        type_id: u32,
        library_id: LibraryId,
        layout: &'l Layout,
    ) -> ContainerWriter<'l> {
        ContainerWriter {
            mark: self.begin(type_id, library_id),
            layout,
            index: 0,
            next: 0,
        }
    }
}

impl ContainerWriter<'_> {
    fn flush(&mut self, w: &mut Writer, upto: u32) {
        while let Some((k, c)) = self.layout.unknown.get(self.next) {
            if *k > upto {
                break;
            }
            c.write(w);
            self.next += 1;
        }
    }

    /// Call before writing each expected child.
    pub fn child(&mut self, w: &mut Writer) {
        self.flush(w, self.index);
        self.index += 1;
    }

    /// Closes the container: remaining unexpected chunks, then the tail.
    pub fn finish(mut self, w: &mut Writer) {
        self.flush(w, u32::MAX);
        w.bytes(&self.layout.tail);
        w.end(self.mark);
    }
}
