//! The example controllers, written against the generated crate's public API as a user's would
//! be: the paper's carrying task (`carry`) and a turn at speed that keeps every wheel on the road
//! (`turn`), and the seam every controller fits: a [`Task`] is what a scenario's `[controller]`
//! table says, a [`Controller`] what a run loop calls.
//!
//! A new controller is a file beside these, with its task (`impl Task`) and its controller
//! (`impl Controller`), and one line in the list below. The plain run loop and the constrained
//! one call it through [`Controller`] alone: at every evaluation of the dynamics when it has no
//! rate, at its ticks (its forces held in between) when it has one; the scenario check asks the
//! task what it drives. Prescribed motions are not controllers: they change which equations the
//! runtime solves (the hybrid dynamics), not the forces, and stay the runtime's.

use generated::Kinematics;
use generated::runtime::{Applied, Constraint, State};
use serde::Deserialize;

pub mod carry;
pub mod turn;

/// Lists the controllers: each line is a controller's `kind` in the `[controller]` table and
/// the task it reads; this writes [`ControllerSpec`] and its dispatch to the [`Task`].
macro_rules! controllers {
    ($($(#[$doc:meta])* $kind:literal => $variant:ident($task:ty),)*) => {
        /// The `[controller]` table of a scenario: its `kind` and the task.
        #[derive(Clone, Debug, Deserialize, PartialEq)]
        #[serde(tag = "kind")]
        pub enum ControllerSpec {
            $($(#[$doc])* #[serde(rename = $kind)] $variant($task),)*
        }

        /// Every controller's `kind` and what it drives, in the order listed.
        pub const KINDS: &[(&str, Drives)] = &[$(($kind, <$task as Task>::DRIVES)),*];

        impl ControllerSpec {
            /// Its `kind` in the `[controller]` table.
            pub fn kind(&self) -> &'static str {
                match self {
                    $(ControllerSpec::$variant(_) => $kind,)*
                }
            }

            /// What it drives.
            pub fn drives(&self) -> Drives {
                match self {
                    $(ControllerSpec::$variant(_) => <$task as Task>::DRIVES,)*
                }
            }

            /// Its ticks per second; `None` when it acts at every evaluation of the dynamics.
            pub fn rate(&self) -> Option<f64> {
                match self {
                    $(ControllerSpec::$variant(task) => task.rate(),)*
                }
            }

            /// The values are usable.
            pub fn check(&self) -> Result<(), String> {
                match self {
                    $(ControllerSpec::$variant(task) => task.check(),)*
                }
            }

            /// Checks the task against the model it is to drive.
            pub fn check_model(&self, model: &codegen::Model) -> Result<(), Mismatch> {
                match self {
                    $(ControllerSpec::$variant(task) => task.check_model(model),)*
                }
            }

            /// The controller for `M` with parameters `params`, starting at `q0`.
            pub fn build<M: Kinematics<N, R, F>, const N: usize, const R: usize, const F: usize>(
                &self,
                params: &M::Params,
                q0: &[f64; N],
            ) -> Result<Box<dyn Controller<M, N, R, F>>, String> {
                match self {
                    $(ControllerSpec::$variant(task) => task.build::<M, N, R, F>(params, q0),)*
                }
            }
        }
    };
}

controllers! {
    /// Two hands carry one object along a path (a scenario with the closing [[constraint]]).
    "carry" => Carry(carry::CarrySpec),
    /// A turn at speed while arms swing outward, optionally supervised to keep the wheels down.
    "turn" => Turn(turn::TurnSpec),
}

/// The kinds of the controllers that drive `drives`, for messages: "`carry`".
pub fn kinds_driving(drives: Drives) -> String {
    let kinds: Vec<String> = KINDS
        .iter()
        .filter(|(_, d)| *d == drives)
        .map(|(kind, _)| format!("`{kind}`"))
        .collect();
    if kinds.is_empty() {
        "none".to_string()
    } else {
        kinds.join(", ")
    }
}

/// What a controller drives, which decides the run loop that takes it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Drives {
    /// A tree: a scenario without [[constraint]] tables.
    Tree,
    /// A closed chain: a scenario whose [[constraint]] tables close the loops it acts on.
    ClosedChain,
}

impl Drives {
    /// In words, for messages.
    pub fn words(self) -> &'static str {
        match self {
            Drives::Tree => "a tree",
            Drives::ClosedChain => "a closed chain",
        }
    }
}

/// A mismatch between a task and the model it is to drive (beyond names the run resolves).
#[derive(Clone, Debug, PartialEq)]
pub enum Mismatch {
    /// What is wrong.
    Refused(String),
    /// A name the model does not have: the message, the name, and the names it does have.
    Unknown {
        /// What is wrong.
        message: String,
        /// The name given.
        name: String,
        /// The names there are, to suggest the nearest.
        names: Vec<String>,
    },
}

/// A controller's task as a scenario's `[controller]` table gives it.
pub trait Task {
    /// What it drives.
    const DRIVES: Drives;

    /// Its ticks per second; `None` when it acts at every evaluation of the dynamics.
    fn rate(&self) -> Option<f64>;

    /// The values are usable.
    fn check(&self) -> Result<(), String>;

    /// Checks the task against the model it is to drive, beyond the names a run resolves.
    fn check_model(&self, _model: &codegen::Model) -> Result<(), Mismatch> {
        Ok(())
    }

    /// The controller for `M` with parameters `params`, starting at `q0`: errors name what
    /// the model lacks.
    fn build<M: Kinematics<N, R, F>, const N: usize, const R: usize, const F: usize>(
        &self,
        params: &M::Params,
        q0: &[f64; N],
    ) -> Result<Box<dyn Controller<M, N, R, F>>, String>;
}

/// Where the machine is when a run asks its controller: the model's parameters, the time, the
/// state, the road under each corner and the loops' constraints (none in a run without them).
#[derive(Clone, Copy, Debug)]
pub struct Moment<'a, P, const N: usize, const R: usize> {
    /// The model's parameters.
    pub params: &'a P,
    /// Time, s.
    pub t: f64,
    /// Coordinates.
    pub q: &'a [f64; N],
    /// Their rates.
    pub qd: &'a [f64; N],
    /// The road's height under each corner, m.
    pub road: &'a [f64; R],
    /// Its rate, m/s.
    pub road_rate: &'a [f64; R],
    /// The constraints that close the loops, as placed at the start.
    pub constraints: &'a [Constraint],
}

