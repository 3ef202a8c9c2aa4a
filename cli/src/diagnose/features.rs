//! The measured features of a curve that diagnose compares: of a compression curve the
//! modulus, Poisson's ratio, the crack-damage stress and the dilatancy after it, the peak and
//! its strain, the post-peak drop and the residual strength; of a TWHC curve the elastic
//! convergence, the failure pressure and the convergence past failure (docs/diagnosis.md,
//! "Features").
//!
//! A model curve is read at the measured strains and both are smoothed the same way before
//! the features are taken, so that a feature is one function of the curve on one grid, for
//! the lab's curve and the model's alike: a residual then compares like with like. A feature
//! the measured curve does not define (no lateral strain, no peak inside its window) is
//! missing for that test and left out of the fit, not guessed.

use crate::compare::campaign::{CurveTest, TwhcTest};
use crate::compare::interpolate;
use crate::compare::twhc::{failure_past, window, CurveOnset, FIT_WINDOW};
use crate::lab::triaxial::CurvePoint;
use crate::lab::twhc::{fit_line, FAILURE_FACTOR};
use serde::{Deserialize, Serialize};

/// Feature slots per test: a compression curve fills the first [`COMPRESSION`], a TWHC
/// curve the rest, so that one index names one feature whatever the test.
pub const COUNT: usize = 11;
/// Slots of a compression curve's features.
pub const COMPRESSION: usize = 8;

/// The features, in order: name, unit and the curve stage (`compare::STAGES` index) it
/// describes.
pub const FEATURES: [(&str, &str, usize); COUNT] = [
    ("e50", "GPa", 0),
    ("poisson", "-", 0),
    ("crack_damage_q", "MPa", 1),
    ("dilatancy_rate", "-", 1),
    ("peak_q", "MPa", 2),
    ("peak_strain", "per mille", 2),
    ("post_peak_drop", "-", 3),
    ("residual_q", "MPa", 4),
    ("elastic_convergence", "mm/MPa", 0),
    ("failure_pressure", "MPa", 2),
    ("post_failure_convergence", "mm", 3),
];

/// The post-peak drop is read this far past the peak (axial strain).
pub const DROP_STRAIN: f64 = 2e-3;
/// A measured peak counts as reached when q falls at least this fraction below it later in
/// the window; else the peak features are missing.
pub const PEAK_FALL: f64 = 0.03;
/// Half width of the moving average (points) that smooths both curves before the features
/// are read: five points cut the measurement noise on a peak by about 2.2; a sharp peak is
/// rounded too, by the same rule on the lab's curve and the model's, so it cancels in a
/// residual.
pub const SMOOTH_HALF: usize = 2;

/// One test's features; `None` where the curve does not define one.
pub type Values = [Option<f64>; COUNT];

/// A curve on the measured abscissae: for a compression test axial strain, q (Pa) and the
/// lateral strain when there is one; for a TWHC test (`twhc`) the external pressure (Pa) in
/// `strain` and the borehole convergence (m) in `q`, which the same smoothing and noise
/// treat alike.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sampled {
    /// Axial strain (the measured one's), or the pressure of a TWHC curve.
    pub strain: Vec<f64>,
    /// Deviatoric stress, Pa, or the convergence of a TWHC curve.
    pub q: Vec<f64>,
    /// Lateral strain (contraction positive).
    pub lateral: Option<Vec<f64>>,
    /// A TWHC curve: its features are read by [`extract_twhc`].
    pub twhc: bool,
}

/// The measured curve as it is.
pub fn measured(t: &CurveTest) -> Sampled {
    Sampled {
        strain: t.strain.clone(),
        q: t.q.clone(),
        lateral: t.lateral.clone(),
        twhc: false,
    }
}

/// A measured TWHC curve as it is.
pub fn measured_twhc(t: &TwhcTest) -> Sampled {
    Sampled {
        strain: t.pressure.clone(),
        q: t.convergence.clone(),
        lateral: None,
        twhc: true,
    }
}

