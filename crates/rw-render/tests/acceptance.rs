//! The acceptance tests of spec rendering §10, one test per item, named after it. GPU tests
//! render headless (lavapipe in CI) and check pixels against values computed by hand from the
//! spec's equations (tolerance ±1/255 unless stated).

mod common;

use std::sync::Arc;

use common::*;
use glam::{Vec2, Vec3};
use rw_core::frustum::{CameraProjection, FrustumTest, PLANE_FAR, PLANE_NEAR, PLANE_RIGHT};
use rw_core::geometry::flags;
use rw_core::light::{LIGHT_ATOMICS, LIGHT_WORLD};
use rw_core::native::RgbaImage;
use rw_core::texture::{address, filter};
use rw_core::types::{BBox, Rgba, Sphere};
use rw_render::light::SceneLight;
use rw_render::material::DrawMaterial;
use rw_render::scene::{Bsp, DrawGeometry, DrawSector, DrawWorld, Source};
use rw_render::state::{
    blend, AlphaTest, ColourOrder, FogType, LightingModel, OrderMode, WorldRenderOrder,
};
use rw_render::texture::{RenderTexture, SamplerKey};
use rw_render::{prepare, CLEAR_IMAGE, CLEAR_Z};

const LIT: u32 = flags::POSITIONS | flags::NORMALS | flags::LIGHT;

fn close(a: f32, b: f32, eps: f32) -> bool {
    (a - b).abs() <= eps
}

// ---------------------------------------------------------------------------------------
// Camera (CPU matrix tests)

#[test]
fn t01_projection_of_points() {
    let mut c = canonical_camera();
    c.view_window = Vec2::new(1.0, 0.75);
    for (p, want) in [
        (Vec3::new(1.0, 0.0, 1.0), Vec2::new(0.0, 24.0)),
        (Vec3::new(-0.5, 0.0, 1.0), Vec2::new(48.0, 24.0)),
        (Vec3::new(0.0, 0.75, 1.0), Vec2::new(32.0, 0.0)),
        (Vec3::new(0.0, 0.0, 1.0), Vec2::new(32.0, 24.0)),
    ] {
        let (d, _) = c.device_point(p, 64, 48).unwrap();
        assert!(d.abs_diff_eq(want, 1e-4), "{p} → {d}, expected {want}");
        // RW's own mapping (§1.4) agrees.
        let s = c.rw_screen_point(p).unwrap();
        assert!((s * Vec2::new(64.0, 48.0)).abs_diff_eq(want, 1e-4));
    }
}

#[test]
fn t02_depth_value() {
    let mut c = canonical_camera();
    c.near = 1.0;
    c.far = 100.0;
    let d = |z: f32| c.device_point(Vec3::new(0.0, 0.0, z), 64, 64).unwrap().1;
    assert!(
        close(d(10.0), 100.0 * 9.0 / (99.0 * 10.0), 1e-6),
        "{}",
        d(10.0)
    );
    assert!(close(d(1.0), 0.0, 1e-6));
    assert!(close(d(100.0), 1.0, 1e-6));
}

#[test]
fn t03_view_offset() {
    let mut c = canonical_camera();
    c.view_offset = Vec2::new(0.5, 0.0);
    let x = |z: f32| {
        c.device_point(Vec3::new(0.0, 0.0, z), 100, 100)
            .unwrap()
            .0
            .x
    };
    assert!(close(x(1.0), 50.0, 1e-4), "{}", x(1.0));
    assert!(close(x(2.0), 62.5, 1e-4), "{}", x(2.0));
    // Near corner 0 = P + c + n·(W0 − c), c = (−0.5, 0, 0), W0 = A + wR + hU.
    let cc = Vec3::new(-0.5, 0.0, 0.0);
    let w0 = Vec3::new(1.0, 1.0, 1.0);
    let want = cc + c.near * (w0 - cc);
    let got = c.frustum_corners()[0];
    assert!(got.abs_diff_eq(want, 1e-5), "{got} vs {want}");
}

#[test]
fn t04_parallel_projection() {
    let mut c = canonical_camera();
    c.projection = CameraProjection::Parallel;
    c.view_window = Vec2::new(2.0, 2.0);
    c.near = 1.0;
    c.far = 11.0;
    for z in [2.0, 7.0, 10.0] {
        let (d, _) = c.device_point(Vec3::new(2.0, 0.0, z), 64, 64).unwrap();
        assert!(close(d.x, 0.0, 1e-4), "z {z}: x {}", d.x);
    }
    let (_, depth) = c.device_point(Vec3::new(0.0, 0.0, 6.0), 64, 64).unwrap();
    assert!(close(depth, 0.5, 1e-6));
    // A model's image size does not change with distance (GPU).
    let Some(mut r) = renderer() else { return };
    let width_at = |r: &mut rw_render::Renderer, z: f32| {
        let mut s = canonical_scene();
        s.camera = c;
        s.atomics.push(atomic(
            quad(z, 1.0, flags::POSITIONS),
            material(Rgba::WHITE),
        ));
        let img = render(r, &s);
        (0..64).filter(|&x| px(&img, x, 32)[0] == 255).count()
    };
    let (a, b) = (width_at(&mut r, 3.0), width_at(&mut r, 9.0));
    // Half-size 1 of a window half-width 2 on 64 pixels: 32 pixels wide at any depth.
    assert_eq!(a, 32);
    assert_eq!(b, 32);
}

