//! The generic bodies of every exported `fmi2*` function. [`crate::export_fmu!`] forwards
//! each C symbol here with the model type filled in.
//!
//! Error policy:
//! - a call in a state the standard does not allow it in: "illegal call sequence",
//!   `fmi2Error`, state unchanged;
//! - a refused argument (unknown value reference, wrong type, NaN, out of range, not
//!   settable now, bad step size, parameters that do not fit together): `fmi2Error` with
//!   the reason, state unchanged, so the importer can correct the call, reset or free;
//! - a failure inside the model while stepping, or a panic anywhere: `fmi2Error`, the
//!   instance goes to the Error state (only reset, free, get and FMU-state calls remain).
//!
//! Every entry runs inside `catch_unwind`, so no panic ever crosses into C.
//!
//! The bodies live by topic: `lifecycle` (instantiate to reset), `access` (get and
//! set), `fmu_state` (get, set and serialize FMU states) and `stepping` (doStep, the
//! status queries and the derivative functions this FMU does not provide).

mod access;
mod fmu_state;
mod lifecycle;
mod stepping;

pub use access::*;
pub use fmu_state::*;
pub use lifecycle::*;
pub use stepping::*;

use std::ffi::{CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

use model_description::{Causality, ModelInfo, Value, ValueType, Variable, VariableGroup};

use crate::ffi::*;
use crate::logger::{Log, Logger};
use crate::snapshot::{Snapshot, StoredState};
use crate::state_machine::{Function, State};
use crate::values::Values;
use crate::FmuModel;

/// What the layer knows about a model once per process: its table and GUID.
pub struct Description {
    pub info: ModelInfo,
    pub guid: String,
    /// Why the table is unusable, if it is (reported at instantiation).
    pub defect: Option<String>,
}

impl Description {
    pub fn new(info: ModelInfo) -> Self {
        let mut defect = info.check().err();
        if defect.is_none() {
            defect = info
                .variables
                .iter()
                .enumerate()
                .find(|(i, v)| v.value_reference as usize != *i)
                .map(|(i, v)| format!("{} has value reference {} but position {i}", v.name, v.value_reference));
        }
        let guid = model_description::guid(&info);
        Description { info, guid, defect }
    }
}

/// A model exported with [`crate::export_fmu!`], which implements this: the layer reaches
/// the model's one [`Description`] of the process through it.
pub trait Exported: FmuModel {
    fn description() -> &'static Description;
}

const INSTANCE_MAGIC: u64 = 0x504e_4555_4d46_4d55; // "PNEUMFMU"

/// One FMU instance. `magic` comes first so a stale or foreign pointer is refused
/// before anything else is read.
#[repr(C)]
pub struct Instance<M: FmuModel> {
    magic: u64,
    description: &'static Description,
    logger: Logger,
    state: State,
    values: Values,
    model: Option<M>,
    time: f64,
    start_time: f64,
    stop_time: Option<f64>,
    /// In initialization mode: whether the output slots reflect the current parameters.
    outputs_fresh: bool,
    /// FMU states handed out by this instance; anything else is refused, never dereferenced.
    stored_states: Vec<*mut StoredState<M>>,
    /// Keeps the strings returned by fmi2GetString alive until the next call.
    returned_strings: Vec<CString>,
}

/// How a call failed; see the module comment for the policy.
pub enum Failure {
    Refused(String),
    Failed(String),
    Discard(String),
}

type CallResult = Result<fmi2Status, Failure>;

fn refused<T>(message: impl Into<String>) -> Result<T, Failure> {
    Err(Failure::Refused(message.into()))
}

/// Tolerance for matching a communication point to the instance's time: masters add
/// step sizes in floating point, so allow a few ulps of drift relative to the time.
fn time_tolerance(t: f64) -> f64 {
    1e-9 * t.abs().max(1.0)
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".to_string()
    }
}

