//! RpMatFX drawing (spec ch22-23 §3.1.1, rendering §6): a material's effect as the renderer
//! sees it ([`MatFxDraw`], built from rw-fx's `MatFxMaterial` by the loader or by hand), the
//! passes the PC multipass reference draws for each effect ([`passes`]), the environment-map
//! projection frame and the bump map's perturbed texture coordinates ([`perturbed_uvs`]).
//!
//! Effects are drawn only for atomics (`RpMatFXAtomicEnableEffects`) and world sectors
//! (`RpMatFXWorldSectorEnableEffects`) with effects enabled; otherwise the plain material is
//! drawn (§2.1).

use std::sync::Arc;

use glam::{Mat4, Vec2, Vec3};
use rw_core::types::RwMatrix;
use rw_fx::matfx::{Effects, UvMatrix};

use crate::material::UV_IDENTITY;
use crate::scene::{DrawGeometry, DrawMesh};
use crate::texture::{RenderTexture, SamplerKey};

/// RW blend-function numbers (`RwBlendFunction`) the effect passes use.
pub mod blend {
    /// `rwBLENDZERO`.
    pub const ZERO: u8 = 1;
    /// `rwBLENDONE`.
    pub const ONE: u8 = 2;
    /// `rwBLENDSRCALPHA`.
    pub const SRC_ALPHA: u8 = 5;
    /// `rwBLENDINVSRCALPHA`.
    pub const INV_SRC_ALPHA: u8 = 6;
    /// `rwBLENDDESTALPHA`.
    pub const DEST_ALPHA: u8 = 7;
}

/// Dual-pass data (`RpMatFXMaterialGetDualTexture`, `…GetDualBlendModes`).
#[derive(Debug, Clone)]
pub struct DualDraw {
    /// The second pass's texture; `None` draws pass 1 only.
    pub texture: Option<Arc<RenderTexture>>,
    /// Its filter and addressing.
    pub sampler: SamplerKey,
    /// Source blend (`RwBlendFunction`).
    pub src_blend: u8,
    /// Destination blend.
    pub dst_blend: u8,
}

/// Environment-map data (`RpMatFXMaterialGetEnvMap*`).
#[derive(Debug, Clone)]
pub struct EnvDraw {
    /// The environment texture; `None` draws the base only.
    pub texture: Option<Arc<RenderTexture>>,
    /// Its filter and addressing.
    pub sampler: SamplerKey,
    /// The projection frame's LTM (`RpMatFXMaterialGetEnvMapFrame`); `None`: the camera's.
    pub frame: Option<RwMatrix>,
    /// `RpMatFXMaterialGetEnvMapCoefficient`.
    pub coefficient: f32,
    /// `RpMatFXMaterialGetEnvMapFrameBufferAlpha`.
    pub frame_buffer_alpha: bool,
}

/// Where the bump map's light comes from (spec ch22-23 §3.1.1, §8 item 3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BumpLight {
    /// No bump frame: directional along the camera's −at.
    Camera,
    /// A frame with a directional or spot light attached: directional along its −at.
    Directional(RwMatrix),
    /// Any other frame: a point light at its position.
    Point(RwMatrix),
}

/// Bump-map data (`RpMatFXMaterialGetBumpMap*`).
#[derive(Debug, Clone)]
pub struct BumpDraw {
    /// The bumped texture (base RGB, bump height in alpha); `None` draws the plain material.
    pub bumped: Option<Arc<RenderTexture>>,
    /// Its filter and addressing.
    pub sampler: SamplerKey,
    /// The light (`RpMatFXMaterialGetBumpMapFrame`).
    pub light: BumpLight,
    /// `RpMatFXMaterialGetBumpMapCoefficient` (the user value).
    pub coefficient: f32,
    /// 1 / width of the bumped raster.
    pub inv_width: f32,
}

/// A material's RpMatFX effect ready to draw (`RpMatFXMaterialGetEffects` and its pass data).
#[derive(Debug, Clone)]
pub struct MatFxDraw {
    /// The effect.
    pub effects: Effects,
    /// The base-pass UV matrix (`RpMatFXMaterialGetUVTransformMatrices` base; rows of
    /// `u' = M·[u, v, 1]`), used by UVTRANSFORM and DUALUVTRANSFORM.
    pub base_uv: [[f32; 3]; 2],
    /// The dual-pass UV matrix (DUALUVTRANSFORM only).
    pub dual_uv: [[f32; 3]; 2],
    /// Dual-pass data.
    pub dual: Option<DualDraw>,
    /// Environment-map data.
    pub env: Option<EnvDraw>,
    /// Bump-map data.
    pub bump: Option<BumpDraw>,
}

