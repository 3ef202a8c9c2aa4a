//! The MPI executor (the `mpi` feature): rank 0 runs the command and hands each batch's runs
//! out, one at a time, to the other ranks as they become free; every other rank only serves
//! runs, on one thread each, and writes nothing. Rank 0 runs none itself: it writes the
//! checkpoints and the outputs, and a run of its own would hold back the hand-out.
//!
//! Messages are postcard bytes (the checkpoints' encoding, exact for every f64). A rank keeps
//! the specimens it was last sent, so a batch on the same specimens (each COBYLA evaluation of
//! a calibration) sends only its runs.
//!
//! The closing lines give each rank's idle share of the whole job and, per phase (a label the
//! command sets with [`super::phase`], else the command's name), the serving ranks' idle share
//! over that phase's batches: 1 - busy / (wall x serving ranks), busy a run's time from its
//! hand-out to its result. A phase's batches are its own measure of fit (a batch of 3 runs on
//! 2 ranks leaves one idle for a round); the time between batches, when rank 0 alone works
//! (packing, statistics, writing), is given apart.

use super::{Output, Specimens, Task, Watch};
use crate::error::{CliError, Result};
use crate::specimen::Specimen;
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use sha2::{Digest, Sha256};
use std::collections::VecDeque;
use std::ffi::OsString;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Duration;

/// The specimens the runs that follow are made on.
const CONTEXT: i32 = 1;
/// A run: its index in the batch and the task.
const TASK: i32 = 2;
/// The job is over.
const STOP: i32 = 3;
/// A run's index and its result.
const RESULT: i32 = 4;

/// Ranks serving runs (0 outside an MPI job, and on the serving ranks themselves).
static WORKERS: AtomicUsize = AtomicUsize::new(0);
/// The fingerprint of the specimens each rank holds (index: rank).
static SENT: Mutex<Vec<Option<u64>>> = Mutex::new(Vec::new());
/// Each rank's runs and the seconds it spent on them (index: rank), for the closing line.
static BUSY: Mutex<Vec<(usize, f64)>> = Mutex::new(Vec::new());
/// The phase the batches that follow belong to.
static PHASE: Mutex<String> = Mutex::new(String::new());
/// Each phase's batches, in the order the phases began, for the closing lines.
static PHASES: Mutex<Vec<Tally>> = Mutex::new(Vec::new());

/// A phase's batches: how many, their runs, their wall time and the serving ranks' busy time
/// in them, seconds.
struct Tally {
    name: String,
    batches: usize,
    runs: usize,
    wall: f64,
    busy: f64,
}

/// Labels the batches that follow (see [`super::phase`]).
pub(super) fn phase(name: &str) {
    *PHASE.lock().expect("phase") = name.to_string();
}

/// Ranks serving runs for this process (rank 0 of an MPI job of N ranks: N - 1).
pub(super) fn workers() -> usize {
    WORKERS.load(Ordering::Relaxed)
}

/// Whether this process was started by an MPI launcher (mpirun, mpiexec or srun): only then
/// is MPI initialised, so the binary run alone needs no MPI runtime to start.
pub(super) fn under_mpi() -> bool {
    ["OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"]
        .iter()
        .any(|v| std::env::var_os(v).is_some())
}

/// A run's result as it travels: the output, or the error's exit code and message.
type Reply = (u64, std::result::Result<Output, (u8, String)>);

fn encode<T: serde::Serialize + ?Sized>(x: &T) -> Vec<u8> {
    postcard::to_stdvec(x).expect("postcard encodes every run type")
}

fn error_of(code: u8, m: String) -> CliError {
    match code {
        2 => CliError::Input(m),
        3 => CliError::Unstable(m),
        130 => CliError::Interrupted(m),
        _ => CliError::Other(m),
    }
}

