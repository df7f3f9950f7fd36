//! Acceptance tests of the core spec for streams and plugins (`spec/core-volume1.md` §5):
//! AT-3 (old stamp and stray clump bytes), AT-4 (IMG padding), AT-5 (find-chunk skip), AT-6
//! (unknown plugin passthrough), AT-7 (fail-soft codec), AT-8 (always and rights callbacks),
//! AT-10 (top-level sequence) and AT-45 (check level: no invalid diagnostic in the corpus, a
//! truncated file fails naming its chunk path).
//!
//! Expected numbers are the spec's literals; chunk offsets and sizes are located with the
//! independent header walker of `support/`.

mod common;
mod support;

use std::sync::{Arc, Mutex};

use rw_core::error::ErrorKind;
use rw_core::plugin::registry::RightToRender;
use rw_core::plugin::{ExtData, ExtEntry, PluginData, StreamCodec};
use rw_core::stream::{Body, ChunkFile, LibraryId, ReadCtx, Reader, Writer};
use rw_core::{Engine, Object, ReadOutcome, RwFile};

fn read_ok(bytes: &[u8], engine: &Engine) -> ReadOutcome {
    RwFile::read(bytes, engine).unwrap_or_else(|e| panic!("read failed: {e}"))
}

/// AT-3 (P-1, P-5): `misc/rwbs_sample.dff`.
#[test]
fn at_3_old_stamp_and_stray_bytes() {
    let Some(root) = common::corpus() else { return };
    let bytes = common::read(&root, "misc/rwbs_sample.dff");
    assert_eq!(bytes.len(), 172);
    // Every stamp is 0x00000304 (version 0x30400).
    let chunks = support::walk(&bytes);
    assert!(!chunks.is_empty());
    for (h, _) in &chunks {
        assert_eq!(h.stamp, 0x0000_0304, "stamp of {h:?}");
        assert_eq!(LibraryId(h.stamp).version(), 0x30400);
    }
    // The clump tail: 8 bytes at file offsets 164–171, the only tail in the file.
    let tails: Vec<_> = chunks.iter().filter(|(_, t)| *t > 0).collect();
    assert_eq!(tails.len(), 1, "exactly one container with a tail");
    assert_eq!(tails[0].0.ty, 0x10);
    assert_eq!(tails[0].1, 8);
    assert_eq!(&bytes[164..172], &[0x02, 0x02, 0, 0, 0x01, 0x01, 0, 0]);

    let engine = Engine::default();
    let out = read_ok(&bytes, &engine);
    let clump = out.file.clump().expect("a clump");
    assert_eq!(clump.meta.library_id, LibraryId(0x304));
    assert_eq!(clump.meta.struct_id, LibraryId(0x304));
    // Clump Struct of 4 bytes: 0 atomics, no light/camera counts.
    let cs = support::child(&bytes, &support::top(&bytes)[0], 0x01, 0);
    assert_eq!(cs.size, 4);
    assert!(!clump.has_light_camera_counts);
    assert!(clump.atomics.is_empty());
    assert!(clump.lights.is_empty() && clump.cameras.is_empty());
    // One frame: identity, parent −1, flags 0, empty Extension.
    let list = clump.frame_list().unwrap().0;
    assert_eq!(list.frames.len(), 1);
    let f = &list.frames[0];
    assert_eq!(f.parent, -1);
    assert_eq!(f.matrix.flags, 0);
    assert_eq!(f.matrix.right.to_array(), [1.0, 0.0, 0.0]);
    assert_eq!(f.matrix.up.to_array(), [0.0, 1.0, 0.0]);
    assert_eq!(f.matrix.at.to_array(), [0.0, 0.0, 1.0]);
    assert_eq!(f.matrix.pos.to_array(), [0.0, 0.0, 0.0]);
    assert!(f.extension.entries.is_empty());
    // GeometryList with 0 geometries; empty clump Extension.
    let gl = clump
        .geometry_list
        .as_ref()
        .expect("3.4 clumps have a list");
    assert!(gl.geometries.is_empty());
    assert!(clump.extension.entries.is_empty());
    assert!(clump.extension.tail.is_empty());
    // The tail is kept on the clump.
    assert_eq!(
        clump.meta.layout.tail,
        vec![0x02, 0x02, 0, 0, 0x01, 0x01, 0, 0]
    );
    assert!(clump.meta.layout.unknown.is_empty());
    // Round trip identical.
    assert_eq!(out.file.to_bytes(&engine).unwrap(), bytes);
    // Exactly one tail diagnostic (at offset 164), nothing invalid.
    let tail_diags: Vec<_> = out
        .diagnostics
        .iter()
        .filter(|d| d.message.contains("tail"))
        .collect();
    assert_eq!(tail_diags.len(), 1, "{:?}", out.diagnostics);
    assert_eq!(tail_diags[0].offset, 164);
    assert!(tail_diags[0].path.starts_with("clump"));
    assert!(out.diagnostics.iter().all(|d| !d.invalid));
}