impl MatFxDraw {
    /// An effect with no pass data yet and identity matrices (`RpMatFXMaterialSetEffects`).
    pub fn new(effects: Effects) -> MatFxDraw {
        MatFxDraw {
            effects,
            base_uv: UV_IDENTITY,
            dual_uv: UV_IDENTITY,
            dual: None,
            env: None,
            bump: None,
        }
    }
}

/// The rows of a UV matrix (`u' = Rx·u + Ux·v + Px`, `v' = Ry·u + Uy·v + Py`, §3.1.1);
/// `None` is the identity.
pub fn uv_rows(m: Option<UvMatrix>) -> [[f32; 3]; 2] {
    match m {
        None => UV_IDENTITY,
        Some(m) => [
            [m.right[0], m.up[0], m.pos[0]],
            [m.right[1], m.up[1], m.pos[1]],
        ],
    }
}

/// The env coefficient as the PC driver quantises it (§3.1.3, §8 item 6): `trunc(c·255)` of
/// the coefficient clamped to 0..1 (NaN counts as 0).
pub fn env_coefficient_q(c: f32) -> u8 {
    let c = if c.is_nan() { 0.0 } else { c.clamp(0.0, 1.0) };
    (c * 255.0) as u8
}

/// One pass of an effect (§3.1.1), in drawing order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FxPass {
    /// The base pass (with the base UV matrix for UVTRANSFORM / DUALUVTRANSFORM).
    Base,
    /// Bump pass 1: the bumped texture, `INVSRCALPHA / ZERO`, alpha test off.
    Bump1,
    /// Bump pass 2: the bumped texture at perturbed UVs, `SRCALPHA / ONE`, Z write off.
    Bump2,
    /// The dual pass: the dual texture on UV set 2 when present, the dual blend modes.
    Dual,
    /// The env pass: generated UVs, `SRCALPHA / ONE` (× destination alpha), Z write off.
    Env,
}

/// The passes the PC multipass reference draws for an effect (§3.1.1): NULL and UVTRANSFORM
/// one base pass; DUAL and DUALUVTRANSFORM a dual pass when the dual texture is set; ENVMAP an
/// env pass when the texture is set and the quantised coefficient is not 0; BUMPMAP the two
/// bump passes in place of the base when the bumped texture is set; BUMPENVMAP both.
pub fn passes(fx: &MatFxDraw) -> Vec<FxPass> {
    let env_on = |e: &Option<EnvDraw>| {
        e.as_ref()
            .is_some_and(|e| e.texture.is_some() && env_coefficient_q(e.coefficient) != 0)
    };
    let bump_on = |b: &Option<BumpDraw>| b.as_ref().is_some_and(|b| b.bumped.is_some());
    let dual_on = fx.dual.as_ref().is_some_and(|d| d.texture.is_some());
    let mut out = Vec::with_capacity(3);
    match fx.effects {
        Effects::Null | Effects::UvTransform => out.push(FxPass::Base),
        Effects::Dual | Effects::DualUvTransform => {
            out.push(FxPass::Base);
            if dual_on {
                out.push(FxPass::Dual);
            }
        }
        Effects::EnvMap => {
            out.push(FxPass::Base);
            if env_on(&fx.env) {
                out.push(FxPass::Env);
            }
        }
        Effects::BumpMap | Effects::BumpEnvMap => {
            if bump_on(&fx.bump) {
                out.extend([FxPass::Bump1, FxPass::Bump2]);
            } else {
                out.push(FxPass::Base);
            }
            if fx.effects == Effects::BumpEnvMap && env_on(&fx.env) {
                out.push(FxPass::Env);
            }
        }
    }
    out
}

/// Whether the base pass uses the effect's base UV matrix.
pub fn uses_base_uv(e: Effects) -> bool {
    matches!(e, Effects::UvTransform | Effects::DualUvTransform)
}

/// The bump light in object space: a direction (the light's) or a point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ObjectLight {
    /// `l = lightDirObj`.
    Direction(Vec3),
    /// `l = normalize(lightPosObj − p1)`.
    Point(Vec3),
}

