//! Chunk and plugin IDs (`MAKECHUNKID(vendor, id)`) and their names.

/// `rwID_NAOBJECT`: never a real chunk; a header of type 0 means "no object" or zero padding.
pub const NA_OBJECT: u32 = 0x00;
/// `rwID_STRUCT`.
pub const STRUCT: u32 = 0x01;
/// `rwID_STRING`.
pub const STRING: u32 = 0x02;
/// `rwID_EXTENSION`.
pub const EXTENSION: u32 = 0x03;
/// `rwID_CAMERA`.
pub const CAMERA: u32 = 0x05;
/// `rwID_TEXTURE`.
pub const TEXTURE: u32 = 0x06;
/// `rwID_MATERIAL`.
pub const MATERIAL: u32 = 0x07;
/// `rwID_MATLIST`.
pub const MATLIST: u32 = 0x08;
/// `rwID_ATOMICSECT`.
pub const ATOMIC_SECTOR: u32 = 0x09;
/// `rwID_PLANESECT`.
pub const PLANE_SECTOR: u32 = 0x0A;
/// `rwID_WORLD`.
pub const WORLD: u32 = 0x0B;
/// `rwID_SPLINE`.
pub const SPLINE: u32 = 0x0C;
/// `rwID_MATRIX`.
pub const MATRIX: u32 = 0x0D;
/// `rwID_FRAMELIST`.
pub const FRAMELIST: u32 = 0x0E;
/// `rwID_GEOMETRY`.
pub const GEOMETRY: u32 = 0x0F;
/// `rwID_CLUMP`.
pub const CLUMP: u32 = 0x10;
/// `rwID_LIGHT`.
pub const LIGHT: u32 = 0x12;
/// `rwID_UNICODESTRING`.
pub const UNICODE_STRING: u32 = 0x13;
/// `rwID_ATOMIC`.
pub const ATOMIC: u32 = 0x14;
/// `rwID_TEXTURENATIVE`.
pub const TEXTURE_NATIVE: u32 = 0x15;
/// `rwID_TEXDICTIONARY`.
pub const TEX_DICTIONARY: u32 = 0x16;
/// `rwID_IMAGE`.
pub const IMAGE: u32 = 0x18;
/// `rwID_GEOMETRYLIST`.
pub const GEOMETRY_LIST: u32 = 0x1A;
/// `rwID_ANIMANIMATION` (RtAnim).
pub const ANIM_ANIMATION: u32 = 0x1B;
/// `rwID_DMORPHANIMATION`.
pub const DMORPH_ANIMATION: u32 = 0x1E;
/// `rwID_RIGHTTORENDER`.
pub const RIGHT_TO_RENDER: u32 = 0x1F;
/// `rwID_PITEXDICTIONARY`.
pub const PI_TEX_DICTIONARY: u32 = 0x23;
/// `rwID_TOC`.
pub const TOC: u32 = 0x24;
/// `rwID_CHUNKGROUPSTART`.
pub const CHUNK_GROUP_START: u32 = 0x29;
/// `rwID_CHUNKGROUPEND`.
pub const CHUNK_GROUP_END: u32 = 0x2A;
/// `rwID_UVANIMDICT`.
pub const UV_ANIM_DICT: u32 = 0x2B;

/// `rwID_BINMESHPLUGIN`.
pub const BIN_MESH: u32 = 0x50E;
/// `rwID_NATIVEDATAPLUGIN`.
pub const NATIVE_DATA: u32 = 0x510;

/// Whether a chunk type is a container (its payload is a sequence of child chunks) in the
/// core's chunk set (§1.1); every other type is a leaf to the generic walker.
pub fn is_container(type_id: u32) -> bool {
    matches!(
        type_id,
        EXTENSION
            | CAMERA
            | TEXTURE
            | MATERIAL
            | MATLIST
            | ATOMIC_SECTOR
            | PLANE_SECTOR
            | WORLD
            | MATRIX
            | FRAMELIST
            | GEOMETRY
            | CLUMP
            | LIGHT
            | ATOMIC
            | TEXTURE_NATIVE
            | TEX_DICTIONARY
            | GEOMETRY_LIST
            | UV_ANIM_DICT
    )
}

/// The name of a chunk or plugin ID, for `rwkit info` (`None` if unknown).
pub fn chunk_name(type_id: u32) -> Option<&'static str> {
    Some(match type_id {
        NA_OBJECT => "none",
        STRUCT => "struct",
        STRING => "string",
        EXTENSION => "extension",
        CAMERA => "camera",
        TEXTURE => "texture",
        MATERIAL => "material",
        MATLIST => "material list",
        ATOMIC_SECTOR => "atomic sector",
        PLANE_SECTOR => "plane sector",
        WORLD => "world",
        SPLINE => "spline",
        MATRIX => "matrix",
        FRAMELIST => "frame list",
        GEOMETRY => "geometry",
        CLUMP => "clump",
        LIGHT => "light",
        UNICODE_STRING => "unicode string",
        ATOMIC => "atomic",
        TEXTURE_NATIVE => "texture native",
        TEX_DICTIONARY => "texture dictionary",
        0x17 => "anim database",
        IMAGE => "image",
        0x19 => "skin animation",
        GEOMETRY_LIST => "geometry list",
        ANIM_ANIMATION => "anim animation",
        DMORPH_ANIMATION => "dmorph animation",
        RIGHT_TO_RENDER => "right to render",
        PI_TEX_DICTIONARY => "pi texture dictionary",
        TOC => "toc",
        0x25 => "prtstd global data",
        0x28 => "patch mesh",
        CHUNK_GROUP_START => "chunk group start",
        CHUNK_GROUP_END => "chunk group end",
        UV_ANIM_DICT => "uv anim dictionary",
        0x2C => "coll tree",
        0x102 => "spline plugin",
        0x105 => "morph",
        0x106 => "pvs (old)",
        0x110 => "sky mipmap",
        0x114 => "ltmap",
        0x116 => "skin",
        0x11D => "collision",
        0x11E => "hanim",
        0x11F => "user data",
        0x120 => "matfx",
        0x122 => "dmorph",
        0x123 => "patch",
        0x127 => "anisotropy",
        0x12A => "pvs",
        0x12C => "multitexture",
        0x12E => "toon",
        0x12F => "ptank",
        0x130 => "prtstd",
        0x135 => "uv anim",
        BIN_MESH => "bin mesh",
        NATIVE_DATA => "native data",
        0x511 => "vertex format",
        0x0253F2F3 => "rockstar pipeline set",
        0x0253F2F6 => "rockstar specular material",
        0x0253F2F8 => "rockstar 2dfx",
        0x0253F2F9 => "rockstar extra vertex colours",
        0x0253F2FA => "rockstar collision",
        0x0253F2FB => "rockstar anim blend clump",
        0x0253F2FC => "rockstar reflection material",
        0x0253F2FD => "rockstar breakable",
        0x0253F2FE => "rockstar frame name",
        _ => return None,
    })
}

/// The name of a chunk ID, or its hex value.
pub fn chunk_label(type_id: u32) -> String {
    match chunk_name(type_id) {
        Some(n) => n.to_string(),
        None => format!("chunk 0x{type_id:X}"),
    }
}