/// Waits for `f` to give something, sleeping in between: a blocking MPI receive spins a core,
/// which the serving ranks need while rank 0 waits for minute-long runs.
fn wait<T>(mut f: impl FnMut() -> Option<T>) -> T {
    let mut pause = Duration::from_micros(50);
    loop {
        if let Some(x) = f() {
            return x;
        }
        std::thread::sleep(pause);
        pause = (pause * 2).min(Duration::from_millis(5));
    }
}

/// What every rank must agree on: this binary's version and bytes, the command line, and the
/// bytes of every file it names (`--flag=FILE` too; a folder, by its checkpoint).
fn fingerprint(args: &[OsString]) -> [u8; 32] {
    let mut h = Sha256::new();
    let mut part = |b: &[u8]| {
        h.update((b.len() as u64).to_le_bytes());
        h.update(b);
    };
    part(crate::output::summary::DEM_VERSION.as_bytes());
    let exe = std::env::current_exe().and_then(std::fs::read);
    part(exe.as_deref().unwrap_or(b"(binary unreadable)"));
    for a in args.iter().skip(1) {
        part(a.as_encoded_bytes());
        let s = a.to_string_lossy();
        let path = s.split_once('=').map_or(s.as_ref(), |(_, v)| v);
        let p = std::path::Path::new(path);
        let file = if p.is_dir() {
            p.join("checkpoint.bin")
        } else {
            p.to_path_buf()
        };
        if file.is_file() {
            part(std::fs::read(&file).as_deref().unwrap_or(b"(unreadable)"));
        }
    }
    h.finalize().into()
}

/// This process's part of an MPI job (see [`super::launched`]).
pub(super) fn launched(args: &[OsString], f: impl FnOnce() -> u8) -> u8 {
    let Some(universe) = mpi::initialize() else {
        eprintln!("error: MPI was initialised twice");
        return 1;
    };
    let world = universe.world();
    let (rank, size) = (world.rank(), world.size());
    if size < 2 {
        return f();
    }
    // The same inputs on every rank, checked before any run: a rank on another binary or on
    // other files would make other runs than rank 0 plans, and bytes nobody could reproduce.
    let mine = fingerprint(args);
    let root = world.process_at_rank(0);
    let mut verdict = [0u8; 1];
    if rank == 0 {
        let mut all = vec![0u8; 32 * size as usize];
        root.gather_into_root(&mine[..], &mut all[..]);
        let odd: Vec<String> = all
            .chunks(32)
            .enumerate()
            .filter(|(_, d)| *d != mine)
            .map(|(r, _)| r.to_string())
            .collect();
        if !odd.is_empty() {
            eprintln!(
                "error: the MPI job's ranks disagree on their inputs: rank(s) {} differ from \
                 rank 0 in the dem-cli binary, the command line or the bytes of a file it names; \
                 accepted: the same binary, arguments and files on every rank (nothing was run)",
                odd.join(", ")
            );
            verdict[0] = 1;
        }
    } else {
        root.gather_into(&mine[..]);
    }
    root.broadcast_into(&mut verdict[..]);
    if verdict[0] != 0 {
        return 2;
    }
    if rank != 0 {
        return serve(&world);
    }
    WORKERS.store(size as usize - 1, Ordering::Relaxed);
    *SENT.lock().expect("sent") = vec![None; size as usize];
    *BUSY.lock().expect("busy") = vec![(0, 0.0); size as usize];
    // The subcommand (the only flag before it, -q, takes no value), until the command says.
    let command = args
        .iter()
        .skip(1)
        .map(|a| a.to_string_lossy())
        .find(|a| !a.starts_with('-'));
    phase(&command.unwrap_or_default());
    // The `mpi:` lines are progress, silenced by -q like the rest; the command sets the flag
    // again when it starts, but this first line comes before it.
    crate::progress::set_quiet(args.iter().any(|a| a == "-q" || a == "--quiet"));
    crate::progress::note(&format!(
        "mpi: {size} ranks: rank 0 hands the model runs out to the {} others",
        size - 1
    ));
    let start = std::time::Instant::now();
    // Dropped before `universe` (MPI_Finalize, which waits for every rank), also when `f`
    // panics: the serving ranks are told to stop, so the job ends instead of hanging.
    let _stop = Stop(&world);
    let code = f();
    let wall = start.elapsed().as_secs_f64().max(1e-9);
    let busy = BUSY.lock().expect("busy");
    crate::progress::note(&format!(
        "mpi: {} model run(s) in {wall:.1} s; {}",
        busy.iter().map(|b| b.0).sum::<usize>(),
        busy.iter()
            .enumerate()
            .skip(1)
            .map(|(r, (n, t))| format!(
                "rank {r}: {n} run(s), idle {:.0} %",
                100.0 * (1.0 - t / wall).max(0.0)
            ))
            .collect::<Vec<_>>()
            .join(", ")
    ));
    let phases = PHASES.lock().expect("phases");
    let serving = (size - 1) as f64;
    for p in phases.iter() {
        crate::progress::note(&format!(
            "mpi: {}: {} run(s) in {} batch(es), {:.1} s, serving ranks idle {:.0} %",
            p.name,
            p.runs,
            p.batches,
            p.wall,
            100.0 * (1.0 - p.busy / (p.wall.max(1e-9) * serving)).max(0.0)
        ));
    }
    crate::progress::note(&format!(
        "mpi: between batches (rank 0 alone): {:.1} s",
        (wall - phases.iter().map(|p| p.wall).sum::<f64>()).max(0.0)
    ));
    code
}

