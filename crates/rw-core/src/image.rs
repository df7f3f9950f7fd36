//! `RwImage` (User Guide Volume I §6.3, §1.10, R-RI-1..4): device-independent images, the image
//! format registry (`RwImageRegisterImageFormat`), the image search path (`RwImageSetPath`) and
//! the file lookup of `RwTextureRead` (R-TX-5 steps 2–3), including masks.
//!
//! Images have depth 4 or 8 (one palette index byte per pixel, never packed; palette of 16 or
//! 256 RGBA entries) or 32 (R, G, B, A bytes). 24-bit input is converted to 32-bit on import.
//! rwkit registers png, bmp and tga through the `image` crate (R-RI-1).

use std::ffi::OsString;
use std::io::Cursor;
use std::path::{Path, PathBuf};

use crate::error::{Error, ErrorKind, Result};
use crate::native::RgbaImage;
use crate::raster::Raster;
use crate::types::Rgba;

/// Largest image rwkit allocates (pixels): 16384 × 16384.
pub const MAX_PIXELS: u64 = 1 << 28;
/// Largest image file rwkit reads (bytes).
pub const MAX_FILE_SIZE: u64 = 1 << 30;

/// `RwImage`: width, height, depth (4, 8 or 32), stride and pixels; palettised images carry a
/// palette of 16 (depth 4) or 256 (depth 8) entries.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Bits per pixel: 4, 8 (palettised, one byte per pixel) or 32 (R, G, B, A).
    pub depth: u32,
    /// Bytes from one row to the next (≥ width × bytes per pixel).
    pub stride: u32,
    /// `stride × height` bytes once allocated; empty before `RwImageAllocatePixels`.
    pub pixels: Vec<u8>,
    /// The palette of depth 4/8 images.
    pub palette: Option<Vec<Rgba>>,
}

impl Image {
    /// `RwImageCreate(width, height, depth)`: an image header without pixels (depth 4, 8 or
    /// 32; 24 is converted on import and not created).
    pub fn create(width: u32, height: u32, depth: u32) -> Result<Image> {
        if !matches!(depth, 4 | 8 | 32) {
            return Err(Error::usage(format!(
                "image depth {depth} is not 4, 8 or 32"
            )));
        }
        if width == 0 || height == 0 || width as u64 * height as u64 > MAX_PIXELS {
            return Err(Error::usage(format!(
                "image size {width}x{height} is empty or too large"
            )));
        }
        Ok(Image {
            width,
            height,
            depth,
            stride: 0,
            pixels: Vec::new(),
            palette: None,
        })
    }

    /// Bytes per pixel: 1 for depth 4/8, 4 for depth 32.
    pub fn bytes_per_pixel(&self) -> u32 {
        if self.depth == 32 {
            4
        } else {
            1
        }
    }

    /// `RwImageAllocatePixels`: zeroed pixels with stride `width × bytes per pixel`, and a
    /// palette of 16 (depth 4) or 256 (depth 8) transparent black entries.
    pub fn allocate_pixels(&mut self) -> Result<()> {
        let stride = self.width * self.bytes_per_pixel();
        let len = stride as u64 * self.height as u64;
        if len > MAX_PIXELS * 4 {
            return Err(Error::usage("image too large"));
        }
        self.stride = stride;
        self.pixels = vec![0; len as usize];
        self.palette = match self.depth {
            4 => Some(vec![Rgba::default(); 16]),
            8 => Some(vec![Rgba::default(); 256]),
            _ => None,
        };
        Ok(())
    }

    /// `RwImageFreePixels`.
    pub fn free_pixels(&mut self) {
        self.pixels = Vec::new();
        self.palette = None;
        self.stride = 0;
    }

    /// Checks stride, pixel count and palette against the header.
    fn check(&self) -> Result<()> {
        let bpp = self.bytes_per_pixel();
        let need = if self.height == 0 {
            0
        } else {
            self.stride as u64 * (self.height as u64 - 1) + self.width as u64 * bpp as u64
        };
        if (self.stride as u64) < self.width as u64 * bpp as u64
            || (self.pixels.len() as u64) < need
        {
            return Err(Error::usage(format!(
                "image {}x{} depth {}: stride {} and {} pixel bytes do not fit",
                self.width,
                self.height,
                self.depth,
                self.stride,
                self.pixels.len()
            )));
        }
        if self.depth != 32 && self.palette.is_none() {
            return Err(Error::usage("palettised image without a palette"));
        }
        Ok(())
    }

