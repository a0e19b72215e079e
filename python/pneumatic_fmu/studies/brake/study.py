"""The brake study of docs/brake.md: which structure of the friction brake reproduces
section 5.7 (EXP22-EXP24), searched with the sweep engine.

A *candidate* is a brake structure from the friction literature: the plant's brake
(plant-fmu/src/model/brake.rs) with some of its material constants switched on, each over
the range a rubber block clamped on a steel rod can plausibly have (:data:`CANDIDATES`,
each range with its source). A *set* is one point of a candidate's box: the same
material for the three braked cases and the companion EXP24T, which differ only in
``brake.F_C`` (their scenarios).

Each set is judged on :func:`statements`: the asserted ``[expect]`` keys of EXP22, EXP23,
EXP24 and EXP24T, evaluated by the reproduction's own checks (:mod:`pneumatic_fmu.studies.reproduction.checks`), plus
one statement on the material itself (:func:`grounded`): the brake's sliding force at
0.1 m/s is "about" its nominal force (at most 1.5 x ``brake.F_C``), since section 5.7
chose the 300 N as the *dynamic* friction of a typical actuator.

The records (one per set: the values, the kept metrics of each case, the verdicts) are
written by :func:`run_study` and turned into docs/brake.md by :mod:`pneumatic_fmu.studies.brake.report`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, Callable, Iterable

from pneumatic_fmu.core import scenarios
from pneumatic_fmu.core.metrics import Metrics
from pneumatic_fmu.studies.calibration.study import metrics_from_row
from pneumatic_fmu.studies.reproduction import checks

CASES = ("EXP22", "EXP23", "EXP24", "EXP24T")
REFERENCE = "EXP12"
# the metrics kept per case in the records (enough to rebuild every verdict)
KEPT = ("classification", "window_pp_mm", "tail_pp_mm", "reversals", "final_error_mm", "settle_time_s",
        "t90_s", "overshoot_mm", "stationary_spells", "iae_mm_s", "peak_velocity")

# every material constant of the brake and the value that switches its part off
OFF = {"brake.staticRatio": 1.0, "brake.dwellTime": 0.0, "brake.stribeckVelocity": 0.0,
       "brake.viscousVelocity": 0.0, "brake.strengtheningVelocity": 0.0,
       "brake.preslidingLength": 0.0, "brake.dampingTime": 0.0}
# the brake before this study: rigid Coulomb friction, static 1.2 x sliding
TODAY = {**OFF, "brake.staticRatio": 1.2}
# the sliding speed of the grounding statement, m/s, and the bound on the brake's force there
GROUNDING_SPEED = 0.1
GROUNDING_RATIO = 1.5


@dataclass(frozen=True)
class Param:
    name: str
    low: float
    high: float
    log: bool
    unit: str
    source: str

    def from_unit(self, u: float) -> float:
        if self.log:
            return self.low * (self.high / self.low) ** u
        return self.low + (self.high - self.low) * u


@dataclass(frozen=True)
class Candidate:
    id: str
    title: str
    literature: str
    params: tuple[Param, ...]
    samples: int  # Sobol points (a power of 2)

    def values(self, unit_point: Iterable[float]) -> dict[str, float]:
        return {**OFF, **{p.name: p.from_unit(u) for p, u in zip(self.params, unit_point)}}


# ------------------------------------------------------------------ the plausible ranges
STATIC = Param("brake.staticRatio", 1.0, 1.5, False, "1",
               "break-away over sliding force of a dry friction brake, 1.0-1.5 (the calibration study's "
               "range; section 5.7 gives the sliding level only)")
STATIC_AGED = Param("brake.staticRatio", 1.0, 2.0, False, "1",
                    "the static level after a long rest, up to twice the sliding force: adhesion of rubber "
                    "grows with the time in contact (Rabinowicz 1951 for metals, up to about 1.5; rubber "
                    "more), generous upper end")
DWELL = Param("brake.dwellTime", 0.01, 10.0, True, "s",
              "time constant of the growth at rest: from the 10 ms of a stop in a stick-slip cycle to the "
              "seconds to minutes Kato et al. (1972) measured; the cases' stops last 20-200 ms")
STRIBECK = Param("brake.stribeckVelocity", 1e-3, 0.1, True, "m/s",
                 "Stribeck velocity: 1e-4 to 1e-2 m/s for lubricated machine contacts in the survey of "
                 "Armstrong-Helouvry et al. (1994), up to 0.1 m/s to cover the cases' sliding speeds")
VISCOUS = Param("brake.viscousVelocity", 0.02, 2.0, True, "m/s",
                "speed at which a linear viscous part adds another F_C: 2 m/s is almost none over the "
                "cases' speeds (0.3 m/s at most), 0.02 m/s makes the brake 15 times its nominal force at "
                "0.3 m/s (beyond any grounding, to show the whole effect)")
VISCOUS_LOW = Param("brake.viscousVelocity", 1e-3, 1.0, True, "m/s",
                    "the initial slope F_C / v_V of a logarithmic strengthening: rubber's friction rises "
                    "steeply from creep speeds (Grosch 1963, Schallamach 1963)")
LOG_KNEE = Param("brake.strengtheningVelocity", 1e-3, 0.1, True, "m/s",
                 "the speed above which it grows with log v: rubber friction rises with the logarithm of "
                 "the speed up to its adhesion maximum, at mm/s to cm/s at room temperature (Grosch 1963)")
PRESLIDING = Param("brake.preslidingLength", 1e-4, 5e-3, True, "m",
                   "shear deflection of the blocks at F_C: F_C h / (G A) for rubber of shear modulus 0.5-2 "
                   "MPa, blocks a few mm thick and a few cm^2 in contact, plus the scissor's play (figure "
                   "5.1): 0.1 to 5 mm at 300 N")
DAMPING = Param("brake.dampingTime", 0.0, 0.016, False, "s",
                "relaxation time tau_b = eta / omega of the deflected blocks: loss factor eta 0-1 (rubbers "
                "lie mostly at 0.1-0.5, damping compounds near 1) at the ~10 Hz of the piston on the "
                "blocks")

CANDIDATES = (
    Candidate("A", "Coulomb and stiction (rigid; the brake before this study)",
              "Karnopp 1985: stick state with a break-away force", (STATIC,), 16),
    Candidate("B", "Dwell-time stiction", "Rabinowicz 1951, Kato et al. 1972; Armstrong-Helouvry 1991",
              (STATIC_AGED, DWELL), 64),
    Candidate("C", "Stribeck weakening", "Stribeck 1902; Armstrong-Helouvry et al. 1994",
              (STATIC_AGED, STRIBECK), 64),
    Candidate("D", "Linear viscous strengthening", "the viscous term of the classic friction model",
              (STATIC, VISCOUS), 64),
    Candidate("E", "Logarithmic strengthening (rubber)",
              "Grosch 1963, Schallamach 1963; the direct effect of Dieterich 1979, Ruina 1983",
              (STATIC, VISCOUS_LOW, LOG_KNEE), 128),
    Candidate("F", "Pre-sliding compliance", "Dahl 1968; Canudas de Wit et al. 1995 (LuGre); Dupont et al. 2002",
              (STATIC, PRESLIDING, DAMPING), 128),
    Candidate("G", "Compliance with logarithmic strengthening", "F and E together",
              (STATIC, VISCOUS_LOW, LOG_KNEE, PRESLIDING, DAMPING), 256),
    Candidate("H", "All: dwell, Stribeck, strengthening, compliance", "B, C, E and F together",
              (STATIC_AGED, DWELL, STRIBECK, VISCOUS_LOW, LOG_KNEE, PRESLIDING, DAMPING), 256),
)
CANDIDATE_IDS = tuple(c.id for c in CANDIDATES)


def scenario_material() -> dict[str, float]:
    """The brake material the scenarios give EXP22-EXP24 and EXP24T (one material: a test
    checks that they agree)."""
    return material(scenarios.get("EXP24").plant)


def candidate(cid: str) -> Candidate:
    return next(c for c in CANDIDATES if c.id == cid)


def material(values: dict[str, float]) -> dict[str, float]:
    """Every material constant of a set (the ones it leaves out at their off value)."""
    return {k: float(values.get(k, v)) for k, v in OFF.items()}


def sobol_sets(cand: Candidate, seed: int) -> list[dict[str, float]]:
    from scipy.stats import qmc

    u = qmc.Sobol(d=len(cand.params), scramble=True, seed=seed).random(cand.samples)
    return [cand.values(row) for row in u]


# ------------------------------------------------------------------ the statements
def sliding_force_ratio(values: dict[str, float], speed: float = GROUNDING_SPEED) -> float:
    """The brake's sliding force at ``speed`` over F_C for a set (the sliding law of
    brake.rs: Stribeck part from a break-away at the static force after a long rest, linear
    or logarithmic strengthening)."""
    v = material(values)
    ratio = 1.0
    if v["brake.stribeckVelocity"] > 0:
        ratio += (max(v["brake.staticRatio"], 1.0) - 1.0) * math.exp(-(speed / v["brake.stribeckVelocity"]) ** 2)
    vv, vl = v["brake.viscousVelocity"], v["brake.strengtheningVelocity"]
    if vv > 0:
        ratio += (vl / vv) * math.log1p(speed / vl) if vl > 0 else speed / vv
    return ratio


def grounded(values: dict[str, float]) -> bool:
    return sliding_force_ratio(values) <= GROUNDING_RATIO


@dataclass
class Outcome:
    id: str
    ok: bool
    detail: str


def statement_ids() -> list[str]:
    ids = [f"{cid} {k}" for cid in CASES for k in _asserted(cid)]
    return ids + ["brake force about F_C while sliding"]


def _asserted(cid: str) -> list[str]:
    e = scenarios.get(cid).expect
    return [k for k in e if not k.startswith(checks.INFO_PREFIX) and k not in checks.AUX_KEYS]


def statements(ms: dict[str, Metrics], values: dict[str, float]) -> list[Outcome]:
    """Every statement for one set: the cases' asserted expectations by the reproduction's
    checks (on the metrics; none of these keys reads the trajectory), then the grounding."""
    out = []
    for cid in CASES:
        scn = scenarios.get(cid)
        for c in checks.check(scn, None, ms[cid], lambda other: (None, ms[other])):
            out.append(Outcome(f"{cid} {c.name}", c.ok, c.detail))
    r = sliding_force_ratio(values)
    out.append(Outcome("brake force about F_C while sliding", r <= GROUNDING_RATIO,
                       f"{r:.2f} x brake.F_C at {GROUNDING_SPEED:g} m/s (at most {GROUNDING_RATIO:g})"))
    return out


# EXP24's two statements of stability: no sustained cycle, and at rest at the end
STABILITY = ("EXP24 classification", "EXP24 at_rest_at_end")


def _distance(sid: str, rec: dict[str, Any]) -> float:
    """How far a missed statement is off (0 at its bound), for ranking sets that miss alike."""
    g = lambda k: rec[f"EXP24.{k}"]  # noqa: E731
    if sid == "EXP24 classification":
        return math.log(max(g("window_pp_mm"), 1.0) / 1.0)
    if sid == "EXP24 at_rest_at_end":
        return math.log1p(g("tail_pp_mm") / 0.1)
    if sid == "EXP24 stationary_spells_min":
        return (2 - min(g("stationary_spells") or 0, 2)) / 2
    if sid == "EXP24 final_error_less_than":
        return math.log((abs(g("final_error_mm")) + 0.01) / (abs(rec["EXP24T.final_error_mm"]) + 0.01))
    if sid == "brake force about F_C while sliding":
        return math.log(rec["sliding_ratio"] / GROUNDING_RATIO) * 5
    return 1.0


def closeness(rec: dict[str, Any], outcomes: list[Outcome]) -> float:
    """Misses, each plus how far it is off: 0.5 x the distance (capped at 4) for EXP24's two
    statements of stability, the issue's target, 0.1 x (capped at 2) for the others. The
    objective of the refinement."""
    total = 0.0
    for o in outcomes:
        if not o.ok:
            d = max(0.0, _distance(o.id, rec))
            total += 1.0 + (0.5 * min(4.0, d) if o.id in STABILITY else 0.1 * min(2.0, d))
    return total


def rank(rec: dict[str, Any]) -> tuple[float, float]:
    """EXP24's stability first (fewest of its two statements missed), then :func:`closeness`."""
    return (sum(not o.ok for o in rec["outcomes"] if o.id in STABILITY), closeness(rec, rec["outcomes"]))


