//! The geometry side of RpDMorph (`rpDMorphGeometryData`, the 0x122 extension): the delta
//! targets of a base geometry and the contribution values already applied to its vertices,
//! and the `RpDMorphGeometry…` API.

use rw_core::error::{Error, Result};
use rw_core::geometry::{flags as g, Geometry};
use rw_core::types::RwMatrix;

use super::target::{DMorphTarget, TargetArrays};
use super::DMORPH_PLUGIN_ID;

/// `rpDMorphGeometryData`: the delta targets of a geometry and `currValues`, the contribution
/// of each target already baked into the base vertices (per geometry, R-DM-14; not streamed).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DMorphGeometry {
    pub(crate) targets: Vec<DMorphTarget>,
    pub(crate) curr_values: Vec<f32>,
}

impl DMorphGeometry {
    /// `RpDMorphGeometryCreateDMorphTargets` on its own: `n` empty targets, `currValues` zero.
    pub fn with_targets(n: usize) -> DMorphGeometry {
        DMorphGeometry {
            targets: vec![DMorphTarget::default(); n],
            curr_values: vec![0.0; n],
        }
    }

    /// The targets, in index order.
    pub fn targets(&self) -> &[DMorphTarget] {
        &self.targets
    }

    /// `currValues`: the contribution of each target already applied to the base.
    pub fn applied_values(&self) -> &[f32] {
        &self.curr_values
    }

    /// Whether any target's contribution is baked into the base (`currValues ≠ 0`): writing
    /// the geometry now saves the morphed base (R-DM-25, §8 item 32 c) — worth a warning.
    pub fn has_applied_values(&self) -> bool {
        self.curr_values.iter().any(|&v| v != 0.0)
    }

    /// The streamed size of the extension (§4.6): `4 + Σ target sizes`.
    pub fn stream_size(&self) -> usize {
        4 + self
            .targets
            .iter()
            .map(DMorphTarget::stream_size)
            .sum::<usize>()
    }
}

/// The DMorph data of a geometry, `None` when it has none (never created, destroyed, or a
/// 0x122 chunk that did not decode and stays raw).
pub fn geometry_dmorph(geometry: &Geometry) -> Option<&DMorphGeometry> {
    geometry.extension.get::<DMorphGeometry>()
}

pub(crate) fn geometry_dmorph_mut(geometry: &mut Geometry) -> Option<&mut DMorphGeometry> {
    geometry.extension.get_mut::<DMorphGeometry>()
}

fn require_mut<'a>(geometry: &'a mut Geometry, what: &str) -> Result<&'a mut DMorphGeometry> {
    geometry_dmorph_mut(geometry).ok_or_else(|| {
        Error::usage(format!(
            "{what}: the geometry has no DMorph targets (RpDMorphGeometryCreateDMorphTargets first)"
        ))
    })
}

/// `RpDMorphGeometryCreateDMorphTargets(geometry, number)`: space for `number` (> 0) empty
/// targets and zeroed `currValues` (R-DM-3). An error if the geometry already has them (destroy
/// them first) or carries an undecoded 0x122 chunk.
pub fn geometry_create_dmorph_targets(geometry: &mut Geometry, number: usize) -> Result<()> {
    if number == 0 {
        return Err(Error::usage(
            "RpDMorphGeometryCreateDMorphTargets: number must be > 0",
        ));
    }
    if geometry.extension.entry(DMORPH_PLUGIN_ID).is_some() {
        return Err(Error::usage(
            "RpDMorphGeometryCreateDMorphTargets: the geometry already has DMorph targets",
        ));
    }
    geometry.extension.set(
        DMORPH_PLUGIN_ID,
        Box::new(DMorphGeometry::with_targets(number)),
    );
    Ok(())
}

/// `RpDMorphGeometryDestroyDMorphTargets`: removes every target and the extension, returning
/// the geometry to its pre-Create state. Influence already applied stays in the base.
pub fn geometry_destroy_dmorph_targets(geometry: &mut Geometry) -> Result<()> {
    if geometry_dmorph(geometry).is_none() {
        return Err(Error::usage(
            "RpDMorphGeometryDestroyDMorphTargets: the geometry has no DMorph targets",
        ));
    }
    geometry.extension.remove(DMORPH_PLUGIN_ID);
    Ok(())
}

