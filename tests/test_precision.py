"""Scheme 4 on the real FMUs (fmpy, 1 ms): the targets of docs/precision.md, and the
thesis schemes left as they were.

Every step, nominal and in every robustness variant, ends with the valves still over the
last second, 0 -> 250 mm (P4) included (its vent balancer ends at 1.97-1.99 s: the larger
chamber's exhaust from the brake at 1.08 s sets that, so the margin is small).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

DATA = Path(__file__).resolve().parent / "data" / "thesis_valve_commands.json"
# Steps whose vent is balanced within the 3 s record: all of them.
QUIET_STEPS = ("P1", "P2", "P3", "P4", "P5", "P6")
# Valve switches per nominal move of scheme 4, at most.
MAX_SWITCHES_PER_MOVE = 200


@pytest.fixture(scope="module")
def precision(fmus):
    from pneumatic_fmu.studies import precision

    return precision


@pytest.fixture(scope="module")
def steps(precision):
    return precision.steps()


@pytest.fixture(scope="module")
def nominal(precision, steps):
    """(speed limit, scheme 3, scheme 4) of every step."""
    out = {}
    for cid, step in steps.items():
        _, p3 = precision.run(step, 3)
        _, p4 = precision.run(step, 4)
        out[cid] = (precision.speed_limit(step), p3, p4)
    return out


@pytest.mark.parametrize("cid", ["P1", "P2", "P3", "P4", "P5", "P6"])
def test_scheme4_settles_within_0p1_mm_by_the_speed_limit_plus_0p15_s(nominal, precision, cid):
    limit, _, p4 = nominal[cid]
    assert limit is not None
    assert p4.settle is not None, f"{cid}: never settled within +-0.1 mm"
    assert p4.settle <= limit + precision.SETTLE_MARGIN, f"{cid}: settled at {p4.settle:.3f} s, limit {limit:.3f} s"
    # and stays there: the final second within 0.1 mm
    assert p4.max_error_last <= precision.SETTLE_BAND, f"{cid}: {p4.max_error_last * 1e3:.3f} mm"


@pytest.mark.parametrize("cid", QUIET_STEPS)
def test_scheme4_valves_are_still_over_the_last_second(nominal, cid):
    _, p3, p4 = nominal[cid]
    assert p4.switches_last == 0, f"{cid}: {p4.switches_last} switches in the last 1 s"
    # few switches per move: the vent balancer swings the pressure difference across the
    # holding band (456-548 switches per move on P2, P4, P6 before it did, 104-154 now)
    assert p4.switches <= MAX_SWITCHES_PER_MOVE, f"{cid}: {p4.switches} switches"
    # scheme 3 keeps cycling (what the issue measured): a test that could fail the other way
    assert p3.switches_last > 50


@pytest.mark.parametrize("cid", ["P1", "P2", "P3", "P4", "P5", "P6"])
def test_scheme4_draws_at_most_half_the_air_of_scheme3(nominal, precision, cid):
    _, p3, p4 = nominal[cid]
    assert p4.air > 0.0 and p3.air > 0.0
    assert p4.air <= precision.AIR_RATIO * p3.air, f"{cid}: {p4.air * 1e3:.2f} g vs {p3.air * 1e3:.2f} g"


@pytest.mark.parametrize("cid", ["P1", "P2", "P3", "P4", "P5", "P6"])
def test_in_position_is_true_within_0p2_s_of_settling_for_both_schemes(nominal, precision, cid):
    _, p3, p4 = nominal[cid]
    for scheme, p in ((3, p3), (4, p4)):
        assert p.settle_band is not None
        assert p.in_position is not None, f"{cid} scheme {scheme}: inPosition false at the end"
        assert p.in_position <= p.settle_band + precision.IN_POSITION_LAG, (cid, scheme, p)


@pytest.mark.slow
@pytest.mark.parametrize("variant", ["17 kg", "47 kg", "brake 100 N", "brake 300 N", "supply 4.8 bar gauge"])
def test_scheme4_without_retuning(precision, steps, variant):
    plant = dict(precision.VARIANTS)[variant]
    for cid, step in steps.items():
        _, p = precision.run(step, 4, plant)
        assert abs(p.final_error) <= precision.ROBUST_ERROR, f"{variant}, {cid}: {p.final_error * 1e3:+.3f} mm"
        if cid in QUIET_STEPS:
            assert p.switches_last == 0, f"{variant}, {cid}: {p.switches_last} switches in the last 1 s"


def test_in_position_for_every_settled_thesis_case(fmus, all_scenarios):
    """inPosition within 0.2 s of settling in +-1 mm, including scheme 3 on EXP12 (whose
    mode-2 cycle keeps |v| near 10 mm/s: the old monitor only turned true at 8.75 s)."""
    from pneumatic_fmu.studies import precision
    from pneumatic_fmu.masters import runner

    checked = []
    for cid, s in all_scenarios.items():
        if s.kind != "closed_loop":
            continue
        res, m = runner.run(s, cache=True)
        if m.settle_time_s is None:
            continue
        ip = precision._entered(res.t, res.columns["controller.inPosition"].astype(bool))
        assert ip is not None and ip <= m.settle_time_s + 0.2, (cid, m.settle_time_s, ip)
        checked.append(cid)
    assert "EXP12" in checked and len(checked) >= 10


def test_scheme4_is_the_same_system_in_libcosim_and_at_half_the_step(precision, steps):
    """libcosim runs the same discrete system (its record starts one step later); at a
    0.5 ms communication step scheme 4 still meets the settle and stillness targets."""
    from pneumatic_fmu.masters import runner

    step = steps["P1"]
    ref, _ = runner.run(precision.with_scheme(step, 4), cache=True)
    lc, _ = runner.run(precision.with_scheme(step, 4), master="libcosim", cache=True)
    common = np.intersect1d(np.round(ref.t, 9), np.round(lc.t, 9))
    a = ref.x[np.isin(np.round(ref.t, 9), common)]
    b = lc.x[np.isin(np.round(lc.t, 9), common)]
    assert len(common) >= 2999 and np.max(np.abs(a - b)) < 1e-12
    limit = precision.speed_limit(step)
    half, _ = runner.run(precision.with_scheme(step, 4), step=0.5e-3, cache=True)
    p = precision.measure(half, step.target)
    assert p.settle is not None and p.settle <= limit + precision.SETTLE_MARGIN
    assert p.switches_last == 0 and p.max_error_last <= precision.SETTLE_BAND


def _command_changes(res) -> list[list[int]]:
    v1 = res.columns["controller.valve1.toExhaust"].astype(int)
    v2 = res.columns["controller.valve2.toExhaust"].astype(int)
    idx = np.nonzero((v1[1:] != v1[:-1]) | (v2[1:] != v2[:-1]))[0] + 1
    return [[int(i), int(v1[i]), int(v2[i])] for i in idx]


RECORDED = ("EXP8", "EXP9", "EXP11", "EXP12", "EXP14", "EXP24", "SIM13")


def test_thesis_schemes_keep_their_valve_commands_bitwise(fmus, all_scenarios):
    """Schemes 1-3 command the valves at exactly the same communication steps as before
    scheme 4 and the new monitor existed (recorded from the FMUs of that commit)."""
    from pneumatic_fmu.masters import runner

    recorded = json.loads(DATA.read_text())
    assert set(recorded["cases"]) == set(RECORDED)
    for cid in RECORDED:
        res, _ = runner.run(all_scenarios[cid], cache=True)
        assert _command_changes(res) == recorded["cases"][cid], cid


if __name__ == "__main__" and sys.argv[1:2] == ["--record"]:
    # python tests/test_precision.py --record PLANT.fmu CONTROLLER.fmu
    from pneumatic_fmu.masters import runner
    from pneumatic_fmu.core import scenarios

    plant, ctrl = sys.argv[2], sys.argv[3]
    out = {"note": "valve command changes [step, valve1.toExhaust, valve2.toExhaust] of the thesis "
                   "schemes, fmpy at 1 ms, recorded with tests/test_precision.py --record",
           "cases": {}}
    for cid in RECORDED:
        res, _ = runner.run(scenarios.get(cid), plant_path=plant, controller_path=ctrl)
        out["cases"][cid] = _command_changes(res)
    DATA.write_text(json.dumps(out, separators=(",", ":")) + "\n")
    print(f"wrote {DATA}")
