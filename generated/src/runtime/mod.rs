//! A small runtime that integrates the generated equations `H qdd + C + G = Q` (paper eq. 33).
//!
//! Each coordinate is either free or prescribed. Prescribed coordinates follow a [`Trajectory`];
//! the free ones obey the partitioned equations
//! `H_ff qdd_f = Q_f - C_f - G_f - H_fp qdd_p`, and the forces the prescribed coordinates need,
//! `Q_p = H_pf qdd_f + H_pp qdd_p + C_p + G_p - Q_applied,p`, come out as well (the joint torques
//! of an arm that tracks a motion). The road under each corner is a [`Road`], a function of time.
//!
//! A unilateral corner's wheel leaves the road where its spring-damper would pull, and lands
//! again; a run locates each switch as an event ([`ContactEvent`], module `contact`), and
//! [`stability`] weighs the margins against tip-over over the wheels on the road.
//!
//! Evaluating the dynamics and taking a step allocate nothing: every array has a size known at
//! compile time.
//!
//! Written by hand: in this crate only `src/models/` is generated.

mod constraint;
mod contact;
mod equilibrium;
mod integrate;
mod linear;
mod road;
mod stability;
mod trajectory;

use core::fmt;
use core::marker::PhantomData;
use core::ops::ControlFlow;

use crate::{Contact, Dynamics, generalized_forces};

pub use constraint::{
    Constrained, ConstrainedWorkspace, Constraint, ConstraintError, ConstraintKind, ConstraintRows,
    FrameKinematics, MAX_ROWS, Stabilization, constrained_forward_dynamics,
    constrained_forward_dynamics_in, constrained_hybrid_dynamics, constrained_hybrid_dynamics_in,
    constraint_errors, constraint_rows, constraint_rows_at, frame_kinematics_of, project,
    project_free, rotation_vector,
};
pub use contact::{
    ContactChange, ContactEvent, EVENT_TOLERANCE, unilateral_forward_dynamics_derivatives,
};
pub use equilibrium::{
    ConstrainedEquilibrium, EquilibriumError, constrained_static_equilibrium, static_equilibrium,
};
pub use integrate::{Adaptive, Derivative, Integrator, StepFailure, Stepper, rk4_step};
pub use linear::{factor_symmetric, solve, solve_factored, solve_symmetric, solve_with_factor};
pub use road::Road;
pub use stability::{Stability, StabilityError, stability};
pub use trajectory::Trajectory;

pub use crate::dynamics::SINGULARITY_MARGIN;

/// Positions and speeds of all coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State<const N: usize> {
    /// Generalized coordinates.
    pub q: [f64; N],
    /// Their time derivatives.
    pub qd: [f64; N],
}

/// Forces applied from outside: generalized forces on coordinates (actuator torques or forces),
/// and a wrench on the platform at its CM (force then torque, inertial frame; paper eq. 31).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Applied<const N: usize> {
    /// Generalized force on each coordinate.
    pub joint: [f64; N],
    /// `[F; τ]` on the platform, inertial frame.
    pub wrench: [f64; 6],
}

impl<const N: usize> Applied<N> {
    /// No force at all.
    pub const NONE: Applied<N> = Applied {
        joint: [0.0; N],
        wrench: [0.0; 6],
    };
}

