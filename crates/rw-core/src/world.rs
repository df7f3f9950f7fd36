//! RpWorld and its BSP sectors (User Guide Volume I, ch. 12; the BSP white paper): the world
//! chunk (0x0B, L-21), plane sectors (0x0A, L-22) and atomic (world) sectors (0x09, L-23)
//! (`RpWorldStreamRead/Write`, `RpWorldForAllWorldSectors`, `RpWorldSectorGetBBox`, …).

use crate::engine::Engine;
use crate::error::{Error, Result};
use crate::geometry::{flags, tex_coord_sets};
use crate::material::MaterialList;
use crate::mesh::{MeshHeader, MeshOwner};
use crate::plugin::Extension;
use crate::stream::ids::{ATOMIC_SECTOR, EXTENSION, MATLIST, PLANE_SECTOR, STRUCT, WORLD};
use crate::stream::{ChunkRef, ContainerReader, LibraryId, Meta, ReadCtx, Writer};
use crate::types::{BBox, Rgba, SurfaceProperties, TexCoords, V3d};

/// `rpWORLDSECTORSOVERLAP`: the world's sectors may overlap.
pub const SECTORS_OVERLAP: u32 = 0x4000_0000;
/// `rpWORLDMAXBSPDEPTH`: deepest BSP tree read (R-WO-10).
pub const MAX_BSP_DEPTH: usize = 64;

/// Size of the new (3.4.0.3 and later) world Struct.
const WORLD_STRUCT_NEW: usize = 64;
/// Size of the old world Struct.
const WORLD_STRUCT_OLD: usize = 52;
/// Size of the fixed part of an atomic sector Struct.
const SECTOR_HEADER: usize = 44;

/// `RpWorld`.
#[derive(Debug, Clone)]
pub struct World {
    /// Stamps, unexpected children, struct tail.
    pub meta: Meta,
    /// The stored "root is a world sector" word.
    pub root_is_world_sector: i32,
    /// `−RpWorldGetOrigin` (bit exact, usually −0.0 × 3).
    pub inv_world_origin: V3d,
    /// Surface properties of the old Struct layout (R-VG-7).
    pub surface_props: Option<SurfaceProperties>,
    /// Stored total triangle count (R-WO-3).
    pub num_triangles: i32,
    /// Stored total vertex count.
    pub num_vertices: i32,
    /// Stored plane sector count.
    pub num_plane_sectors: i32,
    /// Stored atomic sector count.
    pub num_world_sectors: i32,
    /// Stored collision sector size (0 in real files).
    pub col_sector_size: i32,
    /// `RpWorldGetFlags` plus the texture set count and SECTORSOVERLAP: raw format word.
    pub format: u32,
    /// `RpWorldGetBBox` (new layout only).
    pub bbox: Option<BBox>,
    /// `RpWorldGetMaterial`.
    pub materials: MaterialList,
    /// The BSP tree.
    pub root: Sector,
    /// Plugin data (PVS, lightmaps, …).
    pub extension: Extension,
}

/// A node of the BSP tree.
#[derive(Debug, Clone)]
pub enum Sector {
    /// `RpPlaneSector`.
    Plane(Box<PlaneSector>),
    /// `RpWorldSector` (atomic sector, a leaf).
    Atomic(Box<WorldSector>),
}

/// `RpPlaneSector`: a split of space by an axis-aligned plane.
#[derive(Debug, Clone)]
pub struct PlaneSector {
    /// Stamps, unexpected children, struct tail.
    pub meta: Meta,
    /// Axis as a byte offset into an `RwV3d`: 0 x, 4 y, 8 z.
    pub plane_type: i32,
    /// Plane position on the axis.
    pub value: f32,
    /// Stored "left child is a world sector" word.
    pub left_is_world_sector: i32,
    /// Stored "right child is a world sector" word.
    pub right_is_world_sector: i32,
    /// Largest coordinate on the axis in the left (low) subtree (R-WO-4).
    pub left_value: f32,
    /// Smallest coordinate on the axis in the right (high) subtree.
    pub right_value: f32,
    /// Low side.
    pub left: Sector,
    /// High side.
    pub right: Sector,
}

