//! RtWorldImport acceptance tests (world-import.md §5, WI-T1…WI-T29 where they concern the
//! builder), the hostile-input rules and the import sources. Every build runs `validate`.

use rw_core::material::Material;
use rw_core::mesh::MeshHeader;
use rw_core::stream::LibraryId;
use rw_core::types::{BBox, TexCoords, V3d};
use rw_core::world::{Sector, World};
use rw_core::{Engine, Object, RwFile};
use rw_world::worldimport::scheme::{
    AlwaysTerminator, Axis, BalancedEvaluator, CustomScheme, GuideKdTree, RegularIterator,
    Selector, SizeTerminator,
};
use rw_world::worldimport::stats::measure;
use rw_world::worldimport::validate::{flatten, validate, validate_with, within_ulps};
use rw_world::worldimport::{
    build_world, create_world, input, BuildOptions, BuiltWorld, ImportError, ImportHooks,
    ImportParams, ImportTriangle, ImportVertex, ImportWorld, ProgressMessage, Scheme, VertSource,
    WorldFlags,
};

// ---------------------------------------------------------------------------------------
// Fixtures (§5).

fn mats(n: usize) -> Vec<Material> {
    (0..n)
        .map(|i| {
            let mut m = Material::new(LibraryId::DEFAULT);
            m.color.r = (i * 40) as u8;
            m
        })
        .collect()
}

/// grid(nx, nz, s): a flat y = 0 grid of nx × nz quads of side s, 2 triangles each,
/// material (ix / 10) % 3; triangle i has user id i.
fn grid(nx: usize, nz: usize, s: f32) -> ImportWorld {
    let mut w = ImportWorld::new();
    w.materials = mats(3);
    for iz in 0..=nz {
        for ix in 0..=nx {
            let mut v = ImportVertex::at(V3d::new(ix as f32 * s, 0.0, iz as f32 * s));
            v.tex_coords[0] = TexCoords {
                u: ix as f32 / nx as f32,
                v: iz as f32 / nz as f32,
            };
            w.vertices.push(v);
        }
    }
    let id = |ix: usize, iz: usize| (iz * (nx + 1) + ix) as i32;
    for iz in 0..nz {
        for ix in 0..nx {
            let m = ((ix / 10) % 3) as i32;
            let (a, b, c, d) = (
                id(ix, iz),
                id(ix + 1, iz),
                id(ix + 1, iz + 1),
                id(ix, iz + 1),
            );
            for v in [[a, d, b], [b, d, c]] {
                let mut t = ImportTriangle::new(v, m);
                t.user_data = Some(w.triangles.len() as u32);
                w.triangles.push(t);
            }
        }
    }
    w
}

/// stack(n): n identical triangles.
fn stack(n: usize) -> ImportWorld {
    let mut w = ImportWorld::new();
    w.materials = mats(1);
    for p in [
        V3d::new(0.0, 0.0, 0.0),
        V3d::new(1.0, 0.0, 0.0),
        V3d::new(0.0, 0.0, 1.0),
    ] {
        w.vertices.push(ImportVertex::at(p));
    }
    w.triangles = vec![ImportTriangle::new([0, 2, 1], 0); n];
    w
}

fn add_tri(w: &mut ImportWorld, p: [[f32; 3]; 3], mat: i32) -> usize {
    let base = w.vertices.len() as i32;
    for q in p {
        let mut v = ImportVertex::at(V3d::from_array(q));
        v.tex_coords[0] = TexCoords {
            u: q[0] * 0.25,
            v: q[2] * 0.5,
        };
        w.vertices.push(v);
    }
    w.triangles
        .push(ImportTriangle::new([base, base + 1, base + 2], mat));
    w.triangles.len() - 1
}

fn no_cond() -> ImportParams {
    ImportParams {
        condition_geometry: false,
        ..ImportParams::default()
    }
}

fn assert_valid(w: &World) {
    let v = validate(w);
    assert!(v.is_empty(), "validate: {:#?}", &v[..v.len().min(5)]);
}

fn build(imp: &ImportWorld, p: &ImportParams) -> BuiltWorld {
    build_scheme(imp, p, Scheme::RwDefault)
}

fn build_scheme(imp: &ImportWorld, p: &ImportParams, scheme: Scheme) -> BuiltWorld {
    let b = build_world(
        imp,
        p,
        BuildOptions {
            scheme,
            ..BuildOptions::default()
        },
    )
    .expect("build");
    assert_valid(&b.world);
    b
}

fn to_bytes(w: &World) -> Vec<u8> {
    RwFile {
        objects: vec![Object::World(Box::new(w.clone()))],
        trailing: vec![],
    }
    .to_bytes(&Engine::default())
    .expect("write")
}

fn read_world(bytes: &[u8]) -> World {
    let r = RwFile::read(bytes, &Engine::default()).expect("read");
    r.file.world().expect("a world").clone()
}

fn guide(bbox: BBox, planes: &[(Axis, f32)]) -> Scheme {
    let mut g = GuideKdTree::new(bbox);
    let mut node = &mut g.root;
    for &(a, v) in planes {
        node.add_partition(a, v);
        node = node.left_mut().unwrap();
    }
    Scheme::Guided(g)
}

fn world_box_of(imp: &ImportWorld) -> BBox {
    let pts: Vec<V3d> = imp.vertices.iter().map(|v| v.position).collect();
    BBox::calculate(&pts).unwrap()
}

/// The independent f32 rounding of the spec's cut offsets: the nearest f32, stepped one
/// ulp outward when it lies on the wrong side.
fn round_out(x: f64, down: bool) -> f32 {
    let f = x as f32;
    let step = |f: f32, up: bool| -> f32 {
        let b = f.to_bits();
        if f == 0.0 {
            return if up {
                f32::from_bits(1)
            } else {
                -f32::from_bits(1)
            };
        }
        if (f > 0.0) == up {
            f32::from_bits(b + 1)
        } else {
            f32::from_bits(b - 1)
        }
    };
    if down && f64::from(f) > x {
        step(f, false)
    } else if !down && f64::from(f) < x {
        step(f, true)
    } else {
        f
    }
}

fn planes_of(w: &World) -> Vec<(Axis, f32, f32, f32)> {
    flatten(w)
        .planes
        .iter()
        .map(|p| (p.axis, p.value, p.left_value, p.right_value))
        .collect()
}

fn corpus_world(rel: &str) -> Option<World> {
    let root = rw_corpus::root()?;
    Some(read_world(&rw_corpus::read(&root, rel)))
}

const CORPUS_WORLDS: [&str; 7] = [
    "rwsdk37/examples/collis1/models/world.bsp",
    "rwsdk37/examples/collis2/models/world.bsp",
    "rwsdk37/examples/lightmap/models/example.bsp",
    "rwsdk37/examples/uvanim/models/lavawrld.bsp",
    "rwsdk37/examples/uvanim/models/wormhole.bsp",
    "rwsdk37/examples/uvanim/models/tunnelbb.bsp",
    "rwsdk37/viewers/wrldview/models/dungeon.bsp",
];

// ---------------------------------------------------------------------------------------
// §1.4 parameters.

/// WI-T1: `ImportParams::default()` equals the §1.4 defaults.
#[test]
fn wi_t1_default_parameters() {
    let p = ImportParams::default();
    assert_eq!(p.max_world_sector_polygons, 1024);
    assert_eq!(p.world_sector_max_size, f32::MAX);
    assert_eq!(p.max_overlap_percent, 0.25);
    assert!(p.calc_normals && p.condition_geometry && p.fix_t_junctions && p.terminator_check);
    assert_eq!(p.flags.0, 0x3C);
    assert_eq!(p.num_tex_coord_sets, 0);
    assert_eq!(p.max_closest_check, 20);
    assert_eq!(p.user_bbox, None);
    assert_eq!(p.weld_threshold, 0.001);
    assert_eq!(p.angular_threshold, 0.866_025_4);
    assert!(
        (p.angular_threshold_degrees() - 30.0).abs() < 1e-3,
        "cos 30° maps to 30°"
    );
    assert_eq!(p.uv_limit, 16.0);
    assert!(!p.retain_creases && p.weld_polygons && !p.sort_polygons);
    assert!(!p.cull_zero_area_polygons && !p.no_alpha_in_overlap && !p.generate_coll_trees);
}

/// R-WI-P-1: non-positive limits, overlap outside 0–1 and more than 8 UV sets are rejected;
/// the polygon limit is clamped to 65535 (WI-T12 checks the clamp's effect).
#[test]
fn r_wi_p_1_parameter_validation() {
    let w = grid(2, 2, 1.0);
    let bad = [
        ImportParams {
            max_world_sector_polygons: 0,
            ..no_cond()
        },
        ImportParams {
            world_sector_max_size: 0.0,
            ..no_cond()
        },
        ImportParams {
            world_sector_max_size: f32::NAN,
            ..no_cond()
        },
        ImportParams {
            max_overlap_percent: 1.5,
            ..no_cond()
        },
        ImportParams {
            max_overlap_percent: -0.1,
            ..no_cond()
        },
        ImportParams {
            num_tex_coord_sets: 9,
            ..no_cond()
        },
    ];
    for p in bad {
        assert!(
            matches!(create_world(&w, &p), Err(ImportError::Parameter(_))),
            "{p:?} must be rejected"
        );
    }
}

