//! Acceptance tests of the world walking API (world-import spec §4, tests WI-T17–WI-T19):
//! iteration order R-WI-W-1, cells R-WI-BOX-1 / R-WI-W-2, point queries R-WI-W-3/4, box and
//! sphere queries R-WI-W-5, and front-to-back line traversal R-WI-W-6, on hand-built worlds
//! and every corpus world. Expected sets come from brute force over the cells, computed
//! independently of the tree walk.

mod common;

use std::ops::ControlFlow;

use rw_core::types::{BBox, Sphere, V3d};
use rw_core::world::{PlaneSector, Sector, World, WorldSector};
use rw_core::world_walk::{clip_line_to_bbox, NodeRef, SectorId, WorldWalk};
use rw_core::{Engine, RwFile};

/// A small deterministic RNG (xorshift64*), so tests need no extra crates.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn unit(&mut self) -> f32 {
        (self.next() >> 40) as f32 / (1u64 << 24) as f32
    }
    fn in_box(&mut self, b: &BBox, grow: f32) -> V3d {
        let e = b.sup - b.inf;
        let lo = b.inf - e * grow;
        let size = e * (1.0 + 2.0 * grow);
        V3d::new(
            lo.x + size.x * self.unit(),
            lo.y + size.y * self.unit(),
            lo.z + size.z * self.unit(),
        )
    }
}

fn empty_sector(inf: V3d, sup: V3d) -> WorldSector {
    let w = World::new(BBox { sup, inf });
    match w.root {
        Sector::Atomic(s) => *s,
        Sector::Plane(_) => unreachable!("World::new makes one sector"),
    }
}

fn plane(axis: i32, value: f32, lv: f32, rv: f32, left: Sector, right: Sector) -> Sector {
    let w = World::new(BBox::default());
    Sector::Plane(Box::new(PlaneSector {
        meta: w.meta.clone(),
        plane_type: axis * 4,
        value,
        left_is_world_sector: i32::from(matches!(left, Sector::Atomic(_))),
        right_is_world_sector: i32::from(matches!(right, Sector::Atomic(_))),
        left_value: lv,
        right_value: rv,
        left,
        right,
    }))
}

/// A world box [-10,10]³ split at x = 0 (overlap [−1, 1]), the left half split at z = 2 (no
/// overlap), the right half at y = −3 (overlap [−3.5, −2.5]): four sectors in pre-order
/// LL, LR, RL, RR.
fn four_sector_world() -> World {
    let b = BBox {
        sup: V3d::splat(10.0),
        inf: V3d::splat(-10.0),
    };
    let s = || Sector::Atomic(Box::new(empty_sector(V3d::ZERO, V3d::ZERO)));
    let left = plane(2, 2.0, 2.0, 2.0, s(), s());
    let right = plane(1, -3.0, -2.5, -3.5, s(), s());
    let mut w = World::new(b);
    w.root = plane(0, 0.0, 1.0, -1.0, left, right);
    w
}

fn corpus_worlds() -> Vec<(String, RwFile)> {
    let Some(root) = common::corpus() else {
        return Vec::new();
    };
    let engine = Engine::default();
    let mut out = Vec::new();
    for p in common::corpus_files(&root) {
        if p.extension().is_some_and(|e| e == "bsp") {
            let bytes = std::fs::read(&p).unwrap();
            let f = RwFile::read(&bytes, &engine).unwrap().file;
            let name = p.strip_prefix(&root).unwrap().display().to_string();
            out.push((name, f));
        }
    }
    assert!(out.len() >= 6, "corpus worlds found: {}", out.len());
    out
}

/// Pre-order ranges of sector ids below each node.
fn subtree_range(walk: &WorldWalk<'_>, n: NodeRef) -> (u32, u32) {
    match n {
        NodeRef::Sector(s) => (s.0, s.0 + 1),
        NodeRef::Plane(i) => {
            let p = walk.planes()[i as usize];
            let (a, _) = subtree_range(walk, p.left);
            let (_, b) = subtree_range(walk, p.right);
            (a, b)
        }
    }
}

