//! RpHAnim hierarchies (User Guide Volume II, chapter 18): the node topology of an animated
//! hierarchy (push/pop flags, node IDs), its matrix array, its links to `RwFrame`s, the matrix
//! update from local poses, sub-hierarchies sharing their parent's matrix array, and the HAnim
//! frame extension (frame IDs and the streamed hierarchy, plugin chunk 0x11E).
//!
//! Playback is in [`HierarchyAnim`] (`hierarchy->currentAnim` and the `RpHAnimHierarchy…`
//! animation functions): its `update_matrices` drives the matrix update from the interpolated
//! keyframes through the pure [`PoseJob`]. [`Hierarchy::update_matrices`] takes the local
//! transform of every node directly.
//!
//! A hierarchy read from a clump lives in the extension of the frame that carries it (the
//! root bone's frame, [`frame_get_hierarchy`]); an application may also own hierarchies itself
//! ([`Hierarchy::create`], [`Hierarchy::create_from_hierarchy`]) and give them a frame with
//! [`Hierarchy::set_parent_frame`] or [`frame_set_hierarchy`].

mod anim;
mod frame;
#[cfg(target_arch = "x86_64")]
mod pose_avx;
mod stream;
mod sub;
mod update;

use glam::{Quat, Vec3};
use rw_core::error::{Error, Result};
use rw_core::frame::{FrameId, Frames};
use rw_core::types::{RwMatrix, MATRIX_TYPE_ORTHONORMAL};

pub use anim::{HAnimInterpolator, HierarchyAnim, PoseJob};
pub use frame::{
    clump_find_hierarchy, clump_get_hierarchy, frame_get_hierarchy, frame_get_hierarchy_mut,
    frame_get_id, frame_set_hierarchy, frame_set_id, with_frame_hierarchy, HAnimFrame,
};
pub use stream::{attach, HAnimFrameCodec, STREAM_VERSION};
pub use sub::SubHierarchy;
pub use update::{check_topology, local_to_world};

/// `rwID_HANIMPLUGIN`: the plugin ID of RpHAnim (frame extension chunk 0x11E).
pub const HANIM_PLUGIN_ID: u32 = 0x11E;

/// `rpHANIMSTDKEYFRAMESIZE`: the keyframe size of the standard scheme (36 bytes in 32-bit RW),
/// the usual `maxKeyFrameSize` of a hierarchy.
pub const STD_KEYFRAME_SIZE: i32 = 36;

/// `RpHAnimHierarchyFlag` values.
pub mod flags {
    /// `rpHANIMHIERARCHYSUBHIERARCHY`: creation only, set by
    /// `RpHAnimHierarchyCreateSubHierarchy` (internal use).
    pub const SUB_HIERARCHY: u32 = 0x0001;
    /// `rpHANIMHIERARCHYNOMATRICES`: creation only; the hierarchy has no matrix array.
    pub const NO_MATRICES: u32 = 0x0002;
    /// `rpHANIMHIERARCHYUPDATEMODELLINGMATRICES`: updates write the attached frames'
    /// modelling matrices.
    pub const UPDATE_MODELLING_MATRICES: u32 = 0x1000;
    /// `rpHANIMHIERARCHYUPDATELTMS`: updates write the attached frames' LTMs.
    pub const UPDATE_LTMS: u32 = 0x2000;
    /// `rpHANIMHIERARCHYLOCALSPACEMATRICES`: the matrix array is relative to the parent frame
    /// of the hierarchy's root frame instead of world space.
    pub const LOCAL_SPACE_MATRICES: u32 = 0x4000;
    /// The creation-only flags, which `RpHAnimHierarchySetFlags` does not change.
    pub const CREATION: u32 = SUB_HIERARCHY | NO_MATRICES;
}

/// `rpHANIMPOPPARENTMATRIX`: node flag of leaf nodes.
pub const POP_PARENT_MATRIX: u32 = 0x01;
/// `rpHANIMPUSHPARENTMATRIX`: node flag of nodes that are not the last sibling.
pub const PUSH_PARENT_MATRIX: u32 = 0x02;

