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

/// AT-25 (R-TX-5, R-MA-2): texture lookup along an image path, case-insensitively, and
/// through the current dictionary on the second read.
#[test]
fn at_25_texture_lookup() {
    use rw_core::texture_read::TextureReader;
    use std::sync::Arc;
    let Some(root) = common::corpus() else { return };
    let engine = Engine::default();
    let bytes = common::read(&root, "rwsdk37/examples/uvanim/models/tunnel.dff");
    let out = RwFile::read(&bytes, &engine).unwrap();
    let clump = out.file.clump().unwrap();
    let tex = clump
        .geometries()
        .iter()
        .flat_map(|g| g.materials.iter())
        .filter_map(|m| m.texture.as_ref())
        .find(|t| t.name.text() == "SALMNSKN")
        .expect("tunnel.dff names SALMNSKN");
    let dir = root.join("rwsdk37/examples/uvanim/models/textures");
    let mut reader = TextureReader::with_path(dir.to_str().unwrap());
    let t = reader.resolve(tex).expect("Salmnskn.png is found");
    assert_eq!(t.raster.depth(), 32);
    let before = Arc::strong_count(&t);
    let again = reader.read("SALMNSKN", "").unwrap();
    assert!(
        Arc::ptr_eq(&t, &again),
        "the second read returns the dictionary's texture"
    );
    assert_eq!(Arc::strong_count(&t), before + 1);

    let bytes = common::read(&root, "rwsdk37/viewers/wrldview/models/dungeon.bsp");
    let out = RwFile::read(&bytes, &engine).unwrap();
    let world = out.file.world().unwrap();
    let mut reader = TextureReader::with_path(dir.to_str().unwrap());
    let textures: Vec<_> = world
        .materials
        .iter()
        .filter_map(|m| m.texture.as_ref())
        .collect();
    assert_eq!(textures.len(), 31);
    let unresolved = textures
        .iter()
        .filter(|t| reader.resolve(t).is_none())
        .count();
    assert_eq!(unresolved, 31);
    assert!(textures.iter().all(|t| !t.name.text().is_empty()));
    assert_eq!(out.file.to_bytes(&engine).unwrap(), bytes);
}