// ---------------------------------------------------------------------------------------
// §2 builds.

/// WI-T2 (R-WI-T-1, §2.6, R-WI-BOX): ≤ 512 triangles per sector, every source triangle
/// exactly once, boxes contain their triangles and equal the tight box bit for bit.
#[test]
fn wi_t2_grid_sector_limit_and_provenance() {
    let imp = grid(100, 50, 1.0);
    let p = ImportParams {
        max_world_sector_polygons: 512,
        ..no_cond()
    };
    let b = build(&imp, &p);
    let sectors = b.world.world_sectors();
    let mut seen = vec![0u32; 10_000];
    for (s, src) in sectors.iter().zip(&b.sources) {
        assert!(s.triangle_count() <= 512);
        for &t in &src.tri_source {
            seen[t as usize] += 1;
        }
        if let Some(t) = s.tight_bbox() {
            assert_eq!(
                s.inf.to_array().map(f32::to_bits),
                t.inf.to_array().map(f32::to_bits)
            );
            assert_eq!(
                s.sup.to_array().map(f32::to_bits),
                t.sup.to_array().map(f32::to_bits)
            );
        }
        for k in 0..s.triangle_count() {
            let (v, _) = s.triangle(k).unwrap();
            for i in v {
                assert!(s.bbox().contains_point(s.vertices[i as usize]));
            }
        }
    }
    assert!(seen.iter().all(|&c| c == 1), "every triangle exactly once");
    assert!(sectors.len() >= 20, "10,000 triangles need ≥ 20 sectors");
}

/// WI-T3 (R-WI-BB-1, R-WI-OR-1, R-WI-FMT-1): one triangle → one sector, box = world box =
/// triangle box, invWorldOrigin −0.0, format bit 30.
#[test]
fn wi_t3_one_triangle() {
    let mut imp = ImportWorld::new();
    imp.materials = mats(1);
    add_tri(
        &mut imp,
        [[1.0, 2.0, 3.0], [4.0, -5.0, 6.0], [-7.0, 8.0, 0.5]],
        0,
    );
    let b = build(&imp, &no_cond());
    let w = &b.world;
    assert_eq!(w.root_is_world_sector, 1);
    assert_eq!(w.num_plane_sectors, 0);
    assert_eq!(w.num_world_sectors, 1);
    let tb = BBox {
        inf: V3d::new(-7.0, -5.0, 0.5),
        sup: V3d::new(4.0, 8.0, 6.0),
    };
    assert_eq!(w.bbox, Some(tb));
    assert_eq!(w.world_sectors()[0].bbox(), tb);
    assert_eq!(
        w.inv_world_origin.to_array().map(f32::to_bits),
        [0x8000_0000; 3]
    );
    assert_ne!(w.format & 0x4000_0000, 0);
    let bytes = to_bytes(w);
    // The world struct: after the world header (12) and struct header (12):
    // rootIsWorldSector then invWorldOrigin.
    assert_eq!(
        &bytes[28..40],
        &[0, 0, 0, 0x80, 0, 0, 0, 0x80, 0, 0, 0, 0x80]
    );
}

/// WI-T4 (M1): the small corpus worlds' triangles, re-imported with default parameters,
/// give one sector each, as RW made them.
#[test]
fn wi_t4_small_corpus_worlds_stay_single_sector() {
    for rel in [
        "rwsdk37/examples/uvanim/models/lavawrld.bsp",
        "rwsdk37/examples/collis2/models/world.bsp",
        "rwsdk37/examples/uvanim/models/wormhole.bsp",
        "rwsdk37/examples/uvanim/models/tunnelbb.bsp",
    ] {
        let Some(w) = corpus_world(rel) else { return };
        let imp = input::from_world(&w);
        let b = build(&imp, &ImportParams::default());
        assert_eq!(b.world.num_world_sectors, 1, "{rel}");
        assert_eq!(b.world.num_triangles, w.num_triangles, "{rel}");
    }
}

/// WI-T5 (R-WI-BB-2): no triangles → `EmptyImport`; with a user box → one empty sector
/// whose box is the user box.
#[test]
fn wi_t5_empty_import() {
    let imp = ImportWorld::new();
    assert_eq!(
        create_world(&imp, &ImportParams::default()).unwrap_err(),
        ImportError::EmptyImport
    );
    let ub = BBox {
        inf: V3d::new(-1.0, -2.0, -3.0),
        sup: V3d::new(4.0, 5.0, 6.0),
    };
    let p = ImportParams {
        user_bbox: Some(ub),
        ..ImportParams::default()
    };
    let b = build(&imp, &p);
    assert_eq!(b.world.num_world_sectors, 1);
    assert_eq!(b.world.num_triangles, 0);
    assert_eq!(b.world.world_sectors()[0].bbox(), ub);
    assert_eq!(b.world.bbox, Some(ub));
    let h = b.world.world_sectors()[0].mesh_header().unwrap().clone();
    assert_eq!((h.flags, h.meshes.len(), h.total_indices()), (0, 0, 0));
}

/// WI-T6 (R-WI-BB-1, RwDefault step 1): a user box 10× the geometry: the world box is the
/// union bit for bit, the first planes are empty-space cuts 0.001 beyond the geometry
/// (rounded outward) and the cut-off children are empty.
#[test]
fn wi_t6_user_box_empty_space_cuts() {
    let imp = grid(20, 20, 1.0);
    let ub = BBox {
        inf: V3d::new(-90.0, -100.0, -90.0),
        sup: V3d::new(110.0, 100.0, 110.0),
    };
    let p = ImportParams {
        user_bbox: Some(ub),
        ..no_cond()
    };
    let b = build(&imp, &p);
    assert_eq!(
        b.world.bbox.unwrap().inf.to_array().map(f32::to_bits),
        ub.inf.to_array().map(f32::to_bits)
    );
    assert_eq!(b.world.bbox.unwrap().sup, ub.sup);
    let flat = flatten(&b.world);
    // Geometry: x, z ∈ [0, 20], y = 0. Low cuts at round_down(0 − 0.001), high cuts at
    // round_up(20 + 0.001) (or round_up(0 + 0.001) on y).
    let low = round_out(-0.001, true);
    let high20 = round_out(20.001, false);
    let high0 = round_out(0.001, false);
    assert!(low < -0.001f32 || f64::from(low) <= -0.001);
    // The root is the largest empty fraction: y low (50 %, ties → low side).
    assert_eq!((flat.planes[0].axis, flat.planes[0].value), (Axis::Y, low));
    let mut cuts = 0;
    for p in &flat.planes[..6] {
        let expected = match (p.axis, p.value > 1.0, p.value > 0.0) {
            (_, _, false) => low,
            (Axis::Y, _, true) => high0,
            (_, true, true) => high20,
            (_, false, true) => high0,
        };
        assert_eq!(p.value, expected, "{p:?}");
        // One side holds no triangles: the cut-off child is an empty sector.
        let l: usize = flat.sectors[p.left.clone()]
            .iter()
            .map(|s| s.sector.triangle_count())
            .sum();
        let r: usize = flat.sectors[p.right.clone()]
            .iter()
            .map(|s| s.sector.triangle_count())
            .sum();
        assert!(l == 0 || r == 0, "plane {} is an empty-space cut", p.index);
        let empty = if l == 0 { &p.left } else { &p.right };
        assert_eq!(empty.len(), 1, "the cut-off child is one (empty) sector");
        cuts += 1;
    }
    assert_eq!(cuts, 6, "six faces of the user box cut off");
}

fn overlap_fixture() -> (ImportWorld, [usize; 4]) {
    // Small triangles fill x ∈ [−10, −0.5] and [0.5, 4] so the build box is x ∈ [−10, 4]:
    // maxLeftValue = 0 + 4·0.25 = 1, maxRightValue = 0 − 10·0.25 = −2.5.
    let mut w = ImportWorld::new();
    w.materials = mats(2);
    for k in 0..19 {
        let x = -10.0 + k as f32 * 0.5;
        add_tri(
            &mut w,
            [[x, 0.0, 0.0], [x, 0.0, 0.5], [x + 0.5, 0.0, 0.0]],
            0,
        );
    }
    for k in 0..7 {
        let x = 0.5 + k as f32 * 0.5;
        add_tri(
            &mut w,
            [[x, 0.0, 0.0], [x, 0.0, 0.5], [x + 0.5, 0.0, 0.0]],
            0,
        );
    }
    // A: x ∈ [−1, 3]: up 3 ≥ dn 1 → right preferred, −1 ≥ −2.5 fits → right.
    let a = add_tri(
        &mut w,
        [[-1.0, 0.0, 2.0], [-1.0, 0.0, 3.0], [3.0, 0.0, 2.0]],
        1,
    );
    // B: x ∈ [−2, 1.5]: left preferred (1.5 < 2) but 1.5 > 1; right fits (−2 ≥ −2.5).
    let b = add_tri(
        &mut w,
        [[-2.0, 0.0, 4.0], [-2.0, 0.0, 5.0], [1.5, 0.0, 4.0]],
        1,
    );
    // C: x ∈ [−3, 2]: left preferred, 2 > 1; right −3 < −2.5 → split.
    let c = add_tri(
        &mut w,
        [[-3.0, 0.0, 6.0], [-3.0, 0.0, 7.0], [2.0, 0.0, 6.0]],
        1,
    );
    // D: x ∈ [−2, 0.8]: left preferred and 0.8 ≤ 1 → left.
    let d = add_tri(
        &mut w,
        [[-2.0, 0.0, 8.0], [-2.0, 0.0, 9.0], [0.8, 0.0, 8.0]],
        1,
    );
    (w, [a, b, c, d])
}

