//! Clumps with their frame hierarchies: AT-12's atomic world sphere through the clump
//! (R-FR-6, R-AC-4), added and re-parented frames written back in RenderWare's layout
//! (R-FR-9) with atomic frame indices remapped.

use rw_core::atomic::Atomic;
use rw_core::frame::FrameId;
use rw_core::matrix::CombineOp;
use rw_core::sample::cube_clump;
use rw_core::stream::{LibraryId, Writer};
use rw_core::types::V3d;
use rw_core::{Engine, RwFile};

fn write(c: &rw_core::clump::Clump, e: &Engine) -> Vec<u8> {
    let mut w = Writer::new();
    c.write(e, &mut w).unwrap();
    w.into_bytes()
}

/// AT-12 (atomic part): an atomic on C of the chain A → B → C has its world sphere at
/// (3,10,1) after the sync, and the dirty list is empty afterwards.
#[test]
fn at_12_atomic_world_sphere_after_sync() {
    let mut clump = cube_clump().unwrap();
    let a = FrameId(0);
    clump
        .frames
        .translate(a, V3d::X, CombineOp::Replace)
        .unwrap();
    let b = clump.frames.create().unwrap();
    let c = clump.frames.create().unwrap();
    clump.frames.add_child(a, b).unwrap();
    clump.frames.add_child(b, c).unwrap();
    clump
        .frames
        .translate(b, V3d::X, CombineOp::Replace)
        .unwrap();
    clump
        .frames
        .translate(c, V3d::X, CombineOp::Replace)
        .unwrap();
    // The cube's sphere is centred at the origin.
    clump.atomics[0].frame = c.0 as i32;
    clump.sync_dirty();
    assert_eq!(
        clump.atomic_world_bounding_sphere(0).unwrap().center,
        V3d::new(3.0, 0.0, 0.0)
    );
    for _ in 0..2 {
        clump
            .frames
            .translate(a, V3d::new(0.0, 5.0, 0.0), CombineOp::Postconcat)
            .unwrap();
    }
    clump
        .frames
        .translate(c, V3d::new(0.0, 0.0, 1.0), CombineOp::Postconcat)
        .unwrap();
    assert_eq!(clump.frames.dirty_roots(), &[a]);
    clump.sync_dirty();
    assert!(clump.frames.dirty_roots().is_empty());
    let s = clump.atomic_world_bounding_sphere(0).unwrap();
    assert!(
        (s.center - V3d::new(3.0, 10.0, 1.0)).length() < 1e-6,
        "{:?}",
        s.center
    );
    assert!((s.radius - 0.866_025_4).abs() < 1e-6);
}

/// R-AC-4: the world radius scales with the LTM's largest row.
#[test]
fn r_ac_4_world_radius_scales() {
    let mut clump = cube_clump().unwrap();
    clump
        .frames
        .scale(FrameId(0), V3d::new(1.0, 3.0, 2.0), CombineOp::Replace)
        .unwrap();
    clump.sync_dirty();
    let s = clump.atomic_world_bounding_sphere(0).unwrap();
    assert!((s.radius - 3.0 * 0.866_025_4).abs() < 1e-5);
}

/// Frames added under the clump frame are written after it and read back; a frame moved
/// under a later frame makes the writer lay the list out anew (R-FR-9), parents first, and
/// remap the atomics' frame indices.
#[test]
fn r_fr_9_edited_hierarchy_written_in_rw_order() {
    let e = Engine::default();
    let mut clump = cube_clump().unwrap();
    let root = FrameId(0);
    let f1 = clump.frames.create().unwrap();
    let f2 = clump.frames.create().unwrap();
    clump.frames.add_child(root, f1).unwrap();
    clump.frames.add_child(root, f2).unwrap();
    clump
        .frames
        .translate(f1, V3d::new(0.0, 7.0, 0.0), CombineOp::Replace)
        .unwrap();
    clump
        .atomics
        .push(Atomic::new(f1.0 as i32, 0, LibraryId::DEFAULT));
    let bytes = write(&clump, &e);
    let back = RwFile::read(&bytes, &e).unwrap().file;
    let c2 = back.clump().unwrap();
    assert_eq!(c2.frames.len(), 3);
    assert_eq!(c2.frames.parent(FrameId(1)).unwrap(), Some(root));
    assert_eq!(
        c2.frames.matrix(FrameId(1)).unwrap().pos,
        V3d::new(0.0, 7.0, 0.0)
    );
    assert_eq!(c2.atomics[1].frame, 1);

    // Re-parent f1 under f2 (a later id): the written order becomes root, f2, f1.
    clump.frames.add_child(f2, f1).unwrap();
    let bytes = write(&clump, &e);
    let back = RwFile::read(&bytes, &e).unwrap().file;
    let c3 = back.clump().unwrap();
    assert_eq!(c3.frames.parent(FrameId(1)).unwrap(), Some(FrameId(0)));
    assert_eq!(c3.frames.parent(FrameId(2)).unwrap(), Some(FrameId(1)));
    assert_eq!(
        c3.frames.matrix(FrameId(2)).unwrap().pos,
        V3d::new(0.0, 7.0, 0.0)
    );
    assert_eq!(
        c3.atomics[1].frame, 2,
        "the atomic follows its frame to index 2"
    );
    assert_eq!(c3.atomics[0].frame, 0);
}

mod common;

