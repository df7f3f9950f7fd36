//! # rw-fx — RenderWare Graphics material effects in Rust
//!
//! User Guide Volume II, chapters 19 and 22, on rw-core's streams and plugin registry and
//! rw-anim's RtAnim:
//!
//! - [`matfx`]: RpMatFX's material data (bump map, environment map, dual pass, UV transform
//!   and their combinations), the per-atomic and per-world-sector enable flags, and the
//!   stream codecs of plugin 0x120 (`RpMatFXPluginAttach` = [`matfx::attach`]).
//! - [`uvanim`]: RpUVAnim — UV animations as RtAnim animations of two keyframe schemes
//!   (linear 0x1C0, parametric 0x1C1), their dictionaries (chunk 0x2B, `.uva`) and the
//!   material extension (plugin 0x135) that plays up to eight of them per material and hands
//!   the composed UV matrices to MatFX (`RpUVAnimPluginAttach` = [`uvanim::attach`]).
//!
//! Drawing is not done here: the data model is what a renderer reads.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod matfx;
pub mod uvanim;

use rw_core::error::{Error, Result};
use rw_core::plugin::{ExtData, Extension, PluginData};
use rw_core::stream::{ChunkRef, Reader};

/// The typed data of plugin `id` in `ext`, if it is a `T` (the id is checked first, so other
/// plugins' data is not touched: this runs per material per frame).
pub(crate) fn typed<T: PluginData>(ext: &Extension, id: u32) -> Option<&T> {
    ext.entries
        .iter()
        .filter(|e| e.plugin_id == id)
        .find_map(|e| match &e.data {
            ExtData::Typed(d) => (**d).as_any().downcast_ref::<T>(),
            ExtData::Raw(_) => None,
        })
}

/// [`typed`], mutable.
pub(crate) fn typed_mut<T: PluginData>(ext: &mut Extension, id: u32) -> Option<&mut T> {
    ext.entries
        .iter_mut()
        .filter(|e| e.plugin_id == id)
        .find_map(|e| match &mut e.data {
            ExtData::Typed(d) => (**d).as_any_mut().downcast_mut::<T>(),
            ExtData::Raw(_) => None,
        })
}

/// The next chunk of `r`, which must be of type `type_id` (`RwStreamFindChunk` on a plugin
/// body, which has no room for anything else).
pub(crate) fn expect_chunk<'a>(
    r: &mut Reader<'a>,
    type_id: u32,
    what: &str,
) -> Result<ChunkRef<'a>> {
    let c = r.chunk()?;
    if c.type_id != type_id {
        return Err(Error::invalid(
            c.offset,
            format!(
                "{what}: chunk 0x{:X} where a 0x{type_id:X} chunk belongs",
                c.type_id
            ),
        ));
    }
    Ok(c)
}