/// The bump light of `light` in the object space of an object whose LTM is `ltm` (world →
/// object = inverse LTM), the camera's LTM standing in when there is no bump frame.
pub fn object_light(light: BumpLight, camera: &RwMatrix, ltm: Mat4) -> ObjectLight {
    let inv = if ltm.determinant().abs() > 1e-20 {
        ltm.inverse()
    } else {
        Mat4::IDENTITY
    };
    let dir =
        |f: &RwMatrix| ObjectLight::Direction(inv.transform_vector3(-f.at).normalize_or_zero());
    match light {
        BumpLight::Camera => dir(camera),
        BumpLight::Directional(f) => dir(&f),
        BumpLight::Point(f) => ObjectLight::Point(inv.transform_point3(f.pos)),
    }
}

/// Bump pass 2's texture coordinates (§3.1.1) for every vertex of `g`: for a vertex of
/// `mesh`, from the first triangle (in index order) referencing it, with p/v its corners'
/// positions and base V coordinates, `t = normalize((p2−p1)(v3−v1) − (p3−p1)(v2−v1))`,
/// `b = t × n`, `shift = (t·l, b·l)` and `uv' = uv + shift·coef·invWidth`; other vertices
/// keep their UVs. Without UVs, all zero.
pub fn perturbed_uvs(
    g: &DrawGeometry,
    mesh: &DrawMesh,
    light: ObjectLight,
    coefficient: f32,
    inv_width: f32,
) -> Vec<Vec2> {
    let Some(uvs) = &g.uvs else {
        return vec![Vec2::ZERO; g.positions.len()];
    };
    let mut out = uvs.clone();
    let mut done = vec![false; out.len()];
    let factor = coefficient * inv_width;
    for t in mesh.indices.chunks_exact(3) {
        let [i1, i2, i3] = [t[0] as usize, t[1] as usize, t[2] as usize];
        if [i1, i2, i3].iter().any(|&i| i >= out.len()) {
            continue;
        }
        let (p1, p2, p3) = (g.positions[i1], g.positions[i2], g.positions[i3]);
        let (v1, v2, v3) = (uvs[i1].y, uvs[i2].y, uvs[i3].y);
        let tan = ((p2 - p1) * (v3 - v1) - (p3 - p1) * (v2 - v1)).normalize_or_zero();
        let l = match light {
            ObjectLight::Direction(d) => d,
            ObjectLight::Point(p) => (p - p1).normalize_or_zero(),
        };
        for i in [i1, i2, i3] {
            if done[i] {
                continue;
            }
            done[i] = true;
            let n = g.normals.as_ref().map_or(Vec3::ZERO, |n| n[i]);
            let b = tan.cross(n);
            let shift = Vec2::new(tan.dot(l), b.dot(l));
            let uv = uvs[i] + shift * factor;
            out[i] = if uv.is_finite() { uv } else { uvs[i] };
        }
    }
    out
}

/// LINEAR / WRAP, `RwTextureCreate`'s sampling.
fn default_sampler() -> SamplerKey {
    crate::material::DrawMaterial::default().sampler
}

fn blend_u8(v: i32) -> Option<u8> {
    u8::try_from(v).ok().filter(|b| (1..=11).contains(b))
}

