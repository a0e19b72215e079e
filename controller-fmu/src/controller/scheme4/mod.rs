//! Scheme 4: precision positioning with predicted valve plans (beyond the thesis).
//!
//! The thesis controller (schemes 1-3) keeps switching in mode 2 for ever; scheme 4 plans
//! each phase of a move with its own model of the actuator ([`model`]), its own account of
//! the solenoid delays ([`valves`]) and the load it identifies on the way ([`ident`]), and
//! ends the move with the valves still.
//!
//! 1. **Transport** (mode 1): full thrust toward the target, sampled at `mode2.rate`. At
//!    every sample near the end it predicts landing manoeuvres started now: a brake (both
//!    valves to exhaust, or reverse thrust), a counter stage (counter-thrust, or the vent
//!    itself) until the pressure difference is back at zero, then both chambers to
//!    exhaust. Manoeuvres that never feed the chamber that is the larger at the target come
//!    first: that chamber's exhaust sets when the vented hold can stand alone, so it
//!    starts draining at the brake. The first sample at which such a landing no longer
//!    stops short of the target by more than `scheme4.aim` starts the brake (the braking
//!    law comes from the model's own deceleration, not from a parabola); where the larger
//!    chamber drives the move, the earliest clean landing near the aim point.
//! 2. **Landing** (mode 4): during the brake it starts the counter stage at the sample
//!    whose predicted clean stop is nearest the aim point, and during the counter stage it
//!    vents at the sample where the predicted pressure difference crosses zero.
//! 3. **Correction** (mode 5): at rest outside `scheme4.tolerance`, a pulse pair (thrust
//!    toward the target for d1 samples, counter-thrust for d2, or with the larger chamber
//!    kept at exhaust) chosen from a grid by the landing it predicts: a pulse sized from
//!    the remaining error.
//! 4. **Settling and holding** (modes 2 and 3): both chambers to exhaust. A 3/2 valve pair
//!    has no sealed state; vented, the smaller chamber empties faster and the pressure
//!    difference would push the piston off target long before both reach the exhaust
//!    pressure (the air spring of the issue, tau_s ~ 0.35 s). The vent balancer predicts
//!    the pressure difference at the effect time of a command and gives the faster-draining
//!    chamber supply pulses that swing it across most of the band static friction holds
//!    ([`MOVING_AIM`], [`REST_AIM`]), so the drift takes as long as it can to bring it
//!    back: the number of pulses is the air the small chamber must be given divided by
//!    what one swing holds. Near the exhaust pressure it looks at every sample for a last
//!    pulse after which the free vent stays inside the band, and then the valves stay
//!    still. A piston pushed outside `scheme4.releaseBand` gets corrections again
//!    (hysteresis), outside `scheme4.newMoveBand` a new transport.

pub mod ident;
pub mod model;
pub mod plan;
pub mod valves;

use serde::{Deserialize, Serialize};

use self::ident::LoadIdentifier;
use self::model::{thrust, ActuatorModel, ModelParams, ModelState, Schedule, Valves, VENT};
use self::plan::{Landing, Plan, Predictor};
use self::valves::ValveTimeline;
use crate::controller::ControllerParams;
use model_description::range::FmtValue;

/// Resolution of the position reading the sub-count estimate works within, m (Table 3.1).
pub const POSITION_RESOLUTION: f64 = 80e-6;

/// Corrections per move before scheme 4 settles for the error it has: a friction it
/// cannot predict well enough (stick-slip of a heavy brake) would otherwise keep the
/// valves busy for ever.
pub const MAX_CORRECTIONS: u32 = 12;

/// Corrections in a row that did not reduce the error, after which scheme 4 holds.
pub const MAX_FUTILE: u32 = 3;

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

/// The first two of [`Scheme4::landing_families`] never feed the larger chamber.
const PREFERRED_LANDINGS: usize = 2;

/// How far short of the aim the strongest clean landing may still be for the search of
/// an earlier brake, m.
const EARLY_BRAKE_GATE: f64 = 3e-3;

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

/// Longest balancing pulse at rest, samples.
pub const REST_MAX_PULSE: usize = 40;

/// An identified mass is used only between these multiples of `scheme4.model.m`
/// (exclusive): outside, the fit is taken for noise.
pub const IDENTIFIED_MASS: (f64, f64) = (0.3, 3.0);

/// An identified Coulomb friction is used only in this range, N (upper bound exclusive).
pub const IDENTIFIED_COULOMB: (f64, f64) = (0.0, 1e4);

/// A supply pressure read at the first sample is taken only below this multiple of
/// `scheme4.model.p_supply` (and above the exhaust pressure).
pub const SUPPLY_READING_MAX: f64 = 4.0;

/// Tuning of scheme 4 (SI), built from the `scheme4.*` rows of
/// [`ControllerParams`](crate::controller::ControllerParams) (`ControllerParams::scheme4`).
/// The defaults are used unchanged for every case of `docs/precision.md`.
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

/// A planned correction.
#[derive(Clone, Copy, Debug)]
struct Correction {
    /// Distance of the predicted landing from the target, m.
    cost: f64,
    plan: Plan,
    /// Predicted landing, m.
    landing: f64,
    /// When the prediction starts the balanced vent (the balancer's start), s.
    neutral: f64,
}

/// Phase of a scheme-4 move, reported as the controller's `mode` output.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Phase {
    /// Full thrust toward the target (mode 1).
    Transport = 1,
    /// Vented, balancing, not yet within the tolerance (mode 2).
    Settling = 2,
    /// Within the tolerance, vented; valves still once balanced (mode 3).
    Holding = 3,
    /// Brake and counter-thrust of the landing (mode 4).
    Landing = 4,
    /// A correction pulse pair in progress (mode 5).
    Correcting = 5,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
enum Stage {
    Brake,
    Counter,
}

/// What one sample decided.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Decision {
    pub valves: Valves,
    pub phase: Phase,
    /// Position error of the estimate, x_d - x, m.
    pub error: f64,
}

