//! fmi3GetVersion, the three instantiate functions, and fmi3SetDebugLogging to
//! fmi3FreeInstance: argument decoding for the shared lifecycle.

use std::os::raw::c_char;

use super::ffi::*;
use super::{Fmi3, Function};
use crate::core::lifecycle::{self, Experiment};
use crate::core::{Description, Instance};
use crate::logger::Logger;
use crate::FmuModel;

pub fn get_version<M>(_: &'static Description) -> *const c_char {
    c"3.0".as_ptr()
}

/// The checks of instantiation both interface types this FMU does not offer share: a
/// logger from the importer's callback, then a refusal naming the function to use.
///
/// # Safety
/// `instance_name` and `token` must be NULL or C strings.
unsafe fn refuse_interface<M: FmuModel>(
    function: &str,
    description: &'static Description,
    instance_name: fmi3String,
    token: fmi3String,
    logging_on: fmi3Boolean,
    instance_environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
) -> fmi3Instance {
    // SAFETY: NULL or a C string (the caller's contract).
    let name = unsafe { lifecycle::logged_name(instance_name) };
    let logger = Logger::fmi3(log_message, instance_environment, &name, logging_on != fmi3False);
    let identifier = &description.info.model_identifier;
    let co_simulation_only =
        || Err(format!("{identifier} is a Co-Simulation FMU only; instantiate it with fmi3InstantiateCoSimulation"));
    // SAFETY: the caller's contract.
    unsafe {
        lifecycle::instantiate::<M, Fmi3>(function, description, logger, instance_name, token, co_simulation_only)
    }
}

/// # Safety
/// Pointer arguments must be valid C strings or NULL.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate_model_exchange<M: FmuModel>(
    description: &'static Description,
    instance_name: fmi3String,
    instantiation_token: fmi3String,
    _resource_path: fmi3String,
    _visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    instance_environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
) -> fmi3Instance {
    let function = "fmi3InstantiateModelExchange";
    // SAFETY: the caller's contract.
    unsafe {
        refuse_interface::<M>(
            function,
            description,
            instance_name,
            instantiation_token,
            logging_on,
            instance_environment,
            log_message,
        )
    }
}

/// # Safety
/// Pointer arguments must be valid C strings or NULL.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate_scheduled_execution<M: FmuModel>(
    description: &'static Description,
    instance_name: fmi3String,
    instantiation_token: fmi3String,
    _resource_path: fmi3String,
    _visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    instance_environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
    _clock_update: fmi3ClockUpdateCallback,
    _lock_preemption: fmi3LockPreemptionCallback,
    _unlock_preemption: fmi3UnlockPreemptionCallback,
) -> fmi3Instance {
    let function = "fmi3InstantiateScheduledExecution";
    // SAFETY: the caller's contract.
    unsafe {
        refuse_interface::<M>(
            function,
            description,
            instance_name,
            instantiation_token,
            logging_on,
            instance_environment,
            log_message,
        )
    }
}

/// `description` is the model's, with the instantiationToken fixed when the FMU was built.
/// Refuses what this FMU does not offer, with the reason: Event Mode (`eventModeUsed`),
/// early return (`earlyReturnAllowed`) and intermediate update (required intermediate
/// variables: none of its variables has `intermediateUpdate="true"`).
///
/// # Safety
/// Pointer arguments must be valid C strings or NULL; `required_intermediate_variables`
/// must hold `n_required_intermediate_variables` elements.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate_co_simulation<M: FmuModel>(
    description: &'static Description,
    instance_name: fmi3String,
    instantiation_token: fmi3String,
    _resource_path: fmi3String,
    _visible: fmi3Boolean,
    logging_on: fmi3Boolean,
    event_mode_used: fmi3Boolean,
    early_return_allowed: fmi3Boolean,
    _required_intermediate_variables: *const fmi3ValueReference,
    n_required_intermediate_variables: usize,
    instance_environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
    _intermediate_update: fmi3IntermediateUpdateCallback,
) -> fmi3Instance {
    // SAFETY: NULL or a C string (the caller's contract).
    let name = unsafe { lifecycle::logged_name(instance_name) };
    let logger = Logger::fmi3(log_message, instance_environment, &name, logging_on != fmi3False);
    let identifier = &description.info.model_identifier;
    let offered = || {
        if event_mode_used != fmi3False {
            return Err(format!(
                "eventModeUsed = true, but {identifier} has no Event Mode (hasEventMode=\"false\"; its sample clock is internal): instantiate it with eventModeUsed = false"
            ));
        }
        if early_return_allowed != fmi3False {
            return Err(format!(
                "earlyReturnAllowed = true, but {identifier} does not return early (mightReturnEarlyFromDoStep=\"false\"): instantiate it with earlyReturnAllowed = false"
            ));
        }
        if n_required_intermediate_variables != 0 {
            return Err(format!(
                "{n_required_intermediate_variables} required intermediate variables, but {identifier} provides no intermediate update (providesIntermediateUpdate=\"false\"; no variable has intermediateUpdate=\"true\")"
            ));
        }
        Ok(())
    };
    // SAFETY: the caller's contract.
    unsafe {
        lifecycle::instantiate::<M, Fmi3>(
            "fmi3InstantiateCoSimulation",
            description,
            logger,
            instance_name,
            instantiation_token,
            offered,
        )
    }
}

