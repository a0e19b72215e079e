//! Adaptive integration of a hybrid (piecewise smooth) system.
//!
//! Choice: an explicit embedded Runge-Kutta pair with the FSAL property and local
//! extrapolation ([`EmbeddedPair`]: Bogacki-Shampine 3(2), the default, or Dormand-Prince
//! 5(4), parameter `solver.method`) and a standard I-controller on the step size. Reasons: the plant is not stiff with physical parameters (the
//! fastest chamber mode, a few kHz with the default laminar band, sets steps of
//! ~0.3-1 ms), the right-hand side is cheap, and an explicit embedded pair gives
//! tolerance-controlled accuracy that is independent of how the caller splits the
//! interval (the proposed step size is carried over between calls and a step
//! clipped to a call boundary does not shrink it). A fixed sub-step would either
//! be wasteful or make results depend on the communication step.
//!
//! Hybrid handling, all without heap allocation:
//! * Breakpoints known in advance (valve switch instants from the delay line, the
//!   kink of the supply clamp, the end of the call) are hit exactly: a step is
//!   clipped to land on them and discrete changes are applied there.
//! * State events (velocity reversal / stop, end-stop impact, break-away) are
//!   described by one guard function of the current mode that is >= 0 while the
//!   mode is valid. When an accepted step ends with the guard < 0, the crossing is
//!   bracketed by bisection on the step length, re-integrating from the step start
//!   with a single step of the same pair (accurate, because it is shorter than an
//!   accepted step), down to [`EVENT_TIME_TOLERANCE`]. The state just after the
//!   crossing is handed to the system's event handler.
//! * Each call has a bounded number of iterations and a minimum step size; any
//!   non-finite state or an exhausted budget is reported as an error, never a panic.

mod pairs;

pub use pairs::{BogackiShampine32, DormandPrince54};

use serde::{Deserialize, Serialize};
use std::fmt;

/// Width of the final bracket around a state event, s.
pub const EVENT_TIME_TOLERANCE: f64 = 1e-11;
/// Breakpoints and step ends closer together than this (relative to max(|t|, 1): 64 ulps
/// of the time) are merged. Communication points computed by the importer (k h) and valve
/// switch instants computed by the plant (command time + delay) differ by a few ulps;
/// without merging, each such pair costs a full extra step over a sliver of ~1e-16 s.
pub const MERGE_TOLERANCE: f64 = 64.0 * f64::EPSILON;
/// Step-size proposal used for the first step ever.
pub const INITIAL_STEP: f64 = 1e-5;
/// Loop iterations (steps, rejections, events) allowed per call, in addition to
/// [`ITERATIONS_PER_MAX_STEP`] per `max_step` of the interval.
pub const BASE_ITERATION_BUDGET: u64 = 1_000_000;
/// Extra budget per `max_step` of the interval.
pub const ITERATIONS_PER_MAX_STEP: u64 = 200;

/// Integration failure (non-finite state, step-size collapse, exhausted budget, bad time).
#[derive(Clone, Debug, PartialEq)]
pub struct IntegrationError {
    /// What went wrong.
    pub message: String,
    /// Time at which it went wrong, s.
    pub time: f64,
}

impl fmt::Display for IntegrationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "integration failed at t = {} s: {}", self.time, self.message)
    }
}

impl std::error::Error for IntegrationError {}

/// A piecewise smooth system with discrete modes.
pub trait HybridSystem<const N: usize> {
    /// dy/dt in the current mode.
    fn rhs(&self, t: f64, y: &[f64; N]) -> [f64; N];
    /// >= 0 while the current mode is valid; negative once a state event has happened.
    fn guard(&self, t: f64, y: &[f64; N]) -> f64;
    /// Handle a state event at (t, y) (just past the crossing). Must leave the system in
    /// a mode whose guard at (t, y) is >= 0.
    fn on_event(&mut self, t: f64, y: &mut [f64; N]);
    /// Next scheduled discontinuity strictly after `t`, or infinity.
    fn next_breakpoint(&self, t: f64) -> f64;
    /// Apply discrete changes scheduled at or before `t`; `y` is the state at `t`.
    fn apply_due(&mut self, t: f64, y: &[f64; N]);
    /// Typical magnitudes for the absolute part of the error control.
    fn error_scale(&self) -> [f64; N];
    /// Keep the state in its physical domain (e.g. pressures >= 0).
    fn project(&self, y: &mut [f64; N]);
    /// The discrete state [`HybridSystem::rhs`] reads (mode, valve positions, external
    /// inputs), as one value: `rhs` must be a function of `t`, `y`, constants and this key
    /// only, so that two calls with bitwise equal `t`, `y` and equal keys return equal
    /// results. A system makes that hold by construction when its `rhs` can reach no other
    /// discrete state than the key (see the plant's `Discrete`).
    type Key: Copy + PartialEq;
    /// The current key. With a key, a derivative already evaluated at (t, y) (the last
    /// stage of the previous step, FSAL) is reused instead of being evaluated again; `None`
    /// (the default) disables the reuse.
    fn rhs_key(&self) -> Option<Self::Key> {
        None
    }
}

