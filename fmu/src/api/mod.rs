//! The FMI 2.0 Co-Simulation entry points: each decodes its C arguments and calls the
//! shared implementation in [`crate::core`] with [`Fmi2`], the FMI 2.0 rules.
//! [`crate::export_fmu!`] and [`crate::export_symbols!`] forward each C symbol here with
//! the model type filled in.
//!
//! What FMI 2.0 does with an error: a call in a state that does not allow it, or with an
//! argument the FMU refuses, returns fmi2Error and leaves the state as it was, so the
//! importer can correct the call, reset or free; a failure inside the model while stepping
//! or a panic puts the instance into the Error state (only reset, free, get and FMU-state
//! calls remain). The bodies live by topic: `lifecycle` (instantiate to reset), `access`
//! (get and set), `fmu_state` and `stepping` (doStep, the status queries and the
//! derivative functions this FMU does not provide).

mod access;
mod fmu_state;
mod lifecycle;
mod stepping;

pub use access::*;
pub use fmu_state::*;
pub use lifecycle::*;
pub use stepping::*;

pub use crate::core::{instance_tag, Component, Description, Instance, Tokens};

use model_description::ValueType;

use crate::ffi::{fmi2Component, fmi2Status};
use crate::standard::{Outcome, Standard, Status};
use crate::state_machine::{Function, State};
use crate::FmuModel;

/// The rules of FMI 2.0 Co-Simulation for the shared implementation.
pub struct Fmi2;

impl Standard for Fmi2 {
    type Function = Function;
    const NAME: &'static str = "FMI 2.0";
    const TAG: &'static [u8] = b"FMI 2.0";
    const OUTPUTS_WHEN_INSTANTIATED: bool = false;
    const TOKEN_NAME: &'static str = "GUID";
    /// Those the standard allows fmi2GetFMUstate in, less the ones synchronous stepping
    /// never enters (StepInProgress, StepFailed, StepCanceled) and Fatal, which allows
    /// nothing.
    const CAPTURED: &'static [State] =
        &[State::Instantiated, State::InitializationMode, State::StepComplete, State::Terminated, State::Error];

    fn independent_value_reference(_: &Description) -> Option<u32> {
        None
    }

    fn state_after(state: State, outcome: Outcome) -> State {
        match outcome {
            Outcome::IllegalCall | Outcome::Refused => state,
            Outcome::Failed | Outcome::Panic => State::Error,
        }
    }

    fn state_name(state: State) -> &'static str {
        match state {
            State::Instantiated => "Instantiated",
            State::InitializationMode => "InitializationMode",
            State::StepComplete => "StepComplete",
            State::StepInProgress => "StepInProgress",
            State::StepFailed => "StepFailed",
            State::StepCanceled => "StepCanceled",
            State::Terminated => "Terminated",
            State::Error => "Error",
            State::Fatal => "Fatal",
        }
    }

    fn type_name(value_type: ValueType) -> &'static str {
        model_description::FmiVersion::Fmi2.type_name(value_type)
    }

    fn token(description: &Description) -> &str {
        &description.guid
    }
}

impl From<Status> for fmi2Status {
    #[inline]
    fn from(status: Status) -> Self {
        match status {
            Status::Ok => fmi2Status::fmi2OK,
            Status::Warning => fmi2Status::fmi2Warning,
            Status::Discard => fmi2Status::fmi2Discard,
            Status::Error => fmi2Status::fmi2Error,
            Status::Fatal => fmi2Status::fmi2Fatal,
        }
    }
}

/// The instance's current state, for tests of the state machine (None for NULL, foreign
/// and freed pointers, and while a call is running on the instance).
///
/// # Safety
/// `component` must be NULL or a pointer to at least 8 readable bytes (an instance of some
/// FMU, live or freed by this one).
pub unsafe fn state_of<M: FmuModel>(component: fmi2Component) -> Option<State> {
    // SAFETY: the caller's contract.
    unsafe { crate::core::state_of::<M, Fmi2>(component) }
}
