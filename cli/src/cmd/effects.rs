//! `dem-cli effects`: the registered contact-law effects, their values' meaning, unit, range
//! and default, straight from the registry (a new effect appears here without an edit).

use crate::error::Result;
use dem_core::law::effects::EFFECTS;

/// Flags of `dem-cli effects`.
#[derive(clap::Args, Debug, Clone)]
pub struct EffectsArgs {
    /// Print the list as JSON.
    #[arg(long)]
    pub json: bool,
}

/// The list as JSON: one object per effect, in registry order.
pub fn json() -> serde_json::Value {
    let list: Vec<serde_json::Value> = EFFECTS
        .iter()
        .map(|d| {
            serde_json::json!({
                "name": d.name,
                "meaning": d.info.meaning,
                "unit": d.info.unit,
                "min": d.info.min,
                "max": d.info.max,
                "useful": d.info.useful,
                "useful_max": d.info.useful_max,
                "symptom": d.info.symptom,
                "default": 0.0,
            })
        })
        .collect();
    serde_json::Value::Array(list)
}

/// Prints the list.
pub fn run(a: &EffectsArgs) -> Result<()> {
    if a.json {
        let text = crate::output::atomic::pretty_json(&json())?;
        println!("{text}");
        return Ok(());
    }
    println!("contact-law effects (switch on with --effect NAME=VALUE; default 0 = off):");
    for d in &EFFECTS {
        println!(
            "  {:<17} unit {}, accepted [{}, {}], useful {}\n  {:<17} {}\n  {:<17} missing, it looks like this: {}",
            d.name, d.info.unit, d.info.min, d.info.max, d.info.useful, "", d.info.meaning, "", d.info.symptom
        );
    }
    Ok(())
}
