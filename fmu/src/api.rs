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

use std::ffi::{CStr, CString};
use std::os::raw::{c_char, c_int};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr;

use model_description::{Causality, ModelInfo, Value, ValueType, Variable};

use crate::ffi::*;
use crate::logger::{Log, Logger};
use crate::snapshot::{self, Snapshot, StoredState};
use crate::state_machine::{Function, State};
use crate::values::Values;
use crate::FmuModel;

/// What a model needs the layer to know once per process: its table and GUID.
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
unsafe fn with_instance<M: FmuModel>(
    component: fmi2Component,
    function: Function,
    body: impl FnOnce(&mut Instance<M>) -> CallResult,
) -> fmi2Status {
    let Some(instance) = instance_from(component) else {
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
    let instance = &mut *(component as *mut Instance<M>);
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
unsafe fn instance_from<'a, M: FmuModel>(component: fmi2Component) -> Option<&'a mut Instance<M>> {
    if component.is_null() {
        return None;
    }
    let instance = &mut *(component as *mut Instance<M>);
    (instance.magic == INSTANCE_MAGIC).then_some(instance)
}

unsafe fn c_str<'a>(s: fmi2String) -> Option<&'a str> {
    if s.is_null() {
        None
    } else {
        CStr::from_ptr(s).to_str().ok()
    }
}

/// A C array argument: null is only acceptable when it is empty.
unsafe fn slice<'a, T>(p: *const T, n: usize, what: &str) -> Result<&'a [T], Failure> {
    if n == 0 {
        Ok(&[])
    } else if p.is_null() {
        refused(format!("{what} is NULL but {n} elements were announced"))
    } else {
        Ok(std::slice::from_raw_parts(p, n))
    }
}

unsafe fn slice_mut<'a, T>(p: *mut T, n: usize, what: &str) -> Result<&'a mut [T], Failure> {
    if n == 0 {
        Ok(&mut [])
    } else if p.is_null() {
        refused(format!("{what} is NULL but {n} elements were announced"))
    } else {
        Ok(std::slice::from_raw_parts_mut(p, n))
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
        if variable.min.is_some_and(|m| number < m) || variable.max.is_some_and(|m| number > m) {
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
        for (i, &vr) in vrs.iter().enumerate() {
            let variable = self.variable(vr, expected)?;
            self.check_settable(variable)?;
            self.check_value(variable, &values(i))?;
        }
        for (i, &vr) in vrs.iter().enumerate() {
            self.values.put(vr, values(i));
        }
        if !vrs.is_empty() {
            self.outputs_fresh = false;
        }
        Ok(fmi2Status::fmi2OK)
    }

    /// In initialization mode outputs are computed on demand from the current parameters.
    fn refresh_outputs(&mut self) -> Result<(), Failure> {
        if self.state == State::InitializationMode && !self.outputs_fresh {
            let model = M::initialize(&self.values, self.start_time, &self.log()).map_err(Failure::Refused)?;
            model.write_outputs(&mut self.values);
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

    fn owns(&self, state: fmi2FMUstate) -> bool {
        !state.is_null() && self.stored_states.contains(&(state as *mut StoredState<M>))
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

pub fn types_platform() -> *const c_char {
    c"default".as_ptr()
}

pub fn version() -> *const c_char {
    c"2.0".as_ptr()
}

/// # Safety
/// Pointer arguments must be valid C strings or NULL, `functions` a valid struct or NULL.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate<M: FmuModel>(
    description: &'static Description,
    instance_name: fmi2String,
    fmu_type: c_int,
    guid: fmi2String,
    _resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        if functions.is_null() {
            return ptr::null_mut();
        }
        let functions = &*functions;
        let name = c_str(instance_name).unwrap_or("");
        let logger = Logger::new(
            functions.logger,
            functions.componentEnvironment,
            if name.is_empty() { "?" } else { name },
            logging_on != fmi2False,
        );
        let fail = |message: String| {
            logger.error(&format!("fmi2Instantiate: {message}"));
            ptr::null_mut()
        };
        if instance_name.is_null() || name.is_empty() {
            return fail("the instance name is NULL or empty".into());
        }
        if fmu_type != fmi2CoSimulation {
            return fail(format!(
                "fmuType {fmu_type} requested, but {} is a Co-Simulation FMU only (fmi2CoSimulation = 1)",
                description.info.model_identifier
            ));
        }
        match c_str(guid) {
            Some(g) if g == description.guid => {}
            Some(g) => return fail(format!("GUID {g} does not match this FMU's GUID {}", description.guid)),
            None => return fail("the GUID is NULL".into()),
        }
        if let Some(defect) = &description.defect {
            return fail(format!("the model's variable table is invalid: {defect}"));
        }
        let instance = Box::new(Instance::<M> {
            magic: INSTANCE_MAGIC,
            description,
            logger,
            state: State::Instantiated,
            values: Values::from_start(&description.info),
            model: None,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            outputs_fresh: false,
            stored_states: Vec::new(),
            returned_strings: Vec::new(),
        });
        Box::into_raw(instance) as fmi2Component
    }));
    outcome.unwrap_or(ptr::null_mut())
}

/// # Safety
/// `component` must come from this FMU's `fmi2Instantiate` and not be freed yet.
pub unsafe fn free_instance<M: FmuModel>(component: fmi2Component) {
    let status = with_instance::<M>(component, Function::FreeInstance, |_| Ok(fmi2Status::fmi2OK));
    if status != fmi2Status::fmi2OK {
        return;
    }
    let _ = catch_unwind(AssertUnwindSafe(|| {
        let mut instance = Box::from_raw(component as *mut Instance<M>);
        for state in instance.stored_states.drain(..) {
            drop(Box::from_raw(state));
        }
        instance.magic = 0;
        drop(instance);
    }));
}

/// # Safety
/// `categories` must hold `n` valid C strings (or be NULL when `n` is 0).
pub unsafe fn set_debug_logging<M: FmuModel>(
    component: fmi2Component,
    on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    with_instance::<M>(component, Function::SetDebugLogging, |inst| {
        let raw = slice(categories, n, "categories")?;
        let mut names = Vec::with_capacity(n);
        for &c in raw {
            match c_str(c) {
                Some(name) => names.push(name.to_string()),
                None => return refused("a category is NULL or not UTF-8"),
            }
        }
        inst.logger.set_debug_logging(on != fmi2False, &names).map_err(Failure::Refused)?;
        Ok(fmi2Status::fmi2OK)
    })
}

/// # Safety
/// `component` must be a live instance.
pub unsafe fn setup_experiment<M: FmuModel>(
    component: fmi2Component,
    _tolerance_defined: fmi2Boolean,
    _tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> fmi2Status {
    with_instance::<M>(component, Function::SetupExperiment, |inst| {
        if !start_time.is_finite() {
            return refused(format!("startTime = {start_time} is not a finite number"));
        }
        let stop = (stop_time_defined != fmi2False).then_some(stop_time);
        if let Some(stop) = stop {
            if stop.is_nan() || stop < start_time {
                return refused(format!("stopTime = {stop} must not lie before startTime = {start_time}"));
            }
        }
        inst.start_time = start_time;
        inst.time = start_time;
        inst.stop_time = stop;
        inst.outputs_fresh = false;
        Ok(fmi2Status::fmi2OK)
    })
}

/// # Safety
/// `component` must be a live instance.
pub unsafe fn enter_initialization_mode<M: FmuModel>(component: fmi2Component) -> fmi2Status {
    with_instance::<M>(component, Function::EnterInitializationMode, |inst| {
        inst.state = State::InitializationMode;
        inst.outputs_fresh = false;
        Ok(fmi2Status::fmi2OK)
    })
}

/// # Safety
/// `component` must be a live instance.
pub unsafe fn exit_initialization_mode<M: FmuModel>(component: fmi2Component) -> fmi2Status {
    with_instance::<M>(component, Function::ExitInitializationMode, |inst| {
        let model = M::initialize(&inst.values, inst.start_time, &inst.log()).map_err(Failure::Refused)?;
        model.write_outputs(&mut inst.values);
        inst.model = Some(model);
        inst.time = inst.start_time;
        inst.state = State::StepComplete;
        Ok(fmi2Status::fmi2OK)
    })
}

/// # Safety
/// `component` must be a live instance.
pub unsafe fn terminate<M: FmuModel>(component: fmi2Component) -> fmi2Status {
    with_instance::<M>(component, Function::Terminate, |inst| {
        inst.state = State::Terminated;
        Ok(fmi2Status::fmi2OK)
    })
}

/// # Safety
/// `component` must be a live instance.
pub unsafe fn reset<M: FmuModel>(component: fmi2Component) -> fmi2Status {
    with_instance::<M>(component, Function::Reset, |inst| {
        inst.reset();
        Ok(fmi2Status::fmi2OK)
    })
}

macro_rules! getter {
    ($name:ident, $c_type:ty, $value_type:expr, $function:expr, $extract:expr) => {
        /// # Safety
        /// The arrays must hold `n` elements (or be NULL when `n` is 0).
        pub unsafe fn $name<M: FmuModel>(
            component: fmi2Component,
            vr: *const fmi2ValueReference,
            n: usize,
            out: *mut $c_type,
        ) -> fmi2Status {
            with_instance::<M>(component, $function, |inst| {
                let vrs = slice(vr, n, "vr")?;
                let out = slice_mut(out, n, "value")?;
                inst.get_values(vrs, $value_type)?;
                for (o, &r) in out.iter_mut().zip(vrs) {
                    *o = $extract(&inst.values, r);
                }
                Ok(fmi2Status::fmi2OK)
            })
        }
    };
}

getter!(get_real, fmi2Real, ValueType::Real, Function::GetReal, |v: &Values, r| v.real(r));
getter!(get_integer, fmi2Integer, ValueType::Integer, Function::GetInteger, |v: &Values, r| v.integer(r));
getter!(get_boolean, fmi2Boolean, ValueType::Boolean, Function::GetBoolean, |v: &Values, r| if v.boolean(r) {
    fmi2True
} else {
    fmi2False
});

/// # Safety
/// The arrays must hold `n` elements (or be NULL when `n` is 0).
pub unsafe fn get_string<M: FmuModel>(
    component: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    out: *mut fmi2String,
) -> fmi2Status {
    with_instance::<M>(component, Function::GetString, |inst| {
        let vrs = slice(vr, n, "vr")?;
        let out = slice_mut(out, n, "value")?;
        inst.get_values(vrs, ValueType::String)?;
        inst.returned_strings.clear();
        for &r in vrs {
            let text = inst.values.string(r).replace('\0', "");
            inst.returned_strings.push(CString::new(text).expect("NULs removed"));
        }
        for (o, s) in out.iter_mut().zip(&inst.returned_strings) {
            *o = s.as_ptr();
        }
        Ok(fmi2Status::fmi2OK)
    })
}

macro_rules! setter {
    ($name:ident, $c_type:ty, $value_type:expr, $function:expr, $wrap:expr) => {
        /// # Safety
        /// The arrays must hold `n` elements (or be NULL when `n` is 0).
        pub unsafe fn $name<M: FmuModel>(
            component: fmi2Component,
            vr: *const fmi2ValueReference,
            n: usize,
            value: *const $c_type,
        ) -> fmi2Status {
            with_instance::<M>(component, $function, |inst| {
                let vrs = slice(vr, n, "vr")?;
                let values = slice(value, n, "value")?;
                inst.set_values(vrs, |i| $wrap(values[i]), $value_type)
            })
        }
    };
}

setter!(set_real, fmi2Real, ValueType::Real, Function::SetReal, Value::Real);
setter!(set_integer, fmi2Integer, ValueType::Integer, Function::SetInteger, Value::Integer);
setter!(set_boolean, fmi2Boolean, ValueType::Boolean, Function::SetBoolean, |b: fmi2Boolean| Value::Boolean(
    b != fmi2False
));

/// # Safety
/// The arrays must hold `n` elements (or be NULL when `n` is 0); strings valid or NULL.
pub unsafe fn set_string<M: FmuModel>(
    component: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    value: *const fmi2String,
) -> fmi2Status {
    with_instance::<M>(component, Function::SetString, |inst| {
        let vrs = slice(vr, n, "vr")?;
        let raw = slice(value, n, "value")?;
        let mut texts = Vec::with_capacity(n);
        for &s in raw {
            match c_str(s) {
                Some(t) => texts.push(t.to_string()),
                None => return refused("a string value is NULL or not UTF-8"),
            }
        }
        inst.set_values(vrs, |i| Value::String(texts[i].clone()), ValueType::String)
    })
}

/// # Safety
/// `state` must be a valid pointer to an `fmi2FMUstate` slot.
pub unsafe fn get_fmu_state<M: FmuModel>(component: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    with_instance::<M>(component, Function::GetFMUstate, |inst| {
        if state.is_null() {
            return refused("FMUstate pointer is NULL");
        }
        let snapshot = inst.snapshot();
        inst.store(state, snapshot);
        Ok(fmi2Status::fmi2OK)
    })
}

/// # Safety
/// `component` must be a live instance.
pub unsafe fn set_fmu_state<M: FmuModel>(component: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    with_instance::<M>(component, Function::SetFMUstate, |inst| {
        if !inst.owns(state) {
            return refused("the FMUstate was not created by this instance (or was freed)");
        }
        let stored = &*(state as *const StoredState<M>);
        inst.restore(&stored.snapshot);
        Ok(fmi2Status::fmi2OK)
    })
}

/// # Safety
/// `state` must be a valid pointer to an `fmi2FMUstate` slot.
pub unsafe fn free_fmu_state<M: FmuModel>(component: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    with_instance::<M>(component, Function::FreeFMUstate, |inst| {
        if state.is_null() || (*state).is_null() {
            return Ok(fmi2Status::fmi2OK);
        }
        if !inst.owns(*state) {
            return refused("the FMUstate was not created by this instance (or was freed already)");
        }
        let p = *state as *mut StoredState<M>;
        inst.stored_states.retain(|&s| s != p);
        drop(Box::from_raw(p));
        *state = ptr::null_mut();
        Ok(fmi2Status::fmi2OK)
    })
}

/// # Safety
/// `size` must be a valid pointer.
pub unsafe fn serialized_fmu_state_size<M: FmuModel>(
    component: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    with_instance::<M>(component, Function::SerializedFMUstateSize, |inst| {
        if size.is_null() {
            return refused("size pointer is NULL");
        }
        if !inst.owns(state) {
            return refused("the FMUstate was not created by this instance (or was freed)");
        }
        let stored = &mut *(state as *mut StoredState<M>);
        let bytes = snapshot::serialize(&stored.snapshot, &inst.description.guid).map_err(Failure::Refused)?;
        *size = bytes.len();
        stored.serialized = Some(bytes);
        Ok(fmi2Status::fmi2OK)
    })
}

/// # Safety
/// `bytes` must hold `size` writable bytes.
pub unsafe fn serialize_fmu_state<M: FmuModel>(
    component: fmi2Component,
    state: fmi2FMUstate,
    bytes: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    with_instance::<M>(component, Function::SerializeFMUstate, |inst| {
        if !inst.owns(state) {
            return refused("the FMUstate was not created by this instance (or was freed)");
        }
        let stored = &mut *(state as *mut StoredState<M>);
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
        let out = slice_mut(bytes.cast::<u8>(), serialized.len(), "serializedState")?;
        out.copy_from_slice(&serialized);
        stored.serialized = Some(serialized);
        Ok(fmi2Status::fmi2OK)
    })
}

/// # Safety
/// `bytes` must hold `size` readable bytes, `state` be a valid pointer.
pub unsafe fn deserialize_fmu_state<M: FmuModel>(
    component: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    with_instance::<M>(component, Function::DeSerializeFMUstate, |inst| {
        if state.is_null() {
            return refused("FMUstate pointer is NULL");
        }
        let buffer = slice(bytes.cast::<u8>(), size, "serializedState")?;
        let snapshot: Snapshot<M> = snapshot::deserialize(buffer, &inst.description.guid).map_err(Failure::Refused)?;
        if snapshot.values.len() != inst.values.len() {
            return refused("serialized FMU state does not match this FMU's variable table");
        }
        inst.store(state, snapshot);
        Ok(fmi2Status::fmi2OK)
    })
}

/// # Safety
/// `component` must be a live instance.
pub unsafe fn get_directional_derivative<M: FmuModel>(component: fmi2Component) -> fmi2Status {
    with_instance::<M>(component, Function::GetDirectionalDerivative, |_| {
        refused("directional derivatives are not provided (providesDirectionalDerivative=\"false\")")
    })
}

/// # Safety
/// `component` must be a live instance.
pub unsafe fn set_real_input_derivatives<M: FmuModel>(component: fmi2Component) -> fmi2Status {
    with_instance::<M>(component, Function::SetRealInputDerivatives, |_| {
        refused("input derivatives are not used (canInterpolateInputs=\"false\")")
    })
}

/// # Safety
/// `component` must be a live instance.
pub unsafe fn get_real_output_derivatives<M: FmuModel>(component: fmi2Component) -> fmi2Status {
    with_instance::<M>(component, Function::GetRealOutputDerivatives, |_| {
        refused("output derivatives are not provided (maxOutputDerivativeOrder=\"0\")")
    })
}

/// # Safety
/// `component` must be a live instance.
pub unsafe fn do_step<M: FmuModel>(
    component: fmi2Component,
    t: fmi2Real,
    h: fmi2Real,
    _no_set_prior: fmi2Boolean,
) -> fmi2Status {
    with_instance::<M>(component, Function::DoStep, |inst| {
        if !h.is_finite() || h <= 0.0 {
            return refused(format!("communicationStepSize = {h} must be a finite number > 0"));
        }
        if !t.is_finite() || (t - inst.time).abs() > time_tolerance(inst.time) {
            return refused(format!(
                "currentCommunicationPoint = {t} does not match the instance's time {} (tolerance {:e})",
                inst.time,
                time_tolerance(inst.time)
            ));
        }
        // t may differ from the instance's time by the tolerance; the time follows the
        // master's clock (t + h), so it does not drift from it over millions of steps. A
        // model must therefore accept a t slightly before its own time.
        let end = t + h;
        if let Some(stop) = inst.stop_time {
            if end > stop + time_tolerance(stop) {
                return refused(format!("step to {end} would pass stopTime = {stop} given in fmi2SetupExperiment"));
            }
        }
        let Some(model) = inst.model.as_mut() else {
            return Err(Failure::Failed("no model is initialized".into()));
        };
        let log = Log::new(&inst.logger);
        model.do_step(&inst.values, t, h, &log).map_err(|e| match e {
            crate::StepError::Refused(message) => Failure::Refused(message),
            crate::StepError::Failed(message) => Failure::Failed(message),
        })?;
        model.write_outputs(&mut inst.values);
        inst.time = end;
        Ok(fmi2Status::fmi2OK)
    })
}

/// # Safety
/// `component` must be a live instance.
pub unsafe fn cancel_step<M: FmuModel>(component: fmi2Component) -> fmi2Status {
    // Allowed only in StepInProgress, which synchronous stepping never enters, so the
    // state-machine check answers every call.
    with_instance::<M>(component, Function::CancelStep, |_| Ok(fmi2Status::fmi2OK))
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
type StatusAnswer<M, T> = (c_int, fn(&Instance<M>) -> T);

/// A status query: `reports` is the one kind this function answers (if any) and how; every
/// other kind is "not available" (fmi2Discard), as synchronous stepping has nothing pending.
unsafe fn status_query<M: FmuModel, T>(
    component: fmi2Component,
    function: Function,
    kind: c_int,
    value: *mut T,
    reports: Option<StatusAnswer<M, T>>,
) -> fmi2Status {
    with_instance::<M>(component, function, |inst| match reports {
        Some((reported, answer)) if kind == reported => {
            if value.is_null() {
                return refused("value pointer is NULL");
            }
            *value = answer(inst);
            Ok(fmi2Status::fmi2OK)
        }
        _ => no_such_status(function.name(), kind),
    })
}

/// # Safety
/// `value` must be a valid pointer.
pub unsafe fn get_status<M: FmuModel>(component: fmi2Component, kind: c_int, value: *mut c_int) -> fmi2Status {
    status_query::<M, c_int>(component, Function::GetStatus, kind, value, None)
}

/// # Safety
/// `value` must be a valid pointer.
pub unsafe fn get_real_status<M: FmuModel>(component: fmi2Component, kind: c_int, value: *mut fmi2Real) -> fmi2Status {
    status_query::<M, fmi2Real>(
        component,
        Function::GetRealStatus,
        kind,
        value,
        Some((fmi2LastSuccessfulTime, |i| i.time)),
    )
}

/// # Safety
/// `value` must be a valid pointer.
pub unsafe fn get_integer_status<M: FmuModel>(
    component: fmi2Component,
    kind: c_int,
    value: *mut fmi2Integer,
) -> fmi2Status {
    status_query::<M, fmi2Integer>(component, Function::GetIntegerStatus, kind, value, None)
}

/// # Safety
/// `value` must be a valid pointer.
pub unsafe fn get_boolean_status<M: FmuModel>(
    component: fmi2Component,
    kind: c_int,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    // The models never ask the master to end the simulation.
    status_query::<M, fmi2Boolean>(
        component,
        Function::GetBooleanStatus,
        kind,
        value,
        Some((fmi2Terminated, |_| fmi2False)),
    )
}

/// # Safety
/// `value` must be a valid pointer.
pub unsafe fn get_string_status<M: FmuModel>(
    component: fmi2Component,
    kind: c_int,
    value: *mut fmi2String,
) -> fmi2Status {
    status_query::<M, fmi2String>(component, Function::GetStringStatus, kind, value, None)
}

/// The instance's current state, for tests of the state machine.
///
/// # Safety
/// `component` must be a live instance or NULL.
pub unsafe fn state_of<M: FmuModel>(component: fmi2Component) -> Option<State> {
    instance_from::<M>(component).map(|i| i.state)
}
