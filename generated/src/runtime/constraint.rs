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
//! is solved by the Schur complement: `H` factored once (Cholesky), `Y = H⁻¹ Jcᵀ`,
//! `(Jc Y) λ = -γ - stabilization - Jc H⁻¹ (Q - C - G)`, `qdd = H⁻¹ (Q - C - G) + Y λ`. `λ` is
//! the wrench the constraint applies on frame `b` (force, then torque about `b`'s origin, inertial
//! axes); `a` feels its opposite. Nothing allocates: the rows of all constraints together are at
//! most [`MAX_ROWS`].
//!
//! Drift: the Baumgarte terms (`e` the position error, `ė = Jc qd`) pull a small error back, and
//! [`project`] puts `q` and `qd` back on the constraint manifold (Gauss–Newton steps in the
//! metric of `H`, which changes the kinetic energy least), to be called after each step.

use crate::Kinematics;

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

/// The rows of the constraints at one state: `Jc`, the bias `γ = J̇c qd`, the position error `e`
/// and the velocity error `ė = Jc qd`.
struct Rows<const N: usize> {
    jacobian: [[f64; N]; MAX_ROWS],
    bias: [f64; MAX_ROWS],
    error: [f64; MAX_ROWS],
    rate: [f64; MAX_ROWS],
    count: usize,
}

/// Constrained forward dynamics (see the module documentation): the accelerations and
/// constraint wrenches under the generalized forces `tau`.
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
    let rows = constraint_rows::<M, N, R, F>(p, q, qd, constraints)?;
    let (mut h, mut c, mut g) = ([[0.0; N]; N], [0.0; N], [0.0; N]);
    M::dynamics_terms(p, q, qd, road, road_rate, &mut h, &mut c, &mut g);
    cholesky(&mut h)?;
    let free: [f64; N] = core::array::from_fn(|i| tau[i] - c[i] - g[i]);
    let unconstrained = cholesky_solve(&h, free);
    let (w, z) = (stabilization.frequency, stabilization.damping_ratio);
    let mut target = [0.0; MAX_ROWS];
    for (k, t) in target.iter_mut().enumerate().take(rows.count) {
        let along: f64 = (0..N).map(|j| rows.jacobian[k][j] * unconstrained[j]).sum();
        *t = -rows.bias[k] - 2.0 * z * w * rows.rate[k] - w * w * rows.error[k] - along;
    }
    let (lambda, y) = multipliers(&h, &rows, target)?;
    let qdd: [f64; N] = core::array::from_fn(|i| {
        unconstrained[i] + (0..rows.count).map(|k| y[k][i] * lambda[k]).sum::<f64>()
    });
    let generalized: [f64; N] = core::array::from_fn(|i| {
        (0..rows.count)
            .map(|k| rows.jacobian[k][i] * lambda[k])
            .sum()
    });
    Ok(Constrained {
        qdd,
        lambda,
        rows: rows.count,
        generalized,
    })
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
    let mut h = [[0.0; N]; N];
    for _ in 0..iterations {
        let rows = constraint_rows::<M, N, R, F>(p, q, qd, constraints)?;
        let worst = rows.error[..rows.count]
            .iter()
            .fold(0.0f64, |m, x| m.max(x.abs()));
        if worst <= tolerance {
            break;
        }
        M::mass_matrix(p, q, &mut h);
        cholesky(&mut h)?;
        let step = correction(&h, &rows, &rows.error)?;
        for i in 0..N {
            q[i] -= step[i];
        }
    }
    let rows = constraint_rows::<M, N, R, F>(p, q, qd, constraints)?;
    M::mass_matrix(p, q, &mut h);
    cholesky(&mut h)?;
    let step = correction(&h, &rows, &rows.rate)?;
    for i in 0..N {
        qd[i] -= step[i];
    }
    let rows = constraint_rows::<M, N, R, F>(p, q, qd, constraints)?;
    Ok(rows.error[..rows.count]
        .iter()
        .fold(0.0f64, |m, x| m.max(x.abs())))
}

/// `H⁻¹ Jcᵀ (Jc H⁻¹ Jcᵀ)⁻¹ v`: the smallest change (in the metric of `H`) that removes `v` from
/// the constraint rows; `h` holds the Cholesky factor.
fn correction<const N: usize>(
    h: &[[f64; N]; N],
    rows: &Rows<N>,
    v: &[f64; MAX_ROWS],
) -> Result<[f64; N], ConstraintError> {
    let (lambda, y) = multipliers(h, rows, *v)?;
    Ok(core::array::from_fn(|i| {
        (0..rows.count).map(|k| y[k][i] * lambda[k]).sum()
    }))
}

/// `λ` of `(Jc H⁻¹ Jcᵀ) λ = target` and `Y = H⁻¹ Jcᵀ` (one row per constraint row); `h` holds
/// the Cholesky factor. Unused rows are padded with the identity.
fn multipliers<const N: usize>(
    h: &[[f64; N]; N],
    rows: &Rows<N>,
    target: [f64; MAX_ROWS],
) -> Result<([f64; MAX_ROWS], [[f64; N]; MAX_ROWS]), ConstraintError> {
    let mut y = [[0.0; N]; MAX_ROWS];
    for (k, row) in y.iter_mut().enumerate().take(rows.count) {
        *row = cholesky_solve(h, rows.jacobian[k]);
    }
    let a: [[f64; MAX_ROWS]; MAX_ROWS] = core::array::from_fn(|i| {
        core::array::from_fn(|j| {
            if i < rows.count && j < rows.count {
                (0..N).map(|l| rows.jacobian[i][l] * y[j][l]).sum()
            } else if i == j {
                1.0
            } else {
                0.0
            }
        })
    });
    let mut b = target;
    b[rows.count..].fill(0.0);
    let lambda = super::linear::solve(a, b).ok_or(ConstraintError::SingularConstraints)?;
    Ok((lambda, y))
}

