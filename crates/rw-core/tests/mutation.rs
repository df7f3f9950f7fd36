//! AT-9 (R-ST-14, P-21): bad input — truncated, bit-flipped, oversized-count, zero-padded or
//! hostile — gives an error or a clean parse, never a panic, a hang, or an allocation beyond
//! what the file's size justifies.
//!
//! Every corpus file is read after 64 truncations (spread over the file and inside chunk
//! headers), 256 seeded random byte flips, and 0x7FFFFFF0 written into aligned words (random
//! ones and the first word of Struct payloads, where counts live). Each read must return `Ok`
//! or `Err` in under 5 s without panicking, with peak allocation at most 16 × the input size +
//! 1 MiB; when it succeeds, writing must not panic, and output that was written must read back.
//! Synthetic hostile files (a chunk claiming 0xFFFFFFF0 bytes, containers nested 10000 deep,
//! geometry and sector counts far beyond their Struct) and corpus files followed by 2048 zero
//! bytes complete the picture, and a seeded random fuzzer (several mutations at once) runs a
//! few thousand inputs per top-level reader, so the same ground is covered where cargo-fuzz
//! (nightly) is not available.
//!
//! Allocation is measured with a counting global allocator around `System`; the counters are
//! per thread, so the test threads running in parallel do not disturb each other's peaks.

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::collections::BTreeSet;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use rw_core::stream::ids::{
    is_container, ANIM_ANIMATION, ATOMIC_SECTOR, BIN_MESH, CLUMP, EXTENSION, FRAMELIST, GEOMETRY,
    GEOMETRY_LIST, MATERIAL, MATLIST, PLANE_SECTOR, SPLINE, STRUCT, TEXTURE_NATIVE, TEX_DICTIONARY,
    UV_ANIM_DICT, WORLD,
};
use rw_core::stream::{Children, HEADER_SIZE};
use rw_core::{Engine, RwFile};

// ---------------------------------------------------------------------------------------------
// Counting allocator
// ---------------------------------------------------------------------------------------------

/// `System`, counting the bytes live on the current thread while a measurement is on.
struct Counting;

thread_local! {
    static MEASURING: Cell<bool> = const { Cell::new(false) };
    static CURRENT: Cell<isize> = const { Cell::new(0) };
    static PEAK: Cell<isize> = const { Cell::new(0) };
}

fn count_alloc(n: usize) {
    let _ = MEASURING.try_with(|on| {
        if on.get() {
            let _ = CURRENT.try_with(|c| {
                let v = c.get() + n as isize;
                c.set(v);
                let _ = PEAK.try_with(|p| p.set(p.get().max(v)));
            });
        }
    });
}

fn count_free(n: usize) {
    let _ = MEASURING.try_with(|on| {
        if on.get() {
            let _ = CURRENT.try_with(|c| c.set(c.get() - n as isize));
        }
    });
}

// SAFETY: every call is forwarded unchanged to `System`; the counters only observe sizes.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: same contract as the caller's.
        let p = unsafe { System.alloc(layout) };
        if !p.is_null() {
            count_alloc(layout.size());
        }
        p
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        // SAFETY: same contract as the caller's.
        let p = unsafe { System.alloc_zeroed(layout) };
        if !p.is_null() {
            count_alloc(layout.size());
        }
        p
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) };
        count_free(layout.size());
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: same contract as the caller's.
        let p = unsafe { System.realloc(ptr, layout, new_size) };
        if !p.is_null() {
            // Old and new block may be live at once: count the new one before freeing the old.
            count_alloc(new_size);
            count_free(layout.size());
        }
        p
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Runs `f` and returns its result with the peak of the bytes it had allocated and not yet
/// freed on this thread (the peak is reset for every call).
fn measure<T>(f: impl FnOnce() -> T) -> (T, usize) {
    CURRENT.with(|c| c.set(0));
    PEAK.with(|p| p.set(0));
    MEASURING.with(|m| m.set(true));
    let r = f();
    MEASURING.with(|m| m.set(false));
    (r, PEAK.with(|p| p.get()).max(0) as usize)
}

// ---------------------------------------------------------------------------------------------
// Deterministic randomness
// ---------------------------------------------------------------------------------------------

/// xorshift64: small, seeded, deterministic.
struct Rng(u64);

impl Rng {
    fn new(seed: u64) -> Rng {
        Rng(seed.max(1))
    }

    fn next(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        self.0 = x;
        x
    }

    /// A number in `0..n` (`n > 0`).
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// FNV-1a of a name: per-file seeds that do not depend on the order files are visited in.
fn seed_of(name: &str) -> u64 {
    name.bytes().fold(0xCBF2_9CE4_8422_2325u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01B3)
    })
}

// ---------------------------------------------------------------------------------------------
// The check applied to every input
// ---------------------------------------------------------------------------------------------

/// Time one read (with its write and re-read) may take.
const TIME_LIMIT: Duration = Duration::from_secs(5);

/// AT-9's allocation bound for an input of `len` bytes.
fn alloc_limit(len: usize) -> usize {
    16 * len + (1 << 20)
}