/// Why the dynamics could not be evaluated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SimError {
    /// The free block of the mass matrix is singular (an Euler singularity of the platform's
    /// angles, or a model whose free coordinates carry no inertia).
    Singular {
        /// Time, s.
        t: f64,
    },
    /// The platform's middle Euler angle reached its singularity (see
    /// [`Dynamics::euler_singularity_margin`]): the Euler rates no longer describe every angular
    /// velocity and the mass matrix loses rank.
    EulerSingularity {
        /// Time, s.
        t: f64,
        /// Name of the middle Euler angle.
        angle: &'static str,
        /// Its value, rad.
        value: f64,
    },
    /// `run` was asked for a duration or an output interval that is not positive and finite, or
    /// a controller's tick period that is not positive.
    InvalidRun,
    /// A state, force or acceleration is not finite.
    NotFinite {
        /// Time, s.
        t: f64,
    },
    /// The adaptive integrator's step shrank until it no longer advances the time: the motion
    /// is too stiff or discontinuous for the tolerance.
    StepUnderflow {
        /// Time, s.
        t: f64,
        /// The step it needed, s.
        step: f64,
    },
    /// The integrator took more step attempts than a run allows
    /// ([`integrate::STEP_BUDGET`]).
    StepBudget {
        /// Time reached, s.
        t: f64,
        /// Attempts made.
        attempts: usize,
    },
    /// At its rate of progress the adaptive integrator would need more attempts than a run
    /// allows: the equations are stiff for it.
    TooStiff {
        /// Time reached, s.
        t: f64,
        /// The step it is held to, s.
        step: f64,
        /// The attempts the run would take.
        projected: f64,
    },
    /// The constrained dynamics could not be evaluated.
    Constraint(ConstraintError),
}

impl From<ConstraintError> for SimError {
    fn from(error: ConstraintError) -> Self {
        SimError::Constraint(error)
    }
}

impl From<integrate::StepFailure> for SimError {
    fn from(failure: integrate::StepFailure) -> Self {
        match failure {
            integrate::StepFailure::Underflow { t, step } => SimError::StepUnderflow { t, step },
            integrate::StepFailure::Budget { t, attempts } => SimError::StepBudget { t, attempts },
            integrate::StepFailure::TooSlow { t, step, projected } => {
                SimError::TooStiff { t, step, projected }
            }
        }
    }
}

impl fmt::Display for SimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SimError::Singular { t } => write!(
                f,
                "at t = {t} s the mass matrix of the free coordinates is singular (an Euler-angle singularity of the platform?)"
            ),
            SimError::NotFinite { t } => write!(
                f,
                "at t = {t} s the state or its acceleration is not finite"
            ),
            SimError::StepUnderflow { t, step } => write!(
                f,
                "at t = {t} s the integrator's step fell to {step:e} s, too small to advance the time: the motion is too stiff or abrupt for the tolerance (loosen it, or use fixed-step rk4)"
            ),
            SimError::StepBudget { t, attempts } => write!(
                f,
                "the integrator made {attempts} step attempts and reached only t = {t} s: stopped (loosen the tolerance or shorten the run)"
            ),
            SimError::TooStiff { t, step, projected } => write!(
                f,
                "at t = {t} s the integrator is held to steps of {step:.1e} s: the run would take {projected:.1e} step attempts, more than it allows ({}), so it stops now. The equations are stiff: a Coulomb friction with a small friction_smoothing (its slope is friction / friction_smoothing), a stiff spring or stabilization; raise friction_smoothing, soften what is stiff, or use fixed-step rk4 with a step it tolerates",
                integrate::STEP_BUDGET
            ),
            SimError::Constraint(error) => write!(f, "constrained dynamics: {error}"),
            SimError::InvalidRun => write!(
                f,
                "a run needs a finite duration >= 0, a finite output interval > 0 and a tick period > 0"
            ),
            SimError::EulerSingularity { t, angle, value } => write!(
                f,
                "at t = {t} s the platform's middle Euler angle `{angle}` reached {value} rad, the singularity of its Euler order: the simulation stops before the mass matrix loses rank (choose an Euler order whose singularity this motion does not reach)"
            ),
        }
    }
}

impl std::error::Error for SimError {}

/// The accelerations at one instant and the forces the prescribed coordinates need.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Evaluation<const N: usize> {
    /// `qdd` of every coordinate (prescribed ones from their trajectories).
    pub qdd: [f64; N],
    /// Generalized force each prescribed coordinate needs beyond the applied ones; zero for
    /// free coordinates.
    pub prescribed_forces: [f64; N],
}

