//! RpHAnim playback (seed chapter 18 with RtAnim, spec §2.5, §3.6–3.9, §7 tests 20–36 as they
//! apply to hierarchies): a hierarchy's current animation, its time functions, callbacks,
//! blends, delta addition, sub-hierarchy animation, and `RpHAnimHierarchyUpdateMatrices`
//! driven by the interpolated frames with the update flags — on made-up hierarchies and on
//! every corpus clump with every corpus animation that fits it.
//!
//! Corpus findings asserted here (RenderWare 3.7 SDK example files):
//! * The bind pose is unambiguous: in every skinned corpus clump, inverse(IBM) × LTM(atomic
//!   frame) equals the bone frames' LTMs (1e-4 relative).
//! * At time 0, hanim1's `anim0.anm`, hanim2's `base.anm` and `delta.anm` (on `base.dff` and
//!   `delta.dff`) give world matrices equal to the bind pose (≤ 1e-3 relative, measured
//!   ≤ 4e-4): their first keyframes are the frames' modelling matrices.
//! * hanimsub's `clump.anm`, `tophalf.anm` and `bothalf.anm` do so for 29 of the 30 nodes of
//!   `tophalf.dff`; node 22 (ID 2001) has a mirrored frame (determinant −1), which no
//!   rotation keyframe can express — its first keyframe is a 180° turn about z instead.
//!   `clump.anm` and `bothalf.anm` are the same bytes. `lleg.anm` and `rleg.anm` (7 tracks)
//!   fit the sub-hierarchies at bone IDs 1023 and 1077 and start in their bind pose (2001
//!   excepted); `clump.anm`'s leg tracks are exactly theirs, `tophalf.anm`'s are not.
//! * hanim1's `anim1.anm` and hanim4's animations do not start in the bind pose
//!   (`uncompressed.anm` is the same bytes as `anim1.anm`).
//! * hanim4's compressed animation decodes to the uncompressed one within the half-float
//!   quantisation (2⁻¹² per quaternion component, scalar·2⁻¹² per translation component), and
//!   the world matrices stay within that error propagated down the hierarchy.
//! * hanim2's `delta.anm` animates node 19 only (node 20 by < 1e-7); its first keyframes are
//!   `base.anm`'s (5e-5). Made a delta at time 0 and added onto `base.anm`, it gives
//!   `base(t) ⊗ D(0)⁻¹ ⊗ D(t)` and `base.t + D(t).t − D(0).t` (R-AD-1/2, RpHAnimKeyFrameAdd),
//!   which is `base` itself on every other node and at time 0.

// Node-indexed loops over several parallel arrays read better with indices here.
#![allow(clippy::needless_range_loop)]

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use glam::{Quat, Vec3};
use proptest::prelude::*;
use rw_anim::anim::{
    AnimRegistry, Animation, CallbackAction, Interpolator, Operand, PlayableAnimation,
};
use rw_anim::cmpkey::{self, CmpKeyScheme};
use rw_anim::hanim::{
    self, flags, HAnimInterpolator, Hierarchy, HierarchyAnim, PoseJob, POP_PARENT_MATRIX,
    PUSH_PARENT_MATRIX,
};
use rw_anim::quat;
use rw_anim::skin;
use rw_anim::stdkey::{self, HAnimInterpFrame, StdKey, StdKeyScheme};
use rw_core::clump::Clump;
use rw_core::frame::{FrameId, Frames};
use rw_core::matrix::CombineOp;
use rw_core::types::{RwMatrix, V3d};
use rw_core::{Engine, Object, RwFile};

// ---------------------------------------------------------------------------------------
// Helpers

fn corpus() -> Option<PathBuf> {
    rw_corpus::root()
}

fn registry() -> AnimRegistry {
    let mut r = AnimRegistry::new();
    stdkey::register(&mut r).unwrap();
    cmpkey::register(&mut r).unwrap();
    r
}

fn t(x: f32, y: f32, z: f32) -> RwMatrix {
    RwMatrix::translation(V3d::new(x, y, z))
}

/// The largest difference of the rows of two matrices (flags ignored).
fn mdiff(a: &RwMatrix, b: &RwMatrix) -> f32 {
    [a.right - b.right, a.up - b.up, a.at - b.at, a.pos - b.pos]
        .iter()
        .map(|v| v.abs().max_element())
        .fold(0.0, f32::max)
}

fn rows(m: &RwMatrix) -> [V3d; 4] {
    [m.right, m.up, m.at, m.pos]
}

/// The largest translation element of a pose and its initial parent: the scale of
/// [`close`]'s tolerance for translations.
fn extent(pose: &[RwMatrix], parent: &RwMatrix) -> f32 {
    pose.iter()
        .chain([parent])
        .map(|m| m.pos.abs().max_element())
        .fold(0.0, f32::max)
}

/// Whether every element of `a` is within 1e-6 of `b`'s scale — its largest element, or the
/// pose's `extent` if larger: the tolerance of the pose job's fused multiply-add pass
/// (AVX + FMA) against the portable pass (docs/decisions/pose3.md).
fn close(a: &RwMatrix, b: &RwMatrix, extent: f32) -> bool {
    let scale = rows(b)
        .iter()
        .map(|v| v.abs().max_element())
        .fold(extent, f32::max);
    rows(a)
        .iter()
        .zip(rows(b).iter())
        .all(|(x, y)| (*x - *y).abs().max_element() <= 1e-6 * scale)
}

fn finite(m: &RwMatrix) -> bool {
    rows(m).iter().all(|v| v.is_finite())
}

fn key(q: Quat, x: f32, y: f32, z: f32) -> StdKey {
    StdKey {
        q,
        t: Vec3::new(x, y, z),
    }
}

fn rz(deg: f32) -> Quat {
    Quat::from_rotation_z(deg.to_radians())
}

/// An animation from per-node tracks of standard keys.
fn anim(tracks: Vec<Vec<(f32, StdKey)>>) -> Arc<Animation<StdKeyScheme>> {
    Arc::new(Animation::from_tracks(Arc::new(StdKeyScheme), tracks, 0).unwrap())
}

/// The tree of spec test 33: 0{1{2,3},4}.
fn tree33(hierarchy_flags: u32) -> Hierarchy {
    let f = hanim::node_flags_from_parents(&[-1, 0, 1, 1, 0]).unwrap();
    Hierarchy::create(5, Some(&f), Some(&[0, 1, 2, 3, 4]), hierarchy_flags, 36).unwrap()
}

/// Tree 33 moving along x: node i goes from x = 10^i at time 0 to 2·10^i at time 2.
fn tree33_anim() -> Arc<Animation<StdKeyScheme>> {
    anim(
        (0..5)
            .map(|i| {
                let x = 10f32.powi(i);
                vec![
                    (0.0, key(Quat::IDENTITY, x, 0.0, 0.0)),
                    (2.0, key(Quat::IDENTITY, 2.0 * x, 0.0, 0.0)),
                ]
            })
            .collect(),
    )
}

fn engine() -> Engine {
    let mut e = Engine::init();
    hanim::attach(&mut e).unwrap();
    skin::attach(&mut e).unwrap();
    e.open().unwrap();
    e.start().unwrap();
    e
}

// ---------------------------------------------------------------------------------------
// Current animation and time (RpHAnimHierarchySetCurrentAnim, …AddAnimTime, …)

/// `RpHAnimHierarchySetCurrentAnim` (test 20 on a hierarchy): time 0, frames = each node's
/// first keyframe, the animation is the current one; a hierarchy whose maximum keyframe size
/// is smaller than the scheme's frames (24 < 36) refuses it and stays unchanged.
#[test]
fn set_current_anim_on_a_hierarchy() {
    let h = tree33(0);
    let mut play = HierarchyAnim::new(&h).unwrap();
    assert!(play.current_anim().is_none());
    assert_eq!(play.num_nodes(), 5);
    assert!(!play.is_sub_hierarchy());
    let a = tree33_anim();
    let dynamic: Arc<dyn PlayableAnimation<HAnimInterpFrame>> = a.clone();
    play.set_current_anim(dynamic.clone()).unwrap();
    assert!(Arc::ptr_eq(play.current_anim().unwrap(), &dynamic));
    assert_eq!(play.current_time(), 0.0);
    for (i, f) in play.frames().iter().enumerate() {
        assert_eq!(f.t.x, 10f32.powi(i as i32));
    }
    let small = Hierarchy::create(5, None, None, 0, 24).unwrap();
    let mut p2 = HierarchyAnim::new(&small).unwrap();
    assert!(p2.set_current_anim(a.clone()).is_err());
    assert!(p2.current_anim().is_none());
    // A 2-node animation on 5 nodes is refused too.
    let two = anim(vec![
        vec![(0.0, StdKey::default()), (1.0, StdKey::default())];
        2
    ]);
    assert!(play.set_current_anim(two).is_err());
    assert!(Arc::ptr_eq(play.current_anim().unwrap(), &dynamic));
}

