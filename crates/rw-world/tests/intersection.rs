//! RtIntersection acceptance tests (spec ch27-29 §3.4–3.6, §7 T1–T6). Expected values are
//! the spec's literals.

mod common;

use common::assert_close;
use rw_core::types::{BBox, Sphere, V3d};
use rw_world::intersection::{bbox_triangle, line_triangle, sphere_triangle};

const V0: V3d = V3d::new(0.0, 0.0, 0.0);
const V1: V3d = V3d::new(1.0, 0.0, 0.0);
const V2: V3d = V3d::new(0.0, 1.0, 0.0);

/// T1 (R-LT-1,2,4): the basic front-face hit at distance 0.5.
#[test]
fn t1_r_lt_1_2_4_line_hits_front_face_at_half() {
    let d = line_triangle(
        V3d::new(0.25, 0.25, 1.0),
        V3d::new(0.0, 0.0, -2.0),
        V0,
        V1,
        V2,
    );
    assert_eq!(d, Some(0.5));
}

/// T2 (R-LT-1,5): back faces are culled; two-sided tests are two calls.
#[test]
fn t2_r_lt_1_5_back_face_culling_and_two_sided_calls() {
    let s = V3d::new(0.25, 0.25, -1.0);
    assert_eq!(
        line_triangle(s, V3d::new(0.0, 0.0, 2.0), V0, V1, V2),
        None,
        "back face"
    );
    let s = V3d::new(0.25, 0.25, 1.0);
    let d = V3d::new(0.0, 0.0, -2.0);
    assert_eq!(
        line_triangle(s, d, V0, V2, V1),
        None,
        "reversed winding is a back face"
    );
    assert_eq!(
        line_triangle(s + d, -d, V0, V2, V1),
        Some(0.5),
        "reversed line: 1 − 0.5"
    );
    let d4 = V3d::new(0.0, 0.0, -4.0);
    assert_eq!(line_triangle(s, d4, V0, V1, V2), Some(0.25));
    assert_eq!(line_triangle(s + d4, -d4, V0, V2, V1), Some(0.75));
}

/// T3 (§3.2): the seed's 10-unit line hitting a plane 7 units along gives 0.7.
#[test]
fn t3_parametric_distance_seed_example() {
    let (a, b, c) = (
        V3d::new(0.0, 0.0, 3.0),
        V3d::new(1.0, 0.0, 3.0),
        V3d::new(0.0, 1.0, 3.0),
    );
    let d = line_triangle(V3d::new(0.2, 0.2, 10.0), V3d::new(0.0, 0.0, -10.0), a, b, c).unwrap();
    assert_close(d, 0.7, "distance");
}

/// T4 (R-LT-1,2): outside the triangle, too short, parallel → no hit.
#[test]
fn t4_r_lt_1_2_misses() {
    let s = V3d::new(0.25, 0.25, 1.0);
    assert_eq!(
        line_triangle(
            V3d::new(0.8, 0.8, 1.0),
            V3d::new(0.0, 0.0, -2.0),
            V0,
            V1,
            V2
        ),
        None
    );
    assert_eq!(line_triangle(s, V3d::new(0.0, 0.0, -0.5), V0, V1, V2), None);
    assert_eq!(line_triangle(s, V3d::new(1.0, 0.0, 0.0), V0, V1, V2), None);
}

/// R-LT-2/4: the tolerances: a hit 1e-6 beyond the line's end (t = 1 + 1e-6) still counts,
/// one at t = 1.001 does not; an edge hit 1e-6 outside the triangle counts.
#[test]
fn r_lt_2_4_tolerances_are_inclusive() {
    let d = V3d::new(0.0, 0.0, -1.0);
    assert!(line_triangle(V3d::new(0.25, 0.25, 1.000001), d, V0, V1, V2).is_some());
    assert!(line_triangle(V3d::new(0.25, 0.25, 1.001), d, V0, V1, V2).is_none());
    assert!(line_triangle(V3d::new(-0.000001, 0.5, 1.0), d, V0, V1, V2).is_some());
    assert!(line_triangle(V3d::new(-0.01, 0.5, 1.0), d, V0, V1, V2).is_none());
}

