//! Acceptance tests of chapter 17 (RtAnim) with the standard HAnim scheme: spec §7 tests
//! 17–32, the rules of §3.5–3.8 and §4.2, the conformance corpus (every `.anm` reads, writes
//! back byte-identical and plays; hanim2's delta onto its base; hanimsub's sub-animations), and
//! bad input. Expected values are the spec's numbers, hand arithmetic on the test's own
//! keyframes, or glam (an independent quaternion implementation).

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use glam::{Quat, Vec3};
use rw_anim::anim::{
    order, sort_keyframes, AnimRegistry, Animation, CallbackAction, Interpolator, KeyFrame,
    NodeKey, Operand, PlayableAnimation,
};
use rw_anim::cmpkey;
use rw_anim::quat;
use rw_anim::stdkey::{self, HAnimInterpFrame, StdKey, StdKeyScheme};

type Frame = HAnimInterpFrame;
type Interp = Interpolator<Frame>;
const EPS: f32 = 1e-5;

// ---------------------------------------------------------------------------------------------
// Helpers

#[track_caller]
fn assert_v3(a: Vec3, b: Vec3, eps: f32) {
    assert!((a - b).abs().max_element() <= eps, "{a:?} != {b:?}");
}

#[track_caller]
fn assert_same_rotation(a: Quat, b: Quat, eps: f32) {
    let d = (a - b).length().min((a + b).length());
    assert!(d <= eps, "{a:?} is not ±{b:?}");
}

#[track_caller]
fn assert_frames_close(a: &[Frame], b: &[Frame], eps: f32) {
    assert_eq!(a.len(), b.len());
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            (x.q - y.q).length() <= eps && (x.t - y.t).abs().max_element() <= eps,
            "node {i}: {x:?} != {y:?}"
        );
    }
}

fn registry() -> AnimRegistry {
    let mut r = AnimRegistry::new();
    stdkey::register(&mut r).unwrap();
    cmpkey::register(&mut r).unwrap();
    r
}

/// The letters of the seed's example (§17.3.3) in stored order, with node and time.
const SEED_ORDER: [(char, u32, f32); 14] = [
    ('A', 0, 0.0),
    ('E', 1, 0.0),
    ('I', 2, 0.0),
    ('M', 3, 0.0),
    ('B', 0, 2.1),
    ('F', 1, 2.1),
    ('J', 2, 1.2),
    ('N', 3, 4.0),
    ('K', 2, 2.9),
    ('C', 0, 3.2),
    ('G', 1, 3.2),
    ('L', 2, 4.0),
    ('D', 0, 4.0),
    ('H', 1, 4.0),
];

/// Keyframe data for a letter: a rotation about a node-specific axis by 20° per letter and a
/// translation (letter index, node, 1).
fn letter_key(letter: char, node: u32) -> StdKey {
    let li = (letter as u8 - b'A') as f32;
    let axis = [Vec3::Z, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y][node as usize];
    StdKey {
        q: quat::rotation(axis, 20.0 * li).unwrap(),
        t: Vec3::new(li, node as f32, 1.0),
    }
}

/// Test 17's animation in the stored order, with explicit previous-frame links.
fn seed_frames() -> Vec<KeyFrame<StdKey>> {
    let prev: [Option<u32>; 14] = [
        None,
        None,
        None,
        None,
        Some(0),
        Some(1),
        Some(2),
        Some(3),
        Some(6),
        Some(4),
        Some(5),
        Some(8),
        Some(9),
        Some(10),
    ];
    SEED_ORDER
        .iter()
        .zip(prev)
        .map(|(&(l, n, t), p)| KeyFrame::new(p, t, letter_key(l, n)))
        .collect()
}

fn seed_anim() -> Animation<StdKeyScheme> {
    Animation::from_frames(Arc::new(StdKeyScheme), seed_frames(), 0, 4.0)
}

fn seed_arc() -> Arc<Animation<StdKeyScheme>> {
    Arc::new(seed_anim())
}

fn playing(anim: &Arc<Animation<StdKeyScheme>>) -> Interp {
    let mut i = Interp::new(4, 36);
    i.set_current_anim(anim.clone()).unwrap();
    i
}

fn fresh_at(anim: &Arc<Animation<StdKeyScheme>>, t: f32) -> Vec<Frame> {
    let mut i = playing(anim);
    i.add_anim_time(t).unwrap();
    i.frames().to_vec()
}

fn index_of(letter: char) -> usize {
    SEED_ORDER
        .iter()
        .position(|&(l, _, _)| l == letter)
        .unwrap()
}

fn pair_letters(i: &Interp, node: usize) -> (char, char) {
    let (a, b) = i.key_frame_pair(node).unwrap();
    (SEED_ORDER[a].0, SEED_ORDER[b].0)
}

/// An interpolator of `n` nodes with the standard callbacks and the given frames.
fn with_frames(frames: &[Frame]) -> Interp {
    let mut i = Interp::new(frames.len(), 36);
    i.set_key_frame_callbacks(&registry(), 1).unwrap();
    i.frames_mut().copy_from_slice(frames);
    i
}

/// glam's slerp along the shorter arc and a lerp: the blend the spec describes (§3.7a).
fn glam_blend(a: &Frame, b: &Frame, alpha: f32) -> Frame {
    let bq = if a.q.dot(b.q) < 0.0 { -b.q } else { b.q };
    Frame {
        q: a.q.slerp(bq, alpha),
        t: a.t.lerp(b.t, alpha),
    }
}

fn corpus_dir() -> Option<PathBuf> {
    rw_corpus::root()
}

fn find_anm(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return;
    };
    let mut entries: Vec<_> = rd.flatten().map(|e| e.path()).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            find_anm(&p, out);
        } else if p.extension().is_some_and(|e| e.eq_ignore_ascii_case("anm")) {
            out.push(p);
        }
    }
}

fn all_finite(frames: &[Frame]) -> bool {
    frames.iter().all(|f| f.q.is_finite() && f.t.is_finite())
}

// ---------------------------------------------------------------------------------------------
// §7 acceptance tests

