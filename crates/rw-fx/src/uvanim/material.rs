//! RpUVAnim's material extension (spec ch19 §1.4, §2.1, §4.4, R‑UV‑3…5, R‑UV‑13…20): eight
//! animation slots, each played by its own interpolator, and the two channel matrices that
//! `RpMaterialUVAnimApplyUpdate` composes and hands to RpMatFX's UV transform.
//!
//! Stream (plugin 0x135, omitted when no slot is used):
//!
//! ```text
//! STRUCT { u32 slotMask; k × char name[32] }   // names of the used slots, ascending
//! ```

use std::sync::{Arc, Mutex, MutexGuard};

use rw_anim::anim::{Interpolator, PlayableAnimation};
use rw_core::error::{Error, Result};
use rw_core::material::Material;
use rw_core::plugin::registry::downcast;
use rw_core::plugin::{PluginData, StreamCodec};
use rw_core::stream::ids::STRUCT;
use rw_core::stream::{LibraryId, ReadCtx, Reader, Writer};

use crate::matfx::{self, UvMatrix};

use super::anim::{name_bytes, name_of, UvAnim};
use super::dict::dict_schema;
use super::scheme::{UvInterpFrame, UvLinearScheme};
use super::{APPLIED_CHANNELS, MAX_SLOTS, NAME_SIZE, UV_ANIM_PLUGIN_ID};

/// `maxKeyFrameSize` of a slot interpolator: the UV interpolated frame size.
pub const INTERP_FRAME_SIZE: i32 = 32;

/// An interpolator playing UV animations (`RpUVAnimInterpolator`).
pub type UvAnimInterpolator = Interpolator<UvInterpFrame>;

/// One used slot: its interpolator, which holds the slot's reference on its animation. (The
/// lock only makes the extension shareable between threads; the update paths take `&mut`
/// and never lock.)
#[derive(Debug)]
pub struct UvAnimSlot {
    interp: Mutex<UvAnimInterpolator>,
    /// The 32 name bytes the stream held, written back while the animation keeps that name.
    stream_name: Option<[u8; NAME_SIZE]>,
}

fn uv_anim_of(i: &UvAnimInterpolator) -> Option<&UvAnim> {
    i.current_anim()?.as_any().downcast_ref::<UvAnim>()
}

impl UvAnimSlot {
    /// `RtAnimInterpolatorCreate(RtAnimAnimationGetNumNodes(anim), …)` +
    /// `RtAnimInterpolatorSetCurrentAnim`: an interpolator at time 0 on `anim`.
    pub fn new(anim: &Arc<UvAnim>) -> Result<UvAnimSlot> {
        let n = anim.num_nodes().ok_or_else(|| {
            Error::usage(format!(
                "UV animation '{}' has no node count (no keyframe links to keyframe 0)",
                anim.name()
            ))
        })?;
        let mut i = Interpolator::new(n, INTERP_FRAME_SIZE);
        let a: Arc<dyn PlayableAnimation<UvInterpFrame>> = anim.clone();
        i.set_current_anim(a)?;
        Ok(UvAnimSlot {
            interp: Mutex::new(i),
            stream_name: None,
        })
    }

    fn from_interpolator(i: UvAnimInterpolator) -> Result<UvAnimSlot> {
        if uv_anim_of(&i).is_none() {
            return Err(Error::usage(
                "RpMaterialUVAnimSetInterpolator: the interpolator is not playing a UV animation",
            ));
        }
        Ok(UvAnimSlot {
            interp: Mutex::new(i),
            stream_name: None,
        })
    }

    /// The interpolator, exclusively.
    pub fn interpolator_mut(&mut self) -> &mut UvAnimInterpolator {
        self.interp.get_mut().unwrap_or_else(|e| e.into_inner())
    }

    /// The interpolator, shared.
    pub fn interpolator(&self) -> MutexGuard<'_, UvAnimInterpolator> {
        self.interp.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn into_interpolator(self) -> UvAnimInterpolator {
        self.interp.into_inner().unwrap_or_else(|e| e.into_inner())
    }

    /// The name of the slot's animation.
    pub fn anim_name(&self) -> String {
        uv_anim_of(&self.interpolator())
            .map(|a| a.name())
            .unwrap_or_default()
    }