/// Tells every serving rank that the job is over, when dropped.
struct Stop<'a>(&'a SimpleCommunicator);

impl Drop for Stop<'_> {
    fn drop(&mut self) {
        for r in 1..self.0.size() {
            self.0.process_at_rank(r).send_with_tag(&[0u8][..], STOP);
        }
    }
}

/// A serving rank: makes each run it is sent, on the specimens it was last sent, until rank 0
/// says the job is over.
fn serve(world: &SimpleCommunicator) -> u8 {
    let leader = world.process_at_rank(0);
    let mut held: Option<(Vec<Specimen>, Vec<Specimen>)> = None;
    loop {
        wait(|| leader.immediate_probe());
        let (bytes, status) = leader.receive_vec::<u8>();
        match status.tag() {
            STOP => return 0,
            CONTEXT => held = postcard::from_bytes(&bytes).ok(),
            TASK => {
                let reply: Reply = match postcard::from_bytes::<(u64, Task)>(&bytes) {
                    Err(e) => (
                        u64::MAX,
                        Err((1, format!("internal: a run undecodable: {e}"))),
                    ),
                    Ok((i, task)) => {
                        let out = match &held {
                            None => Err(CliError::Other(
                                "internal: a run sent before its specimens".into(),
                            )),
                            // A run that panics (a bug) is answered as an error: a rank that
                            // unwound would wait in MPI_Finalize while rank 0 waits for it.
                            Some((specs, annuli)) => {
                                std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                                    task.run(Specimens { specs, annuli }, false)
                                }))
                                .unwrap_or_else(|_| {
                                    Err(CliError::Other(format!(
                                        "internal: run {i} panicked on rank {}",
                                        world.rank()
                                    )))
                                })
                            }
                        };
                        (i, out.map_err(|e| (e.code(), e.to_string())))
                    }
                };
                leader.send_with_tag(&encode(&reply)[..], RESULT);
            }
            t => eprintln!(
                "warning: rank {}: message of unknown tag {t} ignored",
                world.rank()
            ),
        }
    }
}

