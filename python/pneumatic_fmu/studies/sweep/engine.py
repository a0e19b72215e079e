"""Many runs of one scenario on dask.distributed: a list of parameter sets in, one row per run out.

:func:`run_points` is the engine behind ``pneumatic-fmu sweep`` and the one to call from other
studies (a calibration's Latin-hypercube or Sobol points are just another list of
parameter dicts)::

    rows = run_points("EXP12", [{"tau_c": 0.016, "Kp": 46e-9}, {"tau_c": 0.032, "Kp": 92e-9}],
                      workers=2)

Each point maps ``--param`` names (plant or controller, ``plant:`` / ``controller:``
prefixes allowed) to values. Each row holds ``run`` (the point's index), the point's
values, every field of :class:`pneumatic_fmu.core.metrics.Metrics` but ``case``, ``wall_time_s`` (the
run on its worker: wiring, reset, initialisation, stepping, metrics) and ``error`` (empty,
or why the run failed: a refused parameter, an FMU error; the metrics are then empty).

How the work is spread
    Runs go to the workers in batches (:func:`default_batch_size`), one Dask task per batch.
    The two FMU files are sent to every worker once (``scatter(broadcast=True)``), so
    workers need no shared file system; each worker thread extracts and instantiates each
    FMU once and starts every further run with ``fmi2Reset`` on the same instances. A run
    that fails frees its instances; the next run loads fresh ones. Closed-loop scenarios run
    on ``master``: by default the native master (:mod:`pneumatic_fmu.masters.native`, each
    whole run in compiled code; where its library is missing, the fmpy master with a
    one-line notice), ``"fmpy"`` for the fmpy master (the same rows, bit for bit); open-loop
    ones on the plant alone (fresh instance per run).
Where it runs
    ``client``: an existing ``distributed.Client``; ``scheduler``: the address of a running
    scheduler (``dask scheduler`` / ``dask worker``); otherwise a ``LocalCluster`` of
    ``workers`` single-threaded worker processes, closed afterwards. Workers import
    ``pneumatic_fmu`` as installed in their environment: a LocalCluster's are this
    environment's, a scheduler's workers need the same version installed (``pip install
    'pneumatic-fmu[sweep]'``, or ``pip install -e .`` of the same commit), which
    :func:`run_batch` checks (:func:`package_version`) before it runs anything.
Determinism
    A row depends only on the scenario, the FMU files and the point: not on the worker,
    the batch, or what ran before it on that worker (reset == fresh instance, tested).
    If a worker dies, the scheduler reruns its batches elsewhere; a batch whose task
    raises is retried (``retries``).
"""

from __future__ import annotations

import hashlib
import math
import os
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from contextlib import contextmanager
from dataclasses import dataclass, fields, replace
from functools import cache
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator

from pneumatic_fmu.core import paths
from pneumatic_fmu.core.coupling import ClosedLoop, load_pair, resolve_parameter
from pneumatic_fmu.core.metrics import COLUMNS_READ, Metrics
from pneumatic_fmu.core.scenarios import Scenario, get

# what pneumatic-fmu run prints first, then the other Metrics fields (all but ``case``)
_PRINTED = ["classification", "settle_time_s", "overshoot_mm", "overshoot_pct", "final_error_mm",
            "tail_pp_mm", "window_pp_mm", "t90_s", "stationary_spells"]
METRIC_COLUMNS = _PRINTED + [f.name for f in fields(Metrics) if f.name not in _PRINTED and f.name != "case"]
TAIL_COLUMNS = ["wall_time_s", "error"]


def columns(param_names: Iterable[str]) -> list[str]:
    """Row columns for points with these parameter names."""
    return ["run", *param_names, *METRIC_COLUMNS, *TAIL_COLUMNS]


# ---------------------------------------------------------------------- what a task carries
@dataclass(frozen=True)
class FmuFile:
    """An FMU's bytes, sent to the workers; named by content so every worker runs the same file."""

    name: str
    data: bytes
    digest: str  # sha256 of data

    @classmethod
    def read(cls, path: str | Path) -> "FmuFile":
        path = Path(path)
        data = path.read_bytes()
        return cls(path.name, data, hashlib.sha256(data).hexdigest())

    def materialize(self, directory: str | Path) -> Path:
        """Write the file under ``directory/<digest>/`` once (atomically) and return its path."""
        target = Path(directory) / self.digest[:16] / self.name
        if not target.is_file():
            target.parent.mkdir(parents=True, exist_ok=True)
            tmp = target.with_name(f".{target.name}.{os.getpid()}.{threading.get_ident()}")
            tmp.write_bytes(self.data)
            os.replace(tmp, target)
        return target


@dataclass(frozen=True)
class RunSettings:
    """What every run of a sweep shares."""

    scenario: Scenario
    step: float | None = None
    feedback: str = "sensor"
    coupling: str = "jacobi"
    code_version: str = ""
    master: str = "native"  # closed loops; a name of pneumatic_fmu.masters.registry.MASTERS


