//! Acceptance tests of RpSkin (seed chapter 15; spec §7 tests 1–9, 36, 40 and the skin rules
//! R-SK, R-IBM), the skin stream on the corpus, and hostile input.

use std::path::PathBuf;

use glam::{Affine3A, Quat, Vec3};
use proptest::prelude::*;
use rw_anim::hanim::{self, flags, Hierarchy, NodePose};
use rw_anim::skin::{
    self, pack_indices, unpack_index, BonePalette, MatrixWeights, Skin, SkinGeometryCodec,
    SkinType, SkinningJob, SplitData,
};
use rw_core::clump::Clump;
use rw_core::frame::{FrameId, Frames};
use rw_core::geometry::{flags as gflags, Geometry};
use rw_core::matrix::CombineOp;
use rw_core::plugin::{ExtData, StreamCodec};
use rw_core::stream::{ReadCtx, Reader, Writer};
use rw_core::types::{RwMatrix, V3d};
use rw_core::{Engine, Object, RwFile};

// ---------------------------------------------------------------------------------------
// Helpers

/// The corpus folder: `$RWKIT_CORPUS`, else `../../../shared/corpus` from this crate; `None`
/// (with a loud notice) when absent.
fn corpus() -> Option<PathBuf> {
    rw_corpus::root()
}

/// The corpus clumps with skins, and their skinned geometry counts.
const SKINNED: [(&str, usize); 5] = [
    ("rwsdk37/examples/hanim1/models/clump.dff", 12),
    ("rwsdk37/examples/hanim2/models/base.dff", 1),
    ("rwsdk37/examples/hanim2/models/delta.dff", 1),
    ("rwsdk37/examples/hanimsub/models/tophalf.dff", 1),
    ("gta/wuzimu.dff", 1),
];

