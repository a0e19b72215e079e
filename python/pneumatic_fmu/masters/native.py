"""The native master: the fmpy master's runs, stepped by compiled code.

fmpy loads and instantiates both FMUs (:class:`~pneumatic_fmu.masters.fmpy.FmpySlave`: the
same instances, instance names, logger and error messages as the fmpy master); their
``fmi2*`` functions and instances then go to the ``native-master`` library (a Rust cdylib,
``native-master/`` in the checkout, loaded with ctypes), which does each whole run:
``fmi2Reset`` when the instances are reused, the parameters, the initialisation exchange,
every communication step in the fmpy master's order (Jacobi or Gauss-Seidel), and writes
the columns the run records into a preallocated array, with no Python per step. The FMI calls
and the values they pass are those of the fmpy master, call for call, so a run gives the
fmpy master's results bit for bit (``tests/test_native_master.py``).

The library is ``native/linux64/libnative_master.so`` in ``dist/`` of a checkout (built by
``scripts/build-native-master.sh`` when missing or older than its sources) or in the
installed package (built for glibc 2.17); ``PNEUMATIC_FMU_NATIVE_MASTER`` names another file.
Where there is none (another platform, a build without it), :func:`unavailable_reason` says
why and :func:`pneumatic_fmu.masters.registry.make_master` gives the fmpy master instead,
with a one-line notice.
"""

from __future__ import annotations

import ctypes
import os
import platform
import subprocess
import sys
import time
from ctypes import POINTER, Structure, byref, c_char_p, c_double, c_int, c_int64, c_size_t, c_uint32, c_void_p
from functools import cache
from pathlib import Path
from typing import Any, Callable

import numpy as np
from fmpy.fmi1 import FMICallException

from pneumatic_fmu.core import paths
from pneumatic_fmu.core.coupling import ClosedLoop, comm_time
from pneumatic_fmu.core.fmu_model import FmuInfo, typed_batches
from pneumatic_fmu.core.results import Result
from .base import Recording
from .fmpy import FmpyMaster

ABI_VERSION = 1  # native-master/src/capi.rs ABI_VERSION
LIBRARY = Path("native") / "linux64" / "libnative_master.so"
ENVIRONMENT = "PNEUMATIC_FMU_NATIVE_MASTER"
_KIND = {"Real": 0, "Integer": 1, "Boolean": 2}
_OK, _CALL_FAILED = 0, 1
# the progress callback's period in steps, as Master.run's
PROGRESS_STEPS = 500


class NativeUnavailable(RuntimeError):
    """No usable native-master library here; the message says why."""


# ---------------------------------------------------------------------- the library
class _Api(Structure):
    """native_master::api::Api: the FMU's functions, in the library's name order."""

    _fields_ = [(f"f{i}", c_void_p) for i in range(11)]


class _BatchList(Structure):
    _fields_ = [("n", c_size_t), ("kinds", c_void_p), ("counts", c_void_p), ("vrs", c_void_p),
                ("slots", c_void_p), ("values", c_void_p)]


class _Wiring(Structure):
    _fields_ = [("plant_values", c_size_t), ("controller_values", c_size_t),
                ("plant_reads", _BatchList), ("controller_reads", _BatchList),
                ("plant_inputs", _BatchList), ("controller_inputs", _BatchList),
                ("coupling", c_int), ("record_columns", c_size_t),
                ("record_sides", c_void_p), ("record_slots", c_void_p)]


class _CallStatus(Structure):
    _fields_ = [("side", c_int), ("function", c_int), ("status", c_int)]


def library_path() -> Path:
    """Where the library is looked for (module doc)."""
    if ENVIRONMENT in os.environ:
        return Path(os.environ[ENVIRONMENT])
    return (paths.DIST if paths.CHECKOUT is not None else paths.PACKAGE) / LIBRARY


def _sources_newer_than(target: Path) -> bool:
    built = target.stat().st_mtime
    sources = [paths.REPO / "Cargo.lock", *(paths.REPO / "native-master").rglob("*.rs"),
               paths.REPO / "native-master" / "Cargo.toml"]
    return any(p.stat().st_mtime > built for p in sources if p.is_file())


