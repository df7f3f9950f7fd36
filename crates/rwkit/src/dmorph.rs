//! `rwkit dmorph CLUMP.dff ANIM.dma --time T [--json]`: the contribution value of every delta
//! target of a clump's DMorph atomics with a DMorph animation played to a time
//! (`RpDMorphAtomicSetAnimation`, then `RpDMorphAtomicAddTime(T)`, then
//! `RpDMorphAtomicGetDMorphValues`).

use std::fmt::Write as _;
use std::path::Path;
use std::sync::Arc;

use rw_anim::dmorph::{self, DMorphAnimation};
use rw_core::clump::Clump;
use rw_core::{Object, RwFile};
use serde_json::{json, Value};

use crate::pose::{emit, number};

/// One target's value.
pub struct TargetValue {
    /// Target index in the geometry.
    pub index: usize,
    /// `RpDMorphTargetGetName`.
    pub name: Option<String>,
    /// The contribution value at the time.
    pub value: f32,
}

/// The values of one DMorph atomic.
pub struct AtomicValues {
    /// Atomic index in the clump.
    pub atomic: usize,
    /// Geometry index in the clump's geometry list.
    pub geometry: usize,
    /// Whether the AddTime looped (the loop callback would have been called).
    pub looped: bool,
    /// One entry per target.
    pub targets: Vec<TargetValue>,
}

fn read_clump(path: &Path) -> Result<Clump, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let read = RwFile::read(&bytes, &crate::plugins::engine()?)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    read.file
        .objects
        .into_iter()
        .find_map(|o| match o {
            Object::Clump(c) => Some(*c),
            _ => None,
        })
        .ok_or_else(|| format!("{}: no clump in the file", path.display()))
}

/// Plays the animation in `anim_path` to `time` (seconds, finite and ≥ 0) on every atomic of
/// the clump in `clump_path` whose geometry has DMorph targets.
pub fn values(clump_path: &Path, anim_path: &Path, time: f32) -> Result<Vec<AtomicValues>, String> {
    if !(time.is_finite() && time >= 0.0) {
        return Err(format!(
            "--time {time}: not a finite, non-negative number of seconds"
        ));
    }
    let mut clump = read_clump(clump_path)?;
    let anim_bytes =
        std::fs::read(anim_path).map_err(|e| format!("{}: {e}", anim_path.display()))?;
    let anim = Arc::new(
        DMorphAnimation::from_bytes(&anim_bytes)
            .map_err(|e| format!("{}: {e}", anim_path.display()))?,
    );
    let geometries = clump.geometries().to_vec();
    let mut out = Vec::new();
    for (ai, atomic) in clump.atomics.iter_mut().enumerate() {
        let Some(gi) = usize::try_from(atomic.geometry).ok() else {
            continue;
        };
        let Some(g) = geometries.get(gi) else {
            continue;
        };
        let n = dmorph::geometry_get_num_dmorph_targets(g);
        if n == 0 {
            continue;
        }
        dmorph::atomic_set_animation(atomic, g, Some(Arc::clone(&anim)))
            .map_err(|e| format!("atomic {ai}: {e}"))?;
        let looped = Arc::new(std::sync::atomic::AtomicBool::new(false));
        let flag = Arc::clone(&looped);
        dmorph::atomic_set_anim_loop_callback(
            atomic,
            Some(Arc::new(move |_: &mut rw_core::atomic::Atomic| {
                flag.store(true, std::sync::atomic::Ordering::SeqCst);
            })),
        );
        dmorph::atomic_add_time(atomic, time)
            .map_err(|e| format!("{}: {e}", anim_path.display()))?;
        let values = dmorph::atomic_get_dmorph_values(atomic, g).to_vec();
        out.push(AtomicValues {
            atomic: ai,
            geometry: gi,
            looped: looped.load(std::sync::atomic::Ordering::SeqCst),
            targets: values
                .iter()
                .enumerate()
                .map(|(i, &value)| TargetValue {
                    index: i,
                    name: dmorph::geometry_get_dmorph_target(g, i).and_then(|t| t.name()),
                    value,
                })
                .collect(),
        });
    }
    if out.is_empty() {
        return Err(format!(
            "{}: no atomic of the clump has DMorph targets",
            clump_path.display()
        ));
    }
    Ok(out)
}

/// The JSON form: `{"time":T,"atomics":[{"atomic":A,"geometry":G,"looped":B,
/// "targets":[{"index":I,"name":S|null,"value":V}]}]}`.
pub fn to_json(time: f32, atomics: &[AtomicValues]) -> Value {
    let atomics: Vec<Value> = atomics
        .iter()
        .map(|a| {
            json!({
                "atomic": a.atomic,
                "geometry": a.geometry,
                "looped": a.looped,
                "targets": a.targets.iter().map(|t| json!({
                    "index": t.index,
                    "name": t.name,
                    "value": number(t.value),
                })).collect::<Vec<_>>(),
            })
        })
        .collect();
    json!({ "time": number(time), "atomics": atomics })
}

pub fn run(clump: &Path, anim: &Path, time: f32, as_json: bool) -> Result<(), String> {
    let atomics = values(clump, anim, time)?;
    if as_json {
        let text = serde_json::to_string(&to_json(time, &atomics)).map_err(|e| e.to_string())?;
        return emit(&(text + "\n"));
    }
    let mut text = format!(
        "{} played by {} at {time} s\n",
        clump.display(),
        anim.display()
    );
    for a in &atomics {
        let _ = writeln!(
            text,
            "atomic {} (geometry {}): {} targets{}",
            a.atomic,
            a.geometry,
            a.targets.len(),
            if a.looped { ", looped" } else { "" }
        );
        for t in &a.targets {
            let _ = writeln!(
                text,
                "  target {:<3} {:<16} {}",
                t.index,
                t.name.as_deref().unwrap_or("(unnamed)"),
                t.value
            );
        }
    }
    emit(&text)
}
