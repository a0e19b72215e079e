"""docs/calibration.md and its plots, generated from the recorded calibration data.

Reads ``samples.parquet`` (one record per evaluated parameter set), ``verification.json``
(the defaults and the best set on every scenario) and ``run.json`` (counts, times) written
by :mod:`pneumatic_fmu.studies.calibration.cli`, and writes the document and ``front_*.png`` /
``stroke.png`` next to the data. Every number in the document comes from those files.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from pneumatic_fmu.core import scenarios  # noqa: E402
from . import study  # noqa: E402

# the quantities of the fronts and the sensitivity table: (column, label, log axis)
QUANTITIES = (
    ("SIM18.window_pp_mm", "SIM18 p-p (mm)", True),
    ("SIM14.window_pp_mm", "SIM14 p-p (mm)", True),
    ("SIM15.window_pp_mm", "SIM15 p-p (mm)", True),
    ("EXP9.window_pp_mm", "EXP9 p-p (mm)", True),
    ("EXP10.window_pp_mm", "EXP10 p-p (mm)", True),
    ("EXP24.window_pp_mm", "EXP24 p-p (mm)", True),
    ("EXP1.stroke_time_s", "EXP1 stroke (s)", False),
    ("misses", "statements missed", False),
)


# why a set that improves on the defaults without meeting everything is not adopted (a decision,
# written here rather than derived; the numbers it rests on are in the sections below)
NOT_ADOPTED = (
    "it leaves SIM18 unstable, EXP24 cycling and the stroke slow, the three misses the issue is about; "
    "it moves values Table 4.2 or the controller's scheme 4 plant model take as given (the 30 ms first "
    "dead time of Table 4.2; b, the dead volumes, F_static and the 10 ms switching delay that "
    "`scheme4.model.*` and `scheme4.valve.*` mirror) and uses both model changes; and as defaults it "
    "would change every generated study built on them (precision, maps, tuning, the recorded thesis "
    "valve commands) for two amplitude statements. It is the recommended starting point once scheme "
    "4's plant model follows it.")


def load_records(data: Path) -> list[dict]:
    """The recorded sets, with ``misses`` and ``objective`` recomputed from their recorded
    metrics by today's statement definitions (the stored columns are what the search saw)."""
    import pyarrow.parquet as pq

    records = pq.read_table(data / "samples.parquet").to_pylist()
    for r in records:
        if not r.get("error"):
            oc = outcomes(r)
            r["misses"], r["objective"] = sum(not o.ok for o in oc), study.objective(oc)
    return records


def load(data: Path) -> tuple[list[dict], dict, dict]:
    ver = json.loads((data / "verification.json").read_text())
    info = json.loads((data / "run.json").read_text())
    return load_records(data), ver, info


def good(records: list[dict]) -> list[dict]:
    return [r for r in records if not r.get("error")]


def best_record(records: list[dict]) -> dict:
    return min(good(records), key=lambda r: (r["misses"], r["objective"]))


def best_adoptable(records: list[dict]) -> dict | None:
    """The best set that meets every search statement today's defaults meet and more of them
    (None if no evaluated set does)."""
    default = next(r for r in records if r["phase"] == "default")
    kept = {o.id for o in outcomes(default) if o.ok}
    better = [r for r in good(records) if r["misses"] < default["misses"]
              and kept <= {o.id for o in outcomes(r) if o.ok}]
    return min(better, key=lambda r: (r["misses"], r["objective"])) if better else None


def outcomes(rec: dict) -> list[study.Outcome]:
    """The statements of one recorded set, re-evaluated from its recorded metrics (kept with
    the record)."""
    if "_outcomes" not in rec:
        rec["_outcomes"] = study.evaluate({c: study.metrics_from_row(c, rec) for c in study.SEARCH_CASES})
    return rec["_outcomes"]


