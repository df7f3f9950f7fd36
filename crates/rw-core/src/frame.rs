//! `RwFrame` hierarchies (User Guide Volume I, §2.10): an arena of frames with modelling
//! matrices, cached local transformation matrices (LTMs), the dirty list and the
//! dirty-flag synchronisation of `RwFrameGetLTM` and `_rwFrameSyncDirty`, plus the frame-list
//! layout of the stream (L-6, R-FR-9).
//!
//! Frames live in a [`Frames`] arena and are named by [`FrameId`]s, which stay valid (and are
//! never reused) when other frames are destroyed. The arena may hold several hierarchies; each
//! root awaiting synchronisation is in the arena's dirty list once (R-FR-3).
//!
//! Every walk over a hierarchy uses an explicit stack, so hostile files with very deep
//! hierarchies cannot overflow the call stack.

use std::ops::ControlFlow;

use crate::error::{Error, Result};
use crate::matrix::CombineOp;
use crate::plugin::Extension;
use crate::stream::LibraryId;
use crate::types::{RwMatrix, V3d, MATRIX_INTERNAL_IDENTITY, MATRIX_TYPE_MASK};

/// `rwFRAMEPRIVATEHIERARCHYSYNCLTM` (on a root): some LTM in the hierarchy is stale.
pub const HIERARCHY_SYNC_LTM: u8 = 0x01;
/// `rwFRAMEPRIVATEHIERARCHYSYNCOBJ` (on a root): some attached object must resynchronise.
pub const HIERARCHY_SYNC_OBJ: u8 = 0x02;
/// `rwFRAMEPRIVATESUBTREESYNCLTM` (on a changed frame): its subtree's LTMs are stale.
pub const SUBTREE_SYNC_LTM: u8 = 0x04;
/// `rwFRAMEPRIVATESUBTREESYNCOBJ` (on a changed frame): its subtree's objects must resync.
pub const SUBTREE_SYNC_OBJ: u8 = 0x08;

const HIERARCHY_BITS: u8 = HIERARCHY_SYNC_LTM | HIERARCHY_SYNC_OBJ;
const ALL_SYNC_BITS: u8 = HIERARCHY_BITS | SUBTREE_SYNC_LTM | SUBTREE_SYNC_OBJ;

/// Index of a frame in a [`Frames`] arena (`RwFrame *`). For frames read from a stream it is
/// the frame's index in the file's frame list.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct FrameId(pub u32);

impl FrameId {
    /// The arena index as `usize`.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// `RwFrame`: one node of a frame hierarchy.
#[derive(Debug, Clone)]
pub struct Frame {
    modelling: RwMatrix,
    ltm: RwMatrix,
    parent: Option<FrameId>,
    children: Vec<FrameId>,
    root: FrameId,
    private_flags: u8,
    /// The raw matrix-flags word of the frame list (L-6), written back unchanged. Frames made
    /// by [`Frames::create`] start with 0x20003 (the identity's flags); the transform functions
    /// of [`Frames`] refresh its type bits (0x20003) from the new modelling matrix, keeping
    /// the other bits.
    pub stream_flags: u32,
    /// The frame's plugin data (HAnim, user data, node names …).
    pub extension: Extension,
}

impl Frame {
    fn new(modelling: RwMatrix, root: FrameId, stream_flags: u32, extension: Extension) -> Frame {
        Frame {
            modelling,
            ltm: modelling,
            parent: None,
            children: Vec::new(),
            root,
            private_flags: 0,
            stream_flags,
            extension,
        }
    }

    /// `RwFrameGetMatrix` (read-only): the modelling matrix, relative to the parent.
    pub fn modelling(&self) -> &RwMatrix {
        &self.modelling
    }

    /// The cached LTM as last synchronised (may be stale; [`Frames::get_ltm`] synchronises).
    pub fn cached_ltm(&self) -> &RwMatrix {
        &self.ltm
    }

    /// `RwFrameGetParent`.
    pub fn parent(&self) -> Option<FrameId> {
        self.parent
    }

    /// The direct children, in `RwFrameForAllChildren` order.
    pub fn children(&self) -> &[FrameId] {
        &self.children
    }

    /// `RwFrameGetRoot`.
    pub fn root(&self) -> FrameId {
        self.root
    }

    /// The private synchronisation flags (`HIERARCHY_SYNC_*`, `SUBTREE_SYNC_*`).
    pub fn private_flags(&self) -> u8 {
        self.private_flags
    }
}

/// One record of a frame list as read from a stream (L-6), for [`Frames::from_records`].
#[derive(Debug, Clone)]
pub struct FrameRecord {
    /// The modelling matrix (rows right, up, at, pos).
    pub matrix: RwMatrix,
    /// Parent index: −1 for a root, otherwise less than the record's own index (R-FR-2).
    pub parent: i32,
    /// The raw matrix-flags word.
    pub stream_flags: u32,
    /// The frame's Extension.
    pub extension: Extension,
}

/// One record of a frame list to write (L-6), from [`Frames::to_records`].
#[derive(Debug, Clone, Copy)]
pub struct FrameRecordRef<'a> {
    /// The modelling matrix.
    pub matrix: &'a RwMatrix,
    /// Parent index in the written order (−1 for a root).
    pub parent: i32,
    /// The raw matrix-flags word ([`Frame::stream_flags`]).
    pub stream_flags: u32,
    /// The frame's Extension.
    pub extension: &'a Extension,
}

/// An arena of `RwFrame` hierarchies with their dirty list.
#[derive(Debug, Clone, Default)]
pub struct Frames {
    slots: Vec<Option<Frame>>,
    dirty: Vec<FrameId>,
    ltm_recomputations: u64,
}

fn no_frame(id: FrameId) -> Error {
    Error::usage(format!("no frame {}", id.0))
}

impl Frames {
    /// An empty arena.
    pub fn new() -> Frames {
        Frames::default()
    }

    /// Number of live frames.
    pub fn len(&self) -> usize {
        self.slots.iter().filter(|s| s.is_some()).count()
    }

    /// Whether the arena holds no live frame.
    pub fn is_empty(&self) -> bool {
        self.slots.iter().all(|s| s.is_none())
    }

