//! Morph targets as glTF morph targets, and their animation as a `weights` channel.
//!
//! The export takes a [`MeshMorph`] per geometry — a list of targets, each a name and
//! POSITION (and NORMAL) deltas relative to the exported base shape, plus an optional
//! [`WeightsAnimation`] — whatever its source. [`rpmorph`] builds one from RpMorph: the
//! base is morph target 0, glTF target `k − 1` is RenderWare target `k` minus target 0, and
//! the animation samples the interpolator chain. [`dmorph`] builds one from RpDMorph: its
//! targets already are deltas to the base (expanded from their runs), and a `.dma`
//! animation's contribution values are the weights.
//!
//! RpMorph's shape at fraction `f` of interpolator `S → E` is `T_S + (T_E − T_S)·f`
//! (R-MO-10) = `T_0 + (1 − f)·(T_S − T_0) + f·(T_E − T_0)`: weight `1 − f` on target `S` and
//! `f` on target `E` (target 0 has no weight: it is the base). The weights are linear in time
//! inside an interpolator, so keys at each interpolator's start and end reproduce the morph
//! exactly with glTF's LINEAR interpolation.

use gltf_json::animation::Property;
use gltf_json::Root;
use std::sync::Arc;

use rw_anim::dmorph::{self, DMorphAnimation};
use rw_anim::morph;
use rw_core::atomic::Interpolator;
use rw_core::geometry::Geometry;

use super::glb::BinBuffer;
use super::gltf_anim::{next_up, push_animation, push_channel};

/// One glTF morph target: deltas to add to the base mesh at weight 1.
#[derive(Debug, Clone, PartialEq)]
pub struct TargetDeltas {
    /// The target's name (the mesh's `extras.targetNames`, warnings and the summary).
    pub name: String,
    /// POSITION displacement per vertex.
    pub positions: Vec<[f32; 3]>,
    /// NORMAL displacement per vertex, if the source has normals.
    pub normals: Option<Vec<[f32; 3]>>,
}

/// A `weights` animation: at `times[i]` (seconds, strictly increasing) the targets have
/// `weights[i]` (one per target).
#[derive(Debug, Clone, PartialEq)]
pub struct WeightsAnimation {
    /// Key times.
    pub times: Vec<f32>,
    /// Weights per key, one per target.
    pub weights: Vec<Vec<f32>>,
}

/// The morph targets of one mesh and their animation.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshMorph {
    /// The targets, in glTF order.
    pub targets: Vec<TargetDeltas>,
    /// How the weights change over time, if the source says.
    pub animation: Option<WeightsAnimation>,
}

/// A vector as an array, non-finite components as 0.
fn finite(v: glam::Vec3) -> [f32; 3] {
    v.to_array().map(|x| if x.is_finite() { x } else { 0.0 })
}

/// The RpMorph targets of a geometry of two or more morph targets (`None` otherwise, or
/// when the targets' arrays disagree with target 0's): targets 1..N as deltas to target 0,
/// and the interpolators' animation ([`rpmorph_weights`]).
pub fn rpmorph(g: &Geometry) -> Option<MeshMorph> {
    let (base, rest) = g.morph_targets.split_first()?;
    if rest.is_empty() {
        return None;
    }
    let n = base.vertices.len();
    let mut targets = Vec::with_capacity(rest.len());
    for (k, t) in rest.iter().enumerate() {
        if t.vertices.len() != n {
            return None;
        }
        let positions = t
            .vertices
            .iter()
            .zip(&base.vertices)
            .map(|(v, b)| finite(*v - *b))
            .collect();
        let normals = (t.normals.len() == n && base.normals.len() == n).then(|| {
            t.normals
                .iter()
                .zip(&base.normals)
                .map(|(v, b)| finite(*v - *b))
                .collect()
        });
        targets.push(TargetDeltas {
            name: format!("morph target {}", k + 1),
            positions,
            normals,
        });
    }
    Some(MeshMorph {
        targets,
        animation: rpmorph_weights(g),
    })
}

/// The RpDMorph delta targets of a geometry as glTF morph targets, every target in
/// RenderWare order so that target `k`'s contribution value is glTF weight `k` (a removed
/// target, or one that morphs only normals, gets zero POSITION deltas). With `animation`
/// (a `.dma`), the weights are its contribution values sampled at every frame boundary of
/// one pass of its longest sequence (`RpDMorphAtomicAddAnimTime` from
/// `RpDMorphAtomicSetAnimation`): linear between boundaries, as glTF's LINEAR plays them.
/// `Ok(None)` for a geometry without delta targets.
pub fn dmorph(
    g: &Geometry,
    animation: Option<&Arc<DMorphAnimation>>,
) -> Result<Option<MeshMorph>, String> {
    let dense = dmorph::dense_deltas(g).map_err(|e| e.to_string())?;
    if dense.is_empty() {
        return Ok(None);
    }
    let n = usize::try_from(g.num_vertices).unwrap_or(0);
    let arrays =
        |v: Option<Vec<rw_core::types::V3d>>| v.map(|v| v.into_iter().map(finite).collect());
    let targets = dense
        .into_iter()
        .enumerate()
        .map(|(k, t)| TargetDeltas {
            name: t.name.unwrap_or_else(|| format!("delta target {k}")),
            positions: arrays(t.positions).unwrap_or_else(|| vec![[0.0; 3]; n]),
            normals: arrays(t.normals),
        })
        .collect::<Vec<_>>();
    let animation = match animation {
        None => None,
        Some(a) => dmorph_weights(a, targets.len())?,
    };
    Ok(Some(MeshMorph { targets, animation }))
}