/// `H`, `C` and `G` of `M` (the generated `dynamics_terms`) behind a call that is never inlined:
/// the runtime's functions that loop over the rows stay small for the compiler, whose loop
/// analyses grow much faster than linearly with a function's size.
#[inline(never)]
#[allow(clippy::type_complexity)]
pub fn dynamics_terms_of<M: Dynamics<N, R>, const N: usize, const R: usize>(
    p: &M::Params,
    q: &[f64; N],
    qd: &[f64; N],
    road: &[f64; R],
    road_rate: &[f64; R],
) -> ([[f64; N]; N], [f64; N], [f64; N]) {
    let (mut h, mut c, mut g) = ([[0.0; N]; N], [0.0; N], [0.0; N]);
    M::dynamics_terms(p, q, qd, road, road_rate, &mut h, &mut c, &mut g);
    (h, c, g)
}

/// The accelerations of `H qdd = b` with the coordinates that `free` does not mark given
/// (`known`): `H_ff qdd_f = b_f - H_fp qdd_p` by an `L D Lᵀ` of the free block. `None` when the
/// free block is singular.
fn hybrid_accelerations<const N: usize>(
    h: &[[f64; N]; N],
    b: &[f64; N],
    known: &[f64; N],
    free: &[bool; N],
) -> Option<[f64; N]> {
    let block = constraint::FreeBlock::new(h, free).ok()?;
    let given: [f64; N] = core::array::from_fn(|j| if free[j] { 0.0 } else { known[j] });
    let mut rhs = [0.0; N];
    for (r, &i) in block.coordinates().iter().enumerate() {
        rhs[r] = b[i] - h[i].iter().zip(&given).map(|(x, y)| x * y).sum::<f64>();
    }
    block.solve(&mut rhs);
    let mut qdd = given;
    for (r, &i) in block.coordinates().iter().enumerate() {
        qdd[i] = rhs[r];
    }
    Some(qdd)
}

/// A model with its parameters, prescribed coordinates, road and applied forces.
pub struct Simulator<M, F, const N: usize, const R: usize>
where
    M: Dynamics<N, R>,
    F: FnMut(f64, &State<N>) -> Applied<N>,
{
    /// The model's parameters.
    pub params: M::Params,
    /// The trajectory of each prescribed coordinate; `None` for free ones.
    pub prescribed: [Option<Trajectory>; N],
    /// The road under each corner.
    pub road: [Road; R],
    /// The applied forces as a function of time and state (a controller closes the loop here).
    pub forces: F,
    /// How each corner's wheel touches the road: `M::CORNER_CONTACT` (the model file's) unless
    /// changed.
    pub contact: [Contact; R],
    /// Which wheels are on the road: the mode a unilateral corner holds within a step, flipped
    /// at each located lift-off and touch-down (see [`Simulator::settle_contacts`]). A wheel off
    /// the road exerts no force. Linear corners are always on the road.
    pub touching: [bool; R],
    model: PhantomData<M>,
}

