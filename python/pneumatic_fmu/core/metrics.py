"""Step-response metrics and the settled / limit-cycle / unstable classification.

Definitions (x = plant ``piston.x``, x_d = target, x_0 = start, s = sign(x_d - x_0)):

settle time
    Positioning band +-``BAND`` = 1 mm around x_d (the thesis's "+-1 mm", section 5.8).
    The last instant the position *entered* the band and stayed in it to the end of the
    record; ``None`` if it is outside the band at the end. (0 if it never left.)
overshoot
    max over the record of s (x - x_d), clipped at 0: how far the piston went past the
    target in the direction of the move; in mm and in % of |x_d - x_0|.
final error
    x_d - x at the end of the record (signed, mm); ``|final error|`` is used for bounds.
tail peak-to-peak
    max(x) - min(x) over the last ``TAIL`` = 0.3 s of the record.
t90
    first time the piston has covered 90 % of the step, s (speed of response).
IAE
    integral of |x_d - x| dt over the record, m s.

Classification (on the last ``CLASS_WINDOW`` = 1.0 s, long enough for several periods of
the 3-5 Hz pneumatic oscillation; the last 0.3 s alone can hold less than one period):

* ``unstable``     window peak-to-peak >= 10 mm with at least 2 reversals of motion (a
                   sustained oscillation ten times the thesis's +-1 mm accuracy);
* ``limit_cycle``  1 mm <= window peak-to-peak < 10 mm with at least 2 reversals of motion
                   (a sustained oscillation larger than the +-1 mm accuracy the thesis
                   reports for its best controller; EXP9's "about 4 mm" lies inside);
* ``settled``      window peak-to-peak < 1 mm;
* ``moving``       none of these: >= 1 mm of motion in the window without oscillation
                   (still creeping towards the target when the record ends).

A "reversal of motion" is a sign change of the velocity between samples where
|v| >= ``V_REV`` = 5 mm/s (below that the piston is treated as at rest).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from .results import Result

BAND = 1e-3  # m
# the result columns compute() reads (a run recorded for its metrics only needs these)
COLUMNS_READ = ("time", "target.x", "piston.x", "piston.v", "piston.stuck")
TAIL = 0.3  # s
CLASS_WINDOW = 1.0  # s
PP_LIMIT_CYCLE = 1e-3  # m
PP_UNSTABLE = 10e-3  # m
V_REV = 5e-3  # m/s
MIN_REVERSALS = 2
STUCK_V = 1e-4  # m/s, used only if the plant has no piston.stuck output


@dataclass
class Metrics:
    case: str
    step_mm: float | None
    settle_time_s: float | None
    overshoot_mm: float | None
    overshoot_pct: float | None
    final_error_mm: float | None
    tail_pp_mm: float
    window_pp_mm: float
    reversals: int
    classification: str
    t90_s: float | None
    iae_mm_s: float | None
    peak_velocity: float
    stationary_spells: int | None = None
    stroke_time_s: float | None = None

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def _window(t: np.ndarray, length: float) -> np.ndarray:
    return t >= t[-1] - length - 1e-12


def count_reversals(v: np.ndarray, v_min: float = V_REV) -> int:
    sig = np.sign(v[np.abs(v) >= v_min])
    if sig.size < 2:
        return 0
    return int(np.count_nonzero(sig[1:] != sig[:-1]))


def settle_time(t: np.ndarray, x: np.ndarray, target: float, band: float = BAND) -> float | None:
    inside = np.abs(x - target) <= band
    if not inside[-1]:
        return None
    outside = np.nonzero(~inside)[0]
    if outside.size == 0:
        return float(t[0])
    return float(t[outside[-1] + 1])


def held_settle_time(settle_time_s: float | None, duration: float, hold: float = CLASS_WINDOW) -> float | None:
    """``settle_time_s`` if the run then stays in the band for at least ``hold`` s before the
    record ends at ``duration``, else None: a settle time in the record's last moments is an
    oscillation passing through the band, not an arrival (used by the sweep maps)."""
    if settle_time_s is None or settle_time_s > duration - hold + 1e-9:
        return None
    return settle_time_s


def classify(t: np.ndarray, x: np.ndarray, v: np.ndarray, window: float = CLASS_WINDOW):
    w = _window(t, window)
    pp = float(np.ptp(x[w]))
    rev = count_reversals(v[w])
    if pp >= PP_UNSTABLE and rev >= MIN_REVERSALS:
        cls = "unstable"
    elif pp >= PP_LIMIT_CYCLE and rev >= MIN_REVERSALS:
        cls = "limit_cycle"
    elif pp < PP_LIMIT_CYCLE:
        cls = "settled"
    else:
        cls = "moving"
    return cls, pp, rev


def stationary_spells(res: Result, target: float, window: float, min_len: float) -> int:
    """Number of separate intervals >= min_len with the piston stuck and |x - x_d| <= window."""
    t, x = res.t, res.x
    if res.has("piston.stuck"):
        stuck = res.columns["piston.stuck"].astype(bool)
    else:
        stuck = np.abs(res.columns["piston.v"]) < STUCK_V
    mask = stuck & (np.abs(x - target) <= window)
    # first and last sample of each run of True
    edges = np.diff(np.concatenate(([0], mask.astype(np.int8), [0])))
    first, last = np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0] - 1
    return int(np.count_nonzero(t[last] - t[first] >= min_len - 1e-12))


def stroke_time(res: Result, L: float | None = None, tol: float = 1e-3) -> float | None:
    """Open loop: first time the piston is within tol of the far end stop (x >= L - tol)."""
    x, t = res.x, res.t
    if L is None:
        L = float(res.meta.get("plant_params", {}).get("cylinder.L", 0.3))
    idx = np.nonzero(x >= L - tol)[0]
    return float(t[idx[0]]) if idx.size else None


def compute(res: Result, target: float | None = None, start: float | None = None,
            spell_window: float = 0.02, spell_min: float = 0.02, L: float | None = None) -> Metrics:
    t, x = res.t, res.x
    v = res.columns["piston.v"]
    if target is None:
        tx = res.columns.get("target.x")
        target = float(tx[-1]) if tx is not None and np.isfinite(tx[-1]) else None
    if start is None:
        start = float(x[0])
    cls, wpp, rev = classify(t, x, v)
    tail_pp = float(np.ptp(x[_window(t, TAIL)]))
    peak_v = float(np.max(np.abs(v)))
    if target is None:  # open loop
        return Metrics(res.scenario, None, None, None, None, None, tail_pp * 1e3, wpp * 1e3, rev,
                       cls, None, None, peak_v, None, stroke_time(res, L))
    step = target - start
    s = 1.0 if step >= 0 else -1.0
    over = max(0.0, float(np.max(s * (x - target))))
    over_pct = 100.0 * over / abs(step) if step != 0 else None
    covered = s * (x - start)
    i90 = np.nonzero(covered >= 0.9 * abs(step))[0]
    t90 = float(t[i90[0]]) if i90.size else None
    iae = float(np.sum(np.abs(target - x)[:-1] * np.diff(t)))
    return Metrics(
        case=res.scenario,
        step_mm=step * 1e3,
        settle_time_s=settle_time(t, x, target),
        overshoot_mm=over * 1e3,
        overshoot_pct=over_pct,
        final_error_mm=(target - float(x[-1])) * 1e3,
        tail_pp_mm=tail_pp * 1e3,
        window_pp_mm=wpp * 1e3,
        reversals=rev,
        classification=cls,
        t90_s=t90,
        iae_mm_s=iae * 1e3,
        peak_velocity=peak_v,
        stationary_spells=stationary_spells(res, target, spell_window, spell_min),
    )


def fmt(m: Metrics) -> str:
    def f(v, spec=".2f", unit=""):
        return "-" if v is None else f"{v:{spec}}{unit}"

    if m.step_mm is None:
        return (f"{m.case}: open loop; stroke time {f(m.stroke_time_s, '.3f', ' s')}, "
                f"peak velocity {m.peak_velocity:.3f} m/s, tail p-p {m.tail_pp_mm:.2f} mm")
    return (
        f"{m.case}: step {m.step_mm:+.0f} mm | {m.classification} | settle (+-1 mm) "
        f"{f(m.settle_time_s, '.3f', ' s')} | overshoot {f(m.overshoot_mm, '.2f', ' mm')}"
        f" ({f(m.overshoot_pct, '.1f', ' %')}) | final error {f(m.final_error_mm, '+.2f', ' mm')}"
        f" | p-p last 0.3 s {m.tail_pp_mm:.2f} mm, last 1 s {m.window_pp_mm:.2f} mm"
        f" | t90 {f(m.t90_s, '.3f', ' s')} | stuck spells {m.stationary_spells}"
    )
