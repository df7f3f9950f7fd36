//! RtWorldImport: building an RpWorld BSP from a soup of triangles (User Guide Volume I
//! §12.5, the BSP white paper; rwkit spec `world-import.md` §1–§3).
//!
//! The import world ([`ImportWorld`]) holds vertices, triangles and materials;
//! [`create_world`] (`RtWorldImportCreateWorld`) partitions it into a kd-tree of plane sectors
//! and atomic sectors and returns rw-core's [`World`], ready for `RpWorldStreamWrite`.
//! [`build_world`] does the same and also returns the [`BuildReport`] and the per-sector
//! provenance of every triangle and vertex (R-WI-UD-1).
//!
//! Modules: [`params`] (`RtWorldImportParameters`), [`scheme`] (partition schemes: terminators,
//! selectors, iterators, evaluators, guide trees), `build` (the partitioning loop),
//! `assemble` (leaves → RpWorldSectors, the RpWorld), [`validate`] (the §5 world checks),
//! [`stats`] (the §3.4 measurements) and [`input`] (import worlds from clumps, worlds and
//! Wavefront OBJ files).

mod assemble;
mod build;
pub mod geometry;
pub mod input;
pub mod params;
pub mod scheme;
pub mod stats;
mod tjunction;
pub mod validate;

use std::time::Duration;

use rw_core::material::Material;
use rw_core::types::{BBox, Rgba, TexCoords, V3d};
use rw_core::world::World;

pub use geometry::create_geometry;
pub use params::{ImportParams, WorldFlags};
pub use scheme::Scheme;

/// `rwMAXTEXTURECOORDS`: texture coordinate sets an import vertex carries.
pub const MAX_TEX_COORDS: usize = 8;
/// ε_p: the builder's plane tolerance in world units (§2.5).
pub const PLANE_EPSILON: f64 = 0.001;
/// The most planes rwkit puts on a root-to-leaf path (R-WI-T-4).
pub const MAX_DEPTH: usize = 63;
/// The u16 limit of a sector's vertex and triangle counts (R-WI-T-3).
pub const MAX_SECTOR_ELEMENTS: usize = 65535;

/// `RtWorldImportVertex`: one vertex of the import world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImportVertex {
    /// `OC`: world-space position.
    pub position: V3d,
    /// World-space normal (recomputed when `calc_normals` is set).
    pub normal: V3d,
    /// `preLitCol`: prelight colour (used with rpWORLDPRELIT).
    pub prelit: Rgba,
    /// `texCoords`: only the first `num_tex_coord_sets` are kept.
    pub tex_coords: [TexCoords; MAX_TEX_COORDS],
    /// `matIndex`: the vertex's material (a weld key; the triangle's index is authoritative).
    pub mat_index: i32,
    /// `pUserdata`, as an id (R-WI-UD-1).
    pub user_data: Option<u32>,
}

impl Default for ImportVertex {
    /// A zeroed vertex, as `RtWorldImportAddNumVertices` makes them.
    fn default() -> Self {
        ImportVertex {
            position: V3d::ZERO,
            normal: V3d::ZERO,
            prelit: Rgba::default(),
            tex_coords: [TexCoords::default(); MAX_TEX_COORDS],
            mat_index: 0,
            user_data: None,
        }
    }
}

impl ImportVertex {
    /// A vertex at `position` with every other field zeroed.
    pub fn at(position: V3d) -> ImportVertex {
        ImportVertex {
            position,
            ..ImportVertex::default()
        }
    }
}

/// `RtWorldImportTriangle`: a triangle of the import world.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ImportTriangle {
    /// `matIndex`: index into the import world's materials.
    pub mat_index: i32,
    /// `vertIndex`: the three vertices, in winding order.
    pub vert_index: [i32; 3],
    /// `pUserdata`, as an id (R-WI-UD-1).
    pub user_data: Option<u32>,
}

impl ImportTriangle {
    /// A triangle of vertices `v` with material `mat_index`.
    pub fn new(v: [i32; 3], mat_index: i32) -> ImportTriangle {
        ImportTriangle {
            mat_index,
            vert_index: v,
            user_data: None,
        }
    }
}

