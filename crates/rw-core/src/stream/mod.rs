//! Binary streams (User Guide Volume I, ch. 8): chunk headers, library stamps, bounded readers
//! and size-computing writers, the lossless chunk tree, and typed container reading with
//! find-chunk semantics.

pub mod chunk;
pub mod container;
pub mod ids;
mod reader;
pub mod string;
mod version;
mod writer;

pub use chunk::{Body, Chunk, ChunkFile};
pub use container::{ContainerReader, ContainerWriter, Layout, Meta, ReadCtx};
pub use reader::{Children, ChunkRef, Reader, HEADER_SIZE};
pub use string::RwString;
pub use version::{version_string, LibraryId};
pub use writer::{Mark, Writer};
