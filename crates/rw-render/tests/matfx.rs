//! RpMatFX drawn (spec ch22-23 §3.1.1 and §7 tests 6–12; rendering §6 and §10 tests 37–38):
//! GPU renders of synthetic scenes whose expected pixels are worked out by hand in each test's
//! comment. Canonical camera (identity LTM, looking along +Z, view window 1): a point (X, Y, Z)
//! lands on pixel (32·(1 − X/Z), 32·(1 − Y/Z)) of the 64 × 64 image (+X is the image's left).

mod common;

use std::sync::Arc;

use common::*;
use glam::{Vec2, Vec3};
use rw_core::geometry::flags;
use rw_core::native::RgbaImage;
use rw_core::texture::{address, filter};
use rw_core::types::{Rgba, RwMatrix};
use rw_fx::matfx::Effects;
use rw_render::material::{DrawMaterial, UV_IDENTITY};
use rw_render::matfx::{
    env_coefficient_q, passes, BumpDraw, BumpLight, DualDraw, EnvDraw, FxPass, MatFxDraw,
};
use rw_render::scene::{DrawGeometry, Scene};
use rw_render::texture::{RenderTexture, SamplerKey};

const NEAREST: SamplerKey = SamplerKey {
    filter: filter::NEAREST,
    address_u: address::WRAP,
    address_v: address::WRAP,
};
const LINEAR: SamplerKey = SamplerKey {
    filter: filter::LINEAR,
    address_u: address::WRAP,
    address_v: address::WRAP,
};

/// A one-level texture from RGBA texels in row order.
fn tex(w: u32, h: u32, texel: impl Fn(u32, u32) -> [u8; 4]) -> Arc<RenderTexture> {
    let mut pixels = Vec::new();
    for y in 0..h {
        for x in 0..w {
            pixels.extend_from_slice(&texel(x, y));
        }
    }
    let has_alpha = pixels.chunks_exact(4).any(|p| p[3] != 255);
    Arc::new(RenderTexture {
        name: "t".into(),
        levels: vec![RgbaImage {
            width: w,
            height: h,
            pixels,
        }],
        has_alpha,
    })
}

fn solid(c: [u8; 4]) -> Arc<RenderTexture> {
    tex(2, 2, move |_, _| c)
}

/// A sphere of radius 3 at (0, 0, 6): 48 × 24 latitude/longitude, outward normals.
fn sphere(geometry_flags: u32) -> DrawGeometry {
    let (nu, nv) = (48u32, 24u32);
    let c = Vec3::new(0.0, 0.0, 6.0);
    let mut pos = Vec::new();
    let mut nrm = Vec::new();
    let mut uv = Vec::new();
    for j in 0..=nv {
        let th = std::f32::consts::PI * j as f32 / nv as f32;
        for i in 0..=nu {
            let ph = std::f32::consts::TAU * i as f32 / nu as f32;
            let n = Vec3::new(th.sin() * ph.cos(), th.cos(), th.sin() * ph.sin());
            pos.push(c + 3.0 * n);
            nrm.push(n);
            uv.push(Vec2::new(i as f32 / nu as f32, j as f32 / nv as f32));
        }
    }
    let mut g = DrawGeometry {
        flags: geometry_flags,
        positions: pos,
        normals: Some(nrm),
        uvs: Some(uv),
        ..Default::default()
    };
    let row = nu + 1;
    let mut tris = Vec::new();
    for j in 0..nv {
        for i in 0..nu {
            let a = j * row + i;
            tris.push(([a, a + row, a + 1], 0));
            tris.push(([a + 1, a + row, a + row + 1], 0));
        }
    }
    g.set_triangles(tris, &mut Vec::new(), "sphere");
    g
}

/// Renders `g` with material `m` on an atomic whose MatFX flag is `enabled`.
fn draw(g: DrawGeometry, m: DrawMaterial, enabled: bool) -> Option<RgbaImage> {
    let mut r = renderer()?;
    let mut s: Scene = canonical_scene();
    let mut a = atomic(g, m);
    a.matfx = enabled;
    s.atomics.push(a);
    Some(render(&mut r, &s))
}

fn with_fx(mut m: DrawMaterial, fx: MatFxDraw) -> DrawMaterial {
    m.fx = Some(Arc::new(fx));
    m
}

fn env_fx(texture: Arc<RenderTexture>, coefficient: f32, frame: Option<RwMatrix>) -> MatFxDraw {
    let mut fx = MatFxDraw::new(Effects::EnvMap);
    fx.env = Some(EnvDraw {
        texture: Some(texture),
        sampler: NEAREST,
        frame,
        coefficient,
        frame_buffer_alpha: false,
    });
    fx
}

