//! The two 3/2 on-off valves: orifice flow and command delay line.
//!
//! Each chamber has one valve that connects it either to the supply (effective
//! area A_O1) or to the exhaust (effective area A_O2) (section 3.2, closed mode).
//!
//! # Flow
//! Sanville's formula (eqs 10-11), in [`Orifice`]. Its ellipse has an infinite slope
//! at r = 1; as ISO 6358 does, the last `laminar_band` of the ratio (r in [1 - band, 1])
//! is replaced by the straight line from f(1 - band) to 0, which is continuous at the
//! band edge, monotone, and makes mdot linear in the pressure difference near
//! equalisation.
//!
//! # Delay line
//! A command is the wish "chamber i to exhaust (true) / to supply (false)". Its
//! effect is delayed: by the first-actuation delay if, when it is given, both
//! valves are at supply and nothing is pending (closed mode: at initialisation or
//! after a hold, section 3.5.1 / Table 4.2), otherwise by the switching delay
//! (section 4.3.1), plus, for a change to supply only, the supply offset (a solenoid
//! whose pull-in and drop-out differ; 0 by default). The effective time of a change is
//! max(command time + delay, last scheduled change of that valve), so a valve
//! never applies its changes out of order. Pending changes live in a fixed array
//! (no allocation ever). When a valve's buffer is full, the newest command
//! replaces the most recent pending entry; since commands are booleans that
//! entry toggled the valve the other way, so replacing it amounts to cancelling
//! it (the net commanded state is then the newest command, as required).

use model_description::variables;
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

/// Ratio of specific heats of air used in the orifice flow constant K of eq 10.
/// Orifice flow is a fast, nearly isentropic expansion, so it uses gamma = 1.4 even
/// though the chambers use the polytropic n of section 3.5.1.
pub const GAMMA_AIR: f64 = 1.4;

/// Pending changes each valve can hold.
pub const DELAY_CAPACITY: usize = 32;

/// Sanville flow constant K_gamma of eq 10, sqrt(kg K / J).
pub fn flow_constant(gas_constant: f64) -> f64 {
    let g = GAMMA_AIR;
    (g / gas_constant * (2.0 / (g + 1.0)).powf((g + 1.0) / (g - 1.0))).sqrt()
}

/// One orifice (a valve's supply or exhaust path) of effective area A: Sanville's flow
/// (eqs 10-11) from the upstream pressure p_up to the downstream p_down,
///
/// ```text
/// mdot = K A p_up f(r) / sqrt(T),     r = p_down / p_up,
/// f(r) = 1                                   r <= b         (choked)
///      = sqrt(1 - ((r - b) / (1 - b))^2)     b < r < r_lam  (the Sanville ellipse)
///      = f(r_lam) (1 - r) / band             r_lam <= r     (the laminar line)
/// ```
///
/// with r_lam = 1 - band. The parameter-only factors are computed once, here.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Orifice {
    b: f64,
    /// 1 / (1 - b), so the flow's dependency chain has no division.
    inv_one_minus_b: f64,
    r_lam: f64,
    /// f(r_lam) / band: the laminar line is f = slope (1 - r).
    laminar_slope: f64,
    /// K A / sqrt(T), kg / (s Pa).
    gain: f64,
}

impl Orifice {
    /// Orifice of effective `area` with the critical pressure ratio `b` and the laminar
    /// band `band` of its flow, for a gas of constant `gas_constant` at `temperature`.
    pub fn new(area: f64, b: f64, band: f64, gas_constant: f64, temperature: f64) -> Self {
        let r_lam = 1.0 - band;
        let s = (r_lam - b) / (1.0 - b);
        let gain = if area > 0.0 { flow_constant(gas_constant) / temperature.sqrt() * area } else { 0.0 };
        Orifice {
            b,
            inv_one_minus_b: 1.0 / (1.0 - b),
            r_lam,
            laminar_slope: (1.0 - s * s).max(0.0).sqrt() / band,
            gain,
        }
    }

