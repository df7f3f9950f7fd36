//! `rwkit collide FILE (--line X,Y,Z:X,Y,Z | --sphere X,Y,Z,R | --box X,Y,Z:X,Y,Z) [--json]`:
//! every triangle hit, in callback order (`RpCollisionWorldForAllIntersections` for a world,
//! `RpAtomicForAllIntersections` per atomic for a clump).

use std::fmt::Write as _;
use std::io::Write as _;
use std::ops::ControlFlow;
use std::path::Path;

use rw_core::types::{BBox, Sphere, V3d};
use rw_core::{Object, RwFile};
use rw_world::collision::{self, CollisionWorld, Intersection, Line};
use rw_world::intersection::bbox_triangle;
use serde_json::{json, Value};

/// Parses `X,Y,Z`.
pub fn parse_v3(s: &str) -> Result<V3d, String> {
    let v: Vec<f32> = s
        .split(',')
        .map(|x| x.trim().parse::<f32>().map_err(|e| format!("{s:?}: {e}")))
        .collect::<Result<_, _>>()?;
    match v[..] {
        [x, y, z] if x.is_finite() && y.is_finite() && z.is_finite() => Ok(V3d::new(x, y, z)),
        _ => Err(format!("{s:?}: expected three finite numbers X,Y,Z")),
    }
}

/// Parses `A:B` into two vectors.
pub fn parse_pair(s: &str) -> Result<(V3d, V3d), String> {
    let (a, b) = s
        .split_once(':')
        .ok_or_else(|| format!("{s:?}: expected X,Y,Z:X,Y,Z"))?;
    Ok((parse_v3(a)?, parse_v3(b)?))
}

/// The primitive from the command-line options (exactly one must be given).
pub fn primitive(
    line: Option<&str>,
    sphere: Option<&str>,
    bbox: Option<&str>,
) -> Result<Intersection, String> {
    match (line, sphere, bbox) {
        (Some(l), None, None) => {
            let (a, b) = parse_pair(l)?;
            Ok(Intersection::Line(Line::new(a, b)))
        }
        (None, Some(s), None) => {
            let v: Vec<f32> = s
                .split(',')
                .map(|x| x.trim().parse::<f32>().map_err(|e| format!("{s:?}: {e}")))
                .collect::<Result<_, _>>()?;
            match v[..] {
                [x, y, z, r] if v.iter().all(|f| f.is_finite()) && r >= 0.0 => {
                    Ok(Intersection::Sphere(Sphere {
                        center: V3d::new(x, y, z),
                        radius: r,
                    }))
                }
                _ => Err(format!("--sphere {s:?}: expected X,Y,Z,R with R ≥ 0")),
            }
        }
        (None, None, Some(b)) => {
            let (a, c) = parse_pair(b)?;
            Ok(Intersection::Box(BBox {
                sup: a.max(c),
                inf: a.min(c),
            }))
        }
        _ => Err("give exactly one of --line, --sphere, --box".into()),
    }
}

fn v(p: V3d) -> Value {
    json!([p.x, p.y, p.z])
}

/// One reported triangle.
pub struct Hit {
    /// `("sector", i)` or `("atomic", i)`.
    pub owner: (&'static str, usize),
    /// Triangle index in the owner.
    pub triangle: usize,
    /// Callback distance (§3.2).
    pub distance: f32,
    /// Unit normal.
    pub normal: V3d,
    /// The vertices (world space for sectors, object space for atomics).
    pub vertices: [V3d; 3],
}

/// What `collide` found.
pub struct Report {
    /// "world" or "clump".
    pub kind: &'static str,
    /// Whether the world had no collision data and it was built in memory.
    pub built: bool,
    /// Hits in callback order.
    pub hits: Vec<Hit>,
}

/// Reads `path` with every plugin attached (RpCollision among them).
pub fn read(path: &Path) -> Result<RwFile, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(RwFile::read(&bytes, &crate::plugins::engine()?)
        .map_err(|e| format!("{}: {e}", path.display()))?
        .file)
}

