//! The C arguments of the FMI functions, checked before use: strings (NULL or not UTF-8
//! refused) and arrays (NULL refused unless empty), for both standards' entry points.

use std::ffi::CStr;
use std::os::raw::c_char;

use super::{refused, Failure};

/// Why a C string argument is unusable.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum BadString {
    Null,
    NotUtf8,
}

/// # Safety
/// `s` must be NULL or a NUL-terminated string that stays valid for `'a`.
pub(crate) unsafe fn c_str<'a>(s: *const c_char) -> Result<&'a str, BadString> {
    if s.is_null() {
        Err(BadString::Null)
    } else {
        // SAFETY: the caller's contract.
        unsafe { CStr::from_ptr(s) }.to_str().map_err(|_| BadString::NotUtf8)
    }
}

/// The C string argument `what` (for example `value[2]`), or a refusal that says whether
/// it is NULL or not UTF-8.
///
/// # Safety
/// As [`c_str`].
pub(crate) unsafe fn c_str_argument<'a>(s: *const c_char, what: &str) -> Result<&'a str, Failure> {
    // SAFETY: the caller's contract.
    match unsafe { c_str(s) } {
        Ok(text) => Ok(text),
        Err(BadString::Null) => refused(format!("{what} is NULL")),
        Err(BadString::NotUtf8) => refused(format!("{what} is not valid UTF-8")),
    }
}

/// A C array argument: null is only acceptable when it is empty.
///
/// # Safety
/// `p` must be NULL or point to `n` initialised elements valid for `'a`.
pub(crate) unsafe fn slice<'a, T>(p: *const T, n: usize, what: &str) -> Result<&'a [T], Failure> {
    if n == 0 {
        Ok(&[])
    } else if p.is_null() {
        refused(format!("{what} is NULL but {n} elements were announced"))
    } else {
        // SAFETY: the caller's contract; NULL was refused above.
        Ok(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

/// # Safety
/// `p` must be NULL or point to `n` writable elements valid for `'a`.
pub(crate) unsafe fn slice_mut<'a, T>(p: *mut T, n: usize, what: &str) -> Result<&'a mut [T], Failure> {
    if n == 0 {
        Ok(&mut [])
    } else if p.is_null() {
        refused(format!("{what} is NULL but {n} elements were announced"))
    } else {
        // SAFETY: the caller's contract; NULL was refused above.
        Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}
