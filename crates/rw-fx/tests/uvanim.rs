//! Acceptance tests of RpUVAnim (spec ch19-21 §7 AT-01…AT-15), the rules R-UV-1…R-UV-20 of
//! §3.1, the stream layouts of §4.2–4.4 on the SDK's uvanim example files, and hostile input.
//! Expected values come from the spec's golden data (§4.8, §7) or are worked out by hand.

mod common;

use common::{find, read_material, write_material};

use std::f32::consts::PI;
use std::path::PathBuf;
use std::sync::{Arc, Weak};

use rw_anim::anim::{AnimRegistry, Interpolator, KeyFrame, PlayableAnimation, Scheme};
use rw_core::material::Material;
use rw_core::stream::LibraryId;
use rw_core::{Engine, Object, RwFile};
use rw_fx::matfx::{self, Effects, UvMatrix};
use rw_fx::uvanim::{
    self, dict_schema, KeyFrameType, LinearKeyData, ParamKeyData, UvAnim, UvAnimMaterial,
    UvInterpFrame, UvKeyFrames, UvLinearScheme, UvParamScheme,
};

// ---------------------------------------------------------------------------------------
// Helpers

const DIR: &str = "rwsdk37/examples/uvanim/models";

fn corpus() -> Option<PathBuf> {
    rw_corpus::root()
}

fn corpus_file(root: &std::path::Path, name: &str) -> Vec<u8> {
    rw_corpus::read(root, &format!("{DIR}/{name}"))
}

fn engine() -> Engine {
    let mut e = Engine::init();
    matfx::attach(&mut e).unwrap();
    uvanim::attach(&mut e).unwrap();
    e.open().unwrap();
    e.start().unwrap();
    e
}

fn close(a: f32, b: f32, tol: f32) -> bool {
    (a - b).abs() <= tol
}

fn assert_matrix(m: &UvMatrix, right: [f32; 2], up: [f32; 2], pos: [f32; 2], tol: f32) {
    let want = UvMatrix { right, up, pos };
    assert!(m.approx_eq(&want, tol), "{m:?} != {want:?}");
}

fn linear(name: &str, map: &[u32], tracks: Vec<Vec<(f32, UvMatrix)>>) -> Arc<UvAnim> {
    Arc::new(UvAnim::from_tracks(name, map, KeyFrameType::Linear, tracks).unwrap())
}

/// A one-node linear animation holding `m` from 0 to 1.
fn constant(name: &str, channel: u32, m: UvMatrix) -> Arc<UvAnim> {
    linear(name, &[channel], vec![vec![(0.0, m), (1.0, m)]])
}

fn uv_material() -> Material {
    let mut m = Material::new(LibraryId::DEFAULT);
    matfx::material_set_effects(&mut m, Effects::UvTransform);
    m
}

fn data(m: &Material) -> &UvAnimMaterial {
    uvanim::material_uv_anim(m).expect("material has UV anim data")
}

fn data_mut(m: &mut Material) -> &mut UvAnimMaterial {
    uvanim::material_uv_anim_mut(m).expect("material has UV anim data")
}

fn slot_anim_name(m: &Material, slot: usize) -> Option<String> {
    data(m).slot(slot).map(|s| s.anim_name())
}

/// The UvAnim a slot plays.
fn with_slot_anim<T>(m: &Material, slot: usize, f: impl FnOnce(&UvAnim) -> T) -> T {
    let a = data(m).slot(slot).unwrap().anim().unwrap();
    f(a.as_any().downcast_ref::<UvAnim>().unwrap())
}

/// Reads a .uva into the engine's schema, sets it current and returns its handle.
fn load_uva(e: &Engine, bytes: &[u8]) -> rw_core::dict::DictId {
    let s = dict_schema(e).unwrap();
    let id = s.read_uva(bytes, e).unwrap();
    s.set_current_dict(Some(id));
    id
}

fn param_frames(a: &UvAnim) -> &Vec<KeyFrame<ParamKeyData>> {
    match a.keys() {
        UvKeyFrames::Param(p) => &p.frames,
        UvKeyFrames::Linear(_) => panic!("expected parametric keyframes"),
    }
}

// ---------------------------------------------------------------------------------------
// Real files (§4.8)

/// AT-01: lavawrld.uva has one parametric entry "lava" of 11 keyframes over 5 s, one node,
/// held only by the dictionary; k3 is (2.125; 0, 1, 1, 0, 0, 0.85); the whole 480 bytes are
/// read and written back identically.
#[test]
fn at_01_parse_lavawrld_uva() {
    let Some(root) = corpus() else { return };
    let bytes = corpus_file(&root, "lavawrld.uva");
    assert_eq!(bytes.len(), 480);
    let e = engine();
    let s = dict_schema(&e).unwrap();
    let id = s.read_uva(&bytes, &e).unwrap();
    let entries = s.entries(id);
    assert_eq!(entries.len(), 1);
    let lava = &entries[0];
    assert_eq!(lava.name(), "lava");
    assert_eq!(lava.type_id(), 0x1C1);
    assert_eq!(lava.num_frames(), 11);
    assert_eq!(lava.duration(), 5.0);
    assert_eq!(lava.num_nodes(), Some(1));
    assert_eq!(lava.node_to_channel_map()[0], 0);
    assert_eq!(lava.node_to_channel_map()[1], 0xDDDD_DDDD, "junk kept");
    let k3 = &param_frames(lava)[3];
    assert_eq!(k3.time, 2.125);
    assert_eq!(k3.prev, Some(2));
    let d = k3.data;
    assert_eq!(
        (d.theta, d.s0, d.s1, d.skew, d.x),
        (0.0, 1.0, 1.0, 0.0, 0.0)
    );
    assert!(close(d.y, 0.85, 1e-6), "{}", d.y);
    let ks = param_frames(lava);
    let want = [
        (0.0, 0.0, None),
        (0.125, 0.05, Some(0)),
        (0.375, 0.15, Some(1)),
        (2.125, 0.85, Some(2)),
        (2.375, 0.95, Some(3)),
        (2.5, 1.0, Some(4)),
        (2.625, 1.05, Some(5)),
        (2.875, 1.15, Some(6)),
        (4.625, 1.85, Some(7)),
        (4.875, 1.95, Some(8)),
        (5.0, 2.0, Some(9)),
    ];
    for (k, (t, y, p)) in ks.iter().zip(want) {
        assert_eq!(k.time, t);
        assert!(close(k.data.y, y, 1e-6));
        assert_eq!(k.prev, p);
    }
    // One reference: the handle in `entries` is ours.
    drop(entries);
    let w = Arc::downgrade(&s.entries(id)[0]);
    assert_eq!(w.strong_count(), 1, "refCount 1, held by the dictionary");
    assert_eq!(
        s.dict_to_bytes(id).unwrap(),
        bytes,
        "byte-identical rewrite"
    );
}

/// AT-02: tunnel.uva's entries in order, their keyframe counts and chunk sizes (88 + 32·n);
/// junk initial previous indices and 0xDDDDDDDD map entries are accepted.
#[test]
fn at_02_parse_tunnel_uva() {
    let Some(root) = corpus() else { return };
    let bytes = corpus_file(&root, "tunnel.uva");
    assert_eq!(bytes.len(), 872);
    let e = engine();
    let s = dict_schema(&e).unwrap();
    let id = s.read_uva(&bytes, &e).unwrap();
    let entries = s.entries(id);
    let names: Vec<String> = entries.iter().map(|a| a.name()).collect();
    assert_eq!(names, ["1 - Default", "2 - Default", "Material #0"]);
    let counts: Vec<usize> = entries.iter().map(|a| a.num_frames()).collect();
    assert_eq!(counts, [6, 9, 2]);
    let sizes: Vec<usize> = entries.iter().map(|a| a.stream_size()).collect();
    assert_eq!(sizes, [280, 376, 152]);
    for a in &entries {
        assert_eq!(a.type_id(), 0x1C1);
        assert_eq!(a.duration().to_bits(), 0x4055_5555, "3.3333333");
        assert_eq!(a.num_nodes(), Some(1));
    }
    // "1 - Default": x = 0.3·t.
    let xs: Vec<f32> = param_frames(&entries[0]).iter().map(|k| k.data.x).collect();
    for (x, want) in xs.iter().zip([0.0, 0.05, 0.15, 0.85, 0.95, 1.0]) {
        assert!(close(*x, want, 1e-5), "{xs:?}");
    }
    // "2 - Default" k1 = (0.16667; θ 0.02094, s 1.42857, x = y = −0.21429).
    let k1 = param_frames(&entries[1])[1];
    assert!(close(k1.time, 0.16667, 1e-4));
    assert!(close(k1.data.theta, 0.02094, 1e-4));
    assert!(close(k1.data.s0, 1.42857, 1e-4) && close(k1.data.s1, 1.42857, 1e-4));
    assert!(close(k1.data.x, -0.21429, 1e-4) && close(k1.data.y, -0.21429, 1e-4));
    // "Material #0": y 0 → 1.
    let m0 = param_frames(&entries[2]);
    assert_eq!((m0[0].data.y, m0[1].data.y), (0.0, 1.0));
    assert_eq!(
        s.dict_to_bytes(id).unwrap(),
        bytes,
        "byte-identical rewrite"
    );
}