/// The hierarchy's time functions are RtAnim's on `currentAnim`: add (through the
/// standard-keyframe fast path), sub, set time, the legacy name, wrap-around — the frames equal
/// those of a plain interpolator doing the same.
#[test]
fn time_functions_follow_rtanim() {
    let h = tree33(0);
    let a = tree33_anim();
    let mut play = HierarchyAnim::new(&h).unwrap();
    play.set_current_anim(a.clone()).unwrap();
    let mut reference = Interpolator::<HAnimInterpFrame>::new(5, 36);
    reference.set_current_anim(a.clone()).unwrap();
    let steps: [(u8, f32); 8] = [
        (0, 0.5),
        (0, 0.7),
        (1, 0.3),
        (2, 1.9),
        (0, 0.4), // wraps past 2.0
        (1, 1.0), // wraps below 0
        (3, 0.25),
        (2, 7.5), // wraps forward several times
    ];
    for (op, x) in steps {
        match op {
            0 => {
                play.add_anim_time(x).unwrap();
                reference.add_anim_time(x).unwrap();
            }
            1 => {
                play.sub_anim_time(x).unwrap();
                reference.sub_anim_time(x).unwrap();
            }
            2 => {
                play.set_current_anim_time(x).unwrap();
                reference.set_current_time(x).unwrap();
            }
            _ => {
                play.hanim_key_frame_add_anim_time(x).unwrap();
                reference.add_anim_time(x).unwrap();
            }
        }
        assert_eq!(play.current_time(), reference.current_time());
        assert_eq!(play.frames(), reference.frames());
    }
    assert!(play.add_anim_time(-1.0).is_err());
    assert!(play.add_anim_time(f32::NAN).is_err());
    assert!(play.set_current_anim_time(f32::INFINITY).is_err());
    let mut idle = HierarchyAnim::new(&h).unwrap();
    assert!(idle.add_anim_time(0.1).is_err(), "no current animation");
}

/// A compressed animation (type 2) plays through its own typed path with the results of the
/// general one.
#[test]
fn compressed_animations_take_their_typed_path() {
    let h = tree33(0);
    let std = tree33_anim();
    let cmp: Arc<dyn PlayableAnimation<HAnimInterpFrame>> =
        Arc::new(cmpkey::convert_from_std_key(&std, Arc::new(CmpKeyScheme)));
    let mut play = HierarchyAnim::new(&h).unwrap();
    play.set_current_anim(cmp.clone()).unwrap();
    let mut reference = Interpolator::<HAnimInterpFrame>::new(5, 36);
    reference.set_current_anim(cmp).unwrap();
    for dt in [0.3, 0.9, 1.2] {
        play.add_anim_time(dt).unwrap();
        reference.add_anim_time(dt).unwrap();
        assert_eq!(play.frames(), reference.frames());
    }
}

/// `RpHAnimHierarchySetAnimCallBack` / `…SetAnimLoopCallBack`: the timed callback fires once
/// when the time crosses it, after the update (R-CB-3), then the loop callback; removing a
/// callback by returning Remove; clearing.
#[test]
fn hierarchy_callbacks() {
    let h = tree33(0);
    let mut play = HierarchyAnim::new(&h).unwrap();
    play.set_current_anim(tree33_anim()).unwrap();
    let log: Arc<Mutex<Vec<(char, f32)>>> = Arc::default();
    let l = log.clone();
    play.set_anim_callback(1.5, move |i: &mut HAnimInterpolator| {
        l.lock().unwrap().push(('t', i.current_time()));
        CallbackAction::Keep
    });
    let l = log.clone();
    play.set_anim_loop_callback(move |i: &mut HAnimInterpolator| {
        l.lock().unwrap().push(('l', i.current_time()));
        CallbackAction::Remove
    });
    play.add_anim_time(1.0).unwrap();
    assert!(log.lock().unwrap().is_empty());
    play.add_anim_time(1.2).unwrap(); // 2.2 → wraps to 0.2: crosses 1.5, loops
    let got = log.lock().unwrap().clone();
    assert_eq!(got.len(), 2, "{got:?}");
    assert_eq!(got[0].0, 't');
    assert_eq!(got[1].0, 'l');
    assert!((got[1].1 - 0.2).abs() < 1e-5);
    play.add_anim_time(2.0).unwrap(); // 2.2 → 0.2 again: the loop callback was removed
    let got = log.lock().unwrap().clone();
    assert_eq!(got.iter().filter(|e| e.0 == 'l').count(), 1);
    assert_eq!(got.iter().filter(|e| e.0 == 't').count(), 2);
    play.clear_anim_callback();
    play.clear_anim_loop_callback();
    play.add_anim_time(1.9).unwrap();
    assert_eq!(log.lock().unwrap().len(), got.len());
    assert!(!play.interpolator().has_anim_callback());
}

// ---------------------------------------------------------------------------------------
// UpdateMatrices

/// `RpHAnimHierarchyUpdateMatrices` from the interpolated frames (test 33's sums with an
/// animation): at time 1 node i is at x = 1.5·10^i locally, so M.pos.x is the sum along the
/// push/pop chain. The time functions alone do not change the matrices (R-HT-7). The pose job
/// gives bit for bit the matrices of `Hierarchy::update_matrices` with `RpHAnimKeyFrameApply`'s
/// local matrices.
#[test]
fn update_matrices_from_the_interpolated_frames() {
    let mut h = tree33(0);
    let mut frames = Frames::new();
    let mut play = HierarchyAnim::new(&h).unwrap();
    play.set_current_anim(tree33_anim()).unwrap();
    play.add_anim_time(1.0).unwrap();
    assert_eq!(h.matrix_array().unwrap(), &[RwMatrix::IDENTITY; 5]);
    play.update_matrices(&mut h, &mut frames).unwrap();
    let x: Vec<f32> = h.matrix_array().unwrap().iter().map(|m| m.pos.x).collect();
    assert_eq!(x, vec![1.5, 16.5, 166.5, 1516.5, 15001.5]);
    // Another step changes nothing until the next update.
    play.add_anim_time(0.5).unwrap();
    assert_eq!(h.matrix_array().unwrap()[4].pos.x, 15001.5);
    play.update_matrices(&mut h, &mut frames).unwrap();
    assert_eq!(h.matrix_array().unwrap()[4].pos.x, 17501.75);

    // Rotations: the same numbers as the reference path, flags aside.
    let q = |a: f32, b: f32| Quat::from_axis_angle(Vec3::new(a, b, 1.0).normalize(), a + b);
    let rot = anim(
        (0..5)
            .map(|i| {
                let f = i as f32;
                vec![
                    (0.0, key(q(0.3 * f, 0.1), f, 1.0, -2.0)),
                    (1.0, key(q(-0.2, 0.4 * f), 2.0, f, 0.5)),
                    (3.0, key(q(0.7, -0.3 * f), -1.0, 0.0, f)),
                ]
            })
            .collect(),
    );
    play.set_current_anim(rot).unwrap();
    let mut reference = tree33(0);
    for step in 0..20 {
        play.add_anim_time(0.173).unwrap();
        play.update_matrices(&mut h, &mut frames).unwrap();
        let locals: Vec<RwMatrix> = play.frames().iter().map(stdkey::apply).collect();
        reference.update_matrices(&mut frames, &locals).unwrap();
        let want = reference.matrix_array().unwrap();
        let e = extent(want, &RwMatrix::IDENTITY);
        for (a, b) in h.matrix_array().unwrap().iter().zip(want) {
            assert!(close(a, b, e), "step {step}: {a:?} vs {b:?}");
            assert_eq!(a.flags, 3, "RwMatrixMultiply's flags: both orthonormal");
        }
    }
}

/// Frames P → f10 → f20 → f30 (IDs 10, 20, 30) with P at `parent`, and a hierarchy
/// of nodes 10, 20, 30 attached to them.
fn chain_rig(parent: RwMatrix, hierarchy_flags: u32) -> (Frames, [FrameId; 3], Hierarchy) {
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
    let nf = hanim::node_flags_from_parents(&[-1, 0, 1]).unwrap();
    let mut h = Hierarchy::create(3, Some(&nf), Some(&[10, 20, 30]), hierarchy_flags, 36).unwrap();
    h.set_parent_frame(Some(fs[0]));
    h.attach(&mut frames).unwrap();
    frames.sync_dirty();
    (frames, fs, h)
}

/// Keys of the chain: node 0 at (1,0,0) turned 90° about z, node 1 at (0,2,0), node 2 at
/// (0,0,3); constant over one second.
fn chain_anim() -> Arc<Animation<StdKeyScheme>> {
    let k = [
        key(rz(90.0), 1.0, 0.0, 0.0),
        key(Quat::IDENTITY, 0.0, 2.0, 0.0),
        key(Quat::IDENTITY, 0.0, 0.0, 3.0),
    ];
    anim(k.iter().map(|&k| vec![(0.0, k), (1.0, k)]).collect())
}

