//! `rwkit render FILE(.dff|.bsp) -o OUT.png` and `rwkit render --sample -o OUT.png`: draws a
//! clump (posed and skinned by an optional animation) or a world headless with rw-render
//! (`RwCameraClear`, `RpWorldRender`/`RpClumpRender`, `RwRasterLock` of the camera raster) and
//! writes the image as PNG through a temporary file renamed into place.

use std::path::{Path, PathBuf};

use clap::Args;
use glam::Vec3;
use rw_core::types::Rgba;
use rw_render::light::SceneLight;
use rw_render::load::{load_scene, LoadOptions};
use rw_render::{RenderCamera, Renderer, Scene};

/// Arguments of `rwkit render`.
#[derive(Args, Debug)]
pub struct RenderArgs {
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
    /// A UV-animation dictionary (.uva): materials with RpUVAnim data play their animations
    /// to --time (their matrices drive the RpMatFX UV transform).
    #[arg(long)]
    pub uva: Option<PathBuf>,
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

/// Builds the scene of a file (everything but the camera and lights).
fn file_scene(a: &RenderArgs, file: &Path) -> Result<Scene, String> {
    let read = |p: &Path| std::fs::read(p).map_err(|e| format!("{}: {e}", p.display()));
    let dir = file.parent().unwrap_or(Path::new("."));
    let opts = LoadOptions {
        txd: a.txd.as_deref().map(read).transpose()?,
        image_path: match &a.textures {
            Some(t) => t.display().to_string(),
            None => format!("{};{}", dir.display(), dir.join("textures").display()),
        },
        anim: match &a.anim {
            Some(p) => Some((read(p)?, a.time)),
            None => None,
        },
        uva: match &a.uva {
            Some(p) => Some((read(p)?, a.time)),
            None => None,
        },
    };
    load_scene(&read(file)?, &opts).map_err(|e| format!("{}: {e}", file.display()))
}

/// Runs `rwkit render`.
pub fn run(a: &RenderArgs) -> Result<(), String> {
    let size = parse_size(&a.size)?;
    if !a.time.is_finite() {
        return Err(format!("--time {}: not a finite number", a.time));
    }
    let lights: Vec<SceneLight> = a
        .light
        .iter()
        .map(|l| parse_light(l))
        .collect::<Result<_, _>>()?;
    let mut scene = match (&a.file, a.sample) {
        (_, true) => {
            rw_render::sample::sample_scene(a.time, size.0, size.1).map_err(|e| e.to_string())?
        }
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
        cam.look_at(eye, target, Vec3::Y)
            .map_err(|e| e.to_string())?;
        let d = (sphere.center - eye).length();
        cam.far = (d + sphere.radius * 2.0).max(1.0);
        cam.near = (cam.far * 0.0005).max((d - sphere.radius * 2.0).max(cam.far * 0.0005));
        scene.camera = cam;
    } else if !a.sample {
        let sphere = scene.bounding_sphere();
        scene.camera =
            RenderCamera::framing(&sphere, Vec3::new(0.5, 0.4, 1.0), Vec3::Y, size.0, size.1)
                .map_err(|e| e.to_string())?;
    }
    if !lights.is_empty() {
        scene.lights = lights;
    } else if !a.sample {
        scene.lights = rw_render::light::viewer_lights(&scene.camera);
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
            .write_image(
                &img.pixels,
                img.width,
                img.height,
                image::ExtendedColorType::Rgba8,
            )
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
