//! `rwkit morph CLUMP.dff --time T [--json]`: plays every atomic's morph interpolators
//! (RpMorph) from the start for `T` seconds (`RpMorphAtomicAddTime` with the default
//! callback) and prints, per atomic, the current interpolator, its targets, value and scale,
//! the morphed bounding sphere (`RpAtomicGetBoundingSphere`) and vertex 0 (the example's
//! display, spec §5.2).

use std::fmt::Write as _;
use std::path::Path;

use rw_anim::morph;
use rw_core::types::{Sphere, V3d};
use serde_json::{json, Value};

use crate::pose::{emit, number, read_clump_with};

/// The morph state of one atomic after playing.
#[derive(Debug, Clone, PartialEq)]
pub struct AtomicMorph {
    /// Index of the atomic in the clump.
    pub atomic: usize,
    /// Its geometry's morph target count.
    pub morph_targets: usize,
    /// Its geometry's interpolator count (0: the atomic does not morph).
    pub interpolators: usize,
    /// `RpMorphAtomicGetCurrentInterpolator` (`None` without interpolators).
    pub current: Option<usize>,
    /// The `RpInterpolator`'s start and end morph targets.
    pub start: u16,
    /// End morph target.
    pub end: u16,
    /// `RpInterpolatorGetValue`: the time inside the current interpolator.
    pub value: f32,
    /// `RpInterpolatorGetScale`: the current interpolator's duration.
    pub scale: f32,
    /// `value / scale`.
    pub fraction: f32,
    /// The morphed bounding sphere (object space).
    pub sphere: Sphere,
    /// The morphed position of vertex 0 (R-MO-10), the example's sample vertex; `None`
    /// for a geometry without vertices.
    pub vertex_0: Option<V3d>,
}

/// Plays the morph of every atomic of the clump in `path` for `time` seconds from the start
/// (interpolator 0, position 0). With `example`, geometries of several targets and no
/// interpolators get the morph example's (`morph::geometry_create_example_interpolators`).
pub fn play(path: &Path, time: f32, example: bool) -> Result<Vec<AtomicMorph>, String> {
    if !(time.is_finite() && time >= 0.0) {
        return Err(format!("--time {time}: not a finite number of seconds ≥ 0"));
    }
    let mut clump = read_clump_with(path, &crate::plugins::engine()?)?;
    if example {
        for g in clump.geometries_mut() {
            morph::geometry_create_example_interpolators(g).map_err(|e| e.to_string())?;
        }
    }
    let at = |e: rw_core::error::Error| format!("{}: {e}", path.display());
    morph::clump_add_time(&mut clump, time).map_err(at)?;
    let mut out = Vec::with_capacity(clump.atomics.len());
    for i in 0..clump.atomics.len() {
        let Some(g) = clump.atomic_geometry(i) else {
            continue;
        };
        let ip = clump.atomics[i].interpolator;
        let sphere = clump
            .atomic_bounding_sphere(i)
            .ok_or_else(|| format!("{}: atomic {i} has no morph target", path.display()))?;
        let vertex_0 = morph::interpolated_vertices(g, &ip)
            .map_err(|e| format!("{}: atomic {i}: {e}", path.display()))?
            .positions
            .first()
            .copied();
        out.push(AtomicMorph {
            atomic: i,
            morph_targets: g.morph_targets.len(),
            interpolators: morph::geometry_get_num_interpolators(g),
            current: morph::clump_atomic_get_current_interpolator(&clump, i),
            start: ip.start_morph_target,
            end: ip.end_morph_target,
            value: ip.time,
            scale: ip.scale,
            fraction: ip.position,
            sphere,
            vertex_0,
        });
    }
    Ok(out)
}

/// The JSON form: `{"time":T,"atomics":[{"atomic","morph_targets","interpolators",
/// "interpolator" (null when none),"start","end","value","scale","fraction",
/// "bounding_sphere":{"center":[x,y,z],"radius"},"vertex_0":[x,y,z] (null without
/// vertices)}]}`.
pub fn to_json(time: f32, atomics: &[AtomicMorph]) -> Value {
    let list: Vec<Value> = atomics
        .iter()
        .map(|a| {
            let c = a.sphere.center;
            json!({
                "atomic": a.atomic,
                "morph_targets": a.morph_targets,
                "interpolators": a.interpolators,
                "interpolator": a.current,
                "start": a.start,
                "end": a.end,
                "value": number(a.value),
                "scale": number(a.scale),
                "fraction": number(a.fraction),
                "bounding_sphere": {
                    "center": [number(c.x), number(c.y), number(c.z)],
                    "radius": number(a.sphere.radius),
                },
                "vertex_0": a.vertex_0.map(|v| [number(v.x), number(v.y), number(v.z)]),
            })
        })
        .collect();
    json!({ "time": number(time), "atomics": list })
}

pub fn run(path: &Path, time: f32, example: bool, as_json: bool) -> Result<(), String> {
    let atomics = play(path, time, example)?;
    if as_json {
        let text = serde_json::to_string(&to_json(time, &atomics)).map_err(|e| e.to_string())?;
        return emit(&(text + "\n"));
    }
    let mut text = format!(
        "{} morphed for {time} s: {} atomics\n",
        path.display(),
        atomics.len()
    );
    for a in &atomics {
        let c = a.sphere.center;
        let cur = a
            .current
            .map_or_else(|| "none".to_string(), |i| i.to_string());
        let _ = writeln!(
            text,
            "atomic {}  {} targets, {} interpolators  interpolator {cur}  targets {} -> {}  \
             value {} / scale {} (fraction {})  sphere ({}, {}, {}) r {}  vertex 0 {}",
            a.atomic,
            a.morph_targets,
            a.interpolators,
            a.start,
            a.end,
            a.value,
            a.scale,
            a.fraction,
            c.x,
            c.y,
            c.z,
            a.sphere.radius,
            a.vertex_0.map_or_else(
                || "none".to_string(),
                |v| format!("({}, {}, {})", v.x, v.y, v.z)
            )
        );
    }
    emit(&text)
}
