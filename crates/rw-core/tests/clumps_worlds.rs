//! Acceptance tests of the core spec for lights, cameras and worlds (`spec/core-volume1.md`
//! §5): AT-31 (lights), AT-32 (cameras), AT-35 (collis1), AT-36 (dungeon, PVS passthrough),
//! AT-37 (example.bsp, 2 UV sets), AT-38 (packed normals), AT-39 (sector triangle-order
//! fallback), AT-40 (old world Struct), and the corpus-wide world rules R-WO-2/3/9, R-WO-4
//! (plane values) and R-WO-5 (sector boxes).
//!
//! Expected numbers are the spec's literals; synthetic worlds are built with rw-core's writers.

mod common;
mod support;

use rw_core::light::kind;
use rw_core::material::{Material, MaterialList};
use rw_core::stream::{LibraryId, Writer};
use rw_core::types::{BBox, V3d};
use rw_core::world::{PlaneSector, Sector, TriangleOrder, World, WorldSector};
use rw_core::{Engine, RwFile};

fn read_file(rel: &str) -> Option<(Vec<u8>, RwFile)> {
    let root = common::corpus()?;
    let bytes = common::read(&root, rel);
    let out = RwFile::read(&bytes, &Engine::default()).unwrap_or_else(|e| panic!("{rel}: {e}"));
    Some((bytes, out.file))
}

fn close(a: f32, b: f32) -> bool {
    (a - b).abs() <= 1e-4
}

fn assert_v3(v: V3d, want: [f32; 3]) {
    for (a, b) in v.to_array().into_iter().zip(want) {
        assert!(close(a, b), "{v:?} != {want:?}");
    }
}

/// The words of a payload.
fn words(b: &[u8]) -> Vec<u32> {
    b.chunks_exact(4)
        .map(|c| u32::from_le_bytes(c.try_into().unwrap()))
        .collect()
}

/// AT-31 (R-LI-1/2): lights of `tunnel.dff` and `example.dff`.
#[test]
fn at_31_lights() {
    if let Some((bytes, file)) = read_file("rwsdk37/examples/uvanim/models/tunnel.dff") {
        let c = file.clump().unwrap();
        assert_eq!(c.frame_list().unwrap().0.frames.len(), 6);
        let frames: Vec<i32> = c.atomics.iter().map(|a| a.frame).collect();
        assert_eq!(frames, vec![3, 1]);
        assert_eq!(c.lights.len(), 2);
        let l = &c.lights[0];
        assert_eq!(l.frame, 2);
        assert_eq!(l.object.light_type, kind::AMBIENT);
        assert_eq!(l.object.flags, 3);
        let col = l.object.color;
        assert!(close(col.r, 0.855) && close(col.g, 0.855) && close(col.b, 0.9));
        assert_eq!(col.a, 1.0, "alpha is not streamed");
        let l = &c.lights[1];
        assert_eq!(l.frame, 4);
        assert_eq!(l.object.light_type, kind::DIRECTIONAL);
        assert_eq!(l.object.flags, 3);
        let col = l.object.color;
        assert!(close(col.r, 0.7) && close(col.g, 0.7) && close(col.b, 0.7));
        assert_eq!(c.cameras.len(), 1);
        assert_eq!(c.cameras[0].frame, 5);
        // L-16: light 1's Struct payload.
        let light = support::path(&bytes, &[(0x12, 0), (0x01, 0)]);
        assert_eq!(
            words(light.bytes(&bytes)),
            vec![0, 0x3F5A_E147, 0x3F5A_E147, 0x3F66_6666, 0, 0x0002_0003]
        );
    }
    if let Some((_, file)) = read_file("rwsdk37/examples/lightmap/models/example/example.dff") {
        let c = file.clump().unwrap();
        assert_eq!(c.frame_list().unwrap().0.frames.len(), 21);
        assert!(c.atomics.is_empty());
        assert!(c.geometries().is_empty());
        assert_eq!(c.lights.len(), 20);
        let directional: Vec<_> = c
            .lights
            .iter()
            .filter(|l| l.object.light_type == kind::DIRECTIONAL)
            .collect();
        assert_eq!(directional.len(), 18);
        assert!(directional.iter().all(|l| l.object.flags == 0));
        let soft: Vec<_> = c
            .lights
            .iter()
            .filter(|l| l.object.light_type == kind::SPOT_SOFT)
            .collect();
        assert_eq!(soft.len(), 1);
        assert_eq!(soft[0].frame, 19);
        assert_eq!(soft[0].object.radius, 12000.0);
        assert!(close(soft[0].object.minus_cos_angle(), -0.900_968_8));
        assert!(close(soft[0].object.cone_angle(), 0.448_799));
        // 25.714° is printed to 3 decimals: within half a unit of its last digit.
        assert!((soft[0].object.cone_angle().to_degrees() - 25.714).abs() < 5e-4);
        let point: Vec<_> = c
            .lights
            .iter()
            .filter(|l| l.object.light_type == kind::POINT)
            .collect();
        assert_eq!(point.len(), 1);
        assert_eq!(point[0].frame, 20);
        assert_eq!(point[0].object.radius, 4000.0);
    }
}

