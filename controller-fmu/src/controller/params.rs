//! Controller parameters, their defaults (EXP12 of Table 5.1) and validation.
//!
//! Every refusal is a [`ParamError`] whose `name` is the FMU variable name of the
//! offending parameter (see [`names`]), so the binding can pass it straight to the log.

pub use model_description::range::ParamError;
use model_description::range::{check, Bound};
use serde::{Deserialize, Serialize};

/// FMU variable names, used as [`ParamError::name`] and [`InputError::name`](super::InputError).
pub mod names {
    /// Mode-2 feedback scheme (section 4.3.2, 4.4).
    pub const SCHEME: &str = "scheme";
    /// Mode-1 switching-curve constant K_sw (eq 4.3-4.4).
    pub const K_SW: &str = "Ksw";
    /// Velocity feedback time constant tau_c (schemes 2 and 3).
    pub const TAU_C: &str = "tau_c";
    /// Differential-pressure feedback gain K_p (scheme 3).
    pub const K_P: &str = "Kp";
    /// Mode-1 sampling rate (section 5.2).
    pub const MODE1_RATE: &str = "mode1.rate";
    /// Mode-2 (and idle/holding) sampling rate (section 5.2).
    pub const MODE2_RATE: &str = "mode2.rate";
    /// Position band of the in-position monitor.
    pub const X_TOLERANCE: &str = "inPosition.xTolerance";
    /// Velocity band of the in-position monitor.
    pub const V_TOLERANCE: &str = "inPosition.vTolerance";
    /// Time both bands must hold before `inPosition` (section 4.2 j).
    pub const HOLD_TIME: &str = "inPosition.holdTime";
    /// Go to the holding mode once in position.
    pub const HOLD_ON_ARRIVAL: &str = "holdOnArrival";
    /// Measured position or integrated velocity (section 3.4.3, 5.2).
    pub const POSITION_SOURCE: &str = "positionSource";
    /// Smallest setpoint change that starts a new move.
    pub const TARGET_TOLERANCE: &str = "target.tolerance";

    /// Input: desired position x_d.
    pub const TARGET_X: &str = "target.x";
    /// Input: measured piston position x.
    pub const PISTON_X: &str = "piston.x";
    /// Input: measured piston velocity v.
    pub const PISTON_V: &str = "piston.v";
    /// Input: chamber 1 pressure p1 (Pa).
    pub const CHAMBER1_P: &str = "chamber1.p";
    /// Input: chamber 2 pressure p2 (Pa).
    pub const CHAMBER2_P: &str = "chamber2.p";
    /// Argument of `step`: communication point t.
    pub const TIME: &str = "time";
    /// Argument of `step`: communication step size h.
    pub const STEP_SIZE: &str = "stepSize";
}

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

impl Scheme {
    /// The integer used by the FMU variable `scheme`, `None` outside 1..=3.
    pub fn from_int(i: i32) -> Option<Scheme> {
        match i {
            1 => Some(Scheme::Position),
            2 => Some(Scheme::PositionVelocity),
            3 => Some(Scheme::PositionVelocityPressure),
            _ => None,
        }
    }
}

