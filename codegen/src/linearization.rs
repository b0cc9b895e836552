//! Partial derivatives of the inverse dynamics: what a linearization of the equations of
//! motion (paper eq. 33) for model-predictive or LQR control is built from.
//!
//! `∂τ/∂q` and `∂τ/∂qd` come from forward-mode differentiation ([`Tangent`]) of the
//! inverse dynamics as it is emitted (the Newton–Euler recursion plus the suspension), one
//! direction per coordinate and one per speed. Each direction reaches only the nodes that depend
//! on its symbol, so an arm joint's column costs the recursion from that joint outwards and back,
//! not the whole tree, and the directions share every node they have in common. `∂τ/∂qdd` is the
//! mass matrix. The forward dynamics' derivatives follow from these where they are evaluated:
//! `∂qdd/∂x = -H⁻¹ ∂τ/∂x` at `qdd = H⁻¹ (τ - C - G)`, and `∂qdd/∂τ = H⁻¹`.

use crate::diff::Tangent;
use crate::expr::{Arena, Id, Symbol};

/// The Jacobians of the inverse dynamics `τ(q, qd, qdd)`, row `i` for `τ_i`, column `j` for the
/// coordinate or speed `j`; expressions in the accelerations `qdd` (symbols).
pub struct InverseDynamicsDerivatives {
    /// `∂τ/∂q`, N x N: `[i][j] = ∂τ_i/∂q_j`.
    pub wrt_coordinates: Vec<Vec<Id>>,
    /// `∂τ/∂qd`, N x N: `[i][j] = ∂τ_i/∂qd_j`.
    pub wrt_speeds: Vec<Vec<Id>>,
}

/// Differentiates the inverse dynamics `tau` (one expression per coordinate) with respect to
/// every coordinate and every speed.
pub fn inverse_dynamics_derivatives(arena: &mut Arena, tau: &[Id]) -> InverseDynamicsDerivatives {
    let n = tau.len();
    let jacobian = |arena: &mut Arena, symbol: fn(usize) -> Symbol| -> Vec<Vec<Id>> {
        let mut columns = Vec::with_capacity(n);
        for j in 0..n {
            let mut direction = Tangent::partial(arena, symbol(j));
            let column: Vec<Id> = tau.iter().map(|&t| direction.apply(arena, t)).collect();
            columns.push(column);
        }
        (0..n)
            .map(|i| (0..n).map(|j| columns[j][i]).collect())
            .collect()
    };
    InverseDynamicsDerivatives {
        wrt_coordinates: jacobian(arena, Symbol::Coordinate),
        wrt_speeds: jacobian(arena, Symbol::Speed),
    }
}
