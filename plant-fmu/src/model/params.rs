//! Plant parameters: SI units, absolute pressures.
//!
//! The defaults reproduce the parameter list of the thesis's Table 4.2 (the set
//! used for all the chapter 4/5 control simulations) and fill in what the thesis
//! leaves open with physically sensible values, each with its reason.
//!
//! Each parameter is one row of the [`PlantParams`] declaration: field, default, public
//! (FMU variable) name, quantity, allowed range and description. The FMU's variable table,
//! its documentation page and the range check of every single parameter are generated from
//! that row; [`PlantParams::validate`] adds the rules that involve several parameters. The
//! declared ranges are generous physical limits (a gram to 100 t, up to 1000 bar, ...)
//! that keep the model away from magnitudes where the integration cannot work (an
//! acceleration of 1e23 m/s^2, a dead volume of 1e-300 m^3).

pub use model_description::range::ParamError;
use model_description::range::{check, Bound, Range};
use model_description::{variables, VariableGroup};
use serde::{Deserialize, Serialize};

use super::chamber::GasParams;
use super::valve::ValveParams;

/// 1 bar in Pa.
pub const BAR: f64 = 1.0e5;

/// `solver.method` = 1: Dormand-Prince 5(4) ([`super::integrator::DormandPrince54`]).
pub const METHOD_DORMAND_PRINCE: i32 = 1;
/// `solver.method` = 2: Bogacki-Shampine 3(2) ([`super::integrator::BogackiShampine32`]).
pub const METHOD_BOGACKI_SHAMPINE: i32 = 2;

