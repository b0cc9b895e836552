//! The constrained dynamics: the Schur complement through the generated factors of `H`
//! (forward), and with some coordinates prescribed (hybrid), with the Delassus solve they share.
//!
//! Written by hand: in this crate only `src/models/` is generated.

use super::free_block::FreeBlock;
use super::{
    Constrained, Constraint, ConstraintError, ConstraintRows, FrameKinematics, MAX_ROWS,
    Stabilization, check_constraints, constraint_rows, dot, fill_rows,
};
use crate::Kinematics;
use crate::math::mul_add;

/// Constrained forward dynamics (see the module documentation): the accelerations and
/// constraint wrenches under the generalized forces `tau`. A caller that evaluates it often (an
/// integrator) keeps a [`ConstrainedWorkspace`] and calls [`constrained_forward_dynamics_in`],
/// which does not clear its buffers at every call (8 kB on two_puma6, about a twentieth of the
/// time).
#[allow(clippy::too_many_arguments)]
pub fn constrained_forward_dynamics<M, const N: usize, const R: usize, const F: usize>(
    p: &M::Params,
    q: &[f64; N],
    qd: &[f64; N],
    tau: &[f64; N],
    road: &[f64; R],
    road_rate: &[f64; R],
    constraints: &[Constraint],
    stabilization: Stabilization,
) -> Result<Constrained<N>, ConstraintError>
where
    M: Kinematics<N, R, F>,
{
    let mut workspace = ConstrainedWorkspace::new();
    constrained_forward_dynamics_in::<M, N, R, F>(
        &mut workspace,
        p,
        q,
        qd,
        tau,
        road,
        road_rate,
        constraints,
        stabilization,
    )
}

/// What [`constrained_forward_dynamics_in`] computes on the way to the accelerations, in the
/// caller's keeping so that no call clears or copies it: after a call, the state's frame
/// kinematics, the factors of its `H`, its constraint rows and its unconstrained accelerations
/// (each call overwrites every field it uses).
#[derive(Clone, Debug, PartialEq)]
pub struct ConstrainedWorkspace<const N: usize, const F: usize> {
    /// The frames' poses, Jacobians and `J̇ qd`.
    pub frames: FrameKinematics<N, F>,
    /// The factors of `H = Lᵀ D L` as the generated `forward_dynamics_and_factor` gives them.
    pub factor: [[f64; N]; N],
    /// The rows of the constraints.
    pub rows: ConstraintRows<N>,
    /// `H⁻¹ (tau - C - G)`: the accelerations without the constraints.
    pub unconstrained: [f64; N],
}

impl<const N: usize, const F: usize> ConstrainedWorkspace<N, F> {
    /// A workspace for a model of `N` coordinates and `F` frames, all zero.
    pub const fn new() -> Self {
        ConstrainedWorkspace {
            frames: FrameKinematics::ZERO,
            factor: [[0.0; N]; N],
            rows: ConstraintRows::ZERO,
            unconstrained: [0.0; N],
        }
    }
}

impl<const N: usize, const F: usize> Default for ConstrainedWorkspace<N, F> {
    fn default() -> Self {
        Self::new()
    }
}

/// [`constrained_forward_dynamics`] in the caller's `workspace`, which holds, after the call,
/// what it computed on the way (see [`ConstrainedWorkspace`]).
#[allow(clippy::too_many_arguments)]
#[inline(never)]
pub fn constrained_forward_dynamics_in<M, const N: usize, const R: usize, const F: usize>(
    workspace: &mut ConstrainedWorkspace<N, F>,
    p: &M::Params,
    q: &[f64; N],
    qd: &[f64; N],
    tau: &[f64; N],
    road: &[f64; R],
    road_rate: &[f64; R],
    constraints: &[Constraint],
    stabilization: Stabilization,
) -> Result<Constrained<N>, ConstraintError>
where
    M: Kinematics<N, R, F>,
{
    check_constraints::<F>(constraints)?;
    let ConstrainedWorkspace {
        frames,
        factor,
        rows,
        unconstrained,
    } = workspace;
    dynamics_with_frames::<M, N, R, F>(
        p,
        (q, qd, tau, road, road_rate),
        unconstrained,
        factor,
        frames,
    );
    fill_rows(frames, qd, constraints, rows);
    let count = rows.count;
    if !unconstrained
        .iter()
        .chain((0..N).map(|i| &factor[i][i]))
        .all(|x| x.is_finite())
    {
        // A singular H (an Euler singularity) divides by zero in the factorization.
        return Err(ConstraintError::SingularMassMatrix);
    }
    let (frequency, z) = (stabilization.frequency, stabilization.damping_ratio);
    let mut lambda = [0.0; MAX_ROWS];
    for (k, t) in lambda.iter_mut().enumerate().take(count) {
        let along = dot(&rows.jacobian[k], unconstrained);
        *t = -rows.bias[k]
            - 2.0 * z * frequency * rows.rate[k]
            - frequency * frequency * rows.error[k]
            - along;
    }
    let mut correction = [0.0; N];
    let (factor_flat, jacobian) = (factor.as_flattened(), rows.jacobian[..count].as_flattened());
    // One weld or less on the narrow rows, up to two welds on the wide ones.
    if count <= HALF_ROWS {
        let mut w = [[0.0; HALF_ROWS]; N];
        correct_through_factor(factor_flat, jacobian, &mut w, &mut lambda, &mut correction)?;
    } else {
        let mut w = [[0.0; MAX_ROWS]; N];
        correct_through_factor(factor_flat, jacobian, &mut w, &mut lambda, &mut correction)?;
    }
    let qdd: [f64; N] = core::array::from_fn(|i| unconstrained[i] + correction[i]);
    let generalized: [f64; N] =
        core::array::from_fn(|i| (0..count).map(|k| rows.jacobian[k][i] * lambda[k]).sum());
    Ok(Constrained {
        qdd,
        lambda,
        rows: count,
        generalized,
    })
}

