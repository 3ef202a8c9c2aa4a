//! The three decisions: `effect` (one effect, fitted), `none` (no effect beats the false-alarm
//! threshold) and `undecided` (the effects the data do not rule out), beside whether a misfit
//! remains that no registered effect explains (docs/diagnosis.md, "The decision").
//!
//! The thresholds come from a parametric bootstrap of the whitened problem itself: campaigns
//! of pure noise (no effect) give the distribution of the largest χ² drop any candidate
//! achieves by chance, and its 95th percentile is the bar for claiming one, so the designed
//! false-alarm rate is 5 % whatever the noise level, the feature count or the candidates.
//! An effect is ruled out when its best fit is worse than the best candidate's by more than
//! a 95 % likelihood-ratio interval for one parameter (χ²₁ = 3.84), as history matching rules
//! out what is implausible and keeps the rest "not ruled out yet".

use super::noise::standard_normal;
use super::signatures::{Fit, Signature, Space, GRID};
use nalgebra::{DMatrix, DVector};
use rand::SeedableRng;
use serde::Serialize;

/// The designed false-alarm rate of a `none` campaign.
pub const FALSE_ALARM: f64 = 0.05;
/// The bootstrap quantile above which the misfit left after the best candidate is called
/// unexplained (1 % of noise-only campaigns would be).
pub const UNEXPLAINED: f64 = 0.99;
/// How much worse than the best candidate's χ² a candidate may fit and stay not ruled out
/// (the 95 % point of χ² with one degree of freedom).
pub const RULED_OUT: f64 = 3.84;
/// The lowest strength, as a fraction of the effect's useful maximum, that counts as the
/// effect being present when no effect is claimed (below it the effect changes nothing a lab
/// would care about).
pub const PRESENT_FROM: f64 = 0.25;
/// Power for the detectable strength: the strength found with this probability.
pub const POWER_Z: f64 = 0.84;
/// Noise-only campaigns drawn for the thresholds.
pub const DRAWS: usize = 2000;
/// Draws per row of the predicted confusion.
pub const CONFUSION_DRAWS: usize = 200;
/// The strength of the predicted confusion's hidden effects, as a fraction of the useful
/// maximum (the middle of the accuracy campaigns' 0.25 to 1).
pub const CONFUSION_STRENGTH: f64 = 0.625;

/// What the diagnosis decides.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Decision {
    /// One effect explains the misfit beyond the knobs and the noise.
    Effect,
    /// No effect beats the false-alarm threshold.
    None,
    /// Several effects remain that the data do not tell apart.
    Undecided,
}

impl Decision {
    /// Its name in files.
    pub fn name(self) -> &'static str {
        match self {
            Decision::Effect => "effect",
            Decision::None => "none",
            Decision::Undecided => "undecided",
        }
    }
}

/// The problem on every feature: residual, covariance, Jacobian, signatures.
pub struct Problem {
    /// Measured minus baseline features (the kept slots).
    pub residual: DVector<f64>,
    /// Their noise covariance.
    pub cov: DMatrix<f64>,
    /// Knob Jacobian (slots x knobs, per unit box).
    pub jacobian: DMatrix<f64>,
    /// One signature per candidate effect.
    pub signatures: Vec<Signature>,
    /// Each effect's useful maximum.
    pub useful_max: Vec<f64>,
    /// The test of each slot.
    pub test_of: Vec<usize>,
}

/// Thresholds from noise-only campaigns.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Thresholds {
    /// χ² drop above which no-effect is ruled out.
    pub false_alarm: f64,
    /// χ² left after the best candidate above which the misfit is unexplained.
    pub unexplained: f64,
    /// Campaigns drawn.
    pub draws: usize,
}

/// One candidate effect's evidence.
#[derive(Debug, Clone, Serialize)]
pub struct Evidence {
    /// The drop of χ² its best strength gives against the baseline with its knobs refitted.
    pub chi2_drop: f64,
    /// The fitted strength.
    pub strength: f64,
    /// χ² at that strength.
    pub chi2: f64,
    /// χ² at its best strength of at least PRESENT_FROM x the useful maximum.
    pub chi2_present: f64,
    /// Whether the data rule it out.
    pub ruled_out: bool,
    /// The smallest strength found with 80 % probability by this campaign's tests and
    /// noise (None: not within the fitted range).
    pub detectable_strength: Option<f64>,
    /// The share of its signature (at the useful maximum) that the knobs reproduce.
    pub knob_share: f64,
    /// Its signature beyond the knobs at the useful maximum, in noise widths.
    pub noise_widths_at_useful_max: f64,
}