/// Scheme-4 state (all plain data: cloned or serialized with the controller).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Scheme4 {
    params: Scheme4Params,
    model: ActuatorModel,
    valves: ValveTimeline,
    phase: Phase,
    stage: Stage,
    /// Direction of the current move (+1 / -1).
    dir: f64,
    brake_state: Valves,
    /// The counter stage of the landing (counter-thrust, or the vent).
    counter_state: Valves,
    /// Commands still to send (a correction or a balancing pulse).
    plan: Plan,
    plan_is_balance: bool,
    commanded: Valves,
    started: bool,
    /// Position estimate inside the quantisation interval of the reading.
    x_est: f64,
    v_prev: f64,
    t_prev: f64,
    reversed: bool,
    last_vsign: f64,
    supply0: f64,
    t_supply0: f64,
    rest_samples: u32,
    /// No correction before this time (its effect must be seen first).
    correction_lock: f64,
    /// Balancing: flows counted from this time; accrued asymmetry (Pa).
    balance_from: f64,
    debt: f64,
    balance_pulse_until: f64,
    ident: LoadIdentifier,
    /// During the brake a clean landing was predicted at least once.
    clean_window_seen: bool,
    /// The piston has been at rest since the last vent began.
    landed: bool,
    /// Consecutive correction searches without a clean landing.
    failed_plans: u32,
    /// The last readings were implausible (the next plausible sample starts a new move).
    implausible: bool,
    /// The last correction: (estimate before it, predicted landing).
    correction: Option<(f64, f64)>,
    /// Corrections in this move, and how many in a row did not reduce the error.
    corrections: u32,
    futile: u32,
    /// Where the clean landing windows were at the last sample (search hints).
    brake_hints: [Option<usize>; 4],
    counter_hint: Option<usize>,
}

impl Scheme4 {
    pub fn new(params: Scheme4Params) -> Self {
        Scheme4 {
            model: ActuatorModel::new(params.model),
            valves: ValveTimeline::new(params.first_delay, params.switch_delay),
            phase: Phase::Transport,
            stage: Stage::Brake,
            dir: 1.0,
            brake_state: VENT,
            counter_state: VENT,
            plan: Plan::new(),
            plan_is_balance: false,
            commanded: (false, false),
            started: false,
            x_est: 0.0,
            v_prev: 0.0,
            t_prev: 0.0,
            reversed: false,
            last_vsign: 0.0,
            supply0: params.model.supply_pressure,
            t_supply0: 0.0,
            rest_samples: 0,
            correction_lock: f64::NEG_INFINITY,
            balance_from: f64::INFINITY,
            debt: 0.0,
            balance_pulse_until: f64::NEG_INFINITY,
            ident: LoadIdentifier::default(),
            clean_window_seen: false,
            landed: false,
            failed_plans: 0,
            implausible: false,
            brake_hints: [None; 4],
            counter_hint: None,
            correction: None,
            corrections: 0,
            futile: 0,
            params,
        }
    }

    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// Checks a planner restored from an FMU state (untrusted bytes) against what
    /// [`Scheme4::new`] and [`Scheme4::sample`] can leave at `time` with `params` (the
    /// controller's scheme4.* parameters), the controller's `mode` and sample `period`: the
    /// same parameters; an actuator model whose parameters are the nominal ones but for what
    /// load identification and break-away learning refine, and whose derived constants are
    /// those of its parameters; the valve account, plan and identifier within their
    /// capacities with finite, ordered times; the phase the controller reports; signs that
    /// are signs; every number finite but the infinite "never" and "not yet" marks. The
    /// error names the field and what it may be.
    pub fn check_restored(&self, params: &Scheme4Params, mode: i32, period: f64, time: f64) -> Result<(), String> {
        if self.params != *params {
            return Err(
                "its copy of the scheme4.* parameters differs from the controller's (it must equal them)".into()
            );
        }
        self.check_restored_model()?;
        self.valves.check_restored(params.first_delay, params.switch_delay, period, time)?;
        self.plan.check_restored()?;
        self.ident.check_restored()?;
        if self.started && self.phase as i32 != mode {
            return Err(format!(
                "its phase {:?} (mode {}) is not the controller's mode {mode}",
                self.phase, self.phase as i32
            ));
        }
        if self.dir != 1.0 && self.dir != -1.0 {
            return Err(format!("its move direction {} is not one of the allowed -1, +1", self.dir));
        }
        if ![-1.0, 0.0, 1.0].contains(&self.last_vsign) {
            return Err(format!("its last velocity sign {} is not one of the allowed -1, 0, +1", self.last_vsign));
        }
        for (what, x) in [
            ("position estimate", self.x_est),
            ("last sampled velocity", self.v_prev),
            ("last sample instant", self.t_prev),
            ("supply estimate's instant", self.t_supply0),
            ("vent flow asymmetry", self.debt),
        ] {
            if !x.is_finite() {
                return Err(format!("its {what} {x} is not a finite number"));
            }
        }
        for (what, x) in [
            ("correction lock", self.correction_lock),
            ("balancing start", self.balance_from),
            ("balancing pulse end", self.balance_pulse_until),
        ] {
            if x.is_nan() {
                return Err(format!("its {what} is NaN, not a time (or an infinite never / not yet)"));
            }
        }
        if let Some((from, landing)) = self.correction {
            if !(from.is_finite() && landing.is_finite()) {
                return Err(format!(
                    "its last correction ({from} m, predicted {landing} m) holds a number that is not finite"
                ));
            }
        }
        // (before the first sample both are 0, whatever the start time)
        for (what, t) in [("last sample instant", self.t_prev), ("supply estimate's instant", self.t_supply0)] {
            if self.started && t > time {
                return Err(format!("its {what} {t} s is after the time {time} s (allowed: up to it)"));
            }
        }
        // The supply the first sample read (closed mode), or the parameter.
        let m = &params.model;
        let (lo, hi) = (m.exhaust_pressure, SUPPLY_READING_MAX * m.supply_pressure);
        if self.supply0 != m.supply_pressure && !(self.supply0 > lo && self.supply0 < hi) {
            return Err(format!(
                "its supply estimate {} Pa is outside the allowed range ({lo}, {hi}) Pa (above scheme4.model.p_exhaust, below {SUPPLY_READING_MAX} scheme4.model.p_supply), and is not scheme4.model.p_supply",
                FmtValue(self.supply0)
            ));
        }
        Ok(())
    }

