"""Calibration of the plant parameters the thesis never gives, against its statements.

The study behind ``pneumatic-fmu calibrate`` and ``docs/calibration.md``:

1. :data:`PARAMETERS`: the undetermined values with their search ranges and sources
   (a calibration value may set several plant variables, or a scenario-level value such as
   the brake's static/sliding split).
2. :func:`statements`: every thesis statement the search scores: the asserted ``[expect]``
   keys of the scenarios in :data:`SEARCH_CASES`, plus the targets the reproduction misses
   (:data:`TARGETS`: the four limit-cycle amplitudes within +-30 %, EXP24 without a
   sustained cycle and more accurate than EXP23, the open-loop stroke in 0.85-1.2 s).
3. A global search: a scrambled Sobol sequence (``scipy.stats.qmc``) over the box, each
   point run on every search case with :func:`pneumatic_fmu.studies.sweep.engine.run_points` (dask.distributed).
4. A local refinement (``scipy.optimize.minimize``, Nelder-Mead in the unit box) from the
   best points, each start a Dask task that runs the cases on the worker's
   :class:`pneumatic_fmu.studies.sweep.engine.WorkerRunner`s.
5. :func:`verify`: a set on all 43 scenarios with the reproduction's own checks.

A calibration value is applied to a scenario only where the scenario sets no value of its
own (SIM1-SIM12 keep their Table 3.2-3.4 dead times and friction).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable

import numpy as np

from pneumatic_fmu.core import paths, scenarios
from pneumatic_fmu.core.metrics import Metrics
from pneumatic_fmu.studies.reproduction import checks

# ---------------------------------------------------------------------- the parameters
# the plant variables of the dead volumes (the study's one value sets both)
DEAD_VOLUMES = ("cylinder.V_dead1", "cylinder.V_dead2")
BRAKED = ("EXP22", "EXP23", "EXP24")


@dataclass(frozen=True)
class Param:
    """One calibrated value: its id, range, scale, today's value and where the range comes from."""

    id: str
    low: float
    high: float
    default: float
    log: bool
    unit: str
    source: str

    def from_unit(self, u: float) -> float:
        u = min(max(float(u), 0.0), 1.0)
        if self.log:
            return math.exp(math.log(self.low) + u * (math.log(self.high) - math.log(self.low)))
        return self.low + u * (self.high - self.low)

    def to_unit(self, v: float) -> float:
        if self.log:
            return (math.log(v) - math.log(self.low)) / (math.log(self.high) - math.log(self.low))
        return (v - self.low) / (self.high - self.low)


PARAMETERS: tuple[Param, ...] = (
    Param("valve.b", 0.15, 0.528, 0.3, False, "1",
          "critical pressure ratio of eqs 10-11; the thesis gives none. Section 3.3.2: a series of "
          "restrictions chokes below the 0.528 of one ideal orifice (the upper end); catalogue values "
          "(ISO 6358) of small solenoid valves lie mostly between 0.2 and 0.5"),
    Param("valve.laminarBand", 5e-4, 1e-2, 1e-3, True, "1",
          "width of the linear flow region next to r = 1 (numerical; ISO 6358:2013 uses r > 0.999, "
          "wider bands stand for leakage-like flow near equalisation)"),
    Param("V_dead", 5e-6, 5e-5, 1.5e-5, True, "m^3",
          "dead volume of each chamber (both alike, symmetric actuator, section 3.2): valves at the "
          "cylinder ends with a few mm of pipe (section 3.4.2), so ports, passages and end cap: "
          "5-50 cm^3, 1.7-17 mm of stroke"),
    Param("valve.firstDelay", 0.015, 0.050, 0.030, False, "s",
          "solenoid dead time of the first actuation: Table 4.2 gives 30 ms; section 3.5.1 found "
          "50 ms (SIM5) and calls the real delay 'considerably smaller than 75 ms'"),
    Param("valve.switchDelay", 0.001, 0.010, 0.010, False, "s",
          "dead time of a later change to exhaust: section 4.3.1, a 250 V AC solenoid switched by a "
          "solid-state relay acts within half a 50 Hz cycle, 'up to 10 ms' (the mean over the "
          "phase is 5 ms)"),
    Param("delayToSupply", 0.001, 0.010, 0.010, False, "s",
          "dead time of a later change to supply (model change, valve.supplyDelayOffset = this - "
          "valve.switchDelay): pull-in and drop-out of a solenoid differ; same 10 ms bound"),
    Param("friction.F_static", 22.0, 44.0, 22.0, False, "N",
          "break-away friction: section 3.6.1 reports none separate from F_C = 22 N (Table 4.2) for "
          "the low-friction actuator; up to twice F_C"),
    Param("friction.C_FV_decayRate", 0.0, 10.0, 0.0, False, "1/s",
          "relaxation of C_FV from 375 back to 75 N s/m after each reversal (model change): 0 is the "
          "latched switch of Table 4.2; 10/s is a time constant of 0.1 s, a third of the 0.3 s over "
          "which section 3.6.1 averaged the 375 N s/m (a decaying excess averages less than that "
          "over those 0.3 s: 170 N s/m at 0.1 s)"),
    Param("brakeStaticRatio", 1.0, 1.5, 1.2, False, "1",
          "brake.staticRatio of EXP22-24, with the brake rigid and its other material constants off "
          "(the Coulomb-plus-stiction brake; docs/brake.md studies the others): section 5.7 gives the "
          "brake force (50, 100, 300 N) only; a dry friction brake breaks away at 1.0-1.5 times its "
          "sliding force"),
)
PARAM_IDS = tuple(p.id for p in PARAMETERS)
DEFAULTS: dict[str, float] = {p.id: p.default for p in PARAMETERS}