/// `RpHAnimNodeInfo`: one node of a hierarchy.
///
/// `flags` keeps the streamed word raw; only its push (0x02) and pop (0x01) bits have a
/// meaning (RenderWare's own exporters also set 0x08 on some files; it is kept and ignored).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct NodeInfo {
    /// `nodeID`: the ID matched against `RpHAnimFrameGetID` (`RpHAnimIDGetIndex`).
    pub id: i32,
    /// `nodeIndex`: the node's own index as streamed (RenderWare writes `i`).
    pub index: i32,
    /// `flags`: [`PUSH_PARENT_MATRIX`] | [`POP_PARENT_MATRIX`] (raw word).
    pub flags: u32,
    /// `pFrame`: the frame this node drives (`RpHAnimHierarchyAttach`), if any.
    pub frame: Option<FrameId>,
}

/// One node's local transform as the standard keyframe scheme holds it
/// (`RpHAnimInterpFrame`'s `q` and `t`): rotation, then translation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NodePose {
    /// Rotation (`RtQuat`, not renormalised).
    pub rotation: Quat,
    /// Translation.
    pub translation: Vec3,
}

impl NodePose {
    /// The identity pose (`RtQuatInit(q, 0, 0, 0, 1)` and a zero translation).
    pub const IDENTITY: NodePose = NodePose {
        rotation: Quat::IDENTITY,
        translation: Vec3::ZERO,
    };

    /// `RpHAnimKeyFrameApply` (`RtQuatUnitConvertToMatrix` + `pos = t`): the local matrix of
    /// the pose, rows right, up, at, pos (RenderWare's unit-quaternion formula; the
    /// quaternion is used as given, without normalising it).
    pub fn to_matrix(&self) -> RwMatrix {
        let [x, y, z, w] = self.rotation.to_array();
        let (xx, yy, zz) = (x * x, y * y, z * z);
        let (xy, yz, zx) = (x * y, y * z, z * x);
        let (wx, wy, wz) = (w * x, w * y, w * z);
        RwMatrix {
            right: Vec3::new(1.0 - 2.0 * (yy + zz), 2.0 * (xy + wz), 2.0 * (zx - wy)),
            up: Vec3::new(2.0 * (xy - wz), 1.0 - 2.0 * (xx + zz), 2.0 * (yz + wx)),
            at: Vec3::new(2.0 * (zx + wy), 2.0 * (yz - wx), 1.0 - 2.0 * (xx + yy)),
            pos: self.translation,
            flags: MATRIX_TYPE_ORTHONORMAL,
        }
    }
}

/// `RpHAnimHierarchy`: the topology of an animated hierarchy, its optional matrix array and
/// its links to frames.
///
/// Not here: `currentAnim` (the `RtAnimInterpolator`, see rw-anim's RtAnim); the matrix update
/// takes the nodes' local transforms instead. `RpHAnimHierarchyDestroy` is `Drop` (or
/// [`frame_set_hierarchy`] with `None` for one a frame carries).
#[derive(Debug, Clone, PartialEq)]
pub struct Hierarchy {
    flags: u32,
    nodes: Vec<NodeInfo>,
    matrices: Option<Vec<RwMatrix>>,
    parent_frame: Option<FrameId>,
    max_keyframe_size: i32,
}

