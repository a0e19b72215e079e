"""The closed-loop master on fmpy's low-level FMU2Slave or FMU3Slave (the interface of
:mod:`pneumatic_fmu.masters.base`): the FMI version of each FMU is read from its description.

The coupling order mirrors libcosim's fixed-step algorithm exactly (see
:mod:`pneumatic_fmu.core.coupling` for the order and the one-step delay it adds), so this master and
:mod:`pneumatic_fmu.masters.libcosim` run the same discrete system. It also runs the Gauss-Seidel
order (controller first), which libcosim cannot.

The instances live as long as the master: a second ``init`` with the same FMU files resets
them with ``fmi2Reset`` instead of loading the FMUs again, so a sweep pays the extraction
and ``fmi2Instantiate`` once per worker.
"""

from __future__ import annotations

import sys
from ctypes import byref, c_void_p
from typing import Any

from fmpy import calloc, free
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.fmi3 import FMU3Slave
from fmpy.logging import addLoggerProxy

from pneumatic_fmu.core.coupling import COUPLINGS, ClosedLoop, comm_time
from pneumatic_fmu.core.fmu_model import FMI3_NAME_OF_FMI2_TYPE, FmuInfo, TypedCalls, reader, write_values, writer
from .base import Master

STATUS = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"]
ERROR = 3
# fmpy's native logger proxy (which formats the variadic message in C) keeps ONE global
# Python logger: the last callbacks struct passed to addLoggerProxy receives the messages of
# every instance. So all callbacks structs share one dispatcher, and each struct gets its own
# componentEnvironment, which the FMU hands back with every message, to find its sink.
_SINKS: dict[int, tuple[list, int]] = {}
_next_env = [1]


def _status_label(status: int) -> str:
    return STATUS[status] if 0 <= status < len(STATUS) else str(status)


def _dispatch(env, instance_name, status, category, message):
    # Runs inside an FMU call: ctypes prints (and does not propagate) anything raised here.
    rec = (
        (instance_name or b"").decode("utf-8", "replace"),
        int(status),
        (category or b"").decode("utf-8", "replace"),
        (message or b"").decode("utf-8", "replace"),
    )
    sink, echo_level = _SINKS.get(int(env or 0), (None, 0))
    if sink is not None:
        sink.append(rec)
    if rec[1] >= echo_level:
        print(f"[{rec[0]}] {_status_label(rec[1])} {rec[2]}: {rec[3]}", file=sys.stderr)


_DISPATCH = fmi2CallbackLoggerTYPE(_dispatch)


def make_callbacks(sink: list, echo_level: int = ERROR):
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
    addLoggerProxy(byref(cb))  # formats the variadic message in C before it reaches Python
    return cb


def _fmi3_logger(sink: list, instance_name: str, echo_level: int):
    """An FMI 3.0 logMessage callback (not variadic: no proxy needed) into ``sink``."""

    def log_message(env, status, category, message):
        # FMI 3.0 escapes '#' as '##' ('#vr#' names a variable)
        text = (message or b"").decode("utf-8", "replace").replace("##", "#")
        rec = (instance_name, int(status), (category or b"").decode("utf-8", "replace"), text)
        sink.append(rec)
        if rec[1] >= echo_level:
            print(f"[{rec[0]}] {_status_label(rec[1])} {rec[2]}: {rec[3]}", file=sys.stderr)

    return log_message


# FMI 3.0 calls logMessage only for the categories logging is on for: these give what the
# FMI 2.0 FMUs always send with logging off (the errors), and nothing else.
FMI3_ERROR_CATEGORIES = ["logStatusError", "logStatusFatal"]


class FmuCallError(RuntimeError):
    """An fmi2 call returned Error or Fatal; the message carries what the FMU logged."""


