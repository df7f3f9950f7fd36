//! RpCollision acceptance tests (spec ch27-29 §3.1–3.11, §3.13, §4.2–4.3; §7 T7–T20) and
//! hostile input. Expected values are the spec's literals or brute force over the
//! RtIntersection functions (never the tree code under test).

mod common;

use std::collections::BTreeMap;
use std::ops::ControlFlow;

use common::{
    assert_close, assert_v3_close, cube_geometry, geometry_of, ground_world, t13_world, Rng,
};
use rw_core::atomic::{Interpolator, COLLISION_TEST};
use rw_core::types::{BBox, RwMatrix, Sphere, V3d};
use rw_core::world::World;
use rw_core::world_walk::{SectorId, WorldWalk};
use rw_core::{Engine, RwFile};
use rw_world::collision::{
    self, atomic_for_all_intersections, geometry_for_all_intersections,
    world_for_all_atomic_intersections, world_for_all_intersections,
    world_for_all_world_sector_intersections, AtomicRef, CollisionData, CollisionError,
    CollisionWorld, Intersection, Line, WorldAtomic,
};
use rw_world::intersection::{bbox_triangle, line_triangle, sphere_triangle};
use rw_world::simple_bsp::build_world;

const GO: ControlFlow<()> = ControlFlow::Continue(());

fn line(a: [f32; 3], b: [f32; 3]) -> Intersection {
    Intersection::Line(Line::new(V3d::from(a), V3d::from(b)))
}

/// (sector, index, distance, normal, vertices) of every world callback, in order.
type WorldHit = (SectorId, usize, f32, V3d, [V3d; 3]);

fn world_hits(w: &World, p: &Intersection) -> Vec<WorldHit> {
    let mut out = Vec::new();
    world_for_all_intersections(w, p, |s, t, d| {
        assert_eq!(t.point, t.vertices[0], "point == vertices[0]");
        out.push((s, t.index, d, t.normal, t.vertices));
        GO
    })
    .unwrap();
    out
}

fn engine() -> Engine {
    let mut e = Engine::default();
    collision::attach(&mut e).unwrap();
    e
}

/// T7 (R-WT-2,5,6, R-SPACE-1): one front-face hit with its sector and triangle; the reversed
/// line hits nothing.
#[test]
fn t7_r_wt_2_5_6_world_line_query() {
    let mut w = ground_world();
    collision::world_build_data(&mut w).unwrap();
    assert!(WorldWalk::new(&w).sectors().len() >= 2);
    let hits = world_hits(&w, &line([10.0, 50.0, 23.0], [10.0, -50.0, 23.0]));
    assert_eq!(hits.len(), 1);
    let (s, i, d, n, v) = hits[0];
    assert_close(d, 0.5, "distance");
    assert_v3_close(n, V3d::Y, "normal");
    let walk = WorldWalk::new(&w);
    let sector = walk.sector(s);
    let (tri, _) = sector.triangle(i).unwrap();
    let want = tri.map(|k| sector.vertices[usize::from(k)]);
    assert_eq!(v, want, "triangles[index] of the reported sector");
    // The hit point (10, 0, 23) lies inside that triangle (x + z ≤ 50 in quad (0..50)²).
    assert!(v.iter().all(|p| p.x >= 0.0 && p.z >= 0.0));
    assert!(world_hits(&w, &line([10.0, -50.0, 23.0], [10.0, 50.0, 23.0])).is_empty());
}

/// T8 (R-WT-1, R-CD-1, R-CB-2): no data → nothing; build, rebuild, destroy, query.
#[test]
fn t8_r_wt_1_r_cd_1_build_query_destroy() {
    let q = line([10.0, 50.0, 23.0], [10.0, -50.0, 23.0]);
    let mut w = ground_world();
    assert!(!collision::world_query_data(&w));
    assert_eq!(world_hits(&w, &q).len(), 0);
    collision::world_build_data(&mut w).unwrap();
    assert_eq!(world_hits(&w, &q).len(), 1);
    assert!(collision::world_query_data(&w));
    collision::world_build_data(&mut w).unwrap();
    assert_eq!(world_hits(&w, &q).len(), 1, "rebuild replaces");
    let entries: usize = w
        .world_sectors()
        .iter()
        .map(|s| {
            s.extension
                .entries
                .iter()
                .filter(|e| e.plugin_id == 0x11D)
                .count()
        })
        .sum();
    assert_eq!(
        entries,
        w.world_sectors()
            .iter()
            .filter(|s| s.triangle_count() > 0)
            .count()
    );
    collision::world_destroy_data(&mut w);
    assert_eq!(world_hits(&w, &q).len(), 0);
    assert!(!collision::world_query_data(&w));
    collision::world_destroy_data(&mut w); // no-op success
                                           // Partial data: only sectors with data are searched (A6).
    collision::world_build_data(&mut w).unwrap();
    let hit_sector = world_hits(&w, &q)[0].0;
    let mut sectors = w.root.world_sectors_mut();
    collision::world_sector_destroy_data(sectors[hit_sector.index()]);
    assert!(collision::world_query_data(&w));
    assert_eq!(world_hits(&w, &q).len(), 0);
    let cw = CollisionWorld::new(&w);
    let mut n = 0;
    cw.for_all_intersections_brute_force_missing(&q, |_, _, _| {
        n += 1;
        GO
    })
    .unwrap();
    assert_eq!(n, 1, "brute_force_missing tests the sector without data");
}

