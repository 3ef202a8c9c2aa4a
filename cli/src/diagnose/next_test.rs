//! The test that decides: when a diagnosis cannot tell its candidates apart, or could not have
//! seen an effect at a strength that matters, the one further lab test (from a grid of kinds,
//! confining stresses and strain rates) that would separate them best given the noise
//! (docs/diagnosis.md, "The next test").
//!
//! A grid test's features are predicted by model runs at the calibrated baseline on the same
//! replicas: the baseline, each knob probe and each candidate effect at its strength. Joined to
//! the campaign's problem as new rows (their noise independent of the campaign's: the lab
//! tests new specimens), they give every ordered pair of candidates a noise-free chi-square
//! gap: the misfit left when the features effect `a` would make are fitted by `b` with the
//! knobs free. A gap becomes a chance of telling the pair apart by the decision's own margins
//! (the false-alarm bar against no effect, the ruled-out margin against another effect), and
//! the test with the largest mean chance over the pairs is the one asked for.

use super::decision::{Decision, Problem, Verdict, CONFUSION_STRENGTH, PRESENT_FROM, RULED_OUT};
use super::signatures::Signature;
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};

/// The lab tests a next test can be.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TestKind {
    /// Unconfined compression.
    Uniaxial,
    /// Compression under a confining stress.
    Triaxial,
    /// A thick-walled hollow cylinder under a rising external pressure (the model's default
    /// pressure rate; strain rates do not apply).
    Twhc,
}

impl TestKind {
    /// The campaign file's `kind`.
    pub fn name(self) -> &'static str {
        match self {
            TestKind::Uniaxial => "uniaxial",
            TestKind::Triaxial => "triaxial",
            TestKind::Twhc => "twhc",
        }
    }
}

/// One test of the grid.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GridTest {
    /// Its kind.
    pub kind: TestKind,
    /// Confining stress, Pa (0 for uniaxial).
    pub confining: f64,
    /// Axial strain rate, 1/s.
    pub strain_rate: f64,
    /// The rate as a multiple of the lab's (the campaign's slowest test's).
    pub rate_factor: f64,
}

impl GridTest {
    /// A campaign test name for it (`triaxial-8MPa`, `uniaxial-rate2`).
    pub fn name(&self) -> String {
        let base = match self.kind {
            TestKind::Uniaxial => "uniaxial".to_string(),
            TestKind::Triaxial => format!("triaxial-{}MPa", self.confining / 1e6),
            TestKind::Twhc => return "twhc".to_string(),
        };
        if self.rate_factor == 1.0 {
            base
        } else {
            format!("{base}-rate{}", self.strain_rate)
        }
    }

    /// It in words a lab engineer acts on.
    pub fn words(&self) -> String {
        let what = match self.kind {
            TestKind::Uniaxial => "a uniaxial test".to_string(),
            TestKind::Triaxial => {
                format!("a triaxial test at {} MPa confining", self.confining / 1e6)
            }
            TestKind::Twhc => {
                return "a TWHC test (borehole convergence under a rising external pressure)"
                    .to_string()
            }
        };
        if self.rate_factor == 1.0 {
            format!("{what} at the lab's rate")
        } else {
            format!(
                "{what} at {} x the lab's rate ({} /s in the model)",
                self.rate_factor, self.strain_rate
            )
        }
    }
}

/// The grid: kinds, confining stresses (Pa) of the triaxial ones, rate factors.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// Kinds.
    pub kinds: Vec<TestKind>,
    /// Confining stresses of the triaxial tests, Pa.
    pub confining: Vec<f64>,
    /// Strain rates as multiples of the lab's.
    pub rate_factors: Vec<f64>,
}