class FmpySlave:
    """One instantiated FMU with typed, name-based access and its own log."""

    def __init__(self, info: FmuInfo, instance_name: str, echo_level: int = ERROR):
        self.info = info
        self.name = instance_name
        self.messages: list = []
        self.fmi3 = info.fmi_version.startswith("3.")
        kwargs = dict(guid=info.guid, unzipDirectory=info.unzipdir(), modelIdentifier=info.model_identifier,
                      instanceName=instance_name)
        self.callbacks = None
        if self.fmi3:
            self.fmu = FMU3Slave(**kwargs)
            self.fmu.instantiate(loggingOn=True, logMessage=_fmi3_logger(self.messages, instance_name, echo_level))
            self._errors_only()
        else:
            self.fmu = FMU2Slave(**kwargs)
            self.callbacks = make_callbacks(self.messages, echo_level)
            self.fmu.instantiate(callbacks=self.callbacks, loggingOn=False)
        type_names = FMI3_NAME_OF_FMI2_TYPE if self.fmi3 else None
        self._get = TypedCalls(self.fmu, "get{Type}", type_names=type_names)
        self._set = TypedCalls(self.fmu, "set{Type}", type_names=type_names)
        self.initialized = False

    def _errors_only(self) -> None:
        self.fmu.setDebugLogging(False, [])
        self.fmu.setDebugLogging(True, FMI3_ERROR_CATEGORIES)

    def reader(self, names: list[str]):
        return reader(self.info, names, self._get)

    def writer(self, names: list[str]):
        return writer(self.info, names, self._set)

    def write(self, values: dict[str, Any]) -> None:
        write_values(self.info, values, self._set)

    def setup(self, params: dict[str, Any], start_time: float = 0.0) -> None:
        """Parameters in the instantiated state, then into initialisation mode."""
        self.write(params)
        if self.fmi3:
            self.fmu.enterInitializationMode(startTime=start_time)
        else:
            self.fmu.setupExperiment(startTime=start_time)
            self.fmu.enterInitializationMode()

    def exit_initialization(self) -> None:
        self.fmu.exitInitializationMode()
        self.initialized = True

    def reset(self) -> None:
        self.fmu.reset()
        self.forget_run()

    def forget_run(self) -> None:
        """What a reset makes of the instance's Python side: not initialised, no messages."""
        self.initialized = False
        self.messages.clear()

    def errors(self) -> list[str]:
        return [f"[{n}] {_status_label(s)} {c}: {m}" for n, s, c, m in self.messages if s >= ERROR]

    def close(self, terminate: bool = True) -> None:
        """Free the instance; ``fmi2Terminate`` first only after a clean initialisation."""
        if self.fmu is None:
            return
        try:
            if terminate and self.initialized:
                self.fmu.terminate()
        finally:
            self.fmu.freeInstance()
            self.fmu = None
            if self.callbacks is not None:
                _SINKS.pop(int(self.callbacks.componentEnvironment or 0), None)


