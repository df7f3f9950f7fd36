//! RpClump (User Guide Volume I, §13.2–13.3): the clump chunk (0x10, L-5) with its frame
//! list, geometry list, atomics, lights and cameras (`RpClumpStreamRead/Write/GetSize`).

use crate::atomic::Atomic;
use crate::camera::Camera;
use crate::engine::Engine;
use crate::error::{Error, Result, ResultExt};
use crate::frame::{FrameId, Frames};
use crate::frame_list::FrameList;
use crate::geometry::Geometry;
use crate::light::Light;
use crate::plugin::Extension;
use crate::stream::ids::{
    ATOMIC, CAMERA, CLUMP, EXTENSION, FRAMELIST, GEOMETRY, GEOMETRY_LIST, LIGHT, STRUCT,
};
use crate::stream::{ChunkRef, ContainerReader, LibraryId, Meta, ReadCtx, Reader, Writer};
use crate::types::Sphere;

/// Fewest bytes a valid atomic chunk takes inside its clump: its header, a Struct of at least
/// 12 bytes and an empty Extension. Atomic counts are checked against it (R-ST-14), so the
/// atomics reserved for a count never take more than ~12 × the clump's size.
const MIN_ATOMIC_CHUNK: usize = 3 * 12 + 12;

/// Fewest bytes a valid geometry chunk takes inside a geometry list: its header, a Struct with
/// the 16-byte header and one 24-byte morph target, a material list with a 4-byte Struct and an
/// empty Extension (R-ST-14).
const MIN_GEOMETRY_CHUNK: usize = 12 + (12 + 16 + 24) + (12 + 12 + 4) + 12;

/// The geometry list chunk (0x1A, L-7).
#[derive(Debug, Clone)]
pub struct GeometryList {
    /// Stamps, unexpected children, struct tail.
    pub meta: Meta,
    /// Geometries in stream order; atomics refer to them by index.
    pub geometries: Vec<Geometry>,
}

/// A light or camera of a clump with the Struct chunk (frame index) that precedes it (R-AC-3).
#[derive(Debug, Clone)]
pub struct Attached<T> {
    /// Stamp of the preceding Struct chunk.
    pub struct_id: LibraryId,
    /// Index of the frame the object hangs from (`RpLightSetFrame`, `RwCameraSetFrame`).
    pub frame: i32,
    /// Bytes after the frame index in the preceding Struct (P-17).
    pub struct_tail: Vec<u8>,
    /// The light or camera.
    pub object: T,
}

/// The objects attached to one frame (`RwFrameForAllObjects`), as indices into the clump's
/// atomics, lights and cameras.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct FrameObjects {
    /// Atomic indices.
    pub atomics: Vec<usize>,
    /// Light indices.
    pub lights: Vec<usize>,
    /// Camera indices.
    pub cameras: Vec<usize>,
}

/// `RpClump`.
#[derive(Debug, Clone)]
pub struct Clump {
    /// Stamps, unexpected children, struct tail.
    pub meta: Meta,
    /// Whether the Struct holds light and camera counts (12 bytes; 4 before 3.3, R-VG-5).
    pub has_light_camera_counts: bool,
    /// Stamps and layout of the frame list chunk.
    pub frame_list_meta: Meta,
    /// The frames (`RwFrame` hierarchy with LTMs and dirty flags); frames read from a file
    /// have `FrameId(i)` = their index in the frame list, frame 0 is the clump's frame
    /// (`RpClumpGetFrame`, `RpClumpSetFrame`). Atomics, lights and cameras refer to frames by that index.
    pub frames: Frames,
    /// The geometry list (absent in streams before 3.4, where atomics carry their geometry).
    pub geometry_list: Option<GeometryList>,
    /// `RpClumpForAllAtomics`, `RpClumpGetNumAtomics`, `RpClumpAddAtomic`: in file order.
    pub atomics: Vec<Atomic>,
    /// `RpClumpForAllLights`, `RpClumpAddLight`: in file order.
    pub lights: Vec<Attached<Light>>,
    /// `RpClumpForAllCameras`, `RpClumpAddCamera`: in file order.
    pub cameras: Vec<Attached<Camera>>,
    /// Plugin data.
    pub extension: Extension,
}

