//! Acceptance tests of the RpHAnim hierarchy (seed chapter 18; spec §7 tests 33–37 and the
//! rules R-HT, R-ID), the HAnim frame extension on the corpus, and hostile input.

use std::path::PathBuf;

use proptest::prelude::*;
use rw_anim::hanim::{
    self, flags, HAnimFrame, HAnimFrameCodec, Hierarchy, NodePose, POP_PARENT_MATRIX,
    PUSH_PARENT_MATRIX,
};
use rw_core::clump::Clump;
use rw_core::frame::{FrameId, FrameRecord, Frames, SUBTREE_SYNC_LTM};
use rw_core::matrix::CombineOp;
use rw_core::plugin::{ExtData, Extension, PluginData, StreamCodec};
use rw_core::stream::{ReadCtx, Reader, Writer};
use rw_core::types::{RwMatrix, V3d};
use rw_core::{Engine, Object, RwFile};

fn corpus() -> Option<PathBuf> {
    rw_corpus::root()
}

const CLUMPS: [&str; 5] = [
    "rwsdk37/examples/hanim1/models/clump.dff",
    "rwsdk37/examples/hanim2/models/base.dff",
    "rwsdk37/examples/hanim2/models/delta.dff",
    "rwsdk37/examples/hanimsub/models/tophalf.dff",
    "gta/wuzimu.dff",
];

fn engine() -> Engine {
    let mut e = Engine::init();
    hanim::attach(&mut e).unwrap();
    e.open().unwrap();
    e.start().unwrap();
    e
}

fn t(x: f32, y: f32, z: f32) -> RwMatrix {
    RwMatrix::translation(V3d::new(x, y, z))
}

fn close(a: V3d, b: V3d, tol: f32) -> bool {
    (a - b).length() <= tol
}

fn mclose(a: &RwMatrix, b: &RwMatrix, tol: f32) -> bool {
    close(a.right, b.right, tol)
        && close(a.up, b.up, tol)
        && close(a.at, b.at, tol)
        && close(a.pos, b.pos, tol)
}

/// The tree of test 33: 0{1{2,3},4}.
fn tree33(hierarchy_flags: u32) -> Hierarchy {
    let f = hanim::node_flags_from_parents(&[-1, 0, 1, 1, 0]).unwrap();
    Hierarchy::create(5, Some(&f), Some(&[0, 1, 2, 3, 4]), hierarchy_flags, 36).unwrap()
}

fn tree33_locals() -> Vec<RwMatrix> {
    [1.0, 10.0, 100.0, 1000.0, 10000.0]
        .iter()
        .map(|&x| t(x, 0.0, 0.0))
        .collect()
}

// ---------------------------------------------------------------------------------------
// §7 tests 33–37

/// Test 33 (R-HT-1, R-HT-2): tree 0{1{2,3},4} gives flags [0, PUSH, PUSH|POP, POP, POP];
/// UpdateMatrices with locals T(1), T(10), T(100), T(1000), T(10000) along x and an identity
/// root parent gives M.pos.x = [1, 11, 111, 1011, 10001].
#[test]
fn t33_push_pop_flags_and_update() {
    let f = hanim::node_flags_from_parents(&[-1, 0, 1, 1, 0]).unwrap();
    assert_eq!(f, vec![0, 2, 3, 1, 1]);
    assert_eq!(
        f,
        vec![
            0,
            PUSH_PARENT_MATRIX,
            PUSH_PARENT_MATRIX | POP_PARENT_MATRIX,
            POP_PARENT_MATRIX,
            POP_PARENT_MATRIX
        ]
    );
    let mut h = tree33(0);
    let mut frames = Frames::new();
    h.update_matrices(&mut frames, &tree33_locals()).unwrap();
    let x: Vec<f32> = h.matrix_array().unwrap().iter().map(|m| m.pos.x).collect();
    assert_eq!(x, vec![1.0, 11.0, 111.0, 1011.0, 10001.0]);
    assert_eq!(
        h.parent_indices().unwrap(),
        vec![None, Some(0), Some(1), Some(1), Some(0)]
    );
    // The pure job gives the same, from any initial parent.
    let mut out = [RwMatrix::IDENTITY; 5];
    hanim::local_to_world(&f, &tree33_locals(), &t(0.0, 5.0, 0.0), &mut out).unwrap();
    assert_eq!(out[3].pos, V3d::new(1011.0, 5.0, 0.0));
    // From poses.
    let poses: Vec<NodePose> = tree33_locals()
        .iter()
        .map(|m| NodePose {
            rotation: glam::Quat::IDENTITY,
            translation: m.pos,
        })
        .collect();
    h.update_matrices_from_poses(&mut frames, &poses).unwrap();
    assert_eq!(h.matrix_array().unwrap()[4].pos.x, 10001.0);
}

