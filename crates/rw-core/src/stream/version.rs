//! The library ID stamp of a chunk header and its version and build numbers (L-2, R-ST-3).

use std::fmt;

/// The third word of a chunk header, kept raw per chunk (R-ST-10): it encodes the library
/// version and build that wrote the chunk (`RwStreamReadChunkHeaderInfo`'s `version` and
/// `buildNum`).
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct LibraryId(pub u32);

impl LibraryId {
    /// rwkit's stamp for newly created top-level chunks: 3.7.0.2, build 0xFFFF (0x1C02FFFF).
    pub const DEFAULT: LibraryId = LibraryId(0x1C02_FFFF);

    /// Packs a version (e.g. `0x37002`) and build into a stamp; versions up to 3.1.0.0 use the
    /// old form (`version >> 8`, no build).
    pub fn pack(version: u32, build: u16) -> LibraryId {
        if version <= 0x31000 {
            LibraryId(version >> 8)
        } else {
            LibraryId(
                (((version.wrapping_sub(0x30000)) & 0x3FF00) << 14)
                    | ((version & 0x3F) << 16)
                    | u32::from(build),
            )
        }
    }

    /// Whether the stamp uses the packed (3.1 and later) form: any of the top 16 bits set.
    pub fn is_new_form(self) -> bool {
        self.0 & 0xFFFF_0000 != 0
    }

    /// The unpacked library version, e.g. `0x37002` for 3.7.0.2.
    pub fn version(self) -> u32 {
        let id = self.0;
        if self.is_new_form() {
            (((id >> 14) & 0x3FF00) + 0x30000) | ((id >> 16) & 0x3F)
        } else {
            id << 8
        }
    }

    /// The build number (0 for old-form stamps; 0xFFFF means an unofficial build).
    pub fn build(self) -> u16 {
        if self.is_new_form() {
            (self.0 & 0xFFFF) as u16
        } else {
            0
        }
    }
}

impl Default for LibraryId {
    fn default() -> Self {
        LibraryId::DEFAULT
    }
}

/// Formats a version number `0x37002` as `3.7.0.2`.
pub fn version_string(version: u32) -> String {
    format!(
        "{}.{}.{}.{}",
        (version >> 16) & 0xF,
        (version >> 12) & 0xF,
        (version >> 8) & 0xF,
        version & 0xFF
    )
}

impl fmt::Debug for LibraryId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "LibraryId(0x{:08X} = {} build 0x{:X})",
            self.0,
            version_string(self.version()),
            self.build()
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// AT-1 (R-ST-3): stamps unpack and pack exactly.
    #[test]
    fn at_1_stamps() {
        let cases: [(u32, u32, u16); 9] = [
            (0x1C02FFFF, 0x37002, 0xFFFF),
            (0x1C02000A, 0x37002, 10),
            (0x1C020001, 0x37002, 1),
            (0x1803FFFF, 0x36003, 0xFFFF),
            (0x0C02FFFF, 0x33002, 0xFFFF),
            (0x1003FFFF, 0x34003, 0xFFFF),
            (0x0401FFFF, 0x31001, 0xFFFF),
            (0x00000304, 0x30400, 0),
            (0x00000310, 0x31000, 0),
        ];
        for (id, version, build) in cases {
            let l = LibraryId(id);
            assert_eq!(l.version(), version, "version of {id:#x}");
            assert_eq!(l.build(), build, "build of {id:#x}");
        }
        assert_eq!(LibraryId::pack(0x37002, 0xFFFF), LibraryId(0x1C02FFFF));
        assert_eq!(LibraryId::pack(0x30400, 0), LibraryId(0x304));
        assert_eq!(LibraryId::pack(0x36003, 0xFFFF), LibraryId(0x1803FFFF));
        assert_eq!(version_string(0x37002), "3.7.0.2");
    }
}