crate::impl_has_extension!(Clump);

impl Clump {
    /// `RpClumpCreate`: an empty 3.7 clump.
    pub fn new(library_id: LibraryId) -> Clump {
        Clump {
            meta: Meta::new(library_id),
            has_light_camera_counts: true,
            frame_list_meta: Meta::new(library_id),
            frames: Frames::new(),
            geometry_list: Some(GeometryList {
                meta: Meta::new(library_id),
                geometries: Vec::new(),
            }),
            atomics: Vec::new(),
            lights: Vec::new(),
            cameras: Vec::new(),
            extension: Extension::new(library_id),
        }
    }

    /// The geometries of the geometry list (empty before 3.4).
    pub fn geometries(&self) -> &[Geometry] {
        self.geometry_list
            .as_ref()
            .map_or(&[][..], |g| &g.geometries[..])
    }

    /// The geometries, mutable.
    pub fn geometries_mut(&mut self) -> &mut [Geometry] {
        self.geometry_list
            .as_mut()
            .map_or(&mut [][..], |g| &mut g.geometries[..])
    }

    /// `RwFrameForAllObjects` for `frame`: the indices of the atomics, lights and cameras
    /// attached to it.
    pub fn frame_objects(&self, frame: FrameId) -> FrameObjects {
        let on = |f: i32| i64::from(f) == frame.index() as i64;
        FrameObjects {
            atomics: (0..self.atomics.len())
                .filter(|&i| on(self.atomics[i].frame))
                .collect(),
            lights: (0..self.lights.len())
                .filter(|&i| on(self.lights[i].frame))
                .collect(),
            cameras: (0..self.cameras.len())
                .filter(|&i| on(self.cameras[i].frame))
                .collect(),
        }
    }

    /// `RpAtomicGetGeometry` for atomic `i`: from the geometry list, or inline (pre-3.4).
    pub fn atomic_geometry(&self, i: usize) -> Option<&Geometry> {
        let a = self.atomics.get(i)?;
        if let Some(g) = &a.inline_geometry {
            return Some(g);
        }
        self.geometries().get(usize::try_from(a.geometry).ok()?)
    }

    /// The frame list to write (`_rwFrameListStreamWrite`): the live frames in id order
    /// when every parent precedes its children (frames read from a file keep their order,
    /// R-FR-9), else laid out anew from each root in RenderWare's order. Also returns, per
    /// frame id, its index in the written list.
    pub fn frame_list(&self) -> Result<(FrameList, Vec<Option<usize>>)> {
        let ids: Vec<FrameId> = self.frames.ids().collect();
        let in_order = ids.iter().all(|&id| {
            self.frames
                .get(id)
                .and_then(|f| f.parent())
                .is_none_or(|p| p < id)
        });
        let order = if in_order {
            ids
        } else {
            let mut order = Vec::new();
            for root in self.frames.roots().collect::<Vec<_>>() {
                order.extend(self.frames.stream_order(root)?);
            }
            order
        };
        let records = self
            .frames
            .to_records(&order)?
            .into_iter()
            .map(|r| crate::frame::FrameRecord {
                matrix: *r.matrix,
                parent: r.parent,
                stream_flags: r.stream_flags,
                extension: r.extension.clone(),
            })
            .collect();
        let mut remap = vec![None; order.iter().map(|f| f.index() + 1).max().unwrap_or(0)];
        for (i, f) in order.iter().enumerate() {
            remap[f.index()] = Some(i);
        }
        Ok((
            FrameList {
                meta: self.frame_list_meta.clone(),
                frames: records,
            },
            remap,
        ))
    }

