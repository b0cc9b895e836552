//! Emission of the derived expressions as a flat, allocation-free Rust module.
//!
//! Each function is scheduled on its own: the nodes its outputs need, in id order (a valid
//! evaluation order, see [`crate::expr`]); a node used more than once becomes one `let`
//! temporary, a node used once is written inline where it is used. A function is written as a
//! list of statements of the IR (`ir`), on which the passes after the schedule work (stores,
//! scopes, multiply-adds, operation counts); it is printed once, in its final layout
//! (`text`). The few items around the functions (`Params`, constants, trait impls) are built
//! as tokens and formatted by prettyplease. Both are in-process and deterministic: the same
//! model gives the same bytes on every run. (Formatting everything through syn and prettyplease
//! took two thirds of the generator's time.)

mod c_abi;
mod factorization;
mod functions;
mod fused;
mod ir;
mod module;
mod names;
mod pairs;
mod rewrite;
mod schedule;
mod scopes;
mod specs;
mod stores;
mod text;

use std::fmt;

use proc_macro2::{Literal, TokenStream};
use quote::quote;

use crate::derivation::Derivation;
use crate::expr::{Arena, Symbol};
use crate::model::Model;
use specs::{FunctionSpec, Part, parts};

/// Operation counts of one generated function: every node is evaluated once.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct OpCount {
    /// Additions and subtractions.
    pub add: usize,
    /// Multiplications.
    pub mul: usize,
    /// Divisions.
    pub div: usize,
    /// Transcendental calls: sine and cosine (two for a `sincos`), and the `tanh` of a
    /// Coulomb friction.
    pub trig: usize,
}

impl OpCount {
    /// Additions, multiplications and divisions together (trigonometric calls not included).
    pub fn arithmetic(&self) -> usize {
        self.add + self.mul + self.div
    }

    /// Adds `times` times the operations of `other` (a loop's body).
    pub(crate) fn add_times(&mut self, other: OpCount, times: usize) {
        self.add += times * other.add;
        self.mul += times * other.mul;
        self.div += times * other.div;
        self.trig += times * other.trig;
    }
}

impl fmt::Display for OpCount {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{:>5} add {:>5} mul {:>3} div {:>3} sin/cos",
            self.add, self.mul, self.div, self.trig
        )
    }
}

/// What one generated function costs, and its signature (for the C and Python interfaces).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FunctionReport {
    /// Function name.
    pub name: &'static str,
    /// Operation counts.
    pub ops: OpCount,
    /// Lines of the formatted function, signature and doc comment included.
    pub lines: usize,
    /// Its documentation.
    pub doc: &'static str,
    /// Its arguments after `p: &Params`, in order.
    pub arguments: Vec<Argument>,
    /// Whether it returns an `f64` (an energy) rather than writing through its arguments.
    pub returns_scalar: bool,
}

/// The functions that solve with `H`, which loses rank at the platform's Euler singularity:
/// the C interface refuses them there (`SINGULAR`) and the Python bindings return NaN, rather
/// than finite garbage.
pub(crate) const SOLVES_WITH_H: [&str; 3] = [
    "forward_dynamics",
    "forward_dynamics_and_factor",
    "forward_dynamics_derivatives",
];

/// One argument of a generated function after `p`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Argument {
    /// Its name (`q`, `h`, `dqdd_dq`).
    pub name: String,
    /// Its Rust type without the reference: `[f64; DOF]`, `[[[f64; DOF]; 6]; FRAMES]`.
    pub ty: String,
    /// Whether the function writes it (`&mut`) rather than reads it.
    pub output: bool,
}

impl Argument {
    /// The array's dimensions, outermost first, with `DOF`, `CORNERS`, ... as `sizes` says.
    pub fn dimensions(&self, sizes: &dyn Fn(&str) -> Option<usize>) -> Vec<usize> {
        let mut dims = Vec::new();
        let mut ty = self.ty.as_str();
        while let Some(inner) = ty.strip_prefix('[').and_then(|t| t.strip_suffix(']')) {
            let Some((element, count)) = inner.rsplit_once("; ") else {
                break;
            };
            let count = count.parse().ok().or_else(|| sizes(count)).unwrap_or(0);
            dims.push(count);
            ty = element;
        }
        dims
    }
}

/// The sizes the generated array types name (`DOF`, `CORNERS`, ...).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Sizes {
    /// `DOF`: generalized coordinates.
    pub dof: usize,
    /// `CORNERS`: suspension corners.
    pub corners: usize,
    /// `FRAMES`: named frames.
    pub frames: usize,
    /// `PARAMETERS` and `BASE_PARAMETERS`, with a regressor.
    pub parameters: Option<(usize, usize)>,
}

