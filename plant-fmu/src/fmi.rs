//! The PneumaticActuator FMU: the variable table and the thin mapping between FMU
//! variables and [`crate::model`]. FMI itself is handled by the `fmu` crate.

use fmu::model_description::{DefaultExperiment, ModelInfo, Quantity, Variable};
use fmu::{FmuModel, Log, StepError, Values};
use serde::{Deserialize, Serialize};

use crate::model::params::{METHOD_BOGACKI_SHAMPINE, METHOD_DORMAND_PRINCE, PARAMETER_NAMES};
use crate::model::{Plant, PlantParams};

/// Longest communication step, in units of `solver.maxStep` (100 s at the default 1 ms):
/// bounds the run time of one fmi2DoStep (about 0.3 s of integration at most).
pub const MAX_STEP_IN_SOLVER_STEPS: f64 = 1e5;

/// The plant's time must resolve this fraction of `solver.maxStep` (1e-7 s at the default:
/// times up to about 8e8 s, 25 years).
pub const TIME_RESOLUTION_IN_SOLVER_STEPS: f64 = 1e-4;

/// Value references: positions in the table below. Real parameters follow the outputs, in
/// the order of [`PARAMETER_NAMES`]; the integer parameter `solver.method` comes last.
pub mod vr {
    pub const VALVE1_TO_EXHAUST: u32 = 0;
    pub const VALVE2_TO_EXHAUST: u32 = 1;
    pub const LOAD_F: u32 = 2;
    pub const PISTON_X: u32 = 3;
    pub const PISTON_V: u32 = 4;
    pub const PISTON_A: u32 = 5;
    pub const CHAMBER1_P: u32 = 6;
    pub const CHAMBER2_P: u32 = 7;
    pub const DP: u32 = 8;
    pub const FRICTION_F: u32 = 9;
    pub const VALVE1_MDOT: u32 = 10;
    pub const VALVE2_MDOT: u32 = 11;
    pub const SUPPLY_P: u32 = 12;
    pub const PISTON_STUCK: u32 = 13;
    pub const SENSOR_X: u32 = 14;
    pub const SENSOR_V: u32 = 15;
    pub const SENSOR_P1: u32 = 16;
    pub const SENSOR_P2: u32 = 17;
    pub const FIRST_PARAMETER: u32 = 18;
    /// `solver.method` (Integer), after the Real parameters.
    pub const SOLVER_METHOD: u32 = FIRST_PARAMETER + super::PARAMETER_NAMES.len() as u32;
}

type ParameterSpec = (&'static str, Quantity, Option<f64>, Option<f64>, &'static str);

