"""Base of the tuning tests' pythonfmu plants: the coupling interface and a valve dead time.

A subclass lists its parameters in ``PARAMETERS`` (name -> (default, description)), sets
its initial state in :meth:`start` and integrates in ``do_step``, calling
:meth:`command_changes` once per step and :meth:`apply_due_commands` before each internal
step. Only the coupling interface is shared with the project's plant:

inputs ``valve1.toExhaust``, ``valve2.toExhaust`` (true: that chamber to exhaust);
outputs ``piston.x``, ``piston.v``, ``chamber1.p``, ``chamber2.p``.

Built into each FMU as a project file (``FmuBuilder.build_FMU(..., project_files=...)``).
"""

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Real

VALVES = ("valve1.toExhaust", "valve2.toExhaust")


class CouplingPlant(Fmi2Slave):
    PARAMETERS: dict = {}
    DEAD_TIME: str = ""  # name of the parameter holding the valve dead time, s

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.par = {k: v for k, (v, _) in self.PARAMETERS.items()}
        self.cmd = {name: False for name in VALVES}
        self.pending = []  # (time it takes effect, (to_exhaust_1, to_exhaust_2))
        self.active = (False, False)
        self.x = self.v = self.p1 = self.p2 = 0.0
        for name, (_, desc) in self.PARAMETERS.items():
            self.register_variable(Real(
                name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
                description=desc, getter=(lambda n=name: self.par[n]),
                setter=(lambda val, n=name: self.par.__setitem__(n, float(val)))))
        for name in VALVES:
            self.register_variable(Boolean(
                name, causality=Fmi2Causality.input, variability=Fmi2Variability.discrete,
                description="true: chamber to exhaust, false: to supply",
                getter=(lambda n=name: self.cmd[n]),
                setter=(lambda val, n=name: self.cmd.__setitem__(n, bool(val)))))
        outputs = {"piston.x": lambda: self.x, "piston.v": lambda: self.v,
                   "chamber1.p": lambda: self.p1, "chamber2.p": lambda: self.p2}
        for name, getter in outputs.items():
            self.register_variable(Real(name, causality=Fmi2Causality.output,
                                        variability=Fmi2Variability.continuous, getter=getter))
        self.start()

    def start(self) -> None:
        """Set x, v, p1, p2 from the parameters (at construction and at initialisation)."""
        raise NotImplementedError

    def exit_initialization_mode(self):
        self.start()
        self.active = tuple(self.cmd[n] for n in VALVES)
        self.pending = []

    def command_changes(self, current_time: float) -> None:
        """Queue the inputs of this step to act after the dead time, if they changed."""
        wanted = tuple(self.cmd[n] for n in VALVES)
        last = self.pending[-1][1] if self.pending else self.active
        if wanted != last:
            self.pending.append((current_time + self.par[self.DEAD_TIME], wanted))

    def apply_due_commands(self, t: float) -> None:
        while self.pending and self.pending[0][0] <= t + 1e-9:
            self.active = self.pending.pop(0)[1]
