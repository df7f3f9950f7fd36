//! Helpers shared by rw-fx's test files: materials through their stream and back.

#![allow(dead_code)]

use rw_core::material::Material;
use rw_core::stream::{ReadCtx, Reader, Writer};
use rw_core::{Diagnostic, Engine};

/// `RpMaterialStreamWrite` into bytes.
pub fn write_material(m: &Material, e: &Engine) -> Vec<u8> {
    let mut w = Writer::new();
    m.write(e, &mut w).unwrap();
    w.into_bytes()
}

/// `RpMaterialStreamRead` of bytes holding one material chunk, with the diagnostics.
pub fn read_material(bytes: &[u8], e: &Engine) -> (Material, Vec<Diagnostic>) {
    let c = Reader::new(bytes, 0).chunk().unwrap();
    let mut ctx = ReadCtx::new(e);
    let m = Material::read(&c, &mut ctx).unwrap();
    (m, ctx.diagnostics)
}

/// Where `pattern` first occurs in `hay`.
pub fn find(hay: &[u8], pattern: &[u8]) -> Option<usize> {
    hay.windows(pattern.len()).position(|w| w == pattern)
}