    /// The slot's animation.
    pub fn anim(&self) -> Option<Arc<dyn PlayableAnimation<UvInterpFrame>>> {
        self.interpolator().current_anim().cloned()
    }

    /// The matrix of node `n` of the slot's current interpolated frames.
    pub fn node_matrix(&self, n: usize) -> Option<UvMatrix> {
        self.interpolator().frame(n).map(|f| f.to_matrix())
    }

    /// The slot's own contribution to the two channels: for each channel the product, in
    /// ApplyUpdate order (R‑UV‑13), of the current matrices of the slot's nodes mapped to it;
    /// `None` for a channel no node maps to.
    pub fn channel_matrices(&self) -> [Option<UvMatrix>; APPLIED_CHANNELS] {
        let i = self.interpolator();
        let mut out = [None; APPLIED_CHANNELS];
        if let Some(a) = uv_anim_of(&i) {
            let map = a.node_to_channel_map();
            for (n, f) in i.frames().iter().enumerate().take(MAX_SLOTS) {
                if let Some(m) = out.get_mut(map[n] as usize) {
                    *m = Some(f.to_matrix().mul(&m.unwrap_or(UvMatrix::IDENTITY)));
                }
            }
        }
        out
    }

    /// Whether some node `< numNodes` maps to `channel`.
    fn maps_to(&self, channel: u32) -> bool {
        let i = self.interpolator();
        let n = i.num_nodes();
        uv_anim_of(&i).is_some_and(|a| {
            a.node_to_channel_map()
                .iter()
                .take(n.min(MAX_SLOTS))
                .any(|&c| c == channel)
        })
    }
}

impl Clone for UvAnimSlot {
    /// The material copy callback, as spec ch19 §8.8 recommends: a new interpolator on the
    /// same animation (one more reference) at the same time.
    fn clone(&self) -> Self {
        let src = self.interpolator();
        let mut i = Interpolator::new(src.num_nodes(), src.max_key_frame_size());
        if let Some(a) = src.current_anim() {
            if i.set_current_anim(a.clone()).is_ok() {
                let _ = i.set_current_time(src.current_time());
            }
        }
        UvAnimSlot {
            interp: Mutex::new(i),
            stream_name: self.stream_name,
        }
    }
}

/// `RpUVAnimMaterialExtension`: the slots and the channel matrices of one material.
#[derive(Debug, Clone)]
pub struct UvAnimMaterial {
    /// Boxed so that the slot array is one cache line: ApplyUpdate walks it for every
    /// material every frame.
    slots: [Option<Box<UvAnimSlot>>; MAX_SLOTS],
    uv: [Option<UvMatrix>; APPLIED_CHANNELS],
    struct_id: LibraryId,
}

impl Default for UvAnimMaterial {
    /// The constructor: every slot empty, no matrices.
    fn default() -> Self {
        UvAnimMaterial {
            slots: Default::default(),
            uv: [None, None],
            struct_id: LibraryId::DEFAULT,
        }
    }
}

fn check_time(what: &str, t: f32) -> Result<()> {
    if t.is_finite() {
        Ok(())
    } else {
        Err(Error::usage(format!("{what}: time {t} is not finite")))
    }
}

fn check_slot(what: &str, slot: usize) -> Result<()> {
    if slot < MAX_SLOTS {
        Ok(())
    } else {
        Err(Error::usage(format!(
            "{what}: slot {slot} is past the last slot ({})",
            MAX_SLOTS - 1
        )))
    }
}

impl UvAnimMaterial {
    /// `RpMaterialSetUVAnim(material, anim, slot)`: plays `anim` from time 0 in an empty slot
    /// (one more reference on it) and makes the channel matrices consistent (R‑UV‑16). An
    /// error, changing nothing, for a slot past 7, a used slot, or an animation an
    /// interpolator cannot play.
    pub fn set_uv_anim(&mut self, anim: &Arc<UvAnim>, slot: usize) -> Result<()> {
        const WHAT: &str = "RpMaterialSetUVAnim";
        check_slot(WHAT, slot)?;
        if self.slots[slot].is_some() {
            return Err(Error::usage(format!(
                "{WHAT}: animation already exists in slot {slot}"
            )));
        }
        self.slots[slot] = Some(Box::new(UvAnimSlot::new(anim)?));
        self.make_consistent();
        Ok(())
    }

