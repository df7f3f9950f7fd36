//! Applying delta targets to base vertex arrays (the vertex update of RpDMorph's render
//! callback, R-DM-12) as a data-oriented job: for each target whose requested value differs
//! from the applied one, `base += (value − applied) · Δ` over the target's delta spans only,
//! so the cost is proportional to the vertices the changed targets touch.

use rw_core::error::{Error, Result};
use rw_core::geometry::flags as g;
use rw_core::types::{Rgba, TexCoords, V3d};

use super::target::DMorphTarget;

/// The base arrays a job updates in place. An empty slice is a component the base does not
/// have: targets that morph it skip it.
#[derive(Debug, Default)]
pub struct DeltaBuffers<'a> {
    /// Positions (morph target 0's vertices).
    pub positions: &'a mut [V3d],
    /// Normals.
    pub normals: &'a mut [V3d],
    /// Prelight colours.
    pub prelit: &'a mut [Rgba],
    /// Texture coordinates of set 0 (only set 0 is morphed, §8 item 34).
    pub tex_coords: &'a mut [TexCoords],
}

fn check_component(
    i: usize,
    what: &str,
    t: &DMorphTarget,
    deltas: usize,
    base_len: usize,
) -> Result<()> {
    if base_len == 0 {
        return Ok(());
    }
    for s in &t.spans {
        let v_end = s.first_vertex as usize + s.count as usize;
        let d_end = s.first_data as usize + s.count as usize;
        if v_end > base_len || d_end > deltas {
            return Err(Error::usage(format!(
                "DMorph target {i}: {what} span to vertex {v_end} / delta {d_end} past {base_len} \
                 vertices / {deltas} deltas"
            )));
        }
    }
    Ok(())
}

/// `int()` of R-DM-12 (`RwInt32FromRealMacro` of the generic build): truncation toward zero,
/// then taken mod 256.
#[inline]
fn trunc_u8(x: f32) -> u8 {
    (x as i32) as u8
}

#[inline]
fn apply_prelit(c: &mut Rgba, d: Rgba, curr: f32, new: f32) {
    let ch = |b: u8, dc: u8| {
        let dc = f32::from(dc);
        b.wrapping_sub(trunc_u8(curr * dc))
            .wrapping_add(trunc_u8(new * dc))
    };
    *c = Rgba::new(ch(c.r, d.r), ch(c.g, d.g), ch(c.b, d.b), ch(c.a, d.a));
}

/// Applies the delta targets (R-DM-12): for each target `i` with `values[i] ≠ applied[i]`
/// (a missing value counts as 0), `d = values[i] − applied[i]` and, for each delta vertex `k`
/// with data index `m`, `pos[k] += d·Δpos[m]`, `nrm[k] += d·Δnrm[m]`, `uv0[k] += d·Δuv[m]`
/// and per prelight channel `c[k] = c[k] − int(applied·Δc[m]) + int(value·Δc[m])` (u8
/// wrapping, Δc unsigned: the RenderWare quirk of §8 item 33); then `applied[i] = values[i]`.
/// Returns the number of vertex updates made (Σ delta vertices of the changed targets).
///
/// Everything is checked before anything changes: `applied` must have one entry per target,
/// values must be finite, and every span must fit the base arrays and the delta arrays.
pub fn apply_delta_targets(
    targets: &[DMorphTarget],
    applied: &mut [f32],
    values: &[f32],
    out: &mut DeltaBuffers<'_>,
) -> Result<usize> {
    if applied.len() != targets.len() {
        return Err(Error::usage(format!(
            "DMorph apply: {} applied values for {} targets",
            applied.len(),
            targets.len()
        )));
    }
    let value = |i: usize| values.get(i).copied().unwrap_or(0.0);
    for (i, t) in targets.iter().enumerate() {
        let v = value(i);
        if !v.is_finite() {
            return Err(Error::usage(format!("DMorph value {i} is {v}")));
        }
        if v == applied[i] {
            continue;
        }
        if t.flags & g::POSITIONS != 0 {
            check_component(i, "position", t, t.vertices.len(), out.positions.len())?;
        }
        if t.flags & g::NORMALS != 0 {
            check_component(i, "normal", t, t.normals.len(), out.normals.len())?;
        }
        if t.flags & g::PRELIT != 0 {
            check_component(i, "prelight", t, t.prelit.len(), out.prelit.len())?;
        }
        if t.flags & g::TEXTURED != 0 {
            check_component(i, "texcoord", t, t.tex_coords.len(), out.tex_coords.len())?;
        }
    }
    let mut touched = 0usize;
    for (i, t) in targets.iter().enumerate() {
        let new = value(i);
        let curr = applied[i];
        if new == curr {
            continue;
        }
        let d = new - curr;
        let pos = t.flags & g::POSITIONS != 0 && !out.positions.is_empty();
        let nrm = t.flags & g::NORMALS != 0 && !out.normals.is_empty();
        let col = t.flags & g::PRELIT != 0 && !out.prelit.is_empty();
        let uv = t.flags & g::TEXTURED != 0 && !out.tex_coords.is_empty();
        for s in &t.spans {
            let (v0, d0, n) = (
                s.first_vertex as usize,
                s.first_data as usize,
                s.count as usize,
            );
            if pos {
                for (b, &dp) in out.positions[v0..v0 + n]
                    .iter_mut()
                    .zip(&t.vertices[d0..d0 + n])
                {
                    *b += d * dp;
                }
            }
            if nrm {
                for (b, &dn) in out.normals[v0..v0 + n]
                    .iter_mut()
                    .zip(&t.normals[d0..d0 + n])
                {
                    *b += d * dn;
                }
            }
            if col {
                for (b, &dc) in out.prelit[v0..v0 + n].iter_mut().zip(&t.prelit[d0..d0 + n]) {
                    apply_prelit(b, dc, curr, new);
                }
            }
            if uv {
                for (b, &du) in out.tex_coords[v0..v0 + n]
                    .iter_mut()
                    .zip(&t.tex_coords[d0..d0 + n])
                {
                    b.u += d * du.u;
                    b.v += d * du.v;
                }
            }
            touched += n;
        }
        applied[i] = new;
    }
    Ok(touched)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// R-DM-12 prelit quirk (§8 item 33): Δ = −1 is stored as 255; value 0.5 adds
    /// trunc(127.5) = 127, value 1 adds 255 ≡ −1.
    #[test]
    fn prelit_quirk_unsigned_delta() {
        let mut c = Rgba::new(10, 10, 10, 10);
        apply_prelit(&mut c, Rgba::new(255, 0, 0, 0), 0.0, 0.5);
        assert_eq!(c, Rgba::new(137, 10, 10, 10));
        let mut c = Rgba::new(10, 10, 10, 10);
        apply_prelit(&mut c, Rgba::new(255, 0, 0, 0), 0.0, 1.0);
        assert_eq!(c, Rgba::new(9, 10, 10, 10));
    }
}
