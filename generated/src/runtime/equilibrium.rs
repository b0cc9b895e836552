//! Static equilibrium: the free coordinates at rest with gravity and springs balanced by the
//! applied forces, `G_f(q) = Q_f(q)`; with constraints, the other coordinates held by the forces
//! that balance them too.
//!
//! Written by hand: in this crate only `src/models/` is generated.

use core::fmt;

use nalgebra::{DMatrix, DVector};

use super::constraint::{Constraint, ConstraintError, ConstraintRows, MAX_ROWS, constraint_rows};
use super::{Applied, State};
use crate::{Dynamics, Kinematics, generalized_forces};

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
    /// The constraints' rows could not be formed (see [`ConstraintError`]).
    Constraint(ConstraintError),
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
            EquilibriumError::Constraint(e) => write!(f, "at rest: {e}"),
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
    let residual = |q: &[f64; N]| -> Result<DVector<f64>, EquilibriumError> {
        let unbalanced = unbalanced_forces::<M, N, R>(params, q, road, applied);
        Ok(DVector::from_iterator(
            free_index.len(),
            free_index.iter().map(|&i| unbalanced[i]),
        ))
    };
    let q = balance::<M, N, R>(params, guess.q, &free_index, road, residual)?;
    Ok(State { q, qd: [0.0; N] })
}

/// A constrained system at rest: what [`constrained_static_equilibrium`] finds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConstrainedEquilibrium<const N: usize> {
    /// The state at rest (every speed zero).
    pub state: State<N>,
    /// The generalized force each held coordinate needs to stay where it is (the joint torques
    /// that hold the arms); zero on the free coordinates.
    pub holding: [f64; N],
    /// The constraints' multipliers at rest (see [`crate::runtime::Constrained::lambda`]), the
    /// first `rows` used.
    pub lambda: [f64; MAX_ROWS],
    /// Rows of all constraints.
    pub rows: usize,
}

/// The static equilibrium of a system with constraints: the free coordinates (`free[i]`) balanced
/// as [`static_equilibrium`] balances them, and every other coordinate held where `guess.q`
/// puts it, by the generalized force [`ConstrainedEquilibrium::holding`] gives it. At rest,
///
/// ```text
/// G - Q = Jcᵀ λ + holding,   holding zero on the free coordinates,
/// ```
///
/// where the constraints' forces `λ` share the load between the held coordinates: of the `λ`
/// that could hold them, the one that leaves the smallest holding forces (least squares over the
/// held rows; the minimum-norm one when the constraints' internal wrench is free, so no
/// squeeze). The free rows balance with those constraint forces included (for a loop between
/// two hands of one platform, they add nothing there). The constraints are taken as they hold
/// at `guess.q`; [`crate::runtime::project_free`] puts a state back on them.
pub fn constrained_static_equilibrium<
    M: Kinematics<N, R, F>,
    const N: usize,
    const R: usize,
    const F: usize,
>(
    params: &M::Params,
    guess: &State<N>,
    free: &[bool; N],
    road: &[f64; R],
    applied: &Applied<N>,
    constraints: &[Constraint],
) -> Result<ConstrainedEquilibrium<N>, EquilibriumError> {
    let free_index: Vec<usize> = (0..N).filter(|&i| free[i]).collect();
    let at_rest = |q: &[f64; N]| -> Result<([f64; N], [f64; MAX_ROWS], usize), EquilibriumError> {
        let rows = constraint_rows::<M, N, R, F>(params, q, &[0.0; N], constraints)
            .map_err(EquilibriumError::Constraint)?;
        let unbalanced = unbalanced_forces::<M, N, R>(params, q, road, applied);
        let lambda = load_sharing(&rows, &unbalanced, free);
        let mut left = unbalanced;
        for (k, l) in lambda.iter().enumerate().take(rows.count) {
            for (x, j) in left.iter_mut().zip(&rows.jacobian[k]) {
                *x -= j * l;
            }
        }
        Ok((left, lambda, rows.count))
    };
    let residual = |q: &[f64; N]| -> Result<DVector<f64>, EquilibriumError> {
        let (left, _, _) = at_rest(q)?;
        Ok(DVector::from_iterator(
            free_index.len(),
            free_index.iter().map(|&i| left[i]),
        ))
    };
    let q = balance::<M, N, R>(params, guess.q, &free_index, road, residual)?;
    let (left, lambda, rows) = at_rest(&q)?;
    let holding = core::array::from_fn(|i| if free[i] { 0.0 } else { left[i] });
    Ok(ConstrainedEquilibrium {
        state: State { q, qd: [0.0; N] },
        holding,
        lambda,
        rows,
    })
}