/// AT-04: with tunnel.uva current, tunnel.dff's material links slot 0 to "1 - Default";
/// the entry's reference count is 2, 1 after the dictionary is destroyed, and it is freed
/// with the clump. The clump writes back byte-identically.
#[test]
fn at_04_link_on_load_tunnel_dff() {
    let Some(root) = corpus() else { return };
    let e = engine();
    let id = load_uva(&e, &corpus_file(&root, "tunnel.uva"));
    let s = dict_schema(&e).unwrap();
    let weak: Weak<UvAnim> = Arc::downgrade(&s.find_named_entry(id, "1 - Default").unwrap());
    assert_eq!(weak.strong_count(), 1);
    let bytes = corpus_file(&root, "tunnel.dff");
    let read = RwFile::read(&bytes, &e).unwrap();
    assert!(
        read.diagnostics
            .iter()
            .all(|d| !d.message.contains("not found")),
        "{:?}",
        read.diagnostics
    );
    let file = read.file;
    let clump = file.clump().unwrap();
    let mats: Vec<&Material> = clump
        .geometries()
        .iter()
        .flat_map(|g| g.materials.materials.iter())
        .filter(|m| uvanim::material_uv_anim_exists(m))
        .collect();
    assert_eq!(mats.len(), 1, "one animated material");
    assert_eq!(slot_anim_name(mats[0], 0).as_deref(), Some("1 - Default"));
    assert_eq!(matfx::material_get_effects(mats[0]), Effects::UvTransform);
    assert!(clump.atomics.iter().any(matfx::atomic_query_effects));
    assert_eq!(weak.strong_count(), 2, "dictionary + material");
    assert_eq!(file.to_bytes(&e).unwrap(), bytes, "byte-identical rewrite");
    assert!(s.destroy_dict(id));
    assert_eq!(weak.strong_count(), 1, "the material's reference");
    drop(file);
    assert!(weak.upgrade().is_none(), "freed with the clump");
}

/// The §4.8 materials: tunalpha.dff links "Material #0" and "2 - Default", lavawrld.bsp
/// links "lava", wormhole.dff has no UV animation; all MatFX effect 5 with MatFX enabled on
/// the atomic or sector; everything writes back byte-identically.
#[test]
fn golden_materials_tunalpha_lavawrld_wormhole() {
    let Some(root) = corpus() else { return };
    let e = engine();
    load_uva(&e, &corpus_file(&root, "tunnel.uva"));
    let bytes = corpus_file(&root, "tunalpha.dff");
    let read = RwFile::read(&bytes, &e).unwrap();
    let clump = read.file.clump().unwrap();
    let names: Vec<String> = clump
        .geometries()
        .iter()
        .flat_map(|g| g.materials.materials.iter())
        .filter_map(|m| slot_anim_name(m, 0))
        .collect();
    assert_eq!(names, ["Material #0", "2 - Default"]);
    assert_eq!(read.file.to_bytes(&e).unwrap(), bytes);

    let e = engine();
    load_uva(&e, &corpus_file(&root, "lavawrld.uva"));
    let bytes = corpus_file(&root, "lavawrld.bsp");
    let read = RwFile::read(&bytes, &e).unwrap();
    let world = read.file.world().unwrap();
    let mats: Vec<&Material> = world
        .materials()
        .filter(|m| uvanim::material_uv_anim_exists(m))
        .collect();
    assert_eq!(mats.len(), 1, "one animated material");
    assert_eq!(slot_anim_name(mats[0], 0).as_deref(), Some("lava"));
    assert_eq!(matfx::material_get_effects(mats[0]), Effects::UvTransform);
    assert!(world
        .world_sectors()
        .iter()
        .any(|s| matfx::world_sector_query_effects(s)));
    assert_eq!(read.file.to_bytes(&e).unwrap(), bytes);

    let bytes = corpus_file(&root, "wormhole.dff");
    let read = RwFile::read(&bytes, &e).unwrap();
    let clump = read.file.clump().unwrap();
    assert!(clump
        .geometries()
        .iter()
        .flat_map(|g| g.materials.materials.iter())
        .all(|m| !uvanim::material_uv_anim_exists(m)));
    assert_eq!(read.file.to_bytes(&e).unwrap(), bytes);
}

/// Every corpus file reads with RpMatFX and RpUVAnim attached (no dictionary: missing names
/// get placeholders), every 0x120 and 0x135 chunk is decoded, and every file writes back
/// byte-identically.
#[test]
fn corpus_round_trips_with_typed_matfx_and_uvanim() {
    let Some(root) = corpus() else { return };
    let e = engine();
    let mut typed = 0;
    for p in rw_corpus::files(&root) {
        let bytes = std::fs::read(&p).unwrap();
        let read = RwFile::read(&bytes, &e).unwrap_or_else(|err| panic!("{}: {err}", p.display()));
        for d in &read.diagnostics {
            assert!(
                !(d.message.contains("matfx") || d.message.contains("uv anim:")) || !d.invalid,
                "{}: {d:?}",
                p.display()
            );
        }
        for o in &read.file.objects {
            let mats: Vec<&Material> = match o {
                Object::Clump(c) => c
                    .geometries()
                    .iter()
                    .flat_map(|g| g.materials.materials.iter())
                    .collect(),
                Object::World(w) => w.materials().collect(),
                _ => Vec::new(),
            };
            for m in mats {
                for id in [0x120, 0x135] {
                    if m.extension.entry(id).is_some() {
                        assert!(
                            m.extension.raw(id).is_none(),
                            "{} 0x{id:X} raw",
                            p.display()
                        );
                        typed += 1;
                    }
                }
            }
        }
        assert_eq!(
            read.file.to_bytes(&e).unwrap(),
            bytes,
            "{} round trip",
            p.display()
        );
    }
    assert!(typed >= 8, "typed 0x120/0x135 material chunks: {typed}");
}

// ---------------------------------------------------------------------------------------
// Dictionaries (§4.2, §4.3)

/// AT-03: a dictionary of a 2-keyframe and a 4-keyframe entry is
/// `16 + (12+88+64) + (12+88+128)` bytes with count 2; it reads back the same; initial
/// previous indices are never 0 (each node's last keyframe) and the node count survives.
#[test]
fn at_03_dictionary_write() {
    let e = engine();
    let s = dict_schema(&e).unwrap();
    let a = linear(
        "two",
        &[0],
        vec![vec![
            (0.0, UvMatrix::IDENTITY),
            (1.0, UvMatrix::translation(1.0, 0.0)),
        ]],
    );
    let b = linear(
        "four",
        &[0, 1],
        vec![
            vec![(0.0, UvMatrix::IDENTITY), (2.0, UvMatrix::scale(2.0, 2.0))],
            vec![
                (0.0, UvMatrix::translation(0.0, 0.5)),
                (2.0, UvMatrix::IDENTITY),
            ],
        ],
    );
    let id = s.create_dict();
    s.add_entry(id, &a).unwrap();
    s.add_entry(id, &b).unwrap();
    let bytes = s.dict_to_bytes(id).unwrap();
    let size = u32::from_le_bytes(bytes[4..8].try_into().unwrap()) as usize;
    assert_eq!(u32::from_le_bytes(bytes[0..4].try_into().unwrap()), 0x2B);
    assert_eq!(size, 16 + (12 + 88 + 64) + (12 + 88 + 128));
    assert_eq!(bytes.len(), size + 12);
    assert_eq!(
        u32::from_le_bytes(bytes[24..28].try_into().unwrap()),
        2,
        "count"
    );
    // Previous indices of the first keyframes: entry 1 at 28 + 12 + 88, entry 2 after it.
    let prev = |entry_start: usize, k: usize| {
        let o = entry_start + 12 + 88 + 32 * k + 28;
        i32::from_le_bytes(bytes[o..o + 4].try_into().unwrap())
    };
    let e1 = 28;
    let e2 = e1 + 12 + 88 + 64;
    assert_eq!(prev(e1, 0), 1, "node 0's last keyframe");
    assert_eq!(prev(e1, 1), 0);
    assert_eq!([prev(e2, 0), prev(e2, 1)], [2, 3], "never 0");
    assert_eq!([prev(e2, 2), prev(e2, 3)], [0, 1]);

    let e2e = engine();
    let s2 = dict_schema(&e2e).unwrap();
    let id2 = s2.read_uva(&bytes, &e2e).unwrap();
    let back = s2.entries(id2);
    for (x, y) in back.iter().zip([&a, &b]) {
        assert_eq!(x.name(), y.name());
        assert_eq!(x.num_nodes(), y.num_nodes());
        assert_eq!(x.num_frames(), y.num_frames());
        for k in 0..x.num_frames() {
            assert_eq!(x.key_header(k), y.key_header(k));
            assert_eq!(x.key_matrix(k), y.key_matrix(k));
        }
    }
    assert_eq!(s2.dict_to_bytes(id2).unwrap(), bytes);
}