/// `RtWorldImport`: the un-optimised import world.
#[derive(Debug, Clone, Default)]
pub struct ImportWorld {
    /// `matList`: the materials, in the order they were added (the world's material list).
    pub materials: Vec<Material>,
    /// The vertex array.
    pub vertices: Vec<ImportVertex>,
    /// The triangle array (`polygons`).
    pub triangles: Vec<ImportTriangle>,
}

impl ImportWorld {
    /// `RtWorldImportCreate`: an empty import world.
    pub fn new() -> ImportWorld {
        ImportWorld::default()
    }

    /// `RtWorldImportAddNumVertices`: grows the vertex array by `n` zeroed vertices and
    /// returns the index of the first new one.
    pub fn add_num_vertices(&mut self, n: usize) -> usize {
        let first = self.vertices.len();
        self.vertices.resize(first + n, ImportVertex::default());
        first
    }

    /// `RtWorldImportAddNumTriangles`: grows the triangle array by `n` zeroed triangles and
    /// returns the index of the first new one.
    pub fn add_num_triangles(&mut self, n: usize) -> usize {
        let first = self.triangles.len();
        self.triangles.resize(first + n, ImportTriangle::default());
        first
    }

    /// `RtWorldImportAddMaterial`: appends a material and returns its index.
    pub fn add_material(&mut self, m: Material) -> usize {
        self.materials.push(m);
        self.materials.len() - 1
    }

    /// `RtWorldImportGetMaterial`.
    pub fn material(&self, i: usize) -> Option<&Material> {
        self.materials.get(i)
    }

    /// `RtWorldImportGetNumVertices`.
    pub fn num_vertices(&self) -> usize {
        self.vertices.len()
    }

    /// `RtWorldImportGetNumTriangles`.
    pub fn num_triangles(&self) -> usize {
        self.triangles.len()
    }
}

/// Errors of `RtWorldImportCreateWorld`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ImportError {
    /// R-WI-IN-1: a triangle refers to a vertex that does not exist.
    #[error("triangle {triangle} uses vertex {index}, outside 0..{num_vertices}")]
    VertexIndex {
        /// The triangle.
        triangle: usize,
        /// The bad index.
        index: i32,
        /// The vertex count.
        num_vertices: usize,
    },
    /// R-WI-IN-1: a triangle's material is not in the material list.
    #[error("triangle {triangle} uses material {index}, outside 0..{num_materials}")]
    MaterialIndex {
        /// The triangle.
        triangle: usize,
        /// The bad index.
        index: i32,
        /// The material count.
        num_materials: usize,
    },
    /// R-WI-IN-1: a vertex position is NaN or infinite.
    #[error("vertex {vertex} has a non-finite position")]
    NonFinite {
        /// The vertex.
        vertex: usize,
    },
    /// R-WI-P-1: a parameter is out of range.
    #[error("invalid import parameter: {0}")]
    Parameter(String),
    /// R-WI-BB-2: no triangles and no user box.
    #[error("the import world has no triangles (and no user bounding box)")]
    EmptyImport,
    /// R-WI-T-4: a leaf at depth 63 still breaks a hard (u16) limit.
    #[error("a sector at depth {depth} still has {triangles} triangles and {vertices} vertices (u16 limit 65535)")]
    TooDeep {
        /// The depth reached.
        depth: usize,
        /// Its triangles.
        triangles: usize,
        /// Its vertices.
        vertices: usize,
    },
    /// The world-sector size limit would need more sectors than rwkit builds.
    #[error("world_sector_max_size {size} would need about {sectors} sectors (limit {limit})")]
    TooManySectors {
        /// The size limit.
        size: f32,
        /// The estimated sector count.
        sectors: f64,
        /// rwkit's limit.
        limit: f64,
    },
    /// A guide tree's plane lies outside the build sector it applies to.
    #[error("guide partition {axis:?} = {value} lies outside its build sector's strict cell")]
    InvalidGuide {
        /// Its axis.
        axis: scheme::Axis,
        /// Its value.
        value: f32,
    },
    /// R-WI-PR-1: the progress callback returned false.
    #[error("the build was aborted by the progress callback")]
    Aborted,
    /// A feature the parameters ask for is not available in this crate.
    #[error("unsupported: {0}")]
    Unsupported(String),
    /// The assembled world could not be made (rw-core refused it).
    #[error("assembling the world: {0}")]
    Assemble(String),
}

