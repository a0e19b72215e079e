"""Closed-loop co-simulation master on fmpy's low-level FMU2Slave.

The coupling order mirrors libcosim's fixed-step algorithm exactly (see
:mod:`cosim.coupling` for the order and the one-step delay it adds), so this master and
:mod:`cosim.master_libcosim` run the same discrete system.
"""

from __future__ import annotations

import sys
import time as _time
from ctypes import byref, c_void_p
from pathlib import Path
from typing import Any, Callable

from fmpy import calloc, free
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)

from .coupling import COUPLINGS, SystemSetup, comm_time, prepare_closed_loop
from .fmu_model import FmuInfo, TypedAccess
from .results import CONTROLLER_PREFIX, Recorder, Result
from .scenarios import Scenario

STATUS = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"]
# fmpy's native logger proxy (which formats the variadic message in C) keeps ONE global
# Python logger: the last callbacks struct passed to addLoggerProxy receives the messages of
# every instance. So all callbacks structs share one dispatcher, and each struct gets its own
# componentEnvironment, which the FMU hands back with every message, to find its sink.
_SINKS: dict[int, tuple[list, int]] = {}
_UNROUTED: list = []
_next_env = [1]


def _dispatch(env, instance_name, status, category, message):
    try:
        rec = (
            (instance_name or b"").decode("utf-8", "replace"),
            int(status),
            (category or b"").decode("utf-8", "replace"),
            (message or b"").decode("utf-8", "replace"),
        )
        sink, echo_level = _SINKS.get(int(env or 0), (_UNROUTED, 3))
        sink.append(rec)
        if rec[1] >= echo_level:
            label = STATUS[rec[1]] if 0 <= rec[1] < len(STATUS) else str(rec[1])
            print(f"[{rec[0]}] {label} {rec[2]}: {rec[3]}", file=sys.stderr)
    except Exception:  # never raise into the FMU
        pass


_DISPATCH = fmi2CallbackLoggerTYPE(_dispatch)


def make_callbacks(sink: list, echo_level: int = 3):
    """FMI 2.0 callbacks whose logger appends (instance, status, category, message) to sink.

    Messages with status >= echo_level are also printed to stderr.
    """
    env = _next_env[0]
    _next_env[0] += 1
    _SINKS[env] = (sink, echo_level)
    cb = fmi2CallbackFunctions()
    cb.logger = _DISPATCH
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    cb.componentEnvironment = c_void_p(env)
    try:  # formats the variadic message in C before it reaches Python
        from fmpy.logging import addLoggerProxy

        addLoggerProxy(byref(cb))
    except Exception:
        pass
    return cb


class Slave:
    """One instantiated FMU with typed, name-based access."""

    def __init__(self, info: FmuInfo, instance_name: str, log_sink: list | None = None,
                 logging_on: bool = False, echo_level: int = 3):
        self.info = info
        self.name = instance_name
        self.messages: list = log_sink if log_sink is not None else []
        self.fmu = FMU2Slave(
            guid=info.guid,
            unzipDirectory=info.unzipdir(),
            modelIdentifier=info.model_identifier,
            instanceName=instance_name,
        )
        self.callbacks = make_callbacks(self.messages, echo_level)
        self.fmu.instantiate(callbacks=self.callbacks, loggingOn=logging_on)
        self.io = TypedAccess(self.fmu, info)
        self._open = True

    def close(self) -> None:
        if not self._open:
            return
        self._open = False
        try:
            self.fmu.terminate()
        except Exception:
            pass
        self.fmu.freeInstance()
        _SINKS.pop(int(self.callbacks.componentEnvironment or 0), None)


def _transfer(setup: SystemSetup, plant_out: dict, ctrl_out: dict,
              plant_pending: dict, ctrl_pending: dict) -> None:
    for c in setup.connections:
        if c.src == "plant":
            ctrl_pending[c.dst_name] = plant_out[c.src_name]
        else:
            plant_pending[c.dst_name] = ctrl_out[c.src_name]


