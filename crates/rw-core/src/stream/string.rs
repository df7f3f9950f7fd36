//! String chunks (0x02, L-3, R-ST-7): `_rwStringStreamFindAndRead`, `_rwStringStreamWrite`,
//! `_rwStringStreamGetSize`.

use super::ids::STRING;
use super::{ChunkRef, LibraryId, Writer};

/// The contents of a String chunk: the text up to the first NUL, with the exact payload kept
/// so an unchanged string is written back byte for byte (padding included).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct RwString {
    /// The chunk's stamp.
    pub library_id: LibraryId,
    raw: Vec<u8>,
}

impl RwString {
    /// A string read from a String chunk.
    pub fn from_chunk(c: &ChunkRef<'_>) -> Self {
        RwString {
            library_id: c.library_id,
            raw: c.payload.to_vec(),
        }
    }

    /// A new string in RenderWare's form: text, NUL, zero padding to a multiple of 4
    /// (`size = (strlen + 4) & ~3`).
    pub fn new(text: &str, library_id: LibraryId) -> Self {
        let mut s = RwString {
            library_id,
            raw: Vec::new(),
        };
        s.set(text);
        s
    }

    /// The text bytes (up to the first NUL, or the whole payload if there is none).
    pub fn bytes(&self) -> &[u8] {
        let end = self
            .raw
            .iter()
            .position(|&b| b == 0)
            .unwrap_or(self.raw.len());
        &self.raw[..end]
    }

    /// The text, with bytes beyond ASCII read as Latin-1.
    pub fn text(&self) -> String {
        self.bytes().iter().map(|&b| b as char).collect()
    }

    /// Replaces the text; the payload is rewritten in RenderWare's form unless the text is
    /// unchanged.
    pub fn set(&mut self, text: &str) {
        let bytes: Vec<u8> = text
            .chars()
            .map(|c| if (c as u32) < 256 { c as u8 } else { b'?' })
            .collect();
        if bytes == self.bytes() && !self.raw.is_empty() {
            return;
        }
        let size = (bytes.len() + 4) & !3;
        let mut raw = bytes;
        raw.resize(size, 0);
        self.raw = raw;
    }

    /// The exact payload.
    pub fn raw(&self) -> &[u8] {
        &self.raw
    }

    /// Writes the String chunk.
    pub fn write(&self, w: &mut Writer) {
        w.leaf(STRING, self.library_id, &self.raw);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stream::Reader;

    /// AT-26 (R-ST-7): string payloads are read up to the NUL, kept when unchanged, and
    /// rewritten in RenderWare's padded form when changed.
    #[test]
    fn at_26_strings() {
        let mut w = Writer::new();
        w.leaf(
            STRING,
            LibraryId::DEFAULT,
            &[0x61, 0x62, 0x63, 0, 0x58, 0x59, 0x5A, 0],
        );
        let bytes = w.into_bytes();
        let c = Reader::new(&bytes, 0).chunk().unwrap();
        let mut s = RwString::from_chunk(&c);
        assert_eq!(s.text(), "abc");
        s.set("abc");
        assert_eq!(s.raw(), &[0x61, 0x62, 0x63, 0, 0x58, 0x59, 0x5A, 0]);
        s.set("abcd");
        assert_eq!(s.raw(), &[0x61, 0x62, 0x63, 0x64, 0, 0, 0, 0]);
        let long = "a".repeat(31);
        assert_eq!(RwString::new(&long, LibraryId::DEFAULT).raw().len(), 32);
        assert_eq!(RwString::new("", LibraryId::DEFAULT).raw(), &[0, 0, 0, 0]);
    }
}
