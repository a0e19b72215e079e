"""scripts/tune: each identification step against a plant with a known answer, the design
rules against their closed forms, and the issue's targets on the verified steps of the
project's plant (defaults, 17 kg, 80 kg with 3x orifices, 4.8 bar gauge) and of a
third-party ISO 6358 / Stribeck plant at two masses.

Targets (verified step): overshoot <= 1 mm, within +-1 mm to the end of a 3 s run,
settled within 1.3 x the open-loop full-thrust arrival time + 0.1 s.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from pneumatic_fmu.tuning import design, experiments, identify, interface, verify
from pneumatic_fmu.tuning.plant import PlantModel
from pneumatic_fmu.tuning.tune import Options, tune

HERE = Path(__file__).parent
PLANTS = HERE / "tuning_plants"


def _build(tmp_path_factory, script: str) -> Path:
    from pythonfmu.builder import FmuBuilder

    dest = tmp_path_factory.mktemp(Path(script).stem)
    return Path(FmuBuilder.build_FMU(PLANTS / script, dest=dest, project_files=[PLANTS / "coupling_plant.py"]))


@pytest.fixture(scope="module")
def ideal_fmu(tmp_path_factory) -> Path:
    return _build(tmp_path_factory, "ideal_actuator.py")


@pytest.fixture(scope="module")
def iso_fmu(tmp_path_factory) -> Path:
    return _build(tmp_path_factory, "iso6358_actuator.py")


# ============================================================== identification, known answers
IDEAL = {"m": 60.0, "A": 1.5e-3, "ps": 5.0e5, "pe": 1.0e5, "friction": 200.0, "deadTime": 0.012}


def _strokes(model):
    """Both full strokes and three reversal strokes from different start positions."""
    plus, minus = experiments.full_stroke(model, +1), experiments.full_stroke(model, -1)
    first = experiments.reversal_stroke(model, None, 0.125, 0.0)
    k = (first.x_stop - first.record.x[first.i_reverse]) / first.record.v[first.i_reverse] ** 2
    rev = [first] + [experiments.reversal_stroke(model, x, 0.125, k) for x in (0.03, 0.06)]
    return plus, minus, rev


@pytest.fixture(scope="module")
def ideal_strokes(ideal_fmu):
    """Constant deceleration after the reversal (no pressure lag), a 12 ms dead time."""
    with PlantModel(ideal_fmu, {"lag": 0.0}) as model:
        return _strokes(model)


def test_ksw_of_a_constant_deceleration(ideal_strokes):
    _, _, rev = ideal_strokes
    starts = [s.x_start for s in rev]
    assert max(starts) - min(starts) > 0.04, starts  # several start positions, several speeds
    curve = identify.fit_switching_curve(rev, sample_period=5e-3, comm_step=1e-3)
    decel = (IDEAL["A"] * (IDEAL["ps"] - IDEAL["pe"]) + IDEAL["friction"]) / IDEAL["m"]
    assert curve.k_raw == pytest.approx(1.0 / (2.0 * decel), rel=5e-3)
    # the correction moves every point back by v (delay + sample + step): K rises
    assert curve.k_corrected > curve.k_raw * 1.1


def test_actuation_delay_is_the_dead_time(ideal_strokes):
    _, _, rev = ideal_strokes
    for s in rev:
        assert identify.actuation_delay(s) == pytest.approx(IDEAL["deadTime"], abs=5e-4)


CFP = 1.0e-4  # m^2: 40 N of pressure-dependent friction at the ideal plant's 4 bar


@pytest.fixture(scope="module")
def friction_strokes(ideal_fmu):
    """strokes(lag, frictionArea): the ideal plant's strokes, recorded once per setting."""
    cache = {}

    def get(lag: float, cfp: float):
        if (lag, cfp) not in cache:
            with PlantModel(ideal_fmu, {"lag": lag, "frictionArea": cfp}) as model:
                cache[lag, cfp] = _strokes(model)
        return cache[lag, cfp]

    return get


def _fit(strokes):
    plus, minus, rev = strokes
    return identify.fit_mechanics([plus, minus, *rev], minus.x_stop, plus.x_stop)


