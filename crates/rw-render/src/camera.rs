//! RwCamera for drawing (User Guide Volume I, ch. 5; spec rendering §1): the camera's frame
//! (LTM) and view parameters, RenderWare's view mapping and the wgpu view and projection
//! matrices that reproduce it (§1.5).

use glam::{Mat4, Vec2, Vec3, Vec4};
use rw_core::frustum::{self, CameraProjection, CameraView, FrustumPlane, FrustumTest};
use rw_core::types::{BBox, RwMatrix, Sphere};

use crate::error::{RenderError, Result};

/// A camera to draw with: its LTM (`RwFrameGetLTM` of the camera's frame) and the parameters
/// of `RwCameraSetViewWindow`, `…SetViewOffset`, `…SetNearClipPlane`, `…SetFarClipPlane`,
/// `…SetFogDistance` and `…SetProjection`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RenderCamera {
    /// The camera frame's LTM: right (image left), up, at (view direction), pos.
    pub ltm: RwMatrix,
    /// Half width and height of the view window at distance 1.
    pub view_window: Vec2,
    /// Frustum shear (apex offset).
    pub view_offset: Vec2,
    /// Near clip plane.
    pub near: f32,
    /// Far clip plane.
    pub far: f32,
    /// Fog start distance.
    pub fog_plane: f32,
    /// Perspective or parallel.
    pub projection: CameraProjection,
}

impl Default for RenderCamera {
    /// `RwCameraCreate` with an identity frame: view window (1, 1), near 0.05, far 10, fog 5.
    fn default() -> Self {
        RenderCamera {
            ltm: RwMatrix::IDENTITY,
            view_window: Vec2::ONE,
            view_offset: Vec2::ZERO,
            near: 0.05,
            far: 10.0,
            fog_plane: 5.0,
            projection: CameraProjection::Perspective,
        }
    }
}

/// `RwMatrix` rows → a column-vector glam matrix (`world = M · p`).
pub fn rw_to_mat4(m: &RwMatrix) -> Mat4 {
    Mat4::from_cols(
        m.right.extend(0.0),
        m.up.extend(0.0),
        m.at.extend(0.0),
        m.pos.extend(1.0),
    )
}

impl RenderCamera {
    /// A camera created from a streamed `RwCamera` on a frame with LTM `ltm`.
    pub fn from_camera(c: &rw_core::camera::Camera, ltm: RwMatrix) -> Result<RenderCamera> {
        let projection = CameraProjection::from_raw(c.projection)
            .map_err(|e| RenderError::Camera(e.to_string()))?;
        Ok(RenderCamera {
            ltm,
            view_window: c.view_window,
            view_offset: c.view_offset,
            near: c.near,
            far: c.far,
            fog_plane: c.fog,
            projection,
        })
    }

    /// The frustum-shaping parameters as rw-core's [`CameraView`].
    pub fn view(&self) -> CameraView {
        CameraView {
            view_window: self.view_window,
            view_offset: self.view_offset,
            near: self.near,
            far: self.far,
            projection: self.projection,
        }
    }

    /// What `RwCameraSet…` require (finite values, a view window of positive area,
    /// `0 < near < far`) and a finite, non-degenerate LTM.
    pub fn validate(&self) -> Result<()> {
        self.view()
            .validate()
            .map_err(|e| RenderError::Camera(e.to_string()))?;
        let m = &self.ltm;
        if ![m.right, m.up, m.at, m.pos].iter().all(|v| v.is_finite()) {
            return Err(RenderError::Camera("the camera LTM is not finite".into()));
        }
        if m.right.cross(m.up).length_squared() < 1e-12 || m.at.length_squared() < 1e-12 {
            return Err(RenderError::Camera("the camera LTM is degenerate".into()));
        }
        Ok(())
    }

    /// The LTM made orthonormal (RW assumes it is; rwkit orthonormalises, §1.5), and whether it
    /// had to change.
    pub fn orthonormal_ltm(&self) -> (RwMatrix, bool) {
        let m = self.ltm;
        let ok = (m.right.length_squared() - 1.0).abs() < 1e-4
            && (m.up.length_squared() - 1.0).abs() < 1e-4
            && (m.at.length_squared() - 1.0).abs() < 1e-4
            && m.right.dot(m.up).abs() < 1e-4
            && m.right.dot(m.at).abs() < 1e-4
            && m.up.dot(m.at).abs() < 1e-4;
        if ok {
            return (m, false);
        }
        let mut o = m;
        if o.orthonormalize().is_err() {
            return (m, true);
        }
        (o, true)
    }