/// The weights of `targets` delta targets played by a DMorph animation over one pass of its
/// longest sequence (`None` when no sequence has a positive length).
fn dmorph_weights(
    a: &Arc<DMorphAnimation>,
    targets: usize,
) -> Result<Option<WeightsAnimation>, String> {
    let end = (0..a.num_dmorph_targets())
        .filter_map(|t| dmorph::sequence_duration(a, t))
        .fold(0.0f32, f32::max);
    if !(end.is_finite() && end > 0.0) {
        return Ok(None);
    }
    let times = dmorph::boundary_times(a, end).map_err(|e| e.to_string())?;
    let weights = dmorph::sample_weights(a, targets, &times).map_err(|e| e.to_string())?;
    Ok(Some(WeightsAnimation { times, weights }))
}

/// The weights of `targets` glTF targets (RenderWare targets 1..) for the RpMorph blend of
/// targets `s` → `e` at fraction `f`.
fn blend_weights(targets: usize, s: usize, e: usize, f: f32) -> Vec<f32> {
    let mut w = vec![0.0; targets];
    if s == e {
        if let Some(x) = s.checked_sub(1).and_then(|i| w.get_mut(i)) {
            *x = 1.0;
        }
        return w;
    }
    if let Some(x) = s.checked_sub(1).and_then(|i| w.get_mut(i)) {
        *x += 1.0 - f;
    }
    if let Some(x) = e.checked_sub(1).and_then(|i| w.get_mut(i)) {
        *x += f;
    }
    w
}

/// The weights animation of a geometry's RpMorph interpolators as the default callback
/// plays them from interpolator 0 (R-MO-7, R-MO-8): a key at the start and at the end of
/// each interpolator along the `next` chain, until the chain comes back to an interpolator
/// already played (one pass of its loop). A key where one interpolator's end shape differs
/// from the next one's start (a jump) gets the next representable time. Targets past the
/// geometry's are target 0 (R-MO-10). `None` without interpolators.
pub fn rpmorph_weights(g: &Geometry) -> Option<WeightsAnimation> {
    let m = morph::geometry_morph(g)?;
    let interps = m.interpolators();
    let targets = g.morph_targets.len().checked_sub(1)?;
    if interps.is_empty() || targets == 0 {
        return None;
    }
    let mut times: Vec<f32> = Vec::new();
    let mut weights: Vec<Vec<f32>> = Vec::new();
    let mut push = |t: f64, w: Vec<f32>, times: &mut Vec<f32>| {
        let mut t = t as f32;
        if let Some(&last) = times.last() {
            if weights.last() == Some(&w) && t <= last {
                return; // the same shape at the same time: one key
            }
            if t <= last {
                t = next_up(last);
            }
        }
        times.push(t);
        weights.push(w);
    };
    let mut visited = vec![false; interps.len()];
    let mut cur = 0usize;
    let mut time = 0.0f64;
    while let Some(false) = visited.get(cur).copied() {
        visited[cur] = true;
        let ip = interps[cur];
        let core = Interpolator {
            start_morph_target: ip.start_morph_target,
            end_morph_target: ip.end_morph_target,
            ..Interpolator::default()
        };
        let (s, e) = g.interpolation_targets(&core)?;
        push(time, blend_weights(targets, s, e, 0.0), &mut times);
        time += f64::from(ip.time);
        push(time, blend_weights(targets, s, e, 1.0), &mut times);
        cur = ip.next;
    }
    Some(WeightsAnimation { times, weights })
}

