//! RpLight for drawing (User Guide Volume I, ch. 14; spec rendering §2): lights in world space,
//! which of them reach an atomic or a world sector (§2.5), when lighting is on at all (§2.6)
//! and the per-draw list the vertex shader evaluates (§2.2, §2.7).

use glam::Vec3;
use rw_core::light::{kind, Light, LIGHT_ATOMICS, LIGHT_WORLD};
use rw_core::types::{RwMatrix, Sphere};

/// A light placed in the scene: type, colour, radius, cone and flags of an `RpLight` and the
/// LTM of its frame (position `pos`, direction `at`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SceneLight {
    /// `RpLightGetType`: 1 directional, 2 ambient, 0x80 point, 0x81 spot, 0x82 soft spot.
    pub light_type: u16,
    /// `RpLightGetColor` (rgb; may exceed 1).
    pub color: Vec3,
    /// `RpLightGetRadius`.
    pub radius: f32,
    /// `−cos(cone angle)`.
    pub minus_cos_angle: f32,
    /// `RpLightGetFlags`: LIGHTATOMICS 1, LIGHTWORLD 2.
    pub flags: u16,
    /// The light frame's LTM.
    pub ltm: RwMatrix,
    /// Whether the light was added to the world (`RpWorldAddLight`); only local lights need it.
    pub in_world: bool,
}

impl SceneLight {
    fn with(light_type: u16, color: Vec3) -> SceneLight {
        SceneLight {
            light_type,
            color,
            radius: 0.0,
            minus_cos_angle: -1.0,
            flags: LIGHT_ATOMICS | LIGHT_WORLD,
            ltm: RwMatrix::IDENTITY,
            in_world: true,
        }
    }

    /// `RpLightCreate(rpLIGHTAMBIENT)` with a colour.
    pub fn ambient(color: Vec3) -> SceneLight {
        SceneLight::with(kind::AMBIENT, color)
    }

    /// `RpLightCreate(rpLIGHTDIRECTIONAL)` whose frame's `at` is `direction` (the direction
    /// the light travels).
    pub fn directional(direction: Vec3, color: Vec3) -> SceneLight {
        let mut l = SceneLight::with(kind::DIRECTIONAL, color);
        l.ltm = frame_along(direction, Vec3::ZERO);
        l
    }

    /// `RpLightCreate(rpLIGHTPOINT)` at `pos` with a radius.
    pub fn point(pos: Vec3, radius: f32, color: Vec3) -> SceneLight {
        let mut l = SceneLight::with(kind::POINT, color);
        l.radius = radius;
        l.ltm = RwMatrix::translation(pos);
        l
    }

    /// `RpLightCreate(rpLIGHTSPOT)` or `(rpLIGHTSPOTSOFT)` at `pos` pointing along
    /// `direction`, with a radius and a cone half-angle in radians.
    pub fn spot(
        pos: Vec3,
        direction: Vec3,
        radius: f32,
        cone_angle: f32,
        soft: bool,
        color: Vec3,
    ) -> SceneLight {
        let t = if soft { kind::SPOT_SOFT } else { kind::SPOT };
        let mut l = SceneLight::with(t, color);
        l.radius = radius;
        l.minus_cos_angle = -cone_angle.cos();
        l.ltm = frame_along(direction, pos);
        l
    }

    /// A streamed `RpLight` on a frame with LTM `ltm`. Platform-specific types are read as
    /// their reference types: unknown positioned types (≥ 0x80) as points, others as
    /// directionals.
    pub fn from_light(l: &Light, ltm: RwMatrix) -> SceneLight {
        let t = match l.light_type {
            kind::DIRECTIONAL | kind::AMBIENT | kind::POINT | kind::SPOT | kind::SPOT_SOFT => {
                l.light_type
            }
            t if t >= 0x80 => kind::POINT,
            _ => kind::DIRECTIONAL,
        };
        SceneLight {
            light_type: t,
            color: Vec3::new(l.color.r, l.color.g, l.color.b),
            radius: l.radius,
            minus_cos_angle: l.minus_cos_angle(),
            flags: l.flags,
            ltm,
            in_world: true,
        }
    }

    /// Whether the type is positioned (point or spot, ≥ 0x80).
    pub fn is_local(&self) -> bool {
        self.light_type >= 0x80
    }

    /// The light's world position (`pos` of its LTM).
    pub fn position(&self) -> Vec3 {
        self.ltm.pos
    }

    /// The direction the light travels (`at` of its LTM, normalised).
    pub fn direction(&self) -> Vec3 {
        self.ltm.at.normalize_or(Vec3::Z)
    }
}

