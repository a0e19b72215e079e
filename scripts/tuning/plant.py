"""The plant FMU alone, driven through its coupling interface with fmpy's FMU2Slave.

Only the names of :mod:`tuning.interface` are used; ``--param`` values are set by the
names the user gives, typed from the FMU's own model description. Each
:class:`PlantRun` is a fresh instance (initialised in the closed mode, both chambers to
supply), so every open-loop test starts from the plant's own initial state and no test
inherits, for example, a drooping supply from the one before.
"""

from __future__ import annotations

import math
import shutil
import tempfile
from ctypes import byref, c_void_p
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np
from fmpy import calloc, extract, free, read_model_description
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)

from . import interface as I

STATUS = ("OK", "Warning", "Discard", "Error", "Fatal", "Pending")


class PlantError(RuntimeError):
    """The plant FMU refused a call, returned a non-finite output or lacks the interface."""


def parse_value(var, text: Any) -> Any:
    """A ``--param`` value typed as the model description declares the variable."""
    if not isinstance(text, str):
        return text
    s = text.strip()
    if var.type == "Real":
        return float(s)
    if var.type in ("Integer", "Enumeration"):
        f = float(s)
        if f != int(f):
            raise ValueError(f"{var.name}: {text!r} is not an integer")
        return int(f)
    if var.type == "Boolean":
        low = s.lower()
        if low in ("true", "1", "yes", "on"):
            return True
        if low in ("false", "0", "no", "off"):
            return False
        raise ValueError(f"{var.name}: {text!r} is not a Boolean")
    return s


class PlantModel:
    """One plant FMU (model description, extracted binary) and the user's parameters."""

    def __init__(self, path: str | Path, params: dict[str, Any] | None = None,
                 step: float = 1e-3):
        self.path = Path(path).resolve()
        if not self.path.is_file():
            raise FileNotFoundError(f"{self.path}: no such plant FMU")
        self.md = read_model_description(str(self.path))
        if self.md.coSimulation is None:
            raise PlantError(f"{self.path.name} is not a Co-Simulation FMU")
        self.vars = {v.name: v for v in self.md.modelVariables}
        self._check_interface()
        self.params = self._typed_params(params or {})
        if not (1e-5 <= step <= 0.1):
            raise ValueError(f"communication step {step} s outside [1e-5, 0.1] s")
        self.step = step
        self._unzipdir: str | None = None

    # ------------------------------------------------------------------ checks
    def _check_interface(self) -> None:
        missing = []
        for name in I.PLANT_INPUTS:
            v = self.vars.get(name)
            if v is None or v.causality != "input" or v.type != "Boolean":
                missing.append(f"{name} (Boolean input)")
        for name in I.PLANT_OUTPUTS:
            v = self.vars.get(name)
            if v is None or v.causality != "output" or v.type != "Real":
                missing.append(f"{name} (Real output)")
        if missing:
            raise PlantError(f"{self.path.name} lacks the coupling interface: " + ", ".join(missing))

    def _typed_params(self, params: dict[str, Any]) -> dict[str, Any]:
        out = {}
        for name, value in params.items():
            v = self.vars.get(name)
            if v is None:
                raise KeyError(f"{self.path.name} has no variable {name!r}")
            if v.causality != "parameter" or v.variability == "constant":
                raise KeyError(f"{name} is a {v.variability} {v.causality} of {self.path.name}, "
                               "not a settable parameter")
            if name in I.PLANT_INPUTS:
                raise KeyError(f"{name} is driven by the tuning tool")
            out[name] = parse_value(v, value)
        return out

    def vr(self, name: str) -> int:
        return int(self.vars[name].valueReference)

    def unzipdir(self) -> str:
        if self._unzipdir is None:
            self._unzipdir = extract(str(self.path), unzipdir=tempfile.mkdtemp(prefix="tune_plant_"))
        return self._unzipdir

    def close(self) -> None:
        if self._unzipdir is not None:
            shutil.rmtree(self._unzipdir, ignore_errors=True)
            self._unzipdir = None

    def __enter__(self) -> "PlantModel":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def run(self, extra_params: dict[str, Any] | None = None) -> "PlantRun":
        """A fresh, initialised instance (closed mode). ``extra_params`` are set on top
        of the user's (used by the optional held-piston test)."""
        params = dict(self.params)
        if extra_params:
            params.update(self._typed_params(extra_params))
        return PlantRun(self, params)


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

    def command(self) -> np.ndarray:
        """Relay command c per row (+1, -1, 0; 2 for both chambers vented)."""
        c = np.zeros(len(self.t), dtype=int)
        for cmd, (e1, e2) in I.VALVES_FOR_COMMAND.items():
            c[(self.valve1 == e1) & (self.valve2 == e2)] = cmd
        c[self.valve1 & self.valve2] = 2
        return c

    def slice(self, i0: int, i1: int | None = None) -> "Record":
        s = slice(i0, i1)
        return Record(self.t[s], self.x[s], self.v[s], self.p1[s], self.p2[s],
                      self.valve1[s], self.valve2[s])


