//! Compression and world assembly (§2.6, §2.9): build leaves become RpWorldSectors (vertex
//! arrays in first-use order, packed normals, streamed boxes, BinMesh), plane nodes become
//! RpPlaneSectors, and the RpWorld gets its material list, counts, box, origin and format.

use rw_core::material::{Material, MaterialList};
use rw_core::mesh::MeshHeader;
use rw_core::stream::ids::BIN_MESH;
use rw_core::stream::{LibraryId, Meta};
use rw_core::types::{BBox, TexCoords, V3d};
use rw_core::world::{PlaneSector, Sector, TriangleOrder, World, WorldSector};

use super::build::{notify, Node, Tri, Verts};
use super::params::{Resolved, WorldFlags};
use super::tjunction;
use super::{
    Box3, BuildReport, ImportError, ImportHooks, ProgressCallback, ProgressMessage, Result,
    SectorSource,
};

/// A new, empty world sector (through `RpWorldCreate`, the only public constructor).
pub(crate) fn fresh_sector() -> WorldSector {
    match World::new(BBox::default()).root {
        Sector::Atomic(s) => *s,
        Sector::Plane(_) => unreachable!("RpWorldCreate makes a single atomic sector"),
    }
}

/// §2.6 item 6: a normal packed as round(n × 127) clamped to −128..127, pad byte 0.
pub fn pack_normal(n: [f32; 3]) -> [u8; 4] {
    let c = |x: f32| ((x * 127.0).round().clamp(-128.0, 127.0) as i8) as u8;
    [c(n[0]), c(n[1]), c(n[2]), 0]
}

struct Leaf {
    tris: Vec<Tri>,
    cell: Box3,
}

/// Compresses the tree and assembles the world.
#[allow(clippy::too_many_arguments)]
pub(crate) fn assemble(
    root: Node,
    mut verts: Verts,
    p: &Resolved,
    materials: &[Material],
    world_box: Box3,
    report: &mut BuildReport,
    mut progress: Option<ProgressCallback<'_>>,
    mut hooks: Option<&mut dyn ImportHooks>,
) -> Result<(World, Vec<SectorSource>)> {
    // Collect the leaves in pre-order (R-WI-W-1), replacing them by their index.
    let mut leaves: Vec<Leaf> = Vec::new();
    let shape = collect(root, &mut leaves);
    if p.fix_t_junctions {
        let mut tl: Vec<Vec<Tri>> = leaves
            .iter_mut()
            .map(|l| std::mem::take(&mut l.tris))
            .collect();
        report.t_junctions_fixed = tjunction::fix(&mut verts, &mut tl);
        for (l, t) in leaves.iter_mut().zip(tl) {
            l.tris = t;
        }
    }
    let lib = LibraryId::DEFAULT;
    let format = p.format_word();
    let tristrip = p.flags.has(WorldFlags::TRISTRIP);
    let normals = p.flags.has(WorldFlags::NORMALS);
    let prelit = p.flags.has(WorldFlags::PRELIT);
    let sets = p.sets;
    let mut stamp = vec![u32::MAX; verts.pos.len()];
    let mut sectors: Vec<WorldSector> = Vec::with_capacity(leaves.len());
    let mut sources = Vec::with_capacity(leaves.len());
    let total = leaves.len();
    for (si, leaf) in leaves.into_iter().enumerate() {
        let mut tris = leaf.tris;
        if p.sort_polygons {
            let c = |t: &Tri| -> [f64; 3] {
                let mut s = [0.0; 3];
                for &k in &t.v {
                    for (a, x) in s.iter_mut().enumerate() {
                        *x += f64::from(verts.pos[k as usize][a]);
                    }
                }
                s
            };
            tris.sort_by(|x, y| {
                let (cx, cy) = (c(x), c(y));
                cx[0]
                    .total_cmp(&cy[0])
                    .then(cx[1].total_cmp(&cy[1]))
                    .then(cx[2].total_cmp(&cy[2]))
            });
        }
        let mut s = fresh_sector();
        let mut src = SectorSource::default();
        let mut local: Vec<u32> = Vec::new();
        let mut raw = Vec::with_capacity(tris.len());
        for t in &tris {
            let mut q = [0u16; 4];
            for (j, &k) in t.v.iter().enumerate() {
                let ku = k as usize;
                if stamp[ku] == u32::MAX || local.get(stamp[ku] as usize) != Some(&k) {
                    stamp[ku] = local.len() as u32;
                    local.push(k);
                }
                q[j] = stamp[ku] as u16;
            }
            q[3] = t.mat as u16;
            raw.push(q);
            src.tri_source.push(t.src);
        }
        if local.len() > super::MAX_SECTOR_ELEMENTS || tris.len() > super::MAX_SECTOR_ELEMENTS {
            return Err(ImportError::Assemble(format!(
                "sector {si} has {} vertices and {} triangles (u16 limit)",
                local.len(),
                tris.len()
            )));
        }
        s.vertices = local
            .iter()
            .map(|&k| V3d::from_array(verts.pos[k as usize]))
            .collect();
        if normals {
            s.normals = Some(
                local
                    .iter()
                    .map(|&k| pack_normal(verts.normal[k as usize]))
                    .collect(),
            );
        }
        if prelit {
            s.prelit = Some(local.iter().map(|&k| verts.prelit[k as usize]).collect());
        }
        s.tex_coords = (0..sets)
            .map(|set| {
                local
                    .iter()
                    .map(|&k| {
                        let uv = verts.uv(k, set);
                        TexCoords { u: uv[0], v: uv[1] }
                    })
                    .collect()
            })
            .collect();
        s.triangles_raw = raw;
        s.triangle_order = TriangleOrder::MaterialLast;
        s.num_triangles = tris.len() as i32;
        s.num_vertices = local.len() as i32;
        s.mat_list_window_base = 0;
        let b = match BBox::calculate(&s.vertices) {
            Some(t) => t,
            None => leaf.cell.to_bbox(),
        };
        s.inf = b.inf;
        s.sup = b.sup;
        let mesh_tris: Vec<([u32; 3], i32)> = s
            .triangles_raw
            .iter()
            .map(|q| ([q[0].into(), q[1].into(), q[2].into()], i32::from(q[3])))
            .collect();
        let mut h = MeshHeader::from_triangles(&mesh_tris, tristrip);
        if mesh_tris.is_empty() {
            h.flags = 0;
        }
        s.extension.set(BIN_MESH, Box::new(h));
        if let Some(h) = hooks.as_deref_mut() {
            for (j, &k) in local.iter().enumerate() {
                h.sector_set_vertex_userdata(verts.user[k as usize], si, j);
            }
            for (j, t) in tris.iter().enumerate() {
                h.sector_set_polygon_userdata(t.ud, si, j);
            }
        }
        src.vert_source = local.iter().map(|&k| verts.source[k as usize]).collect();
        src.vert_id = local;
        report.triangles += tris.len();
        report.vertices += s.vertices.len();
        report.empty_sectors += usize::from(tris.is_empty());
        sectors.push(s);
        sources.push(src);
        notify(
            &mut progress,
            ProgressMessage::BspCompressUpdate,
            ((si + 1) as f64 * 100.0 / total as f64) as f32,
        )?;
    }
    report.sectors = sectors.len();
    report.planes = sectors.len() - 1;
    let mut it = sectors.into_iter();
    let root = build_sector(&shape, &mut it, lib);
    let mut world = World::new(world_box.to_bbox());
    world.inv_world_origin = V3d::splat(-0.0);
    world.root_is_world_sector = i32::from(matches!(root, Sector::Atomic(_)));
    world.num_triangles = report.triangles as i32;
    world.num_vertices = report.vertices as i32;
    world.num_plane_sectors = report.planes as i32;
    world.num_world_sectors = report.sectors as i32;
    world.col_sector_size = 0;
    world.format = format;
    let mut ml = MaterialList::new(lib);
    for m in materials {
        ml.push(m.clone());
    }
    world.materials = ml;
    world.root = root;
    notify(&mut progress, ProgressMessage::BspCompressEnd, 100.0)?;
    Ok((world, sources))
}