@cache
def package_version() -> str:
    """Hash of the sources of the whole ``pneumatic_fmu`` package as this process imports
    them: client and workers must run the same code."""
    h = hashlib.sha256()
    for path in sorted(paths.PACKAGE.rglob("*.py")):
        h.update(path.relative_to(paths.PACKAGE).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


# ---------------------------------------------------------------------- worker side
class WorkerRunner:
    """Runs points of one sweep in one worker thread, on FMUs loaded once."""

    def __init__(self, plant: FmuFile, controller: FmuFile, settings: RunSettings, workdir: str):
        from pneumatic_fmu.core.fmu_model import FmuInfo

        self.settings = settings
        self.workdir = workdir
        self.plant = FmuInfo.load(plant.materialize(Path(workdir) / "fmus"))
        self.controller = FmuInfo.load(controller.materialize(Path(workdir) / "fmus"))
        self.master = None

    def _master(self):
        from pneumatic_fmu.masters.registry import make_master

        if self.master is None:
            for info in (self.plant, self.controller):
                info.unzipdir(parent=self.workdir)
            # errors go into the rows, not to stderr
            self.master = make_master(self.settings.master, self.settings.coupling, echo_level=99)
        return self.master

    def run(self, index: int, point: dict[str, Any]) -> dict[str, Any]:
        from pneumatic_fmu.masters.base import simulate
        from pneumatic_fmu.masters.runner import metrics_for

        s = self.settings
        row: dict[str, Any] = {"run": index, **point}
        wall0 = time.perf_counter()
        try:
            if s.scenario.kind == "open_loop":
                from pneumatic_fmu.masters.openloop import run_open_loop

                res = run_open_loop(s.scenario, plant_path=self.plant.path, step=s.step, overrides=point,
                                    feedback=s.feedback)
            else:
                loop = ClosedLoop.build(s.scenario, self.plant, self.controller, s.step, s.feedback, point,
                                        record=COLUMNS_READ)
                res = simulate(self._master(), loop)
            m = metrics_for(s.scenario, res)
            row.update({c: getattr(m, c) for c in METRIC_COLUMNS})
            row["error"] = ""
        except Exception as e:  # a failed run is a row with its reason, and the sweep goes on
            row.update(dict.fromkeys(METRIC_COLUMNS))
            row["error"] = f"{type(e).__name__}: {e}"
            self.close(terminate=False)
        row["wall_time_s"] = time.perf_counter() - wall0
        return row

    def close(self, terminate: bool = True) -> None:
        if self.master is not None:
            self.master.close(terminate)
            self.master = None


_local = threading.local()


def _worker_dir() -> str:
    try:
        from distributed import get_worker

        return get_worker().local_directory
    except ValueError:  # not inside a Dask worker (run_batch called directly)
        return tempfile.gettempdir()


def run_batch(plant: FmuFile, controller: FmuFile, settings: RunSettings,
              batch: list[tuple[int, dict[str, Any]]]) -> list[dict[str, Any]]:
    """A Dask task: run ``batch`` (index, point) on this thread's runner for these FMUs."""
    if settings.code_version and settings.code_version != package_version():
        raise RuntimeError(f"this worker runs pneumatic_fmu {package_version()}, the client {settings.code_version}: "
                           "install the client's version on the workers and restart them")
    key = (plant.digest, controller.digest, settings)
    runner = getattr(_local, "runner", None)
    if runner is None or _local.key != key:
        if runner is not None:
            runner.close()
        runner = WorkerRunner(plant, controller, settings, _worker_dir())
        _local.runner, _local.key = runner, key
    return [runner.run(i, p) for i, p in batch]


# ---------------------------------------------------------------------- client side
# the most runs per task by master: a task of a few tenths of a second keeps Dask's share of a
# run small (a native run takes about 2 ms, an fmpy run about 50 times that) and the progress
# bar moving
MAX_BATCH = {"native": 128, "fmpy": 16}


def default_batch_size(n_points: int, n_workers: int, master: str = "native") -> int:
    """About four batches per worker for load balance, at most :data:`MAX_BATCH` runs per task."""
    return max(1, min(MAX_BATCH.get(master, 16), math.ceil(n_points / (4 * max(1, n_workers)))))


def typed_points(points: list[dict[str, Any]], scenario: Scenario, plant_path=None,
                 controller_path=None) -> list[dict[str, Any]]:
    """The points with each value coerced to its variable's type (``scheme`` 2.0 -> 2, "0.5" -> 0.5).

    Raises KeyError for a name neither FMU can take, ValueError for a value of the wrong
    kind: before anything is submitted.
    """
    plant, controller = load_pair(plant_path, controller_path)
    if scenario.kind != "closed_loop":
        controller = None
    var = {}
    for name in {n for p in points for n in p}:
        info = plant if resolve_parameter(name, plant, controller) == "plant" else controller
        var[name] = info.var(name.split(":", 1)[1] if name.startswith(("plant:", "controller:")) else name)
    return [{n: var[n].coerce(v) for n, v in p.items()} for p in points]


# A LocalCluster's diagnostics, slowed to what a sweep needs: the workers' statistical
# profiler (every thread 100 times a second) and the event-loop, system and memory monitors
# (every 20, 500 and 100 ms in every process) cost an idle one-worker cluster 3 % of a core,
# 0.8 % like this; the dashboard still shows tasks, progress and memory.
QUIET_MONITORS = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "500ms",
    "distributed.admin.system-monitor.interval": "2s",
    "distributed.worker.memory.monitor-interval": "1s",
}


