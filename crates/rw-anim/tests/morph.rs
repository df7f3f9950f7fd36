//! Acceptance tests of RpMorph (seed chapter 20; spec §7 AT-16 … AT-21 and the rules
//! R-MO-1 … R-MO-16), the 0x105 stream on the corpus, and hostile input.
//!
//! Expected values come from the spec (§4.8 golden data, §5.2 example durations, §7) and
//! are worked out by hand in the comments.

use std::path::Path;
use std::sync::{Arc, Mutex};

use rw_anim::morph::{
    self, atomic_add_time, atomic_get_current_interpolator, atomic_morph,
    atomic_set_current_interpolator, atomic_set_time, clump_add_time, clump_atomic_add_time,
    clump_atomic_get_current_interpolator, clump_atomic_get_interpolator,
    clump_atomic_set_current_interpolator, clump_atomic_set_time, default_callback,
    geometry_create_interpolators, geometry_get_callback, geometry_get_interpolator,
    geometry_get_num_interpolators, geometry_morph, geometry_set_callback,
    geometry_set_interpolator, geometry_set_next_interpolator, interpolated_vertices,
    morph_vertices, MorphCallback, MorphGeometry, MorphGeometryCodec, MorphInterpolator,
    MAX_CALLBACKS_PER_ADD_TIME, MORPH_PLUGIN_ID,
};
use rw_core::atomic::{interpolator_flags, Atomic, Interpolator};
use rw_core::clump::Clump;
use rw_core::geometry::{flags as gflags, Geometry, MorphTarget};
use rw_core::plugin::{ExtData, StreamCodec};
use rw_core::stream::{LibraryId, ReadCtx, Reader, Writer};
use rw_core::types::{Sphere, V3d};
use rw_core::{Engine, RwFile};

const HAND: &str = "rwsdk37/examples/morph/models/hand.dff";
const WORLD: &str = "rwsdk37/examples/morph/models/world.dff";
const TOL: f32 = 1e-5;

// ---------------------------------------------------------------------------------------
// Helpers

fn engine() -> Engine {
    let mut e = Engine::init();
    morph::attach(&mut e).unwrap();
    e.open().unwrap();
    e.start().unwrap();
    e
}

fn read_clump(root: &Path, rel: &str, e: &Engine) -> (Vec<u8>, RwFile) {
    let bytes = rw_corpus::read(root, rel);
    let read = RwFile::read(&bytes, e).unwrap();
    let bad: Vec<_> = read.diagnostics.iter().filter(|d| d.invalid).collect();
    assert!(bad.is_empty(), "{rel}: {bad:?}");
    (bytes, read.file)
}

fn near(a: f32, b: f32) -> bool {
    (a - b).abs() <= TOL
}

fn near3(a: V3d, b: V3d) -> bool {
    (a - b).abs().max_element() <= TOL
}

/// A geometry of `targets` morph targets with one vertex each (vertex `i` of target `k` at
/// `(k, 2k, 3k)`), normals and unit spheres.
fn synthetic(targets: usize) -> Geometry {
    let mut g = Geometry::new(1, 0, gflags::POSITIONS | gflags::NORMALS).unwrap();
    g.morph_targets = (0..targets)
        .map(|k| {
            let k = k as f32;
            MorphTarget {
                bounding_sphere: Sphere {
                    center: V3d::ZERO,
                    radius: 1.0,
                },
                has_vertices: 1,
                has_normals: 1,
                vertices: vec![V3d::new(k, 2.0 * k, 3.0 * k)],
                normals: vec![V3d::Z],
            }
        })
        .collect();
    g
}

fn atomic() -> Atomic {
    Atomic::new(0, 0, LibraryId::DEFAULT)
}

/// The example's interpolators on a geometry of `n` targets (§5.2): for i = 1..n−1,
/// `2(i−1)`: 0 → i over i/2 s, and `2(i−1)+1`: i → 0 over (i+1)/2 s.
fn example_interpolators(g: &mut Geometry) {
    let n = g.morph_targets.len();
    geometry_create_interpolators(g, (n - 1) * 2).unwrap();
    for i in 1..n {
        let k = 2 * (i - 1);
        geometry_set_interpolator(g, k, 0, i as u16, i as f32 / 2.0).unwrap();
        geometry_set_interpolator(g, k + 1, i as u16, 0, (i + 1) as f32 / 2.0).unwrap();
    }
}

fn stream(m: &MorphGeometry) -> Vec<u8> {
    let g = synthetic(2);
    let mut w = Writer::new();
    assert!(MorphGeometryCodec.write(m, &g, &mut w).unwrap());
    w.into_bytes()
}

fn decode(bytes: &[u8], g: &Geometry) -> rw_core::error::Result<MorphGeometry> {
    let e = engine();
    let mut ctx = ReadCtx::new(&e);
    let mut r = Reader::new(bytes, 0);
    let d = MorphGeometryCodec.read(&mut r, g, &mut ctx)?;
    assert!(r.is_empty(), "codec left {} bytes", r.remaining());
    Ok(d.as_any().downcast_ref::<MorphGeometry>().unwrap().clone())
}

/// One streamed interpolator: flags, start, end, time, next.
type Streamed = (i32, i32, i32, f32, i32);

fn interp_bytes(v: &[Streamed]) -> Vec<u8> {
    let mut b = (v.len() as i32).to_le_bytes().to_vec();
    for &(f, s, e, t, n) in v {
        for x in [f, s, e] {
            b.extend_from_slice(&x.to_le_bytes());
        }
        b.extend_from_slice(&t.to_le_bytes());
        b.extend_from_slice(&n.to_le_bytes());
    }
    b
}

// ---------------------------------------------------------------------------------------
// AT-16, R-MO-15, §4.5: the stream

/// AT-16: hand.dff has 13 morph targets and 12 interpolators {0, i, i+1, 1/6 s, i+1} with
/// interpolator 11 followed by 0; the 0x105 chunk is 244 bytes (4 + 20·12) and the file
/// writes back byte-identical with the chunk typed.
#[test]
fn at16_hand_interpolators() {
    let Some(root) = rw_corpus::root() else {
        return;
    };
    let e = engine();
    let (bytes, file) = read_clump(&root, HAND, &e);
    let c = file.clump().unwrap();
    assert_eq!(c.geometries().len(), 1);
    let g = &c.geometries()[0];
    assert_eq!(g.morph_targets.len(), 13);
    assert_eq!(g.num_vertices, 1785);
    let entry = g.extension.entry(MORPH_PLUGIN_ID).expect("0x105 chunk");
    assert!(matches!(entry.data, ExtData::Typed(_)), "0x105 typed");
    let m = geometry_morph(g).unwrap();
    assert_eq!(m.interpolators().len(), 12);
    assert_eq!(geometry_get_num_interpolators(g), 12);
    for (i, ip) in m.interpolators().iter().enumerate() {
        assert_eq!(ip.flags, 0);
        assert_eq!(ip.start_morph_target as usize, i);
        assert_eq!(ip.end_morph_target as usize, i + 1);
        assert!((ip.time - 0.166_666_67).abs() < 1e-7, "{}", ip.time);
        assert_eq!(ip.next, if i == 11 { 0 } else { i + 1 });
        assert!((ip.recip_time() - 6.0).abs() < 1e-5);
    }
    // Target 12 closes the loop: it equals target 0 (§4.8).
    assert_eq!(g.morph_targets[12].vertices, g.morph_targets[0].vertices);
    // The typed chunk re-encodes to the 244 bytes of the file.
    let mut w = Writer::new();
    assert!(MorphGeometryCodec.write(m, g, &mut w).unwrap());
    let payload = w.into_bytes();
    assert_eq!(payload.len(), 244);
    let at = 0x9c4ac; // where the chunk header sits in hand.dff
    assert_eq!(&bytes[at..at + 4], &0x105u32.to_le_bytes());
    assert_eq!(&bytes[at + 4..at + 8], &244u32.to_le_bytes());
    assert_eq!(&bytes[at + 12..at + 12 + 244], &payload[..]);
    assert_eq!(file.to_bytes(&e).unwrap(), bytes);
}

