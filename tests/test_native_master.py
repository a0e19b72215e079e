"""The native master (pneumatic_fmu.masters.native) against the fmpy master: the same runs,
bit for bit, on the real FMUs; its errors, its fallback where the library is missing, and
the library's refusal of a bad wiring."""

from __future__ import annotations

import ctypes
import math
import subprocess
import sys

import numpy as np
import pytest

from pneumatic_fmu.core.coupling import ClosedLoop, load_pair
from pneumatic_fmu.core.metrics import COLUMNS_READ
from pneumatic_fmu.core.scenarios import get
from pneumatic_fmu.masters import native
from pneumatic_fmu.masters.base import Master, simulate
from pneumatic_fmu.masters.fmpy import FmpyMaster, FmuCallError
from pneumatic_fmu.masters.native import NativeMaster
from test_thirdparty import _scenario, thirdparty_fmu  # noqa: F401  (a fixture)

pytestmark = pytest.mark.skipif(native.unavailable_reason() is not None,
                                reason=f"no native master here: {native.unavailable_reason()}")


def assert_same(a, b) -> None:
    """Every column of two results, bit for bit and of the same dtype, in the same order."""
    assert list(a.columns) == list(b.columns)
    for name, col in a.columns.items():
        assert col.dtype == b.columns[name].dtype, name
        assert np.array_equal(col, b.columns[name]), name
    assert {k: v for k, v in a.meta.items() if k not in ("master", "wall_time")} == \
           {k: v for k, v in b.meta.items() if k not in ("master", "wall_time")}


def both(loop: ClosedLoop, coupling: str = "jacobi"):
    with FmpyMaster(coupling) as m:
        expected = simulate(m, loop)
    with NativeMaster(coupling) as m:
        got = simulate(m, loop)
    assert got.meta["master"] == "native" and expected.meta["master"] == "fmpy"
    return expected, got


@pytest.fixture(scope="module")
def pair(fmus):
    return load_pair(*fmus)


@pytest.mark.parametrize("case, overrides, kw", [
    ("EXP12", {}, {}),
    ("EXP12", {}, {"coupling": "gauss-seidel"}),
    ("EXP12", {"scheme": 4}, {}),
    ("EXP12", {}, {"step": 0.0005, "feedback": "true"}),
    ("EXP8", {}, {}),  # unstable
    ("EXP24", {}, {}),  # the brake
    ("SIM16", {}, {}),
])
def test_every_column_is_the_fmpy_masters(pair, case, overrides, kw):
    coupling = kw.pop("coupling", "jacobi")
    loop = ClosedLoop.build(get(case), *pair, overrides=overrides, **kw)
    expected, got = both(loop, coupling)
    assert len(got.columns) > 20  # every output of both FMUs
    assert_same(expected, got)


def test_recording_only_the_metrics_columns_gives_the_same_columns(pair):
    loop = ClosedLoop.build(get("EXP12"), *pair, overrides={"tau_c": 0.016, "load.m": 47.0}, record=COLUMNS_READ)
    expected, got = both(loop)
    assert set(got.columns) == set(COLUMNS_READ)
    assert_same(expected, got)


def test_reset_instances_give_the_fresh_instances_run(pair):
    scn = get("EXP12")
    with NativeMaster() as fresh:
        expected = simulate(fresh, ClosedLoop.build(scn, *pair))
    with NativeMaster() as reused:
        simulate(reused, ClosedLoop.build(scn, *pair, overrides={"tau_c": 0.008, "Kp": 23e-9, "load.m": 47}))
        instances = (reused.plant.fmu, reused.controller.fmu)
        again = simulate(reused, ClosedLoop.build(scn, *pair))
        assert (reused.plant.fmu, reused.controller.fmu) == instances  # fmi2Reset, not new instances
    assert_same(expected, again)


