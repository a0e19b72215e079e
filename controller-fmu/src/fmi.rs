//! The DualModeController FMU: the thin binding of [`crate::controller`] to the `fmu`
//! export layer. The variables are the fields of the controller's [`ControllerInputs`],
//! [`ControllerOutputs`] and [`ControllerParams`], each declared once where it is defined;
//! FMI itself is handled by the `fmu` crate.

use fmu::model_description::DefaultExperiment;
use fmu::{About, FmuModel, Log, StepError};
use serde::{Deserialize, Serialize};

use crate::controller::{Controller, ControllerInputs, ControllerOutputs, ControllerParams};

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct DualModeController {
    controller: Controller,
    /// The multi-sample notice is logged once per instance, not once per step.
    reported_held_inputs: bool,
}

impl FmuModel for DualModeController {
    const ABOUT: About = About {
        model_name: "DualModeController",
        model_identifier: "DualModeController",
            description: "Dual-mode on-off position controller for a pneumatic actuator: time-optimal bang-bang with a parabolic switching curve (mode 1), then relay feedback on position, velocity and differential pressure (mode 2) (the 1987 thesis, chapters 4 and 5)",
        version: env!("CARGO_PKG_VERSION"),
        author: "pneumatic-fmu project",
        default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 2.0, step_size: 1e-3 },
            documentation: &[
                "Sampling: the controller keeps its own clock, anchored at the start time: 200 Hz in mode 1 and 1 kHz otherwise. During fmi2DoStep(t, h) it takes every sample instant t_k with t <= t_k < t + h, using the inputs set before the call (held if several instants fall in one step). The resulting valve command is an output at t + h, so a master that passes it on at the next communication point adds one communication step of delay, as the thesis's interrupt-driven rig did with its sample period.",
                "Valves: c = +1 puts chamber 1 on supply and chamber 2 on exhaust; c = -1 the reverse; c = 0 (before the first move and while holding) keeps both on supply; scheme 4 also uses c = 2, both on exhaust.",
                "Scheme 4 samples at mode2.rate throughout and plans with its own model of the actuator (the scheme4.model.* parameters) and of the valve delays, taking a command as applied at the end of the communication step it was decided in; use a step no longer than its sample period. It ignores holdOnArrival: it ends every move vented and still by itself.",
            ],
    };
    type Inputs = ControllerInputs;
    type Outputs = ControllerOutputs;
    type Parameters = ControllerParams;

    fn initialize(
        params: ControllerParams,
        _inputs: &ControllerInputs,
        start_time: f64,
        _log: &Log,
    ) -> Result<Self, String> {
        let controller = Controller::new(params, start_time).map_err(|e| e.to_string())?;
        Ok(DualModeController { controller, reported_held_inputs: false })
    }

    fn outputs(&self) -> ControllerOutputs {
        self.controller.outputs()
    }

    fn do_step(&mut self, inputs: &ControllerInputs, t: f64, h: f64, log: &Log) -> Result<(), StepError> {
        let before = self.controller.outputs();
        // Every refusal of Controller::step leaves the controller unchanged (a step spanning
        // too many samples, a time too large to resolve the sample period): the instance
        // stays usable.
        let report = self.controller.step(t, h, inputs).map_err(|e| StepError::Refused(e.to_string()))?;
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