/// Runs `body` for a live instance after the state-machine check, turning failures and
/// panics into a status and a log line that names the function.
///
/// # Safety
/// `component` must be NULL or a pointer returned by this FMU's fmi2Instantiate that has
/// not been freed.
unsafe fn with_instance<M: FmuModel>(
    component: fmi2Component,
    function: Function,
    body: impl FnOnce(&mut Instance<M>) -> CallResult,
) -> fmi2Status {
    // SAFETY: the caller's contract.
    let Some(instance) = (unsafe { instance_from::<M>(component) }) else {
        return fmi2Status::fmi2Error;
    };
    if !function.allowed_in(instance.state) {
        instance.logger.error(&format!(
            "{}: illegal call sequence: not allowed in state {:?}",
            function.name(),
            instance.state
        ));
        return fmi2Status::fmi2Error;
    }
    let outcome = catch_unwind(AssertUnwindSafe(|| body(&mut *instance)));
    // SAFETY: the instance is still live: no body frees it (fmi2FreeInstance frees it
    // after this returns), and a panic inside the body leaves the allocation in place.
    let instance = unsafe { &mut *(component as *mut Instance<M>) };
    match outcome {
        Ok(Ok(status)) => status,
        Ok(Err(Failure::Refused(message))) => {
            instance.logger.error(&format!("{}: {message}", function.name()));
            fmi2Status::fmi2Error
        }
        Ok(Err(Failure::Failed(message))) => {
            instance.state = State::Error;
            instance.logger.error(&format!("{}: {message}", function.name()));
            fmi2Status::fmi2Error
        }
        Ok(Err(Failure::Discard(message))) => {
            instance.logger.log(
                fmi2Status::fmi2Discard,
                "logStatusDiscard",
                &format!("{}: {message}", function.name()),
            );
            fmi2Status::fmi2Discard
        }
        Err(payload) => {
            instance.state = State::Error;
            instance.logger.error(&format!(
                "{}: internal error (panic: {}); the instance is now in the Error state, reset or free it",
                function.name(),
                panic_message(payload.as_ref())
            ));
            fmi2Status::fmi2Error
        }
    }
}

/// A component pointer from the importer: NULL and pointers without our magic number are
/// refused. A pointer to a freed instance is the importer's undefined behaviour; the magic
/// is cleared on free so such a pointer is refused in practice.
///
/// # Safety
/// `component` must be NULL or point to readable memory of at least a `u64` (an instance
/// of this FMU, live or freed by it).
unsafe fn instance_from<'a, M: FmuModel>(component: fmi2Component) -> Option<&'a mut Instance<M>> {
    if component.is_null() {
        return None;
    }
    // SAFETY: `magic` is the first field of the `repr(C)` instance, so reading it reads
    // the first word the caller guarantees; only a matching magic is taken as an instance.
    let instance = unsafe { &mut *(component as *mut Instance<M>) };
    (instance.magic == INSTANCE_MAGIC).then_some(instance)
}

/// # Safety
/// `s` must be NULL or a NUL-terminated string that stays valid for `'a`.
unsafe fn c_str<'a>(s: fmi2String) -> Option<&'a str> {
    if s.is_null() {
        None
    } else {
        // SAFETY: the caller's contract.
        unsafe { CStr::from_ptr(s) }.to_str().ok()
    }
}

