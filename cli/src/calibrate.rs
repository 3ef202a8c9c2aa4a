//! What `dem-cli calibrate` may move and within which bounds: the fit knobs, each a model
//! parameter (with the one tied to it) mapped from the optimiser's unit interval to its
//! physical range, on a log scale for moduli and strengths (docs/calibration.md).
//!
//! The knob list is data. An effect's value is a knob like a parameter (the model sets and
//! reads both by name), searched on a linear scale over the effect's documented range, whose
//! lower end 0 is "off": the registry supplies every effect, so a new effect is fittable
//! without an edit here.

use crate::error::{CliError, Result};
use crate::model::{Model, PARAMS};
use dem_core::law::effects::EFFECTS;
use serde::{Deserialize, Serialize};

/// What a knob moves.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Target {
    /// A model parameter; `tied` moves with it by the same factor, so that their ratio stays
    /// the starting model's (the bond's modulus with the contact's, as Table 1-style
    /// calibrations do).
    Param {
        /// PFC name of the parameter.
        name: String,
        /// The parameter scaled with it, if any.
        tied: Option<String>,
    },
}

/// One fit knob: its name, bounds in interface units, and whether it is searched on a log
/// scale (a modulus or strength, where a factor, not a difference, is what matters).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Knob {
    /// Name given to `--fit`.
    pub name: String,
    /// Unit at the interface (MPa, deg, -).
    pub unit: String,
    /// Smallest value.
    pub lo: f64,
    /// Largest value.
    pub hi: f64,
    /// Searched on a log scale.
    pub log: bool,
    /// What it moves.
    pub target: Target,
}

/// The fittable base parameters: name, tied parameter, lower and upper bound, log scale.
///
/// The bounds span what a weak-rock calibration meets (Potyondy & Cundall's ranges, widened):
/// moduli from soft soil-like cement to stiff rock, kn/ks from 1 (PFC's usual floor) to 4,
/// strengths over two decades around the presets' few MPa.
const FITTABLE: &[(&str, Option<&str>, f64, f64, bool)] = &[
    ("emod", Some("pb_emod"), 100.0, 20_000.0, true),
    ("kratio", Some("pb_kratio"), 1.0, 4.0, false),
    ("pb_ten", None, 0.5, 100.0, true),
    ("pb_coh", None, 0.5, 100.0, true),
    ("fric", None, 0.1, 1.5, false),
    ("pb_fa", None, 0.0, 60.0, false),
    ("pb_rmul", None, 0.3, 1.0, false),
];

/// The default fit: the parameters a Table 1-style calibration sets, in the order it sets them
/// (stiffness from the modulus, kn/ks from Poisson's ratio, the bond strengths from the peak,
/// friction from the residual stage).
pub const DEFAULT_FIT: &[&str] = &["emod", "kratio", "pb_ten", "pb_coh", "fric"];

