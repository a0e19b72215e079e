"""What is connected to what, the same for every master so they all run the same system.

Coupling order (every master)
-----------------------------
Every master uses libcosim's fixed-step (Jacobi) scheme, which the fmpy master reproduces
call for call:

* Initialisation: start values are written in the *instantiated* state; both FMUs enter
  initialisation mode; then N = 2 (number of FMUs) rounds of "write pending inputs, read
  outputs, transfer outputs to the other FMU's pending inputs"; then both exit
  initialisation mode, outputs are read and transferred once more.
* Every communication step [t, t+h): each FMU first receives the inputs transferred at the
  end of the previous step, then does ``doStep(t, h)``; when *both* have stepped, outputs are
  read and transferred.

Delay this adds
---------------
The controller samples at its own clock instants t_k in [t, t+h) using the plant state
at t (the inputs it was given before ``doStep``; a zero-order hold over the step). Its valve
outputs after ``doStep(t, h)`` reach the plant at the *next* step, so the plant applies the
command from t + h on. With the controller's sample instants on communication points
(h <= 1 ms and dividing the 1 ms / 5 ms controller periods), a command decided at sample t_k
acts on the plant from t_k + h: exactly **one communication step** of transport delay
(1 ms at the default step), in addition to the plant's own valve delays (30 ms
first actuation, 10 ms per later switch). The plant state the controller sees is never
older than the sample instant itself. If h exceeds the controller period, several samples
fall in one step; they all see the plant state at t, and only the last one's command
reaches the plant (at t + h).

The fmpy master also offers ``coupling="gauss-seidel"`` (controller steps first and its
outputs go straight to the plant for the same step: zero added delay); it is not the
default because libcosim's fixed-step algorithm cannot run that order.

Feedback signals
----------------
The controller's ``piston.x``, ``piston.v``, ``chamber1.p``, ``chamber2.p`` inputs are fed
from the plant's measured signals ``sensor.x``, ``sensor.v``, ``sensor.p1``, ``sensor.p2``
when the plant has them (``feedback="sensor"``, the default: the thesis controller read the
transducers), otherwise from the true states of the same names (``feedback="true"``, also
used automatically for third-party plants without ``sensor.*``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable

from . import paths
from .fmu_model import FmuInfo, Var
from .results import CONTROLLER_PREFIX
from .scenarios import Scenario

# controller input -> (plant output when feedback == "sensor", plant output for "true")
FEEDBACK = {
    "piston.x": ("sensor.x", "piston.x"),
    "piston.v": ("sensor.v", "piston.v"),
    "chamber1.p": ("sensor.p1", "chamber1.p"),
    "chamber2.p": ("sensor.p2", "chamber2.p"),
}
VALVES = ("valve1.toExhaust", "valve2.toExhaust")
COUPLINGS = ("jacobi", "gauss-seidel")


def require_jacobi(library: str, coupling: str) -> None:
    """Masters on a library's fixed-step algorithm run the Jacobi order only."""
    if coupling != "jacobi":
        raise ValueError(f"{library}'s fixed-step algorithm only runs the Jacobi coupling")

FEEDBACKS = ("sensor", "true")


@dataclass
class Connection:
    src: str  # "plant" | "controller"
    src_name: str
    dst: str
    dst_name: str


@dataclass
class SystemSetup:
    plant_params: dict[str, Any]
    controller_params: dict[str, Any]
    connections: list[Connection]
    plant_record: list[str]
    controller_record: list[str]
    plant_inputs: list[str] = field(default_factory=list)
    # result columns to keep (None: all); the master may read more for the connections
    columns: frozenset[str] | None = None


