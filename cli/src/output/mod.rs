//! Output files: CSV curves, JSON summaries, SVG plots, VTK snapshots, all written atomically.

pub mod atomic;
