//! `RtAnimInterpolator` (User Guide Volume II §17.4–17.7): playback state of one animation over
//! a fixed number of nodes, timed and loop callbacks, blending, delta addition and
//! sub-interpolators.
//!
//! Callbacks run after the update has finished (R-CB-3), timed callback first, each at most
//! once per public call (§8-A19). A callback gets the interpolator mutably and may change it
//! (set another animation, start a blend, replace callbacks); the update touches nothing after a
//! callback returns except to remove that callback when it returns
//! [`CallbackAction::Remove`] (RenderWare: returning NULL).
//!
//! Node-wise operations (blend, add, sub-interpolator blends) write into `self` and take
//! their inputs as [`Operand`]s, so an input can be the output itself ([`Operand::Out`]), as
//! RenderWare allows (§17.4.5).

use std::fmt;
use std::sync::Arc;

use rw_core::error::{Error, Result};

use super::animation::{Animation, PlayableAnimation};
use super::play::PlayState;
use super::registry::AnimRegistry;
use super::scheme::{InterpFrame, KeyFrameCallbacks, Scheme};

/// What an `RtAnimCallBack` returns: keep the callback, or disable it until it is set again
/// (RenderWare: return the interpolator, or NULL).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CallbackAction {
    /// Keep the callback.
    Keep,
    /// Disable the callback.
    Remove,
}

/// `RtAnimCallBack`: called with the interpolator after an update; the callback's data is
/// whatever the closure captures.
pub type AnimCallBack<F> = Box<dyn FnMut(&mut Interpolator<F>) -> CallbackAction + Send>;

/// An input of a node-wise operation (`RtAnimInterpolatorBlend` and friends): the output
/// interpolator itself, or another one.
pub enum Operand<'a, F: InterpFrame> {
    /// The interpolator the result is written to (its state before the operation).
    Out,
    /// Another interpolator.
    Other(&'a Interpolator<F>),
}

impl<'a, F: InterpFrame> From<&'a Interpolator<F>> for Operand<'a, F> {
    fn from(i: &'a Interpolator<F>) -> Self {
        Operand::Other(i)
    }
}

/// Node layout of an operand: (is a sub-interpolator, offset in parent, node count).
#[derive(Clone, Copy)]
struct Layout {
    is_sub: bool,
    offset: usize,
    num_nodes: usize,
}

impl Layout {
    /// The operand's index of parent-topology node `i`.
    fn index(&self, i: usize) -> Option<usize> {
        let j = if self.is_sub {
            i.checked_sub(self.offset)?
        } else {
            i
        };
        (j < self.num_nodes).then_some(j)
    }
}

/// `RtAnimInterpolator`.
pub struct Interpolator<F: InterpFrame> {
    anim: Option<Arc<dyn PlayableAnimation<F>>>,
    state: PlayState<F>,
    anim_callback: Option<AnimCallBack<F>>,
    anim_callback_time: f32,
    loop_callback: Option<AnimCallBack<F>>,
    /// Bumped whenever the timed / loop callback is set or cleared, so a callback that
    /// changes its own slot while it runs keeps that change.
    anim_callback_gen: u32,
    loop_callback_gen: u32,
    max_key_frame_size: i32,
    current_key_frame_size: i32,
    is_sub: bool,
    offset_in_parent: usize,
    callbacks: Option<Arc<dyn KeyFrameCallbacks<F>>>,
}

impl<F: InterpFrame> fmt::Debug for Interpolator<F> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Interpolator")
            .field("num_nodes", &self.num_nodes())
            .field("current_time", &self.state.current_time)
            .field(
                "current_anim",
                &self.anim.as_ref().map(|a| a.scheme_info().type_id),
            )
            .field("next_frame", &self.state.next)
            .field("anim_callback", &self.anim_callback.is_some())
            .field("anim_callback_time", &self.anim_callback_time)
            .field("loop_callback", &self.loop_callback.is_some())
            .field("max_key_frame_size", &self.max_key_frame_size)
            .field("current_key_frame_size", &self.current_key_frame_size)
            .field("is_sub_interpolator", &self.is_sub)
            .field("offset_in_parent", &self.offset_in_parent)
            .finish_non_exhaustive()
    }
}