/// Order of the four u16 of a stored sector triangle (R-VG-9, R-WO-8).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TriangleOrder {
    /// `(v0, v1, v2, matIndex)` (3.6 and later).
    MaterialLast,
    /// `(matIndex, v0, v1, v2)` (before 3.6).
    MaterialFirst,
}

/// `RpWorldSector`: a leaf of the BSP tree with its static geometry.
#[derive(Debug, Clone)]
pub struct WorldSector {
    /// Stamps, unexpected children, struct tail.
    pub meta: Meta,
    /// First material slot of this sector's triangles.
    pub mat_list_window_base: i32,
    /// Stored triangle count (used as is for native sectors).
    pub num_triangles: i32,
    /// Stored vertex count (used as is for native sectors).
    pub num_vertices: i32,
    /// Box minima as stored.
    pub inf: V3d,
    /// Box maxima as stored.
    pub sup: V3d,
    /// Unused word, garbage in real files (P-4), raw.
    pub coll_sector_present: u32,
    /// Unused word, raw.
    pub unused: u32,
    /// `RpWorldSectorGetVertices`.
    pub vertices: Vec<V3d>,
    /// Packed normals: 3 × i8 and a raw pad byte (R-WO-7).
    pub normals: Option<Vec<[u8; 4]>>,
    /// Prelight colours.
    pub prelit: Option<Vec<Rgba>>,
    /// Texture coordinate sets.
    pub tex_coords: Vec<Vec<TexCoords>>,
    /// Triangles as the stored u16 quadruples.
    pub triangles_raw: Vec<[u16; 4]>,
    /// How `triangles_raw` is to be read.
    pub triangle_order: TriangleOrder,
    /// Plugin data (BinMesh, collision, PVS, lightmaps, …).
    pub extension: Extension,
    /// The world's format is native (set while reading, for the BinMesh codec).
    native: bool,
    /// Material slots of the world (set while reading, for the BinMesh codec).
    world_materials: usize,
}

crate::impl_has_extension!(World, WorldSector);

impl MeshOwner for WorldSector {
    fn is_native(&self) -> bool {
        self.native
    }
    fn vertex_count(&self) -> usize {
        self.num_vertices.max(0) as usize
    }
    fn material_count(&self) -> usize {
        self.world_materials
    }
}

impl WorldSector {
    /// Triangle `i` as (vertex indices, material slot in the world's list).
    pub fn triangle(&self, i: usize) -> Option<([u16; 3], u16)> {
        let q = self.triangles_raw.get(i)?;
        Some(match self.triangle_order {
            TriangleOrder::MaterialLast => ([q[0], q[1], q[2]], q[3]),
            TriangleOrder::MaterialFirst => ([q[1], q[2], q[3]], q[0]),
        })
    }

    /// `RpWorldSectorGetNumTriangles`.
    pub fn triangle_count(&self) -> usize {
        self.num_triangles.max(0) as usize
    }

    /// `RpWorldSectorGetNumVertices`.
    pub fn vertex_count(&self) -> usize {
        self.num_vertices.max(0) as usize
    }

    /// The normal of vertex `i`, unpacked: `(x, y, z) / 127` (R-WO-7).
    pub fn normal(&self, i: usize) -> Option<V3d> {
        let n = self.normals.as_ref()?.get(i)?;
        Some(V3d::new(n[0] as i8 as f32, n[1] as i8 as f32, n[2] as i8 as f32) / 127.0)
    }

    /// `RpWorldSectorGetBBox`-style stored box.
    pub fn bbox(&self) -> BBox {
        BBox {
            sup: self.sup,
            inf: self.inf,
        }
    }

    /// `RpWorldSectorGetTightBBox`: the box of the vertices.
    pub fn tight_bbox(&self) -> Option<BBox> {
        BBox::calculate(&self.vertices)
    }

