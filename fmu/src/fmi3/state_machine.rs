//! The FMI 3.0 Co-Simulation state machine (sections 2.3 and 4.2) for what this FMU
//! offers: Instantiated, Initialization Mode, Step Mode and Terminated (FMI 2.0's
//! StepComplete state is FMI 3.0's Step Mode). Event Mode is never entered
//! (`eventModeUsed` is refused, `hasEventMode="false"`), nor Configuration Mode (no
//! structural parameters) or Intermediate Update Mode (no intermediate update), so their
//! functions are allowed in no state.

use crate::standard::Call;
use crate::state_machine::State;

/// Defines [`Function`] from the `instance` and `refused` rows of [`crate::fmi3_functions!`].
macro_rules! define_function {
    (
        context {}
        global { $($global:tt)* }
        instance { $($variant:ident $c_name:ident $api:ident ($($argument:tt)*) -> $return:ty;)* }
        refused { $($r_variant:ident $r_c_name:ident $r_api:ident ($($r_argument:tt)*) -> $r_return:ty;)* }
    ) => {
        /// Every exported FMI 3.0 function that takes an instance.
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum Function {
            $($variant,)*
            $($r_variant,)*
        }

        impl Function {
            pub const ALL: &'static [Function] = &[$(Function::$variant,)* $(Function::$r_variant,)*];

            /// The C name, used in every log line about the call.
            pub fn name(self) -> &'static str {
                match self {
                    $(Function::$variant => stringify!($c_name),)*
                    $(Function::$r_variant => stringify!($r_c_name),)*
                }
            }
        }
    };
}

crate::fmi3_functions! { callback = [define_function] context = [] }

/// The states the instance functions of this FMU run in (Error, Fatal and FMI 2.0's
/// asynchronous states do not occur in FMI 3.0).
const INSTANTIATED: u16 = 1 << State::Instantiated as u16;
const INITIALIZATION_MODE: u16 = 1 << State::InitializationMode as u16;
const STEP_MODE: u16 = 1 << State::StepComplete as u16;
const TERMINATED: u16 = 1 << State::Terminated as u16;

impl Function {
    /// Why this FMU does not provide the function, for those it answers with fmi3Error
    /// wherever they are called.
    pub fn unsupported(self) -> Option<&'static str> {
        use Function::*;
        Some(match self {
            EnterEventMode | EvaluateDiscreteStates | UpdateDiscreteStates | EnterStepMode => {
                "Event Mode is not offered: hasEventMode=\"false\", and instantiation refuses eventModeUsed"
            }
            GetClock | SetClock | GetIntervalDecimal | GetIntervalFraction | GetShiftDecimal | GetShiftFraction
            | SetIntervalDecimal | SetIntervalFraction | SetShiftDecimal | SetShiftFraction => {
                "this FMU has no clocks: the controller's sample clock is internal"
            }
            EnterConfigurationMode | ExitConfigurationMode => "this FMU has no structural parameters",
            EnterContinuousTimeMode
            | CompletedIntegratorStep
            | SetTime
            | SetContinuousStates
            | GetContinuousStateDerivatives
            | GetEventIndicators
            | GetContinuousStates
            | GetNominalsOfContinuousStates
            | GetNumberOfEventIndicators
            | GetNumberOfContinuousStates => "a Model Exchange function; this FMU is Co-Simulation only",
            ActivateModelPartition => "a Scheduled Execution function; this FMU is Co-Simulation only",
            GetNumberOfVariableDependencies | GetVariableDependencies => {
                "providesPerElementDependencies=\"false\": the dependencies are those ModelStructure declares"
            }
            GetDirectionalDerivative => {
                "directional derivatives are not provided (providesDirectionalDerivatives=\"false\")"
            }
            GetAdjointDerivative => "adjoint derivatives are not provided (providesAdjointDerivatives=\"false\")",
            GetOutputDerivatives => "output derivatives are not provided (maxOutputDerivativeOrder=\"0\")",
            _ => return None,
        })
    }

    /// The states in which the standard allows the call, for what this FMU offers.
    fn allowed_mask(self) -> u16 {
        use Function::*;
        let settable = INSTANTIATED | INITIALIZATION_MODE | STEP_MODE | TERMINATED;
        let readable = settable;
        let writable = INSTANTIATED | INITIALIZATION_MODE | STEP_MODE;
        match self {
            // the super state FMU State Settable
            SetDebugLogging
            | FreeInstance
            | Reset
            | GetFMUState
            | SetFMUState
            | FreeFMUState
            | SerializedFMUStateSize
            | SerializeFMUState
            | DeserializeFMUState => settable,
            EnterInitializationMode => INSTANTIATED,
            ExitInitializationMode => INITIALIZATION_MODE,
            Terminate => STEP_MODE,
            GetFloat32 | GetFloat64 | GetInt8 | GetUInt8 | GetInt16 | GetUInt16 | GetInt32 | GetUInt32 | GetInt64
            | GetUInt64 | GetBoolean | GetString | GetBinary => readable,
            SetFloat32 | SetFloat64 | SetInt8 | SetUInt8 | SetInt16 | SetUInt16 | SetInt32 | SetUInt32 | SetInt64
            | SetUInt64 | SetBoolean | SetString | SetBinary => writable,
            DoStep => STEP_MODE,
            // provided nowhere, but callable where the standard allows them: the call is
            // refused with the reason
            GetNumberOfVariableDependencies | GetVariableDependencies => settable,
            GetDirectionalDerivative | GetAdjointDerivative => INITIALIZATION_MODE | STEP_MODE | TERMINATED,
            GetOutputDerivatives => STEP_MODE | TERMINATED,
            // the clocks' intervals and shifts are set up in Initialization Mode (section
            // 2.3.3); this FMU has none to set up
            GetIntervalDecimal | GetIntervalFraction | GetShiftDecimal | GetShiftFraction | SetIntervalDecimal
            | SetIntervalFraction | SetShiftDecimal | SetShiftFraction => INITIALIZATION_MODE,
            // the functions of states this FMU never enters, and of other interface types
            _ => 0,
        }
    }
}

impl Call for Function {
    fn name(self) -> &'static str {
        Function::name(self)
    }

    fn allowed_in(self, state: State) -> bool {
        self.allowed_mask() & (1 << state as u16) != 0
    }

    fn unsupported(self) -> Option<&'static str> {
        (self.allowed_mask() == 0).then(|| Function::unsupported(self)).flatten()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_fmi3_symbols() {
        let mut names: Vec<_> = Function::ALL.iter().map(|f| f.name()).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), Function::ALL.len());
        assert!(names.iter().all(|n| n.starts_with("fmi3")));
    }

    #[test]
    fn a_function_allowed_nowhere_says_why_and_none_runs_in_error_or_fatal() {
        for &f in Function::ALL {
            let nowhere = State::ALL.iter().all(|s| !f.allowed_in(*s));
            assert_eq!(nowhere, Call::unsupported(f).is_some(), "{}", f.name());
            assert!(!f.allowed_in(State::Error) && !f.allowed_in(State::Fatal), "{}", f.name());
        }
    }
}
