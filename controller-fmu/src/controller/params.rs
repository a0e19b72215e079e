//! Controller parameters, their defaults (EXP12 of Table 5.1) and validation.
//!
//! Each parameter is one row of the [`ControllerParams`] declaration (field, default, FMU
//! variable name, quantity, range, description); the FMU's table, its documentation and
//! the range check of every parameter are generated from it. Every refusal is a
//! [`ParamError`] whose `name` is the FMU variable name of the offending parameter, so the
//! binding can pass it straight to the log.

use model_description::range::FmtValue;
pub use model_description::range::ParamError;
use model_description::{integer_enum, variables, VariableGroup};

use super::scheme4::model::ModelParams;
use super::scheme4::Scheme4Params;
use serde::{Deserialize, Serialize};

/// Highest accepted sampling rate (Hz): 100 kHz, one sample per 10 us, the plant's shortest
/// communication step; 100 times the thesis's fastest rate (1 kHz, section 5.2) and a
/// thousand times faster than the 10 ms the valves need to switch (section 4.3.1), so
/// faster sampling cannot change what the valves do.
pub const MAX_RATE: f64 = 1.0e5;

/// Lowest accepted sampling rate (Hz): 10 Hz. The thesis's moves last 0.3-0.6 s (figures
/// 5.2-5.9) and its valves switch in 10-30 ms (Table 4.2, section 4.3.1); at 10 Hz a move
/// still gets a few samples in mode 1 and the relay of mode 2 one decision per 100 ms.
/// Slower rates are not a controller any more (at 1e-300 Hz it would never sample).
pub const MIN_RATE: f64 = 10.0;

/// The mode-2 control law (section 4.3.2; list in section 4.4; Table 5.1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Scheme {
    /// Scheme 1: e = x_d - x (figure 4.6). Unstable on the rig (EXP8).
    Position = 1,
    /// Scheme 2: e = x_d - (x + tau_c v) (figure 4.10, EXP9-11).
    PositionVelocity = 2,
    /// Scheme 3: e = x_d - (x + tau_c v + K_p (p1 - p2)) (figure 4.13, EXP12-24).
    PositionVelocityPressure = 3,
    /// Scheme 4 (beyond the thesis): predicted valve plans instead of modes 1 and 2;
    /// settles within 0.1 mm and ends with the valves still ([`super::scheme4`]).
    Precision = 4,
}

integer_enum!(Scheme { Position = 1, PositionVelocity = 2, PositionVelocityPressure = 3, Precision = 4 });

impl TryFrom<i32> for Scheme {
    type Error = ParamError;
    fn try_from(i: i32) -> Result<Self, ParamError> {
        Scheme::from_int(i).ok_or_else(|| ParamError {
            name: ControllerParams::NAMES.scheme,
            allowed: "values {1, 2, 3, 4}".to_string(),
            value: f64::from(i),
        })
    }
}

/// Where the controller's position comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum PositionSource {
    /// Use the `piston.x` input at every sample.
    Measured = 0,
    /// As the thesis rig (section 3.4.3, 5.2): take `piston.x` once, at the first sample,
    /// then integrate `piston.v` (trapezoidal rule over each sample interval).
    IntegratedVelocity = 1,
}

integer_enum!(PositionSource { Measured = 0, IntegratedVelocity = 1 });

impl TryFrom<i32> for PositionSource {
    type Error = ParamError;
    fn try_from(i: i32) -> Result<Self, ParamError> {
        PositionSource::from_int(i).ok_or_else(|| ParamError {
            name: ControllerParams::NAMES.position_source,
            allowed: "values {0, 1}".to_string(),
            value: f64::from(i),
        })
    }
}

