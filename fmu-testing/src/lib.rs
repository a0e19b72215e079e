//! A host for driving an FMU built with the `fmu` crate through its C entry points, for
//! the layer's own tests and the integration tests and benches of every FMU crate. A
//! dev-dependency only: nothing of it is in an FMU.
//!
//! * [`Exports`]: the FMU's `fmi2*` functions as plain function pointers, built with
//!   [`exports!`] from the symbols `fmu::export_fmu!` defines (both expand the one list
//!   of `fmu::fmi2_functions!`), so one harness drives any FMU linked into the test binary.
//! * [`host`]: the importer side: callback functions with a logger that records every
//!   message (instance, status, category, format, text), and a process-wide panic recorder.
//! * [`harness`]: call helpers (typed get/set, init, step, FMU state, serialize) and
//!   [`script`] runs that return a bitwise [`Trace`].
//! * [`standard`]: what the FMI 2.0 standard prescribes (the Co-Simulation state table,
//!   which variables may be set when, how a communication point must match), transcribed
//!   from the standard independently of the layer's own code.
//! * [`random`]: random call sequences (proptest) and their checker.
//! * [`checks`]: FMU state round trips, damaged buffers, threads against sequential runs.
//! * [`dependencies`]: ModelStructure's dependencies checked by perturbing every known.
//! * [`quiet`]: an instance without a logger, for benchmarks.
#![deny(unsafe_op_in_unsafe_fn)]

pub mod alloc;
pub mod checks;
pub mod dependencies;
pub mod harness;
pub mod host;
pub mod hostile;
pub mod quiet;
pub mod random;
pub mod script;
pub mod standard;

pub use checks::{assert_threads_match_sequential, check_buffer_refusals, check_fmu_state};
pub use dependencies::{check_declared_dependencies, Observed};
pub use harness::{ok, Harness, Instance};
pub use host::{install_panic_recorder, panic_count, panics_since, Host, LogRecord};
pub use quiet::QuietInstance;
pub use script::{assert_same_trace, Script, Trace};
pub use standard::{standard_allows, standard_table};

#[doc(hidden)]
pub use fmu;

#[allow(unused_imports)]
use std::os::raw::{c_char, c_int};

use fmu::ffi::*;
use fmu::{Description, State};

/// Defines [`Exports`] from the list of `fmu::fmi2_functions!`.
macro_rules! define_exports {
    (
        context {}
        global { $($g_name:ident $g_api:ident ($($g_arg:ident: $g_type:ty),*) -> $g_return:ty;)* }
        instance { $($variant:ident $i_name:ident $i_api:ident ($($i_arg:ident: $i_type:ty),*) -> $i_return:ty;)* }
    ) => {
        /// Every exported function of one FMU, plus its description and a state probe.
        /// Each function is a field named as the layer's body of it (`fmi2GetReal` is
        /// `get_real`).
        #[allow(clippy::type_complexity)]
        #[derive(Clone, Copy)]
        pub struct Exports {
            pub description: &'static Description,
            pub state_of: unsafe fn(fmi2Component) -> Option<State>,
            $(pub $g_api: unsafe extern "C" fn($($g_type),*) -> $g_return,)*
            $(pub $i_api: unsafe extern "C" fn($($i_type),*) -> $i_return,)*
        }
    };
}

fmu::fmi2_functions! { callback = [define_exports] context = [] }

/// Builds [`Exports`] from the symbols of `fmu::export_fmu!` in a module:
/// `exports!(plant_fmu)`, or `exports!(self)` where the model was exported in scope.
#[macro_export]
macro_rules! exports {
    ($($path:ident)::+) => {
        $crate::fmu::fmi2_functions! { callback = [$crate::__exports_value] context = [$($path)::+] }
    };
}

#[doc(hidden)]
#[macro_export]
macro_rules! __exports_value {
    (
        context { $($path:ident)::+ }
        global { $($g_name:ident $g_api:ident ($($g_arg:tt)*) -> $g_return:ty;)* }
        instance { $($variant:ident $i_name:ident $i_api:ident ($($i_arg:tt)*) -> $i_return:ty;)* }
    ) => {{
        #[allow(unused_imports)]
        use $($path)::+::*;
        $crate::Exports {
            description: fmu_description(),
            state_of: fmu_state_of,
            $($g_api: $g_name,)*
            $($i_api: $i_name,)*
        }
    }};
}
