//! The PneumaticActuator FMU: the thin binding of [`crate::model`] to the `fmu` export
//! layer. The variables are the fields of the model's [`PlantInputs`], [`PlantOutputs`] and
//! [`PlantParams`], each declared once where it is defined; FMI itself is handled by the
//! `fmu` crate.

use fmu::model_description::{DefaultExperiment, Doc, PROJECT};
use fmu::{About, FmuModel, Log, StepError};
use serde::{Deserialize, Serialize};

use crate::model::{Plant, PlantInputs, PlantOutputs, PlantParams};

/// Longest communication step, in units of `solver.maxStep` (100 s at the default 1 ms):
/// bounds the run time of one fmi2DoStep (about 0.3 s of integration at most).
pub const MAX_STEP_IN_SOLVER_STEPS: f64 = 1e5;

/// The plant's time must resolve this fraction of `solver.maxStep` (1e-7 s at the default:
/// times up to about 8e8 s, 25 years).
pub const TIME_RESOLUTION_IN_SOLVER_STEPS: f64 = 1e-4;

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PneumaticActuator {
    plant: Plant,
}

impl FmuModel for PneumaticActuator {
    const ABOUT: About = About {
        model_name: "PneumaticActuator",
        model_identifier: "PneumaticActuator",
        description: "Low-friction symmetric pneumatic actuator with two 3/2 on-off valves, polytropic chambers, friction (eq 16) with stick/slip, optional friction brake, inertia load and end stops: the non-linear model of chapter 3 of the 1987 thesis",
        version: env!("CARGO_PKG_VERSION"),
        publisher: PROJECT,
        default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 2.0, step_size: 1e-3 },
        documentation: &[
            Doc::Heading("Conventions"),
            Doc::Paragraph("SI units, absolute pressures; x = 0 at the bump stop where chamber 1 is smallest; valve inputs false = chamber on supply, true = chamber on exhaust. Both valves start on supply (closed mode)."),
            Doc::Paragraph("Stepping: any communication step from 10 us to 1 s is accepted. The plant integrates internally with an adaptive embedded Runge-Kutta method, stepping exactly onto valve switch instants and locating stick/slip transitions and end-stop impacts, so results do not depend on the communication step."),
            Doc::Paragraph("Valve timing: a command received at a communication point takes effect after valve.firstDelay if both valves were at supply, otherwise after valve.switchDelay (a change to supply after valve.switchDelay + valve.supplyDelayOffset; the offset is 0 by default)."),
            Doc::Heading("Dependencies"),
            Doc::Paragraph("No output depends on an input within a communication point: the outputs are the state at the end of the last fmi2DoStep and what it gives with the inputs of that step (piston.a, piston.F_friction, the valve flows), so an input set at a communication point shows in the outputs from the next step on. ModelStructure therefore lists no dependencies for Outputs, and the plant closes no algebraic loop with a controller. In Initialization Mode the outputs are computed from the parameters and the inputs set so far: external.F can break the piston loose and sets piston.a, piston.F_friction and piston.stuck, and with valve.firstDelay = 0 a valve command switches its valve at once (chamber1.mdot, chamber2.mdot). piston.v and sensor.v start at 0 (the piston starts at rest)."),
            Doc::Heading("Parameters"),
            Doc::Paragraph("All parameters are fixed: they are set before initialization and keep their values for the run. The geometry (cylinder.*), the moving mass (load.m), the valves' orifice areas, critical ratio and delays (valve.*), the gas (gas.*) and the friction and brake coefficients (friction.*, brake.*) are properties of the hardware, identified once (chapter 3); the start values (initial.*, source.p0) only mean something at the start; the supply's fall rate and the exhaust pressure describe the rig's air supply; and the solver settings (solver.*) fix the integration a run is reproduced with. A force that changes during a run is the input external.F."),
        ],
    };
    type Inputs = PlantInputs;
    type Outputs = PlantOutputs;
    type Parameters = PlantParams;

    fn initialize(params: PlantParams, inputs: &PlantInputs, start_time: f64, _log: &Log) -> Result<Self, String> {
        let mut plant = Plant::new(params, start_time).map_err(|e| e.to_string())?;
        plant.set_inputs(inputs);
        Ok(PneumaticActuator { plant })
    }

    fn outputs(&self) -> PlantOutputs {
        self.plant.outputs()
    }

    fn do_step(&mut self, inputs: &PlantInputs, t: f64, h: f64, _log: &Log) -> Result<(), StepError> {
        // The layer accepts a communication point a few ulps before or after the plant's
        // time (a master's round-off); with a step shorter than that difference t + h would
        // lie before the plant's time, which the integrator rightly refuses.
        let start = self.plant.time();
        let end = (t + h).max(start);
        let max_step = self.plant.params().max_step;
        // One call's work is bounded: at least (end - start) / solver.maxStep internal
        // steps are taken, so a huge step (or a few ulps at a huge time) would keep the
        // importer waiting for hours. Refused; the instance stays usable.
        let max_span = MAX_STEP_IN_SOLVER_STEPS * max_step;
        // Written so that a NaN span is refused too.
        if (end - start).is_nan() || end - start > max_span {
            return Err(StepError::Refused(format!(
                "communicationStepSize = {h} s (to t = {end} from the plant's time {start}) is longer than {max_span} s ({MAX_STEP_IN_SOLVER_STEPS:e} x solver.maxStep); this FMU is meant for steps of 10 us to 1 s"
            )));
        }
        // The internal steps must be resolvable at this time.
        let ulp = f64::from_bits(start.abs().to_bits() + 1) - start.abs();
        if ulp > TIME_RESOLUTION_IN_SOLVER_STEPS * max_step {
            return Err(StepError::Refused(format!(
                "time {start} s is too large: its resolution {ulp:e} s is coarser than {:e} x solver.maxStep",
                TIME_RESOLUTION_IN_SOLVER_STEPS
            )));
        }
        self.plant.set_inputs(inputs);
        self.plant
            .advance_to(end)
            .map_err(|e| StepError::Failed(format!("integration from t = {t} to {end} failed: {e}")))
    }

    fn check_restored(&self, time: f64) -> Result<(), String> {
        self.plant.check_restored(time)
    }
}

fmu::export_fmu!(PneumaticActuator);
