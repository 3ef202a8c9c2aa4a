//! The analysis of a compression curve after the run: peak, strain at peak, secant Young's
//! modulus and Poisson's ratio at 50 % of the peak, residual stress, and the unload-reload
//! cycles read from the curve itself.

use super::CurvePoint;

/// Summary figures of a curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurveSummary {
    /// Peak q, Pa.
    pub peak_q: f64,
    /// Axial strain at peak.
    pub strain_at_peak: f64,
    /// Secant Young's modulus at 50 % of peak, Pa.
    pub youngs_modulus: f64,
    /// Poisson's ratio at the same secant point.
    pub poisson_ratio: f64,
    /// Residual q (mean of the last 10 % of the points), Pa.
    pub residual_q: f64,
}

/// Summarises a compression curve.
pub fn summarise(curve: &[CurvePoint]) -> CurveSummary {
    let mut s = CurveSummary {
        peak_q: 0.0,
        strain_at_peak: 0.0,
        youngs_modulus: 0.0,
        poisson_ratio: 0.0,
        residual_q: 0.0,
    };
    let Some((ip, peak)) = curve
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.q().total_cmp(&b.1.q()))
    else {
        return s;
    };
    s.peak_q = peak.q();
    s.strain_at_peak = peak.axial_strain;
    let q0 = curve[0].q();
    let half = q0 + 0.5 * (s.peak_q - q0);
    if let Some(k) = (1..=ip).find(|&k| curve[k].q() >= half) {
        let (a, b) = (&curve[k - 1], &curve[k]);
        let f = if b.q() > a.q() {
            (half - a.q()) / (b.q() - a.q())
        } else {
            1.0
        };
        let ea = a.axial_strain + f * (b.axial_strain - a.axial_strain) - curve[0].axial_strain;
        let el =
            a.lateral_strain + f * (b.lateral_strain - a.lateral_strain) - curve[0].lateral_strain;
        if ea > 0.0 {
            s.youngs_modulus = (half - q0) / ea;
            s.poisson_ratio = -el / ea;
        }
    }
    let tail = (curve.len() / 10).max(1);
    s.residual_q = curve[curve.len() - tail..]
        .iter()
        .map(|p| p.q())
        .sum::<f64>()
        / tail as f64;
    s
}

/// One unload-reload cycle of a curve, read from the curve itself.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleSummary {
    /// Axial strain where the unloading began.
    pub start_axial_strain: f64,
    /// q there, Pa.
    pub start_q: f64,
    /// Axial strain where the unloading ended (the branch's smallest).
    pub end_axial_strain: f64,
    /// q there, Pa.
    pub end_q: f64,
    /// Secant modulus of the unloading branch, (start q - end q) / (start - end strain), Pa.
    pub unloading_modulus: f64,
    /// q when the reloading is back at the start strain, Pa: below `start_q` by what the
    /// cycle cost (hysteresis and damage done on the way).
    pub return_q: f64,
}

/// The unload-reload cycles of a curve: each turn of the axial strain from rising to falling
/// begins one, and it ends where the reloading is back at the strain it turned at.
pub fn cycles(curve: &[CurvePoint]) -> Vec<CycleSummary> {
    let mut out = Vec::new();
    let e = |k: usize| curve[k].axial_strain;
    let mut i = 1;
    while i + 1 < curve.len() {
        if e(i + 1) < e(i) && e(i) >= e(i - 1) {
            let mut j = i;
            while j + 1 < curve.len() && e(j + 1) < e(j) {
                j += 1;
            }
            let mut k = j;
            while k + 1 < curve.len() && e(k) < e(i) {
                k += 1;
            }
            // Where the reloading passes the start strain, between two points.
            let return_q = if k > j && e(k) >= e(i) && e(k) > e(k - 1) {
                let f = (e(i) - e(k - 1)) / (e(k) - e(k - 1));
                curve[k - 1].q() + f * (curve[k].q() - curve[k - 1].q())
            } else {
                curve[k].q()
            };
            let (a, b) = (&curve[i], &curve[j]);
            let de = a.axial_strain - b.axial_strain;
            out.push(CycleSummary {
                start_axial_strain: a.axial_strain,
                start_q: a.q(),
                end_axial_strain: b.axial_strain,
                end_q: b.q(),
                unloading_modulus: if de > 0.0 { (a.q() - b.q()) / de } else { 0.0 },
                return_q,
            });
            i = k;
        }
        i += 1;
    }
    out
}
