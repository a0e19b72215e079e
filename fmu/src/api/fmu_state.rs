//! FMU states (FMI 2.0 section 2.1.8): copies of an instance, handed out as opaque
//! pointers that only this instance accepts back, and their serialized form.

use std::ptr;

use super::{checked_outputs, refused, slice, slice_mut, time_tolerance, with_instance, Failure, Instance};
use crate::ffi::*;
use crate::logger::Logger;
use crate::snapshot::{self, Snapshot, StoredState};
use crate::state_machine::{Function, State};
use crate::FmuModel;

/// The states fmi2GetFMUstate can capture in this FMU: those the standard allows it in,
/// less the ones synchronous stepping never enters (StepInProgress, StepFailed,
/// StepCanceled) and Fatal, which allows nothing.
const CAPTURED: [State; 5] =
    [State::Instantiated, State::InitializationMode, State::StepComplete, State::Terminated, State::Error];

impl<M: FmuModel> Instance<M> {
    /// A snapshot decoded from a serialized FMU state, checked against what this FMU
    /// itself could have captured, field by field (the bytes are untrusted: a buffer whose
    /// checksum was recomputed after an edit passes the checksum). Outputs are recomputed
    /// from the restored model where the FMU keeps them in step with it, not restored.
    fn restorable(&self, mut snapshot: Snapshot<M>) -> Result<Snapshot<M>, String> {
        let state = snapshot.state;
        if !CAPTURED.contains(&state) {
            return Err(format!(
                "it is in state {state:?}, which fmi2GetFMUstate of this FMU never captures (only {CAPTURED:?})"
            ));
        }
        snapshot.values.check_restored(&self.description.info).map_err(|e| format!("its value store: {e}"))?;
        let (time, start) = (snapshot.time, snapshot.start_time);
        if !start.is_finite() {
            return Err(format!("its start time {start} is not a finite number"));
        }
        if !time.is_finite() {
            return Err(format!("its time {time} is not a finite number"));
        }
        if let Some(stop) = snapshot.stop_time {
            if !(stop.is_finite() && stop >= start) {
                return Err(format!("its stop time {stop} is not a finite number >= its start time {start}"));
            }
            if time > stop + time_tolerance(stop) {
                return Err(format!("its time {time} is after its stop time {stop}"));
            }
        }
        let initialized = matches!(state, State::StepComplete | State::Terminated);
        let before_initialization = matches!(state, State::Instantiated | State::InitializationMode);
        match &snapshot.model {
            None if initialized => return Err(format!("it has no model, but state {state:?} follows initialization")),
            Some(_) if before_initialization => {
                return Err(format!("it has a model, but state {state:?} comes before initialization"))
            }
            None if time != start => return Err(format!("its time {time} differs from its start time {start}")),
            Some(_) if time < start => return Err(format!("its time {time} is before its start time {start}")),
            _ => {}
        }
        if let Some(model) = &snapshot.model {
            model.check_restored(time).map_err(|e| format!("its model: {e}"))?;
            if initialized {
                let outputs = checked_outputs(model).map_err(|e| format!("its model gives output {e}"))?;
                Instance::<M>::write_outputs(&mut snapshot.values, &outputs);
            }
        }
        // In initialization mode the outputs are computed from the parameters when read.
        snapshot.outputs_fresh = false;
        Ok(snapshot)
    }
}

/// # Safety
/// `state` must be NULL or a valid pointer to an `fmi2FMUstate` slot.
pub unsafe fn get_fmu_state<M: FmuModel>(component: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    let body = |inst: &mut Instance<M>, _: &Logger| {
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
    let body = |inst: &mut Instance<M>, _: &Logger| {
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
    let body = |inst: &mut Instance<M>, _: &Logger| {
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
    let body = |inst: &mut Instance<M>, _: &Logger| {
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
    let body = |inst: &mut Instance<M>, _: &Logger| {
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
    let body = |inst: &mut Instance<M>, _: &Logger| {
        if state.is_null() {
            return refused("FMUstate pointer is NULL");
        }
        // SAFETY: `bytes` holds `size` readable bytes (the caller's contract).
        let buffer = unsafe { slice(bytes.cast::<u8>(), size, "serializedState")? };
        let snapshot: Snapshot<M> = snapshot::deserialize(buffer, &inst.description.guid).map_err(Failure::Refused)?;
        let snapshot =
            inst.restorable(snapshot).map_err(|e| Failure::Refused(format!("serialized FMU state refused: {e}")))?;
        // SAFETY: `state` is a valid slot (checked for NULL above, the caller's contract).
        unsafe { inst.store(state, snapshot) };
        Ok(fmi2Status::fmi2OK)
    };
    // SAFETY: `component` is NULL or an instance of this FMU (the caller's contract).
    unsafe { with_instance::<M>(component, Function::DeSerializeFMUstate, body) }
}
