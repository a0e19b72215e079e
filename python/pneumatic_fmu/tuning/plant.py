"""The plant FMU alone, driven through its coupling interface on fmpy's FMU2Slave.

Only the names of :mod:`~pneumatic_fmu.tuning.interface` are used; ``--param`` values are set by the
names the user gives, typed from the FMU's own model description. Each
:class:`PlantRun` is a fresh instance (initialised in the closed mode, both chambers to
supply), so every open-loop test starts from the plant's own initial state and no test
inherits, for example, a drooping supply from the one before.

The instance is the project's :class:`pneumatic_fmu.masters.fmpy.FmpySlave` (fmpy's FMU2Slave
with typed access and the shared log dispatcher) and the model description its
:class:`pneumatic_fmu.core.fmu_model.FmuInfo`; with :mod:`~pneumatic_fmu.tuning.closed_loop` these are the package's
only uses of the co-simulation package.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np

from pneumatic_fmu.core.fmu_model import FmuInfo
from pneumatic_fmu.masters.fmpy import FmpySlave

from . import interface


class PlantError(RuntimeError):
    """The plant FMU refused a call, returned a non-finite output or lacks the interface."""


class PlantModel:
    """One plant FMU (model description, extracted binary) and the user's parameters."""

    def __init__(self, path: str | Path, params: dict[str, Any] | None = None,
                 step: float = 1e-3):
        self.path = Path(path).resolve()
        if not self.path.is_file():
            raise FileNotFoundError(f"{self.path}: no such plant FMU")
        self.info = FmuInfo.load(self.path)
        if self.info.model_description.coSimulation is None:
            raise PlantError(f"{self.path.name} is not a Co-Simulation FMU")
        self._check_interface()
        self.params = self._typed_params(params or {})
        if not (1e-5 <= step <= 0.1):
            raise ValueError(f"communication step {step} s outside [1e-5, 0.1] s")
        self.step = step

    # ------------------------------------------------------------------ checks
    def _check_interface(self) -> None:
        missing = []
        for names, causality, typ in ((interface.PLANT_INPUTS, "input", "Boolean"), (interface.PLANT_OUTPUTS, "output", "Real")):
            for name in names:
                v = self.info.variables.get(name)
                if v is None or v.causality != causality or v.type != typ:
                    missing.append(f"{name} ({typ} {causality})")
        if missing:
            raise PlantError(f"{self.path.name} lacks the coupling interface: " + ", ".join(missing))

    def _typed_params(self, params: dict[str, Any]) -> dict[str, Any]:
        out = {}
        for name, value in params.items():
            v = self.info.variables.get(name)
            if v is None:
                raise KeyError(f"{self.path.name} has no variable {name!r}")
            if v.causality != "parameter":
                raise KeyError(f"{name} is a {v.causality} of {self.path.name}, not a settable parameter")
            out[name] = v.coerce(value)
        return out

    def close(self) -> None:
        self.info.cleanup()

    def __enter__(self) -> "PlantModel":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def run(self) -> "PlantRun":
        """A fresh, initialised instance in the closed mode."""
        return PlantRun(self, self.params)


@dataclass
class Record:
    """Plant outputs at the communication points and the valve inputs applied over the
    step that starts at each row."""

    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    p1: np.ndarray
    p2: np.ndarray
    valve1: np.ndarray
    valve2: np.ndarray

    @property
    def dp(self) -> np.ndarray:
        return self.p1 - self.p2


class PlantRun:
    """One instance of the plant, stepped at the model's communication step."""

    def __init__(self, model: PlantModel, params: dict[str, Any]):
        self.model = model
        self.h = model.step
        self.k = 0
        self.slave: FmpySlave | None = None
        self._rows: list[tuple] = []
        try:
            self.slave = self._call(FmpySlave, model.info, "plant")
            self._read_outputs = self.slave.reader(list(interface.PLANT_OUTPUTS))
            self._write_valves = self.slave.writer(list(interface.PLANT_INPUTS))
            self.valves = interface.VALVES_FOR_COMMAND[0]
            self._call(self.slave.setup, params)
            self._call(self._write_valves, list(self.valves))
            self._call(self.slave.exit_initialization)
            self.out = self._read()
        except BaseException:
            self.close()
            raise

    # ------------------------------------------------------------------ FMI calls
    def _call(self, fn: Callable, *args, **kw):
        try:
            return fn(*args, **kw)
        except Exception as e:  # fmpy raises FMICallException, or a plain Exception on instantiation
            log = "; ".join(self.slave.errors()[-5:]) if self.slave is not None else ""
            raise PlantError(f"{self.model.path.name}: {e}" + (f" (FMU log: {log})" if log else "")) from None

    def _read(self) -> tuple[float, float, float, float]:
        vals = self._call(self._read_outputs)
        for name, val in zip(interface.PLANT_OUTPUTS, vals):
            if not math.isfinite(val):
                raise PlantError(f"{self.model.path.name}: output {name} = {val} at t = {self.t:.4f} s")
        return tuple(vals)

    # ------------------------------------------------------------------ stepping
    @property
    def t(self) -> float:
        return self.k * self.h

    @property
    def x(self) -> float:
        return self.out[0]

    @property
    def v(self) -> float:
        return self.out[1]

    def p(self, chamber: int) -> float:
        """Pressure of chamber 1 or 2, Pa."""
        return self.out[1 + chamber]

    @property
    def dp(self) -> float:
        return self.out[2] - self.out[3]

    def set_valves(self, valves: tuple[bool, bool]) -> None:
        if tuple(valves) != self.valves:
            self.valves = (bool(valves[0]), bool(valves[1]))
            self._call(self._write_valves, list(self.valves))

    def command(self, c: int) -> None:
        self.set_valves(interface.VALVES_FOR_COMMAND[c])

    def step(self) -> None:
        self._rows.append((self.t, *self.out, *self.valves))
        self._call(self.slave.fmu.doStep, currentCommunicationPoint=self.t, communicationStepSize=self.h)
        self.k += 1
        self.out = self._read()

    def run_until(self, done: Callable[["PlantRun"], bool], t_max: float) -> bool:
        """Step until ``done(self)`` (checked after every step) or ``t_max`` more seconds;
        True if ``done`` fired."""
        n = int(round(t_max / self.h))
        for _ in range(n):
            self.step()
            if done(self):
                return True
        return False

    def record(self) -> Record:
        rows = self._rows + [(self.t, *self.out, *self.valves)]
        a = np.array(rows, dtype=float)
        return Record(a[:, 0], a[:, 1], a[:, 2], a[:, 3], a[:, 4], a[:, 5] > 0.5, a[:, 6] > 0.5)

    def close(self) -> None:
        if self.slave is not None:
            try:
                self.slave.close()
            finally:
                self.slave = None

    def __enter__(self) -> "PlantRun":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