/// WI-T17 / R-WI-W-1: `for_all_world_sectors` order = stream order = left-first pre-order.
#[test]
fn wi_t17_r_wi_w_1_iteration_order_is_stream_order() {
    let w = four_sector_world();
    let walk = WorldWalk::new(&w);
    let cells: Vec<BBox> = (0..4).map(|i| walk.sector_bbox(SectorId(i))).collect();
    // LL is x ≤ 1, z ≤ 2; LR x ≤ 1, z ≥ 2; RL x ≥ −1, y ≤ −2.5; RR x ≥ −1, y ≥ −3.5.
    assert_eq!(cells[0].sup, V3d::new(1.0, 10.0, 2.0));
    assert_eq!(cells[1].inf, V3d::new(-10.0, -10.0, 2.0));
    assert_eq!(cells[2].inf, V3d::new(-1.0, -10.0, -10.0));
    assert_eq!(cells[2].sup, V3d::new(10.0, -2.5, 10.0));
    assert_eq!(cells[3].inf, V3d::new(-1.0, -3.5, -10.0));
    let mut visited = Vec::new();
    walk.for_all_world_sectors(|id, _| {
        visited.push(id.0);
        if id.0 == 2 {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    });
    assert_eq!(visited, vec![0, 1, 2], "Break stops the walk");
    for (name, f) in corpus_worlds() {
        let world = f.world().unwrap();
        let walk = WorldWalk::new(world);
        let stream = world.world_sectors();
        assert_eq!(walk.sectors().len(), stream.len(), "{name}");
        for (a, b) in walk.sectors().iter().zip(&stream) {
            assert!(
                std::ptr::eq(*a, *b),
                "{name}: order differs from stream order"
            );
        }
    }
}

/// R-WI-W-2: strict cells tile the world box: their volumes sum to the world's and random
/// points lie in the interior of at most one strict cell (and in at least one, closed).
#[test]
fn r_wi_w_2_strict_cells_tile_the_world_box() {
    let mut worlds = vec![("four".to_string(), four_sector_world())];
    for (n, f) in corpus_worlds() {
        worlds.push((n, f.world().unwrap().clone()));
    }
    for (name, w) in &worlds {
        let walk = WorldWalk::new(w);
        let vol = |b: &BBox| {
            let e = (b.sup - b.inf).max(V3d::ZERO);
            f64::from(e.x) * f64::from(e.y) * f64::from(e.z)
        };
        let total: f64 = (0..walk.sectors().len())
            .map(|i| vol(&walk.sector_strict_cell(SectorId(i as u32))))
            .sum();
        let world_vol = vol(&walk.bbox());
        assert!(
            (total - world_vol).abs() <= 1e-4 * world_vol,
            "{name}: {total} vs {world_vol}"
        );
        let mut rng = Rng(0x1234_5678);
        for _ in 0..2000 {
            let p = rng.in_box(&walk.bbox(), 0.0);
            let interior = (0..walk.sectors().len())
                .filter(|&i| {
                    let c = walk.sector_strict_cell(SectorId(i as u32));
                    p.cmpgt(c.inf).all() && p.cmplt(c.sup).all()
                })
                .count();
            assert!(interior <= 1, "{name}: {p} in {interior} interiors");
        }
    }
}

/// WI-T18 / R-WI-W-3: `sector_at_point(p)`'s strict cell (closed) contains p; ties go right.
#[test]
fn wi_t18_r_wi_w_3_sector_at_point() {
    let w = four_sector_world();
    let walk = WorldWalk::new(&w);
    assert_eq!(walk.sector_at_point(V3d::new(-5.0, 0.0, 0.0)), SectorId(0));
    assert_eq!(
        walk.sector_at_point(V3d::new(-5.0, 0.0, 2.0)),
        SectorId(1),
        "tie goes right"
    );
    assert_eq!(
        walk.sector_at_point(V3d::new(0.0, -3.0, 0.0)),
        SectorId(3),
        "tie goes right"
    );
    assert_eq!(walk.sector_at_point(V3d::new(0.5, -9.0, 0.0)), SectorId(2));
    // Outside the world box: the nearest cell along each axis.
    assert_eq!(walk.sector_at_point(V3d::new(50.0, 50.0, 0.0)), SectorId(3));
    for (name, f) in corpus_worlds() {
        let walk = WorldWalk::new(f.world().unwrap());
        let mut rng = Rng(99);
        for _ in 0..10_000 {
            let p = rng.in_box(&walk.bbox(), 0.0);
            let s = walk.sector_at_point(p);
            assert!(walk.sector_strict_cell(s).contains_point(p), "{name}: {p}");
        }
    }
}

/// Grows a box by `n` ulps of its coordinates on every side.
fn grow_ulps(b: &BBox, n: u32) -> BBox {
    // n ulps of x (an ulp is at most |x|·ε; f32::MIN_POSITIVE covers zero).
    let ulps = |x: f32| (x.abs() * f32::EPSILON).max(f32::MIN_POSITIVE) * n as f32;
    let up = |x: f32| x + ulps(x);
    let down = |x: f32| x - ulps(x);
    BBox {
        sup: V3d::new(up(b.sup.x), up(b.sup.y), up(b.sup.z)),
        inf: V3d::new(down(b.inf.x), down(b.inf.y), down(b.inf.z)),
    }
}

/// WI-T18 / R-WI-W-4: every vertex of sector s lies in a cell set containing s (2 ulps
/// allowed for RW files); the set equals brute force over the cells, in R-WI-W-1 order.
#[test]
fn wi_t18_r_wi_w_4_sectors_containing_point() {
    let w = four_sector_world();
    let walk = WorldWalk::new(&w);
    let ids = |v: Vec<SectorId>| v.into_iter().map(|s| s.0).collect::<Vec<_>>();
    assert_eq!(
        ids(walk.sectors_containing_point(V3d::new(0.5, -3.0, 2.0))),
        vec![0, 1, 2, 3]
    );
    assert_eq!(
        ids(walk.sectors_containing_point(V3d::new(5.0, 0.0, 0.0))),
        vec![3]
    );
    assert!(walk.sectors_containing_point(V3d::splat(11.0)).is_empty());
    for (name, f) in corpus_worlds() {
        let walk = WorldWalk::new(f.world().unwrap());
        let n = walk.sectors().len();
        for (i, s) in walk.sectors().iter().enumerate() {
            for &v in &s.vertices {
                let set = walk.sectors_containing_point(v);
                let cell = grow_ulps(&walk.sector_bbox(SectorId(i as u32)), 2);
                assert!(
                    set.contains(&SectorId(i as u32)) || cell.contains_point(v),
                    "{name}: vertex {v} of sector {i}"
                );
            }
        }
        let mut rng = Rng(7);
        for _ in 0..3000 {
            let p = rng.in_box(&walk.bbox(), 0.05);
            let want: Vec<SectorId> = (0..n as u32)
                .map(SectorId)
                .filter(|&s| walk.sector_bbox(s).contains_point(p))
                .collect();
            assert_eq!(walk.sectors_containing_point(p), want, "{name}: {p}");
        }
    }
}

/// R-WI-W-5: `sectors_in_bbox` and `sectors_in_sphere` equal brute force over the cells
/// (inclusive; spheres with the exact sphere–box test), each once, in R-WI-W-1 order.
#[test]
fn r_wi_w_5_box_and_sphere_queries_equal_brute_force() {
    let mut worlds = vec![("four".to_string(), four_sector_world())];
    for (n, f) in corpus_worlds() {
        worlds.push((n, f.world().unwrap().clone()));
    }
    for (name, w) in &worlds {
        let walk = WorldWalk::new(w);
        let n = walk.sectors().len() as u32;
        let mut rng = Rng(42);
        let ext = (walk.bbox().sup - walk.bbox().inf).max_element();
        for _ in 0..3000 {
            let c = rng.in_box(&walk.bbox(), 0.1);
            let h = V3d::new(rng.unit(), rng.unit(), rng.unit()) * ext * 0.2;
            let b = BBox {
                sup: c + h,
                inf: c - h,
            };
            let want: Vec<SectorId> = (0..n)
                .map(SectorId)
                .filter(|&s| {
                    let cell = walk.sector_bbox(s);
                    b.inf.cmple(cell.sup).all() && cell.inf.cmple(b.sup).all()
                })
                .collect();
            assert_eq!(walk.sectors_in_bbox(&b), want, "{name}: box {b:?}");
            let sp = Sphere {
                center: c,
                radius: h.x,
            };
            let want: Vec<SectorId> = (0..n)
                .map(SectorId)
                .filter(|&s| {
                    let cell = walk.sector_bbox(s);
                    let q = c.clamp(cell.inf, cell.sup);
                    (q - c).length_squared() <= h.x * h.x
                })
                .collect();
            assert_eq!(walk.sectors_in_sphere(&sp), want, "{name}: sphere {sp:?}");
        }
    }
}

/// Checks R-WI-W-6 (a) and (b) for one segment; returns the number of t_enter inversions.
fn check_line(walk: &WorldWalk<'_>, s: V3d, e: V3d, name: &str) -> usize {
    let got: Vec<_> = walk.sectors_along_line(s, e).collect();
    let ids: Vec<u32> = got.iter().map(|x| x.sector.0).collect();
    let mut sorted = ids.clone();
    sorted.sort_unstable();
    sorted.dedup();
    assert_eq!(sorted.len(), ids.len(), "{name}: duplicates in {ids:?}");
    let want: Vec<u32> = (0..walk.sectors().len() as u32)
        .filter(|&i| {
            clip_line_to_bbox(s, e - s, &walk.sector_bbox(SectorId(i)), 0.0, 0.0, 1.0).is_some()
        })
        .collect();
    assert_eq!(sorted, want, "{name}: {s} → {e}");
    for x in &got {
        assert!(
            0.0 <= x.t_enter && x.t_enter <= x.t_exit && x.t_exit <= 1.0,
            "{name}: {x:?}"
        );
    }
    // (b) near subtree before far subtree at every plane.
    let pos = |id: u32| ids.iter().position(|&x| x == id);
    for p in walk.planes() {
        let d = (e - s)[p.axis];
        let left_near = if d == 0.0 {
            s[p.axis] < p.value
        } else {
            d > 0.0
        };
        let (l, r) = (subtree_range(walk, p.left), subtree_range(walk, p.right));
        let (near, far) = if left_near { (l, r) } else { (r, l) };
        let last_near = (near.0..near.1).filter_map(pos).max();
        let first_far = (far.0..far.1).filter_map(pos).min();
        if let (Some(a), Some(b)) = (last_near, first_far) {
            assert!(a < b, "{name}: far subtree before near at plane {p:?}");
        }
    }
    got.windows(2)
        .filter(|w| w[1].t_enter < w[0].t_enter)
        .count()
}

/// WI-T19 / R-WI-W-6: on every corpus world and the four-sector world, 10,000 random
/// segments: the yielded set = brute force {cells met}, no duplicates, near subtree first at
/// every plane; in collis1, dungeon and the four-sector world's overlap-free planes t_enter
/// never decreases (c).
#[test]
fn wi_t19_r_wi_w_6_line_traversal_front_to_back() {
    let mut worlds = vec![("four".to_string(), four_sector_world())];
    for (n, f) in corpus_worlds() {
        worlds.push((n, f.world().unwrap().clone()));
    }
    for (name, w) in &worlds {
        let walk = WorldWalk::new(w);
        let mut rng = Rng(2024);
        let mut inversions = 0;
        for _ in 0..10_000 {
            let s = rng.in_box(&walk.bbox(), 0.2);
            let e = rng.in_box(&walk.bbox(), 0.2);
            if s == e {
                continue;
            }
            inversions += check_line(&walk, s, e, name);
        }
        let overlap_free = walk
            .planes()
            .iter()
            .all(|p| p.left_value == p.value && p.right_value == p.value);
        if overlap_free || name.contains("collis1") {
            assert_eq!(inversions, 0, "{name}: t_enter decreased");
        } else if name.contains("dungeon") {
            // dungeon has slivers of overlap (lv slightly above rv): a handful of
            // inversions inside those slabs, as (c) allows (docs/DECISIONS.md).
            assert!(inversions <= 10, "{name}: {inversions} inversions");
        }
    }
    // Axis-parallel lines (d[a] = 0 at planes) and a hand-checked order.
    let w = four_sector_world();
    let walk = WorldWalk::new(&w);
    let order = |s: V3d, e: V3d| {
        walk.sectors_along_line(s, e)
            .map(|x| x.sector.0)
            .collect::<Vec<_>>()
    };
    assert_eq!(
        order(V3d::new(-9.0, 0.0, 0.0), V3d::new(9.0, 0.0, 0.0)),
        vec![0, 3]
    );
    assert_eq!(
        order(V3d::new(9.0, 0.0, 0.0), V3d::new(-9.0, 0.0, 0.0)),
        vec![3, 0]
    );
    assert_eq!(
        order(V3d::new(-5.0, 0.0, -9.0), V3d::new(-5.0, 0.0, 9.0)),
        vec![0, 1]
    );
    // x = 0 exactly on the root plane with d.x = 0: start.x < value is false, so right first.
    assert_eq!(
        order(V3d::new(0.0, 9.0, 0.0), V3d::new(0.0, -9.0, 0.0)),
        vec![3, 2, 0]
    );
    assert!(
        order(V3d::splat(20.0), V3d::splat(30.0)).is_empty(),
        "misses the world"
    );
}

/// RpSectorLineItSetFarClip: pending nodes beyond the far clip are not yielded.
#[test]
fn r_wi_w_6_set_far_clip_prunes_pending_sectors() {
    let w = four_sector_world();
    let walk = WorldWalk::new(&w);
    let mut it = walk.sectors_along_line(V3d::new(-9.0, 0.0, 0.0), V3d::new(9.0, 0.0, 0.0));
    let first = it.next().unwrap();
    assert_eq!(first.sector, SectorId(0));
    it.set_far_clip(0.1);
    assert!(it.next().is_none(), "RR starts at t = 8/18 > 0.1");
}

/// Hostile queries: NaN and infinite coordinates never panic or hang.
#[test]
fn walk_queries_with_nan_and_infinity_do_not_panic() {
    let w = four_sector_world();
    let walk = WorldWalk::new(&w);
    let nan = V3d::splat(f32::NAN);
    let inf = V3d::splat(f32::INFINITY);
    assert_eq!(walk.sectors_along_line(nan, V3d::ZERO).count(), 0);
    let _ = walk.sectors_along_line(-inf, inf).count();
    assert!(walk.sectors_containing_point(nan).is_empty());
    let _ = walk.sector_at_point(nan);
    let _ = walk.sectors_in_bbox(&BBox {
        sup: inf,
        inf: -inf,
    });
    let _ = walk.sectors_in_sphere(&Sphere {
        center: nan,
        radius: 1.0,
    });
}

/// R-WI-W-1 / R-WI-W-5 on a tree 300 planes deep (past the walk's 64 in-place stack
/// entries): every sector once, in pre-order, and `Break` stops the sector walk.
#[test]
fn deep_trees_walk_in_pre_order() {
    let s = || Sector::Atomic(Box::new(empty_sector(V3d::ZERO, V3d::ZERO)));
    // Left children are planes (pushed last, walked first): the stack grows one a level.
    // Sector k + 1 is the slab just right of plane k (x = −5 + 0.05 k).
    let mut root = s();
    for k in 0..300 {
        let x = -5.0 + k as f32 * 0.05;
        root = plane(0, x, x, x, root, s());
    }
    let mut w = World::new(BBox {
        sup: V3d::splat(10.0),
        inf: V3d::splat(-10.0),
    });
    w.root = root;
    let walk = WorldWalk::new(&w);
    let everything = BBox {
        sup: V3d::splat(20.0),
        inf: V3d::splat(-20.0),
    };
    let ids: Vec<u32> = walk
        .sectors_in_bbox(&everything)
        .iter()
        .map(|s| s.0)
        .collect();
    assert_eq!(ids, (0..301).collect::<Vec<u32>>());
    let mut seen = Vec::new();
    let flow = walk.for_sectors_in_bbox(&everything, |s| {
        seen.push(s.0);
        if seen.len() == 250 {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    });
    assert!(flow.is_break());
    assert_eq!(seen, (0..250).collect::<Vec<u32>>());
    // R-WI-W-6 along x both ways (the line walk's stack grows a level at a time too).
    let mut longest = 0;
    for (s, e) in [
        (V3d::new(-12.0, 0.5, 0.5), V3d::new(12.0, 0.5, 0.5)),
        (V3d::new(12.0, -0.5, 0.5), V3d::new(-12.0, 0.5, -0.5)),
        (V3d::new(-5.01, 0.0, 0.0), V3d::new(9.0, 1.0, 0.0)),
    ] {
        assert_eq!(check_line(&walk, s, e, "deep"), 0);
        longest = longest.max(walk.sectors_along_line(s, e).count());
    }
    assert!(longest > 200, "{longest} sectors on the longest line");
}

/// `sectors_along_line_padded_among`: exactly the full walk's sectors that are in the set, in
/// the full walk's order with its parameters, on the hand-built and every corpus world.
#[test]
fn line_walk_among_a_set_is_the_full_walk_filtered() {
    let mut worlds = vec![("four".to_string(), four_sector_world())];
    for (n, f) in corpus_worlds() {
        worlds.push((n, f.world().unwrap().clone()));
    }
    let mut checked = 0;
    for (name, w) in &worlds {
        let walk = WorldWalk::new(w);
        let n = walk.sectors().len() as u32;
        let mut rng = Rng(77);
        for k in 0..2_000 {
            let s = rng.in_box(&walk.bbox(), 0.2);
            let e = rng.in_box(&walk.bbox(), 0.2);
            let pad = if k % 2 == 0 { 0.0 } else { 0.01 };
            let full: Vec<_> = walk
                .sectors_along_line_padded(s, e, 0.0, 1.0, pad)
                .collect();
            // A random subset, sometimes with sectors the line misses.
            let set: Vec<SectorId> = (0..n)
                .filter(|_| rng.next().is_multiple_of(3))
                .map(SectorId)
                .collect();
            let want: Vec<_> = full
                .iter()
                .filter(|x| set.binary_search(&x.sector).is_ok())
                .copied()
                .collect();
            let got: Vec<_> = walk
                .sectors_along_line_padded_among(s, e, 0.0, 1.0, pad, &set)
                .collect();
            assert_eq!(got, want, "{name}: {s} → {e}, set {set:?}");
            checked += got.len();
        }
    }
    assert!(checked > 1000, "{checked} sectors checked");
}
