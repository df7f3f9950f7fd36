//! Camera frustum maths (User Guide Volume I, ch. 5; R-CA-2, R-CA-3): frustum corners and
//! planes, `RwCameraFrustumTestSphere` and `RwCameraGetViewMatrix`, as pure functions of a
//! camera's LTM and its view parameters ([`CameraView`]). The camera object itself lives
//! elsewhere; it calls these when its frame synchronises.
//!
//! Geometry (R-CA-2): the camera sits at `LTM.pos` looking along `LTM.at`; `LTM.up` points to
//! the top of the view window and `LTM.right` to the **left** of the image. The view window
//! (half-extents `vw`) lies at distance 1. A view offset `o` moves the apex by
//! `up·o.y − right·o.x` and the window, relative to the apex, by the opposite amount.

use crate::error::{Error, Result};
use crate::types::{BBox, RwMatrix, Sphere, V2d, V3d};

/// `RwCameraProjection`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CameraProjection {
    /// `rwPERSPECTIVE` (1).
    Perspective = 1,
    /// `rwPARALLEL` (2).
    Parallel = 2,
}

impl CameraProjection {
    /// The stream/API value (1 or 2).
    pub fn raw(self) -> i32 {
        self as i32
    }

    /// The projection for a stream/API value; other values are an error.
    pub fn from_raw(raw: i32) -> Result<CameraProjection> {
        match raw {
            1 => Ok(CameraProjection::Perspective),
            2 => Ok(CameraProjection::Parallel),
            _ => Err(Error::usage(format!("invalid RwCameraProjection {raw}"))),
        }
    }
}

/// The view parameters of an `RwCamera` that shape its frustum
/// (`RwCameraGetViewWindow`, `RwCameraGetViewOffset`, `RwCameraGetNearClipPlane`,
/// `RwCameraGetFarClipPlane`, `RwCameraGetProjection`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraView {
    /// Half-extents of the view window at distance 1.
    pub view_window: V2d,
    /// View offset (shears the frustum).
    pub view_offset: V2d,
    /// Near clip plane distance.
    pub near: f32,
    /// Far clip plane distance.
    pub far: f32,
    /// Perspective or parallel.
    pub projection: CameraProjection,
}

impl CameraView {
    /// Checks what the `RwCameraSet…` setters require (R-CA-4): finite values, a view window
    /// with both half-extents > 0, `near > 0` and `far > near`.
    pub fn validate(&self) -> Result<()> {
        let finite = self.view_window.is_finite()
            && self.view_offset.is_finite()
            && self.near.is_finite()
            && self.far.is_finite();
        if !finite {
            return Err(Error::usage("camera view parameters must be finite"));
        }
        if self.view_window.x <= 0.0 || self.view_window.y <= 0.0 {
            return Err(Error::usage(format!(
                "RwCameraSetViewWindow: {} must be positive",
                self.view_window
            )));
        }
        if self.near <= 0.0 || self.far <= self.near {
            return Err(Error::usage(format!(
                "camera clip planes near {} far {}: need 0 < near < far",
                self.near, self.far
            )));
        }
        Ok(())
    }
}

/// `RwFrustumTestResult`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FrustumTest {
    /// `rwSPHEREOUTSIDE` (0): wholly outside one of the planes.
    Outside = 0,
    /// `rwSPHEREBOUNDARY` (1): crosses at least one plane.
    Boundary = 1,
    /// `rwSPHEREINSIDE` (2): wholly inside all six planes.
    Inside = 2,
}

/// `RwFrustumPlane` (its `RwPlane`): a plane with an **outward** unit normal; a point `p` is
/// inside when `normal·p − distance ≤ 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrustumPlane {
    /// Outward unit normal.
    pub normal: V3d,
    /// `normal · (any point of the plane)`.
    pub distance: f32,
}

impl FrustumPlane {
    /// Signed distance of `p` from the plane (positive outside).
    pub fn signed_distance(&self, p: V3d) -> f32 {
        self.normal.dot(p) - self.distance
    }
}

