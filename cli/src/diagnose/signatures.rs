//! Effect signatures with the base knobs projected out: the linear model of the features
//! around the calibrated baseline, residual = knob changes + one effect's signature at its
//! strength + noise, whitened by the noise covariance (docs/diagnosis.md, "Signatures").
//!
//! What the knobs can reproduce cannot identify an effect (Plumlee 2017; a parity space in
//! fault isolation): the fit of the knob changes is solved in closed form for every strength,
//! so an effect is scored only on the part of the residual the knobs cannot explain. The
//! knob changes carry a Gaussian prior (`KNOB_PRIOR` in the unit box) so that the linear
//! model is not asked for steps it was not measured for.

use nalgebra::{DMatrix, DVector};

/// One standard deviation of the knob changes' prior, in each knob's unit box (a factor of
/// about 1.7 on a modulus): a calibrated baseline is near, and the Jacobian is linear only
/// that far.
pub const KNOB_PRIOR: f64 = 0.2;
/// Strengths tried on each effect's profile, from 0 to its largest.
pub const GRID: usize = 61;

/// An effect's signature: the change of the features at measured strengths (on the paired
/// replicas), joined by straight lines through the origin, the last segment extended to
/// `max`.
#[derive(Debug, Clone)]
pub struct Signature {
    /// Strengths where it was measured, increasing and above 0.
    pub strengths: Vec<f64>,
    /// The feature change at each of them (unwhitened).
    pub deltas: Vec<DVector<f64>>,
    /// The largest strength fitted.
    pub max: f64,
}

impl Signature {
    /// The feature change at strength `s`.
    pub fn at(&self, s: f64) -> DVector<f64> {
        let m = self.deltas[0].len();
        let (mut s0, mut d0) = (0.0, DVector::zeros(m));
        for (k, (&sk, dk)) in self.strengths.iter().zip(&self.deltas).enumerate() {
            if s <= sk || k + 1 == self.strengths.len() {
                let f = (s - s0) / (sk - s0);
                return &d0 + (dk - &d0) * f;
            }
            s0 = sk;
            d0 = dk.clone();
        }
        d0
    }

    /// The grid of strengths tried.
    pub fn grid(&self) -> Vec<f64> {
        (0..GRID)
            .map(|j| self.max * j as f64 / (GRID - 1) as f64)
            .collect()
    }
}

/// The whitened problem on a set of feature rows.
pub struct Space {
    /// Whitened knob Jacobian (rows x knobs).
    a: DMatrix<f64>,
    /// (AᵀA + I / KNOB_PRIOR²)⁻¹ Aᵀ: the knob change that best explains a whitened residual.
    solve: DMatrix<f64>,
    /// The projector that leaves what the knobs cannot explain: χ²(x) = xᵀ Q x.
    q: DMatrix<f64>,
    /// The whitening (inverse Cholesky factor of the rows' covariance).
    white: DMatrix<f64>,
    /// Each effect's whitened signature on the grid.
    profiles: Vec<Vec<GridPoint>>,
    /// The grids.
    pub grids: Vec<Vec<f64>>,
}

/// One strength on an effect's profile: its whitened signature g, Q g and gᵀ Q g.
type GridPoint = (DVector<f64>, DVector<f64>, f64);

/// The best fit of one candidate: χ² with the knobs fitted, the strength, the knob change.
#[derive(Debug, Clone)]
pub struct Fit {
    /// χ² at the best strength (knob prior included).
    pub chi2: f64,
    /// Its strength (0 for the baseline).
    pub strength: f64,
    /// The knob change in the unit box.
    pub knobs: DVector<f64>,
    /// The whitened residual after the fit.
    pub residual: DVector<f64>,
}

/// The Cholesky factor's inverse of a covariance (a tiny ridge where it is singular).
pub fn whitening(cov: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = cov.nrows();
    let scale = (0..n).map(|i| cov[(i, i)]).sum::<f64>() / n.max(1) as f64;
    for ridge in [0.0, 1e-9, 1e-6, 1e-3] {
        let c = cov + DMatrix::identity(n, n) * (ridge * scale);
        if let Some(ch) = c.cholesky() {
            let l = ch.l();
            if let Some(inv) = l.try_inverse() {
                if inv.iter().all(|x| x.is_finite()) {
                    return Some(inv);
                }
            }
        }
    }
    None
}