/// Test 34 (R-HT-8): sub-hierarchies of tree 33 — start 1: 3 nodes, root parent 0, the
/// SUBHIERARCHY flag; start 4: 1 node, root parent 0; start 0: root parent −1. Updating
/// sub(1) with identity locals after the main sets M[1..=3].pos.x to 1 and leaves M[0] and
/// M[4]; the sub's matrices are the main's storage.
#[test]
fn t34_sub_hierarchy() {
    let mut main = tree33(flags::UPDATE_LTMS);
    let sub = main
        .create_sub_hierarchy(1, flags::UPDATE_LTMS, -1)
        .unwrap();
    assert_eq!(sub.num_nodes(), 3);
    assert_eq!(sub.root_parent_offset(), Some(0));
    assert_ne!(sub.flags() & flags::SUB_HIERARCHY, 0);
    assert_eq!(sub.max_keyframe_size(), 36);
    assert_eq!(sub.start_node(), 1);
    assert_eq!(sub.id_get_index(3), Some(2));
    let s4 = main.create_sub_hierarchy(4, 0, 24).unwrap();
    assert_eq!((s4.num_nodes(), s4.root_parent_offset()), (1, Some(0)));
    assert_eq!(s4.max_keyframe_size(), 24);
    let s0 = main.create_sub_hierarchy(0, 0, -1).unwrap();
    assert_eq!((s0.num_nodes(), s0.root_parent_offset()), (5, None));
    let s2 = main.create_sub_hierarchy(2, 0, -1).unwrap();
    assert_eq!((s2.num_nodes(), s2.root_parent_offset()), (1, Some(1)));
    let s3 = main.create_sub_hierarchy(3, 0, -1).unwrap();
    assert_eq!((s3.num_nodes(), s3.root_parent_offset()), (1, Some(1)));
    assert!(main.create_sub_hierarchy(5, 0, -1).is_err());
    assert!(main.create_sub_hierarchy(1, 0, -2).is_err());

    let mut frames = Frames::new();
    main.update_matrices(&mut frames, &tree33_locals()).unwrap();
    sub.update_matrices(&mut main, &mut frames, &[RwMatrix::IDENTITY; 3])
        .unwrap();
    let x: Vec<f32> = main
        .matrix_array()
        .unwrap()
        .iter()
        .map(|m| m.pos.x)
        .collect();
    assert_eq!(x, vec![1.0, 1.0, 1.0, 1.0, 10001.0]);
    let shared = sub.matrix_array(&main).unwrap().unwrap();
    assert!(std::ptr::eq(shared, &main.matrix_array().unwrap()[1..4]));
    assert_eq!(sub.nodes(&main).unwrap()[0].id, 1);
    // Wrong number of locals; a hierarchy that is not the parent.
    assert!(sub
        .update_matrices(&mut main, &mut frames, &[RwMatrix::IDENTITY; 2])
        .is_err());
    let mut other = Hierarchy::create(5, None, None, 0, 36).unwrap();
    assert!(sub
        .update_matrices(&mut other, &mut frames, &[RwMatrix::IDENTITY; 3])
        .is_err());
    assert!(sub.matrix_array(&other).is_err());
    // A branch that runs past the last node.
    let bad = Hierarchy::create(2, Some(&[0, 0]), None, 0, 36).unwrap();
    assert!(bad.create_sub_hierarchy(0, 0, -1).is_err());
}

/// Frames P → f10 → f20 → f30 (IDs 10, 20, 30, P untagged) with P at `parent`.
fn tagged_chain(parent: RwMatrix) -> (Frames, FrameId, [FrameId; 3]) {
    let mut frames = Frames::new();
    let p = frames.create().unwrap();
    frames.transform(p, &parent, CombineOp::Replace).unwrap();
    let fs = [
        frames.create().unwrap(),
        frames.create().unwrap(),
        frames.create().unwrap(),
    ];
    frames.add_child(p, fs[0]).unwrap();
    frames.add_child(fs[0], fs[1]).unwrap();
    frames.add_child(fs[1], fs[2]).unwrap();
    for (f, id) in fs.iter().zip([10, 20, 30]) {
        hanim::frame_set_id(&mut frames, *f, id).unwrap();
    }
    frames.sync_dirty();
    (frames, p, fs)
}

fn hierarchy_10_20_99(hierarchy_flags: u32, parent_frame: FrameId) -> Hierarchy {
    let f = hanim::node_flags_from_parents(&[-1, 0, 1]).unwrap();
    let mut h = Hierarchy::create(3, Some(&f), Some(&[10, 20, 99]), hierarchy_flags, 36).unwrap();
    h.set_parent_frame(Some(parent_frame));
    h
}

