//! Controller parameters, their defaults (EXP12 of Table 5.1) and validation.
//!
//! Each parameter is one row of the [`ControllerParams`] declaration (field, default, FMU
//! variable name, quantity, range, description); the FMU's table, its documentation and
//! the range check of every parameter are generated from it. Every refusal is a
//! [`ParamError`] whose `name` is the FMU variable name of the offending parameter, so the
//! binding can pass it straight to the log.

pub use model_description::range::ParamError;
use model_description::{integer_enum, variables, VariableGroup};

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
        /// Scheme 4's tuning, the valve delays it plans with and its model of the actuator
        /// (declared with scheme 4, [`Scheme4Params`]).
        pub scheme4: Scheme4Params => group "scheme4.";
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
    /// time and anything non-finite. The rules that span several parameters are all
    /// scheme 4's ([`Scheme4Params::validate`]). The enums are valid by construction; an
    /// out-of-range integer is refused by `Scheme::try_from` / `PositionSource::try_from`.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.check_ranges()?;
        self.scheme4.validate()
    }

    pub(crate) fn mode1_period(&self) -> f64 {
        1.0 / self.mode1_rate
    }

    pub(crate) fn mode2_period(&self) -> f64 {
        1.0 / self.mode2_rate
    }
}
