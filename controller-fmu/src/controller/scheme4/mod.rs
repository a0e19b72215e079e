//! Scheme 4: precision positioning with predicted valve plans (beyond the thesis).
//!
//! The thesis controller (schemes 1-3) keeps switching in mode 2 for ever; scheme 4 plans
//! each phase of a move with its own model of the actuator ([`model`]), its own account of
//! the solenoid delays ([`valves`]) and the load it identifies on the way ([`ident`]), and
//! ends the move with the valves still. A sample goes through the phases in this order,
//! each in a file of its own that owns its part of the state and checks it when a state
//! is restored:
//!
//! 0. **Tuning** ([`tuning`]): the `scheme4.*` parameters and every constant of the phases
//!    below.
//! 1. **Tracking** ([`tracking`]), at every sample: the position estimate within the
//!    reading's quantisation, the velocity's sign history, rest detection, the supply.
//! 2. **Transport** (mode 1): full thrust toward the target while [`ident`] identifies the
//!    mass and sliding friction; at every sample near the end [`landing`] predicts landing
//!    manoeuvres started now (a brake, a counter stage until the pressure difference is
//!    back at zero, then both chambers to exhaust) and brakes at the first sample whose
//!    clean landing no longer stops short of the target by more than `scheme4.aim`.
//! 3. **Landing** (mode 4, [`landing`]): during the brake it starts the counter stage at
//!    the sample whose predicted clean stop is nearest the aim point, and during the
//!    counter stage it vents at the sample where the predicted pressure difference crosses
//!    zero.
//! 4. **Correction** (mode 5, [`corrections`]): at rest outside `scheme4.tolerance`, a
//!    pulse pair chosen from a grid by the landing it predicts; its outcome refines the
//!    model's break-away force.
//! 5. **Settling and holding** (modes 2 and 3, [`balancer`]): both chambers to exhaust,
//!    with supply pulses on the faster-draining chamber that keep the pressure difference
//!    inside the band static friction holds, until a free vent stands alone and the valves
//!    stay still. A piston pushed outside `scheme4.releaseBand` gets corrections again
//!    (hysteresis), outside `scheme4.newMoveBand` a new transport.
//!
//! The predictions ([`plan`]) run the model from the tracked state through the commands in
//! flight; what they assume of the plant is all in [`model`] (the reduced physics and its
//! integration) and [`valves`] (the delays). When a decision reaches the valves is the
//! master's part: the end of the communication step that decided it, plus the latency
//! [`latency`] measures from the commands' kinks in the chamber pressures (Jacobi coupling:
//! none; a master that steps the controller first: minus one communication step).

pub mod balancer;
pub mod corrections;
pub mod ident;
pub mod landing;
pub mod latency;
pub mod model;
pub mod plan;
pub mod tracking;
pub mod tuning;
pub mod valves;

use serde::{Deserialize, Serialize};

use self::balancer::Balancer;
use self::corrections::{AtRest, Corrections};
use self::ident::LoadIdentifier;
use self::landing::{LandingPlanner, LandingStep};
use self::latency::Latency;
use self::model::{thrust, ActuatorModel, ModelParams, ModelState, Valves, VENT};
use self::plan::{Plan, Predictor};
use self::tracking::Tracker;
pub use self::tuning::Scheme4Params;
use self::tuning::{LATENCY_MAX, MAX_COAST, SETTLE_WINDOW};
use self::valves::ValveTimeline;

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

/// What one sample decided.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Decision {
    pub valves: Valves,
    pub phase: Phase,
    /// Position error of the estimate, x_d - x, m.
    pub error: f64,
}

/// What the phases plan with at one sample, read-only: the tuning, the actuator model,
/// the commands in flight, the tracked readings, the move's direction, the period and the
/// lag of a decision's receipt by the valves on its sample.
pub struct Context<'a> {
    pub params: &'a Scheme4Params,
    pub model: &'a ActuatorModel,
    pub valves: &'a ValveTimeline,
    pub track: &'a Tracker,
    pub dir: f64,
    pub period: f64,
    /// A decision at a sample reaches the valves this long after it, s (Jacobi at the
    /// controller's own period: one period).
    pub lag: f64,
}

impl<'a> Context<'a> {
    /// The supply pressure expected at `t`.
    pub fn supply_at(&self, t: f64) -> f64 {
        self.track.supply_at(&self.params.model, t)
    }

    /// The prediction context of the sample at `t`.
    pub fn predictor(&self, t: f64) -> Predictor<'a> {
        Predictor {
            model: self.model,
            valves: self.valves,
            period: self.period,
            lag: self.lag,
            supply: self.supply_at(t),
            settle_window: SETTLE_WINDOW,
            max_coast: MAX_COAST,
        }
    }
}

