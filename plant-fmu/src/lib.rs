//! PneumaticActuator: the thesis's non-linear pneumatic actuator model as an FMI 2.0
//! Co-Simulation FMU. `model` is the plain physics; `fmi` binds it to the `fmu` export
//! layer.
#![deny(unsafe_op_in_unsafe_fn)]

pub mod fmi;
pub mod model;

pub use fmi::*;