/// The env scenes' base: an unlit black material (modulated), untextured.
fn black() -> DrawMaterial {
    material(Rgba::new(0, 0, 0, 255))
}

const SPHERE_FLAGS: u32 = flags::POSITIONS | flags::NORMALS | flags::MODULATE_MATERIAL_COLOR;

/// The largest RGB difference (the effect passes' blends also touch framebuffer alpha).
fn max_diff(a: &RgbaImage, b: &RgbaImage) -> u8 {
    a.pixels
        .chunks_exact(4)
        .zip(b.pixels.chunks_exact(4))
        .flat_map(|(x, y)| (0..3).map(move |i| x[i].abs_diff(y[i])))
        .max()
        .unwrap_or(0)
}

/// §7 test 6: an ENVMAP material on an atomic without `RpMatFXAtomicEnableEffects` draws the
/// plain material (identical image); enabled, the image differs (white env added on black).
#[test]
fn matfx_at_6_enable_gating() {
    let m = with_fx(black(), env_fx(solid([255; 4]), 1.0, None));
    let Some(plain) = draw(sphere(SPHERE_FLAGS), black(), false) else {
        return;
    };
    let off = draw(sphere(SPHERE_FLAGS), m.clone(), false).unwrap();
    assert_eq!(
        off.pixels, plain.pixels,
        "effects not enabled: the plain render"
    );
    let on = draw(sphere(SPHERE_FLAGS), m, true).unwrap();
    assert_ne!(
        on.pixels, plain.pixels,
        "effects enabled: the env map shows"
    );
    assert_centre(&on, [255, 255, 255, 255], 2, "white env on black, coef 1");
}

/// §7 test 7: black base, white env map. coef 0 → the plain render; coef 1 → white where the
/// sphere is (255 = 0 + 1·255), black around it; coef 0.5 → q = trunc(0.5·255) = 127, so
/// 127 (within ±3 of 127.5).
#[test]
fn matfx_at_7_env_coefficients() {
    let Some(plain) = draw(sphere(SPHERE_FLAGS), black(), false) else {
        return;
    };
    let white = solid([255; 4]);
    let c0 = draw(
        sphere(SPHERE_FLAGS),
        with_fx(black(), env_fx(white.clone(), 0.0, None)),
        true,
    )
    .unwrap();
    assert_eq!(c0.pixels, plain.pixels, "coef 0 draws only the base");
    let c1 = draw(
        sphere(SPHERE_FLAGS),
        with_fx(black(), env_fx(white.clone(), 1.0, None)),
        true,
    )
    .unwrap();
    assert_centre(&c1, [255, 255, 255, 255], 2, "coef 1");
    assert_px(&c1, 2, 2, [0, 0, 0, 255], 0, "outside the sphere");
    let half = draw(
        sphere(SPHERE_FLAGS),
        with_fx(black(), env_fx(white, 0.5, None)),
        true,
    )
    .unwrap();
    let p = px(&half, 32, 32);
    for c in &p[..3] {
        assert!((f32::from(*c) - 127.5).abs() <= 3.0, "coef 0.5: {p:?}");
    }
    assert_eq!(env_coefficient_q(0.5), 127);
    assert_eq!(
        env_coefficient_q(1.5),
        255,
        "clamped before quantising (§8 item 6)"
    );
}

/// §7 test 7 (centre texel): the sphere point facing the camera has n = (0, 0, −1), so
/// u = 0.5·(1 + 0) = 0.5 and v = 0.5 − 0 = 0.5: a red block at the env map's centre shows at
/// the sphere's centre pixel. The point with n = (−0.6, 0, −0.8) is at (−1.8, 0, 3.6) → pixel
/// (48, 32), u = 0.2 → texel 3 of 16: white.
#[test]
fn matfx_at_7_env_centre_texel_at_sphere_centre() {
    let env = tex(16, 16, |x, y| {
        if (6..10).contains(&x) && (6..10).contains(&y) {
            [255, 0, 0, 255]
        } else {
            [255, 255, 255, 255]
        }
    });
    let Some(img) = draw(
        sphere(SPHERE_FLAGS),
        with_fx(black(), env_fx(env, 1.0, None)),
        true,
    ) else {
        return;
    };
    assert_centre(&img, [255, 0, 0, 255], 2, "env centre at the sphere centre");
    assert_px(
        &img,
        48,
        32,
        [255, 255, 255, 255],
        2,
        "off-centre: white env",
    );
}