def met_matrix(records: list[dict]) -> tuple[list[str], np.ndarray]:
    """Statement ids and a (sets x statements) boolean array of which each set meets."""
    recs = good(records)
    first = outcomes(recs[0])
    ids = [o.id for o in first]
    m = np.zeros((len(recs), len(ids)), dtype=bool)
    for i, r in enumerate(recs):
        m[i] = [o.ok for o in outcomes(r)]
    return ids, m


def conflicts(ids: list[str], met: np.ndarray, focus: list[str]) -> list[tuple[str, str, int, int, int]]:
    """Pairs (a, b) of ``focus`` statements each met by some sets but never together:
    (a, b, sets meeting a, sets meeting b, sets meeting both = 0)."""
    out = []
    for i, a in enumerate(focus):
        for b in focus[i + 1:]:
            ia, ib = ids.index(a), ids.index(b)
            na, nb, nab = int(met[:, ia].sum()), int(met[:, ib].sum()), int((met[:, ia] & met[:, ib]).sum())
            out.append((a, b, na, nb, nab))
    return out


LOG_FLOOR = 1e-3  # mm


def _band_distance(v: float, lo: float, hi: float) -> float:
    """Log distance of v > 0 to [lo, hi] (lo <= 0: only the upper bound)."""
    return max(0.0, math.log(v / hi), math.log(lo / v) if lo > 0 else 0.0)


