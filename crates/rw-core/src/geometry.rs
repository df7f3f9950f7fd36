//! RpGeometry, RpMorphTarget and RpTriangle (User Guide Volume I, §13.4–13.5): the geometry
//! chunk (0x0F, L-8) with its format flags, prelight colours, texture coordinate sets,
//! triangles, morph targets and material list (`RpGeometryStreamRead/Write/GetSize`).

use crate::atomic::Interpolator;
use crate::engine::Engine;
use crate::error::{Error, Result};
use crate::material::MaterialList;
use crate::mesh::{MeshHeader, MeshOwner};
use crate::plugin::Extension;
use crate::stream::ids::{EXTENSION, GEOMETRY, MATLIST, STRUCT};
use crate::stream::{ChunkRef, ContainerReader, LibraryId, Meta, ReadCtx, Reader, Writer};
use crate::types::{BBox, Rgba, RwMatrix, Sphere, SurfaceProperties, TexCoords, V3d};

/// `RpGeometryFlag` values (bits 0–7 of the format word) and the native bits.
pub mod flags {
    /// `rpGEOMETRYTRISTRIP`.
    pub const TRISTRIP: u32 = 0x01;
    /// `rpGEOMETRYPOSITIONS`.
    pub const POSITIONS: u32 = 0x02;
    /// `rpGEOMETRYTEXTURED`.
    pub const TEXTURED: u32 = 0x04;
    /// `rpGEOMETRYPRELIT`.
    pub const PRELIT: u32 = 0x08;
    /// `rpGEOMETRYNORMALS`.
    pub const NORMALS: u32 = 0x10;
    /// `rpGEOMETRYLIGHT`.
    pub const LIGHT: u32 = 0x20;
    /// `rpGEOMETRYMODULATEMATERIALCOLOR`.
    pub const MODULATE_MATERIAL_COLOR: u32 = 0x40;
    /// `rpGEOMETRYTEXTURED2`.
    pub const TEXTURED2: u32 = 0x80;
    /// `rpGEOMETRYNATIVE`.
    pub const NATIVE: u32 = 0x0100_0000;
    /// `rpGEOMETRYNATIVEINSTANCE`.
    pub const NATIVE_INSTANCE: u32 = 0x0200_0000;
}

/// `RpGeometryLockMode` values.
pub mod lock {
    /// `rpGEOMETRYLOCKPOLYGONS`.
    pub const POLYGONS: u32 = 0x01;
    /// `rpGEOMETRYLOCKVERTICES`.
    pub const VERTICES: u32 = 0x02;
    /// `rpGEOMETRYLOCKNORMALS`.
    pub const NORMALS: u32 = 0x04;
    /// `rpGEOMETRYLOCKPRELIGHT`.
    pub const PRELIGHT: u32 = 0x08;
    /// `rpGEOMETRYLOCKTEXCOORDS1` (sets 2–8 follow at 0x20 … 0x800).
    pub const TEXCOORDS1: u32 = 0x10;
    /// `rpGEOMETRYLOCKALL`.
    pub const ALL: u32 = 0xFFF;
}

/// `rwMAXTEXTURECOORDS`.
pub const MAX_TEX_COORD_SETS: usize = 8;
/// Largest vertex count u16 indices can address (R-GE-11).
pub const MAX_VERTICES: i32 = 65536;

/// The number of texture coordinate sets a format word asks for (R-GE-2): bits 16–23 if
/// non-zero, else 2 for TEXTURED2, else 1 for TEXTURED, else 0. More than 8 is an error.
pub fn tex_coord_sets(format: u32) -> std::result::Result<usize, String> {
    let bits = ((format >> 16) & 0xFF) as usize;
    let n = if bits != 0 {
        bits
    } else if format & flags::TEXTURED2 != 0 {
        2
    } else if format & flags::TEXTURED != 0 {
        1
    } else {
        0
    };
    if n > MAX_TEX_COORD_SETS {
        return Err(format!("{n} texture coordinate sets (at most 8)"));
    }
    Ok(n)
}

