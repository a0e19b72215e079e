"""The measurements behind docs/precision.md's sections "Model error" and "Other plants"
(issue 25): scheme 4 over the precision steps P1-P6 with a wrong model, and on the ISO
6358 plant of tests/tuning_plants with its default and its identified model.

    python -m pneumatic_fmu.tuning.tables4 model-error
    python -m pneumatic_fmu.tuning.tables4 tuned PLANT.fmu   (PLANT: the ISO 6358 plant)
    python -m pneumatic_fmu.tuning.tables4 iso PLANT.fmu

Each run is 3 s on the native master (fmpy where its library is missing), 1 ms steps,
measured by :func:`tune4.measure` (within +-0.1 mm by the open-loop arrival + 0.15 s, no
valve switch in the last 1 s, inPosition true at the end). Prints markdown rows.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from pneumatic_fmu.core import paths

from . import tune4
from .identify import arrival_time
from .plant import PlantModel
from .tune import Options

STEP = 1e-3
FACTORS = (0.7, 1.3)
# the model errors: which scheme 4 parameters are scaled together
ERRORS = {
    "mass": (tune4.M,),
    "orifice areas": (tune4.A_SUPPLY, tune4.A_EXHAUST),
    "friction": (tune4.F_C, tune4.F_STATIC, tune4.C_FV, tune4.C_FV_REVERSED, tune4.C_FP),
}
# the ISO 6358 plant as issue 25 tried it: 37 kg, the project's bore, 8 ms valve dead time
IDENTIFY_LOAD = "scheme4.identifyLoad"
ISO_PLANT = {"mass": 37.0, "bore_area": 2.9e-3, "valve_dead_time": 0.008}
ISO_AREA = 2.9e-3
ISO_START = "start_position"


def precision_steps() -> dict[str, tuple[float, float]]:
    """P1-P6 of scenarios/precision/steps.toml: id -> (start, target), m."""
    from pneumatic_fmu.studies import precision

    return {cid: (s.start, s.target) for cid, s in precision.steps().items()}


def _cell(c: tune4.Check) -> str:
    st = "-" if c.settle is None else f"{c.settle:.3f}"
    cell = f"{st}, {c.final_error * 1e3:+.3f}, {c.switches_last}, {'yes' if c.in_position else 'no'}"
    return cell if c.meets else f"**{cell}**"


def arrival(plant: Path, params: dict[str, Any], start: float, target: float) -> float:
    """Open-loop full thrust from rest at ``start`` (closed mode) to ``target``, s."""
    from .experiments import Stroke

    d = 1 if target >= start else -1
    with PlantModel(plant, params, STEP) as model, model.run() as run:
        run.command(d)
        run.run_until(lambda r: d * (r.x - target) >= 0, 5.0)
        rec = run.record()
    t = arrival_time(Stroke(rec, 0, len(rec.t) - 1, d), target)
    if t is None:
        raise RuntimeError(f"full thrust from {start} m never reached {target} m")
    return t


def model_error() -> list[str]:
    plant, ctrl = paths.plant_fmu(), paths.controller_fmu()
    defaults = tune4.controller_defaults(ctrl)
    steps = precision_steps()
    limits = {cid: arrival(plant, {"initial.x": a}, a, b) + tune4.SETTLE_MARGIN for cid, (a, b) in steps.items()}
    rows, met, total = ["limits (open-loop arrival + 0.15 s): "
                        + ", ".join(f"{cid} {v:.3f}" for cid, v in limits.items())], 0, 0
    variants = [("none", {})] + [(f"{name} x{f:g}", {p: defaults[p] * f for p in names})
                                 for name, names in ERRORS.items() for f in FACTORS]
    # the mass without the online identification that replaces it during transport
    off = {IDENTIFY_LOAD: False}
    variants += [("none, identifyLoad off", off)] + [(f"mass x{f:g}, identifyLoad off", {**off, tune4.M: defaults[tune4.M] * f})
                                                     for f in FACTORS]
    for label, model in variants:
        cells = []
        for cid, (a, b) in steps.items():
            c = tune4.closed_loop_check(cid, plant, ctrl, {}, model, a, b, 3.0, STEP, limits[cid])
            cells.append(_cell(c))
            met, total = met + c.meets, total + 1
        rows.append(f"| {label} | " + " | ".join(cells) + " |")
    rows.append(f"\n{met} of {total} cells meet every target.")
    return rows


# the project plant's variants of tests/test_tuning*.py, and the true model of each
PROJECT = {
    "17 kg": ({"load.m": 17}, {tune4.M: 17.0}),
    "47 kg": ({"load.m": 47}, {tune4.M: 47.0}),
    "80 kg, 3x orifices": ({"load.m": 80, "valve.A_supply": 9.3e-6, "valve.A_exhaust": 13.8e-6},
                           {tune4.M: 80.0, tune4.A_SUPPLY: 9.3e-6, tune4.A_EXHAUST: 13.8e-6}),
    "4.8 bar gauge": ({"source.p0": 5.8e5, "initial.p1": 5.8e5, "initial.p2": 5.8e5}, {tune4.P_SUPPLY: 5.8e5}),
}


def tuned(iso_plant: Path) -> list[str]:
    """P1-P6 with the identified model on each plant (Jacobi), beside the controller's
    default model and, on the project plant, the plant's own parameters."""
    plant, ctrl = paths.plant_fmu(), paths.controller_fmu()
    steps = precision_steps()
    rows = []
    plants = [(name, plant, params, Options(params=dict(params)), true, "initial.x")
              for name, (params, true) in PROJECT.items()]
    plants.append(("ISO 25 kg", iso_plant, {}, Options(area=2.0e-3), None, ISO_START))
    for name, path, params, opts, true, start_name in plants:
        r = tune4.tune4(path, ctrl, opts, verify_default=False)
        limits = {cid: arrival(path, {**params, start_name: a}, a, b) + tune4.SETTLE_MARGIN
                  for cid, (a, b) in steps.items()}
        models = [("identified", r.fit.values), ("default model", {})]
        if true is not None:
            models.append(("plant's own", true))
        for label, model in models:
            cells = []
            for cid, (a, b) in steps.items():
                c = tune4.closed_loop_check(cid, path, ctrl, {**params, start_name: a} if start_name == ISO_START
                                            else params, model, a, b, 3.0, STEP, limits[cid])
                cells.append(_cell(c))
            rows.append(f"| {name} | {label} | " + " | ".join(cells) + " |")
        rows.append(f"| {name} | limits (s) | " + " | ".join(f"{v:.3f}" for v in limits.values()) + " |")
    return rows


