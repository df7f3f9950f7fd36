//! The blend from the entries of [`super::interpolate_nodes_cached`] with AVX and AVX2, chosen
//! at run time: each node's frame as one 8-lane row `first·u + second·v` of its [`BlendLanes`],
//! stored as the whole frame — the same products and sums, in the same order (no fused
//! multiply-add), as the portable [`BlendLanes::blend`], so every frame is equal bit for bit.

#![allow(unsafe_code)]

use std::arch::x86_64::*;

use super::{BlendLanes, HAnimInterpFrame, SPHERICAL};

/// Whether an `RpHAnimInterpFrame` is one 32-byte row: `q` (four floats) at 0, `t` (three)
/// at 16, padding at 28 — then the blend row is stored as the frame, its last lane in the
/// padding.
const FRAME_IS_ROW: bool = std::mem::offset_of!(HAnimInterpFrame, q) == 0
    && std::mem::offset_of!(HAnimInterpFrame, t) == 16
    && std::mem::size_of::<HAnimInterpFrame>() == 32;

/// Runs the blend with AVX (and AVX2's register broadcast) if this CPU has them (returns whether it did): for each node `i`
/// whose pair `(k1, k2)` has `tags[k2] = k1`, `out[i]` = the blend of `entries[k2]` at
/// `time`; the other nodes are pushed to `slow`. Returns `false`, doing nothing, unless
/// `entries` and `tags`, and `pairs` and `out`, have the same lengths.
pub(super) fn blend(
    entries: &[BlendLanes],
    tags: &[u32],
    pairs: &[[u32; 2]],
    time: f32,
    out: &mut [HAnimInterpFrame],
    slow: &mut Vec<u32>,
) -> bool {
    if !FRAME_IS_ROW
        || entries.len() != tags.len()
        || pairs.len() != out.len()
        || !is_x86_feature_detected!("avx")
        || !is_x86_feature_detected!("avx2")
    {
        return false;
    }
    // SAFETY: the CPU has AVX and AVX2; `entries` and `tags`, `pairs` and `out` have the same
    // lengths, a frame is a 32-byte row (`FRAME_IS_ROW`), and `slow` is sized to the nodes
    // before the loop writes at most one index per node into it.
    unsafe { blend_avx(entries, tags, pairs, time, out, slow) };
    true
}

/// The blend; the caller has checked [`blend`]'s conditions.
#[target_feature(enable = "avx,avx2")]
unsafe fn blend_avx(
    entries: &[BlendLanes],
    tags: &[u32],
    pairs: &[[u32; 2]],
    time: f32,
    out: &mut [HAnimInterpFrame],
    slow: &mut Vec<u32>,
) {
    let one = _mm256_set1_ps(1.0);
    let one1 = _mm_set_ss(1.0);
    let zero1 = _mm_setzero_ps();
    let vt = _mm_set_ss(time);
    let o = out.as_mut_ptr() as *mut f32;
    let (tag, entry) = (tags.as_ptr(), entries.as_ptr());
    let num_tags = tags.len();
    // The nodes left to the keyframes, written without growing `slow` in the loop (which
    // would spill the loop's registers around the call).
    slow.clear();
    slow.resize(pairs.len(), 0);
    let left = slow.as_mut_ptr();
    let mut num_left = 0;
    for (i, &[k1, k2]) in pairs.iter().enumerate() {
        let k = k2 as usize;
        if k >= num_tags || *tag.add(k) != k1 || k1 >= SPHERICAL {
            *left.add(num_left) = i as u32;
            num_left += 1;
            continue;
        }
        let e = entry.add(k) as *const f32;
        // α = (time − k1.time) / span, or 1 for a span of zero (`pair_alpha`).
        let t1 = _mm_load_ss(e.add(7));
        let span = _mm_load_ss(e.add(15));
        let a = _mm_div_ss(_mm_sub_ss(vt, t1), span);
        let a = _mm_blendv_ps(a, one1, _mm_cmpeq_ss(span, zero1));
        // v = α in every lane; u = 1 − α for the rotation, 1 for the translation.
        let v = _mm256_broadcastss_ps(a);
        let u = _mm256_blend_ps::<0xF0>(_mm256_sub_ps(one, v), one);
        // The rows as 16-byte halves, as they were stored.
        let f = _mm256_loadu2_m128(e.add(4), e);
        let s = _mm256_loadu2_m128(e.add(12), e.add(8));
        let r = _mm256_add_ps(_mm256_mul_ps(f, u), _mm256_mul_ps(s, v));
        _mm256_storeu_ps(o.add(8 * i), r);
    }
    slow.truncate(num_left);
}