fn sides_of(b: &BuiltWorld, tri: usize) -> (bool, bool) {
    // The root's two children are single sectors: SectorId 0 (left) and 1 (right).
    let l = b.sources[0].tri_source.contains(&(tri as u32));
    let r = b.sources[1].tri_source.contains(&(tri as u32));
    (l, r)
}

/// WI-T7 (§2.4, R-WI-A-3, R-WI-A-5): straddlers go to the side of lesser extent when it
/// fits, else the other side, else they are split; leftValue/rightValue follow the formula.
#[test]
fn wi_t7_overlap_assignment() {
    let (imp, [a, b_, c, d]) = overlap_fixture();
    let s = guide(world_box_of(&imp), &[(Axis::X, 0.0)]);
    let b = build_scheme(&imp, &no_cond(), s);
    assert_eq!(b.world.num_world_sectors, 2);
    assert_eq!(sides_of(&b, a), (false, true), "A right");
    assert_eq!(sides_of(&b, b_), (false, true), "B right (other side)");
    assert_eq!(sides_of(&b, c), (true, true), "C split");
    assert_eq!(sides_of(&b, d), (true, false), "D left");
    assert_eq!(b.report.split_polygons, 1);
    // Lmax = 0.8 (D), Rmin = −2 (B): leftValue = max(0, 0.8), rightValue = min(0, −2).
    assert_eq!(planes_of(&b.world), vec![(Axis::X, 0.0, 0.8, -2.0)]);
}

fn tri_area(p: [V3d; 3]) -> f64 {
    let e1 = (p[1] - p[0]).as_dvec3();
    let e2 = (p[2] - p[0]).as_dvec3();
    e1.cross(e2).length() / 2.0
}

/// WI-T8 (R-WI-A-4, §1.5): with max_overlap 0 every straddler is split: lv = rv = v, every
/// output triangle lies in its strict cell, per-material area is kept, split-made vertices
/// sit exactly on the plane and their UVs are linear along the cut edge.
#[test]
fn wi_t8_no_overlap_splits() {
    let (imp, _) = overlap_fixture();
    let p = ImportParams {
        max_overlap_percent: 0.0,
        ..no_cond()
    };
    let s = guide(world_box_of(&imp), &[(Axis::X, 0.0)]);
    let b = build_scheme(&imp, &p, s);
    assert_eq!(planes_of(&b.world), vec![(Axis::X, 0.0, 0.0, 0.0)]);
    assert_eq!(b.report.split_polygons, 4, "A, B, C and D are split");
    let sectors = b.world.world_sectors();
    for v in &sectors[0].vertices {
        assert!(v.x <= 0.0);
    }
    for v in &sectors[1].vertices {
        assert!(v.x >= 0.0);
    }
    let mut area_in = [0.0f64; 2];
    for t in &imp.triangles {
        let p = t.vert_index.map(|k| imp.vertices[k as usize].position);
        area_in[t.mat_index as usize] += tri_area(p);
    }
    let mut area_out = [0.0f64; 2];
    let mut interp = 0;
    for (s, src) in sectors.iter().zip(&b.sources) {
        for k in 0..s.triangle_count() {
            let (v, m) = s.triangle(k).unwrap();
            area_out[m as usize] += tri_area(v.map(|i| s.vertices[i as usize]));
        }
        for (j, vs) in src.vert_source.iter().enumerate() {
            if let VertSource::Interp { a, b: e, t } = *vs {
                interp += 1;
                assert_eq!(s.vertices[j].x.to_bits(), 0.0f32.to_bits(), "on the plane");
                let (va, vb) = (&imp.vertices[a as usize], &imp.vertices[e as usize]);
                let u = va.tex_coords[0].u + t * (vb.tex_coords[0].u - va.tex_coords[0].u);
                assert!((s.tex_coords[0][j].u - u).abs() < 1e-5, "u linear in t");
                let vv = va.tex_coords[0].v + t * (vb.tex_coords[0].v - va.tex_coords[0].v);
                assert!((s.tex_coords[0][j].v - vv).abs() < 1e-5, "v linear in t");
                // The independent check: the cut point of the edge at x = 0.
                let ta = f64::from(-va.position.x) / f64::from(vb.position.x - va.position.x);
                assert!((f64::from(t) - ta).abs() < 1e-6);
            }
        }
    }
    assert_eq!(
        interp, 16,
        "two new vertices per split triangle (4), in each of two sectors"
    );
    // §1.5 hooks: split once per piece, interp once per new vertex, sectorSet… once per
    // output vertex and triangle.
    #[derive(Default)]
    struct Rec {
        split: Vec<Option<u32>>,
        interp: usize,
        verts: usize,
        tris: Vec<(Option<u32>, usize, usize)>,
    }
    impl ImportHooks for Rec {
        fn interp(&mut self, _: Option<u32>, _: Option<u32>, d: f32) -> Option<u32> {
            assert!(d > 0.0 && d < 1.0);
            self.interp += 1;
            Some(7)
        }
        fn split(&mut self, src: Option<u32>) -> Option<u32> {
            self.split.push(src);
            src.map(|x| x + 1000)
        }
        fn sector_set_vertex_userdata(&mut self, _: Option<u32>, _: usize, _: usize) {
            self.verts += 1;
        }
        fn sector_set_polygon_userdata(&mut self, ud: Option<u32>, s: usize, i: usize) {
            self.tris.push((ud, s, i));
        }
    }
    let mut imp_ud = imp.clone();
    for (i, t) in imp_ud.triangles.iter_mut().enumerate() {
        t.user_data = Some(i as u32);
    }
    let mut rec = Rec::default();
    let b2 = build_world(
        &imp_ud,
        &p,
        BuildOptions {
            scheme: guide(world_box_of(&imp), &[(Axis::X, 0.0)]),
            progress: None,
            hooks: Some(&mut rec),
        },
    )
    .unwrap();
    assert_eq!(rec.split.len(), 8, "two pieces per split triangle");
    assert_eq!(rec.interp, 8, "two new vertices per split triangle");
    assert_eq!(rec.verts, b2.world.num_vertices as usize);
    assert_eq!(rec.tris.len(), b2.world.num_triangles as usize);
    let split_ud = rec
        .tris
        .iter()
        .filter(|t| t.0.is_some_and(|x| x >= 1000))
        .count();
    assert!(split_ud >= 8, "pieces carry the split callback's user data");
    for m in 0..2 {
        assert!(
            (area_out[m] - area_in[m]).abs() <= 1e-5 * area_in[m],
            "material {m} area"
        );
    }
}

/// WI-T9 (R-WI-A-1): in-plane triangles go to the side their normal faces; degenerate ones
/// go right; 0.0005 off the plane still counts as in-plane.
#[test]
fn wi_t9_coplanar_rule() {
    let mut imp = ImportWorld::new();
    imp.materials = mats(1);
    // Filler on both sides so the box spans x ∈ [0, 10].
    add_tri(
        &mut imp,
        [[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]],
        0,
    );
    add_tri(
        &mut imp,
        [[9.0, 0.0, 0.0], [9.0, 1.0, 0.0], [10.0, 0.0, 0.0]],
        0,
    );
    // In x = 5: n = (v1−v0)×(v2−v0). (0,1,0)×(0,0,1) = +x; swapped = −x.
    let pos = add_tri(
        &mut imp,
        [[5.0, 0.0, 0.0], [5.0, 1.0, 0.0], [5.0, 0.0, 1.0]],
        0,
    );
    let neg = add_tri(
        &mut imp,
        [[5.0, 0.0, 0.0], [5.0, 0.0, 1.0], [5.0, 1.0, 0.0]],
        0,
    );
    let near_neg = add_tri(
        &mut imp,
        [[5.0005, 0.0, 2.0], [4.9995, 0.0, 3.0], [5.0, 1.0, 2.0]],
        0,
    );
    let degen = add_tri(
        &mut imp,
        [[5.0, 0.0, 4.0], [5.0, 0.0, 4.0], [5.0, 1.0, 4.0]],
        0,
    );
    let s = guide(world_box_of(&imp), &[(Axis::X, 5.0)]);
    let b = build_scheme(&imp, &no_cond(), s);
    assert_eq!(sides_of(&b, pos), (false, true), "+x → right");
    assert_eq!(sides_of(&b, neg), (true, false), "−x → left");
    // near_neg's normal: (−0.001, 0, 1) × (−0.0005, 1, 0) has x = 0·0 − 1·1 = −1 → left.
    assert_eq!(
        sides_of(&b, near_neg),
        (true, false),
        "0.0005 off counts in-plane"
    );
    assert_eq!(sides_of(&b, degen), (false, true), "degenerate → right");
}