    /// Mass flow (kg/s) from the port at `p_port` into the chamber at `p_chamber`,
    /// negative when the chamber discharges: the flow runs from the higher to the lower
    /// pressure whatever the valve position, so a chamber above supply pressure blows
    /// back into the supply.
    ///
    /// f(r) p_up is evaluated without dividing by p_up (a division or square root on the
    /// flow's dependency chain costs ~15 cycles, and the flow is evaluated several times
    /// per integration step): p_up when choked, sqrt(p_up^2 - ((p_down - b p_up) / (1 - b))^2)
    /// on the ellipse, slope (p_up - p_down) on the laminar line.
    #[inline]
    pub fn mass_flow_into_chamber(&self, p_port: f64, p_chamber: f64) -> f64 {
        let p_port = p_port.max(0.0);
        let p_chamber = p_chamber.max(0.0);
        let (up, down, sign) = if p_port >= p_chamber { (p_port, p_chamber, 1.0) } else { (p_chamber, p_port, -1.0) };
        if up <= 0.0 || self.gain <= 0.0 {
            return 0.0;
        }
        let f_times_up = if down <= self.b * up {
            up
        } else if down < self.r_lam * up {
            let q = (down - self.b * up) * self.inv_one_minus_b;
            (up * up - q * q).max(0.0).sqrt()
        } else {
            self.laminar_slope * (up - down)
        };
        sign * self.gain * f_times_up
    }
}

/// One scheduled change of a valve.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PendingChange {
    /// Absolute time at which the change takes effect, s.
    pub time: f64,
    /// New position: true = chamber to exhaust.
    pub to_exhaust: bool,
}

/// Delay line of one valve: effective position plus a ring buffer of pending changes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DelayLine {
    effective: bool,
    pending: [PendingChange; DELAY_CAPACITY],
    head: usize,
    len: usize,
}

impl DelayLine {
    /// A valve at rest in the given position.
    pub fn new(to_exhaust: bool) -> Self {
        DelayLine { effective: to_exhaust, pending: [PendingChange::default(); DELAY_CAPACITY], head: 0, len: 0 }
    }

    /// Position now in effect (true = exhaust).
    pub fn effective(&self) -> bool {
        self.effective
    }

    /// Number of pending changes.
    pub fn pending_len(&self) -> usize {
        self.len
    }

    /// Pending change number `i` (0 = next to take effect).
    pub fn pending(&self, i: usize) -> Option<PendingChange> {
        (i < self.len).then(|| self.pending[(self.head + i) % DELAY_CAPACITY])
    }

    fn last(&self) -> Option<PendingChange> {
        self.len.checked_sub(1).and_then(|i| self.pending(i))
    }

    /// Latest commanded position: the last pending change, or the effective position.
    pub fn commanded(&self) -> bool {
        self.last().map_or(self.effective, |c| c.to_exhaust)
    }

    /// Time of the next pending change, if any.
    pub fn next_time(&self) -> Option<f64> {
        self.pending(0).map(|c| c.time)
    }

    /// Schedule a change to `to_exhaust` requested at `now` with `delay`. A request equal
    /// to the latest commanded position is ignored.
    pub fn command(&mut self, now: f64, to_exhaust: bool, delay: f64) {
        if to_exhaust == self.commanded() {
            return;
        }
        if self.len == DELAY_CAPACITY {
            // Full: the newest command replaces the most recent entry, which (booleans
            // alternate) cancels it; the commanded position becomes `to_exhaust` again.
            self.len -= 1;
            return;
        }
        let earliest = self.last().map_or(f64::NEG_INFINITY, |c| c.time);
        let time = (now + delay).max(earliest);
        let idx = (self.head + self.len) % DELAY_CAPACITY;
        self.pending[idx] = PendingChange { time, to_exhaust };
        self.len += 1;
    }

