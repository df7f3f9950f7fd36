//! The frame list chunk (0x0E, L-6): the frames of a clump as matrices, parent indices, the
//! raw matrix flags and one Extension per frame (`_rwFrameListStreamRead/Write`).

use crate::engine::Engine;
use crate::error::{Error, Result};
use crate::frame::{FrameId, FrameRecord, Frames};
use crate::plugin::Extension;
use crate::stream::ids::{EXTENSION, FRAMELIST, STRUCT};
use crate::stream::{ChunkRef, ContainerReader, LibraryId, Meta, ReadCtx, Writer};
use crate::types::RwMatrix;

/// Bytes of one frame record in the frame list Struct.
pub const FRAME_RECORD_SIZE: usize = 56;

crate::impl_has_extension!(FrameRecord);

/// A frame list: the records in stream order (R-FR-9: file order is kept).
#[derive(Debug, Clone)]
pub struct FrameList {
    /// Stamps, unexpected children, struct tail.
    pub meta: Meta,
    /// Frames in stream order.
    pub frames: Vec<FrameRecord>,
}

impl FrameList {
    /// An empty frame list.
    pub fn new(library_id: LibraryId) -> Self {
        FrameList {
            meta: Meta::new(library_id),
            frames: Vec::new(),
        }
    }

    /// `_rwFrameListStreamRead` (`RwFrameStreamRead` for each frame): parents must be −1 or an earlier frame (R-FR-2).
    pub fn read(c: &ChunkRef<'_>, ctx: &mut ReadCtx<'_>) -> Result<FrameList> {
        let mut cr = ContainerReader::new(c);
        let s = cr.find_struct()?;
        let (mut frames, struct_tail) = ctx.scope("struct", |ctx| {
            let mut r = s.reader();
            let n = r.i32()?;
            let n = r.check_count("frames", n.into(), FRAME_RECORD_SIZE)?;
            let mut frames = Vec::with_capacity(n);
            for i in 0..n {
                let at = r.offset();
                let right = r.v3d()?;
                let up = r.v3d()?;
                let at_ = r.v3d()?;
                let pos = r.v3d()?;
                let parent = r.i32()?;
                let flags = r.u32()?;
                if parent < -1 || parent >= i as i32 {
                    return Err(Error::invalid(
                        at + 48,
                        format!("frame {i} has parent {parent}, not −1 or an earlier frame"),
                    ));
                }
                frames.push(FrameRecord {
                    matrix: RwMatrix {
                        right,
                        up,
                        at: at_,
                        pos,
                        flags,
                    },
                    parent,
                    stream_flags: flags,
                    extension: Extension::default(),
                });
            }
            Ok((frames, ctx.struct_tail(&mut r)))
        })?;
        let engine = ctx.engine;
        for (i, f) in frames.iter_mut().enumerate() {
            let ext = cr.find(EXTENSION, "extension")?;
            ctx.scope(format!("frame[{i}]"), |ctx| {
                engine.frame.read_extension(&ext, f, ctx)
            })?;
        }
        let layout = cr.finish(ctx)?;
        Ok(FrameList {
            meta: Meta {
                library_id: c.library_id,
                struct_id: s.library_id,
                layout,
                struct_tail,
            },
            frames,
        })
    }

    /// The runtime hierarchy of these frames (`RwFrame`s with LTMs and dirty flags): record
    /// `i` becomes `FrameId(i)`.
    pub fn to_frames(&self) -> Result<Frames> {
        Frames::from_records(self.frames.clone())
    }

    /// A frame list laid out from the hierarchy under `root` in RenderWare's order (R-FR-9),
    /// with the stamps of `self`; returns the list and, for each written record, the frame
    /// it came from (to remap atomic, light and camera frame indices).
    pub fn from_frames(&self, frames: &Frames, root: FrameId) -> Result<(FrameList, Vec<FrameId>)> {
        let order = frames.stream_order(root)?;
        let records = frames
            .to_records(&order)?
            .into_iter()
            .map(|r| FrameRecord {
                matrix: *r.matrix,
                parent: r.parent,
                stream_flags: r.stream_flags,
                extension: r.extension.clone(),
            })
            .collect();
        Ok((
            FrameList {
                meta: self.meta.clone(),
                frames: records,
            },
            order,
        ))
    }

    /// `_rwFrameListStreamWrite`.
    pub fn write(&self, engine: &Engine, w: &mut Writer) -> Result<()> {
        let mut c = w.container(FRAMELIST, self.meta.library_id, &self.meta.layout);
        c.child(w);
        let m = w.begin(STRUCT, self.meta.struct_id);
        w.i32(self.frames.len() as i32);
        for (i, f) in self.frames.iter().enumerate() {
            if f.parent < -1 || f.parent >= i as i32 {
                return Err(Error::usage(format!(
                    "frame {i} has parent {}, not −1 or an earlier frame",
                    f.parent
                )));
            }
            w.v3d(f.matrix.right);
            w.v3d(f.matrix.up);
            w.v3d(f.matrix.at);
            w.v3d(f.matrix.pos);
            w.i32(f.parent);
            w.u32(f.stream_flags);
        }
        w.bytes(&self.meta.struct_tail);
        w.end(m);
        for f in &self.frames {
            c.child(w);
            engine.frame.write_extension(f, w)?;
        }
        c.finish(w);
        Ok(())
    }
}
