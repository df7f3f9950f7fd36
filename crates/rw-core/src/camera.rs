//! RwCamera (User Guide Volume I, ch. 5): the camera chunk (0x05, L-17) and its view
//! parameters (`RwCameraStreamRead/Write`, `RwCameraGetViewWindow`, …).

use crate::engine::Engine;
use crate::error::{Error, Result};
use crate::plugin::Extension;
use crate::stream::ids::{CAMERA, EXTENSION, STRUCT};
use crate::stream::{ChunkRef, ContainerReader, LibraryId, Meta, ReadCtx, Writer};
use crate::types::V2d;

/// `rwPERSPECTIVE`.
pub const PERSPECTIVE: i32 = 1;
/// `rwPARALLEL`.
pub const PARALLEL: i32 = 2;

/// `RwCamera`.
#[derive(Debug, Clone)]
pub struct Camera {
    /// Stamps, unexpected children, struct tail.
    pub meta: Meta,
    /// `RwCameraGetViewWindow`: half-extents of the view window at distance 1.
    pub view_window: V2d,
    /// `RwCameraGetViewOffset`.
    pub view_offset: V2d,
    /// `RwCameraGetNearClipPlane`.
    pub near: f32,
    /// `RwCameraGetFarClipPlane`.
    pub far: f32,
    /// `RwCameraGetFogDistance`.
    pub fog: f32,
    /// `RwCameraGetProjection`: PERSPECTIVE 1, PARALLEL 2.
    pub projection: i32,
    /// Plugin data.
    pub extension: Extension,
}

crate::impl_has_extension!(Camera);

impl Camera {
    /// `RwCameraCreate`: view window (1, 1), near 0.05, far 10, fog 5, perspective.
    pub fn new(library_id: LibraryId) -> Camera {
        Camera {
            meta: Meta::new(library_id),
            view_window: V2d::new(1.0, 1.0),
            view_offset: V2d::ZERO,
            near: 0.05,
            far: 10.0,
            fog: 5.0,
            projection: PERSPECTIVE,
            extension: Extension::new(library_id),
        }
    }

    /// `RwCameraSetNearClipPlane`: must be > 0 and below the far plane (R-CA-4).
    pub fn set_near_clip_plane(&mut self, near: f32) -> Result<()> {
        if near <= 0.0 || near >= self.far {
            return Err(Error::usage(format!(
                "near plane {near} must be > 0 and < far {}",
                self.far
            )));
        }
        self.near = near;
        Ok(())
    }

    /// `RwCameraSetFarClipPlane`: must be beyond the near plane (R-CA-4).
    pub fn set_far_clip_plane(&mut self, far: f32) -> Result<()> {
        if far <= self.near {
            return Err(Error::usage(format!(
                "far plane {far} must be > near {}",
                self.near
            )));
        }
        self.far = far;
        Ok(())
    }

    /// `RwCameraSetFogDistance`: must be > 0 (R-CA-4).
    pub fn set_fog_distance(&mut self, fog: f32) -> Result<()> {
        if fog <= 0.0 {
            return Err(Error::usage(format!("fog distance {fog} must be > 0")));
        }
        self.fog = fog;
        Ok(())
    }

    /// `RwCameraStreamRead`.
    pub fn read(c: &ChunkRef<'_>, ctx: &mut ReadCtx<'_>) -> Result<Camera> {
        let mut cr = ContainerReader::new(c);
        let s = cr.find_struct()?;
        let mut cam = ctx.scope("struct", |ctx| {
            let mut r = s.reader();
            let view_window = V2d::new(r.f32()?, r.f32()?);
            let view_offset = V2d::new(r.f32()?, r.f32()?);
            let near = r.f32()?;
            let far = r.f32()?;
            let fog = r.f32()?;
            let projection = r.i32()?;
            let struct_tail = ctx.struct_tail(&mut r);
            Ok(Camera {
                meta: Meta::read(c, &s, struct_tail),
                view_window,
                view_offset,
                near,
                far,
                fog,
                projection,
                extension: Extension::default(),
            })
        })?;
        let ext = cr.find(EXTENSION, "extension")?;
        let engine = ctx.engine;
        ctx.scope("extension", |ctx| {
            engine.camera.read_extension(&ext, &mut cam, ctx)
        })?;
        cam.meta.layout = cr.finish(ctx)?;
        Ok(cam)
    }

    /// `RwCameraStreamWrite`.
    pub fn write(&self, engine: &Engine, w: &mut Writer) -> Result<()> {
        let mut c = w.container(CAMERA, self.meta.library_id, &self.meta.layout);
        c.child(w);
        let m = w.begin(STRUCT, self.meta.struct_id);
        w.f32(self.view_window.x);
        w.f32(self.view_window.y);
        w.f32(self.view_offset.x);
        w.f32(self.view_offset.y);
        w.f32(self.near);
        w.f32(self.far);
        w.f32(self.fog);
        w.i32(self.projection);
        w.bytes(&self.meta.struct_tail);
        w.end(m);
        c.child(w);
        engine.camera.write_extension(self, w)?;
        c.finish(w);
        Ok(())
    }
}
