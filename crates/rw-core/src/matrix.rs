//! `RwMatrix` operations (User Guide Volume I, §2.9): multiplication, combination with
//! `RwOpCombineType`, translation/scale/rotation builders, inversion, orthonormalisation, type
//! flags, point and vector transformation, and conversions to glam.
//!
//! **Convention.** RenderWare uses row vectors: a point is transformed as `p' = p·M =
//! p.x·right + p.y·up + p.z·at + pos` (R-MX-2), and `A × B` means "apply A, then B" (R-MX-1).
//! glam uses column vectors, so the same transform as an [`Affine3A`] has the columns
//! `right, up, at` and the translation `pos`; `RwMatrix::multiply(a, b)` equals glam's
//! `b_affine * a_affine`.
//!
//! **Flags.** Arithmetic never trusts the stored type flags (R-MX-5): every operation works from
//! the rows, and every matrix an operation produces gets flags recomputed from its rows with the
//! default tolerance ([`RwMatrix::classify`]), so they never claim more than the rows show.

use glam::{Affine3A, Mat3, Mat4, Quat, Vec3A};

use crate::error::{Error, Result};
use crate::types::{
    RwMatrix, V3d, MATRIX_INTERNAL_IDENTITY, MATRIX_TYPE_MASK, MATRIX_TYPE_NORMAL,
    MATRIX_TYPE_ORTHOGONAL, MATRIX_TYPE_ORTHONORMAL,
};

/// Default tolerance of `RwMatrixOptimize` (R-MX-5, \[DECISION\]).
pub const DEFAULT_TOLERANCE: f32 = 1e-5;

/// `RwOpCombineType`: how a transform is combined with a matrix (R-MX-3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CombineOp {
    /// `rwCOMBINEREPLACE` (0): `M = T`.
    Replace = 0,
    /// `rwCOMBINEPRECONCAT` (1): `M = T × M` — T acts first, in the object's own space.
    Preconcat = 1,
    /// `rwCOMBINEPOSTCONCAT` (2): `M = M × T` — T acts last, in the parent's (world) space.
    Postconcat = 2,
}

impl CombineOp {
    /// The `RwOpCombineType` value (0, 1 or 2).
    pub fn raw(self) -> u32 {
        self as u32
    }

    /// The combine type for an `RwOpCombineType` value; other values are an error.
    pub fn from_raw(raw: u32) -> Result<CombineOp> {
        match raw {
            0 => Ok(CombineOp::Replace),
            1 => Ok(CombineOp::Preconcat),
            2 => Ok(CombineOp::Postconcat),
            _ => Err(Error::usage(format!("invalid RwOpCombineType {raw}"))),
        }
    }
}

/// `RwMatrixTolerance`: the tolerances `RwMatrixOptimize` uses to classify a matrix (R-MX-5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MatrixTolerance {
    /// Rows count as unit length when `|length − 1| ≤ normal`.
    pub normal: f32,
    /// Rows count as perpendicular when `|dot| ≤ orthogonal` for every pair.
    pub orthogonal: f32,
    /// The matrix counts as identity when every element is within `identity` of I (pos 0).
    pub identity: f32,
}

impl Default for MatrixTolerance {
    /// 1e-5 for all three (R-MX-5).
    fn default() -> Self {
        MatrixTolerance {
            normal: DEFAULT_TOLERANCE,
            orthogonal: DEFAULT_TOLERANCE,
            identity: DEFAULT_TOLERANCE,
        }
    }
}

impl RwMatrix {
    /// A matrix from its rows, with type flags computed from them (`RwMatrixCreate` followed
    /// by setting the rows and `RwMatrixOptimize`).
    pub fn new(right: V3d, up: V3d, at: V3d, pos: V3d) -> RwMatrix {
        let mut m = RwMatrix {
            right,
            up,
            at,
            pos,
            flags: 0,
        };
        m.flags = m.classify(&MatrixTolerance::default());
        m
    }

    /// `RwMatrixSetIdentity`: the identity, flags ORTHONORMAL | INTERNALIDENTITY (0x20003).
    pub fn set_identity(&mut self) {
        *self = RwMatrix::IDENTITY;
    }

    /// The matrix `RwMatrixTranslate(m, v, rwCOMBINEREPLACE)` builds: rotation part identity,
    /// `pos = v`.
    pub fn translation(v: V3d) -> RwMatrix {
        RwMatrix::new(V3d::X, V3d::Y, V3d::Z, v)
    }

    /// The matrix `RwMatrixScale(m, v, rwCOMBINEREPLACE)` builds: `diag(v.x, v.y, v.z)`.
    pub fn scaling(v: V3d) -> RwMatrix {
        RwMatrix::new(
            V3d::new(v.x, 0.0, 0.0),
            V3d::new(0.0, v.y, 0.0),
            V3d::new(0.0, 0.0, v.z),
            V3d::ZERO,
        )
    }

