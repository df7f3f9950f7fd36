//! `rwkit world build IN(.dff|.obj|.bsp) -o OUT.bsp [...]` (RtWorldImportCreateWorld) and
//! `rwkit world stats FILE.bsp` (the world-import spec §3.4 measurements plus `validate`).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use clap::Subcommand;
use rw_core::file::write_file_atomically;
use rw_core::world::World;
use rw_core::{Object, RwFile};
use rw_world::worldimport::input::{self, SourceContents};
use rw_world::worldimport::stats::{measure, PlaneKind};
use rw_world::worldimport::validate::validate_with;
use rw_world::worldimport::{
    build_world, BuildOptions, ImportParams, ImportWorld, Scheme, WorldFlags,
};
use serde_json::{json, Value};

#[derive(Subcommand)]
pub enum WorldCommand {
    /// Build a BSP world (`.bsp`) from a clump's atomics (`.dff`), a Wavefront `.obj`, or an
    /// existing world's triangles (`.bsp`).
    Build {
        /// The input file.
        input: PathBuf,
        /// The `.bsp` to write (through a temporary file renamed into place).
        #[arg(short, long)]
        output: PathBuf,
        /// `maxWorldSectorPolygons`: the most triangles in a sector (default 1024).
        #[arg(long)]
        max_sector_triangles: Option<i32>,
        /// `worldSectorMaxSize`: the largest extent of a sector (default unlimited).
        #[arg(long)]
        max_sector_size: Option<f32>,
        /// The partition scheme: `rwdefault` (RW-like, the default), `median` or `sah`.
        #[arg(long, default_value = "rwdefault")]
        scheme: String,
        /// `generateCollTrees`: build RpCollision data (plugin 0x11D) for every sector.
        #[arg(long)]
        collision: bool,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Measure a world's BSP tree (planes, sectors, depths, overlaps) and validate it.
    Stats {
        /// The `.bsp` file.
        file: PathBuf,
        /// Print JSON (summary, violations and one record per plane).
        #[arg(long)]
        json: bool,
    },
}

pub fn run(cmd: WorldCommand) -> Result<(), String> {
    match cmd {
        WorldCommand::Build {
            input,
            output,
            max_sector_triangles,
            max_sector_size,
            scheme,
            collision,
            json,
        } => build(
            &input,
            &output,
            &BuildArgs {
                max_tris: max_sector_triangles,
                max_size: max_sector_size,
                scheme: &scheme,
                collision,
            },
            json,
        ),
        WorldCommand::Stats { file, json } => stats(&file, json),
    }
}

fn load(path: &Path) -> Result<(ImportWorld, SourceContents), String> {
    let is_obj = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("obj"));
    if is_obj {
        return input::from_obj_file(path).map_err(|e| e.to_string());
    }
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let read = RwFile::read(&bytes, &crate::plugins::engine()?)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    if let Some(c) = read.file.clump() {
        return input::from_clump(c).map_err(|e| format!("{}: {e}", path.display()));
    }
    if let Some(w) = read.file.world() {
        let imp = input::from_world(w);
        let sets = w.world_sectors().first().map_or(0, |s| s.tex_coords.len());
        let contents = SourceContents {
            tex_coord_sets: sets,
            prelit: w.flags() & WorldFlags::PRELIT != 0,
            normals: w.flags() & WorldFlags::NORMALS != 0,
        };
        return Ok((imp, contents));
    }
    Err(format!("{}: no clump or world in the file", path.display()))
}

fn read_world(path: &Path) -> Result<World, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let read = RwFile::read(&bytes, &crate::plugins::engine()?)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    read.file
        .world()
        .cloned()
        .ok_or_else(|| format!("{}: no world in the file", path.display()))
}

/// The build options of `rwkit world build`.
struct BuildArgs<'a> {
    max_tris: Option<i32>,
    max_size: Option<f32>,
    scheme: &'a str,
    collision: bool,
}

fn build(input_path: &Path, output: &Path, args: &BuildArgs, as_json: bool) -> Result<(), String> {
    let scheme_name = args.scheme;
    let scheme = Scheme::from_name(scheme_name)
        .ok_or_else(|| format!("--scheme {scheme_name}: expected rwdefault, median or sah"))?;
    let (imp, contents) = load(input_path)?;
    // World flags from what the source has: UV sets, prelight; normals are recomputed.
    let mut flags = WorldFlags::NORMALS | WorldFlags::LIGHT;
    flags |= match contents.tex_coord_sets {
        0 => 0,
        1 => WorldFlags::TEXTURED,
        _ => WorldFlags::TEXTURED2,
    };
    if contents.prelit {
        flags |= WorldFlags::PRELIT;
    }
    let mut params = ImportParams {
        flags: WorldFlags(flags),
        num_tex_coord_sets: contents.tex_coord_sets.min(8) as i32,
        generate_coll_trees: args.collision,
        ..ImportParams::default()
    };
    if let Some(n) = args.max_tris {
        params.max_world_sector_polygons = n;
    }
    if let Some(s) = args.max_size {
        params.world_sector_max_size = s;
    }
    let built = build_world(
        &imp,
        &params,
        BuildOptions {
            scheme,
            ..BuildOptions::default()
        },
    )
    .map_err(|e| format!("{}: {e}", input_path.display()))?;
    let file = RwFile {
        objects: vec![Object::World(Box::new(built.world))],
        trailing: Vec::new(),
    };
    let bytes = file
        .to_bytes(&crate::plugins::engine()?)
        .map_err(|e| format!("writing the world: {e}"))?;
    write_file_atomically(output, &bytes).map_err(|e| e.to_string())?;
    let r = &built.report;
    let ms = r.build_time.as_secs_f64() * 1000.0;
    if as_json {
        let v = json!({
            "input": input_path.display().to_string(),
            "output": output.display().to_string(),
            "input_triangles": imp.triangles.len(),
            "materials": imp.materials.len(),
            "sectors": r.sectors,
            "empty_sectors": r.empty_sectors,
            "planes": r.planes,
            "triangles": r.triangles,
            "vertices": r.vertices,
            "depth": r.max_depth,
            "forced_splits": r.forced_splits,
            "split_polygons": r.split_polygons,
            "t_junctions_fixed": r.t_junctions_fixed,
            "build_ms": ms,
            "bytes": bytes.len(),
        });
        println!("{v}");
    } else {
        println!(
            "{} → {}: {} triangles ({} materials) in {} sectors ({} empty), {} planes, depth {}, {} vertices, {} split, {} forced splits, built in {:.1} ms",
            input_path.display(),
            output.display(),
            r.triangles,
            imp.materials.len(),
            r.sectors,
            r.empty_sectors,
            r.planes,
            r.max_depth,
            r.vertices,
            r.split_polygons,
            r.forced_splits,
            ms
        );
    }
    Ok(())
}

