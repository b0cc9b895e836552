//! The energies of the system and Lagrange's equations (paper eqs 1 and 4-38), which
//! [`crate::derivation::derive`] assembles with the recursions.
//!
//! `T` (kinetic energy), `U` (gravity and springs) and `D` (Rayleigh dissipation of the
//! dampers) are built from the kinematics and differentiated:
//!
//! - one reverse sweep over `T` gives every `∂T/∂q_i` and every momentum `p_i = ∂T/∂qd_i`;
//!   `H_ij = ∂p_i/∂qd_j` and `C_i = dp_i/dt|qdd=0 - ∂T/∂q_i + ∂D/∂qd_i` follow (one memoized
//!   forward sweep along the motion);
//! - `∂D/∂qd` and the springs' `∂U/∂q` by reverse sweeps.
//!
//! What is emitted takes H from composite rigid bodies ([`crate::composite`]), the rigid part of
//! C from the Newton–Euler recursion ([`crate::newton_euler`]) and G's gravity part from
//! composite first moments: the same quantities with every intermediate shared. The
//! differentiated versions stay in the [`crate::derivation::Derivation`] as the cross-check
//! the tests use.

use crate::diff::Tangent;
use crate::expr::{Arena, Id, Symbol};
use crate::kinematics::{Body, Kinematics};
use crate::model::Model;
use crate::params::Parameters;
use crate::vector;

/// `T = Σ ½ m v_c·v_c + ½ ωᵀ I ω` with `v_c = v + ω × c`, all in each body's frame
/// (paper eqs 4-11).
pub(crate) fn kinetic_energy(arena: &mut Arena, bodies: &[Body]) -> Id {
    let mut terms = Vec::with_capacity(2 * bodies.len());
    for body in bodies {
        let f = &body.frame;
        let swept = vector::cross(arena, &f.omega, &body.com);
        let v_com = vector::add(arena, &f.velocity, &swept);
        let speed_sq = vector::dot(arena, &v_com, &v_com);
        let spin = vector::quadratic_form(arena, &body.inertia, &f.omega);
        let translation = arena.power_product(0.5, &[(body.mass, 1), (speed_sq, 1)]);
        let rotation = arena.scale(spin, 0.5);
        terms.push(translation);
        terms.push(rotation);
    }
    arena.sum(&terms)
}

/// `U_g = -Σ m gᵀ p_c` (paper eqs 12-14).
pub(crate) fn gravity_energy(arena: &mut Arena, bodies: &[Body]) -> Id {
    let mut terms = Vec::with_capacity(bodies.len());
    for body in bodies {
        let f = &body.frame;
        let along = vector::dot(arena, &f.gravity_row, &body.com);
        let height = arena.add(f.gravity_height, along);
        terms.push(arena.power_product(-1.0, &[(body.mass, 1), (height, 1)]));
    }
    arena.sum(&terms)
}

/// The springs' potential energy and the dampers' dissipation function.
pub(crate) struct SpringTerms {
    /// The springs' potential energy `U_s`.
    pub(crate) potential: Id,
    /// The dampers' dissipation `D`.
    pub(crate) dissipation: Id,
    /// Per corner: stiffness, damping, deflection and its rate.
    pub(crate) corners: Vec<[Id; 4]>,
}

impl SpringTerms {
    /// `δ_i = l0_i - (z_i - h_i)` (paper eq. 15), `U_s = Σ ½ K_i δ_i²` (eq. 16),
    /// `D = Σ ½ C_i δ̇_i²` (eqs 17-18).
    pub(crate) fn build(
        model: &Model,
        kin: &Kinematics,
        arena: &mut Arena,
        params: &mut Parameters,
    ) -> SpringTerms {
        let mut potential = Vec::new();
        let mut dissipation = Vec::new();
        let mut corners = Vec::new();
        let mut along_motion = motion_tangent(arena, model.dof(), model.corners.len());
        for (i, (corner, &height)) in model.corners.iter().zip(&kin.corner_heights).enumerate() {
            let name = &corner.name;
            let stiffness = params.scalar(
                arena,
                &format!("{name}_stiffness"),
                corner.stiffness,
                &format!("spring stiffness at corner `{name}`, N/m"),
            );
            let damping = params.scalar(
                arena,
                &format!("{name}_damping"),
                corner.damping,
                &format!("damping at corner `{name}`, N s/m"),
            );
            let free_length = params.scalar(
                arena,
                &format!("{name}_free_length"),
                corner.free_length,
                &format!("free length of the spring at corner `{name}`, m"),
            );
            let road = arena.symbol(Symbol::Road(i));
            let deflection =
                arena.linear_combination(&[(free_length, 1.0), (height, -1.0), (road, 1.0)]);
            arena.hint(deflection, format!("deflection_{name}"));
            let rate = along_motion.apply(arena, deflection);
            arena.hint(rate, format!("deflection_rate_{name}"));
            corners.push([stiffness, damping, deflection, rate]);
            potential.push(arena.power_product(0.5, &[(stiffness, 1), (deflection, 2)]));
            dissipation.push(arena.power_product(0.5, &[(damping, 1), (rate, 2)]));
        }
        SpringTerms {
            potential: arena.sum(&potential),
            dissipation: arena.sum(&dissipation),
            corners,
        }
    }
}

/// The time derivative along the motion with `qdd = 0`: `q_i → qd_i`, `h_i → hd_i`.
pub(crate) fn motion_tangent(arena: &mut Arena, dof: usize, corners: usize) -> Tangent {
    let mut seeds = Vec::with_capacity(dof + corners);
    for i in 0..dof {
        seeds.push((Symbol::Coordinate(i), arena.symbol(Symbol::Speed(i))));
    }
    for i in 0..corners {
        seeds.push((Symbol::Road(i), arena.symbol(Symbol::RoadRate(i))));
    }
    Tangent::new(seeds)
}

/// `H_ij = ∂p_i/∂qd_j` (paper eq. 34), the upper half computed and mirrored.
#[allow(clippy::needless_range_loop)] // (i, j) and (j, i) are both written: indices read best.
pub(crate) fn mass_matrix(arena: &mut Arena, momenta: &[Id]) -> Vec<Vec<Id>> {
    let n = momenta.len();
    let zero = arena.zero();
    let mut h = vec![vec![zero; n]; n];
    for j in 0..n {
        let mut d_dqd_j = Tangent::partial(arena, Symbol::Speed(j));
        for i in 0..=j {
            let entry = d_dqd_j.apply(arena, momenta[i]);
            h[i][j] = entry;
            h[j][i] = entry;
        }
    }
    h
}