/// What one input gave, and the allocation peak of its read.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Checked {
    verdict: Verdict,
    /// Peak bytes allocated by the read.
    peak: usize,
    /// Input size.
    len: usize,
}

/// How a read ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Verdict {
    /// Read (and written and re-read).
    Parsed,
    /// Read, but the model could not be written (an `Err`, which is allowed).
    WriteErr,
    /// The read returned an error.
    Rejected,
}

fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "non-string panic".into())
}

/// Reads `data`; on success writes the model and reads the output again. Fails on a panic
/// anywhere, on an allocation peak over the AT-9 bound during the read, on a re-read error,
/// or when it takes longer than [`TIME_LIMIT`].
fn check(data: &[u8], engine: &Engine) -> Result<Checked, String> {
    let start = Instant::now();
    let (read, peak) = measure(|| catch_unwind(AssertUnwindSafe(|| RwFile::read(data, engine))));
    let read = read.map_err(|p| format!("read panicked: {}", panic_text(&*p)))?;
    let limit = alloc_limit(data.len());
    if peak > limit {
        return Err(format!(
            "read of {} bytes allocated up to {peak} bytes (limit {limit})",
            data.len()
        ));
    }
    let verdict = match read {
        Err(_) => Verdict::Rejected,
        Ok(out) => {
            let written = catch_unwind(AssertUnwindSafe(|| out.file.to_bytes(engine)))
                .map_err(|p| format!("to_bytes panicked: {}", panic_text(&*p)))?;
            drop(out);
            match written {
                Err(_) => Verdict::WriteErr,
                Ok(bytes) => {
                    let again = catch_unwind(AssertUnwindSafe(|| RwFile::read(&bytes, engine)))
                        .map_err(|p| format!("re-read panicked: {}", panic_text(&*p)))?;
                    match again {
                        Err(e) => return Err(format!("written output does not read back: {e}")),
                        Ok(o) => {
                            if let Ok(b2) = o.file.to_bytes(engine) {
                                if b2 != bytes {
                                    return Err("not idempotent".into());
                                }
                            }
                        }
                    }
                    Verdict::Parsed
                }
            }
        }
    };
    let took = start.elapsed();
    if took > TIME_LIMIT {
        return Err(format!("took {took:?} (limit {TIME_LIMIT:?})"));
    }
    Ok(Checked {
        verdict,
        peak,
        len: data.len(),
    })
}

/// One way of damaging a file.
#[derive(Debug, Clone)]
enum Mutation {
    /// The file as it is.
    Original,
    /// The first `n` bytes.
    Truncate(usize),
    /// `byte[at] ^= mask` (mask ≠ 0).
    Flip { at: usize, mask: u8 },
    /// The little-endian word at `at` (4-aligned) set to `value`.
    Word { at: usize, value: u32 },
}

impl Mutation {
    fn apply(&self, data: &[u8], out: &mut Vec<u8>) {
        out.clear();
        match *self {
            Mutation::Original => out.extend_from_slice(data),
            Mutation::Truncate(n) => out.extend_from_slice(&data[..n.min(data.len())]),
            Mutation::Flip { at, mask } => {
                out.extend_from_slice(data);
                if let Some(b) = out.get_mut(at) {
                    *b ^= mask;
                }
            }
            Mutation::Word { at, value } => {
                out.extend_from_slice(data);
                if let Some(w) = out.get_mut(at..at + 4) {
                    w.copy_from_slice(&value.to_le_bytes());
                }
            }
        }
    }
}

/// Tally of verdicts.
#[derive(Debug, Default)]
struct Tally {
    parsed: usize,
    write_err: usize,
    rejected: usize,
    /// Largest allocation peak / AT-9 limit seen.
    max_of_limit: f64,
    /// Largest allocation peak / input size seen, for inputs of 64 KiB or more.
    max_ratio: f64,
}

impl Tally {
    fn add(&mut self, c: Checked) {
        self.max_of_limit = self
            .max_of_limit
            .max(c.peak as f64 / alloc_limit(c.len) as f64);
        if c.len >= 64 << 10 {
            self.max_ratio = self.max_ratio.max(c.peak as f64 / c.len as f64);
        }
        match c.verdict {
            Verdict::Parsed => self.parsed += 1,
            Verdict::WriteErr => self.write_err += 1,
            Verdict::Rejected => self.rejected += 1,
        }
    }
}

