"""docs/stability-map.md: where schemes 2 and 3 are stable over (tau_c, K_p), measured on the
non-linear model, beside the thesis's root-locus predictions (section 4.3).

Run with ``pneumatic-fmu docs stability-map`` (``--reuse``: redo text and plots from the
CSVs). Both sweeps are EXP12 (Table 5.1: 37 kg, 6.5 bar abs supply, 30 -> 130 mm, K_sw
0.16 s^2/m, 3 s) with only the mode-2 gains changed.

The prediction side is the thesis's own linear model of mode 2 (section 4.3.2): the
solenoid relay replaced by a gain K_E (Pa of differential pressure per m of switching
error), the valves and chambers by a lag 1/(1 + tau_s s), tau_s = 0.35 s (figure 4.8),
m = 37 kg, A_p = 2.92e-3 m^2 (section 4.3.3):

    scheme 2  G(s) = K_E A_p (1 + tau_c s) / (m s^2 (1 + tau_s s))                  [4.6]
    scheme 3  G(s) = K_E A_p (1 + tau_c s + K_p m / A_p s^2) / (m s^2 (1 + tau_s s))  [4.7]

([4.7] prints the lag as (1 + tau_c s); the text and figures 4.14-4.15 place that pole at
-1/tau_s, the valve/actuator lag, which is what is used here.) python-control gives the
root locus over K_E. Scheme 2: the locus leaves the left half plane for every K_E when
tau_c < tau_s. Scheme 3: for tau_c < tau_s the locus is in the right half plane for
K_E < K_crit (conditional stability, figure 4.19); an ideal relay switching +-dp_M has the
describing-function gain 4 dp_M / (pi a) at switching-error amplitude a, so oscillations
larger than a_crit = 4 dp_M / (pi K_crit) grow and smaller ones decay. a_crit is that
quantified reading of the thesis's "tendency towards instability"; the model ignores the
valves' 10 ms switching delay, which is what turns the high-gain end into limit cycles.
"""

from __future__ import annotations

import datetime
from pathlib import Path

import numpy as np

from pneumatic_fmu.core import paths
from pneumatic_fmu.core.scenarios import get
from pneumatic_fmu.masters import runner
from pneumatic_fmu.masters.registry import available_master
from pneumatic_fmu.studies.sweep.engine import METRIC_COLUMNS, columns, run_points
from pneumatic_fmu.studies.sweep.points import make_points, parse_grid
from pneumatic_fmu.studies.sweep.plot import CLASSES, class_of, curves, heat_maps
from pneumatic_fmu.studies.sweep.table import read_rows, write_csv

CASE = "EXP12"
S3_GRID = ["tau_c=0.004:0.2:24:log", "Kp=5e-9:4e-7:16:log"]
S2_GRID = ["tau_c=0.004:2:32:log", "Kp=5e-9:4e-7:2:log"]
DATA = paths.DOCS / "maps"

# the thesis's linear model (section 4.3)
MASS, AREA, TAU_S = 37.0, 2.92e-3, 0.35
DP_MAX = 6.5e5 - 1.0e5  # supply - exhaust, Pa (Table 4.2)
SWITCH_LINE = 11.25e5  # tau_c / K_p, N s m^-3 [4.17]
# scheme 2 never settles: its curves show the oscillation (size, reversals) and where it ends
S2_PANELS = (("window_pp_mm", "p-p last 1 s (mm)"), ("reversals", "reversals of motion in the last 1 s"),
             ("final_error_mm", "final error (mm)"))
SCALE = {"tau_c": (1e3, "tau_c (ms)"), "Kp": (1e9, "K_p (1e-9 m^3/N)")}


def scheme3_tf(tau_c: float, k_p: float):
    import control

    return control.tf([k_p * MASS, tau_c * AREA, AREA], [MASS * TAU_S, MASS, 0.0, 0.0])


def scheme2_tf(tau_c: float):
    import control

    return control.tf([tau_c * AREA, AREA], [MASS * TAU_S, MASS, 0.0, 0.0])


GAINS = np.logspace(2, 14, 1201)  # K_E, Pa/m


