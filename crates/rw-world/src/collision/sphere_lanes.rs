//! A four-lane pre-filter for `RtIntersectionSphereTriangle` (R-ST-2) over the leaves of a
//! sector's [`super::accel::Accel`] (RenderWare has no equivalent; an in-memory speed-up).
//!
//! Four triangles are stored lane by lane (their vertices; `+∞` in padding lanes), 36 bytes
//! a triangle like the scalar copy, so the filter reads no more memory than the scalar
//! test did. [`SphereGroup::candidates`] rejects a lane only when the scalar test
//! certainly returns `None`: step 1, the axis reject, as "all three `v − c` components of
//! an axis `> r`" (or all `< −r`), with `v − c` computed as in the scalar test. That is the
//! scalar `min > r` whenever no component is NaN, and rejects nothing otherwise. Every lane
//! that stays is given to the scalar test itself, with its vertices read back from the
//! lanes ([`SphereGroup::triangle`], the same bits), so hits, normals and distances are
//! exactly those of [`sphere_triangle`](crate::intersection::sphere_triangle).

use glam::Vec4;
use rw_core::types::{Sphere, V3d};

/// Four triangles lane by lane: `v[3·i + a]` is axis `a` of vertex `i` (144 bytes).
#[derive(Debug, Clone, Copy)]
#[repr(C, align(16))]
pub(crate) struct SphereGroup {
    v: [Vec4; 9],
}

impl SphereGroup {
    /// The group of up to four triangles (more are ignored); missing lanes are padding at
    /// `+∞`, never a candidate of a finite sphere.
    pub(crate) fn new(tris: &[[V3d; 3]]) -> SphereGroup {
        let mut g = SphereGroup {
            v: [Vec4::splat(f32::INFINITY); 9],
        };
        for (k, t) in tris.iter().take(4).enumerate() {
            for (i, v) in t.iter().enumerate() {
                for a in 0..3 {
                    g.v[3 * i + a][k] = v[a];
                }
            }
        }
        g
    }

    /// The vertices of lane `k` (`k < 4`), as given to [`SphereGroup::new`].
    #[inline]
    pub(crate) fn triangle(&self, k: usize) -> [V3d; 3] {
        let v = &self.v;
        [
            V3d::new(v[0][k], v[1][k], v[2][k]),
            V3d::new(v[3][k], v[4][k], v[5][k]),
            V3d::new(v[6][k], v[7][k], v[8][k]),
        ]
    }