def plant_values(values: dict[str, float]) -> dict[str, float]:
    """The plant variables a calibration set gives (the brake split aside)."""
    v = {**DEFAULTS, **values}
    out = {
        "valve.b": v["valve.b"],
        "valve.laminarBand": v["valve.laminarBand"],
        DEAD_VOLUMES[0]: v["V_dead"],
        DEAD_VOLUMES[1]: v["V_dead"],
        "valve.firstDelay": v["valve.firstDelay"],
        "valve.switchDelay": v["valve.switchDelay"],
        "valve.supplyDelayOffset": v["delayToSupply"] - v["valve.switchDelay"],
        "friction.F_static": v["friction.F_static"],
        "friction.C_FV_decayRate": v["friction.C_FV_decayRate"],
    }
    return out


def overrides_for(scn: scenarios.Scenario, values: dict[str, float]) -> dict[str, float]:
    """The plant overrides of ``values`` for ``scn``: only where the scenario sets none itself,
    plus, for a braked case, the brake of this study: rigid Coulomb friction with the static
    ratio of the split, the material constants of docs/brake.md off."""
    out = {k: x for k, x in plant_values(values).items() if k not in scn.plant}
    if "brake.F_C" in scn.plant and scn.plant["brake.F_C"] > 0:
        out.update(RIGID_BRAKE)
        out["brake.staticRatio"] = {**DEFAULTS, **values}["brakeStaticRatio"]
    return out


# The brake the study was made with (the plant's brake without its later material constants).
RIGID_BRAKE = {"brake.dwellTime": 0.0, "brake.stribeckVelocity": 0.0, "brake.viscousVelocity": 0.0, "brake.strengtheningVelocity": 0.0,
               "brake.preslidingLength": 0.0, "brake.dampingTime": 0.0}


# ---------------------------------------------------------------------- the statements
# the cases the search runs: the misses, the cases they are compared with, and anchors that
# pass today and could break (each runs 0.1-0.4 s)
SEARCH_CASES = ("EXP1", "EXP9", "EXP10", "EXP11", "EXP12", "EXP14", "EXP22", "EXP23", "EXP24",
                "SIM14", "SIM15", "SIM16", "SIM18", "SIM19")
# EXP24's expectations added after this study was recorded (issue 24, docs/brake.md): its
# records hold neither the tail p-p nor EXP24T, so the study judges EXP24 by the statements it
# was recorded with (its TARGETS keep "no sustained cycle" and "more accurate than EXP23").
NOT_RECORDED = {"EXP24": ("classification", "at_rest_at_end", "final_error_less_than")}
# metric columns kept per case in the recorded data
KEPT = ("classification", "window_pp_mm", "reversals", "final_error_mm", "overshoot_mm",
        "overshoot_pct", "settle_time_s", "t90_s", "stationary_spells", "stroke_time_s", "iae_mm_s",
        "peak_velocity")


