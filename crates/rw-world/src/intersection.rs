//! RtIntersection (User Guide Volume II, ch. 27; spec ch27-29 §2.2, §3.4–3.6): exact tests of
//! a line, a sphere or a box against one triangle, plus the small sphere and box tests the
//! RpCollision queries build on.

use rw_core::types::{BBox, Sphere, V3d};

/// `RTINTSECEPSILON`: the determinant threshold of the line test (R-LT-1).
pub const RTINTSECEPSILON: f32 = 1e-8;
/// `RTINTSECEDGEEPS`: the relative edge tolerance of the line test (R-LT-2).
pub const RTINTSECEDGEEPS: f32 = 1e-5;

/// `RtIntersectionLineTriangle` (and `RtIntersectionLineTriangleMacro`): one-sided
/// Möller–Trumbore exactly as R-LT-1..4.
///
/// The line is `start + t·delta`. A triangle is hit only from its front, i.e. when the line
/// runs against the geometric normal `(v1−v0)×(v2−v0)`; two-sided tests are two calls
/// (R-LT-5). Returns the parametric distance `t ∈ [−1e-5, 1+1e-5]`, or `None` (also for NaN
/// input and degenerate triangles).
#[inline]
pub fn line_triangle(start: V3d, delta: V3d, v0: V3d, v1: V3d, v2: V3d) -> Option<f32> {
    line_triangle_edges(start, delta, v0, v1 - v0, v2 - v0)
}

/// [`line_triangle`] (`RtIntersectionLineTriangle`) with the edges `e1 = v1 − v0` and
/// `e2 = v2 − v0` precomputed: the same operations, so the same answers bit for bit.
#[inline]
pub fn line_triangle_edges(start: V3d, delta: V3d, v0: V3d, e1: V3d, e2: V3d) -> Option<f32> {
    let p = delta.cross(e2);
    let det = e1.dot(p);
    if det <= RTINTSECEPSILON || det.is_nan() {
        return None;
    }
    let lo = -det * RTINTSECEDGEEPS;
    let hi = det - lo;
    let t = start - v0;
    let u = t.dot(p);
    if !(u >= lo && u <= hi) {
        return None;
    }
    let q = t.cross(e1);
    let v = delta.dot(q);
    if !(v >= lo && u + v <= hi) {
        return None;
    }
    let tt = e2.dot(q);
    if !(tt >= lo && tt <= hi) {
        return None;
    }
    Some(tt / det)
}

/// The result of [`sphere_triangle`]: the triangle's unit normal and the signed distance of
/// the sphere centre from its plane, `(c − v0)·n̂` (not divided by the radius, R-ST-3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SphereTriangleHit {
    /// Unit normal `normalize((v1−v0)×(v2−v0))`.
    pub normal: V3d,
    /// `(c − v0)·n̂`: positive on the normal's side.
    pub distance: f32,
}

/// Step 2 of `RtIntersectionSphereTriangle` (R-ST-2): the unit normal
/// `normalize((v1−v0)×(v2−v0))`, `None` for a degenerate triangle (zero or NaN length).
/// [`sphere_triangle`] uses exactly this, so a copy computed ahead gives the same bits.
#[inline]
pub fn sphere_triangle_normal(v0: V3d, v1: V3d, v2: V3d) -> Option<V3d> {
    let n = (v1 - v0).cross(v2 - v0);
    let len2 = n.length_squared();
    if len2 <= 0.0 || len2.is_nan() {
        return None;
    }
    Some(n / len2.sqrt())
}

/// `RtIntersectionSphereTriangle`: the two-sided test of R-ST-2, steps 1–8 in order.
/// Tangency is accepted consistently (`|d| ≤ r`, R-ST-4). Degenerate triangles and NaN input
/// are never hit.
pub fn sphere_triangle(sphere: &Sphere, v0: V3d, v1: V3d, v2: V3d) -> Option<SphereTriangleHit> {
    sphere_triangle_steps(sphere, v0, v1, v2, || sphere_triangle_normal(v0, v1, v2))
}

/// [`sphere_triangle`] with step 2's result computed ahead by [`sphere_triangle_normal`]
/// (`nh`): the same answer, bit for bit, without the cross product, square root and
/// division per call (`RtIntersectionSphereTriangle`).
#[inline]
pub fn sphere_triangle_with_normal(
    sphere: &Sphere,
    v: &[V3d; 3],
    nh: Option<V3d>,
) -> Option<SphereTriangleHit> {
    sphere_triangle_steps(sphere, v[0], v[1], v[2], || nh)
}

