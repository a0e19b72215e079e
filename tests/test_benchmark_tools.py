"""The benchmark's libcosim configurations (scripts/bench/coupled.py, docs/performance.md
section 3): libcosim without worker threads must really have none, and must give the same
co-simulation as libcosim with its default worker pool."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "scripts" / "bench"))

import coupled  # noqa: E402

pytestmark = pytest.mark.skipif(not hasattr(os, "sched_setaffinity"), reason="needs sched_setaffinity (Linux)")


@pytest.fixture(scope="module")
def default_run(fmus):
    from cosim.fmu_model import FmuInfo
    from cosim.scenarios import get

    plant, ctrl = (FmuInfo.load(p) for p in fmus)
    _, _, x = coupled.libcosim_lean(get("EXP12"), plant, ctrl, observe=True)
    return x, coupled.libcosim_worker_threads()


def test_preloaded_affinity_shim_leaves_libcosim_without_worker_threads(default_run):
    env = dict(os.environ, LD_PRELOAD=str(coupled.affinity_shim()))
    inline = coupled.libcosim_child(env, repeats=1)
    assert inline["workers"] == 0
    # Without the shim libcosim sizes its pool from the CPUs online, pinned or not.
    pinned = coupled.libcosim_child(None, repeats=1)
    assert pinned["workers"] == default_run[1] == max(os.cpu_count() - 1, 0)


def test_thread_configuration_does_not_change_the_result(default_run):
    x_default = default_run[0]
    assert 0.129 < x_default < 0.131  # EXP12 ends near its 130 mm target
    env = dict(os.environ, LD_PRELOAD=str(coupled.affinity_shim()))
    assert coupled.libcosim_child(env, repeats=1)["x"] == x_default
    assert coupled.libcosim_child(None, repeats=1)["x"] == x_default
