//! `rwkit pose CLUMP ANIM --time T [--json]`: the world matrices it prints, checked against an
//! independent computation from the file bytes (keyframes read straight from the `.anm`, the
//! push/pop flags from the 0x11E chunk, the parent placement from the frame list, the matrix
//! products in f64), on the hanim1 example and on a clump this test builds; and its errors.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::Arc;

use rw_anim::anim::Animation;
use rw_anim::hanim::{self, Hierarchy};
use rw_anim::stdkey::{StdKey, StdKeyScheme};
use rw_core::frame::FrameId;
use rw_core::matrix::CombineOp;
use rw_core::stream::Writer;
use rw_core::types::{RwMatrix, V3d};
use rw_core::Engine;
use serde_json::Value;

fn rwkit(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rwkit"))
        .args(args)
        .output()
        .expect("rwkit runs")
}

fn corpus() -> Option<PathBuf> {
    rw_corpus::root()
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rwkit-pose-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

// ---------------------------------------------------------------------------------------
// The independent path: bytes → keyframes, flags, frames → f64 matrices.

fn u32_at(b: &[u8], o: usize) -> u32 {
    u32::from_le_bytes(b[o..o + 4].try_into().unwrap())
}
fn i32_at(b: &[u8], o: usize) -> i32 {
    u32_at(b, o) as i32
}
fn f32_at(b: &[u8], o: usize) -> f64 {
    f64::from(f32::from_le_bytes(b[o..o + 4].try_into().unwrap()))
}

/// A matrix as rows right, up, at, pos (row vectors: p' = p·M).
type M = [[f64; 3]; 4];

/// `a × b`: apply a, then b.
fn mul(a: &M, b: &M) -> M {
    let mut out = [[0.0; 3]; 4];
    for r in 0..4 {
        for c in 0..3 {
            out[r][c] = (0..3).map(|k| a[r][k] * b[k][c]).sum::<f64>();
        }
        if r == 3 {
            for c in 0..3 {
                out[r][c] += b[3][c];
            }
        }
    }
    out
}

const IDENTITY: M = [
    [1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, 0.0, 1.0],
    [0.0, 0.0, 0.0],
];

/// The local matrix of a unit quaternion (x, y, z, w) and a translation.
fn from_key(q: [f64; 4], t: [f64; 3]) -> M {
    let [x, y, z, w] = q;
    [
        [
            1.0 - 2.0 * (y * y + z * z),
            2.0 * (x * y + w * z),
            2.0 * (x * z - w * y),
        ],
        [
            2.0 * (x * y - w * z),
            1.0 - 2.0 * (x * x + z * z),
            2.0 * (y * z + w * x),
        ],
        [
            2.0 * (x * z + w * y),
            2.0 * (y * z - w * x),
            1.0 - 2.0 * (x * x + y * y),
        ],
        t,
    ]
}

/// The chunks directly inside `payload`: (type, payload range).
fn children(b: &[u8], mut o: usize, end: usize) -> Vec<(u32, usize, usize)> {
    let mut out = Vec::new();
    while o + 12 <= end {
        let (ty, size) = (u32_at(b, o), u32_at(b, o + 4) as usize);
        out.push((ty, o + 12, o + 12 + size));
        o += 12 + size;
    }
    out
}

/// What the pose needs from a clump file: the hierarchy's node IDs and push/pop flags (0x11E),
/// and the LTM of the parent of the frame carrying it (frame list struct: per frame a 3×3
/// rotation, a position, the parent index).
struct ClumpFacts {
    ids: Vec<i32>,
    flags: Vec<u32>,
    parent_ltm: M,
}

fn clump_facts(b: &[u8]) -> ClumpFacts {
    assert_eq!(u32_at(b, 0), 0x10, "a clump");
    let clump = children(b, 12, 12 + u32_at(b, 4) as usize);
    let &(_, fl, fl_end) = clump.iter().find(|c| c.0 == 0x0E).expect("frame list");
    let fl_children = children(b, fl, fl_end);
    let (_, st, _) = fl_children[0];
    let n_frames = u32_at(b, st) as usize;
    let frame = |i: usize| {
        let o = st + 4 + 56 * i;
        let v = |k: usize| {
            [
                f32_at(b, o + 12 * k),
                f32_at(b, o + 12 * k + 4),
                f32_at(b, o + 12 * k + 8),
            ]
        };
        ([v(0), v(1), v(2), v(3)], i32_at(b, o + 48))
    };
    let ltm = |mut i: i32| {
        let mut m = IDENTITY;
        while i >= 0 {
            let (local, parent) = frame(i as usize);
            m = mul(&m, &local);
            i = parent;
        }
        m
    };
    // Frame k's extension is the (k+1)-th child of the frame list.
    for (k, &(ty, eo, ee)) in fl_children[1..].iter().enumerate() {
        assert_eq!(ty, 0x03);
        assert!(k < n_frames);
        for (pty, po, _) in children(b, eo, ee) {
            if pty == 0x11E && i32_at(b, po + 8) > 0 {
                assert_eq!(i32_at(b, po), 0x100);
                let n = i32_at(b, po + 8) as usize;
                let nodes = po + 20;
                return ClumpFacts {
                    ids: (0..n).map(|i| i32_at(b, nodes + 12 * i)).collect(),
                    flags: (0..n).map(|i| u32_at(b, nodes + 12 * i + 8)).collect(),
                    parent_ltm: ltm(frame(k).1),
                };
            }
        }
    }
    panic!("no hierarchy chunk");
}

/// The first keyframe of every node of a standard `.anm` (the first `n` keyframes, 36 bytes
/// each after the 12-byte chunk header and the 20-byte animation header): q (x, y, z, w), t.
fn first_keys(b: &[u8], n: usize) -> Vec<([f64; 4], [f64; 3])> {
    assert_eq!(u32_at(b, 0), 0x1B);
    assert_eq!(i32_at(b, 12), 0x100);
    assert_eq!(i32_at(b, 16), 1, "standard keyframes");
    (0..n)
        .map(|i| {
            let o = 32 + 36 * i;
            assert_eq!(f32_at(b, o), 0.0, "a first keyframe is at time 0");
            let f = |k: usize| f32_at(b, o + 4 + 4 * k);
            ([f(0), f(1), f(2), f(3)], [f(4), f(5), f(6)])
        })
        .collect()
}

/// World matrices by the push/pop walk: a node's parent is the previous node unless the
/// previous node popped (then the top of the stack) — the stack holding the parents of
/// pushed nodes.
fn world(facts: &ClumpFacts, keys: &[([f64; 4], [f64; 3])]) -> Vec<M> {
    let mut out: Vec<M> = Vec::new();
    let mut stack: Vec<M> = Vec::new();
    let mut parent = facts.parent_ltm;
    for (i, &(q, t)) in keys.iter().enumerate() {
        let m = mul(&from_key(q, t), &parent);
        out.push(m);
        let f = facts.flags[i];
        if f & 2 != 0 {
            stack.push(parent);
        }
        parent = if f & 1 != 0 {
            stack.pop().unwrap_or(facts.parent_ltm)
        } else {
            m
        };
    }
    out
}

/// The printed nodes: (id, index, 16 numbers).
fn parse_json(o: &Output) -> Vec<(i64, u64, Vec<f64>)> {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).expect("JSON");
    let obj = v.as_object().unwrap();
    assert_eq!(obj.keys().collect::<Vec<_>>(), vec!["nodes"]);
    v["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| {
            assert_eq!(n.as_object().unwrap().len(), 3);
            let m: Vec<f64> = n["matrix"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect();
            assert_eq!(m.len(), 16);
            (n["id"].as_i64().unwrap(), n["index"].as_u64().unwrap(), m)
        })
        .collect()
}

