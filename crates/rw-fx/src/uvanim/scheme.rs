//! The two RtAnim interpolation schemes of RpUVAnim (spec ch19 §1.3, §4.3, R‑UV‑6…12):
//! linear keyframes (0x1C0, the matrix itself) and parametric keyframes (0x1C1: rotation
//! about the texture centre, scales, skew and translation).
//!
//! Both schemes interpolate into the same frame type, [`UvInterpFrame`], so one
//! interpolator plays either (RenderWare's `RpUVAnimKeyFrameData` union).

use std::f32::consts::PI;

use rw_anim::anim::InterpFrame;
use rw_anim::anim::{KeyFrame, PrevLinks, Scheme, SchemeInfo, StreamedKeyFrames};
use rw_anim::stdkey::pair_alpha;
use rw_core::anim_chunk::{SCHEME_UV_LINEAR, SCHEME_UV_PARAM};
use rw_core::error::{Error, Result};
use rw_core::stream::{Reader, Writer};

use crate::matfx::UvMatrix;

use super::{UvAnimCustom, MAX_SLOTS, NAME_SIZE};

/// `rpUVANIMLINEARKEYFRAMETYPEID`.
pub const LINEAR_TYPE_ID: i32 = SCHEME_UV_LINEAR;
/// `rpUVANIMPARAMKEYFRAMETYPEID`.
pub const PARAM_TYPE_ID: i32 = SCHEME_UV_PARAM;
/// `RPUVANIM_CURRENT_STREAM_VERSION`: the first word of the keyframe stream.
pub const UV_STREAM_VERSION: u32 = 0;
/// Bytes of one streamed keyframe: time, six numbers, previous keyframe index.
pub const STREAM_KEY_FRAME_SIZE: usize = 32;
/// `rpUVAnimPivot`'s negation: the centre the parametric rotation turns about.
pub const PIVOT: [f32; 2] = [0.5, 0.5];

/// `RpUVAnimLinearKeyFrameData`: the matrix as `uv[0..6]` = right.x, right.y, up.x, up.y,
/// pos.x, pos.y.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearKeyData {
    /// `uv[6]`.
    pub uv: [f32; 6],
}

impl Default for LinearKeyData {
    /// The identity.
    fn default() -> Self {
        LinearKeyData {
            uv: UvMatrix::IDENTITY.to_array(),
        }
    }
}

/// `RpUVAnimParamKeyFrameData`: `theta` (radians), scales `s0` (x) and `s1` (y), `skew`, and
/// translation `(x, y)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamKeyData {
    /// Rotation about the texture centre, radians.
    pub theta: f32,
    /// Scale of u.
    pub s0: f32,
    /// Scale of v.
    pub s1: f32,
    /// Skew.
    pub skew: f32,
    /// Translation of u.
    pub x: f32,
    /// Translation of v.
    pub y: f32,
}

impl Default for ParamKeyData {
    /// The identity (no rotation, unit scales).
    fn default() -> Self {
        ParamKeyData {
            theta: 0.0,
            s0: 1.0,
            s1: 1.0,
            skew: 0.0,
            x: 0.0,
            y: 0.0,
        }
    }
}

impl ParamKeyData {
    /// The six numbers in stream order: θ, s0, s1, skew, x, y.
    pub fn to_array(&self) -> [f32; 6] {
        [self.theta, self.s0, self.s1, self.skew, self.x, self.y]
    }

    /// From six numbers in stream order.
    pub fn from_array(a: [f32; 6]) -> Self {
        ParamKeyData {
            theta: a[0],
            s0: a[1],
            s1: a[2],
            skew: a[3],
            x: a[4],
            y: a[5],
        }
    }

    /// The keyframe's matrix (R‑UV‑12): `B·T(−p)·Rz(θ)·T(p)` with `B: right = (s0, skew),
    /// up = (0, s1), pos = (x, y)` and pivot `p = (0.5, 0.5)`, so the rotation about the
    /// texture centre comes after scale, skew and translation.
    pub fn to_matrix(&self) -> UvMatrix {
        let (s, c) = self.theta.sin_cos();
        let (px, py) = (self.x - PIVOT[0], self.y - PIVOT[1]);
        UvMatrix {
            right: [self.s0 * c - self.skew * s, self.s0 * s + self.skew * c],
            up: [-self.s1 * s, self.s1 * c],
            pos: [px * c - py * s + PIVOT[0], px * s + py * c + PIVOT[1]],
        }
    }

