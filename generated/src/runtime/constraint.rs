#![allow(clippy::needless_range_loop)] // row and column indices of small matrices, as in the equations
//! Holonomic constraints between named frames: two hands holding one object close a kinematic
//! loop, and the tree's `H`, `C`, `G` with the frames' Jacobians and `J̇ qd` give the constrained
//! dynamics exactly (the paper's application, its ref. [16]).
//!
//! A constraint keeps two frames `a` and `b` of the model together: `weld` keeps their relative
//! placement (6 rows), `point` makes their origins coincide (3 rows). Its rows `Jc` and bias
//! `γ = J̇c qd` come from the generated frame Jacobians and bias accelerations, and
//!
//! ```text
//! [ H   Jcᵀ ] [ qdd ]   [ Q - C - G          ]
//! [ Jc  0   ] [ -λ  ] = [ -γ - 2ζω ė - ω² e  ]
//! ```
//!
//! is solved by the Schur complement: the generated `forward_dynamics_and_factor` factors
//! `H = Lᵀ D L` once, skipping its structural zeros (the arms do not couple through `H`), and
//! gives `H⁻¹ (Q - C - G)` and the factors. With `W = L⁻ᵀ Jcᵀ` (half a solve per row), the
//! Delassus matrix is `Jc H⁻¹ Jcᵀ = Wᵀ D⁻¹ W`; `(Wᵀ D⁻¹ W) λ = -γ - stabilization - Jc H⁻¹ (Q -
//! C - G)` is solved by a small `L D Lᵀ`, and `qdd = H⁻¹ (Q - C - G) + L⁻¹ D⁻¹ W λ`. `λ` is
//! the wrench the constraint applies on frame `b` (force, then torque about `b`'s origin, inertial
//! axes); `a` feels its opposite. Nothing allocates: the rows of all constraints together are at
//! most [`MAX_ROWS`].
//!
//! Drift: the Baumgarte terms (`e` the position error, `ė = Jc qd`) pull a small error back, and
//! [`project`] puts `q` and `qd` back on the constraint manifold (Gauss–Newton steps in the
//! metric of `H`, which changes the kinetic energy least), to be called after each step.

use crate::Kinematics;
use crate::math::mul_add;

/// At most this many constraint rows in all (two welds).
pub const MAX_ROWS: usize = 12;

/// What a constraint keeps.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ConstraintKind {
    /// The relative placement of the two frames: 6 rows (position, then orientation).
    Weld,
    /// The two origins at one point: 3 rows.
    Point,
}

impl ConstraintKind {
    /// Number of rows of the constraint.
    pub const fn rows(self) -> usize {
        match self {
            ConstraintKind::Weld => 6,
            ConstraintKind::Point => 3,
        }
    }
}

/// A constraint between two named frames of a model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Constraint {
    /// Weld or point.
    pub kind: ConstraintKind,
    /// Index of frame `a` in the model's `FRAME_NAMES`.
    pub a: usize,
    /// Index of frame `b`.
    pub b: usize,
    /// Where `b`'s origin is kept: at this point of `a`'s body, in `a`'s axes from its origin, m.
    pub offset: [f64; 3],
    /// For a weld: `b`'s axes in `a`'s axes, to keep.
    pub rotation: [[f64; 3]; 3],
}

impl Constraint {
    /// A weld that keeps the relative placement `a` and `b` have in `position` and `rotation`
    /// (the outputs of `frame_poses`).
    pub fn weld_as_placed<const F: usize>(
        a: usize,
        b: usize,
        position: &[[f64; 3]; F],
        rotation: &[[[f64; 3]; 3]; F],
    ) -> Self {
        let d = sub(&position[b], &position[a]);
        Constraint {
            kind: ConstraintKind::Weld,
            a,
            b,
            offset: transpose_mul(&rotation[a], &d),
            rotation: mat_transpose_mul(&rotation[a], &rotation[b]),
        }
    }

    /// The origins of `a` and `b` at one point.
    pub fn point(a: usize, b: usize) -> Self {
        Constraint {
            kind: ConstraintKind::Point,
            a,
            b,
            offset: [0.0; 3],
            rotation: IDENTITY,
        }
    }