fn assert_pose(printed: &[(i64, u64, Vec<f64>)], facts: &ClumpFacts, want: &[M], tol: f64) {
    assert_eq!(printed.len(), want.len());
    for (i, ((id, index, m), w)) in printed.iter().zip(want).enumerate() {
        assert_eq!(*id, i64::from(facts.ids[i]));
        assert_eq!(*index, i as u64);
        // Four rows right, up, at, pos, with the fourth column 0, 0, 0, 1.
        assert_eq!([m[3], m[7], m[11], m[15]], [0.0, 0.0, 0.0, 1.0]);
        let scale = 1.0 + w[3].iter().map(|x| x * x).sum::<f64>().sqrt();
        for r in 0..4 {
            for c in 0..3 {
                let d = (m[4 * r + c] - w[r][c]).abs();
                assert!(
                    d <= tol * scale,
                    "node {i} row {r} col {c}: {} vs {}",
                    m[4 * r + c],
                    w[r][c]
                );
            }
        }
    }
}

// ---------------------------------------------------------------------------------------
// Tests

/// At T = 0 on hanim1's clump with anim0.anm, every node's matrix is the product along the
/// push/pop chain of the animation's first keyframes, from the hierarchy frame's parent LTM.
#[test]
fn hanim1_anim0_at_time_zero_is_the_first_keyframes_chain() {
    let Some(root) = corpus() else { return };
    let dir = root.join("rwsdk37/examples/hanim1/models");
    let (dff, anm) = (dir.join("clump.dff"), dir.join("anim0.anm"));
    let facts = clump_facts(&std::fs::read(&dff).unwrap());
    assert_eq!(facts.ids.len(), 56);
    let keys = first_keys(&std::fs::read(&anm).unwrap(), 56);
    let want = world(&facts, &keys);
    let printed = parse_json(&rwkit(&["pose", s(&dff), s(&anm), "--time", "0", "--json"]));
    // 1e-5 relative: the binary works in f32, this test in f64.
    assert_pose(&printed, &facts, &want, 1e-5);

    // The text form: a header, then per node its index, ID and four rows.
    let o = rwkit(&["pose", s(&dff), s(&anm), "--time", "0"]);
    assert!(o.status.success());
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(text.lines().next().unwrap().contains("56 nodes"));
    assert!(text.contains("node 0  ID 1000\n  right"));
    assert_eq!(text.lines().filter(|l| l.starts_with("node ")).count(), 56);
    assert_eq!(text.lines().filter(|l| l.starts_with("  pos ")).count(), 56);

    // A time past the duration wraps (RpHAnimHierarchySetCurrentAnimTime).
    let a = parse_json(&rwkit(&[
        "pose",
        s(&dff),
        s(&anm),
        "--time",
        "1.25",
        "--json",
    ]));
    let b = parse_json(&rwkit(&[
        "pose",
        s(&dff),
        s(&anm),
        "--time",
        "11.683333",
        "--json",
    ]));
    for ((_, _, x), (_, _, y)) in a.iter().zip(&b) {
        for (u, v) in x.iter().zip(y) {
            assert!((u - v).abs() < 1e-2 * (1.0 + u.abs()), "{u} {v}");
        }
    }
    assert_ne!(a[5].2, printed[5].2, "the pose moves");
}