# ------------------------------------------------------------------ running
def case_point(cid: str, values: dict[str, float]) -> dict[str, float]:
    """The overrides of a set for one case: its whole material (the case's ``brake.F_C``
    and gains stay as its scenario gives them)."""
    return material(values)


def reference_metrics(client=None, master: str = "native") -> Metrics:
    from pneumatic_fmu.studies.sweep.engine import run_points

    return metrics_from_row(REFERENCE, run_points(REFERENCE, [{}], client=client, master=master)[0])


def score(sets: list[dict[str, float]], rows_by_case: dict[str, list[dict]], reference: Metrics,
          cand: str, phase: str) -> list[dict[str, Any]]:
    records = []
    for i, s in enumerate(sets):
        rec: dict[str, Any] = {"candidate": cand, "phase": phase, **material(s)}
        ms, error = {REFERENCE: reference}, ""
        for cid, rows in rows_by_case.items():
            r = rows[i]
            if r.get("error"):
                error = error or f"{cid}: {r['error']}"
                continue
            rec.update({f"{cid}.{k}": r[k] for k in KEPT})
            ms[cid] = metrics_from_row(cid, r)
        rec["sliding_ratio"] = sliding_force_ratio(s)
        if error:
            rec.update(misses=math.nan, met="", error=error)
        else:
            oc = statements(ms, s)
            rec.update(misses=sum(not o.ok for o in oc), met=";".join(o.id for o in oc if o.ok), error="")
        records.append(rec)
    return records