@dataclass(frozen=True)
class Target:
    """A thesis statement the reproduction's expectations do not assert yet (issue 16)."""

    id: str
    case: str
    text: str
    source: str
    test: Callable[[dict[str, Metrics]], bool]
    distance: Callable[[dict[str, Metrics]], float]
    value: Callable[[dict[str, Metrics]], str]


def _pp_band(case: str, thesis_mm: float) -> Target:
    lo, hi = 0.7 * thesis_mm, 1.3 * thesis_mm
    pp = lambda m: m[case].window_pp_mm  # noqa: E731
    return Target(f"{case} p-p {thesis_mm:g} mm +-30 %", case,
                  f"limit cycle of about {thesis_mm:g} mm peak to peak: p-p (last 1 s) in [{lo:.1f}, {hi:.1f}] mm",
                  {"SIM14": "section 4.4, figure 4.21", "SIM15": "section 4.4, figure 4.22",
                   "EXP9": "section 5.5, figure 5.3", "EXP10": "section 5.5, figure 5.4"}[case],
                  lambda m: lo <= pp(m) <= hi, lambda m: _band_log(pp(m), lo, hi),
                  lambda m: f"{pp(m):.2f} mm")


def _band_log(v: float | None, lo: float, hi: float) -> float:
    if v is None or not v > 0:
        return 3.0
    return max(0.0, math.log(lo / v), math.log(v / hi))


def _cycle(m: Metrics) -> bool:
    return m.classification in ("limit_cycle", "unstable")


TARGETS: tuple[Target, ...] = (
    _pp_band("SIM14", 2.0), _pp_band("SIM15", 3.0), _pp_band("EXP9", 4.0), _pp_band("EXP10", 7.0),
    Target("EXP24 no sustained cycle", "EXP24", "stable: no limit cycle or unstable oscillation in the last 1 s",
           "section 5.7, figure 5.13", lambda m: not _cycle(m["EXP24"]),
           lambda m: max(0.0, math.log(m["EXP24"].window_pp_mm / 1.0)) if _cycle(m["EXP24"]) else 0.0,
           lambda m: f"{m['EXP24'].classification}, {m['EXP24'].window_pp_mm:.2f} mm"),
    # the final error of a sustained cycle is wherever the cycle is when the record ends, not an
    # accuracy: the statement needs EXP24 at rest (no sustained cycle) with the smaller error
    Target("EXP24 more accurate than EXP23", "EXP24", "no sustained cycle and |final error| below EXP23's",
           "section 5.7 (positioning accuracy improved by the lower damping)",
           lambda m: not _cycle(m["EXP24"]) and abs(m["EXP24"].final_error_mm) < abs(m["EXP23"].final_error_mm),
           lambda m: (max(0.0, math.log(m["EXP24"].window_pp_mm / 1.0)) if _cycle(m["EXP24"]) else 0.0)
           + max(0.0, math.log((abs(m["EXP24"].final_error_mm) + 0.05) / (abs(m["EXP23"].final_error_mm) + 0.05))),
           lambda m: f"{m['EXP24'].classification}, |final error| {abs(m['EXP24'].final_error_mm):.2f} vs "
                     f"{abs(m['EXP23'].final_error_mm):.2f} mm"),
    Target("EXP1 stroke 0.85-1.2 s", "EXP1", "the complete open-loop stroke takes around one second: "
           "stroke time in [0.85, 1.2] s", "section 3.4.3",
           lambda m: m["EXP1"].stroke_time_s is not None and 0.85 <= m["EXP1"].stroke_time_s <= 1.2,
           lambda m: _band_log(m["EXP1"].stroke_time_s, 0.85, 1.2),
           lambda m: f"{m['EXP1'].stroke_time_s:.3f} s" if m["EXP1"].stroke_time_s else "none"),
)


@dataclass
class Outcome:
    """One statement evaluated on one parameter set."""

    id: str
    ok: bool
    distance: float  # 0 when met; how far off (about 1 = badly) otherwise
    detail: str


def _rel(a: float | None, b: float | None) -> float:
    """How far a is from exceeding b (0 if a > b)."""
    a = math.inf if a is None else a
    b = math.inf if b is None else b
    if a > b:
        return 0.0
    if math.isinf(a):
        return 1.0
    return min(1.0, (b - a) / max(abs(b), 1e-3) + 0.01)