#[test]
fn t05_anamorphic() {
    let Some(mut r) = renderer() else { return };
    let mut s = canonical_scene();
    s.camera.view_window = Vec2::new(1.0, 0.5);
    // The sphere's silhouette: a 64-gon disc of radius 0.5 at z = 5.
    let n = 64;
    let mut pos = vec![Vec3::new(0.0, 0.0, 5.0)];
    for i in 0..n {
        let t = i as f32 / n as f32 * std::f32::consts::TAU;
        pos.push(Vec3::new(0.5 * t.cos(), 0.5 * t.sin(), 5.0));
    }
    let mut g = DrawGeometry {
        flags: flags::POSITIONS,
        positions: pos,
        ..Default::default()
    };
    g.set_triangles(
        (0..n).map(|i| ([0, 1 + i, 1 + (i + 1) % n], 0)),
        &mut Vec::new(),
        "disc",
    );
    s.atomics.push(atomic(g, material(Rgba::WHITE)));
    let img = render(&mut r, &s);
    let h = (0..64).filter(|&x| px(&img, x, 32)[0] == 255).count() as f32;
    let v = (0..64).filter(|&y| px(&img, 32, y)[0] == 255).count() as f32;
    assert!((h - 6.4).abs() <= 1.0, "horizontal span {h}");
    assert!((v - 12.8).abs() <= 1.0, "vertical span {v}");
}

#[test]
fn t06_frustum_planes() {
    let c = canonical_camera();
    let p = c.frustum_planes().unwrap();
    assert!(p[PLANE_FAR].normal.abs_diff_eq(Vec3::Z, 1e-6));
    assert!(close(p[PLANE_FAR].distance, 100.0, 1e-4));
    assert!(p[PLANE_NEAR].normal.abs_diff_eq(-Vec3::Z, 1e-6));
    assert!(close(p[PLANE_NEAR].distance, -0.1, 1e-5));
    for pl in &p {
        assert!(pl.signed_distance(Vec3::new(0.0, 0.0, 50.0)) < 0.0);
    }
    // Plane 2 is on the image-right side: negative right (+X) component.
    assert!(p[PLANE_RIGHT].normal.x < 0.0);
}

#[test]
fn t07_sphere_test() {
    let c = canonical_camera();
    let t = |z: f32| {
        c.test_sphere(&Sphere {
            center: Vec3::new(0.0, 0.0, z),
            radius: 1.0,
        })
    };
    assert_eq!(t(50.0), FrustumTest::Inside);
    assert_eq!(t(100.5), FrustumTest::Boundary);
    assert_eq!(t(102.0), FrustumTest::Outside);
    assert_eq!(t(-5.0), FrustumTest::Outside);
}

#[test]
fn t08_clear() {
    let Some(mut r) = renderer() else { return };
    let t = r.create_target(64, 64).unwrap();
    let col = Rgba::new(10, 20, 30, 40);
    r.clear(&t, col, CLEAR_IMAGE | CLEAR_Z, None).unwrap();
    let img = r.read_color(&t).unwrap();
    assert!(img.pixels.chunks_exact(4).all(|p| p == [10, 20, 30, 40]));
    assert!(r.read_depth(&t).unwrap().iter().all(|&d| d == 1.0));
    // IMAGE only: depth keeps its previous value (a quad drew depth < 1 at the centre).
    let mut s = canonical_scene();
    s.atomics.push(atomic(
        quad(5.0, 1.0, flags::POSITIONS),
        material(Rgba::WHITE),
    ));
    r.draw(&s, &t).unwrap();
    let before = r.read_depth(&t).unwrap()[32 * 64 + 32];
    assert!(before < 1.0);
    r.clear(&t, Rgba::new(1, 2, 3, 4), CLEAR_IMAGE, None)
        .unwrap();
    assert_eq!(r.read_depth(&t).unwrap()[32 * 64 + 32], before);
    assert_eq!(px(&r.read_color(&t).unwrap(), 32, 32), [1, 2, 3, 4]);
    // A 32×32 sub-raster at (16, 16): only that rectangle changes.
    r.clear(&t, col, CLEAR_IMAGE | CLEAR_Z, None).unwrap();
    r.clear(
        &t,
        Rgba::new(200, 0, 0, 255),
        CLEAR_IMAGE,
        Some((16, 16, 32, 32)),
    )
    .unwrap();
    let img = r.read_color(&t).unwrap();
    for (x, y) in [(16, 16), (47, 47), (32, 32)] {
        assert_eq!(px(&img, x, y), [200, 0, 0, 255]);
    }
    for (x, y) in [(15, 16), (48, 47), (0, 0), (16, 48)] {
        assert_eq!(px(&img, x, y), [10, 20, 30, 40]);
    }
}

fn cull_triangle(reverse: bool) -> DrawGeometry {
    let mut g = DrawGeometry {
        flags: flags::POSITIONS,
        positions: vec![
            Vec3::new(1.0, -1.0, 5.0),
            Vec3::new(-1.0, -1.0, 5.0),
            Vec3::new(-1.0, 1.0, 5.0),
        ],
        ..Default::default()
    };
    let t = if reverse { [2, 1, 0] } else { [0, 1, 2] };
    g.set_triangles([(t, 0)], &mut Vec::new(), "tri");
    g
}

#[test]
fn t09_culling() {
    use rw_render::state::CullMode;
    let Some(mut r) = renderer() else { return };
    let drawn = |r: &mut rw_render::Renderer, reverse: bool, cull: CullMode| {
        let mut s = canonical_scene();
        s.state.cull = cull;
        s.atomics
            .push(atomic(cull_triangle(reverse), material(Rgba::WHITE)));
        px(&render(r, &s), 36, 36)[0] == 255
    };
    assert!(drawn(&mut r, false, CullMode::Back));
    assert!(!drawn(&mut r, false, CullMode::Front));
    assert!(!drawn(&mut r, true, CullMode::Back));
    assert!(drawn(&mut r, true, CullMode::Front));
    assert!(drawn(&mut r, false, CullMode::None));
    assert!(drawn(&mut r, true, CullMode::None));
}

// ---------------------------------------------------------------------------------------
// Lighting

