//! The AVX2 + FMA kernel of [`super::SkinningJob::run`] (RpSkin's generic matrix blend),
//! chosen at run time when the CPU has both; [`super::job`] keeps the portable path.
//!
//! Per vertex: the four weighted bone matrices are summed as two 8-lane halves
//! `(right, up)` and `(at, pos)` (two FMAs a bone). A vertex with four non-zero weights loads
//! its weights and bones straight from memory; any other has the weight slots after its
//! first zero weight masked off and their bones replaced by a zero matrix ([`ZERO_BONE`],
//! R-SK-2), without branching on the count. Position and normal are then transformed from
//! broadcast coordinates (three FMAs each). Normals are normalised four at a time, transposed
//! to x, y, z rows, with one square root and one division (the same `1/√(n·n)` as glam's
//! `normalize_or_zero`, zero where that is not finite and positive), and each group of four
//! is normalised while the next group is blended.
//!
//! The loads and stores are 16 bytes wide on 12-byte vectors: they touch the first 4 bytes of
//! the next element (always written again afterwards), so the kernel runs on all vertices but
//! the last, and the last goes through padded copies.
//!
//! Jobs larger than the caches ([`STREAM_MIN`] vertices) take [`kernel_stream`] instead: the
//! same per-vertex work, with the outputs of each group of four packed into three aligned
//! 16-byte blocks and written with non-temporal stores (no read-for-ownership of the output
//! lines, a quarter of the memory traffic), and the inputs prefetched ahead. A head of up to
//! three vertices aligns the outputs and a tail of up to three finishes the job, both through
//! the ordinary kernel.

#![allow(unsafe_code)]

use std::arch::x86_64::*;

use glam::Vec3;
use rw_core::types::V3d;

use super::{MatrixWeights, MAX_BONES};

/// The palette entry every ignored weight slot reads: a zero matrix past the 256 bones a
/// byte can name.
pub(super) const ZERO_BONE: usize = MAX_BONES;

/// One bone's skin matrix for the kernel: rows `right, 0, up, 0, at, 0, pos, 0`.
#[derive(Debug, Clone, Copy, Default)]
#[repr(C, align(64))]
pub(super) struct Rows(pub(super) [f32; 16]);

/// The kernel's palette: the bones, then padding zero matrices, then [`ZERO_BONE`].
pub(super) type Palette = [Rows; MAX_BONES + 1];

/// Whether this CPU runs the kernel (AVX2 and FMA).
#[inline]
pub(super) fn available() -> bool {
    is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma")
}

/// Jobs of at least this many vertices take [`kernel_stream`] (non-temporal stores): their
/// outputs (≥ 1.5 MiB each) and inputs together (≥ 8.5 MiB) are well past a core's 2 MiB L2
/// cache. Measured: no difference at 128 K and 256 K vertices, streaming 1.3–1.5× faster at
/// 512 K; 3 % slower at 64 K, where the job still fits the shared cache.
pub(super) const STREAM_MIN: usize = 1 << 17;

/// Skins `positions` (and `normals` when not empty; they are then as long as the
/// positions, as are the outputs) and returns one past the highest bone index used (0 if
/// none). The caller has checked [`available`] and the lengths. Large jobs
/// ([`STREAM_MIN`]) write their outputs with non-temporal stores.
pub(super) fn skin(
    pal: &Palette,
    weights: &[MatrixWeights],
    indices: &[u32],
    positions: &[V3d],
    normals: &[V3d],
    out_positions: &mut [V3d],
    out_normals: &mut [V3d],
) -> u32 {
    let stream = positions.len() >= STREAM_MIN;
    skin_with(
        pal,
        weights,
        indices,
        positions,
        normals,
        out_positions,
        out_normals,
        stream,
    )
}

/// `s[r]`, or `s` itself when it is empty (absent normals).
fn part<T>(s: &[T], r: std::ops::Range<usize>) -> &[T] {
    if s.is_empty() {
        s
    } else {
        &s[r]
    }
}

/// `s[r]`, or `s` itself when it is empty (absent normals).
fn part_mut<T>(s: &mut [T], r: std::ops::Range<usize>) -> &mut [T] {
    if s.is_empty() {
        s
    } else {
        &mut s[r]
    }
}

