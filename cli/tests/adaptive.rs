//! The adaptive loading (`--loading adaptive`): the same peak and modulus as the fixed
//! quasi-static rate in fewer steps, curve points still `output_every` of strain apart, the
//! same bits on any thread count and across a checkpoint, and its refusals.
//!
//! Why the tolerances are what they are: before the first bond breaks the specimen is elastic
//! and its response does not depend on the speed (at a steady speed no grain accelerates, and
//! the mechanical ratio stays below 1e-3, so inertia is under 0.1 % of the contact forces);
//! from the onset of breakage on both runs go at the same quasi-static rate. What is left is
//! the sensitivity of a small bonded specimen to any perturbation once cracks run, a few
//! tenths of a percent of the peak in the paired coarse checks of docs/triaxial.md.

mod common;

use dem_cli::checkpoint;
use dem_cli::lab::triaxial::{
    self, summarise, Controls, DriverState, Loading, Test, TriaxialConfig, TriaxialResult,
};
use dem_cli::model::Model;
use dem_cli::specimen::Specimen;
use std::path::PathBuf;
use std::process::Command;
use std::sync::OnceLock;

/// A coarse specimen (Rmin 2.0 mm, about 300 disks), packed once.
fn specimen() -> &'static Specimen {
    static SPEC: OnceLock<Specimen> = OnceLock::new();
    SPEC.get_or_init(|| common::packed(2.0e-3, 2))
}

/// A 1 MPa test of sandstone-10 to just past the peak, at quasi-static rate `rate`.
fn config(loading: Loading, rate: f64) -> TriaxialConfig {
    TriaxialConfig {
        confining: 1e6,
        strain_rate: rate,
        max_strain: 0.03,
        output_every: 1e-4,
        threads: 1,
        seed: 1,
        snapshots: 0,
        cycles: Default::default(),
        loading,
    }
}

fn controls() -> Controls {
    Controls {
        stop_at_peak: true,
        ..Controls::default()
    }
}

fn run(loading: Loading, rate: f64) -> TriaxialResult {
    let m = Model::preset("sandstone-10").unwrap();
    triaxial::run_controlled::<f64>(
        specimen(),
        &m,
        &config(loading, rate),
        controls(),
        |_, _, _| {},
    )
    .unwrap()
}

#[test]
fn adaptive_loading_gives_the_fixed_peak_and_modulus_in_fewer_steps() {
    let rate = 0.25;
    let fixed = run(Loading::Fixed, rate);
    let adaptive = run(Loading::Adaptive, rate);
    let (f, a) = (summarise(&fixed.curve), summarise(&adaptive.curve));
    let dq = a.peak_q / f.peak_q - 1.0;
    let de = a.youngs_modulus / f.youngs_modulus - 1.0;
    assert!(
        dq.abs() < 0.02,
        "peak q {} MPa adaptive against {} MPa fixed ({:+.2} %)",
        a.peak_q / 1e6,
        f.peak_q / 1e6,
        100.0 * dq
    );
    assert!(
        de.abs() < 0.01,
        "E {} MPa adaptive against {} MPa fixed ({:+.2} %)",
        a.youngs_modulus / 1e6,
        f.youngs_modulus / 1e6,
        100.0 * de
    );
    let (sa, sf) = (
        adaptive.steps - adaptive.consolidation_steps,
        fixed.steps - fixed.consolidation_steps,
    );
    assert!(sa < sf, "loading steps: adaptive {sa}, fixed {sf}");
    // The speed varies, the points do not: point k of either run closes the window that ends
    // k x output_every of platen travel in, and is the mean strain over it, so the two differ
    // by at most half a window (when the speed changes within it) and not at all at a steady
    // speed.
    for (pa, pf) in adaptive.curve.iter().zip(&fixed.curve) {
        assert!(
            (pa.axial_strain - pf.axial_strain).abs() <= 0.5e-4,
            "adaptive point at {}, fixed at {}",
            pa.axial_strain,
            pf.axial_strain
        );
    }
}