fn lit_scene(g: DrawGeometry, m: DrawMaterial, lights: Vec<SceneLight>) -> rw_render::Scene {
    let mut s = canonical_scene();
    s.atomics.push(atomic(g, m));
    s.lights = lights;
    s
}

fn centre(r: &mut rw_render::Renderer, s: &rw_render::Scene) -> [u8; 4] {
    px(&render(r, s), 32, 32)
}

#[test]
fn t10_directional() {
    let Some(mut r) = renderer() else { return };
    let l = SceneLight::directional(Vec3::Z, Vec3::new(1.0, 0.5, 0.25));
    let s = lit_scene(quad(5.0, 1.0, LIT), material(Rgba::WHITE), vec![l]);
    assert_centre(&render(&mut r, &s), [255, 128, 64, 255], 1, "kd 1");
    let mut m = material(Rgba::WHITE);
    m.surface.diffuse = 0.5;
    let s = lit_scene(quad(5.0, 1.0, LIT), m, vec![l]);
    assert_centre(&render(&mut r, &s), [128, 64, 32, 255], 1, "kd 0.5");
}

#[test]
fn t11_directional_from_behind() {
    let Some(mut r) = renderer() else { return };
    let l = SceneLight::directional(-Vec3::Z, Vec3::new(1.0, 0.5, 0.25));
    let s = lit_scene(quad(5.0, 1.0, LIT), material(Rgba::WHITE), vec![l]);
    assert_eq!(centre(&mut r, &s), [0, 0, 0, 255]);
}

#[test]
fn t12_ambient() {
    let Some(mut r) = renderer() else { return };
    let mut m = material(Rgba::WHITE);
    m.surface.ambient = 0.5;
    let s = lit_scene(
        quad(5.0, 1.0, LIT),
        m.clone(),
        vec![SceneLight::ambient(Vec3::splat(0.4))],
    );
    assert_centre(&render(&mut r, &s), [51, 51, 51, 255], 1, "one ambient");
    let s = lit_scene(
        quad(5.0, 1.0, LIT),
        m,
        vec![
            SceneLight::ambient(Vec3::splat(0.2)),
            SceneLight::ambient(Vec3::splat(0.3)),
        ],
    );
    // (0.2 + 0.3) · 0.5 = 0.25 → 63.75.
    assert_centre(
        &render(&mut r, &s),
        [64, 64, 64, 255],
        1,
        "two ambients sum",
    );
}

fn point_scene(radius: f32, model: LightingModel) -> rw_render::Scene {
    let mut s = lit_scene(
        tri_circle(1.5, 5.0, LIT),
        material(Rgba::WHITE),
        vec![SceneLight::point(
            Vec3::new(0.0, 0.0, 3.0),
            radius,
            Vec3::ONE,
        )],
    );
    s.lighting = model;
    s
}

#[test]
fn t13_point_light_at_half_radius() {
    let Some(mut r) = renderer() else { return };
    // d = 2.5 = r/2: falloff 0.5, Lambert 0.8 → 0.4 → 102.
    let c = centre(&mut r, &point_scene(5.0, LightingModel::Reference));
    assert!(c[0].abs_diff(102) <= 1, "{c:?}");
    // D3D fixed function: 0.8 / (1 + 1.25) = 0.3556 → 91.
    let c = centre(&mut r, &point_scene(5.0, LightingModel::D3dFixedFunction));
    assert!(c[0].abs_diff(91) <= 1, "{c:?}");
}

#[test]
fn t14_point_light_at_and_beyond_radius() {
    let Some(mut r) = renderer() else { return };
    assert_eq!(
        centre(&mut r, &point_scene(2.5, LightingModel::Reference))[0],
        0
    );
    // 0.8 / (1 + 5·(2.5/2.6)²) = 0.1421 → 36; Reference 0.8·(1 − 2.5/2.6) = 0.0308 → 8.
    let c = centre(&mut r, &point_scene(2.6, LightingModel::D3dFixedFunction));
    assert!(c[0].abs_diff(36) <= 1, "{c:?}");
    let c = centre(&mut r, &point_scene(2.6, LightingModel::Reference));
    assert!(c[0].abs_diff(8) <= 1, "{c:?}");
    for m in [LightingModel::Reference, LightingModel::D3dFixedFunction] {
        assert_eq!(centre(&mut r, &point_scene(2.4, m))[0], 0, "{m:?}");
    }
}

fn spot_scene(cone_deg: f32, soft: bool) -> rw_render::Scene {
    lit_scene(
        tri_circle(1.5, 5.0, LIT),
        material(Rgba::WHITE),
        vec![SceneLight::spot(
            Vec3::new(0.0, 0.0, 3.0),
            Vec3::Z,
            25.0,
            cone_deg.to_radians(),
            soft,
            Vec3::ONE,
        )],
    )
}

#[test]
fn t15_spot_and_soft_spot() {
    let Some(mut r) = renderer() else { return };
    // atten 0.9, Lambert 0.8, cos α 0.8.
    let c = centre(&mut r, &spot_scene(60.0, false));
    assert!(c[0].abs_diff(184) <= 1, "hard 60°: {c:?}");
    // S = (0.8 − 0.5)/(1 − 0.5) = 0.6 → 0.432 → 110.
    let c = centre(&mut r, &spot_scene(60.0, true));
    assert!(c[0].abs_diff(110) <= 1, "soft 60°: {c:?}");
    assert_eq!(centre(&mut r, &spot_scene(30.0, false))[0], 0);
    assert_eq!(centre(&mut r, &spot_scene(30.0, true))[0], 0);
}

fn prelit(mut g: DrawGeometry, c: Rgba) -> DrawGeometry {
    g.flags |= flags::PRELIT;
    g.prelit = Some(vec![c; g.positions.len()]);
    g
}

