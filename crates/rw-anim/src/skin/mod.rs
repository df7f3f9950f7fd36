//! RpSkin (User Guide Volume II, chapter 15): per-vertex bone weights and indices with the
//! inverse bone matrices of a skinned geometry, its stream (geometry plugin chunk 0x116), the
//! skin pipeline type and hierarchy link of atomics, and CPU skinning of positions and
//! normals.
//!
//! The skinning itself is a small job over slices ([`SkinningJob`]): bone palette, weights,
//! packed indices and input vertices in, skinned vertices out. [`BonePalette::for_hierarchy`]
//! builds the palette RenderWare's skin pipeline uses (R-IBM-4), and [`clump_skin_atomic`]
//! runs both for an atomic of a clump.

mod atomic;
#[cfg(target_arch = "x86_64")]
mod avx2;
mod job;
mod stream;

use rw_core::error::{Error, Result};
use rw_core::geometry::Geometry;
use rw_core::types::RwMatrix;

pub use atomic::{
    atomic_get_hierarchy, atomic_get_type, atomic_set_hierarchy, atomic_set_type,
    clump_atomic_get_type, clump_skin_atomic, clump_skin_atomic_into, SkinAtomic, SkinnedVertices,
};
pub use job::{BonePalette, SkinningJob};
pub use stream::{attach, SkinAtomicCodec, SkinGeometryCodec};

/// `rwID_SKINPLUGIN`: the plugin ID of RpSkin (geometry and atomic extension chunk 0x116, and
/// the plugin named by a skinned atomic's right-to-render chunk).
pub const SKIN_PLUGIN_ID: u32 = 0x116;

/// `rwID_MATERIALEFFECTSPLUGIN`: the MatFX plugin, for the MATFX skin pipeline.
pub const MATFX_PLUGIN_ID: u32 = 0x120;

/// `rwID_TOONPLUGIN`: the Toon plugin (FX Pack), for the TOON skin pipeline.
pub const TOON_PLUGIN_ID: u32 = 0x12E;

/// The most bones one skin can index (`RwUInt8` bone indices, R-SK-5; RW 3.7's
/// `rpSKINMAXNUMBEROFMATRICES`).
pub const MAX_BONES: usize = 256;

/// `RwMatrixWeights`: the weights of a vertex's four bone slots; `w0` belongs to the bone in
/// byte 0 (the least significant) of the vertex's packed indices.
///
/// The valid weights come first: skinning stops at the first weight equal to 0.0 (R-SK-2).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[repr(C)]
pub struct MatrixWeights {
    /// Weight of the bone in byte 0.
    pub w0: f32,
    /// Weight of the bone in byte 1.
    pub w1: f32,
    /// Weight of the bone in byte 2.
    pub w2: f32,
    /// Weight of the bone in byte 3.
    pub w3: f32,
}

impl MatrixWeights {
    /// An `RwMatrixWeights` from an array `[w0, w1, w2, w3]`.
    pub const fn new(w: [f32; 4]) -> MatrixWeights {
        MatrixWeights {
            w0: w[0],
            w1: w[1],
            w2: w[2],
            w3: w[3],
        }
    }

    /// The `RwMatrixWeights` members as `[w0, w1, w2, w3]`.
    pub const fn to_array(self) -> [f32; 4] {
        [self.w0, self.w1, self.w2, self.w3]
    }

    /// How many leading weights are non-zero: the slots RpSkin's matrix blend uses (R-SK-2).
    pub fn active_count(&self) -> usize {
        self.to_array().iter().take_while(|&&w| w != 0.0).count()
    }
}

/// The seed's `PACK(b1, b2, b3, b4)` macro: `(b4 << 24) + (b3 << 16) + (b2 << 8) + b1`, the
/// packed bone indices of one vertex (R-SK-4); `b1` goes with weight `w0`.
pub const fn pack_indices(b1: u8, b2: u8, b3: u8, b4: u8) -> u32 {
    ((b4 as u32) << 24) | ((b3 as u32) << 16) | ((b2 as u32) << 8) | b1 as u32
}

/// The inverse of the seed's `PACK` macro for one slot: the bone of weight slot `slot` (0–3)
/// in packed indices, `(packed >> 8·slot) & 0xFF`.
pub const fn unpack_index(packed: u32, slot: u32) -> u8 {
    (packed >> (8 * (slot & 3))) as u8
}