    /// The matrix `RwMatrixRotate(m, axis, angle, rwCOMBINEREPLACE)` builds (R-MX-4): a
    /// right-handed rotation of `degrees` about `axis` (normalised here), counter-clockwise seen
    /// from the tip of the axis, `pos = 0`. A zero or non-finite axis is an error.
    pub fn rotation(axis: V3d, degrees: f32) -> Result<RwMatrix> {
        let len = axis.length();
        if !(len.is_finite() && len > 0.0 && degrees.is_finite()) {
            return Err(Error::usage(format!(
                "RwMatrixRotate: invalid axis {axis} or angle {degrees}"
            )));
        }
        let a = axis / len;
        let (s, c) = degrees.to_radians().sin_cos();
        let t = 1.0 - c;
        let (x, y, z) = (a.x, a.y, a.z);
        Ok(RwMatrix::new(
            V3d::new(t * x * x + c, t * x * y + s * z, t * x * z - s * y),
            V3d::new(t * x * y - s * z, t * y * y + c, t * y * z + s * x),
            V3d::new(t * x * z + s * y, t * y * z - s * x, t * z * z + c),
            V3d::ZERO,
        ))
    }

    /// `RwMatrixMultiply(dst, a, b)`: `a × b`, the transform that applies `a` first, then `b`
    /// (R-MX-1): `rot = a.rot · b.rot`, `pos = a.pos · b.rot + b.pos`.
    pub fn multiply(a: &RwMatrix, b: &RwMatrix) -> RwMatrix {
        RwMatrix::new(
            b.transform_vector(a.right),
            b.transform_vector(a.up),
            b.transform_vector(a.at),
            b.transform_point(a.pos),
        )
    }

    /// `RwMatrixTransform(m, t, op)`: combines `t` into this matrix (R-MX-3): REPLACE `m = t`
    /// (flags recomputed), PRECONCAT `m = t × m`, POSTCONCAT `m = m × t`.
    pub fn transform(&mut self, t: &RwMatrix, op: CombineOp) {
        *self = match op {
            CombineOp::Replace => RwMatrix::new(t.right, t.up, t.at, t.pos),
            CombineOp::Preconcat => RwMatrix::multiply(t, self),
            CombineOp::Postconcat => RwMatrix::multiply(self, t),
        };
    }

    /// `RwMatrixTranslate(m, v, op)`: combines the translation by `v` (R-MX-3).
    pub fn translate(&mut self, v: V3d, op: CombineOp) {
        self.transform(&RwMatrix::translation(v), op);
    }

    /// `RwMatrixScale(m, v, op)`: combines the scale `diag(v)` (R-MX-3).
    pub fn scale(&mut self, v: V3d, op: CombineOp) {
        self.transform(&RwMatrix::scaling(v), op);
    }

    /// `RwMatrixRotate(m, axis, angle, op)`: combines the rotation of `degrees` about `axis`
    /// (R-MX-3, R-MX-4). A zero or non-finite axis is an error and leaves the matrix unchanged.
    pub fn rotate(&mut self, axis: V3d, degrees: f32, op: CombineOp) -> Result<()> {
        let r = RwMatrix::rotation(axis, degrees)?;
        self.transform(&r, op);
        Ok(())
    }

    /// `_rwMatrixDeterminant`: the determinant of the 3×3 part, `right · (up × at)`.
    pub fn determinant(&self) -> f32 {
        self.right.dot(self.up.cross(self.at))
    }

    /// `RwMatrixInvert(dst, src)`: the inverse of the 4×3 transform (R-MX-6).
    ///
    /// When the rows are orthonormal (checked from the rows with the default tolerance, never
    /// from the stored flags) the rotation part is transposed and `pos' = −pos·Rᵀ`; otherwise
    /// the general inverse is used. A singular matrix — `|det|` not above `f32::EPSILON` times
    /// the product of the row lengths, or any non-finite element — is an error.
    pub fn invert(&self) -> Result<RwMatrix> {
        let m3 = Mat3::from_cols(self.right, self.up, self.at);
        let tol = MatrixTolerance::default();
        let inv3 = if self.classify(&tol) & MATRIX_TYPE_MASK == MATRIX_TYPE_ORTHONORMAL {
            m3.transpose()
        } else {
            let det = m3.determinant();
            let scale = self.right.length() * self.up.length() * self.at.length();
            if !(det.is_finite() && scale.is_finite() && det.abs() > f32::EPSILON * scale) {
                return Err(Error::usage(format!(
                    "RwMatrixInvert: singular matrix (determinant {det})"
                )));
            }
            m3.inverse()
        };
        let pos = -(inv3 * self.pos);
        let out = RwMatrix::new(inv3.x_axis, inv3.y_axis, inv3.z_axis, pos);
        if !(out.right.is_finite() && out.up.is_finite() && out.at.is_finite() && pos.is_finite()) {
            return Err(Error::usage("RwMatrixInvert: non-finite result"));
        }
        Ok(out)
    }

