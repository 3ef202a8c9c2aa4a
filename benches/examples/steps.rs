//! A fixed number of kernel steps and nothing else, for instruction counts under callgrind and
//! for checking that a kernel change keeps the bits.
//!
//! ```sh
//! cargo build --release -p dem-benches --example steps
//! target/release/examples/steps bonded f64 40 1      # LAW PRECISION STEPS THREADS
//! valgrind --tool=callgrind --collect-atstart=no --toggle-collect='*timed_steps*' \
//!     target/release/examples/steps bonded f64 40 1
//! ```
//!
//! `bonded` is the world of `benches/benches/bonded.rs` (the default sandstone-10 specimen,
//! 23,595 disks, bonds installed, four walls) with the platens closing at the main job's
//! strain rate, so the contact pass sees the loading it sees in `dem-cli triaxial`; `hooke` is
//! the peer benchmark's world (`dem-cli bench`, `DEM_PACKING` or `../shared/peers/data/
//! packing.txt`) after 200 untimed steps. Only `timed_steps` is meant to be counted (callgrind's
//! `--toggle-collect`), so set-up and the checksum are left out of the figures. It prints the
//! disks, the contacts, the rebuilds during the timed steps and a checksum of every disk's
//! state and every interaction's bits, which must not change with the thread count or with a
//! kernel change that claims to keep the bits.

#![allow(missing_docs)]

use dem_cli::lab::{add_box_walls, build_world, set_time_step};
use dem_cli::model::Model;
use dem_cli::specimen::Specimen;
use dem_core::prelude::*;
use std::path::PathBuf;

/// The main job's strain rate, 1/s (docs/triaxial.md), split between the two platens.
const STRAIN_RATE: f64 = 0.125;

#[inline(never)]
fn timed_steps<R: Real, L: ContactLaw<R>>(w: &mut World<R, L, Heap>, n: usize) {
    for _ in 0..n {
        w.step().expect("step");
    }
}

fn checksum<R: Real, L: ContactLaw<R>>(w: &World<R, L, Heap>) -> u64 {
    // FNV-1a over the bits: a changed last bit anywhere changes it.
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |v: R| {
        h ^= v.f64().to_bits();
        h = h.wrapping_mul(0x0100_0000_01b3);
    };
    for d in w.disks() {
        for v in d.state() {
            eat(v);
        }
    }
    for o in w.interactions() {
        for v in [o.force.x(), o.force.y(), o.torque_i, o.torque_j] {
            eat(v);
        }
    }
    for wall in w.walls() {
        eat(wall.force.x());
        eat(wall.force.y());
    }
    h
}

/// CPU seconds used by the whole process so far (every thread), from `/proc/self/stat`; on a
/// shared machine it moves less than wall time with the other jobs, since time spent waiting
/// for a core is not counted. 0 where `/proc` is missing.
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    // Fields after the command name (which is in parentheses and may hold spaces).
    let rest = stat.rsplit(')').next().unwrap_or("");
    let f: Vec<f64> = rest
        .split_whitespace()
        .map(|x| x.parse().unwrap_or(0.0))
        .collect();
    // utime and stime are fields 14 and 15 of the line, 12 and 13 after the name.
    let ticks = f.get(11).unwrap_or(&0.0) + f.get(12).unwrap_or(&0.0);
    ticks / 100.0
}

fn report<R: Real, L: ContactLaw<R>>(w: &mut World<R, L, Heap>, n: usize, threads: usize) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool");
    let before = w.rebuilds();
    let (t0, c0) = (std::time::Instant::now(), cpu_seconds());
    pool.install(|| timed_steps(w, n));
    let secs = t0.elapsed().as_secs_f64();
    let cpu = cpu_seconds() - c0;
    println!(
        "{} disks={} contacts={} steps={} rebuilds={} threads={} seconds={:.3} cpu_seconds={:.2} checksum={:016x}",
        R::NAME,
        w.disks().len(),
        w.contacts().len(),
        n,
        w.rebuilds() - before,
        threads,
        secs,
        cpu,
        checksum(w)
    );
}

fn bonded<R: Real>(n: usize, threads: usize) {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../fixtures/specimens/sandstone-10-seed1.txt");
    let spec = Specimen::load(&p).expect("specimen");
    let model = Model::preset("sandstone-10").expect("preset");
    let mut w = build_world::<R, ()>(&spec, &model, threads, 1).expect("world");
    let (wd, ht) = (0.0635, 0.127);
    add_box_walls(&mut w, wd, ht, model.wall_params::<R>(0.0)).expect("walls");
    set_time_step(&mut w, &model).expect("time step");
    let v = R::of(0.5 * STRAIN_RATE * ht);
    // Bottom (0) up, top (2) down, as the triaxial driver closes the platens.
    w.walls_mut()[0].vel = V2::<R>::new(R::ZERO, v);
    w.walls_mut()[2].vel = V2::<R>::new(R::ZERO, -v);
    w.step().expect("first step");
    report(&mut w, n, threads);
}

fn hooke<R: Real>(n: usize, threads: usize) {
    let p = match std::env::var_os("DEM_PACKING") {
        Some(p) => PathBuf::from(p),
        None => {
            PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/peers/data/packing.txt")
        }
    };
    let disks = dem_cli::bench::read_packing(&p).expect("packing");
    let mut w = dem_cli::bench::build_world::<R>(&disks, threads > 1).expect("world");
    for _ in 0..200 {
        w.step().expect("warm-up step");
    }
    report(&mut w, n, threads);
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let usage = "usage: steps bonded|hooke f32|f64 STEPS THREADS";
    let (law, prec) = (a.get(1).expect(usage), a.get(2).expect(usage));
    let n: usize = a.get(3).and_then(|s| s.parse().ok()).expect(usage);
    let t: usize = a.get(4).and_then(|s| s.parse().ok()).expect(usage);
    match (law.as_str(), prec.as_str()) {
        ("bonded", "f32") => bonded::<f32>(n, t),
        ("bonded", _) => bonded::<f64>(n, t),
        ("hooke", "f32") => hooke::<f32>(n, t),
        _ => hooke::<f64>(n, t),
    }
}