/// AT-32 (R-CA-1): cameras of `lavacam.dff` and `tunnel.dff`.
#[test]
fn at_32_cameras() {
    if let Some((_, file)) = read_file("rwsdk37/examples/uvanim/models/lavacam.dff") {
        let c = file.clump().unwrap();
        assert_eq!(c.frame_list().unwrap().0.frames.len(), 3);
        assert!(c.atomics.is_empty());
        assert_eq!(c.cameras.len(), 1);
        assert_eq!(c.cameras[0].frame, 2);
        let cam = &c.cameras[0].object;
        assert!(close(cam.view_window.x, 0.414_213_57));
        assert!(close(cam.view_window.y, 0.310_660_18));
        assert!(close(cam.view_window.x, 22.5f32.to_radians().tan()));
        assert!(close(cam.view_window.y, 0.75 * cam.view_window.x));
        assert_eq!(cam.view_offset.to_array(), [0.0, 0.0]);
        assert!(close(cam.near, 0.883_334));
        assert!(close(cam.far, 265.0002));
        assert!(close(cam.fog, 0.883_334));
        assert_eq!(cam.fog.to_bits(), cam.near.to_bits(), "fog = near");
        assert_eq!(cam.projection, rw_core::camera::PERSPECTIVE);
    }
    if let Some((bytes, file)) = read_file("rwsdk37/examples/uvanim/models/tunnel.dff") {
        let cam = &file.clump().unwrap().cameras[0].object;
        assert!(close(cam.near, 41.871_845));
        assert!((cam.far - 12561.554).abs() < 1e-2);
        // L-17: the camera Struct payload.
        let st = support::path(&bytes, &[(0x05, 0), (0x01, 0)]);
        assert_eq!(
            words(st.bytes(&bytes)),
            vec![
                0x3ED4_13CD,
                0x3E9F_0EDA,
                0,
                0,
                0x4227_7CC5,
                0x4644_4637,
                0x4227_7CC5,
                1
            ]
        );
    }
}

fn texture_names(w: &World) -> Vec<String> {
    w.materials
        .iter()
        .map(|m| {
            m.texture
                .as_ref()
                .map(|t| t.name.text())
                .unwrap_or_default()
        })
        .collect()
}

fn triangle_counts(w: &World) -> Vec<usize> {
    w.world_sectors()
        .iter()
        .map(|s| s.triangle_count())
        .collect()
}

fn empty_sectors(w: &World) -> usize {
    w.world_sectors()
        .iter()
        .filter(|s| s.vertex_count() == 0 && s.triangle_count() == 0)
        .count()
}

fn root_plane(w: &World) -> &PlaneSector {
    match &w.root {
        Sector::Plane(p) => p,
        Sector::Atomic(_) => panic!("the root is a plane sector"),
    }
}

