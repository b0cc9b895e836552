//! Time integration of `y' = f(t, y)` on the mechanical state: fixed-step RK4 and an adaptive
//! Dormand–Prince 5(4) with error control. Neither allocates.
//!
//! Written by hand: in this crate only `src/models/` is generated.

use super::State;

/// Which integrator to use and how finely.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Integrator {
    /// Classical fourth-order Runge–Kutta with a fixed step, s.
    Rk4 {
        /// The step, s.
        step: f64,
    },
    /// Dormand–Prince 5(4) with local error per step below `tolerance` (mixed absolute and
    /// relative), the step adapted.
    Adaptive {
        /// Error tolerance per step, both absolute and relative.
        tolerance: f64,
        /// Largest step allowed, s.
        max_step: f64,
    },
}

/// The time derivative of the state, or why it could not be evaluated.
pub type Derivative<const N: usize, E> = Result<State<N>, E>;

fn axpy<const N: usize>(y: &State<N>, terms: &[(f64, &State<N>)]) -> State<N> {
    let mut out = *y;
    for &(c, k) in terms {
        for i in 0..N {
            out.q[i] += c * k.q[i];
            out.qd[i] += c * k.qd[i];
        }
    }
    out
}

/// One RK4 step of size `h` from `(t, y)`.
pub fn rk4_step<const N: usize, E>(
    f: &mut impl FnMut(f64, &State<N>) -> Derivative<N, E>,
    t: f64,
    y: &State<N>,
    h: f64,
) -> Result<State<N>, E> {
    let k1 = f(t, y)?;
    let k2 = f(t + 0.5 * h, &axpy(y, &[(0.5 * h, &k1)]))?;
    let k3 = f(t + 0.5 * h, &axpy(y, &[(0.5 * h, &k2)]))?;
    let k4 = f(t + h, &axpy(y, &[(h, &k3)]))?;
    Ok(axpy(
        y,
        &[
            (h / 6.0, &k1),
            (h / 3.0, &k2),
            (h / 3.0, &k3),
            (h / 6.0, &k4),
        ],
    ))
}

// Dormand–Prince 5(4) tableau.
const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
/// Fifth-order weights (the last row of A: the method is first-same-as-last, so the last stage
/// of an accepted step is the derivative at its end, the first stage of the next step).
const B5: [f64; 7] = [
    35.0 / 384.0,
    0.0,
    500.0 / 1113.0,
    125.0 / 192.0,
    -2187.0 / 6784.0,
    11.0 / 84.0,
    0.0,
];
/// Fourth-order weights, for the error estimate.
const B4: [f64; 7] = [
    5179.0 / 57600.0,
    0.0,
    7571.0 / 16695.0,
    393.0 / 640.0,
    -92097.0 / 339200.0,
    187.0 / 2100.0,
    1.0 / 40.0,
];

/// The adaptive integrator's memory between steps.
#[derive(Clone, Copy, Debug)]
pub struct Adaptive<const N: usize> {
    /// Tolerance per step.
    pub tolerance: f64,
    /// Largest step, s.
    pub max_step: f64,
    /// The step the next attempt starts from, s.
    pub step: f64,
    /// Accepted steps so far.
    pub accepted: usize,
    /// Rejected step attempts so far.
    pub rejected: usize,
    /// The run's time span `(start, end)`, when known: the rate of progress over it tells early
    /// that a run would spend its whole [`STEP_BUDGET`] (see [`StepFailure::TooSlow`]).
    pub horizon: Option<(f64, f64)>,
    /// The derivative where the last step ended (or where a rejected attempt started), for the
    /// next step's first stage: 6 evaluations per step instead of 7.
    first_stage: Option<FirstStage<N>>,
}

/// A derivative `f(t, y)` already evaluated.
#[derive(Clone, Copy, Debug)]
struct FirstStage<const N: usize> {
    t: f64,
    y: State<N>,
    derivative: State<N>,
}

