//! RpCollision (User Guide Volume II, ch. 27; spec ch27-29 §1, §2.1, §3.1–3.11, §3.13, §4.2–4.3).
//!
//! * Collision data: a [`tree::CollTree`] per world sector and per geometry, built with
//!   [`world_build_data`] / [`geometry_build_data`], streamed as plugin chunk 0x11D once
//!   [`attach`] (`RpCollisionPluginAttach`) registered the codecs.
//! * Queries ([`query`]): world triangles (`RpCollisionWorldForAllIntersections`), world
//!   sectors, atomics by bounding sphere, geometry triangles in object space and atomic
//!   triangles from a world-space primitive. Each takes an [`Intersection`] and a callback;
//!   returning `ControlFlow::Break` from the callback stops the query (R-CB-1).
//!
//! Distances passed to callbacks follow §3.2 exactly: the parametric line distance for lines
//! against triangles, `((c − v0)·n̂)/r` for spheres and atomics against triangles, `0` for
//! boxes, the centre projection `((C − S)·D)/|D|²` for lines against atomics, `|P − C|/R` for
//! points, `|c − C|/(r + R)` for spheres and atomics against atomics.

mod accel;
pub mod query;
mod region;
pub mod stream;
pub mod tree;
mod world_accel;

use rw_core::geometry::Geometry;
use rw_core::types::{BBox, Sphere, V3d};
use rw_core::world::{World, WorldSector};

pub use query::{
    atomic_for_all_intersections, clump_atomic_for_all_intersections, clump_world_atomics,
    geometry_for_all_intersections, world_for_all_atomic_intersections,
    world_for_all_intersections, world_for_all_world_sector_intersections, CollisionWorld,
    WorldAtomic,
};
pub use stream::{attach, CollisionData};

/// `rwID_COLLISPLUGIN`: the plugin ID and chunk type of the collision extension.
pub const COLLISION_PLUGIN_ID: u32 = 0x11D;

/// `RwLine`: a segment from `start` to `end`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Line {
    /// Start point.
    pub start: V3d,
    /// End point.
    pub end: V3d,
}

impl Line {
    /// A line from `start` to `end`.
    pub fn new(start: V3d, end: V3d) -> Line {
        Line { start, end }
    }
    /// `end − start` (`RwV3dSub(delta, &line.end, &line.start)`).
    pub fn delta(&self) -> V3d {
        self.end - self.start
    }
}

/// The atomic of an `rpINTERSECTATOMIC` primitive: its world bounding sphere and, when it
/// is one of the queried [`WorldAtomic`]s, its index there (so that it never reports itself).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AtomicRef {
    /// `RpAtomicGetWorldBoundingSphere`.
    pub sphere: Sphere,
    /// Index in the atomic list given to the query, if it is in it.
    pub atomic: Option<usize>,
}

/// `RpIntersection`: the primitive of a query (`RpIntersectType` + `RpIntersectData`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Intersection {
    /// `rpINTERSECTLINE`.
    Line(Line),
    /// `rpINTERSECTPOINT`.
    Point(V3d),
    /// `rpINTERSECTSPHERE`.
    Sphere(Sphere),
    /// `rpINTERSECTBOX`.
    Box(BBox),
    /// `rpINTERSECTATOMIC`: the atomic's world bounding sphere.
    Atomic(AtomicRef),
}

impl Intersection {
    /// The RenderWare name of the type.
    pub fn type_name(&self) -> &'static str {
        match self {
            Intersection::Line(_) => "rpINTERSECTLINE",
            Intersection::Point(_) => "rpINTERSECTPOINT",
            Intersection::Sphere(_) => "rpINTERSECTSPHERE",
            Intersection::Box(_) => "rpINTERSECTBOX",
            Intersection::Atomic(_) => "rpINTERSECTATOMIC",
        }
    }
}

/// `RpCollisionTriangle`: one reported triangle (valid during the callback only; copy it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CollisionTriangle {
    /// Unit normal `normalize((v1−v0)×(v2−v0))`, in the triangle's space.
    pub normal: V3d,
    /// `vertices[0]`.
    pub point: V3d,
    /// Index in the owning sector's or geometry's triangle array (original order).
    pub index: usize,
    /// v0, v1, v2.
    pub vertices: [V3d; 3],
}

/// Errors of the collision API (usage errors; queries never fail on data).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CollisionError {
    /// R-CB-7: the function does not support the primitive type; no callbacks were made.
    #[error("{function}: unsupported or invalid intersection type {kind}")]
    Unsupported {
        /// The RenderWare function.
        function: &'static str,
        /// The primitive type.
        kind: &'static str,
    },
    /// R-CB-6: a line whose start equals its end.
    #[error("{0}: the line's start equals its end")]
    DegenerateLine(&'static str),
    /// NaN or infinite coordinates, a negative radius or an inverted box.
    #[error("{function}: invalid primitive: {reason}")]
    Invalid {
        /// The RenderWare function.
        function: &'static str,
        /// What is wrong.
        reason: String,
    },
    /// The collision tree could not be built (more than 65535 triangles, or a vertex index
    /// past the vertex array).
    #[error("collision build: {0}")]
    Build(String),
}