/// `RpTriangle`: three vertex indices (counter-clockwise front face) and a material slot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Triangle {
    /// `vertIndex`.
    pub vertices: [u16; 3],
    /// `matIndex`: slot in the geometry's material list.
    pub material: u16,
}

/// `RpMorphTarget`: one key shape of a geometry.
#[derive(Debug, Clone, PartialEq)]
pub struct MorphTarget {
    /// `RpMorphTargetGetBoundingSphere`, `RpMorphTargetSetBoundingSphere`: as stored, never recomputed (R-GE-6).
    pub bounding_sphere: Sphere,
    /// The stored "has vertices" word (R-GE-3).
    pub has_vertices: i32,
    /// The stored "has normals" word.
    pub has_normals: i32,
    /// `RpMorphTargetGetVertices`.
    pub vertices: Vec<V3d>,
    /// `RpMorphTargetGetVertexNormals` (empty when absent).
    pub normals: Vec<V3d>,
}

impl MorphTarget {
    /// `RpMorphTargetCalcBoundingSphere`: centre at the middle of the vertices' box, radius
    /// the largest distance from it (R-GE-6).
    pub fn calc_bounding_sphere(&self) -> Sphere {
        let Some(b) = BBox::calculate(&self.vertices) else {
            return Sphere::default();
        };
        let center = (b.sup + b.inf) * 0.5;
        let radius = self
            .vertices
            .iter()
            .map(|v| v.distance_squared(center))
            .fold(0.0f32, f32::max)
            .sqrt();
        Sphere { center, radius }
    }
}

/// `RpGeometry` (`RpGeometryDestroy` = `Drop`; geometries shared between atomics are
/// referenced by index in the clump's geometry list, `RpGeometryAddRef`).
#[derive(Debug, Clone)]
pub struct Geometry {
    /// Stamps, unexpected children, struct tail.
    pub meta: Meta,
    /// The raw format word: flags (bits 0–7), texture set count (16–23), native bits.
    pub format: u32,
    /// Stored triangle count (meaningful on its own for native geometry).
    pub num_triangles: i32,
    /// Stored vertex count (meaningful on its own for native geometry).
    pub num_vertices: i32,
    /// Surface properties of pre-3.4 streams (R-VG-6).
    pub surface_props: Option<SurfaceProperties>,
    /// `RpGeometryGetPreLightColors` (shared by all morph targets).
    pub prelit: Option<Vec<Rgba>>,
    /// `RpGeometryGetVertexTexCoords`: one array per set.
    pub tex_coords: Vec<Vec<TexCoords>>,
    /// `RpGeometryGetTriangles` (`RpGeometryTriangleSetVertexIndices`,
    /// `RpGeometryTriangleSetMaterial` write its entries).
    pub triangles: Vec<Triangle>,
    /// Morph targets (at least one; `RpGeometryGetMorphTarget`).
    pub morph_targets: Vec<MorphTarget>,
    /// The material list.
    pub materials: MaterialList,
    /// Plugin data: BinMesh ([`MeshHeader`]), native data, skin, morph, …
    pub extension: Extension,
    /// Current lock flags ([`lock`]); not streamed. New geometries start locked (ALL).
    pub lock_mode: u32,
}

crate::impl_has_extension!(Geometry);

impl MeshOwner for Geometry {
    fn is_native(&self) -> bool {
        self.is_native()
    }
    fn vertex_count(&self) -> usize {
        self.num_vertices.max(0) as usize
    }
    fn material_count(&self) -> usize {
        self.materials.len()
    }
}

