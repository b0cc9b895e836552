//! The derivation: everything a model's generated code is made of, assembled in one arena
//! (paper eq. 33 and what is built on it). The energies come from `lagrange`, the
//! recursions from `composite` and `newton_euler`, the task space,
//! derivatives and regressor from their modules; [`derive()`] puts them together in the order the
//! emitted code needs. Lagrange's equations themselves, which differentiate the kinetic energy
//! once per coordinate, are the recursions' cross-check: [`lagrangian`] adds them on request.

use crate::diff::gradient;
use crate::expr::{Arena, Id, Symbol};
use crate::kinematics;
use crate::lagrange::{SpringTerms, gravity_energy, kinetic_energy, mass_matrix, motion_tangent};
use crate::linearization::{InverseDynamicsDerivatives, inverse_dynamics_derivatives};
use crate::model::Model;
use crate::params::Parameters;

/// The derived equations of motion `H qdd + C + G = Q` (paper eq. 33) and the energies, as
/// expressions in one arena.
pub struct Derivation {
    /// The arena that holds every expression below.
    pub arena: Arena,
    /// The parameters the expressions refer to.
    pub params: Parameters,
    /// Number of generalized coordinates.
    pub dof: usize,
    /// Wall time of building the kinematics.
    pub kinematics_time: std::time::Duration,
    /// Number of suspension corners (road inputs).
    pub corners: usize,
    /// Mass matrix H (paper eq. 34), N x N, symmetric: `[i][j]` and `[j][i]` are the same node.
    pub mass_matrix: Vec<Vec<Id>>,
    /// Velocity terms C = C1 qd + C2 including the dampers (paper eqs 35-37).
    pub velocity_terms: Vec<Id>,
    /// The Coulomb friction of each coordinate's drive (part of `velocity_terms`).
    pub drive_friction: Vec<Id>,
    /// Gravity and spring terms G (paper eq. 38).
    pub gravity_terms: Vec<Id>,
    /// Platform Jacobian J_b, 6 x N (paper eq. 32).
    pub platform_jacobian: Vec<Vec<Id>>,
    /// Kinetic energy T (paper eqs 4-11).
    pub kinetic_energy: Id,
    /// Potential energy U of gravity and springs (paper eqs 12-16).
    pub potential_energy: Id,
    /// Rayleigh dissipation function D of the dampers (paper eqs 17-20).
    pub dissipation: Id,
    /// Inverse dynamics `τ = H qdd + C + G` in the accelerations `qdd` (symbols), by one
    /// Newton–Euler pass with gravity plus the suspension's terms.
    pub inverse_dynamics: Vec<Id>,
    /// The right-hand side `τ - C - G` of the forward dynamics `H qdd = τ - C - G`, in the
    /// generalized forces `τ` (symbols).
    pub forward_rhs: Vec<Id>,
    /// `∂τ/∂q` and `∂τ/∂qd` of `inverse_dynamics`, when the model asks for derivatives.
    pub derivatives: Option<InverseDynamicsDerivatives>,
    /// Named frames, centre of mass.
    pub task_space: crate::task_space::TaskSpace,
    /// The inverse dynamics regressor, when the model asks for it.
    pub regressor: Option<crate::regressor::Regressor>,
    /// The force of each corner's spring-damper on the platform along the vertical,
    /// `K δ + C δ̇` (paper eqs 15-18): the wheel's normal load; positive while it pushes up.
    pub wheel_loads: Vec<Id>,
    /// Per corner, `∂z_i/∂q`: the vertical row of the Jacobian of its upper point. The corner's
    /// part of `C + G` is `-(K δ + C δ̇) ∂z_i/∂q`, what a unilateral corner takes away when its
    /// wheel is off the road.
    pub corner_rows: Vec<Vec<Id>>,
    /// Per corner, `∂(f_i ∂z_i/∂q)/∂q` and `∂/∂qd` of its part of `-(C + G)` (`f_i` its load),
    /// when the model asks for derivatives: what a unilateral corner's wheel off the road takes
    /// out of the derivatives of the dynamics.
    pub corner_derivatives: Option<Vec<InverseDynamicsDerivatives>>,
    /// Whether the model's frames close loops (`closed_chains = true`): the forward dynamics
    /// and the frames' kinematics are then also generated in one function.
    pub closed_chains: bool,
}