/// `G(q) - Q(q)` at rest: what the applied forces leave of gravity and the springs.
fn unbalanced_forces<M: Dynamics<N, R>, const N: usize, const R: usize>(
    params: &M::Params,
    q: &[f64; N],
    road: &[f64; R],
    applied: &Applied<N>,
) -> [f64; N] {
    let mut g = [0.0; N];
    let mut jb = [[0.0; N]; 6];
    M::gravity_terms(params, q, road, &mut g);
    M::platform_jacobian(params, q, &mut jb);
    let forces = generalized_forces(&jb, &applied.joint, &applied.wrench);
    core::array::from_fn(|i| g[i] - forces[i])
}

/// The constraint forces `λ` that leave the held (not free) coordinates the smallest holding
/// forces: least squares of `Jc_hᵀ λ = (G - Q)_h`, minimum-norm among equals.
fn load_sharing<const N: usize>(
    rows: &ConstraintRows<N>,
    unbalanced: &[f64; N],
    free: &[bool; N],
) -> [f64; MAX_ROWS] {
    let held: Vec<usize> = (0..N).filter(|&i| !free[i]).collect();
    let mut lambda = [0.0; MAX_ROWS];
    if rows.count == 0 || held.is_empty() {
        return lambda;
    }
    let a = DMatrix::from_fn(held.len(), rows.count, |r, k| rows.jacobian[k][held[r]]);
    let b = DVector::from_iterator(held.len(), held.iter().map(|&i| unbalanced[i]));
    let svd = a.svd(true, true);
    let tolerance = 1e-12 * svd.singular_values.max();
    if let Ok(solution) = svd.solve(&b, tolerance) {
        lambda[..rows.count].copy_from_slice(solution.as_slice());
    }
    lambda
}

/// Newton's method on `residual` over the coordinates `free_index` lists, from `q`: minimum-norm
/// steps of at most [`MAX_STEP`], until the residual is below `1e-11` of the largest gravity
/// term at the start.
fn balance<M: Dynamics<N, R>, const N: usize, const R: usize>(
    params: &M::Params,
    mut q: [f64; N],
    free_index: &[usize],
    road: &[f64; R],
    residual: impl Fn(&[f64; N]) -> Result<DVector<f64>, EquilibriumError>,
) -> Result<[f64; N], EquilibriumError> {
    let scale = {
        let mut g = [0.0; N];
        M::gravity_terms(params, &q, road, &mut g);
        g.iter().fold(1.0f64, |m, x| m.max(x.abs()))
    };
    const MAX_ITERATIONS: usize = 100;
    let mut r = residual(&q)?;
    for iteration in 0..MAX_ITERATIONS {
        if r.amax() <= 1e-11 * scale {
            return Ok(q);
        }
        let h = 1e-6;
        let mut jacobian = DMatrix::<f64>::zeros(free_index.len(), free_index.len());
        for (column, &i) in free_index.iter().enumerate() {
            let (mut plus, mut minus) = (q, q);
            plus[i] += h;
            minus[i] -= h;
            jacobian.set_column(
                column,
                &((residual(&plus)? - residual(&minus)?) / (2.0 * h)),
            );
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
        r = residual(&q)?;
    }
    Err(EquilibriumError::NoConvergence {
        iterations: MAX_ITERATIONS,
        residual: r.amax(),
    })
}

/// The longest Newton step, rad or m.
const MAX_STEP: f64 = 0.2;