impl Sizes {
    /// The sizes of `model` as derived.
    pub(crate) fn of(model: &Model, d: &Derivation) -> Sizes {
        Sizes {
            dof: d.dof,
            corners: d.corners,
            frames: model.frames.len(),
            parameters: d
                .regressor
                .as_ref()
                .map(|r| (r.names.len(), r.base.kept.len())),
        }
    }

    /// The size a constant of the generated code names, if it is one of them.
    pub fn size(&self, name: &str) -> Option<usize> {
        match name {
            "DOF" => Some(self.dof),
            "CORNERS" => Some(self.corners),
            "FRAMES" => Some(self.frames),
            "PARAMETERS" => self.parameters.map(|p| p.0),
            "BASE_PARAMETERS" => self.parameters.map(|p| p.1),
            _ => None,
        }
    }
}

/// One file of a generated model's folder.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct EmittedFile {
    /// Path inside `generated/src/models/`, such as `two_puma/dynamics.rs`.
    pub path: String,
    /// The formatted Rust source, banner included.
    pub source: String,
}

/// A generated module (a folder of files) and what its functions cost.
#[derive(Clone, Debug)]
pub struct Emitted {
    /// `<model>/mod.rs` (constants, `Params`, the model type, the trait impls), then one file
    /// per part: `dynamics.rs`, `kinematics.rs` and, with derivatives, `derivatives.rs`.
    pub files: Vec<EmittedFile>,
    /// One report per generated function, in file order.
    pub functions: Vec<FunctionReport>,
    /// Wall time of formatting the items around the functions and laying out the files.
    pub format_time: std::time::Duration,
    /// The sizes its array types name.
    pub sizes: Sizes,
}

/// The model cannot be written as Rust: a folded value overflowed, or (a generator bug) the
/// output does not parse.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
#[error("cannot emit the model: {0}")]
pub struct EmitError(String);

/// The text and operation count of each function of `specs`, in their order. The functions
/// are independent (each reads the shared arena and plans its own schedule), so they are
/// written on every core: the largest model's emission is most of the generator's time.
fn emit_all(
    context: &Context,
    specs: &[&FunctionSpec],
    progress: &dyn crate::Progress,
) -> Vec<functions::Written> {
    let write = |spec: &FunctionSpec| {
        let start = std::time::Instant::now();
        let written = context.function(spec);
        let lines = written.text.lines().count();
        progress.function_written(spec.name, written.ops, lines, start.elapsed());
        written
    };
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let threads = threads.min(specs.len()).max(1);
    if threads == 1 {
        return specs.iter().map(|spec| write(spec)).collect();
    }
    // Each thread takes the next function not yet taken: their sizes differ by a hundredfold.
    let next = std::sync::atomic::AtomicUsize::new(0);
    let mut done: Vec<(usize, functions::Written)> = std::thread::scope(|scope| {
        let workers: Vec<_> = (0..threads)
            .map(|_| {
                scope.spawn(|| {
                    let mut mine = Vec::new();
                    loop {
                        let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        let Some(spec) = specs.get(i) else {
                            return mine;
                        };
                        mine.push((i, write(spec)));
                    }
                })
            })
            .collect();
        workers
            .into_iter()
            .flat_map(|worker| match worker.join() {
                Ok(mine) => mine,
                // A panic while writing a function is a bug of the generator: pass it on.
                Err(panic) => std::panic::resume_unwind(panic),
            })
            .collect()
    });
    done.sort_by_key(|(i, _)| *i);
    done.into_iter().map(|(_, text)| text).collect()
}

/// Where a module comes from, as its banner says.
#[derive(Clone, Debug)]
pub struct Origin {
    /// The model file's path, as the banner shows it.
    pub model_path: String,
    /// The command that regenerates the module (`cargo xtask gen models/two_puma.toml`).
    pub command: String,
    /// The SHA-256 of the model file's text.
    pub model_hash: String,
}

/// How many functions [`emit`] writes for `derivation`.
pub(crate) fn function_count(derivation: &Derivation) -> usize {
    parts(derivation).iter().map(|(_, specs)| specs.len()).sum()
}

