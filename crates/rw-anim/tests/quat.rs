//! Acceptance tests of chapter 16 (RtQuat, RtSlerp): spec §7 tests 10–16 and the rules of
//! §3.4 and §3.11. Expected values are the spec's numbers, or come from glam (an independent
//! quaternion implementation), never from the code under test.

use glam::{Mat3, Quat, Vec3};
use rw_anim::quat;
use rw_anim::slerp::{
    quat_slerp, quat_slerp_argand, QuatSlerpArgandCache, QuatSlerpCache, Slerp, SLERP_REF_NONE,
    SLERP_REF_START_MAT,
};
use rw_core::matrix::CombineOp;
use rw_core::types::RwMatrix;

const EPS: f32 = 1e-5;

fn close(a: f32, b: f32, eps: f32) -> bool {
    (a - b).abs() <= eps
}

#[track_caller]
fn assert_quat(a: Quat, b: Quat, eps: f32) {
    assert!(
        close(a.x, b.x, eps)
            && close(a.y, b.y, eps)
            && close(a.z, b.z, eps)
            && close(a.w, b.w, eps),
        "{a:?} != {b:?}"
    );
}

/// Same rotation: q or −q.
#[track_caller]
fn assert_same_rotation(a: Quat, b: Quat, eps: f32) {
    let d1 = (a - b).length();
    let d2 = (a + b).length();
    assert!(d1.min(d2) <= eps, "{a:?} is not ±{b:?}");
}

#[track_caller]
fn assert_v3(a: Vec3, b: Vec3, eps: f32) {
    assert!((a - b).abs().max_element() <= eps, "{a:?} != {b:?}");
}

#[track_caller]
fn assert_matrix(a: &RwMatrix, b: &RwMatrix, eps: f32) {
    assert_v3(a.right, b.right, eps);
    assert_v3(a.up, b.up, eps);
    assert_v3(a.at, b.at, eps);
    assert_v3(a.pos, b.pos, eps);
}

/// A deterministic stream of unit quaternions.
fn random_unit_quats(n: usize) -> Vec<Quat> {
    let mut s: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut next = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        ((s >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
    };
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let q = Quat::from_xyzw(next(), next(), next(), next());
        let l = q.length();
        if l > 0.1 && l <= 1.0 {
            out.push(q / l);
        }
    }
    out
}

fn rz(deg: f32) -> Quat {
    quat::rotation(Vec3::Z, deg).unwrap()
}

/// §7-10: RtQuatRotate normalises the axis and takes degrees; PRECONCAT is q⊗R, POSTCONCAT R⊗q.
#[test]
fn at10_rtquat_rotate() {
    let mut q = Quat::from_xyzw(9.0, 9.0, 9.0, 9.0);
    quat::rotate(&mut q, Vec3::new(0.0, 0.0, 2.0), 90.0, CombineOp::Replace).unwrap();
    // The spec's 0.7071068 is 1/√2.
    let h = std::f32::consts::FRAC_1_SQRT_2;
    assert_quat(q, Quat::from_xyzw(0.0, 0.0, h, h), EPS);

    let prior = Quat::from_axis_angle(Vec3::X, 30f32.to_radians());
    let r = Quat::from_axis_angle(Vec3::Z, 90f32.to_radians());
    let mut pre = prior;
    quat::rotate(&mut pre, Vec3::Z, 90.0, CombineOp::Preconcat).unwrap();
    let mut post = prior;
    quat::rotate(&mut post, Vec3::Z, 90.0, CombineOp::Postconcat).unwrap();
    assert_quat(pre, prior * r, EPS);
    assert_quat(post, r * prior, EPS);
    assert!(
        (pre - post).length() > 0.1,
        "PRECONCAT and POSTCONCAT must differ"
    );

    assert!(quat::rotation(Vec3::ZERO, 90.0).is_err());
}

