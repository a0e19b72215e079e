//! What the valves will do with the commands already sent: scheme 4 keeps its own account
//! of the solenoid delays so that its predictions start from the valve states that are
//! really on their way.
//!
//! The rule is the one the thesis measured (section 3.5.1, Table 4.2, section 4.3.1): a
//! command change given while both valves are at supply with nothing pending (the closed
//! mode) takes effect after the first-actuation delay, every other change after the
//! switching delay, and a valve never applies its changes out of order. A command the
//! controller decides at sample `t` reaches the valves at the next communication point,
//! one sample period later.
//!
//! Each valve's account is the plant's own delay line ([`pneumatics::delay::DelayLine`]);
//! what is scheme 4's is the delay rule above and the tolerance [`TIME_EPS`]: a change is
//! in effect at `t` if it is due at `t + TIME_EPS`.

use pneumatics::delay::DelayLine;
use serde::{Deserialize, Serialize};

use super::model::{Schedule, Valves, TIME_EPS};

/// Both valves' commands in flight.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ValveTimeline {
    lines: [DelayLine; 2],
    first_delay: f64,
    switch_delay: f64,
    /// Effect time of the last change ever scheduled.
    last_change: f64,
}

impl ValveTimeline {
    /// Both valves at supply, nothing pending (the closed mode of section 3.2).
    pub fn new(first_delay: f64, switch_delay: f64) -> Self {
        ValveTimeline {
            lines: [DelayLine::new(false), DelayLine::new(false)],
            first_delay,
            switch_delay,
            last_change: f64::NEG_INFINITY,
        }
    }

    pub fn switch_delay(&self) -> f64 {
        self.switch_delay
    }

    /// State in effect at `t`.
    pub fn at(&self, t: f64) -> Valves {
        let due = t + TIME_EPS;
        (self.lines[0].at(due), self.lines[1].at(due))
    }

    /// The latest commanded state.
    pub fn commanded(&self) -> Valves {
        (self.lines[0].commanded(), self.lines[1].commanded())
    }

    /// Does any change take effect after `t`?
    pub fn pending_after(&self, t: f64) -> bool {
        self.lines.iter().any(|l| l.last_time().is_some_and(|last| last > t + TIME_EPS))
    }

    /// Effect time of the last change scheduled so far (-inf before any).
    pub fn last_change(&self) -> f64 {
        self.last_change
    }

    /// Checks a timeline restored from an FMU state at `time`: the delays it was made with,
    /// and lines whose changes lie at most one sample period plus a delay ahead (a command
    /// reaches the valves at the next communication point, `period` later).
    pub fn check_restored(&self, first_delay: f64, switch_delay: f64, period: f64, time: f64) -> Result<(), String> {
        if self.first_delay.to_bits() != first_delay.to_bits() || self.switch_delay.to_bits() != switch_delay.to_bits()
        {
            return Err(format!(
                "its valve delays {} s and {} s are not scheme4.valve.firstDelay = {first_delay} s and scheme4.valve.switchDelay = {switch_delay} s (allowed: equal to them)",
                self.first_delay, self.switch_delay
            ));
        }
        let ahead = period + first_delay.max(switch_delay) + TIME_EPS;
        let latest = time + ahead;
        for (k, line) in self.lines.iter().enumerate() {
            line.check_restored(time, ahead).map_err(|e| format!("its valve {} account: {e}", k + 1))?;
        }
        if self.last_change.is_nan() || self.last_change > latest {
            return Err(format!(
                "its last valve change at {} s is not a time in the allowed range [-inf, {latest}] s",
                self.last_change
            ));
        }
        Ok(())
    }