variables! {
    /// Physical and numerical parameters of the plant (SI, absolute pressures).
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    pub struct PlantParams as parameters with names PlantParamNames {
        /// Moving mass, kg. Table 4.2 (37 kg inertia load, incl. pulleys, section 3.4.1).
        pub mass: f64 = 37.0 => "load.m" .quantity(Mass).range(1e-3, 1e5),
            "Moving mass m of piston and inertia load, > 0 (Table 4.2: 37 kg)";
        /// Piston (annular) area, m^2. Tables 3.2-3.4, 4.2 (2.9e-3 m^2).
        pub piston_area: f64 = 2.9e-3 => "cylinder.A" .quantity(Area).range(1e-6, 1.0),
            "Annular piston area A of the symmetric actuator, > 0 (Tables 3.2-4.2: 2.9e-3 m^2; 63.5 mm bore, 18 mm rod)";
        /// Stroke, m. Table 4.2 (300 mm).
        pub stroke: f64 = 0.3 => "cylinder.L" .quantity(Position).range(1e-3, 10.0),
            "Stroke L, > 0 (Table 4.2: 300 mm)";
        /// The two valves' orifices and delays (declared with the valves).
        pub valve: ValveParams => group "valve.";
        /// Coulomb friction of actuator and load, N. Table 4.2 (22 N), eq 13.
        pub coulomb_friction: f64 = 22.0 => "friction.F_C" .quantity(Force).range(0.0, 1e5),
            "Coulomb friction F_C of actuator and load while sliding (eq 16, Table 4.2: 22 N)";
        /// Viscous friction coefficient before the first reversal of motion, N s/m. Table 4.2 (75),
        /// section 3.6.1.
        pub viscous_friction: f64 = 75.0 => "friction.C_FV" .quantity(ViscousDamping).range(0.0, 1e6),
            "Velocity friction coefficient C_FV before the first reversal of motion (Table 4.2: 75 N s/m, section 3.6.1)";
        /// Viscous coefficient after the first reversal, N s/m. Table 4.2 (375): the average over the
        /// period after the valves reverse (section 3.6.1).
        pub viscous_friction_reversed: f64 = 375.0 => "friction.C_FV_reversed" .quantity(ViscousDamping).range(0.0, 1e6),
            "Velocity friction coefficient C_FV after the first reversal of motion (Table 4.2: 375 N s/m, section 3.6.1)";
        /// Rate, 1/s, at which C_FV relaxes from its reversed value back to its first-stroke value
        /// after each reversal of motion: C_FV(t) = C_FV + (C_FV_reversed - C_FV) exp(-rate (t -
        /// t_reversal)). Default 0: no relaxation, the latched switch of section 3.6.1 / SIM12 (the
        /// thesis identified 375 N s/m as the average over the 0.3 s after the valves reverse, and
        /// noted the friction model was still poor just after switching).
        pub viscous_decay_rate: f64 = 0.0 => "friction.C_FV_decayRate" .quantity(Frequency).range(0.0, 1e3),
            "Rate at which C_FV relaxes from friction.C_FV_reversed back to friction.C_FV after each reversal of motion, in [0, 1000] 1/s; 0 = the latched switch of section 3.6.1 (Table 4.2)";
        /// Acceleration-dependent friction coefficient of eq 16, N s^2/m (= kg). Default 0: section
        /// 3.6.1 measured 43 N s^2/m but found the term gave unreliable results because the model's
        /// acceleration is poor after switching, and replaced it by the C_FV switch 75/375; Table 4.2
        /// (built on that compromise, SIM12) has no acceleration term. Must stay below `load.m` so the
        /// closed-form acceleration is unique.
        pub acceleration_friction: f64 = 0.0 => "friction.C_FA" .quantity(AccelerationFriction).range(0.0, 1e5),
            "Acceleration friction coefficient C_FA (eq 16), in [0, load.m); 0 because Table 4.2 drops the term (section 3.6.1 measured 43 N s^2/m but replaced it by the C_FV switch)";
        /// Pressure-difference friction coefficient, m^2 (the tables print "m^-2"). Table 4.2 (30e-5),
        /// eq 13.
        pub pressure_friction: f64 = 30.0e-5 => "friction.C_FP" .quantity(Area).range(0.0, 1.0),
            "Pressure-difference friction coefficient C_FP, an area (eq 16, Table 4.2: 30e-5 m^2; printed there as m^-2)";
        /// Static (break-away) friction of actuator and load at zero pressure difference, N. Default 22
        /// N = F_C: section 3.6.1 estimates F_C as the friction "when the piston motion has just
        /// commenced", i.e. no separate stiction peak was measured for the low friction actuator.
        /// Values below F_C act as F_C (no chatter at v = 0).
        pub static_friction: f64 = 22.0 => "friction.F_static" .quantity(Force).range(0.0, 1e5),
            "Static (break-away) friction of actuator and load; below F_C it acts as F_C (section 3.6.1 reports no separate stiction: 22 N)";
        /// Sliding (Coulomb) force of the optional friction brake (section 5.7), N: the clamp force
        /// times the rubber's sliding coefficient, the "brake force" of section 5.7, and the scale
        /// of every other brake force (model/brake.rs). Default 0 (no brake, as in all tests but
        /// EXP22-24); with 0 the other `brake.*` parameters have no effect.
        pub brake_coulomb: f64 = 0.0 => "brake.F_C" .quantity(Force).range(0.0, 1e5),
            "Sliding force F_C of the optional friction brake (section 5.7), the scale of all its forces; 0 = no brake";
        /// Static force of the brake after a long rest over its sliding force. Default 1: no
        /// stiction peak (values below 1 would act as 1).
        pub brake_static_ratio: f64 = 1.0 => "brake.staticRatio" .quantity(Ratio).range(1.0, 10.0),
            "Static force of the brake after a long rest over brake.F_C, in [1, 10] (dwell-time stiction grows toward it)";
        /// Time constant of the growth of the brake's static force at rest, s. Default 0: the full
        /// static force at once (Karnopp's stick state).
        pub brake_dwell_time: f64 = 0.0 => "brake.dwellTime" .quantity(Time).range(0.0, 100.0),
            "Time constant of the growth of the brake's static force with the time at rest, in [0, 100] s; 0 = the full brake.staticRatio at once";
        /// Stribeck velocity of the brake, m/s. Default 0: the sliding force drops to brake.F_C at
        /// break-away.
        pub brake_stribeck_velocity: f64 = 0.0 => "brake.stribeckVelocity" .quantity(Velocity).range(0.0, 10.0),
            "Stribeck velocity of the brake: its sliding force falls from the break-away force to brake.F_C as exp(-(v/this)^2), in [0, 10] m/s; 0 = at once";
        /// Sliding speed at which the brake's viscous part adds another brake.F_C, m/s (viscous
        /// coefficient brake.F_C / this). Default 0: no viscous part.
        pub brake_viscous_velocity: f64 = 0.0 => "brake.viscousVelocity" .quantity(Velocity).range(0.0, 100.0),
            "Sliding speed at which the brake's velocity-strengthening part adds another brake.F_C (viscous coefficient brake.F_C / this), in [0, 100] m/s; 0 = none";
        /// Sliding speed above which the brake's velocity strengthening grows with the logarithm
        /// of the speed instead of linearly, m/s: F_C (this / brake.viscousVelocity) ln(1 + v /
        /// this). Default 0: linear throughout.
        pub brake_strengthening_velocity: f64 = 0.0 => "brake.strengtheningVelocity" .quantity(Velocity).range(0.0, 10.0),
            "Sliding speed above which the brake's velocity strengthening grows with the logarithm of the speed (brake.F_C (this / brake.viscousVelocity) ln(1 + v/this)), in [0, 10] m/s; 0 = linear throughout";
        /// Elastic deflection of the brake blocks at brake.F_C before they slip, m (stiffness
        /// brake.F_C / this). Default 0: a rigid brake.
        pub brake_presliding_length: f64 = 0.0 => "brake.preslidingLength" .quantity(Position).range(0.0, 0.05),
            "Pre-sliding deflection of the brake blocks at brake.F_C (stiffness brake.F_C / this), in [0, 0.05] m; 0 = rigid";
        /// Relaxation time of the deflected blocks, s: their damping is the stiffness times this.
        /// Default 0.
        pub brake_damping_time: f64 = 0.0 => "brake.dampingTime" .quantity(Time).range(0.0, 1.0),
            "Relaxation time of the deflected brake blocks (damping = stiffness x this), in [0, 1] s";
        /// The air in the chambers and orifices (declared with the chambers).
        pub gas: GasParams => group "gas.";
        /// Supply pressure at the plant's start time, Pa abs. Table 4.2 (6.50 bar).
        pub supply_pressure: f64 = 6.50 * BAR => "source.p0" .quantity(Pressure).range(0.0, 1e8),
            "Absolute supply pressure p_s0 at the start time (Table 4.2: 6.50 bar, i.e. about 5.5 bar gauge)";
        /// Rate of fall of the supply pressure, Pa/s. Table 4.2 (0.17 bar/s), section 3.5.1.
        pub supply_pressure_rate: f64 = 0.17 * BAR => "source.k" .quantity(PressureRate).range(0.0, 1e8),
            "Rate of fall k_ps of the supply pressure, p_s = p_s0 - k_ps t, never below exhaust.p (section 3.5.1, Table 4.2: 0.17 bar/s)";
        /// Exhaust (atmospheric) pressure, Pa abs. Table 4.2 (1.0 bar).
        pub exhaust_pressure: f64 = 1.0 * BAR => "exhaust.p" .quantity(Pressure).above(0.0).max(1e8),
            "Absolute exhaust pressure p_e, > 0 (Table 4.2: 1.0 bar)";
        /// Initial pressure of chamber 1, Pa abs. Table 4.2 (6.50 bar, closed mode).
        pub p1_initial: f64 = 6.50 * BAR => "initial.p1" .quantity(Pressure).range(0.0, 1e8),
            "Initial absolute pressure of chamber 1 (Table 4.2: 6.50 bar, closed mode)";
        /// Initial pressure of chamber 2, Pa abs. Table 4.2 (6.50 bar, closed mode).
        pub p2_initial: f64 = 6.50 * BAR => "initial.p2" .quantity(Pressure).range(0.0, 1e8),
            "Initial absolute pressure of chamber 2 (Table 4.2: 6.50 bar, closed mode)";
        /// Dead volume of chamber 1 at x = 0, m^3. Not given by the thesis; the valves sit at the
        /// cylinder ends with a few mm of pipe (sections 3.2, 3.4.2), so only ports, valve passages and
        /// the end cap remain: 1.5e-5 m^3 (15 cm^3, about 5 mm of stroke).
        pub dead_volume1: f64 = 1.5e-5 => "cylinder.V_dead1" .quantity(Volume).range(1e-8, 1.0),
            "Dead volume of chamber 1 at x = 0, > 0; not in the thesis: 15 cm^3 for ports, valve passages and end cap with valves at the cylinder (section 3.4.2)";
        /// Dead volume of chamber 2 at x = L, m^3. Same reasoning (symmetric actuator, section 3.2).
        pub dead_volume2: f64 = 1.5e-5 => "cylinder.V_dead2" .quantity(Volume).range(1e-8, 1.0),
            "Dead volume of chamber 2 at x = L, > 0; same reasoning as cylinder.V_dead1";
        /// Initial piston position, m. Table 4.2 (30 mm).
        pub x0: f64 = 0.030 => "initial.x" .quantity(Position).range(0.0, 10.0),
            "Initial piston position x0, in [0, cylinder.L] (Table 4.2: 30 mm)";
        /// Relative error tolerance of the adaptive integrator (absolute parts scale with stroke, 1
        /// m/s, supply pressure and full chamber mass). 1e-5 with the default `solver.method` (Bogacki-
        /// Shampine 3(2)): the tightest tolerance that costs nothing on the thesis cases (the 1 ms
        /// `solver.maxStep` sets the step there; 1e-6 starts to add steps), keeping the error vs a 1 us
        /// RK4 reference at 3e-5 mm on EXP12 and 3.6e-4 mm on a 1 kHz valve chatter
        /// (docs/performance.md section 4).
        pub tolerance: f64 = 1.0e-5 => "solver.tolerance" .quantity(Ratio).range(1e-12, 1e-2),
            "Relative error tolerance of the plant's adaptive integrator, in (0, 0.01]; 1e-5 keeps EXP12 within 3e-5 mm of a 1 us RK4 reference at no extra cost on the thesis cases";
        /// Largest internal step, s. 1 ms (the thesis's finest time increment, SIM3 / Table 4.2) so
        /// that no sign change of velocity, gap to a stop or break-away margin can appear and vanish
        /// inside one step unseen.
        pub max_step: f64 = 1.0e-3 => "solver.maxStep" .quantity(Time).range(1e-6, 1.0),
            "Largest internal integration step, in (0, 1] s, so no velocity reversal or break-away can pass unseen inside one step";
        /// The embedded Runge-Kutta pair of the adaptive integrator, [`METHOD_DORMAND_PRINCE`] (1) or
        /// [`METHOD_BOGACKI_SHAMPINE`] (2). Both share the step control, breakpoints, event location
        /// and FSAL reuse. Default 2: with steps capped at 1 ms the 3 right-hand sides per step of
        /// BS3(2) (6 for DP5(4)) keep the error within 0.001 mm of a 1 us RK4 reference on EXP12 and a
        /// 1 kHz chatter at ~0.6x the cost (the accuracy-cost study in docs/performance.md section 4).
        pub method: i32 = METHOD_BOGACKI_SHAMPINE => "solver.method" .range(METHOD_DORMAND_PRINCE as f64, METHOD_BOGACKI_SHAMPINE as f64),
            "Embedded Runge-Kutta pair of the plant's adaptive integrator: 1 Dormand-Prince 5(4), 2 Bogacki-Shampine 3(2); both share step control, valve-switch breakpoints and event location; default 2: within 0.001 mm of a 1 us RK4 reference on EXP12 at about 0.6 times the cost of 1";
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
            valve: ValveParams { first_delay: 0.050, ..ValveParams::default() },
            ..PlantParams::default()
        }
    }

    /// Refuses values outside their physical/numerical domain: each parameter's declared
    /// range, then the rules that span several parameters. The first offending parameter
    /// is reported.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.check_ranges()?;
        let names = &Self::NAMES;
        // The linear band must lie above b (r in [1 - band, 1] with 1 - band > b).
        let valve = &self.valve;
        let band_limit = Bound::Open(1.0 - valve.critical_ratio);
        check(ValveParams::NAMES.laminar_band, valve.laminar_band, Bound::Open(0.0), band_limit)?;
        // C_FA < m keeps m a + C_FA |a| sign(v) = G strictly monotone in a (unique solution).
        check(names.acceleration_friction, self.acceleration_friction, Bound::Closed(0.0), Bound::Open(self.mass))?;
        check(names.x0, self.x0, Bound::Closed(0.0), Bound::Closed(self.stroke))?;
        // The delay of a change to supply, switchDelay + offset, must not be negative.
        check(
            ValveParams::NAMES.supply_delay_offset,
            valve.supply_delay_offset,
            Bound::Closed(-valve.switch_delay),
            Bound::Closed(10.0),
        )?;
        // A brake length or speed of 0 switches its part off; a nonzero one must keep the
        // forces it divides finite (a stiffness of at most 1e6 brake.F_C per metre, a viscous
        // coefficient of at most 1e3 brake.F_C per m/s).
        for (name, value, least) in [
            (names.brake_presliding_length, self.brake_presliding_length, 1e-6),
            (names.brake_viscous_velocity, self.brake_viscous_velocity, 1e-3),
        ] {
            if value != 0.0 && value < least {
                let hi = PlantParams::SPECS.iter().find(|s| s.name == name).map_or(Bound::Unbounded, |s| s.range.hi);
                let allowed = format!("0 (off) or {}", Range { lo: Bound::Closed(least), hi }.text());
                return Err(ParamError { name, allowed, value });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use model_description::{Value, ValueVec};

    /// The defaults with the parameter called `name` set to `value`, as the FMU reads them.
    fn with(name: &str, value: f64) -> PlantParams {
        let mut store = ValueVec::starts::<PlantParams>();
        let i = PlantParams::index_of(name).unwrap_or_else(|| panic!("no parameter {name}"));
        store.0[i] = match store.0[i] {
            Value::Integer(_) => Value::Integer(value as i32),
            _ => Value::Real(value),
        };
        PlantParams::read(&store, 0).unwrap()
    }

    #[test]
    fn defaults_are_valid() {
        PlantParams::default().validate().unwrap();
        PlantParams::sim5().validate().unwrap();
    }

    #[test]
    fn every_name_reaches_its_own_field() {
        let d = PlantParams::default();
        for (i, spec) in PlantParams::SPECS.iter().enumerate() {
            let changed = with(spec.name, 1.0 + i as f64);
            assert_ne!(changed, d, "{} changes nothing", spec.name);
            for other in &PlantParams::SPECS[..i] {
                assert_ne!(changed, with(other.name, 1.0 + i as f64), "{} and {} share a field", spec.name, other.name);
            }
        }
        assert_eq!(with("load.m", 12.5).mass, 12.5);
        assert_eq!(with("solver.method", 1.0).method, METHOD_DORMAND_PRINCE);
        assert_eq!(PlantParams::NAMES.x0, "initial.x");
    }

    #[test]
    fn display_format() {
        let e = PlantParams { mass: -1.0, ..PlantParams::default() }.validate().unwrap_err();
        assert_eq!(e.name, "load.m");
        assert_eq!(e.to_string(), "load.m = -1: allowed range [0.001, 100000]");
        let e = with("exhaust.p", 0.0).validate().unwrap_err();
        assert_eq!(e.to_string(), "exhaust.p = 0: allowed range (0, 100000000]");
        let e = with("initial.x", 0.301).validate().unwrap_err();
        assert_eq!(e.to_string(), "initial.x = 0.301: allowed range [0, 0.3]");
        let e = with("brake.preslidingLength", 1e-9).validate().unwrap_err();
        assert_eq!(e.to_string(), "brake.preslidingLength = 1e-9: allowed 0 (off) or range [1e-6, 0.05]");
        let e = with("brake.viscousVelocity", 1e-4).validate().unwrap_err();
        assert_eq!(e.to_string(), "brake.viscousVelocity = 0.0001: allowed 0 (off) or range [0.001, 100]");
        with("brake.preslidingLength", 0.0).validate().unwrap();
        with("brake.preslidingLength", 1e-6).validate().unwrap();
    }

    #[test]
    fn refusals() {
        let cases: &[(&str, f64)] = &[
            ("load.m", 0.0),
            ("cylinder.A", 0.0),
            ("cylinder.L", -0.1),
            ("valve.A_supply", -1e-9),
            ("valve.A_exhaust", -1e-9),
            ("valve.b", 1.0),
            ("valve.b", -0.1),
            ("valve.laminarBand", 0.0),
            ("valve.laminarBand", 0.7),
            ("valve.firstDelay", -0.001),
            ("valve.switchDelay", -0.001),
            ("valve.supplyDelayOffset", -0.011),
            ("valve.supplyDelayOffset", 10.5),
            ("friction.F_C", -1.0),
            ("friction.C_FV", -1.0),
            ("friction.C_FV_reversed", -1.0),
            ("friction.C_FV_decayRate", -1.0),
            ("friction.C_FV_decayRate", 2e3),
            ("friction.C_FA", 37.0),
            ("friction.C_FP", -1.0),
            ("friction.F_static", -1.0),
            ("brake.F_C", -1.0),
            ("brake.staticRatio", 0.99),
            ("brake.staticRatio", 11.0),
            ("brake.dwellTime", -1.0),
            ("brake.stribeckVelocity", -1.0),
            ("brake.viscousVelocity", -1.0),
            ("brake.preslidingLength", -1e-3),
            ("brake.preslidingLength", 0.06),
            ("brake.dampingTime", -1.0),
            ("gas.n", 0.99),
            ("gas.n", 1.7),
            ("gas.T", 0.0),
            ("gas.R", 0.0),
            ("source.p0", -1.0),
            ("source.k", -1.0),
            ("exhaust.p", 0.0),
            ("initial.p1", -1.0),
            ("initial.p2", -1.0),
            ("cylinder.V_dead1", 0.0),
            ("cylinder.V_dead2", 0.0),
            ("initial.x", -0.001),
            ("initial.x", 0.301),
            ("solver.tolerance", 0.0),
            ("solver.maxStep", 0.0),
            ("solver.method", 0.0),
            ("solver.method", 3.0),
            ("solver.method", -1.0),
        ];
        for &(name, v) in cases {
            let e = with(name, v).validate().expect_err(name);
            assert_eq!(e.name, name, "{v}");
        }
        with("solver.method", 2.0).validate().unwrap();
        for spec in PlantParams::SPECS.iter().filter(|s| s.name != "solver.method") {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let e = with(spec.name, bad).validate().expect_err(spec.name);
                assert_eq!(e.name, spec.name);
            }
        }
    }
}
