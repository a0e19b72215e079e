"""Fits of the open-loop records: the plant figures the design of section 4.3 needs.

* :func:`fit_switching_curve`: the least-squares parabola (x_stop - x) = K_sw v^2 through
  every decelerating trajectory (section 4.3.1, figure 4.4), the valve actuation delay
  read from the chamber pressures, and the thesis's correction of K_sw for the delay and
  the sample period (eq 4.4).
* :func:`fit_mechanics`: A_p/m (and a friction law) from the momentum balance of the
  strokes. Only the ratio is observable through the coupling interface: scaling the
  piston area, the mass, the friction and the valve flows by one factor leaves every
  output unchanged, so m or A_p alone needs a figure from the user.
* :func:`fit_pressure_lag`: tau_s and Delta p_M from the held-piston test (section 4.3.2,
  figure 4.8).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import curve_fit, least_squares, lsq_linear

from .experiments import HeldTest, Stroke
from .identifiability import Identifiability, analyse, undetermined_directions
from .plant import Record


class IdentificationError(RuntimeError):
    """The records do not allow a fit (the plant did not respond as the method needs)."""


# ----------------------------------------------------------------------------- stroke
def arrival_time(stroke: Stroke, x_target: float) -> float | None:
    """Time from the start of full thrust to the first crossing of ``x_target``
    (interpolated between rows), or None if the stroke never got there."""
    rec, s = stroke.record, stroke.direction
    i0 = stroke.i_start
    d = s * (rec.x[i0:] - x_target)
    idx = np.nonzero(d >= 0)[0]
    if idx.size == 0:
        return None
    j = i0 + int(idx[0])
    if j == i0:
        return 0.0
    f = -d[j - i0 - 1] / (d[j - i0] - d[j - i0 - 1])
    return float(rec.t[j - 1] + f * (rec.t[j] - rec.t[j - 1]) - rec.t[i0])


# ----------------------------------------------------------------------------- delay
def actuation_delay(stroke: Stroke) -> float:
    """Time from the reversal command to the valves' action, read from the pressures
    (:func:`pressure_kink_delay` from the reversal row to the stop)."""
    if stroke.i_reverse is None:
        raise IdentificationError("actuation delay needs a reversal stroke with history")
    return pressure_kink_delay(stroke.record, stroke.i_reverse, stroke.i_stop)


def pressure_kink_delay(rec: Record, i: int, i_end: int) -> float:
    """Time from a valve command given at row ``i`` to the valves' action, read from the
    pressures of rows ``i`` to ``i_end``.

    The chamber pressures change rate abruptly when a valve changes connection. For each
    chamber the rate per step before the command is the reference; the action is the
    first step whose increment departs from it by more than a fifth of the eventual
    change of rate, placed inside that step by assuming the new rate held from the
    action on. The earlier of the two chambers is the actuation delay.
    """
    if i < 6:
        raise IdentificationError("a command's delay needs a record with history before it")
    h = float(rec.t[1] - rec.t[0])
    delays = []
    for p in (rec.p1, rec.p2):
        inc = np.diff(p)
        before = float(np.median(inc[i - 5:i]))
        after = inc[i:i_end]
        if after.size < 3:
            continue
        change = np.abs(after - before)
        big = float(np.max(change))
        if big <= 0:
            continue
        j = int(np.argmax(change > 0.2 * big))
        nxt = after[j + 1] if j + 1 < after.size else after[j]
        frac = (after[j] - before) / (nxt - before) if nxt != before else 1.0
        frac = float(np.clip(frac, 0.0, 1.0))
        delays.append((j + 1.0 - frac) * h)
    if not delays:
        raise IdentificationError("the chamber pressures did not respond to the valve command")
    return min(delays)


# ----------------------------------------------------------------------------- K_sw
@dataclass
class SwitchingCurve:
    """Section 4.3.1's figures for the plant."""

    k_raw: float  # s^2/m: parabola through the measured decelerating trajectories
    k_raw_se: float  # its standard error
    delay: float  # s: median actuation delay from command to valve action (measured)
    delays: list[float]  # per stroke
    sample_period: float  # s: the controller's mode-1 sample period
    comm_step: float  # s: the co-simulation's transport delay of one step
    k_corrected: float  # s^2/m: the parabola moved earlier by the total delay (eq 4.4)
    k_direct: float  # s^2/m: stopping distance from the command, plus sample and step
    v_reverse: list[float]  # m/s: velocity at each reversal command
    dp_reverse: list[float]  # Pa: p1 - p2 at each reversal command (mode-2 initial states)
    points: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list)  # (v, d) per stroke

    @property
    def total_delay(self) -> float:
        return self.delay + self.sample_period + self.comm_step