def pareto(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Indices of the points no other point beats in both x and y (both minimised), by x."""
    order = np.argsort(x, kind="stable")
    front, best_y = [], math.inf
    for i in order:
        if y[i] < best_y:
            front.append(i)
            best_y = y[i]
    return np.array(front, dtype=int)


def _col(recs, name):
    return np.array([np.nan if r.get(name) is None else float(r[name]) for r in recs])


def spearman_table(records: list[dict]) -> list[tuple[str, list[float]]]:
    from scipy.stats import spearmanr

    recs = [r for r in good(records) if r["phase"] == "sobol"]
    rows = []
    for p in study.PARAMETERS:
        x = _col(recs, p.id)
        rhos = []
        for q, _, _ in QUANTITIES:
            y = _col(recs, q)
            ok = ~np.isnan(y)
            rho = spearmanr(x[ok], y[ok]).statistic if ok.sum() > 3 and np.ptp(x[ok]) > 0 else math.nan
            rhos.append(float(rho))
        rows.append((p.id, rhos))
    rows.sort(key=lambda r: -np.nanmax(np.abs(r[1])) if not all(math.isnan(v) for v in r[1]) else 0)
    return rows


def analysis(recs: list[dict]) -> list[str]:
    """The numbers behind each conflict, from the evaluated sets."""
    out = []

    def ratio_line(a, b, a_band, b_band, why):
        x, y = _col(recs, f"{a}.window_pp_mm"), _col(recs, f"{b}.window_pp_mm")
        ok = (x >= 1.0) & (y >= 1.0)
        r = y[ok] / x[ok]
        need = b_band[0] / a_band[1]
        both = int(((x >= a_band[0]) & (x <= a_band[1]) & (y >= b_band[0]) & (y <= b_band[1])).sum())
        out.append(f"{b} against {a} ({why}): {b}'s p-p / {a}'s over the {int(ok.sum())} sets where both "
                   f"cycle is {np.min(r):.2f} to {np.max(r):.2f} (median {np.median(r):.2f}); both in their "
                   f"bands needs at least {need:.2f}; {both} sets have both.")

    ratio_line("SIM14", "EXP9", (1.4, 2.6), (2.8, 5.2),
               "the same scheme-2 controller, tau_c 500 ms, K_sw 0.15 against 0.16: the thesis's simulation "
               "reports 2 mm, its rig 4 mm")
    ratio_line("SIM15", "EXP10", (2.1, 3.9), (4.9, 9.1), "tau_c 200 ms in the simulation, 130 ms on the rig")
    pp18 = _col(recs, "SIM18.window_pp_mm")
    settled = pp18 < 1.0
    if settled.any():
        sd, ds = _col(recs, "valve.switchDelay"), _col(recs, "delayToSupply")
        mean = (sd + ds) / 2
        lim = {c: np.nanmax(_col(recs, f"{c}.window_pp_mm")[settled]) for c in ("SIM14", "SIM15", "EXP9", "EXP10")}
        out.append(f"SIM18 settles in {int(settled.sum())} sets; the mean of the two later-switch delays is "
                   f"{np.median(mean[settled]) * 1e3:.1f} ms in those (median) against {np.median(mean[~settled]) * 1e3:.1f} ms "
                   "in the others. In the sets where SIM18 settles the largest limit cycles are "
                   + ", ".join(f"{c} {v:.2f} mm" for c, v in lim.items())
                   + ": what lets SIM18 settle also shrinks the scheme-2 cycles below the 4 and 7 mm of the rig.")
    else:
        out.append(f"SIM18 settles in none of the sets (smallest p-p {np.nanmin(pp18):.2f} mm).")
    pp24 = _col(recs, "EXP24.window_pp_mm")
    cls24 = [r.get("EXP24.classification") for r in recs]
    calm = [i for i, c in enumerate(cls24) if c not in ("limit_cycle", "unstable")]
    fe24, fe23 = np.abs(_col(recs, "EXP24.final_error_mm")), np.abs(_col(recs, "EXP23.final_error_mm"))
    out.append(f"EXP24 (300 N brake, tau_c 1 ms, K_p 3e-9) keeps a sustained cycle in {len(recs) - len(calm)} of "
               f"{len(recs)} sets (smallest p-p {np.nanmin(pp24):.2f} mm); its |final error| is below EXP23's in "
               f"{int((fe24 < fe23).sum())} sets.")
    return out


def _front_plot(recs, xq, yq, xbox, ybox, colour, path: Path, title: str, mark: dict[str, dict]):
    x, y, c = _col(recs, xq[0]), _col(recs, yq[0]), _col(recs, colour.id)
    ok = ~(np.isnan(x) | np.isnan(y))
    # on a log axis a p-p of 0 (settled at rest) is drawn at the floor
    if xq[2]:
        x = np.maximum(x, LOG_FLOOR)
    if yq[2]:
        y = np.maximum(y, LOG_FLOOR)
    fig, ax = plt.subplots(figsize=(7.5, 5.2))
    sc = ax.scatter(x[ok], y[ok], c=c[ok], s=9, cmap="viridis", alpha=0.8)
    fig.colorbar(sc, ax=ax, label=f"{colour.id} ({colour.unit})")
    ax.axvspan(max(xbox[0], LOG_FLOOR), xbox[1], color="tab:green", alpha=0.12, lw=0)
    ax.axhspan(max(ybox[0], LOG_FLOOR), ybox[1], color="tab:blue", alpha=0.10, lw=0)
    # the front: distance to each box, both minimised
    dx = np.array([_band_distance(v, *xbox) for v in x[ok]])
    dy = np.array([_band_distance(v, *ybox) for v in y[ok]])
    f = pareto(dx, dy)
    xs, ys = x[ok][f], y[ok][f]
    order = np.argsort(xs)
    ax.plot(xs[order], ys[order], "r.-", lw=1, ms=6, label="front (closest to both targets)")
    for label, r in mark.items():
        ax.plot([max(r[xq[0]], LOG_FLOOR)], [max(r[yq[0]], LOG_FLOOR)], marker="*", ms=14, ls="", label=label,
                color={"today's defaults": "black", "best set": "tab:red"}.get(label, "tab:orange"), mec="white")
    if xq[2]:
        ax.set_xscale("log")
    if yq[2]:
        ax.set_yscale("log")
    ax.set_xlabel(xq[1] + f"; green band: target {xbox[0]:g}-{xbox[1]:g}")
    ax.set_ylabel(yq[1] + (f"; blue band: target < {ybox[1]:g}" if ybox[0] <= 0 else
                           f"; blue band: target {ybox[0]:g}-{ybox[1]:g}"))
    ax.set_title(title + f"\n{int(ok.sum())} sets; a p-p below {LOG_FLOOR:g} mm is drawn at {LOG_FLOOR:g}", fontsize=10)
    ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _q(name):
    return next(q for q in QUANTITIES if q[0] == name)


def _param(pid):
    return next(p for p in study.PARAMETERS if p.id == pid)


def _name(c: dict) -> str:
    """A verified statement's name: ``case `key` `` for an expectation, the id for a target."""
    return c["name"] if c["name"].startswith(c["case"] + " ") else f"{c['case']} `{c['name']}`"


def _fmt(v: Any) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def write(data: Path, doc: Path) -> Path:
    records, ver, info = load(data)
    recs = good(records)
    default = next(r for r in records if r["phase"] == "default")
    best = best_record(records)
    ids, met = met_matrix(records)
    n_sets = len(recs)
    fig_dir = data
    rel = Path(data.resolve().relative_to(doc.resolve().parent)) if data.resolve().is_relative_to(
        doc.resolve().parent) else data.resolve()
    marks = {"today's defaults": default, "best set": best}
    adoptable = best_adoptable(records)
    if adoptable is not None and adoptable is not best:
        marks["best set keeping all of today's"] = adoptable

    _front_plot(recs, _q("SIM14.window_pp_mm"), _q("SIM18.window_pp_mm"), (1.4, 2.6), (0.0, 1.0),
                _param("valve.switchDelay"), fig_dir / "front_sim18_sim14.png",
                "SIM18 must settle (p-p < 1 mm), SIM14 keep a 2 mm +-30 % cycle", marks)
    _front_plot(recs, _q("EXP9.window_pp_mm"), _q("SIM18.window_pp_mm"), (2.8, 5.2), (0.0, 1.0),
                _param("delayToSupply"), fig_dir / "front_sim18_exp9.png",
                "SIM18 must settle, EXP9 keep a 4 mm +-30 % cycle", marks)
    _front_plot(recs, _q("SIM14.window_pp_mm"), _q("EXP24.window_pp_mm"), (1.4, 2.6), (0.0, 1.0),
                _param("friction.C_FV_decayRate"), fig_dir / "front_exp24_sim14.png",
                "EXP24 without a sustained cycle (p-p < 1 mm) against SIM14's 2 mm cycle", marks)
    strokes = _col(recs, "EXP1.stroke_time_s")
    fig, ax = plt.subplots(figsize=(7, 3.6))
    ax.hist(strokes[~np.isnan(strokes)], bins=40, color="tab:gray")
    ax.axvspan(0.85, 1.2, color="tab:green", alpha=0.15, label="target 0.85-1.2 s")
    ax.axvline(default["EXP1.stroke_time_s"], color="k", label="today's defaults")
    ax.set_xlabel("EXP1 open-loop stroke time (s)")
    ax.set_ylabel("parameter sets")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(fig_dir / "stroke.png", dpi=110)
    plt.close(fig)

    def count(v):
        e = sum(c["ok"] for c in v["checks"])
        return e, len(v["checks"]), e + sum(t["ok"] for t in v["targets"]), len(v["checks"]) + len(v["targets"])

    def broken(v):
        """Statements today's defaults meet and ``v`` does not."""
        d = ver["default"]
        return [c for c, o in zip(v["checks"] + v["targets"], d["checks"] + d["targets"]) if o["ok"] and not c["ok"]]

    columns = [("today's defaults", "default"), ("best set", "best")] + (
        [("best set keeping all of today's", "adoptable")] if "adoptable" in ver else [])
    vd = ver["default"]
    exp_d, n_exp, all_d, n_all = count(vd)
    adopt = ver.get("adoptable", ver["best"])
    adopt_ok = not broken(adopt) and count(adopt)[2] > all_d
    adopted = adopt_ok and all(abs(adopt["values"][p.id] - p.default) <= 1e-12 * max(1.0, abs(p.default))
                               for p in study.PARAMETERS)

    L: list[str] = []
    w = L.append
    w("# Calibration of the plant parameters the thesis does not give")
    w("")
    w(f"Generated by `scripts/calibrate` on {_dt.date.today().isoformat()} from the records in "
      f"`{rel}/` (do not edit by hand; `scripts/pneumatic-fmu docs calibration` rewrites it from them).")
    w("")
    w("## Result")
    w("")
    for label, key in columns:
        v = ver[key]
        e, ne, a, na = count(v)
        br = broken(v) if key != "default" else []
        w(f"* {label[0].upper() + label[1:]}: **{e} of {ne}** reproduction expectations, **{a} of {na}** statements "
          f"with the {len(v['targets'])} calibration targets" + (
              ("; breaks " + "; ".join(_name(c) + f" ({c['detail']})" for c in br)) if br else "") + ".")
    if adopted:
        verdict = ("the defaults are the calibrated set (it meets more statements and breaks none of those the "
                   "previous defaults met).")
    elif adopt_ok:
        verdict = (f"the {columns[-1][0]} meets more statements without breaking any, but not all of them, "
                   "and the issue leaves a partial improvement to judgement. Not adopted because " + NOT_ADOPTED)
    else:
        verdict = ("no evaluated set meets more statements than today's defaults without breaking one they "
                   "meet, so the defaults stay as they are; the sections below show which statements "
                   "cannot be met together.")
    w(f"* Adopted as the plant's defaults: **{'yes' if adopted else 'no'}**: {verdict}")
    w("")
    w("## The parameters and their ranges")
    w("")
    w("The values Table 4.2 gives (mass, areas, orifice areas, friction coefficients, n, supply) are "
      "held; the search covers the ones the thesis leaves open. Two of them are model changes the "
      "thesis's own discussion suggests, each a plant parameter whose default keeps the model as it "
      "was bit for bit (`valve.supplyDelayOffset` = 0, `friction.C_FV_decayRate` = 0). A value is "
      "applied to a scenario only where the scenario sets none itself (SIM1-SIM12 keep their Table "
      "3.2-3.4 dead times and friction).")
    w("")
    w("| value | sets | range | scale | today | best set | " + ("best keeping today's | " if adoptable else "")
      + "source of the range |")
    w("|---|---|---|---|---|---|" + ("---|" if adoptable else "") + "---|")
    sets_of = {"V_dead": "`" + "`, `".join(study.DEAD_VOLUMES) + "`", "delayToSupply":
               "`valve.supplyDelayOffset` = this - `valve.switchDelay`", "brakeStaticRatio":
               "`brake.staticRatio` in EXP22-24 (rigid brake)"}
    for p in study.PARAMETERS:
        w(f"| {p.id} | {sets_of.get(p.id, '`' + p.id + '`')} | {p.low:g} - {p.high:g} {p.unit} | "
          f"{'log' if p.log else 'linear'} | {p.default:g} | {best[p.id]:.4g} | "
          + (f"{adoptable[p.id]:.4g} | " if adoptable else "") + f"{p.source} |")
    w("")
    w("## The objective")
    w("")
    w(f"The search runs {len(study.SEARCH_CASES)} cases per set: {', '.join(study.SEARCH_CASES)} (the misses, "
      "the cases their expectations compare with, and anchors that pass today and could break). "
      f"A set is scored on {len(ids)} statements: every asserted `[expect]` key of those cases, "
      "judged by the reproduction's own checks (`python/pneumatic_fmu/studies/reproduction/checks.py`), and these targets of the "
      "issue, which the reproduction does not assert:")
    w("")
    w("| target | statement | thesis |")
    w("|---|---|---|")
    for t in study.TARGETS:
        w(f"| {t.id} | {t.text.replace('|', chr(92) + '|')} | {t.source} |")
    w("")
    w("Objective = statements missed + 0.1 x the sum of how far each missed one is off (a log ratio "
      "to its band or bound, capped at 2), so that among sets missing as many statements the closer "
      "one ranks first. The best set is the one with the fewest misses, then the lowest objective, "
      "of all evaluated sets; it is then run on all scenarios with the report's checks.")
    w("")
    w("## Runs and compute")
    w("")
    n_sob = sum(1 for r in records if r["phase"] == "sobol")
    n_ref = sum(1 for r in records if r["phase"] == "refine")
    w(f"* Global: {n_sob} scrambled Sobol points (`scipy.stats.qmc.Sobol`, seed {info['seed']}) x "
      f"{len(study.SEARCH_CASES)} cases = {n_sob * len(study.SEARCH_CASES)} runs in {info['search_s'] / 60:.1f} min "
      f"on a dask.distributed LocalCluster of {info['workers']} single-thread workers (`nice`, on a "
      "2-core machine shared with other work), through `pneumatic_fmu.studies.sweep.engine.run_points`.")
    w(f"* Local: Nelder-Mead (`scipy.optimize.minimize`) in the unit box from the {info['refine_starts']} "
      f"best points, one Dask task each: {n_ref} evaluations x {len(study.SEARCH_CASES)} cases = "
      f"{n_ref * len(study.SEARCH_CASES)} runs in {info['refine_s'] / 60:.1f} min.")
    n_keep = sum(1 for r in records if r["phase"] == "refine-keep")
    if "refine_keep_starts" in info:
        w(f"* Local, keeping today's statements: Nelder-Mead from the {info['refine_keep_starts']} sets that lose "
          f"fewest of the statements today's defaults meet, each lost one adding {study.KEEP_PENALTY:g} to the "
          f"objective: {n_keep} evaluations x {len(study.SEARCH_CASES)} cases = {n_keep * len(study.SEARCH_CASES)} runs in "
          f"{info['refine_keep_s'] / 60:.1f} min.")
    w(f"* Verification: {len(ver)} sets on all {info['verify_runs'] // len(ver)} scenarios "
      f"({info['verify_runs']} runs, {info['verify_s']:.0f} s). Total wall time {info['wall_s'] / 60:.1f} min; "
      f"{n_sets} sets evaluated without error ({len(records) - n_sets} failed).")
    w("")
    w("Rerun: `scripts/calibrate` (the whole study), `scripts/calibrate --resume` (the keeping refinement and "
      "the verification on the records), `scripts/pneumatic-fmu docs calibration` (this document from the records); "
      "`scripts/calibrate --samples 8 --refine 1 --refine-keep 1 --refine-evals 4 --data DIR --doc DIR/c.md` "
      "is a small study.")
    w("")
    w("## Every statement, before and after")
    w("")
    w("Each set on all scenarios, judged by the reproduction report's checks, then the targets.")
    w("")
    w("| case | statement | " + " | ".join(label for label, _ in columns) + " |")
    w("|---|---|" + "---|" * len(columns))
    mark = lambda c: ("pass" if c["ok"] else "**FAIL**") + ": " + c["detail"].replace("|", "\\|")  # noqa: E731
    rows = [ver[key]["checks"] + ver[key]["targets"] for _, key in columns]
    for cells in zip(*rows):
        w(f"| {cells[0]['case']} | {cells[0]['name']} | " + " | ".join(mark(c) for c in cells) + " |")
    w("")
    for label, key in columns[1:]:
        w(f"Open-loop stroke times (s), today -> {label}: " + ", ".join(
            f"{c} {_fmt(vd['open_loop_strokes'][c])} -> {_fmt(ver[key]['open_loop_strokes'][c])}"
            for c in vd["open_loop_strokes"] if vd["open_loop_strokes"][c] is not None) + ".")
        w("")
    w("## Which statements conflict")
    w("")
    focus = [t.id for t in study.TARGETS] + [i for i in ids if i.startswith("SIM18")]
    focus += [i for i in ids if i.startswith(("SIM14 class", "SIM15 class", "EXP9 class", "EXP9 pp_mm"))]
    pairs = conflicts(ids, met, focus)
    never = [f for f in focus if met[:, ids.index(f)].sum() == 0]
    w(f"Of the {n_sets} evaluated sets (Sobol, refinement and the defaults), how many meet each "
      "statement alone and together. A pair that each is met by some sets but never both is a "
      "conflict within these ranges; a statement met by none cannot be met by any of them.")
    w("")
    if never:
        w("Met by no set at all: " + "; ".join(f"**{f}**" for f in never) + ".")
        w("")
    w("| statement a | statement b | sets meeting a | sets meeting b | both |")
    w("|---|---|---|---|---|")
    for a, b, na, nb, nab in pairs:
        if na and nb and (nab == 0 or nab < 0.05 * min(na, nb)):
            w(f"| {a} | {b} | {na} | {nb} | {'**0**' if nab == 0 else nab} |")
    w("")
    for line in analysis(recs):
        w(f"* {line}")
    gains = [(label, ver[key]["exp24_table_gains"]) for label, key in columns if ver[key].get("exp24_table_gains")]
    if gains:
        w("* EXP24 read with the gains Table 5.1 prints for it (tau_c 32 ms, K_p 92e-9, where the scenario takes "
          "section 5.7's 1 ms, 3e-9) stops cycling but misses the other EXP24 statements: " + "; ".join(
              f"{label}: {g['classification']}, p-p {g['window_pp_mm']:.2f} mm, final error "
              f"{g['final_error_mm']:+.2f} mm, {g['stationary_spells']} stationary spell(s)" for label, g in gains)
          + " (EXP24 must also end closer to the target than EXP23 and show at least 2 stationary spells).")
    w("")
    w("![SIM18 against SIM14](" + f"{rel}/front_sim18_sim14.png)")
    w("")
    w("![SIM18 against EXP9](" + f"{rel}/front_sim18_exp9.png)")
    w("")
    w("![EXP24 against SIM14](" + f"{rel}/front_exp24_sim14.png)")
    w("")
    w("![EXP1 stroke](" + f"{rel}/stroke.png)")
    w("")
    w(f"Fastest EXP1 stroke of any set: {np.nanmin(strokes):.3f} s (today {default['EXP1.stroke_time_s']:.3f} s). "
      "With the exhaust path choked, the piston speed at which the exhausting chamber's pressure stays "
      "constant is K A_O2 R sqrt(T) / A = 0.315 m/s for the Table 4.2 values, whatever b, dead volume or "
      "friction; 300 mm at that speed alone take 0.95 s, before the chamber has blown down to the "
      "running pressure and the piston has accelerated.")
    w("")
    w("## Sensitivity")
    w("")
    w("Spearman rank correlation of each value with each quantity over the Sobol points (all values "
      "varied together; |rho| near 1: that value alone orders the quantity). Sorted by the largest |rho|.")
    w("")
    w("| value | " + " | ".join(q[1] for q in QUANTITIES) + " |")
    w("|---|" + "---|" * len(QUANTITIES))
    for pid, rhos in spearman_table(records):
        w(f"| {pid} | " + " | ".join("-" if math.isnan(r) else (f"**{r:+.2f}**" if abs(r) >= 0.3 else f"{r:+.2f}")
                                      for r in rhos) + " |")
    w("")
    doc.parent.mkdir(parents=True, exist_ok=True)
    doc.write_text("\n".join(L))
    return doc
