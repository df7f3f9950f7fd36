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
    clump.frames.translate(a, V3d::X, CombineOp::Replace).unwrap();
    let b = clump.frames.create().unwrap();
    let c = clump.frames.create().unwrap();
    clump.frames.add_child(a, b).unwrap();
    clump.frames.add_child(b, c).unwrap();
    clump.frames.translate(b, V3d::X, CombineOp::Replace).unwrap();
    clump.frames.translate(c, V3d::X, CombineOp::Replace).unwrap();
    // The cube's sphere is centred at the origin.
    clump.atomics[0].frame = c.0 as i32;
    clump.sync_dirty();
    assert_eq!(clump.atomic_world_bounding_sphere(0).unwrap().center, V3d::new(3.0, 0.0, 0.0));
    for _ in 0..2 {
        clump.frames.translate(a, V3d::new(0.0, 5.0, 0.0), CombineOp::Postconcat).unwrap();
    }
    clump.frames.translate(c, V3d::new(0.0, 0.0, 1.0), CombineOp::Postconcat).unwrap();
    assert_eq!(clump.frames.dirty_roots(), &[a]);
    clump.sync_dirty();
    assert!(clump.frames.dirty_roots().is_empty());
    let s = clump.atomic_world_bounding_sphere(0).unwrap();
    assert!((s.center - V3d::new(3.0, 10.0, 1.0)).length() < 1e-6, "{:?}", s.center);
    assert!((s.radius - 0.866_025_4).abs() < 1e-6);
}

/// R-AC-4: the world radius scales with the LTM's largest row.
#[test]
fn r_ac_4_world_radius_scales() {
    let mut clump = cube_clump().unwrap();
    clump.frames.scale(FrameId(0), V3d::new(1.0, 3.0, 2.0), CombineOp::Replace).unwrap();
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
    clump.frames.translate(f1, V3d::new(0.0, 7.0, 0.0), CombineOp::Replace).unwrap();
    clump.atomics.push(Atomic::new(f1.0 as i32, 0, LibraryId::DEFAULT));
    let bytes = write(&clump, &e);
    let back = RwFile::read(&bytes, &e).unwrap().file;
    let c2 = back.clump().unwrap();
    assert_eq!(c2.frames.len(), 3);
    assert_eq!(c2.frames.parent(FrameId(1)).unwrap(), Some(root));
    assert_eq!(c2.frames.matrix(FrameId(1)).unwrap().pos, V3d::new(0.0, 7.0, 0.0));
    assert_eq!(c2.atomics[1].frame, 1);

    // Re-parent f1 under f2 (a later id): the written order becomes root, f2, f1.
    clump.frames.add_child(f2, f1).unwrap();
    let bytes = write(&clump, &e);
    let back = RwFile::read(&bytes, &e).unwrap().file;
    let c3 = back.clump().unwrap();
    assert_eq!(c3.frames.parent(FrameId(1)).unwrap(), Some(FrameId(0)));
    assert_eq!(c3.frames.parent(FrameId(2)).unwrap(), Some(FrameId(1)));
    assert_eq!(c3.frames.matrix(FrameId(2)).unwrap().pos, V3d::new(0.0, 7.0, 0.0));
    assert_eq!(c3.atomics[1].frame, 2, "the atomic follows its frame to index 2");
    assert_eq!(c3.atomics[0].frame, 0);
}
