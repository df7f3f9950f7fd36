//! Editing a real file (issue requirement): read `gta/wuzimu.dff`, move a vertex, rename a
//! texture, add a frame and drop the geometry's Rockstar breakable chunk (0x253F2FD); write,
//! read back, and check that each edit is present and everything else is unchanged — the
//! other fields compared one by one, the sizes of the edited chunks computed by hand
//! (strings in RenderWare's `(strlen + 4) & ~3` form, R-ST-7), untouched chunks byte-identical.

mod common;
mod support;

use rw_core::clump::Clump;
use rw_core::frame::FrameRecord;
use rw_core::plugin::Extension;
use rw_core::stream::LibraryId;
use rw_core::types::{RwMatrix, V3d};
use rw_core::{Engine, RwFile};

const BREAKABLE: u32 = 0x0253_F2FD;
const MOVED: usize = 5;
const NEW_NAME: &str = "wuzimu_edit";

/// Every entry of an extension: ID, stamp, and its data (raw bytes or the decoded value).
fn summary(e: &Extension) -> Vec<(u32, u32, String)> {
    e.entries
        .iter()
        .map(|x| (x.plugin_id, x.library_id.0, format!("{:?}", x.data)))
        .collect()
}

/// The slot of the first textured material.
fn textured_slot(c: &Clump) -> usize {
    let g = &c.geometries()[0];
    (0..g.materials.len())
        .find(|&i| g.materials.get(i).unwrap().texture.is_some())
        .expect("a textured material")
}