/// §7-17 / R-KF-5: the seed's 14 keys, shuffled, sort to `A E I M B F J N K C G L D H` with
/// consistent previous-frame links (K.prev = J = index 6).
#[test]
fn at17_keyframe_sort() {
    let mut keys: Vec<NodeKey<char>> = SEED_ORDER
        .iter()
        .map(|&(l, node, time)| NodeKey {
            node,
            time,
            data: l,
        })
        .collect();
    // A fixed shuffle.
    let mut s = 12345u32;
    for i in (1..keys.len()).rev() {
        s = s.wrapping_mul(1_103_515_245).wrapping_add(12345);
        keys.swap(i, (s >> 16) as usize % (i + 1));
    }
    let (sorted, n) = sort_keyframes(keys).unwrap();
    assert_eq!(n, 4);
    let letters: String = sorted.iter().map(|k| k.data).collect();
    assert_eq!(letters, "AEIMBFJNKCGLDH");
    let times: Vec<f32> = sorted.iter().map(|k| k.time).collect();
    assert_eq!(
        times,
        [0.0, 0.0, 0.0, 0.0, 2.1, 2.1, 1.2, 4.0, 2.9, 3.2, 3.2, 4.0, 4.0, 4.0]
    );
    let k = sorted.iter().position(|k| k.data == 'K').unwrap();
    assert_eq!(sorted[k].prev, Some(6));
    assert_eq!(sorted[6].data, 'J');
    // Every link names the same node's previous keyframe.
    let expected = seed_frames();
    for (a, b) in sorted.iter().zip(&expected) {
        assert_eq!(a.prev, b.prev);
    }
    // Sort errors: a node with one keyframe, duplicate times.
    let one = vec![NodeKey {
        node: 0,
        time: 0.0,
        data: (),
    }];
    assert!(sort_keyframes(one).is_err());
    let dup = vec![
        NodeKey {
            node: 0,
            time: 0.0,
            data: (),
        },
        NodeKey {
            node: 0,
            time: 0.0,
            data: (),
        },
    ];
    assert!(sort_keyframes(dup).is_err());
    let far = vec![
        NodeKey {
            node: u32::MAX,
            time: 0.0,
            data: (),
        },
        NodeKey {
            node: u32::MAX,
            time: 1.0,
            data: (),
        },
    ];
    assert!(sort_keyframes(far).is_err());
}

/// Animations built from per-node tracks come out in the same order.
#[test]
fn r_kf_4_from_tracks_layout() {
    let mut tracks: Vec<Vec<(f32, StdKey)>> = vec![Vec::new(); 4];
    for &(l, n, t) in SEED_ORDER.iter() {
        tracks[n as usize].push((t, letter_key(l, n)));
    }
    for t in &mut tracks {
        t.sort_by(|a, b| a.0.partial_cmp(&b.0).unwrap());
    }
    let a = Animation::from_tracks(Arc::new(StdKeyScheme), tracks, 0).unwrap();
    assert_eq!(a.duration, 4.0);
    assert_eq!(a.frames, seed_frames());
    let bad = vec![
        vec![(0.0, StdKey::default()), (2.0, StdKey::default())],
        vec![(0.0, StdKey::default()), (3.0, StdKey::default())],
    ];
    assert!(Animation::from_tracks(Arc::new(StdKeyScheme), bad, 0).is_err());
}

/// §7-18 / R-KF-7 / §4.2: node count, ANM size, byte-identical round trip with RenderWare's
/// junk previous-frame offsets on the initial keys, and no initial key written as offset 0.
#[test]
fn at18_node_count_and_anm_round_trip() {
    let anim = seed_anim();
    assert_eq!(anim.num_nodes(), Some(4));
    let bytes = anim.to_bytes();
    assert_eq!(u32::from_le_bytes(bytes[0..4].try_into().unwrap()), 0x1B);
    assert_eq!(u32::from_le_bytes(bytes[4..8].try_into().unwrap()), 524);
    assert_eq!(bytes.len(), 12 + 524);
    assert_eq!(anim.stream_size(), 524);
    let prev_word = |b: &[u8], k: usize| {
        let at = 12 + 20 + k * 36 + 32;
        i32::from_le_bytes(b[at..at + 4].try_into().unwrap())
    };
    for k in 0..4 {
        assert_ne!(
            prev_word(&bytes, k),
            0,
            "initial key {k} written as a link to key 0"
        );
    }
    assert_eq!(prev_word(&bytes, 8), 6 * 36, "K links to J");

    // RenderWare's junk (0 − pFrames) on the initial keys survives read → write.
    let mut junk = bytes.clone();
    for k in 0..4 {
        let at = 12 + 20 + k * 36 + 32;
        junk[at..at + 4].copy_from_slice(&0xF366_FFC0u32.to_le_bytes());
    }
    let read = registry().read_anm(&junk).unwrap();
    assert_eq!(read.type_id(), 1);
    assert_eq!(read.num_nodes(), Some(4));
    assert_eq!(read.to_bytes(), junk);
    let typed = read.downcast::<StdKeyScheme>().unwrap();
    assert_eq!(typed.frames, seed_frames());
    assert_eq!(typed.to_bytes(), junk);
}

/// §7-19: rejections.
#[test]
fn at19_rejections() {
    let reg = registry();
    let mut bytes = seed_anim().to_bytes();
    bytes[12..16].copy_from_slice(&0x101i32.to_le_bytes());
    assert!(reg.read_anm(&bytes).is_err(), "version 0x101");

    let mut bytes = seed_anim().to_bytes();
    bytes[16..20].copy_from_slice(&77i32.to_le_bytes());
    assert!(reg.read_anm(&bytes).is_err(), "unregistered scheme");
    assert!(reg.create_animation(77, 4, 0, 1.0).is_none());
    assert!(reg.create_animation(1, 4, 0, 1.0).is_some());

    let mut r = AnimRegistry::new();
    assert!(stdkey::register(&mut r).is_ok());
    assert!(stdkey::register(&mut r).is_err(), "type ID 1 twice");
    assert_eq!(r.interpolator_info(1).unwrap().interp_key_frame_size, 36);
    assert!(r.interpolator_info(2).is_none());

    /// A scheme with a configurable type ID, for filling the registry.
    struct Numbered(i32);
    impl rw_anim::anim::Scheme for Numbered {
        type Key = StdKey;
        type Frame = Frame;
        type Custom = ();
        fn info(&self) -> rw_anim::anim::SchemeInfo {
            rw_anim::anim::SchemeInfo {
                type_id: self.0,
                ..rw_anim::anim::Scheme::info(&StdKeyScheme)
            }
        }
        fn apply(&self, f: &Frame) -> rw_core::types::RwMatrix {
            stdkey::apply(f)
        }
        fn blend(&self, a: &Frame, b: &Frame, x: f32) -> Frame {
            stdkey::blend(a, b, x)
        }
        fn interpolate(&self, a: &KeyFrame<StdKey>, b: &KeyFrame<StdKey>, t: f32, _: &()) -> Frame {
            stdkey::interpolate(a, b, t)
        }
        fn add(&self, a: &Frame, b: &Frame) -> Frame {
            stdkey::add(a, b)
        }
        fn mul_recip(&self, k: &mut KeyFrame<StdKey>, s: &Frame, _: &()) {
            stdkey::mul_recip(&mut k.data, s)
        }
        fn stream_read(
            &self,
            r: &mut rw_core::stream::Reader<'_>,
            n: usize,
            l: &mut rw_anim::anim::PrevLinks,
        ) -> rw_core::Result<(Vec<KeyFrame<StdKey>>, ())> {
            rw_anim::anim::Scheme::stream_read(&StdKeyScheme, r, n, l)
        }
        fn stream_write(
            &self,
            f: &[KeyFrame<StdKey>],
            c: &(),
            l: &rw_anim::anim::PrevLinks,
            w: &mut rw_core::stream::Writer,
        ) {
            rw_anim::anim::Scheme::stream_write(&StdKeyScheme, f, c, l, w)
        }
        fn stream_size(&self, n: usize, c: &()) -> usize {
            rw_anim::anim::Scheme::stream_size(&StdKeyScheme, n, c)
        }
    }
    for id in 0x100..0x10F {
        r.register(Arc::new(Numbered(id))).unwrap();
    }
    assert_eq!(r.schemes().count(), 16);
    assert!(
        r.register(Arc::new(Numbered(0x200))).is_err(),
        "17th scheme"
    );
}

