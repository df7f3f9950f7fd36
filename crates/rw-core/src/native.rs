//! PC native textures: the payload of the Struct chunk inside a `rwID_TEXTURENATIVE` (0x15)
//! chunk, as written by RenderWare's D3D8 (platform 8, L-19) and D3D9 (platform 9, L-20)
//! drivers through `RwTextureStreamWrite` inside `RwTexDictionaryStreamWrite`.
//!
//! The chunk walking (headers, the Extension) is done by the texture-dictionary code; this
//! module reads and writes only the Struct payload. Every stored word is kept raw (R-TD-8,
//! R-TD-10), so [`NativeTexture::write`] reproduces the parsed payload byte for byte. Pixels are
//! decoded to RGBA8 with row 0 at the top (R-TD-3, R-TD-9); DXT blocks go through `texpresso`.

use crate::error::{Error, ErrorKind, Result};
use crate::raster::{
    FORMAT_1555, FORMAT_4444, FORMAT_555, FORMAT_565, FORMAT_888, FORMAT_8888, FORMAT_LUM8,
    FORMAT_MIPMAP, FORMAT_PAL4, FORMAT_PAL8, FORMAT_PIXEL_MASK, TYPE_TEXTURE,
};

/// `rwID_PCD3D8`: the platform word of a D3D8 native texture.
pub const PLATFORM_D3D8: u32 = 8;
/// `rwID_PCD3D9`: the platform word of a D3D9 native texture.
pub const PLATFORM_D3D9: u32 = 9;
/// Size of the fixed header of a D3D8/D3D9 native texture Struct (L-19/L-20), before the
/// palette and the levels.
pub const HEADER_SIZE: usize = 88;
/// `rwTEXTUREBASENAMELENGTH`: size of the fixed name and mask fields, NUL included.
pub const NAME_LENGTH: usize = 32;

/// `D3DFMT_A8R8G8B8`.
pub const D3DFMT_A8R8G8B8: u32 = 21;
/// `D3DFMT_X8R8G8B8`.
pub const D3DFMT_X8R8G8B8: u32 = 22;
/// `D3DFMT_R5G6B5`.
pub const D3DFMT_R5G6B5: u32 = 23;
/// `D3DFMT_X1R5G5B5`.
pub const D3DFMT_X1R5G5B5: u32 = 24;
/// `D3DFMT_A1R5G5B5`.
pub const D3DFMT_A1R5G5B5: u32 = 25;
/// `D3DFMT_A4R4G4B4`.
pub const D3DFMT_A4R4G4B4: u32 = 26;
/// `D3DFMT_P8`.
pub const D3DFMT_P8: u32 = 41;
/// `D3DFMT_L8`.
pub const D3DFMT_L8: u32 = 50;
/// `D3DFMT_DXT1` (FourCC `DXT1`).
pub const FOURCC_DXT1: u32 = 0x3154_5844;
/// `D3DFMT_DXT2` (FourCC `DXT2`, premultiplied DXT3).
pub const FOURCC_DXT2: u32 = 0x3254_5844;
/// `D3DFMT_DXT3` (FourCC `DXT3`).
pub const FOURCC_DXT3: u32 = 0x3354_5844;
/// `D3DFMT_DXT4` (FourCC `DXT4`, premultiplied DXT5).
pub const FOURCC_DXT4: u32 = 0x3454_5844;
/// `D3DFMT_DXT5` (FourCC `DXT5`).
pub const FOURCC_DXT5: u32 = 0x3554_5844;

/// D3D9 native flags byte bit 0: the raster has alpha (R-TD-6).
pub const D3D9_FLAG_HAS_ALPHA: u8 = 0x01;
/// D3D9 native flags byte bit 1: cube texture (kept raw, R-TD-6).
pub const D3D9_FLAG_CUBE: u8 = 0x02;
/// D3D9 native flags byte bit 2: mipmaps are generated at load (only level 0 stored, P-15).
pub const D3D9_FLAG_AUTO_MIPMAP: u8 = 0x04;
/// D3D9 native flags byte bit 3: compressed; the D3D format word is a FourCC.
pub const D3D9_FLAG_COMPRESSED: u8 = 0x08;

/// A non-fatal finding of [`NativeTexture::parse`]: absolute byte offset and message.
pub type Note = (u64, String);

/// An RGBA8 image: `width × height` pixels of R, G, B, A bytes, rows tightly packed, row 0 at
/// the top (the pixels of a locked `RwRaster` level after conversion, R-TD-9).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct RgbaImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width × height × 4` bytes, R, G, B, A.
    pub pixels: Vec<u8>,
}

impl RgbaImage {
    /// An image of transparent black pixels (error when `width × height × 4` overflows).
    pub fn new(width: u32, height: u32) -> Result<RgbaImage> {
        let len = (width as u64)
            .checked_mul(height as u64)
            .and_then(|n| n.checked_mul(4))
            .and_then(|n| usize::try_from(n).ok())
            .ok_or_else(|| Error::usage(format!("image {width}x{height} is too large")))?;
        Ok(RgbaImage {
            width,
            height,
            pixels: vec![0; len],
        })
    }

    /// The pixel at (x, y) as `[r, g, b, a]`, or `None` outside the image.
    pub fn pixel(&self, x: u32, y: u32) -> Option<[u8; 4]> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let i = (y as usize * self.width as usize + x as usize) * 4;
        let p = self.pixels.get(i..i + 4)?;
        Some([p[0], p[1], p[2], p[3]])
    }

    /// Checks that `pixels` holds exactly `width × height × 4` bytes.
    pub fn check(&self) -> Result<()> {
        let want = self.width as u64 * self.height as u64 * 4;
        if self.pixels.len() as u64 != want {
            return Err(Error::usage(format!(
                "RGBA image {}x{} has {} pixel bytes, expected {want}",
                self.width,
                self.height,
                self.pixels.len()
            )));
        }
        Ok(())
    }
}

/// The pixel formats a PC native texture can hold (R-TD-3). The first eight are the
/// `rwRASTERFORMAT*` pixel formats, `Pal8`/`Pal4` the palettised rasters (palette entries
/// R, G, B, A), `Dxt1/3/5` the D3D compressed formats (DXT2/DXT4 decode as DXT3/DXT5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PixelFormat {
    /// `rwRASTERFORMAT8888` / `D3DFMT_A8R8G8B8`: B, G, R, A bytes.
    C8888,
    /// `rwRASTERFORMAT888` / `D3DFMT_X8R8G8B8`: B, G, R, X bytes (X ignored).
    C888,
    /// `rwRASTERFORMAT1555` / `D3DFMT_A1R5G5B5`.
    C1555,
    /// `rwRASTERFORMAT555` / `D3DFMT_X1R5G5B5`.
    C555,
    /// `rwRASTERFORMAT565` / `D3DFMT_R5G6B5`.
    C565,
    /// `rwRASTERFORMAT4444` / `D3DFMT_A4R4G4B4`.
    C4444,
    /// `rwRASTERFORMATLUM8` / `D3DFMT_L8`.
    Lum8,
    /// `rwRASTERFORMATPAL8`: one index byte per pixel, 256-entry palette.
    Pal8,
    /// `rwRASTERFORMATPAL4`: one index byte per pixel (0–15), palette stored with 32 entries.
    Pal4,
    /// `D3DFMT_DXT1` (BC1), 8 bytes per 4×4 block.
    Dxt1,
    /// `D3DFMT_DXT3` (BC2), 16 bytes per 4×4 block.
    Dxt3,
    /// `D3DFMT_DXT5` (BC3), 16 bytes per 4×4 block.
    Dxt5,
}