def resolve_parameter(name: str, plant: FmuInfo, controller: FmuInfo | None) -> str:
    """Return "plant" or "controller" for a --param name; raise if neither (or both) has it.

    A ``plant:`` or ``controller:`` prefix selects the FMU explicitly.
    """
    if name.startswith("plant:"):
        plant.var(name[6:])
        return "plant"
    if name.startswith("controller:"):
        if controller is None:
            raise KeyError(f"{name}: no controller in this run")
        controller.var(name[11:])
        return "controller"

    def settable(info: FmuInfo | None) -> bool:
        if info is None or not info.has(name):
            return False
        return info.var(name).causality in ("parameter", "input")

    in_p, in_c = settable(plant), settable(controller)
    if in_p and in_c:
        raise KeyError(f"{name} is a parameter/input of both FMUs; prefix it with plant: or controller:")
    if in_p:
        return "plant"
    if in_c:
        return "controller"
    if controller is None:
        raise KeyError(f"the plant has no parameter or input named {name!r} "
                       "(open-loop case: only the plant runs)")
    raise KeyError(f"neither FMU has a parameter or input named {name!r}")


def parse_params(items: list[str]) -> dict[str, str]:
    """``--param NAME=VALUE`` options -> ``{NAME: VALUE}`` (typed per FMU by :func:`split_overrides`)."""
    out: dict[str, str] = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise ValueError(f"--param expects NAME=VALUE, got {item!r}")
        out[name.strip()] = value.strip()
    return out


def split_overrides(overrides: dict[str, Any], plant: FmuInfo, controller: FmuInfo | None):
    """Split ``--param`` values between the plant and the controller (typed per FMU)."""
    p: dict[str, Any] = {}
    c: dict[str, Any] = {}
    for raw, value in overrides.items():
        where = resolve_parameter(raw, plant, controller)
        name = raw.split(":", 1)[1] if raw.startswith(("plant:", "controller:")) else raw
        if where == "plant":
            p[name] = plant.var(name).coerce(value)
        else:
            c[name] = controller.var(name).coerce(value)  # type: ignore[union-attr]
    return p, c


def check_names(params: dict[str, Any], info: FmuInfo, what: str) -> dict[str, Any]:
    out = {}
    for name, value in params.items():
        if not info.has(name):
            raise KeyError(f"{what}: {info.model_name} has no variable {name!r}")
        v = info.var(name)
        if v.causality not in ("parameter", "input"):
            raise KeyError(f"{what}: {name} is a {v.causality} of {info.model_name}, not settable")
        out[name] = v.coerce(value)
    return out


def build_setup(scn: Scenario, plant: FmuInfo, controller: FmuInfo | None,
                feedback: str = "sensor", record: Iterable[str] | None = None) -> SystemSetup:
    """Parameters, connections and recorded outputs of ``scn`` on these FMUs.

    ``record``: the result columns to keep (plant output names, ``controller.``-prefixed
    controller outputs; ``time`` and ``target.x`` always); the master reads these and the
    outputs the connections need, nothing else. Default: every output.
    """
    if feedback not in FEEDBACKS:
        raise ValueError(f"feedback must be one of {FEEDBACKS}")
    plant_params = scn.plant_parameters()
    if not plant.has("initial.x"):
        plant_params.pop("initial.x", None)
    plant_params = check_names(plant_params, plant, f"scenario {scn.id} [plant]")
    connections: list[Connection] = []
    controller_params: dict[str, Any] = {}
    controller_record: list[str] = []
    if controller is not None:
        cp = scn.controller_parameters()
        if scn.target is not None:
            cp["target.x"] = scn.target
        controller_params = check_names(cp, controller, f"scenario {scn.id} [controller]")
        for cin, (sensor_name, true_name) in FEEDBACK.items():
            if not controller.has(cin):
                continue
            src = sensor_name if feedback == "sensor" and plant.has(sensor_name) else true_name
            if plant.has(src):
                connections.append(Connection("plant", src, "controller", cin))
        for v in VALVES:
            if controller.has(v) and plant.has(v):
                connections.append(Connection("controller", v, "plant", v))
        controller_record = [v.name for v in controller.outputs()]
    plant_record = [v.name for v in plant.outputs()]
    if record is not None:
        keep = set(record)
        plant_record = [n for n in plant_record
                        if n in keep or any(c.src == "plant" and c.src_name == n for c in connections)]
        controller_record = [n for n in controller_record if CONTROLLER_PREFIX + n in keep
                             or any(c.src == "controller" and c.src_name == n for c in connections)]
    plant_inputs = [v.name for v in plant.inputs()]
    return SystemSetup(plant_params, controller_params, connections, plant_record,
                       controller_record, plant_inputs, None if record is None else frozenset(record))


