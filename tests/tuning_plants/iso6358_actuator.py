"""A third-party pneumatic actuator, built with pythonfmu at test time.

Deliberately unlike the project's PneumaticActuator in everything but the coupling
interface (inputs ``valve1.toExhaust``, ``valve2.toExhaust``; outputs ``piston.x``,
``piston.v``, ``chamber1.p``, ``chamber2.p``):

* valves: ISO 6358 flow with sonic conductance C and critical pressure ratio b, a
  subsonic index of 0.6 (Sanville's ellipse has 0.5), a linear band next to r = 1; every
  command change takes effect after a fixed dead time (no special first actuation);
* chambers: polytropic, unequal dead volumes, its own supply and atmosphere figures;
* friction: Stribeck (break-away force above the Coulomb level, decaying with a
  Gaussian in v) plus viscous, with a Karnopp stick band;
* end stops: stiff spring-dampers rather than inelastic stops;
* parameter names of its own, which the tuning tool never needs.

Integrated with a fixed internal step (semi-implicit Euler).
"""

import math

from pythonfmu.default_experiment import DefaultExperiment

from coupling_plant import CouplingPlant

PARAMETERS = {
    "mass": (25.0, "Moving mass, kg"),
    "bore_area": (2.0e-3, "Piston area (both sides), m2"),
    "travel": (0.4, "Stroke between the end stops, m"),
    "start_position": (0.03, "Initial piston position, m"),
    "supply_pressure": (7.0e5, "Absolute supply pressure, Pa"),
    "atmosphere": (1.013e5, "Absolute exhaust pressure, Pa"),
    "C_supply": (1.0e-8, "ISO 6358 sonic conductance of the supply path, m3/(s Pa)"),
    "b_supply": (0.30, "ISO 6358 critical pressure ratio of the supply path"),
    "C_exhaust": (1.4e-8, "ISO 6358 sonic conductance of the exhaust path, m3/(s Pa)"),
    "b_exhaust": (0.25, "ISO 6358 critical pressure ratio of the exhaust path"),
    "subsonic_index": (0.6, "ISO 6358 subsonic index m"),
    "laminar_ratio": (0.999, "Pressure ratio above which the flow is linear in the difference"),
    "valve_dead_time": (0.006, "Dead time of every valve command change, s"),
    "polytropic_index": (1.2, "Polytropic exponent of the chamber processes"),
    "temperature": (293.15, "Gas temperature, K"),
    "dead_volume_1": (25e-6, "Dead volume of chamber 1, m3"),
    "dead_volume_2": (40e-6, "Dead volume of chamber 2, m3"),
    "coulomb_force": (30.0, "Coulomb friction force, N"),
    "breakaway_force": (45.0, "Break-away (static) friction force, N"),
    "stribeck_velocity": (0.02, "Stribeck velocity, m/s"),
    "viscous_coefficient": (120.0, "Viscous friction coefficient, N s/m"),
    "stop_stiffness": (2.0e6, "End-stop stiffness, N/m"),
    "stop_damping": (4.0e3, "End-stop damping, N s/m"),
    "internal_step": (2e-4, "Fixed internal integration step, s"),
}
R_AIR = 287.0
RHO_ANR = 1.185  # kg/m3 at the ISO 8778 reference (20 C, 1 bar abs)
T_ANR = 293.15
STICK_V = 1e-4  # m/s


def iso6358_flow(p_up, p_down, C, b, m, laminar, T):
    """Mass flow (kg/s) from p_up to p_down (p_up >= p_down) per ISO 6358."""
    r = p_down / p_up
    q_choked = C * p_up * RHO_ANR * math.sqrt(T_ANR / T)
    if r <= b:
        return q_choked
    if r < laminar:
        return q_choked * (1.0 - ((r - b) / (1.0 - b)) ** 2) ** m
    edge = (1.0 - ((laminar - b) / (1.0 - b)) ** 2) ** m
    return q_choked * edge * (1.0 - r) / (1.0 - laminar)


class Iso6358Actuator(CouplingPlant):
    author = "test suite"
    description = "Cylinder with ISO 6358 valves, Stribeck friction and compliant end stops"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=3.0, step_size=1e-3)
    PARAMETERS = PARAMETERS
    DEAD_TIME = "valve_dead_time"

    def start(self):
        self.x, self.v = self.par["start_position"], 0.0
        self.p1 = self.p2 = self.par["supply_pressure"]

    def _chamber_flow(self, p, to_exhaust):
        P = self.par
        T = P["temperature"]
        if to_exhaust:
            pe = P["atmosphere"]
            return -iso6358_flow(p, pe, P["C_exhaust"], P["b_exhaust"], P["subsonic_index"],
                                 P["laminar_ratio"], T) if p > pe else 0.0
        ps = P["supply_pressure"]
        if ps >= p:
            return iso6358_flow(ps, p, P["C_supply"], P["b_supply"], P["subsonic_index"],
                                P["laminar_ratio"], T)
        return -iso6358_flow(p, ps, P["C_supply"], P["b_supply"], P["subsonic_index"],
                             P["laminar_ratio"], T)

    def do_step(self, current_time, step_size):
        P = self.par
        self.command_changes(current_time)
        n = max(1, int(math.ceil(step_size / P["internal_step"] - 1e-9)))
        dt = step_size / n
        A, m, L = P["bore_area"], P["mass"], P["travel"]
        nRT = P["polytropic_index"] * R_AIR * P["temperature"]
        k_s, c_s = P["stop_stiffness"], P["stop_damping"]
        Fc, Fs, vs, cv = (P["coulomb_force"], P["breakaway_force"], P["stribeck_velocity"],
                          P["viscous_coefficient"])
        n_poly = P["polytropic_index"]
        t = current_time
        for _ in range(n):
            self.apply_due_commands(t)
            x, v = self.x, self.v
            V1 = P["dead_volume_1"] + A * x
            V2 = P["dead_volume_2"] + A * (L - x)
            md1 = self._chamber_flow(self.p1, self.active[0])
            md2 = self._chamber_flow(self.p2, self.active[1])
            self.p1 += dt * (nRT * md1 - n_poly * self.p1 * A * v) / V1
            self.p2 += dt * (nRT * md2 + n_poly * self.p2 * A * v) / V2
            f_stop = 0.0
            if x < 0.0:
                f_stop = -k_s * x - c_s * min(v, 0.0)
            elif x > L:
                f_stop = -k_s * (x - L) - c_s * max(v, 0.0)
            f_drive = A * (self.p1 - self.p2) + f_stop
            if abs(v) < STICK_V and abs(f_drive) <= Fs:
                v_new = 0.0
            else:
                sgn = math.copysign(1.0, v) if abs(v) >= STICK_V else math.copysign(1.0, f_drive)
                friction = sgn * (Fc + (Fs - Fc) * math.exp(-(v / vs) ** 2)) + cv * v
                v_new = v + dt * (f_drive - friction) / m
                if abs(v) >= STICK_V and v_new * v < 0.0 and abs(f_drive) <= Fs:
                    v_new = 0.0  # friction stops the piston; it does not reverse it
            self.v = v_new
            self.x = x + dt * v_new
            t += dt
        return True
