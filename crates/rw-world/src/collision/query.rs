//! The RpCollision queries (spec ch27-29 §3.1–3.11): world triangles, world sectors, atomics
//! by bounding sphere, geometry triangles and atomic triangles.

use std::ops::ControlFlow;

use rw_core::atomic::{Interpolator, COLLISION_TEST};
use rw_core::clump::Clump;
use rw_core::frame::FrameId;
use rw_core::geometry::Geometry;
use rw_core::types::{BBox, RwMatrix, Sphere, V3d};
use rw_core::world::World;
use rw_core::world_walk::{SectorId, WorldWalk};

use std::sync::OnceLock;

use rw_core::world_walk::{bbox_overlap, clip_line_to_bbox};

use super::accel::{Accel, Hit, Mesh, Ray};
use super::region::reported_distance;
use super::tree::{CollTree, SplitBounds};
use super::world_accel::{SlabRay, WorldAccel};
use super::{
    geometry_triangles, sector_triangles, tree_of, CollisionError, CollisionTriangle, Intersection,
    Result,
};
use crate::intersection::{
    bbox_triangle, line_sphere, line_sphere_distance, line_triangle, sphere_bbox, sphere_sphere,
    sphere_triangle, SphereTriangleHit,
};

/// Line hits are accepted for `t ∈ [−1e-5, 1 + 1e-5]` (R-LT-4).
const T_MIN: f32 = -1e-5;
const T_MAX: f32 = 1.0 + 1e-5;

/// A validated triangle-query primitive.
#[derive(Debug, Clone, Copy)]
enum Prim {
    Line { start: V3d, delta: V3d },
    Sphere(Sphere),
    Box(BBox),
}

fn invalid(function: &'static str, reason: impl Into<String>) -> CollisionError {
    CollisionError::Invalid {
        function,
        reason: reason.into(),
    }
}

fn check_sphere(function: &'static str, s: &Sphere) -> Result<()> {
    if !s.center.is_finite() || !s.radius.is_finite() || s.radius < 0.0 {
        return Err(invalid(function, format!("sphere {s:?}")));
    }
    Ok(())
}

/// R-CB-6 and finite values, for every primitive.
fn validate(function: &'static str, p: &Intersection) -> Result<()> {
    match p {
        Intersection::Line(l) => {
            if !l.start.is_finite() || !l.end.is_finite() {
                return Err(invalid(function, format!("line {l:?}")));
            }
            if l.start == l.end {
                return Err(CollisionError::DegenerateLine(function));
            }
        }
        Intersection::Point(p) => {
            if !p.is_finite() {
                return Err(invalid(function, format!("point {p}")));
            }
        }
        Intersection::Sphere(s) => check_sphere(function, s)?,
        Intersection::Atomic(a) => check_sphere(function, &a.sphere)?,
        Intersection::Box(b) => {
            if !b.inf.is_finite() || !b.sup.is_finite() || b.inf.cmpgt(b.sup).any() {
                return Err(invalid(function, format!("box {b:?}")));
            }
        }
    }
    Ok(())
}

/// The triangle-query primitive for `p` (POINT is unsupported, R-CB-7).
fn triangle_prim(function: &'static str, p: &Intersection) -> Result<Prim> {
    validate(function, p)?;
    Ok(match *p {
        Intersection::Line(l) => Prim::Line {
            start: l.start,
            delta: l.delta(),
        },
        Intersection::Sphere(s) => Prim::Sphere(s),
        Intersection::Atomic(a) => Prim::Sphere(a.sphere),
        Intersection::Box(b) => Prim::Box(b),
        Intersection::Point(_) => {
            return Err(CollisionError::Unsupported {
                function,
                kind: p.type_name(),
            })
        }
    })
}

/// Padding of boxes for line traversal: covers the triangle test's edge tolerance and the
/// rounding of interval arithmetic, so that the tree walk never skips a brute-force hit.
fn line_pad(start: V3d, delta: V3d, b: &BBox) -> f32 {
    let scale = b.sup.abs().max(b.inf.abs()).max_element() + (b.sup - b.inf).max_element();
    scale * 2e-5 + (start.abs().max_element() + delta.abs().max_element()) * 2e-6
}

/// Whether the line meets `b` grown by `pad` within `[T_MIN, far]`, as
/// [`clip_line_to_bbox`] decides it (the sector walk's clip); `at` is the line's point at
/// `far`. A point inside `b` grown by half the padding settles it without the clip: the
/// clip's rounding is far below that margin (`line_pad` grows with the coordinates).
#[inline]
fn line_reaches(start: V3d, delta: V3d, b: &BBox, pad: f32, far: f32, at: V3d) -> bool {
    well_inside(at, b, pad) || clip_line_to_bbox(start, delta, b, pad, T_MIN, far).is_some()
}

/// Whether `at` lies in `b` grown by half of `pad` ([`line_reaches`]' shortcut).
#[inline]
fn well_inside(at: V3d, b: &BBox, pad: f32) -> bool {
    let half = V3d::splat(pad * 0.5);
    at.cmpge(b.inf - half).all() && at.cmple(b.sup + half).all()
}

/// Padding of a sphere's bounding cube (rounding of `v − c` against `c ± r`).
fn sphere_cube(s: &Sphere) -> BBox {
    let r = s.radius + (s.center.abs().max_element() + s.radius) * 1e-6;
    BBox {
        sup: s.center + V3d::splat(r),
        inf: s.center - V3d::splat(r),
    }
}

#[inline]
fn unit_normal(v: &[V3d; 3]) -> V3d {
    (v[1] - v[0]).cross(v[2] - v[0]).normalize_or_zero()
}

/// Triangle `index` with vertices `v` as a callback reports it.
#[inline]
fn hit_triangle(index: usize, v: [V3d; 3]) -> CollisionTriangle {
    CollisionTriangle {
        normal: unit_normal(&v),
        point: v[0],
        index,
        vertices: v,
    }
}

/// The buffers of a line query on the world-wide structure, kept between the queries of a
/// thread (see [`LineScratch::take`]).
#[derive(Default)]
struct LineScratch {
    /// (slot, distance) as found.
    found: Vec<(u32, f32)>,
    /// (sector, slot in the sector's Accel, distance, slot), grouped by sector.
    hits: Vec<(u32, u32, f32, u32)>,
    /// (sector, first, end) of each group in `hits`.
    groups: Vec<(u32, usize, usize)>,
    /// One sector's hits with their order key: (key, slot, distance).
    keyed: Vec<(u64, u32, f32)>,
    /// The sectors with hits.
    sectors: Vec<SectorId>,
}

