"""Sweeps at the FMUs' speed (issue 27): a sweep run's whole cost against the compiled floor,
and 1 against 2 workers on a 4,096-run sweep.

    bash scripts/build-fmus.sh && .venv/bin/python scripts/bench/sweep.py [--part per-run|workers|scheduler|all]
        [--rounds 7] [--runs 40] [--repeats 3] [--quiet-below LOAD]

Every figure is a median; the 1-minute load average is printed before and after each
measurement (this 2-core machine is shared: CPU time is given beside wall time, since it
does not count the waits for a core).

per-run (EXP12, 3,000 steps, scheme 3; and the same run with scheme 4)
    In each of ``--rounds`` rounds, one after another, each ``--runs`` runs of the same point:
    ``floor``: floor-master (scripts/bench/floor.py), the minimal compiled master, on the same
    .fmu binaries, recording only piston.x, piston.v, piston.stuck; ``native``: the sweep's
    worker code (``WorkerRunner.run``: wiring, reset and initialisation, stepping, recording,
    metrics, the row) on the native master; ``fmpy``: the same on the fmpy master (3 runs a
    round); ``libcosim``: libcosim's best case in a child process pinned to one CPU with
    affinity-nprocs preloaded (no worker threads): a new execution per run (libcosim
    cannot reset a slave), both slaves, a time-series observer of piston.x and piston.v
    (libcosimpy records no Boolean series, so not even piston.stuck), ``step(3000)``.
    Ratios to the floor are of the medians over the rounds. The native run's parts come from
    the same master called part by part. The floor's last piston.x must equal the native
    run's bit for bit (the same run).
Dask's share
    ``run_points`` on a one-worker LocalCluster against the same worker code in this process
    (``--dask-points`` points each, and one point each, interleaved): Dask's marginal cost per
    run = ((dask all - dask one) - (serial all - serial one)) / (points - 1).
workers
    ``scripts/sweep EXP12`` over the robustness map's distributions, ``--runs 4096 --seed 1``,
    with ``--workers 1`` and ``2`` alternately, ``--repeats`` times each: the whole command
    timed from outside, and the sweep's own split (cluster start, then the runs); the rows of
    every command must be identical but for wall_time_s.
scheduler
    the same sweep through ``--scheduler`` on a ``dask scheduler`` with two single-thread
    ``dask worker`` processes on 127.0.0.1, with its progress bar on: rows identical to the
    local commands', and the bar's last state (4096/4096, the rate) printed.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import floor

from pneumatic_fmu.core import paths
from pneumatic_fmu.core.scenarios import get
from pneumatic_fmu.studies.maps.robustness import SAMPLES
from pneumatic_fmu.studies.sweep import engine
from pneumatic_fmu.studies.sweep.table import read_rows

REPO = paths.REPO
OUT = REPO / "out" / "bench"
CASES = {"EXP12, scheme 3": {}, "EXP12, scheme 4": {"scheme": 4}}
MC_RUNS, MC_SEED = 4096, 1


def load() -> float:
    return os.getloadavg()[0]


def wait_for_quiet(below: float | None, timeout: float = 1800.0) -> None:
    """Wait until the 1-minute load average (other users of a shared machine) is below ``below``."""
    t0 = time.time()
    while below is not None and load() >= below and time.time() - t0 < timeout:
        time.sleep(10)


def _cpu() -> float:
    """CPU time of this process and of its children that have ended."""
    s, c = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return s.ru_utime + s.ru_stime + c.ru_utime + c.ru_stime


def median(values) -> float:
    return statistics.median(list(values))


# ---------------------------------------------------------------------- per run
def worker_runs(master: str, scn, point: dict, runs: int) -> tuple[float, float, dict]:
    """Median wall and thread-CPU seconds of ``runs`` runs of ``point`` through the sweep's
    worker code on ``master`` (one run first, untimed: loading and instantiation), and a row."""
    plant, ctrl = (engine.FmuFile.read(p) for p in (paths.plant_fmu(), paths.controller_fmu()))
    with tempfile.TemporaryDirectory() as tmp:
        runner = engine.WorkerRunner(plant, ctrl, engine.RunSettings(scn, master=master), tmp)
        try:
            row = runner.run(0, point)
            walls, cpus = [], []
            for i in range(runs):
                w0, c0 = time.perf_counter(), time.thread_time()
                row = runner.run(i, point)
                walls.append(time.perf_counter() - w0)
                cpus.append(time.thread_time() - c0)
        finally:
            runner.close()
    if row["error"]:
        sys.exit(f"{master}: {row['error']}")
    return median(walls), median(cpus), row


def native_parts(scn, point: dict, runs: int) -> dict[str, float]:
    """A native run's parts as a worker does them, median thread-CPU ms each."""
    import numpy as np

    from pneumatic_fmu.core.coupling import ClosedLoop, load_pair
    from pneumatic_fmu.core.metrics import COLUMNS_READ
    from pneumatic_fmu.masters.native import NativeMaster
    from pneumatic_fmu.masters.runner import metrics_for

    plant, ctrl = load_pair()
    parts: dict[str, list[float]] = {k: [] for k in ("wiring", "reset + initialisation", "stepping", "result",
                                                       "metrics")}
    with NativeMaster(echo_level=99) as master:
        for i in range(runs + 1):
            marks = [time.thread_time()]
            loop = ClosedLoop.build(scn, plant, ctrl, None, "sensor", point, record=COLUMNS_READ)
            recording = master._recording(loop)
            marks.append(time.thread_time())
            data = np.empty((len(recording.layout), loop.n_steps + 1))
            master.init(loop, data)
            marks.append(time.thread_time())
            master.steps(0, loop.n_steps, data)
            marks.append(time.thread_time())
            arrays = [c if dt is np.float64 else (c != 0) if dt is np.bool_ else c.astype(dt)
                      for c, (_, dt, _, _) in zip(data, recording.layout)]
            res = recording.result_of_columns(master, 0.0, arrays, 0)
            marks.append(time.thread_time())
            metrics_for(scn, res)
            marks.append(time.thread_time())
            if i:  # the first run instantiates
                for name, a, b in zip(parts, marks, marks[1:]):
                    parts[name].append(b - a)
    return {k: median(v) * 1e3 for k, v in parts.items()}


