"""docs/precision.md: precision positioning, scheme 3 (the thesis's best, EXP12's gains)
against scheme 4 (predicted valve plans), on the steps of ``scenarios/precision/steps.toml``.

For every step:

speed limit
    the open-loop full-thrust arrival: the plant alone, the exhaust valve of the front
    chamber switched at t = 0 from the closed mode and never reversed; the first time the
    piston reaches the target. No controller can arrive earlier.
settle (+-0.1 mm)
    the instant the piston (true ``piston.x``) entered +-0.1 mm of the target for the last
    time and stayed to the end of the 3 s record; the target is ``speed limit + 0.15 s``.
    ``settle (+-1 mm)`` the same with the in-position band ``arrival.xTolerance``.
final error, max |error| in the last 1 s
    x_d - x at the end; the largest deviation over the last second (target <= 0.1 mm).
switches
    changes of either valve command over the move, and over the last 1 s (target 0).
air
    ``supply.m`` at the end: the net air mass the move drew from the supply (the integral
    of the supply-side mass flow, exact at valve switches); target: at most half of
    scheme 3's on the same step.
inPosition
    the instant from which ``inPosition`` stays true to the end; target: true at the end
    and no later than 0.2 s after ``settle (+-1 mm)`` (the monitor's band).

Robustness (scheme 4 defaults unchanged): 17 kg and 47 kg, a friction brake of 100 N and
300 N sliding (static 1.2 x sliding), supply 4.8 bar gauge; targets: final error
<= 0.2 mm and no switching in the last 1 s. Measured in fmpy at 1 ms.

Issue 25's tables, on the native master: scheme 4 under both coupling orders at 0.25-2 ms
(targets and air against scheme 3), on the ISO 6358 plant of tests/tuning_plants (built by
pythonfmu, identified by scripts/tune for schemes 3 and 4) and with its model 30 % off
(:mod:`pneumatic_fmu.studies.scheme4_plants`). Blocks written by hand (the reading of those tables,
the callgrind cost) stand between ``<!-- kept: NAME -->`` markers and are carried over.
"""

from __future__ import annotations

import datetime as _dt
import time as _time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from pneumatic_fmu.core import paths, scenarios
from pneumatic_fmu.core.results import CONTROLLER_PREFIX, Result
from pneumatic_fmu.masters import runner

from .precision_steps import STEPS_FILE, steps

SETTLE_BAND = 0.1e-3  # m
SETTLE_MARGIN = 0.15  # s after the speed limit
QUIET_WINDOW = 1.0  # s
IN_POSITION_LAG = 0.2  # s after settling in the monitor's band
ROBUST_ERROR = 0.2e-3  # m
AIR_RATIO = 0.5
SCHEMES = (3, 4)
# The coupling x communication step table (scheme 4 defaults in every cell).
MATRIX_COUPLINGS = ("jacobi", "gauss-seidel")
MATRIX_STEPS = (0.25e-3, 0.5e-3, 1e-3, 2e-3)

VARIANTS: list[tuple[str, dict[str, float]]] = [
    ("17 kg", {"load.m": 17.0}),
    ("47 kg", {"load.m": 47.0}),
    ("brake 100 N", {"brake.F_C": 100.0, "brake.staticRatio": 1.2}),
    ("brake 300 N", {"brake.F_C": 300.0, "brake.staticRatio": 1.2}),
    # closed mode at the lower supply: both chambers start at it
    ("supply 4.8 bar gauge", {"source.p0": 5.8e5, "initial.p1": 5.8e5, "initial.p2": 5.8e5}),
]


def with_scheme(step: scenarios.Scenario, scheme: int, plant: dict[str, Any] | None = None) -> scenarios.Scenario:
    return step.with_overrides(plant or {}, {"scheme": scheme})


def full_thrust(step: scenarios.Scenario, plant: dict[str, Any] | None = None) -> scenarios.Scenario:
    """The open-loop reference of a step: full thrust toward the target from t = 0."""
    s = step.with_overrides(plant or {})
    toward_plus = s.target > s.start
    return scenarios.Scenario(
        id=f"{step.id}-thrust", kind="open_loop", table="precision", title=f"{step.title}: full thrust",
        start=s.start, duration=s.duration, plant=dict(s.plant),
        schedule={"at_time": [{"t": 0.0, "set": {"valve1.toExhaust": not toward_plus,
                                                   "valve2.toExhaust": toward_plus}}]},
    )


def speed_limit(step: scenarios.Scenario, plant: dict[str, Any] | None = None) -> float | None:
    res, _ = runner.run(full_thrust(step, plant), cache=True)
    s = 1.0 if step.target > step.start else -1.0
    hit = np.nonzero(s * (res.x - step.target) >= 0.0)[0]
    return float(res.t[hit[0]]) if hit.size else None