impl<const N: usize> FirstStage<N> {
    /// The derivative, when it is the one at exactly `(t, y)`.
    fn at(&self, t: f64, y: &State<N>) -> Option<State<N>> {
        let same =
            |a: &[f64; N], b: &[f64; N]| a.iter().zip(b).all(|(x, z)| x.to_bits() == z.to_bits());
        (self.t.to_bits() == t.to_bits() && same(&self.y.q, &y.q) && same(&self.y.qd, &y.qd))
            .then_some(self.derivative)
    }
}

impl<const N: usize> Adaptive<N> {
    /// An integrator with a first step guess of `max_step / 100`.
    pub fn new(tolerance: f64, max_step: f64) -> Self {
        Adaptive {
            tolerance,
            max_step,
            step: max_step / 100.0,
            accepted: 0,
            rejected: 0,
            horizon: None,
            first_stage: None,
        }
    }

    /// Forgets the derivative kept from the last step: to be called when the function being
    /// integrated changes other than through `(t, y)` (new controller forces, a wheel's contact
    /// mode), since the next step would otherwise start from the old function's derivative.
    /// [`Adaptive::advance`] calls it first.
    pub fn forget_derivative(&mut self) {
        self.first_stage = None;
    }

    /// The attempts the whole run would take at the rate of progress so far, checked every
    /// [`PROGRESS_CHECK`] attempts: a failure when that exceeds [`STEP_BUDGET`].
    fn check_progress(&self, t: f64) -> Result<(), StepFailure> {
        let attempts = self.accepted + self.rejected;
        let Some((start, end)) = self.horizon else {
            return Ok(());
        };
        if attempts == 0 || !attempts.is_multiple_of(PROGRESS_CHECK) {
            return Ok(());
        }
        let done = (t - start).max(0.0);
        let projected = attempts as f64 * (end - start) / done;
        if projected > STEP_BUDGET as f64 {
            return Err(StepFailure::TooSlow {
                t,
                step: self.step,
                projected,
            });
        }
        Ok(())
    }

    /// Advances `(t, y)` to exactly `t_end`, in as many accepted steps as the tolerance needs;
    /// fails when the step no longer advances the time or [`STEP_BUDGET`] attempts are spent.
    /// `f` may differ from the last call's: the derivative kept from before is not used.
    pub fn advance<E: From<StepFailure>>(
        &mut self,
        f: &mut impl FnMut(f64, &State<N>) -> Derivative<N, E>,
        t: &mut f64,
        y: &mut State<N>,
        t_end: f64,
    ) -> Result<(), E> {
        self.forget_derivative();
        while *t < t_end {
            self.step(f, t, y, t_end)?;
        }
        Ok(())
    }

    /// Takes one accepted step from `(t, y)` towards `t_end` (never past it), after as many
    /// rejected attempts as the tolerance needs. When `(t, y)` is where the last step ended, its
    /// first stage is that step's last (call [`Adaptive::forget_derivative`] when `f` changed).
    pub fn step<E: From<StepFailure>>(
        &mut self,
        f: &mut impl FnMut(f64, &State<N>) -> Derivative<N, E>,
        t: &mut f64,
        y: &mut State<N>,
        t_end: f64,
    ) -> Result<(), E> {
        while *t < t_end {
            let remaining = t_end - *t;
            let natural = self.step.min(self.max_step);
            let h = natural.min(remaining);
            // A step that leaves t unchanged (and is not the sliver that lands on t_end)
            // would be tried forever.
            if h < remaining && *t + h == *t {
                return Err(StepFailure::Underflow { t: *t, step: h }.into());
            }
            self.check_progress(*t)?;
            if self.accepted + self.rejected >= STEP_BUDGET {
                let attempts = self.accepted + self.rejected;
                return Err(StepFailure::Budget { t: *t, attempts }.into());
            }
            let next = if h == remaining { t_end } else { *t + h };
            let first = match self.first_stage.take().and_then(|kept| kept.at(*t, y)) {
                Some(derivative) => derivative,
                None => f(*t, y)?,
            };
            let (candidate, error, last) = dopri_step(f, *t, y, h, next, &first, self.tolerance)?;
            // Step size control with the usual safety factor and bounds on the change.
            let factor = if error == 0.0 {
                5.0
            } else {
                (0.9 * error.powf(-0.2)).clamp(0.2, 5.0)
            };
            if error <= 1.0 {
                *t = next;
                *y = candidate;
                self.first_stage = Some(FirstStage {
                    t: next,
                    y: candidate,
                    derivative: last,
                });
                self.accepted += 1;
                // A step shortened to land on t_end says nothing about the step to try next.
                if h == natural {
                    self.step = (h * factor).min(self.max_step);
                }
                return Ok(());
            }
            self.rejected += 1;
            self.step = h * factor.min(1.0);
            // The next attempt starts where this one did.
            self.first_stage = Some(FirstStage {
                t: *t,
                y: *y,
                derivative: first,
            });
        }
        Ok(())
    }
}