/// §7-20 / R-KF-6: SetCurrentAnim starts at 0 on the first keys with pairs (n, N+n); a scheme
/// frame larger than the interpolator's maximum is refused and changes nothing.
#[test]
fn at20_set_current_anim() {
    let anim = seed_arc();
    let i = playing(&anim);
    assert_eq!(i.current_time(), 0.0);
    assert_eq!(i.current_key_frame_size(), 36);
    assert_eq!(i.next_frame(), Some(8));
    for n in 0..4 {
        assert_eq!(i.key_frame_pair(n), Some((n, 4 + n)));
        let k = &anim.frames[n].data;
        assert_same_rotation(i.frame(n).unwrap().q, k.q, EPS);
        assert_v3(i.frame(n).unwrap().t, k.t, EPS);
    }

    let mut small = Interp::new(4, 24);
    let before = format!("{small:?}");
    assert!(small.set_current_anim(anim.clone()).is_err());
    assert_eq!(format!("{small:?}"), before);
    assert!(small.current_anim().is_none());
    assert!(small.key_frame_callbacks().is_none());

    // The wrong node count for the layout is refused as well.
    let mut three = Interp::new(3, 36);
    assert!(three.set_current_anim(anim.clone()).is_err());
    assert_eq!(three.current_time(), 0.0);
}

/// §7-21 / §3.6: the keyframe pairs after each of four steps of 1.0; node 2 at 2.0.
#[test]
fn at21_add_anim_time_pairs() {
    let anim = seed_arc();
    let mut i = playing(&anim);
    let table = [
        [('A', 'B'), ('E', 'F'), ('I', 'J'), ('M', 'N')],
        [('A', 'B'), ('E', 'F'), ('J', 'K'), ('M', 'N')],
        [('B', 'C'), ('F', 'G'), ('K', 'L'), ('M', 'N')],
        [('C', 'D'), ('G', 'H'), ('K', 'L'), ('M', 'N')],
    ];
    for (step, row) in table.iter().enumerate() {
        i.add_anim_time(1.0).unwrap();
        assert_eq!(i.current_time(), (step + 1) as f32);
        for (n, pair) in row.iter().enumerate() {
            assert_eq!(pair_letters(&i, n), *pair, "t = {}, node {n}", step + 1);
        }
        if step == 1 {
            let j = letter_key('J', 2).t;
            let k = letter_key('K', 2).t;
            assert_v3(i.frame(2).unwrap().t, j + (k - j) * (0.8 / 1.7), EPS);
        }
    }
}

/// §7-22: reaching the duration exactly does not loop; a zero step changes nothing.
#[test]
fn at22_boundary_semantics() {
    let anim = seed_arc();
    let mut i = playing(&anim);
    let loops = Arc::new(Mutex::new(0));
    let l2 = loops.clone();
    i.set_anim_loop_callback(move |_| {
        *l2.lock().unwrap() += 1;
        CallbackAction::Keep
    });
    i.add_anim_time(4.0).unwrap();
    assert_eq!(i.current_time(), 4.0);
    assert_eq!(*loops.lock().unwrap(), 0);
    for (n, letter) in ['D', 'H', 'L', 'N'].iter().enumerate() {
        let k = letter_key(*letter, n as u32);
        assert_same_rotation(i.frame(n).unwrap().q, k.q, EPS);
        assert_v3(i.frame(n).unwrap().t, k.t, EPS);
    }
    let before = i.frames().to_vec();
    let timed = Arc::new(Mutex::new(0));
    let t2 = timed.clone();
    i.set_anim_callback(4.0, move |_| {
        *t2.lock().unwrap() += 1;
        CallbackAction::Keep
    });
    i.add_anim_time(0.0).unwrap();
    assert_eq!(i.frames(), &before[..]);
    assert_eq!(i.current_time(), 4.0);
    assert_eq!(*loops.lock().unwrap(), 0);
    assert_eq!(*timed.lock().unwrap(), 0);
}

/// §7-23 / R-CB-2: looping wraps the time and fires the loop callback once per call.
#[test]
fn at23_looping() {
    let anim = seed_arc();
    let mut i = playing(&anim);
    let loops = Arc::new(Mutex::new(0));
    let l2 = loops.clone();
    i.set_anim_loop_callback(move |_| {
        *l2.lock().unwrap() += 1;
        CallbackAction::Keep
    });
    i.add_anim_time(4.5).unwrap();
    assert_eq!(i.current_time(), 0.5);
    assert_eq!(*loops.lock().unwrap(), 1);
    i.add_anim_time(10.0).unwrap();
    assert_eq!(i.current_time(), 2.5);
    assert_eq!(*loops.lock().unwrap(), 2);
    assert_eq!(i.frames(), &fresh_at(&anim, 2.5)[..]);
}

/// §7-24 / R-CB-1, R-CB-3, R-CB-4: the timed callback runs once per crossing, after the
/// update; returning Remove disables it, Keep keeps it.
#[test]
fn at24_timed_callback() {
    let anim = seed_arc();
    let at2 = fresh_at(&anim, 2.0);
    for keep in [false, true] {
        let mut i = playing(&anim);
        let calls = Arc::new(Mutex::new(Vec::<f32>::new()));
        let c2 = calls.clone();
        let expect = at2.clone();
        let mut first = true;
        i.set_anim_callback(1.9, move |it| {
            c2.lock().unwrap().push(it.current_time());
            if first {
                assert_eq!(it.frames(), &expect[..], "frames already at 2.0");
                first = false;
            }
            if keep {
                CallbackAction::Keep
            } else {
                CallbackAction::Remove
            }
        });
        i.add_anim_time(2.0).unwrap();
        assert_eq!(*calls.lock().unwrap(), vec![2.0]);
        assert_eq!(i.has_anim_callback(), keep);
        // Loop: 2.0 → 4.5 wraps to 0.5, then 0.5 → 2.0 crosses 1.9 again.
        i.add_anim_time(2.5).unwrap();
        i.add_anim_time(1.5).unwrap();
        i.add_anim_time(4.0).unwrap();
        let n = calls.lock().unwrap().len();
        if keep {
            assert_eq!(n, 3, "{:?}", calls.lock().unwrap());
        } else {
            assert_eq!(n, 1);
        }
    }
}