impl Hierarchy {
    /// `RpHAnimHierarchyCreate(numNodes, nodeFlags, nodeIDs, flags, maxKeyFrameSize)`.
    ///
    /// `node_flags` and `node_ids` may be `None` (all 0, as librw does; RW leaves them
    /// uninitialised); otherwise they must have `num_nodes` entries. Node `i` gets
    /// `index = i` and no frame; the matrix array (identity matrices) is allocated unless
    /// `flags` has [`flags::NO_MATRICES`]. Errors: no nodes, a slice of the wrong length,
    /// [`flags::SUB_HIERARCHY`] (internal: use [`Hierarchy::create_sub_hierarchy`]), a negative
    /// `max_keyframe_size`.
    pub fn create(
        num_nodes: usize,
        node_flags: Option<&[u32]>,
        node_ids: Option<&[i32]>,
        flags: u32,
        max_keyframe_size: i32,
    ) -> Result<Hierarchy> {
        if num_nodes == 0 {
            return Err(Error::usage("RpHAnimHierarchyCreate: no nodes"));
        }
        if num_nodes > i32::MAX as usize {
            return Err(Error::usage("RpHAnimHierarchyCreate: too many nodes"));
        }
        for (what, len) in [
            ("node flags", node_flags.map(<[u32]>::len)),
            ("node IDs", node_ids.map(<[i32]>::len)),
        ] {
            if let Some(len) = len {
                if len != num_nodes {
                    return Err(Error::usage(format!(
                        "RpHAnimHierarchyCreate: {len} {what} for {num_nodes} nodes"
                    )));
                }
            }
        }
        if flags & flags::SUB_HIERARCHY != 0 {
            return Err(Error::usage(
                "RpHAnimHierarchyCreate: SUBHIERARCHY is for RpHAnimHierarchyCreateSubHierarchy",
            ));
        }
        if max_keyframe_size < 0 {
            return Err(Error::usage(format!(
                "RpHAnimHierarchyCreate: negative maximum keyframe size {max_keyframe_size}"
            )));
        }
        let nodes = (0..num_nodes)
            .map(|i| NodeInfo {
                id: node_ids.map_or(0, |ids| ids[i]),
                index: i as i32,
                flags: node_flags.map_or(0, |f| f[i]),
                frame: None,
            })
            .collect();
        Ok(Hierarchy::from_parts(flags, nodes, max_keyframe_size))
    }

    /// A hierarchy from its streamed parts (the matrix array is allocated unless NOMATRICES).
    pub(crate) fn from_parts(flags: u32, nodes: Vec<NodeInfo>, max_keyframe_size: i32) -> Self {
        let matrices =
            (flags & flags::NO_MATRICES == 0).then(|| vec![RwMatrix::IDENTITY; nodes.len()]);
        Hierarchy {
            flags,
            nodes,
            matrices,
            parent_frame: None,
            max_keyframe_size,
        }
    }

    /// `RpHAnimHierarchyCreateFromHierarchy(hierarchy, flags, maxKeyFrameSize)`: a new
    /// hierarchy with the same nodes (IDs, indices, push/pop flags) but no frames, no parent
    /// frame, and the given flags and maximum keyframe size (which may be smaller).
    pub fn create_from_hierarchy(&self, flags: u32, max_keyframe_size: i32) -> Result<Hierarchy> {
        if flags & flags::SUB_HIERARCHY != 0 {
            return Err(Error::usage(
                "RpHAnimHierarchyCreateFromHierarchy: SUBHIERARCHY is not a creation flag",
            ));
        }
        if max_keyframe_size < 0 {
            return Err(Error::usage(format!(
                "RpHAnimHierarchyCreateFromHierarchy: negative maximum keyframe size \
                 {max_keyframe_size}"
            )));
        }
        let nodes = self
            .nodes
            .iter()
            .map(|n| NodeInfo { frame: None, ..*n })
            .collect();
        Ok(Hierarchy::from_parts(flags, nodes, max_keyframe_size))
    }

    /// `RpHAnimHierarchyGetFlags`.
    pub fn flags(&self) -> u32 {
        self.flags
    }

    /// `RpHAnimHierarchySetFlags`: sets the runtime flags (update and local-space flags).
    /// The creation flags ([`flags::CREATION`]) keep their value: a hierarchy cannot gain or
    /// lose its matrix array after creation.
    pub fn set_flags(&mut self, flags: u32) {
        self.flags = (self.flags & flags::CREATION) | (flags & !flags::CREATION);
    }

    /// `numNodes`.
    pub fn num_nodes(&self) -> usize {
        self.nodes.len()
    }