/// AT-16: a geometry with 0 interpolators writes no 0x105 chunk (and a streamed count of 0
/// is not decoded: such a chunk stays raw and is written back as it was).
#[test]
fn at16_zero_interpolators_write_no_chunk() {
    let e = engine();
    let mut g = synthetic(2);
    g.extension
        .set(MORPH_PLUGIN_ID, Box::new(MorphGeometry::default()));
    let mut w = Writer::new();
    g.write(&e, &mut w).unwrap();
    let with_empty = w.into_bytes();
    let mut plain = synthetic(2);
    plain.extension.remove(MORPH_PLUGIN_ID);
    let mut w = Writer::new();
    plain.write(&e, &mut w).unwrap();
    assert_eq!(with_empty, w.into_bytes());
    assert!(!with_empty.windows(4).any(|x| x == 0x105u32.to_le_bytes()));
    assert!(MorphGeometryCodec
        .write(&MorphGeometry::default(), &g, &mut Writer::new())
        .map(|wrote| !wrote)
        .unwrap());
    assert!(decode(&0i32.to_le_bytes(), &g).is_err());
    // CreateInterpolators(0) is refused (RW asserts numInterps > 0).
    assert!(geometry_create_interpolators(&mut g, 0).is_err());
}

/// §4.5: the layout — count, then {flags, start, end, time, next} as i32/f32 — written by
/// hand and decoded; recipTime is recomputed; the writer reproduces the bytes.
#[test]
fn stream_layout_4_5_by_hand() {
    let g = synthetic(3);
    let bytes = interp_bytes(&[(0, 0, 1, 0.5, 1), (7, 1, 2, 2.0, 0)]);
    assert_eq!(bytes.len(), 4 + 20 * 2);
    let m = decode(&bytes, &g).unwrap();
    assert_eq!(
        m.interpolators(),
        &[
            MorphInterpolator {
                flags: 0,
                start_morph_target: 0,
                end_morph_target: 1,
                time: 0.5,
                next: 1
            },
            MorphInterpolator {
                flags: 7,
                start_morph_target: 1,
                end_morph_target: 2,
                time: 2.0,
                next: 0
            },
        ]
    );
    assert_eq!(m.interpolators()[1].recip_time(), 0.5);
    assert_eq!(stream(&m), bytes);
}

/// Every corpus file round-trips byte-identical with RpMorph attached, and every 0x105
/// chunk in a geometry is typed (hand.dff is the only one; world.dff has none, §4.8).
#[test]
fn corpus_round_trips_with_morph_typed() {
    let Some(root) = rw_corpus::root() else {
        return;
    };
    let e = engine();
    let mut typed = 0;
    for path in rw_corpus::files(&root) {
        let bytes = std::fs::read(&path).unwrap();
        let Ok(read) = RwFile::read(&bytes, &e) else {
            continue;
        };
        for o in &read.file.objects {
            if let rw_core::Object::Clump(c) = o {
                for g in c.geometries() {
                    if let Some(en) = g.extension.entry(MORPH_PLUGIN_ID) {
                        assert!(
                            matches!(en.data, ExtData::Typed(_)),
                            "{}: 0x105 raw",
                            path.display()
                        );
                        typed += 1;
                    }
                }
            }
        }
        assert_eq!(
            read.file.to_bytes(&e).unwrap(),
            bytes,
            "{} not byte-identical",
            path.display()
        );
    }
    assert!(typed >= 1, "hand.dff's 0x105 chunk was found");
}

/// R-MO-15: playback state is not saved — after AddTime the clump writes the same bytes,
/// and a re-read atomic starts at interpolator 0, position 0 on its first AddTime.
#[test]
fn r_mo_15_playback_state_is_not_streamed() {
    let Some(root) = rw_corpus::root() else {
        return;
    };
    let e = engine();
    let (bytes, mut file) = read_clump(&root, HAND, &e);
    let c = file.clump_mut().unwrap();
    clump_atomic_add_time(c, 0, 0.9).unwrap();
    assert_eq!(clump_atomic_get_current_interpolator(c, 0), Some(5));
    assert_eq!(file.to_bytes(&e).unwrap(), bytes);
    let mut again = RwFile::read(&bytes, &e).unwrap().file;
    let c = again.clump_mut().unwrap();
    assert_eq!(clump_atomic_get_current_interpolator(c, 0), None);
    clump_atomic_add_time(c, 0, 0.0).unwrap();
    assert_eq!(clump_atomic_get_current_interpolator(c, 0), Some(0));
    assert_eq!(atomic_morph(&c.atomics[0]).unwrap().position(), 0.0);
}

// ---------------------------------------------------------------------------------------
// AT-17, R-MO-3, R-MO-4: creating and setting interpolators

/// AT-17 / R-MO-4: next defaults to i+1 and wraps to 0; SetNextInterpolator overrides it.
#[test]
fn at17_set_interpolator_next_defaults() {
    let mut g = synthetic(3);
    geometry_create_interpolators(&mut g, 3).unwrap();
    for i in 0..3 {
        geometry_set_interpolator(&mut g, i, 0, 1, 1.0).unwrap();
    }
    let next: Vec<usize> = (0..3)
        .map(|i| geometry_get_interpolator(&g, i).unwrap().next)
        .collect();
    assert_eq!(next, [1, 2, 0]);
    geometry_set_next_interpolator(&mut g, 2, 1).unwrap();
    assert_eq!(geometry_get_interpolator(&g, 2).unwrap().next, 1);
    // GetInterpolator out of range is None.
    assert!(geometry_get_interpolator(&g, 3).is_none());
}

/// AT-17 / R-MO-3: a second CreateInterpolators discards the old ones (count 2, zeroed).
#[test]
fn at17_create_interpolators_discards_old() {
    let mut g = synthetic(3);
    geometry_create_interpolators(&mut g, 3).unwrap();
    geometry_set_interpolator(&mut g, 0, 1, 2, 4.0).unwrap();
    geometry_create_interpolators(&mut g, 2).unwrap();
    assert_eq!(
        geometry_morph(&g).unwrap().interpolators(),
        &[MorphInterpolator::ZERO; 2]
    );
    assert_eq!(MorphInterpolator::ZERO.time, 0.0);
    assert_eq!(MorphInterpolator::ZERO.next, 0);
}

