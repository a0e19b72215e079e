//! The in-position monitor: "move done" as a master can use it.
//!
//! In position means: the position has stayed within `xTolerance` of the target for the
//! last `holdTime` (section 4.2 j: 0.1 s, the time a lock needs), and over that same
//! window it has gone nowhere: its drift, the mean position over the second half of the
//! window minus the mean over the first half, divided by half the window, is at most
//! `vTolerance`.
//!
//! The velocity test uses the position over the window, not the velocity reading at each
//! sample: a piston settled in a small limit cycle (scheme 3's mode 2 keeps |v| near
//! 10 mm/s at 0.1-0.4 mm peak to peak) is in position although its velocity reading never
//! stays below 5 mm/s, while a piston creeping through the band at more than `vTolerance`
//! is not. Half-window means rather than the two end points, because a cycle of 0.4 mm
//! would swing the end-point difference by 8 mm/s over 0.1 s depending on its phase, and
//! averages it out to about 1 mm/s. With `holdTime = 0` there is no window and the
//! velocity reading itself must be within `vTolerance`.
//!
//! The positions of the window are kept in a ring allocated once (at most [`RING`]
//! entries, spaced by at least `holdTime / (RING - 1)`), so a sample never allocates.
//!
//! The flag is the comparison of that drift, summed over the window entry by entry, with
//! `vTolerance`; summing the whole window (about 100 entries at 1 kHz) at every sample
//! was most of a controller step. The monitor also keeps both halves of the window as
//! exact integer sums ([`Halves`]: positions in units of 2^-40 m, updated as entries enter,
//! cross the middle and leave), which give the drift to within a bound of about 1e-10 m/s
//! in a few dozen instructions; only when that bound cannot tell the comparison (the
//! drift within the bound of `vTolerance`, or a history the sums cannot follow) is the
//! window summed as before. So the flag is bit for bit the summed comparison's.

use serde::{Deserialize, Serialize};

/// Entries of the position history.
pub const RING: usize = 256;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct InPositionMonitor {
    /// (time, position) history, oldest overwritten first.
    times: Vec<f64>,
    positions: Vec<f64>,
    /// Index of the newest entry and number of valid entries.
    head: usize,
    len: usize,
    /// Start of the current unbroken run inside the position band.
    inside_since: Option<f64>,
    /// The window's halves as integer sums: derived from the fields above, so not part of
    /// the FMU state (a restored monitor rebuilds them at its first window).
    #[serde(skip)]
    halves: Halves,
    /// Window sums over the ring entry by entry (tests: how often the bound did not decide).
    #[cfg(test)]
    #[serde(skip)]
    summed: std::cell::Cell<u32>,
}

impl Default for InPositionMonitor {
    fn default() -> Self {
        InPositionMonitor {
            times: vec![0.0; RING],
            positions: vec![0.0; RING],
            head: 0,
            len: 0,
            inside_since: None,
            halves: Halves::EMPTY,
            #[cfg(test)]
            summed: Default::default(),
        }
    }
}

/// Positions are summed exactly as integer multiples of this, m (2^-40 m, about 0.9 pm),
/// each truncated toward zero.
const QUANTUM: f64 = 1.0 / (1u64 << 40) as f64;

/// Positions up to this magnitude, m, are summed as quanta: [`RING`] of them stay below
/// 2^60 quanta, so no sum can overflow. A position beyond it sends the window back to the
/// entry-by-entry sum.
const SUMMABLE: f64 = 4096.0;

/// The drift window as two exact sums, kept from sample to sample: of the ring's entries,
/// newest first, the `count[1]` newest are the window's second half, the `count[0]` after
/// them its first half, as of the window bounds `start` and `mid` of the last evaluation.
/// Entries enter the second half when recorded, cross into the first half and leave it at
/// its old end as the bounds advance; that follows the entry-by-entry sum exactly while
/// the times fall from the newest entry on and the bounds never go back, which
/// [`InPositionMonitor::rebuild`] checks and every update keeps (anything else clears
/// `valid`).
#[derive(Clone, Copy, Debug)]
struct Halves {
    valid: bool,
    /// Entries per half (signed: converts to f64 in one instruction).
    count: [i64; 2],
    /// Sum of the positions in quanta, and of their magnitudes, per half.
    sum: [i64; 2],
    magnitude: [i64; 2],
    start: f64,
    mid: f64,
}

