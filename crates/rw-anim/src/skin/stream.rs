//! The skin stream (geometry plugin chunk 0x116, §4.5), the atomic side of the plugin, and
//! `RpSkinPluginAttach`.
//!
//! ```text
//! u8  numBones, numUsedBones, maxWeights, 0
//! u8  usedBoneList[numUsedBones]
//! u32 vertexIndices[numVertices]        (numVertices: the geometry's)
//! f32 weights[numVertices][4]
//! RwMatrix ibm[numBones]                (right, flags, up, pad, at, pad, pos, pad)
//! i32 boneLimit, numMeshes, rleSize
//! if numMeshes > 0: u8 remap[numBones], {u8,u8} rleCount[numMeshes], {u8,u8} rle[rleSize]
//! ```
//!
//! The pre-3.4 layout has `numUsedBones = 0` and no used-bone list, a 0xDEADDEAD word before
//! each matrix and no split data; it is recognised by its size and written back as it was.

use std::sync::Arc;

use rw_core::atomic::Atomic;
use rw_core::error::{Error, Result};
use rw_core::geometry::{flags as geometry_flags, Geometry};
use rw_core::plugin::registry::downcast;
use rw_core::plugin::{PluginData, StreamCodec};
use rw_core::stream::{ReadCtx, Reader, Writer};
use rw_core::types::{RwMatrix, V3d};
use rw_core::Engine;

use super::atomic::{on_rights, SkinAtomic, Support};
use super::{
    derive_usage, MatrixWeights, OldFormat, Skin, SplitData, StreamLayout, MATFX_PLUGIN_ID,
    SKIN_PLUGIN_ID, TOON_PLUGIN_ID,
};

/// Bytes per vertex: packed indices and four weights.
const VERTEX_SIZE: usize = 4 + 16;
/// Bytes per streamed `RwMatrix`.
const MATRIX_SIZE: usize = 64;

/// The geometry stream callbacks of RpSkin (`SkinGeometryRead`, `…Write`, `…Size`).
///
/// Reading needs the geometry's vertex count (the owner's `num_vertices`). Errors — the chunk
/// then stays raw, byte for byte — are: a native (platform-instanced) geometry, counts past
/// the chunk, negative split counts, or split runs without meshes. Bone indices are not
/// checked on read ([`Skin::validate_bone_indices`]).
pub struct SkinGeometryCodec;

fn read_matrix(r: &mut Reader<'_>) -> Result<(RwMatrix, [u32; 3])> {
    let mut w = [0u32; 16];
    for x in &mut w {
        *x = r.u32()?;
    }
    let v = |i: usize| {
        V3d::new(
            f32::from_bits(w[i]),
            f32::from_bits(w[i + 1]),
            f32::from_bits(w[i + 2]),
        )
    };
    Ok((
        RwMatrix {
            right: v(0),
            up: v(4),
            at: v(8),
            pos: v(12),
            flags: w[3],
        },
        [w[7], w[11], w[15]],
    ))
}

fn write_matrix(w: &mut Writer, m: &RwMatrix, pads: [u32; 3]) {
    w.v3d(m.right);
    w.u32(m.flags);
    w.v3d(m.up);
    w.u32(pads[0]);
    w.v3d(m.at);
    w.u32(pads[1]);
    w.v3d(m.pos);
    w.u32(pads[2]);
}

fn byte_pairs(b: &[u8]) -> Vec<(u8, u8)> {
    b.chunks_exact(2).map(|p| (p[0], p[1])).collect()
}

