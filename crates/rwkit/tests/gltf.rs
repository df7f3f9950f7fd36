//! `rwkit export gltf` on the built-in sample and the corpus: the Khronos glTF validator
//! (`tools/gltf-validator`) reports no errors; the documents' structure matches the clumps
//! (vertex counts, bounds, joints, channels, textures); the poses a glTF viewer computes —
//! joints' global transforms times inverse bind matrices, animations sampled — put every
//! skinned vertex where RenderWare's own skinning of the same animation time puts it; and bad
//! input exits with status 1.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::{Arc, OnceLock};

use glam::{Mat4, Quat, Vec3, Vec4};
use rw_anim::anim::{AnimRegistry, Interpolator};
use rw_anim::stdkey::HAnimInterpFrame;
use rw_anim::{cmpkey, hanim, skin, stdkey};
use rw_core::clump::Clump;
use rw_core::frame::FrameId;
use rw_core::types::RwMatrix;
use rw_core::{Engine, RwFile};
use serde_json::Value;

// ---------------------------------------------------------------------------------------
// Helpers

fn rwkit(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rwkit"))
        .args(args)
        .output()
        .expect("rwkit runs")
}

/// The corpus folder (`RWKIT_CORPUS`, relative to the project root, else
/// `../shared/corpus`), or `None` with a loud notice.
fn corpus() -> Option<PathBuf> {
    rw_corpus::root()
}

/// A scratch folder of this test run.
fn out_dir() -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("gltf-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The project root.
fn project_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// One corpus export: the clump, its animations, extra arguments.
struct Case {
    name: &'static str,
    dff: &'static str,
    anims: &'static [&'static str],
    args: &'static [&'static str],
}

const H1: &str = "rwsdk37/examples/hanim1/models";

const CASES: &[Case] = &[
    Case {
        name: "hanim1",
        dff: "rwsdk37/examples/hanim1/models/clump.dff",
        anims: &[
            "rwsdk37/examples/hanim1/models/anim0.anm",
            "rwsdk37/examples/hanim4/models/compressed.anm",
        ],
        args: &[],
    },
    Case {
        name: "hanim2",
        dff: "rwsdk37/examples/hanim2/models/base.dff",
        anims: &["rwsdk37/examples/hanim2/models/base.anm"],
        args: &[],
    },
    Case {
        name: "hanimsub",
        dff: "rwsdk37/examples/hanimsub/models/tophalf.dff",
        anims: &["rwsdk37/examples/hanimsub/models/clump.anm"],
        args: &[],
    },
    Case {
        name: "wuzimu",
        dff: "gta/wuzimu.dff",
        anims: &[],
        args: &[],
    },
    Case {
        name: "wuzimu-zup",
        dff: "gta/wuzimu.dff",
        anims: &[],
        args: &["--up", "z"],
    },
    Case {
        name: "cube",
        dff: "rwsdk37/examples/Tutorials/Tutorial2/models/cube.dff",
        anims: &[],
        args: &["--up", "z"],
    },
    Case {
        name: "sphere",
        dff: "rwsdk37/examples/matfx1/models/sphere.dff",
        anims: &[],
        args: &[],
    },
    Case {
        name: "dice",
        dff: "rwsdk37/viewers/clmpview/models/dice.dff",
        anims: &[],
        args: &[],
    },
];

/// Exports `dff` with `anims` and `args` to `out`, asserting success.
fn export(dff: &Path, anims: &[PathBuf], args: &[&str], out: &Path) {
    let mut a: Vec<String> = vec!["export".into(), "gltf".into(), dff.display().to_string()];
    for anim in anims {
        a.push("--anim".into());
        a.push(anim.display().to_string());
    }
    a.extend(args.iter().map(|s| s.to_string()));
    a.push("-o".into());
    a.push(out.display().to_string());
    let refs: Vec<&str> = a.iter().map(String::as_str).collect();
    let o = rwkit(&refs);
    assert!(
        o.status.success(),
        "{}: {}",
        dff.display(),
        String::from_utf8_lossy(&o.stderr)
    );
}

/// One corpus export done: the case, the clump's path, the `.glb`'s path.
type Exported = (&'static Case, PathBuf, PathBuf);

/// The corpus exports, made once for all tests.
fn corpus_exports() -> Option<&'static [Exported]> {
    static EXPORTS: OnceLock<Option<Vec<Exported>>> = OnceLock::new();
    EXPORTS
        .get_or_init(|| {
            let root = corpus()?;
            let dir = out_dir();
            Some(
                CASES
                    .iter()
                    .map(|c| {
                        let dff = root.join(c.dff);
                        let anims: Vec<PathBuf> = c.anims.iter().map(|a| root.join(a)).collect();
                        let out = dir.join(format!("{}.glb", c.name));
                        export(&dff, &anims, c.args, &out);
                        (c, dff, out)
                    })
                    .collect(),
            )
        })
        .as_deref()
}

/// An engine with RpHAnim and RpSkin.
fn engine() -> Engine {
    let mut e = Engine::init();
    hanim::attach(&mut e).unwrap();
    skin::attach(&mut e).unwrap();
    e.open().unwrap();
    e.start().unwrap();
    e
}

fn read_clump(path: &Path) -> Clump {
    let bytes = std::fs::read(path).unwrap();
    let f = RwFile::read(&bytes, &engine()).unwrap().file;
    f.clump().unwrap().clone()
}

// ---------------------------------------------------------------------------------------
// A small glTF reader and evaluator (what a viewer computes)

/// A parsed `.glb`.
struct Doc {
    json: Value,
    bin: Vec<u8>,
}

fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(b[at..at + 4].try_into().unwrap())
}

