//! The task-space trait every generated model implements: named frames, centre of mass, wheel
//! loads, for controllers and the runtime that are generic over the model.
//!
//! Written by hand: in this crate only `src/models/` is generated.

use crate::Dynamics;

/// Task-space kinematics of a model with `N` coordinates, `R` corners and `F` named frames.
///
/// Everything is in inertial axes, as Pinocchio's LOCAL_WORLD_ALIGNED: for frame `f`,
/// `[v; ω] = J[f] qd` with `v` the velocity of its origin and `ω` its angular velocity, and
/// `[a; α] = J[f] qdd + J̇[f] qd` with `a` the classical acceleration of its origin.
pub trait Kinematics<const N: usize, const R: usize, const F: usize>: Dynamics<N, R> {
    /// Names of the named frames, in the order of the outputs.
    const FRAME_NAMES: [&'static str; F];

    /// Origin (inertial frame) and axes (inertial coordinates, column `k` is axis `k`) of every
    /// named frame.
    fn frame_poses(
        p: &Self::Params,
        q: &[f64; N],
        position: &mut [[f64; 3]; F],
        rotation: &mut [[[f64; 3]; 3]; F],
    );
    /// The 6 x N Jacobian of every named frame.
    fn frame_jacobians(p: &Self::Params, q: &[f64; N], jacobian: &mut [[[f64; N]; 6]; F]);
    /// `J qd` of every named frame.
    fn frame_velocities(
        p: &Self::Params,
        q: &[f64; N],
        qd: &[f64; N],
        velocity: &mut [[f64; 6]; F],
    );
    /// `J̇ qd` of every named frame: its accelerations at `qdd = 0`.
    fn frame_bias_accelerations(
        p: &Self::Params,
        q: &[f64; N],
        qd: &[f64; N],
        bias: &mut [[f64; 6]; F],
    );
    /// Poses, Jacobians and bias accelerations in one call.
    #[allow(clippy::too_many_arguments)]
    fn frame_kinematics(
        p: &Self::Params,
        q: &[f64; N],
        qd: &[f64; N],
        position: &mut [[f64; 3]; F],
        rotation: &mut [[[f64; 3]; 3]; F],
        jacobian: &mut [[[f64; N]; 6]; F],
        bias: &mut [[f64; 6]; F],
    );
    /// `forward_dynamics_and_factor` and `frame_kinematics` at one state: what the constrained
    /// dynamics evaluates. A model generated with `closed_chains = true` computes both in one
    /// function that shares their subexpressions; any other model calls the two.
    #[allow(clippy::too_many_arguments)]
    fn forward_dynamics_with_frames(
        p: &Self::Params,
        q: &[f64; N],
        qd: &[f64; N],
        tau: &[f64; N],
        road: &[f64; R],
        road_rate: &[f64; R],
        qdd: &mut [f64; N],
        factor: &mut [[f64; N]; N],
        position: &mut [[f64; 3]; F],
        rotation: &mut [[[f64; 3]; 3]; F],
        jacobian: &mut [[[f64; N]; 6]; F],
        bias: &mut [[f64; 6]; F],
    ) {
        Self::forward_dynamics_and_factor(p, q, qd, tau, road, road_rate, qdd, factor);
        Self::frame_kinematics(p, q, qd, position, rotation, jacobian, bias);
    }
    /// Centre of mass of the whole system, its 3 x N Jacobian and `J̇_com qd`.
    fn center_of_mass(
        p: &Self::Params,
        q: &[f64; N],
        qd: &[f64; N],
        com: &mut [f64; 3],
        com_jacobian: &mut [[f64; N]; 3],
        com_bias: &mut [f64; 3],
    );
    /// Angular momentum about the centre of mass, inertial axes: `L_G = A_G qd` with
    /// `momentum_jacobian = A_G` (3 x N) and `momentum_bias = Ȧ_G qd`.
    fn centroidal_angular_momentum(
        p: &Self::Params,
        q: &[f64; N],
        qd: &[f64; N],
        momentum_jacobian: &mut [[f64; N]; 3],
        momentum_bias: &mut [f64; 3],
    );
    /// Each corner's upper point, inertial frame, m (the wheel is straight below it).
    fn corner_points(p: &Self::Params, q: &[f64; N], points: &mut [[f64; 3]; R]);
    /// `center_of_mass`, `centroidal_angular_momentum`, `corner_points` and gravity (m/s²,
    /// inertial frame) in one call, sharing their subexpressions: what the stability measures
    /// need.
    #[allow(clippy::too_many_arguments)]
    fn balance_terms(
        p: &Self::Params,
        q: &[f64; N],
        qd: &[f64; N],
        com: &mut [f64; 3],
        com_jacobian: &mut [[f64; N]; 3],
        com_bias: &mut [f64; 3],
        momentum_jacobian: &mut [[f64; N]; 3],
        momentum_bias: &mut [f64; 3],
        points: &mut [[f64; 3]; R],
        gravity: &mut [f64; 3],
    );
    /// Total mass, kg.
    fn total_mass(p: &Self::Params) -> f64;
    /// Each corner's spring-damper force along the vertical (the wheel's normal load), N.
    fn wheel_loads(
        p: &Self::Params,
        q: &[f64; N],
        qd: &[f64; N],
        road: &[f64; R],
        road_rate: &[f64; R],
        loads: &mut [f64; R],
    );
}

/// Implements [`Kinematics`] for a generated model's type by delegating to the module's free
/// functions of the same names; every generated module ends with it (`impl_kinematics!(Model,
/// closed_chains)` for a model generated with `closed_chains = true`, whose module has the
/// fused functions too).
#[macro_export]
macro_rules! impl_kinematics {
    ($model:ident) => {
        $crate::impl_kinematics!($model, {});
    };
    ($model:ident, closed_chains) => {
        $crate::impl_kinematics!($model, {
            #[allow(clippy::too_many_arguments)]
            fn forward_dynamics_with_frames(
                p: &Params,
                q: &[f64; DOF],
                qd: &[f64; DOF],
                tau: &[f64; DOF],
                road: &[f64; CORNERS],
                road_rate: &[f64; CORNERS],
                qdd: &mut [f64; DOF],
                factor: &mut [[f64; DOF]; DOF],
                position: &mut [[f64; 3]; FRAMES],
                rotation: &mut [[[f64; 3]; 3]; FRAMES],
                jacobian: &mut [[[f64; DOF]; 6]; FRAMES],
                bias: &mut [[f64; 6]; FRAMES],
            ) {
                forward_dynamics_with_frames(
                    p, q, qd, tau, road, road_rate, qdd, factor, position, rotation, jacobian,
                    bias,
                )
            }
        });
    };
    ($model:ident, { $($fused:tt)* }) => {
        impl $crate::Kinematics<DOF, CORNERS, FRAMES> for $model {
            const FRAME_NAMES: [&'static str; FRAMES] = FRAME_NAMES;

            $($fused)*

            fn frame_poses(
                p: &Params,
                q: &[f64; DOF],
                position: &mut [[f64; 3]; FRAMES],
                rotation: &mut [[[f64; 3]; 3]; FRAMES],
            ) {
                frame_poses(p, q, position, rotation)
            }

            fn frame_jacobians(
                p: &Params,
                q: &[f64; DOF],
                jacobian: &mut [[[f64; DOF]; 6]; FRAMES],
            ) {
                frame_jacobians(p, q, jacobian)
            }

            fn frame_velocities(
                p: &Params,
                q: &[f64; DOF],
                qd: &[f64; DOF],
                velocity: &mut [[f64; 6]; FRAMES],
            ) {
                frame_velocities(p, q, qd, velocity)
            }

            fn frame_bias_accelerations(
                p: &Params,
                q: &[f64; DOF],
                qd: &[f64; DOF],
                bias: &mut [[f64; 6]; FRAMES],
            ) {
                frame_bias_accelerations(p, q, qd, bias)
            }

            fn frame_kinematics(
                p: &Params,
                q: &[f64; DOF],
                qd: &[f64; DOF],
                position: &mut [[f64; 3]; FRAMES],
                rotation: &mut [[[f64; 3]; 3]; FRAMES],
                jacobian: &mut [[[f64; DOF]; 6]; FRAMES],
                bias: &mut [[f64; 6]; FRAMES],
            ) {
                frame_kinematics(p, q, qd, position, rotation, jacobian, bias)
            }

            fn center_of_mass(
                p: &Params,
                q: &[f64; DOF],
                qd: &[f64; DOF],
                com: &mut [f64; 3],
                com_jacobian: &mut [[f64; DOF]; 3],
                com_bias: &mut [f64; 3],
            ) {
                center_of_mass(p, q, qd, com, com_jacobian, com_bias)
            }

            fn centroidal_angular_momentum(
                p: &Params,
                q: &[f64; DOF],
                qd: &[f64; DOF],
                momentum_jacobian: &mut [[f64; DOF]; 3],
                momentum_bias: &mut [f64; 3],
            ) {
                centroidal_angular_momentum(p, q, qd, momentum_jacobian, momentum_bias)
            }

            fn corner_points(p: &Params, q: &[f64; DOF], points: &mut [[f64; 3]; CORNERS]) {
                corner_points(p, q, points)
            }

            #[allow(clippy::too_many_arguments)]
            fn balance_terms(
                p: &Params,
                q: &[f64; DOF],
                qd: &[f64; DOF],
                com: &mut [f64; 3],
                com_jacobian: &mut [[f64; DOF]; 3],
                com_bias: &mut [f64; 3],
                momentum_jacobian: &mut [[f64; DOF]; 3],
                momentum_bias: &mut [f64; 3],
                points: &mut [[f64; 3]; CORNERS],
                gravity: &mut [f64; 3],
            ) {
                balance_terms(
                    p,
                    q,
                    qd,
                    com,
                    com_jacobian,
                    com_bias,
                    momentum_jacobian,
                    momentum_bias,
                    points,
                    gravity,
                )
            }

            fn total_mass(p: &Params) -> f64 {
                total_mass(p)
            }

            fn wheel_loads(
                p: &Params,
                q: &[f64; DOF],
                qd: &[f64; DOF],
                road: &[f64; CORNERS],
                road_rate: &[f64; CORNERS],
                loads: &mut [f64; CORNERS],
            ) {
                wheel_loads(p, q, qd, road, road_rate, loads)
            }
        }
    };
}
