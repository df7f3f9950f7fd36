//! Walking an RpWorld's BSP tree (world-import spec §4): sector iteration order
//! (`RpWorldForAllWorldSectors`), sector boxes (`RpWorldSectorGetBBox`,
//! `RpWorldSectorGetTightBBox`), point queries, box and sphere queries (`RpSectorBBoxIt`) and
//! front-to-back line traversal (`RpSectorLineIt`, with `RpSectorLineItSetFarClip`).
//!
//! A [`WorldWalk`] is a flat, index-based view of a [`World`]'s tree, built once
//! ([`WorldWalk::new`]) and then queried any number of times. `SectorId(i)` is the i-th atomic
//! sector in stream order (R-WI-W-1).

use std::ops::ControlFlow;

use crate::types::{BBox, Sphere, V3d};
use crate::world::{Sector, World, WorldSector};

/// Index of a world sector: its position in [`WorldWalk::sectors`] (= stream order).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct SectorId(pub u32);

impl SectorId {
    /// The index as `usize`.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// A child of a plane: another plane (index into [`WorldWalk::planes`]) or a world sector.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NodeRef {
    /// An `RpPlaneSector`.
    Plane(u32),
    /// An `RpWorldSector`.
    Sector(SectorId),
}

/// A walk's stack: `N` entries in place, more on the heap (the newest entries), so that the
/// walks of ordinary trees allocate nothing.
#[derive(Debug, Clone)]
struct WalkStack<T: Copy, const N: usize> {
    fixed: [T; N],
    len: usize,
    spill: Vec<T>,
}

impl<T: Copy, const N: usize> WalkStack<T, N> {
    /// A stack holding `first` (or nothing).
    fn new(first: Option<T>, fill: T) -> Self {
        WalkStack {
            fixed: [first.unwrap_or(fill); N],
            len: usize::from(first.is_some()),
            spill: Vec::new(),
        }
    }

    fn push(&mut self, n: T) {
        if self.len < N {
            self.fixed[self.len] = n;
            self.len += 1;
        } else {
            self.spill.push(n);
        }
    }

    fn pop(&mut self) -> Option<T> {
        // The spill is only used while the fixed part is full: it holds the newest.
        if let Some(n) = self.spill.pop() {
            return Some(n);
        }
        self.len = self.len.checked_sub(1)?;
        Some(self.fixed[self.len])
    }
}

/// `RpPlaneSector` in the flat view.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WalkPlane {
    /// Axis 0 (x), 1 (y) or 2 (z) (the stored type / 4).
    pub axis: usize,
    /// The plane's position.
    pub value: f32,
    /// Largest axis coordinate of the left (low) subtree.
    pub left_value: f32,
    /// Smallest axis coordinate of the right (high) subtree.
    pub right_value: f32,
    /// Low child.
    pub left: NodeRef,
    /// High child.
    pub right: NodeRef,
}

/// One sector met by a line ([`SectorLineIt`]): the line parameters where the line enters and
/// leaves the sector's cell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineSector {
    /// The sector.
    pub sector: SectorId,
    /// Parameter where the clipped line enters the cell.
    pub t_enter: f32,
    /// Parameter where it leaves.
    pub t_exit: f32,
}

/// A flat view of a world's BSP tree for queries.
#[derive(Debug, Clone)]
pub struct WorldWalk<'w> {
    sectors: Vec<&'w WorldSector>,
    planes: Vec<WalkPlane>,
    /// Per plane: the ids of the sectors below it, `first..end` (pre-order ids of a subtree
    /// are consecutive).
    plane_ranges: Vec<(u32, u32)>,
    cells: Vec<BBox>,
    strict_cells: Vec<BBox>,
    root: NodeRef,
    bbox: BBox,
}

/// Whether two boxes overlap (boundaries included).
pub fn bbox_overlap(a: &BBox, b: &BBox) -> bool {
    a.inf.cmple(b.sup).all() && b.inf.cmple(a.sup).all()
}

/// Squared distance from `p` to the box (0 inside): the exact sphere–box test of ch27-29
/// R-WS-1 is `bbox_distance_squared(b, c) <= r²`.
pub fn bbox_distance_squared(b: &BBox, p: V3d) -> f32 {
    let d = (b.inf - p).max(p - b.sup).max(V3d::ZERO);
    d.dot(d)
}

