//! fmi3Get{Type}, fmi3Set{Type} and the FMU-state functions: argument decoding for the
//! shared, checked access to the value store. Float64, Int32 and Boolean are FMI 2.0's
//! Real, Integer and Boolean; this FMU has no variables of the other FMI 3.0 types, whose
//! functions accept an empty call and refuse any value reference.

use model_description::{Value, ValueType};

use super::ffi::*;
use super::{Fmi3, Function};
use crate::core::{access, fmu_state as shared};
use crate::FmuModel;

macro_rules! getter {
    ($name:ident, $c_type:ty, $value_type:expr, $function:expr, $read:expr) => {
        /// # Safety
        /// `vr` must hold `n_vr` elements and `values` `n_values` (either NULL when empty).
        #[inline]
        pub unsafe fn $name<M: FmuModel>(
            instance: fmi3Instance,
            vr: *const fmi3ValueReference,
            n_vr: usize,
            values: *mut $c_type,
            n_values: usize,
        ) -> fmi3Status {
            // SAFETY: the caller's contract (the lengths are checked to be equal first).
            unsafe {
                access::get::<M, Fmi3, $c_type>(
                    instance,
                    $function,
                    vr,
                    n_vr,
                    values,
                    Some(n_values),
                    $value_type,
                    $read,
                )
            }
            .into()
        }
    };
}

macro_rules! setter {
    ($name:ident, $c_type:ty, $value_type:expr, $function:expr, $wrap:expr) => {
        /// # Safety
        /// `vr` must hold `n_vr` elements and `values` `n_values` (either NULL when empty).
        #[inline]
        pub unsafe fn $name<M: FmuModel>(
            instance: fmi3Instance,
            vr: *const fmi3ValueReference,
            n_vr: usize,
            values: *const $c_type,
            n_values: usize,
        ) -> fmi3Status {
            // SAFETY: the caller's contract (the lengths are checked to be equal first).
            unsafe {
                access::set::<M, Fmi3, $c_type>(
                    instance,
                    $function,
                    vr,
                    n_vr,
                    values,
                    Some(n_values),
                    $value_type,
                    $wrap,
                )
            }
            .into()
        }
    };
}

getter!(get_float64, fmi3Float64, ValueType::Real, Function::GetFloat64, |i, r| i.real(r));
getter!(get_int32, fmi3Int32, ValueType::Integer, Function::GetInt32, |i, r| i.integer(r));
getter!(get_boolean, fmi3Boolean, ValueType::Boolean, Function::GetBoolean, |i, r| i.boolean(r) as fmi3Boolean);
setter!(set_float64, fmi3Float64, ValueType::Real, Function::SetFloat64, Value::Real);
setter!(set_int32, fmi3Int32, ValueType::Integer, Function::SetInt32, Value::Integer);
setter!(set_boolean, fmi3Boolean, ValueType::Boolean, Function::SetBoolean, |b: fmi3Boolean| Value::Boolean(
    b != fmi3False
));

/// # Safety
/// `vr` must hold `n_vr` elements and `values` `n_values` (either NULL when empty).
pub unsafe fn get_string<M: FmuModel>(
    instance: fmi3Instance,
    vr: *const fmi3ValueReference,
    n_vr: usize,
    values: *mut fmi3String,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: the caller's contract.
    unsafe { access::get_strings::<M, Fmi3>(instance, Function::GetString, vr, n_vr, values, Some(n_values)) }.into()
}

/// # Safety
/// `vr` must hold `n_vr` elements and `values` `n_values` valid strings or NULLs.
pub unsafe fn set_string<M: FmuModel>(
    instance: fmi3Instance,
    vr: *const fmi3ValueReference,
    n_vr: usize,
    values: *const fmi3String,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: the caller's contract.
    unsafe { access::set_strings::<M, Fmi3>(instance, Function::SetString, vr, n_vr, values, Some(n_values)) }.into()
}

/// The getters and setters of the types this FMU has no variable of.
macro_rules! no_variables {
    ($($name:ident $c_type:ty, $function:ident, $type_name:literal;)*) => {
        $(
            /// # Safety
            /// `vr` must hold `n_vr` elements (NULL when empty).
            pub unsafe fn $name<M: FmuModel>(
                instance: fmi3Instance,
                vr: *const fmi3ValueReference,
                n_vr: usize,
                _values: $c_type,
                n_values: usize,
            ) -> fmi3Status {
                // SAFETY: the caller's contract.
                unsafe {
                    access::no_variable_of_type::<M, Fmi3>(instance, Function::$function, vr, n_vr, Some(n_values), $type_name)
                }
                .into()
            }
        )*
    };
}