fn planes_world() -> World {
    let tris: Vec<[V3d; 3]> = (1..=5)
        .map(|k| {
            let y = 10.0 * k as f32;
            [
                V3d::new(-10.0, y, -10.0),
                V3d::new(-10.0, y, 10.0),
                V3d::new(10.0, y, -10.0),
            ]
        })
        .collect();
    let mut w = build_world(&tris, 1, None);
    collision::world_build_data(&mut w).unwrap();
    w
}

/// T9 (R-CB-1,2, R-WT-4): a callback returning Break is called once; one continuing sees
/// all 5 planes with distances {1/6 … 5/6}.
#[test]
fn t9_r_cb_1_callback_stop_and_all_hits() {
    let w = planes_world();
    let q = line([0.0, 60.0, 0.0], [0.0, 0.0, 0.0]);
    let mut calls = 0;
    world_for_all_intersections(&w, &q, |_, _, _| {
        calls += 1;
        ControlFlow::Break(())
    })
    .unwrap();
    assert_eq!(calls, 1);
    let mut d: Vec<f32> = world_hits(&w, &q).iter().map(|h| h.2).collect();
    assert_eq!(d.len(), 5);
    // R-WT-4: front to back here (one triangle per sector, no overlaps).
    assert!(d.windows(2).all(|p| p[0] <= p[1]), "{d:?}");
    d.sort_by(f32::total_cmp);
    for (k, x) in d.iter().enumerate() {
        assert_close(*x, (k + 1) as f32 / 6.0, "distance");
    }
}

/// T10 (§3.2, R-ST-1, R-WT-2, L5319): sphere distances +0.25 / −0.25; the ATOMIC query equals
/// the sphere query.
#[test]
fn t10_sphere_and_atomic_world_queries() {
    let mut w = ground_world();
    collision::world_build_data(&mut w).unwrap();
    let s = Sphere {
        center: V3d::new(10.0, 0.5, 23.0),
        radius: 2.0,
    };
    let above = world_hits(&w, &Intersection::Sphere(s));
    assert_eq!(above.len(), 1);
    assert_close(above[0].2, 0.25, "above");
    let below = world_hits(
        &w,
        &Intersection::Sphere(Sphere {
            center: V3d::new(10.0, -0.5, 23.0),
            radius: 2.0,
        }),
    );
    assert_eq!(below.len(), 1);
    assert_close(below[0].2, -0.25, "below");
    let atomic = world_hits(
        &w,
        &Intersection::Atomic(AtomicRef {
            sphere: s,
            atomic: None,
        }),
    );
    let key = |h: &Vec<WorldHit>| h.iter().map(|x| (x.0, x.1, x.2)).collect::<Vec<_>>();
    assert_eq!(key(&atomic), key(&above));
    // BOX distances are 0 (§3.2).
    let b = BBox {
        sup: V3d::new(11.0, 1.0, 24.0),
        inf: V3d::new(9.0, -1.0, 22.0),
    };
    let boxed = world_hits(&w, &Intersection::Box(b));
    assert_eq!(boxed.len(), 1);
    assert_eq!(boxed[0].2, 0.0);
}

/// Brute force over the RtIntersection functions: (index → distance).
fn brute(verts: &[V3d], tris: &[[u16; 3]], p: &Intersection) -> BTreeMap<usize, f32> {
    let mut out = BTreeMap::new();
    for (i, t) in tris.iter().enumerate() {
        let v = t.map(|k| verts[usize::from(k)]);
        let d = match p {
            Intersection::Line(l) => line_triangle(l.start, l.delta(), v[0], v[1], v[2]),
            Intersection::Sphere(s) => {
                sphere_triangle(s, v[0], v[1], v[2]).map(|h| h.distance / s.radius)
            }
            Intersection::Box(b) => bbox_triangle(b, v[0], v[1], v[2]).then_some(0.0),
            _ => unreachable!(),
        };
        if let Some(d) = d {
            out.insert(i, d);
        }
    }
    out
}

fn random_query(rng: &mut Rng, k: usize) -> Intersection {
    match k % 3 {
        0 => {
            let a = rng.v3(-10.0, 110.0);
            let b = rng.v3(-10.0, 110.0);
            Intersection::Line(Line::new(a, b))
        }
        1 => Intersection::Sphere(Sphere {
            center: rng.v3(0.0, 100.0),
            radius: rng.range(0.5, 15.0),
        }),
        _ => {
            let c = rng.v3(0.0, 100.0);
            let h = V3d::new(
                rng.range(0.1, 10.0),
                rng.range(0.1, 10.0),
                rng.range(0.1, 10.0),
            );
            Intersection::Box(BBox {
                sup: c + h,
                inf: c - h,
            })
        }
    }
}

fn geometry_result(g: &rw_core::geometry::Geometry, p: &Intersection) -> BTreeMap<usize, f32> {
    let mut out = BTreeMap::new();
    geometry_for_all_intersections(g, p, |t, d| {
        assert!(
            out.insert(t.index, d).is_none(),
            "index {} reported twice",
            t.index
        );
        GO
    })
    .unwrap();
    out
}

fn assert_same(a: &BTreeMap<usize, f32>, b: &BTreeMap<usize, f32>, what: &str) {
    assert_eq!(
        a.keys().collect::<Vec<_>>(),
        b.keys().collect::<Vec<_>>(),
        "{what}"
    );
    for (k, x) in a {
        assert!(
            (x - b[k]).abs() <= 1e-5,
            "{what}: triangle {k}: {x} vs {}",
            b[k]
        );
    }
}

