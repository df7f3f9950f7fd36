//! Acceptance tests of the core spec for geometry, materials and version gates
//! (`spec/core-volume1.md` §5): AT-17 (hanim1 clump summary), AT-18 (cube.dff in detail),
//! AT-19 (triangle encodings against BinMesh for every corpus geometry and world sector), AT-20
//! (texture-coordinate sets), AT-21 (morph targets), AT-23 (material-list instances), AT-34
//! (clump counts) and AT-41 (version gates in synthetic streams).
//!
//! Expected numbers are the spec's literals. Synthetic fixtures are built with rw-core's own
//! writers; chunk offsets and sizes are checked with the independent walker of `support/`.

mod common;
mod support;

use std::collections::BTreeSet;

use rw_core::clump::Clump;
use rw_core::geometry::{flags, Geometry, Triangle};
use rw_core::light::{kind, Light};
use rw_core::material::{Material, MaterialList};
use rw_core::mesh::MeshHeader;
use rw_core::plugin::Extension;
use rw_core::stream::{LibraryId, Meta, ReadCtx, Reader, Writer};
use rw_core::types::{Rgba, SurfaceProperties, V3d};
use rw_core::world::TriangleOrder;
use rw_core::{Engine, Object, RwFile};

fn read_file(rel: &str) -> Option<(Vec<u8>, RwFile)> {
    let root = common::corpus()?;
    let bytes = common::read(&root, rel);
    let out = RwFile::read(&bytes, &Engine::default()).unwrap_or_else(|e| panic!("{rel}: {e}"));
    Some((bytes, out.file))
}

fn clump_of(file: &RwFile) -> &Clump {
    file.clump().expect("a clump")
}

fn bytes_of(clump: &Clump, engine: &Engine) -> Vec<u8> {
    let mut w = Writer::new();
    clump.write(engine, &mut w).unwrap();
    w.into_bytes()
}

/// A triangle up to rotation (winding kept): rotated so that its smallest index comes first.
fn canonical(t: [u32; 3]) -> [u32; 3] {
    let i = (0..3).min_by_key(|&i| t[i]).unwrap();
    [t[i], t[(i + 1) % 3], t[(i + 2) % 3]]
}

/// The sorted multiset of (canonical triangle, material).
fn multiset(tris: impl IntoIterator<Item = ([u32; 3], i64)>) -> Vec<([u32; 3], i64)> {
    let mut v: Vec<_> = tris.into_iter().map(|(t, m)| (canonical(t), m)).collect();
    v.sort_unstable();
    v
}

fn mesh_multiset(h: &MeshHeader) -> Vec<([u32; 3], i64)> {
    multiset(h.triangles().into_iter().map(|(t, m)| (t, i64::from(m))))
}

/// AT-17: `examples/hanim1/models/clump.dff`.
#[test]
fn at_17_clump_summary_hanim1() {
    let Some((_, file)) = read_file("rwsdk37/examples/hanim1/models/clump.dff") else {
        return;
    };
    let c = clump_of(&file);
    assert_eq!(c.frame_list().unwrap().0.frames.len(), 57);
    let with_hanim = c
        .frame_list()
        .unwrap()
        .0
        .frames
        .iter()
        .filter(|f| f.extension.entry(0x11E).is_some())
        .count();
    assert_eq!(with_hanim, 56);
    assert_eq!(c.atomics.len(), 12);
    for a in &c.atomics {
        assert_eq!(a.frame, 0);
        assert_eq!(a.flags, 5);
        let p = a.pipeline().expect("right to render");
        assert_eq!((p.plugin_id, p.extra_data), (0x116, 1));
    }
    let gs = c.geometries();
    assert_eq!(gs.len(), 12);
    assert_eq!(gs.iter().map(Geometry::vertex_count).sum::<usize>(), 3939);
    assert_eq!(gs.iter().map(|g| g.triangles.len()).sum::<usize>(), 7100);
    let formats: BTreeSet<u32> = gs.iter().map(|g| g.format).collect();
    assert_eq!(formats, BTreeSet::from([0x71, 0x10075]));
    assert_eq!(gs.iter().map(|g| g.materials.len()).sum::<usize>(), 12);
    assert!(gs.iter().all(|g| g.morph_targets.len() == 1));
}