    /// The colour at (x, y) (palette resolved; indices beyond the palette are transparent
    /// black), or `None` outside the image or its pixels.
    pub fn pixel(&self, x: u32, y: u32) -> Option<Rgba> {
        if x >= self.width || y >= self.height {
            return None;
        }
        let i = y as usize * self.stride as usize + x as usize * self.bytes_per_pixel() as usize;
        if self.depth == 32 {
            let p = self.pixels.get(i..i + 4)?;
            Some(Rgba::new(p[0], p[1], p[2], p[3]))
        } else {
            let idx = *self.pixels.get(i)? as usize;
            let pal = self.palette.as_ref()?;
            Some(pal.get(idx).copied().unwrap_or_default())
        }
    }

    /// Whether any pixel has alpha < 255 (palette resolved).
    pub fn has_alpha(&self) -> bool {
        (0..self.height)
            .any(|y| (0..self.width).any(|x| self.pixel(x, y).is_some_and(|p| p.a < 255)))
    }

    /// The pixels as a tightly packed RGBA8 image (palette resolved).
    pub fn to_rgba(&self) -> Result<RgbaImage> {
        self.check()?;
        let mut out = RgbaImage::new(self.width, self.height)?;
        for y in 0..self.height {
            for x in 0..self.width {
                let p = self.pixel(x, y).unwrap_or_default();
                let o = (y as usize * self.width as usize + x as usize) * 4;
                out.pixels[o..o + 4].copy_from_slice(&[p.r, p.g, p.b, p.a]);
            }
        }
        Ok(out)
    }

    /// A 32-bit image holding `rgba`'s pixels.
    pub fn from_rgba(rgba: &RgbaImage) -> Result<Image> {
        rgba.check()?;
        let mut img = Image::create(rgba.width, rgba.height, 32)?;
        img.stride = rgba.width * 4;
        img.pixels = rgba.pixels.clone();
        Ok(img)
    }

    /// `RwImageSetFromRaster` (into a new 32-bit image): level 0 of `raster`.
    pub fn from_raster(raster: &Raster) -> Result<Image> {
        Image::from_rgba(raster.lock(0)?)
    }

    /// This image at depth 32 (palettised images expanded).
    pub fn to_32(&self) -> Result<Image> {
        if self.depth == 32 {
            self.check()?;
            return Ok(self.clone());
        }
        Image::from_rgba(&self.to_rgba()?)
    }

    /// `RwImageMakeMask`: every pixel's alpha becomes max(R, G, B) (R-RI-4); palettised images
    /// change their palette entries.
    pub fn make_mask(&mut self) {
        fn mask(c: &mut Rgba) {
            c.a = c.r.max(c.g).max(c.b);
        }
        if self.depth == 32 {
            let stride = self.stride as usize;
            let row = self.width as usize * 4;
            if stride == 0 {
                return;
            }
            for r in self.pixels.chunks_mut(stride) {
                let n = row.min(r.len());
                for p in r[..n].chunks_exact_mut(4) {
                    p[3] = p[0].max(p[1]).max(p[2]);
                }
            }
        } else if let Some(pal) = &mut self.palette {
            pal.iter_mut().for_each(mask);
        }
    }

    /// `RwImageApplyMask(image, mask)`: copies each mask pixel's alpha into this image (R-RI-4).
    /// The sizes must match, else error. A palettised image is converted to 32 bits first.
    pub fn apply_mask(&mut self, mask: &Image) -> Result<()> {
        if (mask.width, mask.height) != (self.width, self.height) {
            return Err(Error::usage(format!(
                "mask {}x{} does not match image {}x{}",
                mask.width, mask.height, self.width, self.height
            )));
        }
        mask.check()?;
        if self.depth != 32 {
            *self = self.to_32()?;
        }
        self.check()?;
        for y in 0..self.height {
            for x in 0..self.width {
                let a = mask.pixel(x, y).map_or(255, |p| p.a);
                let i = y as usize * self.stride as usize + x as usize * 4 + 3;
                self.pixels[i] = a;
            }
        }
        Ok(())
    }