/// Derives the equations of motion of a validated model.
pub fn derive(model: &Model) -> Derivation {
    let mut arena = Arena::new();
    let mut params = Parameters::new(model.bake_parameters);
    let start = std::time::Instant::now();
    let kin = kinematics::build(model, &mut arena, &mut params);
    let kinematics_time = start.elapsed();
    let n = model.dof();
    let bodies_energy = kinetic_energy(&mut arena, &kin.bodies);
    let springs = SpringTerms::build(model, &kin, &mut arena, &mut params);
    let drives = crate::drive_train::terms(&mut arena, &kin, n, model.friction_smoothing);
    let kinetic_energy = add_unless_zero(&mut arena, bodies_energy, drives.energy);
    let gravity_energy = gravity_energy(&mut arena, &kin.bodies);
    let potential_energy = arena.add(gravity_energy, springs.potential);
    let dissipation = add_unless_zero(&mut arena, springs.dissipation, drives.dissipation);

    let coordinates: Vec<Symbol> = (0..n).map(Symbol::Coordinate).collect();
    let speeds: Vec<Symbol> = (0..n).map(Symbol::Speed).collect();
    // H by composite bodies, C and the inverse dynamics by Newton–Euler: linear in the size of
    // the tree. Lagrange's equations, which differentiate T once per coordinate, are the
    // cross-check ([`lagrangian`]), built only where it is checked.
    let mut mass_matrix = crate::composite::mass_matrix(&mut arena, &kin, n);
    for &(i, armature) in &drives.diagonal {
        mass_matrix[i][i] = arena.add(mass_matrix[i][i], armature);
    }
    let dd_dqd = gradient(&mut arena, dissipation, &speeds);
    let rigid = crate::newton_euler::velocity_terms(&mut arena, &kin, n);
    let velocity_terms: Vec<Id> = (0..n)
        .map(|i| arena.sum(&[rigid[i], dd_dqd[i], drives.friction[i]]))
        .collect();
    // G: gravity from composite masses and first moments, the springs from their potential.
    let gravity = crate::composite::gravity_terms(&mut arena, &kin, n);
    let springs_gradient = gradient(&mut arena, springs.potential, &coordinates);
    let gravity_terms: Vec<Id> = (0..n)
        .map(|i| arena.add(gravity[i], springs_gradient[i]))
        .collect();
    let forward_rhs = forward_right_hand_side(&mut arena, &velocity_terms, &gravity_terms);
    // Inverse dynamics by one Newton–Euler pass with the accelerations and gravity, plus the
    // suspension's springs and dampers.
    let rigid_inverse = crate::newton_euler::inverse_dynamics(&mut arena, &kin, n);
    let inverse_dynamics: Vec<Id> = (0..n)
        .map(|i| {
            arena.sum(&[
                rigid_inverse[i],
                dd_dqd[i],
                springs_gradient[i],
                drives.friction[i],
                drives.inertial[i],
            ])
        })
        .collect();
    let derivatives = model
        .derivatives
        .then(|| inverse_dynamics_derivatives(&mut arena, &inverse_dynamics));
    // Task space last, so that its nodes and parameters come after the dynamics'.
    let task_space = crate::task_space::build(model, &kin, &mut arena, &mut params);
    let regressor = model
        .regressor
        .then(|| crate::regressor::build(model, &kin, &mut arena, &mut params, n));
    let wheel_loads = springs
        .corners
        .iter()
        .map(|&[k, c, deflection, rate]| {
            let spring = arena.mul(k, deflection);
            let damper = arena.mul(c, rate);
            arena.add(spring, damper)
        })
        .collect();
    let corner_rows: Vec<Vec<Id>> = kin
        .corner_heights
        .iter()
        .map(|&height| gradient(&mut arena, height, &coordinates))
        .collect();
    let corner_derivatives = model.derivatives.then(|| {
        corner_rows
            .iter()
            .zip(&wheel_loads)
            .map(|(row, &load)| {
                let terms: Vec<Id> = row.iter().map(|&r| arena.mul(load, r)).collect();
                inverse_dynamics_derivatives(&mut arena, &terms)
            })
            .collect()
    });
    Derivation {
        arena,
        params,
        dof: n,
        kinematics_time,
        corners: kin.corner_heights.len(),
        mass_matrix,
        velocity_terms,
        drive_friction: drives.friction.clone(),
        gravity_terms,
        platform_jacobian: kin.platform_jacobian,
        kinetic_energy,
        potential_energy,
        dissipation,
        inverse_dynamics,
        forward_rhs,
        derivatives,
        task_space,
        regressor,
        wheel_loads,
        corner_rows,
        corner_derivatives,
        closed_chains: model.closed_chains,
    }
}

/// `H` and `C` by Lagrange's equations (paper eqs 4-38): `H` as the Hessian of `T` in the rates,
/// `C = d/dt(∂T/∂qd) - ∂T/∂q + ∂D/∂qd` plus the drives' friction, added to `d`'s arena. The
/// cross-check of the recursions `derive` emits: equal to `mass_matrix` and `velocity_terms`.
/// It differentiates `T` once per coordinate, so it grows faster than the recursions; only the
/// tests build it.
pub fn lagrangian(d: &mut Derivation, model: &Model) -> (Vec<Vec<Id>>, Vec<Id>) {
    let n = d.dof;
    let arena = &mut d.arena;
    let coordinates: Vec<Symbol> = (0..n).map(Symbol::Coordinate).collect();
    let speeds: Vec<Symbol> = (0..n).map(Symbol::Speed).collect();
    let wrt: Vec<Symbol> = coordinates.iter().chain(&speeds).copied().collect();
    let grad_t = gradient(arena, d.kinetic_energy, &wrt);
    let (dt_dq, momenta) = grad_t.split_at(n);
    for (p, name) in momenta.iter().zip(model.coordinate_names()) {
        arena.hint(*p, format!("p_{name}"));
    }
    let h = mass_matrix(arena, momenta);
    let mut along_motion = motion_tangent(arena, n, d.corners);
    let dd_dqd = gradient(arena, d.dissipation, &speeds);
    let c = (0..n)
        .map(|i| {
            let dp_dt = along_motion.apply(arena, momenta[i]);
            arena.linear_combination(&[
                (dp_dt, 1.0),
                (dt_dq[i], -1.0),
                (dd_dqd[i], 1.0),
                (d.drive_friction[i], 1.0),
            ])
        })
        .collect();
    (h, c)
}

/// `a + b`, exactly `a` when `b` is zero (so that models without drives keep their nodes).
fn add_unless_zero(arena: &mut Arena, a: Id, b: Id) -> Id {
    if arena.is_zero(b) { a } else { arena.add(a, b) }
}

/// The right-hand side `τ - C - G` of the forward dynamics (paper eq. 33), in the symbols `τ`.
fn forward_right_hand_side(arena: &mut Arena, c: &[Id], g: &[Id]) -> Vec<Id> {
    (0..c.len())
        .map(|i| {
            let tau = arena.symbol(Symbol::Force(i));
            arena.linear_combination(&[(tau, 1.0), (c[i], -1.0), (g[i], -1.0)])
        })
        .collect()
}
