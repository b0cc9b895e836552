//! What each generated function computes, takes and writes.

use super::factorization::Factorization;
use super::ir::{self, Expr, Func, Index, Statement};
use super::schedule::Schedule;
use super::text::{WIDTH, render};
use super::{Argument, Context, OpCount};
use crate::derivation::Derivation;
use crate::expr::{Id, Symbol};
use crate::linearization::InverseDynamicsDerivatives;
use crate::task_space::FrameTerms;

/// Where the output of a function goes.
pub(super) enum Output {
    /// A returned scalar.
    Scalar(Id),
    /// `out[i] = ...`.
    Vector(&'static str, Vec<Id>),
    /// `out<index> = ...` for each `(index, value)`, `out` of type `&mut <ty>`: any fixed-size
    /// array (`[[f64; 3]; FRAMES]`, `[f64; CORNERS]`, ...).
    Array {
        name: &'static str,
        ty: &'static str,
        entries: Vec<(Vec<usize>, Id)>,
    },
    /// `out = H⁻¹ rhs` by an unrolled factorization of the symmetric `H` that skips its
    /// structural zeros.
    Solve {
        name: &'static str,
        matrix: Vec<Vec<Id>>,
        rhs: Vec<Id>,
    },
    /// [`Output::Solve`] into `qdd`, and the factors of `H` stored in `factor` (see
    /// `Factorization::store`) for more solves with the same `H`.
    SolveAndFactor { matrix: Vec<Vec<Id>>, rhs: Vec<Id> },
    /// `out[i][j] = ...`.
    Matrix {
        name: &'static str,
        rows: Vec<Vec<Id>>,
        shape: Shape,
    },
    /// `qdd = H⁻¹ rhs`, then for each partial `∂τ/∂x` (expressions in the accelerations,
    /// evaluated at that `qdd`) the matrix `-H⁻¹ ∂τ/∂x`, and `H⁻¹` itself: the forward
    /// dynamics and its derivatives, all from one factorization.
    LinearizedSolve {
        matrix: Vec<Vec<Id>>,
        rhs: Vec<Id>,
        partials: Vec<(&'static str, Vec<Vec<Id>>)>,
        inverse: &'static str,
    },
}

/// The shape of a matrix output.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(super) enum Shape {
    /// N x N and symmetric: the lower half is copied from the upper one.
    Symmetric,
    /// N x N.
    Square,
    /// 6 x N (the platform Jacobian).
    SixRows,
}

impl Output {
    fn roots(&self) -> Vec<Id> {
        match self {
            Output::Scalar(id) => vec![*id],
            Output::Vector(_, v) => v.clone(),
            Output::Array { entries, .. } => entries.iter().map(|&(_, id)| id).collect(),
            Output::Solve { matrix, rhs, .. } | Output::SolveAndFactor { matrix, rhs } => {
                let lower = matrix
                    .iter()
                    .enumerate()
                    .flat_map(|(i, row)| row[..=i].iter().copied());
                lower.chain(rhs.iter().copied()).collect()
            }
            Output::LinearizedSolve {
                matrix,
                rhs,
                partials,
                ..
            } => {
                let lower = matrix
                    .iter()
                    .enumerate()
                    .flat_map(|(i, row)| row[..=i].iter().copied());
                let partial_entries = partials.iter().flat_map(|(_, rows)| rows.iter().flatten());
                lower
                    .chain(rhs.iter().copied())
                    .chain(partial_entries.copied())
                    .collect()
            }
            Output::Matrix { rows, shape, .. } => rows
                .iter()
                .enumerate()
                .flat_map(|(i, row)| {
                    row.iter()
                        .enumerate()
                        .filter(move |(j, _)| *shape != Shape::Symmetric || *j >= i)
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
    pub(super) doc: &'static str,
    inputs: &'static [Input],
    outputs: Vec<Output>,
}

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

/// The functions of the equations of motion.
fn specs(d: &Derivation) -> Vec<FunctionSpec> {
    use Input::*;
    let specs = vec![
        FunctionSpec {
            name: "mass_matrix",
            doc: "Mass matrix `H(q)` (paper eq. 34), symmetric positive definite away from Euler singularities.",
            inputs: &[Coordinates],
            outputs: vec![Output::Matrix {
                name: "h",
                rows: d.mass_matrix.clone(),
                shape: Shape::Symmetric,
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
                shape: Shape::SixRows,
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
                    shape: Shape::Symmetric,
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
        FunctionSpec {
            name: "forward_dynamics_and_factor",
            doc: "`forward_dynamics` and the factors of its `H = Lᵀ D L` (unit lower `L`, factored from the last coordinate to the first, skipping the structural zeros): `factor[k][i] = L[k][i]` below the diagonal, `factor[k][k] = 1 / D[k]`, zeros above. More solves with the same `H` (`runtime::solve_with_factor`) then cost `DOF²` multiply-adds each: the `H⁻¹ Jcᵀ` of the constrained dynamics (`runtime::constrained_forward_dynamics`).",
            inputs: &[Coordinates, Speeds, Forces, Road, RoadRate],
            outputs: vec![Output::SolveAndFactor {
                matrix: d.mass_matrix.clone(),
                rhs: d.forward_rhs.clone(),
            }],
        },
        FunctionSpec {
            name: "suspension",
            doc: "The suspension's corners one by one: `loads[i] = K δ + C δ̇`, the force of corner `i`'s spring-damper on the platform along the vertical (paper eqs 15-18; `wheel_loads`), and `rows[i] = ∂z_i/∂q`, the vertical row of the Jacobian of its upper point. The corner's part of `C + G` is `-loads[i] rows[i]`: a unilateral corner whose wheel is off the road (its load would be negative) is taken out by adding `loads[i] rows[i]` to `C + G`, or `-loads[i] rows[i]` to `tau`.",
            inputs: &[Coordinates, Speeds, Road, RoadRate],
            outputs: vec![
                Output::Array {
                    name: "loads",
                    ty: "[f64; CORNERS]",
                    entries: indexed(&d.wheel_loads),
                },
                Output::Array {
                    name: "rows",
                    ty: "[[f64; DOF]; CORNERS]",
                    entries: indexed_rows(&d.corner_rows),
                },
            ],
        },
    ];
    specs
}

/// The files of a model's module other than its `mod.rs`, each with the functions it holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Part {
    /// H, C, G, J_b, the energies, inverse and forward dynamics.
    Dynamics,
    /// Named frames, centre of mass, wheel loads.
    Kinematics,
    /// The derivatives of the inverse and forward dynamics.
    Derivatives,
    /// The inverse dynamics regressor.
    Regressor,
}

impl Part {
    /// The file's name in the model's folder, without `.rs`.
    pub(super) fn module(self) -> &'static str {
        match self {
            Part::Dynamics => "dynamics",
            Part::Kinematics => "kinematics",
            Part::Derivatives => "derivatives",
            Part::Regressor => "regressor",
        }
    }

    /// The file's module documentation.
    pub(super) fn doc(self) -> &'static str {
        match self {
            Part::Dynamics => {
                "The equations of motion (paper eq. 33): `H`, `C`, `G`, `J_b`, the energies, the inverse and forward dynamics."
            }
            Part::Kinematics => {
                "The task space: the named frames' poses, Jacobians and bias accelerations, the centre of mass, the wheel loads."
            }
            Part::Derivatives => {
                "The partial derivatives of the inverse and forward dynamics, for linearization (MPC, LQR)."
            }
            Part::Regressor => {
                "The inverse dynamics regressor `tau = Y π`, for identification: `π` the standard parameters (`PARAMETER_NAMES`)."
            }
        }
    }
}

/// Every generated function, file by file.
pub(super) fn parts(d: &Derivation) -> Vec<(Part, Vec<FunctionSpec>)> {
    let mut parts = vec![
        (Part::Dynamics, specs(d)),
        (Part::Kinematics, task_space_specs(d)),
    ];
    if let Some(derivatives) = &d.derivatives {
        parts.push((Part::Derivatives, derivative_specs(d, derivatives)));
    }
    if let Some(regressor) = &d.regressor {
        parts.push((Part::Regressor, regressor_specs(regressor).into()));
    }
    parts
}

/// The regressor and the standard parameters it multiplies.
fn regressor_specs(r: &crate::regressor::Regressor) -> [FunctionSpec; 4] {
    use Input::*;
    [
        FunctionSpec {
            name: "inverse_dynamics_regressor",
            doc: "The inverse dynamics regressor: `tau = Y π` exactly (`inverse_dynamics` at the same inputs), `y[i][k] = ∂tau_i/∂π_k` with `π` the standard parameters in the order of `PARAMETER_NAMES`: per body its mass, first moment `m c` and inertia about its frame's origin (10), per corner `K`, `K l0` and `C`, per arm joint its armature, viscous damping and Coulomb friction. `standard_parameters` gives `π` of a `Params`.",
            inputs: &[Coordinates, Speeds, Accelerations, Road, RoadRate],
            outputs: vec![Output::Array {
                name: "y",
                ty: "[[f64; PARAMETERS]; DOF]",
                entries: indexed_rows(&r.columns),
            }],
        },
        FunctionSpec {
            name: "standard_parameters",
            doc: "The standard parameters `π` (`PARAMETER_NAMES`) of a `Params`: `m`, `m c`, `J = I_c + m (|c|² E - c cᵀ)` of each body, `K`, `K l0`, `C` of each corner, the drives of each joint.",
            inputs: &[],
            outputs: vec![Output::Array {
                name: "pi",
                ty: "[f64; PARAMETERS]",
                entries: indexed(&r.standard),
            }],
        },
        FunctionSpec {
            name: "base_regressor",
            doc: "The base regressor: `tau = Y_base β` with `β` the base parameters (`BASE_PARAMETER_NAMES`, each the combination of standard parameters that `BASE_PARAMETER_COMBINATIONS` writes out), the columns of `Y` that the motion can tell apart; full column rank over exciting motions, which least squares needs. The geometry is baked in: the fields `BASE_REGRESSOR_GEOMETRY` (joint origins, mounts, corner points, gravity) are taken at the model file's values whatever `p` holds, the geometry the combinations were found at; with another geometry, identify with `inverse_dynamics_regressor` and `standard_parameters`.",
            inputs: &[Coordinates, Speeds, Accelerations, Road, RoadRate],
            outputs: vec![Output::Array {
                name: "y",
                ty: "[[f64; BASE_PARAMETERS]; DOF]",
                entries: indexed_rows(&r.base_columns),
            }],
        },
        FunctionSpec {
            name: "base_parameters",
            doc: "The base parameters `β` (`BASE_PARAMETER_NAMES`) of a `Params`: `Y π = Y_base β` at the model file's geometry (`BASE_REGRESSOR_GEOMETRY`), with the coefficients found there.",
            inputs: &[],
            outputs: vec![Output::Array {
                name: "beta",
                ty: "[f64; BASE_PARAMETERS]",
                entries: indexed(&r.base_values),
            }],
        },
    ]
}

/// `out[f][i]` for every frame `f` of `rows(f)` (a list of entries of one frame).
fn per_frame(
    d: &Derivation,
    entries: impl Fn(&FrameTerms) -> Vec<(Vec<usize>, Id)>,
) -> Vec<(Vec<usize>, Id)> {
    d.task_space
        .frames
        .iter()
        .enumerate()
        .flat_map(|(f, frame)| {
            entries(frame)
                .into_iter()
                .map(move |(index, id)| (prefixed(f, index), id))
        })
        .collect()
}

/// `index` with `first` in front of it.
fn prefixed(first: usize, index: Vec<usize>) -> Vec<usize> {
    let mut out = Vec::with_capacity(index.len() + 1);
    out.push(first);
    out.extend(index);
    out
}

fn indexed(values: &[Id]) -> Vec<(Vec<usize>, Id)> {
    values
        .iter()
        .enumerate()
        .map(|(i, &id)| (vec![i], id))
        .collect()
}

fn indexed_rows(rows: &[Vec<Id>]) -> Vec<(Vec<usize>, Id)> {
    rows.iter()
        .enumerate()
        .flat_map(|(i, row)| row.iter().enumerate().map(move |(j, &id)| (vec![i, j], id)))
        .collect()
}

/// The task-space functions: named frames, centre of mass, wheel loads.
fn task_space_specs(d: &Derivation) -> Vec<FunctionSpec> {
    use Input::*;
    let ts = &d.task_space;
    let position = || Output::Array {
        name: "position",
        ty: "[[f64; 3]; FRAMES]",
        entries: per_frame(d, |f| indexed(&f.position)),
    };
    let rotation = || Output::Array {
        name: "rotation",
        ty: "[[[f64; 3]; 3]; FRAMES]",
        entries: per_frame(d, |f| indexed_rows(&f.rotation.map(|r| r.to_vec()))),
    };
    let jacobian = || Output::Array {
        name: "jacobian",
        ty: "[[[f64; DOF]; 6]; FRAMES]",
        entries: per_frame(d, |f| indexed_rows(&f.jacobian)),
    };
    let bias = || Output::Array {
        name: "bias",
        ty: "[[f64; 6]; FRAMES]",
        entries: per_frame(d, |f| indexed(&f.bias)),
    };
    let com = || Output::Array {
        name: "com",
        ty: "[f64; 3]",
        entries: indexed(&ts.com),
    };
    let com_jacobian = || Output::Array {
        name: "com_jacobian",
        ty: "[[f64; DOF]; 3]",
        entries: indexed_rows(&ts.com_jacobian),
    };
    let com_bias = || Output::Array {
        name: "com_bias",
        ty: "[f64; 3]",
        entries: indexed(&ts.com_bias),
    };
    let momentum_jacobian = || Output::Array {
        name: "momentum_jacobian",
        ty: "[[f64; DOF]; 3]",
        entries: indexed_rows(&ts.angular_momentum_jacobian),
    };
    let momentum_bias = || Output::Array {
        name: "momentum_bias",
        ty: "[f64; 3]",
        entries: indexed(&ts.angular_momentum_bias),
    };
    let corners: Vec<Vec<Id>> = ts.corner_points.iter().map(|p| p.to_vec()).collect();
    let points = || Output::Array {
        name: "points",
        ty: "[[f64; 3]; CORNERS]",
        entries: indexed_rows(&corners),
    };
    let mut specs = vec![
        FunctionSpec {
            name: "frame_poses",
            doc: "Pose of every named frame (`FRAME_NAMES`): `position[f]` its origin in the inertial frame, `rotation[f]` its axes in inertial coordinates (column `k` is axis `k`), so a point `r` of the frame is at `position[f] + rotation[f] r`.",
            inputs: &[Coordinates],
            outputs: vec![position(), rotation()],
        },
        FunctionSpec {
            name: "frame_jacobians",
            doc: "Jacobian of every named frame, 6 x N: `[v; ω] = jacobian[f] qd`, rows 0-2 the linear velocity of its origin and rows 3-5 its angular velocity, both in inertial axes (Pinocchio's LOCAL_WORLD_ALIGNED).",
            inputs: &[Coordinates],
            outputs: vec![jacobian()],
        },
        FunctionSpec {
            name: "frame_velocities",
            doc: "`[v; ω] = J qd` of every named frame (linear velocity of the origin, angular velocity, inertial axes), without forming `J`.",
            inputs: &[Coordinates, Speeds],
            outputs: vec![Output::Array {
                name: "velocity",
                ty: "[[f64; 6]; FRAMES]",
                entries: per_frame(d, |f| indexed(&f.velocity)),
            }],
        },
        FunctionSpec {
            name: "frame_bias_accelerations",
            doc: "Bias acceleration `J̇ qd` of every named frame: the classical linear acceleration of its origin and its angular acceleration when `qdd = 0`, inertial axes, so that `[a; α] = J qdd + J̇ qd`.",
            inputs: &[Coordinates, Speeds],
            outputs: vec![bias()],
        },
        FunctionSpec {
            name: "frame_kinematics",
            doc: "`frame_poses`, `frame_jacobians` and `frame_bias_accelerations` in one call, sharing their subexpressions.",
            inputs: &[Coordinates, Speeds],
            outputs: vec![position(), rotation(), jacobian(), bias()],
        },
        FunctionSpec {
            name: "center_of_mass",
            doc: "Centre of mass of the whole system (platform and every link) in the inertial frame, its Jacobian (`ċ = com_jacobian qd`, 3 x N) and its bias acceleration `J̇_com qd` (`c̈` at `qdd = 0`).",
            inputs: &[Coordinates, Speeds],
            outputs: vec![com(), com_jacobian(), com_bias()],
        },
        FunctionSpec {
            name: "centroidal_angular_momentum",
            doc: "Angular momentum of the whole system about its centre of mass, inertial axes: `L_G = momentum_jacobian qd` (`A_G`, 3 x N, the angular rows of Pinocchio's centroidal momentum matrix) and `momentum_bias = Ȧ_G qd`, so that `L̇_G = A_G qdd + Ȧ_G qd`: with the centre of mass's acceleration, the net wrench on the system that the stability measures weigh.",
            inputs: &[Coordinates, Speeds],
            outputs: vec![momentum_jacobian(), momentum_bias()],
        },
        FunctionSpec {
            name: "corner_points",
            doc: "Each suspension corner's upper point in the inertial frame, m. Its spring-damper is vertical: the wheel touches the road straight below it, at the road's height.",
            inputs: &[Coordinates],
            outputs: vec![points()],
        },
        FunctionSpec {
            name: "balance_terms",
            doc: "What the stability measures need in one call, sharing their subexpressions: `center_of_mass`'s three outputs, `centroidal_angular_momentum`'s two, `corner_points` and the gravity vector of `Params`, m/s².",
            inputs: &[Coordinates, Speeds],
            outputs: vec![
                com(),
                com_jacobian(),
                com_bias(),
                momentum_jacobian(),
                momentum_bias(),
                points(),
                Output::Array {
                    name: "gravity",
                    ty: "[f64; 3]",
                    entries: indexed(&ts.gravity),
                },
            ],
        },
        FunctionSpec {
            name: "total_mass",
            doc: "Total mass of the platform and every link, kg.",
            inputs: &[],
            outputs: vec![Output::Scalar(ts.total_mass)],
        },
        FunctionSpec {
            name: "wheel_loads",
            doc: "Force of each corner's spring-damper on the platform along the vertical, `K δ + C δ̇` with the deflection `δ = l0 - (z - h)` (paper eqs 15-18): the wheel's normal load, N, positive while the spring pushes the platform upwards; a load that falls to zero or below means the wheel has left the ground, where the linear spring model no longer holds.",
            inputs: &[Coordinates, Speeds, Road, RoadRate],
            outputs: vec![Output::Array {
                name: "loads",
                ty: "[f64; CORNERS]",
                entries: indexed(&d.wheel_loads),
            }],
        },
    ];
    if d.closed_chains {
        specs.extend(closed_chain_specs(d, || {
            [position(), rotation(), jacobian(), bias()]
        }));
    }
    specs
}

/// With `closed_chains = true`: the forward dynamics and the frames' kinematics in one function,
/// what the constrained dynamics (`runtime::constrained_forward_dynamics`) evaluates at every
/// step, sharing the angles' sines and cosines. `frames` gives the four outputs of
/// `frame_kinematics`. (`dynamics_terms` with the frames, for a controller, was measured no
/// faster than the two calls: they share little else.)
fn closed_chain_specs(d: &Derivation, frames: impl Fn() -> [Output; 4]) -> [FunctionSpec; 1] {
    use Input::*;
    let with_frames = |mut outputs: Vec<Output>| {
        outputs.extend(frames());
        outputs
    };
    [FunctionSpec {
        name: "forward_dynamics_with_frames",
        doc: "`forward_dynamics_and_factor` and `frame_kinematics` in one call, sharing their subexpressions (generated with `closed_chains = true`): what the constrained dynamics of a loop between the frames needs at each evaluation (`runtime::constrained_forward_dynamics`).",
        inputs: &[Coordinates, Speeds, Forces, Road, RoadRate],
        outputs: with_frames(vec![Output::SolveAndFactor {
            matrix: d.mass_matrix.clone(),
            rhs: d.forward_rhs.clone(),
        }]),
    }]
}

/// The derivatives of the inverse and forward dynamics, for models that ask for them.
fn derivative_specs(d: &Derivation, derivatives: &InverseDynamicsDerivatives) -> Vec<FunctionSpec> {
    use Input::*;
    let corners = d.corner_derivatives.as_deref().unwrap_or_default();
    let per_corner =
        |part: fn(&InverseDynamicsDerivatives) -> &Vec<Vec<Id>>| -> Vec<(Vec<usize>, Id)> {
            corners
                .iter()
                .enumerate()
                .flat_map(|(i, c)| {
                    indexed_rows(part(c))
                        .into_iter()
                        .map(move |(at, id)| (prefixed(i, at), id))
                })
                .collect()
        };
    vec![
        FunctionSpec {
            name: "inverse_dynamics_derivatives",
            doc: "Inverse dynamics `tau = H qdd + C + G` and its partial derivatives: `dtau_dq[i][j] = ∂tau_i/∂q_j`, `dtau_dqd[i][j] = ∂tau_i/∂qd_j` and `dtau_dqdd = H`, at the road inputs given (parameters of the linearization point, not differentiated). By forward-mode differentiation of the Newton–Euler recursion, sharing its intermediates.",
            inputs: &[Coordinates, Speeds, Accelerations, Road, RoadRate],
            outputs: vec![
                Output::Vector("tau", d.inverse_dynamics.clone()),
                Output::Matrix {
                    name: "dtau_dq",
                    rows: derivatives.wrt_coordinates.clone(),
                    shape: Shape::Square,
                },
                Output::Matrix {
                    name: "dtau_dqd",
                    rows: derivatives.wrt_speeds.clone(),
                    shape: Shape::Square,
                },
                Output::Matrix {
                    name: "dtau_dqdd",
                    rows: d.mass_matrix.clone(),
                    shape: Shape::Symmetric,
                },
            ],
        },
        FunctionSpec {
            name: "forward_dynamics_derivatives",
            doc: "Forward dynamics `qdd = H⁻¹ (tau - C - G)` and its partial derivatives: `dqdd_dq[i][j] = ∂qdd_i/∂q_j`, `dqdd_dqd[i][j] = ∂qdd_i/∂qd_j` and `dqdd_dtau = H⁻¹`, at the road inputs given (parameters of the linearization point, not differentiated). From `∂qdd/∂x = -H⁻¹ ∂tau/∂x` with `∂tau/∂x` evaluated at the `qdd` just computed: one factorization of `H` serves the dynamics and every column.",
            inputs: &[Coordinates, Speeds, Forces, Road, RoadRate],
            outputs: vec![Output::LinearizedSolve {
                matrix: d.mass_matrix.clone(),
                rhs: d.forward_rhs.clone(),
                partials: vec![
                    ("dqdd_dq", derivatives.wrt_coordinates.clone()),
                    ("dqdd_dqd", derivatives.wrt_speeds.clone()),
                ],
                inverse: "dqdd_dtau",
            }],
        },
        FunctionSpec {
            name: "suspension_derivatives",
            doc: "Each corner's part of `-(C + G)`, `loads[i] rows[i]` (see `suspension`), differentiated: `dq[i][j][k] = ∂(loads[i] rows[i][j])/∂q_k` and `dqd[i][j][k]` by `qd_k`, at the road inputs given. A unilateral corner whose wheel is off the road takes its part out of the dynamics, and these out of their derivatives: with `tau` reduced by `loads[i] rows[i]`, `∂qdd/∂x` gains `-H⁻¹ dx[i]`.",
            inputs: &[Coordinates, Speeds, Road, RoadRate],
            outputs: vec![
                Output::Array {
                    name: "dq",
                    ty: "[[[f64; DOF]; DOF]; CORNERS]",
                    entries: per_corner(|c| &c.wrt_coordinates),
                },
                Output::Array {
                    name: "dqd",
                    ty: "[[[f64; DOF]; DOF]; CORNERS]",
                    entries: per_corner(|c| &c.wrt_speeds),
                },
            ],
        },
    ]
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