    /// Empties a slot (dropping its interpolator and its reference on the animation) and
    /// makes the matrices consistent; returns the interpolator that was there. What an
    /// application does before destroying a shared interpolator itself (R‑UV‑18).
    pub fn take_interpolator(&mut self, slot: usize) -> Option<UvAnimInterpolator> {
        let s = self.slots.get_mut(slot)?.take()?;
        self.make_consistent();
        Some((*s).into_interpolator())
    }

    /// `RpMaterialUVAnimGetInterpolator(material, slot)`.
    pub fn interpolator_mut(&mut self, slot: usize) -> Option<&mut UvAnimInterpolator> {
        self.slots
            .get_mut(slot)?
            .as_mut()
            .map(|s| s.interpolator_mut())
    }

    /// `RpMaterialUVAnimSetInterpolator(material, interp, slot)`, made safe as spec ch19 §8.9
    /// recommends: the slot is bounds-checked, the material owns the interpolator (so two
    /// materials can never destroy one interpolator twice), the old one is dropped, and the
    /// matrices are made consistent. The interpolator must be playing a UV animation.
    pub fn set_interpolator(&mut self, slot: usize, interp: UvAnimInterpolator) -> Result<()> {
        check_slot("RpMaterialUVAnimSetInterpolator", slot)?;
        self.slots[slot] = Some(Box::new(UvAnimSlot::from_interpolator(interp)?));
        self.make_consistent();
        Ok(())
    }

    /// The slot, if used.
    pub fn slot(&self, slot: usize) -> Option<&UvAnimSlot> {
        self.slots.get(slot)?.as_deref()
    }

    /// The used slots, as (slot, data).
    pub fn used_slots(&self) -> impl Iterator<Item = (usize, &UvAnimSlot)> {
        self.slots
            .iter()
            .enumerate()
            .filter_map(|(i, s)| s.as_deref().map(|s| (i, s)))
    }

    /// `RpMaterialUVAnimExists`: whether any slot is used.
    pub fn exists(&self) -> bool {
        self.slots.iter().any(Option::is_some)
    }

    /// The accumulated matrix of channel 0 (single pass) or 1 (dual pass), if it exists.
    pub fn channel_matrix(&self, channel: usize) -> Option<UvMatrix> {
        *self.uv.get(channel)?
    }

    /// The "consistent matrices" rule (R‑UV‑16): channel `c` has a matrix iff some used
    /// slot's animation maps one of its nodes to `c`; matrices are created (identity) or
    /// dropped to match.
    pub fn make_consistent(&mut self) {
        for (c, m) in self.uv.iter_mut().enumerate() {
            let needed = self.slots.iter().flatten().any(|s| s.maps_to(c as u32));
            match (needed, m.is_some()) {
                (true, false) => *m = Some(UvMatrix::IDENTITY),
                (false, true) => *m = None,
                _ => {}
            }
        }
    }

    fn for_each_interp(
        &mut self,
        mut f: impl FnMut(&mut UvAnimInterpolator) -> Result<()>,
    ) -> Result<()> {
        for s in self.slots.iter_mut().flatten() {
            f(s.interpolator_mut())?;
        }
        Ok(())
    }

    /// `RpMaterialUVAnimAddAnimTime(material, dt)`: every used slot's interpolator moves
    /// forward by `dt` (R‑UV‑5); the matrices change only on [`UvAnimMaterial::apply_update`].
    /// `dt` must be finite and not negative (checked before any slot moves).
    pub fn add_anim_time(&mut self, dt: f32) -> Result<()> {
        check_time("RpMaterialUVAnimAddAnimTime", dt)?;
        if dt < 0.0 {
            return Err(Error::usage(format!(
                "RpMaterialUVAnimAddAnimTime: time step {dt} is negative"
            )));
        }
        // `add_anim_time_as` borrows the animation instead of cloning its `Arc` (a UvAnim is
        // not an `Animation<UvLinearScheme>`, so it takes the general path: same results).
        self.for_each_interp(|i| i.add_anim_time_as::<UvLinearScheme>(dt))
    }

