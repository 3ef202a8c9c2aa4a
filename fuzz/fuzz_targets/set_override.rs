//! The `--set key=value` and `--effect NAME=VALUE` parsers on arbitrary text: an error leaves
//! the model unchanged; what is accepted lies in the documented ranges.
#![no_main]
use dem_cli::model::Model;
use dem_core::law::effects::EFFECTS;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let kv = String::from_utf8_lossy(data);
    let mut m = Model::preset("sandstone-10").expect("preset");
    let before = m;
    if m.apply_override(&kv).is_err() {
        assert_eq!(m, before);
    }
    let mut m = before;
    match m.apply_effect(&kv) {
        Err(_) => assert_eq!(m, before),
        Ok(()) => {
            for (d, &v) in EFFECTS.iter().zip(&m.effects.0) {
                assert!(v.is_finite() && v >= d.info.min && v <= d.info.max, "{}: {v}", d.name);
            }
        }
    }
});
