//! `rwkit info FILE [--json]` and `rwkit info --sample`: the chunk tree (type and plugin
//! names, sizes, versions, builds) and a summary of what the file holds.

use std::collections::BTreeSet;
use std::fmt::Write as _;
use std::path::Path;

use rw_core::anim_chunk::AnimChunk;
use rw_core::clump::Clump;
use rw_core::stream::ids::{chunk_label, EXTENSION};
use rw_core::stream::{version_string, Body, Chunk, ChunkFile};
use rw_core::world::World;
use rw_core::{Engine, Object, RwFile};
use serde_json::{json, Value};

pub fn run(file: Option<&Path>, sample: bool, as_json: bool) -> Result<(), String> {
    let engine = crate::plugins::engine()?;
    let (name, bytes) = if sample {
        (
            "built-in sample (cube clump)".to_string(),
            rw_core::sample::cube_clump_bytes(&engine).map_err(|e| e.to_string())?,
        )
    } else {
        let f = file.ok_or("no file given")?;
        let b = std::fs::read(f).map_err(|e| format!("{}: {e}", f.display()))?;
        (f.display().to_string(), b)
    };
    let report = describe(&bytes, &engine)?;
    if as_json {
        let mut v = report;
        v["file"] = json!(name);
        println!(
            "{}",
            serde_json::to_string_pretty(&v).map_err(|e| e.to_string())?
        );
    } else {
        print!("{}", render_text(&name, &report));
    }
    Ok(())
}

/// The chunk tree and the summary of a stream, as JSON.
pub fn describe(bytes: &[u8], engine: &Engine) -> Result<Value, String> {
    let tree = ChunkFile::parse(bytes).map_err(|e| e.to_string())?;
    let out = RwFile::read(bytes, engine).map_err(|e| e.to_string())?;
    let mut offset = 0u64;
    let chunks: Vec<Value> = tree
        .chunks
        .iter()
        .map(|c| {
            let v = chunk_json(c, offset, false);
            offset += 12 + c.size() as u64;
            v
        })
        .collect();
    let mut plugins = BTreeSet::new();
    for c in &tree.chunks {
        collect_plugins(c, false, &mut plugins);
    }
    let objects: Vec<Value> = out.file.objects.iter().map(object_summary).collect();
    Ok(json!({
        "size": bytes.len(),
        "chunks": chunks,
        "trailing_bytes": tree.trailing.len(),
        "objects": objects,
        "plugins": plugins.iter().map(|&id| json!({"id": format!("0x{id:X}"), "name": chunk_label(id)})).collect::<Vec<_>>(),
        "diagnostics": out.diagnostics.iter().map(|d| d.to_string()).collect::<Vec<_>>(),
    }))
}

fn chunk_json(c: &Chunk, offset: u64, in_extension: bool) -> Value {
    let v = c.library_id.version();
    let mut j = json!({
        "type": format!("0x{:X}", c.type_id),
        "name": chunk_label(c.type_id),
        "offset": offset,
        "size": c.size(),
        "version": version_string(v),
        "build": c.library_id.build(),
    });
    if in_extension {
        j["plugin"] = json!(true);
    }
    if let Body::Container { children, tail } = &c.body {
        let mut at = offset + 12;
        let kids: Vec<Value> = children
            .iter()
            .map(|k| {
                let v = chunk_json(k, at, c.type_id == EXTENSION);
                at += 12 + k.size() as u64;
                v
            })
            .collect();
        j["children"] = json!(kids);
        if !tail.is_empty() {
            j["tail_bytes"] = json!(tail.len());
        }
    }
    j
}

fn collect_plugins(c: &Chunk, in_extension: bool, out: &mut BTreeSet<u32>) {
    if in_extension {
        out.insert(c.type_id);
    }
    if let Body::Container { children, .. } = &c.body {
        for k in children {
            collect_plugins(k, c.type_id == EXTENSION, out);
        }
    }
}