def _class_distance(m: Metrics, want: str) -> float:
    pp = max(m.window_pp_mm or 0.0, 1e-3)
    if want == "settled":
        return max(0.0, math.log(pp / 1.0))
    if want == "limit_cycle":
        return max(0.0, math.log(1.0 / pp), math.log(pp / 10.0)) + (0.3 if m.reversals < 2 else 0.0)
    if want == "unstable":
        return max(0.0, math.log(10.0 / pp)) + (0.3 if m.reversals < 2 else 0.0)
    return 1.0


def expectation_distance(key: str, val: Any, m: Metrics, other: Callable[[str], Metrics]) -> float:
    """A continuous 'how far from met' for the metric-only expectation keys (ranking only; the
    pass/fail verdict is :func:`pneumatic_fmu.studies.reproduction.checks.check`'s)."""
    if key == "classification":
        return _class_distance(m, val)
    if key == "pp_min_mm":
        return max(0.0, math.log(val / max(m.window_pp_mm, 1e-3)))
    if key == "pp_mm":
        return _band_log(m.window_pp_mm, *val)
    if key == "pp_greater_than":
        return _rel(m.window_pp_mm, other(val).window_pp_mm)
    if key == "final_error_max_mm":
        return max(0.0, math.log(abs(m.final_error_mm) / val)) if m.final_error_mm is not None else 3.0
    if key == "final_error_not_less_than":
        return _rel(abs(m.final_error_mm) + 1e-9, abs(other(val).final_error_mm))
    if key == "overshoot_max_mm":
        return max(0.0, (m.overshoot_mm - val) / max(val, 0.1))
    if key == "overshoot_pct":
        lo, hi = val
        return 3.0 if m.overshoot_pct is None else max(0.0, (lo - m.overshoot_pct) / lo, (m.overshoot_pct - hi) / hi)
    if key in ("settle_time_s", "stroke_time_s"):
        return _band_log(getattr(m, key), *val)
    if key == "settle_slower_than":
        return _rel(m.settle_time_s, other(val).settle_time_s)
    if key == "t90_slower_than":
        return _rel(m.t90_s, other(val).t90_s)
    if key == "stationary_spells_min":
        return max(0.0, (val - (m.stationary_spells or 0)) / val)
    if key == "worse_than":
        o = other(val).settle_time_s
        if m.settle_time_s is None or o is None:
            return 0.0
        return max(0.0, 1.0 - m.settle_time_s / (2.0 * o))
    raise KeyError(key)


def metrics_from_row(case: str, row: dict[str, Any]) -> Metrics:
    """A :class:`Metrics` rebuilt from a sweep row or a recorded row (``case.column`` keys)."""
    from dataclasses import fields

    def get(name):
        v = row.get(name, row.get(f"{case}.{name}"))
        if isinstance(v, float) and math.isnan(v):
            return None
        return v

    kw = {}
    for f in fields(Metrics):
        if f.name == "case":
            continue
        kw[f.name] = get(f.name)
    kw["reversals"] = int(kw["reversals"] or 0)
    return Metrics(case=case, **kw)


@functools.lru_cache(maxsize=1)
def _scenarios() -> dict[str, scenarios.Scenario]:
    return scenarios.load_all()


def evaluate(ms: dict[str, Metrics], cases: Iterable[str] = SEARCH_CASES) -> list[Outcome]:
    """Every statement on ``cases``: their asserted expectations (verdicts by
    :func:`pneumatic_fmu.studies.reproduction.checks.check`) and the :data:`TARGETS` whose cases are there."""
    out: list[Outcome] = []
    all_s = _scenarios()
    for cid in cases:
        scn = all_s[cid]
        if cid in NOT_RECORDED:
            scn = dataclasses.replace(scn, expect={k: v for k, v in scn.expect.items() if k not in NOT_RECORDED[cid]})
        m = ms[cid]
        for c in checks.check(scn, None, m, lambda o: (None, ms[o])):
            key = c.name.split(" ")[0]
            val = scn.expect[key]
            d = expectation_distance(key, val, m, lambda o: ms[o])
            if not c.ok:
                d = max(d, 0.01)
            out.append(Outcome(f"{cid} {c.name}", c.ok, 0.0 if c.ok else d, c.detail))
    for t in TARGETS:
        if t.case in ms and all(c in ms for c in ("EXP23",) if t.case == "EXP24"):
            ok = bool(t.test(ms))
            out.append(Outcome(t.id, ok, 0.0 if ok else max(t.distance(ms), 0.01), t.value(ms)))
    return out