#[inline(always)]
fn sphere_triangle_steps(
    sphere: &Sphere,
    v0: V3d,
    v1: V3d,
    v2: V3d,
    normal: impl FnOnce() -> Option<V3d>,
) -> Option<SphereTriangleHit> {
    let c = sphere.center;
    let r = sphere.radius;
    let vc = [v0 - c, v1 - c, v2 - c];
    // 1. Axis fast reject.
    let lo = vc[0].min(vc[1]).min(vc[2]);
    let hi = vc[0].max(vc[1]).max(vc[2]);
    if lo.cmpgt(V3d::splat(r)).any() || hi.cmplt(V3d::splat(-r)).any() {
        return None;
    }
    // 2. Degenerate triangle.
    let nh = normal()?;
    // 3. Plane distance.
    let d = vc[0].dot(nh);
    if !(d >= -r && d <= r) {
        return None;
    }
    // 4. Outputs from here on.
    let hit = SphereTriangleHit {
        normal: nh,
        distance: -d,
    };
    let r2 = r * r;
    let l2 = [
        vc[0].length_squared(),
        vc[1].length_squared(),
        vc[2].length_squared(),
    ];
    // 5. A vertex inside the sphere.
    if l2.iter().any(|&x| x <= r2) {
        return Some(hit);
    }
    // 6. Vertex-region separation from the nearest vertex.
    let k = if l2[0] <= l2[1] && l2[0] <= l2[2] {
        0
    } else if l2[1] <= l2[2] {
        1
    } else {
        2
    };
    let (j1, j2) = ((k + 1) % 3, (k + 2) % 3);
    if vc[k].dot(vc[j1]) > l2[k] && vc[k].dot(vc[j2]) > l2[k] {
        return None;
    }
    // 7. Edge separation.
    for (a, b, third) in [(0, 1, 2), (1, 2, 0), (2, 0, 1)] {
        let e = vc[b] - vc[a];
        let ee = e.length_squared();
        if ee <= 0.0 {
            continue;
        }
        let w = vc[a] - e * (vc[a].dot(e) / ee);
        let w2 = w.length_squared();
        if w2 > r2 && w2 < w.dot(vc[third]) {
            return None;
        }
    }
    // 8.
    Some(hit)
}

/// `RtIntersectionBBoxTriangle`: R-BT-1..3, two-sided and inclusive. The diagonal test of
/// R-BT-3 accepts a crossing point on the triangle's boundary (the spec says strict; T16
/// needs it inclusive, docs/DECISIONS.md).
pub fn bbox_triangle(b: &BBox, v0: V3d, v1: V3d, v2: V3d) -> bool {
    let v = [v0, v1, v2];
    // R-BT-1: a vertex inside, faces included.
    if v.iter().any(|p| b.contains_point(*p)) {
        return true;
    }
    // R-BT-2: all three outside one face plane.
    for a in 0..3 {
        if v.iter().all(|p| p[a] < b.inf[a]) || v.iter().all(|p| p[a] > b.sup[a]) {
            return false;
        }
    }
    // R-BT-3a: an edge crossing a face it spans, strictly inside the face rectangle.
    for (p, q) in [(v0, v1), (v1, v2), (v2, v0)] {
        for a in 0..3 {
            let (o1, o2) = ((a + 1) % 3, (a + 2) % 3);
            for f in [b.inf[a], b.sup[a]] {
                let (dp, dq) = (p[a] - f, q[a] - f);
                if (dp < 0.0 && dq > 0.0) || (dp > 0.0 && dq < 0.0) {
                    let t = dp / (dp - dq);
                    let x = p + (q - p) * t;
                    if x[o1] > b.inf[o1]
                        && x[o1] < b.sup[o1]
                        && x[o2] > b.inf[o2]
                        && x[o2] < b.sup[o2]
                    {
                        return true;
                    }
                }
            }
        }
    }
    // R-BT-3b: the box diagonal in the normal's octant crosses the triangle's interior.
    let n = (v1 - v0).cross(v2 - v0);
    let pick = |a: usize, pos: bool| if pos { b.sup[a] } else { b.inf[a] };
    let c1 = V3d::new(
        pick(0, n.x >= 0.0),
        pick(1, n.y >= 0.0),
        pick(2, n.z >= 0.0),
    );
    let c0 = V3d::new(pick(0, n.x < 0.0), pick(1, n.y < 0.0), pick(2, n.z < 0.0));
    let d0 = n.dot(c0 - v0);
    let d1 = n.dot(c1 - v0);
    if !((d0 < 0.0 && d1 > 0.0) || (d0 > 0.0 && d1 < 0.0)) {
        return false;
    }
    let x = c0 + (c1 - c0) * (d0 / (d0 - d1));
    // Inside or on an edge (inclusive: see docs/DECISIONS.md — a box centred on the shared
    // edge of two coplanar triangles must report both, test T16).
    let s0 = (v1 - v0).cross(x - v0).dot(n);
    let s1 = (v2 - v1).cross(x - v1).dot(n);
    let s2 = (v0 - v2).cross(x - v2).dot(n);
    s0 >= 0.0 && s1 >= 0.0 && s2 >= 0.0
}