/// Index of the far plane in [`frustum_planes`]' result.
pub const PLANE_FAR: usize = 0;
/// Index of the near plane.
pub const PLANE_NEAR: usize = 1;
/// Index of the plane through the image's right edge (corners 1, 2, 5, 6).
pub const PLANE_RIGHT: usize = 2;
/// Index of the plane through the image's top edge (corners 0, 1, 4, 5).
pub const PLANE_TOP: usize = 3;
/// Index of the plane through the image's left edge (corners 0, 3, 4, 7).
pub const PLANE_LEFT: usize = 4;
/// Index of the plane through the image's bottom edge (corners 2, 3, 6, 7).
pub const PLANE_BOTTOM: usize = 5;

/// The eight frustum corners (`RwCamera`'s `frustumCorners`), in RW order (R-CA-2): 0 top-left,
/// 1 top-right, 2 bottom-right, 3 bottom-left on the near plane, 4–7 the same on the far plane.
/// "Left" is the image's left, i.e. along `+LTM.right`.
pub fn frustum_corners(ltm: &RwMatrix, view: &CameraView) -> [V3d; 8] {
    let (w, h) = (view.view_window.x, view.view_window.y);
    let (ox, oy) = (view.view_offset.x, view.view_offset.y);
    // (sign along right, sign along up) for TL, TR, BR, BL.
    const SIGNS: [(f32, f32); 4] = [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)];
    let mut c = [V3d::ZERO; 8];
    match view.projection {
        CameraProjection::Perspective => {
            let off = ltm.up * oy - ltm.right * ox;
            let apex = ltm.pos + off;
            for (i, &(sx, sy)) in SIGNS.iter().enumerate() {
                let window = ltm.at + ltm.up * (sy * h) + ltm.right * (sx * w);
                let dir = window - off;
                c[i] = apex + dir * view.near;
                c[i + 4] = apex + dir * view.far;
            }
        }
        CameraProjection::Parallel => {
            // In camera space the window centre at depth z is offset by (1 − z)·(−o.x, o.y):
            // the apex offset at z = 0, none at the view window (z = 1).
            for (i, &(sx, sy)) in SIGNS.iter().enumerate() {
                for (k, z) in [(i, view.near), (i + 4, view.far)] {
                    let local = V3d::new(-(1.0 - z) * ox + sx * w, (1.0 - z) * oy + sy * h, z);
                    c[k] = ltm.transform_point(local);
                }
            }
        }
    }
    c
}

/// The axis-aligned box of the frustum corners (`RwCamera`'s `frustumBoundBox`).
pub fn frustum_bounding_box(ltm: &RwMatrix, view: &CameraView) -> BBox {
    let c = frustum_corners(ltm, view);
    let mut b = BBox::initialize(c[0]);
    for &p in &c[1..] {
        b.add_point(p);
    }
    b
}

/// The six frustum planes (`RwCamera`'s `frustumPlanes`) with outward normals, in the order
/// far, near, right, top, left, bottom ([`PLANE_FAR`] …, the order librw uses). An error when
/// the view parameters are invalid (R-CA-4) or the LTM makes the frustum degenerate.
pub fn frustum_planes(ltm: &RwMatrix, view: &CameraView) -> Result<[FrustumPlane; 6]> {
    view.validate()?;
    let c = frustum_corners(ltm, view);
    let centre = c.iter().copied().sum::<V3d>() / 8.0;
    // Three corners of each plane, in the order of the result.
    const TRIPLES: [[usize; 3]; 6] = [
        [4, 5, 6], // far
        [0, 1, 2], // near
        [1, 2, 5], // right
        [0, 1, 4], // top
        [0, 3, 4], // left
        [2, 3, 6], // bottom
    ];
    let mut planes = [FrustumPlane {
        normal: V3d::ZERO,
        distance: 0.0,
    }; 6];
    for (plane, [a, b, d]) in planes.iter_mut().zip(TRIPLES) {
        let n = (c[b] - c[a]).cross(c[d] - c[a]).normalize_or_zero();
        if n == V3d::ZERO || !n.is_finite() {
            return Err(Error::usage("camera frustum is degenerate"));
        }
        let n = if n.dot(centre - c[a]) > 0.0 { -n } else { n };
        *plane = FrustumPlane {
            normal: n,
            distance: n.dot(c[a]),
        };
    }
    Ok(planes)
}