/// A TWHC curve on the pressures it was read at (the measurement's, or for a test of the
/// next test's grid the longest replica run's own: `diagnose::lab`).
pub fn own_twhc(pressure: &[f64], convergence: &[f64]) -> Sampled {
    Sampled {
        strain: pressure.to_vec(),
        q: convergence.to_vec(),
        lateral: None,
        twhc: true,
    }
}

/// A model curve read at the measured test's strains (linear interpolation, held at the
/// ends); the lateral strain only where the measurement has one.
pub fn resample(t: &CurveTest, model: &[CurvePoint]) -> Sampled {
    let e: Vec<f64> = model.iter().map(|p| p.axial_strain).collect();
    let q: Vec<f64> = model.iter().map(|p| p.q()).collect();
    let l: Vec<f64> = model.iter().map(|p| p.lateral_strain).collect();
    Sampled {
        strain: t.strain.clone(),
        q: t.strain.iter().map(|&x| interpolate(&e, &q, x)).collect(),
        lateral: t
            .lateral
            .as_ref()
            .map(|_| t.strain.iter().map(|&x| interpolate(&e, &l, x)).collect()),
        twhc: false,
    }
}

/// A centred moving average of `SMOOTH_HALF` points each side (fewer at the ends); the first
/// point, the consolidated state, is kept as it is.
pub fn smooth(y: &[f64]) -> Vec<f64> {
    let n = y.len();
    (0..n)
        .map(|i| {
            if i == 0 {
                return y[0];
            }
            let h = SMOOTH_HALF.min(i).min(n - 1 - i);
            let s: f64 = y[i - h..=i + h].iter().sum();
            s / (2 * h + 1) as f64
        })
        .collect()
}

/// Which features a measured curve defines (the mask every model run of the test is read
/// with): the peak features need a peak inside the window, the lateral ones a lateral strain
/// and, for the crack-damage pair, a turn of the volumetric strain.
pub fn defined(c: &Sampled) -> [bool; COUNT] {
    let v = extract(c);
    let mut m = [false; COUNT];
    for (k, x) in v.iter().enumerate() {
        m[k] = x.is_some();
    }
    m
}

/// The features of a curve (smoothed first).
pub fn extract(c: &Sampled) -> Values {
    if c.twhc {
        return extract_twhc(c, false);
    }
    let mut out: Values = [None; COUNT];
    let n = c.strain.len();
    if n < 5 {
        return out;
    }
    let e = &c.strain;
    let q = smooth(&c.q);
    let ip = crate::compare::peak_index(&q);
    let (q0, qp) = (q[0], q[ip]);
    // A curve that never rises above its start (or holds a NaN) defines nothing.
    if qp.partial_cmp(&q0) != Some(std::cmp::Ordering::Greater) {
        return out;
    }
    let reached = q[ip..]
        .iter()
        .any(|&x| x < qp - PEAK_FALL * (qp - q0).max(qp.abs()));
    // The secant at half the peak (of the largest q in the window when the peak is not
    // reached: the same rule on both curves).
    let half = q0 + 0.5 * (qp - q0);
    let lat = c.lateral.as_ref().map(|l| smooth(l));
    if let Some(k) = (1..=ip).find(|&k| q[k] >= half) {
        let f = if q[k] > q[k - 1] {
            (half - q[k - 1]) / (q[k] - q[k - 1])
        } else {
            1.0
        };
        let ea = e[k - 1] + f * (e[k] - e[k - 1]) - e[0];
        if ea > 0.0 {
            out[0] = Some((half - q0) / ea / 1e9);
            if let Some(l) = &lat {
                let el = l[k - 1] + f * (l[k] - l[k - 1]) - l[0];
                out[1] = Some(-el / ea);
            }
        }
    }
    if let Some(l) = &lat {
        // Area strain, contraction positive: it rises while the specimen compacts and turns
        // where dilation takes over, the crack-damage point.
        let v: Vec<f64> = e
            .iter()
            .zip(l)
            .map(|(&a, &b)| 1.0 - (1.0 - a) * (1.0 - b))
            .collect();
        let icd = crate::compare::peak_index(&v);
        let span = v.iter().fold(0.0f64, |a, x| a.max(x.abs())).max(1e-12);
        if icd > 0 && icd + 2 < n && v[n - 1] < v[icd] - 0.05 * span {
            out[2] = Some(q[icd] / 1e6);
            out[3] = Some((v[icd] - v[n - 1]) / (e[n - 1] - e[icd]));
        }
    }
    if reached {
        out[4] = Some(qp / 1e6);
        out[5] = Some(e[ip] * 1e3);
        let at = (e[ip] + DROP_STRAIN).min(e[n - 1]);
        if at - e[ip] >= 0.5 * DROP_STRAIN {
            out[6] = Some((qp - interpolate(e, &q, at)) / qp);
        }
        let tail = (n / 10).max(1);
        out[7] = Some(q[n - tail..].iter().sum::<f64>() / tail as f64 / 1e6);
    }
    out
}