/// §7-25 / R-CB-3: after an update that wraps past a timed callback, the timed callback runs
/// before the loop callback, each once.
#[test]
fn at25_callback_order() {
    let anim = seed_arc();
    let mut i = playing(&anim);
    i.set_current_time(3.9).unwrap();
    let log = Arc::new(Mutex::new(Vec::<&str>::new()));
    let (a, b) = (log.clone(), log.clone());
    i.set_anim_callback(0.25, move |_| {
        a.lock().unwrap().push("timed");
        CallbackAction::Keep
    });
    i.set_anim_loop_callback(move |_| {
        b.lock().unwrap().push("loop");
        CallbackAction::Keep
    });
    i.add_anim_time(0.5).unwrap();
    assert!((i.current_time() - 0.4).abs() < 1e-5);
    assert_eq!(*log.lock().unwrap(), vec!["timed", "loop"]);
}

/// §8-A19: RenderWare's backwards wrap plays forward with AddAnimTime, whose trigger test
/// fires the timed callback a second time; here it fires once per call.
#[test]
fn a19_sub_wrap_fires_timed_callback_once() {
    let anim = seed_arc();
    let mut i = playing(&anim);
    i.add_anim_time(0.5).unwrap();
    let calls = Arc::new(Mutex::new(0));
    let c2 = calls.clone();
    i.set_anim_callback(0.25, move |_| {
        *c2.lock().unwrap() += 1;
        CallbackAction::Keep
    });
    // Crosses 0.25 going back (Sub's test) and again going forward from 0 (Add's test).
    i.sub_anim_time(1.0).unwrap();
    assert_eq!(i.current_time(), 3.5);
    assert_eq!(*calls.lock().unwrap(), 1);
}

/// §7-26 / R-KF-8: playing backwards, resynchronising forwards, wrapping below 0.
#[test]
fn at26_backwards() {
    let anim = seed_arc();
    let mut i = playing(&anim);
    i.add_anim_time(1.7).unwrap();
    i.sub_anim_time(0.9).unwrap();
    assert!((i.current_time() - 0.8).abs() < 1e-6);
    assert_eq!(i.next_frame(), None);
    assert_frames_close(i.frames(), &fresh_at(&anim, 0.8), EPS);
    assert_eq!(pair_letters(&i, 2), ('I', 'J'));
    i.add_anim_time(0.5).unwrap();
    assert_frames_close(i.frames(), &fresh_at(&anim, 1.3), EPS);
    assert_eq!(pair_letters(&i, 2), ('J', 'K'));

    let mut i = playing(&anim);
    let loops = Arc::new(Mutex::new(0));
    let l2 = loops.clone();
    i.set_anim_loop_callback(move |_| {
        *l2.lock().unwrap() += 1;
        CallbackAction::Keep
    });
    i.add_anim_time(0.5).unwrap();
    i.sub_anim_time(1.0).unwrap();
    assert_eq!(i.current_time(), 3.5);
    assert_eq!(*loops.lock().unwrap(), 1);
    assert_frames_close(i.frames(), &fresh_at(&anim, 3.5), EPS);
}

/// §7-27: SetCurrentTime is Add or Sub by the offset.
#[test]
fn at27_set_current_time() {
    let anim = seed_arc();
    let mut a = playing(&anim);
    a.add_anim_time(1.0).unwrap();
    let mut b = playing(&anim);
    b.add_anim_time(1.0).unwrap();
    a.set_current_time(3.0).unwrap();
    b.add_anim_time(2.0).unwrap();
    assert_eq!(a.current_time(), b.current_time());
    assert_eq!(a.frames(), b.frames());

    a.set_current_time(0.5).unwrap();
    let mut c = playing(&anim);
    c.add_anim_time(3.0).unwrap();
    c.sub_anim_time(2.5).unwrap();
    assert_eq!(a.current_time(), c.current_time());
    assert_eq!(a.frames(), c.frames());
    assert!(a.set_current_time(f32::NAN).is_err());
}

/// §7-28 / R-BL-1, R-BL-3: blending two interpolators into a third.
#[test]
fn at28_blend() {
    let f1 = Frame {
        q: Quat::IDENTITY,
        t: Vec3::ZERO,
    };
    let f2 = Frame {
        q: Quat::from_axis_angle(Vec3::Z, 90f32.to_radians()),
        t: Vec3::new(2.0, 0.0, 0.0),
    };
    let in1 = with_frames(&[f1]);
    let in2 = with_frames(&[f2]);
    let mut out = with_frames(&[Frame::default()]);
    out.blend(&in1, &in2, 0.0).unwrap();
    assert_same_rotation(out.frames()[0].q, f1.q, EPS);
    assert_v3(out.frames()[0].t, f1.t, EPS);
    out.blend(&in1, &in2, 1.0).unwrap();
    assert_same_rotation(out.frames()[0].q, f2.q, EPS);
    assert_v3(out.frames()[0].t, f2.t, EPS);
    out.blend(&in1, &in2, 0.5).unwrap();
    let half = Quat::from_axis_angle(Vec3::Z, 45f32.to_radians());
    assert_same_rotation(out.frames()[0].q, half, EPS);
    assert_v3(out.frames()[0].t, Vec3::new(1.0, 0.0, 0.0), EPS);
    let expected = out.frames()[0];

    // The negated rotation is the same rotation: same result.
    let in2n = with_frames(&[Frame { q: -f2.q, t: f2.t }]);
    out.blend(&in1, &in2n, 0.5).unwrap();
    assert_same_rotation(out.frames()[0].q, expected.q, EPS);
    assert_v3(out.frames()[0].t, expected.t, EPS);

    // Out = In1.
    let mut alias = with_frames(&[f1]);
    alias.blend(Operand::Out, &in2, 0.5).unwrap();
    assert_eq!(alias.frames()[0], expected);
    let mut alias = with_frames(&[f2]);
    alias.blend(&in1, Operand::Out, 0.5).unwrap();
    assert_eq!(alias.frames()[0], expected);

    // No callbacks, or different node counts: errors.
    let mut fresh = Interp::new(1, 36);
    assert!(fresh.blend(&in1, &in2, 0.5).is_err());
    let mut two = with_frames(&[f1, f1]);
    assert!(two.blend(&in1, &in2, 0.5).is_err());
    // RtAnimInterpolatorSetKeyFrameCallBacks with an unknown ID fails.
    assert!(fresh.set_key_frame_callbacks(&registry(), 99).is_err());
}