def test_the_per_step_protocol_gives_the_whole_runs_columns(pair):
    """init / step / read one step at a time (Master.run, as for any master) against the
    native master's own whole run."""
    loop = ClosedLoop.build(get("EXP12"), *pair, overrides={"scheme": 2, "tau_c": 0.5})
    with NativeMaster() as m:
        stepwise = Master.run(m, loop)
        whole = m.run(loop)
    assert_same(stepwise, whole)


def test_progress_is_reported_every_500_steps_and_changes_nothing(pair):
    loop = ClosedLoop.build(get("EXP12"), *pair)
    times: list[float] = []
    with NativeMaster() as m:
        with_progress = m.run(loop, progress=times.append)
        without = m.run(loop)
    assert times == [k * 1e-3 for k in range(0, loop.n_steps, 500)]
    assert_same(with_progress, without)


def test_a_third_party_plant_gives_the_fmpy_masters_run(fmus, thirdparty_fmu):  # noqa: F811
    plant, controller = load_pair(thirdparty_fmu, fmus[1])
    loop = ClosedLoop.build(_scenario(), plant, controller)
    expected, got = both(loop)
    assert_same(expected, got)


@pytest.mark.parametrize("overrides, refused", [({"load.m": -1.0}, "load.m"), ({"tau_c": math.nan}, "tau_c")])
def test_a_refused_value_raises_the_fmpy_masters_error_and_the_next_run_works(pair, overrides, refused):
    scn = get("EXP12")
    loop = ClosedLoop.build(scn, *pair, overrides=overrides)
    messages = []
    for master in (FmpyMaster(echo_level=99), NativeMaster(echo_level=99)):
        with pytest.raises(FmuCallError) as e, master:
            simulate(master, ClosedLoop.build(scn, *pair))  # a good run first: the bad one follows a reset
            simulate(master, loop)
        messages.append(str(e.value))
    assert messages[0] == messages[1]
    assert "fmi2SetReal failed with status 3 (error)" in messages[1] and refused in messages[1]
    with NativeMaster() as m:  # fresh instances after the failed ones were freed
        assert_same(simulate(m, ClosedLoop.build(scn, *pair)), both(ClosedLoop.build(scn, *pair))[0])


def test_where_the_library_is_missing_native_runs_on_fmpy_with_one_notice(tmp_path):
    script = ("from pneumatic_fmu.masters.registry import make_master, available_master\n"
              "a = make_master('native'); b = make_master('native')\n"
              "print(type(a).__name__, type(b).__name__, available_master('native'))\n")
    env = {**__import__("os").environ, native.ENVIRONMENT: str(tmp_path / "missing.so")}
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, check=True)
    assert proc.stdout.split() == ["FmpyMaster", "FmpyMaster", "fmpy"]
    notices = [line for line in proc.stderr.splitlines() if line.strip()]
    assert notices == [f"native master unavailable ({tmp_path / 'missing.so'} does not exist): running on fmpy"]


def test_the_library_refuses_a_wiring_with_a_slot_out_of_range(pair):
    lib = native.library()
    with NativeMaster() as m:
        simulate(m, ClosedLoop.build(get("EXP12"), *pair, record=COLUMNS_READ))
        reads = native._Batches([("Real", [3], [5])])  # slot 5 of a buffer of 1
        empty = native._Batches([])
        sides = np.zeros(0, dtype=np.int32)
        slots = np.zeros(0, dtype=np.uintp)
        wiring = native._Wiring(1, 1, reads.struct, empty.struct, empty.struct, empty.struct, 0, 0,
                                sides.ctypes.data, slots.ctypes.data)
        message = ctypes.create_string_buffer(200)
        runner = lib.native_master_new(ctypes.byref(m._apis[0]), m.plant.fmu.component, ctypes.byref(m._apis[1]),
                                       m.controller.fmu.component, ctypes.byref(wiring), message, len(message))
        assert not runner
        assert message.value.decode() == "a read of side 0 writes beyond its 1 values"