fn check_dt(what: &str, dt: f32) -> Result<()> {
    if dt.is_finite() && dt >= 0.0 {
        Ok(())
    } else {
        Err(Error::usage(format!(
            "{what}: time step {dt} is not a finite non-negative number"
        )))
    }
}

impl<F: InterpFrame> Interpolator<F> {
    /// `RtAnimInterpolatorCreate(numNodes, maxKeyFrameSize)`: no animation, time 0, no
    /// callbacks (callback time −1), `currentKeyFrameSize = maxKeyFrameSize`.
    pub fn new(num_nodes: usize, max_key_frame_size: i32) -> Self {
        Interpolator {
            anim: None,
            state: PlayState::new(num_nodes),
            anim_callback: None,
            anim_callback_time: -1.0,
            loop_callback: None,
            anim_callback_gen: 0,
            loop_callback_gen: 0,
            max_key_frame_size,
            current_key_frame_size: max_key_frame_size,
            is_sub: false,
            offset_in_parent: 0,
            callbacks: None,
        }
    }

    /// `RtAnimInterpolatorCreateSubInterpolator(parent, startNode, numNodes, maxKeyFrameSize)`:
    /// an interpolator for parent nodes `start_node .. start_node + num_nodes` (which must fit
    /// in the parent, R-SUB-2); `max_key_frame_size` `None` (RenderWare: −1) takes the parent's.
    /// It shares nothing with the parent.
    pub fn create_sub(
        &self,
        start_node: usize,
        num_nodes: usize,
        max_key_frame_size: Option<i32>,
    ) -> Result<Self> {
        let end = start_node.checked_add(num_nodes);
        if num_nodes == 0 || end.is_none_or(|e| e > self.num_nodes()) {
            return Err(Error::usage(format!(
                "RtAnimInterpolatorCreateSubInterpolator: nodes {start_node}..{start_node}+{num_nodes} \
                 do not fit in a parent of {} nodes",
                self.num_nodes()
            )));
        }
        let mut sub = Interpolator::new(
            num_nodes,
            max_key_frame_size.unwrap_or(self.max_key_frame_size),
        );
        sub.is_sub = true;
        sub.offset_in_parent = start_node;
        Ok(sub)
    }

    /// `RtAnimInterpolator` `numNodes`.
    pub fn num_nodes(&self) -> usize {
        self.state.pairs.len()
    }

    /// `RtAnimInterpolator` `currentTime`.
    pub fn current_time(&self) -> f32 {
        self.state.current_time
    }

    /// `RtAnimInterpolator` `pNextFrame`: the index of the next keyframe to consume (`None` after a backwards step,
    /// until the next forward step resynchronises).
    pub fn next_frame(&self) -> Option<usize> {
        self.state.next
    }

    /// `RtAnimInterpolator` `maxKeyFrameSize`.
    pub fn max_key_frame_size(&self) -> i32 {
        self.max_key_frame_size
    }

    /// `RtAnimInterpolator` `currentKeyFrameSize`.
    pub fn current_key_frame_size(&self) -> i32 {
        self.current_key_frame_size
    }

    /// `RtAnimInterpolator` `isSubInterpolator`.
    pub fn is_sub_interpolator(&self) -> bool {
        self.is_sub
    }

    /// `RtAnimInterpolator` `offsetInParent`: the parent node of this sub-interpolator's node 0 (0 for a main one).
    pub fn offset_in_parent(&self) -> usize {
        self.offset_in_parent
    }

