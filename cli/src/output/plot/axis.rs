//! The axes: a range widened to whole tick steps, its ticks and their labels, and the fixed-
//! tick coordinate handed to plotters (whose own `f64` axis asserts on NaN and can spin on
//! degenerate spans).

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint};
use plotters::prelude::*;
use std::ops::Range;

const TARGET_TICKS: usize = 6;

/// A linear axis whose ticks are fixed in advance. Plotters' own `f64` axis computes its ticks
/// with an `assert!` on NaN and loops that can spin on degenerate spans, and its key-point
/// wrapper drops the formatter that the mesh needs.
#[derive(Clone)]
pub(super) struct Coord {
    lo: f64,
    hi: f64,
    ticks: Vec<f64>,
}

impl Ranged for Coord {
    // The labels are always given by our own formatter; this only satisfies the mesh's bound.
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        // `NiceAxis` guarantees hi > lo, both finite; `as` saturates whatever comes out.
        let t = (v - self.lo) / (self.hi - self.lo);
        (f64::from(limit.0) + t * f64::from(limit.1 - limit.0)).round() as i32
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> Range<f64> {
        self.lo..self.hi
    }
}

#[derive(Default)]
pub(super) struct Extent(Option<(f64, f64)>);

impl Extent {
    pub(super) fn add(&mut self, v: f64) {
        self.0 = Some(match self.0 {
            None => (v, v),
            Some((lo, hi)) => (lo.min(v), hi.max(v)),
        });
    }
    pub(super) fn get(&self) -> Option<(f64, f64)> {
        self.0
    }
}

/// An axis range widened to whole tick steps, with its ticks and label format.
pub(super) struct NiceAxis {
    pub(super) lo: f64,
    pub(super) hi: f64,
    pub(super) step: f64,
    pub(super) ticks: Vec<f64>,
    /// Scientific notation, for magnitudes where fixed notation gets too long.
    pub(super) sci: bool,
    /// Digits after the point in fixed notation.
    pub(super) decimals: usize,
    /// 1 when the step's mantissa is 2.5, which needs one digit more than its exponent says.
    pub(super) extra: i32,
}

impl NiceAxis {
    /// `extent` holds finite values of magnitude at most the layout's `MAX_MAGNITUDE`.
    pub(super) fn new(extent: Option<(f64, f64)>) -> Self {
        let (mut lo, mut hi) = extent.unwrap_or((0.0, 1.0));
        let mag = lo.abs().max(hi.abs());
        // A flat or single-valued series still needs a visible range around it.
        if hi - lo <= (mag * 1e-9).max(1e-250) {
            let pad = if mag > 0.0 { mag * 0.1 } else { 1.0 };
            lo -= pad;
            hi += pad;
        }
        let span = hi - lo;
        let raw = span / TARGET_TICKS as f64;
        let p = 10f64.powf(raw.log10().floor());
        let mut step = 10.0 * p;
        let mut extra = 0;
        for m in [1.0, 2.0, 2.5, 5.0] {
            if span / (m * p) <= TARGET_TICKS as f64 {
                step = m * p;
                extra = i32::from(m == 2.5);
                break;
            }
        }
        // The minimum span above bounds these quotients to about 1e10, well inside i64.
        let k0 = (lo / step).floor() as i64;
        let k1 = ((hi / step).ceil() as i64).max(k0 + 1);
        let ticks: Vec<f64> = (k0..=k1).map(|k| k as f64 * step).collect();
        let lo = k0 as f64 * step;
        let hi = k1 as f64 * step;
        let mag = lo.abs().max(hi.abs());
        let step_exp = step.log10().floor() as i32;
        let sci = !(1e-4..1e5).contains(&step) || mag >= 1e7;
        let decimals = (-step_exp + extra).max(0) as usize;
        Self {
            lo,
            hi,
            step,
            ticks,
            sci,
            decimals,
            extra,
        }
    }

