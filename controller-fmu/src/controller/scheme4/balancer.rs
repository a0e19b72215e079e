//! The vent balancer of settling and holding. A 3/2 valve pair has no sealed state;
//! vented, the smaller chamber empties faster and the pressure difference would push the
//! piston off target long before both reach the exhaust pressure. The balancer predicts
//! the pressure difference at the effect time of a command and gives the faster-draining
//! chamber supply pulses that swing it across most of the band static friction holds
//! ([`MOVING_AIM`], [`REST_AIM`]), so the drift takes as long as it can to bring it back.
//! Near the exhaust pressure it looks at every sample for a last pulse after which the
//! free vent stays inside the band, and then the valves stay still.

use serde::{Deserialize, Serialize};

use super::model::{ModelState, Schedule, Valves, VENT};
use super::plan::Plan;
use super::tuning::{
    ENDGAME_BANDS, END_GAME_WINDOW, FREE_VENT_MARGIN, MOVING_AIM, MOVING_FIRE, MOVING_MAX_PULSE, REST_AIM, REST_FIRE,
    REST_MAX_PULSE, TERMINAL_MARGIN,
};
use super::Context;

/// The balancer's account since the last vent began.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Balancer {
    /// Flows counted from this time (infinity: not balancing).
    pub(super) from: f64,
    /// Accrued asymmetry of the vent flows, Pa.
    pub(super) debt: f64,
    /// The last balancing pulse is in effect until this time.
    pub(super) pulse_until: f64,
    /// The piston has been at rest since the last vent began.
    pub(super) landed: bool,
}

impl Default for Balancer {
    fn default() -> Self {
        Balancer { from: f64::INFINITY, debt: 0.0, pulse_until: f64::NEG_INFINITY, landed: false }
    }
}

impl Balancer {
    /// Balance the vent that takes effect at `from` (after a landing or a correction).
    pub fn start(&mut self, from: f64) {
        self.from = from;
        self.debt = 0.0;
        self.landed = false;
    }

    /// Not balancing (a transport, or readings that make no sense).
    pub fn stop(&mut self) {
        self.from = f64::INFINITY;
    }

    /// The piston has been at rest for `rest_samples` samples.
    pub fn note_rest(&mut self, rest_samples: u32) {
        if rest_samples >= 1 {
            self.landed = true;
        }
    }

    /// A balancing pulse `plan` was sent: it acts until its end reaches the valves.
    pub fn pulse_sent(&mut self, cx: &Context, t: f64, plan: &Plan) {
        self.pulse_until = plan.last_time().unwrap_or(t) + cx.lag + cx.params.switch_delay;
    }

    /// Asymmetry of the vent flows accrued over the last sample (Pa): what the balancer
    /// must give back for the vent to act like the balanced one the landings assumed.
    pub fn accrue(&mut self, cx: &Context, t: f64, p1: f64, p2: f64) {
        let t0 = t - cx.period;
        if t0 < self.from - 1e-9 {
            return;
        }
        let eff = cx.valves.at(t0);
        if eff == VENT || t0 < self.pulse_until {
            let r = cx.model.flow_rates(cx.track.position(), p1, p2, eff, cx.supply_at(t0));
            self.debt += (r[0] - r[1]) * cx.period;
        }
    }