/// An `f64` in a [`HybridSystem::Key`]: compared by its bits, as the reuse needs (0.0 and
/// -0.0 are equal numbers but not always interchangeable inputs).
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct ExactF64(pub f64);

impl PartialEq for ExactF64 {
    fn eq(&self, other: &Self) -> bool {
        self.0.to_bits() == other.0.to_bits()
    }
}

/// Tolerance and step limit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolverSettings {
    pub tolerance: f64,
    pub max_step: f64,
}

/// A derivative `dy` = rhs(`t`, `y`) evaluated with the system's discrete state `key`
/// ([`HybridSystem::rhs_key`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(bound(
    serialize = "[f64; N]: Serialize, K: Serialize",
    deserialize = "[f64; N]: Deserialize<'de>, K: Deserialize<'de>"
))]
pub struct Stage<const N: usize, K> {
    pub t: f64,
    pub y: [f64; N],
    pub key: K,
    pub dy: [f64; N],
}

impl<const N: usize, K: PartialEq> Stage<N, K> {
    /// Was this derivative evaluated at exactly (t, y) with discrete state `key`?
    #[inline]
    pub fn matches(&self, t: f64, y: &[f64; N], key: &K) -> bool {
        self.key == *key
            && self.t.to_bits() == t.to_bits()
            && self.y.iter().zip(y).all(|(a, b)| a.to_bits() == b.to_bits())
    }
}

/// Integrator memory carried between calls (part of the plant state, so a restored
/// plant continues bit-identically).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(bound(
    serialize = "[f64; N]: Serialize, K: Serialize",
    deserialize = "[f64; N]: Deserialize<'de>, K: Deserialize<'de>"
))]
pub struct SolverState<const N: usize, K> {
    /// Proposed size of the next step, s.
    pub step: f64,
    /// The last derivative evaluated at the start or end of a step (the FSAL stage of the
    /// last accepted step): reused by the next step, or the next call, while it
    /// [`Stage::matches`] the state. A cache only: the results are the same without it.
    pub last_stage: Option<Stage<N, K>>,
}

impl<const N: usize, K> Default for SolverState<N, K> {
    fn default() -> Self {
        SolverState { step: INITIAL_STEP, last_stage: None }
    }
}

/// Work done by one call.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stats {
    pub accepted: u64,
    pub rejected: u64,
    pub events: u64,
}

/// An explicit embedded Runge-Kutta pair with the FSAL property (the last stage is the
/// derivative at the step's solution), as [`advance`] uses it. Everything else (step-size
/// control, breakpoints, event location, the FSAL cache) is shared by all pairs.
pub trait EmbeddedPair {
    /// Name for reports.
    const NAME: &'static str;
    /// Exponent of the step-size controller, 1 / (order of the error estimate + 1).
    const ERROR_EXPONENT: f64;
    /// Error norms below this give 0.9 norm^-ERROR_EXPONENT > 5, the growth limit; the
    /// powf is skipped there (same result).
    const GROW_LIMIT_NORM: f64;
    /// The propagated (higher-order) solution of one step of size `h` from (`t`, `y`)
    /// with `k1` = rhs(t, y), without the FSAL stage (used alone by event location).
    /// `Stages` carries what [`EmbeddedPair::error`] needs.
    fn solution<S: HybridSystem<N>, const N: usize>(
        sys: &S,
        t: f64,
        y: &[f64; N],
        k1: &[f64; N],
        h: f64,
    ) -> ([f64; N], Self::Stages<N>);
    /// Intermediate stages kept for the error estimate.
    type Stages<const N: usize>;
    /// Error estimate (higher minus lower order solution) from the stages and the FSAL
    /// stage `k_end` = rhs(t + h, solution).
    fn error<const N: usize>(k1: &[f64; N], stages: &Self::Stages<N>, k_end: &[f64; N], h: f64) -> [f64; N];
}

