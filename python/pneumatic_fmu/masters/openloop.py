"""The plant FMU alone, driven by an open-loop valve schedule (Tables 3.2-3.4).

Schedule (from the scenario's ``[schedule]`` table):

``initial``       valve inputs before the first event (default: both at supply, closed mode)
``at_time``       list of ``{t, set}``: applied at the first communication point >= t
``at_position``   list of ``{x, direction, set}`` fired once, the first time the position
                  sampled every ``sample_period`` s has crossed ``x`` (``rising``: x >= x_set,
                  ``falling``: x <= x_set), like the thesis rig program (Appendix 3b,
                  200 Hz sampling). The new inputs are applied from that sample instant on.
``position``      plant output watched for the crossing (default ``sensor.x`` if the plant
                  has it, else ``piston.x``).
``sample_period`` s, default = the communication step.
"""

from __future__ import annotations

import math
import time as _time
from pathlib import Path
from typing import Any

from pneumatic_fmu.core import paths
from pneumatic_fmu.core.coupling import DEFAULT_STEP, check_names, comm_time, split_overrides, step_ns
from pneumatic_fmu.core.fmu_model import FmuInfo
from pneumatic_fmu.core.results import Recorder, Result
from pneumatic_fmu.core.scenarios import Scenario
from .fmpy import FmpySlave


def run_open_loop(
    scn: Scenario,
    plant_path: str | Path | None = None,
    step: float | None = None,
    overrides: dict[str, Any] | None = None,
    feedback: str = "sensor",
) -> Result:
    info = FmuInfo.load(plant_path or paths.plant_fmu())
    if overrides:
        po, co = split_overrides(overrides, info, None)
        scn = scn.with_overrides(po, co)
    sched = scn.schedule or {}
    params = scn.plant_parameters()
    if not info.has("initial.x"):
        params.pop("initial.x", None)
    params = check_names(params, info, f"scenario {scn.id} [plant]")
    h = step if step is not None else (scn.step or DEFAULT_STEP)
    h_ns = step_ns(h)
    n_steps = int(round(scn.duration * 1e9 / h_ns))
    sample = float(sched.get("sample_period", h))
    sample_every = max(1, int(round(sample / h)))
    pos_name = sched.get("position")
    if pos_name is None:
        pos_name = "sensor.x" if feedback == "sensor" and info.has("sensor.x") else "piston.x"

    inputs = dict(sched.get("initial", {"valve1.toExhaust": False, "valve2.toExhaust": False}))
    time_events = sorted(sched.get("at_time", []), key=lambda e: float(e["t"]))
    pos_events = [dict(e, fired=False) for e in sched.get("at_position", [])]
    in_names = sorted(set(inputs) | {k for e in time_events for k in e["set"]}
                      | {k for e in pos_events for k in e["set"]})
    check_names({n: inputs.get(n, False) for n in in_names}, info, f"scenario {scn.id} [schedule]")

    wall0 = _time.perf_counter()
    plant = FmpySlave(info, "plant")
    events_log: list[tuple[float, str, dict]] = []
    completed = False
    try:
        plant.setup(params)
        plant.write(inputs)
        plant.exit_initialization()
        out_names = [v.name for v in info.outputs()]
        get = plant.reader(out_names)
        set_in = plant.writer(in_names)
        rec = Recorder(["time"] + out_names + in_names)
        ev_i = 0
        out = dict(zip(out_names, get()))

        for k in range(n_steps + 1):
            t = comm_time(k, h_ns)
            changed = False
            while ev_i < len(time_events) and float(time_events[ev_i]["t"]) <= t + 1e-12:
                inputs.update(time_events[ev_i]["set"])
                events_log.append((t, "time", dict(time_events[ev_i]["set"])))
                ev_i += 1
                changed = True
            if k % sample_every == 0:
                x = out[pos_name]
                for e in pos_events:
                    if e["fired"]:
                        continue
                    xs = float(e["x"])
                    hit = x >= xs if e.get("direction", "rising") == "rising" else x <= xs
                    if hit:
                        e["fired"] = True
                        inputs.update(e["set"])
                        events_log.append((t, "position", dict(e["set"])))
                        changed = True
            if changed or k == 0:
                set_in([inputs.get(n, False) for n in in_names])
            rec.add([t] + [out[n] for n in out_names] + [bool(inputs.get(n, False)) for n in in_names])
            if k == n_steps:
                break
            plant.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            out = dict(zip(out_names, get()))
        completed = True
    finally:
        try:
            plant.close(terminate=completed)
        finally:
            info.cleanup()
    meta = {
        "master": "fmpy (plant alone)",
        "step": h,
        "duration": scn.duration,
        "plant_fmu": str(info.path),
        "position_signal": pos_name,
        "sample_period": sample_every * h,
        "events": events_log,
        "wall_time": _time.perf_counter() - wall0,
        "plant_params": params,
    }
    res = rec.result(scn.id, meta)
    if "target.x" not in res.columns:
        res.columns["target.x"] = res.t * math.nan
    return res