fn object_summary(o: &Object) -> Value {
    match o {
        Object::Clump(c) => clump_summary(c),
        Object::World(w) => world_summary(w),
        Object::TexDictionary(t) => json!({
            "kind": "texture dictionary",
            "device_id": t.device_id,
            "textures": t.textures.iter().map(|n| {
                let d = n.native.d3d();
                json!({
                    "name": n.name(),
                    "platform": n.platform(),
                    "width": d.map(|d| d.width),
                    "height": d.map(|d| d.height),
                    "levels": n.native.num_levels(),
                    "format": n.native.pixel_format().map(|f| format!("{f:?}")),
                })
            }).collect::<Vec<_>>(),
        }),
        Object::UvAnimDict(d) => json!({
            "kind": "uv animation dictionary",
            "entries": d.entries.iter().map(|e| anim_summary(e)).collect::<Vec<_>>(),
        }),
        Object::Animation(a) => anim_summary(a),
        Object::Spline(s) => json!({
            "kind": "spline",
            "name": s.name(),
            "type": s.spline_type,
            "control_points": s.points.len(),
        }),
        Object::Other(c) if c.type_id == rw_anim::dmorph::DMORPH_ANIMATION_ID => {
            dmorph_anim_summary(c)
        }
        Object::Other(c) => json!({"kind": chunk_label(c.type_id), "size": c.size()}),
    }
}

/// A DMorph animation (0x1E, decoded by rw-anim): frames per target sequence.
fn dmorph_anim_summary(c: &Chunk) -> Value {
    match rw_anim::dmorph::DMorphAnimation::from_chunk(c) {
        Ok(a) => json!({
            "kind": "dmorph animation",
            "targets": a.num_dmorph_targets(),
            "frames": (0..a.num_dmorph_targets()).map(|t| a.num_frames(t)).collect::<Vec<_>>(),
            "cycle_durations": (0..a.num_dmorph_targets())
                .map(|t| rw_anim::dmorph::sequence_duration(&a, t))
                .collect::<Vec<_>>(),
        }),
        Err(e) => json!({"kind": "dmorph animation", "size": c.size(), "error": e.to_string()}),
    }
}

fn anim_summary(a: &AnimChunk) -> Value {
    json!({
        "kind": "animation",
        "scheme": format!("0x{:X}", a.type_id),
        "name": a.uv_name(),
        "keyframes": a.num_frames,
        "duration": a.duration,
    })
}

fn clump_summary(c: &Clump) -> Value {
    let geometries: Vec<Value> = (0..c.geometries().len())
        .map(|i| {
            let g = &c.geometries()[i];
            json!({
                "format": format!("0x{:08X}", g.format),
                "vertices": g.num_vertices,
                "triangles": g.num_triangles,
                "morph_targets": g.morph_targets.len(),
                "materials": g.materials.len(),
            })
        })
        .collect();
    let textures: Vec<String> = c
        .geometries()
        .iter()
        .flat_map(|g| g.materials.iter())
        .filter_map(|m| m.texture.as_ref().map(|t| t.name.text()))
        .collect();
    json!({
        "kind": "clump",
        "frames": c.frames.len(),
        "atomics": c.atomics.len(),
        "lights": c.lights.len(),
        "cameras": c.cameras.len(),
        "geometries": geometries,
        "vertices": c.geometries().iter().map(|g| i64::from(g.num_vertices)).sum::<i64>(),
        "triangles": c.geometries().iter().map(|g| i64::from(g.num_triangles)).sum::<i64>(),
        "materials": c.geometries().iter().map(|g| g.materials.len()).sum::<usize>(),
        "textures": textures,
    })
}

fn world_summary(w: &World) -> Value {
    let sectors = w.world_sectors();
    json!({
        "kind": "world",
        "format": format!("0x{:08X}", w.format),
        "plane_sectors": w.root.plane_sectors().len(),
        "world_sectors": sectors.len(),
        "empty_sectors": sectors.iter().filter(|s| s.num_vertices == 0).count(),
        "vertices": sectors.iter().map(|s| i64::from(s.num_vertices)).sum::<i64>(),
        "triangles": sectors.iter().map(|s| i64::from(s.num_triangles)).sum::<i64>(),
        "materials": w.materials.len(),
        "textures": w.materials.iter().filter_map(|m| m.texture.as_ref().map(|t| t.name.text())).collect::<Vec<_>>(),
    })
}