/// R-DI (§2.2, §8.15): a dictionary Struct older than 3.6.0.0 is an "unsupported version"
/// error, not a crash.
#[test]
fn dict_struct_older_than_3_6_is_rejected() {
    let Some(root) = corpus() else { return };
    let mut bytes = corpus_file(&root, "lavawrld.uva");
    // Struct stamp at 12 + 8: 0x1803FFFF (3.6.0.3) → 0x1402FFFF (3.5.0.2).
    bytes[20..24].copy_from_slice(&0x1402_FFFFu32.to_le_bytes());
    let e = engine();
    let err = dict_schema(&e).unwrap().read_uva(&bytes, &e).unwrap_err();
    assert!(err.to_string().contains("older than"), "{err}");
}

/// §8.16 and §2.2: duplicate names are allowed and lookup is exact and returns the first.
#[test]
fn dict_duplicates_and_exact_lookup() {
    let e = engine();
    let s = dict_schema(&e).unwrap();
    let id = s.create_dict();
    let a = constant("Lava", 0, UvMatrix::translation(1.0, 0.0));
    let b = constant("Lava", 0, UvMatrix::translation(2.0, 0.0));
    s.add_entry(id, &a).unwrap();
    s.add_entry(id, &b).unwrap();
    assert_eq!(s.entries(id).len(), 2);
    assert!(Arc::ptr_eq(&s.find_named_entry(id, "Lava").unwrap(), &a));
    assert!(s.find_named_entry(id, "lava").is_none(), "case-sensitive");
}

/// §4.3 read rules: the node count is the index of the first keyframe linked to keyframe 0,
/// junk initial links are ignored (and kept), a later keyframe linking forward is an error,
/// and so are a missing link to 0, a wrong stream version and a count past the chunk.
#[test]
fn anim_chunk_read_rules_and_hostile_input() {
    let a = linear(
        "n",
        &[0, 0],
        vec![
            vec![(0.0, UvMatrix::IDENTITY), (1.0, UvMatrix::IDENTITY)],
            vec![(0.0, UvMatrix::IDENTITY), (1.0, UvMatrix::IDENTITY)],
        ],
    );
    let good = a.to_bytes();
    let body = 12 + 20 + 4 + 32 + 32;
    let prev_at = |k: usize| body + 32 * k + 28;
    let set = |b: &mut Vec<u8>, at: usize, v: i32| b[at..at + 4].copy_from_slice(&v.to_le_bytes());
    assert_eq!(UvAnim::from_bytes(&good).unwrap().num_nodes(), Some(2));

    let mut junk = good.clone();
    set(&mut junk, prev_at(0), -8_098_874);
    set(&mut junk, prev_at(1), 77);
    let j = UvAnim::from_bytes(&junk).unwrap();
    assert_eq!(j.num_nodes(), Some(2));
    assert_eq!(j.key_header(0).unwrap().1, None);
    assert_eq!(j.key_header(1).unwrap().1, None);
    assert_eq!(j.to_bytes(), junk, "junk written back");

    let mut forward = good.clone();
    set(&mut forward, prev_at(3), 3);
    let err = UvAnim::from_bytes(&forward).unwrap_err();
    assert!(err.to_string().contains("not before it"), "{err}");

    let mut negative = good.clone();
    set(&mut negative, prev_at(3), -5);
    assert!(UvAnim::from_bytes(&negative).is_err());

    let mut no_zero = good.clone();
    set(&mut no_zero, prev_at(2), 1);
    set(&mut no_zero, prev_at(3), 2);
    // Keyframe 2 → 1 and 3 → 2: nothing links to 0.
    let err = UvAnim::from_bytes(&no_zero).unwrap_err();
    assert!(err.to_string().contains("node count"), "{err}");

    let mut version = good.clone();
    set(&mut version, 12 + 20, 1);
    assert!(UvAnim::from_bytes(&version).is_err());

    let mut huge = good.clone();
    set(&mut huge, 12 + 8, 0x7FFF_FFFF);
    assert!(UvAnim::from_bytes(&huge).is_err(), "count past the chunk");

    let mut scheme = good.clone();
    set(&mut scheme, 12 + 4, 0x1C2);
    assert!(UvAnim::from_bytes(&scheme).is_err());

    for cut in [0, 12, 30, body, good.len() - 1] {
        let mut b = good[..cut].to_vec();
        if b.len() >= 8 {
            let s = (b.len() - 12) as u32;
            b[4..8].copy_from_slice(&s.to_le_bytes());
        }
        assert!(UvAnim::from_bytes(&b).is_err(), "cut at {cut}");
    }
}

/// Both schemes register with an RtAnim registry, which then reads UV animations.
#[test]
fn schemes_register_with_rtanim() {
    let mut r = AnimRegistry::new();
    uvanim::register(&mut r).unwrap();
    assert!(uvanim::register(&mut r).is_err(), "type IDs in use");
    let ids: Vec<i32> = r.schemes().map(|s| s.type_id).collect();
    assert_eq!(ids, [0x1C0, 0x1C1]);
    let a = constant("x", 0, UvMatrix::translation(0.25, 0.0));
    let any = r.read_anm(&a.to_bytes()).unwrap();
    let back = UvAnim::from_any(any).unwrap();
    assert_eq!(back.name(), "x");
    assert_eq!(back.to_bytes(), a.to_bytes());
}

// ---------------------------------------------------------------------------------------
// Material extension (§4.4)

/// AT-05: slots {0, 3} named "a" and "b" stream as sub-chunk 0x135 of size 12+4+64, Struct
/// of 68 bytes, mask 0x09, the names NUL-padded to 32; no slots → no 0x135 chunk; read and
/// write round-trip byte-exact.
#[test]
fn at_05_material_extension_bytes() {
    let e = engine();
    let mut m = uv_material();
    uvanim::material_set_uv_anim(&mut m, &constant("a", 0, UvMatrix::IDENTITY), 0).unwrap();
    uvanim::material_set_uv_anim(&mut m, &constant("b", 0, UvMatrix::IDENTITY), 3).unwrap();
    let bytes = write_material(&m, &e);
    let mut want = Vec::new();
    want.extend_from_slice(&0x135u32.to_le_bytes());
    want.extend_from_slice(&80u32.to_le_bytes());
    want.extend_from_slice(&LibraryId::DEFAULT.0.to_le_bytes());
    want.extend_from_slice(&1u32.to_le_bytes());
    want.extend_from_slice(&68u32.to_le_bytes());
    want.extend_from_slice(&LibraryId::DEFAULT.0.to_le_bytes());
    want.extend_from_slice(&9u32.to_le_bytes());
    for n in [b'a', b'b'] {
        let mut name = [0u8; 32];
        name[0] = n;
        want.extend_from_slice(&name);
    }
    let at = find(&bytes, &want).expect("0x135 sub-chunk with the expected bytes");
    assert_eq!(at + want.len(), bytes.len(), "last extension entry");
    let (back, _) = read_material(&bytes, &e);
    assert_eq!(slot_anim_name(&back, 0).as_deref(), Some("a"));
    assert_eq!(slot_anim_name(&back, 3).as_deref(), Some("b"));
    assert_eq!(write_material(&back, &e), bytes);

    let empty = write_material(&uv_material(), &e);
    assert!(find(&empty, &0x135u32.to_le_bytes()).is_none());
    let mut gone = m.clone();
    assert!(data_mut(&mut gone).take_interpolator(0).is_some());
    assert!(data_mut(&mut gone).take_interpolator(3).is_some());
    assert!(!uvanim::material_uv_anim_exists(&gone));
    assert!(find(&write_material(&gone, &e), &0x135u32.to_le_bytes()).is_none());
}

