//! The RpDMorph geometry stream (plugin chunk 0x122, §4.6; no STRUCT wrapper), the atomic side
//! of the plugin, and `RpDMorphPluginAttach`.
//!
//! ```text
//! u32 numDMorphTargets n
//! n × { i32 nameLength L; u8 name[L]; u32 flags, lockFlags, numCodeElements C,
//!       numDataElements D; u8 code[C];
//!       if D > 0: [f32 pos[D][3]] [f32 nrm[D][3]] [u8 rgba[D][4]] [f32 uv[D][2]] (per flags);
//!       f32 boundingSphere[4] }
//! ```

use std::sync::Arc;

use rw_core::atomic::Atomic;
use rw_core::error::{Error, Result};
use rw_core::geometry::{flags as g, Geometry};
use rw_core::plugin::registry::downcast;
use rw_core::plugin::{PluginData, StreamCodec};
use rw_core::stream::{ReadCtx, Reader, Writer};
use rw_core::Engine;

use super::atomic::DMorphAtomic;
use super::geometry::DMorphGeometry;
use super::rle;
use super::target::DMorphTarget;
use super::DMORPH_PLUGIN_ID;

/// The smallest streamed target: name length, four words, sphere.
const MIN_TARGET_SIZE: usize = 4 + 16 + 16;

/// The geometry stream callbacks of RpDMorph (`DMorphGeometryStreamRead`, `…Write`,
/// `…GetSize`).
///
/// Errors — the chunk then stays raw, byte for byte — are counts past the chunk, a negative
/// name length, and an RLE code that breaks R-DM-6 against the geometry's vertex count (an
/// empty code with no data, a removed target, is valid). A chunk with no targets is accepted
/// (§8 item 42). Target flags are not checked against the geometry's (§8 item 35).
pub struct DMorphGeometryCodec;

fn read_target(r: &mut Reader<'_>, num_vertices: usize) -> Result<DMorphTarget> {
    let name_len = r.i32()?;
    let name_len = r.check_count("dmorph target name bytes", name_len.into(), 1)?;
    let name = r.bytes(name_len)?.to_vec();
    let flags = r.u32()?;
    let lock_flags = r.u32()?;
    let num_code = r.u32()?;
    let num_data = r.u32()?;
    let nc = r.check_count("dmorph RLE codes", num_code.into(), 1)?;
    let code = r.bytes(nc)?.to_vec();
    rle::validate(&code, num_vertices, num_data as usize).map_err(|e| r.invalid(e.to_string()))?;
    let mut t = DMorphTarget {
        name,
        flags,
        lock_flags,
        code,
        num_data,
        ..DMorphTarget::default()
    };
    if num_data > 0 {
        let per_vertex = 12 * usize::from(flags & g::POSITIONS != 0)
            + 12 * usize::from(flags & g::NORMALS != 0)
            + 4 * usize::from(flags & g::PRELIT != 0)
            + 8 * usize::from(flags & g::TEXTURED != 0);
        let d = r.check_count("dmorph delta vertices", num_data.into(), per_vertex)?;
        if flags & g::POSITIONS != 0 {
            t.vertices = r.v3d_array(d)?;
        }
        if flags & g::NORMALS != 0 {
            t.normals = r.v3d_array(d)?;
        }
        if flags & g::PRELIT != 0 {
            t.prelit = r.rgba_array(d)?;
        }
        if flags & g::TEXTURED != 0 {
            t.tex_coords = r.tex_coords_array(d)?;
        }
    }
    t.bounding_sphere = r.sphere()?;
    t.spans = rle::spans(&t.code);
    Ok(t)
}

impl StreamCodec<Geometry> for DMorphGeometryCodec {
    fn read(
        &self,
        r: &mut Reader<'_>,
        owner: &Geometry,
        _ctx: &mut ReadCtx<'_>,
    ) -> Result<Box<dyn PluginData>> {
        let nv = usize::try_from(owner.num_vertices)
            .map_err(|_| r.invalid(format!("geometry vertex count {}", owner.num_vertices)))?;
        let n = r.u32()?;
        let n = r.check_count("dmorph targets", n.into(), MIN_TARGET_SIZE)?;
        let mut d = DMorphGeometry::with_targets(0);
        d.targets.reserve(n);
        for _ in 0..n {
            d.targets.push(read_target(r, nv)?);
        }
        d.curr_values = vec![0.0; n];
        Ok(Box::new(d))
    }

