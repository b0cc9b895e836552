//! The library behind `cargo xtask`: scenario files, simulation runs and plots. The binary is a
//! thin command line over it; the workspace tests use it to run scenarios as `xtask sim` does.

pub mod plot;
pub mod scenario;
pub mod sim;
