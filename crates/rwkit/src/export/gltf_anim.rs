//! `.anm` animations as glTF animations: each hierarchy node's keyframes (standard or
//! compressed scheme, decoded) become a rotation and a translation sampler (LINEAR, times in
//! seconds) targeting the node's glTF joint.
//!
//! RtAnim keeps the keyframes of all nodes in one array (§17.3.3): entries `0..N` are each
//! node's first keyframe, and every later keyframe links to the previous keyframe of its node,
//! so a node's track is its chain of keyframes, which is also their array order.

use std::path::Path;

use glam::{Quat, Vec3};
use gltf_json as json;
use json::animation::{Channel, Interpolation, Property, Sampler, Target};
use json::validation::Checked::Valid;
use json::{Index, Root};
use rw_anim::anim::order::key_nodes;
use rw_anim::anim::AnyAnimation;
use rw_anim::cmpkey::CmpKeyScheme;
use rw_anim::stdkey::StdKeyScheme;

use super::glb::BinBuffer;

/// One decoded keyframe of a node: time in seconds, rotation, translation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackKey {
    /// `RtAnimKeyFrameHeader` `time`.
    pub time: f32,
    /// The rotation (`RtQuat`, x, y, z, w).
    pub rotation: Quat,
    /// The translation.
    pub translation: Vec3,
}

/// Reads an `.anm` and splits its keyframes into one track per node of a hierarchy of
/// `num_nodes` nodes. Errors: an unreadable file, a scheme other than the standard (1) and
/// compressed (2) ones, a node count other than `num_nodes`, a broken keyframe layout.
pub fn read_tracks(path: &Path, num_nodes: usize) -> Result<Vec<Vec<TrackKey>>, String> {
    let name = path.display();
    let bytes = std::fs::read(path).map_err(|e| format!("{name}: {e}"))?;
    let anim = crate::anim::registry()?
        .read_anm(&bytes)
        .map_err(|e| format!("{name}: {e}"))?;
    tracks(&anim, num_nodes).map_err(|e| format!("{name}: {e}"))
}

/// [`read_tracks`] for an animation already read.
pub fn tracks(anim: &AnyAnimation, num_nodes: usize) -> Result<Vec<Vec<TrackKey>>, String> {
    let n = anim
        .num_nodes()
        .ok_or("the keyframe links are broken (no node count)")?;
    if n != num_nodes {
        return Err(format!(
            "the animation has {n} nodes but the clump's hierarchy has {num_nodes} \
             (sub-hierarchy animations are not exported)"
        ));
    }
    anim.validate(n).map_err(|e| e.to_string())?;
    let keys: Vec<(Option<u32>, TrackKey)> = if let Some(a) = anim.downcast_ref::<StdKeyScheme>() {
        key_nodes(&a.frames, n)
            .into_iter()
            .zip(&a.frames)
            .map(|(node, k)| {
                let key = TrackKey {
                    time: k.time,
                    rotation: k.data.q,
                    translation: k.data.t,
                };
                (node, key)
            })
            .collect()
    } else if let Some(a) = anim.downcast_ref::<CmpKeyScheme>() {
        key_nodes(&a.frames, n)
            .into_iter()
            .zip(&a.frames)
            .map(|(node, k)| {
                let key = TrackKey {
                    time: k.time,
                    rotation: k.data.rotation(),
                    translation: k.data.translation(&a.custom),
                };
                (node, key)
            })
            .collect()
    } else {
        return Err(format!(
            "keyframe scheme {} is neither standard (1) nor compressed (2)",
            anim.type_id()
        ));
    };
    let mut out = vec![Vec::new(); n];
    for (node, key) in keys {
        // The layout was validated, so every keyframe has a node.
        if let Some(track) = node.and_then(|i| out.get_mut(i as usize)) {
            track.push(key);
        }
    }
    Ok(out)
}

/// Makes a track acceptable to glTF: times at least 0 and strictly increasing (a keyframe at
/// the time of its predecessor — a jump in RenderWare — moves to the next representable
/// time), non-finite values replaced by their predecessor's (or the identity), rotations
/// normalised and sign-flipped so that consecutive ones have a non-negative dot product (the
/// shorter arc RenderWare's slerp takes, whatever the viewer's slerp does).
pub fn sanitize(track: &[TrackKey]) -> Vec<TrackKey> {
    let mut out: Vec<TrackKey> = Vec::with_capacity(track.len());
    for k in track {
        let prev = out.last().copied();
        let mut time = if k.time.is_finite() {
            k.time.max(0.0)
        } else {
            0.0
        };
        if let Some(p) = prev {
            if time <= p.time {
                time = next_up(p.time);
            }
        }
        // In f64: the squared length of finite components can overflow an f32.
        let q = k.rotation.to_array().map(f64::from);
        let len = q.iter().map(|c| c * c).sum::<f64>().sqrt();
        let mut rotation = if len.is_finite() && len > 1e-6 {
            let [x, y, z, w] = q.map(|c| (c / len) as f32);
            Quat::from_xyzw(x, y, z, w)
        } else {
            prev.map_or(Quat::IDENTITY, |p| p.rotation)
        };
        if let Some(p) = prev {
            if p.rotation.dot(rotation) < 0.0 {
                rotation = -rotation;
            }
        }
        let translation = if k.translation.is_finite() {
            k.translation
        } else {
            prev.map_or(Vec3::ZERO, |p| p.translation)
        };
        out.push(TrackKey {
            time,
            rotation,
            translation,
        });
    }
    out
}

