//! Inertia load with end stops (eq 12, section 3.3.3).
//!
//! The driving force on piston and load is A (p1 - p2) + F_ext, where F_ext is an
//! optional external force (N, positive toward +x). The stops at x = 0 (bump stop)
//! and x = L are inelastic: on impact the velocity is set to zero and the piston
//! stays at the stop while the net force presses into it. Leaving a stop needs
//! the force to point away from it and to exceed the break-away friction.

/// Driving force (N, +x) from the pressure difference and the external force.
pub fn drive_force(piston_area: f64, p1: f64, p2: f64, external: f64) -> f64 {
    piston_area * (p1 - p2) + external
}

/// May the piston at `x` start moving in direction `dir` (+1 / -1)? Not into a stop.
pub fn direction_allowed(x: f64, stroke: f64, dir: i8) -> bool {
    if dir > 0 {
        x < stroke
    } else {
        x > 0.0
    }
}

/// Distance (m) from `x` to the stop ahead when moving in direction `dir`;
/// negative once the stop has been passed.
pub fn gap_ahead(x: f64, stroke: f64, dir: i8) -> f64 {
    if dir > 0 {
        stroke - x
    } else {
        x
    }
}

/// Position of the stop ahead in direction `dir`.
pub fn stop_ahead(stroke: f64, dir: i8) -> f64 {
    if dir > 0 {
        stroke
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stops() {
        assert!(!direction_allowed(0.0, 0.3, -1));
        assert!(direction_allowed(0.0, 0.3, 1));
        assert!(!direction_allowed(0.3, 0.3, 1));
        assert_eq!(gap_ahead(0.1, 0.3, 1), 0.3 - 0.1);
        assert_eq!(gap_ahead(0.1, 0.3, -1), 0.1);
        assert_eq!(drive_force(2.9e-3, 2e5, 1e5, 10.0), 300.0);
    }
}
