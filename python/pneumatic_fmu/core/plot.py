"""Matplotlib (Agg) plots of one run: position with the target band, velocity, both
chamber pressures, and the valve command / controller mode."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .metrics import BAND, Metrics  # noqa: E402
from .results import CONTROLLER_PREFIX, Result  # noqa: E402


def _command(res: Result) -> np.ndarray | None:
    c = res.get(CONTROLLER_PREFIX + "command")
    if c is not None:
        return c.astype(float)
    v1, v2 = res.get("valve1.toExhaust"), res.get("valve2.toExhaust")
    if v1 is None or v2 is None:
        return None
    # +1: chamber 2 exhausts (drive towards +x); -1: chamber 1 exhausts; 0 otherwise
    return v2.astype(float) * (1 - v1.astype(float)) - v1.astype(float) * (1 - v2.astype(float))


def plot_result(res: Result, path: str | Path, title: str = "", metrics: Metrics | None = None,
                compare: Result | None = None, dpi: int = 110) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    t = res.t
    fig, axes = plt.subplots(5, 1, figsize=(8.5, 11.5), sharex=True,
                             gridspec_kw={"height_ratios": [3, 2, 2, 2, 1.3]})
    ax = axes[0]
    ax.plot(t, res.x * 1e3, color="C0", lw=1.2, label="piston.x")
    if compare is not None:
        ax.plot(compare.t, compare.x * 1e3, color="C7", lw=1.0, ls="--", label=compare.scenario)
    tx = res.get("target.x")
    if tx is not None and np.all(np.isfinite(tx)):
        xd = tx * 1e3
        ax.plot(t, xd, color="k", lw=0.8, ls=":", label="target")
        ax.fill_between(t, xd - BAND * 1e3, xd + BAND * 1e3, color="C2", alpha=0.25,
                        lw=0, label="+-1 mm")
    ax.set_ylabel("position (mm)")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    if metrics is not None and metrics.step_mm is not None:
        st = "-" if metrics.settle_time_s is None else f"{metrics.settle_time_s:.3f} s"
        up = metrics.step_mm >= 0
        ax.text(0.25 if up else 0.01, 0.04 if up else 0.97,
                f"{metrics.classification}; settle {st}; overshoot {metrics.overshoot_mm:.2f} mm; "
                f"final error {metrics.final_error_mm:+.2f} mm; p-p(0.3 s) {metrics.tail_pp_mm:.2f} mm",
                transform=ax.transAxes, va="bottom" if up else "top", fontsize=8,
                bbox=dict(boxstyle="round", fc="white", alpha=0.8))
    ax = axes[1]  # zoom on the position error around the target
    if tx is not None and np.all(np.isfinite(tx)):
        err = (tx - res.x) * 1e3
        ax.plot(t, err, color="C0", lw=1.0)
        if compare is not None and compare.has("target.x"):
            ax.plot(compare.t, (compare.columns["target.x"] - compare.x) * 1e3, color="C7", lw=0.9, ls="--")
        ax.axhspan(-BAND * 1e3, BAND * 1e3, color="C2", alpha=0.25, lw=0)
        ax.axhline(0, color="k", lw=0.6)
        lim = 5.0 if np.max(np.abs(err[t > t[-1] / 2])) < 4.0 else 25.0
        ax.set_ylim(-lim, lim)
        ax.set_ylabel("target - x (mm)")
    else:
        ax.plot(t, res.columns.get("piston.F_friction", t * np.nan), color="C5", lw=1.0)
        ax.set_ylabel("friction (N)")
    ax.grid(alpha=0.3)
    axes[2].plot(t, res.columns["piston.v"], color="C1", lw=1.0)
    if compare is not None:
        axes[2].plot(compare.t, compare.columns["piston.v"], color="C7", lw=0.9, ls="--")
    axes[2].set_ylabel("velocity (m/s)")
    axes[2].grid(alpha=0.3)
    ax = axes[3]
    for name, lab, col in (("chamber1.p", "p1", "C3"), ("chamber2.p", "p2", "C4")):
        if res.has(name):
            ax.plot(t, res.columns[name] / 1e5, color=col, lw=1.0, label=lab)
    if res.has("supply.p"):
        ax.plot(t, res.columns["supply.p"] / 1e5, color="k", lw=0.6, ls="--", label="supply")
    ax.set_ylabel("pressure (bar abs)")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax = axes[4]
    cmd = _command(res)
    if cmd is not None:
        ax.step(t, cmd, where="post", color="C0", lw=0.9, label="command")
    mode = res.get(CONTROLLER_PREFIX + "mode")
    if mode is not None:
        ax.step(t, mode.astype(float), where="post", color="C5", lw=0.9, alpha=0.8, label="mode")
    ax.set_ylabel("command / mode")
    ax.set_yticks([-1, 0, 1, 2, 3])
    ax.set_xlabel("time (s)")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    fig.suptitle(title or res.scenario, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path
