//! RtQuat — quaternions (User Guide Volume II, §16.2).
//!
//! An `RtQuat` is `(imag, real)`: an imaginary vector part and a real scalar part, stored and
//! streamed as `imag.x, imag.y, imag.z, real`. That is exactly the memory order of
//! [`glam::Quat`] (`x, y, z, w`), so rwkit uses glam's type as `RtQuat` ([`RtQuat`]) and keeps
//! RenderWare's operations here as small free functions with RenderWare's exact formulas
//! (spec §3.4), written out component by component so results do not depend on glam's SIMD
//! paths. The functions never normalise behind the caller's back: like RenderWare, non-unit
//! quaternions stay non-unit (the modulus is the scale, §16.2.1).
//!
//! Argument order follows RenderWare with the result returned instead of written through the
//! first pointer: `RtQuatMultiply(out, a, b)` is [`multiply(a, b)`](multiply).

use glam::{Quat, Vec3};
use rw_core::error::{Error, Result};
use rw_core::matrix::CombineOp;
use rw_core::types::{RwMatrix, MATRIX_TYPE_ORTHOGONAL, MATRIX_TYPE_ORTHONORMAL};

/// `RtQuat`: `imag` = `(x, y, z)`, `real` = `w`.
pub type RtQuat = Quat;

/// `RtQuatInit(q, x, y, z, w)`: a quaternion from its components, the real part **last**.
pub fn init(x: f32, y: f32, z: f32, w: f32) -> Quat {
    Quat::from_xyzw(x, y, z, w)
}

/// An `RtQuat` from its `imag` and `real` members (`q.imag = v; q.real = r`).
pub fn from_parts(imag: Vec3, real: f32) -> Quat {
    Quat::from_xyzw(imag.x, imag.y, imag.z, real)
}

/// The `imag` member of an `RtQuat`.
pub fn imag(q: Quat) -> Vec3 {
    Vec3::new(q.x, q.y, q.z)
}

/// The `real` member of an `RtQuat`.
pub fn real(q: Quat) -> f32 {
    q.w
}

/// `RtQuatAssign(to, from)`: a copy of `q`.
pub fn assign(q: Quat) -> Quat {
    q
}

/// `RtQuatConjugate(out, q)`: `(−imag, real)`.
pub fn conjugate(q: Quat) -> Quat {
    Quat::from_xyzw(-q.x, -q.y, -q.z, q.w)
}

/// `RtQuatNegate(out, q)`: the additive inverse `(−imag, −real)`.
#[inline]
pub fn negate(q: Quat) -> Quat {
    Quat::from_xyzw(-q.x, -q.y, -q.z, -q.w)
}

/// `RtQuatAdd(out, a, b)`: `a + b`.
#[inline]
pub fn add(a: Quat, b: Quat) -> Quat {
    Quat::from_xyzw(a.x + b.x, a.y + b.y, a.z + b.z, a.w + b.w)
}

/// `RtQuatSub(out, a, b)`: `a − b`.
pub fn sub(a: Quat, b: Quat) -> Quat {
    Quat::from_xyzw(a.x - b.x, a.y - b.y, a.z - b.z, a.w - b.w)
}

/// `RtQuatIncrement(a, b)`: `a += b`.
pub fn increment(a: &mut Quat, b: Quat) {
    *a = add(*a, b);
}

/// `RtQuatDecrement(a, b)`: `a −= b` (named in the User Guide's table; absent from the 3.7
/// header, §8-A8).
pub fn decrement(a: &mut Quat, b: Quat) {
    *a = sub(*a, b);
}

/// `RtQuatIncrementRealPart(out, s, q)`: `q` with `real + s`.
pub fn increment_real_part(q: Quat, s: f32) -> Quat {
    Quat::from_xyzw(q.x, q.y, q.z, q.w + s)
}

/// `RtQuatDecrementRealPart(out, s, q)`: `q` with `real − s`.
pub fn decrement_real_part(q: Quat, s: f32) -> Quat {
    Quat::from_xyzw(q.x, q.y, q.z, q.w - s)
}

/// `RtQuatScale(out, q, s)`: `(s·imag, s·real)`.
#[inline]
pub fn scale(q: Quat, s: f32) -> Quat {
    Quat::from_xyzw(q.x * s, q.y * s, q.z * s, q.w * s)
}

/// The 4D dot product `a·b` of two `RtQuat`s (`RtQuatSetupSlerpCache`'s cosine).
#[inline]
pub fn dot(a: Quat, b: Quat) -> f32 {
    a.x * b.x + a.y * b.y + a.z * b.z + a.w * b.w
}

