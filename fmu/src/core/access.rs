//! Getting and setting variables: every value goes through the variable table's type,
//! causality, finiteness and range checks before it lands in the value store. The C entry
//! points of both standards pass their arrays here with how to read and write their C type.

use std::ffi::CString;
use std::os::raw::{c_char, c_void};

use model_description::{Value, ValueType};

use super::{c_str_argument, refused, slice, slice_mut, with_instance, Failure, Instance};
use crate::logger::Logger;
use crate::standard::{Standard, Status};
use crate::FmuModel;

/// FMI 3.0 passes the number of values beside the number of value references; every
/// variable of these FMUs is a scalar, so the two must be equal.
fn check_value_count(n_value_references: usize, n_values: Option<usize>) -> Result<(), Failure> {
    match n_values {
        Some(n) if n != n_value_references => refused(format!(
            "nValues = {n} but {n_value_references} value references were given (every variable of this FMU is a scalar: one value each)"
        )),
        _ => Ok(()),
    }
}

impl<M: FmuModel, S: Standard> Instance<M, S> {
    /// The current value of a Real (Float64) variable: the store's, or the instance's time
    /// for FMI 3.0's independent variable.
    #[inline]
    pub(crate) fn real(&self, vr: u32) -> f64 {
        if S::independent_value_reference(self.description) == Some(vr) {
            self.time
        } else {
            self.values.real(vr)
        }
    }

    pub(crate) fn integer(&self, vr: u32) -> i32 {
        self.values.integer(vr)
    }

    pub(crate) fn boolean(&self, vr: u32) -> bool {
        self.values.boolean(vr)
    }
}

/// fmi2Get{Real,Integer,Boolean}, fmi3Get{Float64,Int32,Boolean} and the FMI 3.0 types
/// this FMU has no variable of: checks every value reference against `expected` (in
/// initialization mode the outputs are computed first), then `read`s each.
///
/// # Safety
/// `vr` must hold `n` elements and `value` `n` writable ones (either may be NULL when `n`
/// is 0); `component` NULL or an instance of this FMU.
#[allow(clippy::too_many_arguments)]
#[inline]
pub(crate) unsafe fn get<M: FmuModel, S: Standard, T>(
    component: *mut c_void,
    function: S::Function,
    vr: *const u32,
    n: usize,
    value: *mut T,
    n_values: Option<usize>,
    expected: ValueType,
    read: impl Fn(&Instance<M, S>, u32) -> T,
) -> Status {
    let body = |inst: &mut Instance<M, S>, logger: &Logger| {
        check_value_count(n, n_values)?;
        // SAFETY: both arrays hold `n` elements (the caller's contract).
        let (vrs, out) = unsafe { (slice(vr, n, "vr")?, slice_mut(value, n, "value")?) };
        inst.get_values(vrs, expected, logger)?;
        for (o, &r) in out.iter_mut().zip(vrs) {
            *o = read(inst, r);
        }
        Ok(Status::Ok)
    };
    // SAFETY: `component` is NULL or an instance of this FMU (the caller's contract).
    unsafe { with_instance::<M, S>(component, function, body) }
}

/// fmi2Set{Real,Integer,Boolean}, fmi3Set{Float64,Int32,Boolean} and the FMI 3.0 types this
/// FMU has no variable of: the whole batch is checked first, so a refused call changes
/// nothing.
///
/// # Safety
/// `vr` and `value` must hold `n` elements (or be NULL when `n` is 0).
#[allow(clippy::too_many_arguments)]
#[inline]
pub(crate) unsafe fn set<M: FmuModel, S: Standard, T: Copy>(
    component: *mut c_void,
    function: S::Function,
    vr: *const u32,
    n: usize,
    value: *const T,
    n_values: Option<usize>,
    expected: ValueType,
    wrap: impl Fn(T) -> Value,
) -> Status {
    let body = |inst: &mut Instance<M, S>, logger: &Logger| {
        check_value_count(n, n_values)?;
        // SAFETY: both arrays hold `n` elements (the caller's contract).
        let (vrs, values) = unsafe { (slice(vr, n, "vr")?, slice(value, n, "value")?) };
        inst.set_values(vrs, |i| wrap(values[i]), expected, logger)
    };
    // SAFETY: `component` is NULL or an instance of this FMU (the caller's contract).
    unsafe { with_instance::<M, S>(component, function, body) }
}

