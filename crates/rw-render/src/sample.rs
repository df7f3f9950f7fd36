//! The built-in sample scene (`rwkit render --sample`): rw-core's textured cube made into a
//! two-bone skinned clump (RpSkin + RpHAnim built in code), its upper bone swinging with time,
//! a checker texture generated in code and an RpMatFX environment map (a sky generated in
//! code, coefficient 0.5, camera frame), under an ambient and a directional light.

use std::sync::Arc;

use glam::Vec3;
use rw_anim::hanim::{self, Hierarchy};
use rw_anim::skin::{self, pack_indices, MatrixWeights, Skin};
use rw_core::clump::Clump;
use rw_core::frame::FrameId;
use rw_core::matrix::CombineOp;
use rw_core::raster::{Raster, FORMAT_888, FORMAT_AUTOMIPMAP, FORMAT_MIPMAP, TYPE_TEXTURE};
use rw_core::stream::LibraryId;
use rw_core::texture::{filter, Texture};
use rw_core::texture_read::{LoadedTexture, TextureDictionary};

use crate::camera::RenderCamera;
use crate::error::{RenderError, Result};
use crate::light::SceneLight;
use crate::scene::{Scene, TextureSource};
use crate::skin::AnimatedClump;

fn err(e: rw_core::Error) -> RenderError {
    RenderError::Scene(format!("sample: {e}"))
}

/// The sample's env-map coefficient (`RpMatFXMaterialSetEnvMapCoefficient`).
pub const ENV_COEFFICIENT: f32 = 0.5;

/// The skinned cube: root frame, bone 0 at the origin, bone 1 at y = 0.5 (its child); upper
/// vertices weighted 0.75 on bone 1 and 0.25 on bone 0, lower ones on bone 0. Its material
/// has an RpMatFX environment map (`env`, camera frame, [`ENV_COEFFICIENT`]) and the atomic
/// has effects enabled (`RpMatFXAtomicEnableEffects`).
pub fn skinned_cube() -> Result<Clump> {
    let mut c = rw_core::sample::cube_clump().map_err(err)?;
    let root = FrameId(0);
    let b0 = c.frames.create().map_err(err)?;
    let b1 = c.frames.create().map_err(err)?;
    c.frames.add_child(root, b0).map_err(err)?;
    c.frames.add_child(b0, b1).map_err(err)?;
    c.frames
        .translate(b1, Vec3::new(0.0, 0.5, 0.0), CombineOp::Replace)
        .map_err(err)?;
    hanim::frame_set_id(&mut c.frames, b0, 100).map_err(err)?;
    hanim::frame_set_id(&mut c.frames, b1, 101).map_err(err)?;
    let h = Hierarchy::create(2, Some(&[0, 1]), Some(&[100, 101]), 0, 36).map_err(err)?;
    hanim::frame_set_hierarchy(&mut c.frames, b0, Some(h)).map_err(err)?;
    let ltm_root = c.frames.get_ltm(root).map_err(err)?;
    let ibms = [
        skin::inverse_bone_matrix(&c.frames.get_ltm(b0).map_err(err)?, &ltm_root).map_err(err)?,
        skin::inverse_bone_matrix(&c.frames.get_ltm(b1).map_err(err)?, &ltm_root).map_err(err)?,
    ];
    let g = &mut c.geometries_mut()[0];
    // Trilinear filtering over the checker's auto-generated mipmaps, so faces seen at a
    // grazing angle do not shimmer.
    for m in &mut g.materials.materials {
        if let Some(t) = m.texture.as_mut() {
            t.filter_addressing =
                (t.filter_addressing & !0xFF) | u32::from(filter::LINEAR_MIP_LINEAR);
        }
    }
    for m in &mut g.materials.materials {
        rw_fx::matfx::material_set_effects(m, rw_fx::matfx::Effects::EnvMap);
        let mut env = Texture::new("env", LibraryId::DEFAULT);
        env.filter_addressing = (env.filter_addressing & !0xFF) | u32::from(filter::LINEAR);
        rw_fx::matfx::material_setup_env_map(m, env, None, false, ENV_COEFFICIENT).map_err(err)?;
    }
    let verts = g.morph_targets[0].vertices.clone();
    let (w, idx): (Vec<MatrixWeights>, Vec<u32>) = verts
        .iter()
        .map(|v| {
            if v.y > 0.0 {
                (
                    MatrixWeights::new([0.75, 0.25, 0.0, 0.0]),
                    pack_indices(1, 0, 0, 0),
                )
            } else {
                (
                    MatrixWeights::new([1.0, 0.0, 0.0, 0.0]),
                    pack_indices(0, 0, 0, 0),
                )
            }
        })
        .unzip();
    let s = Skin::create(verts.len(), 2, &w, &idx, &ibms).map_err(err)?;
    skin::geometry_set_skin(g, Some(s)).map_err(err)?;
    for a in &mut c.atomics {
        rw_fx::matfx::atomic_enable_effects(a);
    }
    Ok(c)
}

