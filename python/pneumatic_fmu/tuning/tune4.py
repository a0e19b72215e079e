"""``scripts/tune --scheme 4``: scheme 4's internal model identified from a plant FMU, and
verified in closed loop on it.

Scheme 4 plans with a model of the whole actuator (``scheme4.model.*``, ``scheme4.valve.*``
of the DualModeController). Everything it needs is read through the six coupling
variables, from open-loop tests in fresh plant instances:

1. the tests of schemes 1-3 (:func:`tune.identify`: full strokes both ways, reversal
   strokes from several starts, the held-piston exhaust steps): the end stops (stroke L),
   A/m and the friction per mass (:func:`identify.fit_mechanics`, one Coulomb and one
   viscous term per stroke, the pressure term shared);
2. :func:`experiments4.supply_record` (closed mode at rest): the supply pressure and its
   rate of fall;
3. :func:`experiments4.chamber_test` at both stops (each chamber emptied and refilled at
   its dead volume and at its full-stroke volume): with every stroke, the records of the
   chamber fit (:mod:`chamber_fit`: orifice areas and dead volumes per piston area, the
   critical pressure ratio, the polytropic exponent and both valve dead times); its
   vented level is the exhaust pressure;
4. :func:`experiments4.vent_test` off-centre both ways: the break-away force
   (:func:`breakaway`), never taken below the Coulomb friction.

The piston area and the mass are one unknown scale (scaling A, m, the orifices, the dead
volumes and the friction by one factor changes no output), so one of them comes from the
user (``--area`` or ``--mass``) or, stated in the report, from the controller's default
piston area. The gas temperature enters only as sqrt(T) A_o and is the controller's
default (293 K). The viscous friction before the first reversal of motion
(``C_FV``) is the median over the strokes recorded with no reversal of motion before
them, ``C_FV_reversed`` over those with one (a plant whose friction does not change gives
the same figure to both).

Verification: the step from the plant's start to the target (default start + 100 mm) in
closed loop with scheme 4, once with the controller's default model and once with the
identified one, on the native master (fmpy where its library is missing), Jacobi, at the
communication step of the tests, judged by the targets of docs/precision.md: within
+-0.1 mm no later than 0.15 s after the open-loop full-thrust arrival, no valve switch in
the last 1 s, ``inPosition`` true at the end.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from fmpy import read_model_description

from . import chamber_fit, experiments, experiments4, interface
from .identify import arrival_time
from .plant import PlantModel
from .tune import Identified, Options, Progress, TuneError, _no_progress, _step_target, controller_info, identify

# scheme 4's parameters (the controller's names)
MODEL, VALVE = "scheme4.model.", "scheme4.valve."
M, AREA, L = MODEL + "m", MODEL + "A", MODEL + "L"
V_DEAD1, V_DEAD2 = MODEL + "V_dead1", MODEL + "V_dead2"
A_SUPPLY, A_EXHAUST, B, N, T = MODEL + "A_supply", MODEL + "A_exhaust", MODEL + "b", MODEL + "n", MODEL + "T"
P_EXHAUST, P_SUPPLY, K_SUPPLY = MODEL + "p_exhaust", MODEL + "p_supply", MODEL + "k_supply"
F_C, C_FV, C_FV_REVERSED, C_FP, F_STATIC = (MODEL + "F_C", MODEL + "C_FV", MODEL + "C_FV_reversed",
                                            MODEL + "C_FP", MODEL + "F_static")
FIRST_DELAY, SWITCH_DELAY = VALVE + "firstDelay", VALVE + "switchDelay"
PARAMETERS = (M, AREA, L, V_DEAD1, V_DEAD2, A_SUPPLY, A_EXHAUST, B, N, T, P_EXHAUST, P_SUPPLY, K_SUPPLY,
              F_C, C_FV, C_FV_REVERSED, C_FP, F_STATIC, FIRST_DELAY, SWITCH_DELAY)
# the precision steps' controller settings (scenarios/precision/steps.toml)
STEP_CONTROLLER = {interface.SCHEME: 4, "holdOnArrival": False}
SUPPLY_SKIP = 0.2  # s of the supply record left out of its line (the plant's start)
X_ORIGIN_TOL = 0.01  # fraction of the stroke: a low end stop farther than this from x = 0 is reported
# the precision targets (docs/precision.md)
SETTLE_BAND = 0.1e-3  # m
SETTLE_MARGIN = 0.15  # s after the open-loop arrival
QUIET_WINDOW = 1.0  # s


@dataclass
class Scheme4Fit:
    values: dict[str, float]  # the controller's parameter -> identified value
    chamber: chamber_fit.ChamberFit
    area_from: str  # "--area", "--mass" or "prior"
    breakaway: list[float]  # N, per vent test that broke loose
    viscous_plain: list[float]  # N s/m per stroke without / with a reversal before it
    viscous_reversed: list[float]
    warnings: list[str] = field(default_factory=list)


@dataclass
class Check:
    """One verified closed-loop step, measured as docs/precision.md measures it."""

    label: str
    controller: dict[str, Any]
    settle: float | None  # s: last entry into +-0.1 mm, None if outside at the end
    final_error: float  # m, target - x
    max_error_last: float  # m over the last 1 s
    switches_last: int
    in_position: bool
    limit: float  # s: open-loop arrival + 0.15 s

    @property
    def misses(self) -> list[str]:
        out = []
        if self.settle is None:
            out.append(f"never within +-0.1 mm at the end (final error {self.final_error * 1e3:+.3f} mm)")
        elif self.settle > self.limit:
            out.append(f"within +-0.1 mm at {self.settle:.3f} s, after the limit {self.limit:.3f} s")
        if self.max_error_last > SETTLE_BAND and self.settle is not None:
            out.append(f"|error| up to {self.max_error_last * 1e3:.3f} mm in the last 1 s")
        if self.switches_last:
            out.append(f"{self.switches_last} valve switches in the last 1 s")
        if not self.in_position:
            out.append("inPosition false at the end")
        return out

    @property
    def meets(self) -> bool:
        return not self.misses


@dataclass
class Tune4Result:
    plant: Path
    params: dict[str, Any]
    controller: Path
    identified: Identified
    fit: Scheme4Fit
    start: float
    target: float
    arrival: float  # s
    checks: dict[str, Check]  # "default model", "identified"

    @property
    def final(self) -> Check:
        return self.checks["identified"]

    @property
    def gains(self) -> dict[str, Any]:
        return {interface.SCHEME: 4, **self.fit.values}


def controller_defaults(path: Path) -> dict[str, float]:
    md = read_model_description(str(path))
    start = {v.name: v.start for v in md.modelVariables}
    missing = [n for n in PARAMETERS if n not in start]
    if missing:
        raise TuneError(f"{path.name} lacks scheme 4's parameters {missing}")
    return {n: float(start[n]) for n in PARAMETERS}


def _reversed_before(stroke: experiments.Stroke) -> bool:
    v = stroke.record.v[:stroke.i_start + 1]
    return bool(np.any(v > 0.0) and np.any(v < 0.0))


def supply_line(rec) -> chamber_fit.Supply:
    """p = p0 - rate t through the mean chamber pressure of the closed-mode record."""
    k = rec.t >= SUPPLY_SKIP
    slope, p0 = np.polyfit(rec.t[k], 0.5 * (rec.p1[k] + rec.p2[k]), 1)
    return chamber_fit.Supply(float(p0), max(0.0, float(-slope)))


def breakaway(vt: experiments4.VentTest, area: float, mass: float, c_fp: float) -> float:
    """The static friction F_static at which the vented piston broke loose.

    The pressure force A |dp| grows by tens of newtons per communication step once the
    chambers vent from supply, so neither sample either side of the break is the
    break-away force. With the force taken linear in time over the step the piston
    starts in (rate g) and the friction just after the break equal to the break-away
    force, the velocity at the step's end is g s^2 / (2 m), s the time since the break:
    s from the first moving sample, the break-away force A |dp| at t - s. Scheme 4's
    friction holds while A |dp| <= F_static + C_FP |dp| (the thesis's eq 16)."""
    rec, k = vt.record, vt.i_move
    h = float(rec.t[k] - rec.t[k - 1])
    f0, f1 = area * abs(rec.dp[k - 1]), area * abs(rec.dp[k])
    g = (f1 - f0) / h
    s = h if g <= 0 else min(h, float(np.sqrt(2.0 * mass * abs(rec.v[k]) / g)))
    force = f1 - max(g, 0.0) * s
    return force * (1.0 - c_fp / area)


def fit_scheme4(ident: Identified, supply: chamber_fit.Supply, chambers: list[experiments4.ChamberTest],
                vents: list[experiments4.VentTest], defaults: dict[str, float], opts: Options) -> Scheme4Fit:
    warnings: list[str] = []
    mech = ident.mechanics
    if opts.area is not None:
        area, area_from = opts.area, "--area"
    elif opts.mass is not None:
        area, area_from = opts.mass * mech.a_over_m, "--mass"
    else:
        area, area_from = defaults[AREA], "prior"
        warnings.append(f"piston area not given (--area/--mass): the controller's default {area:g} m^2; "
                        "the mass, orifice areas, dead volumes and friction follow from it")
    mass = area / mech.a_over_m
    if abs(ident.x_min) > X_ORIGIN_TOL * ident.stroke:
        warnings.append(f"the low end stop is at {ident.x_min * 1e3:.2f} mm, scheme 4's model puts it at x = 0")
    # the exhaust pressure: where the stop-side chamber settled at exhaust while the other one,
    # at supply, pressed the piston into the stop (no volume change to draw it below)
    p_exhaust = float(np.median([(c.record.p1 if c.end < 0 else c.record.p2)[c.i_step2 - 1] for c in chambers]))
    strokes = [ident.full[+1], ident.full[-1], *ident.reversals]
    per_area = {chamber_fit.SUPPLY1: defaults[A_SUPPLY] / defaults[AREA],
                chamber_fit.SUPPLY2: defaults[A_SUPPLY] / defaults[AREA],
                chamber_fit.EXHAUST1: defaults[A_EXHAUST] / defaults[AREA],
                chamber_fit.EXHAUST2: defaults[A_EXHAUST] / defaults[AREA],
                chamber_fit.B: defaults[B], chamber_fit.DEAD1: defaults[V_DEAD1] / defaults[AREA],
                chamber_fit.DEAD2: defaults[V_DEAD2] / defaults[AREA], chamber_fit.POLY: defaults[N],
                chamber_fit.FIRST: ident.curve.delay, chamber_fit.SWITCH: ident.curve.delay}
    records = [c.record for c in chambers] + [s.record for s in strokes]
    cf = chamber_fit.fit(records, 0.0, ident.x_max, supply, p_exhaust, per_area, defaults[T])
    warnings += cf.warnings
    # the check the other way: the fitted model integrated over each whole held-piston record
    for i, chamber, _, p in chamber_fit.simulate([c.record for c in chambers], cf):
        rec = chambers[i].record
        measured = rec.p1 if chamber == 1 else rec.p2
        cf.simulated_rms_kpa[f"stop {chambers[i].end:+d}, chamber {chamber}"] = \
            float(np.sqrt(np.mean((p - measured) ** 2))) / chamber_fit.P_SCALE
    v = cf.values
    plain = [cv * mass for i, _, cv in mech.per_stroke if not _reversed_before(strokes[i])]
    rev = [cv * mass for i, _, cv in mech.per_stroke if _reversed_before(strokes[i])]
    if not plain or not rev:
        warnings.append("every stroke was recorded " + ("after" if not plain else "before")
                        + " a reversal of motion: C_FV and C_FV_reversed are the same figure")
    c_fv = float(np.median(plain or rev))
    c_fv_rev = float(np.median(rev or plain))
    f_c = mech.coulomb_over_m * mass
    c_fp = mech.cfp_over_m * mass
    broke = [breakaway(vt, area, mass, c_fp) for vt in vents if vt.i_move is not None]
    if len(broke) < len(vents):
        warnings.append(f"{len(vents) - len(broke)} of {len(vents)} vent tests held the piston for "
                        f"{experiments4.VENT_T_MAX} s")
    f_static = max(f_c, float(np.median(broke))) if broke else f_c
    values = {M: mass, AREA: area, L: ident.x_max, V_DEAD1: v[chamber_fit.DEAD1] * area,
              V_DEAD2: v[chamber_fit.DEAD2] * area, A_SUPPLY: cf.a_supply() * area,
              A_EXHAUST: cf.a_exhaust() * area, B: v[chamber_fit.B], N: v[chamber_fit.POLY], T: cf.temperature,
              P_EXHAUST: p_exhaust, P_SUPPLY: supply.p0, K_SUPPLY: supply.rate, F_C: f_c, C_FV: c_fv,
              C_FV_REVERSED: c_fv_rev, C_FP: c_fp, F_STATIC: f_static,
              FIRST_DELAY: v[chamber_fit.FIRST], SWITCH_DELAY: v[chamber_fit.SWITCH]}
    return Scheme4Fit({k: float(x) for k, x in values.items()}, cf, area_from, broke, plain, rev, warnings)


def closed_loop_check(label: str, plant: Path, controller: Path, plant_params: dict[str, Any],
                      model: dict[str, float], start: float, target: float, duration: float, step: float,
                      limit: float, coupling: str = "jacobi") -> Check:
    """The step start -> target with scheme 4 and the model ``model`` (empty: the
    controller's defaults), on the native master."""
    from pneumatic_fmu.core.scenarios import Scenario
    from pneumatic_fmu.masters import runner
    from pneumatic_fmu.masters.registry import available_master

    ctrl = {**STEP_CONTROLLER, **model}
    scn = Scenario(id="TUNE4", kind="closed_loop", table="-", title="scripts/tune --scheme 4 verification",
                   start=start, target=target, duration=duration, step=step, plant=dict(plant_params),
                   controller=ctrl)
    res, _ = runner.run(scn, master=available_master("native"), plant_path=plant, controller_path=controller,
                        coupling=coupling)
    return measure(label, ctrl, res, target, limit)


def measure(label: str, ctrl: dict[str, Any], res, target: float, limit: float) -> Check:
    from pneumatic_fmu.core.results import CONTROLLER_PREFIX

    t, err = res.t, target - res.x
    last = t >= t[-1] - QUIET_WINDOW + 1e-9
    inside = np.abs(err) <= SETTLE_BAND
    out = np.nonzero(~inside)[0]
    settle = None if not inside[-1] else (float(t[0]) if out.size == 0 else float(t[out[-1] + 1]))
    valves = [res.columns[CONTROLLER_PREFIX + n].astype(bool) for n in interface.PLANT_INPUTS]
    changes = sum((a[1:] != a[:-1]).astype(int) for a in valves)
    in_pos = bool(res.columns[CONTROLLER_PREFIX + "inPosition"][-1])
    return Check(label, ctrl, settle, float(err[-1]), float(np.max(np.abs(err[last]))),
                 int(np.sum(changes[last[1:]])), in_pos, limit)


def tune4(plant_path: str | Path, controller_path: str | Path, opts: Options,
          progress: Progress = _no_progress, verify_default: bool = True) -> Tune4Result:
    ctrl = controller_info(controller_path)
    defaults = controller_defaults(ctrl.path)
    with PlantModel(plant_path, opts.params, opts.comm_step) as model:
        ident = identify(model, ctrl, opts, progress)
        with progress("scheme 4 tests", 5) as bar:
            supply = supply_line(experiments4.supply_record(model))
            bar.update()
            chambers = []
            for end in (-1, +1):
                chambers.append(experiments4.chamber_test(model, end))
                bar.update()
            k_brake = max((s.x_stop - s.record.x[s.i_reverse]) / s.record.v[s.i_reverse] ** 2
                          for s in ident.reversals)
            vents = []
            for f in experiments4.VENT_POSITIONS:
                vents.append(experiments4.vent_test(model, ident.x_min + f * ident.stroke, k_brake))
                bar.update()
    with progress("chamber fit", 1) as bar:
        fit = fit_scheme4(ident, supply, chambers, vents, defaults, opts)
        bar.update()
    start = ident.x0
    target = _step_target(ident, opts)
    arrival = arrival_time(ident.full[1 if target >= start else -1], target)
    if arrival is None:
        raise TuneError(f"full thrust from {start:.4f} m never reached the target {target:.4f} m")
    limit = arrival + SETTLE_MARGIN
    checks = {}
    runs = [("identified", fit.values)] + ([("default model", {})] if verify_default else [])
    with progress("closed-loop verification", len(runs)) as bar:
        for label, values in runs:
            checks[label] = closed_loop_check(label, Path(plant_path).resolve(), ctrl.path, opts.params, values,
                                              start, target, opts.duration, opts.comm_step, limit)
            bar.update()
    return Tune4Result(Path(plant_path).resolve(), dict(opts.params), ctrl.path, ident, fit, start, target,
                       arrival, checks)