fn engine() -> Engine {
    let mut e = Engine::init();
    hanim::attach(&mut e).unwrap();
    skin::attach(&mut e).unwrap();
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

fn skin_job(
    palette: &BonePalette,
    skin: &Skin,
    positions: &[V3d],
    normals: &[V3d],
) -> (Vec<V3d>, Vec<V3d>) {
    let mut op = vec![V3d::ZERO; positions.len()];
    let mut on = vec![V3d::ZERO; normals.len()];
    SkinningJob {
        palette,
        weights: skin.vertex_bone_weights(),
        indices: skin.vertex_bone_indices(),
        positions,
        normals,
        out_positions: &mut op,
        out_normals: &mut on,
    }
    .run()
    .unwrap();
    (op, on)
}

fn test2_skin() -> Skin {
    let w = [
        MatrixWeights::new([1.0, 0.0, 0.0, 0.0]),
        MatrixWeights::new([0.5, 0.5, 0.0, 0.0]),
        MatrixWeights::new([0.7, 0.3, 0.0, 0.0]),
    ];
    let i = [
        pack_indices(0, 0, 0, 0),
        pack_indices(0, 1, 0, 0),
        pack_indices(1, 0, 0, 0),
    ];
    let ibms = [t(0.0, -1.0, 0.0), t(0.0, -2.0, 0.0)];
    Skin::create(3, 2, &w, &i, &ibms).unwrap()
}

// ---------------------------------------------------------------------------------------
// §7 tests 1–9

/// Test 1 (R-SK-4): `PACK(1,2,3,4)` = 0x04030201; slot j unpacks to j+1.
#[test]
fn t01_pack_macro() {
    let p = pack_indices(1, 2, 3, 4);
    assert_eq!(p, 0x0403_0201);
    for j in 0..4 {
        assert_eq!(unpack_index(p, j), j as u8 + 1);
    }
}

/// Test 2 (§2.1 accessors, R-SK-6): the getters return the inputs; maxWeights 2, used bones
/// {0, 1}.
#[test]
fn t02_skin_create_and_query() {
    let s = test2_skin();
    assert_eq!(s.num_bones(), 2);
    assert_eq!(s.num_vertices(), 3);
    assert_eq!(
        s.vertex_bone_weights()[2],
        MatrixWeights::new([0.7, 0.3, 0.0, 0.0])
    );
    assert_eq!(
        s.vertex_bone_indices(),
        &[0, pack_indices(0, 1, 0, 0), pack_indices(1, 0, 0, 0)]
    );
    assert_eq!(
        s.skin_to_bone_matrices(),
        &[t(0.0, -1.0, 0.0), t(0.0, -2.0, 0.0)]
    );
    assert_eq!(s.max_weights(), 2);
    assert_eq!(s.used_bones(), &[0, 1]);
    assert!(!s.is_split());
}

/// Test 3 (R-SK-2): weights [1, 0, 0.5, 0] with bone 2 at T(10,0,0): only the bone in byte
/// 0 counts, and the vertex comes out exactly as it went in.
#[test]
fn t03_zero_weight_termination() {
    let w = [MatrixWeights::new([1.0, 0.0, 0.5, 0.0])];
    let i = [pack_indices(0, 1, 2, 0)];
    let ibms = [RwMatrix::IDENTITY; 3];
    let s = Skin::create(1, 3, &w, &i, &ibms).unwrap();
    assert_eq!(s.max_weights(), 1);
    assert_eq!(s.used_bones(), &[0]);
    let pal =
        BonePalette::from_rw_matrices(&[RwMatrix::IDENTITY, RwMatrix::IDENTITY, t(10.0, 0.0, 0.0)])
            .unwrap();
    let p = [V3d::new(1.25, -2.5, 3.75)];
    let n = [V3d::new(0.0, 0.6, 0.8)];
    let (op, on) = skin_job(&pal, &s, &p, &n);
    assert_eq!(op[0], p[0]);
    assert!(close(on[0], n[0], 1e-7));
    // The scalar reference agrees.
    let mut sp = [V3d::ZERO];
    let mut sn = [V3d::ZERO];
    SkinningJob {
        palette: &pal,
        weights: s.vertex_bone_weights(),
        indices: s.vertex_bone_indices(),
        positions: &p,
        normals: &n,
        out_positions: &mut sp,
        out_normals: &mut sn,
    }
    .run_scalar()
    .unwrap();
    assert_eq!(sp[0], p[0]);
}

/// Test 4 (R-IBM-3): the seed's IBM code with bone LTM T(0,2,0) and root LTM T(0,1,0) gives
/// T(0,−1,0).
#[test]
fn t04_ibm_per_the_seed_code() {
    let ibm = skin::inverse_bone_matrix(&t(0.0, 2.0, 0.0), &t(0.0, 1.0, 0.0)).unwrap();
    assert!(close(ibm.pos, V3d::new(0.0, -1.0, 0.0), 1e-6));
    assert!(
        close(ibm.right, V3d::X, 1e-6)
            && close(ibm.up, V3d::Y, 1e-6)
            && close(ibm.at, V3d::Z, 1e-6)
    );
    let mut singular = RwMatrix::IDENTITY;
    singular.up = V3d::ZERO;
    assert!(skin::inverse_bone_matrix(&singular, &RwMatrix::IDENTITY).is_err());
}

/// A posed three-bone chain under an atomic frame: frames A (atomic) → B0 → B1 → B2 tagged
/// 1, 2, 3, a hierarchy on B0 attached to them, a skin whose IBMs come from the bind LTMs in
/// the atomic's space, and vertices around the bones.
struct Chain {
    frames: Frames,
    atomic: FrameId,
    bones: [FrameId; 3],
    skin: Skin,
    rest: Vec<V3d>,
    normals: Vec<V3d>,
}

fn chain(hierarchy_flags: u32) -> Chain {
    let mut frames = Frames::new();
    let a = frames.create().unwrap();
    frames.rotate(a, V3d::Z, 30.0, CombineOp::Replace).unwrap();
    frames
        .translate(a, V3d::new(5.0, 0.0, 0.0), CombineOp::Postconcat)
        .unwrap();
    let bones = [
        frames.create().unwrap(),
        frames.create().unwrap(),
        frames.create().unwrap(),
    ];
    frames.add_child(a, bones[0]).unwrap();
    frames.add_child(bones[0], bones[1]).unwrap();
    frames.add_child(bones[1], bones[2]).unwrap();
    frames
        .translate(bones[0], V3d::new(0.0, 1.0, 0.0), CombineOp::Replace)
        .unwrap();
    frames
        .rotate(bones[1], V3d::X, 45.0, CombineOp::Replace)
        .unwrap();
    frames
        .translate(bones[1], V3d::new(0.0, 2.0, 0.0), CombineOp::Postconcat)
        .unwrap();
    frames
        .rotate(bones[2], V3d::Y, 10.0, CombineOp::Replace)
        .unwrap();
    frames
        .translate(bones[2], V3d::new(0.0, 0.0, 3.0), CombineOp::Postconcat)
        .unwrap();
    for (i, &b) in bones.iter().enumerate() {
        hanim::frame_set_id(&mut frames, b, i as i32 + 1).unwrap();
    }
    let node_flags = hanim::node_flags_from_parents(&[-1, 0, 1]).unwrap();
    let h = Hierarchy::create(3, Some(&node_flags), Some(&[1, 2, 3]), hierarchy_flags, 36).unwrap();
    hanim::frame_set_hierarchy(&mut frames, bones[0], Some(h)).unwrap();
    hanim::with_frame_hierarchy(&mut frames, bones[0], |h, f| h.attach(f)).unwrap();
    let root = frames.get_ltm(a).unwrap();
    let ibms: Vec<RwMatrix> = bones
        .iter()
        .map(|&b| skin::inverse_bone_matrix(&frames.get_ltm(b).unwrap(), &root).unwrap())
        .collect();
    let rest: Vec<V3d> = (0..12)
        .map(|i| {
            V3d::new(
                i as f32 * 0.3 - 1.0,
                (i % 5) as f32 * 1.1,
                (i % 3) as f32 - 0.5,
            )
        })
        .collect();
    let normals: Vec<V3d> = (0..12)
        .map(|i| V3d::new((i % 2) as f32, 1.0, (i % 4) as f32 * 0.5).normalize())
        .collect();
    let weights: Vec<MatrixWeights> = (0..12)
        .map(|i| match i % 3 {
            0 => MatrixWeights::new([1.0, 0.0, 0.0, 0.0]),
            1 => MatrixWeights::new([0.6, 0.4, 0.0, 0.0]),
            _ => MatrixWeights::new([0.5, 0.3, 0.2, 0.0]),
        })
        .collect();
    let indices: Vec<u32> = (0..12)
        .map(|i| pack_indices((i % 3) as u8, ((i + 1) % 3) as u8, ((i + 2) % 3) as u8, 0))
        .collect();
    let skin = Skin::create(12, 3, &weights, &indices, &ibms).unwrap();
    Chain {
        frames,
        atomic: a,
        bones,
        skin,
        rest,
        normals,
    }
}

/// The local pose of a frame's modelling matrix (rotation + translation).
fn pose_of(m: &RwMatrix) -> NodePose {
    let m3 = glam::Mat3::from_cols(m.right, m.up, m.at);
    NodePose {
        rotation: Quat::from_mat3(&m3),
        translation: m.pos,
    }
}

fn skin_chain(c: &mut Chain) -> (Vec<V3d>, Vec<V3d>) {
    let (skin, atomic) = (&c.skin, c.atomic);
    let pal = hanim::with_frame_hierarchy(&mut c.frames, c.bones[0], |h, f| {
        BonePalette::for_hierarchy(skin, h, f, atomic)
    })
    .unwrap();
    skin_job(&pal, &c.skin, &c.rest, &c.normals)
}

/// Test 5 (R-IBM-4): with IBMs from the bind LTMs and keyframes equal to the bind locals,
/// UpdateMatrices + skinning gives back every rest vertex.
#[test]
fn t05_bind_pose_identity() {
    let mut c = chain(0);
    let poses: Vec<NodePose> = c
        .bones
        .iter()
        .map(|&b| pose_of(c.frames.matrix(b).unwrap()))
        .collect();
    hanim::with_frame_hierarchy(&mut c.frames, c.bones[0], |h, f| {
        h.update_matrices_from_poses(f, &poses)
    })
    .unwrap();
    let (op, on) = skin_chain(&mut c);
    for (i, (p, r)) in op.iter().zip(&c.rest).enumerate() {
        assert!(close(*p, *r, 1e-4), "vertex {i}: {p} vs {r}");
    }
    for (n, r) in on.iter().zip(&c.normals) {
        assert!(close(*n, *r, 1e-4), "{n} vs {r}");
    }
}

/// Test 6: one bone keyed Rotate(Z, 90°), vertex (1,0,0) with weight 1 → (0,1,0).
#[test]
fn t06_single_bone_rotation() {
    let mut frames = Frames::new();
    let f = frames.create().unwrap();
    let mut h = Hierarchy::create(1, Some(&[hanim::POP_PARENT_MATRIX]), Some(&[0]), 0, 36).unwrap();
    h.set_parent_frame(Some(f));
    let q = Quat::from_rotation_z(90f32.to_radians());
    h.update_matrices_from_poses(
        &mut frames,
        &[NodePose {
            rotation: q,
            translation: V3d::ZERO,
        }],
    )
    .unwrap();
    let skin = Skin::create(
        1,
        1,
        &[MatrixWeights::new([1.0, 0.0, 0.0, 0.0])],
        &[0],
        &[RwMatrix::IDENTITY],
    )
    .unwrap();
    let pal = BonePalette::for_hierarchy(&skin, &h, &mut frames, f).unwrap();
    let (op, on) = skin_job(&pal, &skin, &[V3d::X], &[V3d::X]);
    assert!(close(op[0], V3d::Y, 1e-6), "{}", op[0]);
    assert!(close(on[0], V3d::Y, 1e-6));
}

/// Test 7: bones at T(2,0,0) and T(0,2,0) relative to the bind pose, weights 0.5/0.5 → the
/// vertex moves by (1,1,0).
#[test]
fn t07_two_bone_weighting() {
    let skin = Skin::create(
        1,
        2,
        &[MatrixWeights::new([0.5, 0.5, 0.0, 0.0])],
        &[pack_indices(0, 1, 0, 0)],
        &[RwMatrix::IDENTITY; 2],
    )
    .unwrap();
    let pal =
        BonePalette::skin_matrices(&skin, &[t(2.0, 0.0, 0.0), t(0.0, 2.0, 0.0)], None).unwrap();
    let v = V3d::new(3.0, 4.0, 5.0);
    let (op, _) = skin_job(&pal, &skin, &[v], &[]);
    assert!(close(op[0], v + V3d::new(1.0, 1.0, 0.0), 1e-6), "{}", op[0]);
}

/// Test 8 (R-IBM-4, R-HT-3): hierarchy on root-bone frame R whose parent F is the atomic's
/// frame at T(100,0,0): the same pose skinned with and without LOCALSPACEMATRICES gives the
/// same vertices; M[0].pos.x is 101 without the flag and 1 with it.
#[test]
fn t08_local_space_equivalence() {
    let run = |local: bool| {
        let mut frames = Frames::new();
        let f = frames.create().unwrap();
        frames
            .translate(f, V3d::new(100.0, 0.0, 0.0), CombineOp::Replace)
            .unwrap();
        let r = frames.create().unwrap();
        let c = frames.create().unwrap();
        frames.add_child(f, r).unwrap();
        frames.add_child(r, c).unwrap();
        frames
            .translate(r, V3d::new(1.0, 0.0, 0.0), CombineOp::Replace)
            .unwrap();
        frames
            .translate(c, V3d::new(0.0, 1.0, 0.0), CombineOp::Replace)
            .unwrap();
        let fl = if local {
            flags::LOCAL_SPACE_MATRICES
        } else {
            0
        };
        let mut h = Hierarchy::create(2, Some(&[0, 1]), Some(&[1, 2]), fl, 36).unwrap();
        h.set_parent_frame(Some(r));
        let skin_space = frames.get_ltm(f).unwrap();
        let ibms = [
            skin::inverse_bone_matrix(&frames.get_ltm(r).unwrap(), &skin_space).unwrap(),
            skin::inverse_bone_matrix(&frames.get_ltm(c).unwrap(), &skin_space).unwrap(),
        ];
        let w = [
            MatrixWeights::new([1.0, 0.0, 0.0, 0.0]),
            MatrixWeights::new([0.5, 0.5, 0.0, 0.0]),
        ];
        let skin = Skin::create(2, 2, &w, &[0, pack_indices(1, 0, 0, 0)], &ibms).unwrap();
        // Pose: the child turned 90° about Z.
        let mut child = t(0.0, 1.0, 0.0);
        child.rotate(V3d::Z, 90.0, CombineOp::Preconcat).unwrap();
        h.update_matrices(&mut frames, &[t(1.0, 0.0, 0.0), child])
            .unwrap();
        let m0 = h.matrix_array().unwrap()[0].pos.x;
        let pal = BonePalette::for_hierarchy(&skin, &h, &mut frames, f).unwrap();
        let (op, _) = skin_job(
            &pal,
            &skin,
            &[V3d::new(1.0, 0.0, 0.0), V3d::new(1.0, 2.0, 0.0)],
            &[],
        );
        (m0, op)
    };
    let (m_world, world) = run(false);
    let (m_local, local) = run(true);
    assert!((m_world - 101.0).abs() < 1e-5);
    assert!((m_local - 1.0).abs() < 1e-6);
    for (a, b) in world.iter().zip(&local) {
        assert!(close(*a, *b, 1e-4), "{a} vs {b}");
    }
    // And the pose did something: the second vertex moved.
    assert!(!close(world[1], V3d::new(1.0, 2.0, 0.0), 1e-2));
}

/// Test 9 (§4.5): the test-2 skin streams as 4+2+12+48+128+12 = 206 bytes with info word
/// 0x00020202, and reads back equal.
#[test]
fn t09_skin_stream_round_trip() {
    let e = engine();
    let g = Geometry::new(3, 0, gflags::POSITIONS).unwrap();
    let s = test2_skin();
    let mut w = Writer::new();
    assert!(SkinGeometryCodec.write(&s, &g, &mut w).unwrap());
    let bytes = w.into_bytes();
    assert_eq!(bytes.len(), 206);
    assert_eq!(
        u32::from_le_bytes(bytes[0..4].try_into().unwrap()),
        0x0002_0202
    );
    assert_eq!(&bytes[4..6], &[0, 1]);
    let mut ctx = ReadCtx::new(&e);
    let mut r = Reader::new(&bytes, 0);
    let back = SkinGeometryCodec.read(&mut r, &g, &mut ctx).unwrap();
    assert!(r.is_empty());
    assert_eq!(back.as_any().downcast_ref::<Skin>(), Some(&s));
}

// ---------------------------------------------------------------------------------------
// Split data and the old layout

/// Split data (§4.5) streams `numBones + 2·numMeshes + 2·rleSize` extra bytes and reads back
/// equal; invalid split data is refused.
#[test]
fn split_data_round_trip() {
    let e = engine();
    let g = Geometry::new(3, 0, gflags::POSITIONS).unwrap();
    let mut s = test2_skin();
    let split = SplitData {
        bone_limit: 1,
        remap_indices: vec![0, 1],
        rle_count: vec![(0, 1), (1, 1)],
        rle: vec![(0, 1), (1, 1)],
    };
    s.set_split_data(split.clone()).unwrap();
    assert!(s.is_split());
    let mut w = Writer::new();
    SkinGeometryCodec.write(&s, &g, &mut w).unwrap();
    let bytes = w.into_bytes();
    assert_eq!(bytes.len(), 206 + 2 + 4 + 4);
    let mut ctx = ReadCtx::new(&e);
    let back = SkinGeometryCodec
        .read(&mut Reader::new(&bytes, 0), &g, &mut ctx)
        .unwrap();
    let back = back.as_any().downcast_ref::<Skin>().unwrap();
    assert_eq!(back.split_data(), &split);
    assert_eq!(back, &s);
    let mut bad = split.clone();
    bad.remap_indices.pop();
    assert!(s.set_split_data(bad).is_err());
    assert!(s
        .set_split_data(SplitData {
            bone_limit: 0,
            remap_indices: vec![],
            rle_count: vec![],
            rle: vec![(0, 1)],
        })
        .is_err());
}

/// The pre-3.4 layout (no used-bone list, a marker word before each matrix, no split data)
/// is read, its derived values computed, and written back byte for byte.
#[test]
fn old_format_read_compat() {
    let e = engine();
    let g = Geometry::new(3, 0, gflags::POSITIONS).unwrap();
    let s = test2_skin();
    let mut b = vec![2u8, 0, 0, 0];
    for i in s.vertex_bone_indices() {
        b.extend(i.to_le_bytes());
    }
    for w in s.vertex_bone_weights() {
        for x in w.to_array() {
            b.extend(x.to_le_bytes());
        }
    }
    for m in s.skin_to_bone_matrices() {
        b.extend(0xDEAD_DEADu32.to_le_bytes());
        for (row, tail) in [(m.right, 3u32), (m.up, 0), (m.at, 0), (m.pos, 0)] {
            for x in row.to_array() {
                b.extend(x.to_le_bytes());
            }
            b.extend(tail.to_le_bytes());
        }
    }
    assert_eq!(b.len(), 4 + 3 * 20 + 2 * 68);
    let mut ctx = ReadCtx::new(&e);
    let back = SkinGeometryCodec
        .read(&mut Reader::new(&b, 0), &g, &mut ctx)
        .unwrap();
    let sk = back.as_any().downcast_ref::<Skin>().unwrap();
    assert_eq!(sk.max_weights(), 2);
    assert_eq!(sk.used_bones(), &[0, 1]);
    assert_eq!(sk.vertex_bone_weights(), s.vertex_bone_weights());
    assert_eq!(sk.skin_to_bone_matrices()[1].pos, V3d::new(0.0, -2.0, 0.0));
    let mut w = Writer::new();
    SkinGeometryCodec.write(sk, &g, &mut w).unwrap();
    assert_eq!(w.into_bytes(), b);
}

// ---------------------------------------------------------------------------------------
// Test 36 (skin part) and test 40

/// Test 36 (R-HT-6): a NOMATRICES hierarchy has no matrix array but its update drives the
/// frames; skinning from the frames' LTMs gives the same vertices as with a matrix array.
#[test]
fn t36_nomatrices_skin_from_frame_ltms() {
    let posed = |c: &Chain| -> Vec<NodePose> {
        c.bones
            .iter()
            .enumerate()
            .map(|(i, &b)| {
                let mut p = pose_of(c.frames.matrix(b).unwrap());
                if i == 1 {
                    p.rotation = Quat::from_rotation_y(0.4) * p.rotation;
                }
                p
            })
            .collect()
    };
    let mut with = chain(0);
    let poses = posed(&with);
    hanim::with_frame_hierarchy(&mut with.frames, with.bones[0], |h, f| {
        h.update_matrices_from_poses(f, &poses)
    })
    .unwrap();
    let (a, an) = skin_chain(&mut with);

    let mut without = chain(flags::NO_MATRICES | flags::UPDATE_LTMS);
    assert!(
        hanim::frame_get_hierarchy(&without.frames, without.bones[0])
            .unwrap()
            .matrix_array()
            .is_none()
    );
    hanim::with_frame_hierarchy(&mut without.frames, without.bones[0], |h, f| {
        h.update_matrices_from_poses(f, &poses)
    })
    .unwrap();
    let (b, bn) = skin_chain(&mut without);
    for (x, y) in a.iter().zip(&b).chain(an.iter().zip(&bn)) {
        assert!(close(*x, *y, 1e-4), "{x} vs {y}");
    }
    // Same with modelling-matrix updates (the frames resynchronise their LTMs).
    let mut modelling = chain(flags::NO_MATRICES | flags::UPDATE_MODELLING_MATRICES);
    hanim::with_frame_hierarchy(&mut modelling.frames, modelling.bones[0], |h, f| {
        h.update_matrices_from_poses(f, &poses)
    })
    .unwrap();
    let (c, _) = skin_chain(&mut modelling);
    for (x, y) in a.iter().zip(&c) {
        assert!(close(*x, *y, 1e-4), "{x} vs {y}");
    }
    // Unattached nodes cannot give LTMs.
    let mut h = Hierarchy::create(3, Some(&[0, 0, 1]), None, flags::NO_MATRICES, 36).unwrap();
    h.set_parent_frame(Some(without.bones[0]));
    assert!(
        BonePalette::for_hierarchy(&without.skin, &h, &mut without.frames, without.atomic).is_err()
    );
}

/// A cube clump with a skin (the upper vertices split over bones 1 and 0, the others on bone
/// 1), a hierarchy on the clump frame's first child, frame IDs, and rights asking for MATFX.
fn skinned_cube() -> Clump {
    let mut c = rw_core::sample::cube_clump().unwrap();
    let root = FrameId(0);
    let b0 = c.frames.create().unwrap();
    let b1 = c.frames.create().unwrap();
    c.frames.add_child(root, b0).unwrap();
    c.frames.add_child(b0, b1).unwrap();
    c.frames
        .translate(b1, V3d::new(0.0, 0.5, 0.0), CombineOp::Replace)
        .unwrap();
    hanim::frame_set_id(&mut c.frames, b0, 100).unwrap();
    hanim::frame_set_id(&mut c.frames, b1, 101).unwrap();
    let h = Hierarchy::create(2, Some(&[0, 1]), Some(&[100, 101]), flags::UPDATE_LTMS, 36).unwrap();
    hanim::frame_set_hierarchy(&mut c.frames, b0, Some(h)).unwrap();
    let ltm_root = c.frames.get_ltm(root).unwrap();
    let ibms = [
        skin::inverse_bone_matrix(&c.frames.get_ltm(b0).unwrap(), &ltm_root).unwrap(),
        skin::inverse_bone_matrix(&c.frames.get_ltm(b1).unwrap(), &ltm_root).unwrap(),
    ];
    let g = &mut c.geometries_mut()[0];
    let verts = g.morph_targets[0].vertices.clone();
    let w: Vec<MatrixWeights> = verts
        .iter()
        .map(|v| {
            if v.y > 0.0 {
                MatrixWeights::new([0.75, 0.25, 0.0, 0.0])
            } else {
                MatrixWeights::new([1.0, 0.0, 0.0, 0.0])
            }
        })
        .collect();
    let idx = vec![pack_indices(1, 0, 0, 0); verts.len()];
    let s = Skin::create(verts.len(), 2, &w, &idx, &ibms).unwrap();
    skin::geometry_set_skin(g, Some(s)).unwrap();
    c.atomics[0].set_pipeline(skin::SKIN_PLUGIN_ID, SkinType::MatFx.raw());
    c
}

/// Test 40 (§4.1, §4.6, R-HT-10): a skinned DFF whose rights ask for MATFX, loaded without
/// MatFX: the skin is there, the hierarchy is found on the clump frame's first child, the
/// type is demoted to GENERIC, the hierarchy link is empty until set; writing and reading
/// again keeps the skin, hierarchy and IDs (and the file bytes).
#[test]
fn t40_clump_integration() {
    let e = engine();
    let mut w = Writer::new();
    skinned_cube().write(&e, &mut w).unwrap();
    let bytes = w.into_bytes();
    let read = RwFile::read(&bytes, &e).unwrap();
    assert!(
        read.diagnostics.iter().all(|d| !d.invalid),
        "{:?}",
        read.diagnostics
    );
    let mut c = read.file.clump().unwrap().clone();
    let skin = skin::geometry_get_skin(c.atomic_geometry(0).unwrap()).expect("skin read");
    assert_eq!(skin.num_bones(), 2);
    let hf = hanim::clump_find_hierarchy(&c).unwrap();
    assert_eq!(hf, FrameId(1));
    assert_eq!(c.frames.parent(hf).unwrap(), Some(FrameId(0)));
    let h = hanim::clump_get_hierarchy(&c).unwrap();
    assert_eq!(h.parent_frame(), Some(hf));
    assert_eq!(h.flags(), flags::UPDATE_LTMS);
    assert_eq!(
        h.nodes().iter().map(|n| n.id).collect::<Vec<_>>(),
        vec![100, 101]
    );
    assert!(h.nodes().iter().all(|n| n.frame.is_none()));
    assert_eq!(hanim::frame_get_id(&c.frames, FrameId(2)).unwrap(), 101);
    assert_eq!(skin::clump_atomic_get_type(&c, 0), SkinType::Generic);
    assert_eq!(
        c.atomics[0].pipeline().unwrap().extra_data,
        2,
        "the file keeps MATFX"
    );
    assert_eq!(skin::atomic_get_hierarchy(&c.atomics[0]), None);
    skin::atomic_set_hierarchy(&mut c.atomics[0], Some(hf));
    assert_eq!(skin::atomic_get_hierarchy(&c.atomics[0]), Some(hf));
    // Byte-identical rewrite, with the link set (it is not streamed).
    let again = RwFile {
        objects: vec![Object::Clump(Box::new(c.clone()))],
        trailing: vec![],
    };
    assert_eq!(again.to_bytes(&e).unwrap(), bytes);
    // Skinning in the bind pose gives the cube back.
    hanim::with_frame_hierarchy(&mut c.frames, hf, |h, f| h.attach(f)).unwrap();
    hanim::with_frame_hierarchy(&mut c.frames, hf, |h, f| {
        let locals: Vec<RwMatrix> = h
            .nodes()
            .iter()
            .map(|n| *f.matrix(n.frame.unwrap()).unwrap())
            .collect();
        h.update_matrices(f, &locals)
    })
    .unwrap();
    let sv = skin::clump_skin_atomic(&mut c, 0).unwrap();
    let g = c.atomic_geometry(0).unwrap();
    for (p, r) in sv.positions.iter().zip(&g.morph_targets[0].vertices) {
        assert!(close(*p, *r, 1e-5), "{p} vs {r}");
    }
    assert_eq!(sv.normals.len(), g.morph_targets[0].vertices.len());
    // Without a link, skinning is an error.
    skin::atomic_set_hierarchy(&mut c.atomics[0], None);
    assert!(skin::clump_skin_atomic(&mut c, 0).is_err());
    assert!(skin::clump_skin_atomic(&mut c, 5).is_err());
}

/// RpSkinAtomicSetType / GetType: GENERIC and demotion, NotSkinned, and the "always" rule for
/// atomics without a rights chunk (GENERIC iff the geometry has a skin).
#[test]
fn atomic_skin_type() {
    let e = engine();
    let mut c = skinned_cube();
    assert_eq!(
        skin::atomic_set_type(&mut c.atomics[0], SkinType::Toon, &e),
        SkinType::Generic
    );
    assert_eq!(c.atomics[0].pipeline().unwrap().extra_data, 1);
    assert_eq!(skin::clump_atomic_get_type(&c, 0), SkinType::Generic);
    assert_eq!(
        skin::atomic_set_type(&mut c.atomics[0], SkinType::NotSkinned, &e),
        SkinType::NotSkinned
    );
    assert!(c.atomics[0].pipeline().is_none());
    // An atomic with no skin data of its own: decided from the geometry.
    let plain = rw_core::atomic::Atomic::new(0, 0, rw_core::stream::LibraryId::DEFAULT);
    assert_eq!(
        skin::atomic_get_type(&plain, c.atomic_geometry(0)),
        SkinType::Generic
    );
    let cube = rw_core::sample::cube_clump().unwrap();
    assert_eq!(
        skin::atomic_get_type(&plain, cube.atomic_geometry(0)),
        SkinType::NotSkinned
    );
    assert_eq!(skin::clump_atomic_get_type(&cube, 7), SkinType::NotSkinned);
    // With MatFX attached, MATFX stays MATFX.
    let mut mfx = Engine::init();
    mfx.plugins_mut()
        .unwrap()
        .atomic
        .register(skin::MATFX_PLUGIN_ID)
        .unwrap();
    hanim::attach(&mut mfx).unwrap();
    skin::attach(&mut mfx).unwrap();
    assert!(skin::attach(&mut mfx).is_err(), "attached twice");
    assert_eq!(
        skin::atomic_set_type(&mut c.atomics[0], SkinType::MatFx, &mfx),
        SkinType::MatFx
    );
    let mut w = Writer::new();
    skinned_cube().write(&mfx, &mut w).unwrap();
    let back = RwFile::read(&w.into_bytes(), &mfx).unwrap();
    assert_eq!(
        skin::clump_atomic_get_type(back.file.clump().unwrap(), 0),
        SkinType::MatFx
    );
}

/// RpSkinGeometrySetSkin: the vertex count must match; None detaches and returns the skin.
#[test]
fn geometry_set_and_get_skin() {
    let mut g = Geometry::new(3, 0, gflags::POSITIONS).unwrap();
    assert!(skin::geometry_get_skin(&g).is_none());
    assert!(skin::geometry_set_skin(&mut g, Some(test2_skin()))
        .unwrap()
        .is_none());
    assert_eq!(skin::geometry_get_skin(&g), Some(&test2_skin()));
    let old = skin::geometry_set_skin(&mut g, None).unwrap();
    assert_eq!(old, Some(test2_skin()));
    assert!(skin::geometry_get_skin(&g).is_none());
    let mut g4 = Geometry::new(4, 0, gflags::POSITIONS).unwrap();
    assert!(skin::geometry_set_skin(&mut g4, Some(test2_skin())).is_err());
}

// ---------------------------------------------------------------------------------------
// Corpus

fn read_corpus(root: &std::path::Path, rel: &str, e: &Engine) -> (Vec<u8>, RwFile) {
    let bytes = std::fs::read(root.join(rel)).unwrap_or_else(|err| panic!("{rel}: {err}"));
    let read = RwFile::read(&bytes, e).unwrap_or_else(|err| panic!("{rel}: {err}"));
    let bad: Vec<_> = read.diagnostics.iter().filter(|d| d.invalid).collect();
    assert!(bad.is_empty(), "{rel}: {bad:?}");
    (bytes, read.file)
}

/// Every skinned corpus clump round-trips byte for byte with the skin and HAnim codecs
/// attached, and its skins and HAnim chunks are decoded (not kept raw).
#[test]
fn corpus_skinned_clumps_round_trip() {
    let Some(root) = corpus() else { return };
    let e = engine();
    for (rel, skins) in SKINNED {
        let (bytes, file) = read_corpus(&root, rel, &e);
        let c = file.clump().unwrap();
        let typed = c
            .geometries()
            .iter()
            .filter(|g| skin::geometry_get_skin(g).is_some())
            .count();
        assert_eq!(typed, skins, "{rel}");
        for g in c.geometries() {
            assert!(
                g.extension.raw(skin::SKIN_PLUGIN_ID).is_none(),
                "{rel}: raw skin"
            );
            if let Some(s) = skin::geometry_get_skin(g) {
                assert_eq!(s.num_vertices(), g.num_vertices as usize);
                s.validate_bone_indices().unwrap();
            }
        }
        let raw_hanim = c
            .frames
            .ids()
            .filter(|&f| {
                c.frames.get(f).unwrap().extension.entries.iter().any(|x| {
                    x.plugin_id == hanim::HANIM_PLUGIN_ID && matches!(x.data, ExtData::Raw(_))
                })
            })
            .count();
        assert_eq!(raw_hanim, 0, "{rel}");
        assert_eq!(
            file.to_bytes(&e).unwrap(),
            bytes,
            "{rel}: not byte-identical"
        );
        for a in 0..c.atomics.len() {
            assert_eq!(
                skin::clump_atomic_get_type(c, a),
                SkinType::Generic,
                "{rel}"
            );
        }
    }
}

/// Skinning every atomic of each skinned corpus clump in its bind pose (bones at the frames'
/// LTMs) reproduces the geometry's vertices within 1e-4 × its bounding radius, and its
/// normals within 1e-3 — through the streamed hierarchy updated from the frames' modelling
/// matrices, and through a NOMATRICES copy reading the frames' LTMs.
#[test]
fn corpus_bind_pose_skinning_reproduces_vertices() {
    let Some(root) = corpus() else { return };
    let e = engine();
    for (rel, _) in SKINNED {
        let (_, file) = read_corpus(&root, rel, &e);
        let mut c = file.clump().unwrap().clone();
        let hf = hanim::clump_find_hierarchy(&c).unwrap();
        let nomat = hanim::with_frame_hierarchy(&mut c.frames, hf, |h, f| {
            h.attach(f)?;
            assert!(
                h.nodes().iter().all(|n| n.frame.is_some()),
                "{rel}: unattached node"
            );
            let locals: Vec<RwMatrix> = h
                .nodes()
                .iter()
                .map(|n| *f.matrix(n.frame.unwrap()).unwrap())
                .collect();
            h.update_matrices(f, &locals)?;
            let mut copy = h.create_from_hierarchy(flags::NO_MATRICES, 36)?;
            copy.set_parent_frame(h.parent_frame());
            copy.attach(f)?;
            Ok(copy)
        })
        .unwrap();
        for a in 0..c.atomics.len() {
            skin::atomic_set_hierarchy(&mut c.atomics[a], Some(hf));
            let sv = skin::clump_skin_atomic(&mut c, a).unwrap();
            let frame = FrameId(c.atomics[a].frame as u32);
            let g = c.atomic_geometry(a).unwrap().clone();
            let mt = &g.morph_targets[0];
            let tol = 1e-4 * mt.bounding_sphere.radius.max(1e-3);
            let s = skin::geometry_get_skin(&g).unwrap();
            let pal = BonePalette::for_hierarchy(s, &nomat, &mut c.frames, frame).unwrap();
            let (np, _) = skin_job(&pal, s, &mt.vertices, &[]);
            for (i, ((p, q), r)) in sv.positions.iter().zip(&np).zip(&mt.vertices).enumerate() {
                assert!(
                    close(*p, *r, tol),
                    "{rel} atomic {a} vertex {i}: {p} vs {r}"
                );
                assert!(
                    close(*q, *r, tol),
                    "{rel} atomic {a} vertex {i} (NOMATRICES): {q} vs {r}"
                );
            }
            for (n, r) in sv.normals.iter().zip(&mt.normals) {
                let r = r.normalize_or_zero();
                if r != V3d::ZERO {
                    assert!(close(*n, r, 1e-3), "{rel} atomic {a}: normal {n} vs {r}");
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------------------
// Bad input

/// R-SK-1: weights that do not sum to one are accepted and used as a plain weighted sum.
#[test]
fn weights_not_summing_to_one_scale_the_result() {
    let s = Skin::create(
        1,
        1,
        &[MatrixWeights::new([0.5, 0.0, 0.0, 0.0])],
        &[0],
        &[RwMatrix::IDENTITY],
    )
    .unwrap();
    let pal = BonePalette::from_rw_matrices(&[RwMatrix::IDENTITY]).unwrap();
    let (op, on) = skin_job(
        &pal,
        &s,
        &[V3d::new(2.0, 4.0, 6.0)],
        &[V3d::new(0.0, 0.0, 3.0)],
    );
    assert_eq!(op[0], V3d::new(1.0, 2.0, 3.0));
    assert_eq!(on[0], V3d::Z, "normals are renormalised");
    let s2 = Skin::create(
        1,
        2,
        &[MatrixWeights::new([0.9, 0.9, 0.0, 0.0])],
        &[pack_indices(0, 1, 0, 0)],
        &[RwMatrix::IDENTITY; 2],
    )
    .unwrap();
    let pal2 = BonePalette::from_rw_matrices(&[RwMatrix::IDENTITY; 2]).unwrap();
    let (op, _) = skin_job(&pal2, &s2, &[V3d::ONE], &[]);
    assert!(close(op[0], V3d::splat(1.8), 1e-6));
}

/// RpSkinCreate refuses what RenderWare asserts on.
#[test]
fn create_rejects_bad_input() {
    let one = [MatrixWeights::new([1.0, 0.0, 0.0, 0.0])];
    let id = [RwMatrix::IDENTITY];
    assert!(Skin::create(0, 1, &[], &[], &id).is_err());
    assert!(Skin::create(1, 0, &one, &[0], &[]).is_err());
    assert!(Skin::create(1, 257, &one, &[0], &[RwMatrix::IDENTITY; 257]).is_err());
    assert!(
        Skin::create(2, 1, &one, &[0], &id).is_err(),
        "too few weights"
    );
    assert!(
        Skin::create(1, 1, &one, &[0, 0], &id).is_err(),
        "too many indices"
    );
    assert!(Skin::create(1, 1, &one, &[0], &[RwMatrix::IDENTITY; 2]).is_err());
    assert!(
        Skin::create(1, 1, &one, &[1], &id).is_err(),
        "bone index past the bones"
    );
    assert!(Skin::create(1, 1, &[MatrixWeights::new([0.0, 1.0, 0.0, 0.0])], &[0], &id).is_err());
    assert!(Skin::create(
        1,
        1,
        &[MatrixWeights::new([f32::NAN, 0.0, 0.0, 0.0])],
        &[0],
        &id
    )
    .is_err());
    // An index past the bones in a slot after the first zero weight is unused, hence fine.
    assert!(Skin::create(
        1,
        1,
        &[MatrixWeights::new([1.0, 0.0, 1.0, 0.0])],
        &[pack_indices(0, 0, 9, 9)],
        &id
    )
    .is_ok());
    // 256 bones can be created but not streamed (the count is a byte).
    let s = Skin::create(1, 256, &one, &[0], &[RwMatrix::IDENTITY; 256]).unwrap();
    let g = Geometry::new(1, 0, gflags::POSITIONS).unwrap();
    assert!(SkinGeometryCodec.write(&s, &g, &mut Writer::new()).is_err());
}

/// A streamed skin whose indices point past its bones reads fine, fails validation, and the
/// skinning job reports it instead of panicking (both the fast and the scalar path); a
/// palette of more than 256 bones and jobs with mismatched arrays are errors.
#[test]
fn bone_index_past_bones_is_an_error_not_a_panic() {
    let e = engine();
    let g = Geometry::new(3, 0, gflags::POSITIONS).unwrap();
    let mut w = Writer::new();
    SkinGeometryCodec.write(&test2_skin(), &g, &mut w).unwrap();
    let mut bytes = w.into_bytes();
    // Vertex 2's first bone (byte 0 of its packed indices) becomes 7.
    let at = 4 + 2 + 2 * 4;
    bytes[at] = 7;
    let mut ctx = ReadCtx::new(&e);
    let back = SkinGeometryCodec
        .read(&mut Reader::new(&bytes, 0), &g, &mut ctx)
        .unwrap();
    let s = back.as_any().downcast_ref::<Skin>().unwrap();
    assert!(s.validate_bone_indices().is_err());
    let pal = BonePalette::from_rw_matrices(&[RwMatrix::IDENTITY; 2]).unwrap();
    let p = [V3d::ONE; 3];
    for scalar in [false, true] {
        let mut op = [V3d::ZERO; 3];
        let job = SkinningJob {
            palette: &pal,
            weights: s.vertex_bone_weights(),
            indices: s.vertex_bone_indices(),
            positions: &p,
            normals: &[],
            out_positions: &mut op,
            out_normals: &mut [],
        };
        let r = if scalar { job.run_scalar() } else { job.run() };
        assert!(r.is_err());
    }
    assert!(BonePalette::new(&[Affine3A::IDENTITY; 257]).is_err());
    let mut op = [V3d::ZERO; 2];
    let job = SkinningJob {
        palette: &pal,
        weights: s.vertex_bone_weights(),
        indices: s.vertex_bone_indices(),
        positions: &p,
        normals: &[],
        out_positions: &mut op,
        out_normals: &mut [],
    };
    assert!(job.run().is_err(), "output too short");
    let mut op = [V3d::ZERO; 3];
    let mut on = [V3d::ZERO; 3];
    let job = SkinningJob {
        palette: &pal,
        weights: s.vertex_bone_weights(),
        indices: s.vertex_bone_indices(),
        positions: &p,
        normals: &[V3d::Z; 2],
        out_positions: &mut op,
        out_normals: &mut on,
    };
    assert!(job.validate().is_err(), "normals of the wrong length");
}

/// Counts past the chunk, truncations at every length, and negative split counts are
/// errors; inside a geometry the chunk then stays raw and the file still round-trips.
#[test]
fn hostile_skin_chunks_are_errors() {
    let e = engine();
    let g = Geometry::new(3, 0, gflags::POSITIONS).unwrap();
    let mut w = Writer::new();
    SkinGeometryCodec.write(&test2_skin(), &g, &mut w).unwrap();
    let good = w.into_bytes();
    for n in 0..good.len() {
        let mut ctx = ReadCtx::new(&e);
        let mut r = Reader::new(&good[..n], 0);
        let res = SkinGeometryCodec.read(&mut r, &g, &mut ctx);
        assert!(
            res.is_err() || !r.is_empty(),
            "truncated to {n} bytes accepted"
        );
    }
    let mut big = good.clone();
    big[0] = 200; // 200 bones in a 206-byte chunk
    let mut ctx = ReadCtx::new(&e);
    assert!(SkinGeometryCodec
        .read(&mut Reader::new(&big, 0), &g, &mut ctx)
        .is_err());
    let mut neg = good.clone();
    let n = neg.len();
    neg[n - 8..n - 4].copy_from_slice(&(-1i32).to_le_bytes());
    let mut ctx = ReadCtx::new(&e);
    assert!(SkinGeometryCodec
        .read(&mut Reader::new(&neg, 0), &g, &mut ctx)
        .is_err());
    // A geometry claiming a million vertices, or a negative count.
    let mut huge = Geometry::new(3, 0, gflags::POSITIONS).unwrap();
    huge.num_vertices = 1_000_000;
    let mut ctx = ReadCtx::new(&e);
    assert!(SkinGeometryCodec
        .read(&mut Reader::new(&good, 0), &huge, &mut ctx)
        .is_err());
    huge.num_vertices = -1;
    assert!(SkinGeometryCodec
        .read(&mut Reader::new(&good, 0), &huge, &mut ctx)
        .is_err());

    // In a clump: the hostile skin is kept raw with a diagnostic, the file round-trips.
    let clump = skinned_cube();
    let mut w = Writer::new();
    clump.write(&e, &mut w).unwrap();
    let mut bytes = w.into_bytes();
    let pos = bytes
        .windows(4)
        .position(|x| x == 0x116u32.to_le_bytes())
        .expect("skin chunk");
    bytes[pos + 12] = 250; // bone count
    let read = RwFile::read(&bytes, &e).unwrap();
    assert!(read.diagnostics.iter().any(|d| d.invalid));
    let c = read.file.clump().unwrap();
    assert!(c.geometries()[0]
        .extension
        .raw(skin::SKIN_PLUGIN_ID)
        .is_some());
    assert_eq!(read.file.to_bytes(&e).unwrap(), bytes);
}

struct Rng(u64);

impl Rng {
    fn unit(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Random skin payloads never panic the codec; whatever it accepts writes back
    /// byte for byte.
    #[test]
    fn random_skin_payloads_never_panic(
        data in proptest::collection::vec(any::<u8>(), 0..400),
        nv in 0i32..8,
    ) {
        let e = engine();
        let mut g = Geometry::new(0, 0, gflags::POSITIONS).unwrap();
        g.num_vertices = nv;
        let mut ctx = ReadCtx::new(&e);
        let mut r = Reader::new(&data, 0);
        if let Ok(d) = SkinGeometryCodec.read(&mut r, &g, &mut ctx) {
            if r.is_empty() {
                let mut w = Writer::new();
                SkinGeometryCodec.write(d.as_ref(), &g, &mut w).unwrap();
                prop_assert_eq!(w.into_bytes(), data);
            }
        }
    }

    /// The fast job equals the scalar reference on random skins (up to float rounding),
    /// with 0 to 4 leading weights, a non-zero weight after a zero, and odd vertex counts.
    #[test]
    fn fast_job_matches_scalar(seed in any::<u64>(), n in 1usize..150) {
        let mut r = Rng(seed | 1);
        let bones: Vec<Affine3A> = (0..5)
            .map(|_| Affine3A::from_rotation_translation(
                Quat::from_rotation_x(r.unit() * 3.0) * Quat::from_rotation_z(r.unit()),
                Vec3::new(r.unit(), r.unit(), r.unit()) * 4.0,
            ))
            .collect();
        let pal = BonePalette::new(&bones).unwrap();
        let mut weights = Vec::new();
        let mut indices = Vec::new();
        for i in 0..n {
            let k = i % 5;
            let mut w = [0.0f32; 4];
            for x in w.iter_mut().take(k) {
                *x = 0.05 + r.unit();
            }
            if k < 3 && i % 2 == 0 {
                w[3] = 0.5; // ignored: it follows a zero
            }
            weights.push(MatrixWeights::new(w));
            let mut b = || (r.unit() * 4.99) as u8;
            indices.push(pack_indices(b(), b(), b(), b()));
        }
        let p: Vec<V3d> = (0..n).map(|_| V3d::new(r.unit(), r.unit(), r.unit()) * 3.0).collect();
        let nr: Vec<V3d> = (0..n)
            .map(|_| V3d::new(r.unit() - 0.5, r.unit(), r.unit() - 0.5))
            .collect();
        let mut a = (vec![V3d::ZERO; n], vec![V3d::ZERO; n]);
        let mut b = (vec![V3d::ZERO; n], vec![V3d::ZERO; n]);
        SkinningJob { palette: &pal, weights: &weights, indices: &indices, positions: &p,
            normals: &nr, out_positions: &mut a.0, out_normals: &mut a.1 }.run().unwrap();
        SkinningJob { palette: &pal, weights: &weights, indices: &indices, positions: &p,
            normals: &nr, out_positions: &mut b.0, out_normals: &mut b.1 }.run_scalar().unwrap();
        for i in 0..n {
            prop_assert!(close(a.0[i], b.0[i], 1e-4), "{} {} {}", i, a.0[i], b.0[i]);
            prop_assert!(close(a.1[i], b.1[i], 1e-4), "{} {} {}", i, a.1[i], b.1[i]);
        }
        let mut c = vec![V3d::ZERO; n];
        SkinningJob { palette: &pal, weights: &weights, indices: &indices, positions: &p,
            normals: &[], out_positions: &mut c, out_normals: &mut [] }.run().unwrap();
        for (x, y) in c.iter().zip(&b.0) {
            prop_assert!(close(*x, *y, 1e-4));
        }
    }
}

/// An old-style skin chunk on an atomic (0x116 in the atomic's extension) is kept byte for
/// byte; the skin atomic plugin writes nothing for atomics without one.
#[test]
fn legacy_atomic_skin_chunk_is_kept() {
    let e = engine();
    let a = rw_core::atomic::Atomic::new(0, 0, rw_core::stream::LibraryId::DEFAULT);
    let payload: Vec<u8> = (0u8..40).collect();
    let mut ctx = ReadCtx::new(&e);
    let mut r = Reader::new(&payload, 0);
    let d = skin::SkinAtomicCodec.read(&mut r, &a, &mut ctx).unwrap();
    assert!(r.is_empty());
    let mut w = Writer::new();
    assert!(skin::SkinAtomicCodec.write(d.as_ref(), &a, &mut w).unwrap());
    assert_eq!(w.into_bytes(), payload);
    let mut b = a.clone();
    skin::atomic_set_hierarchy(&mut b, Some(FrameId(3)));
    let data = b.extension.get::<skin::SkinAtomic>().unwrap();
    assert!(!skin::SkinAtomicCodec
        .write(data, &b, &mut Writer::new())
        .unwrap());
}

/// Runs `run`, `run_portable` and `run_scalar` on the same inputs; returns their outputs
/// (positions, normals) and results.
#[allow(clippy::type_complexity)]
fn three_paths(
    pal: &BonePalette,
    weights: &[MatrixWeights],
    indices: &[u32],
    p: &[V3d],
    nr: &[V3d],
) -> [(Vec<V3d>, Vec<V3d>, bool); 3] {
    [0, 1, 2].map(|k| {
        let mut op = vec![V3d::splat(7.0); p.len()];
        let mut on = vec![V3d::splat(7.0); nr.len()];
        let job = SkinningJob {
            palette: pal,
            weights,
            indices,
            positions: p,
            normals: nr,
            out_positions: &mut op,
            out_normals: &mut on,
        };
        let ok = match k {
            0 => job.run(),
            1 => job.run_portable(),
            _ => job.run_scalar(),
        }
        .is_ok();
        (op, on, ok)
    })
}

/// The CPU-specific kernel of `SkinningJob::run` (AVX2 + FMA where the CPU has them) and the
/// portable path agree with each other and with the scalar reference, for every vertex count
/// from 1 to 70 (the kernel's groups of four and its last-vertex copy) and 1000, every
/// number of leading weights 0–4 (R-SK-2), with and without normals, and for zero normals
/// (normalised to zero).
#[test]
fn cpu_kernel_matches_portable_and_scalar_paths() {
    let mut r = Rng(0x1234_5678_9ABC_DEF1);
    let bones: Vec<Affine3A> = (0..7)
        .map(|_| {
            Affine3A::from_rotation_translation(
                Quat::from_rotation_y(r.unit() * 6.0) * Quat::from_rotation_x(r.unit() * 2.0),
                Vec3::new(r.unit(), r.unit(), r.unit()) * 8.0 - 4.0,
            )
        })
        .collect();
    let pal = BonePalette::new(&bones).unwrap();
    for n in (1..=70).chain([1000]) {
        let mut weights = Vec::new();
        let mut indices = Vec::new();
        for i in 0..n {
            let k = (i * 7 + n) % 6; // 0..=5; 5 counts as four
            let mut w = [0.0f32; 4];
            for x in w.iter_mut().take(k.min(4)) {
                *x = 0.05 + r.unit();
            }
            weights.push(MatrixWeights::new(w));
            let mut b = || (r.unit() * 6.99) as u8;
            indices.push(pack_indices(b(), b(), b(), b()));
        }
        let p: Vec<V3d> = (0..n)
            .map(|_| V3d::new(r.unit(), r.unit(), r.unit()) * 6.0 - 3.0)
            .collect();
        let mut nr: Vec<V3d> = (0..n)
            .map(|_| V3d::new(r.unit() - 0.5, r.unit() - 0.5, r.unit()))
            .collect();
        nr[n / 2] = V3d::ZERO;
        for normals in [&nr[..], &[]] {
            let [fast, portable, scalar] = three_paths(&pal, &weights, &indices, &p, normals);
            assert!(fast.2 && portable.2 && scalar.2);
            for i in 0..n {
                for (a, b) in [(&fast, &portable), (&fast, &scalar)] {
                    assert!(close(a.0[i], b.0[i], 1e-4), "n {n} vertex {i}");
                    if !normals.is_empty() {
                        assert!(close(a.1[i], b.1[i], 1e-5), "n {n} normal {i}");
                    }
                }
            }
            if !normals.is_empty() {
                assert_eq!(fast.1[n / 2], V3d::ZERO, "a zero normal stays zero");
            }
        }
    }
}

/// R-SK-2 in the kernels: slots after the first zero weight are ignored whatever they hold —
/// a NaN or infinite weight, a bone past the palette, a bone whose matrix is infinite — and a
/// used slot naming a bone past the palette is an error in every path.
#[test]
fn ignored_slots_cannot_leak_into_the_result() {
    let inf = Affine3A::from_scale(Vec3::splat(f32::INFINITY));
    let pal = BonePalette::new(&[Affine3A::from_translation(Vec3::X), inf]).unwrap();
    let weights = [
        MatrixWeights::new([1.0, 0.0, f32::NAN, 0.5]),
        MatrixWeights::new([0.5, 0.5, 0.0, f32::INFINITY]),
        MatrixWeights::new([1.0, 0.0, 1.0, 1.0]),
        MatrixWeights::new([0.0, 1.0, 1.0, 1.0]),
        MatrixWeights::new([1.0, 0.0, 0.0, 0.0]),
    ];
    let indices = [
        pack_indices(0, 1, 1, 1),
        pack_indices(0, 0, 1, 200),
        pack_indices(0, 200, 1, 1),
        pack_indices(1, 1, 1, 1),
        pack_indices(0, 255, 255, 255),
    ];
    let p = [V3d::new(1.0, 2.0, 3.0); 5];
    let nr = [V3d::new(0.0, 0.0, 2.0); 5];
    for (op, on, ok) in three_paths(&pal, &weights, &indices, &p, &nr) {
        assert!(ok);
        for i in [0, 1, 2, 4] {
            assert_eq!(op[i], V3d::new(2.0, 2.0, 3.0), "vertex {i}");
            assert_eq!(on[i], V3d::Z, "vertex {i}");
        }
        // A first weight of 0: nothing is used, the vertex collapses to the origin.
        assert_eq!(op[3], V3d::ZERO);
        assert_eq!(on[3], V3d::ZERO);
    }
    let used_past = [pack_indices(0, 2, 0, 0)];
    let w = [MatrixWeights::new([0.5, 0.5, 0.0, 0.0])];
    for (_, _, ok) in three_paths(&pal, &w, &used_past, &p[..1], &nr[..1]) {
        assert!(!ok, "bone 2 of a 2-bone palette is used");
    }
}

/// Jobs large enough for `run`'s streaming stores (131 072 vertices and more) agree with the
/// portable path and the scalar reference, with the outputs at every 4-byte offset modulo 16
/// (the kernel aligns them with a head of 0–3 vertices, or falls back when the two outputs'
/// offsets differ), a vertex count that is not a multiple of four, and mixed weight counts.
#[test]
fn large_jobs_match_portable_and_scalar_paths() {
    let mut r = Rng(0xFEED_FACE_CAFE_BEEF);
    let bones: Vec<Affine3A> = (0..64)
        .map(|_| {
            Affine3A::from_rotation_translation(
                Quat::from_rotation_z(r.unit() * 6.0) * Quat::from_rotation_x(r.unit() * 2.0),
                Vec3::new(r.unit(), r.unit(), r.unit()) * 8.0 - 4.0,
            )
        })
        .collect();
    let pal = BonePalette::new(&bones).unwrap();
    let n = (1 << 17) + 7;
    let mut weights = Vec::with_capacity(n);
    let mut indices = Vec::with_capacity(n);
    for i in 0..n {
        let k = if i % 7 == 0 { i % 5 } else { 4 };
        let mut w = [0.0f32; 4];
        for x in w.iter_mut().take(k) {
            *x = 0.05 + r.unit();
        }
        weights.push(MatrixWeights::new(w));
        let mut b = || (r.unit() * 63.99) as u8;
        indices.push(pack_indices(b(), b(), b(), b()));
    }
    let p: Vec<V3d> = (0..n)
        .map(|_| V3d::new(r.unit(), r.unit(), r.unit()) * 6.0 - 3.0)
        .collect();
    let nr: Vec<V3d> = (0..n)
        .map(|_| V3d::new(r.unit() - 0.5, r.unit() - 0.5, r.unit()))
        .collect();
    let mut refs = (vec![V3d::ZERO; n], vec![V3d::ZERO; n]);
    SkinningJob {
        palette: &pal,
        weights: &weights,
        indices: &indices,
        positions: &p,
        normals: &nr,
        out_positions: &mut refs.0,
        out_normals: &mut refs.1,
    }
    .run_scalar()
    .unwrap();
    for (po, no) in [(0, 0), (1, 1), (2, 2), (3, 3), (1, 2), (0, 3)] {
        let mut op = vec![V3d::splat(9.0); n + 4];
        let mut on = vec![V3d::splat(9.0); n + 4];
        let mut pp = vec![V3d::splat(9.0); n];
        let mut pn = vec![V3d::splat(9.0); n];
        SkinningJob {
            palette: &pal,
            weights: &weights,
            indices: &indices,
            positions: &p,
            normals: &nr,
            out_positions: &mut op[po..po + n],
            out_normals: &mut on[no..no + n],
        }
        .run()
        .unwrap();
        SkinningJob {
            palette: &pal,
            weights: &weights,
            indices: &indices,
            positions: &p,
            normals: &nr,
            out_positions: &mut pp,
            out_normals: &mut pn,
        }
        .run_portable()
        .unwrap();
        for i in 0..n {
            for (a, b) in [(pp[i], refs.0[i]), (op[po + i], refs.0[i])] {
                assert!(close(a, b, 1e-4), "offsets {po} {no} vertex {i}");
            }
            for (a, b) in [(pn[i], refs.1[i]), (on[no + i], refs.1[i])] {
                assert!(close(a, b, 1e-5), "offsets {po} {no} normal {i}");
            }
        }
        assert_eq!(op[..po], vec![V3d::splat(9.0); po][..]);
        assert_eq!(op[po + n..], vec![V3d::splat(9.0); 4 - po][..]);
        assert_eq!(on[no + n..], vec![V3d::splat(9.0); 4 - no][..]);
    }
}
