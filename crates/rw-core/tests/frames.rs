//! Acceptance tests for matrices, frames and the camera frustum (core spec §5: AT-11, AT-12,
//! AT-13, AT-14, AT-16, AT-33) and the frame-list layout rule R-FR-9 on the corpus.
//!
//! Corpus tests read `RWKIT_CORPUS` (or `../shared/corpus` from the project root) and skip
//! loudly when neither exists. Frame lists are read by a tiny parser in this file so the tests
//! do not depend on the clump reader.

use std::path::{Path, PathBuf};

use rw_core::frame::{FrameId, FrameRecord, Frames};
use rw_core::frustum::{
    frustum_planes, frustum_test_sphere, CameraProjection, CameraView, FrustumTest,
};
use rw_core::matrix::{CombineOp, MatrixTolerance};
use rw_core::plugin::Extension;
use rw_core::types::{RwMatrix, Sphere, V2d, V3d, MATRIX_INTERNAL_IDENTITY};

fn assert_v3(got: V3d, want: [f32; 3], tol: f32, what: &str) {
    let want = V3d::from(want);
    assert!(
        (got - want).abs().max_element() <= tol,
        "{what}: got {got}, want {want}"
    );
}

// ---------------------------------------------------------------------------------------------
// AT-11

#[test]
fn at_11_rotation_and_combine_order() {
    let mut m = RwMatrix::IDENTITY;
    m.rotate(V3d::Z, 90.0, CombineOp::Replace).unwrap();
    assert_v3(m.right, [0.0, 1.0, 0.0], 1e-6, "right");
    assert_v3(m.up, [-1.0, 0.0, 0.0], 1e-6, "up");
    assert_v3(m.at, [0.0, 0.0, 1.0], 1e-6, "at");
    assert_v3(
        m.transform_point(V3d::X),
        [0.0, 1.0, 0.0],
        1e-6,
        "(1,0,0)·M",
    );

    let mut pre = RwMatrix::translation(V3d::X);
    pre.rotate(V3d::Z, 90.0, CombineOp::Preconcat).unwrap();
    assert_v3(
        pre.transform_point(V3d::X),
        [1.0, 1.0, 0.0],
        1e-6,
        "PRECONCAT",
    );

    let mut post = RwMatrix::translation(V3d::X);
    post.rotate(V3d::Z, 90.0, CombineOp::Postconcat).unwrap();
    assert_v3(
        post.transform_point(V3d::X),
        [0.0, 2.0, 0.0],
        1e-6,
        "POSTCONCAT",
    );
}

// ---------------------------------------------------------------------------------------------
// AT-12, AT-13

struct Chain {
    frames: Frames,
    a: FrameId,
    b: FrameId,
    c: FrameId,
    r: FrameId,
    r1: FrameId,
}

/// A → B → C, each modelling = translation (1,0,0), and an unrelated root R with one child.
fn chain() -> Chain {
    let mut frames = Frames::new();
    let [a, b, c, r, r1] = [(); 5].map(|_| frames.create().unwrap());
    for f in [a, b, c] {
        frames.translate(f, V3d::X, CombineOp::Replace).unwrap();
    }
    frames
        .translate(r, V3d::new(7.0, 0.0, 0.0), CombineOp::Replace)
        .unwrap();
    frames
        .translate(r1, V3d::new(0.0, 7.0, 0.0), CombineOp::Replace)
        .unwrap();
    frames.add_child(a, b).unwrap();
    frames.add_child(b, c).unwrap();
    frames.add_child(r, r1).unwrap();
    Chain {
        frames,
        a,
        b,
        c,
        r,
        r1,
    }
}