/// The update flags (R-HT-2…6) with an animation: world space starts from the parent frame's
/// LTM, local space from the identity; UPDATEMODELLINGMATRICES writes the local matrices and
/// marks the frames dirty; UPDATELTMS writes the LTMs (world LTMs in local space, as RW 3.7)
/// and keeps them past later LTM queries; NOMATRICES still drives the frames; flags are read
/// at each update.
#[test]
fn update_flags() {
    let parent = t(100.0, 0.0, 0.0);
    // World space, no frame updates.
    let (mut frames, fs, mut h) = chain_rig(parent, 0);
    let mut play = HierarchyAnim::new(&h).unwrap();
    play.set_current_anim(chain_anim()).unwrap();
    play.update_matrices(&mut h, &mut frames).unwrap();
    let m = h.matrix_array().unwrap().to_vec();
    assert!(
        mdiff(
            &m[0],
            &RwMatrix::multiply(&stdkey::apply(&play.frames()[0]), &parent)
        ) == 0.0
    );
    // Node 1 at (0,2,0) in node 0's turned space: x = 101 − 2.
    assert!(
        (m[1].pos - V3d::new(99.0, 0.0, 0.0)).length() < 1e-5,
        "{:?}",
        m[1].pos
    );
    assert!(
        !frames.dirty(fs[1]).unwrap(),
        "no frame touched without update flags"
    );
    assert_eq!(*frames.matrix(fs[1]).unwrap(), RwMatrix::IDENTITY);

    // UPDATEMODELLINGMATRICES.
    h.set_flags(flags::UPDATE_MODELLING_MATRICES);
    play.update_matrices(&mut h, &mut frames).unwrap();
    for (i, f) in fs.iter().enumerate() {
        assert_eq!(
            *frames.matrix(*f).unwrap(),
            stdkey::apply(&play.frames()[i])
        );
    }
    assert!(frames.dirty(fs[2]).unwrap());
    let m = h.matrix_array().unwrap().to_vec();
    for (i, f) in fs.iter().enumerate() {
        assert!(mdiff(&frames.get_ltm(*f).unwrap(), &m[i]) < 1e-4);
    }

    // UPDATELTMS: LTM = M[i], and a sentinel modelling matrix is not used afterwards.
    let (mut frames, fs, mut h) = chain_rig(parent, flags::UPDATE_LTMS);
    *frames.matrix_mut(fs[1]).unwrap() = t(999.0, 0.0, 0.0);
    play.update_matrices(&mut h, &mut frames).unwrap();
    let m = h.matrix_array().unwrap().to_vec();
    for (i, f) in fs.iter().enumerate() {
        assert_eq!(rows(&frames.get_ltm(*f).unwrap()), rows(&m[i]));
    }
    frames.sync_dirty();
    assert_eq!(rows(&frames.get_ltm(fs[1]).unwrap()), rows(&m[1]));
    assert_eq!(frames.matrix(fs[1]).unwrap().pos.x, 999.0);

    // LOCALSPACEMATRICES: relative to the parent frame's parent; LTMs in world space.
    let (mut frames, fs, mut h) =
        chain_rig(parent, flags::UPDATE_LTMS | flags::LOCAL_SPACE_MATRICES);
    play.update_matrices(&mut h, &mut frames).unwrap();
    let m = h.matrix_array().unwrap().to_vec();
    assert!((m[0].pos - V3d::new(1.0, 0.0, 0.0)).length() < 1e-6);
    assert!((m[1].pos - V3d::new(-1.0, 0.0, 0.0)).length() < 1e-5);
    let ltm1 = frames.get_ltm(fs[1]).unwrap();
    assert!((ltm1.pos - V3d::new(99.0, 0.0, 0.0)).length() < 1e-5);

    // NOMATRICES: frames only; local space is then an error.
    let (mut frames, fs, mut h) = chain_rig(parent, flags::NO_MATRICES | flags::UPDATE_LTMS);
    play.update_matrices(&mut h, &mut frames).unwrap();
    assert!(h.matrix_array().is_none());
    assert!((frames.get_ltm(fs[2]).unwrap().pos - V3d::new(99.0, 0.0, 3.0)).length() < 1e-5);
    h.set_flags(flags::UPDATE_LTMS | flags::LOCAL_SPACE_MATRICES);
    assert!(play.update_matrices(&mut h, &mut frames).is_err());
}

/// Errors: a hierarchy of another topology, a node attached to a missing frame (nothing
/// changes), a sub-hierarchy's animation through the main update and the reverse.
#[test]
fn update_errors() {
    let (mut frames, _fs, mut h) = chain_rig(RwMatrix::IDENTITY, flags::UPDATE_LTMS);
    let mut play = HierarchyAnim::new(&h).unwrap();
    play.set_current_anim(chain_anim()).unwrap();
    let mut other = tree33(0);
    assert!(play.update_matrices(&mut other, &mut frames).is_err());
    let flat = Hierarchy::create(
        3,
        Some(&[POP_PARENT_MATRIX | PUSH_PARENT_MATRIX; 3]),
        None,
        0,
        36,
    )
    .unwrap();
    let mut flat = flat;
    assert!(
        play.update_matrices(&mut flat, &mut frames).is_err(),
        "same count, other flags"
    );
    h.set_node_frame(2, Some(FrameId(77))).unwrap();
    let before = h.matrix_array().unwrap().to_vec();
    assert!(play.update_matrices(&mut h, &mut frames).is_err());
    assert_eq!(h.matrix_array().unwrap(), &before[..]);
    // Bad flags are refused when the playback state is made.
    let bad = Hierarchy::create(3, Some(&[POP_PARENT_MATRIX; 3]), None, 0, 36).unwrap();
    assert!(HierarchyAnim::new(&bad).is_err());

    let mut main = tree33(0);
    let main_play = HierarchyAnim::new(&main).unwrap();
    let sub = main.create_sub_hierarchy(1, 0, -1).unwrap();
    let mut sub_play = HierarchyAnim::for_sub_hierarchy(&main_play, &sub, &main).unwrap();
    assert!(sub_play.is_sub_hierarchy());
    let mut f = Frames::new();
    assert!(sub_play.update_matrices(&mut main, &mut f).is_err());
    let mut main_play = main_play;
    assert!(main_play
        .update_sub_matrices(&sub, &mut main, &mut f)
        .is_err());
    let sub4 = main.create_sub_hierarchy(4, 0, -1).unwrap();
    assert!(sub_play
        .update_sub_matrices(&sub4, &mut main, &mut f)
        .is_err());
    assert!(HierarchyAnim::for_sub_hierarchy(&sub_play, &sub, &main).is_err());
    let chain = Hierarchy::create(5, None, None, 0, 36).unwrap();
    assert!(HierarchyAnim::for_sub_hierarchy(&main_play, &sub, &chain).is_err());
}

// ---------------------------------------------------------------------------------------
// Blend, add, copy (RpHAnimHierarchyBlend, …AddTogether, …Copy)

fn pose_hierarchy(q: Quat, x: f32) -> (Hierarchy, HierarchyAnim) {
    let nf = hanim::node_flags_from_parents(&[-1, 0]).unwrap();
    let h = Hierarchy::create(2, Some(&nf), Some(&[1, 2]), 0, 36).unwrap();
    let mut play = HierarchyAnim::new(&h).unwrap();
    let k = key(q, x, 0.0, 0.0);
    play.set_current_anim(anim(vec![vec![(0.0, k), (1.0, k)]; 2]))
        .unwrap();
    (h, play)
}

/// `RpHAnimHierarchyBlend` (test 28 on hierarchies): identity/0 to Rz(90°)/(2,0,0) at 0.5 is
/// Rz(45°)/(1,0,0); alpha 0 and 1 are the inputs; the output may be an input; a fresh
/// hierarchy needs `SetKeyFrameCallBacks`; node counts must agree; blends chain; the matrix
/// update shows the blend.
#[test]
fn hierarchy_blend() {
    let (_, in1) = pose_hierarchy(Quat::IDENTITY, 0.0);
    let (_, in2) = pose_hierarchy(rz(90.0), 2.0);
    let (mut h, mut out) = {
        let nf = hanim::node_flags_from_parents(&[-1, 0]).unwrap();
        let h = Hierarchy::create(2, Some(&nf), Some(&[1, 2]), 0, 36).unwrap();
        let p = HierarchyAnim::new(&h).unwrap();
        (h, p)
    };
    assert!(
        out.blend(&in1, &in2, 0.5).is_err(),
        "no key frame callbacks yet"
    );
    let reg = registry();
    out.set_key_frame_callbacks(&reg, stdkey::STD_KEY_FRAME_TYPE_ID)
        .unwrap();
    assert!(out.set_key_frame_callbacks(&reg, 0x77).is_err());
    out.blend(&in1, &in2, 0.5).unwrap();
    let f = out.frames()[1];
    assert!(quat::dot(f.q, rz(45.0)).abs() > 1.0 - 1e-6);
    assert!((f.t - Vec3::new(1.0, 0.0, 0.0)).length() < 1e-6);
    out.blend(&in1, &in2, 0.0).unwrap();
    assert_eq!(out.frames(), in1.frames());
    out.blend(&in1, &in2, 1.0).unwrap();
    assert!(quat::dot(out.frames()[0].q, rz(90.0)).abs() > 1.0 - 1e-6);
    // A negated input quaternion gives the same blend (shortest arc).
    let (_, in2n) = pose_hierarchy(-rz(90.0), 2.0);
    out.blend(&in1, &in2n, 0.5).unwrap();
    assert!(quat::dot(out.frames()[1].q, rz(45.0)).abs() > 1.0 - 1e-6);
    // Output = input: blend the current state (Rz45) halfway towards in2 → Rz(67.5°).
    out.blend(Operand::Out, &in2, 0.5).unwrap();
    assert!(quat::dot(out.frames()[1].q, rz(67.5)).abs() > 1.0 - 1e-6);
    assert!((out.frames()[1].t.x - 1.5).abs() < 1e-6);
    // The matrices follow after UpdateMatrices.
    out.update_matrices(&mut h, &mut Frames::new()).unwrap();
    let m = h.matrix_array().unwrap()[0];
    assert!(
        (m.right - V3d::new(67.5f32.to_radians().cos(), 67.5f32.to_radians().sin(), 0.0)).length()
            < 1e-5
    );
    // Node counts must agree.
    let (_, three) = {
        let h = Hierarchy::create(3, None, None, 0, 36).unwrap();
        let p = HierarchyAnim::new(&h).unwrap();
        (h, p)
    };
    assert!(out.blend(&in1, &three, 0.5).is_err());
    // RpHAnimHierarchyCopy.
    let mut copy = HierarchyAnim::new(&h).unwrap();
    copy.copy_from(&in2).unwrap();
    assert_eq!(copy.frames(), in2.frames());
    assert!(copy.copy_from(&three).is_err());
}