/// T11 (R-GEO-2, R-WT-3, R-CD-5, R-ST-5): 2,000 random triangles, 3,000 random LINE, SPHERE
/// and BOX queries: without data, with data, and brute force give identical sets and
/// distances; the same scene as a world equals brute force over all sector triangles.
#[test]
fn t11_identical_answers_tree_no_tree_brute_force() {
    let mut rng = Rng(0xC0FF_EE11);
    let tris: Vec<[V3d; 3]> = (0..2000)
        .map(|_| {
            let a = rng.v3(0.0, 100.0);
            [a, a + rng.v3(-8.0, 8.0), a + rng.v3(-8.0, 8.0)]
        })
        .collect();
    let plain = geometry_of(&tris);
    let mut with = plain.clone();
    assert!(collision::geometry_build_data(&mut with).unwrap());
    let tree = collision::tree_of(&with.extension).unwrap();
    tree.validate().unwrap();
    let verts = plain.morph_targets[0].vertices.clone();
    let idx: Vec<[u16; 3]> = plain.triangles.iter().map(|t| t.vertices).collect();
    let mut world = build_world(&tris, 100, None);
    collision::world_build_data(&mut world).unwrap();
    let cw = CollisionWorld::new(&world);
    let walk = WorldWalk::new(&world);
    let mut total = 0;
    for k in 0..3000 {
        let q = random_query(&mut rng, k);
        let want = brute(&verts, &idx, &q);
        total += want.len();
        assert_same(
            &geometry_result(&plain, &q),
            &want,
            &format!("no tree, query {k} {q:?}"),
        );
        assert_same(
            &geometry_result(&with, &q),
            &want,
            &format!("tree, query {k} {q:?}"),
        );
        // The world: brute force over every sector's triangles.
        let mut got = BTreeMap::new();
        cw.for_all_intersections(&q, |s, t, d| {
            assert!(got.insert((s, t.index), d).is_none(), "reported twice");
            GO
        })
        .unwrap();
        let mut want_w = BTreeMap::new();
        for (si, s) in walk.sectors().iter().enumerate() {
            let st = collision::sector_triangles(s);
            for (i, d) in brute(&s.vertices, &st, &q) {
                want_w.insert((SectorId(si as u32), i), d);
            }
        }
        assert_eq!(
            got.keys().collect::<Vec<_>>(),
            want_w.keys().collect::<Vec<_>>(),
            "world {k}"
        );
        for (key, d) in &got {
            assert!((d - want_w[key]).abs() <= 1e-5);
        }
        // first_hit = the minimum over all hits.
        if let Intersection::Line(l) = q {
            let first = cw.first_hit(&l).unwrap().map(|h| h.2);
            let min = want_w.values().copied().reduce(f32::min);
            assert_eq!(first, min, "first hit {k}");
        }
    }
    assert!(
        total > 3000,
        "queries must actually hit something ({total})"
    );
}

/// R-GEO-4 / R-WT-4: without a tree, geometry hits come in ascending index order; with a
/// tree, line hits come leaf by leaf front to back (approximately near to far).
#[test]
fn r_geo_4_no_tree_order_is_ascending() {
    let g = cube_geometry();
    let mut order = Vec::new();
    let b = BBox {
        sup: V3d::splat(2.0),
        inf: V3d::splat(-1.0),
    };
    geometry_for_all_intersections(&g, &Intersection::Box(b), |t, _| {
        order.push(t.index);
        GO
    })
    .unwrap();
    assert_eq!(order, (0..12).collect::<Vec<_>>());
}

/// T12 (R-CB-6,7): unsupported types and degenerate lines → an error and no callbacks.
#[test]
fn t12_r_cb_6_7_unsupported_primitives() {
    let mut w = ground_world();
    collision::world_build_data(&mut w).unwrap();
    let mut g = cube_geometry();
    collision::geometry_build_data(&mut g).unwrap();
    let point = Intersection::Point(V3d::ZERO);
    let b = Intersection::Box(BBox {
        sup: V3d::ONE,
        inf: V3d::ZERO,
    });
    let degenerate = line([1.0, 1.0, 1.0], [1.0, 1.0, 1.0]);
    let fail = |_: SectorId, _: &collision::CollisionTriangle, _: f32| -> ControlFlow<()> {
        panic!("no callback expected")
    };
    let gfail =
        |_: &collision::CollisionTriangle, _: f32| -> ControlFlow<()> { panic!("no callback") };
    assert!(matches!(
        world_for_all_intersections(&w, &point, fail),
        Err(CollisionError::Unsupported { .. })
    ));
    assert!(matches!(
        geometry_for_all_intersections(&g, &point, gfail),
        Err(CollisionError::Unsupported { .. })
    ));
    let id = RwMatrix::IDENTITY;
    let ip = Interpolator::default();
    assert!(matches!(
        atomic_for_all_intersections(&g, &id, &ip, &point, gfail),
        Err(CollisionError::Unsupported { .. })
    ));
    assert!(matches!(
        atomic_for_all_intersections(&g, &id, &ip, &b, gfail),
        Err(CollisionError::Unsupported { .. })
    ));
    assert!(matches!(
        world_for_all_intersections(&w, &degenerate, fail),
        Err(CollisionError::DegenerateLine(_))
    ));
    assert!(matches!(
        geometry_for_all_intersections(&g, &degenerate, gfail),
        Err(CollisionError::DegenerateLine(_))
    ));
    let walk = WorldWalk::new(&w);
    assert!(world_for_all_world_sector_intersections(&walk, &degenerate, |_| panic!()).is_err());
    assert!(
        world_for_all_atomic_intersections(&walk, &[], &degenerate, |_, _, _| panic!()).is_err()
    );
}

