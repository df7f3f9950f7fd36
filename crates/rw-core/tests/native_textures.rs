//! PC native textures against the corpus (AT-27, AT-28, AT-29), synthetic natives (AT-30),
//! hostile payloads and the case-insensitive texture lookup (R-TX-5 / AT-25 lookup part).
//!
//! Corpus files are read from `RWKIT_CORPUS`, else `../../../shared/corpus` relative to this
//! crate; when neither exists the corpus tests print "SKIPPED: corpus not found" and pass.

use std::path::PathBuf;

use rw_core::image::{Image, ImageModule};
use rw_core::native::{D3dVariant, NativeBody, NativeTexture, PixelFormat, RgbaImage};
use rw_core::raster::Raster;
use rw_core::stream::LibraryId;

fn corpus() -> Option<PathBuf> {
    rw_corpus::root()
}

/// A chunk header: type, payload size, library stamp; payload offset.
#[derive(Debug, Clone, Copy)]
struct Header {
    ty: u32,
    size: usize,
    stamp: u32,
    offset: usize,
}

fn header(data: &[u8], at: usize) -> Header {
    let w = |i: usize| u32::from_le_bytes(data[at + i..at + i + 4].try_into().unwrap());
    Header {
        ty: w(0),
        size: w(4) as usize,
        stamp: w(8),
        offset: at + 12,
    }
}

/// The TXD: (device id, stamp, native Struct headers) walked from the top-level 0x16 chunk:
/// Struct(4) then `n` × TextureNative (Struct + Extension) then an Extension.
fn walk_txd(data: &[u8]) -> (u16, u16, u32, Vec<Header>) {
    let top = header(data, 0);
    assert_eq!(top.ty, 0x16);
    assert_eq!(top.offset + top.size, data.len());
    let st = header(data, top.offset);
    assert_eq!((st.ty, st.size), (1, 4));
    let count = u16::from_le_bytes([data[st.offset], data[st.offset + 1]]);
    let device = u16::from_le_bytes([data[st.offset + 2], data[st.offset + 3]]);
    let mut at = st.offset + st.size;
    let mut natives = Vec::new();
    for _ in 0..count {
        let tn = header(data, at);
        assert_eq!(tn.ty, 0x15);
        let s = header(data, tn.offset);
        assert_eq!(s.ty, 1);
        let ext = header(data, s.offset + s.size);
        assert_eq!(ext.ty, 3);
        assert_eq!(ext.offset + ext.size, tn.offset + tn.size);
        natives.push(s);
        at = tn.offset + tn.size;
    }
    let ext = header(data, at);
    assert_eq!(ext.ty, 3);
    assert_eq!(ext.offset + ext.size, data.len());
    (count, device, top.stamp, natives)
}

fn payload(data: &[u8], h: Header) -> &[u8] {
    &data[h.offset..h.offset + h.size]
}

fn round_trip(t: &NativeTexture, original: &[u8]) {
    let mut out = Vec::new();
    t.write(&mut out);
    assert!(
        out == original,
        "written payload differs from the parsed one"
    );
    assert_eq!(t.size(), original.len());
}

