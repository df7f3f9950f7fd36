//! The partitioning loop of `RtWorldImportCreateWorld` (§2.3–§2.5): termination, partition
//! selection (the schemes of §2.8), overlap limits, side assignment, clipping and the
//! plane values leftValue/rightValue.

// Loops over the three axes index several per-axis arrays at once.
#![allow(clippy::needless_range_loop)]

use rayon::prelude::*;
use rw_core::types::{Rgba, V3d};

use super::assemble;
use super::params::Resolved;
use super::scheme::{
    balance, Axis, BuildSectorInfo, BuildStatus, ClipStatistics, CustomScheme, GuideNode,
    Partition, Selector,
};
use super::{
    Box3, BuildOptions, BuildReport, BuiltWorld, ImportError, ImportHooks, ImportWorld,
    ProgressCallback, ProgressMessage, Result, Scheme, VertSource, MAX_DEPTH, MAX_SECTOR_ELEMENTS,
    PLANE_EPSILON,
};

/// The fraction of the build box an empty-space cut must remove (RwDefault step 1).
pub(crate) const CULL_MIN_FRACTION: f64 = 0.15;
/// The most sectors a `world_sector_max_size` may ask for.
const MAX_SIZE_SECTORS: f64 = (1u64 << 22) as f64;
/// Nodes with more triangles than this score their candidates in parallel.
const PARALLEL_MIN: usize = 4096;
/// Nodes with more triangles than this score their split candidates on a sample this big.
const SCORE_SAMPLE: usize = 16384;
/// Bins of the gap histogram.
const GAP_BINS: usize = 1024;

/// A build triangle: three build vertex ids, the material and the import triangle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Tri {
    pub v: [u32; 3],
    pub mat: u32,
    pub src: u32,
    pub ud: Option<u32>,
}

/// The built tree before compression.
pub(crate) enum Node {
    Plane {
        axis: Axis,
        value: f32,
        lv: f32,
        rv: f32,
        left: Box<Node>,
        right: Box<Node>,
    },
    Leaf {
        tris: Vec<Tri>,
        cell: Box3,
    },
}

/// The build vertices: the import's, then the ones clipping made.
pub(crate) struct Verts {
    pub pos: Vec<[f32; 3]>,
    pub normal: Vec<[f32; 3]>,
    pub prelit: Vec<Rgba>,
    /// `sets` pairs per vertex.
    pub uv: Vec<[f32; 2]>,
    pub sets: usize,
    pub source: Vec<VertSource>,
    /// User data per vertex (R-WI-UD-1).
    pub user: Vec<Option<u32>>,
}

impl Verts {
    pub fn uv(&self, v: u32, set: usize) -> [f32; 2] {
        self.uv[v as usize * self.sets + set]
    }
}

/// Which side a polygon goes to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Side {
    Left,
    Right,
    Split,
}

/// Overlap limits of one plane (§2.4).
#[derive(Debug, Clone, Copy)]
enum Limits {
    /// `maxLeftValue`, `maxRightValue`.
    Normal { max_left: f64, max_right: f64 },
    /// Forced splits: every polygon whole, on its least-extent side (R-WI-T-3).
    Unlimited,
}

/// The next f32 towards −∞ (finite input).
fn step_down(f: f32) -> f32 {
    if f == 0.0 {
        -f32::from_bits(1)
    } else if f > 0.0 {
        f32::from_bits(f.to_bits() - 1)
    } else {
        f32::from_bits(f.to_bits() + 1)
    }
}

/// The next f32 towards +∞ (finite input).
fn step_up(f: f32) -> f32 {
    -step_down(-f)
}

/// `x` rounded down to f32 (outward rounding of low cut values, RwDefault step 1).
pub(crate) fn f32_round_down(x: f64) -> f32 {
    let f = x as f32;
    if f64::from(f) > x {
        step_down(f)
    } else {
        f
    }
}

/// `x` rounded up to f32 (outward rounding of high and gap cut values).
pub(crate) fn f32_round_up(x: f64) -> f32 {
    let f = x as f32;
    if f64::from(f) < x {
        step_up(f)
    } else {
        f
    }
}

/// A total-order key of a finite f32.
fn key(x: f32) -> u32 {
    let b = x.to_bits();
    if b & 0x8000_0000 != 0 {
        !b
    } else {
        b | 0x8000_0000
    }
}

/// Steps 2–3 of §2.1: the build vertices and triangles, zero-area culling and normals.
pub(crate) fn prepare(
    import: &ImportWorld,
    p: &Resolved,
    report: &mut BuildReport,
) -> (Verts, Vec<Tri>) {
    let sets = p.sets;
    let nv = import.vertices.len();
    let mut verts = Verts {
        pos: Vec::with_capacity(nv),
        normal: Vec::with_capacity(nv),
        prelit: Vec::with_capacity(nv),
        uv: Vec::with_capacity(nv * sets),
        sets,
        source: Vec::with_capacity(nv),
        user: Vec::with_capacity(nv),
    };
    for (i, v) in import.vertices.iter().enumerate() {
        verts.pos.push(v.position.to_array());
        verts.normal.push(v.normal.to_array());
        verts.prelit.push(v.prelit);
        for t in &v.tex_coords[..sets] {
            verts.uv.push([t.u, t.v]);
        }
        verts.source.push(VertSource::Import(i as u32));
        verts.user.push(v.user_data);
    }
    // Step 2: conditioning. No RtGCond pipeline exists here (R-IMP-2); cullZeroAreaPolygons
    // is handled here.
    let mut tris = Vec::with_capacity(import.triangles.len());
    for (i, t) in import.triangles.iter().enumerate() {
        let tri = Tri {
            v: t.vert_index.map(|k| k as u32),
            mat: t.mat_index as u32,
            src: i as u32,
            ud: t.user_data,
        };
        if p.cull_zero_area_polygons && cross(&verts.pos, &tri) == [0.0; 3] {
            report.culled_zero_area += 1;
            continue;
        }
        tris.push(tri);
    }
    // Step 3: normals.
    if p.calc_normals {
        calc_normals(&mut verts, &tris);
    }
    (verts, tris)
}