/// One step of the pair `M` of size `h` from (`t`, `y`) with `k1` = rhs(t, y): (solution,
/// error estimate, rhs at (`t_end`, solution)). `t_end` is the end time of the step as the
/// caller will record it (t + h up to rounding; a step clipped onto a breakpoint ends
/// exactly on it), so that the last stage (FSAL) is exactly the derivative the next step
/// starts from.
#[inline]
pub fn rk_step<M: EmbeddedPair, S: HybridSystem<N>, const N: usize>(
    sys: &S,
    t: f64,
    y: &[f64; N],
    k1: &[f64; N],
    h: f64,
    t_end: f64,
) -> ([f64; N], [f64; N], [f64; N]) {
    let (y1, stages) = M::solution(sys, t, y, k1, h);
    let k_end = sys.rhs(t_end, &y1);
    let err = M::error(k1, &stages, &k_end, h);
    (y1, err, k_end)
}

/// Mean square of the scaled error, the square of the RMS norm the step control uses:
/// the square root is taken only where its value matters (see [`advance`]), which keeps it
/// off the common path of an accepted step that may grow.
fn error_mean_square<const N: usize>(y0: &[f64; N], y1: &[f64; N], err: &[f64; N], scale: &[f64; N], tol: f64) -> f64 {
    let mut sum = 0.0;
    for i in 0..N {
        let sc = tol * (scale[i] + y0[i].abs().max(y1[i].abs()));
        let r = err[i] / sc;
        sum += r * r;
    }
    sum / N as f64
}

fn all_finite<const N: usize>(y: &[f64; N]) -> bool {
    y.iter().all(|v| v.is_finite())
}

/// Advance `sys` with state (`t`, `y`) to exactly `t_end` with the embedded pair `M`. On
/// error, `t`/`y` hold the last good state (callers that need atomicity work on a copy).
pub fn advance<M: EmbeddedPair, S: HybridSystem<N>, const N: usize>(
    sys: &mut S,
    t: &mut f64,
    y: &mut [f64; N],
    memory: &mut SolverState<N, S::Key>,
    settings: &SolverSettings,
    t_end: f64,
) -> Result<Stats, IntegrationError> {
    let fail = |message: String, time: f64| Err(IntegrationError { message, time });
    if !t_end.is_finite() {
        return fail(format!("end time {} is not finite", t_end), *t);
    }
    if t_end < *t {
        return fail(format!("end time {} is before the current time", t_end), *t);
    }
    if !all_finite(y) {
        return fail("state is not finite".into(), *t);
    }
    let mut stats = Stats::default();
    // Truncation + 1 rather than ceil: a bound, and ceil is a libm call on baseline x86-64.
    let spans = ((t_end - *t) / settings.max_step).min(1e12) as u64 + 1;
    let budget = BASE_ITERATION_BUDGET.saturating_add(spans.saturating_mul(ITERATIONS_PER_MAX_STEP));
    let mut iterations: u64 = 0;
    let mut h_prop = if memory.step.is_finite() && memory.step > 0.0 { memory.step } else { INITIAL_STEP };
    let scale = sys.error_scale();
    // The last derivative evaluated (at a step start or, FSAL, at a step end), kept in
    // place: a Stage is 15 words, and copying it in and out shows in the cost of a call.
    let last = &mut memory.last_stage;

    loop {
        let merge = MERGE_TOLERANCE * t.abs().max(1.0);
        let (mut next, stale) = settle_discrete(sys, *t, y, merge, &mut stats);
        if *t >= t_end {
            break;
        }
        iterations += 1;
        if iterations > budget {
            memory.step = h_prop;
            return fail(format!("iteration budget of {} exhausted", budget), *t);
        }
        if stale {
            next = sys.next_breakpoint(*t);
        }
        let key = sys.rhs_key();
        let k1 = first_stage(sys, *t, y, key, last);

        // A breakpoint a sliver before the end of the call is taken at the end (the top of
        // the loop applies it there), and a step that would stop a sliver short of the
        // breakpoint is stretched onto it.
        let t_bp = if next >= t_end - merge { t_end } else { next };
        let h_max = h_prop.min(settings.max_step);
        let (h, clipped) = if *t + h_max >= t_bp - merge { (t_bp - *t, true) } else { (h_max, false) };
        let t_new = if clipped { t_bp } else { *t + h };
        let (y_new, err, k_end) = rk_step::<M, S, N>(sys, *t, y, &k1, h, t_new);
        let mean_square = if all_finite(&y_new) && all_finite(&err) {
            error_mean_square(y, &y_new, &err, &scale, settings.tolerance)
        } else {
            f64::INFINITY
        };

        // Accepted when the RMS error norm sqrt(mean_square) is <= 1. The root is skipped
        // where the comparison cannot depend on it (mean_square <= 1 gives a root <= 1), so
        // the decisions are exactly those taken on the root itself.
        if mean_square <= 1.0 || mean_square.sqrt() <= 1.0 {
            stats.accepted += 1;
            h_prop = accepted_proposal::<M>(mean_square, h, clipped, h_prop, settings.max_step);
            // FSAL: k_end = rhs(t_new, y_new before projection) in the current mode; it is
            // the next first stage unless the projection, an event or a discrete change
            // alters the state or mode (then it no longer matches and is not used).
            if let Some(key) = key {
                *last = Some(Stage { t: t_new, y: y_new, key, dy: k_end });
            }
            end_of_step::<M, S, N>(sys, t, y, &k1, h, t_new, y_new, &mut stats);
            if !all_finite(y) {
                memory.step = h_prop;
                return fail("state became non-finite".into(), *t);
            }
        } else {
            stats.rejected += 1;
            let norm = mean_square.sqrt();
            let shrink = if norm.is_finite() { (0.9 * norm.powf(-M::ERROR_EXPONENT)).clamp(0.1, 0.9) } else { 0.25 };
            h_prop = h * shrink;
            let h_min = 1e-14 * t.abs().max(1.0);
            if h_prop < h_min {
                memory.step = INITIAL_STEP;
                return fail(format!("step size collapsed below {} s (error norm {})", h_min, norm), *t);
            }
        }
    }
    memory.step = h_prop;
    Ok(stats)
}

