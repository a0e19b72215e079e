"""Shared fixtures: makes sure dist/*.fmu exist. The tests import ``pneumatic_fmu`` as
installed in the environment that runs them (.venv has the checkout's package installed
editable, scripts/ensure-venv.sh).

The FMUs are built with ``bash scripts/build-fmus.sh`` if they are missing (or older than
the Rust sources); set COSIM_PLANT_FMU / COSIM_CONTROLLER_FMU to test other files.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")

from pneumatic_fmu.core import paths  # noqa: E402  (after MPLBACKEND)


def pytest_configure(config):
    config.addinivalue_line("markers", "slow: runs many co-simulations (still part of CI)")


@pytest.fixture(scope="session")
def fmus() -> tuple[Path, Path]:
    """Paths of the plant and controller FMUs, built on first use if needed."""
    paths.ensure_fmus()
    plant, ctrl = paths.plant_fmu(), paths.controller_fmu()
    assert plant.is_file(), f"{plant} missing"
    assert ctrl.is_file(), f"{ctrl} missing"
    return plant, ctrl


@pytest.fixture(scope="session")
def all_scenarios():
    from pneumatic_fmu.core import scenarios

    return scenarios.load_all()


@pytest.fixture(scope="session")
def run_case(fmus, all_scenarios):
    """run_case(id, **kw) -> (Result, Metrics), cached for the session."""
    from pneumatic_fmu.masters import runner

    def run(cid: str, **kw):
        return runner.run(all_scenarios[cid], cache=True, **kw)

    return run
