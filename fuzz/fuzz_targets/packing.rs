//! The benchmark packing parser on arbitrary bytes: an error, never a panic; what it accepts
//! lies inside the benchmark box with positive radii.
#![no_main]
use dem_cli::bench::{parse_packing, HEIGHT, WIDTH};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    if let Ok(ds) = parse_packing(&text, "fuzz") {
        for d in ds {
            assert!(d.r > 0.0 && (0.0..=WIDTH).contains(&d.x) && (0.0..=HEIGHT).contains(&d.y));
        }
    }
});