/// The [`Context`] of `$s` (a `Scheme4`) at sample period `$period` and lag `$lag`,
/// borrowing only the fields it reads, so that a phase's own state can be borrowed mutably
/// beside it.
macro_rules! context {
    ($s:expr, $period:expr, $lag:expr) => {
        Context {
            params: &$s.params,
            model: &$s.model,
            valves: &$s.valves,
            track: &$s.track,
            dir: $s.dir,
            period: $period,
            lag: $lag,
        }
    };
}

/// Scheme-4 state (all plain data: cloned or serialized with the controller). The state
/// machine's own part is the phase, the move's direction and the pulse in progress; the
/// model and the valve account are shared by the phases, each of which owns the rest of
/// its state.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Scheme4 {
    params: Scheme4Params,
    /// The actuator model, refined by identification and break-away learning.
    model: ActuatorModel,
    /// The commands in flight.
    valves: ValveTimeline,
    phase: Phase,
    /// Direction of the current move (+1 / -1).
    dir: f64,
    /// Commands still to send (a correction or a balancing pulse), and which.
    plan: Plan,
    plan_is_balance: bool,
    /// The valves decided at the last sample.
    commanded: Valves,
    /// The last readings were implausible (the next plausible sample starts a new move).
    implausible: bool,
    track: Tracker,
    ident: LoadIdentifier,
    landing: LandingPlanner,
    corrections: Corrections,
    balancer: Balancer,
    /// The measured command latency.
    latency: Latency,
    /// End of the communication step of the last decision (-inf before the first).
    step_end: f64,
}

impl Scheme4 {
    pub fn new(params: Scheme4Params) -> Self {
        Scheme4 {
            model: ActuatorModel::new(params.model),
            valves: ValveTimeline::new(params.first_delay, params.switch_delay),
            phase: Phase::Transport,
            dir: 1.0,
            plan: Plan::new(),
            plan_is_balance: false,
            commanded: (false, false),
            implausible: false,
            track: Tracker::new(&params.model),
            ident: LoadIdentifier::default(),
            landing: LandingPlanner::default(),
            corrections: Corrections::default(),
            balancer: Balancer::default(),
            latency: Latency::default(),
            step_end: f64::NEG_INFINITY,
            params,
        }
    }

    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// The controller's position estimate (sub-count), m.
    pub fn position(&self) -> f64 {
        self.track.position()
    }

    /// One sample at `t` (period `period`) with the readings `x, v, p1, p2` and the target,
    /// in the communication step from `start` to `end` (the readings are those of `start`;
    /// the decision is an output from `end` on). `new_move`: the target changed (or this is
    /// the first sample).
    #[allow(clippy::too_many_arguments)]
    pub fn sample(
        &mut self,
        t: f64,
        start: f64,
        end: f64,
        period: f64,
        target: f64,
        x: f64,
        v: f64,
        p1: f64,
        p2: f64,
        new_move: bool,
    ) -> Decision {
        if end <= self.step_end && !new_move {
            // A later sample of a communication step longer than the period: the readings
            // are those the step's first sample decided on, and only the decision at the
            // end of the step reaches the valves. The first sample's decision stands.
            return Decision { valves: self.commanded, phase: self.phase, error: target - self.position() };
        }
        self.step_end = end;
        // One decision per communication step: the plans' commands lie on its grid.
        let period = period.max(end - start);
        self.track.track(&self.params.model, t, x, v, p1, p2);
        self.latency.reading(start, p1, p2);
        let lag = (end + self.latency.offset(end - start) - t).max(0.0);
        if !Tracker::plausible(&self.params.model, x, v, p1, p2) {
            // Readings no actuator of this model can produce: no prediction is meaningful.
            // Vent (no force on the piston) and start afresh once they make sense again.
            self.implausible = true;
            self.phase = Phase::Settling;
            self.plan = Plan::new();
            self.balancer.stop();
            self.commanded = VENT;
            return Decision { valves: VENT, phase: self.phase, error: target - self.position() };
        }
        let new_move = new_move || std::mem::take(&mut self.implausible);
        if new_move {
            // A target within the new-move band is reached by corrections, not a transport.
            let near = (target - self.position()).abs() <= self.params.new_move_band;
            self.start_move(target);
            if near {
                self.enter_settling(t, lag);
            }
        }
        self.valves.fold(t);
        let s0 = self.track.state(&self.model, v, p1, p2);
        let mut want = self.commanded;
        match self.phase {
            Phase::Transport => {
                want = thrust(self.dir);
                if self.params.identify_load {
                    let refined = self.ident.sample(&self.params.model, self.dir, v, p1, p2, period);
                    if let Some(p) = refined {
                        self.model = ActuatorModel::new(p);
                    }
                }
                if let Some(brake) = self.landing.transport(&context!(self, period, lag), t, target, s0) {
                    self.phase = Phase::Landing;
                    want = brake;
                }
            }
            Phase::Landing => match self.landing.land(&context!(self, period, lag), t, target, s0) {
                LandingStep::Hold(valves) => want = valves,
                LandingStep::Vent => self.enter_settling(t, lag),
            },
            Phase::Settling | Phase::Holding | Phase::Correcting => {}
        }
        if matches!(self.phase, Phase::Settling | Phase::Holding | Phase::Correcting) {
            want = self.settle(t, period, lag, target, s0);
        }
        self.commanded = want;
        Decision { valves: want, phase: self.phase, error: target - self.position() }
    }