/// The most step attempts one adaptive integrator makes (two_puma's paper scenario needs a few
/// thousand): a bound on the work of a run that cannot progress.
pub const STEP_BUDGET: usize = 50_000_000;

/// How often, in attempts, an adaptive integrator with a horizon checks its rate of progress.
pub const PROGRESS_CHECK: usize = 100_000;

/// Why an adaptive integration stopped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StepFailure {
    /// The step fell below what changes `t`.
    Underflow {
        /// Time, s.
        t: f64,
        /// The step, s.
        step: f64,
    },
    /// [`STEP_BUDGET`] attempts were made.
    Budget {
        /// Time reached, s.
        t: f64,
        /// Attempts made.
        attempts: usize,
    },
    /// At the rate of progress so far, the run would need more than [`STEP_BUDGET`] attempts:
    /// the equations are stiff for an explicit integrator (a steep friction, a stiff spring).
    TooSlow {
        /// Time reached, s.
        t: f64,
        /// The step the integrator is held to, s.
        step: f64,
        /// The attempts the whole run would take.
        projected: f64,
    },
}

/// An integrator with its state between calls: what [`Integrator`] describes, ready to run.
#[derive(Clone, Copy, Debug)]
pub enum Stepper<const N: usize> {
    /// Fixed-step RK4.
    Rk4 {
        /// The step, s.
        step: f64,
        /// Steps taken so far.
        steps: usize,
    },
    /// Adaptive Dormand–Prince 5(4).
    Adaptive(Adaptive<N>),
}

impl<const N: usize> Stepper<N> {
    /// A stepper for `integrator`.
    pub fn new(integrator: Integrator) -> Self {
        match integrator {
            Integrator::Rk4 { step } => Stepper::Rk4 { step, steps: 0 },
            Integrator::Adaptive {
                tolerance,
                max_step,
            } => Stepper::Adaptive(Adaptive::new(tolerance, max_step)),
        }
    }

    /// The same stepper, told the run's time span so that an adaptive one stops early, with
    /// [`StepFailure::TooSlow`], when the run would spend its whole budget.
    pub fn with_horizon(mut self, start: f64, end: f64) -> Self {
        if let Stepper::Adaptive(a) = &mut self {
            a.horizon = Some((start, end));
        }
        self
    }

    /// Advances `(t, y)` to exactly `t_end`. `f` may differ from the last call's.
    pub fn advance<E: From<StepFailure>>(
        &mut self,
        f: &mut impl FnMut(f64, &State<N>) -> Derivative<N, E>,
        t: &mut f64,
        y: &mut State<N>,
        t_end: f64,
    ) -> Result<(), E> {
        self.forget_derivative();
        while *t < t_end {
            self.step(f, t, y, t_end)?;
        }
        Ok(())
    }

    /// Forgets what the stepper kept of the function being integrated (see
    /// [`Adaptive::forget_derivative`]): to be called between [`Stepper::step`]s when `f`
    /// changed other than through `(t, y)`.
    pub fn forget_derivative(&mut self) {
        if let Stepper::Adaptive(a) = self {
            a.forget_derivative();
        }
    }