variables! {
    /// The constants of the dual-mode controller, SI units. The defaults are EXP12 of Table
    /// 5.1 (scheme 3, K_sw 0.16 s^2/m, tau_c 32 ms, K_p 92e-9 m^3/N), sampling as section
    /// 5.2, in-position 1 mm / 5 mm/s / 0.1 s, thesis behaviour after arrival, measured
    /// position, setpoint threshold 1 um.
    ///
    /// Tunable (a master may change them between communication steps; they act from the
    /// next sample on, [`Controller::retune`](super::Controller::retune)): the gains K_sw,
    /// tau_c, K_p (gain scheduling, online tuning: each is a coefficient of the law at a
    /// sample, with no state built from it), the in-position bands and the setpoint
    /// threshold (tests, read at each sample). Fixed: the in-position hold time (the
    /// monitor's position history is spaced by it, see [`super::monitor`]), the scheme (the structure of
    /// the law; scheme 3 with K_p = 0 is scheme 2, scheme 2 with tau_c = 0 scheme 1, so the
    /// gains already reach the others), the two sampling rates (the controller hardware's,
    /// section 5.2; the sample clock is anchored on them), what happens on arrival and where
    /// the position comes from (the set-up of the rig, and a velocity integral that starts at
    /// the first sample), and scheme 4's tuning and actuator model (its planner builds its
    /// plans and identification from them).
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    pub struct ControllerParams as parameters with names ControllerParamNames {
        pub scheme: Scheme = Scheme::PositionVelocityPressure => "scheme",
            "Mode-2 feedback scheme: 1 position, 2 position + velocity, 3 position + velocity + differential pressure (sections 4.4, 5.4-5.6); 4 precision positioning with predicted valve plans (beyond the thesis; see Sampling in documentation/index.html)";
        /// s^2/m. 0.15 in eq 4.4 and section 4.4; 0.16 for EXP8-21 and 2.56 for the shortened
        /// mode 1 of EXP22-24 in Table 5.1, whose column header prints the unit as s^-1;
        /// section 4.3.1 gives m^-1 s^2.
        pub k_sw: f64 = 0.16 => "Ksw" .tunable().quantity(SwitchingGain).range(0.0, 100.0),
            "Switching-curve constant K_sw, in [0, 100] s^2/m: mode 1 ends when |x_d - x| <= K_sw v^2 moving toward the target (eq 4.3; Table 5.1: 0.16, 2.56 for EXP22-24). K_sw = 1 / (2 a) for a deceleration a, so 100 s^2/m is a braking of 5 mm/s^2, below anything an on-off valve drive does";
        /// s (schemes 2 and 3).
        pub tau_c: f64 = 32e-3 => "tau_c" .tunable().quantity(Time).range(0.0, 10.0),
            "Velocity feedback time constant tau_c of schemes 2 and 3, in [0, 10] s (Table 5.1, EXP12: 32 ms; 0.5 s for scheme 2, section 4.4). 10 s is more than 15 times longer than any move of the thesis: beyond it the velocity term alone decides the relay";
        /// m^3/N, i.e. metres per pascal of p1 - p2 (scheme 3).
        pub k_p: f64 = 92e-9 => "Kp" .tunable().quantity(Compliance).range(0.0, 1e-5),
            "Differential-pressure feedback gain K_p of scheme 3, in [0, 1e-5] m^3/N (Table 5.1, EXP12: 92e-9 m^3/N). 1e-5 m^3/N turns a pressure difference of 1 bar into 1 m of position error, more than any stroke, and is 20 times the largest gain of the thesis's design rule (K_p = 889e-9 tau_c with tau_c = 0.5 s, section 4.4)";
        /// Hz, in [[`MIN_RATE`], [`MAX_RATE`]].
        pub mode1_rate: f64 = 200.0 => "mode1.rate" .quantity(Frequency).range(MIN_RATE, MAX_RATE),
            "Sampling rate in mode 1, in [10, 100000] Hz (section 5.2: 200 Hz, limited by the squaring routine). Below 10 Hz a move of the thesis (0.3-0.6 s) gets too few samples to end on the switching curve; above 100 kHz samples are closer than the plant's shortest communication step (10 us)";
        /// Hz, in [[`MIN_RATE`], [`MAX_RATE`]]; also used while idle and holding.
        pub mode2_rate: f64 = 1000.0 => "mode2.rate" .quantity(Frequency).range(MIN_RATE, MAX_RATE),
            "Sampling rate in mode 2, idle and holding, in [10, 100000] Hz (section 5.2: 1 kHz). The valves switch in 10-30 ms (Table 4.2), so a relay sampled below 10 Hz no longer regulates; above 100 kHz samples are closer than the plant's shortest communication step (10 us)";
        /// m, on |x_d - x|.
        pub x_tolerance: f64 = 1e-3 => "arrival.xTolerance" .tunable().quantity(Position).above(0.0).max(10.0),
            "Position band for inPosition, in (0, 10] m (default 1 mm, the thesis's +-1 mm target band; 10 m is the longest stroke the plant model accepts)";
        /// m/s, on the position's drift over `hold_time` (see [`super::monitor`]).
        pub v_tolerance: f64 = 5e-3 => "arrival.vTolerance" .tunable().quantity(Velocity).above(0.0).max(100.0),
            "Band on the mean velocity over arrival.holdTime for inPosition, in (0, 100] m/s (default 5 mm/s; pneumatic drives stay below 10 m/s)";
        /// s.
        pub hold_time: f64 = 0.1 => "arrival.holdTime" .quantity(Time).range(0.0, 1e4),
            "Time both bands must hold before inPosition, in [0, 10000] s (default 0.1 s, the time a lock needs to engage, section 4.2)";
        /// `false` (thesis): mode 2 keeps regulating after arrival. `true`: once in position,
        /// go to mode 3 (both valves to supply) until the setpoint changes.
        pub hold_on_arrival: bool = false => "holdOnArrival",
            "When true, both valves go to supply (mode 3) once in position, until the setpoint changes; false is the thesis's behaviour";
        pub position_source: PositionSource = PositionSource::Measured => "positionSource",
            "0: position from the piston.x input; 1: integrate piston.v from the first sampled position, as the thesis's rig did (sections 3.4.3, 5.2)";
        /// m, against the latched target. 1 um is far below anything the rig could resolve
        /// (LVDT quantisation 80 um, Table 3.1) and the 1 mm positioning band, yet far above
        /// the rounding noise of a double passed through a co-simulation master (~1e-17 m).
        pub target_tolerance: f64 = 1e-6 => "targetChange.threshold" .tunable().quantity(Position).above(0.0).max(10.0),
            "Smallest change of target.x that starts a new move, in (0, 10] m (default 1 um, far below the 80 um position resolution of Table 3.1; 10 m is the longest stroke the plant model accepts)";
        // ---- scheme 4 (precision positioning): its tuning, the valve delays it plans with
        // and its model of the actuator (defaults: the actuator of Table 4.2 as the
        // PneumaticActuator FMU models it). Unused by schemes 1-3.
        /// m: the move is done when the position estimate is this close.
        pub s4_tolerance: f64 = 30e-6 => "scheme4.tolerance" .quantity(Position).above(0.0).max(10.0),
            "Scheme 4: the move is done when the position estimate is this close to the target, in (0, 10] m (10 m: the longest stroke the plant model accepts)";
        /// m: hysteresis of the hold.
        pub s4_release_band: f64 = 90e-6 => "scheme4.releaseBand" .quantity(Position).above(0.0).max(10.0),
            "Scheme 4: while holding, corrections resume only beyond this error, in (0, 10] m (>= scheme4.tolerance)";
        /// m.
        pub s4_new_move_band: f64 = 3e-3 => "scheme4.newMoveBand" .quantity(Position).above(0.0).max(10.0),
            "Scheme 4: beyond this error at rest a new transport starts instead of a correction, in (0, 10] m (>= scheme4.releaseBand)";
        /// m: so that the correction moves toward the target instead of back.
        pub s4_aim: f64 = 0.3e-3 => "scheme4.aim" .quantity(Position).range(0.0, 10.0),
            "Scheme 4: the landing aims this far short of the target, in [0, 10] m; a correction completes the move";
        pub s4_identify_load: bool = true => "scheme4.identifyLoad",
            "Scheme 4: identify the moving mass and sliding friction during transport and plan with them";
        /// s (Table 4.2: solenoid dead time).
        pub s4_first_delay: f64 = 0.030 => "scheme4.valve.firstDelay" .quantity(Time).range(0.0, 10.0),
            "Scheme 4: valve dead time of a command given in the closed mode, as its plans assume (Table 4.2: 30 ms)";
        /// s (section 4.3.1).
        pub s4_switch_delay: f64 = 0.010 => "scheme4.valve.switchDelay" .quantity(Time).range(0.0, 10.0),
            "Scheme 4: valve dead time of every later command change, as its plans assume (section 4.3.1: 10 ms)";
        pub s4_mass: f64 = 37.0 => "scheme4.model.m" .quantity(Mass).range(1e-3, 1e5),
            "Scheme 4 model: moving mass (Table 4.2: 37 kg; refined during transport when scheme4.identifyLoad)";
        pub s4_area: f64 = 2.9e-3 => "scheme4.model.A" .quantity(Area).range(1e-6, 1.0),
            "Scheme 4 model: piston area (2.9e-3 m^2)";
        pub s4_stroke: f64 = 0.3 => "scheme4.model.L" .quantity(Position).range(1e-3, 10.0),
            "Scheme 4 model: stroke (300 mm)";
        pub s4_dead_volume1: f64 = 1.5e-5 => "scheme4.model.V_dead1" .quantity(Volume).range(1e-8, 1.0),
            "Scheme 4 model: dead volume of chamber 1 at x = 0";
        pub s4_dead_volume2: f64 = 1.5e-5 => "scheme4.model.V_dead2" .quantity(Volume).range(1e-8, 1.0),
            "Scheme 4 model: dead volume of chamber 2 at x = L";
        pub s4_supply_area: f64 = 3.1e-6 => "scheme4.model.A_supply" .quantity(Area).above(0.0).max(1e-3),
            "Scheme 4 model: effective area of each valve's supply path (Table 4.2: 3.1e-6 m^2)";
        pub s4_exhaust_area: f64 = 4.6e-6 => "scheme4.model.A_exhaust" .quantity(Area).above(0.0).max(1e-3),
            "Scheme 4 model: effective area of each valve's exhaust path (Table 4.2: 4.6e-6 m^2)";
        /// Below 1 - the model's linear band (1e-3), with a margin.
        pub s4_critical_ratio: f64 = 0.3 => "scheme4.model.b" .quantity(Ratio).min(0.0).below(0.998),
            "Scheme 4 model: critical pressure ratio of the Sanville flow formula";
        pub s4_polytropic: f64 = 1.27 => "scheme4.model.n" .quantity(Ratio).range(1.0, 1.67),
            "Scheme 4 model: polytropic exponent of the chambers (Table 4.2: 1.27)";
        pub s4_temperature: f64 = 293.0 => "scheme4.model.T" .quantity(Temperature).range(1.0, 2000.0),
            "Scheme 4 model: gas temperature (293 K)";
        pub s4_exhaust_pressure: f64 = 1.0e5 => "scheme4.model.p_exhaust" .quantity(Pressure).above(0.0).max(1e8),
            "Scheme 4 model: absolute exhaust pressure (1.0 bar)";
        /// Pa abs; only when the first sample does not show the closed mode.
        pub s4_supply_pressure: f64 = 6.5e5 => "scheme4.model.p_supply" .quantity(Pressure).above(0.0).max(1e8),
            "Scheme 4 model: absolute supply pressure, used only when the first sample does not find both chambers at one pressure (closed mode), which is then taken as the supply (> scheme4.model.p_exhaust)";
        pub s4_supply_rate: f64 = 0.17e5 => "scheme4.model.k_supply" .quantity(PressureRate).range(0.0, 1e8),
            "Scheme 4 model: fall rate of the supply pressure (Table 4.2: 0.17 bar/s)";
        pub s4_coulomb: f64 = 22.0 => "scheme4.model.F_C" .quantity(Force).range(0.0, 1e5),
            "Scheme 4 model: Coulomb friction (22 N; refined during transport when scheme4.identifyLoad)";
        pub s4_viscous_first: f64 = 75.0 => "scheme4.model.C_FV" .quantity(ViscousDamping).range(0.0, 1e6),
            "Scheme 4 model: velocity friction before the first reversal (75 N s/m)";
        pub s4_viscous: f64 = 375.0 => "scheme4.model.C_FV_reversed" .quantity(ViscousDamping).range(0.0, 1e6),
            "Scheme 4 model: velocity friction after the first reversal (375 N s/m)";
        pub s4_pressure_friction: f64 = 30e-5 => "scheme4.model.C_FP" .quantity(Area).range(0.0, 1.0),
            "Scheme 4 model: pressure-difference friction coefficient (30e-5 m^2)";
        pub s4_static_friction: f64 = 22.0 => "scheme4.model.F_static" .quantity(Force).range(0.0, 1e5),
            "Scheme 4 model: static (break-away) friction (22 N)";
    }
}

