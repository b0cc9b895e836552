//! What each generated function computes, takes and writes.

use proc_macro2::{Literal, TokenStream};
use quote::{format_ident, quote};

use super::schedule::Schedule;
use super::{Context, OpCount, doc, index};
use crate::expr::{Id, Symbol};
use crate::lagrange::Derivation;

/// Where the output of a function goes.
pub(super) enum Output {
    /// A returned scalar.
    Scalar(Id),
    /// `out[i] = ...`.
    Vector(&'static str, Vec<Id>),
    /// `out = H⁻¹ rhs` by an unrolled factorization of the symmetric `H` that skips its
    /// structural zeros.
    Solve {
        name: &'static str,
        matrix: Vec<Vec<Id>>,
        rhs: Vec<Id>,
    },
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
            Output::Solve { matrix, rhs, .. } => {
                let lower = matrix
                    .iter()
                    .enumerate()
                    .flat_map(|(i, row)| row[..=i].iter().copied());
                lower.chain(rhs.iter().copied()).collect()
            }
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
pub(super) enum Input {
    Coordinates,
    Speeds,
    Accelerations,
    Forces,
    Road,
    RoadRate,
}

pub(super) struct FunctionSpec {
    pub(super) name: &'static str,
    doc: &'static str,
    inputs: &'static [Input],
    outputs: Vec<Output>,
}

/// The code that writes one output, and what else the signature needs for it.
struct Written {
    /// The `&mut` argument it writes through, if any.
    argument: Option<TokenStream>,
    /// Whether the function returns the value.
    returns: bool,
    code: TokenStream,
    /// Operations beyond those of the scheduled expressions (the factorization's).
    ops: OpCount,
}

pub(super) fn specs(d: &Derivation) -> Vec<FunctionSpec> {
    use Input::*;
    vec![
        FunctionSpec {
            name: "mass_matrix",
            doc: "Mass matrix `H(q)` (paper eq. 34), symmetric positive definite away from Euler singularities.",
            inputs: &[Coordinates],
            outputs: vec![Output::Matrix {
                name: "h",
                rows: d.mass_matrix.clone(),
                symmetric: true,
            }],
        },
        FunctionSpec {
            name: "velocity_terms",
            doc: "Velocity terms `C(q, qd)` (paper eqs 35-37): Coriolis and centrifugal terms and the suspension dampers, which see the road rates.",
            inputs: &[Coordinates, Speeds, RoadRate],
            outputs: vec![Output::Vector("c", d.velocity_terms.clone())],
        },
        FunctionSpec {
            name: "gravity_terms",
            doc: "Gravity and stiffness terms `G(q)` (paper eq. 38): gravity and the suspension springs, which see the road heights.",
            inputs: &[Coordinates, Road],
            outputs: vec![Output::Vector("g", d.gravity_terms.clone())],
        },
        FunctionSpec {
            name: "platform_jacobian",
            doc: "Platform Jacobian `J_b` (paper eq. 32), 6 x N: `[v; ω] = J_b qd` with `v` the platform CM velocity and `ω` its angular velocity, both in the inertial frame. A force `F` at the CM and a torque `τ` (inertial frame) enter as `Q = J_bᵀ [F; τ]` (paper eq. 31). All zero on a fixed base.",
            inputs: &[Coordinates],
            outputs: vec![Output::Matrix {
                name: "jb",
                rows: d.platform_jacobian.clone(),
                symmetric: false,
            }],
        },
        FunctionSpec {
            name: "kinetic_energy",
            doc: "Kinetic energy `T(q, qd)` of the platform and every link (paper eqs 4-11).",
            inputs: &[Coordinates, Speeds],
            outputs: vec![Output::Scalar(d.kinetic_energy)],
        },
        FunctionSpec {
            name: "potential_energy",
            doc: "Potential energy `U(q)` of gravity and the suspension springs (paper eqs 12-16).",
            inputs: &[Coordinates, Road],
            outputs: vec![Output::Scalar(d.potential_energy)],
        },
        FunctionSpec {
            name: "dissipation",
            doc: "Rayleigh dissipation function `D(q, qd)` of the suspension dampers (paper eqs 17-20); the dampers dissipate power `2 D`.",
            inputs: &[Coordinates, Speeds, RoadRate],
            outputs: vec![Output::Scalar(d.dissipation)],
        },
        FunctionSpec {
            name: "dynamics_terms",
            doc: "`H`, `C` and `G` together (paper eq. 33), sharing every common subexpression: cheaper than the three functions one after the other.",
            inputs: &[Coordinates, Speeds, Road, RoadRate],
            outputs: vec![
                Output::Matrix {
                    name: "h",
                    rows: d.mass_matrix.clone(),
                    symmetric: true,
                },
                Output::Vector("c", d.velocity_terms.clone()),
                Output::Vector("g", d.gravity_terms.clone()),
            ],
        },
        FunctionSpec {
            name: "inverse_dynamics",
            doc: "Inverse dynamics: the generalized forces `tau = H qdd + C + G` (paper eq. 33) that give the accelerations `qdd`.",
            inputs: &[Coordinates, Speeds, Accelerations, Road, RoadRate],
            outputs: vec![Output::Vector("tau", d.inverse_dynamics.clone())],
        },
        FunctionSpec {
            name: "forward_dynamics",
            doc: "Forward dynamics: the accelerations `qdd = H⁻¹ (tau - C - G)` (paper eq. 33) under the generalized forces `tau` (see `generalized_forces` for a platform wrench). `H = Lᵀ D L` is factored by unrolled code, from the last coordinate to the first, that skips the structural zeros of `H`: the arms, which do not couple through `H`, factor without fill-in.",
            inputs: &[Coordinates, Speeds, Forces, Road, RoadRate],
            outputs: vec![Output::Solve {
                name: "qdd",
                matrix: d.mass_matrix.clone(),
                rhs: d.forward_rhs.clone(),
            }],
        },
    ]
}

impl Context<'_> {
    pub(super) fn function(&self, spec: &FunctionSpec) -> (TokenStream, OpCount) {
        let roots: Vec<Id> = spec.outputs.iter().flat_map(Output::roots).collect();
        let schedule = Schedule::new(self, roots);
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
                Input::Accelerations => ("qdd", quote!([f64; DOF])),
                Input::Forces => ("tau", quote!([f64; DOF])),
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
        let mut ret = quote!();
        let mut body = Vec::new();
        let mut ops = schedule.ops;
        for output in &spec.outputs {
            let written = self.output(output, &schedule);
            if let Some(out) = written.argument {
                args.push(out);
            }
            if written.returns {
                ret = quote!(-> f64);
            }
            body.push(written.code);
            ops = super::schedule::add_ops(ops, written.ops);
        }
        // The fused function takes every input and output; that is its point.
        let allow = if args.len() > 7 {
            quote!(#[allow(clippy::too_many_arguments)])
        } else {
            quote!()
        };
        let tokens = quote! {
            #doc
            #[inline]
            #allow
            pub fn #name(#(#args),*) #ret {
                #(#bindings)*
                #(#temporaries)*
                #(#body)*
            }
        };
        (tokens, ops)
    }

    fn output(&self, output: &Output, schedule: &Schedule) -> Written {
        match output {
            Output::Scalar(id) => {
                let e = schedule.expr(self, *id);
                Written {
                    argument: None,
                    returns: true,
                    code: e,
                    ops: OpCount::default(),
                }
            }
            Output::Solve { name, matrix, rhs } => {
                let out = format_ident!("{name}");
                let (code, ops) = super::factorization::solve(self, schedule, matrix, rhs, &out);
                Written {
                    argument: Some(quote!(#out: &mut [f64; DOF])),
                    returns: false,
                    code,
                    ops,
                }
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
                Written {
                    argument: Some(quote!(#out: &mut [f64; DOF])),
                    returns: false,
                    code: quote!(#(#statements)*),
                    ops: OpCount::default(),
                }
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
                Written {
                    argument: Some(quote!(#out: &mut [[f64; DOF]; #row_len])),
                    returns: false,
                    code: quote!(#(#statements)* #(#mirrored)*),
                    ops: OpCount::default(),
                }
            }
        }
    }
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