impl Geometry {
    /// `RpGeometryCreate(numVerts, numTris, format)`: arrays allocated per the flags, one
    /// morph target; new geometries carry the texture set count in bits 16–23.
    pub fn new(num_vertices: usize, num_triangles: usize, format: u32) -> Result<Geometry> {
        let lib = LibraryId::DEFAULT;
        let sets = tex_coord_sets(format).map_err(Error::usage)?;
        if num_vertices > MAX_VERTICES as usize {
            return Err(Error::usage("more than 65536 vertices"));
        }
        let format = (format & !0x00FF_0000) | ((sets as u32) << 16);
        Ok(Geometry {
            meta: Meta::new(lib),
            format,
            num_triangles: num_triangles as i32,
            num_vertices: num_vertices as i32,
            surface_props: None,
            prelit: (format & flags::PRELIT != 0).then(|| vec![Rgba::default(); num_vertices]),
            tex_coords: vec![vec![TexCoords::default(); num_vertices]; sets],
            triangles: vec![
                Triangle {
                    vertices: [0; 3],
                    material: 0
                };
                num_triangles
            ],
            morph_targets: vec![MorphTarget {
                bounding_sphere: Sphere::default(),
                has_vertices: 1,
                has_normals: i32::from(format & flags::NORMALS != 0),
                vertices: vec![V3d::ZERO; num_vertices],
                normals: if format & flags::NORMALS != 0 {
                    vec![V3d::ZERO; num_vertices]
                } else {
                    Vec::new()
                },
            }],
            materials: MaterialList::new(lib),
            extension: Extension::new(lib),
            lock_mode: lock::ALL,
        })
    }

    /// `RpGeometryLock`: adds `mode` to the lock flags.
    pub fn lock(&mut self, mode: u32) {
        self.lock_mode |= mode & lock::ALL;
    }

    /// `RpGeometryUnlock`: rebuilds the mesh header when the polygons were locked (R-GE-8)
    /// and recomputes nothing else.
    pub fn unlock(&mut self) {
        if self.lock_mode & lock::POLYGONS != 0 {
            self.rebuild_meshes();
        }
        self.lock_mode = 0;
    }

    /// `RpGeometryAddMorphTargets` / `RpGeometryAddMorphTarget`: appends `n` targets with vertices (and normals when the
    /// geometry has NORMALS), copying nothing; returns the index of the first.
    pub fn add_morph_targets(&mut self, n: usize) -> usize {
        let first = self.morph_targets.len();
        let nv = self.vertex_count();
        let normals = self.format & flags::NORMALS != 0;
        for _ in 0..n {
            self.morph_targets.push(MorphTarget {
                bounding_sphere: Sphere::default(),
                has_vertices: 1,
                has_normals: i32::from(normals),
                vertices: vec![V3d::ZERO; nv],
                normals: if normals {
                    vec![V3d::ZERO; nv]
                } else {
                    Vec::new()
                },
            });
        }
        first
    }

    /// `RpGeometryRemoveMorphTarget`: the last target cannot be removed (R-GE-10).
    pub fn remove_morph_target(&mut self, i: usize) -> Result<()> {
        if self.morph_targets.len() <= 1 || i >= self.morph_targets.len() {
            return Err(Error::usage(format!(
                "cannot remove morph target {i} of {}",
                self.morph_targets.len()
            )));
        }
        self.morph_targets.remove(i);
        Ok(())
    }

    /// `RtGeometryCalculateVertexNormals`: each vertex normal is the angle-weighted average
    /// of the normals of the triangles around it, unit length (zero where no triangle uses
    /// the vertex), for every morph target; sets the NORMALS flag.
    pub fn calculate_vertex_normals(&mut self) {
        for t in &mut self.morph_targets {
            let mut acc = vec![V3d::ZERO; t.vertices.len()];
            for tri in &self.triangles {
                let [a, b, c] = tri.vertices.map(usize::from);
                let (Some(&pa), Some(&pb), Some(&pc)) =
                    (t.vertices.get(a), t.vertices.get(b), t.vertices.get(c))
                else {
                    continue;
                };
                let n = (pb - pa).cross(pc - pa).normalize_or_zero();
                for (i, p, q, r) in [(a, pa, pb, pc), (b, pb, pc, pa), (c, pc, pa, pb)] {
                    let angle = (q - p).angle_between(r - p);
                    if angle.is_finite() {
                        acc[i] += n * angle;
                    }
                }
            }
            t.normals = acc.into_iter().map(V3d::normalize_or_zero).collect();
            t.has_normals = 1;
        }
        self.format |= flags::NORMALS;
    }

