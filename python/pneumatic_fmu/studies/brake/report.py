"""docs/brake.md and its figures, generated from the recorded brake study.

Reads ``samples.parquet`` (one record per evaluated set) and ``run.json`` (counts, times)
written by :mod:`pneumatic_fmu.studies.brake.cli`. Every number of the document comes from those files; the
verdicts are recomputed from the recorded metrics by today's statements. The figures of
trajectories come from live runs of the sets they show (deterministic: the same FMUs give
the same curves).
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

from pneumatic_fmu.core import scenarios  # noqa: E402
from . import study as B  # noqa: E402
from .text import SHORT, UNIT_SCALE, values_text  # noqa: E402

EXP24_KEYS = ("classification", "at_rest_at_end", "stationary_spells_min", "final_error_less_than", "worse_than")


# ------------------------------------------------------------------ records
def load(data: Path) -> tuple[list[dict], dict]:
    import pyarrow.parquet as pq

    info = json.loads((data / "run.json").read_text())
    return B.with_outcomes(pq.read_table(data / "samples.parquet").to_pylist(), info["reference"]), info


def good(records: list[dict]) -> list[dict]:
    return [r for r in records if not r.get("error")]


def phase(records: list[dict], name: str) -> dict:
    return next(r for r in records if r["phase"] == name)


def met(rec: dict, sid: str) -> bool:
    return next(o.ok for o in rec["outcomes"] if o.id == sid)


def exp24_ok(rec: dict) -> bool:
    return all(o.ok for o in rec["outcomes"] if o.id.startswith("EXP24 "))


def _f(v, spec=".2f") -> str:
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, spec)


def case_row(rec: dict, cid: str) -> str:
    g = lambda k: rec.get(f"{cid}.{k}")  # noqa: E731
    return (f"{_f(g('settle_time_s'), '.3f')} | {_f(g('final_error_mm'), '+.2f')} | {_f(g('window_pp_mm'))} | "
            f"{_f(g('tail_pp_mm'))} | {g('stationary_spells')} | {_f(g('t90_s'), '.3f')}")


# ------------------------------------------------------------------ figures
def _pp_figure(records: list[dict], path: Path) -> None:
    today = phase(records, "today")["EXP24.window_pp_mm"]
    fig, axes = plt.subplots(2, 4, figsize=(13, 6), sharey=True)
    for ax, cand in zip(axes.flat, B.CANDIDATES):
        rs = [r for r in good(records) if r["candidate"] == cand.id]
        p = cand.params[-1] if len(cand.params) < 3 else next(q for q in cand.params if q.name == "brake.preslidingLength"
                                                               or q is cand.params[-1])
        scale, unit = UNIT_SCALE.get(p.name, (1.0, "1"))
        for grounded, colour, label in ((True, "tab:blue", "grounded"), (False, "tab:red", "brake > 1.5 F_C at 0.1 m/s")):
            sel = [r for r in rs if (r["sliding_ratio"] <= B.GROUNDING_RATIO) == grounded]
            ax.scatter([r[p.name] * scale for r in sel], [max(r["EXP24.window_pp_mm"], 1e-3) for r in sel], s=9,
                       c=colour, label=label, alpha=0.7)
        ax.axhline(1.0, color="k", lw=0.8)
        ax.axhline(today, color="grey", lw=0.8, ls="--")
        ax.set_xscale("log" if p.log else "linear")
        ax.set_yscale("log")
        ax.set_title(f"{cand.id}: {cand.title}", fontsize=8)
        ax.set_xlabel(f"{p.name} ({unit})", fontsize=8)
    axes[0, 0].set_ylabel("EXP24 p-p, last 1 s (mm)")
    axes[1, 0].set_ylabel("EXP24 p-p, last 1 s (mm)")
    axes[0, 0].legend(fontsize=7, loc="lower left")
    fig.suptitle("EXP24 without a sustained cycle needs p-p < 1 mm (solid); today's brake: dashed", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _runs(values: dict[str, float], cases) -> dict[str, Any]:
    from pneumatic_fmu.masters import runner

    return {cid: runner.run(cid, overrides=B.material(values) if cid != B.REFERENCE else None)[0] for cid in cases}


def _trajectory_figures(shown: list[tuple[str, dict]], data: Path) -> None:
    runs = [(label, _runs(rec, ("EXP12", *B.CASES))) for label, rec in shown]
    fig, axes = plt.subplots(1, len(runs), figsize=(6 * len(runs), 4.2), sharey=True, squeeze=False)
    for ax, (label, rs) in zip(axes[0], runs):
        for cid, style in (("EXP12", "k"), ("EXP22", "tab:green"), ("EXP23", "tab:orange"), ("EXP24", "tab:red"),
                           ("EXP24T", "tab:purple")):
            r = rs[cid]
            ax.plot(r.t, r.x * 1e3, "--" if cid == "EXP12" else "-", color="k" if cid == "EXP12" else style,
                    lw=1.0, label=cid)
        ax.axhline(130.0, color="grey", lw=0.6)
        ax.set_title(label, fontsize=9)
        ax.set_xlabel("time (s)")
        ax.set_ylim(20, 160)
    axes[0, 0].set_ylabel("piston position (mm)")
    axes[0, 0].legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(data / "position.png", dpi=90)
    plt.close(fig)

    fig, axes = plt.subplots(1, len(runs), figsize=(6 * len(runs), 4.2), sharey=True, squeeze=False)
    for ax, (label, rs) in zip(axes[0], runs):
        for cid, colour in (("EXP23", "tab:orange"), ("EXP24", "tab:red")):
            r = rs[cid]
            ax.plot(r.columns["piston.v"], r.columns["piston.F_friction"], ".", ms=1.5, color=colour, label=cid)
        ax.axhline(0.0, color="grey", lw=0.6)
        ax.axvline(0.0, color="grey", lw=0.6)
        ax.set_title(label, fontsize=9)
        ax.set_xlabel("piston velocity (m/s)")
    axes[0, 0].set_ylabel("friction force, actuator and brake (N)")
    axes[0, 0].legend(fontsize=8, markerscale=6)
    fig.tight_layout()
    fig.savefig(data / "phase.png", dpi=90)
    plt.close(fig)


# ------------------------------------------------------------------ the document
def write(data: Path, doc: Path, figures: bool = True) -> Path:
    records, info = load(data)
    doc.write_text("\n".join(lines(records, info, data, doc)) + "\n")
    if figures:
        _pp_figure(records, data / "exp24_pp.png")
        _trajectory_figures(shown_sets(records), data)
    return doc


def shown_sets(records: list[dict]) -> list[tuple[str, dict]]:
    today, scn = phase(records, "today"), phase(records, "scenario")
    shown = [("today's brake: rigid, static 1.2 x sliding", today)]
    if B.material(scn) != B.material(today):
        shown.append((f"the scenarios' brake: {values_text(scn)}", scn))
    best_any = B.best(records)
    if B.material(best_any) not in (B.material(r) for _, r in shown):
        shown.append((f"best set ({best_any['candidate']}): {values_text(best_any)}", best_any))
    return shown


def lines(records: list[dict], info: dict, data: Path, doc: Path) -> list[str]:
    from . import text as brake_text

    rel = data.name if data.parent == doc.parent else str(data)
    today, scn = phase(records, "today"), phase(records, "scenario")
    sobol = [r for r in good(records) if r["phase"] == "sobol"]
    ids = B.statement_ids()
    out = [
        "# The friction brake of section 5.7: which structure reproduces EXP22-EXP24",
        "",
        f"Generated by `scripts/brake` on {_dt.date.today().isoformat()} from the records in `{rel}/` (do not edit "
        "by hand; `scripts/pneumatic-fmu docs brake` rewrites it from them).",
        "",
    ]
    out += brake_text.result(records, today, scn, sobol, ids)
    out += ["## Before and after", "",
            "Each case with today's brake (rigid, static 1.2 x sliding, as before this study) and with the brake "
            "the scenarios now give it. Settle: last entry into +-1 mm; p-p over the last 1 s and 0.3 s; spells: "
            "stuck spells of 20 ms or more within 20 mm of the target.", "",
            "| case | brake | settle (s) | final error (mm) | p-p 1 s (mm) | p-p 0.3 s (mm) | spells | t90 (s) |",
            "|---|---|---|---|---|---|---|---|"]
    for cid in B.CASES:
        for label, rec in (("today", today), ("scenarios", scn)):
            out.append(f"| {cid} | {label} | {case_row(rec, cid)} |")
    out += ["", f"![positions](brake/position.png)", "",
            "Position against time of EXP22, EXP23, EXP24 and EXP24T beside EXP12 (dashed), for the brakes of "
            "the table above and the best set of the search.", ""]
    out += brake_text.model_section()
    out += candidates_table(records)
    out += statement_matrix(records, ids)
    out += best_table(records, ids)
    out += ranges_table()
    out += ["![EXP24 p-p](brake/exp24_pp.png)", "",
            "EXP24's p-p over the last 1 s for every set of every candidate against one of its parameters "
            "(red: the brake's sliding force at 0.1 m/s above 1.5 x brake.F_C, not grounded).", "",
            "![phase](brake/phase.png)", "",
            "Friction force (actuator and brake, `piston.F_friction`) against velocity in EXP23 and EXP24, one "
            "point per millisecond, for the brakes of the position figure.", ""]
    out += brake_text.mechanism(records, today, scn)
    out += brake_text.rig(records)
    out += runs_section(info, records)
    return out


def candidates_table(records: list[dict]) -> list[str]:
    out = ["## The candidates", "",
           "Each candidate is the brake with some of its material constants switched on (the others off), "
           "every set a scrambled Sobol point (`scipy.stats.qmc.Sobol`) of its box; the ranges and their sources "
           "are in the last table. Grounded: the brake's sliding force at 0.1 m/s at most 1.5 x brake.F_C. "
           "EXP24 columns count the sets that meet each of its statements.", "",
           "| | structure | literature | parameters | sets | grounded | fewest misses (grounded) | EXP24 p-p 1 s, "
           "least (grounded), mm | EXP24 settled | at rest | spells | beats EXP24T | very poor | all EXP24 |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for c in B.CANDIDATES:
        rs = [r for r in good(records) if r["candidate"] == c.id]
        gr = [r for r in rs if r["sliding_ratio"] <= B.GROUNDING_RATIO]
        counts = [sum(met(r, f"EXP24 {k}") for r in rs) for k in EXP24_KEYS]
        pp = min(r["EXP24.window_pp_mm"] for r in rs)
        pp_g = min((r["EXP24.window_pp_mm"] for r in gr), default=math.nan)
        miss = min(r["misses"] for r in rs)
        miss_g = min((r["misses"] for r in gr), default=math.nan)
        out.append(f"| {c.id} | {c.title} | {c.literature} | {', '.join(SHORT[p.name] for p in c.params)} | {len(rs)} | "
                   f"{len(gr)} | {miss} ({_f(miss_g, '.0f')}) | {pp:.2f} ({_f(pp_g)}) | "
                   + " | ".join(str(n) for n in counts) + f" | {sum(exp24_ok(r) for r in rs)} |")
    return out + [""]


def statement_matrix(records: list[dict], ids: list[str]) -> list[str]:
    out = ["## Every statement, per candidate", "",
           "How many sets of each candidate meet each statement (of the sets in the previous table); today's "
           "brake and the scenarios' in the first columns.", "",
           "| statement | today | scenarios | " + " | ".join(c.id for c in B.CANDIDATES) + " |",
           "|---|---|---|" + "---|" * len(B.CANDIDATES)]
    today, scn = phase(records, "today"), phase(records, "scenario")
    mark = lambda r, s: "pass" if met(r, s) else "miss"  # noqa: E731
    for sid in ids:
        row = [str(sum(met(r, sid) for r in good(records) if r["candidate"] == c.id)) for c in B.CANDIDATES]
        out.append(f"| {sid} | {mark(today, sid)} | {mark(scn, sid)} | " + " | ".join(row) + " |")
    return out + [""]


def best_table(records: list[dict], ids: list[str]) -> list[str]:
    bests = [(c, B.best(records, c.id)) for c in B.CANDIDATES]
    out = ["## The best set of each candidate", "",
           "Fewest misses, then the smallest EXP24 p-p. Its values, then each statement's verdict with the "
           "number behind it.", ""]
    for c, r in bests:
        out.append(f"* **{c.id}** ({c.title}): {values_text(r, c.params)}; {r['misses']} of {len(ids)} missed"
                   f"{'' if r['sliding_ratio'] <= B.GROUNDING_RATIO else ' (not grounded)'}.")
    out += ["", "| statement | " + " | ".join(c.id for c, _ in bests) + " |", "|---|" + "---|" * len(bests)]
    for sid in ids:
        cells = []
        for _, r in bests:
            o = next(o for o in r["outcomes"] if o.id == sid)
            cells.append(("pass" if o.ok else "**miss**") + ": " + o.detail.replace("|", "/")[:70])
        out.append(f"| {sid} | " + " | ".join(cells) + " |")
    return out + [""]


def ranges_table() -> list[str]:
    out = ["## The ranges and their sources", "", "| parameter | range | candidates | source |", "|---|---|---|---|"]
    seen: dict[tuple, list[str]] = {}
    for c in B.CANDIDATES:
        for p in c.params:
            seen.setdefault((p.name, p.low, p.high, p.log, p.unit, p.source), []).append(c.id)
    for (name, lo, hi, log, unit, source), cands in seen.items():
        out.append(f"| `{name}` | {lo:g} - {hi:g} {unit} ({'log' if log else 'linear'}) | {', '.join(cands)} | {source} |")
    return out + [""]


def runs_section(info: dict, records: list[dict]) -> list[str]:
    per = ", ".join(f"{k} {v['sets']} sets in {v['s']:.0f} s" for k, v in info["candidates"].items())
    return ["## Runs and compute", "",
            f"* {info['sets']} sets x {len(info['cases'])} cases ({', '.join(info['cases'])}) + EXP12 once = "
            f"{info['runs']} runs through `pneumatic_fmu.studies.sweep.engine.run_points` on a dask.distributed LocalCluster of "
            f"{info['workers']} single-thread workers, {info['wall_s'] / 60:.1f} min wall time (`nice`, on a 2-core "
            f"machine shared with other work), seed {info['seed']}; {info['failed']} sets failed.",
            f"* Per candidate: {per}.",
            "* Rerun: `scripts/brake` (the whole study), `scripts/brake --verify-only` (today's and the "
            "scenarios' brake again, after a change of the scenarios), `scripts/brake --report-only` or "
            "`scripts/pneumatic-fmu docs brake` (this document and its figures from the records); `scripts/brake --samples 2 --data DIR --doc DIR/b.md` "
            "is a small study.", ""]