    /// `_rwFrameSyncDirty` for this clump's frames (R-FR-6): recomputes stale LTMs and marks
    /// the world bounding spheres of atomics on resynchronised frames for recomputation.
    pub fn sync_dirty(&mut self) {
        let synced = self.frames.sync_dirty();
        for a in &mut self.atomics {
            if synced
                .iter()
                .any(|f| f.index() as i64 == i64::from(a.frame))
            {
                a.world_sphere = None;
            }
        }
    }

    /// `RpAtomicGetBoundingSphere` for atomic `i`: its geometry's morph-target sphere, or
    /// the component-wise lerp of the interpolator's start and end targets (R-AC-4, R-MO-10:
    /// [`Geometry::interpolated_bounding_sphere`]).
    pub fn atomic_bounding_sphere(&self, i: usize) -> Option<Sphere> {
        let a = self.atomics.get(i)?;
        if let Some(s) = a.bounding_sphere {
            return Some(s);
        }
        self.atomic_geometry(i)?
            .interpolated_bounding_sphere(&a.interpolator)
    }

    /// `RpAtomicGetWorldBoundingSphere` for atomic `i` (R-AC-4): the object sphere's centre
    /// through the frame's LTM, the radius scaled by the LTM's largest row length. Cached
    /// until a frame sync marks it dirty.
    pub fn atomic_world_bounding_sphere(&mut self, i: usize) -> Result<Sphere> {
        let sphere_dirty = self.atomics.get(i).is_some_and(|a| {
            a.interpolator.flags & crate::atomic::interpolator_flags::DIRTY_SPHERE != 0
        });
        if let Some(s) = self.atomics.get(i).and_then(|a| a.world_sphere) {
            if !sphere_dirty && self.frames.dirty_roots().is_empty() {
                return Ok(s);
            }
        }
        let sphere = self
            .atomic_bounding_sphere(i)
            .ok_or_else(|| Error::usage(format!("atomic {i} has no geometry")))?;
        let frame = self.atomics[i].frame;
        let ltm = self.frames.get_ltm(FrameId(frame.max(0) as u32))?;
        let scale = ltm.right.length().max(ltm.up.length()).max(ltm.at.length());
        let world = Sphere {
            center: ltm.transform_point(sphere.center),
            radius: sphere.radius * scale,
        };
        let a = &mut self.atomics[i];
        a.world_sphere = Some(world);
        a.interpolator.flags &= !crate::atomic::interpolator_flags::DIRTY_SPHERE;
        Ok(world)
    }

