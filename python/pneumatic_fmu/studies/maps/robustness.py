"""docs/robustness-map.md: Monte Carlo of EXP12 with the thesis gains (tau_c 32 ms,
K_p 92e-9 m^3/N) over load, friction, supply pressure and valve switching delay.

Run with ``pneumatic-fmu docs robustness-map`` (``--reuse``: redo text and plots from the CSV).
"""

from __future__ import annotations

import datetime
import functools
from pathlib import Path

import numpy as np

from pneumatic_fmu.core import paths
from pneumatic_fmu.core.metrics import CLASS_WINDOW, held_settle_time
from pneumatic_fmu.core.scenarios import get
from pneumatic_fmu.masters import runner
from pneumatic_fmu.masters.registry import available_master
from pneumatic_fmu.studies.sweep.engine import columns, run_points
from pneumatic_fmu.studies.sweep.points import make_points, parse_sample
from pneumatic_fmu.studies.sweep.plot import CLASS_COLORS, CLASSES, class_of, histograms
from pneumatic_fmu.studies.sweep.table import read_rows, write_csv

CASE = "EXP12"
RUNS, SEED = 1000, 1
# (sample spec, label, why this range)
SAMPLES = [
    ("load.m=uniform(17,47)", "mass (kg)", "the masses of Table 3.3 (17, 37, 47 kg)"),
    ("friction.F_C,friction.F_static=uniform(11,33)", "Coulomb friction F_C (N)",
     "22 N (Table 4.2) +-50 %; break-away friction kept equal to it, as in the defaults"),
    ("friction.C_FV=uniform(37.5,112.5)", "viscous friction C_FV (N s/m)",
     "75 N s/m +-50 % (the coefficient before the first reversal, which covers EXP12's move)"),
    ("source.p0,initial.p1,initial.p2=uniform(4.8e5,6.5e5)", "supply pressure (bar abs)",
     "4.80 bar abs (SIM9/EXP5, 'approximately 4 bar gauge', Table 3.3) to 6.50 bar abs "
     "(Table 4.2, the 5.5 bar gauge of the control tests); the chambers start at supply (closed mode)"),
    ("valve.switchDelay=uniform(0.005,0.020)", "switching delay (ms)",
     "5-20 ms around the 10 ms bound of section 4.3.1 (AC solenoids: half to two mains cycles)"),
]
UNIT = {"source.p0": (1e-5, "bar abs"), "valve.switchDelay": (1e3, "ms")}
DATA = paths.DOCS / "maps"


def _spec_names() -> list[str]:
    return [parse_sample(spec).names[0] for spec, _, _ in SAMPLES]


def _rows(workers: int, reuse: bool, master: str) -> tuple[list[dict], Path]:
    path = DATA / "robustness_exp12.csv"
    if reuse and path.is_file():
        return read_rows(path), path
    samples = [parse_sample(spec) for spec, _, _ in SAMPLES]
    points = make_points([], samples, RUNS, SEED)
    rows = run_points(CASE, points, workers=workers, master=master)
    return rows, write_csv(rows, columns(list(points[0])), path)


@functools.cache
def _duration() -> float:
    return get(CASE).duration


def settle(row: dict) -> float | None:
    """The run's settle time if it then holds +-1 mm for at least the last second of the record."""
    return None if row["error"] else held_settle_time(row["settle_time_s"], _duration())


def in_position(row: dict) -> bool:
    """Inside +-1 mm of the target from some instant to the end of the record, over at least
    its last second (a limit cycle passing through the band at the end is not in position)."""
    return settle(row) is not None


def _spearman(x: np.ndarray, y: np.ndarray) -> float:
    from scipy.stats import spearmanr

    return float(spearmanr(x, y).statistic)