/// WI-T10 (R-WI-A-2): triangles touching the plane from below go left, from above go
/// right, and give the plane no overlap.
#[test]
fn wi_t10_touching_triangles() {
    let mut imp = ImportWorld::new();
    imp.materials = mats(1);
    let below = add_tri(
        &mut imp,
        [[3.0, 0.0, 0.0], [5.0, 0.0, 1.0], [3.0, 0.0, 1.0]],
        0,
    );
    let above = add_tri(
        &mut imp,
        [[5.0, 0.0, 2.0], [7.0, 0.0, 3.0], [7.0, 0.0, 2.0]],
        0,
    );
    let s = guide(world_box_of(&imp), &[(Axis::X, 5.0)]);
    let b = build_scheme(&imp, &no_cond(), s);
    assert_eq!(sides_of(&b, below), (true, false));
    assert_eq!(sides_of(&b, above), (false, true));
    assert_eq!(planes_of(&b.world), vec![(Axis::X, 5.0, 5.0, 5.0)]);
}

/// WI-T11 (R-WI-T-3/4): 70,000 identical triangles: forced splits, ≥ 2 sectors, each within
/// the u16 limits, depth ≤ 63.
#[test]
fn wi_t11_coincident_stack_terminates() {
    let imp = stack(70_000);
    let b = build(&imp, &no_cond());
    assert!(b.world.num_world_sectors >= 2);
    assert!(b.report.forced_splits >= 1);
    assert!(b.report.max_depth <= 63);
    for s in b.world.world_sectors() {
        assert!(s.triangle_count() <= 65535 && s.vertex_count() <= 65535);
    }
    assert_eq!(b.world.num_triangles, 70_000);
}

/// WI-T12 (R-WI-T-1): 180,000 triangles with max polys 1,000,000: the u16 limits still
/// split the world.
#[test]
fn wi_t12_u16_limits() {
    let imp = grid(300, 300, 1.0);
    let p = ImportParams {
        max_world_sector_polygons: 1_000_000,
        ..no_cond()
    };
    let b = build(&imp, &p);
    assert!(b.world.num_world_sectors >= 3);
    for s in b.world.world_sectors() {
        assert!(s.vertex_count() <= 65535 && s.triangle_count() <= 65535);
    }
}

/// WI-T13 (R-WI-T-1): world_sector_max_size = 10: every cell, empty ones included, has
/// extent ≤ 10 on every axis.
#[test]
fn wi_t13_sector_max_size() {
    let imp = grid(100, 100, 1.0);
    let p = ImportParams {
        world_sector_max_size: 10.0,
        ..no_cond()
    };
    let b = build(&imp, &p);
    let flat = flatten(&b.world);
    for s in &flat.sectors {
        for a in 0..3 {
            assert!(s.cell.sup[a] - s.cell.inf[a] <= 10.0, "{:?}", s.cell);
        }
    }
    assert!(flat.sectors.len() >= 100);
}

/// WI-T14 (§6 determinism): the same input twice, and on 1 and 16 threads → identical bytes.
#[test]
fn wi_t14_deterministic_across_threads() {
    let imp = grid(150, 150, 1.0);
    let p = no_cond();
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| to_bytes(&create_world(&imp, &p).unwrap()))
    };
    let one = run(1);
    assert_eq!(one, run(1));
    assert_eq!(one, run(16));
}

/// WI-T15 (§6): shuffled triangles give the same planes and the same source triangles per
/// sector; only the order inside sectors differs.
#[test]
fn wi_t15_permutation_invariance() {
    let imp = grid(60, 60, 1.0);
    let mut shuffled = imp.clone();
    let mut state = 0x2545_F491_4F6C_DD1Du64;
    for i in (1..shuffled.triangles.len()).rev() {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        shuffled
            .triangles
            .swap(i, (state % (i as u64 + 1)) as usize);
    }
    let a = build(&imp, &no_cond());
    let b = build(&shuffled, &no_cond());
    assert_eq!(planes_of(&a.world), planes_of(&b.world));
    assert_eq!(a.sources.len(), b.sources.len());
    for (sa, sb) in a.sources.iter().zip(&b.sources) {
        let mut x: Vec<u32> = sa.tri_source.clone();
        let mut y: Vec<u32> = sb
            .tri_source
            .iter()
            .map(|&t| shuffled.triangles[t as usize].user_data.unwrap())
            .collect();
        x.sort_unstable();
        y.sort_unstable();
        assert_eq!(x, y);
    }
}

// An independent minimal reader: chunk headers only.
fn u32_at(b: &[u8], o: usize) -> u32 {
    u32::from_le_bytes(b[o..o + 4].try_into().unwrap())
}

/// Walks the chunk tree: for every atomic sector (0x09), its struct's counts and triangle
/// index check given the world's material count.
fn minimal_reader(bytes: &[u8]) -> (u32, u32, u32, u32, bool) {
    assert_eq!(u32_at(bytes, 0), 0x0B, "world chunk");
    let ws = 12 + 12; // world struct payload
    let (world_tris, world_sectors) = (u32_at(bytes, ws + 16), u32_at(bytes, ws + 28));
    let format = u32_at(bytes, ws + 36);
    let sets = ((format >> 16) & 0xFF) as usize;
    let mut sectors = 0;
    let mut tris = 0;
    let mut ok = true;
    // Find the material list's slot count (0x08 right after the world struct).
    let ml = 12 + 12 + u32_at(bytes, 16) as usize;
    assert_eq!(u32_at(bytes, ml), 0x08);
    let nm = u32_at(bytes, ml + 24);
    let mut o = 12;
    let end = 12 + u32_at(bytes, 4) as usize;
    // Descend: containers are 0x0B (world, already inside), 0x0A (plane), 0x09 (atomic).
    while o + 12 <= end {
        let (t, size) = (u32_at(bytes, o), u32_at(bytes, o + 4) as usize);
        if t == 0x0A {
            o += 12; // enter the plane container
            continue;
        }
        if t == 0x09 {
            sectors += 1;
            let s = o + 12 + 12;
            let (nt, nv) = (u32_at(bytes, s + 4) as usize, u32_at(bytes, s + 8) as usize);
            tris += nt as u32;
            let mut p = s + 44 + nv * 12;
            if format & 0x10 != 0 {
                p += nv * 4;
            }
            if format & 0x08 != 0 {
                p += nv * 4;
            }
            p += sets * nv * 8;
            for k in 0..nt {
                let q = |i: usize| {
                    u16::from_le_bytes([bytes[p + 8 * k + 2 * i], bytes[p + 8 * k + 2 * i + 1]])
                };
                ok &= (q(0) as usize) < nv && (q(1) as usize) < nv && (q(2) as usize) < nv;
                ok &= u32::from(q(3)) < nm;
            }
        }
        o += 12 + size;
    }
    (sectors, world_sectors, tris, world_tris, ok)
}

/// WI-T16 (§2.9, M10): build → write → read → write is byte-identical, and an independent
/// minimal reader finds N/N sectors, N/N triangles and a valid (v0, v1, v2, mat) layout.
#[test]
fn wi_t16_write_read_write() {
    let imp = grid(50, 40, 1.0);
    let b = build(&imp, &no_cond());
    let bytes = to_bytes(&b.world);
    let back = read_world(&bytes);
    assert_valid(&back);
    assert_eq!(to_bytes(&back), bytes);
    let (s, ws, t, wt, ok) = minimal_reader(&bytes);
    assert_eq!((s, t), (ws, wt));
    assert_eq!(s, b.world.num_world_sectors as u32);
    assert_eq!(t, 4000);
    assert!(ok, "index ranges valid in the (v0, v1, v2, mat) layout");
}

/// WI-T17 (R-WI-W-1): `RpWorldForAllWorldSectors` order = file order = left-first pre-order,
/// and the provenance lists follow it.
#[test]
fn wi_t17_sector_order() {
    let imp = grid(64, 32, 1.0);
    let b = build(&imp, &no_cond());
    let bytes = to_bytes(&b.world);
    // Triangle counts of the atomic-sector chunks in file order.
    let mut counts = Vec::new();
    let mut o = 12;
    while o + 12 <= bytes.len() {
        let (t, size) = (u32_at(&bytes, o), u32_at(&bytes, o + 4) as usize);
        if t == 0x0A {
            o += 12;
            continue;
        }
        if t == 0x09 {
            counts.push(u32_at(&bytes, o + 24 + 4) as usize);
        }
        o += 12 + size;
    }
    let order: Vec<usize> = b
        .world
        .world_sectors()
        .iter()
        .map(|s| s.triangle_count())
        .collect();
    assert_eq!(order, counts);
    let prov: Vec<usize> = b.sources.iter().map(|s| s.tri_source.len()).collect();
    assert_eq!(prov, counts);
    // Left-first pre-order, by an explicit recursive walk.
    fn pre(s: &Sector, out: &mut Vec<usize>) {
        match s {
            Sector::Atomic(w) => out.push(w.triangle_count()),
            Sector::Plane(p) => {
                pre(&p.left, out);
                pre(&p.right, out);
            }
        }
    }
    let mut rec = Vec::new();
    pre(&b.world.root, &mut rec);
    assert_eq!(rec, counts);
}