/// §7 test 8: a quadrant env map (u < ½, v < ½ red; u ≥ ½, v < ½ green; u < ½, v ≥ ½ blue;
/// else white). Pixel (20, 20) sees n ≈ (+0.45, +0.45, −0.77) (P = (1.35, 1.35, 3.69)),
/// (44, 20) n ≈ (−, +), (20, 44) (+, −), (44, 44) (−, −). Camera frame (right X, up Y):
/// u − ½ has the sign of n.x, v − ½ the opposite of n.y → green, red, white, blue. A frame
/// turned 90° about the view axis (right = +Y, up = −X): n'.x = n.y, n'.y = −n.x → white,
/// green, blue, red — the pattern rotated by 90°.
#[test]
fn matfx_at_8_env_frame_rotates_pattern() {
    const R: [u8; 4] = [255, 0, 0, 255];
    const G: [u8; 4] = [0, 255, 0, 255];
    const B: [u8; 4] = [0, 0, 255, 255];
    const W: [u8; 4] = [255, 255, 255, 255];
    let env = tex(16, 16, |x, y| match (x < 8, y < 8) {
        (true, true) => R,
        (false, true) => G,
        (true, false) => B,
        (false, false) => W,
    });
    let pts = [(20, 20), (44, 20), (20, 44), (44, 44)];
    let Some(cam) = draw(
        sphere(SPHERE_FLAGS),
        with_fx(black(), env_fx(env.clone(), 1.0, None)),
        true,
    ) else {
        return;
    };
    for (p, c) in pts.iter().zip([G, R, W, B]) {
        assert_px(&cam, p.0, p.1, c, 2, "camera frame");
    }
    let turned = RwMatrix {
        right: Vec3::Y,
        up: -Vec3::X,
        at: Vec3::Z,
        ..RwMatrix::IDENTITY
    };
    let rot = draw(
        sphere(SPHERE_FLAGS),
        with_fx(black(), env_fx(env, 1.0, Some(turned))),
        true,
    )
    .unwrap();
    for (p, c) in pts.iter().zip([W, G, B, R]) {
        assert_px(&rot, p.0, p.1, c, 2, "frame turned 90°");
    }
}

/// Rendering §10 test 38: base 0.5 grey (128), white env: coef 0.5 → 128 + 127 = 255;
/// coef 0.25 → q = 63 → 128 + 63 = 191.
#[test]
fn env_map_adds_to_base() {
    let grey = material(Rgba::new(128, 128, 128, 255));
    let white = solid([255; 4]);
    let Some(a) = draw(
        sphere(SPHERE_FLAGS),
        with_fx(grey.clone(), env_fx(white.clone(), 0.5, None)),
        true,
    ) else {
        return;
    };
    assert_centre(&a, [255, 255, 255, 255], 2, "0.5 + 0.5");
    let b = draw(
        sphere(SPHERE_FLAGS),
        with_fx(grey, env_fx(white, 0.25, None)),
        true,
    )
    .unwrap();
    assert_centre(&b, [191, 191, 191, 255], 2, "0.5 + 0.25");
}

/// With framebuffer alpha the env pass is scaled by destination alpha (§8 item 5): over a
/// clear alpha of 255 it adds fully, as without the flag.
#[test]
fn env_map_frame_buffer_alpha() {
    let mut fx = env_fx(solid([255; 4]), 0.25, None);
    fx.env.as_mut().unwrap().frame_buffer_alpha = true;
    let grey = material(Rgba::new(128, 128, 128, 255));
    let Some(img) = draw(sphere(SPHERE_FLAGS), with_fx(grey, fx), true) else {
        return;
    };
    assert_centre(&img, [191, 191, 191, 255], 2, "dest alpha 1: 128 + 63");
}

const QUAD_FLAGS: u32 = flags::POSITIONS | flags::TEXTURED | flags::NORMALS;

/// The 64-wide ramp bump: texel x has grey 4x (0 … 252).
fn ramp() -> RgbaImage {
    let mut pixels = Vec::new();
    for _ in 0..64 {
        for x in 0..64u32 {
            let g = (4 * x) as u8;
            pixels.extend_from_slice(&[g, g, g, 255]);
        }
    }
    RgbaImage {
        width: 64,
        height: 64,
        pixels,
    }
}