/// Runs the whole build: steps 2–7 of §2.1.
pub(crate) fn run(
    import: &ImportWorld,
    p: &Resolved,
    opts: BuildOptions<'_>,
) -> Result<BuiltWorld> {
    let BuildOptions {
        scheme,
        progress,
        hooks,
    } = opts;
    let mut report = BuildReport::default();
    let (verts, tris) = prepare(import, p, &mut report);
    // Step 4: world box (R-WI-BB-1/2).
    let mut world_box: Option<Box3> = None;
    for t in &tris {
        for &k in &t.v {
            let q = verts.pos[k as usize];
            match &mut world_box {
                None => world_box = Some(Box3 { inf: q, sup: q }),
                Some(b) => {
                    for a in 0..3 {
                        b.inf[a] = b.inf[a].min(q[a]);
                        b.sup[a] = b.sup[a].max(q[a]);
                    }
                }
            }
        }
    }
    if let Some(u) = &p.user_bbox {
        let u = Box3::from_bbox(u);
        world_box = Some(match world_box {
            None => u,
            Some(mut b) => {
                for a in 0..3 {
                    b.inf[a] = b.inf[a].min(u.inf[a]);
                    b.sup[a] = b.sup[a].max(u.sup[a]);
                }
                b
            }
        });
    }
    let world_box = world_box.ok_or(ImportError::EmptyImport)?;
    let size = f64::from(p.world_sector_max_size);
    let estimate: f64 = (0..3)
        .map(|a| (world_box.extent(a) / size).ceil().max(1.0))
        .product();
    if estimate > MAX_SIZE_SECTORS {
        return Err(ImportError::TooManySectors {
            size: p.world_sector_max_size,
            sectors: estimate,
            limit: MAX_SIZE_SECTORS,
        });
    }
    let has_alpha = import.materials.iter().map(|m| m.color.a < 255).collect();
    let total = tris.len();
    let mut b = Builder {
        g: Geo {
            v: verts,
            p,
            no_split: false,
            has_alpha,
            num_materials: import.materials.len(),
        },
        scheme: &scheme,
        progress,
        hooks,
        total,
        done: 0,
        split_budget: 3 * total + 65536,
        made: 0,
        report,
    };
    b.notify(ProgressMessage::BspBuildStart, 0.0)?;
    let guide = match &scheme {
        Scheme::Guided(g) => Some(&g.root),
        _ => None,
    };
    let root = b.build(tris, world_box, world_box, 0, guide)?;
    b.notify(ProgressMessage::BspBuildEnd, 100.0)?;
    b.notify(ProgressMessage::BspCompressStart, 0.0)?;
    let Builder {
        g: Geo { v, .. },
        mut report,
        progress,
        hooks,
        ..
    } = b;
    let (world, sources) = assemble::assemble(
        root,
        v,
        p,
        &import.materials,
        world_box,
        &mut report,
        progress,
        hooks,
    )?;
    Ok(BuiltWorld {
        world,
        report,
        sources,
    })
}

/// (v1 − v0) × (v2 − v0) in f64.
fn cross(pos: &[[f32; 3]], t: &Tri) -> [f64; 3] {
    let p = |k: u32| pos[k as usize].map(f64::from);
    let (a, b, c) = (p(t.v[0]), p(t.v[1]), p(t.v[2]));
    let e1 = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let e2 = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    [
        e1[1] * e2[2] - e1[2] * e2[1],
        e1[2] * e2[0] - e1[0] * e2[2],
        e1[0] * e2[1] - e1[1] * e2[0],
    ]
}

/// `calcNormals` (§1.4 DECISION): each used vertex's normal is the normalised sum of the
/// area-weighted face normals of its triangles (the cross products), in triangle order.
fn calc_normals(v: &mut Verts, tris: &[Tri]) {
    let mut acc = vec![[0.0f64; 3]; v.pos.len()];
    let mut used = vec![false; v.pos.len()];
    for t in tris {
        let c = cross(&v.pos, t);
        for &k in &t.v {
            let s = &mut acc[k as usize];
            for a in 0..3 {
                s[a] += c[a];
            }
            used[k as usize] = true;
        }
    }
    for (i, s) in acc.iter().enumerate() {
        if !used[i] {
            continue;
        }
        let len = (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt();
        v.normal[i] = if len > 0.0 {
            [
                (s[0] / len) as f32,
                (s[1] / len) as f32,
                (s[2] / len) as f32,
            ]
        } else {
            [0.0; 3]
        };
    }
}

/// Per-node precomputation: each triangle's extent on each axis.
struct Extents {
    min: [Vec<f32>; 3],
    max: [Vec<f32>; 3],
}

/// A scored candidate's statistics and resulting plane values.
#[derive(Debug, Clone, Copy)]
struct Scored {
    stats: ClipStatistics,
    lmax: Option<f32>,
    rmin: Option<f32>,
    /// Triangles each side would get (split pieces fan-triangulated).
    left_tris: usize,
    right_tris: usize,
}

/// The triangles of the two pieces of a triangle clipped at `v` on its axis coordinates.
fn piece_triangles(c: [f32; 3], v: f32) -> (usize, usize) {
    let below = c.iter().filter(|&&x| x < v).count();
    let above = c.iter().filter(|&&x| x > v).count();
    let on = 3 - below - above;
    let cross = below * above;
    (
        (below + on + cross).saturating_sub(2),
        (above + on + cross).saturating_sub(2),
    )
}

/// The geometry and parameters (shared by the parallel candidate scoring).
struct Geo<'a> {
    v: Verts,
    p: &'a Resolved,
    /// Set once clipping has made `split_budget` extra triangles: from then on every
    /// polygon stays whole (overlap unlimited), which bounds the output.
    no_split: bool,
    has_alpha: Vec<bool>,
    num_materials: usize,
}

struct Builder<'a, 'o> {
    g: Geo<'a>,
    scheme: &'a Scheme,
    progress: Option<ProgressCallback<'o>>,
    hooks: Option<&'o mut dyn ImportHooks>,
    total: usize,
    done: usize,
    /// Extra triangles clipping may make before splitting stops.
    split_budget: usize,
    made: usize,
    report: BuildReport,
}

impl Builder<'_, '_> {
    fn notify(&mut self, m: ProgressMessage, pct: f32) -> Result<()> {
        notify(&mut self.progress, m, pct)
    }

