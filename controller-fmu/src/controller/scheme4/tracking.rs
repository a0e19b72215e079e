//! Tracking, at every sample before any decision: the position estimate inside the
//! quantisation interval of the reading, the velocity's sign history (the model's reversed
//! friction), how long the piston has been at rest, and the supply pressure (read once, at
//! the first sample, if the chambers show it).

use model_description::range::FmtValue;
use pneumatics::supply;
use serde::{Deserialize, Serialize};

use super::model::{ActuatorModel, ModelParams, ModelState};
use super::tuning::{POSITION_RESOLUTION, SUPPLY_READING_MAX};

/// What the readings have told so far.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Tracker {
    pub(super) started: bool,
    /// Position estimate inside the quantisation interval of the reading, m.
    pub(super) x_est: f64,
    pub(super) v_prev: f64,
    pub(super) t_prev: f64,
    /// The velocity has changed sign at least once.
    pub(super) reversed: bool,
    pub(super) last_vsign: f64,
    /// Supply pressure at `t_supply0`, Pa.
    pub(super) supply0: f64,
    pub(super) t_supply0: f64,
    /// Samples in a row with a zero velocity reading.
    pub(super) rest_samples: u32,
}

impl Tracker {
    /// Before the first sample: the supply at `scheme4.model.p_supply`.
    pub fn new(model: &ModelParams) -> Self {
        Tracker {
            started: false,
            x_est: 0.0,
            v_prev: 0.0,
            t_prev: 0.0,
            reversed: false,
            last_vsign: 0.0,
            supply0: model.supply_pressure,
            t_supply0: 0.0,
            rest_samples: 0,
        }
    }

    /// The position estimate (sub-count), m.
    pub fn position(&self) -> f64 {
        self.x_est
    }

    /// Samples in a row at rest.
    pub fn rest_samples(&self) -> u32 {
        self.rest_samples
    }

    /// The supply pressure expected at `t`: the estimate falling at `scheme4.model.k_supply`,
    /// never below the exhaust pressure.
    pub fn supply_at(&self, model: &ModelParams, t: f64) -> f64 {
        supply::supply_pressure(self.supply0, model.supply_rate, model.exhaust_pressure, t - self.t_supply0)
    }

    /// The model state of the readings `v, p1, p2` at the estimate; stuck if at rest and
    /// held.
    pub fn state(&self, model: &ActuatorModel, v: f64, p1: f64, p2: f64) -> ModelState {
        let mut s =
            ModelState { x: self.x_est, v, p1, p2, stuck: false, reversed: self.reversed, last_dir: self.last_vsign };
        s.stuck = v == 0.0 && model.holds(&s);
        s
    }

    /// Readings within what the model can describe: pressures from 0 to four times the
    /// supply, speeds up to 10 m/s, positions within a stroke of the cylinder.
    pub fn plausible(model: &ModelParams, x: f64, v: f64, p1: f64, p2: f64) -> bool {
        let p_max = 4.0 * model.supply_pressure;
        let l = model.stroke;
        (0.0..=p_max).contains(&p1) && (0.0..=p_max).contains(&p2) && v.abs() <= 10.0 && x >= -l && x <= 2.0 * l
    }

    /// The readings of the sample at `t`: position estimate, velocity sign history, supply
    /// estimate, rest detection.
    pub fn track(&mut self, model: &ModelParams, t: f64, x: f64, v: f64, p1: f64, p2: f64) {
        let q = POSITION_RESOLUTION;
        if !self.started {
            self.started = true;
            self.x_est = x;
            // Closed mode at the start: both chambers read the supply pressure.
            let p = p1.max(p2);
            if (p1 - p2).abs() < 0.1e5
                && v == 0.0
                && p > model.exhaust_pressure
                && p < SUPPLY_READING_MAX * model.supply_pressure
            {
                self.supply0 = p1.max(p2);
            }
            self.t_supply0 = t;
        } else {
            self.x_est += 0.5 * (self.v_prev + v) * (t - self.t_prev);
        }
        // The true position lies within half a count of the reading.
        self.x_est = self.x_est.clamp(x - 0.5 * q, x + 0.5 * q);
        self.v_prev = v;
        self.t_prev = t;
        if v != 0.0 {
            let sg = v.signum();
            if self.last_vsign != 0.0 && sg != self.last_vsign {
                self.reversed = true;
            }
            self.last_vsign = sg;
            self.rest_samples = 0;
        } else {
            self.rest_samples = self.rest_samples.saturating_add(1);
        }
    }

    /// Has the first sample been tracked?
    pub fn started(&self) -> bool {
        self.started
    }

    /// Checks a tracker restored from an FMU state at `time` with the model parameters
    /// `model`: finite numbers, a sign that is a sign, instants no later than `time` (both
    /// 0 before the first sample), a supply estimate the first sample can have read.
    pub fn check_restored(&self, model: &ModelParams, time: f64) -> Result<(), String> {
        if ![-1.0, 0.0, 1.0].contains(&self.last_vsign) {
            return Err(format!("its last velocity sign {} is not one of the allowed -1, 0, +1", self.last_vsign));
        }
        for (what, x) in [
            ("position estimate", self.x_est),
            ("last sampled velocity", self.v_prev),
            ("last sample instant", self.t_prev),
            ("supply estimate's instant", self.t_supply0),
        ] {
            if !x.is_finite() {
                return Err(format!("its {what} {x} is not a finite number"));
            }
        }
        // (before the first sample both are 0, whatever the start time)
        for (what, t) in [("last sample instant", self.t_prev), ("supply estimate's instant", self.t_supply0)] {
            if self.started && t > time {
                return Err(format!("its {what} {t} s is after the time {time} s (allowed: up to it)"));
            }
        }
        // The supply the first sample read (closed mode), or the parameter.
        let (lo, hi) = (model.exhaust_pressure, SUPPLY_READING_MAX * model.supply_pressure);
        if self.supply0 != model.supply_pressure && !(self.supply0 > lo && self.supply0 < hi) {
            return Err(format!(
                "its supply estimate {} Pa is outside the allowed range ({lo}, {hi}) Pa (above scheme4.model.p_exhaust, below {SUPPLY_READING_MAX} scheme4.model.p_supply), and is not scheme4.model.p_supply",
                FmtValue(self.supply0)
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_estimate_stays_within_half_a_count_and_the_supply_is_read_in_the_closed_mode() {
        let m = ModelParams::default();
        let mut tr = Tracker::new(&m);
        tr.track(&m, 0.0, 0.1, 0.0, 6.0e5, 6.0e5);
        assert_eq!((tr.position(), tr.supply_at(&m, 0.0)), (0.1, 6.0e5));
        // integrated velocity, clamped to the reading's interval
        tr.track(&m, 1e-3, 0.1, 1.0, 6.0e5, 5.0e5);
        assert_eq!(tr.position(), 0.1 + 0.5 * POSITION_RESOLUTION);
        assert!(tr.supply_at(&m, 1e3) == m.exhaust_pressure, "never below the exhaust");
        tr.track(&m, 2e-3, 0.1, -1.0, 6.0e5, 5.0e5);
        assert!(tr.reversed && tr.rest_samples() == 0);
        tr.check_restored(&m, 2e-3).expect("as tracking left it");
        let e = Tracker { t_prev: 1.0, ..tr.clone() }.check_restored(&m, 2e-3).unwrap_err();
        assert!(e.contains("last sample instant 1 s is after the time"), "{e}");
    }
}