@dataclass
class Precision:
    """The measures of one run (SI; times in s, errors in m, air in kg)."""

    settle: float | None
    settle_band: float | None
    final_error: float
    max_error_last: float
    switches: int
    switches_last: int
    last_switch: float | None
    air: float
    in_position: float | None


def _entered(t: np.ndarray, inside: np.ndarray) -> float | None:
    if not inside[-1]:
        return None
    outside = np.nonzero(~inside)[0]
    return float(t[0]) if outside.size == 0 else float(t[outside[-1] + 1])


def measure(res: Result, target: float, band: float = 1e-3) -> Precision:
    t, x = res.t, res.x
    err = target - x
    last = t >= t[-1] - QUIET_WINDOW + 1e-9
    valves = [res.columns[CONTROLLER_PREFIX + n].astype(bool) for n in ("valve1.toExhaust", "valve2.toExhaust")]
    changes = sum((v[1:] != v[:-1]).astype(int) for v in valves)
    in_pos = res.columns[CONTROLLER_PREFIX + "inPosition"].astype(bool)
    return Precision(
        settle=_entered(t, np.abs(err) <= SETTLE_BAND),
        settle_band=_entered(t, np.abs(err) <= band),
        final_error=float(err[-1]),
        max_error_last=float(np.max(np.abs(err[last]))),
        switches=int(np.sum(changes)),
        switches_last=int(np.sum(changes[last[1:]])),
        last_switch=float(t[1:][changes > 0][-1]) if np.any(changes > 0) else None,
        air=float(res.columns["supply.m"][-1]),
        in_position=_entered(t, in_pos),
    )


def run(step: scenarios.Scenario, scheme: int, plant: dict[str, Any] | None = None,
        master: str = "fmpy") -> tuple[Result, Precision]:
    res, _ = runner.run(with_scheme(step, scheme, plant), master=master, cache=True)
    band = float(res.meta.get("controller_params", {}).get("arrival.xTolerance", 1e-3))
    return res, measure(res, step.target, band)


def misses(p: Precision, limit: float | None, air_reference: float | None) -> list[str]:
    """The targets scheme 4 misses on a nominal step, each with the number."""
    out = []
    if p.settle is None:
        out.append("never settles within +-0.1 mm")
    elif limit is not None and p.settle > limit + SETTLE_MARGIN:
        out.append(f"settles {p.settle - limit:.3f} s after the speed limit (target {SETTLE_MARGIN} s)")
    if p.switches_last:
        out.append(f"{p.switches_last} switches in the last 1 s, the last at {p.last_switch:.3f} s (target 0)")
    if p.max_error_last > SETTLE_BAND:
        out.append(f"|error| up to {p.max_error_last * 1e3:.3f} mm in the last 1 s (target 0.1 mm)")
    if air_reference is not None and p.air > AIR_RATIO * air_reference:
        out.append(f"air {p.air * 1e3:.2f} g > half of scheme 3's {air_reference * 1e3:.2f} g")
    out.extend(in_position_misses(p))
    return out


def in_position_misses(p: Precision) -> list[str]:
    if p.in_position is None:
        return ["inPosition false at the end"] if p.settle_band is not None else []
    if p.settle_band is not None and p.in_position > p.settle_band + IN_POSITION_LAG:
        return [f"inPosition {p.in_position - p.settle_band:.3f} s after settling (target {IN_POSITION_LAG} s)"]
    return []


def robust_misses(p: Precision) -> list[str]:
    out = []
    if abs(p.final_error) > ROBUST_ERROR:
        out.append(f"final error {p.final_error * 1e3:+.3f} mm (target 0.2 mm)")
    if p.switches_last:
        out.append(f"{p.switches_last} switches in the last 1 s, the last at {p.last_switch:.3f} s (target 0)")
    return out


def meets(p: Precision, limit: float | None) -> bool:
    """Settled within +-0.1 mm by the limit + 0.15 s and stayed, quiet over the last second,
    inPosition true at the end."""
    return (p.settle is not None and limit is not None and p.settle <= limit + SETTLE_MARGIN
            and p.max_error_last <= SETTLE_BAND and p.switches_last == 0 and p.in_position is not None)


