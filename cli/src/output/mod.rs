//! Output files: CSV curves, JSON summaries, SVG plots, VTK snapshots, all written atomically.

pub mod atomic;
pub mod csv;
pub mod picture;
pub mod plot;
pub mod vtk;
pub mod xml;