impl PixelFormat {
    /// All twelve formats, in the order of AT-30.
    pub const ALL: [PixelFormat; 12] = [
        PixelFormat::C8888,
        PixelFormat::C888,
        PixelFormat::C1555,
        PixelFormat::C555,
        PixelFormat::C565,
        PixelFormat::C4444,
        PixelFormat::Lum8,
        PixelFormat::Pal8,
        PixelFormat::Pal4,
        PixelFormat::Dxt1,
        PixelFormat::Dxt3,
        PixelFormat::Dxt5,
    ];

    /// Bytes per pixel on disk (`None` for the block-compressed DXT formats).
    pub fn bytes_per_pixel(self) -> Option<u32> {
        match self {
            PixelFormat::C8888 | PixelFormat::C888 => Some(4),
            PixelFormat::C1555 | PixelFormat::C555 | PixelFormat::C565 | PixelFormat::C4444 => {
                Some(2)
            }
            PixelFormat::Lum8 | PixelFormat::Pal8 | PixelFormat::Pal4 => Some(1),
            PixelFormat::Dxt1 | PixelFormat::Dxt3 | PixelFormat::Dxt5 => None,
        }
    }

    /// Whether this is a DXT format.
    pub fn is_compressed(self) -> bool {
        matches!(
            self,
            PixelFormat::Dxt1 | PixelFormat::Dxt3 | PixelFormat::Dxt5
        )
    }

    /// Whether this is a palettised format.
    pub fn is_palettised(self) -> bool {
        matches!(self, PixelFormat::Pal8 | PixelFormat::Pal4)
    }

    /// Palette bytes stored after the header: 1024 (PAL8), 128 (PAL4, 32 entries), else 0.
    pub fn palette_size(self) -> usize {
        match self {
            PixelFormat::Pal8 => 1024,
            PixelFormat::Pal4 => 128,
            _ => 0,
        }
    }

    /// Expected byte size of a `width × height` level (R-TD-5): `⌈w/4⌉·⌈h/4⌉·8` (DXT1) or
    /// `·16` (DXT3/5), else `w·h·bytes per pixel`.
    pub fn level_size(self, width: u32, height: u32) -> u64 {
        let (w, h) = (width as u64, height as u64);
        match self {
            PixelFormat::Dxt1 => w.div_ceil(4) * h.div_ceil(4) * 8,
            PixelFormat::Dxt3 | PixelFormat::Dxt5 => w.div_ceil(4) * h.div_ceil(4) * 16,
            _ => w * h * self.bytes_per_pixel().unwrap_or(1) as u64,
        }
    }

    /// The raster depth field written for this format (32, 16, 8 or 4; DXT rasters 16 as in
    /// the corpus).
    pub fn depth(self) -> u8 {
        match self {
            PixelFormat::C8888 | PixelFormat::C888 => 32,
            PixelFormat::Lum8 | PixelFormat::Pal8 => 8,
            PixelFormat::Pal4 => 4,
            _ => 16,
        }
    }

    /// The `D3DFORMAT` of a D3D9 native (the FourCC for DXT, `D3DFMT_P8` for palettes).
    pub fn d3d_format(self) -> u32 {
        match self {
            PixelFormat::C8888 => D3DFMT_A8R8G8B8,
            PixelFormat::C888 => D3DFMT_X8R8G8B8,
            PixelFormat::C1555 => D3DFMT_A1R5G5B5,
            PixelFormat::C555 => D3DFMT_X1R5G5B5,
            PixelFormat::C565 => D3DFMT_R5G6B5,
            PixelFormat::C4444 => D3DFMT_A4R4G4B4,
            PixelFormat::Lum8 => D3DFMT_L8,
            PixelFormat::Pal8 | PixelFormat::Pal4 => D3DFMT_P8,
            PixelFormat::Dxt1 => FOURCC_DXT1,
            PixelFormat::Dxt3 => FOURCC_DXT3,
            PixelFormat::Dxt5 => FOURCC_DXT5,
        }
    }

    /// The raster format word (without mipmap bits) RenderWare records for this format;
    /// compressed formats record what they decompress to (R-TD-4): DXT1 1555 with alpha or 565
    /// without, DXT3/DXT5 4444; palettes are PAL8/PAL4 | 8888.
    pub fn raster_format(self, has_alpha: bool) -> u32 {
        match self {
            PixelFormat::C8888 => FORMAT_8888,
            PixelFormat::C888 => FORMAT_888,
            PixelFormat::C1555 => FORMAT_1555,
            PixelFormat::C555 => FORMAT_555,
            PixelFormat::C565 => FORMAT_565,
            PixelFormat::C4444 => FORMAT_4444,
            PixelFormat::Lum8 => FORMAT_LUM8,
            PixelFormat::Pal8 => FORMAT_PAL8 | FORMAT_8888,
            PixelFormat::Pal4 => FORMAT_PAL4 | FORMAT_8888,
            PixelFormat::Dxt1 if has_alpha => FORMAT_1555,
            PixelFormat::Dxt1 => FORMAT_565,
            PixelFormat::Dxt3 | PixelFormat::Dxt5 => FORMAT_4444,
        }
    }

    /// The D3D8 compression byte: 1, 3, 5 for DXT1/3/5, else 0.
    pub fn d3d8_compression(self) -> u8 {
        match self {
            PixelFormat::Dxt1 => 1,
            PixelFormat::Dxt3 => 3,
            PixelFormat::Dxt5 => 5,
            _ => 0,
        }
    }

    /// The format of an uncompressed raster format word (its pixel nibble and palette bits).
    pub fn from_raster_format(format: u32) -> Option<PixelFormat> {
        if format & FORMAT_PAL8 != 0 {
            return Some(PixelFormat::Pal8);
        }
        if format & FORMAT_PAL4 != 0 {
            return Some(PixelFormat::Pal4);
        }
        Some(match format & FORMAT_PIXEL_MASK {
            FORMAT_8888 => PixelFormat::C8888,
            FORMAT_888 => PixelFormat::C888,
            FORMAT_1555 => PixelFormat::C1555,
            FORMAT_555 => PixelFormat::C555,
            FORMAT_565 => PixelFormat::C565,
            FORMAT_4444 => PixelFormat::C4444,
            FORMAT_LUM8 => PixelFormat::Lum8,
            _ => return None,
        })
    }

    /// The format of an uncompressed D3D9 `D3DFORMAT` (palettes are decided by the raster
    /// format bits, not here).
    pub fn from_d3d_format(d3d_format: u32) -> Option<PixelFormat> {
        Some(match d3d_format {
            D3DFMT_A8R8G8B8 => PixelFormat::C8888,
            D3DFMT_X8R8G8B8 => PixelFormat::C888,
            D3DFMT_A1R5G5B5 => PixelFormat::C1555,
            D3DFMT_X1R5G5B5 => PixelFormat::C555,
            D3DFMT_R5G6B5 => PixelFormat::C565,
            D3DFMT_A4R4G4B4 => PixelFormat::C4444,
            D3DFMT_L8 => PixelFormat::Lum8,
            FOURCC_DXT1 => PixelFormat::Dxt1,
            FOURCC_DXT2 | FOURCC_DXT3 => PixelFormat::Dxt3,
            FOURCC_DXT4 | FOURCC_DXT5 => PixelFormat::Dxt5,
            _ => return None,
        })
    }
}