/// §7-11: RtQuatQueryRotate returns the smaller of the two descriptions.
#[test]
fn at11_query_rotate_smaller_angle() {
    let (axis, angle) = quat::query_rotate(rz(270.0));
    assert!(close(angle, 90.0, 1e-3), "{angle}");
    assert_v3(axis, Vec3::new(0.0, 0.0, -1.0), EPS);
    let (axis, angle) = quat::query_rotate(rz(90.0));
    assert!(close(angle, 90.0, 1e-3), "{angle}");
    assert_v3(axis, Vec3::Z, EPS);
    let (axis, angle) = quat::query_rotate(Quat::IDENTITY);
    assert_eq!(angle, 0.0);
    assert_eq!(axis, Vec3::ZERO);
}

/// §7-12: matrix conversions round-trip on 1,000 random unit quaternions; the general
/// conversion of 2q equals the unit conversion of q; the unit conversion is the standard
/// rotation matrix in RenderWare's row layout (rows = glam's columns).
#[test]
fn at12_matrix_conversions() {
    for q in random_unit_quats(1000) {
        let m = quat::unit_convert_to_matrix(q);
        assert_same_rotation(quat::convert_from_matrix(&m), q, 2e-5);
        assert_matrix(&quat::convert_to_matrix(quat::scale(q, 2.0)), &m, EPS);
        let g = Mat3::from_quat(q);
        assert_v3(m.right, g.x_axis, EPS);
        assert_v3(m.up, g.y_axis, EPS);
        assert_v3(m.at, g.z_axis, EPS);
        assert_eq!(m.pos, Vec3::ZERO);
    }
    assert_eq!(
        quat::unit_convert_to_matrix(Quat::IDENTITY).flags,
        rw_core::types::MATRIX_TYPE_ORTHONORMAL
    );
}

/// §7-13: RtQuatTransformVectors in place; a quaternion scaled by 2 scales results by 4.
#[test]
fn at13_transform_vectors() {
    let q = rz(90.0);
    let mut v = [Vec3::X, Vec3::Y];
    quat::transform_vectors(q, &mut v);
    assert_v3(v[0], Vec3::new(0.0, 1.0, 0.0), EPS);
    assert_v3(v[1], Vec3::new(-1.0, 0.0, 0.0), EPS);
    let mut v = [Vec3::X, Vec3::Y];
    quat::transform_vectors(quat::scale(q, 2.0), &mut v);
    assert_v3(v[0], Vec3::new(0.0, 4.0, 0.0), 4.0 * EPS);
    assert_v3(v[1], Vec3::new(-4.0, 0.0, 0.0), 4.0 * EPS);
    let mut out = [Vec3::ZERO; 1];
    assert!(quat::transform_vectors_into(q, &[Vec3::X, Vec3::Y], &mut out).is_err());
}

/// §7-14: quaternion algebra.
#[test]
fn at14_quaternion_algebra() {
    let i = quat::init(1.0, 0.0, 0.0, 0.0);
    let j = quat::init(0.0, 1.0, 0.0, 0.0);
    let k = quat::init(0.0, 0.0, 1.0, 0.0);
    assert_eq!(quat::multiply(i, j), k);
    assert_eq!(quat::multiply(j, i), quat::negate(k));
    let q = quat::init(1.0, 2.0, 3.0, 4.0);
    let r = quat::reciprocal(q).unwrap();
    assert_quat(quat::multiply(q, r), Quat::IDENTITY, EPS);
    assert!(quat::reciprocal(quat::init(0.0, 0.0, 0.0, 0.0)).is_none());
    for q in random_unit_quats(200) {
        assert_quat(quat::unit_exp(quat::unit_log(q)), q, 2e-5);
        let h = quat::unit_pow(q, 0.5);
        assert_same_rotation(quat::multiply(h, h), q, 2e-5);
    }
}

