//! The HAnim frame extension (`RpHAnimFrameExtension`): each frame's ID and the hierarchy it
//! carries, with the frame-side functions (`RpHAnimFrameSetID`, `RpHAnimFrameGetID`,
//! `RpHAnimFrameSetHierarchy`, `RpHAnimFrameGetHierarchy`) and the search for a clump's
//! hierarchy (R-HT-10).

use std::collections::HashMap;

use rw_core::clump::Clump;
use rw_core::error::{Error, Result};
use rw_core::frame::{FrameId, Frames};

use super::{Hierarchy, NodeInfo, HANIM_PLUGIN_ID};

/// `RpHAnimFrameExtension`: a frame's HAnim ID (−1 by default) and the hierarchy attached to
/// it, if any (a frame carries at most one). This is the typed data of plugin chunk 0x11E in
/// the frame's extension.
#[derive(Debug, Clone, PartialEq)]
pub struct HAnimFrame {
    id: i32,
    hierarchy: Option<Hierarchy>,
    /// Read from a stream with ID −1 and no hierarchy: RenderWare never writes such a chunk,
    /// but a file that has one gets it back.
    pub(crate) keep_empty: bool,
}

impl Default for HAnimFrame {
    fn default() -> Self {
        HAnimFrame {
            id: -1,
            hierarchy: None,
            keep_empty: false,
        }
    }
}

impl HAnimFrame {
    pub(crate) fn new(id: i32, hierarchy: Option<Hierarchy>) -> HAnimFrame {
        HAnimFrame {
            id,
            hierarchy,
            keep_empty: false,
        }
    }

    /// `RpHAnimFrameGetID`.
    pub fn id(&self) -> i32 {
        self.id
    }

    /// `RpHAnimFrameGetHierarchy`.
    pub fn hierarchy(&self) -> Option<&Hierarchy> {
        self.hierarchy.as_ref()
    }

    /// Whether the stream chunk is written (RenderWare: an ID other than −1 or a hierarchy).
    pub(crate) fn is_streamed(&self) -> bool {
        self.id != -1 || self.hierarchy.is_some() || self.keep_empty
    }
}

fn no_frame(f: FrameId) -> Error {
    Error::usage(format!("no frame {}", f.0))
}

fn ext(frames: &Frames, f: FrameId) -> Result<Option<&HAnimFrame>> {
    Ok(frames
        .get(f)
        .ok_or_else(|| no_frame(f))?
        .extension
        .get::<HAnimFrame>())
}

fn ext_mut(frames: &mut Frames, f: FrameId) -> Result<&mut HAnimFrame> {
    let e = &mut frames.get_mut(f).ok_or_else(|| no_frame(f))?.extension;
    if e.get::<HAnimFrame>().is_none() {
        e.set(HANIM_PLUGIN_ID, Box::new(HAnimFrame::default()));
    }
    e.get_mut::<HAnimFrame>()
        .ok_or_else(|| Error::usage("HAnim frame extension missing after insertion"))
}

/// `RpHAnimFrameSetID(frame, id)`: tags the frame with an HAnim ID (matched against node IDs
/// by [`Hierarchy::attach`]). The ID is streamed with the frame (chunk 0x11E) unless it is −1
/// and the frame carries no hierarchy.
pub fn frame_set_id(frames: &mut Frames, frame: FrameId, id: i32) -> Result<()> {
    ext_mut(frames, frame)?.id = id;
    Ok(())
}

/// `RpHAnimFrameGetID(frame)`: −1 when never set.
pub fn frame_get_id(frames: &Frames, frame: FrameId) -> Result<i32> {
    Ok(ext(frames, frame)?.map_or(-1, |e| e.id))
}

/// `RpHAnimFrameSetHierarchy(frame, hierarchy)`: stores `hierarchy` in the frame (for
/// streaming and as the hierarchy's placement: its parent frame becomes `frame`), or with
/// `None` removes it. Returns the hierarchy the frame held before, with its parent frame
/// cleared.
pub fn frame_set_hierarchy(
    frames: &mut Frames,
    frame: FrameId,
    hierarchy: Option<Hierarchy>,
) -> Result<Option<Hierarchy>> {
    let e = ext_mut(frames, frame)?;
    let mut old = std::mem::replace(
        &mut e.hierarchy,
        hierarchy.map(|mut h| {
            h.set_parent_frame(Some(frame));
            h
        }),
    );
    if let Some(h) = &mut old {
        h.set_parent_frame(None);
    }
    Ok(old)
}

/// `RpHAnimFrameGetHierarchy(frame)`: the hierarchy the frame carries (`None` also for a
/// missing frame).
pub fn frame_get_hierarchy(frames: &Frames, frame: FrameId) -> Option<&Hierarchy> {
    ext(frames, frame).ok().flatten()?.hierarchy.as_ref()
}

/// `RpHAnimFrameGetHierarchy(frame)` for changing the hierarchy in place (flags, node
/// frames, matrices). Updates that also need the frames go through
/// [`with_frame_hierarchy`].
pub fn frame_get_hierarchy_mut(frames: &mut Frames, frame: FrameId) -> Option<&mut Hierarchy> {
    let h = frames
        .get_mut(frame)?
        .extension
        .get_mut::<HAnimFrame>()?
        .hierarchy
        .as_mut()?;
    h.set_parent_frame(Some(frame));
    Some(h)
}

