//! The DualModeController FMU: the thin binding of [`crate::controller`] to the `fmu`
//! export layer. The variables are the fields of the controller's [`ControllerInputs`],
//! [`ControllerOutputs`] and [`ControllerParams`], each declared once where it is defined;
//! FMI itself is handled by the `fmu` crate.

use fmu::model_description::{DefaultExperiment, Doc, PROJECT};
use fmu::{About, FmuModel, Log, StepError};
use serde::{Deserialize, Serialize};

use crate::controller::{Controller, ControllerInputs, ControllerOutputs, ControllerParams};

/// The largest communication step (s) at which the closed loop with the thesis plant
/// still settles within +-1 mm on EXP12 and EXP16-21 (the seven scheme-3 moves of Table
/// 5.1 with the best gains): over the final second of each 3 s record, |x_d - x| <= 1 mm,
/// at this step and at every step of a 0.1 ms grid below it; at 3.6 ms EXP16 and EXP20
/// leave the band. Measured with the Jacobi coupling (fmpy, libcosim and ecos give the same
/// numbers) and sensor feedback; [`STEP_SCAN`] is the measurement (`scripts/run
/// --step-scan`). A longer step is logged as a warning.
pub const LARGEST_SAFE_STEP: f64 = 3.5e-3;

/// The measurement behind [`LARGEST_SAFE_STEP`], as `scripts/run --step-scan` prints it:
/// communication step; the largest |x_d - x| and the largest peak-to-peak position over
/// the final second of any of the seven cases; how many stay within +-1 mm; how many
/// settle without a limit cycle (peak-to-peak < 1 mm).
pub const STEP_SCAN: &[&[&str]] = &[
    &["0.5 ms", "0.22 mm", "0.38 mm", "7 of 7", "7 of 7"],
    &["1 ms (default)", "0.26 mm", "0.44 mm", "7 of 7", "7 of 7"],
    &["2 ms", "0.47 mm", "0.89 mm", "7 of 7", "7 of 7"],
    &["2.5 ms", "0.60 mm", "1.05 mm", "7 of 7", "6 of 7"],
    &["3 ms", "0.80 mm", "1.37 mm", "7 of 7", "5 of 7"],
    &["3.5 ms (largest safe)", "0.97 mm", "1.72 mm", "7 of 7", "4 of 7"],
    &["3.6 ms", "1.06 mm", "1.63 mm", "5 of 7", "2 of 7"],
    &["4 ms", "1.09 mm", "1.91 mm", "5 of 7", "1 of 7"],
    &["5 ms", "1.54 mm", "2.87 mm", "4 of 7", "0 of 7"],
    &["10 ms", "6.13 mm", "11.49 mm", "0 of 7", "0 of 7"],
];

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct DualModeController {
    controller: Controller,
    /// The multi-sample notice (an event) is logged once per instance, not once per step.
    reported_held_inputs: bool,
    /// So is the warning about a step longer than [`LARGEST_SAFE_STEP`].
    reported_long_step: bool,
}

