"""FMI 2.0 layer tests against the real dist/*.fmu files.

Uses fmpy's low-level FMU2Slave with a logger callback that captures every message, so
each error status can be checked for an accompanying log message.
"""

from __future__ import annotations

import math
import pathlib
from ctypes import byref

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2Boolean,
    fmi2CoSimulation,
    fmi2Error,
    fmi2Integer,
    fmi2ModelExchange,
    fmi2OK,
    fmi2Real,
    fmi2ValueReference,
)

from pneumatic_fmu.core.fmu_model import FmuInfo
from pneumatic_fmu.masters.fmpy import make_callbacks

WHICH = ["plant", "controller"]


class Lib:
    """One loaded FMU binary; instances are created and freed through the raw C API."""

    def __init__(self, path: pathlib.Path):
        self.info = FmuInfo.load(path)
        self.fmu = FMU2Slave(guid=self.info.guid, unzipDirectory=self.info.unzipdir(),
                             modelIdentifier=self.info.model_identifier, instanceName="test")
        self.messages: list = []
        self.callbacks = make_callbacks(self.messages, echo_level=99)
        self.resources = pathlib.Path(self.info.unzipdir(), "resources").as_uri().encode()

    def instantiate(self, name=b"inst", guid: str | None = None, kind=fmi2CoSimulation):
        g = (self.info.guid if guid is None else guid).encode()
        return self.fmu.fmi2Instantiate(name, kind, g, self.resources, byref(self.callbacks), 0, 0)

    def call(self, fname: str, *args) -> int:
        """Call an fmi2 function, returning its status instead of raising."""
        try:
            return getattr(self.fmu, fname)(*args)
        except FMICallException as e:
            return e.status

    def vr(self, name: str) -> int:
        return self.info.var(name).vr

    # typed helpers on a component ------------------------------------------------
    def set_real(self, c, name_or_vr, value) -> int:
        vr = name_or_vr if isinstance(name_or_vr, int) else self.vr(name_or_vr)
        return self.call("fmi2SetReal", c, (fmi2ValueReference * 1)(vr), 1, (fmi2Real * 1)(value))

    def get_real(self, c, name_or_vr):
        vr = name_or_vr if isinstance(name_or_vr, int) else self.vr(name_or_vr)
        out = (fmi2Real * 1)()
        st = self.call("fmi2GetReal", c, (fmi2ValueReference * 1)(vr), 1, out)
        return st, out[0]

    def set_bool(self, c, name, value) -> int:
        return self.call("fmi2SetBoolean", c, (fmi2ValueReference * 1)(self.vr(name)), 1,
                         (fmi2Boolean * 1)(1 if value else 0))

    def get_int(self, c, name):
        out = (fmi2Integer * 1)()
        st = self.call("fmi2GetInteger", c, (fmi2ValueReference * 1)(self.vr(name)), 1, out)
        return st, out[0]

    def init(self, c) -> None:
        assert self.call("fmi2SetupExperiment", c, 0, 0.0, 0.0, 0, 0.0) == fmi2OK
        assert self.call("fmi2EnterInitializationMode", c) == fmi2OK
        assert self.call("fmi2ExitInitializationMode", c) == fmi2OK

    def errors(self) -> list[str]:
        return [m[3] for m in self.messages if m[1] >= fmi2Error]

    def close(self):
        self.fmu.freeLibrary()
        self.info.cleanup()


@pytest.fixture(scope="module")
def libs(fmus):
    out = {"plant": Lib(fmus[0]), "controller": Lib(fmus[1])}
    yield out
    for lib in out.values():
        lib.close()


# Variables used to exercise each FMU: (Real input, fixed Real parameter, Real output)
PROBE = {
    "plant": ("external.F", "load.m", "piston.x"),
    "controller": ("piston.x", "mode2.rate", "error"),
}


# --------------------------------------------------------------------------- files
@pytest.mark.parametrize("which", WHICH)
def test_validate_fmu_reports_nothing(fmus, which):
    path = fmus[WHICH.index(which)]
    assert validate_fmu(str(path)) == []


def test_simulate_fmu_plant(fmus):
    res = simulate_fmu(str(fmus[0]), stop_time=0.5, output_interval=1e-3,
                       start_values={"valve2.toExhaust": True}, output=["piston.x", "chamber2.p"])
    assert len(res) >= 400
    assert res["piston.x"][0] == pytest.approx(0.03)
    assert res["piston.x"][-1] > 0.035  # moves towards +x once chamber 2 exhausts
    assert res["chamber2.p"][-1] < res["chamber2.p"][0]


def test_simulate_fmu_controller(fmus):
    res = simulate_fmu(str(fmus[1]), stop_time=0.2, output_interval=1e-3,
                       start_values={"target.x": 0.13, "piston.x": 0.03},
                       output=["command", "mode", "valve2.toExhaust"])
    assert len(res) >= 150
    assert res["command"][-1] == 1 and res["mode"][-1] == 1 and bool(res["valve2.toExhaust"][-1])