/// The rows of one weld: the narrow width of [`correct_through_factor`]'s columns.
const HALF_ROWS: usize = MAX_ROWS / 2;

/// `λ` of `(Jc H⁻¹ Jcᵀ) λ = target` (in `lambda`) and `H⁻¹ Jcᵀ λ` (into `correction`), with
/// the factors of `H = Lᵀ D L` in `factor` (row-major `n` x `n`, `n = correction.len()`, `L`
/// below the diagonal, `D⁻¹` on it) and the constraint rows `jacobian` (row-major, `n` wide).
/// `W = L⁻ᵀ Jcᵀ` is held by coordinate in `w` (zero on entry), all `K` rows of one coordinate
/// side by side, so each step of the substitution updates every row at once (vector
/// instructions), and an entry of `L` that is zero (the arms do not couple through `H`) is
/// skipped for all of them; then `Jc H⁻¹ Jcᵀ = Wᵀ D⁻¹ W`, and `H⁻¹ Jcᵀ λ = L⁻¹ D⁻¹ W λ`.
/// Slices, not arrays of the model's size: one copy for every model (see [`free_indices`]).
#[inline(never)]
fn correct_through_factor<const K: usize>(
    factor: &[f64],
    jacobian: &[f64],
    w: &mut [[f64; K]],
    lambda: &mut [f64; MAX_ROWS],
    correction: &mut [f64],
) -> Result<(), ConstraintError> {
    let n = correction.len();
    let count = jacobian.len() / n.max(1);
    for (k, row) in jacobian.chunks_exact(n.max(1)).enumerate() {
        for (wi, x) in w.iter_mut().zip(row) {
            wi[k] = *x;
        }
    }
    // Rows of `L` by coordinate, each `n` wide: `L[k][i]` for `i < k` in `rows[k][..k]`.
    let rows = || factor.chunks_exact(n.max(1));
    for (k, l_row) in rows().enumerate().rev() {
        let (before, from_k) = w.split_at_mut(k);
        let wk = from_k[0];
        for (wi, &l) in before.iter_mut().zip(l_row) {
            if l != 0.0 {
                for r in 0..K {
                    wi[r] = mul_add(-l, wk[r], wi[r]);
                }
            }
        }
    }
    let mut a = [[0.0; K]; K];
    for (i, wi) in w.iter().enumerate() {
        let scaled = wi.map(|x| x * factor[i * n + i]);
        for j in 0..K {
            for r in 0..K {
                a[j][r] = mul_add(scaled[j], wi[r], a[j][r]);
            }
        }
    }
    if !a.iter().flatten().all(|x| x.is_finite()) {
        return Err(ConstraintError::SingularMassMatrix);
    }
    solve_delassus(&mut a, lambda, count)?;
    for (i, (c, wi)) in correction.iter_mut().zip(w.iter()).enumerate() {
        let along = (0..K).fold(0.0, |sum, r| mul_add(wi[r], lambda[r], sum));
        *c = factor[i * n + i] * along;
    }
    // Forward through L by columns: each entry, once final, updates the later ones
    // independently of each other (no chain of additions); the zeros of `L` (one arm's
    // coordinates against the other's) are skipped.
    for i in 0..n {
        let xi = correction[i];
        for (k, l_row) in rows().enumerate().skip(i + 1) {
            let l = l_row[i];
            if l != 0.0 {
                correction[k] = mul_add(-l, xi, correction[k]);
            }
        }
    }
    Ok(())
}