/// AT-18 (L-5, L-8, L-9, L-11): `Tutorials/Tutorial2/models/cube.dff` in detail.
#[test]
fn at_18_cube_in_detail() {
    let Some((bytes, file)) = read_file("rwsdk37/examples/Tutorials/Tutorial2/models/cube.dff")
    else {
        return;
    };
    // L-5's annotated layout: (offset, type, size) of each chunk, all stamped 0x1C02FFFF.
    assert_eq!(bytes.len(), 956);
    let layout: Vec<(usize, u32, usize)> = support::walk(&bytes)
        .iter()
        .map(|(h, _)| (h.offset, h.ty, h.size))
        .collect();
    for want in [
        (0, 0x10, 944),
        (12, 0x01, 12),
        (36, 0x0E, 84),
        (48, 0x01, 60),
        (120, 0x03, 0),
        (132, 0x1A, 748),
        (144, 0x01, 4),
        (160, 0x0F, 720),
        (172, 0x01, 424),
        (608, 0x08, 84),
        (704, 0x03, 176),
        (716, 0x50E, 164),
        (892, 0x14, 40),
        (944, 0x03, 0),
    ] {
        assert!(layout.contains(&want), "chunk {want:?} in {layout:?}");
    }
    assert!(support::walk(&bytes)
        .iter()
        .all(|(h, _)| h.stamp == 0x1C02_FFFF));

    let c = clump_of(&file);
    assert!(c.has_light_camera_counts);
    let g = &c.geometries()[0];
    assert_eq!(g.format, 0x0001_003C);
    assert_eq!(
        g.flags(),
        flags::TEXTURED | flags::PRELIT | flags::NORMALS | flags::LIGHT
    );
    assert_eq!(g.num_tex_coord_sets(), 1);
    assert_eq!(g.vertex_count(), 8);
    assert_eq!(g.triangles.len(), 12);
    assert_eq!(
        g.triangles[0],
        Triangle {
            vertices: [1, 0, 2],
            material: 0
        }
    );
    // Stored `00 00 01 00 00 00 02 00` (R-GE-5).
    let gs = 172 + 12;
    let tri0 = gs + 16 + 32 + 64;
    assert_eq!(&bytes[tri0..tri0 + 8], &[0, 0, 1, 0, 0, 0, 2, 0]);
    assert_eq!(g.prelit.as_ref().unwrap()[0], Rgba::new(0, 0, 0, 255));
    assert_eq!(g.tex_coords[0][0].u, 0.492_187_5);
    assert_eq!(g.tex_coords[0][0].v, 0.492_187_5);
    let t = &g.morph_targets[0];
    assert_eq!(g.morph_targets.len(), 1);
    assert_eq!(t.vertices[0], V3d::new(-0.5, -0.5, -0.5));
    for x in t.normals[0].to_array() {
        assert!((x - -0.57735).abs() < 1e-4, "{:?}", t.normals[0]);
    }
    assert_eq!(t.bounding_sphere.center, V3d::ZERO);
    assert_eq!(t.bounding_sphere.radius, 0.866_025_4);
    // AT-22's cross-check: the calculated sphere equals the stored one bit for bit.
    assert_eq!(
        t.calc_bounding_sphere().radius.to_bits(),
        t.bounding_sphere.radius.to_bits()
    );

    assert_eq!(g.materials.len(), 1);
    let m = g.materials.get(0).unwrap();
    assert_eq!(m.flags, 0);
    assert_eq!(m.color, Rgba::new(247, 251, 247, 255));
    assert_eq!(m.unused, 0x0041_2252);
    assert_eq!(m.is_textured, 0);
    assert!(m.texture.is_none());
    let sp = m.surface_props.expect("28-byte material struct");
    assert_eq!(
        [
            sp.ambient.to_bits(),
            sp.specular.to_bits(),
            sp.diffuse.to_bits()
        ],
        [0x3DCC_CCC9, 0, 0x3F33_3330]
    );
    assert!((sp.ambient - 0.099_999_97).abs() < 1e-7);
    assert!((sp.diffuse - 0.699_999_8).abs() < 1e-7);

    let h = g.mesh_header().expect("BinMesh");
    assert_eq!(h.flags, 0, "triangle list");
    assert_eq!(h.meshes.len(), 1);
    assert_eq!(h.meshes[0].material, 0);
    assert_eq!(h.meshes[0].num_indices, 36);
    assert_eq!(h.total_indices(), 36);
    assert_eq!(&h.meshes[0].indices[..6], &[0, 1, 5, 4, 7, 6]);

    assert_eq!(c.atomics.len(), 1);
    let a = &c.atomics[0];
    assert_eq!((a.frame, a.geometry, a.flags, a.unused), (0, 0, 5, Some(0)));
}