impl Space {
    /// The problem on `rows` of the full feature vector: covariance `cov`, knob Jacobian `j`
    /// (features x knobs, per unit box), signatures `sigs`.
    pub fn new(
        rows: &[usize],
        cov: &DMatrix<f64>,
        j: &DMatrix<f64>,
        sigs: &[Signature],
    ) -> Option<Space> {
        let sub = DMatrix::from_fn(rows.len(), rows.len(), |a, b| cov[(rows[a], rows[b])]);
        let white = whitening(&sub)?;
        let js = DMatrix::from_fn(rows.len(), j.ncols(), |a, b| j[(rows[a], b)]);
        let a = &white * js;
        let p = a.ncols();
        let ata = a.transpose() * &a + DMatrix::identity(p, p) / (KNOB_PRIOR * KNOB_PRIOR);
        let inv = ata.try_inverse()?;
        let solve = &inv * a.transpose();
        let n = rows.len();
        let q = DMatrix::identity(n, n) - &a * &solve;
        let pick = |v: &DVector<f64>| DVector::from_iterator(n, rows.iter().map(|&r| v[r]));
        let mut profiles = Vec::new();
        let mut grids = Vec::new();
        for s in sigs {
            let grid = s.grid();
            let prof = grid
                .iter()
                .map(|&x| {
                    let g = &white * pick(&s.at(x));
                    let qg = &q * &g;
                    let gqg = g.dot(&qg);
                    (g, qg, gqg)
                })
                .collect();
            profiles.push(prof);
            grids.push(grid);
        }
        Some(Space {
            a,
            solve,
            q,
            white,
            profiles,
            grids,
        })
    }

    /// The whitened form of a residual on these rows (given on the full feature vector).
    pub fn whiten(&self, rows: &[usize], r: &DVector<f64>) -> DVector<f64> {
        &self.white * DVector::from_iterator(rows.len(), rows.iter().map(|&i| r[i]))
    }

    /// χ² of a whitened residual with the knobs fitted (their prior included).
    pub fn chi2(&self, b: &DVector<f64>) -> f64 {
        b.dot(&(&self.q * b))
    }

    /// The χ² profile of effect `e` over its grid for the whitened residual `b`.
    pub fn profile(&self, e: usize, b: &DVector<f64>) -> Vec<f64> {
        let qb = &self.q * b;
        let bqb = b.dot(&qb);
        self.profiles[e]
            .iter()
            .map(|(g, _, gqg)| bqb - 2.0 * g.dot(&qb) + gqg)
            .collect()
    }

    /// The fit of the baseline (`None`) or of effect `e` restricted to grid strengths of at
    /// least `from`.
    pub fn fit(&self, e: Option<usize>, b: &DVector<f64>, from: f64) -> Fit {
        let (g, strength) = match e {
            None => (DVector::zeros(b.len()), 0.0),
            Some(e) => {
                let prof = self.profile(e, b);
                let mut best = None::<(usize, f64)>;
                for (j, &c) in prof.iter().enumerate() {
                    if self.grids[e][j] + 1e-12 < from {
                        continue;
                    }
                    if best.is_none_or(|(_, bc)| c < bc) {
                        best = Some((j, c));
                    }
                }
                let j = best.map_or(0, |x| x.0);
                (self.profiles[e][j].0.clone(), self.grids[e][j])
            }
        };
        let x = b - &g;
        let knobs = &self.solve * &x;
        let residual = &x - &self.a * &knobs;
        let chi2 = self.chi2(&x);
        Fit {
            chi2,
            strength,
            knobs,
            residual,
        }
    }

    /// The non-centrality of effect `e` at grid point `j`: what its signature adds to χ²
    /// beyond the knobs, noise-free.
    pub fn strength_signal(&self, e: usize, j: usize) -> f64 {
        self.profiles[e][j].2
    }

    /// The cosine between two effects' signatures beyond the knobs (at grid points `ja`,
    /// `jb`): near 1, no test on these features tells them apart.
    pub fn cosine(&self, ea: usize, ja: usize, eb: usize, jb: usize) -> f64 {
        let (ga, _, na) = &self.profiles[ea][ja];
        let (_, qgb, nb) = &self.profiles[eb][jb];
        if *na <= 0.0 || *nb <= 0.0 {
            return 0.0;
        }
        ga.dot(qgb) / (na * nb).sqrt()
    }

