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
}

impl Default for InPositionMonitor {
    fn default() -> Self {
        InPositionMonitor { times: vec![0.0; RING], positions: vec![0.0; RING], head: 0, len: 0, inside_since: None }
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
        self.drift(t, b.hold_time, tol).abs() <= b.v_tolerance
    }

    fn record(&mut self, t: f64, x: f64, hold_time: f64) {
        let spacing = hold_time / (RING - 1) as f64;
        if self.len > 0 && t - self.times[self.head] < spacing {
            return;
        }
        self.head = (self.head + 1) % RING;
        self.times[self.head] = t;
        self.positions[self.head] = x;
        self.len = (self.len + 1).min(RING);
    }

    /// Mean position over the second half of the window ending at `t` minus the mean
    /// over its first half, divided by half the window, m/s.
    fn drift(&self, t: f64, window: f64, tol: f64) -> f64 {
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
}