/// Whether a sphere meets a box (inclusive).
pub fn sphere_meets_bbox(s: &Sphere, b: &BBox) -> bool {
    bbox_distance_squared(b, s.center) <= s.radius * s.radius
}

/// Clips the segment `start + t·delta`, `t ∈ [t0, t1]`, to the box grown by `pad` on every
/// side (inclusive slab test). `None` when it misses.
pub fn clip_line_to_bbox(
    start: V3d,
    delta: V3d,
    b: &BBox,
    pad: f32,
    mut t0: f32,
    mut t1: f32,
) -> Option<(f32, f32)> {
    if start.is_nan() || delta.is_nan() || t0.is_nan() || t1.is_nan() {
        return None;
    }
    for a in 0..3 {
        let (lo, hi) = (b.inf[a] - pad, b.sup[a] + pad);
        let (s, d) = (start[a], delta[a]);
        if d == 0.0 {
            if s < lo || s > hi {
                return None;
            }
        } else {
            let inv = 1.0 / d;
            let (mut ta, mut tb) = ((lo - s) * inv, (hi - s) * inv);
            if ta > tb {
                std::mem::swap(&mut ta, &mut tb);
            }
            t0 = t0.max(ta);
            t1 = t1.min(tb);
            if t0 > t1 {
                return None;
            }
        }
    }
    (t0 <= t1).then_some((t0, t1))
}

/// The part of `[t0, t1]` where `start[a] + t·delta[a] <= bound` (`below`) or `>= bound`.
fn half_interval(s: f32, d: f32, bound: f32, below: bool, t0: f32, t1: f32) -> Option<(f32, f32)> {
    if d == 0.0 {
        let inside = if below { s <= bound } else { s >= bound };
        return inside.then_some((t0, t1));
    }
    let t = (bound - s) / d;
    // below & d > 0: t' ≤ t; below & d < 0: t' ≥ t; and the mirror for above.
    let upper = below == (d > 0.0);
    let (a, b) = if upper {
        (t0, t1.min(t))
    } else {
        (t0.max(t), t1)
    };
    (a <= b).then_some((a, b))
}

