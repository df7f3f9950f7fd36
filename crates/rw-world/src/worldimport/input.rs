//! Import worlds from other data: a clump's atomics (every geometry through its frame's
//! LTM), an existing world's sectors, and Wavefront OBJ files (with .mtl materials).

use std::path::Path;

use rw_core::clump::Clump;
use rw_core::frame::FrameId;
use rw_core::material::Material;
use rw_core::stream::LibraryId;
use rw_core::texture::Texture;
use rw_core::types::{Rgba, TexCoords, V3d};
use rw_core::world::World;

use super::{ImportTriangle, ImportVertex, ImportWorld, MAX_TEX_COORDS};

/// Errors of the import-world sources.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InputError {
    /// The clump has something the import cannot take.
    #[error("clump: {0}")]
    Clump(String),
    /// The OBJ (or its .mtl) could not be read.
    #[error("OBJ: {0}")]
    Obj(String),
}

/// What the source provided, to choose world flags.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SourceContents {
    /// Texture coordinate sets present.
    pub tex_coord_sets: usize,
    /// Whether prelight colours were present.
    pub prelit: bool,
    /// Whether normals were present.
    pub normals: bool,
}

/// An import world from every atomic of a clump: each geometry's first morph target
/// transformed by its frame's LTM (`RwFrameGetLTM`), normals by its rotation
/// (renormalised), and the geometry's materials appended to the import's material list.
pub fn from_clump(clump: &Clump) -> Result<(ImportWorld, SourceContents), InputError> {
    let mut clump = clump.clone();
    let mut out = ImportWorld::new();
    let mut contents = SourceContents::default();
    for i in 0..clump.atomics.len() {
        let frame = clump.atomics[i].frame;
        let g = clump
            .atomic_geometry(i)
            .ok_or_else(|| InputError::Clump(format!("atomic {i} has no geometry")))?
            .clone();
        if g.is_native() {
            return Err(InputError::Clump(format!(
                "atomic {i}'s geometry is platform native (no triangles to import)"
            )));
        }
        let ltm = if frame >= 0 && (frame as usize) < clump.frames.len() {
            clump
                .frames
                .get_ltm(FrameId(frame as u32))
                .map_err(|e| InputError::Clump(format!("atomic {i}: {e}")))?
        } else {
            return Err(InputError::Clump(format!(
                "atomic {i} refers to frame {frame}, which does not exist"
            )));
        };
        let Some(mt) = g.morph_targets.first() else {
            return Err(InputError::Clump(format!(
                "atomic {i}'s geometry has no morph target"
            )));
        };
        let base_v = out.vertices.len() as i32;
        let base_m = out.materials.len() as i32;
        for m in g.materials.iter() {
            out.materials.push(m.clone());
        }
        let sets = g.tex_coords.len().min(MAX_TEX_COORDS);
        contents.tex_coord_sets = contents.tex_coord_sets.max(sets);
        contents.prelit |= g.prelit.is_some();
        contents.normals |= !mt.normals.is_empty();
        for k in 0..mt.vertices.len() {
            let mut v = ImportVertex::at(ltm.transform_point(mt.vertices[k]));
            if let Some(n) = mt.normals.get(k) {
                v.normal = ltm.transform_vector(*n).normalize_or_zero();
            }
            if let Some(p) = g.prelit.as_ref().and_then(|p| p.get(k)) {
                v.prelit = *p;
            }
            for (s, set) in g.tex_coords.iter().take(sets).enumerate() {
                if let Some(t) = set.get(k) {
                    v.tex_coords[s] = *t;
                }
            }
            out.vertices.push(v);
        }
        let nm = g.materials.len();
        for (k, t) in g.triangles.iter().enumerate() {
            if usize::from(t.material) >= nm {
                return Err(InputError::Clump(format!(
                    "atomic {i} triangle {k} uses material {} of {nm}",
                    t.material
                )));
            }
            let mat = base_m + i32::from(t.material);
            out.triangles.push(ImportTriangle::new(
                t.vertices.map(|x| base_v + i32::from(x)),
                mat,
            ));
        }
        for k in base_v as usize..out.vertices.len() {
            out.vertices[k].mat_index = base_m;
        }
    }
    Ok((out, contents))
}