def objective(outcomes: list[Outcome]) -> float:
    """Statements missed, plus a tenth of how far off they are (each capped at 2)."""
    return sum(1.0 for o in outcomes if not o.ok) + 0.1 * sum(min(o.distance, 2.0) for o in outcomes)


# ---------------------------------------------------------------------- running points
def case_points(cid: str, sets: list[dict[str, float]]) -> list[dict[str, float]]:
    scn = scenarios.get(cid)
    return [overrides_for(scn, s) for s in sets]


def sobol_sets(n: int, seed: int) -> list[dict[str, float]]:
    """``n`` scrambled Sobol points of the box (a power of 2 keeps the sequence balanced)."""
    from scipy.stats import qmc

    u = qmc.Sobol(d=len(PARAMETERS), scramble=True, seed=seed).random(n)
    return [{p.id: p.from_unit(x) for p, x in zip(PARAMETERS, row)} for row in u]


def score_rows(sets: list[dict[str, float]], rows_by_case: dict[str, list[dict]]) -> list[dict[str, Any]]:
    """One record per set: the values, the kept metrics of each case, misses and objective."""
    records = []
    for i, s in enumerate(sets):
        rec: dict[str, Any] = dict(s)
        ms, error = {}, ""
        for cid, rows in rows_by_case.items():
            r = rows[i]
            if r.get("error"):
                error = error or f"{cid}: {r['error']}"
                continue
            for k in KEPT:
                rec[f"{cid}.{k}"] = r[k]
            ms[cid] = metrics_from_row(cid, r)
        if error:
            rec.update(misses=math.nan, objective=math.nan, error=error)
        else:
            oc = evaluate(ms, rows_by_case.keys())
            rec.update(misses=sum(not o.ok for o in oc), objective=objective(oc), error="")
        records.append(rec)
    return records


def run_sets(sets: list[dict[str, float]], client, cases: Iterable[str] = SEARCH_CASES,
             on_case: Callable[[str], None] | None = None, master: str = "native") -> list[dict[str, Any]]:
    """Every case for every set on the Dask ``client`` (one :func:`pneumatic_fmu.studies.sweep.engine.run_points`
    per case, on ``master``)."""
    from pneumatic_fmu.studies.sweep.engine import run_points

    rows_by_case = {}
    for cid in cases:
        rows_by_case[cid] = run_points(cid, case_points(cid, sets), client=client, master=master)
        if on_case:
            on_case(cid)
    return score_rows(sets, rows_by_case)


# ---------------------------------------------------------------------- local refinement
class CaseRunners:
    """The search cases on one worker thread's FMUs (a :class:`pneumatic_fmu.studies.sweep.engine.WorkerRunner` each)."""

    def __init__(self, plant, controller, cases: Iterable[str], workdir: str, master: str = "native"):
        from pneumatic_fmu.studies.sweep.engine import RunSettings, WorkerRunner

        self.runners = {c: WorkerRunner(plant, controller, RunSettings(scenarios.get(c), master=master), workdir)
                        for c in cases}

    def rows(self, values: dict[str, float]) -> dict[str, dict]:
        return {c: r.run(0, overrides_for(r.settings.scenario, values)) for c, r in self.runners.items()}

    def close(self):
        for r in self.runners.values():
            r.close()


# added to the objective of a refinement that must keep statements, per statement lost
KEEP_PENALTY = 10.0