/// §3.4: the remaining formulas of the RtQuat table, with hand-computed values.
#[test]
fn r_quat_formulas() {
    let q = quat::init(1.0, 2.0, 3.0, 4.0);
    assert_eq!(quat::real(q), 4.0);
    assert_eq!(quat::imag(q), Vec3::new(1.0, 2.0, 3.0));
    assert_eq!(quat::from_parts(Vec3::new(1.0, 2.0, 3.0), 4.0), q);
    assert_eq!(quat::assign(q), q);
    assert_eq!(quat::conjugate(q), quat::init(-1.0, -2.0, -3.0, 4.0));
    assert_eq!(quat::negate(q), quat::init(-1.0, -2.0, -3.0, -4.0));
    assert_eq!(quat::modulus_squared(q), 30.0);
    assert!(close(quat::modulus(q), 30f32.sqrt(), EPS));
    assert_eq!(quat::scale(q, 2.0), quat::init(2.0, 4.0, 6.0, 8.0));
    let p = quat::init(0.5, 0.5, 0.5, 0.5);
    assert_eq!(quat::add(q, p), quat::init(1.5, 2.5, 3.5, 4.5));
    assert_eq!(quat::sub(q, p), quat::init(0.5, 1.5, 2.5, 3.5));
    let mut a = q;
    quat::increment(&mut a, p);
    assert_eq!(a, quat::init(1.5, 2.5, 3.5, 4.5));
    quat::decrement(&mut a, p);
    assert_eq!(a, q);
    assert_eq!(
        quat::increment_real_part(q, 1.0),
        quat::init(1.0, 2.0, 3.0, 5.0)
    );
    assert_eq!(
        quat::decrement_real_part(q, 1.0),
        quat::init(1.0, 2.0, 3.0, 3.0)
    );
    assert_eq!(quat::square(i_quat()), quat::init(0.0, 0.0, 0.0, -1.0));

    // Log of a positive real e: (0, ln e) = (0, 1); of (0,0,π/2; 0): imag (0,0,π/2).
    let l = quat::log(quat::init(0.0, 0.0, 0.0, std::f32::consts::E));
    assert_quat(l, quat::init(0.0, 0.0, 0.0, 1.0), EPS);
    let l = quat::unit_log(quat::init(0.0, 0.0, 1.0, 0.0));
    assert_quat(
        l,
        quat::init(0.0, 0.0, std::f32::consts::FRAC_PI_2, 0.0),
        EPS,
    );
    // Exp of (0,0,π/2; 1): e·(0,0,1; 0).
    let e = quat::exp(quat::init(0.0, 0.0, std::f32::consts::FRAC_PI_2, 1.0));
    assert_quat(e, quat::init(0.0, 0.0, std::f32::consts::E, 0.0), 1e-5);
    // Pow of the real 2 to the 3rd: 8.
    assert_quat(
        quat::pow(quat::init(0.0, 0.0, 0.0, 2.0), 3.0),
        quat::init(0.0, 0.0, 0.0, 8.0),
        1e-4,
    );
    // Square roots: √4 = 2, √Rz(90°) = Rz(45°), √−4 = 2i (§8-A12).
    assert_quat(
        quat::square_root(quat::init(0.0, 0.0, 0.0, 4.0)),
        quat::init(0.0, 0.0, 0.0, 2.0),
        EPS,
    );
    assert_quat(quat::square_root(rz(90.0)), rz(45.0), EPS);
    assert_eq!(
        quat::square_root(quat::init(0.0, 0.0, 0.0, -4.0)),
        quat::init(2.0, 0.0, 0.0, 0.0)
    );
}

fn i_quat() -> Quat {
    quat::init(1.0, 0.0, 0.0, 0.0)
}

