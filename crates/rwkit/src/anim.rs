//! `rwkit anim …`: inspect, compress and make deltas of `.anm` animations (RtAnim, RtCmpKey).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use clap::Subcommand;
use rw_anim::anim::{AnimRegistry, AnyAnimation};
use rw_anim::cmpkey::{self, CmpKeyScheme};
use rw_anim::stdkey::{self, StdKeyScheme};
use rw_core::file::write_file_atomically;
use serde_json::json;

#[derive(Subcommand)]
pub enum AnimCommand {
    /// Show an animation's scheme, node count, keyframe count and duration.
    Info {
        /// The `.anm` file.
        file: PathBuf,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Convert a standard (type 1) animation to compressed keyframes (type 2,
    /// `RtCompressedKeyConvertFromStdKey`).
    Compress {
        /// Input `.anm` (standard keyframes).
        input: PathBuf,
        /// Output `.anm`.
        output: PathBuf,
    },
    /// Make a delta animation relative to the pose at a time (`RtAnimAnimationMakeDelta`).
    Delta {
        /// Input `.anm`.
        input: PathBuf,
        /// Output `.anm`.
        output: PathBuf,
        /// The reference time in seconds.
        #[arg(long)]
        time: f32,
    },
}

/// An animation registry with the standard and compressed schemes (what `RpHAnimPluginAttach`
/// and `RtCompressedKeyFrameRegister` register).
pub fn registry() -> Result<AnimRegistry, String> {
    let mut r = AnimRegistry::new();
    stdkey::register(&mut r).map_err(|e| e.to_string())?;
    cmpkey::register(&mut r).map_err(|e| e.to_string())?;
    Ok(r)
}

fn read(path: &Path) -> Result<AnyAnimation, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    registry()?
        .read_anm(&bytes)
        .map_err(|e| format!("{}: {e}", path.display()))
}

fn scheme_name(type_id: i32) -> &'static str {
    match type_id {
        1 => "standard (RpHAnim)",
        2 => "compressed (RtCmpKey)",
        _ => "other",
    }
}

pub fn run(cmd: AnimCommand) -> Result<(), String> {
    match cmd {
        AnimCommand::Info { file, json } => {
            let a = read(&file)?;
            let nodes = a.num_nodes();
            if json {
                let v = json!({
                    "file": file.display().to_string(),
                    "scheme": a.type_id(),
                    "scheme_name": scheme_name(a.type_id()),
                    "nodes": nodes,
                    "keyframes": a.num_frames(),
                    "duration": a.duration(),
                    "flags": a.flags(),
                });
                println!(
                    "{}",
                    serde_json::to_string_pretty(&v).map_err(|e| e.to_string())?
                );
            } else {
                println!("{}:", file.display());
                println!("  scheme: {} ({})", a.type_id(), scheme_name(a.type_id()));
                match nodes {
                    Some(n) => println!("  nodes: {n}"),
                    None => println!("  nodes: unknown (keyframe links are broken)"),
                }
                println!("  keyframes: {}", a.num_frames());
                println!("  duration: {} s", a.duration());
            }
            Ok(())
        }
        AnimCommand::Compress { input, output } => {
            let a = read(&input)?;
            let std = a.downcast::<StdKeyScheme>().ok_or_else(|| {
                format!(
                    "{}: not a standard-keyframe (type 1) animation",
                    input.display()
                )
            })?;
            let c = cmpkey::convert_from_std_key(&std, Arc::new(CmpKeyScheme));
            write_file_atomically(&output, &c.to_bytes()).map_err(|e| e.to_string())
        }
        AnimCommand::Delta {
            input,
            output,
            time,
        } => {
            let mut a = read(&input)?;
            let n = a
                .num_nodes()
                .ok_or_else(|| format!("{}: node count unknown", input.display()))?;
            a.make_delta(n, time)
                .map_err(|e| format!("{}: {e}", input.display()))?;
            write_file_atomically(&output, &a.to_bytes()).map_err(|e| e.to_string())
        }
    }
}
