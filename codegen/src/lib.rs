//! The generator: from a model file of a suspended mobile manipulator to flat Rust functions for
//! its explicit equations of motion `H(q) qdd + C(q, qd) + G(q) = Q` (Eslamy & Moosavian 2011,
//! eq. 33).
//!
//! The data flows one way: [`model`] parses and validates the model file, [`kinematics`] builds
//! frames and velocities as expressions of the symbolic engine [`expr`], [`lagrange`] forms the
//! energies and differentiates them with [`diff`], and [`emit`] writes the Rust source.

pub mod diff;
pub mod expr;
pub mod model;
