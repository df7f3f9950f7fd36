//! CPU skinning as a job over slices (the generic skin pipeline's matrix blend, R-IBM-4):
//! a [`BonePalette`] of per-bone skin matrices, and a [`SkinningJob`] that blends them per
//! vertex by the vertex's weights (stopping at the first zero weight, R-SK-2) and transforms
//! its position and normal.

use std::fmt;

use glam::{Affine3A, Vec3, Vec4};
use rw_core::error::{Error, Result};
use rw_core::frame::{FrameId, Frames};
use rw_core::types::{RwMatrix, V3d};

use super::{MatrixWeights, Skin, MAX_BONES};
use crate::hanim::{flags, Hierarchy};

/// The skin matrices of one skinning pass, one per bone (`S_i = IBM_i × M_i × X`, R-IBM-4),
/// as glam affine transforms. Stored padded to 256 entries so that a byte-sized bone index
/// always lands inside the array; the padding holds zero matrices.
#[derive(Clone)]
pub struct BonePalette {
    matrices: Box<[Affine3A; MAX_BONES]>,
    /// The same matrices for the skinning loop: three columns with the translation in their
    /// fourth lanes, `(x_axis, t.x)`, `(y_axis, t.y)`, `(z_axis, t.z)`.
    packed: Box<[[Vec4; 3]; MAX_BONES]>,
    /// The same matrices as rows `right, up, at, pos` (each padded to four lanes) for the
    /// AVX2 kernel, with its zero matrix for ignored weight slots after them.
    #[cfg(target_arch = "x86_64")]
    rows: Box<super::avx2::Palette>,
    num_bones: usize,
}

impl fmt::Debug for BonePalette {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("BonePalette")
            .field("num_bones", &self.num_bones)
            .field("matrices", &self.matrices())
            .finish()
    }
}

impl BonePalette {
    /// A palette of the given skin matrices (each takes a skin-space point to its skinned
    /// position for a full weight on that bone), as RpSkin's pipeline computes them per
    /// atomic. At most 256 (`rpSKINMAXNUMBEROFMATRICES`).
    pub fn new(matrices: &[Affine3A]) -> Result<BonePalette> {
        if matrices.len() > MAX_BONES {
            return Err(Error::usage(format!(
                "{} bone matrices (at most 256)",
                matrices.len()
            )));
        }
        let mut m = Box::new([Affine3A::ZERO; MAX_BONES]);
        m[..matrices.len()].copy_from_slice(matrices);
        let mut packed = Box::new([[Vec4::ZERO; 3]; MAX_BONES]);
        for (p, a) in packed.iter_mut().zip(matrices) {
            *p = [
                a.matrix3.x_axis.extend(a.translation.x),
                a.matrix3.y_axis.extend(a.translation.y),
                a.matrix3.z_axis.extend(a.translation.z),
            ];
        }
        #[cfg(target_arch = "x86_64")]
        let rows = {
            let mut rows = Box::new([super::avx2::Rows::default(); MAX_BONES + 1]);
            for (r, a) in rows.iter_mut().zip(matrices) {
                let (x, y, z, t) = (
                    a.matrix3.x_axis,
                    a.matrix3.y_axis,
                    a.matrix3.z_axis,
                    a.translation,
                );
                r.0 = [
                    x.x, x.y, x.z, 0.0, y.x, y.y, y.z, 0.0, z.x, z.y, z.z, 0.0, t.x, t.y, t.z, 0.0,
                ];
            }
            rows
        };
        Ok(BonePalette {
            matrices: m,
            packed,
            #[cfg(target_arch = "x86_64")]
            rows,
            num_bones: matrices.len(),
        })
    }

    /// [`BonePalette::new`] from `RwMatrix`es (row vectors, `p' = p·M`).
    pub fn from_rw_matrices(matrices: &[RwMatrix]) -> Result<BonePalette> {
        let a: Vec<Affine3A> = matrices.iter().map(RwMatrix::to_affine).collect();
        BonePalette::new(&a)
    }

    /// The skin pipeline's matrix set-up (R-IBM-4; internal to RpSkin's pipelines):
    /// `S_i = IBM_i × M_i × X` for each bone `i` of `skin`, where `bone_matrices[i]` is the
    /// bone's current matrix `M_i` (the hierarchy's matrix, or its frame's LTM) and `x`
    /// the inverse of the skin space's LTM (`None`: identity, for local-space hierarchies).
    /// `bone_matrices` needs at least `numBones` entries.
    pub fn skin_matrices(
        skin: &Skin,
        bone_matrices: &[RwMatrix],
        x: Option<&RwMatrix>,
    ) -> Result<BonePalette> {
        let n = skin.num_bones();
        if bone_matrices.len() < n {
            return Err(Error::usage(format!(
                "{} bone matrices for a skin of {n} bones",
                bone_matrices.len()
            )));
        }
        let x = x.map_or(Affine3A::IDENTITY, RwMatrix::to_affine);
        let s: Vec<Affine3A> = skin
            .skin_to_bone_matrices()
            .iter()
            .zip(bone_matrices)
            .map(|(ibm, m)| x * m.to_affine() * ibm.to_affine())
            .collect();
        BonePalette::new(&s)
    }