/// Test 35 (R-HT-9, R-ID-3, R-HT-4): attach by IDs; IDGetIndex; modelling-matrix updates
/// mark frames dirty; LTM updates write M[i] and survive later LTM queries; detach one node.
#[test]
fn t35_frame_linking_and_updates() {
    let (mut frames, _p, fs) = tagged_chain(RwMatrix::IDENTITY);
    let mut h = hierarchy_10_20_99(flags::UPDATE_MODELLING_MATRICES, fs[0]);
    h.attach(&mut frames).unwrap();
    let linked: Vec<_> = h.nodes().iter().map(|n| n.frame).collect();
    assert_eq!(linked, vec![Some(fs[0]), Some(fs[1]), None]);
    assert_eq!(h.id_get_index(99), Some(2));
    assert_eq!(h.id_get_index(7), None);

    // UPDATEMODELLINGMATRICES: modelling = local, frame marked dirty.
    frames.sync_dirty();
    let locals = [t(1.0, 0.0, 0.0), t(0.0, 2.0, 0.0), t(0.0, 0.0, 3.0)];
    h.update_matrices(&mut frames, &locals).unwrap();
    assert_eq!(*frames.matrix(fs[0]).unwrap(), locals[0]);
    assert_eq!(*frames.matrix(fs[1]).unwrap(), locals[1]);
    assert!(frames.dirty(fs[1]).unwrap());
    assert_ne!(
        frames.get(fs[1]).unwrap().private_flags() & SUBTREE_SYNC_LTM,
        0
    );
    assert_eq!(frames.get_ltm(fs[1]).unwrap().pos, V3d::new(1.0, 2.0, 0.0));

    // UPDATELTMS: LTM = M[i]; a sentinel in the modelling matrix is not used later.
    h.set_flags(flags::UPDATE_LTMS);
    assert_eq!(h.flags(), flags::UPDATE_LTMS);
    frames.sync_dirty();
    *frames.matrix_mut(fs[1]).unwrap() = t(999.0, 999.0, 999.0);
    let locals = [t(4.0, 0.0, 0.0), t(0.0, 5.0, 0.0), t(0.0, 0.0, 6.0)];
    h.update_matrices(&mut frames, &locals).unwrap();
    let m = h.matrix_array().unwrap().to_vec();
    assert_eq!(m[1].pos, V3d::new(4.0, 5.0, 0.0));
    assert!(mclose(&frames.get_ltm(fs[1]).unwrap(), &m[1], 0.0));
    assert!(frames.dirty(fs[1]).unwrap(), "objects resynchronise");
    frames.sync_dirty();
    assert!(mclose(&frames.get_ltm(fs[1]).unwrap(), &m[1], 0.0));
    assert_eq!(
        frames.matrix(fs[1]).unwrap().pos.x,
        999.0,
        "modelling untouched"
    );

    // DetachFrameIndex, AttachFrameIndex, Detach.
    h.detach_frame_index(1).unwrap();
    assert_eq!(h.nodes()[1].frame, None);
    assert_eq!(h.nodes()[0].frame, Some(fs[0]));
    h.attach_frame_index(&mut frames, 1).unwrap();
    assert_eq!(h.nodes()[1].frame, Some(fs[1]));
    assert!(h.attach_frame_index(&mut frames, 3).is_err());
    assert!(h.detach_frame_index(3).is_err());
    h.detach();
    assert!(h.nodes().iter().all(|n| n.frame.is_none()));
    // A node may point at any frame directly.
    h.set_node_frame(2, Some(fs[2])).unwrap();
    assert_eq!(h.nodes()[2].frame, Some(fs[2]));
}

/// R-HT-3/4 and §8-A26: in local space the matrices are relative to the root's parent frame
/// (M[0] = local), and UPDATELTMS writes world LTMs `M[i] × LTM(parent of parentFrame)` (RW
/// 3.7, not the seed's local LTMs); without local space M[i] includes the parent frame.
#[test]
fn local_space_matrices_and_world_ltms() {
    let parent = t(100.0, 0.0, 0.0);
    let locals = [t(1.0, 0.0, 0.0), t(0.0, 2.0, 0.0), t(0.0, 0.0, 3.0)];
    let (mut frames, _p, fs) = tagged_chain(parent);
    let mut h = hierarchy_10_20_99(flags::UPDATE_LTMS | flags::LOCAL_SPACE_MATRICES, fs[0]);
    h.attach(&mut frames).unwrap();
    h.update_matrices(&mut frames, &locals).unwrap();
    assert_eq!(h.matrix_array().unwrap()[1].pos, V3d::new(1.0, 2.0, 0.0));
    assert_eq!(
        frames.get_ltm(fs[1]).unwrap().pos,
        V3d::new(101.0, 2.0, 0.0)
    );
    let (mut frames, _p, fs) = tagged_chain(parent);
    let mut h = hierarchy_10_20_99(flags::UPDATE_LTMS, fs[0]);
    h.attach(&mut frames).unwrap();
    h.update_matrices(&mut frames, &locals).unwrap();
    assert_eq!(h.matrix_array().unwrap()[1].pos, V3d::new(101.0, 2.0, 0.0));
    assert_eq!(
        frames.get_ltm(fs[1]).unwrap().pos,
        V3d::new(101.0, 2.0, 0.0)
    );
}

