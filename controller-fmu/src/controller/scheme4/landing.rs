//! The landing: when to brake during transport, when to start the counter stage during
//! the brake, and when to vent during the counter stage, each the sample whose predicted
//! landing is the cleanest near the aim point (`scheme4.aim` short of the target).
//!
//! A landing manoeuvre is a brake state, a counter state and then both chambers to
//! exhaust. Manoeuvres that never feed the chamber that is the larger at the target come
//! first ([`PREFERRED_LANDINGS`]): that chamber's exhaust sets when the vented hold can
//! stand alone, so it starts draining at the brake.

use serde::{Deserialize, Serialize};

use super::model::{thrust, ModelState, Valves, VENT};
use super::plan::{Landing, Plan, Predictor};
use super::tuning::{EARLY_BRAKE_GATE, PREFERRED_LANDINGS};
use super::Context;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Stage {
    Brake,
    Counter,
}

/// The landing's state, from the brake decision to the vent.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LandingPlanner {
    pub(super) stage: Stage,
    pub(super) brake_state: Valves,
    /// The counter stage of the landing (counter-thrust, or the vent).
    pub(super) counter_state: Valves,
    /// During the brake a clean landing was predicted at least once.
    pub(super) clean_window_seen: bool,
    /// Where the clean landing windows were at the last sample (search hints).
    pub(super) brake_hints: [Option<usize>; 4],
    pub(super) counter_hint: Option<usize>,
}

impl Default for LandingPlanner {
    fn default() -> Self {
        LandingPlanner {
            stage: Stage::Brake,
            brake_state: VENT,
            counter_state: VENT,
            clean_window_seen: false,
            brake_hints: [None; 4],
            counter_hint: None,
        }
    }
}

/// What a landing sample decided.
pub enum LandingStep {
    /// Command these valves and stay in the landing.
    Hold(Valves),
    /// The counter stage is over: vent and settle.
    Vent,
}

impl LandingPlanner {
    /// A new move: the windows of the last one are no hints.
    pub fn new_move(&mut self) {
        self.brake_hints = [None; 4];
    }

    /// Transport at `t`: brake now? Returns the brake state to command, having started
    /// the landing, if so.
    pub fn transport(&mut self, cx: &Context, t: f64, target: f64, s0: ModelState) -> Option<Valves> {
        let (b, c) = self.brake_now(cx, t, target, s0)?;
        // a manoeuvre without a counter stage waits for the neutral at once
        self.stage = if b == c { Stage::Counter } else { Stage::Brake };
        self.clean_window_seen = false;
        // the brake search's window is the counter search's, shifted by the brake
        self.counter_hint = None;
        self.brake_state = b;
        self.counter_state = c;
        Some(b)
    }

    /// A landing sample at `t`: the brake until its counter stage, the counter stage until
    /// the vent.
    pub fn land(&mut self, cx: &Context, t: f64, target: f64, s0: ModelState) -> LandingStep {
        match self.stage {
            Stage::Brake => {
                if self.counter_now(cx, t, target, s0) {
                    self.stage = Stage::Counter;
                    LandingStep::Hold(self.counter_state)
                } else {
                    LandingStep::Hold(self.brake_state)
                }
            }
            Stage::Counter if neutral_now(cx, t, s0) => LandingStep::Vent,
            Stage::Counter => LandingStep::Hold(self.counter_state),
        }
    }

