"""The ISO 6358 plant of iso6358_actuator.py with one more output, ``supply.m``: the net
air mass drawn from the supply since the start, kg (the integral of the supply-side mass
flow of both chambers, signed: a chamber above the supply pressure pushes air back).

Only for docs/precision.md's air comparison of schemes 3 and 4 on this plant
(``python -m pneumatic_fmu.studies.scheme4_plants air``); the dynamics are the parent's, unchanged:
the flow it integrates is the one the parent's chambers receive, over the parent's own
internal steps. Build it with ``project_files=[iso6358_actuator.py, coupling_plant.py]``.
"""

from __future__ import annotations

import math

from pythonfmu import Fmi2Causality, Fmi2Variability, Real

from iso6358_actuator import Iso6358Actuator


class Iso6358AirActuator(Iso6358Actuator):
    description = "Iso6358Actuator with the air drawn from the supply as an output (supply.m)"

    def __init__(self, **kwargs):
        self.supply_m = 0.0
        self._dt = 0.0
        super().__init__(**kwargs)
        self.register_variable(Real("supply.m", causality=Fmi2Causality.output,
                                    variability=Fmi2Variability.continuous,
                                    getter=lambda: self.supply_m,
                                    description="net air mass drawn from the supply, kg"))

    def start(self):
        super().start()
        self.supply_m = 0.0

    def _chamber_flow(self, p, to_exhaust):
        md = super()._chamber_flow(p, to_exhaust)
        if not to_exhaust:
            self.supply_m += md * self._dt
        return md

    def do_step(self, current_time, step_size):
        # the parent's internal step, as its do_step computes it
        n = max(1, int(math.ceil(step_size / self.par["internal_step"] - 1e-9)))
        self._dt = step_size / n
        return super().do_step(current_time, step_size)
