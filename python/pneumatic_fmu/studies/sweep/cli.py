"""``pneumatic-fmu sweep`` (``scripts/sweep``, ``pneumatic-sweep``): grids and Monte Carlo
samples of a scenario on Dask.

    pneumatic-fmu sweep SCENARIO [--grid NAME=START:STOP:COUNT[:log]]... [--sample NAME=DIST(a,b)]...
                  [--runs N] [--seed S] [--param NAME=VALUE]... [--workers N | --scheduler ADDRESS]
                  --out FILE.{csv,parquet} [--plot]

Points: the product of the grids (each ``START:STOP:COUNT`` linear, ``:log`` geometric);
then, if there are samples, ``--runs`` draws for each grid point (without samples
``--runs`` repeats each point). A NAME is a ``--param`` name of ``pneumatic-fmu run``; several
names joined by commas take the same value (``initial.p1,initial.p2=...``). Distributions:
``uniform(low, high)``, ``normal(mean, sd)``, ``lognormal(median, sigma)`` (ln X normal with
mean ln(median) and standard deviation sigma), drawn with numpy's default generator seeded
with ``--seed`` (default 0), one draw after another in the order given, so a seed gives the
same points on every machine.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

from pneumatic_fmu.core import paths, scenarios
from pneumatic_fmu.core.coupling import parse_params
from .engine import columns, dashboard_link, run_points, typed_points
from .points import make_points, parse_grid, parse_sample
from .table import write_csv, write_parquet


def summary(rows: list[dict], wall: float, workers: str, running: float | None = None) -> str:
    """The closing line; ``running``: the time from the cluster being up to the last row."""
    failed = sum(1 for r in rows if r["error"])
    classes: dict[str, int] = {}
    for r in rows:
        if not r["error"]:
            classes[r["classification"]] = classes.get(r["classification"], 0) + 1
    step = [r["wall_time_s"] for r in rows]
    cls = ", ".join(f"{k} {v}" for k, v in sorted(classes.items()))
    phase = (f"; cluster up in {wall - running:.1f} s, then {running:.2f} s of runs = "
             f"{len(rows) / running:.1f} runs/s" if running else "")
    return (f"{len(rows)} runs in {wall:.1f} s on {workers} ({len(rows) / wall:.1f} runs/s{phase}; median run "
            f"{np.median(step) * 1e3:.2f} ms on its worker); {failed} failed; {cls}")


# ---------------------------------------------------------------------- main
def parse_args(argv: list[str] | None, prog: str | None = None):
    ap = argparse.ArgumentParser(prog=prog, description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scenario", help="scenario id (pneumatic-fmu run --list)")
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
    ap.add_argument("--batch", type=int, default=None, help="runs per Dask task (default: about 4 tasks per worker, at most 128 native runs or 16 fmpy ones)")
    ap.add_argument("--step", type=float, default=None, help="communication step, s")
    ap.add_argument("--feedback", choices=("sensor", "true"), default="sensor")
    ap.add_argument("--master", choices=("native", "fmpy"), default="native",
                    help="closed-loop runs: the native master (default; fmpy where its library is missing) "
                         "or fmpy (the same rows, slower)")
    ap.add_argument("--out", type=Path, required=True, help="FILE.csv or FILE.parquet (a .csv is written in both cases)")
    ap.add_argument("--plot", action="store_true", help="heat map (two grids), curves (one grid) or histograms (samples)")
    ap.add_argument("--no-progress", action="store_true")
    return ap.parse_args(argv)


def main(argv: list[str] | None = None, prog: str | None = None) -> int:
    args = parse_args(argv, prog)
    if args.out.suffix not in (".csv", ".parquet"):
        print(f"error: --out must end in .csv or .parquet, got {args.out}", file=sys.stderr)
        return 2
    paths.ensure_fmus()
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
        points = typed_points(points, scn)
    except (ValueError, KeyError) as e:
        print(f"error: {e.args[0]}", file=sys.stderr)
        return 2
    workers = args.workers or (None if args.scheduler else len(os.sched_getaffinity(0)))
    where = args.scheduler or f"{workers} local worker process{'es' if workers != 1 else ''}"
    print(f"{scn.id}: {len(points)} runs on {where}", file=sys.stderr)

    bar = None
    up = None

    def started(client) -> None:
        nonlocal bar, up
        up = time.perf_counter()
        link = dashboard_link(client)
        print(f"Dask dashboard: {link}" if link else "Dask dashboard: none (the scheduler serves none)",
              file=sys.stderr)
        if not args.no_progress:
            from tqdm import tqdm

            # redrawn at every finished batch (at most one per batch, so cheap even for 100k
            # runs): tqdm's default skips redraws within 0.1 s of the last, and batches of fast
            # native runs that arrive together would show nothing between 0 and the total
            bar = tqdm(total=len(points), unit="run", file=sys.stderr, dynamic_ncols=True, mininterval=0,
                       miniters=1)

    def finished(rows: list[dict]) -> None:
        if bar is not None:
            bar.update(len(rows))

    wall0 = time.perf_counter()
    try:
        rows = run_points(scn, points, workers=workers, scheduler=args.scheduler, batch_size=args.batch,
                          step=args.step, feedback=args.feedback, master=args.master, on_start=started,
                          on_rows=finished)
    except OSError as e:  # e.g. no scheduler at that address
        print(f"error: {e}", file=sys.stderr)
        return 2
    end = time.perf_counter()
    wall = end - wall0
    if bar is not None:
        bar.close()
    names = list(dict.fromkeys(n for p in points for n in p))
    cols = columns(names)
    csv_path = write_csv(rows, cols, args.out.with_suffix(".csv"))
    print(summary(rows, wall, where, end - up if up is not None else None))
    print(f"wrote {csv_path}")
    if args.out.suffix == ".parquet":
        print(f"wrote {write_parquet(rows, cols, args.out)}")
    if args.plot:
        from .plot import plot_sweep

        print(f"wrote {plot_sweep(rows, scn, grids, samples, args.out.with_suffix('.png'))}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
