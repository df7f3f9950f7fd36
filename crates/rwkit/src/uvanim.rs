//! `rwkit uvanim FILE [--uva DICT.uva] --time T [--json]`: UV animation matrices at a time
//! (RpUVAnim). For a `.uva` dictionary, each animation played alone on a material slot; for a
//! `.dff` or `.bsp`, each animated material's slots (linked to the `--uva` dictionary set
//! current before reading, R‑UV‑2) and the composed matrices `RpMaterialUVAnimApplyUpdate`
//! hands to RpMatFX.
//!
//! A matrix is printed as two rows of three, `[[Rx, Ux, Px], [Ry, Uy, Py]]`: `u' = Rx·u +
//! Ux·v + Px`, `v' = Ry·u + Uy·v + Py`.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;
use std::sync::Arc;

use rw_core::material::Material;
use rw_core::{Engine, Object, RwFile};
use rw_fx::matfx::UvMatrix;
use rw_fx::uvanim::{self, UvAnim, UvAnimMaterial};
use serde_json::{json, Value};

/// The matrix as two rows of three (`u'` row, then `v'` row).
pub fn rows(m: &UvMatrix) -> [[f32; 3]; 2] {
    [
        [m.right[0], m.up[0], m.pos[0]],
        [m.right[1], m.up[1], m.pos[1]],
    ]
}

fn matrix_json(m: Option<UvMatrix>) -> Value {
    m.map_or(Value::Null, |m| json!(rows(&m)))
}

fn matrix_text(m: Option<UvMatrix>) -> String {
    match m {
        None => "none".into(),
        Some(m) => {
            let r = rows(&m);
            let f = |x: f32| format!("{}", (x * 1e6).round() / 1e6);
            format!(
                "[[{}, {}, {}], [{}, {}, {}]]",
                f(r[0][0]),
                f(r[0][1]),
                f(r[0][2]),
                f(r[1][0]),
                f(r[1][1]),
                f(r[1][2])
            )
        }
    }
}

/// One animated slot at the time.
struct SlotOut {
    slot: usize,
    name: String,
    linked: bool,
    channels: [Option<UvMatrix>; 2],
}

/// One animated material (or dictionary animation) at the time.
struct MaterialOut {
    label: Value,
    text_label: String,
    slots: Vec<SlotOut>,
    channels: [Option<UvMatrix>; 2],
}

fn play(
    d: &mut UvAnimMaterial,
    time: f32,
    linked: &dyn Fn(&str) -> bool,
) -> Result<(Vec<SlotOut>, [Option<UvMatrix>; 2]), String> {
    d.set_current_time(time).map_err(|e| e.to_string())?;
    let channels = d.apply_update();
    let slots = d
        .used_slots()
        .map(|(slot, s)| {
            let name = s.anim_name();
            SlotOut {
                slot,
                linked: linked(&name),
                name,
                channels: s.channel_matrices(),
            }
        })
        .collect();
    Ok((slots, channels))
}

fn material_out(
    m: &mut Material,
    time: f32,
    label: Value,
    text_label: String,
    linked: &dyn Fn(&str) -> bool,
) -> Result<Option<MaterialOut>, String> {
    let Some(d) = uvanim::material_uv_anim_mut(m) else {
        return Ok(None);
    };
    if !d.exists() {
        return Ok(None);
    }
    let (slots, channels) = play(d, time, linked)?;
    Ok(Some(MaterialOut {
        label,
        text_label,
        slots,
        channels,
    }))
}

fn load_dict(e: &Engine, path: &Path) -> Result<Vec<Arc<UvAnim>>, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let s = uvanim::dict_schema(e).ok_or("RpUVAnim is not attached")?;
    let id = s
        .read_uva(&bytes, e)
        .map_err(|err| format!("{}: {err}", path.display()))?;
    s.set_current_dict(Some(id));
    Ok(s.entries(id))
}

fn is_uva(path: &Path) -> bool {
    path.extension()
        .and_then(|x| x.to_str())
        .is_some_and(|x| x.eq_ignore_ascii_case("uva"))
}

