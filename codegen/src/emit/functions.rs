//! How one generated function is written: its schedule, the statements of its outputs, its
//! signature, and the passes over its statements before they are printed.

use super::factorization::Factorization;
use super::ir::{self, Expr, Func, Index, Statement};
use super::schedule::Schedule;
use super::specs::{FunctionSpec, Input, Output, Shape};
use super::text::{WIDTH, render};
use super::{Argument, Context, OpCount};
use crate::expr::{Id, Symbol};

/// A function as written: its text, its cost and its signature.
pub(super) struct Written {
    /// From its doc comment to its closing brace.
    pub(super) text: String,
    /// Its operation count.
    pub(super) ops: OpCount,
    /// Its arguments after `p: &Params`, in order.
    pub(super) arguments: Vec<Argument>,
    /// Whether it returns an `f64`.
    pub(super) returns: bool,
    /// The functions of `crate::math` it calls, in the order of [`Func::ALL`].
    pub(super) calls: Vec<Func>,
}

/// The code that writes one output, and what else the signature needs for it.
struct WrittenOutput {
    /// The `&mut` arguments it writes through.
    arguments: Vec<Arg>,
    /// Whether the function returns the value.
    returns: bool,
    code: Vec<Statement>,
}

impl Context<'_> {
    /// The function's source text, with its operation count.
    pub(super) fn function(&self, spec: &FunctionSpec) -> Written {
        let roots: Vec<Id> = spec.outputs.iter().flat_map(Output::roots).collect();
        let computes_accelerations = spec
            .outputs
            .iter()
            .any(|o| matches!(o, Output::LinearizedSolve { .. }));
        let mut schedule = if computes_accelerations {
            Schedule::staged(self, roots)
        } else {
            Schedule::new(self, roots)
        };
        let used_params = schedule
            .symbols
            .iter()
            .any(|s| matches!(s, Symbol::Param(_)));
        let mut args = vec![Arg::input("p", "Params", used_params)];
        for input in spec.inputs {
            let (arg, ty) = match input {
                Input::Coordinates => ("q", "[f64; DOF]"),
                Input::Speeds => ("qd", "[f64; DOF]"),
                Input::Accelerations => ("qdd", "[f64; DOF]"),
                Input::Forces => ("tau", "[f64; DOF]"),
                Input::Road => ("road", "[f64; CORNERS]"),
                Input::RoadRate => ("road_rate", "[f64; CORNERS]"),
            };
            let used = schedule
                .symbols
                .iter()
                .any(|s| input_of(*s) == Some(*input));
            args.push(Arg::input(arg, ty, used));
        }
        let mut computed = schedule.bindings();
        computed.append(&mut schedule.statements);
        let mut returns = false;
        let mut written_code = Vec::new();
        for output in &spec.outputs {
            let written = self.output(output, &schedule);
            args.extend(written.arguments);
            returns |= written.returns;
            written_code.extend(written.code);
        }
        // Plain stores run as soon as their values are there (see `stores`); a solve or a
        // returned value reads the outputs it computes, so those stay where they are.
        let plain = spec.outputs.iter().all(|o| {
            matches!(
                o,
                Output::Vector(..) | Output::Array { .. } | Output::Matrix { .. }
            )
        });
        let body = if plain {
            super::stores::early(computed, written_code)
        } else {
            computed.into_iter().chain(written_code).collect()
        };
        let mut out = String::new();
        for line in spec.doc.lines() {
            out.push_str(&format!("/// {line}\n"));
        }
        out.push_str("#[inline]\n");
        // The fused function takes every input and output; that is its point.
        if args.len() > 7 {
            out.push_str("#[allow(clippy::too_many_arguments)]\n");
        }
        // A solve's loop over the columns reads and writes every row of its matrix at column
        // `j`, which an iterator over one row could not.
        if body_has_row_loops(&body) {
            out.push_str("#[allow(clippy::needless_range_loop)]\n");
        }
        let ret = if returns { " -> f64" } else { "" };
        let written: Vec<String> = args.iter().map(Arg::rust).collect();
        let one_line = format!("pub fn {}({}){ret} {{", spec.name, written.join(", "));
        if one_line.len() <= WIDTH {
            out.push_str(&one_line);
            out.push('\n');
        } else {
            out.push_str(&format!("pub fn {}(\n", spec.name));
            for arg in &written {
                out.push_str(&format!("    {arg},\n"));
            }
            out.push_str(&format!("){ret} {{\n"));
        }
        let body = super::fused::body(super::scopes::bounded(body));
        render(&mut out, &body, 1);
        out.push_str("}\n");
        let mut calls = Vec::new();
        for statement in &body {
            statement.for_each_call(&mut |f| calls.push(f));
        }
        calls.sort();
        calls.dedup();
        Written {
            text: out,
            ops: ir::count_ops(&body, self.coordinates.len()),
            arguments: args.into_iter().skip(1).map(|a| a.argument).collect(),
            returns,
            calls,
        }
    }

    fn output(&self, output: &Output, schedule: &Schedule) -> WrittenOutput {
        match output {
            Output::Scalar(id) => WrittenOutput {
                arguments: Vec::new(),
                returns: true,
                code: vec![Statement::Return(schedule.expr(self, *id))],
            },
            Output::Solve { name, matrix, rhs } => {
                let (factors, mut code) = Factorization::emit(self, schedule, matrix);
                code.extend(self.vector_solve(&factors, schedule, rhs, name));
                WrittenOutput {
                    arguments: vec![Arg::output(name, "[f64; DOF]", true)],
                    returns: false,
                    code,
                }
            }
            Output::SolveAndFactor { matrix, rhs } => {
                let (factors, mut code) = Factorization::emit(self, schedule, matrix);
                code.extend(self.vector_solve(&factors, schedule, rhs, "qdd"));
                code.extend(factors.store("factor"));
                WrittenOutput {
                    arguments: vec![
                        Arg::output("qdd", "[f64; DOF]", true),
                        Arg::output("factor", "[[f64; DOF]; DOF]", true),
                    ],
                    returns: false,
                    code,
                }
            }
            Output::LinearizedSolve {
                matrix,
                rhs,
                partials,
                inverse,
            } => self.linearized_solve(schedule, matrix, rhs, partials, inverse),
            Output::Array { name, ty, entries } => {
                let code = entries
                    .iter()
                    .map(|(index, id)| {
                        let value = self.value(schedule, *id);
                        let index = index.iter().map(|&i| Index::At(i)).collect();
                        Statement::store(name, index, value)
                    })
                    .collect();
                // An array with no entry (no frames, no corners) is not written.
                WrittenOutput {
                    arguments: vec![Arg::output(name, ty, !entries.is_empty())],
                    returns: false,
                    code,
                }
            }
            Output::Vector(name, entries) => {
                // Every entry stored once, structural zeros included.
                let mut code = Vec::new();
                for (i, &id) in entries.iter().enumerate() {
                    let value = self.value(schedule, id);
                    code.push(Statement::store(name, vec![Index::At(i)], value));
                }
                WrittenOutput {
                    arguments: vec![Arg::output(name, "[f64; DOF]", true)],
                    returns: false,
                    code,
                }
            }
            Output::Matrix { name, rows, shape } => {
                let symmetric = *shape == Shape::Symmetric;
                let row_len = match shape {
                    Shape::Symmetric | Shape::Square => "DOF",
                    Shape::SixRows => "6",
                };
                // Every entry is stored once: no zeroing first, no copy read back for the
                // mirrored half (an entry written inline is named first, for both halves).
                let mut code = Vec::new();
                for (i, row) in rows.iter().enumerate() {
                    for (j, &id) in row.iter().enumerate() {
                        if symmetric && j < i {
                            continue;
                        }
                        let mut value = self.value(schedule, id);
                        let mirrored = symmetric && j > i;
                        if mirrored && !value.is_name() {
                            let local = schedule.fresh_name(&format!("{name}_{i}_{j}"));
                            code.push(Statement::bind(&local, value));
                            value = Expr::local(&local);
                        }
                        let entry = vec![Index::At(i), Index::At(j)];
                        if mirrored {
                            code.push(Statement::store(name, entry, value.clone()));
                            code.push(Statement::store(
                                name,
                                vec![Index::At(j), Index::At(i)],
                                value,
                            ));
                        } else {
                            code.push(Statement::store(name, entry, value));
                        }
                    }
                }
                WrittenOutput {
                    arguments: vec![Arg::output(name, &format!("[[f64; DOF]; {row_len}]"), true)],
                    returns: false,
                    code,
                }
            }
        }
    }

    /// The expression of an output entry: `0.0` for a structural zero.
    fn value(&self, schedule: &Schedule, id: Id) -> Expr {
        if self.arena.is_zero(id) {
            Expr::number(0.0)
        } else {
            schedule.expr(self, id)
        }
    }

    /// `out = H⁻¹ rhs` with the factors of `H`.
    fn vector_solve(
        &self,
        factors: &Factorization,
        schedule: &Schedule,
        rhs: &[Id],
        out: &'static str,
    ) -> Vec<Statement> {
        let rhs: Vec<Option<Expr>> = rhs
            .iter()
            .map(|&b| (!self.arena.is_zero(b)).then(|| schedule.expr(self, b)))
            .collect();
        let solved = factors.solve(&rhs, |k, x| {
            Statement::store(out, vec![Index::At(k)], Expr::local(x))
        });
        let mut code = solved.code;
        let zeros = solved
            .zeros
            .iter()
            .map(|&k| Statement::store(out, vec![Index::At(k)], Expr::number(0.0)));
        code.extend(zeros);
        code
    }

    /// The forward dynamics and its derivatives (see [`Output::LinearizedSolve`]): one
    /// factorization, one solve for `qdd`, then the partials evaluated at that `qdd` and one
    /// solve per column that is not structurally zero.
    fn linearized_solve(
        &self,
        schedule: &Schedule,
        matrix: &[Vec<Id>],
        rhs: &[Id],
        partials: &[(&'static str, Vec<Vec<Id>>)],
        inverse: &'static str,
    ) -> WrittenOutput {
        let n = rhs.len();
        let (factors, mut code) = Factorization::emit(self, schedule, matrix);
        code.extend(self.vector_solve(&factors, schedule, rhs, "qdd"));
        code.extend(schedule.deferred_bindings());
        code.extend(schedule.deferred.iter().cloned());
        let mut arguments = vec![Arg::output("qdd", "[f64; DOF]", true)];
        // Each matrix is written with its right-hand sides, then solved in place by a loop
        // over its columns (`solve_columns`): vector instructions, several columns at a time.
        for (name, rows) in partials {
            arguments.push(Arg::output(name, "[[f64; DOF]; DOF]", true));
            for (i, row) in rows.iter().enumerate() {
                for (j, &entry) in row.iter().enumerate() {
                    let value = if self.arena.is_zero(entry) {
                        Expr::number(0.0)
                    } else {
                        schedule.expr(self, entry).paren().minus()
                    };
                    code.push(Statement::store(
                        name,
                        vec![Index::At(i), Index::At(j)],
                        value,
                    ));
                }
            }
            code.extend(factors.solve_columns(name));
        }
        arguments.push(Arg::output(inverse, "[[f64; DOF]; DOF]", true));
        for i in 0..n {
            for j in 0..n {
                let value = Expr::number(if i == j { 1.0 } else { 0.0 });
                code.push(Statement::store(
                    inverse,
                    vec![Index::At(i), Index::At(j)],
                    value,
                ));
            }
        }
        code.extend(factors.solve_columns(inverse));
        WrittenOutput {
            arguments,
            returns: false,
            code,
        }
    }
}

/// An argument of a generated function, with whether its body reads or writes it (an unused
/// one is written `_name`, as Rust asks).
struct Arg {
    argument: Argument,
    used: bool,
}

impl Arg {
    fn input(name: &str, ty: &str, used: bool) -> Arg {
        Arg::new(name, ty, false, used)
    }

    fn output(name: &str, ty: &str, used: bool) -> Arg {
        Arg::new(name, ty, true, used)
    }

    fn new(name: &str, ty: &str, output: bool, used: bool) -> Arg {
        let argument = Argument {
            name: name.to_string(),
            ty: ty.to_string(),
            output,
        };
        Arg { argument, used }
    }

    /// `name: &ty`, `name: &mut ty`, `_name: ...` when unused.
    fn rust(&self) -> String {
        let a = &self.argument;
        let unused = if self.used { "" } else { "_" };
        let reference = if a.output { "&mut " } else { "&" };
        format!("{unused}{}: {reference}{}", a.name, a.ty)
    }
}

/// Whether a body has a solve's loop over the columns ([`Statement::ColumnLoop`]).
fn body_has_row_loops(body: &[Statement]) -> bool {
    body.iter().any(|s| match s {
        Statement::ColumnLoop(_) => true,
        Statement::Scope { body, .. } => body_has_row_loops(body),
        _ => false,
    })
}

fn input_of(s: Symbol) -> Option<Input> {
    match s {
        Symbol::Coordinate(_) => Some(Input::Coordinates),
        Symbol::Speed(_) => Some(Input::Speeds),
        Symbol::Road(_) => Some(Input::Road),
        Symbol::RoadRate(_) => Some(Input::RoadRate),
        Symbol::Acceleration(_) => Some(Input::Accelerations),
        Symbol::Force(_) => Some(Input::Forces),
        Symbol::Param(_) => None,
    }
}
