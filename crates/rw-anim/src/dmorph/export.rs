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

/// The most boundary times [`boundary_times`] returns.
pub const MAX_BOUNDARY_TIMES: usize = 1 << 20;

/// The time one pass of a target's sequence takes: from frame 0, following `next`, until the
/// sequence comes back to frame 0 (a cycle: the period of the target's weight) or ends in
/// NULLFRAME. `None` for an absent sequence or one that cycles without returning to frame 0
/// (then the time to first reach the cycle plus one turn of it is not a period).
pub fn sequence_duration(animation: &DMorphAnimation, target: usize) -> Option<f32> {
    let frames = animation.frames(target);
    let mut f = 0usize;
    let mut sum = 0.0f32;
    for _ in 0..frames.len() {
        let fr = frames.get(f)?;
        sum += fr.duration;
        match fr.next_frame {
            super::NULL_FRAME | 0 => return Some(sum),
            n => f = n as usize,
        }
    }
    None
}

/// Every time in `0..=end` at which some target of `animation` crosses a frame boundary
/// (played from SetAnimation), plus 0 and `end`, sorted without duplicates. The weights are
/// linear between these times, so sampling them there ([`sample_weights`]) and interpolating
/// linearly (glTF `LINEAR`) reproduces the animation exactly, up to the steps where a frame's
/// end value differs from its successor's start value. `end` must be finite and ≥ 0; more
/// than [`MAX_BOUNDARY_TIMES`] times is an error.
pub fn boundary_times(animation: &DMorphAnimation, end: f32) -> Result<Vec<f32>> {
    if !(end.is_finite() && end >= 0.0) {
        return Err(Error::usage(format!(
            "boundary times: end {end} (must be finite and ≥ 0)"
        )));
    }
    let mut out = vec![0.0, end];
    for target in 0..animation.num_dmorph_targets() {
        let frames = animation.frames(target);
        let mut f = 0usize;
        let mut t = 0.0f64;
        while let Some(fr) = frames.get(f) {
            t += f64::from(fr.duration);
            if t >= f64::from(end) {
                break;
            }
            out.push(t as f32);
            if out.len() > MAX_BOUNDARY_TIMES {
                return Err(Error::usage(format!(
                    "boundary times: more than {MAX_BOUNDARY_TIMES} up to {end} s"
                )));
            }
            if fr.next_frame == super::NULL_FRAME {
                break;
            }
            f = fr.next_frame as usize;
        }
    }
    out.sort_by(f32::total_cmp);
    out.dedup();
    Ok(out)
}
