"""scripts/sweep and its engine (pneumatic_fmu.studies.sweep.engine) on real Dask clusters against the real FMUs.

Small grids only: the 384-run benchmark and the maps are documented runs
(docs/performance.md, docs/stability-map.md, docs/robustness-map.md), not tests.
"""

from __future__ import annotations

import os
import signal
import subprocess
import time

import numpy as np
import pytest

from pneumatic_fmu.core.coupling import ClosedLoop, load_pair
from pneumatic_fmu.core.paths import REPO
from pneumatic_fmu.core.scenarios import get
from pneumatic_fmu.masters import runner
from pneumatic_fmu.masters.base import simulate
from pneumatic_fmu.masters.fmpy import FmpyMaster
from pneumatic_fmu.studies.sweep import engine
from pneumatic_fmu.studies.sweep.points import make_points, parse_grid, parse_sample
from pneumatic_fmu.studies.sweep.table import read_rows

EXP12_GAINS = {"tau_c": 0.032, "Kp": 92e-9}
GRID = [{"tau_c": t, "Kp": k} for t in (0.016, 0.032) for k in (46e-9, 92e-9)]


def _without_wall(rows):
    return [{k: v for k, v in r.items() if k != "wall_time_s"} for r in rows]


@pytest.fixture(scope="module")
def local_client(fmus):
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        yield client


# ---------------------------------------------------------------------- reset
def test_reset_gives_the_same_run_as_a_fresh_instance(fmus):
    """Every column of EXP12, bit for bit: fresh instances vs instances reset after another run."""
    scn = get("EXP12")
    plant, ctrl = load_pair(*fmus)
    with FmpyMaster() as fresh:
        expected = simulate(fresh, ClosedLoop.build(scn, plant, ctrl))
    with FmpyMaster() as reused:
        simulate(reused, ClosedLoop.build(scn, plant, ctrl, overrides={"tau_c": 0.008, "Kp": 23e-9, "load.m": 47}))
        instances = (reused.plant.fmu, reused.controller.fmu)
        again = simulate(reused, ClosedLoop.build(scn, plant, ctrl))
        assert (reused.plant.fmu, reused.controller.fmu) == instances  # fmi2Reset, not a new instance
    assert list(again.columns) == list(expected.columns)
    for name, col in expected.columns.items():
        assert col.dtype == again.columns[name].dtype, name
        assert np.array_equal(col, again.columns[name]), name


# ---------------------------------------------------------------------- points
def test_grid_and_sample_specs():
    axis = parse_grid("tau_c=0.004:0.064:5:log")
    assert axis.values[0] == 0.004 and axis.values[-1] == 0.064 and len(axis.values) == 5
    assert np.allclose(np.diff(np.log(axis.values)), np.log(2.0))
    assert parse_grid("initial.p1,initial.p2=5e5:6e5:3").names == ("initial.p1", "initial.p2")
    samples = [parse_sample("load.m=uniform(17,47)"), parse_sample("valve.switchDelay=lognormal(0.01,0.3)")]
    a = make_points([axis], samples, 50, seed=7)
    assert a == make_points([axis], samples, 50, seed=7)  # a seed gives the same points
    assert a != make_points([axis], samples, 50, seed=8)
    assert len(a) == 5 * 50
    masses = np.array([p["load.m"] for p in a[:50]])
    assert masses.min() >= 17 and masses.max() <= 47
    delays = np.array([p["valve.switchDelay"] for p in a])
    assert 0.008 < np.median(delays) < 0.012  # median of lognormal(median, sigma)
    for bad in ("tau_c=0.1:0.2", "tau_c=0:1:3:log"):
        with pytest.raises(ValueError):
            parse_grid(bad)
    for bad in ("load.m=gamma(1,2)", "load.m=uniform(47,17)", "load.m=normal(37,-1)"):
        with pytest.raises(ValueError):
            parse_sample(bad)
    with pytest.raises(ValueError, match="more than once"):
        make_points([parse_grid("Kp=1e-9:2e-9:2")], [parse_sample("Kp=uniform(1e-9,2e-9)")], 2, 0)


def test_values_take_their_variables_types(fmus):
    pts = engine.typed_points([{"scheme": 2.0, "holdOnArrival": "true", "load.m": "40"}], get("EXP12"))
    assert pts == [{"scheme": 2, "holdOnArrival": True, "load.m": 40.0}]
    assert type(pts[0]["scheme"]) is int
    with pytest.raises(KeyError, match="no.such"):
        engine.typed_points([{"no.such": 1.0}], get("EXP12"))


# ---------------------------------------------------------------------- runs
def test_exp12_point_of_a_sweep_equals_the_single_run(local_client):
    rows = engine.run_points("EXP12", GRID, client=local_client, batch_size=2)
    assert [r["run"] for r in rows] == list(range(len(GRID)))
    _, m = runner.run("EXP12")
    (row,) = [r for r in rows if (r["tau_c"], r["Kp"]) == (0.032, 92e-9)]
    assert row["error"] == ""
    for c in engine.METRIC_COLUMNS:
        assert row[c] == getattr(m, c), c
    assert len({r["final_error_mm"] for r in rows}) == len(rows)  # the gains reached the controller


def test_failing_run_is_a_row_and_the_sweep_goes_on(local_client):
    points = [dict(EXP12_GAINS), {**EXP12_GAINS, "load.m": -1.0}, dict(EXP12_GAINS), {**EXP12_GAINS, "Kp": -5e-9}]
    rows = engine.run_points("EXP12", points, client=local_client, batch_size=4)  # one worker, one batch
    assert len(rows) == 4
    assert "load.m" in rows[1]["error"] and "outside the allowed range" in rows[1]["error"]
    assert "Kp" in rows[3]["error"]
    for r in (rows[1], rows[3]):
        assert all(r[c] is None for c in engine.METRIC_COLUMNS)
    # the run after a failure starts on fresh instances and is the same as the first
    assert rows[0]["error"] == rows[2]["error"] == ""
    assert _without_wall([rows[0]])[0] | {"run": 0} == _without_wall([rows[2]])[0] | {"run": 0}


