//! Scenario files, simulation runs and plots over the generated models: the library behind
//! `cargo xtask sim`, used by the workspace tests to run scenarios exactly as the command does.

pub mod plot;
pub mod run;
pub mod scenario;
