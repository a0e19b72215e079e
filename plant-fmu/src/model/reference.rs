//! Reference solutions for accuracy studies (docs/performance.md): classical fixed-step
//! Runge-Kutta 4 over exactly the same hybrid model as [`super::integrator::advance`].
//!
//! It reuses the plant's right-hand side, guard, event handler, breakpoints and
//! projection (the [`HybridSystem`] implementation of the model core) and only swaps the
//! stepping: a fixed step `h` instead of the adaptive embedded pair. The hybrid
//! handling mirrors `advance` one to one:
//! * scheduled breakpoints (valve switch instants, the supply clamp kink, the end of the
//!   call) are hit exactly by clipping the step that would pass them, merging those
//!   within [`MERGE_TOLERANCE`] of each other as `advance` does;
//! * a state event (guard < 0 at the end of a step) is bracketed by bisection on the step
//!   length, re-integrating from the step start with one RK4 step, down to
//!   [`EVENT_TIME_TOLERANCE`] (plain bisection: the reference values robustness over
//!   speed); the state just past the crossing goes to the event handler.
//!
//! With h = 1 us the local error of RK4 (O(h^5)) is far below anything the adaptive
//! integrator is asked for, so the result serves as the "true" trajectory; running it
//! again at h/2 measures how true it is. Coarser steps give the fixed-step cost of a
//! given accuracy for comparison with the adaptive method. Not used by the FMU.

use super::integrator::{HybridSystem, IntegrationError, Stats, EVENT_TIME_TOLERANCE, MERGE_TOLERANCE};
use super::Plant;

/// One classical RK4 step of size `h` from (t, y).
pub fn rk4_step<S: HybridSystem<N>, const N: usize>(sys: &S, t: f64, y: &[f64; N], h: f64) -> [f64; N] {
    let shifted = |k: &[f64; N], c: f64| {
        let mut ys = *y;
        for i in 0..N {
            ys[i] += c * h * k[i];
        }
        ys
    };
    let k1 = sys.rhs(t, y);
    let k2 = sys.rhs(t + 0.5 * h, &shifted(&k1, 0.5));
    let k3 = sys.rhs(t + 0.5 * h, &shifted(&k2, 0.5));
    let k4 = sys.rhs(t + h, &shifted(&k3, 1.0));
    let mut out = *y;
    for i in 0..N {
        out[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    out
}

fn all_finite<const N: usize>(y: &[f64; N]) -> bool {
    y.iter().all(|v| v.is_finite())
}

/// Advance (t, y) of `sys` to exactly `t_end` with fixed RK4 steps of `h` (clipped at
/// breakpoints), locating state events by bisection. `stats.accepted` counts RK4 steps.
pub fn advance_rk4<S: HybridSystem<N>, const N: usize>(
    sys: &mut S,
    t: &mut f64,
    y: &mut [f64; N],
    h: f64,
    t_end: f64,
) -> Result<Stats, IntegrationError> {
    let fail = |message: String, time: f64| Err(IntegrationError { message, time });
    if !(h.is_finite() && h > 0.0) {
        return fail(format!("reference step {h} must be finite and > 0"), *t);
    }
    if !t_end.is_finite() || t_end < *t {
        return fail(format!("bad end time {t_end}"), *t);
    }
    let mut stats = Stats::default();
    loop {
        let merge = MERGE_TOLERANCE * t.abs().max(1.0);
        sys.apply_due(*t, y);
        let next = sys.next_breakpoint(*t);
        if next <= *t + merge {
            sys.apply_due(next, y);
        }
        if sys.guard(*t, y) < 0.0 {
            stats.events += 1;
            sys.on_event(*t, y);
            sys.project(y);
        }
        if *t >= t_end {
            break;
        }
        let t_bp = sys.next_breakpoint(*t);
        let t_bp = if t_bp >= t_end - merge { t_end } else { t_bp };
        let (step, t_new) = if *t + h >= t_bp - merge { (t_bp - *t, t_bp) } else { (h, *t + h) };
        let mut y_new = rk4_step(sys, *t, y, step);
        sys.project(&mut y_new);
        stats.accepted += 1;
        if sys.guard(t_new, &y_new) < 0.0 {
            // Bisect the step length; keep the state just past the crossing.
            let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
            let (mut t_hi, mut y_hi) = (t_new, y_new);
            while (hi - lo) * step > EVENT_TIME_TOLERANCE {
                let mid = 0.5 * (lo + hi);
                let mut ym = rk4_step(sys, *t, y, mid * step);
                sys.project(&mut ym);
                let tm = *t + mid * step;
                if !all_finite(&ym) || sys.guard(tm, &ym) < 0.0 {
                    hi = mid;
                    t_hi = tm;
                    y_hi = ym;
                } else {
                    lo = mid;
                }
            }
            *t = t_hi;
            *y = y_hi;
            stats.events += 1;
            sys.on_event(*t, y);
            sys.project(y);
        } else {
            *t = t_new;
            *y = y_new;
        }
        if !all_finite(y) {
            return fail(format!("state became non-finite (RK4 step {h} s unstable?)"), *t);
        }
    }
    Ok(stats)
}

impl Plant {
    /// As [`Plant::advance_with_stats`], but integrated by [`advance_rk4`] with fixed step
    /// `h` instead of the adaptive integrator (the solver settings and memory are not used
    /// or changed). On error the plant is left unchanged.
    pub fn advance_reference(&mut self, t_end: f64, h: f64) -> Result<Stats, IntegrationError> {
        if t_end == self.time {
            return Ok(Stats::default());
        }
        let mut core = self.core.clone();
        let (mut t, mut y) = (self.time, self.state);
        let stats = advance_rk4(&mut core, &mut t, &mut y, h, t_end)?;
        self.core = core;
        self.time = t;
        self.state = y;
        Ok(stats)
    }
}

#[cfg(test)]
mod tests {
    use super::super::PlantParams;
    use super::*;

    #[test]
    fn rk4_matches_the_adaptive_integrator_on_a_short_move() {
        // 0.2 s of a move toward +x: both integrators must agree far below 1 um.
        let params = PlantParams { tolerance: 1e-10, ..PlantParams::default() };
        let mut a = Plant::new(params.clone(), 0.0).unwrap();
        let mut b = Plant::new(params, 0.0).unwrap();
        a.command_valves(false, true);
        b.command_valves(false, true);
        for k in 1..=200 {
            let t = k as f64 * 1e-3;
            a.advance_to(t).unwrap();
            b.advance_reference(t, 2e-6).unwrap();
            assert_eq!(a.time(), b.time());
        }
        let (xa, xb) = (a.outputs().x, b.outputs().x);
        assert!(xa > 0.031, "the piston moved: {xa}");
        assert!((xa - xb).abs() < 1e-7, "{xa} vs {xb}");
        assert_eq!(a.motion(), b.motion());
    }
}