impl<'a, P, const N: usize, const R: usize> Moment<'a, P, N, R> {
    /// The moment `t` at `state` on a road of heights and rates `road`.
    pub fn new(
        params: &'a P,
        t: f64,
        state: &'a State<N>,
        road: (&'a [f64; R], &'a [f64; R]),
        constraints: &'a [Constraint],
    ) -> Self {
        Moment {
            params,
            t,
            q: &state.q,
            qd: &state.qd,
            road: road.0,
            road_rate: road.1,
            constraints,
        }
    }
}

/// The time between a controller's ticks, s, for its `rate` (ticks per second): infinite, no
/// ticks, for one that acts at every evaluation (or for no controller).
pub fn tick_period(rate: Option<f64>) -> f64 {
    rate.map_or(f64::INFINITY, |rate| 1.0 / rate)
}

/// What a run measured at an output sample, for a controller that learns from it.
#[derive(Clone, Copy, Debug)]
pub struct Measured<'a> {
    /// Time since the previous sample, s (zero at the first).
    pub dt: f64,
    /// Each constraint's squeeze, N: its force along the line between its two frames.
    pub squeezes: &'a [f64],
}

/// A controller as a run loop calls it, for a model `M` with `N` coordinates, `R` corners and
/// `F` frames.
pub trait Controller<M: Kinematics<N, R, F>, const N: usize, const R: usize, const F: usize> {
    /// Its ticks per second; `None` when it acts at every evaluation of the dynamics.
    fn rate(&self) -> Option<f64>;

    /// The forces it applies at `now`: at every evaluation, or at a tick and held until the
    /// next one.
    fn control(&self, now: &Moment<'_, M::Params, N, R>) -> Result<Applied<N>, String>;

    /// The columns it adds to a run's table.
    fn columns(&self) -> &'static [&'static str];

    /// At an output sample: its columns' values at `now`, then what it learns from `measured`
    /// (the turn's supervisor sets its clock, carry integrates the squeeze error).
    fn sample(
        &mut self,
        now: &Moment<'_, M::Params, N, R>,
        measured: &Measured<'_>,
    ) -> Result<Vec<f64>, String>;
}