/// Result of the collision API.
pub type Result<T> = std::result::Result<T, CollisionError>;

/// The triangles of morph target 0 of a geometry as (vertices, indices); `None` without
/// morph targets.
pub fn geometry_triangles(g: &Geometry) -> Option<(&[V3d], Vec<[u16; 3]>)> {
    let mt = g.morph_targets.first()?;
    Some((
        &mt.vertices,
        g.triangles.iter().map(|t| t.vertices).collect(),
    ))
}

/// The triangles of a world sector as vertex index triples (stream order).
pub fn sector_triangles(s: &WorldSector) -> Vec<[u16; 3]> {
    (0..s.triangles_raw.len())
        .filter_map(|i| s.triangle(i).map(|(v, _)| v))
        .collect()
}

/// `RpCollisionGeometryGetCollTree` / `RpCollisionWorldSectorGetCollTree`: the tree of an
/// object's extension, if a codec decoded one or a build made one.
pub fn tree_of(ext: &rw_core::plugin::Extension) -> Option<&tree::CollTree> {
    ext.get::<CollisionData>().map(|d| &d.tree)
}

fn build_into(
    ext: &mut rw_core::plugin::Extension,
    vertices: &[V3d],
    triangles: &[[u16; 3]],
) -> Result<bool> {
    if triangles.is_empty() {
        return Ok(false);
    }
    let t = tree::build(vertices, triangles).ok_or_else(|| {
        CollisionError::Build(format!(
            "{} triangles over {} vertices",
            triangles.len(),
            vertices.len()
        ))
    })?;
    let stamp = ext.library_id;
    ext.set(COLLISION_PLUGIN_ID, Box::new(CollisionData::new(t, stamp)));
    Ok(true)
}

/// `RpCollisionWorldSectorBuildData`: builds (replacing any previous) tree for a sector with
/// ≥ 1 triangle; a sector without triangles is a no-op success. `true` when built.
pub fn world_sector_build_data(s: &mut WorldSector) -> Result<bool> {
    let tris = sector_triangles(s);
    let verts = std::mem::take(&mut s.vertices);
    let r = build_into(&mut s.extension, &verts, &tris);
    s.vertices = verts;
    r
}

/// `RpCollisionWorldBuildData`: [`world_sector_build_data`] for every sector.
pub fn world_build_data(w: &mut World) -> Result<()> {
    for s in w.root.world_sectors_mut() {
        world_sector_build_data(s)?;
    }
    Ok(())
}

/// `RpCollisionWorldSectorDestroyData`: removes the sector's tree (no-op without one).
pub fn world_sector_destroy_data(s: &mut WorldSector) {
    s.extension.remove(COLLISION_PLUGIN_ID);
}

/// `RpCollisionWorldDestroyData`.
pub fn world_destroy_data(w: &mut World) {
    for s in w.root.world_sectors_mut() {
        world_sector_destroy_data(s);
    }
}

/// `RpCollisionWorldSectorQueryData`.
pub fn world_sector_query_data(s: &WorldSector) -> bool {
    tree_of(&s.extension).is_some()
}

/// `RpCollisionWorldQueryData`: whether any sector has a tree.
pub fn world_query_data(w: &World) -> bool {
    w.world_sectors().iter().any(|s| world_sector_query_data(s))
}

/// `RpCollisionGeometryBuildData`: builds (replacing) the tree from morph target 0; a
/// geometry without triangles is a no-op success. `true` when built.
pub fn geometry_build_data(g: &mut Geometry) -> Result<bool> {
    let Some((v, t)) = geometry_triangles(g).map(|(v, t)| (v.to_vec(), t)) else {
        return Ok(false);
    };
    build_into(&mut g.extension, &v, &t)
}

/// `RpCollisionGeometryDestroyData`.
pub fn geometry_destroy_data(g: &mut Geometry) {
    g.extension.remove(COLLISION_PLUGIN_ID);
}

/// `RpCollisionGeometryQueryData`.
pub fn geometry_query_data(g: &Geometry) -> bool {
    tree_of(&g.extension).is_some()
}

/// Asks the CPU to bring `*x` into the cache (a hint: no effect on results).
#[inline(always)]
pub(crate) fn prefetch<T>(x: Option<&T>) {
    #[cfg(target_arch = "x86_64")]
    if let Some(x) = x {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        let base = (x as *const T).cast::<i8>();
        for line in 0..size_of::<T>().div_ceil(64) {
            // SAFETY: a prefetch never faults; the address is inside `*x`.
            #[allow(unsafe_code)]
            unsafe {
                _mm_prefetch::<_MM_HINT_T0>(base.add(line * 64))
            };
        }
    }
}