/// Whether the segment `start + t·delta`, `t ∈ [0, 1]`, meets the sphere (inclusive).
pub fn line_sphere(start: V3d, delta: V3d, s: &Sphere) -> bool {
    let dd = delta.length_squared();
    let t = if dd > 0.0 {
        ((s.center - start).dot(delta) / dd).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let q = start + delta * t;
    q.distance_squared(s.center) <= s.radius * s.radius
}

/// The RpWorldForAllAtomicIntersections LINE distance: the sphere centre projected onto
/// the line, `((C − S)·D)/|D|²` (§3.2; may be < 0 or > 1).
pub fn line_sphere_distance(start: V3d, delta: V3d, s: &Sphere) -> f32 {
    (s.center - start).dot(delta) / delta.length_squared()
}

/// Whether two spheres meet (inclusive: touching counts).
pub fn sphere_sphere(a: &Sphere, b: &Sphere) -> bool {
    let r = a.radius + b.radius;
    a.center.distance_squared(b.center) <= r * r
}

/// Whether a sphere meets a box (closest-point distance ≤ radius).
pub fn sphere_bbox(s: &Sphere, b: &BBox) -> bool {
    rw_core::world_walk::sphere_meets_bbox(s, b)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// R-LT-3: NaN input is never a hit.
    #[test]
    fn nan_line_is_no_hit() {
        let n = V3d::splat(f32::NAN);
        assert!(line_triangle(n, V3d::Z, V3d::ZERO, V3d::X, V3d::Y).is_none());
        assert!(line_triangle(V3d::Z, n, V3d::ZERO, V3d::X, V3d::Y).is_none());
    }

    /// `sphere_triangle_with_normal` with the normal computed ahead (and stored as the
    /// per-slot structure stores it: NaN x for `None`) answers exactly as `sphere_triangle`:
    /// hit or not, normal and distance bits. Exact tangency at a vertex, an edge and the face
    /// is a hit (R-ST-4, worked out by hand: the points are at distance exactly r).
    #[test]
    fn precomputed_normal_is_bit_identical() {
        let t = [
            V3d::new(0.0, 0.0, 0.0),
            V3d::new(4.0, 0.0, 0.0),
            V3d::new(0.0, 4.0, 0.0),
        ];
        let at = |c: V3d, r: f32| Sphere {
            center: c,
            radius: r,
        };
        let tangent = [
            at(V3d::new(-2.0, 0.0, 0.0), 2.0), // vertex v0
            at(V3d::new(2.0, -3.0, 0.0), 3.0), // edge v0v1
            at(V3d::new(1.0, 1.0, 2.0), 2.0),  // face
            at(V3d::new(1.0, 1.0, -2.0), 2.0), // face, other side
        ];
        for s in &tangent {
            let h = sphere_triangle(s, t[0], t[1], t[2]).expect("tangent is a hit");
            assert_eq!(h.distance.abs(), if s.center.z == 0.0 { 0.0 } else { 2.0 });
        }
        let nan = V3d::splat(f32::NAN);
        let inf = V3d::new(f32::INFINITY, 0.0, 0.0);
        let huge = V3d::new(3e38, -3e38, 3e38);
        let tris = [
            t,
            [t[0], t[0], t[0]],
            [t[0], t[1], V3d::new(8.0, 0.0, 0.0)],
            [nan, t[1], t[2]],
            [inf, t[1], t[2]],
            [huge, t[1], t[2]],
            [huge, -huge, t[2]],
            [t[0], t[1], V3d::new(0.0, 4e-30, 0.0)],
            [t[2], t[1], t[0]],
        ];
        let mut spheres = tangent.to_vec();
        spheres.extend([
            at(V3d::ZERO, 3.0),
            at(V3d::new(1.0, 1.0, 2.0 + 1e-6), 2.0),
            at(V3d::new(3e38, -3e38, 0.0), 1e38),
            at(V3d::ZERO, 0.0),
            at(V3d::new(2.0, 0.0, 0.0), 3e38),
        ]);
        let bits = |h: Option<SphereTriangleHit>| {
            h.map(|h| (h.normal.to_array().map(f32::to_bits), h.distance.to_bits()))
        };
        let mut hits = 0;
        for v in &tris {
            let stored = sphere_triangle_normal(v[0], v[1], v[2]).unwrap_or(V3d::NAN);
            let nh = (!stored.x.is_nan()).then_some(stored);
            for s in &spheres {
                let want = bits(sphere_triangle(s, v[0], v[1], v[2]));
                assert_eq!(
                    bits(sphere_triangle_with_normal(s, v, nh)),
                    want,
                    "{v:?} {s:?}"
                );
                hits += usize::from(want.is_some());
            }
        }
        assert!(hits >= 10, "{hits}");
    }
}