class FmpyMaster(Master):
    """Plant + controller on fmpy, Jacobi (libcosim's order) or Gauss-Seidel coupling."""

    name = "fmpy"
    observes_start = True

    def __init__(self, coupling: str = "jacobi", echo_level: int = ERROR):
        if coupling not in COUPLINGS:
            raise ValueError(f"coupling must be one of {COUPLINGS}")
        self.coupling = coupling
        self.echo_level = echo_level
        self.plant: FmpySlave | None = None
        self.controller: FmpySlave | None = None

    # ------------------------------------------------------------------ protocol
    def init(self, loop: ClosedLoop) -> None:
        try:
            self._instances(loop)
            self._wire(loop)
            self._initialize(loop)
        except FMICallException as e:
            raise self._error(e) from e

    def step(self, k: int) -> None:
        t = comm_time(k, self._h_ns)
        h = self._h
        plant, ctrl = self.plant.fmu, self.controller.fmu
        try:
            if self.coupling == "jacobi":
                self._push_plant()
                plant.doStep(currentCommunicationPoint=t, communicationStepSize=h)
                self._push_ctrl()
                ctrl.doStep(currentCommunicationPoint=t, communicationStepSize=h)
                self._p = self._get_p()
                self._c = self._get_c()
                self._transfer()
            else:  # gauss-seidel: controller first, its outputs drive the plant in the same step
                self._push_ctrl()
                ctrl.doStep(currentCommunicationPoint=t, communicationStepSize=h)
                self._c = self._get_c()
                self._transfer()
                self._push_plant()
                plant.doStep(currentCommunicationPoint=t, communicationStepSize=h)
                self._p = self._get_p()
                self._transfer()
        except FMICallException as e:
            raise self._error(e) from e

    def read(self) -> tuple[list, list]:
        return self._p, self._c

    def close(self, terminate: bool = True) -> None:
        for s in (self.controller, self.plant):
            if s is not None:
                try:
                    s.close(terminate)
                finally:
                    s.info.cleanup()
        self.plant = self.controller = None


    # ------------------------------------------------------------------ internals
    def _instances(self, loop: ClosedLoop) -> bool:
        """Instantiate both FMUs, or reset the ones loaded for the same files (then True)."""
        same = (self.plant is not None and self.plant.info.path == loop.plant.path
                and self.controller.info.path == loop.controller.path)
        if same:
            self._reset_instances()
            return True
        self.close()
        self.plant = FmpySlave(loop.plant, "plant", self.echo_level)
        self.controller = FmpySlave(loop.controller, "controller", self.echo_level)
        return False

    def _reset_instances(self) -> None:
        self.plant.reset()
        self.controller.reset()

    def _wire(self, loop: ClosedLoop) -> None:
        setup = loop.setup
        self._h, self._h_ns = loop.step, loop.h_ns
        p_rec, c_rec = setup.plant_record, setup.controller_record
        self._get_p = self.plant.reader(p_rec)
        self._get_c = self.controller.reader(c_rec)
        p_in = sorted({c.dst_name for c in setup.connections if c.dst == "plant"})
        c_in = sorted({c.dst_name for c in setup.connections if c.dst == "controller"})
        self._set_p = self.plant.writer(p_in) if p_in else None
        self._set_c = self.controller.writer(c_in) if c_in else None
        # pending input i of an FMU comes from position src[i] of the other FMU's outputs
        src_of = {(c.dst, c.dst_name): c.src_name for c in setup.connections}
        self._p_src = [c_rec.index(src_of["plant", n]) for n in p_in]
        self._c_src = [p_rec.index(src_of["controller", n]) for n in c_in]
        self._p_pending: list | None = None  # nothing to write before the first transfer
        self._c_pending: list | None = None

    def _initialize(self, loop: ClosedLoop) -> None:
        plant, ctrl = self.plant, self.controller
        plant.setup(loop.setup.plant_params)
        ctrl.setup(loop.setup.controller_params)
        # libcosim: N = number of simulators iterations of (set, get), transfer after each.
        for _ in range(2):
            self._push_plant()
            self._p = self._get_p()
            self._push_ctrl()
            self._c = self._get_c()
            self._transfer()
        self._push_plant()
        plant.exit_initialization()
        self._p = self._get_p()
        self._push_ctrl()
        ctrl.exit_initialization()
        self._c = self._get_c()
        self._transfer()

    def _push_plant(self) -> None:
        if self._set_p is not None and self._p_pending is not None:
            self._set_p(self._p_pending)

    def _push_ctrl(self) -> None:
        if self._set_c is not None and self._c_pending is not None:
            self._set_c(self._c_pending)

    def _transfer(self) -> None:
        p, c = self._p, self._c
        self._p_pending = [c[i] for i in self._p_src]
        self._c_pending = [p[i] for i in self._c_src]

    def _error(self, e: FMICallException) -> FmuCallError:
        logged = [m for s in (self.plant, self.controller) if s is not None for m in s.errors()]
        return FmuCallError(f"{e}" + (f" FMU log: {'; '.join(logged)}" if logged else ""))
