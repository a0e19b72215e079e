//! FMU states (FMI 2.0 section 2.1.8): copies of an instance, handed out as opaque
//! pointers that only this instance accepts back, and their serialized form.

use std::ptr;

use super::{refused, slice, slice_mut, with_instance, Failure, Instance};
use crate::ffi::*;
use crate::snapshot::{self, Snapshot, StoredState};
use crate::state_machine::Function;
use crate::FmuModel;

/// # Safety
/// `state` must be NULL or a valid pointer to an `fmi2FMUstate` slot.
pub unsafe fn get_fmu_state<M: FmuModel>(component: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    let body = |inst: &mut Instance<M>| {
        if state.is_null() {
            return refused("FMUstate pointer is NULL");
        }
        let snapshot = inst.snapshot();
        // SAFETY: `state` is a valid slot (checked for NULL above, the caller's contract).
        unsafe { inst.store(state, snapshot) };
        Ok(fmi2Status::fmi2OK)
    };
    // SAFETY: `component` is NULL or an instance of this FMU (the caller's contract).
    unsafe { with_instance::<M>(component, Function::GetFMUstate, body) }
}

/// # Safety
/// `component` must be a live instance.
pub unsafe fn set_fmu_state<M: FmuModel>(component: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    let body = |inst: &mut Instance<M>| {
        // SAFETY: the only reference to the state while it is restored.
        let stored = unsafe { inst.stored(state)? };
        inst.restore(&stored.snapshot);
        Ok(fmi2Status::fmi2OK)
    };
    // SAFETY: the caller's contract.
    unsafe { with_instance::<M>(component, Function::SetFMUstate, body) }
}

/// # Safety
/// `state` must be NULL or a valid pointer to an `fmi2FMUstate` slot.
pub unsafe fn free_fmu_state<M: FmuModel>(component: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    let body = |inst: &mut Instance<M>| {
        // SAFETY: `state` is NULL or a valid slot (the caller's contract).
        let Some(slot) = (unsafe { state.as_mut() }) else { return Ok(fmi2Status::fmi2OK) };
        if slot.is_null() {
            return Ok(fmi2Status::fmi2OK);
        }
        if !inst.owns(*slot) {
            return refused("the FMUstate was not created by this instance (or was freed already)");
        }
        let p = *slot as *mut StoredState<M>;
        inst.stored_states.retain(|&s| s != p);
        // SAFETY: `owns` found `p` among this instance's live boxes; it is no longer listed.
        drop(unsafe { Box::from_raw(p) });
        *slot = ptr::null_mut();
        Ok(fmi2Status::fmi2OK)
    };
    // SAFETY: `component` is NULL or an instance of this FMU (the caller's contract).
    unsafe { with_instance::<M>(component, Function::FreeFMUstate, body) }
}

/// # Safety
/// `size` must be NULL or a valid pointer.
pub unsafe fn serialized_fmu_state_size<M: FmuModel>(
    component: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    let body = |inst: &mut Instance<M>| {
        // SAFETY: NULL or valid (the caller's contract).
        let Some(size) = (unsafe { size.as_mut() }) else { return refused("size pointer is NULL") };
        // SAFETY: the only reference to the state during this call.
        let stored = unsafe { inst.stored(state)? };
        let bytes = snapshot::serialize(&stored.snapshot, &inst.description.guid).map_err(Failure::Refused)?;
        *size = bytes.len();
        stored.serialized = Some(bytes);
        Ok(fmi2Status::fmi2OK)
    };
    // SAFETY: `component` is NULL or an instance of this FMU (the caller's contract).
    unsafe { with_instance::<M>(component, Function::SerializedFMUstateSize, body) }
}

/// # Safety
/// `bytes` must hold `size` writable bytes.
pub unsafe fn serialize_fmu_state<M: FmuModel>(
    component: fmi2Component,
    state: fmi2FMUstate,
    bytes: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    let body = |inst: &mut Instance<M>| {
        // SAFETY: the only reference to the state during this call.
        let stored = unsafe { inst.stored(state)? };
        let serialized = match stored.serialized.take() {
            Some(b) => b,
            None => snapshot::serialize(&stored.snapshot, &inst.description.guid).map_err(Failure::Refused)?,
        };
        if size < serialized.len() {
            let needed = serialized.len();
            stored.serialized = Some(serialized);
            return refused(format!(
                "buffer of {size} bytes is too small, {needed} needed (fmi2SerializedFMUstateSize)"
            ));
        }
        // SAFETY: `bytes` holds `size` >= serialized.len() writable bytes (the caller's
        // contract); NULL is refused unless nothing is to be written.
        let out = unsafe { slice_mut(bytes.cast::<u8>(), serialized.len(), "serializedState")? };
        out.copy_from_slice(&serialized);
        stored.serialized = Some(serialized);
        Ok(fmi2Status::fmi2OK)
    };
    // SAFETY: `component` is NULL or an instance of this FMU (the caller's contract).
    unsafe { with_instance::<M>(component, Function::SerializeFMUstate, body) }
}

/// # Safety
/// `bytes` must hold `size` readable bytes, `state` be NULL or a valid pointer.
pub unsafe fn deserialize_fmu_state<M: FmuModel>(
    component: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    let body = |inst: &mut Instance<M>| {
        if state.is_null() {
            return refused("FMUstate pointer is NULL");
        }
        // SAFETY: `bytes` holds `size` readable bytes (the caller's contract).
        let buffer = unsafe { slice(bytes.cast::<u8>(), size, "serializedState")? };
        let snapshot: Snapshot<M> = snapshot::deserialize(buffer, &inst.description.guid).map_err(Failure::Refused)?;
        if snapshot.values.len() != inst.values.len() {
            return refused("serialized FMU state does not match this FMU's variable table");
        }
        // SAFETY: `state` is a valid slot (checked for NULL above, the caller's contract).
        unsafe { inst.store(state, snapshot) };
        Ok(fmi2Status::fmi2OK)
    };
    // SAFETY: `component` is NULL or an instance of this FMU (the caller's contract).
    unsafe { with_instance::<M>(component, Function::DeSerializeFMUstate, body) }
}
