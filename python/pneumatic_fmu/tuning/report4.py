"""The TOML and the summary of ``scripts/tune --scheme 4`` (:mod:`tune4`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import tomli_w

from . import chamber_fit, interface
from .report import _drop_none, _num
from .tune4 import Check, Tune4Result


def _check(c: Check) -> dict[str, Any]:
    return {"settle_s": _num(c.settle, 4), "final_error_m": _num(c.final_error, 3),
            "max_error_last_1s_m": _num(c.max_error_last, 3), "switches_last_1s": c.switches_last,
            "in_position_at_end": c.in_position, "limit_s": _num(c.limit, 4), "meets": c.meets,
            "misses": c.misses or None}


def as_toml_dict(r: Tune4Result) -> dict[str, Any]:
    f, cf, ident = r.fit, r.fit.chamber, r.identified
    out: dict[str, Any] = {interface.SCHEME: 4}
    out.update({k: _num(v, 6) for k, v in f.values.items()})
    out["plant"] = {
        "fmu": r.plant.name,
        "parameters": dict(r.params),
        "start_position_m": _num(ident.x0),
        "end_stops_m": [_num(ident.x_min), _num(ident.x_max)],
        "area_from": f.area_from,
        "A_over_m_m2_per_kg": _num(ident.mechanics.a_over_m, 5),
        "orifice_areas_per_piston_area": {k: _num(cf.values[k], 5) for k in
                                          (chamber_fit.SUPPLY1, chamber_fit.SUPPLY2,
                                           chamber_fit.EXHAUST1, chamber_fit.EXHAUST2)},
        "chamber_fit_fixed_from_priors": {k: _num(v, 4) for k, v in cf.fixed.items()} or None,
        "chamber_fit_rms_kPa": _num(cf.rms_step_kpa, 3),
        "chamber_fit_samples": cf.samples,
        "chamber_model_rms_over_held_records_kPa": {k: _num(x, 3) for k, x in cf.simulated_rms_kpa.items()},
        "viscous_friction_per_stroke_Ns_per_m": {"before_a_reversal": [_num(v, 4) for v in f.viscous_plain],
                                                 "after_a_reversal": [_num(v, 4) for v in f.viscous_reversed]},
        "breakaway_N": [_num(v, 4) for v in f.breakaway] or None,
        "warnings": list(f.warnings) or None,
    }
    ver: dict[str, Any] = {"start_m": _num(r.start), "target_m": _num(r.target),
                           "open_loop_arrival_s": _num(r.arrival, 4)}
    for label, c in r.checks.items():
        ver[label] = _check(c)
    out["verification"] = ver
    return _drop_none(out)


def write_toml(r: Tune4Result, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    head = (f"# DualModeController scheme 4 model identified by scripts/tune --scheme 4 for {r.plant.name}.\n"
            "# Top level: the controller's own parameter names. [plant]: the identification's figures;\n"
            "# [verification]: the closed-loop step against the targets of docs/precision.md.\n")
    path.write_text(head + tomli_w.dumps(as_toml_dict(r)))
    return path


def _fmt(c: Check) -> str:
    st = "-" if c.settle is None else f"{c.settle:.3f} s"
    return (f"within +-0.1 mm at {st} (limit {c.limit:.3f} s), final error {c.final_error * 1e3:+.3f} mm, "
            f"{c.switches_last} switches in the last 1 s, inPosition {'true' if c.in_position else 'false'}: "
            + ("meets the targets" if c.meets else "MISSES: " + "; ".join(c.misses)))


def summary(r: Tune4Result) -> str:
    f, ident = r.fit, r.identified
    v = f.values
    lines = [f"plant {r.plant.name} {r.params or ''}".rstrip(),
             f"  stroke {1e3 * ident.x_min:.1f} .. {1e3 * ident.x_max:.1f} mm, start {1e3 * ident.x0:.1f} mm, "
             f"full-thrust arrival at {1e3 * r.target:.0f} mm {r.arrival:.3f} s",
             f"  A_p/m {ident.mechanics.a_over_m:.4g} m^2/kg: A {v['scheme4.model.A']:.4g} m^2 ({f.area_from}), "
             f"m {v['scheme4.model.m']:.3f} kg",
             f"  chamber fit: RMS {f.chamber.rms_step_kpa:.3f} kPa over {f.chamber.samples} samples; integrated "
             "over the held-piston records " + ", ".join(f"{k} {x:.2f}" for k, x in f.chamber.simulated_rms_kpa.items())
             + " kPa"
             + (", fixed from priors " + ", ".join(f"{k} = {x:g}" for k, x in f.chamber.fixed.items())
                if f.chamber.fixed else "")]
    lines += [f"  {k} = {x:.6g}" for k, x in v.items()]
    lines += [f"  warning: {w}" for w in f.warnings]
    for label, c in r.checks.items():
        lines.append(f"  {label}: {_fmt(c)}")
    return "\n".join(lines)
