//! The noise the features are judged against: the scatter between packings (of the model's
//! replica mean and of the campaign's specimens) and the lab's measurement noise, as one
//! covariance of all the campaign's features (docs/diagnosis.md, "The noise").
//!
//! The replicas share their packings across every model and test (common random numbers), so
//! their scatter is estimated with K - 1 degrees of freedom however many models ran. With few
//! replicas that is too few for a covariance of some twenty features, so the estimate is
//! shrunk towards a prior (measured on the presets and shipped here), as an inverse-Wishart
//! prior would: the sample counts K - 1, the prior `PRIOR_WEIGHT`.

use super::features::{self, Sampled, COUNT};
use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use serde::Serialize;

/// One 300-disk packing's standard deviation of each feature, as a fraction of
/// `max(|value|, PRIOR_SCALE)`: the prior of the packing scatter, measured on a tuning
/// campaign that no accuracy figure is scored on (none-s901: sandstone-10 shifted, Rmin
/// 2.0 mm, 16 replicas, `--noise-prior none`; docs/diagnosis-experiments.md) and scaled by
/// sqrt(300 / disks) to other sizes. The TWHC features' (the last three) were measured on
/// eight annuli of sandstone-10 at Rmin 1.4 mm, about 185 disks each (seeds 1 to 8,
/// `dem-cli twhc --rmin 1.4`: relative standard deviations 0.116, 0.50 and 1.30), scaled to
/// 300 disks: a borehole four disks across fails where its weakest bond sits, so the failure
/// features scatter far more than a compression curve's.
pub const PRIOR_REL_SD: [f64; COUNT] = [
    0.046, 0.057, 0.105, 0.30, 0.115, 0.145, 0.8, 0.19, 0.091, 0.39, 1.02,
];
/// The smallest magnitude each feature's prior scatter is taken relative to (the feature's
/// unit): the dilatancy rate and the drop can sit near zero, and scatter there is absolute.
pub const PRIOR_SCALE: [f64; COUNT] = [0.2, 0.1, 0.5, 1.0, 0.5, 0.5, 0.12, 0.5, 0.01, 1.0, 0.5];
/// The disk count the prior was measured at.
pub const PRIOR_DISKS: f64 = 300.0;
/// The prior's weight, in degrees of freedom, against the replicas' K - 1.
pub const PRIOR_WEIGHT: f64 = 6.0;
/// Draws of the measurement-noise bootstrap.
pub const MEASUREMENT_DRAWS: usize = 200;

/// Where the packing scatter came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Source {
    /// The replicas alone (shrunk towards their own diagonal).
    Replicas,
    /// The replicas shrunk towards the shipped prior.
    ReplicasAndPrior,
    /// The prior alone (one replica).
    Prior,
}

/// A feature kept in the fit: the test, the feature's index in `features::FEATURES`.
pub type Slot = (usize, usize);

/// The packing scatter of one specimen's features (covariance over the kept slots): the
/// sample covariance of `replicas` (each a vector over the slots, one per replica specimen of
/// the same model) pooled over `models`, shrunk towards the prior unless `prior` is false.
pub fn packing(
    models: &[Vec<DVector<f64>>],
    values: &DVector<f64>,
    slots: &[Slot],
    disks: &[usize],
    prior: bool,
) -> (DMatrix<f64>, Source) {
    let m = slots.len();
    let k = models.first().map_or(0, |r| r.len());
    let mut s = DMatrix::<f64>::zeros(m, m);
    let mut count = 0usize;
    if k >= 2 {
        for reps in models {
            let mean = reps.iter().fold(DVector::zeros(m), |a, x| a + x) / k as f64;
            for x in reps {
                let d = x - &mean;
                s += &d * d.transpose();
            }
            count += k - 1;
        }
        s /= count as f64;
    }
    let dof = k.saturating_sub(1) as f64;
    let p = prior_diagonal(values, slots, disks);
    if !prior {
        let diag = DMatrix::from_diagonal(&s.diagonal());
        return (
            (s * dof + diag * PRIOR_WEIGHT) / (dof + PRIOR_WEIGHT),
            Source::Replicas,
        );
    }
    if k < 2 {
        return (p, Source::Prior);
    }
    (
        (s * dof + p * PRIOR_WEIGHT) / (dof + PRIOR_WEIGHT),
        Source::ReplicasAndPrior,
    )
}