def libcosim_child(point: dict, runs: int) -> dict | None:
    """libcosim's best case (module doc) in a pinned child without worker threads, or None
    when libcosimpy is not installed."""
    import importlib.util

    if importlib.util.find_spec("libcosimpy") is None:
        return None
    from coupled import affinity_shim

    env = dict(os.environ, LD_PRELOAD=str(affinity_shim()))
    out = subprocess.run([sys.executable, __file__, "--libcosim-child", json.dumps(point), "--runs", str(runs)],
                         capture_output=True, text=True, check=True, env=env).stdout
    return json.loads(out.strip().splitlines()[-1])


def libcosim_runs(point: dict, runs: int) -> dict:
    """In the child: pinned to one CPU, ``runs`` libcosim runs (creation, then stepping)."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimObserver import CosimObserver

    from pneumatic_fmu.masters.libcosim import connected_execution

    os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    loop = floor.loop_of("EXP12", point)
    threads0 = len(os.listdir("/proc/self/task"))
    create, stepping, threads = [], [], 0
    for _ in range(runs + 1):
        c0 = time.thread_time()
        execution, ip, _ = connected_execution(loop)
        observer = CosimObserver.create_time_series(buffer_size=loop.n_steps + 1)
        execution.add_observer(observer)
        for name in ("piston.x", "piston.v"):
            observer.start_time_series(ip, loop.plant.var(name).vr, CosimVariableType.REAL)
        threads = max(threads, len(os.listdir("/proc/self/task")) - threads0)
        c1 = time.thread_time()
        assert execution.step(loop.n_steps)
        observer.time_series_real_samples(ip, loop.plant.var("piston.x").vr, 1, loop.n_steps)
        c2 = time.thread_time()
        create.append(c1 - c0)
        stepping.append(c2 - c1)
        del observer, execution
    return {"create_ms": median(create[1:]) * 1e3, "stepping_ms": median(stepping[1:]) * 1e3,
            "worker_threads": threads}


def per_run(rounds: int, runs: int, quiet: float | None) -> None:
    workdir = Path(tempfile.mkdtemp(prefix="bench-floor-"))
    program = floor.build()
    for case, point in CASES.items():
        scn = get("EXP12")
        loop = floor.loop_of("EXP12", point)
        args = floor.arguments(loop, workdir, runs=runs)
        got: dict[str, list] = {k: [] for k in ("floor", "floor cpu", "native", "native cpu", "fmpy", "fmpy cpu",
                                                "libcosim")}
        print(f"{case}: {rounds} rounds of {runs} runs; load average before {load():.2f}", flush=True)
        for r in range(rounds):
            wait_for_quiet(quiet)
            f = floor.run(args, program)
            got["floor"].append(f["median-ns-per-run"] / 1e6)
            got["floor cpu"].append(f["median-cpu-ns-per-run"] / 1e6)
            w, c, row = worker_runs("native", scn, point, runs)
            got["native"].append(w * 1e3)
            got["native cpu"].append(c * 1e3)
            final_x = _from_bits(f["final-x"])
            if (0.13 - final_x) * 1e3 != row["final_error_mm"]:
                sys.exit(f"{case}: the floor's final piston.x {final_x!r} is not the native run's")
            w, c, _ = worker_runs("fmpy", scn, point, 3)
            got["fmpy"].append(w * 1e3)
            got["fmpy cpu"].append(c * 1e3)
            lc = libcosim_child(point, max(3, runs // 4))
            if lc is not None:
                got["libcosim"].append(lc)
            print(f"  round {r}: floor {got['floor'][-1]:.3f} ms ({got['floor cpu'][-1]:.3f} CPU), native "
                  f"{got['native'][-1]:.3f} ({got['native cpu'][-1]:.3f} CPU), fmpy {got['fmpy'][-1]:.1f}"
                  + (f", libcosim {lc['create_ms']:.1f} + {lc['stepping_ms']:.2f} CPU ({lc['worker_threads']} "
                     "worker threads)" if lc else "") + f"; load average {load():.2f}", flush=True)
        m = {k: median(v) for k, v in got.items() if v and k != "libcosim"}
        parts = native_parts(scn, point, runs)
        print(f"\n| {case}, per run, median of {rounds} rounds | wall ms | CPU ms | x floor (wall) | x floor (CPU) |")
        print("|---|---:|---:|---:|---:|")
        print(f"| floor-master (compiled, minimal) | {m['floor']:.3f} | {m['floor cpu']:.3f} | 1 | 1 |")
        print(f"| sweep run, native master | {m['native']:.3f} | {m['native cpu']:.3f} | {m['native'] / m['floor']:.2f} | "
              f"{m['native cpu'] / m['floor cpu']:.2f} |")
        print(f"| sweep run, fmpy master | {m['fmpy']:.1f} | {m['fmpy cpu']:.1f} | {m['fmpy'] / m['floor']:.1f} | "
              f"{m['fmpy cpu'] / m['floor cpu']:.1f} |")
        if got["libcosim"]:
            create = median(x["create_ms"] for x in got["libcosim"])
            step = median(x["stepping_ms"] for x in got["libcosim"])
            print(f"| libcosim, no worker threads: new execution + stepping (CPU) | | {create:.2f} + {step:.2f} | | "
                  f"{(create + step) / m['floor cpu']:.1f} ({step / m['floor cpu']:.2f} stepping alone) |")
        print(f"\nnative run's parts (CPU ms): " + ", ".join(f"{k} {v:.3f}" for k, v in parts.items())
              + f"; load average after {load():.2f}\n", flush=True)


def _from_bits(hex16: str) -> float:
    import struct

    return struct.unpack(">d", bytes.fromhex(hex16))[0]


def dask_share(points_n: int, repeats: int, quiet: float | None) -> None:
    scn = get("EXP12")
    points = [{"tau_c": 0.032, "Kp": 92e-9}] * points_n

    def serial(pts):
        plant, ctrl = (engine.FmuFile.read(p) for p in (paths.plant_fmu(), paths.controller_fmu()))
        with tempfile.TemporaryDirectory() as tmp:
            runner = engine.WorkerRunner(plant, ctrl, engine.RunSettings(scn), tmp)
            try:
                return [runner.run(i, p) for i, p in enumerate(pts)]
            finally:
                runner.close()

    ways = {"dask": lambda pts: engine.run_points("EXP12", pts, workers=1, dashboard_address=None), "serial": serial}
    shares = {"wall": [], "CPU": []}
    for r in range(repeats):
        m = {}
        for how in (("dask", "serial") if r % 2 == 0 else ("serial", "dask")):
            for label, pts in (("all", points), ("one", points[:1])):
                wait_for_quiet(quiet)
                w0, c0 = time.perf_counter(), _cpu()
                ways[how](pts)
                m[how, label] = (time.perf_counter() - w0, _cpu() - c0)
        for i, kind in enumerate(("wall", "CPU")):
            d = m["dask", "all"][i] - m["dask", "one"][i]
            s = m["serial", "all"][i] - m["serial", "one"][i]
            shares[kind].append((d - s) / (points_n - 1) * 1e3)
        print(f"  Dask vs serial, repeat {r}: dask {m['dask', 'all'][0]:.2f} s, serial {m['serial', 'all'][0]:.2f} s "
              f"for {points_n} runs; load average {load():.2f}", flush=True)
    print(f"Dask's share per run (1 worker, batches of {engine.default_batch_size(points_n, 1, 'native')}): "
          f"{median(shares['wall']):.3f} ms wall, {median(shares['CPU']):.3f} ms CPU\n")


# ---------------------------------------------------------------------- workers and scheduler
def sweep_command(out: Path, where: list[str], progress: bool = False) -> tuple[float, float, str, str]:
    """(wall, CPU of the command and its children, stdout, stderr) of the 4,096-run sweep."""
    args = ["bash", str(REPO / "scripts" / "sweep"), "EXP12", *where, "--runs", str(MC_RUNS), "--seed", str(MC_SEED),
            "--out", str(out)] + [a for spec, _, _ in SAMPLES for a in ("--sample", spec)]
    if not progress:
        args.append("--no-progress")
    w0, c0 = time.perf_counter(), _cpu()
    proc = subprocess.run(args, cwd=REPO, check=True, capture_output=True, text=True)
    return time.perf_counter() - w0, _cpu() - c0, proc.stdout, proc.stderr


def rows_of(out: Path) -> list[dict]:
    return [{k: v for k, v in row.items() if k != "wall_time_s"} for row in read_rows(out)]


def running_time(stdout: str) -> float:
    """The sweep's own 'then X s of runs' (from the cluster being up to the last row)."""
    return float(re.search(r"then ([0-9.]+) s of runs", stdout).group(1))


