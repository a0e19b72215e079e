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

:func:`simulate` is the driver: one run of a loop on a master (:meth:`Master.run`: these
calls once per communication step, recorded by :class:`Recording`). A master that can do a
whole run without returning to Python (the native master) overrides :meth:`Master.run` and
fills a :class:`Recording`'s columns itself. Adding a master is a subclass of :class:`Master`
with these four methods plus a line in :data:`pneumatic_fmu.masters.registry.MASTERS`;
running many parameter sets on loaded FMUs is calling :func:`simulate` again with a new loop
on the same master (the fmpy and native masters reset their instances).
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

    def run(self, loop: ClosedLoop, progress: Callable[[float], None] | None = None) -> "Result":
        """One whole run of ``loop`` (initialised here), recorded; ``progress(t)`` every 500 steps."""
        wall0 = time.perf_counter()
        self.init(loop)
        rec = Recording(loop)
        if self.observes_start:
            rec.add(0, *self.read())
        for k in range(loop.n_steps):
            self.step(k)
            rec.add(k + 1, *self.read())
            if progress is not None and k % 500 == 0:
                progress(comm_time(k, loop.h_ns))
        return rec.result(self, time.perf_counter() - wall0)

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
        # (column name, dtype, read from the plant?, index in that FMU's values), in column order
        self.layout = layout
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
        rows = self._recorder.rows
        columns = list(zip(*rows)) if rows else [()] * len(self.layout)
        arrays = [np.array(col, dtype=dt) for col, (_, dt, _, _) in zip(columns, self.layout)]
        return self.result_of_columns(master, wall_time, arrays, self._first_k or 0)

    def result_of_columns(self, master: Master, wall_time: float, arrays: list[np.ndarray], first_k: int) -> Result:
        """The :class:`Result` of the columns of :attr:`layout` (one array each, in its
        dtype), whose first row is communication point ``first_k``."""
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
        n = len(arrays[0]) if arrays else len(self._recorder.rows)
        # time and target.x, the same numbers as comm_time(k) and the set-point, without a
        # per-step cost
        k = np.arange(first_k, first_k + n, dtype=np.int64)
        columns = {"time": (k * loop.h_ns) / 1e9, "target.x": np.full(n, loop.scenario.target, dtype=np.float64)}
        columns.update((name, a) for (name, _, _, _), a in zip(self.layout, arrays))
        return Result(loop.scenario.id, columns, meta)


def simulate(master: Master, loop: ClosedLoop, progress: Callable[[float], None] | None = None) -> Result:
    """Run ``loop`` on ``master`` (initialised here) and return the recorded time series."""
    return master.run(loop, progress)
