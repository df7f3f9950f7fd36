//! The morph job: the interpolated shape of an atomic (R-MO-10), what RenderWare's generic
//! pipeline instances from the atomic's `RpInterpolator` — `v = S + (E − S)·f` for positions
//! and normals alike (normals not renormalised), `f = value / scale` not clamped.

use glam::Vec4;
use rw_core::atomic::Interpolator;
use rw_core::error::{Error, Result};
use rw_core::geometry::Geometry;
use rw_core::types::V3d;

/// Blends two morph targets' vectors (positions or normals) into `out`:
/// `out[i] = start[i] + (end[i] − start[i])·t` — the generic pipeline's morph of one array
/// (`RpInterpolator` instancing, R-MO-10). `t` is not clamped. The three slices must have the
/// same length.
pub fn morph_vertices(start: &[V3d], end: &[V3d], t: f32, out: &mut [V3d]) -> Result<()> {
    if start.len() != end.len() || start.len() != out.len() {
        return Err(Error::usage(format!(
            "morph_vertices: {} start, {} end and {} output vertices",
            start.len(),
            end.len(),
            out.len()
        )));
    }
    // The lerp is the same for every float, so four vectors (twelve floats) are three
    // 4-lane vectors whatever their x/y/z order: contiguous loads and stores, no shuffles.
    let tv = Vec4::splat(t);
    let mut o4 = out.chunks_exact_mut(4);
    let mut s4 = start.chunks_exact(4);
    let mut e4 = end.chunks_exact(4);
    for ((o, s), e) in o4.by_ref().zip(s4.by_ref()).zip(e4.by_ref()) {
        let (s, e) = (lanes(s), lanes(e));
        let r = [
            s[0] + (e[0] - s[0]) * tv,
            s[1] + (e[1] - s[1]) * tv,
            s[2] + (e[2] - s[2]) * tv,
        ];
        o[0] = V3d::new(r[0].x, r[0].y, r[0].z);
        o[1] = V3d::new(r[0].w, r[1].x, r[1].y);
        o[2] = V3d::new(r[1].z, r[1].w, r[2].x);
        o[3] = V3d::new(r[2].y, r[2].z, r[2].w);
    }
    let rest = o4.into_remainder().iter_mut();
    for ((o, s), e) in rest.zip(s4.remainder()).zip(e4.remainder()) {
        *o = *s + (*e - *s) * t;
    }
    Ok(())
}

/// Four vectors as three 4-lane vectors of their twelve floats in memory order.
#[inline(always)]
fn lanes(v: &[V3d]) -> [Vec4; 3] {
    [
        Vec4::new(v[0].x, v[0].y, v[0].z, v[1].x),
        Vec4::new(v[1].y, v[1].z, v[2].x, v[2].y),
        Vec4::new(v[2].z, v[3].x, v[3].y, v[3].z),
    ]
}

/// The shape of a morphing atomic: its vertex positions and normals (empty when either
/// target has none).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MorphedVertices {
    /// Interpolated positions, in geometry vertex order.
    pub positions: Vec<V3d>,
    /// Interpolated normals (not renormalised), or empty.
    pub normals: Vec<V3d>,
}

/// The interpolated positions and normals of `geometry` for an atomic's `RpInterpolator`
/// (R-MO-10): start and end targets lerped with `f = value / scale`; the start target as it
/// is when start = end, and target 0 when either index is past the geometry's targets.
/// Errors: no morph targets, or targets whose arrays disagree in length.
pub fn interpolated_vertices(geometry: &Geometry, ip: &Interpolator) -> Result<MorphedVertices> {
    let (s, e) = geometry
        .interpolation_targets(ip)
        .ok_or_else(|| Error::usage("the geometry has no morph targets"))?;
    let (a, b) = (&geometry.morph_targets[s], &geometry.morph_targets[e]);
    let f = ip.position;
    let lerp = |x: &[V3d], y: &[V3d], what: &str| -> Result<Vec<V3d>> {
        if s == e {
            return Ok(x.to_vec());
        }
        let mut out = vec![V3d::ZERO; x.len()];
        morph_vertices(x, y, f, &mut out).map_err(|_| {
            Error::usage(format!("morph targets {s} and {e}: {what} counts differ"))
        })?;
        Ok(out)
    };
    let positions = lerp(&a.vertices, &b.vertices, "vertex")?;
    let normals = if a.normals.is_empty() || b.normals.is_empty() {
        Vec::new()
    } else {
        lerp(&a.normals, &b.normals, "normal")?
    };
    Ok(MorphedVertices { positions, normals })
}