/// The quad (z = 1, half 0.8) with a grey-128 base texture and a bump map.
fn bump_material(bump: &RgbaImage, light: BumpLight, coefficient: f32) -> DrawMaterial {
    let base = RgbaImage {
        width: 64,
        height: 64,
        pixels: [128, 128, 128, 255].repeat(64 * 64),
    };
    let b = rw_fx::matfx::bumped_image(Some(&base), bump).unwrap();
    let bumped = Arc::new(RenderTexture {
        name: "bumped".into(),
        levels: vec![b],
        has_alpha: true,
    });
    let m = DrawMaterial {
        texture: Some(tex(64, 64, |_, _| [128, 128, 128, 255])),
        sampler: LINEAR,
        ..DrawMaterial::default()
    };
    let mut fx = MatFxDraw::new(Effects::BumpMap);
    fx.bump = Some(BumpDraw {
        bumped: Some(bumped),
        sampler: LINEAR,
        light,
        coefficient,
        inv_width: 1.0 / 64.0,
    });
    with_fx(m, fx)
}

/// A directional bump light whose frame's `at` is `at` (the light is −at).
fn light_at(at: Vec3) -> BumpLight {
    BumpLight::Directional(RwMatrix {
        at,
        ..RwMatrix::IDENTITY
    })
}

fn mean_centre(img: &RgbaImage) -> f32 {
    let mut sum = 0.0;
    let mut n = 0.0;
    for y in 24..40 {
        for x in 24..40 {
            sum += f32::from(px(img, x, y)[0]);
            n += 1.0;
        }
    }
    sum / n
}

/// §7 test 9, flat: a bump of uniform 128 → pass 1 = 128·(1 − 128/255) ≈ 64, pass 2 adds
/// 128·128/255 ≈ 64: the base-only render (128) within ±2. coef 0 → uv' = uv: the same.
#[test]
fn matfx_at_9_flat_bump_and_coef_0_equal_plain() {
    let flat = RgbaImage {
        width: 64,
        height: 64,
        pixels: [128, 128, 128, 255].repeat(64 * 64),
    };
    let plain_m = DrawMaterial {
        texture: Some(tex(64, 64, |_, _| [128, 128, 128, 255])),
        sampler: LINEAR,
        ..DrawMaterial::default()
    };
    let Some(plain) = draw(quad(1.0, 0.8, QUAD_FLAGS), plain_m, true) else {
        return;
    };
    let f = draw(
        quad(1.0, 0.8, QUAD_FLAGS),
        bump_material(&flat, light_at(Vec3::X), 8.0),
        true,
    )
    .unwrap();
    assert!(
        max_diff(&f, &plain) <= 2,
        "flat bump: {}",
        max_diff(&f, &plain)
    );
    let c0 = draw(
        quad(1.0, 0.8, QUAD_FLAGS),
        bump_material(&ramp(), light_at(Vec3::X), 0.0),
        true,
    )
    .unwrap();
    assert!(
        max_diff(&c0, &plain) <= 2,
        "coef 0: {}",
        max_diff(&c0, &plain)
    );
}

/// §7 test 9, ramp (height = u): for both quad triangles t = normalize((p2−p1)(v3−v1) −
/// (p3−p1)(v2−v1)) = +X (world), which is −u on this quad; b = t × (0, 0, −1) = +Y.
/// A frame at = +X gives l = −X = +u: shift = (t·l, b·l) = (−1, 0), uv' = uv − 8/64 in u, the
/// height there is 32/255 lower: 128 − 128·32/255 ≈ 112. at = −X: uv' = uv + 8/64 →
/// 128 + 16 = 144. The (bumped − plain) sign flips; coef 16 doubles the difference (±32).
#[test]
fn matfx_at_9_ramp_bump_follows_light_direction() {
    let q = || quad(1.0, 0.8, QUAD_FLAGS);
    let Some(plus) = draw(q(), bump_material(&ramp(), light_at(Vec3::X), 8.0), true) else {
        return;
    };
    let minus = draw(q(), bump_material(&ramp(), light_at(-Vec3::X), 8.0), true).unwrap();
    let (mp, mm) = (mean_centre(&plus), mean_centre(&minus));
    assert!((mp - 112.0).abs() <= 3.0, "light +u: {mp}");
    assert!((mm - 144.0).abs() <= 3.0, "light −u: {mm}");
    let double = draw(q(), bump_material(&ramp(), light_at(Vec3::X), 16.0), true).unwrap();
    let md = mean_centre(&double);
    assert!((md - 96.0).abs() <= 3.0, "coef 16: {md}");
    // The bump frame turned 180° about the quad normal (at = +X → −X) mirrors the effect.
    assert!((128.0 - mp) * (128.0 - mm) < 0.0);
}

