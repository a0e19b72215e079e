"""Our DualModeController against a third-party plant FMU (pythonfmu, built at test time)."""

from __future__ import annotations

from pathlib import Path

import pytest

from pneumatic_fmu.core import metrics
from pneumatic_fmu.core.scenarios import Scenario
from pneumatic_fmu.masters.registry import run_closed_loop

HERE = Path(__file__).parent


@pytest.fixture(scope="module")
def thirdparty_fmu(tmp_path_factory) -> Path:
    from pythonfmu.builder import FmuBuilder

    dest = tmp_path_factory.mktemp("thirdparty_fmu")
    fmu = FmuBuilder.build_FMU(HERE / "thirdparty_plant" / "thirdparty_plant.py", dest=dest)
    return Path(fmu)


def _scenario(**controller) -> Scenario:
    return Scenario(id="THIRDPARTY", kind="closed_loop", table="-", start=0.03, target=0.13,
                    duration=3.0, controller=controller)


def test_thirdparty_fmu_is_valid(thirdparty_fmu):
    from fmpy import read_model_description

    md = read_model_description(str(thirdparty_fmu))
    names = {v.name for v in md.modelVariables}
    assert {"valve1.toExhaust", "valve2.toExhaust", "piston.x", "piston.v",
            "chamber1.p", "chamber2.p"} <= names
    assert "sensor.x" not in names


def test_controller_drives_thirdparty_plant_to_target(fmus, thirdparty_fmu):
    res = run_closed_loop(_scenario(), plant_path=thirdparty_fmu, controller_path=fmus[1])
    # no sensor.* on this plant: the master falls back to the true states
    assert ("plant", "piston.x", "controller", "piston.x") in res.meta["connections"]
    m = metrics.compute(res, target=0.13, start=0.03)
    assert abs(m.final_error_mm) <= 1.0, metrics.fmt(m)
    assert m.settle_time_s is not None and m.settle_time_s < 2.0, metrics.fmt(m)
    assert m.classification == "settled", metrics.fmt(m)
    assert int(res.columns["controller.mode"][-1]) == 2


def test_controller_holds_on_arrival_with_thirdparty_plant(fmus, thirdparty_fmu):
    res = run_closed_loop(_scenario(holdOnArrival=True), plant_path=thirdparty_fmu,
                          controller_path=fmus[1])
    m = metrics.compute(res, target=0.13, start=0.03)
    assert abs(m.final_error_mm) <= 1.0, metrics.fmt(m)
    assert bool(res.columns["controller.inPosition"][-1])
    assert int(res.columns["controller.mode"][-1]) == 3
    assert int(res.columns["controller.command"][-1]) == 0