impl StreamCodec<Geometry> for SkinGeometryCodec {
    fn read(
        &self,
        r: &mut Reader<'_>,
        owner: &Geometry,
        _ctx: &mut ReadCtx<'_>,
    ) -> Result<Box<dyn PluginData>> {
        if owner.format & geometry_flags::NATIVE != 0 {
            return Err(r.invalid("skin of a native geometry: platform data is not supported"));
        }
        let nv = usize::try_from(owner.num_vertices)
            .map_err(|_| r.invalid(format!("geometry vertex count {}", owner.num_vertices)))?;
        let [nb, nu, mw, b3] = r.array::<4>()?;
        let num_bones = nb as usize;
        let body = r.remaining() as u64;
        let old_size =
            (nv as u64) * VERTEX_SIZE as u64 + num_bones as u64 * (MATRIX_SIZE as u64 + 4);
        let old = nu == 0 && body == old_size;
        let used_bones = r.bytes(nu as usize)?.to_vec();
        let n = r.check_count("skin vertices", nv as i64, VERTEX_SIZE)?;
        let indices = r.u32_array(n)?;
        let wb = r.bytes(n * 16)?;
        let weights: Vec<MatrixWeights> = wb
            .chunks_exact(16)
            .map(|c| {
                let f = |i: usize| f32::from_le_bytes([c[i], c[i + 1], c[i + 2], c[i + 3]]);
                MatrixWeights::new([f(0), f(4), f(8), f(12)])
            })
            .collect();
        let per_matrix = if old { MATRIX_SIZE + 4 } else { MATRIX_SIZE };
        r.check_count("inverse bone matrices", num_bones as i64, per_matrix)?;
        let mut ibms = Vec::with_capacity(num_bones);
        let mut pads = Vec::with_capacity(num_bones);
        let mut markers = Vec::new();
        for _ in 0..num_bones {
            if old {
                markers.push(r.u32()?);
            }
            let (m, p) = read_matrix(r)?;
            ibms.push(m);
            pads.push(p);
        }
        let (max_weights, used_bones, split, old_format) = if old {
            let (max, used) = derive_usage(&weights, &indices);
            let of = OldFormat {
                header: [nu, mw, b3],
                markers,
            };
            (max, used, SplitData::default(), Some(of))
        } else {
            let bone_limit = r.i32()?;
            let num_meshes = r.i32()?;
            let rle_size = r.i32()?;
            if num_meshes < 0 || rle_size < 0 {
                return Err(r.invalid(format!(
                    "skin split data: {num_meshes} meshes, {rle_size} bone runs"
                )));
            }
            let mut split = SplitData {
                bone_limit,
                ..SplitData::default()
            };
            if num_meshes > 0 {
                split.remap_indices = r.bytes(num_bones)?.to_vec();
                let nm = r.check_count("skin split meshes", num_meshes.into(), 2)?;
                split.rle_count = byte_pairs(r.bytes(nm * 2)?);
                let nr = r.check_count("skin bone runs", rle_size.into(), 2)?;
                split.rle = byte_pairs(r.bytes(nr * 2)?);
            } else if rle_size != 0 {
                return Err(r.invalid(format!(
                    "skin split data: {rle_size} bone runs without meshes"
                )));
            }
            (mw, used_bones, split, None)
        };
        Ok(Box::new(Skin {
            num_bones,
            weights,
            indices,
            ibms,
            max_weights,
            used_bones,
            split,
            layout: StreamLayout {
                header_byte3: b3,
                ibm_pads: pads,
                old_format,
            },
        }))
    }

    fn write(&self, data: &dyn PluginData, owner: &Geometry, w: &mut Writer) -> Result<bool> {
        let s = downcast::<Skin>(data)?;
        let nv = owner.num_vertices.max(0) as usize;
        if s.num_vertices() != nv {
            return Err(Error::usage(format!(
                "skin of {} vertices on a geometry of {nv}",
                s.num_vertices()
            )));
        }
        if s.num_bones > 255 || s.used_bones.len() > 255 {
            return Err(Error::usage(format!(
                "a skin of {} bones cannot be streamed (the count is a byte: at most 255)",
                s.num_bones
            )));
        }
        let pad = |i: usize| s.layout.ibm_pads.get(i).copied().unwrap_or([0; 3]);
        match &s.layout.old_format {
            Some(of) => {
                w.u8(s.num_bones as u8);
                w.bytes(&of.header);
                w.u32_array(&s.indices);
                for wt in &s.weights {
                    for x in wt.to_array() {
                        w.f32(x);
                    }
                }
                for (i, m) in s.ibms.iter().enumerate() {
                    w.u32(of.markers.get(i).copied().unwrap_or(0xDEAD_DEAD));
                    write_matrix(w, m, pad(i));
                }
            }
            None => {
                w.bytes(&[
                    s.num_bones as u8,
                    s.used_bones.len() as u8,
                    s.max_weights,
                    s.layout.header_byte3,
                ]);
                w.bytes(&s.used_bones);
                w.u32_array(&s.indices);
                for wt in &s.weights {
                    for x in wt.to_array() {
                        w.f32(x);
                    }
                }
                for (i, m) in s.ibms.iter().enumerate() {
                    write_matrix(w, m, pad(i));
                }
                let sp = &s.split;
                w.i32(sp.bone_limit);
                w.i32(sp.num_meshes() as i32);
                w.i32(sp.rle.len() as i32);
                if sp.num_meshes() > 0 {
                    w.bytes(&sp.remap_indices);
                    for &(a, b) in sp.rle_count.iter().chain(&sp.rle) {
                        w.u8(a);
                        w.u8(b);
                    }
                }
            }
        }
        Ok(true)
    }
}

