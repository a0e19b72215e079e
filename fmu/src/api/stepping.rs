//! fmi2DoStep, fmi2CancelStep, the status queries, and the derivative functions this FMU
//! declares it does not provide.

use std::os::raw::c_int;

use super::Fmi2;
use crate::core::{refused, stepping, with_instance, CallResult, Failure, Instance};
use crate::ffi::*;
use crate::logger::Logger;
use crate::standard::Status;
use crate::state_machine::Function;
use crate::FmuModel;

/// # Safety
/// `component` must be a live instance.
pub unsafe fn get_directional_derivative<M: FmuModel>(
    component: fmi2Component,
    _unknowns: *const fmi2ValueReference,
    _n_unknowns: usize,
    _knowns: *const fmi2ValueReference,
    _n_knowns: usize,
    _dv_known: *const fmi2Real,
    _dv_unknown: *mut fmi2Real,
) -> fmi2Status {
    let body = |_: &mut Instance<M, Fmi2>, _: &Logger| {
        refused("directional derivatives are not provided (providesDirectionalDerivative=\"false\")")
    };
    // SAFETY: the caller's contract.
    unsafe { with_instance::<M, Fmi2>(component, Function::GetDirectionalDerivative, body) }.into()
}

/// # Safety
/// `component` must be a live instance.
pub unsafe fn set_real_input_derivatives<M: FmuModel>(
    component: fmi2Component,
    _vr: *const fmi2ValueReference,
    _n: usize,
    _order: *const fmi2Integer,
    _value: *const fmi2Real,
) -> fmi2Status {
    let body = |_: &mut Instance<M, Fmi2>, _: &Logger| {
        refused("input derivatives are not used (canInterpolateInputs=\"false\")")
    };
    // SAFETY: the caller's contract.
    unsafe { with_instance::<M, Fmi2>(component, Function::SetRealInputDerivatives, body) }.into()
}

/// # Safety
/// `component` must be a live instance.
pub unsafe fn get_real_output_derivatives<M: FmuModel>(
    component: fmi2Component,
    _vr: *const fmi2ValueReference,
    _n: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> fmi2Status {
    let body = |_: &mut Instance<M, Fmi2>, _: &Logger| {
        refused("output derivatives are not provided (maxOutputDerivativeOrder=\"0\")")
    };
    // SAFETY: the caller's contract.
    unsafe { with_instance::<M, Fmi2>(component, Function::GetRealOutputDerivatives, body) }.into()
}

/// # Safety
/// `component` must be a live instance.
pub unsafe fn do_step<M: FmuModel>(
    component: fmi2Component,
    current_communication_point: fmi2Real,
    communication_step_size: fmi2Real,
    _no_set_fmu_state_prior: fmi2Boolean,
) -> fmi2Status {
    let (t, h) = (current_communication_point, communication_step_size);
    // SAFETY: the caller's contract.
    unsafe { stepping::do_step::<M, Fmi2>(component, Function::DoStep, t, h, |_| {}) }.into()
}

/// # Safety
/// `component` must be a live instance.
pub unsafe fn cancel_step<M: FmuModel>(component: fmi2Component) -> fmi2Status {
    // Allowed only in StepInProgress, which synchronous stepping never enters, so the
    // state-machine check answers every call.
    // SAFETY: the caller's contract.
    unsafe { with_instance::<M, Fmi2>(component, Function::CancelStep, |_, _| Ok(Status::Ok)) }.into()
}

#[allow(non_upper_case_globals)]
fn status_kind_name(kind: c_int) -> String {
    match kind {
        fmi2DoStepStatus => "fmi2DoStepStatus".into(),
        fmi2PendingStatus => "fmi2PendingStatus".into(),
        fmi2LastSuccessfulTime => "fmi2LastSuccessfulTime".into(),
        fmi2Terminated => "fmi2Terminated".into(),
        other => format!("unknown status kind {other}"),
    }
}

fn no_such_status(function: &str, kind: c_int) -> CallResult {
    Err(Failure::Discard(format!(
        "{} is not available through {function}: doStep is synchronous, so only fmi2GetRealStatus(fmi2LastSuccessfulTime) and fmi2GetBooleanStatus(fmi2Terminated) report anything",
        status_kind_name(kind)
    )))
}

/// The one status kind a query function answers, and how it reads the answer.
type StatusAnswer<M, T> = (c_int, fn(&Instance<M, Fmi2>) -> T);

/// A status query: `reports` is the one kind this function answers (if any) and how; every
/// other kind is "not available" (fmi2Discard), as synchronous stepping has nothing pending.
///
/// # Safety
/// `component` must be a live instance, `value` NULL or a valid pointer.
unsafe fn status_query<M: FmuModel, T>(
    component: fmi2Component,
    function: Function,
    kind: c_int,
    value: *mut T,
    reports: Option<StatusAnswer<M, T>>,
) -> fmi2Status {
    let body = |inst: &mut Instance<M, Fmi2>, _: &Logger| match reports {
        Some((reported, answer)) if kind == reported => {
            // SAFETY: NULL or a valid pointer (the caller's contract).
            let Some(value) = (unsafe { value.as_mut() }) else { return refused("value pointer is NULL") };
            *value = answer(inst);
            Ok(Status::Ok)
        }
        _ => no_such_status(function.name(), kind),
    };
    // SAFETY: the caller's contract.
    unsafe { with_instance::<M, Fmi2>(component, function, body) }.into()
}

/// # Safety
/// `value` must be NULL or a valid pointer.
pub unsafe fn get_status<M: FmuModel>(component: fmi2Component, kind: c_int, value: *mut c_int) -> fmi2Status {
    // SAFETY: the caller's contract.
    unsafe { status_query::<M, c_int>(component, Function::GetStatus, kind, value, None) }
}

/// # Safety
/// `value` must be NULL or a valid pointer.
pub unsafe fn get_real_status<M: FmuModel>(component: fmi2Component, kind: c_int, value: *mut fmi2Real) -> fmi2Status {
    let answer: StatusAnswer<M, fmi2Real> = (fmi2LastSuccessfulTime, |i| i.time());
    // SAFETY: the caller's contract.
    unsafe { status_query::<M, fmi2Real>(component, Function::GetRealStatus, kind, value, Some(answer)) }
}

/// # Safety
/// `value` must be NULL or a valid pointer.
pub unsafe fn get_integer_status<M: FmuModel>(
    component: fmi2Component,
    kind: c_int,
    value: *mut fmi2Integer,
) -> fmi2Status {
    // SAFETY: the caller's contract.
    unsafe { status_query::<M, fmi2Integer>(component, Function::GetIntegerStatus, kind, value, None) }
}

/// # Safety
/// `value` must be NULL or a valid pointer.
pub unsafe fn get_boolean_status<M: FmuModel>(
    component: fmi2Component,
    kind: c_int,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    // The models never ask the master to end the simulation.
    let answer: StatusAnswer<M, fmi2Boolean> = (fmi2Terminated, |_| fmi2False);
    // SAFETY: the caller's contract.
    unsafe { status_query::<M, fmi2Boolean>(component, Function::GetBooleanStatus, kind, value, Some(answer)) }
}

/// # Safety
/// `value` must be NULL or a valid pointer.
pub unsafe fn get_string_status<M: FmuModel>(
    component: fmi2Component,
    kind: c_int,
    value: *mut fmi2String,
) -> fmi2Status {
    // SAFETY: the caller's contract.
    unsafe { status_query::<M, fmi2String>(component, Function::GetStringStatus, kind, value, None) }
}
