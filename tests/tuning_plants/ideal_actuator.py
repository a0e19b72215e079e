"""A plant whose identification answers are known in closed form, built with pythonfmu.

Each chamber pressure follows its valve after a pure dead time ``deadTime``: at once if
``lag`` is 0, else as an exact first-order lag with time constant ``lag`` (independent of
the piston position). The piston is a mass with Coulomb friction ``friction`` between
inelastic end stops. So, after a valve reversal:

* the deceleration is the constant (A (p_s - p_e) + friction) / m when ``lag`` = 0,
  and the switching-curve constant is K_sw = m / (2 (A (p_s - p_e) + friction));
* the actuation delay is ``deadTime``;
* A/m and friction/m are the momentum balance's coefficients;
* tau_s is ``lag``, at every position.

The force is piecewise constant between internal steps, so position and velocity are
integrated exactly over each one.
"""

import math

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Real
from pythonfmu.default_experiment import DefaultExperiment

PARAMETERS = {
    "m": (60.0, "Moving mass, kg"),
    "A": (1.5e-3, "Piston area, m2"),
    "L": (0.25, "Stroke, m"),
    "x0": (0.02, "Initial position, m"),
    "ps": (5.0e5, "Absolute supply pressure, Pa"),
    "pe": (1.0e5, "Absolute exhaust pressure, Pa"),
    "lag": (0.0, "First-order time constant of each chamber pressure, s (0: instant)"),
    "deadTime": (0.012, "Dead time of every valve command change, s"),
    "friction": (200.0, "Coulomb friction force, N"),
    "dt": (1e-4, "Internal step, s"),
}


class IdealActuator(Fmi2Slave):
    author = "test suite"
    description = "Mass with Coulomb friction driven by delayed, first-order chamber pressures"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=3.0, step_size=1e-3)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.par = {k: v for k, (v, _) in PARAMETERS.items()}
        self.cmd = {"valve1.toExhaust": False, "valve2.toExhaust": False}
        self.pending = []
        self.active = (False, False)
        self.x = self.par["x0"]
        self.v = 0.0
        self.p1 = self.p2 = self.par["ps"]
        for name, (_, desc) in PARAMETERS.items():
            self.register_variable(Real(
                name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
                description=desc, getter=(lambda n=name: self.par[n]),
                setter=(lambda val, n=name: self.par.__setitem__(n, float(val)))))
        for name in self.cmd:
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

    def exit_initialization_mode(self):
        self.x, self.v = self.par["x0"], 0.0
        self.p1 = self.p2 = self.par["ps"]
        self.active = (self.cmd["valve1.toExhaust"], self.cmd["valve2.toExhaust"])
        self.pending = []

    def do_step(self, current_time, step_size):
        P = self.par
        wanted = (self.cmd["valve1.toExhaust"], self.cmd["valve2.toExhaust"])
        last = self.pending[-1][1] if self.pending else self.active
        if wanted != last:
            self.pending.append((current_time + P["deadTime"], wanted))
        n = max(1, int(round(step_size / P["dt"])))
        dt = step_size / n
        decay = math.exp(-dt / P["lag"]) if P["lag"] > 0 else 0.0
        A, m, L, Fc = P["A"], P["m"], P["L"], P["friction"]
        t = current_time
        for _ in range(n):
            while self.pending and self.pending[0][0] <= t + 1e-9:
                self.active = self.pending.pop(0)[1]
            drive = A * (self.p1 - self.p2)
            if self.v == 0.0 and abs(drive) <= Fc:
                a = 0.0
            else:
                s = math.copysign(1.0, self.v) if self.v != 0.0 else math.copysign(1.0, drive)
                a = (drive - s * Fc) / m
                if self.v != 0.0 and (self.v + a * dt) * self.v < 0.0 and abs(drive) <= Fc:
                    a = -self.v / dt  # friction brings it to rest within the step
            self.x += self.v * dt + 0.5 * a * dt * dt
            self.v += a * dt
            if self.x <= 0.0:
                self.x, self.v = 0.0, max(self.v, 0.0)
            elif self.x >= L:
                self.x, self.v = L, min(self.v, 0.0)
            for i, exhaust in enumerate(self.active):
                target = P["pe"] if exhaust else P["ps"]
                if i == 0:
                    self.p1 = target + (self.p1 - target) * decay
                else:
                    self.p2 = target + (self.p2 - target) * decay
            t += dt
        return True
