//! RpLight (User Guide Volume I, ch. 14): the light chunk (0x12, L-16) and its properties
//! (`RpLightStreamRead/Write`, `RpLightGetType`, `RpLightSetConeAngle`, …).

use crate::engine::Engine;
use crate::error::Result;
use crate::plugin::Extension;
use crate::stream::ids::{EXTENSION, LIGHT, STRUCT};
use crate::stream::{ChunkRef, ContainerReader, LibraryId, Meta, ReadCtx, Writer};
use crate::types::RgbaReal;

/// `RpLightType` values.
pub mod kind {
    /// `rpLIGHTDIRECTIONAL`.
    pub const DIRECTIONAL: u16 = 1;
    /// `rpLIGHTAMBIENT`.
    pub const AMBIENT: u16 = 2;
    /// `rpLIGHTPOINT`.
    pub const POINT: u16 = 0x80;
    /// `rpLIGHTSPOT`.
    pub const SPOT: u16 = 0x81;
    /// `rpLIGHTSPOTSOFT`.
    pub const SPOT_SOFT: u16 = 0x82;
}

/// `rpLIGHTLIGHTATOMICS`.
pub const LIGHT_ATOMICS: u16 = 0x01;
/// `rpLIGHTLIGHTWORLD`.
pub const LIGHT_WORLD: u16 = 0x02;

/// `RpLight`.
#[derive(Debug, Clone)]
pub struct Light {
    /// Stamps, unexpected children, struct tail.
    pub meta: Meta,
    /// `RpLightGetRadius`, `RpLightSetRadius`.
    pub radius: f32,
    /// `RpLightGetColor`, `RpLightSetColor` (alpha is not streamed and reads as 1).
    pub color: RgbaReal,
    /// The stored fifth word: `minusCosAngle`, or tan(cone angle) before 3.3 (R-VG-1).
    pub angle_word: f32,
    /// `RpLightGetFlags`, `RpLightSetFlags`.
    pub flags: u16,
    /// `RpLightGetType`.
    pub light_type: u16,
    /// Plugin data.
    pub extension: Extension,
}

crate::impl_has_extension!(Light);

impl Light {
    /// `RpLightCreate(type)`: white, radius 0, cone angle 0, lighting atomics and world.
    pub fn new(light_type: u16, library_id: LibraryId) -> Light {
        Light {
            meta: Meta::new(library_id),
            radius: 0.0,
            color: RgbaReal {
                r: 1.0,
                g: 1.0,
                b: 1.0,
                a: 1.0,
            },
            angle_word: -1.0,
            flags: LIGHT_ATOMICS | LIGHT_WORLD,
            light_type,
            extension: Extension::new(library_id),
        }
    }

    /// Whether the stored angle word is tan(angle) (streams before 3.3, R-VG-1).
    fn stores_tangent(&self) -> bool {
        self.meta.struct_id.version() < 0x30300
    }

    /// The cosine of the cone angle, negated (`minusCosAngle`).
    pub fn minus_cos_angle(&self) -> f32 {
        if self.stores_tangent() {
            let a = self.angle_word;
            -1.0 / (a * a + 1.0).sqrt()
        } else {
            self.angle_word
        }
    }

    /// `RpLightGetConeAngle`: `acos(−minusCosAngle)` in radians (R-LI-2).
    pub fn cone_angle(&self) -> f32 {
        (-self.minus_cos_angle()).clamp(-1.0, 1.0).acos()
    }

    /// `RpLightSetConeAngle`: stores `−cos(angle)` (or its tangent in a pre-3.3 stream).
    pub fn set_cone_angle(&mut self, radians: f32) {
        self.angle_word = if self.stores_tangent() {
            radians.tan()
        } else {
            -radians.cos()
        };
    }

    /// `RpLightStreamRead`.
    pub fn read(c: &ChunkRef<'_>, ctx: &mut ReadCtx<'_>) -> Result<Light> {
        let mut cr = ContainerReader::new(c);
        let s = cr.find_struct()?;
        let mut l = ctx.scope("struct", |ctx| {
            let mut r = s.reader();
            let radius = r.f32()?;
            let color = RgbaReal {
                r: r.f32()?,
                g: r.f32()?,
                b: r.f32()?,
                a: 1.0,
            };
            let angle_word = r.f32()?;
            let tf = r.u32()?;
            let struct_tail = ctx.struct_tail(&mut r);
            Ok(Light {
                meta: Meta::read(c, &s, struct_tail),
                radius,
                color,
                angle_word,
                flags: (tf & 0xFFFF) as u16,
                light_type: (tf >> 16) as u16,
                extension: Extension::default(),
            })
        })?;
        let ext = cr.find(EXTENSION, "extension")?;
        let engine = ctx.engine;
        ctx.scope("extension", |ctx| {
            engine.light.read_extension(&ext, &mut l, ctx)
        })?;
        l.meta.layout = cr.finish(ctx)?;
        Ok(l)
    }

    /// `RpLightStreamWrite`.
    pub fn write(&self, engine: &Engine, w: &mut Writer) -> Result<()> {
        let mut c = w.container(LIGHT, self.meta.library_id, &self.meta.layout);
        c.child(w);
        let m = w.begin(STRUCT, self.meta.struct_id);
        w.f32(self.radius);
        w.f32(self.color.r);
        w.f32(self.color.g);
        w.f32(self.color.b);
        w.f32(self.angle_word);
        w.u32(u32::from(self.flags) | u32::from(self.light_type) << 16);
        w.bytes(&self.meta.struct_tail);
        w.end(m);
        c.child(w);
        engine.light.write_extension(self, w)?;
        c.finish(w);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// AT-33 (R-LI-2): cone angle ↔ minusCosAngle (the spec's literal values).
    #[test]
    #[allow(clippy::approx_constant)]
    fn at_33_cone_angle() {
        let mut l = Light::new(kind::SPOT, LibraryId::DEFAULT);
        l.set_cone_angle(std::f32::consts::FRAC_PI_4);
        assert!((l.minus_cos_angle() - -0.707_106_78).abs() < 1e-6);
        assert!((l.cone_angle() - 0.785_398_2).abs() < 1e-6);
    }

    /// AT-41 (R-VG-1): a pre-3.3 light stores tan(angle).
    #[test]
    fn at_41_old_light_tangent() {
        let mut l = Light::new(kind::SPOT, LibraryId::pack(0x30200, 0));
        l.angle_word = 30f32.to_radians().tan();
        assert!((l.minus_cos_angle() - -0.866_025_4).abs() < 1e-6);
    }
}
