"""The benchmark's libcosim configurations (scripts/bench/coupled.py, docs/performance.md
section 3): libcosim without worker threads must really have none, and must give the same
co-simulation as libcosim with its default worker pool. Each configuration is the
benchmark's own child run (``coupled.py --libcosim-only``), in a process of its own."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
BENCH = REPO / "scripts" / "bench" / "coupled.py"

pytestmark = pytest.mark.skipif(not hasattr(os, "sched_setaffinity"), reason="needs sched_setaffinity (Linux)")


def _bench(*args: str, env: dict | None = None) -> str:
    proc = subprocess.run([sys.executable, str(BENCH), *args], capture_output=True, text=True, env=env, cwd=REPO)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc.stdout.strip().splitlines()[-1]


def _libcosim(pin: bool, preload: bool = False) -> dict:
    """One libcosim child: its worker threads and EXP12's final piston.x."""
    env = dict(os.environ, LD_PRELOAD=_bench("--affinity-shim")) if preload else None
    return json.loads(_bench("--libcosim-only", "--repeats", "1", *(["--pin"] if pin else []), env=env))


@pytest.fixture(scope="module")
def default_run(fmus) -> dict:
    return _libcosim(pin=False)


def test_preloaded_affinity_shim_leaves_libcosim_without_worker_threads(default_run):
    inline = _libcosim(pin=True, preload=True)
    assert inline["workers"] == 0
    # Without the shim libcosim sizes its pool from the CPUs online, pinned or not.
    pinned = _libcosim(pin=True)
    assert pinned["workers"] == default_run["workers"] == max(os.cpu_count() - 1, 0)


def test_thread_configuration_does_not_change_the_result(default_run):
    x_default = default_run["x"]
    assert 0.129 < x_default < 0.131  # EXP12 ends near its 130 mm target
    assert _libcosim(pin=True, preload=True)["x"] == x_default
    assert _libcosim(pin=True)["x"] == x_default
