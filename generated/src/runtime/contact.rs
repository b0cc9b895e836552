//! Unilateral corners: which wheels are on the road, and the instants they leave it or land.
//!
//! A unilateral corner's force is `max(0, K δ + C δ̇)`. The right-hand side is continuous there
//! but has a kink, and a step of a fifth-order integrator across it loses its order (its error
//! estimate no longer describes the error). So
//! the runtime holds each wheel's mode (on the road or off it) fixed within a step, takes the
//! step, and when a wheel's load `K δ + C δ̇` has changed sign against its mode, cuts the step at
//! the switch: the earliest sign change is bracketed by trial steps from the step's start
//! (Illinois' regula falsi on the step length) until the bracket is below [`EVENT_TOLERANCE`];
//! the step ends at the bracket's far side, where the mode flips.
//!
//! Written by hand: in this crate only `src/models/` is generated.

use super::{Applied, SimError, Simulator, State, Stepper};
use crate::{Contact, Dynamics};

/// The width, s, to which a lift-off or touch-down is located.
pub const EVENT_TOLERANCE: f64 = 1e-12;

/// The most trial steps one event's location takes.
const MAX_TRIALS: usize = 100;

/// What happened at a corner.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ContactChange {
    /// The wheel left the road: the spring-damper would have pulled.
    LiftOff,
    /// The wheel landed: the spring-damper pushes again.
    TouchDown,
}

/// A wheel of a unilateral corner leaving the road or landing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactEvent {
    /// When, s (to [`EVENT_TOLERANCE`]).
    pub t: f64,
    /// The corner's index (the order of `CORNER_NAMES`).
    pub corner: usize,
    /// Lift-off or touch-down.
    pub change: ContactChange,
}

/// The corners whose load's sign disagrees with their mode: `touching` with a negative load, or
/// off the road with a positive one. Linear corners are always touching.
fn disagreeing<const R: usize>(touching: &[bool; R], loads: &[f64; R]) -> [bool; R] {
    core::array::from_fn(|i| {
        if touching[i] {
            loads[i] < 0.0
        } else {
            loads[i] > 0.0
        }
    })
}

/// The step length in `(0, full]` at which corner `corner`'s load first takes the sign it has at
/// `full`, by Illinois' regula falsi: `load(h)` is the load after a trial step of length `h`,
/// whose sign at `0` is the mode's (or zero) and at `full` the other. Returns the far side of
/// the final bracket, where the sign has changed.
fn locate<E>(
    mut load: impl FnMut(f64) -> Result<f64, E>,
    at_start: f64,
    full: f64,
    at_full: f64,
) -> Result<f64, E> {
    let (mut lo, mut g_lo) = (0.0, at_start);
    let (mut hi, mut g_hi) = (full, at_full);
    let far_negative = at_full < 0.0;
    // Which end was kept last time: Illinois halves the kept end's value when it repeats.
    let mut kept = 0i8;
    for _ in 0..MAX_TRIALS {
        if hi - lo <= EVENT_TOLERANCE {
            break;
        }
        let secant = if g_hi != g_lo {
            hi - g_hi * (hi - lo) / (g_hi - g_lo)
        } else {
            0.5 * (lo + hi)
        };
        // Stay strictly inside the bracket so that every trial shrinks it.
        let inner = EVENT_TOLERANCE.min(0.25 * (hi - lo));
        let h = secant.clamp(lo + inner, hi - inner);
        let g = load(h)?;
        if g != 0.0 && (g < 0.0) == far_negative {
            // Same side as the far end: the switch is before h.
            hi = h;
            g_hi = g;
            if kept == -1 {
                g_lo *= 0.5;
            }
            kept = -1;
        } else {
            lo = h;
            g_lo = g;
            if kept == 1 {
                g_hi *= 0.5;
            }
            kept = 1;
        }
    }
    Ok(hi)
}