thread_local! {
    static LINE_SCRATCH: std::cell::Cell<Option<Box<LineScratch>>> = const { std::cell::Cell::new(None) };
}

impl LineScratch {
    /// The thread's buffers, taken for one query (a query started from inside a callback
    /// gets fresh ones) and given back by [`LineScratch::give_back`].
    fn take() -> Box<LineScratch> {
        LINE_SCRATCH.with(|c| c.take()).unwrap_or_default()
    }

    fn give_back(self: Box<LineScratch>) {
        LINE_SCRATCH.with(|c| c.set(Some(self)));
    }
}

/// A sphere–triangle hit as reported: the normal and `distance / r` (§3.2; 0 for r = 0).
#[inline]
fn sphere_result(s: &Sphere, h: Option<SphereTriangleHit>) -> Option<(V3d, f32)> {
    h.map(|h| (h.normal, reported_distance(s, h.distance)))
}

#[inline]
fn test_triangle(p: &Prim, v: &[V3d; 3]) -> Option<(V3d, f32)> {
    match p {
        Prim::Line { start, delta } => {
            line_triangle(*start, *delta, v[0], v[1], v[2]).map(|t| (unit_normal(v), t))
        }
        Prim::Sphere(s) => sphere_result(s, sphere_triangle(s, v[0], v[1], v[2])),
        Prim::Box(b) => bbox_triangle(b, v[0], v[1], v[2]).then(|| (unit_normal(v), 0.0)),
    }
}

/// The triangles of one sector or geometry.
struct Tris<'a> {
    verts: &'a [V3d],
    tris: &'a [[u16; 3]],
    tree: Option<&'a CollTree>,
    /// Tight child boxes of the tree's splits (prepared queries only).
    bounds: Option<&'a [[BBox; 2]]>,
}

impl Tris<'_> {
    #[inline]
    fn get(&self, i: usize) -> Option<[V3d; 3]> {
        let t = self.tris.get(i)?;
        Some([
            *self.verts.get(usize::from(t[0]))?,
            *self.verts.get(usize::from(t[1]))?,
            *self.verts.get(usize::from(t[2]))?,
        ])
    }

    /// Tests triangle `i`, reports a hit. With `clip`, line hits beyond `*far` are skipped and
    /// each hit lowers `*far`.
    #[inline]
    fn one<F>(&self, i: usize, p: &Prim, far: &mut f32, clip: bool, cb: &mut F) -> ControlFlow<()>
    where
        F: FnMut(&CollisionTriangle, f32) -> ControlFlow<()>,
    {
        let Some(v) = self.get(i) else {
            return ControlFlow::Continue(());
        };
        if let Some((normal, d)) = test_triangle(p, &v) {
            if clip {
                if d > *far {
                    return ControlFlow::Continue(());
                }
                *far = d;
            }
            let ct = CollisionTriangle {
                normal,
                point: v[0],
                index: i,
                vertices: v,
            };
            return cb(&ct, d);
        }
        ControlFlow::Continue(())
    }

    /// Every triangle hit by `p`: through the tree (front to back for lines) or, without a
    /// tree, in ascending index order.
    fn for_all<F>(&self, p: &Prim, far: &mut f32, clip: bool, cb: &mut F) -> ControlFlow<()>
    where
        F: FnMut(&CollisionTriangle, f32) -> ControlFlow<()>,
    {
        let Some(tree) = self.tree else {
            for i in 0..self.tris.len() {
                self.one(i, p, far, clip, cb)?;
            }
            return ControlFlow::Continue(());
        };
        let map = |e: usize| match &tree.map {
            Some(m) => m.get(e).map(|&x| usize::from(x)),
            None => Some(e),
        };
        let mut flow = ControlFlow::Continue(());
        let mut leaf = |first: usize, count: usize, far: &mut f32| {
            for e in first..first + count {
                if let Some(i) = map(e) {
                    if self.one(i, p, far, clip, cb).is_break() {
                        flow = ControlFlow::Break(());
                        return false;
                    }
                }
            }
            true
        };
        match (p, self.bounds) {
            (Prim::Line { start, delta }, None) => {
                let pad = line_pad(*start, *delta, &tree.bbox);
                tree.for_leaves_on_line(*start, *delta, T_MIN, far, pad, &mut leaf);
            }
            (Prim::Line { start, delta }, Some(bb)) => {
                let pad = line_pad(*start, *delta, &tree.bbox);
                tree.for_leaves_on_line_bounded(bb, *start, *delta, T_MIN, far, pad, &mut leaf);
            }
            (Prim::Sphere(s), None) => {
                let mut f = *far;
                tree.for_leaves_in_bbox(&sphere_cube(s), |a, n| leaf(a, n, &mut f));
            }
            (Prim::Sphere(s), Some(bb)) => {
                let mut f = *far;
                tree.for_leaves_in_bbox_bounded(bb, &sphere_cube(s), |a, n| leaf(a, n, &mut f));
            }
            (Prim::Box(b), None) => {
                let mut f = *far;
                tree.for_leaves_in_bbox(b, |a, n| leaf(a, n, &mut f));
            }
            (Prim::Box(b), Some(bb)) => {
                let mut f = *far;
                tree.for_leaves_in_bbox_bounded(bb, b, |a, n| leaf(a, n, &mut f));
            }
        }
        flow
    }
}

struct SectorData<'w> {
    verts: &'w [V3d],
    tris: Vec<[u16; 3]>,
    tree: Option<&'w CollTree>,
    bounds: Option<SplitBounds>,
    /// Built on the first query that reaches the sector.
    accel: OnceLock<Option<Accel>>,
}

impl SectorData<'_> {
    /// The sector's triangles.
    fn mesh(&self) -> Mesh<'_> {
        Mesh {
            verts: self.verts,
            tris: &self.tris,
        }
    }

    /// Triangle `index` as a callback reports it.
    fn hit_triangle(&self, index: usize) -> CollisionTriangle {
        hit_triangle(index, self.mesh().corners(index))
    }

    /// The tree, its tight boxes and the acceleration structure, when the sector has a
    /// valid tree.
    fn accelerated(&self) -> Option<(&CollTree, &SplitBounds, &Accel)> {
        let tree = self.tree?;
        let bounds = self.bounds.as_ref()?;
        let acc = self
            .accel
            .get_or_init(|| Accel::build(tree, self.verts, &self.tris))
            .as_ref()?;
        Some((tree, bounds, acc))
    }
}