    /// The ids of all live frames, in ascending order.
    pub fn ids(&self) -> impl Iterator<Item = FrameId> + '_ {
        self.slots
            .iter()
            .enumerate()
            .filter(|(_, s)| s.is_some())
            .map(|(i, _)| FrameId(i as u32))
    }

    /// The frame `id`, if it exists.
    pub fn get(&self, id: FrameId) -> Option<&Frame> {
        self.slots.get(id.index()).and_then(Option::as_ref)
    }

    /// The frame `id` for editing its stream flags and extension.
    pub fn get_mut(&mut self, id: FrameId) -> Option<&mut Frame> {
        self.slots.get_mut(id.index()).and_then(Option::as_mut)
    }

    fn frame(&self, id: FrameId) -> Result<&Frame> {
        self.get(id).ok_or_else(|| no_frame(id))
    }

    fn frame_mut(&mut self, id: FrameId) -> Result<&mut Frame> {
        self.get_mut(id).ok_or_else(|| no_frame(id))
    }

    fn next_id(&self, extra: usize) -> Result<FrameId> {
        let n = self.slots.len();
        match n.checked_add(extra) {
            Some(end) if end <= u32::MAX as usize => Ok(FrameId(n as u32)),
            _ => Err(Error::usage("frame arena is full")),
        }
    }

    fn push(&mut self, frame: Frame) -> FrameId {
        let id = FrameId(self.slots.len() as u32);
        self.slots.push(Some(frame));
        id
    }

    /// `RwFrameCreate`: a new root frame with an identity modelling matrix, an empty
    /// extension, marked dirty (it is in the dirty list).
    pub fn create(&mut self) -> Result<FrameId> {
        let id = self.next_id(1)?;
        self.push(Frame::new(
            RwMatrix::IDENTITY,
            id,
            RwMatrix::IDENTITY.flags,
            Extension::new(LibraryId::DEFAULT),
        ));
        self.update_objects(id)?;
        Ok(id)
    }

    /// `RwFrameDestroy`: destroys one frame. It is removed from its parent (or, as a root, from
    /// the dirty list); its children become roots of their own hierarchies, each marked dirty.
    pub fn destroy(&mut self, id: FrameId) -> Result<()> {
        self.detach(id)?;
        let children = std::mem::take(&mut self.frame_mut(id)?.children);
        for c in children {
            if let Some(cf) = self.get_mut(c) {
                cf.parent = None;
            }
            self.set_subtree_root(c, c);
            self.update_objects(c)?;
        }
        self.dirty.retain(|&r| r != id);
        if let Some(slot) = self.slots.get_mut(id.index()) {
            *slot = None;
        }
        Ok(())
    }

    /// `RwFrameDestroyHierarchy`: destroys `id` and its whole subtree (removing `id` from its
    /// parent first).
    pub fn destroy_hierarchy(&mut self, id: FrameId) -> Result<()> {
        self.detach(id)?;
        self.dirty.retain(|&r| r != id);
        for f in self.subtree(id)? {
            if let Some(slot) = self.slots.get_mut(f.index()) {
                *slot = None;
            }
        }
        Ok(())
    }

    /// Removes `id` from its parent's children, or a root from the dirty list, clearing its
    /// hierarchy bits. Leaves `parent` and `root` of `id` to the caller.
    fn detach(&mut self, id: FrameId) -> Result<()> {
        match self.frame(id)?.parent {
            Some(p) => {
                if let Some(pf) = self.get_mut(p) {
                    pf.children.retain(|&c| c != id);
                }
            }
            None => {
                self.dirty.retain(|&r| r != id);
                self.frame_mut(id)?.private_flags &= !HIERARCHY_BITS;
            }
        }
        Ok(())
    }

    /// Pre-order list of the subtree of `id` (children in order), iteratively.
    fn subtree(&self, id: FrameId) -> Result<Vec<FrameId>> {
        self.frame(id)?;
        let mut out = Vec::new();
        let mut stack = vec![id];
        while let Some(f) = stack.pop() {
            if let Some(fr) = self.get(f) {
                out.push(f);
                stack.extend(fr.children.iter().rev());
            }
        }
        Ok(out)
    }

    fn set_subtree_root(&mut self, id: FrameId, root: FrameId) {
        let mut stack = vec![id];
        while let Some(f) = stack.pop() {
            if let Some(fr) = self.get_mut(f) {
                fr.root = root;
                stack.extend(fr.children.iter());
            }
        }
    }

    /// `RwFrameAddChild(parent, child)` (R-FR-7): detaches `child` from its old parent (or,
    /// if it was a root, removes it from the dirty list and clears its hierarchy bits), appends
    /// it to `parent`'s children, gives its subtree `parent`'s root and calls
    /// [`Frames::update_objects`] on it. Adding a frame under itself or under one of its own
    /// descendants is an error and changes nothing.
    pub fn add_child(&mut self, parent: FrameId, child: FrameId) -> Result<()> {
        self.frame(child)?;
        let new_root = self.frame(parent)?.root;
        // Walk up from `parent`; meeting `child` means a cycle.
        let mut cur = Some(parent);
        let mut steps = 0usize;
        while let Some(f) = cur {
            if f == child {
                return Err(Error::usage(format!(
                    "RwFrameAddChild: frame {} would go under itself",
                    child.0
                )));
            }
            steps += 1;
            if steps > self.slots.len() {
                return Err(Error::usage("RwFrameAddChild: corrupt hierarchy"));
            }
            cur = self.frame(f)?.parent;
        }
        self.detach(child)?;
        self.frame_mut(parent)?.children.push(child);
        self.frame_mut(child)?.parent = Some(parent);
        self.set_subtree_root(child, new_root);
        self.update_objects(child)
    }

    /// `RwFrameRemoveChild(child)` (R-FR-8): `child` becomes the root of its subtree; its
    /// modelling matrix is unchanged (so its LTM becomes its modelling matrix); then
    /// [`Frames::update_objects`]. A frame without a parent is an error.
    pub fn remove_child(&mut self, child: FrameId) -> Result<()> {
        if self.frame(child)?.parent.is_none() {
            return Err(Error::usage(format!(
                "RwFrameRemoveChild: frame {} has no parent",
                child.0
            )));
        }
        self.detach(child)?;
        self.frame_mut(child)?.parent = None;
        self.set_subtree_root(child, child);
        self.update_objects(child)
    }

    /// `RwFrameGetParent`.
    pub fn parent(&self, id: FrameId) -> Result<Option<FrameId>> {
        Ok(self.frame(id)?.parent)
    }

    /// `RwFrameGetRoot`.
    pub fn root(&self, id: FrameId) -> Result<FrameId> {
        Ok(self.frame(id)?.root)
    }

    /// The direct children of `id`, in order (`RwFrameForAllChildren` without a callback).
    pub fn children(&self, id: FrameId) -> Result<&[FrameId]> {
        Ok(&self.frame(id)?.children)
    }

    /// `RwFrameCount`: the number of frames in the subtree of `id`, including `id`.
    pub fn count(&self, id: FrameId) -> Result<usize> {
        Ok(self.subtree(id)?.len())
    }

    /// The ids of all roots in the arena, ascending.
    pub fn roots(&self) -> impl Iterator<Item = FrameId> + '_ {
        self.ids()
            .filter(|&id| self.get(id).is_some_and(|f| f.parent.is_none()))
    }

    /// `RwFrameForAllChildren(frame, callback, data)`: calls `callback` on each direct child
    /// of `id` in `children` order (the list as it was when the call started); returning
    /// [`ControlFlow::Break`] stops the iteration.
    pub fn for_all_children<F>(&mut self, id: FrameId, mut callback: F) -> Result<()>
    where
        F: FnMut(&mut Frames, FrameId) -> ControlFlow<()>,
    {
        let children = self.frame(id)?.children.clone();
        for c in children {
            if callback(self, c).is_break() {
                break;
            }
        }
        Ok(())
    }

    /// `RwFrameGetMatrix`: the modelling matrix.
    pub fn matrix(&self, id: FrameId) -> Result<&RwMatrix> {
        Ok(&self.frame(id)?.modelling)
    }

    /// `RwFrameGetMatrix` (mutable): after editing the matrix directly, call
    /// [`RwMatrix::update`] on it and then [`Frames::update_objects`] \[VolI §2.10.3\].
    pub fn matrix_mut(&mut self, id: FrameId) -> Result<&mut RwMatrix> {
        Ok(&mut self.frame_mut(id)?.modelling)
    }

    /// `RwFrameGetLTM` (R-FR-4): synchronises the LTMs of `id`'s hierarchy if its root has
    /// `HIERARCHY_SYNC_LTM` (recomputing only frames in dirty subtrees), then returns the LTM
    /// of `id` (`LTM(f) = MM(f) × LTM(parent)`, R-FR-1). OBJ bits are untouched and the root
    /// stays in the dirty list.
    pub fn get_ltm(&mut self, id: FrameId) -> Result<RwMatrix> {
        let root = self.frame(id)?.root;
        if self.frame(root)?.private_flags & HIERARCHY_SYNC_LTM != 0 {
            self.sync_hierarchy(root, false, None);
        }
        Ok(self.frame(id)?.ltm)
    }

    /// How many LTMs the arena has recomputed since it was made (for tests of R-FR-4).
    pub fn ltm_recomputations(&self) -> u64 {
        self.ltm_recomputations
    }

    /// The walk of R-FR-4 / R-FR-6 over the hierarchy of `root`.
    ///
    /// LTMs are recomputed where the accumulated flags hold `SUBTREE_SYNC_LTM` if the root has
    /// `HIERARCHY_SYNC_LTM`. With `full`, frames whose accumulated flags hold
    /// `SUBTREE_SYNC_OBJ` are pushed to `objects` and all four bits are cleared on every
    /// frame; otherwise only the LTM bits are cleared.
    fn sync_hierarchy(
        &mut self,
        root: FrameId,
        full: bool,
        mut objects: Option<&mut Vec<FrameId>>,
    ) {
        let Some(rf) = self.get_mut(root) else {
            return;
        };
        let root_flags = rf.private_flags;
        let do_ltm = root_flags & HIERARCHY_SYNC_LTM != 0;
        let mut recomputed = 0u64;
        if do_ltm && root_flags & SUBTREE_SYNC_LTM != 0 {
            rf.ltm = rf.modelling;
            recomputed += 1;
        }
        rf.private_flags &= if full {
            !ALL_SYNC_BITS
        } else {
            !(HIERARCHY_SYNC_LTM | SUBTREE_SYNC_LTM)
        };
        if root_flags & SUBTREE_SYNC_OBJ != 0 {
            if let Some(o) = objects.as_deref_mut() {
                o.push(root);
            }
        }
        let mut stack: Vec<(FrameId, u8)> =
            rf.children.iter().rev().map(|&c| (c, root_flags)).collect();
        while let Some((f, acc_parent)) = stack.pop() {
            let Some(fr) = self.get(f) else { continue };
            let acc = acc_parent | fr.private_flags;
            let parent_ltm = match fr.parent.and_then(|p| self.get(p)) {
                Some(p) => p.ltm,
                None => continue,
            };
            let Some(fr) = self.get_mut(f) else { continue };
            if do_ltm && acc & SUBTREE_SYNC_LTM != 0 {
                fr.ltm = RwMatrix::multiply(&fr.modelling, &parent_ltm);
                recomputed += 1;
            }
            fr.private_flags &= if full {
                !ALL_SYNC_BITS
            } else {
                !SUBTREE_SYNC_LTM
            };
            if acc & SUBTREE_SYNC_OBJ != 0 {
                if let Some(o) = objects.as_deref_mut() {
                    o.push(f);
                }
            }
            stack.extend(fr.children.iter().rev().map(|&c| (c, acc)));
        }
        self.ltm_recomputations += recomputed;
    }

    fn edit_matrix(
        &mut self,
        id: FrameId,
        edit: impl FnOnce(&mut RwMatrix) -> Result<()>,
    ) -> Result<()> {
        let f = self.frame_mut(id)?;
        edit(&mut f.modelling)?;
        let type_bits = MATRIX_TYPE_MASK | MATRIX_INTERNAL_IDENTITY;
        f.stream_flags = (f.stream_flags & !type_bits) | (f.modelling.flags & type_bits);
        self.update_objects(id)
    }

    /// `RwFrameTranslate(frame, v, op)`: translates the modelling matrix (R-MX-3), then
    /// [`Frames::update_objects`].
    pub fn translate(&mut self, id: FrameId, v: V3d, op: CombineOp) -> Result<()> {
        self.edit_matrix(id, |m| {
            m.translate(v, op);
            Ok(())
        })
    }

    /// `RwFrameRotate(frame, axis, angle, op)`: rotates the modelling matrix by `degrees`
    /// about `axis` (R-MX-3/4), then [`Frames::update_objects`].
    pub fn rotate(&mut self, id: FrameId, axis: V3d, degrees: f32, op: CombineOp) -> Result<()> {
        self.edit_matrix(id, |m| m.rotate(axis, degrees, op))
    }

    /// `RwFrameScale(frame, v, op)`: scales the modelling matrix (R-MX-3), then
    /// [`Frames::update_objects`].
    pub fn scale(&mut self, id: FrameId, v: V3d, op: CombineOp) -> Result<()> {
        self.edit_matrix(id, |m| {
            m.scale(v, op);
            Ok(())
        })
    }

    /// `RwFrameTransform(frame, m, op)`: combines `t` into the modelling matrix (R-MX-3), then
    /// [`Frames::update_objects`].
    pub fn transform(&mut self, id: FrameId, t: &RwMatrix, op: CombineOp) -> Result<()> {
        self.edit_matrix(id, |m| {
            m.transform(t, op);
            Ok(())
        })
    }

    /// `RwFrameSetIdentity`: sets the modelling matrix to the identity, then
    /// [`Frames::update_objects`].
    pub fn set_identity(&mut self, id: FrameId) -> Result<()> {
        self.edit_matrix(id, |m| {
            m.set_identity();
            Ok(())
        })
    }

    /// `RwFrameOrthoNormalize`: orthonormalises the modelling matrix
    /// ([`RwMatrix::orthonormalize`]), then [`Frames::update_objects`].
    pub fn orthonormalize(&mut self, id: FrameId) -> Result<()> {
        self.edit_matrix(id, RwMatrix::orthonormalize)
    }

    /// `RwFrameUpdateObjects(frame)` (R-FR-3): if the root has neither hierarchy bit it is
    /// appended to the dirty list; the root gets `HIERARCHY_SYNC_LTM | HIERARCHY_SYNC_OBJ` and
    /// the frame `SUBTREE_SYNC_LTM | SUBTREE_SYNC_OBJ`.
    pub fn update_objects(&mut self, id: FrameId) -> Result<()> {
        self.mark(id, HIERARCHY_BITS, SUBTREE_SYNC_LTM | SUBTREE_SYNC_OBJ)
    }

    /// Marks only the OBJ bits (root `HIERARCHY_SYNC_OBJ`, frame `SUBTREE_SYNC_OBJ`) so the
    /// frame's objects resynchronise at the next [`Frames::sync_dirty`] without recomputing
    /// LTMs (R-FR-5). No RenderWare name: RpHAnim uses it after writing LTMs itself
    /// (`RpHAnimUpdateHierarchyMatrices`).
    pub fn mark_objects_dirty(&mut self, id: FrameId) -> Result<()> {
        self.mark(id, HIERARCHY_SYNC_OBJ, SUBTREE_SYNC_OBJ)
    }

    fn mark(&mut self, id: FrameId, root_bits: u8, frame_bits: u8) -> Result<()> {
        let root = self.frame(id)?.root;
        let rf = self.frame_mut(root)?;
        if rf.private_flags & HIERARCHY_BITS == 0 {
            self.dirty.push(root);
        }
        self.frame_mut(root)?.private_flags |= root_bits;
        self.frame_mut(id)?.private_flags |= frame_bits;
        Ok(())
    }

    /// Writes the LTM of `id` directly (R-FR-5). Reserved to privileged plugins (RpHAnim,
    /// `RpHAnimUpdateHierarchyMatrices`), which then call [`Frames::mark_objects_dirty`]; a
    /// later sync overwrites it only if the frame is in a subtree marked by
    /// [`Frames::update_objects`].
    pub fn set_ltm(&mut self, id: FrameId, ltm: RwMatrix) -> Result<()> {
        self.frame_mut(id)?.ltm = ltm;
        Ok(())
    }

    /// `RwFrameDirty`: whether the root of `id`'s hierarchy is in the dirty list.
    pub fn dirty(&self, id: FrameId) -> Result<bool> {
        let root = self.frame(id)?.root;
        Ok(self.frame(root)?.private_flags & HIERARCHY_BITS != 0)
    }

    /// The dirty list: roots awaiting synchronisation, in the order they became dirty.
    pub fn dirty_roots(&self) -> &[FrameId] {
        &self.dirty
    }

    /// `_rwFrameSyncDirty` (R-FR-6, run by `RwCameraBeginUpdate`): for each root in dirty-list
    /// order, recomputes stale LTMs (if `HIERARCHY_SYNC_LTM`, as R-FR-4) and clears all four
    /// bits on every frame; then empties the dirty list.
    ///
    /// Returns the frames whose attached objects must resynchronise (the clump code marks
    /// their atomics' world spheres dirty, lights and cameras likewise): every frame marked by
    /// [`Frames::update_objects`] or [`Frames::mark_objects_dirty`] and every frame below one,
    /// per root in depth-first order.
    pub fn sync_dirty(&mut self) -> Vec<FrameId> {
        let roots = std::mem::take(&mut self.dirty);
        let mut objects = Vec::new();
        for root in roots {
            self.sync_hierarchy(root, true, Some(&mut objects));
        }
        objects
    }

    /// `RwFrameCloneHierarchy` (R-FR-10): a deep copy of the subtree of `id` — modelling
    /// matrices, tree shape, stream flags and plugin data (the extension's copy callbacks) —
    /// as a new root, marked dirty; its LTMs are recomputed on first query.
    pub fn clone_hierarchy(&mut self, id: FrameId) -> Result<FrameId> {
        let map = self.clone_hierarchy_with_map(id)?;
        map.first().map(|&(_, new)| new).ok_or_else(|| no_frame(id))
    }

    /// [`Frames::clone_hierarchy`], returning `(original, clone)` pairs in pre-order (the first
    /// pair is the root), so callers (`RpClumpClone`) can re-attach objects.
    pub fn clone_hierarchy_with_map(&mut self, id: FrameId) -> Result<Vec<(FrameId, FrameId)>> {
        let order = self.subtree(id)?;
        let base = self.next_id(order.len())?;
        let mut map: Vec<(FrameId, FrameId)> = Vec::with_capacity(order.len());
        // Clone id of each original, indexed by the original's id.
        let mut clone_of: Vec<Option<FrameId>> = vec![None; self.slots.len()];
        let new_root = base;
        for (k, &old) in order.iter().enumerate() {
            let of = self.frame(old)?;
            let mut nf = Frame::new(
                of.modelling,
                new_root,
                of.stream_flags,
                of.extension.clone(),
            );
            nf.ltm = of.ltm;
            let parent = if k == 0 {
                None
            } else {
                of.parent
                    .and_then(|p| clone_of.get(p.index()).copied().flatten())
            };
            nf.parent = parent;
            let new = self.push(nf);
            if let Some(p) = parent {
                self.frame_mut(p)?.children.push(new);
            }
            if let Some(slot) = clone_of.get_mut(old.index()) {
                *slot = Some(new);
            }
            map.push((old, new));
        }
        self.update_objects(new_root)?;
        Ok(map)
    }

    /// The frame-list order rwkit writes for the hierarchy under `root` (R-FR-9, librw
    /// `makeFrameList`): `emit(f) = [f] ++ emit(next_sibling(f)) ++ emit(first_child(f))`, with
    /// siblings in `children` order; `root` itself is emitted without its siblings.
    pub fn stream_order(&self, root: FrameId) -> Result<Vec<FrameId>> {
        self.frame(root)?;
        enum Item {
            One(FrameId),
            /// `children(parent)[index..]` with their subtrees.
            From(FrameId, usize),
        }
        let mut out = Vec::new();
        let mut stack = vec![Item::One(root)];
        while let Some(item) = stack.pop() {
            match item {
                Item::One(f) => {
                    out.push(f);
                    stack.push(Item::From(f, 0));
                }
                Item::From(p, i) => {
                    let Some(&f) = self.get(p).and_then(|pf| pf.children.get(i)) else {
                        continue;
                    };
                    out.push(f);
                    // Popped last: the children of f …
                    stack.push(Item::From(f, 0));
                    // … after the rest of f's sibling chain.
                    stack.push(Item::From(p, i + 1));
                }
            }
        }
        Ok(out)
    }

    /// Builds an arena from a frame list's records (`_rwFrameListStreamRead`, L-6): record `i`
    /// becomes `FrameId(i)`; each parent index must be −1 or less than `i` (R-FR-2, otherwise
    /// an error); children are linked in ascending index; every root is marked dirty.
    pub fn from_records(records: Vec<FrameRecord>) -> Result<Frames> {
        let mut frames = Frames::new();
        frames.append_records(records)?;
        Ok(frames)
    }

    /// [`Frames::from_records`] into an existing arena: record `i` becomes the `i`-th returned
    /// id. On error nothing is added.
    pub fn append_records(&mut self, records: Vec<FrameRecord>) -> Result<Vec<FrameId>> {
        for (i, r) in records.iter().enumerate() {
            if r.parent < -1 || (r.parent >= 0 && r.parent as usize >= i) {
                return Err(Error::invalid(
                    0,
                    format!(
                        "frame {i}: parent index {} is not −1 or below {i}",
                        r.parent
                    ),
                ));
            }
        }
        let base = self.next_id(records.len())?.0;
        let mut ids = Vec::with_capacity(records.len());
        for r in records {
            let parent = u32::try_from(r.parent).ok().map(|p| FrameId(base + p));
            let id = FrameId(self.slots.len() as u32);
            let root = match parent {
                Some(p) => self.frame(p)?.root,
                None => id,
            };
            let mut f = Frame::new(r.matrix, root, r.stream_flags, r.extension);
            f.parent = parent;
            self.push(f);
            if let Some(p) = parent {
                self.frame_mut(p)?.children.push(id);
            } else {
                self.update_objects(id)?;
            }
            ids.push(id);
        }
        Ok(ids)
    }

    /// The frame-list records for writing the frames `order` in that order
    /// (`_rwFrameListStreamWrite`, L-6), with parent indices remapped to positions in `order`.
    /// Every frame must exist and appear once, and each parent must appear before its child
    /// (R-FR-2); a frame whose parent is not in `order` is an error.
    pub fn to_records(&self, order: &[FrameId]) -> Result<Vec<FrameRecordRef<'_>>> {
        if order.len() > i32::MAX as usize {
            return Err(Error::usage("frame list too long"));
        }
        let mut position = vec![-1i32; self.slots.len()];
        for (i, &id) in order.iter().enumerate() {
            self.frame(id)?;
            let slot = &mut position[id.index()];
            if *slot >= 0 {
                return Err(Error::usage(format!("frame {} listed twice", id.0)));
            }
            *slot = i as i32;
        }
        let mut out = Vec::with_capacity(order.len());
        for (i, &id) in order.iter().enumerate() {
            let f = self.frame(id)?;
            let parent = match f.parent {
                None => -1,
                Some(p) => {
                    let pi = position.get(p.index()).copied().unwrap_or(-1);
                    if pi < 0 {
                        return Err(Error::usage(format!(
                            "frame {}: parent {} is not in the frame list",
                            id.0, p.0
                        )));
                    }
                    if pi as usize >= i {
                        return Err(Error::usage(format!(
                            "frame {}: parent {} is listed after it",
                            id.0, p.0
                        )));
                    }
                    pi
                }
            };
            out.push(FrameRecordRef {
                matrix: &f.modelling,
                parent,
                stream_flags: f.stream_flags,
                extension: &f.extension,
            });
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plugin::{ExtData, ExtEntry};

    fn t(x: f32, y: f32, z: f32) -> RwMatrix {
        RwMatrix::translation(V3d::new(x, y, z))
    }

    fn record(parent: i32, m: RwMatrix) -> FrameRecord {
        FrameRecord {
            matrix: m,
            parent,
            stream_flags: 3,
            extension: Extension::default(),
        }
    }

    /// root(0) → x(1) → [x1(2), x2(3)], root → y(4) → y1(5); every modelling = translate (1,0,0).
    fn tree() -> Frames {
        let m = t(1.0, 0.0, 0.0);
        Frames::from_records(vec![
            record(-1, m),
            record(0, m),
            record(1, m),
            record(1, m),
            record(0, m),
            record(4, m),
        ])
        .unwrap()
    }

    fn synced_tree() -> Frames {
        let mut f = tree();
        f.sync_dirty();
        f
    }

    #[test]
    fn r_fr_1_ltm_composition_order() {
        // Child rotated 90° about z under a parent translated by (5,0,0): a point (1,0,0) of
        // the child goes to (0,1,0) by the child, then (5,1,0) by the parent.
        let mut f = Frames::new();
        let p = f.create().unwrap();
        let c = f.create().unwrap();
        f.translate(p, V3d::new(5.0, 0.0, 0.0), CombineOp::Replace)
            .unwrap();
        f.rotate(c, V3d::Z, 90.0, CombineOp::Replace).unwrap();
        f.add_child(p, c).unwrap();
        let ltm = f.get_ltm(c).unwrap();
        let q = ltm.transform_point(V3d::X);
        assert!((q - V3d::new(5.0, 1.0, 0.0)).length() < 1e-5, "{q}");
    }

    #[test]
    fn r_fr_3_update_objects_flags_and_dirty_list() {
        let mut f = synced_tree();
        assert!(f.dirty_roots().is_empty());
        f.translate(FrameId(2), V3d::Y, CombineOp::Postconcat)
            .unwrap();
        f.translate(FrameId(5), V3d::Y, CombineOp::Postconcat)
            .unwrap();
        f.update_objects(FrameId(0)).unwrap();
        assert_eq!(f.dirty_roots(), &[FrameId(0)]);
        assert_eq!(f.get(FrameId(0)).unwrap().private_flags(), 0x0F);
        assert_eq!(f.get(FrameId(2)).unwrap().private_flags(), 0x0C);
        assert_eq!(f.get(FrameId(1)).unwrap().private_flags(), 0);
        assert!(f.dirty(FrameId(3)).unwrap());
    }

    #[test]
    fn r_fr_4_only_dirty_subtrees_recomputed() {
        let mut f = synced_tree();
        let n = f.ltm_recomputations();
        f.translate(FrameId(1), V3d::Y, CombineOp::Postconcat)
            .unwrap();
        // Querying y1 synchronises the hierarchy: x, x1, x2 are recomputed, y and y1 are not.
        let y1 = f.get_ltm(FrameId(5)).unwrap();
        assert_eq!(y1.pos, V3d::new(3.0, 0.0, 0.0));
        assert_eq!(f.ltm_recomputations() - n, 3);
        assert_eq!(f.get_ltm(FrameId(3)).unwrap().pos, V3d::new(3.0, 1.0, 0.0));
        // OBJ bits stay, and so does the root in the dirty list.
        assert_eq!(f.dirty_roots(), &[FrameId(0)]);
        assert_eq!(
            f.get(FrameId(0)).unwrap().private_flags(),
            HIERARCHY_SYNC_OBJ
        );
        assert_eq!(f.get(FrameId(1)).unwrap().private_flags(), SUBTREE_SYNC_OBJ);
        // A clean hierarchy recomputes nothing.
        let n = f.ltm_recomputations();
        f.get_ltm(FrameId(2)).unwrap();
        assert_eq!(f.ltm_recomputations(), n);
    }

    #[test]
    fn r_fr_5_mark_objects_dirty_keeps_written_ltms() {
        let mut f = synced_tree();
        let custom = t(10.0, 20.0, 30.0);
        f.set_ltm(FrameId(2), custom).unwrap();
        f.mark_objects_dirty(FrameId(2)).unwrap();
        assert_eq!(f.dirty_roots(), &[FrameId(0)]);
        assert_eq!(
            f.get(FrameId(0)).unwrap().private_flags(),
            HIERARCHY_SYNC_OBJ
        );
        let n = f.ltm_recomputations();
        assert_eq!(f.get_ltm(FrameId(2)).unwrap(), custom);
        assert_eq!(f.sync_dirty(), vec![FrameId(2)]);
        assert_eq!(f.ltm_recomputations(), n);
        assert_eq!(*f.get(FrameId(2)).unwrap().cached_ltm(), custom);
        assert!(f.dirty_roots().is_empty());
    }

    #[test]
    fn r_fr_6_sync_dirty() {
        let mut f = tree();
        let mut g = Frames::new();
        // Freshly read: everything resynchronises, in depth-first order.
        assert_eq!(f.sync_dirty(), [0, 1, 2, 3, 4, 5].map(FrameId).to_vec());
        assert!(f.ids().all(|id| f.get(id).unwrap().private_flags() == 0));
        assert_eq!(
            f.get(FrameId(3)).unwrap().cached_ltm().pos,
            V3d::new(3.0, 0.0, 0.0)
        );
        assert!(f.sync_dirty().is_empty());
        // A change to x resyncs x's subtree only; several roots sync in dirty-list order.
        let other = f.create().unwrap();
        f.translate(FrameId(1), V3d::Y, CombineOp::Postconcat)
            .unwrap();
        assert_eq!(f.dirty_roots(), &[other, FrameId(0)]);
        assert_eq!(
            f.sync_dirty(),
            vec![other, FrameId(1), FrameId(2), FrameId(3)]
        );
        assert_eq!(
            f.get(FrameId(2)).unwrap().cached_ltm().pos,
            V3d::new(3.0, 1.0, 0.0)
        );
        assert!(f.dirty_roots().is_empty());
        assert!(g.sync_dirty().is_empty());
        let lone = g.create().unwrap();
        assert!(g.dirty(lone).unwrap());
        assert_eq!(g.sync_dirty(), vec![lone]);
        assert!(!g.dirty(lone).unwrap());
    }

    #[test]
    fn r_fr_7_add_child() {
        let mut f = synced_tree();
        let n = f.create().unwrap();
        let m = f.create().unwrap();
        f.translate(n, V3d::Z, CombineOp::Replace).unwrap();
        f.add_child(n, m).unwrap();
        assert_eq!(f.dirty_roots(), &[n], "m removed from the dirty list");
        // Move x (with its subtree) from root 0 under n: appended, root updated.
        f.add_child(n, FrameId(1)).unwrap();
        assert_eq!(f.children(n).unwrap(), &[m, FrameId(1)]);
        assert_eq!(f.children(FrameId(0)).unwrap(), &[FrameId(4)]);
        assert_eq!(f.root(FrameId(3)).unwrap(), n);
        assert_eq!(f.get_ltm(FrameId(3)).unwrap().pos, V3d::new(2.0, 0.0, 1.0));
        assert_eq!(f.count(n).unwrap(), 5);
        assert_eq!(f.count(FrameId(0)).unwrap(), 3);
        // Re-adding under the same parent moves the child to the end.
        f.add_child(n, m).unwrap();
        assert_eq!(f.children(n).unwrap(), &[FrameId(1), m]);
        // Cycles.
        assert!(f.add_child(FrameId(2), n).is_err());
        assert!(f.add_child(FrameId(1), FrameId(1)).is_err());
        assert!(f.add_child(FrameId(99), n).is_err());
        assert!(f.add_child(n, FrameId(99)).is_err());
    }

    #[test]
    fn r_fr_8_remove_child() {
        let mut f = synced_tree();
        f.remove_child(FrameId(4)).unwrap();
        assert_eq!(f.root(FrameId(5)).unwrap(), FrameId(4));
        assert_eq!(f.dirty_roots(), &[FrameId(4)]);
        assert_eq!(f.get_ltm(FrameId(4)).unwrap().pos, V3d::new(1.0, 0.0, 0.0));
        assert_eq!(f.get_ltm(FrameId(5)).unwrap().pos, V3d::new(2.0, 0.0, 0.0));
        assert!(f.remove_child(FrameId(4)).is_err(), "already a root");
        assert_eq!(f.roots().collect::<Vec<_>>(), vec![FrameId(0), FrameId(4)]);
    }

    #[test]
    fn r_fr_9_frame_list_layout_synthetic() {
        // Frame 3 of a chain 0 → 1 → 2 → 3 has children a, b, c (created in that order);
        // a → a1, b → b1, c → c1. emit(a) = a, emit(b) = b, c, c's subtree, b's, a's.
        let mut f = Frames::new();
        let chain: Vec<FrameId> = (0..4).map(|_| f.create().unwrap()).collect();
        for w in chain.windows(2) {
            f.add_child(w[0], w[1]).unwrap();
        }
        let [a, b, c, a1, b1, c1] = [(); 6].map(|_| f.create().unwrap());
        for (p, ch) in [
            (chain[3], a),
            (chain[3], b),
            (chain[3], c),
            (a, a1),
            (b, b1),
            (c, c1),
        ] {
            f.add_child(p, ch).unwrap();
        }
        let order = f.stream_order(chain[0]).unwrap();
        let mut want = chain.clone();
        want.extend([a, b, c, c1, b1, a1]);
        assert_eq!(order, want);
        let parents: Vec<i32> = f
            .to_records(&order)
            .unwrap()
            .iter()
            .map(|r| r.parent)
            .collect();
        assert_eq!(parents, vec![-1, 0, 1, 2, 3, 3, 3, 6, 5, 4]);
        // A sub-hierarchy is laid out without its root's siblings.
        assert_eq!(f.stream_order(b).unwrap(), vec![b, b1]);
    }

    #[test]
    fn r_fr_9_records_errors() {
        let id = RwMatrix::IDENTITY;
        for (recs, what) in [
            (vec![record(0, id)], "own index"),
            (vec![record(-1, id), record(1, id)], "own index"),
            (
                vec![record(-1, id), record(2, id), record(-1, id)],
                "later index",
            ),
            (vec![record(-1, id), record(-2, id)], "below −1"),
        ] {
            assert!(Frames::from_records(recs).is_err(), "{what}");
        }
        let mut f = tree();
        let before = f.len();
        assert!(f
            .append_records(vec![
                record(-1, RwMatrix::IDENTITY),
                record(5, RwMatrix::IDENTITY)
            ])
            .is_err());
        assert_eq!(f.len(), before);
        // Appending offsets parent indices by the arena's size.
        let ids = f
            .append_records(vec![
                record(-1, RwMatrix::IDENTITY),
                record(0, t(0.0, 1.0, 0.0)),
            ])
            .unwrap();
        assert_eq!(ids, vec![FrameId(6), FrameId(7)]);
        assert_eq!(f.parent(FrameId(7)).unwrap(), Some(FrameId(6)));
        assert_eq!(f.get_ltm(FrameId(7)).unwrap().pos, V3d::Y);

        // to_records: duplicates, parents missing or after their child.
        assert!(f.to_records(&[FrameId(0), FrameId(0)]).is_err());
        assert!(f.to_records(&[FrameId(1)]).is_err());
        assert!(f.to_records(&[FrameId(1), FrameId(0)]).is_err());
        assert!(f.to_records(&[FrameId(42)]).is_err());
        let recs = f.to_records(&[FrameId(6), FrameId(0), FrameId(7)]).unwrap();
        assert_eq!(
            recs.iter().map(|r| r.parent).collect::<Vec<_>>(),
            vec![-1, -1, 0]
        );
    }

    #[test]
    fn r_fr_9_stream_flags_raw_until_edited() {
        let mut skew = RwMatrix::IDENTITY;
        skew.up = V3d::new(0.5, 1.0, 0.0);
        let mut f = Frames::from_records(vec![FrameRecord {
            matrix: skew,
            parent: -1,
            stream_flags: 0x1003,
            extension: Extension::default(),
        }])
        .unwrap();
        f.get_ltm(FrameId(0)).unwrap();
        f.sync_dirty();
        assert_eq!(f.to_records(&[FrameId(0)]).unwrap()[0].stream_flags, 0x1003);
        f.set_identity(FrameId(0)).unwrap();
        assert_eq!(f.get(FrameId(0)).unwrap().stream_flags, 0x21003);
        f.scale(FrameId(0), V3d::splat(2.0), CombineOp::Postconcat)
            .unwrap();
        assert_eq!(f.get(FrameId(0)).unwrap().stream_flags, 0x1002);
    }

    #[test]
    fn r_fr_10_clone_hierarchy() {
        let mut f = synced_tree();
        f.get_mut(FrameId(2))
            .unwrap()
            .extension
            .entries
            .push(ExtEntry {
                plugin_id: 0x11E,
                library_id: LibraryId::DEFAULT,
                data: ExtData::Raw(vec![1, 2, 3]),
            });
        f.get_mut(FrameId(2)).unwrap().stream_flags = 0;
        let map = f.clone_hierarchy_with_map(FrameId(1)).unwrap();
        let olds: Vec<FrameId> = map.iter().map(|p| p.0).collect();
        assert_eq!(olds, vec![FrameId(1), FrameId(2), FrameId(3)]);
        let (x, x1, x2) = (map[0].1, map[1].1, map[2].1);
        assert_eq!(f.parent(x).unwrap(), None);
        assert_eq!(f.children(x).unwrap(), &[x1, x2]);
        assert_eq!(f.root(x2).unwrap(), x);
        assert_eq!(f.dirty_roots(), &[x]);
        assert_eq!(
            f.get(x1).unwrap().extension.raw(0x11E),
            Some(&[1u8, 2, 3][..])
        );
        assert_eq!(f.get(x1).unwrap().stream_flags, 0);
        // New root: LTM(x1) = (1,0,0) + (1,0,0).
        let n = f.ltm_recomputations();
        assert_eq!(f.get_ltm(x1).unwrap().pos, V3d::new(2.0, 0.0, 0.0));
        assert_eq!(f.ltm_recomputations() - n, 3);
        // The original is untouched.
        assert_eq!(f.children(FrameId(1)).unwrap(), &[FrameId(2), FrameId(3)]);
        assert_eq!(f.get_ltm(FrameId(2)).unwrap().pos, V3d::new(3.0, 0.0, 0.0));
        let y = f.clone_hierarchy(FrameId(4)).unwrap();
        assert_eq!(f.count(y).unwrap(), 2);
    }

    #[test]
    fn destroy_and_destroy_hierarchy() {
        let mut f = synced_tree();
        f.destroy(FrameId(1)).unwrap();
        assert!(f.get(FrameId(1)).is_none());
        assert!(f.matrix(FrameId(1)).is_err());
        assert!(f.translate(FrameId(1), V3d::X, CombineOp::Replace).is_err());
        assert_eq!(f.children(FrameId(0)).unwrap(), &[FrameId(4)]);
        // x's children are now roots of their own, marked dirty.
        assert_eq!(f.parent(FrameId(2)).unwrap(), None);
        assert_eq!(f.dirty_roots(), &[FrameId(2), FrameId(3)]);
        assert_eq!(f.get_ltm(FrameId(3)).unwrap().pos, V3d::X);
        f.destroy_hierarchy(FrameId(0)).unwrap();
        assert_eq!(f.ids().collect::<Vec<_>>(), vec![FrameId(2), FrameId(3)]);
        f.destroy(FrameId(2)).unwrap();
        assert_eq!(f.dirty_roots(), &[FrameId(3)]);
        f.destroy_hierarchy(FrameId(3)).unwrap();
        assert!(f.is_empty());
        assert!(f.dirty_roots().is_empty());
        // Ids are not reused.
        assert_eq!(f.create().unwrap(), FrameId(6));
    }

    #[test]
    fn for_all_children_in_order_and_stops() {
        let mut f = tree();
        let mut seen = Vec::new();
        f.for_all_children(FrameId(1), |_, c| {
            seen.push(c);
            ControlFlow::Continue(())
        })
        .unwrap();
        assert_eq!(seen, vec![FrameId(2), FrameId(3)]);
        let mut seen = Vec::new();
        f.for_all_children(FrameId(1), |frames, c| {
            seen.push(c);
            frames.translate(c, V3d::Z, CombineOp::Postconcat).unwrap();
            ControlFlow::Break(())
        })
        .unwrap();
        assert_eq!(seen, vec![FrameId(2)]);
        assert_eq!(f.get_ltm(FrameId(2)).unwrap().pos, V3d::new(3.0, 0.0, 1.0));
        assert_eq!(f.get_ltm(FrameId(3)).unwrap().pos, V3d::new(3.0, 0.0, 0.0));
        assert!(f
            .for_all_children(FrameId(9), |_, _| ControlFlow::Continue(()))
            .is_err());
    }

    #[test]
    fn create_is_identity_and_dirty() {
        let mut f = Frames::new();
        let a = f.create().unwrap();
        assert_eq!(*f.matrix(a).unwrap(), RwMatrix::IDENTITY);
        assert_eq!(f.get(a).unwrap().stream_flags, 0x20003);
        assert!(f.dirty(a).unwrap());
        assert_eq!(f.count(a).unwrap(), 1);
        assert_eq!(f.root(a).unwrap(), a);
        // Direct matrix edits: RwMatrixUpdate + RwFrameUpdateObjects.
        f.sync_dirty();
        let m = f.matrix_mut(a).unwrap();
        m.pos = V3d::new(0.0, 0.0, 4.0);
        m.update();
        f.update_objects(a).unwrap();
        assert_eq!(f.get_ltm(a).unwrap().pos, V3d::new(0.0, 0.0, 4.0));
        f.orthonormalize(a).unwrap();
        f.rotate(a, V3d::Y, 90.0, CombineOp::Preconcat).unwrap();
        f.transform(a, &t(1.0, 0.0, 0.0), CombineOp::Postconcat)
            .unwrap();
        let l = f.get_ltm(a).unwrap();
        assert!((l.pos - V3d::new(1.0, 0.0, 4.0)).length() < 1e-5);
        assert!((l.at - V3d::X).length() < 1e-5);
    }

    #[test]
    fn deep_hierarchy_is_iterative() {
        const N: usize = 200_000;
        let recs: Vec<FrameRecord> = (0..N)
            .map(|i| record(i as i32 - 1, t(1.0, 0.0, 0.0)))
            .collect();
        let mut f = Frames::from_records(recs).unwrap();
        let last = FrameId(N as u32 - 1);
        assert_eq!(f.get_ltm(last).unwrap().pos.x, N as f32);
        assert_eq!(f.count(FrameId(0)).unwrap(), N);
        assert_eq!(f.stream_order(FrameId(0)).unwrap().len(), N);
        assert_eq!(f.sync_dirty().len(), N);
        let c = f.clone_hierarchy(FrameId(0)).unwrap();
        assert_eq!(f.count(c).unwrap(), N);
        assert!(f.add_child(last, FrameId(0)).is_err());
        f.destroy_hierarchy(FrameId(0)).unwrap();
        assert_eq!(f.len(), N);
    }
}
