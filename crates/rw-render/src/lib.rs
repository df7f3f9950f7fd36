//! # rw-render — RenderWare Graphics drawn with wgpu
//!
//! Draws rw-core clumps and worlds the way the PC (D3D8/D3D9) build of RenderWare does (spec
//! `rendering.md`): RenderWare's camera mapping, its per-vertex lighting model, material and
//! prelight colour equation, textures with RW filter/addressing and mip levels, vertex and
//! texture alpha, alpha test, Z states, fog and render order. CPU produces (skinning through
//! rw-anim), GPU draws: headless on wgpu's Vulkan backend (Mesa lavapipe in CI) or into a
//! window ([`present`]).
//!
//! One module per concern: [`camera`], [`light`], [`material`], [`matfx`], [`texture`],
//! [`state`], [`pipeline`], [`scene`], [`skin`], [`renderer`], [`present`].

#![warn(missing_docs)]

pub mod camera;
pub mod device;
pub mod error;
pub mod light;
pub mod load;
pub mod material;
pub mod matfx;
pub mod pipeline;
pub mod present;
pub mod renderer;
pub mod sample;
pub mod scene;
pub mod skin;
pub mod state;
pub mod texture;

pub use camera::RenderCamera;
pub use device::Gpu;
pub use error::{RenderError, Result};
pub use renderer::{prepare, PreparedFrame, Renderer, Target, CLEAR_IMAGE, CLEAR_Z};
pub use scene::{Scene, TextureSource};