    /// The BinMesh plugin data.
    pub fn mesh_header(&self) -> Option<&MeshHeader> {
        self.extension.get::<MeshHeader>()
    }
}

impl Sector {
    /// `RpWorldForAllWorldSectors`: atomic sectors depth first, left before right (= stream
    /// order, R-WO-10).
    pub fn world_sectors(&self) -> Vec<&WorldSector> {
        let mut out = Vec::new();
        let mut stack = vec![self];
        while let Some(s) = stack.pop() {
            match s {
                Sector::Atomic(w) => out.push(&**w),
                Sector::Plane(p) => {
                    stack.push(&p.right);
                    stack.push(&p.left);
                }
            }
        }
        out
    }

    /// Mutable atomic sectors in stream order.
    pub fn world_sectors_mut(&mut self) -> Vec<&mut WorldSector> {
        let mut out = Vec::new();
        let mut stack = vec![self];
        while let Some(s) = stack.pop() {
            match s {
                Sector::Atomic(w) => out.push(&mut **w),
                Sector::Plane(p) => {
                    let p = &mut **p;
                    stack.push(&mut p.right);
                    stack.push(&mut p.left);
                }
            }
        }
        out
    }

    /// Plane sectors in stream order.
    pub fn plane_sectors(&self) -> Vec<&PlaneSector> {
        let mut out = Vec::new();
        let mut stack = vec![self];
        while let Some(s) = stack.pop() {
            if let Sector::Plane(p) = s {
                out.push(&**p);
                stack.push(&p.right);
                stack.push(&p.left);
            }
        }
        out
    }
}

/// What sectors need from their world while being read.
struct SectorContext {
    format: u32,
    sets: usize,
    materials: usize,
}

impl World {
    /// `RpWorldCreate(bbox)`: an empty 3.7 world, one empty atomic sector filling `bbox`.
    pub fn new(bbox: BBox) -> World {
        let lib = LibraryId::DEFAULT;
        let mut sector = empty_sector(lib);
        sector.inf = bbox.inf;
        sector.sup = bbox.sup;
        World {
            meta: Meta::new(lib),
            root_is_world_sector: 1,
            inv_world_origin: V3d::ZERO,
            surface_props: None,
            num_triangles: 0,
            num_vertices: 0,
            num_plane_sectors: 0,
            num_world_sectors: 1,
            col_sector_size: 0,
            format: SECTORS_OVERLAP,
            bbox: Some(bbox),
            materials: MaterialList::new(lib),
            root: Sector::Atomic(Box::new(sector)),
            extension: Extension::new(lib),
        }
    }

    /// `RpWorldGetBBox`: the stored box, or (old layout) the union of the sector boxes.
    pub fn bounding_box(&self) -> BBox {
        if let Some(b) = self.bbox {
            return b;
        }
        let sectors = self.world_sectors();
        let mut b = sectors.first().map(|s| s.bbox()).unwrap_or_default();
        for s in &sectors {
            b.add_point(s.inf);
            b.add_point(s.sup);
        }
        b
    }

    /// `RpWorldGetOrigin`: `−invWorldOrigin`.
    pub fn origin(&self) -> V3d {
        -self.inv_world_origin
    }

    /// `RpWorldGetFlags`: bits 0–7 of the format word.
    pub fn flags(&self) -> u32 {
        self.format & 0xFF
    }

    /// `RpWorldSetFlags`: changes bits 0–7 only.
    pub fn set_flags(&mut self, f: u32) {
        self.format = (self.format & !0xFF) | (f & 0xFF);
    }

    /// `RpWorldForAllMaterials`: materials in slot order.
    pub fn materials(&self) -> impl Iterator<Item = &crate::material::Material> {
        self.materials.iter()
    }

    /// `RpWorldGetNumMaterials`.
    pub fn num_materials(&self) -> usize {
        self.materials.len()
    }