/// AT-27: `dice_d3d9.txd`, D3D9 888 (L-20, R-TD-6/9, P-15).
#[test]
fn at_27_d3d9_888() {
    let Some(c) = corpus() else { return };
    let data = std::fs::read(c.join("rwsdk37/viewers/clmpview/models/dice_d3d9.txd")).unwrap();
    let (count, device, _, natives) = walk_txd(&data);
    assert_eq!((count, device), (1, 2));
    let h = natives[0];
    // L-18: the Struct chunk header is at 40 ("Struct @40 size 262236"); its payload at 52.
    assert_eq!((h.offset - 12, h.offset, h.size), (40, 52, 262236));
    let p = payload(&data, h);
    let (t, notes) = NativeTexture::parse(p, 52).unwrap();
    assert!(notes.is_empty(), "{notes:?}");
    assert_eq!(t.platform, 9);
    assert_eq!(t.name(), "die4");
    assert_eq!(t.mask(), "");
    let d = t.d3d().unwrap();
    assert_eq!(d.filter_addressing, 0x1106);
    assert_eq!(d.name[4..], [0u8; 28]);
    assert_eq!(d.mask, [0u8; 32]);
    assert_eq!(d.raster_format, 0x9600);
    assert_eq!(
        d.variant,
        D3dVariant::D3d9 {
            d3d_format: 22,
            flags: 4
        }
    );
    assert_eq!((d.width, d.height, d.depth), (256, 256, 32));
    assert_eq!((d.num_levels, d.raster_type), (1, 4));
    assert!(d.palette.is_none());
    assert_eq!(d.levels.len(), 1);
    assert_eq!(d.levels[0].len(), 262144);
    assert!(d.tail.is_empty());
    assert!(d.auto_mipmap());
    assert!(!d.has_alpha());
    assert_eq!(t.pixel_format(), Some(PixelFormat::C888));
    // X = 0xFF everywhere (L-20 "verified").
    assert!(d.levels[0].chunks_exact(4).all(|p| p[3] == 0xFF));

    let decoded = t.decode_level(0).unwrap();
    let png = image::open(c.join("rwsdk37/viewers/clmpview/models/dice/die4.png"))
        .unwrap()
        .to_rgba8();
    assert_eq!((decoded.width, decoded.height), png.dimensions());
    assert!(
        decoded.pixels == png.as_raw().as_slice(),
        "die4 differs from die4.png"
    );
    round_trip(&t, p);

    // P-15: the raster holds the one stored level; the format word keeps MIPMAP|AUTOMIPMAP.
    let r = Raster::from_native(&t).unwrap();
    assert_eq!((r.width(), r.height(), r.depth()), (256, 256, 32));
    assert_eq!((r.format(), r.num_levels(), r.stride()), (0x9600, 1, 1024));
    assert!(r.native().unwrap().auto_mipmap);
    // Re-encoding the raster as a D3D9 native gives the stored payload back, except the
    // filter/addressing word, which belongs to the texture, not the raster.
    let mut again = r.to_native(9, "die4").unwrap();
    again.d3d_mut().unwrap().filter_addressing = 0x1106;
    round_trip(&again, p);
}

/// AT-28: `gta/dxtDecoding.txd`, D3D9 DXT1/3/5 (R-TD-3/4/5, P-16).
#[test]
fn at_28_d3d9_dxt() {
    let Some(c) = corpus() else { return };
    let data = std::fs::read(c.join("gta/dxtDecoding.txd")).unwrap();
    let (count, device, stamp, natives) = walk_txd(&data);
    assert_eq!((count, device), (3, 2));
    assert_eq!(LibraryId(stamp).version(), 0x36003);
    let expect = [
        ("DXT1", 0x0100, 0x3154_5844, 2048, PixelFormat::Dxt1),
        ("DXT3", 0x0300, 0x3354_5844, 4096, PixelFormat::Dxt3),
        ("DXT5", 0x0300, 0x3554_5844, 4096, PixelFormat::Dxt5),
    ];
    for (h, (name, format, fourcc, size, pf)) in natives.iter().zip(expect) {
        let p = payload(&data, *h);
        let (t, notes) = NativeTexture::parse(p, h.offset as u64).unwrap();
        assert!(notes.is_empty(), "{notes:?}");
        assert_eq!(t.platform, 9);
        assert_eq!(t.name(), name);
        assert_eq!(t.mask(), "");
        let d = t.d3d().unwrap();
        assert_eq!(d.filter_addressing, 0x1102);
        assert_eq!(d.raster_format, format);
        assert_eq!(
            d.variant,
            D3dVariant::D3d9 {
                d3d_format: fourcc,
                flags: 9
            }
        );
        assert_eq!((d.width, d.height, d.depth), (64, 64, 16));
        assert_eq!((d.num_levels, d.raster_type), (1, 4));
        assert_eq!(d.levels.len(), 1);
        assert_eq!(d.levels[0].len(), size);
        assert_eq!(h.size, 88 + 4 + size);
        assert_eq!(t.pixel_format(), Some(pf));
        round_trip(&t, p);
    }
}

