//! MatFX AT-3 (spec ch22-23 §7 test 3, §3.1.2): the bumped texture's content, size, name,
//! filter/addressing and its reuse from the current texture dictionary.

use std::sync::Arc;

use rw_core::image::Image;
use rw_core::native::RgbaImage;
use rw_core::raster::Raster;
use rw_core::texture_read::{LoadedTexture, TextureDictionary};
use rw_fx::matfx::{bumped_image, bumped_texture};

fn tex(name: &str, img: &RgbaImage, filter_addressing: u32) -> LoadedTexture {
    LoadedTexture {
        name: name.into(),
        mask: String::new(),
        filter_addressing,
        raster: Raster::from_image(&Image::from_rgba(img).unwrap()).unwrap(),
    }
}

fn red4() -> RgbaImage {
    RgbaImage {
        width: 4,
        height: 4,
        pixels: [255, 0, 0, 255].repeat(16),
    }
}

/// The 2×2 grey bump of test 3: (0, 64, 128, 255) in row order.
fn grey2() -> RgbaImage {
    let mut pixels = Vec::new();
    for g in [0u8, 64, 128, 255] {
        pixels.extend_from_slice(&[g, g, g, 255]);
    }
    RgbaImage {
        width: 2,
        height: 2,
        pixels,
    }
}

#[test]
fn matfx_at_3_bumped_content() {
    let base = tex("base", &red4(), 0x1102);
    let bump = tex("bump", &grey2(), 0x3306);
    let mut dict = TextureDictionary::new();
    let t = bumped_texture(Some(&base), &bump, Some(&mut dict)).unwrap();
    assert_eq!(t.name, "bbausmep");
    // Filter and addressing from the base.
    assert_eq!(t.filter_addressing, 0x1102);
    let l = t.raster.lock(0).unwrap();
    assert_eq!((l.width, l.height), (4, 4));
    // Point resampling: each bump texel covers a 2×2 block (worked out by hand).
    let alpha = [
        [0, 0, 64, 64],
        [0, 0, 64, 64],
        [128, 128, 255, 255],
        [128, 128, 255, 255],
    ];
    for (y, row) in alpha.iter().enumerate() {
        for (x, &a) in row.iter().enumerate() {
            assert_eq!(
                l.pixel(x as u32, y as u32),
                Some([255, 0, 0, a]),
                "({x}, {y})"
            );
        }
    }
    // Added to the dictionary, and reused (the same object) by a second set-up.
    assert!(Arc::ptr_eq(
        dict.find_named_texture("bbausmep").unwrap(),
        &t
    ));
    let again = bumped_texture(Some(&base), &bump, Some(&mut dict)).unwrap();
    assert!(Arc::ptr_eq(&again, &t));
    assert_eq!(dict.textures().len(), 1);
}

#[test]
fn existing_texture_of_the_bumped_name_is_reused() {
    let base = tex("base", &red4(), 0x1102);
    let bump = tex("bump", &grey2(), 0x1102);
    let mut dict = TextureDictionary::new();
    let pre = Arc::new(tex("BBAUSMEP", &grey2(), 0x1101));
    dict.add_texture(Arc::clone(&pre));
    let t = bumped_texture(Some(&base), &bump, Some(&mut dict)).unwrap();
    assert!(
        Arc::ptr_eq(&t, &pre),
        "the existing texture is used, not rebuilt"
    );
}

#[test]
fn no_base_gives_white_with_bump_alpha_and_bump_sampling() {
    let bump = tex("bump", &grey2(), 0x3306);
    let t = bumped_texture(None, &bump, None).unwrap();
    assert_eq!(t.name, "bbuummpp");
    assert_eq!(t.filter_addressing, 0x3306);
    let l = t.raster.lock(0).unwrap();
    assert_eq!((l.width, l.height), (2, 2));
    assert_eq!(l.pixel(1, 0), Some([255, 255, 255, 64]));
    assert_eq!(l.pixel(0, 1), Some([255, 255, 255, 128]));
}

#[test]
fn mask_is_max_of_rgb_and_base_rgb_is_kept() {
    let base = RgbaImage {
        width: 1,
        height: 1,
        pixels: vec![10, 20, 30, 40],
    };
    let bump = RgbaImage {
        width: 1,
        height: 1,
        pixels: vec![5, 200, 90, 0],
    };
    let out = bumped_image(Some(&base), &bump).unwrap();
    assert_eq!(out.pixels, vec![10, 20, 30, 200]);
}

#[test]
fn empty_bump_is_an_error_not_a_panic() {
    let base = red4();
    let bump = RgbaImage {
        width: 0,
        height: 0,
        pixels: vec![],
    };
    assert!(bumped_image(Some(&base), &bump).is_err());
}