/// AT-06 (R-UV-3): with no current dictionary a material naming "missing" loads with a
/// private placeholder — 1 node, 2 identity keyframes — that leaves the matrix identity;
/// rewriting reproduces the name; a dictionary set later stays empty.
#[test]
fn at_06_placeholder_for_missing_animation() {
    let e = engine();
    let mut m = uv_material();
    uvanim::material_set_uv_anim(
        &mut m,
        &constant("missing", 0, UvMatrix::translation(0.5, 0.5)),
        0,
    )
    .unwrap();
    let bytes = write_material(&m, &e);

    let e2 = engine();
    let (mut back, diags) = read_material(&bytes, &e2);
    assert!(diags.iter().any(|d| d
        .message
        .contains("'missing' not found in current UV anim dictionary")));
    assert_eq!(slot_anim_name(&back, 0).as_deref(), Some("missing"));
    with_slot_anim(&back, 0, |a| {
        assert_eq!(a.num_nodes(), Some(1));
        assert_eq!(a.num_frames(), 2);
        assert_eq!(a.duration(), 1.0);
        assert_eq!(a.type_id(), 0x1C0);
        assert_eq!(a.key_header(0), Some((0.0, None)));
        assert_eq!(a.key_header(1), Some((1.0, Some(0))));
        assert_eq!(a.key_matrix(0), Some(UvMatrix::IDENTITY));
        assert_eq!(a.key_matrix(1), Some(UvMatrix::IDENTITY));
    });
    uvanim::material_uv_anim_add_anim_time(&mut back, 0.3).unwrap();
    uvanim::material_uv_anim_apply_update(&mut back).unwrap();
    assert_eq!(data(&back).channel_matrix(0), Some(UvMatrix::IDENTITY));
    assert_eq!(
        write_material(&back, &e2),
        bytes,
        "the name is written back"
    );
    let s = dict_schema(&e2).unwrap();
    let id = s.create_dict();
    s.set_current_dict(Some(id));
    assert!(s.entries(id).is_empty(), "the placeholder is not added");
}

/// A material extension whose Struct is broken, whose mask names slot 8+, or which has bytes
/// after the names stays raw and writes back byte for byte (fail-soft), never panicking.
#[test]
fn hostile_material_extension_stays_raw() {
    let e = engine();
    let mut m = uv_material();
    uvanim::material_set_uv_anim(&mut m, &constant("a", 0, UvMatrix::IDENTITY), 0).unwrap();
    let good = write_material(&m, &e);
    let at = find(&good, &0x135u32.to_le_bytes()).unwrap();
    let mask_at = at + 24;
    let mut variants = Vec::new();
    let mut past8 = good.clone();
    past8[mask_at..mask_at + 4].copy_from_slice(&0x101u32.to_le_bytes());
    variants.push(past8);
    let mut two = good.clone();
    two[mask_at..mask_at + 4].copy_from_slice(&3u32.to_le_bytes());
    variants.push(two);
    let mut empty_mask = good.clone();
    empty_mask[mask_at..mask_at + 4].copy_from_slice(&0u32.to_le_bytes());
    variants.push(empty_mask);
    let mut not_struct = good.clone();
    not_struct[at + 12] = 2;
    variants.push(not_struct);
    for v in variants {
        let (back, diags) = read_material(&v, &e);
        assert!(back.extension.raw(0x135).is_some(), "kept raw");
        assert!(diags.iter().any(|d| d.invalid), "{diags:?}");
        assert_eq!(write_material(&back, &e), v);
    }
}

// ---------------------------------------------------------------------------------------
// Playback (R-UV-5…16)

/// AT-07 (R-UV-5): lava at t = 1 gives channel 0 = translation (0, 0.4) only after
/// ApplyUpdate; channel 1 is NULL.
#[test]
fn at_07_lava_scroll() {
    let Some(root) = corpus() else { return };
    let e = engine();
    load_uva(&e, &corpus_file(&root, "lavawrld.uva"));
    let mut read = RwFile::read(&corpus_file(&root, "lavawrld.bsp"), &e).unwrap();
    let world = read.file.world_mut().unwrap();
    let m = world
        .materials
        .materials
        .iter_mut()
        .find(|m| uvanim::material_uv_anim_exists(m))
        .unwrap();
    uvanim::material_uv_anim_add_anim_time(m, 1.0).unwrap();
    assert_eq!(
        matfx::material_get_uv_transform_matrices(m),
        Some((None, None)),
        "no change before ApplyUpdate"
    );
    uvanim::material_uv_anim_apply_update(m).unwrap();
    let (base, dual) = matfx::material_get_uv_transform_matrices(m).unwrap();
    assert_matrix(&base.unwrap(), [1.0, 0.0], [0.0, 1.0], [0.0, 0.4], 1e-5);
    assert_eq!(dual, None);
    assert_eq!(data(m).channel_matrix(1), None);
}

fn lava_material(root: &std::path::Path) -> Material {
    let e = engine();
    let id = load_uva(&e, &corpus_file(root, "lavawrld.uva"));
    let lava = dict_schema(&e)
        .unwrap()
        .find_named_entry(id, "lava")
        .unwrap();
    let mut m = uv_material();
    uvanim::material_set_uv_anim(&mut m, &lava, 0).unwrap();
    m
}

/// AT-08: AddAnimTime(5.5) wraps to 0.5 (pos.y 0.2); AddAnimTime(5.0) stays at the end
/// (pos.y 2.0, no wrap at t == duration).
#[test]
fn at_08_loop() {
    let Some(root) = corpus() else { return };
    let mut m = lava_material(&root);
    uvanim::material_uv_anim_add_anim_time(&mut m, 5.5).unwrap();
    uvanim::material_uv_anim_apply_update(&mut m).unwrap();
    assert!(close(data(&m).channel_matrix(0).unwrap().pos[1], 0.2, 1e-5));
    let mut m = lava_material(&root);
    uvanim::material_uv_anim_add_anim_time(&mut m, 5.0).unwrap();
    uvanim::material_uv_anim_apply_update(&mut m).unwrap();
    assert!(close(data(&m).channel_matrix(0).unwrap().pos[1], 2.0, 1e-5));
}

/// AT-09: tunnel's "2 - Default" at t = 1 keeps the centre fixed and maps (0, 0) and (1, 0)
/// to the spec's values (rotation about the texture centre).
#[test]
fn at_09_param_pivot() {
    let Some(root) = corpus() else { return };
    let e = engine();
    let id = load_uva(&e, &corpus_file(&root, "tunnel.uva"));
    let a = dict_schema(&e)
        .unwrap()
        .find_named_entry(id, "2 - Default")
        .unwrap();
    let mut m = uv_material();
    uvanim::material_set_uv_anim(&mut m, &a, 0).unwrap();
    uvanim::material_uv_anim_add_anim_time(&mut m, 1.0).unwrap();
    let [m0, _] = data_mut(&mut m).apply_update();
    let m0 = m0.unwrap();
    let p = |u, v| m0.transform(u, v);
    let (cx, cy) = p(0.5, 0.5);
    assert!(close(cx, 0.5, 1e-4) && close(cy, 0.5, 1e-4), "{cx} {cy}");
    let (x, y) = p(0.0, 0.0);
    assert!(
        close(x, -0.147690, 1e-4) && close(y, -0.129851, 1e-4),
        "{x} {y}"
    );
    let (x, y) = p(1.0, 0.0);
    assert!(
        close(x, 1.129851, 1e-4) && close(y, -0.147690, 1e-4),
        "{x} {y}"
    );
}

fn param_anim(frames: Vec<KeyFrame<ParamKeyData>>, duration: f32) -> Arc<UvAnim> {
    let mut a = UvAnim::create("p", 1, frames.len(), duration, &[0], 1).unwrap();
    match a.keys_mut() {
        UvKeyFrames::Param(p) => p.frames = frames,
        UvKeyFrames::Linear(_) => unreachable!(),
    }
    Arc::new(a)
}