@contextmanager
def dask_client(client=None, workers: int | None = None, scheduler: str | None = None,
                dashboard_address: str | None = ":8787") -> Iterator[Any]:
    """The client to run on: the one given, one connected to ``scheduler``, or a LocalCluster."""
    import dask
    from distributed import Client, LocalCluster

    if client is not None:
        yield client
        return
    if scheduler is not None:
        with Client(scheduler) as c:
            yield c
        return
    with dask.config.set(QUIET_MONITORS), \
            LocalCluster(n_workers=workers or 1, threads_per_worker=1, processes=True,
                         dashboard_address=dashboard_address) as cluster, Client(cluster) as c:
        yield c


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _stop(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


@contextmanager
def cluster_on_localhost(n_workers: int, directory: str | Path,
                         env: dict[str, str] | None = None) -> Iterator[tuple[str, list[subprocess.Popen]]]:
    """A real cluster of separate processes on 127.0.0.1: ``dask scheduler`` and ``n_workers``
    single-thread ``dask worker`` processes of this environment, each in its own session
    (local directories under ``directory``), as a user starts them by hand; yields the
    scheduler's address and the worker processes once all are connected, and stops them
    all on exit. For the tests and the benchmark of the ``scheduler=`` path.
    """
    from distributed import Client

    dask_cmd = str(Path(sys.executable).with_name("dask"))
    address = f"tcp://127.0.0.1:{_free_port()}"

    def start(args: list[str]) -> subprocess.Popen:
        return subprocess.Popen([dask_cmd, *args], cwd=directory, env=env, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL, start_new_session=True)

    procs = [start(["scheduler", "--host", "127.0.0.1", "--port", address.rsplit(":", 1)[1], "--no-dashboard"])]
    try:
        procs += [start(["worker", address, "--nthreads", "1", "--no-dashboard", "--host", "127.0.0.1",
                         "--local-directory", str(Path(directory) / f"worker{i}")]) for i in range(n_workers)]
        with Client(address, timeout=60) as c:
            c.wait_for_workers(n_workers, timeout=60)
        yield address, procs[1:]
    finally:
        for p in reversed(procs):
            _stop(p)


def dashboard_link(client) -> str | None:
    """The dashboard's address, if the scheduler serves one."""
    if "dashboard" not in client.scheduler_info().get("services", {}):
        return None
    return client.dashboard_link


def run_points(scenario: str | Scenario, points: list[dict[str, Any]], *, client=None,
               workers: int | None = None, scheduler: str | None = None, batch_size: int | None = None,
               step: float | None = None, feedback: str = "sensor", coupling: str = "jacobi",
               plant_path=None, controller_path=None, retries: int = 2, master: str = "native",
               dashboard_address: str | None = ":8787",
               on_start: Callable[[Any], None] | None = None,
               on_rows: Callable[[list[dict]], None] | None = None) -> list[dict[str, Any]]:
    """Run ``scenario`` once per point; return the rows in point order (see the module doc).

    ``on_start(client)`` is called once the cluster is up; ``on_rows(rows)`` with each
    finished batch (progress bars, the dashboard link). ``dashboard_address``: of a
    LocalCluster (None: no dashboard).
    """
    from distributed import as_completed

    scn = get(scenario) if isinstance(scenario, str) else scenario
    if (workers is not None and workers < 1) or (batch_size is not None and batch_size < 1):
        raise ValueError("workers and batch_size must be at least 1")
    points = typed_points(points, scn, plant_path, controller_path)
    plant = FmuFile.read(plant_path or paths.plant_fmu())
    controller = FmuFile.read(controller_path or paths.controller_fmu())
    from pneumatic_fmu.masters.registry import available_master

    settings = RunSettings(scn, step, feedback, coupling, master=available_master(master))
    indexed = list(enumerate(points))
    with dask_client(client, workers, scheduler, dashboard_address) as c:
        if scheduler is not None:
            settings = replace(settings, code_version=package_version())
        if on_start is not None:
            on_start(c)
        n_workers = len(c.scheduler_info().get("workers", {})) or (workers or 1)
        size = batch_size or default_batch_size(len(points), n_workers, settings.master)
        plant_f, ctrl_f = c.scatter([plant, controller], broadcast=True, hash=False)
        futures = [c.submit(run_batch, plant_f, ctrl_f, settings, indexed[i:i + size], pure=False, retries=retries)
                   for i in range(0, len(indexed), size)]
        rows: list[dict[str, Any]] = []
        for fut in as_completed(futures):
            batch_rows = fut.result()
            rows.extend(batch_rows)
            if on_rows is not None:
                on_rows(batch_rows)
    rows.sort(key=lambda r: r["run"])
    return rows