    /// The palette for skinning an atomic on frame `atomic_frame` with `hierarchy` (R-IBM-4):
    /// `M_i` is the hierarchy's matrix `i`, or with NOMATRICES the LTM of node `i`'s frame
    /// (which must be attached); `X` is the identity for a local-space hierarchy, else the
    /// inverse of the atomic frame's LTM. Frames are synchronised as their LTMs are read.
    /// Errors: fewer nodes than bones, an unattached node under NOMATRICES, a missing frame, a
    /// singular atomic LTM.
    pub fn for_hierarchy(
        skin: &Skin,
        hierarchy: &Hierarchy,
        frames: &mut Frames,
        atomic_frame: FrameId,
    ) -> Result<BonePalette> {
        let n = skin.num_bones();
        if hierarchy.num_nodes() < n {
            return Err(Error::usage(format!(
                "a hierarchy of {} nodes for a skin of {n} bones",
                hierarchy.num_nodes()
            )));
        }
        let x = if hierarchy.flags() & flags::LOCAL_SPACE_MATRICES != 0 {
            None
        } else {
            Some(frames.get_ltm(atomic_frame)?.invert()?)
        };
        match hierarchy.matrix_array() {
            Some(m) => BonePalette::skin_matrices(skin, m, x.as_ref()),
            None => {
                let mut ltms = Vec::with_capacity(n);
                for (i, node) in hierarchy.nodes()[..n].iter().enumerate() {
                    let f = node.frame.ok_or_else(|| {
                        Error::usage(format!(
                            "node {i} of a NOMATRICES hierarchy is not attached to a frame"
                        ))
                    })?;
                    ltms.push(frames.get_ltm(f)?);
                }
                BonePalette::skin_matrices(skin, &ltms, x.as_ref())
            }
        }
    }

    /// The number of bones (`RpSkinGetNumBones` of the skin it was made for).
    pub fn num_bones(&self) -> usize {
        self.num_bones
    }

    /// The bones' skin matrices (RpSkin's per-atomic matrix array).
    pub fn matrices(&self) -> &[Affine3A] {
        &self.matrices[..self.num_bones]
    }
}

/// One skinning pass over a vertex array: inputs `palette`, per-vertex `weights` and packed
/// `indices` (a skin's arrays), `positions` and optional `normals` (empty: none), outputs
/// `out_positions` and `out_normals` (empty when there are no normals).
///
/// Per vertex: `M = Σ w_j · S_{bone_j}` over the weight slots up to the first weight equal to
/// 0.0 (R-SK-2; a vertex whose first weight is 0 collapses to the origin), then
/// `p' = p·M` and `n' = normalise(n·M₃ₓ₃)` (zero if it degenerates). Weights are used as
/// given: sums other than 1 scale the result (R-SK-1).
#[derive(Debug)]
pub struct SkinningJob<'a> {
    /// The bones' skin matrices.
    pub palette: &'a BonePalette,
    /// One entry per vertex.
    pub weights: &'a [MatrixWeights],
    /// One packed word per vertex (byte `j` = bone of weight `j`).
    pub indices: &'a [u32],
    /// Input positions.
    pub positions: &'a [V3d],
    /// Input normals: one per vertex, or empty.
    pub normals: &'a [V3d],
    /// Skinned positions, one per vertex.
    pub out_positions: &'a mut [V3d],
    /// Skinned normals: as many as `normals`.
    pub out_normals: &'a mut [V3d],
}

