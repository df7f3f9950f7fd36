//! `rwkit`: inspect, check and convert RenderWare binary streams (.dff, .bsp, .txd, .anm,
//! .uva, .dma).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod anim;
mod check;
mod convert;
mod export;
mod info;
mod pose;
mod render;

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
    /// Draw a clump or world headless (wgpu, Vulkan) into a PNG: `render FILE -o OUT.png`,
    /// `render --sample -o OUT.png`.
    Render(render::RenderArgs),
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
        Command::Render(args) => render::run(&args),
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
