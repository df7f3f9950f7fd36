//! Sub-hierarchies (`RpHAnimHierarchyCreateSubHierarchy`, R-HT-8): a branch of a hierarchy
//! that shares its parent's matrix array and node array.
//!
//! RenderWare's sub-hierarchy points into its parent's arrays. Here a [`SubHierarchy`] holds
//! the branch's description (start node, node count, root parent node, its own flags) and its
//! operations take the parent [`Hierarchy`], whose storage they read and write: the sharing is
//! by construction, with no second copy of the matrices.

use rw_core::error::{Error, Result};
use rw_core::frame::{FrameId, Frames};
use rw_core::types::RwMatrix;

use super::{flags, frame, update, Hierarchy, NodeInfo, POP_PARENT_MATRIX, PUSH_PARENT_MATRIX};

/// `RpHAnimHierarchy` with `rpHANIMHIERARCHYSUBHIERARCHY`: a branch of a parent hierarchy.
#[derive(Debug, Clone, PartialEq)]
pub struct SubHierarchy {
    flags: u32,
    start: usize,
    num_nodes: usize,
    root_parent_offset: Option<usize>,
    parent_frame: Option<FrameId>,
    max_keyframe_size: i32,
    /// The parent's node IDs and flags over the branch, to recognise the parent.
    node_ids: Vec<i32>,
    node_flags: Vec<u32>,
}

impl SubHierarchy {
    /// `RpHAnimHierarchyCreateSubHierarchy(parent, startNode, flags, maxKeyFrameSize)`
    /// (R-HT-8). The node count follows the push/pop flags from `start_node` to the end of its
    /// branch; the root parent offset is the parent node of `start_node` (`None` for node 0).
    /// The flags are `flags | SUBHIERARCHY`, with the parent's NOMATRICES (the matrix array is
    /// the parent's). Errors: a start past the nodes, flags whose branch runs past the last
    /// node, a `max_keyframe_size` below −1.
    pub fn create(
        parent: &Hierarchy,
        start_node: usize,
        flags: u32,
        max_keyframe_size: i32,
    ) -> Result<SubHierarchy> {
        let nodes = parent.nodes();
        if start_node >= nodes.len() {
            return Err(Error::usage(format!(
                "RpHAnimHierarchyCreateSubHierarchy: start node {start_node} of {}",
                nodes.len()
            )));
        }
        let max_keyframe_size = match max_keyframe_size {
            -1 => parent.max_keyframe_size(),
            m if m >= 0 => m,
            m => {
                return Err(Error::usage(format!(
                    "RpHAnimHierarchyCreateSubHierarchy: maximum keyframe size {m}"
                )))
            }
        };
        // Node count: the branch ends where its pushes and pops balance.
        let mut n = 1usize;
        let mut i = start_node;
        let mut depth = 0usize;
        if nodes[i].flags & POP_PARENT_MATRIX == 0 {
            depth = 1;
            i += 1;
        }
        while depth > 0 {
            let f = nodes
                .get(i)
                .ok_or_else(|| {
                    Error::usage(format!(
                        "RpHAnimHierarchyCreateSubHierarchy: the branch of node {start_node} \
                         runs past the last node"
                    ))
                })?
                .flags;
            if f & PUSH_PARENT_MATRIX != 0 {
                depth += 1;
            }
            if f & POP_PARENT_MATRIX != 0 {
                depth -= 1;
            }
            n += 1;
            i += 1;
        }
        // Root parent: the matrix stack walk over the nodes before the start.
        let mut stack: Vec<Option<usize>> = Vec::new();
        let mut parent_node: Option<usize> = None;
        for (i, node) in nodes.iter().enumerate().take(start_node) {
            if node.flags & PUSH_PARENT_MATRIX != 0 {
                stack.push(parent_node);
            }
            parent_node = if node.flags & POP_PARENT_MATRIX != 0 {
                stack.pop().unwrap_or(None)
            } else {
                Some(i)
            };
        }
        let branch = &nodes[start_node..start_node + n];
        Ok(SubHierarchy {
            flags: (flags & !flags::CREATION)
                | flags::SUB_HIERARCHY
                | (parent.flags() & flags::NO_MATRICES),
            start: start_node,
            num_nodes: n,
            root_parent_offset: parent_node,
            parent_frame: nodes[start_node].frame,
            max_keyframe_size,
            node_ids: branch.iter().map(|n| n.id).collect(),
            node_flags: branch.iter().map(|n| n.flags).collect(),
        })
    }

    /// `RpHAnimHierarchyGetFlags` (always with [`flags::SUB_HIERARCHY`]).
    pub fn flags(&self) -> u32 {
        self.flags
    }

    /// `RpHAnimHierarchySetFlags`: the runtime flags; the creation flags stay.
    pub fn set_flags(&mut self, flags: u32) {
        self.flags = (self.flags & flags::CREATION) | (flags & !flags::CREATION);
    }

    /// `numNodes`.
    pub fn num_nodes(&self) -> usize {
        self.num_nodes
    }