    /// The actuator model of a restored planner: identification replaces the mass and the
    /// Coulomb friction by an estimate it accepts only within [`IDENTIFIED_MASS`] and
    /// [`IDENTIFIED_COULOMB`] (and the static friction with it), break-away learning raises
    /// the static friction and lowers it never below [`Scheme4::base_static`]; nothing
    /// else changes, and the derived constants are those of the parameters.
    fn check_restored_model(&self) -> Result<(), String> {
        let names = &ControllerParams::NAMES;
        let (p, nominal) = (&self.model.p, &self.params.model);
        let (lo, hi) = (IDENTIFIED_MASS.0 * nominal.mass, IDENTIFIED_MASS.1 * nominal.mass);
        if p.mass != nominal.mass && !(p.mass > lo && p.mass < hi) {
            return Err(format!(
                "its model's identified {} = {} kg is outside the allowed range ({}, {}) kg ({} to {} times the parameter)",
                names.s4_mass,
                FmtValue(p.mass),
                FmtValue(lo),
                FmtValue(hi),
                IDENTIFIED_MASS.0,
                IDENTIFIED_MASS.1
            ));
        }
        let (lo, hi) = IDENTIFIED_COULOMB;
        if p.coulomb != nominal.coulomb && !(p.coulomb >= lo && p.coulomb < hi) {
            return Err(format!(
                "its model's identified {} = {} N is outside the allowed range [{lo}, {}) N",
                names.s4_coulomb,
                FmtValue(p.coulomb),
                FmtValue(hi)
            ));
        }
        let floor = self.base_static(p);
        if !(p.static_friction.is_finite() && p.static_friction >= floor) {
            return Err(format!(
                "its model's learnt {} = {} N is outside the allowed range [{}, inf) N (its {} plus the parameters' {} - {})",
                names.s4_static_friction,
                FmtValue(p.static_friction),
                FmtValue(floor),
                names.s4_coulomb,
                names.s4_static_friction,
                names.s4_coulomb
            ));
        }
        let refined = ModelParams { mass: p.mass, coulomb: p.coulomb, static_friction: p.static_friction, ..*nominal };
        if *p != refined {
            return Err(format!(
                "its model's parameters other than {}, {} and {} differ from the scheme4.model.* parameters (allowed: equal to them)",
                names.s4_mass, names.s4_coulomb, names.s4_static_friction
            ));
        }
        if self.model != ActuatorModel::new(*p) {
            return Err("its model's derived constants are not those of its parameters (allowed: exactly those)".into());
        }
        Ok(())
    }

    /// The controller's position estimate (sub-count), m.
    pub fn position(&self) -> f64 {
        self.x_est
    }

    fn supply_at(&self, t: f64) -> f64 {
        (self.supply0 - self.params.model.supply_rate * (t - self.t_supply0)).max(self.params.model.exhaust_pressure)
    }

