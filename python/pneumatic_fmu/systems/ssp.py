"""The closed loop as an SSP 1.0 package, and its runs in the SSP loaders of fmpy, libcosim and ecos.

``build(loop, path)`` writes ``PneumaticPositioning.ssp``, a zip holding:

* ``SystemStructure.ssd``: one system with the two FMUs as components (``plant``,
  ``controller``), their connectors, the connections of :mod:`pneumatic_fmu.core.coupling`, the units,
  and a ``DefaultExperiment`` (start, stop, and the communication step in an OSP
  annotation);
* ``resources/<FMU file>``: the two FMUs, byte for byte;
* ``resources/<case>_<role>.ssv``: one parameter set per component with the scenario's
  values (those the masters write as start values).

The FMUs can be the FMI 2.0 or the FMI 3.0 pair (SSP 1.0 does not name the FMI version:
each loader reads it from the FMU); ``pneumatic-fmu build-system`` writes a package of each.

Everything is derived from the model descriptions and the :class:`~pneumatic_fmu.core.coupling.ClosedLoop`
(variable names, types, units, wiring, values); nothing here names a model variable.

What the three loaders read (and so how the file is laid out)
--------------------------------------------------------------
* Namespace prefixes ``ssd:``, ``ssc:``, ``ssv:`` are required literally: libcosim (Boost
  property tree) and ecos (pugixml) match element names with their prefix.
* No system-level connectors: libcosim and ecos only connect component connectors (a
  connection without ``startElement``/``endElement`` is rejected). Every connection is
  component to component.
* Every connector has a type element (``ssc:Real`` ...): libcosim and ecos require it (and
  reject ``ssc:Enumeration``).
* Connectors: all outputs, and only the inputs that are connected. fmpy's ``simulate_ssp``
  writes every input connector before every step (0 until something drives it), so an
  unconnected input connector would overwrite a value set by the parameter set (the
  controller's ``target.x``) with 0.
* Parameters: one ``ParameterBinding`` per component with a ``.ssv`` source and unprefixed
  names. libcosim applies the first parameter set of each component; ecos applies the
  named set passed to ``init`` (merged over components); fmpy's ``simulate_ssp`` ignores
  bindings and takes one prefixed parameter set as an argument, which :func:`simulate`
  builds from the bindings fmpy parsed. fmpy turns the ``.ssv`` text of a Boolean into
  ``value != 0`` (so ``"false"`` would be true), hence typed values are passed to it.
  libcosim only warns (and goes on) when a parameter name matches nothing; fmpy raises.
* The step: SSP 1.0 has no communication step. libcosim reads it from the
  ``com.opensimulationplatform`` annotation of the ``DefaultExperiment``; fmpy and ecos take
  it as an argument (:func:`experiment` reads it from the file). fmpy and ecos ignore the
  stop time, libcosim the stop time too (the caller steps).
* The system type: OMSimulator (OpenModelica's SSP importer, what OMEdit and its command
  line run) takes it only from its own vendor annotation of the ``System``
  (``org.openmodelica``: ``oms:SimulationInformation`` with a ``oms:FixedStepMaster``, a
  weakly coupled co-simulation system with the same step); without it its command line
  stops with "[NewSystem] internal error". It matches the ``oms:`` prefix literally.
* Initial coupling: libcosim and ecos run the initialisation exchange of
  :mod:`pneumatic_fmu.core.coupling`; fmpy's ``simulate_ssp`` starts every connector at 0 and exchanges
  only after each step, so over the first step the controller sees position 0 and zero
  pressures (a one-step transient in its velocity estimate, see docs/cosimulation.md).

The file is schema-valid: :func:`validate` checks the SSD and the SSV files with the SSP 1.0
XSD files fmpy ships (the check fmpy's ``read_ssd`` runs), at build time and in the tests.
"""

from __future__ import annotations

import io
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from lxml import etree

