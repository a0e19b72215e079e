//! The one implementation behind both standards' functions: the instance and its header
//! (tag, call-in-progress guard, logger), the state-machine check and the panic guard
//! around every call, the argument, type, causality, finiteness and range checks, the
//! value store, tunable parameters, FMU states and stepping. Generic over the model and
//! over the [`Standard`] (FMI 2.0 in [`crate::api`], FMI 3.0 in [`crate::fmi3`]), whose
//! C entry points decode their arguments and call in here.
//!
//! Error policy:
//! - a call in a state the standard does not allow it in: "illegal call sequence",
//!   an error status;
//! - a refused argument (unknown value reference, wrong type, NaN, out of range, not
//!   settable now, bad step size, parameters that do not fit together): an error status
//!   with the reason;
//! - a failure inside the model while stepping, or a panic anywhere: an error status with
//!   the reason.
//!
//! Which state each leaves the instance in is the standard's ([`Standard::state_after`]):
//! FMI 2.0 keeps the state after an illegal call or a refused argument, so the importer
//! can correct the call, and enters its Error state after a failure; FMI 3.0 enters
//! Terminated after every error, as its state machine prescribes.
//!
//! Every entry runs inside `catch_unwind`, so no panic ever crosses into C.

pub(crate) mod access;
mod arguments;
pub(crate) mod fmu_state;
pub(crate) mod lifecycle;
pub(crate) mod stepping;

pub(crate) use arguments::{c_str, c_str_argument, slice, slice_mut, BadString};

use std::cell::{Cell, UnsafeCell};
use std::ffi::CString;
use std::marker::PhantomData;
use std::os::raw::c_void;
use std::panic::{catch_unwind, AssertUnwindSafe};

use model_description::{Causality, ModelInfo, Value, ValueType, Variable, VariableGroup};

use crate::logger::{Log, Logger};
use crate::snapshot::{Snapshot, StoredState};
use crate::standard::{Call, Outcome, Standard, Status};
use crate::state_machine::State;
use crate::values::Values;
use crate::FmuModel;

/// What the layer knows about a model once per process: its table, the tokens an
/// importer must pass to instantiate it, and FMI 3.0's independent variable.
pub struct Description {
    pub info: ModelInfo,
    /// FMI 2.0's GUID.
    pub guid: String,
    /// FMI 3.0's instantiationToken.
    pub instantiation_token: String,
    /// FMI 3.0's independent variable `time`, after the model's own variables.
    pub time: Variable,
    /// Why the table is unusable, if it is (reported at instantiation).
    pub defect: Option<String>,
}

/// The tokens of a model's descriptions, digests of their text that are fixed when the
/// FMU is built: the FMU's build script computes them from the declaration (see
/// [`crate::build`]) and the shared library only compares them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Tokens {
    /// `guid` of the FMI 2.0 modelDescription.xml.
    pub guid: &'static str,
    /// `instantiationToken` of the FMI 3.0 modelDescription.xml.
    pub instantiation_token: &'static str,
}

impl Description {
    /// The description with tokens fixed at build time: nothing of the model description
    /// is written at run time, and the table is not checked again (the build script
    /// refused to build a library from a table with a defect, [`crate::build::library`]).
    pub fn new(info: ModelInfo, tokens: Tokens) -> Self {
        let time = model_description::xml3::time_variable(&info);
        Description {
            info,
            guid: tokens.guid.to_string(),
            instantiation_token: tokens.instantiation_token.to_string(),
            time,
            defect: None,
        }
    }

    /// The description with its tokens computed now from the table, by writing the
    /// model descriptions and hashing them: for build scripts, packers and tests.
    pub fn computed(info: ModelInfo) -> Self {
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
        let instantiation_token = model_description::instantiation_token(&info);
        let time = model_description::xml3::time_variable(&info);
        Description { info, guid, instantiation_token, time, defect }
    }
}

