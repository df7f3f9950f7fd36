//! rw-render frame benchmarks (task step 6):
//! * CPU frame preparation of the hanim1 clump: advance the animation 1/60 s, pose
//!   (`RpHAnimHierarchyUpdateMatrices`), skin (rw-anim's `SkinningJob`), build the scene and
//!   fill the vertex/index/uniform arrays ([`rw_render::prepare`]). Baseline in the same run:
//!   copying the bind-pose vertices into a vertex array (the least work a frame can do).
//! * Frames per second drawing the clmpview dice (with its D3D9 TXD) and the collis1 world at
//!   1280 × 720 on the adapter (lavapipe in CI), each frame cleared, drawn and read back.
//!   Baseline in the same run: a clear and read-back of an empty 1280 × 720 frame.
//!
//! `RWKIT_CORPUS=/work/shared/corpus CARGO_TARGET_DIR=/work/target-render cargo bench -p rw-render --bench frame`

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::Criterion;
use glam::Vec3;
use rw_core::types::Rgba;
use rw_render::light::viewer_lights;
use rw_render::load::{load_scene, read_hanim_animation, LoadOptions};
use rw_render::pipeline::Vertex;
use rw_render::skin::AnimatedClump;
use rw_render::{prepare, RenderCamera, Renderer, Scene, TextureSource, CLEAR_IMAGE, CLEAR_Z};

fn best(runs: usize, mut f: impl FnMut()) -> f64 {
    let mut best = Duration::MAX;
    for _ in 0..runs {
        let t = Instant::now();
        f();
        best = best.min(t.elapsed());
    }
    best.as_secs_f64()
}

fn framed(mut s: Scene, w: u32, h: u32) -> Scene {
    let sphere = s.bounding_sphere();
    s.camera = RenderCamera::framing(&sphere, Vec3::new(0.5, 0.4, 1.0), Vec3::Y, w, h).unwrap();
    s.lights = viewer_lights(&s.camera);
    s
}

