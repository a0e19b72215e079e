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
    ``cosim.sweep.run_points`` on a one-worker LocalCluster against the same runs through
    the same worker code (``WorkerRunner``) in this process, each for the 384 points and for
    one point, interleaved: ((dask 384 - dask 1) - (serial 384 - serial 1)) / 383, in wall
    time and in CPU time (this process and its children). Start-up costs cancel.
per-run overhead beyond stepping
    a run's parts besides the step loop plus Dask's share.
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
sys.path.insert(0, str(REPO / "scripts"))

from cosim import paths, sweep  # noqa: E402
from cosim.coupling import ClosedLoop, load_pair  # noqa: E402
from cosim.master import Recording  # noqa: E402
from cosim.master_fmpy import FmpyMaster  # noqa: E402
from cosim.metrics import COLUMNS_READ  # noqa: E402
from cosim.runner import metrics_for  # noqa: E402
from cosim.scenarios import get  # noqa: E402
from cosim.sweep_cli import make_points, parse_grid, read_rows  # noqa: E402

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


def command(workers: int, out: Path) -> float:
    args = ["bash", str(REPO / "scripts" / "sweep"), "EXP12", "--workers", str(workers), "--out", str(out),
            "--no-progress"]
    for g in GRID:
        args += ["--grid", g]
    t0 = time.perf_counter()
    subprocess.run(args, cwd=REPO, check=True, capture_output=True, text=True)
    return time.perf_counter() - t0


def run_parts(points: list[dict]) -> dict[str, list[float]]:
    """Each run split into its step loop and everything else, as a sweep worker runs it."""
    scn = get("EXP12")
    plant, ctrl = load_pair()
    parts: dict[str, list[float]] = {"stepping": [], "build": [], "init": [], "result": [], "metrics": []}
    with FmpyMaster(echo_level=99) as master:
        for point in points:
            t0 = time.perf_counter()
            loop = ClosedLoop.build(scn, plant, ctrl, None, "sensor", point, record=COLUMNS_READ)
            t1 = time.perf_counter()
            master.init(loop)
            rec = Recording(loop)
            rec.add(0, *master.read())
            t2 = time.perf_counter()
            for k in range(loop.n_steps):
                master.step(k)
                rec.add(k + 1, *master.read())
            t3 = time.perf_counter()
            res = rec.result(master, 0.0)
            t4 = time.perf_counter()
            metrics_for(scn, res)
            t5 = time.perf_counter()
            for name, dt in zip(("build", "init", "stepping", "result", "metrics"),
                                (t1 - t0, t2 - t1, t3 - t2, t4 - t3, t5 - t4)):
                parts[name].append(dt)
    return parts


def serial(points: list[dict]) -> list[dict]:
    """The points through the sweep's worker code, in this process, without Dask."""
    scn = get("EXP12")
    plant, ctrl = (sweep.FmuFile.read(p) for p in (paths.plant_fmu(), paths.controller_fmu()))
    with tempfile.TemporaryDirectory() as tmp:
        runner = sweep.WorkerRunner(plant, ctrl, sweep.RunSettings(scn), tmp)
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
    reference = None
    for r in range(args.repeats):
        for w in (1, 2):
            out = OUT / f"grid_{w}w_{r}.csv"
            wait_for_quiet(args.quiet_below)
            load0 = os.getloadavg()[0]
            walls[w].append(command(w, out))
            rows = [{k: v for k, v in row.items() if k != "wall_time_s"} for row in read_rows(out)]
            if reference is None:
                reference = rows
            elif rows != reference:
                sys.exit(f"rows of {out} differ from the first command's")
            print(f"  repeat {r}, {w} worker(s): {walls[w][-1]:.2f} s (load average {load0:.2f} before, "
                  f"{os.getloadavg()[0]:.2f} after)", flush=True)

    share: dict[str, list[float]] = {"wall": [], "cpu": []}
    for r in range(args.repeats):
        wait_for_quiet(args.quiet_below)
        d_all = timed(lambda: sweep.run_points("EXP12", points, workers=1, dashboard_address=None))
        d_one = timed(lambda: sweep.run_points("EXP12", points[:1], workers=1, dashboard_address=None))
        s_all = timed(lambda: serial(points))
        s_one = timed(lambda: serial(points[:1]))
        for i, kind in enumerate(("wall", "cpu")):
            share[kind].append(((d_all[i] - d_one[i]) - (s_all[i] - s_one[i])) / (n - 1))
        print(f"  Dask vs serial, repeat {r}: dask {d_all[0]:.2f} s ({d_all[1]:.2f} CPU), serial {s_all[0]:.2f} s "
              f"({s_all[1]:.2f} CPU); one point {d_one[0]:.2f} / {s_one[0]:.2f} s", flush=True)
    wait_for_quiet(args.quiet_below)
    parts = run_parts(points)

    t1, t2 = statistics.median(walls[1]), statistics.median(walls[2])
    print()
    print("| | 1 worker | 2 workers |")
    print("|---|---:|---:|")
    print(f"| whole command, median of {args.repeats} (s) | {t1:.2f} | {t2:.2f} |")
    print(f"| min-max (s) | {min(walls[1]):.2f}-{max(walls[1]):.2f} | {min(walls[2]):.2f}-{max(walls[2]):.2f} |")
    print(f"| runs per second, whole command | {n / t1:.1f} | {n / t2:.1f} |")
    print()
    print(f"2 workers vs 1: {t1 / t2:.2f}x faster (target >= 1.6x); rows identical in all {2 * args.repeats} commands.")
    med = {k: statistics.median(v) * 1e3 for k, v in parts.items()}
    besides = sum(med.values()) - med["stepping"]
    print(f"a run, median: stepping {med['stepping']:.1f} ms; wiring {med['build']:.3f} ms, "
          f"reset + initialisation {med['init']:.3f} ms, result {med['result']:.3f} ms, "
          f"metrics {med['metrics']:.3f} ms = {besides:.2f} ms besides stepping")
    dw, dc = statistics.median(share["wall"]) * 1e3, statistics.median(share["cpu"]) * 1e3
    print(f"Dask's share per run (one worker, median of {args.repeats}): {dw:.2f} ms wall, {dc:.2f} ms CPU")
    print(f"per-run overhead beyond stepping: {besides:.2f} + {dw:.2f} = {besides + dw:.2f} ms wall "
          f"(target <= 2 ms)")


if __name__ == "__main__":
    main()
