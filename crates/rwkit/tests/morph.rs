//! `rwkit morph CLUMP --time T [--example-interpolators] [--json]`: the interpolator state
//! and morphed bounding sphere it prints for the morph example's files, checked against the
//! spec's golden values (AT-18, AT-19) and against morph-target spheres read straight from
//! the file bytes; and its errors.

use std::process::{Command, Output};

use serde_json::Value;

const HAND: &str = "rwsdk37/examples/morph/models/hand.dff";
const WORLD: &str = "rwsdk37/examples/morph/models/world.dff";

fn rwkit(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rwkit"))
        .args(args)
        .output()
        .expect("rwkit runs")
}

fn json_of(out: &Output) -> Value {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("JSON output")
}

fn u32_at(b: &[u8], o: usize) -> u32 {
    u32::from_le_bytes(b[o..o + 4].try_into().unwrap())
}
fn f32_at(b: &[u8], o: usize) -> f32 {
    f32::from_le_bytes(b[o..o + 4].try_into().unwrap())
}

/// The stored bounding spheres `[x, y, z, r]` of every morph target, read from the
/// geometry Struct by hand: it starts with {format, numTriangles, numVertices,
/// numMorphTargets} (3.4+ layout, no surface properties), then prelight colours (4 bytes a
/// vertex, with PRELIT 0x08), texture coordinates (8 bytes a vertex per set, bits 16–23),
/// triangles (8 bytes each), then per target: sphere, hasVertices, hasNormals, vertices,
/// normals (12 bytes a vertex each). Returns each target's sphere and vertex 0.
fn target_spheres(
    bytes: &[u8],
    format: u32,
    tris: u32,
    verts: u32,
    targets: u32,
) -> Vec<([f32; 4], [f32; 3])> {
    let key: Vec<u8> = [format, tris, verts, targets]
        .iter()
        .flat_map(|x| x.to_le_bytes())
        .collect();
    let start = bytes
        .windows(16)
        .position(|w| w == &key[..])
        .expect("the geometry struct header");
    let nv = verts as usize;
    let mut o = start + 16;
    if format & 0x08 != 0 {
        o += 4 * nv;
    }
    o += 8 * nv * ((format >> 16) & 0xFF) as usize;
    o += 8 * tris as usize;
    let mut out = Vec::new();
    for _ in 0..targets {
        let (has_v, has_n) = (u32_at(bytes, o + 16), u32_at(bytes, o + 20));
        assert_ne!(has_v, 0, "every target has vertices");
        let at = |k: usize| f32_at(bytes, o + 4 * k);
        // Words 0-3: the sphere; 4, 5: the flags; 6-8: vertex 0.
        out.push(([at(0), at(1), at(2), at(3)], [at(6), at(7), at(8)]));
        o += 24 + 12 * nv * (has_v != 0) as usize + 12 * nv * (has_n != 0) as usize;
    }
    out
}

fn f(v: &Value) -> f32 {
    v.as_f64().expect("a number") as f32
}

fn sphere_of(a: &Value) -> [f32; 4] {
    let s = &a["bounding_sphere"];
    let c = s["center"].as_array().unwrap();
    [f(&c[0]), f(&c[1]), f(&c[2]), f(&s["radius"])]
}

fn lerp4(a: [f32; 4], b: [f32; 4], t: f32) -> [f32; 4] {
    [0, 1, 2, 3].map(|i| a[i] + (b[i] - a[i]) * t)
}

fn assert_near4(got: [f32; 4], want: [f32; 4], tol: f32) {
    for i in 0..4 {
        assert!((got[i] - want[i]).abs() <= tol, "{got:?} vs {want:?}");
    }
}