/// What the statistics decide on one residual.
#[derive(Debug, Clone)]
pub struct Verdict {
    /// The decision.
    pub decision: Decision,
    /// The effect recommended (index), with `Decision::Effect`.
    pub recommended: Option<usize>,
    /// Candidates not ruled out: `None` is no effect.
    pub not_ruled_out: Vec<Option<usize>>,
    /// The baseline's χ² with its knobs refitted.
    pub chi2_baseline: f64,
    /// The smallest χ² of any candidate, and which.
    pub chi2_best: f64,
    /// The best candidate.
    pub best: Option<usize>,
    /// Whether the misfit left after it is beyond the noise.
    pub unexplained: bool,
    /// The fits, baseline first then each effect.
    pub fits: Vec<Fit>,
    /// Per effect.
    pub evidence: Vec<Evidence>,
}

impl Problem {
    /// All rows.
    pub fn rows(&self) -> Vec<usize> {
        (0..self.residual.len()).collect()
    }

    /// The space on every row.
    pub fn space(&self) -> Option<Space> {
        Space::new(&self.rows(), &self.cov, &self.jacobian, &self.signatures)
    }

    /// The thresholds, by a seeded bootstrap of noise-only campaigns.
    pub fn thresholds(&self, space: &Space, seed: u64) -> Thresholds {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let n = space.rows();
        let mut drops = Vec::with_capacity(DRAWS);
        let mut left = Vec::with_capacity(DRAWS);
        for _ in 0..DRAWS {
            let b = DVector::from_iterator(n, (0..n).map(|_| standard_normal(&mut rng)));
            let c0 = space.chi2(&b);
            let mut best = c0;
            for e in 0..self.signatures.len() {
                let m = space
                    .profile(e, &b)
                    .into_iter()
                    .fold(f64::INFINITY, f64::min);
                best = best.min(m);
            }
            drops.push(c0 - best);
            left.push(best);
        }
        Thresholds {
            false_alarm: quantile(&mut drops, 1.0 - FALSE_ALARM),
            unexplained: quantile(&mut left, UNEXPLAINED),
            draws: DRAWS,
        }
    }

    /// The decision on a whitened residual `b`.
    pub fn decide(&self, space: &Space, b: &DVector<f64>, th: &Thresholds) -> Verdict {
        let base = space.fit(None, b, 0.0);
        let ne = self.signatures.len();
        let fits: Vec<Fit> = (0..ne).map(|e| space.fit(Some(e), b, 0.0)).collect();
        let present: Vec<Fit> = (0..ne)
            .map(|e| space.fit(Some(e), b, PRESENT_FROM * self.useful_max[e]))
            .collect();
        let (mut chi2_best, mut best) = (base.chi2, None);
        for (e, f) in fits.iter().enumerate() {
            if f.chi2 < chi2_best {
                chi2_best = f.chi2;
                best = Some(e);
            }
        }
        let largest_drop = fits
            .iter()
            .map(|f| base.chi2 - f.chi2)
            .fold(0.0f64, f64::max);
        let none_out = largest_drop > th.false_alarm;
        let power = (th.false_alarm.max(0.0).sqrt() + POWER_Z).powi(2);
        let mut evidence = Vec::with_capacity(ne);
        let mut not_ruled_out: Vec<Option<usize>> = Vec::new();
        if !none_out {
            not_ruled_out.push(None);
        }
        for e in 0..ne {
            // With an effect claimed, an effect stays if it fits about as well as the best;
            // with none claimed, if it could be there at a strength that matters.
            let chi = if none_out {
                fits[e].chi2
            } else {
                present[e].chi2
            };
            let ruled_out = chi - chi2_best > RULED_OUT;
            if !ruled_out {
                not_ruled_out.push(Some(e));
            }
            let grid = &space.grids[e];
            let detectable = (0..GRID)
                .find(|&j| space.strength_signal(e, j) >= power)
                .map(|j| grid[j]);
            let ju = space.nearest(e, self.useful_max[e]);
            evidence.push(Evidence {
                chi2_drop: base.chi2 - fits[e].chi2,
                strength: fits[e].strength,
                chi2: fits[e].chi2,
                chi2_present: present[e].chi2,
                ruled_out,
                detectable_strength: detectable,
                knob_share: space.knob_share(e, ju),
                noise_widths_at_useful_max: space.strength_signal(e, ju).max(0.0).sqrt(),
            });
        }
        let effects: Vec<usize> = not_ruled_out.iter().flatten().copied().collect();
        let (decision, recommended) = if !none_out {
            (Decision::None, None)
        } else if effects.len() == 1 {
            (Decision::Effect, Some(effects[0]))
        } else {
            (Decision::Undecided, None)
        };
        let left = match decision {
            Decision::Effect => recommended.map_or(chi2_best, |e| fits[e].chi2),
            _ => chi2_best,
        };
        let mut all = vec![base.clone()];
        all.extend(fits);
        Verdict {
            decision,
            recommended,
            not_ruled_out,
            chi2_baseline: base.chi2,
            chi2_best,
            best,
            unexplained: left > th.unexplained,
            fits: all,
            evidence,
        }
    }