def run_closed_loop(
    scn: Scenario,
    plant_path: str | Path | None = None,
    controller_path: str | Path | None = None,
    step: float | None = None,
    coupling: str = "jacobi",
    feedback: str = "sensor",
    overrides: dict[str, Any] | None = None,
    progress: Callable[[float], None] | None = None,
) -> Result:
    """Run one closed-loop scenario (plant + controller) and return the time series."""
    if coupling not in COUPLINGS:
        raise ValueError(f"coupling must be one of {COUPLINGS}")
    loop = prepare_closed_loop(scn, plant_path, controller_path, step, feedback, overrides)
    plant_info, ctrl_info, setup = loop.plant, loop.controller, loop.setup
    h, h_ns, n_steps = loop.step, loop.h_ns, loop.n_steps

    plant = ctrl = None
    wall0 = _time.perf_counter()
    try:
        plant = Slave(plant_info, "plant")
        ctrl = Slave(ctrl_info, "controller")

        # ---------------------------------------------------------- instantiated state
        plant.io.set(setup.plant_params)
        ctrl.io.set(setup.controller_params)
        for s in (plant, ctrl):
            s.fmu.setupExperiment(startTime=0.0)
            s.fmu.enterInitializationMode()

        p_names = setup.plant_record
        c_names = setup.controller_record
        get_p = plant.io.getter(p_names)
        get_c = ctrl.io.getter(c_names)
        p_in_names = sorted({c.dst_name for c in setup.connections if c.dst == "plant"})
        c_in_names = sorted({c.dst_name for c in setup.connections if c.dst == "controller"})
        set_p = plant.io.setter(p_in_names) if p_in_names else None
        set_c = ctrl.io.setter(c_in_names) if c_in_names else None
        plant_pending: dict[str, Any] = {}
        ctrl_pending: dict[str, Any] = {}

        def push(slave_setter, pending, names):
            if slave_setter is not None and len(pending) == len(names):
                slave_setter([pending[n] for n in names])

        def read_plant():
            return dict(zip(p_names, get_p()))

        def read_ctrl():
            return dict(zip(c_names, get_c()))

        # ---------------------------------------------------------- initialisation mode
        # libcosim: N = number of simulators iterations of (set, get), transfer after each.
        for _ in range(2):
            push(set_p, plant_pending, p_in_names)
            p_out = read_plant()
            push(set_c, ctrl_pending, c_in_names)
            c_out = read_ctrl()
            _transfer(setup, p_out, c_out, plant_pending, ctrl_pending)
        push(set_p, plant_pending, p_in_names)
        plant.fmu.exitInitializationMode()
        p_out = read_plant()
        push(set_c, ctrl_pending, c_in_names)
        ctrl.fmu.exitInitializationMode()
        c_out = read_ctrl()
        _transfer(setup, p_out, c_out, plant_pending, ctrl_pending)

        # ---------------------------------------------------------- recording
        in_cols = [n for n in setup.plant_inputs if n in p_in_names]
        names = ["time", "target.x"] + p_names + in_cols + [CONTROLLER_PREFIX + n for n in c_names]
        rec = Recorder(names)
        target = scn.target

        def record(t):
            rec.add([t, target] + [p_out[n] for n in p_names] + [plant_pending.get(n) for n in in_cols]
                    + [c_out[n] for n in c_names])

        record(0.0)
        # ---------------------------------------------------------- stepping
        for k in range(n_steps):
            t = comm_time(k, h_ns)
            if coupling == "jacobi":
                push(set_p, plant_pending, p_in_names)
                plant.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
                push(set_c, ctrl_pending, c_in_names)
                ctrl.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
                p_out = read_plant()
                c_out = read_ctrl()
                _transfer(setup, p_out, c_out, plant_pending, ctrl_pending)
            else:  # gauss-seidel: controller first, its outputs drive the plant in the same step
                push(set_c, ctrl_pending, c_in_names)
                ctrl.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
                c_out = read_ctrl()
                _transfer(setup, p_out, c_out, plant_pending, ctrl_pending)
                push(set_p, plant_pending, p_in_names)
                plant.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
                p_out = read_plant()
                _transfer(setup, p_out, c_out, plant_pending, ctrl_pending)
            record(comm_time(k + 1, h_ns))
            if progress is not None and k % 500 == 0:
                progress(t)
    finally:
        for s in (ctrl, plant):
            if s is not None:
                s.close()
        plant_info.cleanup()
        ctrl_info.cleanup()

    meta = {
        "master": "fmpy",
        "coupling": coupling,
        "feedback": feedback,
        "step": h,
        "duration": scn.duration,
        "plant_fmu": str(plant_info.path),
        "controller_fmu": str(ctrl_info.path),
        "connections": [(c.src, c.src_name, c.dst, c.dst_name) for c in setup.connections],
        "wall_time": _time.perf_counter() - wall0,
        "plant_params": setup.plant_params,
        "controller_params": setup.controller_params,
    }
    return rec.result(scn.id, meta)
