//! `RpDMorphTarget`: one delta target — which components it morphs, its RLE code, its delta
//! arrays (one entry per delta vertex) and the bounding sphere of the fully applied shape —
//! and its creation from absolute vertex sets (`RpDMorphGeometryAddDMorphTarget`'s work,
//! R-DM-4 to R-DM-8).

use rw_core::error::{Error, Result};
use rw_core::geometry::flags as g;
use rw_core::types::{BBox, Rgba, RwMatrix, Sphere, TexCoords, V3d};

use super::rle::{self, Span};
use super::{lock_flags_for, MORPHABLE_FLAGS, NORMAL_TOL, POSITION_FTOL, TEXCOORD_TOL};

/// A set of per-vertex arrays (absolute values), each `None` when not given: the base
/// geometry's, or a target shape's (`RpDMorphGeometryAddDMorphTarget`'s `vertices`,
/// `normals`, `preLightColors`, `texCoords`).
#[derive(Debug, Clone, Copy, Default)]
pub struct TargetArrays<'a> {
    /// Positions.
    pub vertices: Option<&'a [V3d]>,
    /// Normals.
    pub normals: Option<&'a [V3d]>,
    /// Prelight colours.
    pub prelit: Option<&'a [Rgba]>,
    /// Texture coordinates (set 0).
    pub tex_coords: Option<&'a [TexCoords]>,
}

/// `RpDMorphTarget`: the deltas of one target shape against the base.
///
/// An empty target (created but not added, or removed) has no name, flags 0, no code, no data
/// and a zero sphere.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DMorphTarget {
    /// The streamed name bytes (`nameLength` bytes, normally the name and its NUL; empty for
    /// no name).
    pub(crate) name: Vec<u8>,
    pub(crate) flags: u32,
    pub(crate) lock_flags: u32,
    pub(crate) code: Vec<u8>,
    pub(crate) num_data: u32,
    pub(crate) vertices: Vec<V3d>,
    pub(crate) normals: Vec<V3d>,
    pub(crate) prelit: Vec<Rgba>,
    pub(crate) tex_coords: Vec<TexCoords>,
    pub(crate) bounding_sphere: Sphere,
    /// Derived from `code` (not streamed).
    pub(crate) spans: Vec<Span>,
}

fn check_len<T>(what: &str, a: Option<&[T]>, n: usize) -> Result<()> {
    match a {
        Some(a) if a.len() != n => Err(Error::usage(format!(
            "RpDMorphGeometryAddDMorphTarget: {} {what} for {n} vertices",
            a.len()
        ))),
        _ => Ok(()),
    }
}

fn need<'a, T>(what: &str, side: &str, a: Option<&'a [T]>) -> Result<&'a [T]> {
    a.ok_or_else(|| {
        Error::usage(format!(
            "RpDMorphGeometryAddDMorphTarget: {what} are morphed but the {side} has none"
        ))
    })
}