/// [`constrained_forward_dynamics`] with some coordinates prescribed: `prescribed[i] =
/// Some(qdd_i)` gives coordinate `i` its acceleration (its position and rate are the caller's, on
/// its trajectory), and the generalized force it needs beyond `tau` and the constraints is
/// returned beside the result (zero for the free coordinates). The free rows
///
/// ```text
/// H_ff qdd_f - Jc_fᵀ λ = (tau - C - G)_f - H_fp qdd_p
/// Jc_f qdd_f           = -γ - stabilization - Jc_p qdd_p
/// ```
///
/// are solved as the whole system is, with a dense `L D Lᵀ` of the free block `H_ff`. Without
/// prescribed coordinates this is [`constrained_forward_dynamics`].
#[allow(clippy::too_many_arguments)]
pub fn constrained_hybrid_dynamics<M, const N: usize, const R: usize, const F: usize>(
    p: &M::Params,
    q: &[f64; N],
    qd: &[f64; N],
    tau: &[f64; N],
    road: &[f64; R],
    road_rate: &[f64; R],
    constraints: &[Constraint],
    stabilization: Stabilization,
    prescribed: &[Option<f64>; N],
) -> Result<(Constrained<N>, [f64; N]), ConstraintError>
where
    M: Kinematics<N, R, F>,
{
    let mut workspace = ConstrainedWorkspace::new();
    constrained_hybrid_dynamics_in::<M, N, R, F>(
        &mut workspace,
        p,
        q,
        qd,
        tau,
        road,
        road_rate,
        constraints,
        stabilization,
        prescribed,
    )
}

/// [`constrained_hybrid_dynamics`] in the caller's `workspace`: without prescribed coordinates
/// it is [`constrained_forward_dynamics_in`] (and the workspace holds what that leaves); with
/// them the workspace is not used.
#[allow(clippy::too_many_arguments)]
#[inline(never)]
pub fn constrained_hybrid_dynamics_in<M, const N: usize, const R: usize, const F: usize>(
    workspace: &mut ConstrainedWorkspace<N, F>,
    p: &M::Params,
    q: &[f64; N],
    qd: &[f64; N],
    tau: &[f64; N],
    road: &[f64; R],
    road_rate: &[f64; R],
    constraints: &[Constraint],
    stabilization: Stabilization,
    prescribed: &[Option<f64>; N],
) -> Result<(Constrained<N>, [f64; N]), ConstraintError>
where
    M: Kinematics<N, R, F>,
{
    if prescribed.iter().all(Option::is_none) {
        let free = constrained_forward_dynamics_in::<M, N, R, F>(
            workspace,
            p,
            q,
            qd,
            tau,
            road,
            road_rate,
            constraints,
            stabilization,
        )?;
        return Ok((free, [0.0; N]));
    }
    let rows = constraint_rows::<M, N, R, F>(p, q, qd, constraints)?;
    let count = rows.count;
    let (h, c, g) = crate::runtime::dynamics_terms_of::<M, N, R>(p, q, qd, road, road_rate);
    let known: [f64; N] = core::array::from_fn(|i| prescribed[i].unwrap_or(0.0));
    let free = FreeBlock::new(&h, &prescribed.map(|x| x.is_none()))?;
    let mut unconstrained = [0.0; N];
    for (r, &i) in free.coordinates().iter().enumerate() {
        unconstrained[r] = tau[i] - c[i] - g[i] - dot(&h[i], &known);
    }
    free.solve(&mut unconstrained);
    let (free_rows, y) = free.rows(&rows);
    let (w, z) = (stabilization.frequency, stabilization.damping_ratio);
    let mut target = [0.0; MAX_ROWS];
    for k in 0..count {
        target[k] = -rows.bias[k]
            - 2.0 * z * w * rows.rate[k]
            - w * w * rows.error[k]
            - dot(&rows.jacobian[k], &known)
            - dot(&free_rows.jacobian[k], &unconstrained);
    }
    let lambda = multipliers(&free_rows, &y, target)?;
    let mut qdd = known;
    for (r, &i) in free.coordinates().iter().enumerate() {
        qdd[i] = unconstrained[r] + (0..count).map(|k| y[k][r] * lambda[k]).sum::<f64>();
    }
    let generalized: [f64; N] =
        core::array::from_fn(|i| (0..count).map(|k| rows.jacobian[k][i] * lambda[k]).sum());
    let mut prescribed_forces = [0.0; N];
    for i in (0..N).filter(|&i| prescribed[i].is_some()) {
        prescribed_forces[i] = dot(&h[i], &qdd) + c[i] + g[i] - tau[i] - generalized[i];
    }
    Ok((
        Constrained {
            qdd,
            lambda,
            rows: count,
            generalized,
        },
        prescribed_forces,
    ))
}

