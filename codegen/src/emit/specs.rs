//! What each generated function computes, takes and writes: its outputs (as nodes of the
//! derivation), its inputs, its documentation, and the file it goes in.

use crate::derivation::Derivation;
use crate::expr::Id;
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
    /// The nodes it writes.
    pub(super) fn roots(&self) -> Vec<Id> {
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
    pub(super) inputs: &'static [Input],
    pub(super) outputs: Vec<Output>,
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