def unstable_gains(G) -> tuple[float, float] | None:
    """(lowest, highest) K_E of GAINS with a closed-loop pole in the right half plane."""
    import control

    loci = control.root_locus_map(G, GAINS).loci
    bad = loci.real.max(axis=1) > 0.0
    return (float(GAINS[bad].min()), float(GAINS[bad].max())) if bad.any() else None


def critical_amplitude_mm(tau_c: float, k_p: float) -> float:
    """a_crit of scheme 3 from the root locus (0 when the locus never leaves the left half plane)."""
    rng = unstable_gains(scheme3_tf(tau_c, k_p))
    return 0.0 if rng is None else 4 * DP_MAX / (np.pi * rng[1]) * 1e3


def _run(grid: list[str], fixed: dict, workers: int, name: str, reuse: bool,
         master: str) -> tuple[list[dict], Path]:
    """The sweep's rows (read back from its CSV with ``reuse``, to redo the plots and text)."""
    path = DATA / f"{name}.csv"
    if reuse and path.is_file():
        return read_rows(path), path
    axes = [parse_grid(g) for g in grid]
    rows = run_points(CASE, make_points(axes, [], 1, 0, fixed), workers=workers, master=master)
    return rows, write_csv(rows, columns([a.names[0] for a in axes] + list(fixed)), path)


def _counts(rows: list[dict]) -> str:
    return ", ".join(f"{c} {n}" for c in CLASSES if (n := sum(1 for r in rows if class_of(r) == c)))


def _predictions(ax, fx: float, fy: float) -> None:
    """Eq 4.10, 4.11, 4.17 and contours of a_crit on a (tau_c, K_p) panel."""
    tau = np.geomspace(*ax.get_xlim(), 200) / fx
    for kp, style, label in ((tau ** 2 * AREA / (4 * MASS), ":", "[4.10] real/complex zeros"),
                             (tau ** 2 * AREA / (2 * MASS), "--", "[4.11] zeta = 0.707"),
                             (tau / SWITCH_LINE, "-.", "[4.17] switch line")):
        ax.plot(tau * fx, kp * fy, color="black", ls=style, lw=1.1, label=label)
    t_grid = np.geomspace(*ax.get_xlim(), 40) / fx
    k_grid = np.geomspace(*ax.get_ylim(), 40) / fy
    # a_crit = 4 dp_M / (pi K_crit), K_crit = (tau_s - tau_c) / (tau_c K_p) (grid below tau_s)
    a = np.array([[4 * DP_MAX * t * k / (np.pi * (TAU_S - t)) * 1e3 for t in t_grid] for k in k_grid])
    cs = ax.contour(t_grid * fx, k_grid * fy, a, levels=[0.5, 1, 2, 5], colors="white", linewidths=0.9)
    ax.clabel(cs, fmt=lambda v: f"a_crit {v:g} mm", fontsize=7)
    ax.legend(loc="lower right", fontsize=7, framealpha=0.9)


def _scheme2_marks(axes, factor: float) -> None:
    """tau_s (the linear model is stable to its right) and the thesis's scheme-2 cases."""
    for ax in axes:
        ax.axvline(TAU_S * factor, color="black", ls="--", lw=1.0)
    axes[0].annotate("tau_s: [4.6] stable for all K_E to the right", (TAU_S * factor, 40), xytext=(4, 0),
                     textcoords="offset points", fontsize=8)
    for cid in ("EXP9", "EXP10", "EXP11", "SIM14", "SIM15"):
        scn = get(cid)
        pp = scn.expect.get("thesis_pp_mm")
        tau = float(scn.controller["tau_c"]) * factor
        if pp is not None:
            axes[0].plot(tau, pp, marker="s", ms=6, mfc="white", mec="black", ls="none")
            axes[0].annotate(f"{cid} (thesis)", (tau, pp), xytext=(5, -10), textcoords="offset points", fontsize=8)
        else:
            axes[0].annotate(f"{cid}: thesis {scn.expect.get('thesis_class')}", (tau, 2.2), xytext=(3, 0),
                             textcoords="offset points", fontsize=8, rotation=90)