/// Test 36 (R-HT-6): NOMATRICES — no matrix array, but the update still drives the attached
/// frames; local space is refused without a matrix array.
#[test]
fn t36_nomatrices_drives_frames() {
    let (mut frames, _p, fs) = tagged_chain(t(0.0, 0.0, 7.0));
    let mut h = hierarchy_10_20_99(flags::NO_MATRICES | flags::UPDATE_LTMS, fs[0]);
    assert!(h.matrix_array().is_none());
    h.attach(&mut frames).unwrap();
    let locals = [t(1.0, 0.0, 0.0), t(0.0, 2.0, 0.0), t(0.0, 0.0, 3.0)];
    h.update_matrices(&mut frames, &locals).unwrap();
    assert_eq!(frames.get_ltm(fs[1]).unwrap().pos, V3d::new(1.0, 2.0, 7.0));
    // SetFlags cannot drop NOMATRICES (a creation flag) ...
    h.set_flags(flags::UPDATE_LTMS);
    assert_ne!(h.flags() & flags::NO_MATRICES, 0);
    assert!(h.matrix_array().is_none());
    // ... and local space needs a matrix array.
    h.set_flags(flags::UPDATE_LTMS | flags::LOCAL_SPACE_MATRICES);
    assert!(h.update_matrices(&mut frames, &locals).is_err());
}

/// Test 37 (§4.4): a frame with ID 5 and a 3-node hierarchy (flags 0x3000, max 36) streams
/// as a 56-byte 0x11E payload; ID −1 with no hierarchy streams nothing; reading back gives
/// the flags, IDs and push/pop values, no node frames, and the carrying frame as the parent
/// frame.
#[test]
fn t37_hanim_frame_extension_stream() {
    let e = engine();
    let nf = [0u32, 3, 1];
    let h = Hierarchy::create(3, Some(&nf), Some(&[7, 8, 9]), 0x3000, 36).unwrap();
    let mut frames = Frames::new();
    let f = frames.create().unwrap();
    hanim::frame_set_id(&mut frames, f, 5).unwrap();
    hanim::frame_set_hierarchy(&mut frames, f, Some(h)).unwrap();
    let data = frames
        .get(f)
        .unwrap()
        .extension
        .get::<HAnimFrame>()
        .unwrap()
        .clone();
    let owner = FrameRecord {
        matrix: RwMatrix::IDENTITY,
        parent: -1,
        stream_flags: 3,
        extension: Extension::default(),
    };
    let mut w = Writer::new();
    assert!(HAnimFrameCodec.write(&data, &owner, &mut w).unwrap());
    let bytes = w.into_bytes();
    assert_eq!(bytes.len(), 56);
    let mut want = vec![];
    for x in [0x100i32, 5, 3, 0x3000, 36, 7, 0, 0, 8, 1, 3, 9, 2, 1] {
        want.extend(x.to_le_bytes());
    }
    assert_eq!(bytes, want);
    assert_eq!(
        &bytes[..20],
        &[0, 1, 0, 0, 5, 0, 0, 0, 3, 0, 0, 0, 0, 0x30, 0, 0, 0x24, 0, 0, 0]
    );
    // ID −1, no hierarchy: no chunk.
    let mut g = Frames::new();
    let f2 = g.create().unwrap();
    hanim::frame_set_id(&mut g, f2, -1).unwrap();
    let empty = g.get(f2).unwrap().extension.get::<HAnimFrame>().unwrap();
    assert!(!HAnimFrameCodec
        .write(empty, &owner, &mut Writer::new())
        .unwrap());
    // ID only: 12 bytes.
    hanim::frame_set_id(&mut g, f2, 42).unwrap();
    let id_only = g.get(f2).unwrap().extension.get::<HAnimFrame>().unwrap();
    let mut w = Writer::new();
    HAnimFrameCodec.write(id_only, &owner, &mut w).unwrap();
    assert_eq!(w.len(), 12);

    // Through a clump: the hierarchy comes back on its frame with that frame as parent.
    let mut clump = rw_core::sample::cube_clump().unwrap();
    let child = clump.frames.create().unwrap();
    clump.frames.add_child(FrameId(0), child).unwrap();
    let (hid, hh) = (
        5,
        Hierarchy::create(3, Some(&nf), Some(&[7, 8, 9]), 0x3000, 36).unwrap(),
    );
    hanim::frame_set_id(&mut clump.frames, child, hid).unwrap();
    hanim::frame_set_hierarchy(&mut clump.frames, child, Some(hh)).unwrap();
    hanim::frame_set_id(&mut clump.frames, FrameId(0), -1).unwrap();
    let mut w = Writer::new();
    clump.write(&e, &mut w).unwrap();
    let bytes = w.into_bytes();
    assert_eq!(
        bytes
            .windows(4)
            .filter(|x| *x == 0x11Eu32.to_le_bytes())
            .count(),
        1,
        "only the tagged frame has a chunk"
    );
    let read = RwFile::read(&bytes, &e).unwrap();
    let c = read.file.clump().unwrap();
    assert_eq!(hanim::frame_get_id(&c.frames, FrameId(1)).unwrap(), 5);
    assert_eq!(hanim::frame_get_id(&c.frames, FrameId(0)).unwrap(), -1);
    let back = hanim::frame_get_hierarchy(&c.frames, FrameId(1)).unwrap();
    assert_eq!(back.flags(), 0x3000);
    assert_eq!(back.max_keyframe_size(), 36);
    assert_eq!(
        back.nodes()
            .iter()
            .map(|n| (n.id, n.index, n.flags))
            .collect::<Vec<_>>(),
        vec![(7, 0, 0), (8, 1, 3), (9, 2, 1)]
    );
    assert!(back.nodes().iter().all(|n| n.frame.is_none()));
    assert_eq!(back.parent_frame(), Some(FrameId(1)));
    assert!(back.matrix_array().is_some());
    assert_eq!(read.file.to_bytes(&e).unwrap(), bytes);
}