/// `RpSkinType`: the skin render pipeline of an atomic.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SkinType {
    /// `rpNASKINTYPE` (0): not a skin pipeline.
    NotSkinned,
    /// `rpSKINTYPEGENERIC` (1).
    Generic,
    /// `rpSKINTYPEMATFX` (2; the seed's `rpSKINTYPEMATERIAL`): needs RpMatFX.
    MatFx,
    /// `rpSKINTYPETOON` (3): needs the Toon plugin of the FX Pack.
    Toon,
}

impl SkinType {
    /// The `RpSkinType` value (the right-to-render chunk's extra data).
    pub const fn raw(self) -> u32 {
        match self {
            SkinType::NotSkinned => 0,
            SkinType::Generic => 1,
            SkinType::MatFx => 2,
            SkinType::Toon => 3,
        }
    }

    /// The `RpSkinType` of a raw value, `None` for an unknown one.
    pub const fn from_raw(raw: u32) -> Option<SkinType> {
        match raw {
            0 => Some(SkinType::NotSkinned),
            1 => Some(SkinType::Generic),
            2 => Some(SkinType::MatFx),
            3 => Some(SkinType::Toon),
            _ => None,
        }
    }
}

/// The split data of a skin (`RtSkinSplitAtomicSplitGeometry`'s output, §4.5): the bone
/// limit, the bone remap table and the per-mesh bone run-length tables. An unsplit skin
/// streams the bone limit and zero counts.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct SplitData {
    /// `boneLimit`: the most bones one mesh of the split geometry uses (0 when unsplit).
    pub bone_limit: i32,
    /// `remapIndices`: one entry per bone when split, else empty.
    pub remap_indices: Vec<u8>,
    /// `rleCount`: per mesh, `(start, size)` into [`SplitData::rle`].
    pub rle_count: Vec<(u8, u8)>,
    /// `rle`: runs of `(startBone, n)` bones.
    pub rle: Vec<(u8, u8)>,
}

impl SplitData {
    /// `numMeshes`.
    pub fn num_meshes(&self) -> usize {
        self.rle_count.len()
    }
}

/// How a skin was laid out in its stream, kept so that a rewrite is byte-identical.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub(crate) struct StreamLayout {
    /// Byte 3 of the header word (0 in RenderWare's files).
    pub header_byte3: u8,
    /// The three padding words of each streamed inverse bone matrix (`RwMatrix` pads: RW
    /// writes whatever memory held, 0xCDCDCDCD in the SDK's files).
    pub ibm_pads: Vec<[u32; 3]>,
    /// Pre-3.4 layout (no used-bone list, no split data).
    pub old_format: Option<OldFormat>,
}

/// What the pre-3.4 skin layout has that the current one has not.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub(crate) struct OldFormat {
    /// Header bytes 1–3 (byte 1 is 0: no used-bone list).
    pub header: [u8; 3],
    /// The word before each inverse bone matrix (0xDEADDEAD).
    pub markers: Vec<u32>,
}

/// `RpSkin`: the skinning data of a geometry — per-vertex weights and packed bone indices
/// in the geometry's vertex order, and one inverse bone matrix (skin space to bone space) per
/// bone, in bone (= hierarchy node) order. `RpSkinDestroy` is `Drop` (a geometry drops its
/// skin with it; hierarchies are not affected).
#[derive(Debug, Clone, PartialEq)]
pub struct Skin {
    num_bones: usize,
    weights: Vec<MatrixWeights>,
    indices: Vec<u32>,
    ibms: Vec<RwMatrix>,
    max_weights: u8,
    used_bones: Vec<u8>,
    split: SplitData,
    pub(crate) layout: StreamLayout,
}