@pytest.mark.parametrize("cfp", [0.0, CFP])
def test_constant_dp_determines_only_the_sum_of_the_friction_terms(friction_strokes, cfp):
    """Without a pressure lag |p1 - p2| is p_s - p_e whenever the piston slides, so the
    Coulomb and the pressure-dependent column are proportional: the fit must say so, fix
    C_P from its prior, and report the sum, which the data determine."""
    mech = _fit(friction_strokes(0.0, cfp))
    dp = IDEAL["ps"] - IDEAL["pe"]
    assert mech.a_over_m == pytest.approx(IDEAL["A"] / IDEAL["m"], rel=2e-3)
    assert mech.sliding_dp == pytest.approx(dp, rel=1e-3)
    assert mech.friction_over_m == pytest.approx((IDEAL["friction"] + cfp * dp) / IDEAL["m"], rel=1e-2)
    ident = mech.identifiability
    assert ident.fixed == {identify.CFP_OVER_M: 0.0} and mech.cfp_over_m == 0.0
    assert len(ident.undetermined) == 1
    mixed = ident.undetermined[0].weights
    assert identify.CFP_OVER_M in mixed and all(n == identify.CFP_OVER_M or n.startswith("F_C/m") for n in mixed), mixed
    assert ident.condition == np.inf or ident.condition > 1e9
    assert ident.condition_kept < 1e4  # what is fitted after the prior is well posed
    assert len(mech.warnings) == 1 and "C_P/m = 0" in mech.warnings[0], mech.warnings


@pytest.mark.parametrize("cfp", [0.0, CFP])
def test_varying_dp_determines_both_friction_terms(friction_strokes, cfp):
    """With a first-order pressure lag |p1 - p2| varies while the piston slides: Coulomb
    and pressure-dependent friction are fitted separately, with no prior."""
    mech = _fit(friction_strokes(0.08, cfp))
    assert mech.identifiability.ok and mech.warnings == [] and mech.identifiability.fixed == {}
    assert mech.a_over_m == pytest.approx(IDEAL["A"] / IDEAL["m"], rel=5e-3)
    assert mech.coulomb_over_m == pytest.approx(IDEAL["friction"] / IDEAL["m"], rel=3e-2)
    assert mech.cfp_over_m == pytest.approx(cfp / IDEAL["m"], abs=0.05 * CFP / IDEAL["m"])


def test_a_regressor_set_no_prior_can_fix_is_refused():
    """Two columns proportional with no prior on either: an error naming both."""
    from pneumatic_fmu.tuning import identifiability

    rng = np.random.default_rng(1)
    a = rng.normal(size=200)
    X = np.column_stack([a, 2.0 * a, rng.normal(size=200)])
    y = X @ np.array([1.0, 1.0, 0.5])
    with pytest.raises(ValueError, match="p1.*p0|p0.*p1"):
        identifiability.analyse(X, y, ["p0", "p1", "p2"], priors=[("p2", 0.0)])
    fit = identifiability.analyse(X, y, ["p0", "p1", "p2"], priors=[("p2", 0.0), ("p1", 0.0)])
    assert fit.fixed == {"p1": 0.0} and fit.kept == [0, 2]
    # well posed: nothing reported, nothing fixed
    fit = identifiability.analyse(X[:, [0, 2]], y, ["p0", "p2"], priors=[("p2", 0.0)])
    assert fit.ok and fit.fixed == {} and fit.warnings == []


@pytest.mark.parametrize("lag", [0.08, 0.3])
def test_tau_s_of_a_first_order_lag(ideal_fmu, lag):
    with PlantModel(ideal_fmu, {"lag": lag}) as model:
        held = [experiments.held_test(model, -1), experiments.held_test(model, +1)]
    fit = identify.fit_pressure_lag(held)
    assert fit.tau_s == pytest.approx(lag, rel=1e-2)
    assert fit.dp_max == pytest.approx(IDEAL["ps"] - IDEAL["pe"], rel=2e-2)
    assert fit.dead_time == pytest.approx(IDEAL["deadTime"], abs=1e-3)
    assert fit.displacement < 1e-4  # held by the stop


# ============================================================== design rules
A_M, TAU_S, DP_M = 7.84e-5, 0.35, 5.3e5


def test_root_locus_of_the_three_schemes():
    assert not design.locus(1, A_M, TAU_S, DP_M).stable  # figure 4.9
    assert not design.locus(2, A_M, TAU_S, DP_M, tau_c=0.5 * TAU_S).stable  # figure 4.11
    assert design.locus(2, A_M, TAU_S, DP_M, tau_c=1.5 * TAU_S).stable  # figure 4.12
    ratio = 6e5
    tau_c = 2.0 / (A_M * ratio)  # eq 4.11
    loc3 = design.locus(3, A_M, TAU_S, DP_M, tau_c, tau_c / ratio)
    assert loc3.zero_damping() == pytest.approx(1 / math.sqrt(2), rel=1e-6)
    # dominant roots approach the zeros as K_E grows
    z = loc3.open_zeros[np.argmax(loc3.open_zeros.imag)]
    top = loc3.loci[-1][np.argmin(np.abs(loc3.loci[-1] - z))]
    assert abs(top - z) < 0.02 * abs(z)


