//! Creating, initialising, terminating, resetting and freeing an instance: the checks and
//! transitions both standards share. Their C entry points decode the arguments (FMI 2.0
//! sets the experiment up in fmi2SetupExperiment, FMI 3.0 in fmi3EnterInitializationMode).

use std::os::raw::{c_char, c_void};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr;

use super::{
    c_str, c_str_argument, refused, slice, with_instance, BadString, Component, Description, Failure, Instance,
};
use crate::logger::Logger;
use crate::standard::{Standard, Status};
use crate::state_machine::State;
use crate::FmuModel;

/// The instance name an instantiate function received, for logging its refusal: a name
/// that is not UTF-8 is refused, but the refusal is still logged under it.
///
/// # Safety
/// `instance_name` must be NULL or a C string.
pub(crate) unsafe fn logged_name(instance_name: *const c_char) -> String {
    // SAFETY: the caller's contract.
    match unsafe { c_str(instance_name) } {
        Ok(n) if !n.is_empty() => n.to_string(),
        // SAFETY: not NULL here (NULL gives `BadString::Null`).
        Err(BadString::NotUtf8) => unsafe { std::ffi::CStr::from_ptr(instance_name) }.to_string_lossy().into_owned(),
        _ => "?".to_string(),
    }
}

/// A new instance after the checks both standards make (`extra`, the standard's own
/// checks of its further arguments, runs after the name and before the token): a non-empty
/// UTF-8 name, the token of this FMU, a usable table. A refusal is logged through `logger`
/// (as `function: message`) and gives NULL; so does a panic.
///
/// # Safety
/// `instance_name` and `token` must be NULL or C strings.
pub(crate) unsafe fn instantiate<M: FmuModel, S: Standard>(
    function: &str,
    description: &'static Description,
    logger: Logger,
    instance_name: *const c_char,
    token: *const c_char,
    extra: impl FnOnce() -> Result<(), String>,
) -> *mut c_void {
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        let fail = |message: String| {
            logger.error(&format!("{function}: {message}"));
            ptr::null_mut()
        };
        // SAFETY: NULL or a C string (the caller's contract).
        match unsafe { c_str(instance_name) } {
            Ok("") => return fail("the instance name is empty".into()),
            Ok(_) => {}
            Err(BadString::Null) => return fail("the instance name is NULL".into()),
            Err(BadString::NotUtf8) => return fail("the instance name is not valid UTF-8".into()),
        }
        if let Err(message) = extra() {
            return fail(message);
        }
        let (name, expected) = (S::TOKEN_NAME, S::token(description));
        // SAFETY: NULL or a C string (the caller's contract).
        match unsafe { c_str(token) } {
            Ok(t) if t == expected => {}
            Ok(t) => return fail(format!("{name} {t} does not match this FMU's {name} {expected}")),
            Err(BadString::Null) => return fail(format!("the {name} is NULL")),
            Err(BadString::NotUtf8) => {
                return fail(format!("the {name} is not valid UTF-8 (this FMU's {name} is {expected})"))
            }
        }
        if let Some(defect) = &description.defect {
            return fail(format!("the model's variable table is invalid: {defect}"));
        }
        let component = Box::new(Component::<M, S>::new(logger, Instance::new(description)));
        Box::into_raw(component) as *mut c_void
    }));
    outcome.unwrap_or(ptr::null_mut())
}

/// # Safety
/// `component` must come from this FMU's instantiate function and not be freed yet.
pub(crate) unsafe fn free_instance<M: FmuModel, S: Standard>(component: *mut c_void, function: S::Function) {
    // SAFETY: the caller's contract. A refused call (a foreign pointer, a call from inside
    // one of the instance's own callbacks) frees nothing.
    let status = unsafe { with_instance::<M, S>(component, function, |_, _| Ok(Status::Ok)) };
    if status != Status::Ok {
        return;
    }
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: with_instance accepted the pointer, so it is one of our live boxes and no
        // call is running on it; the FMU states it owns are boxes this instance made and
        // nobody else frees.
        unsafe {
            let mut component = Box::from_raw(component as *mut Component<M, S>);
            for state in component.instance.get_mut().stored_states.drain(..) {
                drop(Box::from_raw(state));
            }
            component.clear_tag();
            drop(component);
        }
    }));
}