// ---------------------------------------------------------------------------------------
// More hierarchy behaviour

/// RpHAnimHierarchyCreateFromHierarchy copies the nodes but no frames, with new flags and
/// maximum keyframe size; RpHAnimFrameSetHierarchy replaces and returns the old one.
#[test]
fn create_from_hierarchy_and_frame_set_hierarchy() {
    let (mut frames, _p, fs) = tagged_chain(RwMatrix::IDENTITY);
    let mut h = hierarchy_10_20_99(0, fs[0]);
    h.attach(&mut frames).unwrap();
    let c = h.create_from_hierarchy(flags::NO_MATRICES, 24).unwrap();
    assert_eq!(c.num_nodes(), 3);
    assert_eq!(c.max_keyframe_size(), 24);
    assert!(c.matrix_array().is_none());
    assert!(c.nodes().iter().all(|n| n.frame.is_none()));
    assert_eq!(c.parent_frame(), None);
    for (a, b) in c.nodes().iter().zip(h.nodes()) {
        assert_eq!((a.id, a.index, a.flags), (b.id, b.index, b.flags));
    }
    assert!(h.create_from_hierarchy(flags::SUB_HIERARCHY, 36).is_err());
    assert!(h.create_from_hierarchy(0, -5).is_err());

    assert!(
        hanim::frame_set_hierarchy(&mut frames, fs[0], Some(h.clone()))
            .unwrap()
            .is_none()
    );
    assert_eq!(
        hanim::frame_get_hierarchy(&frames, fs[0])
            .unwrap()
            .parent_frame(),
        Some(fs[0])
    );
    let old = hanim::frame_set_hierarchy(&mut frames, fs[0], Some(c))
        .unwrap()
        .unwrap();
    assert_eq!(old.parent_frame(), None);
    assert_eq!(old.nodes()[0].frame, Some(fs[0]));
    assert!(hanim::frame_set_hierarchy(&mut frames, fs[0], None)
        .unwrap()
        .is_some());
    assert!(hanim::frame_get_hierarchy(&frames, fs[0]).is_none());
    assert!(hanim::with_frame_hierarchy(&mut frames, fs[0], |_, _| Ok(())).is_err());
    assert!(hanim::frame_get_hierarchy(&frames, FrameId(99)).is_none());
    assert!(hanim::frame_set_id(&mut frames, FrameId(99), 1).is_err());
    assert!(hanim::frame_get_id(&frames, FrameId(99)).is_err());
    // The hierarchy goes back into the frame even when the closure fails.
    hanim::frame_set_hierarchy(&mut frames, fs[1], Some(old)).unwrap();
    let r: Result<(), _> = hanim::with_frame_hierarchy(&mut frames, fs[1], |_, _| {
        Err(rw_core::Error::usage("boom"))
    });
    assert!(r.is_err());
    assert!(hanim::frame_get_hierarchy(&frames, fs[1]).is_some());
}

/// Attach needs a parent frame and only searches its subtree (§8-A33); with duplicate frame
/// IDs the first frame in pre-order wins (§8-A32).
#[test]
fn attach_scope_and_duplicates() {
    let (mut frames, p, fs) = tagged_chain(RwMatrix::IDENTITY);
    let mut h = hierarchy_10_20_99(0, fs[0]);
    h.set_parent_frame(None);
    assert!(h.attach(&mut frames).is_err());
    assert!(h.attach_frame_index(&mut frames, 0).is_err());
    // Parent frame f20: f10 is outside its subtree.
    h.set_parent_frame(Some(fs[1]));
    h.attach(&mut frames).unwrap();
    assert_eq!(h.nodes()[0].frame, None);
    assert_eq!(h.nodes()[1].frame, Some(fs[1]));
    // A second frame with ID 20 under f10, before f20 in pre-order.
    let dup = frames.create().unwrap();
    frames.add_child(fs[0], dup).unwrap();
    hanim::frame_set_id(&mut frames, dup, 20).unwrap();
    h.set_parent_frame(Some(p));
    h.attach(&mut frames).unwrap();
    assert_eq!(
        h.nodes()[1].frame,
        Some(fs[1]),
        "f20 comes first in pre-order"
    );
}