def run_sets(sets: list[dict[str, float]], client, reference: Metrics, cand: str, phase: str,
             on_case: Callable[[str], None] | None = None, master: str = "native") -> list[dict[str, Any]]:
    """Every case for every set on the Dask ``client`` (one
    :func:`pneumatic_fmu.studies.sweep.engine.run_points` per case, on ``master``), scored."""
    from pneumatic_fmu.studies.sweep.engine import run_points

    rows_by_case = {}
    for cid in CASES:
        rows_by_case[cid] = run_points(cid, [case_point(cid, s) for s in sets], client=client, master=master)
        if on_case:
            on_case(cid)
    return score(sets, rows_by_case, reference, cand, phase)


def record_metrics(rec: dict[str, Any], reference: Metrics) -> dict[str, Metrics]:
    """The metrics of a record's cases, and EXP12's (the run's ``reference``)."""
    ms = {cid: metrics_from_row(cid, {k[len(cid) + 1:]: v for k, v in rec.items() if k.startswith(cid + ".")})
          for cid in CASES}
    return {**ms, REFERENCE: reference}


def reference_record(m: Metrics) -> dict[str, Any]:
    """EXP12's metrics as run.json keeps them."""
    return {k: getattr(m, k) for k in KEPT}


def reference_from_record(rec: dict[str, Any]) -> Metrics:
    return metrics_from_row(REFERENCE, rec)


