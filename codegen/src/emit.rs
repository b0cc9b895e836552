//! Emission of the derived expressions as a flat, allocation-free Rust module.
//!
//! Each function is scheduled on its own: the nodes its outputs need, in id order (a valid
//! evaluation order, see [`crate::expr`]); a node used more than once becomes one `let`
//! temporary, a node used once is written inline where it is used. Output is formatted
//! in-process by prettyplease, so the same model gives the same bytes on every run.

use std::collections::{HashMap, HashSet};
use std::fmt;

use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};

use crate::diff::reachable_from;
use crate::expr::{Arena, Id, Node, Symbol};
use crate::lagrange::Derivation;
use crate::model::Model;

/// Operation counts of one generated function: every node is evaluated once.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct OpCount {
    /// Additions and subtractions.
    pub add: usize,
    /// Multiplications.
    pub mul: usize,
    /// Divisions.
    pub div: usize,
    /// Sine and cosine evaluations.
    pub trig: usize,
}

impl OpCount {
    /// Additions, multiplications and divisions together (trigonometric calls not included).
    pub fn arithmetic(&self) -> usize {
        self.add + self.mul + self.div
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

/// What one generated function costs.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FunctionReport {
    /// Function name.
    pub name: &'static str,
    /// Operation counts.
    pub ops: OpCount,
    /// Lines of the formatted function, signature and doc comment included.
    pub lines: usize,
}

/// Where the output of a function goes.
enum Output {
    /// A returned scalar.
    Scalar(Id),
    /// `out[i] = ...`.
    Vector(&'static str, Vec<Id>),
    /// `out[i][j] = ...`; a symmetric matrix has its lower half copied from the upper one.
    Matrix {
        name: &'static str,
        rows: Vec<Vec<Id>>,
        symmetric: bool,
    },
}

impl Output {
    fn roots(&self) -> Vec<Id> {
        match self {
            Output::Scalar(id) => vec![*id],
            Output::Vector(_, v) => v.clone(),
            Output::Matrix {
                rows, symmetric, ..
            } => rows
                .iter()
                .enumerate()
                .flat_map(|(i, row)| {
                    row.iter()
                        .enumerate()
                        .filter(move |(j, _)| !symmetric || *j >= i)
                        .map(|(_, &id)| id)
                })
                .collect(),
        }
    }
}

/// The inputs a generated function may take, in signature order.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Input {
    Coordinates,
    Speeds,
    Road,
    RoadRate,
}

struct FunctionSpec {
    name: &'static str,
    doc: &'static str,
    inputs: &'static [Input],
    output: Output,
}

fn specs(d: &Derivation) -> Vec<FunctionSpec> {
    use Input::*;
    vec![
        FunctionSpec {
            name: "mass_matrix",
            doc: "Mass matrix `H(q)` (paper eq. 34), symmetric positive definite away from Euler singularities.",
            inputs: &[Coordinates],
            output: Output::Matrix {
                name: "h",
                rows: d.mass_matrix.clone(),
                symmetric: true,
            },
        },
        FunctionSpec {
            name: "velocity_terms",
            doc: "Velocity terms `C(q, qd)` (paper eqs 35-37): Coriolis and centrifugal terms and the suspension dampers, which see the road rates.",
            inputs: &[Coordinates, Speeds, RoadRate],
            output: Output::Vector("c", d.velocity_terms.clone()),
        },
        FunctionSpec {
            name: "gravity_terms",
            doc: "Gravity and stiffness terms `G(q)` (paper eq. 38): gravity and the suspension springs, which see the road heights.",
            inputs: &[Coordinates, Road],
            output: Output::Vector("g", d.gravity_terms.clone()),
        },
        FunctionSpec {
            name: "platform_jacobian",
            doc: "Platform Jacobian `J_b` (paper eq. 32), 6 x N: `[v; ω] = J_b qd` with `v` the platform CM velocity and `ω` its angular velocity, both in the inertial frame. A force `F` at the CM and a torque `τ` (inertial frame) enter as `Q = J_bᵀ [F; τ]` (paper eq. 31). All zero on a fixed base.",
            inputs: &[Coordinates],
            output: Output::Matrix {
                name: "jb",
                rows: d.platform_jacobian.clone(),
                symmetric: false,
            },
        },
        FunctionSpec {
            name: "kinetic_energy",
            doc: "Kinetic energy `T(q, qd)` of the platform and every link (paper eqs 4-11).",
            inputs: &[Coordinates, Speeds],
            output: Output::Scalar(d.kinetic_energy),
        },
        FunctionSpec {
            name: "potential_energy",
            doc: "Potential energy `U(q)` of gravity and the suspension springs (paper eqs 12-16).",
            inputs: &[Coordinates, Road],
            output: Output::Scalar(d.potential_energy),
        },
        FunctionSpec {
            name: "dissipation",
            doc: "Rayleigh dissipation function `D(q, qd)` of the suspension dampers (paper eqs 17-20); the dampers dissipate power `2 D`.",
            inputs: &[Coordinates, Speeds, RoadRate],
            output: Output::Scalar(d.dissipation),
        },
    ]
}

/// A generated module and what its functions cost.
#[derive(Clone, Debug)]
pub struct Emitted {
    /// The formatted Rust source, banner included.
    pub source: String,
    /// One report per generated function, in file order.
    pub functions: Vec<FunctionReport>,
}

/// Failure to produce valid Rust; a bug in the generator, never a user error.
#[derive(Debug, thiserror::Error)]
#[error("the generator produced Rust that does not parse ({0}); please report this as a bug")]
pub struct EmitError(String);

/// Emits the module for `model`; `command_path` is the model file's path as the banner shows it,
/// `model_hash` the hash of its contents.
pub fn emit(
    model: &Model,
    derivation: &Derivation,
    command_path: &str,
    model_hash: &str,
) -> Result<Emitted, EmitError> {
    let context = Context::new(model, derivation);
    let mut items = Vec::new();
    let mut ops = Vec::new();
    for spec in specs(derivation) {
        let (tokens, count) = context.function(&spec);
        items.push(tokens);
        ops.push((spec.name, count));
    }
    let uses_trig = ops.iter().any(|(_, o)| o.trig > 0);
    let module = context.module(model, derivation, &items, uses_trig);
    let file: syn::File = syn::parse2(module).map_err(|e| EmitError(e.to_string()))?;
    let body = separate_items(&prettyplease::unparse(&file));
    let functions: Vec<FunctionReport> = ops
        .into_iter()
        .map(|(name, ops)| FunctionReport {
            name,
            ops,
            lines: function_lines(&body, name),
        })
        .collect();
    let banner = banner(model, derivation, command_path, model_hash, &functions);
    Ok(Emitted {
        source: format!("{banner}\n{body}"),
        functions,
    })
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

fn banner(
    model: &Model,
    d: &Derivation,
    command_path: &str,
    model_hash: &str,
    functions: &[FunctionReport],
) -> String {
    let mut lines = vec![
        format!(
            "// @generated by `cargo xtask gen {command_path}`. Do not edit this file by hand:"
        ),
        "// change the model file or the generator, then regenerate.".to_string(),
        format!("// Model: {command_path}, sha256 {model_hash}"),
        format!(
            "// Coordinates q (N = {}): {}",
            d.dof,
            model.coordinate_names().join(", ")
        ),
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
        "// Operation counts:".to_string(),
    ];
    for f in functions {
        lines.push(format!("//   {:<18} {}", f.name, f.ops));
    }
    lines.join("\n") + "\n"
}

/// Lines of the function `name` in formatted source: from its doc comment to its closing brace.
fn function_lines(source: &str, name: &str) -> usize {
    let lines: Vec<&str> = source.lines().collect();
    let signature = format!("pub fn {name}(");
    let Some(start) = lines.iter().position(|l| l.starts_with(&signature)) else {
        return 0;
    };
    let first = (0..start)
        .rev()
        .take_while(|&i| lines[i].starts_with("///"))
        .last()
        .unwrap_or(start);
    let end = (start..lines.len())
        .find(|&i| lines[i] == "}")
        .unwrap_or(start);
    end + 1 - first
}

/// Names and values shared by every function of the module.
struct Context<'a> {
    arena: &'a Arena,
    derivation: &'a Derivation,
    coordinates: Vec<String>,
    corners: Vec<String>,
}

impl<'a> Context<'a> {
    fn new(model: &Model, derivation: &'a Derivation) -> Self {
        Context {
            arena: &derivation.arena,
            derivation,
            coordinates: model.coordinate_names(),
            corners: model.corners.iter().map(|c| c.name.clone()).collect(),
        }
    }