    /// `RwImageRead(filename)` with the default formats (png, bmp, tga), format chosen by the
    /// extension (case-insensitive).
    pub fn read(path: impl AsRef<Path>) -> Result<Image> {
        ImageFormats::default().read(path.as_ref())
    }

    /// `RwImageWrite(image, filename)` with the default formats; the file is written to a
    /// temporary file in the same directory, then renamed.
    pub fn write(&self, path: impl AsRef<Path>) -> Result<()> {
        ImageFormats::default().write(self, path.as_ref())
    }
}

/// An image reader callback: decodes a whole file's bytes.
pub type ImageReadFn = fn(&[u8]) -> Result<Image>;
/// An image writer callback: encodes an image to a whole file's bytes.
pub type ImageWriteFn = fn(&Image) -> Result<Vec<u8>>;

/// One registered image format (`RwImageRegisterImageFormat(extension, read, write)`).
#[derive(Debug, Clone)]
pub struct ImageFormat {
    /// File extension without the dot (compared case-insensitively).
    pub extension: String,
    /// Reader, if the format can be read.
    pub read: Option<ImageReadFn>,
    /// Writer, if the format can be written.
    pub write: Option<ImageWriteFn>,
}

/// The image format registry (R-RI-1), in registration order.
#[derive(Debug, Clone)]
pub struct ImageFormats {
    formats: Vec<ImageFormat>,
}

impl Default for ImageFormats {
    /// png, bmp and tga (in that order) through the `image` crate.
    fn default() -> Self {
        let mut f = ImageFormats::new();
        f.register("png", Some(read_png), Some(write_png));
        f.register("bmp", Some(read_bmp), Some(write_bmp));
        f.register("tga", Some(read_tga), Some(write_tga));
        f
    }
}

fn io_error(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::new(0, ErrorKind::Io(format!("{}: {e}", path.display())))
}

/// Decodes with the `image` crate (its default allocation limit applies); every image comes in
/// as 32-bit RGBA.
fn decode_with(bytes: &[u8], format: image::ImageFormat) -> Result<Image> {
    let dynimg = image::load_from_memory_with_format(bytes, format)
        .map_err(|e| Error::new(0, ErrorKind::Invalid(format!("{format:?} image: {e}"))))?;
    let rgba = dynimg.to_rgba8();
    let (width, height) = rgba.dimensions();
    Image::from_rgba(&RgbaImage {
        width,
        height,
        pixels: rgba.into_raw(),
    })
}

/// Encodes with the `image` crate: RGB8 when every pixel is opaque, else RGBA8.
fn encode_with(img: &Image, format: image::ImageFormat) -> Result<Vec<u8>> {
    let rgba = img.to_rgba()?;
    let opaque = rgba.pixels.chunks_exact(4).all(|p| p[3] == 255);
    let dynimg = if opaque {
        let rgb: Vec<u8> = rgba
            .pixels
            .chunks_exact(4)
            .flat_map(|p| [p[0], p[1], p[2]])
            .collect();
        image::RgbImage::from_raw(rgba.width, rgba.height, rgb).map(image::DynamicImage::ImageRgb8)
    } else {
        image::RgbaImage::from_raw(rgba.width, rgba.height, rgba.pixels)
            .map(image::DynamicImage::ImageRgba8)
    }
    .ok_or_else(|| Error::usage("image buffer size mismatch"))?;
    let mut out = Cursor::new(Vec::new());
    dynimg
        .write_to(&mut out, format)
        .map_err(|e| Error::new(0, ErrorKind::Io(format!("{format:?} encoding: {e}"))))?;
    Ok(out.into_inner())
}