impl DMorphTarget {
    /// Builds a target from the base and the target shape (`RpDMorphGeometryAddDMorphTarget`
    /// without the geometry): `flags` (a subset of [`MORPHABLE_FLAGS`]) names the components;
    /// each must be given for both `base` and `target`, all of length `num_vertices`.
    ///
    /// * Sphere (R-DM-4): with POSITIONS, the target vertices' box centre and
    ///   `radius = max |v − centre| · 1.001`; otherwise `base_sphere` (the base morph target's).
    /// * Significance (R-DM-5): `|Δpos|² > (radius·1e-5)²`, `|Δnrm|² > (1e-4)²`, any prelit
    ///   byte differs, `|Δuv|² > (1e-4)²`.
    /// * RLE (R-DM-6) and data (R-DM-7): every enabled component's delta of each delta vertex
    ///   (u8 wrapping for prelit), lock flags per R-DM-8.
    pub fn from_arrays(
        num_vertices: usize,
        base: TargetArrays<'_>,
        target: TargetArrays<'_>,
        flags: u32,
        base_sphere: Sphere,
    ) -> Result<DMorphTarget> {
        if flags & !MORPHABLE_FLAGS != 0 {
            return Err(Error::usage(format!(
                "RpDMorphGeometryAddDMorphTarget: flags 0x{flags:X} outside \
                 POSITIONS|NORMALS|PRELIT|TEXTURED"
            )));
        }
        for side in [&base, &target] {
            check_len("positions", side.vertices, num_vertices)?;
            check_len("normals", side.normals, num_vertices)?;
            check_len("prelight colours", side.prelit, num_vertices)?;
            check_len("texture coordinates", side.tex_coords, num_vertices)?;
        }
        let pos = if flags & g::POSITIONS != 0 {
            Some((
                need("positions", "base", base.vertices)?,
                need("positions", "target", target.vertices)?,
            ))
        } else {
            None
        };
        let nrm = if flags & g::NORMALS != 0 {
            Some((
                need("normals", "base", base.normals)?,
                need("normals", "target", target.normals)?,
            ))
        } else {
            None
        };
        let col = if flags & g::PRELIT != 0 {
            Some((
                need("prelight colours", "base", base.prelit)?,
                need("prelight colours", "target", target.prelit)?,
            ))
        } else {
            None
        };
        let uv = if flags & g::TEXTURED != 0 {
            Some((
                need("texture coordinates", "base", base.tex_coords)?,
                need("texture coordinates", "target", target.tex_coords)?,
            ))
        } else {
            None
        };
        let bounding_sphere = match pos {
            Some((_, t)) => match BBox::calculate(t) {
                Some(b) => {
                    let center = (b.inf + b.sup) * 0.5;
                    let r2 = t
                        .iter()
                        .map(|v| (*v - center).length_squared())
                        .fold(0.0f32, f32::max);
                    Sphere {
                        center,
                        radius: r2.sqrt() * 1.001,
                    }
                }
                None => Sphere::default(),
            },
            None => base_sphere,
        };
        let pos_tol2 = (bounding_sphere.radius * POSITION_FTOL).powi(2);
        let significant = |k: usize| -> bool {
            if let Some((b, t)) = pos {
                if (t[k] - b[k]).length_squared() > pos_tol2 {
                    return true;
                }
            }
            if let Some((b, t)) = nrm {
                if (t[k] - b[k]).length_squared() > NORMAL_TOL * NORMAL_TOL {
                    return true;
                }
            }
            if let Some((b, t)) = col {
                if b[k] != t[k] {
                    return true;
                }
            }
            if let Some((b, t)) = uv {
                let du = t[k].u - b[k].u;
                let dv = t[k].v - b[k].v;
                if du * du + dv * dv > TEXCOORD_TOL * TEXCOORD_TOL {
                    return true;
                }
            }
            false
        };
        let sig: Vec<bool> = (0..num_vertices).map(significant).collect();
        let (code, num_data) = rle::encode(sig.iter().copied());
        let delta_vertices = || sig.iter().enumerate().filter(|(_, &s)| s).map(|(k, _)| k);
        let vertices = pos.map_or_else(Vec::new, |(b, t)| {
            delta_vertices().map(|k| t[k] - b[k]).collect()
        });
        let normals = nrm.map_or_else(Vec::new, |(b, t)| {
            delta_vertices().map(|k| t[k] - b[k]).collect()
        });
        let prelit = col.map_or_else(Vec::new, |(b, t)| {
            delta_vertices()
                .map(|k| {
                    Rgba::new(
                        t[k].r.wrapping_sub(b[k].r),
                        t[k].g.wrapping_sub(b[k].g),
                        t[k].b.wrapping_sub(b[k].b),
                        t[k].a.wrapping_sub(b[k].a),
                    )
                })
                .collect()
        });
        let tex_coords = uv.map_or_else(Vec::new, |(b, t)| {
            delta_vertices()
                .map(|k| TexCoords {
                    u: t[k].u - b[k].u,
                    v: t[k].v - b[k].v,
                })
                .collect()
        });
        let spans = rle::spans(&code);
        Ok(DMorphTarget {
            name: Vec::new(),
            flags,
            lock_flags: lock_flags_for(flags),
            code,
            num_data: num_data as u32,
            vertices,
            normals,
            prelit,
            tex_coords,
            bounding_sphere,
            spans,
        })
    }