/// Runs `mutations` of `data` on a worker thread, with a watchdog: a mutation that does not
/// finish within the time limit (plus a margin for a loaded machine) is reported as a hang
/// instead of hanging the test. Failures are appended to `failures`, naming file and mutation.
fn run_mutations(
    name: &str,
    data: &[u8],
    mutations: Vec<Mutation>,
    failures: &mut Vec<String>,
    tally: &mut Tally,
) {
    let (tx, rx) = mpsc::channel();
    let data = data.to_vec();
    let list = mutations.clone();
    let worker = std::thread::spawn(move || {
        let engine = Engine::default();
        let mut buf = Vec::with_capacity(data.len());
        for (i, m) in list.iter().enumerate() {
            m.apply(&data, &mut buf);
            if tx.send((i, check(&buf, &engine))).is_err() {
                return;
            }
        }
    });
    for (i, m) in mutations.iter().enumerate() {
        match rx.recv_timeout(TIME_LIMIT + Duration::from_secs(10)) {
            Ok((j, Ok(v))) => {
                debug_assert_eq!(i, j);
                tally.add(v);
            }
            Ok((j, Err(e))) => failures.push(format!("{name} {:?}: {e}", mutations[j])),
            Err(_) => {
                failures.push(format!("{name} {m:?}: no result in time (hang?)"));
                // The worker is stuck; leave it behind.
                return;
            }
        }
    }
    let _ = worker.join();
}

/// Every corpus file, with its path relative to the corpus (none without a corpus).
fn corpus_inputs() -> Vec<(String, Vec<u8>)> {
    let Some(root) = common::corpus() else {
        return Vec::new();
    };
    common::corpus_files(&root)
        .iter()
        .map(|f| {
            let rel = f.strip_prefix(&root).unwrap_or(f).display().to_string();
            (rel, std::fs::read(f).unwrap())
        })
        .collect()
}

/// Offsets of every chunk header in `data` (containers descended, as the generic walker does),
/// with the chunk types.
fn chunk_headers(data: &[u8]) -> Vec<(usize, u32)> {
    fn walk(kids: Children<'_>, depth: usize, out: &mut Vec<(usize, u32)>) {
        for c in kids {
            out.push((c.offset as usize, c.type_id));
            if is_container(c.type_id) && depth < 64 {
                walk(c.children(), depth + 1, out);
            }
        }
    }
    let mut out = Vec::new();
    walk(Children::new(data, 0), 0, &mut out);
    out
}

/// 64 distinct truncation lengths: inside 24 chunk headers spread over the file, at 8 payload
/// starts, then evenly spread over the file, then random.
fn truncations(data: &[u8], rng: &mut Rng) -> Vec<Mutation> {
    let len = data.len();
    let headers = chunk_headers(data);
    let mut set = BTreeSet::new();
    let add = |set: &mut BTreeSet<usize>, n: usize| {
        if n < len && set.len() < 64 {
            set.insert(n);
        }
    };
    add(&mut set, 0);
    if !headers.is_empty() {
        for k in 0..24 {
            let (h, _) = headers[k * headers.len() / 24];
            add(&mut set, h + 1 + rng.below(HEADER_SIZE - 1));
        }
        for k in 0..8 {
            let (h, _) = headers[k * headers.len() / 8];
            add(&mut set, h + HEADER_SIZE);
        }
    }
    for k in 1..32 {
        add(&mut set, len * k / 32);
    }
    let mut tries = 0;
    while set.len() < 64.min(len) && tries < 10_000 {
        add(&mut set, rng.below(len));
        tries += 1;
    }
    set.into_iter().map(Mutation::Truncate).collect()
}

/// 256 random single-byte flips.
fn flips(data: &[u8], rng: &mut Rng) -> Vec<Mutation> {
    (0..256)
        .map(|_| Mutation::Flip {
            at: rng.below(data.len()),
            mask: 1 + rng.below(255) as u8,
        })
        .collect()
}

/// 0x7FFFFFF0 written into 16 random aligned words and into the first word of up to 16 Struct
/// payloads spread over the file (where counts are).
fn count_words(data: &[u8], rng: &mut Rng) -> Vec<Mutation> {
    const BIG: u32 = 0x7FFF_FFF0;
    let mut out = Vec::new();
    if data.len() < 4 {
        return out;
    }
    for _ in 0..16 {
        out.push(Mutation::Word {
            at: rng.below(data.len() / 4) * 4,
            value: BIG,
        });
    }
    let structs: Vec<usize> = chunk_headers(data)
        .into_iter()
        .filter(|&(h, t)| t == STRUCT && h + HEADER_SIZE + 4 <= data.len())
        .map(|(h, _)| h + HEADER_SIZE)
        .collect();
    let n = structs.len().min(16);
    for k in 0..n {
        out.push(Mutation::Word {
            at: structs[k * structs.len() / n],
            value: BIG,
        });
    }
    out
}