/// The names `--fit` accepts, comma-separated: the parameters, then the effects.
pub fn accepted() -> String {
    let params = FITTABLE.iter().map(|f| f.0);
    params
        .chain(EFFECTS.iter().map(|d| d.name))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Largest evaluation budget of a calibration (calibrate's, and diagnose's baseline).
pub const MAX_BUDGET: usize = 10_000;

/// The knobs of `fit` ([`knobs`]), each checked at `start`, with `budget` checked against
/// COBYLA's first simplex (the knobs + 2 evaluations) and [`MAX_BUDGET`]. `what` names the
/// calibration in the message.
pub fn knobs_within_budget(
    fit: &[String],
    start: &Model,
    budget: usize,
    what: &str,
) -> Result<Vec<Knob>> {
    let knobs = knobs(fit)?;
    for k in &knobs {
        k.check_start(start)?;
    }
    let least = knobs.len() + 2;
    if !(least..=MAX_BUDGET).contains(&budget) {
        return Err(CliError::bad(
            "--budget",
            budget,
            &format!(
                "{least} to {MAX_BUDGET} evaluations ({what} moves {} knob(s); COBYLA's first simplex needs the knobs + 2)",
                knobs.len()
            ),
        ));
    }
    Ok(knobs)
}

/// The knobs for `--fit p1,p2,...` (the default set when `fit` is empty).
pub fn knobs(fit: &[String]) -> Result<Vec<Knob>> {
    let names: Vec<&str> = if fit.is_empty() {
        DEFAULT_FIT.to_vec()
    } else {
        fit.iter().map(|s| s.trim()).collect()
    };
    let mut out: Vec<Knob> = Vec::new();
    for n in names {
        if out.iter().any(|k| k.name == n) {
            return Err(CliError::bad("--fit", n, "each name once"));
        }
        if let Some(d) = EFFECTS.iter().find(|d| d.name == n) {
            out.push(Knob {
                name: d.name.into(),
                unit: d.info.unit.into(),
                lo: d.info.min,
                hi: d.info.max,
                log: false,
                target: Target::Param {
                    name: d.name.into(),
                    tied: None,
                },
            });
            continue;
        }
        let Some(&(name, tied, lo, hi, log)) = FITTABLE.iter().find(|f| f.0 == n) else {
            let why = match FITTABLE.iter().find(|f| f.1 == Some(n)) {
                Some(f) => format!(" ({n} is tied to {} and moves with it)", f.0),
                None => String::new(),
            };
            return Err(CliError::bad(
                "--fit",
                n,
                &format!("a comma-separated list of {}{why}", accepted()),
            ));
        };
        let unit = PARAMS
            .iter()
            .find(|p| p.name == name)
            .map_or("-", |p| p.unit);
        out.push(Knob {
            name: name.into(),
            unit: unit.into(),
            lo,
            hi,
            log,
            target: Target::Param {
                name: name.into(),
                tied: tied.map(Into::into),
            },
        });
    }
    Ok(out)
}

impl Knob {
    /// The value at `u` in [0, 1] (clamped: the optimiser's bounds are the unit box).
    pub fn value(&self, u: f64) -> f64 {
        // The bounds exactly at the box's faces (exp(ln x) need not give x back).
        if u <= 0.0 {
            return self.lo;
        }
        if u >= 1.0 {
            return self.hi;
        }
        if self.log {
            (self.lo.ln() + u * (self.hi.ln() - self.lo.ln())).exp()
        } else {
            self.lo + u * (self.hi - self.lo)
        }
        .clamp(self.lo, self.hi)
    }

    /// Where `x` lies in [0, 1].
    pub fn unit(&self, x: f64) -> f64 {
        let u = if self.log {
            (x.ln() - self.lo.ln()) / (self.hi.ln() - self.lo.ln())
        } else {
            (x - self.lo) / (self.hi - self.lo)
        };
        u.clamp(0.0, 1.0)
    }

    /// The knob's value in `m`.
    pub fn get(&self, m: &Model) -> f64 {
        match &self.target {
            Target::Param { name, .. } => m.get(name).unwrap_or(f64::NAN),
        }
    }

    /// Sets the knob to `x` in `m`, moving the tied parameter by the same factor from `start`.
    pub fn apply(&self, m: &mut Model, start: &Model, x: f64) -> Result<()> {
        match &self.target {
            Target::Param { name, tied } => {
                m.set(name, x)?;
                if let Some(t) = tied {
                    let (s, st) = (start.get(name), start.get(t));
                    if let (Some(s), Some(st)) = (s, st) {
                        m.set(t, st * x / s)?;
                    }
                }
                Ok(())
            }
        }
    }

    /// Checks that the starting model's value lies within the bounds.
    pub fn check_start(&self, m: &Model) -> Result<f64> {
        let x = self.get(m);
        if !(x >= self.lo && x <= self.hi) {
            return Err(CliError::bad(
                &format!("{} (the starting model's, to fit)", self.name),
                x,
                &format!(
                    "[{}, {}] {}, the calibration bounds (set a start inside them with --set)",
                    self.lo, self.hi, self.unit
                ),
            ));
        }
        Ok(x)
    }

    /// The column header of the knob in `evaluations.csv` (name and unit).
    pub fn column(&self) -> String {
        match self.unit.as_str() {
            "-" => self.name.clone(),
            u => format!("{}_{}", self.name, u.to_lowercase()),
        }
    }
}

/// The model at unit-box point `u` (one coordinate per knob) from `start`.
pub fn model_at(knobs: &[Knob], start: &Model, u: &[f64]) -> Result<Model> {
    let mut m = *start;
    for (k, &x) in knobs.iter().zip(u) {
        k.apply(&mut m, start, k.value(x))?;
    }
    Ok(m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_map_is_a_bijection_onto_the_bounds() {
        for k in knobs(&[]).unwrap() {
            assert_eq!(k.value(0.0), k.lo);
            assert_eq!(k.value(1.0), k.hi);
            assert_eq!(k.value(-3.0), k.lo, "{} below the box", k.name);
            assert_eq!(k.value(7.0), k.value(1.0), "{} above the box", k.name);
            for u in [0.1, 0.37, 0.5, 0.93] {
                assert!((k.unit(k.value(u)) - u).abs() < 1e-12, "{} at {u}", k.name);
            }
        }
        // Log scale: the middle of the box is the geometric mean of the bounds.
        let e = &knobs(&["emod".into()]).unwrap()[0];
        assert!((e.value(0.5) - (100.0f64 * 20_000.0).sqrt()).abs() < 1e-6);
    }

    #[test]
    fn a_tied_parameter_keeps_its_ratio() {
        let mut start = Model::preset("sandstone-10").unwrap();
        start.pb_emod = 2.0 * start.emod;
        let k = knobs(&["emod".into()]).unwrap();
        let m = model_at(&k, &start, &[k[0].unit(3000.0)]).unwrap();
        assert!((m.emod - 3000.0).abs() < 1e-9);
        assert!((m.pb_emod - 6000.0).abs() < 1e-6);
        assert_eq!(m.pb_kratio, start.pb_kratio);
    }

    #[test]
    fn unknown_and_tied_names_are_refused_naming_the_accepted() {
        let e = knobs(&["density".into()]).unwrap_err().to_string();
        assert!(e.contains("--fit") && e.contains("emod, kratio"), "{e}");
        let e = knobs(&["pb_emod".into()]).unwrap_err().to_string();
        assert!(e.contains("tied to emod"), "{e}");
        assert!(knobs(&["fric".into(), "fric".into()]).is_err());
    }

    #[test]
    fn an_effect_is_a_linear_knob_over_its_documented_range_from_off() {
        for d in EFFECTS {
            let k = &knobs(&[d.name.into()]).unwrap()[0];
            assert_eq!((k.lo, k.hi, k.log), (0.0, d.info.max, false), "{}", d.name);
            let start = Model::preset("sandstone-10").unwrap();
            let m = model_at(std::slice::from_ref(k), &start, &[0.25]).unwrap();
            assert_eq!(m.get(d.name), Some(0.25 * d.info.max), "{}", d.name);
            assert_eq!(k.get(&m), 0.25 * d.info.max);
        }
        let e = knobs(&["softening".into(), "softening".into()]).unwrap_err();
        assert!(e.to_string().contains("each name once"), "{e}");
        assert!(accepted().contains("strength_scatter"));
    }
}