/// `RpDMorphGeometryAddDMorphTarget(geometry, index, vertices, normals, preLightColors,
/// texCoords, flags)`: builds target `index` from the absolute arrays in `target` against
/// the geometry's current base (morph target 0, prelight colours, texture set 0) —
/// see [`DMorphTarget::from_arrays`]. `flags` must be a subset of the geometry's flags, with
/// POSITIONS counted as always present (streamed geometries often omit it, §8 item 35); the
/// name of a previous target at `index` is dropped.
pub fn geometry_add_dmorph_target(
    geometry: &mut Geometry,
    index: usize,
    target: TargetArrays<'_>,
    flags: u32,
) -> Result<()> {
    let n = require_mut(geometry, "RpDMorphGeometryAddDMorphTarget")?
        .targets
        .len();
    if index >= n {
        return Err(Error::usage(format!(
            "RpDMorphGeometryAddDMorphTarget: index {index} of {n} targets"
        )));
    }
    let mut have = (geometry.format & 0xFF) | g::POSITIONS;
    if geometry.format & g::TEXTURED2 != 0 || !geometry.tex_coords.is_empty() {
        have |= g::TEXTURED;
    }
    if flags & !have != 0 {
        return Err(Error::usage(format!(
            "RpDMorphGeometryAddDMorphTarget: flags 0x{flags:X} not all in the geometry's \
             0x{have:X}"
        )));
    }
    let nv = geometry.num_vertices.max(0) as usize;
    let mt = geometry.morph_targets.first().ok_or_else(|| {
        Error::usage("RpDMorphGeometryAddDMorphTarget: the geometry has no morph target")
    })?;
    let base = TargetArrays {
        vertices: Some(&mt.vertices),
        normals: (!mt.normals.is_empty()).then_some(&mt.normals[..]),
        prelit: geometry.prelit.as_deref(),
        tex_coords: geometry.tex_coords.first().map(|v| &v[..]),
    };
    let t = DMorphTarget::from_arrays(nv, base, target, flags, mt.bounding_sphere)?;
    let d = require_mut(geometry, "RpDMorphGeometryAddDMorphTarget")?;
    d.targets[index] = t;
    Ok(())
}

/// `RpDMorphGeometryRemoveDMorphTarget(geometry, index)`: empties the target so the slot can be
/// reused. Influence already applied stays in the base (R-DM-15) and `currValues[index]` keeps
/// its value (§8 item 32 d).
pub fn geometry_remove_dmorph_target(geometry: &mut Geometry, index: usize) -> Result<()> {
    let d = require_mut(geometry, "RpDMorphGeometryRemoveDMorphTarget")?;
    let n = d.targets.len();
    let t = d.targets.get_mut(index).ok_or_else(|| {
        Error::usage(format!(
            "RpDMorphGeometryRemoveDMorphTarget: index {index} of {n} targets"
        ))
    })?;
    *t = DMorphTarget::default();
    Ok(())
}

/// `RpDMorphGeometryGetDMorphTarget(geometry, index)`.
pub fn geometry_get_dmorph_target(geometry: &Geometry, index: usize) -> Option<&DMorphTarget> {
    geometry_dmorph(geometry)?.targets.get(index)
}

/// `RpDMorphGeometryGetDMorphTarget` for changing the target (`RpDMorphTargetSetName`).
pub fn geometry_get_dmorph_target_mut(
    geometry: &mut Geometry,
    index: usize,
) -> Option<&mut DMorphTarget> {
    geometry_dmorph_mut(geometry)?.targets.get_mut(index)
}

/// `RpDMorphGeometryGetNumDMorphTargets`: the count given to Create, 0 without DMorph data.
pub fn geometry_get_num_dmorph_targets(geometry: &Geometry) -> usize {
    geometry_dmorph(geometry).map_or(0, |d| d.targets.len())
}

/// `RpDMorphGeometryTransformDMorphTargets(geometry, matrix)`: transforms every target's
/// position and normal deltas by the matrix as vectors (no translation); spheres and the base
/// are untouched (R-DM-16). Use with `RpGeometryTransform`.
pub fn geometry_transform_dmorph_targets(geometry: &mut Geometry, matrix: &RwMatrix) -> Result<()> {
    let d = require_mut(geometry, "RpDMorphGeometryTransformDMorphTargets")?;
    for t in &mut d.targets {
        t.transform(matrix);
    }
    Ok(())
}

/// The geometry side of the DMorph render callback (R-DM-12): applies `values` (one per
/// target; missing ones count as 0) to the base — morph target 0's vertices and normals, the
/// prelight colours and texture set 0 — in place, by the difference to the geometry's applied
/// values (`currValues`), which then become `values`. Returns the number of vertex updates
/// ([`apply_delta_targets`](super::apply_delta_targets)).
pub fn geometry_apply_dmorph_values(geometry: &mut Geometry, values: &[f32]) -> Result<usize> {
    let Geometry {
        extension,
        morph_targets,
        prelit,
        tex_coords,
        ..
    } = geometry;
    let d = extension
        .get_mut::<DMorphGeometry>()
        .ok_or_else(|| Error::usage("DMorph apply: the geometry has no DMorph targets"))?;
    let mt = morph_targets
        .first_mut()
        .ok_or_else(|| Error::usage("DMorph apply: the geometry has no morph target"))?;
    let mut out = super::apply::DeltaBuffers {
        positions: &mut mt.vertices,
        normals: &mut mt.normals,
        prelit: prelit.as_deref_mut().unwrap_or(&mut []),
        tex_coords: tex_coords.first_mut().map_or(&mut [][..], |v| &mut v[..]),
    };
    let DMorphGeometry {
        targets,
        curr_values,
    } = d;
    super::apply::apply_delta_targets(targets, curr_values, values, &mut out)
}

/// Whether the geometry carries both an RpMorph (0x105) and an RpDMorph (0x122) extension:
/// the two are mutually exclusive (§8 item 43); such a geometry deserves a warning.
pub fn geometry_has_morph_conflict(geometry: &Geometry) -> bool {
    const MORPH_PLUGIN_ID: u32 = 0x105;
    geometry.extension.entry(MORPH_PLUGIN_ID).is_some()
        && geometry.extension.entry(DMORPH_PLUGIN_ID).is_some()
}