impl TryFrom<i32> for Scheme {
    type Error = ParamError;
    fn try_from(i: i32) -> Result<Self, ParamError> {
        Scheme::from_int(i).ok_or_else(|| ParamError {
            name: names::SCHEME,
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

impl PositionSource {
    /// The integer used by the FMU variable `positionSource`, `None` outside 0..=1.
    pub fn from_int(i: i32) -> Option<PositionSource> {
        match i {
            0 => Some(PositionSource::Measured),
            1 => Some(PositionSource::IntegratedVelocity),
            _ => None,
        }
    }
}

impl TryFrom<i32> for PositionSource {
    type Error = ParamError;
    fn try_from(i: i32) -> Result<Self, ParamError> {
        PositionSource::from_int(i).ok_or_else(|| ParamError {
            name: names::POSITION_SOURCE,
            allowed: "values {0, 1}".to_string(),
            value: f64::from(i),
        })
    }
}

/// All tunable constants of the dual-mode controller, SI units.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ControllerParams {
    /// Mode-2 scheme.
    pub scheme: Scheme,
    /// Switching-curve constant K_sw, s^2/m: mode 1 ends when |x_d - x| <= K_sw v^2 while
    /// moving toward the target (eq 4.3; 0.15 in eq 4.4 and section 4.4; 0.16 for EXP8-21
    /// and 2.56 for the shortened mode 1 of EXP22-24 in Table 5.1, whose column header
    /// prints the unit as s^-1; section 4.3.1 gives m^-1 s^2).
    pub k_sw: f64,
    /// Velocity feedback time constant tau_c, s (schemes 2 and 3).
    pub tau_c: f64,
    /// Differential-pressure feedback gain K_p, m^3/N, i.e. metres per pascal of
    /// p1 - p2 (scheme 3).
    pub k_p: f64,
    /// Mode-1 sampling rate, Hz (200 Hz, section 5.2).
    pub mode1_rate: f64,
    /// Mode-2 sampling rate, Hz (1 kHz, section 5.2); also used while idle and holding.
    pub mode2_rate: f64,
    /// In-position band on |x_d - x|, m.
    pub x_tolerance: f64,
    /// In-position band on |v|, m/s.
    pub v_tolerance: f64,
    /// How long both bands must hold before `inPosition` is raised, s
    /// (0.1 s: the time a lock needs, section 4.2).
    pub hold_time: f64,
    /// `false` (thesis): mode 2 keeps regulating after arrival. `true`: once in position,
    /// go to mode 3 (both valves to supply) until the setpoint changes.
    pub hold_on_arrival: bool,
    /// Measured position or integrated velocity.
    pub position_source: PositionSource,
    /// A change of `target.x` by more than this (m) against the latched target starts a
    /// new move.
    pub target_tolerance: f64,
}

impl Default for ControllerParams {
    /// EXP12 of Table 5.1 (scheme 3, K_sw 0.16 s^2/m, tau_c 32 ms, K_p 92e-9 m^3/N),
    /// sampling as section 5.2, in-position 1 mm / 5 mm/s / 0.1 s, thesis behaviour after
    /// arrival, measured position, setpoint tolerance 1 um.
    ///
    /// The 1 um setpoint tolerance is far below anything the rig could resolve
    /// (LVDT quantisation 80 um, Table 3.1) and the 1 mm positioning band, yet far above
    /// the rounding noise of a double passed through a co-simulation master (~1e-17 m).
    fn default() -> Self {
        ControllerParams {
            scheme: Scheme::PositionVelocityPressure,
            k_sw: 0.16,
            tau_c: 32e-3,
            k_p: 92e-9,
            mode1_rate: 200.0,
            mode2_rate: 1000.0,
            x_tolerance: 1e-3,
            v_tolerance: 5e-3,
            hold_time: 0.1,
            hold_on_arrival: false,
            position_source: PositionSource::Measured,
            target_tolerance: 1e-6,
        }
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

    /// Refuses negative gains, non-positive or non-finite rates (or rates above
    /// [`MAX_RATE`]), non-positive tolerances, a negative hold time and anything
    /// non-finite. The enums are valid by construction; an out-of-range integer is refused
    /// by `Scheme::try_from` / `PositionSource::try_from`.
    pub fn validate(&self) -> Result<(), ParamError> {
        non_negative(names::K_SW, self.k_sw)?;
        non_negative(names::TAU_C, self.tau_c)?;
        non_negative(names::K_P, self.k_p)?;
        rate(names::MODE1_RATE, self.mode1_rate)?;
        rate(names::MODE2_RATE, self.mode2_rate)?;
        positive(names::X_TOLERANCE, self.x_tolerance)?;
        positive(names::V_TOLERANCE, self.v_tolerance)?;
        non_negative(names::HOLD_TIME, self.hold_time)?;
        positive(names::TARGET_TOLERANCE, self.target_tolerance)?;
        Ok(())
    }

    pub(crate) fn mode1_period(&self) -> f64 {
        1.0 / self.mode1_rate
    }

    pub(crate) fn mode2_period(&self) -> f64 {
        1.0 / self.mode2_rate
    }
}

fn non_negative(name: &'static str, value: f64) -> Result<(), ParamError> {
    check(name, value, Bound::Closed(0.0), Bound::Unbounded)
}

fn positive(name: &'static str, value: f64) -> Result<(), ParamError> {
    check(name, value, Bound::Open(0.0), Bound::Unbounded)
}

fn rate(name: &'static str, value: f64) -> Result<(), ParamError> {
    check(name, value, Bound::Open(0.0), Bound::Closed(MAX_RATE))
}