/// AT-35 (R-WO-2/3/4/5): `examples/collis1/models/world.bsp`.
#[test]
fn at_35_collis1() {
    let Some((bytes, file)) = read_file("rwsdk37/examples/collis1/models/world.bsp") else {
        return;
    };
    let w = file.world().unwrap();
    assert_eq!(w.root_is_world_sector, 0);
    assert_eq!(
        w.inv_world_origin.to_array().map(f32::to_bits),
        [0x8000_0000; 3],
        "origin (−0, −0, −0)"
    );
    assert_eq!(w.root.plane_sectors().len(), 8);
    assert_eq!(w.world_sectors().len(), 9);
    assert_eq!(empty_sectors(w), 4);
    assert_eq!((w.num_plane_sectors, w.num_world_sectors), (8, 9));
    assert_eq!((w.num_triangles, w.num_vertices), (3528, 2024));
    assert_eq!(w.col_sector_size, 0);
    assert_eq!(w.format, 0x4001_0035);
    assert_eq!(texture_names(w), vec!["grass2", "grass3"]);
    assert_eq!(
        triangle_counts(w),
        vec![612, 900, 0, 816, 0, 0, 400, 0, 800]
    );
    let b = w.bbox.expect("64-byte struct");
    assert_v3(b.sup, [250.00003, 25.440107, 250.00003]);
    assert_v3(b.inf, [-250.00002, -28.816895, -250.00003]);
    let p = root_plane(w);
    assert_eq!(p.plane_type, 0, "x");
    assert!(close(p.value, -35.714283));
    assert!(close(p.left_value, -35.714275));
    assert!(close(p.right_value, -35.714283));
    // L-23: the first triangles are (0,1,2) and (0,2,3), material 0. The spec prints the
    // second as `0 2 3 0`; the file stores `2 3 0 0` (in all five non-empty sectors), the same
    // triangle rotated (same winding). Assert what the file holds.
    let s = w.world_sectors()[0];
    assert_eq!(s.triangles_raw[..2], [[0, 1, 2, 0], [2, 3, 0, 0]]);
    assert_eq!(s.triangle(0), Some(([0, 1, 2], 0)));
    assert_eq!(s.triangle(1), Some(([2, 3, 0], 0)), "(0, 2, 3) rotated");
    let engine = Engine::default();
    assert_eq!(file.to_bytes(&engine).unwrap(), bytes);
}

/// AT-36: `viewers/wrldview/models/dungeon.bsp`, PVS data passed through.
#[test]
fn at_36_dungeon() {
    let Some((bytes, file)) = read_file("rwsdk37/viewers/wrldview/models/dungeon.bsp") else {
        return;
    };
    let w = file.world().unwrap();
    assert_eq!(w.root.plane_sectors().len(), 44);
    assert_eq!(w.world_sectors().len(), 45);
    assert_eq!(empty_sectors(w), 16);
    assert_eq!((w.num_triangles, w.num_vertices), (9303, 18593));
    assert_eq!(w.num_materials(), 31);
    assert_eq!(w.format, 0x4001_003C);
    let b = w.bbox.unwrap();
    assert_v3(b.sup, [92.0, 20.0, 96.50757]);
    assert_v3(b.inf, [46.0, 10.0, 48.253784]);
    assert!(w.extension.raw(0x12A).is_some(), "world PVS kept raw");
    for (i, s) in w.world_sectors().iter().enumerate() {
        assert!(s.extension.raw(0x12A).is_some(), "sector {i} PVS kept raw");
    }
    // L-22: the root plane.
    let p = root_plane(w);
    assert_eq!(p.plane_type, 4, "y");
    assert_eq!(p.value, 18.0);
    assert_eq!((p.left_is_world_sector, p.right_is_world_sector), (0, 0));
    assert!(matches!(p.left, Sector::Plane(_)) && matches!(p.right, Sector::Plane(_)));
    assert!(close(p.left_value, 18.000408));
    assert!(close(p.right_value, 17.999489));
    assert_eq!(file.to_bytes(&Engine::default()).unwrap(), bytes);
}

/// AT-37: `lightmap/models/example.bsp`, two UV sets.
#[test]
fn at_37_example_bsp() {
    let Some((bytes, file)) = read_file("rwsdk37/examples/lightmap/models/example.bsp") else {
        return;
    };
    let w = file.world().unwrap();
    assert_eq!(w.root.plane_sectors().len(), 36);
    assert_eq!(w.world_sectors().len(), 37);
    assert_eq!(empty_sectors(w), 15);
    assert_eq!((w.num_triangles, w.num_vertices), (10943, 18246));
    assert_eq!(w.num_materials(), 26);
    assert_eq!(w.format, 0x4002_00F9);
    for s in w.world_sectors() {
        assert_eq!(s.tex_coords.len(), 2);
        assert!(s.normals.is_some() && s.prelit.is_some());
    }
    assert_eq!(file.to_bytes(&Engine::default()).unwrap(), bytes);
}

