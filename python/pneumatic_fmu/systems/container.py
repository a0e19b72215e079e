"""The closed loop as one FMU: fmpy's container FMU (``fmpy.container_fmu``) around the pair.

``build(loop, path)`` writes an FMI 2.0 co-simulation FMU whose binary is fmpy's container
(a Rust FMU shipped with fmpy 0.3.32) and whose ``resources/`` hold both FMUs extracted and
a ``container.json`` with the wiring. Its interface, derived from the two model
descriptions (nothing here names a model variable):

* every output of each FMU, as ``<role>.<name>`` (``plant.piston.x``, ``controller.mode``);
* every input nothing inside drives (the controller's target, the plant's load force), and
  every parameter, as ``<role>.<name>``, with the loop's values as start values (so the
  container runs the scenario it was built from unless told otherwise), variability and
  range as the component declares them;
* ``time``, the independent variable the container's value references count from.

How the container couples (fmpy's ``native/container-fmu``): it has a fixed internal step
(here the loop's step, given as DefaultExperiment ``stepSize``; a ``doStep`` must be a
multiple of it). Start values go to the components in the instantiated state;
``fmi2ExitInitializationMode`` transfers the connections once, then exits both. Every
internal step calls ``doStep(t, h)`` on both components (here one after the other, no
threads), then transfers every connection (get from the source, set on the destination):
the Jacobi order of :mod:`pneumatic_fmu.core.coupling` with the same one-step delay, and
t = start + n h counted in steps as libcosim does. The initialisation exchange is one round
instead of libcosim's two plus one after exit; for this pair the trajectory is the same
(docs/cosimulation.md gives the difference measured).

Dependencies of the container's outputs are the components' own ModelStructure, restricted
to what the container exposes: a component input driven by a connection is only written
inside ``doStep`` (and once at ``fmi2ExitInitializationMode``), so it carries no container
known into another component within an instant. ``Outputs`` keep the container inputs a
component output depends on; ``InitialUnknowns`` keep the container inputs and parameters
(the knowns of Initialization Mode, where the container forwards every set to its
component).
"""

from __future__ import annotations

import tempfile
import uuid
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pneumatic_fmu.core.coupling import ClosedLoop
from pneumatic_fmu.core.fmu_model import FmuInfo, literal, shared_metadata, unit_definitions, write_zip_entry
from pneumatic_fmu.core.paths import SYSTEM_NAME
# fmpy 0.3.32 writes a connection's FMI 2.0 type name ("Real") into container.json, where the
# container binary only parses the FMI 3.0 names; variables it converts itself.
_FMI3_TYPE = {"Real": "Float64", "Integer": "Int32", "Enumeration": "Int32"}
_COPIED = ("type", "description", "variability", "quantity", "unit", "displayUnit",
           "relativeQuantity", "min", "max", "nominal", "unbounded")


@dataclass(frozen=True)
class Exposed:
    """A container variable and the component variable it maps to."""

    role: str
    component_variable: Any  # fmpy ModelVariable of the component
    variable: Any  # fmpy ModelVariable of the container


def _exposed(loop: ClosedLoop) -> list[Exposed]:
    from fmpy.model_description import ModelVariable

    out = []
    for role, info in loop.fmus.items():
        driven = loop.driven_inputs(role)
        values = loop.parameters(role)
        for v in info.model_description.modelVariables:
            if v.causality not in ("output", "input", "parameter") or v.name in driven:
                continue
            cv = ModelVariable(name=f"{role}.{v.name}", causality=v.causality,
                               **{a: getattr(v, a) for a in _COPIED})
            if v.unit is None and v.declaredType is not None:
                cv.unit = v.declaredType.unit
            if v.causality == "output":
                cv.initial = None  # calculated: the container has no start values for outputs
            else:
                cv.initial = v.initial
                start = info.var(v.name).coerce(values[v.name]) if v.name in values else v.start
                cv.start = None if start is None else literal(start)
            out.append(Exposed(role, v, cv))
    return out


def _dependencies(unknowns, exposed_by_component: dict, knowns: tuple[str, ...] = ("input",)):
    """Container Unknowns for the component Unknowns of exposed outputs, depending on the
    exposed container variables of causality ``knowns`` the component Unknown depends on."""
    from fmpy.model_description import Unknown

    out = []
    for role, unknown in unknowns:
        container_var = exposed_by_component.get((role, unknown.variable.name))
        if container_var is None:
            continue
        deps = kinds = None
        if unknown.dependencies is not None:
            pairs = [(exposed_by_component.get((role, d.name)), k) for d, k in
                     zip(unknown.dependencies, unknown.dependenciesKind or [None] * len(unknown.dependencies))]
            pairs = [(d, k) for d, k in pairs if d is not None and d.causality in knowns]
            deps = [d for d, _ in pairs]
            kinds = [k for _, k in pairs] if unknown.dependenciesKind is not None else None
        out.append(Unknown(variable=container_var, dependencies=deps, dependenciesKind=kinds))
    return out