/// Number of DXT1 blocks in 3-colour + transparent mode (`color0 <= color1`).
fn three_colour_blocks(level: &[u8]) -> usize {
    level
        .chunks_exact(8)
        .filter(|b| u16::from_le_bytes([b[0], b[1]]) <= u16::from_le_bytes([b[2], b[3]]))
        .count()
}

/// AT-29: alpha counts and pixel (63, 63) of the decoded DXT textures.
#[test]
fn at_29_dxt_decode_counts() {
    let Some(c) = corpus() else { return };
    let data = std::fs::read(c.join("gta/dxtDecoding.txd")).unwrap();
    let (_, _, _, natives) = walk_txd(&data);
    let expect = [(1252, 2844), (1132, 2332), (1132, 2332)];
    for (h, (zero, full)) in natives.iter().zip(expect) {
        let (t, _) = NativeTexture::parse(payload(&data, *h), h.offset as u64).unwrap();
        let img = t.decode_level(0).unwrap();
        assert_eq!((img.width, img.height), (64, 64));
        let alphas: Vec<u8> = img.pixels.chunks_exact(4).map(|p| p[3]).collect();
        let n0 = alphas.iter().filter(|&&a| a == 0).count();
        let n255 = alphas.iter().filter(|&&a| a == 255).count();
        assert_eq!((n0, n255), (zero, full), "{}", t.name());
        let p = img.pixel(63, 63).unwrap();
        for (got, want) in p[..3].iter().zip([255u8, 4, 0]) {
            assert!(
                got.abs_diff(want) <= 2,
                "{} pixel (63,63) = {p:?}",
                t.name()
            );
        }
    }
}

/// AT-29 (block modes): of the DXT1 texture's 256 blocks, 132 use the 3-colour + transparent
/// mode (`color0 <= color1`); no 4-colour block decodes a transparent pixel.
#[test]
fn at_29_dxt1_block_modes() {
    let Some(c) = corpus() else { return };
    let data = std::fs::read(c.join("gta/dxtDecoding.txd")).unwrap();
    let (_, _, _, natives) = walk_txd(&data);
    let (t, _) = NativeTexture::parse(payload(&data, natives[0]), 0).unwrap();
    let level = &t.d3d().unwrap().levels[0];
    assert_eq!(level.len() / 8, 256);
    let three = three_colour_blocks(level);
    let img = t.decode_level(0).unwrap();
    for (bi, b) in level.chunks_exact(8).enumerate() {
        let four_colour = u16::from_le_bytes([b[0], b[1]]) > u16::from_le_bytes([b[2], b[3]]);
        let (bx, by) = ((bi % 16) as u32 * 4, (bi / 16) as u32 * 4);
        for i in 0..16 {
            let a = img.pixel(bx + i % 4, by + i / 4).unwrap()[3];
            if four_colour {
                assert_eq!(a, 255, "block {bi} is 4-colour but has a transparent pixel");
            }
        }
    }
    assert_eq!(three, 132);
}

