//! `rpDMorphInterpolator`: plays a [`DMorphAnimation`] into one contribution value per
//! target (R-DM-17 to R-DM-23). The atomic API wraps it; exporters use it directly.

use std::sync::Arc;

use rw_core::error::{Error, Result};

use super::anim::DMorphAnimation;
use super::NULL_FRAME;

/// The state of a DMorph animation being played: total time, and per target the current
/// frame ([`NULL_FRAME`] when the target is disconnected) and the time inside it.
#[derive(Debug, Clone, PartialEq)]
pub struct DMorphInterpolator {
    animation: Arc<DMorphAnimation>,
    anim_time: f32,
    curr_frames: Vec<u32>,
    curr_times: Vec<f32>,
}

/// Whole turns of a frame cycle are skipped only when the time spans more than this many.
const SKIP_TURNS: f64 = 64.0;

/// For a time `t` into frame `start`: when following `next` from `start` runs into a cycle and
/// `t` spans more than [`SKIP_TURNS`] turns of it past the way in, `t` less all but one or two
/// of those turns (in f64), and whether a turn moves to a lower frame index (a loop,
/// R-DM-19). Otherwise `t` unchanged and `false`.
fn skip_turns(frames: &[super::DMorphFrame], start: u32, t: f32) -> (f32, bool) {
    let mut pos_of = vec![usize::MAX; frames.len()];
    let mut path: Vec<(u32, f64)> = Vec::new();
    let mut time = 0.0f64;
    let mut f = start;
    loop {
        let Some(fr) = frames.get(f as usize) else {
            return (t, false);
        };
        pos_of[f as usize] = path.len();
        path.push((f, time));
        time += f64::from(fr.duration);
        let next = fr.next_frame;
        if next == NULL_FRAME || next as usize >= frames.len() {
            return (t, false);
        }
        if pos_of[next as usize] != usize::MAX {
            let p = pos_of[next as usize];
            let prefix = path[p].1;
            let turn = time - prefix;
            let looped = path[p..]
                .iter()
                .zip(path[p + 1..].iter().map(|e| e.0).chain([next]))
                .any(|(&(from, _), to)| to < from);
            let tt = f64::from(t);
            if turn <= 0.0 || tt <= prefix + SKIP_TURNS * turn {
                return (t, false);
            }
            let k = ((tt - prefix) / turn).floor() - 1.0;
            return ((tt - k * turn) as f32, looped);
        }
        f = next;
    }
}

impl DMorphInterpolator {
    /// `RpDMorphAtomicSetAnimation` (R-DM-17): `animTime = 0`; for each of the `values.len()`
    /// geometry targets, a target with frames in the animation starts at frame 0 with
    /// `value = frames[0].startValue`, any other target is disconnected with value 0.
    pub fn new(animation: Arc<DMorphAnimation>, values: &mut [f32]) -> DMorphInterpolator {
        let n = values.len();
        let mut curr_frames = vec![NULL_FRAME; n];
        for (i, v) in values.iter_mut().enumerate() {
            match animation.frames(i).first() {
                Some(f) => {
                    curr_frames[i] = 0;
                    *v = f.start_value;
                }
                None => *v = 0.0,
            }
        }
        DMorphInterpolator {
            animation,
            anim_time: 0.0,
            curr_frames,
            curr_times: vec![0.0; n],
        }
    }

    /// The animation played.
    pub fn animation(&self) -> &Arc<DMorphAnimation> {
        &self.animation
    }

    /// `RpDMorphAtomicGetAnimTime`: the total time added since SetAnimation, loops included
    /// (R-DM-20).
    pub fn anim_time(&self) -> f32 {
        self.anim_time
    }

    /// The number of targets played (the geometry's at SetAnimation).
    pub fn num_targets(&self) -> usize {
        self.curr_frames.len()
    }