/// Parses a `.glb`, checking the container: magic, version, total length, chunk types,
/// 4-byte chunk lengths, JSON padded with spaces.
fn parse_glb(bytes: &[u8]) -> Doc {
    assert_eq!(&bytes[0..4], b"glTF");
    assert_eq!(u32_at(bytes, 4), 2);
    assert_eq!(u32_at(bytes, 8) as usize, bytes.len());
    let json_len = u32_at(bytes, 12) as usize;
    assert_eq!(u32_at(bytes, 16), 0x4E4F_534A, "JSON chunk first");
    assert_eq!(json_len % 4, 0);
    let json_bytes = &bytes[20..20 + json_len];
    let json: Value = serde_json::from_slice(json_bytes).unwrap();
    let end = json_bytes.iter().rposition(|&b| b != b' ').unwrap();
    assert_eq!(json_bytes[end], b'}');
    let mut bin = Vec::new();
    let at = 20 + json_len;
    if at < bytes.len() {
        let bin_len = u32_at(bytes, at) as usize;
        assert_eq!(u32_at(bytes, at + 4), 0x004E_4942, "BIN chunk second");
        assert_eq!(bin_len % 4, 0);
        bin = bytes[at + 8..at + 8 + bin_len].to_vec();
        assert_eq!(at + 8 + bin_len, bytes.len());
        let declared = json["buffers"][0]["byteLength"].as_u64().unwrap() as usize;
        assert!(declared <= bin_len && bin_len - declared < 4);
    }
    Doc { json, bin }
}

fn components(t: &str) -> usize {
    match t {
        "SCALAR" => 1,
        "VEC2" => 2,
        "VEC3" => 3,
        "VEC4" => 4,
        "MAT4" => 16,
        other => panic!("accessor type {other}"),
    }
}

impl Doc {
    fn count(&self, what: &str) -> usize {
        self.json[what].as_array().map_or(0, Vec::len)
    }

    /// Accessor `i` as rows of numbers (integers converted, normalised ones not scaled).
    fn accessor(&self, i: u64) -> Vec<Vec<f32>> {
        let a = &self.json["accessors"][i as usize];
        let v = &self.json["bufferViews"][a["bufferView"].as_u64().unwrap() as usize];
        let base = v["byteOffset"].as_u64().unwrap_or(0) as usize
            + a["byteOffset"].as_u64().unwrap_or(0) as usize;
        let n = components(a["type"].as_str().unwrap());
        let count = a["count"].as_u64().unwrap() as usize;
        let (size, read): (usize, fn(&[u8]) -> f32) = match a["componentType"].as_u64().unwrap() {
            5126 => (4, |b| f32::from_le_bytes(b.try_into().unwrap())),
            5125 => (4, |b| u32::from_le_bytes(b.try_into().unwrap()) as f32),
            5123 => (2, |b| f32::from(u16::from_le_bytes(b.try_into().unwrap()))),
            5121 => (1, |b| f32::from(b[0])),
            other => panic!("component type {other}"),
        };
        assert_eq!(base % size, 0, "accessor {i} misaligned");
        assert!(base + count * n * size <= self.bin.len());
        (0..count)
            .map(|e| {
                (0..n)
                    .map(|c| {
                        let at = base + (e * n + c) * size;
                        read(&self.bin[at..at + size])
                    })
                    .collect()
            })
            .collect()
    }

    fn attribute(&self, prim: &Value, name: &str) -> Option<Vec<Vec<f32>>> {
        prim["attributes"][name].as_u64().map(|i| self.accessor(i))
    }

    /// Each node's parent.
    fn parents(&self) -> Vec<Option<usize>> {
        let mut p = vec![None; self.count("nodes")];
        for (i, n) in self.json["nodes"].as_array().unwrap().iter().enumerate() {
            for c in n["children"].as_array().into_iter().flatten() {
                let c = c.as_u64().unwrap() as usize;
                assert!(p[c].is_none(), "node {c} has two parents");
                p[c] = Some(i);
            }
        }
        p
    }

    /// Every node's local (T, R, S), animation `anim` (if any) sampled at `time`.
    fn locals(&self, anim: Option<usize>, time: f32) -> Vec<(Vec3, Quat, Vec3)> {
        let v3 = |v: &Value, d: Vec3| {
            v.as_array().map_or(d, |a| {
                Vec3::new(
                    a[0].as_f64().unwrap() as f32,
                    a[1].as_f64().unwrap() as f32,
                    a[2].as_f64().unwrap() as f32,
                )
            })
        };
        let mut out: Vec<(Vec3, Quat, Vec3)> = self.json["nodes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|n| {
                let r = n["rotation"].as_array().map_or(Quat::IDENTITY, |a| {
                    let f = |i: usize| a[i].as_f64().unwrap() as f32;
                    Quat::from_xyzw(f(0), f(1), f(2), f(3))
                });
                (
                    v3(&n["translation"], Vec3::ZERO),
                    r,
                    v3(&n["scale"], Vec3::ONE),
                )
            })
            .collect();
        let Some(a) = anim else { return out };
        let anim = &self.json["animations"][a];
        for ch in anim["channels"].as_array().unwrap() {
            let s = &anim["samplers"][ch["sampler"].as_u64().unwrap() as usize];
            assert_eq!(s["interpolation"], "LINEAR");
            let times: Vec<f32> = self
                .accessor(s["input"].as_u64().unwrap())
                .into_iter()
                .map(|v| v[0])
                .collect();
            let values = self.accessor(s["output"].as_u64().unwrap());
            let (k, alpha) = match times.iter().rposition(|&t| t <= time) {
                None => (0, 0.0),
                Some(k) if k + 1 >= times.len() => (k, 0.0),
                Some(k) => (k, (time - times[k]) / (times[k + 1] - times[k])),
            };
            let next = (k + 1).min(times.len() - 1);
            let node = ch["target"]["node"].as_u64().unwrap() as usize;
            match ch["target"]["path"].as_str().unwrap() {
                "translation" => {
                    let a = Vec3::from_slice(&values[k]);
                    let b = Vec3::from_slice(&values[next]);
                    out[node].0 = a.lerp(b, alpha);
                }
                "rotation" => {
                    let a = Quat::from_slice(&values[k]);
                    let b = Quat::from_slice(&values[next]);
                    out[node].1 = a.slerp(b, alpha);
                }
                other => panic!("channel path {other}"),
            }
        }
        out
    }

    /// Every node's global matrix for [`Doc::locals`].
    fn globals(&self, anim: Option<usize>, time: f32) -> Vec<Mat4> {
        let locals = self.locals(anim, time);
        let parents = self.parents();
        let mut g: Vec<Option<Mat4>> = vec![None; locals.len()];
        for i in 0..locals.len() {
            let mut chain = vec![i];
            while let Some(p) = parents[*chain.last().unwrap()] {
                if g[p].is_some() {
                    break;
                }
                chain.push(p);
            }
            for &n in chain.iter().rev() {
                let (t, r, s) = locals[n];
                let l = Mat4::from_scale_rotation_translation(s, r, t);
                g[n] = Some(parents[n].map_or(l, |p| g[p].unwrap() * l));
            }
        }
        g.into_iter().map(Option::unwrap).collect()
    }

    /// The world positions of the skinned mesh on the node whose name ends with
    /// `atomic {index}`.
    fn skinned_positions(&self, atomic: usize, anim: Option<usize>, time: f32) -> Vec<Vec3> {
        let suffix = format!("atomic {atomic}");
        let node = self.json["nodes"]
            .as_array()
            .unwrap()
            .iter()
            .find(|n| {
                n["skin"].is_u64() && n["name"].as_str().is_some_and(|s| s.ends_with(&suffix))
            })
            .unwrap_or_else(|| panic!("no skinned node for {suffix}"));
        let skin = &self.json["skins"][node["skin"].as_u64().unwrap() as usize];
        let joints: Vec<usize> = skin["joints"]
            .as_array()
            .unwrap()
            .iter()
            .map(|j| j.as_u64().unwrap() as usize)
            .collect();
        let ibms: Vec<Mat4> = self
            .accessor(skin["inverseBindMatrices"].as_u64().unwrap())
            .iter()
            .map(|m| Mat4::from_cols_slice(m))
            .collect();
        let g = self.globals(anim, time);
        let palette: Vec<Mat4> = joints
            .iter()
            .zip(&ibms)
            .map(|(&j, ibm)| g[j] * *ibm)
            .collect();
        let mesh = &self.json["meshes"][node["mesh"].as_u64().unwrap() as usize];
        let prim = &mesh["primitives"][0];
        let pos = self.attribute(prim, "POSITION").unwrap();
        let js = self.attribute(prim, "JOINTS_0").unwrap();
        let ws = self.attribute(prim, "WEIGHTS_0").unwrap();
        pos.iter()
            .zip(js.iter().zip(&ws))
            .map(|(p, (j, w))| {
                let p = Vec3::from_slice(p).extend(1.0);
                let mut acc = Vec4::ZERO;
                for k in 0..4 {
                    acc += w[k] * (palette[j[k] as usize] * p);
                }
                acc.truncate()
            })
            .collect()
    }
}

