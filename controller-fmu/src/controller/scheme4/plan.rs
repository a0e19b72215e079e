//! Valve plans and their predicted outcome.
//!
//! A plan is a short list of future valve commands (sample instants and states). The
//! [`Predictor`] runs the actuator model from the present state through the commands
//! already in flight plus the plan and reports where the piston comes to rest.

use super::model::{ActuatorModel, ModelState, Valves, TIME_EPS, VENT};
use super::valves::ValveTimeline;

/// Most commands in one plan.
pub const PLAN_CAPACITY: usize = 4;

/// Commands at sample instants, in time order.
#[derive(Clone, Copy, Debug, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Plan {
    times: [f64; PLAN_CAPACITY],
    states: [(bool, bool); PLAN_CAPACITY],
    len: usize,
}

impl Plan {
    pub fn new() -> Self {
        Plan::default()
    }

    pub fn with(mut self, t: f64, state: Valves) -> Self {
        self.push(t, state);
        self
    }

    pub fn push(&mut self, t: f64, state: Valves) {
        if self.len < PLAN_CAPACITY {
            self.times[self.len] = t;
            self.states[self.len] = state;
            self.len += 1;
        }
    }

    /// Checks a plan restored from an FMU state: at most [`PLAN_CAPACITY`] commands at
    /// finite times in order.
    pub fn check_restored(&self) -> Result<(), String> {
        let times = self.times.get(..self.len).ok_or_else(|| {
            format!("its plan has {} commands, outside the allowed range [0, {PLAN_CAPACITY}]", self.len)
        })?;
        if times.iter().any(|t| !t.is_finite()) || times.windows(2).any(|w| w[0] > w[1]) {
            return Err(format!(
                "its plan's command times {times:?} s are not finite times in order (allowed: finite, ascending)"
            ));
        }
        Ok(())
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    pub fn last_time(&self) -> Option<f64> {
        (self.len > 0).then(|| self.times[self.len - 1])
    }

    /// Remove and return the command due at `t` (the last one due if several are).
    pub fn take_due(&mut self, t: f64) -> Option<Valves> {
        let mut due = None;
        while self.len > 0 && self.times[0] <= t + TIME_EPS {
            due = Some(self.states[0]);
            self.times.copy_within(1..self.len, 0);
            self.states.copy_within(1..self.len, 0);
            self.len -= 1;
        }
        due
    }

    pub fn iter(&self) -> impl Iterator<Item = (f64, Valves)> + '_ {
        self.times[..self.len].iter().copied().zip(self.states[..self.len].iter().copied())
    }
}

/// Where a prediction ends.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Landing {
    /// Position of the first stop after the motion (or of the resting piston), m.
    pub x: f64,
    /// Time of that stop, s.
    pub t: f64,
    /// The stop is a clean landing: the piston stuck at its first stop, away from the end
    /// stops, did not move again within the settle window after the last command took
    /// effect, and stopped within the allowed coast after the neutral.
    pub valid: bool,
    /// Mean chamber pressure at the stop, Pa.
    pub pressure: f64,
    /// From when the prediction takes the vent as balanced, s (infinity: never).
    pub neutral: f64,
}

/// The prediction context of one sample.
pub struct Predictor<'a> {
    pub model: &'a ActuatorModel,
    pub valves: &'a ValveTimeline,
    /// Sample period: the plan's commands are decided at sample instants this far apart.
    pub period: f64,
    /// A command decided at t reaches the valves at t + lag.
    pub lag: f64,
    /// Supply pressure now, Pa.
    pub supply: f64,
    /// How long the piston must stay put after the last command took effect.
    pub settle_window: f64,
    /// Longest coast allowed between the neutral and the stop.
    pub max_coast: f64,
}