/// A 64 × 64 checker of two colours in 8 × 8 squares, named `cube` (the sample's material
/// texture), in a dictionary.
pub fn checker_dictionary() -> Result<TextureDictionary> {
    let mut r = Raster::create(
        64,
        64,
        32,
        u32::from(TYPE_TEXTURE) | FORMAT_888 | FORMAT_MIPMAP | FORMAT_AUTOMIPMAP,
    )
    .map_err(err)?;
    let l = r.lock_mut(0).map_err(err)?;
    for (i, p) in l.pixels.chunks_exact_mut(4).enumerate() {
        let (x, y) = (i % 64, i / 64);
        let on = ((x / 8) + (y / 8)) % 2 == 0;
        p.copy_from_slice(if on {
            &[230, 180, 40, 255]
        } else {
            &[40, 90, 200, 255]
        });
    }
    let mut d = TextureDictionary::new();
    d.add_texture(Arc::new(LoadedTexture {
        name: "cube".into(),
        mask: String::new(),
        filter_addressing: 0x1106,
        raster: r,
    }));
    d.add_texture(Arc::new(env_texture()?));
    Ok(d)
}

/// The sample's 32 × 32 environment map `env`: a sky from deep blue (top) to white at the
/// horizon (v = ½), brown ground below, and a white sun disc up and to the left.
pub fn env_texture() -> Result<LoadedTexture> {
    let mut r = Raster::create(32, 32, 32, u32::from(TYPE_TEXTURE) | FORMAT_888).map_err(err)?;
    let l = r.lock_mut(0).map_err(err)?;
    let lerp = |a: [f32; 3], b: [f32; 3], t: f32| -> [u8; 3] {
        [0, 1, 2].map(|i| (a[i] + (b[i] - a[i]) * t).round() as u8)
    };
    for (i, p) in l.pixels.chunks_exact_mut(4).enumerate() {
        let (x, y) = ((i % 32) as f32 + 0.5, (i / 32) as f32 + 0.5);
        let v = y / 32.0;
        let mut c = if v < 0.5 {
            lerp([30.0, 70.0, 170.0], [235.0, 240.0, 255.0], v * 2.0)
        } else {
            lerp([150.0, 110.0, 70.0], [60.0, 40.0, 25.0], (v - 0.5) * 2.0)
        };
        if (x - 10.0).powi(2) + (y - 9.0).powi(2) < 12.0 {
            c = [255, 250, 220];
        }
        p.copy_from_slice(&[c[0], c[1], c[2], 255]);
    }
    Ok(LoadedTexture {
        name: "env".into(),
        mask: String::new(),
        filter_addressing: 0x1102,
        raster: r,
    })
}

/// The sample's animation: bone 1 swings ±40° about z with a 2-second period.
pub fn pose_sample(clump: &mut AnimatedClump, time: f32) -> Result<()> {
    let b1 = FrameId(2);
    let angle = 40.0 * (time * std::f32::consts::PI).sin();
    let f = &mut clump.clump.frames;
    f.translate(b1, Vec3::new(0.0, 0.5, 0.0), CombineOp::Replace)
        .map_err(err)?;
    f.rotate(b1, Vec3::Z, angle, CombineOp::Preconcat)
        .map_err(err)?;
    clump.update()
}

/// The sample scene at `time` seconds on a `width × height` raster: the skinned cube seen
/// from the front-right, above, with ambient 0.3 and a white directional light.
pub fn sample_scene(time: f32, width: u32, height: u32) -> Result<Scene> {
    Ok(sample_animated(time, width, height)?.1)
}

/// [`sample_scene`] with the clump kept for posing later frames ([`pose_sample`] then
/// [`AnimatedClump::refresh_scene`] at atomic 0).
pub fn sample_animated(time: f32, width: u32, height: u32) -> Result<(AnimatedClump, Scene)> {
    let mut clump = AnimatedClump::new(skinned_cube()?)?;
    pose_sample(&mut clump, time)?;
    let mut textures = TextureSource::default();
    textures.reader.current = Some(checker_dictionary()?);
    let mut cam = RenderCamera::default();
    cam.set_horizontal_fov(45.0, width, height);
    cam.look_at(Vec3::new(2.2, 1.9, 3.4), Vec3::new(0.0, 0.2, 0.0), Vec3::Y)?;
    cam.near = 0.5;
    cam.far = 20.0;
    let mut scene = Scene::new(cam);
    clump.add_to_scene(&mut scene, &mut textures, true);
    scene.lights = vec![
        SceneLight::ambient(Vec3::splat(0.3)),
        SceneLight::directional(Vec3::new(-0.5, -0.8, -0.6), Vec3::splat(0.9)),
    ];
    Ok((clump, scene))
}