/// A frame whose `at` is `dir` (right and up completed), at `pos`.
fn frame_along(dir: Vec3, pos: Vec3) -> RwMatrix {
    let at = dir.normalize_or(Vec3::Z);
    let helper = if at.y.abs() < 0.99 { Vec3::Y } else { Vec3::X };
    let right = helper.cross(at).normalize();
    let up = at.cross(right);
    RwMatrix::new(right, up, at, pos)
}

/// The lights one draw uses (§2.3, §2.7): the summed ambient colour, at most `cap` other
/// lights (directionals first, then local lights, each in enumeration order) and whether any
/// light applied (which turns lighting on, §2.6).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct LightList {
    /// `A`: the sum of the ambient lights that apply.
    pub ambient: Vec3,
    /// Directional and local lights, in upload order.
    pub lights: Vec<SceneLight>,
    /// At least one light applied (an ambient light counts even if black).
    pub any: bool,
}

/// Enumeration order of a world's light list: RenderWare inserts at the head, so the most
/// recently added light comes first (§2.7).
fn enumeration(lights: &[SceneLight]) -> impl Iterator<Item = &SceneLight> {
    lights.iter().rev()
}

fn finish(
    ambient: Vec3,
    any_ambient: bool,
    dirs: Vec<SceneLight>,
    locals: Vec<SceneLight>,
    cap: usize,
) -> LightList {
    let any = any_ambient || !dirs.is_empty() || !locals.is_empty();
    let mut lights = dirs;
    lights.extend(locals);
    lights.truncate(cap);
    LightList {
        ambient,
        lights,
        any,
    }
}

/// The lights of a current world that reach an atomic (§2.5, `rpGEOMETRYLIGHT` geometry):
/// global lights with LIGHTATOMICS (directionals only with normals), then — only for an
/// atomic added to the world, with normals — local lights with LIGHTATOMICS that were added
/// to the world and whose sphere strictly overlaps the atomic's world bounding sphere.
///
/// Sector ties are not walked: two boxes that overlap share at least one sector of the BSP
/// (sectors tile space and ties are conservative), so the strict sphere test decides alone
/// (docs/DECISIONS.md).
pub fn lights_for_atomic(
    lights: &[SceneLight],
    sphere: &Sphere,
    in_world: bool,
    has_normals: bool,
    cap: usize,
) -> LightList {
    let mut ambient = Vec3::ZERO;
    let mut any_ambient = false;
    let mut dirs = Vec::new();
    let mut locals = Vec::new();
    for l in enumeration(lights) {
        if l.flags & LIGHT_ATOMICS == 0 {
            continue;
        }
        match l.light_type {
            kind::AMBIENT => {
                ambient += l.color;
                any_ambient = true;
            }
            kind::DIRECTIONAL => {
                if has_normals {
                    dirs.push(*l);
                }
            }
            _ => {
                if in_world
                    && l.in_world
                    && has_normals
                    && (l.position() - sphere.center).length() < sphere.radius + l.radius
                {
                    locals.push(*l);
                }
            }
        }
    }
    finish(ambient, any_ambient, dirs, locals, cap)
}

/// The lights that reach a world sector (§2.5, `rpWORLDLIGHT` worlds): global lights with
/// LIGHTWORLD plus the local lights with LIGHTWORLD tied to the sector (`tied` says which).
pub fn lights_for_sector(
    lights: &[SceneLight],
    tied: impl Fn(&SceneLight) -> bool,
    cap: usize,
) -> LightList {
    let mut ambient = Vec3::ZERO;
    let mut any_ambient = false;
    let mut dirs = Vec::new();
    let mut locals = Vec::new();
    for l in enumeration(lights) {
        if l.flags & LIGHT_WORLD == 0 {
            continue;
        }
        match l.light_type {
            kind::AMBIENT => {
                ambient += l.color;
                any_ambient = true;
            }
            kind::DIRECTIONAL => dirs.push(*l),
            _ => {
                if l.in_world && tied(l) {
                    locals.push(*l);
                }
            }
        }
    }
    finish(ambient, any_ambient, dirs, locals, cap)
}

/// The default lights of `rwkit render` and the corpus images: ambient 0.3 and a white
/// directional light of 0.8 travelling along the camera's view direction, tilted down and
/// towards the image's right (so it comes from above-left of the viewer).
pub fn viewer_lights(cam: &crate::camera::RenderCamera) -> Vec<SceneLight> {
    let m = cam.orthonormal_ltm().0;
    // +right is the image's left: subtracting it moves the travel direction image-rightwards.
    let d = m.at - 0.6 * m.up - 0.4 * m.right;
    vec![
        SceneLight::ambient(Vec3::splat(0.3)),
        SceneLight::directional(d, Vec3::splat(0.8)),
    ]
}
