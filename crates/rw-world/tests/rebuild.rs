//! Issue 6: "rebuilding a world from its own triangles gives a world that answers every
//! query the same way". Each corpus world's triangles go through RtWorldImport
//! (`generate_coll_trees` on, so RpCollision data is built as RW's importer does); random
//! LINE, SPHERE and BOX queries on the rebuilt world, mapped back to the import triangle each
//! hit triangle came from (`SectorSource::tri_source`, a split triangle's pieces to their
//! source), hit exactly the source triangles brute force finds, at the same distances.

mod common;

use std::collections::BTreeMap;
use std::ops::ControlFlow;

use common::{query_in, Rng};
use rw_core::types::V3d;
use rw_core::{Engine, RwFile};
use rw_world::collision::{self, CollisionWorld, Intersection};
use rw_world::intersection::{bbox_triangle, line_triangle, sphere_triangle};
use rw_world::worldimport::{build_world, input, BuildOptions, ImportParams, ImportWorld};

const WORLDS: [&str; 4] = [
    "rwsdk37/examples/collis1/models/world.bsp",
    "rwsdk37/examples/collis2/models/world.bsp",
    "rwsdk37/viewers/wrldview/models/dungeon.bsp",
    "rwsdk37/examples/lightmap/models/example.bsp",
];

fn hit(v: [V3d; 3], q: &Intersection) -> Option<f32> {
    match q {
        Intersection::Line(l) => line_triangle(l.start, l.delta(), v[0], v[1], v[2]),
        Intersection::Sphere(s) => {
            sphere_triangle(s, v[0], v[1], v[2]).map(|h| h.distance / s.radius)
        }
        Intersection::Box(b) => bbox_triangle(b, v[0], v[1], v[2]).then_some(0.0),
        _ => unreachable!(),
    }
}

/// Brute force over the import triangles: source index → distance.
fn brute(imp: &ImportWorld, q: &Intersection) -> BTreeMap<u32, f32> {
    let mut out = BTreeMap::new();
    for (i, t) in imp.triangles.iter().enumerate() {
        let v = t.vert_index.map(|k| imp.vertices[k as usize].position);
        if let Some(d) = hit(v, q) {
            out.insert(i as u32, d);
        }
    }
    out
}

#[test]
fn rebuilt_corpus_worlds_answer_every_query_the_same_way() {
    let Some(root) = rw_corpus::root() else {
        return;
    };
    for rel in WORLDS {
        let bytes = rw_corpus::read(&root, rel);
        let mut e = Engine::default();
        collision::attach(&mut e).unwrap();
        let f = RwFile::read(&bytes, &e).unwrap().file;
        let original = f.world().unwrap();
        let imp = input::from_world(original);
        let params = ImportParams {
            generate_coll_trees: true,
            ..ImportParams::default()
        };
        let built = build_world(&imp, &params, BuildOptions::default()).unwrap();
        assert!(
            collision::world_query_data(&built.world),
            "{rel}: generate_coll_trees builds collision data"
        );
        let cw = CollisionWorld::new(&built.world);
        let mut rng = Rng(0xC0FFEE);
        let mut hits = 0;
        for k in 0..900 {
            let q = query_in(&mut rng, &original.bounding_box(), k);
            let want = brute(&imp, &q);
            hits += want.len();
            let mut got: BTreeMap<u32, f32> = BTreeMap::new();
            cw.for_all_intersections(&q, |s, t, d| {
                let src = built.sources[s.0 as usize].tri_source[t.index];
                // A split triangle's pieces report their source once per piece hit: the
                // nearest distance stands for the source.
                let e = got.entry(src).or_insert(d);
                *e = e.min(d);
                ControlFlow::Continue(())
            })
            .unwrap();
            assert_eq!(
                got.keys().collect::<Vec<_>>(),
                want.keys().collect::<Vec<_>>(),
                "{rel}: query {k} {q:?}"
            );
            // A line's parameter is the same on every piece; a sphere's distance uses the
            // piece's own first vertex and normal, and a thin piece cut from a big triangle
            // has a normal a little off the source's (seen: 2e-4 on dungeon.bsp).
            let tol = if matches!(q, Intersection::Line(_)) {
                1e-4
            } else {
                2e-3
            };
            for (i, d) in &want {
                assert!(
                    (got[i] - d).abs() <= tol,
                    "{rel}: query {k} {q:?} triangle {i}: {} vs {d}",
                    got[i]
                );
            }
        }
        assert!(hits > 100, "{rel}: only {hits} hits");
    }
}
