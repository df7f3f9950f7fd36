//! Textures at run time (User Guide Volume I, §6.5): textures with rasters, the runtime
//! texture dictionary (`RwTexDictionaryAddTexture`, `…FindNamedTexture`,
//! `…SetCurrent/GetCurrent`) and `RwTextureRead`, which looks a texture up in the current
//! dictionary and otherwise loads it from an image file found along the image path (R-TX-5).

use std::sync::Arc;

use crate::image::ImageModule;
use crate::raster::Raster;
use crate::texture::Texture;
use crate::txd::TexDictionary;

/// `RwTexture` with its raster: what `RwTextureRead` returns. Shared with `Arc`; the strong
/// count is RenderWare's reference count (`RwTextureAddRef` = `Arc::clone`,
/// `RwTextureDestroy` = dropping a reference).
#[derive(Debug, Clone)]
pub struct LoadedTexture {
    /// `RwTextureGetName`.
    pub name: String,
    /// `RwTextureGetMaskName`.
    pub mask: String,
    /// The filter/addressing word (as in the texture chunk).
    pub filter_addressing: u32,
    /// `RwTextureGetRaster`.
    pub raster: Raster,
}

/// `rwTEXTUREBASENAMELENGTH`: names are compared over this many bytes.
const NAME_LENGTH: usize = 32;

/// Whether two texture names match: case-insensitive over the first 31 bytes (the fixed
/// 32-byte buffer with its NUL).
pub fn names_match(a: &str, b: &str) -> bool {
    let a = &a.as_bytes()[..a.len().min(NAME_LENGTH - 1)];
    let b = &b.as_bytes()[..b.len().min(NAME_LENGTH - 1)];
    a.eq_ignore_ascii_case(b)
}

/// `RwTexDictionary` at run time: textures in insertion order.
#[derive(Debug, Clone, Default)]
pub struct TextureDictionary {
    textures: Vec<Arc<LoadedTexture>>,
}

impl TextureDictionary {
    /// `RwTexDictionaryCreate`.
    pub fn new() -> Self {
        TextureDictionary::default()
    }

    /// Decodes every native texture of a dictionary chunk (`RwTexDictionaryStreamRead`'s
    /// rasters). Textures whose pixels cannot be decoded (other platforms, cube maps) are
    /// skipped and their names returned.
    pub fn from_stream(d: &TexDictionary) -> (TextureDictionary, Vec<String>) {
        let mut out = TextureDictionary::new();
        let mut skipped = Vec::new();
        for t in &d.textures {
            match Raster::from_native(&t.native) {
                Ok(raster) => out.add_texture(Arc::new(LoadedTexture {
                    name: t.native.name(),
                    mask: t.native.mask(),
                    filter_addressing: t.native.d3d().map_or(0, |d| d.filter_addressing),
                    raster,
                })),
                Err(_) => skipped.push(t.native.name()),
            }
        }
        (out, skipped)
    }

    /// `RwTexDictionaryAddTexture`.
    pub fn add_texture(&mut self, t: Arc<LoadedTexture>) {
        self.textures.push(t);
    }

    /// `RwTexDictionaryRemoveTexture`: by identity; returns whether it was there.
    pub fn remove_texture(&mut self, t: &Arc<LoadedTexture>) -> bool {
        let before = self.textures.len();
        self.textures.retain(|x| !Arc::ptr_eq(x, t));
        before != self.textures.len()
    }

    /// `RwTexDictionaryFindNamedTexture`: case-insensitive over 32 bytes.
    pub fn find_named_texture(&self, name: &str) -> Option<&Arc<LoadedTexture>> {
        self.textures.iter().find(|t| names_match(&t.name, name))
    }

    /// `RwTexDictionaryForAllTextures`.
    pub fn textures(&self) -> &[Arc<LoadedTexture>] {
        &self.textures
    }
}

/// The state `RwTextureRead` uses: the current dictionary (`RwTexDictionarySetCurrent`), the
/// image module (formats and `RwImageSetPath`) and the mipmapping switches
/// (`RwTextureSetMipmapping`, `RwTextureSetAutoMipmapping`).
#[derive(Debug, Default)]
pub struct TextureReader {
    /// `RwTexDictionaryGetCurrent`; `None` disables dictionary lookup.
    pub current: Option<TextureDictionary>,
    /// Image formats and search path.
    pub images: ImageModule,
    /// `RwTextureGetMipmapping`.
    pub mipmapping: bool,
    /// `RwTextureGetAutoMipmapping`.
    pub auto_mipmapping: bool,
}

impl TextureReader {
    /// A reader searching the `;`-separated image `path`, with a new empty current
    /// dictionary.
    pub fn with_path(path: &str) -> Self {
        TextureReader {
            current: Some(TextureDictionary::new()),
            images: ImageModule::with_path(path),
            mipmapping: false,
            auto_mipmapping: false,
        }
    }

    /// `RwTextureRead(name, mask)` (R-TX-5): the current dictionary's texture (another
    /// reference to it), else the image `<dir>/<name>.<ext>` found along the path (names
    /// matched case-insensitively) with its mask applied, made into a raster (with
    /// generated mipmaps when both switches are on) and added to the current dictionary.
    /// `None` when nothing is found.
    pub fn read(&mut self, name: &str, mask: &str) -> Option<Arc<LoadedTexture>> {
        if let Some(t) = self
            .current
            .as_ref()
            .and_then(|d| d.find_named_texture(name))
        {
            return Some(Arc::clone(t));
        }
        let (_, image) = self.images.find_image(name, mask)?;
        let mut raster = Raster::from_image(&image).ok()?;
        if self.mipmapping && self.auto_mipmapping {
            raster.generate_mipmaps().ok()?;
        }
        let t = Arc::new(LoadedTexture {
            name: name.to_string(),
            mask: mask.to_string(),
            filter_addressing: 0x1102,
            raster,
        });
        if let Some(d) = self.current.as_mut() {
            d.add_texture(Arc::clone(&t));
        }
        Some(t)
    }

    /// Resolves a material's texture chunk: `RwTextureRead` with its names, the mip
    /// switches following its filter mode and user-mipmap flag (R-TX-2). A texture that is
    /// not found stays unresolved; the chunk keeps its names and word (R-MA-2).
    pub fn resolve(&mut self, t: &Texture) -> Option<Arc<LoadedTexture>> {
        let saved = (self.mipmapping, self.auto_mipmapping);
        self.mipmapping = t.wants_mipmaps();
        self.auto_mipmapping = t.wants_auto_mipmaps();
        let r = self.read(&t.name.text(), &t.mask.text());
        (self.mipmapping, self.auto_mipmapping) = saved;
        r
    }
}