/// Rank 0's batch (see [`hand_out`]), tallied under the current phase.
pub(super) fn run_batch(on: Specimens, tasks: &[Task], watch: &dyn Watch) -> Result<Vec<Output>> {
    let done = || {
        let b = BUSY.lock().expect("busy");
        (
            b.iter().map(|x| x.0).sum::<usize>(),
            b.iter().map(|x| x.1).sum::<f64>(),
        )
    };
    let (start, (runs0, busy0)) = (std::time::Instant::now(), done());
    let out = hand_out(on, tasks, watch);
    if !tasks.is_empty() {
        let (wall, (runs, busy)) = (start.elapsed().as_secs_f64(), done());
        let name = PHASE.lock().expect("phase").clone();
        let mut phases = PHASES.lock().expect("phases");
        let i = match phases.iter().position(|p| p.name == name) {
            Some(i) => i,
            None => {
                phases.push(Tally {
                    name,
                    batches: 0,
                    runs: 0,
                    wall: 0.0,
                    busy: 0.0,
                });
                phases.len() - 1
            }
        };
        let p = &mut phases[i];
        p.batches += 1;
        p.runs += runs - runs0;
        p.wall += wall;
        p.busy += busy - busy0;
    }
    out
}

/// Rank 0's batch: each run handed to the next free rank, the results kept in the batch's
/// order. After an error no run is started; those running are waited for (and seen by `watch`,
/// so a checkpoint keeps them), then the error of the earliest run is given.
fn hand_out(on: Specimens, tasks: &[Task], watch: &dyn Watch) -> Result<Vec<Output>> {
    let world = SimpleCommunicator::world();
    let context = encode(&(on.specs, on.annuli));
    let fp = crate::checkpoint::fnv64(&context);
    let mut free: VecDeque<i32> = (1..=workers() as i32).collect();
    let mut running: Vec<Option<(usize, std::time::Instant)>> = vec![None; workers() + 1];
    let mut results: Vec<Option<Output>> = (0..tasks.len()).map(|_| None).collect();
    let mut failed: Option<(usize, CliError)> = None;
    let mut next = 0;
    loop {
        while next < tasks.len() && failed.is_none() {
            let Some(&r) = free.front() else { break };
            if let Err(e) = watch.before() {
                failed = Some((next, e));
                break;
            }
            free.pop_front();
            let p = world.process_at_rank(r);
            {
                let mut sent = SENT.lock().expect("sent");
                if sent[r as usize] != Some(fp) {
                    p.send_with_tag(&context[..], CONTEXT);
                    sent[r as usize] = Some(fp);
                }
            }
            p.send_with_tag(&encode(&(next as u64, &tasks[next]))[..], TASK);
            running[r as usize] = Some((next, std::time::Instant::now()));
            next += 1;
        }
        if running.iter().all(Option::is_none) {
            break;
        }
        let any = world.any_process();
        wait(|| any.immediate_probe_with_tag(RESULT));
        let (bytes, status) = any.receive_vec_with_tag::<u8>(RESULT);
        let r = status.source_rank();
        let (i, began) = running[r as usize].take().ok_or_else(|| {
            CliError::Other(format!(
                "internal: rank {r} sent a result it was not asked for"
            ))
        })?;
        if let Some(b) = BUSY.lock().expect("busy").get_mut(r as usize) {
            *b = (b.0 + 1, b.1 + began.elapsed().as_secs_f64());
        }
        free.push_back(r);
        let outcome = match postcard::from_bytes::<Reply>(&bytes) {
            Err(e) => Err(CliError::Other(format!(
                "internal: rank {r}'s result undecodable: {e}"
            ))),
            Ok((j, _)) if j != i as u64 => Err(CliError::Other(format!(
                "internal: rank {r} answered run {j} for run {i}"
            ))),
            Ok((_, Err((code, m)))) => Err(error_of(code, m)),
            Ok((_, Ok(out))) => watch.after(i, &out).map(|()| out),
        };
        match outcome {
            Ok(out) => results[i] = Some(out),
            Err(e) => {
                if failed.as_ref().is_none_or(|(j, _)| i < *j) {
                    failed = Some((i, e));
                }
            }
        }
    }
    if let Some((_, e)) = failed {
        return Err(e);
    }
    results
        .into_iter()
        .map(|o| o.ok_or_else(|| CliError::Other("internal: a run without a result".into())))
        .collect()
}
