"""Step 4 of the method: the targets a verified step must meet, and the bounded local
refinement (scipy) of the gains when the proposed ones miss them.

Targets (on the closed-loop step, x_d - x_0 = s |step|):

* overshoot  max s (x - x_d) <= 1 mm;
* band       within +-1 mm of x_d from the settle time to the end of the record;
* settle     the settle time (the last entry into the band) <= 1.3 x the open-loop
             full-thrust arrival time at x_d + 0.1 s.

The thesis's own last step was the same: it tuned K_p by simulation runs (section 4.4)
after the analysis had given the starting values.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np
from scipy.optimize import minimize

from . import interface
from .closed_loop import StepResponse, settle_time

OVERSHOOT_MAX = 1e-3  # m
BAND = 1e-3  # m
SETTLE_FACTOR = 1.3
SETTLE_MARGIN = 0.1  # s
# Refinement bounds, as factors on the proposed values, and the initial simplex step.
BOUNDS = {interface.TAU_C: (1 / 3, 3.0), interface.K_P: (1 / 3, 3.0), interface.K_SW: (0.5, 3.0)}
SIMPLEX_STEP = 0.3  # in log units (a factor of 1.35)
# "Near critically damped": no refinement is needed when the proposed step overshoots by
# at most NEAR_OVERSHOOT and is in the band for good within NEAR_SETTLE_FACTOR x the
# open-loop arrival time + NEAR_SETTLE_MARGIN (a well-damped step arrives about when
# full thrust would, the thesis's EXP12 within 2 ms). The refinement stops at the first
# candidate that is near critically damped in that sense.
NEAR_OVERSHOOT = 0.5e-3  # m
NEAR_SETTLE_FACTOR = 1.1
NEAR_SETTLE_MARGIN = 0.02  # s
# Score of a step that meets the targets: settle time in arrival times, plus
# OVERSHOOT_WEIGHT per millimetre of overshoot (1 mm counts as a quarter of the
# arrival time).
OVERSHOOT_WEIGHT = 0.25


@dataclass
class Targets:
    arrival_time: float  # s: open-loop full thrust from x_0 to x_d
    overshoot: float = OVERSHOOT_MAX
    band: float = BAND

    @property
    def deadline(self) -> float:
        return SETTLE_FACTOR * self.arrival_time + SETTLE_MARGIN


@dataclass
class Assessment:
    overshoot: float  # m
    settle_time: float | None  # s; None if outside the band at the end
    final_error: float  # m: x_d - x at the end
    deadline: float
    arrival_time: float
    classification: str
    window_pp: float  # m

    @property
    def overshoot_ok(self) -> bool:
        return self.overshoot <= OVERSHOOT_MAX

    @property
    def band_ok(self) -> bool:
        return self.settle_time is not None

    @property
    def settle_ok(self) -> bool:
        return self.settle_time is not None and self.settle_time <= self.deadline

    @property
    def meets(self) -> bool:
        return self.overshoot_ok and self.band_ok and self.settle_ok

    @property
    def near_critical(self) -> bool:
        return self.meets and self.overshoot <= NEAR_OVERSHOOT \
            and self.settle_time <= NEAR_SETTLE_FACTOR * self.arrival_time + NEAR_SETTLE_MARGIN

    def cost(self, duration: float) -> float:
        """Lower is better. A step that meets the targets scores its settle time in
        arrival times plus a quarter per millimetre of overshoot (at most 1.3 + 0.1 /
        arrival + 0.25); one that misses them scores above every one that meets them."""
        if self.meets:
            return self.settle_time / self.arrival_time + OVERSHOOT_WEIGHT * self.overshoot / 1e-3
        settle = self.settle_time if self.settle_time is not None else duration
        return (100.0 + settle / self.arrival_time + 4.0 * max(0.0, self.overshoot - OVERSHOOT_MAX) / 1e-3
                + abs(self.final_error) / BAND + self.window_pp / BAND
                + (0.0 if self.settle_time is not None else 10.0))

    def as_dict(self) -> dict[str, Any]:
        return {
            "overshoot_mm": self.overshoot * 1e3,
            "settle_time_s": self.settle_time,
            "deadline_s": self.deadline,
            "final_error_mm": self.final_error * 1e3,
            "classification": self.classification,
            "last_second_pp_mm": self.window_pp * 1e3,
            "overshoot_ok": self.overshoot_ok,
            "band_to_end_ok": self.band_ok,
            "settle_ok": self.settle_ok,
            "meets_targets": self.meets,
            "near_critically_damped": self.near_critical,
        }


def assess(resp: StepResponse, targets: Targets) -> Assessment:
    s = resp.direction
    over = max(0.0, float(np.max(s * (resp.x - resp.target))))
    ts = settle_time(resp.t, resp.x, resp.target, targets.band)
    return Assessment(over, ts, float(resp.target - resp.x[-1]), targets.deadline,
                      targets.arrival_time, resp.classification, resp.window_pp)


@dataclass
class Trial:
    gains: dict[str, Any]
    response: StepResponse
    assessment: Assessment
    cost: float


@dataclass
class Refinement:
    start: dict[str, Any]
    best: Trial
    trials: list[Trial] = field(default_factory=list)  # the start first
    stopped_early: bool = False
    runs: int = 0  # co-simulations the search ran (the start's verified step not counted)


class _Done(Exception):
    pass


def refine(evaluate: Callable[[dict[str, Any]], StepResponse], start: dict[str, Any], targets: Targets,
           duration: float, max_evaluations: int,
           on_trial: Callable[[Trial], None] | None = None,
           start_response: StepResponse | None = None) -> Refinement:
    """Bounded Nelder-Mead on log(tau_c), log(K_p), log(K_sw) around ``start`` (scheme
    kept). Ends after ``max_evaluations`` co-simulations, or at the first candidate that
    is near critically damped (:attr:`Assessment.near_critical`). ``start_response``,
    the already verified step of ``start``, saves its co-simulation."""
    names = [n for n in (interface.TAU_C, interface.K_P, interface.K_SW) if float(start.get(n, 0.0)) > 0.0]
    base = np.array([float(start[n]) for n in names])
    lo = np.array([math.log(BOUNDS[n][0]) for n in names])
    hi = np.array([math.log(BOUNDS[n][1]) for n in names])
    trials: list[Trial] = []
    cache: dict[tuple, float] = {}

    def gains_of(u: np.ndarray) -> dict[str, Any]:
        g = dict(start)
        for n, b, ui in zip(names, base, np.clip(u, lo, hi)):
            g[n] = float(b * math.exp(ui))
        return g

    def objective(u: np.ndarray) -> float:
        key = tuple(np.round(np.clip(u, lo, hi), 6))
        if key in cache:
            return cache[key]
        if len(trials) >= max_evaluations + (start_response is not None):
            raise _Done
        g = gains_of(u)
        r = evaluate(g)
        a = assess(r, targets)
        tr = Trial(g, r, a, a.cost(duration))
        trials.append(tr)
        if on_trial is not None:
            on_trial(tr)
        cache[key] = tr.cost
        if a.near_critical:
            raise _Done
        return tr.cost

    if start_response is not None:
        a0 = assess(start_response, targets)
        cache[tuple(np.zeros(len(names)))] = a0.cost(duration)
        trials.append(Trial(dict(start), start_response, a0, a0.cost(duration)))
    n = len(names)
    simplex = np.vstack([np.zeros(n)] + [SIMPLEX_STEP * np.eye(n)[i] * (1 if hi[i] > SIMPLEX_STEP else -1)
                                         for i in range(n)])
    early = False
    try:
        minimize(objective, np.zeros(n), method="Nelder-Mead", bounds=list(zip(lo, hi)),
                 options={"initial_simplex": simplex, "maxfev": max_evaluations, "xatol": 0.01,
                          "fatol": 1e-3})
    except _Done:
        early = bool(trials and trials[-1].assessment.near_critical)
    if not trials:
        raise RuntimeError("refinement ran no co-simulation")
    best = min(trials, key=lambda tr: tr.cost)
    return Refinement(dict(start), best, trials, early, len(trials) - (start_response is not None))