    fn predictor(&self, t: f64, period: f64) -> Predictor<'_> {
        Predictor {
            model: &self.model,
            valves: &self.valves,
            period,
            supply: self.supply_at(t),
            settle_window: 0.03,
            max_coast: 0.04,
        }
    }

    fn state(&self, v: f64, p1: f64, p2: f64) -> ModelState {
        let mut s =
            ModelState { x: self.x_est, v, p1, p2, stuck: false, reversed: self.reversed, last_dir: self.last_vsign };
        s.stuck = v == 0.0 && self.model.holds(&s);
        s
    }

    /// Start a move toward `target` from the present estimate.
    fn start_move(&mut self, target: f64) {
        self.dir = if target >= self.x_est { 1.0 } else { -1.0 };
        self.phase = Phase::Transport;
        self.plan = Plan::new();
        self.balance_from = f64::INFINITY;
        self.ident.reset();
        self.brake_hints = [None; 4];
        self.corrections = 0;
        self.futile = 0;
        self.correction = None;
    }

    /// One sample at `t` (period `period`) with the readings `x, v, p1, p2` and the target.
    /// `new_move`: the target changed (or this is the first sample).
    #[allow(clippy::too_many_arguments)]
    pub fn sample(
        &mut self,
        t: f64,
        period: f64,
        target: f64,
        x: f64,
        v: f64,
        p1: f64,
        p2: f64,
        new_move: bool,
    ) -> Decision {
        self.track(t, x, v, p1, p2);
        if !self.plausible(x, v, p1, p2) {
            // Readings no actuator of this model can produce: no prediction is meaningful.
            // Vent (no force on the piston) and start afresh once they make sense again.
            self.implausible = true;
            self.phase = Phase::Settling;
            self.plan = Plan::new();
            self.balance_from = f64::INFINITY;
            self.commanded = VENT;
            return Decision { valves: VENT, phase: self.phase, error: target - self.x_est };
        }
        let new_move = new_move || std::mem::take(&mut self.implausible);
        if new_move {
            // A target within the new-move band is reached by corrections, not a transport.
            let near = (target - self.x_est).abs() <= self.params.new_move_band;
            self.start_move(target);
            if near {
                self.enter_settling(t, period);
            }
        }
        self.valves.fold(t);
        let s0 = self.state(v, p1, p2);
        let mut want = self.commanded;
        match self.phase {
            Phase::Transport => {
                want = thrust(self.dir);
                self.identify(v, p1, p2, period);
                if let Some((b, c)) = self.brake_now(t, period, target, s0) {
                    self.phase = Phase::Landing;
                    // a manoeuvre without a counter stage waits for the neutral at once
                    self.stage = if b == c { Stage::Counter } else { Stage::Brake };
                    self.clean_window_seen = false;
                    // the brake search's window is the counter search's, shifted by the brake
                    self.counter_hint = None;
                    self.brake_state = b;
                    self.counter_state = c;
                    want = b;
                }
            }
            Phase::Landing => match self.stage {
                Stage::Brake => {
                    want = self.brake_state;
                    if self.counter_now(t, period, target, s0) {
                        self.stage = Stage::Counter;
                        want = self.counter_state;
                    }
                }
                Stage::Counter => {
                    want = self.counter_state;
                    if self.neutral_now(t, period, s0) {
                        want = VENT;
                        self.enter_settling(t, period);
                    }
                }
            },
            Phase::Settling | Phase::Holding | Phase::Correcting => {}
        }
        if matches!(self.phase, Phase::Settling | Phase::Holding | Phase::Correcting) {
            want = self.settle(t, period, target, s0);
        }
        self.commanded = want;
        Decision { valves: want, phase: self.phase, error: target - self.x_est }
    }

    /// The valves receive the last decided state at `t` (the end of the communication
    /// step: where a master passes the output on). Only what reaches the valves enters the
    /// account of commands in flight.
    pub fn commit(&mut self, t: f64) {
        if self.valves.commanded() != self.commanded {
            self.valves.command(t, self.commanded);
        }
    }

    /// Readings within what the model can describe: pressures from 0 to four times the
    /// supply, speeds up to 10 m/s, positions within a stroke of the cylinder.
    fn plausible(&self, x: f64, v: f64, p1: f64, p2: f64) -> bool {
        let p_max = 4.0 * self.params.model.supply_pressure;
        let l = self.params.model.stroke;
        (0.0..=p_max).contains(&p1) && (0.0..=p_max).contains(&p2) && v.abs() <= 10.0 && x >= -l && x <= 2.0 * l
    }

    /// Position estimate, velocity sign history, supply estimate, rest detection.
    fn track(&mut self, t: f64, x: f64, v: f64, p1: f64, p2: f64) {
        let q = POSITION_RESOLUTION;
        if !self.started {
            self.started = true;
            self.x_est = x;
            // Closed mode at the start: both chambers read the supply pressure.
            let p = p1.max(p2);
            let m = &self.params.model;
            if (p1 - p2).abs() < 0.1e5
                && v == 0.0
                && p > m.exhaust_pressure
                && p < SUPPLY_READING_MAX * m.supply_pressure
            {
                self.supply0 = p1.max(p2);
            }
            self.t_supply0 = t;
        } else {
            self.x_est += 0.5 * (self.v_prev + v) * (t - self.t_prev);
        }
        // The true position lies within half a count of the reading.
        self.x_est = self.x_est.clamp(x - 0.5 * q, x + 0.5 * q);
        self.v_prev = v;
        self.t_prev = t;
        if v != 0.0 {
            let sg = v.signum();
            if self.last_vsign != 0.0 && sg != self.last_vsign {
                self.reversed = true;
            }
            self.last_vsign = sg;
            self.rest_samples = 0;
        } else {
            self.rest_samples = self.rest_samples.saturating_add(1);
        }
    }

    fn identify(&mut self, v: f64, p1: f64, p2: f64, period: f64) {
        if !self.params.identify_load {
            return;
        }
        let dp = p1 - p2;
        let m = &self.params.model;
        let drive = self.dir * (m.area * dp) - m.pressure_friction * dp.abs();
        if v * self.dir > 0.02 {
            self.ident.add(v * self.dir, drive, period);
            if let Some(e) = self.ident.estimate(60) {
                let nominal = &self.params.model;
                let mass_ok = e.mass > IDENTIFIED_MASS.0 * nominal.mass && e.mass < IDENTIFIED_MASS.1 * nominal.mass;
                if mass_ok && e.coulomb >= IDENTIFIED_COULOMB.0 && e.coulomb < IDENTIFIED_COULOMB.1 {
                    let mut p = *nominal;
                    p.mass = e.mass;
                    p.static_friction = nominal.static_friction - nominal.coulomb + e.coulomb;
                    p.coulomb = e.coulomb;
                    self.model = ActuatorModel::new(p);
                }
            }
        } else {
            self.ident.break_sequence();
        }
    }

    /// The landing manoeuvres (brake state, counter state) in order of preference. First
    /// those that never connect the larger chamber at the target to the supply: it is the
    /// one whose exhaust sets how soon a vented hold can stand alone, so it should start
    /// draining at the brake and not be refilled. If it drives the move, braking vents it
    /// (both to exhaust, or reverse thrust) and the counter is the vent itself (the
    /// smaller chamber, compressed by the brake, drains faster and takes the pressure
    /// difference back through zero); if it is the braking side, the brake is the vent and
    /// the counter-thrust feeds the smaller one.
    fn landing_families(&self, target: f64) -> [(Valves, Valves); 4] {
        let dir = self.dir;
        let (fwd, rev) = (thrust(dir), thrust(-dir));
        if self.large_drives(target) {
            [(rev, VENT), (VENT, VENT), (VENT, fwd), (rev, fwd)]
        } else {
            [(VENT, fwd), (VENT, VENT), (rev, fwd), (rev, VENT)]
        }
    }

    /// Does the chamber that is the larger at `target` drive the move?
    fn large_drives(&self, target: f64) -> bool {
        let vol = self.model.volumes(target);
        (self.dir > 0.0) == (vol[0] > vol[1])
    }

    /// Transport: brake now? Returns the landing manoeuvre (brake state, counter state)
    /// if so.
    fn brake_now(&mut self, t: f64, period: f64, target: f64, s0: ModelState) -> Option<(Valves, Valves)> {
        let dir = self.dir;
        let rem = (target - self.x_est) * dir;
        let v = s0.v;
        // Far from the target no landing can be close: skip the predictions (a bound well
        // above any stopping distance of this actuator: eq 4.4's 0.15 s^2/m, its delay).
        if rem > 0.4 * v * v + 0.04 * v.abs() + 3e-3 {
            return None;
        }
        let pred = self.predictor(t, period);
        let mut hints = self.brake_hints;
        let mut chosen = None;
        // a preferred manoeuvre with a clean landing still short: wait for it
        let mut preferred_coming = false;
        for (i, (b, c)) in self.landing_families(target).into_iter().enumerate() {
            if i >= PREFERRED_LANDINGS && preferred_coming {
                hints[i] = None;
                continue;
            }
            let found = if b == c {
                // no counter stage: the vent from now on, the neutral when dp crosses zero
                let l = pred.land(t, s0, &Plan::new().with(t, b), Some(dir), 0.3);
                l.valid.then_some((0, l))
            } else {
                let make = |k: usize| Plan::new().with(t, b).with(t + k as f64 * period, c);
                latest_clean_landing(&pred, t, s0, make, (2, 120), dir, hints[i])
            };
            hints[i] = found.map(|(k, _)| k);
            // When the larger chamber drives the move its vent starts at the brake and
            // sets when the hold can stand alone: brake at the first sample with a clean
            // landing near the aim point (the weakest clean braking), not the last.
            let early = if i < PREFERRED_LANDINGS && b != c && self.large_drives(target) {
                found.filter(|(_, l)| (target - l.x) * dir <= self.params.aim + EARLY_BRAKE_GATE).and_then(|_| {
                    let make = |k: usize| Plan::new().with(t, b).with(t + k as f64 * period, c);
                    let aim_x = target - self.params.aim * dir;
                    nearest_clean_landing(&pred, t, s0, make, (2, 120), (aim_x, self.params.aim), dir)
                        .filter(|(_, l)| (l.x - aim_x).abs() <= self.params.aim)
                })
            } else {
                None
            };
            if early.is_some() {
                chosen = Some((b, c));
                break;
            }
            if let Some((_, l)) = found {
                if (target - l.x) * dir <= self.params.aim {
                    chosen = Some((b, c));
                    break;
                }
                preferred_coming |= i < PREFERRED_LANDINGS;
            }
        }
        self.brake_hints = hints;
        if chosen.is_some() {
            return chosen;
        }
        // Passed the target without a plan: brake hard.
        (rem < 0.5e-3).then_some((thrust(-dir), thrust(dir)))
    }

    /// Landing, brake stage: counter now if now is the sample whose clean landing is
    /// nearest the aim point (`scheme4.aim` short of the target), or if the clean window
    /// has passed.
    fn counter_now(&mut self, t: f64, period: f64, target: f64, s0: ModelState) -> bool {
        let (dir, counter) = (self.dir, self.counter_state);
        let aim_x = target - self.params.aim * dir;
        let nearest = {
            let pred = self.predictor(t, period);
            let make = |k: usize| Plan::new().with(t + k as f64 * period, counter);
            nearest_clean_landing(&pred, t, s0, make, (0, 80), (aim_x, self.params.aim), dir)
        };
        self.counter_hint = nearest.map(|(k, _)| k);
        match nearest {
            Some((k, _)) => {
                self.clean_window_seen = true;
                k == 0
            }
            None => s0.v * dir <= 0.0 || self.clean_window_seen,
        }
    }

    /// Landing, counter stage: vent now if the pressure difference at the effect time
    /// crosses zero toward the move direction.
    fn neutral_now(&self, t: f64, period: f64, s0: ModelState) -> bool {
        if t + 1e-9 < self.valves.last_change() {
            return false;
        }
        let pred = self.predictor(t, period);
        let sched = self.valves.schedule(t);
        let (dp0, dp1) = pred.dp_at_effect(t, s0, &sched);
        let d = self.dir;
        ((dp1 - dp0) * d > 0.0 && (dp0 + 0.5 * (dp1 - dp0)) * d >= 0.0) || t > self.valves.last_change() + 0.1
    }

    fn enter_settling(&mut self, t: f64, period: f64) {
        self.phase = Phase::Settling;
        self.landed = false;
        self.balance_from = t + period + self.params.switch_delay;
        self.debt = 0.0;
    }

    /// Settling, holding and corrections: returns the valve state to command.
    fn settle(&mut self, t: f64, period: f64, target: f64, s0: ModelState) -> Valves {
        let (p1, p2) = (s0.p1, s0.p2);
        self.accrue_debt(t, period, p1, p2);
        // A plan in progress (correction or balancing pulse)
        if let Some(due) = self.plan.take_due(t) {
            if self.plan.is_empty() {
                if self.plan_is_balance {
                    self.plan_is_balance = false;
                } else {
                    self.correction_lock = t + period + self.params.switch_delay;
                    self.phase = Phase::Settling;
                }
            }
            return due;
        }
        if !self.plan.is_empty() {
            return self.commanded;
        }
        let err = target - self.x_est;
        let at_rest = self.rest_samples >= 3;
        if at_rest && t >= self.correction_lock {
            if let Some((x_from, x_predicted)) = self.correction.take() {
                self.learn_breakaway(x_from, x_predicted);
                // A correction that did not reduce the error is futile; a few in a row
                // mean the friction's stick-slip is coarser than the remaining error.
                if (target - self.x_est).abs() >= (target - x_from).abs() {
                    self.futile = self.futile.saturating_add(1);
                } else {
                    self.futile = 0;
                }
            }
        }
        if self.rest_samples >= 1 {
            self.landed = true;
        }
        if at_rest && t >= self.correction_lock {
            let band = if self.phase == Phase::Holding { self.params.release_band } else { self.params.tolerance };
            if err.abs() > self.params.new_move_band {
                self.start_move(target);
                return thrust(self.dir);
            } else if err.abs() > band && self.corrections < MAX_CORRECTIONS && self.futile < MAX_FUTILE {
                if let Some(c) =
                    self.plan_correction(t, period, target, s0).filter(|c| (c.landing - target).abs() < 0.5 * err.abs())
                {
                    self.failed_plans = 0;
                    self.correction = Some((self.x_est, c.landing));
                    self.corrections = self.corrections.saturating_add(1);
                    self.plan = c.plan;
                    self.plan_is_balance = false;
                    self.phase = Phase::Correcting;
                    let plan_end = c.plan.last_time().unwrap_or(t) + period + self.params.switch_delay;
                    self.balance_from = if c.neutral.is_finite() { c.neutral.max(plan_end) } else { plan_end };
                    self.debt = 0.0;
                    self.landed = false;
                    return self.plan.take_due(t).unwrap_or(VENT);
                }
                // Nothing predicted to land cleanly: try again later, less often each time.
                self.failed_plans = self.failed_plans.saturating_add(1);
                self.correction_lock = t + (5u32 << self.failed_plans.min(5)) as f64 * period;
            } else if self.phase == Phase::Settling {
                self.phase = Phase::Holding;
            }
        }
        if let Some(plan) = self.plan_balance(t, period, s0, self.landed, p1, p2) {
            self.plan = plan;
            self.plan_is_balance = true;
            self.balance_pulse_until = plan.last_time().unwrap_or(t) + period + self.params.switch_delay;
            return self.plan.take_due(t).unwrap_or(VENT);
        }
        VENT
    }

    /// Asymmetry of the vent flows accrued over the last sample (Pa): what the balancer
    /// must give back for the vent to act like the balanced one the landings assumed.
    fn accrue_debt(&mut self, t: f64, period: f64, p1: f64, p2: f64) {
        let t0 = t - period;
        if t0 < self.balance_from - 1e-9 {
            return;
        }
        let eff = self.valves.at(t0);
        if eff == VENT || t0 < self.balance_pulse_until {
            let r = self.model.flow_rates(self.x_est, p1, p2, eff, self.supply_at(t0));
            self.debt += (r[0] - r[1]) * period;
        }
    }

    /// A supply pulse on the faster-draining chamber if the predicted imbalance at the
    /// effect time of a command now reaches the threshold. Until the piston has come to
    /// rest after the last vent the imbalance is the accrued flow asymmetry (the landing
    /// was planned with a balanced vent and its air spring); from then on it is the
    /// measured pressure difference carried forward by the model ([`Self::rest_pulse`]).
    fn plan_balance(&self, t: f64, period: f64, s0: ModelState, anchored: bool, p1: f64, p2: f64) -> Option<Plan> {
        if self.commanded != VENT || t < self.balance_from - self.params.switch_delay - period - 1e-9 {
            return None;
        }
        if anchored {
            return self.rest_pulse(t, period, s0);
        }
        let te = t + period + self.params.switch_delay;
        let supply = self.supply_at(t);
        // Moving: the accrued flow asymmetry carried to the effect time.
        let imbalance = {
            let sched = self.valves.schedule(t);
            let mut d = self.debt;
            let mut tt = t;
            while tt < te - 1e-9 {
                let st = sched.at(tt);
                if tt >= self.balance_from - 1e-9 && (st == VENT || tt < self.balance_pulse_until) {
                    let r = self.model.flow_rates(self.x_est, p1, p2, st, supply);
                    d += (r[0] - r[1]) * period;
                }
                tt += period;
            }
            d
        };
        let e = self.model.flow_rates(self.x_est, p1, p2, VENT, supply);
        let drift = (e[0] - e[1]) * period;
        let next = imbalance + drift;
        let (pulse, gain) = if next < 0.0 {
            ((false, true), (self.model.flow_rates(self.x_est, p1, p2, (false, true), supply)[0] - e[0]) * period)
        } else {
            ((true, false), (self.model.flow_rates(self.x_est, p1, p2, (true, false), supply)[1] - e[1]) * period)
        };
        if gain.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return None;
        }
        // Fire at MOVING_FIRE of the holding band (or at 0.6 of a pulse where one pulse is
        // more than that), and give as long a pulse as takes the imbalance, still drifting
        // back meanwhile, to MOVING_AIM of the band on the other side: few, long pulses.
        let band = self.model.holding_band();
        let threshold = (MOVING_FIRE * band).max(0.6 * gain);
        if next.abs() < threshold {
            return None;
        }
        let net = gain - drift.abs();
        if net <= 0.0 {
            return None;
        }
        let d = (((next.abs() + MOVING_AIM * band) / net).round() as usize).clamp(1, MOVING_MAX_PULSE);
        Some(Plan::new().with(t, pulse).with(t + d as f64 * period, VENT))
    }

    /// At rest and vented: a supply pulse on the chamber the pressure difference is
    /// drifting away from, sent at the last sample before the predicted difference (the
    /// measured one carried forward by the model through the commands in flight) would
    /// leave `REST_FIRE` of the holding band, and as long as the predicted difference
    /// stays within `REST_AIM` of the band on the other side. The pulse swings the
    /// difference across most of what static friction holds, so the drift takes as long
    /// as it can to bring it back: few, longer pulses. None once a free vent from here can
    /// no longer move the piston.
    fn rest_pulse(&self, t: f64, period: f64, s0: ModelState) -> Option<Plan> {
        let band = self.model.holding_band();
        let supply = self.supply_at(t);
        let delay = period + self.params.switch_delay;
        let te = t + delay;
        // the free trajectory until a command sent at the next sample could act
        let sched = self.valves.schedule(t);
        let mut s = s0;
        self.model.simulate(&mut s, &sched, t, te, supply, f64::INFINITY);
        let at_effect = s;
        self.model.simulate(&mut s, &sched, te, te + period, self.supply_at(te), f64::INFINITY);
        let next = s.p1 - s.p2;
        let (aim, edge) = (REST_AIM * band, FREE_VENT_MARGIN * band);
        let fire = next.abs() >= REST_FIRE * band;
        // The side the free vent drifts to (the smaller chamber drains faster).
        let vol = self.model.volumes(s0.x);
        let drift_side = if vol[1] < vol[0] { 1.0 } else { -1.0 };
        // Near the end (both chambers within a few bands of the exhaust pressure, the valves
        // vented and none in flight), a last pulse may let the free vent stand alone before
        // the difference reaches the firing threshold: look for one at every sample, as
        // long as pulses are still coming (a vent left alone that long already stands).
        let end_game = !fire
            && self.valves.at(t) == VENT
            && !self.valves.pending_after(t)
            && t - self.valves.last_change() <= END_GAME_WINDOW
            && s0.p1.max(s0.p2) - self.model.p.exhaust_pressure < ENDGAME_BANDS * band
            && next * drift_side > -aim;
        if !fire && !end_game {
            return None;
        }
        if self.free_vent_holds(t, s0) {
            return None;
        }
        // dp > 0: chamber 2 is draining faster, feed it (and the reverse)
        let side = if fire { next.signum() } else { drift_side };
        let pulse = if side > 0.0 { (true, false) } else { (false, true) };
        let mut valves = self.valves;
        valves.command(t + period, pulse);
        let on = valves.schedule(te);
        // The pulse's states sample by sample, until the difference would leave the band
        // the free vent is checked against on the other side.
        let mut s = at_effect;
        let mut tt = te;
        let mut after = [(0.0, at_effect); REST_MAX_PULSE + 1];
        let mut d_aim = None;
        let mut d_edge = REST_MAX_PULSE;
        for (d, slot) in after.iter_mut().enumerate().skip(1) {
            self.model.simulate(&mut s, &on, tt, tt + period, self.supply_at(tt), f64::INFINITY);
            tt += period;
            let dp = (s.p1 - s.p2) * side;
            if dp < -edge {
                d_edge = d - 1;
                break;
            }
            if dp < -aim && d_aim.is_none() {
                d_aim = Some(d - 1);
            }
            *slot = (tt, s);
        }
        let d_aim = d_aim.unwrap_or(d_edge).max(1);
        // The last pulse: the shortest from the aim on after which the free vent holds.
        let terminal = (d_aim..=d_edge).find(|&d| {
            let (ts, st) = after[d];
            self.vent_holds_from(ts, st, &Schedule::constant(VENT), TERMINAL_MARGIN)
        });
        let d = if fire { terminal.unwrap_or(d_aim) } else { terminal? };
        Some(Plan::new().with(t, pulse).with(t + d as f64 * period, VENT))
    }

    /// After a correction: the piston moved `x_est - x_from` where the model predicted
    /// `x_predicted - x_from`. Much less means the break-away force is higher than the
    /// model's (a brake's static friction above its sliding level): raise it by a tenth of
    /// the sliding friction; much more, lower it again (never below the model's own).
    fn learn_breakaway(&mut self, x_from: f64, x_predicted: f64) {
        let moved = (self.x_est - x_from).abs();
        let planned = (x_predicted - x_from).abs();
        if planned < POSITION_RESOLUTION {
            return;
        }
        let mut p = self.model.p;
        let floor = self.base_static(&p);
        if moved < 0.5 * planned {
            p.static_friction += 0.1 * p.coulomb;
        } else if moved > 1.5 * planned {
            p.static_friction = (p.static_friction - 0.05 * p.coulomb).max(floor);
        } else {
            return;
        }
        self.model = ActuatorModel::new(p);
    }

    /// The static friction the model starts from for its present sliding friction.
    fn base_static(&self, p: &ModelParams) -> f64 {
        let nominal = &self.params.model;
        p.coulomb + (nominal.static_friction - nominal.coulomb)
    }

    /// Would the piston stay put if both chambers vented freely from `s0` on?
    fn free_vent_holds(&self, t: f64, s0: ModelState) -> bool {
        self.vent_holds_from(t, s0, &self.valves.schedule(t), FREE_VENT_MARGIN)
    }

    /// Does `s0` at `t`, the valves following `sched`, keep the pressure difference within
    /// `margin` of the holding band (and the piston stuck) for 1.5 s?
    fn vent_holds_from(&self, t: f64, s0: ModelState, sched: &Schedule, margin: f64) -> bool {
        let band = margin * self.model.holding_band();
        let mut s = s0;
        s.stuck = true;
        s.v = 0.0;
        let supply = self.supply_at(t);
        let step = 0.01;
        let mut tt = t;
        for _ in 0..150 {
            self.model.simulate(&mut s, sched, tt, tt + step, supply, f64::INFINITY);
            tt += step;
            if (s.p1 - s.p2).abs() > band || !s.stuck {
                return false;
            }
        }
        true
    }

    /// A correction from rest: thrust toward the target for d1 samples, counter-thrust for
    /// d2, vent; of a coarse grid and then its neighbours, the pair whose predicted clean
    /// landing is closest to the target. The grid spans the pulse lengths that reach the
    /// break-away pressure difference, so a heavier friction gets longer pulses.
    fn plan_correction(&self, t: f64, period: f64, target: f64, s0: ModelState) -> Option<Correction> {
        let sg = if target >= self.x_est { 1.0 } else { -1.0 };
        let plain = self.search_correction(t, period, target, s0, (thrust(sg), thrust(-sg)));
        let (first, second) = (self.vent_large(thrust(sg), target), self.vent_large(thrust(-sg), target));
        if (first, second) == (thrust(sg), thrust(-sg)) {
            return plain;
        }
        // The same with the larger chamber kept at exhaust: toward it the vent itself
        // drives (its smaller partner drains faster) and a pulse on the smaller one stops
        // the piston; away from it a pulse on the smaller one drives and the vent stops.
        // Preferred unless the plain pulse pair lands clearly closer: refilling the larger
        // chamber puts off the moment the vented hold stands alone.
        let vented = self.search_correction(t, period, target, s0, (first, second));
        let refill_penalty = 0.3 * self.params.tolerance;
        match (plain, vented) {
            (Some(p), Some(v)) => Some(if p.cost + refill_penalty < v.cost { p } else { v }),
            (p, v) => p.or(v),
        }
    }

    /// `v` with the chamber that is larger at `target` to exhaust, if it is clearly the
    /// larger one (the volumes differ by half or more).
    fn vent_large(&self, v: Valves, target: f64) -> Valves {
        let vol = self.model.volumes(target);
        if vol[0] >= 1.5 * vol[1] {
            (true, v.1)
        } else if vol[1] >= 1.5 * vol[0] {
            (v.0, true)
        } else {
            v
        }
    }

    /// The best correction `first` for d1 samples, `second` for d2, vent (of a coarse
    /// grid and then its neighbours): (cost, plan, predicted landing).
    fn search_correction(
        &self,
        t: f64,
        period: f64,
        target: f64,
        s0: ModelState,
        (first, second): (Valves, Valves),
    ) -> Option<Correction> {
        let pred = self.predictor(t, period);
        let supply = self.supply_at(t);
        let r = self.model.flow_rates(s0.x, s0.p1, s0.p2, first, supply);
        let slope = (r[0] - r[1]).abs() * period; // Pa per sample of the first state
        let to_break = if slope > 0.0 { self.model.holding_band() / slope } else { 30.0 };
        let d1_max = (2.5 * to_break).clamp(30.0, 400.0) as usize;
        // a second state that is the vent needs no length of its own
        let d2_max = if second == VENT { 0 } else { (0.8 * d1_max as f64) as usize };
        let plan_of = |d1: usize, d2: usize| {
            let mut plan = Plan::new().with(t, first);
            if d2 > 0 {
                plan.push(t + d1 as f64 * period, second);
            }
            plan.push(t + (d1 + d2) as f64 * period, VENT);
            plan
        };
        let horizon = 0.25f64.max(3.0 * (d1_max + d2_max) as f64 * period);
        // Stopped by the vent: the balancer must wait until the pressure difference has
        // come back through zero (as at the end of a landing), not freeze it at the end
        // of the pulse.
        let sg = if target >= s0.x { 1.0 } else { -1.0 };
        let auto_neutral = (second == VENT).then_some(-sg);
        let cost = |d1: usize, d2: usize| -> Option<(f64, f64, f64)> {
            let l = pred.land(t, s0, &plan_of(d1, d2), auto_neutral, horizon);
            l.valid.then(|| ((l.x - target).abs() + 1e-7 * (d1 + d2) as f64, l.x, l.neutral))
        };
        let (s1, s2) = ((d1_max / 15).max(1), (d2_max / 8).max(1));
        let mut best: Option<(f64, usize, usize, f64, f64)> = None;
        let consider = |d1: usize, d2: usize, best: &mut Option<(f64, usize, usize, f64, f64)>| {
            if d1 == 0 || d1 > d1_max || d2 > d2_max {
                return;
            }
            if let Some((c, x, n)) = cost(d1, d2) {
                if best.is_none_or(|b| c < b.0) {
                    *best = Some((c, d1, d2, x, n));
                }
            }
        };
        for d1 in (1..=d1_max).step_by(s1) {
            for d2 in (0..=d2_max).step_by(s2) {
                consider(d1, d2, &mut best);
            }
        }
        let (_, c1, c2, _, _) = best?;
        for d1 in c1.saturating_sub(s1 - 1).max(1)..=c1 + s1 - 1 {
            for d2 in c2.saturating_sub(s2 - 1)..=c2 + s2 - 1 {
                if (d1, d2) != (c1, c2) {
                    consider(d1, d2, &mut best);
                }
            }
        }
        best.map(|(c, d1, d2, x, n)| Correction { cost: c, plan: plan_of(d1, d2), landing: x, neutral: n })
    }
}