/// The two platform-specific bytes/words of the native header (offsets 76 and 87).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum D3dVariant {
    /// D3D8 (`rwID_PCD3D8`, L-19).
    D3d8 {
        /// Offset 76: `hasAlpha` (i32, kept raw).
        has_alpha: i32,
        /// Offset 87: 0 uncompressed, 1–5 DXT1–DXT5 (R-TD-7).
        compression: u8,
    },
    /// D3D9 (`rwID_PCD3D9`, L-20).
    D3d9 {
        /// Offset 76: the `D3DFORMAT`, or a FourCC when compressed.
        d3d_format: u32,
        /// Offset 87: 1 hasAlpha, 2 cube, 4 auto-mipmaps, 8 compressed (R-TD-6).
        flags: u8,
    },
}

/// A D3D8/D3D9 native texture Struct (L-19/L-20): `_rwD3D8NativeTexture` /
/// `_rwD3D9NativeTexture` header fields, palette and mip levels, all kept raw.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct D3dTexture {
    /// Offset 4: the filter/addressing word (as L-12, R-TX-1).
    pub filter_addressing: u32,
    /// Offset 8: name, NUL-terminated; the bytes after the NUL are kept raw (R-TD-8).
    pub name: [u8; NAME_LENGTH],
    /// Offset 40: mask name.
    pub mask: [u8; NAME_LENGTH],
    /// Offset 72: raster format word (pixel format + PAL4/PAL8/MIPMAP/AUTOMIPMAP bits).
    pub raster_format: u32,
    /// Offsets 76 and 87: `hasAlpha`/compression (D3D8) or D3D format/flags (D3D9).
    pub variant: D3dVariant,
    /// Offset 80: width of level 0.
    pub width: u16,
    /// Offset 82: height of level 0.
    pub height: u16,
    /// Offset 84: bits per pixel.
    pub depth: u8,
    /// Offset 85: number of levels stored (raw; equals `levels.len()` except for cube
    /// textures, whose data is kept in `tail`).
    pub num_levels: u8,
    /// Offset 86: raster type (4 = texture).
    pub raster_type: u8,
    /// Offset 88: palette bytes (R, G, B, A entries; 128 for PAL4, 1024 for PAL8).
    pub palette: Option<Vec<u8>>,
    /// The levels' raw bytes, largest first (each stored as `u32 size` + bytes).
    pub levels: Vec<Vec<u8>>,
    /// Bytes after the last level (and the whole body of a cube texture), kept raw (P-17).
    pub tail: Vec<u8>,
}

/// The body of a native texture Struct.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum NativeBody {
    /// A D3D8 or D3D9 texture.
    D3d(D3dTexture),
    /// Any other platform: the whole payload (platform word included), kept raw (R-TD-2).
    Raw(Vec<u8>),
}

/// The Struct payload of a `rwID_TEXTURENATIVE` chunk (what `RwTextureStreamRead` hands to the
/// driver's native-texture reader, `_rwD3D9NativeTextureRead`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NativeTexture {
    /// The first u32 of the payload (8 D3D8, 9 D3D9, anything else kept raw).
    pub platform: u32,
    /// The decoded or raw body.
    pub body: NativeBody,
}

/// A bounded little-endian reader over the payload.
struct Reader<'a> {
    data: &'a [u8],
    pos: usize,
    base: u64,
}

impl<'a> Reader<'a> {
    fn offset(&self) -> u64 {
        self.base + self.pos as u64
    }

    fn remaining(&self) -> usize {
        self.data.len() - self.pos
    }