from pneumatic_fmu.core.coupling import ClosedLoop
from pneumatic_fmu.core.fmu_model import FmuInfo, TypedCalls, Var, literal, shared_metadata, unit_definitions, write_zip_entry
from pneumatic_fmu.core.paths import SYSTEM_NAME

SSD_FILE = "SystemStructure.ssd"
FMU_MIME = "application/x-fmu-sharedlibrary"
NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
}
OSP_NS = "http://opensimulationplatform.com/SSP/OSPAnnotations"
OSP_ANNOTATION = "com.opensimulationplatform"
OMS_NS = "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd"
OMS_ANNOTATION = "org.openmodelica"
# OMSimulator's name of its fixed-step co-simulation master
OMS_FIXED_STEP_MASTER = "oms-ma"
SCHEMAS = {"ssd": "SystemStructureDescription.xsd", "ssv": "SystemStructureParameterValues.xsd"}
BASE_UNIT_FIELDS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad", "factor", "offset")
_BASE_UNIT_DEFAULTS = {"factor": 1.0, "offset": 0.0}


def _q(prefix: str, tag: str) -> str:
    return f"{{{NS[prefix]}}}{tag}"


def _sub(parent, prefix: str, tag: str, **attrs: str):
    return etree.SubElement(parent, _q(prefix, tag), {k: v for k, v in attrs.items() if v is not None})


def _type_element(parent, prefix: str, var: Var, value: Any = None):
    """``<ssc:Real unit=.../>`` for a connector, ``<ssv:Real value=... unit=.../>`` for a parameter."""
    if var.type == "Enumeration":
        raise TypeError(f"{var.name}: Enumeration connectors are not loadable by libcosim and ecos")
    attrs = {"unit": var.unit if var.type == "Real" else None}
    if value is not None:
        attrs["value"] = literal(var.coerce(value))
    return _sub(parent, prefix, var.type, **attrs)


def _units(parent, prefix: str, names: set[str], infos: list[FmuInfo]) -> None:
    """``<Units>`` with the definitions (from the FMUs' UnitDefinitions) of the units used."""
    if not names:
        return
    defs = unit_definitions(infos)
    units = _sub(parent, prefix, "Units")
    for name in sorted(names):
        unit = _sub(units, "ssc", "Unit", name=name)
        base = defs[name].baseUnit
        _sub(unit, "ssc", "BaseUnit", **{f: literal(getattr(base, f)) for f in BASE_UNIT_FIELDS
                                          if getattr(base, f) != _BASE_UNIT_DEFAULTS.get(f, 0)})


@dataclass(frozen=True)
class Component:
    """One FMU of the loop as an SSD component."""

    role: str
    info: FmuInfo
    parameters: dict[str, Any]
    connected_inputs: frozenset[str]

    @property
    def source(self) -> str:
        return f"resources/{self.info.path.name}"

    def parameter_source(self, set_name: str) -> str:
        return f"resources/{set_name}_{self.role}.ssv"

    def connectors(self) -> list[tuple[Var, str]]:
        """(variable, kind): every output, and the inputs something is connected to."""
        return [(v, v.causality) for v in self.info.variables.values()
                if v.causality == "output" or (v.causality == "input" and v.name in self.connected_inputs)]


def components(loop: ClosedLoop) -> list[Component]:
    return [Component(role, info, loop.parameters(role), frozenset(loop.driven_inputs(role)))
            for role, info in loop.fmus.items()]


def parameter_set(comp: Component, set_name: str) -> etree._Element:
    root = etree.Element(_q("ssv", "ParameterSet"), {"version": "1.0", "name": set_name},
                         nsmap={"ssv": NS["ssv"], "ssc": NS["ssc"]})
    params = _sub(root, "ssv", "Parameters")
    units = set()
    for name, value in comp.parameters.items():
        var = comp.info.var(name)
        _type_element(_sub(params, "ssv", "Parameter", name=name), "ssv", var, value)
        if var.type == "Real" and var.unit:
            units.add(var.unit)
    _units(root, "ssv", units, [comp.info])
    return root