def with_outcomes(records: list[dict[str, Any]], reference: dict[str, Any]) -> list[dict[str, Any]]:
    """``records`` with every verdict (``outcomes``) and ``misses`` recomputed from their recorded
    metrics by today's statements."""
    ref = reference_from_record(reference)
    for r in records:
        if not r.get("error"):
            r["outcomes"] = statements(record_metrics(r, ref), r)
            r["misses"] = sum(not o.ok for o in r["outcomes"])
    return records


def refine_task(plant, controller, cand_id: str, start: dict[str, float], max_evals: int,
                reference: dict[str, Any], master: str = "native") -> list[dict[str, Any]]:
    """A Dask task: Nelder-Mead (scipy) in the unit box of candidate ``cand_id`` from
    ``start``, minimising :func:`closeness`; every evaluation's record."""
    import numpy as np
    from scipy.optimize import minimize

    from pneumatic_fmu.studies.sweep.engine import RunSettings, WorkerRunner, _worker_dir

    cand = candidate(cand_id)
    ref = reference_from_record(reference)
    runners = {c: WorkerRunner(plant, controller, RunSettings(scenarios.get(c), master=master), _worker_dir()) for c in CASES}
    records: list[dict[str, Any]] = []

    def to_unit(p: Param, v: float) -> float:
        return math.log(v / p.low) / math.log(p.high / p.low) if p.log else (v - p.low) / (p.high - p.low)

    def f(u):
        u = np.clip(u, 0.0, 1.0)
        values = cand.values(u)
        rows = {c: [r.run(0, case_point(c, values))] for c, r in runners.items()}
        rec = score([values], rows, ref, cand_id, "refine")[0]
        records.append(rec)
        if rec["error"]:
            return 1e3
        return closeness(rec, statements(record_metrics(rec, ref), values))

    u0 = np.array([min(1.0, max(0.0, to_unit(p, start[p.name]))) for p in cand.params])
    simplex = [u0] + [np.where(np.arange(len(u0)) == i, u0 + (0.1 if u0[i] < 0.9 else -0.1), u0)
                      for i in range(len(u0))]
    try:
        minimize(f, u0, method="Nelder-Mead",
                 options={"maxfev": max_evals, "initial_simplex": np.array(simplex), "xatol": 1e-3, "fatol": 1e-3})
    finally:
        for r in runners.values():
            r.close()
    return records


def refine(client, starts: list[tuple[str, dict[str, float]]], max_evals: int,
           reference: dict[str, Any], master: str = "native") -> list[list[dict[str, Any]]]:
    """One refinement task per (candidate, start) on the cluster (on ``master``); their records in order."""
    from pneumatic_fmu.core import paths
    from pneumatic_fmu.masters.registry import available_master
    from pneumatic_fmu.studies.sweep.engine import FmuFile

    master = available_master(master)

    pf, cf = client.scatter([FmuFile.read(paths.plant_fmu()), FmuFile.read(paths.controller_fmu())],
                            broadcast=True, hash=False)
    futures = [client.submit(refine_task, pf, cf, c, s, max_evals, reference, master, pure=False) for c, s in starts]
    return [f.result() for f in futures]


def best(records: list[dict[str, Any]], cand: str | None = None, grounded_only: bool = False) -> dict | None:
    pool = [r for r in records if not r.get("error") and (cand is None or r["candidate"] == cand)
            and (not grounded_only or r["sliding_ratio"] <= GROUNDING_RATIO)]
    return min(pool, key=rank) if pool else None


def timed(fn, *a, **kw):
    t0 = time.perf_counter()
    out = fn(*a, **kw)
    return out, time.perf_counter() - t0