/// fmi2GetString, fmi3GetString: the strings stay valid until the next call on the instance.
///
/// # Safety
/// The arrays must hold `n` elements (or be NULL when `n` is 0).
pub(crate) unsafe fn get_strings<M: FmuModel, S: Standard>(
    component: *mut c_void,
    function: S::Function,
    vr: *const u32,
    n: usize,
    value: *mut *const c_char,
    n_values: Option<usize>,
) -> Status {
    let body = |inst: &mut Instance<M, S>, logger: &Logger| {
        check_value_count(n, n_values)?;
        // SAFETY: both arrays hold `n` elements (the caller's contract).
        let (vrs, out) = unsafe { (slice(vr, n, "vr")?, slice_mut(value, n, "value")?) };
        inst.get_values(vrs, ValueType::String, logger)?;
        inst.returned_strings.clear();
        for &r in vrs {
            let text = inst.values.string(r).replace('\0', "");
            inst.returned_strings.push(CString::new(text).expect("NULs removed"));
        }
        for (o, s) in out.iter_mut().zip(&inst.returned_strings) {
            *o = s.as_ptr();
        }
        Ok(Status::Ok)
    };
    // SAFETY: `component` is NULL or an instance of this FMU (the caller's contract).
    unsafe { with_instance::<M, S>(component, function, body) }
}

/// fmi2SetString, fmi3SetString: the strings are copied.
///
/// # Safety
/// The arrays must hold `n` elements (or be NULL when `n` is 0); strings valid or NULL.
pub(crate) unsafe fn set_strings<M: FmuModel, S: Standard>(
    component: *mut c_void,
    function: S::Function,
    vr: *const u32,
    n: usize,
    value: *const *const c_char,
    n_values: Option<usize>,
) -> Status {
    let body = |inst: &mut Instance<M, S>, logger: &Logger| {
        check_value_count(n, n_values)?;
        // SAFETY: both arrays hold `n` elements (the caller's contract).
        let (vrs, raw) = unsafe { (slice(vr, n, "vr")?, slice(value, n, "value")?) };
        let mut texts = Vec::with_capacity(n);
        for (i, &s) in raw.iter().enumerate() {
            // SAFETY: each string is NULL or valid (the caller's contract).
            texts.push(unsafe { c_str_argument(s, &format!("value[{i}]"))? }.to_string());
        }
        inst.set_values(vrs, |i| Value::String(texts[i].clone()), ValueType::String, logger)
    };
    // SAFETY: `component` is NULL or an instance of this FMU (the caller's contract).
    unsafe { with_instance::<M, S>(component, function, body) }
}

/// A getter or setter of an FMI 3.0 type this FMU has no variable of (Float32, Int8, ...,
/// Binary, Clock): nothing to do for no value references, and every value reference given
/// is refused, naming what it is.
///
/// # Safety
/// `vr` must hold `n` elements (or be NULL when `n` is 0).
pub(crate) unsafe fn no_variable_of_type<M: FmuModel, S: Standard>(
    component: *mut c_void,
    function: S::Function,
    vr: *const u32,
    n: usize,
    n_values: Option<usize>,
    type_name: &'static str,
) -> Status {
    let body = |inst: &mut Instance<M, S>, _: &Logger| {
        check_value_count(n, n_values)?;
        // SAFETY: `vr` holds `n` elements (the caller's contract).
        let vrs = unsafe { slice(vr, n, "vr")? };
        let Some(&first) = vrs.first() else { return Ok(Status::Ok) };
        let description = inst.description;
        let known = description
            .info
            .variables
            .get(first as usize)
            .or((S::independent_value_reference(description) == Some(first)).then_some(&description.time));
        match known {
            Some(v) => refused(format!(
                "value reference {first} is {} of type {}, not {type_name} (this FMU has no {type_name} variables)",
                v.name,
                S::type_name(v.value_type)
            )),
            None => refused(format!("unknown value reference {first} (this FMU has no {type_name} variables)")),
        }
    };
    // SAFETY: `component` is NULL or an instance of this FMU (the caller's contract).
    unsafe { with_instance::<M, S>(component, function, body) }
}