/// Runs the query on the file's world or clump.
pub fn collide(path: &Path, q: &Intersection) -> Result<Report, String> {
    let file = read(path)?;
    for o in file.objects {
        match o {
            Object::World(mut w) => {
                let built = !collision::world_query_data(&w);
                if built {
                    collision::world_build_data(&mut w).map_err(|e| e.to_string())?;
                }
                let mut hits = Vec::new();
                CollisionWorld::new(&w)
                    .for_all_intersections(q, |s, t, d| {
                        hits.push(Hit {
                            owner: ("sector", s.index()),
                            triangle: t.index,
                            distance: d,
                            normal: t.normal,
                            vertices: t.vertices,
                        });
                        ControlFlow::Continue(())
                    })
                    .map_err(|e| e.to_string())?;
                return Ok(Report {
                    kind: "world",
                    built,
                    hits,
                });
            }
            Object::Clump(mut c) => {
                c.sync_dirty();
                let mut hits = Vec::new();
                for i in 0..c.atomics.len() {
                    if let Intersection::Box(b) = q {
                        // RpAtomicForAllIntersections has no BOX (R-CB-7): test the
                        // world-space triangles with RtIntersectionBBoxTriangle instead.
                        let frame = rw_core::frame::FrameId(c.atomics[i].frame.max(0) as u32);
                        let ltm = c.frames.get_ltm(frame).map_err(|e| e.to_string())?;
                        let Some(g) = c.atomic_geometry(i) else {
                            continue;
                        };
                        let Some(mt) = g.morph_targets.first() else {
                            continue;
                        };
                        for (k, t) in g.triangles.iter().enumerate() {
                            let Some(p) = t
                                .vertices
                                .iter()
                                .map(|&x| mt.vertices.get(usize::from(x)).copied())
                                .collect::<Option<Vec<V3d>>>()
                            else {
                                continue;
                            };
                            let w: Vec<V3d> = p.iter().map(|&x| ltm.transform_point(x)).collect();
                            if bbox_triangle(b, w[0], w[1], w[2]) {
                                hits.push(Hit {
                                    owner: ("atomic", i),
                                    triangle: k,
                                    distance: 0.0,
                                    normal: (p[1] - p[0]).cross(p[2] - p[0]).normalize_or_zero(),
                                    vertices: [p[0], p[1], p[2]],
                                });
                            }
                        }
                        continue;
                    }
                    collision::clump_atomic_for_all_intersections(&mut c, i, q, |t, d| {
                        hits.push(Hit {
                            owner: ("atomic", i),
                            triangle: t.index,
                            distance: d,
                            normal: t.normal,
                            vertices: t.vertices,
                        });
                        ControlFlow::Continue(())
                    })
                    .map_err(|e| e.to_string())?;
                }
                return Ok(Report {
                    kind: "clump",
                    built: false,
                    hits,
                });
            }
            _ => {}
        }
    }
    Err(format!("{}: no world or clump in the file", path.display()))
}

/// The JSON form: `{"kind","built_collision_data","hits":[{"sector"|"atomic","triangle",
/// "distance","normal","vertices"}]}`.
pub fn to_json(r: &Report) -> Value {
    let hits: Vec<Value> = r
        .hits
        .iter()
        .map(|h| {
            let mut o = json!({
                "triangle": h.triangle,
                "distance": h.distance,
                "normal": v(h.normal),
                "vertices": [v(h.vertices[0]), v(h.vertices[1]), v(h.vertices[2])],
            });
            o[h.owner.0] = json!(h.owner.1);
            o
        })
        .collect();
    json!({"kind": r.kind, "built_collision_data": r.built, "hits": hits})
}

/// The `collide` subcommand.
pub fn run(
    file: &Path,
    line: Option<&str>,
    sphere: Option<&str>,
    bbox: Option<&str>,
    as_json: bool,
) -> Result<(), String> {
    let q = primitive(line, sphere, bbox)?;
    let r = collide(file, &q)?;
    let mut out = String::new();
    if as_json {
        out = serde_json::to_string_pretty(&to_json(&r)).map_err(|e| e.to_string())?;
        out.push('\n');
    } else {
        if r.built {
            out.push_str("(the world had no collision data: built in memory)\n");
        }
        let _ = writeln!(out, "{} hit(s)", r.hits.len());
        for h in &r.hits {
            let [a, b, c] = h.vertices;
            let _ = writeln!(
                out,
                "{} {} triangle {} distance {} normal {} vertices {} {} {}",
                h.owner.0, h.owner.1, h.triangle, h.distance, h.normal, a, b, c
            );
        }
    }
    std::io::stdout()
        .write_all(out.as_bytes())
        .map_err(|e| e.to_string())
}
