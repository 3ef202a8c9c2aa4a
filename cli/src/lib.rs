//! `dem-cli` as a library: the validated configuration, genesis, lab drivers and outputs, so
//! that integration tests and benchmarks drive exactly what the binary drives.

pub mod bench;
pub mod error;
pub mod output;