/// AT-4 (P-3): `gta/wuzimu.dff`.
#[test]
fn at_4_img_padding() {
    let Some(root) = common::corpus() else { return };
    let bytes = common::read(&root, "gta/wuzimu.dff");
    assert_eq!(bytes.len(), 83968);
    assert_eq!(bytes.len(), 41 * 2048);
    let top = support::top(&bytes);
    assert_eq!(top.len(), 1);
    assert_eq!(top[0].ty, 0x10);
    assert_eq!(top[0].end(), 82463, "the clump chunk ends at 82463");

    let engine = Engine::default();
    let out = read_ok(&bytes, &engine);
    assert_eq!(out.file.objects.len(), 1);
    assert_eq!(out.file.trailing.len(), 1505);
    assert!(out.file.trailing.iter().all(|&b| b == 0));
    let clump = out.file.clump().unwrap();
    assert_eq!(clump.meta.library_id.version(), 0x36003);
    assert_eq!(clump.meta.struct_id.version(), 0x36003);
    assert_eq!(clump.frame_list().unwrap().0.frames.len(), 33);
    assert_eq!(
        clump.frame_list().unwrap().0.frames[0].matrix.flags,
        0x20003
    );
    assert_eq!(clump.atomics.len(), 1);
    let a = &clump.atomics[0];
    assert_eq!(a.frame, 1);
    assert_eq!(a.geometry, 0);
    assert_eq!(
        a.pipeline(),
        Some(RightToRender {
            plugin_id: 0x116,
            extra_data: 1
        })
    );
    // L-14: the atomic Extension is one 0x1F chunk `16 01 00 00 01 00 00 00`.
    let ae = support::path(&bytes, &[(0x14, 0), (0x03, 0)]);
    let kids = support::children(&bytes, &ae);
    assert_eq!(kids.len(), 1);
    assert_eq!(kids[0].ty, 0x1F);
    assert_eq!(kids[0].bytes(&bytes), &[0x16, 0x01, 0, 0, 0x01, 0, 0, 0]);

    assert_eq!(clump.geometries().len(), 1);
    let g = &clump.geometries()[0];
    assert_eq!(g.format, 0x0001_0036);
    assert_eq!(g.num_vertices, 990);
    assert_eq!(g.vertex_count(), 990);
    assert_eq!(g.triangles.len(), 1218);
    let mesh = g.mesh_header().expect("BinMesh decoded");
    assert!(!mesh.is_tristrip(), "BinMesh is a triangle list");
    let skin = g.extension.raw(0x116).expect("skin kept raw");
    assert_eq!(skin.len(), 21895);
    assert!(
        g.extension.entry(0x0253_F2FD).is_some(),
        "Rockstar breakable kept"
    );
    let ids: Vec<u32> = g.extension.entries.iter().map(|e| e.plugin_id).collect();
    assert_eq!(ids[0], 0x50E, "BinMesh first: {ids:X?}");
    assert!(ids.contains(&0x116));

    assert_eq!(out.file.to_bytes(&engine).unwrap(), bytes);
    let pad: Vec<_> = out
        .diagnostics
        .iter()
        .filter(|d| d.message.contains("padding"))
        .collect();
    assert_eq!(pad.len(), 1, "{:?}", out.diagnostics);
    assert_eq!(pad[0].offset, 82463);
    assert!(out.diagnostics.iter().all(|d| !d.invalid));
}

