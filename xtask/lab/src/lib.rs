//! The commands of `cargo xtask` that need the generated models: scenario files and simulation
//! runs (`sim`), benchmarks against Pinocchio (`bench`) and the scaling study (`scaling`), with
//! their plots. The workspace tests use it to run scenarios exactly as the command does.

#![warn(missing_docs)]

//!
//! Rooms by job: [`scenario`] (scenario files and their validation), [`run`] (runs and their
//! CSV), [`pictures`] (plots, the model's picture, animations), [`bench`] (benchmarks and the
//! scaling study), [`controllers`] (the example controllers).

pub mod bench;
pub mod controllers;
pub mod pictures;
pub mod run;
pub mod scenario;
