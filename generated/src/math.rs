//! sin, cos, tanh and fused multiply-adds for the generated code. With the `libm` feature (a default), from libm, whose
//! `sincos` computes both from one range reduction (measured: 9 angles in 67-80 ns, against
//! 137 ns for the standard library's separate `sin` and `cos`); without it, from the standard
//! library, so the crate can have no dependency at all.
//!
//! Written by hand: in this crate only `src/models/` is generated.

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

/// `a * b + c`. One fused multiply-add instruction, rounded once, where the target has one
/// (x86-64 built with the `fma` feature, as `-C target-cpu=native` on any recent CPU, and
/// AArch64), through the standard library; a multiplication and an addition elsewhere, and
/// without `std` (the software `fma` of libm would be far slower than both).
#[inline(always)]
#[allow(dead_code)]
pub(crate) fn mul_add(a: f64, b: f64, c: f64) -> f64 {
    #[cfg(all(feature = "std", any(target_feature = "fma", target_arch = "aarch64")))]
    {
        a.mul_add(b, c)
    }
    #[cfg(not(all(feature = "std", any(target_feature = "fma", target_arch = "aarch64"))))]
    {
        a * b + c
    }
}
