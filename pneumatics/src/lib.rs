//! The physics of the on-off valve pneumatic actuator of the thesis (chapter 3), written
//! once for both users: the PneumaticActuator plant (`plant-fmu/src/model`, adaptive
//! integration of the full model) and scheme 4's own model of the actuator
//! (`controller-fmu/src/controller/scheme4/model.rs`, a reduced fixed-step model with its
//! own parameter values). Plain Rust: no FMI, no parameter declarations (each user
//! declares its own and passes the numbers), no state of its own beyond a delay line.
//!
//! * [`orifice`]: Sanville's flow (eqs 10-11) with a laminar band;
//! * [`chamber`]: chamber volumes and polytropic pressure rates (eqs 1-7);
//! * [`friction`]: sliding friction and the break-away force (eq 16, stick state);
//! * [`supply`]: the falling supply pressure (section 3.5.1);
//! * [`delay`]: the solenoid delay line of one valve.
//!
//! Each function is written in the order that keeps divisions and square roots off the
//! dependency chain, with the equation as printed as the test oracle in the same file.

pub mod chamber;
pub mod delay;
pub mod friction;
pub mod orifice;
pub mod supply;