def _effects(rows: list[dict]) -> list[tuple[str, float, float, float, list[float], list[tuple[float, float]]]]:
    """Per sampled parameter: Spearman rho with |final error|, settle time and in-position,
    and the share in position per quintile of the parameter (with the quintiles' ranges)."""
    ok = [r for r in rows if not r["error"]]
    err = np.array([abs(r["final_error_mm"]) for r in ok])
    settle_t = np.array([np.inf if settle(r) is None else settle(r) for r in ok])
    inpos = np.array([in_position(r) for r in ok], dtype=float)
    out = []
    for (spec, label, _), name in zip(SAMPLES, _spec_names()):
        x = np.array([r[name] for r in ok])
        edges = np.quantile(x, np.linspace(0, 1, 6))
        idx = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, 4)
        shares = [float(inpos[idx == q].mean()) for q in range(5)]
        out.append((label, _spearman(x, err), _spearman(x, settle_t), _spearman(x, inpos), shares,
                    [(edges[q], edges[q + 1]) for q in range(5)]))
    return out


def _share_grid(rows: list[dict], xname: str, yname: str, bins: int = 5):
    """Share in position over equal-count bins of two drawn quantities: (x edges, y edges, share[y, x])."""
    ok = [r for r in rows if not r["error"]]
    x, y = np.array([r[xname] for r in ok]), np.array([r[yname] for r in ok])
    inpos = np.array([in_position(r) for r in ok], dtype=float)
    ex, ey = np.quantile(x, np.linspace(0, 1, bins + 1)), np.quantile(y, np.linspace(0, 1, bins + 1))
    ix = np.clip(np.searchsorted(ex, x, side="right") - 1, 0, bins - 1)
    iy = np.clip(np.searchsorted(ey, y, side="right") - 1, 0, bins - 1)
    share = np.array([[inpos[(ix == i) & (iy == j)].mean() for i in range(bins)] for j in range(bins)])
    return ex, ey, share


