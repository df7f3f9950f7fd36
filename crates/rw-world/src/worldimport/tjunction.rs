//! `fixTJunctions` (§2.6 step 2): for every vertex made by clipping (R-WI-A-4), every output
//! triangle with an edge passing through it (distance ≤ ε_p, strictly between the ends,
//! inside the edge's box) gets that edge split there and is re-fanned. Only partition-made
//! T-junctions are fixed.

use rw_core::types::Rgba;

use super::build::{Tri, Verts};
use super::{VertSource, PLANE_EPSILON};

/// Fixes the T-junctions in `sectors`; returns the number of edge points inserted.
pub(crate) fn fix(v: &mut Verts, sectors: &mut [Vec<Tri>]) -> usize {
    let mut made: Vec<u32> = (0..v.pos.len() as u32)
        .filter(|&k| matches!(v.source[k as usize], VertSource::Interp { .. }))
        .collect();
    if made.is_empty() {
        return 0;
    }
    made.sort_by(|&a, &b| {
        v.pos[a as usize][0]
            .total_cmp(&v.pos[b as usize][0])
            .then(a.cmp(&b))
    });
    let xs: Vec<f32> = made.iter().map(|&k| v.pos[k as usize][0]).collect();
    let mut fixed = 0;
    for tris in sectors.iter_mut() {
        let mut out = Vec::with_capacity(tris.len());
        for t in tris.iter() {
            // Points on each edge, as (t along the edge, vertex).
            let mut on: [Vec<(f64, u32)>; 3] = [Vec::new(), Vec::new(), Vec::new()];
            for (e, pts) in on.iter_mut().enumerate() {
                let (p, q) = (t.v[e], t.v[(e + 1) % 3]);
                let (pp, pq) = (v.pos[p as usize], v.pos[q as usize]);
                let lo = f64::from(pp[0].min(pq[0])) - PLANE_EPSILON;
                let hi = f64::from(pp[0].max(pq[0])) + PLANE_EPSILON;
                let start = xs.partition_point(|&x| f64::from(x) < lo);
                for (i, &x) in xs.iter().enumerate().skip(start) {
                    if f64::from(x) > hi {
                        break;
                    }
                    let k = made[i];
                    if k == p || k == q {
                        continue;
                    }
                    if let Some(s) = on_edge(v.pos[k as usize], pp, pq) {
                        pts.push((s, k));
                    }
                }
                pts.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                pts.dedup_by(|a, b| v.pos[a.1 as usize] == v.pos[b.1 as usize]);
            }
            if on.iter().all(Vec::is_empty) {
                out.push(*t);
                continue;
            }
            // The polygon with the edge points inserted (each a new vertex interpolated
            // along this triangle's own edge, at the clip vertex's position).
            let mut poly: Vec<u32> = Vec::new();
            let mut corner_at = [0usize; 3];
            for e in 0..3 {
                corner_at[e] = poly.len();
                poly.push(t.v[e]);
                let (p, q) = (t.v[e], t.v[(e + 1) % 3]);
                for &(s, k) in &on[e] {
                    poly.push(edge_vertex(v, p, q, s, k));
                    fixed += 1;
                }
            }
            // Fan from the corner whose two edges got no points (fewest degenerate fans).
            let start = (0..3)
                .find(|&c| on[c].is_empty() && on[(c + 2) % 3].is_empty())
                .map_or(0, |c| corner_at[c]);
            let m = poly.len();
            for k in 1..m - 1 {
                out.push(Tri {
                    v: [
                        poly[start],
                        poly[(start + k) % m],
                        poly[(start + k + 1) % m],
                    ],
                    mat: t.mat,
                    src: t.src,
                    ud: t.ud,
                });
            }
        }
        *tris = out;
    }
    fixed
}

/// The parameter of `x` along p → q when it lies strictly between them, within ε_p of the
/// segment and inside its box.
fn on_edge(x: [f32; 3], p: [f32; 3], q: [f32; 3]) -> Option<f64> {
    let d: Vec<f64> = (0..3).map(|a| f64::from(q[a]) - f64::from(p[a])).collect();
    let w: Vec<f64> = (0..3).map(|a| f64::from(x[a]) - f64::from(p[a])).collect();
    let dd: f64 = d.iter().map(|c| c * c).sum();
    if dd == 0.0 {
        return None;
    }
    let s = (w[0] * d[0] + w[1] * d[1] + w[2] * d[2]) / dd;
    if s <= 0.0 || s >= 1.0 {
        return None;
    }
    let dist2: f64 = (0..3).map(|a| (w[a] - s * d[a]).powi(2)).sum();
    if dist2 > PLANE_EPSILON * PLANE_EPSILON {
        return None;
    }
    let inside = (0..3).all(|a| x[a] >= p[a].min(q[a]) && x[a] <= p[a].max(q[a]));
    let at_end = x == p || x == q;
    (inside && !at_end).then_some(s)
}

/// A vertex at clip vertex `k`'s position with the other attributes interpolated along
/// p → q at `s`.
fn edge_vertex(v: &mut Verts, p: u32, q: u32, s: f64, k: u32) -> u32 {
    let lerp = |x: f32, y: f32| (f64::from(x) + s * (f64::from(y) - f64::from(x))) as f32;
    let (np, nq) = (v.normal[p as usize], v.normal[q as usize]);
    let n = rw_core::types::V3d::new(lerp(np[0], nq[0]), lerp(np[1], nq[1]), lerp(np[2], nq[2]))
        .normalize_or_zero();
    let (cp, cq) = (v.prelit[p as usize], v.prelit[q as usize]);
    let lc = |x: u8, y: u8| {
        (f64::from(x) + s * (f64::from(y) - f64::from(x)))
            .round()
            .clamp(0.0, 255.0) as u8
    };
    let id = v.pos.len() as u32;
    v.pos.push(v.pos[k as usize]);
    v.normal.push(n.to_array());
    v.prelit.push(Rgba::new(
        lc(cp.r, cq.r),
        lc(cp.g, cq.g),
        lc(cp.b, cq.b),
        lc(cp.a, cq.a),
    ));
    for set in 0..v.sets {
        let (a, b) = (v.uv(p, set), v.uv(q, set));
        v.uv.push([lerp(a[0], b[0]), lerp(a[1], b[1])]);
    }
    v.source.push(VertSource::Interp {
        a: p,
        b: q,
        t: s as f32,
    });
    v.user.push(None);
    id
}
