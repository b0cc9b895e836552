//! What a joint is: how its one coordinate moves its link.
//!
//! Every joint kind moves its link about and along one unit axis `a` of its frame: it turns the
//! link by `q` about the axis, slides it by `pitch · q` along it, or both. Its motion subspace
//! (Featherstone's `S`, the `S` of Pinocchio's joint models) is `[turn · a; pitch · a]`, angular
//! over linear, with `turn` 1 or 0:
//!
//! | kind | turns | slides (per unit of `q`) | coordinate |
//! |---|---|---|---|
//! | revolute | yes | no | an angle, rad |
//! | prismatic | no | 1 | a distance, m |
//! | helical (a lead screw) | yes | `pitch`, m/rad | an angle, rad |
//!
//! Because `S` is linear in its two parts, everything a recursion needs of a joint (the velocity
//! a unit rate gives, the generalized force of a wrench, a Jacobian's column, a column of `H`) is
//! the turning part plus `pitch` times the sliding part; [`JointKind::along`] combines them, and
//! the recursions (kinematics, composite inertia, Newton–Euler, the task space) ask for the two
//! parts instead of matching on the kind. The pose as a function of `q` is the one nonlinear
//! piece: a rotation about the axis by `q` where the joint turns, then the slide along it.

use crate::expr::{Arena, Id};
use crate::vector::Vector;

/// How a joint moves its link (see the module's documentation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum JointKind {
    /// Rotation about the axis; the coordinate is an angle, rad.
    Revolute,
    /// Translation along the axis; the coordinate is a distance, m.
    Prismatic,
    /// Rotation about the axis and, with it, translation along it by `pitch` metres per radian
    /// (a lead screw; negative for a left-handed thread); the coordinate is the angle, rad.
    Helical {
        /// Translation along the axis per radian of rotation, m/rad.
        pitch: f64,
    },
}

impl JointKind {
    /// The kinds a model file may name, as an error lists them.
    pub const SPELLINGS: &'static str = "`revolute`, `prismatic` or `helical`";

    /// The kind a model file's `kind` names, with the `pitch` a helical joint needs; `None`
    /// for a name that is not a kind.
    pub fn from_name(name: &str, pitch: Option<f64>) -> Option<Result<JointKind, PitchError>> {
        let kind = match (name, pitch) {
            ("revolute", None) => Ok(JointKind::Revolute),
            ("prismatic", None) => Ok(JointKind::Prismatic),
            ("helical", Some(pitch)) => Ok(JointKind::Helical { pitch }),
            ("helical", None) => Err(PitchError::Missing),
            ("revolute" | "prismatic", Some(_)) => Err(PitchError::NotHelical),
            _ => return None,
        };
        Some(kind)
    }

    /// Its name in a model file.
    pub fn name(self) -> &'static str {
        match self {
            JointKind::Revolute => "revolute",
            JointKind::Prismatic => "prismatic",
            JointKind::Helical { .. } => "helical",
        }
    }

    /// Whether the joint turns its link about the axis.
    pub fn turns(self) -> bool {
        matches!(self, JointKind::Revolute | JointKind::Helical { .. })
    }

    /// How far the joint slides its link along the axis per unit of its coordinate, when it
    /// slides it at all: 1 for a prismatic joint, the pitch for a helical one.
    pub fn slide(self) -> Option<f64> {
        match self {
            JointKind::Revolute => None,
            JointKind::Prismatic => Some(1.0),
            JointKind::Helical { pitch } => Some(pitch),
        }
    }

    /// `unit` (a quantity per unit of translation along the axis) for the joint's slide: as it
    /// is for a prismatic joint, times the pitch for a helical one, zero for a revolute one
    /// (which [`JointKind::along`] never asks for).
    pub fn slid<T: Linear>(self, arena: &mut Arena, unit: T) -> T {
        match self.slide() {
            Some(1.0) => unit,
            by => unit.scaled(arena, by.unwrap_or(0.0)),
        }
    }

    /// What the joint's motion subspace makes of a quantity linear in it: `turning` (the part
    /// of a unit rotation about the axis) where the joint turns, plus `sliding` (the part of a
    /// unit translation along it) times [`JointKind::slide`] where it slides. Each part is
    /// built only when the joint has it.
    pub fn along<T: Linear>(
        self,
        arena: &mut Arena,
        turning: impl FnOnce(&mut Arena) -> T,
        sliding: impl FnOnce(&mut Arena) -> T,
    ) -> T {
        let turned = self.turns().then(|| turning(arena));
        let slid = self.slide().map(|_| {
            let unit = sliding(arena);
            self.slid(arena, unit)
        });
        match (turned, slid) {
            (Some(t), Some(s)) => t.plus(arena, &s),
            (Some(t), None) => t,
            (None, Some(s)) => s,
            (None, None) => unreachable!("every joint kind turns or slides"),
        }
    }
}