/// `λ` of `(Jc H⁻¹ Jcᵀ) λ = b`, with `y = H⁻¹ Jcᵀ` (one row of `y` per constraint row): the
/// Delassus matrix's lower triangle, solved by `L D Lᵀ`; a pivot below `1e-13` of its largest
/// diagonal entry means dependent rows.
#[inline(never)]
pub(super) fn multipliers<const N: usize>(
    rows: &ConstraintRows<N>,
    y: &[[f64; N]; MAX_ROWS],
    mut b: [f64; MAX_ROWS],
) -> Result<[f64; MAX_ROWS], ConstraintError> {
    let count = rows.count;
    let mut a = [[0.0; MAX_ROWS]; MAX_ROWS];
    for i in 0..count {
        for j in 0..=i {
            a[i][j] = dot(&rows.jacobian[i], &y[j]);
        }
    }
    solve_delassus(&mut a, &mut b, count)?;
    Ok(b)
}

/// Solves the leading `count` rows of the symmetric positive definite `a x = b` (lower triangle
/// read) by `L D Lᵀ` in place, `x` in `b` (zero after `count`): the Delassus matrix's solve, on
/// the fixed size `K` of its buffer so the loops unroll, one division per pivot. A pivot below
/// `1e-13` of the largest diagonal entry means dependent rows.
#[inline(never)]
fn solve_delassus<const K: usize>(
    a: &mut [[f64; K]; K],
    b: &mut [f64; MAX_ROWS],
    count: usize,
) -> Result<(), ConstraintError> {
    let count = count.min(K);
    let scale = (0..count).fold(0.0f64, |m, i| m.max(a[i][i].abs()));
    if count > 0 && !(scale > 0.0 && scale.is_finite()) {
        return Err(ConstraintError::SingularConstraints);
    }
    // `D_j` and `1 / D_j`, for the columns of `L` and the solve.
    let (mut pivots, mut inverse) = ([0.0; K], [0.0; K]);
    for j in 0..count {
        // `L_jk D_k`, shared by the pivot and every entry below it.
        let mut scaled = [0.0; K];
        let mut pivot = a[j][j];
        for k in 0..j {
            scaled[k] = a[j][k] * pivots[k];
            pivot -= a[j][k] * scaled[k];
        }
        if pivot.is_nan() || pivot <= 1e-13 * scale {
            return Err(ConstraintError::SingularConstraints);
        }
        pivots[j] = pivot;
        inverse[j] = 1.0 / pivot;
        for i in j + 1..count {
            let mut s = a[i][j];
            for k in 0..j {
                s -= a[i][k] * scaled[k];
            }
            a[i][j] = s * inverse[j];
        }
    }
    for i in 0..count {
        for k in 0..i {
            b[i] -= a[i][k] * b[k];
        }
    }
    for i in 0..count {
        b[i] *= inverse[i];
    }
    for i in (0..count).rev() {
        for k in i + 1..count {
            b[i] -= a[k][i] * b[k];
        }
    }
    b[count..].fill(0.0);
    Ok(())
}

/// The generated forward dynamics with the factors of `H`, and the frames' kinematics, into
/// the caller's buffers (one generated function for a model with `closed_chains = true`); never
/// inlined (see [`crate::runtime::dynamics_terms_of`]).
#[inline(never)]
#[allow(clippy::type_complexity)]
fn dynamics_with_frames<M: Kinematics<N, R, F>, const N: usize, const R: usize, const F: usize>(
    p: &M::Params,
    (q, qd, tau, road, road_rate): (&[f64; N], &[f64; N], &[f64; N], &[f64; R], &[f64; R]),
    qdd: &mut [f64; N],
    factor: &mut [[f64; N]; N],
    frames: &mut FrameKinematics<N, F>,
) {
    M::forward_dynamics_with_frames(
        p,
        q,
        qd,
        tau,
        road,
        road_rate,
        qdd,
        factor,
        &mut frames.position,
        &mut frames.rotation,
        &mut frames.jacobian,
        &mut frames.bias,
    );
}

/// The generated mass matrix, never inlined (see [`crate::runtime::dynamics_terms_of`]).
#[inline(never)]
pub(super) fn mass_matrix_of<
    M: Kinematics<N, R, F>,
    const N: usize,
    const R: usize,
    const F: usize,
>(
    p: &M::Params,
    q: &[f64; N],
) -> [[f64; N]; N] {
    let mut h = [[0.0; N]; N];
    M::mass_matrix(p, q, &mut h);
    h
}
