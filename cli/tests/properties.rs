//! Property tests of every parser a user's input reaches: the specimen file, the model TOML,
//! `--set`, `--effect`, the benchmark packing, the checkpoint file and the campaign CSV. None
//! may panic on any input; what
//! they accept must satisfy their documented ranges; what they write they read back exactly.

use dem_cli::bench::{parse_packing, HEIGHT, WIDTH};
use dem_cli::checkpoint;
use dem_cli::compare::campaign::{read_from, Measured};
use dem_cli::model::{Model, PARAMS};
use dem_cli::specimen::{Shape, Specimen};
use dem_core::law::effects::EFFECTS;
use proptest::prelude::*;

/// Text made of the pieces the parsers look for, so that random inputs get past the first
/// line often and reach the deeper branches, mixed with arbitrary characters.
fn texty() -> impl Strategy<Value = String> {
    let fixed = prop::sample::select(vec![
        "# dem specimen v1\n",
        "shape = rectangle\n",
        "shape = annulus\n",
        "width_mm = 63.5\n",
        "height_mm = 127\n",
        "outer_mm = 100\n",
        "inner_mm = 20\n",
        "disks = 2\n",
        "seed = 1\nrmin_mm = 1\nrratio = 1.66\nporosity = 0.16\nemod_mpa = 1000\n",
        "x_mm y_mm r_mm\n",
        "1 1 1\n",
        "NaN inf -1\n",
        "emod = 1e3\n",
        "pb_ten = nan\n",
        "[table]\n",
        "= = =\n",
        "0.01 0.02 0.0005\n",
    ])
    .prop_map(String::from);
    let piece = prop_oneof![4 => fixed, 1 => "[ -~]{0,20}\n", 1 => any::<String>()];
    prop::collection::vec(piece, 0..12).prop_map(|v| v.concat())
}

fn specimen() -> impl Strategy<Value = Specimen> {
    (
        1u64..1000,
        0.5..2.0f64,
        1.0..2.0f64,
        prop::collection::vec((0.0..1.0f64, 0.0..1.0f64, 0.0..1.0f64), 1..40),
    )
        .prop_map(|(seed, rmin, rratio, ds)| Specimen {
            shape: Shape::Rectangle {
                width: 63.5,
                height: 127.0,
            },
            seed,
            rmin,
            rratio,
            porosity: 0.16,
            emod: 1000.0,
            disks: ds
                .into_iter()
                .map(|(x, y, r)| [x * 63.5, y * 127.0, rmin * (1.0 + r * (rratio - 1.0))])
                .collect(),
        })
}

