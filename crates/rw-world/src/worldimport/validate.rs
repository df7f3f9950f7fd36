//! `validate(world)` (§5): the structural rules every built (or read) world must satisfy —
//! R-WI-A-5 plane values, R-WI-BOX-1/2 boxes, R-WI-W-2 strict-cell tiling, the u16 limits,
//! the depth cap and the header counts.

use rw_core::types::BBox;
use rw_core::world::{Sector, World, WorldSector};

use super::scheme::Axis;
use super::MAX_DEPTH;

/// One broken rule.
#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    /// The rule's spec ID (e.g. "R-WI-A-5").
    pub rule: &'static str,
    /// The plane's pre-order index, when the rule concerns a plane.
    pub plane: Option<usize>,
    /// The sector's `SectorId` (stream order), when it concerns a sector.
    pub sector: Option<usize>,
    /// What is wrong.
    pub message: String,
}

impl std::fmt::Display for Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.rule)?;
        if let Some(p) = self.plane {
            write!(f, " (plane {p})")?;
        }
        if let Some(s) = self.sector {
            write!(f, " (sector {s})")?;
        }
        write!(f, ": {}", self.message)
    }
}

/// A plane of the flattened tree.
#[derive(Debug, Clone)]
pub struct FlatPlane {
    /// Pre-order index among the planes.
    pub index: usize,
    /// Axis.
    pub axis: Axis,
    /// `value`.
    pub value: f32,
    /// `leftValue`.
    pub left_value: f32,
    /// `rightValue`.
    pub right_value: f32,
    /// Planes above it.
    pub depth: usize,
    /// Sector ids of the left subtree (a contiguous pre-order range).
    pub left: std::ops::Range<usize>,
    /// Sector ids of the right subtree.
    pub right: std::ops::Range<usize>,
    /// The node's cell (R-WI-BOX-1).
    pub cell: BBox,
    /// The node's strict cell.
    pub strict: BBox,
}

/// A sector of the flattened tree.
#[derive(Debug, Clone)]
pub struct FlatSector<'w> {
    /// The sector.
    pub sector: &'w WorldSector,
    /// Planes on its path.
    pub depth: usize,
    /// Its cell (`RpWorldSectorGetBBox`).
    pub cell: BBox,
    /// Its strict cell.
    pub strict: BBox,
}

/// The tree as pre-order lists (R-WI-W-1), with cells carried down from the world box.
#[derive(Debug, Clone)]
pub struct Flat<'w> {
    /// Planes in pre-order.
    pub planes: Vec<FlatPlane>,
    /// Sectors in pre-order (= stream order, `SectorId`).
    pub sectors: Vec<FlatSector<'w>>,
    /// Planes with a type other than 0/4/8 (should not occur after reading).
    pub bad_types: Vec<usize>,
}

/// Flattens a world's tree (iteratively; any depth).
pub fn flatten(world: &World) -> Flat<'_> {
    let wb = world.bounding_box();
    let mut flat = Flat {
        planes: Vec::new(),
        sectors: Vec::new(),
        bad_types: Vec::new(),
    };
    // Work items: a node to visit, or "close plane i" (record its right range end).
    enum Item<'w> {
        Visit(&'w Sector, usize, BBox, BBox),
        LeftDone(usize),
        RightDone(usize),
    }
    let mut stack = vec![Item::Visit(&world.root, 0, wb, wb)];
    while let Some(it) = stack.pop() {
        match it {
            Item::Visit(Sector::Atomic(s), depth, cell, strict) => flat.sectors.push(FlatSector {
                sector: s,
                depth,
                cell,
                strict,
            }),
            Item::Visit(Sector::Plane(p), depth, cell, strict) => {
                let index = flat.planes.len();
                let axis = Axis::from_plane_type(p.plane_type).unwrap_or_else(|| {
                    flat.bad_types.push(index);
                    Axis::X
                });
                let a = axis.index();
                let mut lc = cell;
                lc.sup[a] = p.left_value;
                let mut rc = cell;
                rc.inf[a] = p.right_value;
                let mut ls = strict;
                ls.sup[a] = p.value;
                let mut rs = strict;
                rs.inf[a] = p.value;
                let start = flat.sectors.len();
                flat.planes.push(FlatPlane {
                    index,
                    axis,
                    value: p.value,
                    left_value: p.left_value,
                    right_value: p.right_value,
                    depth,
                    left: start..start,
                    right: start..start,
                    cell,
                    strict,
                });
                stack.push(Item::RightDone(index));
                stack.push(Item::Visit(&p.right, depth + 1, rc, rs));
                stack.push(Item::LeftDone(index));
                stack.push(Item::Visit(&p.left, depth + 1, lc, ls));
            }
            Item::LeftDone(i) => {
                let end = flat.sectors.len();
                flat.planes[i].left.end = end;
                flat.planes[i].right = end..end;
            }
            Item::RightDone(i) => flat.planes[i].right.end = flat.sectors.len(),
        }
    }
    flat
}

