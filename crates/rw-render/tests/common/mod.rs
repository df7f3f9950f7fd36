//! Shared helpers of rw-render's tests: the GPU (or a loud skip), the canonical scene of spec
//! rendering §10 and pixel checks.
#![allow(dead_code)]

use std::path::PathBuf;
use std::sync::{Mutex, MutexGuard, OnceLock};

use glam::{Vec2, Vec3};
use rw_core::geometry::flags;
use rw_core::native::RgbaImage;
use rw_core::types::{Rgba, RwMatrix};
use rw_render::material::DrawMaterial;
use rw_render::scene::{DrawAtomic, DrawGeometry, Scene, ATOMIC_RENDER};
use rw_render::state::{CullMode, OrderMode};
use rw_render::{RenderCamera, Renderer};

static RENDERER: OnceLock<Option<Mutex<Renderer>>> = OnceLock::new();

/// The shared renderer, or `None` (after a loud notice) when there is no adapter and
/// `RWKIT_REQUIRE_GPU` is unset. With `RWKIT_REQUIRE_GPU` set, a missing adapter fails.
pub fn renderer() -> Option<MutexGuard<'static, Renderer>> {
    let r = RENDERER.get_or_init(|| match Renderer::headless() {
        Ok(r) => Some(Mutex::new(r)),
        Err(e) => {
            if std::env::var_os("RWKIT_REQUIRE_GPU").is_some() {
                panic!("RWKIT_REQUIRE_GPU is set but no GPU is available: {e}");
            }
            eprintln!(
                "\n*** SKIPPED: no GPU adapter ({e}); set RWKIT_REQUIRE_GPU=1 to fail instead ***\n"
            );
            None
        }
    });
    r.as_ref()
        .map(|m| m.lock().unwrap_or_else(|p| p.into_inner()))
}

/// The canonical camera of §10: identity LTM, view window (1, 1), near 0.1, far 100.
pub fn canonical_camera() -> RenderCamera {
    RenderCamera {
        near: 0.1,
        far: 100.0,
        ..RenderCamera::default()
    }
}

/// The canonical scene: canonical camera, PC render states except cull NONE, Exact order.
pub fn canonical_scene() -> Scene {
    let mut s = Scene::new(canonical_camera());
    s.state.cull = CullMode::None;
    s.order = OrderMode::Exact;
    s
}

/// A square of half-size `half` at depth `z` facing the camera, normal (0, 0, −1), UVs with
/// (0, 0) at the image's top-left, two counter-clockwise (on screen) triangles.
pub fn quad(z: f32, half: f32, geometry_flags: u32) -> DrawGeometry {
    // World +X is the image's left: image top-left is (+h, +h).
    let p = [
        Vec3::new(half, half, z),   // top-left
        Vec3::new(-half, half, z),  // top-right
        Vec3::new(-half, -half, z), // bottom-right
        Vec3::new(half, -half, z),  // bottom-left
    ];
    let uv = [
        Vec2::new(0.0, 0.0),
        Vec2::new(1.0, 0.0),
        Vec2::new(1.0, 1.0),
        Vec2::new(0.0, 1.0),
    ];
    let mut g = DrawGeometry {
        flags: geometry_flags,
        positions: p.to_vec(),
        normals: (geometry_flags & flags::NORMALS != 0).then(|| vec![Vec3::new(0.0, 0.0, -1.0); 4]),
        prelit: None,
        uvs: Some(uv.to_vec()),
        uvs2: None,
        meshes: Vec::new(),
    };
    // Counter-clockwise on screen: top-left, bottom-left, bottom-right (y down on screen).
    g.set_triangles([([0, 3, 2], 0), ([0, 2, 1], 0)], &mut Vec::new(), "quad");
    g
}

