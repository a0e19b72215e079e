"""The thesis experiments and simulations as data (``scenarios/*.toml``).

Each TOML file holds one thesis table. Top-level keys:

``table``, ``caption``, ``source``
    Which thesis table the file transcribes.
``[defaults]``
    Values shared by every case of the file (deep-merged under each case).
``[case.<ID>]``
    One experiment (EXPn, a measurement on the rig) or simulation (SIMn, a run of the
    thesis's own model). Keys:

    ``kind``        ``"closed_loop"`` (plant + DualModeController) or ``"open_loop"``
                    (plant alone with a valve ``schedule``).
    ``title``, ``figure``, ``source``  where it is in the thesis.
    ``thesis``      the thesis's own statement of the outcome, paraphrased, with section.
    ``simulates``   for a SIM: the EXP it models.
    ``start``       initial piston position, m (written to the plant's ``initial.x``).
    ``target``      closed loop: set-point written to the controller's ``target.x``, m.
    ``duration``    s.   ``step``: optional communication step override, s.
    ``[plant]``     plant parameters, FMU variable name -> SI value; overrides of the
                    plant FMU's defaults (Table 4.2) only. A name the FMUs had before
                    the naming rule of docs/interface.md (``RENAMED``) still works, with a
                    DeprecationWarning.
    ``[controller]`` controller parameters, FMU variable name -> SI value.
    ``[schedule]``  open loop: ``initial`` valve states, ``at_time`` list of
                    ``{t, set}``, ``at_position`` list of ``{x, direction, set}`` (fired
                    once, the first time the position sampled every ``sample_period`` s
                    crosses ``x`` in ``direction``).
    ``[expect]``    what the case must show. Keys checked by :func:`pneumatic_fmu.studies.reproduction.checks.check`
                    (and by the tests) are documented there; ``thesis_*`` keys are
                    informational (what the thesis reports) and shown in the report.
    ``notes``       choices made where the thesis is silent or inconsistent.
    ``plot_with``   another case drawn dashed in the same figure (as the thesis's
                    comparison figures do); defaults to ``simulates``.
"""

from __future__ import annotations

import copy
import re
import tomllib
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .paths import SCENARIOS

KINDS = ("closed_loop", "open_loop")

# Parameter and input names before the naming rule (docs/interface.md) -> today's names:
# scenario files written for the older FMUs keep working.
RENAMED = {
    "plant": {
        "load.F": "external.F",
        "piston.A": "cylinder.A",
        "chamber1.V_dead": "cylinder.V_dead1",
        "chamber2.V_dead": "cylinder.V_dead2",
        "piston.x0": "initial.x",
        "chamber1.p0": "initial.p1",
        "chamber2.p0": "initial.p2",
        "supply.p0": "source.p0",
        "supply.k": "source.k",
    },
    "controller": {
        "inPosition.xTolerance": "arrival.xTolerance",
        "inPosition.vTolerance": "arrival.vTolerance",
        "inPosition.holdTime": "arrival.holdTime",
        "target.tolerance": "targetChange.threshold",
    },
}


def _current_names(table: str, values: dict[str, Any], where: str) -> dict[str, Any]:
    """``values`` with every old name of ``RENAMED[table]`` replaced by today's."""
    out: dict[str, Any] = {}
    for name, value in values.items():
        new = RENAMED[table].get(name)
        if new is not None:
            warnings.warn(f"{where}: [{table}] {name} is now called {new}", DeprecationWarning, stacklevel=3)
            if new in values:
                raise ValueError(f"{where}: [{table}] sets both {name} and its new name {new}")
            name = new
        out[name] = value
    return out


@dataclass
class Scenario:
    id: str
    kind: str
    table: str
    title: str = ""
    figure: str = ""
    source: str = ""
    thesis: str = ""
    simulates: str | None = None
    start: float = 0.030
    target: float | None = None
    duration: float = 1.0
    step: float | None = None
    plant: dict[str, Any] = field(default_factory=dict)
    controller: dict[str, Any] = field(default_factory=dict)
    schedule: dict[str, Any] | None = None
    expect: dict[str, Any] = field(default_factory=dict)
    notes: str = ""
    plot_with: str | None = None
    file: str = ""

    def plant_parameters(self) -> dict[str, Any]:
        """Plant start values including the start position."""
        p = dict(self.plant)
        p.setdefault("initial.x", self.start)
        return p

    def controller_parameters(self) -> dict[str, Any]:
        return dict(self.controller)

    def with_overrides(self, plant: dict[str, Any] | None = None,
                       controller: dict[str, Any] | None = None) -> "Scenario":
        s = copy.deepcopy(self)
        if plant:
            s.plant.update(plant)
            if "initial.x" in plant:
                s.start = float(plant["initial.x"])
        if controller:
            s.controller.update(controller)
            if "target.x" in controller:
                s.target = float(controller["target.x"])
        return s


def _deep_merge(base: dict, over: dict) -> dict:
    out = copy.deepcopy(base)
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = _deep_merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


_FIELDS = {f for f in Scenario.__dataclass_fields__}  # type: ignore[attr-defined]


def _make(case_id: str, data: dict, table: str, file: str) -> Scenario:
    unknown = set(data) - _FIELDS
    if unknown:
        raise ValueError(f"{file}: case {case_id}: unknown keys {sorted(unknown)}")
    kind = data.get("kind")
    if kind not in KINDS:
        raise ValueError(f"{file}: case {case_id}: kind must be one of {KINDS}, got {kind!r}")
    for part in ("plant", "controller"):
        if part in data:
            data = {**data, part: _current_names(part, data[part], f"{file}: case {case_id}")}
    s = Scenario(id=case_id, table=table, file=file, **{k: v for k, v in data.items()})
    if s.kind == "closed_loop" and s.target is None:
        raise ValueError(f"{file}: case {case_id}: closed-loop case needs a target")
    if s.kind == "open_loop" and not s.schedule:
        raise ValueError(f"{file}: case {case_id}: open-loop case needs a schedule")
    s.start = float(s.start)
    s.duration = float(s.duration)
    if s.target is not None:
        s.target = float(s.target)
    return s


def load_file(path: Path) -> dict[str, Scenario]:
    with open(path, "rb") as f:
        doc = tomllib.load(f)
    table = str(doc.get("table", path.stem))
    defaults = doc.get("defaults", {})
    out: dict[str, Scenario] = {}
    for case_id, data in doc.get("case", {}).items():
        out[case_id] = _make(case_id, _deep_merge(defaults, data), table, path.name)
    return out


def load_all(directory: Path | None = None) -> dict[str, Scenario]:
    directory = Path(directory or SCENARIOS)
    out: dict[str, Scenario] = {}
    for path in sorted(directory.glob("*.toml")):
        for cid, s in load_file(path).items():
            if cid in out:
                raise ValueError(f"case {cid} defined in both {out[cid].file} and {path.name}")
            out[cid] = s
    return dict(sorted(out.items(), key=lambda kv: sort_key(kv[0])))


def sort_key(case_id: str):
    m = re.fullmatch(r"([A-Z]+)(\d+)", case_id)
    if not m:
        return (case_id, 0)
    return (m.group(1), int(m.group(2)))


def get(case_id: str) -> Scenario:
    all_ = load_all()
    key = case_id.upper()
    if key not in all_:
        raise KeyError(f"unknown scenario {case_id!r}; known: {', '.join(all_)}")
    return all_[key]
