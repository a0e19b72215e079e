"""Everything the tuning tool assumes about the FMUs it works with, in one place.

The plant is any FMI 2.0 Co-Simulation FMU with the coupling interface below; nothing
else about it (no parameter name, no internal variable) is used. The controller is
this project's DualModeController, whose parameter names are the keys of the TOML the
tool writes. A later rename of a controller parameter is a change to this file only.
"""

from __future__ import annotations

# ----------------------------------------------------------------- plant coupling
VALVE1 = "valve1.toExhaust"  # Boolean input: true connects chamber 1 to exhaust
VALVE2 = "valve2.toExhaust"  # Boolean input: true connects chamber 2 to exhaust
PLANT_INPUTS = (VALVE1, VALVE2)

POSITION = "piston.x"  # m
VELOCITY = "piston.v"  # m/s
PRESSURE1 = "chamber1.p"  # Pa
PRESSURE2 = "chamber2.p"  # Pa
PLANT_OUTPUTS = (POSITION, VELOCITY, PRESSURE1, PRESSURE2)

# Relay command c -> (valve 1 to exhaust, valve 2 to exhaust), as the controller maps it
# (section 3.2): +1 supplies chamber 1 and exhausts chamber 2, driving toward +x; -1 the
# reverse; 0 is the closed mode (both chambers to supply), the rest state of the thesis.
VALVES_FOR_COMMAND = {+1: (False, True), -1: (True, False), 0: (False, False)}
# Both chambers to exhaust at once (the second step of the held-piston test).
VENT_BOTH = (True, True)

# ----------------------------------------------------------------- controller
SCHEME = "scheme"  # Integer 1..3: mode-2 law
K_SW = "Ksw"  # s^2/m: mode-1 switching-curve constant
TAU_C = "tau_c"  # s: velocity feedback time constant
K_P = "Kp"  # m^3/N: differential-pressure feedback gain
GAINS = (SCHEME, K_SW, TAU_C, K_P)
MODE1_RATE = "mode1.rate"  # Hz: mode-1 sampling rate (the switching-curve test runs at it)