fn sector_ids(walk: &WorldWalk<'_>, p: &Intersection) -> Vec<u32> {
    let mut v = Vec::new();
    world_for_all_world_sector_intersections(walk, p, |s| {
        v.push(s.0);
        GO
    })
    .unwrap();
    v
}

/// T13 (R-WS-1,2): world-sector intersections by point, box, line (both ways), sphere.
#[test]
fn t13_r_ws_1_2_world_sector_intersections() {
    let w = t13_world();
    let walk = WorldWalk::new(&w);
    let (l, r) = (0, 1);
    assert_eq!(
        sector_ids(&walk, &Intersection::Point(V3d::new(-5.0, 0.0, 5.0))),
        vec![l]
    );
    let b = BBox {
        sup: V3d::splat(1.0),
        inf: V3d::splat(-1.0),
    };
    assert_eq!(sector_ids(&walk, &Intersection::Box(b)), vec![l, r]);
    assert_eq!(
        sector_ids(&walk, &line([-50.0, 1.0, 0.0], [50.0, 1.0, 0.0])),
        vec![l, r]
    );
    assert_eq!(
        sector_ids(&walk, &line([50.0, 1.0, 0.0], [-50.0, 1.0, 0.0])),
        vec![r, l]
    );
    let s = Sphere {
        center: V3d::new(-1.5, 21.5, 0.0),
        radius: 2.0,
    };
    assert_eq!(sector_ids(&walk, &Intersection::Sphere(s)), vec![l]);
    let a = AtomicRef {
        sphere: s,
        atomic: None,
    };
    assert_eq!(sector_ids(&walk, &Intersection::Atomic(a)), vec![l]);
    // R-WS-3: no collision data needed (none was built). Break stops after one.
    let mut n = 0;
    world_for_all_world_sector_intersections(&walk, &Intersection::Box(b), |_| {
        n += 1;
        ControlFlow::Break(())
    })
    .unwrap();
    assert_eq!(n, 1);
}

fn atomic_hits(
    walk: &WorldWalk<'_>,
    atomics: &[WorldAtomic],
    p: &Intersection,
) -> Vec<(u32, usize, f32)> {
    let mut v = Vec::new();
    world_for_all_atomic_intersections(walk, atomics, p, |s, i, d| {
        v.push((s.0, i, d));
        GO
    })
    .unwrap();
    v
}

fn wa(c: [f32; 3], r: f32, flags: u32) -> WorldAtomic {
    WorldAtomic {
        sphere: Sphere {
            center: V3d::from(c),
            radius: r,
        },
        flags,
    }
}

/// T14 (R-ATOM-1..4, §3.2): atomics along a line: distances, once each with the first
/// sector, unflagged never; clearing a flag takes effect at the next query.
#[test]
fn t14_r_atom_1_4_atomics_along_a_line() {
    let w = t13_world();
    let walk = WorldWalk::new(&w);
    let (a, f, c, d, e) = (0, 1, 2, 3, 4);
    let mut atomics = vec![
        wa([30.0, 1.0, 0.0], 5.0, COLLISION_TEST),
        wa([-12.0, 0.0, 0.0], 5.0, COLLISION_TEST),
        wa([60.0, 10.0, 0.0], 5.0, COLLISION_TEST),
        wa([50.0, 0.0, 0.0], 5.0, 0),
        wa([0.0, 0.0, 0.0], 3.0, COLLISION_TEST),
    ];
    let q = line([-10.0, 0.0, 0.0], [90.0, 0.0, 0.0]);
    let hits = atomic_hits(&walk, &atomics, &q);
    let get = |i: usize| hits.iter().filter(|h| h.1 == i).collect::<Vec<_>>();
    assert_eq!(get(a).len(), 1);
    assert_close(get(a)[0].2, 0.40, "A");
    assert_eq!(get(f).len(), 1);
    assert_close(get(f)[0].2, -0.02, "F starts inside");
    assert_eq!(get(e).len(), 1, "E exactly once");
    assert_close(get(e)[0].2, 0.10, "E");
    assert_eq!(get(e)[0].0, 0, "E with sector L, the first along the line");
    assert!(get(c).is_empty() && get(d).is_empty());
    atomics[a].flags = 0;
    assert!(atomic_hits(&walk, &atomics, &q).iter().all(|h| h.1 != a));
}

