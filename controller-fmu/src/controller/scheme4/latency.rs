//! The command latency, measured: when the valves really receive a command, relative to
//! the end of the call that decided it.
//!
//! A master passes a controller's output on at some communication point, and which one is
//! the master's choice: Jacobi coupling hands it to the plant at the end of the controller's
//! call, Gauss-Seidel (controller first) at its start, and a plant stepped first shows the
//! controller readings one step ahead. Scheme 4 does not assume either: every command
//! change it sends has an expected effect time (the end of the call plus the valve delay of
//! its account), and the chamber of a valve that changed shows the change as a kink in its
//! pressure. The kink's time is the intersection of two lines, fitted to the readings
//! before and after it, outside a guard around the expected time; its lead or lag on the
//! expected time is the latency the account misses. The estimate is the mean of the
//! measured ones (the first one alone), and the predictions and the account use it from
//! then on.

use serde::{Deserialize, Serialize};

use super::tuning::{LATENCY_FIT, LATENCY_GUARD, LATENCY_ISOLATION, LATENCY_MAX, LATENCY_MIN_KINK, LATENCY_REFINE};

/// Readings remembered, one per communication point.
const READINGS: usize = 24;
/// Expected kinks remembered.
const EXPECTED: usize = 4;

/// The latency estimate and what it is measured from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Latency {
    /// Estimated lag of the valves' receipt of a command on the end of the call that
    /// decided it, s (negative: before it).
    offset: f64,
    /// Kinks measured so far.
    measured: u32,
    /// Sum of the measured lags, s.
    sum: f64,
    /// Readings at communication points: times (in order) and chamber pressures.
    times: [f64; READINGS],
    pressures: [[f64; 2]; READINGS],
    len: usize,
    /// Expected kinks: effect time with no lag, and the chambers whose valve changed.
    expected: [f64; EXPECTED],
    chambers: [[bool; 2]; EXPECTED],
    pending: usize,
    /// Unlagged effect time of the latest change sent (-inf before any).
    last_change: f64,
}

impl Default for Latency {
    fn default() -> Self {
        Latency {
            offset: 0.0,
            measured: 0,
            sum: 0.0,
            times: [0.0; READINGS],
            pressures: [[0.0; 2]; READINGS],
            len: 0,
            expected: [0.0; EXPECTED],
            chambers: [[false; 2]; EXPECTED],
            pending: 0,
            last_change: f64::NEG_INFINITY,
        }
    }
}

impl Latency {
    /// The estimated lag of the valves' receipt of a command on the end of its call, in
    /// whole communication steps of `step` (a master passes an output on at communication
    /// points only), s.
    pub fn offset(&self, step: f64) -> f64 {
        if step > 0.0 {
            (self.offset / step).round() * step
        } else {
            self.offset
        }
    }

    /// A command change reaches the valves, by the account, at `effect` (its effect time
    /// with no lag: the end of the call plus the valve delay); `chambers`: whose valve
    /// changed. Changes closer together than the isolation are not measured (their kinks
    /// overlap).
    pub fn expect(&mut self, effect: f64, chambers: [bool; 2]) {
        let crowded = effect - self.last_change < LATENCY_ISOLATION;
        self.last_change = self.last_change.max(effect);
        if crowded {
            // the previous kink is not alone either
            while self.pending > 0 && self.expected[self.pending - 1] > effect - LATENCY_ISOLATION {
                self.pending -= 1;
            }
            return;
        }
        if self.pending == EXPECTED {
            self.drop_expected(0);
        }
        self.expected[self.pending] = effect;
        self.chambers[self.pending] = chambers;
        self.pending += 1;
    }