impl Skin {
    /// `RpSkinCreate(numVertices, numBones, vertexWeights, vertexIndices,
    /// inverseMatrices)`: copies the arrays and derives the maximum weight count and the
    /// used-bone list (ascending).
    ///
    /// Errors (RenderWare asserts these): no vertices, a bone count outside 1..=256, arrays
    /// whose lengths do not match the counts, a vertex whose first weight is 0 (it would have
    /// no influence), a non-finite weight, or a bone index at or past `num_bones` in a used
    /// slot. Weights that do not sum to 1 are accepted: skinning uses the plain weighted sum
    /// and never renormalises (R-SK-1).
    pub fn create(
        num_vertices: usize,
        num_bones: usize,
        weights: &[MatrixWeights],
        indices: &[u32],
        inverse_matrices: &[RwMatrix],
    ) -> Result<Skin> {
        let fail = |msg: String| Err(Error::usage(format!("RpSkinCreate: {msg}")));
        if num_vertices == 0 {
            return fail("no vertices".into());
        }
        if !(1..=MAX_BONES).contains(&num_bones) {
            return fail(format!("{num_bones} bones (1 to 256)"));
        }
        if weights.len() != num_vertices || indices.len() != num_vertices {
            return fail(format!(
                "{} weights and {} indices for {num_vertices} vertices",
                weights.len(),
                indices.len()
            ));
        }
        if inverse_matrices.len() != num_bones {
            return fail(format!(
                "{} inverse bone matrices for {num_bones} bones",
                inverse_matrices.len()
            ));
        }
        for (v, (w, &packed)) in weights.iter().zip(indices).enumerate() {
            if w.w0 == 0.0 {
                return fail(format!("vertex {v} has first weight 0"));
            }
            if !w.to_array().iter().all(|x| x.is_finite()) {
                return fail(format!("vertex {v} has a non-finite weight"));
            }
            for slot in 0..w.active_count() as u32 {
                let b = unpack_index(packed, slot) as usize;
                if b >= num_bones {
                    return fail(format!(
                        "vertex {v} uses bone {b} of {num_bones} in slot {slot}"
                    ));
                }
            }
        }
        let (max_weights, used_bones) = derive_usage(weights, indices);
        Ok(Skin {
            num_bones,
            weights: weights.to_vec(),
            indices: indices.to_vec(),
            ibms: inverse_matrices.to_vec(),
            max_weights,
            used_bones,
            split: SplitData::default(),
            layout: StreamLayout {
                header_byte3: 0,
                ibm_pads: vec![[0; 3]; num_bones],
                old_format: None,
            },
        })
    }

    /// `RpSkinGetNumBones`.
    pub fn num_bones(&self) -> usize {
        self.num_bones
    }

    /// The `numVertices` of `RpSkinCreate` (`RpGeometryGetNumVertices` of the skin's
    /// geometry).
    pub fn num_vertices(&self) -> usize {
        self.weights.len()
    }

    /// `RpSkinGetVertexBoneWeights`: one entry per vertex.
    pub fn vertex_bone_weights(&self) -> &[MatrixWeights] {
        &self.weights
    }

    /// `RpSkinGetVertexBoneIndices`: one packed word per vertex ([`pack_indices`]).
    pub fn vertex_bone_indices(&self) -> &[u32] {
        &self.indices
    }

    /// `RpSkinGetSkinToBoneMatrices`: the inverse bone matrices, indexed like the hierarchy's
    /// nodes (`RpHAnimIDGetIndex`). Their flags word is kept as streamed.
    pub fn skin_to_bone_matrices(&self) -> &[RwMatrix] {
        &self.ibms
    }

    /// `maxNumWeights` (`boneData.numWeights`): the largest number of leading non-zero
    /// weights of any vertex, 1–4 (as streamed for skins read from a file).
    pub fn max_weights(&self) -> usize {
        self.max_weights as usize
    }

    /// `usedBoneList`: each bone a non-zero weight refers to, once (ascending for created
    /// skins; stream order, RW 3.7's first-occurrence order, for skins read from a file).
    pub fn used_bones(&self) -> &[u8] {
        &self.used_bones
    }

    /// `RpSkinIsSplit`: whether the skin carries split data (`numMeshes > 0`).
    pub fn is_split(&self) -> bool {
        self.split.num_meshes() > 0
    }

    /// The split data (bone limit 0 and no meshes when unsplit).
    pub fn split_data(&self) -> &SplitData {
        &self.split
    }

    /// Sets the split data (what `RtSkinSplitAtomicSplitGeometry` stores). The remap table
    /// must have one entry per bone when there are meshes, and none otherwise; at most 255
    /// meshes and runs fit their byte-sized references.
    pub fn set_split_data(&mut self, split: SplitData) -> Result<()> {
        let meshes = split.num_meshes();
        let want_remap = if meshes > 0 { self.num_bones } else { 0 };
        if split.remap_indices.len() != want_remap {
            return Err(Error::usage(format!(
                "split data: {} remap indices for {} bones and {meshes} meshes",
                split.remap_indices.len(),
                self.num_bones
            )));
        }
        if meshes == 0 && !split.rle.is_empty() {
            return Err(Error::usage("split data: bone runs without meshes"));
        }
        if meshes > i32::MAX as usize || split.rle.len() > i32::MAX as usize {
            return Err(Error::usage("split data: too many meshes or runs"));
        }
        self.split = split;
        Ok(())
    }