    /// `RpMaterialUVAnimSubAnimTime(material, dt)`: every slot backwards by `dt ≥ 0`.
    pub fn sub_anim_time(&mut self, dt: f32) -> Result<()> {
        check_time("RpMaterialUVAnimSubAnimTime", dt)?;
        if dt < 0.0 {
            return Err(Error::usage(format!(
                "RpMaterialUVAnimSubAnimTime: time step {dt} is negative"
            )));
        }
        self.for_each_interp(|i| i.sub_anim_time(dt))
    }

    /// `RpMaterialUVAnimSetCurrentTime(material, t)`: every slot to time `t` (finite).
    pub fn set_current_time(&mut self, t: f32) -> Result<()> {
        check_time("RpMaterialUVAnimSetCurrentTime", t)?;
        self.for_each_interp(|i| i.set_current_time(t))
    }

    /// The accumulation of `RpMaterialUVAnimApplyUpdate` (R‑UV‑13…15): each existing channel
    /// matrix is reset to the identity; then for slot 0..7 and node 0..n of its interpolator,
    /// a node mapped to an existing channel `c < 2` pre-concatenates its frame's matrix:
    /// `M_c ← N·M_c`, so the last node of the last slot transforms the UVs first. Nodes are
    /// indexed one by one (librw's behaviour, spec ch19 §8.3). Returns the two matrices.
    pub fn apply_update(&mut self) -> [Option<UvMatrix>; APPLIED_CHANNELS] {
        for m in self.uv.iter_mut().flatten() {
            *m = UvMatrix::IDENTITY;
        }
        let uv = &mut self.uv;
        for s in self.slots.iter_mut().flatten() {
            let i = s.interp.get_mut().unwrap_or_else(|e| e.into_inner());
            let Some(a) = uv_anim_of(i) else { continue };
            let map = a.node_to_channel_map();
            for (n, f) in i.frames().iter().enumerate().take(MAX_SLOTS) {
                let c = map[n] as usize;
                if let Some(Some(m)) = uv.get_mut(c) {
                    *m = f.to_matrix().mul(m);
                }
            }
        }
        self.uv
    }
}

/// The material's UV animation data, if it has any.
pub fn material_uv_anim(material: &Material) -> Option<&UvAnimMaterial> {
    crate::typed(&material.extension, UV_ANIM_PLUGIN_ID)
}

/// The material's UV animation data, mutable.
pub fn material_uv_anim_mut(material: &mut Material) -> Option<&mut UvAnimMaterial> {
    crate::typed_mut(&mut material.extension, UV_ANIM_PLUGIN_ID)
}

/// `RpMaterialSetUVAnim(material, anim, slot)` ([`UvAnimMaterial::set_uv_anim`]), creating the
/// material's extension data if needed.
pub fn material_set_uv_anim(
    material: &mut Material,
    anim: &Arc<UvAnim>,
    slot: usize,
) -> Result<()> {
    if material_uv_anim(material).is_none() {
        let mut d = UvAnimMaterial::default();
        d.set_uv_anim(anim, slot)?;
        material.extension.set(UV_ANIM_PLUGIN_ID, Box::new(d));
        return Ok(());
    }
    material_uv_anim_mut(material)
        .expect("checked above")
        .set_uv_anim(anim, slot)
}

/// `RpMaterialUVAnimExists(material)`.
pub fn material_uv_anim_exists(material: &Material) -> bool {
    material_uv_anim(material).is_some_and(|d| d.exists())
}

/// `RpMaterialUVAnimAddAnimTime(material, dt)` (nothing to do without UV animation data).
pub fn material_uv_anim_add_anim_time(material: &mut Material, dt: f32) -> Result<()> {
    match material_uv_anim_mut(material) {
        Some(d) => d.add_anim_time(dt),
        None => Ok(()),
    }
}

/// `RpMaterialUVAnimSubAnimTime(material, dt)`.
pub fn material_uv_anim_sub_anim_time(material: &mut Material, dt: f32) -> Result<()> {
    match material_uv_anim_mut(material) {
        Some(d) => d.sub_anim_time(dt),
        None => Ok(()),
    }
}

/// `RpMaterialUVAnimSetCurrentTime(material, t)`.
pub fn material_uv_anim_set_current_time(material: &mut Material, t: f32) -> Result<()> {
    match material_uv_anim_mut(material) {
        Some(d) => d.set_current_time(t),
        None => Ok(()),
    }
}