def _case_table() -> list[str]:
    cases = ["EXP9", "EXP10", "EXP11", "SIM14", "SIM15", "EXP12", "EXP13", "EXP14", "EXP15",
             "SIM16", "SIM17", "SIM18", "SIM19"]
    out = ["| case | scheme | tau_c (ms) | K_p (1e-9 m^3/N) | thesis | our run (class, p-p last 1 s) | "
           "linear model: unstable K_E (Pa/m) | a_crit (mm) |",
           "|---|---|---|---|---|---|---|---|"]
    differ: list[str] = []
    for cid in cases:
        scn = get(cid)
        c = scn.controller
        scheme, tau_c, k_p = int(c.get("scheme", 3)), float(c["tau_c"]), float(c.get("Kp", 0.0))
        _, m = runner.run(scn)
        if scheme == 2:
            rng = unstable_gains(scheme2_tf(tau_c))
            a = "-"
        else:
            rng = unstable_gains(scheme3_tf(tau_c, k_p))
            a = f"{critical_amplitude_mm(tau_c, k_p):.2f}"
        if rng is None:
            lin = "none (stable for all K_E)"
        elif rng[1] >= GAINS[-1] * 0.999:
            lin = "all"
        else:
            lin = f"below {rng[1]:.2e}"
        thesis = scn.expect.get("thesis_class", "-")
        if thesis != m.classification:
            differ.append(f"{cid} (thesis {thesis}, model {m.classification})")
        out.append(f"| {cid} | {scheme} | {tau_c * 1e3:g} | {k_p * 1e9:g} | {thesis} | "
                   f"{m.classification}, {m.window_pp_mm:.1f} mm | {lin} | {a} |")
    out += ["", f"The model's class matches the thesis's in {len(cases) - len(differ)} of {len(cases)} cases"
            + (f"; it differs in {', '.join(differ)}." if differ else ".")]
    return out


def write(workers: int = 2, reuse: bool = False, master: str = "native") -> Path:
    master = available_master(master)
    DATA.mkdir(parents=True, exist_ok=True)
    s3, s3_csv = _run(S3_GRID, {"scheme": 3}, workers, "stability_scheme3", reuse, master)
    s2, s2_csv = _run(S2_GRID, {"scheme": 2}, workers, "stability_scheme2", reuse, master)
    scn = get(CASE)
    png3 = heat_maps(s3, scn, ("tau_c", True), ("Kp", True), DATA / "stability_scheme3.png",
                     f"Scheme 3 at EXP12 conditions: {len(s3)} runs; lines and contours: the thesis's linear model",
                     SCALE, extra=_predictions)
    by_tau: dict[float, list[dict]] = {}
    for r in s2:
        by_tau.setdefault(r["tau_c"], []).append(r)
    kp_free = all(_same_metrics(rs) for rs in by_tau.values())
    one_kp = [rs[0] for _, rs in sorted(by_tau.items())]
    png2 = curves(one_kp, "tau_c", True, DATA / "stability_scheme2.png",
                  f"Scheme 2 at EXP12 conditions: {len(one_kp)} values of tau_c", SCALE, _scheme2_marks,
                  duration=scn.duration, panels=S2_PANELS)
    stable3 = [r for r in s3 if class_of(r) == "settled"]
    boundary = scheme3_boundary(s3)
    s2_lines = _scheme2_rows(one_kp)
    lines = [
        "# Stability map of schemes 2 and 3 over (tau_c, K_p)",
        "",
        f"Generated by `scripts/pneumatic-fmu docs stability-map` on {datetime.date.today()} (do not edit by hand): "
        f"{len(s3) + len(s2)} runs of EXP12 (Table 5.1: 37 kg, 6.5 bar abs supply, 30 -> 130 mm, "
        f"K_sw 0.16 s^2/m, 3 s, {master} master, 1 ms) through `pneumatic_fmu.studies.sweep.engine` on 2 local workers, the same as",
        "",
        "```",
        f"scripts/sweep EXP12 --grid {S3_GRID[0]} --grid {S3_GRID[1]} --param scheme=3 --out {s3_csv.relative_to(paths.REPO)}",
        f"scripts/sweep EXP12 --grid {S2_GRID[0]} --grid {S2_GRID[1]} --param scheme=2 --out {s2_csv.relative_to(paths.REPO)}",
        "```",
        "",
        "Classification on the last 1 s of the record (`docs/cosimulation.md`): settled (p-p < 1 mm), "
        "limit_cycle (1-10 mm with reversals), unstable (>= 10 mm), moving (still creeping). "
        "The rows are in the CSV files beside the plots.",
        "",
        "## Findings",
        "",
        *_headline(boundary, s3, one_kp),
        "",
        "## Scheme 3 (position + velocity + differential pressure)",
        "",
        f"![scheme 3 map](maps/{png3.name})",
        "",
        f"{len(s3)} runs: {_counts(s3)}. {len(stable3)} of {len(s3)} settle within +-1 mm and stay there.",
        "",
        *_boundary_table(boundary),
        "",
        "## Scheme 2 (position + velocity)",
        "",
        f"![scheme 2 map](maps/{png2.name})",
        "",
        ("K_p does not enter scheme 2's switching function: the two K_p columns of the sweep "
         f"({S2_GRID[1]}) give identical rows at every tau_c, so the map is one-dimensional."
         if kp_free else "**The two K_p columns of the scheme-2 sweep differ: K_p leaks into scheme 2.**"),
        "",
        *s2_lines,
        "",
        "## The thesis's predictions beside the map",
        "",
        *_prediction_text(s3, one_kp),
        "",
        "## The thesis's cases (each at its own conditions, `scripts/run CASE`)",
        "",
        "EXP cases are Table 5.1 (the map's conditions); SIM cases are Table 4.3 (K_sw 0.15 s^2/m, "
        "otherwise the same plant). 'Linear model' is the root locus of [4.6] / [4.7] above.",
        "",
        *_case_table(),
        "",
    ]
    return paths.write_doc("stability-map.md", lines)