    /// The wgpu view matrix of §1.5: `diag(−1, 1, 1, 1) · LTM⁻¹` (left-handed view space, +x
    /// image right, +y up, +z forward).
    pub fn view_matrix(&self) -> Mat4 {
        let (m, _) = self.orthonormal_ltm();
        let r = m.right;
        let u = m.up;
        let a = m.at;
        let p = m.pos;
        // Rigid inverse: rows R, U, A with translation −(R·P, U·P, A·P); then negate row x.
        Mat4::from_cols(
            Vec4::new(-r.x, u.x, a.x, 0.0),
            Vec4::new(-r.y, u.y, a.y, 0.0),
            Vec4::new(-r.z, u.z, a.z, 0.0),
            Vec4::new(r.dot(p), -u.dot(p), -a.dot(p), 1.0),
        )
    }

    /// The wgpu projection matrix of §1.5 (depth 0 at near, 1 at far).
    pub fn projection_matrix(&self) -> Mat4 {
        let (w, h) = (self.view_window.x, self.view_window.y);
        let (ox, oy) = (self.view_offset.x, self.view_offset.y);
        let (n, f) = (self.near, self.far);
        let rows = match self.projection {
            CameraProjection::Perspective => [
                [1.0 / w, 0.0, ox / w, -ox / w],
                [0.0, 1.0 / h, oy / h, -oy / h],
                [0.0, 0.0, f / (f - n), -n * f / (f - n)],
                [0.0, 0.0, 1.0, 0.0],
            ],
            CameraProjection::Parallel => [
                [1.0 / w, 0.0, ox / w, -ox / w],
                [0.0, 1.0 / h, oy / h, -oy / h],
                [0.0, 0.0, 1.0 / (f - n), -n / (f - n)],
                [0.0, 0.0, 0.0, 1.0],
            ],
        };
        Mat4::from_cols_array_2d(&rows).transpose()
    }

    /// `Proj · View`.
    pub fn clip_matrix(&self) -> Mat4 {
        self.projection_matrix() * self.view_matrix()
    }

    /// A world point's device position (pixels from the raster's top-left) and depth value on
    /// a `width × height` raster, through the wgpu matrices; `None` behind the camera.
    pub fn device_point(&self, p: Vec3, width: u32, height: u32) -> Option<(Vec2, f32)> {
        let c = self.clip_matrix() * p.extend(1.0);
        if c.w <= 0.0 {
            return None;
        }
        let ndc = c.truncate() / c.w;
        Some((
            Vec2::new(
                (ndc.x + 1.0) * 0.5 * width as f32,
                (1.0 - ndc.y) * 0.5 * height as f32,
            ),
            ndc.z,
        ))
    }

    /// RenderWare's own normalised screen coordinates `(sx, sy)` of §1.4 (the mapping of
    /// `RwCameraGetViewMatrix`), computed from camera-space coordinates.
    pub fn rw_screen_point(&self, p: Vec3) -> Option<Vec2> {
        let (m, _) = self.orthonormal_ltm();
        let q = p - m.pos;
        let (xc, yc, zc) = (q.dot(m.right), q.dot(m.up), q.dot(m.at));
        let (w, h) = (self.view_window.x, self.view_window.y);
        let (ox, oy) = (self.view_offset.x, self.view_offset.y);
        match self.projection {
            CameraProjection::Perspective => {
                if zc <= 0.0 {
                    return None;
                }
                Some(Vec2::new(
                    0.5 + (-xc + ox * (zc - 1.0)) / (2.0 * w * zc),
                    0.5 - (yc + oy * (zc - 1.0)) / (2.0 * h * zc),
                ))
            }
            CameraProjection::Parallel => Some(Vec2::new(
                0.5 + (-xc + ox * (zc - 1.0)) / (2.0 * w),
                0.5 - (yc + oy * (zc - 1.0)) / (2.0 * h),
            )),
        }
    }

