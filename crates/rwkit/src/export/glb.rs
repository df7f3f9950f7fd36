//! The binary side of a glTF export: the one buffer every accessor and image lives in, and
//! the `.glb` container (glTF 2.0 §4.4, "GLB File Format Specification").
//!
//! Layout of a `.glb`: a 12-byte header (`"glTF"`, version 2, total length), a JSON chunk
//! padded with spaces to a multiple of 4 bytes, and a BIN chunk padded with zeros to a
//! multiple of 4. Every buffer view starts 4-byte aligned in the BIN chunk, which satisfies
//! the alignment of every component type.

use gltf_json as json;
use json::accessor::{ComponentType, GenericComponentType, Type};
use json::buffer::{Target, View};
use json::validation::{Checked::Valid, USize64};
use json::{Accessor, Index, Root};
use serde_json::Value;

/// `"glTF"`, the magic of a `.glb` header.
const GLB_MAGIC: &[u8; 4] = b"glTF";
/// The container version.
const GLB_VERSION: u32 = 2;
/// Chunk type of the JSON chunk (`"JSON"` little-endian).
const CHUNK_JSON: u32 = 0x4E4F_534A;
/// Chunk type of the binary chunk (`"BIN\0"` little-endian).
const CHUNK_BIN: u32 = 0x004E_4942;

/// The bytes of the document's single buffer, built view by view.
#[derive(Debug, Default)]
pub struct BinBuffer {
    data: Vec<u8>,
}

/// What an accessor describes: its element type, component type, whether integer
/// components are normalised, and its optional `min`/`max` bounds.
pub struct AccessorSpec {
    /// `SCALAR`, `VEC3`, …
    pub type_: Type,
    /// `FLOAT`, `UNSIGNED_SHORT`, …
    pub component: ComponentType,
    /// `normalized` (for integer colours).
    pub normalized: bool,
    /// `min` and `max`, one value per component.
    pub bounds: Option<(Vec<f32>, Vec<f32>)>,
}

impl AccessorSpec {
    /// A non-normalised accessor without bounds.
    pub fn new(type_: Type, component: ComponentType) -> AccessorSpec {
        AccessorSpec {
            type_,
            component,
            normalized: false,
            bounds: None,
        }
    }
}

impl BinBuffer {
    /// The bytes so far.
    pub fn len(&self) -> usize {
        self.data.len()
    }

    /// Whether nothing was added.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// The finished buffer (padded to 4 bytes).
    pub fn into_bytes(mut self) -> Vec<u8> {
        self.align();
        self.data
    }

    fn align(&mut self) {
        while !self.data.len().is_multiple_of(4) {
            self.data.push(0);
        }
    }

    /// Appends `bytes` (4-byte aligned) as a new buffer view of buffer 0 with `target`.
    pub fn view(&mut self, root: &mut Root, bytes: &[u8], target: Option<Target>) -> Index<View> {
        self.align();
        let offset = self.data.len();
        self.data.extend_from_slice(bytes);
        root.push(View {
            buffer: Index::new(0),
            byte_length: USize64::from(bytes.len()),
            byte_offset: Some(USize64::from(offset)),
            byte_stride: None,
            name: None,
            target: target.map(Valid),
            extensions: None,
            extras: Default::default(),
        })
    }

    /// Appends `bytes` as a view and an accessor of `count` elements over it.
    pub fn accessor(
        &mut self,
        root: &mut Root,
        bytes: &[u8],
        count: usize,
        spec: AccessorSpec,
        target: Option<Target>,
    ) -> Index<Accessor> {
        let view = self.view(root, bytes, target);
        let to_value = |v: Vec<f32>| Value::from(v.into_iter().map(f64::from).collect::<Vec<_>>());
        let (min, max) = match spec.bounds {
            Some((lo, hi)) => (Some(to_value(lo)), Some(to_value(hi))),
            None => (None, None),
        };
        root.push(Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64::from(count),
            component_type: Valid(GenericComponentType(spec.component)),
            extensions: None,
            extras: Default::default(),
            type_: Valid(spec.type_),
            min,
            max,
            name: None,
            normalized: spec.normalized,
            sparse: None,
        })
    }

    /// A `FLOAT` accessor of `N`-component elements (`N` = 1, 2, 3, 4 or 16), optionally
    /// with `min`/`max` bounds computed from the data.
    pub fn floats<const N: usize>(
        &mut self,
        root: &mut Root,
        items: &[[f32; N]],
        with_bounds: bool,
        target: Option<Target>,
    ) -> Index<Accessor> {
        let type_ = match N {
            1 => Type::Scalar,
            2 => Type::Vec2,
            3 => Type::Vec3,
            4 => Type::Vec4,
            _ => Type::Mat4,
        };
        let mut bytes = Vec::with_capacity(items.len() * N * 4);
        for item in items {
            for c in item {
                bytes.extend_from_slice(&c.to_le_bytes());
            }
        }
        let bounds = with_bounds.then(|| bounds(items));
        let spec = AccessorSpec {
            bounds,
            ..AccessorSpec::new(type_, ComponentType::F32)
        };
        self.accessor(root, &bytes, items.len(), spec, target)
    }
}

