//! The pose job's pass ([`super::PoseJob`]) with AVX and FMA, chosen at run time: the
//! products and sums of the portable `compose`, each row's multiply-adds fused (one rounding
//! less per product), so every element is within a few units in the last place of the
//! portable pass — 1e-6 of the matrix's largest element, tested — rather than equal bit for
//! bit. CPUs with AVX but not FMA take the portable pass.
//!
//! A world matrix row is `px·a + py·b + pz·c` (plus the parent's translation for `pos`) with
//! `px, py, pz` the parent's rows and `a, b, c` elements of the local matrix. The pass is
//! bound by shuffles (one port), not arithmetic: so the local elements are stored once and
//! broadcast by loads (`vbroadcastss` from memory, no shuffle), and a parent that was the
//! previous node stays in registers.

#![allow(unsafe_code)]

use std::arch::x86_64::*;

use glam::{Affine3A, Mat3A, Vec3, Vec3A};
use rw_core::types::RwMatrix;

use super::anim::Steps;
use crate::stdkey::HAnimInterpFrame;

/// Runs the pass with AVX and FMA if this CPU has them (returns whether it did): for each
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
    if !is_x86_feature_detected!("avx") || !is_x86_feature_detected!("fma") {
        return false;
    }
    let n = steps.n();
    let fits =
        frames.len() == n && world.len() == n + 1 && out.as_ref().is_none_or(|o| o.len() == n);
    if fits {
        // SAFETY: the CPU has AVX and FMA; every step's node is below `n` and parent at most `n`
        // (`Steps`' invariant), and the lengths were checked above.
        unsafe { pass_avx(steps.as_slice(), world, frames, out, flags) };
    }
    true
}

/// Whether `RwMatrix` is laid out as RenderWare's 52 bytes without padding: `right, up, at,
/// pos` (three floats each), then `flags` — then a world matrix is written as four
/// overlapping 16-byte rows (the last one ending at the end of the matrix) and then the flags.
const PACKED_RW_MATRIX: bool = std::mem::offset_of!(RwMatrix, right) == 0
    && std::mem::offset_of!(RwMatrix, up) == 12
    && std::mem::offset_of!(RwMatrix, at) == 24
    && std::mem::offset_of!(RwMatrix, pos) == 36
    && std::mem::offset_of!(RwMatrix, flags) == 48
    && std::mem::size_of::<RwMatrix>() == 52;

/// The pass; the caller has checked [`pass`]'s conditions.
#[target_feature(enable = "avx,fma")]
unsafe fn pass_avx(
    steps: &[[u32; 2]],
    world: &mut [Affine3A],
    frames: &[HAnimInterpFrame],
    out: Option<&mut [RwMatrix]>,
    flags: u32,
) {
    match out {
        Some(out) if PACKED_RW_MATRIX => steps_avx(steps, world, frames, |i, m| {
            let o = out.get_unchecked_mut(i);
            // Four overlapping 16-byte stores, in order: each row's unused lane lands where
            // the next row, or the flags, is written afterwards. No shuffles.
            let f = o as *mut RwMatrix as *mut f32;
            _mm_storeu_ps(f, m.x);
            _mm_storeu_ps(f.add(3), m.y);
            _mm_storeu_ps(f.add(6), m.z);
            _mm_storeu_ps(f.add(9), m.t);
            o.flags = flags;
        }),
        Some(out) => steps_avx(steps, world, frames, |i, m| {
            *out.get_unchecked_mut(i) = super::anim::to_rw(&m.affine(), flags);
        }),
        None => steps_avx(steps, world, frames, |_, _| {}),
    }
}

/// A world matrix as four rows: `x`, `y`, `z` (`right`, `up`, `at`) and the translation
/// `t` (`pos`); lane 3 is never used.
#[derive(Clone, Copy)]
struct Rows {
    x: __m128,
    y: __m128,
    z: __m128,
    t: __m128,
}

impl Rows {
    #[inline]
    #[target_feature(enable = "avx,fma")]
    unsafe fn load(a: &Affine3A) -> Rows {
        Rows {
            x: a.matrix3.x_axis.into(),
            y: a.matrix3.y_axis.into(),
            z: a.matrix3.z_axis.into(),
            t: a.translation.into(),
        }
    }

    /// Stores the rows as the `Affine3A` at `a` (`repr(C)`: x, y, z, translation, 16 bytes
    /// each).
    #[inline]
    #[target_feature(enable = "avx,fma")]
    unsafe fn store(&self, a: *mut Affine3A) {
        let p = a as *mut f32;
        _mm_storeu_ps(p, self.x);
        _mm_storeu_ps(p.add(4), self.y);
        _mm_storeu_ps(p.add(8), self.z);
        _mm_storeu_ps(p.add(12), self.t);
    }