/// The draw form of a material's RpMatFX data (what `RpMatFXMaterialGet*` return), with its
/// textures resolved through `src`: the dual and env textures by `RwTextureRead`; the bumped
/// texture from the stream's bumped texture when it resolves, else built from the bump and
/// base textures by `RpMatFXMaterialSetBumpMapTexture`'s rules (rw-fx [`bumped_texture`],
/// reusing or filling the current dictionary). `frame_ltm` resolves the env and bump frames
/// (LTM, and whether a directional/spot light hangs from the frame).
///
/// [`bumped_texture`]: rw_fx::matfx::bumped_texture
pub fn from_material(
    src: &mut crate::scene::TextureSource,
    m: &rw_core::material::Material,
    fx: &rw_fx::matfx::MatFxMaterial,
    frame_ltm: &dyn Fn(rw_core::frame::FrameId) -> Option<(RwMatrix, bool)>,
    warnings: &mut Vec<String>,
) -> MatFxDraw {
    let mut d = MatFxDraw::new(fx.effects);
    let sampler_of =
        |t: &rw_core::texture::Texture| SamplerKey::from_filter_addressing(t.filter_addressing);
    if let Some(u) = fx.uv_transform() {
        d.base_uv = uv_rows(u.base);
        if fx.effects == Effects::DualUvTransform {
            d.dual_uv = uv_rows(u.dual);
        }
    }
    if let Some(x) = fx.dual() {
        let (src_blend, dst_blend) = match (blend_u8(x.src_blend), blend_u8(x.dst_blend)) {
            (Some(s), Some(t)) => (s, t),
            _ => {
                warnings.push(format!(
                    "MatFX dual blend modes ({}, {}) are not RwBlendFunction values; drawn with (SRCALPHA, INVSRCALPHA)",
                    x.src_blend, x.dst_blend
                ));
                (blend::SRC_ALPHA, blend::INV_SRC_ALPHA)
            }
        };
        d.dual = Some(DualDraw {
            texture: x.texture.as_ref().and_then(|t| src.resolve(t, warnings)),
            sampler: x
                .texture
                .as_ref()
                .map(sampler_of)
                .unwrap_or_else(default_sampler),
            src_blend,
            dst_blend,
        });
    }
    if let Some(e) = fx.env_map() {
        d.env = Some(EnvDraw {
            texture: e.texture.as_ref().and_then(|t| src.resolve(t, warnings)),
            sampler: e
                .texture
                .as_ref()
                .map(sampler_of)
                .unwrap_or_else(default_sampler),
            frame: e.frame.and_then(frame_ltm).map(|(m, _)| m),
            coefficient: e.coefficient,
            frame_buffer_alpha: e.use_frame_buffer_alpha,
        });
    }
    if let Some(b) = fx.bump_map() {
        let light = match b.frame.and_then(frame_ltm) {
            None => BumpLight::Camera,
            Some((f, true)) => BumpLight::Directional(f),
            Some((f, false)) => BumpLight::Point(f),
        };
        let mut bumped = b
            .bumped_texture
            .as_ref()
            .and_then(|t| src.resolve_loaded(t));
        if bumped.is_none() {
            if let Some(bt) = &b.bump_texture {
                match src.resolve_loaded(bt) {
                    Some(bump) => {
                        let base = m.texture.as_ref().and_then(|t| src.resolve_loaded(t));
                        let dict = src.reader.current.as_mut();
                        match rw_fx::matfx::bumped_texture(base.as_deref(), &bump, dict) {
                            Ok(t) => bumped = Some(t),
                            Err(e) => warnings.push(format!(
                                "MatFX bump map '{}': {e}; drawn without bump",
                                bt.name.text()
                            )),
                        }
                    }
                    None => warnings.push(format!(
                        "MatFX bump texture '{}' not found; drawn without bump",
                        bt.name.text()
                    )),
                }
            }
        }
        let sampler = bumped
            .as_ref()
            .map(|t| SamplerKey::from_filter_addressing(t.filter_addressing))
            .unwrap_or_else(default_sampler);
        let width = bumped.as_ref().map_or(0, |t| t.raster.width());
        d.bump = Some(BumpDraw {
            bumped: bumped.and_then(|t| src.upload(&t, warnings)),
            sampler,
            light,
            coefficient: b.coefficient,
            inv_width: if width > 0 { 1.0 / width as f32 } else { 0.0 },
        });
    }
    d
}

fn set_uv(u: &mut crate::material::DrawUniform, m: [[f32; 3]; 2]) {
    u.uv0 = [m[0][0], m[0][1], m[0][2], 0.0];
    u.uv1 = [m[1][0], m[1][1], m[1][2], 0.0];
}

fn set_texture(
    d: &mut crate::renderer::PreparedDraw,
    t: &Option<Arc<RenderTexture>>,
    sampler: SamplerKey,
) {
    d.texture = t.clone();
    d.sampler = sampler;
    d.uniform.flags[0] |= crate::material::draw_flags::TEXTURED;
    let (bu, bv) = sampler.border_axes();
    d.uniform.border_axes = [u32::from(bu), u32::from(bv), 0, 0];
}