/// §7-29 / R-BL-4: blends chain.
#[test]
fn at29_blend_chaining() {
    let fa = Frame {
        q: Quat::IDENTITY,
        t: Vec3::ZERO,
    };
    let fb = Frame {
        q: Quat::from_axis_angle(Vec3::X, 1.0),
        t: Vec3::new(0.0, 4.0, 0.0),
    };
    let fc = Frame {
        q: Quat::from_axis_angle(Vec3::new(0.0, 0.6, 0.8), 2.0),
        t: Vec3::new(-2.0, 0.0, 6.0),
    };
    let (a, b, c) = (with_frames(&[fa]), with_frames(&[fb]), with_frames(&[fc]));
    let mut x = with_frames(&[Frame::default()]);
    x.blend(&a, &b, 0.5).unwrap();
    let mut y = with_frames(&[Frame::default()]);
    y.blend(&x, &c, 0.5).unwrap();
    let expected = glam_blend(&glam_blend(&fa, &fb, 0.5), &fc, 0.5);
    assert_same_rotation(y.frames()[0].q, expected.q, EPS);
    assert_v3(y.frames()[0].t, expected.t, EPS);
}

/// §7-30 / R-AD-1, R-AD-2: MakeDelta; the delta at its reference time is the identity, and
/// base + delta reproduces the original.
#[test]
fn at30_make_delta() {
    let original = seed_arc();
    let mut delta = seed_anim();
    delta.make_delta(4, 0.0).unwrap();
    // In place: B's translation is now B − A, and A is the identity.
    let b = index_of('B');
    assert_v3(
        delta.frames[b].data.t,
        letter_key('B', 0).t - letter_key('A', 0).t,
        EPS,
    );
    assert_v3(delta.frames[0].data.t, Vec3::ZERO, EPS);
    let delta = Arc::new(delta);

    let mut d = Interp::new(4, 36);
    d.set_current_anim(delta.clone()).unwrap();
    for f in d.frames() {
        assert_same_rotation(f.q, Quat::IDENTITY, EPS);
        assert_v3(f.t, Vec3::ZERO, EPS);
    }
    let base = playing(&original);
    for t in [0.5, 1.7, 3.9] {
        let mut d = Interp::new(4, 36);
        d.set_current_anim(delta.clone()).unwrap();
        d.add_anim_time(t).unwrap();
        let mut out = Interp::new(4, 36);
        out.set_key_frame_callbacks(&registry(), 1).unwrap();
        out.add_together(&base, &d).unwrap();
        let expect = fresh_at(&original, t);
        for (o, e) in out.frames().iter().zip(&expect) {
            assert_same_rotation(o.q, e.q, 1e-4);
            assert_v3(o.t, e.t, 1e-4);
        }
        // Aliased: Out = In2.
        d.set_key_frame_callbacks(&registry(), 1).unwrap();
        d.add_together(&base, Operand::Out).unwrap();
        assert_eq!(d.frames(), out.frames());
    }
    // Deltas from another time: evaluated there, the delta is the identity.
    let mut d2 = seed_anim();
    d2.make_delta(4, 2.5).unwrap();
    let d2 = Arc::new(d2);
    let mut i = Interp::new(4, 36);
    i.set_current_anim(d2).unwrap();
    i.add_anim_time(2.5).unwrap();
    for f in i.frames() {
        assert_same_rotation(f.q, Quat::IDENTITY, 1e-5);
        assert_v3(f.t, Vec3::ZERO, 1e-5);
    }
    assert!(seed_anim().make_delta(4, f32::NAN).is_err());
    assert!(seed_anim().make_delta(5, 0.0).is_err());
}

/// §7-31 / R-SUB-1, R-SUB-2: sub-interpolator creation.
#[test]
fn at31_sub_interpolator_creation() {
    let parent = Interp::new(5, 36);
    let sub = parent.create_sub(1, 3, None).unwrap();
    assert!(sub.is_sub_interpolator());
    assert_eq!(sub.offset_in_parent(), 1);
    assert_eq!(sub.max_key_frame_size(), 36);
    assert_eq!(sub.num_nodes(), 3);
    assert_eq!(
        parent
            .create_sub(0, 2, Some(24))
            .unwrap()
            .max_key_frame_size(),
        24
    );
    assert!(parent.create_sub(3, 3, None).is_err());
    assert!(
        parent.create_sub(2, 3, None).is_ok(),
        "startNode + numNodes = parent's"
    );
    assert!(parent.create_sub(0, 0, None).is_err());
    assert!(parent.create_sub(usize::MAX, 2, None).is_err());
    assert!(!parent.is_sub_interpolator());
}

fn numbered_frames(n: usize, k: f32) -> Vec<Frame> {
    (0..n)
        .map(|i| Frame {
            q: Quat::from_axis_angle(
                Vec3::new(1.0, i as f32, k).normalize(),
                0.3 * (i as f32 + k),
            ),
            t: Vec3::new(i as f32 * 10.0 + k, k, -k),
        })
        .collect()
}

/// §7-32 / R-SUB-4: blending a sub-interpolator with its parent's topology, both ways.
#[test]
fn at32_blend_sub_interpolator() {
    let reg = registry();
    let pf = numbered_frames(5, 1.0);
    let sf = numbered_frames(3, 7.0);
    let p = with_frames(&pf);
    let mut s = p.create_sub(1, 3, None).unwrap();
    s.set_key_frame_callbacks(&reg, 1).unwrap();
    s.frames_mut().copy_from_slice(&sf);
    let alpha = 0.3;

    for swapped in [false, true] {
        let mut out = with_frames(&numbered_frames(5, 3.0));
        if swapped {
            out.blend_sub_interpolator(&s, &p, alpha).unwrap();
        } else {
            out.blend_sub_interpolator(&p, &s, alpha).unwrap();
        }
        assert_eq!(out.frames()[0], pf[0], "copied bit for bit");
        assert_eq!(out.frames()[4], pf[4], "copied bit for bit");
        for i in 1..4 {
            let e = if swapped {
                glam_blend(&sf[i - 1], &pf[i], alpha)
            } else {
                glam_blend(&pf[i], &sf[i - 1], alpha)
            };
            assert_same_rotation(out.frames()[i].q, e.q, EPS);
            assert_v3(out.frames()[i].t, e.t, EPS);
        }
    }

    let mut out_sub = p.create_sub(1, 3, None).unwrap();
    out_sub.set_key_frame_callbacks(&reg, 1).unwrap();
    out_sub.blend_sub_interpolator(&p, &s, alpha).unwrap();
    for i in 0..3 {
        let e = glam_blend(&pf[i + 1], &sf[i], alpha);
        assert_same_rotation(out_sub.frames()[i].q, e.q, EPS);
        assert_v3(out_sub.frames()[i].t, e.t, EPS);
    }

    // Out is the parent-topology input.
    let mut alias = with_frames(&pf);
    alias
        .blend_sub_interpolator(Operand::Out, &s, alpha)
        .unwrap();
    assert_eq!(alias.frames()[0], pf[0]);
    let e = glam_blend(&pf[2], &sf[1], alpha);
    assert_same_rotation(alias.frames()[2].q, e.q, EPS);

    // Both inputs of the same kind, or a sub outside the parent: errors.
    let mut out = with_frames(&numbered_frames(5, 3.0));
    assert!(out.blend_sub_interpolator(&p, &p, alpha).is_err());
    let small = with_frames(&numbered_frames(3, 0.0));
    let far = Interp::new(9, 36).create_sub(4, 3, None).unwrap();
    let mut far_cb = far;
    far_cb.set_key_frame_callbacks(&reg, 1).unwrap();
    assert!(out.blend_sub_interpolator(&p, &far_cb, alpha).is_err());
    assert!(out.blend_sub_interpolator(&small, &s, alpha).is_err());
}

