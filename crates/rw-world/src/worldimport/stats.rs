//! Measuring a world (§3.4): per-plane and per-sector records, and the §3.1 summary tables,
//! for RW's worlds and rwkit's alike (`rwkit world stats`).

use rw_core::types::BBox;
use rw_core::world::World;

use super::scheme::Axis;
use super::validate::{flatten, Flat};

/// What a plane does (§3.1): *split* (geometry on both sides and straddlers), *gap* (both
/// sides separated, Lmax ≤ v ≤ Rmin), *cull* (one side empty).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PlaneKind {
    /// Geometry on both sides, overlapping the plane.
    Split,
    /// Both sides separated.
    Gap,
    /// One side empty.
    Cull,
}

/// The §3.4 record of one plane.
#[derive(Debug, Clone, PartialEq)]
pub struct PlaneStats {
    /// Pre-order index.
    pub index: usize,
    /// Axis.
    pub axis: Axis,
    /// `value`.
    pub value: f32,
    /// `leftValue`.
    pub left_value: f32,
    /// `rightValue`.
    pub right_value: f32,
    /// Vertices of the left subtree.
    pub left_vertices: usize,
    /// Vertices of the right subtree.
    pub right_vertices: usize,
    /// Largest axis coordinate on the left.
    pub lmax: Option<f32>,
    /// Smallest axis coordinate on the right.
    pub rmin: Option<f32>,
    /// Whether `value` equals a vertex coordinate under the plane.
    pub at_vertex: bool,
    /// Otherwise the distance to the nearest vertex coordinate under the plane.
    pub offset: Option<f64>,
    /// (leftValue − v) / (max − v), max the largest coordinate under the plane.
    pub overlap_left: f64,
    /// (v − rightValue) / (v − min).
    pub overlap_right: f64,
    /// Split, gap or cull.
    pub kind: PlaneKind,
    /// Whether the axis is the longest of the tight box of the geometry under the plane.
    pub on_longest_axis: bool,
}

/// The §3.4 record of one sector.
#[derive(Debug, Clone, PartialEq)]
pub struct SectorStats {
    /// `SectorId`.
    pub index: usize,
    /// Planes on its path.
    pub depth: usize,
    /// Triangles.
    pub triangles: usize,
    /// Vertices.
    pub vertices: usize,
    /// The streamed box.
    pub streamed_box: BBox,
    /// The vertex box (`None` when empty).
    pub tight_box: Option<BBox>,
    /// The cell.
    pub cell: BBox,
    /// World material indices used, ascending.
    pub materials: Vec<usize>,
}

/// Every record of a world.
#[derive(Debug, Clone, PartialEq)]
pub struct WorldStats {
    /// World materials.
    pub num_materials: usize,
    /// Planes in pre-order.
    pub planes: Vec<PlaneStats>,
    /// Sectors in stream order.
    pub sectors: Vec<SectorStats>,
}

/// The §3.1 tables in numbers.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Materials.
    pub materials: usize,
    /// Triangles.
    pub triangles: usize,
    /// Vertices.
    pub vertices: usize,
    /// Planes.
    pub planes: usize,
    /// Sectors.
    pub sectors: usize,
    /// Empty sectors.
    pub empty_sectors: usize,
    /// Leaf depth min, max, mean.
    pub depth_min: usize,
    /// Deepest leaf.
    pub depth_max: usize,
    /// Mean leaf depth.
    pub depth_mean: f64,
    /// Most triangles in a sector.
    pub max_triangles: usize,
    /// Mean triangles over all sectors.
    pub mean_triangles: f64,
    /// Mean triangles over non-empty sectors.
    pub mean_triangles_non_empty: f64,
    /// Median triangles over non-empty sectors.
    pub median_triangles_non_empty: f64,
    /// Most vertices in a sector.
    pub max_vertices: usize,
    /// Planes at an exact vertex coordinate.
    pub planes_at_vertex: usize,
    /// Split planes.
    pub split_planes: usize,
    /// Gap planes.
    pub gap_planes: usize,
    /// Cull planes.
    pub cull_planes: usize,
    /// Offsets of the other planes from their nearest vertex coordinate: min, median, max.
    pub offsets: Option<(f64, f64, f64)>,
    /// Largest overlap fraction on the left.
    pub max_overlap_left: f64,
    /// Largest overlap fraction on the right.
    pub max_overlap_right: f64,
    /// Planes on the longest axis of their node's tight box.
    pub planes_on_longest_axis: usize,
    /// Planes per axis x, y, z.
    pub axes: [usize; 3],
}

fn verts_in<'a>(
    flat: &'a Flat<'_>,
    r: &std::ops::Range<usize>,
) -> impl Iterator<Item = &'a rw_core::types::V3d> + 'a {
    flat.sectors[r.clone()]
        .iter()
        .flat_map(|s| s.sector.vertices.iter())
}