def _scatter(rows: list[dict], path: Path) -> Path:
    import matplotlib.pyplot as plt

    ok = [r for r in rows if not r["error"]]
    fig, axes = plt.subplots(2, 3, figsize=(14, 8.5))
    pp = np.array([r["window_pp_mm"] for r in ok])
    for ax, (spec, label, _), name in zip(axes.flat, SAMPLES, _spec_names()):
        f = UNIT.get(name, (1.0, ""))[0]
        x = np.array([r[name] for r in ok]) * f
        for c, color in zip(CLASSES, CLASS_COLORS):
            sel = np.array([class_of(r) == c for r in ok])
            if sel.any():
                ax.scatter(x[sel], pp[sel], s=7, color=color, label=c, alpha=0.8)
        ax.axhline(1.0, color="black", lw=0.8, ls=":")
        ax.set_xlabel(label)
        ax.set_ylabel("p-p last 1 s (mm)")
        ax.set_yscale("log")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8, loc="upper right")
    ex, ey, share = _share_grid(rows, "valve.switchDelay", "load.m")
    ax = axes[1, 2]
    mesh = ax.pcolormesh(ex * 1e3, ey, share * 100, cmap="RdYlGn", vmin=50, vmax=100)
    for j in range(share.shape[0]):
        for i in range(share.shape[1]):
            ax.text((ex[i] + ex[i + 1]) / 2 * 1e3, (ey[j] + ey[j + 1]) / 2, f"{100 * share[j, i]:.0f}",
                    ha="center", va="center", fontsize=8)
    fig.colorbar(mesh, ax=ax, label="% in position")
    ax.set_xlabel("switching delay (ms), fifths of the draws")
    ax.set_ylabel("mass (kg), fifths of the draws")
    fig.suptitle(f"EXP12 with the thesis gains: {len(ok)} Monte Carlo runs (seed {SEED}); dotted: 1 mm p-p",
                 fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def _first_failure(rows: list[dict], name: str) -> float | None:
    """The smallest value of ``name`` among the runs not in position."""
    bad = [r[name] for r in rows if not in_position(r)]
    return min(bad) if bad else None


def _verdict(rows: list[dict]) -> list[str]:
    """The reading of the result for the thesis gains, every number computed from the rows."""
    n = len(rows)
    out_rows = [r for r in rows if not in_position(r)]
    unstable = sum(1 for r in rows if class_of(r) == "unstable")
    kinds = sorted({class_of(r) for r in out_rows})
    text = (f"tau_c = 32 ms, K_p = 92e-9 m^3/N hold the piston within +-1 mm in {100 * (n - len(out_rows)) / n:.0f} % "
            "of the runs across the whole spread, and "
            + ("no run goes unstable" if unstable == 0 else f"{unstable} runs go unstable") + ".")
    first_bad = _first_failure(rows, "valve.switchDelay")
    if first_bad is None:
        return [text + " Every run is in position: the gains carry over to the whole spread."]
    fast = [r for r in rows if r["valve.switchDelay"] < first_bad]
    slow = [r for r in rows if r["valve.switchDelay"] >= first_bad]

    def share(rs: list[dict]) -> str:
        return f"{100 * sum(map(in_position, rs)) / len(rs):.0f} % of {len(rs)}" if rs else "no runs"

    light, heavy = ([r for r in slow if (r["load.m"] < 32.0) == is_light] for is_light in (True, False))
    text += (f" Every one of the {len(fast)} runs with a switching delay below {first_bad * 1e3:.1f} ms"
             + (" (the thesis assumed 10 ms, section 4.3.1)" if first_bad > 0.010 else "")
             + " is in position, whatever its mass, friction and supply pressure in the ranges above: the gains "
             "tuned at one rig condition (section 4.4) carry over to those. The "
             f"{len(out_rows)} runs out of position are {' and '.join(kinds)}, all with a slower valve; from "
             f"{first_bad * 1e3:.1f} ms on, {share(light)} runs with a load below 32 kg are in position and "
             f"{share(heavy)} with 32 kg or more. What the gains do not tolerate is a slower valve, worst with "
             "a light load: the solenoid delay is the quantity to measure before reusing them.")
    return [text]


def write(workers: int = 2, reuse: bool = False, master: str = "native") -> Path:
    master = available_master(master)
    DATA.mkdir(parents=True, exist_ok=True)
    rows, csv_path = _rows(workers, reuse, master)
    ok = [r for r in rows if not r["error"]]
    n = len(rows)
    n_in = sum(in_position(r) for r in rows)
    n_fe = sum(1 for r in ok if abs(r["final_error_mm"]) <= 1.0)
    counts = {c: sum(1 for r in rows if class_of(r) == c) for c in CLASSES}
    effects = sorted(_effects(rows), key=lambda e: -abs(e[3]))
    png_s = _scatter(rows, DATA / "robustness_exp12_scatter.png")
    png_h = histograms(rows, DATA / "robustness_exp12_hist.png", f"EXP12 with the thesis gains: {n} runs",
                       duration=_duration())
    settle_in = np.array([settle(r) for r in rows if in_position(r)])
    passing = sum(1 for r in ok if r["settle_time_s"] is not None and not in_position(r))
    cmd = " ".join(f"--sample '{spec}'" for spec, _, _ in SAMPLES)
    lines = [
        "# Robustness of the thesis gains: Monte Carlo of EXP12",
        "",
        f"Generated by `scripts/pneumatic-fmu docs robustness-map` on {datetime.date.today()} (do not edit by hand): "
        f"{n} runs of EXP12 (Table 5.1: scheme 3, tau_c 32 ms, K_p 92e-9 m^3/N, K_sw 0.16 s^2/m, "
        f"30 -> 130 mm, 3 s, {master} master, 1 ms) with five plant quantities drawn independently and "
        "uniformly, the same as",
        "",
        "```",
        f"scripts/sweep EXP12 {cmd} --runs {RUNS} --seed {SEED} --out {csv_path.relative_to(paths.REPO)}",
        "```",
        "",
        "| quantity | range | why |",
        "|---|---|---|",
        *[f"| `{spec.split('=')[0]}` | {spec.split('=', 1)[1]} | {why} |" for spec, _, why in SAMPLES],
        "",
        "Everything else is the plant default (Table 4.2). 'In position' means inside +-1 mm of the "
        f"target from some instant to the end of the record and over at least its last {CLASS_WINDOW:g} s "
        "(the classification window): the thesis's 'typically within +-1 mm' (section 5.8). "
        f"{passing} runs are inside the band at the end but entered it for the last time within the last "
        "second (an oscillation passing through it as the record ends); they are not in position.",
        "",
        "## Result",
        "",
        f"* **{n_in} of {n} runs ({100 * n_in / n:.1f} %) end in position**; "
        f"{n_fe} ({100 * n_fe / n:.1f} %) have |final error| <= 1 mm at 3 s (a limit cycle's phase at "
        "that instant decides some of them).",
        "* Classification: " + ", ".join(f"{c} {v}" for c, v in counts.items() if v) + "; in position: "
        + ", ".join(f"{sum(1 for r in rows if class_of(r) == c and in_position(r))} of the {c}"
                    for c, v in counts.items() if v)
        + " (a 1-2 mm limit cycle can stay inside +-1 mm).",
        *([f"* Every run with a switching delay below {1e3 * first_bad:.1f} ms ends in position."]
          if (first_bad := _first_failure(rows, "valve.switchDelay")) is not None else []),
        (f"* Settle time of the runs in position: median {np.median(settle_in):.2f} s, "
         f"90 % below {np.quantile(settle_in, 0.9):.2f} s (EXP12 at the defaults: "
         f"{runner.run(CASE)[1].settle_time_s:.3f} s)."
         if settle_in.size else "* No run settles."),
        "",
        f"![scatter](maps/{png_s.name})",
        "",
        "Last panel: the share in position over fifths of the switching delay and of the mass.",
        "",
        f"![histograms](maps/{png_h.name})",
        "",
        "## Which quantity matters",
        "",
        "Spearman rank correlation of each drawn quantity with |final error|, with the settle time "
        "(never settling ranks last) and with being in position; then the share in position in "
        "each fifth of the quantity's range of draws (lowest fifth first). Sorted by the last "
        "correlation.",
        "",
        "| quantity | rho, abs final error | rho, settle time | rho, in position | in position per fifth (low -> high) |",
        "|---|---:|---:|---:|---|",
    ]
    for label, r_err, r_settle, r_in, shares, ranges in effects:
        f = next((UNIT[n_][0] for (s_, l_, _), n_ in zip(SAMPLES, _spec_names()) if l_ == label and n_ in UNIT), 1.0)
        cells = ", ".join(f"{100 * s:.0f} % ({lo * f:.3g}-{hi * f:.3g})" for s, (lo, hi) in zip(shares, ranges))
        lines.append(f"| {label} | {r_err:+.2f} | {r_settle:+.2f} | {r_in:+.2f} | {cells} |")
    top = effects[0]
    ex, ey, share = _share_grid(rows, "valve.switchDelay", "load.m")
    j, i = np.unravel_index(np.argmin(share), share.shape)
    lines += [
        "",
        f"The quantity that matters most is the **{top[0]}** (rho {top[3]:+.2f} with being in "
        f"position; {100 * top[4][0]:.0f} % in position in its lowest fifth, {100 * top[4][-1]:.0f} % in its "
        f"highest), then the {effects[1][0]} (rho {effects[1][3]:+.2f}). Together: the worst cell of the last "
        f"panel, switching delay {ex[i] * 1e3:.1f}-{ex[i + 1] * 1e3:.1f} ms with {ey[j]:.0f}-{ey[j + 1]:.0f} kg, "
        f"has {100 * share[j, i]:.0f} % of its runs in position.",
        "",
        "## What this says about the thesis gains",
        "",
        *_verdict(rows),
        "",
    ]
    return paths.write_doc("robustness-map.md", lines)
