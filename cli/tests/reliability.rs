//! Reliability of the run commands, through the binary: a run killed with SIGKILL or stopped by
//! Ctrl-C resumes to the same bytes as a run never stopped; an unstable time step stops with
//! exit code 3 and writes no NaN; the same command and seed give the same bytes on 1, 2 and 4
//! threads; `resume` refuses what it cannot resume with exit code 2.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_dem-cli"))
}

/// A fresh scratch folder for one test.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dem-reliability-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A coarse specimen (Rmin 1.2 mm, about 800 disks), packed once by the binary.
fn specimen() -> &'static Path {
    static SPEC: OnceLock<PathBuf> = OnceLock::new();
    SPEC.get_or_init(|| {
        let d = scratch("specimen");
        let p = d.join("coarse.txt");
        let out = bin()
            .args([
                "pack",
                "--rmin",
                "1.2",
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
    })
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

/// summary.json with the fields that record time taken (and the thread count, which a
/// determinism comparison across thread counts sets on purpose) removed.
fn summary_without(dir: &Path, drop: &[&str]) -> String {
    let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    text.lines()
        .filter(|l| {
            !drop
                .iter()
                .any(|k| l.trim_start().starts_with(&format!("\"{k}\"")))
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Every output file of a run folder except summary.json, by name, with its bytes.
fn outputs(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n != "summary.json")
        .map(|n| {
            let b = std::fs::read(dir.join(&n)).unwrap();
            (n, b)
        })
        .collect();
    v.sort();
    v
}

fn assert_same_run(a: &Path, b: &Path, drop: &[&str]) {
    let (oa, ob) = (outputs(a), outputs(b));
    let names = |o: &[(String, Vec<u8>)]| o.iter().map(|x| x.0.clone()).collect::<Vec<_>>();
    assert_eq!(names(&oa), names(&ob), "the folders hold different files");
    for ((n, x), (_, y)) in oa.iter().zip(&ob) {
        assert!(
            x == y,
            "{n} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
    assert_eq!(summary_without(a, drop), summary_without(b, drop));
}

/// Waits until `dir`'s checkpoint has been replaced `times` times after the first one (each
/// atomic write is a new file), or the child ends.
fn wait_for_checkpoints(child: &mut Child, dir: &Path, times: usize) {
    use std::os::unix::fs::MetadataExt;
    let start = Instant::now();
    let mut seen = Vec::new();
    while seen.len() <= times {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before it could be interrupted"
        );
        if let Ok(m) = std::fs::metadata(dir.join("checkpoint.bin")) {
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
    if !extra.is_empty() {
        let summary = std::fs::read_to_string(killed.join("summary.json")).unwrap();
        assert!(summary.contains("\"softening\": 2.0"), "{summary}");
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn ctrl_c_checkpoints_marks_the_outputs_incomplete_and_exits_130() {
    let d = scratch("sigint");
    let (whole, stopped) = (d.join("whole"), d.join("stopped"));
    let mut child = bin()
        .args(ucs_args(&stopped, "1"))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_for_checkpoints(&mut child, &stopped, 1);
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
    run_to_end(&ucs_args(&whole, "1"));
    assert_same_run(&whole, &stopped, &["wall_seconds"]);
    let s = std::fs::read_to_string(stopped.join("summary.json")).unwrap();
    assert!(s.contains("\"complete\": true"), "{s}");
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
