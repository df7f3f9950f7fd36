//! Real files (the rw-corpus): every 0x11D chunk decodes typed and writes back byte for
//! byte; collision worlds and clumps (collis1–3, dungeon, lavawrld, lightmap, uvanim) and
//! the picking clump answer queries exactly as brute force over the RtIntersection
//! functions; our rebuilt trees agree with the SDK's.

mod common;

use std::collections::BTreeMap;
use std::ops::ControlFlow;

use common::{query_in, Rng};
use rw_core::clump::Clump;
use rw_core::geometry::Geometry;
use rw_core::plugin::ExtData;
use rw_core::types::{BBox, V3d};
use rw_core::world::World;
use rw_core::world_walk::{SectorId, WorldWalk};
use rw_core::{Engine, RwFile};
use rw_world::collision::{
    self, clump_atomic_for_all_intersections, clump_world_atomics, geometry_for_all_intersections,
    CollisionData, CollisionWorld, Intersection,
};
use rw_world::intersection::{
    bbox_triangle, line_sphere, line_sphere_distance, line_triangle, sphere_triangle,
};
use rw_world::pick::{pick_atomic_on_line_by_triangles, world_pick_atomic_on_line, PickOptions};

fn engine() -> Engine {
    let mut e = Engine::default();
    collision::attach(&mut e).unwrap();
    e
}

fn count_11d(bytes: &[u8]) -> usize {
    bytes
        .windows(4)
        .filter(|w| *w == 0x11Du32.to_le_bytes())
        .count()
}

/// Every corpus file: with RpCollision attached it still round-trips byte-identical, and
/// every collision chunk is decoded typed (none kept raw, no diagnostics).
#[test]
fn corpus_collision_chunks_decode_typed_and_round_trip_byte_exact() {
    let Some(root) = rw_corpus::root() else {
        return;
    };
    let e = engine();
    let mut typed_total = 0;
    for p in rw_corpus::files(&root) {
        let bytes = std::fs::read(&p).unwrap();
        let read = RwFile::read(&bytes, &e).unwrap_or_else(|err| panic!("{}: {err}", p.display()));
        assert_eq!(read.file.to_bytes(&e).unwrap(), bytes, "{}", p.display());
        let mut typed = 0;
        let mut raw = 0;
        let mut visit = |ext: &rw_core::plugin::Extension| {
            for en in ext.entries.iter().filter(|en| en.plugin_id == 0x11D) {
                match en.data {
                    ExtData::Typed(_) => typed += 1,
                    ExtData::Raw(_) => raw += 1,
                }
            }
        };
        if let Some(w) = read.file.world() {
            for s in w.world_sectors() {
                visit(&s.extension);
            }
        }
        if let Some(c) = read.file.clump() {
            for g in c.geometries() {
                visit(&g.extension);
            }
        }
        assert_eq!(
            raw,
            0,
            "{}: collision chunks kept raw: {:?}",
            p.display(),
            read.diagnostics
        );
        if count_11d(&bytes) == 0 {
            assert_eq!(typed, 0);
        }
        typed_total += typed;
    }
    assert!(typed_total >= 7, "collision chunks decoded: {typed_total}");
}

fn load(rel: &str) -> Option<RwFile> {
    let root = rw_corpus::root()?;
    let bytes = rw_corpus::read(&root, rel);
    Some(RwFile::read(&bytes, &engine()).unwrap().file)
}

const WORLDS: [&str; 7] = [
    "rwsdk37/examples/collis1/models/world.bsp",
    "rwsdk37/examples/collis2/models/world.bsp",
    "rwsdk37/viewers/wrldview/models/dungeon.bsp",
    "rwsdk37/examples/uvanim/models/lavawrld.bsp",
    "rwsdk37/examples/lightmap/models/example.bsp",
    "rwsdk37/examples/uvanim/models/tunnelbb.bsp",
    "rwsdk37/examples/uvanim/models/wormhole.bsp",
];

