"""Plots of a sweep's rows (``pneumatic-fmu sweep --plot``).

Two grids: heat maps of the classification and of the settle time over the two swept
quantities (a settle time counts where the run then stays inside +-1 mm for at least the
last second of the record, :func:`pneumatic_fmu.core.metrics.held_settle_time`), with the thesis's cases at the same step and scheme marked (the EXP and SIM
points of Tables 5.1 and 4.3). One grid: the metrics against the swept quantity.
Monte Carlo: histograms of the metrics and the classification counts. Open-loop scenarios
(no target) show the stroke time and peak velocity instead of the settling metrics.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import BoundaryNorm, ListedColormap  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

from pneumatic_fmu.core import scenarios  # noqa: E402
from pneumatic_fmu.core.metrics import CLASS_WINDOW, held_settle_time  # noqa: E402

CLASSES = ("settled", "moving", "limit_cycle", "unstable", "failed")
CLASS_COLORS = ("#4daf4a", "#a6d96a", "#fdae61", "#d7191c", "#7f7f7f")


SETTLE_LABEL = f"settle time into +-1 mm, held >= {CLASS_WINDOW:g} s (s)"


def class_of(row: dict) -> str:
    return "failed" if row.get("error") else row["classification"]


def settle_of(row: dict, duration: float | None) -> float | None:
    """The run's settle time where it then holds +-1 mm for the last second or more of its
    ``duration`` s record, else None (``duration`` None: the settle time as recorded)."""
    if row.get("error"):
        return None
    return row["settle_time_s"] if duration is None else held_settle_time(row["settle_time_s"], duration)


def _edges(values: np.ndarray, log: bool) -> np.ndarray:
    v = np.log(values) if log else values
    if len(v) == 1:
        e = np.array([v[0] - 0.5, v[0] + 0.5]) if not log else np.array([v[0] - 0.1, v[0] + 0.1])
    else:
        mid = (v[1:] + v[:-1]) / 2
        e = np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])
    return np.exp(e) if log else e


def grid_arrays(rows: list[dict], xname: str, yname: str, value) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """x values, y values and value(row) on the (y, x) grid (NaN where value is None)."""
    xs = np.array(sorted({r[xname] for r in rows}))
    ys = np.array(sorted({r[yname] for r in rows}))
    z = np.full((len(ys), len(xs)), np.nan)
    for r in rows:
        v = value(r)
        if v is not None:
            z[np.searchsorted(ys, r[yname]), np.searchsorted(xs, r[xname])] = v
    return xs, ys, z


def thesis_points(scn: scenarios.Scenario, xname: str, yname: str, scheme: int) -> list[tuple[str, float, float]]:
    """(cases, x, y) of the closed-loop cases with the same step and scheme as ``scn`` and no
    plant changes (the thesis's gain experiments and simulations); cases at the same point
    share one label ("EXP12/SIM16")."""
    at: dict[tuple[float, float], list[str]] = {}
    for cid, s in scenarios.load_all().items():
        if s.kind != "closed_loop" or s.plant or (s.start, s.target) != (scn.start, scn.target):
            continue
        if int(s.controller.get("scheme", 3)) != scheme:
            continue
        values = {**s.plant, **s.controller}
        if xname in values and yname in values:
            at.setdefault((float(values[xname]), float(values[yname])), []).append(cid)
    return [("/".join(ids), x, y) for (x, y), ids in at.items()]


def heat_maps(rows: list[dict], scn: scenarios.Scenario, x: tuple[str, bool], y: tuple[str, bool],
              path: Path, title: str = "", scale: dict[str, tuple[float, str]] | None = None,
              extra: Any = None) -> Path:
    """Classification and settle-time maps over (x, y) (open loop: the stroke time instead);
    ``scale`` maps a name to (factor, unit label).

    ``extra(ax, to_x, to_y)`` may draw more on both panels (predicted boundaries).
    """
    scale = scale or {}
    (xname, xlog), (yname, ylog) = x, y
    fx, ux = scale.get(xname, (1.0, xname))
    fy, uy = scale.get(yname, (1.0, yname))
    xs, ys, cls = grid_arrays(rows, xname, yname, lambda r: CLASSES.index(class_of(r)))
    col, label = ("settle_time_s", SETTLE_LABEL) if scn.kind == "closed_loop" else OPEN_LOOP_PANELS[0]
    value = _value(col, scn.duration)
    _, _, second = grid_arrays(rows, xname, yname, lambda r: None if r.get("error") else value(r))
    ex, ey = _edges(xs, xlog) * fx, _edges(ys, ylog) * fy
    scheme = int(rows[0].get("scheme", scn.controller.get("scheme", 3)))
    marks = thesis_points(scn, xname, yname, scheme)
    fig, axes = plt.subplots(1, 2, figsize=(13, 5.4), sharey=True)
    cmap = ListedColormap(CLASS_COLORS)
    axes[0].pcolormesh(ex, ey, cls, cmap=cmap, norm=BoundaryNorm(np.arange(len(CLASSES) + 1) - 0.5, len(CLASSES)))
    present = sorted({int(v) for v in cls[np.isfinite(cls)]})
    classes = axes[0].legend(handles=[Patch(color=CLASS_COLORS[i], label=CLASSES[i]) for i in present],
                             loc="upper left", fontsize=8, framealpha=0.9)
    axes[0].add_artist(classes)  # kept when extra() adds a legend of its own
    axes[0].set_title("classification (last 1 s of the record)", fontsize=10)
    mesh = axes[1].pcolormesh(ex, ey, np.ma.masked_invalid(second), cmap="viridis")
    axes[1].set_facecolor("#d0d0d0")
    fig.colorbar(mesh, ax=axes[1], label=label + "; grey: none")
    axes[1].set_title(label.split(" (")[0].split(",")[0], fontsize=10)
    for ax in axes:
        if xlog:
            ax.set_xscale("log")
        if ylog:
            ax.set_yscale("log")
        ax.set_xlabel(ux)
        if extra is not None:
            extra(ax, fx, fy)
        for cid, mx, my in marks:
            ax.plot(mx * fx, my * fy, marker="o", ms=6, mfc="white", mec="black", ls="none")
            ax.annotate(cid, (mx * fx, my * fy), textcoords="offset points", xytext=(5, 4), fontsize=8,
                        bbox=dict(boxstyle="round,pad=0.15", fc="white", alpha=0.75, lw=0))
        ax.set_xlim(ex[0], ex[-1])
        ax.set_ylim(ey[0], ey[-1])
    axes[0].set_ylabel(uy)
    fig.suptitle(title or f"{scn.id}: {len(rows)} runs", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


CURVE_PANELS = (("window_pp_mm", "p-p last 1 s (mm)"), ("settle_time_s", SETTLE_LABEL),
                ("final_error_mm", "final error (mm)"))
HIST_PANELS = (("final_error_mm", "final error (mm)"), ("settle_time_s", SETTLE_LABEL),
               ("overshoot_mm", "overshoot (mm)"), ("window_pp_mm", "p-p last 1 s (mm)"), ("t90_s", "t90 (s)"))
# an open-loop run has no target: its stroke instead
OPEN_LOOP_PANELS = (("stroke_time_s", "stroke time to the far end (s)"), ("peak_velocity", "peak velocity (m/s)"),
                    ("window_pp_mm", "p-p last 1 s (mm)"))


def _label(col: str, label: str, duration: float | None) -> str:
    return "settle time into +-1 mm (s)" if col == "settle_time_s" and duration is None else label


def _value(col: str, duration: float | None):
    """Row -> the panel's value (a held settle time for ``settle_time_s``)."""
    return (lambda r: settle_of(r, duration)) if col == "settle_time_s" else (lambda r: r[col])


def curves(rows: list[dict], name: str, log: bool, path: Path, title: str = "",
           scale: dict[str, tuple[float, str]] | None = None, extra: Any = None, *, duration: float | None = None,
           panels: Sequence[tuple[str, str]] = CURVE_PANELS) -> Path:
    """``panels`` (column, label; p-p on a log axis) against one swept quantity;
    ``settle_time_s`` is shown where held (:func:`settle_of`, records of ``duration`` s);
    ``extra(axes, factor)`` may add more."""
    factor, label_x = (scale or {}).get(name, (1.0, name))
    ok = sorted((r for r in rows if not r.get("error")), key=lambda r: r[name])
    x = np.array([r[name] for r in ok]) * factor
    fig, axes = plt.subplots(len(panels), 1, figsize=(8, 2.7 * len(panels)), sharex=True)
    for ax, (col, label) in zip(axes, panels):
        value, label = _value(col, duration), _label(col, label, duration)
        y = np.array([np.nan if value(r) is None else value(r) for r in ok], dtype=float)
        ax.plot(x, y, color="0.6", lw=0.8)
        for c, color in zip(CLASSES, CLASS_COLORS):
            sel = np.array([class_of(r) == c for r in ok])
            if sel.any():
                ax.plot(x[sel], y[sel], "o", ms=4, color=color, label=c)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        if log:
            ax.set_xscale("log")
        if col == "window_pp_mm":
            ax.set_yscale("log")
    if extra is not None:
        extra(axes, factor)
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel(label_x)
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _bins(v: np.ndarray, n: int = 40) -> np.ndarray | int:
    """``n`` bins, or one bin per value of a quantity sampled on a lattice (t90 on the 1 ms
    communication grid), so that bins do not alias with the lattice."""
    values = np.unique(v)
    if 1 < values.size <= 2 * n:
        pitch = np.min(np.diff(values))
        if np.allclose(np.round((values - values[0]) / pitch) * pitch, values - values[0], atol=pitch * 1e-6):
            return np.arange(values[0] - pitch / 2, values[-1] + pitch, pitch)
    return n


def histograms(rows: list[dict], path: Path, title: str = "", *, duration: float | None = None,
               panels: Sequence[tuple[str, str]] = HIST_PANELS) -> Path:
    """Histograms of up to five metrics (``panels``: column, label) and the classification
    counts of runs of ``duration`` s."""
    ok = [r for r in rows if not r.get("error")]
    fig, axes = plt.subplots(2, 3, figsize=(13, 7))
    for ax in axes.flat[len(panels):-1]:
        ax.set_visible(False)
    for ax, (col, label) in zip(axes.flat, panels[:5]):
        value, label = _value(col, duration), _label(col, label, duration)
        v = np.array([value(r) for r in ok if value(r) is not None], dtype=float)
        missing = len(ok) - len(v)
        if v.size:
            ax.hist(v, bins=_bins(v), color="C0", alpha=0.85)
        ax.set_xlabel(label + (f"; {missing} runs: none" if missing else ""), fontsize=9)
        ax.grid(alpha=0.3)
    counts = [sum(1 for r in rows if class_of(r) == c) for c in CLASSES]
    axes[1, 2].bar(range(len(CLASSES)), counts, color=CLASS_COLORS)
    axes[1, 2].set_xticks(range(len(CLASSES)), CLASSES, rotation=20, fontsize=8)
    axes[1, 2].set_ylabel("runs")
    fig.suptitle(title or f"{len(rows)} runs", fontsize=11)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_sweep(rows: list[dict], scn: scenarios.Scenario, grids: Sequence, samples: Sequence, path: Path) -> Path:
    """The plot that suits the sweep: heat maps (two grids), curves (one), histograms (samples)."""
    title = f"{scn.id}: {len(rows)} runs"
    if len(grids) == 2 and not samples:
        return heat_maps(rows, scn, (grids[0].names[0], grids[0].log), (grids[1].names[0], grids[1].log),
                         path, title)
    open_loop = scn.kind != "closed_loop"
    if len(grids) == 1 and not samples:
        return curves(rows, grids[0].names[0], grids[0].log, path, title, duration=scn.duration,
                      panels=OPEN_LOOP_PANELS if open_loop else CURVE_PANELS)
    return histograms(rows, path, title, duration=scn.duration, panels=OPEN_LOOP_PANELS if open_loop else HIST_PANELS)
