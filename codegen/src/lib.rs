//! The generator: from a model file of a suspended mobile manipulator to flat Rust functions for
//! its explicit equations of motion `H(q) qdd + C(q, qd) + G(q) = Q` (Eslamy & Moosavian 2011,
//! eq. 33).
//!
//! The data flows one way: [`model`] parses and validates the model file (arms may come from
//! `urdf`), `kinematics` builds frames and velocities as expressions of the symbolic engine
//! [`expr`], `lagrange` forms the energies and differentiates them with [`diff`] (with
//! `composite` and `newton_euler` giving H and C by the recursions that share the most), and
//! [`emit`] writes the Rust source; [`workspace`] knows where files live and when they are stale.
//!
//! The public API is what the xtask, the lab and the tests use: [`generate`] and its reports,
//! the [`Model`] and its errors ([`diagnostic`]), the [`derivation`] and its numeric [`check`]
//! that the tests take term by term, the symbolic engine ([`expr`], [`diff`]), [`emit`]'s
//! reports, the [`standalone`] crate writer, [`skeleton`] for the pictures, [`naming`],
//! [`params`] and [`workspace`]'s files. The stages between (the kinematics, the recursions, the
//! URDF import, the joints) are the crate's own and may change shape without a caller noticing.

#![warn(missing_docs)]

pub(crate) mod base_parameters;
pub mod check;
pub(crate) mod composite;
pub mod derivation;
pub mod diagnostic;
pub mod diff;
pub(crate) mod drive_train;
pub mod emit;
pub mod expr;
pub(crate) mod foreign_names;
pub(crate) mod joint;
pub(crate) mod kinematics;
pub(crate) mod lagrange;
pub(crate) mod linearization;
pub mod model;
pub mod naming;
pub(crate) mod newton_euler;
pub mod params;
pub(crate) mod python;
pub(crate) mod regressor;
pub(crate) mod rigid;
pub mod skeleton;
pub mod standalone;
pub(crate) mod task_space;
pub(crate) mod urdf;
pub(crate) mod urdf_platform;
pub(crate) mod urdf_text;
/// The rules of parameter values, shared with the generated crate (one file, included).
#[path = "../../generated/src/values.rs"]
pub(crate) mod values;
pub(crate) mod vector;
pub mod workspace;

use std::time::{Duration, Instant};

use sha2::{Digest, Sha256};

pub use emit::{Argument, FunctionReport, OpCount, Sizes};
pub use model::{Model, ModelError};

/// Any failure of [`generate`].
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
pub enum Error {
    /// The model file is wrong.
    #[error(transparent)]
    #[diagnostic(transparent)]
    Model(#[from] ModelError),
    /// The model cannot be written as Rust.
    #[error(transparent)]
    Emit(#[from] emit::EmitError),
}

/// What a long generation reports as it goes, from the thread that did the work: the
/// functions are written on every core, so `function_written` is called from several at once.
/// Every method does nothing unless implemented.
pub trait Progress: Sync {
    /// The equations are derived: `nodes` expression nodes in `time`; `functions` are to be
    /// written.
    fn derived(&self, _model: &str, _nodes: usize, _functions: usize, _time: Duration) {}
    /// One function is written: its operation count and lines, and how long it took.
    fn function_written(&self, _name: &str, _ops: OpCount, _lines: usize, _time: Duration) {}
}

/// A [`Progress`] that reports nothing.
pub struct Quiet;

impl Progress for Quiet {}

/// Wall time of each stage of one generation.
#[derive(Clone, Copy, Debug, Default)]
pub struct Timings {
    /// Parsing and validating the model file.
    pub parse: Duration,
    /// Kinematics, energies, their derivatives and the recursions (`derive` in total).
    pub derive: Duration,
    /// Of `derive`: the kinematics alone.
    pub kinematics: Duration,
    /// Scheduling, writing and formatting (`emit` in total).
    pub emit: Duration,
    /// Of `emit`: formatting the items around the functions with prettyplease and laying out
    /// the file.
    pub format: Duration,
}

/// One generated module.
#[derive(Clone, Debug)]
pub struct Generated {
    /// The validated model.
    pub model: Model,
    /// The module's files (a folder inside `generated/src/models/`), byte-for-byte
    /// deterministic.
    pub files: Vec<emit::EmittedFile>,
    /// Operation and line counts per generated function.
    pub functions: Vec<FunctionReport>,
    /// Number of nodes the symbolic engine built.
    pub nodes: usize,
    /// The sizes the generated array types name.
    pub sizes: Sizes,
    /// The fields of `Params`, in order.
    pub params: Vec<params::Parameter>,
    /// Stage timings.
    pub timings: Timings,
}

/// Generates the module for the model text `text`; `path` is the model file's path relative to
/// the workspace root, as the banner and the error messages show it.
pub fn generate(text: &str, path: &str) -> Result<Generated, Error> {
    generate_in(text, path, std::path::Path::new("."))
}

/// [`generate`], looking up the URDF files the model names relative to `dir` (its folder).
pub fn generate_in(text: &str, path: &str, dir: &std::path::Path) -> Result<Generated, Error> {
    let command = format!("{} {path}", workspace::REGENERATE);
    generate_as(text, path, dir, &command)
}

/// [`generate_in`], with `command` as the banners' way to regenerate the module.
pub fn generate_as(
    text: &str,
    path: &str,
    dir: &std::path::Path,
    command: &str,
) -> Result<Generated, Error> {
    generate_reporting(text, path, dir, command, &Quiet)
}

/// [`generate_as`], telling `progress` how it goes.
pub fn generate_reporting(
    text: &str,
    path: &str,
    dir: &std::path::Path,
    command: &str,
    progress: &dyn Progress,
) -> Result<Generated, Error> {
    let start = Instant::now();
    let model = model::parse_in(text, path, dir)?;
    let parsed = Instant::now();
    let derivation = derivation::derive(&model);
    check::derived_equations(text, path, &model, &derivation)?;
    let derived = Instant::now();
    let functions = emit::function_count(&derivation);
    progress.derived(
        &model.name,
        derivation.arena.len(),
        functions,
        derived - parsed,
    );
    let hash = hex(&Sha256::digest(text.as_bytes()));
    let origin = emit::Origin {
        model_path: path.to_string(),
        command: command.to_string(),
        model_hash: hash,
    };
    let emitted = emit::emit(&model, &derivation, &origin, progress)?;
    let emitted_at = Instant::now();
    Ok(Generated {
        files: emitted.files,
        functions: emitted.functions,
        nodes: derivation.arena.len(),
        sizes: emitted.sizes,
        params: derivation.params.list().to_vec(),
        timings: Timings {
            parse: parsed - start,
            derive: derived - parsed,
            kinematics: derivation.kinematics_time,
            emit: emitted_at - derived,
            format: emitted.format_time,
        },
        model,
    })
}

impl Generated {
    /// Every file's source, one after the other (`mod.rs` first): for searching the generated
    /// code as a whole.
    pub fn source(&self) -> String {
        self.files.iter().map(|f| f.source.as_str()).collect()
    }
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}