fn brute_tri(v: [V3d; 3], q: &Intersection) -> Option<f32> {
    match q {
        Intersection::Line(l) => line_triangle(l.start, l.delta(), v[0], v[1], v[2]),
        Intersection::Sphere(s) => {
            sphere_triangle(s, v[0], v[1], v[2]).map(|h| h.distance / s.radius)
        }
        Intersection::Box(b) => bbox_triangle(b, v[0], v[1], v[2]).then_some(0.0),
        _ => unreachable!(),
    }
}

fn brute_world(w: &World, q: &Intersection) -> BTreeMap<(SectorId, usize), f32> {
    let walk = WorldWalk::new(w);
    let mut out = BTreeMap::new();
    for (si, s) in walk.sectors().iter().enumerate() {
        if !collision::world_sector_query_data(s) {
            continue;
        }
        for (i, t) in collision::sector_triangles(s).iter().enumerate() {
            let v = t.map(|k| s.vertices[usize::from(k)]);
            if let Some(d) = brute_tri(v, q) {
                out.insert((SectorId(si as u32), i), d);
            }
        }
    }
    out
}

fn world_result(cw: &CollisionWorld<'_>, q: &Intersection) -> BTreeMap<(SectorId, usize), f32> {
    let mut got = BTreeMap::new();
    cw.for_all_intersections(q, |s, t, d| {
        assert!(got.insert((s, t.index), d).is_none(), "reported twice");
        ControlFlow::Continue(())
    })
    .unwrap();
    got
}

fn assert_same<K: Ord + std::fmt::Debug>(a: &BTreeMap<K, f32>, b: &BTreeMap<K, f32>, what: &str) {
    assert_eq!(
        a.keys().collect::<Vec<_>>(),
        b.keys().collect::<Vec<_>>(),
        "{what}"
    );
    for (k, x) in a {
        assert!((x - b[k]).abs() <= 1e-5, "{what}: {k:?}: {x} vs {}", b[k]);
    }
}

/// The corpus worlds: every sector with triangles has a valid SDK tree; 1,500 random LINE,
/// SPHERE and BOX queries per world equal brute force; the same after rebuilding the trees
/// with rwkit's builder.
#[test]
fn corpus_worlds_answer_as_brute_force_with_sdk_and_rebuilt_trees() {
    for rel in WORLDS {
        let Some(f) = load(rel) else { return };
        let w = f.world().unwrap();
        for s in w.world_sectors() {
            if s.triangle_count() > 0 {
                let t = collision::tree_of(&s.extension)
                    .unwrap_or_else(|| panic!("{rel}: sector without tree"));
                t.validate().unwrap();
                assert_eq!(usize::from(t.num_entries), s.triangle_count());
            }
        }
        let mut rebuilt = w.clone();
        collision::world_build_data(&mut rebuilt).unwrap();
        let cw = CollisionWorld::new(w);
        let cw2 = CollisionWorld::new(&rebuilt);
        let mut rng = Rng(0x5EED);
        let mut hits = 0;
        for k in 0..1500 {
            let q = query_in(&mut rng, &w.bounding_box(), k);
            let want = brute_world(w, &q);
            hits += want.len();
            assert_same(
                &world_result(&cw, &q),
                &want,
                &format!("{rel} SDK tree, query {k} {q:?}"),
            );
            assert_same(
                &world_result(&cw2, &q),
                &want,
                &format!("{rel} rebuilt, query {k}"),
            );
        }
        assert!(hits > 100, "{rel}: only {hits} hits");
    }
}

fn geometry_result(g: &Geometry, q: &Intersection) -> BTreeMap<usize, f32> {
    let mut out = BTreeMap::new();
    geometry_for_all_intersections(g, q, |t, d| {
        assert!(out.insert(t.index, d).is_none());
        ControlFlow::Continue(())
    })
    .unwrap();
    out
}

