//! The specimen file parser on arbitrary bytes: an error, never a panic; what it accepts
//! writes back to text that parses to the same specimen.
#![no_main]
use dem_cli::specimen::Specimen;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    if let Ok(s) = Specimen::parse(&text, "fuzz") {
        let again = Specimen::parse(&s.to_text(), "round trip").expect("own output parses");
        assert_eq!(again, s);
    }
});
