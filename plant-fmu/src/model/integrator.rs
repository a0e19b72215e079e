//! Adaptive integration of a hybrid (piecewise smooth) system.
//!
//! Choice: an explicit embedded Runge-Kutta pair with the FSAL property and local
//! extrapolation ([`EmbeddedPair`]: Dormand-Prince 5(4) or Bogacki-Shampine 3(2),
//! parameter `solver.method`) and a standard I-controller on the step size. Reasons: the plant is not stiff with physical parameters (the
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
    /// Apply discrete changes scheduled at or before `t`.
    fn apply_due(&mut self, t: f64);
    /// Typical magnitudes for the absolute part of the error control.
    fn error_scale(&self) -> [f64; N];
    /// Keep the state in its physical domain (e.g. pressures >= 0).
    fn project(&self, y: &mut [f64; N]);
    /// Bits of every discrete quantity [`HybridSystem::rhs`] depends on besides `t` and
    /// `y` (mode, valve positions, external inputs), such that two calls of `rhs` with
    /// bitwise equal `t`, `y` and key return equal results. With a key, a derivative
    /// already evaluated at (t, y) (the last stage of the previous step, FSAL) is reused
    /// instead of being evaluated again; `None` (the default) disables the reuse.
    fn rhs_key(&self) -> Option<[u64; 2]> {
        None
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
#[serde(bound(serialize = "[f64; N]: Serialize", deserialize = "[f64; N]: Deserialize<'de>"))]
pub struct Stage<const N: usize> {
    pub t: f64,
    pub y: [f64; N],
    pub key: [u64; 2],
    pub dy: [f64; N],
}

impl<const N: usize> Stage<N> {
    /// Was this derivative evaluated at exactly (t, y) with discrete state `key`?
    #[inline]
    pub fn matches(&self, t: f64, y: &[f64; N], key: [u64; 2]) -> bool {
        self.key == key
            && self.t.to_bits() == t.to_bits()
            && self.y.iter().zip(y).all(|(a, b)| a.to_bits() == b.to_bits())
    }
}

/// Integrator memory carried between calls (part of the plant state, so a restored
/// plant continues bit-identically).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(bound(serialize = "[f64; N]: Serialize", deserialize = "[f64; N]: Deserialize<'de>"))]
pub struct SolverState<const N: usize> {
    /// Proposed size of the next step, s.
    pub step: f64,
    /// The last derivative evaluated at the start or end of a step (the FSAL stage of the
    /// last accepted step): reused by the next step, or the next call, while it
    /// [`Stage::matches`] the state. A cache only: the results are the same without it.
    pub last_stage: Option<Stage<N>>,
}

impl<const N: usize> Default for SolverState<N> {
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

#[inline(always)]
fn shifted<const N: usize>(y: &[f64; N], h: f64, f: impl Fn(usize) -> f64) -> [f64; N] {
    let mut ys = *y;
    for (i, v) in ys.iter_mut().enumerate() {
        *v += h * f(i);
    }
    ys
}

/// Dormand-Prince 5(4): 7 stages, FSAL (6 new right-hand sides per step), local
/// extrapolation (the 5th-order solution is propagated).
#[derive(Clone, Copy, Debug)]
pub struct DormandPrince54;

// Dormand-Prince 5(4) tableau.
const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0, 0.0, 0.0],
    [9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0, 0.0],
    [35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0],
];
/// 5th-order minus 4th-order weights.
const E: [f64; 7] =
    [71.0 / 57600.0, 0.0, -71.0 / 16695.0, 71.0 / 1920.0, -17253.0 / 339200.0, 22.0 / 525.0, -1.0 / 40.0];

impl EmbeddedPair for DormandPrince54 {
    const NAME: &'static str = "DP5(4)";
    const ERROR_EXPONENT: f64 = 0.2;
    /// (0.9 / 5)^5 = 1.8896e-4.
    const GROW_LIMIT_NORM: f64 = 1.8e-4;
    /// k3..k6 (k2 has weight 0 in the error).
    type Stages<const N: usize> = [[f64; N]; 4];

