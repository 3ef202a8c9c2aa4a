//! `dem-cli` as a library: the validated configuration, genesis, lab drivers and outputs, so
//! that integration tests and benchmarks drive exactly what the binary drives.

pub mod app;
pub mod args;
pub mod bench;
pub mod calibrate;
pub mod checkpoint;
pub mod cmd;
pub mod compare;
pub mod diagnose;
pub mod error;
pub mod exec;
pub mod genesis;
pub mod interrupt;
pub mod kept_state;
pub mod lab;
pub mod model;
pub mod output;
pub mod progress;
pub mod run;
pub mod specimen;
pub mod state;