    /// `RwMatrixOrthoNormalize`: makes the 3×3 part orthonormal, keeping the direction of
    /// `at`, the plane of `at` and `up`, and the handedness (a mirrored matrix stays mirrored);
    /// `pos` is unchanged. Gram–Schmidt: `at' = |at|`, `up' = |up − (up·at')at'|`,
    /// `right' = ±(up' × at')`. An error (matrix unchanged) when `at` is zero or `up` is
    /// parallel to it.
    pub fn orthonormalize(&mut self) -> Result<()> {
        let at = self.at.normalize_or_zero();
        if at == V3d::ZERO {
            return Err(Error::usage("RwMatrixOrthoNormalize: zero at vector"));
        }
        let up = (self.up - self.up.dot(at) * at).normalize_or_zero();
        if up == V3d::ZERO {
            return Err(Error::usage(
                "RwMatrixOrthoNormalize: up is zero or parallel to at",
            ));
        }
        let mut right = up.cross(at);
        if self.right.dot(right) < 0.0 {
            right = -right;
        }
        *self = RwMatrix::new(right, up, at, self.pos);
        Ok(())
    }

    /// The type flags `RwMatrixOptimize` would set, computed from the rows (R-MX-5): NORMAL
    /// when every row has length 1 ± `tol.normal`, ORTHOGONAL when every pair of rows has
    /// `|dot| ≤ tol.orthogonal`, and INTERNALIDENTITY when in addition the 3×3 is I and
    /// `pos = 0` within `tol.identity`.
    pub fn classify(&self, tol: &MatrixTolerance) -> u32 {
        let rows = [self.right, self.up, self.at];
        let mut flags = 0;
        if rows.iter().all(|r| (r.length() - 1.0).abs() <= tol.normal) {
            flags |= MATRIX_TYPE_NORMAL;
        }
        let orthogonal = self.right.dot(self.up).abs() <= tol.orthogonal
            && self.right.dot(self.at).abs() <= tol.orthogonal
            && self.up.dot(self.at).abs() <= tol.orthogonal;
        if orthogonal {
            flags |= MATRIX_TYPE_ORTHOGONAL;
        }
        if flags == MATRIX_TYPE_ORTHONORMAL {
            let near = |a: V3d, b: V3d| (a - b).abs().max_element() <= tol.identity;
            if near(self.right, V3d::X)
                && near(self.up, V3d::Y)
                && near(self.at, V3d::Z)
                && near(self.pos, V3d::ZERO)
            {
                flags |= MATRIX_INTERNAL_IDENTITY;
            }
        }
        flags
    }

    /// `RwMatrixOptimize(m, tolerance)`: recomputes the type flags from the rows
    /// ([`RwMatrix::classify`]); `None` uses the default tolerance 1e-5. Flag bits other than
    /// the type mask and INTERNALIDENTITY are kept.
    pub fn optimize(&mut self, tolerance: Option<&MatrixTolerance>) {
        let tol = tolerance.copied().unwrap_or_default();
        let keep = self.flags & !(MATRIX_TYPE_MASK | MATRIX_INTERNAL_IDENTITY);
        self.flags = keep | self.classify(&tol);
    }

    /// `RwMatrixUpdate`: marks a matrix whose elements were written directly — clears the
    /// ORTHONORMAL and INTERNALIDENTITY bits.
    pub fn update(&mut self) {
        self.flags &= !(MATRIX_TYPE_ORTHONORMAL | MATRIX_INTERNAL_IDENTITY);
    }

    /// `RwMatrixQueryRotate(m, &axis, &angle, &center)`: the inverse of a rotation about a
    /// centre, `p·M = (p − center)·R + center`. Returns `(unit axis, angle in degrees in
    /// 0..=180, center)`; the centre is the one perpendicular to the axis (a translation along
    /// the axis has no centre and is ignored). Meaningful for matrices whose 3×3 part is a
    /// rotation (rows are normalised first). Without rotation the result is `(X, 0, 0)`.
    pub fn query_rotate(&self) -> (V3d, f32, V3d) {
        let m3 = Mat3::from_cols(
            self.right.normalize_or_zero(),
            self.up.normalize_or_zero(),
            self.at.normalize_or_zero(),
        );
        let mut q = Quat::from_mat3(&m3).normalize();
        if q.w < 0.0 {
            q = -q;
        }
        let v = V3d::new(q.x, q.y, q.z);
        let sin_half = v.length();
        if !sin_half.is_finite() || sin_half <= 1e-7 {
            return (V3d::X, 0.0, V3d::ZERO);
        }
        let axis = v / sin_half;
        let half = sin_half.atan2(q.w);
        let pos_perp = self.pos - self.pos.dot(axis) * axis;
        // pos = c − R·c for c ⊥ axis  ⇒  c = pos/2 + cot(θ/2)/2 · (axis × pos).
        let center = 0.5 * pos_perp + (0.5 * half.cos() / half.sin()) * axis.cross(pos_perp);
        (axis, (2.0 * half).to_degrees(), center)
    }

