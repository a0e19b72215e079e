//! Plant parameters: SI units, absolute pressures.
//!
//! The defaults reproduce the parameter list of the thesis's Table 4.2 (the set
//! used for all the chapter 4/5 control simulations) and fill in what the thesis
//! leaves open with physically sensible values, each with its reason.
//!
//! # Public names
//!
//! Each field maps 1:1 to the public (FMU variable) name used in
//! [`ParamError::name`] and by [`PlantParams::value`] / [`PlantParams::set_value`]:
//!
//! | public name             | field                        | unit        |
//! |-------------------------|------------------------------|-------------|
//! | `load.m`                | `mass`                       | kg          |
//! | `piston.A`              | `piston_area`                | m^2         |
//! | `cylinder.L`            | `stroke`                     | m           |
//! | `valve.A_supply`        | `supply_orifice_area`        | m^2         |
//! | `valve.A_exhaust`       | `exhaust_orifice_area`       | m^2         |
//! | `valve.b`               | `critical_pressure_ratio`    | 1           |
//! | `valve.laminarBand`     | `laminar_band`               | 1           |
//! | `valve.firstDelay`      | `first_actuation_delay`      | s           |
//! | `valve.switchDelay`     | `switching_delay`            | s           |
//! | `friction.F_C`          | `coulomb_friction`           | N           |
//! | `friction.C_FV`         | `viscous_friction`           | N s/m       |
//! | `friction.C_FV_reversed`| `viscous_friction_reversed`  | N s/m       |
//! | `friction.C_FA`         | `acceleration_friction`      | N s^2/m (kg)|
//! | `friction.C_FP`         | `pressure_friction`          | m^2         |
//! | `friction.F_static`     | `static_friction`            | N           |
//! | `brake.F_C`             | `brake_coulomb`              | N           |
//! | `brake.F_static`        | `brake_static`               | N           |
//! | `brake.C_V`             | `brake_viscous`              | N s/m       |
//! | `gas.n`                 | `polytropic_exponent`        | 1           |
//! | `gas.T`                 | `temperature`                | K           |
//! | `gas.R`                 | `gas_constant`               | J/(kg K)    |
//! | `supply.p0`             | `supply_pressure`            | Pa          |
//! | `supply.k`              | `supply_pressure_rate`       | Pa/s        |
//! | `exhaust.p`             | `exhaust_pressure`           | Pa          |
//! | `chamber1.p0`           | `p1_initial`                 | Pa          |
//! | `chamber2.p0`           | `p2_initial`                 | Pa          |
//! | `chamber1.V_dead`       | `dead_volume1`               | m^3         |
//! | `chamber2.V_dead`       | `dead_volume2`               | m^3         |
//! | `piston.x0`             | `x0`                         | m           |
//! | `solver.tolerance`      | `tolerance`                  | 1           |
//! | `solver.maxStep`        | `max_step`                   | s           |
//!
//! plus one integer parameter, not in [`PARAMETER_NAMES`] (which lists the Real ones):
//!
//! | public name             | field                        | values      |
//! |-------------------------|------------------------------|-------------|
//! | `solver.method`         | `method`                     | [`METHOD_DORMAND_PRINCE`] = 1, [`METHOD_BOGACKI_SHAMPINE`] = 2 |

pub use model_description::range::ParamError;
use model_description::range::{check, Bound};
use serde::{Deserialize, Serialize};

/// 1 bar in Pa.
pub const BAR: f64 = 1.0e5;

/// `solver.method` = 1: Dormand-Prince 5(4) ([`super::integrator::DormandPrince54`]).
pub const METHOD_DORMAND_PRINCE: i32 = 1;
/// `solver.method` = 2: Bogacki-Shampine 3(2) ([`super::integrator::BogackiShampine32`]).
pub const METHOD_BOGACKI_SHAMPINE: i32 = 2;

