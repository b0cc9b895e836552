//! sin and cos for the generated code, from libm (pure Rust, `no_std`): its `sincos` computes
//! both from one range reduction, which the generated code uses for every angle that needs
//! both (measured: 9 angles in 67-80 ns, against 137 ns for the standard library's separate
//! `sin` and `cos`).

#[inline(always)]
pub(crate) fn sin(x: f64) -> f64 {
    libm::sin(x)
}

#[inline(always)]
pub(crate) fn cos(x: f64) -> f64 {
    libm::cos(x)
}

/// `(sin(x), cos(x))`.
#[inline(always)]
pub(crate) fn sincos(x: f64) -> (f64, f64) {
    libm::sincos(x)
}