/// AT-10 (R-UV-7): θ from 3.0 to −3.0 goes the short way: at t = 0.5 it is
/// 3 + 0.5·(2π − 6) = 3.141593, not 0.
#[test]
fn at_10_shortest_arc_theta() {
    let k = |t: f32, theta: f32, prev| {
        KeyFrame::new(
            prev,
            t,
            ParamKeyData {
                theta,
                ..ParamKeyData::default()
            },
        )
    };
    let a = param_anim(vec![k(0.0, 3.0, None), k(1.0, -3.0, Some(0))], 1.0);
    let mut m = uv_material();
    uvanim::material_set_uv_anim(&mut m, &a, 0).unwrap();
    uvanim::material_uv_anim_add_anim_time(&mut m, 0.5).unwrap();
    let d = data_mut(&mut m);
    let f = *d.interpolator_mut(0).unwrap().frame(0).unwrap();
    let UvInterpFrame::Param(p) = f else {
        panic!("parametric frame expected")
    };
    let want = 3.0 + 0.5 * (2.0 * PI - 6.0);
    assert!(close(p.theta, want, 1e-5), "{}", p.theta);
    assert!(p.theta.abs() > 3.0, "not 0");
    // The other direction corrects by −2π: −3 → 3 at 0.5 is −π.
    let a = param_anim(vec![k(0.0, -3.0, None), k(1.0, 3.0, Some(0))], 1.0);
    let mut m = uv_material();
    uvanim::material_set_uv_anim(&mut m, &a, 0).unwrap();
    uvanim::material_uv_anim_add_anim_time(&mut m, 0.5).unwrap();
    let f = *data_mut(&mut m)
        .interpolator_mut(0)
        .unwrap()
        .frame(0)
        .unwrap();
    let UvInterpFrame::Param(p) = f else { panic!() };
    assert!(
        close(p.theta, -3.0 - 0.5 * (2.0 * PI - 6.0), 1e-5),
        "{}",
        p.theta
    );
}

/// AT-11 (R-UV-6): identity at 0 to translation (1, 2) at 2, at t = 0.5: pos (0.25, 0.5).
#[test]
fn at_11_linear_interpolation() {
    let a = linear(
        "lin",
        &[0],
        vec![vec![
            (0.0, UvMatrix::IDENTITY),
            (2.0, UvMatrix::translation(1.0, 2.0)),
        ]],
    );
    let mut m = uv_material();
    uvanim::material_set_uv_anim(&mut m, &a, 0).unwrap();
    uvanim::material_uv_anim_add_anim_time(&mut m, 0.5).unwrap();
    uvanim::material_uv_anim_apply_update(&mut m).unwrap();
    let (base, _) = matfx::material_get_uv_transform_matrices(&m).unwrap();
    assert_matrix(&base.unwrap(), [1.0, 0.0], [0.0, 1.0], [0.25, 0.5], 1e-6);
}

/// AT-12 (R-UV-13, R-UV-14): slot 0 translates by (0.1, 0), slot 1 scales by 2, both on
/// channel 0: (1, 1) → (2.1, 2.0) — the later slot acts on the UVs first.
#[test]
fn at_12_slot_composition_order() {
    let mut m = uv_material();
    uvanim::material_set_uv_anim(
        &mut m,
        &constant("t", 0, UvMatrix::translation(0.1, 0.0)),
        0,
    )
    .unwrap();
    uvanim::material_set_uv_anim(&mut m, &constant("s", 0, UvMatrix::scale(2.0, 2.0)), 1).unwrap();
    uvanim::material_uv_anim_apply_update(&mut m).unwrap();
    let (base, _) = matfx::material_get_uv_transform_matrices(&m).unwrap();
    let (u, v) = base.unwrap().transform(1.0, 1.0);
    assert!(close(u, 2.1, 1e-6) && close(v, 2.0, 1e-6), "({u}, {v})");
}

/// AT-13 (R-UV-15, R-UV-16): a two-node {0, 1} animation feeds m0 and m1 from nodes 0 and 1;
/// a {5} animation creates no matrix (MatFX gets NULL, NULL) though the slot exists; a {1}
/// animation on a bare material creates only the channel-1 matrix.
#[test]
fn at_13_channel_mapping() {
    let t0 = UvMatrix::translation(0.25, 0.0);
    let t1 = UvMatrix::scale(3.0, 0.5);
    let two = linear(
        "two",
        &[0, 1],
        vec![vec![(0.0, t0), (1.0, t0)], vec![(0.0, t1), (1.0, t1)]],
    );
    let mut m = Material::new(LibraryId::DEFAULT);
    matfx::material_set_effects(&mut m, Effects::DualUvTransform);
    uvanim::material_set_uv_anim(&mut m, &two, 0).unwrap();
    uvanim::material_uv_anim_apply_update(&mut m).unwrap();
    assert_eq!(
        matfx::material_get_uv_transform_matrices(&m),
        Some((Some(t0), Some(t1)))
    );

    let mut m = uv_material();
    uvanim::material_set_uv_anim(&mut m, &constant("five", 5, t0), 0).unwrap();
    assert_eq!(data(&m).channel_matrix(0), None);
    assert_eq!(data(&m).channel_matrix(1), None);
    uvanim::material_uv_anim_apply_update(&mut m).unwrap();
    assert_eq!(
        matfx::material_get_uv_transform_matrices(&m),
        Some((None, None))
    );
    assert!(uvanim::material_uv_anim_exists(&m));

    let mut m = uv_material();
    uvanim::material_set_uv_anim(&mut m, &constant("one", 1, t1), 0).unwrap();
    assert_eq!(data(&m).channel_matrix(0), None);
    assert_eq!(data(&m).channel_matrix(1), Some(UvMatrix::IDENTITY));
    // Consistency follows removal too.
    assert!(data_mut(&mut m).take_interpolator(0).is_some());
    assert_eq!(data(&m).channel_matrix(1), None);
}

/// Channel map entries past the 8 channels (or any ≥ 2) are ignored by ApplyUpdate, like
/// channels 2..7; a node mapped past channel 1 before a channel-0 node does not shift the
/// frame used (spec §8.3: nodes are indexed one by one).
#[test]
fn channel_map_past_8_is_ignored_per_node() {
    let t0 = UvMatrix::translation(0.5, 0.0);
    let t1 = UvMatrix::translation(0.0, 0.75);
    let a = linear(
        "wild",
        &[0xDDDD_DDDD, 0],
        vec![vec![(0.0, t0), (1.0, t0)], vec![(0.0, t1), (1.0, t1)]],
    );
    let mut m = uv_material();
    uvanim::material_set_uv_anim(&mut m, &a, 0).unwrap();
    uvanim::material_uv_anim_apply_update(&mut m).unwrap();
    let (base, dual) = matfx::material_get_uv_transform_matrices(&m).unwrap();
    assert_eq!(base, Some(t1), "node 1's frame, not node 0's");
    assert_eq!(dual, None);
}

/// AT-14 (R-UV-17): create 1; RtDictAddEntry 2; RpUVAnimDestroy 1; SetUVAnim 2;
/// RtDictDestroy 1 (alive); destroying the material frees it.
#[test]
fn at_14_reference_counting() {
    let e = engine();
    let s = dict_schema(&e).unwrap();
    let anim = constant("counted", 0, UvMatrix::IDENTITY);
    let weak = Arc::downgrade(&anim);
    assert_eq!(uvanim::ref_count(&anim), 1);
    let id = s.create_dict();
    s.add_entry(id, &anim).unwrap();
    assert_eq!(uvanim::ref_count(&anim), 2);
    drop(anim); // RpUVAnimDestroy
    assert_eq!(weak.strong_count(), 1);
    let mut a = uv_material();
    {
        let h = s.find_named_entry(id, "counted").unwrap();
        uvanim::material_set_uv_anim(&mut a, &h, 0).unwrap();
    }
    assert_eq!(weak.strong_count(), 2);
    let mut b = a.clone();
    assert_eq!(weak.strong_count(), 3, "a cloned material adds a reference");
    drop(b.clone());
    assert_eq!(weak.strong_count(), 3);
    uvanim::material_uv_anim_add_anim_time(&mut b, 0.25).unwrap();
    drop(b);
    assert!(s.destroy_dict(id));
    assert_eq!(weak.strong_count(), 1, "still alive");
    drop(a);
    assert!(weak.upgrade().is_none(), "freed with the material");
}