/// All public Real parameter names, in the order of the table in the module docs.
pub const PARAMETER_NAMES: [&str; 31] = [
    "load.m",
    "piston.A",
    "cylinder.L",
    "valve.A_supply",
    "valve.A_exhaust",
    "valve.b",
    "valve.laminarBand",
    "valve.firstDelay",
    "valve.switchDelay",
    "friction.F_C",
    "friction.C_FV",
    "friction.C_FV_reversed",
    "friction.C_FA",
    "friction.C_FP",
    "friction.F_static",
    "brake.F_C",
    "brake.F_static",
    "brake.C_V",
    "gas.n",
    "gas.T",
    "gas.R",
    "supply.p0",
    "supply.k",
    "exhaust.p",
    "chamber1.p0",
    "chamber2.p0",
    "chamber1.V_dead",
    "chamber2.V_dead",
    "piston.x0",
    "solver.tolerance",
    "solver.maxStep",
];

/// Physical and numerical parameters of the plant (SI, absolute pressures).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlantParams {
    /// `load.m`: moving mass, kg. Table 4.2 (37 kg inertia load, incl. pulleys, section 3.4.1).
    pub mass: f64,
    /// `piston.A`: piston (annular) area, m^2. Tables 3.2-3.4, 4.2 (2.9e-3 m^2).
    pub piston_area: f64,
    /// `cylinder.L`: stroke, m. Table 4.2 (300 mm).
    pub stroke: f64,
    /// `valve.A_supply`: effective orifice area of the supply path A_O1, m^2. Table 4.2;
    /// found by matching the measured pressure difference (section 3.5).
    pub supply_orifice_area: f64,
    /// `valve.A_exhaust`: effective orifice area of the exhaust path A_O2, m^2. Table 4.2;
    /// set the peak velocity (section 3.5).
    pub exhaust_orifice_area: f64,
    /// `valve.b`: Sanville / ISO 6358 critical pressure ratio, eqs 10-11. The thesis gives no
    /// value; 0.3 is typical of small solenoid valves (a series of restrictions chokes at a
    /// lower ratio than the 0.528 of a single ideal orifice, section 3.3.2).
    pub critical_pressure_ratio: f64,
    /// `valve.laminarBand`: width, in downstream/upstream pressure ratio, of the linear (laminar)
    /// region next to r = 1 that replaces the infinitely steep end of the Sanville ellipse.
    /// 1e-3 (linear above r = 0.999) follows ISO 6358-style orifice models; it only shapes the
    /// last per mille of pressure equalisation and keeps dmdot/dp finite for the integrator.
    pub laminar_band: f64,
    /// `valve.firstDelay`: dead time of the first command change after rest (closed mode), s.
    /// Table 4.2 "solenoid dead time" 30 ms, found from the slow start of the first opening
    /// (section 3.5.1); see DESIGN.md section 3.
    pub first_actuation_delay: f64,
    /// `valve.switchDelay`: dead time of every later change, s. 10 ms: the AC-solenoid bound of
    /// section 4.3.1 (half a 50 Hz cycle); DESIGN.md section 3.
    pub switching_delay: f64,
    /// `friction.F_C`: Coulomb friction of actuator and load, N. Table 4.2 (22 N), eq 13.
    pub coulomb_friction: f64,
    /// `friction.C_FV`: viscous friction coefficient before the first reversal of motion, N s/m.
    /// Table 4.2 (75), section 3.6.1.
    pub viscous_friction: f64,
    /// `friction.C_FV_reversed`: viscous coefficient after the first reversal, N s/m.
    /// Table 4.2 (375): the average over the period after the valves reverse (section 3.6.1).
    pub viscous_friction_reversed: f64,
    /// `friction.C_FA`: acceleration-dependent friction coefficient of eq 16, N s^2/m (= kg).
    /// Default 0: section 3.6.1 measured 43 N s^2/m but found the term gave unreliable results
    /// because the model's acceleration is poor after switching, and replaced it by the C_FV
    /// switch 75/375; Table 4.2 (built on that compromise, SIM12) has no acceleration term.
    /// Must stay below `load.m` so the closed-form acceleration is unique.
    pub acceleration_friction: f64,
    /// `friction.C_FP`: pressure-difference friction coefficient, m^2 (the tables print "m^-2").
    /// Table 4.2 (30e-5), eq 13.
    pub pressure_friction: f64,
    /// `friction.F_static`: static (break-away) friction of actuator and load at zero pressure
    /// difference, N. Default 22 N = F_C: section 3.6.1 estimates F_C as the friction "when the
    /// piston motion has just commenced", i.e. no separate stiction peak was measured for the
    /// low friction actuator. Values below F_C act as F_C (no chatter at v = 0).
    pub static_friction: f64,
    /// `brake.F_C`: Coulomb friction of the optional friction brake (section 5.7), N. Default 0
    /// (no brake, as in all tests but EXP22-24).
    pub brake_coulomb: f64,
    /// `brake.F_static`: static friction of the brake, N. Default 0. Values below brake.F_C act
    /// as brake.F_C.
    pub brake_static: f64,
    /// `brake.C_V`: viscous friction of the brake, N s/m. Default 0.
    pub brake_viscous: f64,
    /// `gas.n`: polytropic exponent, section 3.5.1 / Table 4.2 (1.27).
    pub polytropic_exponent: f64,
    /// `gas.T`: gas temperature (constant, section 3.3.1), K. Table 4.2 (293 K).
    pub temperature: f64,
    /// `gas.R`: specific gas constant of air, J/(kg K). 287 (standard value, eqs 5, 10).
    pub gas_constant: f64,
    /// `supply.p0`: supply pressure at the plant's start time, Pa abs. Table 4.2 (6.50 bar).
    pub supply_pressure: f64,
    /// `supply.k`: rate of fall of the supply pressure, Pa/s. Table 4.2 (0.17 bar/s), section 3.5.1.
    pub supply_pressure_rate: f64,
    /// `exhaust.p`: exhaust (atmospheric) pressure, Pa abs. Table 4.2 (1.0 bar).
    pub exhaust_pressure: f64,
    /// `chamber1.p0`: initial pressure of chamber 1, Pa abs. Table 4.2 (6.50 bar, closed mode).
    pub p1_initial: f64,
    /// `chamber2.p0`: initial pressure of chamber 2, Pa abs. Table 4.2 (6.50 bar, closed mode).
    pub p2_initial: f64,
    /// `chamber1.V_dead`: dead volume of chamber 1 at x = 0, m^3. Not given by the thesis; the
    /// valves sit at the cylinder ends with a few mm of pipe (sections 3.2, 3.4.2), so only
    /// ports, valve passages and the end cap remain: 1.5e-5 m^3 (15 cm^3, about 5 mm of stroke).
    pub dead_volume1: f64,
    /// `chamber2.V_dead`: dead volume of chamber 2 at x = L, m^3. Same reasoning (symmetric
    /// actuator, section 3.2 / DESIGN.md section 3).
    pub dead_volume2: f64,
    /// `piston.x0`: initial piston position, m. Table 4.2 (30 mm).
    pub x0: f64,
    /// `solver.tolerance`: relative error tolerance of the adaptive integrator (absolute parts
    /// scale with stroke, 1 m/s, supply pressure and full chamber mass). 1e-5 with the default
    /// `solver.method` (Bogacki-Shampine 3(2)): the tightest tolerance that costs nothing on
    /// the thesis cases (the 1 ms `solver.maxStep` sets the step there; 1e-6 starts to add
    /// steps), keeping the error vs a 1 us RK4 reference at 3e-5 mm on EXP12 and 3.6e-4 mm
    /// on a 1 kHz valve chatter (docs/performance.md section 4).
    pub tolerance: f64,
    /// `solver.maxStep`: largest internal step, s. 1 ms (the thesis's finest time increment,
    /// SIM3 / Table 4.2) so that no sign change of velocity, gap to a stop or break-away margin
    /// can appear and vanish inside one step unseen.
    pub max_step: f64,
    /// `solver.method`: the embedded Runge-Kutta pair of the adaptive integrator,
    /// [`METHOD_DORMAND_PRINCE`] (1) or [`METHOD_BOGACKI_SHAMPINE`] (2). Both share the step
    /// control, breakpoints, event location and FSAL reuse. Default 2: with steps capped at
    /// 1 ms the 3 right-hand sides per step of BS3(2) (6 for DP5(4)) keep the error within
    /// 0.001 mm of a 1 us RK4 reference on EXP12 and a 1 kHz chatter at ~0.6x the cost
    /// (the accuracy-cost study in docs/performance.md section 4).
    pub method: i32,
}