impl SkinningJob<'_> {
    /// Checks what the skin pipeline takes for granted, the array lengths: weights, indices,
    /// positions and output positions agree,
    /// normals are empty or one per vertex, and output normals match them.
    pub fn validate(&self) -> Result<()> {
        let n = self.positions.len();
        let lens = [
            self.weights.len(),
            self.indices.len(),
            self.out_positions.len(),
        ];
        if lens.iter().any(|&l| l != n)
            || !(self.normals.is_empty() || self.normals.len() == n)
            || self.out_normals.len() != self.normals.len()
        {
            return Err(Error::usage(format!(
                "skinning job: {n} positions, {} weights, {} indices, {} normals, {} output \
                 positions, {} output normals",
                self.weights.len(),
                self.indices.len(),
                self.normals.len(),
                self.out_positions.len(),
                self.out_normals.len()
            )));
        }
        Ok(())
    }

    /// Runs the job — the generic skin pipeline's matrix blend and vertex transform
    /// ([`SkinningJob::validate`] first). An index at or past the palette's bone
    /// count in a used weight slot is an error reported after the pass (the outputs are then
    /// written but meaningless: such a bone counts as a zero matrix).
    ///
    /// On x86-64 CPUs with AVX2 and FMA (detected at run time) this runs a 256-bit kernel;
    /// elsewhere the portable path of [`SkinningJob::run_portable`]. Both give the scalar
    /// reference's results up to float rounding.
    pub fn run(self) -> Result<()> {
        #[cfg(target_arch = "x86_64")]
        if super::avx2::available() {
            self.validate()?;
            let top = super::avx2::skin(
                &self.palette.rows,
                self.weights,
                self.indices,
                self.positions,
                self.normals,
                self.out_positions,
                self.out_normals,
            );
            return self.palette.check_index(top);
        }
        self.run_portable()
    }

    /// [`SkinningJob::run`] without the CPU-specific kernel: 128-bit lanes of baseline
    /// x86-64 (SSE2) or the target's portable SIMD — what `run` does on CPUs without AVX2 and
    /// FMA.
    pub fn run_portable(self) -> Result<()> {
        self.validate()?;
        let pal = &*self.palette.packed;
        let top = if self.normals.is_empty() {
            skin_positions(
                pal,
                self.weights,
                self.indices,
                self.positions,
                self.out_positions,
            )
        } else {
            skin_positions_normals(
                pal,
                self.weights,
                self.indices,
                self.positions,
                self.normals,
                self.out_positions,
                self.out_normals,
            )
        };
        self.palette.check_index(top)
    }

    /// The same computation as [`SkinningJob::run`] in a plain scalar loop (per vertex and
    /// weight slot: transform, scale, add; bounds-checked indexing): the reference of the
    /// tests and benchmarks.
    /// Errors on an index past the palette before writing that vertex.
    pub fn run_scalar(self) -> Result<()> {
        self.validate()?;
        let bones: Vec<[Vec3; 4]> = self
            .palette
            .matrices()
            .iter()
            .map(|m| {
                [
                    m.matrix3.x_axis.into(),
                    m.matrix3.y_axis.into(),
                    m.matrix3.z_axis.into(),
                    m.translation.into(),
                ]
            })
            .collect();
        let has_normals = !self.normals.is_empty();
        for v in 0..self.positions.len() {
            let w = self.weights[v].to_array();
            let packed = self.indices[v];
            let p = self.positions[v];
            let nin = if has_normals {
                self.normals[v]
            } else {
                Vec3::ZERO
            };
            let mut po = Vec3::ZERO;
            let mut no = Vec3::ZERO;
            for (j, &wj) in w.iter().enumerate() {
                if wj == 0.0 {
                    break;
                }
                let b = ((packed >> (8 * j)) & 0xFF) as usize;
                let m = bones.get(b).ok_or_else(|| index_error(b, bones.len()))?;
                po += wj * (m[0] * p.x + m[1] * p.y + m[2] * p.z + m[3]);
                no += wj * (m[0] * nin.x + m[1] * nin.y + m[2] * nin.z);
            }
            self.out_positions[v] = po;
            if has_normals {
                self.out_normals[v] = no.normalize_or_zero();
            }
        }
        Ok(())
    }
}

fn index_error(b: usize, n: usize) -> Error {
    Error::usage(format!(
        "skinning: bone index {b} past the palette's {n} bones"
    ))
}

impl BonePalette {
    /// `end`: one past the highest bone index the pass used (0 if none).
    fn check_index(&self, end: u32) -> Result<()> {
        if end as usize <= self.num_bones {
            Ok(())
        } else {
            Err(index_error(end as usize - 1, self.num_bones))
        }
    }
}

/// Vertices per block of the skinning loop: a block's positions and unnormalised normals are
/// computed first, then its normals are normalised four at a time while still in L1 (this
/// keeps the square root and division off the per-vertex dependency chain).
const BLOCK: usize = 64;

type Packed = [Vec4; 3];

/// `s · m`.
#[inline(always)]
fn scaled(m: &Packed, s: f32) -> Packed {
    let s = Vec4::splat(s);
    [m[0] * s, m[1] * s, m[2] * s]
}