fn kind_name(k: PlaneKind) -> &'static str {
    match k {
        PlaneKind::Split => "split",
        PlaneKind::Gap => "gap",
        PlaneKind::Cull => "cull",
    }
}

fn stats(path: &Path, as_json: bool) -> Result<(), String> {
    let w = read_world(path)?;
    let st = measure(&w);
    let s = st.summary();
    // RW's own files are valid within 2 ulps (world-import §3.3); rwkit's exactly.
    let violations = validate_with(&w, 2);
    if as_json {
        let planes: Vec<Value> = st
            .planes
            .iter()
            .map(|p| {
                json!({
                    "axis": format!("{:?}", p.axis).to_lowercase(),
                    "value": p.value,
                    "left_value": p.left_value,
                    "right_value": p.right_value,
                    "kind": kind_name(p.kind),
                    "at_vertex": p.at_vertex,
                    "offset": p.offset,
                    "overlap_left": p.overlap_left,
                    "overlap_right": p.overlap_right,
                })
            })
            .collect();
        let v = json!({
            "file": path.display().to_string(),
            "materials": s.materials,
            "triangles": s.triangles,
            "vertices": s.vertices,
            "planes": s.planes,
            "sectors": s.sectors,
            "empty_sectors": s.empty_sectors,
            "depth": {"min": s.depth_min, "max": s.depth_max, "mean": s.depth_mean},
            "max_triangles": s.max_triangles,
            "mean_triangles": s.mean_triangles,
            "mean_triangles_non_empty": s.mean_triangles_non_empty,
            "median_triangles_non_empty": s.median_triangles_non_empty,
            "max_vertices": s.max_vertices,
            "planes_at_vertex": s.planes_at_vertex,
            "split_planes": s.split_planes,
            "gap_planes": s.gap_planes,
            "cull_planes": s.cull_planes,
            "max_overlap_left": s.max_overlap_left,
            "max_overlap_right": s.max_overlap_right,
            "planes_on_longest_axis": s.planes_on_longest_axis,
            "axes": {"x": s.axes[0], "y": s.axes[1], "z": s.axes[2]},
            "violations": violations.iter().map(|v| v.to_string()).collect::<Vec<_>>(),
            "plane_records": planes,
        });
        println!("{v}");
        return Ok(());
    }
    let mut out = String::new();
    let _ = writeln!(out, "{}", path.display());
    let _ = writeln!(
        out,
        "  materials {}, triangles {}, vertices {}",
        s.materials, s.triangles, s.vertices
    );
    let _ = writeln!(
        out,
        "  planes {} / sectors {} ({} empty); leaf depth min/max/mean {}/{}/{:.2}",
        s.planes, s.sectors, s.empty_sectors, s.depth_min, s.depth_max, s.depth_mean
    );
    let _ = writeln!(
        out,
        "  triangles per sector: max {}, mean {:.1} all / {:.1} non-empty, median non-empty {}; vertices per sector max {}",
        s.max_triangles, s.mean_triangles, s.mean_triangles_non_empty, s.median_triangles_non_empty, s.max_vertices
    );
    let _ = writeln!(
        out,
        "  planes at a vertex coordinate {}/{}; split/gap/cull {}/{}/{}; on the longest axis {}/{}; axes x/y/z {}/{}/{}",
        s.planes_at_vertex, s.planes, s.split_planes, s.gap_planes, s.cull_planes,
        s.planes_on_longest_axis, s.planes, s.axes[0], s.axes[1], s.axes[2]
    );
    if let Some((lo, med, hi)) = s.offsets {
        let _ = writeln!(
            out,
            "  offsets of the other planes from the nearest vertex: {lo:.5}–{hi:.5}, median {med:.5}"
        );
    }
    let _ = writeln!(
        out,
        "  largest overlap L/R {:.1} % / {:.1} %",
        s.max_overlap_left * 100.0,
        s.max_overlap_right * 100.0
    );
    if violations.is_empty() {
        let _ = writeln!(
            out,
            "  valid (R-WI-A-5, R-WI-BOX-1/2, R-WI-W-2, limits, counts)"
        );
    } else {
        for v in &violations {
            let _ = writeln!(out, "  violation: {v}");
        }
    }
    print!("{out}");
    Ok(())
}