/// Reports the sorted line `hits` of one sector; `Break` when the callback stopped.
fn report<F>(
    id: SectorId,
    sd: &SectorData<'_>,
    acc: &Accel,
    hits: &[Hit],
    cb: &mut F,
) -> ControlFlow<()>
where
    F: FnMut(SectorId, &CollisionTriangle, f32) -> ControlFlow<()>,
{
    for &(_, slot, d) in hits {
        cb(id, &sd.hit_triangle(acc.index(slot)), d)?;
    }
    ControlFlow::Continue(())
}

/// A world prepared for repeated collision queries: its [`WorldWalk`] and, per sector, the
/// triangles, the collision tree and the tree's tight child boxes
/// ([`super::tree::SplitBounds`], computed once here; not streamed)
/// (`RpCollisionWorldForAllIntersections` on it).
pub struct CollisionWorld<'w> {
    walk: WorldWalk<'w>,
    sectors: Vec<SectorData<'w>>,
    /// Walk the collision trees only (no [`Accel`]): the reference the tests compare with.
    plain: bool,
    /// Per-sector [`Accel`] only (no [`WorldAccel`]): the second reference of the tests.
    per_sector: bool,
    /// Built on the first query (or [`CollisionWorld::prepare`]).
    global: OnceLock<Option<WorldAccel>>,
}

impl<'w> CollisionWorld<'w> {
    /// Prepares `world`.
    pub fn new(world: &'w World) -> CollisionWorld<'w> {
        let walk = WorldWalk::new(world);
        let sectors = walk
            .sectors()
            .iter()
            .map(|s| {
                let tris = sector_triangles(s);
                let tree = tree_of(&s.extension);
                let bounds = tree.map(|t| t.split_bounds(&s.vertices, &tris));
                SectorData {
                    verts: &s.vertices,
                    tris,
                    tree,
                    bounds,
                    accel: OnceLock::new(),
                }
            })
            .collect();
        CollisionWorld {
            walk,
            sectors,
            plain: false,
            per_sector: false,
            global: OnceLock::new(),
        }
    }

    /// Builds the query acceleration structures now (per sector, then world-wide for
    /// lines) instead of on the first query that needs them. Optional: queries give the
    /// same answers either way. (Part of preparing `RpCollisionWorldForAllIntersections`.)
    pub fn prepare(&self) {
        let _ = self.world_accel();
    }

    /// Uses (`true`, the default) or not the world-wide structure; without it, queries use
    /// the per-sector structures alone. Answers are the same either way; for comparisons.
    #[doc(hidden)]
    pub fn set_world_accel(&mut self, on: bool) {
        self.per_sector = !on;
    }

    /// The world-wide structure, when every sector with a collision tree has a valid
    /// per-sector [`Accel`].
    fn world_accel(&self) -> Option<&WorldAccel> {
        if self.plain || self.per_sector {
            return None;
        }
        self.global
            .get_or_init(|| {
                let mut input = Vec::with_capacity(self.sectors.len());
                for s in &self.sectors {
                    if s.tree.is_none() {
                        input.push(None);
                    } else {
                        let (tree, _, acc) = s.accelerated()?;
                        input.push(Some((acc, tree.bbox, s.mesh())));
                    }
                }
                WorldAccel::build(&input)
            })
            .as_ref()
    }

    /// The world's walking view.
    pub fn walk(&self) -> &WorldWalk<'w> {
        &self.walk
    }