    /// A supply pulse on the faster-draining chamber if the predicted imbalance at the
    /// effect time of a command now reaches the threshold (`commanded`: the valves last
    /// decided). Until the piston has come to rest after the last vent the imbalance is the
    /// accrued flow asymmetry (the landing was planned with a balanced vent and its air
    /// spring); from then on it is the measured pressure difference carried forward by the
    /// model ([`Self::rest_pulse`]).
    pub fn plan(&self, cx: &Context, t: f64, s0: ModelState, commanded: Valves) -> Option<Plan> {
        let (period, switch_delay) = (cx.period, cx.params.switch_delay);
        if commanded != VENT || t < self.from - switch_delay - cx.lag - 1e-9 {
            return None;
        }
        if self.landed {
            return self.rest_pulse(cx, t, s0);
        }
        let (x, p1, p2) = (cx.track.position(), s0.p1, s0.p2);
        let te = t + cx.lag + switch_delay;
        let supply = cx.supply_at(t);
        // Moving: the accrued flow asymmetry carried to the effect time.
        let imbalance = {
            let sched = cx.valves.schedule(t);
            let mut d = self.debt;
            let mut tt = t;
            while tt < te - 1e-9 {
                let st = sched.at(tt);
                if tt >= self.from - 1e-9 && (st == VENT || tt < self.pulse_until) {
                    let r = cx.model.flow_rates(x, p1, p2, st, supply);
                    d += (r[0] - r[1]) * period;
                }
                tt += period;
            }
            d
        };
        let e = cx.model.flow_rates(x, p1, p2, VENT, supply);
        let drift = (e[0] - e[1]) * period;
        let next = imbalance + drift;
        let (pulse, gain) = if next < 0.0 {
            ((false, true), (cx.model.flow_rates(x, p1, p2, (false, true), supply)[0] - e[0]) * period)
        } else {
            ((true, false), (cx.model.flow_rates(x, p1, p2, (true, false), supply)[1] - e[1]) * period)
        };
        if gain.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return None;
        }
        // Fire at MOVING_FIRE of the holding band (or at 0.6 of a pulse where one pulse is
        // more than that), and give as long a pulse as takes the imbalance, still drifting
        // back meanwhile, to MOVING_AIM of the band on the other side: few, long pulses.
        let band = cx.model.holding_band();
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
    fn rest_pulse(&self, cx: &Context, t: f64, s0: ModelState) -> Option<Plan> {
        let (model, valves, period) = (cx.model, cx.valves, cx.period);
        let band = model.holding_band();
        let supply = cx.supply_at(t);
        let delay = cx.lag + cx.params.switch_delay;
        let te = t + delay;
        // the free trajectory until a command sent at the next sample could act
        let sched = valves.schedule(t);
        let mut s = s0;
        model.simulate(&mut s, &sched, t, te, supply, f64::INFINITY);
        let at_effect = s;
        model.simulate(&mut s, &sched, te, te + period, cx.supply_at(te), f64::INFINITY);
        let next = s.p1 - s.p2;
        let (aim, edge) = (REST_AIM * band, FREE_VENT_MARGIN * band);
        let fire = next.abs() >= REST_FIRE * band;
        // The side the free vent drifts to (the smaller chamber drains faster).
        let vol = model.volumes(s0.x);
        let drift_side = if vol[1] < vol[0] { 1.0 } else { -1.0 };
        // Near the end (both chambers within a few bands of the exhaust pressure, the valves
        // vented and none in flight), a last pulse may let the free vent stand alone before
        // the difference reaches the firing threshold: look for one at every sample, as
        // long as pulses are still coming (a vent left alone that long already stands).
        let end_game = !fire
            && valves.at(t) == VENT
            && !valves.pending_after(t)
            && t - valves.last_change() <= END_GAME_WINDOW
            && s0.p1.max(s0.p2) - model.p.exhaust_pressure < ENDGAME_BANDS * band
            && next * drift_side > -aim;
        if !fire && !end_game {
            return None;
        }
        if vent_holds_from(cx, t, s0, &valves.schedule(t), FREE_VENT_MARGIN) {
            return None;
        }
        // dp > 0: chamber 2 is draining faster, feed it (and the reverse)
        let side = if fire { next.signum() } else { drift_side };
        let pulse = if side > 0.0 { (true, false) } else { (false, true) };
        let mut with_pulse = *valves;
        with_pulse.command(t + cx.lag, pulse);
        let on = with_pulse.schedule(te);
        // The pulse's states sample by sample, until the difference would leave the band
        // the free vent is checked against on the other side.
        let mut s = at_effect;
        let mut tt = te;
        let mut after = [(0.0, at_effect); REST_MAX_PULSE + 1];
        let mut d_aim = None;
        let mut d_edge = REST_MAX_PULSE;
        for (d, slot) in after.iter_mut().enumerate().skip(1) {
            model.simulate(&mut s, &on, tt, tt + period, cx.supply_at(tt), f64::INFINITY);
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
            vent_holds_from(cx, ts, st, &Schedule::constant(VENT), TERMINAL_MARGIN)
        });
        let d = if fire { terminal.unwrap_or(d_aim) } else { terminal? };
        Some(Plan::new().with(t, pulse).with(t + d as f64 * period, VENT))
    }

    /// Checks a balancer restored from an FMU state: a finite asymmetry, times that are
    /// times or the infinite never / not yet.
    pub fn check_restored(&self) -> Result<(), String> {
        if !self.debt.is_finite() {
            return Err(format!("its vent flow asymmetry {} is not a finite number", self.debt));
        }
        for (what, x) in [("balancing start", self.from), ("balancing pulse end", self.pulse_until)] {
            if x.is_nan() {
                return Err(format!("its {what} is NaN, not a time (or an infinite never / not yet)"));
            }
        }
        Ok(())
    }
}

/// Does `s0` at `t`, the valves following `sched`, keep the pressure difference within
/// `margin` of the holding band (and the piston stuck) for 1.5 s?
fn vent_holds_from(cx: &Context, t: f64, s0: ModelState, sched: &Schedule, margin: f64) -> bool {
    let band = margin * cx.model.holding_band();
    let mut s = s0;
    s.stuck = true;
    s.v = 0.0;
    let supply = cx.supply_at(t);
    let step = 0.01;
    let mut tt = t;
    for _ in 0..150 {
        cx.model.simulate(&mut s, sched, tt, tt + step, supply, f64::INFINITY);
        tt += step;
        if (s.p1 - s.p2).abs() > band || !s.stuck {
            return false;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_restored_balancer_with_nan_times_or_a_non_finite_debt_is_refused() {
        let b = Balancer { from: 0.2, debt: 3.0, pulse_until: f64::NEG_INFINITY, landed: true };
        b.check_restored().expect("a balancer start left");
        Balancer::default().check_restored().expect("never balanced");
        let e = Balancer { debt: f64::INFINITY, ..b.clone() }.check_restored().unwrap_err();
        assert!(e.contains("vent flow asymmetry inf"), "{e}");
        let e = Balancer { pulse_until: f64::NAN, ..b }.check_restored().unwrap_err();
        assert!(e.contains("balancing pulse end is NaN"), "{e}");
    }
}
