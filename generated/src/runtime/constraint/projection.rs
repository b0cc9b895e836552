//! Drift: the projection of `(q, qd)` back on the constraint manifold, and the errors it
//! removes.
//!
//! Written by hand: in this crate only `src/models/` is generated.

use super::dynamics::{mass_matrix_of, multipliers};
use super::free_block::FreeBlock;
use super::{Constraint, ConstraintError, ConstraintRows, MAX_ROWS, constraint_rows};
use crate::Kinematics;

/// [`project`] moving only the coordinates `free` marks (the others prescribed, kept where
/// they are), in the metric of the free block of `H`.
#[allow(clippy::too_many_arguments)]
pub fn project_free<M, const N: usize, const R: usize, const F: usize>(
    p: &M::Params,
    q: &mut [f64; N],
    qd: &mut [f64; N],
    constraints: &[Constraint],
    free: &[bool; N],
    tolerance: f64,
    iterations: usize,
) -> Result<f64, ConstraintError>
where
    M: Kinematics<N, R, F>,
{
    for _ in 0..iterations {
        let rows = constraint_rows::<M, N, R, F>(p, q, qd, constraints)?;
        if largest(&rows.error[..rows.count]) <= tolerance {
            break;
        }
        let step = correction::<M, N, R, F>(p, q, &rows, &rows.error, free)?;
        for i in 0..N {
            q[i] -= step[i];
        }
    }
    let rows = constraint_rows::<M, N, R, F>(p, q, qd, constraints)?;
    let step = correction::<M, N, R, F>(p, q, &rows, &rows.rate, free)?;
    for i in 0..N {
        qd[i] -= step[i];
    }
    let rows = constraint_rows::<M, N, R, F>(p, q, qd, constraints)?;
    Ok(largest(&rows.error[..rows.count]))
}

/// The position and velocity errors of the constraints at `(q, qd)`: the largest translation
/// error (m), rotation error (rad) and velocity error (m/s or rad/s, `Jc qd`).
pub fn constraint_errors<M, const N: usize, const R: usize, const F: usize>(
    p: &M::Params,
    q: &[f64; N],
    qd: &[f64; N],
    constraints: &[Constraint],
) -> Result<(f64, f64, f64), ConstraintError>
where
    M: Kinematics<N, R, F>,
{
    let rows = constraint_rows::<M, N, R, F>(p, q, qd, constraints)?;
    let (mut translation, mut rotation, mut start) = (0.0f64, 0.0f64, 0);
    for constraint in constraints {
        for (i, e) in rows.error[start..start + constraint.kind.rows()]
            .iter()
            .enumerate()
        {
            if i < 3 {
                translation = translation.max(e.abs());
            } else {
                rotation = rotation.max(e.abs());
            }
        }
        start += constraint.kind.rows();
    }
    let rate = rows.rate[..rows.count]
        .iter()
        .fold(0.0f64, |m, x| m.max(x.abs()));
    Ok((translation, rotation, rate))
}

/// Puts `(q, qd)` back on the constraint manifold: Gauss–Newton steps `Δq = -H⁻¹Jcᵀ(Jc H⁻¹
/// Jcᵀ)⁻¹ e` until the position error is below `tolerance` (at most `iterations`), then
/// `qd -= H⁻¹Jcᵀ(Jc H⁻¹ Jcᵀ)⁻¹ Jc qd`. Returns the largest position error left.
#[allow(clippy::too_many_arguments)]
pub fn project<M, const N: usize, const R: usize, const F: usize>(
    p: &M::Params,
    q: &mut [f64; N],
    qd: &mut [f64; N],
    constraints: &[Constraint],
    tolerance: f64,
    iterations: usize,
) -> Result<f64, ConstraintError>
where
    M: Kinematics<N, R, F>,
{
    project_free::<M, N, R, F>(p, q, qd, constraints, &[true; N], tolerance, iterations)
}

fn largest(values: &[f64]) -> f64 {
    values.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// `H⁻¹ Jcᵀ (Jc H⁻¹ Jcᵀ)⁻¹ v` at `q` for the coordinates `free` marks (`H` and `Jc` restricted
/// to them): the smallest change (in the metric of `H`) that removes `v` from the constraint
/// rows. Not inlined: one copy of the mass matrix per model however many callers.
#[inline(never)]
fn correction<M, const N: usize, const R: usize, const F: usize>(
    p: &M::Params,
    q: &[f64; N],
    rows: &ConstraintRows<N>,
    v: &[f64; MAX_ROWS],
    free: &[bool; N],
) -> Result<[f64; N], ConstraintError>
where
    M: Kinematics<N, R, F>,
{
    let block = FreeBlock::new(&mass_matrix_of::<M, N, R, F>(p, q), free)?;
    let (free_rows, y) = block.rows(rows);
    let lambda = multipliers(&free_rows, &y, *v)?;
    let mut step = [0.0; N];
    for (r, &i) in block.coordinates().iter().enumerate() {
        step[i] = (0..rows.count).map(|k| y[k][r] * lambda[k]).sum();
    }
    Ok(step)
}