fn main() {
    let Some(root) = rw_corpus::root() else {
        return;
    };
    let mut c = Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3))
        .sample_size(10)
        .configure_from_args();

    // ---- CPU frame preparation, hanim1 ----
    let e = rw_render::load::engine().unwrap();
    let bytes = rw_corpus::read(&root, "rwsdk37/examples/hanim1/models/clump.dff");
    let read = rw_core::RwFile::read(&bytes, &e).unwrap();
    let clump = read.file.clump().unwrap().clone();
    let anim = read_hanim_animation(&rw_corpus::read(
        &root,
        "rwsdk37/examples/hanim1/models/anim0.anm",
    ))
    .unwrap();
    let mut ac = AnimatedClump::new(clump.clone()).unwrap();
    ac.set_animation(anim).unwrap();
    let dir = root.join("rwsdk37/examples/hanim1/models");
    let mut textures = TextureSource::with_path(&format!(
        "{};{}",
        dir.display(),
        dir.join("textures").display()
    ));
    let mut probe = Scene::new(RenderCamera::default());
    ac.update().unwrap();
    ac.add_to_scene(&mut probe, &mut textures, true);
    let probe = framed(probe, 1280, 720);
    let camera = probe.camera;
    let lights = probe.lights.clone();
    let vertices: usize = probe
        .atomics
        .iter()
        .map(|a| a.geometry.positions.len())
        .sum();
    // The first full build (meshes, materials, textures) is kept; each frame refreshes the
    // skinned vertices and LTMs and prepares the draw data.
    let mut scene = Scene::new(camera);
    scene.lights = lights.clone();
    ac.add_to_scene(&mut scene, &mut textures, true);
    let frame_cpu = |ac: &mut AnimatedClump, scene: &mut Scene| {
        ac.add_time(1.0 / 60.0).unwrap();
        ac.update().unwrap();
        ac.refresh_scene(scene, 0).unwrap();
        black_box(prepare(scene).unwrap());
    };
    let rebuild_cpu = |ac: &mut AnimatedClump, textures: &mut TextureSource| {
        ac.add_time(1.0 / 60.0).unwrap();
        ac.update().unwrap();
        let mut s = Scene::new(camera);
        s.lights = lights.clone();
        ac.add_to_scene(&mut s, textures, true);
        black_box(prepare(&s).unwrap());
    };
    let bind: Vec<Vec<Vec3>> = clump
        .geometries()
        .iter()
        .map(|g| g.morph_targets[0].vertices.clone())
        .collect();
    let mut out: Vec<Vertex> = Vec::with_capacity(vertices);
    let baseline_cpu = |out: &mut Vec<Vertex>| {
        out.clear();
        for v in bind.iter().flatten() {
            out.push(Vertex {
                pos: v.to_array(),
                normal: [0.0; 3],
                color: [255; 4],
                uv: [0.0; 2],
                uv2: [0.0; 2],
            });
        }
        black_box(&out);
    };
    {
        let mut g = c.benchmark_group("hanim1 CPU frame preparation");
        g.bench_function("advance + pose + skin + refresh + prepare", |b| {
            b.iter(|| frame_cpu(&mut ac, &mut scene))
        });
        g.bench_function("advance + pose + skin + rebuild scene + prepare", |b| {
            b.iter(|| rebuild_cpu(&mut ac, &mut textures))
        });
        g.bench_function("baseline: copy bind-pose vertices", |b| {
            b.iter(|| baseline_cpu(&mut out))
        });
        g.finish();
    }
    let prep = best(200, || frame_cpu(&mut ac, &mut scene));
    let rebuild = best(200, || rebuild_cpu(&mut ac, &mut textures));
    println!(
        "hanim1 CPU frame with a full scene rebuild: {:.1} µs",
        rebuild * 1e6
    );
    let base = best(200, || baseline_cpu(&mut out));

    // ---- GPU frames at 1280 × 720 ----
    let mut r = match Renderer::headless() {
        Ok(r) => r,
        Err(e) => {
            eprintln!("*** no GPU adapter: {e}; GPU benchmarks skipped ***");
            println!("frame summary: hanim1 CPU prep {:.1} µs/frame ({vertices} vertices), baseline {:.1} µs, ratio {:.1}x", prep * 1e6, base * 1e6, prep / base);
            return;
        }
    };
    let (w, h) = (1280, 720);
    let load = |rel: &str, txd: Option<&str>| {
        let p = root.join(rel);
        let d = p.parent().unwrap();
        let opts = LoadOptions {
            txd: txd.map(|t| rw_corpus::read(&root, t)),
            image_path: format!("{};{}", d.display(), d.join("textures").display()),
            ..Default::default()
        };
        framed(
            load_scene(&rw_corpus::read(&root, rel), &opts).unwrap(),
            w,
            h,
        )
    };
    let dice = load(
        "rwsdk37/viewers/clmpview/models/dice.dff",
        Some("rwsdk37/viewers/clmpview/models/dice_d3d9.txd"),
    );
    let world = load("rwsdk37/examples/collis1/models/world.bsp", None);
    // matfx1's torus with BUMPENVMAP set up as the corpus test does, and plain.
    let torus = |fx: bool| {
        let rel = "rwsdk37/examples/matfx1/models/torus.dff";
        let e = rw_render::load::engine().unwrap();
        let mut f = rw_core::RwFile::read(&rw_corpus::read(&root, rel), &e)
            .unwrap()
            .file;
        if fx {
            use rw_fx::matfx;
            let tex = |n: &str| {
                let mut t = rw_core::texture::Texture::new(n, rw_core::stream::LibraryId::DEFAULT);
                t.filter_addressing = 0x1102;
                t
            };
            let c = f.clump_mut().unwrap();
            for g in c.geometries_mut() {
                for m in g.materials.materials.iter_mut() {
                    matfx::material_set_effects(m, matfx::Effects::BumpEnvMap);
                    matfx::material_setup_bump_map(m, Some(tex("ripples")), None, 0.77).unwrap();
                    matfx::material_setup_env_map(m, tex("gloss"), None, false, 0.5).unwrap();
                }
            }
            for a in &mut c.atomics {
                matfx::atomic_enable_effects(a);
            }
        }
        let d = root.join(rel);
        let d = d.parent().unwrap();
        let opts = LoadOptions {
            image_path: format!("{};{}", d.display(), d.join("textures").display()),
            ..Default::default()
        };
        framed(load_scene(&f.to_bytes(&e).unwrap(), &opts).unwrap(), w, h)
    };
    let torus_fx = torus(true);
    let torus_plain = torus(false);
    let target = r.create_target(w, h).unwrap();
    let frame_gpu = |r: &mut Renderer, s: Option<&Scene>| {
        r.clear(
            &target,
            Rgba::new(0, 0, 0, 255),
            CLEAR_IMAGE | CLEAR_Z,
            None,
        )
        .unwrap();
        if let Some(s) = s {
            r.draw(s, &target).unwrap();
        }
        black_box(r.read_color(&target).unwrap());
    };
    {
        let mut g = c.benchmark_group("1280x720 frames");
        g.bench_function("clmpview dice", |b| {
            b.iter(|| frame_gpu(&mut r, Some(&dice)))
        });
        g.bench_function("collis1 world", |b| {
            b.iter(|| frame_gpu(&mut r, Some(&world)))
        });
        g.bench_function("matfx1 torus BUMPENVMAP", |b| {
            b.iter(|| frame_gpu(&mut r, Some(&torus_fx)))
        });
        g.bench_function("matfx1 torus plain", |b| {
            b.iter(|| frame_gpu(&mut r, Some(&torus_plain)))
        });
        g.bench_function("baseline: clear + read back", |b| {
            b.iter(|| frame_gpu(&mut r, None))
        });
        g.finish();
    }
    {
        let mut g = c.benchmark_group("matfx1 torus CPU prepare");
        g.bench_function("BUMPENVMAP", |b| {
            b.iter(|| black_box(prepare(&torus_fx).unwrap()))
        });
        g.bench_function("plain", |b| {
            b.iter(|| black_box(prepare(&torus_plain).unwrap()))
        });
        g.finish();
    }
    c.final_summary();
    let t_dice = best(20, || frame_gpu(&mut r, Some(&dice)));
    let t_world = best(20, || frame_gpu(&mut r, Some(&world)));
    let t_clear = best(20, || frame_gpu(&mut r, None));
    println!(
        "frame summary on {}: hanim1 CPU prep {:.1} µs/frame ({vertices} vertices; baseline copy {:.1} µs, ratio {:.1}x); \
         1280x720 dice {:.1} fps, collis1 {:.1} fps, clear+readback baseline {:.1} fps (ratios {:.2}x, {:.2}x)",
        r.adapter_name(),
        prep * 1e6,
        base * 1e6,
        prep / base,
        1.0 / t_dice,
        1.0 / t_world,
        1.0 / t_clear,
        t_dice / t_clear,
        t_world / t_clear
    );
}