def _same_metrics(rows: list[dict]) -> bool:
    keys = METRIC_COLUMNS + ["error"]
    return all({k: r[k] for k in keys} == {k: rows[0][k] for k in keys} for r in rows)


def scheme3_boundary(rows: list[dict]) -> list[tuple[float, float | None, set[str]]]:
    """Per tau_c: the smallest K_p of the grid from which every larger K_p settles (None: even
    the largest does not) and the classes below it."""
    by_tau: dict[float, list[dict]] = {}
    for r in rows:
        by_tau.setdefault(r["tau_c"], []).append(r)
    out = []
    for tau, rs in sorted(by_tau.items()):
        rs.sort(key=lambda r: r["Kp"])
        i = len(rs)
        while i > 0 and class_of(rs[i - 1]) == "settled":
            i -= 1
        out.append((tau, rs[i]["Kp"] if i < len(rs) else None, {class_of(r) for r in rs[:i]}))
    return out


def _boundary_table(boundary) -> list[str]:
    out = ["Smallest K_p from which the rest of the column settles, per tau_c:", "",
           "| tau_c (ms) | settled from K_p (1e-9 m^3/N) | below that | a_crit at that K_p (mm) |",
           "|---|---|---|---|"]
    for tau, kp, below in boundary:
        if kp is None:
            out.append(f"| {tau * 1e3:.1f} | none | {', '.join(sorted(below))} | - |")
        else:
            out.append(f"| {tau * 1e3:.1f} | {kp * 1e9:.1f} | {', '.join(sorted(below)) or '-'} | "
                       f"{critical_amplitude_mm(tau, kp):.2f} |")
    return out


