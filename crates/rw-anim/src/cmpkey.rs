//! RtCmpKey — compressed keyframes (`rtANIMCOMPRESSEDKEYFRAMETYPEID` = 2, User Guide Volume II
//! §18.6).
//!
//! A compressed keyframe stores its rotation and its translation as seven 16-bit floats.
//! The User Guide calls them "16-bit fixed point"; RenderWare 3.7 (and every 3.7 file) uses a
//! custom half float: 1 sign bit, 4 exponent bits and 11 mantissa bits, exponent bias 15, no
//! subnormals, no infinities (spec §3.10, [`compress_float`], [`decompress_float`]).
//! Translations are normalised per animation into [−1, 1] by an offset and a scale kept as the
//! animation's custom data ([`CmpKeyCustom`]). Interpolated frames are plain
//! [`HAnimInterpFrame`]s, so compressed animations play on the same interpolators as standard
//! ones and blend with them.
//!
//! Stream layout: per keyframe (22 bytes) `f32 time, u16 qx, qy, qz, qr, tx, ty, tz,
//! i32 prevFrameOffset` (previous keyframe index × 24, the 32-bit in-memory size), then 24
//! bytes of custom data `f32 offset.xyz, scalar.xyz`.

use std::sync::Arc;

use glam::{Quat, Vec3};
use rw_core::error::Result;
use rw_core::stream::{Reader, Writer};
use rw_core::types::RwMatrix;

use crate::anim::{AnimRegistry, Animation, KeyFrame, PrevLinks, Scheme, SchemeInfo};
use crate::quat;
use crate::stdkey::{self, HAnimInterpFrame, StdKey, StdKeyScheme};

/// `rtANIMCOMPRESSEDKEYFRAMETYPEID`.
pub const COMPRESSED_KEY_FRAME_TYPE_ID: i32 = 2;

/// Bytes of an `RtCompressedKeyFrame` in 32-bit RenderWare memory (22 + 2 padding): the
/// stride of streamed previous-frame offsets.
pub const COMPRESSED_KEY_FRAME_SIZE: i32 = 24;

/// Bytes of a streamed `RtCompressedKeyFrame`.
pub const COMPRESSED_KEY_FRAME_STREAM_SIZE: usize = 22;

/// Bytes of `RtCompressedKeyFrameCustomData`.
pub const COMPRESSED_CUSTOM_DATA_SIZE: i32 = 24;

/// `RtCompressedKeyFrameCompressFloat(f)`: the 16-bit float nearest to `f`, halves rounded
/// away from zero (R-CK-2). Magnitudes of 2 and more (and NaN, ±∞) clamp to ±1.99951171875
/// (`0x7FFF`/`0xFFFF`); magnitudes below 2^−15 become a signed zero, and so does 2^−15
/// itself (its encoding is the zero pattern).
pub fn compress_float(f: f32) -> u16 {
    let mut i = f.to_bits();
    let e = (i >> 23) & 0xFF;
    if (i & 0xFFF) >= 0x800 && e > 12 && (e < 254 || (i & 0x007F_F000) != 0x007F_F000) {
        // Adding sign·2^(e−139), the weight of bit 11, carries into bit 12.
        i = (i & !0xFFF).wrapping_add(0x1000);
    }
    i &= !0xFFF;
    let e = (i >> 23) & 0xFF;
    if e > 127 {
        i = (i & 0x8000_0000) | 0x7FFF_F000;
    } else if e < 112 {
        i &= 0x8000_0000;
    }
    let mut o = ((i >> 16) & 0x8000) as u16;
    if i & 0x7FFF_FFFF != 0 {
        let e = (i >> 23) & 0xFF;
        o |= (((e - 112) << 11) & 0xFFFF) as u16;
        o |= ((i >> 12) & 0x7FF) as u16;
    }
    o
}

/// `RtCompressedKeyFrameDecompressFloat(i)`: `±2^(e−15)·(1 + m/2048)` for exponent bits `e`
/// (14..11) and mantissa `m` (10..0); `±0` when all but the sign bit are 0 (R-CK-1).
pub fn decompress_float(v: u16) -> f32 {
    let s = u32::from(v & 0x8000) << 16;
    if v & 0x7FFF == 0 {
        return f32::from_bits(s);
    }
    let e = u32::from((v >> 11) & 0xF);
    let m = u32::from(v & 0x7FF);
    f32::from_bits(s | ((e + 112) << 23) | (m << 12))
}