/// Source levels 8×8, 4×4, 2×2, 1×1 for a format; pixel (0,0) of level 0 is (255, 8, 16, 255)
/// for the uncompressed colour formats (exactly representable in 5/6-bit channels).
fn source_levels(pf: PixelFormat) -> Vec<RgbaImage> {
    (0..4)
        .map(|l| {
            let n = 8u32 >> l;
            let mut pixels = Vec::new();
            for y in 0..n {
                for x in 0..n {
                    let i = (y * n + x + l * 7) as u8;
                    let px: [u8; 4] = match pf {
                        PixelFormat::Lum8 => [i * 3, i * 3, i * 3, 255],
                        PixelFormat::Pal4 => {
                            let k = i % 16;
                            [
                                k * 16,
                                255 - k * 16,
                                k * 5,
                                if k < 8 { 255 } else { k * 10 },
                            ]
                        }
                        PixelFormat::Dxt1 => {
                            let g = if (x + y) % 2 == 0 { 255 } else { 0 };
                            let a = if x % 4 == 3 && y % 4 == 3 { 0 } else { 255 };
                            [g, g, g, a]
                        }
                        PixelFormat::Dxt3 | PixelFormat::Dxt5 => {
                            let g = [0u8, 85, 170, 255][(x % 4) as usize];
                            let a = [0u8, 73, 146, 255][(y % 4) as usize];
                            [g, g, g, a]
                        }
                        _ => [
                            i.wrapping_mul(37),
                            i.wrapping_mul(11).wrapping_add(5),
                            255 - i,
                            i.wrapping_mul(53),
                        ],
                    };
                    pixels.extend_from_slice(&px);
                }
            }
            if l == 0 && !matches!(pf, PixelFormat::Lum8 | PixelFormat::Pal4) && !pf.is_compressed()
            {
                pixels[..4].copy_from_slice(&[255, 8, 16, 255]);
            }
            RgbaImage {
                width: n,
                height: n,
                pixels,
            }
        })
        .collect()
}

/// Per-channel tolerance of a format (R-TD-3), and how alpha comes back.
fn check_precision(pf: PixelFormat, src: &RgbaImage, got: &RgbaImage) {
    assert_eq!((got.width, got.height), (src.width, src.height));
    for (s, g) in src.pixels.chunks_exact(4).zip(got.pixels.chunks_exact(4)) {
        let (tol, alpha): ([u8; 3], Option<u8>) = match pf {
            PixelFormat::C8888 | PixelFormat::Pal8 | PixelFormat::Pal4 => ([0; 3], None),
            PixelFormat::C888 => ([0; 3], Some(255)),
            PixelFormat::C1555 => ([4; 3], Some(if s[3] >= 128 { 255 } else { 0 })),
            PixelFormat::C555 => ([4; 3], Some(255)),
            PixelFormat::C565 => ([4, 2, 4], Some(255)),
            PixelFormat::C4444 => ([8; 3], None),
            PixelFormat::Lum8 => ([0; 3], Some(255)),
            PixelFormat::Dxt1 => ([8; 3], Some(s[3])),
            PixelFormat::Dxt3 | PixelFormat::Dxt5 => ([8; 3], None),
        };
        if pf == PixelFormat::Dxt1 && s[3] == 0 {
            assert_eq!(g, [0, 0, 0, 0], "{pf:?}: transparent DXT1 pixels are black");
            continue;
        }
        for c in 0..3 {
            assert!(s[c].abs_diff(g[c]) <= tol[c], "{pf:?}: {s:?} -> {g:?}");
        }
        let atol = match pf {
            PixelFormat::C4444 | PixelFormat::Dxt3 => 8,
            PixelFormat::Dxt5 => 4,
            _ => 0,
        };
        match alpha {
            Some(a) => assert_eq!(g[3], a, "{pf:?}: {s:?} -> {g:?}"),
            None => assert!(s[3].abs_diff(g[3]) <= atol, "{pf:?}: {s:?} -> {g:?}"),
        }
    }
}

fn chunk(out: &mut Vec<u8>, ty: u32, payload: &[u8]) {
    out.extend_from_slice(&ty.to_le_bytes());
    out.extend_from_slice(&(payload.len() as u32).to_le_bytes());
    out.extend_from_slice(&0x1C02_0001u32.to_le_bytes());
    out.extend_from_slice(payload);
}

/// One row of the AT-30 table.
type Row = (PixelFormat, u64, bool, usize, u32, u8, u32, u8);