/// §7 test 10: a tent height field (h = 1 − |2u − 1|, symmetric about u = ½). With the light
/// along +u one slope brightens and the other darkens; turning the bump frame 180° about the
/// quad normal (at = +X → −X) mirrors that emboss, so the second image is the first flipped
/// along u, within ±3 (the quad is centred, so flipping the whole image flips u).
#[test]
fn matfx_at_10_bump_light_follows_the_frame() {
    let mut pixels = Vec::new();
    for _ in 0..64 {
        for x in 0..64u32 {
            let u = (x as f32 + 0.5) / 64.0;
            let g = (255.0 * (1.0 - (2.0 * u - 1.0).abs())).round() as u8;
            pixels.extend_from_slice(&[g, g, g, 255]);
        }
    }
    let tent = RgbaImage {
        width: 64,
        height: 64,
        pixels,
    };
    let q = || quad(1.0, 0.8, QUAD_FLAGS);
    let Some(a) = draw(q(), bump_material(&tent, light_at(Vec3::X), 8.0), true) else {
        return;
    };
    let b = draw(q(), bump_material(&tent, light_at(-Vec3::X), 8.0), true).unwrap();
    let (w, h) = (a.width, a.height);
    let mut worst = 0u8;
    let mut asymmetric = 0u8;
    for y in 8..h - 8 {
        for x in 8..w - 8 {
            let (pa, pb) = (px(&a, x, y)[0], px(&b, w - 1 - x, y)[0]);
            worst = worst.max(pa.abs_diff(pb));
            asymmetric = asymmetric.max(pa.abs_diff(px(&a, w - 1 - x, y)[0]));
        }
    }
    assert!(asymmetric > 20, "the emboss is one-sided: {asymmetric}");
    assert!(
        worst <= 3,
        "mirrored frame mirrors the emboss: worst {worst}"
    );
}

/// Without a bump frame the light is directional along the camera's −at (§8 item 3):
/// camera at = +Z, l = −Z, perpendicular to t and b: no shift, the plain 128.
#[test]
fn bump_without_frame_uses_camera() {
    let Some(img) = draw(
        quad(1.0, 0.8, QUAD_FLAGS),
        bump_material(&ramp(), BumpLight::Camera, 8.0),
        true,
    ) else {
        return;
    };
    assert!((mean_centre(&img) - 128.0).abs() <= 2.0);
}

/// Two texels side by side (u < ½, u ≥ ½), NEAREST.
fn halves(left: [u8; 4], right: [u8; 4]) -> Arc<RenderTexture> {
    tex(2, 1, move |x, _| if x == 0 { left } else { right })
}

const BLUE: [u8; 4] = [0, 0, 255, 255];
const YELLOW: [u8; 4] = [255, 255, 0, 255];
const RED: [u8; 4] = [255, 0, 0, 255];
const CLEAR: [u8; 4] = [0, 0, 0, 0];

/// u on quad(1, 0.8) → pixel x = 6.4 + 51.2·u.
fn ux(u: f32) -> u32 {
    (6.4 + 51.2 * u) as u32
}

fn dual_fx(effects: Effects, t: Arc<RenderTexture>, src: u8, dst: u8) -> MatFxDraw {
    let mut fx = MatFxDraw::new(effects);
    fx.dual = Some(DualDraw {
        texture: Some(t),
        sampler: NEAREST,
        src_blend: src,
        dst_blend: dst,
    });
    fx
}

fn textured(t: Arc<RenderTexture>) -> DrawMaterial {
    DrawMaterial {
        texture: Some(t),
        sampler: NEAREST,
        ..DrawMaterial::default()
    }
}