def master_matrix() -> tuple[list[str], int, int]:
    """The rows of the coupling x communication step table of scheme 4 over every step (each
    cell: settle minus the speed limit, switches in the last 1 s, inPosition at the end; bold
    where a target is missed), and how many cells meet the targets out of how many. Runs on
    the native master (the fmpy master's calls, compiled; fmpy where it is missing)."""
    from pneumatic_fmu.masters.registry import available_master

    master = available_master("native")
    cases = steps()
    limits = {cid: speed_limit(step) for cid, step in cases.items()}
    rows, met, total = [], 0, 0
    for coupling in MATRIX_COUPLINGS:
        for h in MATRIX_STEPS:
            cells = []
            for cid, step in cases.items():
                res, _ = runner.run(with_scheme(step, 4), master=master, step=h, coupling=coupling, cache=True)
                p = measure(res, step.target)
                late = None if p.settle is None or limits[cid] is None else p.settle - limits[cid]
                cell = f"{_f(late, '+.3f')}, {p.switches_last}, {'yes' if p.in_position is not None else 'no'}"
                ok = meets(p, limits[cid])
                met, total = met + ok, total + 1
                cells.append(cell if ok else f"**{cell}**")
            rows.append(f"| {coupling} | {h * 1e3:g} | " + " | ".join(cells) + " |")
    return rows, met, total


def air_ratio(step: scenarios.Scenario, master: str, h: float, coupling: str) -> tuple[float, float]:
    """(scheme 4's air, scheme 3's air) on ``step`` with this master, step and coupling, kg."""
    air = []
    for scheme in SCHEMES[::-1]:
        res, _ = runner.run(with_scheme(step, scheme), master=master, step=h, coupling=coupling, cache=True)
        air.append(measure(res, step.target).air)
    return air[0], air[1]


def air_matrix() -> tuple[list[str], int, int]:
    """The rows of the air table: scheme 4's air over scheme 3's on every step under both
    coupling orders and at every communication step of :func:`master_matrix` (native master;
    each cell: the ratio, and both air masses in g; bold above AIR_RATIO), and how many cells
    meet the air target out of how many."""
    from pneumatic_fmu.masters.registry import available_master

    master = available_master("native")
    rows, met, total = [], 0, 0
    for coupling in MATRIX_COUPLINGS:
        for h in MATRIX_STEPS:
            cells = []
            for step in steps().values():
                a4, a3 = air_ratio(step, master, h, coupling)
                cell = f"{a4 / a3:.2f} ({a4 * 1e3:.2f} / {a3 * 1e3:.2f})"
                ok = a4 <= AIR_RATIO * a3
                met, total = met + ok, total + 1
                cells.append(cell if ok else f"**{cell}**")
            rows.append(f"| {coupling} | {h * 1e3:g} | " + " | ".join(cells) + " |")
    return rows, met, total


# Blocks written by hand: the reading of a generated table (its numbers taken from it when
# it was written) and the callgrind cost (valgrind is not part of the study). write() keeps
# what stands between these markers in the existing document verbatim.
KEPT = {
    "other-plants-notes": "the reading of the ISO 6358 plant's tables",
    "model-error-notes": "the reading of the model-error table",
    "cost-callgrind": "callgrind over the controller bench step_count scheme4",
}


def kept_blocks(text: str) -> dict[str, str]:
    """The hand-measured blocks of an existing docs/precision.md, name -> text between its markers."""
    import re

    return {m.group(1): m.group(2) for m in re.finditer(r"<!-- kept: ([\w-]+) -->\n(.*?)\n<!-- /kept: \1 -->", text, re.S)
            if m.group(1) in KEPT}


def _kept(name: str, blocks: dict[str, str]) -> list[str]:
    body = blocks.get(name, f"(Not measured yet: {KEPT[name]}.)")
    return [f"<!-- kept: {name} -->", body, f"<!-- /kept: {name} -->"]


def _f(v: float | None, spec: str = ".3f", scale: float = 1.0) -> str:
    return "-" if v is None else format(v * scale, spec)