/// Appends a MatFX mesh's draws (§3.1.1, rendering §6) to `frame`: `base` is the mesh's
/// default-path draw; each pass of [`passes`] is a copy of it with the pass's texture, UVs,
/// blend and states. Extra passes (bump 2, dual, env) keep the base's vertices, clip
/// transform and culling, test depth with LessEqual and do not write it; additive ones fog
/// towards black. The effect passes blend colour only: the framebuffer's alpha stays as the
/// clear (or what was drawn before) left it. Passes that need a texture on geometry without UVs are left out (bump:
/// the base pass is drawn instead).
pub(crate) fn push_passes(
    frame: &mut crate::renderer::PreparedFrame,
    scene: &crate::scene::Scene,
    g: &DrawGeometry,
    mesh: &DrawMesh,
    fx: &MatFxDraw,
    base: crate::renderer::PreparedDraw,
    ltm: Mat4,
) {
    use crate::material::fx_mode;
    use crate::state::AlphaTest;
    let can_texture = g.can_texture();
    let extra = |d: &mut crate::renderer::PreparedDraw, b: (u8, u8)| {
        d.key.blend = Some(b);
        d.key.keep_alpha = true;
        d.key.z_test = true;
        d.key.z_write = false;
    };
    for p in passes(fx) {
        let mut d = base.clone();
        match p {
            FxPass::Base => {
                if uses_base_uv(fx.effects) {
                    set_uv(&mut d.uniform, fx.base_uv);
                }
            }
            FxPass::Bump1 | FxPass::Bump2 => {
                let Some(b) = fx.bump.as_ref() else { continue };
                if !can_texture {
                    if p == FxPass::Bump1 {
                        frame.draws.push(d);
                    }
                    continue;
                }
                set_texture(&mut d, &b.bumped, b.sampler);
                d.uniform.flags[1] = 0;
                if p == FxPass::Bump1 {
                    d.key.blend = Some((blend::INV_SRC_ALPHA, blend::ZERO));
                    d.key.keep_alpha = true;
                } else {
                    extra(&mut d, (blend::SRC_ALPHA, blend::ONE));
                    d.uniform.fx[2] = fx_mode::FOG_BLACK;
                    let cam = scene.camera.orthonormal_ltm().0;
                    let light = object_light(b.light, &cam, ltm);
                    let uvs = perturbed_uvs(g, mesh, light, b.coefficient, b.inv_width);
                    let start = frame.vertices.len();
                    crate::renderer::push_vertices(&mut frame.vertices, g);
                    for (v, uv) in frame.vertices[start..].iter_mut().zip(uvs) {
                        v.uv = uv.to_array();
                    }
                    d.base_vertex = start as i32;
                }
            }
            FxPass::Dual => {
                let Some(x) = fx.dual.as_ref() else { continue };
                if !can_texture {
                    continue;
                }
                set_texture(&mut d, &x.texture, x.sampler);
                extra(&mut d, (x.src_blend, x.dst_blend));
                set_uv(
                    &mut d.uniform,
                    if fx.effects == Effects::DualUvTransform {
                        fx.dual_uv
                    } else {
                        UV_IDENTITY
                    },
                );
                d.uniform.fx[1] = u32::from(g.uvs2.is_some());
                d.uniform.fx[2] = if x.dst_blend == blend::ONE {
                    fx_mode::FOG_BLACK
                } else {
                    fx_mode::NORMAL
                };
                let st = &scene.state;
                d.uniform.flags[1] = if st.alpha_test != AlphaTest::Always {
                    st.alpha_test as u32
                } else {
                    0
                };
            }
            FxPass::Env => {
                let Some(e) = fx.env.as_ref() else { continue };
                set_texture(&mut d, &e.texture, e.sampler);
                let f = e.frame.unwrap_or_else(|| scene.camera.orthonormal_ltm().0);
                let q = f32::from(env_coefficient_q(e.coefficient)) / 255.0;
                let r = f.right.normalize_or_zero();
                let u = f.up.normalize_or_zero();
                d.uniform.env_x = [r.x, r.y, r.z, q];
                d.uniform.env_y = [u.x, u.y, u.z, 0.0];
                d.uniform.fx = [
                    fx_mode::ENV,
                    0,
                    fx_mode::FOG_BLACK,
                    u32::from(e.frame_buffer_alpha),
                ];
                d.uniform.flags[1] = 0;
                let src = if e.frame_buffer_alpha {
                    blend::DEST_ALPHA
                } else {
                    blend::SRC_ALPHA
                };
                extra(&mut d, (src, blend::ONE));
            }
        }
        frame.draws.push(d);
    }
}

/// After `RpMaterialUVAnimApplyUpdate` changed the RpMatFX UV-transform matrices of `list`,
/// copies them into the draw materials made from it (`draws[i]` from `list[i]`): the
/// per-frame path of UV-animated materials, without resolving textures again.
pub fn refresh_uv_matrices(
    list: &rw_core::material::MaterialList,
    draws: &mut [crate::material::DrawMaterial],
) {
    for (i, d) in draws.iter_mut().enumerate() {
        let (Some(m), Some(fx)) = (list.get(i), d.fx.as_mut()) else {
            continue;
        };
        let Some(u) = rw_fx::matfx::material_data(m).and_then(|x| x.uv_transform()) else {
            continue;
        };
        let fx = Arc::make_mut(fx);
        fx.base_uv = uv_rows(u.base);
        if fx.effects == Effects::DualUvTransform {
            fx.dual_uv = uv_rows(u.dual);
        }
    }
}
