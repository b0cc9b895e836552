//! What every model's C interface (`c_abi = true`, the generated `c_abi.rs`) shares: turning the
//! raw pointers a C caller passes into references, refusing the ones that cannot be read.
//!
//! A generated C function never panics and never allocates: it checks each pointer, calls the
//! Rust function, and returns [`OK`] or [`INVALID_POINTER`].

/// What a C function returns when it has written its outputs.
pub const OK: i32 = 0;

/// What a C function returns when a pointer is null or not aligned for `double`; it wrote
/// nothing.
pub const INVALID_POINTER: i32 = -1;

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
        let names = [c"a", c"b"];
        assert!(name(&names, 2).is_null());
        // SAFETY: `name` returns a pointer into the static C string.
        assert_eq!(unsafe { core::ffi::CStr::from_ptr(name(&names, 1)) }, c"b");
    }
}
