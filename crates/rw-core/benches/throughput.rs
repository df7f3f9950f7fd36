//! Read and write throughput over the corpus, single thread (issue: "aim for ≥ 1 GB/s each
//! way"), with a memcpy of the same bytes as the peer baseline.
//!
//! Every corpus file is loaded once; `read` is `RwFile::read` of all of them, `write` is
//! `to_bytes` of all the files read beforehand, `memcpy` copies all their bytes into buffers
//! allocated beforehand. Throughput is the corpus size per iteration.
//!
//! ```sh
//! cargo bench -p rw-core --bench throughput -- --warm-up-time 1 --measurement-time 3
//! ```

#[path = "../tests/common/mod.rs"]
mod common;

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use rw_core::{Engine, RwFile};

fn throughput(c: &mut Criterion) {
    let Some(root) = common::corpus() else {
        eprintln!("throughput: no corpus, nothing to measure");
        return;
    };
    let engine = Engine::default();
    let files: Vec<Vec<u8>> = common::corpus_files(&root)
        .iter()
        .map(|f| std::fs::read(f).expect("corpus file reads"))
        .collect();
    let total: usize = files.iter().map(Vec::len).sum();
    let models: Vec<RwFile> = files
        .iter()
        .map(|b| RwFile::read(b, &engine).expect("corpus file parses").file)
        .collect();
    eprintln!(
        "throughput: {} files, {:.2} MB",
        files.len(),
        total as f64 / 1e6
    );

    let mut g = c.benchmark_group("corpus");
    g.throughput(Throughput::Bytes(total as u64));
    g.bench_function("read", |b| {
        b.iter(|| {
            for f in &files {
                black_box(RwFile::read(black_box(f), &engine).ok());
            }
        })
    });
    g.bench_function("write", |b| {
        b.iter(|| {
            for m in &models {
                black_box(m.to_bytes(&engine).ok());
            }
        })
    });
    let mut buffers: Vec<Vec<u8>> = files.iter().map(|f| vec![0; f.len()]).collect();
    g.bench_function("memcpy", |b| {
        b.iter(|| {
            for (dst, src) in buffers.iter_mut().zip(&files) {
                dst.copy_from_slice(black_box(src));
                black_box(&dst);
            }
        })
    });
    g.finish();
}

criterion_group!(benches, throughput);
criterion_main!(benches);