/// The atomic stream callbacks of RpSkin. RenderWare writes nothing for an atomic: its skin
/// pipeline goes in the right-to-render chunk and the hierarchy link is not streamed. A 0x116
/// chunk in an atomic (the skin layout of very old files) is kept raw and written back.
pub struct SkinAtomicCodec;

impl StreamCodec<Atomic> for SkinAtomicCodec {
    fn read(
        &self,
        r: &mut Reader<'_>,
        _owner: &Atomic,
        _ctx: &mut ReadCtx<'_>,
    ) -> Result<Box<dyn PluginData>> {
        Ok(Box::new(SkinAtomic::with_legacy(r.rest().to_vec())))
    }

    fn write(&self, data: &dyn PluginData, _owner: &Atomic, w: &mut Writer) -> Result<bool> {
        let d = downcast::<SkinAtomic>(data)?;
        match d.legacy() {
            Some(b) => {
                w.bytes(b);
                Ok(true)
            }
            None => Ok(false),
        }
    }
}

/// Whether plugin `id` is attached to the engine for any object kind.
fn plugin_attached(e: &rw_core::engine::Registries, id: u32) -> bool {
    e.atomic.is_registered(id) || e.material.is_registered(id) || e.geometry.is_registered(id)
}

/// `RpSkinPluginAttach`: registers the skin geometry plugin (0x116, with its stream codec)
/// and the skin atomic plugin (its codec and the right-to-render callback that sets an
/// atomic's skin pipeline type from the chunk's extra data, demoting MATFX and TOON to GENERIC
/// when RpMatFX (0x120) or Toon (0x12E) is not attached). Attach those plugins, and RpHAnim,
/// first; call before `RwEngineStart` (an error afterwards, or when already attached).
pub fn attach(engine: &mut Engine) -> Result<()> {
    let e = engine.plugins_mut()?;
    if e.geometry.is_registered(SKIN_PLUGIN_ID) || e.atomic.is_registered(SKIN_PLUGIN_ID) {
        return Err(Error::usage("RpSkinPluginAttach: already attached"));
    }
    let support = Support {
        matfx: plugin_attached(e, MATFX_PLUGIN_ID),
        toon: plugin_attached(e, TOON_PLUGIN_ID),
    };
    e.geometry.register(SKIN_PLUGIN_ID)?;
    e.geometry
        .register_stream(SKIN_PLUGIN_ID, Arc::new(SkinGeometryCodec))?;
    e.atomic.register(SKIN_PLUGIN_ID)?;
    e.atomic
        .register_stream(SKIN_PLUGIN_ID, Arc::new(SkinAtomicCodec))?;
    e.atomic.set_rights(
        SKIN_PLUGIN_ID,
        Arc::new(move |a: &mut Atomic, extra: u32| on_rights(a, extra, support)),
    )?;
    Ok(())
}

pub(crate) fn engine_support(engine: &Engine) -> Support {
    Support {
        matfx: plugin_attached(engine, MATFX_PLUGIN_ID),
        toon: plugin_attached(engine, TOON_PLUGIN_ID),
    }
}
