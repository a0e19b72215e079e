//! FMU states (FMI 2.0 section 2.1.8, FMI 3.0 section 2.2.6.6): copies of an instance,
//! handed out as opaque pointers that only this instance accepts back, and their
//! serialized form. The six functions are the same in both standards; the C entry points
//! pass their pointers as `void*` and bytes.

use std::os::raw::c_void;
use std::ptr;

use super::{checked_outputs, refused, slice, slice_mut, time_tolerance, with_instance, Failure, Instance};
use crate::logger::Logger;
use crate::snapshot::{self, Snapshot, StoredState};
use crate::standard::{Standard, Status};
use crate::state_machine::State;
use crate::FmuModel;

impl<M: FmuModel, S: Standard> Instance<M, S> {
    /// A snapshot decoded from a serialized FMU state, checked against what this FMU
    /// itself could have captured, field by field (the bytes are untrusted: a buffer whose
    /// checksum was recomputed after an edit passes the checksum). Outputs are recomputed
    /// from the restored model where the FMU keeps them in step with it, not restored.
    fn restorable(&self, mut snapshot: Snapshot<M>) -> Result<Snapshot<M>, String> {
        let state = snapshot.state;
        if !S::CAPTURED.contains(&state) {
            let captured: Vec<&str> = S::CAPTURED.iter().map(|s| S::state_name(*s)).collect();
            return Err(format!(
                "it is in state {}, which this FMU never captures in an FMU state (only {})",
                S::state_name(state),
                captured.join(", ")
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
            None if initialized => {
                return Err(format!("it has no model, but state {} follows initialization", S::state_name(state)))
            }
            Some(_) if before_initialization => {
                return Err(format!("it has a model, but state {} comes before initialization", S::state_name(state)))
            }
            None if time != start => return Err(format!("its time {time} differs from its start time {start}")),
            Some(_) if time < start => return Err(format!("its time {time} is before its start time {start}")),
            _ => {}
        }
        if let Some(model) = &snapshot.model {
            model.check_restored(time).map_err(|e| format!("its model: {e}"))?;
            if initialized {
                let outputs = checked_outputs(model).map_err(|e| format!("its model gives output {e}"))?;
                Self::write_outputs(&mut snapshot.values, &outputs);
            }
        }
        // In initialization mode the outputs are computed from the parameters when read.
        snapshot.outputs_fresh = false;
        Ok(snapshot)
    }
}

/// # Safety
/// `state` must be NULL or a valid pointer to an FMU state slot.
pub(crate) unsafe fn get_fmu_state<M: FmuModel, S: Standard>(
    component: *mut c_void,
    function: S::Function,
    state: *mut *mut c_void,
) -> Status {
    let body = |inst: &mut Instance<M, S>, _: &Logger| {
        if state.is_null() {
            return refused("FMUstate pointer is NULL");
        }
        let snapshot = inst.snapshot();
        // SAFETY: `state` is a valid slot (checked for NULL above, the caller's contract).
        unsafe { inst.store(state, snapshot) };
        Ok(Status::Ok)
    };
    // SAFETY: `component` is NULL or an instance of this FMU (the caller's contract).
    unsafe { with_instance::<M, S>(component, function, body) }
}

/// # Safety
/// `component` must be a live instance.
pub(crate) unsafe fn set_fmu_state<M: FmuModel, S: Standard>(
    component: *mut c_void,
    function: S::Function,
    state: *mut c_void,
) -> Status {
    let body = |inst: &mut Instance<M, S>, _: &Logger| {
        // SAFETY: the only reference to the state while it is restored.
        let stored = unsafe { inst.stored(state)? };
        inst.restore(&stored.snapshot);
        Ok(Status::Ok)
    };
    // SAFETY: the caller's contract.
    unsafe { with_instance::<M, S>(component, function, body) }
}

/// Frees the state in `*state` and sets `*state` to NULL (FMI 3.0 requires it, FMI 2.0
/// leaves it open).
///
/// # Safety
/// `state` must be NULL or a valid pointer to an FMU state slot.
pub(crate) unsafe fn free_fmu_state<M: FmuModel, S: Standard>(
    component: *mut c_void,
    function: S::Function,
    state: *mut *mut c_void,
) -> Status {
    let body = |inst: &mut Instance<M, S>, _: &Logger| {
        // SAFETY: `state` is NULL or a valid slot (the caller's contract).
        let Some(slot) = (unsafe { state.as_mut() }) else { return Ok(Status::Ok) };
        if slot.is_null() {
            return Ok(Status::Ok);
        }
        if !inst.owns(*slot) {
            return refused("the FMUstate was not created by this instance (or was freed already)");
        }
        let p = *slot as *mut StoredState<M>;
        inst.stored_states.retain(|&s| s != p);
        // SAFETY: `owns` found `p` among this instance's live boxes; it is no longer listed.
        drop(unsafe { Box::from_raw(p) });
        *slot = ptr::null_mut();
        Ok(Status::Ok)
    };
    // SAFETY: `component` is NULL or an instance of this FMU (the caller's contract).
    unsafe { with_instance::<M, S>(component, function, body) }
}

/// # Safety
/// `size` must be NULL or a valid pointer.
pub(crate) unsafe fn serialized_fmu_state_size<M: FmuModel, S: Standard>(
    component: *mut c_void,
    function: S::Function,
    state: *mut c_void,
    size: *mut usize,
) -> Status {
    let body = |inst: &mut Instance<M, S>, _: &Logger| {
        // SAFETY: NULL or valid (the caller's contract).
        let Some(size) = (unsafe { size.as_mut() }) else { return refused("size pointer is NULL") };
        // SAFETY: the only reference to the state during this call.
        let stored = unsafe { inst.stored(state)? };
        let bytes = snapshot::serialize(&stored.snapshot, S::token(inst.description)).map_err(Failure::Refused)?;
        *size = bytes.len();
        stored.serialized = Some(bytes);
        Ok(Status::Ok)
    };
    // SAFETY: `component` is NULL or an instance of this FMU (the caller's contract).
    unsafe { with_instance::<M, S>(component, function, body) }
}

/// # Safety
/// `bytes` must hold `size` writable bytes.
pub(crate) unsafe fn serialize_fmu_state<M: FmuModel, S: Standard>(
    component: *mut c_void,
    function: S::Function,
    state: *mut c_void,
    bytes: *mut u8,
    size: usize,
) -> Status {
    let body = |inst: &mut Instance<M, S>, _: &Logger| {
        // SAFETY: the only reference to the state during this call.
        let stored = unsafe { inst.stored(state)? };
        let serialized = match stored.serialized.take() {
            Some(b) => b,
            None => snapshot::serialize(&stored.snapshot, S::token(inst.description)).map_err(Failure::Refused)?,
        };
        if size < serialized.len() {
            let needed = serialized.len();
            stored.serialized = Some(serialized);
            return refused(format!("buffer of {size} bytes is too small, {needed} needed (SerializedFMUstateSize)"));
        }
        // SAFETY: `bytes` holds `size` >= serialized.len() writable bytes (the caller's
        // contract); NULL is refused unless nothing is to be written.
        let out = unsafe { slice_mut(bytes, serialized.len(), "serializedState")? };
        out.copy_from_slice(&serialized);
        stored.serialized = Some(serialized);
        Ok(Status::Ok)
    };
    // SAFETY: `component` is NULL or an instance of this FMU (the caller's contract).
    unsafe { with_instance::<M, S>(component, function, body) }
}

/// # Safety
/// `bytes` must hold `size` readable bytes, `state` be NULL or a valid pointer.
pub(crate) unsafe fn deserialize_fmu_state<M: FmuModel, S: Standard>(
    component: *mut c_void,
    function: S::Function,
    bytes: *const u8,
    size: usize,
    state: *mut *mut c_void,
) -> Status {
    let body = |inst: &mut Instance<M, S>, _: &Logger| {
        if state.is_null() {
            return refused("FMUstate pointer is NULL");
        }
        // SAFETY: `bytes` holds `size` readable bytes (the caller's contract).
        let buffer = unsafe { slice(bytes, size, "serializedState")? };
        let snapshot: Snapshot<M> =
            snapshot::deserialize(buffer, S::token(inst.description)).map_err(Failure::Refused)?;
        let snapshot =
            inst.restorable(snapshot).map_err(|e| Failure::Refused(format!("serialized FMU state refused: {e}")))?;
        // SAFETY: `state` is a valid slot (checked for NULL above, the caller's contract).
        unsafe { inst.store(state, snapshot) };
        Ok(Status::Ok)
    };
    // SAFETY: `component` is NULL or an instance of this FMU (the caller's contract).
    unsafe { with_instance::<M, S>(component, function, body) }
}