/// [`skin`], with the streaming kernel when `stream` (and the two outputs' addresses agree
/// modulo 16, so that one head brings both to 16-byte alignment): a head of up to three
/// vertices and a tail of up to three go through the ordinary kernel, the whole groups of
/// four between them through [`kernel_stream`].
#[allow(clippy::too_many_arguments)]
pub(super) fn skin_with(
    pal: &Palette,
    weights: &[MatrixWeights],
    indices: &[u32],
    positions: &[V3d],
    normals: &[V3d],
    out_positions: &mut [V3d],
    out_normals: &mut [V3d],
    stream: bool,
) -> u32 {
    let n = positions.len();
    let with_normals = !normals.is_empty();
    let split = stream_split(
        out_positions.as_ptr() as usize,
        with_normals.then_some(out_normals.as_ptr() as usize),
        n,
    );
    if let (true, Some((head, groups))) = (stream, split) {
        let end = head + groups * GROUP;
        assert!(
            weights.len() == n
                && indices.len() == n
                && out_positions.len() == n
                && (!with_normals || (normals.len() == n && out_normals.len() == n)),
            "skinning kernel: array lengths differ"
        );
        let mut top = skin_plain(
            pal,
            &weights[..head],
            &indices[..head],
            &positions[..head],
            part(normals, 0..head),
            &mut out_positions[..head],
            part_mut(out_normals, 0..head),
        );
        debug_assert!(available());
        // SAFETY: `available()` holds (the caller's contract); every pointer covers
        // elements `head .. end` (the lengths were checked above), and the outputs at
        // `head` are 16-byte aligned (`head` was chosen so for the positions, and the
        // normals share their address modulo 16).
        let body = unsafe {
            kernel_stream(
                pal,
                weights.as_ptr().add(head),
                indices.as_ptr().add(head),
                positions.as_ptr().add(head),
                if with_normals {
                    normals.as_ptr().add(head)
                } else {
                    positions.as_ptr().add(head)
                },
                out_positions.as_mut_ptr().add(head),
                if with_normals {
                    out_normals.as_mut_ptr().add(head)
                } else {
                    std::ptr::null_mut()
                },
                groups,
            )
        };
        top = top.max(body);
        let tail = skin_plain(
            pal,
            &weights[end..],
            &indices[end..],
            &positions[end..],
            part(normals, end..n),
            &mut out_positions[end..],
            part_mut(out_normals, end..n),
        );
        return top.max(tail);
    }
    skin_plain(
        pal,
        weights,
        indices,
        positions,
        normals,
        out_positions,
        out_normals,
    )
}

/// How [`skin_with`] splits `n` vertices whose outputs start at addresses `pos` and
/// `normals` for the streaming kernel: `(head, groups)`, the number of leading vertices
/// after which both outputs are 16-byte aligned (`pos + 12·head ≡ 0 mod 16`) and the number
/// of whole groups of four after them; `None` when the outputs' addresses differ modulo 16,
/// are not 4-byte aligned, or leave no whole group.
pub(super) fn stream_split(pos: usize, normals: Option<usize>, n: usize) -> Option<(usize, usize)> {
    if normals.is_some_and(|a| a % 16 != pos % 16) {
        return None;
    }
    let head = (0..GROUP).find(|h| (pos + 12 * h).is_multiple_of(16))?;
    let groups = n.checked_sub(head)? / GROUP;
    (groups > 0).then_some((head, groups))
}

