//! RpSpline's object and stream (chunk 0x0C, User Guide Volume II ch. 26.2): a name, the
//! spline type and the user's on-curve control points (`RpSplineStreamRead/Write/GetSize`).
//! The curve maths comes with the splines library.

use crate::error::{Error, Result};
use crate::stream::ids::SPLINE;
use crate::stream::{ChunkRef, LibraryId, Writer};
use crate::types::V3d;

/// `rpSPLINETYPEOPENLOOPBSPLINE`.
pub const OPEN_LOOP: i32 = 1;
/// `rpSPLINETYPECLOSEDLOOPBSPLINE`.
pub const CLOSED_LOOP: i32 = 2;
/// `rpSPLINENAMELENGTH`.
pub const NAME_LENGTH: usize = 32;

/// `RpSpline`.
#[derive(Debug, Clone, PartialEq)]
pub struct Spline {
    /// The chunk's stamp.
    pub library_id: LibraryId,
    /// The 32-byte name field, raw (text up to the first NUL).
    pub name: [u8; NAME_LENGTH],
    /// OPEN_LOOP or CLOSED_LOOP.
    pub spline_type: i32,
    /// The user's on-curve control points (`RpSplineGetControlPoint`).
    pub points: Vec<V3d>,
}

impl Spline {
    /// `RpSplineCreate`: at least 4 points and a valid type (R-SP-1); the name is empty.
    pub fn new(spline_type: i32, points: Vec<V3d>) -> Result<Spline> {
        if points.len() < 4 {
            return Err(Error::usage("a spline needs at least 4 control points"));
        }
        if spline_type != OPEN_LOOP && spline_type != CLOSED_LOOP {
            return Err(Error::usage(format!("spline type {spline_type}")));
        }
        Ok(Spline {
            library_id: LibraryId::DEFAULT,
            name: [0; NAME_LENGTH],
            spline_type,
            points,
        })
    }

    /// The name text.
    pub fn name(&self) -> String {
        let end = self
            .name
            .iter()
            .position(|&b| b == 0)
            .unwrap_or(NAME_LENGTH);
        self.name[..end].iter().map(|&b| b as char).collect()
    }

    /// `RpSplineStreamGetSize`: `40 + 12·n`.
    pub fn stream_size(&self) -> usize {
        40 + 12 * self.points.len()
    }

    /// `RpSplineStreamRead`.
    pub fn read(c: &ChunkRef<'_>) -> Result<Spline> {
        let mut r = c.reader();
        let name = r.array::<NAME_LENGTH>()?;
        let n = r.i32()?;
        let spline_type = r.i32()?;
        let n = r.check_count("control points", n.into(), 12)?;
        let points = r.v3d_array(n)?;
        if !r.is_empty() {
            return Err(r.invalid(format!("{} bytes after the control points", r.remaining())));
        }
        Ok(Spline {
            library_id: c.library_id,
            name,
            spline_type,
            points,
        })
    }

    /// `RpSplineStreamWrite`.
    pub fn write(&self, w: &mut Writer) {
        let m = w.begin(SPLINE, self.library_id);
        w.bytes(&self.name);
        w.i32(self.points.len() as i32);
        w.i32(self.spline_type);
        w.v3d_array(&self.points);
        w.end(m);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stream::Reader;

    /// AT-SP-06 (stream part): a 4-point spline is a 0x0C chunk of 88 bytes that reads back.
    #[test]
    fn spline_stream_round_trip() {
        let pts = vec![V3d::X, V3d::Y, -V3d::X, -V3d::Y];
        let mut s = Spline::new(CLOSED_LOOP, pts).unwrap();
        s.name[..4].copy_from_slice(b"path");
        let mut w = Writer::new();
        s.write(&mut w);
        let b = w.into_bytes();
        assert_eq!(u32::from_le_bytes(b[0..4].try_into().unwrap()), 0x0C);
        assert_eq!(u32::from_le_bytes(b[4..8].try_into().unwrap()), 88);
        assert_eq!(s.stream_size(), 88);
        let back = Spline::read(&Reader::new(&b, 0).chunk().unwrap()).unwrap();
        assert_eq!(back, s);
        assert_eq!(back.name(), "path");
    }
}