/// The data of an `RtCompressedKeyFrame` after its header: the rotation and the normalised
/// translation as 16-bit floats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CmpKey {
    /// `RtCompressedKeyFrame` `qx`.
    pub qx: u16,
    /// `RtCompressedKeyFrame` `qy`.
    pub qy: u16,
    /// `RtCompressedKeyFrame` `qz`.
    pub qz: u16,
    /// `RtCompressedKeyFrame` `qr` (the seed's `qw`): the real part.
    pub qr: u16,
    /// `RtCompressedKeyFrame` `tx`: normalised translation x.
    pub tx: u16,
    /// `RtCompressedKeyFrame` `ty`.
    pub ty: u16,
    /// `RtCompressedKeyFrame` `tz`.
    pub tz: u16,
}

impl Default for CmpKey {
    /// The identity rotation and a zero normalised translation.
    fn default() -> Self {
        CmpKey {
            qx: 0,
            qy: 0,
            qz: 0,
            qr: compress_float(1.0),
            tx: 0,
            ty: 0,
            tz: 0,
        }
    }
}

/// `RtCompressedKeyFrame`: header and compressed data.
pub type CompressedKeyFrame = KeyFrame<CmpKey>;

/// `RtCompressedKeyFrameCustomData`: translations decode as `normalised ∘ scalar + offset`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CmpKeyCustom {
    /// `RtCompressedKeyFrameCustomData` `offset`: the centre of the translations' bounding box.
    pub offset: Vec3,
    /// `RtCompressedKeyFrameCustomData` `scalar`: half the bounding box's extent per axis.
    pub scalar: Vec3,
}

impl CmpKeyCustom {
    /// The normalisation `RtCompressedKeyConvertFromStdKey` uses for translations inside the
    /// box `[inf, sup]`: `scalar = (sup − inf)/2`,
    /// `offset = inf + scalar` (R-CK-3).
    pub fn from_bounds(inf: Vec3, sup: Vec3) -> CmpKeyCustom {
        let scalar = (sup - inf) / 2.0;
        CmpKeyCustom {
            offset: inf + scalar,
            scalar,
        }
    }

    /// The normalisation covering all `translations` (as `RtCompressedKeyConvertFromStdKey`) (offset and scalar 0 for none).
    pub fn covering(translations: impl IntoIterator<Item = Vec3>) -> CmpKeyCustom {
        let mut it = translations.into_iter();
        let Some(first) = it.next() else {
            return CmpKeyCustom::default();
        };
        let (inf, sup) = it.fold((first, first), |(lo, hi), t| (lo.min(t), hi.max(t)));
        CmpKeyCustom::from_bounds(inf, sup)
    }

    /// `(t − offset) / scalar` per component (`RtCompressedKeyConvertFromStdKey`), 0 on an axis whose scalar is 0.
    pub fn normalize(&self, t: Vec3) -> Vec3 {
        let f = |t: f32, o: f32, s: f32| if s == 0.0 { 0.0 } else { (t - o) / s };
        Vec3::new(
            f(t.x, self.offset.x, self.scalar.x),
            f(t.y, self.offset.y, self.scalar.y),
            f(t.z, self.offset.z, self.scalar.z),
        )
    }

    /// `n ∘ scalar + offset` (as `RtCompressedKeyFrameInterpolate` de-normalises).
    pub fn denormalize(&self, n: Vec3) -> Vec3 {
        n * self.scalar + self.offset
    }
}

impl CmpKey {
    /// The compressed form of rotation `q` and normalised translation `n`
    /// (`RtCompressedKeyFrameCompressFloat` per component).
    pub fn encode(q: Quat, n: Vec3) -> CmpKey {
        CmpKey {
            qx: compress_float(q.x),
            qy: compress_float(q.y),
            qz: compress_float(q.z),
            qr: compress_float(q.w),
            tx: compress_float(n.x),
            ty: compress_float(n.y),
            tz: compress_float(n.z),
        }
    }

