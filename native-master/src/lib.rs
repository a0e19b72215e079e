//! The native master of the sweep engine (`pneumatic_fmu.masters.native`): Python loads
//! and instantiates both FMUs with fmpy, then hands their instances and C functions to this
//! library, which runs each whole run (reset, parameters, initialisation, every
//! communication step, recording of the columns asked for) without returning to Python.
//!
//! * [`api`]: the FMI 2.0 functions a master calls, as a table of C function pointers;
//! * [`runner`]: the closed loop in the fmpy master's call order;
//! * [`capi`]: the C functions ctypes calls;
//! * [`library`]: `dlopen` of an FMU binary, for `floor-master` (examples/) and the tests.

pub mod api;
pub mod capi;
#[cfg(unix)]
pub mod library;
pub mod runner;
