//! What differs between the two standards the layer serves, FMI 2.0 and FMI 3.0
//! Co-Simulation, as one trait: the functions and their state table, what an error does
//! to the state, the names in messages, the token an importer passes. Everything else
//! (the instance, its guards and checks, the value store, FMU states, stepping) is one
//! implementation in [`crate::core`], generic over the standard.

use std::fmt::Debug;

use model_description::ValueType;

use crate::api::Description;
use crate::state_machine::State;

/// The status a call returns, in either standard's C type (both number OK, Warning,
/// Discard, Error and Fatal 0 to 4).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Status {
    Ok,
    Warning,
    Discard,
    Error,
    Fatal,
}

/// A function of a standard that takes an instance (the enum its function list defines).
pub trait Call: Copy + Eq + Debug + Send + 'static {
    /// The C name, used in every log line about the call.
    fn name(self) -> &'static str;
    /// Whether this FMU allows the call in `state` (the standard's state table, for what
    /// this FMU implements).
    fn allowed_in(self, state: State) -> bool;
    /// Why this FMU provides the function in no state, for the message of the refusal
    /// (FMI 3.0's functions of Event Mode, clocks, Model Exchange, ...).
    fn unsupported(self) -> Option<&'static str> {
        None
    }
}

/// How a call failed, for [`Standard::state_after`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Outcome {
    /// Called in a state that does not allow it.
    IllegalCall,
    /// An argument was refused before anything changed.
    Refused,
    /// The model failed while computing.
    Failed,
    /// A panic was caught.
    Panic,
}

/// One standard's rules, implemented by [`crate::api::Fmi2`] and [`crate::fmi3::Fmi3`].
pub trait Standard: Sized + 'static {
    /// The functions of this standard that take an instance.
    type Function: Call;
    /// "FMI 2.0" or "FMI 3.0", for messages.
    const NAME: &'static str;
    /// Mixed into the instance tag, so that an instance of one standard handed to a
    /// function of the other is refused like another FMU's.
    const TAG: &'static [u8];
    /// FMI 3.0 allows fmi3Get* in Instantiated: outputs are then computed from the
    /// parameters set so far, as in Initialization Mode.
    const OUTPUTS_WHEN_INSTANTIATED: bool;
    /// The value reference of the independent variable, if the standard declares one
    /// (FMI 3.0's `time`, after the model's own variables): its value is the instance's
    /// time.
    fn independent_value_reference(description: &Description) -> Option<u32>;
    /// The state a call that failed in `state` leaves the instance in.
    fn state_after(state: State, outcome: Outcome) -> State;
    /// The state's name in this standard (FMI 3.0's Step Mode is FMI 2.0's StepComplete).
    fn state_name(state: State) -> &'static str;
    /// The name of a variable type in this standard.
    fn type_name(value_type: ValueType) -> &'static str;
    /// What the importer passes to instantiate: FMI 2.0's GUID, FMI 3.0's
    /// instantiationToken. FMU states carry it, so neither standard's states are taken
    /// for the other's.
    fn token(description: &Description) -> &str;
    /// The token's name, for messages.
    const TOKEN_NAME: &'static str;
    /// The states this FMU captures in an FMU state (and so accepts in a serialized one).
    const CAPTURED: &'static [State];
}
