//! The atomic side of RpSkin: the skin pipeline type (`RpSkinAtomicSetType`,
//! `RpSkinAtomicGetType`, streamed in the right-to-render chunk, §4.6), the atomic ↔
//! hierarchy link (`RpSkinAtomicSetHAnimHierarchy`, not streamed), and CPU skinning of a
//! clump's atomic.

use rw_core::atomic::Atomic;
use rw_core::clump::Clump;
use rw_core::error::{Error, Result};
use rw_core::frame::FrameId;
use rw_core::geometry::Geometry;
use rw_core::plugin::ExtData;
use rw_core::types::V3d;
use rw_core::Engine;

use super::job::{BonePalette, SkinningJob};
use super::{geometry_get_skin, SkinType, MATFX_PLUGIN_ID, SKIN_PLUGIN_ID};
use crate::hanim::with_frame_hierarchy;

/// Which optional skin pipelines the engine can run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(crate) struct Support {
    pub matfx: bool,
    pub toon: bool,
}

impl Support {
    /// `SkinAtomicSetup`'s demotion: MATFX without RpMatFX and TOON without Toon become
    /// GENERIC, as does any unknown value.
    fn demote(self, raw: u32) -> SkinType {
        match SkinType::from_raw(raw) {
            Some(SkinType::MatFx) if self.matfx => SkinType::MatFx,
            Some(SkinType::Toon) if self.toon => SkinType::Toon,
            _ => SkinType::Generic,
        }
    }
}

/// The skin plugin's data on an atomic (its typed 0x116 extension entry): the pipeline type
/// and the hierarchy link, neither of which RenderWare streams with the atomic (the type
/// travels in the right-to-render chunk).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SkinAtomic {
    skin_type: Option<SkinType>,
    hierarchy: Option<FrameId>,
    legacy: Option<Vec<u8>>,
}

impl SkinAtomic {
    pub(crate) fn with_legacy(bytes: Vec<u8>) -> SkinAtomic {
        SkinAtomic {
            legacy: Some(bytes),
            ..SkinAtomic::default()
        }
    }

    /// The pipeline type set by the right-to-render chunk or `RpSkinAtomicSetType`
    /// (`RpSkinAtomicGetType` without the stream "always" rule).
    pub fn skin_type(&self) -> Option<SkinType> {
        self.skin_type
    }

    /// The frame carrying the atomic's hierarchy (`RpSkinAtomicGetHAnimHierarchy`).
    pub fn hierarchy(&self) -> Option<FrameId> {
        self.hierarchy
    }

    /// The payload of an old-style skin chunk on the atomic (what RW 3.7's `SkinAtomicRead`
    /// reads for compatibility), kept raw.
    pub fn legacy(&self) -> Option<&[u8]> {
        self.legacy.as_deref()
    }
}

/// Changes the atomic's skin data, creating it when absent.
fn update(atomic: &mut Atomic, f: impl FnOnce(&mut SkinAtomic)) {
    if let Some(d) = atomic.extension.get_mut::<SkinAtomic>() {
        f(d);
        return;
    }
    // Replacing a raw 0x116 entry would lose it: keep its bytes as the legacy payload.
    let mut d = SkinAtomic {
        legacy: atomic.extension.raw(SKIN_PLUGIN_ID).map(<[u8]>::to_vec),
        ..SkinAtomic::default()
    };
    f(&mut d);
    atomic.extension.set(SKIN_PLUGIN_ID, Box::new(d));
}

/// The right-to-render callback of the skin atomic plugin (`SkinAtomicSetup`).
pub(crate) fn on_rights(atomic: &mut Atomic, extra: u32, support: Support) {
    update(atomic, |d| d.skin_type = Some(support.demote(extra)));
}

/// `RpSkinAtomicSetHAnimHierarchy(atomic, hierarchy)`: links the atomic to the hierarchy
/// carried by `frame` (a frame of the atomic's clump, [`crate::hanim::frame_get_hierarchy`]),
/// or unlinks it. Not streamed: set it after loading. Several atomics may share one
/// hierarchy, and atomics sharing a geometry (and its skin) may each have their own.
pub fn atomic_set_hierarchy(atomic: &mut Atomic, frame: Option<FrameId>) {
    update(atomic, |d| d.hierarchy = frame);
}

/// `RpSkinAtomicGetHAnimHierarchy(atomic)`: the frame carrying the linked hierarchy.
pub fn atomic_get_hierarchy(atomic: &Atomic) -> Option<FrameId> {
    atomic.extension.get::<SkinAtomic>()?.hierarchy
}

/// `RpSkinAtomicSetType(atomic, type)`: installs the skin pipeline of `skin_type` (MATFX
/// without RpMatFX and TOON without Toon on `engine` are demoted to GENERIC) and records it in
/// the atomic's right-to-render chunk; [`SkinType::NotSkinned`] removes the skin pipeline.
/// Returns the type installed.
pub fn atomic_set_type(atomic: &mut Atomic, skin_type: SkinType, engine: &Engine) -> SkinType {
    if skin_type == SkinType::NotSkinned {
        update(atomic, |d| d.skin_type = Some(SkinType::NotSkinned));
        if atomic
            .pipeline()
            .is_some_and(|p| p.plugin_id == SKIN_PLUGIN_ID)
        {
            atomic.set_pipeline(0, 0);
        }
        return SkinType::NotSkinned;
    }
    let t = super::stream::engine_support(engine).demote(skin_type.raw());
    update(atomic, |d| d.skin_type = Some(t));
    atomic.set_pipeline(SKIN_PLUGIN_ID, t.raw());
    t
}