/// A clump made here: the cube sample with its clump frame moved and turned, a three-node
/// hierarchy 0{1, 2} on a child frame; a two-keyframe animation. At T = 0 the printed
/// matrices are the first keyframes' chain from the clump frame's LTM; at T = 1 (halfway)
/// node 2's translation is halfway.
#[test]
fn made_up_clump_poses_as_computed() {
    let e = {
        let mut e = Engine::init();
        hanim::attach(&mut e).unwrap();
        e.open().unwrap();
        e.start().unwrap();
        e
    };
    let mut clump = rw_core::sample::cube_clump().unwrap();
    let mut place = RwMatrix::translation(V3d::new(5.0, -2.0, 1.0));
    place
        .rotate(V3d::new(0.0, 1.0, 0.0), 30.0, CombineOp::Preconcat)
        .unwrap();
    clump
        .frames
        .transform(FrameId(0), &place, CombineOp::Replace)
        .unwrap();
    let child = clump.frames.create().unwrap();
    clump.frames.add_child(FrameId(0), child).unwrap();
    let nf = hanim::node_flags_from_parents(&[-1, 0, 0]).unwrap();
    let h = Hierarchy::create(3, Some(&nf), Some(&[11, 12, 13]), 0, 36).unwrap();
    hanim::frame_set_id(&mut clump.frames, child, 11).unwrap();
    hanim::frame_set_hierarchy(&mut clump.frames, child, Some(h)).unwrap();
    let mut w = Writer::new();
    clump.write(&e, &mut w).unwrap();
    let dff = tmp("made.dff");
    std::fs::write(&dff, w.into_bytes()).unwrap();

    let k = |deg: f32, x: f32, y: f32| StdKey {
        q: rw_anim::quat::rotation(V3d::new(0.0, 0.0, 1.0), deg).unwrap(),
        t: V3d::new(x, y, 0.0),
    };
    let anim = Animation::from_tracks(
        Arc::new(StdKeyScheme),
        vec![
            vec![(0.0, k(90.0, 1.0, 0.0)), (2.0, k(90.0, 1.0, 0.0))],
            vec![(0.0, k(0.0, 0.0, 2.0)), (2.0, k(45.0, 0.0, 2.0))],
            vec![(0.0, k(0.0, 3.0, 0.0)), (2.0, k(0.0, 5.0, 0.0))],
        ],
        0,
    )
    .unwrap();
    let anm = tmp("made.anm");
    std::fs::write(&anm, anim.to_bytes()).unwrap();

    let dff_bytes = std::fs::read(&dff).unwrap();
    let facts = clump_facts(&dff_bytes);
    assert_eq!(facts.ids, vec![11, 12, 13]);
    assert_eq!(facts.flags, vec![0, 3, 1]);
    let keys = first_keys(&std::fs::read(&anm).unwrap(), 3);
    let printed = parse_json(&rwkit(&["pose", s(&dff), s(&anm), "--time", "0", "--json"]));
    assert_pose(&printed, &facts, &world(&facts, &keys), 1e-5);
    // Halfway: node 2 (a child of node 0, turned 90°) is 4 along node 0's y, i.e. −4 along x
    // before the clump frame's placement.
    let printed = parse_json(&rwkit(&["pose", s(&dff), s(&anm), "--time", "1", "--json"]));
    let mut half = keys.clone();
    half[2].1 = [4.0, 0.0, 0.0];
    let q1 = rw_anim::quat::rotation(V3d::new(0.0, 0.0, 1.0), 22.5).unwrap();
    half[1].0 = [q1.x, q1.y, q1.z, q1.w].map(f64::from);
    assert_pose(&printed, &facts, &world(&facts, &half), 1e-5);
}