DEFAULT_STEP = 1e-3


def step_ns(step: float) -> int:
    """Communication step in integer nanoseconds (libcosim's time base)."""
    ns = int(round(step * 1e9))
    if ns <= 0:
        raise ValueError(f"communication step {step} s is not positive")
    return ns


def comm_time(k: int, h_ns: int) -> float:
    """Time of communication point k, computed as libcosim does (ns -> s as a double)."""
    return (k * h_ns) / 1e9


@dataclass
class ClosedLoop:
    """Everything a master needs before it loads the FMUs: models, wiring, step count."""

    scenario: Scenario  # with the overrides applied
    plant: FmuInfo
    controller: FmuInfo
    setup: SystemSetup
    feedback: str
    step: float
    h_ns: int
    n_steps: int

    @classmethod
    def build(cls, scn: Scenario, plant: FmuInfo, controller: FmuInfo, step: float | None = None,
              feedback: str = "sensor", overrides: dict[str, Any] | None = None,
              record: Iterable[str] | None = None) -> "ClosedLoop":
        """Applies overrides to ``scn``, wires the loop and fixes the step (no FMU is loaded);
        ``record`` as for :func:`build_setup`."""
        if overrides:
            po, co = split_overrides(overrides, plant, controller)
            scn = scn.with_overrides(po, co)
        setup = build_setup(scn, plant, controller, feedback, record)
        h = step if step is not None else (scn.step or DEFAULT_STEP)
        h_ns = step_ns(h)
        return cls(scn, plant, controller, setup, feedback, h, h_ns, int(round(scn.duration * 1e9 / h_ns)))

    @property
    def fmus(self) -> dict[str, FmuInfo]:
        """Both FMUs under the role names the connections use ("plant", "controller")."""
        return {"plant": self.plant, "controller": self.controller}

    def parameters(self, role: str) -> dict[str, Any]:
        """The start values the loop writes into the FMU of ``role``."""
        return {"plant": self.setup.plant_params, "controller": self.setup.controller_params}[role]

    def typed_connections(self) -> list[tuple[Connection, Var, Var]]:
        """Every connection with its source and destination variables (same access type)."""
        out = []
        for c in self.setup.connections:
            sv, dv = self.fmus[c.src].var(c.src_name), self.fmus[c.dst].var(c.dst_name)
            if sv.access_type != dv.access_type:
                raise TypeError(f"cannot connect {c.src_name} ({sv.type}) to {c.dst_name} ({dv.type})")
            out.append((c, sv, dv))
        return out

    def driven_inputs(self, role: str) -> set[str]:
        """The inputs of the FMU of ``role`` that a connection drives."""
        return {c.dst_name for c in self.setup.connections if c.dst == role}


def load_pair(plant_path=None, controller_path=None) -> tuple[FmuInfo, FmuInfo]:
    """Both model descriptions (default: the FMUs in dist/)."""
    plant_path = Path(plant_path or paths.plant_fmu()).resolve()
    controller_path = Path(controller_path or paths.controller_fmu()).resolve()
    return FmuInfo.load(plant_path), FmuInfo.load(controller_path)


def prepare_closed_loop(scn: Scenario, plant_path=None, controller_path=None, step: float | None = None,
                        feedback: str = "sensor", overrides: dict[str, Any] | None = None) -> ClosedLoop:
    """Reads both model descriptions, applies overrides, wires the loop and fixes the step."""
    plant, controller = load_pair(plant_path, controller_path)
    return ClosedLoop.build(scn, plant, controller, step, feedback, overrides)