/// `RpSkinAtomicGetType(atomic)`: the type set by the atomic's right-to-render chunk or by
/// [`atomic_set_type`]. Otherwise — RenderWare's stream "always" callback, evaluated here on
/// demand — GENERIC if `geometry` (the atomic's) has a skin, or MATFX if in addition the
/// atomic carries MatFX data decoded by an attached RpMatFX; else
/// [`SkinType::NotSkinned`].
pub fn atomic_get_type(atomic: &Atomic, geometry: Option<&Geometry>) -> SkinType {
    if let Some(t) = atomic
        .extension
        .get::<SkinAtomic>()
        .and_then(|d| d.skin_type)
    {
        return t;
    }
    if geometry.is_none_or(|g| geometry_get_skin(g).is_none()) {
        return SkinType::NotSkinned;
    }
    let matfx = atomic
        .extension
        .entry(MATFX_PLUGIN_ID)
        .is_some_and(|e| matches!(e.data, ExtData::Typed(_)));
    if matfx {
        SkinType::MatFx
    } else {
        SkinType::Generic
    }
}

/// `RpSkinAtomicGetType` ([`atomic_get_type`]) for atomic `index` of a clump, with its
/// geometry.
pub fn clump_atomic_get_type(clump: &Clump, index: usize) -> SkinType {
    match clump.atomics.get(index) {
        Some(a) => atomic_get_type(a, clump.atomic_geometry(index)),
        None => SkinType::NotSkinned,
    }
}

/// Skinned positions and normals of an atomic, in the atomic's object space: what RpSkin's
/// generic pipeline hands to rendering (no RenderWare type of its own).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SkinnedVertices {
    /// One position per vertex.
    pub positions: Vec<V3d>,
    /// One normal per vertex (empty when the geometry has none).
    pub normals: Vec<V3d>,
}

/// The generic skin pipeline's CPU stage for atomic `index` of `clump`: skins the first
/// morph target's positions and normals with the atomic's skin (on its geometry) and linked
/// hierarchy ([`atomic_set_hierarchy`]), through [`BonePalette::for_hierarchy`] and
/// [`SkinningJob`]. The results are in the atomic's object space (its frame's LTM takes them
/// to world space).
///
/// Errors: no such atomic, no geometry or skin, no linked hierarchy (or the link names a
/// frame without one), the palette's errors, the job's errors. The skin pipeline type is not
/// required: this is the CPU computation, whatever draws the result.
pub fn clump_skin_atomic(clump: &mut Clump, index: usize) -> Result<SkinnedVertices> {
    let mut out = SkinnedVertices::default();
    clump_skin_atomic_into(clump, index, &mut out)?;
    Ok(out)
}

/// The generic skin pipeline's CPU stage ([`clump_skin_atomic`]) into existing buffers
/// (resized to the vertex count; normals left empty when the geometry has none).
pub fn clump_skin_atomic_into(
    clump: &mut Clump,
    index: usize,
    out: &mut SkinnedVertices,
) -> Result<()> {
    let Clump {
        frames,
        atomics,
        geometry_list,
        ..
    } = clump;
    let atomic = atomics
        .get(index)
        .ok_or_else(|| Error::usage(format!("no atomic {index}")))?;
    let geometry = match &atomic.inline_geometry {
        Some(g) => Some(g),
        None => usize::try_from(atomic.geometry)
            .ok()
            .and_then(|g| geometry_list.as_ref()?.geometries.get(g)),
    }
    .ok_or_else(|| Error::usage(format!("atomic {index} has no geometry")))?;
    let skin = geometry_get_skin(geometry)
        .ok_or_else(|| Error::usage(format!("the geometry of atomic {index} has no skin")))?;
    let hierarchy_frame = atomic_get_hierarchy(atomic).ok_or_else(|| {
        Error::usage(format!(
            "atomic {index} has no hierarchy (RpSkinAtomicSetHAnimHierarchy)"
        ))
    })?;
    let atomic_frame = FrameId(
        u32::try_from(atomic.frame)
            .map_err(|_| Error::usage(format!("atomic {index} has frame {}", atomic.frame)))?,
    );
    let palette = with_frame_hierarchy(frames, hierarchy_frame, |h, frames| {
        BonePalette::for_hierarchy(skin, h, frames, atomic_frame)
    })?;
    let target = geometry
        .morph_targets
        .first()
        .ok_or_else(|| Error::usage(format!("the geometry of atomic {index} has no vertices")))?;
    let n = target.vertices.len();
    out.positions.resize(n, V3d::ZERO);
    let has_normals = !target.normals.is_empty();
    out.normals
        .resize(if has_normals { n } else { 0 }, V3d::ZERO);
    SkinningJob {
        palette: &palette,
        weights: skin.vertex_bone_weights(),
        indices: skin.vertex_bone_indices(),
        positions: &target.vertices,
        normals: &target.normals,
        out_positions: &mut out.positions,
        out_normals: &mut out.normals,
    }
    .run()
}