/// AT-5 (R-ST-5): an unknown chunk between the clump Struct and its FrameList is kept in place.
#[test]
fn at_5_find_chunk_skip() {
    let engine = Engine::default();
    let base = rw_core::sample::cube_clump_bytes(&engine).unwrap();
    let clump_h = support::top(&base)[0];
    let kids = support::children(&base, &clump_h);
    assert_eq!(kids[0].ty, 0x01);
    assert_eq!(kids[1].ty, 0x0E);
    let insert_at = kids[1].offset;
    let payload = [0xA1, 0xA2, 0xA3, 0xA4, 0xA5, 0xA6, 0xA7, 0xA8];
    let mut w = Writer::new();
    w.leaf(0x0253_F2FF, LibraryId::DEFAULT, &payload);
    let unknown = w.into_bytes();
    assert_eq!(unknown.len(), 20);
    let mut bytes = base.clone();
    bytes.splice(insert_at..insert_at, unknown.iter().copied());
    support::put_u32(&mut bytes, 4, (clump_h.size + 20) as u32);

    let out = read_ok(&bytes, &engine);
    let clump = out.file.clump().unwrap();
    assert_eq!(clump.meta.layout.unknown.len(), 1);
    let (k, c) = &clump.meta.layout.unknown[0];
    assert_eq!(
        *k, 1,
        "kept before the second expected child (the frame list)"
    );
    assert_eq!(c.type_id, 0x0253_F2FF);
    assert_eq!(c.library_id, LibraryId::DEFAULT);
    assert_eq!(c.body, Body::Leaf(payload.to_vec()));
    assert_eq!(clump.frame_list().unwrap().0.frames.len(), 1);
    assert_eq!(clump.atomics.len(), 1);
    assert_eq!(out.file.to_bytes(&engine).unwrap(), bytes, "output = input");
}

/// The unknown 13-byte chunk of AT-6.
const UNKNOWN_13: [u8; 13] = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13];
/// A user data payload (one set "abc" of one int, value 7): 24 bytes.
const USER_DATA: [u8; 24] = [
    1, 0, 0, 0, 4, 0, 0, 0, b'a', b'b', b'c', 0, 1, 0, 0, 0, 1, 0, 0, 0, 7, 0, 0, 0,
];

/// AT-6's fixture: the sample cube clump whose geometry Extension holds BinMesh, a chunk
/// 0x00ABCDEF of 13 bytes, then UserData 0x11F.
fn at_6_fixture(engine: &Engine) -> Vec<u8> {
    let mut clump = rw_core::sample::cube_clump().unwrap();
    let g = &mut clump.geometries_mut()[0];
    assert_eq!(g.extension.entries.len(), 1, "the sample has its BinMesh");
    for (id, payload) in [(0x00AB_CDEF, &UNKNOWN_13[..]), (0x11F, &USER_DATA[..])] {
        g.extension.entries.push(ExtEntry {
            plugin_id: id,
            library_id: LibraryId::DEFAULT,
            data: ExtData::Raw(payload.to_vec()),
        });
    }
    let mut w = Writer::new();
    clump.write(engine, &mut w).unwrap();
    w.into_bytes()
}

/// The geometry Extension of the AT-6 fixture.
fn geometry_extension(bytes: &[u8]) -> support::H {
    support::path(bytes, &[(0x1A, 0), (0x0F, 0), (0x03, 0)])
}

