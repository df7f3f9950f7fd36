//! Fundamental types of RenderWare Graphics (User Guide Volume I, ch. 2): `RwV2d`, `RwV3d`,
//! `RwRGBA`, `RwRGBAReal`, `RwSphere`, `RwBBox`, `RwSurfaceProperties`, `RwTexCoords`.
//!
//! Vectors are glam types (`RwV3d` = [`glam::Vec3`], `RwV2d` = [`glam::Vec2`]); the small
//! RenderWare-specific structs are defined here. Floats are always moved as bit patterns by the
//! stream code (R-ST-13), so `-0.0` and NaN payloads survive a round trip.

pub use glam::{Vec2, Vec3};

/// `RwV3d`: glam's `Vec3`, whose operators and methods stand for `RwV3dAdd`, `RwV3dSub`,
/// `RwV3dScale`, `RwV3dIncrementScaled`, `RwV3dDotProduct`, `RwV3dCrossProduct`,
/// `RwV3dLength`, `RwV3dNormalize` and `RwV3dNegate`.
pub type V3d = Vec3;
/// `RwV2d`.
pub type V2d = Vec2;

/// `RwTexCoords`: one texture coordinate pair (u, v).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TexCoords {
    /// u.
    pub u: f32,
    /// v.
    pub v: f32,
}

/// `RwRGBA`: a colour of four bytes, in stream order r, g, b, a.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct Rgba {
    /// Red.
    pub r: u8,
    /// Green.
    pub g: u8,
    /// Blue.
    pub b: u8,
    /// Alpha.
    pub a: u8,
}

impl Rgba {
    /// A colour from its components.
    pub const fn new(r: u8, g: u8, b: u8, a: u8) -> Self {
        Rgba { r, g, b, a }
    }
    /// Opaque white (255, 255, 255, 255).
    pub const WHITE: Rgba = Rgba::new(255, 255, 255, 255);
}

/// `RwRGBAReal`: a colour with float components in 0..1.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RgbaReal {
    /// Red.
    pub r: f32,
    /// Green.
    pub g: f32,
    /// Blue.
    pub b: f32,
    /// Alpha.
    pub a: f32,
}

/// `RwSphere`: a bounding sphere.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sphere {
    /// Centre.
    pub center: V3d,
    /// Radius.
    pub radius: f32,
}

/// `RwBBox`: an axis-aligned box; `sup` holds the maxima, `inf` the minima.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BBox {
    /// Maxima.
    pub sup: V3d,
    /// Minima.
    pub inf: V3d,
}

impl BBox {
    /// `RwBBoxCalculate`: the box of a set of points (`None` when there are none).
    pub fn calculate(points: &[V3d]) -> Option<BBox> {
        let first = *points.first()?;
        let mut b = BBox {
            sup: first,
            inf: first,
        };
        for &p in &points[1..] {
            b.add_point(p);
        }
        Some(b)
    }

    /// `RwBBoxInitialize`: a box holding exactly one point.
    pub fn initialize(p: V3d) -> BBox {
        BBox { sup: p, inf: p }
    }

    /// `RwBBoxAddPoint`: grows the box to include `p`.
    pub fn add_point(&mut self, p: V3d) {
        self.sup = self.sup.max(p);
        self.inf = self.inf.min(p);
    }

    /// `RwBBoxContainsPoint`: whether `p` lies inside the box (boundary included).
    pub fn contains_point(&self, p: V3d) -> bool {
        p.cmpge(self.inf).all() && p.cmple(self.sup).all()
    }
}

/// `RwSurfaceProperties`: lighting coefficients of a material (or, before 3.4, a geometry).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceProperties {
    /// Ambient reflection coefficient.
    pub ambient: f32,
    /// Specular reflection coefficient (unused by RenderWare's lighting).
    pub specular: f32,
    /// Diffuse reflection coefficient.
    pub diffuse: f32,
}

impl Default for SurfaceProperties {
    /// (1, 1, 1), the default of `RpMaterialCreate`.
    fn default() -> Self {
        SurfaceProperties {
            ambient: 1.0,
            specular: 1.0,
            diffuse: 1.0,
        }
    }
}

/// `RwMatrix`: rows right, up, at, pos (row vectors, `p' = p·M`) and the type flags.
///
/// Stream layouts (frame list, matrix chunk) keep the flags word raw; arithmetic never trusts
/// it (R-MX-5). Operations are in [`crate::matrix`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RwMatrix {
    /// First row: the x axis (`RwMatrixGetRight`).
    pub right: V3d,
    /// Second row: the y axis (`RwMatrixGetUp`).
    pub up: V3d,
    /// Third row: the z axis (`RwMatrixGetAt`).
    pub at: V3d,
    /// Fourth row: the translation (`RwMatrixGetPos`).
    pub pos: V3d,
    /// `rwMATRIXTYPENORMAL 0x1`, `rwMATRIXTYPEORTHOGONAL 0x2`, `rwMATRIXINTERNALIDENTITY 0x20000`.
    pub flags: u32,
}

/// `rwMATRIXTYPENORMAL`: rows have unit length.
pub const MATRIX_TYPE_NORMAL: u32 = 0x1;
/// `rwMATRIXTYPEORTHOGONAL`: rows are mutually perpendicular.
pub const MATRIX_TYPE_ORTHOGONAL: u32 = 0x2;
/// `rwMATRIXTYPEORTHONORMAL`.
pub const MATRIX_TYPE_ORTHONORMAL: u32 = 0x3;
/// `rwMATRIXTYPEMASK`.
pub const MATRIX_TYPE_MASK: u32 = 0x3;
/// `rwMATRIXINTERNALIDENTITY`.
pub const MATRIX_INTERNAL_IDENTITY: u32 = 0x20000;

impl RwMatrix {
    /// The identity matrix with flags ORTHONORMAL | INTERNALIDENTITY (0x20003), as
    /// `RwMatrixSetIdentity` leaves it.
    pub const IDENTITY: RwMatrix = RwMatrix {
        right: Vec3::X,
        up: Vec3::Y,
        at: Vec3::Z,
        pos: Vec3::ZERO,
        flags: MATRIX_TYPE_ORTHONORMAL | MATRIX_INTERNAL_IDENTITY,
    };
}

impl Default for RwMatrix {
    fn default() -> Self {
        RwMatrix::IDENTITY
    }
}