    /// `RpGeometryGetFlags`: bits 0–7 of the format word.
    pub fn flags(&self) -> u32 {
        self.format & 0xFF
    }

    /// `RpGeometrySetFlags`: changes bits 0–7 only.
    pub fn set_flags(&mut self, f: u32) {
        self.format = (self.format & !0xFF) | (f & 0xFF);
    }

    /// The morph targets an `RpInterpolator` blends (R-MO-10): `(start, end)`, or
    /// `(start, start)` when they are equal, or `(0, 0)` when either index is past the
    /// geometry's targets (no interpolation). `None` for a geometry without targets.
    pub fn interpolation_targets(&self, ip: &Interpolator) -> Option<(usize, usize)> {
        let n = self.morph_targets.len();
        let (s, e) = (ip.start_morph_target as usize, ip.end_morph_target as usize);
        if n == 0 {
            None
        } else if s >= n || e >= n {
            Some((0, 0))
        } else {
            Some((s, e))
        }
    }

    /// The interpolated bounding sphere of an atomic with interpolator `ip` (R-MO-10, as
    /// `RpAtomicGetBoundingSphere` of a morphing atomic): centre and radius lerped
    /// component-wise from the start to the end target's stored sphere with
    /// `f = value / scale`, not clamped (see [`Geometry::interpolation_targets`]).
    pub fn interpolated_bounding_sphere(&self, ip: &Interpolator) -> Option<Sphere> {
        let (s, e) = self.interpolation_targets(ip)?;
        let start = self.morph_targets[s].bounding_sphere;
        if s == e {
            return Some(start);
        }
        let end = self.morph_targets[e].bounding_sphere;
        let f = ip.position;
        Some(Sphere {
            center: start.center + (end.center - start.center) * f,
            radius: start.radius + (end.radius - start.radius) * f,
        })
    }

    /// Whether the geometry is platform native (`rpGEOMETRYNATIVE`).
    pub fn is_native(&self) -> bool {
        self.format & flags::NATIVE != 0
    }

    /// `RpGeometryGetNumTexCoordSets`.
    pub fn num_tex_coord_sets(&self) -> usize {
        self.tex_coords.len()
    }

    /// `RpGeometryGetNumVertices`.
    pub fn vertex_count(&self) -> usize {
        self.num_vertices.max(0) as usize
    }

    /// `RpGeometryGetNumMorphTargets`.
    pub fn num_morph_targets(&self) -> usize {
        self.morph_targets.len()
    }

    /// The BinMesh plugin data; its meshes are what `RpGeometryForAllMeshes` visits.
    pub fn mesh_header(&self) -> Option<&MeshHeader> {
        self.extension.get::<MeshHeader>()
    }

    /// `RpGeometryUnlock` after a polygon lock: rebuilds the mesh header from the triangles,
    /// grouped by ascending material, as strips when TRISTRIP is set (R-GE-8).
    pub fn rebuild_meshes(&mut self) {
        let tris: Vec<([u32; 3], i32)> = self
            .triangles
            .iter()
            .map(|t| (t.vertices.map(u32::from), i32::from(t.material)))
            .collect();
        let h = MeshHeader::from_triangles(&tris, self.format & flags::TRISTRIP != 0);
        self.extension
            .set(crate::stream::ids::BIN_MESH, Box::new(h));
    }

    /// `RpGeometryTransform`: transforms every morph target's vertices (as points) and
    /// normals (as vectors, renormalised) and recomputes their bounding spheres.
    pub fn transform(&mut self, m: &RwMatrix) {
        for t in &mut self.morph_targets {
            for v in &mut t.vertices {
                *v = m.transform_point(*v);
            }
            for n in &mut t.normals {
                *n = m.transform_vector(*n).normalize_or_zero();
            }
            t.bounding_sphere = t.calc_bounding_sphere();
        }
    }