    /// Transport: brake now? Returns the landing manoeuvre (brake state, counter state)
    /// if so.
    fn brake_now(&mut self, cx: &Context, t: f64, target: f64, s0: ModelState) -> Option<(Valves, Valves)> {
        let (dir, period, aim) = (cx.dir, cx.period, cx.params.aim);
        let rem = (target - cx.track.position()) * dir;
        let v = s0.v;
        // Far from the target no landing can be close: skip the predictions (a bound well
        // above any stopping distance of this actuator: eq 4.4's 0.15 s^2/m, its delay).
        if rem > 0.4 * v * v + 0.04 * v.abs() + 3e-3 {
            return None;
        }
        let pred = cx.predictor(t);
        let mut hints = self.brake_hints;
        let mut chosen = None;
        // a preferred manoeuvre with a clean landing still short: wait for it
        let mut preferred_coming = false;
        for (i, (b, c)) in landing_families(cx, target).into_iter().enumerate() {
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
            let early = if i < PREFERRED_LANDINGS && b != c && large_drives(cx, target) {
                found.filter(|(_, l)| (target - l.x) * dir <= aim + EARLY_BRAKE_GATE).and_then(|_| {
                    let make = |k: usize| Plan::new().with(t, b).with(t + k as f64 * period, c);
                    let aim_x = target - aim * dir;
                    nearest_clean_landing(&pred, t, s0, make, (2, 120), (aim_x, aim), dir)
                        .filter(|(_, l)| (l.x - aim_x).abs() <= aim)
                })
            } else {
                None
            };
            if early.is_some() {
                chosen = Some((b, c));
                break;
            }
            if let Some((_, l)) = found {
                if (target - l.x) * dir <= aim {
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
    fn counter_now(&mut self, cx: &Context, t: f64, target: f64, s0: ModelState) -> bool {
        let (dir, counter, period, aim) = (cx.dir, self.counter_state, cx.period, cx.params.aim);
        let aim_x = target - aim * dir;
        let nearest = {
            let pred = cx.predictor(t);
            let make = |k: usize| Plan::new().with(t + k as f64 * period, counter);
            nearest_clean_landing(&pred, t, s0, make, (0, 80), (aim_x, aim), dir)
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
}

/// Landing, counter stage: vent now if the pressure difference at the effect time
/// crosses zero toward the move direction.
fn neutral_now(cx: &Context, t: f64, s0: ModelState) -> bool {
    let last_change = cx.valves.last_change();
    if t + 1e-9 < last_change {
        return false;
    }
    let pred = cx.predictor(t);
    let sched = cx.valves.schedule(t);
    let (dp0, dp1) = pred.dp_at_effect(t, s0, &sched);
    let d = cx.dir;
    ((dp1 - dp0) * d > 0.0 && (dp0 + 0.5 * (dp1 - dp0)) * d >= 0.0) || t > last_change + 0.1
}

/// The landing manoeuvres (brake state, counter state) in order of preference. First
/// those that never connect the larger chamber at the target to the supply: it is the
/// one whose exhaust sets how soon a vented hold can stand alone, so it should start
/// draining at the brake and not be refilled. If it drives the move, braking vents it
/// (both to exhaust, or reverse thrust) and the counter is the vent itself (the
/// smaller chamber, compressed by the brake, drains faster and takes the pressure
/// difference back through zero); if it is the braking side, the brake is the vent and
/// the counter-thrust feeds the smaller one.
fn landing_families(cx: &Context, target: f64) -> [(Valves, Valves); 4] {
    let (fwd, rev) = (thrust(cx.dir), thrust(-cx.dir));
    if large_drives(cx, target) {
        [(rev, VENT), (VENT, VENT), (VENT, fwd), (rev, fwd)]
    } else {
        [(VENT, fwd), (VENT, VENT), (rev, fwd), (rev, VENT)]
    }
}

/// Does the chamber that is the larger at `target` drive the move?
fn large_drives(cx: &Context, target: f64) -> bool {
    let vol = cx.model.volumes(target);
    (cx.dir > 0.0) == (vol[0] > vol[1])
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
    use super::super::model::ActuatorModel;
    use super::super::tracking::Tracker;
    use super::super::valves::ValveTimeline;
    use super::super::Scheme4Params;
    use super::*;

    /// Sliding toward 130 mm at 0.4 m/s with the drive's pressures: far away it keeps the
    /// thrust, and the first brake it chooses is short of the target by a stopping
    /// distance, with a brake state that is not the thrust.
    #[test]
    fn it_brakes_once_a_clean_landing_no_longer_stops_short_of_the_aim() {
        let params = Scheme4Params::default();
        let model = ActuatorModel::new(params.model);
        let mut valves = ValveTimeline::new(params.first_delay, params.switch_delay);
        valves.command(0.0, thrust(1.0));
        valves.fold(0.5);
        let (target, v, period) = (0.13, 0.4, 1e-3);
        let mut landing = LandingPlanner::default();
        let brake_at = (0..100).find_map(|k| {
            let (t, x) = (0.5 + k as f64 * period, 0.05 + k as f64 * period * v);
            let mut track = Tracker::new(&params.model);
            track.track(&params.model, t, x, v, 4.0e5, 2.5e5);
            let cx = Context {
                params: &params,
                model: &model,
                valves: &valves,
                track: &track,
                dir: 1.0,
                period,
                lag: period,
            };
            let s0 = track.state(&model, v, 4.0e5, 2.5e5);
            landing.transport(&cx, t, target, s0).map(|b| (x, b))
        });
        let (x, brake) = brake_at.expect("a brake before the target");
        assert!(x > 0.06 && x < target - 0.005, "braked at {x} m");
        assert_ne!(brake, thrust(1.0));
        assert!(matches!(landing.stage, Stage::Brake | Stage::Counter));
    }
}
