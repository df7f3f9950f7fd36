//! `rwkit export …`: RenderWare files written in other formats (binary glTF 2.0 so far).

mod glb;
pub mod gltf;
mod gltf_anim;
mod gltf_morph;

use std::path::PathBuf;

use clap::Subcommand;
use rw_core::file::write_file_atomically;

#[derive(Subcommand)]
pub enum ExportCommand {
    /// Export a clump (.dff) as binary glTF 2.0 (.glb): frames as nodes, atomics as meshes,
    /// materials with their textures embedded, the skin on the HAnim hierarchy, and each
    /// --anim as an animation.
    Gltf {
        /// The clump (.dff).
        input: PathBuf,
        /// An animation (.anm) of the clump's hierarchy (standard or compressed keyframes);
        /// repeat for several.
        #[arg(long = "anim", value_name = "ANM")]
        anims: Vec<PathBuf>,
        /// The output file (default: the input with the extension .glb).
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// A folder to search for texture images after the clump's folder, its textures/
        /// folder and the folder named like the clump; repeatable.
        #[arg(long = "texture-dir", value_name = "DIR")]
        texture_dirs: Vec<PathBuf>,
        /// A texture dictionary (.txd) searched before image files (CLUMP.txd next to the
        /// clump is used too); repeatable.
        #[arg(long = "txd", value_name = "TXD")]
        txds: Vec<PathBuf>,
        /// The clump's up axis: y keeps the coordinates, z (GTA's world, vehicles and
        /// buildings) adds a root node turning Z-up into glTF's Y-up.
        #[arg(long, value_enum, default_value = "y")]
        up: gltf::UpAxis,
        /// A DMorph animation (.dma) of the clump's delta-morph targets, exported as
        /// `weights` channels of the animation "morph".
        #[arg(long, value_name = "DMA")]
        dma: Option<PathBuf>,
    },
}

pub fn run(cmd: ExportCommand) -> Result<(), String> {
    match cmd {
        ExportCommand::Gltf {
            input,
            anims,
            output,
            texture_dirs,
            txds,
            up,
            dma,
        } => {
            let output = output.unwrap_or_else(|| gltf::default_output(&input));
            let opts = gltf::Options {
                input,
                anims,
                texture_dirs,
                txds,
                up,
                dma,
            };
            let out = gltf::export(&opts)?;
            for w in &out.warnings {
                eprintln!("rwkit: warning: {w}");
            }
            write_file_atomically(&output, &out.glb).map_err(|e| e.to_string())?;
            let s = out.summary;
            eprintln!(
                "{} -> {} ({} bytes): {} nodes, {} meshes, {} materials, {} images, {} skins \
                 ({} joints), {} animations ({} channels)",
                opts.input.display(),
                output.display(),
                out.glb.len(),
                s.nodes,
                s.meshes,
                s.materials,
                s.images,
                s.skins,
                s.joints,
                s.animations,
                s.channels
            );
            Ok(())
        }
    }
}