/// AT-38 (R-WO-7): packed normals of `uvanim/models/lavawrld.bsp`.
#[test]
fn at_38_packed_normals() {
    let Some((bytes, file)) = read_file("rwsdk37/examples/uvanim/models/lavawrld.bsp") else {
        return;
    };
    let w = file.world().unwrap();
    assert_eq!(w.format, 0x4001_003D);
    assert!(matches!(w.root, Sector::Atomic(_)));
    let sectors = w.world_sectors();
    assert_eq!(sectors.len(), 1);
    let s = sectors[0];
    assert_eq!((s.triangle_count(), s.vertex_count()), (1014, 976));
    let normals = s.normals.as_ref().unwrap();
    assert_eq!(normals[0], [0x18, 0x60, 0x50, 0xCD], "pad 0xCD kept");
    assert_eq!(
        s.normal(0).unwrap(),
        V3d::new(24.0, 96.0, 80.0) / 127.0,
        "(24, 96, 80) / 127"
    );
    assert_eq!(
        s.prelit.as_ref().unwrap()[0],
        rw_core::types::Rgba::new(0x43, 0, 0, 0xFF)
    );
    assert_eq!(s.triangle(0), Some(([0, 1, 2], 0)));
    assert_eq!(s.triangle(1), Some(([3, 4, 2], 0)));
    for i in 0..s.vertex_count() {
        let l = s.normal(i).unwrap().length();
        assert!((l - 1.0).abs() <= 0.02, "normal {i} has length {l}");
    }
    assert_eq!(file.to_bytes(&Engine::default()).unwrap(), bytes);
}

/// A synthetic world with one atomic sector of 4 vertices (positions only) and `materials`
/// materials, every chunk stamped `lib`; the sector stores `tris` as raw u16 quadruples and a
/// BinMesh list of `mesh` for material `mesh_material`.
fn synthetic_world(
    lib: LibraryId,
    materials: usize,
    tris: &[[u16; 4]],
    mesh_material: i32,
    mesh: &[u32],
) -> Vec<u8> {
    let engine = Engine::default();
    let verts = [V3d::ZERO, V3d::X, V3d::Y, V3d::Z];
    let mut w = Writer::new();
    let world = w.begin(0x0B, lib);
    let st = w.begin(0x01, lib);
    w.i32(1); // root is a world sector
    w.v3d(V3d::ZERO);
    w.i32(tris.len() as i32);
    w.i32(verts.len() as i32);
    w.i32(0); // plane sectors
    w.i32(1); // world sectors
    w.i32(0); // colSectorSize
    w.u32(0x4000_0002); // POSITIONS | SECTORSOVERLAP
    w.v3d(V3d::ONE); // sup
    w.v3d(V3d::ZERO); // inf
    w.end(st);
    let mut list = MaterialList::new(lib);
    for _ in 0..materials {
        list.push(Material::new(lib));
    }
    list.write(&engine, &mut w).unwrap();
    let sector = w.begin(0x09, lib);
    let st = w.begin(0x01, lib);
    w.i32(0); // matListWindowBase
    w.i32(tris.len() as i32);
    w.i32(verts.len() as i32);
    w.v3d(V3d::ZERO); // inf
    w.v3d(V3d::ONE); // sup
    w.u32(0x0091_A7B0); // collSectorPresent (garbage, P-4)
    w.u32(0);
    w.v3d_array(&verts);
    w.u16x4_array(tris);
    w.end(st);
    let ext = w.begin(0x03, lib);
    let bm = w.begin(0x50E, lib);
    w.u32(0); // list
    w.u32(1);
    w.u32(mesh.len() as u32);
    w.u32(mesh.len() as u32);
    w.i32(mesh_material);
    w.u32_array(mesh);
    w.end(bm);
    w.end(ext);
    w.end(sector);
    let ext = w.begin(0x03, lib);
    w.end(ext);
    w.end(world);
    w.into_bytes()
}

fn only_sector(file: &RwFile) -> &WorldSector {
    file.world().unwrap().world_sectors()[0]
}

