//! `rwkit uvanim FILE [--uva DICT] --time T [--json]` on the SDK's uvanim example files
//! (expected matrices from spec ch19 §4.8 and §7 AT-07…AT-09) and on bad input.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

const DIR: &str = "rwsdk37/examples/uvanim/models";

fn rwkit(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rwkit"))
        .args(args)
        .output()
        .expect("rwkit runs")
}

fn model(root: &Path, name: &str) -> String {
    root.join(DIR).join(name).to_str().unwrap().to_owned()
}

fn corpus() -> Option<PathBuf> {
    rw_corpus::root()
}

fn json(o: &Output) -> Value {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).expect("JSON output")
}

/// `[[Rx, Ux, Px], [Ry, Uy, Py]]` as numbers.
fn rows(v: &Value) -> [[f64; 3]; 2] {
    let r = |i: usize| {
        let a = v[i].as_array().unwrap();
        [
            a[0].as_f64().unwrap(),
            a[1].as_f64().unwrap(),
            a[2].as_f64().unwrap(),
        ]
    };
    [r(0), r(1)]
}

fn close(a: [[f64; 3]; 2], b: [[f64; 3]; 2], tol: f64) -> bool {
    a.iter()
        .flatten()
        .zip(b.iter().flatten())
        .all(|(x, y)| (x - y).abs() <= tol)
}

/// AT-07 through the CLI: lavawrld.uva's "lava" at t = 1 scrolls v by 0.4; channel 1 none.
#[test]
fn uva_lava_at_one_second() {
    let Some(root) = corpus() else { return };
    let v = json(&rwkit(&[
        "uvanim",
        &model(&root, "lavawrld.uva"),
        "--time",
        "1",
        "--json",
    ]));
    let mats = v["materials"].as_array().unwrap();
    assert_eq!(mats.len(), 1);
    assert_eq!(mats[0]["name"], "lava");
    assert_eq!(mats[0]["duration"], 5.0);
    let m0 = rows(&mats[0]["channels"][0]);
    assert!(
        close(m0, [[1.0, 0.0, 0.0], [0.0, 1.0, 0.4]], 1e-5),
        "{m0:?}"
    );
    assert!(mats[0]["channels"][1].is_null());
}

/// tunnel.uva: three animations in dictionary order, each with its slot-0 matrix.
#[test]
fn uva_tunnel_lists_every_animation() {
    let Some(root) = corpus() else { return };
    let v = json(&rwkit(&[
        "uvanim",
        &model(&root, "tunnel.uva"),
        "--time",
        "1.25",
        "--json",
    ]));
    let names: Vec<&str> = v["materials"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["1 - Default", "2 - Default", "Material #0"]);
    // "1 - Default": x = 0.3·t.
    let m0 = rows(&v["materials"][0]["channels"][0]);
    assert!(
        close(m0, [[1.0, 0.0, 0.375], [0.0, 1.0, 0.0]], 1e-5),
        "{m0:?}"
    );
}

/// AT-04 / AT-09 through the CLI: tunalpha.dff linked to tunnel.uva has "Material #0" and
/// "2 - Default"; at t = 1 the latter maps (0, 0) to (−0.147690, −0.129851) and (1, 0) to
/// (1.129851, −0.147690), so Px, Py = the first and Rx + Px, Ry + Py the second.
#[test]
fn dff_tunalpha_linked() {
    let Some(root) = corpus() else { return };
    let v = json(&rwkit(&[
        "uvanim",
        &model(&root, "tunalpha.dff"),
        "--uva",
        &model(&root, "tunnel.uva"),
        "--time",
        "1",
        "--json",
    ]));
    let mats = v["materials"].as_array().unwrap();
    assert_eq!(mats.len(), 2);
    let slot = |m: &Value| m["slots"][0].clone();
    assert_eq!(slot(&mats[0])["name"], "Material #0");
    assert_eq!(slot(&mats[1])["name"], "2 - Default");
    assert!(mats.iter().all(|m| slot(m)["linked"] == true));
    // "Material #0": y 0 → 1 over 3.3333 s: 0.3 at t = 1.
    let a = rows(&mats[0]["channels"][0]);
    assert!(close(a, [[1.0, 0.0, 0.0], [0.0, 1.0, 0.3]], 1e-4), "{a:?}");
    let b = rows(&mats[1]["channels"][0]);
    let (px, py) = (-0.147690, -0.129851);
    let (rx, ry) = (1.129851 - px, -0.147690 - py);
    assert!(
        (b[0][2] - px).abs() < 1e-4 && (b[1][2] - py).abs() < 1e-4,
        "{b:?}"
    );
    assert!(
        (b[0][0] - rx).abs() < 1e-4 && (b[1][0] - ry).abs() < 1e-4,
        "{b:?}"
    );
}

/// Without --uva every slot is an unlinked identity placeholder (R-UV-3).
#[test]
fn dff_without_dictionary_gives_placeholders() {
    let Some(root) = corpus() else { return };
    let o = rwkit(&["uvanim", &model(&root, "tunalpha.dff"), "--time", "1"]);
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("slot 0 \"Material #0\" (not in the dictionary: identity): channel 0 [[1, 0, 0], [0, 1, 0]]"),
        "{text}"
    );
}

/// AT-08 through the CLI on the world: lavawrld.bsp at t = 5.5 wraps to 0.5 (pos.y 0.2).
#[test]
fn bsp_lava_wraps() {
    let Some(root) = corpus() else { return };
    let v = json(&rwkit(&[
        "uvanim",
        &model(&root, "lavawrld.bsp"),
        "--uva",
        &model(&root, "lavawrld.uva"),
        "--time",
        "5.5",
        "--json",
    ]));
    let mats = v["materials"].as_array().unwrap();
    assert_eq!(mats.len(), 1);
    assert!(mats[0]["material"].is_u64());
    let m0 = rows(&mats[0]["channels"][0]);
    assert!(
        close(m0, [[1.0, 0.0, 0.0], [0.0, 1.0, 0.2]], 1e-5),
        "{m0:?}"
    );
}

/// A file with no UV animation says so.
#[test]
fn no_animated_materials() {
    let Some(root) = corpus() else { return };
    let o = rwkit(&["uvanim", &model(&root, "wormhole.dff"), "--time", "0"]);
    assert!(o.status.success());
    assert_eq!(
        String::from_utf8_lossy(&o.stdout),
        "no UV-animated materials\n"
    );
}

/// Bad input: a NaN time, a missing file, --uva with a .uva, and garbage bytes fail with a
/// message and exit code 1, never a panic.
#[test]
fn bad_input_fails_cleanly() {
    let Some(root) = corpus() else { return };
    let junk = std::env::temp_dir().join(format!("rwkit-uvanim-{}.uva", std::process::id()));
    std::fs::write(&junk, [0x2Bu8, 0, 0, 0, 0xFF, 0xFF, 0xFF, 0x7F, 0, 0, 0, 0]).unwrap();
    let lava = model(&root, "lavawrld.uva");
    for args in [
        vec!["uvanim", lava.as_str(), "--time", "NaN"],
        vec!["uvanim", "/nonexistent/x.dff", "--time", "1"],
        vec![
            "uvanim",
            lava.as_str(),
            "--uva",
            lava.as_str(),
            "--time",
            "1",
        ],
        vec!["uvanim", junk.to_str().unwrap(), "--time", "1"],
    ] {
        let o = rwkit(&args);
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.starts_with("rwkit: "), "{err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    let _ = std::fs::remove_file(junk);
}