/// Emits the module for `model`, with banners that say where it comes from, telling `progress`
/// of each function as it is written.
pub fn emit(
    model: &Model,
    derivation: &Derivation,
    origin: &Origin,
    progress: &dyn crate::Progress,
) -> Result<Emitted, EmitError> {
    if derivation.arena.has_non_finite() {
        return Err(EmitError(
            "a value of the model overflows to a number that is not finite once folded; use smaller values or keep parameters as run-time fields".into(),
        ));
    }
    let context = Context::new(model, derivation);
    let folder = &model.name;
    let mut reports = Vec::new();
    let mut part_files = Vec::new();
    let mut modules = Vec::new();
    let parts = parts(derivation);
    let specs: Vec<&FunctionSpec> = parts.iter().flat_map(|(_, specs)| specs).collect();
    let mut texts = emit_all(&context, &specs, progress).into_iter();
    for (part, specs) in &parts {
        let mut functions = String::new();
        let mut part_reports = Vec::new();
        let mut calls = Vec::new();
        for spec in specs {
            let Some(written) = texts.next() else {
                unreachable!("emit_all returns one text per function")
            };
            functions.push_str(&written.text);
            calls.extend(written.calls.iter().copied());
            part_reports.push(FunctionReport {
                name: spec.name,
                ops: written.ops,
                // The text is the function from its doc comment to its closing brace.
                lines: written.text.lines().count(),
                doc: spec.doc,
                arguments: written.arguments,
                returns_scalar: written.returns,
            });
        }
        let names: Vec<&'static str> = specs.iter().map(|s| s.name).collect();
        modules.push((*part, names));
        let body = part_body(*part, &functions, &calls);
        let banner = banner(model, derivation, origin, &part_reports);
        part_files.push(EmittedFile {
            path: format!("{folder}/{}.rs", part.module()),
            source: crate::workspace::seal(&banner, &format!("\n{body}")),
        });
        reports.extend(part_reports);
    }
    if model.c_abi {
        let banner = banner(model, derivation, origin, &[]);
        let (header, layout) = c_abi::header(model, derivation, &reports);
        part_files.push(EmittedFile {
            path: format!("{folder}/c_abi.rs"),
            source: crate::workspace::seal(
                &banner,
                &format!("\n{}", c_abi::rust_module(model, &reports, &layout)),
            ),
        });
        part_files.push(EmittedFile {
            path: format!("{folder}/{folder}.h"),
            source: crate::workspace::seal(&banner, &format!("\n{header}")),
        });
    }
    let format_start = std::time::Instant::now();
    let tail = format_items(context.tail(model))?;
    // Import exactly the functions of crate::math that the module calls.
    let imports: Vec<&str> = ["cos", "mul_add", "sin", "sincos", "tanh"]
        .into_iter()
        .filter(|name| text::calls(&tail, name) > 0)
        .collect();
    let head = format_items(context.head(model, derivation, &imports))?;
    let mut declared = submodules(&modules);
    if model.c_abi {
        declared.push_str("pub mod c_abi;\n");
    }
    let body = separate_items(&format!("{head}{declared}{tail}"));
    let format_time = format_start.elapsed();
    let mut banner = banner(model, derivation, origin, &[]);
    let listed: Vec<String> = modules
        .iter()
        .map(|(part, _)| format!("{}.rs", part.module()))
        .collect();
    banner.push_str(&format!(
        "// Functions: in {}, each file with the operation counts of its own\n",
        listed.join(", ")
    ));
    let mut files = vec![EmittedFile {
        path: format!("{folder}/mod.rs"),
        source: crate::workspace::seal(&banner, &format!("\n{body}")),
    }];
    files.extend(part_files);
    Ok(Emitted {
        files,
        functions: reports,
        format_time,
        sizes: Sizes::of(model, derivation),
    })
}

/// A part's file after its banner: its documentation, what it uses of the model's module and of
/// `crate::math` (the functions its code `calls`), and its functions.
fn part_body(part: Part, functions: &str, calls: &[ir::Func]) -> String {
    let mut out = format!("//! {}\n\n", part.doc());
    out.push_str(&module_items_used(functions));
    let math: Vec<&str> = ir::Func::ALL
        .into_iter()
        .filter(|f| calls.contains(f))
        .map(ir::Func::name)
        .collect();
    out.push_str(&use_line("crate::math", &math));
    out.push('\n');
    out.push_str(&separate_items(functions));
    out
}

