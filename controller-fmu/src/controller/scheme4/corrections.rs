//! Corrections, at rest outside the band: a pulse pair (thrust toward the target for d1
//! samples, counter-thrust for d2, or with the larger chamber kept at exhaust) chosen from
//! a grid by the landing it predicts, and what the outcome teaches: a piston that moved
//! much less (or more) than predicted has a higher (lower) break-away force than the
//! model's.

use model_description::range::FmtValue;
use serde::{Deserialize, Serialize};

use super::model::{thrust, ActuatorModel, ModelParams, ModelState, Valves, VENT};
use super::plan::Plan;
use super::tuning::{MAX_CORRECTIONS, MAX_FUTILE, POSITION_RESOLUTION};
use super::Context;

/// A planned correction.
#[derive(Clone, Copy, Debug)]
pub struct Correction {
    /// Distance of the predicted landing from the target, m.
    pub cost: f64,
    pub plan: Plan,
    /// Predicted landing, m.
    pub landing: f64,
    /// When the prediction starts the balanced vent (the balancer's start), s.
    pub neutral: f64,
}

/// What a sample at rest decided (see [`Corrections::decide`]).
pub enum AtRest {
    /// Too far for a correction: a new transport.
    NewMove,
    /// Start this correction.
    Correct(Correction),
    /// Within the band (or out of corrections): hold.
    Hold,
    /// No clean correction found: try again later.
    Wait,
}

/// The corrections of one move.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Corrections {
    /// No correction before this time (its effect must be seen first).
    pub(super) lock: f64,
    /// Consecutive correction searches without a clean landing.
    pub(super) failed_plans: u32,
    /// The last correction: (estimate before it, predicted landing).
    pub(super) last: Option<(f64, f64)>,
    /// Corrections in this move, and how many in a row did not reduce the error.
    pub(super) count: u32,
    pub(super) futile: u32,
}

impl Default for Corrections {
    fn default() -> Self {
        Corrections { lock: f64::NEG_INFINITY, failed_plans: 0, last: None, count: 0, futile: 0 }
    }
}

impl Corrections {
    /// A new move: no corrections yet.
    pub fn new_move(&mut self) {
        self.count = 0;
        self.futile = 0;
        self.last = None;
    }

    /// May a correction start at `t` (at rest for three samples, past the lock)?
    pub fn due(&self, rest_samples: u32, t: f64) -> bool {
        rest_samples >= 3 && t >= self.lock
    }

    /// A correction's pulses are all sent at `t`: no next one before its effect is seen.
    pub fn pulse_sent(&mut self, cx: &Context, t: f64) {
        self.lock = t + cx.lag + cx.params.switch_delay;
    }

    /// The outcome of the last correction, once it is at rest: counts a futile one and
    /// returns the model parameters break-away learning changes, if it does.
    pub fn review(&mut self, cx: &Context, target: f64) -> Option<ModelParams> {
        let (x_from, x_predicted) = self.last.take()?;
        let x = cx.track.position();
        let learnt = learn_breakaway(cx.model, &cx.params.model, x, x_from, x_predicted);
        // A correction that did not reduce the error is futile; a few in a row
        // mean the friction's stick-slip is coarser than the remaining error.
        if (target - x).abs() >= (target - x_from).abs() {
            self.futile = self.futile.saturating_add(1);
        } else {
            self.futile = 0;
        }
        learnt
    }

    /// At rest past the lock with error `err`: a new move, a correction, hold or wait
    /// (`holding`: the move was within the tolerance already, so the release band applies).
    pub fn decide(&mut self, cx: &Context, t: f64, target: f64, s0: ModelState, holding: bool) -> AtRest {
        let p = cx.params;
        let x = cx.track.position();
        let err = target - x;
        let band = if holding { p.release_band } else { p.tolerance };
        if err.abs() > p.new_move_band {
            return AtRest::NewMove;
        }
        if !(err.abs() > band && self.count < MAX_CORRECTIONS && self.futile < MAX_FUTILE) {
            return AtRest::Hold;
        }
        if let Some(c) = plan_correction(cx, t, target, s0).filter(|c| (c.landing - target).abs() < 0.5 * err.abs()) {
            self.failed_plans = 0;
            self.last = Some((x, c.landing));
            self.count = self.count.saturating_add(1);
            return AtRest::Correct(c);
        }
        // Nothing predicted to land cleanly: try again later, less often each time.
        self.failed_plans = self.failed_plans.saturating_add(1);
        self.lock = t + (5u32 << self.failed_plans.min(5)) as f64 * cx.period;
        AtRest::Wait
    }

    /// Checks corrections restored from an FMU state: a lock that is a time (or never),
    /// a last correction of finite numbers.
    pub fn check_restored(&self) -> Result<(), String> {
        if self.lock.is_nan() {
            return Err("its correction lock is NaN, not a time (or an infinite never / not yet)".into());
        }
        if let Some((from, landing)) = self.last {
            if !(from.is_finite() && landing.is_finite()) {
                return Err(format!(
                    "its last correction ({from} m, predicted {landing} m) holds a number that is not finite"
                ));
            }
        }
        Ok(())
    }
}

