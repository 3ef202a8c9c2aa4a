//! The effects through the command line: `dem-cli effects` lists the registry, the tutorial of
//! docs/adding-an-effect.md is the shipped module, model files carry `[effects]`, and a coarse
//! run with an effect on records it and shows its physics (partial bonding's bond count).

use dem_core::law::effects::EFFECTS;
use std::path::{Path, PathBuf};

mod common;
use common::bin;

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(p)
}

fn scratch(name: &str) -> PathBuf {
    common::scratch("effects", name)
}

#[test]
fn dem_cli_effects_lists_every_registered_effect() {
    let out = bin().args(["effects", "--json"]).output().unwrap();
    assert!(out.status.success());
    let list: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let list = list.as_array().unwrap();
    assert_eq!(list.len(), EFFECTS.len());
    for (e, d) in list.iter().zip(&EFFECTS) {
        assert_eq!(e["name"], d.name);
        assert_eq!(e["default"], 0.0, "every effect is off by default");
        assert_eq!(e["min"], 0.0, "0 (off) is always accepted");
        assert!(e["max"].as_f64().unwrap() > 0.0);
        assert!(!e["meaning"].as_str().unwrap().is_empty());
        assert!(!e["unit"].as_str().unwrap().is_empty());
    }
    let names: Vec<&str> = list.iter().map(|e| e["name"].as_str().unwrap()).collect();
    for n in [
        "softening",
        "rolling",
        "dilation",
        "partial_bonding",
        "strength_scatter",
        "rate_strength",
    ] {
        assert!(names.contains(&n), "{n} missing from {names:?}");
    }
    let text = bin().arg("effects").output().unwrap();
    let text = String::from_utf8(text.stdout).unwrap();
    for d in &EFFECTS {
        assert!(text.contains(d.name) && text.contains(d.info.meaning));
    }
}

#[test]
fn the_tutorial_is_the_shipped_module() {
    let doc = std::fs::read_to_string(repo("docs/adding-an-effect.md")).unwrap();
    let module = std::fs::read_to_string(repo("core/src/law/effects/rate_strength.rs")).unwrap();
    let start = doc
        .find("```rust\n//! `rate_strength`")
        .expect("the module's code block")
        + 8;
    let end = start + doc[start..].find("```\n").unwrap();
    assert_eq!(
        &doc[start..end],
        module,
        "docs/adding-an-effect.md must show core/src/law/effects/rate_strength.rs as it is"
    );
    let registry = std::fs::read_to_string(repo("core/src/law/effects/registry.rs")).unwrap();
    let line = "    rate_strength: rate_strength::RateStrength,";
    assert!(
        doc.contains(line) && registry.contains(line),
        "the registry line"
    );
    let mods = std::fs::read_to_string(repo("core/src/law/effects/mod.rs")).unwrap();
    assert!(doc.contains("pub mod rate_strength;") && mods.contains("pub mod rate_strength;"));
}

#[test]
fn model_files_carry_the_effects_both_ways() {
    let mut m = dem_cli::model::Model::preset("sandstone-12").unwrap();
    m.apply_effect("softening=2.5").unwrap();
    m.apply_effect("rolling=0.1").unwrap();
    let text = m.to_toml();
    assert!(text.contains("[effects]"));
    let back = dem_cli::model::Model::from_toml(
        &text,
        dem_cli::model::Model::preset("sandstone-10").unwrap(),
        "t",
    )
    .unwrap();
    assert_eq!(back, m);
    // `--effect` after a model file overrides it.
    let d = scratch("model");
    std::fs::write(
        d.join("m.toml"),
        "[effects]\nsoftening = 1\ndilation = 0.2\n",
    )
    .unwrap();
    let a = dem_cli::args::ModelArgs {
        material: dem_cli::args::MaterialArgs {
            model: Some(d.join("m.toml")),
            ..Default::default()
        },
        effects: vec!["softening=3".into()],
    };
    let r = a.resolve().unwrap();
    assert_eq!(r.effects.get("softening"), Some(3.0));
    assert_eq!(r.effects.get("dilation"), Some(0.2));
    let _ = std::fs::remove_dir_all(&d);
}

/// A short coarse UCS run (Rmin 1.2 mm) with `extra` flags; returns summary.json.
fn short_run(d: &Path, name: &str, extra: &[&str]) -> serde_json::Value {
    let out = bin()
        .args([
            "uniaxial",
            "--rmin",
            "1.2",
            "--threads",
            "1",
            "--max-strain",
            "0.002",
            "--output-every",
            "0.0002",
            "--strain-rate",
            "0.5",
            "--out",
        ])
        .arg(d.join(name))
        .args(extra)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&std::fs::read(d.join(name).join("summary.json")).unwrap()).unwrap()
}

#[test]
fn a_run_records_its_effects_and_partial_bonding_leaves_a_binomial_share_unbonded() {
    let d = scratch("runs");
    let base = short_run(&d, "base", &[]);
    assert_eq!(base["model"]["active_effects"], serde_json::json!({}));
    let f = 0.3;
    let part = short_run(&d, "part", &["--effect", "partial_bonding=0.3"]);
    assert_eq!(
        part["model"]["active_effects"],
        serde_json::json!({"partial_bonding": 0.3})
    );
    let n = base["bonds"].as_f64().unwrap();
    let made = part["bonds"].as_f64().unwrap();
    let (mean, sd) = ((1.0 - f) * n, (n * f * (1.0 - f)).sqrt());
    assert!(
        (made - mean).abs() < 3.0 * sd,
        "{made} bonds of {n}: expected {mean} +- {sd}"
    );
    let plot = std::fs::read_to_string(d.join("part").join("plot.svg")).unwrap();
    assert!(
        plot.contains("partial_bonding=0.3"),
        "the plot's title names the effect"
    );
    let _ = std::fs::remove_dir_all(&d);
}
