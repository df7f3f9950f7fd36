//! `RwRenderState` (User Guide Volume I, §7.4; spec rendering §4.1): the render states rw-render
//! honours, with the PC (D3D8/D3D9) defaults, and the options of the order and lighting models.

use rw_core::types::Rgba;

/// `RwBlendFunction` values (§4.4).
pub mod blend {
    /// `rwBLENDZERO`.
    pub const ZERO: u8 = 1;
    /// `rwBLENDONE`.
    pub const ONE: u8 = 2;
    /// `rwBLENDSRCCOLOR`.
    pub const SRCCOLOR: u8 = 3;
    /// `rwBLENDINVSRCCOLOR`.
    pub const INVSRCCOLOR: u8 = 4;
    /// `rwBLENDSRCALPHA`.
    pub const SRCALPHA: u8 = 5;
    /// `rwBLENDINVSRCALPHA`.
    pub const INVSRCALPHA: u8 = 6;
    /// `rwBLENDDESTALPHA`.
    pub const DESTALPHA: u8 = 7;
    /// `rwBLENDINVDESTALPHA`.
    pub const INVDESTALPHA: u8 = 8;
    /// `rwBLENDDESTCOLOR`.
    pub const DESTCOLOR: u8 = 9;
    /// `rwBLENDINVDESTCOLOR`.
    pub const INVDESTCOLOR: u8 = 10;
    /// `rwBLENDSRCALPHASAT`.
    pub const SRCALPHASAT: u8 = 11;
}

/// `RwBlendFunction` → wgpu factor; `rwBLENDNABLEND` (0) and unknown values act as ZERO.
pub fn blend_factor(f: u8) -> wgpu::BlendFactor {
    use wgpu::BlendFactor as B;
    match f {
        blend::ONE => B::One,
        blend::SRCCOLOR => B::Src,
        blend::INVSRCCOLOR => B::OneMinusSrc,
        blend::SRCALPHA => B::SrcAlpha,
        blend::INVSRCALPHA => B::OneMinusSrcAlpha,
        blend::DESTALPHA => B::DstAlpha,
        blend::INVDESTALPHA => B::OneMinusDstAlpha,
        blend::DESTCOLOR => B::Dst,
        blend::INVDESTCOLOR => B::OneMinusDst,
        blend::SRCALPHASAT => B::SrcAlphaSaturated,
        _ => B::Zero,
    }
}

/// `RwCullMode` (§1.12).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CullMode {
    /// `rwCULLMODECULLNONE` (1).
    None = 1,
    /// `rwCULLMODECULLBACK` (2), the PC default.
    Back = 2,
    /// `rwCULLMODECULLFRONT` (3).
    Front = 3,
}

/// `RwAlphaTestFunction` (§4.5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum AlphaTest {
    /// `rwALPHATESTFUNCTIONNEVER` (1).
    Never = 1,
    /// `rwALPHATESTFUNCTIONLESS` (2).
    Less = 2,
    /// `rwALPHATESTFUNCTIONEQUAL` (3).
    Equal = 3,
    /// `rwALPHATESTFUNCTIONLESSEQUAL` (4).
    LessEqual = 4,
    /// `rwALPHATESTFUNCTIONGREATER` (5), the PC default.
    Greater = 5,
    /// `rwALPHATESTFUNCTIONNOTEQUAL` (6).
    NotEqual = 6,
    /// `rwALPHATESTFUNCTIONGREATEREQUAL` (7).
    GreaterEqual = 7,
    /// `rwALPHATESTFUNCTIONALWAYS` (8).
    Always = 8,
}

/// `RwFogType` (§4.7); table fog is not supported and reads as LINEAR.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FogType {
    /// `rwFOGTYPELINEAR` (1).
    Linear = 1,
    /// `rwFOGTYPEEXPONENTIAL` (2).
    Exponential = 2,
    /// `rwFOGTYPEEXPONENTIAL2` (3).
    Exponential2 = 3,
}

/// `RwShadeMode` (§4.8).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ShadeMode {
    /// `rwSHADEMODEFLAT` (1): the first vertex's colour.
    Flat = 1,
    /// `rwSHADEMODEGOURAUD` (2), the default.
    Gouraud = 2,
}

/// `RpWorldRenderOrder` (§5.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum WorldRenderOrder {
    /// `rpWORLDRENDERFRONT2BACK` (1).
    FrontToBack = 1,
    /// `rpWORLDRENDERBACK2FRONT` (2), the default.
    BackToFront = 2,
}

/// Draw order of rw-render (§5.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum OrderMode {
    /// RenderWare's own order (conformance images).
    Exact,
    /// Opaque meshes first, then blended ones back to front (the viewer default).
    Sorted,
}

/// Point/spot light equations (§2.4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum LightingModel {
    /// RenderWare's generic equations: linear falloff (the default).
    Reference = 0,
    /// The D3D8/D3D9 fixed-function pipe: `1/(1 + 5(d/r)²)`, cut at r.
    D3dFixedFunction = 1,
    /// The OpenGL pipe: `1/(1 + 5(d/r)²)` without cut-off, soft spots `cos⁵`.
    OpenGlFixedFunction = 2,
}

/// Where the material colour multiplies the lit colour (§3.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ColourOrder {
    /// PC D3D: `sat(M·(P + ka·A + kd·D))` (the default).
    Pc = 0,
    /// PS2 and librw: `sat(P + ka·A + kd·D)·M`.
    Ps2 = 1,
}

/// The render-state machine (`RwRenderStateSet`/`RwRenderStateGet`) with the states the default
/// atomic and world-sector pipelines read.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderState {
    /// `rwRENDERSTATEZTESTENABLE`.
    pub z_test: bool,
    /// `rwRENDERSTATEZWRITEENABLE`.
    pub z_write: bool,
    /// `rwRENDERSTATESRCBLEND`.
    pub src_blend: u8,
    /// `rwRENDERSTATEDESTBLEND`.
    pub dest_blend: u8,
    /// `rwRENDERSTATECULLMODE`.
    pub cull: CullMode,
    /// `rwRENDERSTATESHADEMODE`.
    pub shade: ShadeMode,
    /// `rwRENDERSTATEALPHATESTFUNCTION`.
    pub alpha_test: AlphaTest,
    /// `rwRENDERSTATEALPHATESTFUNCTIONREF` (0..255).
    pub alpha_ref: u8,
    /// `rwRENDERSTATEFOGENABLE`.
    pub fog: bool,
    /// `rwRENDERSTATEFOGCOLOR`.
    pub fog_color: Rgba,
    /// `rwRENDERSTATEFOGTYPE`.
    pub fog_type: FogType,
    /// `rwRENDERSTATEFOGDENSITY`.
    pub fog_density: f32,
    /// `rwRENDERSTATEBORDERCOLOR` (opaque black on D3D9, §4.3).
    pub border_color: Rgba,
}

impl Default for RenderState {
    /// The PC defaults of §4.1.
    fn default() -> Self {
        RenderState {
            z_test: true,
            z_write: true,
            src_blend: blend::SRCALPHA,
            dest_blend: blend::INVSRCALPHA,
            cull: CullMode::Back,
            shade: ShadeMode::Gouraud,
            alpha_test: AlphaTest::Greater,
            alpha_ref: 0,
            fog: false,
            fog_color: Rgba::new(0, 0, 0, 0),
            fog_type: FogType::Linear,
            fog_density: 1.0,
            border_color: Rgba::new(0, 0, 0, 255),
        }
    }
}
