"""Evaluate a scenario's ``[expect]`` table against simulated metrics.

Asserted keys (everything else, notably ``thesis_*``, is informational):

closed loop
    ``classification``            metrics.classification equals it
    ``pp_min_mm``                 oscillation peak-to-peak (last 1 s) >= value
    ``pp_mm = [lo, hi]``          lo <= p-p (last 1 s) <= hi
    ``pp_greater_than = ID``      p-p (last 1 s) > that case's
    ``final_error_max_mm``        |final error| <= value
    ``final_error_not_less_than = ID``  |final error| >= that case's
    ``final_error_less_than = ID``  |final error| < that case's
    ``at_rest_at_end = true``     the piston does not move over the last 0.3 s of the record
                                  (p-p exactly 0: stuck, or against a stop)
    ``overshoot_max_mm``          overshoot <= value
    ``overshoot_pct = [lo, hi]``  lo <= overshoot % of step <= hi
    ``settle_time_s = [lo, hi]``  settle time (+-1 mm) within, and it must settle
    ``settle_slower_than = ID``   settles later than that case (never settling counts as later)
    ``t90_slower_than = ID``      reaches 90 % of the step later than that case
    ``stationary_spells_min``     at least this many stuck spells (``stationary_spell_min_s``
                                  long, within ``stationary_spell_window_mm`` of the target)
    ``worse_than = ID``, ``worse_factor``  never settles in +-1 mm, or settles at least
                                  factor x later than that case
open loop
    ``stroke_time_s = [lo, hi]``  time to within 1 mm of the far stop
    ``faster_than`` / ``slower_than = [IDs]``  stroke time below / above those cases'
    ``same_position_as = ID``, ``same_position_tol_mm``  position traces agree at common times
    ``peak_velocity_lower_than = ID``
    ``peak_reverse_speed_lower_than = ID``  lower peak speed on the return stroke
    ``reversal_at``, ``reversal_overrun_max_mm``, ``return_min_mm``  the reversal run
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from pneumatic_fmu.core import metrics as M
from pneumatic_fmu.core.metrics import Metrics
from pneumatic_fmu.core.results import Result
from pneumatic_fmu.core.scenarios import Scenario

INFO_PREFIX = "thesis_"
AUX_KEYS = {"same_position_tol_mm", "worse_factor", "stationary_spell_min_s",
            "stationary_spell_window_mm", "reversal_overrun_max_mm", "return_min_mm"}


@dataclass
class Check:
    case: str
    name: str
    ok: bool
    detail: str

    def __str__(self) -> str:
        return f"[{'PASS' if self.ok else 'FAIL'}] {self.case} {self.name}: {self.detail}"


def _inf(v: float | None) -> float:
    return math.inf if v is None else v


def _f(v: float | None, spec: str = ".3f") -> str:
    return "none" if v is None else format(v, spec)


def check(scn: Scenario, res: Result, m: Metrics,
          other: Callable[[str], tuple[Result, Metrics]]) -> list[Check]:
    out: list[Check] = []
    e = scn.expect

    def add(name: str, ok: bool, detail: str) -> None:
        out.append(Check(scn.id, name, bool(ok), detail))

    for key, val in e.items():
        if key.startswith(INFO_PREFIX) or key in AUX_KEYS:
            continue
        if key == "classification":
            add(key, m.classification == val, f"{m.classification} (expected {val}; p-p last 1 s "
                f"{m.window_pp_mm:.2f} mm, {m.reversals} reversals)")
        elif key == "pp_min_mm":
            add(key, m.window_pp_mm >= val, f"p-p {m.window_pp_mm:.2f} mm >= {val} mm")
        elif key == "pp_mm":
            lo, hi = val
            add(key, lo <= m.window_pp_mm <= hi, f"p-p {m.window_pp_mm:.2f} mm in [{lo}, {hi}] mm")
        elif key == "pp_greater_than":
            om = other(val)[1]
            add(key, m.window_pp_mm > om.window_pp_mm,
                f"p-p {m.window_pp_mm:.2f} mm > {val}'s {om.window_pp_mm:.2f} mm")
        elif key == "final_error_max_mm":
            fe = m.final_error_mm
            add(key, fe is not None and abs(fe) <= val, f"|final error| {_f(fe and abs(fe), '.3f')} mm <= {val} mm")
        elif key == "final_error_not_less_than":
            om = other(val)[1]
            add(key, abs(m.final_error_mm) >= abs(om.final_error_mm),
                f"|final error| {abs(m.final_error_mm):.3f} mm >= {val}'s {abs(om.final_error_mm):.3f} mm")
        elif key == "final_error_less_than":
            om = other(val)[1]
            add(key, abs(m.final_error_mm) < abs(om.final_error_mm),
                f"|final error| {abs(m.final_error_mm):.3f} mm < {val}'s {abs(om.final_error_mm):.3f} mm")
        elif key == "at_rest_at_end":
            at_rest = m.tail_pp_mm == 0.0
            add(key, at_rest == bool(val), f"p-p over the last {M.TAIL:g} s {m.tail_pp_mm:.3f} mm "
                f"({'at rest' if at_rest else 'moving'}; expected {'at rest' if val else 'moving'})")
        elif key == "overshoot_max_mm":
            add(key, m.overshoot_mm <= val, f"overshoot {m.overshoot_mm:.3f} mm <= {val} mm")
        elif key == "overshoot_pct":
            lo, hi = val
            add(key, m.overshoot_pct is not None and lo <= m.overshoot_pct <= hi,
                f"overshoot {_f(m.overshoot_pct, '.2f')} % in [{lo}, {hi}] %")
        elif key == "settle_time_s":
            lo, hi = val
            st = m.settle_time_s
            add(key, st is not None and lo <= st <= hi, f"settle time {_f(st)} s in [{lo}, {hi}] s")
        elif key == "settle_slower_than":
            om = other(val)[1]
            add(key, _inf(m.settle_time_s) > _inf(om.settle_time_s),
                f"settle {_f(m.settle_time_s)} s > {val}'s {_f(om.settle_time_s)} s")
        elif key == "t90_slower_than":
            om = other(val)[1]
            add(key, _inf(m.t90_s) > _inf(om.t90_s), f"t90 {_f(m.t90_s)} s > {val}'s {_f(om.t90_s)} s")
        elif key == "stationary_spells_min":
            add(key, (m.stationary_spells or 0) >= val,
                f"{m.stationary_spells} stuck spells >= {e.get('stationary_spell_min_s', 0.02)} s "
                f"within {e.get('stationary_spell_window_mm', 20.0)} mm of target (need {val})")
        elif key == "worse_than":
            om = other(val)[1]
            factor = float(e.get("worse_factor", 2.0))
            ok = m.settle_time_s is None or (
                om.settle_time_s is not None and m.settle_time_s >= factor * om.settle_time_s)
            add(key, ok, f"settle {_f(m.settle_time_s)} s vs {val}'s {_f(om.settle_time_s)} s "
                f"(needs none or >= {factor}x); final error {m.final_error_mm:+.2f} mm vs "
                f"{om.final_error_mm:+.2f} mm; IAE {m.iae_mm_s:.1f} vs {om.iae_mm_s:.1f} mm s")
        elif key == "stroke_time_s":
            lo, hi = val
            st = m.stroke_time_s
            add(key, st is not None and lo <= st <= hi, f"stroke time {_f(st)} s in [{lo}, {hi}] s")
        elif key in ("faster_than", "slower_than"):
            for oid in (val if isinstance(val, list) else [val]):
                om = other(oid)[1]
                a, b = _inf(m.stroke_time_s), _inf(om.stroke_time_s)
                ok = a < b if key == "faster_than" else a > b
                add(f"{key} {oid}", ok, f"stroke time {_f(m.stroke_time_s)} s "
                    f"{'<' if key == 'faster_than' else '>'} {oid}'s {_f(om.stroke_time_s)} s")
        elif key == "same_position_as":
            ores = other(val)[0]
            tol = float(e.get("same_position_tol_mm", 1.0))
            xo = np.interp(res.t, ores.t, ores.x)
            common = res.t <= ores.t[-1] + 1e-12
            dev = float(np.max(np.abs(res.x[common] - xo[common]))) * 1e3
            add(key, dev <= tol, f"max |x - x_{val}| {dev:.3f} mm <= {tol} mm")
        elif key == "peak_velocity_lower_than":
            om = other(val)[1]
            add(key, m.peak_velocity < om.peak_velocity,
                f"peak velocity {m.peak_velocity:.4f} m/s < {val}'s {om.peak_velocity:.4f} m/s")
        elif key == "peak_reverse_speed_lower_than":
            ores = other(val)[0]
            a = float(-np.min(res.columns["piston.v"]))
            b = float(-np.min(ores.columns["piston.v"]))
            add(key, a < b, f"peak return speed {a:.4f} m/s < {val}'s {b:.4f} m/s")
        elif key == "reversal_at":
            x = res.x
            ipk = int(np.argmax(x))
            peak = float(x[ipk])
            over = (peak - float(val)) * 1e3
            back = (peak - float(np.min(x[ipk:]))) * 1e3
            omax = float(e.get("reversal_overrun_max_mm", 40.0))
            rmin = float(e.get("return_min_mm", 50.0))
            add("reversal overrun", 0.0 <= over <= omax,
                f"peak {peak * 1e3:.1f} mm, {over:.1f} mm past the reversal point (0..{omax} mm)")
            add("return stroke", back >= rmin, f"travels back {back:.1f} mm from the peak (>= {rmin} mm)")
        else:
            add(key, False, f"unknown expectation key {key!r}")
    return out
