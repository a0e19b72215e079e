"""Model-description lookup and typed variable access for FMI 2.0 and FMI 3.0 co-simulation FMUs.

Variable names are read from the FMU's own modelDescription.xml at run time, so the
scenario files and the masters never hard-code value references.

Every master reaches the FMU through per-type functions (fmpy's ``getReal`` /
``getBoolean``, libcosim's ``last_real_values`` / ``boolean_initial_value`` ...).
:class:`TypedCalls` is the one place that picks the function for a variable's type;
:func:`reader` and :func:`writer` batch a list of names into one call per type.
"""

from __future__ import annotations

import shutil
import tempfile
import zipfile
from dataclasses import dataclass, field, replace
from functools import partial
from pathlib import Path
from typing import Any, Callable, Sequence

from fmpy import extract, read_model_description

# The FMI 2.0 get/set families; an Enumeration is read and written as an Integer.
ACCESS_TYPES = ("Real", "Integer", "Boolean", "String")
# The FMI 3.0 types of these FMUs under the FMI 2.0 names of the same values, so that every
# master addresses both versions alike (an FMI 3.0 master calls getFloat64 for "Real").
FMI2_NAME_OF_FMI3_TYPE = {"Float64": "Real", "Int32": "Integer"}
FMI3_NAME_OF_FMI2_TYPE = {v: k for k, v in FMI2_NAME_OF_FMI3_TYPE.items()}
# entry time of the zips (.ssp, container .fmu) this package writes: fixed, so that two builds
# of the same inputs are byte-identical (the FMUs' own packaging does the same)
_ZIP_TIME = (1980, 1, 1, 0, 0, 0)


@dataclass(frozen=True)
class Var:
    name: str
    vr: int
    type: str  # Real | Integer | Boolean | String | Enumeration
    causality: str
    start: Any = None
    unit: str | None = None  # a name from the FMU's UnitDefinitions

    @property
    def access_type(self) -> str:
        """The FMI 2.0 get/set family of this variable."""
        return "Integer" if self.type == "Enumeration" else self.type

    def coerce(self, value: Any) -> Any:
        """Convert a TOML / command-line value to this variable's Python type."""
        if isinstance(value, str):
            text = value.strip()
            if self.type == "Boolean":
                low = text.lower()
                if low in ("true", "1", "yes", "on"):
                    return True
                if low in ("false", "0", "no", "off"):
                    return False
                raise ValueError(f"{self.name}: cannot read {value!r} as Boolean")
            if self.type in ("Integer", "Enumeration"):
                f = float(text)
                if f != int(f):
                    raise ValueError(f"{self.name}: {value!r} is not an integer")
                return int(f)
            if self.type == "Real":
                return float(text)
            return text
        if self.type == "Boolean":
            if isinstance(value, bool):
                return value
            if value in (0, 1):
                return bool(value)
            raise ValueError(f"{self.name}: {value!r} is not Boolean")
        if self.type in ("Integer", "Enumeration"):
            if isinstance(value, bool) or float(value) != int(value):
                raise ValueError(f"{self.name}: {value!r} is not an integer")
            return int(value)
        if self.type == "Real":
            if isinstance(value, bool):
                raise ValueError(f"{self.name}: Boolean given for a Real")
            return float(value)
        return str(value)


@dataclass
class FmuInfo:
    """Model description of one FMU plus its extracted directory."""

    path: Path
    model_description: Any
    variables: dict[str, Var] = field(default_factory=dict)
    _unzipdir: str | None = None

    @classmethod
    def load(cls, path: str | Path) -> "FmuInfo":
        path = Path(path)
        md = read_model_description(str(path))
        info = cls(path=path, model_description=md)
        for v in md.modelVariables:
            unit = v.unit or (v.declaredType.unit if v.declaredType is not None else None)
            var = Var(name=v.name, vr=int(v.valueReference),
                      type=FMI2_NAME_OF_FMI3_TYPE.get(v.type, v.type), causality=v.causality, unit=unit)
            if v.start is not None:
                try:
                    var = replace(var, start=var.coerce(v.start))
                except ValueError as e:
                    raise ValueError(f"{path}: start value of {v.name}: {e}") from None
            info.variables[v.name] = var
        return info

    # ------------------------------------------------------------------ queries
    @property
    def guid(self) -> str:
        """FMI 2.0's GUID, or FMI 3.0's instantiationToken (fmpy reads it as ``guid``)."""
        return self.model_description.guid

    @property
    def fmi_version(self) -> str:
        return self.model_description.fmiVersion

    @property
    def model_identifier(self) -> str:
        return self.model_description.coSimulation.modelIdentifier

    @property
    def model_name(self) -> str:
        return self.model_description.modelName

    def has(self, name: str) -> bool:
        return name in self.variables

    def var(self, name: str) -> Var:
        try:
            return self.variables[name]
        except KeyError:
            raise KeyError(f"{self.model_name} has no variable {name!r}") from None

    def outputs(self) -> list[Var]:
        return [v for v in self.variables.values() if v.causality == "output"]

    def inputs(self) -> list[Var]:
        return [v for v in self.variables.values() if v.causality == "input"]

    # ------------------------------------------------------------------ files
    def unzipdir(self, parent: str | None = None) -> str:
        """The FMU extracted (once) into a new directory under ``parent`` (default: the temp dir)."""
        if self._unzipdir is None:
            self._unzipdir = extract(str(self.path), unzipdir=tempfile.mkdtemp(prefix="cosim_fmu_", dir=parent))
        return self._unzipdir

    def cleanup(self) -> None:
        if self._unzipdir is not None:
            shutil.rmtree(self._unzipdir, ignore_errors=True)
            self._unzipdir = None