    /// `RpGeometryStreamRead`.
    pub fn read(c: &ChunkRef<'_>, ctx: &mut ReadCtx<'_>) -> Result<Geometry> {
        let mut cr = ContainerReader::new(c);
        let s = cr.find_struct()?;
        let mut g = ctx.scope("struct", |ctx| read_struct(&s, c, ctx))?;
        let ml = cr.find(MATLIST, "material list")?;
        g.materials = ctx.scope("material list", |ctx| MaterialList::read(&ml, ctx))?;
        if let Some(sp) = g.surface_props {
            for m in &mut g.materials.materials {
                if m.surface_props.is_none() {
                    m.inherited_surface_props = Some(sp);
                }
            }
        }
        let slots = g.materials.len();
        if let Some(i) = g
            .triangles
            .iter()
            .position(|t| usize::from(t.material) >= slots)
        {
            return Err(Error::invalid(
                s.payload_offset,
                format!(
                    "triangle {i} material {} outside the {slots} material slots",
                    g.triangles[i].material
                ),
            )
            .within("struct"));
        }
        let ext = cr.find(EXTENSION, "extension")?;
        let engine = ctx.engine;
        ctx.scope("extension", |ctx| {
            engine.geometry.read_extension(&ext, &mut g, ctx)
        })?;
        g.meta.layout = cr.finish(ctx)?;
        Ok(g)
    }

    /// `RpGeometryStreamWrite`.
    pub fn write(&self, engine: &Engine, w: &mut Writer) -> Result<()> {
        // R-VG-6: the reader takes surface props from the Struct iff its version is below
        // 3.4, so any other combination would write a Struct that reads back differently.
        if self.surface_props.is_some() != (self.meta.struct_id.version() < 0x34000) {
            return Err(Error::usage(format!(
                "geometry surface properties are streamed exactly when the struct version is \
                 below 3.4.0.0 (struct stamped {:?})",
                self.meta.struct_id
            )));
        }
        let native = self.is_native();
        let nv = self.vertex_count();
        if !native {
            self.check_arrays(nv)?;
        }
        let mut c = w.container(GEOMETRY, self.meta.library_id, &self.meta.layout);
        c.child(w);
        let m = w.begin(STRUCT, self.meta.struct_id);
        w.u32(self.format);
        if native {
            w.i32(self.num_triangles);
        } else {
            w.i32(self.triangles.len() as i32);
        }
        w.i32(self.num_vertices);
        w.i32(self.morph_targets.len() as i32);
        if let Some(sp) = &self.surface_props {
            w.surface_props(sp);
        }
        if !native {
            if let Some(p) = &self.prelit {
                w.rgba_array(p);
            }
            for set in &self.tex_coords {
                w.tex_coords_array(set);
            }
            w.records(&self.triangles, |t| {
                let [v0, v1, v2] = t.vertices.map(u16::to_le_bytes);
                let m = t.material.to_le_bytes();
                [v1[0], v1[1], v0[0], v0[1], m[0], m[1], v2[0], v2[1]]
            });
        }
        for t in &self.morph_targets {
            w.sphere(&t.bounding_sphere);
            w.i32(t.has_vertices);
            w.i32(t.has_normals);
            if !native {
                if t.has_vertices != 0 {
                    w.v3d_array(&t.vertices);
                }
                if t.has_normals != 0 {
                    w.v3d_array(&t.normals);
                }
            }
        }
        w.bytes(&self.meta.struct_tail);
        w.end(m);
        c.child(w);
        self.materials.write(engine, w)?;
        c.child(w);
        engine.geometry.write_extension(self, w)?;
        c.finish(w);
        Ok(())
    }