/// T15 (R-ATOM-4): sphere, atomic and point queries against atomic spheres.
#[test]
fn t15_r_atom_4_sphere_atomic_point_against_atomics() {
    let w = t13_world();
    let walk = WorldWalk::new(&w);
    let mut atomics = vec![
        wa([3.0, 0.0, 0.0], 2.0, COLLISION_TEST),
        wa([1.5, 0.0, 0.0], 2.0, COLLISION_TEST),
        wa([3.5, 0.0, 0.0], 2.0, COLLISION_TEST),
    ];
    let by_index = |h: Vec<(u32, usize, f32)>| {
        h.into_iter()
            .map(|x| (x.1, x.2))
            .collect::<BTreeMap<_, _>>()
    };
    let s = Sphere {
        center: V3d::ZERO,
        radius: 1.0,
    };
    let got = by_index(atomic_hits(&walk, &atomics, &Intersection::Sphere(s)));
    assert_eq!(got.keys().copied().collect::<Vec<_>>(), vec![0, 1]);
    assert_close(got[&0], 1.0, "X touching");
    assert_close(got[&1], 0.5, "Y");
    atomics.push(wa([0.0, 0.0, 0.0], 1.0, COLLISION_TEST));
    let q = Intersection::Atomic(AtomicRef {
        sphere: atomics[3].sphere,
        atomic: Some(3),
    });
    let got_a = by_index(atomic_hits(&walk, &atomics, &q));
    assert_eq!(got_a, got, "Q never reports itself");
    let got = by_index(atomic_hits(
        &walk,
        &atomics,
        &Intersection::Point(V3d::new(2.0, 0.0, 0.0)),
    ));
    assert_eq!(got.keys().copied().collect::<Vec<_>>(), vec![0, 1, 2]);
    assert_close(got[&0], 0.5, "X");
    assert_close(got[&1], 0.25, "Y");
    assert_close(got[&2], 0.75, "Z");
    // BOX: overlap, distance 0.
    let b = BBox {
        sup: V3d::new(6.0, 1.0, 1.0),
        inf: V3d::new(5.2, -1.0, -1.0),
    };
    let got = by_index(atomic_hits(&walk, &atomics, &Intersection::Box(b)));
    assert_eq!(
        got.keys().copied().collect::<Vec<_>>(),
        vec![2],
        "only Z reaches x = 5.2"
    );
    assert_eq!(got[&2], 0.0);
}

/// T16 (R-GEO-1,2, R-SPACE-2): box queries on the unit cube, with and without data.
#[test]
fn t16_r_geo_1_2_box_on_unit_cube() {
    let plain = cube_geometry();
    let mut with = plain.clone();
    collision::geometry_build_data(&mut with).unwrap();
    for g in [&plain, &with] {
        let inner = Intersection::Box(BBox {
            sup: V3d::splat(0.6),
            inf: V3d::splat(0.4),
        });
        assert!(geometry_result(g, &inner).is_empty());
        let face = Intersection::Box(BBox {
            sup: V3d::new(1.1, 0.6, 0.6),
            inf: V3d::new(0.9, 0.4, 0.4),
        });
        let got = geometry_result(g, &face);
        assert_eq!(
            got.keys().copied().collect::<Vec<_>>(),
            vec![10, 11],
            "the x = 1 face"
        );
        assert!(got.values().all(|&d| d == 0.0));
    }
}

/// T17 (R-SPACE-3, R-AT-1): atomic query with a translated, ×2-scaled frame: object-space
/// results.
#[test]
fn t17_r_space_3_atomic_query_in_object_space() {
    let g = cube_geometry();
    let ltm = RwMatrix::new(
        V3d::X * 2.0,
        V3d::Y * 2.0,
        V3d::Z * 2.0,
        V3d::new(100.0, 0.0, 0.0),
    );
    let ip = Interpolator::default();
    let mut hits = Vec::new();
    atomic_for_all_intersections(
        &g,
        &ltm,
        &ip,
        &line([100.6, 5.0, 1.2], [100.6, -5.0, 1.2]),
        |t, d| {
            hits.push((*t, d));
            GO
        },
    )
    .unwrap();
    assert_eq!(hits.len(), 1);
    let (t, d) = hits[0];
    assert_close(d, 0.3, "line distance");
    assert_v3_close(t.normal, V3d::Y, "normal");
    assert!(t
        .vertices
        .iter()
        .all(|v| v.y == 1.0 && [v.x, v.z].iter().all(|c| *c == 0.0 || *c == 1.0)));
    let mut hits = Vec::new();
    let s = Sphere {
        center: V3d::new(100.6, 2.2, 1.2),
        radius: 2.0,
    };
    atomic_for_all_intersections(&g, &ltm, &ip, &Intersection::Sphere(s), |t, d| {
        hits.push((*t, d));
        GO
    })
    .unwrap();
    let top: Vec<_> = hits
        .iter()
        .filter(|(t, _)| t.index == 6 || t.index == 7)
        .collect();
    assert!(!top.is_empty(), "the top-face triangle is reported");
    for (t, d) in &top {
        if t.normal == V3d::Y {
            assert_close(*d, 0.1, "object radius 1, plane distance 0.1");
        }
    }
    for (t, _) in &hits {
        assert_close(t.normal.length(), 1.0, "unit normal");
    }
}

/// T18 (R-AT-2, R-GEO-1): morphed atomic queries use the interpolated triangles; geometry
/// queries use morph target 0.
#[test]
fn t18_r_at_2_morph_target_interpolation() {
    let tri = [
        V3d::new(0.0, 0.0, 0.0),
        V3d::new(1.0, 0.0, 0.0),
        V3d::new(0.0, 1.0, 0.0),
    ];
    let mut g = geometry_of(&[tri]);
    g.add_morph_targets(1);
    g.morph_targets[1].vertices = tri.iter().map(|v| *v + V3d::Z * 10.0).collect();
    let ip = Interpolator {
        start_morph_target: 0,
        end_morph_target: 1,
        time: 0.5,
        scale: 1.0,
        position: 0.5,
        ..Interpolator::default()
    };
    let q = line([0.2, 0.2, 20.0], [0.2, 0.2, -20.0]);
    let mut d = Vec::new();
    atomic_for_all_intersections(&g, &RwMatrix::IDENTITY, &ip, &q, |_, x| {
        d.push(x);
        GO
    })
    .unwrap();
    assert_eq!(d.len(), 1);
    assert_close(d[0], 0.375, "plane z = 5");
    let got = geometry_result(&g, &q);
    assert_eq!(got.len(), 1);
    assert_close(got[&0], 0.5, "morph target 0");
}