impl Default for PlantParams {
    fn default() -> Self {
        PlantParams {
            mass: 37.0,
            piston_area: 2.9e-3,
            stroke: 0.3,
            supply_orifice_area: 3.1e-6,
            exhaust_orifice_area: 4.6e-6,
            critical_pressure_ratio: 0.3,
            laminar_band: 1.0e-3,
            first_actuation_delay: 0.030,
            switching_delay: 0.010,
            coulomb_friction: 22.0,
            viscous_friction: 75.0,
            viscous_friction_reversed: 375.0,
            acceleration_friction: 0.0,
            pressure_friction: 30.0e-5,
            static_friction: 22.0,
            brake_coulomb: 0.0,
            brake_static: 0.0,
            brake_viscous: 0.0,
            polytropic_exponent: 1.27,
            temperature: 293.0,
            gas_constant: 287.0,
            supply_pressure: 6.50 * BAR,
            supply_pressure_rate: 0.17 * BAR,
            exhaust_pressure: 1.0 * BAR,
            p1_initial: 6.50 * BAR,
            p2_initial: 6.50 * BAR,
            dead_volume1: 1.5e-5,
            dead_volume2: 1.5e-5,
            x0: 0.030,
            tolerance: 1.0e-5,
            max_step: 1.0e-3,
            method: METHOD_BOGACKI_SHAMPINE,
        }
    }
}