/// The rows of every constraint at `(q, qd)`, from the generated frame kinematics.
fn constraint_rows<M, const N: usize, const R: usize, const F: usize>(
    p: &M::Params,
    q: &[f64; N],
    qd: &[f64; N],
    constraints: &[Constraint],
) -> Result<Rows<N>, ConstraintError>
where
    M: Kinematics<N, R, F>,
{
    let total: usize = constraints.iter().map(|c| c.kind.rows()).sum();
    if total > MAX_ROWS {
        return Err(ConstraintError::TooManyRows);
    }
    if constraints.iter().any(|c| c.a >= F || c.b >= F) {
        return Err(ConstraintError::UnknownFrame);
    }
    let (mut position, mut rotation) = ([[0.0; 3]; F], [[[0.0; 3]; 3]; F]);
    let (mut jacobian, mut bias) = ([[[0.0; N]; 6]; F], [[0.0; 6]; F]);
    M::frame_kinematics(
        p,
        q,
        qd,
        &mut position,
        &mut rotation,
        &mut jacobian,
        &mut bias,
    );
    let mut out = Rows {
        jacobian: [[0.0; N]; MAX_ROWS],
        bias: [0.0; MAX_ROWS],
        error: [0.0; MAX_ROWS],
        rate: [0.0; MAX_ROWS],
        count: total,
    };
    let mut start = 0;
    for c in constraints {
        let (ja, jb) = (&jacobian[c.a], &jacobian[c.b]);
        let (ba, bb) = (&bias[c.a], &bias[c.b]);
        let d = sub(&position[c.b], &position[c.a]);
        let va: [f64; 6] = core::array::from_fn(|r| (0..N).map(|k| ja[r][k] * qd[k]).sum());
        // Translation rows: b's origin at the point of a's body `lever = R_a offset` from a's
        // origin; d/dt (p_b - p_a - lever) = v_b - v_a + [lever]× ω_a, and once more for the
        // bias, with the point's centripetal acceleration.
        let lever = mul(&rotation[c.a], &c.offset);
        let omega_a = [va[3], va[4], va[5]];
        let alpha_bias_a = [ba[3], ba[4], ba[5]];
        let turn = cross(&alpha_bias_a, &lever);
        let whirl = cross(&omega_a, &cross(&omega_a, &lever));
        for r in 0..3 {
            out.jacobian[start + r] = core::array::from_fn(|k| {
                let angular = [ja[3][k], ja[4][k], ja[5][k]];
                jb[r][k] - ja[r][k] + cross(&lever, &angular)[r]
            });
            out.bias[start + r] = bb[r] - ba[r] - turn[r] - whirl[r];
            out.error[start + r] = d[r] - lever[r];
        }
        if c.kind == ConstraintKind::Weld {
            // Orientation rows: ω_b - ω_a, and the rotation vector of R_b (R_a R_ab)ᵀ.
            for r in 0..3 {
                out.jacobian[start + 3 + r] = core::array::from_fn(|k| jb[3 + r][k] - ja[3 + r][k]);
                out.bias[start + 3 + r] = bb[3 + r] - ba[3 + r];
            }
            let wanted = mat_mul(&rotation[c.a], &c.rotation);
            let error = rotation_vector(&mat_mul_transpose(&rotation[c.b], &wanted));
            out.error[start + 3..start + 6].copy_from_slice(&error);
        }
        start += c.kind.rows();
    }
    for k in 0..out.count {
        out.rate[k] = (0..N).map(|j| out.jacobian[k][j] * qd[j]).sum();
    }
    Ok(out)
}

/// `H = L Lᵀ` in place (the lower triangle holds `L`).
fn cholesky<const N: usize>(h: &mut [[f64; N]; N]) -> Result<(), ConstraintError> {
    for j in 0..N {
        let d = h[j][j] - h[j][..j].iter().map(|x| x * x).sum::<f64>();
        if !(d > 0.0 && d.is_finite()) {
            return Err(ConstraintError::SingularMassMatrix);
        }
        let d = d.sqrt();
        h[j][j] = d;
        for i in j + 1..N {
            let s = h[i][j] - (0..j).map(|k| h[i][k] * h[j][k]).sum::<f64>();
            h[i][j] = s / d;
        }
    }
    Ok(())
}

/// `x` of `L Lᵀ x = b`, `L` the lower triangle of `l`.
fn cholesky_solve<const N: usize>(l: &[[f64; N]; N], mut b: [f64; N]) -> [f64; N] {
    for i in 0..N {
        for k in 0..i {
            b[i] -= l[i][k] * b[k];
        }
        b[i] /= l[i][i];
    }
    for i in (0..N).rev() {
        for k in i + 1..N {
            b[i] -= l[k][i] * b[k];
        }
        b[i] /= l[i][i];
    }
    b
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
