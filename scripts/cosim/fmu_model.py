"""Model-description lookup and typed variable access for FMI 2.0 co-simulation FMUs.

Variable names are read from the FMU's own modelDescription.xml at run time, so the
scenario files and the masters never hard-code value references.
"""

from __future__ import annotations

import math
import shutil
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable

from fmpy import extract, read_model_description

TYPES = ("Real", "Integer", "Boolean", "String", "Enumeration")


@dataclass(frozen=True)
class Var:
    name: str
    vr: int
    type: str  # Real | Integer | Boolean | String | Enumeration
    causality: str
    variability: str
    initial: str | None
    start: Any
    unit: str | None
    description: str | None

    @property
    def settable_before_init(self) -> bool:
        """FMI 2.0 table: may be set in 'instantiated' state."""
        if self.variability == "constant":
            return False
        return self.causality == "input" or (
            self.causality == "parameter" or self.initial in ("exact", "approx")
        )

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
            start = v.start
            if start is not None:
                try:
                    start = Var(v.name, 0, v.type, "", "", None, None, None, None).coerce(start)
                except (ValueError, TypeError):
                    pass
            info.variables[v.name] = Var(
                name=v.name,
                vr=int(v.valueReference),
                type=v.type,
                causality=v.causality,
                variability=v.variability,
                initial=v.initial,
                start=start,
                unit=getattr(v, "unit", None) or (v.declaredType.unit if getattr(v, "declaredType", None) is not None else None),
                description=v.description,
            )
        return info

    # ------------------------------------------------------------------ queries
    @property
    def guid(self) -> str:
        return self.model_description.guid

    @property
    def model_identifier(self) -> str:
        return self.model_description.coSimulation.modelIdentifier

    @property
    def model_name(self) -> str:
        return self.model_description.modelName

    @property
    def default_step(self) -> float | None:
        de = self.model_description.defaultExperiment
        if de is not None and de.stepSize is not None:
            return float(de.stepSize)
        return None

    def has(self, name: str) -> bool:
        return name in self.variables

    def var(self, name: str) -> Var:
        try:
            return self.variables[name]
        except KeyError:
            raise KeyError(f"{self.model_name} has no variable {name!r}") from None

    def by_causality(self, *causalities: str) -> list[Var]:
        return [v for v in self.variables.values() if v.causality in causalities]

    def parameters(self) -> list[Var]:
        return self.by_causality("parameter")

    def outputs(self) -> list[Var]:
        return self.by_causality("output")

    def inputs(self) -> list[Var]:
        return self.by_causality("input")

    # ------------------------------------------------------------------ files
    def unzipdir(self) -> str:
        if self._unzipdir is None:
            self._unzipdir = extract(str(self.path), unzipdir=tempfile.mkdtemp(prefix="cosim_fmu_"))
        return self._unzipdir

    def cleanup(self) -> None:
        if self._unzipdir is not None:
            shutil.rmtree(self._unzipdir, ignore_errors=True)
            self._unzipdir = None


class TypedAccess:
    """Grouped, pre-sorted getters/setters on an fmpy FMU2Slave.

    ``getter(names)`` returns a callable that reads all named variables with one FMI call per
    type and returns a tuple of Python values in the order of ``names``.
    """

    def __init__(self, fmu, info: FmuInfo):
        self.fmu = fmu
        self.info = info

    def _group(self, names: Iterable[str]):
        groups: dict[str, list[tuple[int, int]]] = {}
        for i, n in enumerate(names):
            v = self.info.var(n)
            t = "Integer" if v.type == "Enumeration" else v.type
            groups.setdefault(t, []).append((i, v.vr))
        return groups

    def getter(self, names: list[str]):
        groups = self._group(names)
        n = len(names)
        fns = {
            "Real": self.fmu.getReal,
            "Integer": self.fmu.getInteger,
            "Boolean": self.fmu.getBoolean,
            "String": self.fmu.getString,
        }
        plan = [(fns[t], [i for i, _ in items], [vr for _, vr in items], t) for t, items in groups.items()]

        def get() -> list:
            out = [None] * n
            for fn, idx, vrs, t in plan:
                vals = fn(vrs)
                if t == "Boolean":
                    for i, val in zip(idx, vals):
                        out[i] = bool(val)
                else:
                    for i, val in zip(idx, vals):
                        out[i] = val
            return out

        return get

    def setter(self, names: list[str]):
        """Return ``set(values)`` writing ``values`` (ordered like ``names``) with one call per type."""
        groups = self._group(names)
        fns = {
            "Real": self.fmu.setReal,
            "Integer": self.fmu.setInteger,
            "Boolean": self.fmu.setBoolean,
            "String": self.fmu.setString,
        }
        plan = [(fns[t], [i for i, _ in items], [vr for _, vr in items], t) for t, items in groups.items()]

        def set_(values) -> None:
            for fn, idx, vrs, t in plan:
                if t == "Boolean":
                    fn(vrs, [1 if values[i] else 0 for i in idx])
                else:
                    fn(vrs, [values[i] for i in idx])

        return set_

    def set(self, values: dict[str, Any]) -> None:
        if not values:
            return
        by_type: dict[str, tuple[list[int], list[Any]]] = {}
        for name, value in values.items():
            v = self.info.var(name)
            t = "Integer" if v.type == "Enumeration" else v.type
            vrs, vals = by_type.setdefault(t, ([], []))
            vrs.append(v.vr)
            vals.append(v.coerce(value))
        for t, (vrs, vals) in by_type.items():
            if t == "Real":
                self.fmu.setReal(vrs, vals)
            elif t == "Integer":
                self.fmu.setInteger(vrs, vals)
            elif t == "Boolean":
                self.fmu.setBoolean(vrs, [1 if b else 0 for b in vals])
            else:
                self.fmu.setString(vrs, vals)


def is_finite_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x)