    /// `RtAnimInterpolatorGetCurrentAnim`.
    pub fn current_anim(&self) -> Option<&Arc<dyn PlayableAnimation<F>>> {
        self.anim.as_ref()
    }

    /// The installed frame callbacks (`RtAnimInterpolator` `keyFrameApplyCB`,
    /// `keyFrameBlendCB`, `keyFrameAddCB`).
    pub fn key_frame_callbacks(&self) -> Option<&Arc<dyn KeyFrameCallbacks<F>>> {
        self.callbacks.as_ref()
    }

    /// `RtAnimInterpolatorSetCurrentAnim(interp, anim)`: plays `anim` from time 0, the frames
    /// set to each node's first keyframe, and installs the scheme's callbacks. Fails, changing
    /// nothing, if the scheme's interpolated frame size exceeds `maxKeyFrameSize` or the
    /// keyframes cannot be played on this many nodes
    /// ([`validate_keyframes`](super::order::validate_keyframes)). Timed and loop callbacks
    /// are kept.
    pub fn set_current_anim(&mut self, anim: Arc<dyn PlayableAnimation<F>>) -> Result<()> {
        let info = anim.scheme_info();
        if info.interp_key_frame_size > self.max_key_frame_size {
            return Err(Error::usage(format!(
                "RtAnimInterpolatorSetCurrentAnim: scheme 0x{:X} frames of {} bytes exceed the \
                 interpolator's maximum of {}",
                info.type_id, info.interp_key_frame_size, self.max_key_frame_size
            )));
        }
        anim.validate(self.num_nodes())?;
        self.state.start(&*anim);
        self.current_key_frame_size = info.interp_key_frame_size;
        self.callbacks = Some(anim.key_frame_callbacks());
        self.anim = Some(anim);
        Ok(())
    }

    /// `RtAnimInterpolatorSetKeyFrameCallBacks(interp, typeID)`: installs the frame callbacks of
    /// a registered scheme without an animation (to blend into a fresh interpolator). Fails if
    /// the scheme is unknown, its frames are not `F`, or they exceed `maxKeyFrameSize`.
    pub fn set_key_frame_callbacks(&mut self, registry: &AnimRegistry, type_id: i32) -> Result<()> {
        let cbs = registry.callbacks::<F>(type_id).ok_or_else(|| {
            Error::usage(format!(
                "RtAnimInterpolatorSetKeyFrameCallBacks: no scheme 0x{type_id:X} with these frames"
            ))
        })?;
        let size = cbs.scheme_info().interp_key_frame_size;
        if size > self.max_key_frame_size {
            return Err(Error::usage(format!(
                "RtAnimInterpolatorSetKeyFrameCallBacks: frames of {size} bytes exceed the \
                 interpolator's maximum of {}",
                self.max_key_frame_size
            )));
        }
        self.current_key_frame_size = size;
        self.callbacks = Some(cbs);
        Ok(())
    }

    /// `RtAnimInterpolatorSetAnimCallBack(interp, cb, time, data)`: calls `cb` when an update
    /// crosses `time` (R-CB-1).
    pub fn set_anim_callback(
        &mut self,
        time: f32,
        cb: impl FnMut(&mut Interpolator<F>) -> CallbackAction + Send + 'static,
    ) {
        self.anim_callback = Some(Box::new(cb));
        self.anim_callback_time = time;
        self.anim_callback_gen = self.anim_callback_gen.wrapping_add(1);
    }

    /// `RtAnimInterpolatorSetAnimCallBack(interp, NULL, …)`: removes the timed callback (the
    /// callback time returns to −1).
    pub fn clear_anim_callback(&mut self) {
        self.anim_callback = None;
        self.anim_callback_time = -1.0;
        self.anim_callback_gen = self.anim_callback_gen.wrapping_add(1);
    }

    /// Whether a timed callback is set (`RtAnimInterpolator` `pAnimCallBack`).
    pub fn has_anim_callback(&self) -> bool {
        self.anim_callback.is_some()
    }