    /// `RpUVAnimParamKeyFrameDataInitFromMatrix` (R‑UV‑11, lossy): `θ = atan2(−up.x,
    /// right.x)`, then `M' = M·T(−p)·Rz(−θ)·T(p)` gives `s0 = M'.right.x`, `skew =
    /// M'.right.y`, `s1 = M'.up.y`, `(x, y) = M'.pos`; `M'.up.x` is dropped.
    pub fn from_matrix(m: &UvMatrix) -> Self {
        let theta = (-m.up[0]).atan2(m.right[0]);
        let back = UvMatrix::translation(-PIVOT[0], -PIVOT[1])
            .mul(&UvMatrix::rotation(-theta))
            .mul(&UvMatrix::translation(PIVOT[0], PIVOT[1]));
        let mp = m.mul(&back);
        ParamKeyData {
            theta,
            s0: mp.right[0],
            s1: mp.up[1],
            skew: mp.right[1],
            x: mp.pos[0],
            y: mp.pos[1],
        }
    }
}

/// `RpUVAnimInterpFrame`: an interpolated frame of either scheme (the data union).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum UvInterpFrame {
    /// A frame of the linear scheme.
    Linear(LinearKeyData),
    /// A frame of the parametric scheme.
    Param(ParamKeyData),
}

impl Default for UvInterpFrame {
    /// The identity.
    fn default() -> Self {
        UvInterpFrame::Linear(LinearKeyData::default())
    }
}

impl InterpFrame for UvInterpFrame {
    type Output = UvMatrix;
}

impl UvInterpFrame {
    /// `RpUVAnim{Linear,Param}KeyFrameApply`: the frame's matrix (R‑UV‑12).
    #[inline]
    pub fn to_matrix(&self) -> UvMatrix {
        match self {
            UvInterpFrame::Linear(l) => UvMatrix::from_array(l.uv),
            UvInterpFrame::Param(p) => p.to_matrix(),
        }
    }

    fn as_linear(&self) -> LinearKeyData {
        match self {
            UvInterpFrame::Linear(l) => *l,
            UvInterpFrame::Param(p) => LinearKeyData {
                uv: p.to_matrix().to_array(),
            },
        }
    }

    fn as_param(&self) -> ParamKeyData {
        match self {
            UvInterpFrame::Param(p) => *p,
            UvInterpFrame::Linear(l) => ParamKeyData::from_matrix(&UvMatrix::from_array(l.uv)),
        }
    }
}

fn lerp6(a: &[f32; 6], b: &[f32; 6], t: f32) -> [f32; 6] {
    let mut o = [0.0; 6];
    for i in 0..6 {
        o[i] = a[i] + t * (b[i] - a[i]);
    }
    o
}

/// `RpUVAnimLinearKeyFrameInterpolate` / `…Blend` (R‑UV‑6, R‑UV‑8): every number lerped.
#[inline]
pub fn linear_lerp(a: &LinearKeyData, b: &LinearKeyData, t: f32) -> LinearKeyData {
    LinearKeyData {
        uv: lerp6(&a.uv, &b.uv, t),
    }
}

/// `RpUVAnimParamKeyFrameInterpolate` / `…Blend` (R‑UV‑7, R‑UV‑8): θ along the shorter arc
/// (one correction of ±2π when the difference is past ±π, the result not re-wrapped), the
/// other five numbers lerped.
#[inline]
pub fn param_lerp(a: &ParamKeyData, b: &ParamKeyData, t: f32) -> ParamKeyData {
    let mut d = b.theta - a.theta;
    if d < -PI {
        d += 2.0 * PI;
    } else if d > PI {
        d -= 2.0 * PI;
    }
    let mut o = ParamKeyData::from_array(lerp6(&a.to_array(), &b.to_array(), t));
    o.theta = a.theta + t * d;
    o
}

/// `RpUVAnimLinearKeyFrameAdd` (R‑UV‑9): `A2×2·B2×2`, translations added.
pub fn linear_add(a: &LinearKeyData, b: &LinearKeyData) -> LinearKeyData {
    let (a, b) = (&a.uv, &b.uv);
    LinearKeyData {
        uv: [
            a[0] * b[0] + a[1] * b[2],
            a[0] * b[1] + a[1] * b[3],
            a[2] * b[0] + a[3] * b[2],
            a[2] * b[1] + a[3] * b[3],
            a[4] + b[4],
            a[5] + b[5],
        ],
    }
}

