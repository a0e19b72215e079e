"""Scenario data integrity and the metric definitions on synthetic signals (no FMU runs)."""

from __future__ import annotations

import numpy as np
import pytest

from pneumatic_fmu.core import metrics
from pneumatic_fmu.core.fmu_model import FmuInfo
from pneumatic_fmu.core.results import Result
from pneumatic_fmu.studies.reproduction import checks


def test_all_thesis_cases_present(all_scenarios):
    """Every case of the thesis, and EXP24T: EXP24's brake with section 5.6's best gains, the
    comparison section 5.7 judges EXP24's accuracy against (not a thesis experiment)."""
    expected = {f"EXP{i}" for i in range(1, 25)} | {f"SIM{i}" for i in range(1, 20)} | {"EXP24T"}
    assert set(all_scenarios) == expected


def test_scenario_names_exist_in_fmus(fmus, all_scenarios):
    plant, ctrl = (FmuInfo.load(p) for p in fmus)
    for cid, s in all_scenarios.items():
        for name in s.plant:
            assert plant.has(name), f"{cid}: plant has no {name}"
            assert plant.var(name).causality == "parameter", f"{cid}: {name} not a parameter"
        for name in s.controller:
            assert ctrl.has(name), f"{cid}: controller has no {name}"
        for ev in (s.schedule or {}).get("at_time", []) + (s.schedule or {}).get("at_position", []):
            for name in ev["set"]:
                assert plant.var(name).causality == "input"


def test_expectation_keys_known(all_scenarios):
    dummy = metrics.Metrics("X", 100.0, 0.5, 0.0, 0.0, 0.0, 0.1, 0.1, 0, "settled", 0.4, 1.0, 0.3, 0, 1.0)
    t = np.linspace(0, 1, 11)
    res = Result("X", {"time": t, "piston.x": t * 0, "piston.v": t * 0, "target.x": t * 0})
    for cid, s in all_scenarios.items():
        for c in checks.check(s, res, dummy, lambda o: (res, dummy)):
            assert "unknown expectation key" not in c.detail, f"{cid}: {c.detail}"


def test_brake_values_recorded(all_scenarios):
    f = [all_scenarios[c].plant["brake.F_C"] for c in ("EXP22", "EXP23", "EXP24")]
    assert f[0] < f[1] < f[2] and f[2] == pytest.approx(300.0)
    assert all_scenarios["EXP24"].controller["tau_c"] == pytest.approx(1e-3)
    assert all_scenarios["EXP24"].controller["Kp"] == pytest.approx(3e-9)


def test_the_braked_cases_differ_in_the_brake_force_alone(all_scenarios):
    """One brake material for EXP22, EXP23, EXP24 and its companion EXP24T (docs/brake.md):
    their plant values differ in brake.F_C only; EXP24T is EXP24 with section 5.6's gains."""
    braked = {c: all_scenarios[c] for c in ("EXP22", "EXP23", "EXP24", "EXP24T")}
    material = [{k: v for k, v in s.plant.items() if k != "brake.F_C"} for s in braked.values()]
    assert all(m == material[0] for m in material), material
    assert all(k.startswith("brake.") for k in material[0])
    e24, e24t = braked["EXP24"], braked["EXP24T"]
    assert e24t.plant == e24.plant and (e24t.start, e24t.target, e24t.duration) == (e24.start, e24.target, e24.duration)
    assert e24t.controller["tau_c"] == pytest.approx(0.032) and e24t.controller["Kp"] == pytest.approx(92e-9)
    assert {k: v for k, v in e24t.controller.items() if k not in ("tau_c", "Kp")} == \
        {k: v for k, v in e24.controller.items() if k not in ("tau_c", "Kp")}


def _res(t, x, target=0.13):
    v = np.gradient(x, t)
    return Result("T", {"time": t, "piston.x": x, "piston.v": v, "target.x": np.full_like(t, target)})


def test_metrics_on_a_damped_step():
    t = np.arange(0, 3.0, 1e-3)
    # 100 mm step, under-damped second-order response settling into the band
    x = 0.13 - 0.1 * np.exp(-4 * t) * (np.cos(8 * t) + 0.5 * np.sin(8 * t))
    m = metrics.compute(_res(t, x), target=0.13, start=0.03)
    assert m.classification == "settled"
    assert m.overshoot_mm == pytest.approx((np.max(x) - 0.13) * 1e3)
    assert m.overshoot_pct == pytest.approx(m.overshoot_mm / 100.0 * 100.0)
    assert m.settle_time_s is not None and 0.3 < m.settle_time_s < 1.5
    inside = np.abs(x - 0.13) <= 1e-3
    i = np.searchsorted(t, m.settle_time_s)
    assert inside[i:].all() and not inside[i - 1]
    assert abs(m.final_error_mm) < 0.01


def test_metrics_limit_cycle_and_unstable():
    t = np.arange(0, 3.0, 1e-3)
    lc = metrics.compute(_res(t, 0.13 + 2e-3 * np.sin(2 * np.pi * 4 * t)), 0.13, 0.03)
    assert lc.classification == "limit_cycle" and lc.window_pp_mm == pytest.approx(4.0, abs=0.05)
    un = metrics.compute(_res(t, 0.13 + 15e-3 * np.sin(2 * np.pi * 3 * t)), 0.13, 0.03)
    assert un.classification == "unstable"
    creep = metrics.compute(_res(t, 0.03 + 0.03 * t), 0.13, 0.03)
    assert creep.classification == "moving" and creep.settle_time_s is None


def test_overshoot_direction_for_downward_moves():
    t = np.arange(0, 2.0, 1e-3)
    x = 0.05 + 0.1 * np.exp(-5 * t) * np.cos(6 * t)  # from 150 mm to 50 mm, dips below 50
    m = metrics.compute(_res(t, x, 0.05), target=0.05, start=0.15)
    assert m.step_mm == pytest.approx(-100)
    assert m.overshoot_mm == pytest.approx(-(np.min(x) - 0.05) * 1e3, rel=1e-6)