/// The grid's tests that the campaign does not already have (`existing`: kind, confining Pa,
/// rate 1/s), at `lab_rate` 1/s times each factor, in the grid's order; a TWHC test once
/// (confining 0, strain rate 0: it is loaded by its pressure rate).
pub fn tests(g: &Grid, existing: &[(TestKind, f64, f64)], lab_rate: f64) -> Vec<GridTest> {
    let same = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-30);
    let mut out = Vec::new();
    for &kind in &g.kinds {
        let confining: &[f64] = match kind {
            TestKind::Uniaxial | TestKind::Twhc => &[0.0],
            TestKind::Triaxial => &g.confining,
        };
        let factors: &[f64] = match kind {
            TestKind::Twhc => &[1.0],
            _ => &g.rate_factors,
        };
        for &c in confining {
            for &f in factors {
                let t = GridTest {
                    kind,
                    confining: c,
                    strain_rate: if kind == TestKind::Twhc {
                        0.0
                    } else {
                        lab_rate * f
                    },
                    rate_factor: f,
                };
                let known = existing
                    .iter()
                    .any(|&(k, ec, er)| k == kind && same(ec, c) && same(er, t.strain_rate));
                if !known && !out.contains(&t) {
                    out.push(t);
                }
            }
        }
    }
    out
}

/// A hypothesis the next test should tell from the others: an effect at a strength, or no
/// effect.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    /// The effect (index), `None` for no effect.
    pub effect: Option<usize>,
    /// Its strength (0 for no effect).
    pub strength: f64,
}

/// The hypotheses a next test is asked to separate, or `None` when the decision needs no
/// further test: with `undecided`, the effects not ruled out at their fitted strengths (at
/// least `PRESENT_FROM` x the useful maximum); with `none`, no effect against every effect
/// that this campaign could have missed (its detectable strength above the useful maximum)
/// or that is not ruled out, each at `CONFUSION_STRENGTH` x its useful maximum (the middle of
/// the range the accuracy campaigns draw from); with `effect`, none.
pub fn candidates(v: &Verdict, useful_max: &[f64]) -> Option<Vec<Candidate>> {
    match v.decision {
        Decision::Effect => None,
        Decision::Undecided => {
            let c: Vec<Candidate> = v
                .not_ruled_out
                .iter()
                .flatten()
                .map(|&e| Candidate {
                    effect: Some(e),
                    strength: v.evidence[e].strength.max(PRESENT_FROM * useful_max[e]),
                })
                .collect();
            (c.len() >= 2).then_some(c)
        }
        Decision::None => {
            let mut c = vec![Candidate {
                effect: None,
                strength: 0.0,
            }];
            for (e, ev) in v.evidence.iter().enumerate() {
                let missed = ev.detectable_strength.is_none_or(|s| s > useful_max[e]);
                if missed || v.not_ruled_out.contains(&Some(e)) {
                    c.push(Candidate {
                        effect: Some(e),
                        strength: CONFUSION_STRENGTH * useful_max[e],
                    });
                }
            }
            (c.len() >= 2).then_some(c)
        }
    }
}

/// A grid test's rows: its features' knob Jacobian, each effect's change of them, and their
/// noise.
pub struct Rows {
    /// The test's index (for `Problem::test_of`).
    pub test: usize,
    /// Knob Jacobian (rows x knobs, per unit box).
    pub jacobian: DMatrix<f64>,
    /// Per effect of the problem: the strength it was run at and its change of these rows
    /// (`None`: not run here, taken as no change).
    pub deltas: Vec<Option<(f64, DVector<f64>)>>,
    /// Their noise covariance.
    pub cov: DMatrix<f64>,
}