    /// `b`'s origin kept at the point of `a`'s body where it is in `position` and `rotation`
    /// (a ball joint between the two bodies there).
    pub fn point_as_placed<const F: usize>(
        a: usize,
        b: usize,
        position: &[[f64; 3]; F],
        rotation: &[[[f64; 3]; 3]; F],
    ) -> Self {
        Constraint {
            kind: ConstraintKind::Point,
            ..Self::weld_as_placed(a, b, position, rotation)
        }
    }
}

/// Baumgarte stabilization: the constraint error obeys `ë + 2ζω ė + ω² e = 0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stabilization {
    /// Natural frequency ω, rad/s.
    pub frequency: f64,
    /// Damping ratio ζ.
    pub damping_ratio: f64,
}

impl Stabilization {
    /// No stabilization: the acceleration-level constraint alone.
    pub const NONE: Stabilization = Stabilization {
        frequency: 0.0,
        damping_ratio: 0.0,
    };
}

/// The constrained accelerations and the constraint forces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Constrained<const N: usize> {
    /// Accelerations of every coordinate.
    pub qdd: [f64; N],
    /// Each constraint's rows in turn: the wrench on frame `b` (force, N, then torque about its
    /// origin, N m, inertial axes; a point constraint has the force only); `rows` are used.
    pub lambda: [f64; MAX_ROWS],
    /// Number of rows of all constraints.
    pub rows: usize,
    /// `Jcᵀ λ`: the generalized forces of the constraints.
    pub generalized: [f64; N],
}

/// Why the constrained dynamics could not be evaluated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ConstraintError {
    /// More than [`MAX_ROWS`] rows in all.
    TooManyRows,
    /// A constraint names a frame the model does not have.
    UnknownFrame,
    /// `H` is not positive definite (an Euler singularity of the platform).
    SingularMassMatrix,
    /// The constraints are redundant or the arms singular: `Jc H⁻¹ Jcᵀ` has no inverse.
    SingularConstraints,
}

impl core::fmt::Display for ConstraintError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            ConstraintError::TooManyRows => "more than 12 constraint rows in all",
            ConstraintError::UnknownFrame => "a constraint names a frame the model does not have",
            ConstraintError::SingularMassMatrix => "the mass matrix is not positive definite",
            ConstraintError::SingularConstraints => {
                "the constraints are redundant or the arms are at a singularity (Jc H⁻¹ Jcᵀ is singular)"
            }
        })
    }
}

impl std::error::Error for ConstraintError {}

/// The rows of the constraints at one state (each constraint's rows in turn, translation then
/// rotation): what a controller that inverts the closed chain needs besides `H`, `C`, `G`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConstraintRows<const N: usize> {
    /// `Jc`: the constraint Jacobian, `count` rows used.
    pub jacobian: [[f64; N]; MAX_ROWS],
    /// `γ = J̇c qd`: the constraint holds when `Jc qdd + γ = 0`.
    pub bias: [f64; MAX_ROWS],
    /// `e`: the position error (m, then rad as a rotation vector).
    pub error: [f64; MAX_ROWS],
    /// `ė = Jc qd`: the velocity error.
    pub rate: [f64; MAX_ROWS],
    /// Rows of all constraints.
    pub count: usize,
}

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
    let (h, c, g) = super::dynamics_terms_of::<M, N, R>(p, q, qd, road, road_rate);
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

/// The block of `H` of the free coordinates, factored `L D Lᵀ`: the free coordinates are
/// numbered `0..count` in it, in their order in the model.
pub(crate) struct FreeBlock<const N: usize> {
    factor: [[f64; N]; N],
    index: [usize; N],
    count: usize,
}

impl<const N: usize> FreeBlock<N> {
    pub(crate) fn new(h: &[[f64; N]; N], free: &[bool; N]) -> Result<Self, ConstraintError> {
        let mut block = FreeBlock {
            factor: [[0.0; N]; N],
            index: [0usize; N],
            count: 0,
        };
        block.count = free_indices(free, &mut block.index);
        let factored = factor_free_block(
            h.as_flattened(),
            N,
            &block.index[..block.count],
            block.factor.as_flattened_mut(),
        );
        if !factored {
            return Err(ConstraintError::SingularMassMatrix);
        }
        Ok(block)
    }

