//! fmi2Get* and fmi2Set*: every value goes through the variable table's type, causality,
//! finiteness and range checks before it lands in the value store.

use std::ffi::CString;

use model_description::{Value, ValueType};

use super::{c_str_argument, slice, slice_mut, with_instance, Instance};
use crate::ffi::*;
use crate::logger::Logger;
use crate::state_machine::Function;
use crate::values::Values;
use crate::FmuModel;

macro_rules! getter {
    ($name:ident, $c_type:ty, $value_type:expr, $function:expr, $extract:expr) => {
        /// # Safety
        /// The arrays must hold `n` elements (or be NULL when `n` is 0).
        pub unsafe fn $name<M: FmuModel>(
            component: fmi2Component,
            vr: *const fmi2ValueReference,
            n: usize,
            value: *mut $c_type,
        ) -> fmi2Status {
            let body = |inst: &mut Instance<M>, logger: &Logger| {
                // SAFETY: both arrays hold `n` elements (the caller's contract).
                let (vrs, out) = unsafe { (slice(vr, n, "vr")?, slice_mut(value, n, "value")?) };
                inst.get_values(vrs, $value_type, logger)?;
                for (o, &r) in out.iter_mut().zip(vrs) {
                    *o = $extract(&inst.values, r);
                }
                Ok(fmi2Status::fmi2OK)
            };
            // SAFETY: `component` is NULL or an instance of this FMU (the caller's contract).
            unsafe { with_instance::<M>(component, $function, body) }
        }
    };
}

getter!(get_real, fmi2Real, ValueType::Real, Function::GetReal, |v: &Values, r| v.real(r));
getter!(get_integer, fmi2Integer, ValueType::Integer, Function::GetInteger, |v: &Values, r| v.integer(r));
getter!(get_boolean, fmi2Boolean, ValueType::Boolean, Function::GetBoolean, |v: &Values, r| if v.boolean(r) {
    fmi2True
} else {
    fmi2False
});

/// # Safety
/// The arrays must hold `n` elements (or be NULL when `n` is 0).
pub unsafe fn get_string<M: FmuModel>(
    component: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    let body = |inst: &mut Instance<M>, logger: &Logger| {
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
        Ok(fmi2Status::fmi2OK)
    };
    // SAFETY: `component` is NULL or an instance of this FMU (the caller's contract).
    unsafe { with_instance::<M>(component, Function::GetString, body) }
}

macro_rules! setter {
    ($name:ident, $c_type:ty, $value_type:expr, $function:expr, $wrap:expr) => {
        /// # Safety
        /// The arrays must hold `n` elements (or be NULL when `n` is 0).
        pub unsafe fn $name<M: FmuModel>(
            component: fmi2Component,
            vr: *const fmi2ValueReference,
            n: usize,
            value: *const $c_type,
        ) -> fmi2Status {
            let body = |inst: &mut Instance<M>, logger: &Logger| {
                // SAFETY: both arrays hold `n` elements (the caller's contract).
                let (vrs, values) = unsafe { (slice(vr, n, "vr")?, slice(value, n, "value")?) };
                inst.set_values(vrs, |i| $wrap(values[i]), $value_type, logger)
            };
            // SAFETY: `component` is NULL or an instance of this FMU (the caller's contract).
            unsafe { with_instance::<M>(component, $function, body) }
        }
    };
}

setter!(set_real, fmi2Real, ValueType::Real, Function::SetReal, Value::Real);
setter!(set_integer, fmi2Integer, ValueType::Integer, Function::SetInteger, Value::Integer);
setter!(set_boolean, fmi2Boolean, ValueType::Boolean, Function::SetBoolean, |b: fmi2Boolean| Value::Boolean(
    b != fmi2False
));

/// # Safety
/// The arrays must hold `n` elements (or be NULL when `n` is 0); strings valid or NULL.
pub unsafe fn set_string<M: FmuModel>(
    component: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *const fmi2String,
) -> fmi2Status {
    let body = |inst: &mut Instance<M>, logger: &Logger| {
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
    unsafe { with_instance::<M>(component, Function::SetString, body) }
}