def iso(plant: Path) -> list[str]:
    ctrl = paths.controller_fmu()
    r = tune4.tune4(plant, ctrl, Options(params=dict(ISO_PLANT), area=ISO_AREA), verify_default=False)
    lines = [f"identified: " + ", ".join(f"{k.split('.', 2)[-1]} {v:.4g}" for k, v in r.fit.values.items())]
    lines += [f"warning: {w}" for w in r.fit.warnings]
    steps = precision_steps()
    limits = {}
    for cid, (a, b) in steps.items():
        limits[cid] = arrival(plant, {**ISO_PLANT, ISO_START: a}, a, b) + tune4.SETTLE_MARGIN
    lines.append("limits: " + ", ".join(f"{cid} {v:.3f}" for cid, v in limits.items()))
    for coupling in ("jacobi", "gauss-seidel"):
        for label, model in (("default model", {}), ("identified", r.fit.values)):
            cells = []
            for cid, (a, b) in steps.items():
                c = tune4.closed_loop_check(cid, plant, ctrl, {**ISO_PLANT, ISO_START: a}, model, a, b, 3.0,
                                            STEP, limits[cid], coupling=coupling)
                cells.append(_cell(c))
            lines.append(f"| {coupling} | {label} | " + " | ".join(cells) + " |")
    return lines


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    paths.ensure_fmus()
    if argv[:1] == ["model-error"]:
        out = model_error()
    elif argv[:1] == ["tuned"] and len(argv) == 2:
        out = tuned(Path(argv[1]))
    elif argv[:1] == ["iso"] and len(argv) == 2:
        out = iso(Path(argv[1]))
    else:
        print(__doc__, file=sys.stderr)
        return 2
    print("\n".join(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
