//! `rwkit world build` and `rwkit world stats`: builds from a corpus clump and from an OBJ
//! fixture this test writes, read back and checked against the world invariants
//! (world-import.md §5 `validate`), the stats of the corpus worlds (WI-T20, §3.1), and errors.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use rw_core::{Engine, RwFile};
use rw_world::worldimport::validate::validate;
use serde_json::Value;

fn rwkit(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rwkit"))
        .args(args)
        .output()
        .expect("rwkit runs")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rwkit-world-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn json_of(o: &Output) -> Value {
    assert!(
        o.status.success(),
        "rwkit failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&o.stdout).expect("JSON")
}

/// Reads a written .bsp back with rw-core's reader and checks the §5 invariants directly:
/// validate, every sector within the limit, and the totals.
fn check_bsp(path: &Path, max_tris: usize, expected_tris: usize) -> rw_core::world::World {
    let bytes = std::fs::read(path).unwrap();
    let r = RwFile::read(&bytes, &Engine::default()).expect("our reader loads the .bsp");
    let w = r.file.world().expect("a world").clone();
    let v = validate(&w);
    assert!(v.is_empty(), "{v:?}");
    let mut tris = 0;
    for sec in w.world_sectors() {
        assert!(sec.triangle_count() <= max_tris);
        tris += sec.triangle_count();
        // Every triangle's vertices inside the sector's streamed box.
        for k in 0..sec.triangle_count() {
            let (v, _) = sec.triangle(k).unwrap();
            for i in v {
                assert!(sec.bbox().contains_point(sec.vertices[i as usize]));
            }
        }
    }
    assert_eq!(tris, expected_tris);
    assert_eq!(w.num_triangles as usize, expected_tris);
    assert_ne!(w.format & 0x4000_0000, 0, "rpWORLDSECTORSOVERLAP");
    w
}

/// `world build` from a corpus clump (every atomic through its frame), `--json` summary,
/// then the .bsp read back and validated.
#[test]
fn world_build_from_corpus_clump() {
    let Some(root) = rw_corpus::root() else {
        return;
    };
    let input = root.join("rwsdk37/examples/hanim1/models/clump.dff");
    let bytes = std::fs::read(&input).unwrap();
    let clump = RwFile::read(&bytes, &Engine::default()).unwrap();
    let c = clump.file.clump().unwrap();
    let expected: usize = (0..c.atomics.len())
        .map(|i| c.atomic_geometry(i).unwrap().triangles.len())
        .sum();
    let out = tmp("clump.bsp");
    let v = json_of(&rwkit(&[
        "world",
        "build",
        s(&input),
        "-o",
        s(&out),
        "--max-sector-triangles",
        "512",
        "--json",
    ]));
    assert_eq!(v["input_triangles"].as_u64().unwrap() as usize, expected);
    assert!(v["sectors"].as_u64().unwrap() >= 2);
    assert!(v["depth"].as_u64().unwrap() <= 63);
    assert!(v["build_ms"].as_f64().is_some());
    let w = check_bsp(&out, 512, v["triangles"].as_u64().unwrap() as usize);
    assert_eq!(w.num_world_sectors as u64, v["sectors"].as_u64().unwrap());
    assert_eq!(w.num_materials(), v["materials"].as_u64().unwrap() as usize);
}

/// `world build` from an OBJ (with .mtl) written here, with the median scheme and a size
/// limit; text output; the .bsp read back with its materials.
#[test]
fn world_build_from_obj_fixture() {
    let dir = tmp("obj");
    std::fs::create_dir_all(&dir).unwrap();
    let mut obj = String::from("mtllib w.mtl\n");
    let n = 30;
    for z in 0..=n {
        for x in 0..=n {
            obj.push_str(&format!(
                "v {x} {} {z}\nvt {} {}\n",
                (x * z) % 3,
                x as f32 / n as f32,
                z as f32 / n as f32
            ));
        }
    }
    let id = |x: usize, z: usize| z * (n + 1) + x + 1;
    for (half, mat) in [(0..n / 2, "grass"), (n / 2..n, "rock")] {
        obj.push_str(&format!("usemtl {mat}\n"));
        for z in half {
            for x in 0..n {
                let (a, b, c, d) = (id(x, z), id(x + 1, z), id(x + 1, z + 1), id(x, z + 1));
                obj.push_str(&format!("f {a}/{a} {d}/{d} {c}/{c} {b}/{b}\n"));
            }
        }
    }
    std::fs::write(dir.join("w.obj"), obj).unwrap();
    std::fs::write(
        dir.join("w.mtl"),
        "newmtl grass\nKd 0 1 0\nmap_Kd grass.png\nnewmtl rock\nKd 0.5 0.5 0.5\n",
    )
    .unwrap();
    let out = dir.join("w.bsp");
    let o = rwkit(&[
        "world",
        "build",
        s(&dir.join("w.obj")),
        "-o",
        s(&out),
        "--max-sector-triangles",
        "300",
        "--max-sector-size",
        "12",
        "--scheme",
        "median",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("1800 triangles") && text.contains("sectors"),
        "{text}"
    );
    let w = check_bsp(&out, 300, 1800);
    assert_eq!(w.num_materials(), 2);
    let m0 = w.materials().next().unwrap();
    assert_eq!(m0.texture.as_ref().unwrap().name.text(), "grass");
    assert_eq!(w.format, 0x4001_0034, "TEXTURED | NORMALS | LIGHT, 1 set");
    // The size limit: every sector's cell ≤ 12 on every axis.
    let flat = rw_world::worldimport::validate::flatten(&w);
    for sec in &flat.sectors {
        for a in 0..3 {
            assert!(sec.cell.sup[a] - sec.cell.inf[a] <= 12.0);
        }
    }
}

/// WI-T20 through the CLI: `world stats --json` on the corpus worlds reproduces §3.1.
#[test]
fn world_stats_reproduces_corpus_tables() {
    let Some(root) = rw_corpus::root() else {
        return;
    };
    for (rel, planes, sectors, empty, dmax, maxt) in [
        ("rwsdk37/examples/collis1/models/world.bsp", 8, 9, 4, 6, 900),
        (
            "rwsdk37/examples/lightmap/models/example.bsp",
            36,
            37,
            15,
            14,
            987,
        ),
        (
            "rwsdk37/viewers/wrldview/models/dungeon.bsp",
            44,
            45,
            16,
            14,
            996,
        ),
    ] {
        let v = json_of(&rwkit(&["world", "stats", s(&root.join(rel)), "--json"]));
        assert_eq!(v["planes"], planes, "{rel}");
        assert_eq!(v["sectors"], sectors, "{rel}");
        assert_eq!(v["empty_sectors"], empty, "{rel}");
        assert_eq!(v["depth"]["max"], dmax, "{rel}");
        assert_eq!(v["max_triangles"], maxt, "{rel}");
        assert_eq!(v["plane_records"].as_array().unwrap().len(), planes);
        if rel.contains("lightmap") {
            let l = v["max_overlap_left"].as_f64().unwrap() * 100.0;
            let r = v["max_overlap_right"].as_f64().unwrap() * 100.0;
            assert!(
                (l - 24.3).abs() <= 0.1 && (r - 23.6).abs() <= 0.1,
                "{l} {r}"
            );
        }
    }
    let o = rwkit(&[
        "world",
        "stats",
        s(&root.join("rwsdk37/examples/collis1/models/world.bsp")),
    ]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("planes 8 / sectors 9 (4 empty)"));
}

/// A corpus world rebuilt from its own triangles through the CLI is valid.
#[test]
fn world_build_from_bsp() {
    let Some(root) = rw_corpus::root() else {
        return;
    };
    let out = tmp("dungeon.bsp");
    let v = json_of(&rwkit(&[
        "world",
        "build",
        s(&root.join("rwsdk37/viewers/wrldview/models/dungeon.bsp")),
        "-o",
        s(&out),
        "--json",
    ]));
    check_bsp(&out, 1024, v["triangles"].as_u64().unwrap() as usize);
    assert_eq!(v["input_triangles"], 9303);
}

/// Bad input: a missing file, a file with no geometry, an unknown scheme, a bad limit — one
/// error line and exit 1, no output file.
#[test]
fn world_build_errors() {
    let out = tmp("never.bsp");
    for args in [
        vec!["world", "build", "/nonexistent.dff", "-o", s(&out)],
        vec!["world", "build", "/nonexistent.obj", "-o", s(&out)],
    ] {
        let o = rwkit(&args);
        assert!(!o.status.success());
        assert!(String::from_utf8_lossy(&o.stderr).starts_with("rwkit: "));
    }
    let junk = tmp("junk.dff");
    std::fs::write(&junk, b"not a renderware file").unwrap();
    assert!(!rwkit(&["world", "build", s(&junk), "-o", s(&out)])
        .status
        .success());
    let empty_obj = tmp("empty.obj");
    std::fs::write(&empty_obj, "# nothing\n").unwrap();
    let o = rwkit(&["world", "build", s(&empty_obj), "-o", s(&out)]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("no triangles"));
    let tri = tmp("tri.obj");
    std::fs::write(&tri, "v 0 0 0\nv 1 0 0\nv 0 0 1\nf 1 2 3\n").unwrap();
    let o = rwkit(&[
        "world",
        "build",
        s(&tri),
        "-o",
        s(&out),
        "--scheme",
        "bogus",
    ]);
    assert!(!o.status.success());
    let o = rwkit(&[
        "world",
        "build",
        s(&tri),
        "-o",
        s(&out),
        "--max-sector-triangles",
        "0",
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("max_world_sector_polygons"));
    assert!(!out.exists());
    let o = rwkit(&["world", "stats", s(&tri)]);
    assert!(!o.status.success());
}

/// `world build --collision` (`generateCollTrees`): the written world carries RpCollision
/// data (`rwkit collide` does not have to build it), and a line through it hits what the same
/// line hits in the source world, at the same parameter.
#[test]
fn world_build_with_collision_answers_like_the_source() {
    let Some(root) = rw_corpus::root() else {
        return;
    };
    let src = root.join("rwsdk37/examples/collis1/models/world.bsp");
    let out = tmp("collis1-rebuilt.bsp");
    json_of(&rwkit(&[
        "world",
        "build",
        s(&src),
        "-o",
        s(&out),
        "--collision",
        "--json",
    ]));
    let first_hit = |file: &Path| -> (bool, f64) {
        let v = json_of(&rwkit(&[
            "collide",
            s(file),
            "--line",
            "0,500,0:0,-500,0",
            "--json",
        ]));
        let d = v["hits"]
            .as_array()
            .unwrap()
            .iter()
            .map(|h| h["distance"].as_f64().unwrap())
            .fold(f64::INFINITY, f64::min);
        (v["built_collision_data"].as_bool().unwrap(), d)
    };
    let (built_src, d_src) = first_hit(&src);
    let (built_out, d_out) = first_hit(&out);
    assert!(!built_src, "the SDK world has collision data");
    assert!(!built_out, "the rebuilt world has collision data");
    assert!(d_src.is_finite(), "the line hits collis1");
    assert!((d_src - d_out).abs() < 1e-5, "{d_src} vs {d_out}");
}
