//! Whether a compression curve reached its peak, by the rule that arms the test's post-peak
//! stops: its largest deviatoric stress is a peak once the curve has gone on for
//! [`POST_PEAK_STRAIN`] (0.1 %) of axial strain past it. A curve that ends before (a run
//! stopped by `--max-strain` below its peak strain, a lab test stopped early) has only its
//! largest stress so far, which is no strength.

use super::triaxial::{CurvePoint, POST_PEAK_STRAIN};

/// Whether the curve of axial `strain` and deviatoric stress `q` reached its peak.
pub fn reached(strain: &[f64], q: &[f64]) -> bool {
    // The last of equal largest values, as `summarise` takes it.
    let Some((ip, _)) = q.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)) else {
        return false;
    };
    // The furthest strain after it (a cycle's unloading goes back): where the rule looks.
    let furthest = strain[ip..].iter().copied().fold(f64::MIN, f64::max);
    furthest >= strain[ip] + POST_PEAK_STRAIN
}

/// [`reached`] for a lab test's curve.
pub fn curve_reached(curve: &[CurvePoint]) -> bool {
    let strain: Vec<f64> = curve.iter().map(|p| p.axial_strain).collect();
    let q: Vec<f64> = curve.iter().map(|p| p.q()).collect();
    reached(&strain, &q)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rising_curve_has_no_peak_and_one_past_its_largest_stress_by_the_rule_has() {
        let e: Vec<f64> = (0..=40).map(|k| k as f64 * 1e-4).collect();
        // Rising to the end: the largest stress is the last point.
        let rising: Vec<f64> = e.iter().map(|x| 1e9 * x).collect();
        assert!(!reached(&e, &rising));
        // A peak at 0.002: the curve goes 0.002 past it, more than the rule's 0.001.
        let peaked: Vec<f64> = e.iter().map(|x| 1e6 - 1e11 * (x - 0.002).powi(2)).collect();
        assert!(reached(&e, &peaked));
        // The same peak, the curve cut 0.0005 after it: not yet confirmed.
        assert!(!reached(&e[..26], &peaked[..26]));
        assert!(!reached(&[], &[]));
    }
}