/// `RpHAnimHierarchyAddTogether` (test 30 on hierarchies): a delta made at time 0 from an
/// animation, added onto the animation's pose at time 0, gives the animation at t.
#[test]
fn hierarchy_add_together_delta() {
    let tracks: Vec<Vec<(f32, StdKey)>> = (0..3)
        .map(|i| {
            let f = i as f32;
            vec![
                (0.0, key(rz(10.0 * f), f, 0.0, 1.0)),
                (2.0, key(rz(70.0 + f), 1.0, f, 0.0)),
                (4.0, key(rz(-20.0), 0.0, 2.0, f)),
            ]
        })
        .collect();
    let original = anim(tracks);
    let mut delta = (*original).clone();
    delta.make_delta(3, 0.0).unwrap();
    let nf = hanim::node_flags_from_parents(&[-1, 0, 1]).unwrap();
    let h = Hierarchy::create(3, Some(&nf), None, 0, 36).unwrap();
    let mut base = HierarchyAnim::new(&h).unwrap();
    base.set_current_anim(original.clone()).unwrap();
    let mut d = HierarchyAnim::new(&h).unwrap();
    d.set_current_anim(Arc::new(delta)).unwrap();
    for f in d.frames() {
        assert!(quat::dot(f.q, Quat::IDENTITY).abs() > 1.0 - 1e-5);
        assert!(f.t.length() < 1e-5);
    }
    let mut want = HierarchyAnim::new(&h).unwrap();
    want.set_current_anim(original).unwrap();
    let mut out = HierarchyAnim::new(&h).unwrap();
    out.set_key_frame_callbacks(&registry(), 1).unwrap();
    for time in [0.5, 1.7, 3.9] {
        d.set_current_anim_time(time).unwrap();
        want.set_current_anim_time(time).unwrap();
        out.add_together(&base, &d).unwrap();
        for (a, b) in out.frames().iter().zip(want.frames()) {
            assert!(quat::dot(a.q, b.q).abs() > 1.0 - 1e-4, "{time}");
            assert!((a.t - b.t).length() < 1e-4, "{time}");
        }
    }
    // Add onto itself (the output as an input).
    let before = out.frames().to_vec();
    out.add_together(Operand::Out, &d).unwrap();
    assert_eq!(out.frames()[0], stdkey::add(&before[0], &d.frames()[0]));
}

// ---------------------------------------------------------------------------------------
// Sub-hierarchies

/// A sub-hierarchy's animation (R-HT-8, R-SUB): its own interpolator over the sub's nodes;
/// after the main update, the sub's update overwrites the main's matrices of its nodes, from
/// the main's matrix of the root parent; the other nodes keep the main's values. Equals one
/// pose of the whole hierarchy with the sub's frames in place of the main's.
/// `RpHAnimHierarchyBlendSubHierarchy` and `…AddSubHierarchy` combine the two.
#[test]
fn sub_hierarchy_animation_shares_the_matrix_array() {
    let mut main = tree33(0);
    let mut frames = Frames::new();
    let mut main_play = HierarchyAnim::new(&main).unwrap();
    main_play.set_current_anim(tree33_anim()).unwrap();
    let sub = main.create_sub_hierarchy(1, 0, -1).unwrap();
    let mut sub_play = HierarchyAnim::for_sub_hierarchy(&main_play, &sub, &main).unwrap();
    assert_eq!(sub_play.num_nodes(), 3);
    assert!(sub_play.interpolator().is_sub_interpolator());
    assert_eq!(sub_play.interpolator().offset_in_parent(), 1);
    let sub_anim = anim(
        (0..3)
            .map(|i| {
                let k = key(rz(90.0), 0.0, i as f32 + 1.0, 0.0);
                vec![(0.0, k), (1.0, k)]
            })
            .collect(),
    );
    sub_play.set_current_anim(sub_anim).unwrap();
    main_play.add_anim_time(1.0).unwrap();
    sub_play.add_anim_time(0.5).unwrap();
    main_play.update_matrices(&mut main, &mut frames).unwrap();
    let main_only = main.matrix_array().unwrap().to_vec();
    sub_play
        .update_sub_matrices(&sub, &mut main, &mut frames)
        .unwrap();
    let m = main.matrix_array().unwrap().to_vec();
    assert_eq!(m[0], main_only[0]);
    assert_eq!(m[4], main_only[4]);
    assert_ne!(m[1], main_only[1]);
    // The whole hierarchy with the sub's frames in place gives the same matrices.
    let mut combined = main_play.frames().to_vec();
    combined[1..4].copy_from_slice(sub_play.frames());
    let mut job = PoseJob::for_hierarchy(&main).unwrap();
    let mut want = vec![RwMatrix::IDENTITY; 5];
    job.run(&combined, &RwMatrix::IDENTITY, Some(&mut want))
        .unwrap();
    assert_eq!(m, want);
    // Node 1 at (0,1,0) from M[0] = T(1.5): (1.5, 1, 0); node 2 at (0,2,0) in node 1's turned
    // space: (1.5 − 2, 1, 0).
    assert!((m[2].pos - V3d::new(-0.5, 1.0, 0.0)).length() < 1e-5);

    // BlendSubHierarchy: the main's topology out, sub nodes blended, the others copied.
    let mut out = HierarchyAnim::new(&main).unwrap();
    out.set_key_frame_callbacks(&registry(), 1).unwrap();
    out.blend_sub_hierarchy(&main_play, &sub_play, 1.0).unwrap();
    assert_eq!(out.frames()[0], main_play.frames()[0]);
    assert_eq!(out.frames()[4], main_play.frames()[4]);
    assert!(quat::dot(out.frames()[2].q, rz(90.0)).abs() > 1.0 - 1e-6);
    out.add_sub_hierarchy(&main_play, &sub_play).unwrap();
    assert_eq!(
        out.frames()[1],
        stdkey::add(&main_play.frames()[1], &sub_play.frames()[0])
    );
    assert_eq!(out.frames()[0], main_play.frames()[0]);
}

// ---------------------------------------------------------------------------------------
// The pose job

fn rand_quat(a: f32, b: f32, c: f32, d: f32) -> Quat {
    let q = Quat::from_xyzw(a, b, c, d);
    if q.length() > 1e-3 {
        q.normalize()
    } else {
        Quat::IDENTITY
    }
}