/// §7 test 11: base white, dual 50 % grey opaque, (ZERO, SRCCOLOR): dst·src = 255·128/255 =
/// 128. Default (SRCALPHA, INVSRCALPHA) with dual alpha 0: 0·src + 1·dst = base, 255.
#[test]
fn matfx_at_11_dual_blend_pairs() {
    let white = || textured(solid([255; 4]));
    let Some(mul) = draw(
        quad(1.0, 0.8, QUAD_FLAGS),
        with_fx(
            white(),
            dual_fx(Effects::Dual, solid([128, 128, 128, 255]), 1, 3),
        ),
        true,
    ) else {
        return;
    };
    assert_centre(&mul, [128, 128, 128, 255], 2, "(ZERO, SRCCOLOR)");
    let decal = draw(
        quad(1.0, 0.8, QUAD_FLAGS),
        with_fx(
            white(),
            dual_fx(Effects::Dual, solid([128, 128, 128, 0]), 5, 6),
        ),
        true,
    )
    .unwrap();
    assert_centre(&decal, [255, 255, 255, 255], 0, "default blend, alpha 0");
    // A NULL dual texture draws pass 1 only.
    let mut none = dual_fx(Effects::Dual, solid([0; 4]), 1, 1);
    none.dual.as_mut().unwrap().texture = None;
    assert_eq!(passes(&none), [FxPass::Base]);
}

/// §7 test 11, UV set 2: base blue|yellow, dual red|clear (default blend). With one UV set
/// the dual pass uses it: u = ¼ red, u = ¾ yellow (base). With UV2 = UV1 + (½, 0): u = ¼ →
/// u2 = ¾ clear → blue (the base, unmoved); u = ¾ → u2 = 1¼ ≡ ¼ → red.
#[test]
fn matfx_at_11_dual_uses_second_uv_set() {
    let m = || {
        with_fx(
            textured(halves(BLUE, YELLOW)),
            dual_fx(Effects::Dual, halves(RED, CLEAR), 5, 6),
        )
    };
    let Some(one) = draw(quad(1.0, 0.8, QUAD_FLAGS), m(), true) else {
        return;
    };
    assert_px(&one, ux(0.25), 32, RED, 1, "one set, u ¼");
    assert_px(&one, ux(0.75), 32, YELLOW, 1, "one set, u ¾");
    let mut g = quad(1.0, 0.8, QUAD_FLAGS | flags::TEXTURED2);
    g.uvs2 = Some(
        g.uvs
            .as_ref()
            .unwrap()
            .iter()
            .map(|u| *u + Vec2::new(0.5, 0.0))
            .collect(),
    );
    let two = draw(g, m(), true).unwrap();
    assert_px(&two, ux(0.25), 32, BLUE, 1, "UV2 shifted, u ¼");
    assert_px(&two, ux(0.75), 32, RED, 1, "UV2 shifted, u ¾");
}

/// §7 test 12: base blue|yellow with a UV transform of pos (½, 0): u' = u + ½, so u = ¼ shows
/// yellow and u = ¾ blue (shifted by half the width). The identity matrix (NULL) leaves blue,
/// yellow. Changing the matrix between frames changes the image with no other set-up.
#[test]
fn matfx_at_12_uv_transform_shift() {
    let mut fx = MatFxDraw::new(Effects::UvTransform);
    let Some(id) = draw(
        quad(1.0, 0.8, QUAD_FLAGS),
        with_fx(textured(halves(BLUE, YELLOW)), fx.clone()),
        true,
    ) else {
        return;
    };
    assert_px(&id, ux(0.25), 32, BLUE, 1, "identity, u ¼");
    assert_px(&id, ux(0.75), 32, YELLOW, 1, "identity, u ¾");
    fx.base_uv = rw_render::matfx::uv_rows(Some(rw_fx::matfx::UvMatrix::translation(0.5, 0.0)));
    assert_eq!(fx.base_uv, [[1.0, 0.0, 0.5], [0.0, 1.0, 0.0]]);
    let sh = draw(
        quad(1.0, 0.8, QUAD_FLAGS),
        with_fx(textured(halves(BLUE, YELLOW)), fx.clone()),
        true,
    )
    .unwrap();
    assert_px(&sh, ux(0.25), 32, YELLOW, 1, "pos ½, u ¼");
    assert_px(&sh, ux(0.75), 32, BLUE, 1, "pos ½, u ¾");
    // Not enabled: the matrix is ignored.
    let off = draw(
        quad(1.0, 0.8, QUAD_FLAGS),
        with_fx(textured(halves(BLUE, YELLOW)), fx),
        false,
    )
    .unwrap();
    assert_eq!(off.pixels, id.pixels);
}

