//! RwTexture (User Guide Volume I, ch. 6): the texture chunk (0x06, L-12) that materials
//! carry — name, mask, filter mode and addressing — and its stream codec
//! (`RwTextureStreamRead`, `RwTextureStreamWrite`, `RwTextureStreamGetSize`).

use crate::engine::Engine;
use crate::error::Result;
use crate::plugin::Extension;
use crate::stream::ids::{EXTENSION, STRING, TEXTURE};
use crate::stream::{ChunkRef, ContainerReader, LibraryId, Meta, ReadCtx, RwString, Writer};

/// `RwTextureFilterMode`.
pub mod filter {
    /// `rwFILTERNAFILTERMODE`.
    pub const NA: u8 = 0;
    /// `rwFILTERNEAREST`.
    pub const NEAREST: u8 = 1;
    /// `rwFILTERLINEAR`.
    pub const LINEAR: u8 = 2;
    /// `rwFILTERMIPNEAREST`.
    pub const MIP_NEAREST: u8 = 3;
    /// `rwFILTERMIPLINEAR`.
    pub const MIP_LINEAR: u8 = 4;
    /// `rwFILTERLINEARMIPNEAREST`.
    pub const LINEAR_MIP_NEAREST: u8 = 5;
    /// `rwFILTERLINEARMIPLINEAR`.
    pub const LINEAR_MIP_LINEAR: u8 = 6;
}

/// `RwTextureAddressMode`.
pub mod address {
    /// `rwTEXTUREADDRESSNATEXTUREADDRESS`.
    pub const NA: u8 = 0;
    /// `rwTEXTUREADDRESSWRAP`.
    pub const WRAP: u8 = 1;
    /// `rwTEXTUREADDRESSMIRROR`.
    pub const MIRROR: u8 = 2;
    /// `rwTEXTUREADDRESSCLAMP`.
    pub const CLAMP: u8 = 3;
    /// `rwTEXTUREADDRESSBORDER`.
    pub const BORDER: u8 = 4;
}

/// `rwTEXTURESTREAMFLAGSUSERMIPMAPS`: the texture's mipmaps were supplied by the user.
pub const STREAM_FLAG_USER_MIPMAPS: u8 = 0x01;

/// `RwTexture` as streamed: names and modes (the raster is not streamed, VolI §6.5.8).
#[derive(Debug, Clone)]
pub struct Texture {
    /// Stamps, unexpected children, struct tail.
    pub meta: Meta,
    /// The raw filter/addressing word (R-TX-1), written back unchanged.
    pub filter_addressing: u32,
    /// `RwTextureGetName`.
    pub name: RwString,
    /// `RwTextureGetMaskName`.
    pub mask: RwString,
    /// Plugin data.
    pub extension: Extension,
}

crate::impl_has_extension!(Texture);

impl Texture {
    /// `RwTextureCreate` with a name: filter NEAREST, addressing WRAP/WRAP, empty mask.
    pub fn new(name: &str, library_id: LibraryId) -> Self {
        Texture {
            meta: Meta::new(library_id),
            filter_addressing: u32::from(filter::NEAREST)
                | u32::from(address::WRAP) << 8
                | u32::from(address::WRAP) << 12,
            name: RwString::new(name, library_id),
            mask: RwString::new("", library_id),
            extension: Extension::new(library_id),
        }
    }

    /// `RwTextureGetFilterMode`.
    pub fn filter_mode(&self) -> u8 {
        (self.filter_addressing & 0xFF) as u8
    }

    /// `RwTextureSetFilterMode`.
    pub fn set_filter_mode(&mut self, mode: u8) {
        self.filter_addressing = (self.filter_addressing & !0xFF) | u32::from(mode);
    }

    /// `RwTextureGetAddressingU`.
    pub fn address_u(&self) -> u8 {
        ((self.filter_addressing >> 8) & 0xF) as u8
    }

    /// `RwTextureGetAddressingV`; old files store 0 and mean U's mode (R-TX-1).
    pub fn address_v(&self) -> u8 {
        match ((self.filter_addressing >> 12) & 0xF) as u8 {
            0 => self.address_u(),
            v => v,
        }
    }

    /// `RwTextureGetAddressing`: the common mode, or NA when U and V differ (R-TX-4).
    pub fn addressing(&self) -> u8 {
        if self.address_u() == self.address_v() {
            self.address_u()
        } else {
            address::NA
        }
    }