fn i32_at(b: &[u8], at: usize) -> i32 {
    i32::from_le_bytes(b[at..at + 4].try_into().unwrap())
}

fn f32_at(b: &[u8], at: usize) -> f32 {
    f32::from_le_bytes(b[at..at + 4].try_into().unwrap())
}

/// AT-15 (R-FR-1): with bone i ↔ the frame whose HAnim ID equals hierarchy node i,
/// `IBM_i × LTM(bone_i)` equals `LTM(atomic frame)` for every bone (skin inverse bind
/// matrices taken raw from chunk 0x116, HAnim IDs raw from chunk 0x11E).
#[test]
fn at_15_bone_consistency() {
    use rw_core::types::RwMatrix;
    let Some(root) = common::corpus() else { return };
    let e = Engine::default();
    for rel in [
        "rwsdk37/examples/hanim1/models/clump.dff",
        "rwsdk37/examples/hanim2/models/base.dff",
        "rwsdk37/examples/hanimsub/models/tophalf.dff",
        "gta/wuzimu.dff",
    ] {
        let bytes = common::read(&root, rel);
        let mut file = RwFile::read(&bytes, &e).unwrap().file;
        let clump = file.clump_mut().unwrap();
        // Frame HAnim IDs and the hierarchy's node IDs.
        let mut frame_of_id = std::collections::HashMap::new();
        let mut nodes = Vec::new();
        let ids: Vec<FrameId> = clump.frames.ids().collect();
        for &f in &ids {
            let Some(h) = clump.frames.get(f).unwrap().extension.raw(0x11E) else {
                continue;
            };
            frame_of_id.insert(i32_at(h, 4), f);
            let n = i32_at(h, 8) as usize;
            for k in 0..n {
                nodes.push(i32_at(h, 20 + 12 * k));
            }
        }
        assert!(!nodes.is_empty(), "{rel}: a hierarchy");
        let atomic_frame = FrameId(clump.atomics[0].frame as u32);
        let geometry = clump.atomic_geometry(0).unwrap();
        let skin = geometry.extension.raw(0x116).expect("skin").to_vec();
        let nv = geometry.vertex_count();
        let num_bones = skin[0] as usize;
        let used = skin[1] as usize;
        assert_eq!(num_bones, nodes.len(), "{rel}: bones = nodes");
        let ibm_at = 4 + used + 4 * nv + 16 * nv;
        let target = clump.frames.get_ltm(atomic_frame).unwrap();
        for (i, node) in nodes.iter().enumerate() {
            let o = ibm_at + 64 * i;
            let v = |k: usize| {
                rw_core::types::V3d::new(
                    f32_at(&skin, o + k),
                    f32_at(&skin, o + k + 4),
                    f32_at(&skin, o + k + 8),
                )
            };
            let ibm = RwMatrix {
                right: v(0),
                up: v(16),
                at: v(32),
                pos: v(48),
                flags: 0,
            };
            let bone = frame_of_id[node];
            let ltm = clump.frames.get_ltm(bone).unwrap();
            let m = RwMatrix::multiply(&ibm, &ltm);
            for (a, b) in [
                (m.right, target.right),
                (m.up, target.up),
                (m.at, target.at),
                (m.pos, target.pos),
            ] {
                assert!(
                    (a - b).abs().max_element() < 1e-4,
                    "{rel} bone {i}: {a:?} vs {b:?}"
                );
            }
        }
    }
}

/// `RwFrameForAllObjects` on `uvanim/models/tunnel.dff` (AT-31's layout): atomics on frames 3
/// and 1, the ambient light on frame 2, the directional light on 4, the camera on 5.
#[test]
fn frame_objects_of_tunnel() {
    let Some(root) = common::corpus() else { return };
    let e = Engine::default();
    let bytes = common::read(&root, "rwsdk37/examples/uvanim/models/tunnel.dff");
    let file = RwFile::read(&bytes, &e).unwrap().file;
    let c = file.clump().unwrap();
    assert_eq!(c.frame_objects(FrameId(3)).atomics, vec![0]);
    assert_eq!(c.frame_objects(FrameId(1)).atomics, vec![1]);
    assert_eq!(c.frame_objects(FrameId(2)).lights, vec![0]);
    assert_eq!(c.frame_objects(FrameId(4)).lights, vec![1]);
    assert_eq!(c.frame_objects(FrameId(5)).cameras, vec![0]);
    assert_eq!(c.frame_objects(FrameId(0)), Default::default());
}

/// `RpWorldCreate(bbox)`: one empty sector filling the box; it writes and reads back.
#[test]
fn world_create_round_trip() {
    use rw_core::types::BBox;
    use rw_core::world::World;
    let e = Engine::default();
    let b = BBox {
        sup: V3d::splat(10.0),
        inf: V3d::splat(-10.0),
    };
    let w = World::new(b);
    assert_eq!(w.world_sectors().len(), 1);
    assert_eq!(w.bounding_box(), b);
    let mut out = Writer::new();
    w.write(&e, &mut out).unwrap();
    let bytes = out.into_bytes();
    let back = RwFile::read(&bytes, &e).unwrap();
    let w2 = back.file.world().unwrap();
    assert_eq!(w2.world_sectors()[0].bbox(), b);
    assert!(back.diagnostics.is_empty(), "{:?}", back.diagnostics);
    assert_eq!(back.file.to_bytes(&e).unwrap(), bytes);
}
