//! RpMaterial for drawing (spec rendering §3): material colour, surface properties, texture
//! and sampler, the per-material UV matrix (identity until MatFX/UV animation drive it), the
//! per-mesh blend decision (§3.5) and the uniform block one draw uploads.

use std::sync::Arc;

use bytemuck::{Pod, Zeroable};
use rw_core::types::{Rgba, SurfaceProperties};

use crate::matfx::MatFxDraw;
use crate::texture::{RenderTexture, SamplerKey};

/// A material as the default pipeline sees it (`RpMaterialGetColor`,
/// `RpMaterialGetSurfaceProperties`, `RpMaterialGetTexture` with its filter/addressing).
#[derive(Debug, Clone)]
pub struct DrawMaterial {
    /// `RpMaterialGetColor`.
    pub color: Rgba,
    /// `RpMaterialGetSurfaceProperties` (ka, ks unused, kd).
    pub surface: SurfaceProperties,
    /// The texture's raster, when it resolved.
    pub texture: Option<Arc<RenderTexture>>,
    /// The texture's filter and addressing (from the material's texture chunk).
    pub sampler: SamplerKey,
    /// Texture-coordinate transform `[u', v'] = M · [u, v, 1]` (rows) of the default path.
    /// Identity by default. MatFX UV transforms (and RpUVAnim, through them) live in
    /// [`MatFxDraw::base_uv`] instead, and replace this matrix on atomics/sectors with MatFX
    /// enabled.
    pub uv_matrix: [[f32; 3]; 2],
    /// The material's RpMatFX effect (`RpMatFXMaterialGetEffects` and its data); drawn only
    /// on atomics / sectors with effects enabled.
    pub fx: Option<Arc<MatFxDraw>>,
}

/// The identity UV matrix.
pub const UV_IDENTITY: [[f32; 3]; 2] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];

impl Default for DrawMaterial {
    /// `RpMaterialCreate`: white, surface (1, 1, 1), no texture, LINEAR/WRAP sampling.
    fn default() -> Self {
        DrawMaterial {
            color: Rgba::WHITE,
            surface: SurfaceProperties {
                ambient: 1.0,
                specular: 1.0,
                diffuse: 1.0,
            },
            texture: None,
            sampler: SamplerKey {
                filter: rw_core::texture::filter::LINEAR,
                address_u: rw_core::texture::address::WRAP,
                address_v: rw_core::texture::address::WRAP,
            },
            uv_matrix: UV_IDENTITY,
            fx: None,
        }
    }
}

/// Whether a mesh blends (§3.5): vertex alpha (a prelight alpha ≠ 255 among the mesh's
/// vertices) or material alpha ≠ 255 (`rwRENDERSTATEVERTEXALPHAENABLE`), or a stage-0 texture
/// whose raster has the alpha flag (`textured` says whether the texture is applied, §3.4).
pub fn mesh_blends(vertex_alpha: bool, material: &DrawMaterial, textured: bool) -> bool {
    vertex_alpha
        || material.color.a != 255
        || (textured && material.texture.as_ref().is_some_and(|t| t.has_alpha))
}

/// Flag bits of [`DrawUniform::flags`]`[0]`.
pub mod draw_flags {
    /// Lighting is enabled for the draw (§2.6).
    pub const LIT: u32 = 1;
    /// The vertices carry prelight colours.
    pub const PRELIT: u32 = 2;
    /// `rpGEOMETRYMODULATEMATERIALCOLOR`.
    pub const MODULATE: u32 = 4;
    /// A texture is applied (§3.4).
    pub const TEXTURED: u32 = 8;
    /// The vertices carry normals.
    pub const NORMALS: u32 = 16;
    /// `ColourOrder::Ps2`.
    pub const PS2_ORDER: u32 = 32;
}

/// Values of [`DrawUniform::fx`].
pub mod fx_mode {
    /// `fx[0]`: the default colour equation.
    pub const NORMAL: u32 = 0;
    /// `fx[0]`: the env-map pass (UVs from normals, colour (1, 1, 1, coef)).
    pub const ENV: u32 = 1;
    /// `fx[2]`: fog towards black (additive passes).
    pub const FOG_BLACK: u32 = 1;
    /// `fx[2]`: fog towards white (multiplicative passes).
    pub const FOG_WHITE: u32 = 2;
}

/// One light in the uniform block.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct LightUniform {
    /// xyz position, w type.
    pub pos_type: [f32; 4],
    /// xyz direction (`at`), w radius.
    pub dir_radius: [f32; 4],
    /// rgb colour, w cos(cone angle).
    pub color_cos: [f32; 4],
}

/// The most lights (besides ambient) one draw uploads.
pub const MAX_LIGHTS: usize = 8;

/// The per-draw uniform block (group 1) of the default shader.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct DrawUniform {
    /// Object → clip (`Proj · View · LTM`), column major.
    pub clip: [[f32; 4]; 4],
    /// Object → world (the LTM).
    pub world: [[f32; 4]; 4],
    /// Normal transform: inverse-transpose of the LTM's 3×3 (§3.6).
    pub normal: [[f32; 4]; 4],
    /// Material colour / 255.
    pub material: [f32; 4],
    /// ka, kd.
    pub surface: [f32; 4],
    /// Summed ambient colour.
    pub ambient: [f32; 4],
    /// [draw_flags, alpha-test function (0 = off), alpha reference, light count].
    pub flags: [u32; 4],
    /// UV matrix row 0.
    pub uv0: [f32; 4],
    /// UV matrix row 1.
    pub uv1: [f32; 4],
    /// Border colour / 255.
    pub border: [f32; 4],
    /// [u is BORDER, v is BORDER, 0, 0].
    pub border_axes: [u32; 4],
    /// The lights.
    pub lights: [LightUniform; MAX_LIGHTS],
    /// MatFX pass: [mode (0 normal, 1 env map), UV set (0 first, 1 second), fog colour
    /// (0 the frame's, 1 black, 2 white), env map × destination alpha].
    pub fx: [u32; 4],
    /// Env map: the projection frame's right axis (xyz) and the quantised coefficient (w).
    pub env_x: [f32; 4],
    /// Env map: the projection frame's up axis.
    pub env_y: [f32; 4],
    /// Unused (keeps the block at the stride).
    pub fx_pad: [f32; 4],
}

/// Byte stride between draw uniform blocks in the dynamic uniform buffer.
pub const DRAW_UNIFORM_STRIDE: u64 = 768;

/// The per-frame uniform block (group 0).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct FrameUniform {
    /// World → view (§1.5).
    pub view: [[f32; 4]; 4],
    /// Fog type (0 off, 1 linear, 2 exp, 3 exp2), fog plane, far plane, density.
    pub fog: [f32; 4],
    /// Fog colour / 255.
    pub fog_color: [f32; 4],
    /// [lighting model, 0, 0, 0].
    pub model: [u32; 4],
}

/// A colour as floats in 0..1.
pub fn rgba_f32(c: Rgba) -> [f32; 4] {
    [
        f32::from(c.r) / 255.0,
        f32::from(c.g) / 255.0,
        f32::from(c.b) / 255.0,
        f32::from(c.a) / 255.0,
    ]
}