/// The features of a curve read under a measured curve's mask: the model's value where the
/// measurement defines the feature (`None` where the model's curve does not), nothing else.
pub fn masked(c: &Sampled, mask: &[bool; COUNT]) -> Values {
    let v = extract_unmasked(c);
    let mut out: Values = [None; COUNT];
    for k in 0..COUNT {
        if mask[k] {
            out[k] = v[k];
        }
    }
    out
}

/// Like [`extract`], but with the peak features read even when the curve's peak is at the
/// window's end: a model that has not yet peaked where the lab's curve has is a large
/// residual, not a missing one.
fn extract_unmasked(c: &Sampled) -> Values {
    if c.twhc {
        return extract_twhc(c, true);
    }
    let mut v = extract(c);
    if v[4].is_none() && c.strain.len() >= 5 {
        let e = &c.strain;
        let q = smooth(&c.q);
        let n = e.len();
        let ip = crate::compare::peak_index(&q);
        let qp = q[ip];
        if qp > q[0] {
            v[4] = Some(qp / 1e6);
            v[5] = Some(e[ip] * 1e3);
            let at = (e[ip] + DROP_STRAIN).min(e[n - 1]);
            v[6] = Some(if at > e[ip] {
                (qp - interpolate(e, &q, at)) / qp
            } else {
                0.0
            });
            let tail = (n / 10).max(1);
            v[7] = Some(q[n - tail..].iter().sum::<f64>() / tail as f64 / 1e6);
        }
    }
    v
}

/// The convergence past failure is read this far above the failure pressure (a share of it):
/// `dem-cli twhc` stops at 1.2 x the failure pressure, so the lab's curve reaches it.
pub const POST_FAILURE_AT: f64 = 0.15;

/// The features of a TWHC curve, smoothed like a compression curve: the elastic convergence
/// (the slope of the line fitted over compare's window of the curve's largest pressure), the
/// failure pressure (where the convergence leaves the line by the TWHC driver's factor) and
/// the convergence beyond the line at [`POST_FAILURE_AT`] above it. A curve that does not
/// fail in its window has no failure features, unless `unmasked` (a model read under a
/// measurement that failed): then the pressure of its largest convergence (its largest
/// pressure, as in compare, on a curve that closes to its end) stands for the failure
/// pressure, a residual rather than a gap.
pub fn extract_twhc(c: &Sampled, unmasked: bool) -> Values {
    let mut out: Values = [None; COUNT];
    let n = c.strain.len();
    if n < 5 {
        return out;
    }
    let p = &c.strain;
    let v = smooth(&c.q);
    let p_max = p.iter().cloned().fold(0.0, f64::max);
    // The reference of the elastic window: the pressure of the largest convergence, which is
    // the largest pressure on a curve that closes to its end; a hole whose gauge collapses
    // (the convergence falls back to zero while the pressure ramps on, to 50 MPa in a grid
    // run that never met its stop rule) is read up to its collapse.
    let top = crate::compare::peak_index(&v);
    let p_ref = p[top];
    if p_ref <= 0.0 || p_ref.is_nan() {
        return out;
    }
    let Some(o) = onset(p, &v, p_ref) else {
        return out;
    };
    // m/Pa to mm/MPa.
    out[COMPRESSION] = Some(o.slope * 1e9);
    let pf = match o.failure {
        Some(k) => p[k],
        None if unmasked => p_ref,
        None => return out,
    };
    out[COMPRESSION + 1] = Some(pf / 1e6);
    let at = (pf * (1.0 + POST_FAILURE_AT)).min(p_max);
    let beyond = interpolate(p, &v, at) - (o.intercept + o.slope * at);
    out[COMPRESSION + 2] = Some(beyond * 1e3);
    out
}

