"""The one place the tuning tool uses the project's co-simulation masters (:mod:`pneumatic_fmu.masters`).

A closed-loop step is run through the public entry :func:`pneumatic_fmu.masters.runner.run` (fmpy
master, the project's coupling and feedback wiring) and reduced to the few arrays and
figures the tool needs, so a change of the masters' API is a change here only (the
open-loop tests use the fmpy slave of :mod:`~pneumatic_fmu.tuning.plant`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from . import interface

MASTER = "fmpy"


def settle_time(t: np.ndarray, x: np.ndarray, target: float, band: float) -> float | None:
    """The project's settle-time definition (:func:`pneumatic_fmu.core.metrics.settle_time`): the last
    entry into target +- band, None if outside it at the end."""
    from pneumatic_fmu.core.metrics import settle_time as _settle

    return _settle(t, x, target, band)


@dataclass
class StepResponse:
    """A closed-loop step of the DualModeController on the plant."""

    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    mode: np.ndarray | None  # controller mode per row, if the controller reports it
    start: float
    target: float
    gains: dict[str, Any]
    classification: str  # settled / limit_cycle / unstable / moving (pneumatic_fmu.core.metrics)
    window_pp: float  # m: peak-to-peak over the last second

    @property
    def direction(self) -> float:
        return 1.0 if self.target >= self.start else -1.0


def step_response(plant_path: str | Path, controller_path: str | Path, plant_params: dict[str, Any],
                  gains: dict[str, Any], start: float, target: float, duration: float,
                  step: float | None = None) -> StepResponse:
    from pneumatic_fmu.masters import runner
    from pneumatic_fmu.core.scenarios import Scenario

    scn = Scenario(id="TUNE", kind="closed_loop", table="-", title="scripts/tune verification",
                   start=start, target=target, duration=duration, step=step,
                   plant=dict(plant_params), controller=dict(gains))
    res, met = runner.run(scn, master=MASTER, plant_path=plant_path, controller_path=controller_path)
    mode = res.get("controller.mode")
    return StepResponse(
        t=np.asarray(res.t, dtype=float),
        x=np.asarray(res.columns[interface.POSITION], dtype=float),
        v=np.asarray(res.columns[interface.VELOCITY], dtype=float),
        mode=None if mode is None else np.asarray(mode),
        start=start, target=target, gains=dict(gains),
        classification=met.classification, window_pp=met.window_pp_mm * 1e-3)
