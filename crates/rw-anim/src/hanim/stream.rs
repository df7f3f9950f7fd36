//! The HAnim frame extension stream (plugin chunk 0x11E in a frame's Extension, §4.4) and
//! `RpHAnimPluginAttach`.
//!
//! ```text
//! i32 version = 0x100
//! i32 frameID                  (−1 = none)
//! i32 numNodes                 (0: no hierarchy on this frame)
//! if numNodes > 0:
//!   i32 hierarchyFlags, i32 maxKeyFrameSize
//!   numNodes × { i32 nodeID, i32 nodeIndex, i32 nodeFlags }
//! ```

use std::sync::Arc;

use rw_core::error::{Error, Result};
use rw_core::frame::FrameRecord;
use rw_core::plugin::registry::downcast;
use rw_core::plugin::{PluginData, StreamCodec};
use rw_core::stream::{ReadCtx, Reader, Writer};
use rw_core::Engine;

use super::frame::{fix_parent_frames, HAnimFrame};
use super::{Hierarchy, NodeInfo, HANIM_PLUGIN_ID};

/// `rpHANIMSTREAMCURRENTVERSION`: the only version of the frame extension.
pub const STREAM_VERSION: i32 = 0x100;

/// Bytes per streamed node.
const NODE_SIZE: usize = 12;

/// The frame stream callbacks of RpHAnim (`HAnimRead`, `HAnimWrite`, `HAnimSize`).
///
/// Reading creates the hierarchy with the streamed flags (NOMATRICES included) and maximum
/// keyframe size, no frame linked to any node (R-HT-11: attach it before updating frames),
/// the node index kept as streamed. The clump's always callback then makes the carrying frame
/// the hierarchy's parent frame. A version other than 0x100, a negative node count or a count
/// past the chunk is an error (the chunk then stays raw).
pub struct HAnimFrameCodec;

impl StreamCodec<FrameRecord> for HAnimFrameCodec {
    fn read(
        &self,
        r: &mut Reader<'_>,
        _owner: &FrameRecord,
        _ctx: &mut ReadCtx<'_>,
    ) -> Result<Box<dyn PluginData>> {
        let version = r.i32()?;
        if version != STREAM_VERSION {
            return Err(r.invalid(format!(
                "HAnim frame extension version 0x{version:X}, not 0x100"
            )));
        }
        let id = r.i32()?;
        let num_nodes = r.i32()?;
        if num_nodes < 0 {
            return Err(r.invalid(format!("negative HAnim node count {num_nodes}")));
        }
        if num_nodes == 0 {
            let mut e = HAnimFrame::new(id, None);
            e.keep_empty = id == -1;
            return Ok(Box::new(e));
        }
        let flags = r.u32()?;
        let max_keyframe_size = r.i32()?;
        let n = r.check_count("HAnim nodes", num_nodes.into(), NODE_SIZE)?;
        let mut nodes = Vec::with_capacity(n);
        for _ in 0..n {
            nodes.push(NodeInfo {
                id: r.i32()?,
                index: r.i32()?,
                flags: r.u32()?,
                frame: None,
            });
        }
        let h = Hierarchy::from_parts(flags, nodes, max_keyframe_size);
        Ok(Box::new(HAnimFrame::new(id, Some(h))))
    }

    fn write(&self, data: &dyn PluginData, _owner: &FrameRecord, w: &mut Writer) -> Result<bool> {
        let d = downcast::<HAnimFrame>(data)?;
        if !d.is_streamed() {
            return Ok(false);
        }
        w.i32(STREAM_VERSION);
        w.i32(d.id());
        match d.hierarchy() {
            None => w.i32(0),
            Some(h) => {
                let n = i32::try_from(h.num_nodes())
                    .map_err(|_| Error::usage("too many hierarchy nodes to stream"))?;
                w.i32(n);
                w.u32(h.flags());
                w.i32(h.max_keyframe_size());
                for node in h.nodes() {
                    w.i32(node.id);
                    w.i32(node.index);
                    w.u32(node.flags);
                }
            }
        }
        Ok(true)
    }
}

/// `RpHAnimPluginAttach`: registers the HAnim frame plugin (0x11E) with its stream codec on
/// `engine`, and a clump always callback that gives each streamed hierarchy its frame. Call it
/// before `RwEngineStart` (an error afterwards, or when already attached). The standard
/// keyframe scheme RW registers here belongs to RtAnim.
pub fn attach(engine: &mut Engine) -> Result<()> {
    let e = engine.plugins_mut()?;
    if e.frame.is_registered(HANIM_PLUGIN_ID) || e.clump.is_registered(HANIM_PLUGIN_ID) {
        return Err(Error::usage("RpHAnimPluginAttach: already attached"));
    }
    e.frame.register(HANIM_PLUGIN_ID)?;
    e.frame
        .register_stream(HANIM_PLUGIN_ID, Arc::new(HAnimFrameCodec))?;
    e.clump.register(HANIM_PLUGIN_ID)?;
    e.clump
        .set_always(HANIM_PLUGIN_ID, Arc::new(fix_parent_frames))?;
    Ok(())
}
