//! Shared helpers of the conformance tests: the corpus of real RenderWare files
//! (`rw_corpus`).
#![allow(dead_code)]

use std::path::{Path, PathBuf};

/// The corpus folder, or `None` (with a loud notice) when absent.
pub fn corpus() -> Option<PathBuf> {
    rw_corpus::root()
}

/// Every RenderWare stream file in the corpus, sorted.
pub fn corpus_files(root: &Path) -> Vec<PathBuf> {
    rw_corpus::files(root)
}

/// Reads a corpus file by its path relative to the corpus root.
pub fn read(root: &Path, rel: &str) -> Vec<u8> {
    rw_corpus::read(root, rel)
}