    /// [`NiceAxis::new`], but ending where the data end rather than at the next tick: an
    /// axis a tick past the data reads as a run that went further than it did. The ticks are
    /// the whole steps within the range.
    pub(super) fn ending_at_data(extent: Option<(f64, f64)>) -> Self {
        let mut a = Self::new(extent);
        if let Some((lo, hi)) = extent {
            // Only a range whose data end leaves at least one whole step is cut: a flat or
            // degenerate extent keeps its padding.
            if hi - lo >= a.step && hi > a.lo + a.step && hi < a.hi {
                a.hi = hi;
                let end = hi + a.step * 1e-9;
                a.ticks.retain(|&t| t <= end);
            }
        }
        a
    }

    pub(super) fn span(&self) -> f64 {
        self.hi - self.lo
    }

    pub(super) fn coord(&self) -> Coord {
        Coord {
            lo: self.lo,
            hi: self.hi,
            ticks: self.ticks.clone(),
        }
    }

    pub(super) fn format(&self, v: f64) -> String {
        if !v.is_finite() {
            return String::new();
        }
        // Ticks are whole multiples of the step; anything closer to zero than a step's
        // fraction is zero and must not print as "-0.0" or "1e-17".
        if v.abs() < self.step * 1e-6 {
            return "0".to_string();
        }
        if self.sci {
            let exp = v.abs().log10().floor() as i32;
            let digits =
                (exp - self.step.log10().floor() as i32 + self.extra).clamp(0, 15) as usize;
            let s = format!("{:.*e}", digits, v);
            // "1.50e6" -> "1.5e6", "1.0e7" -> "1e7".
            match s.split_once('e') {
                Some((m, e)) if m.contains('.') => {
                    format!("{}e{}", m.trim_end_matches('0').trim_end_matches('.'), e)
                }
                _ => s,
            }
        } else {
            format!("{:.*}", self.decimals, v)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels_are_round() {
        let a = NiceAxis::new(Some((0.0, 0.0123)));
        assert_eq!(a.lo, 0.0);
        assert!(a.hi >= 0.0123);
        let labels: Vec<String> = a.ticks.iter().map(|&v| a.format(v)).collect();
        assert_eq!(labels[0], "0");
        assert!(labels.iter().all(|l| l.len() <= 6), "{labels:?}");

        let b = NiceAxis::new(Some((0.0, 2.3e7)));
        let labels: Vec<String> = b.ticks.iter().map(|&v| b.format(v)).collect();
        assert!(labels.contains(&"1e7".to_string()), "{labels:?}");

        let c = NiceAxis::new(Some((-0.3, 0.3)));
        let labels: Vec<String> = c.ticks.iter().map(|&v| c.format(v)).collect();
        assert!(labels.contains(&"0.0".to_string()) || labels.contains(&"0".to_string()));
        assert!(!labels
            .iter()
            .any(|l| l.starts_with("-0") && l.trim_matches(['-', '0', '.']).is_empty()));

        let d = NiceAxis::new(Some((0.0, 10.0)));
        assert!(d.ticks.len() >= 3 && d.ticks.len() <= TARGET_TICKS + 2);
    }

    #[test]
    fn an_axis_ending_at_the_data_keeps_whole_ticks_inside() {
        let a = NiceAxis::ending_at_data(Some((0.0, 0.0123)));
        assert_eq!((a.lo, a.hi), (0.0, 0.0123));
        assert!(a.ticks.len() >= 3, "{:?}", a.ticks);
        assert!(a.ticks.iter().all(|&t| t <= 0.0123), "{:?}", a.ticks);
        // Data ending on a tick keep it; flat data keep their padding.
        let b = NiceAxis::ending_at_data(Some((0.0, 0.01)));
        assert_eq!(b.ticks.last(), Some(&0.01));
        let c = NiceAxis::ending_at_data(Some((5.0, 5.0)));
        assert!(c.hi > 5.0 && c.lo < 5.0);
    }
}