/// [`skin`] with the ordinary (cached, 16-byte overlapping) stores.
fn skin_plain(
    pal: &Palette,
    weights: &[MatrixWeights],
    indices: &[u32],
    positions: &[V3d],
    normals: &[V3d],
    out_positions: &mut [V3d],
    out_normals: &mut [V3d],
) -> u32 {
    let n = positions.len();
    let with_normals = !normals.is_empty();
    assert!(
        weights.len() == n
            && indices.len() == n
            && out_positions.len() == n
            && (!with_normals || (normals.len() == n && out_normals.len() == n)),
        "skinning kernel: array lengths differ"
    );
    if n == 0 {
        return 0;
    }
    let body = n - 1;
    // SAFETY: `available()` holds (the caller's contract, checked by a debug assertion);
    // every pointer covers `body + 1` elements, so the 16-byte accesses at `body - 1` stay
    // inside the slices.
    debug_assert!(available());
    let mut top = unsafe {
        kernel(
            pal,
            weights.as_ptr(),
            indices.as_ptr(),
            positions.as_ptr(),
            if with_normals {
                normals.as_ptr()
            } else {
                positions.as_ptr()
            },
            out_positions.as_mut_ptr(),
            if with_normals {
                out_normals.as_mut_ptr()
            } else {
                std::ptr::null_mut()
            },
            body,
        )
    };
    // The last vertex, through copies with a padding element behind them.
    let p = [positions[body], Vec3::ZERO];
    let nr = [
        if with_normals {
            normals[body]
        } else {
            positions[body]
        },
        Vec3::ZERO,
    ];
    let mut op = [Vec3::ZERO; 2];
    let mut on = [Vec3::ZERO; 2];
    // SAFETY: as above; the copies hold two elements each.
    let last = unsafe {
        kernel(
            pal,
            &weights[body],
            &indices[body],
            p.as_ptr(),
            nr.as_ptr(),
            op.as_mut_ptr(),
            if with_normals {
                on.as_mut_ptr()
            } else {
                std::ptr::null_mut()
            },
            1,
        )
    };
    top = top.max(last);
    out_positions[body] = op[0];
    if with_normals {
        out_normals[body] = on[0];
    }
    top
}

/// Vertices whose normals are normalised together (one square root and division).
const GROUP: usize = 4;

/// The kernel's constants and running state.
struct State {
    base: *const f32,
    zero_bone: __m128i,
    one_i: __m128i,
    /// One past the highest bone of the vertices with fewer than four weights.
    top: __m128i,
    /// The highest byte of the packed indices of four-weight vertices.
    top_bytes: __m128i,
    /// Whether any vertex had four weights.
    any_full: bool,
}

impl State {
    #[inline(always)]
    unsafe fn new(pal: &Palette) -> State {
        State {
            base: pal.as_ptr() as *const f32,
            zero_bone: _mm_set1_epi32(ZERO_BONE as i32),
            one_i: _mm_set1_epi32(1),
            top: _mm_setzero_si128(),
            top_bytes: _mm_setzero_si128(),
            any_full: false,
        }
    }

    /// One past the highest bone index used (0 if none).
    #[inline(always)]
    unsafe fn finish(&self) -> u32 {
        let t = _mm_max_epu32(self.top, _mm_shuffle_epi32::<0x4E>(self.top));
        let t = _mm_max_epu32(t, _mm_shuffle_epi32::<0xB1>(t));
        let top = _mm_cvtsi128_si32(t) as u32;
        if self.any_full {
            let bytes = _mm_cvtsi128_si32(self.top_bytes) as u32;
            let full = bytes.to_le_bytes().into_iter().max().unwrap_or(0) as u32 + 1;
            top.max(full)
        } else {
            top
        }
    }
}

/// `vbroadcastss` from memory. Written as assembly because the compiler, which has the
/// weights in a register already, would otherwise broadcast from that register with a
/// shuffle each, on the port the rest of the kernel needs.
#[inline]
#[target_feature(enable = "avx2,fma")]
unsafe fn broadcast(p: *const f32) -> __m256 {
    let r: __m256;
    std::arch::asm!(
        "vbroadcastss {r}, dword ptr [{p}]",
        r = out(ymm_reg) r,
        p = in(reg) p,
        options(pure, readonly, nostack, preserves_flags),
    );
    r
}

/// `Σ w_j · S_j` of four bones as `(right, up)` and `(at, pos)`, in two chains of two.
#[inline(always)]
unsafe fn blend4(m: [*const f32; 4], w: [__m256; 4]) -> (__m256, __m256) {
    let a01 = _mm256_fmadd_ps(
        w[1],
        _mm256_load_ps(m[1]),
        _mm256_mul_ps(w[0], _mm256_load_ps(m[0])),
    );
    let b01 = _mm256_fmadd_ps(
        w[1],
        _mm256_load_ps(m[1].add(8)),
        _mm256_mul_ps(w[0], _mm256_load_ps(m[0].add(8))),
    );
    let a23 = _mm256_fmadd_ps(
        w[3],
        _mm256_load_ps(m[3]),
        _mm256_mul_ps(w[2], _mm256_load_ps(m[2])),
    );
    let b23 = _mm256_fmadd_ps(
        w[3],
        _mm256_load_ps(m[3].add(8)),
        _mm256_mul_ps(w[2], _mm256_load_ps(m[2].add(8))),
    );
    (_mm256_add_ps(a01, a23), _mm256_add_ps(b01, b23))
}