/// A C array argument: null is only acceptable when it is empty.
///
/// # Safety
/// `p` must be NULL or point to `n` initialised elements valid for `'a`.
unsafe fn slice<'a, T>(p: *const T, n: usize, what: &str) -> Result<&'a [T], Failure> {
    if n == 0 {
        Ok(&[])
    } else if p.is_null() {
        refused(format!("{what} is NULL but {n} elements were announced"))
    } else {
        // SAFETY: the caller's contract; NULL was refused above.
        Ok(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

/// # Safety
/// `p` must be NULL or point to `n` writable elements valid for `'a`.
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize, what: &str) -> Result<&'a mut [T], Failure> {
    if n == 0 {
        Ok(&mut [])
    } else if p.is_null() {
        refused(format!("{what} is NULL but {n} elements were announced"))
    } else {
        // SAFETY: the caller's contract; NULL was refused above.
        Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

fn type_name(t: ValueType) -> &'static str {
    match t {
        ValueType::Real => "Real",
        ValueType::Integer => "Integer",
        ValueType::Boolean => "Boolean",
        ValueType::String => "String",
    }
}

/// The first value reference of the model's outputs (the inputs start at 0).
pub(crate) const fn first_output<M: FmuModel>() -> u32 {
    M::Inputs::SPECS.len() as u32
}

/// The first value reference of the model's parameters (after the outputs).
pub(crate) const fn first_parameter<M: FmuModel>() -> u32 {
    first_output::<M>() + M::Outputs::SPECS.len() as u32
}

impl<M: FmuModel> Instance<M> {
    fn log(&self) -> Log<'_> {
        Log::new(&self.logger)
    }

    fn variable(&self, vr: fmi2ValueReference, expected: ValueType) -> Result<&'static Variable, Failure> {
        let description: &'static Description = self.description;
        let Some(variable) = description.info.variables.get(vr as usize) else {
            return refused(format!(
                "unknown value reference {vr} (this FMU has 0..{})",
                description.info.variables.len().saturating_sub(1)
            ));
        };
        if variable.value_type != expected {
            return refused(format!(
                "value reference {vr} is {} of type {}, not {}",
                variable.name,
                type_name(variable.value_type),
                type_name(expected)
            ));
        }
        Ok(variable)
    }

    fn check_settable(&self, variable: &Variable) -> Result<(), Failure> {
        let allowed = match self.state {
            State::Instantiated | State::InitializationMode => variable.settable_before_step_mode(),
            _ => variable.settable_in_step_mode(),
        };
        if allowed {
            Ok(())
        } else {
            refused(format!(
                "{} ({:?} {:?}) cannot be set in state {:?}",
                variable.name, variable.variability, variable.causality, self.state
            ))
        }
    }

    /// Refuses what the XML excludes: non-finite Reals and numbers outside `[min, max]`.
    /// An open end of a parameter's range is refused by the model at initialisation.
    fn check_value(&self, variable: &Variable, value: &Value) -> Result<(), Failure> {
        let number = match value {
            Value::Real(x) => {
                if !x.is_finite() {
                    return refused(format!(
                        "{} = {x} is not a finite number; allowed range {}",
                        variable.name,
                        variable.range_text()
                    ));
                }
                *x
            }
            Value::Integer(i) => *i as f64,
            _ => return Ok(()),
        };
        if !variable.range.within_declared(number) {
            return refused(format!(
                "{} = {number} is outside the allowed range {}",
                variable.name,
                variable.range_text()
            ));
        }
        Ok(())
    }

    /// Checks the whole batch first so a refused call changes nothing.
    fn set_values(
        &mut self,
        vrs: &[fmi2ValueReference],
        values: impl Fn(usize) -> Value,
        expected: ValueType,
    ) -> CallResult {
        let mut retunes = false;
        for (i, &vr) in vrs.iter().enumerate() {
            let variable = self.variable(vr, expected)?;
            self.check_settable(variable)?;
            self.check_value(variable, &values(i))?;
            retunes |= variable.causality == Causality::Parameter && self.state == State::StepComplete;
        }
        if retunes {
            return self.retune(vrs, values);
        }
        for (i, &vr) in vrs.iter().enumerate() {
            self.values.put(vr, values(i));
        }
        if !vrs.is_empty() {
            self.outputs_fresh = false;
        }
        Ok(fmi2Status::fmi2OK)
    }

    /// Tunable parameters set in step mode (the batch passed the checks of `set_values`):
    /// the model checks the whole new parameter set and takes it from its next step on; if
    /// it refuses, the previous values go back into the store, so the call changes nothing.
    fn retune(&mut self, vrs: &[fmi2ValueReference], values: impl Fn(usize) -> Value) -> CallResult {
        let previous: Vec<Value> = vrs.iter().map(|&vr| self.values.get(vr).cloned().expect("checked")).collect();
        for (i, &vr) in vrs.iter().enumerate() {
            self.values.put(vr, values(i));
        }
        let outcome = M::Parameters::read(&self.values, first_parameter::<M>()).map_err(|e| e.to_string()).and_then(
            |parameters| match self.model.as_mut() {
                Some(model) => model.retune(parameters, &Log::new(&self.logger)),
                None => Err("no model is initialized".into()),
            },
        );
        if let Err(message) = outcome {
            // in reverse, so a value reference given twice gets its first previous value
            for (&vr, value) in vrs.iter().zip(previous).rev() {
                self.values.put(vr, value);
            }
            return refused(message);
        }
        Ok(fmi2Status::fmi2OK)
    }

    /// The model's inputs as they are set now.
    fn inputs(&self) -> Result<M::Inputs, Failure> {
        M::Inputs::read(&self.values, 0).map_err(|e| Failure::Failed(format!("input {e}")))
    }

    /// A model built from the current parameters and inputs (an `Err` names the
    /// parameter that does not fit and its allowed range).
    fn build_model(&self) -> Result<M, Failure> {
        let parameters =
            M::Parameters::read(&self.values, first_parameter::<M>()).map_err(|e| Failure::Refused(e.to_string()))?;
        M::initialize(parameters, &self.inputs()?, self.start_time, &self.log()).map_err(Failure::Refused)
    }

    fn write_outputs(values: &mut Values, model: &M) {
        model.outputs().write(values, first_output::<M>());
    }

    /// In initialization mode outputs are computed on demand from the current parameters.
    fn refresh_outputs(&mut self) -> Result<(), Failure> {
        if self.state == State::InitializationMode && !self.outputs_fresh {
            let model = self.build_model()?;
            Self::write_outputs(&mut self.values, &model);
            self.outputs_fresh = true;
        }
        Ok(())
    }

    /// Checks the value references; in initialization mode computes the outputs first if
    /// any requested variable is one (parameters and inputs are read back as set, even
    /// while they do not fit together yet).
    fn get_values(&mut self, vrs: &[fmi2ValueReference], expected: ValueType) -> Result<(), Failure> {
        let mut needs_outputs = false;
        for &vr in vrs {
            let variable = self.variable(vr, expected)?;
            needs_outputs |=
                matches!(variable.causality, Causality::Output | Causality::CalculatedParameter | Causality::Local);
        }
        if needs_outputs {
            self.refresh_outputs()?;
        }
        Ok(())
    }

    fn snapshot(&self) -> Snapshot<M> {
        Snapshot {
            state: self.state,
            values: self.values.clone(),
            model: self.model.clone(),
            time: self.time,
            start_time: self.start_time,
            stop_time: self.stop_time,
            outputs_fresh: self.outputs_fresh,
        }
    }

    fn restore(&mut self, snapshot: &Snapshot<M>) {
        self.state = snapshot.state;
        self.values.clone_from(&snapshot.values);
        self.model.clone_from(&snapshot.model);
        self.time = snapshot.time;
        self.start_time = snapshot.start_time;
        self.stop_time = snapshot.stop_time;
        self.outputs_fresh = snapshot.outputs_fresh;
    }

    /// Puts `snapshot` into `*state`: a non-NULL state of ours is updated in place (FMI 2.0
    /// section 2.1.8), anything else gets a new state owned by this instance.
    ///
    /// # Safety
    /// `state` must be a valid pointer to an `fmi2FMUstate` slot.
    unsafe fn store(&mut self, state: *mut fmi2FMUstate, snapshot: Snapshot<M>) {
        // SAFETY: `state` is valid (the caller's contract) and, when `owns` says so, holds
        // one of the live boxes this instance handed out.
        unsafe {
            if self.owns(*state) {
                let stored = &mut *(*state as *mut StoredState<M>);
                stored.snapshot = snapshot;
                stored.serialized = None;
            } else {
                let stored = Box::into_raw(Box::new(StoredState { snapshot, serialized: None }));
                self.stored_states.push(stored);
                *state = stored as fmi2FMUstate;
            }
        }
    }

    fn owns(&self, state: fmi2FMUstate) -> bool {
        !state.is_null() && self.stored_states.contains(&(state as *mut StoredState<M>))
    }

    /// The FMU state `state` if this instance handed it out and has not freed it. The
    /// state is a box of its own, so the reference does not borrow the instance.
    ///
    /// # Safety
    /// No other reference to this FMU state may be alive while the returned one is used.
    unsafe fn stored<'a>(&self, state: fmi2FMUstate) -> Result<&'a mut StoredState<M>, Failure> {
        if !self.owns(state) {
            return refused("the FMUstate was not created by this instance (or was freed)");
        }
        // SAFETY: `owns` found the pointer among the live boxes of this instance; the
        // caller guarantees it is not referenced elsewhere.
        Ok(unsafe { &mut *(state as *mut StoredState<M>) })
    }

    fn reset(&mut self) {
        self.state = State::Instantiated;
        self.values = Values::from_start(&self.description.info);
        self.model = None;
        self.time = 0.0;
        self.start_time = 0.0;
        self.stop_time = None;
        self.outputs_fresh = false;
    }
}

/// The instance's current state, for tests of the state machine.
///
/// # Safety
/// `component` must be a live instance or NULL.
pub unsafe fn state_of<M: FmuModel>(component: fmi2Component) -> Option<State> {
    // SAFETY: the caller's contract.
    unsafe { instance_from::<M>(component) }.map(|i| i.state)
}
