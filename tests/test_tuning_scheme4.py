"""scripts/tune --scheme 4: scheme 4's model identified from open-loop tests through the
six coupling variables, against the true parameters of the project's plant (17, 47 kg,
80 kg with 3x orifices, 4.8 bar gauge) and of the ISO 6358 plant of tests/tuning_plants,
and the identified model in closed loop on P1-P6 of docs/precision.md (within +-0.1 mm
by the open-loop arrival + 0.15 s, no valve switch in the last 1 s, inPosition at the
end; native master, Jacobi, 1 ms). Where a plant misses a target the test is a strict
xfail that gives the measured number.
"""

from __future__ import annotations

import math
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

from pneumatic_fmu.tuning import chamber_fit, identifiability, tune4
from pneumatic_fmu.studies import scheme4_plants as tables4
from pneumatic_fmu.studies.scheme4_plants import arrival
from pneumatic_fmu.tuning.tune import Options

PLANTS = Path(__file__).parent / "tuning_plants"
pytestmark = pytest.mark.slow

# the project plant's defaults (its modelDescription), which these variants change
TRUE_PROJECT = {tune4.M: 37.0, tune4.AREA: 2.9e-3, tune4.L: 0.3, tune4.V_DEAD1: 15e-6, tune4.V_DEAD2: 15e-6,
                tune4.A_SUPPLY: 3.1e-6, tune4.A_EXHAUST: 4.6e-6, tune4.B: 0.3, tune4.N: 1.27,
                tune4.P_EXHAUST: 1.0e5, tune4.P_SUPPLY: 6.5e5, tune4.K_SUPPLY: 0.17e5, tune4.F_C: 22.0,
                tune4.C_FV: 75.0, tune4.C_FV_REVERSED: 375.0, tune4.C_FP: 30e-5, tune4.F_STATIC: 22.0,
                tune4.FIRST_DELAY: 0.030, tune4.SWITCH_DELAY: 0.010}
PROJECT = tables4.PROJECT  # name -> (plant parameters, the true values they change)
# relative tolerances of the identified values (the plant is scheme 4's model, integrated
# by the plant's adaptive solver and read every 1 ms)
REL = {tune4.M: 0.005, tune4.L: 1e-3, tune4.V_DEAD1: 0.01, tune4.V_DEAD2: 0.01, tune4.A_SUPPLY: 0.005,
       tune4.A_EXHAUST: 0.005, tune4.N: 0.005, tune4.P_EXHAUST: 0.002, tune4.P_SUPPLY: 0.001,
       tune4.K_SUPPLY: 0.01, tune4.F_C: 0.01, tune4.C_FV: 0.01, tune4.C_FV_REVERSED: 0.01, tune4.C_FP: 0.02,
       tune4.FIRST_DELAY: 0.01, tune4.SWITCH_DELAY: 0.01, tune4.B: 0.02, tune4.F_STATIC: 0.05}

# the ISO 6358 plant: at the tests' defaults (25 kg, 2e-3 m^2) and as issue 25 tried it
ISO = {"ISO 25 kg": {}, "ISO 37 kg, 8 ms": tables4.ISO_PLANT}
def _iso_defaults() -> dict[str, float]:
    """The ISO plant's own defaults, from its source."""
    sys.path.insert(0, str(PLANTS))
    try:
        from iso6358_actuator import PARAMETERS
    finally:
        sys.path.remove(str(PLANTS))
    return {k: v for k, (v, _) in PARAMETERS.items()}


ISO_DEFAULTS = _iso_defaults()

STEPS = tables4.precision_steps()
# closed-loop misses measured with the identified model (plant, step) -> what was measured
# (scheme4_plants tuned / iso: python -m pneumatic_fmu.studies.scheme4_plants ...; limit = open-loop arrival + 0.15 s)
MISSES: dict[tuple[str, str], str] = {
    # scheme 4 with the plant's own parameters misses these too (P4 chatters, P6 never settles)
    ("80 kg, 3x orifices", "P1"): "within +-0.1 mm at 0.865 s, limit 0.420 s (the plant's own model: 0.857 s)",
    ("80 kg, 3x orifices", "P4"): "within +-0.1 mm at 0.826 s, limit 0.588 s (the plant's own model: 54 switches)",
    ("80 kg, 3x orifices", "P5"): "within +-0.1 mm at 0.529 s, limit 0.394 s (the plant's own model: 0.529 s)",
    ("80 kg, 3x orifices", "P6"): "within +-0.1 mm at 1.765 s, limit 0.440 s (the plant's own model: never)",
    ("ISO 25 kg", "P6"): "within +-0.1 mm at 0.526 s, limit 0.457 s",
    ("ISO 37 kg, 8 ms", "P6"): "within +-0.1 mm at 0.649 s, limit 0.570 s",
}