    /// `pNodeInfo`: the nodes.
    pub fn nodes(&self) -> &[NodeInfo] {
        &self.nodes
    }

    /// `pNodeInfo[index].pFrame = frame`: points node `index` at any frame (or none)
    /// directly, without the ID search of [`Hierarchy::attach_frame_index`].
    pub fn set_node_frame(&mut self, index: usize, frame: Option<FrameId>) -> Result<()> {
        let n = self.nodes.len();
        let node = self
            .nodes
            .get_mut(index)
            .ok_or_else(|| Error::usage(format!("node {index} of {n}")))?;
        node.frame = frame;
        Ok(())
    }

    /// `maxKeyFrameSize`.
    pub fn max_keyframe_size(&self) -> i32 {
        self.max_keyframe_size
    }

    /// `parentFrame`: the frame the hierarchy is attached to (the frame of its first node,
    /// whose parent gives the hierarchy's world placement).
    pub fn parent_frame(&self) -> Option<FrameId> {
        self.parent_frame
    }

    /// Sets `parentFrame` of a hierarchy the application owns (the link half of
    /// `RpHAnimFrameSetHierarchy`; [`frame_set_hierarchy`] also stores the hierarchy in the
    /// frame for streaming).
    pub fn set_parent_frame(&mut self, frame: Option<FrameId>) {
        self.parent_frame = frame;
    }

    /// `RpHAnimIDGetIndex(hierarchy, id)`: the index of the first node with `id` (into the
    /// node array, the matrix array and the skin's bone arrays); `None` where RenderWare
    /// returns −1.
    pub fn id_get_index(&self, id: i32) -> Option<usize> {
        self.nodes.iter().position(|n| n.id == id)
    }

    /// `RpHAnimHierarchyGetMatrixArray`: `None` with [`flags::NO_MATRICES`].
    pub fn matrix_array(&self) -> Option<&[RwMatrix]> {
        self.matrices.as_deref()
    }

    /// `RpHAnimHierarchyGetMatrixArray` for procedural edits of the matrices (after
    /// [`Hierarchy::update_matrices`]).
    pub fn matrix_array_mut(&mut self) -> Option<&mut [RwMatrix]> {
        self.matrices.as_deref_mut()
    }

    /// The parent node of every node as the matrix stack of `RpHAnimHierarchyUpdateMatrices`
    /// walks the push/pop flags (`None` for the root and every other node whose parent is the
    /// hierarchy's parent frame); no RenderWare function of its own. Errors as
    /// [`check_topology`].
    pub fn parent_indices(&self) -> Result<Vec<Option<usize>>> {
        let flags: Vec<u32> = self.nodes.iter().map(|n| n.flags).collect();
        update::parent_indices(&flags)
    }

    /// `RpHAnimHierarchyAttach`: links every node to the frame, in the subtree of
    /// `parentFrame` (pre-order, the parent frame first), whose HAnim ID
    /// ([`frame_get_id`]) equals the node's ID, and marks each visited frame dirty
    /// (`RwFrameUpdateObjects`). Nodes without a matching frame get none. With duplicate
    /// frame IDs the first frame in pre-order wins. Errors without a parent frame.
    pub fn attach(&mut self, frames: &mut Frames) -> Result<()> {
        let root = self.require_parent_frame("RpHAnimHierarchyAttach")?;
        frame::attach_nodes(frames, root, &mut self.nodes, None)
    }

    /// `RpHAnimHierarchyDetach`: unlinks every node from its frame.
    pub fn detach(&mut self) {
        for n in &mut self.nodes {
            n.frame = None;
        }
    }

    /// `RpHAnimHierarchyAttachFrameIndex(hierarchy, index)`: [`Hierarchy::attach`] for node
    /// `index` only. An index past the nodes or a hierarchy without a parent frame is an
    /// error.
    pub fn attach_frame_index(&mut self, frames: &mut Frames, index: usize) -> Result<()> {
        let root = self.require_parent_frame("RpHAnimHierarchyAttachFrameIndex")?;
        if index >= self.nodes.len() {
            return Err(Error::usage(format!(
                "RpHAnimHierarchyAttachFrameIndex: node {index} of {}",
                self.nodes.len()
            )));
        }
        frame::attach_nodes(frames, root, &mut self.nodes, Some(index))
    }

