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

/// A unit cube clump: one frame, one geometry (24 vertices, 12 triangles, normals, prelight,
/// one UV set, a BinMesh; four vertices a face), one material with a texture named `cube`, one atomic.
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
    let mut g = Geometry::new(24, 12, format)?;
    // Four vertices a face (its own normal and a full 0..1 UV square), two counter-clockwise
    // triangles a face seen from outside. Each face: outward normal, then the in-face axes
    // u and v (u × v = normal).
    let faces: [[V3d; 3]; 6] = [
        [V3d::Z, V3d::X, V3d::Y],
        [V3d::NEG_Z, V3d::NEG_X, V3d::Y],
        [V3d::X, V3d::NEG_Z, V3d::Y],
        [V3d::NEG_X, V3d::Z, V3d::Y],
        [V3d::Y, V3d::X, V3d::NEG_Z],
        [V3d::NEG_Y, V3d::X, V3d::Z],
    ];
    let corners = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)];
    for (f, [n, u, v]) in faces.iter().enumerate() {
        for (k, (cu, cv)) in corners.iter().enumerate() {
            let i = 4 * f + k;
            g.morph_targets[0].vertices[i] = *n * 0.5 + *u * (cu - 0.5) + *v * (cv - 0.5);
            g.morph_targets[0].normals[i] = *n;
            g.tex_coords[0][i] = TexCoords {
                u: *cu,
                v: 1.0 - cv,
            };
            g.prelit.as_mut().expect("PRELIT allocates colours")[i] = Rgba::new(0, 0, 0, 255);
        }
        let b = 4 * f as u16;
        g.triangles[2 * f] = Triangle {
            vertices: [b, b + 1, b + 2],
            material: 0,
        };
        g.triangles[2 * f + 1] = Triangle {
            vertices: [b, b + 2, b + 3],
            material: 0,
        };
    }
    let t = &mut g.morph_targets[0];
    t.bounding_sphere = t.calc_bounding_sphere();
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
