//! The material model: micro-parameters in PFC's names, presets, model files and `--set`.
//!
//! Units at this interface (the same in `--model` TOML files, `--set key=value` and the `model`
//! block of `summary.json`): moduli and strengths in MPa, angles in degrees, density in kg/m^3,
//! everything else dimensionless. Inside the kernel everything is SI.

use crate::error::{CliError, Result};
use dem_core::law::effects::{EffectError, Names, EFFECTS};
use dem_core::prelude::*;
use serde::{Deserialize, Serialize};

/// One parameter's documentation: name, unit, accepted range, meaning.
pub struct ParamDoc {
    /// PFC name.
    pub name: &'static str,
    /// Unit at the interface.
    pub unit: &'static str,
    /// Smallest accepted value (inclusive unless `open_min`).
    pub min: f64,
    /// Largest accepted value (inclusive).
    pub max: f64,
    /// True when `min` itself is not accepted.
    pub open_min: bool,
    /// What it is.
    pub meaning: &'static str,
}

/// Pairs closer than this multiple of Rmin are bonded at installation: part of the material
/// (which pairs the cement joins), so the lab drivers and genesis share it.
pub const BOND_GAP: f64 = 0.01;

/// Every model parameter, in the order of the `model` block.
pub const PARAMS: &[ParamDoc] = &[
    ParamDoc {
        name: "emod",
        unit: "MPa",
        min: 0.0,
        max: 1e6,
        open_min: true,
        meaning: "effective modulus E* of the linear contact (kn = 2 min(r) t emod / (r1 + r2))",
    },
    ParamDoc {
        name: "kratio",
        unit: "-",
        min: 0.0,
        max: 100.0,
        open_min: true,
        meaning: "normal-to-shear stiffness ratio kn/ks of the linear contact",
    },
    ParamDoc {
        name: "fric",
        unit: "-",
        min: 0.0,
        max: 10.0,
        open_min: false,
        meaning: "friction coefficient of the linear contact",
    },
    ParamDoc {
        name: "pb_emod",
        unit: "MPa",
        min: 0.0,
        max: 1e6,
        open_min: true,
        meaning: "effective modulus of the parallel bond",
    },
    ParamDoc {
        name: "pb_kratio",
        unit: "-",
        min: 0.0,
        max: 100.0,
        open_min: true,
        meaning: "normal-to-shear stiffness ratio of the parallel bond",
    },
    ParamDoc {
        name: "pb_rmul",
        unit: "-",
        min: 0.0,
        max: 1.0,
        open_min: true,
        meaning: "bond radius multiplier (bond radius = pb_rmul min(r1, r2))",
    },
    ParamDoc {
        name: "pb_ten",
        unit: "MPa",
        min: 0.0,
        max: 1e5,
        open_min: true,
        meaning: "bond tensile strength",
    },
    ParamDoc {
        name: "pb_coh",
        unit: "MPa",
        min: 0.0,
        max: 1e5,
        open_min: true,
        meaning: "bond cohesion",
    },
    ParamDoc {
        name: "pb_fa",
        unit: "deg",
        min: 0.0,
        max: 89.0,
        open_min: false,
        meaning: "bond friction angle (shear strength = pb_coh + sigma tan pb_fa)",
    },
    ParamDoc {
        name: "density",
        unit: "kg/m3",
        min: 0.0,
        max: 1e5,
        open_min: true,
        meaning: "ball (grain) density; the specimen's bulk density is density * (1 - porosity)",
    },
    ParamDoc {
        name: "damping",
        unit: "-",
        min: 0.0,
        max: 0.99,
        open_min: false,
        meaning: "local damping coefficient (PFC default 0.7)",
    },
];

/// The micro-parameters of a material, in interface units (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Model {
    /// Effective modulus of the linear contact, MPa.
    pub emod: f64,
    /// kn/ks of the linear contact.
    pub kratio: f64,
    /// Friction coefficient.
    pub fric: f64,
    /// Bond effective modulus, MPa.
    pub pb_emod: f64,
    /// kn/ks of the bond.
    pub pb_kratio: f64,
    /// Bond radius multiplier.
    pub pb_rmul: f64,
    /// Bond tensile strength, MPa.
    pub pb_ten: f64,
    /// Bond cohesion, MPa.
    pub pb_coh: f64,
    /// Bond friction angle, degrees.
    pub pb_fa: f64,
    /// Ball density, kg/m^3.
    pub density: f64,
    /// Local damping coefficient.
    pub damping: f64,
    /// The contact-law effects' values (0 = off), `[effects]` in model files and
    /// `active_effects` (the ones on) in outputs.
    #[serde(rename = "active_effects", default)]
    pub effects: EffectValues,
}