proptest! {
    /// The pose job equals the matrix stack walk (`local_to_world` on `RpHAnimKeyFrameApply`'s
    /// local matrices) on random trees and rotations, from any initial parent: its portable
    /// pass bit for bit, its CPU-specific pass (AVX + FMA) within 1e-6 of it ([`close`]).
    #[test]
    fn pose_job_equals_the_matrix_stack(
        parents in proptest::collection::vec(0usize..1000, 1..40),
        qs in proptest::collection::vec((-1f32..1.0, -1f32..1.0, -1f32..1.0, -1f32..1.0), 40),
        ts in proptest::collection::vec((-50f32..50.0, -50f32..50.0, -50f32..50.0), 40),
        p in (-5f32..5.0, 0f32..360.0),
    ) {
        // A depth-first tree: node i's parent is an earlier node on the current path.
        let mut par = vec![-1i32];
        let mut path = vec![0usize];
        for (i, r) in parents.iter().enumerate().skip(1) {
            let keep = 1 + r % path.len();
            path.truncate(keep);
            par.push(*path.last().unwrap() as i32);
            path.push(i);
        }
        let f = hanim::node_flags_from_parents(&par).unwrap();
        let n = f.len();
        let frames: Vec<HAnimInterpFrame> = (0..n)
            .map(|i| HAnimInterpFrame {
                q: rand_quat(qs[i].0, qs[i].1, qs[i].2, qs[i].3),
                t: Vec3::new(ts[i].0, ts[i].1, ts[i].2),
            })
            .collect();
        let mut initial = t(p.0, -p.0, 2.0 * p.0);
        initial.rotate(V3d::new(1.0, 2.0, 3.0), p.1, CombineOp::Preconcat).unwrap();
        let locals: Vec<RwMatrix> = frames.iter().map(stdkey::apply).collect();
        let mut want = vec![RwMatrix::IDENTITY; n];
        hanim::local_to_world(&f, &locals, &initial, &mut want).unwrap();
        let mut job = PoseJob::new(&f).unwrap();
        let mut got = vec![RwMatrix::IDENTITY; n];
        job.run(&frames, &initial, Some(&mut got)).unwrap();
        let mut portable = vec![RwMatrix::IDENTITY; n];
        PoseJob::new(&f).unwrap().run_portable(&frames, &initial, Some(&mut portable)).unwrap();
        let bits = |m: &RwMatrix| rows(m).map(|v| v.to_array().map(f32::to_bits));
        let e = extent(&want, &initial);
        for i in 0..n {
            prop_assert_eq!(bits(&portable[i]), bits(&want[i]), "portable pass");
            prop_assert!(close(&got[i], &portable[i], e), "CPU-specific and portable pass");
            let w = job.world_matrix(i).unwrap();
            prop_assert!(close(&w, &want[i], e));
            prop_assert_eq!(w.flags, got[i].flags);
            prop_assert_eq!(job.parent(i), if par[i] < 0 { None } else { Some(par[i] as usize) });
        }
    }

    /// No input makes the job or the hierarchy update panic: random flags (valid or not) and
    /// any float bits in the frames.
    #[test]
    fn pose_job_never_panics(
        node_flags in proptest::collection::vec(0u32..16, 1..30),
        bits in proptest::collection::vec(any::<u32>(), 7 * 30),
    ) {
        let n = node_flags.len();
        let frames: Vec<HAnimInterpFrame> = (0..n)
            .map(|i| {
                let b = |k: usize| f32::from_bits(bits[7 * i + k]);
                HAnimInterpFrame { q: Quat::from_xyzw(b(0), b(1), b(2), b(3)), t: Vec3::new(b(4), b(5), b(6)) }
            })
            .collect();
        if let Ok(mut job) = PoseJob::new(&node_flags) {
            let mut out = vec![RwMatrix::IDENTITY; n];
            job.run(&frames, &RwMatrix::IDENTITY, Some(&mut out)).unwrap();
            prop_assert!(job.run(&frames[1..], &RwMatrix::IDENTITY, None).is_err());
            let mut h = Hierarchy::create(n, Some(&node_flags), None, 0, 36).unwrap();
            let mut play = HierarchyAnim::new(&h).unwrap();
            play.interpolator_mut().frames_mut().copy_from_slice(&frames);
            play.update_matrices(&mut h, &mut Frames::new()).unwrap();
        } else {
            prop_assert!(hanim::check_topology(&node_flags).is_err());
        }
    }
}

// ---------------------------------------------------------------------------------------
// Corpus

const EXAMPLES: &str = "rwsdk37/examples";

/// Every clump with a skin and an HAnim hierarchy in the corpus.
const CLUMPS: [&str; 5] = [
    "rwsdk37/examples/hanim1/models/clump.dff",
    "rwsdk37/examples/hanim2/models/base.dff",
    "rwsdk37/examples/hanim2/models/delta.dff",
    "rwsdk37/examples/hanimsub/models/tophalf.dff",
    "gta/wuzimu.dff",
];

/// Every animation in the corpus.
const ANIMS: [&str; 11] = [
    "rwsdk37/examples/hanim1/models/anim0.anm",
    "rwsdk37/examples/hanim1/models/anim1.anm",
    "rwsdk37/examples/hanim4/models/uncompressed.anm",
    "rwsdk37/examples/hanim4/models/compressed.anm",
    "rwsdk37/examples/hanim2/models/base.anm",
    "rwsdk37/examples/hanim2/models/delta.anm",
    "rwsdk37/examples/hanimsub/models/clump.anm",
    "rwsdk37/examples/hanimsub/models/tophalf.anm",
    "rwsdk37/examples/hanimsub/models/bothalf.anm",
    "rwsdk37/examples/hanimsub/models/lleg.anm",
    "rwsdk37/examples/hanimsub/models/rleg.anm",
];

/// A corpus clump with its hierarchy taken out of the frame extension, attached, its parent
/// frame set.
struct Rig {
    clump: Clump,
    h: Hierarchy,
}

fn rig(root: &Path, rel: &str, e: &Engine) -> Rig {
    let bytes = std::fs::read(root.join(rel)).unwrap_or_else(|err| panic!("{rel}: {err}"));
    let read = RwFile::read(&bytes, e).unwrap();
    let mut clump = match read.file.objects.into_iter().next() {
        Some(Object::Clump(c)) => *c,
        _ => panic!("{rel}: not a clump"),
    };
    let hf = hanim::clump_find_hierarchy(&clump).expect("hierarchy");
    let mut h = hanim::clump_get_hierarchy(&clump).unwrap().clone();
    h.set_parent_frame(Some(hf));
    h.attach(&mut clump.frames).unwrap();
    clump.frames.sync_dirty();
    Rig { clump, h }
}

fn read_anim(root: &Path, rel: &str) -> rw_anim::anim::AnyAnimation {
    registry()
        .read_file(root.join(rel))
        .unwrap_or_else(|e| panic!("{rel}: {e}"))
}

fn playable(root: &Path, rel: &str) -> Arc<dyn PlayableAnimation<HAnimInterpFrame>> {
    read_anim(root, rel).into_playable().expect("HAnim frames")
}

impl Rig {
    fn bind_ltms(&mut self) -> Vec<RwMatrix> {
        let frames = &mut self.clump.frames;
        self.h
            .nodes()
            .iter()
            .map(|n| frames.get_ltm(n.frame.unwrap()).unwrap())
            .collect()
    }
    fn update(&mut self, play: &mut HierarchyAnim) {
        play.update_matrices(&mut self.h, &mut self.clump.frames)
            .unwrap();
    }
    fn matrices(&self) -> Vec<RwMatrix> {
        self.h.matrix_array().unwrap().to_vec()
    }
}

/// Whether two quaternions are equal up to sign within `tol` per component.
fn qclose(a: Quat, b: Quat, tol: f32) -> bool {
    let (a, b) = (glam::Vec4::from(a), glam::Vec4::from(b));
    (a - b).abs().max_element() <= tol || (a + b).abs().max_element() <= tol
}

/// The relative difference of a world matrix from a reference: row difference over
/// (1 + |reference position|).
fn rel(a: &RwMatrix, reference: &RwMatrix) -> f32 {
    mdiff(a, reference) / (1.0 + reference.pos.length())
}

/// Every corpus clump plays every corpus animation whose node count matches its hierarchy
/// (hanim1 × anim0, anim1, uncompressed, compressed; hanim2 base and delta × base.anm,
/// delta.anm; hanimsub × clump, tophalf, bothalf; the GTA clump's 32 nodes match none):
/// over 1.5 durations in 1/30 s steps (so through a wrap) and with the world-space, LTM and
/// modelling update flags in turn, every world matrix and every frame LTM stays finite.
#[test]
fn corpus_every_clump_plays_every_matching_animation() {
    let Some(root) = corpus() else { return };
    let e = engine();
    let mut pairs = Vec::new();
    for rel_c in CLUMPS {
        let mut r = rig(&root, rel_c, &e);
        let n = r.h.num_nodes();
        for rel_a in ANIMS {
            let a = read_anim(&root, rel_a);
            if a.num_nodes() != Some(n) {
                continue;
            }
            pairs.push((rel_c, rel_a));
            let d = a.duration();
            let mut play = HierarchyAnim::new(&r.h).unwrap();
            play.set_current_anim(a.into_playable().unwrap()).unwrap();
            let steps = (1.5 * d * 30.0) as usize;
            for s in 0..steps {
                r.h.set_flags([0, flags::UPDATE_LTMS, flags::UPDATE_MODELLING_MATRICES][s % 3]);
                play.add_anim_time(1.0 / 30.0).unwrap();
                r.update(&mut play);
                assert!(
                    r.h.matrix_array().unwrap().iter().all(finite),
                    "{rel_c} {rel_a} step {s}"
                );
            }
            for node in r.h.nodes() {
                assert!(finite(
                    &r.clump.frames.get_ltm(node.frame.unwrap()).unwrap()
                ));
            }
        }
    }
    assert_eq!(pairs.len(), 11, "{pairs:#?}");
}