/// Offsets of every chunk of type `ty` in a stream (a flat scan of containers).
fn find_chunks(data: &[u8], ty: u32) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    fn rec(data: &[u8], start: usize, end: usize, ty: u32, out: &mut Vec<(usize, usize)>) {
        let mut at = start;
        while at + 12 <= end {
            let t = u32::from_le_bytes(data[at..at + 4].try_into().unwrap());
            let s = u32::from_le_bytes(data[at + 4..at + 8].try_into().unwrap()) as usize;
            if at + 12 + s > end {
                return;
            }
            if t == ty {
                out.push((at + 12, s));
            } else if [0x10, 0x1A, 0x0F, 0x03, 0x0B, 0x09, 0x0A, 0x14].contains(&t) {
                rec(data, at + 12, at + 12 + s, ty, out);
            }
            at += 12 + s;
        }
    }
    rec(data, 0, data.len(), ty, &mut out);
    out
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(b[at..at + 4].try_into().unwrap())
}

/// T19 (§4.2, R-CD-4): a 200-triangle clump geometry with collision data is written with a
/// 0x11D chunk in the current layout, read back with the same tree and query results; a
/// geometry without data writes no 0x11D chunk.
#[test]
fn t19_stream_current_layout_round_trip() {
    let mut rng = Rng(19);
    let tris: Vec<[V3d; 3]> = (0..200)
        .map(|_| {
            let a = rng.v3(-5.0, 5.0);
            [a, a + rng.v3(-1.0, 1.0), a + rng.v3(-1.0, 1.0)]
        })
        .collect();
    let e = engine();
    let mut clump = rw_core::sample::cube_clump().unwrap();
    let bare = {
        let mut w = rw_core::stream::Writer::new();
        clump.write(&e, &mut w).unwrap();
        w.into_bytes()
    };
    assert!(find_chunks(&bare, 0x11D).is_empty(), "no data, no chunk");
    let mut g = geometry_of(&tris);
    g.materials = clump.geometries()[0].materials.clone();
    g.rebuild_meshes();
    collision::geometry_build_data(&mut g).unwrap();
    clump.geometries_mut()[0] = g.clone();
    let mut w = rw_core::stream::Writer::new();
    clump.write(&e, &mut w).unwrap();
    let bytes = w.into_bytes();
    let chunks = find_chunks(&bytes, 0x11D);
    assert_eq!(chunks.len(), 1);
    let (p, size) = chunks[0];
    assert!(u32_at(&bytes, p) >= 0x36001, "engine version");
    assert_eq!(u32_at(&bytes, p + 4), 0x2C, "COLLTREE");
    assert_eq!(u32_at(&bytes, p + 16), 0x01, "STRUCT");
    let s = p + 28;
    let flags = u32_at(&bytes, s);
    let num_entries = u32_at(&bytes, s + 28) as usize;
    let num_splits = u32_at(&bytes, s + 32) as usize;
    assert_eq!(num_entries, 200);
    let struct_size = 36 + 16 * num_splits + if flags & 1 != 0 { 2 * num_entries } else { 0 };
    assert_eq!(u32_at(&bytes, p + 20) as usize, struct_size);
    assert_eq!(size, 4 + 12 + 12 + struct_size);
    // Leaves cover [0, 200) exactly once; the map is a permutation (independent decoding).
    let mut cover = vec![0; 200];
    for k in 0..num_splits {
        for side in 0..2 {
            let o = s + 36 + 16 * k + 8 * side;
            let contents = bytes[o + 1];
            let index = u16::from_le_bytes([bytes[o + 2], bytes[o + 3]]) as usize;
            if contents != 0xFF {
                for c in &mut cover[index..index + usize::from(contents)] {
                    *c += 1;
                }
            } else {
                assert!(index < num_splits);
            }
        }
    }
    assert!(cover.iter().all(|&c| c == 1), "{cover:?}");
    let m0 = s + 36 + 16 * num_splits;
    let mut map: Vec<u16> = (0..200)
        .map(|i| u16::from_le_bytes([bytes[m0 + 2 * i], bytes[m0 + 2 * i + 1]]))
        .collect();
    map.sort_unstable();
    assert_eq!(map, (0..200).collect::<Vec<u16>>());
    // Read back: the same tree and the same answers; writing again is byte-identical.
    let read = RwFile::read(&bytes, &e).unwrap();
    assert!(read.diagnostics.is_empty(), "{:?}", read.diagnostics);
    let back = read.file.clump().unwrap().geometries()[0].clone();
    assert!(collision::geometry_query_data(&back));
    assert_eq!(
        back.extension.get::<CollisionData>(),
        g.extension.get::<CollisionData>()
    );
    let mut rng = Rng(5);
    for k in 0..200 {
        let q = random_query(&mut rng, k);
        let q = match q {
            Intersection::Line(l) => {
                Intersection::Line(Line::new(l.start / 10.0 - 5.0, l.end / 10.0 - 5.0))
            }
            Intersection::Sphere(s) => Intersection::Sphere(Sphere {
                center: s.center / 10.0 - 5.0,
                radius: s.radius / 10.0,
            }),
            Intersection::Box(b) => Intersection::Box(BBox {
                sup: b.sup / 10.0 - 5.0,
                inf: b.inf / 10.0 - 5.0,
            }),
            other => other,
        };
        assert_same(
            &geometry_result(&back, &q),
            &geometry_result(&g, &q),
            "after read",
        );
    }
    assert_eq!(read.file.to_bytes(&e).unwrap(), bytes);
}