@pytest.fixture(scope="module")
def iso_fmu(tmp_path_factory) -> Path:
    from pythonfmu.builder import FmuBuilder

    dest = tmp_path_factory.mktemp("iso6358")
    return Path(FmuBuilder.build_FMU(PLANTS / "iso6358_actuator.py", dest=dest,
                                     project_files=[PLANTS / "coupling_plant.py"]))


@pytest.fixture(scope="module")
def tuned(fmus, iso_fmu):
    cache = {}

    def get(name: str):
        if name not in cache:
            if name in PROJECT:
                cache[name] = tune4.tune4(fmus[0], fmus[1], Options(params=dict(PROJECT[name][0])))
            else:
                params = ISO[name]
                area = params.get("bore_area", ISO_DEFAULTS["bore_area"])
                cache[name] = tune4.tune4(iso_fmu, fmus[1], Options(params=dict(params), area=area))
        return cache[name]

    return get


# ============================================================== identified against true values
@pytest.mark.parametrize("name", list(PROJECT))
def test_project_plant_model_is_identified(tuned, name):
    r = tuned(name)
    true = {**TRUE_PROJECT, **PROJECT[name][1]}
    assert r.fit.area_from == "prior" and r.fit.values[tune4.AREA] == TRUE_PROJECT[tune4.AREA]
    assert r.fit.values[tune4.T] == 293.0
    off = {k: (r.fit.values[k], true[k]) for k, rel in REL.items()
           if not math.isclose(r.fit.values[k], true[k], rel_tol=rel)}
    assert not off, off
    # the break-away the vent tests see is the plant's F_static = F_C (within 10 %); the
    # model's F_static is never below its F_C
    assert all(abs(b - 22.0) < 2.2 for b in r.fit.breakaway), r.fit.breakaway
    assert r.fit.values[tune4.F_STATIC] >= r.fit.values[tune4.F_C]
    assert r.fit.chamber.rms_step_kpa < 0.1
    assert not r.fit.chamber.fixed  # every chamber figure from the records


def _iso_true(name: str) -> dict[str, float]:
    p = {**ISO_DEFAULTS, **ISO[name]}
    # ISO 6358 choked flow C p rho_ANR sqrt(T_ANR / T) = Sanville's A K p / sqrt(T)
    rho, t_anr = 1.185, 293.15
    return {tune4.M: p["mass"], tune4.L: p["travel"], tune4.P_SUPPLY: p["supply_pressure"], tune4.K_SUPPLY: 0.0,
            tune4.P_EXHAUST: p["atmosphere"], tune4.N: p["polytropic_index"],
            tune4.FIRST_DELAY: p["valve_dead_time"], tune4.SWITCH_DELAY: p["valve_dead_time"],
            tune4.F_C: p["coulomb_force"], tune4.C_FV: p["viscous_coefficient"],
            tune4.C_FV_REVERSED: p["viscous_coefficient"], tune4.F_STATIC: p["breakaway_force"],
            tune4.A_EXHAUST: p["C_exhaust"] * rho * math.sqrt(t_anr) / chamber_fit.chamber_model.FLOW_CONSTANT}


ISO_REL = {tune4.M: 0.01, tune4.L: 0.005, tune4.P_SUPPLY: 0.001, tune4.P_EXHAUST: 0.01, tune4.N: 0.03,
           tune4.FIRST_DELAY: 0.05, tune4.SWITCH_DELAY: 0.05, tune4.F_C: 0.05,
           tune4.C_FV: 0.1, tune4.C_FV_REVERSED: 0.1, tune4.A_EXHAUST: 0.05, tune4.F_STATIC: 0.05}


@pytest.mark.parametrize("name", list(ISO))
def test_iso_plant_model_is_identified_where_it_has_the_same_figure(tuned, name):
    """The ISO plant's figures that scheme 4's model has too. Not compared: its supply
    path's conductance and its dead volumes (its flow law has the subsonic index 0.6, not
    Sanville's 0.5, and the fit of the filling curves absorbs the difference in those)."""
    r = tuned(name)
    true = _iso_true(name)
    assert r.fit.area_from == "--area"
    assert r.fit.values[tune4.K_SUPPLY] < 1e-3 * true[tune4.P_SUPPLY]  # its supply does not fall
    off = {k: (r.fit.values[k], true[k]) for k, rel in ISO_REL.items()
           if k != tune4.K_SUPPLY and not math.isclose(r.fit.values[k], true[k], rel_tol=rel)}
    assert not off, off