    /// `RtAnimInterpolator` `animCallBackTime` (−1 when none was set).
    pub fn anim_callback_time(&self) -> f32 {
        self.anim_callback_time
    }

    /// `RtAnimInterpolatorSetAnimLoopCallBack(interp, cb, data)`: calls `cb` every time the
    /// animation loops (at most once per update, R-CB-2).
    pub fn set_anim_loop_callback(
        &mut self,
        cb: impl FnMut(&mut Interpolator<F>) -> CallbackAction + Send + 'static,
    ) {
        self.loop_callback = Some(Box::new(cb));
        self.loop_callback_gen = self.loop_callback_gen.wrapping_add(1);
    }

    /// `RtAnimInterpolatorSetAnimLoopCallBack(interp, NULL, NULL)`.
    pub fn clear_anim_loop_callback(&mut self) {
        self.loop_callback = None;
        self.loop_callback_gen = self.loop_callback_gen.wrapping_add(1);
    }

    /// Whether a loop callback is set (`RtAnimInterpolator` `pAnimLoopCallBack`).
    pub fn has_anim_loop_callback(&self) -> bool {
        self.loop_callback.is_some()
    }

    /// Runs the callbacks an update triggered: the timed one, then the loop one. A callback is
    /// put back after its call unless it returned [`CallbackAction::Remove`] or set or cleared
    /// its own slot while running.
    fn fire(&mut self, triggered: bool, looped: bool) {
        if triggered {
            if let Some(mut cb) = self.anim_callback.take() {
                let gen = self.anim_callback_gen;
                let action = cb(self);
                if gen == self.anim_callback_gen {
                    if action == CallbackAction::Keep {
                        self.anim_callback = Some(cb);
                    } else {
                        self.anim_callback_time = -1.0;
                    }
                }
            }
        }
        if looped {
            if let Some(mut cb) = self.loop_callback.take() {
                let gen = self.loop_callback_gen;
                let action = cb(self);
                if gen == self.loop_callback_gen && action == CallbackAction::Keep {
                    self.loop_callback = Some(cb);
                }
            }
        }
    }

    fn playing(&self, what: &str) -> Result<Arc<dyn PlayableAnimation<F>>> {
        self.anim
            .clone()
            .ok_or_else(|| Error::usage(format!("{what}: no current animation")))
    }

    /// `RtAnimInterpolatorAddAnimTime(interp, dt)`: plays forward by `dt ≥ 0` (spec §3.6):
    /// past the duration the time wraps and the loop callback fires; at exactly the duration
    /// it does not. `dt = 0` does nothing. Negative or non-finite `dt`, or no animation, is an
    /// error.
    pub fn add_anim_time(&mut self, dt: f32) -> Result<()> {
        check_dt("RtAnimInterpolatorAddAnimTime", dt)?;
        if dt == 0.0 {
            return Ok(());
        }
        let anim = self.playing("RtAnimInterpolatorAddAnimTime")?;
        let (triggered, looped) = self.state.add(&*anim, dt, self.anim_callback_time);
        self.fire(triggered, looped);
        Ok(())
    }

    /// [`add_anim_time`](Self::add_anim_time) with the keyframe access of scheme `S` compiled
    /// in (no dynamic dispatch per keyframe) when the current animation is an
    /// `Animation<S>`; the same results. The RtAnim side of
    /// `RpHAnimHierarchyStdKeyFrameAddAnimTime`.
    pub fn add_anim_time_as<S: Scheme<Frame = F>>(&mut self, dt: f32) -> Result<()> {
        check_dt("RtAnimInterpolatorAddAnimTime", dt)?;
        if dt == 0.0 {
            return Ok(());
        }
        let cb_time = self.anim_callback_time;
        // Borrows the animation (no reference count traffic): the state is a separate field.
        let anim = self
            .anim
            .as_deref()
            .ok_or_else(|| Error::usage("RtAnimInterpolatorAddAnimTime: no current animation"))?;
        let (triggered, looped) = match anim.as_any().downcast_ref::<Animation<S>>() {
            Some(a) => self.state.add(a, dt, cb_time),
            None => self.state.add(anim, dt, cb_time),
        };
        self.fire(triggered, looped);
        Ok(())
    }