impl Halves {
    /// The halves of an empty ring.
    const EMPTY: Halves = Halves {
        valid: true,
        count: [0; 2],
        sum: [0; 2],
        magnitude: [0; 2],
        start: f64::NEG_INFINITY,
        mid: f64::NEG_INFINITY,
    };

    fn add(&mut self, half: usize, x: f64) {
        let q = (x * (1u64 << 40) as f64) as i64;
        self.count[half] += 1;
        self.sum[half] += q;
        self.magnitude[half] += q.abs();
    }

    fn remove(&mut self, half: usize, x: f64) {
        let q = (x * (1u64 << 40) as f64) as i64;
        self.count[half] -= 1;
        self.sum[half] -= q;
        self.magnitude[half] -= q.abs();
    }
}

/// What serde gives a restored monitor: halves that must be rebuilt from the ring.
impl Default for Halves {
    fn default() -> Self {
        Halves { valid: false, ..Halves::EMPTY }
    }
}

/// A cache of what the ring holds: any two are equal.
impl PartialEq for Halves {
    fn eq(&self, _: &Halves) -> bool {
        true
    }
}

/// The monitor's parameters.
#[derive(Clone, Copy, Debug)]
pub struct Bands {
    pub x_tolerance: f64,
    pub v_tolerance: f64,
    pub hold_time: f64,
}

impl InPositionMonitor {
    /// Whether the position is inside the band since some sample.
    pub fn inside(&self) -> bool {
        self.inside_since.is_some()
    }

    /// Checks a monitor restored from an FMU state: a ring of [`RING`] entries with its
    /// indices inside it, finite times no later than `last_sample` (the controller's last
    /// sample instant), finite positions, and a run that started at one of those times.
    pub fn check_restored(&self, last_sample: f64) -> Result<(), String> {
        if self.times.len() != RING || self.positions.len() != RING || self.head >= RING || self.len > RING {
            return Err(format!(
                "its in-position history ({} times, {} positions, head {}, length {}) is not a ring of {RING}",
                self.times.len(),
                self.positions.len(),
                self.head,
                self.len
            ));
        }
        let recorded = (0..self.len).map(|k| (self.head + RING - k) % RING);
        for i in recorded {
            let (t, x) = (self.times[i], self.positions[i]);
            if !(t.is_finite() && t <= last_sample && x.is_finite()) {
                return Err(format!("its in-position history holds ({t} s, {x} m), not a sampled time and position"));
            }
        }
        if let Some(since) = self.inside_since {
            if !(since.is_finite() && since <= last_sample) {
                return Err(format!("its in-position run started at {since} s, not at a sample up to {last_sample} s"));
            }
        }
        Ok(())
    }

    /// Forget the run and the history (a new setpoint).
    pub fn restart(&mut self) {
        self.len = 0;
        self.inside_since = None;
        self.halves = Halves::EMPTY;
    }

    /// One sample at `t` with position `x`, position error `remaining`, velocity reading
    /// `v`; `tol` is the clock's time tolerance. Returns the in-position flag.
    pub fn update(&mut self, t: f64, x: f64, remaining: f64, v: f64, b: &Bands, tol: f64) -> bool {
        self.record(t, x, b.hold_time);
        if remaining.abs() > b.x_tolerance {
            self.inside_since = None;
            return false;
        }
        let since = *self.inside_since.get_or_insert(t);
        if b.hold_time <= 0.0 {
            return v.abs() <= b.v_tolerance;
        }
        if t - since < b.hold_time - tol {
            return false;
        }
        self.drift_within(t, b.hold_time, tol, b.v_tolerance)
    }

    /// Index of the entry `k` places older than the newest.
    #[inline(always)]
    fn at(&self, k: usize) -> usize {
        (self.head + RING - k) % RING
    }