    /// The readings `p1, p2` of the communication point `t` (repeated calls within one
    /// communication step carry the same readings: only the first counts); measures every
    /// expected kink whose readings are all in.
    pub fn reading(&mut self, t: f64, p1: f64, p2: f64) {
        if self.len > 0 && t <= self.times[self.len - 1] + 1e-12 {
            return;
        }
        if self.len == READINGS {
            self.times.copy_within(1.., 0);
            self.pressures.copy_within(1.., 0);
            self.len -= 1;
        }
        self.times[self.len] = t;
        self.pressures[self.len] = [p1, p2];
        self.len += 1;
        while self.pending > 0 {
            let te = self.expected[0] + self.offset;
            // the fit after the kink needs LATENCY_FIT readings past the guard, and the
            // isolation keeps the next change out of them
            let after = self.times[..self.len].iter().filter(|&&tt| tt >= te + LATENCY_GUARD).count();
            if after < LATENCY_FIT && t < te + LATENCY_ISOLATION {
                break;
            }
            let (effect, chambers) = (self.expected[0], self.chambers[0]);
            self.drop_expected(0);
            if let Some(lag) = self.kink(effect, chambers) {
                self.measured = self.measured.saturating_add(1);
                self.sum += lag;
                self.offset = (self.sum / f64::from(self.measured)).clamp(-LATENCY_MAX, LATENCY_MAX);
            }
        }
    }

    fn drop_expected(&mut self, i: usize) {
        self.expected.copy_within(i + 1..self.pending, i);
        self.chambers.copy_within(i + 1..self.pending, i);
        self.pending -= 1;
    }

    /// The lag of the kink expected at `effect` (unlagged) on the pressures of `chambers`:
    /// found outside the guard around the expected time, then refined with lines fitted
    /// outside a narrower guard around that first estimate (the pressures curve after a
    /// switch: the closer the lines, the smaller the bias of their intersection).
    fn kink(&self, effect: f64, chambers: [bool; 2]) -> Option<f64> {
        let first = self.intersect(effect + self.offset, LATENCY_GUARD, chambers)?;
        let refined = self.intersect(first, LATENCY_REFINE, chambers)?;
        ((refined - first).abs() <= LATENCY_REFINE).then_some(refined - effect)
    }

    /// The time of a kink within `guard` of `te` on the pressures of `chambers`: the mean
    /// intersection of lines fitted to the readings before and after that interval, over the
    /// chambers whose pressure rate changes clearly.
    fn intersect(&self, te: f64, guard: f64, chambers: [bool; 2]) -> Option<f64> {
        let times = &self.times[..self.len];
        let before_end = times.iter().rposition(|&t| t <= te - guard)?;
        let after_start = times.iter().position(|&t| t >= te + guard)?;
        if before_end + 1 < LATENCY_FIT || after_start + LATENCY_FIT > self.len {
            return None;
        }
        let before = before_end + 1 - LATENCY_FIT..before_end + 1;
        let after = after_start..after_start + LATENCY_FIT;
        let (mut sum, mut n) = (0.0, 0u32);
        for c in (0..2).filter(|&c| chambers[c]) {
            let (a1, b1) = self.line(before.clone(), c);
            let (a2, b2) = self.line(after.clone(), c);
            if (b2 - b1).abs() < LATENCY_MIN_KINK {
                continue;
            }
            let t_kink = (a1 - a2) / (b2 - b1);
            if (t_kink - te).abs() <= guard {
                sum += t_kink;
                n += 1;
            }
        }
        (n > 0).then(|| sum / f64::from(n))
    }

    /// Least-squares line p = a + b t through the readings `range` of chamber `c`.
    fn line(&self, range: std::ops::Range<usize>, c: usize) -> (f64, f64) {
        let n = range.len() as f64;
        let t0 = self.times[range.start];
        let (mut st, mut sp, mut stt, mut stp) = (0.0, 0.0, 0.0, 0.0);
        for i in range {
            let (t, p) = (self.times[i] - t0, self.pressures[i][c]);
            st += t;
            sp += p;
            stt += t * t;
            stp += t * p;
        }
        let b = (n * stp - st * sp) / (n * stt - st * st);
        let a = (sp - b * st) / n;
        (a - b * t0, b)
    }

