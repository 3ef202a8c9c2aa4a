//! The `--set key=value` parser on arbitrary text: an error leaves the model unchanged.
#![no_main]
use dem_cli::model::Model;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let kv = String::from_utf8_lossy(data);
    let mut m = Model::preset("sandstone-10").expect("preset");
    let before = m;
    if m.apply_override(&kv).is_err() {
        assert_eq!(m, before);
    }
});