// ---------------------------------------------------------------------------------------
// RenderWare's side of a pose

/// World positions of every skinned atomic of the clump at `dff`, posed by RenderWare's
/// interpolator at `fraction` of the duration of `anm` (or in the bind pose: the frames'
/// modelling matrices), and the time in seconds.
fn rw_skinned_positions(dff: &Path, anm: Option<&Path>, fraction: f32) -> (Vec<Vec<Vec3>>, f32) {
    let mut c = read_clump(dff);
    let hf = hanim::clump_find_hierarchy(&c).unwrap();
    let mut time = 0.0;
    let locals: Option<Vec<RwMatrix>> = anm.map(|p| {
        let mut reg = AnimRegistry::new();
        stdkey::register(&mut reg).unwrap();
        cmpkey::register(&mut reg).unwrap();
        let a = reg.read_anm(&std::fs::read(p).unwrap()).unwrap();
        time = fraction * a.duration();
        let n = a.num_nodes().unwrap();
        let playable = a.into_playable::<HAnimInterpFrame>().unwrap();
        let mut interp = Interpolator::<HAnimInterpFrame>::new(n, 36);
        interp.set_current_anim(Arc::clone(&playable)).unwrap();
        if time > 0.0 {
            interp.add_anim_time(time).unwrap();
        }
        (0..n).map(|i| interp.apply(i).unwrap()).collect()
    });
    hanim::with_frame_hierarchy(&mut c.frames, hf, |h, f| {
        h.attach(f)?;
        let locals = locals.unwrap_or_else(|| {
            h.nodes()
                .iter()
                .map(|n| *f.matrix(n.frame.unwrap()).unwrap())
                .collect()
        });
        h.update_matrices(f, &locals)
    })
    .unwrap();
    let positions = (0..c.atomics.len())
        .map(|a| {
            skin::atomic_set_hierarchy(&mut c.atomics[a], Some(hf));
            let sv = skin::clump_skin_atomic(&mut c, a).unwrap();
            let ltm = c
                .frames
                .get_ltm(FrameId(c.atomics[a].frame as u32))
                .unwrap();
            sv.positions
                .iter()
                .map(|&p| ltm.transform_point(p))
                .collect()
        })
        .collect();
    (positions, time)
}

/// The largest distance between matching points, relative to `extent`.
fn relative_error(a: &[Vec3], b: &[Vec3], extent: f32) -> f32 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(p, q)| (*p - *q).length())
        .fold(0.0, f32::max)
        / extent
}

/// The radius of a point set around its centroid.
fn extent(points: &[Vec3]) -> f32 {
    let c = points.iter().copied().sum::<Vec3>() / points.len() as f32;
    points
        .iter()
        .map(|p| (*p - c).length())
        .fold(1e-3, f32::max)
}

// ---------------------------------------------------------------------------------------
// The validator

/// Runs `tools/gltf-validator/validate.js` on `files` and returns its report, or `None`
/// (with a loud notice) when Node.js or the installed validator is missing and
/// `RWKIT_REQUIRE_GLTF_VALIDATOR` is not `1`.
fn validate(files: &[PathBuf]) -> Option<Value> {
    let tool = project_root().join("tools/gltf-validator");
    let required = std::env::var("RWKIT_REQUIRE_GLTF_VALIDATOR").is_ok_and(|v| v == "1");
    let skip = |why: String| {
        assert!(!required, "RWKIT_REQUIRE_GLTF_VALIDATOR=1 but {why}");
        eprintln!(
            "\n*** SKIPPED: glTF validation ({why}; run `npm ci --prefix tools/gltf-validator`) ***\n"
        );
        None
    };
    if !tool.join("node_modules/gltf-validator").is_dir() {
        return skip(format!(
            "{} is not installed",
            tool.join("node_modules").display()
        ));
    }
    let out = match Command::new("node")
        .arg(tool.join("validate.js"))
        .args(files)
        .output()
    {
        Ok(o) => o,
        Err(e) => return skip(format!("node cannot run: {e}")),
    };
    let report: Value = serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "validate.js printed no report ({e}): {}",
            String::from_utf8_lossy(&out.stderr)
        )
    });
    assert_eq!(
        out.status.success(),
        report["errors"] == 0,
        "exit status and error count disagree"
    );
    Some(report)
}