    /// Checks an estimate restored from an FMU state at `time`: a finite offset within
    /// [-LATENCY_MAX, LATENCY_MAX] that is the mean of the measured lags, finite readings
    /// in order up to `time`, finite expected kinks, the counts within their arrays.
    pub fn check_restored(&self, time: f64) -> Result<(), String> {
        if !(self.offset.is_finite() && self.offset.abs() <= LATENCY_MAX) {
            return Err(format!(
                "its command latency {} s is outside the allowed range [-{LATENCY_MAX}, {LATENCY_MAX}] s",
                self.offset
            ));
        }
        let mean = if self.measured == 0 { 0.0 } else { self.sum / f64::from(self.measured) };
        if !self.sum.is_finite() || mean.clamp(-LATENCY_MAX, LATENCY_MAX).to_bits() != self.offset.to_bits() {
            return Err(format!(
                "its command latency {} s is not the mean of its {} measured lags (sum {} s)",
                self.offset, self.measured, self.sum
            ));
        }
        let times = self.times.get(..self.len).ok_or_else(|| {
            format!("its latency readings count {} is outside the allowed range [0, {READINGS}]", self.len)
        })?;
        if times.iter().any(|t| !(t.is_finite() && *t <= time + 1e-9)) || times.windows(2).any(|w| w[0] >= w[1]) {
            return Err(format!(
                "its latency readings' times {times:?} s are not finite, ascending and up to {time} s"
            ));
        }
        if self.pressures[..self.len].iter().flatten().any(|p| !p.is_finite()) {
            return Err("its latency readings hold a pressure that is not a finite number".into());
        }
        let expected = self.expected.get(..self.pending).ok_or_else(|| {
            format!("its expected kinks count {} is outside the allowed range [0, {EXPECTED}]", self.pending)
        })?;
        if expected.iter().any(|t| !t.is_finite()) || self.last_change.is_nan() {
            return Err(format!("its expected kinks {expected:?} s are not finite times"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Readings every `dt` of a chamber whose pressure rate changes from -2e6 to +8e6 Pa/s
    /// (and the other's from 1e6 to -3e6) at `kink`.
    fn feed(l: &mut Latency, dt: f64, kink: f64, until: f64) {
        let mut t = 0.0;
        while t <= until + 1e-12 {
            let p1 = 4e5 + if t < kink { -2e6 * (t - kink) } else { 8e6 * (t - kink) };
            let p2 = 3e5 + if t < kink { 1e6 * (t - kink) } else { -3e6 * (t - kink) };
            l.reading(t, p1, p2);
            t += dt;
        }
    }

    #[test]
    fn a_kink_earlier_or_later_than_the_account_is_measured_as_its_lag() {
        for (dt, lag) in [(1e-3, 0.0), (1e-3, -1e-3), (1e-3, 0.6e-3), (2e-3, -2e-3), (0.5e-3, -0.5e-3)] {
            let mut l = Latency::default();
            l.expect(0.030, [true, false]);
            feed(&mut l, dt, 0.030 + lag, 0.060);
            assert_eq!(l.measured, 1, "dt {dt} lag {lag}");
            assert!((l.offset - lag).abs() < 1e-9, "dt {dt}: lag {lag} measured {}", l.offset);
            // in whole communication steps
            assert!((l.offset(dt) - (lag / dt).round() * dt).abs() < 1e-12);
            l.check_restored(0.06).expect("as measured");
        }
    }

    #[test]
    fn crowded_or_faint_kinks_are_not_measured() {
        let mut l = Latency::default();
        l.expect(0.030, [true, false]);
        l.expect(0.032, [false, true]);
        feed(&mut l, 1e-3, 0.031, 0.060);
        assert_eq!(l.measured, 0);
        let mut l = Latency::default();
        l.expect(0.030, [true, true]);
        let mut t = 0.0;
        while t < 0.06 {
            l.reading(t, 4e5 + 1e3 * t, 3e5);
            t += 1e-3;
        }
        assert_eq!((l.measured, l.offset), (0, 0.0));
    }

    #[test]
    fn a_restored_estimate_that_readings_cannot_produce_is_refused() {
        let mut l = Latency::default();
        l.expect(0.030, [true, false]);
        feed(&mut l, 1e-3, 0.029, 0.060);
        type Edit = fn(&mut Latency);
        let edits: [(Edit, &str); 5] = [
            (|l| l.offset = f64::NAN, "command latency NaN s is outside"),
            (|l| l.offset = 0.5e-3, "not the mean of its 1 measured lags"),
            (|l| l.len = READINGS + 1, "readings count 25 is outside"),
            (|l| l.times[3] = l.times[2], "not finite, ascending"),
            (|l| l.pending = EXPECTED + 1, "expected kinks count 5"),
        ];
        for (edit, needle) in edits {
            let mut c = l.clone();
            edit(&mut c);
            let e = c.check_restored(0.06).unwrap_err();
            assert!(e.contains(needle), "{needle:?} not in {e}");
        }
    }
}
