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
//!
//! Written by hand: in this crate only `src/models/` is generated.

mod dynamics;
mod free_block;
mod projection;
mod vector3;

pub use dynamics::{
    ConstrainedWorkspace, constrained_forward_dynamics, constrained_forward_dynamics_in,
    constrained_hybrid_dynamics, constrained_hybrid_dynamics_in,
};
pub(crate) use free_block::FreeBlock;
pub use projection::{constraint_errors, project, project_free};
pub use vector3::rotation_vector;

use crate::Kinematics;
use vector3::{
    IDENTITY, cross, mat_mul, mat_mul_transpose, mat_transpose_mul, mul, sub, transpose_mul,
};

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

/// `a · b` ([`crate::runtime::linear::dot`]).
fn dot<const N: usize>(a: &[f64; N], b: &[f64; N]) -> f64 {
    crate::runtime::linear::dot(a, b)
}