/// A helical joint without its pitch, or a pitch on a joint that is not helical.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PitchError {
    /// `kind = "helical"` with no `pitch`.
    Missing,
    /// A `pitch` on a revolute or prismatic joint.
    NotHelical,
}

/// What [`JointKind::along`] combines: a scalar, a 3-vector, or a pair of them (a force and a
/// moment).
pub trait Linear: Sized {
    /// `self + other`.
    fn plus(&self, arena: &mut Arena, other: &Self) -> Self;
    /// `k · self`.
    fn scaled(&self, arena: &mut Arena, k: f64) -> Self;
}

impl Linear for Id {
    fn plus(&self, arena: &mut Arena, other: &Id) -> Id {
        arena.add(*self, *other)
    }

    fn scaled(&self, arena: &mut Arena, k: f64) -> Id {
        arena.scale(*self, k)
    }
}

impl Linear for Vector {
    fn plus(&self, arena: &mut Arena, other: &Vector) -> Vector {
        crate::vector::add(arena, self, other)
    }

    fn scaled(&self, arena: &mut Arena, k: f64) -> Vector {
        self.map(|c| arena.scale(c, k))
    }
}

impl<A: Linear, B: Linear> Linear for (A, B) {
    fn plus(&self, arena: &mut Arena, other: &(A, B)) -> (A, B) {
        (self.0.plus(arena, &other.0), self.1.plus(arena, &other.1))
    }

    fn scaled(&self, arena: &mut Arena, k: f64) -> (A, B) {
        (self.0.scaled(arena, k), self.1.scaled(arena, k))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::expr::Symbol;

    #[test]
    fn a_helical_joint_is_the_turning_part_plus_pitch_times_the_sliding_part() {
        let mut arena = Arena::new();
        let (n, f) = (
            arena.symbol(Symbol::Coordinate(0)),
            arena.symbol(Symbol::Coordinate(1)),
        );
        let helical = JointKind::Helical { pitch: 0.25 };
        let force = helical.along(&mut arena, |_| n, |_| f);
        let leaf = |s| if s == Symbol::Coordinate(0) { 2.0 } else { 8.0 };
        let value = |arena: &Arena, id| arena.eval(id, &leaf);
        assert_eq!(value(&arena, force), 2.0 + 0.25 * 8.0);
        assert_eq!(JointKind::Revolute.along(&mut arena, |_| n, |_| f), n);
        assert_eq!(JointKind::Prismatic.along(&mut arena, |_| n, |_| f), f);
    }

    #[test]
    fn kinds_are_read_by_name_with_the_pitch_only_a_helical_joint_takes() {
        let helical = JointKind::from_name("helical", Some(0.01));
        assert_eq!(helical, Some(Ok(JointKind::Helical { pitch: 0.01 })));
        assert_eq!(
            JointKind::from_name("helical", None),
            Some(Err(PitchError::Missing))
        );
        assert_eq!(
            JointKind::from_name("revolute", Some(0.01)),
            Some(Err(PitchError::NotHelical))
        );
        assert_eq!(JointKind::from_name("screw", None), None);
        for kind in [JointKind::Revolute, JointKind::Prismatic] {
            assert_eq!(JointKind::from_name(kind.name(), None), Some(Ok(kind)));
        }
    }
}