/// (name, quantity, min, max, description) of each parameter; the default comes from
/// [`PlantParams::default`], the exclusive bounds and the bounds that depend on other
/// parameters are checked by [`PlantParams::validate`]. The declared ranges are generous
/// physical limits (a gram to 100 t, up to 1000 bar, ...) that keep the model away from
/// magnitudes where the integration cannot work (an acceleration of 1e23 m/s^2, a dead
/// volume of 1e-300 m^3); the layer refuses values outside them when they are set.
const PARAMETERS: [ParameterSpec; 31] = [
    ("load.m", Quantity::Mass, Some(1e-3), Some(1e5), "Moving mass m of piston and inertia load, > 0 (Table 4.2: 37 kg)"),
    ("piston.A", Quantity::Area, Some(1e-6), Some(1.0), "Annular piston area A of the symmetric actuator, > 0 (Tables 3.2-4.2: 2.9e-3 m^2; 63.5 mm bore, 18 mm rod)"),
    ("cylinder.L", Quantity::Position, Some(1e-3), Some(10.0), "Stroke L, > 0 (Table 4.2: 300 mm)"),
    ("valve.A_supply", Quantity::Area, Some(0.0), Some(1e-3), "Effective orifice area A_O1 of the supply path of each valve (Table 4.2: 3.1e-6 m^2, section 3.5)"),
    ("valve.A_exhaust", Quantity::Area, Some(0.0), Some(1e-3), "Effective orifice area A_O2 of the exhaust path of each valve (Table 4.2: 4.6e-6 m^2, section 3.5)"),
    ("valve.b", Quantity::Ratio, Some(0.0), Some(1.0), "Critical pressure ratio b of the Sanville flow formula (eqs 10-11), in [0, 1); not given by the thesis: 0.3, typical of small solenoid valves"),
    ("valve.laminarBand", Quantity::Ratio, Some(0.0), Some(1.0), "Width in pressure ratio of the linear (laminar) flow region next to r = 1 (ISO 6358 style), in (0, 1 - b); keeps the flow slope finite; not in the thesis"),
    ("valve.firstDelay", Quantity::Time, Some(0.0), Some(10.0), "Dead time of a command change made while both valves are at supply (closed mode), >= 0 (Table 4.2 solenoid dead time: 30 ms, section 3.5.1)"),
    ("valve.switchDelay", Quantity::Time, Some(0.0), Some(10.0), "Dead time of every later valve command change, >= 0 (section 4.3.1 bounds the AC solenoid delay at 10 ms)"),
    ("friction.F_C", Quantity::Force, Some(0.0), Some(1e5), "Coulomb friction F_C of actuator and load while sliding (eq 16, Table 4.2: 22 N)"),
    ("friction.C_FV", Quantity::ViscousDamping, Some(0.0), Some(1e6), "Velocity friction coefficient C_FV before the first reversal of motion (Table 4.2: 75 N s/m, section 3.6.1)"),
    ("friction.C_FV_reversed", Quantity::ViscousDamping, Some(0.0), Some(1e6), "Velocity friction coefficient C_FV after the first reversal of motion (Table 4.2: 375 N s/m, section 3.6.1)"),
    ("friction.C_FA", Quantity::AccelerationFriction, Some(0.0), Some(1e5), "Acceleration friction coefficient C_FA (eq 16), in [0, load.m); 0 because Table 4.2 drops the term (section 3.6.1 measured 43 N s^2/m but replaced it by the C_FV switch)"),
    ("friction.C_FP", Quantity::Area, Some(0.0), Some(1.0), "Pressure-difference friction coefficient C_FP, an area (eq 16, Table 4.2: 30e-5 m^2; printed there as m^-2)"),
    ("friction.F_static", Quantity::Force, Some(0.0), Some(1e5), "Static (break-away) friction of actuator and load; below F_C it acts as F_C (section 3.6.1 reports no separate stiction: 22 N)"),
    ("brake.F_C", Quantity::Force, Some(0.0), Some(1e5), "Coulomb friction of the optional friction brake (section 5.7); 0 = no brake"),
    ("brake.F_static", Quantity::Force, Some(0.0), Some(1e5), "Static friction of the friction brake (section 5.7); below brake.F_C it acts as brake.F_C"),
    ("brake.C_V", Quantity::ViscousDamping, Some(0.0), Some(1e6), "Viscous friction coefficient of the friction brake (section 5.7)"),
    ("gas.n", Quantity::Ratio, Some(1.0), Some(1.67), "Polytropic exponent n of the chamber processes, in [1, 1.67] (section 3.5.1, Table 4.2: 1.27)"),
    ("gas.T", Quantity::Temperature, Some(1.0), Some(2000.0), "Gas temperature T_s, constant, > 0 (section 3.3.1, Table 4.2: 293 K)"),
    ("gas.R", Quantity::GasConstant, Some(1.0), Some(1e5), "Specific gas constant R of air, > 0 (287 J/(kg K))"),
    ("supply.p0", Quantity::Pressure, Some(0.0), Some(1e8), "Absolute supply pressure p_s0 at the start time (Table 4.2: 6.50 bar, i.e. about 5.5 bar gauge)"),
    ("supply.k", Quantity::PressureRate, Some(0.0), Some(1e8), "Rate of fall k_ps of the supply pressure, p_s = p_s0 - k_ps t, never below exhaust.p (section 3.5.1, Table 4.2: 0.17 bar/s)"),
    ("exhaust.p", Quantity::Pressure, Some(0.0), Some(1e8), "Absolute exhaust pressure p_e, > 0 (Table 4.2: 1.0 bar)"),
    ("chamber1.p0", Quantity::Pressure, Some(0.0), Some(1e8), "Initial absolute pressure of chamber 1 (Table 4.2: 6.50 bar, closed mode)"),
    ("chamber2.p0", Quantity::Pressure, Some(0.0), Some(1e8), "Initial absolute pressure of chamber 2 (Table 4.2: 6.50 bar, closed mode)"),
    ("chamber1.V_dead", Quantity::Volume, Some(1e-8), Some(1.0), "Dead volume of chamber 1 at x = 0, > 0; not in the thesis: 15 cm^3 for ports, valve passages and end cap with valves at the cylinder (section 3.4.2)"),
    ("chamber2.V_dead", Quantity::Volume, Some(1e-8), Some(1.0), "Dead volume of chamber 2 at x = L, > 0; same reasoning as chamber1.V_dead"),
    ("piston.x0", Quantity::Position, Some(0.0), Some(10.0), "Initial piston position x0, in [0, cylinder.L] (Table 4.2: 30 mm)"),
    ("solver.tolerance", Quantity::Ratio, Some(1e-12), Some(1e-2), "Relative error tolerance of the plant's adaptive integrator, in (0, 0.01]; chosen from the accuracy-cost study in docs/performance.md"),
    ("solver.maxStep", Quantity::Time, Some(1e-6), Some(1.0), "Largest internal integration step, in (0, 1] s, so no velocity reversal or break-away can pass unseen inside one step"),
];