/// The discrete changes at a step start `t`: those scheduled at `t` and those due a
/// sliver (`merge`) later (applied now rather than after a sliver step), and an event
/// already due at `t` (e.g. a force changed discontinuously). Returns the next breakpoint
/// and whether anything changed (then the breakpoint is to be asked again).
#[inline(always)]
fn settle_discrete<S: HybridSystem<N>, const N: usize>(
    sys: &mut S,
    t: f64,
    y: &mut [f64; N],
    merge: f64,
    stats: &mut Stats,
) -> (f64, bool) {
    sys.apply_due(t, y);
    let next = sys.next_breakpoint(t);
    let mut stale = false;
    if next <= t + merge {
        sys.apply_due(next, y);
        stale = true;
    }
    if sys.guard(t, y) < 0.0 {
        stats.events += 1;
        sys.on_event(t, y);
        sys.project(y);
        stale = true;
    }
    (next, stale)
}

/// rhs(t, y), reused if it was evaluated at exactly this state with the same key (the last
/// stage of the previous accepted step, or the first stage of a rejected attempt).
#[inline(always)]
fn first_stage<S: HybridSystem<N>, const N: usize>(
    sys: &S,
    t: f64,
    y: &[f64; N],
    key: Option<S::Key>,
    last: &mut Option<Stage<N, S::Key>>,
) -> [f64; N] {
    match (&*last, key) {
        (Some(st), Some(k)) if st.matches(t, y, &k) => st.dy,
        _ => {
            let dy = sys.rhs(t, y);
            *last = key.map(|key| Stage { t, y: *y, key, dy });
            dy
        }
    }
}