/// `RpMaterialUVAnimApplyUpdate(material)`: composes the channel matrices
/// ([`UvAnimMaterial::apply_update`]) and hands them to
/// `RpMatFXMaterialSetUVTransformMatrices` (a missing channel is NULL = identity). An error
/// when the material's MatFX effect has no UV-transform pass (R‑UV‑19: the effect must be
/// UVTRANSFORM or DUALUVTRANSFORM); the channel matrices are updated all the same.
pub fn material_uv_anim_apply_update(material: &mut Material) -> Result<()> {
    let [m0, m1] = match material_uv_anim_mut(material) {
        Some(d) => d.apply_update(),
        None => return Ok(()),
    };
    matfx::material_set_uv_transform_matrices(material, m0, m1)
}

/// The material stream callbacks of RpUVAnim (`UVAnimMaterialStreamRead`, `…Write`,
/// `…GetSize`).
///
/// Reading links each name to the current dictionary of the engine's UV schema; a name it
/// does not hold (or no dictionary) gets a private identity placeholder and a diagnostic
/// (R‑UV‑3). Reading fails — the chunk then stays raw — on a missing or short Struct, mask
/// bits past slot 7, bytes after the names, or a linked animation no interpolator can play.
pub struct UvAnimMaterialCodec;

impl UvAnimMaterialCodec {
    /// Reads the extension body.
    pub fn read_body(r: &mut Reader<'_>, ctx: &mut ReadCtx<'_>) -> Result<UvAnimMaterial> {
        let s = crate::expect_chunk(r, STRUCT, "UV anim extension")?;
        let mut sr = s.reader();
        let at = sr.offset();
        let mask = sr.u32()?;
        if mask >> MAX_SLOTS != 0 {
            return Err(Error::invalid(
                at,
                format!("UV anim slot mask 0x{mask:X} names slots past 7"),
            ));
        }
        let mut d = UvAnimMaterial {
            struct_id: s.library_id,
            ..UvAnimMaterial::default()
        };
        let schema = dict_schema(ctx.engine);
        for slot in 0..MAX_SLOTS {
            if mask & (1 << slot) == 0 {
                continue;
            }
            let at = sr.offset();
            let raw = sr.array::<NAME_SIZE>()?;
            let name = name_of(&raw);
            let anim = match schema.and_then(|s| s.find_in_current(&name)) {
                Some(a) => a,
                None => {
                    ctx.diag(
                        at,
                        format!("UV anim '{name}' not found in current UV anim dictionary"),
                    );
                    Arc::new(UvAnim::placeholder(&name))
                }
            };
            let mut s = UvAnimSlot::new(&anim)?;
            s.stream_name = Some(raw);
            d.slots[slot] = Some(Box::new(s));
        }
        if !sr.is_empty() {
            return Err(Error::invalid(
                sr.offset(),
                format!("{} bytes after the UV anim names", sr.remaining()),
            ));
        }
        d.make_consistent();
        Ok(d)
    }

    /// Writes the extension body; `false` (no chunk) when no slot is used.
    pub fn write_body(d: &UvAnimMaterial, w: &mut Writer) -> bool {
        if !d.exists() {
            return false;
        }
        let m = w.begin(STRUCT, d.struct_id);
        let mask = d.used_slots().fold(0u32, |m, (i, _)| m | (1 << i));
        w.u32(mask);
        for (_, s) in d.used_slots() {
            let g = s.interpolator();
            let bytes = match uv_anim_of(&g) {
                Some(a) => match s.stream_name {
                    Some(raw) if name_of(&raw) == a.name() => raw,
                    _ => a.custom().name,
                },
                None => name_bytes(""),
            };
            w.bytes(&bytes);
        }
        w.end(m);
        true
    }
}

impl StreamCodec<Material> for UvAnimMaterialCodec {
    fn read(
        &self,
        r: &mut Reader<'_>,
        _owner: &Material,
        ctx: &mut ReadCtx<'_>,
    ) -> Result<Box<dyn PluginData>> {
        Ok(Box::new(Self::read_body(r, ctx)?))
    }

    fn write(&self, data: &dyn PluginData, _owner: &Material, w: &mut Writer) -> Result<bool> {
        Ok(Self::write_body(downcast::<UvAnimMaterial>(data)?, w))
    }
}