    fn symbol_name(&self, s: Symbol) -> String {
        match s {
            Symbol::Coordinate(i) => self.coordinates[i].clone(),
            Symbol::Speed(i) => format!("{}_dot", self.coordinates[i]),
            Symbol::Road(i) => format!("h_{}", self.corners[i]),
            Symbol::RoadRate(i) => format!("hd_{}", self.corners[i]),
            Symbol::Param(i) => self.derivation.params.list()[i].name.clone(),
        }
    }

    fn function(&self, spec: &FunctionSpec) -> (TokenStream, OpCount) {
        let schedule = Schedule::new(self, spec.output.roots());
        let name = format_ident!("{}", spec.name);
        let doc = doc(spec.doc);
        let used_params = schedule
            .symbols
            .iter()
            .any(|s| matches!(s, Symbol::Param(_)));
        let p = if used_params {
            format_ident!("p")
        } else {
            format_ident!("_p")
        };
        let mut args = vec![quote!(#p: &Params)];
        for input in spec.inputs {
            let (arg, ty) = match input {
                Input::Coordinates => ("q", quote!([f64; DOF])),
                Input::Speeds => ("qd", quote!([f64; DOF])),
                Input::Road => ("road", quote!([f64; CORNERS])),
                Input::RoadRate => ("road_rate", quote!([f64; CORNERS])),
            };
            let used = schedule
                .symbols
                .iter()
                .any(|s| input_of(*s) == Some(*input));
            let ident = if used {
                format_ident!("{arg}")
            } else {
                format_ident!("_{arg}")
            };
            args.push(quote!(#ident: &#ty));
        }
        let bindings = schedule.bindings(self);
        let temporaries = &schedule.statements;
        let (out_arg, ret, body_out) = self.output(spec, &schedule);
        if let Some(out) = out_arg {
            args.push(out);
        }
        let tokens = quote! {
            #doc
            #[inline]
            pub fn #name(#(#args),*) #ret {
                #(#bindings)*
                #(#temporaries)*
                #body_out
            }
        };
        (tokens, schedule.ops)
    }

    fn output(
        &self,
        spec: &FunctionSpec,
        schedule: &Schedule,
    ) -> (Option<TokenStream>, TokenStream, TokenStream) {
        match &spec.output {
            Output::Scalar(id) => {
                let e = schedule.expr(self, *id);
                (None, quote!(-> f64), e)
            }
            Output::Vector(name, entries) => {
                let out = format_ident!("{name}");
                let mut statements = Vec::new();
                if entries.iter().any(|&id| self.arena.is_zero(id)) {
                    statements.push(quote!(*#out = [0.0; DOF];));
                }
                for (i, &id) in entries.iter().enumerate() {
                    if !self.arena.is_zero(id) {
                        let e = schedule.expr(self, id);
                        let i = index(i);
                        statements.push(quote!(#out[#i] = #e;));
                    }
                }
                (
                    Some(quote!(#out: &mut [f64; DOF])),
                    quote!(),
                    quote!(#(#statements)*),
                )
            }
            Output::Matrix {
                name,
                rows,
                symmetric,
            } => {
                let out = format_ident!("{name}");
                let row_count = Literal::usize_unsuffixed(rows.len());
                let row_len = if *symmetric {
                    quote!(DOF)
                } else {
                    quote!(#row_count)
                };
                let mut statements = Vec::new();
                if rows.iter().flatten().any(|&id| self.arena.is_zero(id)) {
                    statements.push(quote!(*#out = [[0.0; DOF]; #row_len];));
                }
                let mut mirrored = Vec::new();
                for (i, row) in rows.iter().enumerate() {
                    for (j, &id) in row.iter().enumerate() {
                        if self.arena.is_zero(id) || (*symmetric && j < i) {
                            continue;
                        }
                        let e = schedule.expr(self, id);
                        let mirror = *symmetric && j > i;
                        let (i, j) = (index(i), index(j));
                        statements.push(quote!(#out[#i][#j] = #e;));
                        if mirror {
                            mirrored.push(quote!(#out[#j][#i] = #out[#i][#j];));
                        }
                    }
                }
                (
                    Some(quote!(#out: &mut [[f64; DOF]; #row_len])),
                    quote!(),
                    quote!(#(#statements)* #(#mirrored)*),
                )
            }
        }
    }

    fn module(
        &self,
        model: &Model,
        d: &Derivation,
        functions: &[TokenStream],
        uses_trig: bool,
    ) -> TokenStream {
        let model_type = format_ident!("{}", camel_case(&model.name));
        let module_doc = format!(
            " Explicit dynamics `H(q) qdd + C(q, qd) + G(q) = Q` of the model `{}` (paper eq. 33), generated from its model file.",
            model.name
        );
        let dof = index(d.dof);
        let corner_count = index(d.corners);
        let coordinates = &self.coordinates;
        let corners = &self.corners;
        let params = self.params_struct(model);
        let trig_import = if uses_trig {
            quote!(
                use crate::math::{cos, sin};
            )
        } else {
            quote!()
        };
        let signatures = trait_methods();
        let name = &model.name;
        quote! {
            #![doc = #module_doc]
            #trig_import
            use crate::Dynamics;

            /// Number of generalized coordinates N.
            pub const DOF: usize = #dof;
            /// Number of suspension corners, each with a road height and rate as inputs.
            pub const CORNERS: usize = #corner_count;
            /// Names of the generalized coordinates, in order.
            pub const COORDINATES: [&str; DOF] = [#(#coordinates),*];
            /// Names of the suspension corners, in the order of the road inputs.
            pub const CORNER_NAMES: [&str; CORNERS] = [#(#corners),*];

            #params

            /// The model as a type, for code generic over [`Dynamics`].
            #[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
            pub struct #model_type;

            #(#functions)*

            impl Dynamics<DOF, CORNERS> for #model_type {
                type Params = Params;
                const NAME: &'static str = #name;
                const COORDINATES: [&'static str; DOF] = COORDINATES;
                const CORNER_NAMES: [&'static str; CORNERS] = CORNER_NAMES;
                #signatures
            }
        }
    }

    fn params_struct(&self, model: &Model) -> TokenStream {
        let list = self.derivation.params.list();
        let fields: Vec<_> = list.iter().map(|p| format_ident!("{}", p.name)).collect();
        let docs: Vec<_> = list.iter().map(|p| doc(&p.doc)).collect();
        let values: Vec<_> = list.iter().map(|p| signed_literal(p.value)).collect();
        let names: Vec<&str> = list.iter().map(|p| p.name.as_str()).collect();
        let struct_doc = doc(if model.bake_parameters {
            "Model parameters: none at run time, every value is baked into the code (`bake_parameters = true`)."
        } else {
            "Model parameters; `Default` holds the model file's values. Values that are exactly zero in the model are structural zeros, folded away, and have no field."
        });
        quote! {
            #struct_doc
            #[derive(Clone, Copy, Debug, PartialEq)]
            pub struct Params {
                #(#docs pub #fields: f64,)*
            }

            impl Default for Params {
                fn default() -> Self {
                    Params { #(#fields: #values,)* }
                }
            }

            impl crate::Parameters for Params {
                const NAMES: &'static [&'static str] = &[#(#names),*];

                fn get(&self, name: &str) -> Option<f64> {
                    match name {
                        #(#names => Some(self.#fields),)*
                        _ => None,
                    }
                }

                fn set(&mut self, name: &str, value: f64) -> bool {
                    match name {
                        #(#names => self.#fields = value,)*
                        _ => return false,
                    }
                    true
                }
            }
        }
    }
}

/// The trait's methods, each delegating to the module's function of the same name.
fn trait_methods() -> TokenStream {
    quote! {
        fn mass_matrix(p: &Params, q: &[f64; DOF], h: &mut [[f64; DOF]; DOF]) {
            mass_matrix(p, q, h)
        }
        fn velocity_terms(p: &Params, q: &[f64; DOF], qd: &[f64; DOF], road_rate: &[f64; CORNERS], c: &mut [f64; DOF]) {
            velocity_terms(p, q, qd, road_rate, c)
        }
        fn gravity_terms(p: &Params, q: &[f64; DOF], road: &[f64; CORNERS], g: &mut [f64; DOF]) {
            gravity_terms(p, q, road, g)
        }
        fn platform_jacobian(p: &Params, q: &[f64; DOF], jb: &mut [[f64; DOF]; 6]) {
            platform_jacobian(p, q, jb)
        }
        fn kinetic_energy(p: &Params, q: &[f64; DOF], qd: &[f64; DOF]) -> f64 {
            kinetic_energy(p, q, qd)
        }
        fn potential_energy(p: &Params, q: &[f64; DOF], road: &[f64; CORNERS]) -> f64 {
            potential_energy(p, q, road)
        }
        fn dissipation(p: &Params, q: &[f64; DOF], qd: &[f64; DOF], road_rate: &[f64; CORNERS]) -> f64 {
            dissipation(p, q, qd, road_rate)
        }
    }
}

fn input_of(s: Symbol) -> Option<Input> {
    match s {
        Symbol::Coordinate(_) => Some(Input::Coordinates),
        Symbol::Speed(_) => Some(Input::Speeds),
        Symbol::Road(_) => Some(Input::Road),
        Symbol::RoadRate(_) => Some(Input::RoadRate),
        Symbol::Param(_) => None,
    }
}

/// `two_puma` -> `TwoPuma`.
pub fn camel_case(name: &str) -> String {
    name.split('_')
        .filter(|w| !w.is_empty())
        .map(|w| {
            let mut c = w.chars();
            c.next()
                .map(|f| f.to_ascii_uppercase().to_string() + c.as_str())
                .unwrap_or_default()
        })
        .collect()
}

/// An integer literal without the `usize` suffix quote would give it.
fn index(i: usize) -> Literal {
    Literal::usize_unsuffixed(i)
}

/// A documentation attribute; the leading space makes `/// text` rather than `///text`.
fn doc(text: &str) -> TokenStream {
    let text = format!(" {text}");
    quote!(#[doc = #text])
}

fn signed_literal(x: f64) -> TokenStream {
    let lit = Literal::f64_unsuffixed(x.abs());
    if x < 0.0 { quote!(-#lit) } else { quote!(#lit) }
}

/// The evaluation plan of one function: which nodes get temporaries, in which order.
struct Schedule {
    temporaries: HashMap<Id, proc_macro2::Ident>,
    statements: Vec<TokenStream>,
    symbols: Vec<Symbol>,
    ops: OpCount,
}

impl Schedule {
    fn new(ctx: &Context, roots: Vec<Id>) -> Schedule {
        let arena = ctx.arena;
        let reachable = reachable_from(arena, &roots);
        let mut uses: HashMap<Id, usize> = HashMap::new();
        let mut powered: HashSet<Id> = HashSet::new();
        for &id in &reachable {
            for op in arena.operands(id) {
                *uses.entry(op).or_default() += 1;
            }
            if let Node::Product { factors, .. } = arena.node(id) {
                powered.extend(
                    factors
                        .iter()
                        .filter(|(_, e)| e.abs() >= 2)
                        .map(|&(b, _)| b),
                );
            }
        }
        for &r in &roots {
            *uses.entry(r).or_default() += 1;
        }
        let mut schedule = Schedule {
            temporaries: HashMap::new(),
            statements: Vec::new(),
            symbols: Vec::new(),
            ops: OpCount::default(),
        };
        let mut taken: HashSet<String> = HashSet::new();
        let mut counter = 0;
        for &id in &reachable {
            let node = arena.node(id);
            if let Node::Symbol(s) = node {
                schedule.symbols.push(*s);
                continue;
            }
            if matches!(node, Node::Const(_)) {
                continue;
            }
            schedule.ops = add_ops(schedule.ops, count(arena, id));
            let needs_temp = uses.get(&id).copied().unwrap_or(0) >= 2
                || powered.contains(&id)
                || matches!(node, Node::Sin(_) | Node::Cos(_));
            if !needs_temp {
                continue;
            }
            let name = temporary_name(ctx, id, &mut taken, &mut counter);
            let ident = format_ident!("{name}");
            let value = schedule.inline(ctx, id);
            schedule.statements.push(quote!(let #ident = #value;));
            schedule.temporaries.insert(id, ident);
        }
        schedule.symbols.sort();
        schedule.symbols.dedup();
        schedule
    }

    /// `let` bindings that give every input element the function reads a readable name.
    fn bindings(&self, ctx: &Context) -> Vec<TokenStream> {
        self.symbols
            .iter()
            .filter_map(|&s| {
                let name = format_ident!("{}", ctx.symbol_name(s));
                let source = match s {
                    Symbol::Coordinate(i) => {
                        let i = index(i);
                        quote!(q[#i])
                    }
                    Symbol::Speed(i) => {
                        let i = index(i);
                        quote!(qd[#i])
                    }
                    Symbol::Road(i) => {
                        let i = index(i);
                        quote!(road[#i])
                    }
                    Symbol::RoadRate(i) => {
                        let i = index(i);
                        quote!(road_rate[#i])
                    }
                    Symbol::Param(_) => return None,
                };
                Some(quote!(let #name = #source;))
            })
            .collect()
    }

    /// The expression for `id` where it is used: its temporary, its symbol, or the node inline.
    fn expr(&self, ctx: &Context, id: Id) -> TokenStream {
        if let Some(ident) = self.temporaries.get(&id) {
            return quote!(#ident);
        }
        match ctx.arena.node(id) {
            Node::Const(b) => signed_literal(Arena::number(*b)),
            Node::Symbol(_) => symbol_tokens(ctx, id),
            _ => self.inline(ctx, id),
        }
    }

    /// The expression as an operand of `*` or `/`: sums get parentheses.
    fn factor(&self, ctx: &Context, id: Id) -> TokenStream {
        let e = self.expr(ctx, id);
        let is_inline_sum =
            !self.temporaries.contains_key(&id) && matches!(ctx.arena.node(id), Node::Sum { .. });
        let is_negative_constant = ctx.arena.as_constant(id).is_some_and(|x| x < 0.0);
        if is_inline_sum || is_negative_constant {
            quote!((#e))
        } else {
            e
        }
    }

    /// The node itself, written out once.
    fn inline(&self, ctx: &Context, id: Id) -> TokenStream {
        match ctx.arena.node(id) {
            Node::Const(_) | Node::Symbol(_) => self.expr(ctx, id),
            Node::Sin(a) => {
                let a = self.expr(ctx, *a);
                quote!(sin(#a))
            }
            Node::Cos(a) => {
                let a = self.expr(ctx, *a);
                quote!(cos(#a))
            }
            Node::Sum { constant, terms } => {
                let mut out = TokenStream::new();
                for (k, &(t, c)) in terms.iter().enumerate() {
                    let c = Arena::number(c);
                    let magnitude = c.abs();
                    let term = if magnitude == 1.0 {
                        self.factor(ctx, t)
                    } else {
                        let lit = Literal::f64_unsuffixed(magnitude);
                        let f = self.factor(ctx, t);
                        quote!(#lit * #f)
                    };
                    out.extend(match (k == 0, c < 0.0) {
                        (true, false) => term,
                        (true, true) => quote!(-#term),
                        (false, false) => quote!(+ #term),
                        (false, true) => quote!(- #term),
                    });
                }
                let constant = Arena::number(*constant);
                if constant != 0.0 {
                    let lit = Literal::f64_unsuffixed(constant.abs());
                    out.extend(if constant < 0.0 {
                        quote!(- #lit)
                    } else {
                        quote!(+ #lit)
                    });
                }
                out
            }
            Node::Product {
                coefficient,
                factors,
            } => {
                let coefficient = Arena::number(*coefficient);
                let mut numerator: Vec<TokenStream> = Vec::new();
                if coefficient.abs() != 1.0 {
                    let lit = Literal::f64_unsuffixed(coefficient.abs());
                    numerator.push(quote!(#lit));
                }
                let mut denominator: Vec<TokenStream> = Vec::new();
                for &(base, e) in factors {
                    let f = self.factor(ctx, base);
                    let target = if e > 0 {
                        &mut numerator
                    } else {
                        &mut denominator
                    };
                    for _ in 0..e.unsigned_abs() {
                        target.push(f.clone());
                    }
                }
                let num = join_product(&numerator);
                let sign = if coefficient < 0.0 {
                    quote!(-)
                } else {
                    quote!()
                };
                match denominator.len() {
                    0 => quote!(#sign #num),
                    1 => {
                        let d = &denominator[0];
                        quote!(#sign #num / #d)
                    }
                    _ => {
                        let d = join_product(&denominator);
                        quote!(#sign #num / (#d))
                    }
                }
            }
        }
    }
}

/// `a * b * c`, or `1.0` for no factors.
fn join_product(factors: &[TokenStream]) -> TokenStream {
    if factors.is_empty() {
        return quote!(1.0);
    }
    let first = &factors[0];
    let rest = &factors[1..];
    quote!(#first #(* #rest)*)
}

fn symbol_tokens(ctx: &Context, id: Id) -> TokenStream {
    let Node::Symbol(s) = ctx.arena.node(id) else {
        unreachable!("symbol_tokens on a non-symbol")
    };
    let name = format_ident!("{}", ctx.symbol_name(*s));
    match s {
        Symbol::Param(_) => quote!(p.#name),
        _ => quote!(#name),
    }
}

fn temporary_name(
    ctx: &Context,
    id: Id,
    taken: &mut HashSet<String>,
    counter: &mut usize,
) -> String {
    let arena = ctx.arena;
    let base = match arena.node(id) {
        Node::Sin(a) | Node::Cos(a) if matches!(arena.node(*a), Node::Symbol(_)) => {
            let Node::Symbol(s) = arena.node(*a) else {
                unreachable!()
            };
            let prefix = if matches!(arena.node(id), Node::Sin(_)) {
                "s"
            } else {
                "c"
            };
            Some(format!("{prefix}_{}", ctx.symbol_name(*s)))
        }
        _ => arena.hint_of(id).map(str::to_string),
    };
    let name = match base {
        Some(b) if !taken.contains(&b) => b,
        Some(b) => (2..)
            .map(|k| format!("{b}_{k}"))
            .find(|n| !taken.contains(n))
            .unwrap_or_default(),
        None => loop {
            let n = format!("t{counter}");
            *counter += 1;
            if !taken.contains(&n) {
                break n;
            }
        },
    };
    taken.insert(name.clone());
    name
}

fn add_ops(a: OpCount, b: OpCount) -> OpCount {
    OpCount {
        add: a.add + b.add,
        mul: a.mul + b.mul,
        div: a.div + b.div,
        trig: a.trig + b.trig,
    }
}

/// The operations needed to evaluate one node from its operands.
fn count(arena: &Arena, id: Id) -> OpCount {
    match arena.node(id) {
        Node::Const(_) | Node::Symbol(_) => OpCount::default(),
        Node::Sin(_) | Node::Cos(_) => OpCount {
            trig: 1,
            ..OpCount::default()
        },
        Node::Sum { constant, terms } => OpCount {
            add: terms.len() - 1 + usize::from(Arena::number(*constant) != 0.0),
            mul: terms
                .iter()
                .filter(|&&(_, c)| Arena::number(c).abs() != 1.0)
                .count(),
            ..OpCount::default()
        },
        Node::Product {
            coefficient,
            factors,
        } => {
            let up: u32 = factors
                .iter()
                .filter(|f| f.1 > 0)
                .map(|f| f.1.unsigned_abs())
                .sum();
            let down: u32 = factors
                .iter()
                .filter(|f| f.1 < 0)
                .map(|f| f.1.unsigned_abs())
                .sum();
            let scaled = u32::from(Arena::number(*coefficient).abs() != 1.0);
            let numerator_factors = up + scaled;
            OpCount {
                mul: (numerator_factors.saturating_sub(1) + down.saturating_sub(1)) as usize,
                div: usize::from(down > 0),
                ..OpCount::default()
            }
        }
    }
}