/// `RpHAnimFrameGetHierarchy(frame)` followed by work that also needs the frames
/// (`RpHAnimHierarchyAttach`, `RpHAnimHierarchyUpdateMatrices`, skin matrix set-up): runs `f`
/// on the hierarchy carried by `frame` together with the frames. The hierarchy is moved out of
/// the frame's extension for the call and put back afterwards, also when `f` fails. An error
/// if the frame carries no hierarchy.
///
/// ```
/// # use rw_anim::hanim::*;
/// # use rw_core::frame::Frames;
/// let mut frames = Frames::new();
/// let f = frames.create().unwrap();
/// frame_set_id(&mut frames, f, 7).unwrap();
/// let h = Hierarchy::create(1, Some(&[POP_PARENT_MATRIX]), Some(&[7]), 0, 36).unwrap();
/// frame_set_hierarchy(&mut frames, f, Some(h)).unwrap();
/// with_frame_hierarchy(&mut frames, f, |h, frames| h.attach(frames)).unwrap();
/// assert_eq!(frame_get_hierarchy(&frames, f).unwrap().nodes()[0].frame, Some(f));
/// ```
pub fn with_frame_hierarchy<R>(
    frames: &mut Frames,
    frame: FrameId,
    f: impl FnOnce(&mut Hierarchy, &mut Frames) -> Result<R>,
) -> Result<R> {
    let mut h = frames
        .get_mut(frame)
        .ok_or_else(|| no_frame(frame))?
        .extension
        .get_mut::<HAnimFrame>()
        .and_then(|e| e.hierarchy.take())
        .ok_or_else(|| Error::usage(format!("frame {} carries no hierarchy", frame.0)))?;
    h.set_parent_frame(Some(frame));
    let r = f(&mut h, frames);
    // The frame and its extension entry still exist: `f` cannot remove an extension entry
    // through the Frames API, and a destroyed frame just drops the hierarchy.
    if let Some(e) = frames
        .get_mut(frame)
        .and_then(|fr| fr.extension.get_mut::<HAnimFrame>())
    {
        e.hierarchy = Some(h);
    }
    r
}

/// Pre-order frames of the subtree of `root` (the root first, children in order).
fn subtree(frames: &Frames, root: FrameId) -> Result<Vec<FrameId>> {
    let mut out = Vec::new();
    let mut stack = vec![root];
    while let Some(f) = stack.pop() {
        let fr = frames.get(f).ok_or_else(|| no_frame(f))?;
        out.push(f);
        stack.extend(fr.children().iter().rev());
    }
    Ok(out)
}

/// The attach walk of `RpHAnimHierarchyAttach` (all nodes) and
/// `RpHAnimHierarchyAttachFrameIndex` (`only`): frames under `root` in pre-order, each marked
/// dirty; a node takes the first frame whose ID matches.
pub(crate) fn attach_nodes(
    frames: &mut Frames,
    root: FrameId,
    nodes: &mut [NodeInfo],
    only: Option<usize>,
) -> Result<()> {
    let order = subtree(frames, root)?;
    let range = match only {
        Some(i) => i..i + 1,
        None => 0..nodes.len(),
    };
    // Node IDs still waiting for a frame → the nodes with that ID.
    let mut waiting: HashMap<i32, Vec<usize>> = HashMap::new();
    for i in range.clone() {
        waiting.entry(nodes[i].id).or_default().push(i);
    }
    let mut found = vec![None; nodes.len()];
    for &f in &order {
        frames.update_objects(f)?;
        let id = frame_get_id(frames, f)?;
        if let Some(list) = waiting.remove(&id) {
            for i in list {
                found[i] = Some(f);
            }
        }
    }
    for i in range {
        nodes[i].frame = found[i];
    }
    Ok(())
}

/// The frame carrying the hierarchy of a clump (R-HT-10, the seed's search with
/// `RwFrameForAllChildren` and `RpHAnimFrameGetHierarchy`): the first frame, in pre-order from
/// the clump's frame (`RpClumpGetFrame`, then any other root), whose HAnim extension holds a
/// hierarchy — in exported clumps the clump frame's first child.
pub fn clump_find_hierarchy(clump: &Clump) -> Option<FrameId> {
    let frames = &clump.frames;
    let mut roots: Vec<FrameId> = Vec::new();
    if let Some(f0) = frames.get(FrameId(0)) {
        roots.push(f0.root());
    }
    roots.extend(frames.roots());
    roots.dedup();
    for r in roots {
        for f in subtree(frames, r).ok()? {
            if frame_get_hierarchy(frames, f).is_some() {
                return Some(f);
            }
        }
    }
    None
}

/// `RpHAnimFrameGetHierarchy` of the frame [`clump_find_hierarchy`] finds: the hierarchy of a
/// clump.
pub fn clump_get_hierarchy(clump: &Clump) -> Option<&Hierarchy> {
    frame_get_hierarchy(&clump.frames, clump_find_hierarchy(clump)?)
}

/// The clump always callback of the HAnim plugin: a hierarchy read with a frame (R-HT-11)
/// gets that frame as its parent frame.
pub(crate) fn fix_parent_frames(clump: &mut Clump) {
    let ids: Vec<FrameId> = clump.frames.ids().collect();
    for id in ids {
        // Sets the parent frame as a side effect.
        let _ = frame_get_hierarchy_mut(&mut clump.frames, id);
    }
}
