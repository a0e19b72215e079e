//! Scheme 4's tuning: its parameters (the `scheme4.*` rows) and the constants of each
//! phase, in the order of a move. The defaults are used unchanged for every case of
//! `docs/precision.md`; what the planner assumes about the plant beyond them (the reduced
//! model, its integration step) is in [`super::model`], what it assumes about the valves
//! (delays, the command reaching them one sample later) in [`super::valves`].

use serde::{Deserialize, Serialize};

use super::model::ModelParams;

/// Tuning of scheme 4 (SI), built from the `scheme4.*` rows of
/// [`ControllerParams`](crate::controller::ControllerParams) (`ControllerParams::scheme4`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scheme4Params {
    /// The controller's model of the actuator.
    pub model: ModelParams,
    /// Valve dead times the plans account for, s (Table 4.2, section 4.3.1).
    pub first_delay: f64,
    pub switch_delay: f64,
    /// The move is done when the position estimate is this close to the target, m.
    pub tolerance: f64,
    /// While holding, corrections resume only beyond this error, m.
    pub release_band: f64,
    /// Beyond this error at rest a new transport starts instead of a correction, m.
    pub new_move_band: f64,
    /// The landing aims this far short of the target, m (the correction then moves toward
    /// the target instead of back).
    pub aim: f64,
    /// Identify mass and friction during transport and use them in the plans.
    pub identify_load: bool,
}

impl Default for Scheme4Params {
    /// The defaults of the `scheme4.*` parameters (declared in
    /// [`ControllerParams`](crate::controller::ControllerParams)).
    fn default() -> Self {
        crate::controller::ControllerParams::default().scheme4()
    }
}

// ---- tracking ([`super::tracking`])

/// Resolution of the position reading the sub-count estimate works within, m (Table 3.1).
pub const POSITION_RESOLUTION: f64 = 80e-6;

/// A supply pressure read at the first sample is taken only below this multiple of
/// `scheme4.model.p_supply` (and above the exhaust pressure).
pub const SUPPLY_READING_MAX: f64 = 4.0;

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