#[inline(always)]
fn add(a: Packed, b: Packed) -> Packed {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// The number of leading non-zero weights.
#[inline(always)]
fn leading(w: &MatrixWeights) -> u32 {
    let m = Vec4::from_array(w.to_array()).cmpne(Vec4::ZERO).bitmask();
    (!m).trailing_zeros()
}

/// The blended matrix of one vertex and one past the highest bone index it used; a vertex
/// whose first weight is 0 gets the zero matrix and 0. The sums are paired to keep the
/// dependency chain short.
#[inline(always)]
fn blend(pal: &[Packed; MAX_BONES], w: &MatrixWeights, packed: u32) -> (Packed, u32) {
    let b = [
        packed & 0xFF,
        (packed >> 8) & 0xFF,
        (packed >> 16) & 0xFF,
        packed >> 24,
    ];
    let m = |k: usize| &pal[b[k] as usize];
    match leading(w) {
        0 => ([Vec4::ZERO; 3], 0),
        1 => (scaled(m(0), w.w0), b[0] + 1),
        2 => (
            add(scaled(m(0), w.w0), scaled(m(1), w.w1)),
            b[0].max(b[1]) + 1,
        ),
        3 => {
            let lo = add(scaled(m(0), w.w0), scaled(m(1), w.w1));
            (add(lo, scaled(m(2), w.w2)), b[0].max(b[1]).max(b[2]) + 1)
        }
        _ => {
            let lo = add(scaled(m(0), w.w0), scaled(m(1), w.w1));
            let hi = add(scaled(m(2), w.w2), scaled(m(3), w.w3));
            (add(lo, hi), b[0].max(b[1]).max(b[2].max(b[3])) + 1)
        }
    }
}

#[inline(always)]
fn point(m: &Packed, p: V3d) -> V3d {
    let t = Vec4::new(m[0].w, m[1].w, m[2].w, 0.0);
    let r = (m[0] * p.x + m[1] * p.y) + (m[2] * p.z + t);
    V3d::new(r.x, r.y, r.z)
}

#[inline(always)]
fn vector(m: &Packed, v: V3d) -> V3d {
    let r = (m[0] * v.x + m[1] * v.y) + m[2] * v.z;
    V3d::new(r.x, r.y, r.z)
}

/// Positions only; returns one past the highest bone index used (0 if none).
fn skin_positions(
    pal: &[Packed; MAX_BONES],
    weights: &[MatrixWeights],
    indices: &[u32],
    positions: &[V3d],
    out: &mut [V3d],
) -> u32 {
    let mut top = 0u32;
    for ((o, p), (w, &packed)) in out
        .iter_mut()
        .zip(positions)
        .zip(weights.iter().zip(indices))
    {
        let (m, t) = blend(pal, w, packed);
        top = top.max(t);
        *o = point(&m, *p);
    }
    top
}

/// Normalises four vectors at once (zero where the length is 0 or not finite).
#[inline(always)]
fn normalize4(v: &mut [V3d]) {
    if let [a, b, c, d] = v {
        let x = Vec4::new(a.x, b.x, c.x, d.x);
        let y = Vec4::new(a.y, b.y, c.y, d.y);
        let z = Vec4::new(a.z, b.z, c.z, d.z);
        let inv = Vec4::ONE / (x * x + y * y + z * z).sqrt();
        let inv = Vec4::select(
            inv.is_finite_mask() & inv.cmpgt(Vec4::ZERO),
            inv,
            Vec4::ZERO,
        );
        let (x, y, z) = (
            (x * inv).to_array(),
            (y * inv).to_array(),
            (z * inv).to_array(),
        );
        *a = V3d::new(x[0], y[0], z[0]);
        *b = V3d::new(x[1], y[1], z[1]);
        *c = V3d::new(x[2], y[2], z[2]);
        *d = V3d::new(x[3], y[3], z[3]);
    }
}

/// Positions and normals; returns one past the highest bone index used (0 if none).
fn skin_positions_normals(
    pal: &[Packed; MAX_BONES],
    weights: &[MatrixWeights],
    indices: &[u32],
    positions: &[V3d],
    normals: &[V3d],
    out_positions: &mut [V3d],
    out_normals: &mut [V3d],
) -> u32 {
    let mut top = 0u32;
    for (((op, on), (p, n)), (w, i)) in out_positions
        .chunks_mut(BLOCK)
        .zip(out_normals.chunks_mut(BLOCK))
        .zip(positions.chunks(BLOCK).zip(normals.chunks(BLOCK)))
        .zip(weights.chunks(BLOCK).zip(indices.chunks(BLOCK)))
    {
        for (((op, on), (p, n)), (w, &packed)) in op
            .iter_mut()
            .zip(on.iter_mut())
            .zip(p.iter().zip(n))
            .zip(w.iter().zip(i))
        {
            let (m, t) = blend(pal, w, packed);
            top = top.max(t);
            *op = point(&m, *p);
            *on = vector(&m, *n);
        }
        let mut quads = on.chunks_exact_mut(4);
        for q in &mut quads {
            normalize4(q);
        }
        for n in quads.into_remainder() {
            *n = n.normalize_or_zero();
        }
    }
    top
}
