"""The master interface, the one driver loop and the one result builder of the closed loop.

A master is anything that can run the plant + controller system of a
:class:`~pneumatic_fmu.core.coupling.ClosedLoop` one communication step at a time:

``init(loop)``
    Make both FMUs ready to step from t = 0: load them (or reset the instances a previous
    ``init`` loaded, when the FMU files are the same), write the parameters, initialise
    them and exchange the initial outputs as :mod:`pneumatic_fmu.core.coupling` prescribes.
``step(k)``
    Advance both FMUs over communication step k, [t_k, t_k+1), and exchange the outputs.
``read()``
    ``(plant values, controller values)`` now, ordered like ``loop.setup.plant_record``
    and ``loop.setup.controller_record``.
``close(terminate=True)``
    Free everything ``init`` loaded (``fmi2Terminate`` first where the importer has it and
    ``terminate`` is true). Masters are context managers (:class:`Master`); leaving the
    ``with`` block on an exception frees the instances without ``fmi2Terminate``, which is
    not allowed in every state an error can leave them in.

plus the attributes ``name`` (``meta["master"]``), ``coupling`` and ``observes_start``
(whether ``read()`` right after ``init`` gives the row at t = 0; libcosim initialises inside
its first step, so its records start at t = h).

:func:`simulate` is the driver: one run of a loop on a master, recorded by
:class:`Recording`. Adding a master is a subclass of :class:`Master` with these four
methods plus a line in :data:`pneumatic_fmu.masters.registry.MASTERS`; running many parameter
sets on loaded FMUs is calling :func:`simulate` again with a new loop on the same master
(the fmpy master resets its instances).
"""

from __future__ import annotations

import time
from typing import Callable

import numpy as np

from pneumatic_fmu.core.coupling import ClosedLoop, comm_time
from pneumatic_fmu.core.results import CONTROLLER_PREFIX, DTYPES, Recorder, Result


class Master:
    """The interface of a master (the module doc) and what every master shares: the
    context-manager part."""

    name: str
    coupling: str
    observes_start: bool

    def init(self, loop: ClosedLoop) -> None:
        raise NotImplementedError

    def step(self, k: int) -> None:
        raise NotImplementedError

    def read(self) -> tuple[list, list]:
        raise NotImplementedError

    def close(self, terminate: bool = True) -> None:
        raise NotImplementedError

    def __enter__(self) -> "Master":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self.close(terminate=exc_type is None)


class Recording:
    """The rows of one closed-loop run and the :class:`Result` built from them.

    Columns: ``time``, ``target.x``, the plant outputs, the plant's connected inputs as
    applied over the step that starts at that row (the controller output they are
    connected to, as last transferred), the controller outputs prefixed ``controller.``;
    only those of ``loop.setup.columns`` if it is set.
    """

    def __init__(self, loop: ClosedLoop):
        setup = loop.setup
        source = {c.dst_name: c.src_name for c in setup.connections if c.dst == "plant"}
        inputs = [n for n in setup.plant_inputs if n in source]
        ctrl_pos = {n: i for i, n in enumerate(setup.controller_record)}
        missing = [source[n] for n in inputs if source[n] not in ctrl_pos]
        if missing:
            raise KeyError(f"plant inputs connected to controller variables that are not outputs: {missing}")
        # the columns after time and target.x: (name, dtype, read from the plant?, index in that FMU's values)
        layout = [(n, DTYPES[loop.plant.var(n).type], True, i) for i, n in enumerate(setup.plant_record)]
        layout += [(n, DTYPES[loop.plant.var(n).type], False, ctrl_pos[source[n]]) for n in inputs]
        layout += [(CONTROLLER_PREFIX + n, DTYPES[loop.controller.var(n).type], False, i)
                   for i, n in enumerate(setup.controller_record)]
        self._everything = setup.columns is None
        if not self._everything:
            layout = [c for c in layout if c[0] in setup.columns]
        self._from_plant = [i for _, _, from_plant, i in layout if from_plant]
        self._from_ctrl = [i for _, _, from_plant, i in layout if not from_plant]
        self._input_src = [ctrl_pos[source[n]] for n in inputs]
        self._loop = loop
        self._first_k: int | None = None
        self._recorder = Recorder([c[0] for c in layout], [c[1] for c in layout])

    def add(self, k: int, plant: list, controller: list) -> None:
        """The row at communication point k (rows come at consecutive points)."""
        if self._first_k is None:
            self._first_k = k
        if self._everything:
            self._recorder.add(plant + [controller[i] for i in self._input_src] + controller)
        else:
            self._recorder.add([plant[i] for i in self._from_plant] + [controller[i] for i in self._from_ctrl])

    def result(self, master: Master, wall_time: float) -> Result:
        loop = self._loop
        setup = loop.setup
        meta = {
            "master": master.name,
            "coupling": master.coupling,
            "feedback": loop.feedback,
            "step": loop.step,
            "duration": loop.scenario.duration,
            "plant_fmu": str(loop.plant.path),
            "controller_fmu": str(loop.controller.path),
            "connections": [(c.src, c.src_name, c.dst, c.dst_name) for c in setup.connections],
            "wall_time": wall_time,
            "plant_params": setup.plant_params,
            "controller_params": setup.controller_params,
        }
        res = self._recorder.result(loop.scenario.id, meta)
        # time and target.x, the same numbers as comm_time(k) and the set-point, without a
        # per-step cost
        k = np.arange(self._first_k or 0, (self._first_k or 0) + len(self._recorder.rows), dtype=np.int64)
        res.columns = {"time": (k * loop.h_ns) / 1e9,
                       "target.x": np.full(len(k), loop.scenario.target, dtype=np.float64), **res.columns}
        return res


def simulate(master: Master, loop: ClosedLoop, progress: Callable[[float], None] | None = None) -> Result:
    """Run ``loop`` on ``master`` (initialised here) and return the recorded time series."""
    wall0 = time.perf_counter()
    master.init(loop)
    rec = Recording(loop)
    if master.observes_start:
        rec.add(0, *master.read())
    for k in range(loop.n_steps):
        master.step(k)
        rec.add(k + 1, *master.read())
        if progress is not None and k % 500 == 0:
            progress(comm_time(k, loop.h_ns))
    return rec.result(master, time.perf_counter() - wall0)
