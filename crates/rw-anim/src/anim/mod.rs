//! RtAnim — the animation toolkit (User Guide Volume II, chapter 17).
//!
//! - [`Scheme`] (`RtAnimInterpolatorInfo`): a keyframe type and its callbacks, registered by
//!   type ID in an [`AnimRegistry`] (`RtAnimRegisterInterpolationScheme`).
//! - [`Animation`] (`RtAnimAnimation`): keyframes in the scheme's type, in the order of
//!   §17.3.3 ([`order`]), streamed as chunk 0x1B (`.anm`); [`AnyAnimation`] when the scheme is
//!   known only at run time.
//! - [`Interpolator`] (`RtAnimInterpolator`): plays an animation on a fixed number of nodes,
//!   forwards and backwards, with timed and loop callbacks; blends, adds deltas, and works with
//!   sub-interpolators.
//!
//! ```
//! use std::sync::Arc;
//! use glam::{Quat, Vec3};
//! use rw_anim::anim::{Animation, Interpolator};
//! use rw_anim::stdkey::{HAnimInterpFrame, StdKey, StdKeyScheme};
//!
//! let key = |x: f32| StdKey { q: Quat::IDENTITY, t: Vec3::new(x, 0.0, 0.0) };
//! let anim = Animation::from_tracks(
//!     Arc::new(StdKeyScheme),
//!     vec![vec![(0.0, key(0.0)), (2.0, key(4.0))]],
//!     0,
//! )
//! .unwrap();
//! let mut interp = Interpolator::<HAnimInterpFrame>::new(1, 36);
//! interp.set_current_anim(Arc::new(anim)).unwrap();
//! interp.add_anim_time(0.5).unwrap();
//! assert_eq!(interp.frame(0).unwrap().t, Vec3::new(1.0, 0.0, 0.0));
//! ```

mod animation;
mod interpolator;
/// Keyframe ordering of `RtAnimAnimation`s (§17.3.3).
pub mod order;
mod play;
mod registry;
mod scheme;

pub use animation::{
    Animation, AnyAnimation, PlayableAnimation, ANIM_HEADER_SIZE, ANIM_STREAM_VERSION,
};
pub use interpolator::{AnimCallBack, CallbackAction, Interpolator, Operand};
pub use order::{sort_keyframes, NodeKey};
pub use registry::{AnimRegistry, ANIM_TOOLKIT_ID, MAX_SCHEMES};
pub use scheme::PairCache;
pub use scheme::{
    InterpFrame, KeyFrame, KeyFrameCallbacks, PrevLinks, Scheme, SchemeInfo, StreamedKeyFrames,
};

#[cfg(test)]
mod thread_safety {
    fn send<T: Send>() {}
    fn send_sync<T: Send + Sync>() {}

    #[test]
    fn animation_types_cross_threads() {
        send::<crate::anim::Interpolator<crate::stdkey::HAnimInterpFrame>>();
        send_sync::<crate::anim::AnimRegistry>();
        send_sync::<crate::anim::AnyAnimation>();
        send_sync::<crate::anim::Animation<crate::cmpkey::CmpKeyScheme>>();
    }
}