/// Result of the import functions.
pub type Result<T> = std::result::Result<T, ImportError>;

/// `RtWorldImportProgress` messages (`rtWORLDIMPORTPROGRESS…`), with their RW values.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ProgressMessage {
    /// `…BSPBUILDSTART` (0).
    BspBuildStart = 0,
    /// `…BSPBUILDUPDATE` (1).
    BspBuildUpdate = 1,
    /// `…BSPBUILDEND` (2).
    BspBuildEnd = 2,
    /// `…BSPCOMPRESSSTART` (3).
    BspCompressStart = 3,
    /// `…BSPCOMPRESSUPDATE` (4).
    BspCompressUpdate = 4,
    /// `…BSPCOMPRESSEND` (5).
    BspCompressEnd = 5,
}

/// `RtWorldImportProgressCallBack`: gets a message and a percentage; returning false aborts.
pub type ProgressCallback<'a> = &'a mut dyn FnMut(ProgressMessage, f32) -> bool;

/// Where an output vertex came from (R-WI-UD-1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum VertSource {
    /// Import vertex `k`.
    Import(u32),
    /// Made by clipping: the interpolation of build vertices `a` and `b` at `t`. Build vertex
    /// ids below the import vertex count are import vertices; the others are earlier
    /// clip-made vertices, numbered in creation order after them.
    Interp {
        /// First end.
        a: u32,
        /// Second end.
        b: u32,
        /// Parameter along a → b.
        t: f32,
    },
}

/// Provenance of one output sector (`Sector::tri_source`, `Sector::vert_source`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SectorSource {
    /// For each output triangle, the import triangle it comes from.
    pub tri_source: Vec<u32>,
    /// For each output vertex, where it comes from.
    pub vert_source: Vec<VertSource>,
    /// For each output vertex, its build vertex id (see [`VertSource::Interp`]).
    pub vert_id: Vec<u32>,
}

/// What the build did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BuildReport {
    /// Atomic sectors.
    pub sectors: usize,
    /// Atomic sectors with no triangles.
    pub empty_sectors: usize,
    /// Plane sectors.
    pub planes: usize,
    /// Output triangles (after splitting).
    pub triangles: usize,
    /// Output vertices.
    pub vertices: usize,
    /// Deepest leaf (planes on its path).
    pub max_depth: usize,
    /// R-WI-T-3 forced splits.
    pub forced_splits: usize,
    /// Import triangles (or pieces) that were clipped by a plane (R-WI-A-4).
    pub split_polygons: usize,
    /// Vertices made by clipping.
    pub interpolated_vertices: usize,
    /// Triangles culled as zero-area (`cullZeroAreaPolygons`).
    pub culled_zero_area: usize,
    /// Clipping made 3 × input + 65536 extra triangles, after which polygons were kept whole
    /// (overlap unlimited) to bound the output.
    pub split_budget_exhausted: bool,
    /// Edges split by the T-junction fix.
    pub t_junctions_fixed: usize,
    /// Wall time of the build.
    pub build_time: Duration,
}

/// The result of [`build_world`].
#[derive(Debug, Clone)]
pub struct BuiltWorld {
    /// The world.
    pub world: World,
    /// Statistics.
    pub report: BuildReport,
    /// Per sector (in `RpWorldForAllWorldSectors` order), where its triangles and vertices
    /// come from.
    pub sources: Vec<SectorSource>,
}

