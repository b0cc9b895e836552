//! The carrying controller's `"computed"` law: the closed chain inverted by the model, written
//! against the generated crate's public API as a user's controller would be.
//!
//! Unknowns: the accelerations `qdd` of every coordinate. Equations, as many as there are
//! coordinates on two_puma6 (6 + 6 + 6 = 18):
//!
//! - the platform's own rows of `H qdd + C + G = J_bᵀ w + Jcᵀ λ*`: the platform has no
//!   actuator of its own besides the path's wrench `w`, so whatever the arms do, it answers
//!   with its suspension, and the law plans with that answer rather than against it;
//! - the constraint, `Jc qdd + γ = 0`: the hands keep their grip;
//! - the task, `J_rel qdd + J̇_rel qd = kp e + kd ė` for the object's pose relative to its
//!   target, which rides on the platform: the target's own acceleration (the platform's
//!   pitching, rolling and yawing) is in `J_rel`, so it is fed forward, not chased.
//!
//! One linear solve gives `qdd`; the arms' rows of `H qdd + C + G - J_bᵀ w - Jcᵀ λ*` are then
//! their torques. `λ*` is the internal wrench commanded: the squeeze along the line between
//! the hands, no torque. With the model exact and the torques applied continuously, the object's
//! error obeys `ë + kd ė + kp e = 0` and the constraint carries exactly `λ*`; what is left is the
//! zero-order hold between the controller's ticks.

use generated::Kinematics;
use generated::runtime::{
    Applied, Constraint, ConstraintError, FrameKinematics, constraint_rows_at, dynamics_terms_of,
    frame_kinematics_of, rotation_vector, solve,
};

use super::vector3::{add3 as add, cross3, norm3, sub3};
use super::{Carry, CarryReport};

/// Why the computed law found no torques.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ComputedError {
    /// The constraints could not be evaluated (see the runtime's error).
    Constraint(ConstraintError),
    /// The law needs one weld between the two hands and as many equations as coordinates:
    /// 6 of the platform, 6 of the weld and 6 of the task.
    Shape,
    /// The equations have no unique solution: the arms at a singularity.
    Singular,
}

impl core::fmt::Display for ComputedError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ComputedError::Constraint(e) => write!(f, "{e}"),
            ComputedError::Shape => f.write_str(
                "the computed carrying law needs a platform, one weld between the two hands and 12 arm joints in all (6 + 6 + 6 equations for 18 coordinates)",
            ),
            ComputedError::Singular => f.write_str(
                "the computed carrying law found no unique torques: the arms are at a singularity",
            ),
        }
    }
}

impl std::error::Error for ComputedError {}

