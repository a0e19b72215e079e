//! Instantiate, set up, initialise, terminate, reset and free.

use std::os::raw::{c_char, c_int};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr;

use super::{
    c_str, c_str_argument, refused, slice, with_instance, BadString, Component, Description, Failure, Instance,
};
use crate::ffi::*;
use crate::logger::Logger;
use crate::state_machine::{Function, State};
use crate::FmuModel;

pub fn get_types_platform<M>(_: &'static Description) -> *const c_char {
    c"default".as_ptr()
}

pub fn get_version<M>(_: &'static Description) -> *const c_char {
    c"2.0".as_ptr()
}

/// `description` is the model's, with the GUID fixed when the FMU was built.
///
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
        // SAFETY: NULL or a valid struct (the caller's contract).
        let Some(functions) = (unsafe { functions.as_ref() }) else {
            return ptr::null_mut();
        };
        // SAFETY: NULL or a C string (the caller's contract).
        let name = unsafe { c_str(instance_name) };
        // A name that is not UTF-8 is refused, but the refusal is still logged under it.
        let logged_name = match name {
            Ok(n) if !n.is_empty() => n.to_string(),
            // SAFETY: not NULL here (NULL gives `BadString::Null`).
            Err(BadString::NotUtf8) => {
                unsafe { std::ffi::CStr::from_ptr(instance_name) }.to_string_lossy().into_owned()
            }
            _ => "?".to_string(),
        };
        let logger =
            Logger::new(functions.logger, functions.componentEnvironment, &logged_name, logging_on != fmi2False);
        let fail = |message: String| {
            logger.error(&format!("fmi2Instantiate: {message}"));
            ptr::null_mut()
        };
        match name {
            Ok("") => return fail("the instance name is empty".into()),
            Ok(_) => {}
            Err(BadString::Null) => return fail("the instance name is NULL".into()),
            Err(BadString::NotUtf8) => return fail("the instance name is not valid UTF-8".into()),
        }
        if fmu_type != fmi2CoSimulation {
            return fail(format!(
                "fmuType {fmu_type} requested, but {} is a Co-Simulation FMU only (fmi2CoSimulation = 1)",
                description.info.model_identifier
            ));
        }
        // SAFETY: NULL or a C string (the caller's contract).
        match unsafe { c_str(guid) } {
            Ok(g) if g == description.guid => {}
            Ok(g) => return fail(format!("GUID {g} does not match this FMU's GUID {}", description.guid)),
            Err(BadString::Null) => return fail("the GUID is NULL".into()),
            Err(BadString::NotUtf8) => {
                return fail(format!("the GUID is not valid UTF-8 (this FMU's GUID is {})", description.guid))
            }
        }
        if let Some(defect) = &description.defect {
            return fail(format!("the model's variable table is invalid: {defect}"));
        }
        let component = Box::new(Component::<M>::new(logger, Instance::new(description)));
        Box::into_raw(component) as fmi2Component
    }));
    outcome.unwrap_or(ptr::null_mut())
}

/// # Safety
/// `component` must come from this FMU's `fmi2Instantiate` and not be freed yet.
pub unsafe fn free_instance<M: FmuModel>(component: fmi2Component) {
    // SAFETY: the caller's contract. A refused call (a foreign pointer, a call from inside
    // one of the instance's own callbacks) frees nothing.
    let status = unsafe { with_instance::<M>(component, Function::FreeInstance, |_, _| Ok(fmi2Status::fmi2OK)) };
    if status != fmi2Status::fmi2OK {
        return;
    }
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: with_instance accepted the pointer, so it is one of our live boxes and no
        // call is running on it; the FMU states it owns are boxes this instance made and
        // nobody else frees.
        unsafe {
            let mut component = Box::from_raw(component as *mut Component<M>);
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
pub unsafe fn set_debug_logging<M: FmuModel>(
    component: fmi2Component,
    logging_on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    let body = |_: &mut Instance<M>, logger: &Logger| {
        // SAFETY: `categories` holds `n` C strings (the caller's contract).
        let raw = unsafe { slice(categories, n, "categories")? };
        let mut names = Vec::with_capacity(n);
        for (i, &c) in raw.iter().enumerate() {
            // SAFETY: as above.
            names.push(unsafe { c_str_argument(c, &format!("categories[{i}]"))? }.to_string());
        }
        logger.set_debug_logging(logging_on != fmi2False, &names).map_err(Failure::Refused)?;
        Ok(fmi2Status::fmi2OK)
    };
    // SAFETY: `component` is NULL or an instance of this FMU (the caller's contract).
    unsafe { with_instance::<M>(component, Function::SetDebugLogging, body) }
}

/// # Safety
/// `component` must be a live instance.
pub unsafe fn setup_experiment<M: FmuModel>(
    component: fmi2Component,
    tolerance_defined: fmi2Boolean,
    tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> fmi2Status {
    let body = |inst: &mut Instance<M>, _: &Logger| {
        // A relative tolerance is a number > 0; the models keep their own error control,
        // so a valid one is accepted and not used.
        if tolerance_defined != fmi2False && !(tolerance.is_finite() && tolerance > 0.0) {
            return refused(format!(
                "tolerance = {tolerance} with toleranceDefined: must be a finite number > 0 (allowed range (0, inf))"
            ));
        }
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
    };
    // SAFETY: the caller's contract.
    unsafe { with_instance::<M>(component, Function::SetupExperiment, body) }
}

/// # Safety
/// `component` must be a live instance.
pub unsafe fn enter_initialization_mode<M: FmuModel>(component: fmi2Component) -> fmi2Status {
    let body = |inst: &mut Instance<M>, _: &Logger| {
        inst.state = State::InitializationMode;
        inst.outputs_fresh = false;
        Ok(fmi2Status::fmi2OK)
    };
    // SAFETY: the caller's contract.
    unsafe { with_instance::<M>(component, Function::EnterInitializationMode, body) }
}

/// # Safety
/// `component` must be a live instance.
pub unsafe fn exit_initialization_mode<M: FmuModel>(component: fmi2Component) -> fmi2Status {
    let body = |inst: &mut Instance<M>, logger: &Logger| {
        let (model, outputs) = inst.build_model(logger)?;
        Instance::<M>::write_outputs(&mut inst.values, &outputs);
        inst.model = Some(model);
        inst.time = inst.start_time;
        inst.state = State::StepComplete;
        Ok(fmi2Status::fmi2OK)
    };
    // SAFETY: the caller's contract.
    unsafe { with_instance::<M>(component, Function::ExitInitializationMode, body) }
}

/// # Safety
/// `component` must be a live instance.
pub unsafe fn terminate<M: FmuModel>(component: fmi2Component) -> fmi2Status {
    let body = |inst: &mut Instance<M>, _: &Logger| {
        inst.state = State::Terminated;
        Ok(fmi2Status::fmi2OK)
    };
    // SAFETY: the caller's contract.
    unsafe { with_instance::<M>(component, Function::Terminate, body) }
}

/// # Safety
/// `component` must be a live instance.
pub unsafe fn reset<M: FmuModel>(component: fmi2Component) -> fmi2Status {
    let body = |inst: &mut Instance<M>, _: &Logger| {
        inst.reset();
        Ok(fmi2Status::fmi2OK)
    };
    // SAFETY: the caller's contract.
    unsafe { with_instance::<M>(component, Function::Reset, body) }
}
