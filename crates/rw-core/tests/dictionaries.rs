//! Acceptance tests of the core spec for RtDict dictionaries (`spec/core-volume1.md` §5):
//! AT-42 (UV dictionaries, L-24), AT-43 (dictionary sizes, R-DI-3) and AT-44 (dictionary
//! lifetime, R-DI-2/4). AT-26 (strings) is a unit test of `stream::string`.

mod common;
mod support;

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

use rw_core::anim_chunk::{AnimChunk, SCHEME_UV_PARAM};
use rw_core::dict::{Dict, DictEntry, DictSchema};
use rw_core::stream::{ChunkRef, LibraryId, ReadCtx, Reader, Writer};
use rw_core::{Engine, RwFile};

fn uv_dict(rel: &str) -> Option<(Vec<u8>, Dict<AnimChunk>)> {
    let root = common::corpus()?;
    let bytes = common::read(&root, rel);
    let out = RwFile::read(&bytes, &Engine::default()).unwrap_or_else(|e| panic!("{rel}: {e}"));
    let d = out
        .file
        .uv_anim_dict()
        .expect("a UV-animation dictionary")
        .clone();
    Some((bytes, d))
}

fn names(d: &Dict<AnimChunk>) -> Vec<String> {
    d.entries.iter().map(|e| e.name()).collect()
}

/// L-24: each entry chunk is `20 + 4 + 32 + 32 + 32·numFrames` bytes.
fn check_entry_sizes(bytes: &[u8], d: &Dict<AnimChunk>) {
    let top = support::top(bytes)[0];
    let entries: Vec<_> = support::children(bytes, &top)
        .into_iter()
        .filter(|h| h.ty == 0x1B)
        .collect();
    assert_eq!(entries.len(), d.entries.len());
    for (h, e) in entries.iter().zip(&d.entries) {
        assert_eq!(h.size, 20 + 4 + 32 + 32 + 32 * e.num_frames as usize);
        assert_eq!(h.stamp, 0x1803_FFFF);
    }
}

/// AT-42 (L-24, R-DI-2/4): `lavawrld.uva` and `tunnel.uva`.
#[test]
fn at_42_uv_dictionaries() {
    if let Some((bytes, d)) = uv_dict("rwsdk37/examples/uvanim/models/lavawrld.uva") {
        assert_eq!(d.chunk_type, 0x2B);
        assert_eq!(names(&d), vec!["lava"]);
        let e = &d.entries[0];
        assert_eq!(e.type_id, 0x1C1);
        assert_eq!(e.type_id, SCHEME_UV_PARAM);
        assert_eq!(e.num_frames, 11);
        assert_eq!(e.duration, 5.0);
        // Stamps: dictionary 3.7.0.2, Struct and entry 3.6.0.3, preserved.
        assert_eq!(d.meta.library_id, LibraryId(0x1C02_FFFF));
        assert_eq!(d.meta.struct_id, LibraryId(0x1803_FFFF));
        assert_eq!(e.library_id, LibraryId(0x1803_FFFF));
        let top = support::top(&bytes)[0];
        assert_eq!(top.stamp, 0x1C02_FFFF);
        assert_eq!(support::child(&bytes, &top, 0x01, 0).stamp, 0x1803_FFFF);
        check_entry_sizes(&bytes, &d);
        let mut w = Writer::new();
        d.write(&mut w);
        assert_eq!(w.into_bytes(), bytes, "stamps preserved");
    }
    if let Some((bytes, d)) = uv_dict("rwsdk37/examples/uvanim/models/tunnel.uva") {
        assert_eq!(names(&d), vec!["1 - Default", "2 - Default", "Material #0"]);
        let found = d.find_named_entry("2 - Default").expect("entry 1");
        assert!(Arc::ptr_eq(found, &d.entries[1]));
        assert!(
            d.find_named_entry("2 - default").is_none(),
            "case sensitive"
        );
        check_entry_sizes(&bytes, &d);
    }
}

