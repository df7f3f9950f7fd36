//! UV animation dictionaries (spec ch19 §1.5, §2.2, §4.2): `RtDict`s of [`UvAnim`]s under the
//! schema `RpUVAnimGetDictSchema` returns, streamed as chunk 0x2B (`.uva`).
//!
//! The schema belongs to the engine RpUVAnim is attached to ([`dict_schema`]); its current
//! dictionary is where the material reader looks names up (R‑UV‑2, R‑UV‑3).

use std::sync::{Arc, RwLock, RwLockReadGuard, RwLockWriteGuard};

use rw_core::anim_chunk::AnimChunk;
use rw_core::dict::{uv_anim_schema, Dict, DictId, DictSchema};
use rw_core::error::{Error, ErrorKind, Result};
use rw_core::stream::ids::UV_ANIM_DICT;
use rw_core::stream::{ChunkRef, ReadCtx, Reader};
use rw_core::Engine;

use super::anim::UvAnim;
use super::UV_ANIM_PLUGIN_ID;

/// A UV animation dictionary (`RtDict` of `RpUVAnim`s).
pub type UvAnimDict = Dict<UvAnim>;

/// `RpUVAnimGetDictSchema`'s schema: name "UVAnim", dictionary chunk 0x2B, entry chunk
/// 0x1B, compatibility version 3.6.0.0; it keeps the live dictionaries and the current one.
/// Shared by the engine's material reader, so it sits behind a lock.
#[derive(Debug)]
pub struct UvAnimDictSchema {
    inner: RwLock<DictSchema<UvAnim>>,
}

impl Default for UvAnimDictSchema {
    fn default() -> Self {
        UvAnimDictSchema::new()
    }
}

impl UvAnimDictSchema {
    /// `RtDictSchemaInit` of the UV schema.
    pub fn new() -> Self {
        let core = uv_anim_schema();
        UvAnimDictSchema {
            inner: RwLock::new(DictSchema::new(
                "UVAnim",
                core.dict_chunk_type,
                core.entry_chunk_type,
                core.compatibility_version,
            )),
        }
    }

    /// Shared access to the schema and its dictionaries.
    pub fn read(&self) -> RwLockReadGuard<'_, DictSchema<UvAnim>> {
        self.inner.read().unwrap_or_else(|e| e.into_inner())
    }

    /// Exclusive access to the schema and its dictionaries.
    pub fn write(&self) -> RwLockWriteGuard<'_, DictSchema<UvAnim>> {
        self.inner.write().unwrap_or_else(|e| e.into_inner())
    }

    /// `RtDictSchemaStreamReadDict`: reads a 0x2B chunk into a new dictionary; each entry
    /// ends up held only by the dictionary (reference count 1).
    pub fn stream_read_dict(&self, c: &ChunkRef<'_>, ctx: &mut ReadCtx<'_>) -> Result<DictId> {
        self.write().stream_read_dict(c, ctx)
    }

    /// `RwStreamFindChunk(rwID_UVANIMDICT)` + `RtDictSchemaStreamReadDict` on the bytes of a
    /// `.uva` (or `.rws`) file: the first top-level 0x2B chunk.
    pub fn read_uva(&self, bytes: &[u8], engine: &Engine) -> Result<DictId> {
        let mut r = Reader::new(bytes, 0);
        while !r.is_empty() {
            let c = r.chunk()?;
            if c.type_id == UV_ANIM_DICT {
                let mut ctx = ReadCtx::new(engine);
                return self.stream_read_dict(&c, &mut ctx);
            }
        }
        Err(Error::new(0, ErrorKind::MissingChunk("uv anim dictionary")))
    }

    /// Adopts a dictionary the core read with its entries raw (`rw_core::Object::UvAnimDict`
    /// from `RwFile::read`): each entry is read as an [`UvAnim`] (`RtAnimAnimationStreamRead`)
    /// and the stamps and layout are kept, so it writes back the same bytes.
    pub fn adopt_core_dict(&self, core: &Dict<AnimChunk>) -> Result<DictId> {
        let mut entries = Vec::with_capacity(core.entries.len());
        for (i, e) in core.entries.iter().enumerate() {
            let mut w = rw_core::stream::Writer::new();
            e.write(&mut w);
            let a = UvAnim::from_bytes(w.as_bytes())
                .map_err(|err| err.within(format!("entry[{i}]")))?;
            entries.push(Arc::new(a));
        }
        let mut s = self.write();
        let id = s.create_dict();
        let d = s.dict_mut(id).expect("just created");
        d.meta = core.meta.clone();
        d.chunk_type = core.chunk_type;
        d.entries = entries;
        Ok(id)
    }

    /// `RtDictSchemaCreateDict`.
    pub fn create_dict(&self) -> DictId {
        self.write().create_dict()
    }

    /// `RtDictSchemaSetCurrentDict`.
    pub fn set_current_dict(&self, id: Option<DictId>) {
        self.write().set_current_dict(id);
    }

    /// `RtDictSchemaGetCurrentDict`.
    pub fn current_dict(&self) -> Option<DictId> {
        self.read().current_dict()
    }

    /// `RtDictAddEntry`: appends `anim` (no duplicate check) with a reference of its own.
    pub fn add_entry(&self, id: DictId, anim: &Arc<UvAnim>) -> Result<()> {
        self.write()
            .dict_mut(id)
            .ok_or_else(|| Error::usage("RtDictAddEntry: no such dictionary"))?
            .add_entry(anim);
        Ok(())
    }

    /// `RtDictFindNamedEntry` in dictionary `id` (exact, case-sensitive name).
    pub fn find_named_entry(&self, id: DictId, name: &str) -> Option<Arc<UvAnim>> {
        self.read().dict(id)?.find_named_entry(name).cloned()
    }

    /// The entry named `name` in the current dictionary, if there is one (what the material
    /// reader links to).
    pub fn find_in_current(&self, name: &str) -> Option<Arc<UvAnim>> {
        let s = self.read();
        let id = s.current_dict()?;
        s.dict(id)?.find_named_entry(name).cloned()
    }

    /// The entries of dictionary `id`, in order.
    pub fn entries(&self, id: DictId) -> Vec<Arc<UvAnim>> {
        self.read()
            .dict(id)
            .map(|d| d.entries.clone())
            .unwrap_or_default()
    }

    /// `RtDictStreamWrite`: the 0x2B chunk of dictionary `id`.
    pub fn dict_to_bytes(&self, id: DictId) -> Result<Vec<u8>> {
        let s = self.read();
        let d = s
            .dict(id)
            .ok_or_else(|| Error::usage("RtDictStreamWrite: no such dictionary"))?;
        let mut w = rw_core::stream::Writer::new();
        d.write(&mut w);
        Ok(w.into_bytes())
    }

    /// `RtDictDestroy`: releases every entry (animations still used by materials live on);
    /// the current dictionary becomes none if it was this one.
    pub fn destroy_dict(&self, id: DictId) -> bool {
        self.write().destroy_dict(id)
    }
}

/// `RpUVAnimGetDictSchema`: the UV dictionary schema of an engine RpUVAnim is attached to.
pub fn dict_schema(engine: &Engine) -> Option<&UvAnimDictSchema> {
    engine.global::<UvAnimDictSchema>(UV_ANIM_PLUGIN_ID)
}
