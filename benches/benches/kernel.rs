//! The kernel step on the shared peer packing (`shared/peers/data/packing.txt`, 23,547 disks):
//! unbonded Hooke law, four walls, platens closing, as `dem-cli bench` runs it; f32 and f64,
//! 1 and 2 threads. Each iteration is `STEPS` steps after `WARMUP` untimed ones.
//!
//! `cargo bench -p dem-benches` (add `-- --quick` for a short run). The packing is looked up
//! in `DEM_PACKING`, else in `../shared/peers/data/packing.txt` beside the repository; when it
//! is missing the benchmark prints a note and measures nothing.

#![allow(missing_docs)]

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use dem_cli::bench::{build_world, read_packing, PackedDisk};
use dem_core::Real;
use std::path::PathBuf;
use std::time::Duration;

/// Steps per measured iteration.
const STEPS: usize = 20;
/// Untimed steps before measuring (contacts settle into their steady pattern).
const WARMUP: usize = 200;

fn packing_path() -> PathBuf {
    match std::env::var_os("DEM_PACKING") {
        Some(p) => PathBuf::from(p),
        None => {
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/peers/data/packing.txt")
        }
    }
}

fn kernel<R: Real>(c: &mut Criterion, disks: &[PackedDisk]) {
    let mut g = c.benchmark_group(format!("kernel_step_{}", R::NAME));
    g.throughput(Throughput::Elements((disks.len() * STEPS) as u64));
    g.sample_size(10);
    g.warm_up_time(Duration::from_secs(1));
    g.measurement_time(Duration::from_secs(3));
    for threads in [1usize, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("thread pool");
        let mut w = build_world::<R>(disks, threads > 1).expect("benchmark world");
        pool.install(|| {
            for _ in 0..WARMUP {
                w.step().expect("step");
            }
        });
        g.bench_function(BenchmarkId::new("threads", threads), |b| {
            b.iter(|| {
                pool.install(|| {
                    for _ in 0..STEPS {
                        w.step().expect("step");
                    }
                })
            })
        });
    }
    g.finish();
}

fn benches(c: &mut Criterion) {
    let path = packing_path();
    if !path.is_file() {
        eprintln!(
            "kernel bench: skipped, no packing at {} (set DEM_PACKING)",
            path.display()
        );
        return;
    }
    let disks = match read_packing(&path) {
        Ok(d) => d,
        Err(e) => {
            eprintln!("kernel bench: skipped, cannot read the packing: {e}");
            return;
        }
    };
    kernel::<f64>(c, &disks);
    kernel::<f32>(c, &disks);
}

criterion_group!(kernel_benches, benches);
criterion_main!(kernel_benches);
