//! Puts `memory.x` where cortex-m-rt's `link.x` finds it and links with `link.x`, so the
//! binary has the vector table and memory map that QEMU's mps2-an386 boots from.

use std::{env, fs, path::PathBuf};

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").unwrap());
    fs::write(out.join("memory.x"), include_bytes!("memory.x")).unwrap();
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-changed=build.rs");
    // In the build script rather than in .cargo/config.toml's rustflags, which a RUSTFLAGS in
    // the environment would replace.
    println!("cargo:rustc-link-arg=-Tlink.x");
}