/// T5 (R-ST-1..3): two-sided sphere test with signed, unnormalised distance.
#[test]
fn t5_r_st_1_3_sphere_triangle() {
    let s = |c: V3d| Sphere {
        center: c,
        radius: 1.0,
    };
    let h = sphere_triangle(&s(V3d::new(0.25, 0.25, 0.5)), V0, V1, V2).unwrap();
    assert_eq!(h.normal, V3d::Z);
    assert_close(h.distance, 0.5, "front");
    let h = sphere_triangle(&s(V3d::new(0.25, 0.25, -0.5)), V0, V1, V2).unwrap();
    assert_eq!(h.normal, V3d::Z);
    assert_close(h.distance, -0.5, "behind");
    assert!(sphere_triangle(&s(V3d::new(0.25, 0.25, 2.0)), V0, V1, V2).is_none());
    assert!(sphere_triangle(&s(V3d::new(5.0, 5.0, 0.0)), V0, V1, V2).is_none());
    let deg = (V0, V1, V3d::new(2.0, 0.0, 0.0));
    assert!(sphere_triangle(&s(V3d::new(1.0, 0.0, 0.0)), deg.0, deg.1, deg.2).is_none());
    assert!(sphere_triangle(
        &Sphere {
            center: V0,
            radius: 100.0
        },
        deg.0,
        deg.1,
        deg.2
    )
    .is_none());
}

/// R-ST-2 steps 6/7: a sphere near the plane but beyond a vertex or an edge is rejected; one
/// touching an edge from outside is accepted.
#[test]
fn r_st_2_vertex_and_edge_separation() {
    // Beyond vertex v1 = (1,0,0), in the plane: nearest vertex v1, both others further along.
    let far_vertex = Sphere {
        center: V3d::new(1.8, -0.8, 0.0),
        radius: 1.0,
    };
    assert!(sphere_triangle(&far_vertex, V0, V1, V2).is_none());
    // Beyond the hypotenuse x + y = 1 by 1.5/√2 ≈ 1.06 > 1, between its ends.
    let far_edge = Sphere {
        center: V3d::new(1.25, 1.25, 0.0),
        radius: 1.0,
    };
    assert!(sphere_triangle(&far_edge, V0, V1, V2).is_none());
    // 0.5 beyond the edge y = 0 (radius 1): accepted.
    let near_edge = Sphere {
        center: V3d::new(0.5, -0.5, 0.0),
        radius: 1.0,
    };
    assert!(sphere_triangle(&near_edge, V0, V1, V2).is_some());
}

/// R-ST-5: a triangle wholly inside the cube of half-edge 0.57·r about the centre is hit.
#[test]
fn r_st_5_triangle_inside_the_inner_cube_is_reported() {
    let s = Sphere {
        center: V3d::new(10.0, 10.0, 10.0),
        radius: 1.0,
    };
    let h = 0.57;
    let c = s.center;
    let hit = sphere_triangle(
        &s,
        c + V3d::new(-h, -h, -h),
        c + V3d::new(h, -h, h),
        c + V3d::new(-h, h, h),
    );
    assert!(hit.is_some());
}

/// T6 (R-BT-1..3): box–triangle.
#[test]
fn t6_r_bt_1_3_box_triangle() {
    let b = BBox {
        sup: V3d::splat(1.0),
        inf: V3d::splat(-1.0),
    };
    let v = |x: f32, y: f32, z: f32| V3d::new(x, y, z);
    assert!(
        !bbox_triangle(&b, v(2.0, 0.0, 0.0), v(3.0, 0.0, 0.0), v(2.0, 1.0, 0.0)),
        "(a)"
    );
    assert!(
        bbox_triangle(&b, v(1.0, 0.0, 0.0), v(3.0, 0.0, 0.0), v(2.0, 1.0, 0.0)),
        "(b)"
    );
    assert!(
        bbox_triangle(&b, v(-5.0, 0.0, 0.5), v(5.0, 0.0, 0.5), v(5.0, 0.0, 10.0)),
        "(c)"
    );
    assert!(
        bbox_triangle(
            &b,
            v(-10.0, -10.0, 0.0),
            v(10.0, -10.0, 0.0),
            v(0.0, 10.0, 0.0)
        ),
        "(d)"
    );
    // (d) reversed winding: two-sided.
    assert!(bbox_triangle(
        &b,
        v(-10.0, -10.0, 0.0),
        v(0.0, 10.0, 0.0),
        v(10.0, -10.0, 0.0)
    ));
    // R-BT-2: all outside one face even though the triangle's box overlaps on other axes.
    assert!(!bbox_triangle(
        &b,
        v(-5.0, -5.0, 2.0),
        v(5.0, -5.0, 2.0),
        v(0.0, 5.0, 3.0)
    ));
    // A triangle passing beside a box corner: no vertex inside, no edge or diagonal crossing.
    assert!(!bbox_triangle(
        &b,
        v(1.5, -3.0, 0.0),
        v(3.0, 1.5, 0.0),
        v(3.0, -3.0, 0.0)
    ));
}