    /// The share of an effect's whitened signature (at grid point `j`) that the knobs can
    /// reproduce: 1 means it is invisible beyond them.
    pub fn knob_share(&self, e: usize, j: usize) -> f64 {
        let (g, _, gqg) = &self.profiles[e][j];
        let n = g.norm_squared();
        if n > 0.0 {
            (1.0 - gqg / n).clamp(0.0, 1.0)
        } else {
            1.0
        }
    }

    /// The grid point of effect `e` nearest strength `s` (the first of two equally near).
    pub fn nearest(&self, e: usize, s: f64) -> usize {
        let g = &self.grids[e];
        (0..g.len())
            .min_by(|&a, &c| (g[a] - s).abs().total_cmp(&(g[c] - s).abs()))
            .unwrap_or(0)
    }

    /// The whitened signature of effect `e` at grid point `j`.
    pub fn signature(&self, e: usize, j: usize) -> &DVector<f64> {
        &self.profiles[e][j].0
    }

    /// Rows.
    pub fn rows(&self) -> usize {
        self.q.nrows()
    }

    /// The whitened residual of a fit's prediction on other rows (of another space on the
    /// same covariance and Jacobian): `b` whitened there, the fitted strength's signature and
    /// knob change subtracted.
    pub fn predict(&self, e: Option<usize>, b: &DVector<f64>, fit: &Fit) -> DVector<f64> {
        let g = match e {
            None => DVector::zeros(b.len()),
            Some(e) => {
                let j = self.grids[e]
                    .iter()
                    .position(|&s| (s - fit.strength).abs() <= 1e-12 * (1.0 + s.abs()))
                    .unwrap_or(0);
                self.profiles[e][j].0.clone()
            }
        };
        b - g - &self.a * &fit.knobs
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// A signature measured at 0.5 and 1 with the change `d` at 1, linear through the origin.
    pub(crate) fn sig(d: Vec<f64>) -> Signature {
        Signature {
            strengths: vec![0.5, 1.0],
            deltas: vec![
                DVector::from_vec(d.iter().map(|x| 0.5 * x).collect()),
                DVector::from_vec(d),
            ],
            max: 1.5,
        }
    }

    #[test]
    fn a_signature_is_a_line_through_the_origin_and_its_points() {
        let s = Signature {
            strengths: vec![0.5, 1.0],
            deltas: vec![DVector::from_vec(vec![1.0]), DVector::from_vec(vec![1.5])],
            max: 1.5,
        };
        assert!((s.at(0.25)[0] - 0.5).abs() < 1e-12);
        assert!((s.at(0.75)[0] - 1.25).abs() < 1e-12);
        // The last segment's slope (1 per unit) carries on past it.
        assert!((s.at(1.5)[0] - 2.0).abs() < 1e-12, "extended");
    }

    #[test]
    fn what_the_knobs_reproduce_does_not_count_for_an_effect() {
        // Three features, one knob moving the first by 100 noise widths per unit box (its
        // prior then hardly binds); an effect along the knob is invisible, one across it is
        // seen whole.
        let cov = DMatrix::identity(3, 3);
        let j = DMatrix::from_column_slice(3, 1, &[100.0, 0.0, 0.0]);
        let along = sig(vec![4.0, 0.0, 0.0]);
        let across = sig(vec![0.0, 4.0, 0.0]);
        let s = Space::new(&[0, 1, 2], &cov, &j, &[along, across]).unwrap();
        let last = GRID - 1;
        assert!(s.knob_share(0, last) > 0.99);
        assert!(s.knob_share(1, last) < 1e-12);
        // A residual of the second effect at strength 0.8 is fitted there exactly.
        let r = DVector::from_vec(vec![30.0, 3.2, 0.0]);
        let b = s.whiten(&[0, 1, 2], &r);
        let f = s.fit(Some(1), &b, 0.0);
        assert!((f.strength - 0.8).abs() < 1e-9, "{}", f.strength);
        // What is left is the knob prior's pull on the first feature: 30 x 25 / 10025.
        assert!(f.residual.norm() < 0.1, "{}", f.residual);
        // The baseline leaves the second feature unexplained.
        assert!(s.fit(None, &b, 0.0).chi2 > 10.0);
    }
}
