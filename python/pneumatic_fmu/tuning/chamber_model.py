"""The chamber pressure equation of scheme 4's internal model, in numpy, for fitting it to
a plant's records.

Scheme 4 predicts with the model of ``controller-fmu/src/controller/scheme4/model.rs``:
each chamber is polytropic (the thesis's eqs 6-7 with the exponent n of section 3.5.1),

    dp_i/dt = (n / V_i) (R T mdot_i - p_i dV_i/dt),   V_1 = V_dead1 + A x,  V_2 = V_dead2 + A (L - x),

fed through its valve's supply or exhaust path by Sanville's orifice flow (eqs 10-11),
with the linear (laminar) band the model puts next to equal pressures:

    mdot = K A_o p_up f(r) / sqrt(T),   r = p_down / p_up,   K = sqrt(gamma / R (2 / (gamma + 1))^((gamma + 1) / (gamma - 1))),
    f = 1 (r <= b);  sqrt(1 - ((r - b) / (1 - b))^2) (b < r < 1 - band);  f(1 - band) (1 - r) / band (above).

Divided by the piston area the equation only involves ratios: with the dead length
l_i = V_dead_i / A and the orifice area per piston area a_o = A_o / A,

    dp_1/dt = n R sqrt(T) K a_o psi(p_port, p_1) / (l_1 + x) - n p_1 v / (l_1 + x)

(chamber 2 with L - x and -v), psi = p_up f(r) with the sign of the flow. T enters only
through sqrt(T) a_o, so it cannot be told from the orifice areas (a stated prior); n
multiplies both terms and is told from the flow only by the motion term.

:func:`step` advances many independent chamber states at once by exponential
Rosenbrock-Euler sub-steps (second order, and stable however steep the laminar band
makes the flow near equal pressures: at a 15 cm^3 dead volume with a 14e-6 m^2 orifice
its time constant is below 0.1 ms).
"""

from __future__ import annotations

import math
import numpy as np

# The constants of the controller's model (scheme4/model.rs), which its parameters do not set.
GAS_CONSTANT = 287.0  # J/(kg K)
GAMMA = 1.4
LINEAR_BAND = 1e-3
FLOW_CONSTANT = math.sqrt(GAMMA / GAS_CONSTANT * (2.0 / (GAMMA + 1.0)) ** ((GAMMA + 1.0) / (GAMMA - 1.0)))


def flow_function(r: np.ndarray, b: float) -> tuple[np.ndarray, np.ndarray]:
    """Sanville's f(r) with the laminar band, and df/dr, for 0 <= r <= 1."""
    edge_z = (1.0 - LINEAR_BAND - b) / (1.0 - b)
    slope = math.sqrt(max(1.0 - edge_z * edge_z, 0.0)) / LINEAR_BAND
    z = (r - b) / (1.0 - b)
    root = np.sqrt(np.maximum(1.0 - z * z, 1e-300))
    ellipse = (r > b) & (r < 1.0 - LINEAR_BAND)
    laminar = r >= 1.0 - LINEAR_BAND
    f = np.where(ellipse, root, np.where(laminar, slope * (1.0 - r), 1.0))
    df = np.where(ellipse, -z / (root * (1.0 - b)), np.where(laminar, -slope, 0.0))
    return f, df


def psi(p_port: np.ndarray, p: np.ndarray, b: float) -> tuple[np.ndarray, np.ndarray]:
    """p_up f(r) signed as the flow into the chamber, and its derivative in p."""
    inflow = p_port >= p
    up = np.maximum(np.where(inflow, p_port, p), 1.0)
    down = np.where(inflow, p, p_port)
    f, df = flow_function(np.clip(down / up, 0.0, 1.0), b)
    r = down / up
    # inflow: up f(p / up) -> d/dp = f'(r);  outflow: -p f(q / p) -> d/dp = -(f - r f')
    value = np.where(inflow, up * f, -up * f)
    slope = np.where(inflow, df, -(f - r * df))
    return value, slope


def _phi1(z: np.ndarray) -> np.ndarray:
    """(e^z - 1) / z, accurate near 0."""
    small = np.abs(z) < 1e-6
    zs = np.where(small, 1.0, z)
    return np.where(small, 1.0 + 0.5 * z, np.expm1(zs) / zs)


def gain(n: float, temperature: float) -> float:
    """n R sqrt(T) K: dp/dt = gain a_o psi / l + ... (1/s per unit of psi / l)."""
    return n * GAS_CONSTANT * math.sqrt(temperature) * FLOW_CONSTANT


def step(p: np.ndarray, h: np.ndarray, a_o: np.ndarray, port: np.ndarray, length: np.ndarray,
         dlength: np.ndarray, compression: np.ndarray, dcompression: np.ndarray, b: float, n: float,
         temperature: float, substeps: int) -> np.ndarray:
    """Advance chamber pressures ``p`` by ``h`` (arrays, one entry per independent state),
    the valve connecting the chamber through the orifice ``a_o`` (per piston area) to the
    port pressure ``port``, both held over the step.

    ``length``: the chamber's volume per piston area at the start (l + x for chamber 1,
    l + L - x for chamber 2), ``dlength`` its change over ``h``; ``compression``: the
    volume rate per piston area (v for chamber 1, -v for chamber 2) at the start,
    ``dcompression`` its change over ``h`` (both linear over the step)."""
    g = gain(n, temperature) * a_o
    dt = h / substeps
    for j in range(substeps):
        s = (j + 0.5) / substeps
        ell = length + s * dlength
        w = compression + s * dcompression
        value, slope = psi(port, p, b)
        rate = (g * value - n * p * w) / ell
        jac = (g * slope - n * w) / ell
        p = p + dt * _phi1(dt * jac) * rate
    return np.maximum(p, 1.0)