    /// The decisions the campaign's own noise and signatures predict: for no effect and for
    /// each effect at CONFUSION_STRENGTH x its useful maximum, the share of noisy campaigns
    /// decided none, each effect, and undecided (rows: none then effects; columns: none,
    /// effects, undecided).
    pub fn predicted_confusion(&self, space: &Space, th: &Thresholds, seed: u64) -> Vec<Vec<f64>> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let n = space.rows();
        let ne = self.signatures.len();
        let mut out = Vec::with_capacity(ne + 1);
        for truth in std::iter::once(None).chain((0..ne).map(Some)) {
            let signal = match truth {
                None => DVector::zeros(n),
                Some(e) => {
                    let j = space.nearest(e, CONFUSION_STRENGTH * self.useful_max[e]);
                    space.signature(e, j).clone()
                }
            };
            let mut row = vec![0.0; ne + 2];
            for _ in 0..CONFUSION_DRAWS {
                let b =
                    &signal + DVector::from_iterator(n, (0..n).map(|_| standard_normal(&mut rng)));
                let v = self.decide(space, &b, th);
                let col = match (v.decision, v.recommended) {
                    (Decision::None, _) => 0,
                    (Decision::Effect, Some(e)) => e + 1,
                    _ => ne + 1,
                };
                row[col] += 1.0 / CONFUSION_DRAWS as f64;
            }
            out.push(row);
        }
        out
    }

    /// The held-out error of each candidate (the baseline, then each effect): leave one test
    /// out, fit the knob change and the strength on the others' features, and predict the
    /// one left out; the RMS over folds of its whitened residual per feature. A fold never
    /// sees the test it is scored on.
    pub fn held_out(&self) -> Vec<(f64, Vec<f64>)> {
        let tests: Vec<usize> = {
            let mut t = self.test_of.clone();
            t.sort();
            t.dedup();
            t
        };
        let ne = self.signatures.len();
        let mut folds: Vec<Vec<f64>> = vec![Vec::new(); ne + 1];
        for &k in &tests {
            let fit_rows: Vec<usize> = self
                .rows()
                .into_iter()
                .filter(|&r| self.test_of[r] != k)
                .collect();
            let out_rows: Vec<usize> = self
                .rows()
                .into_iter()
                .filter(|&r| self.test_of[r] == k)
                .collect();
            if fit_rows.is_empty() || out_rows.is_empty() {
                continue;
            }
            let (Some(sf), Some(so)) = (
                Space::new(&fit_rows, &self.cov, &self.jacobian, &self.signatures),
                Space::new(&out_rows, &self.cov, &self.jacobian, &self.signatures),
            ) else {
                continue;
            };
            let bf = sf.whiten(&fit_rows, &self.residual);
            let bo = so.whiten(&out_rows, &self.residual);
            for (c, list) in folds.iter_mut().enumerate() {
                let e = c.checked_sub(1);
                let f = sf.fit(e, &bf, 0.0);
                let r = so.predict(e, &bo, &f);
                list.push((r.norm_squared() / out_rows.len() as f64).sqrt());
            }
        }
        folds
            .into_iter()
            .map(|f| (super::curve::rms(f.iter().copied()), f))
            .collect()
    }

    /// A fit's residual per slot in noise widths (unwhitened: each feature over its own
    /// standard deviation), for saying which features carry a misfit.
    pub fn standardized(&self, e: Option<usize>, fit: &Fit) -> DVector<f64> {
        let g = match e {
            None => DVector::zeros(self.residual.len()),
            Some(e) => self.signatures[e].at(fit.strength),
        };
        let r = &self.residual - g - &self.jacobian * &fit.knobs;
        DVector::from_iterator(
            r.len(),
            r.iter()
                .enumerate()
                .map(|(i, x)| x / self.cov[(i, i)].max(1e-300).sqrt()),
        )
    }
}