/// `RtQuatMultiply(out, a, b)`: the non-commutative product `a ⊗ b`:
/// `real = wa·wb − va·vb`, `imag = va × vb + wa·vb + wb·va`. As rotations, `a ⊗ b` applies `b`
/// first, then `a`.
pub fn multiply(a: Quat, b: Quat) -> Quat {
    let (ax, ay, az, aw) = (a.x, a.y, a.z, a.w);
    let (bx, by, bz, bw) = (b.x, b.y, b.z, b.w);
    Quat::from_xyzw(
        (ay * bz - az * by) + aw * bx + bw * ax,
        (az * bx - ax * bz) + aw * by + bw * ay,
        (ax * by - ay * bx) + aw * bz + bw * az,
        aw * bw - (ax * bx + ay * by + az * bz),
    )
}

/// `RtQuatSquare(out, q)`: `q ⊗ q`.
pub fn square(q: Quat) -> Quat {
    multiply(q, q)
}

/// `RtQuatModulusSquared(q)`: `real² + |imag|²`.
pub fn modulus_squared(q: Quat) -> f32 {
    q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w
}

/// `RtQuatModulus(q)`: `√(real² + |imag|²)`, the scaling component.
pub fn modulus(q: Quat) -> f32 {
    modulus_squared(q).sqrt()
}

/// `RtQuatReciprocal(out, q)`: the multiplicative inverse `conjugate(q) / |q|²`. RenderWare
/// leaves `out` unwritten when `|q|² ≤ 0`; here that is `None`.
pub fn reciprocal(q: Quat) -> Option<Quat> {
    let m = modulus_squared(q);
    if m > 0.0 {
        let s = 1.0 / m;
        Some(Quat::from_xyzw(-q.x * s, -q.y * s, -q.z * s, q.w * s))
    } else {
        None
    }
}

/// `RtQuatLog(out, q)`: `imag = v·atan2(|v|, w)/|v|` (0 when `|v| = 0`),
/// `real = ½·ln(|q|²)`.
pub fn log(q: Quat) -> Quat {
    let v = unit_log(q);
    Quat::from_xyzw(v.x, v.y, v.z, 0.5 * modulus_squared(q).ln())
}

/// `RtQuatUnitLog(out, q)`: the imaginary part of [`log`], real part 0.
pub fn unit_log(q: Quat) -> Quat {
    let len = (q.x * q.x + q.y * q.y + q.z * q.z).sqrt();
    if len > 0.0 {
        let s = len.atan2(q.w) / len;
        Quat::from_xyzw(q.x * s, q.y * s, q.z * s, 0.0)
    } else {
        Quat::from_xyzw(0.0, 0.0, 0.0, 0.0)
    }
}

/// `RtQuatExp(out, q)`: `e^w · (v·sin|v|/|v|, cos|v|)`.
pub fn exp(q: Quat) -> Quat {
    scale(unit_exp(q), q.w.exp())
}

/// `RtQuatUnitExp(out, q)`: [`exp`] without the `e^w` factor: `(v·sin|v|/|v|, cos|v|)`.
pub fn unit_exp(q: Quat) -> Quat {
    let len = (q.x * q.x + q.y * q.y + q.z * q.z).sqrt();
    if len > 0.0 {
        let (sin, cos) = len.sin_cos();
        let s = sin / len;
        Quat::from_xyzw(q.x * s, q.y * s, q.z * s, cos)
    } else {
        Quat::from_xyzw(0.0, 0.0, 0.0, 1.0)
    }
}

/// `RtQuatPow(out, q, e)`: `Exp(e·Log(q))`.
pub fn pow(q: Quat, e: f32) -> Quat {
    exp(scale(log(q), e))
}

/// `RtQuatUnitPow(out, q, e)`: `UnitExp(e·UnitLog(q))` — only the imaginary part of the log is
/// scaled.
pub fn unit_pow(q: Quat, e: f32) -> Quat {
    unit_exp(scale(unit_log(q), e))
}

/// `RtQuatSquareRoot(out, q)`: with `s = (w + |q|)/2`, `real = √s` and
/// `imag = v·(0.5/√s)` when `s > 0`. Otherwise `q` is a non-positive real number `w` and the
/// result is `(√(−w), 0, 0; 0)` (RenderWare 3.7's branch here is broken, §8-A12).
pub fn square_root(q: Quat) -> Quat {
    let s = (q.w + modulus(q)) * 0.5;
    if s > 0.0 {
        let r = s.sqrt();
        let k = 0.5 / r;
        Quat::from_xyzw(q.x * k, q.y * k, q.z * k, r)
    } else {
        Quat::from_xyzw((-q.w).max(0.0).sqrt(), 0.0, 0.0, 0.0)
    }
}