/// Among the plans `make(k)` for k in `k0..k1`, the latest k whose landing is clean and
/// that landing (the clean ones form one window of k: counter-thrust too early coasts
/// into the air spring, too late reverses the piston). The window moves by about one
/// sample per sample, so the search starts at `hint` (the previous answer) and walks to
/// the window's end; without a hint, or if the window is not near it, all k are tried.
fn latest_clean_landing<F: Fn(usize) -> Plan>(
    pred: &Predictor<'_>,
    t: f64,
    s0: ModelState,
    make: F,
    (k0, k1): (usize, usize),
    dir: f64,
    hint: Option<usize>,
) -> Option<(usize, Landing)> {
    let land = |k: usize| pred.land(t, s0, &make(k), Some(dir), 0.3);
    if let Some(h) = hint {
        let h = h.clamp(k0, k1 - 1);
        let lh = land(h);
        if lh.valid {
            let mut latest = (h, lh);
            for k in h + 1..k1 {
                let l = land(k);
                if !l.valid {
                    return Some(latest);
                }
                latest = (k, l);
            }
            return Some(latest);
        }
        for k in (h.saturating_sub(3).max(k0)..h).rev() {
            let l = land(k);
            if l.valid {
                // the end of the window is just below the hint
                return Some((k, l));
            }
        }
    }
    let mut latest = None;
    for k in k0..k1 {
        let l = land(k);
        if l.valid {
            latest = Some((k, l));
        } else if latest.is_some() {
            break;
        }
    }
    latest
}

