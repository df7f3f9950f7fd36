//! # rw-core — RenderWare Graphics core in Rust
//!
//! The substrate of rwkit (User Guide Volume I): binary streams that round-trip real files byte
//! for byte, the plugin registry, frames, geometry, materials, textures and texture
//! dictionaries, atomics, clumps, lights, cameras, worlds and their BSP sectors, RtDict
//! dictionaries and RpSpline. See `docs/API-MAP.md` for the RenderWare function behind each item.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod error;
pub mod types;

pub use error::{Diagnostic, Error, ErrorKind, Result};
pub mod frame;
pub mod frustum;
pub mod matrix;
pub mod plugin;
pub mod stream;