/// The campaign's problem with a grid test's rows joined: the new rows' noise independent of
/// the campaign's, their residual unknown (zero: only the signatures and the noise are used),
/// and each effect's signature there scaled linearly through the origin from the one strength
/// it was run at.
pub fn augmented(p: &Problem, rows: &Rows) -> Problem {
    let (m0, m1) = (p.residual.len(), rows.jacobian.nrows());
    let m = m0 + m1;
    let mut cov = DMatrix::zeros(m, m);
    cov.view_mut((0, 0), (m0, m0)).copy_from(&p.cov);
    cov.view_mut((m0, m0), (m1, m1)).copy_from(&rows.cov);
    let knobs = p.jacobian.ncols();
    let mut jacobian = DMatrix::zeros(m, knobs);
    jacobian
        .view_mut((0, 0), (m0, knobs))
        .copy_from(&p.jacobian);
    jacobian
        .view_mut((m0, 0), (m1, knobs))
        .copy_from(&rows.jacobian);
    let join = |a: &DVector<f64>, b: DVector<f64>| {
        DVector::from_iterator(m, a.iter().copied().chain(b.iter().copied()))
    };
    let signatures = p
        .signatures
        .iter()
        .zip(&rows.deltas)
        .map(|(s, d)| Signature {
            strengths: s.strengths.clone(),
            deltas: s
                .strengths
                .iter()
                .zip(&s.deltas)
                .map(|(&sk, dk)| {
                    let new = match d {
                        Some((run, dv)) if *run > 0.0 => dv * (sk / run),
                        _ => DVector::zeros(m1),
                    };
                    join(dk, new)
                })
                .collect(),
            max: s.max,
        })
        .collect();
    let mut test_of = p.test_of.clone();
    test_of.extend(std::iter::repeat_n(rows.test, m1));
    Problem {
        residual: join(&p.residual, DVector::zeros(m1)),
        cov,
        jacobian,
        signatures,
        useful_max: p.useful_max.clone(),
        test_of,
    }
}

/// One ordered pair's noise-free gap: data made by `truth`, fitted by `taken_for`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gap {
    /// The hypothesis that made the data.
    pub truth: Option<usize>,
    /// The one fitted to them.
    pub taken_for: Option<usize>,
    /// χ² left (noise-free, knobs fitted).
    pub chi2: f64,
    /// The chance the decision tells them apart: the gap beyond the margin that rules the
    /// other out (the false-alarm bar for no effect, `RULED_OUT` for an effect), as a normal
    /// approximation to the non-central χ² of one degree of freedom.
    pub chance: f64,
}

/// How well a problem separates its candidates.
#[derive(Debug, Clone, PartialEq)]
pub struct Separation {
    /// Every ordered pair with an effect as the truth (no effect as the truth is fitted
    /// exactly by any effect at strength 0: that pair is the false-alarm rate's, not a gap).
    pub gaps: Vec<Gap>,
}

impl Separation {
    /// The hardest pair.
    pub fn hardest(&self) -> Option<&Gap> {
        self.gaps.iter().min_by(|a, b| a.chi2.total_cmp(&b.chi2))
    }

    /// The hardest pair's gap in noise widths (its square root).
    pub fn widths(&self) -> f64 {
        self.hardest().map_or(0.0, |g| g.chi2.max(0.0).sqrt())
    }

    /// The mean chance over the pairs of telling them apart.
    pub fn chance(&self) -> f64 {
        if self.gaps.is_empty() {
            return 0.0;
        }
        self.gaps.iter().map(|g| g.chance).sum::<f64>() / self.gaps.len() as f64
    }
}