/// Bad topologies and inputs are errors that change nothing (R-HT-2: only the last node may
/// pop an empty stack).
#[test]
fn update_errors_change_nothing() {
    let mut frames = Frames::new();
    let mut h = Hierarchy::create(3, Some(&[1, 1, 1]), None, 0, 36).unwrap();
    let before = h.clone();
    assert!(h
        .update_matrices(&mut frames, &[t(1.0, 0.0, 0.0); 3])
        .is_err());
    assert_eq!(h, before);
    let mut ok = tree33(0);
    assert!(ok
        .update_matrices(&mut frames, &[RwMatrix::IDENTITY; 4])
        .is_err());
    assert!(ok.parent_indices().is_ok());
    assert!(h.parent_indices().is_err());
    // A node attached to a frame that does not exist.
    ok.set_node_frame(0, Some(FrameId(1234))).unwrap();
    ok.set_flags(flags::UPDATE_LTMS);
    assert!(ok.update_matrices(&mut frames, &tree33_locals()).is_err());
    assert!(ok.set_node_frame(9, None).is_err());
    // Node flags are kept raw (0x08 appears in RenderWare's own files) and ignored.
    let mut odd = Hierarchy::create(2, Some(&[8, 9]), None, 0, 36).unwrap();
    odd.update_matrices(&mut frames, &[t(1.0, 0.0, 0.0), t(2.0, 0.0, 0.0)])
        .unwrap();
    assert_eq!(odd.matrix_array().unwrap()[1].pos.x, 3.0);
    assert_eq!(odd.nodes()[1].flags, 9);
}

/// A very deep hierarchy (a chain of 100 000 nodes) updates without overflowing anything;
/// a wide one (every node a leaf child of the root) too.
#[test]
fn deep_and_wide_hierarchies() {
    let n = 100_000;
    let parents: Vec<i32> = (0..n as i32).map(|i| i - 1).collect();
    let f = hanim::node_flags_from_parents(&parents).unwrap();
    let mut h = Hierarchy::create(n, Some(&f), None, 0, 36).unwrap();
    let mut frames = Frames::new();
    h.update_matrices(&mut frames, &vec![t(1.0, 0.0, 0.0); n])
        .unwrap();
    assert_eq!(h.matrix_array().unwrap()[n - 1].pos.x, n as f32);
    let sub = h.create_sub_hierarchy(n / 2, 0, -1).unwrap();
    assert_eq!(sub.num_nodes(), n - n / 2);
    let mut parents = vec![0i32; n];
    parents[0] = -1;
    let f = hanim::node_flags_from_parents(&parents).unwrap();
    let mut w = Hierarchy::create(n, Some(&f), None, 0, 36).unwrap();
    w.update_matrices(&mut frames, &vec![t(1.0, 0.0, 0.0); n])
        .unwrap();
    assert_eq!(w.matrix_array().unwrap()[n - 1].pos.x, 2.0);
}

// ---------------------------------------------------------------------------------------
// Hostile streams

fn hanim_chunk_in_clump(payload: &[u8]) -> Vec<u8> {
    let e = engine();
    let clump = rw_core::sample::cube_clump().unwrap();
    let mut w = Writer::new();
    clump.write(&e, &mut w).unwrap();
    let bytes = w.into_bytes();
    // Insert a 0x11E chunk into the frame's (empty) extension: find the frame list's
    // extension header (type 3, size 0) after the frame list struct.
    let fl = bytes
        .windows(4)
        .position(|x| x == 0x0Eu32.to_le_bytes())
        .unwrap();
    let ext = fl
        + bytes[fl..]
            .windows(8)
            .position(|x| x[..4] == 3u32.to_le_bytes() && x[4..] == 0u32.to_le_bytes())
            .unwrap();
    let mut chunk = Vec::new();
    chunk.extend(0x11Eu32.to_le_bytes());
    chunk.extend((payload.len() as u32).to_le_bytes());
    chunk.extend(bytes[ext + 8..ext + 12].to_vec());
    chunk.extend(payload);
    let mut out = bytes[..ext].to_vec();
    out.extend(3u32.to_le_bytes());
    out.extend((chunk.len() as u32).to_le_bytes());
    out.extend(&bytes[ext + 8..ext + 12]);
    out.extend(&chunk);
    out.extend(&bytes[ext + 12..]);
    // Fix the sizes of the enclosing frame list and clump.
    let grow = chunk.len() as u32;
    for at in [fl + 4, 4] {
        let s = u32::from_le_bytes(out[at..at + 4].try_into().unwrap());
        out[at..at + 4].copy_from_slice(&(s + grow).to_le_bytes());
    }
    out
}

