//! Keyframe ordering (User Guide Volume II §17.3.3, spec §3.5): the layout RtAnim plays
//! from, the sort that produces it, the node count it implies, and the checks an animation must
//! pass before it is played.
//!
//! Layout (R-KF-4): entries `[0, N)` are each node's first keyframe in node order, `[N, 2N)`
//! each node's second, and from `2N` on the keyframes follow in the order in which the
//! interpolation pairs expire, which is the order of (time of the node's previous keyframe,
//! node index) (R-KF-5).

use std::cmp::Ordering;

use rw_core::error::{Error, Result};

use super::scheme::KeyFrame;

/// A keyframe tagged with its node, for building an `RtAnimAnimation` from unordered keyframes.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NodeKey<K> {
    /// Node index (`RtAnimInterpolator` node; the position in the interpolator; the array order is the node order).
    pub node: u32,
    /// `RtAnimKeyFrameHeader` `time`, in seconds.
    pub time: f32,
    /// The scheme's keyframe data (after the `RtAnimKeyFrameHeader`).
    pub data: K,
}

fn invalid(msg: String) -> Error {
    Error::invalid(0, msg)
}

/// The "Keyframe Sorting" of §17.3.3 (what exporters do before `RtAnimAnimationStreamWrite`): orders keyframes by (1) the time of the node's previous
/// keyframe and (2) the node index, with each node's first keyframe first (by node), and links
/// every keyframe to the previous one of its node. A node's keyframes are taken in time order.
///
/// Returns the sorted keyframes and the node count. Errors: no keyframes, nodes that are not
/// `0..N` with at least two keyframes each, non-finite times, or two keyframes of one node at
/// the same time.
pub fn sort_keyframes<K>(keys: Vec<NodeKey<K>>) -> Result<(Vec<KeyFrame<K>>, usize)> {
    let num_nodes = match keys.iter().map(|k| k.node).max() {
        Some(m) => m as usize + 1,
        None => return Err(invalid("no keyframes to sort".into())),
    };
    if num_nodes > keys.len() / 2 {
        return Err(invalid(format!(
            "{} keyframes cannot hold a first and a last keyframe for {num_nodes} nodes",
            keys.len()
        )));
    }
    if let Some(k) = keys.iter().find(|k| !k.time.is_finite()) {
        return Err(invalid(format!(
            "node {} has a keyframe at non-finite time {}",
            k.node, k.time
        )));
    }
    // Each node's keys in time order.
    let mut order: Vec<usize> = (0..keys.len()).collect();
    order.sort_by(|&a, &b| {
        let (ka, kb) = (&keys[a], &keys[b]);
        ka.node
            .cmp(&kb.node)
            .then(ka.time.partial_cmp(&kb.time).unwrap_or(Ordering::Equal))
    });
    // rank[i] = position of key i in its node's track; prev_time[i] = its predecessor's time.
    let mut count = vec![0usize; num_nodes];
    let mut sort_key: Vec<(f32, u32, usize)> = Vec::with_capacity(keys.len());
    let mut prev_in_track: Vec<Option<usize>> = vec![None; keys.len()];
    let mut last: Option<usize> = None;
    for &i in &order {
        let k = &keys[i];
        let n = k.node as usize;
        let p = match last {
            Some(l) if keys[l].node == k.node => {
                if keys[l].time >= k.time {
                    return Err(invalid(format!(
                        "node {} has two keyframes at time {}",
                        k.node, k.time
                    )));
                }
                Some(l)
            }
            _ => None,
        };
        prev_in_track[i] = p;
        count[n] += 1;
        let pt = p.map_or(f32::NEG_INFINITY, |p| keys[p].time);
        sort_key.push((pt, k.node, i));
        last = Some(i);
    }
    if let Some(n) = count.iter().position(|&c| c < 2) {
        return Err(invalid(format!(
            "node {n} has {} keyframes; every node needs a first and a last one",
            count[n]
        )));
    }
    sort_key.sort_by(|a, b| {
        a.0.partial_cmp(&b.0)
            .unwrap_or(Ordering::Equal)
            .then(a.1.cmp(&b.1))
    });
    let mut new_index = vec![0u32; keys.len()];
    for (pos, &(_, _, i)) in sort_key.iter().enumerate() {
        new_index[i] = pos as u32;
    }
    let mut slots: Vec<Option<NodeKey<K>>> = keys.into_iter().map(Some).collect();
    let mut out = Vec::with_capacity(slots.len());
    for &(_, _, i) in &sort_key {
        if let Some(k) = slots[i].take() {
            out.push(KeyFrame {
                prev: prev_in_track[i].map(|p| new_index[p]),
                time: k.time,
                data: k.data,
            });
        }
    }
    Ok((out, num_nodes))
}

