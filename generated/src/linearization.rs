//! The trait of models generated with `derivatives = true`: the partial derivatives of their
//! dynamics, for model-predictive and LQR controllers that linearize every control cycle.

use crate::Dynamics;

/// Partial derivatives of the inverse and forward dynamics of a model with `N` coordinates and
/// `R` road inputs, at a given state; the road heights and rates are parameters of the point,
/// not differentiated. Matrices are row = output, column = input: `dtau_dq[i][j] = ∂tau_i/∂q_j`.
///
/// Each generated module with derivatives also has `discrete_linearization`, the matrices of one
/// fixed step of `x = [q; qd]`, which needs `2 N` rows and so is a function of the module.
pub trait Linearization<const N: usize, const R: usize>: Dynamics<N, R> {
    /// Inverse dynamics `tau = H qdd + C + G` with `∂tau/∂q`, `∂tau/∂qd` and `∂tau/∂qdd = H`.
    #[allow(clippy::too_many_arguments)]
    fn inverse_dynamics_derivatives(
        p: &Self::Params,
        q: &[f64; N],
        qd: &[f64; N],
        qdd: &[f64; N],
        road: &[f64; R],
        road_rate: &[f64; R],
        tau: &mut [f64; N],
        dtau_dq: &mut [[f64; N]; N],
        dtau_dqd: &mut [[f64; N]; N],
        dtau_dqdd: &mut [[f64; N]; N],
    );
    /// Forward dynamics `qdd = H⁻¹ (tau - C - G)` with `∂qdd/∂q`, `∂qdd/∂qd` and
    /// `∂qdd/∂tau = H⁻¹`. Like `H⁻¹`, they grow without bound near the Euler singularity
    /// (see [`Dynamics::euler_singularity_margin`]).
    #[allow(clippy::too_many_arguments)]
    fn forward_dynamics_derivatives(
        p: &Self::Params,
        q: &[f64; N],
        qd: &[f64; N],
        tau: &[f64; N],
        road: &[f64; R],
        road_rate: &[f64; R],
        qdd: &mut [f64; N],
        dqdd_dq: &mut [[f64; N]; N],
        dqdd_dqd: &mut [[f64; N]; N],
        dqdd_dtau: &mut [[f64; N]; N],
    );
}

/// Implements [`Linearization`] for a generated model's type by delegating to the module's free
/// functions of the same names; the modules of models with derivatives end with it.
#[macro_export]
macro_rules! impl_linearization {
    ($model:ident) => {
        impl $crate::Linearization<DOF, CORNERS> for $model {
            #[allow(clippy::too_many_arguments)]
            fn inverse_dynamics_derivatives(
                p: &Params,
                q: &[f64; DOF],
                qd: &[f64; DOF],
                qdd: &[f64; DOF],
                road: &[f64; CORNERS],
                road_rate: &[f64; CORNERS],
                tau: &mut [f64; DOF],
                dtau_dq: &mut [[f64; DOF]; DOF],
                dtau_dqd: &mut [[f64; DOF]; DOF],
                dtau_dqdd: &mut [[f64; DOF]; DOF],
            ) {
                inverse_dynamics_derivatives(
                    p, q, qd, qdd, road, road_rate, tau, dtau_dq, dtau_dqd, dtau_dqdd,
                )
            }

            #[allow(clippy::too_many_arguments)]
            fn forward_dynamics_derivatives(
                p: &Params,
                q: &[f64; DOF],
                qd: &[f64; DOF],
                tau: &[f64; DOF],
                road: &[f64; CORNERS],
                road_rate: &[f64; CORNERS],
                qdd: &mut [f64; DOF],
                dqdd_dq: &mut [[f64; DOF]; DOF],
                dqdd_dqd: &mut [[f64; DOF]; DOF],
                dqdd_dtau: &mut [[f64; DOF]; DOF],
            ) {
                forward_dynamics_derivatives(
                    p, q, qd, tau, road, road_rate, qdd, dqdd_dq, dqdd_dqd, dqdd_dtau,
                )
            }
        }
    };
}