    fn sector(&self, id: SectorId) -> &SectorData<'w> {
        &self.sectors[id.index()]
    }

    fn tris(&self, id: SectorId, brute_force_missing: bool) -> Option<Tris<'_>> {
        let s = &self.sectors[id.index()];
        if s.tree.is_none() && !brute_force_missing {
            return None;
        }
        Some(Tris {
            verts: s.verts,
            tris: &s.tris,
            tree: s.tree,
            bounds: s.bounds.as_deref(),
        })
    }

    fn accelerated(&self, id: SectorId) -> Option<(&CollTree, &SplitBounds, &Accel)> {
        if self.plain {
            return None;
        }
        self.sectors[id.index()].accelerated()
    }

    fn run<F>(&self, p: &Prim, clip: bool, brute: bool, cb: &mut F)
    where
        F: FnMut(SectorId, &CollisionTriangle, f32) -> ControlFlow<()>,
    {
        if !brute {
            if let Some(wa) = self.world_accel() {
                if self.run_global(wa, p, clip, cb) {
                    return;
                }
            }
        }
        match p {
            Prim::Line { start, delta } => {
                let pad = line_pad(*start, *delta, &self.walk.bbox());
                let mut far = T_MAX;
                let mut hits = Vec::new();
                let mut it =
                    self.walk
                        .sectors_along_line_padded(*start, *start + *delta, T_MIN, T_MAX, pad);
                while let Some(ls) = it.next() {
                    if let Some((tree, bounds, acc)) = self.accelerated(ls.sector) {
                        let tpad = line_pad(*start, *delta, &tree.bbox);
                        let Some((t0, _)) =
                            clip_line_to_bbox(*start, *delta, &tree.bbox, tpad, T_MIN, far)
                        else {
                            continue;
                        };
                        let ray = Ray::new(*start, *delta, tpad);
                        if clip {
                            // Only the sector's first nearest hit can win `first_hit`.
                            if let Some((slot, d)) =
                                acc.line_first(tree, bounds, &ray, t0, T_MAX, &mut far)
                            {
                                let h = [(0, slot, d)];
                                let _ = report(ls.sector, self.sector(ls.sector), acc, &h, cb);
                            }
                            it.set_far_clip(far);
                        } else {
                            acc.line_hits(tree, bounds, &ray, t0, T_MAX, &mut hits);
                            if report(ls.sector, self.sector(ls.sector), acc, &hits, cb).is_break()
                            {
                                return;
                            }
                        }
                        continue;
                    }
                    let Some(t) = self.tris(ls.sector, brute) else {
                        continue;
                    };
                    let flow = t.for_all(p, &mut far, clip, &mut |ct, d| cb(ls.sector, ct, d));
                    if flow.is_break() {
                        return;
                    }
                    if clip {
                        it.set_far_clip(far);
                    }
                }
            }
            Prim::Sphere(_) | Prim::Box(_) => {
                let cube = match p {
                    Prim::Sphere(s) => sphere_cube(s),
                    Prim::Box(b) => *b,
                    Prim::Line { .. } => unreachable!("matched above"),
                };
                let _ = self.walk.for_sectors_in_bbox(&cube, |id| {
                    if let Some((tree, _, acc)) = self.accelerated(id) {
                        if !bbox_overlap(&tree.bbox, &cube) {
                            return ControlFlow::Continue(());
                        }
                        return match p {
                            Prim::Sphere(s) => {
                                acc.region().for_sphere(s, &cube, |index, v, normal, d| {
                                    let ct = CollisionTriangle {
                                        normal,
                                        point: v[0],
                                        index,
                                        vertices: *v,
                                    };
                                    cb(id, &ct, d)
                                })
                            }
                            _ => acc.region().for_box(&cube, |index, v| {
                                let ct = CollisionTriangle {
                                    normal: unit_normal(v),
                                    point: v[0],
                                    index,
                                    vertices: *v,
                                };
                                cb(id, &ct, 0.0)
                            }),
                        };
                    }
                    let Some(t) = self.tris(id, brute) else {
                        return ControlFlow::Continue(());
                    };
                    let mut far = T_MAX;
                    t.for_all(p, &mut far, false, &mut |ct, d| cb(id, ct, d))
                });
            }
        }
    }

    /// The query on the world-wide structure, in the order of the per-sector path (see
    /// [`super::world_accel`]); `false` when it cannot settle the answer and the per-sector
    /// path must run instead (nothing has been reported then).
    fn run_global<F>(&self, wa: &WorldAccel, p: &Prim, clip: bool, cb: &mut F) -> bool
    where
        F: FnMut(SectorId, &CollisionTriangle, f32) -> ControlFlow<()>,
    {
        // Spheres and boxes stay on the per-sector structures: their sector order is the
        // same for every query, and measured, one world-wide hierarchy was no faster.
        let Prim::Line { start, delta } = *p else {
            return false;
        };
        let pad = line_pad(start, delta, &self.walk.bbox());
        let ray = SlabRay::new(start, delta, pad);
        if clip {
            self.global_first(wa, &ray, start, delta, cb)
        } else {
            self.global_line_all(wa, &ray, start, delta, cb);
            true
        }
    }

    /// The first hit along the line on the world-wide structure: `false` (nothing
    /// reported) unless the nearest hit is unique and certainly reached by the per-sector
    /// path — its point inside its sector's cell, so that the padded sector walk visits the
    /// sector, and the line meets the sector's tree box before it.
    fn global_first<F>(
        &self,
        wa: &WorldAccel,
        ray: &SlabRay,
        start: V3d,
        delta: V3d,
        cb: &mut F,
    ) -> bool
    where
        F: FnMut(SectorId, &CollisionTriangle, f32) -> ControlFlow<()>,
    {
        let mut far = T_MAX;
        let Some((slot, tie)) = wa.line_nearest(ray, T_MIN, &mut far) else {
            return true;
        };
        if tie || !(T_MIN..=T_MAX).contains(&far) {
            return false;
        }
        let (si, _) = wa.owner(slot);
        let id = SectorId(si);
        let cell = self.walk.sector_bbox(id);
        let at = start + delta * far;
        if at.cmplt(cell.inf).any() || at.cmpgt(cell.sup).any() {
            return false;
        }
        let tree_box = wa.tree_box(si);
        let tpad = line_pad(start, delta, tree_box);
        if !line_reaches(start, delta, tree_box, tpad, far, at) {
            return false;
        }
        let (index, v) = wa.triangle(slot);
        let _ = cb(id, &hit_triangle(index, v), far);
        true
    }

    /// Every line hit on the world-wide structure, reported in the per-sector path's order:
    /// sectors front to back as the padded sector walk visits them (hits in sectors it does
    /// not visit, or whose tree box the line misses, dropped as that path never sees them),
    /// then the sector's [`Accel`] line key.
    fn global_line_all<F>(&self, wa: &WorldAccel, ray: &SlabRay, start: V3d, delta: V3d, cb: &mut F)
    where
        F: FnMut(SectorId, &CollisionTriangle, f32) -> ControlFlow<()>,
    {
        let mut scratch = LineScratch::take();
        self.global_line_all_with(wa, ray, start, delta, &mut scratch, cb);
        scratch.give_back();
    }

    fn global_line_all_with<F>(
        &self,
        wa: &WorldAccel,
        ray: &SlabRay,
        start: V3d,
        delta: V3d,
        scratch: &mut LineScratch,
        cb: &mut F,
    ) where
        F: FnMut(SectorId, &CollisionTriangle, f32) -> ControlFlow<()>,
    {
        let LineScratch {
            found,
            hits,
            groups,
            keyed,
            sectors,
        } = scratch;
        wa.line_all(ray, T_MIN, T_MAX, found);
        if found.is_empty() {
            return;
        }
        hits.clear();
        hits.extend(found.iter().map(|&(slot, d)| {
            let (si, local) = wa.owner(slot);
            (si, local, d, slot)
        }));
        hits.sort_unstable_by_key(|h| (h.0, h.1));
        groups.clear();
        for (i, h) in hits.iter().enumerate() {
            match groups.last_mut() {
                Some(g) if g.0 == h.0 => g.2 = i + 1,
                _ => groups.push((h.0, i, i + 1)),
            }
        }
        let pad = line_pad(start, delta, &self.walk.bbox());
        // The sector walk's order, walking only towards the sectors with hits.
        sectors.clear();
        sectors.extend(groups.iter().map(|g| SectorId(g.0)));
        for ls in self.walk.sectors_along_line_padded_among(
            start,
            start + delta,
            T_MIN,
            T_MAX,
            pad,
            sectors,
        ) {
            let Ok(g) = groups.binary_search_by_key(&ls.sector.0, |g| g.0) else {
                continue;
            };
            let (si, a, b) = groups[g];
            let Some((tree, bounds, acc)) = self.sectors[si as usize].accelerated() else {
                continue;
            };
            let tpad = line_pad(start, delta, &tree.bbox);
            let Some((t0, _)) = clip_line_to_bbox(start, delta, &tree.bbox, tpad, T_MIN, T_MAX)
            else {
                continue;
            };
            keyed.clear();
            if b - a > 1 {
                let sray = Ray::new(start, delta, tpad);
                keyed.extend(hits[a..b].iter().map(|&(_, local, d, slot)| {
                    let k = acc.line_key(tree, bounds, local as usize, &sray, t0, T_MAX);
                    (k, slot, d)
                }));
                keyed.sort_unstable_by_key(|h| h.0);
            } else {
                keyed.push((0, hits[a].3, hits[a].2));
            }
            for &(_, slot, d) in keyed.iter() {
                let (index, v) = wa.triangle(slot);
                if cb(ls.sector, &hit_triangle(index, v), d).is_break() {
                    return;
                }
            }
        }
    }

    /// `RpCollisionWorldForAllIntersections`: every triangle of every sector **with
    /// collision data** hit by the primitive (LINE, SPHERE, BOX, ATOMIC; POINT is an error,
    /// R-CB-7). Lines visit sectors front to back and, within a sector, tree leaves front to
    /// back (R-WT-4); line distances refer to the whole line (R-WT-2). `Break` stops.
    pub fn for_all_intersections<F>(&self, p: &Intersection, mut cb: F) -> Result<()>
    where
        F: FnMut(SectorId, &CollisionTriangle, f32) -> ControlFlow<()>,
    {
        let prim = triangle_prim("RpCollisionWorldForAllIntersections", p)?;
        self.run(&prim, false, false, &mut cb);
        Ok(())
    }

    /// As [`Self::for_all_intersections`], but sectors without collision data are tested
    /// triangle by triangle instead of skipped (`WorldQueryOptions::brute_force_missing`).
    pub fn for_all_intersections_brute_force_missing<F>(
        &self,
        p: &Intersection,
        mut cb: F,
    ) -> Result<()>
    where
        F: FnMut(SectorId, &CollisionTriangle, f32) -> ControlFlow<()>,
    {
        let prim = triangle_prim("RpCollisionWorldForAllIntersections", p)?;
        self.run(&prim, false, true, &mut cb);
        Ok(())
    }

    /// `first_hit_along_line` (A5): the nearest front-facing triangle hit by the line, using
    /// the front-to-back traversal with a far clip (sectors with collision data only).
    pub fn first_hit(
        &self,
        line: &super::Line,
    ) -> Result<Option<(SectorId, CollisionTriangle, f32)>> {
        let prim = triangle_prim("first_hit_along_line", &Intersection::Line(*line))?;
        let mut best: Option<(SectorId, CollisionTriangle, f32)> = None;
        self.run(&prim, true, false, &mut |s, ct, d| {
            if best.as_ref().is_none_or(|b| d < b.2) {
                best = Some((s, *ct, d));
            }
            ControlFlow::Continue(())
        });
        Ok(best)
    }
}

