//! fmi2Instantiate to fmi2FreeInstance: argument decoding for the shared lifecycle.

use std::os::raw::{c_char, c_int};
use std::ptr;

use super::{Description, Fmi2};
use crate::core::lifecycle::{self, Experiment};
use crate::ffi::*;
use crate::logger::Logger;
use crate::state_machine::Function;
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
    // SAFETY: NULL or a valid struct (the caller's contract).
    let Some(functions) = (unsafe { functions.as_ref() }) else {
        return ptr::null_mut();
    };
    // SAFETY: NULL or a C string (the caller's contract).
    let name = unsafe { lifecycle::logged_name(instance_name) };
    let logger = Logger::fmi2(functions.logger, functions.componentEnvironment, &name, logging_on != fmi2False);
    let co_simulation_only = || {
        if fmu_type == fmi2CoSimulation {
            Ok(())
        } else {
            Err(format!(
                "fmuType {fmu_type} requested, but {} is a Co-Simulation FMU only (fmi2CoSimulation = 1)",
                description.info.model_identifier
            ))
        }
    };
    // SAFETY: NULL or C strings (the caller's contract).
    unsafe {
        lifecycle::instantiate::<M, Fmi2>(
            "fmi2Instantiate",
            description,
            logger,
            instance_name,
            guid,
            co_simulation_only,
        )
    }
}

/// # Safety
/// `component` must come from this FMU's `fmi2Instantiate` and not be freed yet.
pub unsafe fn free_instance<M: FmuModel>(component: fmi2Component) {
    // SAFETY: the caller's contract.
    unsafe { lifecycle::free_instance::<M, Fmi2>(component, Function::FreeInstance) }
}

/// # Safety
/// `categories` must hold `n` valid C strings (or be NULL when `n` is 0).
pub unsafe fn set_debug_logging<M: FmuModel>(
    component: fmi2Component,
    logging_on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    // SAFETY: the caller's contract.
    unsafe {
        lifecycle::set_debug_logging::<M, Fmi2>(
            component,
            Function::SetDebugLogging,
            logging_on != fmi2False,
            n,
            categories,
        )
    }
    .into()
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
    let experiment = Experiment {
        tolerance: (tolerance_defined != fmi2False).then_some(tolerance),
        start_time,
        stop_time: (stop_time_defined != fmi2False).then_some(stop_time),
    };
    // SAFETY: the caller's contract.
    unsafe { lifecycle::transition::<M, Fmi2>(component, Function::SetupExperiment, |i, _| i.set_up(experiment)) }
        .into()
}

/// # Safety
/// `component` must be a live instance.
pub unsafe fn enter_initialization_mode<M: FmuModel>(component: fmi2Component) -> fmi2Status {
    let enter = |i: &mut crate::core::Instance<M, Fmi2>, _: &Logger| {
        i.enter_initialization_mode();
        Ok(())
    };
    // SAFETY: the caller's contract.
    unsafe { lifecycle::transition::<M, Fmi2>(component, Function::EnterInitializationMode, enter) }.into()
}

/// # Safety
/// `component` must be a live instance.
pub unsafe fn exit_initialization_mode<M: FmuModel>(component: fmi2Component) -> fmi2Status {
    // SAFETY: the caller's contract.
    unsafe { lifecycle::exit_initialization_mode::<M, Fmi2>(component, Function::ExitInitializationMode) }.into()
}

/// # Safety
/// `component` must be a live instance.
pub unsafe fn terminate<M: FmuModel>(component: fmi2Component) -> fmi2Status {
    // SAFETY: the caller's contract.
    unsafe { lifecycle::terminate::<M, Fmi2>(component, Function::Terminate) }.into()
}

/// # Safety
/// `component` must be a live instance.
pub unsafe fn reset<M: FmuModel>(component: fmi2Component) -> fmi2Status {
    // SAFETY: the caller's contract.
    unsafe { lifecycle::reset::<M, Fmi2>(component, Function::Reset) }.into()
}