    /// `RpWorldForAllWorldSectors`.
    pub fn world_sectors(&self) -> Vec<&WorldSector> {
        self.root.world_sectors()
    }

    /// Whether the world's data is platform native.
    pub fn is_native(&self) -> bool {
        self.format & flags::NATIVE != 0
    }

    /// `RpWorldStreamRead`.
    pub fn read(c: &ChunkRef<'_>, ctx: &mut ReadCtx<'_>) -> Result<World> {
        let mut cr = ContainerReader::new(c);
        let s = cr.find_struct()?;
        let mut world = ctx.scope("struct", |_| read_world_struct(&s, c))?;
        let ml = cr.find(MATLIST, "material list")?;
        world.materials = ctx.scope("material list", |ctx| MaterialList::read(&ml, ctx))?;
        if let Some(sp) = world.surface_props {
            for m in &mut world.materials.materials {
                if m.surface_props.is_none() {
                    m.inherited_surface_props = Some(sp);
                }
            }
        }
        let sc = SectorContext {
            format: world.format,
            sets: tex_coord_sets(world.format).map_err(|m| Error::invalid(s.payload_offset, m))?,
            materials: world.materials.len(),
        };
        let root = cr.find_any(&[PLANE_SECTOR, ATOMIC_SECTOR], "sector")?;
        if (root.type_id == ATOMIC_SECTOR) != (world.root_is_world_sector != 0) {
            ctx.diag(
                root.offset,
                "root sector type disagrees with rootIsWorldSector; the chunk type wins",
            );
        }
        world.root = read_sector(&root, &sc, 0, ctx)?;
        let ext = cr.find(EXTENSION, "extension")?;
        let engine = ctx.engine;
        ctx.scope("extension", |ctx| {
            engine.world.read_extension(&ext, &mut world, ctx)
        })?;
        world.meta.layout = cr.finish(ctx)?;
        world.check_totals(c.offset, ctx);
        Ok(world)
    }

    /// R-WO-3: stored totals against the tree (diagnostics only; stored values are kept).
    fn check_totals(&self, offset: u64, ctx: &mut ReadCtx<'_>) {
        let sectors = self.world_sectors();
        let tris: i64 = sectors.iter().map(|s| i64::from(s.num_triangles)).sum();
        let verts: i64 = sectors.iter().map(|s| i64::from(s.num_vertices)).sum();
        let planes = self.root.plane_sectors().len() as i64;
        let checks = [
            ("triangles", i64::from(self.num_triangles), tris),
            ("vertices", i64::from(self.num_vertices), verts),
            ("plane sectors", i64::from(self.num_plane_sectors), planes),
            (
                "world sectors",
                i64::from(self.num_world_sectors),
                sectors.len() as i64,
            ),
        ];
        for (what, stored, counted) in checks {
            if stored != counted {
                ctx.diag(
                    offset,
                    format!("world stores {stored} {what} but its sectors hold {counted}"),
                );
            }
        }
    }

    /// `RpWorldStreamWrite`.
    pub fn write(&self, engine: &Engine, w: &mut Writer) -> Result<()> {
        let sets = tex_coord_sets(self.format).map_err(Error::usage)?;
        let mut c = w.container(WORLD, self.meta.library_id, &self.meta.layout);
        c.child(w);
        let m = w.begin(STRUCT, self.meta.struct_id);
        w.i32(self.root_is_world_sector);
        w.v3d(self.inv_world_origin);
        if let Some(sp) = &self.surface_props {
            w.surface_props(sp);
        }
        w.i32(self.num_triangles);
        w.i32(self.num_vertices);
        w.i32(self.num_plane_sectors);
        w.i32(self.num_world_sectors);
        w.i32(self.col_sector_size);
        w.u32(self.format);
        if let Some(b) = &self.bbox {
            w.v3d(b.sup);
            w.v3d(b.inf);
        }
        w.bytes(&self.meta.struct_tail);
        w.end(m);
        c.child(w);
        self.materials.write(engine, w)?;
        c.child(w);
        write_sector(&self.root, self.format, sets, engine, w)?;
        c.child(w);
        engine.world.write_extension(self, w)?;
        c.finish(w);
        Ok(())
    }
}