/// R-WI-W-4 from the tree: every sector whose cell contains `p` (left if p ≤ leftValue,
/// right if p ≥ rightValue), with `ulps` slack.
fn sectors_containing(w: &World, p: V3d, ulps: u32) -> Vec<usize> {
    let mut out = Vec::new();
    let mut next = 0usize;
    fn walk(s: &Sector, p: V3d, ulps: u32, next: &mut usize, out: &mut Vec<usize>) {
        match s {
            Sector::Atomic(_) => {
                out.push(*next);
                *next += 1;
            }
            Sector::Plane(pl) => {
                let a = (pl.plane_type / 4) as usize;
                let le = |x: f32, y: f32| x <= y || within_ulps(x, y, ulps);
                let mut sink = Vec::new();
                let go_l = le(p[a], pl.left_value);
                walk(&pl.left, p, ulps, next, if go_l { out } else { &mut sink });
                let mut sink = Vec::new();
                let go_r = le(pl.right_value, p[a]);
                walk(&pl.right, p, ulps, next, if go_r { out } else { &mut sink });
            }
        }
    }
    walk(&w.root, p, ulps, &mut next, &mut out);
    out
}

/// WI-T18 (R-WI-W-3/4, the containment half): every vertex of sector s lies in a cell set
/// that contains s — exactly for rwkit's worlds, within 2 ulps for RW's.
#[test]
fn wi_t18_vertices_in_their_cells() {
    let mut worlds = vec![(build(&grid(100, 50, 1.0), &no_cond()).world, 0)];
    for rel in CORPUS_WORLDS {
        if let Some(w) = corpus_world(rel) {
            worlds.push((w, 2));
        }
    }
    for (w, ulps) in &worlds {
        for (i, s) in w.world_sectors().iter().enumerate() {
            for v in &s.vertices {
                assert!(sectors_containing(w, *v, *ulps).contains(&i));
            }
        }
    }
}

/// WI-T20 (§3.1): the measurements reproduce the corpus tables.
#[test]
fn wi_t20_corpus_measurements() {
    let cases = [
        // (file, planes, sectors, empty, depth min, depth max, max tris, max verts)
        (
            "rwsdk37/examples/collis1/models/world.bsp",
            8,
            9,
            4,
            2,
            6,
            900,
            494,
        ),
        (
            "rwsdk37/examples/lightmap/models/example.bsp",
            36,
            37,
            15,
            3,
            14,
            987,
            1746,
        ),
        (
            "rwsdk37/examples/uvanim/models/lavawrld.bsp",
            0,
            1,
            0,
            0,
            0,
            1014,
            976,
        ),
        (
            "rwsdk37/viewers/wrldview/models/dungeon.bsp",
            44,
            45,
            16,
            3,
            14,
            996,
            1952,
        ),
    ];
    for (rel, np, ns, ne, dmin, dmax, mt, mv) in cases {
        let Some(w) = corpus_world(rel) else { return };
        let s = measure(&w).summary();
        assert_eq!(
            (
                s.planes,
                s.sectors,
                s.empty_sectors,
                s.depth_min,
                s.depth_max,
                s.max_triangles,
                s.max_vertices
            ),
            (np, ns, ne, dmin, dmax, mt, mv),
            "{rel}"
        );
    }
    if let Some(w) = corpus_world("rwsdk37/examples/lightmap/models/example.bsp") {
        let s = measure(&w).summary();
        assert!(
            (s.max_overlap_left * 100.0 - 24.3).abs() <= 0.1,
            "{}",
            s.max_overlap_left
        );
        assert!(
            (s.max_overlap_right * 100.0 - 23.6).abs() <= 0.1,
            "{}",
            s.max_overlap_right
        );
        assert_eq!((s.split_planes, s.gap_planes, s.cull_planes), (15, 6, 15));
        assert_eq!(s.axes, [9, 17, 10]);
        assert_eq!(s.planes_at_vertex, 15);
    }
    if let Some(w) = corpus_world("rwsdk37/examples/collis1/models/world.bsp") {
        let s = measure(&w).summary();
        assert_eq!((s.split_planes, s.gap_planes, s.cull_planes), (4, 0, 4));
        assert_eq!(s.axes, [2, 4, 2]);
        assert_eq!(s.planes_at_vertex, 4);
        assert!((s.mean_triangles_non_empty - 705.6).abs() < 0.05);
    }
    if let Some(w) = corpus_world("rwsdk37/viewers/wrldview/models/dungeon.bsp") {
        let s = measure(&w).summary();
        assert_eq!((s.split_planes, s.gap_planes, s.cull_planes), (7, 21, 16));
        assert_eq!(s.axes, [18, 7, 19]);
        assert_eq!(s.planes_at_vertex, 26);
    }
}

/// M3 for a plane of a built world: at an exact vertex coordinate under it, or 0.001
/// beyond (a few ulps) the nearest one.
fn m3_holds(p: &rw_world::worldimport::stats::PlaneStats) -> bool {
    p.at_vertex
        || p.offset.is_some_and(|d| {
            let tol = 4.0 * f64::from(f32::EPSILON) * f64::from(p.value.abs().max(1.0));
            (d - 0.001).abs() <= tol
        })
}

/// WI-T21 (§3.4): re-importing each corpus world's triangles with default parameters gives
/// statistics within the comparison bands of RW's own tree, and M3/M5 hold for every plane.
/// Compared: max triangles per sector ≤ 1024, depth ≤ 63, sector count within 0.5–2× of
/// RW's, mean triangles per non-empty sector within 0.5–2×, empty fraction ≤ 60 %.
#[test]
fn wi_t21_rebuild_comparable_to_rw() {
    for rel in [
        "rwsdk37/examples/collis1/models/world.bsp",
        "rwsdk37/examples/lightmap/models/example.bsp",
        "rwsdk37/viewers/wrldview/models/dungeon.bsp",
    ] {
        let Some(w) = corpus_world(rel) else { return };
        let rw = measure(&w).summary();
        let b = build(&input::from_world(&w), &ImportParams::default());
        let st = measure(&b.world);
        let ours = st.summary();
        assert!(ours.max_triangles <= 1024, "{rel}");
        assert!(ours.depth_max <= 63, "{rel}");
        let ratio = ours.sectors as f64 / rw.sectors as f64;
        assert!(
            (0.5..=2.0).contains(&ratio),
            "{rel}: {} vs {} sectors",
            ours.sectors,
            rw.sectors
        );
        let mr = ours.mean_triangles_non_empty / rw.mean_triangles_non_empty;
        assert!((0.5..=2.0).contains(&mr), "{rel}: mean {mr}");
        assert!(
            ours.empty_sectors as f64 <= 0.6 * ours.sectors as f64,
            "{rel}"
        );
        for p in &st.planes {
            assert!(m3_holds(p), "{rel}: M3 plane {p:?}");
        }
        // M5 = R-WI-A-5, checked exactly by validate inside build().
    }
}

/// WI-T22 (R-WI-G-1): a guide with x = 0 at the root and z = 0 on its left child gives
/// exactly those planes; with terminator_check and a 600-triangle guide leaf (max 512) the
/// leaf is refined below.
#[test]
fn wi_t22_guided_build() {
    let mut imp = grid(40, 20, 1.0);
    for v in &mut imp.vertices {
        v.position.x -= 20.0;
        v.position.z -= 10.0;
    }
    // 1600 triangles: x < 0 half (800) cut by z = 0 into 400 + 400; x > 0 half 800.
    let s = guide(world_box_of(&imp), &[(Axis::X, 0.0), (Axis::Z, 0.0)]);
    let p = ImportParams {
        max_world_sector_polygons: 1024,
        ..no_cond()
    };
    let b = build_scheme(&imp, &p, s);
    let planes: Vec<(Axis, f32)> = planes_of(&b.world).iter().map(|p| (p.0, p.1)).collect();
    assert_eq!(planes, vec![(Axis::X, 0.0), (Axis::Z, 0.0)]);
    // Now the right half (x ∈ [0, 20], 800) shrunk to 600 triangles: 15 columns.
    let mut imp2 = grid(35, 20, 1.0);
    for v in &mut imp2.vertices {
        v.position.x -= 20.0;
        v.position.z -= 10.0;
    }
    let s = guide(world_box_of(&imp2), &[(Axis::X, 0.0), (Axis::Z, 0.0)]);
    let p = ImportParams {
        max_world_sector_polygons: 512,
        ..no_cond()
    };
    let b = build_scheme(&imp2, &p, s);
    let planes = planes_of(&b.world);
    assert_eq!((planes[0].0, planes[0].1), (Axis::X, 0.0));
    assert_eq!((planes[1].0, planes[1].1), (Axis::Z, 0.0));
    assert!(planes.len() > 2, "the 600-triangle leaf is refined");
    for s in b.world.world_sectors() {
        assert!(s.triangle_count() <= 512);
    }
}

