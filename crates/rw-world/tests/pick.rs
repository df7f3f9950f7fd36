//! RtPick acceptance tests (spec ch27-29 §3.12, §7 T21–T23).

mod common;

use std::ops::ControlFlow;

use common::{assert_v3_close, geometry_of};
use rw_core::atomic::{Interpolator, COLLISION_TEST};
use rw_core::frustum::{CameraProjection, CameraView};
use rw_core::geometry::Geometry;
use rw_core::types::{BBox, RwMatrix, Sphere, V2d, V3d};
use rw_core::world::World;
use rw_core::world_walk::WorldWalk;
use rw_world::collision::{atomic_for_all_intersections, Intersection, Line, WorldAtomic};
use rw_world::pick::{
    camera_calc_pixel_ray, camera_pick_atomic_on_pixel, camera_pick_atomic_on_pixel_precise,
    pick_atomic_on_line_by_triangles, world_pick_atomic_on_line, PickOptions,
};

fn t21_view() -> CameraView {
    CameraView {
        view_window: V2d::new(0.5, 0.5),
        view_offset: V2d::ZERO,
        near: 1.0,
        far: 100.0,
        projection: CameraProjection::Perspective,
    }
}

/// T21 (R-PICK-1): pixel rays from the near to the far plane; (0,0) top-left.
#[test]
fn t21_r_pick_1_camera_calc_pixel_ray() {
    let id = RwMatrix::IDENTITY;
    let (r, u, a) = (V3d::X, V3d::Y, V3d::Z);
    let ray = |x: f32, y: f32| {
        camera_calc_pixel_ray(&id, &t21_view(), (640, 480), V2d::new(x, y)).unwrap()
    };
    let c = ray(320.0, 240.0);
    assert_v3_close(c.start, V3d::new(0.0, 0.0, 1.0), "centre start");
    assert_v3_close(c.end, V3d::new(0.0, 0.0, 100.0), "centre end");
    let tl = ray(0.0, 0.0);
    assert_v3_close(tl.start, a + u * 0.5 + r * 0.5, "top-left start");
    assert_v3_close(tl.end, (a + u * 0.5 + r * 0.5) * 100.0, "top-left end");
    let br = ray(640.0, 480.0);
    assert_v3_close(br.start, a - u * 0.5 - r * 0.5, "bottom-right start");
    assert_v3_close(br.end, (a - u * 0.5 - r * 0.5) * 100.0, "bottom-right end");
    for l in [c, tl, br] {
        common::assert_close(l.start.dot(a), 1.0, "near plane");
        common::assert_close(l.end.dot(a), 100.0, "far plane");
    }
    // Parallel projection: parallel rays along `at`.
    let mut v = t21_view();
    v.projection = CameraProjection::Parallel;
    let p = camera_calc_pixel_ray(&id, &v, (640, 480), V2d::new(0.0, 0.0)).unwrap();
    assert_v3_close((p.end - p.start).normalize(), a, "parallel ray direction");
    // Bad input: zero raster, NaN pixel.
    assert!(camera_calc_pixel_ray(&id, &t21_view(), (0, 480), V2d::ZERO).is_err());
    assert!(camera_calc_pixel_ray(&id, &t21_view(), (640, 480), V2d::splat(f32::NAN)).is_err());
}

fn world() -> World {
    World::new(BBox {
        sup: V3d::splat(200.0),
        inf: V3d::splat(-200.0),
    })
}

fn wa(c: [f32; 3], r: f32, flags: u32) -> WorldAtomic {
    WorldAtomic {
        sphere: Sphere {
            center: V3d::from(c),
            radius: r,
        },
        flags,
    }
}

/// A torus around the z axis (major radius 3, minor 1): its hole lets the z axis through.
fn torus() -> Geometry {
    let (n, m) = (16usize, 8usize);
    let p = |i: usize, j: usize| {
        let (u, v) = (
            i as f32 / n as f32 * std::f32::consts::TAU,
            j as f32 / m as f32 * std::f32::consts::TAU,
        );
        let r = 3.0 + v.cos();
        V3d::new(r * u.cos(), r * u.sin(), v.sin())
    };
    let mut tris = Vec::new();
    for i in 0..n {
        for j in 0..m {
            let (a, b, c, d) = (p(i, j), p(i + 1, j), p(i + 1, j + 1), p(i, j + 1));
            tris.push([a, b, c]);
            tris.push([a, c, d]);
        }
    }
    geometry_of(&tris)
}

/// A 2×2 square in z = 0 facing −z (towards a camera on the −z side).
fn square() -> Geometry {
    let v = |x: f32, y: f32| V3d::new(x, y, 0.0);
    geometry_of(&[
        [v(-1.0, -1.0), v(-1.0, 1.0), v(1.0, -1.0)],
        [v(1.0, -1.0), v(-1.0, 1.0), v(1.0, 1.0)],
    ])
}