/// AT-39 (R-WO-8): the sector triangle-order fallback.
#[test]
fn at_39_triangle_order_fallback() {
    let engine = Engine::default();
    let v37 = LibraryId::pack(0x37002, 0xFFFF);
    let v34 = LibraryId::pack(0x34003, 0xFFFF);
    assert_eq!(v34, LibraryId(0x1003_FFFF));
    // Written mat-first; read mat-last the material indices 3 and 2 exceed the 1 slot.
    let tris = [[0u16, 1, 2, 3], [0, 3, 1, 2]];
    let bytes = synthetic_world(v37, 1, &tris, 0, &[1, 2, 3, 3, 1, 2]);
    let out = RwFile::read(&bytes, &engine).unwrap();
    let s = only_sector(&out.file);
    assert_eq!(s.triangle_order, TriangleOrder::MaterialFirst);
    assert_eq!(s.triangle(0), Some(([1, 2, 3], 0)));
    assert_eq!(s.triangle(1), Some(([3, 1, 2], 0)));
    assert_eq!(s.triangles_raw, tris.to_vec());
    assert_eq!(out.diagnostics.len(), 1, "{:?}", out.diagnostics);
    assert!(out.diagnostics[0].path.contains("atomic sector"));
    assert!(!out.diagnostics[0].invalid);
    assert_eq!(out.file.to_bytes(&engine).unwrap(), bytes, "raw words kept");

    // Valid both ways (4 slots): the version decides, without a diagnostic.
    let tris = [[0u16, 1, 2, 3]];
    for (lib, order) in [
        (v34, TriangleOrder::MaterialFirst),
        (v37, TriangleOrder::MaterialLast),
    ] {
        let bytes = synthetic_world(lib, 4, &tris, 0, &[1, 2, 3]);
        let out = RwFile::read(&bytes, &engine).unwrap();
        let s = only_sector(&out.file);
        assert_eq!(s.triangle_order, order, "{lib:?}");
        assert!(out.diagnostics.is_empty(), "{:?}", out.diagnostics);
        assert_eq!(out.file.to_bytes(&engine).unwrap(), bytes);
    }
    // A 3.4.0.3 sector valid only mat-first is read mat-first without a diagnostic.
    let tris = [[0u16, 1, 2, 3], [0, 3, 1, 2]];
    let bytes = synthetic_world(v34, 1, &tris, 0, &[1, 2, 3, 3, 1, 2]);
    let out = RwFile::read(&bytes, &engine).unwrap();
    assert_eq!(
        only_sector(&out.file).triangle_order,
        TriangleOrder::MaterialFirst
    );
    assert!(out.diagnostics.is_empty(), "{:?}", out.diagnostics);
    assert_eq!(out.file.to_bytes(&engine).unwrap(), bytes);
}

/// A world with the old 52-byte Struct at 0x34000 (`extra` bytes appended to the Struct) and
/// one empty sector.
fn old_world(extra: &[u8]) -> Vec<u8> {
    let engine = Engine::default();
    let lib = LibraryId::pack(0x34000, 0xFFFF);
    let mut w = Writer::new();
    let world = w.begin(0x0B, lib);
    let st = w.begin(0x01, lib);
    w.i32(1);
    w.v3d(V3d::splat(-0.0));
    w.f32(0.5); // ambient
    w.f32(0.25); // specular
    w.f32(0.125); // diffuse
    w.i32(0);
    w.i32(0);
    w.i32(0);
    w.i32(1);
    w.i32(0);
    w.u32(0x4000_0002);
    w.bytes(extra);
    w.end(st);
    let mut list = MaterialList::new(lib);
    list.push(Material::new(lib));
    list.write(&engine, &mut w).unwrap();
    let sector = w.begin(0x09, lib);
    let st = w.begin(0x01, lib);
    for _ in 0..3 {
        w.i32(0);
    }
    w.v3d(V3d::splat(-1.0));
    w.v3d(V3d::ONE);
    w.u32(0);
    w.u32(0);
    w.end(st);
    let ext = w.begin(0x03, lib);
    let bm = w.begin(0x50E, lib);
    w.u32_array(&[0, 0, 0]);
    w.end(bm);
    w.end(ext);
    w.end(sector);
    let ext = w.begin(0x03, lib);
    w.end(ext);
    w.end(world);
    w.into_bytes()
}