/// An import world from an existing world's sectors (re-import, WI-T4/T21): every sector
/// triangle with its vertex attributes, materials in slot order.
pub fn from_world(world: &World) -> ImportWorld {
    let mut out = ImportWorld::new();
    out.materials = world.materials().cloned().collect();
    for s in world.world_sectors() {
        let base = out.vertices.len() as i32;
        for k in 0..s.vertices.len() {
            let mut v = ImportVertex::at(s.vertices[k]);
            if let Some(n) = s.normal(k) {
                v.normal = n;
            }
            if let Some(p) = s.prelit.as_ref().and_then(|p| p.get(k)) {
                v.prelit = *p;
            }
            for (set, tc) in s.tex_coords.iter().take(MAX_TEX_COORDS).enumerate() {
                if let Some(t) = tc.get(k) {
                    v.tex_coords[set] = *t;
                }
            }
            out.vertices.push(v);
        }
        let wb = s.mat_list_window_base.max(0);
        for k in 0..s.triangle_count() {
            if let Some((v, m)) = s.triangle(k) {
                out.triangles.push(ImportTriangle::new(
                    v.map(|x| base + i32::from(x)),
                    wb + i32::from(m),
                ));
            }
        }
    }
    out
}

/// An import world from a Wavefront OBJ file (faces triangulated as fans by `tobj`), with
/// materials from its .mtl files: diffuse colour (× 255) and dissolve as the material
/// colour, the diffuse map's file stem as the texture name. Faces without a material use
/// an appended white material. OBJ's v runs upwards, RenderWare's downwards: v' = 1 − v.
pub fn from_obj_file(path: &Path) -> Result<(ImportWorld, SourceContents), InputError> {
    let opts = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ignore_points: true,
        ignore_lines: true,
    };
    let (models, mats) = tobj::load_obj(path, &opts)
        .map_err(|e| InputError::Obj(format!("{}: {e}", path.display())))?;
    let mats = mats.unwrap_or_default();
    let lib = LibraryId::DEFAULT;
    let mut out = ImportWorld::new();
    for m in &mats {
        out.materials.push(obj_material(m, lib));
    }
    let mut default_mat: Option<i32> = None;
    let mut contents = SourceContents::default();
    for model in &models {
        let mesh = &model.mesh;
        let nv = mesh.positions.len() / 3;
        let base = out.vertices.len() as i32;
        let has_uv = mesh.texcoords.len() / 2 == nv && nv > 0;
        let has_n = mesh.normals.len() / 3 == nv && nv > 0;
        if has_uv {
            contents.tex_coord_sets = 1;
        }
        contents.normals |= has_n;
        let mat = match mesh.material_id {
            Some(id) if id < mats.len() => id as i32,
            _ => *default_mat.get_or_insert_with(|| {
                out.materials.push(Material::new(lib));
                out.materials.len() as i32 - 1
            }),
        };
        for k in 0..nv {
            let p = V3d::new(
                mesh.positions[3 * k],
                mesh.positions[3 * k + 1],
                mesh.positions[3 * k + 2],
            );
            let mut v = ImportVertex::at(p);
            if has_n {
                v.normal = V3d::new(
                    mesh.normals[3 * k],
                    mesh.normals[3 * k + 1],
                    mesh.normals[3 * k + 2],
                );
            }
            if has_uv {
                v.tex_coords[0] = TexCoords {
                    u: mesh.texcoords[2 * k],
                    v: 1.0 - mesh.texcoords[2 * k + 1],
                };
            }
            v.prelit = Rgba::WHITE;
            v.mat_index = mat;
            out.vertices.push(v);
        }
        for (f, t) in mesh.indices.chunks_exact(3).enumerate() {
            let idx = [t[0], t[1], t[2]];
            if idx.iter().any(|&x| x as usize >= nv) {
                return Err(InputError::Obj(format!(
                    "{}: object {:?} face {f} uses a vertex that does not exist",
                    path.display(),
                    model.name
                )));
            }
            out.triangles
                .push(ImportTriangle::new(idx.map(|x| base + x as i32), mat));
        }
    }
    Ok((out, contents))
}

fn obj_material(m: &tobj::Material, lib: LibraryId) -> Material {
    let mut out = Material::new(lib);
    let c = |x: f32| (x.clamp(0.0, 1.0) * 255.0).round() as u8;
    if let Some(d) = m.diffuse {
        out.color = Rgba::new(c(d[0]), c(d[1]), c(d[2]), 255);
    }
    if let Some(a) = m.dissolve {
        out.color.a = c(a);
    }
    if let Some(t) = &m.diffuse_texture {
        let name = Path::new(&t.replace('\\', "/"))
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        if !name.is_empty() {
            out.set_texture(Some(Texture::new(&name, lib)));
        }
    }
    out
}