    /// `startNode` of `RpHAnimHierarchyCreateSubHierarchy`: the parent index of the sub's
    /// first node.
    pub fn start_node(&self) -> usize {
        self.start
    }

    /// `rootParentOffset`: the parent's index of the parent of the sub's root node (`None`
    /// where RenderWare stores −1).
    pub fn root_parent_offset(&self) -> Option<usize> {
        self.root_parent_offset
    }

    /// `parentFrame`: the parent's `pNodeInfo[startNode].pFrame` when the sub was created.
    pub fn parent_frame(&self) -> Option<FrameId> {
        self.parent_frame
    }

    /// `maxKeyFrameSize`.
    pub fn max_keyframe_size(&self) -> i32 {
        self.max_keyframe_size
    }

    /// `RpHAnimIDGetIndex(sub, id)`: the index within the sub.
    pub fn id_get_index(&self, id: i32) -> Option<usize> {
        self.node_ids.iter().position(|&n| n == id)
    }

    fn check_parent(&self, parent: &Hierarchy) -> Result<()> {
        let ok = parent
            .nodes()
            .get(self.start..self.start + self.num_nodes)
            .is_some_and(|b| {
                b.iter()
                    .zip(self.node_ids.iter().zip(&self.node_flags))
                    .all(|(n, (&id, &f))| n.id == id && n.flags == f)
            })
            && (parent.flags() & flags::NO_MATRICES) == (self.flags & flags::NO_MATRICES);
        if ok {
            Ok(())
        } else {
            Err(Error::usage(
                "sub-hierarchy used with a hierarchy that is not its parent",
            ))
        }
    }

    /// The sub's nodes: the parent's `pNodeInfo[startNode..]`, shared.
    pub fn nodes<'a>(&self, parent: &'a Hierarchy) -> Result<&'a [NodeInfo]> {
        self.check_parent(parent)?;
        Ok(&parent.nodes()[self.start..self.start + self.num_nodes])
    }

    /// `RpHAnimHierarchyGetMatrixArray(sub)`: the parent's matrices of the sub's nodes (the
    /// same storage); `None` without a matrix array.
    pub fn matrix_array<'a>(&self, parent: &'a Hierarchy) -> Result<Option<&'a [RwMatrix]>> {
        self.check_parent(parent)?;
        Ok(parent
            .matrix_array()
            .map(|m| &m[self.start..self.start + self.num_nodes]))
    }

    /// The parent frame, resolved now if the parent's start node was not attached when the
    /// sub was created.
    fn resolved_parent_frame(&self, parent: &Hierarchy) -> Option<FrameId> {
        self.parent_frame.or(parent.nodes()[self.start].frame)
    }

    /// `RpHAnimHierarchyAttach(sub)`: links the sub's nodes (the parent's, shared) to the
    /// frames with matching IDs under the sub's parent frame.
    pub fn attach(&self, parent: &mut Hierarchy, frames: &mut Frames) -> Result<()> {
        self.check_parent(parent)?;
        let root = self.resolved_parent_frame(parent).ok_or_else(|| {
            Error::usage("RpHAnimHierarchyAttach: the sub-hierarchy has no parent frame")
        })?;
        let range = self.start..self.start + self.num_nodes;
        frame::attach_nodes(frames, root, &mut parent.nodes_mut()[range], None)
    }

    /// `RpHAnimHierarchyDetach(sub)`: unlinks the sub's nodes (the parent's, shared).
    pub fn detach(&self, parent: &mut Hierarchy) -> Result<()> {
        self.check_parent(parent)?;
        for n in &mut parent.nodes_mut()[self.start..self.start + self.num_nodes] {
            n.frame = None;
        }
        Ok(())
    }

    /// `RpHAnimHierarchyUpdateMatrices(sub)`: [`Hierarchy::update_matrices`] over the sub's
    /// nodes with the sub's flags, writing the parent's matrices of those nodes (call it after
    /// the parent's update: it overwrites them). The initial parent matrix is the parent's
    /// matrix of the root parent node when there is one, otherwise as for a hierarchy.
    pub fn update_matrices(
        &self,
        parent: &mut Hierarchy,
        frames: &mut Frames,
        locals: &[RwMatrix],
    ) -> Result<()> {
        self.check_parent(parent)?;
        let parent_frame = self.resolved_parent_frame(parent);
        let initial = match (self.root_parent_offset, parent.matrix_array()) {
            (Some(k), Some(m)) => m[k],
            _ => update::initial_parent(frames, self.flags, parent_frame)?,
        };
        let space_frame = parent.parent_frame();
        let range = self.start..self.start + self.num_nodes;
        let Hierarchy {
            nodes, matrices, ..
        } = parent;
        update::run(
            update::Target {
                flags: self.flags,
                nodes: &nodes[range.clone()],
                matrices: matrices.as_mut().map(|m| &mut m[range]),
                space_frame,
            },
            frames,
            locals,
            initial,
        )
    }
}
