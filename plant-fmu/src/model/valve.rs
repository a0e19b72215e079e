//! The two 3/2 on-off valves: their parameters and the delay rule of the pair.
//!
//! Each chamber has one valve that connects it either to the supply (effective
//! area A_O1) or to the exhaust (effective area A_O2) (section 3.2, closed mode). The flow
//! through each path is [`pneumatics::orifice::Orifice`] (Sanville's formula, eqs 10-11,
//! with a laminar band) and each valve's pending changes are a
//! [`pneumatics::delay::DelayLine`].
//!
//! # Delay rule
//! A command is the wish "chamber i to exhaust (true) / to supply (false)". Its
//! effect is delayed: by the first-actuation delay if, when it is given, both
//! valves are at supply and nothing is pending (closed mode: at initialisation or
//! after a hold, section 3.5.1 / Table 4.2), otherwise by the switching delay
//! (section 4.3.1), plus, for a change to supply only, the supply offset (a solenoid
//! whose pull-in and drop-out differ; 0 by default). A valve never applies its changes
//! out of order, and a full buffer keeps the newest command (the delay line's rules).

use model_description::variables;
use pneumatics::delay::{DelayLine, DelayMark};
use serde::{Deserialize, Serialize};

variables! {
    /// The valves' parameters (the `valve.*` rows of
    /// [`PlantParams`](super::PlantParams), its field `valve`): both valves alike.
    #[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
    pub struct ValveParams as parameters with names ValveParamNames {
        /// Effective orifice area of the supply path A_O1, m^2. Table 4.2; found by matching the
        /// measured pressure difference (section 3.5).
        pub supply_area: f64 = 3.1e-6 => "valve.A_supply" .quantity(Area).range(0.0, 1e-3),
            "Effective orifice area A_O1 of the supply path of each valve (Table 4.2: 3.1e-6 m^2, section 3.5)";
        /// Effective orifice area of the exhaust path A_O2, m^2. Table 4.2; set the peak velocity
        /// (section 3.5).
        pub exhaust_area: f64 = 4.6e-6 => "valve.A_exhaust" .quantity(Area).range(0.0, 1e-3),
            "Effective orifice area A_O2 of the exhaust path of each valve (Table 4.2: 4.6e-6 m^2, section 3.5)";
        /// Sanville / ISO 6358 critical pressure ratio, eqs 10-11. The thesis gives no value; 0.3 is
        /// typical of small solenoid valves (a series of restrictions chokes at a lower ratio than the
        /// 0.528 of a single ideal orifice, section 3.3.2).
        pub critical_ratio: f64 = 0.3 => "valve.b" .quantity(Ratio).min(0.0).below(1.0),
            "Critical pressure ratio b of the Sanville flow formula (eqs 10-11), in [0, 1); not given by the thesis: 0.3, typical of small solenoid valves";
        /// Width, in downstream/upstream pressure ratio, of the linear (laminar) region next to r = 1
        /// that replaces the infinitely steep end of the Sanville ellipse. 1e-3 (linear above r =
        /// 0.999) follows ISO 6358-style orifice models; it only shapes the last per mille of pressure
        /// equalisation and keeps dmdot/dp finite for the integrator.
        pub laminar_band: f64 = 1.0e-3 => "valve.laminarBand" .quantity(Ratio).above(0.0).max(1.0),
            "Width in pressure ratio of the linear (laminar) flow region next to r = 1 (ISO 6358 style), in (0, 1 - b); keeps the flow slope finite; not in the thesis";
        /// Dead time of the first command change after rest (closed mode), s. Table 4.2 "solenoid dead
        /// time" 30 ms, found from the slow start of the first opening (section 3.5.1).
        pub first_delay: f64 = 0.030 => "valve.firstDelay" .quantity(Time).range(0.0, 10.0),
            "Dead time of a command change made while both valves are at supply (closed mode), >= 0 (Table 4.2 solenoid dead time: 30 ms, section 3.5.1)";
        /// Dead time of every later change, s. 10 ms: the AC-solenoid bound of section 4.3.1 (half a 50
        /// Hz cycle).
        pub switch_delay: f64 = 0.010 => "valve.switchDelay" .quantity(Time).range(0.0, 10.0),
            "Dead time of every later valve command change, >= 0 (section 4.3.1 bounds the AC solenoid delay at 10 ms)";
        /// Extra dead time of a later change of a valve to supply, over `valve.switchDelay` (a change
        /// to exhaust takes `valve.switchDelay` alone), s. Default 0: both directions alike, as the
        /// thesis models them. A solenoid's pull-in and drop-out times differ; a nonzero value lets
        /// the two chambers overlap at supply (offset > 0) or at exhaust (offset < 0) for that long
        /// after each reversal. Must keep the delay to supply >= 0.
        pub supply_delay_offset: f64 = 0.0 => "valve.supplyDelayOffset" .quantity(Time).range(-10.0, 10.0),
            "Extra dead time of a later change to supply over valve.switchDelay (a change to exhaust takes valve.switchDelay), in [-valve.switchDelay, 10] s; 0 = both directions alike (the thesis's model)";
    }
}