#[test]
fn at_12_ltm_dirty_propagation() {
    let Chain {
        mut frames,
        a,
        b,
        c,
        r,
        r1,
    } = chain();
    assert_eq!(frames.root(c).unwrap(), a);
    assert_eq!(frames.dirty_roots(), &[a, r]);

    let n0 = frames.ltm_recomputations();
    assert_v3(
        frames.get_ltm(c).unwrap().pos,
        [3.0, 0.0, 0.0],
        1e-4,
        "LTM(C)",
    );
    assert_eq!(frames.ltm_recomputations() - n0, 3);

    frames
        .translate(a, V3d::new(0.0, 5.0, 0.0), CombineOp::Postconcat)
        .unwrap();
    frames
        .translate(a, V3d::new(0.0, 5.0, 0.0), CombineOp::Postconcat)
        .unwrap();
    assert_eq!(frames.dirty_roots().iter().filter(|&&f| f == a).count(), 1);
    assert!(frames.dirty(c).unwrap());

    let n1 = frames.ltm_recomputations();
    assert_v3(
        frames.get_ltm(c).unwrap().pos,
        [3.0, 10.0, 0.0],
        1e-4,
        "LTM(C)",
    );
    assert_eq!(frames.ltm_recomputations() - n1, 3, "A, B and C recomputed");
    assert_v3(
        frames.get_ltm(b).unwrap().pos,
        [2.0, 10.0, 0.0],
        1e-4,
        "LTM(B)",
    );
    assert_eq!(
        frames.ltm_recomputations() - n1,
        3,
        "B was already synchronised"
    );
    // Nothing under R was touched: its cached LTMs are still the creation-time identity.
    for f in [r, r1] {
        assert_eq!(frames.get(f).unwrap().cached_ltm().pos, V3d::ZERO);
    }

    frames
        .translate(c, V3d::new(0.0, 0.0, 1.0), CombineOp::Postconcat)
        .unwrap();
    let n2 = frames.ltm_recomputations();
    assert_v3(
        frames.get_ltm(c).unwrap().pos,
        [3.0, 10.0, 1.0],
        1e-4,
        "LTM(C)",
    );
    assert_eq!(frames.ltm_recomputations() - n2, 1, "only C recomputed");

    // _rwFrameSyncDirty: C's objects must resynchronise; an atomic on C with its object
    // sphere centred at the origin gets the world centre LTM(C)·(0,0,0) = (3,10,1).
    let resync = frames.sync_dirty();
    assert!(resync.contains(&c));
    assert!(frames.dirty_roots().is_empty());
    assert!(!frames.dirty(c).unwrap() && !frames.dirty(r).unwrap());
    let ltm_c = *frames.get(c).unwrap().cached_ltm();
    assert_v3(
        ltm_c.transform_point(V3d::ZERO),
        [3.0, 10.0, 1.0],
        1e-4,
        "world sphere",
    );
    // R's hierarchy was synchronised by the sync: R1 = (7,0,0) + (0,7,0).
    assert_v3(
        frames.get_ltm(r1).unwrap().pos,
        [7.0, 7.0, 0.0],
        1e-4,
        "LTM(R1)",
    );
}

#[test]
fn at_13_remove_child() {
    let Chain {
        mut frames,
        a,
        b,
        c,
        ..
    } = chain();
    frames.remove_child(b).unwrap();
    assert_eq!(frames.parent(b).unwrap(), None);
    assert_eq!(frames.root(c).unwrap(), b);
    assert_v3(
        frames.get_ltm(b).unwrap().pos,
        [1.0, 0.0, 0.0],
        1e-4,
        "LTM(B)",
    );
    assert_v3(
        frames.get_ltm(c).unwrap().pos,
        [2.0, 0.0, 0.0],
        1e-4,
        "LTM(C)",
    );
    assert_v3(
        frames.get_ltm(a).unwrap().pos,
        [1.0, 0.0, 0.0],
        1e-4,
        "LTM(A)",
    );
    assert!(frames.children(a).unwrap().is_empty());
    assert_eq!(frames.count(a).unwrap(), 1);
    assert_eq!(frames.count(b).unwrap(), 2);
    // After the removal A is no longer an ancestor of C, so AddChild(C, A) is legal here;
    // the error case of AT-13 starts from the initial chain (next test).
    frames.add_child(c, a).unwrap();
    assert_eq!(frames.root(a).unwrap(), b);
    assert_v3(
        frames.get_ltm(a).unwrap().pos,
        [3.0, 0.0, 0.0],
        1e-4,
        "LTM(A) under C",
    );
}