fn read_png(b: &[u8]) -> Result<Image> {
    decode_with(b, image::ImageFormat::Png)
}
fn read_bmp(b: &[u8]) -> Result<Image> {
    decode_with(b, image::ImageFormat::Bmp)
}
fn read_tga(b: &[u8]) -> Result<Image> {
    decode_with(b, image::ImageFormat::Tga)
}
fn write_png(i: &Image) -> Result<Vec<u8>> {
    encode_with(i, image::ImageFormat::Png)
}
fn write_bmp(i: &Image) -> Result<Vec<u8>> {
    encode_with(i, image::ImageFormat::Bmp)
}
fn write_tga(i: &Image) -> Result<Vec<u8>> {
    encode_with(i, image::ImageFormat::Tga)
}

/// Reads a whole file, refusing files larger than [`MAX_FILE_SIZE`].
fn read_file(path: &Path) -> Result<Vec<u8>> {
    let len = std::fs::metadata(path)
        .map_err(|e| io_error(path, e))?
        .len();
    if len > MAX_FILE_SIZE {
        return Err(io_error(path, format!("file of {len} bytes is too large")));
    }
    std::fs::read(path).map_err(|e| io_error(path, e))
}

/// The extension of `path` (without the dot), if any.
fn extension(path: &Path) -> Option<&str> {
    path.extension().and_then(|e| e.to_str())
}

impl ImageFormats {
    /// An empty registry.
    pub fn new() -> ImageFormats {
        ImageFormats {
            formats: Vec::new(),
        }
    }

    /// `RwImageRegisterImageFormat(extension, read, write)`: adds a format at the end, or
    /// replaces the callbacks of an already registered extension (keeping its place).
    pub fn register(
        &mut self,
        extension: &str,
        read: Option<ImageReadFn>,
        write: Option<ImageWriteFn>,
    ) {
        let extension = extension.trim_start_matches('.').to_string();
        let entry = ImageFormat {
            extension,
            read,
            write,
        };
        match self
            .formats
            .iter_mut()
            .find(|f| f.extension.eq_ignore_ascii_case(&entry.extension))
        {
            Some(f) => *f = entry,
            None => self.formats.push(entry),
        }
    }

    /// `RwImageFindFileFormat`: the format registered for `extension` (case-insensitive).
    pub fn find(&self, extension: &str) -> Option<&ImageFormat> {
        let extension = extension.trim_start_matches('.');
        self.formats
            .iter()
            .find(|f| f.extension.eq_ignore_ascii_case(extension))
    }

    /// Registered formats, in registration order.
    pub fn formats(&self) -> &[ImageFormat] {
        &self.formats
    }

    /// `RwImageRead(filename)` of an exact path: the reader is chosen by the extension.
    pub fn read(&self, path: &Path) -> Result<Image> {
        let ext = extension(path).ok_or_else(|| io_error(path, "no file extension"))?;
        let reader = self
            .find(ext)
            .and_then(|f| f.read)
            .ok_or_else(|| io_error(path, format!("no image reader for .{ext}")))?;
        reader(&read_file(path)?).map_err(|e| match e.kind {
            ErrorKind::Invalid(m) => io_error(path, m),
            _ => e,
        })
    }

    /// `RwImageWrite(image, filename)`: the writer is chosen by the extension; the bytes go to
    /// a temporary file in the same directory, which is then renamed to `path`.
    pub fn write(&self, image: &Image, path: &Path) -> Result<()> {
        let ext = extension(path).ok_or_else(|| io_error(path, "no file extension"))?;
        let writer = self
            .find(ext)
            .and_then(|f| f.write)
            .ok_or_else(|| io_error(path, format!("no image writer for .{ext}")))?;
        let bytes = writer(image)?;
        crate::file::write_file_atomically(path, &bytes)
    }
}

/// The image search path (`RwImageSetPath` / `RwImageGetPath`): directories separated by `;`,
/// searched in order. An empty path searches the current directory.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ImagePath {
    dirs: Vec<PathBuf>,
}

impl ImagePath {
    /// `RwImageSetPath(path)`: splits at `;` (empty entries ignored).
    pub fn set(path: &str) -> ImagePath {
        ImagePath {
            dirs: path
                .split(';')
                .filter(|d| !d.is_empty())
                .map(PathBuf::from)
                .collect(),
        }
    }