/// One vertex: blends its bone matrices, stores its skinned position (16 bytes at `op`) and
/// returns the unnormalised normal (`n·M₃ₓ₃`, lane 3 zero).
#[inline(always)]
unsafe fn vertex(
    s: &mut State,
    w: *const MatrixWeights,
    idx: *const u32,
    pp: *const V3d,
    pn: *const V3d,
    op: *mut V3d,
) -> __m128 {
    let (r, n) = vertex_rows(s, w, idx, pp, pn);
    _mm_storeu_ps(op as *mut f32, r);
    n
}

/// One vertex: blends its bone matrices and returns its skinned position (lane 3 holds the
/// blended translation's padding, zero) and unnormalised normal (`n·M₃ₓ₃`, lane 3 zero).
#[inline(always)]
unsafe fn vertex_rows(
    s: &mut State,
    w: *const MatrixWeights,
    idx: *const u32,
    pp: *const V3d,
    pn: *const V3d,
) -> (__m128, __m128) {
    let wv = _mm_loadu_ps(w as *const f32);
    let nonzero = _mm_movemask_ps(_mm_cmpneq_ps(wv, _mm_setzero_ps()));
    let (a, b) = if nonzero == 0xF {
        // Four weights (the common case): bones and weights straight from memory.
        let packed = *idx;
        s.top_bytes = _mm_max_epu8(s.top_bytes, _mm_cvtsi32_si128(packed as i32));
        s.any_full = true;
        let m = |k: u32| s.base.add((((packed >> (8 * k)) & 0xFF) as usize) << 4);
        let w = w as *const f32;
        blend4(
            [m(0), m(1), m(2), m(3)],
            [
                broadcast(w),
                broadcast(w.add(1)),
                broadcast(w.add(2)),
                broadcast(w.add(3)),
            ],
        )
    } else {
        // Slots at or after the first zero weight (an OR-scan of `w == 0` across lanes)
        // get weight 0 and the zero matrix.
        let z = _mm_castps_si128(_mm_cmpeq_ps(wv, _mm_setzero_ps()));
        let z = _mm_or_si128(z, _mm_slli_si128::<4>(z));
        let ign = _mm_or_si128(z, _mm_slli_si128::<8>(z));
        let wv = _mm_andnot_ps(_mm_castsi128_ps(ign), wv);
        let b = _mm_cvtepu8_epi32(_mm_cvtsi32_si128(*idx as i32));
        s.top = _mm_max_epu32(s.top, _mm_andnot_si128(ign, _mm_add_epi32(b, s.one_i)));
        let b = _mm_blendv_epi8(b, s.zero_bone, ign);
        // Bone offsets in floats (16 a bone).
        let off = _mm_slli_epi32::<4>(b);
        let w256 = _mm256_castps128_ps256(wv);
        blend4(
            [
                s.base.add(_mm_cvtsi128_si32(off) as usize),
                s.base.add(_mm_extract_epi32::<1>(off) as usize),
                s.base.add(_mm_extract_epi32::<2>(off) as usize),
                s.base.add(_mm_extract_epi32::<3>(off) as usize),
            ],
            [
                _mm256_permutevar8x32_ps(w256, _mm256_set1_epi32(0)),
                _mm256_permutevar8x32_ps(w256, _mm256_set1_epi32(1)),
                _mm256_permutevar8x32_ps(w256, _mm256_set1_epi32(2)),
                _mm256_permutevar8x32_ps(w256, _mm256_set1_epi32(3)),
            ],
        )
    };
    let right = _mm256_castps256_ps128(a);
    let up = _mm256_extractf128_ps::<1>(a);
    let at = _mm256_castps256_ps128(b);
    let pos = _mm256_extractf128_ps::<1>(b);
    let p = &*pp;
    let n = &*pn;
    let bc = |x: &f32| _mm_broadcast_ss(x);
    let r = _mm_fmadd_ps(bc(&p.x), right, pos);
    let r = _mm_fmadd_ps(bc(&p.y), up, r);
    let r = _mm_fmadd_ps(bc(&p.z), at, r);
    let nn = _mm_mul_ps(bc(&n.x), right);
    let nn = _mm_fmadd_ps(bc(&n.y), up, nn);
    (r, _mm_fmadd_ps(bc(&n.z), at, nn))
}

