//! `rwkit render FILE(.dff|.bsp) -o OUT.png` and `rwkit render --sample -o OUT.png`: draws a
//! clump (posed and skinned by an optional animation) or a world headless with rw-render
//! (`RwCameraClear`, `RpWorldRender`/`RpClumpRender`, `RwRasterLock` of the camera raster) and
//! writes the image as PNG through a temporary file renamed into place.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use clap::Args;
use glam::Vec3;
use rw_anim::anim::PlayableAnimation;
use rw_anim::stdkey::HAnimInterpFrame;
use rw_anim::{hanim, skin};
use rw_core::texture_read::TextureDictionary;
use rw_core::types::Rgba;
use rw_core::{Engine, Object, RwFile};
use rw_render::light::SceneLight;
use rw_render::skin::AnimatedClump;
use rw_render::{RenderCamera, Renderer, Scene, TextureSource};

/// Arguments of `rwkit render`.
#[derive(Args, Debug)]
pub struct RenderArgs {
    /// The clump (.dff) or world (.bsp) to draw (omit with --sample).
    #[arg(required_unless_present = "sample")]
    pub file: Option<PathBuf>,
    /// Draw the built-in sample (a skinned, animated, textured cube) instead of a file.
    #[arg(long, conflicts_with = "file")]
    pub sample: bool,
    /// A texture dictionary (.txd) to take textures from.
    #[arg(long)]
    pub txd: Option<PathBuf>,
    /// A folder of texture images (default: the file's folder and its `textures/` folder).
    #[arg(long)]
    pub textures: Option<PathBuf>,
    /// An HAnim animation (.anm) to pose the clump with.
    #[arg(long)]
    pub anim: Option<PathBuf>,
    /// The animation time in seconds (wraps into its duration).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub time: f32,
    /// `auto` (frame the bounding sphere) or `EX,EY,EZ:TX,TY,TZ` (eye and target).
    #[arg(long, default_value = "auto")]
    pub camera: String,
    /// A light, repeatable: `ambient:R,G,B`, `directional:DX,DY,DZ:R,G,B` (the direction the
    /// light travels), `point:X,Y,Z:RADIUS:R,G,B`, `spot:X,Y,Z:DX,DY,DZ:RADIUS:ANGLE:R,G,B`,
    /// `softspot:…` (angle: cone half-angle in degrees). Default: ambient 0.3 and a white
    /// directional light 0.8 travelling along the view direction, from above and left.
    #[arg(long, allow_hyphen_values = true)]
    pub light: Vec<String>,
    /// Image size `WxH`.
    #[arg(long, default_value = "512x512")]
    pub size: String,
    /// Output PNG.
    #[arg(short, long)]
    pub output: PathBuf,
}

fn engine() -> Result<Engine, String> {
    let mut e = Engine::init();
    hanim::attach(&mut e).map_err(|e| e.to_string())?;
    skin::attach(&mut e).map_err(|e| e.to_string())?;
    e.open().map_err(|e| e.to_string())?;
    e.start().map_err(|e| e.to_string())?;
    Ok(e)
}

/// `WxH` → (W, H), each 1..=16384.
pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("--size {s}: expected WxH"))?;
    let p = |v: &str| {
        v.trim()
            .parse::<u32>()
            .ok()
            .filter(|n| (1..=16384).contains(n))
            .ok_or_else(|| format!("--size {s}: sides must be whole numbers 1..=16384"))
    };
    Ok((p(w)?, p(h)?))
}

fn vec3(s: &str, what: &str) -> Result<Vec3, String> {
    let v: Vec<f32> = s
        .split(',')
        .map(|x| x.trim().parse::<f32>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("{what} '{s}': expected three numbers X,Y,Z"))?;
    match v[..] {
        [x, y, z] if v.iter().all(|n| n.is_finite()) => Ok(Vec3::new(x, y, z)),
        _ => Err(format!("{what} '{s}': expected three finite numbers X,Y,Z")),
    }
}

fn number(s: &str, what: &str) -> Result<f32, String> {
    s.trim()
        .parse::<f32>()
        .ok()
        .filter(|n| n.is_finite())
        .ok_or_else(|| format!("{what} '{s}': expected a number"))
}

/// One `--light` value.
pub fn parse_light(s: &str) -> Result<SceneLight, String> {
    let parts: Vec<&str> = s.split(':').collect();
    let what = "--light";
    let bad = || format!("{what} '{s}': see `rwkit render --help` for the forms");
    match parts[..] {
        ["ambient", c] => Ok(SceneLight::ambient(vec3(c, what)?)),
        ["directional", d, c] => {
            let d = vec3(d, what)?;
            if d.length_squared() == 0.0 {
                return Err(format!("{what} '{s}': the direction must not be zero"));
            }
            Ok(SceneLight::directional(d, vec3(c, what)?))
        }
        ["point", p, r, c] => Ok(SceneLight::point(vec3(p, what)?, number(r, what)?, vec3(c, what)?)),
        [kind @ ("spot" | "softspot"), p, d, r, a, c] => Ok(SceneLight::spot(
            vec3(p, what)?,
            vec3(d, what)?,
            number(r, what)?,
            number(a, what)?.to_radians(),
            kind == "softspot",
            vec3(c, what)?,
        )),
        _ => Err(bad()),
    }
}

/// The default lights: ambient 0.3 and a white directional 0.8 travelling along the camera's
/// view direction tilted down and to the right (light from above-left of the viewer).
pub fn default_lights(cam: &RenderCamera) -> Vec<SceneLight> {
    let m = cam.orthonormal_ltm().0;
    // +right is the image's left: subtracting it moves the travel direction image-rightwards.
    let d = m.at - 0.6 * m.up - 0.4 * m.right;
    vec![
        SceneLight::ambient(Vec3::splat(0.3)),
        SceneLight::directional(d, Vec3::splat(0.8)),
    ]
}