/// `RwCameraFrustumTestSphere` (R-CA-3): OUTSIDE if the sphere lies wholly outside one plane,
/// INSIDE if wholly inside all six, BOUNDARY otherwise.
pub fn frustum_test_sphere(planes: &[FrustumPlane; 6], sphere: &Sphere) -> FrustumTest {
    let mut result = FrustumTest::Inside;
    for p in planes {
        let d = p.signed_distance(sphere.center);
        if d > sphere.radius {
            return FrustumTest::Outside;
        }
        if d > -sphere.radius {
            result = FrustumTest::Boundary;
        }
    }
    result
}

/// The clip-space mapping of R-CA-2 from camera space (x along `right`, y along `up`, z along
/// `at`) as a row-vector matrix; [`view_matrix`] is the inverse LTM followed by it.
///
/// Perspective: `x' = (z·(vw.x + o.x) − x − o.x) / (2·vw.x)`,
/// `y' = (z·(vw.y − o.y) − y + o.y) / (2·vw.y)`, `z' = z`; the side planes are `x' = 0`,
/// `x' = z`, `y' = 0`, `y' = z` (zero offset: `x' = (z·vw.x − x)/(2·vw.x)`). Parallel:
/// `x' = (vw.x − o.x + z·o.x − x) / (2·vw.x)`, `y' = (vw.y + o.y − z·o.y − y) / (2·vw.y)`,
/// `z' = z`, side planes 0 and 1. `x' = 0` is the image's left edge, `y' = 0` its top.
pub fn clip_matrix(view: &CameraView) -> RwMatrix {
    let xs = 1.0 / (2.0 * view.view_window.x);
    let ys = 1.0 / (2.0 * view.view_window.y);
    let (ox, oy) = (view.view_offset.x * xs, view.view_offset.y * ys);
    let right = V3d::new(-xs, 0.0, 0.0);
    let up = V3d::new(0.0, -ys, 0.0);
    match view.projection {
        CameraProjection::Perspective => RwMatrix::new(
            right,
            up,
            V3d::new(0.5 + ox, 0.5 - oy, 1.0),
            V3d::new(-ox, oy, 0.0),
        ),
        CameraProjection::Parallel => RwMatrix::new(
            right,
            up,
            V3d::new(ox, -oy, 1.0),
            V3d::new(0.5 - ox, 0.5 + oy, 0.0),
        ),
    }
}