/// Whether `a` and `b` are within `ulps` f32 steps (exactly equal when 0).
pub fn within_ulps(a: f32, b: f32, ulps: u32) -> bool {
    if a == b {
        return true;
    }
    let k = |x: f32| -> i64 {
        let b = x.to_bits() as i32;
        if b < 0 {
            i64::from(i32::MIN) - i64::from(b)
        } else {
            i64::from(b)
        }
    };
    (k(a) - k(b)).unsigned_abs() <= u64::from(ulps)
}

/// The extreme coordinate on axis `a` over the vertices of `sectors`.
fn extreme(flat: &Flat<'_>, r: &std::ops::Range<usize>, a: usize, max: bool) -> Option<f32> {
    let mut out: Option<f32> = None;
    for s in &flat.sectors[r.clone()] {
        for v in &s.sector.vertices {
            let c = v[a];
            out = Some(match out {
                None => c,
                Some(o) if max => o.max(c),
                Some(o) => o.min(c),
            });
        }
    }
    out
}

/// `validate` with exact comparisons (rwkit's own output).
pub fn validate(world: &World) -> Vec<Violation> {
    validate_with(world, 0)
}

/// `validate` allowing `ulps` f32 steps in the plane-value and box comparisons (RW's files:
/// 2, §3.3).
pub fn validate_with(world: &World, ulps: u32) -> Vec<Violation> {
    let flat = flatten(world);
    let mut out = Vec::new();
    let mut push = |rule, plane, sector, message: String| {
        out.push(Violation {
            rule,
            plane,
            sector,
            message,
        })
    };
    for &i in &flat.bad_types {
        push(
            "R-WI-A-5",
            Some(i),
            None,
            "plane type is not 0, 4 or 8".into(),
        );
    }
    let le = |a: f32, b: f32| a <= b || within_ulps(a, b, ulps);
    for p in &flat.planes {
        let a = p.axis.index();
        let lmax = extreme(&flat, &p.left, a, true);
        let rmin = extreme(&flat, &p.right, a, false);
        let want_l = lmax.map_or(p.value, |x| x.max(p.value));
        let want_r = rmin.map_or(p.value, |x| x.min(p.value));
        if !within_ulps(p.left_value, want_l, ulps) || !within_ulps(p.right_value, want_r, ulps) {
            push(
                "R-WI-A-5",
                Some(p.index),
                None,
                format!(
                    "{:?} = {}: leftValue {} / rightValue {}, expected max(v, Lmax) = {} / min(v, Rmin) = {}",
                    p.axis, p.value, p.left_value, p.right_value, want_l, want_r
                ),
            );
        }
        if !(le(p.strict.inf[a], p.value) && le(p.value, p.strict.sup[a])) {
            push(
                "R-WI-W-2",
                Some(p.index),
                None,
                format!(
                    "value {} outside its strict cell [{}, {}] on {:?}: the strict cells do not tile the world box",
                    p.value, p.strict.inf[a], p.strict.sup[a], p.axis
                ),
            );
        }
        if p.depth + 1 > MAX_DEPTH {
            push(
                "R-WI-T-4",
                Some(p.index),
                None,
                format!(
                    "plane at depth {} (more than {MAX_DEPTH} planes on a path)",
                    p.depth
                ),
            );
        }
    }
    let nm = world.num_materials();
    let (mut tris, mut verts) = (0i64, 0i64);
    for (i, fs) in flat.sectors.iter().enumerate() {
        let s = fs.sector;
        tris += i64::from(s.num_triangles);
        verts += i64::from(s.num_vertices);
        let nv = s.vertices.len();
        if s.num_vertices as usize != nv || s.num_triangles as usize != s.triangles_raw.len() {
            push(
                "R-WI-T-3",
                None,
                Some(i),
                "stored counts differ from the arrays".into(),
            );
        }
        if nv > 65535 || s.triangles_raw.len() > 65535 {
            push(
                "R-WI-T-3",
                None,
                Some(i),
                format!(
                    "{nv} vertices, {} triangles (u16 limit 65535)",
                    s.triangles_raw.len()
                ),
            );
        }
        for k in 0..s.triangles_raw.len() {
            if let Some((v, m)) = s.triangle(k) {
                let base = s.mat_list_window_base.max(0) as usize;
                if v.iter().any(|&x| usize::from(x) >= nv) || base + usize::from(m) >= nm {
                    push(
                        "R-WI-T-3",
                        None,
                        Some(i),
                        format!("triangle {k} has an index out of range"),
                    );
                    break;
                }
            }
        }
        let streamed = s.bbox();
        match s.tight_bbox() {
            Some(t) => {
                let same = (0..3).all(|a| {
                    within_ulps(streamed.inf[a], t.inf[a], ulps)
                        && within_ulps(streamed.sup[a], t.sup[a], ulps)
                });
                if !same {
                    push(
                        "R-WI-BOX-1",
                        None,
                        Some(i),
                        format!("streamed box {streamed:?} is not the tight box {t:?}"),
                    );
                }
                let inside =
                    (0..3).all(|a| le(fs.cell.inf[a], t.inf[a]) && le(t.sup[a], fs.cell.sup[a]));
                if !inside {
                    push(
                        "R-WI-BOX-2",
                        None,
                        Some(i),
                        format!("tight box {t:?} is not inside the cell {:?}", fs.cell),
                    );
                }
            }
            None => {
                let same = (0..3).all(|a| {
                    within_ulps(streamed.inf[a], fs.cell.inf[a], ulps)
                        && within_ulps(streamed.sup[a], fs.cell.sup[a], ulps)
                });
                if !same {
                    push(
                        "R-WI-BOX-1",
                        None,
                        Some(i),
                        format!(
                            "empty sector's box {streamed:?} is not its cell {:?}",
                            fs.cell
                        ),
                    );
                }
            }
        }
        if fs.depth > MAX_DEPTH {
            push(
                "R-WI-T-4",
                None,
                Some(i),
                format!("sector at depth {}", fs.depth),
            );
        }
    }
    let np = flat.planes.len() as i64;
    let ns = flat.sectors.len() as i64;
    let header = [
        ("numTriangles", i64::from(world.num_triangles), tris),
        ("numVertices", i64::from(world.num_vertices), verts),
        ("numPlaneSectors", i64::from(world.num_plane_sectors), np),
        ("numWorldSectors", i64::from(world.num_world_sectors), ns),
    ];
    for (what, stored, counted) in header {
        if stored != counted {
            push(
                "R-WI-HDR",
                None,
                None,
                format!("{what} = {stored}, the tree holds {counted}"),
            );
        }
    }
    if np != ns - 1 {
        push(
            "R-WI-HDR",
            None,
            None,
            format!("{np} planes for {ns} sectors"),
        );
    }
    if (world.root_is_world_sector != 0) != matches!(world.root, Sector::Atomic(_)) {
        push(
            "R-WI-HDR",
            None,
            None,
            "rootIsWorldSector disagrees with the tree".into(),
        );
    }
    out
}
