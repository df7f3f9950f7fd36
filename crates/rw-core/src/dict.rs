//! RtDict (User Guide Volume I, ch. 10): named-entry dictionaries described by a schema —
//! used by UV-animation dictionaries (chunk 0x2B, L-24) — with their stream format
//! (`RtDictSchemaStreamReadDict`, `RtDictStreamWrite`, `RtDictStreamGetSize`, …).
//!
//! Entries are reference counted with `Arc`: `AddEntry` adds a reference, removing an entry
//! or destroying the dictionary releases it, and an entry's `Drop` is the schema's destroy
//! callback.

use std::sync::Arc;

use crate::anim_chunk::AnimChunk;
use crate::error::{Error, Result, ResultExt};
use crate::stream::ids::{ANIM_ANIMATION, STRUCT, UV_ANIM_DICT};
use crate::stream::{ChunkRef, ContainerReader, LibraryId, Meta, ReadCtx, Reader, Writer};

/// What a dictionary's entries must provide (the schema's get-name and stream callbacks).
pub trait DictEntry: Sized {
    /// `RtDictEntryGetNameCallBack`.
    fn name(&self) -> String;
    /// `RtDictEntryStreamReadCallBack`: reads an entry chunk found by the dictionary.
    fn stream_read(c: &ChunkRef<'_>, ctx: &mut ReadCtx<'_>) -> Result<Self>;
    /// `RtDictEntryStreamWriteCallBack`: writes the whole entry chunk.
    fn stream_write(&self, w: &mut Writer);
}

impl DictEntry for AnimChunk {
    fn name(&self) -> String {
        self.uv_name().unwrap_or_default()
    }
    fn stream_read(c: &ChunkRef<'_>, _ctx: &mut ReadCtx<'_>) -> Result<Self> {
        AnimChunk::read(c)
    }
    fn stream_write(&self, w: &mut Writer) {
        self.write(w);
    }
}

/// `RtDict`: an ordered list of entries.
#[derive(Debug, Clone)]
pub struct Dict<E> {
    /// Stamps of the dictionary chunk and its Struct, unexpected children, struct tail.
    pub meta: Meta,
    /// The dictionary chunk type (0x2B for UV animations).
    pub chunk_type: u32,
    /// Entries in list order.
    pub entries: Vec<Arc<E>>,
}

impl<E: DictEntry> Dict<E> {
    /// `RtDictSchemaCreateDict`: an empty dictionary written as chunk `chunk_type`.
    pub fn new(chunk_type: u32, library_id: LibraryId) -> Self {
        Dict {
            meta: Meta::new(library_id),
            chunk_type,
            entries: Vec::new(),
        }
    }

    /// `RtDictAddEntry`: appends (no duplicate check) and adds a reference.
    pub fn add_entry(&mut self, entry: &Arc<E>) {
        self.entries.push(Arc::clone(entry));
    }

    /// `RtDictRemoveEntry`: finds the entry by identity and releases it (swap-remove, so
    /// the order changes, as in RenderWare). Returns whether it was found.
    pub fn remove_entry(&mut self, entry: &Arc<E>) -> bool {
        match self.entries.iter().position(|e| Arc::ptr_eq(e, entry)) {
            Some(i) => {
                self.entries.swap_remove(i);
                true
            }
            None => false,
        }
    }

    /// `RtDictFindNamedEntry`: the first entry whose name is exactly `name` (case
    /// sensitive).
    pub fn find_named_entry(&self, name: &str) -> Option<&Arc<E>> {
        self.entries.iter().find(|e| e.name() == name)
    }

    /// `RtDictForAllEntries`.
    pub fn for_all_entries(&self, mut f: impl FnMut(&E) -> bool) {
        for e in &self.entries {
            if !f(e) {
                break;
            }
        }
    }

    /// Reads a dictionary chunk (R-DI-2): the Struct's entry count, then that many entry
    /// chunks of `entry_type`. A Struct older than `compatibility_version` fails (no
    /// compatibility reader).
    pub fn read(
        c: &ChunkRef<'_>,
        entry_type: u32,
        compatibility_version: u32,
        ctx: &mut ReadCtx<'_>,
    ) -> Result<Dict<E>> {
        let mut cr = ContainerReader::new(c);
        let s = cr.find_struct()?;
        if s.version() < compatibility_version {
            return Err(Error::invalid(
                s.offset,
                format!(
                    "dictionary struct version 0x{:X} is older than 0x{compatibility_version:X} and no compatibility reader exists",
                    s.version()
                ),
            ))
            .within("struct");
        }
        let (n, struct_tail) = ctx.scope("struct", |ctx| {
            let mut r = s.reader();
            let n = r.i32()?;
            let body = Reader::new(c.payload, c.payload_offset);
            let n = body.check_count("dictionary entries", n.into(), 12)?;
            Ok((n, ctx.struct_tail(&mut r)))
        })?;
        let mut d = Dict {
            meta: Meta::read(c, &s, struct_tail),
            chunk_type: c.type_id,
            entries: Vec::with_capacity(n),
        };
        for i in 0..n {
            let e = cr
                .find(entry_type, "entry")
                .within_with(|| format!("[{i}]"))?;
            let entry = ctx.scope(format!("entry[{i}]"), |ctx| E::stream_read(&e, ctx))?;
            d.entries.push(Arc::new(entry));
        }
        d.meta.layout = cr.finish(ctx)?;
        Ok(d)
    }