/// `n · inv`, zero where `ok` is clear (glam's `normalize_or_zero`: zero where
/// `1/√(n·n)` is not finite and positive).
#[inline(always)]
unsafe fn normalised(n: __m128, inv: __m128, ok: __m128) -> __m128 {
    _mm_and_ps(_mm_mul_ps(n, inv), ok)
}

/// Normalises four unnormalised normals (as glam's `normalize_or_zero`) and stores them at
/// `on` (16-byte stores, in order).
#[inline(always)]
unsafe fn normalise_group(on: *mut V3d, n: [__m128; 4]) {
    let (x, y, z) = normalise_rows(n);
    let xy0 = _mm_unpacklo_ps(x, y); // x0 y0 x1 y1
    let xy1 = _mm_unpackhi_ps(x, y); // x2 y2 x3 y3
    let z0 = _mm_unpacklo_ps(z, _mm_setzero_ps()); // z0 0 z1 0
    let z1 = _mm_unpackhi_ps(z, _mm_setzero_ps()); // z2 0 z3 0
    let st = |k: usize, x: __m128| _mm_storeu_ps(on.add(k) as *mut f32, x);
    st(0, _mm_movelh_ps(xy0, z0));
    st(1, _mm_movehl_ps(z0, xy0));
    st(2, _mm_movelh_ps(xy1, z1));
    st(3, _mm_movehl_ps(z1, xy1));
}

/// Normalises four unnormalised normals (as glam's `normalize_or_zero`) and returns them as
/// x, y, z rows.
#[inline(always)]
unsafe fn normalise_rows(n: [__m128; 4]) -> (__m128, __m128, __m128) {
    let [n0, n1, n2, n3] = n;
    // The four normals as x, y, z rows; 1/√(n·n) for the four at once; back.
    let t0 = _mm_unpacklo_ps(n0, n1); // x0 x1 y0 y1
    let t1 = _mm_unpacklo_ps(n2, n3); // x2 x3 y2 y3
    let t2 = _mm_unpackhi_ps(n0, n1); // z0 z1 . .
    let t3 = _mm_unpackhi_ps(n2, n3); // z2 z3 . .
    let x = _mm_movelh_ps(t0, t1);
    let y = _mm_movehl_ps(t1, t0);
    let z = _mm_movelh_ps(t2, t3);
    let d = _mm_fmadd_ps(z, z, _mm_fmadd_ps(y, y, _mm_mul_ps(x, x)));
    let inv = _mm_div_ps(_mm_set1_ps(1.0), _mm_sqrt_ps(d));
    let ok = _mm_and_ps(
        _mm_cmplt_ps(_mm_setzero_ps(), inv),
        _mm_cmplt_ps(inv, _mm_set1_ps(f32::INFINITY)),
    );
    (
        _mm_and_ps(_mm_mul_ps(x, inv), ok),
        _mm_and_ps(_mm_mul_ps(y, inv), ok),
        _mm_and_ps(_mm_mul_ps(z, inv), ok),
    )
}

/// `_MM_SHUFFLE(d, c, b, a)`: lanes `a, b` of the first operand, `c, d` of the second.
const fn sh(a: i32, b: i32, c: i32, d: i32) -> i32 {
    a | (b << 2) | (c << 4) | (d << 6)
}

/// Four vectors (lane 3 ignored) as twelve packed floats in three blocks:
/// `x0 y0 z0 x1 | y1 z1 x2 y2 | z2 x3 y3 z3`.
#[inline(always)]
unsafe fn pack_vectors(r: [__m128; 4]) -> [__m128; 3] {
    let [r0, r1, r2, r3] = r;
    let v0 = _mm_blend_ps::<0b1000>(r0, _mm_shuffle_ps::<0>(r1, r1));
    let v1 = _mm_shuffle_ps::<{ sh(1, 2, 0, 1) }>(r1, r2);
    let v2 = _mm_blend_ps::<0b0001>(
        _mm_shuffle_ps::<{ sh(0, 0, 1, 2) }>(r3, r3),
        _mm_movehl_ps(r2, r2),
    );
    [v0, v1, v2]
}

