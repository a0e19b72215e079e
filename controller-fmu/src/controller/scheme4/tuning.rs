//! Scheme 4's tuning: its parameters (the `scheme4.*` rows) and the constants of each
//! phase, in the order of a move. The defaults are used unchanged for every case of
//! `docs/precision.md`; what the planner assumes about the plant beyond them (the reduced
//! model, its integration step) is in [`super::model`], what it assumes about the valves
//! (delays) in [`super::valves`]; when a command reaches them it measures ([`super::latency`]).

use model_description::range::{FmtValue, ParamError};
use model_description::variables;
use serde::{Deserialize, Serialize};

use super::model::ModelParams;

variables! {
    /// Tuning of scheme 4 (SI): the `scheme4.*` parameters, embedded in
    /// [`ControllerParams`](crate::controller::ControllerParams) as its field `scheme4`.
    /// Unused by schemes 1-3.
    #[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
    pub struct Scheme4Params as parameters with names Scheme4ParamNames {
        /// m: the move is done when the position estimate is this close.
        pub tolerance: f64 = 30e-6 => "scheme4.tolerance" .quantity(Position).above(0.0).max(10.0),
            "Scheme 4: the move is done when the position estimate is this close to the target, in (0, 10] m (10 m: the longest stroke the plant model accepts)";
        /// m: hysteresis of the hold.
        pub release_band: f64 = 90e-6 => "scheme4.releaseBand" .quantity(Position).above(0.0).max(10.0),
            "Scheme 4: while holding, corrections resume only beyond this error, in (0, 10] m (>= scheme4.tolerance)";
        /// m.
        pub new_move_band: f64 = 3e-3 => "scheme4.newMoveBand" .quantity(Position).above(0.0).max(10.0),
            "Scheme 4: beyond this error at rest a new transport starts instead of a correction, in (0, 10] m (>= scheme4.releaseBand)";
        /// m: so that the correction moves toward the target instead of back.
        pub aim: f64 = 0.3e-3 => "scheme4.aim" .quantity(Position).range(0.0, 10.0),
            "Scheme 4: the landing aims this far short of the target, in [0, 10] m; a correction completes the move";
        pub identify_load: bool = true => "scheme4.identifyLoad",
            "Scheme 4: identify the moving mass and sliding friction during transport and plan with them";
        /// s (Table 4.2: solenoid dead time).
        pub first_delay: f64 = 0.030 => "scheme4.valve.firstDelay" .quantity(Time).range(0.0, 10.0),
            "Scheme 4: valve dead time of a command given in the closed mode, as its plans assume (Table 4.2: 30 ms)";
        /// s (section 4.3.1).
        pub switch_delay: f64 = 0.010 => "scheme4.valve.switchDelay" .quantity(Time).range(0.0, 10.0),
            "Scheme 4: valve dead time of every later command change, as its plans assume (section 4.3.1: 10 ms)";
        /// The controller's model of the actuator (defaults: the actuator of Table 4.2 as
        /// the PneumaticActuator FMU models it).
        pub model: ModelParams => group "scheme4.model.";
    }
}

impl Scheme4Params {
    /// The rules that span several `scheme4.*` parameters (each one's range is checked by
    /// the declaration): the bands nest (tolerance <= release band <= new-move band) and
    /// the model's supply is above its exhaust.
    pub fn validate(&self) -> Result<(), ParamError> {
        let names = &Scheme4Params::NAMES;
        let at_least = |name: &'static str, value: f64, lo: f64, what: &str| {
            if value >= lo {
                Ok(())
            } else {
                Err(ParamError { name, allowed: format!("range [{}, inf) ({what})", FmtValue(lo)), value })
            }
        };
        at_least(names.release_band, self.release_band, self.tolerance, "at least scheme4.tolerance")?;
        at_least(names.new_move_band, self.new_move_band, self.release_band, "at least scheme4.releaseBand")?;
        let m = &self.model;
        if m.supply_pressure <= m.exhaust_pressure {
            return Err(ParamError {
                name: ModelParams::NAMES.supply_pressure,
                allowed: format!("range ({}, 1e8] (above scheme4.model.p_exhaust)", FmtValue(m.exhaust_pressure)),
                value: m.supply_pressure,
            });
        }
        Ok(())
    }
}

// ---- tracking ([`super::tracking`])

/// Resolution of the position reading the sub-count estimate works within, m (Table 3.1).
pub const POSITION_RESOLUTION: f64 = 80e-6;

