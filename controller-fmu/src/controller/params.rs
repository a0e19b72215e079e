//! Controller parameters, their defaults (EXP12 of Table 5.1) and validation.
//!
//! Each parameter is one row of the [`ControllerParams`] declaration (field, default, FMU
//! variable name, quantity, range, description); the FMU's table, its documentation and
//! the range check of every parameter are generated from it. Every refusal is a
//! [`ParamError`] whose `name` is the FMU variable name of the offending parameter, so the
//! binding can pass it straight to the log.

pub use model_description::range::ParamError;
use model_description::{integer_enum, variables, VariableGroup};
use serde::{Deserialize, Serialize};

/// Highest accepted sampling rate (Hz). The thesis uses 200 Hz and 1 kHz (section 5.2);
/// the cap keeps the per-call sample loop bounded for any accepted parameter set.
pub const MAX_RATE: f64 = 1.0e6;

/// The mode-2 control law (section 4.3.2; list in section 4.4; Table 5.1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Scheme {
    /// Scheme 1: e = x_d - x (figure 4.6). Unstable on the rig (EXP8).
    Position = 1,
    /// Scheme 2: e = x_d - (x + tau_c v) (figure 4.10, EXP9-11).
    PositionVelocity = 2,
    /// Scheme 3: e = x_d - (x + tau_c v + K_p (p1 - p2)) (figure 4.13, EXP12-24).
    PositionVelocityPressure = 3,
}

integer_enum!(Scheme { Position = 1, PositionVelocity = 2, PositionVelocityPressure = 3 });

impl TryFrom<i32> for Scheme {
    type Error = ParamError;
    fn try_from(i: i32) -> Result<Self, ParamError> {
        Scheme::from_int(i).ok_or_else(|| ParamError {
            name: ControllerParams::NAMES.scheme,
            allowed: "values {1, 2, 3}".to_string(),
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
    /// All tunable constants of the dual-mode controller, SI units. The defaults are EXP12
    /// of Table 5.1 (scheme 3, K_sw 0.16 s^2/m, tau_c 32 ms, K_p 92e-9 m^3/N), sampling as
    /// section 5.2, in-position 1 mm / 5 mm/s / 0.1 s, thesis behaviour after arrival,
    /// measured position, setpoint tolerance 1 um.
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    pub struct ControllerParams as parameters with names ControllerParamNames {
        pub scheme: Scheme = Scheme::PositionVelocityPressure => "scheme",
            "Mode-2 feedback scheme: 1 position, 2 position + velocity, 3 position + velocity + differential pressure (sections 4.4, 5.4-5.6)";
        /// s^2/m. 0.15 in eq 4.4 and section 4.4; 0.16 for EXP8-21 and 2.56 for the shortened
        /// mode 1 of EXP22-24 in Table 5.1, whose column header prints the unit as s^-1;
        /// section 4.3.1 gives m^-1 s^2.
        pub k_sw: f64 = 0.16 => "Ksw" .quantity(SwitchingGain).min(0.0),
            "Switching-curve constant K_sw: mode 1 ends when |x_d - x| <= K_sw v^2 moving toward the target (eq 4.3; Table 5.1: 0.16)";
        /// s (schemes 2 and 3).
        pub tau_c: f64 = 32e-3 => "tau_c" .quantity(Time).min(0.0),
            "Velocity feedback time constant tau_c of schemes 2 and 3 (Table 5.1, EXP12: 32 ms)";
        /// m^3/N, i.e. metres per pascal of p1 - p2 (scheme 3).
        pub k_p: f64 = 92e-9 => "Kp" .quantity(Compliance).min(0.0),
            "Differential-pressure feedback gain K_p of scheme 3 (Table 5.1, EXP12: 92e-9 m^3/N)";
        /// Hz; at most [`MAX_RATE`].
        pub mode1_rate: f64 = 200.0 => "mode1.rate" .quantity(Frequency).above(0.0).max(MAX_RATE),
            "Sampling rate in mode 1 (section 5.2: 200 Hz, limited by the squaring routine)";
        /// Hz; also used while idle and holding; at most [`MAX_RATE`].
        pub mode2_rate: f64 = 1000.0 => "mode2.rate" .quantity(Frequency).above(0.0).max(MAX_RATE),
            "Sampling rate in mode 2, idle and holding (section 5.2: 1 kHz)";
        /// m, on |x_d - x|.
        pub x_tolerance: f64 = 1e-3 => "inPosition.xTolerance" .quantity(Position).above(0.0),
            "Position band for inPosition (> 0; default 1 mm, the thesis's +-1 mm target band)";
        /// m/s, on |v|.
        pub v_tolerance: f64 = 5e-3 => "inPosition.vTolerance" .quantity(Velocity).above(0.0),
            "Velocity band for inPosition (> 0; default 5 mm/s)";
        /// s.
        pub hold_time: f64 = 0.1 => "inPosition.holdTime" .quantity(Time).min(0.0),
            "Time both bands must hold before inPosition (default 0.1 s, the time a lock needs to engage, section 4.2)";
        /// `false` (thesis): mode 2 keeps regulating after arrival. `true`: once in position,
        /// go to mode 3 (both valves to supply) until the setpoint changes.
        pub hold_on_arrival: bool = false => "holdOnArrival",
            "When true, both valves go to supply (mode 3) once in position, until the setpoint changes; false is the thesis's behaviour";
        pub position_source: PositionSource = PositionSource::Measured => "positionSource",
            "0: position from the piston.x input; 1: integrate piston.v from the first sampled position, as the thesis's rig did (sections 3.4.3, 5.2)";
        /// m, against the latched target. 1 um is far below anything the rig could resolve
        /// (LVDT quantisation 80 um, Table 3.1) and the 1 mm positioning band, yet far above
        /// the rounding noise of a double passed through a co-simulation master (~1e-17 m).
        pub target_tolerance: f64 = 1e-6 => "target.tolerance" .quantity(Position).above(0.0),
            "Smallest change of target.x that starts a new move (> 0; default 1 um, far below the 80 um position resolution of Table 3.1)";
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

    /// Refuses every value outside its declared range: negative gains, non-positive or
    /// non-finite rates (or rates above [`MAX_RATE`]), non-positive tolerances, a negative
    /// hold time and anything non-finite. No rule spans several parameters. The enums are
    /// valid by construction; an out-of-range integer is refused by `Scheme::try_from` /
    /// `PositionSource::try_from`.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.check_ranges()
    }

    pub(crate) fn mode1_period(&self) -> f64 {
        1.0 / self.mode1_rate
    }

    pub(crate) fn mode2_period(&self) -> f64 {
        1.0 / self.mode2_rate
    }
}