/// Errors exit 1 with one clear line on stderr and nothing on stdout: a clump without a
/// hierarchy, a node count mismatch, an unreadable, garbage or truncated file, an animation
/// given as the clump, a non-finite time.
#[test]
fn errors() {
    let garbage = tmp("garbage.dff");
    std::fs::write(&garbage, b"not a renderware file at all").unwrap();
    let missing = tmp("missing.anm");
    let made = tmp("errors.anm");
    let k = StdKey::default();
    std::fs::write(
        &made,
        Animation::from_tracks(Arc::new(StdKeyScheme), vec![vec![(0.0, k), (1.0, k)]; 2], 0)
            .unwrap()
            .to_bytes(),
    )
    .unwrap();
    let truncated = tmp("truncated.anm");
    let bytes = std::fs::read(&made).unwrap();
    std::fs::write(&truncated, &bytes[..bytes.len() - 10]).unwrap();
    let sample = tmp("sample.dff");
    {
        let e = Engine::default();
        std::fs::write(&sample, rw_core::sample::cube_clump_bytes(&e).unwrap()).unwrap();
    }
    let mut cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec![s(&sample).into(), s(&made).into()],
            "no HAnim hierarchy",
        ),
        (vec![s(&garbage).into(), s(&made).into()], "garbage.dff"),
        (vec![s(&missing).into(), s(&made).into()], "missing.anm"),
        (vec![s(&made).into(), s(&made).into()], "no clump"),
    ];
    if let Some(root) = corpus() {
        let dir = root.join("rwsdk37/examples");
        let h1 = dir.join("hanim1/models/clump.dff");
        let h2 = dir.join("hanim2/models/base.dff");
        let a0 = dir.join("hanim1/models/anim0.anm");
        cases.push((
            vec![s(&h2).into(), s(&a0).into()],
            "56 node tracks but the hierarchy",
        ));
        cases.push((vec![s(&h1).into(), s(&made).into()], "2 node tracks"));
        cases.push((vec![s(&h1).into(), s(&truncated).into()], "truncated.anm"));
        cases.push((vec![s(&h1).into(), s(&garbage).into()], "garbage.dff"));
        cases.push((vec![s(&h1).into(), s(&missing).into()], "missing.anm"));
    }
    for (files, want) in cases {
        let mut args: Vec<&str> = vec!["pose"];
        args.extend(files.iter().map(String::as_str));
        args.extend(["--time", "0.5"]);
        let o = rwkit(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        assert!(o.stdout.is_empty(), "{args:?}");
        assert!(
            err.starts_with("rwkit: ") && err.contains(want),
            "{args:?}: {err}"
        );
        assert_eq!(err.lines().count(), 1, "{err}");
    }
    let o = rwkit(&["pose", s(&sample), s(&made), "--time", "nan"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("not a finite number"));
}