/// The bind pose (see the file comment): IBMs agree with the frames; at time 0 anim0, base and
/// delta reproduce it; hanimsub's animations do on all nodes but the mirrored ID 2001;
/// anim1 and hanim4's animations start elsewhere.
#[test]
fn corpus_time_zero_and_the_bind_pose() {
    let Some(root) = corpus() else { return };
    let e = engine();
    for rel_c in CLUMPS {
        let mut r = rig(&root, rel_c, &e);
        let ltms = r.bind_ltms();
        // inverse(IBM) × LTM(atomic frame) = bone LTM.
        let (ai, s) = r
            .clump
            .atomics
            .iter()
            .enumerate()
            .find_map(|(i, _)| {
                r.clump
                    .atomic_geometry(i)
                    .and_then(skin::geometry_get_skin)
                    .map(|s| (i, s.clone()))
            })
            .expect("a skinned atomic");
        let af = FrameId(r.clump.atomics[ai].frame as u32);
        let altm = r.clump.frames.get_ltm(af).unwrap();
        assert_eq!(s.num_bones(), r.h.num_nodes());
        for (i, ibm) in s.skin_to_bone_matrices().iter().enumerate() {
            let bind = RwMatrix::multiply(&ibm.invert().unwrap(), &altm);
            assert!(rel(&bind, &ltms[i]) < 1e-4, "{rel_c} bone {i}");
        }
    }
    let cases: [(&str, &[&str], &[usize], bool); 4] = [
        (
            "hanim1/models/clump.dff",
            &["hanim1/models/anim0.anm"],
            &[],
            true,
        ),
        (
            "hanim2/models/base.dff",
            &["hanim2/models/base.anm", "hanim2/models/delta.anm"],
            &[],
            true,
        ),
        (
            "hanim2/models/delta.dff",
            &["hanim2/models/base.anm", "hanim2/models/delta.anm"],
            &[],
            true,
        ),
        (
            "hanimsub/models/tophalf.dff",
            &[
                "hanimsub/models/clump.anm",
                "hanimsub/models/tophalf.anm",
                "hanimsub/models/bothalf.anm",
            ],
            &[22],
            true,
        ),
    ];
    for (rel_c, anims, off, _) in cases {
        let mut r = rig(&root, &format!("{EXAMPLES}/{rel_c}"), &e);
        let ltms = r.bind_ltms();
        for rel_a in anims {
            let mut play = HierarchyAnim::new(&r.h).unwrap();
            play.set_current_anim(playable(&root, &format!("{EXAMPLES}/{rel_a}")))
                .unwrap();
            r.update(&mut play);
            for (i, m) in r.matrices().iter().enumerate() {
                let err = rel(m, &ltms[i]);
                if off.contains(&i) {
                    assert!(err > 1e-2, "{rel_c} {rel_a} node {i}: {err}");
                } else {
                    assert!(err < 1e-3, "{rel_c} {rel_a} node {i}: {err}");
                }
            }
        }
    }
    // hanimsub node 22 (ID 2001): a mirrored frame, a 180° keyframe.
    let r = rig(
        &root,
        &format!("{EXAMPLES}/hanimsub/models/tophalf.dff"),
        &e,
    );
    let n22 = r.h.nodes()[22];
    assert_eq!(n22.id, 2001);
    let m = r.clump.frames.matrix(n22.frame.unwrap()).unwrap();
    assert!((m.determinant() + 1.0).abs() < 1e-5);
    let a = read_anim(&root, &format!("{EXAMPLES}/hanimsub/models/clump.anm"));
    let k = a.downcast_ref::<StdKeyScheme>().unwrap().frames[22].data;
    assert!(quat::dot(k.q, rz(180.0)).abs() > 1.0 - 1e-6);
    let same = |x: &str, y: &str| {
        std::fs::read(root.join(format!("{EXAMPLES}/hanimsub/models/{x}"))).unwrap()
            == std::fs::read(root.join(format!("{EXAMPLES}/hanimsub/models/{y}"))).unwrap()
    };
    assert!(same("clump.anm", "bothalf.anm"));
    assert!(!same("clump.anm", "tophalf.anm"));
    assert_eq!(
        std::fs::read(root.join(format!("{EXAMPLES}/hanim1/models/anim1.anm"))).unwrap(),
        std::fs::read(root.join(format!("{EXAMPLES}/hanim4/models/uncompressed.anm"))).unwrap()
    );
    // Animations that do not start in the bind pose.
    let mut r = rig(&root, &format!("{EXAMPLES}/hanim1/models/clump.dff"), &e);
    let ltms = r.bind_ltms();
    for rel_a in [
        "hanim1/models/anim1.anm",
        "hanim4/models/uncompressed.anm",
        "hanim4/models/compressed.anm",
    ] {
        let mut play = HierarchyAnim::new(&r.h).unwrap();
        play.set_current_anim(playable(&root, &format!("{EXAMPLES}/{rel_a}")))
            .unwrap();
        r.update(&mut play);
        let worst = r
            .matrices()
            .iter()
            .zip(&ltms)
            .map(|(m, b)| rel(m, b))
            .fold(0.0, f32::max);
        assert!(worst > 0.1, "{rel_a}: {worst}");
    }
}

/// hanim4: the compressed animation against the uncompressed one at 100 times over the
/// duration. The interpolated frames differ by at most the half-float quantisation (2⁻¹² per
/// quaternion component; scalar·2⁻¹² per translation component); the world matrices by at most
/// that error carried down the hierarchy: with δ = 2⁻¹², a local rotation is off by at most
/// 17δ (spectral norm: 3 × 4√2·δ per element), a world rotation by its parent's error plus
/// that, a world position by its parent's plus the parent's rotation error × |t| plus the
/// translation error.
#[test]
fn corpus_hanim4_compressed_matches_uncompressed() {
    let Some(root) = corpus() else { return };
    let e = engine();
    let mut r = rig(&root, &format!("{EXAMPLES}/hanim1/models/clump.dff"), &e);
    let cmp = read_anim(&root, &format!("{EXAMPLES}/hanim4/models/compressed.anm"));
    let scalar = cmp.downcast_ref::<CmpKeyScheme>().unwrap().custom.scalar;
    let smax = scalar.abs().max_element();
    let mut pc = HierarchyAnim::new(&r.h).unwrap();
    pc.set_current_anim(cmp.into_playable().unwrap()).unwrap();
    let un = playable(&root, &format!("{EXAMPLES}/hanim4/models/uncompressed.anm"));
    let d = un.duration();
    let mut pu = HierarchyAnim::new(&r.h).unwrap();
    pu.set_current_anim(un).unwrap();
    let delta = 2f32.powi(-12);
    let job = PoseJob::for_hierarchy(&r.h).unwrap();
    let n = r.h.num_nodes();
    let mut hc = r.h.clone();
    let (mut worst_q, mut worst_t, mut worst_ratio) = (0.0f32, 0.0f32, 0.0f32);
    for s in 0..100 {
        let time = d * s as f32 / 99.0;
        pu.set_current_anim_time(time).unwrap();
        pc.set_current_anim_time(time).unwrap();
        for (a, b) in pu.frames().iter().zip(pc.frames()) {
            let dq = (glam::Vec4::from(a.q) - glam::Vec4::from(b.q))
                .abs()
                .max_element();
            let dt = (a.t - b.t).abs().max_element();
            worst_q = worst_q.max(dq);
            worst_t = worst_t.max(dt);
            assert!(dq <= delta + 1e-6, "{time}: {dq}");
            assert!(dt <= smax * delta + 1e-5, "{time}: {dt}");
        }
        r.update(&mut pu);
        pc.update_matrices(&mut hc, &mut r.clump.frames).unwrap();
        let (mu, mc) = (r.matrices(), hc.matrix_array().unwrap().to_vec());
        let mut rot_err = vec![0.0f32; n];
        let mut pos_err = vec![0.0f32; n];
        for i in 0..n {
            let (pr, pp) = job
                .parent(i)
                .map_or((0.0, 0.0), |p| (rot_err[p], pos_err[p]));
            rot_err[i] = pr + 17.0 * delta;
            pos_err[i] = pp + pr * pu.frames()[i].t.length() + 3f32.sqrt() * smax * delta;
            let dr = [
                mu[i].right - mc[i].right,
                mu[i].up - mc[i].up,
                mu[i].at - mc[i].at,
            ]
            .iter()
            .map(|v| v.abs().max_element())
            .fold(0.0, f32::max);
            let dp = (mu[i].pos - mc[i].pos).length();
            assert!(
                dr <= rot_err[i] + 1e-5,
                "{time} node {i}: rotation {dr} > {}",
                rot_err[i]
            );
            assert!(
                dp <= pos_err[i] + 1e-4,
                "{time} node {i}: position {dp} > {}",
                pos_err[i]
            );
            worst_ratio = worst_ratio.max(dp / pos_err[i]);
        }
    }
    // The comparison is not vacuous: the animations do differ.
    assert!(worst_q > 1e-5 && worst_t > 1e-4, "{worst_q} {worst_t}");
    assert!(worst_ratio > 0.01, "{worst_ratio}");
}