    /// A path of the given directories.
    pub fn from_dirs(dirs: impl IntoIterator<Item = PathBuf>) -> ImagePath {
        ImagePath {
            dirs: dirs.into_iter().collect(),
        }
    }

    /// `RwImageGetPath`: the directories joined with `;`.
    pub fn get(&self) -> String {
        self.dirs
            .iter()
            .map(|d| d.to_string_lossy().into_owned())
            .collect::<Vec<_>>()
            .join(";")
    }

    /// The directories, in search order (the current directory when the path is empty).
    pub fn dirs(&self) -> Vec<PathBuf> {
        if self.dirs.is_empty() {
            vec![PathBuf::from(".")]
        } else {
            self.dirs.clone()
        }
    }
}

/// The entry of `entries` named `file` case-insensitively; an exact match wins, then the first
/// in sorted order.
fn match_name(entries: &[(OsString, String)], file: &str) -> Option<OsString> {
    if let Some((os, _)) = entries.iter().find(|(_, s)| s == file) {
        return Some(os.clone());
    }
    let lower = file.to_lowercase();
    entries
        .iter()
        .filter(|(_, s)| s.to_lowercase() == lower)
        .map(|(os, _)| os.clone())
        .min()
}

/// The file names of `dir` (readable, UTF-8 names only), or empty.
fn dir_entries(dir: &Path) -> Vec<(OsString, String)> {
    let Ok(rd) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    rd.filter_map(|e| e.ok())
        .filter_map(|e| {
            let os = e.file_name();
            let s = os.to_str()?.to_string();
            Some((os, s))
        })
        .collect()
}

/// The RenderWare image module state: registered formats and the search path, with the file
/// lookup of `RwTextureRead` (R-TX-5 steps 2–3) and `RwImageReadMaskedImage`.
#[derive(Debug, Clone, Default)]
pub struct ImageModule {
    /// Registered formats (`RwImageRegisterImageFormat`).
    pub formats: ImageFormats,
    /// Search path (`RwImageSetPath`).
    pub path: ImagePath,
}

impl ImageModule {
    /// The default formats with the search path `path` (`;`-separated).
    pub fn with_path(path: &str) -> ImageModule {
        ImageModule {
            formats: ImageFormats::default(),
            path: ImagePath::set(path),
        }
    }

    /// `RwImageSetPath`.
    pub fn set_path(&mut self, path: &str) {
        self.path = ImagePath::set(path);
    }

    /// `RwImageGetPath`.
    pub fn get_path(&self) -> String {
        self.path.get()
    }

    /// `RwImageRead(filename)`: an existing path is read as it is; otherwise the file name is
    /// looked up (case-insensitively) in each directory of the search path.
    pub fn read(&self, filename: &str) -> Result<Image> {
        let p = Path::new(filename);
        if p.is_file() {
            return self.formats.read(p);
        }
        let file = p
            .file_name()
            .and_then(|f| f.to_str())
            .ok_or_else(|| io_error(p, "no file name"))?;
        for dir in self.path.dirs() {
            let dir = dir.join(p.parent().unwrap_or(Path::new("")));
            if let Some(found) = match_name(&dir_entries(&dir), file) {
                return self.formats.read(&dir.join(found));
            }
        }
        Err(io_error(p, "not found on the image path"))
    }

    /// R-TX-5 step 2: for each directory of the search path, then each registered format with a
    /// reader, the file `<dir>/<name>.<ext>` matched case-insensitively; the first that decodes
    /// is returned with its path.
    pub fn find_file_image(&self, name: &str) -> Option<(PathBuf, Image)> {
        if name.is_empty() {
            return None;
        }
        for dir in self.path.dirs() {
            let entries = dir_entries(&dir);
            if entries.is_empty() {
                continue;
            }
            for f in self.formats.formats() {
                let Some(read) = f.read else { continue };
                let Some(found) = match_name(&entries, &format!("{name}.{}", f.extension)) else {
                    continue;
                };
                let path = dir.join(found);
                let Ok(bytes) = read_file(&path) else {
                    continue;
                };
                if let Ok(img) = read(&bytes) {
                    return Some((path, img));
                }
            }
        }
        None
    }