def test_native_and_fmpy_masters_give_the_same_rows(local_client):
    """The sweep's default master against --master fmpy, failed runs included: every row but
    the run's wall time, bit for bit (the metrics are computed from the same recorded columns)."""
    points = [*GRID, {**EXP12_GAINS, "scheme": 4}, {**EXP12_GAINS, "load.m": -1.0},
              {**EXP12_GAINS, "scheme": 2, "tau_c": 0.5}, {**EXP12_GAINS, "valve.switchDelay": 0.02}]
    native = engine.run_points("EXP12", points, client=local_client, batch_size=3)
    fmpy = engine.run_points("EXP12", points, client=local_client, batch_size=3, master="fmpy")
    assert _without_wall(native) == _without_wall(fmpy)
    assert sum(1 for r in native if r["error"]) == 1
    assert np.median([r["wall_time_s"] for r in native]) < np.median([r["wall_time_s"] for r in fmpy])


def _sweep_with_progress(where: list[str], out) -> str:
    proc = subprocess.run(["bash", str(REPO / "scripts" / "sweep"), "EXP12", "--grid", "tau_c=0.016:0.032:5",
                           "--grid", "Kp=46e-9:92e-9:4", *where, "--batch", "2", "--out", str(out)],
                          cwd=REPO, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc.stderr


def test_a_sweep_shows_its_progress_locally_and_through_a_scheduler(scheduler_and_two_workers, tmp_path):
    """tqdm's bar on stderr: runs done of the total, the rate and the time left, as batches finish."""
    address, _ = scheduler_and_two_workers
    for where in (["--workers", "2"], ["--scheduler", address]):
        states = _bar_states(_sweep_with_progress(where, tmp_path / "p.csv"))
        assert states[-1].startswith("100%") and "20/20" in states[-1], states
        assert any(f"{n}/20" in s for s in states for n in range(2, 20, 2)), states  # it moved in between
        assert all("run/s" in s and "<" in s for s in states[1:]), states  # rate and time left


def _bar_states(stderr: str) -> list[str]:
    """The states of a tqdm bar written to a pipe (each redrawn after a carriage return)."""
    return [s.strip() for s in stderr.replace("\r", "\n").splitlines() if "/20 [" in s]


def test_scripts_sweep_writes_one_row_per_point(fmus, tmp_path):
    out = tmp_path / "grid.parquet"
    proc = subprocess.run(
        ["bash", str(REPO / "scripts" / "sweep"), "EXP12", "--grid", "tau_c=0.016:0.032:3",
         "--grid", "Kp=46e-9:92e-9:2", "--param", "load.m=37", "--workers", "2", "--out", str(out),
         "--plot", "--no-progress"],
        cwd=REPO, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "Dask dashboard: http" in proc.stderr
    rows = read_rows(out.with_suffix(".csv"))
    assert len(rows) == 3 * 2
    header = out.with_suffix(".csv").read_text().splitlines()[0].split(",")
    assert header == engine.columns(["tau_c", "Kp", "load.m"])
    assert {(r["tau_c"], r["Kp"]) for r in rows} == {(t, k) for t in (0.016, 0.024, 0.032) for k in (46e-9, 92e-9)}
    import pyarrow.parquet as pq

    table = pq.read_table(out).to_pylist()
    assert _without_wall(table) == _without_wall(rows)
    _, m = runner.run("EXP12")
    (row,) = [r for r in rows if (r["tau_c"], r["Kp"]) == (0.032, 92e-9)]
    assert all(row[c] == getattr(m, c) for c in engine.METRIC_COLUMNS)
    assert out.with_suffix(".png").stat().st_size > 10_000
    proc = subprocess.run(["bash", str(REPO / "scripts" / "sweep"), "EXP12", "--grid", "no.such=1:2:2",
                           "--out", str(out)], cwd=REPO, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 2 and "no.such" in proc.stderr


# ---------------------------------------------------------------------- an existing scheduler
@pytest.fixture
def scheduler_and_two_workers(fmus, tmp_path):
    """`dask scheduler` and two single-thread `dask worker` processes on 127.0.0.1, stopped afterwards;
    the workers import pneumatic_fmu as this environment has it installed (no PYTHONPATH,
    not the checkout as working directory)."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    with engine.cluster_on_localhost(2, tmp_path, env) as (address, workers):
        yield address, workers


def test_scheduler_path_gives_the_local_rows_and_survives_a_worker_death(scheduler_and_two_workers, local_client):
    address, workers = scheduler_and_two_workers
    points = [{"tau_c": t, "Kp": k} for t in (0.008, 0.016, 0.032, 0.13) for k in (23e-9, 92e-9)]
    local = engine.run_points("EXP12", points, client=local_client, batch_size=2)
    remote = engine.run_points("EXP12", points, scheduler=address, batch_size=2)
    assert _without_wall(remote) == _without_wall(local)
    assert len({r["classification"] for r in local}) >= 2

    killed = []

    def kill_one_worker(rows):
        if not killed:
            os.killpg(workers[1].pid, signal.SIGKILL)
            killed.append(time.time())

    again = engine.run_points("EXP12", points, scheduler=address, batch_size=1, on_rows=kill_one_worker)
    assert killed and workers[1].wait(timeout=10) == -signal.SIGKILL
    assert _without_wall(again) == _without_wall(local)