impl PlantParams {
    /// The defaults with the open-loop SIM5 column of Table 3.2 (the final single-switch
    /// correlation run): x0 = 0, 6.4 bar, F_C 22 N, C_FV 34 N s/m (no reversal switch),
    /// C_FP 0.4e-5 m^2, solenoid dead time 50 ms, n 1.27.
    pub fn sim5() -> Self {
        PlantParams {
            x0: 0.0,
            supply_pressure: 6.4 * BAR,
            p1_initial: 6.4 * BAR,
            p2_initial: 6.4 * BAR,
            coulomb_friction: 22.0,
            static_friction: 22.0,
            viscous_friction: 34.0,
            viscous_friction_reversed: 34.0,
            pressure_friction: 0.4e-5,
            first_actuation_delay: 0.050,
            ..PlantParams::default()
        }
    }

    /// Refuse values outside their physical/numerical domain. The first offending
    /// parameter (in the order of [`PARAMETER_NAMES`]) is reported.
    pub fn validate(&self) -> Result<(), ParamError> {
        check("load.m", self.mass, Bound::Open(0.0), Bound::Unbounded)?;
        check("piston.A", self.piston_area, Bound::Open(0.0), Bound::Unbounded)?;
        check("cylinder.L", self.stroke, Bound::Open(0.0), Bound::Unbounded)?;
        check("valve.A_supply", self.supply_orifice_area, Bound::Closed(0.0), Bound::Unbounded)?;
        check("valve.A_exhaust", self.exhaust_orifice_area, Bound::Closed(0.0), Bound::Unbounded)?;
        check("valve.b", self.critical_pressure_ratio, Bound::Closed(0.0), Bound::Open(1.0))?;
        // The linear band must lie above b (r in [1 - band, 1] with 1 - band > b).
        check(
            "valve.laminarBand",
            self.laminar_band,
            Bound::Open(0.0),
            Bound::Open(1.0 - self.critical_pressure_ratio),
        )?;
        check("valve.firstDelay", self.first_actuation_delay, Bound::Closed(0.0), Bound::Unbounded)?;
        check("valve.switchDelay", self.switching_delay, Bound::Closed(0.0), Bound::Unbounded)?;
        check("friction.F_C", self.coulomb_friction, Bound::Closed(0.0), Bound::Unbounded)?;
        check("friction.C_FV", self.viscous_friction, Bound::Closed(0.0), Bound::Unbounded)?;
        check("friction.C_FV_reversed", self.viscous_friction_reversed, Bound::Closed(0.0), Bound::Unbounded)?;
        // C_FA < m keeps m a + C_FA |a| sign(v) = G strictly monotone in a (unique solution).
        check("friction.C_FA", self.acceleration_friction, Bound::Closed(0.0), Bound::Open(self.mass))?;
        check("friction.C_FP", self.pressure_friction, Bound::Closed(0.0), Bound::Unbounded)?;
        check("friction.F_static", self.static_friction, Bound::Closed(0.0), Bound::Unbounded)?;
        check("brake.F_C", self.brake_coulomb, Bound::Closed(0.0), Bound::Unbounded)?;
        check("brake.F_static", self.brake_static, Bound::Closed(0.0), Bound::Unbounded)?;
        check("brake.C_V", self.brake_viscous, Bound::Closed(0.0), Bound::Unbounded)?;
        check("gas.n", self.polytropic_exponent, Bound::Closed(1.0), Bound::Closed(1.67))?;
        check("gas.T", self.temperature, Bound::Open(0.0), Bound::Unbounded)?;
        check("gas.R", self.gas_constant, Bound::Open(0.0), Bound::Unbounded)?;
        check("supply.p0", self.supply_pressure, Bound::Closed(0.0), Bound::Unbounded)?;
        check("supply.k", self.supply_pressure_rate, Bound::Closed(0.0), Bound::Unbounded)?;
        check("exhaust.p", self.exhaust_pressure, Bound::Open(0.0), Bound::Unbounded)?;
        check("chamber1.p0", self.p1_initial, Bound::Closed(0.0), Bound::Unbounded)?;
        check("chamber2.p0", self.p2_initial, Bound::Closed(0.0), Bound::Unbounded)?;
        check("chamber1.V_dead", self.dead_volume1, Bound::Open(0.0), Bound::Unbounded)?;
        check("chamber2.V_dead", self.dead_volume2, Bound::Open(0.0), Bound::Unbounded)?;
        check("piston.x0", self.x0, Bound::Closed(0.0), Bound::Closed(self.stroke))?;
        check("solver.tolerance", self.tolerance, Bound::Open(0.0), Bound::Closed(1.0e-2))?;
        check("solver.maxStep", self.max_step, Bound::Open(0.0), Bound::Closed(1.0))?;
        check(
            "solver.method",
            f64::from(self.method),
            Bound::Closed(f64::from(METHOD_DORMAND_PRINCE)),
            Bound::Closed(f64::from(METHOD_BOGACKI_SHAMPINE)),
        )?;
        Ok(())
    }

