//! Bad input (task step 5): missing textures, unsupported rasters, zero-area cameras, NaN and
//! out-of-range vertices, bad target sizes and corrupt files give a clear warning or error and,
//! where possible, a drawn frame — never a panic or a wgpu validation error (the renderer runs
//! every submission inside error scopes and returns `RenderError::Gpu` for one).

mod common;

use common::*;
use glam::{Vec2, Vec3};
use rw_core::geometry::flags;
use rw_core::native::NativeTexture;
use rw_core::stream::LibraryId;
use rw_core::texture_read::TextureDictionary;
use rw_core::txd::{NativeTextureChunk, TexDictionary};
use rw_core::types::Rgba;
use rw_render::load::{load_scene, LoadOptions};
use rw_render::scene::DrawGeometry;
use rw_render::texture::RenderTexture;
use rw_render::{RenderError, TextureSource};

#[test]
fn missing_texture_warns_and_draws_untextured() {
    let mut c = rw_core::sample::cube_clump().unwrap();
    let mut s = canonical_scene();
    s.add_clump(&mut c, &mut TextureSource::with_path("/nonexistent"), false);
    assert!(
        s.warnings.iter().any(|w| w.contains("'cube' not found")),
        "{:?}",
        s.warnings
    );
    assert!(s.atomics[0].materials[0].texture.is_none());
    let Some(mut r) = renderer() else { return };
    s.camera
        .look_at(Vec3::new(0.0, 0.0, -3.0), Vec3::ZERO, Vec3::Y)
        .unwrap();
    let img = render(&mut r, &s);
    // A frame is drawn: lit geometry in a world without lights is unlit (§2.6), so the
    // untextured cube shows its black prelight (M'·P), opaque over the clear.
    assert_eq!(px(&img, 32, 32), [0, 0, 0, 255]);
}

#[test]
fn unsupported_raster_is_skipped_with_a_warning() {
    // A PS2 (platform 6) native texture: kept raw, not decodable.
    let mut payload = 6u32.to_le_bytes().to_vec();
    payload.extend_from_slice(&[0u8; 64]);
    let (native, _) = NativeTexture::parse(&payload, 0).unwrap();
    let mut d = TexDictionary::new(0, LibraryId::DEFAULT);
    d.textures
        .push(NativeTextureChunk::new(native, LibraryId::DEFAULT));
    let (dict, skipped) = TextureDictionary::from_stream(&d);
    assert_eq!(skipped.len(), 1);
    assert!(dict.textures().is_empty());
    // Through the loader: a warning, and the clump still loads.
    let e = rw_render::load::engine().unwrap();
    let mut w = rw_core::stream::Writer::new();
    d.write(&e, &mut w).unwrap();
    let txd = w.into_bytes();
    let clump = rw_core::sample::cube_clump_bytes(&e).unwrap();
    let s = load_scene(
        &clump,
        &LoadOptions {
            txd: Some(txd),
            ..Default::default()
        },
    )
    .unwrap();
    assert!(
        s.warnings.iter().any(|w| w.contains("cannot be decoded")),
        "{:?}",
        s.warnings
    );
}

#[test]
fn inconsistent_texture_levels_are_an_error() {
    let l = rw_core::native::RgbaImage {
        width: 4,
        height: 4,
        pixels: vec![0; 10],
    };
    assert!(matches!(
        RenderTexture::new("bad", vec![l], false),
        Err(RenderError::Scene(_))
    ));
    assert!(RenderTexture::new("none", vec![], false).is_err());
}

#[test]
fn zero_area_camera_is_an_error() {
    let mut s = canonical_scene();
    s.atomics.push(atomic(
        quad(5.0, 1.0, flags::POSITIONS),
        material(Rgba::WHITE),
    ));
    for vw in [
        Vec2::new(0.0, 1.0),
        Vec2::new(1.0, 0.0),
        Vec2::new(f32::NAN, 1.0),
    ] {
        s.camera.view_window = vw;
        assert!(
            matches!(rw_render::prepare(&s), Err(RenderError::Camera(_))),
            "{vw}"
        );
        if let Some(mut r) = renderer() {
            assert!(matches!(
                r.render(&s, 64, 64, Rgba::WHITE),
                Err(RenderError::Camera(_))
            ));
        }
    }
    s.camera = canonical_camera();
    s.camera.near = 10.0;
    s.camera.far = 1.0;
    assert!(matches!(
        rw_render::prepare(&s),
        Err(RenderError::Camera(_))
    ));
    s.camera = canonical_camera();
    s.camera.ltm.up = Vec3::ZERO;
    s.camera.ltm.right = Vec3::ZERO;
    assert!(matches!(
        rw_render::prepare(&s),
        Err(RenderError::Camera(_))
    ));
}

#[test]
fn nan_vertices_are_dropped_with_a_warning_and_the_rest_drawn() {
    let mut g = quad(5.0, 1.0, flags::POSITIONS);
    g.positions[1] = Vec3::new(f32::NAN, 0.0, 5.0);
    let mut w = Vec::new();
    let tris = [([0, 3, 2], 0), ([0, 2, 1], 0)];
    g.set_triangles(tris, &mut w, "nan quad");
    assert_eq!(g.meshes[0].indices, [0, 3, 2]);
    assert!(w[0].contains("non-finite"), "{w:?}");
    let Some(mut r) = renderer() else { return };
    let mut s = canonical_scene();
    s.atomics.push(atomic(g, material(Rgba::WHITE)));
    let img = render(&mut r, &s);
    // The remaining triangle (top-left, bottom-left, bottom-right) covers the pixel left of
    // and below the centre.
    assert_eq!(px(&img, 28, 36), [255, 255, 255, 255]);
}

