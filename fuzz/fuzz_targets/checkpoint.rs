//! The checkpoint reader on arbitrary bytes (with and without a valid header, so the decoder
//! itself meets the noise): an error, never a panic.
#![no_main]
use dem_cli::checkpoint;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = checkpoint::from_bytes(data, "fuzz");
    let mut framed = b"dem-ckpt".to_vec();
    framed.extend_from_slice(&checkpoint::FORMAT.to_le_bytes());
    framed.extend_from_slice(data);
    let _ = checkpoint::from_bytes(&framed, "fuzz");
    let _ = checkpoint::decode::<dem_cli::lab::triaxial::DriverState>(data, "fuzz");
});
