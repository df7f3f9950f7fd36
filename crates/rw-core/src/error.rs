//! Errors and diagnostics of the stream readers.
//!
//! Every error names the chunk path it happened in and the absolute byte offset in the input
//! (`clump/geometry list/geometry[3]/struct: 12 bytes past end at 0x1F40`), as the RenderWare
//! stream functions (`RwStreamFindChunk`, `RwStreamRead`) would fail there.

use std::borrow::Cow;
use std::fmt;

/// What went wrong, without the place.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ErrorKind {
    /// A read ran past the end of the enclosing chunk or of the input.
    #[error("{needed} bytes past end")]
    Truncated {
        /// How many bytes were missing.
        needed: u64,
    },
    /// A required child chunk was not found (`RwStreamFindChunk` failed).
    #[error("missing {0} chunk")]
    MissingChunk(&'static str),
    /// A count that cannot fit in the bytes that are left (R-ST-14).
    #[error("count {count} of {what} does not fit in {available} bytes")]
    CountTooLarge {
        /// What was counted.
        what: &'static str,
        /// The count read from the stream.
        count: i64,
        /// Bytes left for the items.
        available: u64,
    },
    /// A value outside the range the format allows.
    #[error("{0}")]
    Invalid(String),
    /// An operation the API does not allow in this state.
    #[error("{0}")]
    Usage(String),
    /// An I/O failure (file reading or writing).
    #[error("{0}")]
    Io(String),
}

/// A stream or API error with the chunk path and byte offset where it happened.
#[derive(Debug, Clone, PartialEq)]
pub struct Error {
    /// Path segments, innermost first (they are pushed while the error travels up).
    segments: Vec<Cow<'static, str>>,
    /// Absolute byte offset in the input.
    pub offset: u64,
    /// What went wrong.
    pub kind: ErrorKind,
}

impl Error {
    /// An error at `offset` with no path yet.
    pub fn new(offset: u64, kind: ErrorKind) -> Self {
        Error {
            segments: Vec::new(),
            offset,
            kind,
        }
    }

    /// An error about a value the format does not allow.
    pub fn invalid(offset: u64, msg: impl Into<String>) -> Self {
        Self::new(offset, ErrorKind::Invalid(msg.into()))
    }

    /// An API misuse error (no stream offset).
    pub fn usage(msg: impl Into<String>) -> Self {
        Self::new(0, ErrorKind::Usage(msg.into()))
    }

    /// Prefixes the path with an outer segment (called while the error travels up).
    pub fn within(mut self, segment: impl Into<Cow<'static, str>>) -> Self {
        self.segments.push(segment.into());
        self
    }

    /// The chunk path, outermost first, joined with `/`.
    pub fn path(&self) -> String {
        let mut s = String::new();
        for (i, seg) in self.segments.iter().rev().enumerate() {
            if i > 0 {
                s.push('/');
            }
            s.push_str(seg);
        }
        s
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let path = self.path();
        if path.is_empty() {
            write!(f, "{} at 0x{:X}", self.kind, self.offset)
        } else {
            write!(f, "{}: {} at 0x{:X}", path, self.kind, self.offset)
        }
    }
}

impl std::error::Error for Error {}

impl From<std::io::Error> for Error {
    fn from(e: std::io::Error) -> Self {
        Error::new(0, ErrorKind::Io(e.to_string()))
    }
}

/// Result with the crate's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

/// Extension for adding a path segment to the error of a `Result`.
pub trait ResultExt<T> {
    /// Adds an outer path segment to the error, if any.
    fn within(self, segment: impl Into<Cow<'static, str>>) -> Result<T>;
    /// Adds an outer path segment computed only on error.
    fn within_with<S: Into<Cow<'static, str>>>(self, f: impl FnOnce() -> S) -> Result<T>;
}

impl<T> ResultExt<T> for Result<T> {
    fn within(self, segment: impl Into<Cow<'static, str>>) -> Result<T> {
        self.map_err(|e| e.within(segment))
    }
    fn within_with<S: Into<Cow<'static, str>>>(self, f: impl FnOnce() -> S) -> Result<T> {
        self.map_err(|e| e.within(f()))
    }
}

/// A non-fatal finding of a reader (stray tail bytes, trailing padding, a plugin chunk kept raw
/// because its codec failed, an unusual version).
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnostic {
    /// Chunk path, outermost first.
    pub path: String,
    /// Absolute byte offset.
    pub offset: u64,
    /// What was found.
    pub message: String,
    /// Whether the finding makes the file invalid (data kept, but inconsistent: e.g. a plugin
    /// chunk whose codec rejected it). Other diagnostics are notes.
    pub invalid: bool,
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.path.is_empty() {
            write!(f, "{} at 0x{:X}", self.message, self.offset)
        } else {
            write!(f, "{}: {} at 0x{:X}", self.path, self.message, self.offset)
        }
    }
}