/// Measures a world as §3.4 describes.
pub fn measure(world: &World) -> WorldStats {
    let flat = flatten(world);
    let mut planes = Vec::with_capacity(flat.planes.len());
    for p in &flat.planes {
        let a = p.axis.index();
        let (mut lmax, mut rmin): (Option<f32>, Option<f32>) = (None, None);
        let (mut nl, mut nr) = (0, 0);
        for v in verts_in(&flat, &p.left) {
            nl += 1;
            lmax = Some(lmax.map_or(v[a], |x| x.max(v[a])));
        }
        for v in verts_in(&flat, &p.right) {
            nr += 1;
            rmin = Some(rmin.map_or(v[a], |x| x.min(v[a])));
        }
        let all = p.left.start..p.right.end;
        let mut at_vertex = false;
        let mut nearest: Option<f64> = None;
        let mut tb: Option<BBox> = None;
        for v in verts_in(&flat, &all) {
            at_vertex |= v[a] == p.value;
            let d = (f64::from(v[a]) - f64::from(p.value)).abs();
            nearest = Some(nearest.map_or(d, |x| x.min(d)));
            match &mut tb {
                None => tb = Some(BBox::initialize(*v)),
                Some(b) => b.add_point(*v),
            }
        }
        let v = f64::from(p.value);
        let (mx, mn) = match tb {
            Some(b) => (f64::from(b.sup[a]), f64::from(b.inf[a])),
            None => (v, v),
        };
        let overlap_left = if mx > v {
            (f64::from(p.left_value) - v) / (mx - v)
        } else {
            0.0
        };
        let overlap_right = if mn < v {
            (v - f64::from(p.right_value)) / (v - mn)
        } else {
            0.0
        };
        let kind = if nl == 0 || nr == 0 {
            PlaneKind::Cull
        } else if lmax.is_some_and(|l| l <= p.value) && rmin.is_some_and(|r| r >= p.value) {
            PlaneKind::Gap
        } else {
            PlaneKind::Split
        };
        let on_longest_axis = tb.is_some_and(|b| {
            let e = b.sup - b.inf;
            (0..3).all(|k| e[a] >= e[k])
        });
        planes.push(PlaneStats {
            index: p.index,
            axis: p.axis,
            value: p.value,
            left_value: p.left_value,
            right_value: p.right_value,
            left_vertices: nl,
            right_vertices: nr,
            lmax,
            rmin,
            at_vertex,
            offset: if at_vertex { None } else { nearest },
            overlap_left,
            overlap_right,
            kind,
            on_longest_axis,
        });
    }
    let sectors = flat
        .sectors
        .iter()
        .enumerate()
        .map(|(i, s)| {
            let w = s.sector;
            let base = w.mat_list_window_base.max(0) as usize;
            let mut materials: Vec<usize> = (0..w.triangles_raw.len())
                .filter_map(|k| w.triangle(k).map(|(_, m)| base + usize::from(m)))
                .collect();
            materials.sort_unstable();
            materials.dedup();
            SectorStats {
                index: i,
                depth: s.depth,
                triangles: w.triangles_raw.len(),
                vertices: w.vertices.len(),
                streamed_box: w.bbox(),
                tight_box: w.tight_bbox(),
                cell: s.cell,
                materials,
            }
        })
        .collect();
    WorldStats {
        num_materials: world.num_materials(),
        planes,
        sectors,
    }
}

impl WorldStats {
    /// The §3.1 numbers.
    pub fn summary(&self) -> Summary {
        let s = &self.sectors;
        let n = s.len().max(1) as f64;
        let non_empty: Vec<usize> = s.iter().map(|x| x.triangles).filter(|&t| t > 0).collect();
        let mut sorted = non_empty.clone();
        sorted.sort_unstable();
        let median = if sorted.is_empty() {
            0.0
        } else if sorted.len() % 2 == 1 {
            sorted[sorted.len() / 2] as f64
        } else {
            (sorted[sorted.len() / 2 - 1] + sorted[sorted.len() / 2]) as f64 / 2.0
        };
        let triangles: usize = s.iter().map(|x| x.triangles).sum();
        let mut offs: Vec<f64> = self.planes.iter().filter_map(|p| p.offset).collect();
        offs.sort_by(|a, b| a.total_cmp(b));
        let offsets = (!offs.is_empty()).then(|| {
            let m = offs.len();
            let med = if m % 2 == 1 {
                offs[m / 2]
            } else {
                (offs[m / 2 - 1] + offs[m / 2]) / 2.0
            };
            (offs[0], med, offs[m - 1])
        });
        let mut axes = [0; 3];
        for p in &self.planes {
            axes[p.axis.index()] += 1;
        }
        Summary {
            materials: self.num_materials,
            triangles,
            vertices: s.iter().map(|x| x.vertices).sum(),
            planes: self.planes.len(),
            sectors: s.len(),
            empty_sectors: s.iter().filter(|x| x.triangles == 0).count(),
            depth_min: s.iter().map(|x| x.depth).min().unwrap_or(0),
            depth_max: s.iter().map(|x| x.depth).max().unwrap_or(0),
            depth_mean: s.iter().map(|x| x.depth as f64).sum::<f64>() / n,
            max_triangles: s.iter().map(|x| x.triangles).max().unwrap_or(0),
            mean_triangles: triangles as f64 / n,
            mean_triangles_non_empty: if non_empty.is_empty() {
                0.0
            } else {
                triangles as f64 / non_empty.len() as f64
            },
            median_triangles_non_empty: median,
            max_vertices: s.iter().map(|x| x.vertices).max().unwrap_or(0),
            planes_at_vertex: self.planes.iter().filter(|p| p.at_vertex).count(),
            split_planes: self
                .planes
                .iter()
                .filter(|p| p.kind == PlaneKind::Split)
                .count(),
            gap_planes: self
                .planes
                .iter()
                .filter(|p| p.kind == PlaneKind::Gap)
                .count(),
            cull_planes: self
                .planes
                .iter()
                .filter(|p| p.kind == PlaneKind::Cull)
                .count(),
            offsets,
            max_overlap_left: self
                .planes
                .iter()
                .map(|p| p.overlap_left)
                .fold(0.0, f64::max),
            max_overlap_right: self
                .planes
                .iter()
                .map(|p| p.overlap_right)
                .fold(0.0, f64::max),
            planes_on_longest_axis: self.planes.iter().filter(|p| p.on_longest_axis).count(),
            axes,
        }
    }
}
