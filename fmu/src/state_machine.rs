//! The per-instance states, shared by both standards (FMI 3.0's Step Mode is
//! [`State::StepComplete`]), and the state machine of FMI 2.0 Co-Simulation (section
//! 4.2.4): which functions may be called in which state. Asynchronous stepping is not
//! offered, so `StepInProgress` is never entered, but the table keeps it for completeness.
//! FMI 3.0's table is [`crate::fmi3::Function`]'s.

use crate::standard::Call;

#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum State {
    Instantiated,
    InitializationMode,
    StepComplete,
    StepInProgress,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
    Fatal,
}

impl State {
    pub const ALL: [State; 9] = [
        State::Instantiated,
        State::InitializationMode,
        State::StepComplete,
        State::StepInProgress,
        State::StepFailed,
        State::StepCanceled,
        State::Terminated,
        State::Error,
        State::Fatal,
    ];

    const fn bit(self) -> u16 {
        1 << self as u16
    }
}

/// Defines [`Function`] from the `instance` rows of [`crate::fmi2_functions!`].
macro_rules! define_function {
    (
        context {}
        global { $($global:tt)* }
        instance { $($variant:ident $c_name:ident $api:ident ($($argument:tt)*) -> $return:ty;)* }
    ) => {
        /// Every exported function that takes an instance.
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum Function {
            $($variant,)*
        }

        impl Function {
            pub const ALL: &'static [Function] = &[$(Function::$variant,)*];

            /// The C name, used in every log line about the call.
            pub fn name(self) -> &'static str {
                match self {
                    $(Function::$variant => stringify!($c_name),)*
                }
            }
        }
    };
}

crate::fmi2_functions! { callback = [define_function] context = [] }

impl Function {
    /// The states in which the standard allows the call.
    fn allowed_mask(self) -> u16 {
        use Function::*;
        use State::*;
        let any_but_fatal = Instantiated.bit()
            | InitializationMode.bit()
            | StepComplete.bit()
            | StepInProgress.bit()
            | StepFailed.bit()
            | StepCanceled.bit()
            | Terminated.bit()
            | Error.bit();
        let not_stepping = any_but_fatal & !StepInProgress.bit();
        let readable = InitializationMode.bit()
            | StepComplete.bit()
            | StepFailed.bit()
            | StepCanceled.bit()
            | Terminated.bit()
            | Error.bit();
        let writable = Instantiated.bit() | InitializationMode.bit() | StepComplete.bit();
        match self {
            SetDebugLogging => any_but_fatal,
            FreeInstance | Reset => not_stepping,
            GetFMUstate
            | SetFMUstate
            | FreeFMUstate
            | SerializedFMUstateSize
            | SerializeFMUstate
            | DeSerializeFMUstate => not_stepping,
            SetupExperiment | EnterInitializationMode => Instantiated.bit(),
            ExitInitializationMode => InitializationMode.bit(),
            Terminate => StepComplete.bit() | StepFailed.bit(),
            GetReal | GetInteger | GetBoolean | GetString | GetDirectionalDerivative => readable,
            SetReal | SetInteger | SetBoolean | SetString | SetRealInputDerivatives => writable,
            GetRealOutputDerivatives => readable & !InitializationMode.bit(),
            DoStep => StepComplete.bit(),
            CancelStep => StepInProgress.bit(),
            GetStatus | GetRealStatus | GetIntegerStatus | GetBooleanStatus | GetStringStatus => {
                StepComplete.bit() | StepInProgress.bit() | StepFailed.bit() | Terminated.bit()
            }
        }
    }

    pub fn allowed_in(self, state: State) -> bool {
        self.allowed_mask() & state.bit() != 0
    }
}

impl Call for Function {
    fn name(self) -> &'static str {
        Function::name(self)
    }

    fn allowed_in(self, state: State) -> bool {
        Function::allowed_in(self, state)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fatal_allows_nothing_and_every_function_has_a_state() {
        for &f in Function::ALL {
            assert!(!f.allowed_in(State::Fatal), "{} allowed in Fatal", f.name());
            assert!(State::ALL.iter().any(|s| f.allowed_in(*s)), "{} allowed nowhere", f.name());
        }
    }

    #[test]
    fn names_are_unique_fmi2_symbols() {
        let mut names: Vec<_> = Function::ALL.iter().map(|f| f.name()).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), Function::ALL.len());
        assert!(names.iter().all(|n| n.starts_with("fmi2")));
    }
}