# --------------------------------------------------------------------------- lifecycle
def _rss_kib() -> int:
    for line in pathlib.Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    return 0


@pytest.mark.parametrize("which", WHICH)
def test_200_instantiate_free_cycles(libs, which):
    lib = libs[which]

    def cycle():
        c = lib.instantiate()
        assert c
        lib.init(c)
        for k in range(10):
            assert lib.call("fmi2DoStep", c, k * 1e-3, 1e-3, 1) == fmi2OK
        assert lib.call("fmi2Terminate", c) == fmi2OK
        lib.fmu.fmi2FreeInstance(c)

    for _ in range(20):  # warm-up: allocator pools, lazy statics
        cycle()
    before = _rss_kib()
    for _ in range(200):
        cycle()
    growth = _rss_kib() - before
    assert growth < 4096, f"RSS grew by {growth} KiB over 200 instantiate/free cycles"
    assert not lib.errors()
    lib.messages.clear()


def _trajectory(lib, which, variant, n=300, partner=None):
    """Step one instance (and optionally a partner stepped in lock-step); return outputs."""
    inp, _, out = PROBE[which]

    def make(v):
        c = lib.instantiate(name=f"inst{v}".encode())
        assert c
        if which == "plant":
            if v == 1:
                for name in ("source.p0", "initial.p1", "initial.p2"):
                    assert lib.set_real(c, name, 4.8e5) == fmi2OK
            assert lib.set_bool(c, "valve2.toExhaust", True) == fmi2OK
        else:
            assert lib.set_real(c, "target.x", 0.13 if v == 0 else 0.05) == fmi2OK
            assert lib.set_real(c, "piston.x", 0.09) == fmi2OK
        lib.init(c)
        return c

    comps = [make(variant)] + ([make(partner)] if partner is not None else [])
    traj = [[] for _ in comps]
    for k in range(n):
        for i, c in enumerate(comps):
            if which == "controller":  # feed a slowly moving position
                assert lib.set_real(c, "piston.x", 0.09 + 1e-4 * math.sin(k / 20)) == fmi2OK
            assert lib.call("fmi2DoStep", c, k * 1e-3, 1e-3, 1) == fmi2OK
            st, val = lib.get_real(c, out)
            assert st == fmi2OK
            if which == "controller":
                val = (val, lib.get_int(c, "command")[1])
            traj[i].append(val)
    for c in comps:
        lib.call("fmi2Terminate", c)
        lib.fmu.fmi2FreeInstance(c)
    return traj


@pytest.mark.parametrize("which", WHICH)
def test_two_instances_side_by_side_are_independent(libs, which):
    lib = libs[which]
    solo_a = _trajectory(lib, which, 0)[0]
    solo_b = _trajectory(lib, which, 1)[0]
    both = _trajectory(lib, which, 0, partner=1)
    assert both[0] == solo_a
    assert both[1] == solo_b
    assert solo_a != solo_b


@pytest.mark.parametrize("which", WHICH)
def test_loads_and_steps_in_libcosim(fmus, which):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    path = fmus[WHICH.index(which)].resolve()
    info = FmuInfo.load(path)
    ex = CosimExecution.from_step_size(step_size=int(1e6))
    slave = CosimLocalSlave(fmu_path=str(path), instance_name=which)
    idx = ex.add_local_slave(slave)
    assert idx >= 0
    obs = CosimObserver.create_last_value()
    assert ex.add_observer(obs)
    if which == "plant":
        assert ex.boolean_initial_value(idx, info.var("valve2.toExhaust").vr, True)
    assert ex.step(100)
    assert ex.status().current_time == int(100e6)
    if which == "plant":
        x = obs.last_real_values(idx, [info.var("piston.x").vr])[0]
        assert math.isfinite(x) and x > 0.0
    else:
        mode = obs.last_integer_values(idx, [info.var("mode").vr])[0]
        assert mode == 1  # default target 130 mm, position 30 mm: mode 1 running
    info.cleanup()


# --------------------------------------------------------------------------- bad input
def _expect_error(lib, status, fragment=None):
    assert status >= fmi2Error, f"expected an error status, got {status}"
    errs = lib.errors()
    assert errs, "error status without a logged message"
    if fragment:
        assert any(fragment.lower() in m.lower() for m in errs), errs
    lib.messages.clear()


def _recover(lib, c, how: str):
    """After an error: reset and run again, or free."""
    if how == "reset":
        assert lib.call("fmi2Reset", c) == fmi2OK
        lib.init(c)
        assert lib.call("fmi2DoStep", c, 0.0, 1e-3, 1) == fmi2OK
        st, val = lib.get_real(c, PROBE["plant" if lib.info.model_name == "PneumaticActuator" else "controller"][2])
        assert st == fmi2OK and math.isfinite(val)
        assert lib.call("fmi2Terminate", c) == fmi2OK
    # fmi2FreeInstance is allowed in every state, including after an error
    lib.fmu.fmi2FreeInstance(c)
    assert not lib.errors()