#[test]
fn t16_clamp_and_order() {
    let Some(mut r) = renderer() else { return };
    let g = |modulate: bool| {
        let f = LIT
            | if modulate {
                flags::MODULATE_MATERIAL_COLOR
            } else {
                0
            };
        prelit(quad(5.0, 1.0, f), Rgba::new(153, 153, 153, 255))
    };
    let light = vec![SceneLight::directional(Vec3::Z, Vec3::splat(0.6))];
    let m = material(Rgba::new(128, 128, 128, 255));
    let s = lit_scene(g(true), m.clone(), light.clone());
    // sat(0.502 · 1.2) = 0.602 → 154.
    assert_centre(&render(&mut r, &s), [154, 154, 154, 255], 1, "PC order");
    let mut s2 = s.clone();
    s2.colour_order = ColourOrder::Ps2;
    assert_centre(&render(&mut r, &s2), [128, 128, 128, 255], 1, "PS2 order");
    let s3 = lit_scene(g(false), m, light);
    assert_centre(
        &render(&mut r, &s3),
        [255, 255, 255, 255],
        1,
        "without MODULATE",
    );
}

#[test]
fn t17_modulate_off() {
    let Some(mut r) = renderer() else { return };
    let red = material(Rgba::new(255, 0, 0, 255));
    let l = vec![SceneLight::directional(Vec3::Z, Vec3::ONE)];
    let s = lit_scene(quad(5.0, 1.0, LIT), red.clone(), l.clone());
    assert_eq!(centre(&mut r, &s), [255, 255, 255, 255]);
    let s = lit_scene(quad(5.0, 1.0, LIT | flags::MODULATE_MATERIAL_COLOR), red, l);
    assert_eq!(centre(&mut r, &s), [255, 0, 0, 255]);
}

#[test]
fn t18_lighting_disabled() {
    let Some(mut r) = renderer() else { return };
    let s = lit_scene(quad(5.0, 1.0, LIT), material(Rgba::WHITE), vec![]);
    assert_eq!(
        centre(&mut r, &s),
        [255, 255, 255, 255],
        "no lights: full-bright"
    );
    let s = lit_scene(
        quad(5.0, 1.0, LIT),
        material(Rgba::WHITE),
        vec![SceneLight::ambient(Vec3::ZERO)],
    );
    assert_eq!(centre(&mut r, &s), [0, 0, 0, 255], "black ambient");
    let g = prelit(
        quad(5.0, 1.0, flags::POSITIONS | flags::NORMALS),
        Rgba::new(64, 128, 192, 255),
    );
    let s = lit_scene(
        g,
        material(Rgba::WHITE),
        vec![SceneLight::directional(Vec3::Z, Vec3::ONE)],
    );
    assert_eq!(
        centre(&mut r, &s),
        [64, 128, 192, 255],
        "LIGHT clear: the prelight"
    );
}

/// A world of one sector holding `g` (world flags = `g.flags`).
fn one_sector_world(g: DrawGeometry) -> DrawWorld {
    let bbox = BBox::calculate(&g.positions).unwrap();
    DrawWorld {
        flags: g.flags,
        materials: vec![material(Rgba::WHITE)],
        sectors: vec![DrawSector {
            geometry: g,
            bbox,
            enabled: true,
            matfx: false,
        }],
        bsp: Bsp::Leaf(0),
        render_order: WorldRenderOrder::BackToFront,
    }
}

#[test]
fn t19_light_flags() {
    let Some(mut r) = renderer() else { return };
    for (flag, atomic_px, sector_px) in [(LIGHT_WORLD, 255u8, 128u8), (LIGHT_ATOMICS, 128, 255)] {
        let mut l = SceneLight::directional(Vec3::Z, Vec3::splat(0.5));
        l.flags = flag;
        // The atomic.
        let s = lit_scene(quad(5.0, 1.0, LIT), material(Rgba::WHITE), vec![l]);
        assert!(
            centre(&mut r, &s)[0].abs_diff(atomic_px) <= 1,
            "atomic, flags {flag}"
        );
        // A world sector with the same quad.
        let mut s = canonical_scene();
        s.world = Some(one_sector_world(quad(5.0, 1.0, LIT)));
        s.lights = vec![l];
        assert!(
            centre(&mut r, &s)[0].abs_diff(sector_px) <= 1,
            "sector, flags {flag}"
        );
    }
}

#[test]
fn t20_local_light_scoping() {
    // The atomic: a quad whose world bounding sphere is centred at (0, 0, 5), radius √2.
    let reach = |dist: f32, in_world: bool| {
        let mut a = atomic(quad(5.0, 1.0, LIT), material(Rgba::WHITE));
        a.in_world = in_world;
        let sphere = a.world_bounding_sphere();
        let mut s = canonical_scene();
        s.atomics.push(a);
        // Light radius 1; the gap to the sphere surface decides.
        let light_pos = sphere.center + Vec3::new(0.0, dist + sphere.radius - 1.0, 0.0);
        s.lights = vec![
            SceneLight::point(light_pos, 1.0, Vec3::ONE),
            SceneLight::ambient(Vec3::splat(0.25)),
        ];
        let f = prepare(&s).unwrap();
        (f.draws[0].lights.lights.len(), f.draws[0].lights.ambient)
    };
    // The spec's distances 2.5 (≥ 1 + 1: no) and 1.9 (< 2: yes) for a unit sphere, shifted
    // by the quad's sphere radius − 1.
    assert_eq!(reach(2.5, true).0, 0);
    assert_eq!(reach(1.9, true).0, 1);
    let (n, amb) = reach(1.9, false);
    assert_eq!(n, 0, "an atomic not in the world gets no local light");
    assert_eq!(amb, Vec3::splat(0.25), "but the world's ambient light");
}