def workers(repeats: int, quiet: float | None) -> list[dict]:
    OUT.mkdir(parents=True, exist_ok=True)
    walls = {1: [], 2: []}
    runs_phase = {1: [], 2: []}
    reference = None
    for r in range(repeats):
        for w in (1, 2):
            wait_for_quiet(quiet)
            out = OUT / f"mc_{w}w_{r}.csv"
            load0 = load()
            wall, cpu, stdout, _ = sweep_command(out, ["--workers", str(w)])
            rows = rows_of(out)
            reference = reference or rows
            if rows != reference:
                sys.exit(f"rows of {out} differ from the first command's")
            walls[w].append(wall)
            runs_phase[w].append(running_time(stdout))
            print(f"  repeat {r}, {w} worker(s): {wall:.2f} s, {cpu:.2f} s CPU, runs {runs_phase[w][-1]:.2f} s "
                  f"(load average {load0:.2f} before, {load():.2f} after)", flush=True)
    t1, t2 = median(walls[1]), median(walls[2])
    p1, p2 = median(runs_phase[1]), median(runs_phase[2])
    print(f"\n| {MC_RUNS} runs, median of {repeats} | 1 worker | 2 workers | 2 vs 1 |")
    print("|---|---:|---:|---:|")
    print(f"| whole command (s) | {t1:.2f} | {t2:.2f} | {t1 / t2:.2f}x |")
    print(f"| runs per second, whole command | {MC_RUNS / t1:.0f} | {MC_RUNS / t2:.0f} | |")
    print(f"| the runs, from the cluster up to the last row (s) | {p1:.2f} | {p2:.2f} | {p1 / p2:.2f}x |")
    print(f"| runs per second, runs | {MC_RUNS / p1:.0f} | {MC_RUNS / p2:.0f} | |\n")
    return reference