    /// The last decided state is an output from `t` on (the end of the communication
    /// step): the valves receive it then plus the measured latency. Only what reaches the
    /// valves enters the account of commands in flight, and each change is expected back
    /// in the pressures at its effect time.
    pub fn commit(&mut self, t: f64, step: f64) {
        let before = self.valves.commanded();
        if before != self.commanded {
            let offset = self.latency.offset(step);
            self.valves.command(t + offset, self.commanded);
            let changed = [before.0 != self.commanded.0, before.1 != self.commanded.1];
            self.latency.expect(self.valves.last_change() - offset, changed);
        }
    }

    /// Start a move toward `target` from the present estimate.
    fn start_move(&mut self, target: f64) {
        self.dir = if target >= self.position() { 1.0 } else { -1.0 };
        self.phase = Phase::Transport;
        self.plan = Plan::new();
        self.balancer.stop();
        self.ident.reset();
        self.landing.new_move();
        self.corrections.new_move();
    }

    fn enter_settling(&mut self, t: f64, lag: f64) {
        self.phase = Phase::Settling;
        self.balancer.start(t + lag + self.params.switch_delay);
    }

    /// Settling, holding and corrections: returns the valve state to command.
    fn settle(&mut self, t: f64, period: f64, lag: f64, target: f64, s0: ModelState) -> Valves {
        let cx = context!(self, period, lag);
        self.balancer.accrue(&cx, t, s0.p1, s0.p2);
        // A plan in progress (correction or balancing pulse)
        if let Some(due) = self.plan.take_due(t) {
            if self.plan.is_empty() {
                if self.plan_is_balance {
                    self.plan_is_balance = false;
                } else {
                    self.corrections.pulse_sent(&cx, t);
                    self.phase = Phase::Settling;
                }
            }
            return due;
        }
        if !self.plan.is_empty() {
            return self.commanded;
        }
        let due = self.corrections.due(self.track.rest_samples(), t);
        self.balancer.note_rest(self.track.rest_samples());
        if due {
            if let Some(p) = self.corrections.review(&cx, target) {
                self.model = ActuatorModel::new(p);
            }
            let holding = self.phase == Phase::Holding;
            match self.corrections.decide(&context!(self, period, lag), t, target, s0, holding) {
                AtRest::NewMove => {
                    self.start_move(target);
                    return thrust(self.dir);
                }
                AtRest::Correct(c) => {
                    self.plan = c.plan;
                    self.plan_is_balance = false;
                    self.phase = Phase::Correcting;
                    let plan_end = c.plan.last_time().unwrap_or(t) + lag + self.params.switch_delay;
                    self.balancer.start(if c.neutral.is_finite() { c.neutral.max(plan_end) } else { plan_end });
                    return self.plan.take_due(t).unwrap_or(VENT);
                }
                AtRest::Hold if self.phase == Phase::Settling => self.phase = Phase::Holding,
                AtRest::Hold | AtRest::Wait => {}
            }
        }
        let cx = context!(self, period, lag);
        if let Some(plan) = self.balancer.plan(&cx, t, s0, self.commanded) {
            self.balancer.pulse_sent(&cx, t, &plan);
            self.plan = plan;
            self.plan_is_balance = true;
            return self.plan.take_due(t).unwrap_or(VENT);
        }
        VENT
    }