impl<M, F, const N: usize, const R: usize> Simulator<M, F, N, R>
where
    M: Dynamics<N, R>,
    F: FnMut(f64, &State<N>) -> Applied<N>,
{
    /// A simulator of `M`.
    pub fn new(
        params: M::Params,
        prescribed: [Option<Trajectory>; N],
        road: [Road; R],
        forces: F,
    ) -> Self {
        Simulator {
            params,
            prescribed,
            road,
            forces,
            contact: M::CORNER_CONTACT,
            touching: [true; R],
            model: PhantomData,
        }
    }

    /// Puts the prescribed coordinates and their rates where their trajectories are at `t`.
    pub fn enforce(&self, t: f64, state: &mut State<N>) {
        for (i, trajectory) in self.prescribed.iter().enumerate() {
            if let Some(tr) = trajectory {
                let (q, qd, _) = tr.eval(t);
                state.q[i] = q;
                state.qd[i] = qd;
            }
        }
    }

    /// Road heights and rates at `t`.
    pub fn road_at(&self, t: f64) -> ([f64; R], [f64; R]) {
        let mut heights = [0.0; R];
        let mut rates = [0.0; R];
        for (i, road) in self.road.iter().enumerate() {
            (heights[i], rates[i]) = road.height_and_rate(t);
        }
        (heights, rates)
    }

    /// The accelerations at `(t, state)` and the forces the prescribed coordinates need. The
    /// prescribed entries of `state` are taken from their trajectories, not from `state`.
    pub fn evaluate(&mut self, t: f64, state: &State<N>) -> Result<Evaluation<N>, SimError> {
        self.evaluate_enforced(t, state)
            .map(|(evaluation, _)| evaluation)
    }

    /// [`Simulator::evaluate`], with the state as evaluated (its prescribed entries from their
    /// trajectories, each trajectory evaluated once).
    fn evaluate_enforced(
        &mut self,
        t: f64,
        state: &State<N>,
    ) -> Result<(Evaluation<N>, State<N>), SimError> {
        let mut state = *state;
        let mut prescribed_qdd = [0.0; N];
        for (i, trajectory) in self.prescribed.iter().enumerate() {
            if let Some(tr) = trajectory {
                (state.q[i], state.qd[i], prescribed_qdd[i]) = tr.eval(t);
            }
        }
        if M::euler_singularity_margin(&state.q) < SINGULARITY_MARGIN {
            return Err(SimError::EulerSingularity {
                t,
                angle: M::COORDINATES[4.min(N - 1)],
                value: state.q[4.min(N - 1)],
            });
        }
        let (road, road_rate) = self.road_at(t);
        if self.prescribed.iter().all(Option::is_none) {
            return Ok((self.evaluate_free(t, &state, &road, &road_rate)?, state));
        }
        let p = &self.params;
        let (h, mut c, g) = dynamics_terms_of::<M, N, R>(p, &state.q, &state.qd, &road, &road_rate);
        let mut jb = [[0.0; N]; 6];
        M::platform_jacobian(p, &state.q, &mut jb);
        let applied = (self.forces)(t, &state);
        let q_applied = generalized_forces(&jb, &applied.joint, &applied.wrench);
        if let Some(lifted) = self.lifted_terms(t, &state) {
            for i in 0..N {
                c[i] += lifted[i];
            }
        }

        let free: [bool; N] = core::array::from_fn(|i| self.prescribed[i].is_none());
        let b: [f64; N] = core::array::from_fn(|i| q_applied[i] - c[i] - g[i]);
        let qdd =
            hybrid_accelerations(&h, &b, &prescribed_qdd, &free).ok_or(SimError::Singular { t })?;
        let mut prescribed_forces = [0.0; N];
        for (i, trajectory) in self.prescribed.iter().enumerate() {
            if trajectory.is_some() {
                let inertial: f64 = (0..N).map(|j| h[i][j] * qdd[j]).sum();
                prescribed_forces[i] = inertial + c[i] + g[i] - q_applied[i];
            }
        }
        let finite = qdd
            .iter()
            .chain(&prescribed_forces)
            .chain(&state.q)
            .chain(&state.qd)
            .all(|x| x.is_finite());
        if !finite {
            return Err(SimError::NotFinite { t });
        }
        Ok((
            Evaluation {
                qdd,
                prescribed_forces,
            },
            state,
        ))
    }

    /// Every coordinate free: the generated forward dynamics, whose factorization of `H` skips
    /// its structural zeros.
    fn evaluate_free(
        &mut self,
        t: f64,
        state: &State<N>,
        road: &[f64; R],
        road_rate: &[f64; R],
    ) -> Result<Evaluation<N>, SimError> {
        let p = &self.params;
        let mut jb = [[0.0; N]; 6];
        M::platform_jacobian(p, &state.q, &mut jb);
        let applied = (self.forces)(t, state);
        let mut tau = generalized_forces(&jb, &applied.joint, &applied.wrench);
        if let Some(lifted) = self.lifted_terms(t, state) {
            for i in 0..N {
                tau[i] -= lifted[i];
            }
        }
        let mut qdd = [0.0; N];
        M::forward_dynamics(p, &state.q, &state.qd, &tau, road, road_rate, &mut qdd);
        if !qdd
            .iter()
            .chain(&state.q)
            .chain(&state.qd)
            .all(|x| x.is_finite())
        {
            // A singular H (an Euler singularity) divides by zero in the factorization.
            return Err(SimError::NotFinite { t });
        }
        Ok(Evaluation {
            qdd,
            prescribed_forces: [0.0; N],
        })
    }

    /// `d/dt (q, qd) = (qd, qdd)` at `(t, state)`.
    pub fn derivative(&mut self, t: f64, state: &State<N>) -> Derivative<N, SimError> {
        let (evaluation, rates) = self.evaluate_enforced(t, state)?;
        Ok(State {
            q: rates.qd,
            qd: evaluation.qdd,
        })
    }

    /// Advances `(t, state)` to `t_end` with `stepper`; the prescribed coordinates end exactly
    /// on their trajectories.
    ///
    /// With unilateral corners, every lift-off and touch-down on the way is located (see
    /// [`ContactEvent`]) and dropped; [`Simulator::advance_with_events`] reports them.
    pub fn advance(
        &mut self,
        stepper: &mut Stepper<N>,
        t: &mut f64,
        state: &mut State<N>,
        t_end: f64,
    ) -> Result<(), SimError> {
        self.advance_with_events(stepper, t, state, t_end, &mut |_| {})
    }

    /// Kinetic energy, potential energy (gravity and springs) and dissipation function at
    /// `(t, state)`, of the linear model: a unilateral wheel off the road still counts its
    /// spring's energy.
    pub fn energies(&self, t: f64, state: &State<N>) -> (f64, f64, f64) {
        let (road, road_rate) = self.road_at(t);
        let p = &self.params;
        (
            M::kinetic_energy(p, &state.q, &state.qd),
            M::potential_energy(p, &state.q, &road),
            M::dissipation(p, &state.q, &state.qd, &road_rate),
        )
    }

    /// Runs from `(t0, state)` for `duration`, calling `observe` with every output sample (the
    /// initial one included), one every `interval` seconds.
    pub fn run(
        &mut self,
        integrator: Integrator,
        t0: f64,
        state: State<N>,
        duration: f64,
        interval: f64,
        mut observe: impl FnMut(&Sample<N>),
    ) -> Result<Run<N>, SimError> {
        let observe = |sample: &Sample<N>| {
            observe(sample);
            ControlFlow::Continue(())
        };
        self.run_with_events(integrator, t0, state, duration, interval, observe, |_| {})
    }

    /// [`Simulator::run`], calling `on_event` with every lift-off and touch-down of a
    /// unilateral corner as it is located (before the samples after it); the run ends early,
    /// at the sample where `observe` says [`ControlFlow::Break`] (the returned [`Run`]'s `t`
    /// says when). The wheels' modes start from the signs of their loads at `(t0, state)`
    /// ([`Simulator::settle_contacts`]).
    #[allow(clippy::too_many_arguments)]
    pub fn run_with_events(
        &mut self,
        integrator: Integrator,
        t0: f64,
        state: State<N>,
        duration: f64,
        interval: f64,
        observe: impl FnMut(&Sample<N>) -> ControlFlow<()>,
        on_event: impl FnMut(ContactEvent),
    ) -> Result<Run<N>, SimError> {
        let ticks = Ticks {
            period: f64::INFINITY,
            on_tick: |_: f64, _: &State<N>| {},
        };
        self.run_with_ticks(
            integrator, t0, state, duration, interval, ticks, observe, on_event,
        )
    }

    /// [`Simulator::run_with_events`] for a controller that acts at a rate: `ticks.on_tick`
    /// is called at `t0` (before anything else is evaluated) and every `ticks.period` after,
    /// the integration stopping at each, so that forces it sets for [`Simulator::forces`] to
    /// apply (through a cell both share) hold exactly from one tick to the next. A tick at a
    /// sample's time (within a billionth of the period) comes before the sample is evaluated.
    #[allow(clippy::too_many_arguments)]
    pub fn run_with_ticks(
        &mut self,
        integrator: Integrator,
        t0: f64,
        state: State<N>,
        duration: f64,
        interval: f64,
        mut ticks: Ticks<impl FnMut(f64, &State<N>)>,
        mut observe: impl FnMut(&Sample<N>) -> ControlFlow<()>,
        mut on_event: impl FnMut(ContactEvent),
    ) -> Result<Run<N>, SimError> {
        let usable = duration.is_finite() && duration >= 0.0 && interval.is_finite();
        if !(usable && interval > 0.0 && ticks.period > 0.0) {
            return Err(SimError::InvalidRun);
        }
        let mut stepper = Stepper::new(integrator).with_horizon(t0, t0 + duration);
        let mut t = t0;
        let mut state = state;
        self.enforce(t, &mut state);
        let period = ticks.period;
        let mut ticked = 0u64;
        if period.is_finite() {
            (ticks.on_tick)(t, &state);
            ticked = 1;
        }
        self.settle_contacts(t, &state);
        // Samples on the grid t0 + k interval up to the duration (never past it), and one at
        // the end when the duration is not a multiple of the interval.
        let on_grid = (duration / interval * (1.0 + 1e-12)).floor() as usize;
        let end = t0 + duration;
        let last_on_grid = t0 + interval * on_grid as f64;
        let extra = usize::from(end - last_on_grid > 1e-9 * interval);
        let tick_time = |ticked: u64| {
            if period.is_finite() {
                t0 + ticked as f64 * period
            } else {
                f64::INFINITY
            }
        };
        let close = if period.is_finite() {
            1e-9 * period
        } else {
            0.0
        };
        for k in 0..=on_grid + extra {
            let target = if k > on_grid {
                end
            } else {
                (t0 + interval * k as f64).min(end)
            };
            // To the sample, stopping at every tick on the way.
            loop {
                let tick = tick_time(ticked);
                let stop = if tick < target - close { tick } else { target };
                self.advance_with_events(&mut stepper, &mut t, &mut state, stop, &mut on_event)?;
                if stop >= target {
                    break;
                }
                (ticks.on_tick)(t, &state);
                ticked += 1;
            }
            if tick_time(ticked) <= t + close {
                (ticks.on_tick)(t, &state);
                ticked += 1;
            }
            let evaluation = self.evaluate(t, &state)?;
            let sample = Sample {
                t,
                state,
                evaluation,
            };
            if observe(&sample).is_break() {
                break;
            }
        }
        Ok(Run {
            state,
            t,
            steps: stepper.steps(),
        })
    }
}

/// The clock of a controller that acts at a rate ([`Simulator::run_with_ticks`]).
#[derive(Clone, Copy, Debug)]
pub struct Ticks<T> {
    /// Time from one tick to the next, s: positive; infinite for none at all.
    pub period: f64,
    /// Called at each tick with the time and the state.
    pub on_tick: T,
}

/// One output sample of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample<const N: usize> {
    /// Time, s.
    pub t: f64,
    /// The state.
    pub state: State<N>,
    /// Accelerations and the forces of the prescribed coordinates.
    pub evaluation: Evaluation<N>,
}

/// The end of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Run<const N: usize> {
    /// Final state.
    pub state: State<N>,
    /// Final time, s.
    pub t: f64,
    /// Accepted integrator steps.
    pub steps: usize,
}