/// AT-18 through the CLI: hand.dff at 0.25 s is in interpolator 1 (targets 1 → 2), value
/// 1/12, scale 1/6, fraction 0.5; the sphere is halfway between the stored spheres of
/// targets 1 and 2 (read from the bytes).
#[test]
fn cli_morph_hand_at18() {
    let Some(root) = rw_corpus::root() else {
        return;
    };
    let path = root.join(HAND);
    let p = path.to_str().unwrap();
    let v = json_of(&rwkit(&["morph", p, "--time", "0.25", "--json"]));
    assert_eq!(f(&v["time"]), 0.25);
    let atomics = v["atomics"].as_array().unwrap();
    assert_eq!(atomics.len(), 1);
    let a = &atomics[0];
    assert_eq!(a["interpolator"], 1);
    assert_eq!(a["interpolators"], 12);
    assert_eq!(a["morph_targets"], 13);
    assert_eq!((a["start"].as_u64(), a["end"].as_u64()), (Some(1), Some(2)));
    assert!((f(&a["value"]) - 0.083_333_3).abs() < 1e-5);
    assert!((f(&a["scale"]) - 0.166_666_7).abs() < 1e-5);
    assert!((f(&a["fraction"]) - 0.5).abs() < 1e-5);
    let bytes = std::fs::read(&path).unwrap();
    let targets = target_spheres(&bytes, 0x1007C, 3059, 1785, 13);
    assert_near4(sphere_of(a), lerp4(targets[1].0, targets[2].0, 0.5), 1e-3);
    // Vertex 0 halfway between targets 1 and 2.
    let (v1, v2) = (targets[1].1, targets[2].1);
    let v0: Vec<f32> = a["vertex_0"].as_array().unwrap().iter().map(f).collect();
    for k in 0..3 {
        assert!(
            (v0[k] - (v1[k] + (v2[k] - v1[k]) * 0.5)).abs() < 1e-3,
            "{v0:?}"
        );
    }
    // The text form names the same state.
    let out = rwkit(&["morph", p, "--time", "0.25"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("interpolator 1"), "{text}");
    assert!(text.contains("targets 1 -> 2"), "{text}");
    assert!(text.contains("vertex 0 ("), "{text}");
}

/// AT-19 through the CLI: world.dff has no interpolators (interpolator null, target 0's
/// sphere); with the example's it is 0.25 s into interpolator 1 (1 → 0) at 0.75 s — the
/// sphere a quarter of the way from target 1's zero sphere to target 0's — and at 7.5 s
/// in interpolator 5 at fraction 1, the sphere target 0's.
#[test]
fn cli_morph_world_example_at19() {
    let Some(root) = rw_corpus::root() else {
        return;
    };
    let path = root.join(WORLD);
    let p = path.to_str().unwrap();
    let bytes = std::fs::read(&path).unwrap();
    let targets = target_spheres(&bytes, 0x10074, 1152, 625, 4);
    let spheres: Vec<[f32; 4]> = targets.iter().map(|t| t.0).collect();
    assert_eq!(spheres[1], [0.0; 4], "§4.8: targets 1-3 have zero spheres");

    let v = json_of(&rwkit(&["morph", p, "--time", "0.75", "--json"]));
    let a = &v["atomics"][0];
    assert!(a["interpolator"].is_null());
    assert_eq!(a["interpolators"], 0);
    assert_near4(sphere_of(a), spheres[0], 0.0);

    let v = json_of(&rwkit(&[
        "morph",
        p,
        "--time",
        "0.75",
        "--example-interpolators",
        "--json",
    ]));
    let a = &v["atomics"][0];
    assert_eq!(a["interpolator"], 1);
    assert_eq!(a["interpolators"], 6);
    assert_eq!((a["start"].as_u64(), a["end"].as_u64()), (Some(1), Some(0)));
    assert!((f(&a["value"]) - 0.25).abs() < 1e-5);
    assert!((f(&a["scale"]) - 1.0).abs() < 1e-6);
    assert!((f(&a["fraction"]) - 0.25).abs() < 1e-5);
    assert_near4(sphere_of(a), lerp4(spheres[1], spheres[0], 0.25), 1e-5);

    let v = json_of(&rwkit(&[
        "morph",
        p,
        "--time",
        "7.5",
        "--example-interpolators",
        "--json",
    ]));
    let a = &v["atomics"][0];
    assert_eq!(a["interpolator"], 5);
    assert!((f(&a["value"]) - 2.0).abs() < 1e-4);
    assert!((f(&a["fraction"]) - 1.0).abs() < 1e-4);
    assert_near4(sphere_of(a), spheres[0], 1e-4);
    // The shape is target 0's: vertex 0 is target 0's vertex 0.
    let v0: Vec<f32> = a["vertex_0"].as_array().unwrap().iter().map(f).collect();
    for k in 0..3 {
        assert!((v0[k] - targets[0].1[k]).abs() < 1e-4, "{v0:?}");
    }
}

/// Errors: a time that is not a finite number ≥ 0, a missing file, a file without a clump.
#[test]
fn cli_morph_errors() {
    for t in ["nan", "inf", "-1"] {
        let out = rwkit(&["morph", "x.dff", "--time", t]);
        assert!(!out.status.success(), "--time {t}");
    }
    let out = rwkit(&["morph", "/nonexistent/x.dff", "--time", "1"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("x.dff"));
    let Some(root) = rw_corpus::root() else {
        return;
    };
    let txd = root.join("gta/dxtDecoding.txd");
    let out = rwkit(&["morph", txd.to_str().unwrap(), "--time", "1"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("no clump"));
}
