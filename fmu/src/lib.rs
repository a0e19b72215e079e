//! FMI 2.0 Co-Simulation export layer, written by hand from the standard.
//!
//! A model implements [`FmuModel`] (plain Rust: build from its parameters, step with its
//! inputs, report its outputs, each a struct declared with
//! [`model_description::variables!`]) and calls [`export_fmu!`] once, which gives its
//! crate every `fmi2*` function (for its tests); the FMU's shared library is a crate of
//! its own that calls [`export_symbols!`] with the GUID its build script computed
//! ([`build`]), which exports them under the names an FMI 2.0 importer resolves. Each
//! forwards to [`api`], which holds the per-instance state machine, argument checks,
//! logging, FMU state and the panic guard. Nothing here knows what the model computes.
#![deny(unsafe_op_in_unsafe_fn)]

pub mod api;
pub mod build;
mod core;
mod export;
pub mod ffi;
pub mod fmi3;
mod functions;
pub mod logger;
pub mod snapshot;
pub mod standard;
pub mod state_machine;
pub mod values;

pub use api::{Description, Tokens};
pub use logger::Log;
pub use model_description;
pub use standard::{Standard, Status};
pub use state_machine::{Function, State};
pub use values::Values;

use model_description::{DefaultExperiment, Doc, ModelInfo, Publisher, VariableGroup};
use serde::de::DeserializeOwned;
use serde::Serialize;

/// The facts about a model that are not variables, fixed at compile time.
#[derive(Clone, Copy, Debug)]
pub struct About {
    pub model_name: &'static str,
    /// Also the name of the shared library, and what tells models apart in the layer.
    pub model_identifier: &'static str,
    pub description: &'static str,
    pub version: &'static str,
    /// Author, copyright and licence.
    pub publisher: Publisher,
    pub default_experiment: DefaultExperiment,
    /// Blocks of `documentation/index.html`, after the generated header.
    pub documentation: &'static [Doc],
}

/// What a model provides. Its variables are the fields of three structs declared with
/// [`model_description::variables!`]; the FMU's table lists the inputs, then the outputs,
/// then the parameters, value references counting up from 0 in that order.
///
/// The layer guarantees that `initialize` and `do_step` only see values that passed the
/// variable table's type, causality, finiteness and declared-range checks.
pub trait FmuModel: Sized + Clone + Serialize + DeserializeOwned + 'static {
    const ABOUT: About;
    type Inputs: VariableGroup;
    type Outputs: VariableGroup;
    type Parameters: VariableGroup;

    /// Builds the simulation from the parameters and start values (at
    /// fmi2ExitInitializationMode, and on demand to compute initial outputs). An `Err`
    /// names the variable and its allowed range.
    fn initialize(
        parameters: Self::Parameters,
        inputs: &Self::Inputs,
        start_time: f64,
        log: &Log,
    ) -> Result<Self, String>;

    /// The outputs at the current state.
    fn outputs(&self) -> Self::Outputs;

    /// Advances from `t` to `t + h` with `inputs`. A [`StepError::Refused`] must leave the
    /// model unchanged (the instance stays usable); a [`StepError::Failed`] puts the
    /// instance into the Error state. `t` is within round-off of the model's own time (it
    /// may lie a few ulps before it, and so may `t + h`): the model steps from its own time
    /// to `t + h`, or not at all if that is not later. The layer refuses the step (and
    /// puts the instance into the Error state) if an output is then not finite.
    /// A warning logged here makes fmi2DoStep return fmi2Warning (when it reaches the
    /// importer's logger).
    fn do_step(&mut self, inputs: &Self::Inputs, t: f64, h: f64, log: &Log) -> Result<(), StepError>;

    /// Tunable parameters set between steps (fmi2Set* in StepComplete). `parameters` holds
    /// every parameter as set now; the layer has refused any change of a fixed one. Check
    /// the rules that span several parameters and use the new values from the next
    /// `do_step` on. An `Err` names the parameter and its allowed range and must leave the
    /// model unchanged: the layer then puts the previous values back, so a refused set
    /// changes nothing. Only called for models that declare tunable parameters.
    fn retune(&mut self, parameters: Self::Parameters, log: &Log) -> Result<(), String> {
        let _ = (parameters, log);
        Err("this model has no tunable parameters".into())
    }

    /// Checks a model decoded from a serialized FMU state, which is untrusted input (the
    /// checksum only catches accidental damage): every field must be one this model could
    /// have produced, with parameters that pass the checks of `initialize`, finite
    /// numbers within their physical ranges, consistent discrete state, and derived data
    /// recomputed from the parameters rather than restored. `time` is the instance's time
    /// in the same state. An `Err` names the field and what it must be; the layer then
    /// refuses the state. It must also keep a restored state from raising the work of the
    /// next [`FmuModel::do_step`] beyond what a valid state can cost.
    fn check_restored(&self, time: f64) -> Result<(), String>;
}

/// The model's variable table and metadata: inputs, outputs, parameters.
pub fn model_info<M: FmuModel>() -> ModelInfo {
    let about = M::ABOUT;
    let mut variables = M::Inputs::variables(0);
    variables.extend(M::Outputs::variables(core::first_output::<M>()));
    variables.extend(M::Parameters::variables(core::first_parameter::<M>()));
    ModelInfo {
        model_name: about.model_name.into(),
        model_identifier: about.model_identifier.into(),
        description: about.description.into(),
        version: about.version.into(),
        publisher: about.publisher,
        variables,
        default_experiment: about.default_experiment,
        documentation: about.documentation.to_vec(),
        generation_date_and_time: None,
    }
}

/// The value reference of the variable called `name` in `M`'s table; a `const fn`, so a
/// test or benchmark can name a variable in a constant (`const X: u32 = vr("piston.x")`).
pub const fn value_reference<M: FmuModel>(name: &str) -> Option<u32> {
    const fn same(a: &str, b: &str) -> bool {
        let (a, b) = (a.as_bytes(), b.as_bytes());
        if a.len() != b.len() {
            return false;
        }
        let mut i = 0;
        while i < a.len() {
            if a[i] != b[i] {
                return false;
            }
            i += 1;
        }
        true
    }
    let groups = [M::Inputs::SPECS, M::Outputs::SPECS, M::Parameters::SPECS];
    let (mut first, mut g) = (0, 0);
    while g < groups.len() {
        let mut i = 0;
        while i < groups[g].len() {
            if same(groups[g][i].name, name) {
                return Some(first + i as u32);
            }
            i += 1;
        }
        first += groups[g].len() as u32;
        g += 1;
    }
    None
}

/// Why a model did not take a step.
#[derive(Clone, Debug, PartialEq)]
pub enum StepError {
    /// The step was refused before anything changed (a step size or time the model cannot
    /// take, an input it cannot use): fmi2Error, the instance stays in its state.
    Refused(String),
    /// The model failed while stepping: fmi2Error and the Error state.
    Failed(String),
}

impl From<String> for StepError {
    fn from(message: String) -> Self {
        StepError::Failed(message)
    }
}