    fn record(&mut self, t: f64, x: f64, hold_time: f64) {
        let spacing = hold_time / (RING - 1) as f64;
        if self.len > 0 && t - self.times[self.head] < spacing {
            return;
        }
        let h = &mut self.halves;
        if h.valid {
            if (self.len > 0 && !(t >= self.times[self.head])) || !(x.abs() <= SUMMABLE) {
                h.valid = false;
            } else {
                if h.count[0] + h.count[1] == RING as i64 {
                    // the oldest entry of the window is the one overwritten
                    let half = if h.count[0] > 0 { 0 } else { 1 };
                    h.remove(half, self.positions[(self.head + 1) % RING]);
                }
                h.add(1, x);
            }
        }
        self.head = (self.head + 1) % RING;
        self.times[self.head] = t;
        self.positions[self.head] = x;
        self.len = (self.len + 1).min(RING);
    }

    /// Whether `drift(t, window, tol).abs() <= v_tolerance`, from the [`Halves`] where
    /// their bound decides it.
    ///
    /// The drift from the sums differs from the true one (of the exact means) by less than
    /// 2 quanta over half the window (each mean is off by less than a quantum), plus a few
    /// roundings; the summed drift by at most about n u (|mean 1| + |mean 2|) over half the
    /// window (n additions per mean, unit roundoff u, mean magnitudes bounded by the
    /// magnitude sums), plus a few roundings. `bound` is twice the sum of both, so where
    /// `|drift| + bound <= v_tolerance` the summed drift is within the band, where
    /// `|drift| - bound > v_tolerance` it is outside, and only in between is it summed.
    fn drift_within(&mut self, t: f64, window: f64, tol: f64, v_tolerance: f64) -> bool {
        let (start, mid) = (t - window - tol, t - 0.5 * window);
        let h = &self.halves;
        if h.valid && start >= h.start && mid >= h.mid {
            self.advance_halves(start, mid);
        } else {
            self.rebuild(start, mid);
        }
        let h = &self.halves;
        if h.valid {
            let [n1, n2] = h.count;
            if n1 == 0 || n2 == 0 {
                // the summed drift is 0 then
                return 0.0 <= v_tolerance;
            }
            let (n1, n2, half) = (n1 as f64, n2 as f64, 0.5 * window);
            let drift = (h.sum[1] as f64 / n2 - h.sum[0] as f64 / n1) * QUANTUM / half;
            let magnitudes = (h.magnitude[0] as f64 / n1 + h.magnitude[1] as f64 / n2 + 2.0) * QUANTUM;
            let bound = 2.0 * (2.0 * QUANTUM + (n1 + n2 + 8.0) * f64::EPSILON * magnitudes) / half
                + 4.0 * f64::EPSILON * (drift.abs() + v_tolerance);
            if drift.abs() + bound <= v_tolerance {
                return true;
            }
            if drift.abs() - bound > v_tolerance {
                return false;
            }
        }
        self.drift(t, window, tol).abs() <= v_tolerance
    }

    /// The halves at the new bounds (no earlier than the last ones): entries of the second
    /// half now before `mid` cross into the first, entries of the first before `start`
    /// leave; the times fall with age, so only the oldest entry of each half is looked at.
    fn advance_halves(&mut self, start: f64, mid: f64) {
        let (h, times, positions) = (&mut self.halves, &self.times, &self.positions);
        // the entry `k` places older than the newest (k < RING)
        let at = |k: i64| (self.head + RING - k as usize) % RING;
        while h.count[1] > 0 {
            let i = at(h.count[1] - 1);
            if !(times[i] < mid) {
                break;
            }
            h.remove(1, positions[i]);
            h.add(0, positions[i]);
        }
        while h.count[0] > 0 {
            let i = at(h.count[1] + h.count[0] - 1);
            if !(times[i] < start) {
                break;
            }
            h.remove(0, positions[i]);
        }
        (h.start, h.mid) = (start, mid);
    }

    /// The halves from the ring (a new monitor's first window after a restore, bounds that
    /// went back): the entries the entry-by-entry sum takes, which are usable if their times
    /// fall from the newest on, the second half's before the first half's, and every
    /// position is summable; if not, `valid` stays false.
    fn rebuild(&mut self, start: f64, mid: f64) {
        let mut h = Halves { start, mid, ..Halves::EMPTY };
        let mut newer = f64::INFINITY;
        for k in 0..self.len {
            let i = self.at(k);
            let (ti, xi) = (self.times[i], self.positions[i]);
            if ti < start {
                break;
            }
            let half = usize::from(ti >= mid);
            if !(ti <= newer) || (half == 1 && h.count[0] > 0) || !(xi.abs() <= SUMMABLE) {
                h.valid = false;
                break;
            }
            newer = ti;
            h.add(half, xi);
        }
        self.halves = h;
    }

