//! RwTexture and RwRaster on the GPU (spec rendering §4.2, §4.3, §7): which rasters blend
//! (`hasAlpha`, §7.6), mip levels (stored or generated, §7.5), and the sampler a texture's
//! filter and addressing modes ask for.

use rw_core::native::RgbaImage;
use rw_core::raster::{self, Raster};
use rw_core::texture::{address, filter};
use rw_core::texture_read::LoadedTexture;

use crate::error::{RenderError, Result};

/// A texture's raster ready for upload: RGBA8 levels (level 0 first, each half the previous
/// size) and whether the raster counts as having alpha (§7.6).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RenderTexture {
    /// `RwTextureGetName`, for messages.
    pub name: String,
    /// The mip levels to upload.
    pub levels: Vec<RgbaImage>,
    /// The raster's alpha flag as §7.6 decides it: blending turns on for it (§3.5).
    pub has_alpha: bool,
}

/// Whether a raster format word has an alpha channel (the "alpha channel?" column of §7.2): the
/// palette's colour format for PAL4/PAL8.
pub fn format_has_alpha_channel(format: u32) -> bool {
    matches!(
        format & raster::FORMAT_PIXEL_MASK,
        raster::FORMAT_1555 | raster::FORMAT_4444 | raster::FORMAT_8888 | raster::FORMAT_DEFAULT
    )
}

/// The `hasAlpha` decision of §7.6 for a raster: a native texture's stored flag (D3D8 field,
/// D3D9 flags bit 0), an image-made raster's texels; never for a format without alpha.
pub fn raster_has_alpha(r: &Raster) -> bool {
    if !format_has_alpha_channel(r.format()) {
        return false;
    }
    match r.native() {
        Some(n) => n.has_alpha,
        None => r
            .levels()
            .first()
            .is_some_and(|l| l.pixels.chunks_exact(4).any(|p| p[3] != 255)),
    }
}

/// One level of RenderWare's auto-mipmap generator as rwkit decides it (§7.5): a 2×2 box
/// average in stored space, rounded to nearest; an odd trailing row or column folds into the
/// last output texel; alpha is averaged like colour.
pub fn downsample(src: &RgbaImage) -> RgbaImage {
    let ow = (src.width / 2).max(1);
    let oh = (src.height / 2).max(1);
    let span = |o: u32, out: u32, size: u32| -> (u32, u32) {
        let start = (2 * o).min(size - 1);
        let mut end = (2 * o + 2).min(size);
        if o + 1 == out {
            end = size;
        }
        (start, end.max(start + 1))
    };
    let mut pixels = Vec::with_capacity((ow * oh * 4) as usize);
    for oy in 0..oh {
        let (y0, y1) = span(oy, oh, src.height);
        for ox in 0..ow {
            let (x0, x1) = span(ox, ow, src.width);
            let mut sum = [0u32; 4];
            let mut n = 0u32;
            for y in y0..y1 {
                for x in x0..x1 {
                    let i = ((y * src.width + x) * 4) as usize;
                    for (c, s) in sum.iter_mut().enumerate() {
                        *s += u32::from(src.pixels[i + c]);
                    }
                    n += 1;
                }
            }
            for s in sum {
                pixels.push(((s + n / 2) / n) as u8);
            }
        }
    }
    RgbaImage {
        width: ow,
        height: oh,
        pixels,
    }
}

/// The full chain from level 0 down to 1×1 ([`downsample`] repeatedly).
pub fn generate_mip_chain(level0: &RgbaImage) -> Vec<RgbaImage> {
    let mut out = vec![level0.clone()];
    while let Some(last) = out.last() {
        if last.width <= 1 && last.height <= 1 {
            break;
        }
        let next = downsample(last);
        out.push(next);
    }
    out
}

impl RenderTexture {
    /// A texture from explicit levels and alpha flag (tests, generated textures). Levels must
    /// be non-empty, each `width × height × 4` bytes and each half the size of the previous.
    pub fn new(name: &str, levels: Vec<RgbaImage>, has_alpha: bool) -> Result<RenderTexture> {
        let first = levels
            .first()
            .ok_or_else(|| RenderError::Scene(format!("texture '{name}' has no levels")))?;
        let (mut w, mut h) = (first.width, first.height);
        for (i, l) in levels.iter().enumerate() {
            if l.width != w
                || l.height != h
                || w == 0
                || h == 0
                || l.pixels.len() as u64 != u64::from(w) * u64::from(h) * 4
            {
                return Err(RenderError::Scene(format!(
                    "texture '{name}' level {i} is {}x{} with {} bytes; expected {w}x{h}",
                    l.width,
                    l.height,
                    l.pixels.len()
                )));
            }
            w = (w / 2).max(1);
            h = (h / 2).max(1);
        }
        Ok(RenderTexture {
            name: name.to_string(),
            levels,
            has_alpha,
        })
    }