no_variables! {
    get_float32 *mut fmi3Float32, GetFloat32, "Float32";
    get_int8 *mut fmi3Int8, GetInt8, "Int8";
    get_uint8 *mut fmi3UInt8, GetUInt8, "UInt8";
    get_int16 *mut fmi3Int16, GetInt16, "Int16";
    get_uint16 *mut fmi3UInt16, GetUInt16, "UInt16";
    get_uint32 *mut fmi3UInt32, GetUInt32, "UInt32";
    get_int64 *mut fmi3Int64, GetInt64, "Int64";
    get_uint64 *mut fmi3UInt64, GetUInt64, "UInt64";
    set_float32 *const fmi3Float32, SetFloat32, "Float32";
    set_int8 *const fmi3Int8, SetInt8, "Int8";
    set_uint8 *const fmi3UInt8, SetUInt8, "UInt8";
    set_int16 *const fmi3Int16, SetInt16, "Int16";
    set_uint16 *const fmi3UInt16, SetUInt16, "UInt16";
    set_uint32 *const fmi3UInt32, SetUInt32, "UInt32";
    set_int64 *const fmi3Int64, SetInt64, "Int64";
    set_uint64 *const fmi3UInt64, SetUInt64, "UInt64";
}

/// # Safety
/// `vr` must hold `n_vr` elements (NULL when empty).
pub unsafe fn get_binary<M: FmuModel>(
    instance: fmi3Instance,
    vr: *const fmi3ValueReference,
    n_vr: usize,
    _value_sizes: *mut usize,
    _values: *mut fmi3Binary,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: the caller's contract.
    unsafe { access::no_variable_of_type::<M, Fmi3>(instance, Function::GetBinary, vr, n_vr, Some(n_values), "Binary") }
        .into()
}

/// # Safety
/// `vr` must hold `n_vr` elements (NULL when empty).
pub unsafe fn set_binary<M: FmuModel>(
    instance: fmi3Instance,
    vr: *const fmi3ValueReference,
    n_vr: usize,
    _value_sizes: *const usize,
    _values: *const fmi3Binary,
    n_values: usize,
) -> fmi3Status {
    // SAFETY: the caller's contract.
    unsafe { access::no_variable_of_type::<M, Fmi3>(instance, Function::SetBinary, vr, n_vr, Some(n_values), "Binary") }
        .into()
}

/// # Safety
/// `state` must be NULL or a valid pointer to an `fmi3FMUState` slot.
pub unsafe fn get_fmu_state<M: FmuModel>(instance: fmi3Instance, state: *mut fmi3FMUState) -> fmi3Status {
    // SAFETY: the caller's contract.
    unsafe { shared::get_fmu_state::<M, Fmi3>(instance, Function::GetFMUState, state) }.into()
}

/// # Safety
/// `instance` must be a live instance.
pub unsafe fn set_fmu_state<M: FmuModel>(instance: fmi3Instance, state: fmi3FMUState) -> fmi3Status {
    // SAFETY: the caller's contract.
    unsafe { shared::set_fmu_state::<M, Fmi3>(instance, Function::SetFMUState, state) }.into()
}

/// # Safety
/// `state` must be NULL or a valid pointer to an `fmi3FMUState` slot.
pub unsafe fn free_fmu_state<M: FmuModel>(instance: fmi3Instance, state: *mut fmi3FMUState) -> fmi3Status {
    // SAFETY: the caller's contract.
    unsafe { shared::free_fmu_state::<M, Fmi3>(instance, Function::FreeFMUState, state) }.into()
}

/// # Safety
/// `size` must be NULL or a valid pointer.
pub unsafe fn serialized_fmu_state_size<M: FmuModel>(
    instance: fmi3Instance,
    state: fmi3FMUState,
    size: *mut usize,
) -> fmi3Status {
    // SAFETY: the caller's contract.
    unsafe { shared::serialized_fmu_state_size::<M, Fmi3>(instance, Function::SerializedFMUStateSize, state, size) }
        .into()
}

/// # Safety
/// `bytes` must hold `size` writable bytes.
pub unsafe fn serialize_fmu_state<M: FmuModel>(
    instance: fmi3Instance,
    state: fmi3FMUState,
    bytes: *mut fmi3Byte,
    size: usize,
) -> fmi3Status {
    // SAFETY: the caller's contract.
    unsafe { shared::serialize_fmu_state::<M, Fmi3>(instance, Function::SerializeFMUState, state, bytes, size) }.into()
}

/// # Safety
/// `bytes` must hold `size` readable bytes, `state` be NULL or a valid pointer.
pub unsafe fn deserialize_fmu_state<M: FmuModel>(
    instance: fmi3Instance,
    bytes: *const fmi3Byte,
    size: usize,
    state: *mut fmi3FMUState,
) -> fmi3Status {
    // SAFETY: the caller's contract.
    unsafe { shared::deserialize_fmu_state::<M, Fmi3>(instance, Function::DeserializeFMUState, bytes, size, state) }
        .into()
}