    /// The six frustum planes (`RwCamera`'s `frustumPlanes`, §1.8).
    pub fn frustum_planes(&self) -> Result<[FrustumPlane; 6]> {
        let (m, _) = self.orthonormal_ltm();
        frustum::frustum_planes(&m, &self.view()).map_err(|e| RenderError::Camera(e.to_string()))
    }

    /// The eight frustum corners (§1.8).
    pub fn frustum_corners(&self) -> [Vec3; 8] {
        let (m, _) = self.orthonormal_ltm();
        frustum::frustum_corners(&m, &self.view())
    }

    /// The frustum's bounding box (`RwCamera`'s `frustumBoundBox`).
    pub fn frustum_bbox(&self) -> BBox {
        let (m, _) = self.orthonormal_ltm();
        frustum::frustum_bounding_box(&m, &self.view())
    }

    /// `RwCameraFrustumTestSphere`.
    pub fn test_sphere(&self, s: &Sphere) -> FrustumTest {
        match self.frustum_planes() {
            Ok(p) => frustum::frustum_test_sphere(&p, s),
            Err(_) => FrustumTest::Outside,
        }
    }

    /// The world-sector box test of `RpWorldRender` (§1.8): outside when the box's closest
    /// corner lies outside any one plane; otherwise treated as visible.
    pub fn box_visible(&self, b: &BBox) -> bool {
        let Ok(planes) = self.frustum_planes() else {
            return false;
        };
        planes.iter().all(|p| {
            let c = Vec3::new(
                if p.normal.x > 0.0 { b.inf.x } else { b.sup.x },
                if p.normal.y > 0.0 { b.inf.y } else { b.sup.y },
                if p.normal.z > 0.0 { b.inf.z } else { b.sup.z },
            );
            p.signed_distance(c) <= 0.0
        })
    }

    /// A square-pixel view window for a horizontal field of view (degrees) on a
    /// `width × height` raster: `(t, t·H/W)` with `t = tan(hfov/2)` (§1.3).
    pub fn set_horizontal_fov(&mut self, hfov_degrees: f32, width: u32, height: u32) {
        let t = (hfov_degrees.to_radians() * 0.5).tan();
        self.view_window = Vec2::new(t, t * height.max(1) as f32 / width.max(1) as f32);
    }

    /// Points the camera frame from `eye` at `target` with `up` as the approximate up vector
    /// (`RwFrameLookAt`-style; right = up × at, so +right is the image's left).
    pub fn look_at(&mut self, eye: Vec3, target: Vec3, up: Vec3) -> Result<()> {
        let at = (target - eye).normalize_or_zero();
        if at == Vec3::ZERO || !at.is_finite() {
            return Err(RenderError::Camera(format!(
                "eye {eye} and target {target} must differ"
            )));
        }
        let mut right = up.cross(at);
        if right.length_squared() < 1e-10 {
            right = Vec3::X.cross(at);
            if right.length_squared() < 1e-10 {
                right = Vec3::Z.cross(at);
            }
        }
        let right = right.normalize();
        let up = at.cross(right);
        self.ltm = RwMatrix::new(right, up, at, eye);
        Ok(())
    }

    /// A perspective camera that frames `sphere` from direction `from` (pointing from the
    /// centre towards the eye) with a horizontal field of view of 60° on a `width × height`
    /// raster, near and far planes around the sphere.
    pub fn framing(sphere: &Sphere, from: Vec3, up: Vec3, width: u32, height: u32) -> Result<Self> {
        let mut cam = RenderCamera::default();
        cam.set_horizontal_fov(60.0, width, height);
        let r = if sphere.radius.is_finite() && sphere.radius > 0.0 {
            sphere.radius
        } else {
            1.0
        };
        let half = cam.view_window.x.min(cam.view_window.y).atan();
        let dist = r / half.sin() * 1.05;
        let dir = from.normalize_or(Vec3::Z);
        cam.look_at(sphere.center + dir * dist, sphere.center, up)?;
        cam.near = (dist - r * 1.5).max(dist * 0.01);
        cam.far = dist + r * 1.5;
        cam.fog_plane = cam.near;
        Ok(cam)
    }
}