/// Checks the static friction of a restored `model` against what break-away learning can
/// leave from `nominal`: at least [`base_static`], finite.
pub fn check_learnt(model: &ModelParams, nominal: &ModelParams) -> Result<(), String> {
    let names = &ModelParams::NAMES;
    let floor = base_static(model, nominal);
    if !(model.static_friction.is_finite() && model.static_friction >= floor) {
        return Err(format!(
                "its model's learnt {} = {} N is outside the allowed range [{}, inf) N (its {} plus the parameters' {} - {})",
                names.static_friction,
                FmtValue(model.static_friction),
                FmtValue(floor),
                names.coulomb,
                names.static_friction,
                names.coulomb
            ));
    }
    Ok(())
}

/// After a correction: the piston moved `x - x_from` where the model predicted
/// `x_predicted - x_from`. Much less means the break-away force is higher than the
/// model's (a brake's static friction above its sliding level): raise it by a tenth of
/// the sliding friction; much more, lower it again (never below the model's own).
fn learn_breakaway(
    model: &ActuatorModel,
    nominal: &ModelParams,
    x: f64,
    x_from: f64,
    x_predicted: f64,
) -> Option<ModelParams> {
    let moved = (x - x_from).abs();
    let planned = (x_predicted - x_from).abs();
    if planned < POSITION_RESOLUTION {
        return None;
    }
    let mut p = model.p;
    let floor = base_static(&p, nominal);
    if moved < 0.5 * planned {
        p.static_friction += 0.1 * p.coulomb;
    } else if moved > 1.5 * planned {
        p.static_friction = (p.static_friction - 0.05 * p.coulomb).max(floor);
    } else {
        return None;
    }
    Some(p)
}

/// The static friction a model starts from for its present sliding friction.
pub fn base_static(p: &ModelParams, nominal: &ModelParams) -> f64 {
    p.coulomb + (nominal.static_friction - nominal.coulomb)
}

/// A correction from rest: thrust toward the target for d1 samples, counter-thrust for
/// d2, vent; of a coarse grid and then its neighbours, the pair whose predicted clean
/// landing is closest to the target. The grid spans the pulse lengths that reach the
/// break-away pressure difference, so a heavier friction gets longer pulses.
fn plan_correction(cx: &Context, t: f64, target: f64, s0: ModelState) -> Option<Correction> {
    let sg = if target >= cx.track.position() { 1.0 } else { -1.0 };
    let plain = search_correction(cx, t, target, s0, (thrust(sg), thrust(-sg)));
    let (first, second) = (vent_large(cx, thrust(sg), target), vent_large(cx, thrust(-sg), target));
    if (first, second) == (thrust(sg), thrust(-sg)) {
        return plain;
    }
    // The same with the larger chamber kept at exhaust: toward it the vent itself
    // drives (its smaller partner drains faster) and a pulse on the smaller one stops
    // the piston; away from it a pulse on the smaller one drives and the vent stops.
    // Preferred unless the plain pulse pair lands clearly closer: refilling the larger
    // chamber puts off the moment the vented hold stands alone.
    let vented = search_correction(cx, t, target, s0, (first, second));
    let refill_penalty = 0.3 * cx.params.tolerance;
    match (plain, vented) {
        (Some(p), Some(v)) => Some(if p.cost + refill_penalty < v.cost { p } else { v }),
        (p, v) => p.or(v),
    }
}

/// `v` with the chamber that is larger at `target` to exhaust, if it is clearly the
/// larger one (the volumes differ by half or more).
fn vent_large(cx: &Context, v: Valves, target: f64) -> Valves {
    let vol = cx.model.volumes(target);
    if vol[0] >= 1.5 * vol[1] {
        (true, v.1)
    } else if vol[1] >= 1.5 * vol[0] {
        (v.0, true)
    } else {
        v
    }
}

/// The best correction `first` for d1 samples, `second` for d2, vent (of a coarse
/// grid and then its neighbours).
fn search_correction(
    cx: &Context,
    t: f64,
    target: f64,
    s0: ModelState,
    (first, second): (Valves, Valves),
) -> Option<Correction> {
    let period = cx.period;
    let pred = cx.predictor(t);
    let supply = cx.supply_at(t);
    let r = cx.model.flow_rates(s0.x, s0.p1, s0.p2, first, supply);
    let slope = (r[0] - r[1]).abs() * period; // Pa per sample of the first state
    let to_break = if slope > 0.0 { cx.model.holding_band() / slope } else { 30.0 };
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn breakaway_learning_raises_after_a_short_move_and_never_lowers_below_the_floor() {
        let nominal = ModelParams { static_friction: 30.0, ..ModelParams::default() };
        let model = ActuatorModel::new(nominal);
        // moved a tenth of the plan: raised by a tenth of the Coulomb friction
        let p = learn_breakaway(&model, &nominal, 0.1001, 0.1, 0.101).expect("learnt");
        assert_eq!(p.static_friction, 30.0 + 0.1 * nominal.coulomb);
        // moved twice the plan: lowered, but not below the floor
        let p = learn_breakaway(&model, &nominal, 0.102, 0.1, 0.101).expect("learnt");
        assert_eq!(p.static_friction, base_static(&nominal, &nominal));
        // as planned, or a plan below the resolution: nothing learnt
        assert_eq!(learn_breakaway(&model, &nominal, 0.101, 0.1, 0.101), None);
        assert_eq!(learn_breakaway(&model, &nominal, 0.1, 0.1, 0.1 + 1e-5), None);
        // a restored model below the floor is refused, naming the parameter
        let low = ModelParams { static_friction: 1.0, ..nominal };
        let e = check_learnt(&low, &nominal).unwrap_err();
        assert!(e.contains(ModelParams::NAMES.static_friction), "{e}");
    }
}
