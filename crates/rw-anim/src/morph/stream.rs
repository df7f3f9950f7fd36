//! The RpMorph stream (geometry plugin chunk 0x105, §4.5; no Struct wrapper) and
//! `RpMorphPluginAttach`.
//!
//! ```text
//! i32 numInterpolators N                (no chunk at all when N = 0)
//! N × { i32 flags; i32 startMorphTarget; i32 endMorphTarget; f32 time; i32 next }
//! ```
//!
//! RenderWare truncates the targets to `RwInt16`, recomputes `recipTime` and trusts `next`;
//! here a chunk with a count ≤ 0, a target outside `0..=i16::MAX`, a `next` outside
//! `0..N` or a duration not finite and above 0 is refused (the chunk then stays raw, byte
//! for byte, with a diagnostic). Target indices past the geometry's morph targets are kept:
//! playback then shows target 0 (R-MO-10).

use std::sync::Arc;

use rw_core::atomic::Atomic;
use rw_core::error::{Error, Result};
use rw_core::geometry::Geometry;
use rw_core::plugin::registry::downcast;
use rw_core::plugin::{PluginData, StreamCodec};
use rw_core::stream::{ReadCtx, Reader, Writer};
use rw_core::Engine;

use super::{MorphAtomic, MorphGeometry, MorphInterpolator, MORPH_PLUGIN_ID};

/// Bytes per streamed interpolator.
const INTERPOLATOR_SIZE: usize = 20;

/// The geometry stream callbacks of RpMorph (`MorphGeometryRead`, `…Write`, `…GetSize`).
pub struct MorphGeometryCodec;

fn target(r: &Reader<'_>, i: usize, what: &str, v: i32) -> Result<u16> {
    u16::try_from(v)
        .ok()
        .filter(|&t| t <= i16::MAX as u16)
        .ok_or_else(|| r.invalid(format!("morph interpolator {i}: {what} target {v}")))
}

impl StreamCodec<Geometry> for MorphGeometryCodec {
    fn read(
        &self,
        r: &mut Reader<'_>,
        _owner: &Geometry,
        _ctx: &mut ReadCtx<'_>,
    ) -> Result<Box<dyn PluginData>> {
        let count = r.i32()?;
        if count <= 0 {
            // RenderWare writes no chunk for 0 interpolators; such a chunk stays raw so that
            // it is written back as it was.
            return Err(r.invalid(format!("{count} morph interpolators")));
        }
        let n = r.check_count("morph interpolators", count.into(), INTERPOLATOR_SIZE)?;
        let mut interpolators = Vec::with_capacity(n);
        for i in 0..n {
            let flags = r.i32()?;
            let start = r.i32()?;
            let start_morph_target = target(r, i, "start", start)?;
            let end = r.i32()?;
            let end_morph_target = target(r, i, "end", end)?;
            let time = r.f32()?;
            if !(time.is_finite() && time > 0.0) {
                return Err(r.invalid(format!("morph interpolator {i}: duration {time}")));
            }
            let next = r.i32()?;
            let next = usize::try_from(next)
                .ok()
                .filter(|&x| x < n)
                .ok_or_else(|| {
                    r.invalid(format!("morph interpolator {i}: next {next} (0..{n})"))
                })?;
            interpolators.push(MorphInterpolator {
                flags,
                start_morph_target,
                end_morph_target,
                time,
                next,
            });
        }
        Ok(Box::new(MorphGeometry {
            interpolators,
            callback: None,
        }))
    }

    fn write(&self, data: &dyn PluginData, _owner: &Geometry, w: &mut Writer) -> Result<bool> {
        let m = downcast::<MorphGeometry>(data)?;
        if m.interpolators.is_empty() {
            return Ok(false);
        }
        let n = i32::try_from(m.interpolators.len())
            .map_err(|_| Error::usage("too many morph interpolators to stream"))?;
        w.i32(n);
        for ip in &m.interpolators {
            w.i32(ip.flags);
            w.i32(ip.start_morph_target.into());
            w.i32(ip.end_morph_target.into());
            w.f32(ip.time);
            w.i32(ip.next as i32);
        }
        Ok(true)
    }
}

/// The atomic stream callbacks of RpMorph: RenderWare streams nothing for an atomic
/// (R-MO-15). The bytes of a 0x105 chunk found in an atomic anyway are kept and written
/// back; the playback state never is.
pub struct MorphAtomicCodec;

impl StreamCodec<Atomic> for MorphAtomicCodec {
    fn read(
        &self,
        r: &mut Reader<'_>,
        _owner: &Atomic,
        _ctx: &mut ReadCtx<'_>,
    ) -> Result<Box<dyn PluginData>> {
        Ok(Box::new(MorphAtomic {
            stray: r.rest().to_vec(),
            ..MorphAtomic::default()
        }))
    }

    fn write(&self, data: &dyn PluginData, _owner: &Atomic, w: &mut Writer) -> Result<bool> {
        let d = downcast::<MorphAtomic>(data)?;
        if d.stray.is_empty() {
            return Ok(false);
        }
        w.bytes(&d.stray);
        Ok(true)
    }
}

/// `RpMorphPluginAttach`: registers the RpMorph geometry plugin (0x105, with its stream
/// codec) and the atomic plugin (its playback state, never streamed). Call before
/// `RwEngineStart` (an error afterwards, or when already attached).
pub fn attach(engine: &mut Engine) -> Result<()> {
    let e = engine.plugins_mut()?;
    if e.geometry.is_registered(MORPH_PLUGIN_ID) || e.atomic.is_registered(MORPH_PLUGIN_ID) {
        return Err(Error::usage("RpMorphPluginAttach: already attached"));
    }
    e.geometry.register(MORPH_PLUGIN_ID)?;
    e.geometry
        .register_stream(MORPH_PLUGIN_ID, Arc::new(MorphGeometryCodec))?;
    e.atomic.register(MORPH_PLUGIN_ID)?;
    e.atomic
        .register_stream(MORPH_PLUGIN_ID, Arc::new(MorphAtomicCodec))?;
    Ok(())
}