    /// Checks a delay line restored from an FMU state against what [`DelayLine::command`]
    /// and [`DelayLine::apply_due`] can leave at time `now` with delays of at most
    /// `max_delay`: ring indices inside the buffer, finite change times in order and no
    /// later than `now + max_delay`, each change to the other position than the one
    /// before it.
    pub fn check_restored(&self, now: f64, max_delay: f64) -> Result<(), String> {
        if self.head >= DELAY_CAPACITY || self.len > DELAY_CAPACITY {
            return Err(format!(
                "its delay line (head {}, length {}) lies outside its {DELAY_CAPACITY} slots",
                self.head, self.len
            ));
        }
        let (mut position, mut previous) = (self.effective, f64::NEG_INFINITY);
        for change in (0..self.len).filter_map(|i| self.pending(i)) {
            if !(change.time >= previous && change.time <= now + max_delay) {
                return Err(format!(
                    "a pending change at t = {} s is not a finite time in order after {previous} s and at most {max_delay} s after the time {now} s",
                    change.time
                ));
            }
            if change.to_exhaust == position {
                return Err(format!("a pending change at t = {} s changes nothing", change.time));
            }
            (position, previous) = (change.to_exhaust, change.time);
        }
        Ok(())
    }

    /// Apply every pending change due at or before `now`.
    pub fn apply_due(&mut self, now: f64) {
        while let Some(c) = self.pending(0) {
            if c.time > now {
                break;
            }
            self.effective = c.to_exhaust;
            self.head = (self.head + 1) % DELAY_CAPACITY;
            self.len -= 1;
        }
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

/// See [`ValvePair::mark`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ValveMark {
    lines: [(bool, usize, usize); 2],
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
        ValveMark { lines: [0, 1].map(|i| (self.lines[i].effective, self.lines[i].head, self.lines[i].len)) }
    }