def model_description(loop: ClosedLoop, exposed: list[Exposed]):
    from fmpy.model_description import CoSimulation, DefaultExperiment, ModelDescription, ModelVariable

    infos = list(loop.fmus.values())
    units = unit_definitions(infos)
    used = {e.variable.unit for e in exposed if e.variable.unit}
    token = uuid.uuid5(uuid.NAMESPACE_URL, "|".join(
        [i.guid for i in infos] + [f"{e.variable.name}={e.variable.start}" for e in exposed]))
    md = ModelDescription(
        fmiVersion="2.0", modelName=SYSTEM_NAME, instantiationToken=f"{{{token}}}",
        description=f"{' + '.join(i.model_name for i in infos)} in one FMU (fmpy container), "
                    f"closed loop of scenario {loop.scenario.id}",
        generationTool="pneumatic-fmu scripts/build-system.py (fmpy.container_fmu)",
        variableNamingConvention="structured",
        coSimulation=CoSimulation(modelIdentifier="container_fmu", fixedInternalStepSize=loop.step),
        defaultExperiment=DefaultExperiment(startTime="0.0", stopTime=literal(float(loop.scenario.duration)),
                                            stepSize=literal(float(loop.step))),
        unitDefinitions=[units[n] for n in sorted(used)],
        modelVariables=[ModelVariable(name="time", type="Real", causality="independent",
                                      variability="continuous", description="Simulation time")]
        + [e.variable for e in exposed],
    )
    for attr, value in shared_metadata(infos).items():
        setattr(md, attr, value)
    by_component = {(e.role, e.component_variable.name): e.variable for e in exposed}
    md.outputs = _dependencies([(r, u) for r, i in loop.fmus.items() for u in i.model_description.outputs],
                               by_component)
    # every output is calculated, so each is an InitialUnknown; the components list theirs
    md.initialUnknowns = _dependencies(
        [(r, u) for r, i in loop.fmus.items() for u in i.model_description.initialUnknowns], by_component,
        knowns=("input", "parameter"))
    if [u.variable for u in md.initialUnknowns] != [u.variable for u in md.outputs]:
        raise ValueError("a component's InitialUnknowns are not its calculated outputs")
    return md


def configuration(loop: ClosedLoop):
    """fmpy's container Configuration for ``loop``: components, connections, variable mappings."""
    from fmpy.container_fmu.config import Component, Configuration, Connection

    exposed = _exposed(loop)
    comps = {role: Component(name=role, filename=info.path, modelDescription=info.model_description)
             for role, info in loop.fmus.items()}

    def endpoint(role: str, name: str):
        v = _md_variable(loop.fmus[role], name)
        if v.type not in _FMI3_TYPE:
            return v
        from fmpy.model_description import ModelVariable

        return ModelVariable(name=v.name, valueReference=v.valueReference, type=_FMI3_TYPE[v.type])

    connections = [Connection(comps[c.src], [endpoint(c.src, c.src_name)],
                              comps[c.dst], [endpoint(c.dst, c.dst_name)])
                   for c in loop.setup.connections]
    return Configuration(
        parallelDoStep=False,
        modelDescription=model_description(loop, exposed),
        components=list(comps.values()),
        connections=connections,
        # the container numbers its variables in this order: it must be modelVariables[1:]
        variableMappings={e.variable: [(comps[e.role], e.component_variable)] for e in exposed},
    )


def _md_variable(info: FmuInfo, name: str):
    for v in info.model_description.modelVariables:
        if v.name == name:
            return v
    raise KeyError(f"{info.model_name} has no variable {name!r}")


def build(loop: ClosedLoop, path: str | Path) -> Path:
    """Write the container FMU of ``loop`` to ``path``."""
    from fmpy.container_fmu.cli import create_container_fmu

    path = Path(path).resolve()
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.exists():
        path.unlink()
    # fmpy zips the tree inside the work directory and renames the zip to ``path``: same file system
    with tempfile.TemporaryDirectory(prefix=".container_", dir=path.parent) as tmp:
        work = Path(tmp) / "unzipped"
        work.mkdir()  # fmpy empties it first
        create_container_fmu(configuration(loop), work, path)
    _repack(path, set.intersection(*(platforms(info.path) for info in loop.fmus.values())))
    return path


def platforms(fmu: Path) -> set[str]:
    """The FMI 2.0 platforms (``binaries/<platform>/``) an FMU has a binary for."""
    with zipfile.ZipFile(fmu) as zf:
        return {n.split("/")[1] for n in zf.namelist() if n.startswith("binaries/") and n.count("/") >= 2
                and not n.endswith("/")}


def _repack(path: Path, supported: set[str]) -> None:
    """Rewrite fmpy's zip: only the container binaries of platforms every component supports,
    without the stray partial ``Container.zip`` fmpy's make_archive puts inside, with fixed
    entry times (two builds of the same inputs are byte-identical)."""
    with zipfile.ZipFile(path) as zf:
        entries = [(n, zf.read(n)) for n in sorted(zf.namelist())
                   if not n.endswith("/") and n != "Container.zip"
                   and not (n.startswith("binaries/") and n.split("/")[1] not in supported)]
    with zipfile.ZipFile(path, "w") as zf:
        for name, data in entries:
            write_zip_entry(zf, name, data)