/// Four vectors given as x, y, z rows, packed as [`pack_vectors`] packs them.
#[inline(always)]
unsafe fn pack_rows(x: __m128, y: __m128, z: __m128) -> [__m128; 3] {
    let xy0 = _mm_unpacklo_ps(x, y); // x0 y0 x1 y1
    let xy1 = _mm_unpackhi_ps(x, y); // x2 y2 x3 y3
    let zx = _mm_shuffle_ps::<{ sh(0, 0, 1, 1) }>(z, x); // z0 z0 x1 x1
    let yz = _mm_shuffle_ps::<{ sh(1, 1, 1, 1) }>(y, z); // y1 y1 z1 z1
    let zx3 = _mm_shuffle_ps::<{ sh(2, 2, 2, 2) }>(z, xy1); // z2 z2 x3 x3
    let yz3 = _mm_shuffle_ps::<{ sh(3, 3, 3, 3) }>(xy1, z); // y3 y3 z3 z3
    [
        _mm_shuffle_ps::<{ sh(0, 1, 0, 2) }>(xy0, zx),
        _mm_shuffle_ps::<{ sh(0, 2, 0, 1) }>(yz, xy1),
        _mm_shuffle_ps::<{ sh(0, 2, 0, 2) }>(zx3, yz3),
    ]
}

/// Non-temporal stores of three 16-byte blocks at `dst` (16-byte aligned): `vmovntps`,
/// written as assembly because `_mm_stream_ps` is the legacy-SSE `movntps`, which in this
/// 256-bit kernel would mix SSE and AVX encodings.
#[inline(always)]
unsafe fn stream3(dst: *mut V3d, v: [__m128; 3]) {
    std::arch::asm!(
        "vmovntps xmmword ptr [{p}], {a}",
        "vmovntps xmmword ptr [{p} + 16], {b}",
        "vmovntps xmmword ptr [{p} + 32], {c}",
        p = in(reg) dst,
        a = in(xmm_reg) v[0],
        b = in(xmm_reg) v[1],
        c = in(xmm_reg) v[2],
        options(nostack, preserves_flags),
    );
}

/// The loop over `count` vertices. `pn` holds the normals (or anything readable when
/// `on` is null: positions only). Every pointer must be valid for `count` elements plus 4
/// bytes.
#[target_feature(enable = "avx2,fma")]
#[allow(clippy::too_many_arguments)]
unsafe fn kernel(
    pal: &Palette,
    w: *const MatrixWeights,
    idx: *const u32,
    pp: *const V3d,
    pn: *const V3d,
    op: *mut V3d,
    on: *mut V3d,
    count: usize,
) -> u32 {
    let mut c = State::new(pal);
    let one = _mm_set1_ps(1.0);
    let inf = _mm_set1_ps(f32::INFINITY);
    let mut i = 0;
    if !on.is_null() {
        // Software-pipelined: each group's normals are normalised and stored while the next
        // group is blended, so the square root and division overlap that work.
        let mut pending: Option<(usize, [__m128; 4])> = None;
        while i + GROUP <= count {
            let mut v = |k: usize| {
                vertex(
                    &mut c,
                    w.add(i + k),
                    idx.add(i + k),
                    pp.add(i + k),
                    pn.add(i + k),
                    op.add(i + k),
                )
            };
            let group = [v(0), v(1), v(2), v(3)];
            if let Some((j, n)) = pending {
                normalise_group(on.add(j), n);
            }
            pending = Some((i, group));
            i += GROUP;
        }
        if let Some((j, n)) = pending {
            normalise_group(on.add(j), n);
        }
    }
    while i < count {
        let n = vertex(
            &mut c,
            w.add(i),
            idx.add(i),
            pp.add(i),
            pn.add(i),
            op.add(i),
        );
        if !on.is_null() {
            let d = _mm_dp_ps::<0x7F>(n, n);
            let inv = _mm_div_ps(one, _mm_sqrt_ps(d));
            let ok = _mm_and_ps(_mm_cmplt_ps(_mm_setzero_ps(), inv), _mm_cmplt_ps(inv, inf));
            _mm_storeu_ps(on.add(i) as *mut f32, normalised(n, inv, ok));
        }
        i += 1;
    }
    c.finish()
}

