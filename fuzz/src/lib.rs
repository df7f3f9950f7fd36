//! The body shared by the cargo-fuzz targets (and by this crate's own tests, which run it on
//! stable over the corpus files): one input is read as a top-level object of the target's
//! kind through [`RwFile::read`]; when that succeeds, the model is written back, the output
//! must read again, and writing that must give the same bytes.
//!
//! A panic, a failed re-read or a non-idempotent write is a finding (libFuzzer reports the
//! panic with the input). Errors from reading damaged input are the expected outcome.

use rw_core::stream::ids::{ANIM_ANIMATION, CLUMP, TEX_DICTIONARY, UV_ANIM_DICT, WORLD};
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
}

impl Target {
    /// Every target, in the order of their names.
    pub const ALL: [Target; 4] = [
        Target::Animation,
        Target::Clump,
        Target::TexDictionary,
        Target::World,
    ];

    /// The cargo-fuzz target name.
    pub fn name(self) -> &'static str {
        match self {
            Target::Clump => "clump",
            Target::World => "world",
            Target::TexDictionary => "tex_dictionary",
            Target::Animation => "animation",
        }
    }

    /// Chunk types whose files are natural seeds for this target.
    pub fn seed_types(self) -> &'static [u32] {
        match self {
            Target::Clump => &[CLUMP],
            Target::World => &[WORLD],
            Target::TexDictionary => &[TEX_DICTIONARY],
            Target::Animation => &[ANIM_ANIMATION, UV_ANIM_DICT],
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

/// The engine the targets read with: the core plus the plugins with typed codecs that live
/// outside rw-core (RpCollision, chunk 0x11D on geometries and world sectors).
pub fn engine() -> Engine {
    let mut e = Engine::default();
    rw_world::collision::attach(&mut e).expect("a fresh engine accepts RpCollision");
    e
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

/// Runs one fuzz input through `target`'s reader: read; on success write, re-read and write
/// again. Panics (the fuzzer's signal) when the written output does not read back or a second
/// write differs from the first.
pub fn run(target: Target, data: &[u8]) -> Outcome {
    let engine = engine();
    let input = as_target_input(target, data);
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