#[test]
fn edits_survive_a_round_trip() {
    let Some(root) = common::corpus() else { return };
    let engine = Engine::default();
    let bytes = common::read(&root, "gta/wuzimu.dff");
    let original = RwFile::read(&bytes, &engine).unwrap().file;
    let before = original.clump().unwrap().clone();

    let mut edited = original.clone();
    let new_pos = V3d::new(1.5, -2.25, 3.0);
    let slot = textured_slot(&before);
    let old_name = before.geometries()[0]
        .materials
        .get(slot)
        .unwrap()
        .texture
        .as_ref()
        .unwrap()
        .name
        .clone();
    let breakable_len = before.geometries()[0]
        .extension
        .raw(BREAKABLE)
        .unwrap()
        .len();
    let new_frame = FrameRecord {
        matrix: RwMatrix {
            pos: V3d::new(0.0, 0.0, 1.0),
            flags: 3,
            ..RwMatrix::IDENTITY
        },
        parent: 0,
        stream_flags: 3,
        extension: Extension::new(LibraryId(0x1803_FFFF)),
    };
    {
        let c = edited.clump_mut().unwrap();
        let g = &mut c.geometries_mut()[0];
        assert_ne!(g.morph_targets[0].vertices[MOVED], new_pos);
        g.morph_targets[0].vertices[MOVED] = new_pos;
        let t = g.materials.get_mut(slot).unwrap().texture.as_mut().unwrap();
        t.name.set(NEW_NAME);
        assert!(g.extension.remove(BREAKABLE));
        let f = c.frames.create().unwrap();
        c.frames.add_child(rw_core::frame::FrameId(0), f).unwrap();
        *c.frames.matrix_mut(f).unwrap() = new_frame.matrix;
        let frame = c.frames.get_mut(f).unwrap();
        frame.stream_flags = new_frame.stream_flags;
        frame.extension = new_frame.extension.clone();
    }
    let out = edited.to_bytes(&engine).unwrap();
    let back_file = RwFile::read(&out, &engine).unwrap().file;
    assert_eq!(back_file.to_bytes(&engine).unwrap(), out, "stable");
    assert_eq!(back_file.trailing, original.trailing, "padding kept");
    let back = back_file.clump().unwrap();

    // Sizes: a frame record (56) and its empty Extension (12) added; the name grows from
    // `(6 + 4) & ~3 = 8` to `(11 + 4) & ~3 = 12` bytes; the breakable chunk (12 + payload) gone.
    assert_eq!(old_name.text(), "wuzimu");
    assert_eq!(old_name.raw().len(), 8);
    let old_top = support::top(&bytes)[0];
    let new_top = support::top(&out)[0];
    let delta = 56 + 12 + (12 - 8) - (12 + breakable_len as i64);
    assert_eq!(new_top.size as i64, old_top.size as i64 + delta);

    // The renamed texture: a String chunk of 12 bytes in RenderWare's form.
    let g = &back.geometries()[0];
    let t = g.materials.get(slot).unwrap().texture.as_ref().unwrap();
    assert_eq!(t.name.text(), NEW_NAME);
    assert_eq!(t.name.raw(), b"wuzimu_edit\0");
    let tex = support::path(
        &out,
        &[(0x1A, 0), (0x0F, 0), (0x08, 0), (0x07, slot), (0x06, 0)],
    );
    let name = support::child(&out, &tex, 0x02, 0);
    assert_eq!(name.size, 12);
    assert_eq!(name.bytes(&out), b"wuzimu_edit\0");
    let old_t = before.geometries()[0]
        .materials
        .get(slot)
        .unwrap()
        .texture
        .clone()
        .unwrap();
    assert_eq!(t.mask, old_t.mask);
    assert_eq!(t.filter_addressing, old_t.filter_addressing);
    assert_eq!(t.meta, old_t.meta);
    assert_eq!(summary(&t.extension), summary(&old_t.extension));

    // The moved vertex, and nothing else of the geometry.
    let old_g = &before.geometries()[0];
    assert_eq!(g.morph_targets.len(), old_g.morph_targets.len());
    for (k, (a, b)) in g.morph_targets.iter().zip(&old_g.morph_targets).enumerate() {
        assert_eq!(a.has_vertices, b.has_vertices);
        assert_eq!(a.has_normals, b.has_normals);
        assert_eq!(
            a.bounding_sphere, b.bounding_sphere,
            "sphere not recomputed"
        );
        assert_eq!(a.normals, b.normals);
        assert_eq!(a.vertices.len(), b.vertices.len());
        for (i, (p, q)) in a.vertices.iter().zip(&b.vertices).enumerate() {
            if k == 0 && i == MOVED {
                assert_eq!(*p, new_pos);
            } else {
                assert_eq!(
                    p.to_array().map(f32::to_bits),
                    q.to_array().map(f32::to_bits)
                );
            }
        }
    }
    assert_eq!(g.format, old_g.format);
    assert_eq!(g.triangles, old_g.triangles);
    assert_eq!(g.prelit, old_g.prelit);
    assert_eq!(g.tex_coords, old_g.tex_coords);
    assert_eq!(g.meta, old_g.meta);
    assert_eq!(g.materials.slots, old_g.materials.slots);
    for (m, n) in g.materials.materials.iter().zip(&old_g.materials.materials) {
        assert_eq!((m.flags, m.color, m.unused), (n.flags, n.color, n.unused));
        assert_eq!(m.surface_props, n.surface_props);
        assert_eq!(summary(&m.extension), summary(&n.extension));
    }

    // The breakable chunk is gone; the other entries keep their order and data.
    let mut want = summary(&old_g.extension);
    want.retain(|e| e.0 != BREAKABLE);
    assert_eq!(summary(&g.extension), want);
    assert!(g.extension.entry(BREAKABLE).is_none());
    assert_eq!(g.extension.raw(0x116).unwrap().len(), 21895);

    // The new frame, and the old ones unchanged.
    let back_list = back.frame_list().unwrap().0;
    let before_list = before.frame_list().unwrap().0;
    let frames = &back_list.frames;
    assert_eq!(frames.len(), 34);
    let f = &frames[33];
    assert_eq!(f.parent, 0);
    assert_eq!(f.matrix, new_frame.matrix);
    assert!(f.extension.entries.is_empty());
    for (a, b) in frames.iter().zip(&before_list.frames) {
        assert_eq!(a.matrix, b.matrix);
        assert_eq!(a.parent, b.parent);
        assert_eq!(summary(&a.extension), summary(&b.extension));
    }

    // The rest of the clump.
    assert_eq!(back.meta, before.meta);
    assert_eq!(back.atomics.len(), 1);
    let (a, b) = (&back.atomics[0], &before.atomics[0]);
    assert_eq!(
        (a.frame, a.geometry, a.flags, a.unused),
        (b.frame, b.geometry, b.flags, b.unused)
    );
    assert_eq!(a.pipeline(), b.pipeline());
    assert_eq!(summary(&back.extension), summary(&before.extension));

    // Chunks outside the edited paths are byte-identical: the atomic and the clump Extension.
    for steps in [&[(0x14u32, 0usize)][..], &[(0x03, 0)][..]] {
        let (o, n) = (support::path(&bytes, steps), support::path(&out, steps));
        assert_eq!(o.bytes(&bytes), n.bytes(&out), "{steps:X?}");
    }
}