    /// `build(S, depth)` of §2.3.
    fn build(
        &mut self,
        tris: Vec<Tri>,
        b: Box3,
        strict: Box3,
        depth: usize,
        guide: Option<&GuideNode>,
    ) -> Result<Node> {
        let n = tris.len();
        let size_ok = (0..3).all(|a| b.extent(a) <= f64::from(self.g.p.world_sector_max_size));
        if n == 0 {
            // Empty build sectors are leaves unless the size limit forces a split (step 5),
            // or a guide says where to cut.
            if let Some(part) = guide.and_then(|g| g.partition) {
                self.check_guide(part, &strict)?;
                if depth < MAX_DEPTH {
                    return self.split_node(tris, b, strict, depth, part, None, guide);
                }
            }
            if !size_ok && depth < MAX_DEPTH {
                if let Some(part) = self.g.size_partition(&tris, &b, &strict) {
                    return self.split_node(tris, b, strict, depth, part, None, None);
                }
            }
            return self.leaf(tris, b, depth);
        }
        let info = self.g.info(&tris, &b);
        let hard_ok = n <= MAX_SECTOR_ELEMENTS && info.num_vertices <= MAX_SECTOR_ELEMENTS;
        if depth >= MAX_DEPTH {
            if !hard_ok {
                return Err(ImportError::TooDeep {
                    depth,
                    triangles: n,
                    vertices: info.num_vertices,
                });
            }
            return self.leaf(tris, b, depth);
        }
        let default_ok = hard_ok && n <= self.g.p.max_polys && size_ok;
        let status = BuildStatus { depth };
        let mut enforce_size = true;
        let choice = if let Some(g) = guide {
            match g.partition {
                Some(part) => {
                    self.check_guide(part, &strict)?;
                    return self.split_node(tris, b, strict, depth, part, None, guide);
                }
                None if self.g.p.terminator_check && !default_ok => {
                    self.g.rw_default(&tris, &info, &b, &strict, false)
                }
                None => None,
            }
        } else {
            match self.scheme {
                Scheme::RwDefault | Scheme::Guided(_) => {
                    self.g.rw_default(&tris, &info, &b, &strict, default_ok)
                }
                Scheme::Sah => self.g.sah(&tris, &info, &b, &strict, default_ok),
                Scheme::Median => {
                    if default_ok {
                        None
                    } else {
                        self.g.median(&tris, &info, &b, &strict)
                    }
                }
                Scheme::Custom(CustomScheme {
                    selector,
                    terminator,
                }) => {
                    let t = terminator.terminate(&info, &status);
                    enforce_size = self.g.p.terminator_check;
                    let stop = if self.g.p.terminator_check {
                        t && default_ok
                    } else {
                        t
                    };
                    if stop {
                        None
                    } else {
                        match selector {
                            Selector::RwDefault => {
                                self.g.rw_default(&tris, &info, &b, &strict, false)
                            }
                            Selector::Median => self.g.median(&tris, &info, &b, &strict),
                            Selector::Evaluate {
                                iterator,
                                evaluator,
                            } => {
                                let mut best: Option<(f64, Partition)> = None;
                                for part in iterator.candidates(&info, &status) {
                                    if !self.g.admissible(part, &strict) {
                                        continue;
                                    }
                                    let s = self.g.score(
                                        &tris,
                                        None,
                                        part,
                                        &b,
                                        self.g.limits(part, &b),
                                    );
                                    if !self.g.progresses(&s, n, part, &b) {
                                        continue;
                                    }
                                    let c = evaluator.evaluate(&info, &part, &s.stats);
                                    if best.is_none_or(|(bc, _)| c.total_cmp(&bc).is_lt()) {
                                        best = Some((c, part));
                                    }
                                }
                                best.map(|(_, part)| part)
                            }
                        }
                    }
                }
            }
        };
        if let Some(part) = choice {
            return self.split_node(tris, b, strict, depth, part, None, None);
        }
        if !hard_ok {
            self.report.forced_splits += 1;
            return self.forced_split(tris, &info, b, strict, depth);
        }
        if !size_ok && enforce_size {
            if let Some(part) = self.g.size_partition(&tris, &b, &strict) {
                return self.split_node(tris, b, strict, depth, part, None, None);
            }
        }
        self.leaf(tris, b, depth)
    }

    fn check_guide(&self, part: Partition, strict: &Box3) -> Result<()> {
        if self.g.admissible(part, strict) {
            Ok(())
        } else {
            Err(ImportError::InvalidGuide {
                axis: part.axis,
                value: part.value,
            })
        }
    }

    fn leaf(&mut self, tris: Vec<Tri>, cell: Box3, depth: usize) -> Result<Node> {
        self.done = (self.done + tris.len()).min(self.total);
        self.report.max_depth = self.report.max_depth.max(depth);
        let pct = if self.total == 0 {
            100.0
        } else {
            (self.done as f64 * 100.0 / self.total as f64) as f32
        };
        self.notify(ProgressMessage::BspBuildUpdate, pct)?;
        Ok(Node::Leaf { tris, cell })
    }

    /// R-WI-T-3: a forced split on the longest tight axis at the median centroid, every
    /// triangle whole; by index halves when that leaves a side empty.
    fn forced_split(
        &mut self,
        tris: Vec<Tri>,
        info: &BuildSectorInfo,
        b: Box3,
        strict: Box3,
        depth: usize,
    ) -> Result<Node> {
        let tight = info.tight.map(|t| Box3::from_bbox(&t)).unwrap_or(b);
        let mut a = 0;
        for k in 1..3 {
            if tight.extent(k) > tight.extent(a) {
                a = k;
            }
        }
        let centroid = |t: &Tri| -> f32 {
            let s: f64 =
                t.v.iter()
                    .map(|&k| f64::from(self.g.v.pos[k as usize][a]))
                    .sum();
            (s / 3.0) as f32
        };
        let mut keys: Vec<u32> = tris.iter().map(|t| key(centroid(t))).collect();
        let mid = keys.len() / 2;
        let (_, m, _) = keys.select_nth_unstable(mid);
        let m = *m;
        let median = tris
            .iter()
            .map(centroid)
            .find(|&c| key(c) == m)
            .unwrap_or(tight.inf[a]);
        let value = median.clamp(strict.inf[a], strict.sup[a]);
        let part = Partition {
            axis: Axis::from_index(a),
            value,
        };
        let s = self.g.score(&tris, None, part, &b, Limits::Unlimited);
        let halves = s.stats.num_actual_left == 0 || s.stats.num_actual_right == 0;
        self.split_node(tris, b, strict, depth, part, Some(halves), None)
    }

