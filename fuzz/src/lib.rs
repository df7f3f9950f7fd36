//! The body shared by the cargo-fuzz targets (and by this crate's own tests, which run it on
//! stable over the corpus files): one input is read as a top-level object of the target's
//! kind through [`RwFile::read`]; when that succeeds, the model is written back, the output
//! must read again, and writing that must give the same bytes.
//!
//! A panic, a failed re-read or a non-idempotent write is a finding (libFuzzer reports the
//! panic with the input). Errors from reading damaged input are the expected outcome.
//!
//! The engine has RpMatFX and RpUVAnim attached (rw-fx), so their material, atomic and
//! world-sector codecs run on every clump and world; the `uv_anim_dict` target reads UV
//! animation dictionaries into typed RpUVAnim entries (`RtDictSchemaStreamReadDict`).

use rw_anim::dmorph::DMorphAnimation;
use rw_core::stream::ids::{
    ANIM_ANIMATION, CLUMP, DMORPH_ANIMATION, TEX_DICTIONARY, UV_ANIM_DICT, WORLD,
};
use rw_core::{Engine, RwFile};

/// Which top-level reader a target drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Target {
    /// `RpClumpStreamRead` (chunk 0x10).
    Clump,
    /// `RpWorldStreamRead` (chunk 0x0B).
    World,
    /// `RwTexDictionaryStreamRead` (chunk 0x16).
    TexDictionary,
    /// `RtAnimAnimationStreamRead` (chunk 0x1B), or a UV-animation dictionary (0x2B) of them.
    Animation,
    /// `RtDictSchemaStreamReadDict` with RpUVAnim's schema (chunk 0x2B, typed entries).
    UvAnimDict,
    /// `RpDMorphAnimationStreamRead` (chunk 0x1E, `.dma`; rw-anim's `DMorphAnimation`).
    DMorphAnimation,
}

impl Target {
    /// Every target, in the order of their names.
    pub const ALL: [Target; 6] = [
        Target::Animation,
        Target::Clump,
        Target::DMorphAnimation,
        Target::TexDictionary,
        Target::UvAnimDict,
        Target::World,
    ];

    /// The cargo-fuzz target name.
    pub fn name(self) -> &'static str {
        match self {
            Target::Clump => "clump",
            Target::World => "world",
            Target::TexDictionary => "tex_dictionary",
            Target::Animation => "animation",
            Target::UvAnimDict => "uv_anim_dict",
            Target::DMorphAnimation => "dmorph_animation",
        }
    }

    /// Chunk types whose files are natural seeds for this target.
    pub fn seed_types(self) -> &'static [u32] {
        match self {
            Target::Clump => &[CLUMP],
            Target::World => &[WORLD],
            Target::TexDictionary => &[TEX_DICTIONARY],
            Target::Animation => &[ANIM_ANIMATION, UV_ANIM_DICT],
            Target::UvAnimDict => &[UV_ANIM_DICT],
            Target::DMorphAnimation => &[DMORPH_ANIMATION],
        }
    }
}

/// The input as the target's reader sees it: the first chunk's type word is set to the
/// target's type (an animation input that already is a UV-animation dictionary stays one), so
/// every input goes down the target's path whatever its first four bytes were.
pub fn as_target_input(target: Target, data: &[u8]) -> Vec<u8> {
    let mut v = data.to_vec();
    if v.len() >= 4 {
        let first = u32::from_le_bytes([v[0], v[1], v[2], v[3]]);
        let types = target.seed_types();
        if !types.contains(&first) {
            v[..4].copy_from_slice(&types[0].to_le_bytes());
        }
    }
    v
}

/// What one input gave.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// Read, written, read again, and written identically.
    RoundTripped,
    /// Read, but the model refused to be written (an error, not a panic).
    WriteRefused,
    /// The read returned an error.
    Rejected,
}

/// The engine the targets read with: the core plus the plugins whose stream codecs should be
/// fuzzed through `RwFile::read`: RpHAnim (0x11E), RpSkin (0x116), RpMorph (0x105), RpDMorph (0x122), RpMatFX (0x120),
/// RpUVAnim (0x135) and RpCollision (0x11D).
pub fn engine() -> Engine {
    let mut e = Engine::init();
    rw_anim::hanim::attach(&mut e).expect("RpHAnimPluginAttach on a fresh engine");
    rw_anim::skin::attach(&mut e).expect("RpSkinPluginAttach on a fresh engine");
    rw_anim::morph::attach(&mut e).expect("RpMorphPluginAttach on a fresh engine");
    rw_anim::dmorph::attach(&mut e).expect("RpDMorphPluginAttach on a fresh engine");
    rw_fx::matfx::attach(&mut e).expect("RpMatFXPluginAttach on a fresh engine");
    rw_fx::uvanim::attach(&mut e).expect("RpUVAnimPluginAttach after RpMatFX");
    rw_world::collision::attach(&mut e).expect("RpCollisionPluginAttach on a fresh engine");
    e.open().expect("RwEngineOpen");
    e.start().expect("RwEngineStart");
    e
}