/// The q-quantile of `v` (sorted in place; the nearest rank).
pub fn quantile(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    let i = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len()) - 1;
    v[i]
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    /// Eight features over two tests, two knobs and three effects with known signatures.
    fn problem(residual: Vec<f64>, sigs: Vec<Vec<f64>>) -> Problem {
        let n = residual.len();
        let mut j = DMatrix::zeros(n, 2);
        for i in 0..n {
            j[(i, 0)] = 5.0; // a strength-like knob moves everything
            j[(i, 1)] = if i % 2 == 0 { 4.0 } else { -4.0 };
        }
        Problem {
            residual: DVector::from_vec(residual),
            cov: DMatrix::identity(n, n),
            jacobian: j,
            signatures: sigs
                .into_iter()
                .map(|d| Signature {
                    strengths: vec![0.5, 1.0],
                    deltas: vec![
                        DVector::from_vec(d.iter().map(|x| 0.5 * x).collect()),
                        DVector::from_vec(d),
                    ],
                    max: 1.5,
                })
                .collect(),
            useful_max: vec![1.0; 3],
            test_of: (0..n).map(|i| i / 4).collect(),
        }
    }

    fn sigs() -> Vec<Vec<f64>> {
        vec![
            vec![0.0, 0.0, 8.0, 0.0, 0.0, 0.0, 8.0, 0.0],
            vec![0.0, 0.0, 0.0, 0.0, 8.0, 8.0, 0.0, 0.0],
            vec![8.0, 0.0, 0.0, 8.0, 0.0, 0.0, 0.0, 0.0],
        ]
    }

    fn noise(rng: &mut impl Rng, n: usize) -> Vec<f64> {
        (0..n).map(|_| standard_normal(rng)).collect()
    }

    #[test]
    fn a_linear_model_with_a_known_effect_is_decided_for_that_effect() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let truth = sigs()[1].iter().map(|x| 0.7 * x).collect::<Vec<_>>();
        let mut right = 0;
        for _ in 0..50 {
            // The truth plus a knob change the fit must project out, plus unit noise.
            let r: Vec<f64> = truth
                .iter()
                .zip(noise(&mut rng, 8))
                .enumerate()
                .map(|(i, (t, e))| t + e + 0.1 * 5.0 + if i % 2 == 0 { 0.4 } else { -0.4 })
                .collect();
            let p = problem(r, sigs());
            let s = p.space().unwrap();
            let th = p.thresholds(&s, 1);
            let v = p.decide(&s, &s.whiten(&p.rows(), &p.residual), &th);
            if v.decision == Decision::Effect && v.recommended == Some(1) {
                right += 1;
                assert!((v.evidence[1].strength - 0.7).abs() < 0.3);
            }
            assert_ne!(v.recommended, Some(0));
            assert_ne!(v.recommended, Some(2));
        }
        assert!(right >= 45, "{right}/50");
    }

    #[test]
    fn two_collinear_signatures_are_undecided() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
        let mut s = sigs();
        s[2] = s[1].iter().map(|x| 1.2 * x).collect();
        let mut undecided = 0;
        for _ in 0..30 {
            let r: Vec<f64> = s[1]
                .iter()
                .zip(noise(&mut rng, 8))
                .map(|(t, e)| 0.8 * t + e)
                .collect();
            let p = problem(r, s.clone());
            let sp = p.space().unwrap();
            let th = p.thresholds(&sp, 2);
            let v = p.decide(&sp, &sp.whiten(&p.rows(), &p.residual), &th);
            assert_ne!(v.decision, Decision::None);
            if v.decision == Decision::Undecided {
                undecided += 1;
                assert!(v.not_ruled_out.contains(&Some(1)) && v.not_ruled_out.contains(&Some(2)));
                assert!(!v.not_ruled_out.contains(&Some(0)));
            }
        }
        assert!(undecided >= 28, "{undecided}/30");
    }

    #[test]
    fn pure_noise_is_decided_none_at_about_the_designed_false_alarm_rate() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(13);
        let trials = 400;
        let mut alarms = 0;
        let p0 = problem(vec![0.0; 8], sigs());
        let sp = p0.space().unwrap();
        let th = p0.thresholds(&sp, 3);
        for _ in 0..trials {
            let b = DVector::from_vec(noise(&mut rng, 8));
            if p0.decide(&sp, &b, &th).decision != Decision::None {
                alarms += 1;
            }
        }
        // 5 % of 400 is 20; a binomial 95 % range is about 11 to 29.
        assert!((10..=30).contains(&alarms), "{alarms}/{trials}");
    }

    #[test]
    fn held_out_errors_never_see_the_test_left_out() {
        // A residual only on test 1's features: the baseline's folds predict it from test 0,
        // which carries nothing, so its held-out error is large; an effect whose signature
        // lives on both tests learns it from test 0 only if test 0 shows it.
        let mut r = vec![0.0; 8];
        r[4] = 6.0;
        r[5] = 6.0;
        let p = problem(r, sigs());
        let h = p.held_out();
        assert_eq!(h[0].1.len(), 2);
        // Effect 1 (features 4 and 5, both on test 1) cannot be fitted from test 0 alone.
        assert!((h[2].0 - h[0].0).abs() < 0.5 * h[0].0, "{h:?}");
        assert!(h[0].1[1] > 3.0, "{h:?}");
    }
}