impl<'w> WorldWalk<'w> {
    /// Flattens `world`'s tree. The world box is [`World::bounding_box`].
    pub fn new(world: &'w World) -> WorldWalk<'w> {
        WorldWalk::from_root(&world.root, world.bounding_box())
    }

    /// Flattens a tree whose world box is `bbox`.
    pub fn from_root(root: &'w Sector, bbox: BBox) -> WorldWalk<'w> {
        let mut walk = WorldWalk {
            sectors: Vec::new(),
            planes: Vec::new(),
            plane_ranges: Vec::new(),
            cells: Vec::new(),
            strict_cells: Vec::new(),
            root: NodeRef::Sector(SectorId(0)),
            bbox,
        };
        // Iterative pre-order, left first: each entry is (node, cell, strict cell, slot to patch).
        enum Slot {
            Root,
            Left(usize),
            Right(usize),
        }
        let mut stack: Vec<(&'w Sector, BBox, BBox, Slot)> = vec![(root, bbox, bbox, Slot::Root)];
        while let Some((node, cell, strict, slot)) = stack.pop() {
            let r = match node {
                Sector::Atomic(s) => {
                    let id = SectorId(walk.sectors.len() as u32);
                    walk.sectors.push(s);
                    walk.cells.push(cell);
                    walk.strict_cells.push(strict);
                    NodeRef::Sector(id)
                }
                Sector::Plane(p) => {
                    let i = walk.planes.len();
                    let axis = (p.plane_type / 4).clamp(0, 2) as usize;
                    walk.planes.push(WalkPlane {
                        axis,
                        value: p.value,
                        left_value: p.left_value,
                        right_value: p.right_value,
                        left: NodeRef::Sector(SectorId(0)),
                        right: NodeRef::Sector(SectorId(0)),
                    });
                    let (mut lc, mut rc, mut ls, mut rs) = (cell, cell, strict, strict);
                    lc.sup[axis] = p.left_value;
                    rc.inf[axis] = p.right_value;
                    ls.sup[axis] = p.value;
                    rs.inf[axis] = p.value;
                    stack.push((&p.right, rc, rs, Slot::Right(i)));
                    stack.push((&p.left, lc, ls, Slot::Left(i)));
                    NodeRef::Plane(i as u32)
                }
            };
            match slot {
                Slot::Root => walk.root = r,
                Slot::Left(i) => walk.planes[i].left = r,
                Slot::Right(i) => walk.planes[i].right = r,
            }
        }
        // Planes are numbered in pre-order too, so a plane's children come after it.
        walk.plane_ranges = vec![(0, 0); walk.planes.len()];
        for i in (0..walk.planes.len()).rev() {
            let range = |n: NodeRef, r: &[(u32, u32)]| match n {
                NodeRef::Sector(s) => (s.0, s.0 + 1),
                NodeRef::Plane(j) => r[j as usize],
            };
            let (lo, _) = range(walk.planes[i].left, &walk.plane_ranges);
            let (_, hi) = range(walk.planes[i].right, &walk.plane_ranges);
            walk.plane_ranges[i] = (lo, hi);
        }
        walk
    }

    /// `RpWorldForAllWorldSectors` as a slice: sectors in stream order (R-WI-W-1).
    pub fn sectors(&self) -> &[&'w WorldSector] {
        &self.sectors
    }

    /// The sector `id`.
    pub fn sector(&self, id: SectorId) -> &'w WorldSector {
        self.sectors[id.index()]
    }

    /// The plane sectors in pre-order.
    pub fn planes(&self) -> &[WalkPlane] {
        &self.planes
    }

    /// The root node.
    pub fn root(&self) -> NodeRef {
        self.root
    }

    /// `RpWorldForAllWorldSectors`: pre-order, left before right; `Break` stops (R-WI-W-1).
    pub fn for_all_world_sectors<F>(&self, mut callback: F)
    where
        F: FnMut(SectorId, &'w WorldSector) -> ControlFlow<()>,
    {
        for (i, s) in self.sectors.iter().enumerate() {
            if callback(SectorId(i as u32), s).is_break() {
                return;
            }
        }
    }

    /// `RpWorldGetBBox`.
    pub fn bbox(&self) -> BBox {
        self.bbox
    }

    /// `RpWorldSectorGetBBox`: the sector's cell, from the world box and the leftValue /
    /// rightValue of the planes on its root path (R-WI-BOX-1).
    pub fn sector_bbox(&self, id: SectorId) -> BBox {
        self.cells[id.index()]
    }

    /// The strict cell: as [`Self::sector_bbox`] with each plane's `value` (R-WI-W-2).
    pub fn sector_strict_cell(&self, id: SectorId) -> BBox {
        self.strict_cells[id.index()]
    }

    /// `RpWorldSectorGetTightBBox`: the box of the vertices, or the streamed box of an empty
    /// sector.
    pub fn sector_tight_bbox(&self, id: SectorId) -> BBox {
        let s = self.sector(id);
        s.tight_bbox().unwrap_or_else(|| s.bbox())
    }

    /// R-WI-W-3: the sector whose strict cell contains `p`: at each plane left if
    /// `p[a] < value`, else right (ties go right). Outside the world box the same rule gives
    /// the nearest cell along each axis. NaN coordinates go right.
    pub fn sector_at_point(&self, p: V3d) -> SectorId {
        let mut n = self.root;
        loop {
            match n {
                NodeRef::Sector(s) => return s,
                NodeRef::Plane(i) => {
                    let pl = &self.planes[i as usize];
                    n = if p[pl.axis] < pl.value {
                        pl.left
                    } else {
                        pl.right
                    };
                }
            }
        }
    }

    /// Sectors reached by descending left when `go_left(plane)` and right when
    /// `go_right(plane)`, in pre-order (R-WI-W-1), filtered by `keep`.
    fn descend<L, R, K>(&self, go_left: L, go_right: R, mut keep: K) -> Vec<SectorId>
    where
        L: Fn(&WalkPlane) -> bool,
        R: Fn(&WalkPlane) -> bool,
        K: FnMut(SectorId) -> bool,
    {
        let mut out = Vec::new();
        let _ = self.descend_each(go_left, go_right, |s| {
            if keep(s) {
                out.push(s);
            }
            ControlFlow::Continue(())
        });
        out
    }

    /// [`WorldWalk::descend`] without collecting: `f` gets each sector reached, in order,
    /// and can stop the walk. No allocation unless the tree is deeper than 64 planes.
    fn descend_each<L, R, F>(&self, go_left: L, go_right: R, mut f: F) -> ControlFlow<()>
    where
        L: Fn(&WalkPlane) -> bool,
        R: Fn(&WalkPlane) -> bool,
        F: FnMut(SectorId) -> ControlFlow<()>,
    {
        let mut stack = WalkStack::<NodeRef, 64>::new(Some(self.root), self.root);
        while let Some(n) = stack.pop() {
            match n {
                NodeRef::Sector(s) => f(s)?,
                NodeRef::Plane(i) => {
                    let pl = &self.planes[i as usize];
                    if go_right(pl) {
                        stack.push(pl.right);
                    }
                    if go_left(pl) {
                        stack.push(pl.left);
                    }
                }
            }
        }
        ControlFlow::Continue(())
    }

    /// R-WI-W-4: every sector whose cell contains `p` (inclusive), in R-WI-W-1 order.
    pub fn sectors_containing_point(&self, p: V3d) -> Vec<SectorId> {
        if !self.bbox.contains_point(p) {
            return Vec::new();
        }
        self.descend(
            |pl| p[pl.axis] <= pl.left_value,
            |pl| p[pl.axis] >= pl.right_value,
            |_| true,
        )
    }

    /// R-WI-W-5 (`RpSectorBBoxIt`): every sector whose cell meets `b` (inclusive), once, in
    /// R-WI-W-1 order.
    pub fn sectors_in_bbox(&self, b: &BBox) -> Vec<SectorId> {
        let mut out = Vec::new();
        let _ = self.for_sectors_in_bbox(b, |s| {
            out.push(s);
            ControlFlow::Continue(())
        });
        out
    }

    /// [`WorldWalk::sectors_in_bbox`] without collecting: `f` gets each sector in order and
    /// can stop the walk (`Break`, returned).
    pub fn for_sectors_in_bbox(
        &self,
        b: &BBox,
        mut f: impl FnMut(SectorId) -> ControlFlow<()>,
    ) -> ControlFlow<()> {
        if !bbox_overlap(&self.bbox, b) {
            return ControlFlow::Continue(());
        }
        // Arrays: indexing a vector by a varying axis is a branch per coordinate.
        let (inf, sup) = (b.inf.to_array(), b.sup.to_array());
        self.descend_each(
            |pl| inf.get(pl.axis).is_some_and(|&v| v <= pl.left_value),
            |pl| sup.get(pl.axis).is_some_and(|&v| v >= pl.right_value),
            |s| {
                if bbox_overlap(&self.cells[s.index()], b) {
                    f(s)
                } else {
                    ControlFlow::Continue(())
                }
            },
        )
    }

    /// Sectors whose cell meets the sphere: the bounding-cube walk, then the exact
    /// sphere–box test (ch27-29 R-WS-1).
    pub fn sectors_in_sphere(&self, s: &Sphere) -> Vec<SectorId> {
        let r = V3d::splat(s.radius);
        let cube = BBox {
            sup: s.center + r,
            inf: s.center - r,
        };
        let mut v = self.sectors_in_bbox(&cube);
        v.retain(|&id| sphere_meets_bbox(s, &self.cells[id.index()]));
        v
    }

    /// R-WI-W-6 (`RpSectorLineItInit`): sectors whose cell meets the segment `start → end`,
    /// front to back (near subtree first at every plane).
    pub fn sectors_along_line(&self, start: V3d, end: V3d) -> SectorLineIt<'_, 'w> {
        self.sectors_along_line_padded(start, end, 0.0, 1.0, 0.0)
    }

    /// [`Self::sectors_along_line`] for `t ∈ [t_min, t_max]` with every cell grown by `pad`
    /// (the collision queries walk slightly padded cells so that triangle hits on a cell
    /// boundary, within the triangle test's tolerances, are never skipped).
    pub fn sectors_along_line_padded(
        &self,
        start: V3d,
        end: V3d,
        t_min: f32,
        t_max: f32,
        pad: f32,
    ) -> SectorLineIt<'_, 'w> {
        let delta = end - start;
        let first = clip_line_to_bbox(start, delta, &self.bbox, pad, t_min, t_max)
            .map(|(t0, t1)| (self.root, t0, t1));
        let stack = WalkStack::new(first, (self.root, 0.0, 0.0));
        SectorLineIt {
            walk: self,
            start,
            delta,
            pad,
            far: t_max,
            stack,
            only: None,
        }
    }

    /// [`Self::sectors_along_line_padded`] restricted to the sectors `only` (sorted by id):
    /// those of them the full walk meets, in its order and with its parameters, without
    /// descending into subtrees that hold none of them.
    pub fn sectors_along_line_padded_among<'a>(
        &'a self,
        start: V3d,
        end: V3d,
        t_min: f32,
        t_max: f32,
        pad: f32,
        only: &'a [SectorId],
    ) -> SectorLineIt<'a, 'w> {
        let mut it = self.sectors_along_line_padded(start, end, t_min, t_max, pad);
        it.only = Some(only);
        if !it.wanted(self.root) {
            it.stack = WalkStack::new(None, (self.root, 0.0, 0.0));
        }
        it
    }

    /// [`Self::sectors_along_line`] sorted by `(t_enter, SectorId)`.
    pub fn sectors_along_line_sorted(&self, start: V3d, end: V3d) -> Vec<LineSector> {
        let mut v: Vec<LineSector> = self.sectors_along_line(start, end).collect();
        v.sort_by(|a, b| {
            a.t_enter
                .total_cmp(&b.t_enter)
                .then(a.sector.cmp(&b.sector))
        });
        v
    }
}

/// `RpSectorLineIt`: the iterator of [`WorldWalk::sectors_along_line`].
#[derive(Debug, Clone)]
pub struct SectorLineIt<'a, 'w> {
    walk: &'a WorldWalk<'w>,
    start: V3d,
    delta: V3d,
    pad: f32,
    far: f32,
    stack: WalkStack<(NodeRef, f32, f32), 24>,
    /// Only subtrees holding one of these sectors (sorted), when set.
    only: Option<&'a [SectorId]>,
}

impl SectorLineIt<'_, '_> {
    /// Whether the walk goes into `n`: always, or when `n` holds a sector of `only`.
    #[inline]
    fn wanted(&self, n: NodeRef) -> bool {
        let Some(only) = self.only else {
            return true;
        };
        let (lo, hi) = match n {
            NodeRef::Sector(s) => (s.0, s.0 + 1),
            NodeRef::Plane(i) => self.walk.plane_ranges[i as usize],
        };
        let k = only.partition_point(|s| s.0 < lo);
        k < only.len() && only[k].0 < hi
    }

    /// `RpSectorLineItSetFarClip`: lowers the far end of the line for the pending nodes.
    pub fn set_far_clip(&mut self, t: f32) {
        self.far = self.far.min(t);
    }
}

impl Iterator for SectorLineIt<'_, '_> {
    type Item = LineSector;

    fn next(&mut self) -> Option<LineSector> {
        while let Some((n, t0, t1)) = self.stack.pop() {
            let t1 = t1.min(self.far);
            if t0 > t1 {
                continue;
            }
            match n {
                NodeRef::Sector(sector) => {
                    return Some(LineSector {
                        sector,
                        t_enter: t0,
                        t_exit: t1,
                    })
                }
                NodeRef::Plane(i) => {
                    let pl = &self.walk.planes[i as usize];
                    let (s, d) = (self.start[pl.axis], self.delta[pl.axis]);
                    let left = half_interval(s, d, pl.left_value + self.pad, true, t0, t1);
                    let right = half_interval(s, d, pl.right_value - self.pad, false, t0, t1);
                    let left_near = if d == 0.0 { s < pl.value } else { d > 0.0 };
                    let (near, far) = if left_near {
                        ((pl.left, left), (pl.right, right))
                    } else {
                        ((pl.right, right), (pl.left, left))
                    };
                    if let Some((a, b)) = far.1 {
                        if self.wanted(far.0) {
                            self.stack.push((far.0, a, b));
                        }
                    }
                    if let Some((a, b)) = near.1 {
                        if self.wanted(near.0) {
                            self.stack.push((near.0, a, b));
                        }
                    }
                }
            }
        }
        None
    }
}