/// §8-A24: AddSubInterpolator adds a sub's deltas onto its parent's nodes.
#[test]
fn a24_add_sub_interpolator() {
    let reg = registry();
    let pf = numbered_frames(5, 1.0);
    let sf = numbered_frames(3, 2.0);
    let p = with_frames(&pf);
    let mut s = p.create_sub(2, 3, None).unwrap();
    s.set_key_frame_callbacks(&reg, 1).unwrap();
    s.frames_mut().copy_from_slice(&sf);
    let mut out = with_frames(&numbered_frames(5, 9.0));
    out.add_sub_interpolator(&p, &s).unwrap();
    assert_eq!(out.frames()[0], pf[0]);
    assert_eq!(out.frames()[1], pf[1]);
    for i in 2..5 {
        let e_q = pf[i].q * sf[i - 2].q;
        assert_same_rotation(out.frames()[i].q, e_q, EPS);
        assert_v3(out.frames()[i].t, pf[i].t + sf[i - 2].t, EPS);
    }
    assert!(out.add_sub_interpolator(&s, &p).is_err());
}

// ---------------------------------------------------------------------------------------------
// Further rules

/// §3.7a: the standard interpolation at a keyframe's time gives that keyframe; at the middle of
/// a pair the spherical blend of its rotations and the mean of its translations; `apply` gives
/// the matrix of the rotation with the translation as `pos`.
#[test]
fn r_std_interpolate_and_apply() {
    let k1 = KeyFrame::new(
        None,
        1.0,
        StdKey {
            q: Quat::IDENTITY,
            t: Vec3::ZERO,
        },
    );
    let q2 = Quat::from_axis_angle(Vec3::Y, 1.2);
    let k2 = KeyFrame::new(
        Some(0),
        3.0,
        StdKey {
            q: q2,
            t: Vec3::new(0.0, 0.0, 8.0),
        },
    );
    let mid = stdkey::interpolate(&k1, &k2, 2.0);
    assert_same_rotation(mid.q, Quat::from_axis_angle(Vec3::Y, 0.6), EPS);
    assert_v3(mid.t, Vec3::new(0.0, 0.0, 4.0), EPS);
    assert_eq!(stdkey::interpolate(&k1, &k2, 1.0).t, Vec3::ZERO);
    // §8-A38: a zero-length pair gives the second keyframe.
    let k3 = KeyFrame::new(
        Some(0),
        1.0,
        StdKey {
            q: q2,
            t: Vec3::ONE,
        },
    );
    assert_eq!(stdkey::interpolate(&k1, &k3, 1.0).t, Vec3::ONE);
    let m = stdkey::apply(&Frame {
        q: q2,
        t: Vec3::new(1.0, 2.0, 3.0),
    });
    let g = glam::Mat3::from_quat(q2);
    assert_v3(m.right, g.x_axis, EPS);
    assert_v3(m.at, g.z_axis, EPS);
    assert_eq!(m.pos, Vec3::new(1.0, 2.0, 3.0));
    let i = playing(&seed_arc());
    let m0 = i.apply(0).unwrap();
    assert_eq!(m0.pos, letter_key('A', 0).t);
    assert!(Interp::new(1, 36).apply(0).is_none());
}

/// The optimised standard-key step gives the same states as the general one.
#[test]
fn r_std_fast_add_time_path() {
    let anim = seed_arc();
    let mut a = playing(&anim);
    let mut b = playing(&anim);
    for dt in [0.3, 0.7, 1.1, 2.9, 0.05, 3.3] {
        a.add_anim_time(dt).unwrap();
        stdkey::add_anim_time(&mut b, dt).unwrap();
        assert_eq!(a.current_time(), b.current_time());
        assert_eq!(a.frames(), b.frames());
        for n in 0..4 {
            assert_eq!(a.key_frame_pair(n), b.key_frame_pair(n));
        }
    }
}

/// Procedural access (§17.7): modified interpolated frames feed blends; modified source
/// keyframes change playback.
#[test]
fn r_procedural_access() {
    let mut anim = seed_anim();
    anim.frames[index_of('B')].data.t = Vec3::new(100.0, 0.0, 0.0);
    let anim = Arc::new(anim);
    let mut i = playing(&anim);
    i.add_anim_time(2.1).unwrap();
    assert_eq!(i.key_frame_pair(0), Some((index_of('B'), index_of('C'))));
    assert_v3(i.frame(0).unwrap().t, Vec3::new(100.0, 0.0, 0.0), EPS);
    i.frame_mut(0).unwrap().t = Vec3::new(-1.0, 0.0, 0.0);
    let mut out = with_frames(&[Frame::default(); 4]);
    out.blend(&i, &i, 0.5).unwrap();
    assert_v3(out.frames()[0].t, Vec3::new(-1.0, 0.0, 0.0), EPS);
    // The scheme's sizes through the registry, as §17.7.1 describes.
    let info = registry().interpolator_info(anim.type_id()).unwrap();
    assert_eq!(info.anim_key_frame_size, 36);
    assert!(i.frame(4).is_none());
}

/// A callback may replace the animation (the hanim1 pattern) and the update does not touch the
/// state afterwards (R-CB-5).
#[test]
fn r_cb_5_callback_changes_interpolator() {
    let anim = seed_arc();
    let mut other = seed_anim();
    for k in &mut other.frames {
        k.data.t += Vec3::new(0.0, 0.0, 50.0);
    }
    let other = Arc::new(other);
    let o2 = other.clone();
    let mut i = playing(&anim);
    i.set_anim_loop_callback(move |it| {
        it.set_current_anim(o2.clone()).unwrap();
        it.clear_anim_loop_callback();
        CallbackAction::Keep
    });
    i.add_anim_time(4.5).unwrap();
    assert_eq!(
        i.current_time(),
        0.0,
        "the callback's SetCurrentAnim stands"
    );
    assert!(
        !i.has_anim_loop_callback(),
        "the callback's own change stands"
    );
    assert!((i.frame(0).unwrap().t.z - 51.0).abs() < EPS);
}

/// Playing a compressed animation and a standard one on the same interpolator type; the
/// registry hands out playable animations only for the right frame type.
#[test]
fn r_any_animation_plays() {
    let reg = registry();
    let any = reg.read_anm(&seed_anim().to_bytes()).unwrap();
    assert!(any.is::<StdKeyScheme>());
    assert!(!any.is::<cmpkey::CmpKeyScheme>());
    assert!(any.plays_as::<Frame>());
    assert!(any.clone().downcast::<cmpkey::CmpKeyScheme>().is_none());
    let p: Arc<dyn PlayableAnimation<Frame>> = any.into_playable().unwrap();
    let mut i = Interp::new(4, 36);
    i.set_current_anim(p).unwrap();
    i.add_anim_time(2.0).unwrap();
    assert_eq!(i.frames(), &fresh_at(&seed_arc(), 2.0)[..]);
    assert!(reg.scheme::<StdKeyScheme>(1).is_some());
    assert!(reg.scheme::<StdKeyScheme>(2).is_none());
}