def system_structure(loop: ClosedLoop, set_name: str) -> etree._Element:
    comps = components(loop)
    infos = [c.info for c in comps]
    root = etree.Element(_q("ssd", "SystemStructureDescription"),
                         {"version": "1.0", "name": SYSTEM_NAME,
                          "generationTool": "pneumatic-fmu scripts/build-system.py", **shared_metadata(infos)},
                         nsmap={**{p: NS[p] for p in ("ssd", "ssc")}, "osp": OSP_NS, "oms": OMS_NS})
    system = _sub(root, "ssd", "System", name=SYSTEM_NAME,
                  description=f"{' + '.join(i.model_name for i in infos)}, closed loop of scenario {set_name}")
    elements = _sub(system, "ssd", "Elements")
    units = set()
    for comp in comps:
        el = _sub(elements, "ssd", "Component", name=comp.role, type=FMU_MIME, source=comp.source)
        connectors = _sub(el, "ssd", "Connectors")
        for var, kind in comp.connectors():
            _type_element(_sub(connectors, "ssd", "Connector", name=var.name, kind=kind), "ssc", var)
            if var.type == "Real" and var.unit:
                units.add(var.unit)
        if comp.parameters:
            bindings = _sub(el, "ssd", "ParameterBindings")
            _sub(bindings, "ssd", "ParameterBinding", source=comp.parameter_source(set_name))
    connections = _sub(system, "ssd", "Connections")
    for c in loop.setup.connections:
        _sub(connections, "ssd", "Connection", startElement=c.src, startConnector=c.src_name,
             endElement=c.dst, endConnector=c.dst_name)
    oms = _sub(_sub(system, "ssd", "Annotations"), "ssc", "Annotation", type=OMS_ANNOTATION)
    information = etree.SubElement(etree.SubElement(oms, f"{{{OMS_NS}}}Annotations"),
                                   f"{{{OMS_NS}}}SimulationInformation")
    etree.SubElement(information, f"{{{OMS_NS}}}FixedStepMaster", description=OMS_FIXED_STEP_MASTER,
                     stepSize=literal(float(loop.step)))
    _units(root, "ssd", units, infos)
    experiment = _sub(root, "ssd", "DefaultExperiment", startTime="0.0",
                      stopTime=literal(float(loop.scenario.duration)))
    annotation = _sub(_sub(experiment, "ssd", "Annotations"), "ssc", "Annotation", type=OSP_ANNOTATION)
    algorithm = etree.SubElement(annotation, f"{{{OSP_NS}}}Algorithm")
    etree.SubElement(algorithm, f"{{{OSP_NS}}}FixedStepAlgorithm", baseStepSize=literal(float(loop.step)))
    return root


def _schema(kind: str) -> etree.XMLSchema:
    import fmpy.ssp.ssd

    return etree.XMLSchema(file=str(Path(fmpy.ssp.ssd.__file__).parent / "schema" / SCHEMAS[kind]))


def schema_errors(root: etree._Element, kind: str) -> list[str]:
    """Messages of validating ``root`` against fmpy's SSP 1.0 schema of ``kind`` ("ssd" or "ssv")."""
    schema = _schema(kind)
    if schema.validate(root):
        return []
    return [f"line {e.line}: {e.message}" for e in schema.error_log]


def _xml(root: etree._Element) -> bytes:
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)


