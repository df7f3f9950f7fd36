//! The matrix update of a hierarchy (`RpHAnimHierarchyUpdateMatrices`, R-HT-2…6): the pure
//! local-to-world job over the push/pop flags, and the frame updates around it.

use rw_core::error::{Error, Result};
use rw_core::frame::{FrameId, Frames};
use rw_core::types::RwMatrix;

use super::{flags, NodeInfo, POP_PARENT_MATRIX, PUSH_PARENT_MATRIX};

/// Checks that push/pop flags describe a hierarchy the matrix stack of
/// `RpHAnimHierarchyUpdateMatrices` can walk (RenderWare itself does not check): no node before
/// the last one pops an empty stack (the last node's POP on an empty stack is normal — the
/// last leaf of most real hierarchies does it; it restores the initial parent). An error
/// names the first offending node.
pub fn check_topology(node_flags: &[u32]) -> Result<()> {
    let mut depth = 0usize;
    let last = node_flags.len().saturating_sub(1);
    for (i, &f) in node_flags.iter().enumerate() {
        match f & (PUSH_PARENT_MATRIX | POP_PARENT_MATRIX) {
            POP_PARENT_MATRIX => {
                if depth == 0 {
                    if i != last {
                        return Err(Error::usage(format!(
                            "node {i} pops an empty matrix stack before the last node"
                        )));
                    }
                } else {
                    depth -= 1;
                }
            }
            PUSH_PARENT_MATRIX => depth += 1,
            _ => {}
        }
    }
    Ok(())
}

/// The parent node of each node as the matrix stack sees it (`None`: the initial parent).
pub(crate) fn parent_indices(node_flags: &[u32]) -> Result<Vec<Option<usize>>> {
    check_topology(node_flags)?;
    let mut out = Vec::with_capacity(node_flags.len());
    let mut stack: Vec<Option<usize>> = Vec::new();
    let mut parent: Option<usize> = None;
    for (i, &f) in node_flags.iter().enumerate() {
        out.push(parent);
        match f & (PUSH_PARENT_MATRIX | POP_PARENT_MATRIX) {
            0 => parent = Some(i),
            POP_PARENT_MATRIX => parent = stack.pop().unwrap_or(None),
            PUSH_PARENT_MATRIX => {
                stack.push(parent);
                parent = Some(i);
            }
            _ => {}
        }
    }
    Ok(out)
}

/// The local-to-world job of `RpHAnimHierarchyUpdateMatrices` (R-HT-2): for each node in
/// order, `out[i] = locals[i] × P`, then P steps by the node's flags — none: `P = out[i]`;
/// POP: `P` = the popped matrix; PUSH: push `P`, then `P = out[i]`; PUSH|POP: unchanged.
/// `parent` is the initial P (and what a POP of an empty stack at the last node restores).
///
/// The stack is unbounded (RenderWare's holds 32 matrices). Errors, with `out` untouched:
/// slices of different lengths, flags rejected by [`check_topology`].
pub fn local_to_world(
    node_flags: &[u32],
    locals: &[RwMatrix],
    parent: &RwMatrix,
    out: &mut [RwMatrix],
) -> Result<()> {
    if locals.len() != node_flags.len() || out.len() != node_flags.len() {
        return Err(Error::usage(format!(
            "RpHAnimHierarchyUpdateMatrices: {} nodes, {} local matrices, {} outputs",
            node_flags.len(),
            locals.len(),
            out.len()
        )));
    }
    check_topology(node_flags)?;
    let mut stack: Vec<RwMatrix> = Vec::new();
    let mut p = *parent;
    for ((o, local), &f) in out.iter_mut().zip(locals).zip(node_flags) {
        let m = RwMatrix::multiply(local, &p);
        *o = m;
        match f & (PUSH_PARENT_MATRIX | POP_PARENT_MATRIX) {
            0 => p = m,
            POP_PARENT_MATRIX => p = stack.pop().unwrap_or(*parent),
            PUSH_PARENT_MATRIX => {
                stack.push(p);
                p = m;
            }
            _ => {}
        }
    }
    Ok(())
}

/// The LTM of the parent of `frame` (identity for a root or no frame), synchronising the
/// frames' hierarchy if it is dirty.
pub(crate) fn parent_ltm(frames: &mut Frames, frame: Option<FrameId>) -> Result<RwMatrix> {
    let Some(f) = frame else {
        return Ok(RwMatrix::IDENTITY);
    };
    match frames.parent(f)? {
        Some(p) => frames.get_ltm(p),
        None => Ok(RwMatrix::IDENTITY),
    }
}

/// The initial parent matrix P of an update (R-HT-2) for a hierarchy that is not a sub with a
/// root parent node: identity in local space, else the LTM of the parent of the parent frame.
pub(crate) fn initial_parent(
    frames: &mut Frames,
    hierarchy_flags: u32,
    parent_frame: Option<FrameId>,
) -> Result<RwMatrix> {
    if hierarchy_flags & flags::LOCAL_SPACE_MATRICES != 0 {
        Ok(RwMatrix::IDENTITY)
    } else {
        parent_ltm(frames, parent_frame)
    }
}

