//! The compression test at coarse resolution: servo, ordering of the presets, confinement,
//! determinism across thread counts.

use dem_cli::genesis::{self, PackConfig, DEFAULT_SIGMA0};
use dem_cli::lab::triaxial::{self, summarise, CurvePoint, TriaxialConfig};
use dem_cli::model::Model;
use dem_cli::output::csv::triaxial_curve;
use dem_cli::specimen::Specimen;
use std::sync::OnceLock;

/// A coarse specimen (Rmin 1.2 mm, about 800 disks), packed once for every test here.
fn specimen() -> &'static Specimen {
    static SPEC: OnceLock<Specimen> = OnceLock::new();
    SPEC.get_or_init(|| pack(1.2e-3))
}

/// A finer specimen (Rmin 0.6 mm, about 3,300 disks) for the servo: in an 800-disk specimen
/// a single bond burst throws grains a twentieth of the width across, and the wall reading
/// jumps with it whatever the servo does.
fn servo_specimen() -> &'static Specimen {
    static SPEC: OnceLock<Specimen> = OnceLock::new();
    SPEC.get_or_init(|| pack(0.6e-3))
}

fn pack(rmin: f64) -> Specimen {
    {
        let m = Model::preset("sandstone-10").unwrap();
        let cfg = PackConfig {
            width: 0.0635,
            height: 0.127,
            rmin,
            rratio: 1.66,
            porosity: 0.16,
            seed: 3,
            emod: m.emod * 1e6,
            sigma0: DEFAULT_SIGMA0,
            threads: 1,
        };
        let s = genesis::pack(&cfg, |_| {}).unwrap();
        Specimen::parse(&s.to_text(), "test").unwrap()
    }
}

fn config(confining_mpa: f64, threads: usize, strain_rate: f64) -> TriaxialConfig {
    TriaxialConfig {
        confining: confining_mpa * 1e6,
        strain_rate,
        max_strain: 0.03,
        output_every: 1e-4,
        threads,
        seed: 1,
        snapshots: 0,
    }
}

fn run(material: &str, confining_mpa: f64, threads: usize) -> Vec<CurvePoint> {
    run_at(material, confining_mpa, threads, 2.0)
}

fn run_at(material: &str, confining_mpa: f64, threads: usize, rate: f64) -> Vec<CurvePoint> {
    run_on(specimen(), material, confining_mpa, threads, rate)
}

fn run_on(
    spec: &Specimen,
    material: &str,
    confining_mpa: f64,
    threads: usize,
    rate: f64,
) -> Vec<CurvePoint> {
    let m = Model::preset(material).unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        triaxial::run::<f64>(
            spec,
            &m,
            &config(confining_mpa, threads, rate),
            |_, _, _| {},
        )
    })
    .unwrap()
    .curve
}

#[test]
fn servo_holds_the_confining_stress_within_two_percent() {
    let curve = run_on(servo_specimen(), "sandstone-10", 1.0, 2, 0.5);
    assert!(curve.len() > 50);
    let peak = curve
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.q().total_cmp(&b.1.q()))
        .unwrap()
        .0;
    assert!(
        peak + 10 < curve.len(),
        "the run must go well past the peak"
    );
    // Every reading of the loading stage, through the peak and the post-peak, within 2 %.
    for p in &curve[1..] {
        let err = (p.sigma3 / 1e6 - 1.0).abs();
        assert!(
            err < 0.02,
            "sigma3 {} MPa at axial strain {}",
            p.sigma3 / 1e6,
            p.axial_strain
        );
    }
}

#[test]
fn ucs_rises_with_cement_content() {
    let ucs: Vec<f64> = ["sandstone-10", "sandstone-12", "sandstone-14"]
        .iter()
        .map(|m| summarise(&run(m, 0.0, 2)).peak_q)
        .collect();
    assert!(
        ucs[0] < ucs[1] && ucs[1] < ucs[2],
        "UCS 10/12/14 %: {ucs:?}"
    );
}

#[test]
fn peak_deviatoric_stress_rises_with_confinement() {
    let q: Vec<f64> = [0.0, 1.0, 3.0]
        .iter()
        .map(|&c| summarise(&run("sandstone-10", c, 2)).peak_q)
        .collect();
    assert!(q[0] < q[1] && q[1] < q[2], "peak q at 0/1/3 MPa: {q:?}");
}

#[test]
fn curve_is_bit_identical_for_one_and_two_threads() {
    let one = triaxial_curve("t", "triaxial", 1.0, &run("sandstone-10", 1.0, 1));
    let two = triaxial_curve("t", "triaxial", 1.0, &run("sandstone-10", 1.0, 2));
    assert_eq!(one, two);
}

#[test]
fn specimen_file_round_trips_bit_for_bit() {
    let s = specimen();
    let back = Specimen::parse(&s.to_text(), "round trip").unwrap();
    assert_eq!(&back, s);
}

/// Guards the stop rule: under confinement q starts as noise around 0, and a dip after the
/// first point once ended a 2 MPa run at zero strain ("past the peak").
#[test]
fn regression_stop_rule_ignores_noise_at_the_start_of_confined_loading() {
    let s = summarise(&run("sandstone-10", 2.0, 2));
    assert!(s.peak_q > 2e6, "peak q {} MPa", s.peak_q / 1e6);
    assert!(
        s.strain_at_peak > 1e-3,
        "strain at peak {}",
        s.strain_at_peak
    );
}