/// Asserts that a validator report lists no errors, printing its counts.
fn assert_no_errors(report: &Value) {
    for f in report["files"].as_array().unwrap() {
        eprintln!(
            "validator: {}: {} errors, {} warnings, {} infos, {} hints",
            f["file"].as_str().unwrap(),
            f["errors"],
            f["warnings"],
            f["infos"],
            f["hints"]
        );
        assert_eq!(f["errors"], 0, "{f:#}");
    }
}

// ---------------------------------------------------------------------------------------
// Tests

/// The built-in sample cube (no corpus needed) exports to a valid document with one mesh
/// of 24 vertices and the geometry's bounds.
#[test]
fn sample_cube_exports_and_validates() {
    let dir = out_dir();
    let dff = dir.join("sample.dff");
    std::fs::write(
        &dff,
        rw_core::sample::cube_clump_bytes(&Engine::default()).unwrap(),
    )
    .unwrap();
    let glb = dir.join("sample.glb");
    export(&dff, &[], &[], &glb);
    let doc = parse_glb(&std::fs::read(&glb).unwrap());
    let clump = read_clump(&dff);
    let g = clump.atomic_geometry(0).unwrap();
    assert_eq!(doc.count("meshes"), 1);
    let prim = &doc.json["meshes"][0]["primitives"][0];
    let pos = doc.attribute(prim, "POSITION").unwrap();
    assert_eq!(pos.len(), g.vertex_count());
    assert!(
        doc.json["accessors"][prim["attributes"]["POSITION"].as_u64().unwrap() as usize]["min"]
            .is_array()
    );
    if let Some(report) = validate(&[glb]) {
        assert_no_errors(&report);
    }
}

/// Every corpus export passes the Khronos validator without errors.
#[test]
fn corpus_exports_validate() {
    let Some(exports) = corpus_exports() else {
        return;
    };
    let files: Vec<PathBuf> = exports.iter().map(|(_, _, glb)| glb.clone()).collect();
    if let Some(report) = validate(&files) {
        assert_eq!(report["files"].as_array().unwrap().len(), files.len());
        assert_no_errors(&report);
    }
}

/// The structure of each corpus export against its clump: one mesh per geometry with the
/// geometry's vertex count and POSITION bounds equal to its vertices' box, a node with a mesh
/// per atomic, one joint per hierarchy node (distinct nodes), two channels per node and
/// animation with strictly increasing times, embedded PNG textures where the images exist.
#[test]
fn corpus_structure_matches_the_clumps() {
    let Some(exports) = corpus_exports() else {
        return;
    };
    for (case, dff, glb) in exports {
        let name = case.name;
        let doc = parse_glb(&std::fs::read(glb).unwrap());
        let clump = read_clump(dff);
        let meshes = doc.json["meshes"].as_array().unwrap();
        assert_eq!(meshes.len(), clump.geometries().len(), "{name}: meshes");
        for m in meshes {
            let mname = m["name"].as_str().unwrap();
            let atomic: usize = mname.strip_prefix("atomic ").unwrap().parse().unwrap();
            let g = clump.atomic_geometry(atomic).unwrap();
            for prim in m["primitives"].as_array().unwrap() {
                let a = &doc.json["accessors"]
                    [prim["attributes"]["POSITION"].as_u64().unwrap() as usize];
                assert_eq!(a["count"], g.vertex_count(), "{name} {mname}");
                let verts = &g.morph_targets[0].vertices;
                for (k, bound) in [("min", f32::min as fn(f32, f32) -> f32), ("max", f32::max)] {
                    let want: Vec<f32> = (0..3)
                        .map(|c| verts.iter().map(|v| v[c]).reduce(bound).unwrap())
                        .collect();
                    let have: Vec<f32> = a[k]
                        .as_array()
                        .unwrap_or_else(|| panic!("{name} {mname}: no POSITION {k}"))
                        .iter()
                        .map(|x| x.as_f64().unwrap() as f32)
                        .collect();
                    assert_eq!(have, want, "{name} {mname}: POSITION {k}");
                }
                let tris = prim["indices"].as_u64().map(|i| doc.accessor(i)).unwrap();
                assert!(tris.len() % 3 == 0 && !tris.is_empty());
                assert!(tris.iter().all(|i| (i[0] as usize) < g.vertex_count()));
                if g.tex_coords.len() > 1 {
                    assert!(
                        prim["attributes"]["TEXCOORD_1"].is_u64(),
                        "{name}: UV set 2"
                    );
                }
            }
        }
        let with_mesh = doc.json["nodes"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|n| n["mesh"].is_u64())
            .count();
        assert_eq!(with_mesh, clump.atomics.len(), "{name}: mesh nodes");

        let hierarchy = hanim::clump_get_hierarchy(&clump);
        match hierarchy {
            Some(h) => {
                assert!(doc.count("skins") >= 1, "{name}: skins");
                for s in doc.json["skins"].as_array().unwrap() {
                    let joints = s["joints"].as_array().unwrap();
                    assert_eq!(joints.len(), h.num_nodes(), "{name}: joints");
                    let mut distinct: Vec<u64> =
                        joints.iter().map(|j| j.as_u64().unwrap()).collect();
                    distinct.sort();
                    distinct.dedup();
                    assert_eq!(distinct.len(), joints.len(), "{name}: distinct joints");
                    let ibm = doc.accessor(s["inverseBindMatrices"].as_u64().unwrap());
                    assert_eq!(ibm.len(), h.num_nodes());
                    assert!(ibm
                        .iter()
                        .all(|m| m[3] == 0.0 && m[7] == 0.0 && m[11] == 0.0 && m[15] == 1.0));
                }
                let anims = doc.json["animations"].as_array().map_or(&[][..], |a| a);
                assert_eq!(anims.len(), case.anims.len(), "{name}: animations");
                for a in anims {
                    let channels = a["channels"].as_array().unwrap();
                    assert_eq!(channels.len(), 2 * h.num_nodes(), "{name}: channels");
                    for s in a["samplers"].as_array().unwrap() {
                        let input = &doc.json["accessors"][s["input"].as_u64().unwrap() as usize];
                        assert!(input["min"].is_array() && input["max"].is_array());
                        let times = doc.accessor(s["input"].as_u64().unwrap());
                        assert!(times.windows(2).all(|w| w[0][0] < w[1][0]), "{name}: times");
                        assert!(times[0][0] >= 0.0);
                    }
                }
            }
            None => {
                assert_eq!(doc.count("skins"), 0);
                assert_eq!(doc.count("animations"), 0);
            }
        }
        let images = doc.json["images"].as_array().map_or(0, Vec::len);
        if matches!(name, "sphere" | "dice") {
            assert_eq!(images, 1, "{name}: images");
            let img = &doc.json["images"][0];
            assert_eq!(img["mimeType"], "image/png");
            let v = &doc.json["bufferViews"][img["bufferView"].as_u64().unwrap() as usize];
            let at = v["byteOffset"].as_u64().unwrap() as usize;
            assert_eq!(&doc.bin[at..at + 8], b"\x89PNG\r\n\x1a\n");
            let mat = &doc.json["materials"][0]["pbrMetallicRoughness"];
            assert!(mat["baseColorTexture"]["index"].is_u64(), "{name}: texture");
        }
    }
}