    /// `RtAnimInterpolatorSubAnimTime(interp, dt)`: plays backward by `dt ≥ 0`; below 0 the
    /// time wraps from the end and the loop callback fires.
    pub fn sub_anim_time(&mut self, dt: f32) -> Result<()> {
        check_dt("RtAnimInterpolatorSubAnimTime", dt)?;
        if dt == 0.0 {
            return Ok(());
        }
        let anim = self.playing("RtAnimInterpolatorSubAnimTime")?;
        let (triggered, looped) = self.state.sub(&*anim, dt, self.anim_callback_time);
        self.fire(triggered, looped);
        Ok(())
    }

    /// `RtAnimInterpolatorSetCurrentTime(interp, time)`: [`sub_anim_time`](Self::sub_anim_time)
    /// or [`add_anim_time`](Self::add_anim_time) by the offset from the current time.
    pub fn set_current_time(&mut self, time: f32) -> Result<()> {
        if !time.is_finite() {
            return Err(Error::usage(format!(
                "RtAnimInterpolatorSetCurrentTime: time {time} is not finite"
            )));
        }
        let offset = time - self.state.current_time;
        if offset < 0.0 {
            self.sub_anim_time(-offset)
        } else {
            self.add_anim_time(offset)
        }
    }

    /// `rtANIMGETINTERPFRAME(interp, node)`: the interpolated frame of a node.
    pub fn frame(&self, node: usize) -> Option<&F> {
        self.state.frames.get(node)
    }

    /// `rtANIMGETINTERPFRAME(interp, node)` for procedural modification (§17.7.2).
    pub fn frame_mut(&mut self, node: usize) -> Option<&mut F> {
        self.state.frames.get_mut(node)
    }

    /// All interpolated frames, in node order (`rtANIMGETINTERPFRAME` for every node).
    pub fn frames(&self) -> &[F] {
        &self.state.frames
    }

    /// All interpolated frames, mutably (`rtANIMGETINTERPFRAME` for every node).
    pub fn frames_mut(&mut self) -> &mut [F] {
        &mut self.state.frames
    }

    /// The `RtAnimInterpFrameHeader` of a node: the indices of the keyframes being
    /// interpolated (`keyFrame1`, `keyFrame2`).
    pub fn key_frame_pair(&self, node: usize) -> Option<(usize, usize)> {
        self.state
            .pairs
            .get(node)
            .map(|p| (p[0] as usize, p[1] as usize))
    }

    /// `RtAnimKeyFrameApply`: a node's frame converted by the scheme's `keyFrameApplyCB`;
    /// `None` without callbacks or for a node out of range.
    pub fn apply(&self, node: usize) -> Option<F::Output> {
        let cbs = self.callbacks.as_ref()?;
        self.state.frames.get(node).map(|f| cbs.apply_frame(f))
    }

    fn layout(&self) -> Layout {
        Layout {
            is_sub: self.is_sub,
            offset: self.offset_in_parent,
            num_nodes: self.num_nodes(),
        }
    }

    fn operand_layout(&self, op: &Operand<'_, F>) -> Layout {
        match op {
            Operand::Out => self.layout(),
            Operand::Other(i) => i.layout(),
        }
    }