/// Per-component `min` and `max` of `items` (zeros for none).
fn bounds<const N: usize>(items: &[[f32; N]]) -> (Vec<f32>, Vec<f32>) {
    let mut lo = [f32::INFINITY; N];
    let mut hi = [f32::NEG_INFINITY; N];
    for item in items {
        for (i, &c) in item.iter().enumerate() {
            lo[i] = lo[i].min(c);
            hi[i] = hi[i].max(c);
        }
    }
    if items.is_empty() {
        (vec![0.0; N], vec![0.0; N])
    } else {
        (lo.to_vec(), hi.to_vec())
    }
}

/// The `.glb` bytes of a document's JSON and its binary buffer (no BIN chunk when `bin` is
/// empty). Errors when the file would exceed the container's 4 GiB limit.
pub fn container(json: &[u8], bin: &[u8]) -> Result<Vec<u8>, String> {
    let pad = |n: usize| (4 - n % 4) % 4;
    let json_len = json.len() + pad(json.len());
    let bin_len = bin.len() + pad(bin.len());
    let total = 12 + 8 + json_len + if bin.is_empty() { 0 } else { 8 + bin_len };
    let too_large = || format!("the glTF binary would be {total} bytes (the limit is 4 GiB)");
    let total32 = u32::try_from(total).map_err(|_| too_large())?;
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(GLB_MAGIC);
    out.extend_from_slice(&GLB_VERSION.to_le_bytes());
    out.extend_from_slice(&total32.to_le_bytes());
    let chunk = |out: &mut Vec<u8>, kind: u32, data: &[u8], len: usize, fill: u8| {
        // `len` ≤ `total`, which fits in a u32.
        out.extend_from_slice(&(len as u32).to_le_bytes());
        out.extend_from_slice(&kind.to_le_bytes());
        out.extend_from_slice(data);
        out.resize(out.len() + (len - data.len()), fill);
    };
    chunk(&mut out, CHUNK_JSON, json, json_len, b' ');
    if !bin.is_empty() {
        chunk(&mut out, CHUNK_BIN, bin, bin_len, 0);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn container_pads_both_chunks() {
        let glb = container(b"{}", &[1, 2, 3, 4, 5]).unwrap();
        assert_eq!(&glb[0..4], b"glTF");
        assert_eq!(
            u32::from_le_bytes(glb[8..12].try_into().unwrap()) as usize,
            glb.len()
        );
        // JSON chunk: length 4, "{}  ".
        assert_eq!(u32::from_le_bytes(glb[12..16].try_into().unwrap()), 4);
        assert_eq!(&glb[20..24], b"{}  ");
        // BIN chunk: length 8, zero padded.
        assert_eq!(u32::from_le_bytes(glb[24..28].try_into().unwrap()), 8);
        assert_eq!(&glb[32..40], &[1, 2, 3, 4, 5, 0, 0, 0]);
        assert_eq!(glb.len() % 4, 0);
        assert_eq!(container(b"{}", &[]).unwrap().len(), 24);
    }

    #[test]
    fn views_are_aligned_and_bounded() {
        let mut root = Root::default();
        let mut bin = BinBuffer::default();
        bin.view(&mut root, &[1, 2, 3], None);
        let a = bin.floats(&mut root, &[[1.0, -2.0, 3.0], [0.0, 5.0, -1.0]], true, None);
        assert_eq!(root.buffer_views[1].byte_offset.map(|o| o.0), Some(4));
        let acc = &root.accessors[a.value()];
        assert_eq!(acc.count.0, 2);
        assert_eq!(acc.min, Some(serde_json::json!([0.0, -2.0, -1.0])));
        assert_eq!(acc.max, Some(serde_json::json!([1.0, 5.0, 3.0])));
        assert_eq!(bin.into_bytes().len(), 28);
    }
}