/// `RtWorldImportSetUserdataCallBacks` (§1.5) with `Option<u32>` ids for `void*`
/// (R-WI-UD-1). Every method defaults to a no-op; destroy and clone are Rust's `Drop` and
/// `Copy` of the ids.
pub trait ImportHooks {
    /// The vertex `interp` callback: the user data of a vertex made by clipping edge a → b
    /// at `delta`.
    fn interp(&mut self, _a: Option<u32>, _b: Option<u32>, _delta: f32) -> Option<u32> {
        None
    }
    /// The polygon `split` callback: the user data of one piece of a clipped polygon.
    fn split(&mut self, src: Option<u32>) -> Option<u32> {
        src
    }
    /// `sectorSetVertexUserdata`: called once per output vertex, with its index.
    fn sector_set_vertex_userdata(&mut self, _ud: Option<u32>, _sector: usize, _index: usize) {}
    /// `sectorSetPolygonUserdata`: called once per output triangle, with its index.
    fn sector_set_polygon_userdata(&mut self, _ud: Option<u32>, _sector: usize, _index: usize) {}
}

/// Options of [`build_world`] beyond the parameters: the partition scheme
/// (`RtWorldImportSetBuildCallBacks`, `RtWorldImportSetStandardBuildPartitionSelector`) and
/// the progress callback (`RtWorldImportSetProgressCallBack`).
#[derive(Default)]
pub struct BuildOptions<'a> {
    /// The scheme.
    pub scheme: Scheme,
    /// The progress callback.
    pub progress: Option<ProgressCallback<'a>>,
    /// The user-data callbacks.
    pub hooks: Option<&'a mut dyn ImportHooks>,
}

/// `RtWorldImportCreateWorld` with the default scheme: the world only.
pub fn create_world(import: &ImportWorld, params: &ImportParams) -> Result<World> {
    Ok(build_world(import, params, BuildOptions::default())?.world)
}

/// `RtWorldImportCreateWorld`: validate, normals, world box and format, partition, compress,
/// assemble (§2.1).
pub fn build_world(
    import: &ImportWorld,
    params: &ImportParams,
    opts: BuildOptions<'_>,
) -> Result<BuiltWorld> {
    let start = std::time::Instant::now();
    let params = params.validate()?;
    validate_input(import)?;
    let mut out = build::run(import, &params, opts)?;
    if params.generate_coll_trees {
        // `generateCollTrees`: RpCollisionWorldBuildData on the assembled world.
        crate::collision::world_build_data(&mut out.world)
            .map_err(|e| ImportError::Assemble(format!("collision data: {e}")))?;
    }
    out.report.build_time = start.elapsed();
    Ok(out)
}

/// R-WI-IN-1: indices in range and finite positions.
fn validate_input(import: &ImportWorld) -> Result<()> {
    for (i, v) in import.vertices.iter().enumerate() {
        if !v.position.is_finite() {
            return Err(ImportError::NonFinite { vertex: i });
        }
    }
    let nv = import.vertices.len();
    let nm = import.materials.len();
    for (i, t) in import.triangles.iter().enumerate() {
        for &k in &t.vert_index {
            if k < 0 || k as usize >= nv {
                return Err(ImportError::VertexIndex {
                    triangle: i,
                    index: k,
                    num_vertices: nv,
                });
            }
        }
        if t.mat_index < 0 || t.mat_index as usize >= nm {
            return Err(ImportError::MaterialIndex {
                triangle: i,
                index: t.mat_index,
                num_materials: nm,
            });
        }
    }
    Ok(())
}

/// A box as f32 arrays (inf, sup), the builder's working form.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Box3 {
    pub inf: [f32; 3],
    pub sup: [f32; 3],
}

impl Box3 {
    pub(crate) fn from_bbox(b: &BBox) -> Box3 {
        Box3 {
            inf: b.inf.to_array(),
            sup: b.sup.to_array(),
        }
    }
    pub(crate) fn to_bbox(self) -> BBox {
        BBox {
            inf: V3d::from_array(self.inf),
            sup: V3d::from_array(self.sup),
        }
    }
    pub(crate) fn extent(&self, a: usize) -> f64 {
        f64::from(self.sup[a]) - f64::from(self.inf[a])
    }
}
