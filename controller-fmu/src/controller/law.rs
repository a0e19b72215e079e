//! The pure control laws: the mode-1 switching test, the mode-2 switching functions, the
//! relay, and the mapping of the command onto the two 3/2 valves. No state, no time.

use super::params::Scheme;

/// Mode-1 end test (section 4.3.1, eqs 4.3-4.4, with the symmetric curve for the other
/// direction): the trajectory has reached the switching curve when the piston moves
/// toward the target (`v * direction > 0`) and the remaining distance is at most
/// `k_sw * v^2`. `remaining = x_d - x`, `direction` = +1 or -1, the sign of `remaining`
/// when the move started.
pub fn on_switching_curve(k_sw: f64, remaining: f64, v: f64, direction: f64) -> bool {
    v * direction > 0.0 && remaining.abs() <= k_sw * v * v
}

/// Has the piston reached or passed the target during mode 1
/// (`(x_d - x) * direction <= 0`)? Then mode 1 ends as well.
pub fn reached_target(remaining: f64, direction: f64) -> bool {
    remaining * direction <= 0.0
}

/// Mode-2 switching function e (section 4.3.2, list in section 4.4, eq 4.15 up to sign):
/// scheme 1: `x_d - x`; scheme 2: `x_d - (x + tau_c v)`;
/// scheme 3: `x_d - (x + tau_c v + K_p (p1 - p2))`, pressures in Pa.
#[allow(clippy::too_many_arguments)]
pub fn switching_function(scheme: Scheme, tau_c: f64, k_p: f64, x_d: f64, x: f64, v: f64, p1: f64, p2: f64) -> f64 {
    match scheme {
        Scheme::Position => x_d - x,
        Scheme::PositionVelocity => x_d - (x + tau_c * v),
        Scheme::PositionVelocityPressure => x_d - (x + tau_c * v + k_p * (p1 - p2)),
        // Scheme 4 has no relay; its nearest thesis equivalent is scheme 3's function.
        Scheme::Precision => x_d - (x + tau_c * v + k_p * (p1 - p2)),
    }
}

/// The relay: +1 for e > 0, -1 for e < 0, and 0 (closed mode, both chambers to supply)
/// for e == 0 exactly and for a NaN that could only come from overflowing finite inputs.
/// sign(0) = 0 keeps the relay symmetric and history-free, and an exact equilibrium
/// (x = x_d, v = 0, p1 = p2) then leaves the piston in the rest state of section 3.2
/// instead of kicking it in an arbitrary direction.
pub fn relay(e: f64) -> i32 {
    if e > 0.0 {
        1
    } else if e < 0.0 {
        -1
    } else {
        0
    }
}

/// `(valve1_to_exhaust, valve2_to_exhaust)` for a command: +1 supplies chamber 1 and
/// exhausts chamber 2 (drives toward +x); -1 the reverse; 0 both to supply (closed mode,
/// section 3.2). Any other value is treated as 0.
pub fn valves(command: i32) -> (bool, bool) {
    match command {
        1 => (false, true),
        -1 => (true, false),
        _ => (false, false),
    }
}

/// The `command` output for a valve pair: +1 / -1 for the two thrust states, 0 for both
/// to supply, 2 for both to exhaust (used by scheme 4 only).
pub fn command_of(valves: (bool, bool)) -> i32 {
    match valves {
        (false, true) => 1,
        (true, false) => -1,
        (false, false) => 0,
        (true, true) => 2,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relay_signs() {
        assert_eq!(relay(1e-300), 1);
        assert_eq!(relay(-1e-300), -1);
        assert_eq!(relay(0.0), 0);
        assert_eq!(relay(-0.0), 0);
        assert_eq!(relay(f64::NAN), 0);
        assert_eq!(relay(f64::INFINITY), 1);
    }

    #[test]
    fn curve_needs_motion_toward_target() {
        // 20 mm to go, 0.5 m/s toward: 0.16 * 0.25 = 40 mm >= 20 mm
        assert!(on_switching_curve(0.16, 0.02, 0.5, 1.0));
        // same speed away from the target
        assert!(!on_switching_curve(0.16, 0.02, -0.5, 1.0));
        // negative direction, symmetric curve
        assert!(on_switching_curve(0.16, -0.02, -0.5, -1.0));
        assert!(!on_switching_curve(0.16, 0.05, 0.5, 1.0));
    }
}