/// `RtQuatRotate(q, axis, angle, rwCOMBINEREPLACE)`: the rotation by `degrees` about `axis`
/// (normalised here): `(sin(θ/2)·axis, cos(θ/2))`. A zero or non-finite axis, or a non-finite
/// angle, is an error.
pub fn rotation(axis: Vec3, degrees: f32) -> Result<Quat> {
    let len = axis.length();
    if !(len.is_finite() && len > 0.0 && degrees.is_finite()) {
        return Err(Error::usage(format!(
            "RtQuatRotate: invalid axis {axis} or angle {degrees}"
        )));
    }
    let (s, c) = (degrees.to_radians() * 0.5).sin_cos();
    let k = s / len;
    Ok(Quat::from_xyzw(axis.x * k, axis.y * k, axis.z * k, c))
}

/// `RtQuatRotate(q, axis, angle, combineOp)`: combines the rotation `R` by `degrees` about
/// `axis` into `q`: REPLACE `q = R`, PRECONCAT `q = q ⊗ R` (R acts first), POSTCONCAT
/// `q = R ⊗ q` (R acts last).
pub fn rotate(q: &mut Quat, axis: Vec3, degrees: f32, op: CombineOp) -> Result<()> {
    let r = rotation(axis, degrees)?;
    *q = match op {
        CombineOp::Replace => r,
        CombineOp::Preconcat => multiply(*q, r),
        CombineOp::Postconcat => multiply(r, *q),
    };
    Ok(())
}

/// `RtQuatQueryRotate(q, &axis, &angle)`: the rotation as a unit axis and an angle in degrees,
/// the smaller of the two descriptions (angle in [0, 180]). With `φ = atan2(|v|, w)`: when
/// `φ > π/2` the axis is `−v/|v|` and the angle `(π − φ)·360/π`, else `v/|v|` and `φ·360/π`.
/// A quaternion without imaginary part gives axis `(0,0,0)` and angle 0.
pub fn query_rotate(q: Quat) -> (Vec3, f32) {
    let v = imag(q);
    let len = v.length();
    if len > 0.0 {
        let phi = len.atan2(q.w);
        if phi > std::f32::consts::FRAC_PI_2 {
            (
                -v / len,
                (std::f32::consts::PI - phi) * 360.0 / std::f32::consts::PI,
            )
        } else {
            (v / len, phi * 360.0 / std::f32::consts::PI)
        }
    } else {
        (Vec3::ZERO, 0.0)
    }
}

fn matrix_from_quat(q: Quat, k: f32, flags: u32) -> RwMatrix {
    let (x, y, z, w) = (q.x, q.y, q.z, q.w);
    RwMatrix {
        right: Vec3::new(
            1.0 - k * (y * y + z * z),
            k * (x * y + w * z),
            k * (z * x - w * y),
        ),
        up: Vec3::new(
            k * (x * y - w * z),
            1.0 - k * (x * x + z * z),
            k * (y * z + w * x),
        ),
        at: Vec3::new(
            k * (z * x + w * y),
            k * (y * z - w * x),
            1.0 - k * (x * x + y * y),
        ),
        pos: Vec3::ZERO,
        flags,
    }
}

/// `RtQuatUnitConvertToMatrix(q, m)`: the rotation matrix of a unit quaternion (RenderWare's
/// row layout): `right = (1−2(y²+z²), 2(xy+wz), 2(zx−wy))`,
/// `up = (2(xy−wz), 1−2(x²+z²), 2(yz+wx))`, `at = (2(zx+wy), 2(yz−wx), 1−2(x²+y²))`,
/// `pos = 0`, flagged orthonormal as RenderWare does (the rows are not checked).
pub fn unit_convert_to_matrix(q: Quat) -> RwMatrix {
    matrix_from_quat(q, 2.0, MATRIX_TYPE_ORTHONORMAL)
}

/// `RtQuatConvertToMatrix(q, m)`: the rotation matrix of any quaternion: the unit formula with
/// `2/|q|²` in place of 2, flagged orthogonal. A zero quaternion gives the identity rows.
pub fn convert_to_matrix(q: Quat) -> RwMatrix {
    let m = modulus_squared(q);
    let k = if m > 0.0 { 2.0 / m } else { 0.0 };
    matrix_from_quat(q, k, MATRIX_TYPE_ORTHOGONAL)
}