    /// Five right-hand sides; the seventh (FSAL) stage is only needed for the error estimate.
    #[inline(always)]
    fn solution<S: HybridSystem<N>, const N: usize>(
        sys: &S,
        t: f64,
        y: &[f64; N],
        k1: &[f64; N],
        h: f64,
    ) -> ([f64; N], [[f64; N]; 4]) {
        let k2 = sys.rhs(t + C[1] * h, &shifted(y, h, |i| A[1][0] * k1[i]));
        let k3 = sys.rhs(t + C[2] * h, &shifted(y, h, |i| A[2][0] * k1[i] + A[2][1] * k2[i]));
        let k4 = sys.rhs(t + C[3] * h, &shifted(y, h, |i| A[3][0] * k1[i] + A[3][1] * k2[i] + A[3][2] * k3[i]));
        let k5 = sys.rhs(
            t + C[4] * h,
            &shifted(y, h, |i| A[4][0] * k1[i] + A[4][1] * k2[i] + A[4][2] * k3[i] + A[4][3] * k4[i]),
        );
        let k6 = sys.rhs(
            t + C[5] * h,
            &shifted(y, h, |i| A[5][0] * k1[i] + A[5][1] * k2[i] + A[5][2] * k3[i] + A[5][3] * k4[i] + A[5][4] * k5[i]),
        );
        // Row 7 of A holds the 5th-order weights (A[6][1] = 0); stage 7 is evaluated there
        // (the FSAL point).
        let y5 =
            shifted(y, h, |i| A[6][0] * k1[i] + A[6][2] * k3[i] + A[6][3] * k4[i] + A[6][4] * k5[i] + A[6][5] * k6[i]);
        (y5, [k3, k4, k5, k6])
    }

    #[inline(always)]
    fn error<const N: usize>(k1: &[f64; N], stages: &[[f64; N]; 4], k7: &[f64; N], h: f64) -> [f64; N] {
        let [k3, k4, k5, k6] = stages;
        let mut err = [0.0; N];
        for (i, e) in err.iter_mut().enumerate() {
            *e = h * (E[0] * k1[i] + E[2] * k3[i] + E[3] * k4[i] + E[4] * k5[i] + E[5] * k6[i] + E[6] * k7[i]);
        }
        err
    }
}

/// Bogacki-Shampine 3(2): 4 stages, FSAL (3 new right-hand sides per step), local
/// extrapolation (the 3rd-order solution is propagated).
#[derive(Clone, Copy, Debug)]
pub struct BogackiShampine32;

// Bogacki-Shampine 3(2) tableau (c = 0, 1/2, 3/4, 1; row 4 of A = the 3rd-order weights).
const BS_C: [f64; 3] = [1.0 / 2.0, 3.0 / 4.0, 1.0];
const BS_B: [f64; 3] = [2.0 / 9.0, 1.0 / 3.0, 4.0 / 9.0];
/// 3rd-order minus 2nd-order weights (b* = 7/24, 1/4, 1/3, 1/8).
const BS_E: [f64; 4] = [-5.0 / 72.0, 1.0 / 12.0, 1.0 / 9.0, -1.0 / 8.0];

impl EmbeddedPair for BogackiShampine32 {
    const NAME: &'static str = "BS3(2)";
    const ERROR_EXPONENT: f64 = 1.0 / 3.0;
    /// (0.9 / 5)^3 = 5.832e-3.
    const GROW_LIMIT_NORM: f64 = 5.8e-3;
    /// k2, k3.
    type Stages<const N: usize> = [[f64; N]; 2];

    /// Two right-hand sides; the fourth (FSAL) stage is only needed for the error estimate.
    #[inline(always)]
    fn solution<S: HybridSystem<N>, const N: usize>(
        sys: &S,
        t: f64,
        y: &[f64; N],
        k1: &[f64; N],
        h: f64,
    ) -> ([f64; N], [[f64; N]; 2]) {
        let k2 = sys.rhs(t + BS_C[0] * h, &shifted(y, h, |i| 0.5 * k1[i]));
        let k3 = sys.rhs(t + BS_C[1] * h, &shifted(y, h, |i| 0.75 * k2[i]));
        let y3 = shifted(y, h, |i| BS_B[0] * k1[i] + BS_B[1] * k2[i] + BS_B[2] * k3[i]);
        (y3, [k2, k3])
    }