    /// The valves receive `state` at `t` (a communication point).
    pub fn command(&mut self, t: f64, state: Valves) {
        let now = self.at(t);
        let at_rest = !now.0 && !now.1 && !self.pending_after(t);
        let delay = if at_rest { self.first_delay } else { self.switch_delay };
        let wanted = [state.0, state.1];
        for (line, &want) in self.lines.iter_mut().zip(wanted.iter()) {
            if want != line.commanded() {
                line.command(t, want, delay);
                self.last_change = self.last_change.max(line.last_time().unwrap_or(f64::NEG_INFINITY));
            }
        }
    }

    /// Forget what is in effect at `t` (keeps the account small).
    pub fn fold(&mut self, t: f64) {
        for l in &mut self.lines {
            l.apply_due(t + TIME_EPS);
        }
    }

    /// Effective states from `t` on, as a model schedule.
    pub fn schedule(&self, t: f64) -> Schedule {
        let mut s = Schedule::constant(self.at(t));
        let (mut i, mut j) = (0, 0);
        let (a, b) = (&self.lines[0], &self.lines[1]);
        let mut cur = s.base;
        loop {
            let (ca, cb) = (a.pending(i), b.pending(j));
            if ca.is_none() && cb.is_none() {
                break;
            }
            let ta = ca.map_or(f64::INFINITY, |c| c.time);
            let tb = cb.map_or(f64::INFINITY, |c| c.time);
            let tc = ta.min(tb);
            if let Some(c) = ca.filter(|_| ta <= tc) {
                cur.0 = c.to_exhaust;
                i += 1;
            }
            if let Some(c) = cb.filter(|_| tb <= tc) {
                cur.1 = c.to_exhaust;
                j += 1;
            }
            if tc > t + TIME_EPS {
                s.push(tc, cur);
            }
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_actuation_then_switching_delay() {
        let mut v = ValveTimeline::new(0.030, 0.010);
        v.command(0.001, (false, true));
        assert_eq!(v.at(0.030), (false, false));
        assert_eq!(v.at(0.031), (false, true));
        v.command(0.040, (true, false));
        assert_eq!(v.at(0.0499), (false, true));
        assert_eq!(v.at(0.050), (true, false));
        // a pulse shorter than the delay keeps its length and order
        v.command(0.060, (true, true));
        v.command(0.062, (true, false));
        let s = v.schedule(0.060);
        assert_eq!(s.at(0.0695), (true, false));
        assert_eq!(s.at(0.0705), (true, true));
        assert_eq!(s.at(0.0725), (true, false));
        v.fold(0.1);
        assert_eq!(v.at(0.1), (true, false));
        assert!(!v.pending_after(0.1));
        // back at supply with nothing pending: the next change waits the first-actuation delay
        v.command(0.2, (false, false));
        v.fold(0.3);
        v.command(0.3, (true, false));
        assert_eq!(v.at(0.329), (false, false));
        assert_eq!(v.at(0.330), (true, false));
    }

    #[test]
    fn a_restored_timeline_with_more_or_later_changes_than_commands_make_is_refused() {
        let mut v = ValveTimeline::new(0.030, 0.010);
        v.command(0.001, (false, true));
        v.command(0.040, (true, false));
        let (time, period) = (0.040, 1e-3);
        v.check_restored(0.030, 0.010, period, time).expect("a timeline command made");
        // (a line's own restored-state check is the delay line's: pneumatics::delay)
        type Edit = fn(&mut ValveTimeline);
        let edits: [(Edit, &str); 3] = [
            (
                |v| v.lines[1].command(1.0, true, 0.010),
                "valve 2 account: a pending change at t = 1.01 s is not a finite time in order",
            ),
            (|v| v.last_change = f64::NAN, "last valve change at NaN s is not a time in the allowed range"),
            (|v| v.first_delay = 0.0, "scheme4.valve.firstDelay = 0.03 s"),
        ];
        for (edit, needle) in edits {
            let mut c = v;
            edit(&mut c);
            let e = c.check_restored(0.030, 0.010, period, time).unwrap_err();
            assert!(e.contains(needle), "{needle:?} not in {e}");
        }
    }
}