/// A named, calibrated material.
pub struct Preset {
    /// Name used with `--material`.
    pub name: &'static str,
    /// What it represents.
    pub about: &'static str,
    /// Its parameters.
    pub model: Model,
}

/// The porosity genesis aims at by default (2D, area fraction of voids).
pub const PRESET_POROSITY: f64 = 0.16;

/// The porosity the default genesis achieves (seed 1: 0.1643, 0.1648 and 0.1641 for the three
/// presets' specimens, fixtures/specimens/); the presets' ball density is set from it so that
/// the default specimen's bulk density is Table 1's.
pub const ACHIEVED_POROSITY: f64 = 0.1644;

/// Presets calibrated at the default resolution (docs/calibration.md says how).
pub const PRESETS: &[Preset] = &[
    Preset {
        name: "sandstone-10",
        about:
            "poorly cemented sandstone, 10 % cement (Table 1: UCS 4.96 MPa, nu 0.243, 1792 kg/m3)",
        model: Model {
            emod: 1000.0,
            kratio: 1.65,
            fric: 0.5,
            pb_emod: 1000.0,
            pb_kratio: 1.65,
            pb_rmul: 1.0,
            pb_ten: 4.15,
            pb_coh: 4.15,
            pb_fa: 30.0,
            density: 1792.0 / (1.0 - ACHIEVED_POROSITY),
            damping: 0.7,
            effects: NO_EFFECTS,
        },
    },
    Preset {
        name: "sandstone-12",
        about:
            "poorly cemented sandstone, 12 % cement (Table 1: UCS 7.34 MPa, nu 0.237, 1859 kg/m3)",
        model: Model {
            emod: 1300.0,
            kratio: 1.65,
            fric: 0.5,
            pb_emod: 1300.0,
            pb_kratio: 1.65,
            pb_rmul: 1.0,
            pb_ten: 6.3,
            pb_coh: 6.3,
            pb_fa: 30.0,
            density: 1859.0 / (1.0 - ACHIEVED_POROSITY),
            damping: 0.7,
            effects: NO_EFFECTS,
        },
    },
    Preset {
        name: "sandstone-14",
        about:
            "poorly cemented sandstone, 14 % cement (Table 1: UCS 9.90 MPa, nu 0.231, 1913 kg/m3)",
        model: Model {
            emod: 1600.0,
            kratio: 1.6,
            fric: 0.5,
            pb_emod: 1600.0,
            pb_kratio: 1.6,
            pb_rmul: 1.0,
            pb_ten: 7.75,
            pb_coh: 7.75,
            pb_fa: 30.0,
            density: 1913.0 / (1.0 - ACHIEVED_POROSITY),
            damping: 0.7,
            effects: NO_EFFECTS,
        },
    },
];

/// The baseline law: every effect off (what the presets are calibrated with).
pub const NO_EFFECTS: EffectValues = EffectValues([0.0; dem_core::law::effects::N_EFFECTS]);

/// The default material.
pub const DEFAULT_MATERIAL: &str = "sandstone-10";

impl Model {
    /// A preset by name.
    pub fn preset(name: &str) -> Result<Model> {
        PRESETS
            .iter()
            .find(|p| p.name == name)
            .map(|p| p.model)
            .ok_or_else(|| {
                let names: Vec<_> = PRESETS.iter().map(|p| p.name).collect();
                CliError::bad("--material", name, &format!("one of {}", names.join(", ")))
            })
    }