fn render_text(name: &str, r: &Value) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{name}: {} bytes", r["size"]);
    let _ = writeln!(s, "chunks:");
    for c in r["chunks"].as_array().into_iter().flatten() {
        tree_text(c, 1, &mut s);
    }
    if r["trailing_bytes"].as_u64().unwrap_or(0) > 0 {
        let _ = writeln!(s, "  + {} trailing bytes", r["trailing_bytes"]);
    }
    let _ = writeln!(s, "summary:");
    for o in r["objects"].as_array().into_iter().flatten() {
        let _ = writeln!(s, "  {}", summary_line(o));
        for (i, g) in o["geometries"].as_array().into_iter().flatten().enumerate() {
            let _ = writeln!(
                s,
                "    geometry[{i}]: {} vertices, {} triangles, format {}, {} morph target(s), {} material(s)",
                g["vertices"], g["triangles"], g["format"].as_str().unwrap_or(""),
                g["morph_targets"], g["materials"]
            );
        }
    }
    let plugins: Vec<String> = r["plugins"]
        .as_array()
        .into_iter()
        .flatten()
        .map(|p| {
            format!(
                "{} ({})",
                p["name"].as_str().unwrap_or(""),
                p["id"].as_str().unwrap_or("")
            )
        })
        .collect();
    let _ = writeln!(
        s,
        "plugins: {}",
        if plugins.is_empty() {
            "none".into()
        } else {
            plugins.join(", ")
        }
    );
    for d in r["diagnostics"].as_array().into_iter().flatten() {
        let _ = writeln!(s, "note: {}", d.as_str().unwrap_or(""));
    }
    s
}

fn tree_text(c: &Value, depth: usize, s: &mut String) {
    let _ = writeln!(
        s,
        "{:indent$}{} [{}] @{} size {} v{} build 0x{:X}",
        "",
        c["name"].as_str().unwrap_or(""),
        c["type"].as_str().unwrap_or(""),
        c["offset"],
        c["size"],
        c["version"].as_str().unwrap_or(""),
        c["build"].as_u64().unwrap_or(0),
        indent = depth * 2
    );
    if let Some(t) = c.get("tail_bytes") {
        let _ = writeln!(s, "{:indent$}+ {t} tail bytes", "", indent = depth * 2 + 2);
    }
    for k in c["children"].as_array().into_iter().flatten() {
        tree_text(k, depth + 1, s);
    }
}

fn summary_line(o: &Value) -> String {
    let kind = o["kind"].as_str().unwrap_or("");
    match kind {
        "clump" => format!(
            "clump: {} frames, {} atomics, {} geometries ({} vertices, {} triangles), {} materials, {} lights, {} cameras, textures {:?}",
            o["frames"], o["atomics"], o["geometries"].as_array().map_or(0, Vec::len),
            o["vertices"], o["triangles"], o["materials"], o["lights"], o["cameras"],
            o["textures"].as_array().map(|a| a.iter().filter_map(|t| t.as_str()).collect::<Vec<_>>()).unwrap_or_default()
        ),
        "world" => format!(
            "world: format {}, {} plane sectors, {} world sectors ({} empty), {} vertices, {} triangles, {} materials",
            o["format"].as_str().unwrap_or(""), o["plane_sectors"], o["world_sectors"],
            o["empty_sectors"], o["vertices"], o["triangles"], o["materials"]
        ),
        "texture dictionary" => {
            let list: Vec<String> = o["textures"]
                .as_array()
                .into_iter()
                .flatten()
                .map(|t| {
                    format!(
                        "{} (platform {}, {}x{}, {}, {} level(s))",
                        t["name"].as_str().unwrap_or(""),
                        t["platform"],
                        t["width"],
                        t["height"],
                        t["format"].as_str().unwrap_or("raw"),
                        t["levels"]
                    )
                })
                .collect();
            format!(
                "texture dictionary: device {}, {} texture(s): {}",
                o["device_id"],
                list.len(),
                list.join(", ")
            )
        }
        "uv animation dictionary" => {
            let list: Vec<String> = o["entries"]
                .as_array()
                .into_iter()
                .flatten()
                .map(anim_line)
                .collect();
            format!("uv animation dictionary: {}", list.join("; "))
        }
        "animation" => anim_line(o),
        _ => format!("{kind}: {}", o),
    }
}

fn anim_line(a: &Value) -> String {
    format!(
        "animation {}scheme {}, {} keyframes, {} s",
        a["name"]
            .as_str()
            .map(|n| format!("'{n}' "))
            .unwrap_or_default(),
        a["scheme"].as_str().unwrap_or(""),
        a["keyframes"],
        a["duration"]
    )
}