// ---------------------------------------------------------------------------------------------
// Bad input

/// Broken previous-frame links read (they are kept raw for a rewrite) but do not play.
#[test]
fn bad_broken_prev_links() {
    let reg = registry();
    let good = seed_anim().to_bytes();
    let prev_at = |k: usize| 12 + 20 + k * 36 + 32;
    let cases: [(usize, i32); 5] = [
        (8, 8 * 36),  // K links to itself
        (8, 13 * 36), // K links forwards
        (8, 37),      // not a multiple of 36
        (9, 0),       // C links to initial A, which B already follows
        (4, 5 * 36),  // B (a second key) links forwards
    ];
    for (k, raw) in cases {
        let mut b = good.clone();
        b[prev_at(k)..prev_at(k) + 4].copy_from_slice(&raw.to_le_bytes());
        let a = reg.read_anm(&b).unwrap();
        assert_eq!(a.to_bytes(), b, "kept raw for the rewrite");
        let p = a.into_playable::<Frame>().unwrap();
        let mut i = Interp::new(4, 36);
        assert!(i.set_current_anim(p).is_err(), "key {k} offset {raw}");
    }
    // A keyframe earlier than its previous one.
    let mut a = seed_anim();
    a.frames[index_of('K')].time = 1.0;
    assert!(Interp::new(4, 36).set_current_anim(Arc::new(a)).is_err());
}

/// Counts that do not fit in the chunk, truncated chunks and negative counts are errors.
#[test]
fn bad_counts_and_truncation() {
    let reg = registry();
    let good = seed_anim().to_bytes();
    let mut b = good.clone();
    b[20..24].copy_from_slice(&15i32.to_le_bytes());
    assert!(
        reg.read_anm(&b).is_err(),
        "15 keyframes in a 14-keyframe chunk"
    );
    b[20..24].copy_from_slice(&i32::MAX.to_le_bytes());
    assert!(reg.read_anm(&b).is_err());
    b[20..24].copy_from_slice(&(-1i32).to_le_bytes());
    assert!(reg.read_anm(&b).is_err());
    for cut in [0, 5, 12, 20, 31, 100, good.len() - 1] {
        assert!(reg.read_anm(&good[..cut]).is_err(), "cut at {cut}");
    }
    // Fewer keyframes than the chunk holds: the rest is kept and written back.
    let mut b = good.clone();
    b[20..24].copy_from_slice(&13i32.to_le_bytes());
    let a = reg.read_anm(&b).unwrap();
    assert_eq!(a.num_frames(), 13);
    assert_eq!(a.to_bytes(), b);
    assert!(reg.read_anm(&[]).is_err());
}

/// NaN and infinite times read and write back bit for bit, but an interpolator refuses them;
/// NaN, negative and infinite time steps are errors; a zero duration is refused.
#[test]
fn bad_nan_times_and_steps() {
    let reg = registry();
    let mut b = seed_anim().to_bytes();
    let time_at = |k: usize| 12 + 20 + k * 36;
    b[time_at(8)..time_at(8) + 4].copy_from_slice(&f32::NAN.to_bits().to_le_bytes());
    let a = reg.read_anm(&b).unwrap();
    assert_eq!(a.to_bytes(), b);
    let mut i = Interp::new(4, 36);
    assert!(i.set_current_anim(a.into_playable().unwrap()).is_err());

    let mut b = seed_anim().to_bytes();
    b[28..32].copy_from_slice(&f32::INFINITY.to_bits().to_le_bytes());
    let a = reg.read_anm(&b).unwrap();
    assert!(Interp::new(4, 36)
        .set_current_anim(a.into_playable().unwrap())
        .is_err());

    let mut zero = seed_anim();
    zero.duration = 0.0;
    assert!(Interp::new(4, 36).set_current_anim(Arc::new(zero)).is_err());

    let mut i = playing(&seed_arc());
    for dt in [f32::NAN, -1.0, f32::INFINITY] {
        assert!(i.add_anim_time(dt).is_err());
        assert!(i.sub_anim_time(dt).is_err());
    }
    assert_eq!(i.current_time(), 0.0);
    // Huge steps wrap without hanging.
    i.add_anim_time(1.0e30).unwrap();
    assert!((0.0..=4.0).contains(&i.current_time()));
    i.sub_anim_time(3.0e29).unwrap();
    assert!((0.0..=4.0).contains(&i.current_time()));
    assert!(all_finite(i.frames()));
    // No animation.
    assert!(Interp::new(4, 36).add_anim_time(1.0).is_err());
}