/// Adds the glTF animation `name` with one `weights` channel per `(node, animation)`: the
/// node's mesh has as many targets as each key has weights. Returns the number of channels.
pub fn add_weights_animation(
    root: &mut Root,
    bin: &mut BinBuffer,
    name: &str,
    channels_of: &[(u32, &WeightsAnimation)],
) -> usize {
    let mut channels = Vec::new();
    let mut samplers = Vec::new();
    for &(node, anim) in channels_of {
        if anim.times.is_empty() || anim.times.len() != anim.weights.len() {
            continue;
        }
        let times: Vec<[f32; 1]> = anim.times.iter().map(|&t| [t]).collect();
        let values: Vec<[f32; 1]> = anim.weights.iter().flatten().map(|&w| [w]).collect();
        let input = bin.floats(root, &times, true, None);
        let output = bin.floats(root, &values, false, None);
        let path = Property::MorphTargetWeights;
        push_channel(&mut samplers, &mut channels, input, output, node, path);
    }
    push_animation(root, name, channels, samplers)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rw_core::geometry::{flags, MorphTarget};
    use rw_core::types::{Sphere, V3d};

    /// A one-vertex geometry of `n` targets (vertex of target k at (k, 0, 0)).
    fn geometry(n: usize) -> Geometry {
        let mut g = Geometry::new(1, 0, flags::POSITIONS).unwrap();
        g.morph_targets = (0..n)
            .map(|k| MorphTarget {
                bounding_sphere: Sphere::default(),
                has_vertices: 1,
                has_normals: 0,
                vertices: vec![V3d::new(k as f32, 0.0, 0.0)],
                normals: Vec::new(),
            })
            .collect();
        g
    }

    /// Targets 1..N as deltas to target 0; one target or none: nothing to export.
    #[test]
    fn rpmorph_targets_are_deltas_to_target_0() {
        let mut g = geometry(3);
        g.morph_targets[0].vertices[0] = V3d::new(1.0, 1.0, 1.0);
        let m = rpmorph(&g).unwrap();
        assert_eq!(m.targets.len(), 2);
        assert_eq!(m.targets[0].positions, [[0.0, -1.0, -1.0]]);
        assert_eq!(m.targets[1].positions, [[1.0, -1.0, -1.0]]);
        assert_eq!(m.targets[0].normals, None);
        assert_eq!(m.animation, None, "no interpolators, no animation");
        assert!(rpmorph(&geometry(1)).is_none());
    }

    /// One pass of the `next` chain from interpolator 0, stopping at the first interpolator
    /// played twice (0 → 1 → 2 → 1 stops before the second 1); a self-looping single
    /// interpolator gives two keys; an index past the targets gives target 0 (no weight).
    #[test]
    fn rpmorph_weights_follow_the_chain_once() {
        let mut g = geometry(4);
        morph::geometry_create_interpolators(&mut g, 3).unwrap();
        morph::geometry_set_interpolator(&mut g, 0, 0, 1, 1.0).unwrap();
        morph::geometry_set_interpolator(&mut g, 1, 1, 2, 0.5).unwrap();
        morph::geometry_set_interpolator(&mut g, 2, 2, 3, 0.25).unwrap();
        morph::geometry_set_next_interpolator(&mut g, 2, 1).unwrap();
        let a = rpmorph_weights(&g).unwrap();
        assert_eq!(a.times, [0.0, 1.0, 1.5, 1.75]);
        assert_eq!(
            a.weights,
            [
                vec![0.0, 0.0, 0.0],
                vec![1.0, 0.0, 0.0],
                vec![0.0, 1.0, 0.0],
                vec![0.0, 0.0, 1.0]
            ]
        );

        let mut one = geometry(2);
        morph::geometry_create_interpolators(&mut one, 1).unwrap();
        morph::geometry_set_interpolator(&mut one, 0, 1, 0, 2.0).unwrap();
        let a = rpmorph_weights(&one).unwrap();
        assert_eq!(a.times, [0.0, 2.0]);
        assert_eq!(a.weights, [vec![1.0], vec![0.0]]);

        // A streamed target past the geometry's (kept on read) shows target 0.
        let mut far = geometry(2);
        let bad = morph::MorphInterpolator {
            end_morph_target: 9,
            time: 1.0,
            ..morph::MorphInterpolator::ZERO
        };
        let m = morph::MorphGeometry::from_interpolators(vec![bad], 10).unwrap();
        far.extension.set(morph::MORPH_PLUGIN_ID, Box::new(m));
        let a = rpmorph_weights(&far).unwrap();
        assert_eq!(a.weights, [vec![0.0], vec![0.0]]);
        assert_eq!(a.times, [0.0, 1.0]);
    }

    /// R-MO-10 as weights: S → E at f puts 1 − f on S and f on E; target 0 is the base (no
    /// weight); S = E puts 1 on S.
    #[test]
    fn blend_weights_follow_r_mo_10() {
        assert_eq!(blend_weights(3, 1, 2, 0.25), [0.75, 0.25, 0.0]);
        assert_eq!(blend_weights(3, 0, 3, 0.5), [0.0, 0.0, 0.5]);
        assert_eq!(blend_weights(3, 2, 0, 0.5), [0.0, 0.5, 0.0]);
        assert_eq!(blend_weights(3, 2, 2, 0.5), [0.0, 1.0, 0.0]);
        assert_eq!(blend_weights(3, 0, 0, 0.5), [0.0; 3]);
    }
}