#[test]
fn out_of_range_indices_are_dropped_with_a_warning() {
    let mut g = DrawGeometry {
        flags: flags::POSITIONS,
        positions: vec![Vec3::ZERO; 3],
        ..Default::default()
    };
    let mut w = Vec::new();
    g.set_triangles([([0, 1, 7], 0), ([0, 1, 2], 0)], &mut w, "g");
    assert_eq!(g.meshes[0].indices, [0, 1, 2]);
    assert!(w[0].contains("index past"), "{w:?}");
}

#[test]
fn bad_target_sizes_are_errors() {
    let Some(r) = renderer() else { return };
    assert!(matches!(
        r.create_target(0, 64),
        Err(RenderError::TargetSize(..))
    ));
    assert!(matches!(
        r.create_target(64, 0),
        Err(RenderError::TargetSize(..))
    ));
    assert!(matches!(
        r.create_target(1 << 20, 4),
        Err(RenderError::TargetSize(..))
    ));
}

#[test]
fn corrupt_files_are_errors_not_panics() {
    let e = rw_render::load::engine().unwrap();
    let good = rw_core::sample::cube_clump_bytes(&e).unwrap();
    for cut in [0, 4, 12, 40, good.len() / 2, good.len() - 1] {
        assert!(
            load_scene(&good[..cut], &LoadOptions::default()).is_err(),
            "cut {cut}"
        );
    }
    let opts = LoadOptions {
        txd: Some(vec![0x16, 0, 0, 0, 0xFF, 0xFF, 0xFF, 0x7F]),
        ..Default::default()
    };
    assert!(load_scene(&good, &opts).is_err());
    let opts = LoadOptions {
        anim: Some(vec![1, 2, 3]),
        ..Default::default()
    };
    assert!(load_scene(&good, &opts).is_err());
}

#[test]
fn empty_and_unlit_scenes_draw_the_clear_colour() {
    let Some(mut r) = renderer() else { return };
    let s = canonical_scene();
    let img = render(&mut r, &s);
    assert!(img.pixels.chunks_exact(4).all(|p| p == [0, 0, 0, 255]));
}

#[test]
fn wgpu_validation_errors_become_err() {
    let Some(r) = renderer() else { return };
    // MAP_READ with MAP_WRITE is invalid without MAPPABLE_PRIMARY_BUFFERS: a validation error.
    let res = r.gpu.checked(|| {
        let _b = r.gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("invalid"),
            size: 16,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::MAP_WRITE,
            mapped_at_creation: false,
        });
        Ok(())
    });
    assert!(matches!(res, Err(RenderError::Gpu(_))), "{res:?}");
    // And the renderer keeps working afterwards.
    drop(r);
    let Some(mut r) = renderer() else { return };
    let s = canonical_scene();
    assert!(r.render(&s, 8, 8, Rgba::WHITE).is_ok());
}

#[test]
fn material_uv_matrix_transforms_texture_coordinates() {
    use rw_render::material::DrawMaterial;
    use rw_render::texture::SamplerKey;
    use std::sync::Arc;
    let Some(mut r) = renderer() else { return };
    let tex = Arc::new(
        RenderTexture::new(
            "rb",
            vec![rw_core::native::RgbaImage {
                width: 2,
                height: 1,
                pixels: vec![255, 0, 0, 255, 0, 0, 255, 255],
            }],
            false,
        )
        .unwrap(),
    );
    let mut g = quad(5.0, 1.0, flags::POSITIONS | flags::TEXTURED);
    g.uvs = Some(vec![Vec2::new(0.25, 0.5); 4]);
    let mut m = DrawMaterial {
        texture: Some(tex),
        sampler: SamplerKey {
            filter: rw_core::texture::filter::NEAREST,
            address_u: 1,
            address_v: 1,
        },
        ..DrawMaterial::default()
    };
    let mut s = canonical_scene();
    s.atomics.push(atomic(g.clone(), m.clone()));
    assert_eq!(
        px(&render(&mut r, &s), 32, 32),
        [255, 0, 0, 255],
        "identity: red texel"
    );
    // u' = u + 0.5 (the MatFX/UV-animation hook): the blue texel.
    m.uv_matrix = [[1.0, 0.0, 0.5], [0.0, 1.0, 0.0]];
    s.atomics[0].materials[0] = m;
    assert_eq!(px(&render(&mut r, &s), 32, 32), [0, 0, 255, 255]);
}

/// A `.uva` that is not a UV-animation dictionary is a clear error, and so is a non-finite
/// UV-animation time.
#[test]
fn bad_uva_is_an_error() {
    let e = rw_render::load::engine().unwrap();
    let good = rw_core::sample::cube_clump_bytes(&e).unwrap();
    let opts = LoadOptions {
        uva: Some(b"garbage bytes".to_vec()),
        ..Default::default()
    };
    let err = load_scene(&good, &opts).unwrap_err().to_string();
    assert!(err.contains("uva"), "{err}");
    let mut list = rw_core::material::MaterialList::new(rw_core::stream::LibraryId::DEFAULT);
    let mut w = Vec::new();
    assert!(rw_render::load::advance_uv_anims(&mut list, f32::NAN, &mut w).is_err());
}