/// What a glTF viewer computes for the skinned, animated exports equals RenderWare's own
/// skinning: the bind pose of every skinned clump, and for hanim1 (standard and compressed
/// keyframes), hanim2 and hanimsub the pose at several times of each animation.
#[test]
fn corpus_poses_match_renderware_skinning() {
    let Some(exports) = corpus_exports() else {
        return;
    };
    let root = corpus().unwrap();
    let z_up = Mat4::from_rotation_x(-std::f32::consts::FRAC_PI_2);
    for (case, dff, glb) in exports {
        let clump = read_clump(dff);
        if hanim::clump_get_hierarchy(&clump).is_none() {
            continue;
        }
        let doc = parse_glb(&std::fs::read(glb).unwrap());
        let turn = if case.args.contains(&"z") {
            z_up
        } else {
            Mat4::IDENTITY
        };
        let mut poses: Vec<(Option<usize>, Option<PathBuf>, f32)> = vec![(None, None, 0.0)];
        for (i, a) in case.anims.iter().enumerate() {
            for f in [0.0, 0.37, 0.81] {
                poses.push((Some(i), Some(root.join(a)), f));
            }
        }
        for (anim, anm, fraction) in poses {
            let (rw, time) = rw_skinned_positions(dff, anm.as_deref(), fraction);
            let all: Vec<Vec3> = rw.iter().flatten().copied().collect();
            let size = extent(&all);
            // RenderWare turns its keyframes' quaternions into matrices without normalising
            // them (|q| is 1 ± 6e-5 in anim0.anm, further off once compressed); glTF
            // normalises. In the bind pose only the stored inverse bone matrices differ from
            // the exact inverses of the frames.
            let tolerance = if anim.is_some() { 1e-3 } else { 1e-4 };
            for (a, want) in rw.iter().enumerate() {
                let want: Vec<Vec3> = want.iter().map(|&p| turn.transform_point3(p)).collect();
                let have = doc.skinned_positions(a, anim, time);
                let e = relative_error(&have, &want, size);
                assert!(
                    e < tolerance,
                    "{} atomic {a}, animation {anim:?} at {time} s: error {e} of the size",
                    case.name
                );
            }
        }
    }
}

/// Bad input exits with status 1 and one `rwkit:` message, and writes nothing.
#[test]
fn bad_input_exits_1() {
    let dir = out_dir();
    let garbage = dir.join("garbage.dff");
    std::fs::write(&garbage, b"this is not a RenderWare stream").unwrap();
    let out = dir.join("bad.glb");
    let sample = dir.join("bad-sample.dff");
    let cube = rw_core::sample::cube_clump_bytes(&Engine::default()).unwrap();
    std::fs::write(&sample, &cube).unwrap();
    let truncated = dir.join("truncated.dff");
    std::fs::write(&truncated, &cube[..cube.len() / 2]).unwrap();
    let missing = dir.join("missing.dff");
    let (g, s, t, m, o) = (
        garbage.to_str().unwrap(),
        sample.to_str().unwrap(),
        truncated.to_str().unwrap(),
        missing.to_str().unwrap(),
        out.to_str().unwrap(),
    );
    let mut cases: Vec<Vec<String>> = vec![
        vec![g.into()],
        vec![t.into()],
        vec![m.into()],
        // An animation for a clump without a hierarchy, and an animation that is garbage.
        vec![s.into(), "--anim".into(), g.into()],
        vec![s.into(), "--txd".into(), g.into()],
    ];
    if let Some(root) = corpus() {
        let r = |p: &str| root.join(p).display().to_string();
        // A texture dictionary is not a clump; a sub-hierarchy animation has fewer nodes
        // than the clump's hierarchy; the cube has no hierarchy.
        cases.push(vec![r("rwsdk37/viewers/clmpview/models/dice_d3d9.txd")]);
        cases.push(vec![
            r("rwsdk37/examples/hanimsub/models/tophalf.dff"),
            "--anim".into(),
            r("rwsdk37/examples/hanimsub/models/lleg.anm"),
        ]);
        cases.push(vec![
            r("rwsdk37/examples/Tutorials/Tutorial2/models/cube.dff"),
            "--anim".into(),
            r(&format!("{H1}/anim0.anm")),
        ]);
    }
    for args in cases {
        let mut a = vec!["export", "gltf"];
        a.extend(args.iter().map(String::as_str));
        a.extend(["-o", o]);
        let r = rwkit(&a);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.lines().any(|l| l.starts_with("rwkit: ")),
            "{args:?}: {err}"
        );
        assert!(!out.exists(), "{args:?} wrote {o}");
    }
    let usage = rwkit(&["export", "gltf"]);
    assert_ne!(usage.status.code(), Some(0));
}