/// Times the elastic window is narrowed at most for a curve that leaves its line inside it.
const WINDOW_NARROWINGS: usize = 4;

/// compare's onset of failure, with the elastic window narrowed below a curve that leaves its
/// line inside it: one packing of a borehole four disks across can fail at a third of
/// another's pressure, before the end of the window the measurement sets, and a line fitted
/// across its failure is no elastic convergence. The window's top drops to 0.8 x the first
/// point off the line by the driver's factor (either way: a hole that collapses can read
/// less convergence), and the line is fitted again; the narrowest window whose line still
/// stands (two points or more, rising) is kept.
fn onset(p: &[f64], v: &[f64], p_ref: f64) -> Option<CurveOnset> {
    let lo = FIT_WINDOW.0 * p_ref;
    let mut hi = FIT_WINDOW.1 * p_ref;
    // The narrowest window whose line still stands (two points or more, rising).
    let mut line: Option<(f64, f64, f64)> = None;
    for _ in 0..=WINDOW_NARROWINGS {
        let pts = window(p, v, lo, hi);
        let Some((c, s)) = fit_line(&pts).filter(|l| l.1 > 0.0 && l.1.is_finite()) else {
            break;
        };
        line = Some((c, s, hi));
        let off = |x: f64, y: f64| {
            let at = c + s * x;
            at > 0.0 && (y > FAILURE_FACTOR * at || y < at / FAILURE_FACTOR)
        };
        // Off the line inside the window (past its first quarter: the bedding-in at the start
        // scatters about a line through small values).
        match pts
            .iter()
            .find(|&&(x, y)| x > lo + 0.25 * (hi - lo) && off(x, y))
        {
            Some(&(x, _)) => hi = 0.8 * x,
            None => break,
        }
    }
    let (c, s, hi) = line?;
    Some(CurveOnset {
        slope: s,
        intercept: c,
        failure: failure_past(p, v, hi, (c, s)),
    })
}