    fn write(&self, data: &dyn PluginData, owner: &Geometry, w: &mut Writer) -> Result<bool> {
        let d = downcast::<DMorphGeometry>(data)?;
        let nv = owner.num_vertices.max(0) as usize;
        w.u32(d.targets.len() as u32);
        for (i, t) in d.targets.iter().enumerate() {
            rle::validate(&t.code, nv, t.num_data as usize)
                .map_err(|e| Error::usage(format!("DMorph target {i}: {e}")))?;
            w.i32(t.name.len() as i32);
            w.bytes(&t.name);
            w.u32(t.flags);
            w.u32(t.lock_flags);
            w.u32(t.code.len() as u32);
            w.u32(t.num_data);
            w.bytes(&t.code);
            if t.num_data > 0 {
                let nd = t.num_data as usize;
                for (flag, len) in [
                    (g::POSITIONS, t.vertices.len()),
                    (g::NORMALS, t.normals.len()),
                    (g::PRELIT, t.prelit.len()),
                    (g::TEXTURED, t.tex_coords.len()),
                ] {
                    let want = if t.flags & flag != 0 { nd } else { 0 };
                    if len != want {
                        return Err(Error::usage(format!(
                            "DMorph target {i}: {len} deltas for component 0x{flag:X}, \
                             {want} expected"
                        )));
                    }
                }
                w.v3d_array(&t.vertices);
                w.v3d_array(&t.normals);
                for &c in &t.prelit {
                    w.rgba(c);
                }
                w.tex_coords_array(&t.tex_coords);
            }
            w.sphere(&t.bounding_sphere);
        }
        Ok(true)
    }
}

/// The atomic stream callbacks of RpDMorph. RenderWare streams no atomic data; a 0x122 chunk
/// found in an atomic anyway is kept and written back as it was.
pub struct DMorphAtomicCodec;

impl StreamCodec<Atomic> for DMorphAtomicCodec {
    fn read(
        &self,
        r: &mut Reader<'_>,
        _owner: &Atomic,
        _ctx: &mut ReadCtx<'_>,
    ) -> Result<Box<dyn PluginData>> {
        Ok(Box::new(DMorphAtomic::with_legacy(r.rest().to_vec())))
    }

    fn write(&self, data: &dyn PluginData, _owner: &Atomic, w: &mut Writer) -> Result<bool> {
        let d = downcast::<DMorphAtomic>(data)?;
        match &d.legacy {
            Some(b) => {
                w.bytes(b);
                Ok(true)
            }
            None => Ok(false),
        }
    }
}

/// The atomic stream "always" callback: a stream-loaded atomic is initialised for DMorph
/// (`RpDMorphAtomicInitialize` is automatic on load, R-DM-11). The atomic callback cannot see
/// the geometry, so every loaded atomic is marked; for one whose geometry has no DMorph
/// targets the mark has no effect (and writes nothing).
fn on_atomic_loaded(a: &mut Atomic) {
    match a.extension.get_mut::<DMorphAtomic>() {
        Some(d) => d.initialized = true,
        None => {
            let d = DMorphAtomic {
                initialized: true,
                ..DMorphAtomic::default()
            };
            a.extension.set(DMORPH_PLUGIN_ID, Box::new(d));
        }
    }
}

/// `RpDMorphPluginAttach`: registers the DMorph geometry plugin (0x122, with its stream
/// codec) and the atomic plugin (a codec that writes nothing, and the "always" callback that
/// initialises loaded atomics). Call before `RwEngineStart` (an error afterwards, or when
/// already attached). RpMorph (0x105) is incompatible: a geometry carrying both is the user's
/// problem (§8 item 43).
pub fn attach(engine: &mut Engine) -> Result<()> {
    let e = engine.plugins_mut()?;
    if e.geometry.is_registered(DMORPH_PLUGIN_ID) || e.atomic.is_registered(DMORPH_PLUGIN_ID) {
        return Err(Error::usage("RpDMorphPluginAttach: already attached"));
    }
    e.geometry.register(DMORPH_PLUGIN_ID)?;
    e.geometry
        .register_stream(DMORPH_PLUGIN_ID, Arc::new(DMorphGeometryCodec))?;
    e.atomic.register(DMORPH_PLUGIN_ID)?;
    e.atomic
        .register_stream(DMORPH_PLUGIN_ID, Arc::new(DMorphAtomicCodec))?;
    e.atomic
        .set_always(DMORPH_PLUGIN_ID, Arc::new(on_atomic_loaded))?;
    Ok(())
}