/// Every single-byte corruption of a small file reads or fails cleanly, and whatever reads
/// either plays with finite-time handling or is refused — never a panic.
#[test]
fn bad_byte_flips_never_panic() {
    let reg = registry();
    let good = seed_anim().to_bytes();
    for at in 0..good.len() {
        for v in [0x00u8, 0xFF, 0x80, 0x7F] {
            let mut b = good.clone();
            b[at] = v;
            let Ok(a) = reg.read_anm(&b) else { continue };
            let _ = a.to_bytes();
            let n = a.num_nodes().unwrap_or(4);
            if let Some(p) = a.into_playable::<Frame>() {
                let mut i = Interp::new(n, 36);
                if i.set_current_anim(p).is_ok() {
                    for _ in 0..6 {
                        i.add_anim_time(0.77).unwrap();
                    }
                    i.sub_anim_time(1.9).unwrap();
                    i.set_current_time(3.3).unwrap();
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Conformance corpus

/// Every `.anm` of the corpus reads, writes back byte-identical, and plays through its
/// duration with finite values.
#[test]
fn corpus_every_anm_round_trips_and_plays() {
    let Some(dir) = corpus_dir() else { return };
    let mut files = Vec::new();
    find_anm(&dir, &mut files);
    assert!(!files.is_empty(), "no .anm files under {}", dir.display());
    let reg = registry();
    for path in &files {
        let bytes = std::fs::read(path).unwrap();
        let anim = reg
            .read_anm(&bytes)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert_eq!(
            anim.to_bytes(),
            bytes,
            "{} does not round-trip",
            path.display()
        );
        assert_eq!(anim.stream_size() + 12, bytes.len());
        let n = anim
            .num_nodes()
            .unwrap_or_else(|| panic!("{}: no node count", path.display()));
        anim.validate(n)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let d = anim.duration();
        let p = anim.into_playable::<Frame>().unwrap();
        let mut i = Interp::new(n, 36);
        i.set_current_anim(p).unwrap();
        assert!(all_finite(i.frames()));
        let steps = (d * 30.0).ceil() as usize + 5;
        for _ in 0..steps {
            i.add_anim_time(1.0 / 30.0).unwrap();
            assert!(
                all_finite(i.frames()),
                "{} at {}",
                path.display(),
                i.current_time()
            );
            for node in 0..n {
                let m = i.apply(node).unwrap();
                assert!(
                    m.right.is_finite()
                        && m.up.is_finite()
                        && m.at.is_finite()
                        && m.pos.is_finite()
                );
            }
        }
        i.sub_anim_time(d * 0.37).unwrap();
        assert!(all_finite(i.frames()));
        eprintln!("{}: {} nodes, {d} s, ok", path.display(), n);
    }
}

fn corpus_std(dir: &Path, rel: &str) -> Option<Animation<StdKeyScheme>> {
    let path = dir.join(rel);
    let Ok(bytes) = std::fs::read(&path) else {
        eprintln!("!!! SKIPPED: {} not in the corpus !!!", path.display());
        return None;
    };
    Some(registry().read_anm(&bytes).unwrap().downcast().unwrap())
}

/// hanim2: `delta.anm`, made a delta at time 0 (as the example does at load), adds onto
/// `base.anm`. Nodes whose two delta keyframes are equal in the file get the base pose; the
/// one animated node gets base ⊗ (its rotation change since time 0).
#[test]
fn corpus_hanim2_delta_onto_base() {
    let Some(dir) = corpus_dir() else { return };
    let (Some(base), Some(delta_src)) = (
        corpus_std(&dir, "rwsdk37/examples/hanim2/models/base.anm"),
        corpus_std(&dir, "rwsdk37/examples/hanim2/models/delta.anm"),
    ) else {
        return;
    };
    let n = base.num_nodes().unwrap();
    assert_eq!(n, 33);
    assert_eq!(delta_src.num_nodes(), Some(n));
    // The node the delta file visibly animates, from its raw keyframes (66 keyframes for 33
    // nodes: a first and a last one each); node 19 turns by more than 0.1 in quaternion units.
    assert_eq!(delta_src.num_frames(), 2 * n);
    let moving: Vec<usize> = (0..n)
        .filter(|&k| (delta_src.frames[k].data.q - delta_src.frames[n + k].data.q).length() > 0.1)
        .collect();
    assert_eq!(moving, vec![19]);
    let original = Arc::new(delta_src.clone());
    let mut delta = delta_src;
    delta.make_delta(n, 0.0).unwrap();
    let reg = registry();
    let mut b = Interp::new(n, 36);
    b.set_current_anim(Arc::new(base)).unwrap();
    let mut d = Interp::new(n, 36);
    d.set_current_anim(Arc::new(delta)).unwrap();
    let mut src = Interp::new(n, 36);
    src.set_current_anim(original).unwrap();
    let d0 = src.frames().to_vec();
    let mut out = Interp::new(n, 36);
    out.set_key_frame_callbacks(&reg, 1).unwrap();
    for step in 0..60 {
        if step > 0 {
            b.add_anim_time(0.23).unwrap();
            d.add_anim_time(0.23).unwrap();
            src.add_anim_time(0.23).unwrap();
        }
        out.add_together(&b, &d).unwrap();
        assert!(all_finite(out.frames()));
        for (k, d0k) in d0.iter().enumerate() {
            // out = base + (source − source at 0): q = base ⊗ (recip(d0) ⊗ source), t = base + Δt.
            let (o, bf, sf) = (out.frames()[k], b.frames()[k], src.frames()[k]);
            let change = d0k.q.conjugate() / d0k.q.length_squared() * sf.q;
            assert_same_rotation(o.q, bf.q * change, 1e-4);
            assert_v3(o.t, bf.t + (sf.t - d0k.t), 1e-4);
            if k != 19 {
                assert_same_rotation(o.q, bf.q, 1e-4);
            }
        }
        if step == 20 {
            let turned = (out.frames()[19].q - b.frames()[19].q).length();
            assert!(
                turned > 0.01,
                "node 19 is not animated by the delta ({turned})"
            );
        }
    }
}

#[test]
fn corpus_hanimsub_animations_play() {
    let Some(dir) = corpus_dir() else { return };
    let m = "rwsdk37/examples/hanimsub/models/";
    let names = [
        "clump.anm",
        "tophalf.anm",
        "bothalf.anm",
        "lleg.anm",
        "rleg.anm",
    ];
    let mut anims = Vec::new();
    for name in names {
        let Some(a) = corpus_std(&dir, &format!("{m}{name}")) else {
            return;
        };
        anims.push(Arc::new(a));
    }
    let reg = registry();
    for a in &anims[..3] {
        assert_eq!(a.num_nodes(), Some(30));
    }
    for a in &anims[3..] {
        assert_eq!(a.num_nodes(), Some(7));
    }
    let mut main = Interp::new(30, 36);
    main.set_current_anim(anims[1].clone()).unwrap();
    let mut lleg = main.create_sub(16, 7, None).unwrap();
    lleg.set_current_anim(anims[3].clone()).unwrap();
    let mut rleg = main.create_sub(23, 7, None).unwrap();
    rleg.set_current_anim(anims[4].clone()).unwrap();
    let mut out = Interp::new(30, 36);
    out.set_key_frame_callbacks(&reg, 1).unwrap();
    for _ in 0..90 {
        main.add_anim_time(1.0 / 60.0).unwrap();
        lleg.add_anim_time(1.0 / 60.0).unwrap();
        rleg.add_anim_time(1.0 / 60.0).unwrap();
        out.blend_sub_interpolator(&main, &lleg, 1.0).unwrap();
        out.blend_sub_interpolator(Operand::Out, &rleg, 1.0)
            .unwrap();
        assert!(all_finite(out.frames()));
        // With alpha 1 the legs overwrite their nodes (the sub applied after the main).
        for j in 0..7 {
            assert_same_rotation(out.frames()[16 + j].q, lleg.frames()[j].q, 1e-5);
            assert_same_rotation(out.frames()[23 + j].q, rleg.frames()[j].q, 1e-5);
        }
        assert_eq!(out.frames()[0], main.frames()[0]);
        assert_eq!(out.frames()[15], main.frames()[15]);
    }
    // The whole-body animation on the same main interpolator, then a blend to the bottom half.
    let mut whole = Interp::new(30, 36);
    whole.set_current_anim(anims[0].clone()).unwrap();
    let mut bottom = Interp::new(30, 36);
    bottom.set_current_anim(anims[2].clone()).unwrap();
    whole.add_anim_time(0.3).unwrap();
    bottom.add_anim_time(0.5).unwrap();
    out.blend(&whole, &bottom, 0.25).unwrap();
    assert!(all_finite(out.frames()));
    // Keyframe structure: a 7-node layout.
    assert!(order::validate_keyframes(&anims[3].frames, 7, anims[3].duration).is_ok());
}
