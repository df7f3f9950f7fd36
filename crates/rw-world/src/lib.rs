//! # rw-world — RenderWare Graphics worlds
//!
//! `worldimport` is RtWorldImport: building an RpWorld BSP (plane sectors and atomic sectors)
//! from a soup of triangles (User Guide Volume I ch. 12, the BSP white paper).

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod worldimport;
