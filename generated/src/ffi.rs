//! What every model's C interface (`c_abi = true`, the generated `c_abi.rs`) shares: turning the
//! raw pointers a C caller passes into references, refusing the ones that cannot be read.
//!
//! A generated C function never panics and never allocates: it checks that no output overlaps
//! an input or another output, checks each pointer and that every input number is finite,
//! calls the Rust function, and returns [`OK`], [`OVERLAPPING`], [`INVALID_POINTER`],
//! [`NOT_FINITE`] or (the forward dynamics, at the Euler singularity) [`SINGULAR`].
//!
//! Written by hand: in this crate only `src/models/` is generated.

/// What a C function returns when it has written its outputs.
pub const OK: i32 = 0;

/// What a C function returns when a pointer is null or not aligned for `double`; it wrote
/// nothing.
pub const INVALID_POINTER: i32 = -1;

/// What a C function returns when an output shares memory with an input or another output
/// (`c = qd`): the function would read what it has begun to write. It wrote nothing.
pub const OVERLAPPING: i32 = -2;

/// What a C function returns when an input array holds a number that is NaN or infinite; it
/// wrote nothing.
pub const NOT_FINITE: i32 = -3;

/// What a function that solves with `H` (the forward dynamics) returns within
/// [`SINGULARITY_MARGIN`](crate::SINGULARITY_MARGIN) of the platform's Euler singularity, where
/// `H` loses rank and a solve gives finite garbage; it wrote nothing.
pub const SINGULAR: i32 = -4;

/// The bytes a pointer to a `T` would cover: its address and `T`'s size; none for a null
/// pointer (refused as such) or a type of no size.
pub fn bytes<T>(pointer: *const T) -> (usize, usize) {
    if pointer.is_null() {
        (0, 0)
    } else {
        (pointer.addr(), core::mem::size_of::<T>())
    }
}

/// Whether one of `outputs` (each as [`bytes`] gives it) shares a byte with another output or
/// with one of `inputs`.
pub fn overlapping(inputs: &[(usize, usize)], outputs: &[(usize, usize)]) -> bool {
    let meet = |a: (usize, usize), b: (usize, usize)| {
        a.1 > 0 && b.1 > 0 && a.0 < b.0.saturating_add(b.1) && b.0 < a.0.saturating_add(a.1)
    };
    outputs.iter().enumerate().any(|(i, &output)| {
        inputs.iter().any(|&input| meet(output, input))
            || outputs[i + 1..].iter().any(|&other| meet(output, other))
    })
}

/// An array of doubles of any nesting, as the flat slice of its numbers.
pub trait Doubles {
    /// Every number, row-major.
    fn doubles(&self) -> &[f64];
}

impl<const N: usize> Doubles for [f64; N] {
    fn doubles(&self) -> &[f64] {
        self
    }
}

impl<const N: usize, const M: usize> Doubles for [[f64; N]; M] {
    fn doubles(&self) -> &[f64] {
        self.as_flattened()
    }
}

impl<const N: usize, const M: usize, const L: usize> Doubles for [[[f64; N]; M]; L] {
    fn doubles(&self) -> &[f64] {
        self.as_flattened().as_flattened()
    }
}

/// Whether every number of `inputs` is finite.
pub fn finite(inputs: &[&[f64]]) -> bool {
    inputs.iter().all(|x| x.iter().all(|v| v.is_finite()))
}

/// `pointer` as a reference, or `None` when it is null or misaligned. A pointer to a type of no
/// size (an array of no frames) may be null.
///
/// # Safety
///
/// A pointer that is not null and aligned points to a valid `T` that nothing writes while the
/// reference lives.
pub unsafe fn input<'a, T>(pointer: *const T) -> Option<&'a T> {
    if core::mem::size_of::<T>() == 0 {
        // SAFETY: a dangling, aligned pointer is a valid reference to a zero-sized value.
        return Some(unsafe { core::ptr::NonNull::<T>::dangling().as_ref() });
    }
    if pointer.is_null() || !pointer.is_aligned() {
        return None;
    }
    // SAFETY: not null and aligned; valid and not written meanwhile by the caller's contract.
    Some(unsafe { &*pointer })
}

/// `pointer` as a mutable reference, or `None` when it is null or misaligned. A pointer to a
/// type of no size may be null.
///
/// # Safety
///
/// A pointer that is not null and aligned points to a `T` that nothing else reads or writes
/// while the reference lives (an output overlaps no input and no other output).
pub unsafe fn output<'a, T>(pointer: *mut T) -> Option<&'a mut T> {
    if core::mem::size_of::<T>() == 0 {
        // SAFETY: a dangling, aligned pointer is a valid reference to a zero-sized value.
        return Some(unsafe { core::ptr::NonNull::<T>::dangling().as_mut() });
    }
    if pointer.is_null() || !pointer.is_aligned() {
        return None;
    }
    // SAFETY: not null and aligned; exclusive by the caller's contract.
    Some(unsafe { &mut *pointer })
}

/// The `index`-th name of `names` as a NUL-terminated C string, or null past the end.
pub fn name(names: &[&'static core::ffi::CStr], index: u32) -> *const core::ffi::c_char {
    names
        .get(index as usize)
        .map_or(core::ptr::null(), |n| n.as_ptr())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn null_and_misaligned_pointers_are_refused() {
        let x = [1.0f64, 2.0];
        // SAFETY: each pointer is null, misaligned, or to `x`.
        unsafe {
            assert_eq!(input(x.as_ptr().cast::<[f64; 2]>()), Some(&x));
            assert!(input::<[f64; 2]>(core::ptr::null()).is_none());
            let misaligned = x.as_ptr().cast::<u8>().wrapping_add(1).cast::<[f64; 2]>();
            assert!(input(misaligned).is_none());
            assert!(
                input::<[f64; 0]>(core::ptr::null()).is_some(),
                "no size: no read"
            );
        }
        // Overlaps: an output on an input, two outputs on one another; neighbours do not.
        let (a, b, c) = ((100, 16), (116, 8), (108, 16));
        assert!(!overlapping(&[a], &[b]));
        assert!(overlapping(&[a], &[c]));
        assert!(overlapping(&[], &[b, c]));
        assert!(!overlapping(&[a, c], &[]), "inputs may share memory");
        assert!(
            !overlapping(&[a], &[(0, 0), (108, 0)]),
            "null and empty overlap nothing"
        );
        assert_eq!(bytes(x.as_ptr().cast::<[f64; 2]>()).1, 16);
        assert!(finite(&[[1.0, 2.0].doubles(), [[3.0]].doubles()]));
        assert!(!finite(&[[1.0].doubles(), [[[f64::NAN]]].doubles()]));
        let names = [c"a", c"b"];
        assert!(name(&names, 2).is_null());
        // SAFETY: `name` returns a pointer into the static C string.
        assert_eq!(unsafe { core::ffi::CStr::from_ptr(name(&names, 1)) }, c"b");
    }
}
