"""Thesis reproduction: every case's expectations, asserted from the scenario data.

The bounds live in scenarios/*.toml ``[expect]`` (what each thesis case must show, with the
thesis's own statement beside it); they are asserted as written. A failure here means the model misses the thesis and is reported, not tuned.
"""

from __future__ import annotations

import subprocess
import time

import numpy as np
import pytest

from pneumatic_fmu.core import metrics, scenarios
from pneumatic_fmu.core.paths import REPO
from pneumatic_fmu.studies.reproduction import checks

ALL = scenarios.load_all()
CLOSED = [c for c, s in ALL.items() if s.kind == "closed_loop"]
OPEN = [c for c, s in ALL.items() if s.kind == "open_loop"]
CHECKED_CLOSED = [f"EXP{i}" for i in range(8, 25)] + ["EXP24T"] + [f"SIM{i}" for i in range(13, 20)]

# Cases where the model misses the thesis. They stay asserted (strict xfail: they fail CI
# the day they start passing, so the list cannot go stale) and docs/reproduction.md shows
# them as misses with the numbers.
KNOWN_MISSES = {
    "SIM18": "model is unstable (about 27 mm p-p) where section 4.4 reports a less damped but "
             "settling response; in the calibration study (docs/calibration.md) none of the 499 "
             "sets that make it settle keeps EXP9's 4 mm or EXP10's 7 mm limit cycle",
    "EXP24": "model keeps a 33 mm stick-slip cycle where section 5.7 reports a stable, stationary "
             "end near the target; in the brake study (docs/brake.md) no set of any candidate "
             "structure ends EXP24 both without a sustained cycle and at rest",
}


def _case_params(ids):
    return [pytest.param(c, marks=pytest.mark.xfail(strict=True, reason=KNOWN_MISSES[c]))
            if c in KNOWN_MISSES else c for c in ids]


def _assert_expectations(cid, run_case, all_scenarios):
    scn = all_scenarios[cid]
    res, m = run_case(cid)
    results = checks.check(scn, res, m, lambda other: run_case(other))
    assert results, f"{cid} has no asserted expectations"
    failed = [str(c) for c in results if not c.ok]
    assert not failed, f"{metrics.fmt(m)}\n" + "\n".join(failed)


def test_design_rows_covered():
    assert set(CHECKED_CLOSED) <= set(CLOSED)
    assert {f"EXP{i}" for i in range(1, 8)} | {f"SIM{i}" for i in range(1, 13)} == set(OPEN)
    for cid in CHECKED_CLOSED + OPEN:
        asserted = [k for k in ALL[cid].expect if not k.startswith(checks.INFO_PREFIX)]
        if cid != "EXP4":  # EXP4 only serves as a reference for EXP3's mass trend
            assert asserted, f"{cid}: no asserted expectation"


@pytest.mark.parametrize("cid", _case_params(CHECKED_CLOSED))
def test_closed_loop_case(cid, run_case, all_scenarios):
    _assert_expectations(cid, run_case, all_scenarios)


@pytest.mark.parametrize("cid", _case_params([c for c in OPEN if c != "EXP4"]))
def test_open_loop_case(cid, run_case, all_scenarios):
    _assert_expectations(cid, run_case, all_scenarios)


@pytest.mark.parametrize("master", ["libcosim", "ecos"])
def test_masters_give_the_same_exp12_trajectory(run_case, master):
    """fmpy, libcosim and ecos run the same coupling: EXP12 positions agree within 0.1 mm."""
    r_f, _ = run_case("EXP12", master="fmpy")
    r_m, _ = run_case("EXP12", master=master)
    assert r_f.meta["step"] == r_m.meta["step"]
    assert r_m.t[-1] == pytest.approx(r_f.t[-1])
    idx = np.searchsorted(r_f.t, r_m.t - 1e-12)  # libcosim's record starts at t = h
    assert np.allclose(r_f.t[idx], r_m.t, atol=1e-12)
    dev = float(np.max(np.abs(r_f.x[idx] - r_m.x)))
    print(f"EXP12 piston.x, fmpy vs {master}: max difference {dev:.3g} m")
    assert dev <= 0.1e-3, f"fmpy and {master} differ by {dev * 1e3:.4f} mm"


@pytest.mark.slow
def test_exp12_communication_step_independence(run_case):
    finals = {h: float(run_case("EXP12", step=h)[0].x[-1]) for h in (1e-3, 5e-4, 2.5e-4)}
    spread = max(finals.values()) - min(finals.values())
    assert spread <= 0.2e-3, {h: f"{x * 1e3:.3f} mm" for h, x in finals.items()}


def test_scripts_run_exp12(fmus):
    out = REPO / "out"
    t0 = time.time() - 1.0
    proc = subprocess.run(["bash", str(REPO / "scripts" / "run"), "EXP12"],
                          cwd=REPO, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    csv, png = out / "EXP12.csv", out / "EXP12.png"
    assert csv.is_file() and csv.stat().st_mtime >= t0
    assert png.is_file() and png.stat().st_mtime >= t0 and png.stat().st_size > 10_000
    header = csv.read_text().splitlines()[0].split(",")
    for col in ("time", "piston.x", "piston.v", "chamber1.p", "chamber2.p", "piston.F_friction",
                "valve1.toExhaust", "valve2.toExhaust", "controller.mode", "controller.command"):
        assert col in header, col
    assert "settle" in proc.stdout and "overshoot" in proc.stdout and "final error" in proc.stdout


def test_scripts_run_rejects_unknown_param(fmus, tmp_path):
    proc = subprocess.run(["bash", str(REPO / "scripts" / "run"), "EXP12",
                           "--param", "no.such.parameter=1", "--no-plot", "--out", str(tmp_path)],
                          cwd=REPO, capture_output=True, text=True, timeout=600)
    assert proc.returncode != 0
    assert "no.such.parameter" in proc.stderr


def test_scripts_run_param_applies_to_the_right_fmu(fmus, tmp_path):
    """--param reaches the controller (tau_c) and the plant (load.m) and changes the result."""
    from pneumatic_fmu.masters import runner

    base = runner.run("EXP12")[1]
    changed = runner.run("EXP12", overrides={"tau_c": "0.016", "load.m": "47"})
    res, m = changed
    assert res.meta["controller_params"]["tau_c"] == pytest.approx(0.016)
    assert res.meta["plant_params"]["load.m"] == pytest.approx(47.0)
    assert m.overshoot_mm != pytest.approx(base.overshoot_mm)