    /// `RtDictStreamWrite` (R-DI-3).
    pub fn write(&self, w: &mut Writer) {
        let mut c = w.container(self.chunk_type, self.meta.library_id, &self.meta.layout);
        c.child(w);
        let m = w.begin(STRUCT, self.meta.struct_id);
        w.i32(self.entries.len() as i32);
        w.bytes(&self.meta.struct_tail);
        w.end(m);
        for e in &self.entries {
            c.child(w);
            e.stream_write(w);
        }
        c.finish(w);
    }

    /// `RtDictStreamGetSize`: the whole dictionary chunk, header included.
    pub fn stream_size(&self) -> usize {
        let mut w = Writer::new();
        self.write(&mut w);
        w.len()
    }
}

/// Handle of a dictionary owned by a schema.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DictId(usize);

/// `RtDictSchema` (`RtDictSchemaDestruct` = `Drop`): describes a kind of dictionary and keeps its live dictionaries and the
/// current one.
#[derive(Debug)]
pub struct DictSchema<E> {
    /// Schema name.
    pub name: &'static str,
    /// Dictionary chunk type.
    pub dict_chunk_type: u32,
    /// Entry chunk type.
    pub entry_chunk_type: u32,
    /// Oldest Struct version read without a compatibility reader.
    pub compatibility_version: u32,
    dicts: Vec<Option<Dict<E>>>,
    current: Option<DictId>,
}

impl<E: DictEntry> DictSchema<E> {
    /// `RtDictSchemaInit`.
    pub fn new(
        name: &'static str,
        dict_chunk_type: u32,
        entry_chunk_type: u32,
        compatibility_version: u32,
    ) -> Self {
        DictSchema {
            name,
            dict_chunk_type,
            entry_chunk_type,
            compatibility_version,
            dicts: Vec::new(),
            current: None,
        }
    }

    fn insert(&mut self, d: Dict<E>) -> DictId {
        self.dicts.push(Some(d));
        DictId(self.dicts.len() - 1)
    }

    /// `RtDictSchemaCreateDict`.
    pub fn create_dict(&mut self) -> DictId {
        let d = Dict::new(self.dict_chunk_type, LibraryId::DEFAULT);
        self.insert(d)
    }

    /// `RtDictSchemaStreamReadDict`: reads a dictionary chunk into a new dictionary of this
    /// schema (R-DI-2); on failure nothing is kept.
    pub fn stream_read_dict(&mut self, c: &ChunkRef<'_>, ctx: &mut ReadCtx<'_>) -> Result<DictId> {
        if c.type_id != self.dict_chunk_type {
            return Err(Error::invalid(
                c.offset,
                format!("chunk 0x{:X} is not a {} dictionary", c.type_id, self.name),
            ));
        }
        let d = Dict::read(c, self.entry_chunk_type, self.compatibility_version, ctx)?;
        Ok(self.insert(d))
    }

    /// The dictionary behind a handle.
    pub fn dict(&self, id: DictId) -> Option<&Dict<E>> {
        self.dicts.get(id.0)?.as_ref()
    }

    /// The dictionary behind a handle, mutable.
    pub fn dict_mut(&mut self, id: DictId) -> Option<&mut Dict<E>> {
        self.dicts.get_mut(id.0)?.as_mut()
    }

    /// `RtDictSchemaGetCurrentDict` (none by default).
    pub fn current_dict(&self) -> Option<DictId> {
        self.current
    }

    /// `RtDictSchemaSetCurrentDict`.
    pub fn set_current_dict(&mut self, id: Option<DictId>) {
        self.current = id.filter(|i| self.dict(*i).is_some());
    }

    /// `RtDictSchemaForAllDictionaries`.
    pub fn dictionaries(&self) -> impl Iterator<Item = (DictId, &Dict<E>)> {
        self.dicts
            .iter()
            .enumerate()
            .filter_map(|(i, d)| d.as_ref().map(|d| (DictId(i), d)))
    }

    /// `RtDictDestroy`: releases the dictionary's entries; destroying the current
    /// dictionary clears the current one.
    pub fn destroy_dict(&mut self, id: DictId) -> bool {
        let Some(slot) = self.dicts.get_mut(id.0) else {
            return false;
        };
        let existed = slot.take().is_some();
        if self.current == Some(id) {
            self.current = None;
        }
        existed
    }
}

/// The UV-animation dictionary schema's chunk types and version: dictionary 0x2B, entries
/// 0x1B, compatibility version 3.6.0.0.
pub fn uv_anim_schema() -> DictSchema<AnimChunk> {
    DictSchema::new("UV animation", UV_ANIM_DICT, ANIM_ANIMATION, 0x36000)
}
