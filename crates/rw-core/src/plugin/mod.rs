//! The plugin mechanism (User Guide Volume I, ch. 4): per-object extension data and the
//! per-kind registry of stream codecs.

mod extension;
pub mod registry;

pub use extension::{ExtData, ExtEntry, Extension, PluginData};
pub use registry::{HasExtension, KindRegistry, RightToRender, StreamCodec};