    /// `RpDMorphAtomicAddTime` (R-DM-18): advances every connected target by `dt` and writes
    /// its value; returns whether any target looped (moved to a lower frame index, R-DM-19).
    ///
    /// A frame that expires into NULLFRAME disconnects its target and leaves the value as last
    /// computed (§8 item 37). `dt` must be finite and ≥ 0 (R-DM-22). A time spanning more
    /// than 64 turns of a frame cycle skips whole turns at once (in f64; the result equals
    /// stepping frame by frame up to float rounding, and stepping in f32 as RenderWare does
    /// would lose the time entirely once it dwarfs the durations), so no `dt` makes this hang; `values` shorter than the
    /// targets played is an error.
    pub fn add_time(&mut self, dt: f32, values: &mut [f32]) -> Result<bool> {
        if !(dt >= 0.0 && dt.is_finite()) {
            return Err(Error::usage(format!(
                "RpDMorphAtomicAddTime: time {dt} (must be finite and ≥ 0)"
            )));
        }
        if values.len() < self.curr_frames.len() {
            return Err(Error::usage(format!(
                "RpDMorphAtomicAddTime: {} values for {} targets",
                values.len(),
                self.curr_frames.len()
            )));
        }
        self.anim_time += dt;
        let mut looped = false;
        #[allow(clippy::needless_range_loop)] // three parallel arrays by target index
        for i in 0..self.curr_frames.len() {
            if self.curr_frames[i] == NULL_FRAME {
                continue;
            }
            let frames = self.animation.frames(i);
            let limit = (frames.len() + 2) * (SKIP_TURNS as usize + 4);
            let mut cur = self.curr_frames[i];
            let mut t = self.curr_times[i] + dt;
            let mut frame = frames.get(cur as usize);
            if frame.is_some_and(|f| f64::from(t) > SKIP_TURNS * f64::from(f.duration)) {
                let (rest, skipped_loop) = skip_turns(frames, cur, t);
                t = rest;
                looped |= skipped_loop;
            }
            let mut steps = 0usize;
            while let Some(f) = frame {
                if t <= f.duration {
                    break;
                }
                t -= f.duration;
                let next = f.next_frame;
                if next == NULL_FRAME {
                    frame = None;
                    break;
                }
                looped |= next < cur;
                cur = next;
                frame = frames.get(cur as usize);
                steps += 1;
                if steps == frames.len() + 1 {
                    // On a cycle now: skip whole turns of it if many remain.
                    let (rest, skipped_loop) = skip_turns(frames, cur, t);
                    t = rest;
                    looped |= skipped_loop;
                }
                if steps > limit {
                    return Err(Error::usage(format!(
                        "RpDMorphAtomicAddTime: target {i} makes no progress through its frames"
                    )));
                }
            }
            match frame {
                Some(f) => {
                    self.curr_frames[i] = cur;
                    self.curr_times[i] = t;
                    values[i] =
                        f.start_value + t * f.recip_duration * (f.end_value - f.start_value);
                }
                None => {
                    self.curr_frames[i] = NULL_FRAME;
                    self.curr_times[i] = t;
                }
            }
        }
        Ok(looped)
    }

    fn check_target(&self, target: usize) -> Result<()> {
        if target >= self.curr_frames.len() {
            return Err(Error::usage(format!(
                "DMorph interpolator: target {target} of {}",
                self.curr_frames.len()
            )));
        }
        Ok(())
    }

    /// `RpDMorphAtomicSetAnimFrame(atomic, target, frame)` (R-DM-23): jumps to the start of
    /// `frame` (time 0, value = startValue); NULLFRAME disconnects the target and leaves its
    /// value.
    pub fn set_frame(&mut self, target: usize, frame: u32, values: &mut [f32]) -> Result<()> {
        self.check_target(target)?;
        if frame == NULL_FRAME {
            self.curr_frames[target] = NULL_FRAME;
            self.curr_times[target] = 0.0;
            return Ok(());
        }
        let f = self
            .animation
            .frame(target, frame as usize)
            .ok_or_else(|| {
                Error::usage(format!(
                    "RpDMorphAtomicSetAnimFrame: frame {frame} of {} (target {target})",
                    self.animation.num_frames(target)
                ))
            })?;
        let v = values.get_mut(target).ok_or_else(|| {
            Error::usage(format!("RpDMorphAtomicSetAnimFrame: no value {target}"))
        })?;
        *v = f.start_value;
        self.curr_frames[target] = frame;
        self.curr_times[target] = 0.0;
        Ok(())
    }

    /// `RpDMorphAtomicGetAnimFrame`: the current frame of a target, NULLFRAME when
    /// disconnected (`None` for a target past the played ones).
    pub fn frame(&self, target: usize) -> Option<u32> {
        self.curr_frames.get(target).copied()
    }

    /// `RpDMorphAtomicSetAnimFrameTime(atomic, target, t)` (R-DM-23): `0 ≤ t ≤ duration` of the
    /// current frame; value = start + t·recip·(end − start). An error when the target is
    /// disconnected.
    pub fn set_frame_time(&mut self, target: usize, t: f32, values: &mut [f32]) -> Result<()> {
        self.check_target(target)?;
        let cur = self.curr_frames[target];
        let f = self.animation.frame(target, cur as usize).ok_or_else(|| {
            Error::usage(format!(
                "RpDMorphAtomicSetAnimFrameTime: target {target} is disconnected"
            ))
        })?;
        if !(0.0..=f.duration).contains(&t) {
            return Err(Error::usage(format!(
                "RpDMorphAtomicSetAnimFrameTime: time {t} outside 0..={}",
                f.duration
            )));
        }
        let v = values.get_mut(target).ok_or_else(|| {
            Error::usage(format!("RpDMorphAtomicSetAnimFrameTime: no value {target}"))
        })?;
        *v = f.start_value + t * f.recip_duration * (f.end_value - f.start_value);
        self.curr_times[target] = t;
        Ok(())
    }

    /// `RpDMorphAtomicGetAnimFrameTime`: the time inside the current frame (0 at its start).
    pub fn frame_time(&self, target: usize) -> Option<f32> {
        self.curr_times.get(target).copied()
    }
}