impl ValveParams {
    /// The dead times of the commands.
    pub fn delays(&self) -> Delays {
        Delays { first: self.first_delay, switching: self.switch_delay, supply_offset: self.supply_delay_offset }
    }
}

/// The dead times of the valve commands, s (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Delays {
    /// A change commanded while both valves are at supply and nothing is pending.
    pub first: f64,
    /// Every later change to exhaust.
    pub switching: f64,
    /// Added to `switching` for a later change to supply (>= -switching).
    pub supply_offset: f64,
}

impl Delays {
    /// The longest dead time a command can get, so the furthest a pending change can lie
    /// ahead of the command that scheduled it: a later change to supply takes
    /// `switching + supply_offset`, which exceeds both others when the offset is large.
    pub fn longest(&self) -> f64 {
        self.first.max(self.switching).max(self.switching + self.supply_offset)
    }
}

/// See [`ValvePair::mark`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ValveMark {
    lines: [DelayMark; 2],
}

/// Both valves with the delay rule of the module docs.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ValvePair {
    lines: [DelayLine; 2],
}

impl Default for ValvePair {
    fn default() -> Self {
        Self::new()
    }
}

impl ValvePair {
    /// Both valves at supply (closed mode, section 3.2).
    pub fn new() -> Self {
        ValvePair { lines: [DelayLine::new(false), DelayLine::new(false)] }
    }

    /// Delay line of valve `i` (0 or 1).
    pub fn line(&self, i: usize) -> &DelayLine {
        &self.lines[i]
    }

    /// Positions now in effect, true = exhaust.
    pub fn effective(&self) -> [bool; 2] {
        [self.lines[0].effective(), self.lines[1].effective()]
    }

    /// Closed mode at rest: both at supply and no change on its way.
    pub fn at_rest(&self) -> bool {
        self.lines.iter().all(|l| !l.effective() && l.pending_len() == 0)
    }

    /// New commands at `now`. Unchanged commands are no-ops.
    pub fn command(&mut self, now: f64, to_exhaust: [bool; 2], delays: &Delays) {
        let first = self.at_rest();
        for (line, &cmd) in self.lines.iter_mut().zip(to_exhaust.iter()) {
            // At rest both valves are at supply, so a first change is always to exhaust.
            let delay = if first {
                delays.first
            } else if cmd {
                delays.switching
            } else {
                delays.switching + delays.supply_offset
            };
            line.command(now, cmd, delay);
        }
        self.apply_due(now);
    }

    /// Apply all changes due at or before `now`.
    pub fn apply_due(&mut self, now: f64) {
        for l in &mut self.lines {
            l.apply_due(now);
        }
    }

    /// The part of the state [`ValvePair::apply_due`] changes (it only consumes pending
    /// changes, never overwrites them), to undo it with [`ValvePair::rewind`].
    pub fn mark(&self) -> ValveMark {
        ValveMark { lines: [0, 1].map(|i| self.lines[i].mark()) }
    }

    /// Undo the `apply_due` calls made since `mark` was taken (no `command` in between).
    pub fn rewind(&mut self, mark: ValveMark) {
        for (line, &mark) in self.lines.iter_mut().zip(mark.lines.iter()) {
            line.rewind(mark);
        }
    }

    /// [`DelayLine::check_restored`] for both valves.
    pub fn check_restored(&self, now: f64, max_delay: f64) -> Result<(), String> {
        for (i, line) in self.lines.iter().enumerate() {
            line.check_restored(now, max_delay).map_err(|e| format!("valve {}: {e}", i + 1))?;
        }
        Ok(())
    }

