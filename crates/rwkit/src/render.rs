//! `rwkit render FILE(.dff|.bsp) -o OUT.png` and `rwkit render --sample -o OUT.png`: draws a
//! clump (posed and skinned by an optional animation) or a world headless with rw-render
//! (`RwCameraClear`, `RpWorldRender`/`RpClumpRender`, `RwRasterLock` of the camera raster) and
//! writes the image as PNG through a temporary file renamed into place.

use std::path::{Path, PathBuf};

use clap::Args;
use glam::Vec3;
use rw_core::types::Rgba;
use rw_render::light::SceneLight;
use rw_render::load::{load_animated, AnimatedScene, LoadOptions};
use rw_render::{RenderCamera, Renderer};

/// What to draw, shared by `rwkit render` and `rwkit view`.
#[derive(Args, Debug)]
pub struct SceneArgs {
    /// The clump (.dff) or world (.bsp) to draw (omit with --sample).
    #[arg(required_unless_present = "sample")]
    pub file: Option<PathBuf>,
    /// Draw the built-in sample (a skinned, animated, environment-mapped cube) instead of a file.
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
    /// A DMorph animation (.dma) to play on the clump's delta-morph atomics.
    #[arg(long)]
    pub dma: Option<PathBuf>,
    /// A UV-animation dictionary (.uva): materials with RpUVAnim data play their animations
    /// to --time (their matrices drive the RpMatFX UV transform).
    #[arg(long)]
    pub uva: Option<PathBuf>,
    /// Give geometries with several morph targets and no interpolators the SDK morph
    /// example's interpolators (0→1→0→2→0…), so they morph.
    #[arg(long)]
    pub morph_example: bool,
    /// The time in seconds every animation is played to: the HAnim animation (wrapping into
    /// its duration), UV animations, morph interpolators and the DMorph animation (≥ 0 for
    /// morphs).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub time: f32,
    /// A light, repeatable: `ambient:R,G,B`, `directional:DX,DY,DZ:R,G,B` (the direction the
    /// light travels), `point:X,Y,Z:RADIUS:R,G,B`, `spot:X,Y,Z:DX,DY,DZ:RADIUS:ANGLE:R,G,B`,
    /// `softspot:…` (angle: cone half-angle in degrees). Default: ambient 0.3 and a white
    /// directional light 0.8 travelling along the view direction, from above and left.
    #[arg(long, allow_hyphen_values = true)]
    pub light: Vec<String>,
}

/// Arguments of `rwkit render`.
#[derive(Args, Debug)]
pub struct RenderArgs {
    /// What to draw.
    #[command(flatten)]
    pub scene: SceneArgs,
    /// `auto` (frame the bounding sphere) or `EX,EY,EZ:TX,TY,TZ` (eye and target).
    #[arg(long, default_value = "auto")]
    pub camera: String,
    /// Image size `WxH`.
    #[arg(long, default_value = "512x512")]
    pub size: String,
    /// Output PNG.
    #[arg(short, long)]
    pub output: PathBuf,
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
        ["point", p, r, c] => Ok(SceneLight::point(
            vec3(p, what)?,
            number(r, what)?,
            vec3(c, what)?,
        )),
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

/// The load options of a file's scene (textures, animations, time).
fn load_options(a: &SceneArgs, file: &Path) -> Result<LoadOptions, String> {
    let dir = file.parent().unwrap_or(Path::new("."));
    Ok(LoadOptions {
        txd: a.txd.as_deref().map(read).transpose()?,
        image_path: match &a.textures {
            Some(t) => t.display().to_string(),
            None => format!("{};{}", dir.display(), dir.join("textures").display()),
        },
        anim: a.anim.as_deref().map(read).transpose()?,
        dma: a.dma.as_deref().map(read).transpose()?,
        uva: a.uva.as_deref().map(read).transpose()?,
        morph_example: a.morph_example,
        time: a.time,
    })
}

fn read(p: &Path) -> Result<Vec<u8>, String> {
    std::fs::read(p).map_err(|e| format!("{}: {e}", p.display()))
}

/// Loads a file's scene keeping its animations (everything but the camera and lights).
pub fn file_scene(a: &SceneArgs, file: &Path) -> Result<AnimatedScene, String> {
    load_animated(&read(file)?, &load_options(a, file)?)
        .map_err(|e| format!("{}: {e}", file.display()))
}

/// Checks `--time` and parses the `--light`s.
pub fn check_scene_args(a: &SceneArgs) -> Result<Vec<SceneLight>, String> {
    if !a.time.is_finite() {
        return Err(format!("--time {}: not a finite number", a.time));
    }
    a.light.iter().map(|l| parse_light(l)).collect()
}

/// Runs `rwkit render`.
pub fn run(a: &RenderArgs) -> Result<(), String> {
    let size = parse_size(&a.size)?;
    let sa = &a.scene;
    let lights = check_scene_args(sa)?;
    let mut scene = match (&sa.file, sa.sample) {
        (_, true) => {
            rw_render::sample::sample_scene(sa.time, size.0, size.1).map_err(|e| e.to_string())?
        }
        (Some(f), false) => file_scene(sa, f)?.scene,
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
        cam.look_at(eye, target, Vec3::Y)
            .map_err(|e| e.to_string())?;
        let d = (sphere.center - eye).length();
        cam.far = (d + sphere.radius * 2.0).max(1.0);
        cam.near = (cam.far * 0.0005).max((d - sphere.radius * 2.0).max(cam.far * 0.0005));
        scene.camera = cam;
    } else if !sa.sample {
        let sphere = scene.bounding_sphere();
        scene.camera =
            RenderCamera::framing(&sphere, Vec3::new(0.5, 0.4, 1.0), Vec3::Y, size.0, size.1)
                .map_err(|e| e.to_string())?;
    }
    if !lights.is_empty() {
        scene.lights = lights;
    } else if !sa.sample {
        scene.lights = rw_render::light::viewer_lights(&scene.camera);
    }
    let mut r = Renderer::headless().map_err(|e| e.to_string())?;
    let (img, frame) = r
        .render(&scene, size.0, size.1, Rgba::new(48, 48, 56, 255))
        .map_err(|e| e.to_string())?;
    for w in &frame.warnings {
        eprintln!("rwkit: warning: {w}");
    }
    write_png(&a.output, &img)?;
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

/// Writes an image as PNG through a temporary file renamed into place.
pub fn write_png(path: &Path, img: &rw_core::native::RgbaImage) -> Result<(), String> {
    use image::ImageEncoder;
    let mut png = Vec::new();
    image::codecs::png::PngEncoder::new(&mut png)
        .write_image(
            &img.pixels,
            img.width,
            img.height,
            image::ExtendedColorType::Rgba8,
        )
        .map_err(|e| format!("encoding PNG: {e}"))?;
    rw_core::file::write_file_atomically(path, &png).map_err(|e| format!("{}: {e}", path.display()))
}