fn read_world_struct(s: &ChunkRef<'_>, c: &ChunkRef<'_>) -> Result<World> {
    let mut r = s.reader();
    let size = s.payload.len();
    if size != WORLD_STRUCT_NEW && size != WORLD_STRUCT_OLD {
        return Err(r.invalid(format!("world struct of {size} bytes (52 or 64 expected)")));
    }
    let old = size == WORLD_STRUCT_OLD;
    let root_is_world_sector = r.i32()?;
    let inv_world_origin = r.v3d()?;
    let surface_props = if old { Some(r.surface_props()?) } else { None };
    let num_triangles = r.i32()?;
    let num_vertices = r.i32()?;
    let num_plane_sectors = r.i32()?;
    let num_world_sectors = r.i32()?;
    let col_sector_size = r.i32()?;
    let format = r.u32()?;
    let bbox = if old {
        None
    } else {
        let sup = r.v3d()?;
        let inf = r.v3d()?;
        Some(BBox { sup, inf })
    };
    Ok(World {
        meta: Meta::read(c, s, Vec::new()),
        root_is_world_sector,
        inv_world_origin,
        surface_props,
        num_triangles,
        num_vertices,
        num_plane_sectors,
        num_world_sectors,
        col_sector_size,
        format,
        bbox,
        materials: MaterialList::new(c.library_id),
        root: Sector::Atomic(Box::new(empty_sector(c.library_id))),
        extension: Extension::default(),
    })
}

fn empty_sector(lib: LibraryId) -> WorldSector {
    WorldSector {
        meta: Meta::new(lib),
        mat_list_window_base: 0,
        num_triangles: 0,
        num_vertices: 0,
        inf: V3d::ZERO,
        sup: V3d::ZERO,
        coll_sector_present: 0,
        unused: 0,
        vertices: Vec::new(),
        normals: None,
        prelit: None,
        tex_coords: Vec::new(),
        triangles_raw: Vec::new(),
        triangle_order: TriangleOrder::MaterialLast,
        extension: Extension::new(lib),
        native: false,
        world_materials: 0,
    }
}

fn read_sector(
    c: &ChunkRef<'_>,
    sc: &SectorContext,
    depth: usize,
    ctx: &mut ReadCtx<'_>,
) -> Result<Sector> {
    if depth > MAX_BSP_DEPTH {
        return Err(Error::invalid(
            c.offset,
            format!("BSP tree deeper than {MAX_BSP_DEPTH}"),
        ));
    }
    if c.type_id == ATOMIC_SECTOR {
        return ctx.scope("atomic sector", |ctx| {
            Ok(Sector::Atomic(Box::new(read_atomic_sector(c, sc, ctx)?)))
        });
    }
    ctx.scope("plane sector", |ctx| {
        let mut cr = ContainerReader::new(c);
        let s = cr.find_struct()?;
        let mut r = s.reader();
        let plane_type = r.i32()?;
        let value = r.f32()?;
        let left_is_world_sector = r.i32()?;
        let right_is_world_sector = r.i32()?;
        let left_value = r.f32()?;
        let right_value = r.f32()?;
        if ![0, 4, 8].contains(&plane_type) {
            return Err(Error::invalid(
                s.payload_offset,
                format!("plane type {plane_type} (0, 4 or 8 expected)"),
            ));
        }
        let struct_tail = ctx.struct_tail(&mut r);
        let mut children = Vec::with_capacity(2);
        for (side, flag) in [
            ("left", left_is_world_sector),
            ("right", right_is_world_sector),
        ] {
            let k = cr.find_any(&[PLANE_SECTOR, ATOMIC_SECTOR], "sector")?;
            if (k.type_id == ATOMIC_SECTOR) != (flag != 0) {
                ctx.diag(
                    k.offset,
                    format!("{side} child type disagrees with its flag; the chunk type wins"),
                );
            }
            children.push(read_sector(&k, sc, depth + 1, ctx)?);
        }
        let layout = cr.finish(ctx)?;
        let right = children.pop().expect("two children were read");
        let left = children.pop().expect("two children were read");
        Ok(Sector::Plane(Box::new(PlaneSector {
            meta: Meta {
                library_id: c.library_id,
                struct_id: s.library_id,
                layout,
                struct_tail,
            },
            plane_type,
            value,
            left_is_world_sector,
            right_is_world_sector,
            left_value,
            right_value,
            left,
            right,
        })))
    })
}

