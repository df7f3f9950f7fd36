//! The bumped texture of `RpMatFXMaterialSetBumpMapTexture` (spec ch22-23 §3.1.2): the base
//! texture's colours with the bump map's intensity (max(R, G, B), resampled to the base size)
//! in alpha, named by [`gen_bumped_texture_name`](super::gen_bumped_texture_name), reused from
//! the current texture dictionary when a texture of that name is already there.

use std::sync::Arc;

use rw_core::error::{Error, Result};
use rw_core::image::Image;
use rw_core::native::RgbaImage;
use rw_core::raster::Raster;
use rw_core::texture_read::{LoadedTexture, TextureDictionary};

use super::gen_bumped_texture_name;

/// `RwImageResample` as the bumped texture uses it: point sampling, destination pixel
/// (x, y) takes source pixel (⌊x·sw/dw⌋, ⌊y·sh/dh⌋).
pub fn resample_nearest(src: &RgbaImage, width: u32, height: u32) -> Result<RgbaImage> {
    if src.width == 0 || src.height == 0 {
        return Err(Error::usage("cannot resample an empty image"));
    }
    let mut out = RgbaImage::new(width, height)?;
    for y in 0..height {
        let sy = (u64::from(y) * u64::from(src.height) / u64::from(height.max(1))) as u32;
        for x in 0..width {
            let sx = (u64::from(x) * u64::from(src.width) / u64::from(width.max(1))) as u32;
            let s = ((sy * src.width + sx) * 4) as usize;
            let d = ((y * width + x) * 4) as usize;
            out.pixels[d..d + 4].copy_from_slice(&src.pixels[s..s + 4]);
        }
    }
    Ok(out)
}

/// The pixels of a bumped texture (steps 1–2 of §3.1.2): the mask is the bump image resampled
/// to the base size with `RwImageMakeMask` (alpha = max(R, G, B)); the base image (all white
/// without a base texture, then at the bump's size) gets the mask's alpha by
/// `RwImageApplyMask`, its RGB unchanged.
pub fn bumped_image(base: Option<&RgbaImage>, bump: &RgbaImage) -> Result<RgbaImage> {
    let (w, h) = base.map_or((bump.width, bump.height), |b| (b.width, b.height));
    let resized = if (bump.width, bump.height) == (w, h) {
        bump.clone()
    } else {
        resample_nearest(bump, w, h)?
    };
    let mut mask = Image::from_rgba(&resized)?;
    mask.make_mask();
    let base_rgba = match base {
        Some(b) => b.clone(),
        None => RgbaImage {
            width: w,
            height: h,
            pixels: vec![0xFF; (w as usize) * (h as usize) * 4],
        },
    };
    let mut img = Image::from_rgba(&base_rgba)?;
    img.apply_mask(&mask)?;
    img.to_rgba()
}

/// The bumped texture `RpMatFXMaterialSetBumpMapTexture` gives a material (§3.1.2, §2.1):
/// the texture named `GenBumpedTextureName(base, bump)` in `dict` (another reference to it)
/// when there is one; else a new texture built from the rasters' level 0 ([`bumped_image`]),
/// with mip levels when the base (or the bump, without a base) raster has them, the base's
/// (or bump's) filter and addressing, added to `dict`.
pub fn bumped_texture(
    base: Option<&LoadedTexture>,
    bump: &LoadedTexture,
    dict: Option<&mut TextureDictionary>,
) -> Result<Arc<LoadedTexture>> {
    let name = gen_bumped_texture_name(base.map(|b| b.name.as_str()), &bump.name);
    if let Some(t) = dict.as_ref().and_then(|d| d.find_named_texture(&name)) {
        return Ok(Arc::clone(t));
    }
    let base_level = match base {
        Some(b) => Some(b.raster.lock(0)?),
        None => None,
    };
    let pixels = bumped_image(base_level, bump.raster.lock(0)?)?;
    let mut raster = Raster::from_image(&Image::from_rgba(&pixels)?)?;
    let like = base.unwrap_or(bump);
    if like.raster.num_levels() > 1 {
        raster.generate_mipmaps()?;
    }
    let t = Arc::new(LoadedTexture {
        name,
        mask: String::new(),
        filter_addressing: like.filter_addressing,
        raster,
    });
    if let Some(d) = dict {
        d.add_texture(Arc::clone(&t));
    }
    Ok(t)
}