    /// `RwV3dTransformPoint`: `p·M = p.x·right + p.y·up + p.z·at + pos` (R-MX-2).
    pub fn transform_point(&self, p: V3d) -> V3d {
        p.x * self.right + p.y * self.up + p.z * self.at + self.pos
    }

    /// `RwV3dTransformVector`: `v·M` without `pos` (R-MX-2).
    pub fn transform_vector(&self, v: V3d) -> V3d {
        v.x * self.right + v.y * self.up + v.z * self.at
    }

    /// `RwV3dTransformPoints(out, in, n, m)`: `out[i] = in[i]·M`; the slices must have the
    /// same length.
    pub fn transform_points(&self, input: &[V3d], output: &mut [V3d]) -> Result<()> {
        check_lengths("RwV3dTransformPoints", input.len(), output.len())?;
        for (o, &p) in output.iter_mut().zip(input) {
            *o = self.transform_point(p);
        }
        Ok(())
    }

    /// `RwV3dTransformVectors(out, in, n, m)`: `out[i] = in[i]·M` without `pos`; the slices
    /// must have the same length.
    pub fn transform_vectors(&self, input: &[V3d], output: &mut [V3d]) -> Result<()> {
        check_lengths("RwV3dTransformVectors", input.len(), output.len())?;
        for (o, &v) in output.iter_mut().zip(input) {
            *o = self.transform_vector(v);
        }
        Ok(())
    }

    /// `RwV3dTransformPoints` with `out == in`: transforms the points in place.
    pub fn transform_points_in_place(&self, points: &mut [V3d]) {
        for p in points {
            *p = self.transform_point(*p);
        }
    }

    /// `RwV3dTransformVectors` with `out == in`: transforms the vectors in place.
    pub fn transform_vectors_in_place(&self, vectors: &mut [V3d]) {
        for v in vectors {
            *v = self.transform_vector(*v);
        }
    }

    /// The same transform as a glam [`Affine3A`] (column vectors): columns `right, up, at`,
    /// translation `pos`, so `affine.transform_point3(p) == m.transform_point(p)`.
    pub fn to_affine(&self) -> Affine3A {
        Affine3A::from_cols(
            Vec3A::from(self.right),
            Vec3A::from(self.up),
            Vec3A::from(self.at),
            Vec3A::from(self.pos),
        )
    }

    /// The matrix of a glam [`Affine3A`] (inverse of [`RwMatrix::to_affine`]); flags are
    /// computed from the rows.
    pub fn from_affine(a: &Affine3A) -> RwMatrix {
        RwMatrix::new(
            a.matrix3.x_axis.into(),
            a.matrix3.y_axis.into(),
            a.matrix3.z_axis.into(),
            a.translation.into(),
        )
    }

    /// The same transform as a glam [`Mat4`] (column vectors): columns `(right, 0)`, `(up, 0)`,
    /// `(at, 0)`, `(pos, 1)`. Its column-major storage equals RenderWare's row-major 4×4 with
    /// the implied last column (0, 0, 0, 1).
    pub fn to_mat4(&self) -> Mat4 {
        Mat4::from_cols(
            self.right.extend(0.0),
            self.up.extend(0.0),
            self.at.extend(0.0),
            self.pos.extend(1.0),
        )
    }

    /// The matrix of a glam [`Mat4`] (inverse of [`RwMatrix::to_mat4`]): the `w` components
    /// of the columns (RenderWare's implied last column) are ignored; flags are computed.
    pub fn from_mat4(m: &Mat4) -> RwMatrix {
        RwMatrix::new(
            m.x_axis.truncate(),
            m.y_axis.truncate(),
            m.z_axis.truncate(),
            m.w_axis.truncate(),
        )
    }
}

impl From<RwMatrix> for Affine3A {
    /// [`RwMatrix::to_affine`].
    fn from(m: RwMatrix) -> Affine3A {
        m.to_affine()
    }
}

impl From<Affine3A> for RwMatrix {
    /// [`RwMatrix::from_affine`].
    fn from(a: Affine3A) -> RwMatrix {
        RwMatrix::from_affine(&a)
    }
}

impl From<RwMatrix> for Mat4 {
    /// [`RwMatrix::to_mat4`].
    fn from(m: RwMatrix) -> Mat4 {
        m.to_mat4()
    }
}

