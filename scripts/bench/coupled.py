"""Coupled EXP12 (plant + controller, 1 ms communication step, 3 s): wall time and
real-time factor under libcosim (libcosimpy) and fmpy, medians over repeats.

    bash scripts/build-fmus.sh && .venv/bin/python scripts/bench/coupled.py [--repeats 7]

Rows (each the median of --repeats runs on the built dist/*.fmu):

libcosim, stepping only
    libcosim's fixed-step algorithm, the FMUs connected as pneumatic_fmu's masters do (Jacobi,
    sensor feedback), no observer: ``execution.step(1)`` (which initialises) untimed,
    then the remaining 2999 steps timed in one ``execution.step(2999)`` call.
libcosim, stepping only, pinned to one core
    the same, in a child process restricted to one CPU: libcosim still starts its worker
    thread (it sizes the pool from the CPUs online), but hand-offs stay on one core.
libcosim, stepping only, no worker threads
    the same child, with ``affinity-nprocs`` preloaded (LD_PRELOAD), so that libcosim sizes
    its pool from the one CPU the child may use: zero worker threads, each slave steps in
    the calling thread. The child checks that creating an execution started no thread.
    libcosim's C++ API takes this thread count directly; libcosimc/libcosimpy do not.
libcosim, cosim master
    ``pneumatic_fmu.masters.registry.run_closed_loop`` on the libcosim master: the same system, but
    stepping one step per Python call and reading every output through an observer.
fmpy, lean loop
    fmpy's FMU2Slave driven by the smallest Jacobi loop (set plant valves, plant doStep,
    set controller inputs, controller doStep, get the four sensors, get the two valves).
fmpy, lean loop, FMU calls stubbed
    the same loop with each FMU call replaced by a Python function that does nothing:
    what the master costs by itself (Python + call overhead without the ctypes calls).
fmpy, cosim master
    ``pneumatic_fmu.masters.registry.run_closed_loop`` on the fmpy master: records all outputs of both FMUs each step.

The FMU work per step comes from the Rust benches (cargo bench, target/criterion);
when they have been run the script prints the share of the fmpy loop spent inside the
FMUs and the master's overhead.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from contextlib import contextmanager
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]

from pneumatic_fmu.core import paths
from pneumatic_fmu.core.coupling import ClosedLoop
from pneumatic_fmu.core.fmu_model import FmuInfo
from pneumatic_fmu.core.scenarios import get as get_scenario

H = 1e-3
H_NS = 1_000_000
DURATION = 3.0
N_STEPS = int(round(DURATION / H))


def _timed(fn, repeats):
    walls, cpus, extra = [], [], None
    for _ in range(repeats):
        w, c, extra = fn()
        walls.append(w)
        cpus.append(c)
    return statistics.median(walls), statistics.median(cpus), min(walls), max(walls), extra


# ---------------------------------------------------------------- libcosim
def libcosim_lean(scn, plant_info, ctrl_info, observe=False):
    from libcosimpy.CosimObserver import CosimObserver
    from pneumatic_fmu.masters.libcosim import connected_execution

    execution, ip, _ = connected_execution(ClosedLoop.build(scn, plant_info, ctrl_info, step=H))
    observer = None
    if observe:
        observer = CosimObserver.create_last_value()
        execution.add_observer(observer)
    assert execution.step(1)  # initialises both slaves, then one step
    w0, c0 = time.perf_counter(), time.process_time()
    assert execution.step(N_STEPS - 1)
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    x = None
    if observer is not None:
        x = observer.last_real_values(ip, [plant_info.var("piston.x").vr])[0]
    del observer, execution
    return wall, cpu, x


def libcosim_worker_threads() -> int:
    """Threads an execution starts (its fixed-step algorithm's worker pool)."""
    from libcosimpy.CosimExecution import CosimExecution

    before = len(os.listdir("/proc/self/task"))
    execution = CosimExecution.from_step_size(step_size=H_NS)
    started = len(os.listdir("/proc/self/task")) - before
    del execution
    return started


def affinity_shim() -> Path:
    """The affinity-nprocs preload library (built on demand)."""
    import subprocess

    lib = REPO / "target" / "release" / "libaffinity_nprocs.so"
    subprocess.run(["cargo", "build", "--release", "--locked", "-p", "affinity-nprocs"], cwd=REPO, check=True,
                   capture_output=True)
    return lib


def libcosim_child(env: dict | None, repeats: int) -> dict:
    """libcosim stepping only, timed in a child process pinned to one CPU."""
    import subprocess

    out = subprocess.run([sys.executable, __file__, "--libcosim-only", "--pin", "--repeats", str(repeats)],
                         capture_output=True, text=True, check=True, env=env).stdout
    return json.loads(out.strip().splitlines()[-1])


def libcosim_master(scn):
    from pneumatic_fmu.masters.registry import run_closed_loop

    c0 = time.process_time()
    res = run_closed_loop(scn, "libcosim", step=H)
    return res.meta["wall_time"], time.process_time() - c0, float(res.x[-1])


# ---------------------------------------------------------------- fmpy
class _Stub:
    """Stands in for an FMU2Slave: every call returns at once (with the right shape)."""

    def setBoolean(self, vr, values):
        pass

    def setReal(self, vr, values):
        pass

    def doStep(self, currentCommunicationPoint, communicationStepSize):
        pass

    def getReal(self, vr):
        return [0.0] * len(vr)

    def getBoolean(self, vr):
        return [False] * len(vr)


@contextmanager
def _fmpy_pair(scn, plant_info, ctrl_info):
    """Both FMUs loaded by fmpy, parameterised for `scn` and initialised; closed on exit."""
    from pneumatic_fmu.masters.fmpy import FmpySlave

    setup = ClosedLoop.build(scn, plant_info, ctrl_info, step=H).setup
    plant, ctrl = FmpySlave(plant_info, "plant"), FmpySlave(ctrl_info, "controller")
    try:
        plant.setup(setup.plant_params)
        ctrl.setup(setup.controller_params)
        for s in (plant, ctrl):
            s.exit_initialization()
        yield plant, ctrl
    finally:
        ctrl.close()
        plant.close()


def fmpy_lean(scn, plant_info, ctrl_info, stub=False):
    with _fmpy_pair(scn, plant_info, ctrl_info) as (plant, ctrl):
        sensors = [plant_info.var(n).vr for n in ("sensor.x", "sensor.v", "sensor.p1", "sensor.p2")]
        ctrl_in = [ctrl_info.var(n).vr for n in ("piston.x", "piston.v", "chamber1.p", "chamber2.p")]
        valves_out = [ctrl_info.var(n).vr for n in ("valve1.toExhaust", "valve2.toExhaust")]
        valves_in = [plant_info.var(n).vr for n in ("valve1.toExhaust", "valve2.toExhaust")]
        p, c = (_Stub(), _Stub()) if stub else (plant.fmu, ctrl.fmu)
        meas = p.getReal(sensors) if stub else plant.fmu.getReal(sensors)
        cmd = c.getBoolean(valves_out) if stub else ctrl.fmu.getBoolean(valves_out)
        w0, c0 = time.perf_counter(), time.process_time()
        for k in range(N_STEPS):
            t = k * H_NS / 1e9
            p.setBoolean(valves_in, cmd)
            p.doStep(currentCommunicationPoint=t, communicationStepSize=H)
            c.setReal(ctrl_in, meas)
            c.doStep(currentCommunicationPoint=t, communicationStepSize=H)
            meas = p.getReal(sensors)
            cmd = c.getBoolean(valves_out)
        wall, cpu = time.perf_counter() - w0, time.process_time() - c0
        x = None if stub else plant.fmu.getReal([plant_info.var("piston.x").vr])[0]
    return wall, cpu, x


def ctypes_lean(scn, plant_info, ctrl_info):
    """The lean loop on the raw C functions of the two FMU libraries that fmpy loaded,
    with pre-built ctypes arrays: the least a Python master can cost per step."""
    from ctypes import c_double, c_int, c_uint, c_void_p

    with _fmpy_pair(scn, plant_info, ctrl_info) as (plant, ctrl):

        def raw(slave, name, args):
            f = getattr(slave.fmu.dll, name)
            f.argtypes, f.restype = args, c_int
            return f

        arr = [c_void_p, c_void_p, c_uint, c_void_p]
        p_set_b, p_get_r = raw(plant, "fmi2SetBoolean", arr), raw(plant, "fmi2GetReal", arr)
        c_set_r, c_get_b = raw(ctrl, "fmi2SetReal", arr), raw(ctrl, "fmi2GetBoolean", arr)
        step_args = [c_void_p, c_double, c_double, c_int]
        p_do, c_do = raw(plant, "fmi2DoStep", step_args), raw(ctrl, "fmi2DoStep", step_args)
        pc, cc = plant.fmu.component, ctrl.fmu.component
        vr = lambda info, names: (c_uint * len(names))(*[info.var(n).vr for n in names])  # noqa: E731
        sensors = vr(plant_info, ["sensor.x", "sensor.v", "sensor.p1", "sensor.p2"])
        ctrl_in = vr(ctrl_info, ["piston.x", "piston.v", "chamber1.p", "chamber2.p"])
        valves_out = vr(ctrl_info, ["valve1.toExhaust", "valve2.toExhaust"])
        valves_in = vr(plant_info, ["valve1.toExhaust", "valve2.toExhaust"])
        meas, cmd = (c_double * 4)(), (c_int * 2)()
        assert p_get_r(pc, sensors, 4, meas) == 0 and c_get_b(cc, valves_out, 2, cmd) == 0
        w0, c0 = time.perf_counter(), time.process_time()
        for k in range(N_STEPS):
            t = k * H_NS / 1e9
            p_set_b(pc, valves_in, 2, cmd)
            p_do(pc, t, H, 1)
            c_set_r(cc, ctrl_in, 4, meas)
            c_do(cc, t, H, 1)
            p_get_r(pc, sensors, 4, meas)
            c_get_b(cc, valves_out, 2, cmd)
        wall, cpu = time.perf_counter() - w0, time.process_time() - c0
        x = plant.fmu.getReal([plant_info.var("piston.x").vr])[0]
    return wall, cpu, x


def fmpy_master(scn):
    from pneumatic_fmu.masters.registry import run_closed_loop

    c0 = time.process_time()
    res = run_closed_loop(scn, "fmpy", step=H)
    return res.meta["wall_time"], time.process_time() - c0, float(res.x[-1])


# ---------------------------------------------------------------- Rust-side numbers
def criterion_ns_per_step(group: str, bench: str) -> float | None:
    """Median ns per communication step from target/criterion (cargo bench), if present."""
    base = REPO / "target" / "criterion" / group / bench / "new"
    try:
        est = json.loads((base / "estimates.json").read_text())
        meta = json.loads((base / "benchmark.json").read_text())
    except (OSError, ValueError):
        return None
    elements = (meta.get("throughput") or {}).get("Elements")
    if not elements:
        return None
    return est["median"]["point_estimate"] / elements


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--skip-masters", action="store_true", help="only the lean loops")
    ap.add_argument("--pin", action="store_true", help="run on CPU 0 only (libcosim's worker threads too)")
    ap.add_argument("--libcosim-only", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--affinity-shim", action="store_true",
                    help="only build the affinity-nprocs preload library and print its path")
    args = ap.parse_args()
    if args.affinity_shim:
        print(affinity_shim())
        return
    if args.pin:
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    paths.ensure_fmus()
    scn = get_scenario("EXP12")
    if abs(scn.duration - DURATION) > 1e-12:
        scn.duration = DURATION
    plant_info = FmuInfo.load(paths.plant_fmu())
    ctrl_info = FmuInfo.load(paths.controller_fmu())
    if not args.libcosim_only:
        print(f"EXP12 coupled, {N_STEPS} steps of {H * 1e3:g} ms ({DURATION:g} s simulated), "
              f"median of {args.repeats} runs; nproc {os.cpu_count()}")
    if not args.libcosim_only:
        _, _, x = libcosim_lean(scn, plant_info, ctrl_info, observe=True)
        print(f"check: libcosim final piston.x = {x * 1e3:.4f} mm")

    rows = [
        ("libcosim, stepping only", lambda: libcosim_lean(scn, plant_info, ctrl_info), N_STEPS - 1),
        ("fmpy, lean loop", lambda: fmpy_lean(scn, plant_info, ctrl_info), N_STEPS),
        ("fmpy, lean loop, FMU calls stubbed", lambda: fmpy_lean(scn, plant_info, ctrl_info, stub=True), N_STEPS),
        ("ctypes, lean loop on the raw C functions", lambda: ctypes_lean(scn, plant_info, ctrl_info), N_STEPS),
    ]
    if not args.skip_masters:
        rows += [
            ("libcosim, cosim master", lambda: libcosim_master(scn), N_STEPS),
            ("fmpy, cosim master", lambda: fmpy_master(scn), N_STEPS),
        ]
    results = {}
    if args.libcosim_only:
        workers = libcosim_worker_threads()
        _, _, x = libcosim_lean(scn, plant_info, ctrl_info, observe=True)
        wall, cpu, lo, hi, _ = _timed(lambda: libcosim_lean(scn, plant_info, ctrl_info), args.repeats)
        print(json.dumps({"wall": wall, "cpu": cpu, "lo": lo, "hi": hi, "workers": workers, "x": x}))
        return
    children = []
    if hasattr(os, "sched_setaffinity"):
        pinned = libcosim_child(None, args.repeats)
        children.append((f"libcosim, stepping only, pinned to one core ({pinned['workers']} worker thread)", pinned))
        env = dict(os.environ, LD_PRELOAD=str(affinity_shim()))
        inline = libcosim_child(env, args.repeats)
        if inline["workers"] != 0:
            sys.exit(f"affinity-nprocs did not take effect: libcosim started {inline['workers']} worker threads")
        if not pinned["x"] == inline["x"] == x:
            sys.exit(f"final piston.x differs between thread configurations: {x}, {pinned['x']}, {inline['x']}")
        print("check: the same final piston.x, bit for bit, with and without libcosim's worker threads")
        children.append(("libcosim, stepping only, no worker threads", inline))
    print()
    print("| run | wall ms (median) | min-max ms | CPU ms | us per step | x real time (wall) |")
    print("|---|---:|---:|---:|---:|---:|")
    measured = [(name, _timed(fn, args.repeats), steps) for name, fn, steps in rows]
    for k, (name, child) in enumerate(children):
        measured.insert(1 + k, (name, (child["wall"], child["cpu"], child["lo"], child["hi"], None), N_STEPS - 1))
    for name, (wall, cpu, lo, hi, _), steps in measured:
        sim = steps * H
        results[name] = wall / steps
        print(f"| {name} | {wall * 1e3:.1f} | {lo * 1e3:.1f}-{hi * 1e3:.1f} | {cpu * 1e3:.1f} | "
              f"{wall / steps * 1e6:.2f} | {sim / wall:.0f} |")

    plant_ns = criterion_ns_per_step("plant_exp12_recorded", "full_0-3s")
    ctrl_ns = criterion_ns_per_step("controller_exp12", "step_and_read_valves_0-3s")
    print()
    lean, stub = results["fmpy, lean loop"], results["fmpy, lean loop, FMU calls stubbed"]
    raw_c = results["ctypes, lean loop on the raw C functions"]
    print(f"fmpy lean loop: {lean * 1e6:.2f} us/step; the Python loop alone (FMU calls stubbed) "
          f"{stub * 1e6:.2f} us ({stub / lean:.0%}); the same calls on the raw C functions "
          f"{raw_c * 1e6:.2f} us ({raw_c / lean:.0%}), so fmpy's Python wrappers cost "
          f"{(lean - raw_c) * 1e6:.2f} us/step.")
    if plant_ns is not None and ctrl_ns is not None:
        inside = (plant_ns + ctrl_ns) * 1e-9
        print(f"Rust side (cargo bench medians): plant {plant_ns:.0f} ns + controller {ctrl_ns:.0f} ns "
              f"= {inside * 1e6:.2f} us/step inside the FMUs: {inside / lean:.0%} of the fmpy lean loop, "
              f"{1 - inside / lean:.0%} master overhead (Python + fmpy/ctypes marshalling).")
        print(f"raw ctypes loop: {inside / raw_c:.0%} inside the FMUs, {1 - inside / raw_c:.0%} Python + ctypes.")
        for name, lc in results.items():
            if name.startswith("libcosim, stepping only"):
                print(f"{name}: {lc * 1e6:.2f} us/step, {inside / lc:.0%} inside the FMUs, "
                      f"{1 - inside / lc:.0%} libcosim overhead.")
        if "fmpy, cosim master" in results:
            m = results["fmpy, cosim master"]
            print(f"fmpy cosim master: {m * 1e6:.2f} us/step, {1 - inside / m:.0%} master overhead.")
    else:
        print("(run cargo bench -p plant-fmu --bench plant_step and -p controller-fmu first for the FMU share)")


if __name__ == "__main__":
    main()