fn variables() -> Vec<Variable> {
    use Quantity::*;
    let mut table = vec![
        Variable::boolean(vr::VALVE1_TO_EXHAUST, "valve1.toExhaust", "Valve 1 command: true connects chamber 1 to exhaust, false to supply (3/2 valve, section 3.2); applied after the valve delays")
            .input().discrete().start_boolean(false),
        Variable::boolean(vr::VALVE2_TO_EXHAUST, "valve2.toExhaust", "Valve 2 command: true connects chamber 2 to exhaust, false to supply (3/2 valve, section 3.2); applied after the valve delays")
            .input().discrete().start_boolean(false),
        Variable::real(vr::LOAD_F, "load.F", "External force on the load, positive toward +x, at most 1 MN either way (eq 12; 0 in the thesis's tests)")
            .input().start_real(0.0).quantity(Force).range(-1e6, 1e6),
        Variable::real(vr::PISTON_X, "piston.x", "Piston position x from the bump stop of chamber 1 (section 3.3.3)").output().quantity(Position),
        Variable::real(vr::PISTON_V, "piston.v", "Piston velocity dx/dt").output().quantity(Velocity),
        Variable::real(vr::PISTON_A, "piston.a", "Piston acceleration d2x/dt2 (eq 12)").output().quantity(Acceleration),
        Variable::real(vr::CHAMBER1_P, "chamber1.p", "Absolute pressure p1 of chamber 1 (eqs 1-7)").output().quantity(Pressure),
        Variable::real(vr::CHAMBER2_P, "chamber2.p", "Absolute pressure p2 of chamber 2 (eqs 1-7)").output().quantity(Pressure),
        Variable::real(vr::DP, "dp", "Pressure difference p1 - p2 across the piston").output().quantity(Pressure),
        Variable::real(vr::FRICTION_F, "friction.F", "Total friction force incl. brake, signed so that m a = A dp + load.F - friction.F (eq 16, section 5.7)").output().quantity(Force),
        Variable::real(vr::VALVE1_MDOT, "valve1.mdot", "Net mass flow into chamber 1 through valve 1 (Sanville, eqs 10-11)").output().quantity(MassFlowRate),
        Variable::real(vr::VALVE2_MDOT, "valve2.mdot", "Net mass flow into chamber 2 through valve 2 (Sanville, eqs 10-11)").output().quantity(MassFlowRate),
        Variable::real(vr::SUPPLY_P, "supply.p", "Absolute supply pressure p_s(t) (section 3.5.1)").output().quantity(Pressure),
        Variable::boolean(vr::PISTON_STUCK, "piston.stuck", "True while the piston is held at rest by static friction or an end stop (Karnopp stick state)").output().discrete(),
        Variable::real(vr::SENSOR_X, "sensor.x", "Position as the rig's transducer reads it, quantised to the resolution of Table 3.1").output().quantity(Position),
        Variable::real(vr::SENSOR_V, "sensor.v", "Velocity as the rig's transducer reads it, quantised to the resolution of Table 3.1").output().quantity(Velocity),
        Variable::real(vr::SENSOR_P1, "sensor.p1", "Chamber 1 pressure as the rig's transducer reads it, quantised to the resolution of Table 3.1").output().quantity(Pressure),
        Variable::real(vr::SENSOR_P2, "sensor.p2", "Chamber 2 pressure as the rig's transducer reads it, quantised to the resolution of Table 3.1").output().quantity(Pressure),
    ];
    let defaults = PlantParams::default();
    for (i, (name, quantity, min, max, description)) in PARAMETERS.iter().enumerate() {
        let default = defaults.value(name).expect("every parameter name is a PlantParams field");
        let mut v = Variable::real(vr::FIRST_PARAMETER + i as u32, name, description)
            .parameter()
            .start_real(default)
            .quantity(*quantity);
        v.min = *min;
        v.max = *max;
        table.push(v);
    }
    table.push(
        Variable::integer(vr::SOLVER_METHOD, "solver.method", "Embedded Runge-Kutta pair of the plant's adaptive integrator: 1 Dormand-Prince 5(4), 2 Bogacki-Shampine 3(2); both share step control, valve-switch breakpoints and event location; default chosen from the accuracy-cost study in docs/performance.md")
            .parameter()
            .start_integer(defaults.method)
            .range(f64::from(METHOD_DORMAND_PRINCE), f64::from(METHOD_BOGACKI_SHAMPINE)),
    );
    table
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PneumaticActuator {
    plant: Plant,
}

impl FmuModel for PneumaticActuator {
    fn model_info() -> ModelInfo {
        ModelInfo {
            model_name: "PneumaticActuator".into(),
            model_identifier: "PneumaticActuator".into(),
            description: "Low-friction symmetric pneumatic actuator with two 3/2 on-off valves, polytropic chambers, friction (eq 16) with stick/slip, optional friction brake, inertia load and end stops: the non-linear model of chapter 3 of the 1987 thesis".into(),
            version: env!("CARGO_PKG_VERSION").into(),
            author: "pneumatic-fmu project".into(),
            variables: variables(),
            default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 2.0, step_size: 1e-3 },
            documentation: vec![
                "Conventions: SI units, absolute pressures; x = 0 at the bump stop where chamber 1 is smallest; valve inputs false = chamber on supply, true = chamber on exhaust. Both valves start on supply (closed mode).".into(),
                "Stepping: any communication step from 10 us to 1 s is accepted. The plant integrates internally with an adaptive embedded Runge-Kutta method, stepping exactly onto valve switch instants and locating stick/slip transitions and end-stop impacts, so results do not depend on the communication step.".into(),
                "Valve timing: a command received at a communication point takes effect after valve.firstDelay if both valves were at supply, otherwise after valve.switchDelay (DESIGN.md section 3).".into(),
            ],
        }
    }

    fn initialize(values: &Values, start_time: f64, _log: &Log) -> Result<Self, String> {
        let mut params = PlantParams::default();
        for (i, name) in PARAMETER_NAMES.iter().enumerate() {
            params.set_value(name, values.real(vr::FIRST_PARAMETER + i as u32));
        }
        params.method = values.integer(vr::SOLVER_METHOD);
        let mut plant = Plant::new(params, start_time).map_err(|e| e.to_string())?;
        plant.command_valves(values.boolean(vr::VALVE1_TO_EXHAUST), values.boolean(vr::VALVE2_TO_EXHAUST));
        plant.set_external_force(values.real(vr::LOAD_F));
        Ok(PneumaticActuator { plant })
    }

    fn write_outputs(&self, values: &mut Values) {
        let o = self.plant.outputs();
        values.set_real(vr::PISTON_X, o.x);
        values.set_real(vr::PISTON_V, o.v);
        values.set_real(vr::PISTON_A, o.a);
        values.set_real(vr::CHAMBER1_P, o.p1);
        values.set_real(vr::CHAMBER2_P, o.p2);
        values.set_real(vr::DP, o.dp);
        values.set_real(vr::FRICTION_F, o.friction);
        values.set_real(vr::VALVE1_MDOT, o.mdot1);
        values.set_real(vr::VALVE2_MDOT, o.mdot2);
        values.set_real(vr::SUPPLY_P, o.supply_p);
        values.set_boolean(vr::PISTON_STUCK, o.stuck);
        values.set_real(vr::SENSOR_X, o.sensor_x);
        values.set_real(vr::SENSOR_V, o.sensor_v);
        values.set_real(vr::SENSOR_P1, o.sensor_p1);
        values.set_real(vr::SENSOR_P2, o.sensor_p2);
    }

    fn do_step(&mut self, values: &Values, t: f64, h: f64, _log: &Log) -> Result<(), StepError> {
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
        self.plant.command_valves(values.boolean(vr::VALVE1_TO_EXHAUST), values.boolean(vr::VALVE2_TO_EXHAUST));
        self.plant.set_external_force(values.real(vr::LOAD_F));
        self.plant
            .advance_to(end)
            .map_err(|e| StepError::Failed(format!("integration from t = {t} to {end} failed: {e}")))
    }
}

fmu::export_fmu!(PneumaticActuator);
