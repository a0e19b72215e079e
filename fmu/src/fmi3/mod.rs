//! The FMI 3.0 Co-Simulation entry points, written by hand from the standard like the
//! FMI 2.0 ones in [`crate::api`]: each decodes its C arguments and calls the shared
//! implementation in [`crate::core`] with [`Fmi3`], the FMI 3.0 rules. Same model, same
//! checks, same value store and FMU-state format; what FMI 3.0 changes:
//!
//! * its functions (`fmi3InstantiateCoSimulation`, fmi3EnterInitializationMode with the
//!   experiment's times, typed getters and setters with `nValues`, fmi3DoStep reporting
//!   lastSuccessfulTime) and its state machine ([`Function`]): no Event Mode, so
//!   instantiation refuses `eventModeUsed`, and early return (`earlyReturnAllowed`) and
//!   intermediate update are refused too;
//! * an error leaves the instance in Terminated (FMI 3.0 section 2.3.1: "If any function
//!   called in super state FMU State Settable returns fmi3Error, the FMU enters state
//!   Terminated"), from which fmi3SetFMUState, fmi3Reset or fmi3FreeInstance continue;
//! * the independent variable `time`, after the model's variables, reads the instance's
//!   time;
//! * logMessage is called only while logging is on, for enabled categories, as the
//!   standard requires, errors included.

pub mod ffi;
mod functions;
mod lifecycle;
mod state_machine;
mod values;

pub use lifecycle::*;
pub use state_machine::Function;
pub use values::*;

use std::os::raw::c_void;

use model_description::{FmiVersion, ValueType};

use crate::core::{self, stepping, with_instance, Description};
use crate::standard::{Outcome, Standard, Status};
use crate::state_machine::State;
use crate::FmuModel;
use ffi::*;

/// The rules of FMI 3.0 Co-Simulation for the shared implementation.
pub struct Fmi3;

impl Standard for Fmi3 {
    type Function = Function;
    const NAME: &'static str = "FMI 3.0";
    const TAG: &'static [u8] = b"FMI 3.0";
    const OUTPUTS_WHEN_INSTANTIATED: bool = true;
    const TOKEN_NAME: &'static str = "instantiationToken";
    const CAPTURED: &'static [State] =
        &[State::Instantiated, State::InitializationMode, State::StepComplete, State::Terminated];

    fn independent_value_reference(description: &Description) -> Option<u32> {
        Some(description.time.value_reference)
    }

    fn state_after(_: State, _: Outcome) -> State {
        State::Terminated
    }

    fn state_name(state: State) -> &'static str {
        match state {
            State::Instantiated => "Instantiated",
            State::InitializationMode => "Initialization Mode",
            State::StepComplete => "Step Mode",
            State::Terminated => "Terminated",
            // not states of FMI 3.0; a decoded FMU state can name them, and is refused
            State::StepInProgress => "StepInProgress (FMI 2.0)",
            State::StepFailed => "StepFailed (FMI 2.0)",
            State::StepCanceled => "StepCanceled (FMI 2.0)",
            State::Error => "Error (FMI 2.0)",
            State::Fatal => "Fatal (FMI 2.0)",
        }
    }

    fn type_name(value_type: ValueType) -> &'static str {
        FmiVersion::Fmi3.type_name(value_type)
    }

    fn token(description: &Description) -> &str {
        &description.instantiation_token
    }
}

impl From<Status> for fmi3Status {
    #[inline]
    fn from(status: Status) -> Self {
        match status {
            Status::Ok => fmi3Status::fmi3OK,
            Status::Warning => fmi3Status::fmi3Warning,
            Status::Discard => fmi3Status::fmi3Discard,
            Status::Error => fmi3Status::fmi3Error,
            Status::Fatal => fmi3Status::fmi3Fatal,
        }
    }
}

/// The body of every function of the `refused` rows of [`crate::fmi3_functions!`]: the
/// state-machine check (outside the states the standard allows the function in, an illegal
/// call), then fmi3Error with the reason, the instance going to Terminated.
///
/// # Safety
/// `instance` must be NULL or an instance of this FMU (or of another FMU, refused).
pub unsafe fn refuse<M: FmuModel>(instance: fmi3Instance, function: Function) -> fmi3Status {
    let reason = function.unsupported().unwrap_or("not provided by this FMU");
    // SAFETY: the caller's contract.
    unsafe { with_instance::<M, Fmi3>(instance, function, |_, _| core::refused(reason)) }.into()
}

/// # Safety
/// `instance` must be a live instance; the four output pointers NULL or valid.
#[allow(clippy::too_many_arguments)]
pub unsafe fn do_step<M: FmuModel>(
    instance: fmi3Instance,
    current_communication_point: fmi3Float64,
    communication_step_size: fmi3Float64,
    _no_set_fmu_state_prior_to_current_point: fmi3Boolean,
    event_handling_needed: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    early_return: *mut fmi3Boolean,
    last_successful_time: *mut fmi3Float64,
) -> fmi3Status {
    let (t, h) = (current_communication_point, communication_step_size);
    // The step always ends where it was asked to: no event to handle, no early return, no
    // request to stop. NULL pointers (which the standard does not allow) are left alone.
    let report = |reached: f64| {
        // SAFETY: NULL or valid pointers (the caller's contract).
        unsafe {
            for flag in [event_handling_needed, terminate_simulation, early_return] {
                if let Some(flag) = flag.as_mut() {
                    *flag = fmi3False;
                }
            }
            if let Some(time) = last_successful_time.as_mut() {
                *time = reached;
            }
        }
    };
    // SAFETY: the caller's contract.
    unsafe { stepping::do_step::<M, Fmi3>(instance, Function::DoStep, t, h, report) }.into()
}

/// The instance's current state, for tests of the state machine (None for NULL, foreign
/// and freed pointers, and while a call is running on the instance).
///
/// # Safety
/// `instance` must be NULL or a pointer to at least 8 readable bytes.
pub unsafe fn state_of<M: FmuModel>(instance: *mut c_void) -> Option<State> {
    // SAFETY: the caller's contract.
    unsafe { core::state_of::<M, Fmi3>(instance) }
}