/// §7 test 12, DUALUVTRANSFORM: base blue|yellow, dual red|clear. Dual matrix scale 2 (u2 =
/// 2u): u = ⅛ → ¼ red; ⅜ → ¾ clear → base blue; ⅝ → 1¼ ≡ ¼ red; ⅞ → 1¾ clear → base
/// yellow. Identity dual matrix: red, red, yellow, yellow. The base is never scaled.
#[test]
fn matfx_at_12_dual_matrix_scales_only_overlay() {
    let m = |dual_uv: [[f32; 3]; 2]| {
        let mut fx = dual_fx(Effects::DualUvTransform, halves(RED, CLEAR), 5, 6);
        fx.dual_uv = dual_uv;
        with_fx(textured(halves(BLUE, YELLOW)), fx)
    };
    let us = [0.125, 0.375, 0.625, 0.875];
    let Some(id) = draw(quad(1.0, 0.8, QUAD_FLAGS), m(UV_IDENTITY), true) else {
        return;
    };
    for (u, c) in us.iter().zip([RED, RED, YELLOW, YELLOW]) {
        assert_px(&id, ux(*u), 32, c, 1, "identity dual matrix");
    }
    let scaled = draw(
        quad(1.0, 0.8, QUAD_FLAGS),
        m([[2.0, 0.0, 0.0], [0.0, 1.0, 0.0]]),
        true,
    )
    .unwrap();
    for (u, c) in us.iter().zip([RED, BLUE, RED, YELLOW]) {
        assert_px(&scaled, ux(*u), 32, c, 1, "dual matrix scale 2");
    }
}

/// Rendering §10 test 37: a dual mesh's two passes are consecutive draws of the same unit,
/// pass 2 with Z write off and compare LessEqual; with (ZERO, ZERO) every pixel pass 1 drew
/// is black afterwards (no z-fighting holes). A bump-mapped mesh is opaque in Sorted mode.
#[test]
fn multipass_grouping() {
    let m = with_fx(
        textured(solid([255; 4])),
        dual_fx(Effects::Dual, solid([255; 4]), 1, 1),
    );
    let mut s = canonical_scene();
    let mut a = atomic(quad(1.0, 0.8, QUAD_FLAGS), m);
    a.matfx = true;
    s.atomics.push(a);
    let f = rw_render::prepare(&s).unwrap();
    assert_eq!(f.draws.len(), 2);
    assert_eq!(f.draws[0].unit, f.draws[1].unit);
    assert!(!f.draws[1].key.z_write && f.draws[1].key.z_test);
    assert_eq!(f.draws[1].key.blend, Some((1, 1)));
    let Some(mut r) = renderer() else { return };
    let img = render(&mut r, &s);
    drop(r);
    let plain = draw(quad(1.0, 0.8, QUAD_FLAGS), textured(solid([255; 4])), false).unwrap();
    let mut covered = 0;
    for (p, q) in img.pixels.chunks_exact(4).zip(plain.pixels.chunks_exact(4)) {
        if q[0] == 255 {
            covered += 1;
            assert_eq!(&p[..3], &[0, 0, 0], "a pass-1 pixel pass 2 missed");
        }
    }
    assert!(covered > 1000);

    let mut s = canonical_scene();
    s.order = rw_render::state::OrderMode::Sorted;
    let mut a = atomic(
        quad(1.0, 0.8, QUAD_FLAGS),
        bump_material(&ramp(), light_at(Vec3::X), 8.0),
    );
    a.matfx = true;
    s.atomics.push(a);
    assert!(s.draw_list().iter().all(|u| !u.blended));
    let f = rw_render::prepare(&s).unwrap();
    assert_eq!(f.draws.len(), 2, "bump: two passes");
    assert_eq!(f.draws[0].key.blend, Some((6, 1)), "INVSRCALPHA / ZERO");
    assert_eq!(f.draws[1].key.blend, Some((5, 2)), "SRCALPHA / ONE");
    assert!(!f.draws[1].key.z_write);
}

/// The passes of each effect (§3.1.1).
#[test]
fn pass_lists() {
    let env = env_fx(solid([255; 4]), 0.5, None);
    assert_eq!(passes(&env), [FxPass::Base, FxPass::Env]);
    let mut env0 = env.clone();
    env0.env.as_mut().unwrap().coefficient = 1.0 / 512.0;
    assert_eq!(passes(&env0), [FxPass::Base], "q = 0");
    let mut be = MatFxDraw::new(Effects::BumpEnvMap);
    be.env = env.env.clone();
    assert_eq!(
        passes(&be),
        [FxPass::Base, FxPass::Env],
        "no bumped texture"
    );
    be.bump = Some(BumpDraw {
        bumped: Some(solid([1; 4])),
        sampler: LINEAR,
        light: BumpLight::Camera,
        coefficient: 1.0,
        inv_width: 0.5,
    });
    assert_eq!(
        passes(&be),
        [FxPass::Bump1, FxPass::Bump2, FxPass::Env],
        "BUMPENVMAP: bump passes then env"
    );
    assert_eq!(
        passes(&MatFxDraw::new(Effects::UvTransform)),
        [FxPass::Base]
    );
}