    /// Takes one accepted step from `(t, y)` towards `t_end`, never past it (RK4's last step
    /// is shortened to land on `t_end`, a sliver merged into it). An adaptive step starts from
    /// the derivative where the last one ended when `(t, y)` is there (see
    /// [`Stepper::forget_derivative`]).
    pub fn step<E: From<StepFailure>>(
        &mut self,
        f: &mut impl FnMut(f64, &State<N>) -> Derivative<N, E>,
        t: &mut f64,
        y: &mut State<N>,
        t_end: f64,
    ) -> Result<(), E> {
        match self {
            Stepper::Rk4 { step, steps } => {
                if *t >= t_end {
                    return Ok(());
                }
                let h = if t_end - *t < 1.5 * *step {
                    t_end - *t
                } else {
                    *step
                };
                if *t + h == *t {
                    return Err(StepFailure::Underflow { t: *t, step: h }.into());
                }
                *y = rk4_step(f, *t, y, h)?;
                *t = if h == t_end - *t { t_end } else { *t + h };
                *steps += 1;
                Ok(())
            }
            Stepper::Adaptive(a) => a.step(f, t, y, t_end),
        }
    }

    /// The state after one step of exactly `h` from `(t, y)` by the stepper's formula, without
    /// error control or counting: the trial steps that locate an event inside a step already
    /// accepted (so no longer than it).
    pub fn trial<E>(
        &self,
        f: &mut impl FnMut(f64, &State<N>) -> Derivative<N, E>,
        t: f64,
        y: &State<N>,
        h: f64,
    ) -> Result<State<N>, E> {
        match self {
            Stepper::Rk4 { .. } => rk4_step(f, t, y, h),
            Stepper::Adaptive(a) => {
                let first = f(t, y)?;
                Ok(dopri_step(f, t, y, h, t + h, &first, a.tolerance)?.0)
            }
        }
    }

    /// Accepted steps so far.
    pub fn steps(&self) -> usize {
        match self {
            Stepper::Rk4 { steps, .. } => *steps,
            Stepper::Adaptive(a) => a.accepted,
        }
    }
}

