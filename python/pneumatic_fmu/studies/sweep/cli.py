"""Command line of ``scripts/sweep``: grids and Monte Carlo samples of a scenario on Dask.

    scripts/sweep SCENARIO [--grid NAME=START:STOP:COUNT[:log]]... [--sample NAME=DIST(a,b)]...
                  [--runs N] [--seed S] [--param NAME=VALUE]... [--workers N | --scheduler ADDRESS]
                  --out FILE.{csv,parquet} [--plot]

Points: the product of the grids (each ``START:STOP:COUNT`` linear, ``:log`` geometric);
then, if there are samples, ``--runs`` draws for each grid point (without samples
``--runs`` repeats each point). A NAME is a ``--param`` name of ``scripts/run``; several
names joined by commas take the same value (``initial.p1,initial.p2=...``). Distributions:
``uniform(low, high)``, ``normal(mean, sd)``, ``lognormal(median, sigma)`` (ln X normal with
mean ln(median) and standard deviation sigma), drawn with numpy's default generator seeded
with ``--seed`` (default 0), one draw after another in the order given, so a seed gives the
same points on every machine.
"""

from __future__ import annotations

import argparse
import csv
import itertools
import math
import os
import re
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from . import paths, scenarios, sweep

DISTRIBUTIONS = ("uniform", "normal", "lognormal")


@dataclass(frozen=True)
class Axis:
    """One swept quantity: the parameter names that take it and its values."""

    names: tuple[str, ...]
    values: tuple[float, ...]
    log: bool = False

    @property
    def label(self) -> str:
        return ",".join(self.names)


def _names(text: str, option: str) -> tuple[str, ...]:
    names = tuple(n.strip() for n in text.split(","))
    if not all(names):
        raise ValueError(f"{option}: empty parameter name in {text!r}")
    return names


def parse_grid(spec: str) -> Axis:
    """``NAME=START:STOP:COUNT[:log]`` -> an Axis (np.linspace / np.geomspace, both ends exact)."""
    m = re.fullmatch(r"\s*([^=]+)=([^:]+):([^:]+):(\d+)(:log)?\s*", spec)
    if not m:
        raise ValueError(f"--grid expects NAME=START:STOP:COUNT[:log], got {spec!r}")
    start, stop, count = float(m.group(2)), float(m.group(3)), int(m.group(4))
    if count < 1:
        raise ValueError(f"--grid {spec}: COUNT must be at least 1")
    if m.group(5):
        if start <= 0 or stop <= 0:
            raise ValueError(f"--grid {spec}: a log grid needs START and STOP > 0")
        values = np.geomspace(start, stop, count)
    else:
        values = np.linspace(start, stop, count)
    if count == 1:
        values = np.array([start])
    return Axis(_names(m.group(1), "--grid"), tuple(float(v) for v in values), bool(m.group(5)))


@dataclass(frozen=True)
class Sample:
    names: tuple[str, ...]
    dist: str
    a: float
    b: float

    @property
    def label(self) -> str:
        return ",".join(self.names)

    def draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        if self.dist == "uniform":
            return rng.uniform(self.a, self.b, n)
        if self.dist == "normal":
            return rng.normal(self.a, self.b, n)
        return np.exp(rng.normal(math.log(self.a), self.b, n))


def parse_sample(spec: str) -> Sample:
    """``NAME=DIST(a,b)`` -> a Sample."""
    m = re.fullmatch(r"\s*([^=]+)=\s*(\w+)\(\s*([^,()]+),\s*([^,()]+)\)\s*", spec)
    if not m or m.group(2) not in DISTRIBUTIONS:
        raise ValueError(f"--sample expects NAME=DIST(a,b) with DIST one of {', '.join(DISTRIBUTIONS)}, got {spec!r}")
    s = Sample(_names(m.group(1), "--sample"), m.group(2), float(m.group(3)), float(m.group(4)))
    if s.dist == "uniform" and not s.a < s.b:
        raise ValueError(f"--sample {spec}: uniform(low, high) needs low < high")
    if s.dist in ("normal", "lognormal") and not s.b > 0:
        raise ValueError(f"--sample {spec}: the spread must be > 0")
    if s.dist == "lognormal" and not s.a > 0:
        raise ValueError(f"--sample {spec}: lognormal(median, sigma) needs median > 0")
    return s


def make_points(grids: list[Axis], samples: list[Sample], runs: int, seed: int,
                fixed: dict[str, Any] | None = None) -> list[dict[str, Any]]:
    """Grid product x ``runs`` draws (or repeats), each point with the fixed values too."""
    if runs < 1:
        raise ValueError("--runs must be at least 1")
    names = [n for a in grids for n in a.names] + [n for s in samples for n in s.names] + list(fixed or {})
    duplicated = sorted({n for n in names if names.count(n) > 1})
    if duplicated:
        raise ValueError(f"parameters given more than once: {', '.join(duplicated)}")
    rng = np.random.default_rng(seed)
    draws = [s.draw(rng, runs) for s in samples]
    points = []
    for combo in itertools.product(*[a.values for a in grids]):
        for r in range(runs):
            p: dict[str, Any] = {}
            for axis, v in zip(grids, combo):
                p.update(dict.fromkeys(axis.names, v))
            for s, d in zip(samples, draws):
                p.update(dict.fromkeys(s.names, float(d[r])))
            p.update(fixed or {})
            points.append(p)
    return points