impl FmuModel for DualModeController {
    const ABOUT: About = About {
        model_name: "DualModeController",
        model_identifier: "DualModeController",
        description: "Dual-mode on-off position controller for a pneumatic actuator: time-optimal bang-bang with a parabolic switching curve (mode 1), then relay feedback on position, velocity and differential pressure (mode 2) (the 1987 thesis, chapters 4 and 5)",
        version: env!("CARGO_PKG_VERSION"),
        publisher: PROJECT,
        default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 2.0, step_size: 1e-3 },
        documentation: &[
            Doc::Heading("Sampling"),
            Doc::Paragraph("The controller keeps its own clock, anchored at the start time: 200 Hz in mode 1 and 1 kHz otherwise. During fmi2DoStep(t, h) it takes every sample instant t_k with t <= t_k < t + h, using the inputs set before the call (held if several instants fall in one step). The resulting valve command is an output at t + h, so a master that passes it on at the next communication point adds one communication step of delay, as the thesis's interrupt-driven rig did with its sample period."),
            Doc::Paragraph("Valves: c = +1 puts chamber 1 on supply and chamber 2 on exhaust; c = -1 the reverse; c = 0 (before the first move and while holding) keeps both on supply; scheme 4 also uses c = 2, both on exhaust."),
            Doc::Paragraph("Scheme 4 samples at mode2.rate throughout and plans with its own model of the actuator (the scheme4.model.* parameters) and of the valve delays, taking a command as applied at the end of the communication step it was decided in; use a step no longer than its sample period. It ignores holdOnArrival: it ends every move vented and still by itself."),
            Doc::Heading("Dependencies"),
            Doc::Paragraph("No output depends on an input within a communication point: the outputs change only at the controller's samples, inside fmi2DoStep, so ModelStructure lists no dependencies for Outputs and the controller never closes an algebraic loop with a plant. After initialization every output has its idle value (valves on supply, command 0, mode 0, error 0, not in position) whatever the parameters and inputs, so the InitialUnknowns depend on nothing either."),
            Doc::Heading("Tunable parameters"),
            Doc::Paragraph("Ksw, tau_c, Kp, arrival.xTolerance, arrival.vTolerance and targetChange.threshold are tunable: a master may set them between communication steps (in the StepComplete state), and the controller uses the new values from its next sample on; a value outside its range is refused and changes nothing. The target itself is the input target.x. Fixed: scheme (the structure of the law; the gains already reach the other schemes, scheme 3 with Kp = 0 being scheme 2 and scheme 2 with tau_c = 0 scheme 1), mode1.rate and mode2.rate (the controller hardware's sample clock, section 5.2, on which the sample instants are anchored), arrival.holdTime (the in-position monitor keeps a position history spaced by it), holdOnArrival and positionSource (the set-up of the rig), and the scheme4.* parameters (scheme 4 builds its plans and its identification of the load from them)."),
            Doc::Heading("Communication step"),
            Doc::Paragraph("Largest safe communication step: 3.5 ms. With the thesis plant (PneumaticActuator), the default Jacobi coupling and sensor feedback, EXP12 and EXP16-21 (the scheme-3 moves of Table 5.1 with the best gains) stay within +-1 mm over the final second of their 3 s records at every step up to 3.5 ms (checked on a 0.1 ms grid), and two of them leave the band at 3.6 ms. From 2.5 ms on a small limit cycle (1 mm or more peak to peak) appears inside the band, and at 10 ms the loop oscillates by several millimetres. Steps longer than the 1 ms mode-2 sample period also hold the inputs over several samples (see Sampling). A master that steps this FMU with a longer step gets a warning through the logger (category logStatusWarning, fmi2DoStep returning fmi2Warning) once per instance."),
            Doc::Table {
                caption: "The closed loop against the communication step (EXP12, EXP16-21; over the final second of each record)",
                header: &["step", "max |x_d - x|", "max peak-to-peak", "within +-1 mm", "settled (p-p < 1 mm)"],
                rows: STEP_SCAN,
            },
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
        Ok(DualModeController { controller, reported_held_inputs: false, reported_long_step: false })
    }

    fn retune(&mut self, params: ControllerParams, _log: &Log) -> Result<(), String> {
        self.controller.retune(params).map_err(|e| e.to_string())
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
            // a fact about sampling, not a fault: up to LARGEST_SAFE_STEP the closed loop
            // still settles within +-1 mm, so this is an event, the warning comes below
            self.reported_held_inputs = true;
            log.event_args(format_args!(
                "communication step {h} s spans {} controller samples; they all use the inputs of t = {t} (zero-order hold). A step no longer than the sample period gives the thesis's timing.",
                report.samples
            ));
        }
        if h > LARGEST_SAFE_STEP * (1.0 + 1e-9) && !self.reported_long_step {
            self.reported_long_step = true;
            log.warning_args(format_args!(
                "communication step {h} s is longer than the largest safe step {LARGEST_SAFE_STEP} s: with the thesis plant, EXP12 and EXP16-21 no longer settle within +-1 mm beyond it (documentation/index.html, Communication step)"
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

    fn check_restored(&self, time: f64) -> Result<(), String> {
        self.controller.check_restored(time)
    }
}

fmu::export_fmu!(DualModeController);