/// WI-T23 (§2.8): the white paper's scheme — regular iterator (y, 10 samples), balanced
/// evaluator, size terminator 100, terminator_check off.
#[test]
fn wi_t23_white_paper_scheme() {
    // A wall in the x–y plane: x ∈ [0, 50], y ∈ [0, 400], quads of 10.
    let mut imp = ImportWorld::new();
    imp.materials = mats(1);
    for iy in 0..40 {
        for ix in 0..5 {
            let (x, y) = (ix as f32 * 10.0, iy as f32 * 10.0);
            add_tri(
                &mut imp,
                [[x, y, 0.0], [x + 10.0, y, 0.0], [x, y + 10.0, 0.0]],
                0,
            );
            add_tri(
                &mut imp,
                [
                    [x + 10.0, y, 0.0],
                    [x + 10.0, y + 10.0, 0.0],
                    [x, y + 10.0, 0.0],
                ],
                0,
            );
        }
    }
    let scheme = Scheme::Custom(CustomScheme {
        selector: Selector::Evaluate {
            iterator: Box::new(RegularIterator {
                axis: Axis::Y,
                samples: 10,
            }),
            evaluator: Box::new(BalancedEvaluator),
        },
        terminator: Box::new(SizeTerminator(100.0)),
    });
    let p = ImportParams {
        terminator_check: false,
        ..no_cond()
    };
    let b = build_scheme(&imp, &p, scheme);
    let flat = flatten(&b.world);
    assert!(!flat.planes.is_empty());
    for pl in &flat.planes {
        assert_eq!(pl.axis, Axis::Y);
        let (inf, sup) = (pl.cell.inf.y, pl.cell.sup.y);
        let ok = (0..10).any(|k| pl.value == inf + (k as f32) * (sup - inf) / 10.0);
        assert!(
            ok,
            "plane {} value {} is a regular sample of [{inf}, {sup}]",
            pl.index, pl.value
        );
    }
    for s in &flat.sectors {
        assert!(s.cell.sup.y - s.cell.inf.y < 100.0, "{:?}", s.cell);
    }
}

/// WI-T24 (R-WI-T-2): a custom terminator that always says stop: with terminator_check the
/// default criteria still apply (≤ 512 per sector); without, one sector of 10,000.
#[test]
fn wi_t24_terminator_check() {
    let imp = grid(100, 50, 1.0);
    let scheme = || {
        Scheme::Custom(CustomScheme {
            selector: Selector::RwDefault,
            terminator: Box::new(AlwaysTerminator),
        })
    };
    let on = ImportParams {
        max_world_sector_polygons: 512,
        ..no_cond()
    };
    let b = build_scheme(&imp, &on, scheme());
    assert!(b.world.num_world_sectors > 1);
    for s in b.world.world_sectors() {
        assert!(s.triangle_count() <= 512);
    }
    let off = ImportParams {
        terminator_check: false,
        ..on
    };
    let b = build_scheme(&imp, &off, scheme());
    assert_eq!(b.world.num_world_sectors, 1);
    assert_eq!(b.world.num_triangles, 10_000);
}

/// WI-T25 (§2.1, R-WI-PR-1): progress messages 0 (0.0), 1… non-decreasing ≤ 100, 2 (100),
/// 3 (0), 4…, 5 (100); a callback returning false at the first update aborts.
#[test]
fn wi_t25_progress_and_abort() {
    let imp = grid(60, 60, 1.0);
    let mut log: Vec<(ProgressMessage, f32)> = Vec::new();
    let mut cb = |m: ProgressMessage, v: f32| {
        log.push((m, v));
        true
    };
    build_world(
        &imp,
        &no_cond(),
        BuildOptions {
            scheme: Scheme::RwDefault,
            progress: Some(&mut cb),
            hooks: None,
        },
    )
    .unwrap();
    use ProgressMessage::*;
    assert_eq!(log[0], (BspBuildStart, 0.0));
    let end = log.iter().position(|m| m.0 == BspBuildEnd).unwrap();
    assert!(end > 1);
    let mut last = 0.0;
    for &(m, v) in &log[1..end] {
        assert_eq!(m, BspBuildUpdate);
        assert!(v >= last && v <= 100.0);
        last = v;
    }
    assert_eq!(log[end], (BspBuildEnd, 100.0));
    assert_eq!(log[end + 1], (BspCompressStart, 0.0));
    assert!(log[end + 2..log.len() - 1]
        .iter()
        .all(|m| m.0 == BspCompressUpdate));
    assert_eq!(*log.last().unwrap(), (BspCompressEnd, 100.0));
    let mut abort = |m: ProgressMessage, _: f32| m != BspBuildUpdate;
    let r = build_world(
        &imp,
        &no_cond(),
        BuildOptions {
            scheme: Scheme::RwDefault,
            progress: Some(&mut abort),
            hooks: None,
        },
    );
    assert_eq!(r.unwrap_err(), ImportError::Aborted);
}

/// WI-T26 (R-WI-FMT-1): format words and the UV sets streamed per vertex.
#[test]
fn wi_t26_format_words() {
    let imp = grid(4, 4, 1.0);
    for (flags, sets, word, streamed) in [
        (0x34, 0, 0x4001_0034u32, 1usize),
        (0xB0, 0, 0x4002_00B0, 2),
        (0x34, 3, 0x4003_0034, 3),
        (0x36, 0, 0x4001_0034, 1), // rpWORLDPOSITIONS is never streamed
    ] {
        let p = ImportParams {
            flags: WorldFlags(flags),
            num_tex_coord_sets: sets,
            ..no_cond()
        };
        let w = build(&imp, &p).world;
        assert_eq!(w.format, word, "flags {flags:#x} sets {sets}");
        let back = read_world(&to_bytes(&w));
        for s in back.world_sectors() {
            assert_eq!(s.tex_coords.len(), streamed);
            assert!(s.normals.is_some());
            assert!(s.prelit.is_none());
        }
    }
}

/// WI-T27 (§2.6): matListWindowBase 0, triangle matIndex = import material, one strip mesh
/// (flags 1) per material used; empty sectors have BinMesh (0, 0, 0).
#[test]
fn wi_t27_materials_and_binmesh() {
    let imp = grid(40, 40, 1.0);
    let ub = BBox {
        inf: V3d::new(-100.0, -10.0, -100.0),
        sup: V3d::new(140.0, 10.0, 140.0),
    };
    let p = ImportParams {
        flags: WorldFlags(0x3D),
        user_bbox: Some(ub),
        ..no_cond()
    };
    let b = build(&imp, &p);
    let back = read_world(&to_bytes(&b.world));
    let mut empty = 0;
    for (s, src) in back.world_sectors().iter().zip(&b.sources) {
        assert_eq!(s.mat_list_window_base, 0);
        let h: &MeshHeader = s.mesh_header().expect("BinMesh typed");
        if s.triangle_count() == 0 {
            empty += 1;
            assert_eq!((h.flags, h.meshes.len(), h.total_indices()), (0, 0, 0));
            continue;
        }
        let mut used = Vec::new();
        for k in 0..s.triangle_count() {
            let (_, m) = s.triangle(k).unwrap();
            let t = &imp.triangles[src.tri_source[k] as usize];
            assert_eq!(i32::from(m), t.mat_index);
            used.push(m as i32);
        }
        used.sort_unstable();
        used.dedup();
        assert_eq!(h.flags, 1);
        let hm: Vec<i32> = h.meshes.iter().map(|m| m.material).collect();
        assert_eq!(hm, used, "one mesh per material used");
        let mut a: Vec<([u32; 3], i32)> = h.triangles();
        let mut t: Vec<([u32; 3], i32)> = (0..s.triangle_count())
            .map(|k| {
                let (v, m) = s.triangle(k).unwrap();
                (v.map(u32::from), i32::from(m))
            })
            .collect();
        a.sort();
        t.sort();
        assert_eq!(a, t, "the strips describe the sector's triangles");
    }
    assert!(empty > 0, "the user box makes empty sectors");
}

fn t_junction_fixture() -> (ImportWorld, BBox) {
    let mut imp = ImportWorld::new();
    imp.materials = mats(1);
    let p0 = [-3.0, 0.0, 0.0];
    let p1 = [0.5, 0.0, 0.0];
    let p2 = [2.0, 0.0, 1.0];
    let p3 = [-0.3, 0.0, 1.0];
    add_tri(&mut imp, [p0, p3, p1], 0); // x ∈ [−3, 0.5]: split at x = 0
    add_tri(&mut imp, [p1, p3, p2], 0); // x ∈ [−0.3, 2]: whole, right (−0.3 ≥ −0.4)
    let bb = BBox {
        inf: V3d::new(-4.0, -1.0, -1.0),
        sup: V3d::new(4.0, 1.0, 2.0),
    };
    (imp, bb)
}

/// Whether some sector vertex lies strictly inside an edge of a triangle (ε 1e-5).
fn has_t_junction(w: &World) -> bool {
    let sectors = w.world_sectors();
    let verts: Vec<V3d> = sectors
        .iter()
        .flat_map(|s| s.vertices.iter().copied())
        .collect();
    for s in &sectors {
        for k in 0..s.triangle_count() {
            let (v, _) = s.triangle(k).unwrap();
            let p = v.map(|i| s.vertices[i as usize].as_dvec3());
            for e in 0..3 {
                let (a, b) = (p[e], p[(e + 1) % 3]);
                for x in &verts {
                    let x = x.as_dvec3();
                    let d = b - a;
                    let t = (x - a).dot(d) / d.length_squared();
                    if t > 1e-6 && t < 1.0 - 1e-6 && (a + d * t - x).length() <= 1e-5 {
                        return true;
                    }
                }
            }
        }
    }
    false
}