def refine_task(plant, controller, start: dict[str, float], max_evals: int,
                cases: tuple[str, ...] = SEARCH_CASES, keep: tuple[str, ...] = (),
                master: str = "native") -> list[dict[str, Any]]:
    """A Dask task: Nelder-Mead (scipy) in the unit box from ``start``; every evaluation's record.
    With ``keep`` (statement ids), each of them missed adds :data:`KEEP_PENALTY` to the objective."""
    from scipy.optimize import minimize

    from pneumatic_fmu.studies.sweep.engine import _worker_dir

    runners = CaseRunners(plant, controller, cases, _worker_dir(), master)
    records: list[dict[str, Any]] = []

    def f(u):
        values = {p.id: p.from_unit(x) for p, x in zip(PARAMETERS, u)}
        rows = runners.rows(values)
        rec = score_rows([values], {c: [r] for c, r in rows.items()})[0]
        records.append(rec)
        if rec["error"]:
            return 1e3
        if not keep:
            return rec["objective"]
        ms = {c: metrics_from_row(c, r) for c, r in rows.items()}
        lost = sum(1 for o in evaluate(ms, rows.keys()) if o.id in keep and not o.ok)
        return rec["objective"] + KEEP_PENALTY * lost

    u0 = np.array([p.to_unit(start[p.id]) for p in PARAMETERS])
    # first simplex: 0.08 of the box along each axis, inward at a bound
    simplex = [u0] + [np.where(np.arange(len(u0)) == i, u0 + (0.08 if u0[i] < 0.92 else -0.08), u0)
                      for i in range(len(u0))]
    try:
        minimize(f, u0, method="Nelder-Mead",
                 options={"maxfev": max_evals, "initial_simplex": np.array(simplex), "xatol": 1e-3,
                          "fatol": 1e-3})
    finally:
        runners.close()
    return records


def refine(client, starts: list[dict[str, float]], max_evals: int,
           keep: tuple[str, ...] = (), master: str = "native") -> list[list[dict[str, Any]]]:
    """One refinement task per start on the cluster (on ``master``); their records in start order."""
    from pneumatic_fmu.masters.registry import available_master
    from pneumatic_fmu.studies.sweep.engine import FmuFile

    master = available_master(master)

    plant = FmuFile.read(paths.plant_fmu())
    controller = FmuFile.read(paths.controller_fmu())
    pf, cf = client.scatter([plant, controller], broadcast=True, hash=False)
    futures = [client.submit(refine_task, pf, cf, s, max_evals, SEARCH_CASES, tuple(keep), master, pure=False)
               for s in starts]
    return [f.result() for f in futures]


# ---------------------------------------------------------------------- full verification
EXP24_TABLE_GAINS = {"tau_c": 0.032, "Kp": 92e-9}


@dataclass
class Verification:
    values: dict[str, float]
    checks: list[dict[str, Any]] = field(default_factory=list)  # every expectation of every case
    targets: list[dict[str, Any]] = field(default_factory=list)
    open_loop_strokes: dict[str, float | None] = field(default_factory=dict)
    # EXP24 with the gains Table 5.1 prints for it (the scenario takes section 5.7's text)
    exp24_table_gains: dict[str, Any] = field(default_factory=dict)

    @property
    def met(self) -> int:
        return sum(c["ok"] for c in self.checks) + sum(t["ok"] for t in self.targets)

    @property
    def total(self) -> int:
        return len(self.checks) + len(self.targets)


def verify(values: dict[str, float], master: str = "fmpy") -> Verification:
    """``values`` on all scenarios (in this process, closed loops on ``master``): every
    expectation as the reproduction report checks it, and the targets."""
    from pneumatic_fmu.masters import runner

    all_s = scenarios.load_all()
    cache: dict[str, tuple] = {}

    def run(cid):
        if cid not in cache:
            scn = all_s[cid]
            cache[cid] = runner.run(scn, master=master, overrides=overrides_for(scn, values))
        return cache[cid]

    v = Verification(dict(values))
    for cid in sorted(all_s, key=scenarios.sort_key):
        scn = all_s[cid]
        res, m = run(cid)
        for c in checks.check(scn, res, m, run):
            v.checks.append({"case": cid, "name": c.name, "ok": c.ok, "detail": c.detail})
        if scn.kind == "open_loop":
            v.open_loop_strokes[cid] = m.stroke_time_s
    ms = {c: run(c)[1] for c in {t.case for t in TARGETS} | {"EXP23"}}
    exp24 = all_s["EXP24"]
    m24 = runner.run(exp24, master=master, overrides={**overrides_for(exp24, values), **EXP24_TABLE_GAINS})[1]
    v.exp24_table_gains = {k: getattr(m24, k) for k in ("classification", "window_pp_mm", "final_error_mm",
                                                        "stationary_spells", "settle_time_s")}
    for t in TARGETS:
        v.targets.append({"case": t.case, "name": t.id, "ok": bool(t.test(ms)), "detail": t.value(ms)})
    return v


def timed(fn, *a, **kw):
    t0 = time.perf_counter()
    out = fn(*a, **kw)
    return out, time.perf_counter() - t0