def test_switch_point_lies_on_both_trajectories():
    k_l = 5e5
    sp = design.switch_point(0.25, 4e4, A_M, TAU_S, k_l)
    assert sp is not None and sp.dp < 0 < sp.v

    def rhs(c):
        return lambda t, y: [A_M * y[1], (k_l * c - y[1]) / TAU_S]

    # c = -1 from the initial state passes through the switch point
    hit = lambda t, y: y[0] - sp.v  # noqa: E731
    hit.terminal = True
    a = solve_ivp(rhs(-1), (0, 5), [0.25, 4e4], events=hit, rtol=1e-10, atol=1e-9)
    assert a.y_events[0][0][1] == pytest.approx(sp.dp, rel=1e-5)
    # c = +1 from the switch point reaches v = 0 exactly when dp = 0
    zero_dp = lambda t, y: y[1]  # noqa: E731
    zero_dp.terminal = True
    b = solve_ivp(rhs(+1), (0, 5), [sp.v, sp.dp], events=zero_dp, rtol=1e-10, atol=1e-9)
    assert abs(b.y_events[0][0][0]) < 1e-6 * sp.v + 1e-9


def test_proposal_follows_eq_4_11_and_is_stable_in_the_band():
    states = [(0.27, 4e4), (0.22, 3e4)]
    p = design.propose(A_M, TAU_S, DP_M, states)
    assert p.tau_c2 > TAU_S and p.locus2.stable
    assert p.tau_c3_eq411 == pytest.approx(2.0 / (A_M * p.ratio))
    assert p.k_p3 == pytest.approx(p.tau_c3 / p.ratio)
    assert p.locus3.critical_error >= design.ERROR_BAND
    assert p.tau_c3 >= p.tau_c3_eq411


# ============================================================== targets on the verified step
PROJECT = {
    "project defaults": {},
    "project 17 kg": {"load.m": 17},
    "project 80 kg, 3x orifices": {"load.m": 80, "valve.A_supply": 9.3e-6, "valve.A_exhaust": 13.8e-6},
    "project 4.8 bar gauge": {"source.p0": 5.8e5, "initial.p1": 5.8e5, "initial.p2": 5.8e5},
}
THIRD_PARTY = {"ISO 6358 plant 25 kg": {}, "ISO 6358 plant 100 kg": {"mass": 100.0}}


ALL = list(PROJECT) + list(THIRD_PARTY)


@pytest.fixture(scope="module")
def tuned(fmus, iso_fmu):
    """tuned(name) -> TuneResult, each plant tuned once for the module."""
    cache = {}

    def get(name: str):
        if name not in cache:
            plant = fmus[0] if name in PROJECT else iso_fmu
            params = PROJECT.get(name, THIRD_PARTY.get(name))
            cache[name] = tune(plant, fmus[1], Options(params=dict(params)))
        return cache[name]

    return get


def _independent_check(result, fmus):
    """Re-run the tuned gains through the co-simulation runner and measure the step with
    pneumatic_fmu.core.metrics, not with the tool's own assessment."""
    from pneumatic_fmu.core import metrics
    from pneumatic_fmu.masters import runner
    from pneumatic_fmu.core.scenarios import Scenario

    scn = Scenario(id="TUNED", kind="closed_loop", table="-", start=result.start, target=result.target,
                   duration=3.0, plant=dict(result.params), controller=dict(result.gains))
    res, m = runner.run(scn, plant_path=result.plant, controller_path=fmus[1])
    m = metrics.compute(res, target=result.target, start=float(res.x[0]))
    return res, m


@pytest.mark.parametrize("name", ALL)
def test_verified_step_meets_the_targets(tuned, fmus, name):
    r = tuned(name)
    res, m = _independent_check(r, fmus)
    assert res.t[-1] == pytest.approx(3.0)
    deadline = 1.3 * r.targets.arrival_time + 0.1
    assert m.overshoot_mm <= 1.0, (name, metrics_line(m))
    assert m.settle_time_s is not None, (name, metrics_line(m))  # in +-1 mm to the end
    assert m.settle_time_s <= deadline, (name, deadline, metrics_line(m))
    assert r.final.assessment.meets


def metrics_line(m):
    from pneumatic_fmu.core import metrics

    return metrics.fmt(m)


@pytest.mark.parametrize("name", ALL)
def test_arrival_time_is_the_open_loop_full_thrust_time(tuned, name):
    r = tuned(name)
    full = r.identified.full[1 if r.target > r.start else -1]
    rec = full.record
    t_hit = rec.t[np.argmax(rec.x >= r.target)] - full.t_start
    assert r.targets.arrival_time == pytest.approx(t_hit, abs=1.5e-3)