/// AT-17 / R-MO-4: with one interpolator, next is itself; SetInterpolator sets flags 0 and
/// recipTime = 1/time.
#[test]
fn at17_single_interpolator_points_to_itself() {
    let mut g = synthetic(2);
    geometry_create_interpolators(&mut g, 1).unwrap();
    geometry_set_interpolator(&mut g, 0, 0, 1, 4.0).unwrap();
    let ip = geometry_get_interpolator(&g, 0).unwrap();
    assert_eq!(ip.next, 0);
    assert_eq!(ip.flags, 0);
    assert_eq!(ip.recip_time(), 0.25);
}

/// Bad input to the geometry API: interpolator or next out of range, targets past the
/// geometry's, zero/negative/NaN/infinite durations, no interpolators yet.
#[test]
fn geometry_api_rejects_bad_arguments() {
    let mut g = synthetic(2);
    assert!(
        geometry_set_interpolator(&mut g, 0, 0, 1, 1.0).is_err(),
        "none created"
    );
    assert!(geometry_set_next_interpolator(&mut g, 0, 0).is_err());
    assert!(geometry_set_callback(&mut g, MorphCallback::new(|_, _, p| p)).is_err());
    geometry_create_interpolators(&mut g, 2).unwrap();
    assert!(geometry_set_interpolator(&mut g, 2, 0, 1, 1.0).is_err());
    assert!(geometry_set_interpolator(&mut g, 0, 0, 2, 1.0).is_err());
    assert!(geometry_set_interpolator(&mut g, 0, 5, 0, 1.0).is_err());
    for t in [0.0, -1.0, f32::NAN, f32::INFINITY] {
        assert!(
            geometry_set_interpolator(&mut g, 0, 0, 1, t).is_err(),
            "{t}"
        );
    }
    assert!(geometry_set_next_interpolator(&mut g, 0, 2).is_err());
    assert!(geometry_set_next_interpolator(&mut g, 2, 0).is_err());
    assert_eq!(
        geometry_morph(&g).unwrap().interpolators(),
        &[MorphInterpolator::ZERO; 2]
    );
    let bad = MorphInterpolator {
        next: 3,
        ..MorphInterpolator::ZERO
    };
    assert!(MorphGeometry::from_interpolators(vec![bad], 2).is_err());
}

/// RpMorphGeometrySetCallBack / GetCallBack: None is the default; a set one is returned;
/// CreateInterpolators keeps it.
#[test]
fn set_and_get_callback() {
    let mut g = synthetic(2);
    geometry_create_interpolators(&mut g, 1).unwrap();
    assert!(geometry_get_callback(&g).is_none());
    let cb = MorphCallback::new(|_, _, p| p);
    geometry_set_callback(&mut g, cb.clone()).unwrap();
    assert!(geometry_get_callback(&g).unwrap().ptr_eq(&cb));
    geometry_create_interpolators(&mut g, 2).unwrap();
    assert!(geometry_get_callback(&g).unwrap().ptr_eq(&cb));
}

// ---------------------------------------------------------------------------------------
// AT-18 … AT-20, R-MO-5 … R-MO-9: playback

/// AT-18: hand.dff, SetCurrentInterpolator(0) then AddTime(0.25): 0.25 − 1/6 = 1/12 into
/// interpolator 1 (targets 1 → 2), scale 1/6, fraction 0.5.
#[test]
fn at18_default_callback_traversal_hand() {
    let Some(root) = rw_corpus::root() else {
        return;
    };
    let e = engine();
    let (_, mut file) = read_clump(&root, HAND, &e);
    let c = file.clump_mut().unwrap();
    clump_atomic_set_current_interpolator(c, 0, 0).unwrap();
    clump_atomic_add_time(c, 0, 0.25).unwrap();
    assert_eq!(clump_atomic_get_current_interpolator(c, 0), Some(1));
    let ip = c.atomics[0].interpolator;
    assert!(near(ip.time, 0.083_333_3), "value {}", ip.time);
    assert!(near(ip.scale, 0.166_666_7), "scale {}", ip.scale);
    assert_eq!((ip.start_morph_target, ip.end_morph_target), (1, 2));
    assert!(near(ip.position, 0.5));
}

/// The hand plays its 12 steps in a 2 s loop: after 2.05 s it is 0.05 s into
/// interpolator 0 again (0.05·6 = 0.3 of the way from target 0 to 1), and the morphed
/// sphere is the lerp of the stored spheres of targets 0 and 1.
#[test]
fn hand_loops_every_two_seconds() {
    let Some(root) = rw_corpus::root() else {
        return;
    };
    let e = engine();
    let (_, mut file) = read_clump(&root, HAND, &e);
    let c = file.clump_mut().unwrap();
    clump_atomic_add_time(c, 0, 2.05).unwrap();
    assert_eq!(clump_atomic_get_current_interpolator(c, 0), Some(0));
    let ip = c.atomics[0].interpolator;
    assert!((ip.time - 0.05).abs() < 1e-4, "value {}", ip.time);
    assert!((ip.position - 0.3).abs() < 1e-3);
    let g = &c.geometries()[0];
    let (s0, s1) = (
        g.morph_targets[0].bounding_sphere,
        g.morph_targets[1].bounding_sphere,
    );
    let got = c.atomic_bounding_sphere(0).unwrap();
    let f = ip.position;
    assert!(near(got.radius, s0.radius + (s1.radius - s0.radius) * f));
    assert!(near3(got.center, s0.center + (s1.center - s0.center) * f));
    // The morphed vertex 0 is the same lerp of the targets' vertex 0.
    let mv = interpolated_vertices(g, &ip).unwrap();
    let (v0, v1) = (
        g.morph_targets[0].vertices[0],
        g.morph_targets[1].vertices[0],
    );
    assert!(near3(mv.positions[0], v0 + (v1 - v0) * f));
    assert_eq!(mv.positions.len(), 1785);
    assert_eq!(mv.normals.len(), 1785);
}

fn world_clump(root: &Path, e: &Engine) -> Clump {
    let (_, file) = read_clump(root, WORLD, e);
    let mut c = file.clump().unwrap().clone();
    assert_eq!(c.geometries().len(), 1);
    let g = &mut c.geometries_mut()[0];
    assert_eq!(g.morph_targets.len(), 4);
    assert!(
        g.extension.entry(MORPH_PLUGIN_ID).is_none(),
        "no 0x105 (§4.8)"
    );
    example_interpolators(g);
    c
}

/// §5.2: the example's interpolators on world.dff: durations 0.5, 1, 1, 1.5, 1.5, 2 s and
/// the order 0→1→0→2→0→3→0.
#[test]
fn example_interpolators_5_2() {
    let Some(root) = rw_corpus::root() else {
        return;
    };
    let c = world_clump(&root, &engine());
    let m = geometry_morph(&c.geometries()[0]).unwrap();
    let got: Vec<(u16, u16, f32, usize)> = m
        .interpolators()
        .iter()
        .map(|i| (i.start_morph_target, i.end_morph_target, i.time, i.next))
        .collect();
    assert_eq!(
        got,
        [
            (0, 1, 0.5, 1),
            (1, 0, 1.0, 2),
            (0, 2, 1.0, 3),
            (2, 0, 1.5, 4),
            (0, 3, 1.5, 5),
            (3, 0, 2.0, 0)
        ]
    );
    let g = &c.geometries()[0];
    assert_eq!(g.num_vertices, 625);
    // §4.8 / §8-25: targets 1–3 are stored with zero bounding spheres.
    for t in &g.morph_targets[1..] {
        assert_eq!(t.bounding_sphere.radius, 0.0);
    }
}