/// WI-T28 (§2.6 step 2): a split triangle next to one kept whole in the overlap: with
/// fix_t_junctions no vertex lies inside another triangle's edge; without, it does.
#[test]
fn wi_t28_t_junctions() {
    let (imp, bb) = t_junction_fixture();
    let base = ImportParams {
        user_bbox: Some(bb),
        max_overlap_percent: 0.1,
        ..no_cond()
    };
    let off = ImportParams {
        fix_t_junctions: false,
        ..base.clone()
    };
    let b = build_scheme(&imp, &off, guide(bb, &[(Axis::X, 0.0)]));
    assert_eq!(b.report.split_polygons, 1);
    assert!(
        has_t_junction(&b.world),
        "without the fix the T-junction remains"
    );
    let b = build_scheme(&imp, &base, guide(bb, &[(Axis::X, 0.0)]));
    assert_eq!(b.report.t_junctions_fixed, 1);
    assert!(!has_t_junction(&b.world));
}

/// WI-T29 (§2.5, `check`): a corpus world with one plane's leftValue patched to value − 1
/// still loads, and validate names the plane.
#[test]
fn wi_t29_validate_reports_patched_plane() {
    let Some(mut w) = corpus_world("rwsdk37/examples/collis1/models/world.bsp") else {
        return;
    };
    assert!(
        validate_with(&w, 2).is_empty(),
        "RW's file is valid within 2 ulps"
    );
    // Patch the second plane in pre-order.
    let mut idx = 0;
    fn patch(s: &mut Sector, idx: &mut usize) {
        if let Sector::Plane(p) = s {
            if *idx == 1 {
                p.left_value = p.value - 1.0;
            }
            *idx += 1;
            patch(&mut p.left, idx);
            patch(&mut p.right, idx);
        }
    }
    patch(&mut w.root, &mut idx);
    let back = read_world(&to_bytes(&w));
    let v = validate_with(&back, 2);
    assert!(
        v.iter().any(|x| x.rule == "R-WI-A-5" && x.plane == Some(1)),
        "{v:?}"
    );
}

// ---------------------------------------------------------------------------------------
// R-WI-IN-1 and hostile input.

/// R-WI-IN-1: bad vertex indices, bad materials and non-finite positions are errors.
#[test]
fn r_wi_in_1_input_validation() {
    let base = grid(2, 2, 1.0);
    let mut w = base.clone();
    w.triangles[3].vert_index[1] = 99;
    assert!(matches!(
        create_world(&w, &no_cond()),
        Err(ImportError::VertexIndex {
            triangle: 3,
            index: 99,
            ..
        })
    ));
    let mut w = base.clone();
    w.triangles[0].vert_index[0] = -1;
    assert!(matches!(
        create_world(&w, &no_cond()),
        Err(ImportError::VertexIndex { .. })
    ));
    let mut w = base.clone();
    w.triangles[2].mat_index = 3;
    assert!(matches!(
        create_world(&w, &no_cond()),
        Err(ImportError::MaterialIndex { triangle: 2, .. })
    ));
    let mut w = base.clone();
    w.triangles[2].mat_index = -1;
    assert!(matches!(
        create_world(&w, &no_cond()),
        Err(ImportError::MaterialIndex { .. })
    ));
    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        let mut w = base.clone();
        w.vertices[4].position.y = bad;
        assert_eq!(
            create_world(&w, &no_cond()).unwrap_err(),
            ImportError::NonFinite { vertex: 4 }
        );
    }
}

/// Degenerate triangles are kept (R-WI-IN-1) unless cullZeroAreaPolygons removes them.
#[test]
fn degenerate_triangles_kept_or_culled() {
    let mut imp = grid(10, 10, 1.0);
    let n = imp.triangles.len();
    imp.vertices.push(ImportVertex::at(V3d::new(3.0, 0.0, 3.0)));
    let k = imp.vertices.len() as i32 - 1;
    imp.triangles.push(ImportTriangle::new([k, k, k], 0));
    imp.triangles.push(ImportTriangle::new([0, 1, 2], 0)); // collinear: (0,0,0),(1,0,0),(2,0,0)
    let b = build(&imp, &no_cond());
    assert_eq!(b.world.num_triangles as usize, n + 2);
    let p = ImportParams {
        cull_zero_area_polygons: true,
        ..no_cond()
    };
    let b = build(&imp, &p);
    assert_eq!(b.world.num_triangles as usize, n);
    assert_eq!(b.report.culled_zero_area, 2);
}

/// Huge but finite coordinates and a tiny size limit: an error, not a hang.
#[test]
fn hostile_size_limit_and_huge_coordinates() {
    let mut imp = ImportWorld::new();
    imp.materials = mats(1);
    add_tri(
        &mut imp,
        [[-3e38, 0.0, 0.0], [3e38, 1.0, 0.0], [0.0, 0.0, 3e38]],
        0,
    );
    add_tri(
        &mut imp,
        [[1.0, 1.0, 1.0], [2.0, 1.0, 1.0], [1.0, 1.0, 2.0]],
        0,
    );
    let b = build(&imp, &no_cond());
    let mut src: Vec<u32> = b
        .sources
        .iter()
        .flat_map(|s| s.tri_source.clone())
        .collect();
    src.sort_unstable();
    src.dedup();
    assert_eq!(
        src,
        vec![0, 1],
        "both triangles (the huge one possibly in pieces)"
    );
    let p = ImportParams {
        world_sector_max_size: 1e-3,
        ..no_cond()
    };
    assert!(matches!(
        create_world(&imp, &p),
        Err(ImportError::TooManySectors { .. })
    ));
}

/// Many coincident triangles well under the hard limits with a small sector limit: the
/// build ends (no partition separates them) with one over-full leaf.
#[test]
fn coincident_triangles_terminate() {
    let imp = stack(3000);
    let b = build(&imp, &no_cond());
    assert_eq!(b.world.num_world_sectors, 1);
    assert_eq!(b.report.forced_splits, 0);
    let b = build_scheme(&imp, &no_cond(), Scheme::Median);
    assert_eq!(b.world.num_triangles, 3000);
}

/// `Scheme::Median` (§6 "Also provided"): valid worlds within the limits.
#[test]
fn median_scheme_builds_valid_worlds() {
    let imp = grid(100, 50, 1.0);
    let p = ImportParams {
        max_world_sector_polygons: 512,
        ..no_cond()
    };
    let b = build_scheme(&imp, &p, Scheme::Median);
    for s in b.world.world_sectors() {
        assert!(s.triangle_count() <= 512);
    }
    assert_eq!(b.world.num_triangles, 10_000);
}

/// calcNormals (§1.4): normals are recomputed from the faces (the grid faces +y).
#[test]
fn calc_normals_recomputes() {
    let imp = grid(4, 4, 1.0);
    let w = build(&imp, &ImportParams::default()).world;
    for s in w.world_sectors() {
        for k in 0..s.vertex_count() {
            assert_eq!(s.normals.as_ref().unwrap()[k], [0, 127, 0, 0]);
        }
    }
    let p = ImportParams {
        calc_normals: false,
        ..no_cond()
    };
    let w = build(&imp, &p).world;
    assert_eq!(
        w.world_sectors()[0].normals.as_ref().unwrap()[0],
        [0, 0, 0, 0]
    );
}

// ---------------------------------------------------------------------------------------
// Sources.

/// A clump's atomics become one import world: every triangle, through the frames' LTMs.
#[test]
fn import_from_corpus_clump() {
    let Some(root) = rw_corpus::root() else {
        return;
    };
    let rel = "rwsdk37/examples/lightmap/models/vase.dff";
    let path = root.join(rel);
    if !path.exists() {
        return;
    }
    let r = RwFile::read(&rw_corpus::read(&root, rel), &Engine::default()).unwrap();
    let clump = r.file.clump().unwrap();
    let (imp, _) = input::from_clump(clump).unwrap();
    let expected: usize = (0..clump.atomics.len())
        .map(|i| clump.atomic_geometry(i).unwrap().triangles.len())
        .sum();
    assert_eq!(imp.triangles.len(), expected);
    let b = build(&imp, &ImportParams::default());
    assert_eq!(b.world.num_triangles as usize, expected);
}