    /// The model's index of each free coordinate.
    pub(crate) fn coordinates(&self) -> &[usize] {
        &self.index[..self.count]
    }

    /// `x = H_ff⁻¹ x` on the first `count` entries.
    pub(crate) fn solve(&self, x: &mut [f64; N]) {
        super::linear::solve_rows(self.factor.as_flattened(), N, x, self.count);
    }

    /// The constraint rows restricted to the free coordinates (in the block's numbering), and
    /// `H_ff⁻¹` times each.
    fn rows(&self, rows: &ConstraintRows<N>) -> (ConstraintRows<N>, [[f64; N]; MAX_ROWS]) {
        let mut free_rows = *rows;
        let mut y = [[0.0; N]; MAX_ROWS];
        for k in 0..rows.count {
            gather(
                &rows.jacobian[k],
                self.coordinates(),
                &mut free_rows.jacobian[k],
            );
            y[k] = free_rows.jacobian[k];
            self.solve(&mut y[k]);
        }
        (free_rows, y)
    }
}

// The helpers below take slices, so there is one copy of each for every model size: generic
// over the size, these index-compacting loops sent LLVM's loop unroller into minutes of
// analysis for each model that instantiated them.

/// The indices `free` marks, in order, into `index`; how many.
#[inline(never)]
fn free_indices(free: &[bool], index: &mut [usize]) -> usize {
    let mut count = 0;
    for (i, _) in free.iter().enumerate().filter(|(_, f)| **f) {
        index[count] = i;
        count += 1;
    }
    count
}

/// The block of the row-major `n` x `n` matrix `h` on the coordinates `index`, `L D Lᵀ`-factored
/// into the row-major `factor` (same size as `h`); false when not positive definite.
#[inline(never)]
fn factor_free_block(h: &[f64], n: usize, index: &[usize], factor: &mut [f64]) -> bool {
    for (r, &i) in index.iter().enumerate() {
        for (s, &j) in index.iter().enumerate() {
            factor[r * n + s] = h[i * n + j];
        }
    }
    super::linear::factor_rows(factor, n, index.len())
}

/// `to = from` at the coordinates `index` (`to[r] = from[index[r]]`), zero after them.
#[inline(never)]
fn gather(from: &[f64], index: &[usize], to: &mut [f64]) {
    to.fill(0.0);
    for (t, &i) in to.iter_mut().zip(index) {
        *t = from[i];
    }
}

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