/// AT-15: SetUVAnim on a used slot fails and changes nothing; slot 8 fails; an unknown
/// keyframe type, a node count of 0 or 9 in Create give None.
#[test]
fn at_15_slot_errors() {
    let a = constant("a", 0, UvMatrix::translation(0.5, 0.0));
    let b = constant("b", 1, UvMatrix::IDENTITY);
    let mut m = uv_material();
    uvanim::material_set_uv_anim(&mut m, &a, 0).unwrap();
    uvanim::material_uv_anim_add_anim_time(&mut m, 0.5).unwrap();
    assert!(uvanim::material_set_uv_anim(&mut m, &b, 0).is_err());
    assert_eq!(slot_anim_name(&m, 0).as_deref(), Some("a"));
    assert_eq!(uvanim::ref_count(&b), 1);
    assert_eq!(data(&m).channel_matrix(1), None, "matrices unchanged");
    assert_eq!(
        data_mut(&mut m).interpolator_mut(0).unwrap().current_time(),
        0.5
    );
    assert!(uvanim::material_set_uv_anim(&mut m, &b, 8).is_err());
    assert_eq!(uvanim::ref_count(&b), 1);
    assert!(UvAnim::create("x", 1, 2, 1.0, &[0], 2).is_none());
    assert!(UvAnim::create("x", 0, 2, 1.0, &[0], 0).is_none());
    assert!(UvAnim::create("x", 9, 18, 1.0, &[0; 9], 0).is_none());
    assert!(
        UvAnim::create("x", 2, 4, 1.0, &[0], 0).is_none(),
        "map too short"
    );
    assert!(UvAnim::create("x", 1, 2, 1.0, &[0], 0).is_some());
}

/// R-UV-1: RpUVAnim attaches after RpMatFX, once, before the engine starts.
#[test]
fn r_uv_1_attach_order() {
    let mut e = Engine::init();
    assert!(uvanim::attach(&mut e).is_err(), "MatFX first");
    matfx::attach(&mut e).unwrap();
    uvanim::attach(&mut e).unwrap();
    assert!(uvanim::attach(&mut e).is_err(), "already attached");
    assert!(dict_schema(&e).is_some());
    let mut started = Engine::init();
    matfx::attach(&mut started).unwrap();
    started.start().unwrap();
    assert!(uvanim::attach(&mut started).is_err(), "after RwEngineStart");
}

/// R-UV-2, R-UV-3: the dictionary current when a material is read decides the link; a
/// dictionary set current afterwards does not relink.
#[test]
fn r_uv_2_dictionary_before_materials() {
    let e = engine();
    let mut m = uv_material();
    uvanim::material_set_uv_anim(&mut m, &constant("late", 0, UvMatrix::IDENTITY), 0).unwrap();
    let bytes = write_material(&m, &e);
    let s = dict_schema(&e).unwrap();
    let (before, _) = read_material(&bytes, &e);
    let id = s.create_dict();
    let real = constant("late", 0, UvMatrix::translation(0.5, 0.5));
    s.add_entry(id, &real).unwrap();
    s.set_current_dict(Some(id));
    let (after, _) = read_material(&bytes, &e);
    let ptr = |m: &Material| {
        let a = data(m).slot(0).unwrap().anim().unwrap();
        std::ptr::eq(
            a.as_any().downcast_ref::<UvAnim>().unwrap() as *const UvAnim,
            Arc::as_ptr(&real),
        )
    };
    assert!(!ptr(&before), "read before the dictionary: placeholder");
    assert!(ptr(&after), "read after: linked");
    assert_eq!(
        uvanim::ref_count(&real),
        3,
        "ours, the dictionary's, the material's"
    );
}

/// R-UV-4, R-UV-5: slots play independently; AddAnimTime does not touch the matrices;
/// SubAnimTime and SetCurrentTime move every slot.
#[test]
fn r_uv_4_5_independent_slots_and_time() {
    let a = linear(
        "a",
        &[0],
        vec![vec![
            (0.0, UvMatrix::IDENTITY),
            (1.0, UvMatrix::translation(1.0, 0.0)),
        ]],
    );
    let b = linear(
        "b",
        &[1],
        vec![vec![
            (0.0, UvMatrix::IDENTITY),
            (4.0, UvMatrix::translation(0.0, 4.0)),
        ]],
    );
    let mut m = Material::new(LibraryId::DEFAULT);
    matfx::material_set_effects(&mut m, Effects::DualUvTransform);
    uvanim::material_set_uv_anim(&mut m, &a, 0).unwrap();
    uvanim::material_set_uv_anim(&mut m, &b, 7).unwrap();
    uvanim::material_uv_anim_add_anim_time(&mut m, 1.5).unwrap();
    assert_eq!(data(&m).channel_matrix(0), Some(UvMatrix::IDENTITY));
    uvanim::material_uv_anim_apply_update(&mut m).unwrap();
    let (m0, m1) = matfx::material_get_uv_transform_matrices(&m).unwrap();
    assert!(close(m0.unwrap().pos[0], 0.5, 1e-6), "a wrapped to 0.5");
    assert!(close(m1.unwrap().pos[1], 1.5, 1e-6), "b at 1.5");
    uvanim::material_uv_anim_sub_anim_time(&mut m, 1.0).unwrap();
    uvanim::material_uv_anim_apply_update(&mut m).unwrap();
    let (m0, m1) = matfx::material_get_uv_transform_matrices(&m).unwrap();
    assert!(
        close(m0.unwrap().pos[0], 0.5, 1e-5),
        "a: 0.5 − 1 wraps to 0.5"
    );
    assert!(close(m1.unwrap().pos[1], 0.5, 1e-5));
    uvanim::material_uv_anim_set_current_time(&mut m, 0.25).unwrap();
    uvanim::material_uv_anim_apply_update(&mut m).unwrap();
    let (m0, m1) = matfx::material_get_uv_transform_matrices(&m).unwrap();
    assert!(close(m0.unwrap().pos[0], 0.25, 1e-6));
    assert!(close(m1.unwrap().pos[1], 0.25, 1e-6));
}

/// Bad times: NaN, infinite or negative steps are errors and move no slot.
#[test]
fn nan_and_negative_times_are_errors() {
    let mut m = uv_material();
    let a = constant("a", 0, UvMatrix::IDENTITY);
    uvanim::material_set_uv_anim(&mut m, &a, 0).unwrap();
    uvanim::material_set_uv_anim(&mut m, &a, 1).unwrap();
    uvanim::material_uv_anim_add_anim_time(&mut m, 0.25).unwrap();
    for bad in [f32::NAN, f32::INFINITY, -1.0] {
        assert!(uvanim::material_uv_anim_add_anim_time(&mut m, bad).is_err());
        assert!(uvanim::material_uv_anim_sub_anim_time(&mut m, bad).is_err());
    }
    assert!(uvanim::material_uv_anim_set_current_time(&mut m, f32::NAN).is_err());
    for s in [0, 1] {
        assert_eq!(
            data_mut(&mut m).interpolator_mut(s).unwrap().current_time(),
            0.25
        );
    }
    // Huge steps terminate.
    uvanim::material_uv_anim_add_anim_time(&mut m, 1.0e30).unwrap();
    let t = data_mut(&mut m).interpolator_mut(0).unwrap().current_time();
    assert!((0.0..=1.0).contains(&t), "{t}");
}

/// Zero durations and zero-length keyframe pairs: an animation of duration 0 cannot be set
/// on a slot (error); a pair of keyframes at the same time takes the later one (alpha 1).
#[test]
fn zero_durations() {
    let mut z = UvAnim::create("z", 1, 2, 0.0, &[0], 0).unwrap();
    z.key_frame_init(0, None, 0.0, &UvMatrix::IDENTITY).unwrap();
    z.key_frame_init(1, Some(0), 0.0, &UvMatrix::translation(1.0, 0.0))
        .unwrap();
    let z = Arc::new(z);
    let mut m = uv_material();
    assert!(uvanim::material_set_uv_anim(&mut m, &z, 0).is_err());
    assert!(!uvanim::material_uv_anim_exists(&m));
    assert_eq!(uvanim::ref_count(&z), 1);

    let k1 = KeyFrame::new(None, 0.5, LinearKeyData::default());
    let k2 = KeyFrame::new(
        Some(0),
        0.5,
        LinearKeyData {
            uv: UvMatrix::translation(3.0, 0.0).to_array(),
        },
    );
    let f = UvLinearScheme.interpolate(&k1, &k2, 0.5, &Default::default());
    assert_eq!(f.to_matrix(), UvMatrix::translation(3.0, 0.0));
}