/// AT-19: AddTime(0.75) is 0.25 s into interpolator 1 (1 → 0, scale 1, fraction 0.25).
/// From a fresh start AddTime(7.5) stays in interpolator 5 at value 2.0 (fraction 1: the
/// end is not past the duration) and the shape is target 0; AddTime(7.6) wraps to
/// interpolator 0 at ≈ 0.1.
#[test]
fn at19_morph_example_sequence() {
    let Some(root) = rw_corpus::root() else {
        return;
    };
    let e = engine();
    let mut c = world_clump(&root, &e);
    clump_atomic_set_current_interpolator(&mut c, 0, 0).unwrap();
    clump_atomic_add_time(&mut c, 0, 0.75).unwrap();
    assert_eq!(clump_atomic_get_current_interpolator(&c, 0), Some(1));
    let ip = c.atomics[0].interpolator;
    assert_eq!((ip.start_morph_target, ip.end_morph_target), (1, 0));
    assert!(near(ip.time, 0.25) && near(ip.scale, 1.0) && near(ip.position, 0.25));

    let mut fresh = world_clump(&root, &e);
    clump_atomic_add_time(&mut fresh, 0, 7.5).unwrap();
    assert_eq!(clump_atomic_get_current_interpolator(&fresh, 0), Some(5));
    let ip = fresh.atomics[0].interpolator;
    assert!(near(ip.time, 2.0) && near(ip.position, 1.0), "{ip:?}");
    let g = &fresh.geometries()[0];
    let shape = interpolated_vertices(g, &ip).unwrap();
    for (a, b) in shape.positions.iter().zip(&g.morph_targets[0].vertices) {
        assert!(near3(*a, *b));
    }

    let mut wrap = world_clump(&root, &e);
    clump_atomic_add_time(&mut wrap, 0, 7.6).unwrap();
    assert_eq!(clump_atomic_get_current_interpolator(&wrap, 0), Some(0));
    let ip = wrap.atomics[0].interpolator;
    assert!((ip.time - 0.1).abs() < 1e-4, "{}", ip.time);
    // The example advances every atomic with RpClumpForAllAtomics.
    let mut all = world_clump(&root, &e);
    clump_add_time(&mut all, 0.75).unwrap();
    assert_eq!(all.atomics[0].interpolator, c.atomics[0].interpolator);
}

/// §8-25: world.dff's zero spheres on targets 1–3 make the interpolated sphere shrink
/// towards 0 (the loader keeps the file's values): halfway from target 0 to 1 the radius is
/// half of target 0's.
#[test]
fn world_zero_spheres_shrink_the_interpolated_sphere() {
    let Some(root) = rw_corpus::root() else {
        return;
    };
    let mut c = world_clump(&root, &engine());
    let r0 = c.geometries()[0].morph_targets[0].bounding_sphere.radius;
    assert!(r0 > 0.0);
    clump_atomic_add_time(&mut c, 0, 0.25).unwrap(); // half of interpolator 0's 0.5 s
    let s = c.atomic_bounding_sphere(0).unwrap();
    assert!(near(s.radius, r0 * 0.5), "{} vs {}", s.radius, r0);
}

type Calls = Arc<Mutex<Vec<(usize, f32)>>>;

/// The example's callback (§5.2): records (current, position) and moves to (cur+1) % N
/// with SetCurrentInterpolator, returning `pos − scale` (no clamp).
fn recording_callback(calls: Calls) -> MorphCallback {
    MorphCallback::new(move |a: &mut Atomic, g: &Geometry, pos: f32| {
        let cur = atomic_get_current_interpolator(a).unwrap();
        calls.lock().unwrap().push((cur, pos));
        let n = geometry_get_num_interpolators(g);
        let scale = a.interpolator.scale;
        atomic_set_current_interpolator(a, g, (cur + 1) % n).unwrap();
        pos - scale
    })
}

/// AT-20 / R-MO-9: a custom callback is called exactly once per boundary crossed; one
/// AddTime spanning 3 durations (0.5 + 1 + 1 = 2.5 < 2.6 < 4) calls it 3 times with the
/// overflow positions 2.6, 2.1, 1.1, and leaves 0.1 s into interpolator 3.
#[test]
fn at20_custom_callback() {
    let mut g = synthetic(4);
    example_interpolators(&mut g);
    let calls: Calls = Arc::default();
    geometry_set_callback(&mut g, recording_callback(calls.clone())).unwrap();
    let mut a = atomic();
    atomic_set_current_interpolator(&mut a, &g, 0).unwrap();
    atomic_add_time(&mut a, &g, 0.4).unwrap();
    assert!(calls.lock().unwrap().is_empty(), "no boundary crossed");
    atomic_add_time(&mut a, &g, 0.2).unwrap(); // 0.6 > 0.5: one call
    assert_eq!(calls.lock().unwrap().len(), 1);
    assert_eq!(atomic_get_current_interpolator(&a), Some(1));

    let calls: Calls = Arc::default();
    geometry_set_callback(&mut g, recording_callback(calls.clone())).unwrap();
    let mut a = atomic();
    atomic_set_current_interpolator(&mut a, &g, 0).unwrap();
    atomic_add_time(&mut a, &g, 2.6).unwrap();
    let got = calls.lock().unwrap().clone();
    assert_eq!(got.len(), 3);
    let expect = [(0, 2.6), (1, 2.1), (2, 1.1)];
    for ((ci, cp), (ei, ep)) in got.iter().zip(expect) {
        assert_eq!(*ci, ei);
        assert!((cp - ep).abs() < 1e-5, "{cp} vs {ep}");
    }
    assert_eq!(atomic_get_current_interpolator(&a), Some(3));
    assert!((a.interpolator.time - 0.1).abs() < 1e-5);
}

/// AT-20 / §8-21: a callback that makes no progress (returns the position unchanged,
/// without switching) is an error, not a hang, and leaves the atomic as it was; so is
/// one that cycles through every interpolator without lowering the position, one that
/// returns NaN, and one that picks an interpolator out of range.
#[test]
fn at20_no_progress_callback_is_an_error() {
    let mut g = synthetic(4);
    example_interpolators(&mut g);
    let mut a = atomic();
    atomic_add_time(&mut a, &g, 0.3).unwrap();
    let before = a.clone();
    let cases: Vec<MorphCallback> = vec![
        MorphCallback::new(|_, _, p| p),
        MorphCallback::new(|_, _, p| p + 1.0),
        MorphCallback::new(|a, g, p| {
            let cur = atomic_get_current_interpolator(a).unwrap();
            atomic_set_current_interpolator(a, g, (cur + 1) % 6).unwrap();
            p
        }),
        MorphCallback::new(|_, _, _| f32::NAN),
    ];
    for cb in cases {
        geometry_set_callback(&mut g, cb).unwrap();
        let err = atomic_add_time(&mut a, &g, 100.0).unwrap_err();
        assert!(!err.to_string().is_empty());
        assert_eq!(atomic_morph(&a), atomic_morph(&before));
        assert_eq!(a.interpolator, before.interpolator);
    }
}