/// T22 (R-PICK-2, R-ATOM-1, L5199): sphere picking: nearest flagged atomic; misses → None;
/// a torus whose sphere is on the line is picked although the line passes its hole.
#[test]
fn t22_r_pick_2_world_pick_atomic_on_line() {
    let w = world();
    let walk = WorldWalk::new(&w);
    let (p1, p2) = (0usize, 1usize);
    let atomics = vec![
        wa([0.0, 0.0, 20.0], 1.0, COLLISION_TEST),
        wa([0.0, 0.0, 50.0], 1.0, COLLISION_TEST),
        wa([0.0, 0.0, 10.0], 1.0, 0),
    ];
    let l = Line::new(V3d::new(0.0, 0.0, 1.0), V3d::new(0.0, 0.0, 100.0));
    let got = world_pick_atomic_on_line(&walk, &atomics, &l, PickOptions::default()).unwrap();
    assert_eq!(got.map(|g| g.0), Some(p1));
    common::assert_close(got.unwrap().1, 19.0 / 99.0, "centre projection");
    let miss = Line::new(V3d::new(5.0, 0.0, 1.0), V3d::new(5.0, 0.0, 100.0));
    assert_eq!(
        world_pick_atomic_on_line(&walk, &atomics, &miss, PickOptions::default()).unwrap(),
        None
    );
    let early = PickOptions {
        sdk_sector_early_out: true,
    };
    assert_eq!(
        world_pick_atomic_on_line(&walk, &atomics, &l, early)
            .unwrap()
            .map(|g| g.0),
        Some(p1)
    );
    // The torus replaces P1: bounding sphere (0,0,20) r 4.
    let mut with_torus = atomics.clone();
    with_torus[p1] = wa([0.0, 0.0, 20.0], 4.0, COLLISION_TEST);
    assert_eq!(
        world_pick_atomic_on_line(&walk, &with_torus, &l, PickOptions::default())
            .unwrap()
            .map(|g| g.0),
        Some(p1)
    );
    let _ = p2;
}

/// T23 (R-PICK-3,4): camera picking equals line picking on the pixel ray; a camera in no
/// world picks nothing; triangle mode sees through the torus hole to P2.
#[test]
fn t23_r_pick_3_4_camera_and_triangle_picking() {
    let w = world();
    let walk = WorldWalk::new(&w);
    let torus = torus();
    let square = square();
    let ltms = [
        RwMatrix::translation(V3d::new(0.0, 0.0, 20.0)),
        RwMatrix::translation(V3d::new(0.0, 0.0, 50.0)),
    ];
    let geoms = [&torus, &square];
    let mut atomics: Vec<WorldAtomic> = (0..2)
        .map(|i| {
            let s = geoms[i].morph_targets[0].calc_bounding_sphere();
            WorldAtomic {
                sphere: Sphere {
                    center: ltms[i].transform_point(s.center),
                    radius: s.radius,
                },
                flags: COLLISION_TEST,
            }
        })
        .collect();
    atomics.push(wa([0.0, 0.0, 10.0], 1.0, 0));
    let cam = RwMatrix::IDENTITY;
    let px = V2d::new(320.0, 240.0);
    let by_pixel =
        camera_pick_atomic_on_pixel(Some(&walk), &atomics, &cam, &t21_view(), (640, 480), px)
            .unwrap();
    let ray = camera_calc_pixel_ray(&cam, &t21_view(), (640, 480), px).unwrap();
    let by_line = world_pick_atomic_on_line(&walk, &atomics, &ray, PickOptions::default()).unwrap();
    assert_eq!(by_pixel, by_line);
    assert_eq!(
        by_pixel.map(|p| p.0),
        Some(0),
        "the torus by bounding sphere"
    );
    assert_eq!(
        camera_pick_atomic_on_pixel(None, &atomics, &cam, &t21_view(), (640, 480), px).unwrap(),
        None
    );
    let nearest = |i: usize, l: &Line| {
        let mut best: Option<f32> = None;
        if i < 2 {
            atomic_for_all_intersections(
                geoms[i],
                &ltms[i],
                &Interpolator::default(),
                &Intersection::Line(*l),
                |_, d| {
                    best = Some(best.map_or(d, |b| b.min(d)));
                    ControlFlow::Continue(())
                },
            )?;
        }
        Ok(best)
    };
    let precise = pick_atomic_on_line_by_triangles(&walk, &atomics, &ray, nearest).unwrap();
    assert_eq!(precise.map(|p| p.0), Some(1), "through the hole to P2");
    common::assert_close(precise.unwrap().1, 49.0 / 99.0, "P2's square at z = 50");
    let precise_px = camera_pick_atomic_on_pixel_precise(
        Some(&walk),
        &atomics,
        &cam,
        &t21_view(),
        (640, 480),
        px,
        nearest,
    )
    .unwrap();
    assert_eq!(precise_px, precise);
    // Off-centre pixel through the torus body: the torus wins by triangles too.
    let body = Line::new(V3d::new(3.0, 0.0, 1.0), V3d::new(3.0, 0.0, 100.0));
    let p = pick_atomic_on_line_by_triangles(&walk, &atomics, &body, nearest).unwrap();
    assert_eq!(p.map(|p| p.0), Some(0));
}