/// The measurement noise of a curve, one standard deviation per point, of q (Pa) and of the
/// lateral strain: from the second differences, whose spread is sqrt(6) times a white noise's
/// and little else on a curve sampled finely; the median absolute value keeps the stress drops
/// of bond breakage from counting as noise.
pub fn roughness(c: &Sampled) -> (f64, Option<f64>) {
    fn sd(y: &[f64]) -> f64 {
        if y.len() < 4 {
            return 0.0;
        }
        let mut d: Vec<f64> = y[1..]
            .windows(3)
            .map(|w| (w[0] - 2.0 * w[1] + w[2]).abs())
            .collect();
        d.sort_by(f64::total_cmp);
        let med = d[d.len() / 2];
        med / 0.6745 / 6f64.sqrt()
    }
    (sd(&c.q), c.lateral.as_ref().map(|l| sd(l)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A curve with known features: linear to a peak of 10 MPa at 5 per mille (E 2 GPa),
    /// lateral strain -0.25 e (Poisson 0.25) until the volumetric strain turns at 8 MPa, then
    /// -2 per unit axial strain (dilating at 1); after the peak a fall of 3 MPa per per mille to a 4 MPa plateau.
    fn curve() -> Sampled {
        let n = 241;
        let strain: Vec<f64> = (0..n).map(|i| 1.2e-2 * i as f64 / (n - 1) as f64).collect();
        let q: Vec<f64> = strain
            .iter()
            .map(|&e| {
                if e <= 5e-3 {
                    2e9 * e
                } else {
                    (10e6 - 3e9 * (e - 5e-3)).max(4e6)
                }
            })
            .collect();
        let lateral: Vec<f64> = strain
            .iter()
            .map(|&e| {
                let ecd = 4e-3;
                if e <= ecd {
                    -0.25 * e
                } else {
                    -0.25 * ecd - 2.0 * (e - ecd)
                }
            })
            .collect();
        Sampled {
            strain,
            q,
            lateral: Some(lateral),
            twhc: false,
        }
    }

    /// compare's TWHC closed form: a line of 0.03 mm/MPa, and past 6 MPa a convergence
    /// growing as 2e-17 (p - 6 MPa)^2, sampled every 0.25 MPa to 10 MPa.
    fn twhc_curve(fails: bool) -> Sampled {
        let p: Vec<f64> = (0..=40).map(|i| i as f64 * 0.25e6).collect();
        let c = p
            .iter()
            .map(|&x| {
                0.03e-9 * x
                    + if fails && x > 6e6 {
                        2e-17 * (x - 6e6).powi(2)
                    } else {
                        0.0
                    }
            })
            .collect::<Vec<_>>();
        own_twhc(&p, &c)
    }

    #[test]
    fn the_twhc_features_of_a_line_that_bends_are_its_closed_forms() {
        let v = extract(&twhc_curve(true));
        for (k, x) in v.iter().enumerate().take(COMPRESSION) {
            assert!(x.is_none(), "compression slot {k}: {x:?}");
        }
        let f = |k: usize| v[COMPRESSION + k].unwrap();
        // The fitting window (0.5 to 3 MPa) lies on the line, which smoothing keeps.
        assert!((f(0) - 0.03).abs() < 1e-9, "elastic {:?}", f(0));
        // Smoothed, the bend adds 2e-17 (2 d^2) (d = 0.25 MPa, five points) to
        // 2e-17 (p - 6e6)^2; it first exceeds 0.25 of the line's 0.03e-9 p at 7.75 MPa.
        assert!((f(1) - 7.75).abs() < 1e-9, "failure {:?}", f(1));
        // Read at 1.15 x 7.75 = 8.9125 MPa, between the points at 8.75 and 9 MPa:
        // 2e-17 ((p - 6e6)^2 + 2 d^2) there, 0.1538 and 0.1825 mm, interpolated: 0.1724 mm.
        assert!((f(2) - 0.1724).abs() < 2e-4, "post-failure {:?}", f(2));
    }

    #[test]
    fn a_twhc_curve_that_fails_inside_the_elastic_window_keeps_its_line() {
        // The same line, bending at 1.5 MPa as 1e-15 (p - 1.5e6)^2, on a window (0.5 to 3 MPa)
        // set by a largest pressure of 10 MPa: the window narrows below the bend.
        let p: Vec<f64> = (0..=40).map(|i| i as f64 * 0.25e6).collect();
        let c: Vec<f64> = p
            .iter()
            .map(|&x| {
                0.03e-9 * x
                    + if x > 1.5e6 {
                        1e-15 * (x - 1.5e6).powi(2)
                    } else {
                        0.0
                    }
            })
            .collect();
        let v = extract(&own_twhc(&p, &c));
        assert!((v[COMPRESSION].unwrap() - 0.03).abs() < 1e-9, "{v:?}");
        let pf = v[COMPRESSION + 1].unwrap();
        assert!((1.25..=1.75).contains(&pf), "failure {pf}");
    }

    #[test]
    fn a_twhc_curve_that_does_not_fail_has_only_its_elastic_convergence_unless_read_under_a_mask() {
        let c = twhc_curve(false);
        let v = extract(&c);
        assert!((v[COMPRESSION].unwrap() - 0.03).abs() < 1e-9);
        assert!(v[COMPRESSION + 1].is_none() && v[COMPRESSION + 2].is_none());
        // Under a measurement that failed, the largest pressure stands for the failure
        // pressure (compare's rule) and nothing lies beyond the line.
        let m = masked(&c, &[true; COUNT]);
        assert_eq!(m[COMPRESSION + 1], Some(10.0));
        assert!(m[COMPRESSION + 2].unwrap().abs() < 1e-9);
        assert!(m[..COMPRESSION].iter().all(|x| x.is_none()));
    }

    #[test]
    fn the_features_of_a_piecewise_linear_curve_are_its_closed_forms() {
        let v = extract(&curve());
        let f = |k: usize| v[k].unwrap();
        assert!((f(0) - 2.0).abs() < 0.01, "E50 {:?}", v[0]);
        assert!((f(1) - 0.25).abs() < 0.005, "nu {:?}", v[1]);
        // The volumetric strain turns where its rate e + l (small strains) changes sign:
        // at 4 per mille, where q is 8 MPa.
        assert!((f(2) - 8.0).abs() < 0.15, "cd {:?}", v[2]);
        // After it the area strain falls at 2 - 1 per unit axial strain, less the
        // second-order terms of 1 - (1 - e)(1 - l) (about 3 % at these strains).
        assert!((f(3) - 1.0).abs() < 0.05, "dilatancy {:?}", v[3]);
        // Smoothing rounds the sharp peak to the mean of its five points (spacing 5e-5:
        // 9.8, 9.9, 10, 9.85, 9.7 MPa): the same rule on the model's curve, so it cancels in
        // a residual.
        assert!((f(4) - 9.85).abs() < 1e-6, "peak {:?}", v[4]);
        assert!((f(5) - 5.0).abs() < 0.1, "peak strain {:?}", v[5]);
        // 2 per mille past the peak q has fallen 3 MPa per per mille to the 4 MPa plateau.
        // (Both ends of the drop are smoothed: 1 - 4/10 within a few per cent.)
        assert!((f(6) - 0.6).abs() < 0.03, "drop {:?}", v[6]);
        assert!((f(7) - 4.0).abs() < 0.01, "residual {:?}", v[7]);
    }

    #[test]
    fn a_curve_that_has_not_peaked_has_no_peak_features_and_no_lateral_ones_without_lateral() {
        let mut c = curve();
        let keep = c.strain.iter().filter(|&&e| e <= 4.5e-3).count();
        c.strain.truncate(keep);
        c.q.truncate(keep);
        c.lateral = None;
        let v = extract(&c);
        assert!(v[0].is_some());
        for (k, x) in v.iter().enumerate().skip(1) {
            assert!(x.is_none(), "feature {k}: {x:?}");
        }
        // Under a mask that asks for the peak, a model curve that has not peaked gives its
        // largest q, a residual rather than a gap.
        let mut mask = [false; COUNT];
        mask[4] = true;
        assert!(masked(&c, &mask)[4].unwrap() > 8.0);
    }

    #[test]
    fn the_roughness_of_a_smooth_curve_plus_white_noise_is_the_noise() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut c = curve();
        let sigma = 0.1e6;
        for q in c.q.iter_mut().skip(1) {
            // Box-Muller from two uniforms.
            let (u1, u2): (f64, f64) = (rng.random::<f64>().max(1e-12), rng.random());
            *q += sigma * (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
        }
        let (sq, _) = roughness(&c);
        assert!((sq / sigma - 1.0).abs() < 0.2, "{sq}");
    }
}