/// `RpCollisionWorldForAllIntersections` on a world (see
/// [`CollisionWorld::for_all_intersections`]; prepare a [`CollisionWorld`] once for many
/// queries).
pub fn world_for_all_intersections<F>(world: &World, p: &Intersection, cb: F) -> Result<()>
where
    F: FnMut(SectorId, &CollisionTriangle, f32) -> ControlFlow<()>,
{
    CollisionWorld::new(world).for_all_intersections(p, cb)
}

/// `RpWorldForAllWorldSectorIntersections`: every sector whose box (`RpWorldSectorGetBBox`)
/// meets the primitive, each once (R-WS-1/2): POINT inside or on the box; LINE front to back;
/// SPHERE and ATOMIC by the bounding cube then the exact sphere–box test; BOX by overlap.
/// Needs no collision data.
pub fn world_for_all_world_sector_intersections<F>(
    walk: &WorldWalk<'_>,
    p: &Intersection,
    mut cb: F,
) -> Result<()>
where
    F: FnMut(SectorId) -> ControlFlow<()>,
{
    validate("RpWorldForAllWorldSectorIntersections", p)?;
    let ids: Vec<SectorId> = match p {
        Intersection::Point(q) => walk.sectors_containing_point(*q),
        Intersection::Line(l) => walk
            .sectors_along_line(l.start, l.end)
            .map(|x| x.sector)
            .collect(),
        Intersection::Sphere(s) => walk.sectors_in_sphere(s),
        Intersection::Atomic(a) => walk.sectors_in_sphere(&a.sphere),
        Intersection::Box(b) => walk.sectors_in_bbox(b),
    };
    for id in ids {
        if cb(id).is_break() {
            break;
        }
    }
    Ok(())
}

/// An atomic placed in a world for [`world_for_all_atomic_intersections`]: its world
/// bounding sphere (`RpAtomicGetWorldBoundingSphere`) and flags (`rpATOMICCOLLISIONTEST`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorldAtomic {
    /// World bounding sphere.
    pub sphere: Sphere,
    /// `RpAtomicGetFlags`.
    pub flags: u32,
}

/// The world atomics of a clump, indexed like `clump.atomics`: frames are synchronised first
/// (R-ATOM-2, A9), so the spheres are current. Atomics without geometry get flags 0.
pub fn clump_world_atomics(clump: &mut Clump) -> Vec<WorldAtomic> {
    clump.sync_dirty();
    (0..clump.atomics.len())
        .map(|i| match clump.atomic_world_bounding_sphere(i) {
            Ok(sphere) => WorldAtomic {
                sphere,
                flags: clump.atomics[i].flags,
            },
            Err(_) => WorldAtomic {
                sphere: Sphere::default(),
                flags: 0,
            },
        })
        .collect()
}

/// `RpWorldForAllAtomicIntersections`: atomics' **bounding spheres** against the primitive
/// (all five types, R-ATOM-4). Candidates are the atomics with `rpATOMICCOLLISIONTEST`,
/// tied (at entry, so no resync is needed: A9) to every sector whose box meets their
/// sphere; each is reported at most once, with the first sector that reaches it (front to
/// back for lines, R-ATOM-3). For ATOMIC the query atomic never reports itself. The callback
/// gets (sector, index into `atomics`, distance per §3.2).
pub fn world_for_all_atomic_intersections<F>(
    walk: &WorldWalk<'_>,
    atomics: &[WorldAtomic],
    p: &Intersection,
    mut cb: F,
) -> Result<()>
where
    F: FnMut(SectorId, usize, f32) -> ControlFlow<()>,
{
    validate("RpWorldForAllAtomicIntersections", p)?;
    let mut ties: Vec<Vec<usize>> = vec![Vec::new(); walk.sectors().len()];
    for (i, a) in atomics.iter().enumerate() {
        if a.flags & COLLISION_TEST != 0 && a.sphere.center.is_finite() && a.sphere.radius >= 0.0 {
            for s in walk.sectors_in_sphere(&a.sphere) {
                ties[s.index()].push(i);
            }
        }
    }
    let order: Vec<SectorId> = match p {
        Intersection::Line(l) => walk
            .sectors_along_line(l.start, l.end)
            .map(|x| x.sector)
            .collect(),
        Intersection::Point(q) => walk.sectors_in_sphere(&Sphere {
            center: *q,
            radius: 0.0,
        }),
        Intersection::Sphere(s) => walk.sectors_in_sphere(s),
        Intersection::Atomic(a) => walk.sectors_in_sphere(&a.sphere),
        Intersection::Box(b) => walk.sectors_in_bbox(b),
    };
    let ratio = |num: f32, den: f32| if den > 0.0 { num / den } else { 0.0 };
    let mut seen = vec![false; atomics.len()];
    for s in order {
        for &i in &ties[s.index()] {
            if std::mem::replace(&mut seen[i], true) {
                continue;
            }
            let c = &atomics[i].sphere;
            let hit = match p {
                Intersection::Line(l) => line_sphere(l.start, l.delta(), c)
                    .then(|| line_sphere_distance(l.start, l.delta(), c)),
                Intersection::Point(q) => {
                    let d = q.distance(c.center);
                    (d <= c.radius).then(|| ratio(d, c.radius))
                }
                Intersection::Sphere(q) => sphere_sphere(q, c)
                    .then(|| ratio(q.center.distance(c.center), q.radius + c.radius)),
                Intersection::Atomic(a) => {
                    if a.atomic == Some(i) {
                        None
                    } else {
                        sphere_sphere(&a.sphere, c).then(|| {
                            ratio(
                                a.sphere.center.distance(c.center),
                                a.sphere.radius + c.radius,
                            )
                        })
                    }
                }
                Intersection::Box(b) => sphere_bbox(c, b).then_some(0.0),
            };
            if let Some(d) = hit {
                if cb(s, i, d).is_break() {
                    return Ok(());
                }
            }
        }
    }
    Ok(())
}