/// The prior's covariance (diagonal) at these values.
pub fn prior_diagonal(values: &DVector<f64>, slots: &[Slot], disks: &[usize]) -> DMatrix<f64> {
    let size = |i: usize| (PRIOR_DISKS / disks.get(i).copied().unwrap_or(1).max(1) as f64).sqrt();
    DMatrix::from_diagonal(&DVector::from_iterator(
        slots.len(),
        slots.iter().enumerate().map(|(r, &(i, f))| {
            let sd = PRIOR_REL_SD[f] * values[r].abs().max(PRIOR_SCALE[f]) * size(i);
            sd * sd
        }),
    ))
}

/// The measurement noise's covariance of the features: each measured curve's noise per point
/// (its roughness) added to the model's curve of that test, `MEASUREMENT_DRAWS` times, and
/// the features read again. Tests are measured apart, so the blocks between tests are zero.
pub fn measurement(
    tests: &[Sampled],
    model: &[Sampled],
    masks: &[[bool; COUNT]],
    slots: &[Slot],
    seed: u64,
) -> DMatrix<f64> {
    let m = slots.len();
    let mut out = DMatrix::<f64>::zeros(m, m);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    for (i, t) in tests.iter().enumerate() {
        let rows: Vec<usize> = (0..m).filter(|&r| slots[r].0 == i).collect();
        if rows.is_empty() {
            continue;
        }
        let (sq, sl) = features::roughness(t);
        let base = &model[i];
        let mut draws: Vec<DVector<f64>> = Vec::with_capacity(MEASUREMENT_DRAWS);
        for _ in 0..MEASUREMENT_DRAWS {
            let mut c = base.clone();
            for q in c.q.iter_mut().skip(1) {
                *q += sq * standard_normal(&mut rng);
            }
            if let (Some(l), Some(s)) = (c.lateral.as_mut(), sl) {
                for x in l.iter_mut().skip(1) {
                    *x += s * standard_normal(&mut rng);
                }
            }
            let v = features::masked(&c, &masks[i]);
            let x = DVector::from_iterator(
                rows.len(),
                rows.iter().map(|&r| v[slots[r].1].unwrap_or(f64::NAN)),
            );
            if x.iter().all(|y| y.is_finite()) {
                draws.push(x);
            }
        }
        if draws.len() < 2 {
            continue;
        }
        let n = draws.len() as f64;
        let mean = draws.iter().fold(DVector::zeros(rows.len()), |a, x| a + x) / n;
        let mut c = DMatrix::<f64>::zeros(rows.len(), rows.len());
        for x in &draws {
            let d = x - &mean;
            c += &d * d.transpose();
        }
        c /= n - 1.0;
        for (a, &ra) in rows.iter().enumerate() {
            for (b, &rb) in rows.iter().enumerate() {
                out[(ra, rb)] = c[(a, b)];
            }
        }
    }
    out
}

/// A standard normal draw, seeded and portable (Box-Muller: the `rand` crate here is built
/// without its distributions).
pub fn standard_normal(rng: &mut impl Rng) -> f64 {
    let u1: f64 = rng.random::<f64>().max(1e-300);
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pooled_replica_scatter_recovers_a_known_variance() {
        // Two features with standard deviations 1 and 3, 4 replicas, 200 models: the pooled
        // sample covariance without a prior is the truth within sampling error.
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let models: Vec<Vec<DVector<f64>>> = (0..200)
            .map(|j| {
                (0..4)
                    .map(|_| {
                        DVector::from_vec(vec![
                            j as f64 + standard_normal(&mut rng),
                            3.0 * standard_normal(&mut rng),
                        ])
                    })
                    .collect()
            })
            .collect();
        let values = DVector::from_vec(vec![1.0, 1.0]);
        let (c, src) = packing(&models, &values, &[(0, 0), (0, 1)], &[300], false);
        assert_eq!(src, Source::Replicas);
        assert!((c[(0, 0)] - 1.0).abs() < 0.15, "{c}");
        assert!((c[(1, 1)] - 9.0).abs() < 1.3, "{c}");
        // One replica: the prior alone.
        let one: Vec<Vec<DVector<f64>>> = vec![vec![DVector::from_vec(vec![1.0, 1.0])]];
        let (p, src) = packing(&one, &values, &[(0, 0), (0, 4)], &[1200], true);
        assert_eq!(src, Source::Prior);
        let want = PRIOR_REL_SD[0] * PRIOR_SCALE[0].max(1.0) * 0.5;
        assert!((p[(0, 0)].sqrt() - want).abs() < 1e-12);
    }
}