/// # Safety
/// `categories` must hold `n` valid C strings (or be NULL when `n` is 0).
pub(crate) unsafe fn set_debug_logging<M: FmuModel, S: Standard>(
    component: *mut c_void,
    function: S::Function,
    logging_on: bool,
    n: usize,
    categories: *const *const c_char,
) -> Status {
    let body = |_: &mut Instance<M, S>, logger: &Logger| {
        // SAFETY: `categories` holds `n` C strings (the caller's contract).
        let raw = unsafe { slice(categories, n, "categories")? };
        let mut names = Vec::with_capacity(n);
        for (i, &c) in raw.iter().enumerate() {
            // SAFETY: as above.
            names.push(unsafe { c_str_argument(c, &format!("categories[{i}]"))? }.to_string());
        }
        logger.set_debug_logging(logging_on, &names).map_err(Failure::Refused)?;
        Ok(Status::Ok)
    };
    // SAFETY: `component` is NULL or an instance of this FMU (the caller's contract).
    unsafe { with_instance::<M, S>(component, function, body) }
}

/// The experiment's tolerance, start and stop time (fmi2SetupExperiment, and the arguments
/// of fmi3EnterInitializationMode).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Experiment {
    pub tolerance: Option<f64>,
    pub start_time: f64,
    pub stop_time: Option<f64>,
}

impl<M: FmuModel, S: Standard> Instance<M, S> {
    /// Takes the experiment after checking it: a tolerance is a number > 0 (the models keep
    /// their own error control, so a valid one is accepted and not used), the start time is
    /// finite and the stop time does not lie before it.
    pub(crate) fn set_up(&mut self, experiment: Experiment) -> Result<(), Failure> {
        let Experiment { tolerance, start_time, stop_time } = experiment;
        if let Some(tolerance) = tolerance {
            if !(tolerance.is_finite() && tolerance > 0.0) {
                return refused(format!(
                    "tolerance = {tolerance} with toleranceDefined: must be a finite number > 0 (allowed range (0, inf))"
                ));
            }
        }
        if !start_time.is_finite() {
            return refused(format!("startTime = {start_time} is not a finite number"));
        }
        if let Some(stop) = stop_time {
            if stop.is_nan() || stop < start_time {
                return refused(format!("stopTime = {stop} must not lie before startTime = {start_time}"));
            }
        }
        self.start_time = start_time;
        self.time = start_time;
        self.stop_time = stop_time;
        self.outputs_fresh = false;
        Ok(())
    }

    pub(crate) fn enter_initialization_mode(&mut self) {
        self.state = State::InitializationMode;
        self.outputs_fresh = false;
    }

    /// Builds the model from the parameters and inputs; on success the instance is in step
    /// mode (FMI 2.0's StepComplete, FMI 3.0's Step Mode) at its start time.
    pub(crate) fn exit_initialization_mode(&mut self, logger: &Logger) -> Result<(), Failure> {
        let (model, outputs) = self.build_model(logger)?;
        Self::write_outputs(&mut self.values, &outputs);
        self.model = Some(model);
        self.time = self.start_time;
        self.state = State::StepComplete;
        Ok(())
    }
}

/// A call whose whole body is one change of the instance (no arguments beyond it).
///
/// # Safety
/// `component` must be NULL or an instance of this FMU (live or another FMU's).
pub(crate) unsafe fn transition<M: FmuModel, S: Standard>(
    component: *mut c_void,
    function: S::Function,
    change: impl FnOnce(&mut Instance<M, S>, &Logger) -> Result<(), Failure>,
) -> Status {
    let body = |inst: &mut Instance<M, S>, logger: &Logger| change(inst, logger).map(|()| Status::Ok);
    // SAFETY: the caller's contract.
    unsafe { with_instance::<M, S>(component, function, body) }
}

/// Builds the model and enters step mode (fmi2ExitInitializationMode, fmi3ExitInitializationMode).
///
/// # Safety
/// `component` must be NULL or an instance of this FMU.
pub(crate) unsafe fn exit_initialization_mode<M: FmuModel, S: Standard>(
    component: *mut c_void,
    function: S::Function,
) -> Status {
    // SAFETY: the caller's contract.
    unsafe { transition::<M, S>(component, function, |i, logger| i.exit_initialization_mode(logger)) }
}

/// fmi2Terminate, fmi3Terminate.
///
/// # Safety
/// `component` must be NULL or an instance of this FMU.
pub(crate) unsafe fn terminate<M: FmuModel, S: Standard>(component: *mut c_void, function: S::Function) -> Status {
    let terminate = |i: &mut Instance<M, S>, _: &Logger| {
        i.state = State::Terminated;
        Ok(())
    };
    // SAFETY: the caller's contract.
    unsafe { transition::<M, S>(component, function, terminate) }
}

/// fmi2Reset, fmi3Reset: back to the state right after instantiation.
///
/// # Safety
/// `component` must be NULL or an instance of this FMU.
pub(crate) unsafe fn reset<M: FmuModel, S: Standard>(component: *mut c_void, function: S::Function) -> Status {
    let reset = |i: &mut Instance<M, S>, _: &Logger| {
        i.reset();
        Ok(())
    };
    // SAFETY: the caller's contract.
    unsafe { transition::<M, S>(component, function, reset) }
}