    /// `RwTextureSetAddressingU`.
    pub fn set_address_u(&mut self, mode: u8) {
        self.filter_addressing = (self.filter_addressing & !0xF00) | (u32::from(mode & 0xF) << 8);
    }

    /// `RwTextureSetAddressingV`.
    pub fn set_address_v(&mut self, mode: u8) {
        self.filter_addressing = (self.filter_addressing & !0xF000) | (u32::from(mode & 0xF) << 12);
    }

    /// `RwTextureSetAddressing`: both directions.
    pub fn set_addressing(&mut self, mode: u8) {
        self.set_address_u(mode);
        self.set_address_v(mode);
    }

    /// Bits 16–23 of the word: `rwTEXTURESTREAMFLAGS…`.
    pub fn stream_flags(&self) -> u8 {
        ((self.filter_addressing >> 16) & 0xFF) as u8
    }

    /// Whether reading this texture turns mipmapping on (a mip filter, R-TX-2).
    pub fn wants_mipmaps(&self) -> bool {
        (filter::MIP_NEAREST..=filter::LINEAR_MIP_LINEAR).contains(&self.filter_mode())
    }

    /// Whether mipmaps are generated automatically on read: a mip filter without the
    /// user-mipmaps flag (R-TX-2).
    pub fn wants_auto_mipmaps(&self) -> bool {
        self.wants_mipmaps() && self.stream_flags() & STREAM_FLAG_USER_MIPMAPS == 0
    }

    /// `RwTextureStreamRead`.
    pub fn read(c: &ChunkRef<'_>, ctx: &mut ReadCtx<'_>) -> Result<Texture> {
        let mut cr = ContainerReader::new(c);
        let s = cr.find_struct()?;
        let mut r = s.reader();
        let filter_addressing = ctx.scope("struct", |_| r.u32())?;
        let struct_tail = ctx.struct_tail(&mut r);
        let name = RwString::from_chunk(&cr.find(STRING, "name")?);
        let mask = RwString::from_chunk(&cr.find(STRING, "mask")?);
        if name.bytes().len() >= 32 {
            ctx.diag(
                c.offset,
                format!("texture name of {} bytes kept whole", name.bytes().len()),
            );
        }
        let ext = cr.find(EXTENSION, "extension")?;
        let mut t = Texture {
            meta: Meta::read(c, &s, struct_tail),
            filter_addressing,
            name,
            mask,
            extension: Extension::default(),
        };
        let engine = ctx.engine;
        ctx.scope("extension", |ctx| {
            engine.texture.read_extension(&ext, &mut t, ctx)
        })?;
        t.meta.layout = cr.finish(ctx)?;
        Ok(t)
    }

    /// `RwTextureStreamWrite`.
    pub fn write(&self, engine: &Engine, w: &mut Writer) -> Result<()> {
        let mut c = w.container(TEXTURE, self.meta.library_id, &self.meta.layout);
        c.child(w);
        let m = w.begin(crate::stream::ids::STRUCT, self.meta.struct_id);
        w.u32(self.filter_addressing);
        w.bytes(&self.meta.struct_tail);
        w.end(m);
        c.child(w);
        self.name.write(w);
        c.child(w);
        self.mask.write(w);
        c.child(w);
        engine.texture.write_extension(self, w)?;
        c.finish(w);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// AT-24 (R-TX-1/2/4): the filter/addressing word.
    #[test]
    fn at_24_filter_addressing_word() {
        let mut t = Texture::new("t", LibraryId::DEFAULT);
        t.filter_addressing = 0x0001_1102;
        assert_eq!(t.filter_mode(), filter::LINEAR);
        assert_eq!(
            (t.address_u(), t.address_v()),
            (address::WRAP, address::WRAP)
        );
        assert_eq!(t.stream_flags() & STREAM_FLAG_USER_MIPMAPS, 1);
        assert!(!t.wants_mipmaps());
        t.filter_addressing = 0x0000_1106;
        assert_eq!(t.filter_mode(), filter::LINEAR_MIP_LINEAR);
        assert!(t.wants_auto_mipmaps());
        t.filter_addressing = 0x0000_0106;
        assert_eq!(t.address_v(), address::WRAP);
        assert_eq!(t.filter_addressing, 0x106, "the raw word is kept");
        t.set_address_u(address::WRAP);
        t.set_address_v(address::CLAMP);
        assert_eq!(t.addressing(), address::NA);
    }
}
