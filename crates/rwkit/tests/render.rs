//! `rwkit render`: PNGs of the built-in sample and corpus files, and clear errors for bad
//! arguments. Rendering needs a GPU adapter: without one (and without `RWKIT_REQUIRE_GPU`)
//! the drawing tests print a loud notice and skip.

use std::path::PathBuf;
use std::process::{Command, Output};

fn rwkit(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rwkit"))
        .args(args)
        .output()
        .expect("run rwkit")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rwkit-render-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Whether a failed render failed only for want of an adapter (then the test skips).
fn no_gpu(o: &Output) -> bool {
    if !o.status.success() && stderr(o).contains("no GPU adapter") {
        assert!(
            std::env::var_os("RWKIT_REQUIRE_GPU").is_none(),
            "RWKIT_REQUIRE_GPU is set but: {}",
            stderr(o)
        );
        eprintln!("\n*** SKIPPED: no GPU adapter for rwkit render ***\n");
        return true;
    }
    false
}

fn png_size(p: &PathBuf) -> (u32, u32) {
    let img = image::open(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    (img.width(), img.height())
}

#[test]
fn render_sample_writes_a_png() {
    let out = tmp("sample.png");
    let o = rwkit(&[
        "render",
        "--sample",
        "--size",
        "96x64",
        "--time",
        "0.5",
        "-o",
        out.to_str().unwrap(),
    ]);
    if no_gpu(&o) {
        return;
    }
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(png_size(&out), (96, 64));
    let img = image::open(&out).unwrap().to_rgba8();
    // The cube covers the centre: not the clear colour (48, 48, 56).
    assert_ne!(img.get_pixel(48, 32).0, [48, 48, 56, 255]);
    assert_eq!(img.get_pixel(0, 0).0, [48, 48, 56, 255]);
}

#[test]
fn render_corpus_dice_with_txd_and_lights() {
    let Some(root) = rw_corpus::root() else {
        return;
    };
    let m = root.join("rwsdk37/viewers/clmpview/models");
    let out = tmp("dice.png");
    let o = rwkit(&[
        "render",
        m.join("dice.dff").to_str().unwrap(),
        "--txd",
        m.join("dice_d3d9.txd").to_str().unwrap(),
        "--light",
        "ambient:1,1,1",
        "--size",
        "64x64",
        "-o",
        out.to_str().unwrap(),
    ]);
    if no_gpu(&o) {
        return;
    }
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(png_size(&out), (64, 64));
}

#[test]
fn render_hanim1_posed() {
    let Some(root) = rw_corpus::root() else {
        return;
    };
    let m = root.join("rwsdk37/examples/hanim1/models");
    let out = tmp("hanim1.png");
    let o = rwkit(&[
        "render",
        m.join("clump.dff").to_str().unwrap(),
        "--anim",
        m.join("anim0.anm").to_str().unwrap(),
        "--time",
        "1.25",
        "--camera",
        "0,0,300:0,0,0",
        "--size",
        "64x64",
        "-o",
        out.to_str().unwrap(),
    ]);
    if no_gpu(&o) {
        return;
    }
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(png_size(&out), (64, 64));
}

/// Renders `args` with a fixed camera at 64×64 and returns the pixels (`None`: skipped).
fn render_pixels(name: &str, args: &[&str]) -> Option<Vec<u8>> {
    let out = tmp(name);
    let mut all = vec!["render"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--size", "64x64", "-o", out.to_str().unwrap()]);
    let o = rwkit(&all);
    if no_gpu(&o) {
        return None;
    }
    assert!(o.status.success(), "{name}: {}", stderr(&o));
    Some(image::open(&out).unwrap().to_rgba8().into_raw())
}

#[test]
fn render_morph_and_dmorph_move_with_time() {
    let Some(root) = rw_corpus::root() else {
        return;
    };
    let hand = root.join("rwsdk37/examples/morph/models/hand.dff");
    let hand = hand.to_str().unwrap();
    let cam = "130,280,200:130,280,0";
    let Some(a) = render_pixels("hand0.png", &[hand, "--camera", cam, "--time", "0"]) else {
        return;
    };
    let b = render_pixels("hand1.png", &[hand, "--camera", cam, "--time", "1.1"]).unwrap();
    assert_ne!(a, b, "the hand morphs between 0 s and 1.1 s");
    let m = root.join("rwsdk37/examples/dmorph/models");
    let face = m.join("face.dff");
    let dma = m.join("face.dma");
    let (face, dma) = (face.to_str().unwrap(), dma.to_str().unwrap());
    let still = render_pixels("face.png", &[face, "--time", "1"]).unwrap();
    let moved = render_pixels("face1.png", &[face, "--dma", dma, "--time", "1"]).unwrap();
    assert_ne!(still, moved, "the DMorph animation moves the face");
    let globe = root.join("rwsdk37/examples/morph/models/world.dff");
    let globe = globe.to_str().unwrap();
    let g0 = render_pixels("g0.png", &[globe, "--time", "0.75"]).unwrap();
    let g1 = render_pixels("g1.png", &[globe, "--morph-example", "--time", "0.75"]).unwrap();
    assert_ne!(g0, g1, "--morph-example makes the globe morph");
    // A DMorph animation on a clump without delta targets is an error.
    let o = rwkit(&[
        "render",
        hand,
        "--dma",
        dma,
        "-o",
        tmp("x.png").to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("DMorph"), "{}", stderr(&o));
}

#[test]
fn render_bad_arguments_fail_with_one_line() {
    let out = tmp("bad.png");
    let o = out.to_str().unwrap();
    for (args, needle) in [
        (
            vec!["render", "--sample", "--size", "0x5", "-o", o],
            "--size",
        ),
        (
            vec!["render", "--sample", "--size", "big", "-o", o],
            "--size",
        ),
        (
            vec!["render", "--sample", "--light", "laser:1,2,3", "-o", o],
            "--light",
        ),
        (
            vec![
                "render",
                "--sample",
                "--light",
                "directional:0,0,0:1,1,1",
                "-o",
                o,
            ],
            "zero",
        ),
        (
            vec!["render", "--sample", "--camera", "1,2:3", "-o", o],
            "--camera",
        ),
        (vec!["render", "/nonexistent.dff", "-o", o], "nonexistent"),
    ] {
        let r = rwkit(&args);
        assert!(!r.status.success(), "{args:?} succeeded");
        let e = stderr(&r);
        assert!(e.contains(needle), "{args:?}: {e}");
    }
    assert!(!out.exists(), "no output written on error");
}

/// `--uva`: the tunnel's UV animations (uvanim example) played to two times give different
/// images (the texture scrolls); without `--uva` the time changes nothing.
#[test]
fn render_uvanim_tunnel_with_uva_animates() {
    let Some(root) = rw_corpus::root() else {
        return;
    };
    let m = root.join("rwsdk37/examples/uvanim/models");
    let run = |name: &str, uva: bool, t: &str| {
        let out = tmp(name);
        let mut args = vec![
            "render".to_string(),
            m.join("tunnel.dff").to_str().unwrap().to_string(),
            "--light".into(),
            "ambient:1,1,1".into(),
            "--time".into(),
            t.into(),
            "--size".into(),
            "64x64".into(),
            "-o".into(),
            out.to_str().unwrap().to_string(),
        ];
        if uva {
            args.push("--uva".into());
            args.push(m.join("tunnel.uva").to_str().unwrap().to_string());
        }
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        (rwkit(&a), out)
    };
    let (o, a) = run("tun_a.png", true, "0");
    if no_gpu(&o) {
        return;
    }
    assert!(o.status.success(), "{}", stderr(&o));
    let (o, b) = run("tun_b.png", true, "0.7");
    assert!(o.status.success(), "{}", stderr(&o));
    let (o, c) = run("tun_c.png", false, "0.7");
    assert!(o.status.success(), "{}", stderr(&o));
    let (o, d) = run("tun_d.png", false, "0");
    assert!(o.status.success(), "{}", stderr(&o));
    let px = |p: &PathBuf| image::open(p).unwrap().to_rgba8().into_raw();
    assert_ne!(px(&a), px(&b), "the UV animation moves the texture");
    assert_eq!(px(&c), px(&d), "without --uva the time does not matter");
}

#[test]
fn render_bad_uva_fails_with_one_line() {
    let Some(root) = rw_corpus::root() else {
        return;
    };
    let m = root.join("rwsdk37/examples/uvanim/models");
    let bad = tmp("bad.uva");
    std::fs::write(&bad, b"not a uv anim dictionary").unwrap();
    let out = tmp("never.png");
    let o = rwkit(&[
        "render",
        m.join("tunnel.dff").to_str().unwrap(),
        "--uva",
        bad.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("uva"), "{e}");
    assert_eq!(e.trim().lines().count(), 1, "{e}");
    assert!(!out.exists());
}