    /// The upload form of a raster (§7.5): the stored levels; a raster with MIPMAP|AUTOMIPMAP
    /// (or a D3D9 auto-mip-gen native) and one stored level gets the generated chain.
    pub fn from_raster(name: &str, r: &Raster) -> Result<RenderTexture> {
        let mut levels = r.levels().to_vec();
        let fmt = r.format();
        // §7.3: the palette's colour format is the raster's pixel format; PAL8|888 (and any
        // palette without an alpha channel) forces a = 255.
        if fmt & (raster::FORMAT_PAL8 | raster::FORMAT_PAL4) != 0 && !format_has_alpha_channel(fmt)
        {
            for l in &mut levels {
                for p in l.pixels.chunks_exact_mut(4) {
                    p[3] = 255;
                }
            }
        }
        let auto = (fmt & raster::FORMAT_MIPMAP != 0 && fmt & raster::FORMAT_AUTOMIPMAP != 0)
            || r.native().is_some_and(|n| n.auto_mipmap);
        if auto && levels.len() == 1 {
            levels = generate_mip_chain(&levels[0]);
        }
        RenderTexture::new(name, levels, raster_has_alpha(r))
    }

    /// [`from_raster`](Self::from_raster) for a texture `RwTextureRead` returned.
    pub fn from_loaded(t: &LoadedTexture) -> Result<RenderTexture> {
        RenderTexture::from_raster(&t.name, &t.raster)
    }

    /// Whether every level-0 texel has alpha 255 (Sorted mode may then classify an
    /// alpha-flagged mesh as opaque, §7.6).
    pub fn texels_opaque(&self) -> bool {
        self.levels[0].pixels.chunks_exact(4).all(|p| p[3] == 255)
    }
}

/// The sampler state of a material texture (§4.2, §4.3): `RwTextureGetFilterMode`,
/// `RwTextureGetAddressingU`, `RwTextureGetAddressingV`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct SamplerKey {
    /// `RwTextureFilterMode` (0 reads as NEAREST).
    pub filter: u8,
    /// `RwTextureAddressMode` for u.
    pub address_u: u8,
    /// `RwTextureAddressMode` for v.
    pub address_v: u8,
}

impl SamplerKey {
    /// From the texture chunk's `filterAddressing` word (V = 0 means "as U").
    pub fn from_filter_addressing(word: u32) -> SamplerKey {
        let u = ((word >> 8) & 0xF) as u8;
        let v = ((word >> 12) & 0xF) as u8;
        SamplerKey {
            filter: (word & 0xFF) as u8,
            address_u: u,
            address_v: if v == 0 { u } else { v },
        }
    }

    /// Whether an axis uses BORDER (drawn with ClampToEdge plus the shader's border fallback).
    pub fn border_axes(&self) -> (bool, bool) {
        (
            self.address_u == address::BORDER,
            self.address_v == address::BORDER,
        )
    }

    /// The wgpu sampler descriptor of §4.2/§4.3.
    pub fn descriptor(&self) -> wgpu::SamplerDescriptor<'static> {
        use wgpu::{FilterMode as F, MipmapFilterMode as M};
        let (mag, mip, full) = match self.filter {
            filter::LINEAR => (F::Linear, M::Nearest, false),
            filter::MIP_NEAREST => (F::Nearest, M::Nearest, true),
            filter::MIP_LINEAR => (F::Linear, M::Nearest, true),
            filter::LINEAR_MIP_NEAREST => (F::Nearest, M::Linear, true),
            filter::LINEAR_MIP_LINEAR => (F::Linear, M::Linear, true),
            _ => (F::Nearest, M::Nearest, false),
        };
        let addr = |a: u8| match a {
            address::MIRROR => wgpu::AddressMode::MirrorRepeat,
            address::CLAMP | address::BORDER => wgpu::AddressMode::ClampToEdge,
            _ => wgpu::AddressMode::Repeat,
        };
        wgpu::SamplerDescriptor {
            label: Some("rw texture sampler"),
            address_mode_u: addr(self.address_u),
            address_mode_v: addr(self.address_v),
            address_mode_w: wgpu::AddressMode::ClampToEdge,
            mag_filter: mag,
            min_filter: mag,
            mipmap_filter: mip,
            lod_min_clamp: 0.0,
            lod_max_clamp: if full { 32.0 } else { 0.0 },
            compare: None,
            anisotropy_clamp: 1,
            border_color: None,
        }
    }
}
