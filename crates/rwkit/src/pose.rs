//! `rwkit pose CLUMP.dff ANIM.anm --time T [--json]`: the world matrix of every node of a
//! clump's HAnim hierarchy with an animation played to a time (`RpHAnimHierarchySetCurrentAnim`,
//! `RpHAnimHierarchySetCurrentAnimTime`, `RpHAnimHierarchyUpdateMatrices` in world space).

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;
use std::sync::Arc;

use rw_anim::anim::PlayableAnimation;
use rw_anim::hanim::{self, HierarchyAnim};
use rw_anim::stdkey::HAnimInterpFrame;
use rw_core::clump::Clump;
use rw_core::types::RwMatrix;
use rw_core::{Engine, Object, RwFile};
use serde_json::{json, Value};

/// The world matrices of a clump's hierarchy posed by an animation at a time.
pub struct Pose {
    /// `(node ID, node index, world matrix)` in hierarchy order.
    pub nodes: Vec<(i32, usize, RwMatrix)>,
    /// The animation's duration.
    pub duration: f32,
    /// The time the animation was played to (after wrapping into the duration).
    pub time: f32,
}

fn read_clump(path: &Path) -> Result<Clump, String> {
    read_clump_with(path, &crate::plugins::engine()?)
}

/// The first clump of the file at `path`, read with `engine`'s plugins.
pub(crate) fn read_clump_with(path: &Path, engine: &Engine) -> Result<Clump, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let read = RwFile::read(&bytes, engine).map_err(|e| format!("{}: {e}", path.display()))?;
    read.file
        .objects
        .into_iter()
        .find_map(|o| match o {
            Object::Clump(c) => Some(*c),
            _ => None,
        })
        .ok_or_else(|| format!("{}: no clump in the file", path.display()))
}

/// Poses the hierarchy of the clump in `clump_path` with the animation in `anim_path` at
/// `time` (seconds; a time outside the animation wraps, as `RpHAnimHierarchySetCurrentAnimTime`
/// does).
pub fn pose(clump_path: &Path, anim_path: &Path, time: f32) -> Result<Pose, String> {
    if !time.is_finite() {
        return Err(format!("--time {time}: not a finite number of seconds"));
    }
    let mut clump = read_clump(clump_path)?;
    let hf = hanim::clump_find_hierarchy(&clump)
        .ok_or_else(|| format!("{}: the clump has no HAnim hierarchy", clump_path.display()))?;
    let mut h = hanim::clump_get_hierarchy(&clump)
        .ok_or_else(|| format!("{}: the clump has no HAnim hierarchy", clump_path.display()))?
        .clone();
    h.set_parent_frame(Some(hf));
    let anim_bytes =
        std::fs::read(anim_path).map_err(|e| format!("{}: {e}", anim_path.display()))?;
    let anim = crate::anim::registry()?
        .read_anm(&anim_bytes)
        .map_err(|e| format!("{}: {e}", anim_path.display()))?;
    let n = h.num_nodes();
    match anim.num_nodes() {
        Some(m) if m == n => {}
        Some(m) => {
            return Err(format!(
                "{} has {m} node tracks but the hierarchy of {} has {n} nodes",
                anim_path.display(),
                clump_path.display()
            ))
        }
        None => {
            return Err(format!(
                "{}: the keyframe links are broken (node count unknown)",
                anim_path.display()
            ))
        }
    }
    let duration = anim.duration();
    let anim: Arc<dyn PlayableAnimation<HAnimInterpFrame>> = anim
        .into_playable()
        .ok_or_else(|| format!("{}: not an HAnim animation", anim_path.display()))?;
    let mut play = HierarchyAnim::new(&h).map_err(|e| format!("{}: {e}", clump_path.display()))?;
    play.set_current_anim(anim)
        .map_err(|e| format!("{}: {e}", anim_path.display()))?;
    play.set_current_anim_time(time)
        .map_err(|e| format!("{}: {e}", anim_path.display()))?;
    play.update_matrices(&mut h, &mut clump.frames)
        .map_err(|e| format!("{}: {e}", clump_path.display()))?;
    let matrices = h.matrix_array().ok_or_else(|| {
        format!(
            "{}: the hierarchy has no matrix array",
            clump_path.display()
        )
    })?;
    let nodes: Vec<(i32, usize, RwMatrix)> = h
        .nodes()
        .iter()
        .zip(matrices)
        .enumerate()
        .map(|(i, (node, m))| (node.id, i, *m))
        .collect();
    if let Some((id, i, _)) = nodes
        .iter()
        .find(|(_, _, m)| ![m.right, m.up, m.at, m.pos].iter().all(|v| v.is_finite()))
    {
        return Err(format!(
            "{}: node {i} (ID {id}) gets a non-finite matrix (the animation holds non-finite \
             values)",
            anim_path.display()
        ));
    }
    Ok(Pose {
        nodes,
        duration,
        time: play.current_time(),
    })
}

/// The 16 numbers of a matrix: rows right, up, at, pos, each with a fourth column 0, 0, 0, 1.
pub fn matrix16(m: &RwMatrix) -> [f32; 16] {
    let r = |v: rw_core::types::V3d, w: f32| [v.x, v.y, v.z, w];
    let rows = [r(m.right, 0.0), r(m.up, 0.0), r(m.at, 0.0), r(m.pos, 1.0)];
    let mut out = [0.0; 16];
    for (i, v) in rows.iter().flatten().enumerate() {
        out[i] = *v;
    }
    out
}

/// An f32 as the shortest decimal that reads back as the same f32.
pub(crate) fn number(x: f32) -> Value {
    x.to_string()
        .parse::<f64>()
        .ok()
        .and_then(serde_json::Number::from_f64)
        .map_or(Value::Null, Value::Number)
}

/// The JSON form: `{"nodes":[{"id":N,"index":I,"matrix":[16 numbers]}]}`.
pub fn to_json(p: &Pose) -> Value {
    let nodes: Vec<Value> = p
        .nodes
        .iter()
        .map(|(id, i, m)| {
            json!({
                "id": id,
                "index": i,
                "matrix": matrix16(m).iter().map(|&x| number(x)).collect::<Vec<_>>(),
            })
        })
        .collect();
    json!({ "nodes": nodes })
}

/// Writes `text` to standard output; a closed pipe (`rwkit pose … | head`) is not an error.
pub(crate) fn emit(text: &str) -> Result<(), String> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(format!("stdout: {e}")),
        _ => Ok(()),
    }
}

pub fn run(clump: &Path, anim: &Path, time: f32, as_json: bool) -> Result<(), String> {
    let p = pose(clump, anim, time)?;
    if as_json {
        let text = serde_json::to_string(&to_json(&p)).map_err(|e| e.to_string())?;
        return emit(&(text + "\n"));
    }
    let mut text = format!(
        "{} posed by {} at {} s (duration {} s): {} nodes, world matrices (rows right, up, at, \
         pos)\n",
        clump.display(),
        anim.display(),
        p.time,
        p.duration,
        p.nodes.len()
    );
    for (id, i, m) in &p.nodes {
        let _ = writeln!(text, "node {i}  ID {id}");
        for (name, v) in [
            ("right", m.right),
            ("up", m.up),
            ("at", m.at),
            ("pos", m.pos),
        ] {
            let _ = writeln!(
                text,
                "  {name:<5} {:>13.6} {:>13.6} {:>13.6}",
                v.x, v.y, v.z
            );
        }
    }
    emit(&text)
}