#[test]
fn t21_normals_absent() {
    let Some(mut r) = renderer() else { return };
    let s = lit_scene(
        quad(5.0, 1.0, flags::POSITIONS | flags::LIGHT),
        material(Rgba::WHITE),
        vec![
            SceneLight::directional(Vec3::Z, Vec3::ONE),
            SceneLight::ambient(Vec3::splat(0.4)),
        ],
    );
    assert_centre(&render(&mut r, &s), [102, 102, 102, 255], 1, "ambient only");
}

// ---------------------------------------------------------------------------------------
// Materials, blending, alpha

#[test]
fn t22_material_alpha() {
    let Some(mut r) = renderer() else { return };
    let mut s = canonical_scene();
    s.atomics.push(atomic(
        quad(5.0, 1.0, flags::POSITIONS | flags::MODULATE_MATERIAL_COLOR),
        material(Rgba::new(255, 255, 255, 128)),
    ));
    let c = centre(&mut r, &s);
    assert!(c[..3].iter().all(|&v| v.abs_diff(128) <= 1), "{c:?}");
}

#[test]
fn t23_vertex_alpha_and_alpha_test() {
    let Some(mut r) = renderer() else { return };
    let scene = |test: AlphaTest| {
        let mut s = canonical_scene();
        s.state.alpha_test = test;
        let front = prelit(
            quad(5.0, 1.0, flags::POSITIONS),
            Rgba::new(255, 255, 255, 0),
        );
        s.atomics.push(atomic(front, material(Rgba::WHITE)));
        s.atomics.push(atomic(
            quad(10.0, 2.0, flags::POSITIONS | flags::MODULATE_MATERIAL_COLOR),
            material(Rgba::new(255, 0, 0, 255)),
        ));
        s
    };
    assert_eq!(centre(&mut r, &scene(AlphaTest::Greater))[..3], [255, 0, 0]);
    assert_eq!(centre(&mut r, &scene(AlphaTest::Always))[..3], [0, 0, 0]);
}

fn solid_texture(w: u32, h: u32, texels: &[[u8; 4]], has_alpha: bool) -> Arc<RenderTexture> {
    let pixels = texels.iter().flatten().copied().collect();
    Arc::new(
        RenderTexture::new(
            "t",
            vec![RgbaImage {
                width: w,
                height: h,
                pixels,
            }],
            has_alpha,
        )
        .unwrap(),
    )
}

fn textured(t: Arc<RenderTexture>, filter_mode: u8, u: u8, v: u8) -> DrawMaterial {
    DrawMaterial {
        texture: Some(t),
        sampler: SamplerKey {
            filter: filter_mode,
            address_u: u,
            address_v: v,
        },
        ..DrawMaterial::default()
    }
}

const TEX: u32 = flags::POSITIONS | flags::TEXTURED;

#[test]
fn t24_texture_alpha_flag() {
    let Some(mut r) = renderer() else { return };
    for (flagged, want) in [(true, [0, 0, 0, 255]), (false, [255, 255, 255, 0])] {
        let t = solid_texture(1, 1, &[[255, 255, 255, 0]], flagged);
        let mut s = canonical_scene();
        s.atomics.push(atomic(
            quad(5.0, 1.0, TEX),
            textured(t, filter::NEAREST, 1, 1),
        ));
        let c = centre(&mut r, &s);
        if flagged {
            assert_eq!(c, want, "flagged: discarded");
        } else {
            assert_eq!(c[..3], want[..3], "not flagged: white, no blending");
        }
    }
}

#[test]
fn t25_texture_modulation() {
    let Some(mut r) = renderer() else { return };
    let t = solid_texture(1, 1, &[[255, 128, 0, 255]], false);
    let mut s = canonical_scene();
    let g = prelit(quad(5.0, 1.0, TEX), Rgba::new(128, 128, 128, 255));
    s.atomics
        .push(atomic(g, textured(t, filter::NEAREST, 1, 1)));
    let c = centre(&mut r, &s);
    assert!(
        c[0].abs_diff(128) <= 1 && c[1].abs_diff(64) <= 1 && c[2] == 0,
        "{c:?}"
    );
}

#[test]
fn t26_fog() {
    let Some(mut r) = renderer() else { return };
    let mut s = canonical_scene();
    s.camera.fog_plane = 10.0;
    s.camera.far = 110.0;
    s.state.fog = true;
    s.state.fog_color = Rgba::new(0, 0, 0, 255);
    s.atomics.push(atomic(
        quad(60.0, 20.0, flags::POSITIONS),
        material(Rgba::WHITE),
    ));
    assert_centre(
        &render(&mut r, &s),
        [128, 128, 128, 255],
        1,
        "linear f = 0.5",
    );
    let mut e = canonical_scene();
    e.camera.far = 200.0;
    e.state.fog = true;
    e.state.fog_type = FogType::Exponential;
    e.state.fog_density = 0.01;
    e.state.fog_color = Rgba::new(0, 0, 0, 255);
    e.atomics.push(atomic(
        quad(100.0, 30.0, flags::POSITIONS),
        material(Rgba::WHITE),
    ));
    assert_centre(&render(&mut r, &e), [94, 94, 94, 255], 1, "exp f = 1/e");
    e.state.fog = false;
    assert_centre(&render(&mut r, &e), [255, 255, 255, 255], 0, "fog off");
    // Fog never changes alpha: a blended (ONE/ZERO) quad of alpha 128 keeps it.
    s.state.src_blend = blend::ONE;
    s.state.dest_blend = blend::ZERO;
    s.atomics[0].geometry.flags |= flags::MODULATE_MATERIAL_COLOR;
    s.atomics[0].materials[0].color = Rgba::new(255, 255, 255, 128);
    assert_eq!(centre(&mut r, &s)[3], 128);
}

/// A quad with every UV equal to `uv`.
fn constant_uv_quad(uv: Vec2) -> DrawGeometry {
    let mut g = quad(5.0, 1.0, TEX);
    g.uvs = Some(vec![uv; 4]);
    g
}