def scheduler(reference: list[dict] | None, quiet: float | None) -> None:
    wait_for_quiet(quiet)
    with tempfile.TemporaryDirectory() as tmp, engine.cluster_on_localhost(2, tmp) as (address, _):
        out = OUT / "mc_scheduler.csv"
        wall, _, stdout, stderr = sweep_command(out, ["--scheduler", address], progress=True)
    bar = [s for s in re.split(r"[\r\n]", stderr) if f"{MC_RUNS}/{MC_RUNS}" in s]
    same = reference is None or rows_of(out) == reference
    print(f"through {address} with 2 worker processes: {wall:.2f} s ({running_time(stdout):.2f} s of runs); rows "
          f"{'identical to the local commands' if reference else 'not compared'}; "
          f"progress bar's last state: {bar[-1].strip() if bar else 'NONE'}")
    if not same or not bar:
        sys.exit(1)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--part", choices=("per-run", "workers", "scheduler", "all"), default="all")
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--runs", type=int, default=40)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--dask-points", type=int, default=1024)
    ap.add_argument("--quiet-below", type=float, default=None, metavar="LOAD",
                    help="before each measurement, wait (up to 30 min) for the 1-minute load average to drop below LOAD")
    ap.add_argument("--libcosim-child", metavar="POINT", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.libcosim_child is not None:
        print(json.dumps(libcosim_runs(json.loads(args.libcosim_child), args.runs)))
        return
    paths.ensure_fmus()
    print(f"nproc {os.cpu_count()}, load average {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    if args.part in ("per-run", "all"):
        per_run(args.rounds, args.runs, args.quiet_below)
        dask_share(args.dask_points, args.repeats, args.quiet_below)
    reference = None
    if args.part in ("workers", "all"):
        reference = workers(args.repeats, args.quiet_below)
    if args.part in ("scheduler", "all"):
        scheduler(reference, args.quiet_below)


if __name__ == "__main__":
    main()
