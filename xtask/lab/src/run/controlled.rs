//! A plain run's controller as its two callers share it: the simulator's forces, which call it
//! at every evaluation or apply the forces of its last tick, and the sample callback, which asks
//! it for its columns and lets it learn. Both hold the controller at once, so it sits in a cell;
//! its errors are kept for the run to stop on, since the simulator's forces cannot fail.

use std::cell::{Cell, RefCell};

use generated::Kinematics;
use generated::runtime::{Applied, Road, State};

use crate::controllers::{Controller, Measured, Moment, tick_period};

/// The controller of a run without constraints, once it is built.
pub(super) struct Controlled<M: Kinematics<N, R, F>, const N: usize, const R: usize, const F: usize>
{
    controller: RefCell<Option<Box<dyn Controller<M, N, R, F>>>>,
    /// The forces of its last tick, for a controller with a rate.
    held: Cell<Applied<N>>,
    /// The first error it gave, with when.
    failed: RefCell<Option<String>>,
    params: M::Params,
    road: [Road; R],
}

impl<M: Kinematics<N, R, F>, const N: usize, const R: usize, const F: usize>
    Controlled<M, N, R, F>
{
    /// No controller yet, for a model with `params` on `road`.
    pub(super) fn new(params: M::Params, road: [Road; R]) -> Self {
        Controlled {
            controller: RefCell::new(None),
            held: Cell::new(Applied::NONE),
            failed: RefCell::new(None),
            params,
            road,
        }
    }

    /// From now on, `controller` acts.
    pub(super) fn set(&self, controller: Box<dyn Controller<M, N, R, F>>) {
        *self.controller.borrow_mut() = Some(controller);
    }

    /// Its tick period, s: infinite for none (no controller, or one without a rate).
    pub(super) fn period(&self) -> f64 {
        tick_period(self.controller.borrow().as_ref().and_then(|c| c.rate()))
    }

    /// Its columns in the run's table.
    pub(super) fn columns(&self) -> Vec<String> {
        let controller = self.controller.borrow();
        let columns = controller.as_ref().map(|c| c.columns()).unwrap_or_default();
        columns.iter().map(|c| c.to_string()).collect()
    }

    /// The forces it applies at `(t, state)`: its law's now when it has no rate, those of its
    /// last tick when it has one; `None` without a controller.
    pub(super) fn forces(&self, t: f64, state: &State<N>) -> Option<Applied<N>> {
        let continuous = self.controller.borrow().as_ref()?.rate().is_none();
        Some(if continuous {
            self.control(t, state)
        } else {
            self.held.get()
        })
    }

    /// A tick at `(t, state)`: its forces, held until the next.
    pub(super) fn tick(&self, t: f64, state: &State<N>) {
        self.held.set(self.control(t, state));
    }

    /// Its columns' values at an output sample, `dt` after the previous one; `None` without a
    /// controller, or when it failed.
    pub(super) fn sample(
        &self,
        t: f64,
        state: &State<N>,
        (road, road_rate): (&[f64; R], &[f64; R]),
        dt: f64,
    ) -> Option<Vec<f64>> {
        let mut controller = self.controller.borrow_mut();
        let now = Moment::new(&self.params, t, state, (road, road_rate), &[]);
        let measured = Measured { dt, squeezes: &[] };
        controller
            .as_mut()?
            .sample(&now, &measured)
            .map_err(|e| self.fail(t, e))
            .ok()
    }

    /// The first error the controller gave, once the run has stopped on it.
    pub(super) fn failure(&self) -> Option<String> {
        self.failed.borrow().clone()
    }

    fn control(&self, t: f64, state: &State<N>) -> Applied<N> {
        let controller = self.controller.borrow();
        let Some(c) = controller.as_ref() else {
            return Applied::NONE;
        };
        let road: [(f64, f64); R] = std::array::from_fn(|i| self.road[i].height_and_rate(t));
        let (heights, rates) = (road.map(|h| h.0), road.map(|h| h.1));
        let now = Moment::new(&self.params, t, state, (&heights, &rates), &[]);
        c.control(&now).unwrap_or_else(|e| {
            self.fail(t, e);
            Applied::NONE
        })
    }

    fn fail(&self, t: f64, error: String) {
        self.failed
            .borrow_mut()
            .get_or_insert(format!("at t = {t} s: {error}"));
    }
}
