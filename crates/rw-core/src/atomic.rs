//! RpAtomic (User Guide Volume I, §13.2–13.6): the atomic chunk (0x14, L-14) — frame and
//! geometry references, flags, plugin data and the right-to-render pipeline
//! (`RpAtomicStreamRead/Write`, `RpAtomicGetFlags`, `RpAtomicGetPipeline`).

use crate::engine::Engine;
use crate::error::{Error, Result};
use crate::geometry::Geometry;
use crate::plugin::registry::RightToRender;
use crate::plugin::Extension;
use crate::stream::ids::{ATOMIC, EXTENSION, GEOMETRY, RIGHT_TO_RENDER, STRUCT};
use crate::stream::{ChunkRef, ContainerReader, LibraryId, Meta, ReadCtx, Writer};
use crate::types::Sphere;

/// `rpATOMICCOLLISIONTEST`.
pub const COLLISION_TEST: u32 = 0x01;
/// `rpATOMICRENDER`.
pub const RENDER: u32 = 0x04;

/// `RpAtomic` as streamed.
#[derive(Debug, Clone)]
pub struct Atomic {
    /// Stamps, unexpected children, struct tail.
    pub meta: Meta,
    /// `RpAtomicGetFrame`, `RpAtomicSetFrame`: index in the clump's frame list.
    pub frame: i32,
    /// `RpAtomicGetGeometry`: index in the clump's geometry list (pre-3.4 streams: the raw
    /// second word; the geometry is inline).
    pub geometry: i32,
    /// `RpAtomicGetFlags`, `RpAtomicSetFlags`.
    pub flags: u32,
    /// The unused fourth word, raw (absent in 12-byte pre-3.4 structs).
    pub unused: Option<i32>,
    /// The geometry carried inside the atomic by pre-3.4 streams (R-VG-2, R-AC-5).
    pub inline_geometry: Option<Geometry>,
    /// Plugin data (right-to-render, MatFX, …).
    pub extension: Extension,
    /// `RpAtomicSetGeometry` with `rpATOMICSAMEBOUNDINGSPHERE`: a sphere kept instead of
    /// the geometry's (not streamed).
    pub bounding_sphere: Option<Sphere>,
    /// `RpInterpolator`: the morph-target interpolation of the atomic (not streamed).
    pub interpolator: Interpolator,
    /// Cached world bounding sphere; `None` when dirty.
    pub(crate) world_sphere: Option<Sphere>,
}

/// `RpInterpolatorFlag` values of [`Interpolator::flags`].
pub mod interpolator_flags {
    /// `rpINTERPOLATORDIRTYINSTANCE`: the instanced (morphed) vertices are stale.
    pub const DIRTY_INSTANCE: u32 = 0x01;
    /// `rpINTERPOLATORDIRTYSPHERE`: the atomic's bounding sphere is stale.
    pub const DIRTY_SPHERE: u32 = 0x02;
    /// `rpINTERPOLATORNOFRAMEDIRTY`: setters do not mark the atomic's frame dirty.
    pub const NO_FRAME_DIRTY: u32 = 0x04;
}

/// `RpInterpolator`: which morph targets an atomic blends and where between them it is
/// (`RpInterpolatorSetStartMorphTarget`, `…SetEndMorphTarget`, `…SetValue`, `…SetScale`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interpolator {
    /// `RpInterpolatorFlag` bits ([`interpolator_flags`]); every setter ORs DIRTYINSTANCE
    /// and DIRTYSPHERE. New atomics start with both.
    pub flags: u32,
    /// Start target index.
    pub start_morph_target: u16,
    /// End target index.
    pub end_morph_target: u16,
    /// `RpInterpolatorGetValue`: the current time between the targets.
    pub time: f32,
    /// `RpInterpolatorGetScale`: the time it takes to go from start to end.
    pub scale: f32,
    /// Position between the targets, `time / scale` (not clamped; 0 when the scale is 0).
    pub position: f32,
}

impl Default for Interpolator {
    fn default() -> Self {
        Interpolator {
            flags: interpolator_flags::DIRTY_INSTANCE | interpolator_flags::DIRTY_SPHERE,
            start_morph_target: 0,
            end_morph_target: 0,
            time: 0.0,
            scale: 1.0,
            position: 0.0,
        }
    }
}

impl Interpolator {
    const DIRTY: u32 = interpolator_flags::DIRTY_INSTANCE | interpolator_flags::DIRTY_SPHERE;

    /// `RpInterpolatorSetValue`: sets the time and the position `time / scale`.
    pub fn set_value(&mut self, time: f32) {
        self.time = time;
        self.position = if self.scale != 0.0 {
            time / self.scale
        } else {
            0.0
        };
        self.flags |= Self::DIRTY;
    }