/// The next step-size proposal after an accepted step of size `h` with the given error
/// (`mean_square` <= 1 or its root <= 1).
#[inline(always)]
fn accepted_proposal<M: EmbeddedPair>(mean_square: f64, h: f64, clipped: bool, h_prop: f64, max_step: f64) -> f64 {
    // Below GROW_LIMIT_NORM the clamp gives 5 anyway; skip the powf (same result). The
    // limit sits below the exact bound with margin, so comparing the square with its
    // square gives the same growth.
    let grow = if mean_square < M::GROW_LIMIT_NORM * M::GROW_LIMIT_NORM {
        5.0
    } else {
        (0.9 * mean_square.sqrt().powf(-M::ERROR_EXPONENT)).clamp(0.2, 5.0)
    };
    let h_next = (h * grow).min(max_step);
    // A step shortened to land on a breakpoint says little about the step size the
    // solution allows; keep the previous proposal unless the error asks for less.
    if !clipped {
        h_next
    } else if grow < 1.0 {
        h_next.min(h_prop)
    } else {
        h_prop
    }
}

/// Moves (t, y) to the end of an accepted step from (t, y) of size `h` ending at
/// (`t_new`, `y_new`): projected, or, if the step crossed the guard, to just past the
/// located event, handed to the system.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn end_of_step<M: EmbeddedPair, S: HybridSystem<N>, const N: usize>(
    sys: &mut S,
    t: &mut f64,
    y: &mut [f64; N],
    k1: &[f64; N],
    h: f64,
    t_new: f64,
    mut y_new: [f64; N],
    stats: &mut Stats,
) {
    sys.project(&mut y_new);
    if sys.guard(t_new, &y_new) < 0.0 {
        let (te, ye) = locate_event::<M, S, N>(sys, *t, y, k1, h, t_new, y_new);
        *t = te;
        *y = ye;
        sys.project(y);
        stats.events += 1;
        sys.on_event(*t, y);
        sys.project(y);
    } else {
        *t = t_new;
        *y = y_new;
    }
}

