"""Section 4.3.2-4.3.3: the linearised mode-2 loop, its root locus, and the gain rules.

The valve/actuator/load is the third-order block of figure 4.5: the relay and the valves
become an equivalent gain K_E (Pa of pressure difference per metre of error, figure
4.7), the pressure difference lags the command with tau_s, and A_p/m turns it into
acceleration. The loop transfer function per unit K_E (eqs 4.5-4.7) is

    scheme 1:  (A_p/m)                                / (s^2 (1 + tau_s s))
    scheme 2:  (A_p/m) (1 + tau_c s)                  / (s^2 (1 + tau_s s))
    scheme 3:  (A_p/m) (1 + tau_c s + K_p m/A_p s^2)  / (s^2 (1 + tau_s s))

(eq 4.7 prints the pole as -1/tau_c; the text beside it places it at -1/tau_s, which is
what the block diagram gives.) K_E runs from Delta p_M / e for a large error e to
infinity as e -> 0, so the loop is judged over that whole range.

Rules (the thesis's, with the plant's own figures):

* scheme 2: tau_c > tau_s puts the zero left of the lag pole and keeps the whole locus in
  the left half-plane (figures 4.11-4.12); the thesis took tau_c = 0.5 s against
  tau_s = 0.35 s (SIM14), a margin of 0.5/0.35 that is kept here.
* scheme 3: the ratio tau_c/K_p is the slope of the switching line in the
  (v, Delta p) phase plane at zero position error (eqs 4.16-4.17, figure 4.18),
  computed for the plant's own A_p/m, tau_s and Delta p_M from its own mode-2 initial
  states (the thesis's rig gave 11.25e5 N s/m^3, the "K_p = tau_c x 889e-9" of
  section 4.4); tau_c then follows from eq 4.11, which puts the zeros, where the
  dominant roots end as K_E -> infinity, at a damping ratio of 1/sqrt(2). With
  tau_c < tau_s the locus is in the right half-plane for large errors (low K_E) and
  returns to the left one below a critical error; the thesis accepts that ("lower
  values of tau_c ... may show instability with large position errors", section 4.3.3)
  but rejects the tau_c = 10 ms locus that lies mostly on the right (figure 4.19). The
  line drawn here: the linearised loop must be stable for every error inside the +-1 mm
  positioning band (the thesis's own 25 ms / 22.2e-9 sits on it, its EXP12 gains well
  inside); if the eq 4.11 value is not, tau_c is raised at the same ratio until it is.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import control
import numpy as np
from scipy.optimize import brentq

SCHEME2_MARGIN = 0.5 / 0.35  # SIM14: tau_c = 0.5 s against the measured tau_s = 0.35 s
ZETA_ZEROS = 1.0 / math.sqrt(2.0)  # eq 4.11
ERROR_LARGE = 1.0e3  # m: K_E = Delta p_M / ERROR_LARGE, the low end of the locus (about zero gain)
ERROR_SMALL = 1e-6  # m: ... and Delta p_M / ERROR_SMALL the high end ("infinity")
ERROR_BAND = 1e-3  # m: the +-1 mm band; the closed-loop poles marked on the locus
TAU_C_RAISE = 1.25  # factor per try when the scheme-3 loop is unstable inside the band
TAU_C_TRIES = 30


class DesignError(RuntimeError):
    """The plant figures admit no design by these rules."""


def loop(scheme: int, a_over_m: float, tau_s: float, tau_c: float = 0.0, k_p: float = 0.0):
    """Loop transfer function G(s) H(s) per unit K_E (python-control TransferFunction)."""
    if scheme == 1:
        num = [1.0]
    elif scheme == 2:
        num = [tau_c, 1.0]
    elif scheme == 3:
        num = [k_p / a_over_m, tau_c, 1.0]
    else:
        raise ValueError(f"scheme must be 1, 2 or 3, got {scheme}")
    return control.tf([a_over_m * c for c in num], [tau_s, 1.0, 0.0, 0.0])


def gain_range(dp_max: float, n: int = 300) -> np.ndarray:
    """Equivalent gains K_E of the relay, Pa/m, from a large error to a vanishing one."""
    return np.logspace(math.log10(dp_max / ERROR_LARGE), math.log10(dp_max / ERROR_SMALL), n)


@dataclass
class Locus:
    """Root locus of one loop over :func:`gain_range`."""

    scheme: int
    tau_c: float
    k_p: float
    gains: np.ndarray
    loci: np.ndarray  # (gain, branch) complex closed-loop poles
    open_poles: np.ndarray
    open_zeros: np.ndarray
    band_poles: np.ndarray  # closed-loop poles at K_E = Delta p_M / ERROR_BAND
    max_real: float  # largest real part over the whole locus, 1/s
    critical_error: float  # m: the loop is stable for every error below this (0: never)
    dp_max: float

    @property
    def stable(self) -> bool:
        """Stable for every K_E of the range (every error up to ERROR_LARGE)."""
        return self.max_real < 0.0

    @property
    def stable_in_band(self) -> bool:
        return self.critical_error >= ERROR_BAND

    def zero_damping(self) -> float | None:
        """Damping ratio of the complex zeros (scheme 3), None if they are real."""
        z = self.open_zeros
        if z.size != 2 or abs(z[0].imag) < 1e-12:
            return None
        return float(-z[0].real / abs(z[0]))


def locus(scheme: int, a_over_m: float, tau_s: float, dp_max: float,
          tau_c: float = 0.0, k_p: float = 0.0) -> Locus:
    sys = loop(scheme, a_over_m, tau_s, tau_c, k_p)
    gains = gain_range(dp_max)
    data = control.root_locus_map(sys, gains)
    loci = np.asarray(data.loci)
    band = np.asarray(control.root_locus_map(sys, [dp_max / ERROR_BAND]).loci)[0]
    unstable = np.nonzero(np.max(loci.real, axis=1) >= 0.0)[0]
    if unstable.size == 0:
        e_crit = ERROR_LARGE
    elif unstable[-1] == len(gains) - 1:
        e_crit = 0.0
    else:
        e_crit = float(dp_max / gains[unstable[-1] + 1])
    return Locus(scheme, tau_c, k_p, gains, loci, np.asarray(control.poles(sys)),
                 np.asarray(control.zeros(sys)), band, float(np.max(loci.real)), e_crit, dp_max)


# ------------------------------------------------------------------ phase plane (4.3.3)
@dataclass
class SwitchPoint:
    v0: float  # m/s: initial state of mode 2
    dp0: float  # Pa
    v: float  # m/s: where the switch back to c = +1 brings the state to the origin
    dp: float  # Pa

    @property
    def slope(self) -> float:
        """-dp/v of the line from the origin through the switch point, N s/m^3."""
        return -self.dp / self.v


def _switch_curve_v(dp: np.ndarray | float, a_over_m: float, tau_s: float, k_l: float):
    """Velocity on the c = +1 trajectory that ends at (v, dp) = (0, 0), for dp < 0.

    From eqs 4.13-4.14 with c = +1 from (v, dp): dp(t) = K_L + (dp - K_L) e^(-t/tau_s)
    reaches 0 at T = tau_s ln(1 - dp/K_L), when v(T) = v + (A_p/m) (K_L T + tau_s dp);
    v(T) = 0 gives the curve (the integrated form of eq 4.16 through the origin)."""
    return a_over_m * tau_s * (-k_l * np.log1p(-np.asarray(dp) / k_l) - np.asarray(dp))


def _decel_state(t, v0, dp0, a_over_m, tau_s, k_l):
    """State at time t after c = -1 from (v0, dp0)."""
    e = math.exp(-t / tau_s)
    dp = -k_l + (dp0 + k_l) * e
    v = v0 + a_over_m * (-k_l * t + (dp0 + k_l) * tau_s * (1.0 - e))
    return v, dp


def switch_point(v0: float, dp0: float, a_over_m: float, tau_s: float, k_l: float) -> SwitchPoint | None:
    """Figure 4.18: follow c = -1 from the mode-2 initial state (v0 > 0 toward the target,
    dp0) to where it meets the c = +1 trajectory into the origin. None if the piston
    stops before the pressure difference has reversed."""
    if not (v0 > 0 and k_l > 0 and abs(dp0) < k_l):
        return None
    t_neg = tau_s * math.log((dp0 + k_l) / k_l) if dp0 > 0 else 0.0  # dp crosses zero

    def gap(t):
        v, dp = _decel_state(t, v0, dp0, a_over_m, tau_s, k_l)
        return v - float(_switch_curve_v(min(dp, 0.0), a_over_m, tau_s, k_l))

    lo = t_neg + 1e-9
    if gap(lo) <= 0:
        return None
    hi = lo
    for _ in range(200):
        hi = hi * 1.5 + tau_s * 0.01
        if gap(hi) <= 0:
            break
    else:
        return None
    t = brentq(gap, lo, hi, xtol=1e-12)
    v, dp = _decel_state(t, v0, dp0, a_over_m, tau_s, k_l)
    return SwitchPoint(v0, dp0, v, dp)


def phase_plane_ratio(states: list[tuple[float, float]], a_over_m: float, tau_s: float,
                      k_l: float) -> tuple[float, list[SwitchPoint]]:
    """Eq 4.17: tau_c / K_p = mean slope of the lines through the switch points of the
    given mode-2 initial states (v, dp)."""
    pts = [p for p in (switch_point(v, dp, a_over_m, tau_s, k_l) for v, dp in states) if p is not None]
    if not pts:
        raise DesignError("no mode-2 initial state gives a switch point in the (v, dp) plane")
    return float(np.mean([p.slope for p in pts])), pts


# ------------------------------------------------------------------ the rules
@dataclass
class Proposal:
    """Gains from the rules and the loci that justify them."""

    tau_c2: float  # scheme 2
    locus2: Locus
    ratio: float  # tau_c / K_p of scheme 3, N s/m^3
    kp_per_tau_c: float  # K_p / tau_c, m^3/(N s): the plant's own "889e-9"
    tau_c3: float
    k_p3: float
    tau_c3_eq411: float  # eq 4.11 before any raise for stability
    locus3: Locus
    switch_points: list[SwitchPoint] = field(default_factory=list)
    locus3_family: list[Locus] = field(default_factory=list)  # figure 4.19's decreasing tau_c


def propose(a_over_m: float, tau_s: float, dp_max: float,
            mode2_states: list[tuple[float, float]]) -> Proposal:
    if not (a_over_m > 0 and tau_s > 0 and dp_max > 0):
        raise DesignError(f"need A_p/m, tau_s, Delta p_M > 0 (got {a_over_m}, {tau_s}, {dp_max})")
    tau_c2 = SCHEME2_MARGIN * tau_s
    l2 = locus(2, a_over_m, tau_s, dp_max, tau_c2)
    ratio, pts = phase_plane_ratio(mode2_states, a_over_m, tau_s, dp_max)
    m_over_a = 1.0 / a_over_m
    tau_411 = 2.0 * m_over_a / ratio  # eq 4.11 with K_p = tau_c / ratio
    tau_c3 = tau_411
    for _ in range(TAU_C_TRIES):
        l3 = locus(3, a_over_m, tau_s, dp_max, tau_c3, tau_c3 / ratio)
        if l3.stable_in_band:
            break
        tau_c3 *= TAU_C_RAISE
    else:
        raise DesignError(f"no tau_c up to {tau_c3:.3g} s keeps the scheme-3 loop stable inside the band")
    family = [locus(3, a_over_m, tau_s, dp_max, tc, tc / ratio)
              for tc in (2.0 * tau_c3, tau_c3, 0.5 * tau_c3, 0.25 * tau_c3)]
    return Proposal(tau_c2, l2, ratio, 1.0 / ratio, tau_c3, tau_c3 / ratio, tau_411, l3, pts, family)
