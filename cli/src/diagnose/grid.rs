//! The next test's grid: the tests `--next-test-kinds`, `--next-test-confining` and
//! `--next-test-rates` span that the campaign does not already have, refused before any run
//! when a flag is out of range, and each grid test as a test without a measurement.

use crate::compare::campaign::{self, CurveTest};
use crate::diagnose::lab::{self, LabTest};
use crate::diagnose::next_test::{self, GridTest, TestKind};
use crate::error::{CliError, Result};

/// Largest confining stress of a next test, MPa (the presets' calibrated range ends near 10).
pub const MAX_NEXT_CONFINING_MPA: f64 = 100.0;
/// Largest rate factor of a next test.
pub const MAX_RATE_FACTOR: f64 = 100.0;

/// The next test's grid from the flags: the tests the campaign does not have, refused
/// before any run when a flag is out of range or nothing is left.
pub(crate) fn next_grid(
    kinds_flag: &[String],
    confining_flag: &[f64],
    rates_flag: &[f64],
    tests: &[LabTest],
    model_rate: f64,
) -> Result<Vec<GridTest>> {
    let mut kinds = Vec::new();
    for k in kinds_flag {
        let kind = match k.trim() {
            "uniaxial" => TestKind::Uniaxial,
            "triaxial" => TestKind::Triaxial,
            "twhc" => TestKind::Twhc,
            _ => {
                return Err(CliError::bad(
                    "--next-test-kinds",
                    k,
                    "uniaxial, triaxial, twhc",
                ))
            }
        };
        if !kinds.contains(&kind) {
            kinds.push(kind);
        }
    }
    for &c in confining_flag {
        if !(c.is_finite() && c > 0.0 && c <= MAX_NEXT_CONFINING_MPA) {
            return Err(CliError::bad(
                "--next-test-confining (MPa)",
                c,
                &format!("(0, {MAX_NEXT_CONFINING_MPA}] MPa, comma-separated"),
            ));
        }
    }
    let lab = tests
        .iter()
        .filter_map(LabTest::curve)
        .map(|t| t.strain_rate.unwrap_or(model_rate))
        .fold(f64::INFINITY, f64::min);
    for &f in rates_flag {
        if !(f.is_finite() && f > 0.0 && f <= MAX_RATE_FACTOR && f * lab <= 1000.0) {
            return Err(CliError::bad(
                "--next-test-rates",
                f,
                &format!(
                    "(0, {}] x the lab's rate of {lab} /s (a model rate of at most 1000 /s)",
                    MAX_RATE_FACTOR.min(1000.0 / lab)
                ),
            ));
        }
    }
    let existing: Vec<(TestKind, f64, f64)> = tests
        .iter()
        .map(|t| match t {
            LabTest::Curve(t) => {
                let k = match t.kind {
                    campaign::Kind::Uniaxial => TestKind::Uniaxial,
                    _ => TestKind::Triaxial,
                };
                (k, t.confining, t.strain_rate.unwrap_or(model_rate))
            }
            LabTest::Twhc { .. } => (TestKind::Twhc, 0.0, 0.0),
        })
        .collect();
    let grid = next_test::Grid {
        kinds,
        confining: confining_flag.iter().map(|c| c * 1e6).collect(),
        rate_factors: rates_flag.to_vec(),
    };
    let out = next_test::tests(&grid, &existing, lab);
    if out.is_empty() {
        return Err(CliError::bad(
            "--next-test-kinds / --next-test-confining / --next-test-rates",
            format!(
                "{} / {} / {}",
                kinds_flag.join(","),
                confining_flag
                    .iter()
                    .map(|c| c.to_string())
                    .collect::<Vec<_>>()
                    .join(","),
                rates_flag
                    .iter()
                    .map(|c| c.to_string())
                    .collect::<Vec<_>>()
                    .join(",")
            ),
            "a grid with at least one test the campaign does not already have (or --no-next-test)",
        ));
    }
    Ok(out)
}

/// A grid test as a test without a measurement: a compression test on the campaign's strain
/// window at its first curve's point count, q and lateral strain zero (only the model's curve
/// is read); a TWHC test on the pressures its runs reach.
pub(crate) fn grid_test(g: &GridTest, tests: &[LabTest]) -> LabTest {
    if g.kind == TestKind::Twhc {
        return lab::grid_twhc(g.name());
    }
    let tests: Vec<&CurveTest> = tests.iter().filter_map(LabTest::curve).collect();
    let last = tests
        .iter()
        .map(|t| t.strain.last().copied().unwrap_or(0.0))
        .fold(0.0, f64::max);
    let n = tests.first().map_or(0, |t| t.strain.len()).max(11);
    LabTest::Curve(CurveTest {
        name: g.name(),
        kind: match g.kind {
            TestKind::Uniaxial => campaign::Kind::Uniaxial,
            _ => campaign::Kind::Triaxial,
        },
        confining: g.confining,
        strain_rate: Some(g.strain_rate),
        strain: (0..n).map(|i| last * i as f64 / (n - 1) as f64).collect(),
        q: vec![0.0; n],
        lateral: Some(vec![0.0; n]),
        off_envelope: 0,
        origin: campaign::Origin {
            file: "(next-test grid)".into(),
            line: 0,
        },
    })
}
