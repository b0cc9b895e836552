//! The rules a parameter's value obeys, by the kind of value its name says it is (every field
//! of a model's `Params` is named `<body>_mass`, `<corner>_stiffness`, `<joint>_friction`, ...).
//!
//! One source for every reader of values: the generator checks the model file's numbers with
//! it (it includes this file), the simulator a scenario's overrides, and the Python bindings
//! every value set on their `Params`, so that no value the model file refuses (a negative mass,
//! which makes H indefinite) can be given another way.
//!
//! Written by hand: in this crate only `src/models/` is generated.

/// The largest magnitude a value may have, in SI units. Physical values of robots lie far
/// inside it (a platform of 1e6 kg, a spring of 1e9 N/m); products of a few such values stay far
/// from f64's overflow, so the derived equations stay finite.
pub const MAX_MAGNITUDE: f64 = 1e12;

/// The smallest magnitude a non-zero value may have: near it an f64 loses precision
/// (subnormal below 2.2e-308) and its reciprocal overflows.
pub const MIN_MAGNITUDE: f64 = 1e-300;

/// Whether a finite `x` is outside the range every value must lie in: larger in magnitude than
/// [`MAX_MAGNITUDE`], or non-zero and smaller than [`MIN_MAGNITUDE`].
pub fn out_of_range(x: f64) -> bool {
    x.abs() > MAX_MAGNITUDE || (x != 0.0 && x.abs() < MIN_MAGNITUDE)
}

/// What is wrong with `value` for the parameter field `name`; `None` when it is fine. Masses,
/// stiffnesses and free lengths are positive; dampings, frictions, armatures and the diagonal
/// of an inertia matrix are not negative; every value is finite and within range.
pub fn value_problem(name: &str, value: f64) -> Option<&'static str> {
    const POSITIVE: [&str; 3] = ["_mass", "_stiffness", "_free_length"];
    const NOT_NEGATIVE: [&str; 6] = [
        "_damping",
        "_friction",
        "_armature",
        "_inertia_xx",
        "_inertia_yy",
        "_inertia_zz",
    ];
    if !value.is_finite() {
        return Some("must be a finite number");
    }
    if out_of_range(value) {
        return Some("is out of range (0 or a magnitude between 1e-300 and 1e12)");
    }
    if POSITIVE.iter().any(|s| name.ends_with(s)) && value <= 0.0 {
        return Some("must be positive");
    }
    if NOT_NEGATIVE.iter().any(|s| name.ends_with(s)) && value < 0.0 {
        return Some("must not be negative");
    }
    None
}
