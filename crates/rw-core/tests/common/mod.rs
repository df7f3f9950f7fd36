//! Shared helpers of the conformance tests: finding the corpus of real RenderWare files.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

/// The corpus folder: `$RWKIT_CORPUS`, else `../shared/corpus` from the project root. `None`
/// (with a loud notice) when neither exists.
pub fn corpus() -> Option<PathBuf> {
    let p = match std::env::var_os("RWKIT_CORPUS") {
        Some(v) => {
            let p = PathBuf::from(v);
            if p.is_relative() {
                // Relative to the project root (where CI runs).
                Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(p)
            } else {
                p
            }
        }
        None => Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/corpus"),
    };
    if p.is_dir() {
        Some(p)
    } else {
        eprintln!(
            "\n*** SKIPPED: RenderWare corpus not found at {} (set RWKIT_CORPUS) ***\n",
            p.display()
        );
        None
    }
}

/// Every RenderWare stream file in the corpus, sorted.
pub fn corpus_files(root: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if let Some(ext) = p.extension().and_then(|x| x.to_str()) {
                if ["dff", "bsp", "anm", "uva", "dma", "txd"]
                    .contains(&ext.to_ascii_lowercase().as_str())
                {
                    out.push(p);
                }
            }
        }
    }
    out.sort();
    out
}

/// Reads a corpus file by its path relative to the corpus root.
pub fn read(root: &Path, rel: &str) -> Vec<u8> {
    std::fs::read(root.join(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"))
}