def decelerating_trajectory(stroke: Stroke) -> tuple[np.ndarray, np.ndarray]:
    """(|v|, distance to the stop) from the velocity peak after the reversal to the stop."""
    rec, s = stroke.record, stroke.direction
    i_rev, i_stop = stroke.i_reverse, stroke.i_stop
    if i_rev is None:
        raise IdentificationError("not a reversal stroke")
    seg = slice(i_rev, i_stop)
    v = s * rec.v[seg]
    if v.size < 3:
        raise IdentificationError(f"reversal at x = {rec.x[i_rev]:.4f} m stopped within {v.size} steps")
    k_peak = int(np.argmax(v))
    v = v[k_peak:]
    d = s * (stroke.x_stop - rec.x[seg][k_peak:])
    keep = v > 0
    return v[keep], d[keep]


def _parabola(v2, k):
    return k * v2


def _fit_k(v: np.ndarray, d: np.ndarray) -> tuple[float, float]:
    (k,), cov = curve_fit(_parabola, v * v, d, p0=[0.1])
    require_determined((v * v)[:, None], d - k * v * v, ["K_sw"], np.array([k]),
                       "the decelerating trajectories", "reverse at several speeds")
    return float(k), float(np.sqrt(cov[0, 0])) if np.isfinite(cov[0, 0]) else float("nan")


def fit_switching_curve(strokes: list[Stroke], sample_period: float, comm_step: float) -> SwitchingCurve:
    """K_sw raw, the measured delay, and K_sw corrected as the thesis does: every point of
    the decelerating trajectories is moved back by the distance v * T travelled during
    T = actuation delay + sample period + communication step, and the parabola refitted
    (section 4.3.1: 50e-3 -> 150e-3 with T = 15 ms)."""
    if not strokes:
        raise IdentificationError("no reversal strokes")
    pts = [decelerating_trajectory(s) for s in strokes]
    v = np.concatenate([p[0] for p in pts])
    d = np.concatenate([p[1] for p in pts])
    k_raw, k_se = _fit_k(v, d)
    delays = [actuation_delay(s) for s in strokes]
    delay = float(np.median(delays))
    total = delay + sample_period + comm_step
    k_corr, _ = _fit_k(v, d + v * total)
    # Cross-check: the stopping distance from the command itself, plus what the closed
    # loop adds (sample period, communication step), against the command velocity.
    vc = np.array([s.direction * s.record.v[s.i_reverse] for s in strokes])
    dc = np.array([s.direction * (s.x_stop - s.record.x[s.i_reverse]) for s in strokes])
    k_dir, _ = _fit_k(vc, dc + vc * (sample_period + comm_step))
    dpc = [float(s.direction * s.record.dp[s.i_reverse]) for s in strokes]
    return SwitchingCurve(k_raw, k_se, delay, delays, sample_period, comm_step, k_corr, k_dir,
                          vc.tolist(), dpc, pts)


# ----------------------------------------------------------------------------- A_p / m
@dataclass
class Mechanics:
    """Momentum balance m dv/dt = A_p dp - F_f with F_f = sign(v) (F_C + C_P |dp|) + C_V v,
    divided by m: only these ratios are observable. F_C and C_V are fitted per stroke
    (a plant may change its friction after a reversal of motion, as the thesis's C_FV
    does), A_p and C_P are shared; the friction figures reported are the medians.

    Where the records cannot tell two terms apart (on a plant whose |dp| is the same
    whenever it slides, F_C and C_P |dp| are one force), the fit does not pick an
    arbitrary split: it fixes the undetermined part from a stated prior (C_P = 0 first),
    says so in ``warnings``, and ``friction_over_m``, the sliding friction at the records'
    |dp|, is the figure the data determine either way."""

    a_over_m: float  # A_p / m, m^2/kg
    coulomb_over_m: float  # F_C / m, m/s^2
    viscous_over_m: float  # C_V / m, 1/s
    cfp_over_m: float  # C_P / m (pressure-dependent friction, an area over the mass)
    rms_residual: float  # m/s per communication step (every step, outliers included)
    samples: int
    sliding_dp: float = 0.0  # Pa: median |p1 - p2| over the sliding samples
    friction_over_m: float = 0.0  # m/s^2: (F_C + C_P sliding_dp) / m, median over strokes
    identifiability: Identifiability | None = None
    warnings: list[str] = field(default_factory=list)
    # (index into the strokes given, F_C/m, C_V/m) of every stroke the fit used
    per_stroke: list[tuple[int, float, float]] = field(default_factory=list)