impl<M, F, const N: usize, const R: usize> Simulator<M, F, N, R>
where
    M: Dynamics<N, R>,
    F: FnMut(f64, &State<N>) -> Applied<N>,
{
    /// Whether any corner is unilateral: then runs locate lift-offs and touch-downs.
    pub fn has_unilateral_corners(&self) -> bool {
        self.contact.contains(&Contact::Unilateral)
    }

    /// Each corner's spring-damper load `K δ + C δ̇` at `(t, state)` as the linear model has it,
    /// and the vertical row `∂z_i/∂q` of its upper point (the prescribed coordinates from their
    /// trajectories).
    pub fn suspension_at(&self, t: f64, state: &State<N>) -> ([f64; R], [[f64; N]; R]) {
        let mut state = *state;
        self.enforce(t, &mut state);
        let (road, road_rate) = self.road_at(t);
        let mut loads = [0.0; R];
        let mut rows = [[0.0; N]; R];
        M::suspension(
            &self.params,
            &state.q,
            &state.qd,
            &road,
            &road_rate,
            &mut loads,
            &mut rows,
        );
        (loads, rows)
    }

    /// The force each wheel exerts at `(t, state)`, N: the spring-damper's load, or zero for a
    /// unilateral corner whose wheel is off the road.
    pub fn corner_loads(&self, t: f64, state: &State<N>) -> [f64; R] {
        let (loads, _) = self.suspension_at(t, state);
        core::array::from_fn(|i| if self.touching[i] { loads[i] } else { 0.0 })
    }

    /// Sets each unilateral corner's mode from the sign of its load at `(t, state)` (on the road
    /// while it pushes); linear corners stay on the road. A run does this at its start; call it
    /// before [`Simulator::advance`] on a state of your own.
    pub fn settle_contacts(&mut self, t: f64, state: &State<N>) {
        let (loads, _) = self.suspension_at(t, state);
        self.touching =
            core::array::from_fn(|i| self.contact[i] == Contact::Linear || loads[i] > 0.0);
    }

    /// What the wheels off the road take out of `C + G`: `Σ loads[i] rows[i]` over them.
    pub(super) fn lifted_terms(&self, t: f64, state: &State<N>) -> Option<[f64; N]> {
        if self.touching.iter().all(|&on| on) {
            return None;
        }
        let (loads, rows) = self.suspension_at(t, state);
        let mut terms = [0.0; N];
        for i in (0..R).filter(|&i| !self.touching[i]) {
            for (term, row) in terms.iter_mut().zip(&rows[i]) {
                *term += loads[i] * row;
            }
        }
        Some(terms)
    }

    /// [`Simulator::advance`], calling `on_event` with every lift-off and touch-down of a
    /// unilateral corner, in time order. Each step is taken with the wheels' modes fixed; a step
    /// at whose end a load has changed sign against its wheel's mode is cut at the earliest such
    /// change, located to [`EVENT_TOLERANCE`], where that wheel's mode flips.
    pub fn advance_with_events(
        &mut self,
        stepper: &mut Stepper<N>,
        t: &mut f64,
        state: &mut State<N>,
        t_end: f64,
        on_event: &mut dyn FnMut(ContactEvent),
    ) -> Result<(), SimError> {
        if !self.has_unilateral_corners() {
            let mut f = |t: f64, y: &State<N>| self.derivative(t, y);
            stepper.advance(&mut f, t, state, t_end)?;
            self.enforce(*t, state);
            return Ok(());
        }
        // The forces may have changed since the last call (a controller between samples).
        stepper.forget_derivative();
        while *t < t_end {
            let (t0, y0) = (*t, *state);
            let mut f = |t: f64, y: &State<N>| self.derivative(t, y);
            stepper.step(&mut f, t, state, t_end)?;
            self.cut_at_switch(stepper, t0, &y0, t, state, on_event)?;
        }
        self.enforce(*t, state);
        Ok(())
    }

    /// After a step from `(t0, y0)` to `(t, state)`: when a wheel's load changed sign against
    /// its mode, moves `(t, state)` back to the earliest switch and flips the modes there.
    fn cut_at_switch(
        &mut self,
        stepper: &mut Stepper<N>,
        t0: f64,
        y0: &State<N>,
        t: &mut f64,
        state: &mut State<N>,
        on_event: &mut dyn FnMut(ContactEvent),
    ) -> Result<(), SimError> {
        let unilateral: [bool; R] =
            core::array::from_fn(|i| self.contact[i] == Contact::Unilateral);
        let (loads, _) = self.suspension_at(*t, state);
        let wrong = disagreeing(&self.touching, &loads);
        if !(0..R).any(|i| wrong[i] && unilateral[i]) {
            return Ok(());
        }
        let (start_loads, _) = self.suspension_at(t0, y0);
        let full = *t - t0;
        let mut earliest = full;
        let mut at_earliest = *state;
        for i in (0..R).filter(|&i| wrong[i] && unilateral[i]) {
            // Searched up to the earliest switch found so far, where it may not have switched.
            let far = self.suspension_at(t0 + earliest, &at_earliest).0[i];
            if !disagreeing(&[self.touching[i]], &[far])[0] {
                continue;
            }
            let mut load_after = |h: f64| -> Result<f64, SimError> {
                let mut f = |t: f64, y: &State<N>| self.derivative(t, y);
                let y = stepper.trial(&mut f, t0, y0, h)?;
                Ok(self.suspension_at(t0 + h, &y).0[i])
            };
            earliest = locate(&mut load_after, start_loads[i], earliest, far)?;
            let mut f = |t: f64, y: &State<N>| self.derivative(t, y);
            at_earliest = stepper.trial(&mut f, t0, y0, earliest)?;
        }
        if earliest < full {
            *state = at_earliest;
            *t = t0 + earliest;
        }
        let (loads, _) = self.suspension_at(*t, state);
        let flipped = disagreeing(&self.touching, &loads);
        for i in (0..R).filter(|&i| flipped[i] && unilateral[i]) {
            // Another contact mode is another derivative at the same state.
            stepper.forget_derivative();
            self.touching[i] = !self.touching[i];
            on_event(ContactEvent {
                t: *t,
                corner: i,
                change: if self.touching[i] {
                    ContactChange::TouchDown
                } else {
                    ContactChange::LiftOff
                },
            });
        }
        Ok(())
    }
}