fn read_playable(path: &Path) -> Result<Arc<dyn PlayableAnimation<HAnimInterpFrame>>, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let a = crate::anim::registry()?
        .read_anm(&bytes)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    a.into_playable()
        .ok_or_else(|| format!("{}: not an HAnim animation", path.display()))
}

/// Builds the scene the arguments describe (everything but the camera and lights).
fn file_scene(a: &RenderArgs, file: &Path) -> Result<Scene, String> {
    let e = engine()?;
    let bytes = std::fs::read(file).map_err(|e| format!("{}: {e}", file.display()))?;
    let read = RwFile::read(&bytes, &e).map_err(|e| format!("{}: {e}", file.display()))?;
    let dir = file.parent().unwrap_or(Path::new("."));
    let path = match &a.textures {
        Some(t) => t.display().to_string(),
        None => format!("{};{}", dir.display(), dir.join("textures").display()),
    };
    let mut textures = TextureSource::with_path(&path);
    if let Some(txd) = &a.txd {
        let b = std::fs::read(txd).map_err(|e| format!("{}: {e}", txd.display()))?;
        let r = RwFile::read(&b, &e).map_err(|e| format!("{}: {e}", txd.display()))?;
        let d = r
            .file
            .objects
            .iter()
            .find_map(|o| match o {
                Object::TexDictionary(d) => Some(d),
                _ => None,
            })
            .ok_or_else(|| format!("{}: no texture dictionary", txd.display()))?;
        let (dict, skipped) = TextureDictionary::from_stream(d);
        for s in skipped {
            eprintln!("rwkit: warning: texture '{s}' in {} cannot be decoded; skipped", txd.display());
        }
        textures.reader.current = Some(dict);
    }
    let mut scene = Scene::new(RenderCamera::default());
    let mut found = false;
    for o in read.file.objects {
        match o {
            Object::Clump(c) => {
                let mut ac = AnimatedClump::new(*c).map_err(|e| e.to_string())?;
                if let Some(anm) = &a.anim {
                    ac.set_animation(read_playable(anm)?)
                        .map_err(|e| format!("{}: {e}", anm.display()))?;
                    ac.set_time(a.time).map_err(|e| e.to_string())?;
                }
                ac.update().map_err(|e| e.to_string())?;
                ac.add_to_scene(&mut scene, &mut textures, true);
                found = true;
            }
            Object::World(w) => {
                scene.set_world(&w, &mut textures);
                found = true;
            }
            _ => {}
        }
    }
    if !found {
        return Err(format!("{}: neither a clump nor a world", file.display()));
    }
    Ok(scene)
}

/// Runs `rwkit render`.
pub fn run(a: &RenderArgs) -> Result<(), String> {
    let size = parse_size(&a.size)?;
    if !a.time.is_finite() {
        return Err(format!("--time {}: not a finite number", a.time));
    }
    let lights: Vec<SceneLight> = a.light.iter().map(|l| parse_light(l)).collect::<Result<_, _>>()?;
    let mut scene = match (&a.file, a.sample) {
        (_, true) => rw_render::sample::sample_scene(a.time, size.0, size.1).map_err(|e| e.to_string())?,
        (Some(f), false) => file_scene(a, f)?,
        (None, false) => return Err("give a FILE or --sample".into()),
    };
    if a.camera != "auto" {
        let (eye, target) = a
            .camera
            .split_once(':')
            .ok_or_else(|| format!("--camera {}: expected auto or EX,EY,EZ:TX,TY,TZ", a.camera))?;
        let (eye, target) = (vec3(eye, "--camera eye")?, vec3(target, "--camera target")?);
        let sphere = scene.bounding_sphere();
        let mut cam = RenderCamera::default();
        cam.set_horizontal_fov(60.0, size.0, size.1);
        cam.look_at(eye, target, Vec3::Y).map_err(|e| e.to_string())?;
        let d = (sphere.center - eye).length();
        cam.far = (d + sphere.radius * 2.0).max(1.0);
        cam.near = (cam.far * 0.0005).max((d - sphere.radius * 2.0).max(cam.far * 0.0005));
        scene.camera = cam;
    } else if !a.sample {
        let sphere = scene.bounding_sphere();
        scene.camera = RenderCamera::framing(&sphere, Vec3::new(0.5, 0.4, 1.0), Vec3::Y, size.0, size.1)
            .map_err(|e| e.to_string())?;
    }
    if !lights.is_empty() {
        scene.lights = lights;
    } else if !a.sample {
        scene.lights = default_lights(&scene.camera);
    }
    let mut r = Renderer::headless().map_err(|e| e.to_string())?;
    let (img, frame) = r
        .render(&scene, size.0, size.1, Rgba::new(48, 48, 56, 255))
        .map_err(|e| e.to_string())?;
    for w in &frame.warnings {
        eprintln!("rwkit: warning: {w}");
    }
    let mut png = Vec::new();
    {
        use image::ImageEncoder;
        image::codecs::png::PngEncoder::new(&mut png)
            .write_image(&img.pixels, img.width, img.height, image::ExtendedColorType::Rgba8)
            .map_err(|e| format!("encoding PNG: {e}"))?;
    }
    rw_core::file::write_file_atomically(&a.output, &png)
        .map_err(|e| format!("{}: {e}", a.output.display()))?;
    println!(
        "{}: {}x{} on {} ({} draws)",
        a.output.display(),
        img.width,
        img.height,
        r.adapter_name(),
        frame.draws.len()
    );
    Ok(())
}
