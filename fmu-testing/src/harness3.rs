//! Every FMI 3.0 function called with well-formed arguments, for the state-machine probes:
//! one readable variable of the function's type where there is one (none of the types the
//! FMU has no variable of), `n = 0` where nothing fits, a step at t = 0, the experiment at
//! t = 0.

use std::os::raw::c_void;
use std::ptr;

use fmu::fmi3::ffi::*;
use fmu::fmi3::Function;
use model_description::{Causality, Value, ValueType};

use crate::api::Exports3;
use crate::harness::ok;
use crate::host::Host;

/// # Safety
/// `c` must be NULL or an instance of this FMU (live or freed).
pub(crate) unsafe fn call_well_formed3(x: &Exports3, host: &Host, c: *mut c_void, f: Function) -> fmi3Status {
    let _ = host;
    let info = &x.description.info;
    let readable = |ty| info.variables.iter().find(|v| v.value_type == ty).map(|v| v.value_reference);
    let one = |v: Option<u32>| -> (Vec<u32>, usize) {
        match v {
            Some(vr) => (vec![vr], 1),
            None => (vec![0], 0),
        }
    };
    let real_input = info.variables.iter().find(|v| v.value_type == ValueType::Real && v.causality == Causality::Input);
    let (mut f64s, mut i32s, mut bools, mut strings) = ([0.0f64], [0i32], [0u8], [ptr::null::<i8>()]);
    let (mut f32s, mut i8s, mut u8s, mut i16s, mut u16s, mut u32s, mut i64s, mut u64s) =
        ([0f32], [0i8], [0u8], [0i16], [0u16], [0u32], [0i64], [0u64]);
    let (mut sizes, mut binaries, mut clocks) = ([0usize], [ptr::null::<u8>()], [0u8]);
    let mut state: fmi3FMUState = ptr::null_mut();
    let (mut size, mut flag, mut flags, mut t) = (0usize, 0u8, [0u8; 4], 0.0f64);
    let none = ptr::null::<fmi3ValueReference>();
    use Function::*;
    // SAFETY: `c` is NULL or an instance of this FMU (the caller's contract); every array
    // argument points to a local of the announced length or is NULL with n = 0.
    unsafe {
        match f {
            SetDebugLogging => (x.set_debug_logging)(c, fmi3True, 0, ptr::null()),
            FreeInstance => {
                (x.free_instance)(c);
                fmi3Status::fmi3OK
            }
            EnterInitializationMode => (x.enter_initialization_mode)(c, fmi3False, 0.0, 0.0, fmi3False, 0.0),
            ExitInitializationMode => (x.exit_initialization_mode)(c),
            Terminate => (x.terminate)(c),
            Reset => (x.reset)(c),
            GetFloat64 => {
                let (v, n) = one(readable(ValueType::Real));
                (x.get_float64)(c, v.as_ptr(), n, f64s.as_mut_ptr(), n)
            }
            GetInt32 => {
                let (v, n) = one(readable(ValueType::Integer));
                (x.get_int32)(c, v.as_ptr(), n, i32s.as_mut_ptr(), n)
            }
            GetBoolean => {
                let (v, n) = one(readable(ValueType::Boolean));
                (x.get_boolean)(c, v.as_ptr(), n, bools.as_mut_ptr(), n)
            }
            GetString => {
                let (v, n) = one(readable(ValueType::String));
                (x.get_string)(c, v.as_ptr(), n, strings.as_mut_ptr(), n)
            }
            GetFloat32 => (x.get_float32)(c, none, 0, f32s.as_mut_ptr(), 0),
            GetInt8 => (x.get_int8)(c, none, 0, i8s.as_mut_ptr(), 0),
            GetUInt8 => (x.get_uint8)(c, none, 0, u8s.as_mut_ptr(), 0),
            GetInt16 => (x.get_int16)(c, none, 0, i16s.as_mut_ptr(), 0),
            GetUInt16 => (x.get_uint16)(c, none, 0, u16s.as_mut_ptr(), 0),
            GetUInt32 => (x.get_uint32)(c, none, 0, u32s.as_mut_ptr(), 0),
            GetInt64 => (x.get_int64)(c, none, 0, i64s.as_mut_ptr(), 0),
            GetUInt64 => (x.get_uint64)(c, none, 0, u64s.as_mut_ptr(), 0),
            GetBinary => (x.get_binary)(c, none, 0, sizes.as_mut_ptr(), binaries.as_mut_ptr(), 0),
            SetFloat64 => match real_input.map(|v| (v.value_reference, v.start.clone())) {
                Some((vr, Some(Value::Real(s)))) => (x.set_float64)(c, &vr, 1, &s, 1),
                _ => (x.set_float64)(c, none, 0, ptr::null(), 0),
            },
            SetInt32 => (x.set_int32)(c, none, 0, ptr::null(), 0),
            SetBoolean => (x.set_boolean)(c, none, 0, ptr::null(), 0),
            SetString => (x.set_string)(c, none, 0, ptr::null(), 0),
            SetFloat32 => (x.set_float32)(c, none, 0, ptr::null(), 0),
            SetInt8 => (x.set_int8)(c, none, 0, ptr::null(), 0),
            SetUInt8 => (x.set_uint8)(c, none, 0, ptr::null(), 0),
            SetInt16 => (x.set_int16)(c, none, 0, ptr::null(), 0),
            SetUInt16 => (x.set_uint16)(c, none, 0, ptr::null(), 0),
            SetUInt32 => (x.set_uint32)(c, none, 0, ptr::null(), 0),
            SetInt64 => (x.set_int64)(c, none, 0, ptr::null(), 0),
            SetUInt64 => (x.set_uint64)(c, none, 0, ptr::null(), 0),
            SetBinary => (x.set_binary)(c, none, 0, ptr::null(), ptr::null(), 0),
            GetFMUState => {
                let s = (x.get_fmu_state)(c, &mut state);
                if s == fmi3Status::fmi3OK {
                    ok((x.free_fmu_state)(c, &mut state));
                }
                s
            }
            SetFMUState => (x.set_fmu_state)(c, ptr::null_mut()),
            FreeFMUState => (x.free_fmu_state)(c, &mut state),
            SerializedFMUStateSize => (x.serialized_fmu_state_size)(c, ptr::null_mut(), &mut size),
            SerializeFMUState => (x.serialize_fmu_state)(c, ptr::null_mut(), ptr::null_mut(), 0),
            DeserializeFMUState => (x.deserialize_fmu_state)(c, ptr::null(), 0, &mut state),
            DoStep => {
                let [a, b, d, _] = &mut flags;
                (x.do_step)(c, 0.0, 1e-3, fmi3True, a, b, d, &mut t)
            }
            EnterEventMode => (x.enter_event_mode)(c),
            GetClock => (x.get_clock)(c, none, 0, clocks.as_mut_ptr()),
            SetClock => (x.set_clock)(c, none, 0, clocks.as_ptr()),
            GetNumberOfVariableDependencies => (x.get_number_of_variable_dependencies)(c, 0, &mut size),
            GetVariableDependencies => (x.get_variable_dependencies)(
                c,
                0,
                ptr::null_mut(),
                ptr::null_mut(),
                ptr::null_mut(),
                ptr::null_mut(),
                0,
            ),
            GetDirectionalDerivative => {
                (x.get_directional_derivative)(c, none, 0, none, 0, ptr::null(), 0, ptr::null_mut(), 0)
            }
            GetAdjointDerivative => (x.get_adjoint_derivative)(c, none, 0, none, 0, ptr::null(), 0, ptr::null_mut(), 0),
            EnterConfigurationMode => (x.enter_configuration_mode)(c),
            ExitConfigurationMode => (x.exit_configuration_mode)(c),
            GetIntervalDecimal => (x.get_interval_decimal)(c, none, 0, ptr::null_mut(), ptr::null_mut()),
            GetIntervalFraction => {
                (x.get_interval_fraction)(c, none, 0, ptr::null_mut(), ptr::null_mut(), ptr::null_mut())
            }
            GetShiftDecimal => (x.get_shift_decimal)(c, none, 0, ptr::null_mut()),
            GetShiftFraction => (x.get_shift_fraction)(c, none, 0, ptr::null_mut(), ptr::null_mut()),
            SetIntervalDecimal => (x.set_interval_decimal)(c, none, 0, ptr::null()),
            SetIntervalFraction => (x.set_interval_fraction)(c, none, 0, ptr::null(), ptr::null()),
            SetShiftDecimal => (x.set_shift_decimal)(c, none, 0, ptr::null()),
            SetShiftFraction => (x.set_shift_fraction)(c, none, 0, ptr::null(), ptr::null()),
            EvaluateDiscreteStates => (x.evaluate_discrete_states)(c),
            UpdateDiscreteStates => {
                let [a, b, d, e] = &mut flags;
                (x.update_discrete_states)(c, a, b, d, e, &mut flag, &mut t)
            }
            EnterContinuousTimeMode => (x.enter_continuous_time_mode)(c),
            CompletedIntegratorStep => {
                let [a, b, ..] = &mut flags;
                (x.completed_integrator_step)(c, fmi3True, a, b)
            }
            SetTime => (x.set_time)(c, 0.0),
            SetContinuousStates => (x.set_continuous_states)(c, ptr::null(), 0),
            GetContinuousStateDerivatives => (x.get_continuous_state_derivatives)(c, ptr::null_mut(), 0),
            GetEventIndicators => (x.get_event_indicators)(c, ptr::null_mut(), 0),
            GetContinuousStates => (x.get_continuous_states)(c, ptr::null_mut(), 0),
            GetNominalsOfContinuousStates => (x.get_nominals_of_continuous_states)(c, ptr::null_mut(), 0),
            GetNumberOfEventIndicators => (x.get_number_of_event_indicators)(c, &mut size),
            GetNumberOfContinuousStates => (x.get_number_of_continuous_states)(c, &mut size),
            EnterStepMode => (x.enter_step_mode)(c),
            GetOutputDerivatives => (x.get_output_derivatives)(c, none, 0, ptr::null(), ptr::null_mut(), 0),
            ActivateModelPartition => (x.activate_model_partition)(c, 0, 0.0),
        }
    }
}