#[test]
fn an_adaptive_run_resumed_from_its_state_gives_the_same_bits() {
    let m = Model::preset("sandstone-10").unwrap();
    let cfg = config(Loading::Adaptive, 0.25);
    let whole = run(Loading::Adaptive, 0.25);
    let mut t = Test::<f64>::new(specimen(), &m, &cfg, controls()).unwrap();
    let mut events = |_| {};
    // Stop where the factor is changing (the start ramp is over, the cap not yet reached), so
    // the state carries a factor, a target and a fraction of a point's travel.
    while t.steps() < whole.consolidation_steps + 3_000 {
        t.tick(&mut events).unwrap();
    }
    let world = checkpoint::world_bytes(t.world()).unwrap();
    let bytes = checkpoint::seal(t.state()).unwrap();
    drop(t);
    let st: DriverState = checkpoint::unseal(&bytes, "test").unwrap();
    let mut r = Test::<f64>::resume(specimen(), &m, &cfg, controls(), &world, st).unwrap();
    while !r.done() {
        r.tick(&mut events).unwrap();
    }
    let resumed = r.result();
    assert_eq!(resumed.steps, whole.steps);
    assert_eq!(resumed.curve.len(), whole.curve.len());
    for (a, b) in resumed.curve.iter().zip(&whole.curve) {
        assert_eq!(a.axial_strain.to_bits(), b.axial_strain.to_bits());
        assert_eq!(a.sigma1.to_bits(), b.sigma1.to_bits());
        assert_eq!(a.lateral_strain.to_bits(), b.lateral_strain.to_bits());
    }
}

#[test]
fn a_checkpoint_of_the_previous_format_is_refused_by_its_format() {
    let m = Model::preset("sandstone-10").unwrap();
    let t = Test::<f64>::new(specimen(), &m, &config(Loading::Adaptive, 0.25), controls()).unwrap();
    let mut bytes = checkpoint::seal(t.state()).unwrap();
    let old = checkpoint::FORMAT - 1;
    bytes[8..12].copy_from_slice(&old.to_le_bytes());
    let e = checkpoint::unseal::<DriverState>(&bytes, "old.bin")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains(&format!("checkpoint format {old}"))
            && e.contains(&format!("reads format {}", checkpoint::FORMAT)),
        "{e}"
    );
}

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_dem-cli"))
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dem-adaptive-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn an_adaptive_cli_run_gives_the_same_bytes_on_1_and_2_threads() {
    // Above the kernel's 2,048 disks, so the 2-thread run really takes its rayon passes.
    let d = scratch("threads");
    let spec = d.join("spec.txt");
    let o = bin()
        .args([
            "pack",
            "--rmin",
            "0.75",
            "--seed",
            "4",
            "--threads",
            "2",
            "--out",
        ])
        .arg(&spec)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let run = |t: &str| {
        let out = d.join(format!("t{t}"));
        let o = bin()
            .args([
                "uniaxial",
                "--loading",
                "adaptive",
                "--max-strain",
                "0.0016",
            ])
            .args(["--threads", t, "--specimen"])
            .arg(&spec)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        out
    };
    let (one, two) = (run("1"), run("2"));
    assert_eq!(
        std::fs::read(one.join("curve.csv")).unwrap(),
        std::fs::read(two.join("curve.csv")).unwrap()
    );
    let summary = |p: &PathBuf| -> String {
        std::fs::read_to_string(p.join("summary.json"))
            .unwrap()
            .lines()
            .filter(|l| !l.contains("\"wall_seconds\"") && !l.contains("\"threads\""))
            .collect()
    };
    assert_eq!(summary(&one), summary(&two));
    assert!(summary(&one).contains("\"loading\": \"adaptive\""));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_rate_given_is_a_fixed_rate_and_adaptive_beside_it_is_refused() {
    let d = scratch("refused");
    for (args, mentions) in [
        (
            vec!["uniaxial", "--strain-rate", "0.5", "--loading", "adaptive"],
            "a rate given is a fixed rate",
        ),
        (
            vec!["uniaxial", "--loading", "adaptive", "--cycle", "0.002"],
            "with --cycle",
        ),
        (
            vec!["uniaxial", "--loading", "fast"],
            "possible values: fixed, adaptive",
        ),
    ] {
        let out = d.join("never");
        let o = bin()
            .args(&args)
            .args(["--rmin", "2.0", "--out"])
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(mentions), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?} made its output folder");
    }
    // A fixed run's summary has no `loading` field: its bytes are those of before the choice.
    let out = d.join("fixed");
    let o = bin()
        .args([
            "uniaxial",
            "--strain-rate",
            "2",
            "--max-strain",
            "0.002",
            "--rmin",
            "2.0",
        ])
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(!s.contains("\"loading\""), "{s}");
    assert!(s.contains("\"strain_rate_per_s\": 2.0"), "{s}");
    let _ = std::fs::remove_dir_all(&d);
}