STOP_ZONE = 0.01  # fraction of the stroke next to each end stop left out of the fit
A_OVER_M, CFP_OVER_M = "A_p/m", "C_P/m"


def _coulomb(j: int) -> str:
    return f"F_C/m[stroke {j + 1}]"


def _viscous(j: int) -> str:
    return f"C_V/m[stroke {j + 1}]"


def fit_mechanics(strokes: list[Stroke], x_min: float, x_max: float, v_min_frac: float = 0.05) -> Mechanics:
    """Linear least squares with non-negative coefficients on the velocity change of
    every communication step while the piston slides in one direction, away from the end
    stops (whose forces are not in the balance). Needs strokes with both signs of dp
    (the reversal strokes), else A_p and C_P cannot be told apart.

    Before solving, :func:`identifiability.analyse` looks for combinations the records do
    not determine; the priors that remove them are C_P = 0 (friction independent of the
    pressures), then C_V = 0 per stroke. A combination no prior removes is an error that
    names it."""
    zone = STOP_ZONE * (x_max - x_min)
    shared, per, ys, dps, used = [], [], [], [], []
    for index, s in enumerate(strokes):
        rec: Record = s.record
        seg = slice(s.i_start, s.i_stop + 1)
        t, v, dp = rec.t[seg], rec.v[seg], rec.dp[seg]
        vp = float(np.max(np.abs(v))) if v.size else 0.0
        if vp <= 0:
            continue
        x = rec.x[seg]
        moving = (np.abs(v) > v_min_frac * vp) & (x > x_min + zone) & (x < x_max - zone)
        ok = moving[:-1] & moving[1:] & (np.sign(v[:-1]) == np.sign(v[1:]))
        if np.count_nonzero(ok) < 5:
            continue
        h = np.diff(t)
        sgn = np.sign(v[:-1])
        abs_dp = 0.5 * (np.abs(dp[:-1]) + np.abs(dp[1:]))
        shared.append(np.column_stack([0.5 * (dp[:-1] + dp[1:]) * h, -sgn * abs_dp * h])[ok])
        per.append(np.column_stack([-sgn * h, -0.5 * (v[:-1] + v[1:]) * h])[ok])
        ys.append(np.diff(v)[ok])
        dps.append(abs_dp[ok])
        used.append(index)
    n = sum(len(y) for y in ys)
    if n < 20:
        raise IdentificationError("too few sliding samples to fit A_p/m")
    if not any(np.any(blk[:, 0] < 0) for blk in shared) or not any(np.any(blk[:, 0] > 0) for blk in shared):
        raise IdentificationError("A_p/m needs sliding with both signs of p1 - p2 (reversal strokes)")
    names = [A_OVER_M, CFP_OVER_M]
    for j in range(len(per)):
        names += [_coulomb(j), _viscous(j)]
    X = np.zeros((n, len(names)))
    row = 0
    for j, (a, b) in enumerate(zip(shared, per)):
        X[row:row + len(a), :2] = a
        X[row:row + len(a), 2 + 2 * j:4 + 2 * j] = b
        row += len(a)
    y = np.concatenate(ys)
    priors = [(CFP_OVER_M, 0.0)] + [(_viscous(j), 0.0) for j in range(len(per))]
    try:
        ident = analyse(X, y, names, priors)
    except ValueError as e:
        raise IdentificationError(
            "the strokes do not determine the momentum balance even with C_P = 0 and C_V = 0: "
            f"undetermined {e}; record strokes that differ in speed and in |p1 - p2| while sliding") from None
    kept = ident.kept
    Xk = X[:, kept]
    scale = np.maximum(np.abs(Xk).max(axis=0), 1e-300)
    Xs = Xk / scale
    first = lsq_linear(Xs, y, bounds=(0.0, np.inf))
    # Robust refit: a step that straddles an abrupt change of force (a valve acting within
    # it, a stick-slip transition) breaks the trapezoidal momentum balance; soft-l1
    # keeps those few steps from biasing the friction figures.
    spread = 1.4826 * float(np.median(np.abs(y - Xs @ first.x)))
    if spread > 0:
        sol = least_squares(lambda th: Xs @ th - y, first.x, jac=lambda th: Xs, bounds=(0.0, np.inf),
                            loss="soft_l1", f_scale=3.0 * spread)
        theta_k = sol.x / scale
    else:
        theta_k = first.x / scale
    theta = np.array([ident.fixed.get(nm, 0.0) for nm in names])
    theta[kept] = theta_k
    res = y - X @ theta
    stroke_dp = [float(np.median(d)) for d in dps]
    friction = [theta[2 + 2 * j] + theta[1] * stroke_dp[j] for j in range(len(per))]
    return Mechanics(float(theta[0]), float(np.median(theta[2::2])), float(np.median(theta[3::2])),
                     float(theta[1]), float(np.sqrt(np.mean(res * res))), int(n),
                     float(np.median(np.concatenate(dps))), float(np.median(friction)),
                     ident, list(ident.warnings),
                     [(i, float(theta[2 + 2 * j]), float(theta[3 + 2 * j])) for j, i in enumerate(used)])