    /// Assigns (and clips) the polygons for `part`, sets leftValue/rightValue (R-WI-A-5) and
    /// the child build boxes (R-WI-BOX-1), and builds the children, left first.
    /// `forced`: `None` for a normal plane, `Some(by_halves)` for a forced split.
    #[allow(clippy::too_many_arguments)]
    fn split_node(
        &mut self,
        tris: Vec<Tri>,
        b: Box3,
        strict: Box3,
        depth: usize,
        part: Partition,
        forced: Option<bool>,
        guide: Option<&GuideNode>,
    ) -> Result<Node> {
        let a = part.axis.index();
        let lim = match forced {
            Some(_) => Limits::Unlimited,
            None => self.g.limits(part, &b),
        };
        let n = tris.len();
        let mut left = Vec::new();
        let mut right = Vec::new();
        for (i, t) in tris.into_iter().enumerate() {
            if forced == Some(true) {
                if i < n / 2 {
                    left.push(t);
                } else {
                    right.push(t);
                }
                continue;
            }
            let c = t.v.map(|k| self.g.v.pos[k as usize][a]);
            let (min, max) = (c[0].min(c[1]).min(c[2]), c[0].max(c[1]).max(c[2]));
            match self.g.side(&t, min, max, part, lim).0 {
                Side::Left => left.push(t),
                Side::Right => right.push(t),
                Side::Split => self.clip(t, part, &mut left, &mut right),
            }
        }
        let coord = |v: &Verts, t: &Tri| t.v.map(|k| v.pos[k as usize][a]);
        let lmax = left
            .iter()
            .flat_map(|t| coord(&self.g.v, t))
            .fold(None, |m: Option<f32>, x| Some(m.map_or(x, |m| m.max(x))));
        let rmin = right
            .iter()
            .flat_map(|t| coord(&self.g.v, t))
            .fold(None, |m: Option<f32>, x| Some(m.map_or(x, |m| m.min(x))));
        let lv = lmax.map_or(part.value, |x| x.max(part.value));
        let rv = rmin.map_or(part.value, |x| x.min(part.value));
        let mut lb = b;
        lb.sup[a] = lv;
        let mut rb = b;
        rb.inf[a] = rv;
        let mut ls = strict;
        ls.sup[a] = part.value;
        let mut rs = strict;
        rs.inf[a] = part.value;
        let (gl, gr) = match guide {
            Some(g) => (g.left.as_deref(), g.right.as_deref()),
            None => (None, None),
        };
        let l = self.build(left, lb, ls, depth + 1, gl)?;
        let r = self.build(right, rb, rs, depth + 1, gr)?;
        Ok(Node::Plane {
            axis: part.axis,
            value: part.value,
            lv,
            rv,
            left: Box::new(l),
            right: Box::new(r),
        })
    }

    /// R-WI-A-4: clips a triangle at the plane; each piece is fan-triangulated from its first
    /// vertex and keeps the material, winding and source.
    fn clip(&mut self, t: Tri, part: Partition, left: &mut Vec<Tri>, right: &mut Vec<Tri>) {
        let a = part.axis.index();
        let v = part.value;
        let mut lp: Vec<u32> = Vec::with_capacity(4);
        let mut rp: Vec<u32> = Vec::with_capacity(4);
        for i in 0..3 {
            let (p, q) = (t.v[i], t.v[(i + 1) % 3]);
            let (cp, cq) = (self.g.v.pos[p as usize][a], self.g.v.pos[q as usize][a]);
            if cp <= v {
                lp.push(p);
            }
            if cp >= v {
                rp.push(p);
            }
            if (cp < v && cq > v) || (cp > v && cq < v) {
                let x = self.interp(p, q, part);
                lp.push(x);
                rp.push(x);
            }
        }
        self.report.split_polygons += 1;
        self.made += (lp.len() - 2) + (rp.len() - 2) - 1;
        if self.made >= self.split_budget && !self.g.no_split {
            self.g.no_split = true;
            self.report.split_budget_exhausted = true;
        }
        for (poly, out) in [(lp, left), (rp, right)] {
            let ud = match self.hooks.as_deref_mut() {
                Some(h) => h.split(t.ud),
                None => t.ud,
            };
            for k in 1..poly.len().saturating_sub(1) {
                out.push(Tri {
                    v: [poly[0], poly[k], poly[k + 1]],
                    mat: t.mat,
                    src: t.src,
                    ud,
                });
            }
        }
    }

    /// A clip-made vertex on edge p → q at the plane: every attribute interpolated linearly
    /// (normal renormalised, colour rounded), the axis coordinate set exactly to the value.
    fn interp(&mut self, p: u32, q: u32, part: Partition) -> u32 {
        let a = part.axis.index();
        let (pp, pq) = (self.g.v.pos[p as usize], self.g.v.pos[q as usize]);
        let t = (f64::from(part.value) - f64::from(pp[a])) / (f64::from(pq[a]) - f64::from(pp[a]));
        let lerp = |x: f32, y: f32| (f64::from(x) + t * (f64::from(y) - f64::from(x))) as f32;
        let mut pos = [0.0f32; 3];
        for k in 0..3 {
            pos[k] = lerp(pp[k], pq[k]);
        }
        pos[a] = part.value;
        let (np, nq) = (self.g.v.normal[p as usize], self.g.v.normal[q as usize]);
        let n = V3d::new(lerp(np[0], nq[0]), lerp(np[1], nq[1]), lerp(np[2], nq[2]))
            .normalize_or_zero();
        let (cp, cq) = (self.g.v.prelit[p as usize], self.g.v.prelit[q as usize]);
        let lc = |x: u8, y: u8| {
            (f64::from(x) + t * (f64::from(y) - f64::from(x)))
                .round()
                .clamp(0.0, 255.0) as u8
        };
        let col = Rgba::new(
            lc(cp.r, cq.r),
            lc(cp.g, cq.g),
            lc(cp.b, cq.b),
            lc(cp.a, cq.a),
        );
        let id = self.g.v.pos.len() as u32;
        self.g.v.pos.push(pos);
        self.g.v.normal.push(n.to_array());
        self.g.v.prelit.push(col);
        for s in 0..self.g.v.sets {
            let (up, uq) = (self.g.v.uv(p, s), self.g.v.uv(q, s));
            self.g.v.uv.push([lerp(up[0], uq[0]), lerp(up[1], uq[1])]);
        }
        self.g.v.source.push(VertSource::Interp {
            a: p,
            b: q,
            t: t as f32,
        });
        let (ua, ub) = (self.g.v.user[p as usize], self.g.v.user[q as usize]);
        let ud = match self.hooks.as_deref_mut() {
            Some(h) => h.interp(ua, ub, t as f32),
            None => None,
        };
        self.g.v.user.push(ud);
        self.report.interpolated_vertices += 1;
        id
    }
}

/// Scores the candidates (in parallel for nodes above `PARALLEL_MIN` triangles) and ranks
/// the scored ones by the total order (cost, axis, value).
fn rank(
    cands: &[Partition],
    n: usize,
    eval: impl Fn(&Partition) -> Option<f64> + Sync,
) -> Vec<(f64, Partition)> {
    let costs: Vec<Option<f64>> = if n > PARALLEL_MIN {
        cands.par_iter().map(&eval).collect()
    } else {
        cands.iter().map(&eval).collect()
    };
    let mut ranked: Vec<(f64, Partition)> = cands
        .iter()
        .zip(costs)
        .filter_map(|(p, c)| c.map(|c| (c, *p)))
        .collect();
    ranked.sort_by(|(ca, pa), (cb, pb)| {
        ca.total_cmp(cb)
            .then(pa.axis.cmp(&pb.axis))
            .then(pa.value.total_cmp(&pb.value))
    });
    ranked
}