impl Predictor<'_> {
    /// Run the plan from state `s0` at time `t` for at most `horizon`. With `auto_neutral
    /// = Some(d)`, the simulated controller vents at the sample whose command takes effect
    /// when the pressure difference crosses zero toward `d` (the end of a counter-thrust;
    /// found by looking ahead and restarting from the state at that effect time). The vent
    /// is modelled as ideally balanced from its effect on.
    pub fn land(&self, t: f64, s0: ModelState, plan: &Plan, auto_neutral: Option<f64>, horizon: f64) -> Landing {
        let mut valves = *self.valves;
        for (tc, v) in plan.iter() {
            valves.command(tc + self.lag, v);
        }
        let mut sched = valves.schedule(t);
        let t_plan_effect = if plan.is_empty() { t } else { valves.last_change() };
        let t_last_cmd = plan.last_time().unwrap_or(t);
        let delay = self.lag + self.valves.switch_delay();
        let mut neutral_at = if auto_neutral.is_none() { t_plan_effect } else { f64::INFINITY };
        // Snapshots of the last samples, to restart from the vent's effect time.
        const BACK: usize = 64;
        let mut snaps = [(0.0, s0); BACK];
        let mut s = s0;
        let n = (horizon / self.period).round() as usize;
        let mut moving = !s.stuck;
        let mut stop: Option<(f64, f64, f64)> = None; // (x, t, pressure)
        let mut moved_after: f64 = 0.0;
        let x0 = s.x;
        let mut dp_prev = s.p1 - s.p2;
        let mut v_prev = s.v;
        let mut k = 0;
        while k < n {
            let tt = t + k as f64 * self.period;
            snaps[k % BACK] = (tt, s);
            let t1 = tt + self.period;
            let supply = self.model.supply_after(self.supply, tt - t);
            self.model.simulate(&mut s, &sched, tt, t1, supply, neutral_at);
            k += 1;
            if let (Some(d), true) = (auto_neutral, neutral_at.is_infinite()) {
                let dp = s.p1 - s.p2;
                if t1 > t_plan_effect - TIME_EPS && (dp * d >= 0.0 || t1 > t_plan_effect + 0.1) {
                    // zero crossing between tt and t1 (or already past zero): vent so that
                    // it takes effect at the nearest sample-aligned instant
                    let frac = if (dp - dp_prev) * d > 0.0 { (-dp_prev / (dp - dp_prev)).clamp(0.0, 1.0) } else { 1.0 };
                    let t_cross = tt + frac * self.period;
                    let j = ((t_cross - delay - t) / self.period).round().max(0.0);
                    let mut t_cmd = t + j * self.period;
                    if t_cmd < t_last_cmd - TIME_EPS {
                        t_cmd = t_last_cmd;
                    }
                    let te = t_cmd + delay;
                    // restart from the snapshot at te (te <= t1 when the crossing is ahead
                    // of the delay; else continue from now)
                    let kt = ((te - t) / self.period).round() as usize;
                    if kt < k && k - kt < BACK {
                        let (ts, st) = snaps[kt % BACK];
                        s = st;
                        v_prev = s.v;
                        k = kt;
                        let _ = ts;
                    }
                    let before = valves.commanded();
                    valves.command(t_cmd + self.lag, VENT);
                    sched = valves.schedule(t + k as f64 * self.period);
                    // already vented (a landing whose counter stage is the vent): the
                    // balancer takes over when a command then would take effect
                    neutral_at = if before == VENT { te } else { valves.last_change() };
                    dp_prev = s.p1 - s.p2;
                    continue;
                }
                dp_prev = dp;
            }
            let t_now = t + k as f64 * self.period;
            if !s.stuck || s.v != 0.0 {
                moving = true;
            }
            // a stop inside the sample that did not hold: the piston came back
            if stop.is_none() && v_prev * s.v < 0.0 {
                return Landing { x: s.x, t: t_now, valid: false, pressure: 0.5 * (s.p1 + s.p2), neutral: neutral_at };
            }
            v_prev = s.v;
            match stop {
                None if moving && s.v == 0.0 => {
                    if !s.stuck {
                        return Landing {
                            x: s.x,
                            t: t_now,
                            valid: false,
                            pressure: 0.5 * (s.p1 + s.p2),
                            neutral: neutral_at,
                        };
                    }
                    stop = Some((s.x, t_now, 0.5 * (s.p1 + s.p2)));
                }
                Some((xs, ts, _)) => {
                    moved_after = moved_after.max((s.x - xs).abs());
                    if neutral_at.is_finite() && t_now > ts.max(valves.last_change()) + self.settle_window {
                        break;
                    }
                }
                None => {
                    // coasting longer than allowed after the vent: not a clean landing
                    if t_now > neutral_at + self.max_coast {
                        return Landing {
                            x: s.x,
                            t: t_now,
                            valid: false,
                            pressure: 0.5 * (s.p1 + s.p2),
                            neutral: neutral_at,
                        };
                    }
                }
            }
        }
        let stroke = self.model.p.stroke;
        match stop {
            Some((x, ts, p)) => Landing {
                x,
                t: ts,
                pressure: p,
                neutral: neutral_at,
                valid: moved_after < 20e-6 && x > 1e-6 && x < stroke - 1e-6 && ts - neutral_at <= self.max_coast,
            },
            None if !moving => Landing {
                x: x0,
                t: t + horizon,
                pressure: 0.5 * (s.p1 + s.p2),
                valid: (s.x - x0).abs() < 20e-6,
                neutral: neutral_at,
            },
            None => {
                Landing { x: s.x, t: t + horizon, pressure: 0.5 * (s.p1 + s.p2), valid: false, neutral: neutral_at }
            }
        }
    }

    /// Pressure difference at the effect time of a command sent at `t`, and one sample
    /// later, with the scheduled valve states held.
    pub fn dp_at_effect(&self, t: f64, s: ModelState, sched: &super::model::Schedule) -> (f64, f64) {
        let te = t + self.lag + self.valves.switch_delay();
        let mut a = s;
        self.model.simulate(&mut a, sched, t, te, self.supply, f64::INFINITY);
        let mut b = a;
        let supply_te = self.model.supply_after(self.supply, te - t);
        self.model.simulate(&mut b, sched, te, te + self.period, supply_te, f64::INFINITY);
        (a.p1 - a.p2, b.p1 - b.p2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_restored_plan_beyond_its_capacity_or_out_of_order_is_refused() {
        let plan = Plan::new().with(0.1, VENT).with(0.2, (false, true));
        plan.check_restored().expect("a plan push made");
        type Edit = fn(&mut Plan);
        let edits: [(Edit, &str); 3] = [
            (|p| p.len = PLAN_CAPACITY + 1, "5 commands, outside the allowed range [0, 4]"),
            (|p| p.times[1] = f64::NAN, "not finite times in order"),
            (|p| p.times[1] = 0.05, "allowed: finite, ascending"),
        ];
        for (edit, needle) in edits {
            let mut p = plan;
            edit(&mut p);
            let e = p.check_restored().unwrap_err();
            assert!(e.contains(needle), "{e}");
        }
    }
}