/// How far ahead of the vertex being skinned [`kernel_stream`] prefetches its inputs, in
/// vertices.
const PREFETCH: usize = 64;

/// Prefetches the cache line holding `p` (a hint: never faults, so `p` may be past the end).
#[inline(always)]
unsafe fn prefetch<T>(p: *const T) {
    _mm_prefetch::<_MM_HINT_T0>(p as *const i8);
}

/// The loop of [`kernel`] over `groups` groups of four vertices, for jobs larger than the
/// caches: it prefetches its inputs and writes its outputs with non-temporal stores (four
/// 12-byte vectors are three aligned 16-byte blocks), so the output lines are not read for
/// ownership first. `op` and `on` (when not null; `pn` is then anything readable) must be
/// 16-byte aligned; every pointer must be valid for `4 × groups` elements.
#[target_feature(enable = "avx2,fma")]
#[allow(clippy::too_many_arguments)]
unsafe fn kernel_stream(
    pal: &Palette,
    w: *const MatrixWeights,
    idx: *const u32,
    pp: *const V3d,
    pn: *const V3d,
    op: *mut V3d,
    on: *mut V3d,
    groups: usize,
) -> u32 {
    let mut c = State::new(pal);
    let mut pending: Option<(usize, [__m128; 4])> = None;
    for g in 0..groups {
        let i = g * GROUP;
        if PREFETCH > 0 {
            let a = i + PREFETCH;
            prefetch(w.wrapping_add(a));
            prefetch(pp.wrapping_add(a));
            if !on.is_null() {
                prefetch(pn.wrapping_add(a));
            }
            if g.is_multiple_of(4) {
                prefetch(idx.wrapping_add(a));
            }
        }
        let mut v = |k: usize| {
            vertex_rows(
                &mut c,
                w.add(i + k),
                idx.add(i + k),
                pp.add(i + k),
                pn.add(i + k),
            )
        };
        let (p0, n0) = v(0);
        let (p1, n1) = v(1);
        let (p2, n2) = v(2);
        let (p3, n3) = v(3);
        stream3(op.add(i), pack_vectors([p0, p1, p2, p3]));
        if !on.is_null() {
            // Pipelined as in `kernel`: the previous group's normals are normalised now.
            if let Some((j, n)) = pending {
                let (x, y, z) = normalise_rows(n);
                stream3(on.add(j), pack_rows(x, y, z));
            }
            pending = Some((i, [n0, n1, n2, n3]));
        }
    }
    if let Some((j, n)) = pending {
        let (x, y, z) = normalise_rows(n);
        stream3(on.add(j), pack_rows(x, y, z));
    }
    // Non-temporal stores are weakly ordered: make them visible before anything that
    // follows (another thread's read after a release, say).
    _mm_sfence();
    c.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skin::pack_indices;

    #[test]
    fn stream_split_aligns_both_outputs() {
        // 12·h ≡ −a (mod 16): a ≡ 0 → 0, 4 → 1 (16), 8 → 2 (32), 12 → 3 (48).
        assert_eq!(stream_split(0x1000, Some(0x2000), 10), Some((0, 2)));
        assert_eq!(stream_split(0x1004, Some(0x2004), 10), Some((1, 2)));
        assert_eq!(stream_split(0x1008, None, 10), Some((2, 2)));
        assert_eq!(stream_split(0x100C, Some(0x201C), 7), Some((3, 1)));
        // Too short for a whole group after the head.
        assert_eq!(stream_split(0x100C, Some(0x200C), 6), None);
        assert_eq!(stream_split(0x1004, None, 0), None);
        // Outputs that no common head aligns, or not 4-byte aligned.
        assert_eq!(stream_split(0x1000, Some(0x2004), 100), None);
        assert_eq!(stream_split(0x1002, None, 100), None);
    }

    struct Rng(u64);

    impl Rng {
        fn unit(&mut self) -> f32 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 40) as f32 / (1u64 << 24) as f32
        }
    }

    fn bits(v: &[V3d]) -> Vec<[u32; 3]> {
        v.iter()
            .map(|p| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()])
            .collect()
    }

    /// The streaming kernel writes the positions bit for bit as the ordinary one does (and
    /// the normals up to the ordinary kernel's rounding of lone vertices), for every
    /// vertex count 0–41 (heads, whole groups and tails of every length) and 1001, every
    /// output offset 0–3 elements (all four alignments, and outputs whose alignments differ,
    /// which fall back to the ordinary kernel), 0–4 leading weights, with and without
    /// normals; and it writes nothing outside the output slices.
    #[test]
    fn streaming_kernel_matches_ordinary_kernel() {
        if !available() {
            eprintln!("no AVX2 + FMA: kernel test skipped");
            return;
        }
        let mut r = Rng(0x0DDB_A11C_0FFE_E123);
        let mut pal = Box::new([Rows::default(); MAX_BONES + 1]);
        for row in pal.iter_mut().take(5) {
            for (k, x) in row.0.iter_mut().enumerate() {
                *x = if k % 4 == 3 {
                    0.0
                } else {
                    r.unit() * 4.0 - 2.0
                };
            }
        }
        let (mut streamed, mut fallback) = (0, 0);
        for n in (0..=41).chain([1001]) {
            let mut weights = Vec::new();
            let mut indices = Vec::new();
            for i in 0..n {
                let k = (i * 3 + n) % 5;
                let mut w = [0.0f32; 4];
                for x in w.iter_mut().take(k) {
                    *x = 0.05 + r.unit();
                }
                weights.push(MatrixWeights::new(w));
                let mut b = || (r.unit() * 4.99) as u8;
                indices.push(pack_indices(b(), b(), b(), b()));
            }
            let p: Vec<V3d> = (0..n)
                .map(|_| V3d::new(r.unit(), r.unit(), r.unit()) * 6.0 - 3.0)
                .collect();
            let nr: Vec<V3d> = (0..n)
                .map(|_| V3d::new(r.unit() - 0.5, r.unit() - 0.5, r.unit()))
                .collect();
            for with_normals in [true, false] {
                let normals = if with_normals { &nr[..] } else { &[] };
                for (po, no) in (0..4).flat_map(|a| (0..4).map(move |b| (a, b))) {
                    let sentinel = V3d::splat(-7.5);
                    let run = |stream: bool| {
                        let mut op = vec![sentinel; n + 8];
                        let mut on = vec![sentinel; if with_normals { n + 8 } else { 0 }];
                        let on_slice: &mut [V3d] = if with_normals {
                            &mut on[no..no + n]
                        } else {
                            &mut []
                        };
                        let split = stream_split(
                            op[po..].as_ptr() as usize,
                            with_normals.then_some(on_slice.as_ptr() as usize),
                            n,
                        );
                        let top = skin_with(
                            &pal,
                            &weights,
                            &indices,
                            &p,
                            normals,
                            &mut op[po..po + n],
                            on_slice,
                            stream,
                        );
                        (op, on, top, split)
                    };
                    let (sp, sn, st, split) = run(true);
                    let (op, on, ot, _) = run(false);
                    match split {
                        Some(_) => streamed += 1,
                        None => fallback += 1,
                    }
                    let what = format!("n {n} normals {with_normals} offsets {po} {no}");
                    assert_eq!(st, ot, "{what}");
                    assert_eq!(bits(&sp), bits(&op), "{what}");
                    // Normals: the ordinary kernel normalises lone vertices with a dot
                    // product instruction, which rounds differently from the groups' sums.
                    for (i, (a, b)) in sn.iter().zip(&on).enumerate() {
                        assert!((*a - *b).abs().max_element() <= 1e-6, "{what}: normal {i}");
                    }
                    // Outside the slices: untouched.
                    for (i, v) in sp.iter().enumerate() {
                        if !(po..po + n).contains(&i) {
                            assert_eq!(*v, sentinel, "{what}: position {i}");
                        }
                    }
                    for (i, v) in sn.iter().enumerate() {
                        if !(no..no + n).contains(&i) {
                            assert_eq!(*v, sentinel, "{what}: normal {i}");
                        }
                    }
                }
            }
        }
        assert!(streamed > 100 && fallback > 100, "{streamed} {fallback}");
    }
}
