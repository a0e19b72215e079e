"""Standalone fmpy driver for scripts/memcheck.sh: EXP12 (Table 5.1) as a closed loop of
dist/PneumaticActuator.fmu and dist/DualModeController.fmu at 1 ms, plus the other entry
points a master uses (FMU state get/set/serialize/deserialize/free, reset, terminate,
free), so valgrind sees every path of our libraries.

Coupling per 1 ms step: read the plant's measured outputs -> set the controller's inputs
-> controller doStep -> set the plant's valve inputs -> plant doStep.

Usage: python scripts/memcheck_exp12.py [--seconds 3.0] [--dist DIR]
Exit status 0 if the run completed and EXP12 ended within 1 mm of its target.
"""

from __future__ import annotations

import argparse
import pathlib
import shutil
import sys

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

ROOT = pathlib.Path(__file__).resolve().parent.parent


class Fmu:
    def __init__(self, path: pathlib.Path, name: str):
        self.md = read_model_description(str(path))
        self.dir = extract(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.slave = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self.dir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self.slave.instantiate(loggingOn=False)

    def refs(self, *names: str) -> list[int]:
        return [self.vr[n] for n in names]

    def init(self, reals: dict[str, float] | None = None, ints: dict[str, int] | None = None,
             bools: dict[str, bool] | None = None) -> None:
        s = self.slave
        for n, v in (reals or {}).items():
            s.setReal([self.vr[n]], [v])
        for n, v in (ints or {}).items():
            s.setInteger([self.vr[n]], [v])
        for n, v in (bools or {}).items():
            s.setBoolean([self.vr[n]], [v])
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()

    def close(self) -> None:
        self.slave.terminate()
        self.slave.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


CONTROLLER = dict(
    reals={"Ksw": 0.16, "tau_c": 0.032, "Kp": 92e-9, "target.x": 0.13},
    ints={"scheme": 3},
    bools={"holdOnArrival": False},
)


def run(plant: Fmu, ctrl: Fmu, steps: int, first: int = 0, h: float = 1e-3) -> float:
    p_out = plant.refs("sensor.x", "sensor.v", "sensor.p1", "sensor.p2")
    c_in = ctrl.refs("piston.x", "piston.v", "chamber1.p", "chamber2.p")
    c_valves = ctrl.refs("valve1.toExhaust", "valve2.toExhaust")
    p_valves = plant.refs("valve1.toExhaust", "valve2.toExhaust")
    x = plant.refs("piston.x")
    ps, cs = plant.slave, ctrl.slave
    for k in range(first, first + steps):
        t = k * h
        cs.setReal(c_in, ps.getReal(p_out))
        cs.doStep(t, h)
        ps.setBoolean(p_valves, cs.getBoolean(c_valves))
        ps.doStep(t, h)
    return ps.getReal(x)[0]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=3.0)
    ap.add_argument("--dist", default=str(ROOT / "dist"))
    args = ap.parse_args()
    dist = pathlib.Path(args.dist)
    steps = int(round(args.seconds / 1e-3))

    plant = Fmu(dist / "PneumaticActuator.fmu", "plant")
    ctrl = Fmu(dist / "DualModeController.fmu", "controller")
    plant.init()
    ctrl.init(**CONTROLLER)

    # first half, then the FMU state paths, then the second half
    x_mid = run(plant, ctrl, steps // 2)
    for f in (plant, ctrl):
        s = f.slave
        state = s.getFMUstate()
        data = s.serializeFMUstate(state)
        s.setFMUstate(state)
        copy = s.deSerializeFMUstate(data)
        s.setFMUstate(copy)
        s.freeFMUstate(copy)
        s.freeFMUstate(state)
    x_end = run(plant, ctrl, steps - steps // 2, first=steps // 2)

    # reset both and run a short second experiment
    for f in (plant, ctrl):
        f.slave.reset()
    plant.init()
    ctrl.init(**CONTROLLER)
    run(plant, ctrl, 200)

    plant.close()
    ctrl.close()
    error_mm = abs(x_end - 0.13) * 1e3
    print(f"EXP12: {steps} steps, x = {x_mid * 1e3:.2f} mm at half time, {x_end * 1e3:.2f} mm at the end (error {error_mm:.2f} mm)")
    return 0 if error_mm <= 1.0 else 1


if __name__ == "__main__":
    sys.exit(main())
