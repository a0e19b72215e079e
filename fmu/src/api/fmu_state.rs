//! fmi2GetFMUstate to fmi2DeSerializeFMUstate: the shared FMU-state functions with FMI 2.0's
//! pointer types.

use super::Fmi2;
use crate::core::fmu_state as shared;
use crate::ffi::*;
use crate::state_machine::Function;
use crate::FmuModel;

/// # Safety
/// `state` must be NULL or a valid pointer to an `fmi2FMUstate` slot.
pub unsafe fn get_fmu_state<M: FmuModel>(component: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    // SAFETY: the caller's contract.
    unsafe { shared::get_fmu_state::<M, Fmi2>(component, Function::GetFMUstate, state) }.into()
}

/// # Safety
/// `component` must be a live instance.
pub unsafe fn set_fmu_state<M: FmuModel>(component: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    // SAFETY: the caller's contract.
    unsafe { shared::set_fmu_state::<M, Fmi2>(component, Function::SetFMUstate, state) }.into()
}

/// # Safety
/// `state` must be NULL or a valid pointer to an `fmi2FMUstate` slot.
pub unsafe fn free_fmu_state<M: FmuModel>(component: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    // SAFETY: the caller's contract.
    unsafe { shared::free_fmu_state::<M, Fmi2>(component, Function::FreeFMUstate, state) }.into()
}

/// # Safety
/// `size` must be NULL or a valid pointer.
pub unsafe fn serialized_fmu_state_size<M: FmuModel>(
    component: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    // SAFETY: the caller's contract.
    unsafe { shared::serialized_fmu_state_size::<M, Fmi2>(component, Function::SerializedFMUstateSize, state, size) }
        .into()
}

/// # Safety
/// `bytes` must hold `size` writable bytes.
pub unsafe fn serialize_fmu_state<M: FmuModel>(
    component: fmi2Component,
    state: fmi2FMUstate,
    bytes: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    // SAFETY: the caller's contract; fmi2Byte is a char, read as a byte.
    unsafe { shared::serialize_fmu_state::<M, Fmi2>(component, Function::SerializeFMUstate, state, bytes.cast(), size) }
        .into()
}

/// # Safety
/// `bytes` must hold `size` readable bytes, `state` be NULL or a valid pointer.
pub unsafe fn deserialize_fmu_state<M: FmuModel>(
    component: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    // SAFETY: the caller's contract; fmi2Byte is a char, read as a byte.
    unsafe {
        shared::deserialize_fmu_state::<M, Fmi2>(component, Function::DeSerializeFMUstate, bytes.cast(), size, state)
    }
    .into()
}
