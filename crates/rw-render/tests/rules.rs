//! Spec rendering rules beyond the §10 list, one test per rule, named after its section.

mod common;

use common::*;
use glam::Vec3;
use rw_core::geometry::flags;
use rw_core::light::kind;
use rw_core::types::Rgba;
use rw_render::light::{lights_for_atomic, SceneLight};
use rw_render::state::{LightingModel, ShadeMode};

const LIT: u32 = flags::POSITIONS | flags::NORMALS | flags::LIGHT;

#[test]
fn s2_7_directionals_first_then_locals_most_recent_first_capped() {
    let sphere = rw_core::types::Sphere {
        center: Vec3::ZERO,
        radius: 1.0,
    };
    let mut lights = Vec::new();
    for i in 0..6 {
        lights.push(SceneLight::point(Vec3::ZERO, 2.0 + i as f32, Vec3::ONE));
        lights.push(SceneLight::directional(Vec3::Z, Vec3::splat(i as f32)));
    }
    lights.push(SceneLight::ambient(Vec3::splat(0.1)));
    lights.push(SceneLight::ambient(Vec3::splat(0.2)));
    let l = lights_for_atomic(&lights, &sphere, true, true, 8);
    assert_eq!(l.lights.len(), 8);
    // Six directionals, most recently added first, then the two most recent points.
    let kinds: Vec<u16> = l.lights.iter().map(|x| x.light_type).collect();
    assert_eq!(kinds, [1, 1, 1, 1, 1, 1, kind::POINT, kind::POINT]);
    assert_eq!(l.lights[0].color, Vec3::splat(5.0));
    assert_eq!(l.lights[5].color, Vec3::ZERO);
    assert_eq!(l.lights[6].radius, 7.0);
    assert_eq!(l.lights[7].radius, 6.0);
    assert!(
        (l.ambient - Vec3::splat(0.3)).length() < 1e-6,
        "ambients are summed, unlimited"
    );
}

#[test]
fn s2_2_zero_or_negative_radius_contributes_nothing() {
    let Some(mut r) = renderer() else { return };
    let scene = |radius: f32| {
        let mut s = canonical_scene();
        s.atomics
            .push(atomic(tri_circle(1.5, 5.0, LIT), material(Rgba::WHITE)));
        // Inside the atomic's sphere, so it is in the draw's list whatever its radius; a
        // black ambient keeps lighting on.
        s.lights = vec![
            SceneLight::ambient(Vec3::ZERO),
            SceneLight::point(Vec3::new(0.0, 0.0, 4.5), radius, Vec3::ONE),
        ];
        s
    };
    // Radius 10 lights it: λ = (0.5/√2.5)·(1 − √2.5/10) = 0.266 → 68.
    let c = px(&render(&mut r, &scene(10.0)), 32, 32);
    assert!(c[0].abs_diff(68) <= 1, "{c:?}");
    for radius in [0.0, -5.0] {
        let s = scene(radius);
        if radius == 0.0 {
            // In the list (the sphere test passes), so the shader's r <= 0 rule zeroes it.
            let n = rw_render::prepare(&s).unwrap().draws[0].lights.lights.len();
            assert_eq!(n, 1);
        }
        assert_eq!(
            px(&render(&mut r, &s), 32, 32),
            [0, 0, 0, 255],
            "radius {radius}"
        );
    }
}

#[test]
fn s2_4_opengl_fixed_function_has_no_range_cut() {
    let Some(mut r) = renderer() else { return };
    // d = 2.5 beyond radius 2.4: 0.8 / (1 + 5·(2.5/2.4)²) = 0.1242 → 32 (Reference: 0).
    let mut s = canonical_scene();
    s.atomics
        .push(atomic(tri_circle(1.5, 5.0, LIT), material(Rgba::WHITE)));
    s.lights = vec![SceneLight::point(Vec3::new(0.0, 0.0, 3.0), 2.4, Vec3::ONE)];
    s.lighting = LightingModel::OpenGlFixedFunction;
    let c = px(&render(&mut r, &s), 32, 32);
    assert!(c[0].abs_diff(32) <= 1, "{c:?}");
}

#[test]
fn s3_5_vertex_alpha_is_judged_per_mesh_range() {
    let mut g = quad(5.0, 1.0, flags::POSITIONS | flags::PRELIT);
    g.positions.extend_from_slice(&g.positions.clone());
    let mut c = vec![Rgba::WHITE; 8];
    c[5] = Rgba::new(255, 255, 255, 10);
    g.prelit = Some(c);
    g.set_triangles(
        [
            ([0, 3, 2], 0),
            ([0, 2, 1], 0),
            ([4, 7, 6], 1),
            ([4, 6, 5], 1),
        ],
        &mut Vec::new(),
        "two meshes",
    );
    assert!(!g.vertex_alpha(&g.meshes[0]));
    assert!(g.vertex_alpha(&g.meshes[1]));
}

#[test]
fn s4_6_z_test_off_draws_behind() {
    let Some(mut r) = renderer() else { return };
    let scene = |z_test: bool| {
        let mut s = canonical_scene();
        s.state.z_test = z_test;
        s.atomics.push(atomic(
            quad(5.0, 1.0, flags::POSITIONS | flags::MODULATE_MATERIAL_COLOR),
            material(Rgba::new(0, 255, 0, 255)),
        ));
        s.atomics.push(atomic(
            quad(10.0, 3.0, flags::POSITIONS | flags::MODULATE_MATERIAL_COLOR),
            material(Rgba::new(255, 0, 0, 255)),
        ));
        s
    };
    assert_eq!(px(&render(&mut r, &scene(true)), 32, 32), [0, 255, 0, 255]);
    assert_eq!(px(&render(&mut r, &scene(false)), 32, 32), [255, 0, 0, 255]);
}

#[test]
fn s4_8_flat_shading_uses_the_first_vertex() {
    let Some(mut r) = renderer() else { return };
    let mut g = quad(5.0, 1.0, flags::POSITIONS | flags::PRELIT);
    g.prelit = Some(vec![
        Rgba::new(255, 0, 0, 255),
        Rgba::new(0, 255, 0, 255),
        Rgba::new(0, 0, 255, 255),
        Rgba::new(0, 255, 0, 255),
    ]);
    let mut s = canonical_scene();
    s.state.shade = ShadeMode::Flat;
    s.atomics.push(atomic(g, material(Rgba::WHITE)));
    let img = render(&mut r, &s);
    // Both triangles start at vertex 0 (red): the whole quad is red.
    for (x, y) in [(28, 36), (36, 28), (32, 32)] {
        assert_eq!(px(&img, x, y), [255, 0, 0, 255], "({x}, {y})");
    }
    s.state.shade = ShadeMode::Gouraud;
    let img = render(&mut r, &s);
    assert_ne!(px(&img, 36, 28), [255, 0, 0, 255], "Gouraud interpolates");
}