/// `RpUVAnimLinearKeyFrameMulRecip` (R‑UV‑9, §8.12): the inverse of the start's 2×2 times the
/// keyframe's 2×2 (only when the determinant is not 0; RenderWare's index typo is not
/// reproduced), the start's translation subtracted, so that [`linear_add`]`(start, delta)`
/// gives the keyframe back.
pub fn linear_mul_recip(k: &mut LinearKeyData, start: &LinearKeyData) {
    let s = &start.uv;
    let det = s[0] * s[3] - s[1] * s[2];
    let o = k.uv;
    if det != 0.0 {
        let inv = [s[3] / det, -s[1] / det, -s[2] / det, s[0] / det];
        k.uv[0] = inv[0] * o[0] + inv[1] * o[2];
        k.uv[1] = inv[0] * o[1] + inv[1] * o[3];
        k.uv[2] = inv[2] * o[0] + inv[3] * o[2];
        k.uv[3] = inv[2] * o[1] + inv[3] * o[3];
    }
    k.uv[4] = o[4] - s[4];
    k.uv[5] = o[5] - s[5];
}

fn read_custom(r: &mut Reader<'_>) -> Result<UvAnimCustom> {
    let at = r.offset();
    let v = r.u32()?;
    if v != UV_STREAM_VERSION {
        return Err(Error::invalid(
            at,
            format!("UV animation stream version {v} (expected 0)"),
        ));
    }
    let name = r.array::<NAME_SIZE>()?;
    let mut map = [0u32; MAX_SLOTS];
    for m in &mut map {
        *m = r.u32()?;
    }
    Ok(UvAnimCustom {
        name,
        node_to_channel: map,
        stream_initial_prev: Vec::new(),
    })
}

/// Reads the keyframes of either scheme (§4.3): the node count is the index of the first
/// keyframe whose previous index is 0; the first `numNodes` keyframes have no previous
/// keyframe whatever their stored index says (RenderWare writes junk; it is kept for the
/// rewrite); every later keyframe must name an earlier one.
fn read_frames<K>(
    r: &mut Reader<'_>,
    num_frames: usize,
    data: impl Fn([f32; 6]) -> K,
) -> Result<(Vec<KeyFrame<K>>, UvAnimCustom)> {
    let mut custom = read_custom(r)?;
    let n = r.check_count(
        "UV animation keyframes",
        num_frames as i64,
        STREAM_KEY_FRAME_SIZE,
    )?;
    let start = r.offset();
    let mut raw = Vec::with_capacity(n);
    for _ in 0..n {
        let time = r.f32()?;
        let mut d = [0.0f32; 6];
        for x in &mut d {
            *x = r.f32()?;
        }
        let prev = r.i32()?;
        raw.push((time, d, prev));
    }
    let num_nodes = raw
        .iter()
        .skip(1)
        .position(|k| k.2 == 0)
        .map(|p| p + 1)
        .ok_or_else(|| {
            Error::invalid(
                start,
                "no UV keyframe links to keyframe 0, so the animation has no node count",
            )
        })?;
    if num_nodes > MAX_SLOTS || 2 * num_nodes > n {
        return Err(Error::invalid(
            start,
            format!(
                "{n} UV keyframes cannot hold {num_nodes} nodes (at most 8, two keyframes each)"
            ),
        ));
    }
    let mut frames = Vec::with_capacity(n);
    for (i, (time, d, p)) in raw.into_iter().enumerate() {
        let prev = if i < num_nodes {
            custom.stream_initial_prev.push(p);
            None
        } else if p >= 0 && (p as usize) < i {
            Some(p as u32)
        } else {
            return Err(Error::invalid(
                start + (i * STREAM_KEY_FRAME_SIZE + 28) as u64,
                format!("UV keyframe {i} names previous keyframe {p}, which is not before it"),
            ));
        };
        frames.push(KeyFrame::new(prev, time, data(d)));
    }
    Ok((frames, custom))
}