fn report(what: &str, files: usize, tally: &Tally, failures: &[String], start: Instant) {
    eprintln!(
        "{what}: {files} files, {} parsed, {} write errors, {} rejected, {} failures, \
         peak allocation up to {:.0}% of the limit ({:.2} x input over 64 KiB), {:?}",
        tally.parsed,
        tally.write_err,
        tally.rejected,
        failures.len(),
        100.0 * tally.max_of_limit,
        tally.max_ratio,
        start.elapsed()
    );
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

// ---------------------------------------------------------------------------------------------
// AT-9 over the corpus
// ---------------------------------------------------------------------------------------------

/// AT-9: the corpus files as they are, and 64 truncations of each.
#[test]
fn at_9_truncations() {
    let start = Instant::now();
    let inputs = corpus_inputs();
    let mut failures = Vec::new();
    let mut tally = Tally::default();
    for (name, data) in &inputs {
        let mut rng = Rng::new(seed_of(name));
        let mut m = vec![Mutation::Original];
        m.extend(truncations(data, &mut rng));
        assert!(m.len() >= 65 || data.len() < 64, "{name}: {} cuts", m.len());
        run_mutations(name, data, m, &mut failures, &mut tally);
    }
    report("truncations", inputs.len(), &tally, &failures, start);
}

/// AT-9: 256 random byte flips of every corpus file.
#[test]
fn at_9_byte_flips() {
    let start = Instant::now();
    let inputs = corpus_inputs();
    let mut failures = Vec::new();
    let mut tally = Tally::default();
    for (name, data) in &inputs {
        let mut rng = Rng::new(seed_of(name) ^ 0xF11F);
        run_mutations(name, data, flips(data, &mut rng), &mut failures, &mut tally);
    }
    report("byte flips", inputs.len(), &tally, &failures, start);
}

/// AT-9: 0x7FFFFFF0 in aligned words of every corpus file.
#[test]
fn at_9_count_words() {
    let start = Instant::now();
    let inputs = corpus_inputs();
    let mut failures = Vec::new();
    let mut tally = Tally::default();
    for (name, data) in &inputs {
        let mut rng = Rng::new(seed_of(name) ^ 0x7FFF_FFF0);
        let m = count_words(data, &mut rng);
        run_mutations(name, data, m, &mut failures, &mut tally);
    }
    report("count words", inputs.len(), &tally, &failures, start);
}

/// P-2/P-3: a corpus file followed by 2048 zero bytes (IMG padding) reads, keeps the zeros as
/// trailing bytes and writes back identical.
#[test]
fn zero_padded_files() {
    let engine = Engine::default();
    let mut failures = Vec::new();
    for (name, data) in corpus_inputs() {
        let mut padded = data.clone();
        padded.extend_from_slice(&[0; 2048]);
        if let Err(e) = check(&padded, &engine) {
            failures.push(format!("{name}: {e}"));
            continue;
        }
        match RwFile::read(&padded, &engine) {
            Ok(out) => {
                let t = &out.file.trailing;
                if t.len() < 2048 || t[t.len() - 2048..].iter().any(|&b| b != 0) {
                    failures.push(format!("{name}: {} trailing bytes", t.len()));
                }
                match out.file.to_bytes(&engine) {
                    Ok(b) if b == padded => {}
                    Ok(_) => failures.push(format!("{name}: padded file does not round-trip")),
                    Err(e) => failures.push(format!("{name}: write: {e}")),
                }
            }
            Err(e) => failures.push(format!("{name}: {e}")),
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

// ---------------------------------------------------------------------------------------------
// Hostile synthetic files
// ---------------------------------------------------------------------------------------------

const STAMP: u32 = 0x1C02_FFFF;

/// A chunk header claiming `size` bytes.
fn header(type_id: u32, size: u32) -> Vec<u8> {
    [type_id, size, STAMP]
        .iter()
        .flat_map(|w| w.to_le_bytes())
        .collect()
}

/// A whole chunk.
fn chunk(type_id: u32, payload: &[u8]) -> Vec<u8> {
    let mut v = header(type_id, payload.len() as u32);
    v.extend_from_slice(payload);
    v
}

/// A container of `parts`.
fn container(type_id: u32, parts: &[Vec<u8>]) -> Vec<u8> {
    chunk(type_id, &parts.concat())
}

/// Little-endian words.
fn words(w: &[u32]) -> Vec<u8> {
    w.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// `depth` containers of `type_id`, each holding the next (the innermost empty).
fn nested(type_id: u32, depth: usize) -> Vec<u8> {
    let mut v = Vec::with_capacity(depth * HEADER_SIZE);
    for d in 0..depth {
        v.extend(header(type_id, (HEADER_SIZE * (depth - 1 - d)) as u32));
    }
    v
}

/// A clump with one frame, a geometry list holding `geometry`, and no atomics.
fn clump_with_geometry(geometry: Vec<u8>) -> Vec<u8> {
    let mut frame = words(&[1]);
    frame.extend(words(&[
        0x3F80_0000,
        0,
        0,
        0,
        0x3F80_0000,
        0,
        0,
        0,
        0x3F80_0000,
        0,
        0,
        0,
    ]));
    frame.extend(words(&[u32::MAX, 0]));
    container(
        CLUMP,
        &[
            chunk(STRUCT, &words(&[0, 0, 0])),
            container(FRAMELIST, &[chunk(STRUCT, &frame), chunk(EXTENSION, &[])]),
            container(GEOMETRY_LIST, &[chunk(STRUCT, &words(&[1])), geometry]),
            chunk(EXTENSION, &[]),
        ],
    )
}

/// An empty material list.
fn empty_matlist() -> Vec<u8> {
    container(MATLIST, &[chunk(STRUCT, &words(&[0]))])
}

/// A world (new 64-byte struct) with format `format` and root sector `root`.
fn world_with_root(format: u32, root: Vec<u8>) -> Vec<u8> {
    let mut s = words(&[
        0,
        0x8000_0000,
        0x8000_0000,
        0x8000_0000,
        0,
        0,
        0,
        1,
        0,
        format,
    ]);
    s.extend(vec![0; 24]);
    container(
        WORLD,
        &[
            chunk(STRUCT, &s),
            empty_matlist(),
            root,
            chunk(EXTENSION, &[]),
        ],
    )
}

/// A list of hostile inputs with what each must give (`None`: Ok or Err, either is fine).
fn hostile_inputs() -> Vec<(String, Vec<u8>, Option<bool>)> {
    let mut v: Vec<(String, Vec<u8>, Option<bool>)> = Vec::new();
    // A chunk claiming 0xFFFFFFF0 bytes, at the top level and inside a container.
    for t in [
        CLUMP,
        WORLD,
        TEX_DICTIONARY,
        UV_ANIM_DICT,
        ANIM_ANIMATION,
        SPLINE,
        MATERIAL,
        STRUCT,
        0x0253_F2FF,
    ] {
        let mut f = header(t, 0xFFFF_FFF0);
        f.extend(vec![0xAB; 64]);
        v.push((
            format!("top-level 0x{t:X} claiming 0xFFFFFFF0"),
            f,
            Some(false),
        ));
        let mut inner = header(STRUCT, 0xFFFF_FFF0);
        inner.extend(words(&[1, 2, 3, 4]));
        let f = chunk(t, &inner);
        v.push((
            format!("0x{t:X} holding a struct claiming 0xFFFFFFF0"),
            f,
            None,
        ));
    }
    // Containers nested 10000 deep.
    for t in [
        MATERIAL,
        CLUMP,
        EXTENSION,
        GEOMETRY,
        WORLD,
        TEX_DICTIONARY,
        UV_ANIM_DICT,
        PLANE_SECTOR,
    ] {
        v.push((
            format!("0x{t:X} nested 10000 deep"),
            nested(t, 10_000),
            None,
        ));
    }
    let deep_clump = container(
        CLUMP,
        &[chunk(STRUCT, &words(&[0, 0, 0])), nested(FRAMELIST, 10_000)],
    );
    v.push((
        "clump with frame lists nested 10000 deep".into(),
        deep_clump,
        Some(false),
    ));
    // A BSP of plane sectors 10000 deep (each with a valid struct).
    let depth = 10_000;
    let plane_struct = chunk(STRUCT, &words(&[0, 0, 1, 1, 0, 0]));
    let mut sizes = vec![0usize; depth];
    for d in (0..depth).rev() {
        sizes[d] = plane_struct.len()
            + if d + 1 < depth {
                HEADER_SIZE + sizes[d + 1]
            } else {
                0
            };
    }
    let mut bsp = Vec::new();
    for &size in &sizes {
        bsp.extend(header(PLANE_SECTOR, size as u32));
        bsp.extend(&plane_struct);
    }
    v.push((
        "world with plane sectors 10000 deep".into(),
        world_with_root(0x4000_0002, bsp),
        Some(false),
    ));
    // Geometry: 65536 vertices and 0x7FFFFFFF triangles in a small struct.
    for (what, format, nt, nv, nmt) in [
        (
            "positions+uv",
            0x0001_0006u32,
            0x7FFF_FFFFu32,
            65_536u32,
            1u32,
        ),
        ("prelit+normals+uv", 0x0001_001E, 0x7FFF_FFFF, 65_536, 1),
        ("8 uv sets", 0x0008_0006, 0x7FFF_FFFF, 65_536, 1),
        (
            "no arrays, huge morph count",
            0x0000_0002,
            0,
            65_536,
            0x7FFF_FFFF,
        ),
        ("native", 0x0100_0006, 0x7FFF_FFFF, 65_536, 1),
        (
            "native, huge morph count",
            0x0100_0006,
            0x7FFF_FFFF,
            65_536,
            0x7FFF_FFFF,
        ),
        ("negative counts", 0x0000_0006, 0x8000_0000, 0xFFFF_FFFF, 1),
    ] {
        let mut s = words(&[format, nt, nv, nmt]);
        s.extend(vec![0; 40]);
        let g = container(
            GEOMETRY,
            &[chunk(STRUCT, &s), empty_matlist(), chunk(EXTENSION, &[])],
        );
        let expect = if format & 0x0100_0000 != 0 && nmt == 1 {
            None
        } else {
            Some(false)
        };
        v.push((
            format!("geometry bomb ({what})"),
            clump_with_geometry(g),
            expect,
        ));
    }
    // BinMesh with huge mesh and index counts on a tiny geometry.
    for mesh in [
        words(&[0, 0x7FFF_FFFF, 0]),
        words(&[0, 1, 0x7FFF_FFF0, 0x7FFF_FFF0, 0]),
        words(&[1, 0x7FFF_FFFF, 0x7FFF_FFFF, 0x7FFF_FFFF]),
    ] {
        let mut s = words(&[0x0000_0002, 0, 3, 1, 0, 0, 0, 0, 1, 0]);
        s.extend(vec![0; 36]);
        let g = container(
            GEOMETRY,
            &[
                chunk(STRUCT, &s),
                empty_matlist(),
                container(EXTENSION, &[chunk(BIN_MESH, &mesh)]),
            ],
        );
        v.push(("bin mesh bomb".into(), clump_with_geometry(g), Some(true)));
    }
    // World sector: 65536 vertices and 0x7FFFFFFF triangles in a small struct.
    for format in [0x4000_0002u32, 0x4001_003E, 0x4100_0006] {
        let mut s = words(&[0, 0x7FFF_FFFF, 65_536]);
        s.extend(vec![0; 32 + 16]);
        let sector = container(ATOMIC_SECTOR, &[chunk(STRUCT, &s), chunk(EXTENSION, &[])]);
        let expect = if format & 0x0100_0000 != 0 {
            None
        } else {
            Some(false)
        };
        v.push((
            format!("world sector bomb (format 0x{format:X})"),
            world_with_root(format, sector),
            expect,
        ));
    }
    // Frame list with a huge frame count; material list with a huge slot count.
    let fl = container(
        CLUMP,
        &[
            chunk(STRUCT, &words(&[0x7FFF_FFF0, 0x7FFF_FFF0, 0x7FFF_FFF0])),
            container(FRAMELIST, &[chunk(STRUCT, &words(&[0x7FFF_FFF0, 0, 0]))]),
        ],
    );
    v.push(("frame list bomb".into(), fl, Some(false)));
    let ml = container(MATLIST, &[chunk(STRUCT, &words(&[0x7FFF_FFF0, u32::MAX]))]);
    let g = container(
        GEOMETRY,
        &[chunk(STRUCT, &words(&[2, 0, 0, 1, 0, 0, 0, 0, 1, 0])), ml],
    );
    v.push((
        "material list bomb".into(),
        clump_with_geometry(g),
        Some(false),
    ));
    // Texture dictionary: 65535 textures announced; a native texture with 255 huge levels.
    let txd = container(
        TEX_DICTIONARY,
        &[chunk(STRUCT, &words(&[0x0002_FFFF])), chunk(EXTENSION, &[])],
    );
    v.push(("texture dictionary bomb".into(), txd, Some(false)));
    let mut native = words(&[9, 0x1102]);
    native.extend(vec![b'a'; 64]);
    native.extend(words(&[0x0500, 21, 0x0100_0100]));
    native.extend([32, 255, 4, 0]);
    native.extend(words(&[0xFFFF_FFF0, 0, 0]));
    let txd = container(
        TEX_DICTIONARY,
        &[
            chunk(STRUCT, &words(&[0x0002_0001])),
            container(
                TEXTURE_NATIVE,
                &[chunk(STRUCT, &native), chunk(EXTENSION, &[])],
            ),
            chunk(EXTENSION, &[]),
        ],
    );
    v.push(("native texture level bomb".into(), txd, Some(false)));
    // UV animation dictionary announcing 0x7FFFFFF0 entries.
    let uva = container(UV_ANIM_DICT, &[chunk(STRUCT, &words(&[0x7FFF_FFF0]))]);
    v.push(("uv animation dictionary bomb".into(), uva, Some(false)));
    // Counts that fit the bytes of their container only because of 1 MiB of padding (an
    // unknown chunk): the count passes the bytes-left check, so the reader must not reserve
    // room for that many decoded objects up front (R-ST-14).
    let pad = chunk(0x0253_F2FF, &vec![0; 1 << 20]);
    let fits = |per_item: usize| (pad.len() / per_item) as u32;
    let frames = {
        let mut frame = words(&[1]);
        frame.extend(words(&[
            0x3F80_0000,
            0,
            0,
            0,
            0x3F80_0000,
            0,
            0,
            0,
            0x3F80_0000,
            0,
            0,
            0,
        ]));
        frame.extend(words(&[u32::MAX, 0]));
        container(FRAMELIST, &[chunk(STRUCT, &frame), chunk(EXTENSION, &[])])
    };
    let empty_geometry_list = container(GEOMETRY_LIST, &[chunk(STRUCT, &words(&[0]))]);
    for (what, counts) in [
        ("atomics", [fits(24), 0, 0]),
        ("lights", [0, fits(48), 0]),
        ("cameras", [0, 0, fits(48)]),
    ] {
        let f = container(
            CLUMP,
            &[
                chunk(STRUCT, &words(&counts)),
                frames.clone(),
                empty_geometry_list.clone(),
                pad.clone(),
            ],
        );
        v.push((
            format!("clump announcing {what} as padding allows"),
            f,
            Some(false),
        ));
    }
    let f = container(
        CLUMP,
        &[
            chunk(STRUCT, &words(&[0, 0, 0])),
            frames.clone(),
            container(
                GEOMETRY_LIST,
                &[chunk(STRUCT, &words(&[fits(12)])), pad.clone()],
            ),
        ],
    );
    v.push((
        "geometry list announcing geometries as padding allows".into(),
        f,
        Some(false),
    ));
    let f = container(
        TEX_DICTIONARY,
        &[chunk(STRUCT, &words(&[0x0002_FFFF])), pad.clone()],
    );
    v.push((
        "texture dictionary padded for 65535 textures".into(),
        f,
        Some(false),
    ));
    let f = container(
        UV_ANIM_DICT,
        &[chunk(STRUCT, &words(&[fits(12)])), pad.clone()],
    );
    v.push((
        "uv animation dictionary announcing entries as padding allows".into(),
        f,
        Some(false),
    ));
    let mut s = words(&[fits(4)]);
    s.extend(vec![0xFF; 1 << 20]);
    let ml = container(MATLIST, &[chunk(STRUCT, &s)]);
    let g = container(
        GEOMETRY,
        &[chunk(STRUCT, &words(&[2, 0, 0, 1, 0, 0, 0, 0, 1, 0])), ml],
    );
    v.push((
        "material list of 2^18 slots without materials".into(),
        clump_with_geometry(g),
        Some(false),
    ));
    // Many tiny chunks: 2^17 empty chunks inside a generic container, and skipped by
    // find-chunk inside a clump and its extension (top level: see
    // `many_empty_top_level_chunks`).
    let many = |t: u32| header(t, 0).repeat(1 << 17);
    v.push((
        "generic container of 2^17 empty chunks".into(),
        chunk(MATERIAL, &many(0x02)),
        Some(true),
    ));
    let f = container(
        CLUMP,
        &[
            many(0x0253_F2FF),
            chunk(STRUCT, &words(&[0, 0, 0])),
            frames.clone(),
            empty_geometry_list.clone(),
            chunk(EXTENSION, &many(0x0253_F2FF)),
        ],
    );
    v.push((
        "clump with 2^17 unknown chunks and plugin chunks".into(),
        f,
        Some(true),
    ));
    // Spline announcing 0x7FFFFFF0 points.
    let mut sp = vec![0u8; 32];
    sp.extend(words(&[0x7FFF_FFF0, 1, 0, 0, 0]));
    v.push(("spline bomb".into(), chunk(SPLINE, &sp), Some(false)));
    v
}

/// AT-9 / P-21: hostile synthetic headers and counts.
#[test]
fn hostile_synthetic_files() {
    let mut failures = Vec::new();
    let mut tally = Tally::default();
    for (name, data, expect) in hostile_inputs() {
        run_mutations(
            &name,
            &data,
            vec![Mutation::Original],
            &mut failures,
            &mut tally,
        );
        let engine = Engine::default();
        let got = RwFile::read(&data, &engine).is_ok();
        if let Some(want) = expect {
            if got != want {
                failures.push(format!("{name}: read ok = {got}, expected {want}"));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// 2^17 empty top-level chunks read within AT-9's 16 × size + 1 MiB: every top-level chunk
/// becomes one [`rw_core::Object`], whose large variants are boxed.
#[test]
fn many_empty_top_level_chunks() {
    let engine = Engine::default();
    let data = header(0x02, 0).repeat(1 << 17);
    let (out, peak) = measure(|| RwFile::read(&data, &engine));
    let out = out.unwrap();
    assert_eq!(out.file.objects.len(), 1 << 17);
    assert_eq!(out.file.to_bytes(&engine).unwrap(), data);
    let per_object = std::mem::size_of::<rw_core::Object>();
    // AT-9's bound holds for these too now that the large objects are boxed.
    let limit = 16 * data.len() + (1 << 20);
    eprintln!(
        "2^17 empty top-level chunks: {peak} bytes at peak ({:.1} x input; {per_object} bytes per object)",
        peak as f64 / data.len() as f64
    );
    assert!(peak <= limit, "{peak} > {limit}");
}

/// A 10000-deep chain of generic containers is kept as a tree down to the nesting limit and
/// then as a leaf, so it writes back byte for byte.
#[test]
fn deep_generic_nesting_round_trips() {
    let engine = Engine::default();
    let data = nested(MATERIAL, 10_000);
    let out = RwFile::read(&data, &engine).unwrap();
    assert_eq!(out.file.to_bytes(&engine).unwrap(), data);
}

// ---------------------------------------------------------------------------------------------
// Seeded random fuzzing (the cargo-fuzz targets' ground, on stable)
// ---------------------------------------------------------------------------------------------

/// Words that make counts and sizes interesting.
const INTERESTING: [u32; 12] = [
    0,
    1,
    2,
    0xFF,
    0xFFFF,
    0x1_0000,
    0x7FFF_FFF0,
    0x7FFF_FFFF,
    0x8000_0000,
    0xFFFF_FFF0,
    0xFFFF_FFFF,
    12,
];

/// Applies 1–8 random edits: byte flips, interesting words at aligned or chunk-header
/// positions, truncation, inserted or deleted ranges, duplicated ranges.
fn random_edits(data: &[u8], headers: &[(usize, u32)], rng: &mut Rng) -> Vec<u8> {
    let mut v = data.to_vec();
    for _ in 0..1 + rng.below(3) {
        if v.len() < 16 {
            break;
        }
        match rng.below(7) {
            0 => {
                let at = rng.below(v.len());
                v[at] ^= 1 + rng.below(255) as u8;
            }
            1 => {
                let at = rng.below(v.len() / 4) * 4;
                let w = INTERESTING[rng.below(INTERESTING.len())];
                v[at..at + 4].copy_from_slice(&w.to_le_bytes());
            }
            2 if !headers.is_empty() => {
                // A chunk header's size or type, or the payload's first word.
                let (h, _) = headers[rng.below(headers.len())];
                let at = h + 4 * rng.below(4);
                let w = if rng.below(2) == 0 {
                    INTERESTING[rng.below(INTERESTING.len())]
                } else {
                    rng.next() as u32 & 0xFFFF
                };
                if let Some(s) = v.get_mut(at..at + 4) {
                    s.copy_from_slice(&w.to_le_bytes());
                }
            }
            3 => v.truncate(rng.below(v.len())),
            4 => {
                let at = rng.below(v.len());
                let n = 1 + rng.below(64);
                v.splice(at..at, std::iter::repeat_n(0u8, n));
            }
            5 => {
                let at = rng.below(v.len());
                let n = (1 + rng.below(64)).min(v.len() - at);
                v.drain(at..at + n);
            }
            _ => {
                let at = rng.below(v.len());
                let n = (1 + rng.below(256)).min(v.len() - at);
                let piece = v[at..at + n].to_vec();
                let to = rng.below(v.len());
                v.splice(to..to, piece);
            }
        }
    }
    v
}

/// Fuzzes the files whose first chunk is one of `types` with `per_target` random inputs.
fn fuzz_target(types: &[u32], per_target: usize, label: &str) {
    let start = Instant::now();
    let mut seeds: Vec<(String, Vec<u8>)> = corpus_inputs()
        .into_iter()
        .filter(|(_, d)| {
            d.len() >= 4 && types.contains(&u32::from_le_bytes([d[0], d[1], d[2], d[3]]))
        })
        .collect();
    if seeds.is_empty() {
        return;
    }
    // Small files first: they give the most inputs per second.
    seeds.sort_by_key(|(_, d)| d.len());
    seeds.truncate(12);
    let mut failures = Vec::new();
    let mut tally = Tally::default();
    let (tx, rx) = mpsc::channel();
    let worker_seeds = seeds.clone();
    let label_owned = label.to_string();
    let worker = std::thread::spawn(move || {
        let engine = Engine::default();
        let mut rng = Rng::new(seed_of(&label_owned));
        let headers: Vec<Vec<(usize, u32)>> =
            worker_seeds.iter().map(|(_, d)| chunk_headers(d)).collect();
        for i in 0..per_target {
            let k = rng.below(worker_seeds.len());
            let input = random_edits(&worker_seeds[k].1, &headers[k], &mut rng);
            let r = check(&input, &engine);
            let keep = r.is_err().then(|| input.clone());
            if tx.send((i, worker_seeds[k].0.clone(), r, keep)).is_err() {
                return;
            }
        }
    });
    for _ in 0..per_target {
        match rx.recv_timeout(TIME_LIMIT + Duration::from_secs(10)) {
            Ok((_, _, Ok(v), _)) => tally.add(v),
            Ok((i, seed, Err(e), input)) => {
                let path = save_crash(label, i, input.as_deref().unwrap_or(&[]));
                failures.push(format!(
                    "{label} input {i} (from {seed}, saved to {path}): {e}"
                ));
            }
            Err(_) => {
                failures.push(format!("{label}: an input gave no result in time (hang?)"));
                break;
            }
        }
    }
    if failures.is_empty() {
        let _ = worker.join();
    }
    report(
        &format!("fuzz {label}"),
        seeds.len(),
        &tally,
        &failures,
        start,
    );
}

/// Keeps a failing input under the target dir for reproduction.
fn save_crash(label: &str, i: usize, data: &[u8]) -> String {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("mutation-crashes");
    let _ = std::fs::create_dir_all(&dir);
    let path = dir.join(format!("{label}-{i}.bin"));
    let _ = std::fs::write(&path, data);
    path.display().to_string()
}

/// Random fuzzing of the clump reader.
#[test]
fn fuzz_clump() {
    fuzz_target(&[CLUMP], 20_000, "clump");
}

/// Random fuzzing of the world reader.
#[test]
fn fuzz_world() {
    fuzz_target(&[WORLD], 5_000, "world");
}

/// Random fuzzing of the texture dictionary reader.
#[test]
fn fuzz_tex_dictionary() {
    fuzz_target(&[TEX_DICTIONARY], 10_000, "tex_dictionary");
}

/// Random fuzzing of the animation and UV-animation dictionary readers.
#[test]
fn fuzz_animation() {
    fuzz_target(&[ANIM_ANIMATION, UV_ANIM_DICT], 10_000, "animation");
}