    /// Reads a model file (TOML with the parameter names as keys; every key optional,
    /// missing keys come from `base`).
    pub fn from_toml(text: &str, base: Model, origin: &str) -> Result<Model> {
        let table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
            CliError::Input(format!("{origin}: not a valid model file: {}", e.message()))
        })?;
        let mut m = base;
        for (k, v) in &table {
            if k == "effects" {
                m.effects = effects_table(v, m.effects, origin)?;
                continue;
            }
            let x = match v {
                toml::Value::Float(f) => *f,
                toml::Value::Integer(i) => *i as f64,
                // The type, not the value: a table or array would spread the error over lines.
                other => {
                    return Err(CliError::Input(format!(
                        "{origin}: {k} = a {}: expected a number in {}",
                        other.type_str(),
                        PARAMS
                            .iter()
                            .find(|p| p.name == k)
                            .map(|p| p.unit)
                            .unwrap_or("its unit")
                    )))
                }
            };
            m.set(k, x)
                .map_err(|e| CliError::Input(format!("{origin}: {e}")))?;
        }
        Ok(m)
    }

    /// Applies one `key=value` override.
    pub fn apply_override(&mut self, kv: &str) -> Result<()> {
        let (k, v) = kv
            .split_once('=')
            .filter(|(k, _)| !k.trim().is_empty())
            .ok_or_else(|| CliError::bad("--set", kv, "key=value with a model parameter name"))?;
        let x: f64 = v
            .trim()
            .parse()
            .map_err(|_| CliError::bad(&format!("--set {}", k.trim()), v, "a number"))?;
        self.set(k.trim(), x)
    }

    /// Sets one parameter by name, checking its range; an effect's name sets its value.
    pub fn set(&mut self, key: &str, x: f64) -> Result<()> {
        if EffectValues::index(key).is_some() {
            return self
                .effects
                .set(key, x)
                .map_err(|e| effect_error("effect", e));
        }
        let doc = PARAMS.iter().find(|p| p.name == key).ok_or_else(|| {
            let names: Vec<_> = PARAMS.iter().map(|p| p.name).collect();
            CliError::Input(format!(
                "unknown model parameter {key:?}: known are {}, and the effects {}",
                names.join(", "),
                Names
            ))
        })?;
        let ok = x.is_finite()
            && (if doc.open_min {
                x > doc.min
            } else {
                x >= doc.min
            })
            && x <= doc.max;
        if !ok {
            let lo = if doc.open_min { "(" } else { "[" };
            return Err(CliError::bad(
                key,
                x,
                &format!("{lo}{}, {}] {}", doc.min, doc.max, doc.unit),
            ));
        }
        *self
            .slot(key)
            .expect("every documented parameter has a slot") = x;
        Ok(())
    }

    /// Reads one parameter (or effect value) by name.
    pub fn get(&self, key: &str) -> Option<f64> {
        if let Some(v) = self.effects.get(key) {
            return Some(v);
        }
        let mut m = *self;
        m.slot(key).map(|x| *x)
    }

    fn slot(&mut self, key: &str) -> Option<&mut f64> {
        Some(match key {
            "emod" => &mut self.emod,
            "kratio" => &mut self.kratio,
            "fric" => &mut self.fric,
            "pb_emod" => &mut self.pb_emod,
            "pb_kratio" => &mut self.pb_kratio,
            "pb_rmul" => &mut self.pb_rmul,
            "pb_ten" => &mut self.pb_ten,
            "pb_coh" => &mut self.pb_coh,
            "pb_fa" => &mut self.pb_fa,
            "density" => &mut self.density,
            "damping" => &mut self.damping,
            _ => return None,
        })
    }

    /// The model as a TOML document (usable with `--model`).
    pub fn to_toml(&self) -> String {
        let mut s = String::from("# dem model file: PFC parameter names; MPa, degrees, kg/m3\n");
        for p in PARAMS {
            s.push_str(&format!(
                "{} = {:?}  # {}: {}\n",
                p.name,
                self.get(p.name).unwrap_or(f64::NAN),
                p.unit,
                p.meaning
            ));
        }
        s.push_str("\n# contact-law effects (0 = off; `dem-cli effects` lists them)\n[effects]\n");
        for (d, v) in EFFECTS.iter().zip(self.effects.0) {
            s.push_str(&format!(
                "{} = {v:?}  # {}: {}\n",
                d.name, d.info.unit, d.info.meaning
            ));
        }
        s
    }

    /// The effects that are on as `name=value, ...` (empty for the baseline), for titles.
    pub fn effects_label(&self) -> String {
        let on: Vec<String> = self
            .effects
            .active()
            .map(|(n, v)| format!("{n}={v}"))
            .collect();
        on.join(", ")
    }

    /// Applies one `--effect NAME=VALUE`.
    pub fn apply_effect(&mut self, kv: &str) -> Result<()> {
        self.effects
            .parse(kv)
            .map_err(|e| effect_error("--effect", e))
    }

    /// The kernel's law in precision `R` (SI units) with effect type `E` built from this
    /// model's effect values (see [`dem_core::law::effects::dispatch`] for choosing `E`).
    pub fn law<R: Real, E: EffectSet<R>>(&self) -> BondedParticleLaw<R, E> {
        let mpa = 1e6;
        BondedParticleLaw::with_values(
            LinearContact {
                emod: R::of(self.emod * mpa),
                kratio: R::of(self.kratio),
                fric: R::of(self.fric),
            },
            ParallelBond {
                pb_emod: R::of(self.pb_emod * mpa),
                pb_kratio: R::of(self.pb_kratio),
                pb_rmul: R::of(self.pb_rmul),
                pb_ten: R::of(self.pb_ten * mpa),
                pb_coh: R::of(self.pb_coh * mpa),
                pb_fa: R::of(self.pb_fa),
            },
            &self.effects,
        )
    }

    /// Wall contact parameters for this material: PFC's ball-wall stiffness
    /// `kn = 2 t emod` (r = L = r1), frictionless so platens do not add end constraint.
    pub fn wall_params<R: Real>(&self, fric: f64) -> WallContactParams<R> {
        let kn = 2.0 * THICKNESS * self.emod * 1e6;
        WallContactParams {
            kn: R::of(kn),
            ks: R::of(kn / self.kratio),
            fric: R::of(fric),
        }
    }
}

