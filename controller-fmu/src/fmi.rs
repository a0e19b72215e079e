//! The DualModeController FMU: the variable table and the thin mapping between FMU
//! variables and [`crate::controller`]. FMI itself is handled by the `fmu` crate.

use fmu::model_description::{DefaultExperiment, ModelInfo, Quantity, Variable};
use fmu::{FmuModel, Log, StepError, Values};
use serde::{Deserialize, Serialize};

use crate::controller::{Controller, ControllerInputs, ControllerParams, PositionSource, Scheme};

/// Value references: positions in the table below.
pub mod vr {
    pub const TARGET_X: u32 = 0;
    pub const PISTON_X: u32 = 1;
    pub const PISTON_V: u32 = 2;
    pub const CHAMBER1_P: u32 = 3;
    pub const CHAMBER2_P: u32 = 4;
    pub const VALVE1_TO_EXHAUST: u32 = 5;
    pub const VALVE2_TO_EXHAUST: u32 = 6;
    pub const COMMAND: u32 = 7;
    pub const MODE: u32 = 8;
    pub const ERROR: u32 = 9;
    pub const IN_POSITION: u32 = 10;
    pub const SCHEME: u32 = 11;
    pub const K_SW: u32 = 12;
    pub const TAU_C: u32 = 13;
    pub const K_P: u32 = 14;
    pub const MODE1_RATE: u32 = 15;
    pub const MODE2_RATE: u32 = 16;
    pub const X_TOLERANCE: u32 = 17;
    pub const V_TOLERANCE: u32 = 18;
    pub const HOLD_TIME: u32 = 19;
    pub const HOLD_ON_ARRIVAL: u32 = 20;
    pub const POSITION_SOURCE: u32 = 21;
    pub const TARGET_TOLERANCE: u32 = 22;
}

