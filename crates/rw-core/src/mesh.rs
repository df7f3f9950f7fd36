//! RpMeshHeader and RpMesh (User Guide Volume I, §13.5.5): the BinMesh plugin (0x50E, L-9)
//! of geometries and world sectors — triangle lists or strips grouped by material — and
//! conversion between meshes and triangles (R-GE-8).

use crate::error::{Error, Result};
use crate::plugin::registry::downcast;
use crate::plugin::{PluginData, StreamCodec};
use crate::stream::{ReadCtx, Reader, Writer};

/// `rpMESHHEADERTRISTRIP`.
pub const MESH_TRISTRIP: u32 = 0x01;
/// `rpMESHHEADERTRIFAN`.
pub const MESH_TRIFAN: u32 = 0x02;
/// `rpMESHHEADERLINELIST`.
pub const MESH_LINELIST: u32 = 0x04;
/// `rpMESHHEADERPOLYLINE`.
pub const MESH_POLYLINE: u32 = 0x08;
/// `rpMESHHEADERPOINTLIST`.
pub const MESH_POINTLIST: u32 = 0x10;
/// `rpMESHHEADERUNINDEXED`.
pub const MESH_UNINDEXED: u32 = 0x100;

/// `RpMesh`: the indices of one material.
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    /// Number of indices (also stored for native meshes, which carry no index array).
    pub num_indices: u32,
    /// Slot in the owner's material list.
    pub material: i32,
    /// The indices (empty for native meshes).
    pub indices: Vec<u32>,
}

/// How the index arrays are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IndexStorage {
    /// u32 indices (every platform-independent mesh).
    U32,
    /// u16 indices (WarDrum OpenGL native meshes).
    U16,
    /// No indices (native meshes: the platform data holds them).
    None,
}

/// `RpMeshHeader`: the BinMesh plugin data.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshHeader {
    /// `rpMESHHEADER…` flags (0 list, 1 strip); other bits kept raw.
    pub flags: u32,
    /// Meshes in stored order.
    pub meshes: Vec<Mesh>,
    /// Index storage.
    pub storage: IndexStorage,
}

/// What the BinMesh codec needs of its owner (geometry or world sector).
pub trait MeshOwner {
    /// Whether the owner's vertex data is platform native (meshes then carry no indices).
    fn is_native(&self) -> bool;
    /// Number of vertices (indices must be below it).
    fn vertex_count(&self) -> usize;
    /// Number of material slots (mesh material indices must be below it).
    fn material_count(&self) -> usize;
}

impl MeshHeader {
    /// Whether the meshes are triangle strips.
    pub fn is_tristrip(&self) -> bool {
        self.flags & MESH_TRISTRIP != 0
    }

    /// `totalIndicesInMesh`.
    pub fn total_indices(&self) -> u32 {
        self.meshes
            .iter()
            .fold(0u32, |a, m| a.wrapping_add(m.num_indices))
    }

    /// The triangles the meshes describe, as `([v0, v1, v2], material)`: lists are index
    /// triples; strips give `(s[i], s[i+1], s[i+2])` for even i and `(s[i+1], s[i], s[i+2])`
    /// for odd i, dropping degenerate joins (R-GE-8).
    pub fn triangles(&self) -> Vec<([u32; 3], i32)> {
        let mut out = Vec::new();
        for m in &self.meshes {
            let s = &m.indices;
            if self.is_tristrip() {
                for i in 0..s.len().saturating_sub(2) {
                    let t = if i % 2 == 0 {
                        [s[i], s[i + 1], s[i + 2]]
                    } else {
                        [s[i + 1], s[i], s[i + 2]]
                    };
                    if t[0] != t[1] && t[1] != t[2] && t[0] != t[2] {
                        out.push((t, m.material));
                    }
                }
            } else {
                for t in s.chunks_exact(3) {
                    out.push(([t[0], t[1], t[2]], m.material));
                }
            }
        }
        out
    }

    /// Builds meshes from triangles, grouped by material in ascending material index, as
    /// lists, or as strips (one strip per material, triangles joined by degenerate
    /// triangles) when `tristrip` is set (the R-GE-8 regeneration after a polygon lock).
    pub fn from_triangles(triangles: &[([u32; 3], i32)], tristrip: bool) -> MeshHeader {
        let mut mats: Vec<i32> = triangles.iter().map(|t| t.1).collect();
        mats.sort_unstable();
        mats.dedup();
        let meshes = mats
            .into_iter()
            .map(|mat| {
                let tris = triangles.iter().filter(|t| t.1 == mat).map(|t| t.0);
                let indices = if tristrip {
                    strip_of(tris)
                } else {
                    tris.flatten().collect()
                };
                Mesh {
                    num_indices: indices.len() as u32,
                    material: mat,
                    indices,
                }
            })
            .collect();
        MeshHeader {
            flags: if tristrip { MESH_TRISTRIP } else { 0 },
            meshes,
            storage: IndexStorage::U32,
        }
    }
}