/// Sends a progress message; a false answer aborts (R-WI-PR-1).
pub(crate) fn notify(
    progress: &mut Option<ProgressCallback<'_>>,
    m: ProgressMessage,
    pct: f32,
) -> Result<()> {
    if let Some(cb) = progress {
        if !cb(m, pct) {
            return Err(ImportError::Aborted);
        }
    }
    Ok(())
}

/// The widest empty interval, at least `min_width` wide, between clusters of the
/// projected extents `[min, max]` inside `[lo, hi]`: `(lower cluster max, width)`; the lowest
/// wins ties. O(n): a coverage histogram of `GAP_BINS` bins finds the regions no extent
/// touches (any qualifying gap spans many whole bins), then one exact pass per region.
fn widest_gap(min: &[f32], max: &[f32], lo: f32, hi: f32, min_width: f64) -> Option<(f32, f64)> {
    let (l, h) = (f64::from(lo), f64::from(hi));
    let ext = h - l;
    if min.len() < 2 || ext <= 0.0 || min_width > ext {
        return None;
    }
    let w = ext / GAP_BINS as f64;
    let inv = 1.0 / w;
    let bin = |x: f32| (((f64::from(x) - l) * inv).max(0.0) as usize).min(GAP_BINS - 1);
    let mut diff = vec![0i64; GAP_BINS + 1];
    for (&a, &b) in min.iter().zip(max) {
        diff[bin(a)] += 1;
        diff[bin(b) + 1] -= 1;
    }
    let mut best: Option<(f32, f64)> = None;
    let mut cover = 0i64;
    let mut run_start: Option<usize> = None;
    for (i, d) in diff.iter().enumerate().take(GAP_BINS + 1) {
        if i < GAP_BINS {
            cover += d;
        }
        let empty = i < GAP_BINS && cover == 0;
        match (empty, run_start) {
            (true, None) => run_start = Some(i),
            (false, Some(s0)) => {
                run_start = None;
                if (i - s0 + 2) as f64 * w < min_width || i - s0 < 3 {
                    continue;
                }
                // Exact: every extent lies wholly below or above the run's middle.
                let mid = l + (s0 + i) as f64 / 2.0 * w;
                let mut below: Option<f32> = None;
                let mut above: Option<f32> = None;
                let mut crossed = false;
                for (&a, &b) in min.iter().zip(max) {
                    if f64::from(b) < mid {
                        below = Some(below.map_or(b, |x| x.max(b)));
                    } else if f64::from(a) > mid {
                        above = Some(above.map_or(a, |x| x.min(a)));
                    } else {
                        crossed = true;
                        break;
                    }
                }
                if let (false, Some(lm), Some(um)) = (crossed, below, above) {
                    let width = f64::from(um) - f64::from(lm);
                    if width >= min_width && best.is_none_or(|(_, bw)| width > bw) {
                        best = Some((lm, width));
                    }
                }
            }
            _ => {}
        }
    }
    best
}

