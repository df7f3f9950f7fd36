//! `rwkit collide` and `rwkit pick` on corpus files: their JSON equals the library's answers
//! in callback order, brute force over RtIntersection, and hand-derived expectations; bad
//! arguments fail cleanly.

use std::ops::ControlFlow;
use std::path::PathBuf;
use std::process::{Command, Output};

use rw_core::types::V3d;
use rw_core::{Engine, RwFile};
use rw_world::collision::{self, Intersection, Line};
use rw_world::intersection::line_triangle;
use serde_json::Value;

fn rwkit(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rwkit"))
        .args(args)
        .output()
        .expect("rwkit runs")
}

fn json(args: &[&str]) -> Value {
    let out = rwkit(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn file(rel: &str) -> Option<PathBuf> {
    Some(rw_corpus::root()?.join(rel))
}

fn engine() -> Engine {
    let mut e = Engine::default();
    collision::attach(&mut e).unwrap();
    e
}

fn v3(v: &Value) -> V3d {
    V3d::new(
        v[0].as_f64().unwrap() as f32,
        v[1].as_f64().unwrap() as f32,
        v[2].as_f64().unwrap() as f32,
    )
}

/// collis1: a vertical line down through the terrain: the CLI reports exactly the library's
/// callbacks in order, each equal to a brute-force RtIntersectionLineTriangle hit with the
/// vertices of `triangles[index]` of its sector, normals pointing up (front faces only).
#[test]
fn collide_line_on_collis1_world_matches_library_and_brute_force() {
    let Some(p) = file("rwsdk37/examples/collis1/models/world.bsp") else {
        return;
    };
    let out = json(&[
        "collide",
        p.to_str().unwrap(),
        "--line",
        "5.5,100,7.25:5.5,-100,7.25",
        "--json",
    ]);
    assert_eq!(out["kind"], "world");
    assert_eq!(
        out["built_collision_data"], false,
        "collis1 carries collision data"
    );
    let hits = out["hits"].as_array().unwrap();
    assert!(!hits.is_empty());
    let bytes = std::fs::read(&p).unwrap();
    let f = RwFile::read(&bytes, &engine()).unwrap().file;
    let w = f.world().unwrap();
    let (s, e) = (V3d::new(5.5, 100.0, 7.25), V3d::new(5.5, -100.0, 7.25));
    let mut lib = Vec::new();
    collision::world_for_all_intersections(w, &Intersection::Line(Line::new(s, e)), |sec, t, d| {
        lib.push((sec.index(), t.index, d));
        ControlFlow::Continue(())
    })
    .unwrap();
    assert_eq!(hits.len(), lib.len());
    let sectors = w.world_sectors();
    for (h, l) in hits.iter().zip(&lib) {
        let (si, ti) = (
            h["sector"].as_u64().unwrap() as usize,
            h["triangle"].as_u64().unwrap() as usize,
        );
        assert_eq!((si, ti), (l.0, l.1), "callback order");
        let sec = sectors[si];
        let (idx, _) = sec.triangle(ti).unwrap();
        let v = idx.map(|k| sec.vertices[usize::from(k)]);
        let vs: Vec<V3d> = h["vertices"].as_array().unwrap().iter().map(v3).collect();
        assert_eq!(vs, v.to_vec());
        let d = line_triangle(s, e - s, v[0], v[1], v[2]).expect("brute force agrees");
        assert!((d - h["distance"].as_f64().unwrap() as f32).abs() < 1e-6);
        assert!(
            v3(&h["normal"]).y > 0.0,
            "the line runs down against an upward normal"
        );
        // Hand check: the hit point lies on the triangle's plane at x = 5.5, z = 7.25.
        let point = s + (e - s) * d;
        assert!((point.x - 5.5).abs() < 1e-3 && (point.z - 7.25).abs() < 1e-3);
    }
    // The reversed line hits only back faces of the terrain: no up-facing triangle.
    let back = json(&[
        "collide",
        p.to_str().unwrap(),
        "--line",
        "5.5,-100,7.25:5.5,100,7.25",
        "--json",
    ]);
    assert!(back["hits"]
        .as_array()
        .unwrap()
        .iter()
        .all(|h| v3(&h["normal"]).y <= 0.0));
}

/// collis2: sphere and box queries on the world; the text form counts the same hits.
#[test]
fn collide_sphere_and_box_on_collis2_world() {
    let Some(p) = file("rwsdk37/examples/collis2/models/world.bsp") else {
        return;
    };
    let bytes = std::fs::read(&p).unwrap();
    let f = RwFile::read(&bytes, &engine()).unwrap().file;
    let b = f.world().unwrap().bounding_box();
    let c = (b.sup + b.inf) * 0.5;
    let r = (b.sup - b.inf).max_element() * 0.3;
    let sphere = format!("{},{},{},{}", c.x, b.inf.y, c.z, r);
    let out = json(&[
        "collide",
        p.to_str().unwrap(),
        "--sphere",
        &sphere,
        "--json",
    ]);
    let hits = out["hits"].as_array().unwrap();
    assert!(!hits.is_empty(), "a sphere on the floor touches triangles");
    for h in hits {
        let d = h["distance"].as_f64().unwrap();
        assert!(
            (-1.0 - 1e-5..=1.0 + 1e-5).contains(&d),
            "sphere distance in [−1, 1]: {d}"
        );
        assert!((v3(&h["normal"]).length() - 1.0).abs() < 1e-5);
    }
    let bx = format!(
        "{},{},{}:{},{},{}",
        b.inf.x, b.inf.y, b.inf.z, b.sup.x, b.sup.y, b.sup.z
    );
    let out = json(&["collide", p.to_str().unwrap(), "--box", &bx, "--json"]);
    let total: usize = f
        .world()
        .unwrap()
        .world_sectors()
        .iter()
        .map(|s| s.triangle_count())
        .sum();
    assert_eq!(
        out["hits"].as_array().unwrap().len(),
        total,
        "the world box holds every triangle"
    );
    assert!(out["hits"]
        .as_array()
        .unwrap()
        .iter()
        .all(|h| h["distance"] == 0.0));
    let text = rwkit(&["collide", p.to_str().unwrap(), "--box", &bx]);
    assert!(String::from_utf8_lossy(&text.stdout).starts_with(&format!("{total} hit(s)")));
}

/// collis3 bowlc.dff (geometry collision data): a line down the bowl's axis hits its inside
/// floor; results are per atomic in object space and equal the library's.
#[test]
fn collide_line_on_collis3_clump() {
    let Some(p) = file("rwsdk37/examples/collis3/models/bowlc.dff") else {
        return;
    };
    let bytes = std::fs::read(&p).unwrap();
    let f = RwFile::read(&bytes, &engine()).unwrap().file;
    let mut c = f.clump().unwrap().clone();
    let atomics = collision::clump_world_atomics(&mut c);
    let s = atomics[0].sphere;
    let top = s.center + V3d::new(0.01, s.radius * 2.0, 0.013);
    let bottom = s.center + V3d::new(0.01, -s.radius * 2.0, 0.013);
    let arg = format!(
        "{},{},{}:{},{},{}",
        top.x, top.y, top.z, bottom.x, bottom.y, bottom.z
    );
    let out = json(&["collide", p.to_str().unwrap(), "--line", &arg, "--json"]);
    assert_eq!(out["kind"], "clump");
    let hits = out["hits"].as_array().unwrap();
    let mut lib = Vec::new();
    collision::clump_atomic_for_all_intersections(
        &mut c,
        0,
        &Intersection::Line(Line::new(top, bottom)),
        |t, d| {
            lib.push((t.index, d));
            ControlFlow::Continue(())
        },
    )
    .unwrap();
    assert!(!lib.is_empty(), "the axis line meets the bowl");
    assert_eq!(hits.len(), lib.len());
    for (h, l) in hits.iter().zip(&lib) {
        assert_eq!(h["atomic"], 0);
        assert_eq!(h["triangle"].as_u64().unwrap() as usize, l.0);
        assert!((h["distance"].as_f64().unwrap() as f32 - l.1).abs() < 1e-6);
    }
}

/// picking/models/clump.dff: the centre pixel of a camera looking at the clump picks an
/// atomic by sphere and by triangles; the ray starts on the near plane; a camera looking
/// away picks nothing.
#[test]
fn pick_on_picking_clump() {
    let Some(p) = file("rwsdk37/examples/picking/models/clump.dff") else {
        return;
    };
    let bytes = std::fs::read(&p).unwrap();
    let f = RwFile::read(&bytes, &engine()).unwrap().file;
    let mut c = f.clump().unwrap().clone();
    let atomics = collision::clump_world_atomics(&mut c);
    let target = atomics[0].sphere.center;
    let eye = target - V3d::Z * (atomics[0].sphere.radius * 10.0 + 10.0);
    let cam = format!(
        "{},{},{}:{},{},{}",
        eye.x, eye.y, eye.z, target.x, target.y, target.z
    );
    let out = json(&[
        "pick",
        p.to_str().unwrap(),
        "--camera",
        &cam,
        "--size",
        "640x480",
        "--pixel",
        "320,240",
        "--json",
    ]);
    assert_eq!(out["kind"], "clump");
    let start = v3(&out["ray"]["start"]);
    assert!(
        (start - (eye + V3d::Z * 0.1)).length() < 1e-3,
        "start = eye + near·at: {start}"
    );
    assert!(out["by_sphere"]["atomic"].is_u64(), "{out}");
    assert!(out["by_triangles"]["atomic"].is_u64(), "{out}");
    let away = format!(
        "{},{},{}:{},{},{}",
        eye.x,
        eye.y,
        eye.z,
        eye.x,
        eye.y,
        eye.z - 1.0
    );
    let out = json(&[
        "pick",
        p.to_str().unwrap(),
        "--camera",
        &away,
        "--size",
        "640x480",
        "--pixel",
        "320,240",
        "--json",
    ]);
    assert!(out["by_sphere"].is_null() && out["by_triangles"].is_null());
}

/// dungeon.bsp: picking on a world reports the nearest triangle, equal to the minimum over
/// `rwkit collide` with the same ray.
#[test]
fn pick_on_dungeon_world_is_the_nearest_collide_hit() {
    let Some(p) = file("rwsdk37/viewers/wrldview/models/dungeon.bsp") else {
        return;
    };
    let bytes = std::fs::read(&p).unwrap();
    let f = RwFile::read(&bytes, &engine()).unwrap().file;
    let b = f.world().unwrap().bounding_box();
    let c = (b.sup + b.inf) * 0.5;
    let cam = format!(
        "{},{},{}:{},{},{}",
        c.x,
        c.y,
        c.z,
        c.x + 1.0,
        c.y - 0.2,
        c.z + 0.5
    );
    let out = json(&[
        "pick",
        p.to_str().unwrap(),
        "--camera",
        &cam,
        "--size",
        "320x240",
        "--pixel",
        "100,50",
        "--json",
    ]);
    assert_eq!(out["kind"], "world");
    let (s, e) = (v3(&out["ray"]["start"]), v3(&out["ray"]["end"]));
    let line = format!("{},{},{}:{},{},{}", s.x, s.y, s.z, e.x, e.y, e.z);
    let all = json(&["collide", p.to_str().unwrap(), "--line", &line, "--json"]);
    let min = all["hits"]
        .as_array()
        .unwrap()
        .iter()
        .map(|h| h["distance"].as_f64().unwrap())
        .fold(f64::INFINITY, f64::min);
    if min.is_finite() {
        assert!((out["triangle"]["distance"].as_f64().unwrap() - min).abs() < 1e-9);
    } else {
        assert!(out["triangle"].is_null());
    }
}

/// Bad arguments: two primitives, malformed numbers, a degenerate line, a missing file.
#[test]
fn collide_and_pick_reject_bad_arguments() {
    let Some(p) = file("rwsdk37/examples/collis2/models/world.bsp") else {
        return;
    };
    let f = p.to_str().unwrap();
    for args in [
        vec!["collide", f, "--line", "0,0,0:1,1,1", "--sphere", "0,0,0,1"],
        vec!["collide", f],
        vec!["collide", f, "--line", "0,0,0:1,1"],
        vec!["collide", f, "--line", "1,1,1:1,1,1"],
        vec!["collide", f, "--sphere", "0,0,0,-1"],
        vec!["collide", f, "--line", "nan,0,0:1,1,1"],
        vec!["collide", "/nonexistent.bsp", "--line", "0,0,0:1,1,1"],
        vec![
            "pick",
            f,
            "--camera",
            "0,0,0:0,0,0",
            "--size",
            "10x10",
            "--pixel",
            "1,1",
        ],
        vec![
            "pick",
            f,
            "--camera",
            "0,0,0:0,0,1",
            "--size",
            "0x10",
            "--pixel",
            "1,1",
        ],
        vec![
            "pick",
            f,
            "--camera",
            "0,0,0:0,0,1",
            "--size",
            "10x10",
            "--pixel",
            "1",
        ],
    ] {
        let out = rwkit(&args);
        assert!(!out.status.success(), "{args:?} should fail");
        assert!(!out.stderr.is_empty(), "{args:?}: a message");
    }
}