/// Every clump of the corpus exports, and the validator finds no errors in any of them.
#[test]
fn every_corpus_clump_exports_and_validates() {
    let Some(root) = corpus() else { return };
    let mut stack = vec![root];
    let mut clumps = Vec::new();
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x.eq_ignore_ascii_case("dff")) {
                clumps.push(p);
            }
        }
    }
    clumps.sort();
    assert!(clumps.len() >= 30, "{} clumps", clumps.len());
    let dir = out_dir().join("all");
    std::fs::create_dir_all(&dir).unwrap();
    let files: Vec<PathBuf> = clumps
        .iter()
        .enumerate()
        .map(|(i, dff)| {
            let out = dir.join(format!("{i}.glb"));
            export(dff, &[], &[], &out);
            parse_glb(&std::fs::read(&out).unwrap());
            out
        })
        .collect();
    if let Some(report) = validate(&files) {
        assert_no_errors(&report);
    }
}

/// A small deterministic generator (xorshift64*) for the mutation test.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// `bytes` with a few bytes overwritten, or cut short.
fn mutate(bytes: &[u8], rng: &mut Rng) -> Vec<u8> {
    let mut b = bytes.to_vec();
    if rng.below(8) == 0 {
        b.truncate(rng.below(b.len()));
        return b;
    }
    for _ in 0..=rng.below(8) {
        let i = rng.below(b.len());
        b[i] = rng.next() as u8;
    }
    b
}

/// Damaged clumps and animations never crash the exporter (exit 0 or 1), and whatever it
/// still exports passes the validator without errors.
#[test]
fn damaged_input_exits_0_or_1_and_exports_stay_valid() {
    let dir = out_dir().join("damaged");
    std::fs::create_dir_all(&dir).unwrap();
    // (clump, animation, number of runs)
    type Source = (Vec<u8>, Option<Vec<u8>>, usize);
    let mut sources: Vec<Source> = vec![(
        rw_core::sample::cube_clump_bytes(&Engine::default()).unwrap(),
        None,
        100,
    )];
    if let Some(root) = corpus() {
        let read = |p: &str| std::fs::read(root.join(p)).unwrap();
        sources.push((read("gta/wuzimu.dff"), None, 100));
        sources.push((
            read("rwsdk37/examples/hanim2/models/base.dff"),
            Some(read("rwsdk37/examples/hanim2/models/base.anm")),
            40,
        ));
    }
    let mut rng = Rng(0x5EED_1234_ABCD_0001);
    let mut exported = Vec::new();
    for (s, (dff, anim, runs)) in sources.iter().enumerate() {
        for run in 0..*runs {
            let input = dir.join(format!("{s}-{run}.dff"));
            let anm = dir.join(format!("{s}-{run}.anm"));
            let out = dir.join(format!("{s}-{run}.glb"));
            // With an animation, damage the clump or the animation.
            let damage_anim = anim.is_some() && rng.below(2) == 0;
            let dff_bytes = if damage_anim {
                dff.clone()
            } else {
                mutate(dff, &mut rng)
            };
            std::fs::write(&input, dff_bytes).unwrap();
            let mut args = vec!["export", "gltf", input.to_str().unwrap()];
            if let Some(bytes) = anim {
                let b = if damage_anim {
                    mutate(bytes, &mut rng)
                } else {
                    bytes.clone()
                };
                std::fs::write(&anm, b).unwrap();
                args.extend(["--anim", anm.to_str().unwrap()]);
            }
            args.extend(["-o", out.to_str().unwrap()]);
            let r = rwkit(&args);
            let code = r.status.code();
            assert!(
                matches!(code, Some(0 | 1)),
                "{}: exit {code:?}: {}",
                input.display(),
                String::from_utf8_lossy(&r.stderr)
            );
            if code == Some(0) {
                exported.push(out);
            }
        }
    }
    assert!(!exported.is_empty());
    if let Some(report) = validate(&exported) {
        assert_no_errors(&report);
    }
}

// ---------------------------------------------------------------------------------------
// RpMorph: morph targets and the weights animation

fn morph_engine() -> Engine {
    let mut e = Engine::init();
    rw_anim::morph::attach(&mut e).unwrap();
    e.open().unwrap();
    e.start().unwrap();
    e
}

/// The weights of a glTF LINEAR `weights` sampler at `time` (clamped to the keys).
fn sample_weights(times: &[f32], values: &[f32], targets: usize, time: f32) -> Vec<f32> {
    let key = |i: usize| values[i * targets..(i + 1) * targets].to_vec();
    if time <= times[0] {
        return key(0);
    }
    for i in 1..times.len() {
        if time <= times[i] {
            let f = (time - times[i - 1]) / (times[i] - times[i - 1]);
            let (a, b) = (key(i - 1), key(i));
            return a.iter().zip(&b).map(|(x, y)| x + (y - x) * f).collect();
        }
    }
    key(times.len() - 1)
}

/// The positions a glTF viewer shows for the first primitive of `mesh` with the first
/// sampler of animation 0 at `time`: base + Σ weight·delta.
fn morphed_positions(doc: &Doc, mesh: usize, time: f32) -> Vec<Vec3> {
    let prim = &doc.json["meshes"][mesh]["primitives"][0];
    let base = doc.attribute(prim, "POSITION").unwrap();
    let targets = prim["targets"].as_array().unwrap();
    let anim = &doc.json["animations"][0];
    let sampler = &anim["samplers"][0];
    let times: Vec<f32> = doc
        .accessor(sampler["input"].as_u64().unwrap())
        .iter()
        .map(|r| r[0])
        .collect();
    let values: Vec<f32> = doc
        .accessor(sampler["output"].as_u64().unwrap())
        .iter()
        .map(|r| r[0])
        .collect();
    let w = sample_weights(&times, &values, targets.len(), time);
    let deltas: Vec<Vec<Vec<f32>>> = targets
        .iter()
        .map(|t| doc.accessor(t["POSITION"].as_u64().unwrap()))
        .collect();
    (0..base.len())
        .map(|v| {
            let mut p = Vec3::new(base[v][0], base[v][1], base[v][2]);
            for (k, d) in deltas.iter().enumerate() {
                p += Vec3::new(d[v][0], d[v][1], d[v][2]) * w[k];
            }
            p
        })
        .collect()
}