/// `RpCollisionGeometryForAllIntersections`: the geometry's morph-target-0 triangles against
/// an **object-space** primitive (LINE, SPHERE, BOX, ATOMIC — the atomic's world sphere used
/// untransformed, A7; POINT is an error). Uses the collision tree when present, otherwise
/// tests every triangle in ascending index order (R-GEO-2/4); both give the same set.
pub fn geometry_for_all_intersections<F>(g: &Geometry, p: &Intersection, mut cb: F) -> Result<()>
where
    F: FnMut(&CollisionTriangle, f32) -> ControlFlow<()>,
{
    let prim = triangle_prim("RpCollisionGeometryForAllIntersections", p)?;
    let Some((verts, tris)) = geometry_triangles(g) else {
        return Ok(());
    };
    let t = Tris {
        verts,
        tris: &tris,
        tree: tree_of(&g.extension),
        bounds: None,
    };
    let mut far = T_MAX;
    let _ = t.for_all(&prim, &mut far, false, &mut cb);
    Ok(())
}

/// `RpAtomicForAllIntersections`: a **world-space** primitive (LINE, SPHERE, ATOMIC; POINT
/// and BOX are errors) against the atomic's triangles, reported in **object space**
/// (R-SPACE-3). The primitive goes through the inverse of `ltm`; a sphere's radius is scaled
/// by |inverse.at| (uniform scale assumed, A8). With more than one morph target the
/// triangles are interpolated `a + (b − a)·position` between the interpolator's start and
/// end targets and all tested (R-AT-2); otherwise the tree is used if present (R-AT-3). The
/// bounding sphere is not pre-tested (R-AT-5); skinning is ignored (R-AT-4).
pub fn atomic_for_all_intersections<F>(
    g: &Geometry,
    ltm: &RwMatrix,
    interpolator: &Interpolator,
    p: &Intersection,
    mut cb: F,
) -> Result<()>
where
    F: FnMut(&CollisionTriangle, f32) -> ControlFlow<()>,
{
    const F: &str = "RpAtomicForAllIntersections";
    if let Intersection::Box(_) = p {
        return Err(CollisionError::Unsupported {
            function: F,
            kind: p.type_name(),
        });
    }
    let prim = triangle_prim(F, p)?;
    let inv = ltm
        .invert()
        .map_err(|e| invalid(F, format!("atomic LTM cannot be inverted: {e}")))?;
    let prim = match prim {
        Prim::Line { start, delta } => {
            let s = inv.transform_point(start);
            let e = inv.transform_point(start + delta);
            Prim::Line {
                start: s,
                delta: e - s,
            }
        }
        Prim::Sphere(s) => Prim::Sphere(Sphere {
            center: inv.transform_point(s.center),
            radius: s.radius * inv.at.length(),
        }),
        Prim::Box(_) => unreachable!("rejected above"),
    };
    let tris: Vec<[u16; 3]> = g.triangles.iter().map(|t| t.vertices).collect();
    let mut far = T_MAX;
    if g.morph_targets.len() > 1 {
        let a = g
            .morph_targets
            .get(usize::from(interpolator.start_morph_target));
        let b = g
            .morph_targets
            .get(usize::from(interpolator.end_morph_target));
        let (Some(a), Some(b)) = (a, b) else {
            return Err(invalid(F, "interpolator morph targets out of range"));
        };
        let f = interpolator.position;
        let verts: Vec<V3d> = if std::ptr::eq(a, b) {
            a.vertices.clone()
        } else {
            a.vertices
                .iter()
                .zip(&b.vertices)
                .map(|(&x, &y)| x + (y - x) * f)
                .collect()
        };
        let t = Tris {
            verts: &verts,
            tris: &tris,
            tree: None,
            bounds: None,
        };
        let _ = t.for_all(&prim, &mut far, false, &mut cb);
    } else if let Some(mt) = g.morph_targets.first() {
        let t = Tris {
            verts: &mt.vertices,
            tris: &tris,
            tree: tree_of(&g.extension),
            bounds: None,
        };
        let _ = t.for_all(&prim, &mut far, false, &mut cb);
    }
    Ok(())
}