def ensure_built() -> None:
    """In a checkout, build the library when it is missing or older than its sources."""
    target = library_path()
    if paths.CHECKOUT is None or ENVIRONMENT in os.environ:
        return
    if target.is_file() and not _sources_newer_than(target):
        return
    print("building the native master with scripts/build-native-master.sh", file=sys.stderr)
    subprocess.run(["bash", str(paths.REPO / "scripts" / "build-native-master.sh")], cwd=paths.REPO,
                   check=True, stdout=subprocess.DEVNULL)
    library.cache_clear()


@cache
def library() -> ctypes.CDLL:
    """The loaded library with its signatures declared; NativeUnavailable if there is none."""
    if sys.platform != "linux" or platform.machine() not in ("x86_64", "AMD64"):
        raise NativeUnavailable(f"no native master for {sys.platform} {platform.machine()}")
    path = library_path()
    if not path.is_file():
        raise NativeUnavailable(f"{path} does not exist")
    try:
        lib = ctypes.CDLL(str(path))
    except OSError as e:
        raise NativeUnavailable(f"cannot load {path}: {e}") from None
    lib.native_master_abi_version.restype = c_uint32
    if lib.native_master_abi_version() != ABI_VERSION:
        raise NativeUnavailable(f"{path} has ABI {lib.native_master_abi_version()}, this package needs {ABI_VERSION}")
    lib.native_master_function_name.restype = c_char_p
    lib.native_master_function_name.argtypes = [c_size_t]
    lib.native_master_new.restype = c_void_p
    lib.native_master_new.argtypes = [POINTER(_Api), c_void_p, POINTER(_Api), c_void_p, POINTER(_Wiring),
                                      c_char_p, c_size_t]
    lib.native_master_init.restype = c_int
    lib.native_master_init.argtypes = [c_void_p, POINTER(_BatchList), POINTER(_BatchList), c_int, c_void_p,
                                       c_size_t, POINTER(_CallStatus)]
    lib.native_master_steps.restype = c_int
    lib.native_master_steps.argtypes = [c_void_p, c_int64, c_int64, c_double, c_int64, c_void_p, c_size_t,
                                        POINTER(_CallStatus)]
    lib.native_master_values.restype = POINTER(c_double)
    lib.native_master_values.argtypes = [c_void_p, c_int]
    lib.native_master_free.restype = None
    lib.native_master_free.argtypes = [c_void_p]
    return lib


def unavailable_reason() -> str | None:
    """None if the native master can run here, else why not."""
    try:
        ensure_built()
        library()
    except (NativeUnavailable, OSError, subprocess.CalledProcessError) as e:
        return str(e)
    return None


@cache
def _function_names() -> tuple[str, ...]:
    lib = library()
    names = []
    while (name := lib.native_master_function_name(len(names))) is not None:
        names.append(name.decode())
    return tuple(names)


def _api(slave) -> _Api:
    """The function table of an fmpy-loaded FMU, from its shared library."""
    dll = slave.fmu.dll
    return _Api(*(ctypes.cast(getattr(dll, name), c_void_p).value for name in _function_names()))


# ---------------------------------------------------------------------- batch lists
class _Batches:
    """A :class:`_BatchList` and the arrays it points at (kept alive with it).

    ``batches``: (access type, value references, slots); ``values`` instead of slots for
    parameters, filled per run with :meth:`set_values`.
    """

    def __init__(self, batches: list[tuple[str, list[int], list[int]]], with_values: bool = False):
        for access_type, _, _ in batches:
            if access_type not in _KIND:
                raise TypeError(f"the native master reads and writes Real, Integer and Boolean variables, "
                                f"not {access_type}")
        self.kinds = np.array([_KIND[t] for t, _, _ in batches], dtype=np.int32)
        self.counts = np.array([len(v) for _, v, _ in batches], dtype=np.uintp)
        self.vrs = np.array([vr for _, v, _ in batches for vr in v], dtype=np.uint32)
        self.slots = np.array([s for _, _, s in batches for s in s], dtype=np.uintp)
        self.values = np.zeros(len(self.vrs), dtype=np.float64) if with_values else None
        self.struct = _BatchList(len(batches), self.kinds.ctypes.data, self.counts.ctypes.data, self.vrs.ctypes.data,
                                 None if with_values else self.slots.ctypes.data,
                                 self.values.ctypes.data if with_values else None)

    def set_values(self, values: list) -> None:
        """Per-run values, in the order of the slots given (positions in the names)."""
        for i, position in enumerate(self.slots):
            v = values[position]
            if isinstance(v, int) and not isinstance(v, bool) and not -2**31 <= v < 2**31:
                raise OverflowError(f"{v} does not fit an FMI 2.0 Integer")
            self.values[i] = v


