//! A small world builder for tests, benchmarks and the CLI: triangles in, an RpWorld out,
//! split halfway between the two halves' nearest centres at the median on the longest
//! centre axis, until each sector holds at most
//! `max_triangles`. It is **not** RtWorldImport (`rw_world::worldimport` is): no conditioning,
//! no splitting of triangles, no normals, UVs or materials beyond one slot — only what the
//! collision queries need, with plane values that follow the stream rules (leftValue = the
//! left side's maximum, rightValue = the right side's minimum, both widened around `value`).

use rw_core::types::{BBox, V3d};
use rw_core::world::{PlaneSector, Sector, World, WorldSector};

/// One input triangle.
pub type Triangle = [V3d; 3];

fn template_sector() -> WorldSector {
    match World::new(BBox::default()).root {
        Sector::Atomic(s) => *s,
        Sector::Plane(_) => unreachable!("World::new makes one sector"),
    }
}

fn make_sector(tris: &[Triangle], cell: &BBox) -> WorldSector {
    let mut s = template_sector();
    for t in tris {
        let base = s.vertices.len() as u16;
        s.vertices.extend_from_slice(t);
        s.triangles_raw.push([base, base + 1, base + 2, 0]);
    }
    s.num_vertices = s.vertices.len() as i32;
    s.num_triangles = tris.len() as i32;
    let b = BBox::calculate(&s.vertices).unwrap_or(*cell);
    s.inf = b.inf;
    s.sup = b.sup;
    s
}

/// Builds a world from `triangles` (each sector ≤ `max_triangles`, ≤ 21845 triangles so that
/// its 3·n vertices fit u16 indices). The world box is the triangles' box, or `user_bbox`
/// when given (it must contain them). Sectors are in the usual pre-order.
pub fn build_world(triangles: &[Triangle], max_triangles: usize, user_bbox: Option<BBox>) -> World {
    let max = max_triangles.clamp(1, 21845);
    let all: Vec<V3d> = triangles.iter().flatten().copied().collect();
    let bbox = user_bbox
        .or_else(|| BBox::calculate(&all))
        .unwrap_or_default();
    let mut tris = triangles.to_vec();
    let mut w = World::new(bbox);
    w.root = split(&mut tris, bbox, max, 0);
    let sectors = w.world_sectors();
    let nt = sectors.iter().map(|s| s.num_triangles).sum();
    let nv = sectors.iter().map(|s| s.num_vertices).sum();
    let ns = sectors.len() as i32;
    let np = w.root.plane_sectors().len() as i32;
    w.num_triangles = nt;
    w.num_vertices = nv;
    w.num_world_sectors = ns;
    w.num_plane_sectors = np;
    w.root_is_world_sector = i32::from(matches!(w.root, Sector::Atomic(_)));
    w.materials.push(rw_core::material::Material::new(
        rw_core::stream::LibraryId::DEFAULT,
    ));
    w
}

fn split(tris: &mut [Triangle], cell: BBox, max: usize, depth: usize) -> Sector {
    if tris.len() <= max || (depth >= 60 && tris.len() <= 21845) {
        return Sector::Atomic(Box::new(make_sector(tris, &cell)));
    }
    let centre = |t: &Triangle| (t[0] + t[1] + t[2]) / 3.0;
    let mut lo = V3d::splat(f32::INFINITY);
    let mut hi = V3d::splat(f32::NEG_INFINITY);
    for t in tris.iter() {
        lo = lo.min(centre(t));
        hi = hi.max(centre(t));
    }
    let e = hi - lo;
    let axis = if e.x >= e.y && e.x >= e.z {
        0
    } else if e.y >= e.z {
        1
    } else {
        2
    };
    let mid = tris.len() / 2;
    tris.select_nth_unstable_by(mid, |a, b| centre(a)[axis].total_cmp(&centre(b)[axis]));
    let (l, r) = tris.split_at_mut(mid);
    // The plane halfway between the two sides' nearest centres.
    let lc_max = l
        .iter()
        .map(|t| centre(t)[axis])
        .fold(f32::NEG_INFINITY, f32::max);
    let rc_min = r
        .iter()
        .map(|t| centre(t)[axis])
        .fold(f32::INFINITY, f32::min);
    let value = 0.5 * (lc_max + rc_min);
    let lmax = l
        .iter()
        .flatten()
        .map(|v| v[axis])
        .fold(f32::NEG_INFINITY, f32::max);
    let rmin = r
        .iter()
        .flatten()
        .map(|v| v[axis])
        .fold(f32::INFINITY, f32::min);
    let left_value = lmax.max(value).min(cell.sup[axis]);
    let right_value = rmin.min(value).max(cell.inf[axis]);
    let (mut lc, mut rc) = (cell, cell);
    lc.sup[axis] = left_value;
    rc.inf[axis] = right_value;
    let left = split(l, lc, max, depth + 1);
    let right = split(r, rc, max, depth + 1);
    let t = template_sector();
    Sector::Plane(Box::new(PlaneSector {
        meta: t.meta.clone(),
        plane_type: axis as i32 * 4,
        value,
        left_is_world_sector: i32::from(matches!(left, Sector::Atomic(_))),
        right_is_world_sector: i32::from(matches!(right, Sector::Atomic(_))),
        left_value,
        right_value,
        left,
        right,
    }))
}