    /// `RpHAnimHierarchyDetachFrameIndex(hierarchy, index)`.
    pub fn detach_frame_index(&mut self, index: usize) -> Result<()> {
        self.set_node_frame(index, None)
    }

    fn require_parent_frame(&self, what: &str) -> Result<FrameId> {
        self.parent_frame
            .ok_or_else(|| Error::usage(format!("{what}: the hierarchy has no parent frame")))
    }

    /// `RpHAnimHierarchyCreateSubHierarchy(parent, startNode, flags, maxKeyFrameSize)`: the
    /// branch rooted at node `start_node`, sharing this hierarchy's matrix array and nodes.
    /// Its node count comes from the push/pop flags; `max_keyframe_size` −1 means this
    /// hierarchy's value. The sub's parent frame is `pNodeInfo[startNode].pFrame` now (or,
    /// if that node is not attached yet, when the sub is used).
    pub fn create_sub_hierarchy(
        &self,
        start_node: usize,
        flags: u32,
        max_keyframe_size: i32,
    ) -> Result<SubHierarchy> {
        SubHierarchy::create(self, start_node, flags, max_keyframe_size)
    }

    /// `RpHAnimHierarchyUpdateMatrices` (legacy `RpHAnimUpdateHierarchyMatrices`): computes
    /// the matrix array from the nodes' local matrices `locals` and updates the attached
    /// frames (R-HT-2…6):
    ///
    /// * the initial parent matrix is the identity with
    ///   [`flags::LOCAL_SPACE_MATRICES`], else the LTM of the parent of `parentFrame`
    ///   (identity without one);
    /// * `M[i] = locals[i] × P`, then the push/pop flags step the parent stack;
    /// * [`flags::UPDATE_MODELLING_MATRICES`]: each attached frame's modelling matrix becomes
    ///   `locals[i]`, and without UPDATELTMS the frame is marked dirty
    ///   (`RwFrameUpdateObjects`);
    /// * [`flags::UPDATE_LTMS`]: each attached frame's LTM becomes `M[i]` (in local-space
    ///   mode `M[i] × LTM(parent of parentFrame)`, as RW 3.7 does, not the seed's local LTMs),
    ///   its objects are marked for resynchronisation, and its LTM is not recomputed by the
    ///   next sync. The frames' hierarchy is synchronised first, so stale dirty bits cannot
    ///   overwrite the written LTMs later.
    ///
    /// Without a matrix array ([`flags::NO_MATRICES`]) only the frames are updated; local
    /// space is then an error (RW asserts). Errors, before anything changes: `locals` of the
    /// wrong length, push/pop flags that pop an empty stack before the last node, an
    /// attached frame that does not exist.
    pub fn update_matrices(&mut self, frames: &mut Frames, locals: &[RwMatrix]) -> Result<()> {
        let parent = update::initial_parent(frames, self.flags, self.parent_frame)?;
        update::run(
            update::Target {
                flags: self.flags,
                nodes: &self.nodes,
                matrices: self.matrices.as_deref_mut(),
                space_frame: self.parent_frame,
            },
            frames,
            locals,
            parent,
        )
    }

    /// [`Hierarchy::update_matrices`] from the nodes' poses (the standard scheme's apply,
    /// [`NodePose::to_matrix`], per node).
    pub fn update_matrices_from_poses(
        &mut self,
        frames: &mut Frames,
        poses: &[NodePose],
    ) -> Result<()> {
        let locals: Vec<RwMatrix> = poses.iter().map(NodePose::to_matrix).collect();
        self.update_matrices(frames, &locals)
    }

    pub(crate) fn nodes_mut(&mut self) -> &mut [NodeInfo] {
        &mut self.nodes
    }
}

