//! The trait of models generated with `derivatives = true`: the partial derivatives of their
//! dynamics, for model-predictive and LQR controllers that linearize every control cycle.
//!
//! Written by hand: in this crate only `src/models/` is generated.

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
    /// Each corner's part `loads[i] rows[i]` of `-(C + G)` differentiated by `q` and `qd`:
    /// `dq[i][j][k] = ∂(loads[i] rows[i][j])/∂q_k` (see [`Dynamics::suspension`]), what a
    /// unilateral wheel off the road takes out of the derivatives
    /// (`runtime::unilateral_forward_dynamics_derivatives`).
    #[allow(clippy::too_many_arguments)]
    fn suspension_derivatives(
        p: &Self::Params,
        q: &[f64; N],
        qd: &[f64; N],
        road: &[f64; R],
        road_rate: &[f64; R],
        dq: &mut [[[f64; N]; N]; R],
        dqd: &mut [[[f64; N]; N]; R],
    );
}

/// Implements [`Linearization`] for a generated model's type by delegating to the module's free
/// functions of the same names, and gives the module `STATES` and `discrete_linearization`; the
/// modules of models with derivatives end with it, so this code is written once, here.
#[macro_export]
macro_rules! impl_linearization {
    ($model:ident) => {
        /// Number of states `x = [q; qd]` of the discrete-time linearization.
        pub const STATES: usize = 2 * DOF;

        /// Discrete-time linearization for a fixed step `dt`, what a model-predictive or LQR
        /// controller plugs in: `x⁺ ≈ next + a (x - x̄) + b (u - ū)` for the state `x = [q; qd]`
        /// and the input `u = tau` (generalized forces, see `generalized_forces`), around the
        /// point `x̄ = [q; qd]`, `ū = tau` given; the road heights and rates are held at the
        /// values given. The step is semi-implicit (symplectic) Euler,
        /// `qd⁺ = qd + dt qdd(q, qd, tau)` then `q⁺ = q + dt qd⁺`, which `next` holds at the
        /// point; `a` and `b` are its exact Jacobians:
        /// `a = [[I + dt² ∂qdd/∂q, dt (I + dt ∂qdd/∂qd)], [dt ∂qdd/∂q, I + dt ∂qdd/∂qd]]`,
        /// `b = [[dt² H⁻¹], [dt H⁻¹]]`, from `forward_dynamics_derivatives`.
        #[allow(clippy::too_many_arguments)]
        pub fn discrete_linearization(
            p: &Params,
            q: &[f64; DOF],
            qd: &[f64; DOF],
            tau: &[f64; DOF],
            road: &[f64; CORNERS],
            road_rate: &[f64; CORNERS],
            dt: f64,
            next: &mut [f64; STATES],
            a: &mut [[f64; STATES]; STATES],
            b: &mut [[f64; DOF]; STATES],
        ) {
            let mut qdd = [0.0; DOF];
            let mut dqdd_dq = [[0.0; DOF]; DOF];
            let mut dqdd_dqd = [[0.0; DOF]; DOF];
            let mut dqdd_dtau = [[0.0; DOF]; DOF];
            forward_dynamics_derivatives(
                p,
                q,
                qd,
                tau,
                road,
                road_rate,
                &mut qdd,
                &mut dqdd_dq,
                &mut dqdd_dqd,
                &mut dqdd_dtau,
            );
            for i in 0..DOF {
                let speed = qd[i] + dt * qdd[i];
                next[i] = q[i] + dt * speed;
                next[DOF + i] = speed;
                for j in 0..DOF {
                    let identity = if i == j { 1.0 } else { 0.0 };
                    // The speed rows first; the position rows are q + dt times them.
                    let speed_q = dt * dqdd_dq[i][j];
                    let speed_qd = identity + dt * dqdd_dqd[i][j];
                    let speed_tau = dt * dqdd_dtau[i][j];
                    a[DOF + i][j] = speed_q;
                    a[DOF + i][DOF + j] = speed_qd;
                    a[i][j] = identity + dt * speed_q;
                    a[i][DOF + j] = dt * speed_qd;
                    b[DOF + i][j] = speed_tau;
                    b[i][j] = dt * speed_tau;
                }
            }
        }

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

            #[allow(clippy::too_many_arguments)]
            fn suspension_derivatives(
                p: &Params,
                q: &[f64; DOF],
                qd: &[f64; DOF],
                road: &[f64; CORNERS],
                road_rate: &[f64; CORNERS],
                dq: &mut [[[f64; DOF]; DOF]; CORNERS],
                dqd: &mut [[[f64; DOF]; DOF]; CORNERS],
            ) {
                suspension_derivatives(p, q, qd, road, road_rate, dq, dqd)
            }
        }
    };
}