/// R-MO-5: SetCurrentInterpolator sets the RpInterpolator's targets, value 0 and scale,
/// but not the atomic's position; the next AddTime adds to the old position (§8-23).
#[test]
fn r_mo_5_set_current_keeps_position() {
    let mut g = synthetic(4);
    example_interpolators(&mut g);
    let mut a = atomic();
    atomic_add_time(&mut a, &g, 0.3).unwrap();
    atomic_set_current_interpolator(&mut a, &g, 3).unwrap();
    let ip = a.interpolator;
    assert_eq!((ip.start_morph_target, ip.end_morph_target), (2, 0));
    assert_eq!((ip.time, ip.scale), (0.0, 1.5));
    assert_eq!(atomic_morph(&a).unwrap().position(), 0.3);
    atomic_add_time(&mut a, &g, 0.1).unwrap();
    assert!(near(a.interpolator.time, 0.4));
    assert_eq!(atomic_get_current_interpolator(&a), Some(3));
    // Out of range, or a geometry without interpolators: errors.
    assert!(atomic_set_current_interpolator(&mut a, &g, 6).is_err());
    assert!(atomic_set_current_interpolator(&mut atomic(), &synthetic(2), 0).is_err());
}

/// R-MO-6 / §8-26: SetTime initialises lazily (interpolator 0), sets position and value,
/// and refuses times outside 0..=duration (NaN too) without changing anything.
#[test]
fn r_mo_6_set_time() {
    let mut g = synthetic(4);
    example_interpolators(&mut g);
    let mut a = atomic();
    assert_eq!(atomic_get_current_interpolator(&a), None);
    atomic_set_time(&mut a, &g, 0.2).unwrap();
    assert_eq!(atomic_get_current_interpolator(&a), Some(0));
    assert_eq!(atomic_morph(&a).unwrap().position(), 0.2);
    let ip = a.interpolator;
    assert_eq!((ip.start_morph_target, ip.end_morph_target), (0, 1));
    assert_eq!((ip.time, ip.scale), (0.2, 0.5));
    assert!(near(ip.position, 0.4));
    atomic_set_time(&mut a, &g, 0.5).unwrap(); // the end itself is allowed
    let before = a.clone();
    for t in [-0.1, 0.51, f32::NAN, f32::INFINITY] {
        assert!(atomic_set_time(&mut a, &g, t).is_err(), "{t}");
        assert_eq!(atomic_morph(&a), atomic_morph(&before));
        assert_eq!(a.interpolator, before.interpolator);
    }
    // Without interpolators nothing happens.
    let mut b = atomic();
    atomic_set_time(&mut b, &synthetic(2), 0.3).unwrap();
    assert_eq!(b.interpolator, Interpolator::default());
    assert!(atomic_morph(&b).is_none_or(|m| m.current().is_none()));
}

/// R-MO-6: a geometry swapped under the atomic restarts playback at interpolator 0.
#[test]
fn r_mo_6_geometry_swap_restarts() {
    let mut g = synthetic(4);
    example_interpolators(&mut g);
    let mut a = atomic();
    atomic_add_time(&mut a, &g, 1.0).unwrap();
    assert_eq!(atomic_get_current_interpolator(&a), Some(1));
    a.geometry = 1; // RpAtomicSetGeometry with another geometry
    assert_eq!(atomic_get_current_interpolator(&a), None);
    atomic_add_time(&mut a, &g, 0.0).unwrap();
    assert_eq!(atomic_get_current_interpolator(&a), Some(0));
    // The old position carries over (RW only resets interp and lastGeom): 0.5 into 0.
    assert!(near(a.interpolator.time, 0.5));
}

/// R-MO-7: the loop is `while position > duration` — at exactly the duration the current
/// interpolator is kept with fraction 1; a hair past it moves on. AddTime(0) changes
/// nothing; the RpInterpolator setters mark the instance and sphere dirty.
#[test]
fn r_mo_7_strict_boundary_and_dirty_flags() {
    let mut g = synthetic(2);
    geometry_create_interpolators(&mut g, 2).unwrap();
    geometry_set_interpolator(&mut g, 0, 0, 1, 1.0).unwrap();
    geometry_set_interpolator(&mut g, 1, 1, 0, 1.0).unwrap();
    let mut a = atomic();
    a.interpolator.flags = 0;
    atomic_add_time(&mut a, &g, 1.0).unwrap();
    assert_eq!(atomic_get_current_interpolator(&a), Some(0));
    assert_eq!(a.interpolator.position, 1.0);
    let dirty = interpolator_flags::DIRTY_INSTANCE | interpolator_flags::DIRTY_SPHERE;
    assert_eq!(a.interpolator.flags & dirty, dirty);
    atomic_add_time(&mut a, &g, 0.0).unwrap();
    assert_eq!(atomic_get_current_interpolator(&a), Some(0));
    atomic_add_time(&mut a, &g, 1e-3).unwrap();
    assert_eq!(atomic_get_current_interpolator(&a), Some(1));
    // RpAtomicCreate defaults: start 0, end 0, scale 1, value 0, both dirty bits.
    let d = Interpolator::default();
    assert_eq!(
        (d.start_morph_target, d.end_morph_target, d.scale, d.time),
        (0, 0, 1.0, 0.0)
    );
    assert_eq!(d.flags, dirty);
}

/// R-MO-7 step 5: AddTime on an atomic whose geometry has no interpolators does nothing.
#[test]
fn r_mo_7_no_interpolators_no_change() {
    let g = synthetic(2);
    let mut a = atomic();
    atomic_add_time(&mut a, &g, 3.0).unwrap();
    assert_eq!(a.interpolator, Interpolator::default());
    assert!(atomic_get_current_interpolator(&a).is_none());
}

/// R-MO-8: the default callback returns `max(position − duration, 0)` and moves to next.
#[test]
fn r_mo_8_default_callback() {
    let mut g = synthetic(4);
    example_interpolators(&mut g);
    geometry_set_next_interpolator(&mut g, 0, 4).unwrap();
    let mut a = atomic();
    atomic_set_current_interpolator(&mut a, &g, 0).unwrap();
    assert!(near(default_callback(&mut a, &g, 0.7), 0.2));
    assert_eq!(atomic_get_current_interpolator(&a), Some(4));
    // Below the duration the result is clamped to 0 (interpolator 4 lasts 1.5 s).
    assert_eq!(default_callback(&mut a, &g, 1.0), 0.0);
    assert_eq!(atomic_get_current_interpolator(&a), Some(5));
    // SetNextInterpolator reroutes AddTime: 0 → 4 after 0.5 s.
    let mut b = atomic();
    atomic_add_time(&mut b, &g, 0.6).unwrap();
    assert_eq!(atomic_get_current_interpolator(&b), Some(4));
    assert_eq!(b.interpolator.start_morph_target, 0);
    assert_eq!(b.interpolator.end_morph_target, 3);
}