/// The push/pop flags (R-HT-1) of a hierarchy given in depth-first order by each node's
/// parent index (−1 for the root): PUSH on every node that is not its parent's last child (the
/// root counts as a last sibling), POP on every leaf. This is what an exporter computes for
/// `RpHAnimHierarchyCreate`. Errors: no nodes, a parent that is not an earlier node, a second
/// root, or an order that is not depth-first.
pub fn node_flags_from_parents(parents: &[i32]) -> Result<Vec<u32>> {
    let n = parents.len();
    if n == 0 {
        return Err(Error::usage("no nodes"));
    }
    if parents[0] != -1 {
        return Err(Error::usage("node 0 must be the root (parent −1)"));
    }
    // Depth-first order: each node's parent is on the path from the root to the previous
    // node.
    let mut path: Vec<usize> = vec![0];
    for (i, &p) in parents.iter().enumerate().skip(1) {
        let p = usize::try_from(p)
            .ok()
            .filter(|&p| p < i)
            .ok_or_else(|| Error::usage(format!("node {i}: parent {p} is not an earlier node")))?;
        while path.last().is_some_and(|&top| top != p) {
            path.pop();
        }
        if path.is_empty() {
            return Err(Error::usage(format!(
                "node {i}: parent {p} is not on the depth-first path"
            )));
        }
        path.push(i);
    }
    let mut has_children = vec![false; n];
    let mut last_child = vec![usize::MAX; n];
    for (i, &p) in parents.iter().enumerate().skip(1) {
        has_children[p as usize] = true;
        last_child[p as usize] = i;
    }
    Ok((0..n)
        .map(|i| {
            let is_last = i == 0 || last_child[parents[i] as usize] == i;
            let mut f = 0;
            if !is_last {
                f |= PUSH_PARENT_MATRIX;
            }
            if !has_children[i] {
                f |= POP_PARENT_MATRIX;
            }
            f
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flags_from_parents_tree_33() {
        // 0{1{2,3},4}
        assert_eq!(
            node_flags_from_parents(&[-1, 0, 1, 1, 0]).unwrap(),
            vec![0, 2, 3, 1, 1]
        );
        assert_eq!(node_flags_from_parents(&[-1]).unwrap(), vec![1]);
        assert!(node_flags_from_parents(&[]).is_err());
        assert!(node_flags_from_parents(&[0]).is_err());
        assert!(node_flags_from_parents(&[-1, -1]).is_err());
        assert!(node_flags_from_parents(&[-1, 2, 0]).is_err());
        // 0{1{2},3{4}} then 5 under 2 is not depth-first.
        assert!(node_flags_from_parents(&[-1, 0, 1, 0, 3, 2]).is_err());
    }

    #[test]
    fn pose_matrix_rotates_like_rw() {
        let q = Quat::from_rotation_z(90f32.to_radians());
        let m = NodePose {
            rotation: q,
            translation: Vec3::new(1.0, 2.0, 3.0),
        }
        .to_matrix();
        let p = m.transform_point(Vec3::X);
        assert!((p - Vec3::new(1.0, 3.0, 3.0)).length() < 1e-6, "{p}");
        assert_eq!(NodePose::IDENTITY.to_matrix().right, Vec3::X);
    }

    #[test]
    fn create_checks_inputs() {
        assert!(Hierarchy::create(0, None, None, 0, 36).is_err());
        assert!(Hierarchy::create(2, Some(&[0]), None, 0, 36).is_err());
        assert!(Hierarchy::create(2, None, Some(&[1, 2, 3]), 0, 36).is_err());
        assert!(Hierarchy::create(2, None, None, flags::SUB_HIERARCHY, 36).is_err());
        assert!(Hierarchy::create(2, None, None, 0, -1).is_err());
        let h = Hierarchy::create(2, None, None, flags::NO_MATRICES, 36).unwrap();
        assert!(h.matrix_array().is_none());
        assert_eq!(h.nodes()[1].index, 1);
        assert_eq!(h.nodes()[1].id, 0);
    }
}
