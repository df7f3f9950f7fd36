//! `rwkit pick FILE --camera EYE:TARGET [--fov D] --size WxH --pixel X,Y [--json]`: the pixel
//! ray (`RwCameraCalcPixelRay`) and what it picks: for a clump, the atomic by bounding sphere
//! (`RwCameraPickAtomicOnPixel`) and by triangles (R-PICK-4); for a world, the nearest
//! world triangle.

use std::fmt::Write as _;
use std::io::Write as _;
use std::ops::ControlFlow;
use std::path::Path;

use rw_core::frustum::{CameraProjection, CameraView};
use rw_core::types::{BBox, RwMatrix, V2d, V3d};
use rw_core::world::World;
use rw_core::world_walk::WorldWalk;
use rw_core::Object;
use rw_world::collision::{self, CollisionWorld, Intersection, Line};
use rw_world::pick::{
    camera_calc_pixel_ray, pick_atomic_on_line_by_triangles, world_pick_atomic_on_line, PickOptions,
};
use serde_json::{json, Value};

use crate::collide::{parse_pair, read};

/// Camera options.
pub struct CameraArgs<'a> {
    /// `EYE:TARGET`.
    pub camera: &'a str,
    /// Horizontal field of view in degrees.
    pub fov: f32,
    /// `WxH`.
    pub size: &'a str,
    /// `X,Y`.
    pub pixel: &'a str,
    /// Near clip plane.
    pub near: f32,
    /// Far clip plane.
    pub far: f32,
}

/// The camera LTM looking from `eye` at `target` (up ≈ +y), and its view.
pub fn camera(
    eye: V3d,
    target: V3d,
    fov: f32,
    w: u32,
    h: u32,
    near: f32,
    far: f32,
) -> Result<(RwMatrix, CameraView), String> {
    let at = (target - eye)
        .try_normalize()
        .ok_or("--camera: EYE and TARGET coincide")?;
    let hint = if at.y.abs() > 0.999 { V3d::Z } else { V3d::Y };
    // RW's `right` points to the image's left: right = up × at.
    let right = hint.cross(at).normalize();
    let up = at.cross(right);
    if !(fov > 0.0 && fov < 179.0) {
        return Err(format!("--fov {fov}: expected 0 < D < 179 degrees"));
    }
    let wx = (fov.to_radians() * 0.5).tan();
    let view = CameraView {
        view_window: V2d::new(wx, wx * h as f32 / w as f32),
        view_offset: V2d::ZERO,
        near,
        far,
        projection: CameraProjection::Perspective,
    };
    view.validate().map_err(|e| e.to_string())?;
    Ok((RwMatrix::new(right, up, at, eye), view))
}

fn v(p: V3d) -> Value {
    json!([p.x, p.y, p.z])
}

/// The `pick` result as JSON.
pub fn pick(file: &Path, a: &CameraArgs<'_>) -> Result<Value, String> {
    let (eye, target) = parse_pair(a.camera)?;
    let (w, h) = a
        .size
        .split_once(['x', 'X'])
        .and_then(|(w, h)| Some((w.parse::<u32>().ok()?, h.parse::<u32>().ok()?)))
        .filter(|&(w, h)| w > 0 && h > 0)
        .ok_or_else(|| format!("--size {:?}: expected WxH, both > 0", a.size))?;
    let (px, py) = a
        .pixel
        .split_once(',')
        .and_then(|(x, y)| Some((x.trim().parse::<f32>().ok()?, y.trim().parse::<f32>().ok()?)))
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .ok_or_else(|| format!("--pixel {:?}: expected X,Y", a.pixel))?;
    let (ltm, view) = camera(eye, target, a.fov, w, h, a.near, a.far)?;
    let ray =
        camera_calc_pixel_ray(&ltm, &view, (w, h), V2d::new(px, py)).map_err(|e| e.to_string())?;
    let ray_json = json!({"start": v(ray.start), "end": v(ray.end)});
    let file = read(file)?;
    for o in file.objects {
        match o {
            Object::Clump(mut c) => {
                let atomics = collision::clump_world_atomics(&mut c);
                let mut bbox = BBox::initialize(ray.start);
                bbox.add_point(ray.end);
                for at in &atomics {
                    bbox.add_point(at.sphere.center + V3d::splat(at.sphere.radius));
                    bbox.add_point(at.sphere.center - V3d::splat(at.sphere.radius));
                }
                let world = World::new(bbox);
                let walk = WorldWalk::new(&world);
                let by_sphere =
                    world_pick_atomic_on_line(&walk, &atomics, &ray, PickOptions::default())
                        .map_err(|e| e.to_string())?;
                let cell = std::cell::RefCell::new(c);
                let by_tri =
                    pick_atomic_on_line_by_triangles(&walk, &atomics, &ray, |i, l: &Line| {
                        let mut m: Option<f32> = None;
                        collision::clump_atomic_for_all_intersections(
                            &mut cell.borrow_mut(),
                            i,
                            &Intersection::Line(*l),
                            |_, d| {
                                m = Some(m.map_or(d, |x| x.min(d)));
                                ControlFlow::Continue(())
                            },
                        )?;
                        Ok(m)
                    })
                    .map_err(|e| e.to_string())?;
                let pj = |p: Option<(usize, f32)>| {
                    p.map_or(Value::Null, |(i, d)| json!({"atomic": i, "distance": d}))
                };
                return Ok(json!({
                    "kind": "clump",
                    "ray": ray_json,
                    "by_sphere": pj(by_sphere),
                    "by_triangles": pj(by_tri),
                }));
            }
            Object::World(mut wd) => {
                if !collision::world_query_data(&wd) {
                    collision::world_build_data(&mut wd).map_err(|e| e.to_string())?;
                }
                let hit = CollisionWorld::new(&wd)
                    .first_hit(&ray)
                    .map_err(|e| e.to_string())?;
                let hj = hit.map_or(Value::Null, |(s, t, d)| {
                    json!({"sector": s.index(), "triangle": t.index, "distance": d,
                           "point": v(ray.start + ray.delta() * d), "normal": v(t.normal)})
                });
                return Ok(json!({"kind": "world", "ray": ray_json, "triangle": hj}));
            }
            _ => {}
        }
    }
    Err("no world or clump in the file".into())
}

/// The `pick` subcommand.
pub fn run(file: &Path, a: &CameraArgs<'_>, as_json: bool) -> Result<(), String> {
    let r = pick(file, a)?;
    let mut out = String::new();
    if as_json {
        out = serde_json::to_string_pretty(&r).map_err(|e| e.to_string())?;
        out.push('\n');
    } else {
        let _ = writeln!(out, "ray {} → {}", r["ray"]["start"], r["ray"]["end"]);
        let show = |k: &str| match &r[k] {
            Value::Null => "nothing".to_string(),
            x => x.to_string(),
        };
        if r["kind"] == "clump" {
            let _ = writeln!(out, "by bounding sphere: {}", show("by_sphere"));
            let _ = writeln!(out, "by triangles: {}", show("by_triangles"));
        } else {
            let _ = writeln!(out, "nearest triangle: {}", show("triangle"));
        }
    }
    std::io::stdout()
        .write_all(out.as_bytes())
        .map_err(|e| e.to_string())
}