# ---------------------------------------------------------------------- output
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


def summary(rows: list[dict], wall: float, workers: str) -> str:
    failed = sum(1 for r in rows if r["error"])
    classes: dict[str, int] = {}
    for r in rows:
        if not r["error"]:
            classes[r["classification"]] = classes.get(r["classification"], 0) + 1
    step = [r["wall_time_s"] for r in rows]
    cls = ", ".join(f"{k} {v}" for k, v in sorted(classes.items()))
    return (f"{len(rows)} runs in {wall:.1f} s on {workers} ({len(rows) / wall:.1f} runs/s; median run "
            f"{np.median(step) * 1e3:.0f} ms on its worker); {failed} failed; {cls}")


# ---------------------------------------------------------------------- main
def parse_args(argv: list[str] | None):
    ap = argparse.ArgumentParser(prog="pneumatic-sweep" if paths.INSTALLED else "scripts/sweep",
                                 description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scenario", help="scenario id (scripts/run --list)")
    ap.add_argument("--grid", action="append", default=[], metavar="NAME=START:STOP:COUNT[:log]")
    ap.add_argument("--sample", action="append", default=[], metavar="NAME=DIST(a,b)")
    ap.add_argument("--runs", type=int, default=None,
                    help="draws per grid point (needed with --sample); without samples, repeats (default 1)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                    help="a value held in every run (e.g. scheme=2)")
    where = ap.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=None,
                       help="LocalCluster worker processes (default: the CPUs this process may use)")
    where.add_argument("--scheduler", metavar="ADDRESS", help="an existing scheduler, e.g. tcp://host:8786")
    ap.add_argument("--batch", type=int, default=None, help="runs per Dask task (default: about 4 tasks per worker, <= 16)")
    ap.add_argument("--step", type=float, default=None, help="communication step, s")
    ap.add_argument("--feedback", choices=("sensor", "true"), default="sensor")
    ap.add_argument("--out", type=Path, required=True, help="FILE.csv or FILE.parquet (a .csv is written in both cases)")
    ap.add_argument("--plot", action="store_true", help="heat map (two grids), curves (one grid) or histograms (samples)")
    ap.add_argument("--no-progress", action="store_true")
    return ap.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    from .__main__ import parse_params

    args = parse_args(argv)
    if args.out.suffix not in (".csv", ".parquet"):
        print(f"error: --out must end in .csv or .parquet, got {args.out}", file=sys.stderr)
        return 2
    try:
        scn = scenarios.get(args.scenario)
        grids = [parse_grid(g) for g in args.grid]
        samples = [parse_sample(s) for s in args.sample]
        if samples and args.runs is None:
            raise ValueError("--sample needs --runs N (the number of draws)")
        for option, value in (("--workers", args.workers), ("--batch", args.batch)):
            if value is not None and value < 1:
                raise ValueError(f"{option} must be at least 1")
        points = make_points(grids, samples, args.runs or 1, args.seed, parse_params(args.param))
        points = sweep.typed_points(points, scn)
    except (ValueError, KeyError) as e:
        print(f"error: {e.args[0]}", file=sys.stderr)
        return 2
    workers = args.workers or (None if args.scheduler else len(os.sched_getaffinity(0)))
    where = args.scheduler or f"{workers} local worker process{'es' if workers != 1 else ''}"
    print(f"{scn.id}: {len(points)} runs on {where}", file=sys.stderr)

    bar = None

    def started(client) -> None:
        nonlocal bar
        link = sweep.dashboard_link(client)
        print(f"Dask dashboard: {link}" if link else "Dask dashboard: none (the scheduler serves none)",
              file=sys.stderr)
        if not args.no_progress:
            from tqdm import tqdm

            bar = tqdm(total=len(points), unit="run", file=sys.stderr, dynamic_ncols=True)

    def finished(rows: list[dict]) -> None:
        if bar is not None:
            bar.update(len(rows))

    wall0 = time.perf_counter()
    try:
        rows = sweep.run_points(scn, points, workers=workers, scheduler=args.scheduler, batch_size=args.batch,
                                step=args.step, feedback=args.feedback, on_start=started, on_rows=finished)
    except OSError as e:  # e.g. no scheduler at that address
        print(f"error: {e}", file=sys.stderr)
        return 2
    wall = time.perf_counter() - wall0
    if bar is not None:
        bar.close()
    names = list(dict.fromkeys(n for p in points for n in p))
    cols = sweep.columns(names)
    csv_path = write_csv(rows, cols, args.out.with_suffix(".csv"))
    print(summary(rows, wall, where))
    print(f"wrote {csv_path}")
    if args.out.suffix == ".parquet":
        print(f"wrote {write_parquet(rows, cols, args.out)}")
    if args.plot:
        from .sweep_plot import plot_sweep

        print(f"wrote {plot_sweep(rows, scn, grids, samples, args.out.with_suffix('.png'))}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