/// A supply pressure read at the first sample is taken only below this multiple of
/// `scheme4.model.p_supply` (and above the exhaust pressure).
pub const SUPPLY_READING_MAX: f64 = 4.0;

// ---- command latency ([`super::latency`])

/// Readings fitted by each line on either side of a pressure kink.
pub const LATENCY_FIT: usize = 3;
/// The lines are fitted outside this interval around the kink's expected time, s (the
/// largest error of the expected time at the first measurement: one communication step
/// of 2 ms, plus a margin); a kink found outside it is not taken.
pub const LATENCY_GUARD: f64 = 3e-3;
/// The refined lines are fitted outside this interval around the first estimate, s.
pub const LATENCY_REFINE: f64 = 1.2e-3;
/// Command changes taking effect closer together than this are not measured, s (the
/// guard and three readings at 2 ms on either side, and the guard again).
pub const LATENCY_ISOLATION: f64 = 12e-3;
/// Smallest change of a chamber's pressure rate taken as a kink, Pa/s.
pub const LATENCY_MIN_KINK: f64 = 2e5;
/// Largest latency the estimate takes, either way, s.
pub const LATENCY_MAX: f64 = 5e-3;

// ---- identification ([`super::ident`])

/// An identified mass is used only between these multiples of `scheme4.model.m`
/// (exclusive): outside, the fit is taken for noise.
pub const IDENTIFIED_MASS: (f64, f64) = (0.3, 3.0);

/// An identified Coulomb friction is used only in this range, N (upper bound exclusive).
pub const IDENTIFIED_COULOMB: (f64, f64) = (0.0, 1e4);

/// Least-squares pairs the identification needs before its estimate is used.
pub const IDENTIFICATION_PAIRS: u32 = 60;

// ---- landing ([`super::landing`])

/// The first two of the landing families never feed the larger chamber.
pub const PREFERRED_LANDINGS: usize = 2;

/// How far short of the aim the strongest clean landing may still be for the search of
/// an earlier brake, m.
pub const EARLY_BRAKE_GATE: f64 = 3e-3;

/// A predicted landing is clean if the piston stays put this long after the last command
/// took effect, s.
pub const SETTLE_WINDOW: f64 = 0.03;

/// ...and stops no later than this after the vent, s.
pub const MAX_COAST: f64 = 0.04;

// ---- corrections ([`super::corrections`])

/// Corrections per move before scheme 4 settles for the error it has: a friction it
/// cannot predict well enough (stick-slip of a heavy brake) would otherwise keep the
/// valves busy for ever.
pub const MAX_CORRECTIONS: u32 = 12;

/// Corrections in a row that did not reduce the error, after which scheme 4 holds.
pub const MAX_FUTILE: u32 = 3;

// ---- vent balancer ([`super::balancer`])

/// Still sliding after a vent, a balancing pulse fires when the accrued flow asymmetry
/// reaches `MOVING_FIRE` of the holding band and is sized to take it to `MOVING_AIM` of the
/// band on the other side (less than at rest: while the piston slides the imbalance is a
/// force on it, and wider swings move the landing; 0.7 each way settled P4 12 ms later).
pub const MOVING_FIRE: f64 = 0.7;
pub const MOVING_AIM: f64 = 0.5;
/// Longest balancing pulse while sliding, samples.
pub const MOVING_MAX_PULSE: usize = 10;

/// At rest, a balancing pulse fires when the predicted pressure difference reaches this
/// fraction of the holding band, and is as long as keeps it within `REST_AIM` of the band
/// on the other side.
pub const REST_FIRE: f64 = 0.85;
pub const REST_AIM: f64 = 0.85;

/// Longest balancing pulse at rest, samples.
pub const REST_MAX_PULSE: usize = 40;

/// A free vent stands alone if it keeps the pressure difference within this fraction of
/// the holding band.
pub const FREE_VENT_MARGIN: f64 = 0.95;

/// The end game of the rest balancer starts when both chambers are within this many
/// holding bands of the exhaust pressure.
pub const ENDGAME_BANDS: f64 = 3.0;

/// ...and as long as the last valve change is no older than this, s.
pub const END_GAME_WINDOW: f64 = 0.1;

/// A last pulse must leave a free vent within this fraction of the holding band (a
/// margin for the model's error near the exhaust pressure).
pub const TERMINAL_MARGIN: f64 = 0.85;
