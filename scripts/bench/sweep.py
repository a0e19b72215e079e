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
start-up
    the same command with one grid point (``--grid tau_c=0.032:0.032:1 --grid Kp=...``).
stepping
    the 384 runs again in this process, on one FmpyMaster as a worker runs them (reset,
    metrics' columns only), timing the communication-step loop of each run apart from the
    rest of the run (wiring, reset and initialisation, result, metrics).
per-run overhead beyond stepping
    the in-process parts of a run besides the step loop (medians), plus Dask's share: (whole
    command with 1 worker - start-up - the sum of the rows' ``wall_time_s``, which each
    worker measures around a whole run) / (384 - 1), per repeat, median.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "scripts"))

from cosim import paths  # noqa: E402
from cosim.coupling import ClosedLoop, load_pair  # noqa: E402
from cosim.master import Recording  # noqa: E402
from cosim.master_fmpy import FmpyMaster  # noqa: E402
from cosim.metrics import COLUMNS_READ  # noqa: E402
from cosim.runner import metrics_for  # noqa: E402
from cosim.scenarios import get  # noqa: E402
from cosim.sweep_cli import make_points, parse_grid, read_rows  # noqa: E402

GRID = ["tau_c=0.004:0.2:24:log", "Kp=5e-9:4e-7:16:log"]
ONE_POINT = ["tau_c=0.032:0.032:1", "Kp=9.2e-8:9.2e-8:1"]
OUT = REPO / "out" / "bench"


def wait_for_quiet(below: float | None, timeout: float = 1800.0) -> None:
    """Wait until the 1-minute load average (other users of a shared machine) is below ``below``."""
    t0 = time.time()
    while below is not None and os.getloadavg()[0] >= below and time.time() - t0 < timeout:
        time.sleep(10)


def command(grid: list[str], workers: int, out: Path) -> float:
    args = ["bash", str(REPO / "scripts" / "sweep"), "EXP12", "--workers", str(workers), "--out", str(out),
            "--no-progress"]
    for g in grid:
        args += ["--grid", g]
    t0 = time.perf_counter()
    subprocess.run(args, cwd=REPO, check=True, capture_output=True, text=True)
    return time.perf_counter() - t0


def in_process(points: list[dict]) -> dict[str, list[float]]:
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


def _rows_without_wall(rows: list[dict]) -> list[dict]:
    return [{k: v for k, v in r.items() if k != "wall_time_s"} for r in rows]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--quiet-below", type=float, default=None, metavar="LOAD",
                    help="before each command, wait (up to 30 min) for the 1-minute load average to drop below LOAD")
    args = ap.parse_args()
    paths.ensure_fmus()
    OUT.mkdir(parents=True, exist_ok=True)
    points = make_points([parse_grid(g) for g in GRID], [], 1, 0)
    n = len(points)
    print(f"EXP12 grid {' x '.join(GRID)} = {n} runs; nproc {os.cpu_count()}, "
          f"load average before: {os.getloadavg()[0]:.2f}")

    walls: dict[int, list[float]] = {1: [], 2: []}
    in_runs: list[float] = []  # sum of wall_time_s of the 1-worker commands
    reference = None
    for r in range(args.repeats):
        for w in (1, 2):
            out = OUT / f"grid_{w}w_{r}.csv"
            wait_for_quiet(args.quiet_below)
            load0 = os.getloadavg()[0]
            walls[w].append(command(GRID, w, out))
            rows = read_rows(out)
            if w == 1:
                in_runs.append(sum(row["wall_time_s"] for row in rows))
            if reference is None:
                reference = _rows_without_wall(rows)
            elif _rows_without_wall(rows) != reference:
                sys.exit(f"rows of {out} differ from the first command's")
            print(f"  repeat {r}, {w} worker(s): {walls[w][-1]:.2f} s (load average {load0:.2f} before, "
                  f"{os.getloadavg()[0]:.2f} after)", flush=True)
    wait_for_quiet(args.quiet_below)
    startup = statistics.median(command(ONE_POINT, 1, OUT / f"one_{r}.csv") for r in range(args.repeats))
    wait_for_quiet(args.quiet_below)
    parts = in_process(points)

    t1, t2 = statistics.median(walls[1]), statistics.median(walls[2])
    stepping = sum(parts["stepping"])
    print()
    print("| | 1 worker | 2 workers |")
    print("|---|---:|---:|")
    print(f"| whole command, median of {args.repeats} (s) | {t1:.2f} | {t2:.2f} |")
    print(f"| min-max (s) | {min(walls[1]):.2f}-{max(walls[1]):.2f} | {min(walls[2]):.2f}-{max(walls[2]):.2f} |")
    print(f"| runs per second, whole command | {n / t1:.1f} | {n / t2:.1f} |")
    print(f"| runs per second after start-up | {(n - 1) / (t1 - startup):.1f} | {(n - 1) / (t2 - startup):.1f} |")
    print()
    print(f"2 workers vs 1: {t1 / t2:.2f}x faster (target >= 1.6x); rows identical in all {2 * args.repeats} commands.")
    print(f"start-up (the command with one run, 1 worker): {startup:.2f} s")
    med = {k: statistics.median(v) * 1e3 for k, v in parts.items()}
    print(f"in-process, median per run: stepping {med['stepping']:.1f} ms; wiring {med['build']:.3f} ms, "
          f"reset + initialisation {med['init']:.3f} ms, result {med['result']:.3f} ms, "
          f"metrics {med['metrics']:.3f} ms = {sum(med.values()) - med['stepping']:.2f} ms besides stepping")
    in_worker = sum(med.values()) - med["stepping"]
    dask_share = statistics.median((w1 - startup - runs) / (n - 1) for w1, runs in zip(walls[1], in_runs))
    print(f"sum of stepping over the {n} runs in-process: {stepping:.2f} s; rows' wall_time_s on 1 worker: "
          f"{statistics.median(in_runs):.2f} s (median of the repeats)")
    print(f"Dask's share per run, 1 worker: (command - start-up - sum of wall_time_s) / {n - 1} = "
          f"{dask_share * 1e3:.2f} ms")
    print(f"per-run overhead beyond stepping: {in_worker:.2f} + {dask_share * 1e3:.2f} = "
          f"{in_worker + dask_share * 1e3:.2f} ms (target <= 2 ms)")


if __name__ == "__main__":
    main()