/// A world with one 3-triangle sector whose 0x11D chunk is `payload` (raw).
fn legacy_world(payload: Vec<u8>) -> (World, Vec<u8>) {
    let tris = [
        [
            V3d::new(0.0, 0.0, 0.0),
            V3d::new(0.0, 0.0, 1.0),
            V3d::new(1.0, 0.0, 0.0),
        ],
        [
            V3d::new(2.0, 0.0, 0.0),
            V3d::new(2.0, 0.0, 1.0),
            V3d::new(3.0, 0.0, 0.0),
        ],
        [
            V3d::new(2.0, 0.0, 1.0),
            V3d::new(3.0, 0.0, 1.0),
            V3d::new(3.0, 0.0, 0.0),
        ],
    ];
    let mut w = build_world(&tris, 10, None);
    let lib = w.meta.library_id;
    w.root.world_sectors_mut()[0]
        .extension
        .entries
        .push(rw_core::plugin::ExtEntry {
            plugin_id: 0x11D,
            library_id: lib,
            data: rw_core::plugin::ExtData::Raw(payload),
        });
    let mut wr = rw_core::stream::Writer::new();
    w.write(&Engine::default(), &mut wr).unwrap();
    (w, wr.into_bytes())
}

fn words(w: &[u32]) -> Vec<u8> {
    w.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// T20 (§4.3): hand-written legacy trees (one leaf; two leaves split on x) load, answer as
/// brute force, and are rewritten in the current layout.
#[test]
fn t20_legacy_layout_is_read_and_rewritten_current() {
    let one_leaf = words(&[1, 3, 3 << 16, 0, 1, 2]);
    let two_leaves = {
        let mut v = words(&[2, 3]);
        // types: axis x (0) << 16 | left kind 1 << 8 | right kind 1; indices: leaf 0 | leaf 1.
        v.extend(words(&[(1 << 8) | 1, 1]));
        v.extend(1.0f32.to_le_bytes());
        v.extend(2.0f32.to_le_bytes());
        v.extend(words(&[1 << 16, (2 << 16) | 1, 0, 1, 2]));
        v
    };
    let e = engine();
    for payload in [one_leaf, two_leaves] {
        let (_, bytes) = legacy_world(payload);
        let read = RwFile::read(&bytes, &e).unwrap();
        assert!(read.diagnostics.is_empty(), "{:?}", read.diagnostics);
        let w = read.file.world().unwrap();
        let s = w.world_sectors()[0];
        assert!(collision::world_sector_query_data(s));
        assert!(s.extension.get::<CollisionData>().unwrap().legacy);
        let st = collision::sector_triangles(s);
        let mut rng = Rng(20);
        for k in 0..300 {
            let q = match k % 3 {
                0 => Intersection::Line(Line::new(
                    V3d::new(rng.range(-0.5, 3.5), 1.0, rng.range(-0.5, 1.5)),
                    V3d::new(rng.range(-0.5, 3.5), -1.0, rng.range(-0.5, 1.5)),
                )),
                1 => Intersection::Sphere(Sphere {
                    center: V3d::new(
                        rng.range(-1.0, 4.0),
                        rng.range(-1.0, 1.0),
                        rng.range(-1.0, 2.0),
                    ),
                    radius: rng.range(0.1, 1.0),
                }),
                _ => {
                    let c = V3d::new(
                        rng.range(-1.0, 4.0),
                        rng.range(-0.5, 0.5),
                        rng.range(-1.0, 2.0),
                    );
                    Intersection::Box(BBox {
                        sup: c + 0.4,
                        inf: c - 0.4,
                    })
                }
            };
            let got: BTreeMap<usize, f32> =
                world_hits(w, &q).into_iter().map(|h| (h.1, h.2)).collect();
            assert_same(
                &got,
                &brute(&s.vertices, &st, &q),
                &format!("legacy query {k}"),
            );
        }
        let out = read.file.to_bytes(&e).unwrap();
        let chunks = find_chunks(&out, 0x11D);
        assert_eq!(chunks.len(), 1);
        let p = chunks[0].0;
        assert!(u32_at(&out, p) >= 0x36001);
        assert_eq!(u32_at(&out, p + 4), 0x2C);
        let again = RwFile::read(&out, &e).unwrap();
        let s2 = again.file.world().unwrap().world_sectors()[0];
        assert_eq!(
            collision::tree_of(&s2.extension),
            collision::tree_of(&s.extension)
        );
    }
}

/// §4.2 validation: a tree whose leaves point outside the triangles, whose split index is
/// out of range or whose map repeats an entry is rejected: the chunk stays raw (byte
/// exact), a diagnostic is reported, and queries find no data — never a panic.
#[test]
fn hostile_collision_trees_are_rejected_not_trusted() {
    let e = engine();
    let mut w = build_world(&common::ground_quads()[..3], 10, None);
    collision::world_build_data(&mut w).unwrap();
    let mut wr = rw_core::stream::Writer::new();
    w.write(&e, &mut wr).unwrap();
    let good = wr.into_bytes();
    let (p, size) = find_chunks(&good, 0x11D)[0];
    let s = p + 28;
    let num_splits = u32_at(&good, s + 32) as usize;
    assert_eq!(num_splits, 0, "3 triangles: one leaf");
    let mut cases: Vec<(&str, Vec<u8>)> = Vec::new();
    let mut b = good.clone();
    b[s + 28..s + 32].copy_from_slice(&7u32.to_le_bytes());
    cases.push(("numEntries ≠ triangles", b));
    let mut b = good.clone();
    let m = s + 36;
    b[m..m + 2].copy_from_slice(&9u16.to_le_bytes());
    cases.push(("map entry out of range", b));
    let mut b = good.clone();
    b[m..m + 2].copy_from_slice(&1u16.to_le_bytes());
    cases.push(("map repeats", b));
    let mut b = good.clone();
    b[s + 32..s + 36].copy_from_slice(&0xFFFF_FFFFu32.to_le_bytes());
    cases.push(("huge split count", b));
    let mut b = good.clone();
    b[p..p + 4].copy_from_slice(&5u32.to_le_bytes());
    cases.push(("legacy with 5 leaves but no data", b));
    for (what, bytes) in cases {
        let read = RwFile::read(&bytes, &e).unwrap_or_else(|err| panic!("{what}: {err}"));
        assert!(!read.diagnostics.is_empty(), "{what}: a diagnostic");
        let w2 = read.file.world().unwrap();
        assert!(!collision::world_query_data(w2), "{what}: no tree trusted");
        assert_eq!(
            read.file.to_bytes(&e).unwrap(),
            bytes,
            "{what}: raw, byte exact"
        );
        assert!(world_hits(w2, &line([0.0, 1.0, 0.0], [0.0, -1.0, 0.0])).is_empty());
    }
    let _ = size;
    // A tree splitting to a split index past the array (hand-built, validated directly).
    let mut t = collision::tree::build(
        &[V3d::ZERO, V3d::X, V3d::Y, V3d::Z, V3d::ONE, V3d::NEG_X],
        &[
            [0, 1, 2],
            [1, 2, 3],
            [2, 3, 4],
            [3, 4, 5],
            [0, 2, 4],
            [1, 3, 5],
        ],
    )
    .unwrap();
    t.validate().unwrap();
    t.splits[0].left.contents = 0xFF;
    t.splits[0].left.index = 40;
    assert!(t.validate().is_err());
    t.splits[0].left.index = 0;
    assert!(t.validate().is_err(), "a cycle is caught");
}

/// Bad query values: NaN, infinity, negative radius, inverted box → errors, no callbacks;
/// degenerate triangles are never hit; an empty world answers nothing.
#[test]
fn hostile_queries_and_degenerate_data() {
    let mut w = ground_world();
    collision::world_build_data(&mut w).unwrap();
    let nan = f32::NAN;
    let bad = [
        line([nan, 0.0, 0.0], [1.0, 0.0, 0.0]),
        line([f32::INFINITY, 0.0, 0.0], [1.0, 0.0, 0.0]),
        Intersection::Sphere(Sphere {
            center: V3d::ZERO,
            radius: -1.0,
        }),
        Intersection::Sphere(Sphere {
            center: V3d::ZERO,
            radius: nan,
        }),
        Intersection::Box(BBox {
            sup: V3d::ZERO,
            inf: V3d::ONE,
        }),
        Intersection::Point(V3d::splat(nan)),
    ];
    let walk = WorldWalk::new(&w);
    for q in &bad {
        assert!(
            world_for_all_world_sector_intersections(&walk, q, |_| panic!()).is_err(),
            "{q:?}"
        );
        if !matches!(q, Intersection::Point(_)) {
            assert!(
                world_for_all_intersections(&w, q, |_, _, _| panic!()).is_err(),
                "{q:?}"
            );
        }
    }
    // Degenerate triangles (zero area) in a geometry: never reported, tree or not.
    let deg = [
        [V3d::ZERO, V3d::X, V3d::X * 2.0],
        [V3d::ONE, V3d::ONE, V3d::ONE],
    ];
    let mut g = geometry_of(&deg);
    for pass in 0..2 {
        let b = BBox {
            sup: V3d::splat(5.0),
            inf: V3d::splat(-5.0),
        };
        for q in [
            Intersection::Sphere(Sphere {
                center: V3d::ZERO,
                radius: 3.0,
            }),
            line([0.5, 1.0, 0.0], [0.5, -1.0, 0.0]),
        ] {
            assert!(geometry_result(&g, &q).is_empty(), "pass {pass}: {q:?}");
        }
        // A box containing them does report them (R-BT-1: a vertex inside).
        assert_eq!(geometry_result(&g, &Intersection::Box(b)).len(), 2);
        collision::geometry_build_data(&mut g).unwrap();
    }
    // An empty world: no sectors with triangles, no data, no answers.
    let empty = World::new(BBox {
        sup: V3d::ONE,
        inf: V3d::ZERO,
    });
    assert!(world_hits(&empty, &line([0.5, 2.0, 0.5], [0.5, -2.0, 0.5])).is_empty());
    let mut e2 = empty.clone();
    collision::world_build_data(&mut e2).unwrap();
    assert!(
        !collision::world_query_data(&e2),
        "a sector without triangles gets no data"
    );
}
