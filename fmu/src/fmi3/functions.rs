//! The FMI 3.0 functions, listed once (every function of fmi3FunctionTypes.h: the common
//! ones, Model Exchange's, Co-Simulation's and Scheduled Execution's).
//!
//! [`fmi3_functions!`](crate::fmi3_functions) hands the list to another macro, as
//! [`fmi2_functions!`](crate::fmi2_functions) does for FMI 2.0: it expands into the
//! [`Function`](crate::fmi3::Function) enum of the state machine, the exports of
//! [`export_fmu!`](crate::export_fmu) and [`export_symbols!`](crate::export_symbols), and
//! the function-pointer table of the test harness.

/// Calls `callback! { context { ... } global { rows } instance { rows } refused { rows } }`
/// with every FMI 3.0 function (FMI 3.0.2, fmi3FunctionTypes.h):
///
/// * `global` rows, functions without an instance: `cName api_name (argument: Type, ...) -> Return;`
/// * `instance` rows, functions whose first argument is the instance:
///   `Variant cName api_name (argument: Type, ...) -> Return;`, `Variant` naming the
///   function in [`Function`](crate::fmi3::Function), `api_name` its body in
///   [`crate::fmi3`];
/// * `refused` rows, instance functions of what this Co-Simulation FMU does not offer
///   (Event Mode, clocks, structural parameters, Model Exchange, Scheduled Execution,
///   partial derivatives, per-element dependencies, output derivatives), in the same
///   form: they all have one body, [`crate::fmi3::refuse`], which answers fmi3Error with
///   the reason ([`Function::unsupported`](crate::fmi3::Function::unsupported)).
///
/// The types are those of [`crate::fmi3::ffi`], written unqualified.
#[doc(hidden)]
#[macro_export]
macro_rules! fmi3_functions {
    (callback = [$($callback:tt)*] context = [$($context:tt)*]) => {
        $($callback)*! {
            context { $($context)* }
            global {
                fmi3GetVersion get_version () -> *const c_char;
                fmi3InstantiateModelExchange instantiate_model_exchange (
                    instance_name: fmi3String,
                    instantiation_token: fmi3String,
                    resource_path: fmi3String,
                    visible: fmi3Boolean,
                    logging_on: fmi3Boolean,
                    instance_environment: fmi3InstanceEnvironment,
                    log_message: fmi3LogMessageCallback
                ) -> fmi3Instance;
                fmi3InstantiateCoSimulation instantiate_co_simulation (
                    instance_name: fmi3String,
                    instantiation_token: fmi3String,
                    resource_path: fmi3String,
                    visible: fmi3Boolean,
                    logging_on: fmi3Boolean,
                    event_mode_used: fmi3Boolean,
                    early_return_allowed: fmi3Boolean,
                    required_intermediate_variables: *const fmi3ValueReference,
                    n_required_intermediate_variables: usize,
                    instance_environment: fmi3InstanceEnvironment,
                    log_message: fmi3LogMessageCallback,
                    intermediate_update: fmi3IntermediateUpdateCallback
                ) -> fmi3Instance;
                fmi3InstantiateScheduledExecution instantiate_scheduled_execution (
                    instance_name: fmi3String,
                    instantiation_token: fmi3String,
                    resource_path: fmi3String,
                    visible: fmi3Boolean,
                    logging_on: fmi3Boolean,
                    instance_environment: fmi3InstanceEnvironment,
                    log_message: fmi3LogMessageCallback,
                    clock_update: fmi3ClockUpdateCallback,
                    lock_preemption: fmi3LockPreemptionCallback,
                    unlock_preemption: fmi3UnlockPreemptionCallback
                ) -> fmi3Instance;
            }
            instance {
                SetDebugLogging fmi3SetDebugLogging set_debug_logging (
                    instance: fmi3Instance, logging_on: fmi3Boolean, n_categories: usize, categories: *const fmi3String
                ) -> fmi3Status;
                FreeInstance fmi3FreeInstance free_instance (instance: fmi3Instance) -> ();
                EnterInitializationMode fmi3EnterInitializationMode enter_initialization_mode (
                    instance: fmi3Instance,
                    tolerance_defined: fmi3Boolean,
                    tolerance: fmi3Float64,
                    start_time: fmi3Float64,
                    stop_time_defined: fmi3Boolean,
                    stop_time: fmi3Float64
                ) -> fmi3Status;
                ExitInitializationMode fmi3ExitInitializationMode exit_initialization_mode (
                    instance: fmi3Instance
                ) -> fmi3Status;
                Terminate fmi3Terminate terminate (instance: fmi3Instance) -> fmi3Status;
                Reset fmi3Reset reset (instance: fmi3Instance) -> fmi3Status;
                GetFloat32 fmi3GetFloat32 get_float32 (
                    instance: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, values: *mut fmi3Float32, n_values: usize
                ) -> fmi3Status;
                GetFloat64 fmi3GetFloat64 get_float64 (
                    instance: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, values: *mut fmi3Float64, n_values: usize
                ) -> fmi3Status;
                GetInt8 fmi3GetInt8 get_int8 (
                    instance: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, values: *mut fmi3Int8, n_values: usize
                ) -> fmi3Status;
                GetUInt8 fmi3GetUInt8 get_uint8 (
                    instance: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, values: *mut fmi3UInt8, n_values: usize
                ) -> fmi3Status;
                GetInt16 fmi3GetInt16 get_int16 (
                    instance: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, values: *mut fmi3Int16, n_values: usize
                ) -> fmi3Status;
                GetUInt16 fmi3GetUInt16 get_uint16 (
                    instance: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, values: *mut fmi3UInt16, n_values: usize
                ) -> fmi3Status;
                GetInt32 fmi3GetInt32 get_int32 (
                    instance: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, values: *mut fmi3Int32, n_values: usize
                ) -> fmi3Status;
                GetUInt32 fmi3GetUInt32 get_uint32 (
                    instance: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, values: *mut fmi3UInt32, n_values: usize
                ) -> fmi3Status;
                GetInt64 fmi3GetInt64 get_int64 (
                    instance: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, values: *mut fmi3Int64, n_values: usize
                ) -> fmi3Status;
                GetUInt64 fmi3GetUInt64 get_uint64 (
                    instance: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, values: *mut fmi3UInt64, n_values: usize
                ) -> fmi3Status;
                GetBoolean fmi3GetBoolean get_boolean (
                    instance: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, values: *mut fmi3Boolean, n_values: usize
                ) -> fmi3Status;
                GetString fmi3GetString get_string (
                    instance: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, values: *mut fmi3String, n_values: usize
                ) -> fmi3Status;
                GetBinary fmi3GetBinary get_binary (
                    instance: fmi3Instance,
                    vr: *const fmi3ValueReference,
                    n_vr: usize,
                    value_sizes: *mut usize,
                    values: *mut fmi3Binary,
                    n_values: usize
                ) -> fmi3Status;
                SetFloat32 fmi3SetFloat32 set_float32 (
                    instance: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, values: *const fmi3Float32, n_values: usize
                ) -> fmi3Status;
                SetFloat64 fmi3SetFloat64 set_float64 (
                    instance: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, values: *const fmi3Float64, n_values: usize
                ) -> fmi3Status;
                SetInt8 fmi3SetInt8 set_int8 (
                    instance: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, values: *const fmi3Int8, n_values: usize
                ) -> fmi3Status;
                SetUInt8 fmi3SetUInt8 set_uint8 (
                    instance: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, values: *const fmi3UInt8, n_values: usize
                ) -> fmi3Status;
                SetInt16 fmi3SetInt16 set_int16 (
                    instance: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, values: *const fmi3Int16, n_values: usize
                ) -> fmi3Status;
                SetUInt16 fmi3SetUInt16 set_uint16 (
                    instance: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, values: *const fmi3UInt16, n_values: usize
                ) -> fmi3Status;
                SetInt32 fmi3SetInt32 set_int32 (
                    instance: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, values: *const fmi3Int32, n_values: usize
                ) -> fmi3Status;
                SetUInt32 fmi3SetUInt32 set_uint32 (
                    instance: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, values: *const fmi3UInt32, n_values: usize
                ) -> fmi3Status;
                SetInt64 fmi3SetInt64 set_int64 (
                    instance: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, values: *const fmi3Int64, n_values: usize
                ) -> fmi3Status;
                SetUInt64 fmi3SetUInt64 set_uint64 (
                    instance: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, values: *const fmi3UInt64, n_values: usize
                ) -> fmi3Status;
                SetBoolean fmi3SetBoolean set_boolean (
                    instance: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, values: *const fmi3Boolean, n_values: usize
                ) -> fmi3Status;
                SetString fmi3SetString set_string (
                    instance: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, values: *const fmi3String, n_values: usize
                ) -> fmi3Status;
                SetBinary fmi3SetBinary set_binary (
                    instance: fmi3Instance,
                    vr: *const fmi3ValueReference,
                    n_vr: usize,
                    value_sizes: *const usize,
                    values: *const fmi3Binary,
                    n_values: usize
                ) -> fmi3Status;
                GetFMUState fmi3GetFMUState get_fmu_state (instance: fmi3Instance, state: *mut fmi3FMUState) -> fmi3Status;
                SetFMUState fmi3SetFMUState set_fmu_state (instance: fmi3Instance, state: fmi3FMUState) -> fmi3Status;
                FreeFMUState fmi3FreeFMUState free_fmu_state (instance: fmi3Instance, state: *mut fmi3FMUState) -> fmi3Status;
                SerializedFMUStateSize fmi3SerializedFMUStateSize serialized_fmu_state_size (
                    instance: fmi3Instance, state: fmi3FMUState, size: *mut usize
                ) -> fmi3Status;
                SerializeFMUState fmi3SerializeFMUState serialize_fmu_state (
                    instance: fmi3Instance, state: fmi3FMUState, bytes: *mut fmi3Byte, size: usize
                ) -> fmi3Status;
                DeserializeFMUState fmi3DeserializeFMUState deserialize_fmu_state (
                    instance: fmi3Instance, bytes: *const fmi3Byte, size: usize, state: *mut fmi3FMUState
                ) -> fmi3Status;
                DoStep fmi3DoStep do_step (
                    instance: fmi3Instance,
                    current_communication_point: fmi3Float64,
                    communication_step_size: fmi3Float64,
                    no_set_fmu_state_prior_to_current_point: fmi3Boolean,
                    event_handling_needed: *mut fmi3Boolean,
                    terminate_simulation: *mut fmi3Boolean,
                    early_return: *mut fmi3Boolean,
                    last_successful_time: *mut fmi3Float64
                ) -> fmi3Status;
            }
            refused {
                EnterEventMode fmi3EnterEventMode enter_event_mode (instance: fmi3Instance) -> fmi3Status;
                GetClock fmi3GetClock get_clock (
                    instance: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, values: *mut fmi3Clock
                ) -> fmi3Status;
                SetClock fmi3SetClock set_clock (
                    instance: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, values: *const fmi3Clock
                ) -> fmi3Status;
                GetNumberOfVariableDependencies fmi3GetNumberOfVariableDependencies get_number_of_variable_dependencies (
                    instance: fmi3Instance, value_reference: fmi3ValueReference, n_dependencies: *mut usize
                ) -> fmi3Status;
                GetVariableDependencies fmi3GetVariableDependencies get_variable_dependencies (
                    instance: fmi3Instance,
                    dependent: fmi3ValueReference,
                    element_indices_of_dependent: *mut usize,
                    independents: *mut fmi3ValueReference,
                    element_indices_of_independents: *mut usize,
                    dependency_kinds: *mut fmi3DependencyKind,
                    n_dependencies: usize
                ) -> fmi3Status;
                GetDirectionalDerivative fmi3GetDirectionalDerivative get_directional_derivative (
                    instance: fmi3Instance,
                    unknowns: *const fmi3ValueReference,
                    n_unknowns: usize,
                    knowns: *const fmi3ValueReference,
                    n_knowns: usize,
                    seed: *const fmi3Float64,
                    n_seed: usize,
                    sensitivity: *mut fmi3Float64,
                    n_sensitivity: usize
                ) -> fmi3Status;
                GetAdjointDerivative fmi3GetAdjointDerivative get_adjoint_derivative (
                    instance: fmi3Instance,
                    unknowns: *const fmi3ValueReference,
                    n_unknowns: usize,
                    knowns: *const fmi3ValueReference,
                    n_knowns: usize,
                    seed: *const fmi3Float64,
                    n_seed: usize,
                    sensitivity: *mut fmi3Float64,
                    n_sensitivity: usize
                ) -> fmi3Status;
                EnterConfigurationMode fmi3EnterConfigurationMode enter_configuration_mode (
                    instance: fmi3Instance
                ) -> fmi3Status;
                ExitConfigurationMode fmi3ExitConfigurationMode exit_configuration_mode (
                    instance: fmi3Instance
                ) -> fmi3Status;
                GetIntervalDecimal fmi3GetIntervalDecimal get_interval_decimal (
                    instance: fmi3Instance,
                    vr: *const fmi3ValueReference,
                    n_vr: usize,
                    intervals: *mut fmi3Float64,
                    qualifiers: *mut fmi3IntervalQualifier
                ) -> fmi3Status;
                GetIntervalFraction fmi3GetIntervalFraction get_interval_fraction (
                    instance: fmi3Instance,
                    vr: *const fmi3ValueReference,
                    n_vr: usize,
                    counters: *mut fmi3UInt64,
                    resolutions: *mut fmi3UInt64,
                    qualifiers: *mut fmi3IntervalQualifier
                ) -> fmi3Status;
                GetShiftDecimal fmi3GetShiftDecimal get_shift_decimal (
                    instance: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, shifts: *mut fmi3Float64
                ) -> fmi3Status;
                GetShiftFraction fmi3GetShiftFraction get_shift_fraction (
                    instance: fmi3Instance,
                    vr: *const fmi3ValueReference,
                    n_vr: usize,
                    counters: *mut fmi3UInt64,
                    resolutions: *mut fmi3UInt64
                ) -> fmi3Status;
                SetIntervalDecimal fmi3SetIntervalDecimal set_interval_decimal (
                    instance: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, intervals: *const fmi3Float64
                ) -> fmi3Status;
                SetIntervalFraction fmi3SetIntervalFraction set_interval_fraction (
                    instance: fmi3Instance,
                    vr: *const fmi3ValueReference,
                    n_vr: usize,
                    counters: *const fmi3UInt64,
                    resolutions: *const fmi3UInt64
                ) -> fmi3Status;
                SetShiftDecimal fmi3SetShiftDecimal set_shift_decimal (
                    instance: fmi3Instance, vr: *const fmi3ValueReference, n_vr: usize, shifts: *const fmi3Float64
                ) -> fmi3Status;
                SetShiftFraction fmi3SetShiftFraction set_shift_fraction (
                    instance: fmi3Instance,
                    vr: *const fmi3ValueReference,
                    n_vr: usize,
                    counters: *const fmi3UInt64,
                    resolutions: *const fmi3UInt64
                ) -> fmi3Status;
                EvaluateDiscreteStates fmi3EvaluateDiscreteStates evaluate_discrete_states (
                    instance: fmi3Instance
                ) -> fmi3Status;
                UpdateDiscreteStates fmi3UpdateDiscreteStates update_discrete_states (
                    instance: fmi3Instance,
                    discrete_states_need_update: *mut fmi3Boolean,
                    terminate_simulation: *mut fmi3Boolean,
                    nominals_of_continuous_states_changed: *mut fmi3Boolean,
                    values_of_continuous_states_changed: *mut fmi3Boolean,
                    next_event_time_defined: *mut fmi3Boolean,
                    next_event_time: *mut fmi3Float64
                ) -> fmi3Status;
                EnterContinuousTimeMode fmi3EnterContinuousTimeMode enter_continuous_time_mode (
                    instance: fmi3Instance
                ) -> fmi3Status;
                CompletedIntegratorStep fmi3CompletedIntegratorStep completed_integrator_step (
                    instance: fmi3Instance,
                    no_set_fmu_state_prior_to_current_point: fmi3Boolean,
                    enter_event_mode: *mut fmi3Boolean,
                    terminate_simulation: *mut fmi3Boolean
                ) -> fmi3Status;
                SetTime fmi3SetTime set_time (instance: fmi3Instance, time: fmi3Float64) -> fmi3Status;
                SetContinuousStates fmi3SetContinuousStates set_continuous_states (
                    instance: fmi3Instance, continuous_states: *const fmi3Float64, n_continuous_states: usize
                ) -> fmi3Status;
                GetContinuousStateDerivatives fmi3GetContinuousStateDerivatives get_continuous_state_derivatives (
                    instance: fmi3Instance, derivatives: *mut fmi3Float64, n_continuous_states: usize
                ) -> fmi3Status;
                GetEventIndicators fmi3GetEventIndicators get_event_indicators (
                    instance: fmi3Instance, event_indicators: *mut fmi3Float64, n_event_indicators: usize
                ) -> fmi3Status;
                GetContinuousStates fmi3GetContinuousStates get_continuous_states (
                    instance: fmi3Instance, continuous_states: *mut fmi3Float64, n_continuous_states: usize
                ) -> fmi3Status;
                GetNominalsOfContinuousStates fmi3GetNominalsOfContinuousStates get_nominals_of_continuous_states (
                    instance: fmi3Instance, nominals: *mut fmi3Float64, n_continuous_states: usize
                ) -> fmi3Status;
                GetNumberOfEventIndicators fmi3GetNumberOfEventIndicators get_number_of_event_indicators (
                    instance: fmi3Instance, n_event_indicators: *mut usize
                ) -> fmi3Status;
                GetNumberOfContinuousStates fmi3GetNumberOfContinuousStates get_number_of_continuous_states (
                    instance: fmi3Instance, n_continuous_states: *mut usize
                ) -> fmi3Status;
                EnterStepMode fmi3EnterStepMode enter_step_mode (instance: fmi3Instance) -> fmi3Status;
                GetOutputDerivatives fmi3GetOutputDerivatives get_output_derivatives (
                    instance: fmi3Instance,
                    vr: *const fmi3ValueReference,
                    n_vr: usize,
                    orders: *const fmi3Int32,
                    values: *mut fmi3Float64,
                    n_values: usize
                ) -> fmi3Status;
                ActivateModelPartition fmi3ActivateModelPartition activate_model_partition (
                    instance: fmi3Instance, clock_reference: fmi3ValueReference, activation_time: fmi3Float64
                ) -> fmi3Status;
            }
        }
    };
}
