//! The `rwkit` command line: `info`, `check` (AT-45) and `convert` on the built-in sample,
//! the corpus and bad input.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn rwkit(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rwkit"))
        .args(args)
        .output()
        .expect("rwkit runs")
}

fn corpus() -> Option<PathBuf> {
    rw_corpus::root()
}

fn corpus_files(root: &Path) -> Vec<PathBuf> {
    rw_corpus::files(root)
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rwkit-cli-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn info_sample_text_and_json() {
    let o = rwkit(&["info", "--sample"]);
    assert!(o.status.success());
    let s = stdout(&o);
    assert!(s.contains("clump [0x10] @0"), "{s}");
    assert!(s.contains("24 vertices, 12 triangles"), "{s}");
    let o = rwkit(&["info", "--sample", "--json"]);
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["objects"][0]["kind"], "clump");
    assert_eq!(v["objects"][0]["geometries"][0]["triangles"], 12);
    assert_eq!(v["chunks"][0]["version"], "3.7.0.2");
    assert_eq!(v["plugins"][0]["id"], "0x50E");
}

/// AT-17 through the CLI: the hanim1 clump's summary.
#[test]
fn info_json_hanim1_summary() {
    let Some(root) = corpus() else { return };
    let f = root.join("rwsdk37/examples/hanim1/models/clump.dff");
    let o = rwkit(&["info", f.to_str().unwrap(), "--json"]);
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let c = &v["objects"][0];
    assert_eq!(c["frames"], 57);
    assert_eq!(c["atomics"], 12);
    assert_eq!(c["geometries"].as_array().unwrap().len(), 12);
    assert_eq!(c["vertices"], 3939);
    assert_eq!(c["triangles"], 7100);
    assert_eq!(c["materials"], 12);
    let names: Vec<&str> = v["plugins"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["name"].as_str().unwrap())
        .collect();
    for p in ["hanim", "skin", "right to render", "bin mesh"] {
        assert!(names.contains(&p), "{names:?}");
    }
}