    /// Checks what `RpSkinCreate` asserts for a skin read from a file (which is not checked on
    /// read): every used weight slot names a bone below [`Skin::num_bones`]. [`SkinningJob`]
    /// reports such indices too.
    pub fn validate_bone_indices(&self) -> Result<()> {
        for (v, (w, &packed)) in self.weights.iter().zip(&self.indices).enumerate() {
            for slot in 0..w.active_count() as u32 {
                let b = unpack_index(packed, slot) as usize;
                if b >= self.num_bones {
                    return Err(Error::usage(format!(
                        "skin vertex {v} uses bone {b} of {} in slot {slot}",
                        self.num_bones
                    )));
                }
            }
        }
        Ok(())
    }
}

/// The inverse bone matrix as the seed's exporter code computes it (§15.2.2:
/// `RwMatrixInvert(inv, rootLTM)`, `RwMatrixMultiply(rel, LTM, inv)`,
/// `RwMatrixInvert(ibm, rel)`) for `RpSkinCreate`: `inverse(LTM(bone) × inverse(LTM(root)))`.
/// For skinning to be the identity in the bind pose, `root_ltm` must be the LTM of the skin
/// space — the atomic's frame (or, for a local-space hierarchy, the parent frame of its root).
/// A singular matrix is an error.
pub fn inverse_bone_matrix(bone_ltm: &RwMatrix, root_ltm: &RwMatrix) -> Result<RwMatrix> {
    let relative = RwMatrix::multiply(bone_ltm, &root_ltm.invert()?);
    relative.invert()
}

/// The largest leading non-zero weight count (at least 1) and the used bones, ascending.
pub(crate) fn derive_usage(weights: &[MatrixWeights], indices: &[u32]) -> (u8, Vec<u8>) {
    let mut used = [false; MAX_BONES];
    let mut max = 1usize;
    for (w, &packed) in weights.iter().zip(indices) {
        let n = w.active_count();
        max = max.max(n);
        for slot in 0..n as u32 {
            used[unpack_index(packed, slot) as usize] = true;
        }
    }
    let list = (0..MAX_BONES)
        .filter(|&b| used[b])
        .map(|b| b as u8)
        .collect();
    (max as u8, list)
}

/// `RpSkinGeometrySetSkin(geometry, skin)`: attaches `skin` to the geometry (streamed with it
/// as chunk 0x116 once the skin plugin is attached to the engine), or with `None` detaches
/// the current one. Returns the skin the geometry had. The skin must have one entry per
/// vertex of the geometry (its stream has no vertex count of its own).
pub fn geometry_set_skin(geometry: &mut Geometry, skin: Option<Skin>) -> Result<Option<Skin>> {
    if let Some(s) = &skin {
        let nv = geometry.num_vertices.max(0) as usize;
        if s.num_vertices() != nv {
            return Err(Error::usage(format!(
                "RpSkinGeometrySetSkin: a skin of {} vertices on a geometry of {nv}",
                s.num_vertices()
            )));
        }
    }
    let old = geometry.extension.get::<Skin>().cloned();
    match skin {
        Some(s) => geometry.extension.set(SKIN_PLUGIN_ID, Box::new(s)),
        None => {
            if old.is_some() {
                geometry.extension.remove(SKIN_PLUGIN_ID);
            }
        }
    }
    Ok(old)
}

/// `RpSkinGeometryGetSkin(geometry)`.
pub fn geometry_get_skin(geometry: &Geometry) -> Option<&Skin> {
    geometry.extension.get::<Skin>()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pack_and_unpack() {
        let p = pack_indices(1, 2, 3, 4);
        assert_eq!(p, 0x0403_0201);
        for j in 0..4 {
            assert_eq!(unpack_index(p, j), j as u8 + 1);
        }
    }

    #[test]
    fn skin_type_raw_values() {
        for t in [
            SkinType::NotSkinned,
            SkinType::Generic,
            SkinType::MatFx,
            SkinType::Toon,
        ] {
            assert_eq!(SkinType::from_raw(t.raw()), Some(t));
        }
        assert_eq!(SkinType::from_raw(4), None);
    }

    #[test]
    fn derive_usage_counts_leading_weights_only() {
        let w = [MatrixWeights::new([1.0, 0.0, 0.5, 0.0])];
        let (max, used) = derive_usage(&w, &[pack_indices(3, 1, 2, 0)]);
        assert_eq!(max, 1);
        assert_eq!(used, vec![3]);
    }
}