/// The message of a refused effect setting (bad input, exit code 2); `field` names where the
/// setting came from (`--effect`, `--set`, `[effects]`).
fn effect_error(field: &str, e: EffectError<'_>) -> CliError {
    match e {
        EffectError::Malformed(s) => CliError::bad(
            field,
            s,
            &format!("NAME=VALUE with an effect name ({Names})"),
        ),
        EffectError::Unknown(n) => CliError::Input(format!(
            "unknown effect {n:?} in {field}: accepted are {Names}"
        )),
        EffectError::NotANumber(n, v) => CliError::bad(&format!("{field} {n}"), v, "a number"),
        EffectError::OutOfRange(d, v) => CliError::bad(
            &format!("{field} {}", d.name),
            v,
            &format!(
                "[{}, {}] ({}; 0 = off)",
                d.info.min, d.info.max, d.info.unit
            ),
        ),
    }
}

/// Reads the `[effects]` table of a model file over `base`.
fn effects_table(v: &toml::Value, base: EffectValues, origin: &str) -> Result<EffectValues> {
    let Some(t) = v.as_table() else {
        return Err(CliError::Input(format!(
            "{origin}: effects is a {}: expected a table [effects] of NAME = VALUE",
            v.type_str()
        )));
    };
    let mut out = base;
    for (k, v) in t {
        let x = match v {
            toml::Value::Float(f) => *f,
            toml::Value::Integer(i) => *i as f64,
            other => {
                return Err(CliError::Input(format!(
                    "{origin}: [effects] {k} = a {}: expected a number",
                    other.type_str()
                )))
            }
        };
        out.set(k, x)
            .map_err(|e| CliError::Input(format!("{origin}: {}", effect_error("[effects]", e))))?;
    }
    Ok(out)
}

/// Largest model file read, bytes: a model is a dozen lines, so anything this big is not one
/// (and is refused before it is read whole).
pub const MAX_MODEL_FILE: u64 = 1 << 20;

fn read_model_file(p: &std::path::Path) -> Result<String> {
    let origin = format!("--model {}", p.display());
    let meta =
        std::fs::metadata(p).map_err(|e| CliError::Input(format!("{origin}: cannot read: {e}")))?;
    if meta.len() > MAX_MODEL_FILE {
        return Err(CliError::Input(format!(
            "{origin}: {} bytes: accepted at most {MAX_MODEL_FILE} bytes (a model file is a few lines of TOML)",
            meta.len()
        )));
    }
    let bytes =
        std::fs::read(p).map_err(|e| CliError::Input(format!("{origin}: cannot read: {e}")))?;
    String::from_utf8(bytes)
        .map_err(|_| CliError::Input(format!("{origin}: not a text file (invalid UTF-8)")))
}

/// Builds the model from `--material`, `--model FILE` and `--set` overrides, in that order.
pub fn resolve(
    material: Option<&str>,
    model_file: Option<&std::path::Path>,
    sets: &[String],
) -> Result<Model> {
    let mut m = Model::preset(material.unwrap_or(DEFAULT_MATERIAL))?;
    if let Some(p) = model_file {
        let text = read_model_file(p)?;
        m = Model::from_toml(&text, m, &format!("--model {}", p.display()))?;
    }
    for s in sets {
        m.apply_override(s)?;
    }
    Ok(m)
}