/// Locate the guard crossing inside an accepted step by bracketing the step length;
/// returns the state just past it. Each trial point re-integrates from the step start
/// with one step of the pair. Trial points come from the Illinois variant of regula
/// falsi on the guard values (superlinear for a smooth guard), with a bisection whenever
/// that fails to at least halve the bracket (kinks, a guard of zero at the start, a
/// non-finite trial state), so the bracket always closes as fast as pure bisection would.
fn locate_event<M: EmbeddedPair, S: HybridSystem<N>, const N: usize>(
    sys: &S,
    t0: f64,
    y0: &[f64; N],
    k1: &[f64; N],
    h: f64,
    t_end: f64,
    y_end: [f64; N],
) -> (f64, [f64; N]) {
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    // g_lo >= 0 (the mode was valid at the step start), g_hi < 0.
    let mut g_lo = sys.guard(t0, y0).max(0.0);
    let mut g_hi = sys.guard(t_end, &y_end);
    let (mut t_hi, mut y_hi) = (t_end, y_end);
    // Which end moved last (+1 lo, -1 hi); bracket widths before the last two updates.
    let mut last_side = 0i8;
    let mut widths = [2.0_f64, 1.0_f64];
    let mut iter = 0;
    while (hi - lo) * h > EVENT_TIME_TOLERANCE && iter < 200 {
        iter += 1;
        let width = hi - lo;
        // Regula falsi unless the last two updates together failed to halve the bracket.
        let halved = width <= 0.5 * widths[0];
        widths = [widths[1], width];
        // Keep trial points off the bracket ends, so that either outcome shrinks it.
        let margin = (0.25 * EVENT_TIME_TOLERANCE / h).min(0.25 * width);
        let secant = lo + width * g_lo / (g_lo - g_hi);
        let mid = if halved && secant.is_finite() { secant.clamp(lo + margin, hi - margin) } else { 0.5 * (lo + hi) };
        let tm = t0 + mid * h;
        // The trial's error estimate is not used: the solution alone (5 right-hand sides
        // with DP5(4), 2 with BS3(2)).
        let (mut ym, _) = M::solution(sys, t0, y0, k1, mid * h);
        sys.project(&mut ym);
        let gm = if all_finite(&ym) { sys.guard(tm, &ym) } else { f64::NAN };
        // A negative guard or a non-finite trial state (gm NaN): the crossing lies before.
        if gm.is_nan() || gm < 0.0 {
            hi = mid;
            t_hi = tm;
            y_hi = ym;
            g_hi = if gm.is_finite() { gm } else { -f64::MIN_POSITIVE };
            if last_side == -1 {
                g_lo *= 0.5;
            }
            last_side = -1;
        } else {
            lo = mid;
            g_lo = gm;
            if last_side == 1 {
                g_hi *= 0.5;
            }
            last_side = 1;
        }
    }
    (t_hi, y_hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Bouncing-free falling ball that stops on the floor: y = [height, velocity].
    struct Fall {
        landed: bool,
        switch_at: f64,
        gravity: f64,
    }

    impl HybridSystem<2> for Fall {
        fn rhs(&self, _t: f64, y: &[f64; 2]) -> [f64; 2] {
            if self.landed {
                [0.0, 0.0]
            } else {
                [y[1], -self.gravity]
            }
        }
        fn guard(&self, _t: f64, y: &[f64; 2]) -> f64 {
            if self.landed {
                0.0
            } else {
                y[0]
            }
        }
        fn on_event(&mut self, _t: f64, y: &mut [f64; 2]) {
            self.landed = true;
            *y = [0.0, 0.0];
        }
        fn next_breakpoint(&self, t: f64) -> f64 {
            if t < self.switch_at {
                self.switch_at
            } else {
                f64::INFINITY
            }
        }
        fn apply_due(&mut self, t: f64, _y: &[f64; 2]) {
            if t >= self.switch_at {
                self.gravity = 20.0;
            }
        }
        fn error_scale(&self) -> [f64; 2] {
            [1.0, 1.0]
        }
        fn project(&self, _y: &mut [f64; 2]) {}
        type Key = ();
    }

    #[test]
    fn lands_at_the_exact_time() {
        lands_at_the_exact_time_with::<DormandPrince54>();
        lands_at_the_exact_time_with::<BogackiShampine32>();
    }

    fn lands_at_the_exact_time_with<M: EmbeddedPair>() {
        // Free fall with g = 10 for 0.1 s, then g = 20 from 1 m height.
        let mut s = Fall { landed: false, switch_at: 0.1, gravity: 10.0 };
        let (mut t, mut y, mut m) = (0.0, [1.0, 0.0], SolverState::default());
        let set = SolverSettings { tolerance: 1e-9, max_step: 1e-2 };
        let mut landed_at = None;
        for i in 1..=100 {
            advance::<M, _, 2>(&mut s, &mut t, &mut y, &mut m, &set, i as f64 * 0.01).unwrap();
            if s.landed && landed_at.is_none() {
                landed_at = Some(t);
            }
        }
        assert_eq!(t, 1.0);
        assert_eq!(y, [0.0, 0.0]);
        // Analytic landing time: h(0.1) = 1 - 0.05 = 0.95, v = -1; 0.95 - t - 10 t^2 = 0.
        let tl = 0.1 + (-1.0 + (1.0f64 + 40.0 * 0.95).sqrt()) / 20.0;
        // Re-run in one call and check the event time via a run stopped just after.
        let mut s2 = Fall { landed: false, switch_at: 0.1, gravity: 10.0 };
        let (mut t2, mut y2, mut m2) = (0.0, [1.0, 0.0], SolverState::default());
        advance::<M, _, 2>(&mut s2, &mut t2, &mut y2, &mut m2, &set, tl - 1e-6).unwrap();
        assert!(!s2.landed);
        assert!((y2[0] - 1e-6 * (-y2[1])).abs() < 1e-9);
        advance::<M, _, 2>(&mut s2, &mut t2, &mut y2, &mut m2, &set, tl + 1e-6).unwrap();
        assert!(s2.landed);
    }

    #[test]
    fn refuses_bad_end_times() {
        refuses_bad_end_times_with::<DormandPrince54>();
        refuses_bad_end_times_with::<BogackiShampine32>();
    }

    fn refuses_bad_end_times_with<M: EmbeddedPair>() {
        let mut s = Fall { landed: false, switch_at: 0.1, gravity: 10.0 };
        let (mut t, mut y, mut m) = (0.5, [1.0, 0.0], SolverState::default());
        let set = SolverSettings { tolerance: 1e-6, max_step: 1e-2 };
        assert!(advance::<M, _, 2>(&mut s, &mut t, &mut y, &mut m, &set, 0.4).is_err());
        assert!(advance::<M, _, 2>(&mut s, &mut t, &mut y, &mut m, &set, f64::NAN).is_err());
        assert!(advance::<M, _, 2>(&mut s, &mut t, &mut y, &mut m, &set, 0.5).is_ok());
        assert_eq!(t, 0.5);
    }
}
