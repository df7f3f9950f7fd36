//! The pose job's pass ([`super::PoseJob`]) in 256-bit AVX lanes, chosen at run time: the
//! same products and sums as the portable `compose`, two matrix rows per instruction.
//!
//! A world matrix row is `px·a + py·b + pz·c` (plus the parent's translation for `pos`) with
//! `px, py, pz` the parent's rows and `a, b, c` elements of the local matrix. Here `right` and
//! `up` share one 8-lane register, `at` and `pos` another: the parent rows are broadcast to
//! both halves, the local elements paired up (`right`'s coefficient in the low half, `up`'s
//! in the high half), and the same multiplies and adds in the same order give every element
//! bit for bit. `at`'s half adds −0.0 where `pos` adds the translation, which changes no
//! value.

#![allow(unsafe_code)]

use std::arch::x86_64::*;

use glam::{Affine3A, Mat3A, Vec3A};
use rw_core::types::RwMatrix;

use super::anim::Steps;
use crate::stdkey::HAnimInterpFrame;

/// Runs the pass with AVX if this CPU has it (returns whether it did): for each
/// `[node, parent slot]` step, `world[node] = local(frames[node]) × world[parent]`, and
/// the world matrix into `out[node]` with `flags`. Nothing is done (and `true` returned)
/// unless `world` holds `n + 1` matrices and `frames` and `out` `n` (the steps' node count).
pub(super) fn pass(
    steps: &Steps,
    world: &mut [Affine3A],
    frames: &[HAnimInterpFrame],
    out: Option<&mut [RwMatrix]>,
    flags: u32,
) -> bool {
    if !is_x86_feature_detected!("avx") {
        return false;
    }
    let n = steps.n();
    let fits =
        frames.len() == n && world.len() == n + 1 && out.as_ref().is_none_or(|o| o.len() == n);
    if fits {
        // SAFETY: the CPU has AVX; every step's node is below `n` and parent at most `n`
        // (`Steps`' invariant), and the lengths were checked above.
        unsafe { pass_avx(steps.as_slice(), world, frames, out, flags) };
    }
    true
}

/// Whether `RwMatrix` is laid out as RenderWare's 52 bytes without padding: `right, up, at,
/// pos` (three floats each), then `flags` — then a world matrix is written as three 16-byte
/// rows of floats and the flags instead of four 12-byte vectors.
const PACKED_RW_MATRIX: bool = std::mem::offset_of!(RwMatrix, right) == 0
    && std::mem::offset_of!(RwMatrix, up) == 12
    && std::mem::offset_of!(RwMatrix, at) == 24
    && std::mem::offset_of!(RwMatrix, pos) == 36
    && std::mem::offset_of!(RwMatrix, flags) == 48
    && std::mem::size_of::<RwMatrix>() == 52;

/// The pass; the caller has checked [`pass`]'s conditions.
#[target_feature(enable = "avx")]
unsafe fn pass_avx(
    steps: &[[u32; 2]],
    world: &mut [Affine3A],
    frames: &[HAnimInterpFrame],
    out: Option<&mut [RwMatrix]>,
    flags: u32,
) {
    match out {
        Some(out) if PACKED_RW_MATRIX => steps_avx(steps, world, frames, |i, a, b| {
            let o = out.get_unchecked_mut(i);
            let (r, u) = (_mm256_castps256_ps128(a), _mm256_extractf128_ps::<1>(a));
            let (at, p) = (_mm256_castps256_ps128(b), _mm256_extractf128_ps::<1>(b));
            // (r.x r.y r.z u.x), (u.y u.z at.x at.y), (at.z p.x p.y p.z).
            let v0 = _mm_blend_ps::<0b1000>(r, _mm_permute_ps::<0x00>(u));
            let v1 = _mm_shuffle_ps::<0b01_00_10_01>(u, at);
            let t = _mm_shuffle_ps::<0b00_00_10_10>(at, p);
            let v2 = _mm_shuffle_ps::<0b10_01_10_00>(t, p);
            let f = o as *mut RwMatrix as *mut f32;
            _mm_storeu_ps(f, v0);
            _mm_storeu_ps(f.add(4), v1);
            _mm_storeu_ps(f.add(8), v2);
            o.flags = flags;
        }),
        Some(out) => steps_avx(steps, world, frames, |i, a, b| {
            *out.get_unchecked_mut(i) = super::anim::to_rw(&affine(a, b), flags);
        }),
        None => steps_avx(steps, world, frames, |_, _, _| {}),
    }
}