/// The tree's shape with leaves taken out.
enum Shape {
    Plane {
        axis: super::scheme::Axis,
        value: f32,
        lv: f32,
        rv: f32,
        left: Box<Shape>,
        right: Box<Shape>,
    },
    Leaf,
}

fn collect(n: Node, leaves: &mut Vec<Leaf>) -> Shape {
    match n {
        Node::Leaf { tris, cell } => {
            leaves.push(Leaf { tris, cell });
            Shape::Leaf
        }
        Node::Plane {
            axis,
            value,
            lv,
            rv,
            left,
            right,
        } => {
            let l = collect(*left, leaves);
            let r = collect(*right, leaves);
            Shape::Plane {
                axis,
                value,
                lv,
                rv,
                left: Box::new(l),
                right: Box::new(r),
            }
        }
    }
}

fn build_sector(
    s: &Shape,
    sectors: &mut impl Iterator<Item = WorldSector>,
    lib: LibraryId,
) -> Sector {
    match s {
        Shape::Leaf => Sector::Atomic(Box::new(sectors.next().unwrap_or_else(fresh_sector))),
        Shape::Plane {
            axis,
            value,
            lv,
            rv,
            left,
            right,
        } => {
            let l = build_sector(left, sectors, lib);
            let r = build_sector(right, sectors, lib);
            Sector::Plane(Box::new(PlaneSector {
                meta: Meta::new(lib),
                plane_type: axis.plane_type(),
                value: *value,
                left_is_world_sector: i32::from(matches!(l, Sector::Atomic(_))),
                right_is_world_sector: i32::from(matches!(r, Sector::Atomic(_))),
                left_value: *lv,
                right_value: *rv,
                left: l,
                right: r,
            }))
        }
    }
}