/// AT-6 (R-PL-3/4): unknown plugin chunks pass through in order.
#[test]
fn at_6_unknown_plugin_passthrough() {
    let engine = Engine::default();
    let bytes = at_6_fixture(&engine);
    let ext = geometry_extension(&bytes);
    // 12·3 + payloads: BinMesh of the cube list (12 + 8 + 36·4 = 164), 13, 24.
    assert_eq!(ext.size, 12 * 3 + 164 + 13 + 24);
    let kids = support::children(&bytes, &ext);
    let layout: Vec<(u32, usize)> = kids.iter().map(|h| (h.ty, h.size)).collect();
    assert_eq!(layout, vec![(0x50E, 164), (0x00AB_CDEF, 13), (0x11F, 24)]);

    let out = read_ok(&bytes, &engine);
    let g = &out.file.clump().unwrap().geometries()[0];
    let ids: Vec<u32> = g.extension.entries.iter().map(|e| e.plugin_id).collect();
    assert_eq!(ids, vec![0x50E, 0x00AB_CDEF, 0x11F]);
    assert!(matches!(g.extension.entries[0].data, ExtData::Typed(_)));
    assert_eq!(g.extension.raw(0x00AB_CDEF), Some(&UNKNOWN_13[..]));
    assert_eq!(g.extension.raw(0x11F), Some(&USER_DATA[..]));
    assert!(out.diagnostics.iter().all(|d| !d.invalid));
    assert_eq!(out.file.to_bytes(&engine).unwrap(), bytes);
}

/// A codec for UserData (0x11F) that refuses every payload.
struct FailingCodec;

impl<O> StreamCodec<O> for FailingCodec {
    fn read(
        &self,
        r: &mut Reader<'_>,
        _owner: &O,
        _ctx: &mut ReadCtx<'_>,
    ) -> rw_core::Result<Box<dyn PluginData>> {
        Err(r.invalid("test codec refuses user data"))
    }
    fn write(&self, _: &dyn PluginData, _: &O, _: &mut Writer) -> rw_core::Result<bool> {
        Err(rw_core::Error::usage("test codec cannot write"))
    }
}

/// AT-7 (R-ST-8): a failing codec leaves its chunk raw with one diagnostic.
#[test]
fn at_7_fail_soft_codec() {
    let bytes = at_6_fixture(&Engine::default());
    let mut engine = Engine::init();
    {
        let e = engine.plugins_mut().unwrap();
        e.geometry.register(0x11F).unwrap();
        e.geometry
            .register_stream(0x11F, Arc::new(FailingCodec))
            .unwrap();
    }
    let out = read_ok(&bytes, &engine);
    let g = &out.file.clump().unwrap().geometries()[0];
    let ids: Vec<u32> = g.extension.entries.iter().map(|e| e.plugin_id).collect();
    assert_eq!(ids, vec![0x50E, 0x00AB_CDEF, 0x11F]);
    match &g.extension.entry(0x11F).unwrap().data {
        ExtData::Raw(b) => assert_eq!(b, &USER_DATA),
        ExtData::Typed(_) => panic!("the refused chunk must stay raw"),
    }
    let invalid: Vec<_> = out.diagnostics.iter().filter(|d| d.invalid).collect();
    assert_eq!(invalid.len(), 1, "{:?}", out.diagnostics);
    let d = invalid[0];
    let ud = support::child(&bytes, &geometry_extension(&bytes), 0x11F, 0);
    assert_eq!(
        d.offset,
        ud.payload() as u64,
        "offset of the refused payload"
    );
    let shown = d.to_string();
    assert!(
        shown.starts_with("clump/geometry list/geometry[0]/extension"),
        "{shown}"
    );
    assert!(shown.contains("user data"), "{shown}");
    assert!(shown.contains(&format!("0x{:X}", ud.payload())), "{shown}");
    assert_eq!(out.file.to_bytes(&engine).unwrap(), bytes);
}