/// `λ` of `(Jc H⁻¹ Jcᵀ) λ = b`, with `y = H⁻¹ Jcᵀ` (one row of `y` per constraint row): the
/// Delassus matrix's lower triangle, solved by `L D Lᵀ`; a pivot below `1e-13` of its largest
/// diagonal entry means dependent rows.
#[inline(never)]
fn multipliers<const N: usize>(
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

/// `a · b` ([`super::linear::dot`]).
fn dot<const N: usize>(a: &[f64; N], b: &[f64; N]) -> f64 {
    super::linear::dot(a, b)
}

/// The rows of every constraint at `(q, qd)`, from the generated frame kinematics.
pub fn constraint_rows<M, const N: usize, const R: usize, const F: usize>(
    p: &M::Params,
    q: &[f64; N],
    qd: &[f64; N],
    constraints: &[Constraint],
) -> Result<ConstraintRows<N>, ConstraintError>
where
    M: Kinematics<N, R, F>,
{
    check_constraints::<F>(constraints)?;
    let mut frames = FrameKinematics::ZERO;
    frames.evaluate::<M, R>(p, q, qd);
    let mut rows = ConstraintRows::ZERO;
    fill_rows(&frames, qd, constraints, &mut rows);
    Ok(rows)
}

/// [`constraint_rows`] from frame kinematics already evaluated at `(q, qd)`: a controller that
/// needs the frames itself evaluates them once.
pub fn constraint_rows_at<const N: usize, const F: usize>(
    frames: &FrameKinematics<N, F>,
    qd: &[f64; N],
    constraints: &[Constraint],
) -> Result<ConstraintRows<N>, ConstraintError> {
    check_constraints::<F>(constraints)?;
    let mut rows = ConstraintRows::ZERO;
    fill_rows(frames, qd, constraints, &mut rows);
    Ok(rows)
}

impl<const N: usize> ConstraintRows<N> {
    const ZERO: Self = ConstraintRows {
        jacobian: [[0.0; N]; MAX_ROWS],
        bias: [0.0; MAX_ROWS],
        error: [0.0; MAX_ROWS],
        rate: [0.0; MAX_ROWS],
        count: 0,
    };
}

/// The constraints fit in [`MAX_ROWS`] and name frames of a model with `F` of them.
fn check_constraints<const F: usize>(constraints: &[Constraint]) -> Result<(), ConstraintError> {
    let total: usize = constraints.iter().map(|c| c.kind.rows()).sum();
    if total > MAX_ROWS {
        return Err(ConstraintError::TooManyRows);
    }
    if constraints.iter().any(|c| c.a >= F || c.b >= F) {
        return Err(ConstraintError::UnknownFrame);
    }
    Ok(())
}

/// The rows of the constraints (checked by [`check_constraints`]) into `out`, in place: not
/// inlined, one copy of the row assembly per model however many callers.
#[inline(never)]
fn fill_rows<const N: usize, const F: usize>(
    frames: &FrameKinematics<N, F>,
    qd: &[f64; N],
    constraints: &[Constraint],
    out: &mut ConstraintRows<N>,
) {
    let FrameKinematics {
        position,
        rotation,
        jacobian,
        bias,
    } = frames;
    let mut start = 0;
    for c in constraints {
        let (ja, jb) = (&jacobian[c.a], &jacobian[c.b]);
        let (ba, bb) = (&bias[c.a], &bias[c.b]);
        let d = sub(&position[c.b], &position[c.a]);
        let va: [f64; 6] = core::array::from_fn(|r| dot(&ja[r], qd));
        // Translation rows: b's origin at the point of a's body `lever = R_a offset` from a's
        // origin; d/dt (p_b - p_a - lever) = v_b - v_a + [lever]× ω_a, and once more for the
        // bias, with the point's centripetal acceleration.
        let lever = mul(&rotation[c.a], &c.offset);
        let omega_a = [va[3], va[4], va[5]];
        let alpha_bias_a = [ba[3], ba[4], ba[5]];
        let turn = cross(&alpha_bias_a, &lever);
        let whirl = cross(&omega_a, &cross(&omega_a, &lever));
        for r in 0..3 {
            // [lever]× ω_a, row r: lever[r+1] ω_a[r+2] - lever[r+2] ω_a[r+1] (indices mod 3).
            let (u, v) = ((r + 1) % 3, (r + 2) % 3);
            let row = &mut out.jacobian[start + r];
            for k in 0..N {
                row[k] = jb[r][k] - ja[r][k] + lever[u] * ja[3 + v][k] - lever[v] * ja[3 + u][k];
            }
            out.bias[start + r] = bb[r] - ba[r] - turn[r] - whirl[r];
            out.error[start + r] = d[r] - lever[r];
        }
        if c.kind == ConstraintKind::Weld {
            // Orientation rows: ω_b - ω_a, and the rotation vector of R_b (R_a R_ab)ᵀ.
            for r in 0..3 {
                let row = &mut out.jacobian[start + 3 + r];
                for k in 0..N {
                    row[k] = jb[3 + r][k] - ja[3 + r][k];
                }
                out.bias[start + 3 + r] = bb[3 + r] - ba[3 + r];
            }
            let wanted = mat_mul(&rotation[c.a], &c.rotation);
            let error = rotation_vector(&mat_mul_transpose(&rotation[c.b], &wanted));
            out.error[start + 3..start + 6].copy_from_slice(&error);
        }
        start += c.kind.rows();
    }
    out.count = start;
    for k in 0..out.count {
        out.rate[k] = dot(&out.jacobian[k], qd);
    }
}

/// The generated forward dynamics with the factors of `H`, and the frames' kinematics, into
/// the caller's buffers (one generated function for a model with `closed_chains = true`); never
/// inlined (see [`super::dynamics_terms_of`]).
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

/// The generated mass matrix, never inlined (see [`super::dynamics_terms_of`]).
#[inline(never)]
fn mass_matrix_of<M: Kinematics<N, R, F>, const N: usize, const R: usize, const F: usize>(
    p: &M::Params,
    q: &[f64; N],
) -> [[f64; N]; N] {
    let mut h = [[0.0; N]; N];
    M::mass_matrix(p, q, &mut h);
    h
}

/// The poses, Jacobians and `J̇ qd` of every frame of a model at one state: what the generated
/// `frame_kinematics` gives.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameKinematics<const N: usize, const F: usize> {
    /// Each frame's origin, inertial axes, m.
    pub position: [[f64; 3]; F],
    /// Each frame's axes in inertial axes (columns).
    pub rotation: [[[f64; 3]; 3]; F],
    /// Each frame's Jacobian: linear velocity of its origin, then angular velocity, inertial.
    pub jacobian: [[[f64; N]; 6]; F],
    /// Each frame's `J̇ qd` (classical acceleration of its origin, then angular acceleration).
    pub bias: [[f64; 6]; F],
}

