"""Outputs of a tuning run: the TOML of gains and figures, and the report directory
(figures after chapter 4's and an index.md that explains each in two lines)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import tomli_w

from . import identify, interface
from .design import ERROR_BAND, ERROR_LARGE, ERROR_SMALL, Locus, _decel_state, _switch_curve_v
from .tune import TuneResult


def _num(x: float | None, digits: int = 6) -> float | None:
    if x is None or not math.isfinite(x):
        return None
    return float(f"{x:.{digits}g}")


def _drop_none(d: dict) -> dict:
    return {k: (_drop_none(v) if isinstance(v, dict) else v) for k, v in d.items() if v is not None}


# ----------------------------------------------------------------------------- TOML
def as_toml_dict(r: TuneResult) -> dict[str, Any]:
    ident, c, lag, mech, prop = r.identified, r.identified.curve, r.identified.lag, r.identified.mechanics, r.proposal
    gains = {interface.SCHEME: r.gains[interface.SCHEME], interface.K_SW: _num(r.gains[interface.K_SW], 4),
             interface.TAU_C: _num(r.gains[interface.TAU_C], 4), interface.K_P: _num(r.gains[interface.K_P], 4)}
    plant = {
        "fmu": r.plant.name,
        "parameters": {k: v for k, v in r.params.items()},
        "start_position_m": _num(ident.x0),
        "end_stops_m": [_num(ident.x_min), _num(ident.x_max)],
        "arrival_time_s": _num(r.targets.arrival_time, 4),
        "Ksw_raw": _num(c.k_raw, 4),
        "Ksw_raw_standard_error": _num(c.k_raw_se, 2),
        "actuation_delay_s": _num(c.delay, 4),
        "actuation_delays_s": [_num(d, 4) for d in c.delays],
        "sample_period_s": _num(c.sample_period, 4),
        "communication_step_s": _num(c.comm_step, 4),
        "Ksw_corrected": _num(c.k_corrected, 4),
        "Ksw_stopping_distance": _num(c.k_direct, 4),
        "reversal_velocities_m_per_s": [_num(v, 4) for v in c.v_reverse],
        "A_over_m_m2_per_kg": _num(mech.a_over_m, 5),
        "piston_area_m2": _num(ident.area, 5),
        "mass_kg": _num(ident.mass, 5),
        "mass_or_area_from": None if ident.area is None else ("--area" if ident.area_given else "--mass"),
        "friction_coulomb_over_m_m_per_s2": _num(mech.coulomb_over_m, 4),
        "friction_viscous_over_m_per_s": _num(mech.viscous_over_m, 4),
        "friction_pressure_over_m_m2_per_kg": _num(mech.cfp_over_m, 4),
        "friction_at_sliding_dp_over_m_m_per_s2": _num(mech.friction_over_m, 4),
        "sliding_dp_Pa": _num(mech.sliding_dp, 4),
        "identification_warnings": list(mech.warnings) or None,
        "tau_s_s": _num(lag.tau_s, 4),
        "dp_max_Pa": _num(lag.dp_max, 4),
        "pressure_dead_time_s": _num(lag.dead_time, 4),
        "tau_s_proxy": lag.proxy,
        "held_piston_displacement_m": _num(lag.displacement, 3),
        "tau_chamber_s": {f"chamber{s.chamber} {s.volume}": _num(s.tau, 4) for s in lag.steps},
    }
    design = {
        "phase_plane_tau_c_over_Kp_Ns_per_m3": _num(prop.ratio, 4),
        "Kp_over_tau_c_m3_per_Ns": _num(prop.kp_per_tau_c, 4),
        "scheme3_tau_c_eq411_s": _num(prop.tau_c3_eq411, 4),
        "scheme3_tau_c_s": _num(prop.tau_c3, 4),
        "scheme3_Kp_m3_per_N": _num(prop.k_p3, 4),
        "scheme3_zero_damping": _num(prop.locus3.zero_damping(), 3),
        "scheme3_stable_below_error_m": _num(prop.locus3.critical_error, 3),
        "scheme2_tau_c_s": _num(prop.tau_c2, 4),
        "scheme2_stable_for_all_gains": bool(prop.locus2.stable),
    }
    ver = {"start_m": _num(r.start), "target_m": _num(r.target),
           "settle_deadline_s": _num(r.targets.deadline, 4)}
    for label, v in r.verified.items():
        entry = {k: (_num(x, 4) if isinstance(x, float) else x) for k, x in v.assessment.as_dict().items()}
        entry["gains"] = {k: (_num(x, 4) if isinstance(x, float) else x) for k, x in v.gains.items()}
        ver[label] = entry
    out: dict[str, Any] = dict(gains)
    out["plant"] = plant
    out["design"] = design
    out["verification"] = ver
    if r.refinement is not None:
        out["refinement"] = {"co_simulations": r.refinement.runs,
                             "stopped_near_critically_damped": r.refinement.stopped_early}
    return _drop_none(out)


def write_toml(r: TuneResult, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    head = (f"# DualModeController gains proposed by scripts/tune for {r.plant.name}.\n"
            "# Top level: the controller's own parameter names. [plant]: the identified figures;\n"
            "# [design]: the rule values; [verification]: the verified steps against the targets.\n")
    path.write_text(head + tomli_w.dumps(as_toml_dict(r)))
    return path


# ----------------------------------------------------------------------------- summary
def summary(r: TuneResult) -> str:
    ident, c, lag, mech, prop = r.identified, r.identified.curve, r.identified.lag, r.identified.mechanics, r.proposal
    lines = [f"plant {r.plant.name} {r.params or ''}".rstrip(),
             f"  stroke {1e3 * ident.x_min:.1f} .. {1e3 * ident.x_max:.1f} mm, start {1e3 * ident.x0:.1f} mm, "
             f"full-thrust arrival at {1e3 * r.target:.0f} mm {r.targets.arrival_time:.3f} s",
             f"  K_sw raw {c.k_raw:.4f} s^2/m, actuation delay {1e3 * c.delay:.1f} ms (+ sample "
             f"{1e3 * c.sample_period:.1f} ms + step {1e3 * c.comm_step:.1f} ms) -> corrected {c.k_corrected:.4f}"
             f" (stopping distances: {c.k_direct:.4f})",
             f"  A_p/m {mech.a_over_m:.4g} m^2/kg"
             + (f" (m {ident.mass:.2f} kg, A_p {ident.area:.4g} m^2)" if ident.mass else ""),
             f"  friction/m {mech.friction_over_m:.4g} m/s^2 at the sliding |p1 - p2| "
             f"{mech.sliding_dp / 1e5:.2f} bar (F_C/m {mech.coulomb_over_m:.4g}, C_P/m {mech.cfp_over_m:.3g})",
             *(f"  warning: {w}" for w in mech.warnings),
             f"  tau_s {lag.tau_s:.3f} s, Delta p_M {lag.dp_max / 1e5:.2f} bar ({lag.proxy})",
             f"  design: tau_c/K_p {prop.ratio:.4g} N s/m^3 (K_p/tau_c {prop.kp_per_tau_c:.3g}); scheme 3 tau_c "
             f"{1e3 * prop.tau_c3:.1f} ms K_p {prop.k_p3:.3g}; scheme 2 tau_c {prop.tau_c2:.3f} s",
             f"  targets: overshoot <= 1 mm, in +-1 mm to the end, settle <= {r.targets.deadline:.3f} s"]
    for label, v in r.verified.items():
        a = v.assessment
        st = "-" if a.settle_time is None else f"{a.settle_time:.3f} s"
        g = v.gains
        lines.append(f"  {label:9s} scheme {g[interface.SCHEME]} Ksw {g[interface.K_SW]:.4f} tau_c {1e3 * g[interface.TAU_C]:.1f} ms "
                     f"Kp {g[interface.K_P]:.3g}: overshoot {1e3 * a.overshoot:.2f} mm, settle {st}, final error "
                     f"{1e3 * a.final_error:+.2f} mm, {a.classification}, "
                     f"{'meets' if a.meets else 'MISSES'} the targets")
    if r.refinement is not None:
        lines.append(f"  refinement: {r.refinement.runs} co-simulations"
                     + (", stopped at a near critically damped step" if r.refinement.stopped_early else ""))
    return "\n".join(lines)


# ----------------------------------------------------------------------------- figures
def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _label(ax, xlabel: str, ylabel: str | None, title: str, legend_loc: str = "best") -> None:
    ax.set_xlabel(xlabel)
    if ylabel is not None:
        ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=7, loc=legend_loc)
    ax.grid(alpha=0.3, which="both")


def _save(fig, path: Path) -> None:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    _plt().close(fig)


def fig_phase_plane(r: TuneResult, path: Path) -> None:
    plt = _plt()
    c = r.identified.curve
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4.6))
    for s in r.identified.reversals:
        rec = s.record
        seg = slice(s.i_start, s.i_stop + 1)
        a1.plot(1e3 * rec.x[seg], s.direction * rec.v[seg], lw=1.2,
                label=f"start {1e3 * s.x_start:.0f} mm")
        a1.plot(1e3 * rec.x[s.i_reverse], s.direction * rec.v[s.i_reverse], "k|", ms=10)
    _label(a1, "position x, mm", "velocity, m/s", "Open-loop trajectories (figure 4.3); | = valve reversal")
    vmax = 0.0
    for v, d in c.points:
        a2.plot(v, 1e3 * d, ".", ms=2, color="0.5")
        vmax = max(vmax, float(np.max(v)))
    vv = np.linspace(0, 1.05 * vmax, 100)
    a2.plot(vv, 1e3 * c.k_raw * vv ** 2, "b-", label=f"fit K_sw = {c.k_raw:.4f} s^2/m")
    a2.plot(vv, 1e3 * c.k_corrected * vv ** 2, "r-",
            label=f"corrected for {1e3 * c.total_delay:.0f} ms: {c.k_corrected:.4f}")
    a2.plot(vv, 1e3 * r.gains[interface.K_SW] * vv ** 2, "g--", label=f"verified: {r.gains[interface.K_SW]:.4f}")
    vc = np.array(c.v_reverse)
    dc = [s.direction * (s.x_stop - s.record.x[s.i_reverse]) for s in r.identified.reversals]
    a2.plot(vc, 1e3 * np.array(dc), "ks", ms=5, mfc="none", label="stop distance from the command")
    _label(a2, "velocity |v|, m/s", "distance to the stop, mm",
           "Decelerating trajectories and switching curve (figure 4.4)")
    _save(fig, path)


def fig_pressure_lag(r: TuneResult, path: Path) -> None:
    plt = _plt()
    lag = r.identified.lag
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.4))
    for ax, volume in zip(axes, ("dead volume", "full stroke")):
        for s in (s for s in lag.steps if s.volume == volume):
            line, = ax.plot(s.t, s.y / 1e5, lw=1.5, label=f"chamber {s.chamber}")
            ax.plot(s.t, identify._lag(s.t, s.dp_max, s.tau, s.dead_time) / 1e5, "--", color=line.get_color(),
                    label=f"fit tau = {1e3 * s.tau:.1f} ms, dead time {1e3 * s.dead_time:.0f} ms")
        _label(ax, "time from the valve step, s", "Delta p, bar", f"Held piston, chamber at its {volume}")
        if volume == "dead volume":
            t_end = max(s.dead_time + 6 * s.tau for s in lag.steps if s.volume == volume)
            ax.set_xlim(0, min(t_end, float(max(s.t[-1] for s in lag.steps))))
    fig.suptitle(f"Delta p = Delta p_M (1 - exp(-t / tau)) (figure 4.8): tau_s at mid-stroke = "
                 f"{lag.tau_s:.3f} s", fontsize=11)
    _save(fig, path)


def _plot_locus(ax, loc: Locus, title: str, lim: float | None = None) -> None:
    loci = loc.loci
    for b in range(loci.shape[1]):
        ax.plot(loci[:, b].real, loci[:, b].imag, "-", lw=1.2, color="C0")
    ax.plot(loc.open_poles.real, loc.open_poles.imag, "kx", ms=9, label="open-loop poles")
    if loc.open_zeros.size:
        ax.plot(loc.open_zeros.real, loc.open_zeros.imag, "ko", ms=8, mfc="none", label="zeros (K_E -> inf)")
    band = ", ".join(f"{p.real:.3g}{p.imag:+.3g}j" for p in loc.band_poles if p.imag >= 0)
    ax.plot(loc.band_poles.real, loc.band_poles.imag, "r*", ms=12,
            label=f"poles at |e| = {1e3 * ERROR_BAND:.0f} mm: {band}")
    ax.axvline(0, color="k", lw=0.6)
    ax.axhline(0, color="k", lw=0.6)
    if lim is None:
        lim = 1.4 * max(np.max(np.abs(loc.band_poles)), np.max(np.abs(loc.open_poles)) + 1e-9,
                        np.max(np.abs(loc.open_zeros)) if loc.open_zeros.size else 0.0)
    ax.set_xlim(-lim, 0.5 * lim)
    ax.set_ylim(-lim, lim)
    _label(ax, "Re s, 1/s", "Im s, 1/s", title, "lower left")


def fig_root_locus(r: TuneResult, path: Path) -> None:
    plt = _plt()
    p = r.proposal
    fig, axes = plt.subplots(1, 3, figsize=(16, 5))
    _plot_locus(axes[0], p.locus2, f"Scheme 2, tau_c = {p.tau_c2:.3f} s > tau_s (figure 4.12)",
                lim=8.0 / r.identified.lag.tau_s)
    _plot_locus(axes[1], p.locus3, f"Scheme 3, tau_c = {1e3 * p.tau_c3:.1f} ms, K_p = {p.k_p3:.3g} m^3/N "
                                   "(figure 4.15)")
    ax = axes[2]
    for i, loc in enumerate(p.locus3_family):
        for b in range(loc.loci.shape[1]):
            ax.plot(loc.loci[:, b].real, loc.loci[:, b].imag, "-", lw=1, color=f"C{i}",
                    label=f"tau_c = {1e3 * loc.tau_c:.0f} ms" if b == 0 else None)
        ax.plot(loc.open_zeros.real, loc.open_zeros.imag, "o", mfc="none", color=f"C{i}")
    ax.plot(p.locus3.open_poles.real, p.locus3.open_poles.imag, "kx", ms=9)
    ax.axvline(0, color="k", lw=0.6)
    ax.axhline(0, color="k", lw=0.6)
    lim = 1.4 * float(np.max(np.abs(p.locus3_family[-1].open_zeros)))
    ax.set_xlim(-lim, 0.5 * lim)
    ax.set_ylim(-lim, lim)
    _label(ax, "Re s, 1/s", None, f"Scheme 3 at tau_c/K_p = {p.ratio:.3g} N s/m^3 (figure 4.19)", "lower left")
    _save(fig, path)


def fig_switch_line(r: TuneResult, path: Path) -> None:
    plt = _plt()
    p, lag, mech = r.proposal, r.identified.lag, r.identified.mechanics
    fig, ax = plt.subplots(figsize=(7, 5))
    k_l = lag.dp_max
    vtop = 0.0
    dp = np.linspace(-0.999 * k_l, 0, 200)
    ax.plot(_switch_curve_v(dp, mech.a_over_m, lag.tau_s, k_l), dp / 1e5, "k-",
            label="c = +1 into the origin")
    for sp in p.switch_points:
        ts = np.linspace(0, 3 * lag.tau_s, 400)
        st = np.array([_decel_state(t, sp.v0, sp.dp0, mech.a_over_m, lag.tau_s, k_l) for t in ts])
        past = (st[:, 1] < 0) & (st[:, 0] <= sp.v)
        stop = int(np.argmax(past)) if past.any() else len(ts)
        path_v = np.append(st[:stop, 0], sp.v)
        path_dp = np.append(st[:stop, 1], sp.dp)
        ax.plot(path_v, path_dp / 1e5, "--", lw=1, color="C0")
        vtop = max(vtop, float(np.max(path_v)))
        ax.plot(sp.v0, sp.dp0 / 1e5, "C0*", ms=9)
        ax.plot(sp.v, sp.dp / 1e5, "ro", ms=5)
    vmax = 1.05 * vtop
    ax.plot([0, vmax], [0, -p.ratio * vmax / 1e5], "r-", lw=1.5,
            label=f"mean switch line: tau_c/K_p = {p.ratio:.3g} N s/m^3")
    ax.set_xlim(0, vmax)
    lo = min(min(sp.dp for sp in p.switch_points), -p.ratio * vmax)
    hi = max(max(sp.dp0 for sp in p.switch_points), 0.0)
    ax.set_ylim(1.3 * lo / 1e5, 0.2 * abs(lo) / 1e5 + 1.3 * hi / 1e5)
    _label(ax, "velocity y2, m/s", "Delta p y3, bar", "Phase plane y3-y2 at zero error (eqs 4.16-4.17, figure 4.18)")
    _save(fig, path)


def fig_step(r: TuneResult, path: Path) -> None:
    plt = _plt()
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
    styles = {"final": ("k-", 2.0), "thesis": ("C1--", 1.4), "proposed": ("C0:", 1.4), "scheme 2": ("C2-.", 1.0)}
    for label in ("scheme 2", "proposed", "thesis", "final"):
        v = r.verified[label]
        a = v.assessment
        st = "-" if a.settle_time is None else f"{a.settle_time:.3f} s"
        style, lw = styles[label]
        name = {"final": "tuned", "thesis": "thesis gains (EXP12)", "proposed": "rules",
                "scheme 2": "scheme 2 rule"}[label]
        txt = f"{name}: overshoot {1e3 * a.overshoot:.2f} mm, settle {st}"
        for ax in (a1, a2):
            ax.plot(v.response.t, 1e3 * v.response.x, style, lw=lw, label=txt)
    for ax in (a1, a2):
        ax.axhline(1e3 * r.target, color="0.3", lw=0.8)
        ax.axvline(r.targets.deadline, color="r", lw=0.8, ls=":")
        ax.grid(alpha=0.3)
        ax.set_ylabel("x, mm")
    a2.axhspan(1e3 * r.target - 1, 1e3 * r.target + 1, color="g", alpha=0.12, label="+-1 mm")
    a2.set_ylim(1e3 * r.target - 4, 1e3 * r.target + 4)
    a1.legend(fontsize=8, loc="lower right")
    a1.set_title(f"Verified step {1e3 * r.start:.0f} -> {1e3 * r.target:.0f} mm; red: settle deadline "
                 f"{r.targets.deadline:.3f} s (1.3 x arrival {r.targets.arrival_time:.3f} s + 0.1 s)")
    a2.set_xlabel("time, s")
    _save(fig, path)


def fig_refinement(r: TuneResult, path: Path) -> None:
    plt = _plt()
    trials = r.refinement.trials
    fig, ax = plt.subplots(figsize=(7, 4.5))
    cost = [t.cost for t in trials]
    meets = [t.assessment.meets for t in trials]
    n = np.arange(len(trials))
    ax.semilogy(n, cost, "k-", lw=0.8)
    ax.semilogy(n[np.array(meets)], np.array(cost)[np.array(meets)], "go", label="meets the targets")
    ax.semilogy(n[~np.array(meets)], np.array(cost)[~np.array(meets)], "rx", label="misses")
    _label(ax, "co-simulation", "score (settle / arrival + 0.25 per mm overshoot; > 100: misses)",
           "Bounded Nelder-Mead refinement of tau_c, K_p, K_sw")
    _save(fig, path)


def write_report(r: TuneResult, out_dir: str | Path, toml_path: Path | None = None) -> Path:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    figs = [("phase_plane.png", fig_phase_plane), ("pressure_lag.png", fig_pressure_lag),
            ("root_locus.png", fig_root_locus), ("switch_line.png", fig_switch_line),
            ("step_response.png", fig_step)]
    if r.refinement is not None:
        figs.append(("refinement.png", fig_refinement))
    for name, fn in figs:
        fn(r, out / name)
    (out / "index.md").write_text(index_md(r, toml_path))
    return out / "index.md"


def index_md(r: TuneResult, toml_path: Path | None) -> str:
    ident, c, lag, mech, p = r.identified, r.identified.curve, r.identified.lag, r.identified.mechanics, r.proposal
    fin, th = r.verified["final"].assessment, r.verified["thesis"].assessment
    params = ", ".join(f"`{k}={v}`" for k, v in r.params.items()) or "defaults"
    rows = []
    for label, v in r.verified.items():
        a, g = v.assessment, v.gains
        st = "-" if a.settle_time is None else f"{a.settle_time:.3f}"
        rows.append(f"| {label} | {g[interface.SCHEME]} | {g[interface.K_SW]:.4f} | {1e3 * g[interface.TAU_C]:.1f} | {g[interface.K_P]:.3g} | "
                    f"{1e3 * a.overshoot:.2f} | {st} | {1e3 * a.final_error:+.2f} | {a.classification} | "
                    f"{'yes' if a.meets else 'no'} |")
    mass = (f"m = {ident.mass:.2f} kg, A_p = {ident.area:.4g} m^2 (from `{'--area' if ident.area_given else '--mass'}`)"
            if ident.mass else "m and A_p separately: not observable through the coupling interface (give `--area` or `--mass`)")
    lines = [
        f"# Controller tuning for {r.plant.name}",
        "",
        f"Plant parameters: {params}. Generated by `scripts/tune`; gains in "
        + (f"`{toml_path.name}`." if toml_path else "the TOML written with `--out`."),
        "",
        "## Identified plant figures",
        "",
        "| figure | value |",
        "|---|---|",
        f"| end stops, start | {1e3 * ident.x_min:.1f} / {1e3 * ident.x_max:.1f} mm, start {1e3 * ident.x0:.1f} mm |",
        f"| K_sw raw (parabola fit, section 4.3.1) | {c.k_raw:.4f} s^2/m |",
        f"| actuation delay (measured) + sample period + step | {1e3 * c.delay:.1f} + {1e3 * c.sample_period:.1f}"
        f" + {1e3 * c.comm_step:.1f} ms |",
        f"| K_sw corrected (eq 4.4) | {c.k_corrected:.4f} s^2/m |",
        f"| K_sw from stopping distances (check) | {c.k_direct:.4f} s^2/m |",
        f"| A_p/m | {mech.a_over_m:.4g} m^2/kg; {mass} |",
        f"| friction/m at the sliding \\|p1 - p2\\| of {mech.sliding_dp / 1e5:.2f} bar | {mech.friction_over_m:.4g} m/s^2"
        f" (F_C/m {mech.coulomb_over_m:.4g} m/s^2, C_P/m {mech.cfp_over_m:.3g} m^2/kg) |",
        f"| tau_s (section 4.3.2) | {lag.tau_s:.3f} s ({lag.proxy}) |",
        f"| Delta p_M | {lag.dp_max / 1e5:.2f} bar |",
        f"| tau_c/K_p from the phase plane (eq 4.17) | {p.ratio:.4g} N s/m^3, i.e. K_p = tau_c x {p.kp_per_tau_c:.3g} |",
        "",
        *([f"**Identification warning**: {w}." for w in mech.warnings] + [""] if mech.warnings else []),
        "## Verified steps",
        "",
        f"Step {1e3 * r.start:.0f} -> {1e3 * r.target:.0f} mm; targets: overshoot <= 1 mm, within +-1 mm to the end "
        f"of the run, settled by {r.targets.deadline:.3f} s (1.3 x the open-loop arrival time "
        f"{r.targets.arrival_time:.3f} s + 0.1 s).",
        "",
        "| gains | scheme | K_sw | tau_c, ms | K_p, m^3/N | overshoot, mm | settle, s | final error, mm | class | targets |",
        "|---|---|---|---|---|---|---|---|---|---|",
        *rows,
        "",
        f"Tuned against the thesis gains: overshoot {1e3 * fin.overshoot:.2f} vs {1e3 * th.overshoot:.2f} mm, settle "
        f"{fin.settle_time if fin.settle_time is None else round(fin.settle_time, 3)} vs "
        f"{th.settle_time if th.settle_time is None else round(th.settle_time, 3)} s.",
        "",
        "## Figures",
        "",
        "![phase plane](phase_plane.png)",
        "",
        f"**phase_plane.png**: left, the {len(ident.reversals)} full-thrust strokes of Table 4.1 from their start"
        " positions with the valve reversal marked (figure 4.3); right, every decelerating point as distance to the"
        " stop against speed with the least-squares parabola (figure 4.4).",
        f"The red parabola moves each point back by the distance covered in the {1e3 * c.total_delay:.0f} ms of"
        " measured delay, sample period and communication step (eq 4.4); squares are the stopping distances from"
        " the command itself, the green dashed curve the K_sw that passed verification.",
        "",
        "![pressure lag](pressure_lag.png)",
        "",
        "**pressure_lag.png**: the exhaust step of each chamber with the piston held against an end stop, at its"
        " dead volume (left) and at its full-stroke volume (right), each fitted with Delta p_M (1 - e^(-t/tau))"
        " after a dead time (figure 4.8).",
        f"A chamber's time scale is proportional to its volume, so tau_s at mid-stroke is the mean of its two"
        f" end values: {lag.tau_s:.3f} s; the piston moved {1e3 * lag.displacement:.2f} mm during these tests.",
        "",
        "![root locus](root_locus.png)",
        "",
        "**root_locus.png**: python-control root loci of the linearised loop (eqs 4.5-4.7) for the equivalent"
        f" relay gain K_E from about zero (an error of {ERROR_LARGE:.0f} m) to Delta p_M /"
        f" {1e6 * ERROR_SMALL:.0f} um, with the closed-loop poles at a 1 mm error starred: scheme 2 (tau_c ="
        f" {p.tau_c2 / r.identified.lag.tau_s:.2f} tau_s, {'stable' if p.locus2.stable else 'not stable'} for"
        " every K_E) and scheme 3 as proposed.",
        f"Right: scheme 3 at the plant's tau_c/K_p for decreasing tau_c (figure 4.19); the proposed tau_c keeps the"
        f" loop stable for every error below {1e3 * p.locus3.critical_error:.1f} mm, i.e. inside the +-1 mm band.",
        "",
        "![switch line](switch_line.png)",
        "",
        "**switch_line.png**: the (velocity, Delta p) plane at zero position error (eqs 4.12-4.16): from each"
        " measured mode-2 initial state (stars, the states at the valve reversals) the c = -1 trajectory runs to"
        " the c = +1 trajectory into the origin (figure 4.18).",
        f"The mean slope of the lines through the switch points is the plant's tau_c/K_p = {p.ratio:.4g} N s/m^3"
        f" (eq 4.17; the thesis's rig gave 11.25e5), which with eq 4.11 gives tau_c = {1e3 * p.tau_c3_eq411:.1f} ms.",
        "",
        "![step response](step_response.png)",
        "",
        "**step_response.png**: the closed-loop step co-simulated with the DualModeController FMU for the tuned"
        " gains, the gains of the rules before refinement, the scheme-2 rule and the thesis's EXP12 gains (lower"
        " panel: the +-1 mm band).",
        "The red dotted line is the settle deadline; the tuned step must be in the band before it and stay there.",
    ]
    if r.refinement is not None:
        lines += [
            "",
            "![refinement](refinement.png)",
            "",
            f"**refinement.png**: the score of the proposed step and of each of the {r.refinement.runs} co-simulations"
            " of the bounded"
            " Nelder-Mead search (scipy) on log tau_c, log K_p, log K_sw around the rule values, run because the"
            " proposed step was not near critically damped.",
            "Green points meet the targets; the search stops at the first step that overshoots by at most 0.5 mm"
            " and settles within 1.1 x the arrival time + 20 ms, else after its budget, and keeps the best.",
        ]
    return "\n".join(lines) + "\n"