# ============================================================== the identified model in closed loop
def _limit(plant: Path, params: dict, start: float, target: float) -> float:
    return arrival(plant, params, start, target) + tune4.SETTLE_MARGIN


@pytest.fixture(scope="module")
def limits(fmus, iso_fmu):
    cache = {}

    def get(name: str, cid: str) -> float:
        if (name, cid) not in cache:
            a, b = STEPS[cid]
            if name in PROJECT:
                cache[name, cid] = _limit(fmus[0], {**PROJECT[name][0], "initial.x": a}, a, b)
            else:
                cache[name, cid] = _limit(iso_fmu, {**ISO[name], "start_position": a}, a, b)
        return cache[name, cid]

    return get


def _cases():
    for name in [*PROJECT, *ISO]:
        for cid in STEPS:
            miss = MISSES.get((name, cid))
            marks = [pytest.mark.xfail(strict=True, reason=miss)] if miss else []
            yield pytest.param(name, cid, marks=marks, id=f"{name}-{cid}")


@pytest.mark.parametrize("name,cid", list(_cases()))
def test_identified_model_meets_the_precision_targets(tuned, limits, fmus, iso_fmu, name, cid):
    r = tuned(name)
    a, b = STEPS[cid]
    if name in PROJECT:
        plant, params = fmus[0], dict(PROJECT[name][0])
    else:
        plant, params = iso_fmu, {**ISO[name], "start_position": a}
    c = tune4.closed_loop_check(cid, plant, fmus[1], params, r.fit.values, a, b, 3.0, 1e-3, limits(name, cid))
    assert c.meets, f"{name}, {cid}: " + "; ".join(c.misses)


# ============================================================== the tool
def test_command_line_writes_scheme_4_toml(fmus, tmp_path, capsys):
    from pneumatic_fmu.tuning.cli import main

    out = tmp_path / "s4.toml"
    rc = main([str(fmus[0]), "--scheme", "4", "--param", "load.m=47", "--mass", "47", "--out", str(out),
               "--controller", str(fmus[1]), "--no-progress"])
    text = capsys.readouterr().out
    assert rc == 0, text
    d = tomllib.loads(out.read_text())
    assert d["scheme"] == 4
    assert set(tune4.PARAMETERS) <= set(d)
    assert d["plant"]["area_from"] == "--mass"
    assert d[tune4.M] == 47.0  # given
    assert d[tune4.AREA] == pytest.approx(2.9e-3, rel=0.005)  # from the measured A/m
    assert d["verification"]["identified"]["meets"] is True
    assert "identified: within +-0.1 mm" in text


def test_report_is_refused_with_scheme_4(fmus, tmp_path):
    from pneumatic_fmu.tuning.cli import main

    with pytest.raises(SystemExit) as e:
        main([str(fmus[0]), "--scheme", "4", "--report", str(tmp_path), "--controller", str(fmus[1])])
    assert e.value.code == 2


# ============================================================== pieces
def test_effect_times_follow_the_first_and_switch_delays():
    cmds = [(0.1, (False, True)), (0.2, (True, False)), (0.3, (False, False)), (0.5, (True, False))]
    (t1, s1), (t2, s2) = chamber_fit.effect_times(cmds, 0.03, 0.01)
    # valve 2 from the closed mode after the first delay, every later change after the switch delay
    assert t2.tolist() == pytest.approx([0.13, 0.21]) and s2.tolist() == [True, False]
    assert t1.tolist() == pytest.approx([0.21, 0.31, 0.53]) and s1.tolist() == [True, False, True]


def test_resolve_fixes_an_undetermined_direction_from_its_prior():
    """y = (a + b) x: only a + b is determined; resolve fixes b from its prior and fits a."""
    x = np.linspace(0.0, 1.0, 50)
    y = 3.0 * x

    def solve(fixed):
        names = [n for n in ("a", "b") if n not in fixed]
        if "b" in fixed:
            a = float(np.dot(x, y - fixed["b"] * x) / np.dot(x, x))
            return np.array([a]), x[:, None], (a + fixed["b"]) * x - y, {"a": a, **fixed}
        return np.array([1.5, 1.5]), np.column_stack([x, x]), 0 * x, {"a": 1.5, "b": 1.5}

    values, ident = identifiability.resolve(solve, ["a", "b"], [("b", 0.5)])
    assert values == pytest.approx({"a": 2.5, "b": 0.5})
    assert ident.fixed == {"b": 0.5} and ident.warnings