    /// `RpClumpStreamRead`.
    pub fn read(c: &ChunkRef<'_>, ctx: &mut ReadCtx<'_>) -> Result<Clump> {
        let mut cr = ContainerReader::new(c);
        let s = cr.find_struct()?;
        let (num_atomics, num_lights, num_cameras, has_counts, struct_tail) =
            ctx.scope("struct", |ctx| {
                let mut r = s.reader();
                let na = r.i32()?;
                // Two legal sizes (R-VG-5): 4 bytes, or 12 with light and camera counts.
                let (nl, nc, has) = if r.remaining() >= 8 {
                    (r.i32()?, r.i32()?, true)
                } else {
                    (0, 0, false)
                };
                let body = Reader::new(c.payload, c.payload_offset);
                let na = body.check_count("atomics", na.into(), MIN_ATOMIC_CHUNK)?;
                let nl = body.check_count("lights", nl.into(), 48)?;
                let nc = body.check_count("cameras", nc.into(), 48)?;
                Ok((na, nl, nc, has, ctx.struct_tail(&mut r)))
            })?;
        let fl = cr.find(FRAMELIST, "frame list")?;
        let frame_list = ctx.scope("frame list", |ctx| FrameList::read(&fl, ctx))?;
        let geometry_list = if s.version() >= 0x30400 {
            let gl = cr.find(GEOMETRY_LIST, "geometry list")?;
            Some(ctx.scope("geometry list", |ctx| read_geometry_list(&gl, ctx))?)
        } else {
            None
        };
        let num_frames = frame_list.frames.len();
        let frame_list_meta = frame_list.meta.clone();
        let frames = frame_list.to_frames().map_err(|e| e.within("frame list"))?;
        let num_geometries = geometry_list.as_ref().map_or(0, |g| g.geometries.len());
        let mut atomics = Vec::with_capacity(num_atomics);
        for i in 0..num_atomics {
            let ac = cr.find(ATOMIC, "atomic").within_with(|| format!("[{i}]"))?;
            let a = ctx.scope(format!("atomic[{i}]"), |ctx| {
                let a = Atomic::read(&ac, ctx)?;
                check_index(a.frame, num_frames, "frame", ac.payload_offset + 12)?;
                if a.inline_geometry.is_none() {
                    check_index(
                        a.geometry,
                        num_geometries,
                        "geometry",
                        ac.payload_offset + 16,
                    )?;
                }
                Ok(a)
            })?;
            atomics.push(a);
        }
        let mut lights = Vec::with_capacity(num_lights);
        for i in 0..num_lights {
            let l = ctx.scope(format!("light[{i}]"), |ctx| {
                read_attached(&mut cr, LIGHT, "light", num_frames, ctx, Light::read)
            })?;
            lights.push(l);
        }
        let mut cameras = Vec::with_capacity(num_cameras);
        for i in 0..num_cameras {
            let cam = ctx.scope(format!("camera[{i}]"), |ctx| {
                read_attached(&mut cr, CAMERA, "camera", num_frames, ctx, Camera::read)
            })?;
            cameras.push(cam);
        }
        let ext = cr.find(EXTENSION, "extension")?;
        let mut clump = Clump {
            meta: Meta::read(c, &s, struct_tail),
            has_light_camera_counts: has_counts,
            frame_list_meta,
            frames,
            geometry_list,
            atomics,
            lights,
            cameras,
            extension: Extension::default(),
        };
        let engine = ctx.engine;
        ctx.scope("extension", |ctx| {
            engine.clump.read_extension(&ext, &mut clump, ctx)
        })?;
        clump.meta.layout = cr.finish(ctx)?;
        Ok(clump)
    }

    /// `RpClumpStreamWrite`.
    pub fn write(&self, engine: &Engine, w: &mut Writer) -> Result<()> {
        if !self.has_light_camera_counts && (!self.lights.is_empty() || !self.cameras.is_empty()) {
            return Err(Error::usage(
                "a clump with a 4-byte struct (before 3.3) cannot hold lights or cameras",
            ));
        }
        // R-VG-2: the reader looks for a geometry list iff the Struct version is 3.4 or later.
        if self.geometry_list.is_some() != (self.meta.struct_id.version() >= 0x30400) {
            return Err(Error::usage(format!(
                "a clump has a geometry list exactly when its struct version is 3.4.0.0 or \
                 later (struct stamped {:?})",
                self.meta.struct_id
            )));
        }
        let (frame_list, remap) = self.frame_list()?;
        let num_frames = frame_list.frames.len();
        let frame_index = |f: i32| -> Result<i32> {
            usize::try_from(f)
                .ok()
                .and_then(|f| remap.get(f).copied().flatten())
                .map(|i| i as i32)
                .ok_or_else(|| Error::usage(format!("frame {f} is not among the clump's frames")))
        };
        for (i, a) in self.atomics.iter().enumerate() {
            check_index(frame_index(a.frame)?, num_frames, "frame", 0)
                .within_with(|| format!("atomic[{i}]"))?;
            if a.inline_geometry.is_none() {
                check_index(a.geometry, self.geometries().len(), "geometry", 0)
                    .within_with(|| format!("atomic[{i}]"))?;
            }
        }
        let mut c = w.container(CLUMP, self.meta.library_id, &self.meta.layout);
        c.child(w);
        let m = w.begin(STRUCT, self.meta.struct_id);
        w.i32(self.atomics.len() as i32);
        if self.has_light_camera_counts {
            w.i32(self.lights.len() as i32);
            w.i32(self.cameras.len() as i32);
        }
        w.bytes(&self.meta.struct_tail);
        w.end(m);
        c.child(w);
        frame_list.write(engine, w)?;
        if let Some(gl) = &self.geometry_list {
            c.child(w);
            let mut gc = w.container(GEOMETRY_LIST, gl.meta.library_id, &gl.meta.layout);
            gc.child(w);
            let m = w.begin(STRUCT, gl.meta.struct_id);
            w.i32(gl.geometries.len() as i32);
            w.bytes(&gl.meta.struct_tail);
            w.end(m);
            for g in &gl.geometries {
                gc.child(w);
                g.write(engine, w)?;
            }
            gc.finish(w);
        }
        for a in &self.atomics {
            c.child(w);
            let frame = frame_index(a.frame)?;
            if frame == a.frame {
                a.write(engine, w)?;
            } else {
                let mut moved = a.clone();
                moved.frame = frame;
                moved.write(engine, w)?;
            }
        }
        for l in &self.lights {
            write_attached(&mut c, w, l, frame_index(l.frame)?);
            c.child(w);
            l.object.write(engine, w)?;
        }
        for cam in &self.cameras {
            write_attached(&mut c, w, cam, frame_index(cam.frame)?);
            c.child(w);
            cam.object.write(engine, w)?;
        }
        c.child(w);
        engine.clump.write_extension(self, w)?;
        c.finish(w);
        Ok(())
    }
}