@pytest.mark.parametrize("which", WHICH)
def test_wrong_guid_is_refused(libs, which):
    lib = libs[which]
    lib.messages.clear()
    c = lib.instantiate(guid="{00000000-0000-0000-0000-000000000000}")
    assert not c
    assert any("guid" in m.lower() for m in lib.errors()), lib.messages
    lib.messages.clear()
    c = lib.instantiate()  # the library is still usable
    assert c
    _recover(lib, c, "reset")


@pytest.mark.parametrize("which", WHICH)
def test_wrong_fmu_type_is_refused(libs, which):
    lib = libs[which]
    lib.messages.clear()
    assert not lib.instantiate(kind=fmi2ModelExchange)
    assert lib.errors(), lib.messages
    lib.messages.clear()


BAD_CASES = ["unknown_vr_get", "unknown_vr_set", "wrong_type_get", "wrong_type_set", "nan_input",
             "fixed_parameter_after_init", "doStep_before_init", "enter_init_twice",
             "doStep_wrong_time", "doStep_negative_step"]


@pytest.mark.parametrize("how", ["reset", "free"])
@pytest.mark.parametrize("case", BAD_CASES)
@pytest.mark.parametrize("which", WHICH)
def test_bad_call_returns_error_logs_and_recovers(libs, which, case, how):
    lib = libs[which]
    lib.messages.clear()
    inp, fixed, out = PROBE[which]
    c = lib.instantiate()
    assert c
    if case != "doStep_before_init":
        lib.init(c)
    if case == "unknown_vr_get":
        st, _ = lib.get_real(c, 999_999)
    elif case == "unknown_vr_set":
        st = lib.set_real(c, 999_999, 1.0)
    elif case == "wrong_type_get":
        st, _ = lib.get_int(c, out)  # a Real read as Integer
    elif case == "wrong_type_set":
        st = lib.call("fmi2SetBoolean", c, (fmi2ValueReference * 1)(lib.vr(inp)), 1, (fmi2Boolean * 1)(1))
    elif case == "nan_input":
        st = lib.set_real(c, inp, float("nan"))
    elif case == "fixed_parameter_after_init":
        st = lib.set_real(c, fixed, 1.0)
    elif case == "doStep_before_init":
        st = lib.call("fmi2DoStep", c, 0.0, 1e-3, 1)
    elif case == "enter_init_twice":
        st = lib.call("fmi2EnterInitializationMode", c)
    elif case == "doStep_wrong_time":
        st = lib.call("fmi2DoStep", c, 5.0, 1e-3, 1)
    elif case == "doStep_negative_step":
        st = lib.call("fmi2DoStep", c, 0.0, -1e-3, 1)
    else:  # pragma: no cover
        raise AssertionError(case)
    _expect_error(lib, st)
    _recover(lib, c, how)


@pytest.mark.parametrize("which", WHICH)
def test_nan_input_does_not_reach_the_outputs(libs, which):
    lib = libs[which]
    lib.messages.clear()
    inp, _, out = PROBE[which]
    c = lib.instantiate()
    lib.init(c)
    _expect_error(lib, lib.set_real(c, inp, float("nan")))
    if lib.call("fmi2Reset", c) == fmi2OK:
        lib.init(c)
    st = lib.call("fmi2DoStep", c, 0.0, 1e-3, 1)
    assert st == fmi2OK
    st, val = lib.get_real(c, out)
    assert st == fmi2OK and np.isfinite(val)
    lib.call("fmi2Terminate", c)
    lib.fmu.fmi2FreeInstance(c)


LOAD_CYCLES = r"""
import pathlib, sys
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
path = sys.argv[1]
md = read_model_description(path)
unzip = extract(path)
def rss():
    for line in pathlib.Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
def cycle():
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzip,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="cycle")
    fmu.instantiate()   # loads the shared library
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    for k in range(5):
        fmu.doStep(currentCommunicationPoint=k * 1e-3, communicationStepSize=1e-3)
    fmu.terminate()
    fmu.freeInstance()  # frees the instance and unloads the library
for _ in range(20):
    cycle()
before = rss()
for _ in range(200):
    cycle()
print(rss() - before)
"""


@pytest.mark.parametrize("which", WHICH)
def test_200_load_instantiate_free_unload_cycles_in_a_fresh_process(fmus, which, tmp_path):
    """fmpy's usual path: load the library, instantiate, free, unload - 200 times."""
    import subprocess
    import sys

    script = tmp_path / "cycles.py"
    script.write_text(LOAD_CYCLES)
    proc = subprocess.run([sys.executable, str(script), str(fmus[WHICH.index(which)])],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    growth = int(proc.stdout.strip().splitlines()[-1])
    assert growth < 8192, f"RSS grew by {growth} KiB over 200 load/instantiate/free/unload cycles"