#[test]
fn at_13_add_child_under_own_descendant_is_error() {
    let Chain {
        mut frames,
        a,
        b,
        c,
        ..
    } = chain();
    let dirty_before = frames.dirty_roots().to_vec();
    assert!(frames.add_child(c, a).is_err());
    assert!(frames.add_child(a, a).is_err());
    assert_eq!(frames.parent(a).unwrap(), None);
    assert_eq!(frames.parent(b).unwrap(), Some(a));
    assert_eq!(frames.parent(c).unwrap(), Some(b));
    assert_eq!(frames.children(a).unwrap(), &[b]);
    assert_eq!(frames.children(c).unwrap(), &[] as &[FrameId]);
    assert_eq!(frames.root(c).unwrap(), a);
    assert_eq!(frames.dirty_roots(), dirty_before.as_slice());
    assert_v3(
        frames.get_ltm(c).unwrap().pos,
        [3.0, 0.0, 0.0],
        1e-4,
        "LTM(C)",
    );
}

// ---------------------------------------------------------------------------------------------
// AT-33 (frustum part)

#[test]
fn at_33_frustum_test_sphere() {
    let view = CameraView {
        view_window: V2d::new(1.0, 1.0),
        view_offset: V2d::ZERO,
        near: 1.0,
        far: 100.0,
        projection: CameraProjection::Perspective,
    };
    let planes = frustum_planes(&RwMatrix::IDENTITY, &view).unwrap();
    let test = |c: [f32; 3], radius: f32| {
        frustum_test_sphere(
            &planes,
            &Sphere {
                center: V3d::from(c),
                radius,
            },
        )
    };
    assert_eq!(test([0.0, 0.0, 50.0], 1.0), FrustumTest::Inside);
    assert_eq!(test([0.0, 0.0, -5.0], 1.0), FrustumTest::Outside);
    assert_eq!(test([0.0, 0.0, 1.0], 0.5), FrustumTest::Boundary);
    assert_eq!(test([60.0, 0.0, 50.0], 1.0), FrustumTest::Outside);
    assert_eq!(FrustumTest::Outside as i32, 0);
    assert_eq!(FrustumTest::Boundary as i32, 1);
    assert_eq!(FrustumTest::Inside as i32, 2);
}

// ---------------------------------------------------------------------------------------------
// Corpus: frame lists (L-6) read by a minimal parser.

fn corpus() -> Option<PathBuf> {
    rw_corpus::root()
}

fn u32_at(b: &[u8], off: usize) -> u32 {
    u32::from_le_bytes(b[off..off + 4].try_into().unwrap())
}

fn f32_at(b: &[u8], off: usize) -> f32 {
    f32::from_bits(u32_at(b, off))
}

fn v3_at(b: &[u8], off: usize) -> V3d {
    V3d::new(f32_at(b, off), f32_at(b, off + 4), f32_at(b, off + 8))
}

/// The frame-list records of a clump file (a 0x10 chunk whose children are a Struct, then a
/// FrameList 0x0E whose first child is the Struct of L-6). Extensions are left empty.
fn frame_records(path: &Path) -> Vec<FrameRecord> {
    let data = std::fs::read(path).unwrap();
    assert_eq!(u32_at(&data, 0), 0x10, "{}: not a clump", path.display());
    let clump_end = 12 + u32_at(&data, 4) as usize;
    // Skip the clump Struct.
    let mut off = 12;
    assert_eq!(u32_at(&data, off), 0x01);
    off += 12 + u32_at(&data, off + 4) as usize;
    assert!(off < clump_end);
    assert_eq!(
        u32_at(&data, off),
        0x0E,
        "{}: no frame list",
        path.display()
    );
    let s = off + 12;
    assert_eq!(u32_at(&data, s), 0x01, "frame list Struct");
    let payload = s + 12;
    let n = u32_at(&data, payload) as usize;
    assert_eq!(
        u32_at(&data, s + 4) as usize,
        4 + 56 * n,
        "Struct size 4 + 56·n"
    );
    (0..n)
        .map(|i| {
            let r = payload + 4 + 56 * i;
            let flags = u32_at(&data, r + 52);
            FrameRecord {
                matrix: RwMatrix {
                    right: v3_at(&data, r),
                    up: v3_at(&data, r + 12),
                    at: v3_at(&data, r + 24),
                    pos: v3_at(&data, r + 36),
                    flags,
                },
                parent: u32_at(&data, r + 48) as i32,
                stream_flags: flags,
                extension: Extension::default(),
            }
        })
        .collect()
}