/// collis3's bowlc.dff and spinnerc.dff carry SDK geometry trees; bowl.dff / spinner.dff
/// do not. With the SDK tree, with our tree and without a tree the answers are identical,
/// and building on the plain file reproduces the same triangle counts.
#[test]
fn corpus_collis3_geometries_tree_equals_brute_force() {
    for (with, plain) in [("bowlc", "bowl"), ("spinnerc", "spinner")] {
        let Some(fc) = load(&format!("rwsdk37/examples/collis3/models/{with}.dff")) else {
            return;
        };
        let fp = load(&format!("rwsdk37/examples/collis3/models/{plain}.dff")).unwrap();
        let gc = fc.clump().unwrap().geometries()[0].clone();
        let gp = fp.clump().unwrap().geometries()[0].clone();
        assert!(collision::geometry_query_data(&gc), "{with} has data");
        assert!(!collision::geometry_query_data(&gp), "{plain} has none");
        let d = gc.extension.get::<CollisionData>().unwrap();
        assert!(d.engine_version >= 0x36001 && !d.legacy);
        let mut none = gc.clone();
        collision::geometry_destroy_data(&mut none);
        let mut ours = gc.clone();
        collision::geometry_build_data(&mut ours).unwrap();
        let b = BBox::calculate(&gc.morph_targets[0].vertices).unwrap();
        let mut rng = Rng(3);
        for k in 0..1500 {
            let q = query_in(&mut rng, &b, k);
            let want = geometry_result(&none, &q);
            assert_same(
                &geometry_result(&gc, &q),
                &want,
                &format!("{with} SDK tree {k}"),
            );
            assert_same(
                &geometry_result(&ours, &q),
                &want,
                &format!("{with} our tree {k}"),
            );
        }
        // The plain file's geometry builds and writes a 0x11D chunk.
        let mut gp2 = gp.clone();
        assert!(collision::geometry_build_data(&mut gp2).unwrap());
        assert_eq!(
            collision::tree_of(&gp2.extension).unwrap().num_entries as usize,
            gp.triangles.len()
        );
    }
}

/// picking/models/clump.dff: sphere picks equal the brute-force minimum centre projection
/// over the flagged atomics' spheres; triangle picks equal the brute-force minimum over all
/// atomics' triangles (in world space through their LTMs).
#[test]
fn corpus_picking_clump_picks_as_brute_force() {
    let Some(f) = load("rwsdk37/examples/picking/models/clump.dff") else {
        return;
    };
    let mut clump: Clump = f.clump().unwrap().clone();
    let atomics = clump_world_atomics(&mut clump);
    assert!(atomics.len() > 1, "the picking clump has several atomics");
    let mut bbox = BBox::initialize(atomics[0].sphere.center);
    for a in &atomics {
        bbox.add_point(a.sphere.center + V3d::splat(a.sphere.radius));
        bbox.add_point(a.sphere.center - V3d::splat(a.sphere.radius));
    }
    let world = World::new(bbox);
    let walk = WorldWalk::new(&world);
    let mut rng = Rng(77);
    let mut picked = 0;
    for _ in 0..400 {
        let q = query_in(&mut rng, &bbox, 0);
        let Intersection::Line(l) = q else {
            unreachable!()
        };
        let want = atomics
            .iter()
            .enumerate()
            .filter(|(_, a)| a.flags & 1 != 0 && line_sphere(l.start, l.delta(), &a.sphere))
            .map(|(i, a)| (i, line_sphere_distance(l.start, l.delta(), &a.sphere)))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        let got = world_pick_atomic_on_line(&walk, &atomics, &l, PickOptions::default()).unwrap();
        assert_eq!(got, want);
        // Triangles, brute force in world space.
        let mut best: Option<(usize, f32)> = None;
        for (i, wa) in atomics.iter().enumerate() {
            if wa.flags & 1 == 0 || !line_sphere(l.start, l.delta(), &wa.sphere) {
                continue;
            }
            let frame = rw_core::frame::FrameId(clump.atomics[i].frame as u32);
            let ltm = clump.frames.get_ltm(frame).unwrap();
            let g = clump.atomic_geometry(i).unwrap();
            for t in &g.triangles {
                let v = t
                    .vertices
                    .map(|k| ltm.transform_point(g.morph_targets[0].vertices[usize::from(k)]));
                if let Some(d) = line_triangle(l.start, l.delta(), v[0], v[1], v[2]) {
                    if best.is_none_or(|b| d < b.1) {
                        best = Some((i, d));
                    }
                }
            }
        }
        let clump_ref = std::cell::RefCell::new(clump.clone());
        let got = pick_atomic_on_line_by_triangles(&walk, &atomics, &l, |i, l| {
            let mut m: Option<f32> = None;
            clump_atomic_for_all_intersections(
                &mut clump_ref.borrow_mut(),
                i,
                &Intersection::Line(*l),
                |_, d| {
                    m = Some(m.map_or(d, |x| x.min(d)));
                    ControlFlow::Continue(())
                },
            )?;
            Ok(m)
        })
        .unwrap();
        assert_eq!(got.map(|g| g.0), best.map(|b| b.0));
        if let (Some(a), Some(b)) = (got, best) {
            assert!((a.1 - b.1).abs() <= 1e-4, "{a:?} vs {b:?}");
            picked += 1;
        }
    }
    assert!(picked > 10, "only {picked} triangle picks");
}

