"""The whole method of chapter 4 on one plant FMU: identify, design, verify, refine.

1. Open-loop tests (section 4.3.1, Table 4.1): full strokes both ways (stroke, open-loop
   arrival time, A_p/m), then reversal strokes from several start positions to a common
   switch point; the decelerating trajectories give K_sw raw, the pressures the
   actuation delay, and the thesis's correction gives K_sw for the controller.
2. tau_s (section 4.3.2): exhaust steps with the piston held against the end stops.
3. Root locus of schemes 2 and 3 and the gain rules (:mod:`~pneumatic_fmu.tuning.design`).
4. Closed-loop verification with the real DualModeController (:mod:`~pneumatic_fmu.tuning.closed_loop`)
   and, if the proposed step is not near critically damped, a bounded refinement
   (:mod:`~pneumatic_fmu.tuning.verify`).
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np
from fmpy import read_model_description

from . import design, experiments, interface, verify
from .closed_loop import StepResponse, step_response
from .identify import STOP_ZONE, Mechanics, PressureLag, SwitchingCurve, arrival_time, fit_mechanics, fit_pressure_lag, fit_switching_curve
from .plant import PlantModel

# Table 4.1 on the measured stroke: starts at 0, 30, 60, 90, 120 mm and the switch at
# 150 mm of a 300 mm stroke, i.e. at these fractions of the stroke from the low end.
START_FRACTIONS = (0.0, 0.1, 0.2, 0.3, 0.4)
SWITCH_FRACTION = 0.5
SWITCH_BACKOFF = 0.7  # if the fastest stroke runs into the far stop, switch at 0.7 x the distance
SWITCH_RETRIES = 4
DEFAULT_STEP_LENGTH = 0.100  # m: the thesis's 30 -> 130 mm
STEP_END_MARGIN = 0.05  # fraction of the stroke a target keeps from the end stops


class TuneError(RuntimeError):
    pass


@dataclass
class Options:
    params: dict[str, Any] = field(default_factory=dict)
    target: float | None = None  # m; default: the plant's start + 100 mm
    duration: float = 3.0  # s of the verified step
    strokes: int = len(START_FRACTIONS)
    area: float | None = None  # m^2, A_p if the user knows it
    mass: float | None = None  # kg, m if the user knows it
    max_evaluations: int = 30
    comm_step: float = 1e-3  # s


@dataclass
class ControllerInfo:
    path: Path
    sample_period: float  # s, mode 1
    thesis_gains: dict[str, Any]  # the FMU's defaults: EXP12 of Table 5.1


def controller_info(path: str | Path) -> ControllerInfo:
    path = Path(path).resolve()
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such controller FMU")
    md = read_model_description(str(path))
    start = {v.name: v.start for v in md.modelVariables}
    missing = [n for n in (*interface.GAINS, interface.MODE1_RATE) if n not in start]
    if missing:
        raise TuneError(f"{path.name} lacks the controller parameters {missing}")
    gains = {interface.SCHEME: int(start[interface.SCHEME]), interface.K_SW: float(start[interface.K_SW]),
             interface.TAU_C: float(start[interface.TAU_C]), interface.K_P: float(start[interface.K_P])}
    return ControllerInfo(path, 1.0 / float(start[interface.MODE1_RATE]), gains)


@dataclass
class Identified:
    x0: float  # m: where the plant starts
    x_min: float  # m: end stops
    x_max: float
    full: dict[int, experiments.Stroke]  # direction -> full stroke from x0
    reversals: list[experiments.Stroke]
    curve: SwitchingCurve
    mechanics: Mechanics
    held: list[experiments.HeldTest]
    lag: PressureLag
    area: float | None  # m^2: A_p, given by the user or derived from a given mass
    mass: float | None  # kg
    area_given: bool

    @property
    def stroke(self) -> float:
        return self.x_max - self.x_min


@dataclass
class Verified:
    label: str
    gains: dict[str, Any]
    response: StepResponse
    assessment: verify.Assessment


@dataclass
class TuneResult:
    plant: Path
    params: dict[str, Any]
    controller: ControllerInfo
    identified: Identified
    proposal: design.Proposal
    start: float
    target: float
    targets: verify.Targets
    verified: dict[str, Verified]  # "proposed", "scheme 2", "thesis", "final"
    refinement: verify.Refinement | None
    gains: dict[str, Any]

    @property
    def final(self) -> Verified:
        return self.verified["final"]


Progress = Callable[[str, int], Any]  # (description, total) -> a tqdm-like bar


def _no_progress(desc: str, total: int):
    return contextlib.nullcontext(_Null())


class _Null:
    def update(self, n: int = 1) -> None:
        pass

    def set_postfix_str(self, s: str) -> None:
        pass


def identify(model: PlantModel, controller: ControllerInfo, opts: Options,
             progress: Progress = _no_progress) -> Identified:
    n_rev = max(2, min(opts.strokes, len(START_FRACTIONS)))
    with progress("open-loop tests", 2 + n_rev + 2) as bar:
        full = {}
        for d in (+1, -1):
            full[d] = experiments.full_stroke(model, d)
            bar.update()
        x0 = full[+1].x_start
        x_max, x_min = full[+1].x_stop, full[-1].x_stop
        if x_max < x0 - experiments.MOVED or x_min > x0 + experiments.MOVED:
            raise TuneError("full thrust with chamber 2 to exhaust moved the piston toward -x: the plant's "
                            f"sign convention is not the coupling interface's ({interface.VALVE2} = true drives +x)")
        if x_max - x_min < 10 * experiments.MOVED:
            raise TuneError(f"the piston moved only {1e3 * (x_max - x_min):.1f} mm between the stops")
        length = x_max - x_min
        x_switch = x_min + SWITCH_FRACTION * length
        reversals: list[experiments.Stroke] = []
        k_brake = 0.0
        for f in np.linspace(START_FRACTIONS[0], START_FRACTIONS[-1], n_rev):
            x_start = None if f == 0.0 else x_min + f * length
            for _ in range(SWITCH_RETRIES + 1):
                s = experiments.reversal_stroke(model, x_start, x_switch, k_brake)
                if s.x_stop < x_max - STOP_ZONE * length:
                    break
                if reversals:  # a later start may not hit the stop the first one missed
                    raise TuneError(f"the reversal stroke from {1e3 * s.x_start:.1f} mm ran into the end stop")
                # the fastest stroke ran into the far stop: switch earlier (start positions unchanged)
                x_switch = x_min + SWITCH_BACKOFF * (x_switch - x_min)
            else:
                raise TuneError("every reversal stroke ran into the far end stop before it stopped")
            reversals.append(s)
            # braking parabola for reaching the next start: this stroke's own stopping distance
            vc = s.record.v[s.i_reverse]
            k_brake = max(k_brake, (s.x_stop - s.record.x[s.i_reverse]) / (vc * vc))
            bar.update()
        held = []
        for end in (-1, +1):
            held.append(experiments.held_test(model, end))
            bar.update()
    curve = fit_switching_curve(reversals, controller.sample_period, opts.comm_step)
    mech = fit_mechanics([full[+1], full[-1], *reversals], x_min, x_max)
    lag = fit_pressure_lag(held)
    area = mass = None
    if opts.area is not None:
        area, mass = opts.area, opts.area / mech.a_over_m
    elif opts.mass is not None:
        mass, area = opts.mass, opts.mass * mech.a_over_m
    return Identified(x0, x_min, x_max, full, reversals, curve, mech, held, lag, area, mass,
                      opts.area is not None)


def _step_target(ident: Identified, opts: Options) -> float:
    lo = ident.x_min + STEP_END_MARGIN * ident.stroke
    hi = ident.x_max - STEP_END_MARGIN * ident.stroke
    if opts.target is not None:
        if not (lo <= opts.target <= hi):
            raise TuneError(f"target {opts.target} m is outside [{lo:.4f}, {hi:.4f}] m "
                            f"(the stroke between the end stops less {STEP_END_MARGIN:.0%} at each end)")
        return opts.target
    up = ident.x0 + DEFAULT_STEP_LENGTH
    return up if up <= hi else max(lo, ident.x0 - DEFAULT_STEP_LENGTH)


def tune(plant_path: str | Path, controller_path: str | Path, opts: Options,
         progress: Progress = _no_progress) -> TuneResult:
    ctrl = controller_info(controller_path)
    with PlantModel(plant_path, opts.params, opts.comm_step) as model:
        ident = identify(model, ctrl, opts, progress)
    start = ident.x0
    target = _step_target(ident, opts)
    direction = 1 if target >= start else -1
    arrival = arrival_time(ident.full[direction], target)
    if arrival is None:
        raise TuneError(f"full thrust from {start:.4f} m never reached the target {target:.4f} m")
    targets = verify.Targets(arrival)

    proposal = design.propose(ident.mechanics.a_over_m, ident.lag.tau_s, ident.lag.dp_max,
                         list(zip(ident.curve.v_reverse, ident.curve.dp_reverse)))
    k_sw = ident.curve.k_corrected
    proposed = {interface.SCHEME: 3, interface.K_SW: k_sw, interface.TAU_C: proposal.tau_c3, interface.K_P: proposal.k_p3}
    scheme2 = {interface.SCHEME: 2, interface.K_SW: k_sw, interface.TAU_C: proposal.tau_c2, interface.K_P: 0.0}

    def run(gains: dict[str, Any]) -> StepResponse:
        return step_response(model.path, ctrl.path, model.params, gains, start, target, opts.duration,
                             opts.comm_step)

    verified: dict[str, Verified] = {}
    with progress("closed-loop verification", 3) as bar:
        for label, gains in (("proposed", proposed), ("scheme 2", scheme2), ("thesis", ctrl.thesis_gains)):
            r = run(gains)
            verified[label] = Verified(label, gains, r, verify.assess(r, targets))
            bar.update()

    refinement = None
    candidates = [verified["proposed"], verified["scheme 2"]]
    if not verified["proposed"].assessment.near_critical and opts.max_evaluations > 0:
        with progress("refinement (scipy Nelder-Mead)", opts.max_evaluations) as bar:
            def on_trial(tr: verify.Trial) -> None:
                a = tr.assessment
                st = "-" if a.settle_time is None else f"{a.settle_time:.3f}"
                bar.set_postfix_str(f"overshoot {a.overshoot * 1e3:.2f} mm, settle {st} s")
                bar.update()

            refinement = verify.refine(run, proposed, targets, opts.duration, opts.max_evaluations, on_trial,
                                  verified["proposed"].response)
        best = refinement.best
        candidates.append(Verified("refined", best.gains, best.response, best.assessment))
    final = min(candidates, key=lambda c: c.assessment.cost(opts.duration))
    verified["final"] = Verified("final", final.gains, final.response, final.assessment)
    gains = {interface.SCHEME: int(final.gains[interface.SCHEME]), interface.K_SW: float(final.gains[interface.K_SW]),
             interface.TAU_C: float(final.gains[interface.TAU_C]), interface.K_P: float(final.gains[interface.K_P])}
    return TuneResult(model.path, dict(model.params), ctrl, ident, proposal, start, target, targets,
                      verified, refinement, gains)
