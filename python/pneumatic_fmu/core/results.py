"""Simulation result container and CSV output."""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

CONTROLLER_PREFIX = "controller."


@dataclass
class Result:
    """Time series at the communication points.

    Columns: ``time`` (s); every plant output under its FMU name (``piston.x`` ...); the
    plant's inputs as applied over the step that starts at that row (``valve1.toExhaust`` ...);
    every controller output prefixed ``controller.``; and ``target.x``.
    """

    scenario: str
    columns: dict[str, np.ndarray]
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def t(self) -> np.ndarray:
        return self.columns["time"]

    @property
    def x(self) -> np.ndarray:
        return self.columns["piston.x"]

    def has(self, name: str) -> bool:
        return name in self.columns

    def get(self, name: str, default: Any = None) -> np.ndarray | None:
        return self.columns.get(name, default)

    def write_csv(self, path: str | Path) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        names = list(self.columns)
        with open(path, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(names)
            cols = [self.columns[n] for n in names]
            for i in range(len(self.t)):
                row = []
                for c in cols:
                    v = c[i]
                    if isinstance(v, (bool, np.bool_)):
                        row.append(int(v))
                    elif isinstance(v, (float, np.floating)):
                        row.append(repr(float(v)))
                    else:
                        row.append(v)
                w.writerow(row)
        return path


# numpy dtype of a recorded FMI 2.0 variable, by its type
DTYPES = {"Real": np.float64, "Integer": np.int64, "Enumeration": np.int64, "Boolean": np.bool_, "String": object}


def _inferred_dtype(col: tuple) -> type:
    if col and all(isinstance(v, (bool, np.bool_)) for v in col):
        return np.bool_
    if col and all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in col):
        return np.int64
    return np.float64


class Recorder:
    """Accumulates rows of named values, then builds a :class:`Result`.

    ``dtypes``: the numpy dtype of each column (see :data:`DTYPES`); without them each
    column's dtype is inferred from its values (bool, int64, else float64).
    """

    def __init__(self, names: list[str], dtypes: list[type] | None = None):
        if dtypes is not None and len(dtypes) != len(names):
            raise ValueError(f"{len(names)} columns but {len(dtypes)} dtypes")
        self.names = names
        self.dtypes = dtypes
        self.rows: list[list[Any]] = []

    def add(self, values: list[Any]) -> None:
        self.rows.append(values)

    def result(self, scenario: str, meta: dict[str, Any]) -> Result:
        columns = list(zip(*self.rows)) if self.rows else [()] * len(self.names)
        dtypes = self.dtypes or [_inferred_dtype(col) for col in columns]
        cols = {n: np.array(col, dtype=dt) for n, col, dt in zip(self.names, columns, dtypes)}
        return Result(scenario, cols, meta)
