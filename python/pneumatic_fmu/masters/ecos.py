"""The same closed loop on ecos (ecospy), fixed-step algorithm (the interface of :mod:`pneumatic_fmu.masters.base`).

ecos's fixed-step algorithm runs the Jacobi order of :mod:`pneumatic_fmu.core.coupling`:

* ``init``: every instance enters initialisation mode (``fmi2SetupExperiment`` +
  ``fmi2EnterInitializationMode``), then the named parameter set is written (in
  initialisation mode, where the other masters write it in the instantiated state: both
  are allowed for these parameters); N = 2 rounds of "write pending inputs, read outputs,
  transfer"; exit initialisation mode, read, transfer, write the transferred inputs.
* ``step``: both instances ``doStep(t, h)`` with the inputs written at the end of the
  previous step (in parallel threads), outputs are read, transferred and written to the
  inputs at once, so they act over the next step: the same one-step delay as libcosim.

ecos adds t = t + h in floating point where libcosim counts nanoseconds; on EXP12 the
trajectories still agree with fmpy's and libcosim's to about 1e-13 m.

ecos ignores every FMI status code (a refused ``fmi2SetReal`` leaves the FMU default in
place, silently) and logs the FMUs' messages at debug level only. So ``init`` first
applies the loop's parameters on fresh fmpy instances (load, set, initialise, free): a
refused value raises :class:`~pneumatic_fmu.masters.fmpy.FmuCallError` with the FMU's message,
before ecos runs with a value it would have dropped. Errors inside a ``doStep`` cannot be
seen through ecos.

Variables are addressed by ``"instance::name"``. Every ``init`` builds a new ecos
simulation (no reset of a previous one).
"""

from __future__ import annotations

from pneumatic_fmu.core.coupling import ClosedLoop, require_jacobi
from pneumatic_fmu.core.fmu_model import FmuInfo, TypedCalls
from .base import Master

# ecospy spells these access types short in its method names (get_bool, make_int_connection)
GET_SPELLING = {"Boolean": "bool"}
_CONNECT_SPELLING = {"Integer": "int", "Boolean": "bool"}
PARAMETER_SET = "loop"


def _last_error() -> str:
    from ecospy import EcosLib

    return EcosLib.get_last_error()


def _reader(sim, instance: str, info: FmuInfo, names: list[str]):
    get = TypedCalls(sim, "get_{type}", spelling=GET_SPELLING)
    plan = [(get[info.var(n).access_type], f"{instance}::{n}") for n in names]

    def read() -> list:
        return [call(identifier) for call, identifier in plan]

    return read


def structure_for(loop: ClosedLoop):
    """An ecos simulation structure with both FMUs, the connections and the parameter set."""
    from ecospy import EcosSimulationStructure

    infos = loop.fmus
    structure = EcosSimulationStructure()
    for role, info in infos.items():
        structure.add_model(role, str(info.path))
    connect = TypedCalls(structure, "make_{type}_connection", spelling=_CONNECT_SPELLING)
    for c, sv, _ in loop.typed_connections():
        connect[sv.access_type](f"{c.src}::{c.src_name}", f"{c.dst}::{c.dst_name}")
    # Python-typed values (float / int / bool) pick ecospy's add_real / add_int / add_bool
    params = {f"{role}::{n}": info.var(n).coerce(v)
              for role, info in infos.items() for n, v in loop.parameters(role).items()}
    if params and not structure.add_parameter_set(PARAMETER_SET, params):
        raise RuntimeError(f"ecos refused the parameter set: {_last_error()}")
    return structure


class EcosMaster(Master):
    """Plant + controller on ecos's fixed-step algorithm (Jacobi only)."""

    name = "ecos"
    coupling = "jacobi"
    observes_start = True

    def __init__(self, coupling: str = "jacobi"):
        require_jacobi("ecos", coupling)
        self._sim = self._structure = None
        self._initialized = False

    def init(self, loop: ClosedLoop) -> None:
        from ecospy import EcosSimulation

        from .fmpy import FmpyMaster

        self.close()
        with FmpyMaster() as probe:  # ecos drops refused values silently: let the FMUs say why
            probe.init(loop)
        self._structure = structure_for(loop)
        self._sim = EcosSimulation(step_size=loop.step, structure=self._structure)
        has_parameters = any(loop.parameters(role) for role in loop.fmus)
        if not self._sim.init(0.0, PARAMETER_SET if has_parameters else None):
            raise RuntimeError(f"ecos could not initialise the system: {_last_error()}")
        self._initialized = True
        self._read_p = _reader(self._sim, "plant", loop.plant, loop.setup.plant_record)
        self._read_c = _reader(self._sim, "controller", loop.controller, loop.setup.controller_record)

    def step(self, k: int) -> None:
        self._sim.step(1)

    def read(self) -> tuple[list, list]:
        return self._read_p(), self._read_c()

    def close(self, terminate: bool = True) -> None:
        if self._sim is not None:
            try:
                if terminate and self._initialized:
                    self._sim.terminate()
            finally:
                self._sim.free()
        if self._structure is not None:
            self._structure.free()
        self._sim = self._structure = None
        self._initialized = False

