//! The RpMatFX streams (spec ch22-23 §4.1) and `RpMatFXPluginAttach`.
//!
//! ```text
//! material (written only when the effect is not NULL):
//!   u32 effects
//!   2 × { u32 passKind; payload }
//!     BUMP: f32 coef; i32 hasBumped; [Texture]; i32 hasBump; [Texture]
//!     ENV : f32 coef; i32 useFrameBufferAlpha; i32 hasTexture; [Texture]
//!     DUAL: i32 srcBlend; i32 dstBlend; i32 hasTexture; [Texture]
//!     NULL, UVTRANSFORM: nothing (matrices are not streamed)
//! atomic, world sector (written only when enabled): i32 enabled
//! ```
//!
//! Nested textures are read and written with a core-only engine, so their own plugin chunks
//! stay raw and write back byte for byte.

use std::sync::Arc;

use rw_core::atomic::Atomic;
use rw_core::error::{Error, Result};
use rw_core::material::Material;
use rw_core::plugin::registry::downcast;
use rw_core::plugin::{PluginData, StreamCodec};
use rw_core::stream::ids::TEXTURE;
use rw_core::stream::{ReadCtx, Reader, Writer};
use rw_core::texture::Texture;
use rw_core::world::WorldSector;
use rw_core::Engine;

use super::{
    BumpMap, Dual, Effects, EnvMap, MatFxMaterial, MatFxObject, Pass, PassKind, UvTransform,
    MATFX_PLUGIN_ID,
};

/// The material stream callbacks of RpMatFX (`MatFXMaterialDataStreamRead`, `…Write`,
/// `…GetSize`).
///
/// Reading fails — the chunk then stays raw, byte for byte — on an effect past
/// `rpMATFXEFFECTDUALUVTRANSFORM` or NULL (never written), a pass kind no pass has, a flag
/// word other than 0 or 1, a texture chunk that is missing or broken, or a truncated body.
pub struct MatFxMaterialCodec {
    core: Engine,
}

impl Default for MatFxMaterialCodec {
    fn default() -> Self {
        MatFxMaterialCodec {
            core: Engine::init(),
        }
    }
}

fn flag(r: &mut Reader<'_>, what: &str) -> Result<bool> {
    let at = r.offset();
    match r.i32()? {
        0 => Ok(false),
        1 => Ok(true),
        v => Err(Error::invalid(
            at,
            format!("MatFX {what} flag {v} is neither 0 nor 1"),
        )),
    }
}

impl MatFxMaterialCodec {
    fn texture(
        &self,
        r: &mut Reader<'_>,
        what: &str,
        ctx: &mut ReadCtx<'_>,
    ) -> Result<Option<Texture>> {
        if !flag(r, what)? {
            return Ok(None);
        }
        let c = crate::expect_chunk(r, TEXTURE, &format!("MatFX {what}"))?;
        let mut core_ctx = ReadCtx::new(&self.core);
        let t = Texture::read(&c, &mut core_ctx)?;
        ctx.diagnostics.extend(core_ctx.diagnostics);
        Ok(Some(t))
    }

    fn write_texture(&self, t: &Option<Texture>, w: &mut Writer) -> Result<()> {
        match t {
            None => w.i32(0),
            Some(t) => {
                w.i32(1);
                t.write(&self.core, w)?;
            }
        }
        Ok(())
    }

    /// `MatFXMaterialDataStreamRead` on a chunk body.
    pub fn read_body(&self, r: &mut Reader<'_>, ctx: &mut ReadCtx<'_>) -> Result<MatFxMaterial> {
        let at = r.offset();
        let raw = r.u32()?;
        let effects = match Effects::from_raw(raw) {
            Some(Effects::Null) | None => {
                return Err(Error::invalid(
                    at,
                    format!("MatFX effect {raw} is not one of 1..6"),
                ))
            }
            Some(e) => e,
        };
        let mut passes = [Pass::Null, Pass::Null];
        for p in &mut passes {
            let at = r.offset();
            let k = r.u32()?;
            let kind = PassKind::from_raw(k)
                .ok_or_else(|| Error::invalid(at, format!("MatFX pass kind {k} is unknown")))?;
            *p = match kind {
                PassKind::Null => Pass::Null,
                PassKind::UvTransform => Pass::UvTransform(UvTransform::default()),
                PassKind::BumpMap => {
                    let coefficient = r.f32()?;
                    let bumped_texture = self.texture(r, "bumped texture", ctx)?;
                    let bump_texture = self.texture(r, "bump texture", ctx)?;
                    Pass::BumpMap(BumpMap {
                        frame: None,
                        bumped_texture,
                        bump_texture,
                        coefficient,
                        inv_bump_width: 0.0,
                    })
                }
                PassKind::EnvMap => {
                    let coefficient = r.f32()?;
                    let use_frame_buffer_alpha = flag(r, "frame buffer alpha")?;
                    let texture = self.texture(r, "env map texture", ctx)?;
                    Pass::EnvMap(EnvMap {
                        frame: None,
                        texture,
                        coefficient,
                        use_frame_buffer_alpha,
                    })
                }
                PassKind::Dual => {
                    let src_blend = r.i32()?;
                    let dst_blend = r.i32()?;
                    let texture = self.texture(r, "dual texture", ctx)?;
                    Pass::Dual(Dual {
                        texture,
                        src_blend,
                        dst_blend,
                    })
                }
            };
        }
        Ok(MatFxMaterial { effects, passes })
    }