    #[inline(always)]
    fn error<const N: usize>(k1: &[f64; N], stages: &[[f64; N]; 2], k4: &[f64; N], h: f64) -> [f64; N] {
        let [k2, k3] = stages;
        let mut err = [0.0; N];
        for (i, e) in err.iter_mut().enumerate() {
            *e = h * (BS_E[0] * k1[i] + BS_E[1] * k2[i] + BS_E[2] * k3[i] + BS_E[3] * k4[i]);
        }
        err
    }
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

/// One Dormand-Prince step ([`rk_step`] with [`DormandPrince54`]).
#[inline]
pub fn dp_step<S: HybridSystem<N>, const N: usize>(
    sys: &S,
    t: f64,
    y: &[f64; N],
    k1: &[f64; N],
    h: f64,
    t_end: f64,
) -> ([f64; N], [f64; N], [f64; N]) {
    rk_step::<DormandPrince54, S, N>(sys, t, y, k1, h, t_end)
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
    memory: &mut SolverState<N>,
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
        sys.apply_due(*t);
        // A change due a sliver from now is applied now rather than after a sliver step.
        let mut next = sys.next_breakpoint(*t);
        let mut stale = false;
        if next <= *t + merge {
            sys.apply_due(next);
            stale = true;
        }
        if sys.guard(*t, y) < 0.0 {
            // An event is already due at the start (e.g. a force changed discontinuously).
            stats.events += 1;
            sys.on_event(*t, y);
            sys.project(y);
            stale = true;
        }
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

        // First stage: reused if it was evaluated at exactly this state (the last stage of
        // the previous accepted step, or the first stage of a rejected attempt).
        let key = sys.rhs_key();
        let k1 = match (&*last, key) {
            (Some(st), Some(k)) if st.matches(*t, y, k) => st.dy,
            _ => {
                let dy = sys.rhs(*t, y);
                *last = key.map(|key| Stage { t: *t, y: *y, key, dy });
                dy
            }
        };

        // A breakpoint a sliver before the end of the call is taken at the end (apply_due
        // at the top of the loop applies it there), and a step that would stop a sliver
        // short of the breakpoint is stretched onto it.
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
        // The RMS error norm, sqrt(mean_square); accepted when it is <= 1. The root is
        // skipped where the comparison cannot depend on it (mean_square <= 1 gives a root
        // <= 1), so the decisions are exactly those taken on the root itself.
        let norm = || mean_square.sqrt();

        if mean_square <= 1.0 || norm() <= 1.0 {
            stats.accepted += 1;
            // Below GROW_LIMIT_NORM the clamp gives 5 anyway; skip the powf (same result).
            // The limit sits below the exact bound with margin, so comparing the square with
            // its square gives the same growth.
            let grow = if mean_square < M::GROW_LIMIT_NORM * M::GROW_LIMIT_NORM {
                5.0
            } else {
                (0.9 * norm().powf(-M::ERROR_EXPONENT)).clamp(0.2, 5.0)
            };
            let h_next = (h * grow).min(settings.max_step);
            // A step shortened to land on a breakpoint says little about the step size the
            // solution allows; keep the previous proposal unless the error asks for less.
            h_prop = if !clipped {
                h_next
            } else if grow < 1.0 {
                h_next.min(h_prop)
            } else {
                h_prop
            };

            // FSAL: k_end = rhs(t_new, y_new before projection) in the current mode; it is
            // the next first stage unless the projection, an event or a discrete change
            // alters the state or mode (then it no longer matches and is not used).
            if let Some(key) = key {
                *last = Some(Stage { t: t_new, y: y_new, key, dy: k_end });
            }
            let mut y_new = y_new;
            sys.project(&mut y_new);
            if sys.guard(t_new, &y_new) < 0.0 {
                let (te, ye) = locate_event::<M, S, N>(sys, *t, y, &k1, h, t_new, y_new);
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
            if !all_finite(y) {
                memory.step = h_prop;
                return fail("state became non-finite".into(), *t);
            }
        } else {
            stats.rejected += 1;
            let norm = norm();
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
        fn apply_due(&mut self, t: f64) {
            if t >= self.switch_at {
                self.gravity = 20.0;
            }
        }
        fn error_scale(&self) -> [f64; 2] {
            [1.0, 1.0]
        }
        fn project(&self, _y: &mut [f64; 2]) {}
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