/// `RtQuatConvertFromMatrix(q, m)`: the unit quaternion of a rotation matrix (the matrix should
/// be a proper orthonormal rotation; its `pos` is ignored). With `tr = right.x + up.y + at.z`:
/// if `tr > 0`, `w = √(tr+1)/2`, `x = (up.z − at.y)·s`, `y = (at.x − right.z)·s`,
/// `z = (right.y − up.x)·s` with `s = 0.5/√(tr+1)`; otherwise the branch of the largest
/// diagonal element.
pub fn convert_from_matrix(m: &RwMatrix) -> Quat {
    let (r, u, a) = (m.right, m.up, m.at);
    let tr = r.x + u.y + a.z;
    if tr > 0.0 {
        let root = (tr + 1.0).sqrt();
        let s = 0.5 / root;
        Quat::from_xyzw(
            (u.z - a.y) * s,
            (a.x - r.z) * s,
            (r.y - u.x) * s,
            root * 0.5,
        )
    } else if r.x >= u.y && r.x >= a.z {
        let root = (1.0 + r.x - u.y - a.z).max(0.0).sqrt();
        let s = if root > 0.0 { 0.5 / root } else { 0.0 };
        Quat::from_xyzw(
            root * 0.5,
            (u.x + r.y) * s,
            (a.x + r.z) * s,
            (u.z - a.y) * s,
        )
    } else if u.y >= a.z {
        let root = (1.0 + u.y - r.x - a.z).max(0.0).sqrt();
        let s = if root > 0.0 { 0.5 / root } else { 0.0 };
        Quat::from_xyzw(
            (u.x + r.y) * s,
            root * 0.5,
            (a.y + u.z) * s,
            (a.x - r.z) * s,
        )
    } else {
        let root = (1.0 + a.z - r.x - u.y).max(0.0).sqrt();
        let s = if root > 0.0 { 0.5 / root } else { 0.0 };
        Quat::from_xyzw(
            (a.x + r.z) * s,
            (a.y + u.z) * s,
            root * 0.5,
            (r.y - u.x) * s,
        )
    }
}

/// One vector of `RtQuatTransformVectors`: `v' = (w² − |u|²)·v + 2(u·v)·u + 2w·(u × v)`,
/// `u = imag`. For a non-unit `q` the result is scaled by `|q|²`.
pub fn transform_vector(q: Quat, v: Vec3) -> Vec3 {
    let u = imag(q);
    let w = q.w;
    v * (w * w - u.dot(u)) + u * (2.0 * u.dot(v)) + u.cross(v) * (2.0 * w)
}

/// `RtQuatTransformVectors(v, v, n, q)`: transforms the vectors in place (the seed allows the
/// output array to be the input array).
pub fn transform_vectors(q: Quat, vectors: &mut [Vec3]) {
    for v in vectors {
        *v = transform_vector(q, *v);
    }
}

/// `RtQuatTransformVectors(out, in, n, q)`: transforms `input` into `output`; the slices must
/// have the same length.
pub fn transform_vectors_into(q: Quat, input: &[Vec3], output: &mut [Vec3]) -> Result<()> {
    if input.len() != output.len() {
        return Err(Error::usage(format!(
            "RtQuatTransformVectors: {} inputs for {} outputs",
            input.len(),
            output.len()
        )));
    }
    for (o, i) in output.iter_mut().zip(input) {
        *o = transform_vector(q, *i);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn multiply_matches_glam_for_rotations() {
        let a = rotation(Vec3::new(1.0, 2.0, 3.0), 40.0).unwrap();
        let b = rotation(Vec3::new(-1.0, 0.5, 0.0), 75.0).unwrap();
        let ours = multiply(a, b);
        let glam = a * b;
        assert!((ours.x - glam.x).abs() < 1e-6);
        assert!((ours.y - glam.y).abs() < 1e-6);
        assert!((ours.z - glam.z).abs() < 1e-6);
        assert!((ours.w - glam.w).abs() < 1e-6);
    }

    #[test]
    fn square_root_of_negative_real() {
        let r = square_root(init(0.0, 0.0, 0.0, -4.0));
        assert_eq!(r, init(2.0, 0.0, 0.0, 0.0));
        let sq = square(r);
        assert_eq!(sq, init(0.0, 0.0, 0.0, -4.0));
        assert_eq!(square_root(Quat::from_xyzw(0.0, 0.0, 0.0, 0.0)).w, 0.0);
    }
}
