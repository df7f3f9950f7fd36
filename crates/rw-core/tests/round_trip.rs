//! AT-2 (R-ST-11): every corpus file reads and writes back byte for byte, Structs re-encoded
//! from the typed model; the generic chunk tree does the same.

mod common;

use rw_core::stream::ChunkFile;
use rw_core::{Engine, RwFile};

#[test]
fn at_2_corpus_round_trip() {
    let Some(root) = common::corpus() else { return };
    let engine = Engine::default();
    let files = common::corpus_files(&root);
    assert!(
        files.len() >= 62,
        "expected the 62 corpus files, found {}",
        files.len()
    );
    let mut failures = Vec::new();
    for f in &files {
        let bytes = std::fs::read(f).unwrap();
        let rel = f.strip_prefix(&root).unwrap().display().to_string();
        match RwFile::read(&bytes, &engine) {
            Ok(out) => {
                let back = out.file.to_bytes(&engine).unwrap();
                if back != bytes {
                    let first = back.iter().zip(&bytes).position(|(a, b)| a != b);
                    failures.push(format!(
                        "{rel}: differs (len {} vs {}, first at {first:?})",
                        back.len(),
                        bytes.len()
                    ));
                }
            }
            Err(e) => failures.push(format!("{rel}: {e}")),
        }
        let tree = ChunkFile::parse(&bytes).unwrap();
        assert_eq!(tree.to_bytes(), bytes, "{rel}: chunk tree round trip");
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