/// §8-22 / R-MO-3: interpolators created but never set have duration 0; playing them
/// is an error (no progress), not an endless loop; AddTime(0) on them is harmless.
#[test]
fn zero_duration_unset_interpolators_do_not_hang() {
    let mut g = synthetic(2);
    geometry_create_interpolators(&mut g, 3).unwrap();
    let mut a = atomic();
    atomic_add_time(&mut a, &g, 0.0).unwrap();
    assert_eq!(a.interpolator.position, 0.0);
    assert!(atomic_add_time(&mut a, &g, 0.5).is_err());
    assert_eq!(atomic_morph(&a).unwrap().position(), 0.0);
}

/// Bad time steps: NaN and infinities are errors; a step past
/// MAX_CALLBACKS_PER_ADD_TIME interpolator ends is an error and changes nothing; a negative
/// step stays in the current interpolator (the value goes below 0, as in RenderWare).
#[test]
fn hostile_time_steps() {
    let mut g = synthetic(2);
    geometry_create_interpolators(&mut g, 1).unwrap();
    geometry_set_interpolator(&mut g, 0, 0, 1, 0.001).unwrap();
    let mut a = atomic();
    atomic_add_time(&mut a, &g, 0.0005).unwrap();
    let before = a.clone();
    for dt in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        assert!(atomic_add_time(&mut a, &g, dt).is_err());
    }
    // 0.001 s per interpolator: 2000 s is 2 M ends.
    const { assert!(MAX_CALLBACKS_PER_ADD_TIME < 2_000_000) };
    assert!(atomic_add_time(&mut a, &g, 2000.0).is_err());
    assert_eq!(atomic_morph(&a), atomic_morph(&before));
    assert_eq!(a.interpolator, before.interpolator);
    atomic_add_time(&mut a, &g, -0.001).unwrap();
    assert!(near(a.interpolator.time, -0.0005));
    assert!(near(a.interpolator.position, -0.5));
    // A big but allowed step (900 k ends) returns.
    atomic_add_time(&mut a, &g, 900.0).unwrap();
    assert_eq!(atomic_get_current_interpolator(&a), Some(0));
}

/// R-MO-13: an atomic clone keeps its interpolator and position; a geometry copy has its
/// own interpolator array (next indices stay inside the copy, §8-24).
#[test]
fn r_mo_13_copies() {
    let mut g = synthetic(4);
    example_interpolators(&mut g);
    let mut a = atomic();
    atomic_add_time(&mut a, &g, 1.2).unwrap(); // 0.5 s of interpolator 0, 0.7 s into 1
    let mut b = a.clone();
    assert_eq!(atomic_get_current_interpolator(&b), Some(1));
    assert_eq!(b.interpolator, a.interpolator);
    atomic_add_time(&mut b, &g, 0.1).unwrap();
    assert!(near(b.interpolator.time, 0.8));
    assert!(near(a.interpolator.time, 0.7), "the source is untouched");
    let mut copy = g.clone();
    geometry_set_next_interpolator(&mut copy, 0, 3).unwrap();
    assert_eq!(geometry_get_interpolator(&g, 0).unwrap().next, 1);
    assert_eq!(geometry_get_interpolator(&copy, 0).unwrap().next, 3);
}

/// R-MO-11: one array may hold several sequences: 0→1→0 and 2→3→2 loop on their own.
#[test]
fn r_mo_11_two_sequences_in_one_array() {
    let mut g = synthetic(3);
    geometry_create_interpolators(&mut g, 4).unwrap();
    geometry_set_interpolator(&mut g, 0, 0, 1, 1.0).unwrap();
    geometry_set_interpolator(&mut g, 1, 1, 0, 1.0).unwrap();
    geometry_set_interpolator(&mut g, 2, 0, 2, 1.0).unwrap();
    geometry_set_interpolator(&mut g, 3, 2, 0, 1.0).unwrap();
    geometry_set_next_interpolator(&mut g, 1, 0).unwrap();
    geometry_set_next_interpolator(&mut g, 3, 2).unwrap();
    let mut a = atomic();
    atomic_add_time(&mut a, &g, 4.5).unwrap();
    assert_eq!(atomic_get_current_interpolator(&a), Some(0));
    let mut b = atomic();
    atomic_set_current_interpolator(&mut b, &g, 2).unwrap();
    atomic_add_time(&mut b, &g, 5.5).unwrap();
    assert_eq!(atomic_get_current_interpolator(&b), Some(3));
}

// ---------------------------------------------------------------------------------------
// AT-21, R-MO-10: the interpolated shape

/// AT-21: v0 (0,0,0) → (2,4,6), spheres (0,0,0; 1) → (2,0,0; 3), interpolator 0 → 1 over
/// 2 s at t = 0.5: f = 0.25, vertex (0.5, 1, 1.5), centre (0.5, 0, 0), radius 1.5; the
/// normals are lerped and not renormalised ((1,0,0) → (0,1,0) gives (0.75, 0.25, 0)).
#[test]
fn at21_interpolated_shape() {
    let mut c = Clump::new(LibraryId::DEFAULT);
    let mut g = Geometry::new(1, 0, gflags::POSITIONS | gflags::NORMALS).unwrap();
    let t = |v: V3d, n: V3d, c: V3d, r: f32| MorphTarget {
        bounding_sphere: Sphere {
            center: c,
            radius: r,
        },
        has_vertices: 1,
        has_normals: 1,
        vertices: vec![v],
        normals: vec![n],
    };
    g.morph_targets = vec![
        t(V3d::ZERO, V3d::X, V3d::ZERO, 1.0),
        t(
            V3d::new(2.0, 4.0, 6.0),
            V3d::Y,
            V3d::new(2.0, 0.0, 0.0),
            3.0,
        ),
    ];
    geometry_create_interpolators(&mut g, 1).unwrap();
    geometry_set_interpolator(&mut g, 0, 0, 1, 2.0).unwrap();
    c.geometry_list = Some(rw_core::clump::GeometryList {
        meta: rw_core::stream::Meta::new(LibraryId::DEFAULT),
        geometries: vec![g],
    });
    c.atomics.push(atomic());
    clump_atomic_set_current_interpolator(&mut c, 0, 0).unwrap();
    clump_atomic_set_time(&mut c, 0, 0.5).unwrap();
    let ip = c.atomics[0].interpolator;
    assert!(near(ip.position, 0.25));
    let shape = interpolated_vertices(&c.geometries()[0], &ip).unwrap();
    assert!(near3(shape.positions[0], V3d::new(0.5, 1.0, 1.5)));
    assert!(near3(shape.normals[0], V3d::new(0.75, 0.25, 0.0)));
    assert!(shape.normals[0].length() < 0.8, "not renormalised");
    let s = c.atomic_bounding_sphere(0).unwrap();
    assert!(near3(s.center, V3d::new(0.5, 0.0, 0.0)));
    assert!(near(s.radius, 1.5));
}

