//! The commands of `cargo xtask` that need the generated models: scenario files and simulation
//! runs (`sim`), benchmarks against Pinocchio (`bench`) and the scaling study (`scaling`), with
//! their plots. The workspace tests use it to run scenarios exactly as the command does.

#![warn(missing_docs)]

pub mod animate;
pub mod bench;
pub mod bindings_bench;
pub mod carry;
pub mod constrained;
pub mod family;
pub mod foreign;
pub mod glyphs;
pub mod plot;
pub mod run;
pub mod scenario;
pub mod view;