fn variables() -> Vec<Variable> {
    let d = ControllerParams::default();
    vec![
        Variable::real(vr::TARGET_X, "target.x", "Desired position x_d (m from the bump stop of chamber 1); a change larger than target.tolerance starts a new move (section 4.2)")
            .input().start_real(0.13).quantity(Quantity::Position),
        Variable::real(vr::PISTON_X, "piston.x", "Measured piston position x (section 3.4.3)")
            .input().start_real(0.03).quantity(Quantity::Position),
        Variable::real(vr::PISTON_V, "piston.v", "Measured piston velocity v = dx/dt (section 3.4.3)")
            .input().start_real(0.0).quantity(Quantity::Velocity),
        Variable::real(vr::CHAMBER1_P, "chamber1.p", "Absolute pressure p1 in chamber 1, used by scheme 3 as dp = p1 - p2")
            .input().start_real(6.5e5).quantity(Quantity::Pressure),
        Variable::real(vr::CHAMBER2_P, "chamber2.p", "Absolute pressure p2 in chamber 2, used by scheme 3 as dp = p1 - p2")
            .input().start_real(6.5e5).quantity(Quantity::Pressure),
        Variable::boolean(vr::VALVE1_TO_EXHAUST, "valve1.toExhaust", "Valve 1 command: true connects chamber 1 to exhaust, false to supply (section 3.2)")
            .output().discrete(),
        Variable::boolean(vr::VALVE2_TO_EXHAUST, "valve2.toExhaust", "Valve 2 command: true connects chamber 2 to exhaust, false to supply (section 3.2)")
            .output().discrete(),
        Variable::integer(vr::COMMAND, "command", "Relay command c: +1 chamber 1 to supply and 2 to exhaust, -1 the reverse, 0 both to supply (closed mode)")
            .output().discrete(),
        Variable::integer(vr::MODE, "mode", "Controller mode: 0 idle, 1 time-optimal (mode 1), 2 feedback (mode 2), 3 holding")
            .output().discrete(),
        Variable::real(vr::ERROR, "error", "Switching function e of the active law: x_d - x in mode 1; e of scheme 1, 2 or 3 in mode 2 (section 4.4)")
            .output().discrete().quantity(Quantity::Position),
        Variable::boolean(vr::IN_POSITION, "inPosition", "True once |x_d - x| and |v| have stayed within their tolerances for inPosition.holdTime (section 4.2)")
            .output().discrete(),
        Variable::integer(vr::SCHEME, "scheme", "Mode-2 feedback scheme: 1 position, 2 position + velocity, 3 position + velocity + differential pressure (sections 4.4, 5.4-5.6)")
            .parameter().start_integer(d.scheme as i32).range(1.0, 3.0),
        Variable::real(vr::K_SW, "Ksw", "Switching-curve constant K_sw: mode 1 ends when |x_d - x| <= K_sw v^2 moving toward the target (eq 4.3; Table 5.1: 0.16)")
            .parameter().start_real(d.k_sw).quantity(Quantity::SwitchingGain).min(0.0),
        Variable::real(vr::TAU_C, "tau_c", "Velocity feedback time constant tau_c of schemes 2 and 3 (Table 5.1, EXP12: 32 ms)")
            .parameter().start_real(d.tau_c).quantity(Quantity::Time).min(0.0),
        Variable::real(vr::K_P, "Kp", "Differential-pressure feedback gain K_p of scheme 3 (Table 5.1, EXP12: 92e-9 m^3/N)")
            .parameter().start_real(d.k_p).quantity(Quantity::Compliance).min(0.0),
        Variable::real(vr::MODE1_RATE, "mode1.rate", "Sampling rate in mode 1 (section 5.2: 200 Hz, limited by the squaring routine)")
            .parameter().start_real(d.mode1_rate).quantity(Quantity::Frequency).range(0.0, 1e6),
        Variable::real(vr::MODE2_RATE, "mode2.rate", "Sampling rate in mode 2, idle and holding (section 5.2: 1 kHz)")
            .parameter().start_real(d.mode2_rate).quantity(Quantity::Frequency).range(0.0, 1e6),
        Variable::real(vr::X_TOLERANCE, "inPosition.xTolerance", "Position band for inPosition (> 0; default 1 mm, the thesis's +-1 mm target band)")
            .parameter().start_real(d.x_tolerance).quantity(Quantity::Position).min(0.0),
        Variable::real(vr::V_TOLERANCE, "inPosition.vTolerance", "Velocity band for inPosition (> 0; default 5 mm/s)")
            .parameter().start_real(d.v_tolerance).quantity(Quantity::Velocity).min(0.0),
        Variable::real(vr::HOLD_TIME, "inPosition.holdTime", "Time both bands must hold before inPosition (default 0.1 s, the time a lock needs to engage, section 4.2)")
            .parameter().start_real(d.hold_time).quantity(Quantity::Time).min(0.0),
        Variable::boolean(vr::HOLD_ON_ARRIVAL, "holdOnArrival", "When true, both valves go to supply (mode 3) once in position, until the setpoint changes; false is the thesis's behaviour")
            .parameter().start_boolean(d.hold_on_arrival),
        Variable::integer(vr::POSITION_SOURCE, "positionSource", "0: position from the piston.x input; 1: integrate piston.v from the first sampled position, as the thesis's rig did (sections 3.4.3, 5.2)")
            .parameter().start_integer(d.position_source as i32).range(0.0, 1.0),
        Variable::real(vr::TARGET_TOLERANCE, "target.tolerance", "Smallest change of target.x that starts a new move (> 0; default 1 um, far below the 80 um position resolution of Table 3.1)")
            .parameter().start_real(d.target_tolerance).quantity(Quantity::Position).min(0.0),
    ]
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct DualModeController {
    controller: Controller,
    /// The multi-sample notice is logged once per instance, not once per step.
    reported_held_inputs: bool,
}

fn params_from(values: &Values) -> Result<ControllerParams, String> {
    let scheme = Scheme::try_from(values.integer(vr::SCHEME)).map_err(|e| e.to_string())?;
    let position_source = PositionSource::try_from(values.integer(vr::POSITION_SOURCE)).map_err(|e| e.to_string())?;
    Ok(ControllerParams {
        scheme,
        k_sw: values.real(vr::K_SW),
        tau_c: values.real(vr::TAU_C),
        k_p: values.real(vr::K_P),
        mode1_rate: values.real(vr::MODE1_RATE),
        mode2_rate: values.real(vr::MODE2_RATE),
        x_tolerance: values.real(vr::X_TOLERANCE),
        v_tolerance: values.real(vr::V_TOLERANCE),
        hold_time: values.real(vr::HOLD_TIME),
        hold_on_arrival: values.boolean(vr::HOLD_ON_ARRIVAL),
        position_source,
        target_tolerance: values.real(vr::TARGET_TOLERANCE),
    })
}

impl FmuModel for DualModeController {
    fn model_info() -> ModelInfo {
        ModelInfo {
            model_name: "DualModeController".into(),
            model_identifier: "DualModeController".into(),
            description: "Dual-mode on-off position controller for a pneumatic actuator: time-optimal bang-bang with a parabolic switching curve (mode 1), then relay feedback on position, velocity and differential pressure (mode 2) (the 1987 thesis, chapters 4 and 5)".into(),
            version: env!("CARGO_PKG_VERSION").into(),
            author: "pneumatic-fmu project".into(),
            variables: variables(),
            default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 2.0, step_size: 1e-3 },
            documentation: vec![
                "Sampling: the controller keeps its own clock, anchored at the start time: 200 Hz in mode 1 and 1 kHz otherwise. During fmi2DoStep(t, h) it takes every sample instant t_k with t <= t_k < t + h, using the inputs set before the call (held if several instants fall in one step). The resulting valve command is an output at t + h, so a master that passes it on at the next communication point adds one communication step of delay, as the thesis's interrupt-driven rig did with its sample period.".into(),
                "Valves: c = +1 puts chamber 1 on supply and chamber 2 on exhaust; c = -1 the reverse; c = 0 (before the first move and while holding) keeps both on supply.".into(),
            ],
        }
    }

    fn initialize(values: &Values, start_time: f64, _log: &Log) -> Result<Self, String> {
        let params = params_from(values)?;
        let controller = Controller::new(params, start_time).map_err(|e| e.to_string())?;
        Ok(DualModeController { controller, reported_held_inputs: false })
    }

    fn write_outputs(&self, values: &mut Values) {
        let out = self.controller.outputs();
        values.set_boolean(vr::VALVE1_TO_EXHAUST, out.valve1_to_exhaust);
        values.set_boolean(vr::VALVE2_TO_EXHAUST, out.valve2_to_exhaust);
        values.set_integer(vr::COMMAND, out.command);
        values.set_integer(vr::MODE, out.mode);
        values.set_real(vr::ERROR, out.error);
        values.set_boolean(vr::IN_POSITION, out.in_position);
    }

    fn do_step(&mut self, values: &Values, t: f64, h: f64, log: &Log) -> Result<(), StepError> {
        let inputs = ControllerInputs {
            target_x: values.real(vr::TARGET_X),
            x: values.real(vr::PISTON_X),
            v: values.real(vr::PISTON_V),
            p1: values.real(vr::CHAMBER1_P),
            p2: values.real(vr::CHAMBER2_P),
        };
        let before = self.controller.outputs();
        // Every refusal of Controller::step leaves the controller unchanged (a step spanning
        // too many samples, a time too large to resolve the sample period): the instance
        // stays usable.
        let report = self.controller.step(t, h, &inputs).map_err(|e| StepError::Refused(e.to_string()))?;
        if report.samples > 1 && !self.reported_held_inputs {
            self.reported_held_inputs = true;
            log.warning_args(format_args!(
                "communication step {h} s spans {} controller samples; they all use the inputs of t = {t} (zero-order hold). Use a step no longer than the sample period for the thesis's behaviour.",
                report.samples
            ));
        }
        let after = self.controller.outputs();
        if after.mode != before.mode {
            log.event_args(format_args!(
                "t = {t}: mode {} -> {} (error {:.6} m)",
                before.mode, after.mode, after.error
            ));
        }
        if after.in_position != before.in_position {
            log.event_args(format_args!("t = {t}: inPosition = {}", after.in_position));
        }
        Ok(())
    }
}

fmu::export_fmu!(DualModeController);