/// Version 0x101, a negative node count and a count past the chunk are errors: the chunk
/// stays raw (with a diagnostic) and the file still round-trips byte for byte.
#[test]
fn hostile_hanim_chunks_stay_raw() {
    let e = engine();
    let mut good = vec![];
    for x in [0x100i32, 5, 1, 0, 36, 5, 0, 1] {
        good.extend(x.to_le_bytes());
    }
    let bytes = hanim_chunk_in_clump(&good);
    let read = RwFile::read(&bytes, &e).unwrap();
    assert!(
        read.diagnostics.iter().all(|d| !d.invalid),
        "{:?}",
        read.diagnostics
    );
    let c = read.file.clump().unwrap();
    assert_eq!(hanim::frame_get_id(&c.frames, FrameId(0)).unwrap(), 5);
    assert_eq!(hanim::clump_find_hierarchy(c), Some(FrameId(0)));
    assert_eq!(read.file.to_bytes(&e).unwrap(), bytes);

    let mut bad_version = good.clone();
    bad_version[0] = 0x01;
    bad_version[1] = 0x01;
    let mut negative = good.clone();
    negative[8..12].copy_from_slice(&(-3i32).to_le_bytes());
    let mut too_many = good.clone();
    too_many[8..12].copy_from_slice(&1_000_000i32.to_le_bytes());
    let mut trailing = good.clone();
    trailing.extend([0, 0, 0, 0]);
    for payload in [
        bad_version,
        negative,
        too_many,
        trailing,
        good[..10].to_vec(),
    ] {
        let bytes = hanim_chunk_in_clump(&payload);
        let read = RwFile::read(&bytes, &e).unwrap();
        assert!(read.diagnostics.iter().any(|d| d.invalid));
        let c = read.file.clump().unwrap();
        let ext = &c.frames.get(FrameId(0)).unwrap().extension;
        assert!(matches!(ext.entries[0].data, ExtData::Raw(_)));
        assert_eq!(hanim::frame_get_id(&c.frames, FrameId(0)).unwrap(), -1);
        assert_eq!(read.file.to_bytes(&e).unwrap(), bytes);
    }
    // A 12-byte chunk with ID −1 (RenderWare never writes one) is kept.
    let mut empty = vec![];
    for x in [0x100i32, -1, 0] {
        empty.extend(x.to_le_bytes());
    }
    let bytes = hanim_chunk_in_clump(&empty);
    let read = RwFile::read(&bytes, &e).unwrap();
    assert_eq!(read.file.to_bytes(&e).unwrap(), bytes);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// Random HAnim payloads never panic the codec; what it accepts writes back unchanged.
    #[test]
    fn random_hanim_payloads_never_panic(data in proptest::collection::vec(any::<u8>(), 0..200)) {
        let e = engine();
        let owner = FrameRecord { matrix: RwMatrix::IDENTITY, parent: -1, stream_flags: 0,
            extension: Extension::default() };
        let mut ctx = ReadCtx::new(&e);
        let mut r = Reader::new(&data, 0);
        if let Ok(d) = HAnimFrameCodec.read(&mut r, &owner, &mut ctx) {
            if r.is_empty() {
                let mut w = Writer::new();
                HAnimFrameCodec.write(d.as_ref(), &owner, &mut w).unwrap();
                prop_assert_eq!(w.into_bytes(), data);
            }
        }
    }

    /// Random push/pop flags never panic the update, sub-hierarchy creation or topology
    /// queries; flags that pass the topology check always update.
    #[test]
    fn random_topologies_never_panic(f in proptest::collection::vec(0u32..16, 1..40)) {
        let mut h = Hierarchy::create(f.len(), Some(&f), None, 0, 36).unwrap();
        let mut frames = Frames::new();
        let locals = vec![t(1.0, 0.0, 0.0); f.len()];
        let ok = hanim::check_topology(&f).is_ok();
        prop_assert_eq!(h.update_matrices(&mut frames, &locals).is_ok(), ok);
        prop_assert_eq!(h.parent_indices().is_ok(), ok);
        for s in 0..f.len() {
            if let Ok(sub) = h.create_sub_hierarchy(s, 0, -1) {
                prop_assert!(sub.start_node() + sub.num_nodes() <= f.len());
                let locals = vec![RwMatrix::IDENTITY; sub.num_nodes()];
                let _ = sub.update_matrices(&mut h, &mut frames, &locals);
            }
        }
    }
}

// ---------------------------------------------------------------------------------------
// Corpus

fn read_clump(root: &std::path::Path, rel: &str, e: &Engine) -> Clump {
    let bytes = std::fs::read(root.join(rel)).unwrap_or_else(|err| panic!("{rel}: {err}"));
    let read = RwFile::read(&bytes, e).unwrap();
    assert!(read.diagnostics.iter().all(|d| !d.invalid), "{rel}");
    assert_eq!(read.file.to_bytes(e).unwrap(), bytes, "{rel}: round trip");
    match read.file.objects.into_iter().next() {
        Some(Object::Clump(c)) => *c,
        _ => panic!("{rel}: not a clump"),
    }
}