    /// Bit `k` set: lane `k` may be hit by `s` (step 1 of R-ST-2 did not reject it).
    #[inline]
    pub(crate) fn candidates(&self, s: &Sphere) -> u32 {
        let r = Vec4::splat(s.radius);
        let nr = Vec4::splat(-s.radius);
        let c = [
            Vec4::splat(s.center.x),
            Vec4::splat(s.center.y),
            Vec4::splat(s.center.z),
        ];
        let d = |i: usize, a: usize| self.v[3 * i + a] - c[a];
        let (ax, ay, az) = (d(0, 0), d(0, 1), d(0, 2));
        let (bx, by, bz) = (d(1, 0), d(1, 1), d(1, 2));
        let (cx, cy, cz) = (d(2, 0), d(2, 1), d(2, 2));
        let above = (ax.cmpgt(r) & bx.cmpgt(r) & cx.cmpgt(r))
            | (ay.cmpgt(r) & by.cmpgt(r) & cy.cmpgt(r))
            | (az.cmpgt(r) & bz.cmpgt(r) & cz.cmpgt(r));
        let below = (ax.cmplt(nr) & bx.cmplt(nr) & cx.cmplt(nr))
            | (ay.cmplt(nr) & by.cmplt(nr) & cy.cmplt(nr))
            | (az.cmplt(nr) & bz.cmplt(nr) & cz.cmplt(nr));
        let far = above | below;
        !far.bitmask() & 0xf
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::intersection::sphere_triangle;

    struct Rng(u64);
    impl Rng {
        fn unit(&mut self) -> f32 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 40) as f32 / (1u64 << 24) as f32
        }
        fn v(&mut self, s: f32) -> V3d {
            V3d::new(self.unit() * s, self.unit() * s, self.unit() * s)
        }
    }

    /// The lanes give back the vertices bit for bit; a lane the filter drops is never a
    /// scalar hit; padding lanes are never candidates.
    fn check(tris: &[[V3d; 3]], spheres: &[Sphere]) -> (usize, usize) {
        let (mut kept, mut dropped) = (0, 0);
        for chunk in tris.chunks(4) {
            let g = SphereGroup::new(chunk);
            for (k, t) in chunk.iter().enumerate() {
                let back = g.triangle(k).map(|v| v.to_array().map(f32::to_bits));
                assert_eq!(back, t.map(|v| v.to_array().map(f32::to_bits)));
            }
            for s in spheres {
                let m = g.candidates(s);
                assert_eq!(m >> chunk.len(), 0, "padding lanes are never candidates");
                for (k, t) in chunk.iter().enumerate() {
                    let hit = sphere_triangle(s, t[0], t[1], t[2]);
                    if m & (1 << k) == 0 {
                        assert!(hit.is_none(), "dropped a hit: {t:?} {s:?}");
                        dropped += 1;
                    } else {
                        kept += 1;
                    }
                }
            }
        }
        (kept, dropped)
    }

    #[test]
    fn random_triangles_never_lose_a_hit() {
        let mut rng = Rng(0x1234_5678_9abc_def1);
        let tris: Vec<[V3d; 3]> = (0..400)
            .map(|_| {
                let o = rng.v(20.0);
                [o, o + rng.v(4.0), o + rng.v(4.0)]
            })
            .collect();
        let spheres: Vec<Sphere> = (0..60)
            .map(|_| Sphere {
                center: rng.v(24.0),
                radius: rng.unit() * 5.0,
            })
            .collect();
        let (kept, dropped) = check(&tris, &spheres);
        let hits: usize = spheres
            .iter()
            .map(|s| {
                tris.iter()
                    .filter(|t| sphere_triangle(s, t[0], t[1], t[2]).is_some())
                    .count()
            })
            .sum();
        assert!(hits > 100, "{hits} hits");
        assert!(
            kept >= hits && dropped > kept,
            "{kept} kept, {dropped} dropped"
        );
    }

    /// Exact tangency at a vertex, an edge and the face (R-ST-4: `≤ r` is a hit, and
    /// `v − c = ±r` exactly at the step-1 boundary), in all lanes; degenerate, NaN,
    /// infinite and huge triangles.
    #[test]
    fn edge_cases_match_the_scalar_test() {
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
            at(V3d::new(-2.0, 0.0, 0.0), 2.0), // vertex v0, exactly
            at(V3d::new(2.0, -3.0, 0.0), 3.0), // edge v0v1, exactly
            at(V3d::new(1.0, 1.0, 2.0), 2.0),  // face, exactly
            at(V3d::new(1.0, 1.0, -2.0), 2.0), // face, other side
            at(V3d::new(6.0, 0.0, 0.0), 2.0),  // vertex v1
        ];
        for s in &tangent {
            assert!(sphere_triangle(s, t[0], t[1], t[2]).is_some(), "{s:?}");
            for k in 0..4 {
                let mut tris = vec![[V3d::splat(100.0); 3]; k];
                tris.push(t);
                let g = SphereGroup::new(&tris);
                assert_eq!(g.candidates(s) & (1 << k), 1 << k, "lane {k}: {s:?}");
            }
        }
        // Just outside: a miss that the filter drops (all three `z − c.z < −r`).
        let out = at(V3d::new(1.0, 1.0, 2.0 + 1e-6), 2.0);
        assert!(sphere_triangle(&out, t[0], t[1], t[2]).is_none());
        assert_eq!(SphereGroup::new(&[t]).candidates(&out), 0);
        let nan = V3d::splat(f32::NAN);
        let inf = V3d::new(f32::INFINITY, 0.0, 0.0);
        let huge = V3d::new(3e38, -3e38, 3e38);
        let bad = [
            [t[0], t[0], t[0]],                    // a point
            [t[0], t[1], V3d::new(8.0, 0.0, 0.0)], // collinear
            [nan, t[1], t[2]],
            [t[0], nan, t[2]],
            [inf, t[1], t[2]],
            [huge, t[1], t[2]],
            [huge, -huge, t[2]],
            [t[0], t[1], V3d::new(0.0, 4e-30, 0.0)], // tiny, normal underflows
        ];
        let spheres = [
            at(V3d::ZERO, 3.0),
            at(V3d::new(1.0, 1.0, 0.0), 1e-3),
            at(V3d::new(3e38, -3e38, 0.0), 1e38),
            at(V3d::ZERO, 0.0),
            at(V3d::new(2.0, 0.0, 0.0), 3e38),
        ];
        let mut all: Vec<[V3d; 3]> = bad.to_vec();
        all.extend([t; 3]);
        let (kept, _) = check(&all, &spheres);
        assert!(kept > 0);
        // A NaN vertex is not rejected by the filter (the scalar test rejects it).
        assert_eq!(SphereGroup::new(&bad[2..3]).candidates(&spheres[0]), 1);
    }
}
