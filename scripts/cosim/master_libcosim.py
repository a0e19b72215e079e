"""The same closed loop on libcosim (libcosimpy), fixed-step algorithm.

libcosim's fixed-step algorithm is the reference for the coupling order documented in
:mod:`cosim.coupling`: parameters and inputs are given as initial values (applied in the
instantiated state), N initialisation iterations propagate them, and every step runs both
slaves with the inputs transferred at the end of the previous step, then transfers the new
outputs. Results are read after every step with a last-value observer, so the time series
start at t = h (libcosim initialises inside the first ``step()`` call); the row at t = 0 is
filled from the start values (plant outputs after initialisation are not observable before
that call).
"""

from __future__ import annotations

import time as _time
from pathlib import Path
from typing import Any

from .coupling import comm_time, prepare_closed_loop
from .fmu_model import FmuInfo
from .results import CONTROLLER_PREFIX, Recorder, Result
from .scenarios import Scenario


def _lib():
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    return CosimExecution, CosimLocalSlave, CosimObserver, CosimVariableType, CosimLogLevel, log_output_level


def _set_initial(execution, index: int, info: FmuInfo, values: dict[str, Any]) -> None:
    for name, value in values.items():
        v = info.var(name)
        if v.type == "Real":
            ok = execution.real_initial_value(index, v.vr, float(value))
        elif v.type in ("Integer", "Enumeration"):
            ok = execution.integer_initial_value(index, v.vr, int(value))
        elif v.type == "Boolean":
            ok = execution.boolean_initial_value(index, v.vr, bool(value))
        else:
            ok = execution.string_initial_value(index, v.vr, str(value))
        if not ok:
            raise RuntimeError(f"libcosim refused initial value {name} = {value!r}")


def _reader(observer, index: int, info: FmuInfo, names: list[str]):
    groups: dict[str, list[tuple[int, int]]] = {}
    for i, n in enumerate(names):
        v = info.var(n)
        t = "Integer" if v.type == "Enumeration" else v.type
        groups.setdefault(t, []).append((i, v.vr))
    fns = {
        "Real": observer.last_real_values,
        "Integer": observer.last_integer_values,
        "Boolean": observer.last_boolean_values,
        "String": observer.last_string_values,
    }
    plan = [(fns[t], [i for i, _ in it], [vr for _, vr in it], t) for t, it in groups.items()]

    def read() -> list:
        out: list[Any] = [None] * len(names)
        for fn, idx, vrs, t in plan:
            vals = fn(index, vrs)
            for i, val in zip(idx, vals):
                out[i] = bool(val) if t == "Boolean" else val
        return out

    return read


def run_closed_loop(
    scn: Scenario,
    plant_path: str | Path | None = None,
    controller_path: str | Path | None = None,
    step: float | None = None,
    coupling: str = "jacobi",
    feedback: str = "sensor",
    overrides: dict[str, Any] | None = None,
    progress=None,
) -> Result:
    if coupling != "jacobi":
        raise ValueError("libcosim's fixed-step algorithm only runs the Jacobi coupling")
    CosimExecution, CosimLocalSlave, CosimObserver, _VT, CosimLogLevel, log_output_level = _lib()
    log_output_level(CosimLogLevel.WARNING)
    loop = prepare_closed_loop(scn, plant_path, controller_path, step, feedback, overrides)
    plant_path, controller_path = loop.plant_path, loop.controller_path
    plant_info, ctrl_info, setup = loop.plant, loop.controller, loop.setup
    h, h_ns, n_steps = loop.step, loop.h_ns, loop.n_steps

    wall0 = _time.perf_counter()
    execution = CosimExecution.from_step_size(step_size=h_ns)
    plant_slave = CosimLocalSlave(fmu_path=str(plant_path), instance_name="plant")
    ctrl_slave = CosimLocalSlave(fmu_path=str(controller_path), instance_name="controller")
    ip = execution.add_local_slave(plant_slave)
    ic = execution.add_local_slave(ctrl_slave)
    if ip < 0 or ic < 0:
        from libcosimpy._internal import get_last_error_message

        raise RuntimeError(f"libcosim could not load the FMUs: {get_last_error_message()}")
    _set_initial(execution, ip, plant_info, setup.plant_params)
    _set_initial(execution, ic, ctrl_info, setup.controller_params)
    index = {"plant": ip, "controller": ic}
    infos = {"plant": plant_info, "controller": ctrl_info}
    for c in setup.connections:
        sv = infos[c.src].var(c.src_name)
        dv = infos[c.dst].var(c.dst_name)
        if sv.type != dv.type:
            raise TypeError(f"cannot connect {c.src_name} ({sv.type}) to {c.dst_name} ({dv.type})")
        connect = {
            "Real": execution.connect_real_variables,
            "Integer": execution.connect_integer_variables,
            "Boolean": execution.connect_boolean_variables,
            "String": execution.connect_string_variables,
        }[sv.type]
        rc = connect(index[c.src], sv.vr, index[c.dst], dv.vr)
        if rc != 0:
            raise RuntimeError(f"libcosim refused connection {c}")
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)

    p_names = setup.plant_record
    c_names = setup.controller_record
    p_in = [n for n in setup.plant_inputs if any(c.dst == "plant" and c.dst_name == n for c in setup.connections)]
    read_p = _reader(observer, ip, plant_info, p_names)
    read_pin = _reader(observer, ip, plant_info, p_in)
    read_c = _reader(observer, ic, ctrl_info, c_names)
    names = ["time", "target.x"] + p_names + p_in + [CONTROLLER_PREFIX + n for n in c_names]
    rec = Recorder(names)
    target = scn.target
    try:
        for k in range(n_steps):
            if not execution.step():
                from libcosimpy._internal import get_last_error_message

                raise RuntimeError(f"libcosim step {k} failed: {get_last_error_message()}")
            c_vals = read_c()
            # The plant input recorded for a row is the one it applies over the next step,
            # i.e. the controller output just transferred (Jacobi), as in the fmpy master.
            c_map = dict(zip(c_names, c_vals))
            pin_vals = [c_map.get(n) if n in c_map else v for n, v in zip(p_in, read_pin())]
            rec.add([comm_time(k + 1, h_ns), target] + read_p() + pin_vals + c_vals)
            if progress is not None and k % 500 == 0:
                progress(comm_time(k, h_ns))
    finally:
        del observer
        del execution
    meta = {
        "master": "libcosim",
        "coupling": "jacobi",
        "feedback": feedback,
        "step": h,
        "duration": scn.duration,
        "plant_fmu": str(plant_path),
        "controller_fmu": str(controller_path),
        "connections": [(c.src, c.src_name, c.dst, c.dst_name) for c in setup.connections],
        "wall_time": _time.perf_counter() - wall0,
        "plant_params": setup.plant_params,
        "controller_params": setup.controller_params,
    }
    return rec.result(scn.id, meta)