impl<const N: usize, const F: usize> FrameKinematics<N, F> {
    /// All zero, to be evaluated in place.
    pub const ZERO: Self = FrameKinematics {
        position: [[0.0; 3]; F],
        rotation: [[[0.0; 3]; 3]; F],
        jacobian: [[[0.0; N]; 6]; F],
        bias: [[0.0; 6]; F],
    };

    /// The generated frame kinematics of `M` at `(q, qd)`, in place; never inlined (see
    /// [`super::dynamics_terms_of`]).
    #[inline(never)]
    pub fn evaluate<M: Kinematics<N, R, F>, const R: usize>(
        &mut self,
        p: &M::Params,
        q: &[f64; N],
        qd: &[f64; N],
    ) {
        M::frame_kinematics(
            p,
            q,
            qd,
            &mut self.position,
            &mut self.rotation,
            &mut self.jacobian,
            &mut self.bias,
        );
    }
}

/// The generated frame kinematics (poses, Jacobians, `J̇ qd`) at `(q, qd)`.
pub fn frame_kinematics_of<
    M: Kinematics<N, R, F>,
    const N: usize,
    const R: usize,
    const F: usize,
>(
    p: &M::Params,
    q: &[f64; N],
    qd: &[f64; N],
) -> FrameKinematics<N, F> {
    let mut frames = FrameKinematics::ZERO;
    frames.evaluate::<M, R>(p, q, qd);
    frames
}

const IDENTITY: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

fn sub(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn mul(m: &[[f64; 3]; 3], v: &[f64; 3]) -> [f64; 3] {
    core::array::from_fn(|i| (0..3).map(|k| m[i][k] * v[k]).sum())
}

fn transpose_mul(m: &[[f64; 3]; 3], v: &[f64; 3]) -> [f64; 3] {
    core::array::from_fn(|i| (0..3).map(|k| m[k][i] * v[k]).sum())
}

fn mat_mul(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    core::array::from_fn(|i| core::array::from_fn(|j| (0..3).map(|k| a[i][k] * b[k][j]).sum()))
}

/// `Aᵀ B`.
fn mat_transpose_mul(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    core::array::from_fn(|i| core::array::from_fn(|j| (0..3).map(|k| a[k][i] * b[k][j]).sum()))
}

/// `A Bᵀ`.
fn mat_mul_transpose(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    core::array::from_fn(|i| core::array::from_fn(|j| (0..3).map(|k| a[i][k] * b[j][k]).sum()))
}

/// The rotation vector (axis times angle) of a rotation matrix: the orientation error of a weld,
/// and of a controller's target.
pub fn rotation_vector(r: &[[f64; 3]; 3]) -> [f64; 3] {
    let skew = [r[2][1] - r[1][2], r[0][2] - r[2][0], r[1][0] - r[0][1]];
    let sin = 0.5 * (skew[0] * skew[0] + skew[1] * skew[1] + skew[2] * skew[2]).sqrt();
    let cos = 0.5 * (r[0][0] + r[1][1] + r[2][2] - 1.0);
    let angle = sin.atan2(cos);
    let scale = if sin < 1e-12 { 0.5 } else { 0.5 * angle / sin };
    skew.map(|s| s * scale)
}