/// AT-40 (R-VG-7): the old 52-byte world Struct.
#[test]
fn at_40_old_world_struct() {
    let engine = Engine::default();
    let bytes = old_world(&[]);
    let st = support::path(&bytes, &[(0x01, 0)]);
    assert_eq!(st.size, 52);
    assert_eq!(LibraryId(st.stamp).version(), 0x34000);
    let out = RwFile::read(&bytes, &engine).unwrap();
    let w = out.file.world().unwrap();
    let sp = w.surface_props.expect("surface props of the old layout");
    assert_eq!((sp.ambient, sp.specular, sp.diffuse), (0.5, 0.25, 0.125));
    assert!(w.bbox.is_none());
    assert_eq!(w.num_world_sectors, 1);
    assert_eq!(w.format, 0x4000_0002);
    assert_eq!(out.file.to_bytes(&engine).unwrap(), bytes);

    let bytes = old_world(&[0; 8]);
    assert_eq!(support::path(&bytes, &[(0x01, 0)]).size, 60);
    let e = RwFile::read(&bytes, &engine).expect_err("a 60-byte world Struct");
    assert_eq!(e.path(), "world/struct", "{e}");
}

/// The corpus worlds.
fn corpus_worlds() -> Vec<(String, World)> {
    let Some(root) = common::corpus() else {
        return Vec::new();
    };
    let engine = Engine::default();
    let mut out = Vec::new();
    for f in common::corpus_files(&root) {
        let bytes = std::fs::read(&f).unwrap();
        let file = RwFile::read(&bytes, &engine).unwrap().file;
        if let Some(w) = file.world() {
            let rel = f.strip_prefix(&root).unwrap().display().to_string();
            out.push((rel, w.clone()));
        }
    }
    out
}

/// Exact per-axis min/max of points, with plain comparisons.
fn vertex_box(points: &[V3d]) -> ([f32; 3], [f32; 3]) {
    let mut inf = points[0].to_array();
    let mut sup = inf;
    for p in points {
        for (k, x) in p.to_array().into_iter().enumerate() {
            if x < inf[k] {
                inf[k] = x;
            }
            if x > sup[k] {
                sup[k] = x;
            }
        }
    }
    (inf, sup)
}

fn bits(v: [f32; 3]) -> [u32; 3] {
    v.map(f32::to_bits)
}

/// R-WO-2/3/9 over the corpus: 7 worlds, 88 plane sectors, 95 atomic sectors; flags agree with
/// the child types; totals match; SECTORSOVERLAP set, colSectorSize 0, origin −0.
#[test]
fn r_wo_2_3_9_corpus_worlds() {
    let worlds = corpus_worlds();
    if worlds.is_empty() {
        return;
    }
    assert_eq!(worlds.len(), 7);
    let (mut planes, mut sectors) = (0, 0);
    for (rel, w) in &worlds {
        let ps = w.root.plane_sectors();
        let ws = w.world_sectors();
        planes += ps.len();
        sectors += ws.len();
        for p in &ps {
            assert_eq!(
                p.left_is_world_sector != 0,
                matches!(p.left, Sector::Atomic(_))
            );
            assert_eq!(
                p.right_is_world_sector != 0,
                matches!(p.right, Sector::Atomic(_))
            );
        }
        assert_eq!(
            w.root_is_world_sector != 0,
            matches!(w.root, Sector::Atomic(_))
        );
        let tris: usize = ws.iter().map(|s| s.triangle_count()).sum();
        let verts: usize = ws.iter().map(|s| s.vertex_count()).sum();
        assert_eq!(w.num_triangles as usize, tris, "{rel}");
        assert_eq!(w.num_vertices as usize, verts, "{rel}");
        assert_eq!(w.num_plane_sectors as usize, ps.len(), "{rel}");
        assert_eq!(w.num_world_sectors as usize, ws.len(), "{rel}");
        assert_ne!(w.format & 0x4000_0000, 0, "{rel}");
        assert_eq!(w.col_sector_size, 0, "{rel}");
        assert_eq!(
            bits(w.inv_world_origin.to_array()),
            [0x8000_0000; 3],
            "{rel}"
        );
    }
    assert_eq!((planes, sectors), (88, 95));
}