fn read_atomic_sector(
    c: &ChunkRef<'_>,
    sc: &SectorContext,
    ctx: &mut ReadCtx<'_>,
) -> Result<WorldSector> {
    let mut cr = ContainerReader::new(c);
    let s = cr.find_struct()?;
    let mut sector = ctx.scope("struct", |ctx| read_sector_struct(&s, c, sc, ctx))?;
    let ext = cr.find(EXTENSION, "extension")?;
    let engine = ctx.engine;
    ctx.scope("extension", |ctx| {
        engine.world_sector.read_extension(&ext, &mut sector, ctx)
    })?;
    sector.meta.layout = cr.finish(ctx)?;
    Ok(sector)
}

fn read_sector_struct(
    s: &ChunkRef<'_>,
    c: &ChunkRef<'_>,
    sc: &SectorContext,
    ctx: &mut ReadCtx<'_>,
) -> Result<WorldSector> {
    let mut r = s.reader();
    let mut sector = empty_sector(c.library_id);
    sector.meta.struct_id = s.library_id;
    sector.native = sc.format & flags::NATIVE != 0;
    sector.world_materials = sc.materials;
    sector.mat_list_window_base = r.i32()?;
    let nt = r.i32()?;
    let nv = r.i32()?;
    sector.num_triangles = nt;
    sector.num_vertices = nv;
    sector.inf = r.v3d()?;
    sector.sup = r.v3d()?;
    sector.coll_sector_present = r.u32()?;
    sector.unused = r.u32()?;
    debug_assert_eq!(r.offset() - s.payload_offset, SECTOR_HEADER as u64);
    if nv < 0 || nt < 0 || nv > crate::geometry::MAX_VERTICES {
        return Err(r.invalid(format!("sector counts {nv} vertices, {nt} triangles")));
    }
    if !sector.native {
        let n = nv as usize;
        r.check_count("vertices", nv.into(), 12)?;
        sector.vertices = r.v3d_array(n)?;
        if sc.format & flags::NORMALS != 0 {
            r.check_count("normals", nv.into(), 4)?;
            sector.normals = Some(r.records_with(n, |q: &[u8; 4]| *q)?);
        }
        if sc.format & flags::PRELIT != 0 {
            r.check_count("prelight colours", nv.into(), 4)?;
            sector.prelit = Some(r.rgba_array(n)?);
        }
        for _ in 0..sc.sets {
            r.check_count("texture coordinates", nv.into(), 8)?;
            sector.tex_coords.push(r.tex_coords_array(n)?);
        }
        let at = r.offset();
        let k = r.check_count("triangles", nt.into(), 8)?;
        sector.triangles_raw = r.u16x4_array(k)?;
        sector.triangle_order = choose_triangle_order(&sector, s.version(), sc, at, ctx)?;
    }
    sector.meta.struct_tail = ctx.struct_tail(&mut r);
    Ok(sector)
}

