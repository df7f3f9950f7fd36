//! `rwkit dmorph CLUMP.dff ANIM.dma --time T [--json]`: the values it prints for the dmorph
//! example (face.dff + face.dma) against spec AT-23's table, for a hand-written `.dma`, and its
//! errors.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

fn rwkit(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rwkit"))
        .args(args)
        .output()
        .expect("rwkit runs")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rwkit-dmorph-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// face.dff and face.dma, under `models/` or not (the corpus README and folder disagree).
fn face() -> Option<(PathBuf, PathBuf)> {
    let root = rw_corpus::root()?;
    for dir in ["rwsdk37/examples/dmorph/models", "rwsdk37/examples/dmorph"] {
        let d = root.join(dir);
        if d.join("face.dff").is_file() {
            return Some((d.join("face.dff"), d.join("face.dma")));
        }
    }
    panic!("face.dff not in the corpus");
}

fn json_values(out: &Output) -> Vec<(String, f64)> {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    let atomics = v["atomics"].as_array().unwrap();
    assert_eq!(atomics.len(), 1);
    atomics[0]["targets"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| {
            (
                t["name"].as_str().unwrap().to_string(),
                t["value"].as_f64().unwrap(),
            )
        })
        .collect()
}

/// Spec AT-23 (face.dma on face.dff's 2-target atomic): values after one AddTime.
#[test]
fn at23_values_of_face() {
    let Some((dff, dma)) = face() else {
        return;
    };
    for (t, want, looped) in [
        ("0.3", [0.473684, 0.0], false),
        ("0.8", [0.583333, 0.0], false),
        ("1.2", [0.0, 0.454546], false),
        ("2.1", [0.157895, 0.0], true),
        ("4.05", [0.0789474, 0.0], true),
    ] {
        let out = rwkit(&["dmorph", s(&dff), s(&dma), "--time", t, "--json"]);
        let vals = json_values(&out);
        assert_eq!(vals[0].0, "rage01");
        assert_eq!(vals[1].0, "smile01");
        for i in 0..2 {
            assert!((vals[i].1 - want[i]).abs() < 1e-5, "t {t}: {vals:?}");
        }
        let v: Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(v["atomics"][0]["looped"], looped, "t {t}");
    }
    // Text output names the targets.
    let out = rwkit(&["dmorph", s(&dff), s(&dma), "--time", "0.3"]);
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("rage01") && text.contains("smile01"),
        "{text}"
    );
}

/// A hand-written .dma: one target sequence (0 → 1 over 2 s, then NULLFRAME) for a 2-target
/// geometry: target 0 is at t/2, target 1 (no sequence) at 0; past the end the value stays
/// at the last computed one.
#[test]
fn hand_written_dma() {
    let Some((dff, _)) = face() else {
        return;
    };
    let mut st = Vec::new();
    for w in [0x100u32, 0, 1, 1, 1] {
        st.extend(w.to_le_bytes());
    }
    for f in [0.0f32, 1.0, 2.0, 0.5] {
        st.extend(f.to_le_bytes());
    }
    st.extend(u32::MAX.to_le_bytes());
    let mut b = Vec::new();
    for w in [
        0x1Eu32,
        st.len() as u32 + 12,
        0x1C02_FFFF,
        1,
        st.len() as u32,
        0x1C02_FFFF,
    ] {
        b.extend(w.to_le_bytes());
    }
    b.extend(st);
    let p = tmp("one.dma");
    std::fs::write(&p, &b).unwrap();
    let vals = json_values(&rwkit(&[
        "dmorph",
        s(&dff),
        s(&p),
        "--time",
        "0.5",
        "--json",
    ]));
    assert!(
        (vals[0].1 - 0.25).abs() < 1e-6 && vals[1].1 == 0.0,
        "{vals:?}"
    );
    let vals = json_values(&rwkit(&[
        "dmorph",
        s(&dff),
        s(&p),
        "--time",
        "1.5",
        "--json",
    ]));
    assert!((vals[0].1 - 0.75).abs() < 1e-6);
    let vals = json_values(&rwkit(&["dmorph", s(&dff), s(&p), "--time", "0", "--json"]));
    assert_eq!(vals[0].1, 0.0);
}

/// `rwkit info` summarises a .dma: targets, frames per target, cycle durations (§4.8: 2
/// targets of 4 frames, 2.0 s cycles).
#[test]
fn info_summarises_dma() {
    let Some((_, dma)) = face() else {
        return;
    };
    let out = rwkit(&["info", s(&dma), "--json"]);
    assert!(out.status.success());
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    let text = v.to_string();
    assert!(text.contains("\"targets\":2"), "{text}");
    assert!(text.contains("\"frames\":[4,4]"), "{text}");
    assert!(text.contains("\"cycle_durations\":[2.0"), "{text}");
}

#[test]
fn errors() {
    let Some((dff, dma)) = face() else {
        return;
    };
    for t in ["-1", "NaN", "inf"] {
        let out = rwkit(&["dmorph", s(&dff), s(&dma), "--time", t]);
        assert!(!out.status.success(), "--time {t}");
        assert!(String::from_utf8_lossy(&out.stderr).contains("--time"));
    }
    // The animation and the clump swapped; a missing file; a zero-duration frame.
    assert!(!rwkit(&["dmorph", s(&dma), s(&dff), "--time", "1"])
        .status
        .success());
    assert!(
        !rwkit(&["dmorph", s(&dff), "/nonexistent.dma", "--time", "1"])
            .status
            .success()
    );
    let mut bad = std::fs::read(&dma).unwrap();
    // T0 f0's duration: header 12 + struct header 12 + 16 + numFrames 4 + start, end.
    bad[12 + 12 + 16 + 4 + 8..][..4].copy_from_slice(&0f32.to_le_bytes());
    let p = tmp("bad.dma");
    std::fs::write(&p, &bad).unwrap();
    let out = rwkit(&["dmorph", s(&dff), s(&p), "--time", "1"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("duration"));
    // `rwkit check` rejects it too, and accepts the real file.
    let out = rwkit(&["check", s(&p)]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stdout).contains("dmorph animation"));
    assert!(rwkit(&["check", s(&dma)]).status.success());
    // A clump without DMorph geometry.
    let root = rw_corpus::root().unwrap();
    let plain = root.join("rwsdk37/examples/hanim1/models/clump.dff");
    if plain.is_file() {
        let out = rwkit(&["dmorph", s(&plain), s(&dma), "--time", "1"]);
        assert!(!out.status.success());
        assert!(String::from_utf8_lossy(&out.stderr).contains("DMorph"));
    }
}