    fn slot(&mut self, name: &str) -> Option<&mut f64> {
        Some(match name {
            "load.m" => &mut self.mass,
            "piston.A" => &mut self.piston_area,
            "cylinder.L" => &mut self.stroke,
            "valve.A_supply" => &mut self.supply_orifice_area,
            "valve.A_exhaust" => &mut self.exhaust_orifice_area,
            "valve.b" => &mut self.critical_pressure_ratio,
            "valve.laminarBand" => &mut self.laminar_band,
            "valve.firstDelay" => &mut self.first_actuation_delay,
            "valve.switchDelay" => &mut self.switching_delay,
            "friction.F_C" => &mut self.coulomb_friction,
            "friction.C_FV" => &mut self.viscous_friction,
            "friction.C_FV_reversed" => &mut self.viscous_friction_reversed,
            "friction.C_FA" => &mut self.acceleration_friction,
            "friction.C_FP" => &mut self.pressure_friction,
            "friction.F_static" => &mut self.static_friction,
            "brake.F_C" => &mut self.brake_coulomb,
            "brake.F_static" => &mut self.brake_static,
            "brake.C_V" => &mut self.brake_viscous,
            "gas.n" => &mut self.polytropic_exponent,
            "gas.T" => &mut self.temperature,
            "gas.R" => &mut self.gas_constant,
            "supply.p0" => &mut self.supply_pressure,
            "supply.k" => &mut self.supply_pressure_rate,
            "exhaust.p" => &mut self.exhaust_pressure,
            "chamber1.p0" => &mut self.p1_initial,
            "chamber2.p0" => &mut self.p2_initial,
            "chamber1.V_dead" => &mut self.dead_volume1,
            "chamber2.V_dead" => &mut self.dead_volume2,
            "piston.x0" => &mut self.x0,
            "solver.tolerance" => &mut self.tolerance,
            "solver.maxStep" => &mut self.max_step,
            _ => return None,
        })
    }