/// `functions` without their doc comments: what the code uses, not what the documentation
/// mentions.
fn code_of(functions: &str) -> String {
    functions
        .lines()
        .filter(|l| !l.trim_start().starts_with("///"))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The `use super::{...};` line of the model module's items (`DOF`, `Params`, ...) that the
/// code of `functions` names, nothing when it names none.
fn module_items_used(functions: &str) -> String {
    let code = code_of(functions);
    let used: Vec<&str> = [
        "BASE_PARAMETERS",
        "CORNERS",
        "DOF",
        "FRAMES",
        "PARAMETERS",
        "Params",
    ]
    .into_iter()
    .filter(|name| mentions(&code, name))
    .collect();
    use_line("super", &used)
}

/// `use path::name;` or `use path::{a, b};`, nothing for no name.
fn use_line(path: &str, names: &[&str]) -> String {
    match names {
        [] => String::new(),
        [one] => format!("use {path}::{one};\n"),
        many => format!("use {path}::{{{}}};\n", many.join(", ")),
    }
}

/// Whether `text` has `name` as a whole word.
fn mentions(text: &str, name: &str) -> bool {
    text.match_indices(name).any(|(i, _)| {
        let before = text[..i].chars().next_back();
        let after = text[i + name.len()..].chars().next();
        let word = |c: Option<char>| c.is_some_and(|c| c.is_alphanumeric() || c == '_');
        !word(before) && !word(after)
    })
}

/// `mod dynamics;` ... and the re-export of every function, so that they are the model
/// module's own (`two_puma::mass_matrix`).
fn submodules(modules: &[(Part, Vec<&'static str>)]) -> String {
    let mut out = String::new();
    for (part, names) in modules {
        let module = part.module();
        out.push_str(&format!("mod {module};\n"));
        let list = names.join(", ");
        let line = format!("pub use {module}::{{{list}}};");
        if line.len() <= text::WIDTH {
            out.push_str(&line);
            out.push('\n');
        } else {
            out.push_str(&format!("pub use {module}::{{\n"));
            for name in names {
                out.push_str(&format!("    {name},\n"));
            }
            out.push_str("};\n");
        }
    }
    out
}

/// The items of `tokens` as prettyplease formats them.
fn format_items(tokens: TokenStream) -> Result<String, EmitError> {
    let file: syn::File = syn::parse2(tokens).map_err(|e| {
        EmitError(format!(
            "the generator produced Rust that does not parse ({e}); please report this as a bug"
        ))
    })?;
    Ok(prettyplease::unparse(&file))
}

/// A blank line between top-level items, which prettyplease writes back to back.
fn separate_items(source: &str) -> String {
    let mut out = String::with_capacity(source.len() + 1024);
    let mut previous = "";
    for line in source.lines() {
        let item_ends = previous == "}" || (previous.ends_with(';') && !previous.starts_with(' '));
        let item_starts = !line.starts_with(' ') && !line.starts_with('}') && !line.is_empty();
        let same_group = previous.starts_with("use ") && line.starts_with("use ");
        if item_ends && item_starts && !same_group {
            out.push('\n');
        }
        out.push_str(line);
        out.push('\n');
        previous = line;
    }
    out
}

fn banner(model: &Model, d: &Derivation, origin: &Origin, functions: &[FunctionReport]) -> String {
    let mut lines = vec![
        format!(
            "// @generated by `{}`. Do not edit this file by hand:",
            origin.command
        ),
        "// change the model file or the generator, then regenerate.".to_string(),
        format!(
            "// Model: {}, sha256 {}",
            origin.model_path, origin.model_hash
        ),
        format!(
            "// Coordinates q (N = {}): {}",
            d.dof,
            model.coordinate_names().join(", ")
        ),
        urdf_notes(model)
            .iter()
            .map(|note| format!("// {note}"))
            .collect::<Vec<_>>()
            .join("\n"),
        format!(
            "// Road corners (R = {}): {}",
            d.corners,
            if model.corners.is_empty() {
                "none".to_string()
            } else {
                model
                    .corners
                    .iter()
                    .map(|c| c.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            }
        ),
        if model.bake_parameters {
            "// Parameters: baked in as constants (bake_parameters = true)".to_string()
        } else {
            format!(
                "// Parameters: {} fields of `Params`, structural zeros folded",
                d.params.list().len()
            )
        },
    ];
    lines.retain(|line| !line.is_empty());
    if !functions.is_empty() {
        lines.push("// Operation counts:".to_string());
    }
    let width = functions.iter().map(|f| f.name.len()).max().unwrap_or(0);
    for f in functions {
        lines.push(format!("//   {:<width$} {}", f.name, f.ops));
    }
    lines.join("\n") + "\n"
}

/// What a reader of the generated code needs to know of the URDF joints and the tree, each note
/// with its prefix (`URDF:`, `Tree:`): a coordinate whose name
/// is not the URDF joint's (`fr_hip_joint` for `FR_hip_joint`), each mimic joint and each joint
/// the model file locks, which are not coordinates.
pub(super) fn urdf_notes(model: &Model) -> Vec<String> {
    let mut notes = Vec::new();
    for arm in &model.arms {
        for joint in &arm.joints {
            let urdf = joint.urdf_name.as_deref().unwrap_or(&joint.name);
            match joint.drive {
                crate::model::Drive::Coordinate if urdf != joint.name => notes.push(format!(
                    "URDF: coordinate `{}_{}` is joint `{urdf}`",
                    arm.name, joint.name
                )),
                crate::model::Drive::Coordinate => {}
                crate::model::Drive::Mimic {
                    leader,
                    multiplier,
                    offset,
                } => notes.push(format!(
                    "URDF: joint `{urdf}` of arm `{}` is not a coordinate: it follows `{}_{}` as {multiplier:?} q + {offset:?} (<mimic>)",
                    arm.name, arm.name, arm.joints[leader].name
                )),
            }
        }
        for (urdf, value) in &arm.locked {
            notes.push(format!(
                "URDF: joint `{urdf}` of arm `{}` is not a coordinate: it is locked at {value:?} (`locked`)",
                arm.name
            ));
        }
        if !arm.held.is_empty() {
            let held: Vec<String> = arm
                .held
                .iter()
                .map(|(name, value)| format!("`{name}` at {value:?}"))
                .collect();
            notes.push(format!(
                "URDF: joints of arm `{}` held rigid, on no path to a tip (`others = \"locked\"`) or following a locked joint: {}",
                arm.name,
                held.join(", ")
            ));
        }
        if let Some(c) = arm.carrier {
            let carrier = &model.arms[c.arm];
            notes.push(format!(
                "Tree: arm `{}` is mounted on the link of `{}_{}` (a tree)",
                arm.name, carrier.name, carrier.joints[c.joint].name
            ));
        }
    }
    if let Some(urdf) = model.platform.as_ref().and_then(|p| p.urdf.as_ref()) {
        notes.push(format!(
            "URDF: the platform is link `{}` of {} with everything rigid to it; its frame (at the CM) has the link's axes, and the link's origin lies at {:?} in it",
            urdf.link, urdf.file, urdf.origin
        ));
        if !urdf.held.is_empty() {
            notes.push(format!(
                "URDF: the platform holds its moving joints rigid at zero: `{}`",
                urdf.held.join("`, `")
            ));
        }
    }
    notes
}

/// Names and values shared by every function of the module.
pub(super) struct Context<'a> {
    pub(super) arena: &'a Arena,
    pub(super) derivation: &'a Derivation,
    pub(super) coordinates: Vec<String>,
    pub(super) corners: Vec<String>,
    /// The name of each parameter, shared by every expression that reads it.
    params: Vec<ir::Name>,
    /// What could stand in for each node, for every function's rewrites.
    alternatives: rewrite::Alternatives,
}

impl<'a> Context<'a> {
    fn new(model: &Model, derivation: &'a Derivation) -> Self {
        Context {
            arena: &derivation.arena,
            derivation,
            coordinates: model.coordinate_names(),
            corners: model.corners.iter().map(|c| c.name.clone()).collect(),
            params: derivation
                .params
                .list()
                .iter()
                .map(|p| ir::Name::from(p.name.as_str()))
                .collect(),
            alternatives: rewrite::Alternatives::of(&derivation.arena),
        }
    }

    /// The field of `Params` a symbol reads, as an expression names it.
    pub(super) fn param_name(&self, s: Symbol) -> ir::Name {
        match s {
            Symbol::Param(i) => self.params[i].clone(),
            other => ir::Name::from(self.symbol_name(other)),
        }
    }

    pub(super) fn symbol_name(&self, s: Symbol) -> String {
        match s {
            Symbol::Coordinate(i) => self.coordinates[i].clone(),
            Symbol::Speed(i) => format!("{}_dot", self.coordinates[i]),
            Symbol::Road(i) => format!("h_{}", self.corners[i]),
            Symbol::RoadRate(i) => format!("hd_{}", self.corners[i]),
            Symbol::Param(i) => self.derivation.params.list()[i].name.clone(),
            Symbol::Acceleration(i) => format!("{}_ddot", self.coordinates[i]),
            Symbol::Force(i) => format!("tau_{}", self.coordinates[i]),
        }
    }
}

/// An integer literal without the `usize` suffix quote would give it.
pub(super) fn index(i: usize) -> Literal {
    Literal::usize_unsuffixed(i)
}

/// A documentation attribute; the leading space makes `/// text` rather than `///text`.
pub(super) fn doc(text: &str) -> TokenStream {
    let text = format!(" {text}");
    quote!(#[doc = #text])
}

pub(super) fn signed_literal(x: f64) -> TokenStream {
    let lit = Literal::f64_unsuffixed(x.abs());
    if x < 0.0 { quote!(-#lit) } else { quote!(#lit) }
}