# ----------------------------------------------------------------------------- tau_s
@dataclass
class ChamberLag:
    """One exhaust step: p(step) - p(t) = Delta p_M (1 - exp(-(t - theta) / tau))."""

    chamber: int
    volume: str  # "dead volume" or "full stroke"
    tau: float  # s
    dp_max: float  # Pa
    dead_time: float  # s: theta
    t: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))
    y: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))


@dataclass
class PressureLag:
    """tau_s of section 4.3.2 at mid-stroke.

    The held-piston responses are measured at the end stops, where each chamber is at
    its dead volume or its full-stroke volume. A chamber whose inflow depends only on the
    pressures fills and empties on a time scale proportional to its volume (dp/dt =
    n R T mdot(p) / V), and the volume is linear in x, so the mid-stroke time constant of
    each chamber is the mean of its two end values; tau_s is the mean over the chambers.
    """

    tau_s: float  # s
    dp_max: float  # Pa: Delta p_M, the measured final Delta p of the full-stroke steps
    dead_time: float  # s: median theta, from the command to the start of the response
    steps: list[ChamberLag]
    displacement: float  # m: largest piston motion during the held tests
    proxy: str = "piston held against an end stop; tau at mid-stroke interpolated by volume"


def _lag(t, dp_m, tau, theta):
    return dp_m * (1.0 - np.exp(-np.maximum(t - theta, 0.0) / tau))


def _fit_lag(t: np.ndarray, y: np.ndarray) -> tuple[float, float, float]:
    y_end = float(y[-1])
    if not y_end > 0:
        raise IdentificationError("the exhausted chamber's pressure did not fall in the held-piston test")
    onset = float(t[np.argmax(y > 0.02 * y_end)])
    t63 = float(t[np.argmax(y > 0.632 * y_end)])
    tau0 = max(t63 - onset, 2 * float(t[1] - t[0]))
    (m, tau, theta), _ = curve_fit(_lag, t, y, p0=[y_end, tau0, max(onset - 1e-3, 0.0)],
                                   bounds=([0.0, 1e-6, 0.0], [np.inf, np.inf, float(t[-1])]))
    require_determined(_lag_jacobian(t, m, tau, theta), y - _lag(t, m, tau, theta),
                       ["Delta p_M", "tau", "theta"], np.array([m, tau, theta]),
                       "the held-piston step responses", "record until the pressure has settled")
    return float(tau), float(m), float(theta)


def _lag_jacobian(t: np.ndarray, dp_m: float, tau: float, theta: float) -> np.ndarray:
    s = np.maximum(t - theta, 0.0)
    e = np.exp(-s / tau)
    on = (t > theta).astype(float)
    return np.column_stack([1.0 - e, -dp_m * e * s / (tau * tau), -dp_m * e * on / tau])


def require_determined(jac: np.ndarray, residual: np.ndarray, names: list[str], theta: np.ndarray,
                       record: str, remedy: str) -> None:
    """A fit without a prior for its parameters: refuse an answer the data do not
    determine (see :mod:`identifiability`) rather than return one point of many."""
    dirs, _ = undetermined_directions(jac, residual, names, theta)
    if dirs:
        raise IdentificationError(f"{record} do not determine "
                                  + "; ".join(d.describe() for d in dirs) + f": {remedy}")


def fit_pressure_lag(tests: list[HeldTest]) -> PressureLag:
    steps = []
    for test in tests:
        for label, chamber, t, y in test.chamber_steps():
            tau, m, theta = _fit_lag(t, y)
            steps.append(ChamberLag(chamber, label, tau, m, theta, t, y))
    mids = []
    for chamber in (1, 2):
        ends = [s.tau for s in steps if s.chamber == chamber]
        if len(ends) == 2:
            mids.append(0.5 * sum(ends))
    if not mids:
        raise IdentificationError("tau_s needs both end-stop tests")
    full = [float(s.y[-1]) for s in steps if s.volume == "full stroke"]
    return PressureLag(float(np.mean(mids)), float(np.mean(full)),
                       float(np.median([s.dead_time for s in steps])), steps,
                       max(t.displacement for t in tests))
