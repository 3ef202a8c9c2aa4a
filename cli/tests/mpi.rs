//! The MPI executor (`--features mpi`, Open MPI's `mpirun`), at coarse resolution (Rmin 2 mm,
//! about 300 disks): a sweep, a diagnosis and a calibration under `mpirun -np 3` write the same
//! bytes as the same commands run without MPI (the binary run alone is the local executor),
//! with both serving ranks making runs; ranks started on different command lines stop with
//! exit code 2 before any run or folder; a sweep whose serving rank is killed with SIGKILL
//! midway ends the job non-zero within a minute, keeps every value that had finished, and
//! `dem-cli resume` (without MPI) finishes it to the bytes of a sweep never stopped; a diagnosis
//! killed so, resumed under MPI, keeps its finished runs and ends with the local bytes.
#![cfg(feature = "mpi")]

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

mod common;
use common::{bin, ok, tree};

fn scratch(name: &str) -> PathBuf {
    common::scratch("mpi", name)
}

fn specimen() -> &'static Path {
    static SPEC: OnceLock<PathBuf> = OnceLock::new();
    SPEC.get_or_init(|| common::coarse_specimen("mpi", "3"))
}

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../fixtures/hidden-effect")
        .join(name)
}

/// `mpirun` of the binary on `np` ranks (as root too, more ranks than cores allowed).
fn mpirun(np: usize) -> Command {
    let mut c = Command::new("mpirun");
    c.args(["--allow-run-as-root", "--oversubscribe", "-np"])
        .arg(np.to_string())
        .arg(env!("CARGO_BIN_EXE_dem-cli"));
    c
}