/// RenderWare's shape of atomic 0 after playing `time` seconds from the start.
fn rw_morphed_positions(clump: &Clump, time: f32) -> Vec<Vec3> {
    let mut c = clump.clone();
    rw_anim::morph::clump_atomic_add_time(&mut c, 0, time).unwrap();
    let ip = c.atomics[0].interpolator;
    rw_anim::morph::interpolated_vertices(c.atomic_geometry(0).unwrap(), &ip)
        .unwrap()
        .positions
}

/// hand.dff exports with its 13 RpMorph targets as 12 glTF targets (deltas to target 0,
/// NORMAL deltas too) and an animation "morph" of one `weights` channel on the mesh's
/// node with a key at each of the 12 interpolators' ends (0, 1/6 … 2 s); the validator finds
/// no errors; and at any time the viewer's shape (base + Σ weight·delta) is RenderWare's
/// (RpMorphAtomicAddTime + the R-MO-10 lerp).
#[test]
fn morph_clump_exports_targets_and_weights() {
    let Some(root) = corpus() else { return };
    let dff = root.join("rwsdk37/examples/morph/models/hand.dff");
    let glb = out_dir().join("hand-morph.glb");
    export(&dff, &[], &[], &glb);
    let doc = parse_glb(&std::fs::read(&glb).unwrap());
    let clump = RwFile::read(&std::fs::read(&dff).unwrap(), &morph_engine())
        .unwrap()
        .file
        .clump()
        .unwrap()
        .clone();
    let g = clump.atomic_geometry(0).unwrap();
    let mesh = &doc.json["meshes"][0];
    assert_eq!(mesh["weights"].as_array().unwrap().len(), 12);
    for prim in mesh["primitives"].as_array().unwrap() {
        let targets = prim["targets"].as_array().unwrap();
        assert_eq!(targets.len(), 12);
        for (k, t) in targets.iter().enumerate() {
            let a = &doc.json["accessors"][t["POSITION"].as_u64().unwrap() as usize];
            assert!(a["min"].is_array() && a["max"].is_array());
            let d = doc.accessor(t["POSITION"].as_u64().unwrap());
            let n = doc.accessor(t["NORMAL"].as_u64().unwrap());
            let (t0, tk) = (&g.morph_targets[0], &g.morph_targets[k + 1]);
            for v in [0, 1, 900, 1784] {
                let want = tk.vertices[v] - t0.vertices[v];
                assert_eq!(d[v], want.to_array().to_vec(), "target {k} vertex {v}");
                let want = tk.normals[v] - t0.normals[v];
                assert_eq!(n[v], want.to_array().to_vec());
            }
        }
    }
    let anims = doc.json["animations"].as_array().unwrap();
    assert_eq!(anims.len(), 1);
    assert_eq!(anims[0]["name"], "morph");
    let ch = &anims[0]["channels"].as_array().unwrap();
    assert_eq!(ch.len(), 1);
    assert_eq!(ch[0]["target"]["path"], "weights");
    let node = &doc.json["nodes"][ch[0]["target"]["node"].as_u64().unwrap() as usize];
    assert_eq!(node["mesh"], 0);
    let times = doc.accessor(anims[0]["samplers"][0]["input"].as_u64().unwrap());
    assert_eq!(times.len(), 13);
    for (i, t) in times.iter().enumerate() {
        assert!((t[0] - i as f32 / 6.0).abs() < 1e-5, "key {i} at {}", t[0]);
    }
    let values = doc.accessor(anims[0]["samplers"][0]["output"].as_u64().unwrap());
    assert_eq!(values.len(), 13 * 12);
    // Key i > 0 is the end of interpolator i−1: all weight on target i (glTF target i−1).
    for i in 1..13 {
        for k in 0..12 {
            let want = if k + 1 == i { 1.0 } else { 0.0 };
            assert_eq!(values[i * 12 + k][0], want, "key {i} target {k}");
        }
    }
    let extent = extent(&g.morph_targets[0].vertices);
    for time in [0.0, 0.05, 0.25, 0.9, 1.5, 1.99] {
        let got = morphed_positions(&doc, 0, time);
        let want = rw_morphed_positions(&clump, time);
        let err = relative_error(&got, &want, extent);
        assert!(err < 1e-4, "t = {time}: relative error {err}");
    }
    if let Some(report) = validate(&[glb]) {
        assert_no_errors(&report);
    }
}

/// A chain with jumps (world.dff with interpolators 0: 0→1 over 1 s, 1: 2→3 over 0.5 s,
/// 2: 3→0 over 0.5 s, written to a file by the library): the jump from target 1 to target 2
/// becomes two keys a representable step apart, times stay strictly increasing, the
/// viewer's shape matches RenderWare's inside each interpolator, and the validator finds no
/// errors.
#[test]
fn morph_chain_with_jumps_exports_valid_weights() {
    let Some(root) = corpus() else { return };
    let e = morph_engine();
    let src = root.join("rwsdk37/examples/morph/models/world.dff");
    let mut file = RwFile::read(&std::fs::read(&src).unwrap(), &e)
        .unwrap()
        .file;
    {
        let g = &mut file.clump_mut().unwrap().geometries_mut()[0];
        rw_anim::morph::geometry_create_interpolators(g, 3).unwrap();
        rw_anim::morph::geometry_set_interpolator(g, 0, 0, 1, 1.0).unwrap();
        rw_anim::morph::geometry_set_interpolator(g, 1, 2, 3, 0.5).unwrap();
        rw_anim::morph::geometry_set_interpolator(g, 2, 3, 0, 0.5).unwrap();
    }
    let dir = out_dir();
    let dff = dir.join("world-jumps.dff");
    std::fs::write(&dff, file.to_bytes(&e).unwrap()).unwrap();
    let glb = dir.join("world-jumps.glb");
    export(&dff, &[], &[], &glb);
    let doc = parse_glb(&std::fs::read(&glb).unwrap());
    let sampler = &doc.json["animations"][0]["samplers"][0];
    let times: Vec<f32> = doc
        .accessor(sampler["input"].as_u64().unwrap())
        .iter()
        .map(|r| r[0])
        .collect();
    // 0, 1 (end of 0: target 1), 1⁺ (start of 1: target 2), 1.5, 2.
    assert_eq!(times.len(), 5);
    assert!(times.windows(2).all(|w| w[0] < w[1]));
    assert_eq!(times[1], 1.0);
    assert_eq!(times[2], f32::from_bits(1.0f32.to_bits() + 1));
    assert_eq!(times[4], 2.0);
    let values: Vec<f32> = doc
        .accessor(sampler["output"].as_u64().unwrap())
        .iter()
        .map(|r| r[0])
        .collect();
    assert_eq!(&values[3..6], &[1.0, 0.0, 0.0], "end of 0: target 1");
    assert_eq!(&values[6..9], &[0.0, 1.0, 0.0], "start of 1: target 2");
    let clump = file.clump().unwrap();
    let extent = extent(&clump.atomic_geometry(0).unwrap().morph_targets[0].vertices);
    for time in [0.5, 1.25, 1.75] {
        let err = relative_error(
            &morphed_positions(&doc, 0, time),
            &rw_morphed_positions(clump, time),
            extent,
        );
        assert!(err < 1e-4, "t = {time}: relative error {err}");
    }
    if let Some(report) = validate(&[glb]) {
        assert_no_errors(&report);
    }
}

