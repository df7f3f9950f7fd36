//! Delta targets and DMorph animations in the dense form exporters want (glTF morph targets
//! and their weight animation): full-length POSITION/NORMAL delta arrays expanded from the RLE,
//! and per-target weights sampled at given times.

use std::sync::Arc;

use rw_core::error::{Error, Result};
use rw_core::geometry::{flags as g, Geometry};
use rw_core::types::V3d;

use super::anim::DMorphAnimation;
use super::geometry::geometry_dmorph;
use super::interp::DMorphInterpolator;
use super::target::DMorphTarget;

/// One delta target expanded to one entry per vertex of the base (zero where the target does
/// not touch the vertex): a glTF morph target's POSITION and NORMAL accessors.
#[derive(Debug, Clone, PartialEq)]
pub struct DenseTarget {
    /// `RpDMorphTargetGetName`.
    pub name: Option<String>,
    /// Position deltas, `None` when the target does not morph positions.
    pub positions: Option<Vec<V3d>>,
    /// Normal deltas, `None` when the target does not morph normals.
    pub normals: Option<Vec<V3d>>,
}

fn expand(t: &DMorphTarget, deltas: &[V3d], num_vertices: usize) -> Result<Vec<V3d>> {
    let mut out = vec![V3d::ZERO; num_vertices];
    for s in t.spans() {
        let (v0, d0, n) = (
            s.first_vertex as usize,
            s.first_data as usize,
            s.count as usize,
        );
        let (Some(dst), Some(src)) = (out.get_mut(v0..v0 + n), deltas.get(d0..d0 + n)) else {
            return Err(Error::usage(format!(
                "DMorph target: span {v0}+{n} past {num_vertices} vertices or {} deltas",
                deltas.len()
            )));
        };
        dst.copy_from_slice(src);
    }
    Ok(out)
}

impl DenseTarget {
    /// Expands one target against a base of `num_vertices` vertices.
    pub fn from_target(t: &DMorphTarget, num_vertices: usize) -> Result<DenseTarget> {
        Ok(DenseTarget {
            name: t.name(),
            positions: if t.flags() & g::POSITIONS != 0 {
                Some(expand(t, t.vertex_deltas(), num_vertices)?)
            } else {
                None
            },
            normals: if t.flags() & g::NORMALS != 0 {
                Some(expand(t, t.normal_deltas(), num_vertices)?)
            } else {
                None
            },
        })
    }
}

/// The delta targets of a geometry, each expanded to full-length POSITION and NORMAL delta
/// arrays (in target order; empty when the geometry has no DMorph data). Removed targets come
/// out with no arrays.
pub fn dense_deltas(geometry: &Geometry) -> Result<Vec<DenseTarget>> {
    let nv = geometry.num_vertices.max(0) as usize;
    match geometry_dmorph(geometry) {
        None => Ok(Vec::new()),
        Some(d) => d
            .targets()
            .iter()
            .map(|t| DenseTarget::from_target(t, nv))
            .collect(),
    }
}

/// The weights of `num_targets` targets played by `animation` at each of `times` (seconds from
/// the start): for each time, SetAnimation then AddTime(t), the one way RpDMorph reaches an
/// absolute time (R-DM-20). Returns one row of `num_targets` values per time. Times must be
/// finite and ≥ 0.
pub fn sample_weights(
    animation: &Arc<DMorphAnimation>,
    num_targets: usize,
    times: &[f32],
) -> Result<Vec<Vec<f32>>> {
    times
        .iter()
        .map(|&t| {
            let mut values = vec![0.0; num_targets];
            let mut interp = DMorphInterpolator::new(Arc::clone(animation), &mut values);
            interp.add_time(t, &mut values)?;
            Ok(values)
        })
        .collect()
}