    /// Mean position over the second half of the window ending at `t` minus the mean
    /// over its first half, divided by half the window, m/s.
    fn drift(&self, t: f64, window: f64, tol: f64) -> f64 {
        #[cfg(test)]
        self.summed.set(self.summed.get() + 1);
        let (start, mid) = (t - window - tol, t - 0.5 * window);
        let (mut s1, mut n1, mut s2, mut n2) = (0.0, 0u32, 0.0, 0u32);
        let mut i = self.head;
        for _ in 0..self.len {
            let ti = self.times[i];
            if ti < start {
                break;
            }
            if ti < mid {
                s1 += self.positions[i];
                n1 += 1;
            } else {
                s2 += self.positions[i];
                n2 += 1;
            }
            i = (i + RING - 1) % RING;
        }
        if n1 == 0 || n2 == 0 {
            return 0.0;
        }
        (s2 / f64::from(n2) - s1 / f64::from(n1)) / (0.5 * window)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const B: Bands = Bands { x_tolerance: 1e-3, v_tolerance: 5e-3, hold_time: 0.1 };

    #[test]
    fn a_small_cycle_is_in_position_a_creep_is_not() {
        let mut m = InPositionMonitor::default();
        let mut flags = vec![];
        for k in 0..300 {
            let t = k as f64 * 1e-3;
            // 0.2 mm peak to peak at 45 Hz: |v| up to 28 mm/s
            let x = 0.1 + 1e-4 * (2.0 * std::f64::consts::PI * 45.0 * t).sin();
            let v = 1e-4 * 2.0 * std::f64::consts::PI * 45.0 * (2.0 * std::f64::consts::PI * 45.0 * t).cos();
            flags.push(m.update(t, x, 0.1 - x, v, &B, 1e-7));
        }
        assert!(!flags[99] && flags[100] && flags[299]);
        let mut m = InPositionMonitor::default();
        for k in 0..300 {
            let t = k as f64 * 1e-3;
            // creeping at 6 mm/s through the band, the velocity reading quiet (4 mm/s)
            let x = 0.0992 + 6e-3 * t;
            assert!(!m.update(t, x, 0.1 - x, 4e-3, &B, 1e-7), "k = {k}");
        }
    }

    /// The flag as the monitor computed it before it kept [`Halves`]: every entry of the
    /// history (the newest [`RING`] recorded since the last restart) summed at every
    /// sample, newest first.
    #[derive(Default)]
    struct Summed {
        history: Vec<(f64, f64)>,
        inside_since: Option<f64>,
    }

    impl Summed {
        fn drift(&self, t: f64, window: f64, tol: f64) -> f64 {
            let (start, mid) = (t - window - tol, t - 0.5 * window);
            let (mut s1, mut n1, mut s2, mut n2) = (0.0, 0u32, 0.0, 0u32);
            for &(ti, xi) in self.history.iter().rev().take(RING).take_while(|(ti, _)| !(*ti < start)) {
                if ti < mid {
                    (s1, n1) = (s1 + xi, n1 + 1);
                } else {
                    (s2, n2) = (s2 + xi, n2 + 1);
                }
            }
            if n1 == 0 || n2 == 0 {
                return 0.0;
            }
            (s2 / f64::from(n2) - s1 / f64::from(n1)) / (0.5 * window)
        }

        fn update(&mut self, t: f64, x: f64, remaining: f64, v: f64, b: &Bands, tol: f64) -> bool {
            let spacing = b.hold_time / (RING - 1) as f64;
            if self.history.last().is_none_or(|&(last, _)| t - last >= spacing) {
                self.history.push((t, x));
            }
            if remaining.abs() > b.x_tolerance {
                self.inside_since = None;
                return false;
            }
            let since = *self.inside_since.get_or_insert(t);
            if b.hold_time <= 0.0 {
                return v.abs() <= b.v_tolerance;
            }
            t - since >= b.hold_time - tol && self.drift(t, b.hold_time, tol).abs() <= b.v_tolerance
        }
    }

    /// xorshift64*: uniform in [0, 1).
    fn uniform(state: &mut u64) -> f64 {
        *state ^= *state >> 12;
        *state ^= *state << 25;
        *state ^= *state >> 27;
        (state.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }

    /// The monitor's flag equals the summed one at every sample: limit cycles and creeps
    /// near `vTolerance` at 1 kHz and with a full ring (10 kHz), restarts, restored
    /// monitors (halves to rebuild), a time that goes back, positions beyond the summable
    /// range, and tolerances set to the summed drift itself and one ulp either side (where
    /// only the sum can decide). The sums decide almost every window.
    #[test]
    fn the_flag_is_the_summed_one() {
        let mut rng = 0x9e37_79b9_7f4a_7c15u64;
        let (mut samples, mut windows) = (0u32, 0u32);
        let (mut summed_total, mut at_the_drift, mut at_the_drift_summed) = (0u32, 0u32, 0u32);
        for case in 0..40 {
            // the last: times on a binary grid with no tolerance, so that entries fall
            // exactly on the window's bounds
            let (period, hold_time, tol) = [
                (1e-3, 0.1, 1e-7),
                (1e-3, 0.05, 1e-7),
                (1e-3, 0.0, 1e-7),
                (1e-4, 0.1, 1e-7),
                (0.0009765625, 0.0625, 0.0),
            ][case % 5];
            let mut m = InPositionMonitor::default();
            let mut oracle = Summed::default();
            let (amplitude, creep) = (2e-4 * uniform(&mut rng), 8e-3 * uniform(&mut rng));
            let offset = if case == 8 { 5000.0 } else { 0.1 };
            let mut t = 0.0;
            for k in 0..1500 {
                t += period;
                if k == 700 && case % 3 == 1 {
                    t -= 3.0 * period; // a sample instant before the last one
                }
                if k % 400 == 399 {
                    m.restart();
                    oracle = Summed::default();
                }
                if k % 250 == 100 {
                    m.halves = Halves::default(); // as serde restores it
                }
                let x = offset
                    + amplitude * (2.0 * std::f64::consts::PI * 45.0 * t).sin()
                    + creep * (t % 0.3)
                    + 1e-6 * (uniform(&mut rng) - 0.5);
                let mut b = Bands { x_tolerance: 1e-3, v_tolerance: 5e-3 * uniform(&mut rng) + 1e-4, hold_time };
                if hold_time > 0.0 && k % 7 == 0 {
                    // exactly at the summed drift of this sample (and one ulp either side)
                    let mut o = Summed { history: oracle.history.clone(), inside_since: oracle.inside_since };
                    let spacing = hold_time / (RING - 1) as f64;
                    if o.history.last().is_none_or(|&(last, _)| t - last >= spacing) {
                        o.history.push((t, x));
                    }
                    let d = o.drift(t, hold_time, tol).abs();
                    b.v_tolerance = match k % 3 {
                        0 => d,
                        1 => f64::from_bits(d.to_bits() + 1),
                        _ => f64::from_bits(d.to_bits().saturating_sub(1)),
                    };
                }
                let before = m.summed.get();
                let flag = m.update(t, x, offset - x, 0.0, &b, tol);
                assert_eq!(flag, oracle.update(t, x, offset - x, 0.0, &b, tol), "case {case}, k = {k}");
                samples += 1;
                if hold_time > 0.0 && m.inside_since.is_some_and(|s| t - s >= hold_time - tol) {
                    windows += 1;
                    let summed = m.summed.get() > before;
                    if k % 7 == 0 {
                        at_the_drift += 1;
                        at_the_drift_summed += u32::from(summed);
                    } else if summed && offset < SUMMABLE {
                        summed_total += 1;
                    }
                }
            }
        }
        assert!(samples == 60_000 && windows > 10_000, "{samples} samples, {windows} windows");
        // apart from the tolerances on the drift itself and the unsummable positions, only
        // rebuilds that fail (the time that went back) and nothing else are summed
        assert!(summed_total < windows / 100, "{summed_total} of {windows} windows summed");
        // where the tolerance is the summed drift, the bound cannot decide (with a window
        // of n2 = n1 = 0 the drift is 0 and needs no sum)
        assert!(at_the_drift_summed > at_the_drift * 9 / 10, "{at_the_drift_summed} of {at_the_drift} summed");
    }
}