/// The torques of the computed law at `(t, q, qd)` (see the module documentation). Not
/// inlined: one copy per model of the generated functions it calls.
#[allow(clippy::too_many_arguments)]
#[inline(never)]
pub fn computed<M: Kinematics<N, R, F>, const N: usize, const R: usize, const F: usize>(
    carry: &Carry<N>,
    p: &M::Params,
    t: f64,
    q: &[f64; N],
    qd: &[f64; N],
    road: &[f64; R],
    road_rate: &[f64; R],
    constraints: &[Constraint],
) -> Result<(Applied<N>, CarryReport), ComputedError> {
    let frames: FrameKinematics<N, F> = frame_kinematics_of::<M, N, R, F>(p, q, qd);
    let rows = constraint_rows_at(&frames, qd, constraints).map_err(ComputedError::Constraint)?;
    if rows.count != 6 || N != 6 + rows.count + 6 {
        return Err(ComputedError::Shape);
    }
    let (wrench, path_error, reference) = carry.platform_wrench(t, q, qd);
    let (h, c, g) = dynamics_terms_of::<M, N, R>(p, q, qd, road, road_rate);
    let mut jb = [[0.0; N]; 6];
    M::platform_jacobian(p, q, &mut jb);
    let FrameKinematics {
        position,
        rotation,
        jacobian,
        bias,
    } = &frames;
    let [h1, h2] = carry.hands;

    // Known forces: the path's wrench, and the commanded internal wrench on hand 2 (the
    // weld's frame b): the squeeze along the line between the hands.
    let between = sub3(&position[h2], &position[h1]);
    let direction = between.map(|x| x / norm3(&between).max(1e-12));
    let mut lambda = [0.0; 6];
    for i in 0..3 {
        lambda[i] = carry.squeeze_command * direction[i];
    }
    let known: [f64; N] = std::array::from_fn(|i| {
        (0..6).map(|r| jb[r][i] * wrench[r]).sum::<f64>()
            + (0..6).map(|r| rows.jacobian[r][i] * lambda[r]).sum::<f64>()
    });

    // The task: the object's frame (hand 1) relative to its target.
    let (target, lever, wanted) = carry.target(position, rotation, q);
    let deck = carry.deck;
    let velocity = |f: usize| -> [f64; 6] {
        std::array::from_fn(|r| (0..N).map(|k| jacobian[f][r][k] * qd[k]).sum())
    };
    let (object, platform) = (velocity(h1), velocity(deck));
    let omega = [platform[3], platform[4], platform[5]];
    let target_velocity = add(
        &[platform[0], platform[1], platform[2]],
        &cross3(&omega, &lever),
    );
    let error = sub3(&target, &position[h1]);
    let rate_error = sub3(&target_velocity, &[object[0], object[1], object[2]]);
    let rotation_error = rotation_vector(&super::mat_mul_transpose3(&wanted, &rotation[h1]));
    // The target turns with the yaw rate about the vertical only.
    let turn_error = [-object[3], -object[4], qd[3] - object[5]];
    let [kp, kd, kp_r, kd_r] = carry.tracking_gains;
    // The target point's acceleration is `a_deck + α × lever + ω × (ω × lever)`: its rows are
    // the deck's with `-[lever]×` on the angular part, its bias the deck's plus the whirl.
    let alpha_bias = [bias[deck][3], bias[deck][4], bias[deck][5]];
    let target_bias = add(
        &add(
            &[bias[deck][0], bias[deck][1], bias[deck][2]],
            &cross3(&alpha_bias, &lever),
        ),
        &cross3(&omega, &cross3(&omega, &lever)),
    );

    let mut a = [[0.0; N]; N];
    let mut b = [0.0; N];
    for i in 0..6 {
        a[i] = h[i];
        b[i] = known[i] - c[i] - g[i];
    }
    for r in 0..6 {
        a[6 + r] = rows.jacobian[r];
        b[6 + r] = -rows.bias[r];
    }
    for r in 0..3 {
        let (u, v) = ((r + 1) % 3, (r + 2) % 3);
        let jd = &jacobian[deck];
        for k in 0..N {
            let target_row = jd[r][k] - (lever[u] * jd[3 + v][k] - lever[v] * jd[3 + u][k]);
            a[12 + r][k] = jacobian[h1][r][k] - target_row;
        }
        b[12 + r] = kp * error[r] + kd * rate_error[r] - (bias[h1][r] - target_bias[r]);
        a[15 + r] = jacobian[h1][3 + r];
        if r == 2 {
            a[15 + r][3] -= 1.0;
        }
        b[15 + r] = kp_r * rotation_error[r] + kd_r * turn_error[r] - bias[h1][3 + r];
    }
    let qdd = solve(a, b).ok_or(ComputedError::Singular)?;

    let mut applied = Applied::NONE;
    applied.wrench = wrench;
    for arm in &carry.arms {
        for &i in arm {
            let inertial: f64 = (0..N).map(|j| h[i][j] * qdd[j]).sum();
            applied.joint[i] = inertial + c[i] + g[i] - known[i];
        }
    }
    Ok((
        applied,
        CarryReport {
            object_error: error,
            object_rotation_error: rotation_error,
            path_error,
            squeeze_command: carry.squeeze_command,
            reference: reference.position,
        },
    ))
}