    /// Earliest pending change time, if any.
    pub fn next_change_time(&self) -> Option<f64> {
        match (self.lines[0].next_time(), self.lines[1].next_time()) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const D: Delays = Delays { first: 0.030, switching: 0.010, supply_offset: 0.0 };

    #[test]
    fn longest_delay_covers_every_direction() {
        assert_eq!(D.longest(), 0.030);
        let late_supply = Delays { supply_offset: 0.1, ..D };
        assert_eq!(late_supply.longest(), 0.010 + 0.1);
        // a change to supply commanded after a reversal is scheduled that far ahead
        let mut v = ValvePair::new();
        v.command(0.0, [false, true], &late_supply);
        v.apply_due(0.05);
        v.command(0.05, [false, false], &late_supply);
        let pending = v.line(1).next_time().expect("a change pending");
        assert!(pending - 0.05 <= late_supply.longest() + 1e-12 && pending - 0.05 > late_supply.first, "{pending}");
    }

    #[test]
    fn valve_rewind_undoes_apply_due() {
        let mut v = ValvePair::new();
        v.command(0.0, [true, true], &D);
        v.command(0.04, [false, true], &D);
        let before = v.clone();
        let mark = v.mark();
        v.apply_due(1.0);
        assert_ne!(v, before);
        v.rewind(mark);
        assert_eq!(v, before);
    }

    #[test]
    fn delay_first_then_switching() {
        let mut v = ValvePair::new();
        v.command(1.0, [false, true], &D);
        assert_eq!(v.line(1).next_time(), Some(1.030));
        v.apply_due(1.0299);
        assert_eq!(v.effective(), [false, false]);
        v.apply_due(1.030);
        assert_eq!(v.effective(), [false, true]);
        // Later change of either valve: switching delay.
        v.command(1.5, [true, false], &D);
        assert_eq!(v.line(0).next_time(), Some(1.510));
        assert_eq!(v.line(1).next_time(), Some(1.510));
        v.apply_due(1.51);
        assert_eq!(v.effective(), [true, false]);
        // Hold (both to supply) then a new move: first delay again.
        v.command(2.0, [false, false], &D);
        v.apply_due(2.01);
        assert!(v.at_rest());
        v.command(3.0, [true, false], &D);
        assert_eq!(v.line(0).next_time(), Some(3.030));
    }

    #[test]
    fn delay_order_preserved_and_no_op() {
        let mut v = ValvePair::new();
        v.command(0.0, [false, true], &D);
        // Unchanged command: nothing new.
        v.command(0.001, [false, true], &D);
        assert_eq!(v.line(1).pending_len(), 1);
        // Not at rest any more (pending): switching delay, but not before the earlier change.
        v.command(0.005, [false, false], &D);
        let l = v.line(1);
        assert_eq!(l.pending(0).unwrap().time, 0.030);
        assert_eq!(l.pending(1).unwrap().time, 0.030); // max(0.015, 0.030)
        v.command(0.025, [false, true], &D);
        assert_eq!(v.line(1).pending(2).unwrap().time, 0.035);
        let times: Vec<f64> = (0..3).map(|i| v.line(1).pending(i).unwrap().time).collect();
        assert!(times.windows(2).all(|w| w[0] <= w[1]));
        v.apply_due(0.030);
        assert_eq!(v.effective(), [false, false]);
        v.apply_due(0.035);
        assert_eq!(v.effective(), [false, true]);
    }

    #[test]
    fn supply_offset_delays_only_later_changes_to_supply() {
        let d = Delays { first: 0.030, switching: 0.010, supply_offset: 0.004 };
        let mut v = ValvePair::new();
        v.command(0.0, [false, true], &d);
        assert_eq!(v.line(1).next_time(), Some(0.030));
        v.apply_due(0.030);
        // A reversal: valve 1 to exhaust after 10 ms, valve 2 back to supply after 14 ms.
        v.command(0.5, [true, false], &d);
        assert_eq!(v.line(0).next_time(), Some(0.5 + 0.010));
        assert_eq!(v.line(1).next_time(), Some(0.5 + 0.010 + 0.004));
        v.apply_due(0.511);
        assert_eq!(v.effective(), [true, true]);
        v.apply_due(0.514);
        assert_eq!(v.effective(), [true, false]);
        // A negative offset: the change to supply comes first.
        let d = Delays { supply_offset: -0.006, ..d };
        v.command(1.0, [false, true], &d);
        assert_eq!(v.line(0).next_time(), Some(1.0 + (0.010 - 0.006)));
        assert_eq!(v.line(1).next_time(), Some(1.010));
    }
}