    /// Checks that every array has the vertex count and every index is in range before
    /// writing (an edited geometry must still be a valid stream).
    fn check_arrays(&self, nv: usize) -> Result<()> {
        let bad = |what: &str| Err(Error::usage(format!("geometry {what}")));
        if self.prelit.as_ref().is_some_and(|p| p.len() != nv) {
            return bad("prelight colours do not match the vertex count");
        }
        if self.tex_coords.iter().any(|s| s.len() != nv) {
            return bad("texture coordinates do not match the vertex count");
        }
        if self.tex_coords.len() != tex_coord_sets(self.format).unwrap_or(usize::MAX) {
            return bad("texture coordinate sets do not match the format word");
        }
        if self.prelit.is_some() != (self.format & flags::PRELIT != 0) {
            return bad("prelight colours do not match the PRELIT flag");
        }
        for t in &self.morph_targets {
            if (t.has_vertices != 0 && t.vertices.len() != nv)
                || (t.has_normals != 0 && t.normals.len() != nv)
            {
                return bad("morph target arrays do not match the vertex count");
            }
        }
        if self
            .triangles
            .iter()
            .any(|t| t.vertices.iter().any(|&v| usize::from(v) >= nv))
        {
            return bad("triangle vertex index out of range");
        }
        Ok(())
    }
}

fn read_struct(s: &ChunkRef<'_>, c: &ChunkRef<'_>, ctx: &mut ReadCtx<'_>) -> Result<Geometry> {
    let mut r = s.reader();
    let format = r.u32()?;
    let nt = r.i32()?;
    let nv = r.i32()?;
    let nmt = r.i32()?;
    if !(0..=MAX_VERTICES).contains(&nv) {
        return Err(r.invalid(format!("vertex count {nv} outside 0..=65536")));
    }
    if nt < 0 {
        return Err(r.invalid(format!("negative triangle count {nt}")));
    }
    if nmt < 1 {
        return Err(r.invalid(format!("{nmt} morph targets (at least 1)")));
    }
    let surface_props = if s.version() < 0x34000 {
        Some(r.surface_props()?)
    } else {
        None
    };
    let sets = tex_coord_sets(format).map_err(|m| r.invalid(m))?;
    let native = format & flags::NATIVE != 0;
    let n = nv as usize;
    let mut prelit = None;
    let mut tex_coords = Vec::new();
    let mut triangles = Vec::new();
    if !native {
        if format & flags::PRELIT != 0 {
            r.check_count("prelight colours", nv.into(), 4)?;
            prelit = Some(r.rgba_array(n)?);
        }
        for _ in 0..sets {
            r.check_count("texture coordinates", nv.into(), 8)?;
            tex_coords.push(r.tex_coords_array(n)?);
        }
        let at = r.offset();
        let k = r.check_count("triangles", nt.into(), 8)?;
        triangles = r.records_with(k, |a: &[u8; 8]| {
            let q = |i: usize| u16::from_le_bytes([a[2 * i], a[2 * i + 1]]);
            Triangle {
                vertices: [q(1), q(0), q(3)],
                material: q(2),
            }
        })?;
        if let Some(i) = triangles
            .iter()
            .position(|t| t.vertices.iter().any(|&v| i32::from(v) >= nv))
        {
            return Err(Error::invalid(
                at + 8 * i as u64,
                format!("triangle {i} vertex index not below {nv} vertices"),
            ));
        }
    }
    let k = r.check_count("morph targets", nmt.into(), 24)?;
    let mut morph_targets = Vec::with_capacity(k);
    for _ in 0..k {
        morph_targets.push(read_morph_target(&mut r, n, native)?);
    }
    let struct_tail = ctx.struct_tail(&mut r);
    Ok(Geometry {
        meta: Meta::read(c, s, struct_tail),
        format,
        num_triangles: nt,
        num_vertices: nv,
        surface_props,
        prelit,
        tex_coords,
        triangles,
        morph_targets,
        materials: MaterialList::new(c.library_id),
        extension: Extension::default(),
        lock_mode: 0,
    })
}

