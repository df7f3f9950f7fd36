//! `rwkit`: inspect, check and convert RenderWare binary streams (.dff, .bsp, .txd, .anm,
//! .uva, .dma).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod anim;
mod check;
mod collide;
mod convert;
mod dmorph;
mod export;
mod info;
mod morph;
mod pick;
mod plugins;
mod pose;
mod render;
mod uvanim;
mod view;
mod world;

/// Inspect, check and convert RenderWare Graphics binary streams.
#[derive(Parser)]
#[command(name = "rwkit", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Show a file's chunk tree and a summary of what it holds.
    Info {
        /// The file to inspect (omit with --sample).
        #[arg(required_unless_present = "sample")]
        file: Option<PathBuf>,
        /// Inspect the built-in sample clump (a textured cube) instead of a file.
        #[arg(long, conflicts_with = "file")]
        sample: bool,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Parse a file fully and validate it: exit 0 when valid, 1 (with one line naming the
    /// chunk path and byte offset) when not.
    Check {
        /// The file to check.
        file: PathBuf,
    },
    /// Inspect and transform `.anm` animations (RtAnim).
    Anim {
        #[command(subcommand)]
        command: anim::AnimCommand,
    },
    /// Export a file in another format (`export gltf`: a clump as binary glTF).
    Export {
        #[command(subcommand)]
        command: export::ExportCommand,
    },
    /// Pose a clump's HAnim hierarchy with an animation at a time: each node's ID, index and
    /// world matrix, in hierarchy order.
    Pose {
        /// The clump (`.dff`) with the hierarchy.
        clump: PathBuf,
        /// The animation (`.anm`), one track per node.
        anim: PathBuf,
        /// The time in seconds (wraps into the animation's duration).
        #[arg(long, allow_negative_numbers = true)]
        time: f32,
        /// Print JSON: {"nodes":[{"id","index","matrix":[16 numbers, rows right/up/at/pos]}]}.
        #[arg(long)]
        json: bool,
    },
    /// UV animation matrices at a time (RpUVAnim): for a `.uva`, each animation; for a
    /// `.dff` or `.bsp`, each animated material's slots and the composed matrices handed to
    /// MatFX. Matrices print as `[[Rx, Ux, Px], [Ry, Uy, Py]]`.
    Uvanim {
        /// The `.uva` dictionary, or the `.dff` / `.bsp` with UV-animated materials.
        file: PathBuf,
        /// The dictionary the materials link to (read and set current first).
        #[arg(long)]
        uva: Option<PathBuf>,
        /// The time in seconds (wraps into each animation's duration).
        #[arg(long, allow_negative_numbers = true)]
        time: f32,
        /// Print JSON: {"time", "materials":[{…, "slots":[{"slot","name","linked","channels"}],
        /// "channels":[m0|null, m1|null]}]}.
        #[arg(long)]
        json: bool,
    },
    /// Play a DMorph animation on a clump's delta-morph atomics to a time: each target's
    /// contribution value.
    Dmorph {
        /// The clump (`.dff`) with DMorph geometry.
        clump: PathBuf,
        /// The DMorph animation (`.dma`).
        anim: PathBuf,
        /// The time in seconds from the start (finite, ≥ 0).
        #[arg(long, allow_negative_numbers = true)]
        time: f32,
        /// Print JSON: {"time","atomics":[{"atomic","geometry","looped","targets":[{"index","name","value"}]}]}.
        #[arg(long)]
        json: bool,
    },
    /// Play a clump's morph interpolators (RpMorph) for a time from the start: per atomic
    /// the current interpolator, its targets, value and scale, the morphed bounding sphere
    /// and vertex 0.
    Morph {
        /// The clump (`.dff`).
        clump: PathBuf,
        /// The time in seconds (≥ 0) played from interpolator 0.
        #[arg(long, allow_negative_numbers = true)]
        time: f32,
        /// Give geometries of several morph targets and no interpolators the morph
        /// example's (0→1→0→2→0→3→0, durations i/2 and (i+1)/2 s).
        #[arg(long)]
        example_interpolators: bool,
        /// Print JSON: {"time","atomics":[{"atomic","interpolator","start","end","value",
        /// "scale","fraction","bounding_sphere":{"center","radius"},"vertex_0",…}]}.
        #[arg(long)]
        json: bool,
    },
    /// Collision query (RpCollision): every triangle a line, sphere or box hits, with its
    /// sector (world) or atomic (clump), triangle index, distance, normal and vertices.
    Collide {
        /// The world (`.bsp`) or clump (`.dff`).
        file: PathBuf,
        /// A line `X,Y,Z:X,Y,Z`.
        #[arg(long, allow_hyphen_values = true)]
        line: Option<String>,
        /// A sphere `X,Y,Z,R`.
        #[arg(long, allow_hyphen_values = true)]
        sphere: Option<String>,
        /// A box `X,Y,Z:X,Y,Z` (two opposite corners).
        #[arg(long = "box", allow_hyphen_values = true)]
        bbox: Option<String>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Picking (RtPick): the ray through a pixel and the atomic it picks, by bounding
    /// sphere and by triangles (or, for a world, the nearest triangle).
    Pick {
        /// The clump (`.dff`) or world (`.bsp`).
        file: PathBuf,
        /// The camera `EYE:TARGET`, each `X,Y,Z`.
        #[arg(long, allow_hyphen_values = true)]
        camera: String,
        /// Horizontal field of view in degrees.
        #[arg(long, default_value_t = 60.0)]
        fov: f32,
        /// Raster size `WxH`.
        #[arg(long)]
        size: String,
        /// The pixel `X,Y` ((0,0) = top-left).
        #[arg(long, allow_hyphen_values = true)]
        pixel: String,
        /// Near clip plane.
        #[arg(long, default_value_t = 0.1)]
        near: f32,
        /// Far clip plane.
        #[arg(long, default_value_t = 10000.0)]
        far: f32,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Build BSP worlds (RtWorldImport) and measure them: `world build`, `world stats`.
    World {
        #[command(subcommand)]
        command: world::WorldCommand,
    },
    /// Draw a clump or world headless (wgpu, Vulkan) into a PNG: `render FILE -o OUT.png`,
    /// `render --sample -o OUT.png`.
    Render(render::RenderArgs),
    /// Open a clump, world or the built-in sample in a window with an orbit camera (drag to
    /// orbit, wheel to zoom, Space to pause, Escape to quit) and play its animations.
    View(view::ViewArgs),
    /// Read a file and write it back (through a temporary file renamed into place).
    Convert {
        /// Input file.
        input: PathBuf,
        /// Output file.
        output: PathBuf,
        /// Drop the bytes after the last chunk (IMG zero padding).
        #[arg(long)]
        strip_padding: bool,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Info { file, sample, json } => info::run(file.as_deref(), sample, json),
        Command::Check { file } => return check::run(&file),
        Command::Anim { command } => anim::run(command),
        Command::Export { command } => export::run(command),
        Command::Pose {
            clump,
            anim,
            time,
            json,
        } => pose::run(&clump, &anim, time, json),
        Command::Uvanim {
            file,
            uva,
            time,
            json,
        } => uvanim::run(&file, uva.as_deref(), time, json),
        Command::Dmorph {
            clump,
            anim,
            time,
            json,
        } => dmorph::run(&clump, &anim, time, json),
        Command::Morph {
            clump,
            time,
            example_interpolators,
            json,
        } => morph::run(&clump, time, example_interpolators, json),
        Command::Collide {
            file,
            line,
            sphere,
            bbox,
            json,
        } => collide::run(
            &file,
            line.as_deref(),
            sphere.as_deref(),
            bbox.as_deref(),
            json,
        ),
        Command::Pick {
            file,
            camera,
            fov,
            size,
            pixel,
            near,
            far,
            json,
        } => pick::run(
            &file,
            &pick::CameraArgs {
                camera: &camera,
                fov,
                size: &size,
                pixel: &pixel,
                near,
                far,
            },
            json,
        ),
        Command::World { command } => world::run(command),
        Command::Render(args) => render::run(&args),
        Command::View(args) => view::run(args),
        Command::Convert {
            input,
            output,
            strip_padding,
        } => convert::run(&input, &output, strip_padding),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("rwkit: {e}");
            ExitCode::FAILURE
        }
    }
}
