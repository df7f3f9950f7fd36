//! RwTexDictionary (User Guide Volume I, §6.5.4): the texture dictionary chunk (0x16, L-18)
//! holding platform native textures (0x15) (`RwTexDictionaryStreamRead/Write/GetSize`).

use crate::engine::Engine;
use crate::error::{Error, Result, ResultExt};
use crate::native::NativeTexture;
use crate::plugin::Extension;
use crate::stream::ids::{EXTENSION, STRUCT, TEXTURE_NATIVE, TEX_DICTIONARY};
use crate::stream::{ChunkRef, ContainerReader, LibraryId, Meta, ReadCtx, Reader, Writer};

/// A native texture chunk (0x15): the platform payload of its Struct and its plugin data.
#[derive(Debug, Clone)]
pub struct NativeTextureChunk {
    /// Stamps, unexpected children.
    pub meta: Meta,
    /// The Struct payload: D3D8/D3D9 decoded (L-19, L-20), other platforms raw.
    pub native: NativeTexture,
    /// Plugin data.
    pub extension: Extension,
}

crate::impl_has_extension!(NativeTextureChunk, TexDictionary);

impl NativeTextureChunk {
    /// A native texture chunk holding `native`, with no plugin data.
    pub fn new(native: NativeTexture, library_id: LibraryId) -> Self {
        NativeTextureChunk {
            meta: Meta::new(library_id),
            native,
            extension: Extension::new(library_id),
        }
    }

    /// The platform ID: the first word of the payload (8 D3D8, 9 D3D9, …).
    pub fn platform(&self) -> u32 {
        self.native.platform
    }

    /// `RwTextureGetName`.
    pub fn name(&self) -> String {
        self.native.name()
    }

    /// `RwTextureStreamRead` for a native texture.
    pub fn read(c: &ChunkRef<'_>, ctx: &mut ReadCtx<'_>) -> Result<NativeTextureChunk> {
        let mut cr = ContainerReader::new(c);
        let s = cr.find_struct()?;
        let native = ctx.scope("struct", |ctx| {
            let (native, notes) = NativeTexture::parse(s.payload, s.payload_offset)?;
            for (offset, msg) in notes {
                ctx.diag(offset, msg);
            }
            Ok(native)
        })?;
        let mut t = NativeTextureChunk {
            meta: Meta::read(c, &s, Vec::new()),
            native,
            extension: Extension::default(),
        };
        let ext = cr.find(EXTENSION, "extension")?;
        let engine = ctx.engine;
        ctx.scope("extension", |ctx| {
            engine.texture_native.read_extension(&ext, &mut t, ctx)
        })?;
        t.meta.layout = cr.finish(ctx)?;
        Ok(t)
    }

    /// `RwTextureStreamWrite` for a native texture.
    pub fn write(&self, engine: &Engine, w: &mut Writer) -> Result<()> {
        let mut c = w.container(TEXTURE_NATIVE, self.meta.library_id, &self.meta.layout);
        c.child(w);
        let mut payload = Vec::with_capacity(self.native.size());
        self.native.write(&mut payload);
        w.leaf(STRUCT, self.meta.struct_id, &payload);
        c.child(w);
        engine.texture_native.write_extension(self, w)?;
        c.finish(w);
        Ok(())
    }
}

/// `RwTexDictionary`.
#[derive(Debug, Clone)]
pub struct TexDictionary {
    /// Stamps, unexpected children, struct tail.
    pub meta: Meta,
    /// The device ID word (1 D3D8, 2 D3D9, …), raw.
    pub device_id: u16,
    /// `RwTexDictionaryForAllTextures`, in stored order (R-TD-10).
    pub textures: Vec<NativeTextureChunk>,
    /// Plugin data.
    pub extension: Extension,
}

impl TexDictionary {
    /// `RwTexDictionaryCreate`.
    pub fn new(device_id: u16, library_id: LibraryId) -> Self {
        TexDictionary {
            meta: Meta::new(library_id),
            device_id,
            textures: Vec::new(),
            extension: Extension::new(library_id),
        }
    }

    /// `RwTexDictionaryStreamRead`.
    pub fn read(c: &ChunkRef<'_>, ctx: &mut ReadCtx<'_>) -> Result<TexDictionary> {
        let mut cr = ContainerReader::new(c);
        let s = cr.find_struct()?;
        let (n, device_id, struct_tail) = ctx.scope("struct", |ctx| {
            let mut r = s.reader();
            let n = r.u16()?;
            let device = r.u16()?;
            let body = Reader::new(c.payload, c.payload_offset);
            let n = body.check_count("textures", n.into(), 36)?;
            Ok((n, device, ctx.struct_tail(&mut r)))
        })?;
        let mut textures = Vec::with_capacity(n);
        for i in 0..n {
            let t = cr
                .find(TEXTURE_NATIVE, "texture native")
                .within_with(|| format!("[{i}]"))?;
            textures.push(ctx.scope(format!("texture native[{i}]"), |ctx| {
                NativeTextureChunk::read(&t, ctx)
            })?);
        }
        let ext = cr.find(EXTENSION, "extension")?;
        let mut d = TexDictionary {
            meta: Meta::read(c, &s, struct_tail),
            device_id,
            textures,
            extension: Extension::default(),
        };
        let engine = ctx.engine;
        ctx.scope("extension", |ctx| {
            engine.tex_dictionary.read_extension(&ext, &mut d, ctx)
        })?;
        d.meta.layout = cr.finish(ctx)?;
        Ok(d)
    }

    /// `RwTexDictionaryStreamWrite`.
    pub fn write(&self, engine: &Engine, w: &mut Writer) -> Result<()> {
        if self.textures.len() > usize::from(u16::MAX) {
            return Err(Error::usage(
                "a texture dictionary holds at most 65535 textures",
            ));
        }
        let mut c = w.container(TEX_DICTIONARY, self.meta.library_id, &self.meta.layout);
        c.child(w);
        let m = w.begin(STRUCT, self.meta.struct_id);
        w.u16(self.textures.len() as u16);
        w.u16(self.device_id);
        w.bytes(&self.meta.struct_tail);
        w.end(m);
        for t in &self.textures {
            c.child(w);
            t.write(engine, w)?;
        }
        c.child(w);
        engine.tex_dictionary.write_extension(self, w)?;
        c.finish(w);
        Ok(())
    }
}