/// R-VG-9 / R-WO-8: the version decides the triangle order; if that order has a vertex or
/// material index out of range while the other order is fully valid, the other one is used
/// (with a diagnostic). If neither is valid the sector is invalid.
fn choose_triangle_order(
    sector: &WorldSector,
    version: u32,
    sc: &SectorContext,
    at: u64,
    ctx: &mut ReadCtx<'_>,
) -> Result<TriangleOrder> {
    let preferred = if version >= 0x36000 {
        TriangleOrder::MaterialLast
    } else {
        TriangleOrder::MaterialFirst
    };
    let other = match preferred {
        TriangleOrder::MaterialLast => TriangleOrder::MaterialFirst,
        TriangleOrder::MaterialFirst => TriangleOrder::MaterialLast,
    };
    let nv = sector.num_vertices.max(0) as usize;
    let base = sector.mat_list_window_base.max(0) as usize;
    let first_bad = |order: TriangleOrder| {
        sector.triangles_raw.iter().position(|q| {
            let (v, m) = match order {
                TriangleOrder::MaterialLast => ([q[0], q[1], q[2]], q[3]),
                TriangleOrder::MaterialFirst => ([q[1], q[2], q[3]], q[0]),
            };
            v.iter().any(|&x| usize::from(x) >= nv) || base + usize::from(m) >= sc.materials
        })
    };
    let Some(bad) = first_bad(preferred) else {
        return Ok(preferred);
    };
    if first_bad(other).is_none() {
        ctx.diag(
            at,
            format!("sector triangles read as {other:?}: the version's order {preferred:?} has indices out of range"),
        );
        return Ok(other);
    }
    Err(Error::invalid(
        at + 8 * bad as u64,
        format!("sector triangle {bad} has a vertex or material index out of range"),
    ))
}

fn write_sector(
    s: &Sector,
    format: u32,
    sets: usize,
    engine: &Engine,
    w: &mut Writer,
) -> Result<()> {
    match s {
        Sector::Plane(p) => {
            let mut c = w.container(PLANE_SECTOR, p.meta.library_id, &p.meta.layout);
            c.child(w);
            let m = w.begin(STRUCT, p.meta.struct_id);
            w.i32(p.plane_type);
            w.f32(p.value);
            w.i32(p.left_is_world_sector);
            w.i32(p.right_is_world_sector);
            w.f32(p.left_value);
            w.f32(p.right_value);
            w.bytes(&p.meta.struct_tail);
            w.end(m);
            c.child(w);
            write_sector(&p.left, format, sets, engine, w)?;
            c.child(w);
            write_sector(&p.right, format, sets, engine, w)?;
            c.finish(w);
        }
        Sector::Atomic(a) => {
            let native = format & flags::NATIVE != 0;
            let n = a.vertex_count();
            if !native {
                let ok = a.vertices.len() == n
                    && a.normals.as_ref().map_or(0, Vec::len)
                        == n * usize::from(format & flags::NORMALS != 0)
                    && a.prelit.as_ref().map_or(0, Vec::len)
                        == n * usize::from(format & flags::PRELIT != 0)
                    && a.tex_coords.len() == sets
                    && a.tex_coords.iter().all(|t| t.len() == n)
                    && a.triangles_raw.len() == a.triangle_count();
                if !ok {
                    return Err(Error::usage(
                        "world sector arrays do not match its counts and the world format",
                    ));
                }
            }
            let mut c = w.container(ATOMIC_SECTOR, a.meta.library_id, &a.meta.layout);
            c.child(w);
            let m = w.begin(STRUCT, a.meta.struct_id);
            w.i32(a.mat_list_window_base);
            w.i32(a.num_triangles);
            w.i32(a.num_vertices);
            w.v3d(a.inf);
            w.v3d(a.sup);
            w.u32(a.coll_sector_present);
            w.u32(a.unused);
            if !native {
                w.v3d_array(&a.vertices);
                if let Some(ns) = &a.normals {
                    w.records(ns, |q| *q);
                }
                if let Some(p) = &a.prelit {
                    w.rgba_array(p);
                }
                for t in &a.tex_coords {
                    w.tex_coords_array(t);
                }
                w.u16x4_array(&a.triangles_raw);
            }
            w.bytes(&a.meta.struct_tail);
            w.end(m);
            c.child(w);
            engine.world_sector.write_extension(a, w)?;
            c.finish(w);
        }
    }
    Ok(())
}