    /// `RpDMorphTargetGetName`: the name up to its NUL, `None` when the target has none.
    pub fn name(&self) -> Option<String> {
        if self.name.is_empty() {
            return None;
        }
        let end = self
            .name
            .iter()
            .position(|&b| b == 0)
            .unwrap_or(self.name.len());
        Some(String::from_utf8_lossy(&self.name[..end]).into_owned())
    }

    /// The name as streamed (`nameLength` bytes, NUL included).
    pub fn name_bytes(&self) -> &[u8] {
        &self.name
    }

    /// `RpDMorphTargetSetName`: copies the name (streamed with its NUL); `None` removes it. A
    /// name with a NUL inside is an error.
    pub fn set_name(&mut self, name: Option<&str>) -> Result<()> {
        match name {
            Some(n) if n.as_bytes().contains(&0) => Err(Error::usage(
                "RpDMorphTargetSetName: the name contains a NUL",
            )),
            Some(n) if n.len() >= i32::MAX as usize => {
                Err(Error::usage("RpDMorphTargetSetName: name too long"))
            }
            Some(n) => {
                self.name = n.as_bytes().to_vec();
                self.name.push(0);
                Ok(())
            }
            None => {
                self.name.clear();
                Ok(())
            }
        }
    }

    /// `RpDMorphTargetGetFlags`: exactly the flags given to Add (R-DM-9), or as streamed.
    pub fn flags(&self) -> u32 {
        self.flags
    }

    /// The target's lock flags (`lockFlags`, R-DM-8).
    pub fn lock_flags(&self) -> u32 {
        self.lock_flags
    }

    /// `RpDMorphTargetGetBoundingSphere` (the seed's `RpDMorphTargetGetBoundSphere`): the sphere
    /// as if the target were fully applied; never updated after Add (§8 item 41).
    pub fn bounding_sphere(&self) -> &Sphere {
        &self.bounding_sphere
    }

    /// The RLE code bytes (`rle.code`).
    pub fn rle_code(&self) -> &[u8] {
        &self.code
    }

    /// `rle.numDataElements`: the number of delta vertices.
    pub fn num_data(&self) -> usize {
        self.num_data as usize
    }

    /// The runs of delta vertices (derived from the code).
    pub fn spans(&self) -> &[Span] {
        &self.spans
    }

    /// Position deltas, one per delta vertex (empty without POSITIONS).
    pub fn vertex_deltas(&self) -> &[V3d] {
        &self.vertices
    }

    /// Normal deltas (empty without NORMALS).
    pub fn normal_deltas(&self) -> &[V3d] {
        &self.normals
    }

    /// Prelight colour deltas, `(target − base) mod 256` per channel (empty without PRELIT).
    pub fn prelit_deltas(&self) -> &[Rgba] {
        &self.prelit
    }

    /// Texture-coordinate (set 0) deltas (empty without TEXTURED).
    pub fn tex_coord_deltas(&self) -> &[TexCoords] {
        &self.tex_coords
    }

    /// Whether the target is empty (never added, or removed).
    pub fn is_empty(&self) -> bool {
        *self == DMorphTarget::default()
    }

    /// Transforms the position and normal deltas as vectors (`RwV3dTransformVectors`: no
    /// translation, no renormalisation); the sphere is kept (R-DM-16).
    pub(crate) fn transform(&mut self, m: &RwMatrix) {
        m.transform_vectors_in_place(&mut self.vertices);
        m.transform_vectors_in_place(&mut self.normals);
    }

    /// The streamed size of this target (§4.6).
    pub(crate) fn stream_size(&self) -> usize {
        4 + self.name.len()
            + 16
            + self.code.len()
            + if self.num_data > 0 {
                self.vertices.len() * 12
                    + self.normals.len() * 12
                    + self.prelit.len() * 4
                    + self.tex_coords.len() * 8
            } else {
                0
            }
            + 16
    }
}