/// `RwCameraGetViewMatrix`: world space → camera clip space, `LTM⁻¹ × clip` (R-CA-2, see
/// [`clip_matrix`]). An error when the view parameters are invalid (R-CA-4) or the LTM is
/// singular.
pub fn view_matrix(ltm: &RwMatrix, view: &CameraView) -> Result<RwMatrix> {
    view.validate()?;
    let inv = ltm.invert()?;
    Ok(RwMatrix::multiply(&inv, &clip_matrix(view)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::matrix::CombineOp;

    fn persp(window: V2d, offset: V2d) -> CameraView {
        CameraView {
            view_window: window,
            view_offset: offset,
            near: 1.0,
            far: 100.0,
            projection: CameraProjection::Perspective,
        }
    }

    fn close(a: V3d, b: V3d) -> bool {
        (a - b).abs().max_element() <= 1e-4
    }

    #[test]
    fn r_ca_2_corner_order_and_positions() {
        let view = persp(V2d::new(1.0, 0.5), V2d::ZERO);
        let c = frustum_corners(&RwMatrix::IDENTITY, &view);
        // right = +x is the image's left: top-left = at + up·vw.y + right·vw.x.
        let expect = [
            V3d::new(1.0, 0.5, 1.0),
            V3d::new(-1.0, 0.5, 1.0),
            V3d::new(-1.0, -0.5, 1.0),
            V3d::new(1.0, -0.5, 1.0),
            V3d::new(100.0, 50.0, 100.0),
            V3d::new(-100.0, 50.0, 100.0),
            V3d::new(-100.0, -50.0, 100.0),
            V3d::new(100.0, -50.0, 100.0),
        ];
        for (got, want) in c.iter().zip(expect) {
            assert!(close(*got, want), "{got} != {want}");
        }
        let b = frustum_bounding_box(&RwMatrix::IDENTITY, &view);
        assert!(close(b.sup, V3d::new(100.0, 50.0, 100.0)));
        assert!(close(b.inf, V3d::new(-100.0, -50.0, 1.0)));
    }

    #[test]
    fn r_ca_2_view_offset_moves_apex() {
        // Offset (0, 1): apex moves by up·1 = (0,1,0); the window stays centred on at.
        let view = CameraView {
            near: 1.0,
            far: 2.0,
            ..persp(V2d::new(1.0, 1.0), V2d::new(0.0, 1.0))
        };
        let c = frustum_corners(&RwMatrix::IDENTITY, &view);
        // Near corners = apex + (window − off)·1 = the window itself.
        assert!(close(c[0], V3d::new(1.0, 1.0, 1.0)));
        assert!(close(c[2], V3d::new(-1.0, -1.0, 1.0)));
        // Far: apex (0,1,0) + 2·(window − (0,1,0)): TL (2, 1, 2), BR (−2, −3, 2).
        assert!(close(c[4], V3d::new(2.0, 1.0, 2.0)));
        assert!(close(c[6], V3d::new(-2.0, -3.0, 2.0)));
    }

    #[test]
    fn r_ca_2_parallel_corners() {
        let view = CameraView {
            near: 1.0,
            far: 10.0,
            projection: CameraProjection::Parallel,
            ..persp(V2d::new(2.0, 1.0), V2d::ZERO)
        };
        let c = frustum_corners(&RwMatrix::translation(V3d::new(0.0, 0.0, 5.0)), &view);
        assert!(close(c[0], V3d::new(2.0, 1.0, 6.0)));
        assert!(close(c[6], V3d::new(-2.0, -1.0, 15.0)));
    }

    #[test]
    fn r_ca_2_clip_mapping_zero_offset() {
        // Camera at (0,0,10) with identity rotation; local point (0.5, 0.25, 2), window (1,1):
        // x' = (2·1 − 0.5)/2 = 0.75, y' = (2·1 − 0.25)/2 = 0.875, z' = 2.
        let ltm = RwMatrix::translation(V3d::new(0.0, 0.0, 10.0));
        let view = persp(V2d::new(1.0, 1.0), V2d::ZERO);
        let vm = view_matrix(&ltm, &view).unwrap();
        let p = vm.transform_point(V3d::new(0.5, 0.25, 12.0));
        assert!(close(p, V3d::new(0.75, 0.875, 2.0)), "{p}");
        // Parallel: x' = (1 − 0.5)/2 = 0.25, y' = (1 − 0.25)/2 = 0.375.
        let view = CameraView {
            projection: CameraProjection::Parallel,
            ..view
        };
        let p = view_matrix(&ltm, &view)
            .unwrap()
            .transform_point(V3d::new(0.5, 0.25, 12.0));
        assert!(close(p, V3d::new(0.25, 0.375, 2.0)), "{p}");
    }

    #[test]
    fn r_ca_2_view_matrix_maps_corners_to_side_planes() {
        // A rotated, translated camera with an offset: every corner lands on x'/z' ∈ {0, 1}
        // and y'/z' ∈ {0, 1} (perspective) or x', y' ∈ {0, 1} (parallel), left/top = 0.
        let mut ltm = RwMatrix::rotation(V3d::new(1.0, 2.0, 0.5), 33.0).unwrap();
        ltm.translate(V3d::new(3.0, -4.0, 5.0), CombineOp::Postconcat);
        let expect = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)];
        for projection in [CameraProjection::Perspective, CameraProjection::Parallel] {
            let view = CameraView {
                view_window: V2d::new(0.7, 0.4),
                view_offset: V2d::new(0.3, -0.2),
                near: 0.5,
                far: 20.0,
                projection,
            };
            let vm = view_matrix(&ltm, &view).unwrap();
            let c = frustum_corners(&ltm, &view);
            for (i, &corner) in c.iter().enumerate() {
                let q = vm.transform_point(corner);
                let depth = if i < 4 { view.near } else { view.far };
                assert!((q.z - depth).abs() < 1e-3, "{projection:?} corner {i}: {q}");
                let (x, y) = match projection {
                    CameraProjection::Perspective => (q.x / q.z, q.y / q.z),
                    CameraProjection::Parallel => (q.x, q.y),
                };
                let (ex, ey) = expect[i % 4];
                assert!(
                    (x - ex).abs() < 1e-4 && (y - ey).abs() < 1e-4,
                    "{projection:?} corner {i}: ({x}, {y})"
                );
            }
        }
    }

    #[test]
    fn r_ca_3_planes_outward() {
        let view = persp(V2d::new(1.0, 1.0), V2d::ZERO);
        let planes = frustum_planes(&RwMatrix::IDENTITY, &view).unwrap();
        assert!(close(planes[PLANE_FAR].normal, V3d::Z));
        assert!((planes[PLANE_FAR].distance - 100.0).abs() < 1e-4);
        assert!(close(planes[PLANE_NEAR].normal, -V3d::Z));
        assert!((planes[PLANE_NEAR].distance + 1.0).abs() < 1e-4);
        let s = std::f32::consts::FRAC_1_SQRT_2;
        // Image right = −x side; top = +y.
        assert!(close(planes[PLANE_RIGHT].normal, V3d::new(-s, 0.0, -s)));
        assert!(close(planes[PLANE_LEFT].normal, V3d::new(s, 0.0, -s)));
        assert!(close(planes[PLANE_TOP].normal, V3d::new(0.0, s, -s)));
        assert!(close(planes[PLANE_BOTTOM].normal, V3d::new(0.0, -s, -s)));
        for p in &planes[2..] {
            assert!(p.distance.abs() < 1e-4);
        }
    }

    #[test]
    fn r_ca_3_mirrored_ltm_still_outward() {
        let view = persp(V2d::new(1.0, 1.0), V2d::ZERO);
        let ltm = RwMatrix::scaling(V3d::new(-1.0, 1.0, 1.0));
        let planes = frustum_planes(&ltm, &view).unwrap();
        let inside = Sphere {
            center: V3d::new(0.0, 0.0, 50.0),
            radius: 1.0,
        };
        assert_eq!(frustum_test_sphere(&planes, &inside), FrustumTest::Inside);
    }

    #[test]
    fn r_ca_4_invalid_views_rejected() {
        let good = persp(V2d::new(1.0, 1.0), V2d::ZERO);
        assert!(good.validate().is_ok());
        for bad in [
            CameraView { near: 0.0, ..good },
            CameraView { near: -1.0, ..good },
            CameraView { far: 1.0, ..good },
            CameraView {
                view_window: V2d::new(0.0, 1.0),
                ..good
            },
            CameraView {
                far: f32::INFINITY,
                ..good
            },
        ] {
            assert!(bad.validate().is_err(), "{bad:?}");
            assert!(frustum_planes(&RwMatrix::IDENTITY, &bad).is_err());
            assert!(view_matrix(&RwMatrix::IDENTITY, &bad).is_err());
        }
        let singular = RwMatrix::scaling(V3d::new(1.0, 0.0, 1.0));
        assert!(view_matrix(&singular, &good).is_err());
        assert_eq!(
            CameraProjection::from_raw(2).unwrap(),
            CameraProjection::Parallel
        );
        assert_eq!(CameraProjection::Perspective.raw(), 1);
        assert!(CameraProjection::from_raw(0).is_err());
    }
}