/// Among the plans `make(k)` for k in `k0..k1` (all are tried: the clean ones can form
/// more than one window of k), the one whose clean landing comes first among those within
/// `tolerance` of `aim_x`, or else the one nearest `aim_x`.
fn nearest_clean_landing<F: Fn(usize) -> Plan>(
    pred: &Predictor<'_>,
    t: f64,
    s0: ModelState,
    make: F,
    (k0, k1): (usize, usize),
    (aim_x, tolerance): (f64, f64),
    dir: f64,
) -> Option<(usize, Landing)> {
    let better = |l: &Landing, b: &Landing| {
        let (el, eb) = ((l.x - aim_x).abs(), (b.x - aim_x).abs());
        match (el <= tolerance, eb <= tolerance) {
            (true, true) => l.t < b.t,
            (false, false) => el < eb,
            (inside, _) => inside,
        }
    };
    let mut best: Option<(usize, Landing)> = None;
    for k in k0..k1 {
        let l = pred.land(t, s0, &make(k), Some(dir), 0.3);
        if l.valid && best.is_none_or(|(_, b)| better(&l, &b)) {
            best = Some((k, l));
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A planner 0.15 s into a move from 30 mm toward 130 mm at 1 kHz (transport, landing
    /// and settling), as the controller drives it; with the time of its last call.
    fn moved() -> (Scheme4, f64) {
        let mut s = Scheme4::new(Scheme4Params::default());
        let h = 1e-3;
        for k in 0..150 {
            let t = k as f64 * h;
            let u = (t / 0.12).min(1.0);
            let x = 0.03 + 0.1 * (3.0 * u * u - 2.0 * u * u * u);
            let v = if u < 1.0 { 0.1 * 6.0 * u * (1.0 - u) / 0.12 } else { 0.0 };
            s.sample(t, h, 0.13, x, v, 5.0e5 - 1e6 * t, 3.0e5 + 1e6 * t, k == 0);
            s.commit(t + h);
        }
        (s, 150.0 * h)
    }

    #[test]
    fn a_restored_planner_that_sample_cannot_produce_is_refused_naming_the_field() {
        let (s, time) = moved();
        let params = Scheme4Params::default();
        let mode = s.phase as i32;
        let check = |c: &Scheme4| c.check_restored(&params, mode, 1e-3, time);
        check(&s).expect("the planner as sample left it");
        let names = &ControllerParams::NAMES;
        let floor = format!("[{}, inf)", FmtValue(s.base_static(&s.model.p)));
        let p0 = s.model.p;
        let model = move |edit: fn(&mut ModelParams)| {
            let mut p = p0;
            edit(&mut p);
            ActuatorModel::new(p)
        };
        type Edit = Box<dyn Fn(&mut Scheme4)>;
        let cases: Vec<(&str, Edit, Vec<&str>)> = vec![
            ("other parameters", Box::new(|c| c.params.aim = 1.0), vec!["scheme4.*", "must equal"]),
            (
                "mass x10",
                Box::new(move |c| c.model = model(|p| p.mass *= 10.0)),
                vec![names.s4_mass, "allowed range", "kg"],
            ),
            (
                "mass NaN",
                Box::new(move |c| c.model = model(|p| p.mass = f64::NAN)),
                vec![names.s4_mass, "allowed range"],
            ),
            (
                "coulomb 1e6",
                Box::new(move |c| c.model = model(|p| p.coulomb = 1e6)),
                vec![names.s4_coulomb, "allowed range [0, 10000)"],
            ),
            (
                "coulomb < 0",
                Box::new(move |c| c.model = model(|p| p.coulomb = -1.0)),
                vec![names.s4_coulomb, "allowed range"],
            ),
            (
                "static friction below its floor",
                Box::new(move |c| c.model = model(|p| p.static_friction -= 1.0)),
                vec![names.s4_static_friction, &floor],
            ),
            (
                "static friction inf",
                Box::new(move |c| c.model = model(|p| p.static_friction = f64::INFINITY)),
                vec![names.s4_static_friction, "allowed range"],
            ),
            (
                "another area",
                Box::new(move |c| c.model = model(|p| p.area *= 2.0)),
                vec!["scheme4.model.*", "equal to them"],
            ),
            ("phase", Box::new(|c| c.phase = Phase::Correcting), vec!["phase", "mode"]),
            ("direction 0", Box::new(|c| c.dir = 0.0), vec!["direction 0", "-1, +1"]),
            ("velocity sign NaN", Box::new(|c| c.last_vsign = f64::NAN), vec!["velocity sign NaN", "-1, 0, +1"]),
            ("estimate inf", Box::new(|c| c.x_est = f64::INFINITY), vec!["position estimate inf", "finite"]),
            ("debt NaN", Box::new(|c| c.debt = f64::NAN), vec!["vent flow asymmetry NaN", "finite"]),
            ("lock NaN", Box::new(|c| c.correction_lock = f64::NAN), vec!["correction lock", "NaN"]),
            ("correction NaN", Box::new(|c| c.correction = Some((0.1, f64::NAN))), vec!["last correction", "finite"]),
            (
                "last sample ahead",
                Box::new(move |c| c.t_prev = time + 1.0),
                vec!["last sample instant", "after the time"],
            ),
            (
                "supply estimate 1e9",
                Box::new(|c| c.supply0 = 1e9),
                vec!["supply estimate 1000000000 Pa", "allowed range (100000, 2600000) Pa"],
            ),
        ];
        let failures: Vec<String> = cases
            .iter()
            .filter_map(|(what, edit, needles)| {
                let mut c = s.clone();
                edit(&mut c);
                match check(&c) {
                    Ok(()) => Some(format!("{what}: accepted")),
                    Err(e) => {
                        needles.iter().find(|n| !e.contains(**n)).map(|n| format!("{what}: {e:?} does not name {n:?}"))
                    }
                }
            })
            .collect();
        assert!(failures.is_empty(), "{}", failures.join("\n"));
        // identification and learning within their bounds are accepted
        let mut c = s.clone();
        c.model = model(|p| {
            p.mass *= 2.5;
            p.coulomb = 300.0;
            p.static_friction = 390.0; // the floor, 300 N, and three learning steps up
        });
        check(&c).expect("an identified and learnt model");
    }
}