    /// `MatFXMaterialDataStreamWrite`: `false` (no chunk) for the NULL effect.
    pub fn write_body(&self, d: &MatFxMaterial, w: &mut Writer) -> Result<bool> {
        if d.effects == Effects::Null {
            return Ok(false);
        }
        w.u32(d.effects.raw());
        for p in &d.passes {
            w.u32(p.kind().raw());
            match p {
                Pass::Null | Pass::UvTransform(_) => {}
                Pass::BumpMap(b) => {
                    w.f32(b.coefficient);
                    self.write_texture(&b.bumped_texture, w)?;
                    self.write_texture(&b.bump_texture, w)?;
                }
                Pass::EnvMap(e) => {
                    w.f32(e.coefficient);
                    w.i32(i32::from(e.use_frame_buffer_alpha));
                    self.write_texture(&e.texture, w)?;
                }
                Pass::Dual(d) => {
                    w.i32(d.src_blend);
                    w.i32(d.dst_blend);
                    self.write_texture(&d.texture, w)?;
                }
            }
        }
        Ok(true)
    }
}

impl StreamCodec<Material> for MatFxMaterialCodec {
    fn read(
        &self,
        r: &mut Reader<'_>,
        _owner: &Material,
        ctx: &mut ReadCtx<'_>,
    ) -> Result<Box<dyn PluginData>> {
        Ok(Box::new(self.read_body(r, ctx)?))
    }

    fn write(&self, data: &dyn PluginData, _owner: &Material, w: &mut Writer) -> Result<bool> {
        self.write_body(downcast::<MatFxMaterial>(data)?, w)
    }
}

/// The atomic and world-sector stream callbacks of RpMatFX (`MatFXAtomicDataStreamRead`,
/// `MatFXWorldSectorDataStreamRead`, …): one `i32` enable flag, written only when enabled
/// (or when a 0 was read). A value other than 0 or 1 fails (the chunk stays raw).
pub struct MatFxObjectCodec;

impl MatFxObjectCodec {
    fn read_body(r: &mut Reader<'_>) -> Result<MatFxObject> {
        let at = r.offset();
        match r.i32()? {
            1 => Ok(MatFxObject {
                enabled: true,
                keep_disabled_chunk: false,
            }),
            0 => Ok(MatFxObject {
                enabled: false,
                keep_disabled_chunk: true,
            }),
            v => Err(Error::invalid(
                at,
                format!("MatFX enable flag {v} is neither 0 nor 1"),
            )),
        }
    }

    fn write_body(d: &MatFxObject, w: &mut Writer) -> bool {
        if d.enabled {
            w.i32(1);
            true
        } else if d.keep_disabled_chunk {
            w.i32(0);
            true
        } else {
            false
        }
    }
}

impl StreamCodec<Atomic> for MatFxObjectCodec {
    fn read(
        &self,
        r: &mut Reader<'_>,
        _owner: &Atomic,
        _ctx: &mut ReadCtx<'_>,
    ) -> Result<Box<dyn PluginData>> {
        Ok(Box::new(Self::read_body(r)?))
    }

    fn write(&self, data: &dyn PluginData, _owner: &Atomic, w: &mut Writer) -> Result<bool> {
        Ok(Self::write_body(downcast::<MatFxObject>(data)?, w))
    }
}

impl StreamCodec<WorldSector> for MatFxObjectCodec {
    fn read(
        &self,
        r: &mut Reader<'_>,
        _owner: &WorldSector,
        _ctx: &mut ReadCtx<'_>,
    ) -> Result<Box<dyn PluginData>> {
        Ok(Box::new(Self::read_body(r)?))
    }

    fn write(&self, data: &dyn PluginData, _owner: &WorldSector, w: &mut Writer) -> Result<bool> {
        Ok(Self::write_body(downcast::<MatFxObject>(data)?, w))
    }
}

/// `RpMatFXPluginAttach`: registers plugin 0x120 with its stream codecs on materials, atomics
/// and world sectors. Call it before `RwEngineStart` (an error afterwards, or when already
/// attached).
pub fn attach(engine: &mut Engine) -> Result<()> {
    let e = engine.plugins_mut()?;
    if e.material.is_registered(MATFX_PLUGIN_ID) {
        return Err(Error::usage("RpMatFXPluginAttach: already attached"));
    }
    e.material.register(MATFX_PLUGIN_ID)?;
    e.material
        .register_stream(MATFX_PLUGIN_ID, Arc::new(MatFxMaterialCodec::default()))?;
    e.atomic.register(MATFX_PLUGIN_ID)?;
    e.atomic
        .register_stream(MATFX_PLUGIN_ID, Arc::new(MatFxObjectCodec))?;
    e.world_sector.register(MATFX_PLUGIN_ID)?;
    e.world_sector
        .register_stream(MATFX_PLUGIN_ID, Arc::new(MatFxObjectCodec))?;
    Ok(())
}