class PlantRun:
    """One instance of the plant, stepped at the model's communication step."""

    def __init__(self, model: PlantModel, params: dict[str, Any]):
        self.model = model
        self.h = model.step
        self.k = 0
        self.messages: list[str] = []
        self._out_vrs = [model.vr(n) for n in I.PLANT_OUTPUTS]
        self._in_vrs = [model.vr(n) for n in I.PLANT_INPUTS]
        self._logger = fmi2CallbackLoggerTYPE(self._log)
        cb = fmi2CallbackFunctions()
        cb.logger = self._logger
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        cb.componentEnvironment = c_void_p(0)
        try:  # fmpy's C proxy formats the variadic message before it reaches Python
            from fmpy.logging import addLoggerProxy

            addLoggerProxy(byref(cb))
        except Exception:
            pass
        self._callbacks = cb
        md = model.md
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=model.unzipdir(),
                             modelIdentifier=md.coSimulation.modelIdentifier,
                             instanceName="plant")
        self._open = False
        self._call(self.fmu.instantiate, callbacks=cb, loggingOn=False)
        self._open = True
        try:
            self._set_params(params)
            self._call(self.fmu.setupExperiment, startTime=0.0)
            self._call(self.fmu.enterInitializationMode)
            self.valves = I.VALVES_FOR_COMMAND[0]
            self._call(self.fmu.setBoolean, self._in_vrs, [int(b) for b in self.valves])
            self._call(self.fmu.exitInitializationMode)
            self.out = self._read()
        except BaseException:
            self.close()
            raise
        self._rows: list[tuple] = []

    # ------------------------------------------------------------------ FMI calls
    def _log(self, env, instance, status, category, message):
        try:
            label = STATUS[status] if 0 <= status < len(STATUS) else str(status)
            self.messages.append(f"{label}: {(message or b'').decode('utf-8', 'replace')}")
        except Exception:  # never raise into the FMU
            pass

    def _call(self, fn: Callable, *args, **kw):
        try:
            return fn(*args, **kw)
        except Exception as e:
            log = "; ".join(self.messages[-5:])
            raise PlantError(f"{self.model.path.name}: {e}" + (f" ({log})" if log else "")) from None

    def _set_params(self, params: dict[str, Any]) -> None:
        for name, value in params.items():
            vr = [self.model.vr(name)]
            typ = self.model.vars[name].type
            if typ == "Real":
                self._call(self.fmu.setReal, vr, [float(value)])
            elif typ in ("Integer", "Enumeration"):
                self._call(self.fmu.setInteger, vr, [int(value)])
            elif typ == "Boolean":
                self._call(self.fmu.setBoolean, vr, [int(bool(value))])
            else:
                self._call(self.fmu.setString, vr, [str(value)])

    def _read(self) -> tuple[float, float, float, float]:
        vals = self._call(self.fmu.getReal, self._out_vrs)
        for name, val in zip(I.PLANT_OUTPUTS, vals):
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
            self._call(self.fmu.setBoolean, self._in_vrs, [int(b) for b in self.valves])

    def command(self, c: int) -> None:
        self.set_valves(I.VALVES_FOR_COMMAND[c])

    def step(self) -> None:
        self._rows.append((self.t, *self.out, *self.valves))
        self._call(self.fmu.doStep, currentCommunicationPoint=self.t, communicationStepSize=self.h)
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
        if not self._open:
            return
        self._open = False
        try:
            self.fmu.terminate()
        except Exception:
            pass
        try:
            self.fmu.freeInstance()
        except Exception:
            pass

    def __enter__(self) -> "PlantRun":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