/// The animated materials of `file` (or the animations of a `.uva`) at `time`.
fn collect(file: &Path, uva: Option<&Path>, time: f32) -> Result<Vec<MaterialOut>, String> {
    if !time.is_finite() {
        return Err(format!("--time {time}: not a finite number of seconds"));
    }
    let e = crate::plugins::engine()?;
    if is_uva(file) {
        if uva.is_some() {
            return Err("--uva is for .dff and .bsp files".into());
        }
        let mut out = Vec::new();
        for (i, a) in load_dict(&e, file)?.into_iter().enumerate() {
            let mut d = UvAnimMaterial::default();
            d.set_uv_anim(&a, 0).map_err(|err| {
                format!("{}: animation {i} '{}': {err}", file.display(), a.name())
            })?;
            let (slots, channels) = play(&mut d, time, &|_| true)?;
            out.push(MaterialOut {
                label: json!({"animation": i, "name": a.name(), "duration": a.duration(),
                              "nodes": a.num_nodes()}),
                text_label: format!("animation {i} \"{}\" ({} s)", a.name(), a.duration()),
                slots,
                channels,
            });
        }
        return Ok(out);
    }
    let dict = match uva {
        Some(p) => load_dict(&e, p)?,
        None => Vec::new(),
    };
    let linked = |name: &str| dict.iter().any(|a| a.name() == name);
    let bytes = std::fs::read(file).map_err(|e| format!("{}: {e}", file.display()))?;
    let mut read = RwFile::read(&bytes, &e).map_err(|err| format!("{}: {err}", file.display()))?;
    let mut out = Vec::new();
    for o in &mut read.file.objects {
        match o {
            Object::Clump(c) => {
                for (g, geo) in c.geometries_mut().iter_mut().enumerate() {
                    for (i, m) in geo.materials.materials.iter_mut().enumerate() {
                        let label = json!({"geometry": g, "material": i});
                        let text = format!("geometry {g} material {i}");
                        out.extend(material_out(m, time, label, text, &linked)?);
                    }
                }
            }
            Object::World(w) => {
                for (i, m) in w.materials.materials.iter_mut().enumerate() {
                    let label = json!({"material": i});
                    let text = format!("material {i}");
                    out.extend(material_out(m, time, label, text, &linked)?);
                }
            }
            _ => {}
        }
    }
    Ok(out)
}

/// Runs `rwkit uvanim`.
pub fn run(file: &Path, uva: Option<&Path>, time: f32, json_out: bool) -> Result<(), String> {
    let mats = collect(file, uva, time)?;
    let mut s = String::new();
    if json_out {
        let items: Vec<Value> = mats
            .iter()
            .map(|m| {
                let mut v = m.label.clone();
                v["slots"] = mats_slots(&m.slots);
                v["channels"] = json!([matrix_json(m.channels[0]), matrix_json(m.channels[1])]);
                v
            })
            .collect();
        s = serde_json::to_string(&json!({"time": time, "materials": items}))
            .map_err(|e| e.to_string())?;
        s.push('\n');
    } else {
        if mats.is_empty() {
            let _ = writeln!(s, "no UV-animated materials");
        }
        for m in &mats {
            let _ = writeln!(
                s,
                "{}: channel 0 {}, channel 1 {}",
                m.text_label,
                matrix_text(m.channels[0]),
                matrix_text(m.channels[1])
            );
            for sl in &m.slots {
                let _ = writeln!(
                    s,
                    "  slot {} \"{}\"{}: channel 0 {}, channel 1 {}",
                    sl.slot,
                    sl.name,
                    if sl.linked {
                        ""
                    } else {
                        " (not in the dictionary: identity)"
                    },
                    matrix_text(sl.channels[0]),
                    matrix_text(sl.channels[1])
                );
            }
        }
    }
    std::io::stdout()
        .write_all(s.as_bytes())
        .map_err(|e| e.to_string())
}

fn mats_slots(slots: &[SlotOut]) -> Value {
    Value::Array(
        slots
            .iter()
            .map(|s| {
                json!({
                    "slot": s.slot,
                    "name": s.name,
                    "linked": s.linked,
                    "channels": [matrix_json(s.channels[0]), matrix_json(s.channels[1])],
                })
            })
            .collect(),
    )
}