    /// `RpInterpolatorSetScale`.
    pub fn set_scale(&mut self, scale: f32) {
        self.scale = scale;
        self.set_value(self.time);
    }

    /// `RpInterpolatorSetStartMorphTarget`.
    pub fn set_start_morph_target(&mut self, target: u16) {
        self.start_morph_target = target;
        self.flags |= Self::DIRTY;
    }

    /// `RpInterpolatorSetEndMorphTarget`.
    pub fn set_end_morph_target(&mut self, target: u16) {
        self.end_morph_target = target;
        self.flags |= Self::DIRTY;
    }
}

crate::impl_has_extension!(Atomic);

impl Atomic {
    /// `RpAtomicCreate` + `RpAtomicSetFrame` + `RpAtomicSetGeometry`: flags COLLISIONTEST |
    /// RENDER.
    pub fn new(frame: i32, geometry: i32, library_id: LibraryId) -> Atomic {
        Atomic {
            meta: Meta::new(library_id),
            frame,
            geometry,
            flags: COLLISION_TEST | RENDER,
            unused: Some(0),
            inline_geometry: None,
            extension: Extension::new(library_id),
            bounding_sphere: None,
            interpolator: Interpolator::default(),
            world_sphere: None,
        }
    }

    /// `RpAtomicGetPipeline`: the (plugin ID, data) of the right-to-render chunk, if any.
    pub fn pipeline(&self) -> Option<RightToRender> {
        self.extension.get::<RightToRender>().copied()
    }

    /// `RpAtomicSetPipeline`: sets or (with plugin ID 0) clears the right-to-render chunk.
    pub fn set_pipeline(&mut self, plugin_id: u32, extra_data: u32) {
        if plugin_id == 0 {
            self.extension.remove(RIGHT_TO_RENDER);
        } else {
            self.extension.set(
                RIGHT_TO_RENDER,
                Box::new(RightToRender {
                    plugin_id,
                    extra_data,
                }),
            );
        }
    }

    /// `RpAtomicStreamRead` (the frame and geometry indices are checked by the clump).
    pub fn read(c: &ChunkRef<'_>, ctx: &mut ReadCtx<'_>) -> Result<Atomic> {
        let mut cr = ContainerReader::new(c);
        let s = cr.find_struct()?;
        let mut a = ctx.scope("struct", |ctx| {
            let mut r = s.reader();
            let frame = r.i32()?;
            let geometry = r.i32()?;
            let flags = r.u32()?;
            // Two legal sizes (P-17): 12 bytes before 3.4 (geometry inline), 16 after.
            let unused = if r.remaining() >= 4 {
                Some(r.i32()?)
            } else {
                None
            };
            let struct_tail = ctx.struct_tail(&mut r);
            Ok(Atomic {
                meta: Meta::read(c, &s, struct_tail),
                frame,
                geometry,
                flags,
                unused,
                inline_geometry: None,
                extension: Extension::default(),
                bounding_sphere: None,
                interpolator: Interpolator::default(),
                world_sphere: None,
            })
        })?;
        if a.unused.is_none() {
            let g = cr.find(GEOMETRY, "geometry")?;
            a.inline_geometry = Some(ctx.scope("geometry", |ctx| Geometry::read(&g, ctx))?);
        }
        let ext = cr.find(EXTENSION, "extension")?;
        let engine = ctx.engine;
        ctx.scope("extension", |ctx| {
            engine.atomic.read_extension(&ext, &mut a, ctx)
        })?;
        a.meta.layout = cr.finish(ctx)?;
        Ok(a)
    }

    /// `RpAtomicStreamWrite`.
    pub fn write(&self, engine: &Engine, w: &mut Writer) -> Result<()> {
        // R-VG-3: a 12-byte Struct (no `unused` word) is followed by the inline geometry, a
        // 16-byte one is not; the reader decides by the Struct size.
        if self.inline_geometry.is_some() != self.unused.is_none() {
            return Err(Error::usage(
                "an atomic carries an inline geometry exactly when its struct has no unused \
                 word (12-byte pre-3.4 struct)",
            ));
        }
        let mut c = w.container(ATOMIC, self.meta.library_id, &self.meta.layout);
        c.child(w);
        let m = w.begin(STRUCT, self.meta.struct_id);
        w.i32(self.frame);
        w.i32(self.geometry);
        w.u32(self.flags);
        if let Some(u) = self.unused {
            w.i32(u);
        }
        w.bytes(&self.meta.struct_tail);
        w.end(m);
        if let Some(g) = &self.inline_geometry {
            c.child(w);
            g.write(engine, w)?;
        }
        c.child(w);
        engine.atomic.write_extension(self, w)?;
        c.finish(w);
        Ok(())
    }
}