fn dff_files(root: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let p = entry.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|e| e.eq_ignore_ascii_case("dff")) {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// Builds the hierarchy from the records, lays it out anew from frame 0 and returns the
/// parent array of that layout.
fn relaid_parents(records: Vec<FrameRecord>) -> (Vec<FrameId>, Vec<i32>) {
    let n = records.len();
    let frames = Frames::from_records(records).unwrap();
    let order = frames.stream_order(FrameId(0)).unwrap();
    assert_eq!(order.len(), n, "frame 0 is the only root");
    let parents = frames
        .to_records(&order)
        .unwrap()
        .iter()
        .map(|r| r.parent)
        .collect();
    (order, parents)
}

#[test]
fn at_16_frame_list_layout_hanim1() {
    let Some(corpus) = corpus() else { return };
    let records = frame_records(&corpus.join("rwsdk37/examples/hanim1/models/clump.dff"));
    let file_parents: Vec<i32> = records.iter().map(|r| r.parent).collect();
    assert_eq!(file_parents.len(), 57);
    assert_eq!(
        &file_parents[..22],
        &[-1, 0, 1, 2, 3, 3, 3, 6, 7, 8, 9, 5, 11, 12, 13, 4, 15, 16, 17, 17, 17, 20]
    );
    let (order, parents) = relaid_parents(records);
    assert_eq!(parents, file_parents);
    assert_eq!(order, (0..57).map(FrameId).collect::<Vec<_>>());
}

#[test]
fn r_fr_9_frame_list_layout() {
    let Some(corpus) = corpus() else { return };
    let files = dff_files(&corpus);
    assert_eq!(files.len(), 39, "corpus clumps");
    let mut total = 0;
    for path in files {
        let records = frame_records(&path);
        total += records.len();
        let file_parents: Vec<i32> = records.iter().map(|r| r.parent).collect();
        let file_flags: Vec<u32> = records.iter().map(|r| r.stream_flags).collect();
        let n = records.len();
        let frames = Frames::from_records(records).unwrap();
        let order = frames.stream_order(FrameId(0)).unwrap();
        assert_eq!(
            order,
            (0..n as u32).map(FrameId).collect::<Vec<_>>(),
            "{}",
            path.display()
        );
        let written = frames.to_records(&order).unwrap();
        let parents: Vec<i32> = written.iter().map(|r| r.parent).collect();
        assert_eq!(parents, file_parents, "{}", path.display());
        let flags: Vec<u32> = written.iter().map(|r| r.stream_flags).collect();
        assert_eq!(
            flags,
            file_flags,
            "{}: flags written back raw",
            path.display()
        );

        // The same hierarchy built by the API with ids in reverse file order (so id order
        // says nothing), children attached in ascending file index: the layout must still
        // reproduce the file order.
        let mut rebuilt = Frames::new();
        let ids: Vec<FrameId> = {
            let mut v: Vec<FrameId> = (0..n).map(|_| rebuilt.create().unwrap()).collect();
            v.reverse();
            v
        };
        for (i, &p) in file_parents.iter().enumerate() {
            if p >= 0 {
                rebuilt.add_child(ids[p as usize], ids[i]).unwrap();
            }
        }
        let order = rebuilt.stream_order(ids[0]).unwrap();
        let file_index: Vec<usize> = order
            .iter()
            .map(|id| ids.iter().position(|x| x == id).unwrap())
            .collect();
        assert_eq!(file_index, (0..n).collect::<Vec<_>>(), "{}", path.display());
        let parents: Vec<i32> = rebuilt
            .to_records(&order)
            .unwrap()
            .iter()
            .map(|r| r.parent)
            .collect();
        assert_eq!(parents, file_parents, "{}: rebuilt", path.display());
    }
    assert_eq!(total, 288, "frame records in the corpus (L-6)");
}

#[test]
fn at_14_corpus_ltms() {
    let Some(corpus) = corpus() else { return };
    let tunnel = frame_records(&corpus.join("rwsdk37/examples/uvanim/models/tunnel.dff"));
    let mut frames = Frames::from_records(tunnel).unwrap();
    let l2 = frames.get_ltm(FrameId(2)).unwrap();
    assert_v3(l2.pos, [85.23904, 0.0, 67.28643], 1e-3, "tunnel LTM(2).pos");
    let l5 = frames.get_ltm(FrameId(5)).unwrap();
    assert_v3(
        l5.pos,
        [-22.57017, 30.17274, -105.89232],
        1e-3,
        "tunnel LTM(5).pos",
    );
    assert_v3(
        l5.at,
        [-0.19122, -0.12993, 0.97291],
        1e-3,
        "tunnel LTM(5).at",
    );

    let hanim = frame_records(&corpus.join("rwsdk37/examples/hanim1/models/clump.dff"));
    let mut frames = Frames::from_records(hanim).unwrap();
    let l10 = frames.get_ltm(FrameId(10)).unwrap();
    assert_v3(
        l10.pos,
        [-6.36955, -37.95546, -0.37520],
        1e-3,
        "hanim1 LTM(10).pos",
    );
    let l56 = frames.get_ltm(FrameId(56)).unwrap();
    assert_v3(
        l56.pos,
        [8.93494, -0.12394, 3.40316],
        1e-3,
        "hanim1 LTM(56).pos",
    );
    let mut depth = 0;
    let mut f = FrameId(56);
    while let Some(p) = frames.parent(f).unwrap() {
        depth += 1;
        f = p;
    }
    assert_eq!(depth, 14, "frame 56 is 14 levels below the root");
    assert_eq!(f, FrameId(0));
}

#[test]
fn r_mx_5_corpus_flags_do_not_describe_rows() {
    let Some(corpus) = corpus() else { return };
    // L-6: flags 0x3 ×285, 0x0 ×2, 0x20003 ×1 over the 288 records.
    let mut hist = std::collections::BTreeMap::new();
    for path in dff_files(&corpus) {
        for r in frame_records(&path) {
            *hist.entry(r.stream_flags).or_insert(0usize) += 1;
        }
    }
    assert_eq!(
        hist.into_iter().collect::<Vec<_>>(),
        vec![(0, 2), (3, 285), (0x20003, 1)]
    );
    let tol = MatrixTolerance::default();
    // hanim1: 12 frames store 3 but are not orthonormal.
    let hanim = frame_records(&corpus.join("rwsdk37/examples/hanim1/models/clump.dff"));
    let lying = hanim
        .iter()
        .filter(|r| r.stream_flags == 3 && r.matrix.classify(&tol) & 3 != 3)
        .count();
    assert_eq!(lying, 12);
    // tophalf: a mirrored frame (det −1) storing flags 0; inverting it still works.
    let top = frame_records(&corpus.join("rwsdk37/examples/hanimsub/models/tophalf.dff"));
    let mirrored: Vec<&FrameRecord> = top
        .iter()
        .filter(|r| (r.matrix.determinant() + 1.0).abs() < 1e-4)
        .collect();
    assert_eq!(mirrored.len(), 1);
    assert_eq!(mirrored[0].stream_flags, 0);
    let m = mirrored[0].matrix;
    let id = RwMatrix::multiply(&m, &m.invert().unwrap());
    assert!(
        id.classify(&MatrixTolerance {
            normal: 1e-4,
            orthogonal: 1e-4,
            identity: 1e-4
        }) & MATRIX_INTERNAL_IDENTITY
            != 0
    );
    // The GTA root frame stores 0x20003.
    let gta = frame_records(&corpus.join("gta/wuzimu.dff"));
    assert_eq!(gta.len(), 33);
    assert_eq!(gta[0].stream_flags, 0x20003);
}
