//! The FMI 2.0 Co-Simulation functions, listed once.
//!
//! [`fmi2_functions!`](crate::fmi2_functions) hands the list to another macro, which
//! expands it into what it needs: the [`Function`](crate::Function) enum of the state
//! machine, the `#[no_mangle]` exports of [`export_fmu!`](crate::export_fmu), and the
//! function-pointer table of the test harness. A function added here appears in all of
//! them, and the compiler then asks for its body in [`crate::api`], its row in the state
//! table and its well-formed call in the harness.

/// Calls `callback! { context { ... } global { rows } instance { rows } }` with every
/// FMI 2.0 Co-Simulation function (FMI 2.0.x, fmi2FunctionTypes.h):
///
/// * `global` rows, functions without an instance:
///   `cName api_name (argument: Type, ...) -> Return;`
/// * `instance` rows, functions whose first argument is the instance:
///   `Variant cName api_name (argument: Type, ...) -> Return;`, where `Variant` names the
///   function in [`Function`](crate::Function).
///
/// `api_name` is the body in [`crate::api`] that takes the same arguments (with the model
/// type as its one generic parameter). The types are those of [`crate::ffi`], written
/// unqualified: the callback's expansion brings `crate::ffi::*` and `c_char` / `c_int`
/// into scope. `context` is passed through unchanged (for example the model type).
///
/// Invoked as `fmi2_functions! { callback = [path::to::macro] context = [tokens] }`.
#[doc(hidden)]
#[macro_export]
macro_rules! fmi2_functions {
    (callback = [$($callback:tt)*] context = [$($context:tt)*]) => {
        $($callback)*! {
            context { $($context)* }
            global {
                fmi2GetTypesPlatform get_types_platform () -> *const c_char;
                fmi2GetVersion get_version () -> *const c_char;
                fmi2Instantiate instantiate (
                    instance_name: fmi2String,
                    fmu_type: c_int,
                    guid: fmi2String,
                    resource_location: fmi2String,
                    functions: *const fmi2CallbackFunctions,
                    visible: fmi2Boolean,
                    logging_on: fmi2Boolean
                ) -> fmi2Component;
            }
            instance {
                SetDebugLogging fmi2SetDebugLogging set_debug_logging (
                    c: fmi2Component, logging_on: fmi2Boolean, n: usize, categories: *const fmi2String
                ) -> fmi2Status;
                FreeInstance fmi2FreeInstance free_instance (c: fmi2Component) -> ();
                SetupExperiment fmi2SetupExperiment setup_experiment (
                    c: fmi2Component,
                    tolerance_defined: fmi2Boolean,
                    tolerance: fmi2Real,
                    start_time: fmi2Real,
                    stop_time_defined: fmi2Boolean,
                    stop_time: fmi2Real
                ) -> fmi2Status;
                EnterInitializationMode fmi2EnterInitializationMode enter_initialization_mode (
                    c: fmi2Component
                ) -> fmi2Status;
                ExitInitializationMode fmi2ExitInitializationMode exit_initialization_mode (
                    c: fmi2Component
                ) -> fmi2Status;
                Terminate fmi2Terminate terminate (c: fmi2Component) -> fmi2Status;
                Reset fmi2Reset reset (c: fmi2Component) -> fmi2Status;
                GetReal fmi2GetReal get_real (
                    c: fmi2Component, vr: *const fmi2ValueReference, n: usize, value: *mut fmi2Real
                ) -> fmi2Status;
                GetInteger fmi2GetInteger get_integer (
                    c: fmi2Component, vr: *const fmi2ValueReference, n: usize, value: *mut fmi2Integer
                ) -> fmi2Status;
                GetBoolean fmi2GetBoolean get_boolean (
                    c: fmi2Component, vr: *const fmi2ValueReference, n: usize, value: *mut fmi2Boolean
                ) -> fmi2Status;
                GetString fmi2GetString get_string (
                    c: fmi2Component, vr: *const fmi2ValueReference, n: usize, value: *mut fmi2String
                ) -> fmi2Status;
                SetReal fmi2SetReal set_real (
                    c: fmi2Component, vr: *const fmi2ValueReference, n: usize, value: *const fmi2Real
                ) -> fmi2Status;
                SetInteger fmi2SetInteger set_integer (
                    c: fmi2Component, vr: *const fmi2ValueReference, n: usize, value: *const fmi2Integer
                ) -> fmi2Status;
                SetBoolean fmi2SetBoolean set_boolean (
                    c: fmi2Component, vr: *const fmi2ValueReference, n: usize, value: *const fmi2Boolean
                ) -> fmi2Status;
                SetString fmi2SetString set_string (
                    c: fmi2Component, vr: *const fmi2ValueReference, n: usize, value: *const fmi2String
                ) -> fmi2Status;
                GetFMUstate fmi2GetFMUstate get_fmu_state (c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status;
                SetFMUstate fmi2SetFMUstate set_fmu_state (c: fmi2Component, state: fmi2FMUstate) -> fmi2Status;
                FreeFMUstate fmi2FreeFMUstate free_fmu_state (c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status;
                SerializedFMUstateSize fmi2SerializedFMUstateSize serialized_fmu_state_size (
                    c: fmi2Component, state: fmi2FMUstate, size: *mut usize
                ) -> fmi2Status;
                SerializeFMUstate fmi2SerializeFMUstate serialize_fmu_state (
                    c: fmi2Component, state: fmi2FMUstate, bytes: *mut fmi2Byte, size: usize
                ) -> fmi2Status;
                DeSerializeFMUstate fmi2DeSerializeFMUstate deserialize_fmu_state (
                    c: fmi2Component, bytes: *const fmi2Byte, size: usize, state: *mut fmi2FMUstate
                ) -> fmi2Status;
                GetDirectionalDerivative fmi2GetDirectionalDerivative get_directional_derivative (
                    c: fmi2Component,
                    unknowns: *const fmi2ValueReference,
                    n_unknowns: usize,
                    knowns: *const fmi2ValueReference,
                    n_knowns: usize,
                    dv_known: *const fmi2Real,
                    dv_unknown: *mut fmi2Real
                ) -> fmi2Status;
                SetRealInputDerivatives fmi2SetRealInputDerivatives set_real_input_derivatives (
                    c: fmi2Component,
                    vr: *const fmi2ValueReference,
                    n: usize,
                    order: *const fmi2Integer,
                    value: *const fmi2Real
                ) -> fmi2Status;
                GetRealOutputDerivatives fmi2GetRealOutputDerivatives get_real_output_derivatives (
                    c: fmi2Component,
                    vr: *const fmi2ValueReference,
                    n: usize,
                    order: *const fmi2Integer,
                    value: *mut fmi2Real
                ) -> fmi2Status;
                DoStep fmi2DoStep do_step (
                    c: fmi2Component,
                    current_communication_point: fmi2Real,
                    communication_step_size: fmi2Real,
                    no_set_fmu_state_prior: fmi2Boolean
                ) -> fmi2Status;
                CancelStep fmi2CancelStep cancel_step (c: fmi2Component) -> fmi2Status;
                GetStatus fmi2GetStatus get_status (c: fmi2Component, kind: c_int, value: *mut c_int) -> fmi2Status;
                GetRealStatus fmi2GetRealStatus get_real_status (
                    c: fmi2Component, kind: c_int, value: *mut fmi2Real
                ) -> fmi2Status;
                GetIntegerStatus fmi2GetIntegerStatus get_integer_status (
                    c: fmi2Component, kind: c_int, value: *mut fmi2Integer
                ) -> fmi2Status;
                GetBooleanStatus fmi2GetBooleanStatus get_boolean_status (
                    c: fmi2Component, kind: c_int, value: *mut fmi2Boolean
                ) -> fmi2Status;
                GetStringStatus fmi2GetStringStatus get_string_status (
                    c: fmi2Component, kind: c_int, value: *mut fmi2String
                ) -> fmi2Status;
            }
        }
    };
}