    /// Checks a planner restored from an FMU state (untrusted bytes) against what
    /// [`Scheme4::new`] and [`Scheme4::sample`] can leave at `time` with `params` (the
    /// controller's scheme4.* parameters), the controller's `mode` and sample `period`: the
    /// same parameters; an actuator model whose parameters are the nominal ones but for what
    /// load identification and break-away learning refine (its derived constants are not in
    /// the state: they are derived again from these); the phase the controller reports, a direction that is a
    /// sign; then each phase's own state by its own check. The error names the field and
    /// what it may be.
    pub fn check_restored(&self, params: &Scheme4Params, mode: i32, period: f64, time: f64) -> Result<(), String> {
        if self.params != *params {
            return Err(
                "its copy of the scheme4.* parameters differs from the controller's (it must equal them)".into()
            );
        }
        self.check_restored_model()?;
        // a change reaches the valves at most a period and the largest latency ahead
        self.valves.check_restored(params.first_delay, params.switch_delay, period + LATENCY_MAX, time)?;
        self.plan.check_restored()?;
        self.ident.check_restored()?;
        if self.track.started() && self.phase as i32 != mode {
            return Err(format!(
                "its phase {:?} (mode {}) is not the controller's mode {mode}",
                self.phase, self.phase as i32
            ));
        }
        if self.dir != 1.0 && self.dir != -1.0 {
            return Err(format!("its move direction {} is not one of the allowed -1, +1", self.dir));
        }
        self.track.check_restored(&params.model, time)?;
        self.balancer.check_restored()?;
        self.corrections.check_restored()?;
        self.latency.check_restored(time)?;
        if self.step_end.is_nan() || self.step_end > time + 1e-9 {
            return Err(format!(
                "its last decision's communication step ends at {} s, not a time up to {time} s",
                self.step_end
            ));
        }
        Ok(())
    }

    /// The actuator model of a restored planner: identification refines the mass and the
    /// Coulomb friction ([`LoadIdentifier::check_identified`]), break-away learning the
    /// static friction (checked with the corrections); nothing else changes.
    fn check_restored_model(&self) -> Result<(), String> {
        let (p, nominal) = (&self.model.p, &self.params.model);
        LoadIdentifier::check_identified(p, nominal)?;
        corrections::check_learnt(p, nominal)?;
        let names = &ModelParams::NAMES;
        let refined = ModelParams { mass: p.mass, coulomb: p.coulomb, static_friction: p.static_friction, ..*nominal };
        if *p != refined {
            return Err(format!(
                "its model's parameters other than {}, {} and {} differ from the scheme4.model.* parameters (allowed: equal to them)",
                names.mass, names.coulomb, names.static_friction
            ));
        }
        Ok(())
    }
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
            s.sample(t, t, t + h, h, 0.13, x, v, 5.0e5 - 1e6 * t, 3.0e5 + 1e6 * t, k == 0);
            s.commit(t + h, h);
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
        let names = &ModelParams::NAMES;
        let floor = format!(
            "[{}, inf)",
            model_description::range::FmtValue(corrections::base_static(&s.model.p, &s.params.model))
        );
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
                vec![names.mass, "allowed range", "kg"],
            ),
            ("mass NaN", Box::new(move |c| c.model = model(|p| p.mass = f64::NAN)), vec![names.mass, "allowed range"]),
            (
                "coulomb 1e6",
                Box::new(move |c| c.model = model(|p| p.coulomb = 1e6)),
                vec![names.coulomb, "allowed range [0, 10000)"],
            ),
            (
                "coulomb < 0",
                Box::new(move |c| c.model = model(|p| p.coulomb = -1.0)),
                vec![names.coulomb, "allowed range"],
            ),
            (
                "static friction below its floor",
                Box::new(move |c| c.model = model(|p| p.static_friction -= 1.0)),
                vec![names.static_friction, &floor],
            ),
            (
                "static friction inf",
                Box::new(move |c| c.model = model(|p| p.static_friction = f64::INFINITY)),
                vec![names.static_friction, "allowed range"],
            ),
            (
                "another area",
                Box::new(move |c| c.model = model(|p| p.area *= 2.0)),
                vec!["scheme4.model.*", "equal to them"],
            ),
            ("phase", Box::new(|c| c.phase = Phase::Correcting), vec!["phase", "mode"]),
            ("direction 0", Box::new(|c| c.dir = 0.0), vec!["direction 0", "-1, +1"]),
            ("velocity sign NaN", Box::new(|c| c.track.last_vsign = f64::NAN), vec!["velocity sign NaN", "-1, 0, +1"]),
            ("estimate inf", Box::new(|c| c.track.x_est = f64::INFINITY), vec!["position estimate inf", "finite"]),
            ("debt NaN", Box::new(|c| c.balancer.debt = f64::NAN), vec!["vent flow asymmetry NaN", "finite"]),
            ("lock NaN", Box::new(|c| c.corrections.lock = f64::NAN), vec!["correction lock", "NaN"]),
            (
                "correction NaN",
                Box::new(|c| c.corrections.last = Some((0.1, f64::NAN))),
                vec!["last correction", "finite"],
            ),
            (
                "last sample ahead",
                Box::new(move |c| c.track.t_prev = time + 1.0),
                vec!["last sample instant", "after the time"],
            ),
            (
                "supply estimate 1e9",
                Box::new(|c| c.track.supply0 = 1e9),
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