    /// Undo the `apply_due` calls made since `mark` was taken (no `command` in between).
    pub fn rewind(&mut self, mark: ValveMark) {
        for (line, &(effective, head, len)) in self.lines.iter_mut().zip(mark.lines.iter()) {
            line.effective = effective;
            line.head = head;
            line.len = len;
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

    /// The orifice characteristics and gas of the tests.
    struct Gas {
        b: f64,
        laminar_band: f64,
        gas_constant: f64,
        temperature: f64,
    }
    const GAS: Gas = Gas { b: 0.3, laminar_band: 1e-3, gas_constant: 287.0, temperature: 293.0 };
    const D: Delays = Delays { first: 0.030, switching: 0.010, supply_offset: 0.0 };

    /// Eqs 10-11 as printed (with the laminar line): the oracle for [`Orifice`].
    fn flow_function(r: f64, b: f64, laminar_band: f64) -> f64 {
        let sanville = |r: f64| (1.0 - ((r - b) / (1.0 - b)).powi(2)).max(0.0).sqrt();
        let r_lam = 1.0 - laminar_band;
        if r <= b {
            1.0
        } else if r < r_lam {
            sanville(r)
        } else {
            sanville(r_lam) * (1.0 - r) / laminar_band
        }
    }

    fn reference_mass_flow(p_port: f64, p_chamber: f64, area: f64) -> f64 {
        let (up, down, sign) = if p_port >= p_chamber { (p_port, p_chamber, 1.0) } else { (p_chamber, p_port, -1.0) };
        if up <= 0.0 {
            return 0.0;
        }
        let f = flow_function(down / up, GAS.b, GAS.laminar_band);
        sign * flow_constant(GAS.gas_constant) * area * up * f / GAS.temperature.sqrt()
    }

    fn flow(area: f64, p_port: f64, p_chamber: f64) -> f64 {
        Orifice::new(area, GAS.b, GAS.laminar_band, GAS.gas_constant, GAS.temperature)
            .mass_flow_into_chamber(p_port, p_chamber)
    }

    #[test]
    fn orifice_follows_the_printed_equations() {
        for area in [0.0, 3.1e-6, 4.6e-6] {
            for i in 0..=20_000 {
                let pc = 7e5 * i as f64 / 20_000.0;
                for port in [0.0, 1e5, 6.5e5] {
                    let (m, oracle) = (flow(area, port, pc), reference_mass_flow(port, pc, area));
                    assert!((m - oracle).abs() <= 1e-12 * oracle.abs() + 1e-18, "{area} {port} {pc}: {m} {oracle}");
                }
            }
        }
    }

    #[test]
    fn flow_shape_over_the_pressure_ratio() {
        let (a, pu) = (4.6e-6, 6e5);
        let choked = flow(a, pu, 0.0);
        assert_eq!(flow(a, pu, GAS.b * pu), choked);
        assert_eq!(flow(a, pu, pu), 0.0);
        // Monotone non-increasing on a fine grid that straddles the band.
        let mut prev = f64::INFINITY;
        for i in 0..=200_000 {
            let m = flow(a, pu, pu * i as f64 / 200_000.0);
            assert!(m <= prev * (1.0 + 1e-15) && m >= 0.0, "r = {}", i as f64 / 200_000.0);
            prev = m;
        }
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
    fn flow_zero_at_equal_pressures_and_reverses() {
        let a = 3.1e-6;
        assert_eq!(flow(a, 5e5, 5e5), 0.0);
        let into = flow(a, 6e5, 4e5);
        let out = flow(a, 4e5, 6e5);
        assert!(into > 0.0 && out < 0.0);
        // Same pressures swapped: same magnitude.
        assert!((into + out).abs() < 1e-15);
    }

    #[test]
    fn flow_continuous_and_monotone_across_band_edge() {
        let a = 4.6e-6;
        let pu = 6e5;
        let edge = pu * (1.0 - GAS.laminar_band);
        let m_lo = flow(a, pu, edge - 1e-6);
        let m_hi = flow(a, pu, edge + 1e-6);
        // No jump: the change over the 2e-6 Pa straddling the edge is of the order of the
        // local slope times 2e-6 Pa (the band's mean slope is m_edge / (pu - edge)).
        let band_slope = m_lo / (pu - edge);
        assert!(m_lo > m_hi && (m_lo - m_hi) < 4.0 * band_slope * 2e-6, "{m_lo} {m_hi}");
        let mut prev = f64::INFINITY;
        for i in 0..=10_000 {
            // Chamber pressure from 0.99 pu up to pu: flow into the chamber decreases.
            let pc = pu * (0.99 + 0.01 * i as f64 / 10_000.0);
            let m = flow(a, pu, pc);
            assert!(m <= prev && m >= 0.0);
            prev = m;
        }
        // Finite slope at equalisation: mdot / dp bounded and equal on both sides.
        let s1 = flow(a, pu + 1.0, pu);
        let s2 = flow(a, pu + 2.0, pu);
        assert!((s2 / s1 - 2.0).abs() < 1e-3);
    }

    #[test]
    fn choked_flow_independent_of_downstream_pressure() {
        let a = 4.6e-6;
        let pc = 6e5;
        let m1 = flow(a, 1e5, pc); // ratio 0.167 < b
        let m2 = flow(a, 1.7e5, pc); // ratio 0.283 < b
        let m3 = flow(a, 0.0, pc);
        assert_eq!(m1, m2);
        assert_eq!(m1, m3);
        // ... and lower once the ratio exceeds b.
        assert!(flow(a, 2.5e5, pc).abs() < m1.abs());
        // Choked magnitude is K A p / sqrt(T).
        let expected = flow_constant(287.0) * a * pc / 293f64.sqrt();
        assert!((m1.abs() - expected).abs() < 1e-12);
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

    #[test]
    fn delay_buffer_full_keeps_latest_command() {
        let mut l = DelayLine::new(false);
        for i in 0..(3 * DELAY_CAPACITY) {
            l.command(i as f64 * 1e-5, i % 2 == 0, 0.01);
            assert_eq!(l.commanded(), i % 2 == 0);
            assert!(l.pending_len() <= DELAY_CAPACITY);
        }
        l.apply_due(1.0);
        assert_eq!(l.effective(), l.commanded());
    }
}
