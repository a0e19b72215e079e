//! The controller's own sample clock.
//!
//! Instants are `anchor + k * period` with an integer `k`, never a running sum, so they do
//! not drift with float accumulation however many samples pass or however the caller
//! chops time. The clock is re-anchored (new anchor = the instant just processed, `k = 1`
//! next) whenever the mode, and with it the period, changes (section 5.2: 200 Hz in mode
//! 1, 1 kHz in mode 2).

use model_description::range::FmtValue;
use serde::{Deserialize, Serialize};

/// Relative tolerance (as a fraction of the current sample period) used to decide whether
/// a sample instant lies on a communication point: 1e-4 of a period is 100 ns at 1 kHz and
/// 500 ns at 200 Hz. That is large against the rounding of a master's accumulated time
/// (t += h over 1e6 steps of 1 ms is typically off by 1e-10 s), and small against any
/// communication step the plant accepts (>= 10 us), so it only ever moves an instant that
/// is meant to coincide with a communication point.
pub const REL_TOL: f64 = 1e-4;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) struct SampleClock {
    anchor: f64,
    period: f64,
    next_k: u64,
}

impl SampleClock {
    pub(crate) fn new(start: f64, period: f64) -> Self {
        SampleClock { anchor: start, period, next_k: 0 }
    }

    /// The next instant not yet processed.
    pub(crate) fn next_instant(&self) -> f64 {
        self.anchor + self.next_k as f64 * self.period
    }

    pub(crate) fn period(&self) -> f64 {
        self.period
    }

    /// Absolute tolerance around time `t`: the relative tolerance on the period plus a few
    /// ulps of `t` itself.
    pub(crate) fn tolerance(&self, t: f64) -> f64 {
        REL_TOL * self.period + 4.0 * f64::EPSILON * t.abs()
    }

    /// Is the next instant strictly before `end` (by more than the tolerance)? An instant
    /// within the tolerance of `end` belongs to the call that starts at `end`.
    pub(crate) fn due_before(&self, end: f64) -> bool {
        self.next_instant() < end - self.tolerance(end)
    }

    pub(crate) fn advance(&mut self) {
        self.next_k = self.next_k.saturating_add(1);
    }

    /// Start a new grid at `at` (the instant just processed) with `period`.
    pub(crate) fn reanchor(&mut self, at: f64, period: f64) {
        self.anchor = at;
        self.period = period;
        self.next_k = 1;
    }

    /// Checks a clock restored from an FMU state against what [`Controller::step`] leaves
    /// behind at `time` (the end of the last call): the `period` of the current mode
    /// exactly (not an edited one, which would make the next call sample at it), a finite
    /// anchor no later than `time`, and a next instant that is not due yet (up to the
    /// tolerance) and at most one period ahead.
    ///
    /// [`Controller::step`]: super::Controller::step
    pub(crate) fn check_restored(&self, period: f64, time: f64) -> Result<(), String> {
        if self.period.to_bits() != period.to_bits() {
            return Err(format!(
                "its sample clock period {} s is not the period {} s of its mode's sampling rate (allowed: exactly that)",
                FmtValue(self.period),
                FmtValue(period)
            ));
        }
        let tol = self.tolerance(time);
        if !(self.anchor.is_finite() && self.anchor <= time + tol) {
            return Err(format!(
                "its sample clock anchor {} s is not a finite time up to the time {} s",
                FmtValue(self.anchor),
                FmtValue(time)
            ));
        }
        let next = self.next_instant();
        if !(next >= time - 2.0 * tol && next <= time + period + 2.0 * tol) {
            return Err(format!(
                "its next sample instant {} s (anchor {} s + {} periods) is not within one period {} s after the time {} s",
                FmtValue(next),
                FmtValue(self.anchor),
                self.next_k,
                FmtValue(period),
                FmtValue(time)
            ));
        }
        Ok(())
    }

    /// If the caller's time jumped past unprocessed instants (a gap between calls, or a
    /// first call after the start time), drop the ones lagging `t` by more than half a
    /// period; an instant lagging by less (only float rounding can cause that between
    /// contiguous calls) is kept and processed at `t`.
    pub(crate) fn drop_missed(&mut self, t: f64) {
        let threshold = t - self.tolerance(t) - 0.5 * self.period;
        if self.next_instant() >= threshold {
            return;
        }
        let kf = ((threshold - self.anchor) / self.period).ceil();
        let mut k = if kf >= u64::MAX as f64 {
            u64::MAX
        } else if kf > 0.0 {
            kf as u64
        } else {
            0
        };
        k = k.max(self.next_k);
        // Correct the rounding of the division by at most a few steps.
        for _ in 0..4 {
            if k < u64::MAX && self.anchor + k as f64 * self.period < threshold {
                k += 1;
            }
        }
        for _ in 0..4 {
            if k > self.next_k && self.anchor + (k - 1) as f64 * self.period >= threshold {
                k -= 1;
            }
        }
        self.next_k = k;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn instants_are_anchor_plus_k_period() {
        let mut c = SampleClock::new(0.0, 1e-3);
        for _ in 0..1_000_000 {
            c.advance();
        }
        // 1e6 * 1e-3 computed as one product: exactly 1000.
        assert_eq!(c.next_instant(), 1000.0);
    }

    #[test]
    fn drop_missed_skips_to_first_instant_at_or_after_t() {
        let mut c = SampleClock::new(0.0, 1e-3);
        c.drop_missed(0.0107);
        assert!((c.next_instant() - 0.011).abs() < 1e-12, "{}", c.next_instant());
        let mut c = SampleClock::new(0.0, 1e-3);
        c.drop_missed(0.0103);
        assert!((c.next_instant() - 0.010).abs() < 1e-12, "{}", c.next_instant());
        // lag below half a period is kept
        let mut c = SampleClock::new(0.0, 1e-3);
        c.drop_missed(0.0004);
        assert_eq!(c.next_instant(), 0.0);
    }

    #[test]
    fn instant_within_tolerance_of_end_is_not_due() {
        let c = SampleClock::new(0.0, 1e-3);
        assert!(!c.due_before(1e-12));
        assert!(c.due_before(1e-6));
    }
}