fn assert_same(a: &Path, b: &Path) {
    let (ta, tb) = (tree(a), tree(b));
    let names = |t: &[(String, Vec<u8>)]| t.iter().map(|x| x.0.clone()).collect::<Vec<_>>();
    assert_eq!(
        names(&ta),
        names(&tb),
        "{} and {}",
        a.display(),
        b.display()
    );
    for ((n, x), (_, y)) in ta.iter().zip(&tb) {
        assert!(
            x == y,
            "{n} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
    assert!(!ta.is_empty(), "{} is empty", a.display());
}

/// Runs `args` (with `--out out` last) in `dir/local` without MPI and in `dir/mpi` under
/// `mpirun -np 3` (the same relative output folder, so a path written into an output is the
/// same), checks both succeed with the same stdout and output bytes, and that under MPI both
/// serving ranks made runs while the binary alone made none through MPI.
fn same_with_and_without_mpi(dir: &Path, args: &[String]) {
    let run = |name: &str, mut c: Command| -> Output {
        let cwd = dir.join(name);
        std::fs::create_dir_all(&cwd).unwrap();
        let o = c
            .args(args)
            .args(["--out", "out"])
            .current_dir(&cwd)
            .output()
            .unwrap();
        ok(o, name)
    };
    let local = run("local", bin());
    let mpi = run("mpi", mpirun(3));
    let (le, me) = (
        String::from_utf8_lossy(&local.stderr),
        String::from_utf8_lossy(&mpi.stderr),
    );
    assert!(
        !le.contains("mpi:"),
        "the binary alone went through MPI: {le}"
    );
    let summary = me
        .lines()
        .find(|l| l.starts_with("mpi:") && l.contains("model run(s)"))
        .unwrap_or_else(|| panic!("no MPI summary: {me}"));
    for r in ["rank 1:", "rank 2:"] {
        let part = summary
            .split(r)
            .nth(1)
            .unwrap_or_else(|| panic!("{summary}"));
        assert!(
            !part.trim_start().starts_with("0 run"),
            "{r} made no run: {summary}"
        );
    }
    assert_eq!(
        String::from_utf8_lossy(&local.stdout),
        String::from_utf8_lossy(&mpi.stdout)
    );
    assert_same(&dir.join("local/out"), &dir.join("mpi/out"));
}

fn strings(a: &[&str]) -> Vec<String> {
    a.iter().map(|s| s.to_string()).collect()
}

fn sweep_args(values: &str, max_strain: &str) -> Vec<String> {
    let mut a = strings(&[
        "sweep",
        "--param",
        values,
        "--confining",
        "1",
        "--strain-rate",
        "0.5",
        "--max-strain",
        max_strain,
        "--threads",
        "2",
        "--specimen",
    ]);
    a.push(specimen().display().to_string());
    a
}

#[test]
fn a_sweep_under_mpi_writes_the_bytes_of_the_local_sweep() {
    let d = scratch("sweep");
    same_with_and_without_mpi(&d, &sweep_args("pb_ten=4,6,8", "0.01"));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_diagnosis_under_mpi_writes_the_bytes_of_the_local_diagnosis() {
    let d = scratch("diagnose");
    let mut a = strings(&[
        "diagnose",
        "--strain-rate",
        "0.5",
        "--threads",
        "2",
        "--budget",
        "7",
        "--candidates",
        "softening",
        "--no-next-test",
        "--measured",
    ]);
    a.push(fixture("none-pack101.csv").display().to_string());
    a.push("--specimen".into());
    a.push(specimen().display().to_string());
    same_with_and_without_mpi(&d, &a);
    // Its serving rank killed midway, then resumed under MPI: the local diagnosis's bytes.
    let cut = d.join("cut");
    std::fs::create_dir_all(&cut).unwrap();
    let mut child = mpirun(3)
        .args(&a)
        .args(["--out", "out"])
        .current_dir(&cut)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    wait_for_checkpoints(&mut child, &cut.join("out"), 4);
    kill_rank_1(&mut child);
    let r = ok(
        mpirun(3)
            .args(["resume", "out"])
            .current_dir(&cut)
            .output()
            .unwrap(),
        "resume under MPI",
    );
    let err = String::from_utf8_lossy(&r.stderr);
    let cached: usize = err
        .split(" model run(s) cached")
        .next()
        .and_then(|h| h.rsplit(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("no cache count in {err}"));
    assert!(cached >= 2, "only {cached} run(s) kept: {err}");
    assert_same(&d.join("local/out"), &cut.join("out"));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_calibration_under_mpi_writes_the_bytes_of_the_local_calibration() {
    let d = scratch("calibrate");
    let mut a = strings(&[
        "calibrate",
        "--strain-rate",
        "0.5",
        "--fit",
        "pb_ten",
        "--budget",
        "3",
        "--threads",
        "2",
        "--test",
        "triaxial-1MPa",
        "--test",
        "triaxial-2MPa",
        "--measured",
    ]);
    a.push(fixture("none-pack101.csv").display().to_string());
    a.push("--specimen".into());
    a.push(specimen().display().to_string());
    same_with_and_without_mpi(&d, &a);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn ranks_on_different_command_lines_stop_with_exit_2_before_any_run() {
    let d = scratch("disagree");
    let a = sweep_args("pb_ten=4,6", "0.01");
    let mut b = sweep_args("pb_ten=4,7", "0.01");
    b.extend(strings(&["--out", "out"]));
    let exe = env!("CARGO_BIN_EXE_dem-cli");
    let o = Command::new("mpirun")
        .args(["--allow-run-as-root", "--oversubscribe", "-np", "1", exe])
        .args(&a)
        .args(["--out", "out", ":", "-np", "2", exe])
        .args(&b)
        .current_dir(&d)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("ranks disagree on their inputs") && err.contains("rank(s) 1, 2"),
        "{err}"
    );
    assert!(!d.join("out").exists(), "a folder was made");
    let _ = std::fs::remove_dir_all(&d);
}

/// The process ids of the processes `mpirun` started, with their rank.
fn ranks_of(mpirun: u32) -> Vec<(u32, String)> {
    let mut v = Vec::new();
    for e in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(pid) = e.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let stat = std::fs::read_to_string(e.path().join("stat")).unwrap_or_default();
        // The parent is the 4th field, after the command's closing parenthesis.
        let parent = stat
            .rsplit_once(')')
            .and_then(|(_, rest)| rest.split_whitespace().nth(1))
            .and_then(|p| p.parse::<u32>().ok());
        if parent != Some(mpirun) {
            continue;
        }
        let env = std::fs::read(e.path().join("environ")).unwrap_or_default();
        for kv in env.split(|&b| b == 0) {
            if let Some(r) = kv.strip_prefix(b"OMPI_COMM_WORLD_RANK=") {
                v.push((pid, String::from_utf8_lossy(r).into_owned()));
            }
        }
    }
    v
}

#[test]
fn a_serving_rank_killed_midway_ends_the_job_and_resume_gives_the_same_bytes() {
    let d = scratch("kill");
    let args = sweep_args("pb_ten=3,4,5,6,7,8", "0.03");
    let whole = d.join("whole");
    std::fs::create_dir_all(&whole).unwrap();
    ok(
        bin()
            .args(&args)
            .args(["--out", "out"])
            .current_dir(&whole)
            .output()
            .unwrap(),
        "uninterrupted sweep",
    );
    let cut = d.join("cut");
    std::fs::create_dir_all(&cut).unwrap();
    let mut child = mpirun(3)
        .args(&args)
        .args(["--out", "out"])
        .current_dir(&cut)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Midway: once rank 0 has recorded a finished value.
    let out = cut.join("out");
    let start = Instant::now();
    let finished = |out: &Path| {
        std::fs::read_dir(out).map_or(0, |r| {
            r.flatten()
                .filter(|e| {
                    e.file_name()
                        .to_string_lossy()
                        .starts_with("checkpoint-value-")
                })
                .count()
        })
    };
    while finished(&out) == 0 {
        assert!(child.try_wait().unwrap().is_none(), "ended before the kill");
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "no value finished"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    kill_rank_1(&mut child);
    let kept = finished(&out);
    assert!(
        (1..6).contains(&kept),
        "{kept} values recorded: the kill was not midway"
    );
    assert!(
        !out.join("sweep.json").exists(),
        "a killed job wrote its outputs"
    );
    let r = ok(
        bin().arg("resume").arg(&out).output().unwrap(),
        "resume after the kill",
    );
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        err.contains(&format!("{kept} of 6 value(s) finished")),
        "resume did not start from the kept values: {err}"
    );
    assert_same(&whole.join("out"), &out);
    let _ = std::fs::remove_dir_all(&d);
}

/// Waits until `dir/checkpoint.bin` has been replaced `n` times (rank 0 rewrites it as each
/// (model, test) pair's replicas end), asserting the job still runs.
fn wait_for_checkpoints(child: &mut std::process::Child, dir: &Path, n: usize) {
    use std::os::unix::fs::MetadataExt;
    let start = Instant::now();
    let mut seen = Vec::new();
    while seen.len() < n {
        assert!(child.try_wait().unwrap().is_none(), "ended before the kill");
        if let Ok(m) = std::fs::metadata(dir.join("checkpoint.bin")) {
            if seen.last() != Some(&m.ino()) {
                seen.push(m.ino());
            }
        }
        assert!(start.elapsed() < Duration::from_secs(120), "no checkpoint");
        std::thread::sleep(Duration::from_millis(2));
    }
}

/// Kills `child`'s (an `mpirun`'s) rank 1 with SIGKILL and waits for the job to end: it must,
/// non-zero, within a minute.
fn kill_rank_1(child: &mut std::process::Child) {
    let ranks = ranks_of(child.id());
    let (victim, _) = ranks
        .iter()
        .find(|(_, r)| r == "1")
        .unwrap_or_else(|| panic!("no rank 1 among {ranks:?}"));
    let killed = Command::new("kill")
        .args(["-KILL", &victim.to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let t = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if t.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            panic!("the job still runs a minute after its rank 1 was killed");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(!status.success(), "the job ended well with a rank killed");
}
