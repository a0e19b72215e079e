//! Supply pressure seen by the supply paths of both valves.
//!
//! Section 3.5.1 models the reservoir-fed supply as a straight line falling from
//! its initial value, p_s = p_s0 - k_ps t. Here t is the time since the plant's
//! start time. The line is clamped at the exhaust pressure so that a long run
//! cannot produce a "supply" below atmosphere (or a negative one).

/// Supply pressure (Pa abs) `elapsed` seconds after the plant's start.
#[inline]
pub fn supply_pressure(p0: f64, rate: f64, p_exhaust: f64, elapsed: f64) -> f64 {
    (p0 - rate * elapsed).max(p_exhaust)
}

/// Elapsed time at which the falling line meets the exhaust-pressure clamp (a kink the
/// integrator treats as a breakpoint), or `None` if it never does after the start.
#[inline]
pub fn clamp_elapsed_time(p0: f64, rate: f64, p_exhaust: f64) -> Option<f64> {
    if rate > 0.0 && p0 > p_exhaust {
        Some((p0 - p_exhaust) / rate)
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_then_clamped() {
        let (p0, k, pe) = (6.5e5, 0.17e5, 1.0e5);
        assert_eq!(supply_pressure(p0, k, pe, 0.0), p0);
        assert!((supply_pressure(p0, k, pe, 1.0) - 6.33e5).abs() < 1e-6);
        let tc = clamp_elapsed_time(p0, k, pe).unwrap();
        assert!((supply_pressure(p0, k, pe, tc) - pe).abs() < 1e-6);
        assert_eq!(supply_pressure(p0, k, pe, tc + 100.0), pe);
        assert_eq!(clamp_elapsed_time(p0, 0.0, pe), None);
    }
}