@pytest.mark.parametrize("name", ALL)
def test_gains_come_from_the_identified_plant(tuned, name):
    r = tuned(name)
    p, c = r.proposal, r.identified.curve
    assert r.verified["proposed"].gains == {interface.SCHEME: 3, interface.K_SW: c.k_corrected, interface.TAU_C: p.tau_c3, interface.K_P: p.k_p3}
    if r.refinement is not None:  # bounded: within the factors of verify.BOUNDS
        for n, (lo, hi) in verify.BOUNDS.items():
            ratio = r.gains[n] / r.verified["proposed"].gains[n]
            assert lo * (1 - 1e-9) <= ratio <= hi * (1 + 1e-9), (name, n, ratio)


def test_project_plant_at_defaults(tuned):
    r = tuned("project defaults")
    c, lag = r.identified.curve, r.identified.lag
    assert 0.10 <= c.k_corrected <= 0.20  # the band for K_sw
    assert c.delay == pytest.approx(0.010, abs=5e-4)  # the plant's valve.switchDelay
    assert 0.2 <= lag.tau_s <= 0.5  # of the order of the thesis's 0.35 s
    assert r.identified.mechanics.a_over_m == pytest.approx(2.9e-3 / 37.0, rel=5e-3)
    fin, th = r.final.assessment, r.verified["thesis"].assessment
    assert th.meets  # the thesis gains work on the plant they were tuned for ...
    assert fin.cost(3.0) <= th.cost(3.0)  # ... and the tuned ones are at least as good
    assert fin.overshoot <= th.overshoot
    assert fin.settle_time <= th.settle_time + 0.005


@pytest.mark.parametrize("name", ["project 80 kg, 3x orifices", "ISO 6358 plant 100 kg"])
def test_thesis_gains_fail_where_the_tuned_ones_hold(tuned, name):
    r = tuned(name)
    assert r.verified["thesis"].assessment.overshoot > 5e-3  # the issue: 18 mm and 7 mm
    assert r.final.assessment.overshoot <= 1e-3


# ============================================================== command line, TOML, report
def test_command_line_writes_toml_and_report(fmus, tmp_path, capsys):
    from pneumatic_fmu.tuning.cli import main

    out = tmp_path / "gains.toml"
    rep = tmp_path / "report"
    code = main([str(fmus[0]), "--param", "load.m=17", "--out", str(out), "--report", str(rep),
                 "--area", "2.9e-3", "--no-progress"])
    assert code == 0, capsys.readouterr()
    data = tomllib.loads(out.read_text())
    top = {k for k, v in data.items() if not isinstance(v, dict)}
    assert top == set(interface.GAINS)
    assert data["plant"]["parameters"] == {"load.m": 17.0}  # typed from the model description
    assert data["plant"]["mass_kg"] == pytest.approx(17.0, rel=5e-3)  # from --area and A_p/m
    for key in ("Ksw_raw", "Ksw_corrected", "actuation_delay_s", "tau_s_s", "A_over_m_m2_per_kg"):
        assert key in data["plant"]
    assert data["verification"]["final"]["meets_targets"] is True
    index = (rep / "index.md").read_text()
    for png in ("phase_plane.png", "pressure_lag.png", "root_locus.png", "switch_line.png",
                "step_response.png"):
        assert (rep / png).stat().st_size > 10_000
        assert f"({png})" in index and f"**{png}**" in index
    # the TOML's top level drives the controller as written
    from pneumatic_fmu.core import metrics
    from pneumatic_fmu.masters import runner
    from pneumatic_fmu.core.scenarios import Scenario

    gains = {k: data[k] for k in interface.GAINS}
    ver = data["verification"]
    scn = Scenario(id="TOML", kind="closed_loop", table="-", start=ver["start_m"], target=ver["target_m"],
                   duration=3.0, plant={"load.m": 17}, controller=gains)
    res, _ = runner.run(scn, plant_path=fmus[0], controller_path=fmus[1])
    m = metrics.compute(res, target=ver["target_m"], start=ver["start_m"])
    assert m.overshoot_mm <= 1.0 and m.settle_time_s is not None
    assert m.settle_time_s == pytest.approx(ver["final"]["settle_time_s"], abs=0.01)


def test_a_plant_without_the_coupling_interface_is_refused(fmus, tmp_path, capsys):
    from pneumatic_fmu.tuning.cli import main

    code = main([str(fmus[1]), "--out", str(tmp_path / "x.toml"), "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2
    assert "lacks the coupling interface" in err and "piston.x (Real output)" in err
    assert not (tmp_path / "x.toml").exists()


def test_an_unknown_parameter_is_refused(fmus, tmp_path, capsys):
    from pneumatic_fmu.tuning.cli import main

    code = main([str(fmus[0]), "--param", "load.mass=80", "--out", str(tmp_path / "x.toml"), "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2 and "load.mass" in err
    code = main([str(fmus[0]), "--param", "piston.x=0.1", "--no-progress"])
    assert code == 2 and "not a settable parameter" in capsys.readouterr().err
