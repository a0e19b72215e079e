//! DualModeController: the thesis's dual-mode on-off position controller as an FMI 2.0
//! Co-Simulation FMU. `controller` is the plain control logic; `fmi` binds it to the
//! `fmu` export layer.
#![deny(unsafe_op_in_unsafe_fn)]

pub mod controller;
pub mod fmi;

pub use fmi::*;