/// The forward dynamics with the wheels that `touching` marks off the road taken out, and its
/// derivatives: what a linearizing controller needs on either side of contact. With the
/// corners off the road removed, `tau` is reduced by `Σ loads[i] rows[i]` (see
/// `Dynamics::suspension`), the generated `forward_dynamics_derivatives` gives `qdd` and its
/// derivatives at that `tau`, and each removed corner's `suspension_derivatives` adds
/// `-H⁻¹ ∂(loads[i] rows[i])/∂x` to `∂qdd/∂x`. With every wheel on the road it is exactly the
/// generated function's result.
#[allow(clippy::too_many_arguments)]
pub fn unilateral_forward_dynamics_derivatives<M, const N: usize, const R: usize>(
    p: &M::Params,
    q: &[f64; N],
    qd: &[f64; N],
    tau: &[f64; N],
    road: &[f64; R],
    road_rate: &[f64; R],
    touching: &[bool; R],
    qdd: &mut [f64; N],
    dqdd_dq: &mut [[f64; N]; N],
    dqdd_dqd: &mut [[f64; N]; N],
    dqdd_dtau: &mut [[f64; N]; N],
) where
    M: crate::Linearization<N, R>,
{
    let (mut loads, mut rows) = ([0.0; R], [[0.0; N]; R]);
    M::suspension(p, q, qd, road, road_rate, &mut loads, &mut rows);
    let mut reduced = *tau;
    for i in (0..R).filter(|&i| !touching[i]) {
        for (t, row) in reduced.iter_mut().zip(&rows[i]) {
            *t -= loads[i] * row;
        }
    }
    M::forward_dynamics_derivatives(
        p, q, qd, &reduced, road, road_rate, qdd, dqdd_dq, dqdd_dqd, dqdd_dtau,
    );
    if touching.iter().all(|&on| on) {
        return;
    }
    let (mut dq, mut dqd) = ([[[0.0; N]; N]; R], [[[0.0; N]; N]; R]);
    M::suspension_derivatives(p, q, qd, road, road_rate, &mut dq, &mut dqd);
    for (derivative, corners) in [(dqdd_dq, &dq), (dqdd_dqd, &dqd)] {
        let mut removed = [[0.0; N]; N];
        for i in (0..R).filter(|&i| !touching[i]) {
            for (sum, part) in removed.iter_mut().zip(&corners[i]) {
                for (s, x) in sum.iter_mut().zip(part) {
                    *s += x;
                }
            }
        }
        // ∂qdd/∂x -= H⁻¹ Σ ∂(loads[i] rows[i])/∂x.
        for (out, inverse) in derivative.iter_mut().zip(dqdd_dtau.iter()) {
            for (k, o) in out.iter_mut().enumerate() {
                *o -= (0..N).map(|j| inverse[j] * removed[j][k]).sum::<f64>();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_switch_of_a_smooth_load_is_found_to_the_tolerance() {
        // Load cos(h) from 1 at h = 0: the sign changes at π/2.
        let root = locate::<()>(|h| Ok(h.cos()), 1.0, 3.0, 3.0f64.cos()).unwrap();
        let half_pi = core::f64::consts::FRAC_PI_2;
        assert!(
            root >= half_pi && root - half_pi <= 2.0 * EVENT_TOLERANCE,
            "{root}"
        );
        assert!(
            root.cos() < 0.0,
            "the far side of the bracket has the new sign"
        );
    }

    #[test]
    fn a_steep_load_is_bracketed_too() {
        // A load that stays positive nearly to the end, then falls: regula falsi alone would
        // creep from one side; Illinois' halving keeps the bracket shrinking.
        let load = |h: f64| Ok::<f64, ()>(1.0 - (h / 0.999).powi(60));
        let root = locate(load, 1.0, 1.0, load(1.0).unwrap()).unwrap();
        assert!((root - 0.999).abs() < 1e-11, "{root}");
    }

    #[test]
    fn only_a_load_against_the_mode_disagrees() {
        let modes = [true, true, false, false];
        let loads = [1.0, -1.0, 1.0, -1.0];
        assert_eq!(disagreeing(&modes, &loads), [false, true, true, false]);
        assert_eq!(disagreeing(&modes, &[0.0; 4]), [false; 4]);
    }
}