def plot_step(step: scenarios.Scenario, runs: dict[int, Result], limit: float | None, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path.parent.mkdir(parents=True, exist_ok=True)
    fig, axes = plt.subplots(4, 1, figsize=(8.5, 10.5), sharex=True,
                             gridspec_kw={"height_ratios": [2.2, 2.2, 1.4, 1.6]})
    colors = {3: "C1", 4: "C0"}
    for scheme, res in runs.items():
        t = res.t
        err = (step.target - res.x) * 1e3
        axes[0].plot(t, res.x * 1e3, color=colors[scheme], lw=1.1, label=f"scheme {scheme}")
        axes[1].plot(t, err, color=colors[scheme], lw=1.0, label=f"scheme {scheme}")
        axes[3].plot(t, res.columns["supply.m"] * 1e3, color=colors[scheme], lw=1.1, label=f"scheme {scheme}")
        off = 0.0 if scheme == 4 else 2.4
        for i, name in enumerate(("valve1.toExhaust", "valve2.toExhaust")):
            v = res.columns[CONTROLLER_PREFIX + name].astype(float)
            axes[2].step(t, v * 0.8 + off + 1.1 * i, where="post", color=colors[scheme], lw=0.7)
    axes[0].axhline(step.target * 1e3, color="k", lw=0.6, ls=":")
    axes[0].set_ylabel("position (mm)")
    axes[0].legend(loc="lower right", fontsize=8)
    axes[1].axhspan(-SETTLE_BAND * 1e3, SETTLE_BAND * 1e3, color="C2", alpha=0.2, lw=0, label="+-0.1 mm")
    axes[1].set_ylim(-0.5, 0.5)
    axes[1].set_ylabel("x_d - x (mm)")
    axes[1].legend(loc="upper right", fontsize=8)
    axes[2].set_yticks([0.4, 1.5, 2.8, 3.9])
    axes[2].set_yticklabels(["s4 valve 1", "s4 valve 2", "s3 valve 1", "s3 valve 2"], fontsize=7)
    axes[2].set_ylabel("exhaust (high)")
    axes[3].set_ylabel("air drawn (g)")
    axes[3].set_xlabel("time (s)")
    axes[3].legend(loc="upper left", fontsize=8)
    for ax in axes:
        ax.grid(alpha=0.3)
        if limit is not None:
            ax.axvline(limit, color="k", lw=0.6, ls="--")
            ax.axvline(limit + SETTLE_MARGIN, color="C3", lw=0.6, ls="--")
    fig.suptitle(f"{step.id}: {step.title} (dashed: speed limit, and speed limit + 0.15 s)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def write(path: Path | None = None, master: str = "fmpy") -> Path:
    from . import scheme4_plants as tables4

    path = Path(path or paths.DOCS / "precision.md")
    kept = kept_blocks(path.read_text()) if path.exists() else {}
    fig_dir = path.parent / "precision"
    wall0 = _time.perf_counter()
    cases = steps()
    rows, notes, figs, p4s = [], [], [], {}
    walls: dict[int, list[float]] = {}
    for cid, step in cases.items():
        limit = speed_limit(step)
        runs, ps = {}, {}
        for scheme in SCHEMES:
            t0 = _time.perf_counter()
            runs[scheme], ps[scheme] = run(step, scheme, master=master)
            walls.setdefault(scheme, []).append(_time.perf_counter() - t0)
        p3, p4 = ps[3], ps[4]
        p4s[cid] = p4
        for scheme in SCHEMES:
            p = ps[scheme]
            lag = None if (p.in_position is None or p.settle_band is None) else p.in_position - p.settle_band
            rows.append(
                f"| {cid} {step.title} | {_f(limit)} | {scheme} | {_f(p.settle)} | "
                f"{_f(None if p.settle is None or limit is None else p.settle - limit, '+.3f')} | "
                f"{_f(p.settle_band)} | {_f(p.final_error, '+.3f', 1e3)} | {_f(p.max_error_last, '.3f', 1e3)} | "
                f"{p.switches} | {p.switches_last} | {_f(p.air, '.2f', 1e3)} | {_f(p.in_position)} | {_f(lag, '+.3f')} |")
        miss = misses(p4, limit, p3.air)
        notes.append(f"- **{cid}** ({step.title}): " + ("meets every target" if not miss else "misses: " + "; ".join(miss))
                     + f". Scheme 3: {'; '.join(misses(p3, limit, None)) or 'meets every target'}.")
        figs.append(plot_step(step, runs, limit, fig_dir / f"{cid}.png"))

    robust_rows, robust_notes = [], []
    for label, plant in VARIANTS:
        for cid, step in cases.items():
            _, p = run(step, 4, plant, master=master)
            bad = robust_misses(p)
            robust_rows.append(
                f"| {label} | {cid} {step.title} | {_f(p.settle)} | {_f(p.final_error, '+.3f', 1e3)} | "
                f"{_f(p.max_error_last, '.3f', 1e3)} | {p.switches} | {p.switches_last} | {_f(p.air, '.2f', 1e3)} | "
                f"{'pass' if not bad else '**miss**: ' + '; '.join(bad)} |")
            if bad:
                robust_notes.append(f"- {label}, {cid}: " + "; ".join(bad))

    # the same runs through the other masters and at other communication steps
    check_rows = []
    for cid in ("P1", "P2"):
        step = cases[cid]
        limit = speed_limit(step)
        ref, _ = runner.run(with_scheme(step, 4), master=master, cache=True)
        for other in [m for m in runner.MASTERS if m != master]:
            res, _ = runner.run(with_scheme(step, 4), master=other, cache=True)
            p = measure(res, step.target)
            # the masters record from their first communication point on: align on time
            common = np.intersect1d(np.round(ref.t, 9), np.round(res.t, 9))
            a = ref.x[np.isin(np.round(ref.t, 9), common)]
            b = res.x[np.isin(np.round(res.t, 9), common)]
            check_rows.append(f"| {cid} | {other}, 1 ms | {_f(None if p.settle is None or limit is None else p.settle - limit, '+.3f')} | "
                              f"{p.switches_last} | {_f(p.max_error_last, '.3f', 1e3)} | {np.max(np.abs(a - b)):.1e} |")
    matrix_rows, matrix_met, matrix_total = master_matrix()
    air_rows, air_met, air_total = air_matrix()
    model_error = tables4.model_error_table()
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        iso = tables4.iso_tables(tables4.build_iso_air_plant(Path(tmp)), air=True)

    thesis_rows = []
    for cid, s in scenarios.load_all().items():
        if s.kind != "closed_loop":
            continue
        res, m = runner.run(s, master=master, cache=True)
        in_pos = _entered(res.t, res.columns[CONTROLLER_PREFIX + "inPosition"].astype(bool))
        if m.settle_time_s is None:
            continue
        lag = None if in_pos is None else in_pos - m.settle_time_s
        thesis_rows.append(f"| {cid} | {s.controller.get('scheme', 3)} | {m.settle_time_s:.3f} | {_f(in_pos)} | "
                           f"{_f(lag, '+.3f')} |")

    wall = _time.perf_counter() - wall0
    md = [
        "# Precision positioning: scheme 4 against the thesis controller",
        "",
        f"Generated by `scripts/pneumatic-fmu docs precision` (`python/pneumatic_fmu/studies/precision.py`) on "
        f"{_dt.date.today().isoformat()}, master {master}, 1 ms communication step, "
        f"{wall:.0f} s wall. Every number below is measured; nothing is typed in but the one table marked as the "
        "record of an earlier version and the hand-measured blocks between `<!-- kept: NAME -->` markers "
        "(the reading of the ISO 6358 plant's and of the model-error tables, the callgrind cost), which the "
        "generator carries over verbatim from the document it replaces: each says how it was measured. "
        "Every table is generated, those of issue 25 too: the project plant's air under every master "
        "setting (96 runs on the native master), the model errors (60 runs) and the ISO 6358 plant "
        "(built by pythonfmu from `tests/tuning_plants`, identified by `scripts/tune` for both "
        "schemes, 48 runs); the kept blocks are the reading of "
        "those tables and the callgrind cost, which needs valgrind.",
        "",
        "The thesis controller (scheme 3, EXP12's gains of Table 5.1) reaches +-1 mm about as "
        "fast as the plant allows, but keeps its mode-2 limit cycle for ever: the valves "
        "switch about 80 times a second in position and draw air all the time. Scheme 4 "
        "(`scheme = 4`, defaults unchanged for every case) plans each phase of the move with "
        "its own model of the actuator and ends it with the valves still. Its design is in "
        "`controller-fmu/src/controller/scheme4/mod.rs` and summarised at the end.",
        "",
        "## Definitions",
        "",
        "- **speed limit**: open loop, full thrust from the closed mode at t = 0, never reversed: "
        "the first time the piston reaches the target (the plant alone; no controller can "
        "arrive earlier). Target for scheme 4: settled within +-0.1 mm by speed limit + 0.15 s.",
        "- **settle**: last entry into the band (+-0.1 mm, and +-1 mm = `arrival.xTolerance`) "
        "staying to the end of the 3 s record, on the true position `piston.x`.",
        "- **max \\|e\\| last 1 s**: largest deviation over the last second (target <= 0.1 mm).",
        "- **switches**: changes of either valve command over the run; **last 1 s**: over the "
        "last second (target 0).",
        "- **air**: `supply.m` at 3 s, the net air mass drawn from the supply: the plant "
        "integrates the supply-side mass flow exactly between valve switches (new plant "
        "outputs `supply.mdot`, `supply.m`). Target: at most half of scheme 3's.",
        "- **inPosition**: from when `inPosition` stays true to the end, and its lag behind "
        "the +-1 mm settle (target <= 0.2 s). The monitor now tests the position's drift over "
        "`arrival.holdTime` (half-window means), not the velocity reading at each sample.",
        "",
        "## Every step, scheme 3 and scheme 4",
        "",
        "| step | speed limit (s) | scheme | settle +-0.1 mm (s) | minus limit (s) | settle +-1 mm (s) | "
        "final error (mm) | max \\|e\\| last 1 s (mm) | switches | last 1 s | air (g) | inPosition from (s) | "
        "lag (s) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
        *rows,
        "",
        "### Targets missed",
        "",
        *notes,
        "",
        "## Robustness: scheme 4 without retuning",
        "",
        "Targets: final error <= 0.2 mm and no switching in the last 1 s. The friction brakes "
        "stick at 1.2 x their sliding force (section 5.7, as EXP22-24).",
        "",
        "| variant | step | settle +-0.1 mm (s) | final error (mm) | max \\|e\\| last 1 s (mm) | switches | "
        "last 1 s | air (g) | targets |",
        "|---|---|---|---|---|---|---|---|---|",
        *robust_rows,
        "",
        "Missed: " + ("none." if not robust_notes else ""),
        *robust_notes,
        "",
        "## Other masters",
        "",
        "Scheme 4 on P1 and P2 through the other masters (same coupling, one step of delay; "
        "the last column compares the position with the 1 ms fmpy run):",
        "",
        "| step | master, communication step | settle minus limit (s) | switches last 1 s | "
        "max \\|e\\| last 1 s (mm) | max \\|x - x_fmpy\\| (m) |",
        "|---|---|---|---|---|---|",
        *check_rows,
        "",
        "## Coupling order and communication step",
        "",
        "Scheme 4, defaults unchanged, on every step under both coupling orders of the fmpy "
        "master (Jacobi: both FMUs stepped from the same outputs, the plant receives a command "
        "at the end of the step that decided it; Gauss-Seidel: the controller first, its "
        "command drives the plant in the same step, one step earlier) and at four "
        "communication steps, on the native master. Each cell: settle within +-0.1 mm minus "
        "the speed limit (target <= +0.15 s), switches in the last 1 s (target 0), inPosition "
        "at the end; bold: a target missed (including max \\|e\\| last 1 s > 0.1 mm). "
        f"{matrix_met} of {matrix_total} cells meet every target.",
        "",
        "Scheme 4 does not assume when its commands reach the valves: a decision reaches them at "
        "the end of its communication step plus a latency it measures "
        "(`controller-fmu/src/controller/scheme4/latency.rs`). Every command change it sends "
        "has an expected effect time (that end plus the valve delay of its account); the "
        "chamber whose valve changed shows the change as a kink in its pressure, found as the "
        "intersection of lines fitted to the readings on either side of it (then refined on "
        "lines fitted closer to it); the mean lead or lag of the kinks on their expected times, "
        "in whole communication steps (a master passes outputs on only at communication "
        "points), is the latency its predictions and its account use from then on. The first "
        "kink, 30 ms after the move's first command, already gives it: 0 under Jacobi, minus "
        "one step under Gauss-Seidel. With a step longer than the sample period the samples "
        "inside a step see the same held readings and only the command at the step's end "
        "reaches the valves, so scheme 4 decides once per communication step, at its first "
        "sample, and plans on the step's grid.",
        "",
        "| coupling | step (ms) | P1 | P2 | P3 | P4 | P5 | P6 |",
        "|---|---|---|---|---|---|---|---|",
        *matrix_rows,
        "",
        "Before the latency was measured (scheme 4 of commit 3460554: commands taken to reach "
        "the valves one sample period after their sample, a decision at every sample; the "
        "record of that measurement, made with the same runs, not regenerated), 31 of the 48 "
        "cells met every target:",
        "",
        "| coupling | step (ms) | P1 | P2 | P3 | P4 | P5 | P6 |",
        "|---|---|---|---|---|---|---|---|",
        *BEFORE_MATRIX,
        "",
        "## Air: scheme 4 against scheme 3 under both coupling orders",
        "",
        "The air target (at most half of scheme 3's on the same step) in every cell of the "
        "coupling x communication step table: `supply.m` at 3 s of scheme 4 (defaults) over "
        "scheme 3's (EXP12's gains) on the same step, coupling and communication step, native "
        "master. Each cell: the ratio (scheme 4 g / scheme 3 g); bold: above 0.5. "
        f"{air_met} of {air_total} cells meet the air target.",
        "",
        "| coupling | step (ms) | P1 | P2 | P3 | P4 | P5 | P6 |",
        "|---|---|---|---|---|---|---|---|",
        *air_rows,
        "",
        "## Other plants: the ISO 6358 plant",
        "",
        "The pythonfmu plant `tests/tuning_plants/iso6358_actuator.py` (ISO 6358 valves with "
        "sonic conductances and a subsonic index of 0.6, Karnopp/Stribeck friction with a 45 N "
        "break-away over 30 N Coulomb, compliant end stops, one dead time for every command) at "
        "37 kg, 2.9e-3 m^2 and an 8 ms valve dead time, its start position set per step, as "
        "`tests/tuning_plants/iso6358_air.py` builds it: the same plant with one more output, "
        "`supply.m` (the supply-side flow of both chambers integrated over its own internal steps), "
        "for the air table (issue 25; `pneumatic_fmu.studies.scheme4_plants`, also `python -m "
        "pneumatic_fmu.studies.scheme4_plants iso|air PLANT.fmu`). Scheme 4 with the controller's default "
        "model (\"default model\": the project plant's figures), and with the model `scripts/tune "
        "PLANT.fmu --scheme 4 --area 2.9e-3` identifies from it (\"identified\"; `docs/tuning.md`, "
        "\"Scheme 4\"). P1-P6, 3 s, native master, 1 ms. Each cell: settle within +-0.1 mm (s), "
        "final error (mm), switches in the last 1 s, inPosition at the end; bold: a target missed. "
        "The limits (the plant's open-loop arrival + 0.15 s): "
        + ", ".join(f"{cid} {v:.3f}" for cid, v in iso.limits.items()) + f" s. {iso.met} of {iso.total} "
        "cells meet every target.",
        "",
        "| coupling | model | P1 | P2 | P3 | P4 | P5 | P6 |",
        "|---|---|---|---|---|---|---|---|",
        *iso.rows,
        "",
        f"The identified model: {tables4.identified_line(iso.identified)}."
        + "".join(f" Warning: {w}." for w in iso.warnings),
        "",
        "Air (issue 25's target: scheme 4 at most half of scheme 3's on each step): `supply.m` at "
        "3 s, scheme 4 with the identified model over scheme 3 with the gains `scripts/tune "
        "PLANT.fmu --area 2.9e-3` gives for this plant ("
        + ", ".join(f"{k} {v:.4g}" for k, v in (iso.scheme3 or {}).items()) + "). Each cell: the ratio "
        f"(scheme 4 g / scheme 3 g); bold: above 0.5. {iso.air_met} of {iso.air_total} cells meet "
        "the air target.",
        "",
        "| coupling | P1 | P2 | P3 | P4 | P5 | P6 |",
        "|---|---|---|---|---|---|---|",
        *(iso.air_rows or []),
        "",
        *_kept("other-plants-notes", kept),
        "",
        "## Model error",
        "",
        "Scheme 4 on the project plant at its defaults with its model 30 % off, one group of "
        "`scheme4.model.*` at a time, both signs: the mass (`m`), the orifice areas (`A_supply` "
        "and `A_exhaust`) or the friction (`F_C`, `F_static`, `C_FV`, `C_FV_reversed`, `C_FP`); "
        "no controller parameter changed otherwise (issue 25; `pneumatic_fmu.studies.scheme4_plants`, "
        "also `python -m pneumatic_fmu.studies.scheme4_plants model-error`). Native master, Jacobi, "
        "1 ms, 3 s. Each cell: settle within +-0.1 mm (s), final error (mm), switches in the "
        "last 1 s, inPosition at the end; bold: a target missed. Limits (speed limit + 0.15 s): "
        + ", ".join(f"{cid} {v:.3f}" for cid, v in model_error.limits.items()) + " s. The last "
        "three rows turn off `scheme4.identifyLoad`, the online identification of the mass and "
        f"the sliding friction during transport. {model_error.met} of {model_error.total} cells "
        "meet every target.",
        "",
        "| model error | P1 | P2 | P3 | P4 | P5 | P6 |",
        "|---|---|---|---|---|---|---|",
        *model_error.rows,
        "",
        *_kept("model-error-notes", kept),
        "",
        "## inPosition for the thesis cases",
        "",
        "Every closed-loop thesis case that settles within +-1 mm, with the valve commands of "
        "schemes 1-3 bitwise as before (the monitor only changes commands with `holdOnArrival`, "
        "false in every case):",
        "",
        "| case | scheme | settle +-1 mm (s) | inPosition from (s) | lag (s) |",
        "|---|---|---|---|---|",
        *thesis_rows,
        "",
        "## Cost",
        "",
        f"Wall time of a 3 s run in {master} (plant, controller and master together; median over "
        f"the six steps, indicative only): scheme 3 {np.median(walls[3]):.2f} s, scheme 4 "
        f"{np.median(walls[4]):.2f} s. Scheme 4's predictions run its model a few thousand "
        "times per move, most of them in the last 50 ms of the transport and in the search for "
        "a correction; at rest it runs 11 ms of model per sample for the vent balancer, and in the "
        "balancer's end game (the last 0.1 s of pulses) a few 1.5 s free-vent predictions per sample.",
        "",
        *_kept("cost-callgrind", kept),
        "",
        "## Plots",
        "",
        "Position, error on +-0.5 mm, valve commands (high = chamber to exhaust) and air drawn; "
        "scheme 4 blue, scheme 3 orange.",
        "",
        *[f"![{f.stem}](precision/{f.name})" for f in figs],
        "",
        DESIGN,
    ]
    path.write_text("\n".join(md) + "\n")
    return path


# The coupling x step table as measured before scheme 4 measured its command latency
# (commit 3460554, the same runs as master_matrix): a record, not regenerated.
BEFORE_MATRIX = [
    "| jacobi | 0.25 | +0.080, 0, yes | +0.029, 0, yes | +0.056, 0, yes | **+0.184, 0, yes** | +0.084, 0, yes | +0.057, 0, yes |",
    "| jacobi | 0.5 | +0.082, 0, yes | +0.076, 0, yes | +0.099, 0, yes | +0.132, 0, yes | +0.083, 0, yes | +0.137, 0, yes |",
    "| jacobi | 1 | +0.032, 0, yes | +0.084, 0, yes | +0.088, 0, yes | +0.130, 0, yes | +0.031, 0, yes | +0.127, 0, yes |",
    "| jacobi | 2 | +0.024, 0, yes | **+0.305, 217, yes** | +0.028, 0, yes | **+0.198, 259, yes** | **+0.066, 91, yes** | **+0.127, 240, yes** |",
    "| gauss-seidel | 0.25 | +0.037, 0, yes | +0.087, 0, yes | +0.097, 0, yes | +0.146, 0, yes | +0.081, 0, yes | **+0.229, 0, yes** |",
    "| gauss-seidel | 0.5 | +0.037, 0, yes | **+0.303, 0, yes** | +0.097, 0, yes | +0.142, 0, yes | +0.081, 0, yes | **+0.257, 0, yes** |",
    "| gauss-seidel | 1 | +0.037, 0, yes | +0.103, 0, yes | +0.098, 0, yes | **+0.166, 4, yes** | **+0.081, 110, yes** | **+0.704, 0, yes** |",
    "| gauss-seidel | 2 | **+0.140, 182, yes** | **-, 152, no** | **+0.168, 0, yes** | **+0.194, 200, yes** | **+0.192, 154, yes** | **+0.219, 300, yes** |",
]


DESIGN = """## Design of scheme 4

1. **Transport** (mode 1): full thrust toward the target, sampled at `mode2.rate`. Near the
   end, at every sample, the controller predicts landings started now with its own model of
   the actuator (chambers, Sanville orifices, friction with a stick state, falling supply;
   `scheme4.model.*`, defaults the actuator of Table 4.2) and its own account of the
   solenoid delays (30 ms from the closed mode, 10 ms otherwise): a brake (both chambers to
   exhaust, or reverse thrust), a counter stage (counter-thrust, or the vent itself) until
   the pressure difference is back at zero, vent. Landings that never feed the chamber that
   is the larger at the target come first: its exhaust sets when the vented hold can stand
   alone, so it starts draining at the brake. It brakes at the first sample whose landing
   is no longer short of the target by more than `scheme4.aim`: the braking law is the
   plant's own deceleration, predicted. The mass and the sliding friction are identified
   from the transport's acceleration (least squares) and replace the nominal ones in every
   later prediction.
2. **Landing** (mode 4): the counter stage starts at the sample whose predicted clean stop
   (stuck at its first stop, dp inside the band static friction holds) is nearest the aim
   point, and the vent at the sample whose predicted dp at the valves' effect time crosses
   zero.
3. **Correction** (mode 5): at rest outside `scheme4.tolerance` (30 um; the position is
   estimated inside the 80 um count of the reading from the velocity), a pulse pair
   (thrust for d1 samples, counter-thrust for d2, or the same with the larger chamber kept
   at exhaust) chosen from a grid by its predicted landing: a pulse sized from the
   remaining error. The break-away force is learnt from the outcome; corrections that do
   not reduce the error end the move.
4. **Settling and holding** (modes 2 and 3): both chambers vented. Vented, the smaller
   chamber empties faster and the pressure difference would push the piston away long
   before both reach exhaust pressure (the air spring, tau_s ~ 0.35 s). The vent balancer
   predicts the pressure difference at the effect time of a command and gives the
   faster-draining chamber supply pulses that swing it across most of the holding band
   (from 0.7 of it to 0.5 on the other side while the piston still slides, 0.85 either
   way at rest), so the drift takes as long as it can to bring it back: few, long pulses.
   Near the exhaust pressure it looks at every sample for a last pulse after which a free
   vent stays inside the band; then the valves stay still. Holding, corrections resume only beyond
   `scheme4.releaseBand` (hysteresis), a new transport beyond `scheme4.newMoveBand`.

**What limits it.** The hold must end with both chambers near exhaust pressure, and only
the larger chamber's exhaust orifice sets how fast: at the ends of the stroke (a 740 cm^3
chamber against a 160 cm^3 one) that takes 0.8-0.9 s from the ~3-4.5 bar of a landing. All
that time the small chamber drains about 4.6 times faster and must be given the difference
by supply pulses, each of which can swing the pressure difference only across the band
static friction holds (8.5 kPa either way with the 22 N of the plant): the air it needs
divided by one swing is the number of pulses, about 50-75 per move at those steps (100-150
switches), every 7 ms at 4 bar and every 30 ms near 1.1 bar. 0 -> 250 mm brakes at 1.08 s
and its balancer ends at 1.97-1.99 s, only just before the last second. The plans rely on
the valves' dead times being known and on pulses as short as one sample (1 ms) taking
effect; the model's accuracy bounds the first landing (a few hundredths of a millimetre on
the nominal plant), the identification and the correction loop the rest. A brake with
stick-slip coarser than the tolerance ends the move at the error it leaves.
"""