/// The smallest `f32` greater than `t` (for finite `t ≥ 0`).
pub(crate) fn next_up(t: f32) -> f32 {
    if t.is_finite() && t >= 0.0 {
        f32::from_bits(t.to_bits() + 1)
    } else {
        t
    }
}

/// Adds a glTF animation named `name` with a rotation and a translation channel per track;
/// `targets[i]` is the glTF node of track `i`. Returns the number of channels.
pub fn add_animation(
    root: &mut Root,
    bin: &mut BinBuffer,
    name: &str,
    tracks: &[Vec<TrackKey>],
    targets: &[u32],
) -> usize {
    let mut channels = Vec::new();
    let mut samplers = Vec::new();
    for (track, &node) in tracks.iter().zip(targets) {
        let track = sanitize(track);
        if track.is_empty() {
            continue;
        }
        let times: Vec<[f32; 1]> = track.iter().map(|k| [k.time]).collect();
        let rotations: Vec<[f32; 4]> = track.iter().map(|k| k.rotation.to_array()).collect();
        let translations: Vec<[f32; 3]> = track.iter().map(|k| k.translation.to_array()).collect();
        let input = bin.floats(root, &times, true, None);
        for (output, path) in [
            (
                bin.floats(root, &rotations, false, None),
                Property::Rotation,
            ),
            (
                bin.floats(root, &translations, false, None),
                Property::Translation,
            ),
        ] {
            push_channel(&mut samplers, &mut channels, input, output, node, path);
        }
    }
    push_animation(root, name, channels, samplers)
}

/// Adds a LINEAR sampler from `input` (times) to `output` and a channel driving `path` of
/// glTF node `node` with it.
pub(crate) fn push_channel(
    samplers: &mut Vec<Sampler>,
    channels: &mut Vec<Channel>,
    input: Index<json::Accessor>,
    output: Index<json::Accessor>,
    node: u32,
    path: Property,
) {
    let sampler = Index::new(samplers.len() as u32);
    samplers.push(Sampler {
        extensions: None,
        extras: Default::default(),
        input,
        interpolation: Valid(Interpolation::Linear),
        output,
    });
    channels.push(Channel {
        sampler,
        target: Target {
            extensions: None,
            extras: Default::default(),
            node: Index::new(node),
            path: Valid(path),
        },
        extensions: None,
        extras: Default::default(),
    });
}

/// Adds the animation `name` of `channels` (none when empty); returns the channel count.
pub(crate) fn push_animation(
    root: &mut Root,
    name: &str,
    channels: Vec<Channel>,
    samplers: Vec<Sampler>,
) -> usize {
    let count = channels.len();
    if count > 0 {
        root.push(json::Animation {
            extensions: None,
            extras: Default::default(),
            channels,
            name: Some(name.to_string()),
            samplers,
        });
    }
    count
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key(time: f32, rotation: Quat) -> TrackKey {
        TrackKey {
            time,
            rotation,
            translation: Vec3::ZERO,
        }
    }

    #[test]
    fn sanitize_orders_times_and_flips_rotations() {
        let q = Quat::from_rotation_y(0.5);
        let t = sanitize(&[
            key(-1.0, q * 2.0),
            key(0.0, -q),
            key(0.0, Quat::from_xyzw(0.0, 0.0, 0.0, 0.0)),
            key(f32::NAN, q),
            key(2.0, Quat::from_xyzw(3e38, 3e38, 0.0, 0.0)),
        ]);
        let h = std::f32::consts::FRAC_1_SQRT_2;
        assert!((t[4].rotation - Quat::from_xyzw(h, h, 0.0, 0.0)).length() < 1e-6);
        assert_eq!(t[0].time, 0.0);
        assert!(t.windows(2).all(|w| w[0].time < w[1].time));
        assert!((t[0].rotation.length() - 1.0).abs() < 1e-6);
        assert!(t
            .windows(2)
            .all(|w| w[0].rotation.dot(w[1].rotation) >= 0.0));
        assert_eq!(t[2].rotation, t[1].rotation);
    }
}