/// The `Affine3A` of `(right | up)` and `(at | pos)`.
#[inline]
#[target_feature(enable = "avx")]
unsafe fn affine(a: __m256, b: __m256) -> Affine3A {
    Affine3A {
        matrix3: Mat3A::from_cols(
            Vec3A::from(_mm256_castps256_ps128(a)),
            Vec3A::from(_mm256_extractf128_ps::<1>(a)),
            Vec3A::from(_mm256_castps256_ps128(b)),
        ),
        translation: Vec3A::from(_mm256_extractf128_ps::<1>(b)),
    }
}

/// The loop: `emit(node, (right | up), (at | pos))` for each world matrix.
#[inline]
#[target_feature(enable = "avx")]
unsafe fn steps_avx(
    steps: &[[u32; 2]],
    world: &mut [Affine3A],
    frames: &[HAnimInterpFrame],
    mut emit: impl FnMut(usize, __m256, __m256),
) {
    let world = world.as_mut_ptr();
    for &[i, pi] in steps {
        let i = i as usize;
        let (a, b) = compose(&*world.add(pi as usize), frames.get_unchecked(i));
        emit(i, a, b);
        // `Affine3A` is `repr(C)`: the rows x, y, z, translation, 16 bytes each.
        let p = world.add(i) as *mut f32;
        _mm256_storeu_ps(p, a);
        _mm256_storeu_ps(p.add(8), b);
    }
}

/// `(lo | hi)`.
#[inline]
#[target_feature(enable = "avx")]
unsafe fn pair(lo: __m128, hi: __m128) -> __m256 {
    _mm256_insertf128_ps::<1>(_mm256_castps128_ps256(lo), hi)
}

/// `local × parent` of the portable `compose`, two rows at a time: `(right | up)` and
/// `(at | pos)`.
#[inline]
#[target_feature(enable = "avx")]
unsafe fn compose(parent: &Affine3A, f: &HAnimInterpFrame) -> (__m256, __m256) {
    // The local rotation as in `compose`: (xx, yy, zz), (xy, yz, zx), (wx, wy, wz), then the
    // diagonal, the sums and the differences (lanes 0–2; lane 3 is never used).
    let q = _mm_loadu_ps(&f.q as *const _ as *const f32);
    let q2 = _mm_add_ps(q, q);
    let sq = _mm_mul_ps(q, q2);
    let cross = _mm_mul_ps(q, _mm_permute_ps::<0b11_00_10_01>(q2));
    let wq = _mm_mul_ps(_mm_permute_ps::<0xFF>(q), q2);
    let diag = _mm_sub_ps(
        _mm_set1_ps(1.0),
        _mm_add_ps(
            _mm_permute_ps::<0b11_00_00_01>(sq),
            _mm_permute_ps::<0b11_01_10_10>(sq),
        ),
    );
    let wzxy = _mm_permute_ps::<0b11_01_00_10>(wq);
    let plus = _mm_add_ps(cross, wzxy);
    let minus = _mm_sub_ps(cross, wzxy);
    let t = _mm_setr_ps(f.t.x, f.t.y, f.t.z, 0.0);
    // Coefficients: right = (d.x, p.x, m.z), up = (m.x, d.y, p.y), at = (p.z, m.y, d.z),
    // pos = (t.x, t.y, t.z).
    let c1 = _mm256_permute_ps::<0x00>(pair(diag, minus));
    let c2 = _mm256_permutevar_ps(pair(plus, diag), _mm256_setr_epi32(0, 0, 0, 0, 1, 1, 1, 1));
    let c3 = _mm256_permutevar_ps(pair(minus, plus), _mm256_setr_epi32(2, 2, 2, 2, 1, 1, 1, 1));
    let c4 = _mm256_permutevar_ps(pair(plus, t), _mm256_setr_epi32(2, 2, 2, 2, 0, 0, 0, 0));
    let c5 = _mm256_permute_ps::<0x55>(pair(minus, t));
    let c6 = _mm256_permute_ps::<0xAA>(pair(diag, t));
    let px: __m128 = parent.matrix3.x_axis.into();
    let py: __m128 = parent.matrix3.y_axis.into();
    let pz: __m128 = parent.matrix3.z_axis.into();
    let (px, py, pz) = (pair(px, px), pair(py, py), pair(pz, pz));
    let a = _mm256_add_ps(
        _mm256_add_ps(_mm256_mul_ps(px, c1), _mm256_mul_ps(py, c2)),
        _mm256_mul_ps(pz, c3),
    );
    let b = _mm256_add_ps(
        _mm256_add_ps(
            _mm256_add_ps(_mm256_mul_ps(px, c4), _mm256_mul_ps(py, c5)),
            _mm256_mul_ps(pz, c6),
        ),
        pair(_mm_set1_ps(-0.0), parent.translation.into()),
    );
    (a, b)
}