/// A Wavefront OBJ with a .mtl: triangles, materials (colour, texture name), UVs flipped.
#[test]
fn import_from_obj() {
    let d = std::env::temp_dir().join(format!("rw-world-obj-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(
        d.join("m.mtl"),
        "newmtl red\nKd 1 0 0\nd 0.5\nmap_Kd tex/brick.png\nnewmtl blue\nKd 0 0 1\n",
    )
    .unwrap();
    std::fs::write(
        d.join("w.obj"),
        "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 1 0 1\nv 0 0 1\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n\
         o a\nusemtl red\nf 1/1 2/2 3/3 4/4\no b\nusemtl blue\nf 1/1 3/3 2/2\n",
    )
    .unwrap();
    let (imp, c) = input::from_obj_file(&d.join("w.obj")).unwrap();
    assert_eq!(imp.triangles.len(), 3, "a quad (2) and a triangle");
    assert_eq!(imp.materials.len(), 2);
    assert_eq!(
        imp.materials[0].color,
        rw_core::types::Rgba::new(255, 0, 0, 128)
    );
    assert_eq!(
        imp.materials[0].texture.as_ref().unwrap().name.text(),
        "brick"
    );
    assert_eq!(
        imp.materials[1].color,
        rw_core::types::Rgba::new(0, 0, 255, 255)
    );
    assert_eq!(c.tex_coord_sets, 1);
    assert_eq!(imp.triangles[2].mat_index, 1);
    let v3 = imp
        .vertices
        .iter()
        .find(|v| v.position == V3d::new(1.0, 0.0, 1.0))
        .unwrap();
    assert_eq!(
        (v3.tex_coords[0].u, v3.tex_coords[0].v),
        (1.0, 0.0),
        "v flipped: 1 − 1"
    );
    let b = build(&imp, &ImportParams::default());
    assert_eq!(b.world.num_triangles, 3);
    assert!(input::from_obj_file(&d.join("missing.obj")).is_err());
}

/// Hostile soups: random triangles mixing duplicates, degenerates, needles, huge and tiny
/// coordinates, with random limits and overlap: every build ends, never panics, and the
/// result validates (or a documented error is returned).
#[test]
fn hostile_random_soups_validate() {
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    for round in 0..40 {
        let mut imp = ImportWorld::new();
        imp.materials = mats(4);
        let scale = [1e-3f32, 1.0, 1e3, 1e6][round % 4];
        let n = 50 + (next() % 400) as usize;
        for _ in 0..n {
            let kind = next() % 8;
            let mut p = [[0.0f32; 3]; 3];
            for q in &mut p {
                for c in q.iter_mut() {
                    *c = ((next() % 2001) as f32 - 1000.0) / 1000.0 * scale;
                }
            }
            match kind {
                0 => p[1] = p[0],                      // degenerate
                1 => p[2] = p[1],                      // degenerate
                2 => p = [p[0], p[0], p[0]],           // a point
                3 => p[2][0] = p[0][0] + scale * 1e-6, // needle
                _ => {}
            }
            let t = add_tri(&mut imp, p, (next() % 4) as i32);
            if next() % 5 == 0 {
                let dup = imp.triangles[t];
                imp.triangles.push(dup); // coincident duplicate
            }
        }
        let p = ImportParams {
            max_world_sector_polygons: 1 + (next() % 64) as i32,
            max_overlap_percent: (next() % 5) as f32 * 0.25,
            fix_t_junctions: next() % 2 == 0,
            ..no_cond()
        };
        let scheme = if round % 3 == 0 {
            Scheme::Median
        } else {
            Scheme::RwDefault
        };
        let b = build_scheme(&imp, &p, scheme);
        let mut src: Vec<u32> = b
            .sources
            .iter()
            .flat_map(|s| s.tri_source.clone())
            .collect();
        src.sort_unstable();
        src.dedup();
        assert_eq!(
            src.len(),
            imp.triangles.len(),
            "round {round}: every triangle placed"
        );
        let back = read_world(&to_bytes(&b.world));
        assert_valid(&back);
    }
}

/// The §6 cost of a world's tree, computed from the streamed tree: a leaf costs
/// C_sector + n·C_tri (64 + n; 0 when empty), a plane C_trav + Σ SA(cell_c)/SA(cell)·C(c) +
/// w_mat · (materials in both subtrees), with C_trav = 1, w_mat = 8.
fn sah_cost(w: &World) -> f64 {
    fn sa(b: &BBox) -> f64 {
        let d = (b.sup - b.inf).as_dvec3();
        2.0 * (d.x * d.y + d.y * d.z + d.z * d.x)
    }
    fn mats_of(s: &Sector, out: &mut Vec<u16>) {
        match s {
            Sector::Atomic(w) => {
                for k in 0..w.triangle_count() {
                    out.push(w.triangle(k).unwrap().1);
                }
            }
            Sector::Plane(p) => {
                mats_of(&p.left, out);
                mats_of(&p.right, out);
            }
        }
    }
    fn cost(s: &Sector, cell: BBox) -> f64 {
        match s {
            Sector::Atomic(w) => {
                let n = w.triangle_count() as f64;
                if n > 0.0 {
                    64.0 + n
                } else {
                    0.0
                }
            }
            Sector::Plane(p) => {
                let a = (p.plane_type / 4) as usize;
                let mut lc = cell;
                lc.sup[a] = p.left_value;
                let mut rc = cell;
                rc.inf[a] = p.right_value;
                let (mut lm, mut rm) = (Vec::new(), Vec::new());
                mats_of(&p.left, &mut lm);
                mats_of(&p.right, &mut rm);
                lm.sort_unstable();
                lm.dedup();
                rm.sort_unstable();
                rm.dedup();
                let both = lm.iter().filter(|m| rm.contains(m)).count() as f64;
                let s0 = sa(&cell);
                let (fl, fr) = if s0 > 0.0 {
                    (sa(&lc) / s0, sa(&rc) / s0)
                } else {
                    (1.0, 1.0)
                };
                1.0 + fl * cost(&p.left, lc) + fr * cost(&p.right, rc) + 8.0 * both
            }
        }
    }
    cost(&w.root, w.bounding_box())
}

/// WI-T30 (§6): `Scheme::Sah` on a grid plus a dense 5,000-triangle statue: valid, ≤ 1024
/// triangles per sector, and an SAH cost no higher than RwDefault's on the same input.
#[test]
fn wi_t30_sah_scheme() {
    let mut imp = grid(100, 100, 1.0);
    // The statue: a 50 × 50 wall of tiny quads at z = 50, x ∈ [49, 51], y ∈ [0, 2].
    for iy in 0..50 {
        for ix in 0..50 {
            let (x, y) = (49.0 + ix as f32 * 0.04, iy as f32 * 0.04);
            add_tri(
                &mut imp,
                [[x, y, 50.0], [x + 0.04, y, 50.0], [x, y + 0.04, 50.0]],
                1,
            );
            add_tri(
                &mut imp,
                [
                    [x + 0.04, y, 50.0],
                    [x + 0.04, y + 0.04, 50.0],
                    [x, y + 0.04, 50.0],
                ],
                1,
            );
        }
    }
    assert_eq!(imp.triangles.len(), 25_000);
    let sah = build_scheme(&imp, &no_cond(), Scheme::Sah);
    for s in sah.world.world_sectors() {
        assert!(s.triangle_count() <= 1024);
    }
    let rw = build(&imp, &no_cond());
    let (cs, cr) = (sah_cost(&sah.world), sah_cost(&rw.world));
    assert!(cs <= cr, "SAH cost {cs} vs RwDefault {cr}");
    eprintln!(
        "WI-T30 cost: Sah {cs:.1}, RwDefault {cr:.1}; sectors {} vs {}",
        sah.world.num_world_sectors, rw.world.num_world_sectors
    );
    let mut src: Vec<u32> = sah
        .sources
        .iter()
        .flat_map(|s| s.tri_source.clone())
        .collect();
    src.sort_unstable();
    src.dedup();
    assert_eq!(
        src.len(),
        25_000,
        "every triangle placed (some clipped into pieces)"
    );
}

/// `RtWorldImportCreateGeometry` (§1.1): one geometry with the used vertices in first-use
/// order, the import's materials and meshes; more than 65535 vertices is an error.
#[test]
fn create_geometry_single_geometry() {
    let imp = grid(10, 10, 1.0);
    let g = rw_world::worldimport::create_geometry(&imp, &no_cond()).unwrap();
    assert_eq!(g.vertex_count(), 121);
    assert_eq!(g.triangles.len(), 200);
    assert_eq!(
        g.format & 0xFF,
        0x3E,
        "world flags 0x3C plus rpGEOMETRYPOSITIONS"
    );
    assert_eq!(g.num_tex_coord_sets(), 1);
    assert_eq!(g.materials.len(), 3);
    // First use: triangle 0 is (a, d, b) = grid vertices 0, 11, 1.
    assert_eq!(g.triangles[0].vertices, [0, 1, 2]);
    assert_eq!(g.morph_targets[0].vertices[1], V3d::new(0.0, 0.0, 1.0));
    for (k, t) in g.triangles.iter().enumerate() {
        assert_eq!(i32::from(t.material), imp.triangles[k].mat_index);
    }
    let mut mesh = g.mesh_header().unwrap().triangles();
    let mut tris: Vec<([u32; 3], i32)> = g
        .triangles
        .iter()
        .map(|t| (t.vertices.map(u32::from), i32::from(t.material)))
        .collect();
    mesh.sort();
    tris.sort();
    assert_eq!(mesh, tris);
    let mut w = rw_core::stream::Writer::new();
    g.write(&Engine::default(), &mut w).unwrap();
    assert!(w.len() > 121 * 12);
    let big = grid(300, 300, 1.0);
    assert!(matches!(
        rw_world::worldimport::create_geometry(&big, &no_cond()),
        Err(ImportError::Assemble(_))
    ));
}

/// R-WI-G-1 with a bad guide: a plane outside the build sector's strict cell is an error.
#[test]
fn guided_plane_outside_its_cell_is_an_error() {
    let imp = grid(10, 10, 1.0);
    let s = guide(world_box_of(&imp), &[(Axis::X, 5.0), (Axis::X, 7.0)]);
    let r = build_world(
        &imp,
        &no_cond(),
        BuildOptions {
            scheme: s,
            ..BuildOptions::default()
        },
    );
    assert!(matches!(
        r,
        Err(ImportError::InvalidGuide { axis: Axis::X, .. })
    ));
}