/// R-UV-8: blending interpolated frames is the interpolation formula with alpha.
#[test]
fn r_uv_8_blend() {
    let a = UvInterpFrame::Linear(LinearKeyData {
        uv: [1.0, 0.0, 0.0, 1.0, 0.0, 0.0],
    });
    let b = UvInterpFrame::Linear(LinearKeyData {
        uv: [3.0, 2.0, 4.0, 5.0, 8.0, -4.0],
    });
    let o = UvLinearScheme.blend(&a, &b, 0.25);
    assert_eq!(
        o,
        UvInterpFrame::Linear(LinearKeyData {
            uv: [1.5, 0.5, 1.0, 2.0, 2.0, -1.0]
        })
    );
    let p = |theta: f32, x: f32| {
        UvInterpFrame::Param(ParamKeyData {
            theta,
            x,
            ..ParamKeyData::default()
        })
    };
    let o = UvParamScheme.blend(&p(-3.0, 0.0), &p(3.0, 1.0), 0.5);
    let UvInterpFrame::Param(o) = o else { panic!() };
    assert!(close(o.theta, -PI, 1e-5) && close(o.x, 0.5, 1e-6));
}

/// R-UV-9: linear Add multiplies the 2×2 parts and adds the translations; MulRecip is its
/// inverse (so Add(start, MulRecip(k)) = k).
#[test]
fn r_uv_9_delta_support() {
    let a = LinearKeyData {
        uv: [1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
    };
    let b = LinearKeyData {
        uv: [2.0, 0.0, 1.0, 3.0, 0.5, -1.0],
    };
    // o0 = 1·2 + 2·1, o1 = 1·0 + 2·3, o2 = 3·2 + 4·1, o3 = 3·0 + 4·3.
    assert_eq!(
        uvanim::scheme::linear_add(&a, &b).uv,
        [4.0, 6.0, 10.0, 12.0, 5.5, 5.0]
    );
    let k = LinearKeyData {
        uv: [4.0, 6.0, 10.0, 12.0, 5.5, 5.0],
    };
    let mut d = k;
    uvanim::scheme::linear_mul_recip(&mut d, &a);
    let back = uvanim::scheme::linear_add(&a, &d);
    for (x, y) in back.uv.iter().zip(k.uv) {
        assert!(close(*x, y, 1e-5), "{back:?}");
    }
    for (x, y) in d.uv.iter().zip(b.uv) {
        assert!(close(*x, y, 1e-5), "{d:?}");
    }
}

/// R-UV-10: a matrix becomes a linear keyframe as (right.x, right.y, up.x, up.y, pos.x,
/// pos.y).
#[test]
fn r_uv_10_matrix_to_linear_keyframe() {
    let mut a = UvAnim::create("l", 1, 2, 1.0, &[0], 0).unwrap();
    let m = UvMatrix {
        right: [1.0, 2.0],
        up: [3.0, 4.0],
        pos: [5.0, 6.0],
    };
    a.key_frame_init(0, None, 0.0, &m).unwrap();
    let UvKeyFrames::Linear(l) = a.keys() else {
        panic!()
    };
    assert_eq!(l.frames[0].data.uv, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
    assert!(a.key_frame_init(2, None, 0.0, &m).is_err(), "out of range");
    assert!(a.key_frame_init(1, Some(5), 0.0, &m).is_err());
}

/// R-UV-11: θ = atan2(−up.x, right.x); a parametric-form matrix with uniform scale comes back
/// exactly; a non-uniform rotated one only approximately.
#[test]
fn r_uv_11_matrix_to_param_keyframe() {
    let want = ParamKeyData {
        theta: 0.5,
        s0: 2.0,
        s1: 2.0,
        skew: 0.0,
        x: 0.25,
        y: -0.5,
    };
    let got = ParamKeyData::from_matrix(&want.to_matrix());
    for (g, w) in got.to_array().iter().zip(want.to_array()) {
        assert!(close(*g, w, 1e-5), "{got:?}");
    }
    let m = UvMatrix::rotation(1.0);
    assert!(close(ParamKeyData::from_matrix(&m).theta, 1.0, 1e-6));
    let lossy = ParamKeyData {
        theta: 0.5,
        s0: 1.0,
        s1: 3.0,
        ..ParamKeyData::default()
    };
    let back = ParamKeyData::from_matrix(&lossy.to_matrix());
    assert!(
        !close(back.theta, 0.5, 1e-3),
        "non-uniform scale does not survive"
    );
}

/// R-UV-12: θ = π/2, unit scales, no skew or translation gives right (0, 1), up (−1, 0),
/// pos (1, 0) — a quarter turn about (0.5, 0.5); a translation keyframe is a translation.
#[test]
fn r_uv_12_keyframe_to_matrix() {
    let q = ParamKeyData {
        theta: PI / 2.0,
        ..ParamKeyData::default()
    };
    assert_matrix(&q.to_matrix(), [0.0, 1.0], [-1.0, 0.0], [1.0, 0.0], 1e-6);
    let t = ParamKeyData {
        x: 0.3,
        y: 0.7,
        ..ParamKeyData::default()
    };
    assert_matrix(&t.to_matrix(), [1.0, 0.0], [0.0, 1.0], [0.3, 0.7], 1e-6);
    let s = ParamKeyData {
        s0: 2.0,
        s1: 3.0,
        skew: 0.5,
        ..ParamKeyData::default()
    };
    assert_matrix(&s.to_matrix(), [2.0, 0.5], [0.0, 3.0], [0.0, 0.0], 1e-6);
    let lin = LinearKeyData {
        uv: [1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
    };
    assert_matrix(
        &UvInterpFrame::Linear(lin).to_matrix(),
        [1.0, 2.0],
        [3.0, 4.0],
        [5.0, 6.0],
        0.0,
    );
}

/// R-UV-18: the material owns its interpolators; SetInterpolator replaces one (dropping the
/// old one and its reference), is bounds-checked, and refuses an interpolator without a UV
/// animation.
#[test]
fn r_uv_18_interpolator_ownership() {
    let a = constant("a", 0, UvMatrix::translation(1.0, 0.0));
    let b = constant("b", 1, UvMatrix::translation(0.0, 1.0));
    let mut m = uv_material();
    uvanim::material_set_uv_anim(&mut m, &a, 2).unwrap();
    assert_eq!(uvanim::ref_count(&a), 2);
    let mut i = Interpolator::new(1, uvanim::INTERP_FRAME_SIZE);
    let pb: Arc<dyn PlayableAnimation<UvInterpFrame>> = b.clone();
    i.set_current_anim(pb).unwrap();
    data_mut(&mut m).set_interpolator(2, i).unwrap();
    assert_eq!(uvanim::ref_count(&a), 1, "old interpolator dropped");
    assert_eq!(uvanim::ref_count(&b), 2);
    assert_eq!(data(&m).channel_matrix(0), None);
    assert_eq!(data(&m).channel_matrix(1), Some(UvMatrix::IDENTITY));
    assert!(data_mut(&mut m)
        .set_interpolator(8, Interpolator::new(1, 32))
        .is_err());
    assert!(data_mut(&mut m)
        .set_interpolator(0, Interpolator::new(1, 32))
        .is_err());
    let taken = data_mut(&mut m).take_interpolator(2).unwrap();
    assert_eq!(
        uvanim::ref_count(&b),
        2,
        "the taken interpolator still holds it"
    );
    drop(taken);
    assert_eq!(uvanim::ref_count(&b), 1);
}

/// R-UV-19: ApplyUpdate needs a UVTRANSFORM or DUALUVTRANSFORM effect to hand its matrices
/// to; without one it is an error (the channel matrices are still computed).
#[test]
fn r_uv_19_effect_needed() {
    let a = constant("a", 0, UvMatrix::translation(0.5, 0.0));
    let mut m = Material::new(LibraryId::DEFAULT);
    uvanim::material_set_uv_anim(&mut m, &a, 0).unwrap();
    assert!(uvanim::material_uv_anim_apply_update(&mut m).is_err());
    assert_eq!(
        data(&m).channel_matrix(0),
        Some(UvMatrix::translation(0.5, 0.0))
    );
    matfx::material_set_effects(&mut m, Effects::Dual);
    assert!(uvanim::material_uv_anim_apply_update(&mut m).is_err());
    matfx::material_set_effects(&mut m, Effects::UvTransform);
    uvanim::material_uv_anim_apply_update(&mut m).unwrap();
}

/// R-UV-20: interpolator times and the matrices are not saved: a played and updated
/// tunnel.dff writes back byte-identically, its MatFX chunk still `05 | 05 | 00`.
#[test]
fn r_uv_20_what_is_saved() {
    let Some(root) = corpus() else { return };
    let e = engine();
    load_uva(&e, &corpus_file(&root, "tunnel.uva"));
    let bytes = corpus_file(&root, "tunnel.dff");
    let mut file = RwFile::read(&bytes, &e).unwrap().file;
    for g in file.clump_mut().unwrap().geometries_mut() {
        for m in &mut g.materials.materials {
            if !uvanim::material_uv_anim_exists(m) {
                continue;
            }
            uvanim::material_uv_anim_add_anim_time(m, 1.25).unwrap();
            uvanim::material_uv_anim_apply_update(m).unwrap();
            let (base, _) = matfx::material_get_uv_transform_matrices(m).unwrap();
            assert!(close(base.unwrap().pos[0], 0.375, 1e-5), "x = 0.3·t");
        }
    }
    let out = file.to_bytes(&e).unwrap();
    assert_eq!(out, bytes);
    let matfx_chunk = [
        0x20, 1, 0, 0, 12, 0, 0, 0, 0xFF, 0xFF, 2, 0x1C, 5, 0, 0, 0, 5, 0, 0, 0, 0, 0, 0, 0,
    ];
    assert!(find(&out, &matfx_chunk).is_some());
}

/// Material clones copy the playback state (spec §8.8): same animation, same time, and the
/// matrices follow.
#[test]
fn material_clone_keeps_state() {
    let a = linear(
        "a",
        &[0],
        vec![vec![
            (0.0, UvMatrix::IDENTITY),
            (2.0, UvMatrix::translation(2.0, 0.0)),
        ]],
    );
    let mut m = uv_material();
    uvanim::material_set_uv_anim(&mut m, &a, 0).unwrap();
    uvanim::material_uv_anim_add_anim_time(&mut m, 0.5).unwrap();
    let mut c = m.clone();
    uvanim::material_uv_anim_apply_update(&mut c).unwrap();
    assert!(close(data(&c).channel_matrix(0).unwrap().pos[0], 0.5, 1e-6));
    uvanim::material_uv_anim_add_anim_time(&mut c, 1.0).unwrap();
    assert_eq!(
        data_mut(&mut m).interpolator_mut(0).unwrap().current_time(),
        0.5,
        "independent"
    );
}

/// Names longer than 31 bytes are cut to 31 (byte 31 is the NUL).
#[test]
fn names_are_cut_to_31_bytes() {
    let long = "abcdefghijklmnopqrstuvwxyz0123456789";
    let a = UvAnim::create(long, 1, 2, 1.0, &[0], 0).unwrap();
    assert_eq!(a.name(), &long[..31]);
    assert_eq!(a.custom().name[31], 0);
}

/// Hostile input over whole files: every byte of lavawrld.uva set to 0xFF in turn, and every
/// truncation, reads or fails without a panic; what reads plays and writes back. The same for
/// every byte of tunnel.dff's UV-animated material extension.
#[test]
fn hostile_bytes_never_panic() {
    let Some(root) = corpus() else { return };
    let e = engine();
    let s = dict_schema(&e).unwrap();
    let uva = corpus_file(&root, "lavawrld.uva");
    let mut variants: Vec<Vec<u8>> = (0..uva.len())
        .map(|i| {
            let mut b = uva.clone();
            b[i] = 0xFF;
            b
        })
        .collect();
    variants.extend((0..uva.len()).map(|n| uva[..n].to_vec()));
    for v in variants {
        if let Ok(id) = s.read_uva(&v, &e) {
            for a in s.entries(id) {
                let mut m = UvAnimMaterial::default();
                if m.set_uv_anim(&a, 0).is_ok() {
                    let _ = m.add_anim_time(1.0);
                    let _ = m.apply_update();
                }
            }
            let out = s.dict_to_bytes(id).unwrap();
            assert!(
                s.read_uva(&out, &e).is_ok(),
                "written dictionary reads back"
            );
            s.destroy_dict(id);
        }
    }
    load_uva(&e, &uva);
    let dff = corpus_file(&root, "tunnel.dff");
    let at = find(&dff, &0x135u32.to_le_bytes()).unwrap();
    for i in at..at + 60 {
        let mut b = dff.clone();
        b[i] ^= 0xA5;
        if let Ok(r) = RwFile::read(&b, &e) {
            let _ = r.file.to_bytes(&e);
        }
    }
}

/// The uvanim example's "auto-gen animation" scene (§5.1) on wormhole.dff: an empty
/// dictionary, an "auto" parametric animation of translations (−f/3, −2f/3) at t = 2f,
/// f = 0..3, added to it (the builder's reference released), then UVTRANSFORM + slot 0 on
/// every material and MatFX enabled on every atomic. It plays (t = 3: (−0.5, −1)), and the
/// clump written with it reads back linked to the dictionary's "auto".
#[test]
fn example_auto_scene_on_wormhole() {
    let Some(root) = corpus() else { return };
    let e = engine();
    let s = dict_schema(&e).unwrap();
    let id = s.create_dict();
    let track = (0..4)
        .map(|f| {
            let f = f as f32;
            (2.0 * f, UvMatrix::translation(-f / 3.0, -2.0 * f / 3.0))
        })
        .collect();
    let auto =
        Arc::new(UvAnim::from_tracks("auto", &[0], KeyFrameType::Param, vec![track]).unwrap());
    s.add_entry(id, &auto).unwrap();
    let weak = Arc::downgrade(&auto);
    drop(auto);
    s.set_current_dict(Some(id));
    let bytes = corpus_file(&root, "wormhole.dff");
    let mut file = RwFile::read(&bytes, &e).unwrap().file;
    let clump = file.clump_mut().unwrap();
    let anim = weak.upgrade().unwrap();
    let mut n = 0;
    for g in clump.geometries_mut() {
        for m in &mut g.materials.materials {
            matfx::material_set_effects(m, Effects::UvTransform);
            uvanim::material_set_uv_anim(m, &anim, 0).unwrap();
            uvanim::material_uv_anim_add_anim_time(m, 3.0).unwrap();
            uvanim::material_uv_anim_apply_update(m).unwrap();
            let (base, _) = matfx::material_get_uv_transform_matrices(m).unwrap();
            assert_matrix(&base.unwrap(), [1.0, 0.0], [0.0, 1.0], [-0.5, -1.0], 1e-5);
            n += 1;
        }
    }
    assert!(n > 0);
    for a in &mut clump.atomics {
        matfx::atomic_enable_effects(a);
    }
    drop(anim);
    assert_eq!(
        weak.strong_count(),
        1 + n,
        "the dictionary and every material"
    );
    let out = file.to_bytes(&e).unwrap();
    let back = RwFile::read(&out, &e).unwrap();
    let clump = back.file.clump().unwrap();
    assert!(clump.atomics.iter().all(matfx::atomic_query_effects));
    for g in clump.geometries() {
        for m in &g.materials.materials {
            assert_eq!(slot_anim_name(m, 0).as_deref(), Some("auto"));
        }
    }
    assert_eq!(weak.strong_count(), 1 + 2 * n);
    assert_eq!(back.file.to_bytes(&e).unwrap(), out);
}

/// A `.uva` read by the core (`RwFile::read`, entries raw) can be adopted by the UV schema: the
/// same animations, and the same bytes written back.
#[test]
fn adopt_core_dictionary() {
    let Some(root) = corpus() else { return };
    let e = engine();
    let bytes = corpus_file(&root, "tunnel.uva");
    let read = RwFile::read(&bytes, &e).unwrap();
    let Object::UvAnimDict(core) = &read.file.objects[0] else {
        panic!("a UV animation dictionary")
    };
    let s = dict_schema(&e).unwrap();
    let id = s.adopt_core_dict(core).unwrap();
    let names: Vec<String> = s.entries(id).iter().map(|a| a.name()).collect();
    assert_eq!(names, ["1 - Default", "2 - Default", "Material #0"]);
    assert_eq!(s.dict_to_bytes(id).unwrap(), bytes);
}
