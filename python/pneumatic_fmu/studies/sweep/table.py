"""A sweep's rows as files: CSV (every value exactly: floats by repr), Parquet, and the CSV
read back."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any


def _csv_cell(v: Any) -> Any:
    if v is None:
        return ""
    if isinstance(v, bool):
        return int(v)
    if isinstance(v, float):
        return repr(v)
    return v


def write_csv(rows: list[dict], cols: list[str], path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(cols)
        for r in rows:
            w.writerow([_csv_cell(r.get(c)) for c in cols])
    return path


def write_parquet(rows: list[dict], cols: list[str], path: Path) -> Path:
    import pyarrow as pa
    import pyarrow.parquet as pq

    def arrow_type(col: str):
        if col in ("classification", "error") or col == "case":
            return pa.string()
        if col in ("run", "reversals", "stationary_spells"):
            return pa.int64()
        values = [r.get(col) for r in rows if r.get(col) is not None]
        if values and all(isinstance(v, bool) for v in values):
            return pa.bool_()
        if values and all(isinstance(v, int) and not isinstance(v, bool) for v in values):
            return pa.int64()
        return pa.float64()

    schema = pa.schema([(c, arrow_type(c)) for c in cols])
    table = pa.Table.from_pylist([{c: r.get(c) for c in cols} for r in rows], schema=schema)
    path.parent.mkdir(parents=True, exist_ok=True)
    pq.write_table(table, path)
    return path


def _cell(column: str, text: str) -> Any:
    if column == "error":
        return text
    if text == "":
        return None
    if column == "classification":
        return text
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def read_rows(path: str | Path) -> list[dict[str, Any]]:
    """Rows back from a sweep's CSV (numbers as int or float, empty cells as None)."""
    with open(path, newline="") as f:
        return [{k: _cell(k, v) for k, v in row.items()} for row in csv.DictReader(f)]