/// AT-45: `rwkit check` exits 0 for every corpus file (with the §6 notes), and 1 with one line
/// naming the chunk path and offset for a truncated cube.
#[test]
fn at_45_check() {
    let Some(root) = corpus() else { return };
    for f in corpus_files(&root) {
        let o = rwkit(&["check", f.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(0), "{}: {}", f.display(), stdout(&o));
    }
    let o = rwkit(&["check", root.join("misc/rwbs_sample.dff").to_str().unwrap()]);
    let s = stdout(&o);
    assert_eq!(
        s.matches("stray bytes after the last child").count(),
        1,
        "{s}"
    );
    let o = rwkit(&["check", root.join("gta/wuzimu.dff").to_str().unwrap()]);
    assert!(stdout(&o).contains("1505 bytes of zero padding"));

    let cube =
        std::fs::read(root.join("rwsdk37/examples/Tutorials/Tutorial2/models/cube.dff")).unwrap();
    let t = tmp("cube500.dff");
    std::fs::write(&t, &cube[..500]).unwrap();
    let o = rwkit(&["check", t.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let s = stdout(&o);
    assert_eq!(s.lines().count(), 1, "{s}");
    assert!(
        s.contains("clump/geometry list/geometry[0]/struct: 108 bytes past end at 0xAC"),
        "{s}"
    );
}

/// `check` never exits with anything but 0 or 1, whatever the input.
#[test]
fn check_bad_input_exits_1() {
    let cases: Vec<(&str, Vec<u8>)> = vec![
        ("empty.dff", vec![]),
        (
            "garbage.dff",
            (0..200u32).map(|i| (i * 37 % 251) as u8).collect(),
        ),
        (
            "huge.dff",
            [0x10u32, 0xFFFF_FFF0, 0x1C02_FFFF]
                .iter()
                .flat_map(|w| w.to_le_bytes())
                .collect(),
        ),
        ("zeros.dff", vec![0; 64]),
    ];
    for (name, bytes) in cases {
        let t = tmp(name);
        std::fs::write(&t, bytes).unwrap();
        let o = rwkit(&["check", t.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(1), "{name}: {}", stdout(&o));
        assert_eq!(stdout(&o).lines().count(), 1, "{name}");
    }
    let o = rwkit(&["check", "/nonexistent/file.dff"]);
    assert_eq!(o.status.code(), Some(1));
}

/// `convert` reproduces every corpus file, and a failing conversion leaves an existing OUT as it was.
#[test]
fn convert_round_trip_and_failure_keeps_output() {
    let sample = tmp("sample.dff");
    let o = rwkit(&["convert", "/nonexistent/in.dff", sample.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    std::fs::write(&sample, b"keep me").unwrap();
    let bad = tmp("bad.dff");
    std::fs::write(&bad, [0x10, 0, 0, 0, 0xFF, 0xFF, 0, 0, 0, 0, 0, 0]).unwrap();
    let o = rwkit(&["convert", bad.to_str().unwrap(), sample.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(std::fs::read(&sample).unwrap(), b"keep me");
    let Some(root) = corpus() else { return };
    // Every corpus file, read with every plugin rwkit attaches (typed skin, HAnim, morph,
    // delta morph, MatFX, UV animation ...), writes back byte-identical.
    for src in corpus_files(&root) {
        let out = tmp("out.bin");
        let o = rwkit(&["convert", src.to_str().unwrap(), out.to_str().unwrap()]);
        assert!(o.status.success(), "{}", src.display());
        assert!(
            std::fs::read(&out).unwrap() == std::fs::read(&src).unwrap(),
            "{} does not round-trip",
            src.display()
        );
    }
    let out = tmp("stripped.dff");
    let o = rwkit(&[
        "convert",
        root.join("gta/wuzimu.dff").to_str().unwrap(),
        out.to_str().unwrap(),
        "--strip-padding",
    ]);
    assert!(o.status.success());
    assert_eq!(std::fs::metadata(&out).unwrap().len(), 83968 - 1505);
}

/// `rwkit anim info`, `compress` and `delta` on the hanim examples: the counts are the file
/// header's; compressing `uncompressed.anm` gives RenderWare's `compressed.anm` except for the
/// junk previous-frame words of the 56 initial keyframes.
#[test]
fn anim_info_compress_delta() {
    let Some(root) = corpus() else { return };
    let unc = root.join("rwsdk37/examples/hanim4/models/uncompressed.anm");
    let bytes = std::fs::read(&unc).unwrap();
    let word = |b: &[u8], at: usize| u32::from_le_bytes(b[at..at + 4].try_into().unwrap());
    let o = rwkit(&["anim", "info", unc.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["scheme"], 1);
    assert_eq!(v["keyframes"], word(&bytes, 20));
    assert_eq!(
        v["duration"].as_f64().unwrap() as f32,
        f32::from_bits(word(&bytes, 28))
    );
    assert_eq!(v["nodes"], 56, "hanim1's clump has 56 HAnim nodes (AT-17)");

    let out = tmp("compressed.anm");
    let o = rwkit(&[
        "anim",
        "compress",
        unc.to_str().unwrap(),
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let ours = std::fs::read(&out).unwrap();
    let rw = std::fs::read(root.join("rwsdk37/examples/hanim4/models/compressed.anm")).unwrap();
    assert_eq!(ours.len(), rw.len());
    let junk = |i: usize| (0..56).any(|k| (32 + 22 * k + 18..32 + 22 * k + 22).contains(&i));
    let differing: Vec<usize> = (0..rw.len())
        .filter(|&i| ours[i] != rw[i] && !junk(i))
        .collect();
    assert!(
        differing.is_empty(),
        "differs at {:?}",
        &differing[..differing.len().min(8)]
    );

    let o = rwkit(&[
        "anim",
        "compress",
        out.to_str().unwrap(),
        tmp("again.anm").to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(1),
        "a compressed animation is not compressed again"
    );

    let base = root.join("rwsdk37/examples/hanim2/models/delta.anm");
    let d = tmp("delta.anm");
    let o = rwkit(&[
        "anim",
        "delta",
        base.to_str().unwrap(),
        d.to_str().unwrap(),
        "--time",
        "0",
    ]);
    assert!(o.status.success());
    let o = rwkit(&["anim", "info", d.to_str().unwrap(), "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let src = std::fs::read(&base).unwrap();
    assert_eq!(v["keyframes"], word(&src, 20));
    // A delta relative to time 0: each node's keyframe at time 0 becomes the identity
    // (quaternion (0,0,0,1), translation 0); standard keyframes are 36 bytes from offset 32.
    let delta = std::fs::read(&d).unwrap();
    let f = |at: usize| f32::from_bits(word(&delta, at));
    let nodes = v["nodes"].as_u64().unwrap() as usize;
    for k in 0..nodes {
        let at = 32 + 36 * k;
        assert_eq!(f(at), 0.0, "initial keyframe {k} is at time 0");
        let q = [f(at + 4), f(at + 8), f(at + 12), f(at + 16)];
        let t = [f(at + 20), f(at + 24), f(at + 28)];
        assert!(
            (q[0].abs() + q[1].abs() + q[2].abs()) < 1e-5 && (q[3].abs() - 1.0).abs() < 1e-5,
            "{k}: {q:?}"
        );
        assert!(t.iter().all(|x| x.abs() < 1e-4), "{k}: {t:?}");
    }
}