/// hanim2's delta example (R-AD-1/2): `delta.anm` made a delta at time 0 plays the identity
/// at time 0; added onto `base.anm` (`RpHAnimHierarchyAddTogether(out, base, delta)`), node by
/// node `q = base.q ⊗ D(0).q⁻¹ ⊗ D(t).q` and `t = base.t + D(t).t − D(0).t` with D the original
/// delta animation; that is `base` itself on every node but the two the delta animates
/// (19, 20) and at time 0; the result plays through UpdateMatrices on the output only.
#[test]
fn corpus_hanim2_delta_added_onto_base() {
    let Some(root) = corpus() else { return };
    let e = engine();
    let mut r = rig(&root, &format!("{EXAMPLES}/hanim2/models/base.dff"), &e);
    let n = r.h.num_nodes();
    let base_any = read_anim(&root, &format!("{EXAMPLES}/hanim2/models/base.anm"));
    let d_any = read_anim(&root, &format!("{EXAMPLES}/hanim2/models/delta.anm"));
    let original = d_any.downcast_ref::<StdKeyScheme>().unwrap().clone();
    // delta.anm moves nodes 19 and 20 only; its first keys are base.anm's.
    let changing: Vec<usize> = (0..n)
        .filter(|&i| original.frames[i].data != original.frames[n + i].data)
        .collect();
    assert_eq!(changing, vec![19, 20]);
    let base_keys = &base_any.downcast_ref::<StdKeyScheme>().unwrap().frames;
    for i in 0..n {
        let (d, b) = (original.frames[i].data, base_keys[i].data);
        assert!((d.t - b.t).length() < 1e-4);
        assert!(
            (glam::Vec4::from(d.q) - glam::Vec4::from(b.q))
                .abs()
                .max_element()
                < 1e-6
        );
    }
    let mut delta = d_any;
    delta.make_delta(n, 0.0).unwrap();
    let mut base = HierarchyAnim::new(&r.h).unwrap();
    base.set_current_anim(base_any.into_playable().unwrap())
        .unwrap();
    let mut dplay = HierarchyAnim::new(&r.h).unwrap();
    dplay
        .set_current_anim(delta.into_playable().unwrap())
        .unwrap();
    for f in dplay.frames() {
        assert!(
            (glam::Vec4::from(f.q).abs() - glam::Vec4::W)
                .abs()
                .max_element()
                < 1e-5
        );
        assert!(f.t.length() < 1e-5);
    }
    let mut dref = Interpolator::<HAnimInterpFrame>::new(n, 36);
    dref.set_current_anim(Arc::new(original)).unwrap();
    let d0 = dref.frames().to_vec();
    let mut out = HierarchyAnim::new(&r.h).unwrap();
    out.set_key_frame_callbacks(&registry(), 1).unwrap();
    let mut base_h = r.h.clone();
    for time in [0.0, 0.5, 1.7, 3.9, 6.25, 8.75] {
        base.set_current_anim_time(time).unwrap();
        dplay.set_current_anim_time(time).unwrap();
        dref.set_current_time(time).unwrap();
        out.add_together(&base, &dplay).unwrap();
        for i in 0..n {
            let (o, b, dt, d0) = (out.frames()[i], base.frames()[i], dref.frames()[i], d0[i]);
            let want_q = quat::multiply(b.q, quat::multiply(quat::reciprocal(d0.q).unwrap(), dt.q));
            let want_t = b.t + dt.t - d0.t;
            // 1e-4: the file's quaternions are unit only to ~1e-4 (|D(0)| = 0.99997) and
            // nothing renormalises, so r ⊗ slerp(a, b) = slerp(r ⊗ a, r ⊗ b) holds to that
            // order only.
            assert!(qclose(o.q, want_q, 1e-4), "{time} node {i}");
            assert!((o.t - want_t).length() < 1e-4, "{time} node {i}");
            if i != 19 || time == 0.0 {
                assert!(qclose(o.q, b.q, 1e-5), "{time} node {i}");
                assert!((o.t - b.t).length() < 1e-4, "{time} node {i}");
            }
        }
        r.update(&mut out);
        base.update_matrices(&mut base_h, &mut r.clump.frames)
            .unwrap();
        let (mo, mb) = (r.matrices(), base_h.matrix_array().unwrap().to_vec());
        assert!(mo.iter().all(finite));
        for i in 0..n {
            // Node 19's subtree follows its turn; everything else is the base pose.
            let below_19 = {
                let job = PoseJob::for_hierarchy(&r.h).unwrap();
                let mut k = Some(i);
                let mut hit = false;
                while let Some(j) = k {
                    hit |= j == 19;
                    k = job.parent(j);
                }
                hit
            };
            if !below_19 || time == 0.0 {
                assert!(rel(&mo[i], &mb[i]) < 1e-4, "{time} node {i}");
            }
        }
        if time > 1.0 {
            assert!(rel(&mo[20], &mb[20]) > 1e-3, "{time}: the delta shows");
        }
    }
}

/// hanimsub: `tophalf.dff` plays `clump.anm` on the whole hierarchy and `lleg.anm` /
/// `rleg.anm` on the sub-hierarchies at bone IDs 1023 and 1077 (7 nodes each, created with the
/// parent's flags and −1 size as the example does), in the example's order: main add + update,
/// then each sub's add + update. The subs overwrite exactly their nodes, which then equal a
/// pose of the whole hierarchy with the subs' frames in place; `tophalf.anm` and `bothalf.anm`
/// (whole-body animations of 30 tracks) play on the main hierarchy the same way.
#[test]
fn corpus_hanimsub_sub_hierarchy_animations() {
    let Some(root) = corpus() else { return };
    let e = engine();
    let mut r = rig(
        &root,
        &format!("{EXAMPLES}/hanimsub/models/tophalf.dff"),
        &e,
    );
    let n = r.h.num_nodes();
    let mut whole_h = r.h.clone();
    let mut whole = HierarchyAnim::new(&r.h).unwrap();
    whole
        .set_current_anim(playable(
            &root,
            &format!("{EXAMPLES}/hanimsub/models/clump.anm"),
        ))
        .unwrap();
    let (mut sub_shows, mut tophalf_vs_clump) = (0.0f32, 0.0f32);
    for main_anim in ["clump.anm", "tophalf.anm", "bothalf.anm"] {
        let mut main = HierarchyAnim::new(&r.h).unwrap();
        main.set_current_anim(playable(
            &root,
            &format!("{EXAMPLES}/hanimsub/models/{main_anim}"),
        ))
        .unwrap();
        let mut subs = Vec::new();
        for (id, file) in [(1023, "lleg.anm"), (1077, "rleg.anm")] {
            let start = r.h.id_get_index(id).unwrap();
            let sub = r.h.create_sub_hierarchy(start, r.h.flags(), -1).unwrap();
            assert_eq!(sub.num_nodes(), 7);
            let mut play = HierarchyAnim::for_sub_hierarchy(&main, &sub, &r.h).unwrap();
            play.set_current_anim(playable(
                &root,
                &format!("{EXAMPLES}/hanimsub/models/{file}"),
            ))
            .unwrap();
            subs.push((sub, play));
        }
        let job_full = PoseJob::for_hierarchy(&r.h).unwrap();
        let mut job_full = job_full;
        for step in 0..40 {
            main.add_anim_time(1.0 / 30.0).unwrap();
            r.update(&mut main);
            let main_only = r.matrices();
            let mut combined = main.frames().to_vec();
            for (sub, play) in &mut subs {
                play.add_anim_time(1.0 / 30.0).unwrap();
                play.update_sub_matrices(sub, &mut r.h, &mut r.clump.frames)
                    .unwrap();
                let s = sub.start_node();
                combined[s..s + sub.num_nodes()].copy_from_slice(play.frames());
            }
            let m = r.matrices();
            assert!(m.iter().all(finite));
            let mut want = vec![RwMatrix::IDENTITY; n];
            let parent = r.clump.frames.get_ltm(FrameId(0)).unwrap();
            job_full.run(&combined, &parent, Some(&mut want)).unwrap();
            for i in 0..n {
                let in_sub = subs
                    .iter()
                    .any(|(s, _)| (s.start_node()..s.start_node() + 7).contains(&i));
                assert_eq!(
                    rows(&m[i]),
                    rows(&want[i]),
                    "{main_anim} step {step} node {i}"
                );
                if !in_sub {
                    assert_eq!(m[i], main_only[i], "{main_anim} step {step} node {i}");
                }
            }
            if main_anim == "tophalf.anm" {
                whole.add_anim_time(1.0 / 30.0).unwrap();
                whole
                    .update_matrices(&mut whole_h, &mut r.clump.frames)
                    .unwrap();
                let w = whole_h.matrix_array().unwrap();
                let worst = (0..n).map(|i| rel(&m[i], &w[i])).fold(0.0, f32::max);
                tophalf_vs_clump = tophalf_vs_clump.max(worst);
                let s0 = subs[0].0.start_node();
                sub_shows = sub_shows.max(mdiff(&m[s0 + 3], &main_only[s0 + 3]));
            } else {
                assert_eq!(m, main_only, "clump.anm's leg tracks are lleg's and rleg's");
            }
        }
    }
    // With tophalf.anm on the main hierarchy the legs' sub-animations show, and the result is
    // not clump.anm.
    assert!(sub_shows > 0.1, "{sub_shows}");
    assert!(tophalf_vs_clump > 0.1, "{tophalf_vs_clump}");
    // The leg animations start in the bind pose of their legs: lleg on 1023, rleg on 1077.
    let start = |id| r.h.id_get_index(id).unwrap();
    for (id, file) in [(1023, "lleg.anm"), (1077, "rleg.anm")] {
        let a = read_anim(&root, &format!("{EXAMPLES}/hanimsub/models/{file}"));
        let k = &a.downcast_ref::<StdKeyScheme>().unwrap().frames;
        for j in 0..7 {
            let node = r.h.nodes()[start(id) + j];
            let m = r.clump.frames.matrix(node.frame.unwrap()).unwrap();
            let l = stdkey::apply(&HAnimInterpFrame {
                q: k[j].data.q,
                t: k[j].data.t,
            });
            // Except the mirrored ID 2001 at the end of the left leg (see above).
            if node.id != 2001 {
                assert!(mdiff(&l, m) < 1e-3, "{file} node {j}");
            }
        }
    }
}

