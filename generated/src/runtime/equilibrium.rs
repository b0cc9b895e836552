//! Static equilibrium: the free coordinates at rest with gravity and springs balanced by the
//! applied forces, `G_f(q) = Q_f(q)`.

use core::fmt;

use nalgebra::{DMatrix, DVector};

use super::{Applied, State};
use crate::{Dynamics, generalized_forces};

/// Why no equilibrium was found.
#[derive(Clone, Debug, PartialEq)]
pub enum EquilibriumError {
    /// Newton's method did not converge from the initial guess.
    NoConvergence {
        /// Iterations taken.
        iterations: usize,
        /// Largest residual force left, N or N m.
        residual: f64,
    },
}

impl fmt::Display for EquilibriumError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EquilibriumError::NoConvergence {
                iterations,
                residual,
            } => write!(
                f,
                "no static equilibrium found after {iterations} Newton iterations (residual force {residual:e}); try a closer initial guess"
            ),
        }
    }
}

impl std::error::Error for EquilibriumError {}

/// Solves `G_f(q) = Q_f(q)` for the free coordinates (`free[i]`), starting from `guess.q`, with
/// every speed zero and the given road heights and applied forces.
///
/// Newton's method with a minimum-norm step (pseudo-inverse): a coordinate on which neither
/// gravity nor springs act (the platform's x, y and yaw on vertical springs) keeps its guess.
/// Steps are limited to 0.2 (rad or m) so the solution found is one near the guess; nothing
/// checks that it is stable.
pub fn static_equilibrium<M: Dynamics<N, R>, const N: usize, const R: usize>(
    params: &M::Params,
    guess: &State<N>,
    free: &[bool; N],
    road: &[f64; R],
    applied: &Applied<N>,
) -> Result<State<N>, EquilibriumError> {
    let free_index: Vec<usize> = (0..N).filter(|&i| free[i]).collect();
    let residual = |q: &[f64; N]| -> DVector<f64> {
        let mut g = [0.0; N];
        let mut jb = [[0.0; N]; 6];
        M::gravity_terms(params, q, road, &mut g);
        M::platform_jacobian(params, q, &mut jb);
        let forces = generalized_forces(&jb, &applied.joint, &applied.wrench);
        DVector::from_iterator(
            free_index.len(),
            free_index.iter().map(|&i| g[i] - forces[i]),
        )
    };
    let mut q = guess.q;
    let scale = {
        let mut g = [0.0; N];
        M::gravity_terms(params, &q, road, &mut g);
        g.iter().fold(1.0f64, |m, x| m.max(x.abs()))
    };
    const MAX_ITERATIONS: usize = 100;
    const MAX_STEP: f64 = 0.2;
    let mut r = residual(&q);
    for iteration in 0..MAX_ITERATIONS {
        if r.amax() <= 1e-11 * scale {
            return Ok(State { q, qd: [0.0; N] });
        }
        let h = 1e-6;
        let mut jacobian = DMatrix::<f64>::zeros(free_index.len(), free_index.len());
        for (column, &i) in free_index.iter().enumerate() {
            let (mut plus, mut minus) = (q, q);
            plus[i] += h;
            minus[i] -= h;
            jacobian.set_column(column, &((residual(&plus) - residual(&minus)) / (2.0 * h)));
        }
        let svd = jacobian.svd(true, true);
        let tolerance = 1e-9 * svd.singular_values.max();
        let Ok(step) = svd.solve(&r, tolerance) else {
            return Err(EquilibriumError::NoConvergence {
                iterations: iteration,
                residual: r.amax(),
            });
        };
        // Long steps are shortened, so Newton stays near the guess instead of jumping to a far
        // (possibly unstable) equilibrium such as an arm standing straight up.
        let shrink = (MAX_STEP / step.amax()).min(1.0);
        for (k, &i) in free_index.iter().enumerate() {
            q[i] -= shrink * step[k];
        }
        r = residual(&q);
    }
    Err(EquilibriumError::NoConvergence {
        iterations: MAX_ITERATIONS,
        residual: r.amax(),
    })
}
