//! The run-length code of a delta target (`rpDMorphRLE`, R-DM-6): one byte per packet,
//! `(isDelta << 7) | count`, packets of at most [`RLE_MAX_PACKET`](super::RLE_MAX_PACKET)
//! vertices covering the geometry's vertices in order. Bit 7 set is a run of delta vertices
//! (each has one entry in the target's data arrays), clear a run of untouched vertices.
//!
//! For application the packets are also kept as [`Span`]s: maximal runs of delta vertices with
//! their first data index, so that applying a target costs time proportional to the vertices
//! it touches, not to the packets that skip the rest.

use rw_core::error::{Error, Result};

use super::RLE_MAX_PACKET;

/// Bit 7 of a code byte: a run of delta vertices.
pub const DELTA_BIT: u8 = 0x80;
/// Bits 0–6 of a code byte: the run length.
pub const COUNT_MASK: u8 = 0x7F;

/// A maximal run of consecutive delta vertices.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Span {
    /// Index of the first vertex of the run.
    pub first_vertex: u32,
    /// Index of the run's first entry in the target's data arrays.
    pub first_data: u32,
    /// Number of vertices.
    pub count: u32,
}

/// The totals of a code: `(Σ count, Σ count of delta packets)`.
pub fn totals(code: &[u8]) -> (u64, u64) {
    code.iter().fold((0u64, 0u64), |(all, delta), &c| {
        let n = u64::from(c & COUNT_MASK);
        (all + n, delta + if c & DELTA_BIT != 0 { n } else { 0 })
    })
}

/// Checks the invariants of R-DM-6 for a code read from a stream or handed in: the packets
/// cover exactly `num_vertices` vertices and the delta packets exactly `num_data`. An empty
/// code with no data (a removed target) is valid whatever the vertex count. Zero-length
/// packets are accepted as no-ops (§8 item 36).
pub fn validate(code: &[u8], num_vertices: usize, num_data: usize) -> Result<()> {
    if code.is_empty() && num_data == 0 {
        return Ok(());
    }
    let (all, delta) = totals(code);
    if all != num_vertices as u64 {
        return Err(Error::usage(format!(
            "DMorph RLE covers {all} vertices, the geometry has {num_vertices}"
        )));
    }
    if delta != num_data as u64 {
        return Err(Error::usage(format!(
            "DMorph RLE has {delta} delta vertices, the target stores {num_data}"
        )));
    }
    Ok(())
}

/// The spans of delta vertices of a code (adjacent delta packets merged). The code is not
/// validated here; see [`validate`].
pub fn spans(code: &[u8]) -> Vec<Span> {
    let mut out: Vec<Span> = Vec::new();
    let mut vertex = 0u32;
    let mut data = 0u32;
    let mut prev_delta = false;
    for &c in code {
        let n = u32::from(c & COUNT_MASK);
        let is_delta = c & DELTA_BIT != 0;
        if is_delta && n > 0 {
            match out.last_mut() {
                Some(s) if prev_delta && s.first_vertex + s.count == vertex => s.count += n,
                _ => out.push(Span {
                    first_vertex: vertex,
                    first_data: data,
                    count: n,
                }),
            }
            data += n;
        }
        if n > 0 {
            prev_delta = is_delta;
        }
        vertex += n;
    }
    out
}

/// Encodes per-vertex significance as RLE packets (R-DM-6): runs of equal significance split
/// into packets of at most 127. Returns the code and the number of delta vertices.
pub fn encode(significant: impl IntoIterator<Item = bool>) -> (Vec<u8>, usize) {
    let mut code = Vec::new();
    let mut num_data = 0usize;
    let mut run: Option<(bool, usize)> = None;
    let flush = |code: &mut Vec<u8>, delta: bool, n: usize| {
        if n > 0 {
            code.push(if delta { DELTA_BIT } else { 0 } | n as u8);
        }
    };
    for s in significant {
        if s {
            num_data += 1;
        }
        run = match run {
            Some((d, n)) if d == s && n < RLE_MAX_PACKET => Some((d, n + 1)),
            Some((d, n)) => {
                flush(&mut code, d, n);
                Some((s, 1))
            }
            None => Some((s, 1)),
        };
    }
    if let Some((d, n)) = run {
        flush(&mut code, d, n);
    }
    (code, num_data)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spans_merge_adjacent_delta_packets_and_skip_empty_ones() {
        // 2 skip, 3 delta, 0 delta (no-op), 4 delta, 0 skip (no-op), 1 skip, 2 delta.
        let code = [0x02, 0x83, 0x80, 0x84, 0x00, 0x01, 0x82];
        assert_eq!(
            spans(&code),
            vec![
                Span {
                    first_vertex: 2,
                    first_data: 0,
                    count: 7
                },
                Span {
                    first_vertex: 10,
                    first_data: 7,
                    count: 2
                }
            ]
        );
        assert_eq!(totals(&code), (12, 9));
    }

    #[test]
    fn encode_splits_runs_at_127() {
        let (code, n) = encode(std::iter::repeat_n(true, 130));
        assert_eq!(code, vec![0xFF, 0x83]);
        assert_eq!(n, 130);
        let (code, n) = encode(std::iter::empty());
        assert!(code.is_empty());
        assert_eq!(n, 0);
    }
}