/// R-WO-5: non-empty sectors store their vertex box, empty ones the region the planes above
/// cut from the world box, and the world box is the vertex bound of all sectors (bitwise).
#[test]
fn r_wo_5_sector_boxes() {
    let worlds = corpus_worlds();
    if worlds.is_empty() {
        return;
    }
    fn visit(
        s: &Sector,
        region: BBox,
        rel: &str,
        counts: &mut (usize, usize),
        failures: &mut Vec<String>,
    ) {
        match s {
            Sector::Atomic(a) => {
                let (inf, sup) = if a.vertices.is_empty() {
                    counts.1 += 1;
                    (region.inf.to_array(), region.sup.to_array())
                } else {
                    counts.0 += 1;
                    vertex_box(&a.vertices)
                };
                if bits(a.inf.to_array()) != bits(inf) || bits(a.sup.to_array()) != bits(sup) {
                    failures.push(format!(
                        "{rel}: sector ({} vertices) stores {:?}..{:?}, expected {inf:?}..{sup:?}",
                        a.vertices.len(),
                        a.inf,
                        a.sup
                    ));
                }
            }
            Sector::Plane(p) => {
                let axis = (p.plane_type / 4) as usize;
                let mut left = region;
                left.sup[axis] = p.left_value;
                let mut right = region;
                right.inf[axis] = p.right_value;
                visit(&p.left, left, rel, counts, failures);
                visit(&p.right, right, rel, counts, failures);
            }
        }
    }
    let mut counts = (0, 0);
    let mut failures = Vec::new();
    for (rel, w) in &worlds {
        let b = w.bbox.expect("64-byte world structs");
        visit(&w.root, b, rel, &mut counts, &mut failures);
        let all: Vec<V3d> = w
            .world_sectors()
            .iter()
            .flat_map(|s| s.vertices.iter().copied())
            .collect();
        let (inf, sup) = vertex_box(&all);
        if bits(b.inf.to_array()) != bits(inf) || bits(b.sup.to_array()) != bits(sup) {
            failures.push(format!(
                "{rel}: world box {b:?} vs vertices {inf:?}..{sup:?}"
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert_eq!(counts, (60, 35), "(non-empty, empty) sectors checked");
}

/// R-WO-4: `rightValue ≤ value ≤ leftValue`; `leftValue = max(value, largest coordinate of the
/// left subtree's sector boxes)` (87 exact, 1 within 1 ulp) and `rightValue = min(value,
/// smallest coordinate of the right subtree's boxes)` (88 exact).
#[test]
fn r_wo_4_plane_values() {
    let worlds = corpus_worlds();
    if worlds.is_empty() {
        return;
    }
    /// The tight boxes (vertex bounds) of the non-empty sectors below `s`.
    fn boxes(s: &Sector) -> Vec<([f32; 3], [f32; 3])> {
        s.world_sectors()
            .iter()
            .filter(|a| !a.vertices.is_empty())
            .map(|a| (a.inf.to_array(), a.sup.to_array()))
            .collect()
    }
    let (mut planes, mut left_exact, mut left_ulp, mut right_exact) = (0, 0, 0, 0);
    let mut failures = Vec::new();
    for (rel, w) in &worlds {
        for p in w.root.plane_sectors() {
            planes += 1;
            let k = (p.plane_type / 4) as usize;
            if !(p.right_value <= p.value && p.value <= p.left_value) {
                failures.push(format!(
                    "{rel}: plane order {p:?}",
                    p = (p.right_value, p.value, p.left_value)
                ));
            }
            let lmax = boxes(&p.left)
                .iter()
                .map(|b| b.1[k])
                .fold(p.value, f32::max);
            let rmin = boxes(&p.right)
                .iter()
                .map(|b| b.0[k])
                .fold(p.value, f32::min);
            let d =
                (i64::from(lmax.to_bits() as i32) - i64::from(p.left_value.to_bits() as i32)).abs();
            match d {
                0 => left_exact += 1,
                1 => left_ulp += 1,
                _ => failures.push(format!("{rel}: leftValue {} vs {lmax}", p.left_value)),
            }
            if rmin.to_bits() == p.right_value.to_bits() {
                right_exact += 1;
            } else {
                failures.push(format!("{rel}: rightValue {} vs {rmin}", p.right_value));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert_eq!(planes, 88);
    assert_eq!((left_exact, left_ulp), (87, 1));
    assert_eq!(right_exact, 88);
}