    fn operand_frame<'s>(&'s self, op: &'s Operand<'_, F>, i: usize) -> &'s F {
        match op {
            Operand::Out => &self.state.frames[i],
            Operand::Other(o) => &o.state.frames[i],
        }
    }

    fn need_callbacks(&self, what: &str) -> Result<Arc<dyn KeyFrameCallbacks<F>>> {
        self.callbacks.clone().ok_or_else(|| {
            Error::usage(format!(
                "{what}: the output interpolator has no key frame callbacks (set an animation \
                 or call set_key_frame_callbacks)"
            ))
        })
    }

    fn same_nodes(&self, what: &str, ops: [&Operand<'_, F>; 2]) -> Result<usize> {
        let n = self.num_nodes();
        for op in ops {
            let m = self.operand_layout(op).num_nodes;
            if m != n {
                return Err(Error::usage(format!(
                    "{what}: input of {m} nodes for an output of {n}"
                )));
            }
        }
        Ok(n)
    }

    /// `RtAnimInterpolatorBlend(out, in1, in2, alpha)`: every node of `self` becomes the blend
    /// from `in1` (alpha 0) to `in2` (alpha 1), with `self`'s blend callback (R-BL-3). All three
    /// must have the same node count; either input may be [`Operand::Out`]. Time is not
    /// advanced.
    pub fn blend<'a>(
        &mut self,
        in1: impl Into<Operand<'a, F>>,
        in2: impl Into<Operand<'a, F>>,
        alpha: f32,
    ) -> Result<()> {
        let (in1, in2) = (in1.into(), in2.into());
        const WHAT: &str = "RtAnimInterpolatorBlend";
        let cbs = self.need_callbacks(WHAT)?;
        let n = self.same_nodes(WHAT, [&in1, &in2])?;
        for i in 0..n {
            let v = cbs.blend_frames(
                self.operand_frame(&in1, i),
                self.operand_frame(&in2, i),
                alpha,
            );
            self.state.frames[i] = v;
        }
        Ok(())
    }

    /// `RtAnimInterpolatorAddTogether(out, in1, in2)`: every node of `self` becomes
    /// `in1 + in2` with `self`'s add callback (delta animation, R-AD-1). Same node counts;
    /// either input may be [`Operand::Out`].
    pub fn add_together<'a>(
        &mut self,
        in1: impl Into<Operand<'a, F>>,
        in2: impl Into<Operand<'a, F>>,
    ) -> Result<()> {
        let (in1, in2) = (in1.into(), in2.into());
        const WHAT: &str = "RtAnimInterpolatorAddTogether";
        let cbs = self.need_callbacks(WHAT)?;
        let n = self.same_nodes(WHAT, [&in1, &in2])?;
        for i in 0..n {
            let v = cbs.add_frames(self.operand_frame(&in1, i), self.operand_frame(&in2, i));
            self.state.frames[i] = v;
        }
        Ok(())
    }

    /// `RtAnimInterpolatorCopy(out, in)`: copies the interpolated frames of an interpolator
    /// with the same node count.
    pub fn copy_frames_from(&mut self, other: &Interpolator<F>) -> Result<()> {
        if other.num_nodes() != self.num_nodes() {
            return Err(Error::usage(format!(
                "RtAnimInterpolatorCopy: {} nodes into {}",
                other.num_nodes(),
                self.num_nodes()
            )));
        }
        self.state.frames.clone_from_slice(&other.state.frames);
        Ok(())
    }

    /// Node-wise combination of a parent-topology input and a sub-interpolator input (either
    /// order) into `self`, which has either topology (R-SUB-4).
    fn combine_sub(
        &mut self,
        what: &str,
        in1: &Operand<'_, F>,
        in2: &Operand<'_, F>,
        op: &dyn Fn(&F, &F) -> F,
    ) -> Result<()> {
        let (l1, l2) = (self.operand_layout(in1), self.operand_layout(in2));
        let (main, sub) = match (l1.is_sub, l2.is_sub) {
            (false, true) => (l1, l2),
            (true, false) => (l2, l1),
            _ => {
                return Err(Error::usage(format!(
                    "{what}: needs one sub-interpolator and one interpolator of the parent topology"
                )))
            }
        };
        let fits = |l: Layout| {
            l.offset
                .checked_add(l.num_nodes)
                .is_some_and(|e| e <= main.num_nodes)
        };
        if !fits(sub) {
            return Err(Error::usage(format!(
                "{what}: sub-interpolator nodes {}..{} outside the parent's {}",
                sub.offset,
                sub.offset + sub.num_nodes,
                main.num_nodes
            )));
        }
        let out = self.layout();
        if out.is_sub {
            if !fits(out)
                || out.offset < sub.offset
                || out.offset + out.num_nodes > sub.offset + sub.num_nodes
            {
                return Err(Error::usage(format!(
                    "{what}: output sub-interpolator nodes {}..{} not covered by the inputs",
                    out.offset,
                    out.offset + out.num_nodes
                )));
            }
        } else if out.num_nodes != main.num_nodes {
            return Err(Error::usage(format!(
                "{what}: output of {} nodes for a parent topology of {}",
                out.num_nodes, main.num_nodes
            )));
        }
        let (range_start, range_end) = if out.is_sub {
            (out.offset, out.offset + out.num_nodes)
        } else {
            (sub.offset, sub.offset + sub.num_nodes)
        };
        let main_op = if l1.is_sub { in2 } else { in1 };
        for i in 0..main.num_nodes {
            let Some(o) = out.index(i) else { continue };
            let v = if (range_start..range_end).contains(&i) {
                match (l1.index(i), l2.index(i)) {
                    (Some(a), Some(b)) => {
                        op(self.operand_frame(in1, a), self.operand_frame(in2, b))
                    }
                    _ => continue,
                }
            } else if matches!(main_op, Operand::Out) {
                continue;
            } else {
                self.operand_frame(main_op, i).clone()
            };
            self.state.frames[o] = v;
        }
        Ok(())
    }

    /// `RtAnimInterpolatorBlendSubInterpolator(out, in1, in2, alpha)`: blends a
    /// sub-interpolator with an interpolator of its parent's topology (either as `in1`), from
    /// `in1` to `in2`. With a parent-topology output, the sub's nodes are blended and all other
    /// nodes copied from the parent-topology input; with a sub-interpolator output, only its
    /// nodes are blended (R-SUB-4). Uses `self`'s blend callback.
    pub fn blend_sub_interpolator<'a>(
        &mut self,
        in1: impl Into<Operand<'a, F>>,
        in2: impl Into<Operand<'a, F>>,
        alpha: f32,
    ) -> Result<()> {
        let (in1, in2) = (in1.into(), in2.into());
        const WHAT: &str = "RtAnimInterpolatorBlendSubInterpolator";
        let cbs = self.need_callbacks(WHAT)?;
        self.combine_sub(WHAT, &in1, &in2, &|a, b| cbs.blend_frames(a, b, alpha))
    }

    /// `RtAnimInterpolatorAddSubInterpolator(out, main, sub)`: `main + sub` on the sub's nodes
    /// (the other nodes of a parent-topology output are copied from `main`; a sub-interpolator
    /// output gets only its nodes), with `self`'s add callback (§8-A24).
    pub fn add_sub_interpolator<'a>(
        &mut self,
        main: impl Into<Operand<'a, F>>,
        sub: impl Into<Operand<'a, F>>,
    ) -> Result<()> {
        let (main, sub) = (main.into(), sub.into());
        const WHAT: &str = "RtAnimInterpolatorAddSubInterpolator";
        if self.operand_layout(&main).is_sub || !self.operand_layout(&sub).is_sub {
            return Err(Error::usage(format!(
                "{WHAT}: the first input must have the parent topology and the second be a \
                 sub-interpolator"
            )));
        }
        let cbs = self.need_callbacks(WHAT)?;
        self.combine_sub(WHAT, &main, &sub, &|a, b| cbs.add_frames(a, b))
    }
}
