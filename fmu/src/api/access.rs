//! fmi2Get* and fmi2Set*: argument decoding for the shared, checked access to the value
//! store.

use model_description::{Value, ValueType};

use super::Fmi2;
use crate::core::access;
use crate::ffi::*;
use crate::state_machine::Function;
use crate::FmuModel;

macro_rules! getter {
    ($name:ident, $c_type:ty, $value_type:expr, $function:expr, $read:expr) => {
        /// # Safety
        /// The arrays must hold `n` elements (or be NULL when `n` is 0).
        pub unsafe fn $name<M: FmuModel>(
            component: fmi2Component,
            vr: *const fmi2ValueReference,
            n: usize,
            value: *mut $c_type,
        ) -> fmi2Status {
            // SAFETY: the caller's contract.
            unsafe { access::get::<M, Fmi2, $c_type>(component, $function, vr, n, value, None, $value_type, $read) }
                .into()
        }
    };
}

getter!(get_real, fmi2Real, ValueType::Real, Function::GetReal, |i, r| i.real(r));
getter!(get_integer, fmi2Integer, ValueType::Integer, Function::GetInteger, |i, r| i.integer(r));
getter!(get_boolean, fmi2Boolean, ValueType::Boolean, Function::GetBoolean, |i, r| if i.boolean(r) {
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
    // SAFETY: the caller's contract.
    unsafe { access::get_strings::<M, Fmi2>(component, Function::GetString, vr, n, value, None) }.into()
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
            // SAFETY: the caller's contract.
            unsafe { access::set::<M, Fmi2, $c_type>(component, $function, vr, n, value, None, $value_type, $wrap) }
                .into()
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
    // SAFETY: the caller's contract.
    unsafe { access::set_strings::<M, Fmi2>(component, Function::SetString, vr, n, value, None) }.into()
}