def build(loop: ClosedLoop, path: str | Path, set_name: str | None = None) -> Path:
    """Write the SSP of ``loop`` (parameter set named after the scenario) to ``path``."""
    path = Path(path)
    set_name = set_name or loop.scenario.id
    documents = {SSD_FILE: ("ssd", system_structure(loop, set_name))}
    for comp in components(loop):
        if comp.parameters:
            documents[comp.parameter_source(set_name)] = ("ssv", parameter_set(comp, set_name))
    for name, (kind, root) in documents.items():
        errors = schema_errors(root, kind)
        if errors:
            raise ValueError(f"{name} is not valid SSP 1.0 ({SCHEMAS[kind]}):\n" + "\n".join(errors))
    path.parent.mkdir(parents=True, exist_ok=True)
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as zf:
        for name, (_, root) in documents.items():
            write_zip_entry(zf, name, _xml(root))
        for comp in components(loop):
            write_zip_entry(zf, comp.source, comp.info.path.read_bytes(), compress=False)  # a zip already
    path.write_bytes(buffer.getvalue())
    return path


# ---------------------------------------------------------------------------- reading back
@dataclass(frozen=True)
class Experiment:
    """What a run of the SSP needs that SSP 1.0 leaves to the tool, as the file gives it."""

    start: float
    stop: float
    step: float
    parameter_set: str | None

    @property
    def n_steps(self) -> int:
        return int(round((self.stop - self.start) / self.step))


def _read(path: Path, name: str) -> etree._Element:
    with zipfile.ZipFile(path) as zf:
        return etree.fromstring(zf.read(name))


def experiment(path: str | Path) -> Experiment:
    """Start, stop, step (the OSP annotation) and the name of the parameter set of an SSP."""
    path = Path(path)
    root = _read(path, SSD_FILE)
    ex = root.find("ssd:DefaultExperiment", NS)
    if ex is None or ex.get("stopTime") is None:
        raise ValueError(f"{path}: no DefaultExperiment with a stopTime")
    step = ex.find(f"ssd:Annotations/ssc:Annotation[@type='{OSP_ANNOTATION}']/"
                   f"{{{OSP_NS}}}Algorithm/{{{OSP_NS}}}FixedStepAlgorithm", NS)
    if step is None:
        raise ValueError(f"{path}: no {OSP_ANNOTATION} FixedStepAlgorithm step in the DefaultExperiment")
    sources = [b.get("source") for b in root.iterfind(".//ssd:ParameterBinding", NS)]
    names = {_read(path, s).get("name") for s in sources}
    if len(names) > 1:
        raise ValueError(f"{path}: components bind different parameter sets {sorted(names)}")
    return Experiment(float(ex.get("startTime", "0")), float(ex.get("stopTime")),
                      float(step.get("baseStepSize")), names.pop() if names else None)


def parameters(path: str | Path) -> dict[str, dict[str, tuple[str, str]]]:
    """component -> parameter name -> (SSV type, value text), from the bound .ssv files."""
    path = Path(path)
    root = _read(path, SSD_FILE)
    out: dict[str, dict[str, tuple[str, str]]] = {}
    for comp in root.iterfind("ssd:System/ssd:Elements/ssd:Component", NS):
        values = out.setdefault(comp.get("name"), {})
        for binding in comp.iterfind("ssd:ParameterBindings/ssd:ParameterBinding", NS):
            for p in _read(path, binding.get("source")).iterfind("ssv:Parameters/ssv:Parameter", NS):
                typed = p[0]
                values[p.get("name")] = (etree.QName(typed).localname, typed.get("value"))
    return out


def ssv_value(ssv_type: str, text: str) -> Any:
    """An SSV value literal as a Python value (xs:double, xs:int, xs:boolean, xs:string)."""
    if ssv_type == "Real":
        return float(text)
    if ssv_type == "Integer":
        return int(text)
    if ssv_type == "Boolean":
        if text.strip() not in ("true", "false", "1", "0"):
            raise ValueError(f"{text!r} is not an xs:boolean")
        return text.strip() in ("true", "1")
    return text


# ---------------------------------------------------------------------------- running
@dataclass
class SspRun:
    """One run of an SSP in one loader: the plant position after each step."""

    loader: str
    t: np.ndarray  # communication points t_1 .. t_n (after each step)
    x: np.ndarray  # plant piston.x at those points
    # parameter values the loader holds after initialisation (read back; None: not readable)
    applied: dict[str, dict[str, Any]] | None