def _headline(boundary, s3: list[dict], s2: list[dict]) -> list[str]:
    """The findings, computed from the rows."""
    growing = [(t, k) for t, k, below in boundary if k is not None and below == {"unstable"}]
    cycling = [(t, k) for t, k, below in boundary if k is not None and "limit_cycle" in below]
    out = []
    if growing:
        ks = [k for _, k in growing]
        a = [critical_amplitude_mm(t, k) for t, k in growing]
        out.append(f"* Scheme 3, tau_c {growing[0][0] * 1e3:.0f}-{growing[-1][0] * 1e3:.0f} ms: the runs settle from "
                   f"K_p = {min(ks) * 1e9:.0f}-{max(ks) * 1e9:.0f}e-9 m^3/N up and grow into a >= 10 mm oscillation "
                   "below, whatever tau_c: the boundary is a K_p threshold. The linear model's critical amplitude "
                   f"a_crit along it runs from {min(a):.2f} to {max(a):.2f} mm, so the conditional stability of the "
                   "root locus does not set it; small tau_c is harmless once K_p is above the threshold.")
    if cycling:
        only = [t for t, _, below in boundary if below == {"limit_cycle"}]
        out.append(f"* Scheme 3, tau_c {cycling[0][0] * 1e3:.0f}-{cycling[-1][0] * 1e3:.0f} ms: the threshold rises "
                   f"to {cycling[-1][1] * 1e9:.0f}e-9 at {cycling[-1][0] * 1e3:.0f} ms and below it the runs hold a "
                   "bounded 1-10 mm limit cycle, as scheme 2 does at large tau_c"
                   + (f" (from {only[0] * 1e3:.0f} ms on nothing else; below that the smallest K_p still grow)."
                      if only and only[0] > cycling[0][0] else "."))
    bounded = [r["tau_c"] for r in s2 if class_of(r) in ("settled", "limit_cycle")]
    pp = [r["window_pp_mm"] for r in s2 if r["tau_c"] >= TAU_S]
    if bounded:
        out.append(f"* Scheme 2: unstable below tau_c = {min(bounded) * 1e3:.0f} ms, a limit cycle above "
                   f"({min(pp):.1f}-{max(pp):.1f} mm p-p from tau_s = {TAU_S} s on); it never settles. The linear model "
                   f"puts the stability limit at tau_s = {TAU_S * 1e3:.0f} ms, about {TAU_S / min(bounded):.1f}x higher.")
    return out


def _scheme2_rows(rows: list[dict]) -> list[str]:
    out = ["| tau_c (ms) | class | p-p last 1 s (mm) | final error (mm) |", "|---|---|---|---|"]
    for r in rows:
        fe = "-" if r["final_error_mm"] is None else f"{r['final_error_mm']:+.2f}"
        pp = "-" if r["window_pp_mm"] is None else f"{r['window_pp_mm']:.2f}"
        out.append(f"| {r['tau_c'] * 1e3:.1f} | {class_of(r)} | {pp} | {fe} |")
    return out


def _prediction_text(s3: list[dict], s2: list[dict]) -> list[str]:
    s2_stable = [r["tau_c"] for r in s2 if class_of(r) in ("settled", "limit_cycle")]
    s2_from = min(s2_stable) if s2_stable else None
    settled_s2 = [r["tau_c"] for r in s2 if class_of(r) == "settled"]
    return [
        f"* Scheme 2, [4.6]: the linear model is stable for every K_E only for tau_c > tau_s = {TAU_S} s "
        "(section 4.3.2, figures 4.11-4.12). Measured: bounded (limit cycle or settled) from tau_c = "
        + ("-" if s2_from is None else f"{s2_from * 1e3:.0f} ms")
        + "; settled at "
        + (", ".join(f"{t * 1e3:.0f}" for t in settled_s2) + " ms" if settled_s2 else "no tau_c")
        + ". The thesis's own simulation (SIM14) and experiment (EXP9) keep a 2-4 mm limit cycle at 0.5 s "
        "(sections 4.4, 5.5): the root locus predicts where the oscillation stops growing, not that it stops.",
        "* Scheme 3, [4.7]: with complex zeros the dominant roots approach the zeros as the error "
        "shrinks, so the locus ends in the left half plane at every grid point: the linear model "
        "never predicts instability at the target itself. For tau_c < tau_s it predicts conditional "
        "stability (figure 4.19): unstable for K_E < K_crit = (tau_s - tau_c) / (tau_c K_p) "
        "(Routh; the python-control locus agrees), i.e. for switching-error oscillations larger than "
        "a_crit. Small tau_c and small K_p shrink a_crit: the thesis's 'lower values of tau_c ... "
        "may show instability with large position errors' (section 4.3.3). The white contours on the "
        "map are a_crit = 0.5, 1, 2, 5 mm; the table above gives a_crit at the measured boundary.",
        "* The lines [4.10] (real/complex zeros), [4.11] (damping ratio 0.707) and [4.17] (the mean "
        "switch line of figure 4.18, tau_c / K_p = 11.25e5 N s m^-3) are drawn on the map; the "
        "analysis's 'good' point (25 ms, 22.2e-9) satisfies both [4.11] and [4.17]; the thesis "
        "programmed (32 ms, 46e-9) as its power-of-two approximation (section 4.3.3), and its "
        "simulations moved to the EXP12 gains (32 ms, 92e-9), twice that K_p (section 4.4).",
    ]
