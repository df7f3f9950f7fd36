//! # rw-core — RenderWare Graphics core in Rust
//!
//! The substrate of rwkit (User Guide Volume I): binary streams that round-trip real files byte
//! for byte, the plugin registry, frames, geometry, materials, textures and texture
//! dictionaries, atomics, clumps, lights, cameras, worlds and their BSP sectors, RtDict
//! dictionaries and RpSpline. See `docs/API-MAP.md` for the RenderWare function behind each item.
//!
//! ```
//! use rw_core::{Engine, RwFile};
//! let engine = Engine::default();
//! let bytes = rw_core::sample::cube_clump_bytes(&engine).unwrap();
//! let read = RwFile::read(&bytes, &engine).unwrap();
//! assert_eq!(read.file.to_bytes(&engine).unwrap(), bytes);
//! ```

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod anim_chunk;
pub mod atomic;
pub mod camera;
pub mod clump;
pub mod dict;
pub mod engine;
pub mod error;
pub mod file;
pub mod frame;
pub mod frame_list;
pub mod frustum;
pub mod geometry;
pub mod image;
pub mod light;
pub mod material;
pub mod matrix;
pub mod mesh;
pub mod native;
pub mod plugin;
pub mod raster;
pub mod sample;
pub mod spline;
pub mod stream;
pub mod texture;
pub mod texture_read;
pub mod txd;
pub mod types;
pub mod world;
pub mod world_walk;

pub use engine::Engine;
pub use error::{Diagnostic, Error, ErrorKind, Result};
pub use file::{Object, ReadOutcome, RwFile};
