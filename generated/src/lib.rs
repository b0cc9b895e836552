//! Explicit equations of motion `H(q) qdd + C(q, qd) + G(q) = Q` (Eslamy & Moosavian 2011,
//! eq. 33) of suspended mobile manipulators, generated from the model files in `models/` by
//! `cargo xtask gen`.
//!
//! Every model is a module of [`models`] with flat, allocation-free functions and a type that
//! implements [`Dynamics`]. Never edit `src/models/`: change the model file or the generator and
//! regenerate.
//!
//! Only `src/models/` is machine-written: each of its files opens with a `@generated` banner
//! (and `.gitattributes` marks the folder generated, so review tools fold it). Everything else
//! in this crate is written by hand and says so in its module documentation: the traits the
//! models implement (`dynamics`, `kinematics`, `linearization`), the C interface's shared glue
//! ([`ffi`]), the value rules ([`values`]), the math functions, and the simulation runtime
//! (`runtime`). They live in one crate with the models because the models implement these
//! traits and call these functions, and a user depends on one crate.
//!
//! ```
//! use generated::models::two_puma::{self, Params, DOF};
//!
//! let p = Params::default();
//! let q = [0.0; DOF];
//! let mut h = [[0.0; DOF]; DOF];
//! two_puma::mass_matrix(&p, &q, &mut h);
//! // The platform's mass plus both arms' links sits on the diagonal of the x coordinate.
//! assert!((h[0][0] - (3000.0 + 2.0 * (80.0 + 50.0 + 50.0))).abs() < 1e-9);
//! ```

#![cfg_attr(not(feature = "std"), no_std)]
#![warn(missing_docs)]

#[cfg(not(any(feature = "std", feature = "libm")))]
compile_error!("enable the feature `std` or `libm`: the generated code needs sin and cos");

mod dynamics;
pub mod ffi;
mod kinematics;
mod linearization;
mod math;
// Generated files are formatted by the generator (prettyplease); rustfmt would make them stale.
#[rustfmt::skip]
pub mod models;
#[cfg(feature = "runtime")]
pub mod runtime;
pub mod values;

pub use dynamics::{
    Contact, Dynamics, ModelVisitor, Parameters, SINGULARITY_MARGIN, generalized_forces,
};
pub use kinematics::Kinematics;
pub use linearization::Linearization;

/// The examples of the workspace README, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../../README.md")]
pub struct ReadmeDoctests;

/// The examples of the manual's task-space page (docs/task-space.md), run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../../docs/task-space.md")]
pub struct TaskSpaceDoctests;

/// The examples of the manual's stability page (docs/stability.md), run as doctests.
#[cfg(all(doctest, feature = "runtime"))]
#[doc = include_str!("../../docs/stability.md")]
pub struct StabilityDoctests;

/// The examples of the manual's linearization page (docs/linearization.md), run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../../docs/linearization.md")]
pub struct LinearizationDoctests;