/// What an update writes: the hierarchy's (or a sub's slice of its parent's) nodes and
/// matrices.
pub(crate) struct Target<'a> {
    pub flags: u32,
    pub nodes: &'a [NodeInfo],
    pub matrices: Option<&'a mut [RwMatrix]>,
    /// The frame whose parent's LTM takes local-space matrices to world space (the main
    /// hierarchy's parent frame).
    pub space_frame: Option<FrameId>,
}

/// `RpHAnimHierarchyUpdateMatrices` on `t`: the matrix array (or a temporary one under
/// NOMATRICES), then the attached frames (R-HT-4, R-HT-6). Checks everything before
/// changing anything.
pub(crate) fn run(
    t: Target<'_>,
    frames: &mut Frames,
    locals: &[RwMatrix],
    parent: RwMatrix,
) -> Result<()> {
    let n = t.nodes.len();
    if locals.len() != n {
        return Err(Error::usage(format!(
            "RpHAnimHierarchyUpdateMatrices: {} local matrices for {n} nodes",
            locals.len()
        )));
    }
    let node_flags: Vec<u32> = t.nodes.iter().map(|n| n.flags).collect();
    check_topology(&node_flags)?;
    let local_space = t.flags & flags::LOCAL_SPACE_MATRICES != 0;
    if t.matrices.is_none() && local_space {
        return Err(Error::usage(
            "RpHAnimHierarchyUpdateMatrices: NOMATRICES with LOCALSPACEMATRICES",
        ));
    }
    for node in t.nodes {
        if let Some(f) = node.frame {
            if frames.get(f).is_none() {
                return Err(Error::usage(format!(
                    "RpHAnimHierarchyUpdateMatrices: node {} is attached to missing frame {}",
                    node.id, f.0
                )));
            }
        }
    }
    let update_modelling = t.flags & flags::UPDATE_MODELLING_MATRICES != 0;
    let update_ltms = t.flags & flags::UPDATE_LTMS != 0;
    let hierarchy_ltm = if update_ltms && local_space {
        parent_ltm(frames, t.space_frame)?
    } else {
        RwMatrix::IDENTITY
    };
    if update_ltms {
        // Bring the frames' LTMs up to date first, so that dirty bits left from before cannot
        // recompute (and overwrite) the LTMs written below at the next sync.
        for node in t.nodes {
            if let Some(f) = node.frame {
                frames.get_ltm(f)?;
            }
        }
    }
    let mut temp;
    let world: &mut [RwMatrix] = match t.matrices {
        Some(m) => m,
        None => {
            temp = vec![RwMatrix::IDENTITY; n];
            &mut temp
        }
    };
    local_to_world(&node_flags, locals, &parent, world)?;
    if !(update_modelling || update_ltms) {
        return Ok(());
    }
    for ((node, local), m) in t.nodes.iter().zip(locals).zip(world.iter()) {
        let Some(f) = node.frame else { continue };
        if update_modelling {
            *frames.matrix_mut(f)? = *local;
            if !update_ltms {
                frames.update_objects(f)?;
            }
        }
        if update_ltms {
            let ltm = if local_space {
                RwMatrix::multiply(m, &hierarchy_ltm)
            } else {
                *m
            };
            frames.set_ltm(f, ltm)?;
            frames.mark_objects_dirty(f)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn t(x: f32) -> RwMatrix {
        RwMatrix::translation(Vec3::new(x, 0.0, 0.0))
    }

    #[test]
    fn topology_checks() {
        assert!(check_topology(&[0, 2, 3, 1, 1]).is_ok());
        assert!(check_topology(&[1]).is_ok());
        assert!(check_topology(&[1, 1]).is_err());
        // Extra bits (0x08, seen in RW's own files) are ignored.
        assert!(check_topology(&[8, 10, 11, 9, 9]).is_ok());
        assert!(check_topology(&[]).is_ok());
    }

    #[test]
    fn parents_of_tree_33() {
        assert_eq!(
            parent_indices(&[0, 2, 3, 1, 1]).unwrap(),
            vec![None, Some(0), Some(1), Some(1), Some(0)]
        );
        // A root with PUSH (as hanim2's base.dff has it) gives the same tree.
        assert_eq!(
            parent_indices(&[2, 2, 3, 1, 1]).unwrap(),
            vec![None, Some(0), Some(1), Some(1), Some(0)]
        );
    }

    #[test]
    fn local_to_world_errors_leave_out_alone() {
        let mut out = [RwMatrix::IDENTITY; 2];
        assert!(local_to_world(&[0, 1], &[t(1.0)], &RwMatrix::IDENTITY, &mut out).is_err());
        assert!(local_to_world(&[1, 1], &[t(1.0), t(2.0)], &t(5.0), &mut out).is_err());
        assert_eq!(out, [RwMatrix::IDENTITY; 2]);
    }
}
