//! Test support shared by every crate's conformance tests: where the corpus of real RenderWare
//! files is. It is `$RWKIT_CORPUS` (a relative path is taken from the project root, as CI
//! sets `RWKIT_CORPUS=../shared/corpus`), else `../shared/corpus` from the project root.
//! Corpus files are third-party data: tests read them there, never copy them.

#![forbid(unsafe_code)]

use std::path::{Path, PathBuf};

/// The project root (the workspace folder).
fn project_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The corpus folder, or `None` with a loud notice when it is absent (the caller then skips).
pub fn root() -> Option<PathBuf> {
    let p = match std::env::var_os("RWKIT_CORPUS") {
        Some(v) if Path::new(&v).is_absolute() => PathBuf::from(v),
        Some(v) => project_root().join(v),
        None => project_root().join("../shared/corpus"),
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

/// Every RenderWare stream file (.dff, .bsp, .anm, .uva, .dma, .txd) below `root`, sorted.
pub fn files(root: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if let Some(ext) = p.extension().and_then(|x| x.to_str()) {
                let ext = ext.to_ascii_lowercase();
                if ["dff", "bsp", "anm", "uva", "dma", "txd"].contains(&ext.as_str()) {
                    out.push(p);
                }
            }
        }
    }
    out.sort();
    out
}

/// The bytes of the corpus file at `rel` (a path relative to the corpus root).
pub fn read(root: &Path, rel: &str) -> Vec<u8> {
    std::fs::read(root.join(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"))
}