# ---------------------------------------------------------------------- the master
class NativeMaster(FmpyMaster):
    """The fmpy master's instances and order, each run stepped by the native library."""

    name = "native"

    def __init__(self, coupling: str = "jacobi", echo_level: int = 3):
        self._lib = library()
        super().__init__(coupling, echo_level)
        self._runner: int | None = None
        self._runner_key: tuple | None = None
        self._recording_layout: tuple | None = None
        self._params: dict[tuple, _Batches] = {}
        self._error_status = _CallStatus()

    # ------------------------------------------------------------------ protocol
    def init(self, loop: ClosedLoop, record: np.ndarray | None = None) -> None:
        """The fmpy master's init (its instances reset natively); with ``record``, row 0 of
        that column-major array."""
        for info in (loop.plant, loop.controller):
            if not info.fmi_version.startswith("2."):
                raise ValueError(f"the native master steps FMI 2.0 FMUs (their fmi2* functions); {info.path} is "
                                 f"FMI {info.fmi_version}: run it with the fmpy master")
        try:
            reused = self._instances(loop)
        except FMICallException as e:
            raise self._error(e) from e
        self._wire_native(loop)
        self._h, self._h_ns = loop.step, loop.h_ns
        p = self._parameters(loop.plant, loop.setup.plant_params)
        c = self._parameters(loop.controller, loop.setup.controller_params)
        data, rows = self._record_args(record)
        self._check(self._lib.native_master_init(self._runner, byref(p.struct), byref(c.struct), int(reused),
                                                 data, rows, byref(self._error_status)))
        self.plant.initialized = self.controller.initialized = True

    def step(self, k: int) -> None:
        self.steps(k, k + 1)

    def steps(self, k0: int, k1: int, record: np.ndarray | None = None) -> None:
        """Communication steps k0..k1; with ``record``, rows k0 + 1 .. k1 of that array."""
        data, rows = self._record_args(record)
        self._check(self._lib.native_master_steps(self._runner, k0, k1, self._h, self._h_ns, data, rows,
                                                  byref(self._error_status)))

    def read(self) -> tuple[list, list]:
        return self._values(0), self._values(1)

    def close(self, terminate: bool = True) -> None:
        self._free_runner()
        super().close(terminate)

    def run(self, loop: ClosedLoop, progress: Callable[[float], None] | None = None) -> Result:
        """A whole run in two library calls (more with ``progress``: one per 500 steps)."""
        wall0 = time.perf_counter()
        recording = self._recording(loop)
        data = np.empty((len(recording.layout), loop.n_steps + 1), dtype=np.float64)
        self.init(loop, data)
        n = loop.n_steps
        chunk = n if progress is None else PROGRESS_STEPS
        for k0 in range(0, n, max(chunk, 1)):
            self.steps(k0, min(n, k0 + chunk), data)
            if progress is not None:
                progress(comm_time(k0, loop.h_ns))
        arrays = [column if dtype is np.float64 else (column != 0) if dtype is np.bool_ else column.astype(dtype)
                  for column, (_, dtype, _, _) in zip(data, recording.layout)]
        return recording.result_of_columns(self, time.perf_counter() - wall0, arrays, 0)

    # ------------------------------------------------------------------ internals
    def _reset_instances(self) -> None:
        # fmi2Reset is the library's first call of the run (native_master_init)
        self.plant.forget_run()
        self.controller.forget_run()

    def _check(self, code: int) -> None:
        if code == _OK:
            return
        if code == _CALL_FAILED:
            e = self._error_status
            raise self._error(FMICallException(function=_function_names()[e.function], status=e.status))
        raise RuntimeError("the native master panicked (a bug in native-master)")

    def _record_args(self, record: np.ndarray | None) -> tuple[int | None, int]:
        if record is None:
            return None, 0
        if record.dtype != np.float64 or not record.flags.c_contiguous or record.shape[0] != self._columns:
            raise ValueError("the record array must be C-contiguous float64 with one row per recorded column")
        return record.ctypes.data, record.shape[1]

    def _parameters(self, info: FmuInfo, params: dict[str, Any]) -> _Batches:
        names = tuple(params)
        batches = self._params.get((info.path, names))
        if batches is None:
            batches = self._params[(info.path, names)] = _Batches(
                [(t, vrs, positions) for t, positions, vrs in typed_batches(info, names)], with_values=True)
        batches.set_values([info.var(n).coerce(v) for n, v in params.items()])
        return batches

    def _recording(self, loop: ClosedLoop) -> Recording:
        """A Recording of ``loop`` (its layout is the wiring's record: computed once per wiring)."""
        return Recording(loop)

    def _wire_native(self, loop: ClosedLoop) -> None:
        """The library's runner for these instances and this wiring (made again only when
        either changes)."""
        setup = loop.setup
        key = (self.plant.fmu.component, self.controller.fmu.component, self.coupling,
               tuple(setup.plant_record), tuple(setup.controller_record), tuple(setup.plant_inputs),
               tuple((c.src, c.src_name, c.dst, c.dst_name) for c in setup.connections), setup.columns)
        if key == self._runner_key:
            return
        self._free_runner()
        p_rec, c_rec = setup.plant_record, setup.controller_record
        src_of = {(c.dst, c.dst_name): c.src_name for c in setup.connections}

        def inputs(info: FmuInfo, role: str, other_record: list[str]) -> _Batches:
            names = sorted({c.dst_name for c in setup.connections if c.dst == role})
            return _Batches([(t, vrs, [other_record.index(src_of[role, names[i]]) for i in positions])
                             for t, positions, vrs in typed_batches(info, names)])

        reads = [_Batches([(t, vrs, positions) for t, positions, vrs in typed_batches(info, record)])
                 for info, record in ((loop.plant, p_rec), (loop.controller, c_rec))]
        ins = [inputs(loop.plant, "plant", c_rec), inputs(loop.controller, "controller", p_rec)]
        layout = Recording(loop).layout
        sides = np.array([0 if from_plant else 1 for _, _, from_plant, _ in layout], dtype=np.int32)
        slots = np.array([i for _, _, _, i in layout], dtype=np.uintp)
        wiring = _Wiring(len(p_rec), len(c_rec), reads[0].struct, reads[1].struct, ins[0].struct, ins[1].struct,
                         0 if self.coupling == "jacobi" else 1, len(layout), sides.ctypes.data, slots.ctypes.data)
        message = ctypes.create_string_buffer(512)
        self._apis = (_api(self.plant), _api(self.controller))
        runner = self._lib.native_master_new(byref(self._apis[0]), self.plant.fmu.component, byref(self._apis[1]),
                                             self.controller.fmu.component, byref(wiring), message, len(message))
        if not runner:
            raise RuntimeError(f"the native master refused the wiring: {message.value.decode()}")
        self._runner, self._runner_key, self._columns = runner, key, len(layout)
        self._value_types = [[loop.plant.var(n).access_type for n in p_rec],
                             [loop.controller.var(n).access_type for n in c_rec]]

    def _free_runner(self) -> None:
        if self._runner is not None:
            self._lib.native_master_free(self._runner)
            self._runner = self._runner_key = None

    def _values(self, side: int) -> list:
        types = self._value_types[side]
        raw = np.ctypeslib.as_array(self._lib.native_master_values(self._runner, side), (len(types),)).tolist()
        return [bool(v) if t == "Boolean" else int(v) if t == "Integer" else v for v, t in zip(raw, types)]