/// Writes the custom data and the keyframes. A keyframe without a previous one writes the
/// index read from the stream, else its node's last keyframe (what the SDK's uvanim example
/// writes; never 0), else −1.
fn write_frames<K>(
    frames: &[KeyFrame<K>],
    custom: &UvAnimCustom,
    data: impl Fn(&K) -> [f32; 6],
    w: &mut Writer,
) {
    w.u32(UV_STREAM_VERSION);
    w.bytes(&custom.name);
    for m in custom.node_to_channel {
        w.u32(m);
    }
    let mut next = vec![u32::MAX; frames.len()];
    for (i, k) in frames.iter().enumerate() {
        if let Some(p) = k.prev {
            if let Some(s) = next.get_mut(p as usize) {
                *s = i as u32;
            }
        }
    }
    let last_of = |i: usize| -> i32 {
        let mut k = i;
        for _ in 0..frames.len() {
            match next[k] {
                u32::MAX => break,
                s => k = s as usize,
            }
        }
        if k == i || k == 0 {
            -1
        } else {
            k as i32
        }
    };
    let mut initial = 0;
    for (i, k) in frames.iter().enumerate() {
        w.f32(k.time);
        for x in data(&k.data) {
            w.f32(x);
        }
        let p = match k.prev {
            Some(p) => p as i32,
            None => {
                let v = custom
                    .stream_initial_prev
                    .get(initial)
                    .copied()
                    .unwrap_or_else(|| last_of(i));
                initial += 1;
                v
            }
        };
        w.i32(p);
    }
}

/// `RpUVAnimKeyFrameStreamGetSize` of either scheme: version, name, map, keyframes.
fn uv_stream_size(num_frames: usize) -> usize {
    4 + NAME_SIZE + 4 * MAX_SLOTS + STREAM_KEY_FRAME_SIZE * num_frames
}

fn uv_info(type_id: i32) -> SchemeInfo {
    SchemeInfo {
        type_id,
        // RpUVAnimKeyFrame: prevFrame pointer, time, six numbers (32-bit RenderWare).
        anim_key_frame_size: 32,
        // RtAnimInterpFrameHeader (two pointers) + six numbers.
        interp_key_frame_size: 32,
        // name, channel map, reference count.
        custom_data_size: (NAME_SIZE + 4 * MAX_SLOTS + 4) as i32,
    }
}

/// The linear UV keyframe scheme (`rpUVANIMLINEARKEYFRAMETYPEID` 0x1C0).
#[derive(Debug, Clone, Copy, Default)]
pub struct UvLinearScheme;

/// The parametric UV keyframe scheme (`rpUVANIMPARAMKEYFRAMETYPEID` 0x1C1).
#[derive(Debug, Clone, Copy, Default)]
pub struct UvParamScheme;

impl Scheme for UvLinearScheme {
    type Key = LinearKeyData;
    type Frame = UvInterpFrame;
    type Custom = UvAnimCustom;

    fn info(&self) -> SchemeInfo {
        uv_info(LINEAR_TYPE_ID)
    }

    /// `RpUVAnimLinearKeyFrameApply`.
    fn apply(&self, frame: &UvInterpFrame) -> UvMatrix {
        frame.to_matrix()
    }

    /// `RpUVAnimLinearKeyFrameBlend` (a parametric input is converted to its matrix).
    fn blend(&self, in1: &UvInterpFrame, in2: &UvInterpFrame, alpha: f32) -> UvInterpFrame {
        UvInterpFrame::Linear(linear_lerp(&in1.as_linear(), &in2.as_linear(), alpha))
    }

    /// `RpUVAnimLinearKeyFrameInterpolate` (R‑UV‑6).
    #[inline]
    fn interpolate(
        &self,
        k1: &KeyFrame<LinearKeyData>,
        k2: &KeyFrame<LinearKeyData>,
        time: f32,
        _custom: &UvAnimCustom,
    ) -> UvInterpFrame {
        let a = pair_alpha(k1.time, k2.time, time);
        UvInterpFrame::Linear(linear_lerp(&k1.data, &k2.data, a))
    }

    /// `RpUVAnimLinearKeyFrameAdd`.
    fn add(&self, in1: &UvInterpFrame, in2: &UvInterpFrame) -> UvInterpFrame {
        UvInterpFrame::Linear(linear_add(&in1.as_linear(), &in2.as_linear()))
    }

