//! The compression test at coarse resolution: servo, ordering of the presets, confinement,
//! determinism across thread counts.

mod common;

use dem_cli::lab::triaxial::{self, cycles, summarise, CurvePoint, Cycles, TriaxialConfig};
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
    common::packed(rmin, 3)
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
        cycles: Default::default(),
        loading: Default::default(),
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

/// A test of `model` at `rate` with unload-reload cycles at `at`, each backing off `by`.
fn run_cycles(
    model: &Model,
    confining_mpa: f64,
    rate: f64,
    at: &[f64],
    by: f64,
    max: f64,
) -> Vec<CurvePoint> {
    let mut c = Cycles {
        unload_by: by,
        ..Cycles::default()
    };
    c.at[..at.len()].copy_from_slice(at);
    c.count = at.len();
    let cfg = TriaxialConfig {
        max_strain: max,
        cycles: c,
        ..config(confining_mpa, 1, rate)
    };
    triaxial::run::<f64>(specimen(), model, &cfg, |_, _, _| {})
        .unwrap()
        .curve
}

/// q on the first (loading) branch at axial strain `e`, interpolated.
fn loading_q(curve: &[CurvePoint], e: f64) -> f64 {
    let k = curve.iter().position(|p| p.axial_strain >= e).unwrap();
    let (a, b) = (&curve[k - 1], &curve[k]);
    let f = (e - a.axial_strain) / (b.axial_strain - a.axial_strain);
    a.q() + f * (b.q() - a.q())
}

/// Bonds that cannot break make an elastic specimen (every contact of the packing is bonded,
/// and the bonds carry the shear that would make the contacts slip): it unloads down its
/// loading line and comes back to where it turned, so the cycle's secant modulus is the
/// loading secant modulus over the same strains, and the loop closes. Quasi-statically, that
/// is: at a reversal the local damping's force changes sign, and at 2 /s the unloading
/// modulus of 300 disks came out 19 % low, at 0.5 /s 2 % and at 0.125 /s 0.4 %
/// (docs/triaxial.md), so this test runs at 0.25 /s.
#[test]
fn an_unbreakable_specimen_unloads_down_its_loading_line() {
    let mut m = Model::preset("sandstone-10").unwrap();
    m.pb_ten = 1e3;
    m.pb_coh = 1e3;
    let curve = run_cycles(&m, 2.0, 0.25, &[0.003], 0.0015, 0.004);
    let c = cycles(&curve);
    assert_eq!(c.len(), 1, "one cycle: {c:?}");
    let c = c[0];
    let loading = (c.start_q - loading_q(&curve, c.end_axial_strain))
        / (c.start_axial_strain - c.end_axial_strain);
    let ratio = c.unloading_modulus / loading;
    assert!(
        (ratio - 1.0).abs() < 0.05,
        "unloading {} MPa against loading {} MPa over the same strains",
        c.unloading_modulus / 1e6,
        loading / 1e6
    );
    assert!(
        (c.return_q - c.start_q).abs() < 0.03 * c.start_q,
        "back at the turning strain q is {} MPa, {} MPa when it turned",
        c.return_q / 1e6,
        c.start_q / 1e6
    );
    // After the cycle the loading goes on from where it turned.
    assert!(curve.last().unwrap().axial_strain >= 0.004);
}

/// Damage is what the unloading modulus measures: past the peak, with bonds broken, the
/// specimen unloads along a softer line than before any bond broke.
#[test]
fn broken_bonds_lower_the_unloading_modulus() {
    let m = Model::preset("sandstone-10").unwrap();
    let curve = run_cycles(&m, 1.0, 0.5, &[0.002, 0.015], 0.001, 0.017);
    let s = summarise(&curve);
    let c = cycles(&curve);
    assert_eq!(c.len(), 2, "two cycles: {c:?}");
    assert!(
        c[1].start_axial_strain > s.strain_at_peak,
        "the second cycle must be past the peak"
    );
    let last = curve.last().unwrap();
    assert!(
        c[0].unloading_modulus > 0.9 * s.youngs_modulus,
        "before damage the unloading modulus {} MPa is the loading one, {} MPa",
        c[0].unloading_modulus / 1e6,
        s.youngs_modulus / 1e6
    );
    assert!(
        c[1].unloading_modulus < 0.8 * c[0].unloading_modulus,
        "past the peak ({} bonds broken) {} MPa against {} MPa before",
        last.broken_tension + last.broken_shear,
        c[1].unloading_modulus / 1e6,
        c[0].unloading_modulus / 1e6
    );
}

/// The energy check once took a fast UCS start for a blow-up: the walls' work was booked with
/// each step's starting force alone, which the consolidation servo's first fast moves turned
/// into half a joule of phantom extraction on this 300-disk specimen, so a test at 2 /s stopped
/// at step 1136 ("holds 1.416e-1 J but only 6.685e-2 J was put in") though nothing diverged
/// (at --dt-safety 0.4 it ran). With the work booked from both ends of each step it runs.
#[test]
fn regression_a_fast_ucs_start_is_not_taken_for_an_energy_blow_up() {
    let spec = common::coarse_specimen("fast-ucs", "1001");
    let out = common::scratch("fast-ucs", "run");
    common::ok(
        common::bin()
            .args(["uniaxial", "--strain-rate", "2", "--max-strain", "0.004"])
            .args(["--threads", "1", "-q", "--specimen"])
            .arg(&spec)
            .arg("--out")
            .arg(out.join("u"))
            .output()
            .unwrap(),
        "uniaxial at 2 /s",
    );
}