def shared_metadata(infos: Sequence[FmuInfo]) -> dict[str, str]:
    """Metadata for a package of several FMUs: author, copyright and licence where they all
    declare the same, and the latest generationDateAndTime if they all have one."""
    out = {}
    for attr in ("author", "copyright", "license"):
        values = {getattr(i.model_description, attr) for i in infos}
        if len(values) == 1 and None not in values:
            out[attr] = values.pop()
    stamps = [i.model_description.generationDateAndTime for i in infos]
    if stamps and all(stamps):
        out["generationDateAndTime"] = max(stamps)
    return out


def literal(value: Any) -> str:
    """A Python value as an FMI / SSP XML literal (xs:boolean, shortest round-trip double)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def unit_definitions(infos: Sequence[FmuInfo]) -> dict[str, Any]:
    """Unit name -> fmpy Unit from the FMUs' UnitDefinitions (the first FMU defining a name wins)."""
    defs: dict[str, Any] = {}
    for info in infos:
        for u in info.model_description.unitDefinitions:
            defs.setdefault(u.name, u)
    return defs


def write_zip_entry(zf: zipfile.ZipFile, name: str, data: bytes, compress: bool = True) -> None:
    """One file of a package zip, with a fixed time and mode (reproducible archives)."""
    entry = zipfile.ZipInfo(name, date_time=_ZIP_TIME)
    entry.compress_type = zipfile.ZIP_DEFLATED if compress else zipfile.ZIP_STORED
    entry.external_attr = 0o644 << 16
    zf.writestr(entry, data)


# ---------------------------------------------------------------------- typed access
class TypedCalls:
    """One function per FMI 2.0 access type, found on ``api`` by a name template.

    ``TypedCalls(fmu, "get{Type}")`` gives ``fmu.getReal``, ``fmu.getBoolean`` ...;
    ``TypedCalls(observer, "last_{type}_values", index)`` gives
    ``observer.last_real_values`` ... with ``index`` bound as the first argument.
    ``spelling`` replaces ``{type}`` for APIs that shorten some type names (ecospy's
    ``get_bool``, ``make_int_connection``): ``{"Boolean": "bool"}``; ``type_names`` replaces
    ``{Type}`` (an FMI 3.0 API's ``getFloat64`` for "Real": :data:`FMI3_NAME_OF_FMI2_TYPE`).
    """

    def __init__(self, api: Any, template: str, *bound: Any, spelling: dict[str, str] | None = None,
                 type_names: dict[str, str] | None = None):
        self._api, self._template, self._bound = api, template, bound
        self._spelling = spelling or {}
        self._type_names = type_names or {}
        self._calls: dict[str, Callable] = {}

    def __getitem__(self, access_type: str) -> Callable:
        call = self._calls.get(access_type)
        if call is None:
            if access_type not in ACCESS_TYPES:
                raise TypeError(f"no FMI 2.0 access type {access_type!r}")
            name = self._template.format(Type=self._type_names.get(access_type, access_type),
                                         type=self._spelling.get(access_type, access_type.lower()))
            call = getattr(self._api, name)
            if self._bound:
                call = partial(call, *self._bound)
            self._calls[access_type] = call
        return call


def typed_batches(info: FmuInfo, names: Sequence[str]) -> list[tuple[str, list[int], list[int]]]:
    """(access type, positions in ``names``, value references), one entry per type."""
    groups: dict[str, tuple[list[int], list[int]]] = {}
    for i, name in enumerate(names):
        v = info.var(name)
        positions, vrs = groups.setdefault(v.access_type, ([], []))
        positions.append(i)
        vrs.append(v.vr)
    return [(t, positions, vrs) for t, (positions, vrs) in groups.items()]


def reader(info: FmuInfo, names: Sequence[str], calls: TypedCalls) -> Callable[[], list]:
    """``read()`` -> the values of ``names`` in that order, one ``calls[type](vrs)`` per type.

    Booleans come back as Python ``bool`` whatever integer the API returns.
    """
    plan = [(calls[t], positions, vrs, t == "Boolean") for t, positions, vrs in typed_batches(info, names)]
    n = len(names)

    def read() -> list:
        out: list[Any] = [None] * n
        for call, positions, vrs, is_bool in plan:
            values = call(vrs)
            if is_bool:
                values = [bool(v) for v in values]
            for i, value in zip(positions, values):
                out[i] = value
        return out

    return read


def writer(info: FmuInfo, names: Sequence[str], calls: TypedCalls) -> Callable[[Sequence], None]:
    """``write(values)`` with values ordered like ``names``, one ``calls[type](vrs, values)`` per type."""
    plan = [(calls[t], positions, vrs) for t, positions, vrs in typed_batches(info, names)]

    def write(values: Sequence) -> None:
        for call, positions, vrs in plan:
            call(vrs, [values[i] for i in positions])

    return write


def write_values(info: FmuInfo, values: dict[str, Any], calls: TypedCalls) -> None:
    """Write a name -> value mapping, each value coerced to its variable's type."""
    if values:
        names = list(values)
        writer(info, names, calls)([info.var(n).coerce(values[n]) for n in names])