/// One Dormand–Prince step of `h` from `(t, y)`, whose first stage `f(t, y)` is `first`: the
/// fifth-order solution at `next` (`t + h`, or the end it lands on), the scaled error norm (≤ 1
/// accepts) and the derivative at the solution, the last stage (first-same-as-last: the fifth
/// order solution is the last stage's state).
#[allow(clippy::too_many_arguments)]
fn dopri_step<const N: usize, E>(
    f: &mut impl FnMut(f64, &State<N>) -> Derivative<N, E>,
    t: f64,
    y: &State<N>,
    h: f64,
    next: f64,
    first: &State<N>,
    tolerance: f64,
) -> Result<(State<N>, f64, State<N>), E> {
    let mut k = [*first; 7];
    for s in 1..6 {
        let mut stage = *y;
        for (j, kj) in k.iter().enumerate().take(s) {
            let a = A[s][j];
            if a != 0.0 {
                stage = axpy(&stage, &[(h * a, kj)]);
            }
        }
        k[s] = f(t + C[s] * h, &stage)?;
    }
    let mut high = *y;
    for i in 0..N {
        let (mut dq5, mut dqd5) = (0.0, 0.0);
        for s in 0..6 {
            dq5 += B5[s] * k[s].q[i];
            dqd5 += B5[s] * k[s].qd[i];
        }
        high.q[i] += h * dq5;
        high.qd[i] += h * dqd5;
    }
    k[6] = f(next, &high)?;
    let mut error: f64 = 0.0;
    for i in 0..N {
        let (mut dq, mut dqd) = (0.0, 0.0);
        for s in 0..7 {
            dq += (B5[s] - B4[s]) * k[s].q[i];
            dqd += (B5[s] - B4[s]) * k[s].qd[i];
        }
        let scale_q = tolerance * (1.0 + y.q[i].abs().max(high.q[i].abs()));
        let scale_qd = tolerance * (1.0 + y.qd[i].abs().max(high.qd[i].abs()));
        error = error
            .max((h * dq).abs() / scale_q)
            .max((h * dqd).abs() / scale_qd);
    }
    Ok((high, error, k[6]))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The harmonic oscillator q'' = -ω² q, whose solution is known exactly.
    fn oscillator(omega: f64) -> impl FnMut(f64, &State<1>) -> Derivative<1, StepFailure> {
        move |_t, y| {
            Ok(State {
                q: y.qd,
                qd: [-omega * omega * y.q[0]],
            })
        }
    }

    #[test]
    fn a_step_that_cannot_advance_the_time_is_an_error_not_an_endless_loop() {
        let mut f = oscillator(5.0);
        let mut y = State {
            q: [1.0],
            qd: [0.0],
        };
        // At t = 1e6 a step of 1e-12 s does not change t.
        let mut t = 1e6;
        let mut integrator = Adaptive::new(1e-300, 1e-12);
        let failure = integrator.advance(&mut f, &mut t, &mut y, 1e6 + 1.0);
        assert!(
            matches!(failure, Err(StepFailure::Underflow { .. })),
            "{failure:?}"
        );
    }

    #[test]
    fn an_adaptive_step_reuses_its_last_stage_until_told_to_forget_it() {
        let calls = core::cell::Cell::new(0usize);
        let mut inner = oscillator(2.0);
        let mut f = |t: f64, y: &State<1>| {
            calls.set(calls.get() + 1);
            inner(t, y)
        };
        let mut y = State {
            q: [1.0],
            qd: [0.0],
        };
        let mut t = 0.0;
        let mut integrator = Adaptive::new(1e-6, 1e-3);
        integrator.step = 1e-3;
        integrator.step(&mut f, &mut t, &mut y, 1.0).unwrap();
        assert_eq!(calls.get(), 7, "the first step evaluates every stage");
        for steps in 1..=5 {
            integrator.step(&mut f, &mut t, &mut y, 1.0).unwrap();
            assert_eq!(calls.get(), 7 + 6 * steps, "a step after an accepted one");
        }
        integrator.forget_derivative();
        integrator.step(&mut f, &mut t, &mut y, 1.0).unwrap();
        assert_eq!(
            calls.get(),
            7 + 6 * 5 + 7,
            "after forgetting, all seven again"
        );
        // A state changed between steps is a new first stage, without being told.
        y.q[0] += 1e-9;
        integrator.step(&mut f, &mut t, &mut y, 1.0).unwrap();
        assert_eq!(calls.get(), 7 + 6 * 5 + 7 + 7);
        assert_eq!(integrator.rejected, 0);
    }

    #[test]
    fn rk4_is_fourth_order() {
        let errors: Vec<f64> = [0.01, 0.005]
            .iter()
            .map(|&h| {
                let mut f = oscillator(3.0);
                let mut y = State {
                    q: [1.0],
                    qd: [0.0],
                };
                let steps = (2.0 / h) as usize;
                for k in 0..steps {
                    y = rk4_step(&mut f, k as f64 * h, &y, h).unwrap();
                }
                (y.q[0] - (3.0f64 * 2.0).cos()).abs()
            })
            .collect();
        let order = (errors[0] / errors[1]).log2();
        assert!((order - 4.0).abs() < 0.2, "observed order {order}");
    }

    #[test]
    fn the_adaptive_integrator_meets_its_tolerance() {
        for tolerance in [1e-6, 1e-9, 1e-12] {
            let mut f = oscillator(5.0);
            let mut y = State {
                q: [1.0],
                qd: [0.0],
            };
            let mut t = 0.0;
            let mut integrator = Adaptive::new(tolerance, 0.1);
            integrator.advance(&mut f, &mut t, &mut y, 3.0).unwrap();
            assert_eq!(t, 3.0);
            let error = (y.q[0] - (5.0f64 * 3.0).cos()).abs();
            // Global error stays within a modest multiple of the per-step tolerance.
            assert!(
                error < 100.0 * tolerance,
                "tolerance {tolerance}: error {error}"
            );
        }
    }
}