impl From<Mat4> for RwMatrix {
    /// [`RwMatrix::from_mat4`].
    fn from(m: Mat4) -> RwMatrix {
        RwMatrix::from_mat4(&m)
    }
}

fn check_lengths(what: &str, input: usize, output: usize) -> Result<()> {
    if input == output {
        Ok(())
    } else {
        Err(Error::usage(format!(
            "{what}: input has {input} elements, output {output}"
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::types::MATRIX_TYPE_ORTHOGONAL;

    const EPS: f32 = 1e-5;

    fn close(a: V3d, b: V3d) -> bool {
        (a - b).abs().max_element() <= EPS
    }

    fn assert_close(a: V3d, b: V3d) {
        assert!(close(a, b), "{a} != {b}");
    }

    fn assert_identity(m: &RwMatrix) {
        assert_close(m.right, V3d::X);
        assert_close(m.up, V3d::Y);
        assert_close(m.at, V3d::Z);
        assert_close(m.pos, V3d::ZERO);
    }

    /// A general (non-orthogonal, translated) matrix with determinant 2·3·4 = 24 + shear.
    fn general() -> RwMatrix {
        RwMatrix::new(
            V3d::new(2.0, 0.5, 0.0),
            V3d::new(0.0, 3.0, 1.0),
            V3d::new(0.25, 0.0, 4.0),
            V3d::new(5.0, -6.0, 7.0),
        )
    }

    #[test]
    fn r_mx_1_multiply_applies_a_first() {
        let a = RwMatrix::translation(V3d::new(1.0, 0.0, 0.0));
        let b = RwMatrix::scaling(V3d::new(2.0, 3.0, 4.0));
        let c = RwMatrix::multiply(&a, &b);
        // (0,0,0) translated to (1,0,0), then scaled to (2,0,0).
        assert_close(c.pos, V3d::new(2.0, 0.0, 0.0));
        assert_close(c.right, V3d::new(2.0, 0.0, 0.0));
        let d = RwMatrix::multiply(&b, &a);
        assert_close(d.pos, V3d::new(1.0, 0.0, 0.0));
        // (1,1,1) through a then b: (2,1,1) → (4,3,4).
        assert_close(c.transform_point(V3d::ONE), V3d::new(4.0, 3.0, 4.0));
    }

    #[test]
    fn r_mx_2_point_and_vector() {
        let m = general();
        let p = V3d::new(1.0, 2.0, 3.0);
        // 1·(2,0.5,0) + 2·(0,3,1) + 3·(0.25,0,4) = (2.75, 6.5, 14); + pos (5,-6,7).
        assert_close(m.transform_vector(p), V3d::new(2.75, 6.5, 14.0));
        assert_close(m.transform_point(p), V3d::new(7.75, 0.5, 21.0));
        let mut out = [V3d::ZERO; 2];
        m.transform_points(&[p, V3d::ZERO], &mut out).unwrap();
        assert_close(out[0], V3d::new(7.75, 0.5, 21.0));
        assert_close(out[1], V3d::new(5.0, -6.0, 7.0));
        m.transform_vectors(&[p, V3d::ZERO], &mut out).unwrap();
        assert_close(out[0], V3d::new(2.75, 6.5, 14.0));
        assert_close(out[1], V3d::ZERO);
        assert!(m.transform_points(&[p], &mut out).is_err());
        let mut pts = [p];
        m.transform_points_in_place(&mut pts);
        assert_close(pts[0], V3d::new(7.75, 0.5, 21.0));
        let mut vs = [p];
        m.transform_vectors_in_place(&mut vs);
        assert_close(vs[0], V3d::new(2.75, 6.5, 14.0));
    }

    #[test]
    fn r_mx_3_combine_ops() {
        // M = scale 2; PRECONCAT translate (1,0,0): translate first, then scale → pos (2,0,0).
        let mut m = RwMatrix::scaling(V3d::splat(2.0));
        m.translate(V3d::X, CombineOp::Preconcat);
        assert_close(m.pos, V3d::new(2.0, 0.0, 0.0));
        // POSTCONCAT: scale first, then translate → pos (1,0,0).
        let mut m = RwMatrix::scaling(V3d::splat(2.0));
        m.translate(V3d::X, CombineOp::Postconcat);
        assert_close(m.pos, V3d::new(1.0, 0.0, 0.0));
        assert_close(m.right, V3d::new(2.0, 0.0, 0.0));
        // REPLACE: only the translation, rotation part identity.
        m.translate(V3d::new(0.0, 3.0, 0.0), CombineOp::Replace);
        assert_close(m.right, V3d::X);
        assert_close(m.up, V3d::Y);
        assert_close(m.at, V3d::Z);
        assert_close(m.pos, V3d::new(0.0, 3.0, 0.0));
        assert_eq!(m.flags, MATRIX_TYPE_ORTHONORMAL);
        assert_eq!(CombineOp::from_raw(2).unwrap(), CombineOp::Postconcat);
        assert_eq!(CombineOp::Preconcat.raw(), 1);
        assert!(CombineOp::from_raw(3).is_err());
    }

    #[test]
    fn r_mx_4_rotation_formula() {
        // Axis is normalised: (0,0,5) is +z.
        let m = RwMatrix::rotation(V3d::new(0.0, 0.0, 5.0), 90.0).unwrap();
        assert_close(m.right, V3d::new(0.0, 1.0, 0.0));
        assert_close(m.up, V3d::new(-1.0, 0.0, 0.0));
        assert_close(m.at, V3d::new(0.0, 0.0, 1.0));
        // Rotate(X, 90°): y → z, z → −y.
        let m = RwMatrix::rotation(V3d::X, 90.0).unwrap();
        assert_close(m.transform_vector(V3d::Y), V3d::Z);
        assert_close(m.transform_vector(V3d::Z), -V3d::Y);
        // Rotate(Y, 90°): z → x, x → −z.
        let m = RwMatrix::rotation(V3d::Y, 90.0).unwrap();
        assert_close(m.transform_vector(V3d::Z), V3d::X);
        assert_close(m.transform_vector(V3d::X), -V3d::Z);
        // 120° about (1,1,1) cycles the axes x → y → z.
        let m = RwMatrix::rotation(V3d::ONE, 120.0).unwrap();
        assert_close(m.right, V3d::Y);
        assert_close(m.up, V3d::Z);
        assert_close(m.at, V3d::X);
        assert_eq!(m.flags, MATRIX_TYPE_ORTHONORMAL);
        assert!(RwMatrix::rotation(V3d::ZERO, 10.0).is_err());
        assert!(RwMatrix::rotation(V3d::new(f32::NAN, 0.0, 1.0), 10.0).is_err());
        let mut m = RwMatrix::IDENTITY;
        assert!(m.rotate(V3d::ZERO, 1.0, CombineOp::Postconcat).is_err());
        assert_eq!(m, RwMatrix::IDENTITY);
    }

    #[test]
    fn r_mx_5_optimize_flags() {
        let mut m = RwMatrix::IDENTITY;
        m.flags = 0;
        m.optimize(None);
        assert_eq!(m.flags, 0x20003);

        let mut m = RwMatrix::scaling(V3d::splat(2.0));
        m.flags = 0;
        m.optimize(None);
        assert_eq!(m.flags, MATRIX_TYPE_ORTHOGONAL);

        let mut m = RwMatrix::scaling(V3d::new(1.0, 2.0, 3.0));
        m.optimize(None);
        assert_eq!(m.flags, 0x2);

        // Unit rows, not perpendicular: NORMAL only.
        let s = std::f32::consts::FRAC_1_SQRT_2;
        let mut m = RwMatrix::IDENTITY;
        m.up = V3d::new(s, s, 0.0);
        m.optimize(None);
        assert_eq!(m.flags, MATRIX_TYPE_NORMAL);

        // Translated: orthonormal but not identity.
        let mut m = RwMatrix::translation(V3d::new(0.0, 0.0, 1.0));
        m.optimize(None);
        assert_eq!(m.flags, 0x3);

        // Tolerance 1e-5: 1 + 5e-6 is unit, 1 + 5e-5 is not.
        let mut m = RwMatrix::IDENTITY;
        m.right = V3d::new(1.000005, 0.0, 0.0);
        m.optimize(None);
        assert_eq!(m.flags, 0x20003);
        m.right = V3d::new(1.00005, 0.0, 0.0);
        m.optimize(None);
        assert_eq!(m.flags, 0x2);
        // A coarser tolerance accepts it.
        let tol = MatrixTolerance {
            normal: 1e-3,
            orthogonal: 1e-3,
            identity: 1e-3,
        };
        m.optimize(Some(&tol));
        assert_eq!(m.flags, 0x20003);

        // Other bits are kept.
        let mut m = RwMatrix::IDENTITY;
        m.flags = 0x100;
        m.optimize(None);
        assert_eq!(m.flags, 0x20103);
    }

    #[test]
    fn r_mx_5_update_clears_type_and_identity() {
        let mut m = RwMatrix::IDENTITY;
        m.flags |= 0x100;
        m.update();
        assert_eq!(m.flags, 0x100);
    }

    #[test]
    fn r_mx_5_arithmetic_ignores_stored_flags() {
        // A scaled matrix that claims to be orthonormal identity must still invert generally.
        let mut m = RwMatrix::scaling(V3d::splat(2.0));
        m.flags = 0x20003;
        let inv = m.invert().unwrap();
        assert_close(inv.right, V3d::new(0.5, 0.0, 0.0));
        let p = RwMatrix::multiply(&m, &RwMatrix::translation(V3d::X));
        assert_close(p.right, V3d::new(2.0, 0.0, 0.0));
        assert_eq!(p.flags, 0x2);
    }

    #[test]
    fn r_mx_6_invert_general() {
        let m = general();
        let inv = m.invert().unwrap();
        assert_identity(&RwMatrix::multiply(&inv, &m));
        assert_identity(&RwMatrix::multiply(&m, &inv));
        // Scale (2,4,8) translated by (2,4,8): inverse scale (0.5,0.25,0.125), pos −(1,1,1)…
        let mut s = RwMatrix::scaling(V3d::new(2.0, 4.0, 8.0));
        s.translate(V3d::new(2.0, 4.0, 8.0), CombineOp::Postconcat);
        let inv = s.invert().unwrap();
        assert_close(inv.right, V3d::new(0.5, 0.0, 0.0));
        assert_close(inv.up, V3d::new(0.0, 0.25, 0.0));
        assert_close(inv.at, V3d::new(0.0, 0.0, 0.125));
        assert_close(inv.pos, V3d::new(-1.0, -1.0, -1.0));
    }

    #[test]
    fn r_mx_6_invert_orthonormal() {
        let mut m = RwMatrix::rotation(V3d::Z, 90.0).unwrap();
        m.translate(V3d::new(1.0, 2.0, 3.0), CombineOp::Postconcat);
        let inv = m.invert().unwrap();
        // Transpose of the rotation: right (0,-1,0), up (1,0,0); pos = −pos·Rᵀ = (−2, 1, −3).
        assert_close(inv.right, V3d::new(0.0, -1.0, 0.0));
        assert_close(inv.up, V3d::new(1.0, 0.0, 0.0));
        assert_close(inv.at, V3d::Z);
        assert_close(inv.pos, V3d::new(-2.0, 1.0, -3.0));
        assert_identity(&RwMatrix::multiply(&m, &inv));
    }

    #[test]
    fn r_mx_6_invert_singular_is_error() {
        let m = RwMatrix::new(
            V3d::new(1.0, 0.0, 0.0),
            V3d::new(0.0, 1.0, 0.0),
            V3d::new(1.0, 1.0, 0.0),
            V3d::ZERO,
        );
        assert!(m.invert().is_err());
        assert!(RwMatrix::scaling(V3d::new(1.0, 0.0, 1.0)).invert().is_err());
        let mut nan = RwMatrix::IDENTITY;
        nan.pos.x = f32::NAN;
        assert!(nan.invert().is_err());
    }

    #[test]
    fn determinant_of_mirror_and_scale() {
        assert_eq!(
            RwMatrix::scaling(V3d::new(2.0, 3.0, 4.0)).determinant(),
            24.0
        );
        assert_eq!(
            RwMatrix::scaling(V3d::new(-1.0, 1.0, 1.0)).determinant(),
            -1.0
        );
    }

    #[test]
    fn orthonormalize_keeps_at_and_handedness() {
        let mut m = RwMatrix::new(
            V3d::new(2.0, 0.1, 0.0),
            V3d::new(0.0, 3.0, 3.0),
            V3d::new(0.0, 0.0, 5.0),
            V3d::new(1.0, 2.0, 3.0),
        );
        m.orthonormalize().unwrap();
        assert_close(m.at, V3d::Z);
        assert_close(m.up, V3d::Y);
        assert_close(m.right, V3d::X);
        assert_close(m.pos, V3d::new(1.0, 2.0, 3.0));
        assert_eq!(m.flags, MATRIX_TYPE_ORTHONORMAL);
        // Mirrored input stays mirrored.
        let mut m = RwMatrix::scaling(V3d::new(-2.0, 1.0, 1.0));
        m.orthonormalize().unwrap();
        assert_close(m.right, -V3d::X);
        let mut bad = RwMatrix::IDENTITY;
        bad.up = V3d::new(0.0, 0.0, 2.0);
        assert!(bad.orthonormalize().is_err());
        assert_eq!(bad.up, V3d::new(0.0, 0.0, 2.0));
    }

    #[test]
    fn query_rotate_inverts_rotate_about_center() {
        // Rotation of 90° about +z through the centre (1, 0, 0):
        // M = T(−c) × R × T(c).
        let mut m = RwMatrix::translation(V3d::new(-1.0, 0.0, 0.0));
        m.rotate(V3d::Z, 90.0, CombineOp::Postconcat).unwrap();
        m.translate(V3d::new(1.0, 0.0, 0.0), CombineOp::Postconcat);
        // The origin goes to (1,−1,0): (0,0,0) − c = (−1,0,0), rotated (0,−1,0), + c.
        assert_close(m.pos, V3d::new(1.0, -1.0, 0.0));
        let (axis, angle, center) = m.query_rotate();
        assert_close(axis, V3d::Z);
        assert!((angle - 90.0).abs() < 1e-3, "{angle}");
        assert_close(center, V3d::new(1.0, 0.0, 0.0));

        // 270° about +z is reported as 90° about −z.
        let m = RwMatrix::rotation(V3d::Z, 270.0).unwrap();
        let (axis, angle, center) = m.query_rotate();
        assert_close(axis, -V3d::Z);
        assert!((angle - 90.0).abs() < 1e-3, "{angle}");
        assert_close(center, V3d::ZERO);

        let m = RwMatrix::rotation(V3d::new(1.0, 2.0, 2.0), 40.0).unwrap();
        let (axis, angle, _) = m.query_rotate();
        assert_close(axis, V3d::new(1.0, 2.0, 2.0) / 3.0);
        assert!((angle - 40.0).abs() < 1e-3, "{angle}");

        assert_eq!(RwMatrix::IDENTITY.query_rotate(), (V3d::X, 0.0, V3d::ZERO));
    }

    #[test]
    fn glam_conversions_keep_row_vector_meaning() {
        let m = general();
        let p = V3d::new(1.0, 2.0, 3.0);
        let a = m.to_affine();
        assert_close(a.transform_point3(p), V3d::new(7.75, 0.5, 21.0));
        let back = RwMatrix::from_affine(&a);
        assert_eq!(
            (back.right, back.up, back.at, back.pos),
            (m.right, m.up, m.at, m.pos)
        );
        let m4 = m.to_mat4();
        assert_close(m4.transform_point3(p), V3d::new(7.75, 0.5, 21.0));
        // Column-major storage of the Mat4 = RenderWare's rows with the implied column.
        assert_eq!(
            &m4.to_cols_array()[..8],
            &[2.0, 0.5, 0.0, 0.0, 0.0, 3.0, 1.0, 0.0]
        );
        let back = RwMatrix::from(m4);
        assert_eq!(back.pos, V3d::new(5.0, -6.0, 7.0));
        // multiply(a, b) == glam b * a.
        let t = RwMatrix::translation(V3d::X);
        let r = RwMatrix::rotation(V3d::Z, 90.0).unwrap();
        let glam = Affine3A::from(r) * Affine3A::from(t);
        let rw = RwMatrix::multiply(&t, &r);
        assert_close(glam.transform_point3(V3d::ZERO), rw.pos);
        assert_close(rw.pos, V3d::new(0.0, 1.0, 0.0));
    }
}

/// `RwMatrixStreamRead`: a matrix chunk (0x0D, L-25) — a Struct of 52 bytes: right, up, at,
/// pos, then the type flags.
pub fn stream_read(c: &crate::stream::ChunkRef<'_>) -> Result<RwMatrix> {
    let s = crate::stream::ContainerReader::new(c).find_struct()?;
    let mut r = s.reader();
    let m = RwMatrix {
        right: r.v3d()?,
        up: r.v3d()?,
        at: r.v3d()?,
        pos: r.v3d()?,
        flags: r.u32()?,
    };
    if !r.is_empty() {
        return Err(r.invalid(format!("{} bytes after the matrix", r.remaining())));
    }
    Ok(m)
}

/// `RwMatrixStreamWrite`: the matrix chunk with the given stamp (`RwMatrixStreamGetSize` =
/// 12 + 12 + 52 bytes).
pub fn stream_write(
    m: &RwMatrix,
    library_id: crate::stream::LibraryId,
    w: &mut crate::stream::Writer,
) {
    let outer = w.begin(crate::stream::ids::MATRIX, library_id);
    let inner = w.begin(crate::stream::ids::STRUCT, library_id);
    for v in [m.right, m.up, m.at, m.pos] {
        w.v3d(v);
    }
    w.u32(m.flags);
    w.end(inner);
    w.end(outer);
}

#[cfg(test)]
mod stream_tests {
    use super::*;

    /// L-25: the matrix chunk holds a 52-byte Struct and reads back bit for bit.
    #[test]
    fn l_25_matrix_chunk() {
        let mut m = RwMatrix::rotation(V3d::Z, 30.0).unwrap();
        m.pos = V3d::new(1.0, -0.0, 3.5);
        m.flags = 0x20003;
        let mut w = crate::stream::Writer::new();
        stream_write(&m, crate::stream::LibraryId::DEFAULT, &mut w);
        let b = w.into_bytes();
        assert_eq!(b.len(), 12 + 12 + 52);
        assert_eq!(&b[0..8], &[0x0D, 0, 0, 0, 64, 0, 0, 0]);
        let c = crate::stream::Reader::new(&b, 0).chunk().unwrap();
        let back = stream_read(&c).unwrap();
        assert_eq!(back, m);
        assert_eq!(back.pos.y.to_bits(), (-0.0f32).to_bits());
    }
}
