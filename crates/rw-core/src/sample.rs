//! A built-in sample: a textured, prelit unit cube clump built by rwkit's own writers, for
//! `rwkit info --sample`, tests and benchmarks that need no external file.

use crate::atomic::Atomic;
use crate::clump::Clump;
use crate::engine::Engine;
use crate::error::Result;
use crate::frame::{FrameRecord, Frames};
use crate::geometry::{flags, Geometry, Triangle};
use crate::material::Material;
use crate::plugin::Extension;
use crate::stream::{LibraryId, Writer};
use crate::texture::Texture;
use crate::types::{Rgba, RwMatrix, TexCoords, V3d};

/// A unit cube clump: one frame, one geometry (8 vertices, 12 triangles, normals, prelight,
/// one UV set, a BinMesh), one material with a texture named `cube`, one atomic.
pub fn cube_clump() -> Result<Clump> {
    let lib = LibraryId::DEFAULT;
    let mut clump = Clump::new(lib);
    clump.frames = Frames::from_records(vec![FrameRecord {
        matrix: RwMatrix {
            flags: 3,
            ..RwMatrix::IDENTITY
        },
        parent: -1,
        stream_flags: 3,
        extension: Extension::new(lib),
    }])?;
    let format = flags::TEXTURED | flags::PRELIT | flags::NORMALS | flags::LIGHT;
    let mut g = Geometry::new(8, 12, format)?;
    let t = &mut g.morph_targets[0];
    for i in 0..8 {
        let v = V3d::new(
            if i & 1 != 0 { 0.5 } else { -0.5 },
            if i & 2 != 0 { 0.5 } else { -0.5 },
            if i & 4 != 0 { 0.5 } else { -0.5 },
        );
        t.vertices[i] = v;
        t.normals[i] = v.normalize();
        g.tex_coords[0][i] = TexCoords {
            u: (i & 1) as f32,
            v: ((i >> 1) & 1) as f32,
        };
        g.prelit.as_mut().expect("PRELIT allocates colours")[i] = Rgba::new(0, 0, 0, 255);
    }
    t.bounding_sphere = t.calc_bounding_sphere();
    // Two counter-clockwise triangles per face (seen from outside).
    let quads: [[u16; 4]; 6] = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    for (i, q) in quads.iter().enumerate() {
        g.triangles[2 * i] = Triangle {
            vertices: [q[0], q[1], q[2]],
            material: 0,
        };
        g.triangles[2 * i + 1] = Triangle {
            vertices: [q[0], q[2], q[3]],
            material: 0,
        };
    }
    let mut m = Material::new(lib);
    m.texture = Some(Texture::new("cube", lib));
    g.materials.push(m);
    g.rebuild_meshes();
    clump
        .geometry_list
        .as_mut()
        .expect("new clumps have a list")
        .geometries
        .push(g);
    clump.atomics.push(Atomic::new(0, 0, lib));
    Ok(clump)
}

/// The cube clump as stream bytes.
pub fn cube_clump_bytes(engine: &Engine) -> Result<Vec<u8>> {
    let mut w = Writer::new();
    cube_clump()?.write(engine, &mut w)?;
    Ok(w.into_bytes())
}