/// Hostile input: 3,000 random mutations of the bytes inside real 0x11D chunks (collis2's
/// world, spinnerc.dff) never panic or hang; whatever reads writes back, and queries on it
/// never panic.
#[test]
fn corpus_collision_chunk_mutations_never_panic() {
    let e = engine();
    for rel in [
        "rwsdk37/examples/collis2/models/world.bsp",
        "rwsdk37/examples/collis3/models/spinnerc.dff",
    ] {
        let Some(root) = rw_corpus::root() else {
            return;
        };
        let bytes = rw_corpus::read(&root, rel);
        let starts: Vec<usize> = bytes
            .windows(4)
            .enumerate()
            .filter(|(_, w)| *w == 0x11Du32.to_le_bytes())
            .map(|(i, _)| i)
            .collect();
        assert!(!starts.is_empty());
        let mut rng = Rng(0xBAD);
        for _ in 0..1500 {
            let mut b = bytes.clone();
            let at = starts[(rng.next() % starts.len() as u64) as usize];
            let size = u32::from_le_bytes(b[at + 4..at + 8].try_into().unwrap()) as usize;
            for _ in 0..1 + rng.next() % 4 {
                let k = at + 12 + (rng.next() as usize) % size.max(1);
                if k < b.len() {
                    b[k] = match rng.next() % 3 {
                        0 => rng.next() as u8,
                        1 => 0xFF,
                        _ => 0,
                    };
                }
            }
            let Ok(read) = RwFile::read(&b, &e) else {
                continue;
            };
            let out = read.file.to_bytes(&e).expect("what reads, writes");
            assert!(RwFile::read(&out, &e).is_ok());
            if let Some(w) = read.file.world() {
                let cw = CollisionWorld::new(w);
                let bb = w.bounding_box();
                for k in 0..3 {
                    let q = query_in(&mut rng, &bb, k);
                    let _ = cw.for_all_intersections(&q, |_, _, _| ControlFlow::Continue(()));
                }
            }
            if let Some(c) = read.file.clump() {
                for g in c.geometries() {
                    if let Some(bb) = BBox::calculate(&g.morph_targets[0].vertices) {
                        for k in 0..3 {
                            let q = query_in(&mut rng, &bb, k);
                            let _ = geometry_for_all_intersections(g, &q, |_, _| {
                                ControlFlow::Continue(())
                            });
                        }
                    }
                }
            }
        }
    }
}