fn dmorph_engine() -> Engine {
    let mut e = Engine::init();
    rw_anim::dmorph::attach(&mut e).unwrap();
    e.open().unwrap();
    e.start().unwrap();
    e
}

/// RenderWare's shape of face.dff's DMorph atomic after `RpDMorphAtomicSetAnimation` and
/// `RpDMorphAtomicAddTime(time)`, applied by the atomic's render-time vertex update.
fn rw_dmorphed_positions(clump: &Clump, dma: &Path, time: f32) -> Vec<Vec3> {
    use rw_anim::dmorph;
    let anim = std::sync::Arc::new(dmorph::DMorphAnimation::read(dma).unwrap());
    let mut c = clump.clone();
    let i = (0..c.atomics.len())
        .find(|&i| dmorph::geometry_get_num_dmorph_targets(c.atomic_geometry(i).unwrap()) > 0)
        .expect("a DMorph atomic");
    let g = c.atomic_geometry(i).unwrap().clone();
    dmorph::atomic_set_animation(&mut c.atomics[i], &g, Some(anim)).unwrap();
    dmorph::atomic_add_time(&mut c.atomics[i], time).unwrap();
    assert!(dmorph::clump_atomic_build(&mut c, i).unwrap());
    c.atomic_geometry(i).unwrap().morph_targets[0]
        .vertices
        .clone()
}

/// face.dff with face.dma (`--dma`): every delta target becomes a glTF morph target whose
/// POSITION deltas are the target's runs expanded (zero elsewhere), the animation "morph"
/// has one `weights` channel, the validator finds no errors, and at any time the viewer's
/// shape (base + Σ weight·delta) is RenderWare's (SetAnimation, AddTime, vertex update).
#[test]
fn dmorph_clump_exports_delta_targets_and_weights() {
    let Some(root) = corpus() else { return };
    let dir = root.join("rwsdk37/examples/dmorph/models");
    let (dff, dma) = (dir.join("face.dff"), dir.join("face.dma"));
    let glb = out_dir().join("face-dmorph.glb");
    export(&dff, &[], &["--dma", dma.to_str().unwrap()], &glb);
    let doc = parse_glb(&std::fs::read(&glb).unwrap());
    let clump = RwFile::read(&std::fs::read(&dff).unwrap(), &dmorph_engine())
        .unwrap()
        .file
        .clump()
        .unwrap()
        .clone();
    let meshes: Vec<usize> = (0..doc.json["meshes"].as_array().unwrap().len())
        .filter(|&m| doc.json["meshes"][m]["primitives"][0]["targets"].is_array())
        .collect();
    assert_eq!(meshes.len(), 1, "face.dff has one DMorph geometry");
    let mesh = meshes[0];
    let targets = doc.json["meshes"][mesh]["primitives"][0]["targets"]
        .as_array()
        .unwrap();
    assert_eq!(targets.len(), 2, "face.dff's DMorph geometry has 2 targets");
    // The targets' names, as RpDMorphTargetGetName gives them, in the mesh's extras.
    let g = (0..clump.atomics.len())
        .filter_map(|i| clump.atomic_geometry(i))
        .find(|g| rw_anim::dmorph::geometry_get_num_dmorph_targets(g) > 0)
        .unwrap();
    let names: Vec<String> = (0..2)
        .map(|k| {
            rw_anim::dmorph::geometry_get_dmorph_target(g, k)
                .and_then(|t| t.name())
                .unwrap_or_else(|| format!("delta target {k}"))
        })
        .collect();
    assert!(names.iter().all(|n| !n.is_empty()));
    assert_eq!(
        doc.json["meshes"][mesh]["extras"]["targetNames"],
        serde_json::json!(names),
        "target names"
    );
    let anims = doc.json["animations"].as_array().unwrap();
    assert_eq!(anims.len(), 1);
    assert_eq!(anims[0]["name"], "morph");
    assert_eq!(anims[0]["channels"][0]["target"]["path"], "weights");
    let want0 = rw_dmorphed_positions(&clump, &dma, 0.0);
    let extent = extent(&want0);
    let moved = relative_error(&rw_dmorphed_positions(&clump, &dma, 0.55), &want0, extent);
    assert!(
        moved > 1e-3,
        "the face moves between 0 and 0.55 s ({moved})"
    );
    for time in [0.0, 0.1, 0.55, 1.0, 1.35, 1.99] {
        let got = morphed_positions(&doc, mesh, time);
        let want = rw_dmorphed_positions(&clump, &dma, time);
        let err = relative_error(&got, &want, extent);
        assert!(err < 1e-4, "t = {time}: relative error {err}");
    }
    if let Some(report) = validate(&[glb]) {
        assert_no_errors(&report);
    }
}
