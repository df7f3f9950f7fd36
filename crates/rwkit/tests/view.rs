//! `rwkit view`: the window shows what `rwkit render` draws. The window runs under the
//! X server in `DISPLAY`, or under `xvfb-run` when there is none; without either (and without
//! `RWKIT_REQUIRE_DISPLAY`) the tests print a loud notice and skip. No GPU adapter skips
//! likewise unless `RWKIT_REQUIRE_GPU` is set.

use std::path::PathBuf;
use std::process::{Command, Output};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rwkit-view-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn have(cmd: &str) -> bool {
    Command::new("sh")
        .args(["-c", &format!("command -v {cmd}")])
        .output()
        .is_ok_and(|o| o.status.success())
}

/// Runs `rwkit view ARGS` in a window; `None` when there is no display to run it on.
fn view(args: &[&str]) -> Option<Output> {
    let bin = env!("CARGO_BIN_EXE_rwkit");
    let mut c = if std::env::var_os("DISPLAY").is_some() {
        Command::new(bin)
    } else if have("xvfb-run") {
        let mut c = Command::new("xvfb-run");
        c.args(["-a", "-s", "-screen 0 1280x1024x24", bin]);
        c
    } else {
        assert!(
            std::env::var_os("RWKIT_REQUIRE_DISPLAY").is_none(),
            "RWKIT_REQUIRE_DISPLAY is set but there is no DISPLAY and no xvfb-run"
        );
        eprintln!("\n*** SKIPPED: no DISPLAY and no xvfb-run for rwkit view ***\n");
        return None;
    };
    let o = c.arg("view").args(args).output().expect("run rwkit view");
    if !o.status.success() && stderr(&o).contains("no GPU adapter") {
        assert!(
            std::env::var_os("RWKIT_REQUIRE_GPU").is_none(),
            "RWKIT_REQUIRE_GPU is set but: {}",
            stderr(&o)
        );
        eprintln!("\n*** SKIPPED: no GPU adapter for rwkit view ***\n");
        return None;
    }
    Some(o)
}

fn render(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rwkit"))
        .arg("render")
        .args(args)
        .output()
        .expect("run rwkit render")
}

/// Pixels differing by more than 3 in any channel.
fn differing(a: &PathBuf, b: &PathBuf) -> usize {
    let (a, b) = (
        image::open(a).unwrap().to_rgba8(),
        image::open(b).unwrap().to_rgba8(),
    );
    assert_eq!(a.dimensions(), b.dimensions());
    a.pixels()
        .zip(b.pixels())
        .filter(|(p, q)| p.0.iter().zip(q.0).any(|(x, y)| x.abs_diff(y) > 3))
        .count()
}

/// The first frame of the window (no time has passed yet) equals `rwkit render` with the
/// same camera (`auto`), lights, time and size.
fn window_matches_render(name: &str, scene: &[&str]) {
    let shot = tmp(&format!("{name}-view.png"));
    let mut args = scene.to_vec();
    args.extend_from_slice(&["--size", "160x120", "--frames", "1", "--screenshot"]);
    args.push(shot.to_str().unwrap());
    let Some(o) = view(&args) else { return };
    assert!(o.status.success(), "{name}: {}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("1 frames in") && out.contains("fps at 160x120"),
        "{out}"
    );
    // On Xvfb + lavapipe the window surface can be read back: the screenshot is what the
    // window showed, not the off-screen raster.
    assert!(out.contains("the window's pixels"), "{out}");
    let png = tmp(&format!("{name}-render.png"));
    let mut args = scene.to_vec();
    args.extend_from_slice(&["--size", "160x120", "-o", png.to_str().unwrap()]);
    let r = render(&args);
    assert!(r.status.success(), "{name}: {}", stderr(&r));
    let bad = differing(&shot, &png);
    assert!(
        bad <= 160 * 120 / 100,
        "{name}: {bad} pixels differ from rwkit render"
    );
}

#[test]
fn view_shows_what_render_draws() {
    let Some(root) = rw_corpus::root() else {
        return;
    };
    let m = root.join("rwsdk37/viewers/clmpview/models");
    let (dff, txd) = (m.join("dice.dff"), m.join("dice_d3d9.txd"));
    window_matches_render(
        "dice",
        &[dff.to_str().unwrap(), "--txd", txd.to_str().unwrap()],
    );
    let h = root.join("rwsdk37/examples/hanim1/models");
    let (clump, anim) = (h.join("clump.dff"), h.join("anim0.anm"));
    window_matches_render(
        "hanim1",
        &[
            clump.to_str().unwrap(),
            "--anim",
            anim.to_str().unwrap(),
            "--time",
            "0.5",
        ],
    );
}

#[test]
fn view_plays_the_sample_for_many_frames() {
    let shot = tmp("sample.png");
    let Some(o) = view(&[
        "--sample",
        "--size",
        "128x96",
        "--frames",
        "20",
        "--screenshot",
        shot.to_str().unwrap(),
    ]) else {
        return;
    };
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).contains("20 frames in"));
    let img = image::open(&shot).unwrap().to_rgba8();
    assert_eq!(img.dimensions(), (128, 96));
    // The cube covers the centre; the corner is the clear colour.
    assert_ne!(img.get_pixel(64, 48).0, [48, 48, 56, 255]);
    assert_eq!(img.get_pixel(0, 0).0, [48, 48, 56, 255]);
}

#[test]
fn view_reports_bad_input() {
    let Some(o) = view(&["/nonexistent/file.dff", "--frames", "1"]) else {
        return;
    };
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("/nonexistent/file.dff"),
        "{}",
        stderr(&o)
    );
    let Some(o) = view(&["--sample", "--size", "0x5", "--frames", "1"]) else {
        return;
    };
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--size"), "{}", stderr(&o));
}
