"""The same closed loop on libcosim (libcosimpy), fixed-step algorithm (the
interface of :mod:`pneumatic_fmu.masters.base`).

libcosim's fixed-step algorithm is the reference for the coupling order documented in
:mod:`pneumatic_fmu.core.coupling`: parameters and inputs are given as initial values (applied in the
instantiated state), N initialisation iterations propagate them, and every step runs both
slaves with the inputs transferred at the end of the previous step, then transfers the new
outputs. Results are read after every step with a last-value observer. libcosim
initialises inside the first ``step()`` call, so nothing is observable before it and the
records start at t = h (``observes_start = False``). libcosim cannot reset a slave: every
``init`` builds a new execution.
"""

from __future__ import annotations

from pneumatic_fmu.core.coupling import ClosedLoop, require_jacobi
from pneumatic_fmu.core.fmu_model import FmuInfo, TypedCalls, reader
from .base import Master


def _last_error() -> str:
    from libcosimpy._internal import get_last_error_message

    return get_last_error_message()


def _set_initial(execution, index: int, info: FmuInfo, values: dict) -> None:
    calls = TypedCalls(execution, "{type}_initial_value", index)
    for name, value in values.items():
        v = info.var(name)
        if not calls[v.access_type](v.vr, v.coerce(value)):
            raise RuntimeError(f"libcosim refused initial value {name} = {value!r}: {_last_error()}")


def connected_execution(loop: ClosedLoop):
    """A libcosim execution with both slaves loaded, parameterised and connected.

    Returns ``(execution, plant index, controller index)``.
    """
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.WARNING)
    execution = CosimExecution.from_step_size(step_size=loop.h_ns)
    infos = loop.fmus
    index = {}
    for role, info in infos.items():
        index[role] = execution.add_local_slave(CosimLocalSlave(fmu_path=str(info.path), instance_name=role))
        if index[role] < 0:
            raise RuntimeError(f"libcosim could not load {info.path}: {_last_error()}")
    for role, info in infos.items():
        _set_initial(execution, index[role], info, loop.parameters(role))
    connect = TypedCalls(execution, "connect_{type}_variables")
    for c, sv, dv in loop.typed_connections():
        if connect[sv.access_type](index[c.src], sv.vr, index[c.dst], dv.vr) != 0:
            raise RuntimeError(f"libcosim refused connection {c}: {_last_error()}")
    return execution, index["plant"], index["controller"]


class LibcosimMaster(Master):
    """Plant + controller on libcosim's fixed-step algorithm (Jacobi only)."""

    name = "libcosim"
    coupling = "jacobi"
    observes_start = False

    def __init__(self, coupling: str = "jacobi"):
        require_jacobi("libcosim", coupling)
        self._execution = self._observer = None

    def init(self, loop: ClosedLoop) -> None:
        from libcosimpy.CosimObserver import CosimObserver

        self.close()
        self._execution, ip, ic = connected_execution(loop)
        self._observer = CosimObserver.create_last_value()
        self._execution.add_observer(self._observer)
        self._read_p = reader(loop.plant, loop.setup.plant_record,
                              TypedCalls(self._observer, "last_{type}_values", ip))
        self._read_c = reader(loop.controller, loop.setup.controller_record,
                              TypedCalls(self._observer, "last_{type}_values", ic))

    def step(self, k: int) -> None:
        if not self._execution.step():
            raise RuntimeError(f"libcosim step {k} failed: {_last_error()}")

    def read(self) -> tuple[list, list]:
        return self._read_p(), self._read_c()

    def close(self, terminate: bool = True) -> None:  # an execution is dropped, never terminated
        self._observer = self._execution = None

