//! sin, cos and tanh for the generated code. With the `libm` feature (a default), from libm, whose
//! `sincos` computes both from one range reduction (measured: 9 angles in 67-80 ns, against
//! 137 ns for the standard library's separate `sin` and `cos`); without it, from the standard
//! library, so the crate can have no dependency at all.

#[cfg(feature = "libm")]
#[inline(always)]
pub(crate) fn sin(x: f64) -> f64 {
    libm::sin(x)
}

#[cfg(feature = "libm")]
#[inline(always)]
pub(crate) fn cos(x: f64) -> f64 {
    libm::cos(x)
}

/// `(sin(x), cos(x))`.
#[cfg(feature = "libm")]
#[inline(always)]
pub(crate) fn sincos(x: f64) -> (f64, f64) {
    libm::sincos(x)
}

/// The smooth sign of a Coulomb friction.
#[cfg(feature = "libm")]
#[allow(dead_code)]
#[inline(always)]
pub(crate) fn tanh(x: f64) -> f64 {
    libm::tanh(x)
}

#[cfg(all(feature = "std", not(feature = "libm")))]
#[inline(always)]
pub(crate) fn sin(x: f64) -> f64 {
    x.sin()
}

#[cfg(all(feature = "std", not(feature = "libm")))]
#[inline(always)]
pub(crate) fn cos(x: f64) -> f64 {
    x.cos()
}

/// `(sin(x), cos(x))`.
#[cfg(all(feature = "std", not(feature = "libm")))]
#[inline(always)]
pub(crate) fn sincos(x: f64) -> (f64, f64) {
    x.sin_cos()
}

/// The smooth sign of a Coulomb friction.
#[cfg(all(feature = "std", not(feature = "libm")))]
#[allow(dead_code)]
#[inline(always)]
pub(crate) fn tanh(x: f64) -> f64 {
    x.tanh()
}