/// [`atomic_for_all_intersections`] for atomic `i` of a clump (its geometry, frame LTM and
/// interpolator).
pub fn clump_atomic_for_all_intersections<F>(
    clump: &mut Clump,
    i: usize,
    p: &Intersection,
    cb: F,
) -> Result<()>
where
    F: FnMut(&CollisionTriangle, f32) -> ControlFlow<()>,
{
    const F: &str = "RpAtomicForAllIntersections";
    let a = clump
        .atomics
        .get(i)
        .ok_or_else(|| invalid(F, format!("no atomic {i}")))?;
    let frame = u32::try_from(a.frame).map_err(|_| invalid(F, "atomic without a frame"))?;
    let interp = a.interpolator;
    let ltm = clump
        .frames
        .get_ltm(FrameId(frame))
        .map_err(|e| invalid(F, format!("atomic frame: {e}")))?;
    let g = clump
        .atomic_geometry(i)
        .ok_or_else(|| invalid(F, format!("atomic {i} has no geometry")))?;
    atomic_for_all_intersections(g, &ltm, &interp, p, cb)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::collision::{world_build_data, Line};
    use crate::simple_bsp::{build_world, Triangle};

    struct Rng(u64);
    impl Rng {
        fn unit(&mut self) -> f32 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 40) as f32 / (1u64 << 24) as f32
        }
        fn v(&mut self, s: f32) -> V3d {
            V3d::new(self.unit() * s, self.unit() * s, self.unit() * s)
        }
    }

    /// `line_reaches`' shortcut never accepts what the clip rejects: lines of every scale
    /// whose point at `far` lies on the half-padded face of the box, or just inside it.
    #[test]
    fn line_reach_shortcut_agrees_with_the_clip() {
        let mut rng = Rng(0x5eed);
        let mut checked = 0;
        for k in 0..20_000 {
            let scale = 10f32.powi(k % 9 - 3);
            let start = (rng.v(2.0) - V3d::ONE) * scale;
            let delta = (rng.v(2.0) - V3d::ONE) * scale * 3.0;
            let far = rng.unit() * T_MAX;
            let at = start + delta * far;
            let ext = rng.v(scale) + V3d::splat(1e-6 * scale);
            let mut b = BBox {
                inf: at - ext,
                sup: at + ext,
            };
            let pad = line_pad(start, delta, &b);
            // Put `at` on one face of the half-padded box (or a hair inside).
            let (axis, low) = ((k % 3) as usize, k % 2 == 0);
            let inset = if k % 4 < 2 { 0.0 } else { pad * 1e-3 };
            if low {
                b.inf[axis] = at[axis] + pad * 0.5 - inset;
            } else {
                b.sup[axis] = at[axis] - pad * 0.5 + inset;
            }
            if b.inf.cmpgt(b.sup).any() {
                continue;
            }
            if well_inside(at, &b, pad) {
                assert!(
                    clip_line_to_bbox(start, delta, &b, pad, T_MIN, far).is_some(),
                    "{start} {delta} {b:?} {pad} {far}"
                );
                checked += 1;
            }
        }
        assert!(checked > 10_000, "{checked}");
    }

    /// Random triangles, an integer grid of coplanar triangles (edge and vertex hits: equal
    /// distances) and exact duplicates (ties), so that the order rules are exercised.
    fn scene() -> Vec<Triangle> {
        let mut rng = Rng(0x1234_5678);
        let mut t = Vec::new();
        for _ in 0..1500 {
            let c = rng.v(100.0);
            t.push([c, c + rng.v(8.0), c + rng.v(8.0)]);
        }
        for i in 0..30 {
            for j in 0..30 {
                let p = |a: i32, b: i32| V3d::new(a as f32 * 2.0, 50.0, b as f32 * 2.0);
                let (a, b) = (i, j);
                t.push([p(a, b), p(a, b + 1), p(a + 1, b)]);
                t.push([p(a + 1, b), p(a, b + 1), p(a + 1, b + 1)]);
            }
        }
        let dup: Vec<Triangle> = t.iter().step_by(7).copied().collect();
        t.extend(dup);
        t
    }

    type Rec = (usize, usize, u32, [u32; 3]);

    fn rec(s: SectorId, ct: &CollisionTriangle, d: f32, out: &mut Vec<Rec>) {
        let n = ct.normal;
        out.push((
            s.index(),
            ct.index,
            d.to_bits(),
            [n.x.to_bits(), n.y.to_bits(), n.z.to_bits()],
        ));
    }

    fn all(cw: &CollisionWorld<'_>, p: &Intersection) -> Vec<Rec> {
        let mut out = Vec::new();
        cw.for_all_intersections(p, |s, ct, d| {
            rec(s, ct, d, &mut out);
            ControlFlow::Continue(())
        })
        .unwrap();
        out
    }

    /// A sphere query started from inside another's callback (the hit buffer is per thread
    /// and taken for a query) reports the same as on its own, and the outer one goes on
    /// unharmed; the plain tree walk is the reference.
    #[test]
    fn nested_sphere_queries_keep_their_hits() {
        let mut world = build_world(&scene(), 300, None);
        world_build_data(&mut world).unwrap();
        let fast = CollisionWorld::new(&world);
        let mut slow = CollisionWorld::new(&world);
        slow.plain = true;
        let outer = Intersection::Sphere(Sphere {
            center: V3d::new(20.0, 50.0, 20.0),
            radius: 6.0,
        });
        let inner = Intersection::Sphere(Sphere {
            center: V3d::new(40.0, 50.5, 30.0),
            radius: 4.0,
        });
        let (want_outer, want_inner) = (all(&slow, &outer), all(&slow, &inner));
        assert!(want_outer.len() > 20 && want_inner.len() > 10);
        let mut got = Vec::new();
        fast.for_all_intersections(&outer, |s, ct, d| {
            rec(s, ct, d, &mut got);
            assert_eq!(all(&fast, &inner), want_inner);
            ControlFlow::Continue(())
        })
        .unwrap();
        assert_eq!(got, want_outer);
    }

    /// The accelerated queries of a prepared world report exactly what the collision-tree
    /// walk reports — same triangles, same order, same distances and normals bit for bit
    /// (R-WT-2, R-WT-4, R-CB-1; the T11 equivalence kept by the acceleration structure) —
    /// for lines (random, axis-aligned, through grid vertices), first hits, spheres and
    /// boxes, and stop at the same callback on `Break`.
    #[test]
    fn accel_matches_tree_walk_order_and_distances() {
        let mut world = build_world(&scene(), 300, None);
        world_build_data(&mut world).unwrap();
        let fast = CollisionWorld::new(&world);
        let mut slow = CollisionWorld::new(&world);
        slow.plain = true;
        assert!(fast.walk().sectors().len() > 4);
        let mut rng = Rng(99);
        let mut prims = Vec::new();
        for k in 0..600 {
            let a = rng.v(110.0) - V3d::splat(5.0);
            let b = match k % 4 {
                0 => rng.v(110.0) - V3d::splat(5.0),
                1 => V3d::new(a.x, a.y, 120.0 - a.z),
                _ => a + (rng.v(2.0) - V3d::ONE) * 200.0,
            };
            prims.push(Intersection::Line(Line::new(a, b)));
        }
        for i in 0..30 {
            for j in 0..30 {
                let (x, z) = (i as f32 * 2.0, j as f32 * 2.0);
                let top = V3d::new(x, 60.0, z);
                prims.push(Intersection::Line(Line::new(top, V3d::new(x, 40.0, z))));
                let off = V3d::new(x + 1.0, 60.0, z + 0.5);
                prims.push(Intersection::Line(Line::new(top, off - V3d::Y * 20.0)));
            }
        }
        for _ in 0..300 {
            prims.push(Intersection::Sphere(Sphere {
                center: rng.v(100.0),
                radius: rng.unit() * 10.0,
            }));
            let lo = rng.v(100.0);
            prims.push(Intersection::Box(BBox {
                inf: lo,
                sup: lo + rng.v(15.0),
            }));
        }
        let (mut hits, mut ties) = (0, 0);
        for p in &prims {
            let a = all(&fast, p);
            let b = all(&slow, p);
            assert_eq!(a, b, "{p:?}");
            hits += a.len();
            let mut ds: Vec<u32> = a.iter().map(|r| r.2).collect();
            ds.sort_unstable();
            ties += ds.windows(2).filter(|w| w[0] == w[1]).count();
            if let Intersection::Line(l) = p {
                let f = fast.first_hit(l).unwrap();
                let s = slow.first_hit(l).unwrap();
                let key = |x: Option<(SectorId, CollisionTriangle, f32)>| {
                    x.map(|(s, ct, d)| (s.index(), ct.index, d.to_bits()))
                };
                assert_eq!(key(f), key(s), "{l:?}");
            }
            // Break after the third hit: the same prefix.
            if a.len() > 3 {
                let mut got = Vec::new();
                fast.for_all_intersections(p, |s, ct, d| {
                    rec(s, ct, d, &mut got);
                    if got.len() == 3 {
                        ControlFlow::Break(())
                    } else {
                        ControlFlow::Continue(())
                    }
                })
                .unwrap();
                assert_eq!(got[..], a[..3]);
            }
        }
        assert!(hits > 5000, "{hits} hits");
        assert!(ties > 100, "{ties} equal distances");
    }

    /// The world-wide line structure reports exactly what the per-sector structures and
    /// the plain tree walk report (same triangles, order, distances, normals bit for bit;
    /// same first hit; same prefix on `Break`) over thousands of lines, on a scene with
    /// degenerate triangles (zero area, collinear, repeated vertices), a unit grid (hits
    /// exactly on shared edges and vertices, lines lying in the grid's plane) and
    /// duplicates; a good part (> 30 %) of the first hits is settled by the world-wide path
    /// itself, the rest (ties, triangles outside their cell) falls back; NaN lines are still
    /// rejected.
    #[test]
    fn world_accel_matches_per_sector_and_plain_paths() {
        let mut t = scene();
        let mut rng = Rng(0xDE6E);
        for _ in 0..300 {
            let a = rng.v(100.0);
            let b = rng.v(100.0);
            t.push([a, b, b]); // two equal vertices
            t.push([a, a + (b - a) * 0.5, b]); // collinear
            t.push([a, a, a]); // a point
        }
        let mut world = build_world(&t, 300, None);
        world_build_data(&mut world).unwrap();
        let fast = CollisionWorld::new(&world);
        let mut sector = CollisionWorld::new(&world);
        sector.set_world_accel(false);
        let mut plain = CollisionWorld::new(&world);
        plain.plain = true;
        let wa = fast.world_accel().expect("world-wide structure");
        let mut lines = Vec::new();
        for k in 0..3000 {
            let a = rng.v(110.0) - V3d::splat(5.0);
            let b = match k % 6 {
                0 => rng.v(110.0) - V3d::splat(5.0),
                // Parallel to the grid plane (y = 50), in it or just off it.
                1 => {
                    let y = [50.0, 50.0 + 1e-6, 49.99][(k / 6) % 3];
                    let a2 = V3d::new(a.x, y, a.z);
                    lines.push(Line::new(a2, V3d::new(b_x(k), y, 60.0 - a.z)));
                    continue;
                }
                // Vertical through grid vertices and edge midpoints.
                2 => {
                    let (i, j) = ((k / 6) % 31, (k / 186) % 31);
                    let half = if k % 4 == 0 { 1.0 } else { 0.0 };
                    let (x, z) = (i as f32 * 2.0 + half, j as f32 * 2.0);
                    lines.push(Line::new(V3d::new(x, 70.0, z), V3d::new(x, 30.0, z)));
                    continue;
                }
                // Axis-aligned.
                3 => V3d::new(120.0 - a.x, a.y, a.z),
                _ => a + (rng.v(2.0) - V3d::ONE) * 200.0,
            };
            lines.push(Line::new(a, b));
        }
        fn b_x(k: usize) -> f32 {
            (k % 61) as f32
        }
        let (mut hits, mut settled, mut firsts) = (0, 0, 0);
        for l in &lines {
            let p = Intersection::Line(*l);
            let a = all(&fast, &p);
            assert_eq!(a, all(&sector, &p), "{l:?}");
            assert_eq!(a, all(&plain, &p), "{l:?}");
            hits += a.len();
            let key = |x: Option<(SectorId, CollisionTriangle, f32)>| {
                x.map(|(s, ct, d)| (s.index(), ct.index, d.to_bits(), ct.normal.to_array()))
            };
            let f = key(fast.first_hit(l).unwrap());
            assert_eq!(f, key(sector.first_hit(l).unwrap()), "{l:?}");
            assert_eq!(f, key(plain.first_hit(l).unwrap()), "{l:?}");
            if f.is_some() {
                firsts += 1;
                let ray = SlabRay::new(
                    l.start,
                    l.delta(),
                    line_pad(l.start, l.delta(), &fast.walk.bbox()),
                );
                if fast.global_first(wa, &ray, l.start, l.delta(), &mut |_, _, _| {
                    ControlFlow::Continue(())
                }) {
                    settled += 1;
                }
            }
            if a.len() > 2 {
                let mut got = Vec::new();
                fast.for_all_intersections(&p, |s, ct, d| {
                    rec(s, ct, d, &mut got);
                    if got.len() == 2 {
                        ControlFlow::Break(())
                    } else {
                        ControlFlow::Continue(())
                    }
                })
                .unwrap();
                assert_eq!(got[..], a[..2]);
            }
        }
        assert!(hits > 2500, "{hits} hits");
        assert!(
            settled * 10 > firsts * 3,
            "{settled} of {firsts} first hits settled"
        );
        let nan = Line::new(V3d::new(f32::NAN, 0.0, 0.0), V3d::ONE);
        assert!(fast.first_hit(&nan).is_err());
        assert!(fast
            .for_all_intersections(
                &Intersection::Line(nan),
                |_, _, _| ControlFlow::Continue(())
            )
            .is_err());
    }
}