POSITION = ("plant", "piston.x")


def _run_fmpy(path: Path, ex: Experiment) -> SspRun:
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import Parameter, ParameterSet, find_components, read_ssd

    ssd = read_ssd(str(path))  # validates SystemStructure.ssd and every bound .ssv
    chosen = ParameterSet(name=ex.parameter_set)
    for comp in find_components(ssd.system):
        for binding in comp.parameterBindings:
            for pset in binding.parameterValues:
                chosen.parameters += [Parameter(name=f"{comp.name}.{p.name}", type=p.type,
                                                value=ssv_value(p.type, p.value))
                                      for p in pset.parameters]
    # simulate_ssp loops "while time < stop" adding the step in floating point; half a step
    # off the stop time gives exactly n steps.
    rows = simulate_ssp(str(path), start_time=ex.start, stop_time=ex.stop - ex.step / 2,
                        step_size=ex.step, parameter_set=chosen)
    # each row is stamped with the start of its step and holds the outputs after it
    return SspRun("fmpy", rows["time"] + ex.step, np.asarray(rows[".".join(POSITION)], float), None)


def _run_libcosim(path: Path, ex: Experiment) -> SspRun:
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.WARNING)
    execution = CosimExecution.from_ssp_file(str(path))  # step from the OSP annotation
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    index = {}
    refs = {}
    for role in set(parameters(path)) | {POSITION[0]}:
        index[role] = execution.slave_index_from_instance_name(role)
        refs[role] = {v.name.decode(): v.reference for v in execution.slave_variables(index[role])}
    x = np.empty(ex.n_steps)
    for k in range(ex.n_steps):
        if not execution.step():
            raise RuntimeError(f"libcosim step {k} of the SSP failed")
        x[k] = observer.last_real_values(index[POSITION[0]], [refs[POSITION[0]][POSITION[1]]])[0]
    ns = execution.status().current_time
    if ns != int(round(ex.stop * 1e9)):
        raise RuntimeError(f"libcosim ran to {ns} ns, not the SSP's stop time {ex.stop} s")
    applied = {}
    for role, values in parameters(path).items():
        read = TypedCalls(observer, "last_{type}_values", index[role])
        applied[role] = {n: read[t]([refs[role][n]])[0] for n, (t, _) in values.items()}
    return SspRun("libcosim", ex.start + ex.step * np.arange(1, ex.n_steps + 1), x, applied)


def _run_ecos(path: Path, ex: Experiment) -> SspRun:
    from ecospy import EcosLib, EcosSimulation

    from pneumatic_fmu.masters.ecos import GET_SPELLING

    with EcosSimulation(step_size=ex.step, ssp_path=str(path)) as sim:
        if not sim.init(ex.start, ex.parameter_set):
            raise RuntimeError(f"ecos could not initialise {path}: {EcosLib.get_last_error()}")
        get = TypedCalls(sim, "get_{type}", spelling=GET_SPELLING)
        applied = {role: {n: get[t](f"{role}::{n}") for n, (t, _) in values.items()}
                   for role, values in parameters(path).items()}
        position = "::".join(POSITION)
        x = np.empty(ex.n_steps)
        for k in range(ex.n_steps):
            sim.step()
            x[k] = sim.get_real(position)
        sim.terminate()
    return SspRun("ecos", ex.start + ex.step * np.arange(1, ex.n_steps + 1), x, applied)


LOADERS = {"fmpy": _run_fmpy, "libcosim": _run_libcosim, "ecos": _run_ecos}


def simulate(path: str | Path, loader: str) -> SspRun:
    """Run the SSP at ``path`` in one of :data:`LOADERS`, with the file's own experiment."""
    if loader not in LOADERS:
        raise ValueError(f"loader must be one of {tuple(LOADERS)}, got {loader!r}")
    path = Path(path)
    return LOADERS[loader](path, experiment(path))