    /// The rotation (`RtCompressedKeyFrameDecompressFloat` per component).
    pub fn rotation(&self) -> Quat {
        quat::init(
            decompress_float(self.qx),
            decompress_float(self.qy),
            decompress_float(self.qz),
            decompress_float(self.qr),
        )
    }

    /// The normalised translation (`RtCompressedKeyFrameDecompressFloat` per component).
    pub fn normalized_translation(&self) -> Vec3 {
        Vec3::new(
            decompress_float(self.tx),
            decompress_float(self.ty),
            decompress_float(self.tz),
        )
    }

    /// The translation, decompressed (`RtCompressedKeyFrameDecompressFloat`) and de-normalised with the animation's custom data.
    pub fn translation(&self, custom: &CmpKeyCustom) -> Vec3 {
        custom.denormalize(self.normalized_translation())
    }
}

/// The compressed keyframe scheme (type 2) that `RtCompressedKeyFrameRegister` registers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CmpKeyScheme;

impl Scheme for CmpKeyScheme {
    type Key = CmpKey;
    type Frame = HAnimInterpFrame;
    type Custom = CmpKeyCustom;

    fn info(&self) -> SchemeInfo {
        SchemeInfo {
            type_id: COMPRESSED_KEY_FRAME_TYPE_ID,
            anim_key_frame_size: COMPRESSED_KEY_FRAME_SIZE,
            interp_key_frame_size: stdkey::STD_KEY_FRAME_SIZE,
            custom_data_size: COMPRESSED_CUSTOM_DATA_SIZE,
        }
    }

    /// `RtCompressedKeyFrameApply`: as the standard scheme.
    fn apply(&self, frame: &HAnimInterpFrame) -> RwMatrix {
        stdkey::apply(frame)
    }

    /// `RtCompressedKeyFrameBlend`: as the standard scheme.
    fn blend(
        &self,
        in1: &HAnimInterpFrame,
        in2: &HAnimInterpFrame,
        alpha: f32,
    ) -> HAnimInterpFrame {
        stdkey::blend(in1, in2, alpha)
    }

    /// `RtCompressedKeyFrameInterpolate`: both keyframes decompressed; translations blended
    /// in normalised units, then de-normalised; rotations as the standard scheme (R-CK-4).
    fn interpolate(
        &self,
        k1: &CompressedKeyFrame,
        k2: &CompressedKeyFrame,
        time: f32,
        custom: &CmpKeyCustom,
    ) -> HAnimInterpFrame {
        let alpha = stdkey::pair_alpha(k1.time, k2.time, time);
        let mut f = stdkey::blend_rotation_translation(
            k1.data.rotation(),
            k1.data.normalized_translation(),
            k2.data.rotation(),
            k2.data.normalized_translation(),
            alpha,
        );
        f.t = custom.denormalize(f.t);
        f
    }

    /// `RtCompressedKeyFrameAdd`: as the standard scheme.
    fn add(&self, in1: &HAnimInterpFrame, in2: &HAnimInterpFrame) -> HAnimInterpFrame {
        stdkey::add(in1, in2)
    }

    /// `RtCompressedKeyFrameMulRecip(frame, start)` as RenderWare 3.7 does it (R-CK-5): the
    /// keyframe decompressed, `q = recip(qs) ⊗ q`, the translation minus the start's
    /// translation in normalised units, recompressed. The custom data is not touched, so a
    /// keyframe converted this way decodes to `T − Ts + offset`; `Animation::make_delta` uses
    /// [`Scheme::make_delta`] instead, which gives `T − Ts`.
    fn mul_recip(
        &self,
        key: &mut CompressedKeyFrame,
        start: &HAnimInterpFrame,
        custom: &CmpKeyCustom,
    ) {
        let mut k = StdKey {
            q: key.data.rotation(),
            t: key.data.normalized_translation(),
        };
        let s = HAnimInterpFrame {
            q: start.q,
            t: custom.normalize(start.t),
        };
        stdkey::mul_recip(&mut k, &s);
        key.data = CmpKey::encode(k.q, k.t);
    }

