"""The 384-run EXP12 grid (tau_c x K_p) through scripts/sweep: 1 vs 2 workers, runs per
second, and the per-run overhead beyond stepping.

    bash scripts/build-fmus.sh && .venv/bin/python scripts/bench/sweep.py [--repeats 3]

Measured:

whole command
    ``scripts/sweep EXP12 --grid tau_c=0.004:0.2:24:log --grid Kp=5e-9:4e-7:16:log
    --workers N --out ...`` timed from outside (Python start, LocalCluster start, FMU
    transfer and load, 384 runs, CSV), alternating N = 1 and 2, ``--repeats`` times each;
    medians and the 1-worker / 2-worker ratio. The rows of every command must be identical
    but for ``wall_time_s``.
a run's parts
    the 384 runs in this process on one FmpyMaster, as a worker runs them (reset, the
    metrics' columns only): the communication-step loop apart from the rest (wiring, reset
    and initialisation, result, metrics).
Dask's share
    ``pneumatic_fmu.studies.sweep.engine.run_points`` on a one-worker LocalCluster against the same runs through
    the same worker code (``WorkerRunner``) in this process, each for the 384 points and for
    one point, interleaved (the order flips every repeat). Start-up costs cancel in the
    differences: Dask's marginal cost of 383 runs is dask 384 - dask 1, the serial one
    serial 384 - serial 1; their ratio, and the difference / 383 = Dask's share per run, in
    wall time and in CPU time (this process and its children); medians over the repeats.
per-run overhead beyond stepping
    a run's parts besides the step loop plus Dask's share, in wall time and in CPU time
    (on a machine other work keeps busy, CPU time is the figure that does not count the
    waits for a core).
through a scheduler
    the whole command with ``--scheduler`` against ``dask scheduler`` and two single-thread
    ``dask worker`` processes started on 127.0.0.1 (and stopped) by this script: its rows
    must equal the local commands' but for ``wall_time_s``.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]

from pneumatic_fmu.core import paths
from pneumatic_fmu.core.coupling import ClosedLoop, load_pair
from pneumatic_fmu.core.metrics import COLUMNS_READ
from pneumatic_fmu.core.scenarios import get
from pneumatic_fmu.masters.base import Recording
from pneumatic_fmu.masters.fmpy import FmpyMaster
from pneumatic_fmu.masters.runner import metrics_for
from pneumatic_fmu.studies.sweep import engine
from pneumatic_fmu.studies.sweep.points import make_points, parse_grid
from pneumatic_fmu.studies.sweep.table import read_rows

GRID = ["tau_c=0.004:0.2:24:log", "Kp=5e-9:4e-7:16:log"]
OUT = REPO / "out" / "bench"


def wait_for_quiet(below: float | None, timeout: float = 1800.0) -> None:
    """Wait until the 1-minute load average (other users of a shared machine) is below ``below``."""
    t0 = time.time()
    while below is not None and os.getloadavg()[0] >= below and time.time() - t0 < timeout:
        time.sleep(10)


def _cpu() -> float:
    """CPU time of this process and of its children that have ended."""
    s, c = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return s.ru_utime + s.ru_stime + c.ru_utime + c.ru_stime


def timed(fn) -> tuple[float, float]:
    w0, c0 = time.perf_counter(), _cpu()
    fn()
    return time.perf_counter() - w0, _cpu() - c0


def command(out: Path, workers: int | None = None, scheduler: str | None = None) -> tuple[float, float]:
    """(wall, CPU time of the command and the processes it started and waited for)."""
    where = ["--workers", str(workers)] if scheduler is None else ["--scheduler", scheduler]
    args = ["bash", str(REPO / "scripts" / "sweep"), "EXP12", *where, "--out", str(out), "--no-progress"]
    for g in GRID:
        args += ["--grid", g]
    return timed(lambda: subprocess.run(args, cwd=REPO, check=True, capture_output=True, text=True))


def rows_of(out: Path) -> list[dict]:
    """A command's rows but for each run's wall time."""
    return [{k: v for k, v in row.items() if k != "wall_time_s"} for row in read_rows(out)]


def _now() -> tuple[float, float]:
    return time.perf_counter(), time.thread_time()


PARTS = ("build", "init", "stepping", "result", "metrics")


def run_parts(points: list[dict]) -> dict[str, list[tuple[float, float]]]:
    """Each run split into its step loop and everything else, as a sweep worker runs it:
    (wall, CPU time of this thread) of each part of each run."""
    scn = get("EXP12")
    plant, ctrl = load_pair()
    parts: dict[str, list[tuple[float, float]]] = {name: [] for name in PARTS}
    with FmpyMaster(echo_level=99) as master:
        for point in points:
            marks = [_now()]
            loop = ClosedLoop.build(scn, plant, ctrl, None, "sensor", point, record=COLUMNS_READ)
            marks.append(_now())
            master.init(loop)
            rec = Recording(loop)
            rec.add(0, *master.read())
            marks.append(_now())
            for k in range(loop.n_steps):
                master.step(k)
                rec.add(k + 1, *master.read())
            marks.append(_now())
            res = rec.result(master, 0.0)
            marks.append(_now())
            metrics_for(scn, res)
            marks.append(_now())
            for name, (w0, c0), (w1, c1) in zip(PARTS, marks, marks[1:]):
                parts[name].append((w1 - w0, c1 - c0))
    return parts


def serial(points: list[dict]) -> list[dict]:
    """The points through the sweep's worker code, in this process, without Dask."""
    scn = get("EXP12")
    plant, ctrl = (engine.FmuFile.read(p) for p in (paths.plant_fmu(), paths.controller_fmu()))
    with tempfile.TemporaryDirectory() as tmp:
        runner = engine.WorkerRunner(plant, ctrl, engine.RunSettings(scn), tmp)
        try:
            return [runner.run(i, p) for i, p in enumerate(points)]
        finally:
            runner.close()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--quiet-below", type=float, default=None, metavar="LOAD",
                    help="before each measurement, wait (up to 30 min) for the 1-minute load average to drop below LOAD")
    args = ap.parse_args()
    paths.ensure_fmus()
    OUT.mkdir(parents=True, exist_ok=True)
    points = make_points([parse_grid(g) for g in GRID], [], 1, 0)
    n = len(points)
    print(f"EXP12 grid {' x '.join(GRID)} = {n} runs; nproc {os.cpu_count()}, "
          f"load average before: {os.getloadavg()[0]:.2f}")

    walls: dict[int, list[float]] = {1: [], 2: []}
    cpus: dict[int, list[float]] = {1: [], 2: []}
    reference = None
    for r in range(args.repeats):
        for w in (1, 2):
            out = OUT / f"grid_{w}w_{r}.csv"
            wait_for_quiet(args.quiet_below)
            load0 = os.getloadavg()[0]
            wall, cpu = command(out, workers=w)
            walls[w].append(wall)
            cpus[w].append(cpu)
            rows = rows_of(out)
            if reference is None:
                reference = rows
            elif rows != reference:
                sys.exit(f"rows of {out} differ from the first command's")
            print(f"  repeat {r}, {w} worker(s): {wall:.2f} s, {cpu:.2f} s CPU (load average {load0:.2f} before, "
                  f"{os.getloadavg()[0]:.2f} after)", flush=True)

    wait_for_quiet(args.quiet_below)
    with tempfile.TemporaryDirectory() as tmp, engine.cluster_on_localhost(2, tmp) as (address, _):
        out = OUT / "grid_scheduler.csv"
        wall_scheduler = command(out, scheduler=address)[0]
        same_on_scheduler = rows_of(out) == reference
    print(f"  through {address} with 2 worker processes: {wall_scheduler:.2f} s, rows "
          f"{'identical' if same_on_scheduler else 'DIFFERENT'}", flush=True)

    # (dask 384, dask 1, serial 384, serial 1) per repeat, each as (wall, CPU)
    measured: list[dict[str, tuple[float, float]]] = []
    runs = {"dask": lambda pts: engine.run_points("EXP12", pts, workers=1, dashboard_address=None),
            "serial": serial}
    for r in range(args.repeats):
        m: dict[str, tuple[float, float]] = {}
        for how in (("dask", "serial") if r % 2 == 0 else ("serial", "dask")):
            wait_for_quiet(args.quiet_below)
            m[how + " all"] = timed(lambda: runs[how](points))
            m[how + " one"] = timed(lambda: runs[how](points[:1]))
        measured.append(m)
        print(f"  Dask vs serial, repeat {r}: dask {m['dask all'][0]:.2f} s ({m['dask all'][1]:.2f} CPU), "
              f"serial {m['serial all'][0]:.2f} s ({m['serial all'][1]:.2f} CPU); one point "
              f"{m['dask one'][0]:.2f} / {m['serial one'][0]:.2f} s", flush=True)
    wait_for_quiet(args.quiet_below)
    parts = run_parts(points)

    t1, t2 = statistics.median(walls[1]), statistics.median(walls[2])
    print()
    print("| | 1 worker | 2 workers |")
    print("|---|---:|---:|")
    print(f"| whole command, median of {args.repeats} (s) | {t1:.2f} | {t2:.2f} |")
    print(f"| min-max (s) | {min(walls[1]):.2f}-{max(walls[1]):.2f} | {min(walls[2]):.2f}-{max(walls[2]):.2f} |")
    print(f"| runs per second, whole command | {n / t1:.1f} | {n / t2:.1f} |")
    print(f"| CPU time of the command, median (s) | {statistics.median(cpus[1]):.2f} | {statistics.median(cpus[2]):.2f} |")
    print()
    print(f"2 workers vs 1: {t1 / t2:.2f}x faster (target >= 1.6x); rows identical in all {2 * args.repeats} commands.")
    besides: dict[str, float] = {}
    for i, kind in enumerate(("wall", "CPU")):
        med = {k: statistics.median(v[i] for v in parts[k]) * 1e3 for k in PARTS}
        besides[kind] = sum(med.values()) - med["stepping"]
        print(f"a run, median {kind} time: stepping {med['stepping']:.1f} ms; wiring {med['build']:.3f} ms, "
              f"reset + initialisation {med['init']:.3f} ms, result {med['result']:.3f} ms, "
              f"metrics {med['metrics']:.3f} ms = {besides[kind]:.2f} ms besides stepping")
    dask_share: dict[str, float] = {}
    for i, kind in enumerate(("wall", "CPU")):
        dask = statistics.median(m["dask all"][i] - m["dask one"][i] for m in measured)
        ser = statistics.median(m["serial all"][i] - m["serial one"][i] for m in measured)
        ratio = statistics.median((m["dask all"][i] - m["dask one"][i]) / (m["serial all"][i] - m["serial one"][i])
                                  for m in measured)
        per_run = statistics.median(((m["dask all"][i] - m["dask one"][i]) - (m["serial all"][i] - m["serial one"][i]))
                                    / (n - 1) * 1e3 for m in measured)
        print(f"{n - 1} runs beyond the first, {kind} time, median of {args.repeats}: Dask (1 worker) {dask:.2f} s, "
              f"serial {ser:.2f} s, ratio Dask / serial {ratio:.3f}; Dask's share per run {per_run:.2f} ms")
        dask_share[kind] = per_run
    for kind in ("wall", "CPU"):
        print(f"per-run overhead beyond stepping, {kind} time: {besides[kind]:.2f} + {dask_share[kind]:.2f} = "
              f"{besides[kind] + dask_share[kind]:.2f} ms (target <= 2 ms)")
    print(f"through a scheduler on 127.0.0.1 with 2 worker processes: {wall_scheduler:.2f} s, {n / wall_scheduler:.1f} "
          f"runs/s; rows {'identical to' if same_on_scheduler else 'DIFFERENT from'} the local commands'")
    if not same_on_scheduler:
        sys.exit(1)


if __name__ == "__main__":
    main()
