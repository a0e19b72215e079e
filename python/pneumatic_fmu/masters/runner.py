"""A scenario on a master named by the table :data:`MASTERS`, with its metrics; a small
in-process cache for tests and reports."""

from __future__ import annotations

import json
from typing import Any, Callable

from pneumatic_fmu.core import metrics
from pneumatic_fmu.core.coupling import prepare_closed_loop
from pneumatic_fmu.core.results import Result
from pneumatic_fmu.core.scenarios import Scenario, get
from .base import Master, simulate


def _fmpy(coupling: str) -> Master:
    from .fmpy import FmpyMaster

    return FmpyMaster(coupling)


def _require(library: str, master: str) -> None:
    """A master's co-simulation library, or an error saying how to install it (installed from
    the wheel, libcosimpy and ecospy are the extras "libcosim" and "ecos", pyproject.toml)."""
    import importlib.util

    if importlib.util.find_spec(library) is None:
        raise ModuleNotFoundError(
            f"the {master} master needs the Python package {library}: pip install "
            f"'pneumatic-fmu[{master}]' (installed from the wheel) or -r requirements.txt")


def _libcosim(coupling: str) -> Master:
    _require("libcosimpy", "libcosim")
    from .libcosim import LibcosimMaster

    return LibcosimMaster(coupling)


def _ecos(coupling: str) -> Master:
    _require("ecospy", "ecos")
    from .ecos import EcosMaster

    return EcosMaster(coupling)


# master name -> factory(coupling); each imports its co-simulation library only when used
MASTERS: dict[str, Callable[[str], Master]] = {"fmpy": _fmpy, "libcosim": _libcosim, "ecos": _ecos}


def make_master(name: str, coupling: str = "jacobi") -> Master:
    if name not in MASTERS:
        raise ValueError(f"master must be one of {tuple(MASTERS)}, got {name!r}")
    return MASTERS[name](coupling)


def run_closed_loop(scn: Scenario, master: str = "fmpy", plant_path=None, controller_path=None,
                    step: float | None = None, coupling: str = "jacobi", feedback: str = "sensor",
                    overrides: dict[str, Any] | None = None,
                    progress: Callable[[float], None] | None = None) -> Result:
    """One closed-loop scenario (plant + controller) on a fresh master."""
    with make_master(master, coupling) as m:
        loop = prepare_closed_loop(scn, plant_path, controller_path, step, feedback, overrides)
        return simulate(m, loop, progress)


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