fn read_morph_target(r: &mut Reader<'_>, n: usize, native: bool) -> Result<MorphTarget> {
    let bounding_sphere = r.sphere()?;
    let has_vertices = r.i32()?;
    let has_normals = r.i32()?;
    let mut t = MorphTarget {
        bounding_sphere,
        has_vertices,
        has_normals,
        vertices: Vec::new(),
        normals: Vec::new(),
    };
    if !native {
        if has_vertices != 0 {
            r.check_count("vertices", n as i64, 12)?;
            t.vertices = r.v3d_array(n)?;
        }
        if has_normals != 0 {
            r.check_count("normals", n as i64, 12)?;
            t.normals = r.v3d_array(n)?;
        }
    }
    Ok(t)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// AT-20 (R-GE-2): texture coordinate set counts from the format word.
    #[test]
    fn at_20_tex_coord_sets() {
        assert_eq!(tex_coord_sets(0x0002_00F0), Ok(2));
        assert_eq!(tex_coord_sets(0x30), Ok(0));
        assert_eq!(tex_coord_sets(0x04), Ok(1));
        assert_eq!(tex_coord_sets(0x80), Ok(2));
        assert_eq!(tex_coord_sets(0x0003_0004), Ok(3));
        assert!(tex_coord_sets(0x0009_0004).is_err());
    }

    /// R-GE-8: unlocking after a polygon lock rebuilds the meshes from the triangles; the
    /// vertex normals of a flat square point along its face normal.
    #[test]
    fn r_ge_8_unlock_rebuilds_meshes_and_normals() {
        let mut g = Geometry::new(4, 2, 0).unwrap();
        let t = &mut g.morph_targets[0];
        t.vertices = vec![V3d::ZERO, V3d::X, V3d::new(1.0, 1.0, 0.0), V3d::Y];
        g.triangles[0] = Triangle {
            vertices: [0, 1, 2],
            material: 0,
        };
        g.triangles[1] = Triangle {
            vertices: [0, 2, 3],
            material: 0,
        };
        assert!(g.mesh_header().is_none());
        g.unlock();
        let h = g
            .mesh_header()
            .expect("unlock after a polygon lock builds meshes");
        assert_eq!(h.meshes[0].indices, vec![0, 1, 2, 0, 2, 3]);
        g.calculate_vertex_normals();
        for n in &g.morph_targets[0].normals {
            assert!((*n - V3d::Z).length() < 1e-6);
        }
        g.lock(lock::VERTICES);
        g.triangles.pop();
        g.unlock();
        assert_eq!(
            g.mesh_header().unwrap().total_indices(),
            6,
            "no polygon lock: meshes kept"
        );
        assert_eq!(g.add_morph_targets(2), 1);
        assert!(g.remove_morph_target(5).is_err());
        g.remove_morph_target(1).unwrap();
        assert_eq!(g.morph_targets.len(), 2);
    }

    /// AT-22 (R-GE-6): the bounding sphere of a unit cube, and after scaling by 2.
    #[test]
    fn at_22_bounding_sphere() {
        let mut g = Geometry::new(8, 0, flags::NORMALS).unwrap();
        let mut i = 0;
        for x in [-0.5f32, 0.5] {
            for y in [-0.5f32, 0.5] {
                for z in [-0.5f32, 0.5] {
                    g.morph_targets[0].vertices[i] = V3d::new(x, y, z);
                    g.morph_targets[0].normals[i] = V3d::new(x, y, z).normalize();
                    i += 1;
                }
            }
        }
        let s = g.morph_targets[0].calc_bounding_sphere();
        assert_eq!(s.center, V3d::ZERO);
        assert_eq!(s.radius.to_bits(), 0.866_025_4f32.to_bits());
        let scale = RwMatrix {
            right: V3d::X * 2.0,
            up: V3d::Y * 2.0,
            at: V3d::Z * 2.0,
            pos: V3d::ZERO,
            flags: 0,
        };
        g.transform(&scale);
        assert!((g.morph_targets[0].bounding_sphere.radius - 1.732_050_8).abs() < 1e-6);
        for n in &g.morph_targets[0].normals {
            assert!((n.length() - 1.0).abs() < 1e-6);
        }
    }
}
