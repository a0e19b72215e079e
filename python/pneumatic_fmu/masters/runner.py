"""Run a scenario with the chosen master; a small in-process cache for tests and reports."""

from __future__ import annotations

import json
from typing import Any

from pneumatic_fmu.core import metrics
from pneumatic_fmu.core.results import Result
from pneumatic_fmu.core.scenarios import Scenario, get
from .registry import MASTERS, run_closed_loop


_cache: dict[str, tuple[Result, metrics.Metrics]] = {}


def _key(scn: Scenario, master: str, step: float | None, overrides: dict | None, **kw) -> str:
    return json.dumps([scn.id, master, step, sorted((overrides or {}).items()), sorted(kw.items()),
                       scn.plant, scn.controller, scn.start, scn.target, scn.duration], default=str)


def run(scn: Scenario | str, master: str = "fmpy", step: float | None = None,
        overrides: dict[str, Any] | None = None, cache: bool = False,
        plant_path=None, controller_path=None, **kw) -> tuple[Result, metrics.Metrics]:
    if isinstance(scn, str):
        scn = get(scn)
    if master not in MASTERS:
        raise ValueError(f"master must be one of {tuple(MASTERS)}")
    key = _key(scn, master, step, overrides, plant=str(plant_path), ctrl=str(controller_path), **kw)
    if cache and key in _cache:
        return _cache[key]
    if scn.kind == "open_loop":
        from .openloop import run_open_loop

        res = run_open_loop(scn, plant_path=plant_path, step=step, overrides=overrides,
                            **{k: v for k, v in kw.items() if k in ("feedback",)})
    else:
        res = run_closed_loop(scn, master, plant_path=plant_path, controller_path=controller_path,
                              step=step, overrides=overrides, **kw)
    m = metrics_for(scn, res)
    if cache:
        _cache[key] = (res, m)
    return res, m


def metrics_for(scn: Scenario, res: Result) -> metrics.Metrics:
    """The metrics of a run of ``scn`` (closed loop: target and start as the run applied them)."""
    if scn.kind == "open_loop":
        return metrics.compute(res, target=None, start=scn.start)
    target = res.meta.get("controller_params", {}).get("target.x", scn.target)
    start = res.meta.get("plant_params", {}).get("initial.x", scn.start)
    exp = scn.expect
    return metrics.compute(res, target=target, start=start,
                     spell_window=float(exp.get("stationary_spell_window_mm", 20.0)) * 1e-3,
                     spell_min=float(exp.get("stationary_spell_min_s", 0.02)))