/// R-MO-10: f is not clamped (value past the scale extrapolates); start = end gives the
/// start target; an index past the geometry's targets gives target 0.
#[test]
fn r_mo_10_fallbacks_and_no_clamp() {
    let g = synthetic(3);
    let ip = |s: u16, e: u16, f: f32| Interpolator {
        start_morph_target: s,
        end_morph_target: e,
        position: f,
        ..Interpolator::default()
    };
    let v = |ip: Interpolator| interpolated_vertices(&g, &ip).unwrap().positions[0];
    // target k's vertex is (k, 2k, 3k).
    assert!(near3(v(ip(1, 2, 1.5)), V3d::new(2.5, 5.0, 7.5)));
    assert!(near3(v(ip(2, 2, 0.5)), V3d::new(2.0, 4.0, 6.0)));
    assert!(near3(v(ip(1, 9, 0.5)), V3d::ZERO));
    assert!(near3(v(ip(9, 1, 0.5)), V3d::ZERO));
    let mut big = g.clone();
    big.morph_targets[0].bounding_sphere.radius = 4.0;
    assert_eq!(
        big.interpolated_bounding_sphere(&ip(7, 1, 0.5))
            .unwrap()
            .radius,
        4.0
    );
    assert_eq!(
        big.interpolated_bounding_sphere(&ip(2, 2, 0.5))
            .unwrap()
            .radius,
        1.0
    );
}

/// The job: `out = S + (E − S)·t` element-wise (by hand), mismatched lengths are errors.
#[test]
fn morph_vertices_job() {
    let s = [V3d::new(1.0, 2.0, 3.0), V3d::new(-1.0, 0.0, 8.0)];
    let e = [V3d::new(3.0, 2.0, -1.0), V3d::new(1.0, 4.0, 0.0)];
    let mut out = [V3d::ZERO; 2];
    morph_vertices(&s, &e, 0.25, &mut out).unwrap();
    assert_eq!(out, [V3d::new(1.5, 2.0, 2.0), V3d::new(-0.5, 1.0, 6.0)]);
    // 4-vector blocks and the remainder: every float is the same lerp (t = 0.5 of integer
    // values is exact).
    let s: Vec<V3d> = (0..11)
        .map(|i| V3d::new(i as f32, -(i as f32), 2.0))
        .collect();
    let e: Vec<V3d> = (0..11)
        .map(|i| V3d::new(3.0 * i as f32, i as f32, 4.0))
        .collect();
    let mut out = vec![V3d::ZERO; 11];
    morph_vertices(&s, &e, 0.5, &mut out).unwrap();
    for (i, o) in out.iter().enumerate() {
        assert_eq!(*o, V3d::new(2.0 * i as f32, 0.0, 3.0), "vertex {i}");
    }
    let mut out = [V3d::ZERO; 2];
    let (s, e) = (&s[..2], &e[..2]);
    assert!(morph_vertices(s, &e[..1], 0.5, &mut out).is_err());
    assert!(morph_vertices(s, e, 0.5, &mut out[..1]).is_err());
    let mut g = synthetic(2);
    g.morph_targets[1].vertices.push(V3d::ONE);
    let ip = Interpolator {
        end_morph_target: 1,
        position: 0.5,
        ..Interpolator::default()
    };
    assert!(
        interpolated_vertices(&g, &ip).is_err(),
        "targets of different sizes"
    );
}

/// The world bounding sphere cache is refreshed after the morph moves on (DIRTYSPHERE).
#[test]
fn world_sphere_follows_the_morph() {
    let Some(root) = rw_corpus::root() else {
        return;
    };
    let e = engine();
    let (_, mut file) = read_clump(&root, HAND, &e);
    let c = file.clump_mut().unwrap();
    c.sync_dirty();
    let first = c.atomic_world_bounding_sphere(0).unwrap();
    clump_atomic_add_time(c, 0, 0.5).unwrap();
    let second = c.atomic_world_bounding_sphere(0).unwrap();
    assert_ne!(first, second, "the cached sphere was dropped");
    // The same state reached without a cached sphere gives the same result.
    let (_, mut fresh) = read_clump(&root, HAND, &e);
    let f = fresh.clump_mut().unwrap();
    f.sync_dirty();
    clump_atomic_add_time(f, 0, 0.5).unwrap();
    assert_eq!(f.atomic_world_bounding_sphere(0).unwrap(), second);
}

// ---------------------------------------------------------------------------------------
// Hostile streams

/// Truncation at every length, counts past the chunk, a count ≤ 0, negative or too large
/// target indices, `next` out of range, zero/negative/NaN durations: all errors. Inside a
/// clump the chunk then stays raw with a diagnostic and the file still round-trips.
#[test]
fn hostile_morph_chunks_are_errors() {
    let g = synthetic(3);
    let good = interp_bytes(&[(0, 0, 1, 0.5, 1), (0, 1, 0, 0.5, 0)]);
    for n in 0..good.len() {
        assert!(decode(&good[..n], &g).is_err(), "truncated to {n}");
    }
    let mut huge = good.clone();
    huge[..4].copy_from_slice(&0x7FFF_FFFFi32.to_le_bytes());
    assert!(decode(&huge, &g).is_err());
    let bad: [&[Streamed]; 8] = [
        &[(0, -1, 0, 1.0, 0)],
        &[(0, 0, 40000, 1.0, 0)],
        &[(0, 0, 1, 1.0, 1)],
        &[(0, 0, 1, 1.0, -1)],
        &[(0, 0, 1, 0.0, 0)],
        &[(0, 0, 1, -2.0, 0)],
        &[(0, 0, 1, f32::NAN, 0)],
        &[(0, 0, 1, f32::INFINITY, 0)],
    ];
    for b in bad {
        assert!(decode(&interp_bytes(b), &g).is_err(), "{b:?}");
    }
    let mut neg = good.clone();
    neg[..4].copy_from_slice(&(-3i32).to_le_bytes());
    assert!(decode(&neg, &g).is_err());
    // A target past the geometry's morph targets is kept (playback shows target 0).
    let far = decode(&interp_bytes(&[(0, 0, 7, 1.0, 0)]), &g).unwrap();
    assert_eq!(far.interpolators()[0].end_morph_target, 7);

    let Some(root) = rw_corpus::root() else {
        return;
    };
    let e = engine();
    let mut bytes = rw_corpus::read(&root, HAND);
    let at = 0x9c4ac + 12;
    // Interpolator 11's next (its last word) becomes 12.
    let next11 = at + 4 + 20 * 11 + 16;
    bytes[next11..next11 + 4].copy_from_slice(&12i32.to_le_bytes());
    let read = RwFile::read(&bytes, &e).unwrap();
    assert!(read.diagnostics.iter().any(|d| d.invalid));
    let g = &read.file.clump().unwrap().geometries()[0];
    assert!(g.extension.raw(MORPH_PLUGIN_ID).is_some());
    assert!(geometry_morph(g).is_none());
    assert_eq!(read.file.to_bytes(&e).unwrap(), bytes);
    // Playing it does nothing (no typed interpolators).
    let mut f = read.file;
    clump_add_time(f.clump_mut().unwrap(), 1.0).unwrap();
}

