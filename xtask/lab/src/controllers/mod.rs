//! The example controllers, written against the generated crate's public API as a user's would
//! be: the paper's carrying task (`carry`) and a turn at speed that keeps every wheel on the road
//! (`turn`).

use serde::Deserialize;

pub mod carry;
pub mod turn;

/// The `[controller]` table of a scenario: its `kind` and the task.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ControllerSpec {
    /// Two hands carry one object along a path (a scenario with the closing [[constraint]]).
    Carry(carry::CarrySpec),
    /// A turn at speed while arms swing outward, optionally supervised to keep the wheels down.
    Turn(turn::TurnSpec),
}

impl ControllerSpec {
    /// The values are usable.
    pub fn check(&self) -> Result<(), String> {
        match self {
            ControllerSpec::Carry(c) => c.check(),
            ControllerSpec::Turn(t) => t.check(),
        }
    }
}
