//! Reliability of the run commands, through the binary: a run or a sweep killed with SIGKILL or
//! stopped by Ctrl-C resumes to the same bytes as one never stopped; an unstable time step
//! stops with exit code 3 and writes no NaN, and a sweep value that goes unstable leaves the
//! others' curves as they are alone; the same command and seed give the same bytes on 1, 2 and
//! 4 threads; `resume` refuses what it cannot resume with exit code 2.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

mod common;
use common::bin;

/// A fresh scratch folder for one test.
fn scratch(name: &str) -> PathBuf {
    common::scratch("reliability", name)
}

/// A coarse specimen packed by the binary (seed 3) at Rmin `rmin` mm, in scratch folder `name`.
fn pack(name: &str, rmin: &str) -> PathBuf {
    let d = scratch(name);
    let p = d.join("coarse.txt");
    let out = bin()
        .args([
            "pack",
            "--rmin",
            rmin,
            "--threads",
            "1",
            "--seed",
            "3",
            "--out",
        ])
        .arg(&p)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    p
}

/// A coarse specimen (Rmin 1.2 mm, about 800 disks), packed once.
fn specimen() -> &'static Path {
    static SPEC: OnceLock<PathBuf> = OnceLock::new();
    SPEC.get_or_init(|| pack("specimen", "1.2"))
}

/// A coarser one for the sweeps (Rmin 1.5 mm, about 530 disks), packed once.
fn sweep_specimen() -> &'static Path {
    static SPEC: OnceLock<PathBuf> = OnceLock::new();
    SPEC.get_or_init(|| pack("sweep-specimen", "1.5"))
}

