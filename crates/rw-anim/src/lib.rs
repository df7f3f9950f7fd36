//! # rw-anim — RenderWare Graphics animation in Rust
//!
//! Part C of the User Guide Volume II: quaternions (RtQuat), slerps (RtSlerp), the animation
//! toolkit (RtAnim), hierarchical animation (RpHAnim), compressed keyframes (RtCmpKey),
//! skinning (RpSkin), morph-target animation (RpMorph) and delta morphing (RpDMorph), on
//! rw-core's streams and plugin registry.

#![deny(unsafe_code)]
#![warn(missing_docs)]

pub mod anim;
pub mod cmpkey;
pub mod dmorph;
pub mod hanim;
pub mod morph;
pub mod quat;
pub mod skin;
pub mod slerp;
pub mod stdkey;
