//! The model TOML parser on arbitrary bytes: an error, never a panic; what it accepts is a
//! model whose every parameter passes the range check again.
#![no_main]
use dem_cli::model::{Model, PARAMS};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let base = Model::preset("sandstone-10").expect("preset");
    if let Ok(m) = Model::from_toml(text, base, "fuzz") {
        for p in PARAMS {
            let mut again = base;
            assert!(again.set(p.name, m.get(p.name).expect("known")).is_ok());
        }
    }
});
