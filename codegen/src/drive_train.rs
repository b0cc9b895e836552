//! The joints' drives: rotor inertia (armature), viscous damping and Coulomb friction.
//!
//! Each joint of the tree adds `τ_joint = a qdd_j + d qd_j + f tanh(qd_j / v_s)` to its own
//! force, with `qd_j` the joint's rate (`multiplier · qd` for a mimic joint), projected onto its
//! coordinate like every joint force (`Sᵀ τ`). The armature is the rotor's kinetic energy
//! `½ a qd_j²` (so H gains `multiplier² a` on the coordinate's diagonal and the differentiated
//! Lagrangian sees it too), the damping a Rayleigh dissipation `½ d qd_j²` (so it enters `C`
//! through `∂D/∂qd` like the suspension's dampers), and the Coulomb friction, which no function
//! of the state dissipates, a generalized force of its own; its sign is smoothed by `tanh` so that
//! the equations stay differentiable (for the derivatives and for integrators).

use crate::expr::{Arena, Id, Symbol};
use crate::kinematics::Kinematics;
use crate::newton_euler::project;

/// What the drives add to the equations, as expressions.
pub struct DriveTerms {
    /// `Σ ½ a qd_j²`: the rotors' kinetic energy.
    pub energy: Id,
    /// `Σ ½ d qd_j²`: the viscous dissipation.
    pub dissipation: Id,
    /// Per coordinate: the Coulomb friction forces, projected.
    pub friction: Vec<Id>,
    /// Per coordinate: `Σ multiplier a qdd_j`, the rotors' inertial forces (in the acceleration
    /// symbols), projected.
    pub inertial: Vec<Id>,
    /// `(coordinate, multiplier² a)` for every joint with an armature: H's diagonal.
    pub diagonal: Vec<(usize, Id)>,
}

/// The drives' terms for the joints of `kin`, with the friction's smoothing rate `smoothing`.
pub fn terms(arena: &mut Arena, kin: &Kinematics, dof: usize, smoothing: f64) -> DriveTerms {
    let zero = arena.zero();
    let (mut energy, mut dissipation) = (Vec::new(), Vec::new());
    let (mut friction, mut inertial) = (vec![zero; dof], vec![zero; dof]);
    let mut diagonal = Vec::new();
    for joint in kin.tree.iter().filter_map(|f| f.joint.as_ref()) {
        let [armature, damping, coulomb] = joint.drive_train;
        let rate = joint.rate;
        if !arena.is_zero(armature) {
            energy.push(arena.power_product(0.5, &[(armature, 1), (rate, 2)]));
            let m = joint.multiplier;
            diagonal.push((joint.coordinate, arena.scale(armature, m * m)));
            let qdd = arena.symbol(Symbol::Acceleration(joint.coordinate));
            let own = arena.power_product(m, &[(armature, 1), (qdd, 1)]);
            project(arena, &mut inertial, joint, own);
        }
        if !arena.is_zero(damping) {
            dissipation.push(arena.power_product(0.5, &[(damping, 1), (rate, 2)]));
        }
        if !arena.is_zero(coulomb) {
            let scaled = arena.scale(rate, 1.0 / smoothing);
            let sign = arena.tanh(scaled);
            let own = arena.mul(coulomb, sign);
            project(arena, &mut friction, joint, own);
        }
    }
    DriveTerms {
        energy: arena.sum(&energy),
        dissipation: arena.sum(&dissipation),
        friction,
        inertial,
        diagonal,
    }
}
