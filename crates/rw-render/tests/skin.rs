//! Skinned atomics (task step 2): the CPU poses and skins, the renderer draws what it computed.

use glam::Vec3;
use rw_render::sample::{checker_dictionary, pose_sample, skinned_cube};
use rw_render::skin::AnimatedClump;
use rw_render::{RenderCamera, Scene, TextureSource};

fn scene_at(ac: &mut AnimatedClump, t: f32) -> Scene {
    pose_sample(ac, t).unwrap();
    let mut s = Scene::new(RenderCamera::default());
    let mut tx = TextureSource::default();
    tx.reader.current = Some(checker_dictionary().unwrap());
    ac.add_to_scene(&mut s, &mut tx, true);
    s
}

#[test]
fn bind_pose_skinning_gives_the_model_back() {
    let mut ac = AnimatedClump::new(skinned_cube().unwrap()).unwrap();
    let s = scene_at(&mut ac, 0.0);
    let bind = rw_core::sample::cube_clump().unwrap();
    let want = &bind.geometries()[0].morph_targets[0].vertices;
    for (p, q) in s.atomics[0].geometry.positions.iter().zip(want) {
        assert!((*p - *q).length() < 1e-5, "{p} vs {q}");
    }
}

#[test]
fn posed_skinning_moves_only_the_weighted_vertices() {
    let mut ac = AnimatedClump::new(skinned_cube().unwrap()).unwrap();
    // t = 0.5: bone 1 rotated 40° about z at y = 0.5.
    let s = scene_at(&mut ac, 0.5);
    let bind = rw_core::sample::cube_clump().unwrap();
    let want = &bind.geometries()[0].morph_targets[0].vertices;
    let (c, sn) = (40f32.to_radians().cos(), 40f32.to_radians().sin());
    for (p, q) in s.atomics[0].geometry.positions.iter().zip(want) {
        if q.y < 0.0 {
            assert!((*p - *q).length() < 1e-5, "lower vertex {q} moved to {p}");
        } else {
            // 0.75 × (rotated about (0, 0.5, 0)) + 0.25 × unmoved, by hand.
            let l = *q - Vec3::new(0.0, 0.5, 0.0);
            let rot =
                Vec3::new(l.x * c - l.y * sn, l.x * sn + l.y * c, l.z) + Vec3::new(0.0, 0.5, 0.0);
            let expect = 0.75 * rot + 0.25 * *q;
            assert!(
                (*p - expect).length() < 1e-4,
                "upper vertex {q}: {p} vs {expect}"
            );
        }
    }
}

#[test]
fn refresh_scene_matches_a_rebuilt_scene() {
    let mut ac = AnimatedClump::new(skinned_cube().unwrap()).unwrap();
    let mut s = scene_at(&mut ac, 0.0);
    pose_sample(&mut ac, 0.7).unwrap();
    ac.refresh_scene(&mut s, 0).unwrap();
    let mut ac2 = AnimatedClump::new(skinned_cube().unwrap()).unwrap();
    let fresh = scene_at(&mut ac2, 0.7);
    assert_eq!(s.atomics[0].geometry, fresh.atomics[0].geometry);
    assert_eq!(s.atomics[0].ltm, fresh.atomics[0].ltm);
    assert!(ac
        .refresh_scene(&mut Scene::new(RenderCamera::default()), 0)
        .is_err());
}