/// On every corpus clump (R-HT-10, R-HT-9, R-HT-1/2): the hierarchy is on the clump frame's
/// first child, attaching links every node to a frame, the push/pop flags describe the same
/// tree as the frames, and updating from the frames' modelling matrices gives matrices equal
/// to the frames' LTMs — and with UPDATELTMS writes those LTMs back.
#[test]
fn corpus_hierarchies_match_their_frames() {
    let Some(root) = corpus() else { return };
    let e = engine();
    for rel in CLUMPS {
        let mut c = read_clump(&root, rel, &e);
        let hf = hanim::clump_find_hierarchy(&c).unwrap();
        assert_eq!(hf, FrameId(1), "{rel}");
        assert_eq!(c.frames.parent(hf).unwrap(), Some(FrameId(0)), "{rel}");
        let ltms: Vec<RwMatrix> = c
            .frames
            .ids()
            .collect::<Vec<_>>()
            .into_iter()
            .map(|f| c.frames.get_ltm(f).unwrap())
            .collect();
        hanim::with_frame_hierarchy(&mut c.frames, hf, |h, frames| {
            assert_eq!(h.parent_frame(), Some(hf));
            h.attach(frames)?;
            let nodes = h.nodes().to_vec();
            assert!(nodes.iter().all(|n| n.frame.is_some()), "{rel}");
            // The hierarchy's frame is the root bone's (hanim1, hanimsub, GTA) or, in
            // hanim2's files, an untagged identity frame just above it.
            let root_parent = if nodes[0].frame == Some(hf) {
                frames.parent(hf)?
            } else {
                assert_eq!(hanim::frame_get_id(frames, hf)?, -1, "{rel}");
                assert_eq!(
                    *frames.matrix(hf)?,
                    RwMatrix {
                        flags: 3,
                        ..RwMatrix::IDENTITY
                    }
                );
                Some(hf)
            };
            for (i, p) in h.parent_indices()?.into_iter().enumerate() {
                let fp = frames.parent(nodes[i].frame.unwrap())?;
                match p {
                    Some(p) => assert_eq!(fp, nodes[p].frame, "{rel}: node {i}"),
                    None => assert_eq!(fp, root_parent, "{rel}: node {i}"),
                }
            }
            let locals: Vec<RwMatrix> = nodes
                .iter()
                .map(|n| *frames.matrix(n.frame.unwrap()).unwrap())
                .collect();
            h.set_flags(flags::UPDATE_LTMS);
            h.update_matrices(frames, &locals)?;
            for (n, m) in nodes.iter().zip(h.matrix_array().unwrap()) {
                let want = &ltms[n.frame.unwrap().index()];
                let tol = 1e-4 * (1.0 + want.pos.length());
                assert!(mclose(m, want, tol), "{rel}: node {}", n.id);
                assert!(mclose(&frames.get_ltm(n.frame.unwrap())?, m, 0.0));
            }
            Ok(())
        })
        .unwrap();
    }
}

/// The hanimsub example's sub-hierarchies (at bone IDs 1023 and 1077 of tophalf.dff) span
/// exactly the frame subtrees of those bones, their root parent is the bone's parent frame,
/// and updating them after the main hierarchy from the frames' modelling matrices leaves the
/// matrices equal to the LTMs.
#[test]
fn corpus_hanimsub_sub_hierarchies() {
    let Some(root) = corpus() else { return };
    let e = engine();
    let mut c = read_clump(&root, "rwsdk37/examples/hanimsub/models/tophalf.dff", &e);
    let hf = hanim::clump_find_hierarchy(&c).unwrap();
    hanim::with_frame_hierarchy(&mut c.frames, hf, |h, frames| {
        h.attach(frames)?;
        let locals: Vec<RwMatrix> = h
            .nodes()
            .iter()
            .map(|n| *frames.matrix(n.frame.unwrap()).unwrap())
            .collect();
        h.update_matrices(frames, &locals)?;
        let before = h.matrix_array().unwrap().to_vec();
        for id in [1023, 1077] {
            let start = h.id_get_index(id).expect("bone ID");
            let sub = h.create_sub_hierarchy(start, h.flags(), -1)?;
            let bone = h.nodes()[start].frame.unwrap();
            assert_eq!(sub.parent_frame(), Some(bone));
            assert_eq!(sub.num_nodes(), frames.count(bone)?, "bone {id}");
            let parent = sub.root_parent_offset().unwrap();
            assert_eq!(Some(h.nodes()[parent].frame.unwrap()), frames.parent(bone)?);
            let range = start..start + sub.num_nodes();
            sub.update_matrices(h, frames, &locals[range])?;
        }
        for (a, b) in h.matrix_array().unwrap().iter().zip(&before) {
            assert!(mclose(a, b, 1e-3));
        }
        Ok(())
    })
    .unwrap();
}

/// Each corpus hierarchy's stream data: version 0x100, flags 0, maximum keyframe size 36,
/// node index = position; the data is typed in every frame but the clump's.
#[test]
fn corpus_hanim_chunks_decode() {
    let Some(root) = corpus() else { return };
    let e = engine();
    for rel in CLUMPS {
        let c = read_clump(&root, rel, &e);
        let h = hanim::clump_get_hierarchy(&c).unwrap();
        assert_eq!(h.flags(), 0, "{rel}");
        assert_eq!(h.max_keyframe_size(), 36);
        assert!(h
            .nodes()
            .iter()
            .enumerate()
            .all(|(i, n)| n.index == i as i32));
        let tagged = c
            .frames
            .ids()
            .filter(|&f| hanim::frame_get_id(&c.frames, f).unwrap() != -1)
            .count();
        assert_eq!(
            h.num_nodes(),
            tagged,
            "{rel}: one node per tagged bone frame"
        );
        for f in c.frames.ids().skip(1) {
            let d = c.frames.get(f).unwrap().extension.get::<HAnimFrame>();
            assert!(d.is_some(), "{rel}: frame {}", f.0);
            let data: &dyn PluginData = d.unwrap();
            assert!(data.as_any().is::<HAnimFrame>());
        }
    }
}
