//! `RtWorldImportCreateGeometry` (§1.1): one RpGeometry from the import world, with no BSP —
//! the same validation, culling and normal steps as the world build (§2.1 steps 1–3), then
//! the used vertices in first-use order (at most 65535).

use rw_core::geometry::Geometry;
use rw_core::types::{TexCoords, V3d};

use super::build::prepare;
use super::params::WorldFlags;
use super::{validate_input, BuildReport, ImportError, ImportParams, ImportWorld, Result};

/// `rpGEOMETRYPOSITIONS`.
const GEOMETRY_POSITIONS: u32 = 0x02;

/// `RtWorldImportCreateGeometry`: the import world as a single geometry. The geometry's
/// flags are the world flags (same bits) plus `rpGEOMETRYPOSITIONS`, its UV sets the
/// resolved `num_tex_coord_sets`; materials are the import's, in order.
pub fn create_geometry(import: &ImportWorld, params: &ImportParams) -> Result<Geometry> {
    let p = params.validate()?;
    validate_input(import)?;
    let mut report = BuildReport::default();
    let (verts, tris) = prepare(import, &p, &mut report);
    let mut local: Vec<u32> = Vec::new();
    let mut slot = vec![u32::MAX; verts.pos.len()];
    let mut out_tris = Vec::with_capacity(tris.len());
    for t in &tris {
        let mut q = [0u16; 3];
        for (j, &k) in t.v.iter().enumerate() {
            if slot[k as usize] == u32::MAX {
                slot[k as usize] = local.len() as u32;
                local.push(k);
            }
            let s = slot[k as usize];
            if s > 65534 {
                return Err(ImportError::Assemble(format!(
                    "a geometry holds at most 65535 vertices; this import uses more than {s}"
                )));
            }
            q[j] = s as u16;
        }
        out_tris.push((q, t.mat as u16));
    }
    let flags = (p.flags.0 & 0xFF & !WorldFlags::POSITIONS) | GEOMETRY_POSITIONS;
    let format = flags | ((p.sets as u32) << 16);
    let mut g = Geometry::new(local.len(), out_tris.len(), format)
        .map_err(|e| ImportError::Assemble(e.to_string()))?;
    for (i, &k) in local.iter().enumerate() {
        let k = k as usize;
        g.morph_targets[0].vertices[i] = V3d::from_array(verts.pos[k]);
        if let Some(n) = g.morph_targets[0].normals.get_mut(i) {
            *n = V3d::from_array(verts.normal[k]);
        }
        if let Some(c) = g.prelit.as_mut().and_then(|c| c.get_mut(i)) {
            *c = verts.prelit[k];
        }
        for (set, tc) in g.tex_coords.iter_mut().enumerate() {
            let uv = verts.uv(k as u32, set);
            tc[i] = TexCoords { u: uv[0], v: uv[1] };
        }
    }
    for (t, (q, m)) in g.triangles.iter_mut().zip(out_tris) {
        t.vertices = q;
        t.material = m;
    }
    for m in &import.materials {
        g.materials.push(m.clone());
    }
    g.morph_targets[0].bounding_sphere = g.morph_targets[0].calc_bounding_sphere();
    g.rebuild_meshes();
    Ok(g)
}