/// # Safety
/// `instance` must be NULL (ignored, as FMI 3.0 requires) or come from this FMU's
/// instantiate function and not be freed yet.
pub unsafe fn free_instance<M: FmuModel>(instance: fmi3Instance) {
    if instance.is_null() {
        return;
    }
    // SAFETY: the caller's contract.
    unsafe { lifecycle::free_instance::<M, Fmi3>(instance, Function::FreeInstance) }
}

/// # Safety
/// `categories` must hold `n_categories` valid C strings (or be NULL when it is 0).
pub unsafe fn set_debug_logging<M: FmuModel>(
    instance: fmi3Instance,
    logging_on: fmi3Boolean,
    n_categories: usize,
    categories: *const fmi3String,
) -> fmi3Status {
    // SAFETY: the caller's contract.
    unsafe {
        lifecycle::set_debug_logging::<M, Fmi3>(
            instance,
            Function::SetDebugLogging,
            logging_on != fmi3False,
            n_categories,
            categories,
        )
    }
    .into()
}

/// Sets the experiment up (what fmi2SetupExperiment did) and enters Initialization Mode.
///
/// # Safety
/// `instance` must be a live instance.
pub unsafe fn enter_initialization_mode<M: FmuModel>(
    instance: fmi3Instance,
    tolerance_defined: fmi3Boolean,
    tolerance: fmi3Float64,
    start_time: fmi3Float64,
    stop_time_defined: fmi3Boolean,
    stop_time: fmi3Float64,
) -> fmi3Status {
    let experiment = Experiment {
        tolerance: (tolerance_defined != fmi3False).then_some(tolerance),
        start_time,
        stop_time: (stop_time_defined != fmi3False).then_some(stop_time),
    };
    let enter = |i: &mut Instance<M, Fmi3>, _: &Logger| {
        i.set_up(experiment)?;
        i.enter_initialization_mode();
        Ok(())
    };
    // SAFETY: the caller's contract.
    unsafe { lifecycle::transition::<M, Fmi3>(instance, Function::EnterInitializationMode, enter) }.into()
}

/// Computes the initial outputs and enters Step Mode (`eventModeUsed` is always false).
///
/// # Safety
/// `instance` must be a live instance.
pub unsafe fn exit_initialization_mode<M: FmuModel>(instance: fmi3Instance) -> fmi3Status {
    // SAFETY: the caller's contract.
    unsafe { lifecycle::exit_initialization_mode::<M, Fmi3>(instance, Function::ExitInitializationMode) }.into()
}

/// # Safety
/// `instance` must be a live instance.
pub unsafe fn terminate<M: FmuModel>(instance: fmi3Instance) -> fmi3Status {
    // SAFETY: the caller's contract.
    unsafe { lifecycle::terminate::<M, Fmi3>(instance, Function::Terminate) }.into()
}

/// # Safety
/// `instance` must be a live instance.
pub unsafe fn reset<M: FmuModel>(instance: fmi3Instance) -> fmi3Status {
    // SAFETY: the caller's contract.
    unsafe { lifecycle::reset::<M, Fmi3>(instance, Function::Reset) }.into()
}
