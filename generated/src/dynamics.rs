//! The trait every generated model implements, so controllers and the runtime can be generic
//! over the model.
//!
//! Written by hand: in this crate only `src/models/` is generated.

/// Below this [`Dynamics::euler_singularity_margin`] (|cos| or |sin| of the middle angle, about
/// 0.06° from the singularity) `H` is too ill-conditioned to solve with: a run stops there, the
/// C interface's forward dynamics return `<MODEL>_SINGULAR` and the Python bindings' NaN.
pub const SINGULARITY_MARGIN: f64 = 1e-3;

/// How a suspension corner's wheel touches the road (the model file's `contact`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Contact {
    /// The paper's linear spring-damper: its force `K δ + C δ̇` acts with either sign (it pulls
    /// the platform down where a real wheel would leave the road).
    Linear,
    /// A massless wheel that leaves the road: the force is `max(0, K δ + C δ̇)`.
    Unilateral,
}

/// Explicit dynamics `H(q) qdd + C(q, qd) + G(q) = Q` (paper eq. 33) of a model with `N`
/// generalized coordinates and `R` suspension corners (road inputs).
///
/// Coordinates are the platform CM position (3) and Euler angles (3, in the model's order), then
/// every arm's joints; speeds `qd` are their time derivatives (Euler-angle rates, paper eq. 2).
/// `road[i]` and `road_rate[i]` are the road height under corner `i` and its rate.
pub trait Dynamics<const N: usize, const R: usize> {
    /// The model's parameters; `Default` holds the model file's values.
    type Params: Parameters;
    /// The model's name.
    const NAME: &'static str;
    /// Names of the generalized coordinates, in order.
    const COORDINATES: [&'static str; N];
    /// Names of the suspension corners, in the order of the road inputs.
    const CORNER_NAMES: [&'static str; R];
    /// How each corner's wheel touches the road, as the model file says.
    const CORNER_CONTACT: [Contact; R];

    /// Mass matrix `H(q)` (paper eq. 34).
    fn mass_matrix(p: &Self::Params, q: &[f64; N], h: &mut [[f64; N]; N]);
    /// Velocity terms `C(q, qd)`, dampers included (paper eqs 35-37).
    fn velocity_terms(
        p: &Self::Params,
        q: &[f64; N],
        qd: &[f64; N],
        road_rate: &[f64; R],
        c: &mut [f64; N],
    );
    /// Gravity and spring terms `G(q)` (paper eq. 38).
    fn gravity_terms(p: &Self::Params, q: &[f64; N], road: &[f64; R], g: &mut [f64; N]);
    /// Platform Jacobian `J_b` (paper eq. 32): platform CM velocity and angular velocity, both in
    /// the inertial frame, as `J_b qd`.
    fn platform_jacobian(p: &Self::Params, q: &[f64; N], jb: &mut [[f64; N]; 6]);
    /// How far the platform's Euler angles are from their singularity: `|cos|` (Tait-Bryan
    /// orders) or `|sin|` (proper Euler orders) of the middle angle; 0 at the singularity, where
    /// `H` loses rank; always 1 on a fixed base.
    fn euler_singularity_margin(q: &[f64; N]) -> f64;
    /// Kinetic energy `T(q, qd)`.
    fn kinetic_energy(p: &Self::Params, q: &[f64; N], qd: &[f64; N]) -> f64;
    /// Potential energy `U(q)` of gravity and springs.
    fn potential_energy(p: &Self::Params, q: &[f64; N], road: &[f64; R]) -> f64;
    /// Rayleigh dissipation function `D(q, qd)` of the dampers.
    fn dissipation(p: &Self::Params, q: &[f64; N], qd: &[f64; N], road_rate: &[f64; R]) -> f64;
    /// `H`, `C` and `G` in one call, sharing their common subexpressions.
    #[allow(clippy::too_many_arguments)]
    fn dynamics_terms(
        p: &Self::Params,
        q: &[f64; N],
        qd: &[f64; N],
        road: &[f64; R],
        road_rate: &[f64; R],
        h: &mut [[f64; N]; N],
        c: &mut [f64; N],
        g: &mut [f64; N],
    );
    /// Inverse dynamics `tau = H qdd + C + G`.
    fn inverse_dynamics(
        p: &Self::Params,
        q: &[f64; N],
        qd: &[f64; N],
        qdd: &[f64; N],
        road: &[f64; R],
        road_rate: &[f64; R],
        tau: &mut [f64; N],
    );
    /// Forward dynamics `qdd = H⁻¹ (tau - C - G)`, by an unrolled sparse factorization of `H`.
    fn forward_dynamics(
        p: &Self::Params,
        q: &[f64; N],
        qd: &[f64; N],
        tau: &[f64; N],
        road: &[f64; R],
        road_rate: &[f64; R],
        qdd: &mut [f64; N],
    );
    /// [`Dynamics::forward_dynamics`] and the factors of its `H = Lᵀ D L`: `factor[k][i] =
    /// L[k][i]` below the diagonal, `1 / D[k]` on it, zeros above; further solves with the same
    /// `H` by [`crate::runtime::solve_with_factor`] (the `H⁻¹ Jcᵀ` of constrained dynamics).
    #[allow(clippy::too_many_arguments)]
    fn forward_dynamics_and_factor(
        p: &Self::Params,
        q: &[f64; N],
        qd: &[f64; N],
        tau: &[f64; N],
        road: &[f64; R],
        road_rate: &[f64; R],
        qdd: &mut [f64; N],
        factor: &mut [[f64; N]; N],
    );
    /// Each corner's load `K δ + C δ̇` (the force of its spring-damper on the platform along
    /// the vertical, N) and `∂z_i/∂q`, the vertical row of its upper point's Jacobian: the
    /// corner's part of `C + G` is `-loads[i] rows[i]`.
    fn suspension(
        p: &Self::Params,
        q: &[f64; N],
        qd: &[f64; N],
        road: &[f64; R],
        road_rate: &[f64; R],
        loads: &mut [f64; R],
        rows: &mut [[f64; N]; R],
    );
}

/// Generalized forces `Q = τ + J_bᵀ [F; τ_b]` (paper eq. 31): `joint_forces` holds the actuator
/// torques or forces at the arm coordinates (and any direct generalized force elsewhere), and
/// `wrench` the force `F` and torque `τ_b` on the platform at its CM, both in the inertial frame.
pub fn generalized_forces<const N: usize>(
    jb: &[[f64; N]; 6],
    joint_forces: &[f64; N],
    wrench: &[f64; 6],
) -> [f64; N] {
    let mut q = *joint_forces;
    for (row, w) in jb.iter().zip(wrench) {
        for (qi, j) in q.iter_mut().zip(row) {
            *qi += j * w;
        }
    }
    q
}

/// Access to a model's parameters by name, for tools that set them from a file (a scenario that
/// tunes a spring) without knowing the model at compile time.
pub trait Parameters: Default + Clone + core::fmt::Debug {
    /// Names of every field, in declaration order.
    const NAMES: &'static [&'static str];
    /// The value of the field `name`, or `None` when there is no such field.
    fn get(&self, name: &str) -> Option<f64>;
    /// Sets the field `name`; returns `false` (and changes nothing) when there is no such field.
    fn set(&mut self, name: &str, value: f64) -> bool;
}

/// Something to do with a model chosen by name at run time: [`crate::models::visit`] calls
/// [`ModelVisitor::visit`] with the model's type.
pub trait ModelVisitor {
    /// What the visit returns.
    type Output;
    /// Called with the chosen model.
    fn visit<M: crate::Kinematics<N, R, F>, const N: usize, const R: usize, const F: usize>(
        self,
    ) -> Self::Output;
}

/// Implements [`Dynamics`] for a generated model's type by delegating every method to the free
/// function of the same name in the module that invokes it; every generated module ends with it,
/// so the delegation is written once, here.
#[macro_export]
macro_rules! impl_dynamics {
    ($model:ident, $name:literal) => {
        impl $crate::Dynamics<DOF, CORNERS> for $model {
            type Params = Params;
            const NAME: &'static str = $name;
            const COORDINATES: [&'static str; DOF] = COORDINATES;
            const CORNER_NAMES: [&'static str; CORNERS] = CORNER_NAMES;
            const CORNER_CONTACT: [$crate::Contact; CORNERS] = CORNER_CONTACT;

            fn mass_matrix(p: &Params, q: &[f64; DOF], h: &mut [[f64; DOF]; DOF]) {
                mass_matrix(p, q, h)
            }

            fn velocity_terms(
                p: &Params,
                q: &[f64; DOF],
                qd: &[f64; DOF],
                road_rate: &[f64; CORNERS],
                c: &mut [f64; DOF],
            ) {
                velocity_terms(p, q, qd, road_rate, c)
            }

            fn gravity_terms(
                p: &Params,
                q: &[f64; DOF],
                road: &[f64; CORNERS],
                g: &mut [f64; DOF],
            ) {
                gravity_terms(p, q, road, g)
            }

            fn platform_jacobian(p: &Params, q: &[f64; DOF], jb: &mut [[f64; DOF]; 6]) {
                platform_jacobian(p, q, jb)
            }

            fn euler_singularity_margin(q: &[f64; DOF]) -> f64 {
                euler_singularity_margin(q)
            }

            fn kinetic_energy(p: &Params, q: &[f64; DOF], qd: &[f64; DOF]) -> f64 {
                kinetic_energy(p, q, qd)
            }

            fn potential_energy(p: &Params, q: &[f64; DOF], road: &[f64; CORNERS]) -> f64 {
                potential_energy(p, q, road)
            }

            fn dissipation(
                p: &Params,
                q: &[f64; DOF],
                qd: &[f64; DOF],
                road_rate: &[f64; CORNERS],
            ) -> f64 {
                dissipation(p, q, qd, road_rate)
            }

            #[allow(clippy::too_many_arguments)]
            fn dynamics_terms(
                p: &Params,
                q: &[f64; DOF],
                qd: &[f64; DOF],
                road: &[f64; CORNERS],
                road_rate: &[f64; CORNERS],
                h: &mut [[f64; DOF]; DOF],
                c: &mut [f64; DOF],
                g: &mut [f64; DOF],
            ) {
                dynamics_terms(p, q, qd, road, road_rate, h, c, g)
            }

            fn inverse_dynamics(
                p: &Params,
                q: &[f64; DOF],
                qd: &[f64; DOF],
                qdd: &[f64; DOF],
                road: &[f64; CORNERS],
                road_rate: &[f64; CORNERS],
                tau: &mut [f64; DOF],
            ) {
                inverse_dynamics(p, q, qd, qdd, road, road_rate, tau)
            }

            fn forward_dynamics(
                p: &Params,
                q: &[f64; DOF],
                qd: &[f64; DOF],
                tau: &[f64; DOF],
                road: &[f64; CORNERS],
                road_rate: &[f64; CORNERS],
                qdd: &mut [f64; DOF],
            ) {
                forward_dynamics(p, q, qd, tau, road, road_rate, qdd)
            }

            fn forward_dynamics_and_factor(
                p: &Params,
                q: &[f64; DOF],
                qd: &[f64; DOF],
                tau: &[f64; DOF],
                road: &[f64; CORNERS],
                road_rate: &[f64; CORNERS],
                qdd: &mut [f64; DOF],
                factor: &mut [[f64; DOF]; DOF],
            ) {
                forward_dynamics_and_factor(p, q, qd, tau, road, road_rate, qdd, factor)
            }

            fn suspension(
                p: &Params,
                q: &[f64; DOF],
                qd: &[f64; DOF],
                road: &[f64; CORNERS],
                road_rate: &[f64; CORNERS],
                loads: &mut [f64; CORNERS],
                rows: &mut [[f64; DOF]; CORNERS],
            ) {
                suspension(p, q, qd, road, road_rate, loads, rows)
            }
        }
    };
}
