"""A plant whose identification answers are known in closed form, built with pythonfmu.

Each chamber pressure follows its valve after a pure dead time ``deadTime``: at once if
``lag`` is 0, else as an exact first-order lag with time constant ``lag`` (independent of
the piston position). The piston is a mass with Coulomb friction ``friction`` between
inelastic end stops, plus, if ``frictionArea`` is set, a pressure-dependent friction
``frictionArea * |p1 - p2|`` (the C_FP term of the thesis's eq 16). So, after a valve
reversal:

* the deceleration is the constant (A (p_s - p_e) + friction) / m when ``lag`` = 0,
  and the switching-curve constant is K_sw = m / (2 (A (p_s - p_e) + friction));
* the actuation delay is ``deadTime``;
* A/m and friction/m are the momentum balance's coefficients (with ``frictionArea``,
  friction/m + frictionArea/m |p1 - p2|; when ``lag`` is 0, |p1 - p2| is the same while
  the piston slides, so only that sum is determined, not its two terms);
* tau_s is ``lag``, at every position.

The force is piecewise constant between internal steps, so position and velocity are
integrated exactly over each one.
"""

import math

from pythonfmu.default_experiment import DefaultExperiment

from coupling_plant import CouplingPlant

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
    "frictionArea": (0.0, "Pressure-dependent friction per |p1 - p2|, m2"),
    "dt": (1e-4, "Internal step, s"),
}


class IdealActuator(CouplingPlant):
    author = "test suite"
    description = "Mass with Coulomb friction driven by delayed, first-order chamber pressures"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=3.0, step_size=1e-3)
    PARAMETERS = PARAMETERS
    DEAD_TIME = "deadTime"

    def start(self):
        self.x, self.v = self.par["x0"], 0.0
        self.p1 = self.p2 = self.par["ps"]

    def do_step(self, current_time, step_size):
        P = self.par
        self.command_changes(current_time)
        n = max(1, int(round(step_size / P["dt"])))
        dt = step_size / n
        decay = math.exp(-dt / P["lag"]) if P["lag"] > 0 else 0.0
        A, m, L, Fc0, Cp = P["A"], P["m"], P["L"], P["friction"], P["frictionArea"]
        t = current_time
        for _ in range(n):
            self.apply_due_commands(t)
            drive = A * (self.p1 - self.p2)
            Fc = Fc0 + Cp * abs(self.p1 - self.p2)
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
