//! Binary streams (User Guide Volume I, ch. 8): chunk headers, library stamps, bounded readers
//! and size-computing writers.

mod version;

pub use version::{version_string, LibraryId};