/// The first word of every instance of model `M` under standard `S`: a digest of what
/// tells models (and versions of one model) apart, the standard, the model identifier,
/// every variable's name and type, and the instance's size, computed at compile time. A
/// pointer to another FMU's instance, or to an instance of the same model created through
/// the other standard's functions, has another tag and is refused after reading that one
/// word; a freed instance has its tag cleared.
pub const fn instance_tag<M: FmuModel, S: Standard>() -> u64 {
    const fn mix(mut hash: u64, bytes: &[u8]) -> u64 {
        let mut i = 0;
        while i < bytes.len() {
            hash = (hash ^ bytes[i] as u64).wrapping_mul(0x100_0000_01b3);
            i += 1;
        }
        (hash ^ 0xff).wrapping_mul(0x100_0000_01b3)
    }
    let mut hash = mix(0xcbf2_9ce4_8422_2325, b"pneumatic-fmu instance");
    hash = mix(hash, S::TAG);
    hash = mix(hash, M::ABOUT.model_identifier.as_bytes());
    let groups = [M::Inputs::SPECS, M::Outputs::SPECS, M::Parameters::SPECS];
    let mut g = 0;
    while g < groups.len() {
        let mut i = 0;
        while i < groups[g].len() {
            hash = mix(hash, groups[g][i].name.as_bytes());
            hash = mix(hash, &[groups[g][i].value_type as u8]);
            i += 1;
        }
        g += 1;
    }
    hash = mix(hash, &(std::mem::size_of::<Component<M, S>>() as u64).to_le_bytes());
    hash | 1 // never the cleared tag 0
}

/// What an instance pointer of this FMU (`fmi2Component`, `fmi3Instance`) points to: a
/// header the layer checks before it touches anything else, and the instance itself.
///
/// `tag` comes first (`repr(C)`), so any pointer to an instance of any FMU built with this
/// layer can be told apart by its first word. `running` is the call-in-progress guard: a
/// call that arrives while another one runs on the same instance (from inside one of its
/// callbacks, the logger) is refused with a message instead of aliasing, or freeing, the
/// instance under the running call. The logger sits beside the instance, not in it, so
/// that refusal can still be logged.
#[repr(C)]
pub struct Component<M: FmuModel, S: Standard> {
    tag: u64,
    running: Cell<Option<S::Function>>,
    logger: Logger,
    instance: UnsafeCell<Instance<M, S>>,
}

impl<M: FmuModel, S: Standard> Component<M, S> {
    const TAG: u64 = instance_tag::<M, S>();

    pub(crate) fn new(logger: Logger, instance: Instance<M, S>) -> Self {
        Component { tag: Self::TAG, running: Cell::new(None), logger, instance: UnsafeCell::new(instance) }
    }

    /// The component behind a pointer from the importer: NULL and pointers whose first word
    /// is not this model's tag (another FMU's instance, a freed one) are refused.
    ///
    /// # Safety
    /// `component` must be NULL or point to at least 8 readable bytes (an instance of some
    /// FMU, live or freed by this one).
    unsafe fn from_ptr<'a>(component: *mut c_void) -> Option<&'a Component<M, S>> {
        if component.is_null() {
            return None;
        }
        // SAFETY: the caller guarantees one readable word; it is only read, unaligned, so a
        // foreign instance of any layout is not touched beyond it.
        let tag = unsafe { (component as *const u64).read_unaligned() };
        // SAFETY: the tag is this model's, so the pointer is one of our live boxes (a freed
        // one has tag 0). Only shared references to the component are ever made; the
        // instance inside is reached through `running`.
        (tag == Self::TAG).then(|| unsafe { &*(component as *const Component<M, S>) })
    }

    /// Clears the tag before the memory is released, so a stale pointer is refused in
    /// practice (calling a freed instance is still the importer's undefined behaviour).
    pub(crate) fn clear_tag(&mut self) {
        self.tag = 0;
    }