/// Runs one fuzz input through `target`'s reader: read; on success write, re-read and write
/// again. Panics (the fuzzer's signal) when the written output does not read back or a second
/// write differs from the first.
pub fn run(target: Target, data: &[u8]) -> Outcome {
    let input = as_target_input(target, data);
    if target == Target::DMorphAnimation {
        return run_dmorph_animation(&input);
    }
    let engine = engine();
    if target == Target::UvAnimDict {
        return run_uv_anim_dict(&engine, &input);
    }
    let Ok(read) = RwFile::read(&input, &engine) else {
        return Outcome::Rejected;
    };
    let Ok(bytes) = read.file.to_bytes(&engine) else {
        return Outcome::WriteRefused;
    };
    let again = match RwFile::read(&bytes, &engine) {
        Ok(r) => r,
        Err(e) => panic!("{}: written output does not read back: {e}", target.name()),
    };
    match again.file.to_bytes(&engine) {
        Ok(b) => assert!(b == bytes, "{}: second write differs", target.name()),
        Err(e) => panic!("{}: re-read output does not write: {e}", target.name()),
    }
    Outcome::RoundTripped
}


/// The `uv_anim_dict` body: read the dictionary with RpUVAnim's schema, write it, read that
/// back and write it again identically; every entry that reads can be set on a material.
fn run_uv_anim_dict(engine: &Engine, input: &[u8]) -> Outcome {
    let schema = rw_fx::uvanim::dict_schema(engine).expect("RpUVAnim is attached");
    let Ok(id) = schema.read_uva(input, engine) else {
        return Outcome::Rejected;
    };
    let Ok(bytes) = schema.dict_to_bytes(id) else {
        return Outcome::WriteRefused;
    };
    let again = match schema.read_uva(&bytes, engine) {
        Ok(i) => i,
        Err(e) => panic!("uv_anim_dict: written output does not read back: {e}"),
    };
    match schema.dict_to_bytes(again) {
        Ok(b) => assert!(b == bytes, "uv_anim_dict: second write differs"),
        Err(e) => panic!("uv_anim_dict: re-read output does not write: {e}"),
    }
    for a in schema.entries(id) {
        let mut m = rw_fx::uvanim::UvAnimMaterial::default();
        if m.set_uv_anim(&a, 0).is_ok() {
            let _ = m.add_anim_time(0.37);
            let _ = m.apply_update();
        }
    }
    schema.destroy_dict(id);
    schema.destroy_dict(again);
    Outcome::RoundTripped
}

/// The DMorph animation body: read, write, read the output, write again identically.
fn run_dmorph_animation(input: &[u8]) -> Outcome {
    let Ok(anim) = DMorphAnimation::from_bytes(input) else {
        return Outcome::Rejected;
    };
    let Ok(bytes) = anim.to_bytes() else {
        return Outcome::WriteRefused;
    };
    let again = match DMorphAnimation::from_bytes(&bytes) {
        Ok(a) => a,
        Err(e) => panic!("dmorph_animation: written output does not read back: {e}"),
    };
    match again.to_bytes() {
        Ok(b) => assert!(b == bytes, "dmorph_animation: second write differs"),
        Err(e) => panic!("dmorph_animation: re-read output does not write: {e}"),
    }
    Outcome::RoundTripped
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::{Path, PathBuf};

    /// The corpus (`$RWKIT_CORPUS`, else `../shared/corpus` beside the project).
    fn corpus() -> Option<PathBuf> {
        let p = std::env::var_os("RWKIT_CORPUS")
            .map(PathBuf::from)
            .map(|p| {
                if p.is_relative() {
                    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(p)
                } else {
                    p
                }
            })
            .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/corpus"));
        p.is_dir().then_some(p)
    }

    fn files(root: &Path) -> Vec<PathBuf> {
        let mut out = Vec::new();
        let mut stack = vec![root.to_path_buf()];
        while let Some(d) = stack.pop() {
            for e in std::fs::read_dir(&d).into_iter().flatten().flatten() {
                let p = e.path();
                if p.is_dir() {
                    stack.push(p);
                } else {
                    out.push(p);
                }
            }
        }
        out.sort();
        out
    }

    /// Every corpus file of a target's kind round-trips through the target's body, and every
    /// other file goes through it without a panic.
    #[test]
    fn corpus_through_every_target() {
        let Some(root) = corpus() else {
            eprintln!("corpus not found: skipped");
            return;
        };
        for f in files(&root) {
            let data = std::fs::read(&f).unwrap();
            for t in Target::ALL {
                let outcome = run(t, &data);
                let first = data
                    .get(..4)
                    .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]));
                if first.is_some_and(|w| t.seed_types().contains(&w)) {
                    assert_eq!(
                        outcome,
                        Outcome::RoundTripped,
                        "{}: {}",
                        t.name(),
                        f.display()
                    );
                }
            }
        }
    }

    /// Tiny and empty inputs.
    #[test]
    fn tiny_inputs() {
        for t in Target::ALL {
            for n in 0..40 {
                run(t, &vec![0xFF; n]);
                run(t, &vec![0; n]);
            }
        }
    }
}