/// AT-8 (R-PL-5/6): always and rights callbacks on atomics.
#[test]
fn at_8_always_and_rights_callbacks() {
    let Some(root) = common::corpus() else { return };
    // Events in call order: "always" from plugin 0xFFF0, ("rights", extraData) from 0x116.
    let events = Arc::new(Mutex::new(Vec::<(&'static str, u32)>::new()));
    let mut engine = Engine::init();
    {
        let e = engine.plugins_mut().unwrap();
        e.atomic.register(0x00FFF0).unwrap();
        let ev = Arc::clone(&events);
        e.atomic
            .set_always(
                0x00FFF0,
                Arc::new(move |_| ev.lock().unwrap().push(("always", 0))),
            )
            .unwrap();
        // A stand-in for the skin plugin: rights callbacks belong to a registered plugin.
        e.atomic.register(0x116).unwrap();
        let ev = Arc::clone(&events);
        e.atomic
            .set_rights(
                0x116,
                Arc::new(move |_, extra| ev.lock().unwrap().push(("rights", extra))),
            )
            .unwrap();
    }
    let bytes = common::read(&root, "rwsdk37/examples/hanim1/models/clump.dff");
    read_ok(&bytes, &engine);
    let got = std::mem::take(&mut *events.lock().unwrap());
    let count = |name| got.iter().filter(|e| e.0 == name).count();
    assert_eq!(count("always"), 12);
    assert_eq!(count("rights"), 12);
    assert!(got.iter().filter(|e| e.0 == "rights").all(|e| e.1 == 1));
    // Per atomic, the rights callback runs after the always callbacks (R-PL-6).
    assert_eq!(got, [("always", 0), ("rights", 1)].repeat(12));

    let bytes = common::read(
        &root,
        "rwsdk37/examples/Tutorials/Tutorial2/models/cube.dff",
    );
    read_ok(&bytes, &engine);
    assert_eq!(*events.lock().unwrap(), vec![("always", 0)]);
}

/// AT-10 (R-ST-12): a UV-animation dictionary followed by a clump.
#[test]
fn at_10_top_level_sequence() {
    let Some(root) = common::corpus() else { return };
    let uva = common::read(&root, "rwsdk37/examples/uvanim/models/lavawrld.uva");
    let cube = common::read(
        &root,
        "rwsdk37/examples/Tutorials/Tutorial2/models/cube.dff",
    );
    let mut bytes = uva.clone();
    bytes.extend_from_slice(&cube);

    let tree = ChunkFile::parse(&bytes).unwrap();
    assert_eq!(tree.chunks.len(), 2);
    assert_eq!(tree.chunks[0].type_id, 0x2B);
    assert_eq!(tree.chunks[1].type_id, 0x10);
    assert!(tree.trailing.is_empty());
    assert_eq!(tree.to_bytes(), bytes);

    let engine = Engine::default();
    let out = read_ok(&bytes, &engine);
    assert_eq!(out.file.objects.len(), 2);
    assert!(matches!(out.file.objects[0], Object::UvAnimDict(_)));
    let clump = out
        .file
        .clump()
        .expect("the clump is found after the 0x2B chunk");
    assert_eq!(clump.atomics.len(), 1);
    assert_eq!(clump.geometries().len(), 1);
    assert_eq!(out.file.to_bytes(&engine).unwrap(), bytes);
}

/// AT-45 (check level): every corpus file reads with no invalid diagnostic; a truncated
/// `cube.dff` fails naming the chunk path and the overrun.
#[test]
fn at_45_check_level() {
    let Some(root) = common::corpus() else { return };
    let engine = Engine::default();
    let files = common::corpus_files(&root);
    assert!(files.len() >= 62, "{} corpus files", files.len());
    let mut problems = Vec::new();
    for f in &files {
        let rel = f.strip_prefix(&root).unwrap().display().to_string();
        let bytes = std::fs::read(f).unwrap();
        match RwFile::read(&bytes, &engine) {
            Ok(out) => {
                for d in out.diagnostics.iter().filter(|d| d.invalid) {
                    problems.push(format!("{rel}: invalid: {d}"));
                }
            }
            Err(e) => problems.push(format!("{rel}: error: {e}")),
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));

    let cube = common::read(
        &root,
        "rwsdk37/examples/Tutorials/Tutorial2/models/cube.dff",
    );
    assert_eq!(cube.len(), 956);
    let e = RwFile::read(&cube[..500], &engine).expect_err("truncated file");
    let shown = e.to_string();
    assert!(
        shown.starts_with("clump/geometry list/geometry[0]/struct"),
        "{shown}"
    );
    // L-5: the geometry Struct payload runs from 184 to 608, 108 bytes past the cut.
    assert_eq!(e.kind, ErrorKind::Truncated { needed: 108 });
    // The offset named is that of the overrunning Struct chunk (L-5: @172 = 0xAC).
    assert_eq!(e.offset, 172);
    assert!(shown.ends_with("at 0xAC"), "{shown}");
}