    /// Value of the parameter with the given public name (see the module table).
    pub fn value(&self, name: &str) -> Option<f64> {
        let mut copy = self.clone();
        copy.slot(name).map(|v| *v)
    }

    /// Set the parameter with the given public name; `false` if the name is unknown.
    /// Does not validate (call [`PlantParams::validate`]).
    pub fn set_value(&mut self, name: &str, value: f64) -> bool {
        match self.slot(name) {
            Some(v) => {
                *v = value;
                true
            }
            None => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid() {
        PlantParams::default().validate().unwrap();
        PlantParams::sim5().validate().unwrap();
    }

    #[test]
    fn every_name_maps_to_a_distinct_field() {
        let mut p = PlantParams::default();
        for (i, name) in PARAMETER_NAMES.iter().enumerate() {
            assert!(p.set_value(name, 1000.0 + i as f64), "{name}");
        }
        for (i, name) in PARAMETER_NAMES.iter().enumerate() {
            assert_eq!(p.value(name), Some(1000.0 + i as f64), "{name}");
        }
        assert_eq!(p.value("nope"), None);
    }

    #[test]
    fn display_format() {
        let p = PlantParams { mass: -1.0, ..PlantParams::default() };
        let e = p.validate().unwrap_err();
        assert_eq!(e.name, "load.m");
        assert_eq!(e.to_string(), "load.m = -1: allowed range (0, inf)");
    }

    #[test]
    fn refusals() {
        let cases: &[(&str, f64)] = &[
            ("load.m", 0.0),
            ("piston.A", 0.0),
            ("cylinder.L", -0.1),
            ("valve.A_supply", -1e-9),
            ("valve.A_exhaust", -1e-9),
            ("valve.b", 1.0),
            ("valve.b", -0.1),
            ("valve.laminarBand", 0.0),
            ("valve.laminarBand", 0.7),
            ("valve.firstDelay", -0.001),
            ("valve.switchDelay", -0.001),
            ("friction.F_C", -1.0),
            ("friction.C_FV", -1.0),
            ("friction.C_FV_reversed", -1.0),
            ("friction.C_FA", 37.0),
            ("friction.C_FP", -1.0),
            ("friction.F_static", -1.0),
            ("brake.F_C", -1.0),
            ("brake.F_static", -1.0),
            ("brake.C_V", -1.0),
            ("gas.n", 0.99),
            ("gas.n", 1.7),
            ("gas.T", 0.0),
            ("gas.R", 0.0),
            ("supply.p0", -1.0),
            ("supply.k", -1.0),
            ("exhaust.p", 0.0),
            ("chamber1.p0", -1.0),
            ("chamber2.p0", -1.0),
            ("chamber1.V_dead", 0.0),
            ("chamber2.V_dead", 0.0),
            ("piston.x0", -0.001),
            ("piston.x0", 0.301),
            ("solver.tolerance", 0.0),
            ("solver.maxStep", 0.0),
        ];
        for &(name, v) in cases {
            let mut p = PlantParams::default();
            assert!(p.set_value(name, v));
            let e = p.validate().expect_err(name);
            assert_eq!(e.name, name, "{v}");
        }
        for bad in [0, 3, -1] {
            let p = PlantParams { method: bad, ..PlantParams::default() };
            assert_eq!(p.validate().expect_err("solver.method").name, "solver.method");
        }
        PlantParams { method: METHOD_BOGACKI_SHAMPINE, ..PlantParams::default() }.validate().unwrap();
        for name in PARAMETER_NAMES {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut p = PlantParams::default();
                p.set_value(name, bad);
                let e = p.validate().expect_err(name);
                assert_eq!(e.name, name);
            }
        }
    }
}