/// The standard normal distribution function (Abramowitz and Stegun 7.1.26, error below
/// 1.5e-7: plenty for a chance that is itself an approximation).
pub fn normal_cdf(x: f64) -> f64 {
    let z = x.abs() / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.327_591_1 * z);
    let poly = t
        * (0.254_829_592
            + t * (-0.284_496_736
                + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
    let erf = 1.0 - poly * (-z * z).exp();
    if x >= 0.0 {
        0.5 * (1.0 + erf)
    } else {
        0.5 * (1.0 - erf)
    }
}

/// The gaps between `cands` on problem `p`; `false_alarm` is the decision's bar against no
/// effect. `None` when the noise covariance cannot be whitened.
pub fn separation(p: &Problem, cands: &[Candidate], false_alarm: f64) -> Option<Separation> {
    let space = p.space()?;
    let rows = p.rows();
    let mut gaps = Vec::new();
    for a in cands {
        let Some(ea) = a.effect else { continue };
        let signal = space.whiten(&rows, &p.signatures[ea].at(a.strength));
        for b in cands {
            if b.effect == a.effect {
                continue;
            }
            let chi2 = space.fit(b.effect, &signal, 0.0).chi2.max(0.0);
            let margin = if b.effect.is_none() {
                false_alarm.max(0.0)
            } else {
                RULED_OUT
            };
            gaps.push(Gap {
                truth: a.effect,
                taken_for: b.effect,
                chi2,
                chance: normal_cdf(chi2.sqrt() - margin.sqrt()),
            });
        }
    }
    Some(Separation { gaps })
}

/// The grid tests ranked, the one that separates best first (by the mean chance, then by
/// the hardest pair's gap; ties keep the grid's order).
pub fn ranked(seps: &[Option<Separation>]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..seps.len()).filter(|&i| seps[i].is_some()).collect();
    let key = |i: usize| {
        let s = seps[i].as_ref().expect("filtered");
        (s.chance(), s.widths())
    };
    order.sort_by(|&a, &b| {
        let (ca, wa) = key(a);
        let (cb, wb) = key(b);
        cb.total_cmp(&ca).then(wb.total_cmp(&wa))
    });
    order
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diagnose::decision::Thresholds;
    use crate::diagnose::signatures::tests::sig;

    /// Two effects that the campaign's two features cannot tell apart (the same signature),
    /// one knob along neither.
    fn collinear() -> Problem {
        Problem {
            residual: DVector::from_vec(vec![0.0, 0.0]),
            cov: DMatrix::identity(2, 2),
            jacobian: DMatrix::from_column_slice(2, 1, &[0.0, 0.0]),
            signatures: vec![sig(vec![3.0, 0.0]), sig(vec![3.0, 0.0])],
            useful_max: vec![1.0, 1.0],
            test_of: vec![0, 0],
        }
    }

    fn rows(da: f64, db: f64, sd: f64) -> Rows {
        Rows {
            test: 1,
            jacobian: DMatrix::from_column_slice(1, 1, &[0.0]),
            deltas: vec![
                Some((1.0, DVector::from_vec(vec![da]))),
                Some((1.0, DVector::from_vec(vec![db]))),
            ],
            cov: DMatrix::from_element(1, 1, sd * sd),
        }
    }

    const BOTH: [Candidate; 2] = [
        Candidate {
            effect: Some(0),
            strength: 1.0,
        },
        Candidate {
            effect: Some(1),
            strength: 1.0,
        },
    ];

    #[test]
    fn collinear_effects_have_no_gap_until_a_test_moves_one_and_not_the_other() {
        let p = collinear();
        let today = separation(&p, &BOTH, 5.0).unwrap();
        assert!(today.widths() < 1e-9, "{}", today.widths());
        // A test where effect 0 moves its feature by d noise widths and effect 1 not at all.
        // Effect 1's data fitted by effect 0 leave min_s (3 - 3s)^2 + d^2 s^2 = 9 d^2 / (9 + d^2)
        // (the hardest pair: effect 0's data fitted by effect 1 leave all of d^2).
        let closed = |d: f64| (9.0 * d * d / (9.0 + d * d)).sqrt();
        let q = augmented(&p, &rows(4.0, 0.0, 1.0));
        let s = separation(&q, &BOTH, 5.0).unwrap();
        assert!((s.widths() - closed(4.0)).abs() < 0.02, "{}", s.widths());
        let other = s.gaps.iter().find(|g| g.truth == Some(0)).unwrap();
        assert!((other.chi2 - 16.0).abs() < 1e-6, "{other:?}");
        // A noisier test separates less: the same change is 2 widths there.
        let q2 = augmented(&p, &rows(4.0, 0.0, 2.0));
        let s2 = separation(&q2, &BOTH, 5.0).unwrap();
        assert!((s2.widths() - closed(2.0)).abs() < 0.02, "{}", s2.widths());
        assert_eq!(ranked(&[Some(s2), Some(s), Some(today)]), vec![1, 0, 2]);
    }

    #[test]
    fn what_the_knobs_can_mimic_on_the_new_test_does_not_separate() {
        // The new test's one feature moves with the knob as much as with effect 0: the knob
        // absorbs it (its prior of 0.2 unit boxes is wide for a slope of 100).
        let p = collinear();
        let mut r = rows(4.0, 0.0, 1.0);
        r.jacobian = DMatrix::from_column_slice(1, 1, &[100.0]);
        let s = separation(&augmented(&p, &r), &BOTH, 5.0).unwrap();
        // min over k of (4 - 100 k)^2 + (k / 0.2)^2 = 16 / (1 + 100^2 x 0.2^2): the knob's prior
        // is all that is left of 4 noise widths.
        let left = |gap: &Gap| gap.chi2;
        let g0 = s.gaps.iter().find(|g| g.truth == Some(0)).unwrap();
        assert!((left(g0) - 16.0 / 401.0).abs() < 1e-9, "{g0:?}");
        assert!(s.widths() < 0.2, "{}", s.widths());
    }

    #[test]
    fn a_gap_at_the_margin_is_a_coin_toss_and_the_chance_grows_with_it() {
        assert!((normal_cdf(0.0) - 0.5).abs() < 1e-7);
        assert!((normal_cdf(1.96) - 0.975).abs() < 1e-4);
        assert!((normal_cdf(-1.0) - 0.158_655).abs() < 1e-5);
        let g = |chi2: f64| normal_cdf(chi2.sqrt() - RULED_OUT.sqrt());
        assert!((g(RULED_OUT) - 0.5).abs() < 1e-7);
        assert!(g(16.0) > 0.97 && g(1.0) < 0.2);
    }

    #[test]
    fn a_grid_leaves_out_the_tests_the_campaign_has() {
        let g = Grid {
            kinds: vec![TestKind::Uniaxial, TestKind::Triaxial],
            confining: vec![2e6, 8e6],
            rate_factors: vec![1.0, 4.0],
        };
        let have = [(TestKind::Triaxial, 2e6, 0.5)];
        let t = tests(&g, &have, 0.5);
        let names: Vec<String> = t.iter().map(|x| x.name()).collect();
        assert_eq!(
            names,
            [
                "uniaxial",
                "uniaxial-rate2",
                "triaxial-2MPa-rate2",
                "triaxial-8MPa",
                "triaxial-8MPa-rate2"
            ]
        );
        // A TWHC test is one test (its pressure rate is the model's), and none once the
        // campaign has one.
        let g = Grid {
            kinds: vec![TestKind::Twhc, TestKind::Uniaxial],
            ..g
        };
        let t = tests(&g, &have, 0.5);
        assert_eq!(t[0].name(), "twhc");
        assert_eq!((t[0].confining, t[0].strain_rate), (0.0, 0.0));
        assert_eq!(t.len(), 3);
        let t = tests(&g, &[(TestKind::Twhc, 0.0, 0.0)], 0.5);
        assert!(t.iter().all(|x| x.kind != TestKind::Twhc));
    }

    #[test]
    fn only_an_undecided_or_underpowered_decision_asks_for_a_test() {
        let p = collinear();
        let space = p.space().unwrap();
        let th = Thresholds {
            false_alarm: 5.0,
            unexplained: 20.0,
            draws: 0,
        };
        // The data of effect 0 at strength 1: both effects fit them, the decision is undecided.
        let b = space.whiten(&p.rows(), &p.signatures[0].at(1.0));
        let v = p.decide(&space, &b, &th);
        assert_eq!(v.decision, Decision::Undecided);
        let c = candidates(&v, &p.useful_max).unwrap();
        assert_eq!(c.len(), 2);
        assert!(c.iter().all(|x| (x.strength - 1.0).abs() < 0.03), "{c:?}");
        // A decided effect asks for nothing.
        let mut one = p;
        one.signatures[1] = sig(vec![0.0, 3.0]);
        let s1 = one.space().unwrap();
        let b1 = s1.whiten(&one.rows(), &one.signatures[0].at(1.0));
        let v1 = one.decide(&s1, &b1, &th);
        assert_eq!(v1.decision, Decision::Effect);
        assert!(candidates(&v1, &one.useful_max).is_none());
    }
}
