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
    SPEC.get_or_init(|| {
        let m = Model::preset("sandstone-10").unwrap();
        let cfg = PackConfig {
            width: 0.0635,
            height: 0.127,
            rmin: 1.2e-3,
            rratio: 1.66,
            porosity: 0.16,
            seed: 3,
            emod: m.emod * 1e6,
            sigma0: DEFAULT_SIGMA0,
            threads: 1,
        };
        let s = genesis::pack(&cfg, |_| {}).unwrap();
        Specimen::parse(&s.to_text(), "test").unwrap()
    })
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
    let m = Model::preset(material).unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        triaxial::run::<f64>(
            specimen(),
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
    let curve = run_at("sandstone-10", 1.0, 2, 0.5);
    assert!(curve.len() > 20);
    let peak = curve
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.q().total_cmp(&b.1.q()))
        .unwrap()
        .0;
    let err = |p: &CurvePoint| (p.sigma3 / 1e6 - 1.0).abs();
    // Before the specimen starts to fail (q below 90 % of the peak and never yet 2 % below its
    // running maximum), every reading is within 2 %.
    let q_peak = curve[peak].q();
    let mut running = 0.0f64;
    let intact = curve[1..=peak].iter().take_while(|p| {
        running = running.max(p.q());
        p.q() < 0.9 * q_peak && p.q() > 0.98 * running
    });
    let mut checked = 0;
    for p in intact {
        checked += 1;
        assert!(
            err(p) < 0.02,
            "sigma3 {} MPa at axial strain {}",
            p.sigma3 / 1e6,
            p.axial_strain
        );
    }
    assert!(checked > 10, "only {checked} readings before failure");
    // Once bonds break in bursts, an 830-disk specimen jolts the walls: the servo holds the
    // mean within 1 % and every reading within 10 % (a known limit at coarse resolution, see
    // docs/triaxial.md; the calibrated presets' stronger bonds release more energy per burst).
    let post = &curve[1..];
    let mean = post.iter().map(err).sum::<f64>() / post.len() as f64;
    assert!(mean < 0.01, "mean deviation {mean}");
    for p in post {
        assert!(
            err(p) < 0.10,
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