    fn take(&mut self, n: usize) -> Result<&'a [u8]> {
        let left = self.remaining();
        if n > left {
            return Err(Error::new(
                self.offset(),
                ErrorKind::Truncated {
                    needed: (n - left) as u64,
                },
            ));
        }
        let s = &self.data[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    fn u8(&mut self) -> Result<u8> {
        Ok(self.take(1)?[0])
    }

    fn u16(&mut self) -> Result<u16> {
        let b = self.take(2)?;
        Ok(u16::from_le_bytes([b[0], b[1]]))
    }

    fn u32(&mut self) -> Result<u32> {
        let b = self.take(4)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    fn name(&mut self) -> Result<[u8; NAME_LENGTH]> {
        let mut out = [0u8; NAME_LENGTH];
        out.copy_from_slice(self.take(NAME_LENGTH)?);
        Ok(out)
    }
}

/// Dimensions of mip level `level` of a `width × height` raster: `max(1, w >> L)` ×
/// `max(1, h >> L)` (R-TD-5).
pub fn level_dimensions(width: u32, height: u32, level: usize) -> (u32, u32) {
    let shift = level.min(31) as u32;
    ((width >> shift).max(1), (height >> shift).max(1))
}

/// Text of a fixed name field: the bytes up to the first NUL (lossy UTF-8).
fn field_text(field: &[u8; NAME_LENGTH]) -> String {
    let end = field.iter().position(|&b| b == 0).unwrap_or(NAME_LENGTH);
    String::from_utf8_lossy(&field[..end]).into_owned()
}

/// A fixed 32-byte field holding `text` and zeros (error when `text` has 32 bytes or more, or
/// contains a NUL).
fn text_field(text: &str) -> Result<[u8; NAME_LENGTH]> {
    let bytes = text.as_bytes();
    if bytes.len() >= NAME_LENGTH {
        return Err(Error::usage(format!(
            "name {text:?} has {} bytes; the native field holds at most {}",
            bytes.len(),
            NAME_LENGTH - 1
        )));
    }
    if bytes.contains(&0) {
        return Err(Error::usage(format!("name {text:?} contains a NUL byte")));
    }
    let mut out = [0u8; NAME_LENGTH];
    out[..bytes.len()].copy_from_slice(bytes);
    Ok(out)
}

impl D3dTexture {
    /// Whether this is a D3D9 cube texture (flags bit 1), kept raw (R-TD-6).
    pub fn is_cube(&self) -> bool {
        matches!(self.variant, D3dVariant::D3d9 { flags, .. } if flags & D3D9_FLAG_CUBE != 0)
    }

    /// The has-alpha flag (D3D8 `hasAlpha ≠ 0`, D3D9 flags bit 0).
    pub fn has_alpha(&self) -> bool {
        match self.variant {
            D3dVariant::D3d8 { has_alpha, .. } => has_alpha != 0,
            D3dVariant::D3d9 { flags, .. } => flags & D3D9_FLAG_HAS_ALPHA != 0,
        }
    }

    /// Whether mipmaps are generated at load (D3D9 flags bit 2; the D3D8 layout has no such
    /// flag, the raster format's AUTOMIPMAP bit stands for it there).
    pub fn auto_mipmap(&self) -> bool {
        match self.variant {
            D3dVariant::D3d8 { .. } => self.raster_format & crate::raster::FORMAT_AUTOMIPMAP != 0,
            D3dVariant::D3d9 { flags, .. } => flags & D3D9_FLAG_AUTO_MIPMAP != 0,
        }
    }

    /// The pixel format the levels are stored in, and whether it is a premultiplied variant
    /// (DXT2/DXT4). Compressed textures are decided by the D3D format or compression byte,
    /// never by the raster format nibble (P-16).
    pub fn resolve_format(&self) -> Result<(PixelFormat, bool)> {
        match self.variant {
            D3dVariant::D3d8 { compression, .. } => match compression {
                0 => PixelFormat::from_raster_format(self.raster_format)
                    .map(|f| (f, false))
                    .ok_or_else(|| {
                        Error::invalid(
                            0,
                            format!(
                                "raster format 0x{:X} has no known pixel format",
                                self.raster_format
                            ),
                        )
                    }),
                1 => Ok((PixelFormat::Dxt1, false)),
                2 => Ok((PixelFormat::Dxt3, true)),
                3 => Ok((PixelFormat::Dxt3, false)),
                4 => Ok((PixelFormat::Dxt5, true)),
                5 => Ok((PixelFormat::Dxt5, false)),
                c => Err(Error::invalid(
                    0,
                    format!("D3D8 compression {c} is not 0–5"),
                )),
            },
            D3dVariant::D3d9 { d3d_format, flags } => {
                let premultiplied = matches!(d3d_format, FOURCC_DXT2 | FOURCC_DXT4);
                let fourcc = matches!(
                    d3d_format,
                    FOURCC_DXT1 | FOURCC_DXT2 | FOURCC_DXT3 | FOURCC_DXT4 | FOURCC_DXT5
                );
                if flags & D3D9_FLAG_COMPRESSED != 0 || fourcc {
                    return PixelFormat::from_d3d_format(d3d_format)
                        .filter(|f| f.is_compressed())
                        .map(|f| (f, premultiplied))
                        .ok_or_else(|| {
                            Error::invalid(
                                0,
                                format!("compressed D3D format 0x{d3d_format:08X} is not DXT1–5"),
                            )
                        });
                }
                if self.raster_format & (FORMAT_PAL4 | FORMAT_PAL8) != 0 {
                    return Ok((
                        PixelFormat::from_raster_format(self.raster_format)
                            .unwrap_or(PixelFormat::Pal8),
                        false,
                    ));
                }
                PixelFormat::from_d3d_format(d3d_format)
                    .or_else(|| PixelFormat::from_raster_format(self.raster_format))
                    .map(|f| (f, false))
                    .ok_or_else(|| {
                        Error::invalid(
                            0,
                            format!(
                                "D3D format {d3d_format} and raster format 0x{:X} are not decodable",
                                self.raster_format
                            ),
                        )
                    })
            }
        }
    }

    /// Palette bytes the raster format calls for (PAL8 1024, PAL4 128, else 0).
    fn palette_len(raster_format: u32) -> usize {
        if raster_format & FORMAT_PAL8 != 0 {
            1024
        } else if raster_format & FORMAT_PAL4 != 0 {
            128
        } else {
            0
        }
    }

    /// Expected size of level `level` (R-TD-5), when the format is known.
    pub fn expected_level_size(&self, level: usize) -> Result<u64> {
        let (pf, _) = self.resolve_format()?;
        let (w, h) = level_dimensions(self.width as u32, self.height as u32, level);
        Ok(pf.level_size(w, h))
    }

    /// `RwRasterLock` + conversion: level `level` decoded to RGBA8, row 0 at the top.
    pub fn decode_level(&self, level: usize) -> Result<RgbaImage> {
        if self.is_cube() {
            return Err(Error::usage("cube textures are kept raw and not decoded"));
        }
        let data = self.levels.get(level).ok_or_else(|| {
            Error::usage(format!(
                "level {level} does not exist ({} levels)",
                self.levels.len()
            ))
        })?;
        if self.width == 0 || self.height == 0 {
            return Err(Error::usage(format!(
                "texture size {}x{} has no pixels",
                self.width, self.height
            )));
        }
        let (pf, _) = self.resolve_format()?;
        let (w, h) = level_dimensions(self.width as u32, self.height as u32, level);
        let want = pf.level_size(w, h);
        if data.len() as u64 != want {
            return Err(Error::usage(format!(
                "level {level} has {} bytes, expected {want} for {w}x{h} {pf:?}; kept raw",
                data.len()
            )));
        }
        decode_pixels(pf, data, w, h, self.palette.as_deref())
    }
}

/// Expands a 5-bit channel by bit replication.
fn x5(c: u16) -> u8 {
    let c = (c & 0x1F) as u8;
    (c << 3) | (c >> 2)
}

/// Expands a 6-bit channel by bit replication.
fn x6(c: u16) -> u8 {
    let c = (c & 0x3F) as u8;
    (c << 2) | (c >> 4)
}

/// Expands a 4-bit channel (`c · 17`).
fn x4(c: u16) -> u8 {
    (c & 0xF) as u8 * 17
}

/// Decodes one level of `pf` pixels (the size was checked by the caller).
fn decode_pixels(
    pf: PixelFormat,
    data: &[u8],
    w: u32,
    h: u32,
    palette: Option<&[u8]>,
) -> Result<RgbaImage> {
    let mut img = RgbaImage::new(w, h)?;
    let out = &mut img.pixels;
    match pf {
        PixelFormat::C8888 | PixelFormat::C888 => {
            for (o, s) in out.chunks_exact_mut(4).zip(data.chunks_exact(4)) {
                let a = if pf == PixelFormat::C8888 { s[3] } else { 255 };
                o.copy_from_slice(&[s[2], s[1], s[0], a]);
            }
        }
        PixelFormat::C1555 | PixelFormat::C555 | PixelFormat::C565 | PixelFormat::C4444 => {
            for (o, s) in out.chunks_exact_mut(4).zip(data.chunks_exact(2)) {
                let v = u16::from_le_bytes([s[0], s[1]]);
                let px = match pf {
                    PixelFormat::C1555 => [
                        x5(v >> 10),
                        x5(v >> 5),
                        x5(v),
                        if v & 0x8000 != 0 { 255 } else { 0 },
                    ],
                    PixelFormat::C555 => [x5(v >> 10), x5(v >> 5), x5(v), 255],
                    PixelFormat::C565 => [x5(v >> 11), x6(v >> 5), x5(v), 255],
                    _ => [x4(v >> 8), x4(v >> 4), x4(v), x4(v >> 12)],
                };
                o.copy_from_slice(&px);
            }
        }
        PixelFormat::Lum8 => {
            for (o, &l) in out.chunks_exact_mut(4).zip(data) {
                o.copy_from_slice(&[l, l, l, 255]);
            }
        }
        PixelFormat::Pal8 | PixelFormat::Pal4 => {
            let pal = palette.ok_or_else(|| Error::usage("palettised texture has no palette"))?;
            let entries = pal.len() / 4;
            for (o, &i) in out.chunks_exact_mut(4).zip(data) {
                let i = i as usize;
                if i >= entries {
                    return Err(Error::usage(format!(
                        "palette index {i} outside the {entries}-entry palette"
                    )));
                }
                o.copy_from_slice(&pal[i * 4..i * 4 + 4]);
            }
        }
        PixelFormat::Dxt1 | PixelFormat::Dxt3 | PixelFormat::Dxt5 => {
            let (format, block_size) = match pf {
                PixelFormat::Dxt1 => (texpresso::Format::Bc1, 8),
                PixelFormat::Dxt3 => (texpresso::Format::Bc2, 16),
                _ => (texpresso::Format::Bc3, 16),
            };
            let bw = w.div_ceil(4) as usize;
            let (w, h) = (w as usize, h as usize);
            for (bi, block) in data.chunks_exact(block_size).enumerate() {
                let rgba = format.decompress_block(block);
                let (bx, by) = ((bi % bw) * 4, (bi / bw) * 4);
                for (pi, px) in rgba.iter().enumerate() {
                    let (x, y) = (bx + pi % 4, by + pi / 4);
                    if x < w && y < h {
                        let o = (y * w + x) * 4;
                        out[o..o + 4].copy_from_slice(px);
                    }
                }
            }
        }
    }
    Ok(img)
}

/// Rounds an 8-bit channel to `bits` bits (inverse of bit replication, nearest).
fn quantize(c: u8, bits: u32) -> u16 {
    let max = (1u32 << bits) - 1;
    ((c as u32 * max + 127) / 255) as u16
}

/// Encodes one RGBA8 level to `pf` (palette indices looked up in `palette`).
fn encode_pixels(pf: PixelFormat, img: &RgbaImage, palette: &[[u8; 4]]) -> Result<Vec<u8>> {
    let px = img.pixels.chunks_exact(4);
    Ok(match pf {
        PixelFormat::C8888 => px.flat_map(|p| [p[2], p[1], p[0], p[3]]).collect(),
        PixelFormat::C888 => px.flat_map(|p| [p[2], p[1], p[0], 0xFF]).collect(),
        PixelFormat::C1555 | PixelFormat::C555 | PixelFormat::C565 | PixelFormat::C4444 => px
            .flat_map(|p| {
                let v = match pf {
                    PixelFormat::C1555 | PixelFormat::C555 => {
                        let a = pf == PixelFormat::C555 || p[3] >= 128;
                        (u16::from(a) << 15)
                            | (quantize(p[0], 5) << 10)
                            | (quantize(p[1], 5) << 5)
                            | quantize(p[2], 5)
                    }
                    PixelFormat::C565 => {
                        (quantize(p[0], 5) << 11) | (quantize(p[1], 6) << 5) | quantize(p[2], 5)
                    }
                    _ => {
                        (quantize(p[3], 4) << 12)
                            | (quantize(p[0], 4) << 8)
                            | (quantize(p[1], 4) << 4)
                            | quantize(p[2], 4)
                    }
                };
                v.to_le_bytes()
            })
            .collect(),
        PixelFormat::Lum8 => px
            .map(|p| ((p[0] as u32 * 77 + p[1] as u32 * 150 + p[2] as u32 * 29 + 128) >> 8) as u8)
            .collect(),
        PixelFormat::Pal8 | PixelFormat::Pal4 => px
            .map(|p| {
                palette
                    .iter()
                    .position(|e| e[..] == *p)
                    .map(|i| i as u8)
                    .ok_or_else(|| Error::usage("colour missing from the palette"))
            })
            .collect::<Result<Vec<u8>>>()?,
        PixelFormat::Dxt1 | PixelFormat::Dxt3 | PixelFormat::Dxt5 => {
            let format = match pf {
                PixelFormat::Dxt1 => texpresso::Format::Bc1,
                PixelFormat::Dxt3 => texpresso::Format::Bc2,
                _ => texpresso::Format::Bc3,
            };
            let (w, h) = (img.width as usize, img.height as usize);
            let mut out = vec![0u8; format.compressed_size(w, h)];
            format.compress(&img.pixels, w, h, texpresso::Params::default(), &mut out);
            out
        }
    })
}

impl NativeTexture {
    /// `_rwD3D8NativeTextureRead` / `_rwD3D9NativeTextureRead`: parses the Struct payload that
    /// starts at absolute offset `payload_offset`. Returns the texture and non-fatal notes
    /// (platform kept raw, cube texture kept raw, level sizes not matching R-TD-5, DXT2/4,
    /// bytes after the last level). Truncated headers, palettes or levels are errors.
    pub fn parse(payload: &[u8], payload_offset: u64) -> Result<(NativeTexture, Vec<Note>)> {
        let mut notes = Vec::new();
        let mut r = Reader {
            data: payload,
            pos: 0,
            base: payload_offset,
        };
        let platform = r.u32()?;
        if platform != PLATFORM_D3D8 && platform != PLATFORM_D3D9 {
            notes.push((
                payload_offset,
                format!("native texture platform {platform} is not D3D8/D3D9; kept raw"),
            ));
            return Ok((
                NativeTexture {
                    platform,
                    body: NativeBody::Raw(payload.to_vec()),
                },
                notes,
            ));
        }
        let filter_addressing = r.u32()?;
        let name = r.name()?;
        let mask = r.name()?;
        let raster_format = r.u32()?;
        let word76 = r.u32()?;
        let width = r.u16()?;
        let height = r.u16()?;
        let depth = r.u8()?;
        let num_levels = r.u8()?;
        let raster_type = r.u8()?;
        let byte87 = r.u8()?;
        let variant = if platform == PLATFORM_D3D8 {
            D3dVariant::D3d8 {
                has_alpha: word76 as i32,
                compression: byte87,
            }
        } else {
            D3dVariant::D3d9 {
                d3d_format: word76,
                flags: byte87,
            }
        };
        let mut tex = D3dTexture {
            filter_addressing,
            name,
            mask,
            raster_format,
            variant,
            width,
            height,
            depth,
            num_levels,
            raster_type,
            palette: None,
            levels: Vec::new(),
            tail: Vec::new(),
        };
        if tex.is_cube() {
            notes.push((
                r.offset(),
                "cube texture: palette and faces kept raw, not decoded".to_string(),
            ));
            tex.tail = r.take(r.remaining())?.to_vec();
            return Ok((
                NativeTexture {
                    platform,
                    body: NativeBody::D3d(tex),
                },
                notes,
            ));
        }
        let pal_len = D3dTexture::palette_len(raster_format);
        if pal_len > 0 {
            tex.palette = Some(r.take(pal_len)?.to_vec());
        }
        let mut levels = Vec::with_capacity((num_levels as usize).min(r.remaining() / 4));
        for _ in 0..num_levels {
            let at = r.offset();
            let size = r.u32()?;
            if size as usize > r.remaining() {
                return Err(Error::new(
                    at,
                    ErrorKind::CountTooLarge {
                        what: "native texture level bytes",
                        count: size as i64,
                        available: r.remaining() as u64,
                    },
                ));
            }
            levels.push((at, r.take(size as usize)?.to_vec()));
        }
        if r.remaining() > 0 {
            notes.push((
                r.offset(),
                format!(
                    "{} bytes after the last level kept as a raw tail",
                    r.remaining()
                ),
            ));
            tex.tail = r.take(r.remaining())?.to_vec();
        }
        match tex.resolve_format() {
            Ok((pf, premultiplied)) => {
                if premultiplied {
                    notes.push((
                        payload_offset + 76,
                        format!("premultiplied DXT2/DXT4 texture decoded as {pf:?}"),
                    ));
                }
                if width == 0 || height == 0 {
                    notes.push((
                        payload_offset + 80,
                        format!("texture size {width}x{height} has no pixels"),
                    ));
                }
                if pf.depth() != depth && !(pf.is_compressed() || pf.is_palettised()) {
                    notes.push((
                        payload_offset + 84,
                        format!("depth {depth} does not match {pf:?}"),
                    ));
                }
                for (l, (at, data)) in levels.iter().enumerate() {
                    let (w, h) = level_dimensions(width as u32, height as u32, l);
                    let want = pf.level_size(w, h);
                    if data.len() as u64 != want {
                        notes.push((
                            *at,
                            format!(
                                "level {l} has {} bytes, expected {want} for {w}x{h} {pf:?} \
                                 (R-TD-5); kept raw, not decoded",
                                data.len()
                            ),
                        ));
                    }
                }
            }
            Err(e) => notes.push((
                payload_offset + 72,
                format!("{}; levels kept raw, not decoded", e.kind),
            )),
        }
        tex.levels = levels.into_iter().map(|(_, d)| d).collect();
        Ok((
            NativeTexture {
                platform,
                body: NativeBody::D3d(tex),
            },
            notes,
        ))
    }

    /// `_rwD3D8NativeTextureWrite` / `_rwD3D9NativeTextureWrite`: appends the Struct payload
    /// (byte-identical to the parsed one).
    pub fn write(&self, out: &mut Vec<u8>) {
        let tex = match &self.body {
            NativeBody::Raw(raw) => {
                out.extend_from_slice(raw);
                return;
            }
            NativeBody::D3d(t) => t,
        };
        out.reserve(self.size());
        out.extend_from_slice(&self.platform.to_le_bytes());
        out.extend_from_slice(&tex.filter_addressing.to_le_bytes());
        out.extend_from_slice(&tex.name);
        out.extend_from_slice(&tex.mask);
        out.extend_from_slice(&tex.raster_format.to_le_bytes());
        let (word76, byte87) = match tex.variant {
            D3dVariant::D3d8 {
                has_alpha,
                compression,
            } => (has_alpha as u32, compression),
            D3dVariant::D3d9 { d3d_format, flags } => (d3d_format, flags),
        };
        out.extend_from_slice(&word76.to_le_bytes());
        out.extend_from_slice(&tex.width.to_le_bytes());
        out.extend_from_slice(&tex.height.to_le_bytes());
        out.extend_from_slice(&[tex.depth, tex.num_levels, tex.raster_type, byte87]);
        if let Some(p) = &tex.palette {
            out.extend_from_slice(p);
        }
        for level in &tex.levels {
            out.extend_from_slice(&(level.len() as u32).to_le_bytes());
            out.extend_from_slice(level);
        }
        out.extend_from_slice(&tex.tail);
    }

    /// `_rwD3D9NativeTextureGetSize`: the payload size [`write`](Self::write) produces.
    pub fn size(&self) -> usize {
        match &self.body {
            NativeBody::Raw(raw) => raw.len(),
            NativeBody::D3d(t) => {
                HEADER_SIZE
                    + t.palette.as_ref().map_or(0, Vec::len)
                    + t.levels.iter().map(|l| 4 + l.len()).sum::<usize>()
                    + t.tail.len()
            }
        }
    }

    /// The D3D body, if this is a D3D8/D3D9 texture.
    pub fn d3d(&self) -> Option<&D3dTexture> {
        match &self.body {
            NativeBody::D3d(t) => Some(t),
            NativeBody::Raw(_) => None,
        }
    }

    /// The D3D body, mutable.
    pub fn d3d_mut(&mut self) -> Option<&mut D3dTexture> {
        match &mut self.body {
            NativeBody::D3d(t) => Some(t),
            NativeBody::Raw(_) => None,
        }
    }

    /// `RwTextureGetName`: the name up to the first NUL (empty for raw platforms).
    pub fn name(&self) -> String {
        self.d3d().map_or_else(String::new, |t| field_text(&t.name))
    }

    /// `RwTextureGetMaskName`: the mask name up to the first NUL (empty for raw platforms).
    pub fn mask(&self) -> String {
        self.d3d().map_or_else(String::new, |t| field_text(&t.mask))
    }

    /// `RwTextureSetName`: replaces the fixed 32-byte name field with `name` and zeros (error
    /// when it has 32 bytes or more, or for a raw platform).
    pub fn set_name(&mut self, name: &str) -> Result<()> {
        let field = text_field(name)?;
        let t = self
            .d3d_mut()
            .ok_or_else(|| Error::usage("cannot rename a raw native texture"))?;
        t.name = field;
        Ok(())
    }

    /// `RwTextureSetMaskName`: as [`set_name`](Self::set_name) for the mask field.
    pub fn set_mask(&mut self, mask: &str) -> Result<()> {
        let field = text_field(mask)?;
        let t = self
            .d3d_mut()
            .ok_or_else(|| Error::usage("cannot rename a raw native texture"))?;
        t.mask = field;
        Ok(())
    }

    /// The pixel format the levels are stored in (`None` for raw platforms, cube textures and
    /// unknown formats).
    pub fn pixel_format(&self) -> Option<PixelFormat> {
        let t = self.d3d()?;
        if t.is_cube() {
            return None;
        }
        t.resolve_format().ok().map(|(f, _)| f)
    }

    /// Number of stored levels (`RwRasterGetNumLevels`; 0 for raw platforms).
    pub fn num_levels(&self) -> usize {
        self.d3d().map_or(0, |t| t.levels.len())
    }

    /// `RwRasterLock(level, READ)` + conversion: level `level` as RGBA8, row 0 at the top
    /// (R-TD-9). Errors for raw platforms, cube textures, unknown formats and levels whose size
    /// does not match R-TD-5.
    pub fn decode_level(&self, level: usize) -> Result<RgbaImage> {
        self.d3d()
            .ok_or_else(|| {
                Error::usage(format!(
                    "platform {} native textures are kept raw and not decoded",
                    self.platform
                ))
            })?
            .decode_level(level)
    }

    /// `RwTextureCreate` + `RwRasterSetFromImage` + native conversion: a new D3D8 (`platform`
    /// 8) or D3D9 (9) texture named `name` with `levels` (largest first; level L must be
    /// `max(1, w >> L) × max(1, h >> L)`) encoded as `format`. Palettised formats need at most
    /// 256 / 16 distinct colours over all levels (no quantisation). New textures write 0 in
    /// unused bytes; the word is 0x1106 with several levels, else 0x1102.
    pub fn from_rgba(
        platform: u32,
        name: &str,
        format: PixelFormat,
        levels: &[RgbaImage],
    ) -> Result<NativeTexture> {
        if platform != PLATFORM_D3D8 && platform != PLATFORM_D3D9 {
            return Err(Error::usage(format!(
                "platform {platform} is not D3D8 (8) or D3D9 (9)"
            )));
        }
        let name = text_field(name)?;
        let first = levels
            .first()
            .ok_or_else(|| Error::usage("a native texture needs at least one level"))?;
        if levels.len() > 255 {
            return Err(Error::usage(format!(
                "{} levels; at most 255",
                levels.len()
            )));
        }
        let (width, height) = (first.width, first.height);
        if width == 0 || height == 0 || width > 0xFFFF || height > 0xFFFF {
            return Err(Error::usage(format!(
                "texture size {width}x{height} outside 1..=65535"
            )));
        }
        for (l, img) in levels.iter().enumerate() {
            img.check()?;
            let (w, h) = level_dimensions(width, height, l);
            if (img.width, img.height) != (w, h) {
                return Err(Error::usage(format!(
                    "level {l} is {}x{}, expected {w}x{h}",
                    img.width, img.height
                )));
            }
        }
        let has_alpha = levels
            .iter()
            .any(|l| l.pixels.chunks_exact(4).any(|p| p[3] < 255));
        let has_alpha = has_alpha
            && !matches!(
                format,
                PixelFormat::C888 | PixelFormat::C555 | PixelFormat::C565 | PixelFormat::Lum8
            );
        let mut entries: Vec<[u8; 4]> = Vec::new();
        if format.is_palettised() {
            let cap = if format == PixelFormat::Pal8 { 256 } else { 16 };
            for img in levels {
                for p in img.pixels.chunks_exact(4) {
                    let c = [p[0], p[1], p[2], p[3]];
                    if !entries.contains(&c) {
                        if entries.len() == cap {
                            return Err(Error::usage(format!(
                                "more than {cap} colours for {format:?} (no quantisation)"
                            )));
                        }
                        entries.push(c);
                    }
                }
            }
        }
        let palette = format.is_palettised().then(|| {
            let mut p: Vec<u8> = entries.iter().flatten().copied().collect();
            p.resize(format.palette_size(), 0);
            p
        });
        let data = levels
            .iter()
            .map(|img| encode_pixels(format, img, &entries))
            .collect::<Result<Vec<_>>>()?;
        let mut raster_format = format.raster_format(has_alpha);
        if levels.len() > 1 {
            raster_format |= FORMAT_MIPMAP;
        }
        let variant = if platform == PLATFORM_D3D8 {
            D3dVariant::D3d8 {
                has_alpha: i32::from(has_alpha),
                compression: format.d3d8_compression(),
            }
        } else {
            let mut flags = 0;
            if has_alpha {
                flags |= D3D9_FLAG_HAS_ALPHA;
            }
            if format.is_compressed() {
                flags |= D3D9_FLAG_COMPRESSED;
            }
            D3dVariant::D3d9 {
                d3d_format: format.d3d_format(),
                flags,
            }
        };
        Ok(NativeTexture {
            platform,
            body: NativeBody::D3d(D3dTexture {
                filter_addressing: if levels.len() > 1 { 0x1106 } else { 0x1102 },
                name,
                mask: [0; NAME_LENGTH],
                raster_format,
                variant,
                width: width as u16,
                height: height as u16,
                depth: format.depth(),
                num_levels: levels.len() as u8,
                raster_type: TYPE_TEXTURE,
                palette,
                levels: data,
                tail: Vec::new(),
            }),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A hand-built header (not produced by the encoder): platform, word 0x1102, name, format
    /// words, size, depth, one level.
    #[allow(clippy::too_many_arguments)]
    fn header(
        platform: u32,
        raster_format: u32,
        word76: u32,
        w: u16,
        h: u16,
        depth: u8,
        levels: u8,
        byte87: u8,
    ) -> Vec<u8> {
        let mut p = Vec::new();
        p.extend_from_slice(&platform.to_le_bytes());
        p.extend_from_slice(&0x1102u32.to_le_bytes());
        let mut name = [0u8; 32];
        name[..4].copy_from_slice(b"test");
        p.extend_from_slice(&name);
        p.extend_from_slice(&[0u8; 32]);
        p.extend_from_slice(&raster_format.to_le_bytes());
        p.extend_from_slice(&word76.to_le_bytes());
        p.extend_from_slice(&w.to_le_bytes());
        p.extend_from_slice(&h.to_le_bytes());
        p.extend_from_slice(&[depth, levels, 4, byte87]);
        assert_eq!(p.len(), 88);
        p
    }

    fn with_level(mut p: Vec<u8>, data: &[u8]) -> Vec<u8> {
        p.extend_from_slice(&(data.len() as u32).to_le_bytes());
        p.extend_from_slice(data);
        p
    }

    fn decode1(p: &[u8]) -> Vec<u8> {
        let (t, notes) = NativeTexture::parse(p, 0).unwrap();
        assert!(notes.is_empty(), "{notes:?}");
        let mut out = Vec::new();
        t.write(&mut out);
        assert_eq!(out, p);
        assert_eq!(t.size(), p.len());
        t.decode_level(0).unwrap().pixels
    }

    /// R-TD-3 table values, decoded from hand-written D3D9 2×1 levels.
    #[test]
    fn r_td_3_d3d9_uncompressed_formats() {
        // 8888: B,G,R,A bytes.
        let p = with_level(
            header(9, 0x0500, 21, 2, 1, 32, 1, 1),
            &[1, 2, 3, 4, 0x10, 0x20, 0x30, 0x40],
        );
        assert_eq!(decode1(&p), [3, 2, 1, 4, 0x30, 0x20, 0x10, 0x40]);
        // 888: X ignored.
        let p = with_level(
            header(9, 0x0600, 22, 2, 1, 32, 1, 0),
            &[1, 2, 3, 0, 4, 5, 6, 0x77],
        );
        assert_eq!(decode1(&p), [3, 2, 1, 255, 6, 5, 4, 255]);
        // 1555: 0xFC00 = A1 R31 G0 B0; 0x03E0 = A0 G31; bit replication 0b10000 -> 0x84.
        let p = with_level(
            header(9, 0x0100, 25, 2, 1, 16, 1, 1),
            &[0x00, 0xFC, 0x10, 0x02],
        );
        assert_eq!(decode1(&p), [255, 0, 0, 255, 0, 0x84, 0x84, 0]);
        // 555: alpha always 255 even with bit 15 clear.
        let p = with_level(
            header(9, 0x0A00, 24, 2, 1, 16, 1, 0),
            &[0x1F, 0x00, 0x00, 0x7C],
        );
        assert_eq!(decode1(&p), [0, 0, 255, 255, 255, 0, 0, 255]);
        // 565: 0x07E0 = pure green; 0x0820 = R1 G1 -> R 0x08, G 0x04.
        let p = with_level(
            header(9, 0x0200, 23, 2, 1, 16, 1, 0),
            &[0xE0, 0x07, 0x20, 0x08],
        );
        assert_eq!(decode1(&p), [0, 255, 0, 255, 0x08, 0x04, 0, 255]);
        // 4444: 0xF0A5 = A15 R0 G10 B5 -> (0, 170, 85, 255); 0x1234 -> (34, 51, 68, 17).
        let p = with_level(
            header(9, 0x0300, 26, 2, 1, 16, 1, 1),
            &[0xA5, 0xF0, 0x34, 0x12],
        );
        assert_eq!(decode1(&p), [0, 170, 85, 255, 34, 51, 68, 17]);
        // LUM8.
        let p = with_level(header(9, 0x0400, 50, 2, 1, 8, 1, 0), &[0x00, 0x9A]);
        assert_eq!(decode1(&p), [0, 0, 0, 255, 0x9A, 0x9A, 0x9A, 255]);
    }

    /// R-TD-3 palettes: PAL8 256 entries, PAL4 32 entries, entries R,G,B,A; D3D8 layout.
    #[test]
    fn r_td_3_d3d8_palettes() {
        let mut p = header(8, 0x2500, 1, 2, 1, 8, 1, 0);
        let mut pal = vec![0u8; 1024];
        pal[4 * 7..4 * 8].copy_from_slice(&[10, 20, 30, 40]);
        pal[4 * 255..].copy_from_slice(&[1, 2, 3, 4]);
        p.extend_from_slice(&pal);
        let p = with_level(p, &[7, 255]);
        assert_eq!(p.len(), 88 + 1024 + 4 + 2);
        assert_eq!(decode1(&p), [10, 20, 30, 40, 1, 2, 3, 4]);

        let mut p = header(8, 0x4500, 0, 2, 1, 4, 1, 0);
        let mut pal = vec![0u8; 128];
        pal[4 * 15..4 * 16].copy_from_slice(&[9, 8, 7, 255]);
        pal[0..4].copy_from_slice(&[1, 1, 1, 1]);
        p.extend_from_slice(&pal);
        let p = with_level(p, &[15, 0]);
        assert_eq!(p.len(), 88 + 128 + 4 + 2);
        assert_eq!(decode1(&p), [9, 8, 7, 255, 1, 1, 1, 1]);
        let (t, _) = NativeTexture::parse(&p, 0).unwrap();
        assert_eq!(t.pixel_format(), Some(PixelFormat::Pal4));
    }

    /// R-TD-3: DXT1 with color0 <= color1 is 3-colour + transparent black at index 3; with
    /// color0 > color1 it is 4-colour opaque.
    #[test]
    fn r_td_3_dxt1_modes() {
        // color0 = 0x0000 (black) <= color1 = 0xFFFF (white); indices: 0,1,2,3 in row 0.
        let block = [0x00, 0x00, 0xFF, 0xFF, 0b1110_0100, 0, 0, 0];
        let p = with_level(header(9, 0x0100, FOURCC_DXT1, 4, 4, 16, 1, 9), &block);
        let px = decode1(&p);
        assert_eq!(&px[0..4], &[0, 0, 0, 255]);
        assert_eq!(&px[4..8], &[255, 255, 255, 255]);
        assert_eq!(&px[8..12], &[127, 127, 127, 255]);
        assert_eq!(&px[12..16], &[0, 0, 0, 0]);
        // color0 = white > color1 = black: index 3 = 1/3 white + 2/3 black, opaque.
        let block = [0xFF, 0xFF, 0x00, 0x00, 0b1110_0100, 0, 0, 0];
        let p = with_level(header(9, 0x0200, FOURCC_DXT1, 4, 4, 16, 1, 8), &block);
        let px = decode1(&p);
        assert_eq!(&px[8..12], &[170, 170, 170, 255]);
        assert_eq!(&px[12..16], &[85, 85, 85, 255]);
    }

    /// DXT2/DXT4 decode as DXT3/DXT5 with a note; D3D8 compression 2 likewise.
    #[test]
    fn r_td_3_dxt2_note() {
        let p = with_level(header(9, 0x0300, FOURCC_DXT2, 4, 4, 16, 1, 9), &[0u8; 16]);
        let (t, notes) = NativeTexture::parse(&p, 100).unwrap();
        assert_eq!(notes.len(), 1);
        assert_eq!(notes[0].0, 176);
        assert_eq!(t.pixel_format(), Some(PixelFormat::Dxt3));
        assert!(t.decode_level(0).is_ok());
        let p = with_level(header(8, 0x0300, 1, 4, 4, 16, 1, 4), &[0u8; 16]);
        let (t, notes) = NativeTexture::parse(&p, 0).unwrap();
        assert_eq!(notes.len(), 1);
        assert_eq!(t.pixel_format(), Some(PixelFormat::Dxt5));
    }

    /// R-TD-5: level L is max(1, w>>L) x max(1, h>>L).
    #[test]
    fn r_td_5_level_sizes() {
        assert_eq!(level_dimensions(8, 8, 3), (1, 1));
        assert_eq!(level_dimensions(64, 16, 5), (2, 1));
        assert_eq!(level_dimensions(256, 256, 0), (256, 256));
        assert_eq!(PixelFormat::Dxt1.level_size(64, 64), 2048);
        assert_eq!(PixelFormat::Dxt3.level_size(64, 64), 4096);
        assert_eq!(PixelFormat::Dxt1.level_size(1, 1), 8);
        assert_eq!(PixelFormat::Dxt5.level_size(2, 1), 16);
        assert_eq!(PixelFormat::C888.level_size(256, 256), 262144);
        assert_eq!(PixelFormat::Pal4.level_size(8, 8), 64);
        assert_eq!(PixelFormat::C8888.level_size(8, 8), 256);
    }

    /// R-TD-5: a level whose size differs is kept raw (round trip), noted, and not decoded.
    #[test]
    fn r_td_5_mismatch_kept_raw() {
        let p = with_level(
            header(9, 0x0500, 21, 2, 2, 32, 1, 1),
            &[1, 2, 3, 4, 5, 6, 7, 8, 9],
        );
        let (t, notes) = NativeTexture::parse(&p, 1000).unwrap();
        assert_eq!(notes.len(), 1, "{notes:?}");
        assert_eq!(notes[0].0, 1088);
        assert!(notes[0].1.contains("level 0 has 9 bytes, expected 16"));
        assert_eq!(t.d3d().unwrap().levels[0], [1, 2, 3, 4, 5, 6, 7, 8, 9]);
        assert!(t.decode_level(0).is_err());
        let mut out = Vec::new();
        t.write(&mut out);
        assert_eq!(out, p);
    }

    /// R-TD-2: other platforms are kept raw, whole payload.
    #[test]
    fn r_td_2_other_platform_raw() {
        let p = [6u8, 0, 0, 0, 1, 2, 3];
        let (t, notes) = NativeTexture::parse(&p, 0).unwrap();
        assert_eq!(t.platform, 6);
        assert_eq!(t.body, NativeBody::Raw(p.to_vec()));
        assert_eq!(notes.len(), 1);
        assert!(t.decode_level(0).is_err());
        let mut out = Vec::new();
        t.write(&mut out);
        assert_eq!(out, p);
        assert_eq!(t.size(), 7);
    }

    /// R-TD-6: cube textures are kept raw and not decoded.
    #[test]
    fn r_td_6_cube_kept_raw() {
        let mut p = with_level(header(9, 0x0500, 21, 1, 1, 32, 1, 2), &[1, 2, 3, 4]);
        for _ in 0..5 {
            p = with_level(p, &[5, 6, 7, 8]);
        }
        let (t, notes) = NativeTexture::parse(&p, 0).unwrap();
        assert_eq!(notes.len(), 1);
        assert_eq!(t.d3d().unwrap().tail.len(), 6 * 8);
        assert!(t.decode_level(0).is_err());
        assert_eq!(t.pixel_format(), None);
        let mut out = Vec::new();
        t.write(&mut out);
        assert_eq!(out, p);
    }

    /// R-TD-8: the name ends at the first NUL; garbage after it is kept raw.
    #[test]
    fn r_td_8_name_fields() {
        let mut p = with_level(header(9, 0x0500, 21, 1, 1, 32, 1, 0), &[1, 2, 3, 4]);
        p[8 + 10] = 0xCD;
        let (mut t, _) = NativeTexture::parse(&p, 0).unwrap();
        assert_eq!(t.name(), "test");
        assert_eq!(t.mask(), "");
        let mut out = Vec::new();
        t.write(&mut out);
        assert_eq!(out, p);
        assert!(t.set_name(&"x".repeat(32)).is_err());
        t.set_name(&"y".repeat(31)).unwrap();
        assert_eq!(t.name(), "y".repeat(31));
        let mut out = Vec::new();
        t.write(&mut out);
        assert_eq!(&out[8..40], [b"y".repeat(31), vec![0]].concat().as_slice());
    }

    /// P-21 / R-ST-14: every truncation of a valid payload is an error, never a panic; huge
    /// level sizes and counts are errors.
    #[test]
    fn p_21_hostile_payloads() {
        let img = RgbaImage {
            width: 4,
            height: 4,
            pixels: (0..64).collect(),
        };
        for fmt in [PixelFormat::Pal8, PixelFormat::Dxt1, PixelFormat::C8888] {
            for platform in [8, 9] {
                let t = NativeTexture::from_rgba(platform, "x", fmt, std::slice::from_ref(&img))
                    .expect("16 distinct colours fit every format here");
                let mut p = Vec::new();
                t.write(&mut p);
                for n in 0..p.len() {
                    assert!(
                        NativeTexture::parse(&p[..n], 0).is_err(),
                        "{fmt:?} cut at {n}"
                    );
                }
            }
        }
        // 255 levels announced, one present.
        let mut p = with_level(header(9, 0x0500, 21, 1, 1, 32, 255, 0), &[1, 2, 3, 4]);
        assert!(NativeTexture::parse(&p, 0).is_err());
        // A level size of 0xFFFFFFFF.
        p = header(9, 0x0500, 21, 0xFFFF, 0xFFFF, 32, 1, 0);
        p.extend_from_slice(&u32::MAX.to_le_bytes());
        p.extend_from_slice(&[0; 16]);
        let e = NativeTexture::parse(&p, 0).unwrap_err();
        assert!(matches!(e.kind, ErrorKind::CountTooLarge { .. }));
        assert_eq!(e.offset, 88);
        // Huge dimensions with a small level: parses (noted), decode refuses.
        let p = with_level(header(9, 0x0500, 21, 0xFFFF, 0xFFFF, 32, 1, 0), &[0; 4]);
        let (t, notes) = NativeTexture::parse(&p, 0).unwrap();
        assert_eq!(notes.len(), 1);
        assert!(t.decode_level(0).is_err());
        // Bad palette index.
        let mut p = header(8, 0x4500, 0, 1, 1, 4, 1, 0);
        p.extend_from_slice(&[0; 128]);
        let p = with_level(p, &[200]);
        let (t, _) = NativeTexture::parse(&p, 0).unwrap();
        assert!(t.decode_level(0).is_err());
    }
}