/// Additive passes fog towards black (rendering §4.7, §6): exponential fog of density 10 at
/// depth ≥ 3 gives k = exp(−30) ≈ 0, full fog. The black base becomes the fog colour
/// (128, 0, 0); the white env pass fogs to black and adds 0: (128, 0, 0). (Fogging it to the
/// frame's colour would add 128 more red.)
#[test]
fn env_pass_fogs_black() {
    let mut s = canonical_scene();
    s.state.fog = true;
    s.state.fog_type = rw_render::state::FogType::Exponential;
    s.state.fog_density = 10.0;
    s.state.fog_color = Rgba::new(128, 0, 0, 255);
    let mut a = atomic(
        sphere(SPHERE_FLAGS),
        with_fx(black(), env_fx(solid([255; 4]), 1.0, None)),
    );
    a.matfx = true;
    s.atomics.push(a);
    let Some(mut r) = renderer() else { return };
    let img = render(&mut r, &s);
    assert_centre(&img, [128, 0, 0, 255], 2, "fogged env pass adds black");
}

/// The perturbed UVs of bump pass 2 on the quad, by hand (§3.1.1): t = +X, b = +Y for every
/// vertex; light direction l = −X (frame at = +X): shift = (t·l, b·l) = (−1, 0); coef 8,
/// width 64: uv' = uv + (−1, 0)·8/64 = uv − (0.125, 0). A point light at (0, 5, 1) (above
/// the quad's centre, in its plane's y direction) from p1 = (0.8, 0.8, 1): l ∝ (−0.8, 4.2,
/// 0), so the shift's u part is t·l = −0.8/|l| and its v part b·l = 4.2/|l|.
#[test]
fn perturbed_uvs_by_hand() {
    use rw_render::matfx::{object_light, perturbed_uvs, ObjectLight};
    let g = quad(1.0, 0.8, QUAD_FLAGS);
    let cam = RwMatrix::IDENTITY;
    let l = object_light(light_at(Vec3::X), &cam, glam::Mat4::IDENTITY);
    assert_eq!(l, ObjectLight::Direction(-Vec3::X));
    let uv = perturbed_uvs(&g, &g.meshes[0], l, 8.0, 1.0 / 64.0);
    for (a, b) in uv.iter().zip(g.uvs.as_ref().unwrap()) {
        assert!(
            (*a - (*b - Vec2::new(0.125, 0.0))).length() < 1e-6,
            "{a} vs {b}"
        );
    }
    let p = object_light(
        BumpLight::Point(RwMatrix {
            pos: Vec3::new(0.0, 5.0, 1.0),
            ..RwMatrix::IDENTITY
        }),
        &cam,
        glam::Mat4::IDENTITY,
    );
    let uv = perturbed_uvs(&g, &g.meshes[0], p, 1.0, 1.0);
    let len = (0.8f32 * 0.8 + 4.2 * 4.2).sqrt();
    // Vertex 0 (top-left, uv (0, 0)) is p1 of its first triangle [0, 3, 2].
    assert!(
        (uv[0] - Vec2::new(-0.8 / len, 4.2 / len)).length() < 1e-5,
        "{}",
        uv[0]
    );
    // The camera default: l = −at of the camera = −Z, perpendicular to t and b: no shift.
    let c = object_light(BumpLight::Camera, &cam, glam::Mat4::IDENTITY);
    assert_eq!(c, ObjectLight::Direction(-Vec3::Z));
}

/// Hostile data: indices past the vertices and non-finite values leave the UVs as they are.
#[test]
fn perturbed_uvs_survive_bad_data() {
    use rw_render::matfx::{perturbed_uvs, ObjectLight};
    let mut g = quad(1.0, 0.8, QUAD_FLAGS);
    let mut mesh = g.meshes[0].clone();
    mesh.indices.extend_from_slice(&[0, 1, 99]);
    let uv = perturbed_uvs(&g, &mesh, ObjectLight::Direction(Vec3::X), f32::NAN, 1.0);
    assert_eq!(&uv, g.uvs.as_ref().unwrap());
    g.uvs = None;
    assert_eq!(
        perturbed_uvs(&g, &mesh, ObjectLight::Direction(Vec3::X), 1.0, 1.0),
        vec![Vec2::ZERO; 4]
    );
}