/// The "tri-circle": an equilateral triangle with vertices on a circle of radius `rho` around
/// the z axis at depth `z`, normal (0, 0, −1).
pub fn tri_circle(rho: f32, z: f32, geometry_flags: u32) -> DrawGeometry {
    let a = [90f32, 210.0, 330.0].map(|d| d.to_radians());
    let p: Vec<Vec3> = a
        .iter()
        .map(|t| Vec3::new(rho * t.cos(), rho * t.sin(), z))
        .collect();
    let mut g = DrawGeometry {
        flags: geometry_flags,
        positions: p,
        normals: (geometry_flags & flags::NORMALS != 0).then(|| vec![Vec3::new(0.0, 0.0, -1.0); 3]),
        prelit: None,
        uvs: None,
        uvs2: None,
        meshes: Vec::new(),
    };
    g.set_triangles([([0, 1, 2], 0)], &mut Vec::new(), "tri-circle");
    g
}

/// An atomic at the origin (identity LTM, rendered, in the world) with one material.
pub fn atomic(geometry: DrawGeometry, material: DrawMaterial) -> DrawAtomic {
    DrawAtomic {
        name: "test".into(),
        geometry,
        materials: vec![material],
        ltm: RwMatrix::IDENTITY,
        flags: ATOMIC_RENDER,
        in_world: true,
        matfx: false,
    }
}

/// A material of colour `c` (surface 1, 1, 1).
pub fn material(c: Rgba) -> DrawMaterial {
    DrawMaterial {
        color: c,
        ..DrawMaterial::default()
    }
}

/// Renders at `w × h` over the canonical clear (0, 0, 0, 255); panics on error.
pub fn render_size(r: &mut Renderer, s: &Scene, w: u32, h: u32) -> RgbaImage {
    r.render(s, w, h, Rgba::new(0, 0, 0, 255))
        .unwrap_or_else(|e| panic!("render failed: {e}"))
        .0
}

/// Renders 64 × 64.
pub fn render(r: &mut Renderer, s: &Scene) -> RgbaImage {
    render_size(r, s, 64, 64)
}

/// The pixel at (x, y).
pub fn px(img: &RgbaImage, x: u32, y: u32) -> [u8; 4] {
    img.pixel(x, y).expect("pixel inside the image")
}

/// Asserts the centre pixel (32, 32) equals `rgba` within `tol` per channel.
pub fn assert_centre(img: &RgbaImage, rgba: [u8; 4], tol: u8, what: &str) {
    assert_px(img, img.width / 2, img.height / 2, rgba, tol, what);
}

/// Asserts pixel (x, y) equals `rgba` within `tol` per channel.
pub fn assert_px(img: &RgbaImage, x: u32, y: u32, rgba: [u8; 4], tol: u8, what: &str) {
    let p = px(img, x, y);
    let ok = p.iter().zip(rgba).all(|(a, b)| a.abs_diff(b) <= tol);
    assert!(
        ok,
        "{what}: pixel ({x}, {y}) is {p:?}, expected {rgba:?} ±{tol}"
    );
}

/// The reference-image folder.
pub fn reference_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/reference")
}

/// Compares `img` with the stored reference `name.png`: every channel within `tol`, and at
/// most `max_bad` pixels (rasterisation-edge differences) beyond it. With
/// `RWKIT_UPDATE_REFERENCE=1` the reference is (re)written instead.
pub fn compare_reference(img: &RgbaImage, name: &str, tol: u8, max_bad: usize) {
    let path = reference_dir().join(format!("{name}.png"));
    if std::env::var_os("RWKIT_UPDATE_REFERENCE").is_some() {
        std::fs::create_dir_all(reference_dir()).unwrap();
        image::save_buffer(
            &path,
            &img.pixels,
            img.width,
            img.height,
            image::ExtendedColorType::Rgba8,
        )
        .unwrap();
        eprintln!("wrote reference {}", path.display());
        return;
    }
    let r = image::open(&path)
        .unwrap_or_else(|e| panic!("reference {}: {e}", path.display()))
        .to_rgba8();
    assert_eq!(
        (r.width(), r.height()),
        (img.width, img.height),
        "{name}: size differs from the reference"
    );
    let bad = r
        .as_raw()
        .chunks_exact(4)
        .zip(img.pixels.chunks_exact(4))
        .filter(|(a, b)| a.iter().zip(b.iter()).any(|(x, y)| x.abs_diff(*y) > tol))
        .count();
    assert!(
        bad <= max_bad,
        "{name}: {bad} pixels differ from the reference by more than {tol} (allowed {max_bad})"
    );
}
