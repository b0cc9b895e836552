//! The command line of `cargo xtask`, apart from what the commands do, so that the manual's
//! commands can be checked against this very parser (tests/docs.rs includes this file).

use std::path::PathBuf;

use clap::{Parser, Subcommand};

/// `cargo xtask`.
#[derive(Parser)]
#[command(
    name = "cargo xtask",
    about = "Generate and check the explicit dynamics of the models"
)]
pub struct Cli {
    #[command(subcommand)]
    /// What to do.
    pub command: Command,
}

#[derive(Subcommand)]
pub enum Command {
    /// Generate the dynamics of model files into generated/src/models/.
    Gen {
        /// Model files; every models/*.toml when none is given.
        models: Vec<PathBuf>,
        /// Write nothing; fail if a checked-in generated file differs from what would be written.
        #[arg(long)]
        check: bool,
        /// Overwrite generated files even when they were edited by hand.
        #[arg(long)]
        force: bool,
        /// Write a self-contained crate for the one model given into this folder instead of
        /// the workspace's `generated` crate; the model file may live anywhere.
        #[arg(long = "crate", value_name = "DIR")]
        crate_dir: Option<PathBuf>,
    },
    /// Benchmark the generated code against Pinocchio (C++) on models/two_puma.toml.
    Bench,
    /// The scaling study: generator time, operation counts and evaluation time from one arm of
    /// two links to four arms of six; writes docs/scaling.md.
    Scaling,
    /// Simulate a scenario on a generated model; write a CSV and plots.
    Sim {
        /// The model file (its generated code must be fresh), then the scenario file; the
        /// scenario alone names its model (`model = "two_puma"`), read from the scenario's
        /// folder.
        #[arg(value_name = "[MODEL] SCENARIO", num_args = 1..=2, required = true)]
        files: Vec<PathBuf>,
        /// Output folder; target/sim/<scenario name> when not given.
        #[arg(long)]
        out: Option<PathBuf>,
        /// A CSV of a reference run (a header of column names, `t` among them): every time
        /// series whose column it has too is drawn against it, with the difference below.
        #[arg(long, value_name = "FILE.csv")]
        reference: Option<PathBuf>,
        /// What the figures call this run against the reference.
        #[arg(long, value_name = "NAME", default_value = "ours")]
        name: String,
        /// What the figures call the reference run (`reference` for an independent one; name
        /// another law's run by its law).
        #[arg(long, value_name = "NAME", default_value = "reference")]
        reference_name: String,
        /// Also write animation.gif: the side and top views of the model over the run.
        #[arg(long)]
        animate: bool,
    },
    /// Draw a model at a configuration (PNG, front, side, top and isometric views): platform,
    /// springs, links, joint axes, centres of mass, named frames.
    View {
        /// The model file.
        model: PathBuf,
        /// A coordinate's value, `NAME=VALUE` (m or rad); repeat for more. Others are 0.
        #[arg(long = "q", value_name = "NAME=VALUE")]
        q: Vec<String>,
        /// Balance the platform on its springs first (static equilibrium on flat ground).
        #[arg(long)]
        equilibrium: bool,
        /// The PNG to write; target/view/<model>.png when not given.
        #[arg(long)]
        out: Option<PathBuf>,
    },
}
