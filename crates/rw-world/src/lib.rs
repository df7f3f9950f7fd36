//! # rw-world — RenderWare Graphics world management (User Guide Volume II, Part E)
//!
//! * [`worldimport`] — RtWorldImport: building an RpWorld BSP (plane sectors and atomic
//!   sectors) from a soup of triangles (User Guide Volume I ch. 12, the BSP white paper).
//! * [`intersection`] — RtIntersection: line, sphere and box tests against one triangle.
//! * [`collision`] — RpCollision: collision trees for world sectors and geometries (plugin
//!   0x11D, both stream layouts), and the world, world-sector, atomic, geometry and atomic
//!   triangle queries with RenderWare's callback contract.
//! * [`pick`] — RtPick: camera pixel rays and atomic picking.
//! * [`simple_bsp`] — a small median-split world builder for tests and benchmarks (not
//!   RtWorldImport).

// Unsafe code only in the AVX packet test (`collision::region`), behind a CPU check.
#![deny(unsafe_code)]
#![warn(missing_docs)]

pub mod collision;
pub mod intersection;
pub mod pick;
pub mod simple_bsp;
pub mod worldimport;