    /// R-TX-5 steps 2–3: the image for texture `name`; with a non-empty `mask`, the mask image
    /// is looked up the same way, turned into a mask (`RwImageMakeMask`) and applied
    /// (`RwImageApplyMask`). A mask that is missing or of another size leaves the image
    /// unmasked [DECISION].
    pub fn find_image(&self, name: &str, mask: &str) -> Option<(PathBuf, Image)> {
        let (path, mut img) = self.find_file_image(name)?;
        if !mask.is_empty() {
            if let Some((_, mut m)) = self.find_file_image(mask) {
                m.make_mask();
                let mut masked = img.clone();
                if masked.apply_mask(&m).is_ok() {
                    img = masked;
                }
            }
        }
        Some((path, img))
    }

    /// `RwImageReadMaskedImage(name, mask)`: reads both, `RwImageMakeMask` on the mask,
    /// `RwImageApplyMask` (R-RI-4). Errors when either is missing or the sizes differ.
    pub fn read_masked_image(&self, name: &str, mask: &str) -> Result<Image> {
        let not_found = |n: &str| {
            Error::new(
                0,
                ErrorKind::Io(format!("image {n:?} not found on the image path")),
            )
        };
        let (_, mut img) = self.find_file_image(name).ok_or_else(|| not_found(name))?;
        if !mask.is_empty() {
            let (_, mut m) = self.find_file_image(mask).ok_or_else(|| not_found(mask))?;
            m.make_mask();
            img.apply_mask(&m)?;
        }
        Ok(img)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rgba(w: u32, h: u32, px: &[[u8; 4]]) -> Image {
        Image::from_rgba(&RgbaImage {
            width: w,
            height: h,
            pixels: px.iter().flatten().copied().collect(),
        })
        .unwrap()
    }

    fn temp_dir(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("rwkit-image-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    /// R-RI-2: palette sizes and strides of RwImageAllocatePixels.
    #[test]
    fn r_ri_2_allocate() {
        let mut i = Image::create(3, 2, 4).unwrap();
        assert!(i.pixels.is_empty());
        i.allocate_pixels().unwrap();
        assert_eq!((i.stride, i.pixels.len()), (3, 6));
        assert_eq!(i.palette.as_ref().unwrap().len(), 16);
        let mut i = Image::create(3, 2, 8).unwrap();
        i.allocate_pixels().unwrap();
        assert_eq!(i.palette.as_ref().unwrap().len(), 256);
        let mut i = Image::create(3, 2, 32).unwrap();
        i.allocate_pixels().unwrap();
        assert_eq!((i.stride, i.pixels.len()), (12, 24));
        assert!(i.palette.is_none());
        assert!(Image::create(3, 2, 24).is_err());
        assert!(Image::create(1 << 20, 1 << 20, 32).is_err());
    }

    /// R-RI-4: MakeMask sets alpha = max(R, G, B); ApplyMask copies alpha; sizes must match.
    #[test]
    fn r_ri_4_mask() {
        let mut m = rgba(2, 1, &[[10, 200, 30, 255], [0, 0, 7, 0]]);
        m.make_mask();
        assert_eq!(m.pixels, [10, 200, 30, 200, 0, 0, 7, 7]);
        let mut img = rgba(2, 1, &[[1, 2, 3, 255], [4, 5, 6, 255]]);
        img.apply_mask(&m).unwrap();
        assert_eq!(img.pixels, [1, 2, 3, 200, 4, 5, 6, 7]);
        let small = rgba(1, 1, &[[0, 0, 0, 0]]);
        assert!(img.apply_mask(&small).is_err());
        // Palettised image: converted to 32-bit; palettised mask: palette made into a mask.
        let mut p = Image::create(2, 1, 8).unwrap();
        p.allocate_pixels().unwrap();
        p.palette.as_mut().unwrap()[1] = Rgba::new(9, 9, 9, 255);
        p.pixels[1] = 1;
        let mut pm = p.clone();
        pm.make_mask();
        assert_eq!(pm.palette.as_ref().unwrap()[1], Rgba::new(9, 9, 9, 9));
        p.apply_mask(&pm).unwrap();
        assert_eq!(p.depth, 32);
        assert_eq!(p.pixels, [0, 0, 0, 0, 9, 9, 9, 9]);
    }

    /// R-RI-1: the default registry is png, bmp, tga (case-insensitive lookup); registering an
    /// extension again replaces it in place.
    #[test]
    fn r_ri_1_registry() {
        let mut f = ImageFormats::default();
        let exts: Vec<_> = f.formats().iter().map(|f| f.extension.as_str()).collect();
        assert_eq!(exts, ["png", "bmp", "tga"]);
        assert!(f.find("PNG").is_some());
        assert!(f.find(".Tga").is_some());
        assert!(f.find("jpg").is_none());
        f.register("BMP", None, None);
        assert_eq!(f.formats().len(), 3);
        assert!(f.find("bmp").unwrap().read.is_none());
    }

    /// RwImageWrite / RwImageRead round trip through each format, written via a temp file.
    #[test]
    fn r_ri_1_write_read_round_trip() {
        let dir = temp_dir("rt");
        let img = rgba(
            2,
            2,
            &[[1, 2, 3, 4], [5, 6, 7, 255], [8, 9, 10, 128], [0, 0, 0, 0]],
        );
        for ext in ["png", "tga", "bmp"] {
            let p = dir.join(format!("t.{ext}"));
            img.write(&p).unwrap();
            let back = Image::read(&p).unwrap();
            assert_eq!(back.depth, 32);
            assert_eq!(back.pixels, img.pixels, "{ext}");
        }
        let opaque = rgba(1, 1, &[[1, 2, 3, 255]]);
        opaque.write(dir.join("o.png")).unwrap();
        assert_eq!(
            Image::read(dir.join("o.png")).unwrap().pixels,
            [1, 2, 3, 255]
        );
        let left: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.contains(".tmp"))
            .collect();
        assert!(left.is_empty(), "{left:?}");
        assert!(Image::read(dir.join("missing.png")).is_err());
        assert!(img.write(dir.join("x.jpg")).is_err());
        std::fs::write(dir.join("bad.png"), b"not a png").unwrap();
        assert!(Image::read(dir.join("bad.png")).is_err());
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// R-TX-5 (2)-(3): path order, format order, case-insensitive names, masks.
    #[test]
    fn r_tx_5_search_order() {
        let a = temp_dir("a");
        let b = temp_dir("b");
        rgba(1, 1, &[[1, 1, 1, 255]])
            .write(b.join("Tex.PNG"))
            .unwrap();
        rgba(1, 1, &[[2, 2, 2, 255]])
            .write(a.join("tex.bmp"))
            .unwrap();
        rgba(1, 1, &[[0, 80, 0, 255]])
            .write(b.join("TEXM.tga"))
            .unwrap();
        let m = ImageModule::with_path(&format!("{};{}", a.display(), b.display()));
        assert_eq!(m.get_path(), format!("{};{}", a.display(), b.display()));
        // Directory a comes first even though png is registered before bmp.
        let (p, img) = m.find_image("TEX", "").unwrap();
        assert_eq!(p, a.join("tex.bmp"));
        assert_eq!(img.pixels, [2, 2, 2, 255]);
        let (_, img) = m.find_image("tex", "texm").unwrap();
        assert_eq!(img.pixels, [2, 2, 2, 80]);
        assert!(m.find_image("nothing", "").is_none());
        let (_, img) = m.find_image("tex", "nomask").unwrap();
        assert_eq!(img.pixels, [2, 2, 2, 255]);
        assert!(m.read_masked_image("tex", "nomask").is_err());
        assert_eq!(
            m.read_masked_image("tex", "TexM").unwrap().pixels,
            [2, 2, 2, 80]
        );
        assert_eq!(m.read("TEX.png").unwrap().pixels, [1, 1, 1, 255]);
        let m2 = ImageModule::with_path(&b.display().to_string());
        assert_eq!(m2.find_image("tex", "").unwrap().0, b.join("Tex.PNG"));
        let _ = std::fs::remove_dir_all(&a);
        let _ = std::fs::remove_dir_all(&b);
    }
}