impl Geo<'_> {
    /// A plane must lie in the node's strict cell, so the strict cells tile the world box
    /// (R-WI-W-2).
    fn admissible(&self, part: Partition, strict: &Box3) -> bool {
        let a = part.axis.index();
        part.value.is_finite() && part.value >= strict.inf[a] && part.value <= strict.sup[a]
    }

    /// `RtWorldImportBuildSector` as the callbacks see it.
    fn info(&self, tris: &[Tri], b: &Box3) -> BuildSectorInfo {
        let mut t = Box3 {
            inf: [f32::INFINITY; 3],
            sup: [f32::NEG_INFINITY; 3],
        };
        for tri in tris {
            for &k in &tri.v {
                let q = self.v.pos[k as usize];
                for a in 0..3 {
                    t.inf[a] = t.inf[a].min(q[a]);
                    t.sup[a] = t.sup[a].max(q[a]);
                }
            }
        }
        // Counted exactly only where it decides the hard limit (more triangles than 65535
        // break it anyway).
        let num_vertices =
            if 3 * tris.len() <= MAX_SECTOR_ELEMENTS || tris.len() > MAX_SECTOR_ELEMENTS {
                3 * tris.len()
            } else {
                let mut ids: Vec<u32> = tris.iter().flat_map(|t| t.v).collect();
                ids.par_sort_unstable();
                ids.dedup();
                ids.len()
            };
        BuildSectorInfo {
            bbox: b.to_bbox(),
            tight: (!tris.is_empty()).then(|| t.to_bbox()),
            num_polygons: tris.len(),
            num_vertices,
        }
    }

    fn extents(&self, tris: &[Tri]) -> Extents {
        let mut e = Extents {
            min: [vec![], vec![], vec![]],
            max: [vec![], vec![], vec![]],
        };
        for a in 0..3 {
            e.min[a] = Vec::with_capacity(tris.len());
            e.max[a] = Vec::with_capacity(tris.len());
        }
        for t in tris {
            let p = t.v.map(|k| self.v.pos[k as usize]);
            for a in 0..3 {
                e.min[a].push(p[0][a].min(p[1][a]).min(p[2][a]));
                e.max[a].push(p[0][a].max(p[1][a]).max(p[2][a]));
            }
        }
        e
    }

    /// §2.4: the overlap limits of a plane in build box `b`.
    fn limits(&self, part: Partition, b: &Box3) -> Limits {
        if self.no_split {
            return Limits::Unlimited;
        }
        let a = part.axis.index();
        let v = f64::from(part.value);
        let m = f64::from(self.p.max_overlap_percent);
        Limits::Normal {
            max_left: v + (f64::from(b.sup[a]) - v) * m,
            max_right: v - (v - f64::from(b.inf[a])) * m,
        }
    }

    /// R-WI-A-1..3: the side of a triangle with extent `[min, max]` on the plane's axis.
    fn side(&self, t: &Tri, min: f32, max: f32, part: Partition, lim: Limits) -> (Side, bool) {
        let v = f64::from(part.value);
        let (min, max) = (f64::from(min), f64::from(max));
        let below = min < v - PLANE_EPSILON;
        let above = max > v + PLANE_EPSILON;
        if !below && !above {
            let n = cross(&self.v.pos, t)[part.axis.index()];
            return (if n < 0.0 { Side::Left } else { Side::Right }, false);
        }
        if !above {
            return (Side::Left, false);
        }
        if !below {
            return (Side::Right, false);
        }
        let pref_left = max - v < v - min;
        match lim {
            Limits::Unlimited => (if pref_left { Side::Left } else { Side::Right }, true),
            Limits::Normal {
                max_left,
                max_right,
            } => {
                if self.p.no_alpha_in_overlap
                    && self.has_alpha.get(t.mat as usize).copied().unwrap_or(false)
                {
                    return (Side::Split, true);
                }
                let left_ok = max <= max_left;
                let right_ok = min >= max_right;
                let side = match (pref_left, left_ok, right_ok) {
                    (true, true, _) => Side::Left,
                    (false, _, true) => Side::Right,
                    (true, false, true) => Side::Right,
                    (false, true, false) => Side::Left,
                    _ => Side::Split,
                };
                (side, true)
            }
        }
    }

    /// `RtWorldImportSetPartitionStatistics`: the statistics of a candidate, and Lmax/Rmin
    /// (the split pieces reach exactly the plane).
    fn score(
        &self,
        tris: &[Tri],
        ext: Option<&Extents>,
        part: Partition,
        b: &Box3,
        lim: Limits,
    ) -> Scored {
        let a = part.axis.index();
        let mut st = ClipStatistics::default();
        let mut mats = vec![0u8; self.num_materials];
        let mut lmax: Option<f32> = None;
        let mut rmin: Option<f32> = None;
        let (mut left_tris, mut right_tris) = (0usize, 0usize);
        let vlo = f64::from(part.value) - PLANE_EPSILON;
        let vhi = f64::from(part.value) + PLANE_EPSILON;
        for (i, t) in tris.iter().enumerate() {
            let (min, max) = match ext {
                Some(e) => (e.min[a][i], e.max[a][i]),
                None => {
                    let c = t.v.map(|k| self.v.pos[k as usize][a]);
                    (c[0].min(c[1]).min(c[2]), c[0].max(c[1]).max(c[2]))
                }
            };
            // Fast paths (the same rules as `side`): wholly below with nothing above, or
            // wholly above with nothing below.
            let (fmin, fmax) = (f64::from(min), f64::from(max));
            if fmax <= vhi && fmin < vlo {
                st.num_potential_left += 1;
                st.num_actual_left += 1;
                left_tris += 1;
                lmax = Some(lmax.map_or(max, |x| x.max(max)));
                mats[t.mat as usize] |= 1;
                continue;
            }
            if fmin >= vlo && fmax > vhi {
                st.num_potential_right += 1;
                st.num_actual_right += 1;
                right_tris += 1;
                rmin = Some(rmin.map_or(min, |x| x.min(min)));
                mats[t.mat as usize] |= 2;
                continue;
            }
            let (side, straddles) = self.side(t, min, max, part, lim);
            if straddles {
                st.num_potential_split += 1;
            } else if side == Side::Left {
                st.num_potential_left += 1;
            } else {
                st.num_potential_right += 1;
            }
            let m = &mut mats[t.mat as usize];
            match side {
                Side::Left => {
                    st.num_actual_left += 1;
                    left_tris += 1;
                    lmax = Some(lmax.map_or(max, |x| x.max(max)));
                    *m |= 1;
                }
                Side::Right => {
                    st.num_actual_right += 1;
                    right_tris += 1;
                    rmin = Some(rmin.map_or(min, |x| x.min(min)));
                    *m |= 2;
                }
                Side::Split => {
                    st.num_actual_split += 1;
                    st.num_actual_left += 1;
                    st.num_actual_right += 1;
                    let c = t.v.map(|k| self.v.pos[k as usize][a]);
                    let (l, r) = piece_triangles(c, part.value);
                    left_tris += l;
                    right_tris += r;
                    lmax = Some(lmax.map_or(part.value, |x| x.max(part.value)));
                    rmin = Some(rmin.map_or(part.value, |x| x.min(part.value)));
                    *m |= 3;
                }
            }
        }
        for &m in &mats {
            st.num_material_left += usize::from(m & 1 != 0);
            st.num_material_right += usize::from(m & 2 != 0);
            st.num_material_splits += usize::from(m == 3);
            st.num_material_sector += usize::from(m != 0);
        }
        let v = f64::from(part.value);
        let lv = f64::from(lmax.map_or(part.value, |x| x.max(part.value)));
        let rv = f64::from(rmin.map_or(part.value, |x| x.min(part.value)));
        let up = f64::from(b.sup[a]) - v;
        let dn = v - f64::from(b.inf[a]);
        st.overlap_left = if up > 0.0 { (lv - v) / up } else { 0.0 };
        st.overlap_right = if dn > 0.0 { (v - rv) / dn } else { 0.0 };
        Scored {
            stats: st,
            lmax,
            rmin,
            left_tris,
            right_tris,
        }
    }

    /// Whether a candidate makes progress: both sides get fewer triangles than the sector
    /// (split pieces counted after triangulation), or one side is empty and the other's
    /// build box shrinks.
    fn progresses(&self, s: &Scored, n: usize, part: Partition, b: &Box3) -> bool {
        let (l, r) = (s.left_tris, s.right_tris);
        let a = part.axis.index();
        if l > 0 && r > 0 {
            return l < n && r < n;
        }
        if l == 0 && r == 0 {
            return false;
        }
        if r == 0 {
            let lv = s.lmax.map_or(part.value, |x| x.max(part.value));
            lv < b.sup[a]
        } else {
            let rv = s.rmin.map_or(part.value, |x| x.min(part.value));
            rv > b.inf[a]
        }
    }

    /// `Scheme::RwDefault` selection (§2.8): empty-space cuts first, then K snapped targets
    /// per axis scored by the RwDefault cost. `may_stop`: the R-WI-T-1 criteria hold, so
    /// only a cut makes the sector continue.
    fn rw_default(
        &self,
        tris: &[Tri],
        info: &BuildSectorInfo,
        b: &Box3,
        strict: &Box3,
        may_stop: bool,
    ) -> Option<Partition> {
        let n = tris.len();
        let tight = Box3::from_bbox(&info.tight?);
        let ext = self.extents(tris);
        // 1. Empty-space cuts: (f, axis, side 0 low / 1 high / 2 gap, value).
        let mut cuts: Vec<(f64, usize, u8, f32)> = Vec::new();
        for a in 0..3 {
            let e = b.extent(a);
            if e <= 0.0 {
                continue;
            }
            let lo = (f64::from(tight.inf[a]) - f64::from(b.inf[a])) / e;
            cuts.push((
                lo,
                a,
                0,
                f32_round_down(f64::from(tight.inf[a]) - PLANE_EPSILON),
            ));
            let hi = (f64::from(b.sup[a]) - f64::from(tight.sup[a])) / e;
            cuts.push((
                hi,
                a,
                1,
                f32_round_up(f64::from(tight.sup[a]) + PLANE_EPSILON),
            ));
            let min_width = CULL_MIN_FRACTION * e;
            if let Some((lower_max, width)) = widest_gap(
                &ext.min[a],
                &ext.max[a],
                tight.inf[a],
                tight.sup[a],
                min_width,
            ) {
                cuts.push((
                    width / e,
                    a,
                    2,
                    f32_round_up(f64::from(lower_max) + PLANE_EPSILON),
                ));
            }
        }
        cuts.retain(|c| c.0 >= CULL_MIN_FRACTION);
        cuts.sort_by(|x, y| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1)).then(x.2.cmp(&y.2)));
        for &(_, a, _, value) in &cuts {
            let part = Partition {
                axis: Axis::from_index(a),
                value,
            };
            if !(value > b.inf[a] && value < b.sup[a] && self.admissible(part, strict)) {
                continue;
            }
            let s = self.score(tris, Some(&ext), part, b, self.limits(part, b));
            if self.progresses(&s, n, part, b) {
                return Some(part);
            }
        }
        if may_stop {
            return None;
        }
        // 3. (Prepared first, used by 2 and 3.) Score in parallel for big nodes; the reduction is in candidate order. Nodes
        // above SCORE_SAMPLE triangles score on a sample chosen by a hash of each triangle's
        // positions (so it does not depend on input order); the winner is then the best
        // sampled candidate whose exact statistics make progress.
        let sample = self.sample(tris);
        let (stris, sext) = match &sample {
            Some((t, e)) => (&t[..], e),
            None => (tris, &ext),
        };
        // 2. Split candidates: K targets per axis snapped to vertex coordinates.
        let k = self.p.max_closest_check as usize;
        let mut cands: Vec<Partition> = Vec::new();
        for a in 0..3 {
            // (Big nodes snap to the sample's vertex coordinates.)
            let mut vals = self.snapped_targets(stris, a, tight.inf[a], tight.sup[a], k);
            vals.retain(|&x| x != tight.inf[a] && x != tight.sup[a]);
            vals.sort_by(|x, y| x.total_cmp(y));
            vals.dedup();
            for value in vals {
                let part = Partition {
                    axis: Axis::from_index(a),
                    value,
                };
                if self.admissible(part, strict) {
                    cands.push(part);
                }
            }
        }
        let sn = stris.len();
        let cost = |s: &Scored, n: usize| -> f64 {
            let st = &s.stats;
            balance(st.num_actual_left, st.num_actual_right)
                + st.num_actual_split as f64 / n.max(1) as f64
                + 0.5 * st.num_material_splits as f64 / st.num_material_sector.max(1) as f64
                + 0.25 * (st.overlap_left + st.overlap_right) / 2.0
        };
        let eval = |part: &Partition| -> Option<f64> {
            let s = self.score(stris, Some(sext), *part, b, self.limits(*part, b));
            if sample.is_none() && !self.progresses(&s, n, *part, b) {
                return None;
            }
            Some(cost(&s, sn))
        };
        let ranked = rank(&cands, n, eval);
        self.first_progressing(ranked, sample.is_some(), tris, &ext, b)
    }

    /// Nodes above `SCORE_SAMPLE` triangles: the triangles whose position hash is ≡ 0 mod
    /// ⌈n / SCORE_SAMPLE⌉ (independent of input order), with their extents.
    fn sample(&self, tris: &[Tri]) -> Option<(Vec<Tri>, Extents)> {
        let n = tris.len();
        (n > SCORE_SAMPLE).then(|| {
            let k = n.div_ceil(SCORE_SAMPLE) as u64;
            let st: Vec<Tri> = tris
                .iter()
                .filter(|t| self.tri_hash(t).is_multiple_of(k))
                .copied()
                .collect();
            let se = self.extents(&st);
            (st, se)
        })
    }

    /// The best ranked candidate; when it was scored on a sample, the best whose exact
    /// statistics make progress.
    fn first_progressing(
        &self,
        ranked: Vec<(f64, Partition)>,
        sampled: bool,
        tris: &[Tri],
        ext: &Extents,
        b: &Box3,
    ) -> Option<Partition> {
        let n = tris.len();
        ranked.into_iter().map(|(_, p)| p).find(|p| {
            !sampled || {
                let s = self.score(tris, Some(ext), *p, b, self.limits(*p, b));
                self.progresses(&s, n, *p, b)
            }
        })
    }

    /// A hash of a triangle's vertex positions (order-independent sampling).
    fn tri_hash(&self, t: &Tri) -> u64 {
        let mut h = 0xCBF2_9CE4_8422_2325u64;
        for &k in &t.v {
            for c in self.v.pos[k as usize] {
                h = (h ^ u64::from(c.to_bits())).wrapping_mul(0x0000_0100_0000_01B3);
            }
        }
        h ^ (h >> 29)
    }

    /// `Scheme::Sah` (§6): surface-area cost on the cells, C(split) = C_trav +
    /// Σ SA(cell_c)/SA(cell) · (C_sector + n_c·C_tri) + w_mat · (materials on both sides),
    /// over the empty-space cuts, the widest gap per axis and 31 binned centroid boundaries
    /// per axis snapped to vertex coordinates. A leaf when C_sector + n·C_tri is no more than
    /// the best split and the R-WI-T-1 limits hold (`may_stop`).
    fn sah(
        &self,
        tris: &[Tri],
        info: &BuildSectorInfo,
        b: &Box3,
        strict: &Box3,
        may_stop: bool,
    ) -> Option<Partition> {
        const C_TRAV: f64 = 1.0;
        const C_TRI: f64 = 1.0;
        const C_SECTOR: f64 = 64.0;
        const W_MAT: f64 = 8.0;
        let n = tris.len();
        let tight = Box3::from_bbox(&info.tight?);
        let ext = self.extents(tris);
        let sample = self.sample(tris);
        let (stris, sext) = match &sample {
            Some((t, e)) => (&t[..], e),
            None => (tris, &ext),
        };
        let scale = n as f64 / stris.len().max(1) as f64;
        let mut cands: Vec<Partition> = Vec::new();
        for a in 0..3 {
            let e = b.extent(a);
            if e <= 0.0 {
                continue;
            }
            let axis = Axis::from_index(a);
            cands.push(Partition {
                axis,
                value: f32_round_down(f64::from(tight.inf[a]) - PLANE_EPSILON),
            });
            cands.push(Partition {
                axis,
                value: f32_round_up(f64::from(tight.sup[a]) + PLANE_EPSILON),
            });
            if let Some((lower_max, _)) = widest_gap(
                &ext.min[a],
                &ext.max[a],
                tight.inf[a],
                tight.sup[a],
                0.01 * e,
            ) {
                cands.push(Partition {
                    axis,
                    value: f32_round_up(f64::from(lower_max) + PLANE_EPSILON),
                });
            }
            let (mut cmin, mut cmax) = (f32::INFINITY, f32::NEG_INFINITY);
            for t in stris {
                let c: f64 =
                    t.v.iter()
                        .map(|&k| f64::from(self.v.pos[k as usize][a]))
                        .sum();
                let c = (c / 3.0) as f32;
                cmin = cmin.min(c);
                cmax = cmax.max(c);
            }
            if cmax > cmin {
                for value in self.snapped_targets(stris, a, cmin, cmax, 31) {
                    cands.push(Partition { axis, value });
                }
            }
        }
        cands.retain(|p| {
            let a = p.axis.index();
            p.value > b.inf[a] && p.value < b.sup[a] && self.admissible(*p, strict)
        });
        cands.sort_by(|x, y| x.axis.cmp(&y.axis).then(x.value.total_cmp(&y.value)));
        cands.dedup();
        let sa = |bx: &Box3| -> f64 {
            let (dx, dy, dz) = (bx.extent(0), bx.extent(1), bx.extent(2));
            2.0 * (dx * dy + dy * dz + dz * dx)
        };
        let sp = sa(b);
        let eval = |part: &Partition| -> Option<f64> {
            let s = self.score(stris, Some(sext), *part, b, self.limits(*part, b));
            if sample.is_none() && !self.progresses(&s, n, *part, b) {
                return None;
            }
            let a = part.axis.index();
            let mut lb = *b;
            lb.sup[a] = s.lmax.map_or(part.value, |x| x.max(part.value));
            let mut rb = *b;
            rb.inf[a] = s.rmin.map_or(part.value, |x| x.min(part.value));
            let (fl, fr) = if sp > 0.0 {
                (sa(&lb) / sp, sa(&rb) / sp)
            } else {
                (1.0, 1.0)
            };
            let (nl, nr) = (s.left_tris as f64 * scale, s.right_tris as f64 * scale);
            let leaf = |k: f64| if k > 0.0 { C_SECTOR + k * C_TRI } else { 0.0 };
            Some(
                C_TRAV + fl * leaf(nl) + fr * leaf(nr) + W_MAT * s.stats.num_material_splits as f64,
            )
        };
        let ranked = rank(&cands, n, eval);
        let leaf_cost = C_SECTOR + n as f64 * C_TRI;
        if may_stop && ranked.first().is_none_or(|(c, _)| leaf_cost <= *c) {
            return None;
        }
        self.first_progressing(ranked, sample.is_some(), tris, &ext, b)
    }

    /// RwDefault step 2: targets `inf + i/(K+1)·extent`, i = 1..K, each snapped to the
    /// nearest vertex coordinate on the axis (ties to the lower one).
    fn snapped_targets(&self, tris: &[Tri], a: usize, inf: f32, sup: f32, k: usize) -> Vec<f32> {
        let (lo, hi) = (f64::from(inf), f64::from(sup));
        let ext = hi - lo;
        if ext <= 0.0 {
            return Vec::new();
        }
        let step = ext / (k + 1) as f64;
        let inv = 1.0 / step;
        let target = |i: usize| lo + i as f64 * step;
        // Bucket j holds coordinates in [target(j), target(j+1)); min and max per bucket.
        let mut bmin = vec![f32::INFINITY; k + 1];
        let mut bmax = vec![f32::NEG_INFINITY; k + 1];
        for t in tris {
            for &q in &t.v {
                let c = self.v.pos[q as usize][a];
                // `as usize` truncates, which is floor for the non-negative values left.
                let j = (((f64::from(c) - lo) * inv).max(0.0) as usize).min(k);
                bmin[j] = bmin[j].min(c);
                bmax[j] = bmax[j].max(c);
            }
        }
        let mut out = Vec::with_capacity(k);
        for i in 1..=k {
            let t = target(i);
            let below = (0..i).rev().find(|&j| bmax[j].is_finite()).map(|j| bmax[j]);
            let above = (i..=k).find(|&j| bmin[j].is_finite()).map(|j| bmin[j]);
            let pick = match (below, above) {
                (Some(x), Some(y)) => {
                    if (t - f64::from(x)) <= (f64::from(y) - t) {
                        x
                    } else {
                        y
                    }
                }
                (Some(x), None) => x,
                (None, Some(y)) => y,
                (None, None) => continue,
            };
            out.push(pick);
        }
        out
    }

    /// `Scheme::Median`: the longest axis of the tight box at the median vertex coordinate
    /// (other axes, longest first, when that makes no progress).
    fn median(
        &self,
        tris: &[Tri],
        info: &BuildSectorInfo,
        b: &Box3,
        strict: &Box3,
    ) -> Option<Partition> {
        let tight = Box3::from_bbox(&info.tight?);
        let mut axes = [0usize, 1, 2];
        axes.sort_by(|&x, &y| tight.extent(y).total_cmp(&tight.extent(x)).then(x.cmp(&y)));
        for a in axes {
            if tight.extent(a) <= 0.0 {
                continue;
            }
            let mut c: Vec<u32> = tris
                .iter()
                .flat_map(|t| t.v.map(|k| key(self.v.pos[k as usize][a])))
                .collect();
            let mid = c.len() / 2;
            let (_, m, _) = c.select_nth_unstable(mid);
            let value = tris
                .iter()
                .flat_map(|t| t.v.map(|k| self.v.pos[k as usize][a]))
                .find(|&x| key(x) == *m)?;
            let part = Partition {
                axis: Axis::from_index(a),
                value,
            };
            if !self.admissible(part, strict) {
                continue;
            }
            let s = self.score(tris, None, part, b, self.limits(part, b));
            if self.progresses(&s, tris.len(), part, b) {
                return Some(part);
            }
        }
        None
    }

    /// RwDefault step 5 / the size limit: the midpoint of the longest axis of the build box
    /// that exceeds `world_sector_max_size`, kept inside the strict cell.
    fn size_partition(&self, tris: &[Tri], b: &Box3, strict: &Box3) -> Option<Partition> {
        let size = f64::from(self.p.world_sector_max_size);
        let mut axes = [0usize, 1, 2];
        axes.sort_by(|&x, &y| b.extent(y).total_cmp(&b.extent(x)).then(x.cmp(&y)));
        for a in axes {
            if b.extent(a) <= size {
                continue;
            }
            let mid = ((f64::from(b.inf[a]) + f64::from(b.sup[a])) / 2.0) as f32;
            let value = mid.clamp(strict.inf[a], strict.sup[a]);
            let part = Partition {
                axis: Axis::from_index(a),
                value,
            };
            let s = self.score(tris, None, part, b, self.limits(part, b));
            let lv = s.lmax.map_or(value, |x| x.max(value));
            let rv = s.rmin.map_or(value, |x| x.min(value));
            if lv < b.sup[a] && rv > b.inf[a] {
                return Some(part);
            }
        }
        None
    }
}
