"""A deliberately different "third-party" plant, built with pythonfmu at test time.

Second-order mass with a first-order pressure lag: each chamber pressure relaxes towards
supply or exhaust with time constant ``lag.tau`` (the simplified valve/actuator block of
the thesis's figure 4.5), the piston is a mass with viscous friction between end stops.
It exposes only the subset of the PneumaticActuator interface a controller needs:
inputs ``valve1.toExhaust``, ``valve2.toExhaust``; outputs ``piston.x``, ``piston.v``,
``chamber1.p``, ``chamber2.p``. No sensor.* outputs, no Karnopp stick state.
"""

from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Real
from pythonfmu.default_experiment import DefaultExperiment

PARAMETERS = {
    "load.m": (37.0, "Moving mass, kg"),
    "cylinder.A": (2.9e-3, "Piston area, m2"),
    "cylinder.L": (0.3, "Stroke, m"),
    "damping.c": (4000.0, "Viscous friction coefficient, N s/m"),
    "lag.tau": (0.05, "First-order time constant of each chamber pressure, s"),
    "supply.p": (6.0e5, "Absolute supply pressure, Pa"),
    "exhaust.p": (1.0e5, "Absolute exhaust pressure, Pa"),
    "initial.x": (0.03, "Initial position, m"),
    "solver.dt": (1e-4, "Fixed internal Euler step, s"),
}


class ThirdPartyPlant(Fmi2Slave):
    author = "test suite"
    description = "Mass with viscous friction driven by two first-order pressure lags"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=3.0, step_size=1e-3)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.par = {k: v for k, (v, _) in PARAMETERS.items()}
        self.cmd = {"valve1.toExhaust": False, "valve2.toExhaust": False}
        self.x = self.par["initial.x"]
        self.v = 0.0
        self.p1 = self.p2 = self.par["supply.p"]
        for name, (_, desc) in PARAMETERS.items():
            self.register_variable(Real(
                name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
                description=desc,
                getter=(lambda n=name: self.par[n]),
                setter=(lambda val, n=name: self.par.__setitem__(n, float(val)))))
        for name in self.cmd:
            self.register_variable(Boolean(
                name, causality=Fmi2Causality.input, variability=Fmi2Variability.discrete,
                description="true: chamber to exhaust, false: to supply",
                getter=(lambda n=name: self.cmd[n]),
                setter=(lambda val, n=name: self.cmd.__setitem__(n, bool(val)))))
        outputs = {
            "piston.x": lambda: self.x,
            "piston.v": lambda: self.v,
            "chamber1.p": lambda: self.p1,
            "chamber2.p": lambda: self.p2,
        }
        for name, getter in outputs.items():
            self.register_variable(Real(name, causality=Fmi2Causality.output,
                                        variability=Fmi2Variability.continuous, getter=getter))

    def exit_initialization_mode(self):
        self.x = self.par["initial.x"]
        self.v = 0.0
        self.p1 = self.p2 = self.par["supply.p"]

    def do_step(self, current_time, step_size):
        P = self.par
        n = max(1, int(round(step_size / P["solver.dt"])))
        dt = step_size / n
        t1 = P["exhaust.p"] if self.cmd["valve1.toExhaust"] else P["supply.p"]
        t2 = P["exhaust.p"] if self.cmd["valve2.toExhaust"] else P["supply.p"]
        a_lag = dt / P["lag.tau"]
        for _ in range(n):
            self.p1 += (t1 - self.p1) * a_lag
            self.p2 += (t2 - self.p2) * a_lag
            force = P["cylinder.A"] * (self.p1 - self.p2)
            # semi-implicit: viscous term implicit, stable for any dt
            self.v = (self.v + dt * force / P["load.m"]) / (1.0 + dt * P["damping.c"] / P["load.m"])
            self.x += dt * self.v
            if self.x <= 0.0:
                self.x, self.v = 0.0, max(self.v, 0.0)
            elif self.x >= P["cylinder.L"]:
                self.x, self.v = P["cylinder.L"], min(self.v, 0.0)
        return True