    /// `RtAnimAnimationMakeDelta` for compressed keyframes: every keyframe decoded, the listed
    /// ones turned into deltas (`q = recip(qs) ⊗ q`, `t = t − ts` in scene units), and all
    /// re-encoded with a new translation normalisation covering the deltas. RenderWare 3.7
    /// keeps the old offset, so its compressed deltas are off by it (§8-A36); these decode to
    /// the true deltas.
    fn make_delta(
        &self,
        frames: &mut [CompressedKeyFrame],
        custom: &mut CmpKeyCustom,
        starts: &[(usize, HAnimInterpFrame)],
    ) {
        let mut decoded: Vec<StdKey> = frames
            .iter()
            .map(|k| StdKey {
                q: k.data.rotation(),
                t: k.data.translation(custom),
            })
            .collect();
        for (i, s) in starts {
            if let Some(k) = decoded.get_mut(*i) {
                stdkey::mul_recip(k, s);
            }
        }
        *custom = CmpKeyCustom::covering(decoded.iter().map(|k| k.t));
        for (k, d) in frames.iter_mut().zip(&decoded) {
            k.data = CmpKey::encode(d.q, custom.normalize(d.t));
        }
    }

    /// `RtCompressedKeyFrameStreamRead`.
    fn stream_read(
        &self,
        r: &mut Reader<'_>,
        num_frames: usize,
        links: &mut PrevLinks,
    ) -> Result<(Vec<CompressedKeyFrame>, CmpKeyCustom)> {
        let n = r.check_count(
            "compressed keyframes",
            num_frames as i64,
            COMPRESSED_KEY_FRAME_STREAM_SIZE,
        )?;
        let mut frames = Vec::with_capacity(n);
        for i in 0..n {
            let time = r.f32()?;
            let data = CmpKey {
                qx: r.u16()?,
                qy: r.u16()?,
                qz: r.u16()?,
                qr: r.u16()?,
                tx: r.u16()?,
                ty: r.u16()?,
                tz: r.u16()?,
            };
            let prev = links.decode(i, r.i32()?);
            frames.push(KeyFrame::new(prev, time, data));
        }
        let custom = CmpKeyCustom {
            offset: r.v3d()?,
            scalar: r.v3d()?,
        };
        Ok((frames, custom))
    }

    /// `RtCompressedKeyFrameStreamWrite`.
    fn stream_write(
        &self,
        frames: &[CompressedKeyFrame],
        custom: &CmpKeyCustom,
        links: &PrevLinks,
        w: &mut Writer,
    ) {
        for (i, k) in frames.iter().enumerate() {
            w.f32(k.time);
            let d = &k.data;
            for v in [d.qx, d.qy, d.qz, d.qr, d.tx, d.ty, d.tz] {
                w.u16(v);
            }
            w.i32(links.encode(i, k.prev));
        }
        w.v3d(custom.offset);
        w.v3d(custom.scalar);
    }

    /// `RtCompressedKeyFrameStreamGetSize`: `22·numFrames + 24`.
    fn stream_size(&self, num_frames: usize, _custom: &CmpKeyCustom) -> usize {
        num_frames * COMPRESSED_KEY_FRAME_STREAM_SIZE + COMPRESSED_CUSTOM_DATA_SIZE as usize
    }
}

/// `RtCompressedKeyFrameRegister`: registers the compressed scheme.
pub fn register(registry: &mut AnimRegistry) -> Result<()> {
    registry.register(Arc::new(CmpKeyScheme))
}

/// `RtCompressedKeyConvertFromStdKey(stdAnim)`: the compressed animation of a standard one
/// (R-CK-3): translations normalised into the bounding box of all keyframe translations,
/// rotations compressed directly; times, previous-frame links, flags, duration and stamp
/// copied.
pub fn convert_from_std_key(
    std: &Animation<StdKeyScheme>,
    scheme: Arc<CmpKeyScheme>,
) -> Animation<CmpKeyScheme> {
    let custom = CmpKeyCustom::covering(std.frames.iter().map(|k| k.data.t));
    let frames = std
        .frames
        .iter()
        .map(|k| {
            KeyFrame::new(
                k.prev,
                k.time,
                CmpKey::encode(k.data.q, custom.normalize(k.data.t)),
            )
        })
        .collect();
    let mut out = Animation::from_frames(scheme, frames, std.flags, std.duration);
    out.custom = custom;
    out.set_library_id(std.library_id());
    out
}