fn check_index(index: i32, count: usize, what: &str, offset: u64) -> Result<()> {
    if index < 0 || index as usize >= count {
        return Err(Error::invalid(
            offset,
            format!("{what} index {index} outside the {count} {what}s"),
        ));
    }
    Ok(())
}

fn read_geometry_list(c: &ChunkRef<'_>, ctx: &mut ReadCtx<'_>) -> Result<GeometryList> {
    let mut cr = ContainerReader::new(c);
    let s = cr.find_struct()?;
    let (n, struct_tail) = ctx.scope("struct", |ctx| {
        let mut r = s.reader();
        let n = r.i32()?;
        let body = Reader::new(c.payload, c.payload_offset);
        let n = body.check_count("geometries", n.into(), MIN_GEOMETRY_CHUNK)?;
        Ok((n, ctx.struct_tail(&mut r)))
    })?;
    let mut geometries = Vec::with_capacity(n);
    for i in 0..n {
        let g = cr
            .find(GEOMETRY, "geometry")
            .within_with(|| format!("[{i}]"))?;
        geometries.push(ctx.scope(format!("geometry[{i}]"), |ctx| Geometry::read(&g, ctx))?);
    }
    let layout = cr.finish(ctx)?;
    Ok(GeometryList {
        meta: Meta {
            library_id: c.library_id,
            struct_id: s.library_id,
            layout,
            struct_tail,
        },
        geometries,
    })
}

fn read_attached<T>(
    cr: &mut ContainerReader<'_>,
    type_id: u32,
    what: &'static str,
    num_frames: usize,
    ctx: &mut ReadCtx<'_>,
    read: impl FnOnce(&ChunkRef<'_>, &mut ReadCtx<'_>) -> Result<T>,
) -> Result<Attached<T>> {
    let s = cr.find_struct()?;
    let mut r = s.reader();
    let frame = r.i32().within("struct")?;
    check_index(frame, num_frames, "frame", s.payload_offset).within("struct")?;
    let struct_tail = ctx.struct_tail(&mut r);
    let c = cr.find(type_id, what)?;
    let object = read(&c, ctx)?;
    Ok(Attached {
        struct_id: s.library_id,
        frame,
        struct_tail,
        object,
    })
}

fn write_attached<T>(
    c: &mut crate::stream::ContainerWriter<'_>,
    w: &mut Writer,
    a: &Attached<T>,
    frame: i32,
) {
    c.child(w);
    let m = w.begin(STRUCT, a.struct_id);
    w.i32(frame);
    w.bytes(&a.struct_tail);
    w.end(m);
}