/// AT-30: synthetic D3D8 and D3D9 dictionaries with one 8×8, 4-level texture per format.
#[test]
fn at_30_synthetic_natives() {
    // (format, bytes per pixel or per 4×4 block, compressed, palette bytes, D3D9 format,
    // D3D8 compression, raster format without MIPMAP, depth) — the R-TD-3 / R-TD-4 tables.
    let table: [Row; 12] = [
        (PixelFormat::C8888, 4, false, 0, 21, 0, 0x0500, 32),
        (PixelFormat::C888, 4, false, 0, 22, 0, 0x0600, 32),
        (PixelFormat::C1555, 2, false, 0, 25, 0, 0x0100, 16),
        (PixelFormat::C555, 2, false, 0, 24, 0, 0x0A00, 16),
        (PixelFormat::C565, 2, false, 0, 23, 0, 0x0200, 16),
        (PixelFormat::C4444, 2, false, 0, 26, 0, 0x0300, 16),
        (PixelFormat::Lum8, 1, false, 0, 50, 0, 0x0400, 8),
        (PixelFormat::Pal8, 1, false, 1024, 41, 0, 0x2500, 8),
        (PixelFormat::Pal4, 1, false, 128, 41, 0, 0x4500, 4),
        (PixelFormat::Dxt1, 8, true, 0, 0x3154_5844, 1, 0x0100, 16),
        (PixelFormat::Dxt3, 16, true, 0, 0x3354_5844, 3, 0x0300, 16),
        (PixelFormat::Dxt5, 16, true, 0, 0x3554_5844, 5, 0x0300, 16),
    ];
    for platform in [8u32, 9] {
        let mut natives = Vec::new();
        for &(pf, unit, compressed, pal, d3dfmt, compression, rformat, depth) in &table {
            let src = source_levels(pf);
            let t = NativeTexture::from_rgba(platform, &format!("{pf:?}"), pf, &src).unwrap();
            let mut p = Vec::new();
            t.write(&mut p);
            // Struct size = 88 + palette + Σ(4 + level size), level sizes from R-TD-5.
            let levels: u64 = (0..4)
                .map(|l| {
                    let n = 8u64 >> l;
                    4 + if compressed {
                        n.div_ceil(4) * n.div_ceil(4) * unit
                    } else {
                        n * n * unit
                    }
                })
                .sum();
            assert_eq!(p.len() as u64, 88 + pal as u64 + levels, "{pf:?}");
            let first_level = u32::from_le_bytes(p[88 + pal..92 + pal].try_into().unwrap());
            match pf {
                PixelFormat::Pal4 => assert_eq!(first_level, 64),
                PixelFormat::C8888 => assert_eq!(first_level, 256),
                _ => {}
            }
            // Header words (L-19 / L-20).
            assert_eq!(&p[0..4], platform.to_le_bytes());
            let word = |o: usize| u32::from_le_bytes(p[o..o + 4].try_into().unwrap());
            assert_eq!(word(72), rformat | 0x8000, "{pf:?}");
            assert_eq!(&p[80..84], [8, 0, 8, 0]);
            assert_eq!((p[84], p[85], p[86]), (depth, 4, 4), "{pf:?}");
            if platform == 9 {
                assert_eq!(word(76), d3dfmt, "{pf:?}");
                assert_eq!(p[87] & 8 != 0, compressed, "{pf:?}");
            } else {
                assert_eq!(p[87], compression, "{pf:?}");
            }
            // Pixel (0, 0) of level 0 on disk (R-TD-3 bit layouts), for (255, 8, 16, 255).
            let px = &p[92 + pal..];
            match pf {
                PixelFormat::C8888 => assert_eq!(&px[..4], [16, 8, 255, 255]),
                PixelFormat::C888 => assert_eq!(&px[..3], [16, 8, 255]),
                PixelFormat::C1555 => assert_eq!(&px[..2], [0x22, 0xFC]),
                PixelFormat::C555 => {
                    assert_eq!(u16::from_le_bytes([px[0], px[1]]) & 0x7FFF, 0x7C22)
                }
                PixelFormat::C565 => assert_eq!(&px[..2], [0x42, 0xF8]),
                PixelFormat::C4444 => assert_eq!(&px[..2], [0x01, 0xFF]),
                PixelFormat::Lum8 => assert_eq!(px[0], 0),
                PixelFormat::Pal4 | PixelFormat::Pal8 => {
                    assert!(px[..64]
                        .iter()
                        .all(|&i| (i as usize) < if pf == PixelFormat::Pal4 { 16 } else { 256 }))
                }
                _ => {}
            }
            // Decode back within the format's precision.
            let (back, notes) = NativeTexture::parse(&p, 0).unwrap();
            assert!(notes.is_empty(), "{pf:?}: {notes:?}");
            assert_eq!(back, t);
            assert_eq!(back.pixel_format(), Some(pf));
            for (l, s) in src.iter().enumerate() {
                check_precision(pf, s, &back.decode_level(l).unwrap());
            }
            natives.push(p);
        }
        // The dictionary: Struct(count, device 2), TextureNative × 12, Extension.
        let mut body = Vec::new();
        chunk(&mut body, 1, &[12, 0, 2, 0]);
        for p in &natives {
            let mut tn = Vec::new();
            chunk(&mut tn, 1, p);
            chunk(&mut tn, 3, &[]);
            chunk(&mut body, 0x15, &tn);
        }
        chunk(&mut body, 3, &[]);
        let mut txd = Vec::new();
        chunk(&mut txd, 0x16, &body);
        // Re-reading gives identical bytes.
        let (count, device, _, headers) = walk_txd(&txd);
        assert_eq!((count, device), (12, 2));
        for (h, p) in headers.iter().zip(&natives) {
            let (t, _) = NativeTexture::parse(payload(&txd, *h), h.offset as u64).unwrap();
            round_trip(&t, p);
        }
    }
}