    #[inline]
    #[target_feature(enable = "avx,fma")]
    unsafe fn affine(&self) -> Affine3A {
        Affine3A {
            matrix3: Mat3A::from_cols(
                Vec3A::from(self.x),
                Vec3A::from(self.y),
                Vec3A::from(self.z),
            ),
            translation: Vec3A::from(self.t),
        }
    }
}

/// The loop: `emit(node, world matrix)` for each step.
#[inline]
#[target_feature(enable = "avx,fma")]
unsafe fn steps_avx(
    steps: &[[u32; 2]],
    world: &mut [Affine3A],
    frames: &[HAnimInterpFrame],
    mut emit: impl FnMut(usize, &Rows),
) {
    let world = world.as_mut_ptr();
    // The local rotations' elements, stored so that they can be broadcast by loads.
    let mut scratch = [_mm_setzero_ps(); 3];
    // The previous step's node and world matrix, still in registers: a node whose parent is
    // the node just computed (most of them, in the steps' depth-first order) takes its
    // parent's rows from there rather than reloading what was just stored.
    let mut last = usize::MAX;
    let mut prev = Rows {
        x: _mm_setzero_ps(),
        y: _mm_setzero_ps(),
        z: _mm_setzero_ps(),
        t: _mm_setzero_ps(),
    };
    for &[i, pi] in steps {
        let (i, pi) = (i as usize, pi as usize);
        let parent = if pi == last {
            prev
        } else {
            Rows::load(&*world.add(pi))
        };
        let m = compose(&parent, frames.get_unchecked(i), &mut scratch);
        emit(i, &m);
        m.store(world.add(i));
        (last, prev) = (i, m);
    }
}

/// `vbroadcastss` from memory: the float at byte offset `$off` from `$p` in all four lanes,
/// by a load alone, the offset folded into the address. Written as assembly because the
/// compiler, which has just computed the value in a register, would otherwise broadcast it
/// from there with a shuffle each, on the one port the pass is short of. Not `pure`: it
/// reads memory just written.
macro_rules! broadcast {
    ($p:expr, $off:literal) => {{
        let r: __m128;
        std::arch::asm!(
            concat!("vbroadcastss {r}, dword ptr [{p} + ", $off, "]"),
            r = out(xmm_reg) r,
            p = in(reg) $p,
            options(readonly, nostack, preserves_flags),
        );
        r
    }};
}

/// `local × parent` of the portable `compose`: the same products and sums in the same
/// order, fused, each row `px·a + py·b + pz·c` (plus the parent's translation for `pos`) with the
/// local elements `a, b, c` broadcast from `scratch`, where they are stored first.
#[inline]
#[target_feature(enable = "avx,fma")]
unsafe fn compose(parent: &Rows, f: &HAnimInterpFrame, scratch: &mut [__m128; 3]) -> Rows {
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
    *scratch = [diag, _mm_add_ps(cross, wzxy), _mm_sub_ps(cross, wzxy)];
    // Byte offsets in `scratch`: the diagonal at 0, the sums at 16, the differences at 32.
    let s = scratch.as_ptr();
    let t = &f.t as *const Vec3;
    let Rows { x, y, z, t: pt } = *parent;
    // Each row `px·a + py·b + pz·c` as fused multiply-adds, left to right.
    let row =
        |a: __m128, b: __m128, c: __m128| _mm_fmadd_ps(z, c, _mm_fmadd_ps(y, b, _mm_mul_ps(x, a)));
    let row_from = |a: __m128, b: __m128, c: __m128, base: __m128| {
        _mm_fmadd_ps(z, c, _mm_fmadd_ps(y, b, _mm_fmadd_ps(x, a, base)))
    };
    // right = (d.x, p.x, m.z), up = (m.x, d.y, p.y), at = (p.z, m.y, d.z),
    // pos = (t.x, t.y, t.z) + the parent's translation.
    Rows {
        x: row(broadcast!(s, 0), broadcast!(s, 16), broadcast!(s, 40)),
        y: row(broadcast!(s, 32), broadcast!(s, 4), broadcast!(s, 20)),
        z: row(broadcast!(s, 24), broadcast!(s, 36), broadcast!(s, 8)),
        t: row_from(broadcast!(t, 0), broadcast!(t, 4), broadcast!(t, 8), pt),
    }
}