/// §7-15: RtQuatSlerp with its cache; the shortest path; the Argand variant agrees.
#[test]
fn at15_quat_slerp_with_cache() {
    let from = Quat::IDENTITY;
    let to = rz(90.0);
    for to in [to, quat::negate(to)] {
        let c = QuatSlerpCache::setup(from, to);
        assert!(!c.nearly_zero_om);
        assert!(close(c.omega, std::f32::consts::FRAC_PI_4, EPS));
        assert_quat(quat_slerp(from, to, 0.5, &c), rz(45.0), EPS);
        assert_eq!(quat_slerp(from, to, -1.0, &c), from);
        assert_same_rotation(quat_slerp(from, to, 2.0, &c), rz(90.0), EPS);
        let a = QuatSlerpArgandCache::setup(from, to);
        assert_quat(quat_slerp_argand(from, to, 0.5, &a), rz(45.0), 1e-4);
        assert_eq!(quat_slerp_argand(from, to, -1.0, &a), from);
        assert_eq!(quat_slerp_argand(from, to, 2.0, &a), to);
    }
    // R-SL-3 acceptance: the Argand slerp equals the cached slerp for unit inputs.
    let qs = random_unit_quats(100);
    for pair in qs.chunks(2) {
        let (f, t) = (pair[0], pair[1]);
        let c = QuatSlerpCache::setup(f, t);
        let a = QuatSlerpArgandCache::setup(f, t);
        for s in [0.1, 0.25, 0.5, 0.9] {
            let expected = f.slerp(if f.dot(t) < 0.0 { -t } else { t }, s);
            assert_quat(quat_slerp(f, t, s, &c), expected, 1e-4);
            assert_same_rotation(quat_slerp_argand(f, t, s, &a), expected, 1e-4);
        }
    }
}

/// R-SL-2: a pair closer than the threshold is blended linearly.
#[test]
fn r_sl_2_nearly_zero_omega_is_linear() {
    let from = Quat::IDENTITY;
    let to = rz(0.1);
    let c = QuatSlerpCache::setup(from, to);
    assert!(c.nearly_zero_om);
    let mid = quat_slerp(from, to, 0.5, &c);
    assert_quat(mid, (from + to) * 0.5, 1e-7);
}

/// §7-16: RtSlerp between two matrices; lerp mode; referenced vs copied start matrix.
#[test]
fn at16_rtslerp_matrices() {
    let start = RwMatrix::IDENTITY;
    let mut end = quat::unit_convert_to_matrix(rz(90.0));
    end.pos = Vec3::new(10.0, 0.0, 0.0);

    let mut s = Slerp::new(SLERP_REF_NONE);
    assert!(s.get_matrix(0.5).is_err(), "not initialised");
    s.initialize(&start, &end).unwrap();
    assert!(close(s.angle, 90.0, 1e-3));
    assert_v3(s.axis, Vec3::Z, EPS);
    let m = s.get_matrix(0.5).unwrap();
    let mut expect = quat::unit_convert_to_matrix(rz(45.0));
    expect.pos = Vec3::new(5.0, 0.0, 0.0);
    assert_matrix(&m, &expect, EPS);
    assert_matrix(&s.get_matrix(1.0).unwrap(), &end, EPS);
    assert_matrix(&s.get_matrix(0.0).unwrap(), &start, EPS);

    s.set_lerp(true);
    assert!(close(s.get_matrix(0.5).unwrap().right.x, 0.5, EPS));
    s.set_lerp(false);

    // Referenced start: a change after Initialize shows; a copied one does not.
    let mut live_start = RwMatrix::IDENTITY;
    let mut r = Slerp::new(SLERP_REF_START_MAT);
    r.initialize(&live_start, &end).unwrap();
    assert!(
        r.get_matrix(0.5).is_err(),
        "a referenced matrix must be passed"
    );
    let before = r.get_matrix_with(0.5, &live_start, &end).unwrap();
    let copied_before = s.get_matrix_with(0.5, &live_start, &end).unwrap();
    live_start.pos = Vec3::new(0.0, 4.0, 0.0);
    let after = r.get_matrix_with(0.5, &live_start, &end).unwrap();
    assert_v3(after.pos - before.pos, Vec3::new(0.0, 2.0, 0.0), EPS);
    let copied_after = s.get_matrix_with(0.5, &live_start, &end).unwrap();
    assert_eq!(copied_before, copied_after);
}