#[test]
fn t27_addressing() {
    let Some(mut r) = renderer() else { return };
    let tex = solid_texture(
        4,
        1,
        &[
            [255, 0, 0, 255],
            [0, 255, 0, 255],
            [0, 0, 255, 255],
            [255, 255, 255, 255],
        ],
        false,
    );
    let mut sample = |u: u8, v: u8, uv: Vec2, border: Option<Rgba>| {
        let mut s = canonical_scene();
        if let Some(b) = border {
            s.state.border_color = b;
        }
        s.atomics.push(atomic(
            constant_uv_quad(uv),
            textured(Arc::clone(&tex), filter::NEAREST, u, v),
        ));
        centre(&mut r, &s)
    };
    use address::*;
    assert_eq!(
        sample(CLAMP, CLAMP, Vec2::new(1.5, 0.5), None),
        [255, 255, 255, 255]
    );
    assert_eq!(
        sample(WRAP, WRAP, Vec2::new(1.125, 0.5), None),
        [255, 0, 0, 255]
    );
    assert_eq!(
        sample(MIRROR, MIRROR, Vec2::new(1.125, 0.5), None),
        [255, 255, 255, 255]
    );
    assert_eq!(
        sample(BORDER, BORDER, Vec2::new(1.5, 0.5), None),
        [0, 0, 0, 255]
    );
    assert_eq!(
        sample(CLAMP, WRAP, Vec2::new(1.5, 1.25), None),
        [255, 255, 255, 255]
    );
    assert_eq!(
        sample(
            BORDER,
            BORDER,
            Vec2::new(1.5, 0.5),
            Some(Rgba::new(0, 255, 0, 255))
        ),
        [0, 255, 0, 255]
    );
}

#[test]
fn t28_filter() {
    let Some(mut r) = renderer() else { return };
    let tex = solid_texture(2, 1, &[[255, 0, 0, 255], [0, 0, 255, 255]], false);
    let mut sample = |f: u8, u: f32| {
        let mut s = canonical_scene();
        s.atomics.push(atomic(
            constant_uv_quad(Vec2::new(u, 0.5)),
            textured(Arc::clone(&tex), f, address::WRAP, address::WRAP),
        ));
        centre(&mut r, &s)
    };
    let c = sample(filter::LINEAR, 0.5);
    assert!(
        c[0].abs_diff(128) <= 1 && c[1] == 0 && c[2].abs_diff(128) <= 1,
        "{c:?}"
    );
    assert_eq!(sample(filter::NEAREST, 0.49), [255, 0, 0, 255]);
    assert_eq!(sample(filter::NEAREST, 0.51), [0, 0, 255, 255]);
}

fn level(w: u32, c: [u8; 4]) -> RgbaImage {
    RgbaImage {
        width: w,
        height: w,
        pixels: c.repeat((w * w) as usize),
    }
}

#[test]
fn t29_mip_selection() {
    let Some(mut r) = renderer() else { return };
    let tex = Arc::new(
        RenderTexture::new(
            "mips",
            vec![
                level(4, [255, 0, 0, 255]),
                level(2, [0, 255, 0, 255]),
                level(1, [0, 0, 255, 255]),
            ],
            false,
        )
        .unwrap(),
    );
    let mut sample = |f: u8, uv_max: f32| {
        let mut s = canonical_scene();
        // 16 × 16 pixels: half-size 1.25 at z = 5 on the canonical 64 × 64 camera.
        let mut g = quad(5.0, 1.25, TEX);
        for uv in g.uvs.as_mut().unwrap() {
            *uv *= uv_max;
        }
        s.atomics.push(atomic(
            g,
            textured(Arc::clone(&tex), f, address::WRAP, address::WRAP),
        ));
        // Sample inside the quad, off the exact centre to avoid a texel seam.
        px(&render(&mut r, &s), 30, 30)
    };
    assert_eq!(sample(filter::MIP_NEAREST, 8.0), [0, 255, 0, 255], "LOD 1");
    assert_eq!(sample(filter::NEAREST, 8.0), [255, 0, 0, 255]);
    assert_eq!(sample(filter::LINEAR, 8.0), [255, 0, 0, 255]);
    assert_eq!(sample(filter::MIP_NEAREST, 4.0), [255, 0, 0, 255], "LOD 0");
}

#[test]
fn t30_auto_mipmaps() {
    use rw_core::raster::{Raster, FORMAT_8888, FORMAT_AUTOMIPMAP, FORMAT_MIPMAP, TYPE_TEXTURE};
    let flags = u32::from(TYPE_TEXTURE) | FORMAT_8888 | FORMAT_MIPMAP | FORMAT_AUTOMIPMAP;
    let mut r = Raster::create(4, 4, 32, flags).unwrap();
    assert_eq!(r.num_levels(), 1);
    {
        let l = r.lock_mut(0).unwrap();
        for (i, p) in l.pixels.chunks_exact_mut(4).enumerate() {
            p.copy_from_slice(&[(i * 16) as u8, (i * 7) as u8, 255 - i as u8, 200]);
        }
    }
    let t = RenderTexture::from_raster("auto", &r).unwrap();
    assert_eq!(t.levels.len(), 3);
    // Level-1 texel (0, 0) = rounded mean of level-0 texels 0, 1, 4, 5.
    // r: texels 0, 16, 64, 80 → 40; g: 0, 7, 28, 35 → 17.5 → 18; b: 255, 254, 251, 250
    // → 252.5 → 253 (round half up).
    let (want_r, want_g, want_b) = (40, 18, 253);
    assert_eq!(
        t.levels[1].pixel(0, 0).unwrap(),
        [want_r, want_g, want_b, 200]
    );
    // Stored levels are uploaded as they are.
    let flags = u32::from(TYPE_TEXTURE) | FORMAT_8888 | FORMAT_MIPMAP;
    let mut r = Raster::create(4, 4, 32, flags).unwrap();
    assert_eq!(r.num_levels(), 3);
    r.lock_mut(1).unwrap().pixels.fill(77);
    let t = RenderTexture::from_raster("stored", &r).unwrap();
    assert_eq!(t.levels.len(), 3);
    assert!(t.levels[1].pixels.iter().all(|&b| b == 77));
}