    /// The instance, for a call the guard admitted.
    ///
    /// # Safety
    /// `running` must be set by the caller (no other reference to the instance exists).
    #[allow(clippy::mut_from_ref)]
    unsafe fn instance(&self) -> &mut Instance<M, S> {
        // SAFETY: the caller's contract: one call at a time holds this reference.
        unsafe { &mut *self.instance.get() }
    }
}

/// One FMU instance (inside its [`Component`]).
pub struct Instance<M: FmuModel, S: Standard> {
    description: &'static Description,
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
    /// Keeps the strings returned by fmi2GetString / fmi3GetString alive until the next call.
    returned_strings: Vec<CString>,
    standard: PhantomData<S>,
}

/// How a call failed; see the module comment for the policy.
pub enum Failure {
    Refused(String),
    Failed(String),
    Discard(String),
}

pub(crate) type CallResult = Result<Status, Failure>;

pub(crate) fn refused<T>(message: impl Into<String>) -> Result<T, Failure> {
    Err(Failure::Refused(message.into()))
}

/// Tolerance for matching a communication point to the instance's time: masters add
/// step sizes in floating point, so allow a few ulps of drift relative to the time.
pub(crate) fn time_tolerance(t: f64) -> f64 {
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

/// Runs `body` for a live instance after the call-in-progress guard and the state-machine
/// check, turning failures and panics into a status and a log line that names the
/// function. The guard stays set until the outcome has been logged, so a call made from
/// inside the logger callback is refused as well.
///
/// # Safety
/// `component` must be NULL or a pointer to at least 8 readable bytes: an instance of this
/// FMU that has not been freed, or an instance of another FMU (which is refused).
pub(crate) unsafe fn with_instance<M: FmuModel, S: Standard>(
    component: *mut c_void,
    function: S::Function,
    body: impl FnOnce(&mut Instance<M, S>, &Logger) -> CallResult,
) -> Status {
    // SAFETY: the caller's contract.
    let Some(component) = (unsafe { Component::<M, S>::from_ptr(component) }) else {
        return Status::Error;
    };
    if let Some(outer) = component.running.get() {
        component.logger.error(&format!(
            "{}: refused: called while {} is still running on this instance (from inside one of its callbacks); call it after that call has returned",
            function.name(),
            outer.name()
        ));
        return Status::Error;
    }
    component.running.set(Some(function));
    // SAFETY: `running` is set, so this is the only reference to the instance.
    let status = run(unsafe { component.instance() }, &component.logger, function, body);
    component.running.set(None);
    status
}

fn run<M: FmuModel, S: Standard>(
    instance: &mut Instance<M, S>,
    logger: &Logger,
    function: S::Function,
    body: impl FnOnce(&mut Instance<M, S>, &Logger) -> CallResult,
) -> Status {
    let state = instance.state;
    if !function.allowed_in(state) {
        let why = function.unsupported().map_or_else(String::new, |reason| format!(" ({reason})"));
        logger.error(&format!(
            "{}: illegal call sequence: not allowed in state {}{why}",
            function.name(),
            S::state_name(state)
        ));
        instance.state = S::state_after(state, Outcome::IllegalCall);
        return Status::Error;
    }
    let outcome = catch_unwind(AssertUnwindSafe(|| body(&mut *instance, logger)));
    match outcome {
        Ok(Ok(status)) => status,
        Ok(Err(Failure::Refused(message))) => {
            instance.state = S::state_after(instance.state, Outcome::Refused);
            logger.error(&format!("{}: {message}", function.name()));
            Status::Error
        }
        Ok(Err(Failure::Failed(message))) => {
            instance.state = S::state_after(instance.state, Outcome::Failed);
            logger.error(&format!("{}: {message}", function.name()));
            Status::Error
        }
        Ok(Err(Failure::Discard(message))) => {
            logger.log(Status::Discard, "logStatusDiscard", &format!("{}: {message}", function.name()));
            Status::Discard
        }
        Err(payload) => {
            instance.state = S::state_after(instance.state, Outcome::Panic);
            logger.error(&format!(
                "{}: internal error (panic: {}); the instance is now in the {} state, {}",
                function.name(),
                panic_message(payload.as_ref()),
                S::state_name(instance.state),
                "reset or free it"
            ));
            Status::Error
        }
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

impl<M: FmuModel, S: Standard> Instance<M, S> {
    /// The instance's time: the start time before the first step, then the end of the last.
    pub(crate) fn time(&self) -> f64 {
        self.time
    }

    pub(crate) fn new(description: &'static Description) -> Self {
        Instance {
            description,
            state: State::Instantiated,
            values: Values::from_start(&description.info),
            model: None,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            outputs_fresh: false,
            stored_states: Vec::new(),
            returned_strings: Vec::new(),
            standard: PhantomData,
        }
    }

    /// Inlined into every get and set (a lookup per value reference); the refusal is
    /// formatted out of line.
    #[inline(always)]
    fn variable(&self, vr: u32, expected: ValueType) -> Result<&'static Variable, Failure> {
        let description: &'static Description = self.description;
        match description.info.variables.get(vr as usize) {
            Some(variable) if variable.value_type == expected => Ok(variable),
            None if S::independent_value_reference(description) == Some(vr)
                && description.time.value_type == expected =>
            {
                Ok(&description.time)
            }
            found => Err(variable_refusal::<S>(description, vr, found, expected)),
        }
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
                "{} ({:?} {:?}) cannot be set in state {}",
                variable.name,
                variable.variability,
                variable.causality,
                S::state_name(self.state)
            ))
        }
    }

    /// Refuses what the XML excludes: non-finite Reals and numbers outside `[min, max]`.
    /// An open end of a parameter's range is refused by the model at initialisation.
    /// Inlined (a check per value set); the refusal is formatted out of line.
    #[inline(always)]
    fn check_value(&self, variable: &Variable, value: &Value) -> Result<(), Failure> {
        let (number, finite) = match value {
            Value::Real(x) => (*x, x.is_finite()),
            Value::Integer(i) => (*i as f64, true),
            _ => return Ok(()),
        };
        if finite && variable.range.within_declared(number) {
            Ok(())
        } else {
            Err(value_refusal(variable, number, finite))
        }
    }

    /// Checks the whole batch first so a refused call changes nothing.
    fn set_values(
        &mut self,
        vrs: &[u32],
        values: impl Fn(usize) -> Value,
        expected: ValueType,
        logger: &Logger,
    ) -> CallResult {
        let mut retunes = false;
        for (i, &vr) in vrs.iter().enumerate() {
            let variable = self.variable(vr, expected)?;
            self.check_settable(variable)?;
            self.check_value(variable, &values(i))?;
            retunes |= variable.causality == Causality::Parameter && self.state == State::StepComplete;
        }
        if retunes {
            return self.retune(vrs, values, logger);
        }
        for (i, &vr) in vrs.iter().enumerate() {
            self.values.put(vr, values(i));
        }
        if !vrs.is_empty() {
            self.outputs_fresh = false;
        }
        Ok(Status::Ok)
    }

    /// Tunable parameters set in step mode (the batch passed the checks of `set_values`):
    /// the model checks the whole new parameter set and takes it from its next step on; if
    /// it refuses, the previous values go back into the store, so the call changes nothing.
    fn retune(&mut self, vrs: &[u32], values: impl Fn(usize) -> Value, logger: &Logger) -> CallResult {
        let previous: Vec<Value> = vrs.iter().map(|&vr| self.values.get(vr).cloned().expect("checked")).collect();
        for (i, &vr) in vrs.iter().enumerate() {
            self.values.put(vr, values(i));
        }
        let outcome = M::Parameters::read(&self.values, first_parameter::<M>()).map_err(|e| e.to_string()).and_then(
            |parameters| match self.model.as_mut() {
                Some(model) => model.retune(parameters, &Log::new(logger)),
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
        Ok(Status::Ok)
    }

    /// The model's inputs as they are set now.
    fn inputs(&self) -> Result<M::Inputs, Failure> {
        M::Inputs::read(&self.values, 0).map_err(|e| Failure::Failed(format!("input {e}")))
    }

    /// A model built from the current parameters and inputs (an `Err` names the
    /// parameter that does not fit and its allowed range), with outputs that are all
    /// within their declared ranges (finite).
    fn build_model(&self, logger: &Logger) -> Result<(M, M::Outputs), Failure> {
        let parameters =
            M::Parameters::read(&self.values, first_parameter::<M>()).map_err(|e| Failure::Refused(e.to_string()))?;
        let model =
            M::initialize(parameters, &self.inputs()?, self.start_time, &Log::new(logger)).map_err(Failure::Refused)?;
        let outputs = checked_outputs(&model).map_err(|e| {
            Failure::Refused(format!("with these parameters the initial output {e}; check the parameters"))
        })?;
        Ok((model, outputs))
    }

    #[inline(always)]
    fn write_outputs(values: &mut Values, outputs: &M::Outputs) {
        outputs.write(values, first_output::<M>());
    }

    /// In initialization mode (and, in FMI 3.0, when instantiated) outputs are computed on
    /// demand from the current parameters.
    fn refresh_outputs(&mut self, logger: &Logger) -> Result<(), Failure> {
        let on_demand = self.state == State::InitializationMode
            || (S::OUTPUTS_WHEN_INSTANTIATED && self.state == State::Instantiated);
        if on_demand && !self.outputs_fresh {
            let (_, outputs) = self.build_model(logger)?;
            Self::write_outputs(&mut self.values, &outputs);
            self.outputs_fresh = true;
        }
        Ok(())
    }

    /// Checks the value references; in initialization mode computes the outputs first if
    /// any requested variable is one (parameters and inputs are read back as set, even
    /// while they do not fit together yet).
    fn get_values(&mut self, vrs: &[u32], expected: ValueType, logger: &Logger) -> Result<(), Failure> {
        let mut needs_outputs = false;
        for &vr in vrs {
            let variable = self.variable(vr, expected)?;
            needs_outputs |=
                matches!(variable.causality, Causality::Output | Causality::CalculatedParameter | Causality::Local);
        }
        if needs_outputs {
            self.refresh_outputs(logger)?;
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
    /// section 2.1.8, FMI 3.0 section 2.2.6.6), anything else gets a new state owned by
    /// this instance.
    ///
    /// # Safety
    /// `state` must be a valid pointer to an FMU state slot (`fmi2FMUstate*`, `fmi3FMUState*`).
    unsafe fn store(&mut self, state: *mut *mut c_void, snapshot: Snapshot<M>) {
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
                *state = stored as *mut c_void;
            }
        }
    }

    fn owns(&self, state: *mut c_void) -> bool {
        !state.is_null() && self.stored_states.contains(&(state as *mut StoredState<M>))
    }

    /// The FMU state `state` if this instance handed it out and has not freed it. The
    /// state is a box of its own, so the reference does not borrow the instance.
    ///
    /// # Safety
    /// No other reference to this FMU state may be alive while the returned one is used.
    unsafe fn stored<'a>(&self, state: *mut c_void) -> Result<&'a mut StoredState<M>, Failure> {
        if !self.owns(state) {
            return refused("the FMUstate was not created by this instance (or was freed)");
        }
        // SAFETY: `owns` found the pointer among the live boxes of this instance; the
        // caller guarantees it is not referenced elsewhere.
        Ok(unsafe { &mut *(state as *mut StoredState<M>) })
    }

    /// Back to the state right after instantiation: start values, no model, time 0.
    pub(crate) fn reset(&mut self) {
        self.state = State::Instantiated;
        self.values = Values::from_start(&self.description.info);
        self.model = None;
        self.time = 0.0;
        self.start_time = 0.0;
        self.stop_time = None;
        self.outputs_fresh = false;
    }
}

/// The model's outputs, if every one is within its declared range (finite); else the
/// first that is not, as [`output_refusal`] describes it.
fn checked_outputs<M: FmuModel>(model: &M) -> Result<M::Outputs, String> {
    let outputs = model.outputs();
    match outputs.check_ranges() {
        Ok(()) => Ok(outputs),
        Err(e) => Err(output_refusal(e)),
    }
}

/// Whether every Real of `group` is finite: each is written to a sink that adds up
/// `x - x`, which is 0 for a finite number and NaN for NaN and the infinities. Two
/// instructions per Real and no branch, for the check after every doStep; which
/// output it is, and its declared range, are found only when it fails.
#[inline(always)]
fn all_finite<G: VariableGroup>(group: &G) -> bool {
    struct Finiteness(f64);
    impl model_description::ValueSink for Finiteness {
        #[inline(always)]
        #[allow(clippy::eq_op)] // x - x is the test: 0 when finite, NaN when not
        fn set_real(&mut self, _: u32, x: f64) {
            self.0 += x - x;
        }
        fn set_integer(&mut self, _: u32, _: i32) {}
        fn set_boolean(&mut self, _: u32, _: bool) {}
        fn set_string(&mut self, _: u32, _: &str) {}
    }
    let mut sum = Finiteness(0.0);
    group.write(&mut sum, 0);
    sum.0 == 0.0
}

/// `name = value would not be a finite number in its allowed range ...`. Out of line: on
/// the path of every doStep only the range comparisons remain.
#[cold]
#[inline(never)]
fn output_refusal(e: model_description::range::ParamError) -> String {
    format!(
        "{} = {} would not be a finite number in its allowed {}",
        e.name,
        model_description::range::FmtValue(e.value),
        e.allowed
    )
}

/// The instance's current state, for tests of the state machine (None for NULL, foreign
/// and freed pointers, and while a call is running on the instance).
///
/// # Safety
/// `component` must be NULL or a pointer to at least 8 readable bytes (see
/// [`with_instance`]).
pub unsafe fn state_of<M: FmuModel, S: Standard>(component: *mut c_void) -> Option<State> {
    // SAFETY: the caller's contract.
    let component = unsafe { Component::<M, S>::from_ptr(component) }?;
    if component.running.get().is_some() {
        return None;
    }
    // SAFETY: no call is running, so nothing else references the instance; it is only read.
    Some(unsafe { (*component.instance.get()).state })
}

/// Why `vr` is refused for a get or set of type `expected`: unknown, or of another type
/// (`found`, or the independent variable's).
#[cold]
#[inline(never)]
fn variable_refusal<S: Standard>(
    description: &'static Description,
    vr: u32,
    found: Option<&'static Variable>,
    expected: ValueType,
) -> Failure {
    let found = found.or((S::independent_value_reference(description) == Some(vr)).then_some(&description.time));
    Failure::Refused(match found {
        None => {
            let last = S::independent_value_reference(description)
                .unwrap_or(description.info.variables.len().saturating_sub(1) as u32);
            format!("unknown value reference {vr} (this FMU has 0..{last})")
        }
        Some(variable) => format!(
            "value reference {vr} is {} of type {}, not {}",
            variable.name,
            S::type_name(variable.value_type),
            S::type_name(expected)
        ),
    })
}

/// Why `number` is refused for `variable`: not finite, or outside its declared range.
#[cold]
#[inline(never)]
fn value_refusal(variable: &Variable, number: f64, finite: bool) -> Failure {
    Failure::Refused(if finite {
        format!("{} = {number} is outside the allowed range {}", variable.name, variable.range_text())
    } else {
        format!("{} = {number} is not a finite number; allowed range {}", variable.name, variable.range_text())
    })
}