/// One strip holding every triangle: each triangle starts at an even position (so its
/// winding is kept) and is joined to the previous one by repeated indices.
fn strip_of(tris: impl Iterator<Item = [u32; 3]>) -> Vec<u32> {
    let mut s: Vec<u32> = Vec::new();
    for t in tris {
        if let Some(&last) = s.last() {
            s.push(last);
            s.push(t[0]);
            if s.len() % 2 == 1 {
                s.push(t[0]);
            }
        }
        s.extend_from_slice(&t);
    }
    s
}

/// The BinMesh stream codec (plugin 0x50E).
pub struct BinMeshCodec;

impl<O: MeshOwner> StreamCodec<O> for BinMeshCodec {
    fn read(
        &self,
        r: &mut Reader<'_>,
        owner: &O,
        _ctx: &mut ReadCtx<'_>,
    ) -> Result<Box<dyn PluginData>> {
        let start = r.offset();
        let size = r.remaining();
        let flags = r.u32()?;
        let n = r.u32()?;
        let total = r.u32()?;
        let n = r.check_count("meshes", i64::from(n), 8)?;
        // Which index storage: u32 normally; for native owners none, or u16 (WarDrum GL)
        // when the size says so.
        let storage = if !owner.is_native() {
            IndexStorage::U32
        } else if size == 12 + 8 * n {
            IndexStorage::None
        } else {
            IndexStorage::U16
        };
        let nv = owner.vertex_count() as u32;
        let slots = owner.material_count();
        let mut meshes = Vec::with_capacity(n);
        let mut sum = 0u64;
        for i in 0..n {
            let num = r.u32()?;
            let material = r.i32()?;
            sum += u64::from(num);
            if material < 0 || material as usize >= slots {
                return Err(r.invalid(format!(
                    "mesh {i} material {material} outside the {slots} material slots"
                )));
            }
            let indices = match storage {
                IndexStorage::None => Vec::new(),
                IndexStorage::U32 => {
                    let k = r.check_count("mesh indices", i64::from(num), 4)?;
                    let at = r.offset();
                    let v = r.u32_array(k)?;
                    if !owner.is_native() {
                        if let Some(bad) = v.iter().position(|&x| x >= nv) {
                            return Err(Error::invalid(
                                at + 4 * bad as u64,
                                format!("mesh {i} index {} not below {nv} vertices", v[bad]),
                            ));
                        }
                    }
                    v
                }
                IndexStorage::U16 => {
                    let k = r.check_count("mesh indices", i64::from(num), 2)?;
                    (0..k)
                        .map(|_| r.u16().map(u32::from))
                        .collect::<Result<_>>()?
                }
            };
            meshes.push(Mesh {
                num_indices: num,
                material,
                indices,
            });
        }
        if sum != u64::from(total) {
            return Err(Error::invalid(
                start + 8,
                format!("total index count {total} differs from the meshes' sum {sum}"),
            ));
        }
        Ok(Box::new(MeshHeader {
            flags,
            meshes,
            storage,
        }))
    }

    fn write(&self, data: &dyn PluginData, _owner: &O, w: &mut Writer) -> Result<bool> {
        let h = downcast::<MeshHeader>(data)?;
        w.u32(h.flags);
        w.u32(h.meshes.len() as u32);
        w.u32(h.total_indices());
        for m in &h.meshes {
            w.u32(m.num_indices);
            w.i32(m.material);
            match h.storage {
                IndexStorage::None => {}
                IndexStorage::U32 => w.u32_array(&m.indices),
                IndexStorage::U16 => w.records(&m.indices, |&i| (i as u16).to_le_bytes()),
            }
        }
        Ok(true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// R-GE-8: strips de-strip with alternating winding and degenerate joins dropped; the
    /// regenerated strip describes the same triangles.
    #[test]
    fn r_ge_8_strips() {
        let h = MeshHeader {
            flags: MESH_TRISTRIP,
            meshes: vec![Mesh {
                num_indices: 6,
                material: 0,
                indices: vec![0, 1, 2, 3, 3, 4],
            }],
            storage: IndexStorage::U32,
        };
        assert_eq!(
            h.triangles(),
            vec![([0, 1, 2], 0), ([2, 1, 3], 0)],
            "(0,1,2), (2,1,3); the two degenerate joins dropped"
        );
        let tris = vec![([0, 1, 2], 1), ([3, 4, 5], 0), ([6, 7, 8], 1)];
        let strips = MeshHeader::from_triangles(&tris, true);
        assert_eq!(strips.meshes.len(), 2);
        assert_eq!(strips.meshes[0].material, 0);
        let mut back = strips.triangles();
        back.sort();
        let mut want = tris.clone();
        want.sort();
        assert_eq!(back, want);
        let lists = MeshHeader::from_triangles(&tris, false);
        assert_eq!(lists.meshes[1].indices, vec![0, 1, 2, 6, 7, 8]);
    }
}