/// AT-43 (R-DI-3): `RtDictStreamGetSize` = file size; `RtDictStreamWrite` reproduces the file.
#[test]
fn at_43_dictionary_sizes() {
    for (rel, size) in [
        ("rwsdk37/examples/uvanim/models/tunnel.uva", 872),
        ("rwsdk37/examples/uvanim/models/lavawrld.uva", 480),
    ] {
        let Some((bytes, d)) = uv_dict(rel) else {
            return;
        };
        assert_eq!(bytes.len(), size, "{rel}");
        assert_eq!(d.stream_size(), size, "{rel}");
        let mut w = Writer::new();
        d.write(&mut w);
        assert_eq!(w.into_bytes(), bytes, "{rel}");
    }
}

/// Destroy-callback count of [`Counted`] entries.
static DESTROYED: AtomicUsize = AtomicUsize::new(0);

/// A test entry type: a UV animation whose destruction is counted.
#[derive(Debug)]
struct Counted(AnimChunk);

impl Drop for Counted {
    fn drop(&mut self) {
        DESTROYED.fetch_add(1, Ordering::SeqCst);
    }
}

impl DictEntry for Counted {
    fn name(&self) -> String {
        self.0.uv_name().unwrap_or_default()
    }
    fn stream_read(c: &ChunkRef<'_>, _ctx: &mut ReadCtx<'_>) -> rw_core::Result<Self> {
        AnimChunk::read(c).map(Counted)
    }
    fn stream_write(&self, w: &mut Writer) {
        self.0.write(w);
    }
}

/// AT-44 (R-DI-2/4): reading leaves one reference per entry; removing an entry releases it
/// once; destroying the current dictionary clears the current one.
#[test]
fn at_44_dictionary_lifetime() {
    let Some(root) = common::corpus() else { return };
    let bytes = common::read(&root, "rwsdk37/examples/uvanim/models/tunnel.uva");
    let engine = Engine::default();
    let mut schema: DictSchema<Counted> = DictSchema::new("counted UV", 0x2B, 0x1B, 0x36000);
    assert_eq!(
        schema.current_dict(),
        None,
        "no current dictionary by default"
    );
    let c = Reader::new(&bytes, 0).chunk().unwrap();
    let mut ctx = ReadCtx::new(&engine);
    let id = schema.stream_read_dict(&c, &mut ctx).unwrap();
    assert_eq!(
        DESTROYED.load(Ordering::SeqCst),
        0,
        "reading destroys nothing"
    );
    let d = schema.dict(id).unwrap();
    assert_eq!(d.entries.len(), 3);
    for e in &d.entries {
        assert_eq!(
            Arc::strong_count(e),
            1,
            "the dictionary holds the only reference"
        );
    }
    let mut w = Writer::new();
    d.write(&mut w);
    assert_eq!(w.into_bytes(), bytes);

    // RemoveEntry releases the dictionary's reference exactly once.
    let probe = Arc::clone(&schema.dict(id).unwrap().entries[0]);
    assert_eq!(probe.name(), "1 - Default");
    assert_eq!(Arc::strong_count(&probe), 2);
    assert!(schema.dict_mut(id).unwrap().remove_entry(&probe));
    assert_eq!(Arc::strong_count(&probe), 1);
    assert_eq!(schema.dict(id).unwrap().entries.len(), 2);
    assert!(!schema.dict_mut(id).unwrap().remove_entry(&probe), "gone");
    assert_eq!(DESTROYED.load(Ordering::SeqCst), 0);
    drop(probe);
    assert_eq!(DESTROYED.load(Ordering::SeqCst), 1, "destroyed once");

    // Destroying the current dictionary clears `current` and releases its entries.
    schema.set_current_dict(Some(id));
    assert_eq!(schema.current_dict(), Some(id));
    assert!(schema.destroy_dict(id));
    assert_eq!(schema.current_dict(), None);
    assert!(schema.dict(id).is_none());
    assert_eq!(DESTROYED.load(Ordering::SeqCst), 3);
}