/// Campaign files of the three forms (compression curves, TWHC curves, scalar tables): the
/// form's columns in a random order, rows that mostly follow a plausible test (rising strain or
/// pressure, with reversals as in unload-reload loops), and noise (NaN, infinities, non-numbers,
/// blanks, a row of the wrong width) often enough that every refusal is reached too.
fn campaigny() -> impl Strategy<Value = String> {
    let form = prop_oneof![
        Just(vec![
            "test",
            "kind",
            "confining_mpa",
            "axial_strain",
            "deviatoric_mpa",
            "lateral_strain"
        ]),
        Just(vec![
            "test",
            "kind",
            "confining_mpa",
            "axial_strain",
            "deviatoric_mpa"
        ]),
        Just(vec!["test", "kind", "pressure_mpa", "convergence_mm"]),
        Just(vec!["test", "kind", "confining_mpa", "property", "value"]),
    ];
    form.prop_shuffle().prop_flat_map(|cols| {
        let kind = if cols.contains(&"pressure_mpa") {
            Just("twhc").boxed()
        } else {
            prop::sample::select(vec!["triaxial", "uniaxial"]).boxed()
        };
        let rows = prop::collection::vec(
            (
                0..2usize,
                -1.0f64..3.0,
                0.0f64..12.0,
                0..60usize,
                any::<u8>(),
            ),
            0..60,
        );
        (Just(cols), kind, rows).prop_map(|(cols, kind, rows)| {
            let mut text = cols.join(",") + "\n";
            let noise = ["NaN", "inf", "-1e400", "", "x", "\"q\""];
            for (k, (test, step, stress, prop, roll)) in rows.iter().enumerate() {
                let cells: Vec<String> = cols
                    .iter()
                    .map(|c| match *c {
                        "test" => ["a", "b"][*test].to_string(),
                        "kind" => kind.to_string(),
                        "confining_mpa" => if kind == "triaxial" { "2" } else { "0" }.to_string(),
                        "axial_strain" | "convergence_mm" => (1e-4 * (k as f64 + step)).to_string(),
                        "pressure_mpa" => (0.1 * (k as f64 + step)).to_string(),
                        "lateral_strain" => (-3e-5 * (k as f64)).to_string(),
                        "property" => {
                            ["ucs_mpa", "poisson_ratio", "bulk_density_kg_m3"][prop % 3].to_string()
                        }
                        _ => stress.to_string(),
                    })
                    .enumerate()
                    .map(|(ci, v)| {
                        if *roll as usize == ci * 7 {
                            noise[ci % noise.len()].to_string()
                        } else {
                            v
                        }
                    })
                    .collect();
                let width = if *roll == 255 {
                    cells.len() - 1
                } else {
                    cells.len()
                };
                text += &(cells[..width].join(",") + "\n");
            }
            text
        })
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, .. ProptestConfig::default() })]

    #[test]
    fn the_specimen_parser_never_panics(text in texty()) {
        if let Ok(s) = Specimen::parse(&text, "fuzz") {
            prop_assert!(s.disks.iter().all(|d| d.iter().all(|x| x.is_finite()) && d[2] > 0.0));
            prop_assert!(s.rmin > 0.0 && s.rratio > 0.0);
        }
    }

    #[test]
    fn a_written_specimen_reads_back_exactly(s in specimen()) {
        prop_assert_eq!(Specimen::parse(&s.to_text(), "round trip").unwrap(), s);
    }

    #[test]
    fn a_damaged_specimen_file_is_an_error_not_a_panic(
        s in specimen(), cut in 0usize..4000, byte in any::<u8>(), at in 0usize..4000
    ) {
        let mut b = s.to_text().into_bytes();
        let at = at.min(b.len() - 1);
        b[at] = byte;
        b.truncate(cut.max(1).min(b.len()));
        let _ = Specimen::parse(&String::from_utf8_lossy(&b), "damaged");
    }

    #[test]
    fn the_model_parser_never_panics_and_accepts_only_ranges(text in texty()) {
        let base = Model::preset("sandstone-10").unwrap();
        if let Ok(m) = Model::from_toml(&text, base, "fuzz") {
            // Whatever it accepted passes the range check again, key by key.
            for p in PARAMS {
                let mut again = base;
                prop_assert!(again.set(p.name, m.get(p.name).unwrap()).is_ok(), "{}", p.name);
            }
            for (d, &v) in EFFECTS.iter().zip(&m.effects.0) {
                prop_assert!(v.is_finite() && v >= d.info.min && v <= d.info.max, "{}", d.name);
            }
        }
    }

    #[test]
    fn the_model_parser_reads_any_key_value_it_is_given(
        key in prop::sample::select(PARAMS.iter().map(|p| p.name).collect::<Vec<_>>()),
        x in prop_oneof![any::<f64>(), -1e7..1e7f64],
    ) {
        let base = Model::preset("sandstone-10").unwrap();
        let text = format!("{key} = {x:?}\n");
        let doc = PARAMS.iter().find(|p| p.name == key).unwrap();
        let in_range = x.is_finite() && x <= doc.max && (x > doc.min || (!doc.open_min && x == doc.min));
        match Model::from_toml(&text, base, "t") {
            Ok(m) => prop_assert!(in_range && m.get(key) == Some(x), "{text}"),
            Err(e) => prop_assert!(!in_range || text.contains("inf") || text.contains("NaN"), "{text}: {e}"),
        }
    }

    #[test]
    fn the_effect_parser_never_panics_and_accepts_only_ranges(
        kv in prop_oneof![
            "[ -~]{0,30}",
            (prop::sample::select(EFFECTS.iter().map(|d| d.name).collect::<Vec<_>>()),
             prop_oneof![any::<f64>(), -30.0..30.0f64])
                .prop_map(|(n, x)| format!("{n}={x:?}")),
        ],
    ) {
        let mut m = Model::preset("sandstone-10").unwrap();
        let before = m;
        match m.apply_effect(&kv) {
            Err(_) => prop_assert_eq!(m, before, "a refused --effect changed the model"),
            Ok(()) => {
                for (d, &v) in EFFECTS.iter().zip(&m.effects.0) {
                    prop_assert!(v.is_finite() && v >= d.info.min && v <= d.info.max, "{kv}");
                }
                prop_assert!(m.effects.active().count() <= 1);
            }
        }
    }

    #[test]
    fn the_set_parser_never_panics(kv in "[ -~]{0,30}") {
        let mut m = Model::preset("sandstone-10").unwrap();
        let before = m;
        if m.apply_override(&kv).is_err() {
            prop_assert_eq!(m, before, "a refused --set changed the model");
        }
    }

    #[test]
    fn the_packing_parser_never_panics(text in texty()) {
        if let Ok(ds) = parse_packing(&text, "fuzz") {
            for d in ds {
                prop_assert!(d.r > 0.0 && (0.0..=WIDTH).contains(&d.x) && (0.0..=HEIGHT).contains(&d.y));
            }
        }
    }

    #[test]
    fn the_checkpoint_reader_never_panics(bytes in prop::collection::vec(any::<u8>(), 0..200),
                                          magic in any::<bool>()) {
        let mut b = bytes;
        if magic {
            // Past the magic and format, so the decoder itself meets the noise.
            let mut h = b"dem-ckpt".to_vec();
            h.extend_from_slice(&checkpoint::FORMAT.to_le_bytes());
            h.extend(b);
            b = h;
        }
        let _ = checkpoint::from_bytes(&b, "fuzz");
        let _ = checkpoint::decode::<dem_cli::lab::triaxial::DriverState>(&b, "fuzz");
    }

    #[test]
    fn the_campaign_reader_never_panics_and_accepts_only_well_formed_tests(text in campaigny()) {
        let Ok(tests) = read_from(text.as_bytes(), "prop") else { return Ok(()); };
        for t in &tests {
            match t {
                Measured::Curve(c) => {
                    prop_assert_eq!(c.strain.len(), c.q.len());
                    prop_assert!(c.strain.windows(2).all(|w| w[0] < w[1]));
                    prop_assert!(c.strain.iter().chain(&c.q).all(|v| v.is_finite()));
                    if let Some(l) = &c.lateral {
                        prop_assert_eq!(l.len(), c.strain.len());
                        prop_assert!(l.iter().all(|v| v.is_finite()));
                    }
                }
                Measured::Twhc(h) => {
                    prop_assert_eq!(h.pressure.len(), h.convergence.len());
                    prop_assert!(h.pressure.iter().chain(&h.convergence).all(|v| v.is_finite()));
                }
                Measured::Scalar(s) => {
                    prop_assert!(s.properties.iter().all(|(_, v)| v.is_finite()));
                }
            }
        }
    }
}
