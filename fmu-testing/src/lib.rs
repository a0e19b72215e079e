//! A host for driving an FMU built with the `fmu` crate through its C entry points, for
//! the layer's own tests and the integration tests and benches of every FMU crate. A
//! dev-dependency only: nothing of it is in an FMU.
//!
//! * [`Exports`] and [`Exports3`]: the FMU's `fmi2*` and `fmi3*` functions as plain
//!   function pointers, built with [`exports!`] and [`exports3!`] from the functions
//!   `fmu::export_fmu!` defines (both expand the lists of `fmu::fmi2_functions!` and
//!   `fmu::fmi3_functions!`), so one harness drives any FMU linked into the test binary,
//!   through either standard ([`Api`]).
//! * [`host`]: the importer side: callback functions with a logger that records every
//!   message (instance, status, category, format, text), and a process-wide panic recorder.
//! * [`harness`]: call helpers (typed get/set, init, step, FMU state, serialize) and
//!   [`script`] runs that return a bitwise [`Trace`].
//! * [`standard`]: what the FMI 2.0 and FMI 3.0 standards prescribe (the Co-Simulation
//!   state tables, which variables may be set when, how a communication point must
//!   match), transcribed from the standards independently of the layer's own code.
//! * [`random`]: random call sequences (proptest) and their checker.
//! * [`checks`]: FMU state round trips, damaged buffers, threads against sequential runs.
//! * [`dependencies`]: ModelStructure's dependencies checked by perturbing every known.
//! * [`quiet`]: an instance without a logger, for benchmarks.
#![deny(unsafe_op_in_unsafe_fn)]

pub mod alloc;
pub mod api;
pub mod checks;
pub mod dependencies;
pub mod harness;
mod harness3;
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
pub use quiet::{QuietInstance, QuietInstance3};
pub use script::{assert_same_trace, Script, Trace};
pub use standard::{standard_allows, standard_table};

#[doc(hidden)]
pub use fmu;

pub use api::{Api, Exports, Exports3, StatusCode};

/// Test functions that run checks through both standards' functions of an FMU crate:
/// `both_standards!(plant_fmu => check_a, check_b)`, with `fn check_a<A: Api>(h:
/// &Harness<A>)` in scope, defines the tests `fmi2::check_a` (through [`exports!`]) and
/// `fmi3::check_a` (through [`exports3!`]), and so on.
#[macro_export]
macro_rules! both_standards {
    ($fmu:ident => $($check:ident),* $(,)?) => {
        mod fmi2 {
            $(
                #[test]
                fn $check() {
                    super::$check(&$crate::Harness::new($crate::exports!($fmu)))
                }
            )*
        }
        mod fmi3 {
            $(
                #[test]
                fn $check() {
                    super::$check(&$crate::Harness::new($crate::exports3!($fmu)))
                }
            )*
        }
    };
}