/// A stray 0x105 chunk in an atomic (RenderWare writes none) is kept and written back,
/// and attaching twice is an error.
#[test]
fn atomic_chunk_and_double_attach() {
    let e = engine();
    let codec = morph::MorphAtomicCodec;
    let mut ctx = ReadCtx::new(&e);
    let a = atomic();
    let d = codec
        .read(&mut Reader::new(&[1, 2, 3], 0), &a, &mut ctx)
        .unwrap();
    let mut w = Writer::new();
    assert!(codec.write(d.as_ref(), &a, &mut w).unwrap());
    assert_eq!(w.into_bytes(), [1, 2, 3]);
    let mut e2 = Engine::init();
    morph::attach(&mut e2).unwrap();
    assert!(morph::attach(&mut e2).is_err());
    // The playback state writes no chunk at all.
    let mut g = synthetic(2);
    geometry_create_interpolators(&mut g, 1).unwrap();
    geometry_set_interpolator(&mut g, 0, 0, 1, 1.0).unwrap();
    let mut played = atomic();
    atomic_add_time(&mut played, &g, 0.5).unwrap();
    let mut w1 = Writer::new();
    played.write(&e, &mut w1).unwrap();
    let mut w2 = Writer::new();
    atomic().write(&e, &mut w2).unwrap();
    assert_eq!(w1.into_bytes(), w2.into_bytes());
}

proptest::proptest! {
    /// R-MO-10: for any length (blocks of four and the remainder) and any t, every output
    /// float is exactly `s + (e − s)·t` computed one float at a time.
    #[test]
    fn morph_vertices_matches_the_scalar_rule(
        data in proptest::collection::vec(
            (-1e4f32..1e4, -1e4f32..1e4, -1e4f32..1e4, -1e4f32..1e4, -1e4f32..1e4, -1e4f32..1e4),
            0..40,
        ),
        t in -2.0f32..3.0,
    ) {
        let s: Vec<V3d> = data.iter().map(|d| V3d::new(d.0, d.1, d.2)).collect();
        let e: Vec<V3d> = data.iter().map(|d| V3d::new(d.3, d.4, d.5)).collect();
        let mut out = vec![V3d::ZERO; s.len()];
        morph_vertices(&s, &e, t, &mut out).unwrap();
        for ((o, a), b) in out.iter().zip(&s).zip(&e) {
            let f = |x: f32, y: f32| x + (y - x) * t;
            proptest::prop_assert_eq!(o.to_array(), [f(a.x, b.x), f(a.y, b.y), f(a.z, b.z)]);
        }
    }
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]

    /// Random bytes into the 0x105 codec: an error or a checked model, never a panic; a
    /// decoded model's `next` indices and durations are valid and it re-encodes to the
    /// bytes it came from.
    #[test]
    fn random_morph_payloads_never_panic(bytes in proptest::collection::vec(proptest::prelude::any::<u8>(), 0..120)) {
        let g = synthetic(3);
        let e = engine();
        let mut ctx = ReadCtx::new(&e);
        let mut r = Reader::new(&bytes, 0);
        if let Ok(d) = MorphGeometryCodec.read(&mut r, &g, &mut ctx) {
            let m = d.as_any().downcast_ref::<MorphGeometry>().unwrap();
            let n = m.interpolators().len();
            for ip in m.interpolators() {
                proptest::prop_assert!(ip.next < n && ip.time > 0.0 && ip.time.is_finite());
            }
            let consumed = bytes.len() - r.remaining();
            proptest::prop_assert_eq!(stream(m), bytes[..consumed].to_vec());
        }
    }

    /// hand.dff with random bytes of its 0x105 payload overwritten: the file reads, writes
    /// back byte-identical (typed or kept raw), and a second of playback never panics or
    /// hangs.
    #[test]
    fn damaged_hand_morph_chunks_round_trip(edits in proptest::collection::vec((0usize..244, proptest::prelude::any::<u8>()), 1..6)) {
        let Some(root) = rw_corpus::root() else {
            return Ok(());
        };
        let e = engine();
        let mut bytes = rw_corpus::read(&root, HAND);
        for (at, b) in edits {
            bytes[0x9c4ac + 12 + at] = b;
        }
        let read = RwFile::read(&bytes, &e).unwrap();
        proptest::prop_assert_eq!(read.file.to_bytes(&e).unwrap(), bytes.clone());
        let mut f = read.file;
        let c = f.clump_mut().unwrap();
        let _ = clump_add_time(c, 1.0);
        let ip = c.atomics[0].interpolator;
        let _ = interpolated_vertices(&c.geometries()[0], &ip);
        let _ = c.atomic_bounding_sphere(0);
    }
}

/// R-MO-2: a geometry with one morph target cannot morph — an interpolator can only name
/// target 0 (target 1 is refused), and its shape is target 0 whatever the time.
#[test]
fn r_mo_2_single_target_cannot_morph() {
    let mut g = synthetic(1);
    geometry_create_interpolators(&mut g, 1).unwrap();
    assert!(geometry_set_interpolator(&mut g, 0, 0, 1, 1.0).is_err());
    geometry_set_interpolator(&mut g, 0, 0, 0, 1.0).unwrap();
    let mut a = atomic();
    atomic_add_time(&mut a, &g, 0.7).unwrap();
    let shape = interpolated_vertices(&g, &a.interpolator).unwrap();
    assert_eq!(shape.positions, g.morph_targets[0].vertices);
}

/// A zero scale in the core RpInterpolator gives fraction 0 (no division by zero): the shape
/// is the start target.
#[test]
fn zero_scale_gives_the_start_target() {
    let g = synthetic(3);
    let mut ip = Interpolator {
        start_morph_target: 1,
        end_morph_target: 2,
        scale: 0.0,
        ..Interpolator::default()
    };
    ip.set_value(0.5);
    assert_eq!(ip.position, 0.0);
    let shape = interpolated_vertices(&g, &ip).unwrap();
    assert_eq!(shape.positions[0], V3d::new(1.0, 2.0, 3.0));
}

/// Pre-3.4 clumps carry each geometry inside its atomic: the clump functions play it there
/// and put it back; `RpMorphAtomicGetInterpolator` goes through the atomic's geometry.
#[test]
fn inline_geometry_atomics_play() {
    let mut g = synthetic(2);
    geometry_create_interpolators(&mut g, 1).unwrap();
    geometry_set_interpolator(&mut g, 0, 0, 1, 2.0).unwrap();
    let mut c = Clump::new(LibraryId::DEFAULT);
    let mut a = atomic();
    a.inline_geometry = Some(g);
    c.atomics.push(a);
    clump_atomic_add_time(&mut c, 0, 0.5).unwrap();
    assert!(c.atomics[0].inline_geometry.is_some());
    assert!(near(c.atomics[0].interpolator.position, 0.25));
    assert_eq!(clump_atomic_get_interpolator(&c, 0, 0).unwrap().time, 2.0);
    assert!(clump_atomic_get_interpolator(&c, 0, 1).is_none());
    assert!(
        clump_atomic_add_time(&mut c, 1, 0.5).is_err(),
        "no atomic 1"
    );
    c.atomics[0].inline_geometry = None;
    c.atomics[0].geometry = 4;
    assert!(
        clump_atomic_add_time(&mut c, 0, 0.5).is_err(),
        "no geometry 4"
    );
}
