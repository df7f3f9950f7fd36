//! The time-handling job of an interpolator (spec §3.6): keyframe pairs per node, the next
//! keyframe to consume, and the interpolated frames, advanced forwards or backwards through an
//! animation. The interpolator wraps it with callbacks; `RtAnimAnimationMakeDelta` uses it
//! directly to sample an animation.

use super::animation::PlayableAnimation;
use super::scheme::{InterpFrame, PairCache};

/// Wrap iterations done one duration at a time before falling back to a remainder (RenderWare
/// subtracts the duration in a loop, which never ends once the time is so large that
/// subtracting the duration no longer changes it).
const MAX_WRAPS: u32 = 1 << 16;

/// `while t > d { t -= d }`, noting whether any wrapped time reached `cb_time`.
fn wrap_forward(mut t: f32, d: f32, cb_time: f32, triggered: &mut bool) -> f32 {
    let mut n = 0;
    while t > d {
        let nt = t - d;
        *triggered |= nt >= cb_time;
        if nt == t || n >= MAX_WRAPS || nt.is_nan() {
            let r = t % d;
            t = if r > 0.0 { r } else { d };
            break;
        }
        t = nt;
        n += 1;
    }
    t
}

/// `while t < 0 { t += d }`.
fn wrap_backward(mut t: f32, d: f32) -> f32 {
    let mut n = 0;
    while t < 0.0 {
        let nt = t + d;
        if nt == t || n >= MAX_WRAPS || nt.is_nan() {
            let r = t.rem_euclid(d);
            t = if r.is_finite() { r } else { 0.0 };
            break;
        }
        t = nt;
        n += 1;
    }
    t
}

/// Playback state: `currentTime`, `pNextFrame`, the `RtAnimInterpFrameHeader` pair of every
/// node, and the interpolated frames.
#[derive(Debug, Clone)]
pub(crate) struct PlayState<F> {
    pub(crate) current_time: f32,
    /// Index of the next keyframe to consume; `None` once a backwards step invalidated it.
    pub(crate) next: Option<usize>,
    pub(crate) pairs: Vec<[u32; 2]>,
    pub(crate) frames: Vec<F>,
    last_node: usize,
    /// The scheme's per-pair scratch, cleared when an animation starts.
    cache: PairCache,
}

impl<F: InterpFrame> PlayState<F> {
    pub(crate) fn new(num_nodes: usize) -> Self {
        PlayState {
            current_time: 0.0,
            next: None,
            pairs: vec![[0, 0]; num_nodes],
            frames: vec![F::default(); num_nodes],
            last_node: 0,
            cache: PairCache::default(),
        }
    }

    fn reset_pairs(&mut self) {
        let n = self.pairs.len();
        for (i, p) in self.pairs.iter_mut().enumerate() {
            *p = [i as u32, (n + i) as u32];
        }
        self.next = Some(2 * n);
        self.last_node = n.saturating_sub(1);
    }

    /// `RtAnimInterpolatorSetCurrentAnim` steps 2–4: time 0, pairs `(n, N+n)`, frames
    /// interpolated at 0, next keyframe `2N`.
    pub(crate) fn start<A: ?Sized + PlayableAnimation<F>>(&mut self, anim: &A) {
        self.current_time = 0.0;
        self.reset_pairs();
        self.cache.clear();
        anim.interpolate_nodes(&self.pairs, 0.0, &mut self.frames);
    }

    /// Consumes keyframes whose previous keyframe is not later than `t`.
    fn advance<A: ?Sized + PlayableAnimation<F>>(&mut self, anim: &A, t: f32) {
        let n = self.pairs.len();
        let Some(mut next) = self.next else { return };
        if n == 0 {
            return;
        }
        let total = anim.num_frames();
        let pairs = &mut self.pairs[..];
        let mut last = self.last_node;
        while next < total {
            let Some(p) = anim.key_prev(next) else { break };
            if anim.key_time(p as usize) > t {
                break;
            }
            // The search starts after the last node updated and wraps around.
            let start = if last + 1 >= n { 0 } else { last + 1 };
            // Most often the very node searched first (keyframes alternate between nodes).
            let m = if pairs.get(start).is_some_and(|q| q[1] == p) {
                start
            } else {
                let Some(m) = (start..n).chain(0..start).find(|&m| pairs[m][1] == p) else {
                    break;
                };
                m
            };
            if let Some(slot) = pairs.get_mut(m) {
                *slot = [p, next as u32];
            }
            last = m;
            next += 1;
        }
        self.last_node = last;
        self.next = Some(next);
    }

    /// `RtAnimInterpolatorAddAnimTime` without callbacks, for `dt > 0`: returns whether the
    /// timed callback at `cb_time` triggered and whether the animation looped.
    pub(crate) fn add<A: ?Sized + PlayableAnimation<F>>(
        &mut self,
        anim: &A,
        dt: f32,
        cb_time: f32,
    ) -> (bool, bool) {
        let d = anim.duration();
        let mut t = self.current_time;
        let mut triggered = t < cb_time && t + dt >= cb_time;
        t += dt;
        let mut looped = false;
        if t > d {
            t = wrap_forward(t, d, cb_time, &mut triggered);
            looped = true;
            self.reset_pairs();
        }
        if self.next.is_none() {
            self.reset_pairs();
        }
        self.current_time = t;
        self.advance(anim, t);
        anim.interpolate_nodes_cached(&self.pairs, t, &mut self.frames, &mut self.cache);
        (triggered, looped)
    }

    /// `RtAnimInterpolatorSubAnimTime` without callbacks, for `dt > 0`.
    pub(crate) fn sub<A: ?Sized + PlayableAnimation<F>>(
        &mut self,
        anim: &A,
        dt: f32,
        cb_time: f32,
    ) -> (bool, bool) {
        let d = anim.duration();
        let mut t = self.current_time;
        let mut triggered = t > cb_time && t - dt <= cb_time;
        t -= dt;
        if t < 0.0 {
            let t = wrap_backward(t, d);
            self.start(anim);
            if t > 0.0 {
                // RenderWare plays forward from 0 with AddAnimTime, whose own trigger test
                // counts too (§8-A19); the callback still fires at most once per call.
                let (inner, _) = self.add(anim, t, cb_time);
                triggered |= inner;
            }
            triggered |= t < cb_time;
            return (triggered, true);
        }
        self.current_time = t;
        let total = anim.num_frames();
        for pair in &mut self.pairs {
            let [mut k1, mut k2] = *pair;
            let mut steps = 0;
            while t < anim.key_time(k1 as usize) && steps < total {
                match anim.key_prev(k1 as usize) {
                    Some(p) => {
                        k2 = k1;
                        k1 = p;
                    }
                    None => break,
                }
                steps += 1;
            }
            *pair = [k1, k2];
        }
        self.next = None;
        anim.interpolate_nodes_cached(&self.pairs, t, &mut self.frames, &mut self.cache);
        (triggered, false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wraps_terminate_for_huge_times() {
        let mut trig = false;
        let t = wrap_forward(1.0e9, 0.7, -1.0, &mut trig);
        assert!(t > 0.0 && t <= 0.7, "{t}");
        assert!(trig);
        let t = wrap_backward(-1.0e9, 0.7);
        assert!((0.0..=0.7).contains(&t), "{t}");
        let mut trig = false;
        assert_eq!(wrap_forward(10.5, 4.0, 100.0, &mut trig), 2.5);
        assert!(!trig);
        assert_eq!(wrap_backward(-0.5, 4.0), 3.5);
    }
}