/// A UCS run long enough (about 16,000 steps) to be killed midway, checkpointing often.
fn ucs_args(out: &Path, threads: &str) -> Vec<String> {
    let mut a: Vec<String> = [
        "uniaxial",
        "--strain-rate",
        "0.5",
        "--max-strain",
        "0.01",
        "--snapshots",
        "3",
        "--checkpoint-every",
        "2500",
        "--threads",
        threads,
        "--specimen",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    a.push(specimen().display().to_string());
    a.push("--out".into());
    a.push(out.display().to_string());
    a
}

fn run_to_end(args: &[String]) -> std::process::Output {
    let out = bin().args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// A JSON output (summary.json, sweep.json) with the fields that record time taken (and the
/// thread count, which a determinism comparison across thread counts sets on purpose) removed.
fn json_without(bytes: &[u8], drop: &[&str]) -> String {
    String::from_utf8_lossy(bytes)
        .lines()
        .filter(|l| {
            !drop
                .iter()
                .any(|k| l.trim_start().starts_with(&format!("\"{k}\"")))
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Every output file of a run folder, by name, with its bytes.
fn outputs(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .map(|n| {
            let b = std::fs::read(dir.join(&n)).unwrap();
            (n, b)
        })
        .collect();
    v.sort();
    v
}

/// The same files with the same bytes, the JSON outputs' `drop` fields apart.
fn assert_same_run(a: &Path, b: &Path, drop: &[&str]) {
    let (oa, ob) = (outputs(a), outputs(b));
    let names = |o: &[(String, Vec<u8>)]| o.iter().map(|x| x.0.clone()).collect::<Vec<_>>();
    assert_eq!(names(&oa), names(&ob), "the folders hold different files");
    for ((n, x), (_, y)) in oa.iter().zip(&ob) {
        let same = if n.ends_with(".json") {
            json_without(x, drop) == json_without(y, drop)
        } else {
            x == y
        };
        assert!(
            same,
            "{n} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
}

/// Waits until `dir`'s checkpoint has been replaced `times` times after the first one (each
/// atomic write is a new file), or the child ends.
fn wait_for_checkpoints(child: &mut Child, dir: &Path, times: usize) {
    wait_for_file(child, &dir.join("checkpoint.bin"), times)
}

/// Waits until `file` has been replaced `times` times after its first version, or the child
/// ends.
fn wait_for_file(child: &mut Child, file: &Path, times: usize) {
    use std::os::unix::fs::MetadataExt;
    let start = Instant::now();
    let mut seen = Vec::new();
    while seen.len() <= times {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before it could be interrupted"
        );
        if let Ok(m) = std::fs::metadata(file) {
            if seen.last() != Some(&m.ino()) {
                seen.push(m.ino());
            }
        }
        assert!(start.elapsed() < Duration::from_secs(120), "no checkpoint");
        std::thread::sleep(Duration::from_millis(5));
    }
}

#[test]
fn a_run_killed_with_sigkill_resumes_to_the_same_bytes() {
    killed_run_resumes_to_the_same_bytes("sigkill", &[]);
}

#[test]
fn a_run_with_effects_killed_with_sigkill_resumes_to_the_same_bytes() {
    // Several effects at once (the Combined law), each with per-contact state to checkpoint.
    killed_run_resumes_to_the_same_bytes(
        "sigkill-effects",
        &[
            "--effect",
            "softening=2",
            "--effect",
            "rolling=0.1",
            "--effect",
            "dilation=0.2",
            "--effect",
            "strength_scatter=0.3",
        ],
    );
}

#[test]
fn a_run_with_unload_reload_cycles_killed_with_sigkill_resumes_to_the_same_bytes() {
    // The driver's cycle state (which cycle, which branch, the platens' direction) must come
    // back with the checkpoint, or a resumed run repeats or skips a cycle.
    killed_run_resumes_to_the_same_bytes(
        "sigkill-cycles",
        &[
            "--cycle",
            "0.002",
            "--cycle",
            "0.004",
            "--cycle",
            "0.006",
            "--unload-by",
            "0.001",
        ],
    );
}

fn killed_run_resumes_to_the_same_bytes(name: &str, extra: &[&str]) {
    let d = scratch(name);
    let (whole, killed) = (d.join("whole"), d.join("killed"));
    let args = |out: &Path| {
        let mut a = ucs_args(out, "2");
        a.extend(extra.iter().map(|s| s.to_string()));
        a
    };
    run_to_end(&args(&whole));
    assert!(
        !whole.join("checkpoint.bin").exists(),
        "a complete run keeps no checkpoint"
    );

    let mut child = bin()
        .args(args(&killed))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Past the second checkpoint, and some way after it, so the resume redoes lost steps.
    wait_for_checkpoints(&mut child, &killed, 2);
    std::thread::sleep(Duration::from_millis(60));
    child.kill().unwrap(); // SIGKILL
    let status = child.wait().unwrap();
    assert!(!status.success(), "the run was killed, not finished");
    assert!(
        !killed.join("summary.json").exists(),
        "killed before its end"
    );

    let out = bin().arg("resume").arg(&killed).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("resuming uniaxial"));
    assert_same_run(&whole, &killed, &["wall_seconds"]);
    if extra.contains(&"softening=2") {
        let summary = std::fs::read_to_string(killed.join("summary.json")).unwrap();
        assert!(summary.contains("\"softening\": 2.0"), "{summary}");
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// Ctrl-C once the run in `stopped` has checkpointed `checkpoints` times: exit 130, the
/// message, a checkpoint kept, outputs marked incomplete; then `resume` ends it with the bytes
/// of the same run, made in `whole`, never stopped.
fn interrupt_then_resume(args: impl Fn(&Path) -> Vec<String>, d: &Path, checkpoints: usize) {
    let (whole, stopped) = (d.join("whole"), d.join("stopped"));
    let mut child = bin()
        .args(args(&stopped))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_for_checkpoints(&mut child, &stopped, checkpoints);
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(130));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("interrupted at step"), "{err}");
    assert!(err.contains("dem-cli resume"), "{err}");
    assert!(stopped.join("checkpoint.bin").exists());
    let s = std::fs::read_to_string(stopped.join("summary.json")).unwrap();
    assert!(s.contains("\"complete\": false"), "{s}");
    assert!(stopped.join("curve.csv").exists());

    let out = bin().arg("resume").arg(&stopped).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    run_to_end(&args(&whole));
    assert_same_run(&whole, &stopped, &["wall_seconds"]);
    let s = std::fs::read_to_string(stopped.join("summary.json")).unwrap();
    assert!(s.contains("\"complete\": true"), "{s}");
}

#[test]
fn ctrl_c_checkpoints_marks_the_outputs_incomplete_and_exits_130() {
    let d = scratch("sigint");
    interrupt_then_resume(|dir| ucs_args(dir, "1"), &d, 1);
    let _ = std::fs::remove_dir_all(&d);
}

/// No NaN (nor infinity, nor JSON's null that serde writes for one) in a file.
fn assert_no_nan(path: &Path) {
    let text = std::fs::read_to_string(path).unwrap().to_lowercase();
    for bad in ["nan", "inf", "null"] {
        assert!(!text.contains(bad), "{} contains {bad}", path.display());
    }
}

#[test]
fn an_unstable_time_step_stops_with_exit_3_and_writes_no_nan() {
    let d = scratch("unstable");
    for (safety, out) in [("3", "three"), ("5", "five")] {
        let dir = d.join(out);
        let o = bin()
            .args(["uniaxial", "--dt-safety", safety, "--specimen"])
            .arg(specimen())
            .arg("--out")
            .arg(&dir)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(3), "--dt-safety {safety}: {err}");
        let line = err.lines().find(|l| l.starts_with("error")).unwrap();
        for m in [
            "unstable at step",
            "Likely cause",
            "time step",
            "Fix",
            "--dt-safety",
        ] {
            assert!(line.contains(m), "{line:?} should mention {m:?}");
        }
        assert_no_nan(&dir.join("curve.csv"));
        assert_no_nan(&dir.join("summary.json"));
        let s = std::fs::read_to_string(dir.join("summary.json")).unwrap();
        assert!(s.contains("\"complete\": false"));
        assert!(
            s.contains("unstable at step"),
            "the summary says where it ends"
        );
        assert!(!dir.join("checkpoint.bin").exists());
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn same_command_and_seed_give_the_same_bytes_on_1_2_and_4_threads() {
    let d = scratch("determinism");
    // The packing too: genesis runs the same kernel on the same threads.
    let mut specs = Vec::new();
    for t in ["1", "4"] {
        let p = d.join(format!("spec-{t}.txt"));
        let o = bin()
            .args([
                "pack",
                "--rmin",
                "1.2",
                "--seed",
                "5",
                "--threads",
                t,
                "--out",
            ])
            .arg(&p)
            .output()
            .unwrap();
        assert!(o.status.success());
        specs.push(std::fs::read(&p).unwrap());
    }
    assert!(
        specs[0] == specs[1],
        "the packing differs between 1 and 4 threads"
    );

    let args = |out: &Path, threads: &str| -> Vec<String> {
        let mut a: Vec<String> = [
            "triaxial",
            "--confining",
            "1",
            "--strain-rate",
            "2",
            "--max-strain",
            "0.006",
            "--snapshots",
            "2",
            "--threads",
            threads,
            "--specimen",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        a.push(specimen().display().to_string());
        a.push("--out".into());
        a.push(out.display().to_string());
        a
    };
    let first = d.join("t2");
    run_to_end(&args(&first, "2"));
    for (name, t) in [("t2-again", "2"), ("t1", "1"), ("t4", "4")] {
        let dir = d.join(name);
        run_to_end(&args(&dir, t));
        assert_same_run(&first, &dir, &["wall_seconds", "threads"]);
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// A TWHC run on the coarse specimen's annulus (about 250 disks): the ramp past failure, so
/// the break record and the onset are part of what must come back the same; checkpointing
/// often. With `plate`, the plate with a hole instead, briefly.
fn twhc_args(out: &Path, threads: &str, plate: bool) -> Vec<String> {
    let mut a: Vec<String> = if plate {
        vec!["twhc", "--geometry", "plate", "--max-strain", "0.004"]
    } else {
        vec!["twhc", "--pressure-rate", "50", "--pressure-max", "9"]
    }
    .into_iter()
    .map(String::from)
    .collect();
    for x in [
        "--checkpoint-every",
        "5000",
        "--threads",
        threads,
        "--specimen",
    ] {
        a.push(x.into());
    }
    a.push(specimen().display().to_string());
    a.push("--out".into());
    a.push(out.display().to_string());
    a
}

#[test]
fn a_twhc_run_killed_with_sigkill_resumes_to_the_same_bytes() {
    let d = scratch("twhc-sigkill");
    let (whole, killed) = (d.join("whole"), d.join("killed"));
    run_to_end(&twhc_args(&whole, "1", false));
    let mut child = bin()
        .args(twhc_args(&killed, "1", false))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    wait_for_checkpoints(&mut child, &killed, 3);
    std::thread::sleep(Duration::from_millis(40));
    child.kill().unwrap(); // SIGKILL
    assert!(!child.wait().unwrap().success());
    assert!(!killed.join("summary.json").exists());
    let out = bin().arg("resume").arg(&killed).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("resuming twhc"));
    assert_same_run(&whole, &killed, &["wall_seconds"]);
    let _ = std::fs::remove_dir_all(&d);
}

/// Ctrl-C on twhc: as for the compression test ([`interrupt_then_resume`]).
#[test]
fn ctrl_c_on_twhc_checkpoints_marks_the_outputs_incomplete_and_exits_130() {
    let d = scratch("twhc-sigint");
    interrupt_then_resume(|dir| twhc_args(dir, "1", false), &d, 2);
    let _ = std::fs::remove_dir_all(&d);
}

/// A twhc run forced unstable (a time step 3 x the critical one): exit 3, the message names
/// the step, the cause and the fix, and no NaN reaches its files.
#[test]
fn an_unstable_twhc_run_stops_with_exit_3_and_writes_no_nan() {
    let d = scratch("twhc-unstable");
    let dir = d.join("run");
    let mut args = twhc_args(&dir, "1", false);
    args.extend(["--dt-safety".to_string(), "3".to_string()]);
    let o = bin().args(&args).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    let line = err.lines().find(|l| l.starts_with("error")).unwrap();
    for m in ["unstable at step", "Likely cause", "Fix", "--dt-safety"] {
        assert!(line.contains(m), "{line:?} should mention {m:?}");
    }
    for f in ["curve.csv", "summary.json", "broken_bonds.csv"] {
        if dir.join(f).exists() {
            assert_no_nan(&dir.join(f));
        }
    }
    let s = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    assert!(s.contains("\"complete\": false"), "{s}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_twhc_run_gives_the_same_bytes_on_1_and_2_threads() {
    let d = scratch("twhc-threads");
    for plate in [false, true] {
        let (one, two) = (d.join(format!("t1-{plate}")), d.join(format!("t2-{plate}")));
        run_to_end(&twhc_args(&one, "1", plate));
        run_to_end(&twhc_args(&two, "2", plate));
        assert_same_run(&one, &two, &["wall_seconds", "threads"]);
    }
    let _ = std::fs::remove_dir_all(&d);
}

fn refused(args: &[&str], mentions: &[&str]) {
    let o = bin().args(args).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    let line = err.lines().find(|l| l.starts_with("error")).unwrap();
    for m in mentions {
        assert!(line.contains(m), "{line:?} should mention {m:?}");
    }
}

#[test]
fn resume_refuses_what_it_cannot_resume_with_exit_2() {
    let d = scratch("resume-bad");
    let missing = d.join("missing");
    refused(
        &["resume", missing.to_str().unwrap()],
        &["resume DIR", "missing"],
    );
    let empty = d.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    refused(&["resume", empty.to_str().unwrap()], &["no checkpoint.bin"]);
    std::fs::write(empty.join("checkpoint.bin"), b"").unwrap();
    refused(
        &["resume", empty.to_str().unwrap()],
        &["not a dem checkpoint"],
    );
    std::fs::write(empty.join("checkpoint.bin"), [0u8, 159, 146, 150, 7, 7]).unwrap();
    refused(
        &["resume", empty.to_str().unwrap()],
        &["not a dem checkpoint"],
    );

    // A real checkpoint, damaged in one byte, and one cut short.
    let run = d.join("run");
    let o = bin()
        .args([
            "uniaxial",
            "--max-strain",
            "0.002",
            "--output-every",
            "1e-4",
        ])
        .args(["--checkpoint-every", "0", "--specimen"])
        .arg(specimen())
        .arg("--out")
        .arg(&run)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .unwrap();
    assert!(o.success());
    refused(&["resume", run.to_str().unwrap()], &["complete run"]);
    let good = d.join("good");
    let mut child = bin()
        .args(ucs_args(&good, "1"))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    wait_for_checkpoints(&mut child, &good, 0);
    child.kill().unwrap();
    child.wait().unwrap();
    let bytes = std::fs::read(good.join("checkpoint.bin")).unwrap();
    let mut flipped = bytes.clone();
    let k = flipped.len() / 2;
    flipped[k] ^= 0x40;
    std::fs::write(good.join("checkpoint.bin"), &flipped).unwrap();
    refused(&["resume", good.to_str().unwrap()], &["damaged"]);
    std::fs::write(good.join("checkpoint.bin"), &bytes[..bytes.len() - 100]).unwrap();
    refused(&["resume", good.to_str().unwrap()], &["damaged"]);
    let _ = std::fs::remove_dir_all(&d);
}

/// A sweep of three bond strengths, long enough (about 9,000 steps a value) to be stopped
/// midway, each value checkpointing often.
fn sweep_args(out: &Path, threads: &str) -> Vec<String> {
    let mut a: Vec<String> = [
        "sweep",
        "--param",
        "pb_ten=3,4,5",
        "--confining",
        "1",
        "--strain-rate",
        "0.5",
        "--max-strain",
        "0.01",
        "--checkpoint-every",
        "2000",
        "--threads",
        threads,
        "--specimen",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    a.push(sweep_specimen().display().to_string());
    a.push("--out".into());
    a.push(out.display().to_string());
    a
}

/// A sweep run to its end, once: the reference the interrupted sweeps must reproduce.
fn whole_sweep() -> &'static Path {
    static WHOLE: OnceLock<PathBuf> = OnceLock::new();
    WHOLE.get_or_init(|| {
        let d = scratch("sweep-whole").join("whole");
        run_to_end(&sweep_args(&d, "2"));
        for f in ["checkpoint.bin", "checkpoint-value-0.bin"] {
            assert!(!d.join(f).exists(), "a complete sweep keeps no {f}");
        }
        d
    })
}

#[test]
fn a_sweep_killed_with_sigkill_resumes_to_the_same_bytes() {
    let d = scratch("sweep-sigkill");
    let killed = d.join("killed");
    let mut child = bin()
        .args(sweep_args(&killed, "2"))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // The first value past its second checkpoint, and some way after it.
    wait_for_file(&mut child, &killed.join("checkpoint-value-0.bin"), 2);
    std::thread::sleep(Duration::from_millis(60));
    child.kill().unwrap(); // SIGKILL
    assert!(!child.wait().unwrap().success(), "killed, not finished");
    assert!(!killed.join("sweep.json").exists(), "killed before its end");

    // A damaged value part is refused before anything runs (bad-input row R06).
    let damaged = d.join("damaged");
    std::fs::create_dir_all(&damaged).unwrap();
    for e in std::fs::read_dir(&killed).unwrap().flatten() {
        std::fs::copy(e.path(), damaged.join(e.file_name())).unwrap();
    }
    let part = damaged.join("checkpoint-value-0.bin");
    let mut bytes = std::fs::read(&part).unwrap();
    let k = bytes.len() / 2;
    bytes[k] ^= 0x40;
    std::fs::write(&part, &bytes).unwrap();
    refused(
        &["resume", damaged.to_str().unwrap()],
        &["checkpoint-value-0.bin", "damaged"],
    );
    assert!(
        !damaged.join("sweep.json").exists(),
        "refused, so no output"
    );

    let out = bin().arg("resume").arg(&killed).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("resuming sweep"));
    assert_same_run(whole_sweep(), &killed, &[]);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn ctrl_c_stops_a_sweep_with_130_and_marks_it_incomplete() {
    let d = scratch("sweep-sigint");
    let stopped = d.join("stopped");
    let mut child = bin()
        .args(sweep_args(&stopped, "1"))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_for_file(&mut child, &stopped.join("checkpoint-value-0.bin"), 1);
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(130));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("interrupted with"), "{err}");
    assert!(err.contains("dem-cli resume"), "{err}");
    assert!(stopped.join("checkpoint.bin").exists());
    let s = std::fs::read_to_string(stopped.join("sweep.json")).unwrap();
    assert!(s.contains("\"complete\": false"), "{s}");
    assert!(s.contains("\"stop_reason\": \"interrupted\""), "{s}");

    let out = bin().arg("resume").arg(&stopped).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Run on 1 thread, compared with the reference on 2: only the recorded count differs.
    assert_same_run(whole_sweep(), &stopped, &["threads"]);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_sweep_value_that_goes_unstable_keeps_the_others_and_exits_3() {
    let d = scratch("sweep-unstable");
    // emod 0.5 MPa gives wall contacts too soft to hold the disks against 1 MPa: they pass
    // through the walls during consolidation. emod 1000 is the calibrated material.
    let args = |param: &str, out: &Path| -> Vec<String> {
        let mut a: Vec<String> = ["sweep", "--param", param, "--confining", "1"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        for x in [
            "--strain-rate",
            "0.5",
            "--max-strain",
            "0.005",
            "--threads",
            "2",
        ] {
            a.push(x.into());
        }
        a.push("--specimen".into());
        a.push(sweep_specimen().display().to_string());
        a.push("--out".into());
        a.push(out.display().to_string());
        a
    };
    let mixed = d.join("mixed");
    let o = bin().args(args("emod=1000,0.5", &mixed)).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    let line = err.lines().find(|l| l.starts_with("error")).unwrap();
    // The cause named is the soft walls, not the time step: a disk escaping through a wall
    // is what a wall stiffness (2 t emod) far too low for the stress does without diverging.
    for m in [
        "emod=0.5",
        "unstable at step",
        "escaped",
        "walls too soft",
        "raise emod",
    ] {
        assert!(line.contains(m), "{line:?} should mention {m:?}");
    }
    assert!(
        !line.contains("time step ("),
        "{line:?} blames the time step"
    );
    // The unstable value recorded no curve point, so it has no property to report: empty
    // cells, not zeros that read as a measured peak of 0 MPa.
    let table = std::fs::read_to_string(mixed.join("sweep.csv")).unwrap();
    let row = table.lines().find(|l| l.starts_with("0.5,")).unwrap();
    assert_eq!(row, "0.5,,,,,,unstable", "{table}");
    for f in ["sweep.json", "sweep.csv", "curves.csv"] {
        assert_no_nan(&mixed.join(f));
    }
    let s = std::fs::read_to_string(mixed.join("sweep.json")).unwrap();
    assert!(s.contains("\"complete\": false") && s.contains("\"stop_reason\": \"unstable\""));
    assert!(!mixed.join("checkpoint.bin").exists(), "nothing to resume");
    // The stable value's curve is the one it has alone.
    let alone = d.join("alone");
    run_to_end(&args("emod=1000", &alone));
    let rows = |dir: &Path| -> Vec<String> {
        std::fs::read_to_string(dir.join("curves.csv"))
            .unwrap()
            .lines()
            .filter(|l| l.starts_with("emod=1000,"))
            .map(String::from)
            .collect()
    };
    assert!(rows(&alone).len() >= 10);
    assert_eq!(rows(&mixed), rows(&alone));
    let _ = std::fs::remove_dir_all(&d);
}