#[test]
fn t31_has_alpha_decision() {
    use rw_core::image::Image;
    use rw_core::native::{D3dVariant, NativeTexture, PixelFormat, PLATFORM_D3D8, PLATFORM_D3D9};
    use rw_core::raster::{Raster, FORMAT_888, FORMAT_PIXEL_MASK};
    use rw_render::texture::raster_has_alpha;
    // D3D8 PAL8 with hasAlpha = 0 (its texels have alpha): does not blend.
    let mut img = RgbaImage::new(4, 4).unwrap();
    for p in img.pixels.chunks_exact_mut(4) {
        p.copy_from_slice(&[10, 20, 30, 100]);
    }
    let mut n =
        NativeTexture::from_rgba(PLATFORM_D3D8, "p8", PixelFormat::Pal8, &[img.clone()]).unwrap();
    if let Some(d) = n.d3d_mut() {
        if let D3dVariant::D3d8 { has_alpha, .. } = &mut d.variant {
            *has_alpha = 0;
        }
    }
    assert!(!raster_has_alpha(&Raster::from_native(&n).unwrap()));
    // A 32-bit image with all alpha 255 → false, format 888; one pixel 254 → true.
    let mut opaque = RgbaImage::new(2, 2).unwrap();
    opaque.pixels.fill(255);
    let r = Raster::from_image(&Image::from_rgba(&opaque).unwrap()).unwrap();
    assert!(!raster_has_alpha(&r));
    assert_eq!(r.format() & FORMAT_PIXEL_MASK, FORMAT_888);
    opaque.pixels[3] = 254;
    let r = Raster::from_image(&Image::from_rgba(&opaque).unwrap()).unwrap();
    assert!(raster_has_alpha(&r));
    // A 565 D3D9 texture flagged alpha → false.
    let mut n = NativeTexture::from_rgba(PLATFORM_D3D9, "c565", PixelFormat::C565, &[img]).unwrap();
    if let Some(d) = n.d3d_mut() {
        if let D3dVariant::D3d9 { flags, .. } = &mut d.variant {
            *flags |= 1;
        }
    }
    assert!(!raster_has_alpha(&Raster::from_native(&n).unwrap()));
}

// ---------------------------------------------------------------------------------------
// Order

fn translucent(z: f32, half: f32, c: Rgba) -> rw_render::scene::DrawAtomic {
    atomic(
        quad(z, half, flags::POSITIONS | flags::MODULATE_MATERIAL_COLOR),
        material(c),
    )
}

#[test]
fn t33_opaque_before_blended() {
    let Some(mut r) = renderer() else { return };
    let scene = |order: OrderMode| {
        let mut s = canonical_scene();
        s.order = order;
        s.atomics
            .push(translucent(5.0, 1.0, Rgba::new(255, 255, 255, 128)));
        s.atomics
            .push(translucent(10.0, 3.0, Rgba::new(255, 0, 0, 255)));
        s
    };
    let c = centre(&mut r, &scene(OrderMode::Sorted));
    assert!(
        c[0] == 255 && c[1].abs_diff(128) <= 1 && c[2].abs_diff(128) <= 1,
        "Sorted {c:?}"
    );
    let c = centre(&mut r, &scene(OrderMode::Exact));
    assert!(c[..3].iter().all(|v| v.abs_diff(128) <= 1), "Exact {c:?}");
}

#[test]
fn t34_back_to_front_among_blended() {
    let Some(mut r) = renderer() else { return };
    let mut s = canonical_scene();
    s.order = OrderMode::Sorted;
    s.atomics
        .push(translucent(5.0, 1.0, Rgba::new(255, 0, 0, 128)));
    s.atomics
        .push(translucent(7.0, 1.4, Rgba::new(0, 255, 0, 128)));
    s.atomics
        .push(translucent(9.0, 1.8, Rgba::new(0, 0, 255, 128)));
    let order: Vec<Source> = s.draw_list().iter().map(|u| u.source).collect();
    assert_eq!(
        order,
        [Source::Atomic(2), Source::Atomic(1), Source::Atomic(0)]
    );
    let c = centre(&mut r, &s);
    // 0.502·R + 0.25·G + 0.125·B over black, each step rounded to 8 bits: ±2.
    assert!(
        c[0].abs_diff(128) <= 2 && c[1].abs_diff(64) <= 2 && c[2].abs_diff(32) <= 2,
        "{c:?}"
    );
}

fn two_sector_world() -> DrawWorld {
    let sector = |x0: f32, x1: f32| {
        let inf = Vec3::new(x0, -10.0, -10.0);
        let sup = Vec3::new(x1, 10.0, 10.0);
        DrawSector {
            geometry: DrawGeometry::default(),
            bbox: BBox { inf, sup },
            enabled: true,
            matfx: false,
        }
    };
    DrawWorld {
        flags: flags::POSITIONS,
        materials: vec![],
        sectors: vec![sector(-10.0, 0.0), sector(0.0, 10.0)],
        bsp: Bsp::Plane {
            axis: 0,
            value: 0.0,
            left_value: 0.0,
            right_value: 0.0,
            left: Box::new(Bsp::Leaf(0)),
            right: Box::new(Bsp::Leaf(1)),
        },
        render_order: WorldRenderOrder::BackToFront,
    }
}