    /// `RpUVAnimLinearKeyFrameMulRecip`.
    fn mul_recip(
        &self,
        key: &mut KeyFrame<LinearKeyData>,
        start: &UvInterpFrame,
        _custom: &UvAnimCustom,
    ) {
        linear_mul_recip(&mut key.data, &start.as_linear());
    }

    /// `RpUVAnimKeyFrameStreamRead` for linear keyframes.
    fn stream_read(
        &self,
        r: &mut Reader<'_>,
        num_frames: usize,
        _links: &mut PrevLinks,
    ) -> Result<StreamedKeyFrames<Self>> {
        read_frames(r, num_frames, |uv| LinearKeyData { uv })
    }

    /// `RpUVAnimKeyFrameStreamWrite` for linear keyframes.
    fn stream_write(
        &self,
        frames: &[KeyFrame<LinearKeyData>],
        custom: &UvAnimCustom,
        _links: &PrevLinks,
        w: &mut Writer,
    ) {
        write_frames(frames, custom, |k| k.uv, w);
    }

    /// `RpUVAnimKeyFrameStreamGetSize`: 4 + 32 + 32 + 32 per keyframe.
    fn stream_size(&self, num_frames: usize, _custom: &UvAnimCustom) -> usize {
        uv_stream_size(num_frames)
    }
}

impl Scheme for UvParamScheme {
    type Key = ParamKeyData;
    type Frame = UvInterpFrame;
    type Custom = UvAnimCustom;

    fn info(&self) -> SchemeInfo {
        uv_info(PARAM_TYPE_ID)
    }

    /// `RpUVAnimParamKeyFrameApply`.
    fn apply(&self, frame: &UvInterpFrame) -> UvMatrix {
        frame.to_matrix()
    }

    /// `RpUVAnimParamKeyFrameBlend` (a linear input is converted with R‑UV‑11).
    fn blend(&self, in1: &UvInterpFrame, in2: &UvInterpFrame, alpha: f32) -> UvInterpFrame {
        UvInterpFrame::Param(param_lerp(&in1.as_param(), &in2.as_param(), alpha))
    }

    /// `RpUVAnimParamKeyFrameInterpolate` (R‑UV‑7).
    #[inline]
    fn interpolate(
        &self,
        k1: &KeyFrame<ParamKeyData>,
        k2: &KeyFrame<ParamKeyData>,
        time: f32,
        _custom: &UvAnimCustom,
    ) -> UvInterpFrame {
        let a = pair_alpha(k1.time, k2.time, time);
        UvInterpFrame::Param(param_lerp(&k1.data, &k2.data, a))
    }

    /// `RpUVAnimParamKeyFrameAdd`: not implemented by RenderWare (it asserts); here the
    /// matrices are composed as the linear scheme does, and the result is a linear frame.
    fn add(&self, in1: &UvInterpFrame, in2: &UvInterpFrame) -> UvInterpFrame {
        UvInterpFrame::Linear(linear_add(&in1.as_linear(), &in2.as_linear()))
    }

    /// `RpUVAnimParamKeyFrameMulRecip`: not implemented by RenderWare (it asserts); the
    /// parameters are left unchanged.
    fn mul_recip(
        &self,
        _key: &mut KeyFrame<ParamKeyData>,
        _start: &UvInterpFrame,
        _custom: &UvAnimCustom,
    ) {
    }

    /// `RpUVAnimKeyFrameStreamRead` for parametric keyframes.
    fn stream_read(
        &self,
        r: &mut Reader<'_>,
        num_frames: usize,
        _links: &mut PrevLinks,
    ) -> Result<StreamedKeyFrames<Self>> {
        read_frames(r, num_frames, ParamKeyData::from_array)
    }

    /// `RpUVAnimKeyFrameStreamWrite` for parametric keyframes.
    fn stream_write(
        &self,
        frames: &[KeyFrame<ParamKeyData>],
        custom: &UvAnimCustom,
        _links: &PrevLinks,
        w: &mut Writer,
    ) {
        write_frames(frames, custom, ParamKeyData::to_array, w);
    }

    /// `RpUVAnimKeyFrameStreamGetSize`.
    fn stream_size(&self, num_frames: usize, _custom: &UvAnimCustom) -> usize {
        uv_stream_size(num_frames)
    }
}