/// P-21 on real payloads: every truncation of the DXT payloads (and of the dice header) is an
/// error; num_levels = 255 and a huge level size are errors.
#[test]
fn p_21_truncated_corpus_payloads() {
    let Some(c) = corpus() else { return };
    let data = std::fs::read(c.join("gta/dxtDecoding.txd")).unwrap();
    let (_, _, _, natives) = walk_txd(&data);
    for h in natives {
        let p = payload(&data, h);
        for n in 0..p.len() {
            assert!(NativeTexture::parse(&p[..n], 0).is_err(), "cut at {n}");
        }
        let mut m = p.to_vec();
        m[85] = 255;
        assert!(NativeTexture::parse(&m, 0).is_err());
        let mut m = p.to_vec();
        m[88..92].copy_from_slice(&0x7FFF_FFFFu32.to_le_bytes());
        assert!(NativeTexture::parse(&m, 0).is_err());
        // A byte more: kept as a raw tail with a note, round trip.
        let mut m = p.to_vec();
        m.push(0xAB);
        let (t, notes) = NativeTexture::parse(&m, 0).unwrap();
        assert_eq!(notes.len(), 1);
        round_trip(&t, &m);
    }
    let data = std::fs::read(c.join("rwsdk37/viewers/clmpview/models/dice_d3d9.txd")).unwrap();
    let (_, _, _, natives) = walk_txd(&data);
    let p = payload(&data, natives[0]);
    for n in (0..200).chain((200..p.len()).step_by(4099)) {
        assert!(NativeTexture::parse(&p[..n], 0).is_err(), "cut at {n}");
    }
    // Platform 9 with an unknown D3D format: parses (raw levels, a note), does not decode.
    let mut m = p.to_vec();
    m[76..80].copy_from_slice(&77u32.to_le_bytes());
    m[72..76].copy_from_slice(&0u32.to_le_bytes());
    let (t, notes) = NativeTexture::parse(&m, 0).unwrap();
    assert_eq!(notes.len(), 1);
    assert!(t.decode_level(0).is_err());
    assert!(matches!(t.body, NativeBody::D3d(_)));
    round_trip(&t, &m);
}