/// `RtAnimAnimationGetNumNodes`: the index of the first keyframe whose previous keyframe is
/// keyframe 0 (node 0's second keyframe), `None` if there is none (R-KF-7).
pub fn derive_num_nodes<K>(frames: &[KeyFrame<K>]) -> Option<usize> {
    frames.iter().position(|k| k.prev == Some(0))
}

/// Checks that keyframes can be played by an `RtAnimInterpolator` of `num_nodes` nodes: at least `2N`
/// keyframes; the first `N` without a previous keyframe; keyframe `N+n` linked to `n`; every
/// later keyframe linked to an earlier non-initial keyframe that no other keyframe follows
/// (so each node is one chain); finite times, each no earlier than its previous keyframe's;
/// a finite duration greater than 0 (§8-A16, A39).
pub fn validate_keyframes<K>(
    frames: &[KeyFrame<K>],
    num_nodes: usize,
    duration: f32,
) -> Result<()> {
    let n = num_nodes;
    if n == 0 {
        return Err(invalid("an animation needs at least one node".into()));
    }
    if !(duration.is_finite() && duration > 0.0) {
        return Err(invalid(format!(
            "animation duration {duration} is not a finite time greater than 0"
        )));
    }
    if frames.len() < n.saturating_mul(2) {
        return Err(invalid(format!(
            "{} keyframes cannot hold a first and a last keyframe for {n} nodes",
            frames.len()
        )));
    }
    let mut followed = vec![false; frames.len()];
    for (i, k) in frames.iter().enumerate() {
        if !k.time.is_finite() {
            return Err(invalid(format!(
                "keyframe {i} has non-finite time {}",
                k.time
            )));
        }
        let expected_ok = if i < n {
            k.prev.is_none()
        } else if i < n.saturating_mul(2) {
            k.prev == Some((i - n) as u32)
        } else {
            matches!(k.prev, Some(p) if (p as usize) >= n && (p as usize) < i)
        };
        if !expected_ok {
            return Err(invalid(format!(
                "keyframe {i} has previous keyframe {:?}, which breaks the layout for {n} nodes",
                k.prev
            )));
        }
        if let Some(p) = k.prev {
            let p = p as usize;
            if std::mem::replace(&mut followed[p], true) {
                return Err(invalid(format!(
                    "keyframe {p} is the previous keyframe of two keyframes (second: {i})"
                )));
            }
            if frames[p].time > k.time {
                return Err(invalid(format!(
                    "keyframe {i} at time {} is earlier than its previous keyframe {p} at {}",
                    k.time, frames[p].time
                )));
            }
        }
    }
    Ok(())
}

/// The node of every keyframe of a validly laid-out `RtAnimAnimation` of `num_nodes` nodes (keyframe
/// `i < N` belongs to node `i`, later ones to their previous keyframe's node); `None` for
/// keyframes whose chain is broken.
pub fn key_nodes<K>(frames: &[KeyFrame<K>], num_nodes: usize) -> Vec<Option<u32>> {
    let mut nodes: Vec<Option<u32>> = vec![None; frames.len()];
    for (i, k) in frames.iter().enumerate() {
        nodes[i] = if i < num_nodes && k.prev.is_none() {
            Some(i as u32)
        } else {
            match k.prev {
                Some(p) if (p as usize) < i => nodes[p as usize],
                _ => None,
            }
        };
    }
    nodes
}