/// Every geometry of a clump: the geometry list, then geometries carried inline by atomics.
fn clump_geometries(c: &Clump) -> Vec<&Geometry> {
    let mut v: Vec<&Geometry> = c.geometries().iter().collect();
    v.extend(c.atomics.iter().filter_map(|a| a.inline_geometry.as_ref()));
    v
}

/// AT-19 (R-GE-5, R-GE-8, R-WO-8): BinMesh triangles equal the stored triangles, for every
/// corpus geometry and every non-empty world sector; sectors do not match read mat-first.
#[test]
fn at_19_triangle_encodings() {
    let Some(root) = common::corpus() else { return };
    let engine = Engine::default();
    let (mut geometries, mut sectors, mut strips, mut lists) = (0, 0, 0, 0);
    let mut failures = Vec::new();
    for f in common::corpus_files(&root) {
        let rel = f.strip_prefix(&root).unwrap().display().to_string();
        let bytes = std::fs::read(&f).unwrap();
        let file = RwFile::read(&bytes, &engine).unwrap().file;
        for o in &file.objects {
            match o {
                Object::Clump(c) => {
                    for (i, g) in clump_geometries(c).into_iter().enumerate() {
                        geometries += 1;
                        let h = g
                            .mesh_header()
                            .expect("every corpus geometry has a BinMesh");
                        if h.is_tristrip() {
                            strips += 1;
                        } else {
                            lists += 1;
                        }
                        let tris = multiset(
                            g.triangles
                                .iter()
                                .map(|t| (t.vertices.map(u32::from), i64::from(t.material))),
                        );
                        if tris != mesh_multiset(h) {
                            failures.push(format!("{rel}: geometry {i}"));
                        }
                    }
                }
                Object::World(w) => {
                    for (i, s) in w.world_sectors().into_iter().enumerate() {
                        if s.triangle_count() == 0 && s.vertex_count() == 0 {
                            continue;
                        }
                        sectors += 1;
                        assert_eq!(s.triangle_order, TriangleOrder::MaterialLast, "{rel}");
                        let base = i64::from(s.mat_list_window_base);
                        let mesh = mesh_multiset(s.mesh_header().expect("sector BinMesh"));
                        let tris = multiset((0..s.triangle_count()).map(|k| {
                            let (v, m) = s.triangle(k).unwrap();
                            (v.map(u32::from), base + i64::from(m))
                        }));
                        if tris != mesh {
                            failures.push(format!("{rel}: sector {i}"));
                        }
                        let mat_first =
                            multiset(s.triangles_raw.iter().map(|q| {
                                ([q[1], q[2], q[3]].map(u32::from), base + i64::from(q[0]))
                            }));
                        if mat_first == mesh {
                            failures.push(format!("{rel}: sector {i} also matches mat-first"));
                        }
                    }
                }
                _ => {}
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert_eq!(geometries, 68);
    assert_eq!((strips, lists), (31, 37));
    assert_eq!(sectors, 60);
}

/// The sample cube clump with its geometry replaced.
fn clump_with(g: Geometry) -> Clump {
    let mut c = rw_core::sample::cube_clump().unwrap();
    c.geometries_mut()[0] = g;
    c
}

/// A geometry of 8 vertices and 12 triangles with exactly the format word `format`.
fn geometry_with_format(format: u32) -> Geometry {
    let mut g = Geometry::new(8, 12, format).unwrap();
    g.format = format;
    g.materials.push(Material::new(LibraryId::DEFAULT));
    g
}

/// AT-20 (R-GE-2): texture-coordinate sets from the format word.
#[test]
fn at_20_tex_coord_sets() {
    let engine = Engine::default();
    if let Some((_, file)) = read_file("rwsdk37/examples/matfx1/models/sphere.dff") {
        let gs = clump_of(&file).geometries();
        let g = gs
            .iter()
            .find(|g| g.format == 0x0002_00F0)
            .expect("0x200F0");
        assert_eq!(g.format & flags::TEXTURED, 0);
        assert_eq!(g.num_tex_coord_sets(), 2);
    }
    if let Some((_, file)) = read_file("rwsdk37/viewers/clmpview/models/lod_0.dff") {
        let g = &clump_of(&file).geometries()[0];
        assert_eq!(g.format, 0x30);
        assert_eq!(g.num_tex_coord_sets(), 0);
    }
    for (format, sets) in [(0x04, 1), (0x80, 2), (0x0003_0004, 3)] {
        let g = geometry_with_format(format);
        assert_eq!(g.num_tex_coord_sets(), sets, "{format:#x}");
        let bytes = bytes_of(&clump_with(g), &engine);
        let file = RwFile::read(&bytes, &engine).unwrap().file;
        let back = &clump_of(&file).geometries()[0];
        assert_eq!(back.format, format, "format word kept");
        assert_eq!(back.num_tex_coord_sets(), sets, "{format:#x}");
        assert_eq!(file.to_bytes(&engine).unwrap(), bytes);
    }
    // 0x00090004: 9 sets > 8, an error (patched into a written 0x00030004 stream).
    let mut bytes = bytes_of(&clump_with(geometry_with_format(0x0003_0004)), &engine);
    let gs = support::path(&bytes, &[(0x1A, 0), (0x0F, 0), (0x01, 0)]);
    assert_eq!(support::u32_at(&bytes, gs.payload()), 0x0003_0004);
    support::put_u32(&mut bytes, gs.payload(), 0x0009_0004);
    let e = RwFile::read(&bytes, &engine).expect_err("9 texture coordinate sets");
    assert!(
        e.path()
            .starts_with("clump/geometry list/geometry[0]/struct"),
        "{e}"
    );
}

/// AT-21 (R-GE-10, P-7): morph targets.
#[test]
fn at_21_morph_targets() {
    let engine = Engine::default();
    if let Some((bytes, file)) = read_file("rwsdk37/examples/morph/models/hand.dff") {
        let gs = clump_of(&file).geometries();
        assert_eq!(gs.len(), 1);
        let g = &gs[0];
        assert_eq!(g.format, 0x1007C);
        assert_eq!(g.vertex_count(), 1785);
        assert_eq!(g.triangles.len(), 3059);
        assert_eq!(g.morph_targets.len(), 13);
        // R-GE-4: 16 + 4·nv (PRELIT) + 8·nv (1 set) + 8·nt + Σ(24 + 12·nv·[hasV] + 12·nv·[hasN]).
        let (nv, nt) = (1785usize, 3059usize);
        let targets: usize = g
            .morph_targets
            .iter()
            .map(|t| {
                24 + 12 * nv * usize::from(t.has_vertices != 0)
                    + 12 * nv * usize::from(t.has_normals != 0)
            })
            .sum();
        let gs_h = support::path(&bytes, &[(0x1A, 0), (0x0F, 0), (0x01, 0)]);
        assert_eq!(gs_h.size, 16 + 4 * nv + 8 * nv + 8 * nt + targets);
        assert!(g.morph_targets.iter().all(|t| t.has_vertices != 0));
    }
    if let Some((bytes, file)) = read_file("rwsdk37/examples/morph/models/world.dff") {
        let c = clump_of(&file);
        let g = c
            .geometries()
            .iter()
            .find(|g| g.morph_targets.len() == 4)
            .expect("a geometry with 4 morph targets");
        for t in &g.morph_targets[1..4] {
            let s = t.bounding_sphere;
            assert_eq!(
                [s.center.x, s.center.y, s.center.z, s.radius].map(f32::to_bits),
                [0; 4],
                "targets 1–3 store a zero sphere"
            );
        }
        let calc = g.morph_targets[1].calc_bounding_sphere();
        assert!((calc.radius - 1.155).abs() <= 1e-3, "{calc:?}");
        // Not recomputed on write: the round trip is identical.
        assert_eq!(file.to_bytes(&engine).unwrap(), bytes);
        assert_eq!(g.morph_targets[1].bounding_sphere.radius.to_bits(), 0);
    }
}

/// AT-23 (R-MA-3): material-list instances.
#[test]
fn at_23_material_list_instances() {
    let engine = Engine::default();
    let lib = LibraryId::DEFAULT;
    let mut c = rw_core::sample::cube_clump().unwrap();
    {
        let g = &mut c.geometries_mut()[0];
        let mut list = MaterialList::new(lib);
        let mut a = Material::new(lib);
        a.color = Rgba::new(10, 20, 30, 255);
        let mut b = Material::new(lib);
        b.color = Rgba::new(40, 50, 60, 255);
        list.push(a);
        list.push_instance(0).unwrap();
        list.push(b);
        g.materials = list;
        for (i, t) in g.triangles.iter_mut().enumerate() {
            t.material = (i % 3) as u16;
        }
        g.rebuild_meshes();
    }
    let bytes = bytes_of(&c, &engine);
    let ml = support::path(&bytes, &[(0x1A, 0), (0x0F, 0), (0x08, 0)]);
    let st = support::child(&bytes, &ml, 0x01, 0);
    let words: Vec<i32> = (0..4)
        .map(|i| support::i32_at(&bytes, st.payload() + 4 * i))
        .collect();
    assert_eq!(st.size, 16);
    assert_eq!(words, vec![3, -1, 0, -1]);
    let kids = support::children(&bytes, &ml);
    assert_eq!(kids.iter().filter(|h| h.ty == 0x07).count(), 2);

    let file = RwFile::read(&bytes, &engine).unwrap().file;
    let list = &clump_of(&file).geometries()[0].materials;
    assert_eq!(list.len(), 3);
    assert_eq!(list.materials.len(), 2);
    assert_eq!(list.slots, vec![0, 0, 1]);
    assert_eq!(list.ref_count(0), 2);
    assert_eq!(list.ref_count(1), 1);
    assert_eq!(list.get(0).unwrap().color, Rgba::new(10, 20, 30, 255));
    assert_eq!(list.get(1).unwrap().color, Rgba::new(10, 20, 30, 255));
    assert_eq!(list.get(2).unwrap().color, Rgba::new(40, 50, 60, 255));
    assert_eq!(file.to_bytes(&engine).unwrap(), bytes);

    // Encodings [0] (self reference) and [−1, 5] are errors naming the material list.
    let one = bytes_of(&rw_core::sample::cube_clump().unwrap(), &engine);
    let mut two_clump = rw_core::sample::cube_clump().unwrap();
    two_clump.geometries_mut()[0]
        .materials
        .push(Material::new(lib));
    let two = bytes_of(&two_clump, &engine);
    for (mut bytes, slot, value) in [(one, 0usize, 0i32), (two, 1, 5)] {
        let ml = support::path(&bytes, &[(0x1A, 0), (0x0F, 0), (0x08, 0)]);
        let st = support::child(&bytes, &ml, 0x01, 0);
        let at = st.payload() + 4 + 4 * slot;
        assert_eq!(support::i32_at(&bytes, at), -1);
        support::put_u32(&mut bytes, at, value as u32);
        let e = RwFile::read(&bytes, &engine).expect_err("bad slot encoding");
        assert!(e.path().ends_with("material list"), "{e}");
        assert_eq!(e.path(), "clump/geometry list/geometry[0]/material list");
    }
}

/// AT-34 (R-AC-1/2): clump counts.
#[test]
fn at_34_clump_counts() {
    let Some(root) = common::corpus() else { return };
    let (_, face) = read_file("rwsdk37/examples/dmorph/models/face.dff").unwrap();
    let c = clump_of(&face);
    assert_eq!(c.frame_list().unwrap().0.frames.len(), 9);
    let frames: Vec<i32> = c.atomics.iter().map(|a| a.frame).collect();
    assert_eq!(frames, vec![1, 2, 7, 8, 5, 6, 0]);
    assert_eq!(c.geometries().len(), 7);
    let gs = c.geometries();
    assert_eq!(gs.iter().map(Geometry::vertex_count).sum::<usize>(), 5587);
    assert_eq!(gs.iter().map(|g| g.triangles.len()).sum::<usize>(), 10226);

    let (_, picking) = read_file("rwsdk37/examples/picking/models/clump.dff").unwrap();
    let c = clump_of(&picking);
    assert_eq!(c.frame_list().unwrap().0.frames.len(), 11);
    assert_eq!(c.atomics.len(), 11);
    let gs = c.geometries();
    assert_eq!(gs.len(), 11);
    assert_eq!(gs.iter().map(|g| g.materials.len()).sum::<usize>(), 18);
    assert_eq!(gs.iter().map(Geometry::vertex_count).sum::<usize>(), 1010);
    assert_eq!(gs.iter().map(|g| g.triangles.len()).sum::<usize>(), 989);

    let (_, vase) = read_file("rwsdk37/examples/lightmap/models/vase.dff").unwrap();
    let c = clump_of(&vase);
    assert_eq!(c.frame_list().unwrap().0.frames.len(), 6);
    let frames: Vec<i32> = c.atomics.iter().map(|a| a.frame).collect();
    assert_eq!(frames, vec![2, 3, 4, 5]);
    assert!(c.geometries().iter().all(|g| g.format == 0x0002_00BB));

    // R-AC-2 over the corpus: 68 atomics, flags 0x05, unused 0, atomic i uses geometry i.
    let engine = Engine::default();
    let mut atomics = 0;
    for f in common::corpus_files(&root) {
        let bytes = std::fs::read(&f).unwrap();
        let file = RwFile::read(&bytes, &engine).unwrap().file;
        if let Some(c) = file.clump() {
            for (i, a) in c.atomics.iter().enumerate() {
                atomics += 1;
                assert_eq!(a.geometry, i as i32, "{}", f.display());
                assert_eq!(a.flags, 5, "{}", f.display());
                assert_eq!(a.unused, Some(0), "{}", f.display());
            }
        }
    }
    assert_eq!(atomics, 68);
}

/// Reads one chunk of `bytes` with `read`, returning the object and the diagnostics.
fn read_one<T>(
    bytes: &[u8],
    engine: &Engine,
    read: impl FnOnce(&rw_core::stream::ChunkRef<'_>, &mut ReadCtx<'_>) -> rw_core::Result<T>,
) -> (T, Vec<rw_core::Diagnostic>) {
    let c = Reader::new(bytes, 0).chunk().unwrap();
    let mut ctx = ReadCtx::new(engine);
    let t = read(&c, &mut ctx).unwrap_or_else(|e| panic!("{e}"));
    (t, ctx.diagnostics)
}

/// A triangle geometry stamped `lib` throughout, with one material `m`.
fn small_geometry(lib: LibraryId, m: Material) -> Geometry {
    let mut g = Geometry::new(3, 1, 0).unwrap();
    g.meta = Meta::new(lib);
    g.extension = Extension::new(lib);
    g.materials = MaterialList::new(lib);
    g.materials.push(m);
    g.triangles[0] = Triangle {
        vertices: [0, 1, 2],
        material: 0,
    };
    let t = &mut g.morph_targets[0];
    t.vertices = vec![V3d::X, V3d::Y, V3d::Z];
    g
}

fn material_at(lib: LibraryId, surface_props: Option<SurfaceProperties>) -> Material {
    let mut m = Material::new(lib);
    m.surface_props = surface_props;
    m
}

/// AT-41 (R-VG-1…6): version gates in synthetic streams.
#[test]
fn at_41_version_gates() {
    let engine = Engine::default();
    let sp = SurfaceProperties {
        ambient: 0.25,
        specular: 0.5,
        diffuse: 0.75,
    };

    // Geometry Struct at 0x33002 with 12 bytes of surface props; its material is a 16-byte
    // Struct at 0x30300 (R-VG-4) and inherits them (R-VG-6, R-MA-4).
    let v33 = LibraryId::pack(0x33002, 0xFFFF);
    assert_eq!(v33, LibraryId(0x0C02_FFFF));
    let v303 = LibraryId::pack(0x30300, 0);
    assert_eq!(v303, LibraryId(0x303));
    let mut g = small_geometry(v33, material_at(v303, None));
    g.surface_props = Some(sp);
    let mut w = Writer::new();
    g.write(&engine, &mut w).unwrap();
    let bytes = w.into_bytes();
    let st = support::child(&bytes, &support::top(&bytes)[0], 0x01, 0);
    assert_eq!(st.stamp, 0x0C02_FFFF);
    // 16 + 12 surface props + 8 (1 triangle) + 24 + 36 (3 vertices).
    assert_eq!(st.size, 96);
    let ms = support::path(&bytes, &[(0x08, 0), (0x07, 0), (0x01, 0)]);
    assert_eq!((ms.size, ms.stamp), (16, 0x303));
    let (back, diags) = read_one(&bytes, &engine, Geometry::read);
    assert!(diags.is_empty(), "{diags:?}");
    assert_eq!(back.surface_props, Some(sp));
    let m = back.materials.get(0).unwrap();
    assert_eq!(m.surface_props, None, "16-byte material Struct");
    assert_eq!(m.inherited_surface_props, Some(sp));
    assert_eq!(m.effective_surface_properties(), sp);
    let mut w = Writer::new();
    back.write(&engine, &mut w).unwrap();
    assert_eq!(w.into_bytes(), bytes, "props written back where they were");

    // A 28-byte material at 0x33002 keeps its own props (R-VG-4: ≥ 0x30400).
    let own = SurfaceProperties {
        ambient: 0.125,
        specular: 0.0,
        diffuse: 1.0,
    };
    let mut g = small_geometry(v33, material_at(v33, Some(own)));
    g.surface_props = Some(sp);
    let mut w = Writer::new();
    g.write(&engine, &mut w).unwrap();
    let bytes = w.into_bytes();
    let (back, _) = read_one(&bytes, &engine, Geometry::read);
    assert_eq!(back.surface_props, Some(sp));
    assert_eq!(
        back.materials
            .get(0)
            .unwrap()
            .effective_surface_properties(),
        own
    );

    // The same geometry at 0x37002: no surface props in its 84-byte Struct.
    let v37 = LibraryId::pack(0x37002, 0xFFFF);
    let g = small_geometry(v37, material_at(v37, Some(own)));
    let mut w = Writer::new();
    g.write(&engine, &mut w).unwrap();
    let bytes = w.into_bytes();
    let st = support::child(&bytes, &support::top(&bytes)[0], 0x01, 0);
    assert_eq!((st.size, st.stamp), (84, 0x1C02_FFFF));
    let (back, _) = read_one(&bytes, &engine, Geometry::read);
    assert_eq!(back.surface_props, None);
    assert_eq!(back.materials.get(0).unwrap().surface_props, Some(own));
    assert_eq!(back.materials.get(0).unwrap().inherited_surface_props, None);
    // The gate decides what the writer creates: props at 0x37002, or none at 0x33002, would
    // make a Struct the reader decodes differently, so the writer refuses both.
    let mut g = small_geometry(v37, material_at(v37, Some(own)));
    g.surface_props = Some(sp);
    assert!(g.write(&engine, &mut Writer::new()).is_err());
    let g = small_geometry(v33, material_at(v303, None));
    assert!(g.write(&engine, &mut Writer::new()).is_err());

    // A 16-byte material Struct at 0x30300 on its own.
    let m = material_at(v303, None);
    let mut w = Writer::new();
    m.write(&engine, &mut w).unwrap();
    let bytes = w.into_bytes();
    let st = support::child(&bytes, &support::top(&bytes)[0], 0x01, 0);
    assert_eq!((st.size, st.stamp), (16, 0x303));
    let (back, _) = read_one(&bytes, &engine, Material::read);
    assert_eq!(back.surface_props, None);
    assert_eq!(back.color, Rgba::WHITE);
    let mut w = Writer::new();
    back.write(&engine, &mut w).unwrap();
    assert_eq!(w.into_bytes(), bytes);

    // A light Struct at 0x30200 storing tan(30°) (R-VG-1).
    let mut l = Light::new(kind::SPOT, LibraryId::pack(0x30200, 0));
    assert_eq!(l.meta.struct_id, LibraryId(0x302));
    let tan30 = 30f32.to_radians().tan();
    l.angle_word = tan30;
    let mut w = Writer::new();
    l.write(&engine, &mut w).unwrap();
    let bytes = w.into_bytes();
    let st = support::child(&bytes, &support::top(&bytes)[0], 0x01, 0);
    assert_eq!((st.size, st.stamp), (24, 0x302));
    assert_eq!(support::u32_at(&bytes, st.payload() + 16), tan30.to_bits());
    let (back, _) = read_one(&bytes, &engine, Light::read);
    assert!(
        (back.minus_cos_angle() - -0.866_025_4).abs() < 1e-6,
        "{}",
        back.minus_cos_angle()
    );
    assert_eq!(back.angle_word.to_bits(), tan30.to_bits());
    let mut w = Writer::new();
    back.write(&engine, &mut w).unwrap();
    assert_eq!(w.into_bytes(), bytes, "raw word written back");

    // A 4-byte clump Struct at 0x36003 (R-VG-5).
    let mut c = rw_core::sample::cube_clump().unwrap();
    c.has_light_camera_counts = false;
    c.meta.struct_id = LibraryId::pack(0x36003, 0xFFFF);
    assert_eq!(c.meta.struct_id, LibraryId(0x1803_FFFF));
    let bytes = bytes_of(&c, &engine);
    let st = support::child(&bytes, &support::top(&bytes)[0], 0x01, 0);
    assert_eq!((st.size, st.stamp), (4, 0x1803_FFFF));
    assert_eq!(support::i32_at(&bytes, st.payload()), 1);
    let file = RwFile::read(&bytes, &engine).unwrap().file;
    let back = clump_of(&file);
    assert!(!back.has_light_camera_counts);
    assert!(back.lights.is_empty());
    assert!(back.cameras.is_empty());
    assert_eq!(back.atomics.len(), 1);
    let again = file.to_bytes(&engine).unwrap();
    let st = support::child(&again, &support::top(&again)[0], 0x01, 0);
    assert_eq!(st.size, 4, "written back as 4 bytes");
    assert_eq!(again, bytes);

    pre_34_clump(&engine, sp);
}

/// R-VG-2/3 (part of AT-41's R-VG-1…6): a clump at 0x30300 has no GeometryList and its atomic
/// carries a 12-byte Struct and the Geometry inline; that geometry (< 0x34000) has surface
/// props, which its 16-byte material inherits.
fn pre_34_clump(engine: &Engine, sp: SurfaceProperties) {
    let v303 = LibraryId::pack(0x30300, 0);
    let mut c = rw_core::sample::cube_clump().unwrap();
    let mut g = c.geometry_list.take().unwrap().geometries.remove(0);
    g.meta = Meta::new(v303);
    g.surface_props = Some(sp);
    g.materials.meta = Meta::new(v303);
    for m in &mut g.materials.materials {
        m.meta = Meta::new(v303);
        m.surface_props = None;
    }
    c.meta = Meta::new(v303);
    c.has_light_camera_counts = false;
    let a = &mut c.atomics[0];
    a.meta = Meta::new(v303);
    a.unused = None;
    a.inline_geometry = Some(g);
    let bytes = bytes_of(&c, engine);
    let top = support::top(&bytes)[0];
    let kids: Vec<(u32, usize)> = support::children(&bytes, &top)
        .iter()
        .map(|h| (h.ty, h.size))
        .collect();
    assert_eq!(
        kids.len(),
        4,
        "Struct, FrameList, Atomic, Extension: {kids:X?}"
    );
    assert_eq!(kids[0], (0x01, 4));
    assert_eq!(
        kids.iter().map(|k| k.0).collect::<Vec<_>>(),
        vec![0x01, 0x0E, 0x14, 0x03]
    );
    let atomic = support::child(&bytes, &top, 0x14, 0);
    let akids: Vec<(u32, usize)> = support::children(&bytes, &atomic)
        .iter()
        .map(|h| (h.ty, h.size))
        .collect();
    assert_eq!(akids[0], (0x01, 12));
    assert_eq!(
        akids.iter().map(|k| k.0).collect::<Vec<_>>(),
        vec![0x01, 0x0F, 0x03]
    );
    let out = RwFile::read(&bytes, engine).unwrap();
    let back = clump_of(&out.file);
    assert!(back.geometry_list.is_none());
    assert!(back.geometries().is_empty());
    let a = &back.atomics[0];
    assert_eq!(a.unused, None);
    assert_eq!(a.flags, 5);
    let g = back.atomic_geometry(0).expect("inline geometry");
    assert_eq!(g.vertex_count(), 24);
    assert_eq!(g.surface_props, Some(sp));
    assert_eq!(
        g.materials.get(0).unwrap().effective_surface_properties(),
        sp
    );
    assert_eq!(out.file.to_bytes(engine).unwrap(), bytes);

    // Models the gates cannot stream are refused rather than written unreadable: a geometry
    // list in a 0x30300 clump, none in a 0x37002 clump, a 16-byte atomic Struct with an inline
    // geometry, a 12-byte one without.
    let mut bad = back.clone();
    bad.geometry_list = rw_core::sample::cube_clump().unwrap().geometry_list;
    assert!(bad.write(engine, &mut Writer::new()).is_err());
    let mut bad = rw_core::sample::cube_clump().unwrap();
    bad.geometry_list = None;
    assert!(bad.write(engine, &mut Writer::new()).is_err());
    let mut bad = back.clone();
    bad.atomics[0].unused = Some(0);
    assert!(bad.write(engine, &mut Writer::new()).is_err());
    let mut bad = rw_core::sample::cube_clump().unwrap();
    bad.atomics[0].unused = None;
    assert!(bad.write(engine, &mut Writer::new()).is_err());
}