/// R-TX-5 (2) / AT-25 lookup part: `SALMNSKN` resolves to `Salmnskn.png` in
/// `uvanim/models/textures`, as a 32-bit image and raster.
#[test]
fn r_tx_5_case_insensitive_lookup() {
    let Some(c) = corpus() else { return };
    let dir = c.join("rwsdk37/examples/uvanim/models/textures");
    let m = ImageModule::with_path(dir.to_str().unwrap());
    let (path, img) = m.find_image("SALMNSKN", "").unwrap();
    assert_eq!(path.file_name().unwrap(), "Salmnskn.png");
    assert_eq!((img.width, img.height, img.depth), (128, 128, 32));
    assert_eq!(img.stride, 128 * 4);
    // The PNG is 24-bit RGB: converted to 32-bit with alpha 255.
    assert!(img.pixels.chunks_exact(4).all(|p| p[3] == 255));
    let r = Raster::from_image(&img).unwrap();
    assert_eq!((r.depth(), r.format(), r.raster_type()), (32, 0x0600, 4));
    // bmp files are found too, in registration order after png.
    let (path, img) = m.find_image("LAVA", "").unwrap();
    assert_eq!(path.file_name().unwrap(), "lava.bmp");
    assert_eq!((img.width, img.height, img.depth), (256, 256, 32));
    // Palettised PNGs come in as 32-bit.
    let (_, img) = m.find_image("Code", "").unwrap();
    assert_eq!(img.depth, 32);
    // Missing names are not found.
    assert!(m.find_image("envorgnl", "").is_none());
    // A mask: code.png as mask of Salmnskn (same size): alpha = max(R, G, B) of the mask.
    let (_, masked) = m.find_image("salmnskn", "CODE").unwrap();
    let (_, mut mask) = m.find_image("code", "").unwrap();
    mask.make_mask();
    for (a, b) in masked
        .pixels
        .chunks_exact(4)
        .zip(mask.pixels.chunks_exact(4))
    {
        assert_eq!(a[3], b[0].max(b[1]).max(b[2]));
    }
    let direct = Image::read(dir.join("Salmnskn.png")).unwrap();
    assert_eq!(direct, m.find_image("salmnskn", "").unwrap().1);
}

mod hostile {
    use super::*;
    use proptest::prelude::*;

    /// A valid synthetic payload of each format (D3D9 and D3D8) to mutate.
    fn seeds() -> Vec<Vec<u8>> {
        let mut out = Vec::new();
        for platform in [8u32, 9] {
            for pf in PixelFormat::ALL {
                let t = NativeTexture::from_rgba(platform, "s", pf, &source_levels(pf)).unwrap();
                let mut p = Vec::new();
                t.write(&mut p);
                out.push(p);
            }
        }
        out
    }

    fn exercise(p: &[u8]) {
        if let Ok((t, _)) = NativeTexture::parse(p, 0) {
            let mut out = Vec::new();
            t.write(&mut out);
            assert_eq!(out, p);
            assert_eq!(t.size(), p.len());
            for l in 0..t.num_levels() + 1 {
                let _ = t.decode_level(l);
            }
            let _ = Raster::from_native(&t);
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(512))]

        /// P-21: random bytes after a D3D platform word never panic; what parses round-trips.
        #[test]
        fn p_21_random_payloads(platform in 8u32..10, body in proptest::collection::vec(any::<u8>(), 0..600)) {
            let mut p = platform.to_le_bytes().to_vec();
            p.extend_from_slice(&body);
            exercise(&p);
        }

        /// P-21: single-byte and word mutations of valid payloads never panic.
        #[test]
        fn p_21_mutated_payloads(seed in 0usize..24, at in any::<usize>(), value in any::<u32>(), wide in any::<bool>()) {
            let mut p = seeds().swap_remove(seed);
            let at = at % p.len();
            if wide && at + 4 <= p.len() {
                p[at..at + 4].copy_from_slice(&value.to_le_bytes());
            } else {
                p[at] = value as u8;
            }
            exercise(&p);
        }
    }
}