/// The standard-keyframe fast path of `RpHAnimHierarchyAddAnimTime` (keyframe access
/// compiled in, the quick keyframe-pair search) gives the general
/// `RtAnimInterpolatorAddAnimTime` frames bit for bit: hanim1 × anim0 (56 nodes, the pose
/// benchmark's case) over two durations in 1/60 s steps, then through an animation switch, a
/// backwards step and a wrap; and the pose job built on it gives the matrices of
/// `RpHAnimKeyFrameApply` + `Hierarchy::update_matrices` at every step: bit for bit through
/// the portable pass, within 1e-6 ([`close`]) through the CPU-specific pass where the CPU has
/// AVX and FMA.
#[test]
fn std_key_fast_path_is_bit_for_bit_the_general_path() {
    let Some(root) = corpus() else { return };
    let e = engine();
    let mut r = rig(&root, "rwsdk37/examples/hanim1/models/clump.dff", &e);
    let a0: Arc<dyn PlayableAnimation<HAnimInterpFrame>> =
        read_anim(&root, "rwsdk37/examples/hanim1/models/anim0.anm")
            .into_playable()
            .unwrap();
    let a1: Arc<dyn PlayableAnimation<HAnimInterpFrame>> =
        read_anim(&root, "rwsdk37/examples/hanim1/models/anim1.anm")
            .into_playable()
            .unwrap();
    let n = r.h.num_nodes();
    assert_eq!(n, 56);
    let mut play = HierarchyAnim::new(&r.h).unwrap();
    play.set_current_anim(a0.clone()).unwrap();
    let mut reference = Interpolator::<HAnimInterpFrame>::new(n, 36);
    reference.set_current_anim(a0.clone()).unwrap();
    let bits = |f: &[HAnimInterpFrame]| -> Vec<[u32; 7]> {
        f.iter()
            .map(|f| [f.q.x, f.q.y, f.q.z, f.q.w, f.t.x, f.t.y, f.t.z].map(f32::to_bits))
            .collect()
    };
    let mut job = PoseJob::for_hierarchy(&r.h).unwrap();
    let parent = t(1.0, -2.0, 3.0);
    let mut out = vec![RwMatrix::IDENTITY; n];
    let mut want = vec![RwMatrix::IDENTITY; n];
    let flags_of: Vec<u32> = r.h.nodes().iter().map(|n| n.flags).collect();
    let steps = (2.0 * a0.duration() * 60.0) as usize + 3;
    for s in 0..steps {
        play.add_anim_time(1.0 / 60.0).unwrap();
        reference.add_anim_time(1.0 / 60.0).unwrap();
        assert_eq!(
            play.current_time().to_bits(),
            reference.current_time().to_bits()
        );
        assert_eq!(bits(play.frames()), bits(reference.frames()), "step {s}");
        job.run(play.frames(), &parent, Some(&mut out)).unwrap();
        let world: Vec<_> = job.world().to_vec();
        let locals: Vec<RwMatrix> = play.frames().iter().map(stdkey::apply).collect();
        hanim::local_to_world(&flags_of, &locals, &parent, &mut want).unwrap();
        // The portable pass (what CPUs without AVX run) gives the same bits.
        let mut portable = vec![RwMatrix::IDENTITY; n];
        job.run_portable(play.frames(), &parent, Some(&mut portable))
            .unwrap();
        // The job keeps what it wrote to `out`, from either pass.
        let affine_rows = |w: &glam::Affine3A| -> [V3d; 4] {
            [
                w.matrix3.x_axis.into(),
                w.matrix3.y_axis.into(),
                w.matrix3.z_axis.into(),
                w.translation.into(),
            ]
        };
        for i in 0..n {
            assert_eq!(affine_rows(&world[i]), rows(&out[i]), "step {s}");
            assert_eq!(affine_rows(&job.world()[i]), rows(&portable[i]), "step {s}");
        }
        let e = extent(&want, &parent);
        for ((a, b), c) in out.iter().zip(&want).zip(&portable) {
            assert_eq!(a.flags, c.flags);
            assert!(close(a, c, e), "step {s}: {a:?} vs {c:?}");
            assert_eq!(
                rows(c).map(|v| v.to_array().map(f32::to_bits)),
                rows(b).map(|v| v.to_array().map(f32::to_bits)),
                "step {s}"
            );
        }
    }
    // Another animation, a step back, a wrap forward.
    play.set_current_anim(a1.clone()).unwrap();
    reference.set_current_anim(a1).unwrap();
    for (back, dt) in [(false, 0.4), (true, 0.25), (false, 0.1), (false, 5.0)] {
        if back {
            play.sub_anim_time(dt).unwrap();
            reference.sub_anim_time(dt).unwrap();
        } else {
            play.add_anim_time(dt).unwrap();
            reference.add_anim_time(dt).unwrap();
        }
        assert_eq!(bits(play.frames()), bits(reference.frames()));
    }
    r.update(&mut play);
    assert!(r.h.matrix_array().unwrap().iter().all(finite));
}

/// §3.7a Interpolate, per node: the frames `RpHAnimHierarchyAddAnimTime` /
/// `RpHAnimHierarchySubAnimTime` produce through the batched, pair-cached loop
/// (`stdkey::interpolate_nodes_cached`) are, bit for bit, `RpHAnimKeyFrameInterpolate`
/// (`stdkey::interpolate`, the scalar formula) of each node's current keyframe pair at the
/// current time: hanim1 × anim0 and anim1 over two durations in 1/60 s steps, then backwards
/// steps, a wrap and an animation switch.
#[test]
fn std_key_interpolate_batched_is_bit_for_bit_rp_hanim_key_frame_interpolate() {
    let Some(root) = corpus() else { return };
    let e = engine();
    let r = rig(&root, "rwsdk37/examples/hanim1/models/clump.dff", &e);
    let bits =
        |f: &HAnimInterpFrame| [f.q.x, f.q.y, f.q.z, f.q.w, f.t.x, f.t.y, f.t.z].map(f32::to_bits);
    let mut play = HierarchyAnim::new(&r.h).unwrap();
    for file in ["anim0.anm", "anim1.anm"] {
        let any = read_anim(&root, &format!("rwsdk37/examples/hanim1/models/{file}"));
        let keys = any.downcast_ref::<StdKeyScheme>().unwrap().frames.clone();
        let a: Arc<dyn PlayableAnimation<HAnimInterpFrame>> = any.into_playable().unwrap();
        play.set_current_anim(a.clone()).unwrap();
        let check = |play: &HierarchyAnim, what: &str| {
            let t = play.current_time();
            let interp = play.interpolator();
            let mut spherical = 0;
            for (n, f) in play.frames().iter().enumerate() {
                let (k1, k2) = interp.key_frame_pair(n).unwrap();
                let want = stdkey::interpolate(&keys[k1], &keys[k2], t);
                assert_eq!(bits(f), bits(&want), "{file} {what} node {n} at {t}");
                spherical += usize::from(quat::dot(keys[k1].data.q, keys[k2].data.q).abs() < 0.999);
            }
            spherical
        };
        let mut spherical = 0;
        let steps = (2.0 * a.duration() * 60.0) as usize + 3;
        for s in 0..steps {
            play.add_anim_time(1.0 / 60.0).unwrap();
            spherical += check(&play, &format!("step {s}"));
        }
        for (back, dt) in [
            (true, 0.05),
            (true, 1.0 / 60.0),
            (false, 0.3),
            (true, 5.0),
            (false, 7.5),
        ] {
            if back {
                play.sub_anim_time(dt).unwrap();
            } else {
                play.add_anim_time(dt).unwrap();
            }
            check(&play, &format!("back {back} by {dt}"));
        }
        // Both branches of the formula were exercised.
        assert!(spherical > 0, "{file}: no spherical pair was played");
    }
}
