//! The bonded kernel step on the default sandstone-10 specimen (`fixtures/specimens`, 23,595
//! disks, parallel bonds installed, four walls), f32 and f64, 1 and 2 threads; and an
//! end-to-end coarse triaxial test (genesis excluded), the unit of work calibration repeats.
//!
//! `cargo bench -p dem-benches --bench bonded` (add `-- --quick` for a short run).

#![allow(missing_docs)]

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use dem_cli::genesis::{self, PackConfig, DEFAULT_SIGMA0};
use dem_cli::lab::{add_box_walls, build_world, set_time_step, triaxial};
use dem_cli::model::Model;
use dem_cli::specimen::Specimen;
use dem_core::Real;
use std::path::PathBuf;
use std::time::Duration;

/// Steps per measured iteration of the kernel benchmark.
const STEPS: usize = 20;

fn specimen() -> Option<Specimen> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../fixtures/specimens/sandstone-10-seed1.txt");
    match Specimen::load(&p) {
        Ok(s) => Some(s),
        Err(e) => {
            eprintln!("bonded bench: skipped, cannot read {}: {e}", p.display());
            None
        }
    }
}

fn kernel<R: Real>(c: &mut Criterion, spec: &Specimen, model: &Model) {
    let mut g = c.benchmark_group(format!("bonded_step_{}", R::NAME));
    g.throughput(Throughput::Elements((spec.disks.len() * STEPS) as u64));
    g.sample_size(10);
    g.warm_up_time(Duration::from_secs(1));
    g.measurement_time(Duration::from_secs(3));
    for threads in [1usize, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("thread pool");
        let mut w = build_world::<R, ()>(spec, model, threads, 1).expect("world");
        add_box_walls(&mut w, 0.0635, 0.127, model.wall_params::<R>(0.0)).expect("walls");
        set_time_step(&mut w, model).expect("time step");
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

fn end_to_end(c: &mut Criterion, model: &Model) {
    let cfg = PackConfig {
        width: 0.0635,
        height: 0.127,
        rmin: 1.2e-3,
        rratio: 1.66,
        porosity: 0.16,
        seed: 1,
        emod: model.emod * 1e6,
        sigma0: DEFAULT_SIGMA0,
        threads: 1,
    };
    let spec = genesis::pack(&cfg, |_| {}).expect("coarse genesis");
    let mut g = c.benchmark_group("triaxial_coarse_2mpa");
    g.sample_size(10);
    g.warm_up_time(Duration::from_secs(1));
    g.measurement_time(Duration::from_secs(10));
    let test = triaxial::TriaxialConfig {
        confining: 2e6,
        strain_rate: 0.5,
        max_strain: 0.01,
        output_every: 1e-4,
        threads: 1,
        seed: 1,
        snapshots: 0,
        cycles: Default::default(),
        loading: Default::default(),
    };
    g.bench_function(format!("{}_disks_f64_1_thread", spec.disks.len()), |b| {
        b.iter(|| triaxial::run::<f64>(&spec, model, &test, |_, _, _| {}).expect("run"))
    });
    g.finish();
}

fn benches(c: &mut Criterion) {
    let model = Model::preset("sandstone-10").expect("preset");
    if let Some(spec) = specimen() {
        kernel::<f64>(c, &spec, &model);
        kernel::<f32>(c, &spec, &model);
    }
    end_to_end(c, &model);
}

criterion_group!(bonded_benches, benches);
criterion_main!(bonded_benches);