#[test]
fn t35_bsp_order() {
    let mut cam = canonical_camera();
    cam.look_at(Vec3::new(-10.0, 0.0, 0.0), Vec3::ZERO, Vec3::Y)
        .unwrap();
    cam.view_window = Vec2::new(2.0, 2.0);
    let mut s = rw_render::Scene::new(cam);
    s.world = Some(two_sector_world());
    let (left, right) = (Source::Sector(0), Source::Sector(1));
    let order = |s: &rw_render::Scene| -> Vec<Source> {
        s.object_order()
            .into_iter()
            .filter(|x| matches!(x, Source::Sector(_)))
            .collect()
    };
    assert_eq!(order(&s), [right, left], "BACK2FRONT");
    s.world.as_mut().unwrap().render_order = WorldRenderOrder::FrontToBack;
    assert_eq!(order(&s), [left, right], "FRONT2BACK");
    // An atomic spanning both sectors renders once per frame.
    let a = atomic(quad(0.0, 1.0, flags::POSITIONS), material(Rgba::WHITE));
    s.atomics.push(a);
    let n = s
        .object_order()
        .iter()
        .filter(|x| **x == Source::Atomic(0))
        .count();
    assert_eq!(n, 1);
    // A sector whose render callback returns NULL renders none of its atomics.
    let mut s2 = s.clone();
    s2.atomics[0].ltm = rw_core::types::RwMatrix::translation(Vec3::new(5.0, 0.0, 0.0));
    assert!(s2.object_order().contains(&Source::Atomic(0)));
    s2.world.as_mut().unwrap().sectors[1].enabled = false;
    assert!(!s2.object_order().contains(&Source::Atomic(0)));
    assert!(!s2.object_order().contains(&Source::Sector(1)));
}

#[test]
fn t36_clump_order_exact() {
    use rw_core::atomic::Atomic;
    use rw_core::stream::LibraryId;
    let mut c = rw_core::sample::cube_clump().unwrap();
    c.atomics.push(Atomic::new(0, 0, LibraryId::DEFAULT));
    c.atomics.push(Atomic::new(0, 0, LibraryId::DEFAULT));
    let mut s = canonical_scene();
    s.add_clump(&mut c, &mut rw_render::TextureSource::default(), false);
    let names: Vec<&str> = s
        .object_order()
        .iter()
        .map(|x| match x {
            Source::Atomic(i) => s.atomics[*i].name.as_str(),
            Source::Sector(_) => "sector",
        })
        .collect();
    assert_eq!(names, ["atomic 2", "atomic 1", "atomic 0"]);
}

/// D3D9 native texture of one level with the given raw level bytes (and palette).
fn raw_d3d9(
    format: rw_core::native::PixelFormat,
    w: u32,
    h: u32,
    level: Vec<u8>,
    palette: Option<Vec<u8>>,
) -> rw_core::native::NativeTexture {
    use rw_core::native::{NativeTexture, PLATFORM_D3D9};
    let img = RgbaImage::new(w, h).unwrap();
    let mut n = NativeTexture::from_rgba(PLATFORM_D3D9, "raw", format, &[img]).unwrap();
    let d = n.d3d_mut().unwrap();
    d.levels[0] = level;
    if let Some(p) = palette {
        d.palette = Some(p);
    }
    n
}

fn texel0(n: &rw_core::native::NativeTexture) -> [u8; 4] {
    let r = rw_core::raster::Raster::from_native(n).unwrap();
    let t = RenderTexture::from_raster("raw", &r).unwrap();
    t.levels[0].pixel(0, 0).unwrap()
}

#[test]
fn t32_palettes_and_bit_depths() {
    use rw_core::native::PixelFormat;
    let px16 = |v: u16| v.to_le_bytes().repeat(16);
    assert_eq!(
        texel0(&raw_d3d9(PixelFormat::C1555, 4, 4, px16(0x7C00), None)),
        [255, 0, 0, 0]
    );
    assert_eq!(
        texel0(&raw_d3d9(PixelFormat::C565, 4, 4, px16(0x07E0), None)),
        [0, 255, 0, 255]
    );
    assert_eq!(
        texel0(&raw_d3d9(PixelFormat::C4444, 4, 4, px16(0xF00F), None)),
        [0, 0, 255, 255]
    );
    // PAL8|888 with palette alpha 0 → alpha 255.
    let mut pal = vec![0u8; 256 * 4];
    pal[..4].copy_from_slice(&[10, 20, 30, 0]);
    let mut n = raw_d3d9(PixelFormat::Pal8, 4, 4, vec![0; 16], Some(pal));
    n.d3d_mut().unwrap().raster_format = rw_core::raster::FORMAT_PAL8 | rw_core::raster::FORMAT_888;
    assert_eq!(texel0(&n)[3], 255);
    // DXT1 without the alpha flag: a 3-colour block (c0 ≤ c1) whose texels all use index 3
    // decode black; the raster is opaque, so blending stays off and black is drawn.
    let mut block = vec![0x00, 0x00, 0xFF, 0xFF];
    block.extend_from_slice(&[0xFF; 4]);
    let mut n = raw_d3d9(PixelFormat::Dxt1, 4, 4, block, None);
    if let Some(d) = n.d3d_mut() {
        if let rw_core::native::D3dVariant::D3d9 { flags, .. } = &mut d.variant {
            *flags &= !1; // no HAS_ALPHA
        }
    }
    let r = rw_core::raster::Raster::from_native(&n).unwrap();
    assert!(!rw_render::texture::raster_has_alpha(&r));
    let t = RenderTexture::from_raster("dxt1", &r).unwrap();
    assert_eq!(t.levels[0].pixel(0, 0).unwrap()[..3], [0, 0, 0]);
    let Some(mut rr) = renderer() else { return };
    let mut s = canonical_scene();
    s.atomics.push(atomic(
        quad(5.0, 1.0, TEX),
        textured(Arc::new(t), filter::NEAREST, address::WRAP, address::WRAP),
    ));
    let c = centre(&mut rr, &s);
    assert_eq!(c[..3], [0, 0, 0], "opaque black drawn");
}