impl ControllerParams {
    /// `scheme` from the FMU integer (1..=3).
    pub fn scheme_from_int(i: i32) -> Option<Scheme> {
        Scheme::from_int(i)
    }

    /// `positionSource` from the FMU integer (0..=1).
    pub fn position_source_from_int(i: i32) -> Option<PositionSource> {
        PositionSource::from_int(i)
    }

    /// Refuses every value outside its declared range: negative or absurdly large gains,
    /// rates outside [[`MIN_RATE`], [`MAX_RATE`]], non-positive tolerances, a negative hold
    /// time and anything non-finite. Three rules span several parameters, all of scheme 4:
    /// its bands nest (tolerance <= release band <= new-move band) and its model's supply
    /// is above its exhaust. The enums are valid by construction; an out-of-range integer
    /// is refused by `Scheme::try_from` / `PositionSource::try_from`.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.check_ranges()?;
        let names = &ControllerParams::NAMES;
        let at_least = |name: &'static str, value: f64, lo: f64, what: &str| {
            if value >= lo {
                Ok(())
            } else {
                Err(ParamError { name, allowed: format!("range [{}, inf) ({what})", FmtValue(lo)), value })
            }
        };
        at_least(names.s4_release_band, self.s4_release_band, self.s4_tolerance, "at least scheme4.tolerance")?;
        at_least(names.s4_new_move_band, self.s4_new_move_band, self.s4_release_band, "at least scheme4.releaseBand")?;
        if self.s4_supply_pressure <= self.s4_exhaust_pressure {
            return Err(ParamError {
                name: names.s4_supply_pressure,
                allowed: format!("range ({}, 1e8] (above scheme4.model.p_exhaust)", FmtValue(self.s4_exhaust_pressure)),
                value: self.s4_supply_pressure,
            });
        }
        Ok(())
    }

    /// Scheme 4's parameters as its planner uses them.
    pub fn scheme4(&self) -> Scheme4Params {
        Scheme4Params {
            model: ModelParams {
                mass: self.s4_mass,
                area: self.s4_area,
                stroke: self.s4_stroke,
                dead_volume: [self.s4_dead_volume1, self.s4_dead_volume2],
                supply_area: self.s4_supply_area,
                exhaust_area: self.s4_exhaust_area,
                critical_ratio: self.s4_critical_ratio,
                polytropic: self.s4_polytropic,
                temperature: self.s4_temperature,
                exhaust_pressure: self.s4_exhaust_pressure,
                supply_pressure: self.s4_supply_pressure,
                supply_rate: self.s4_supply_rate,
                coulomb: self.s4_coulomb,
                viscous_first: self.s4_viscous_first,
                viscous: self.s4_viscous,
                pressure_friction: self.s4_pressure_friction,
                static_friction: self.s4_static_friction,
            },
            first_delay: self.s4_first_delay,
            switch_delay: self.s4_switch_delay,
            tolerance: self.s4_tolerance,
            release_band: self.s4_release_band,
            new_move_band: self.s4_new_move_band,
            aim: self.s4_aim,
            identify_load: self.s4_identify_load,
        }
    }

    pub(crate) fn mode1_period(&self) -> f64 {
        1.0 / self.mode1_rate
    }

    pub(crate) fn mode2_period(&self) -> f64 {
        1.0 / self.mode2_rate
    }
}
