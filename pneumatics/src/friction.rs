//! The friction both models share (eq 16 of section 3.6.1 without its acceleration term,
//! and the break-away force of a Karnopp stick state).
//!
//! While sliding in direction s = sign(v):
//!
//! F_f = s (F_C + C_FP |p1 - p2|) + C_FV v
//!
//! (the viscous part is written as C v, equal to s C |v| while sliding, so the force stays
//! smooth when a trial integration stage looks just past v = 0). At rest the piston stays
//! stuck while the driving force is at most
//!
//! F_break = max(F_static, F_C) + C_FP |p1 - p2|:
//!
//! the static value is at least the Coulomb value so that the kinetic friction at v = 0
//! can never exceed the break-away force (which would chatter), and the pressure-dependent
//! seal friction applies at rest as in motion. What else a model adds (the plant's
//! acceleration term, brake and relaxing C_FV; scheme 4's learnt static friction) is its
//! own.

/// The part of the break-away force that does not depend on the pressures: the static
/// friction, never below the Coulomb friction, N.
#[inline(always)]
pub fn static_part(static_friction: f64, coulomb: f64) -> f64 {
    static_friction.max(coulomb)
}

/// Break-away force at the pressure difference `dp`, N: `held` (the [`static_part`]s of
/// every friction that holds the piston) plus the seal friction `pressure` |dp|.
#[inline(always)]
pub fn breakaway(held: f64, pressure: f64, dp: f64) -> f64 {
    held + pressure * dp.abs()
}

/// Friction force while sliding in direction `dir` (+1 / -1) at velocity `v` and pressure
/// difference `dp`, N (signed, +x): Coulomb, pressure-difference and velocity friction.
#[inline(always)]
pub fn sliding(dir: f64, coulomb: f64, pressure: f64, viscous: f64, v: f64, dp: f64) -> f64 {
    dir * (coulomb + pressure * dp.abs()) + viscous * v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sliding_opposes_the_motion_and_grows_with_the_pressure_difference() {
        let (fc, cfp, cfv) = (22.0, 30e-5, 75.0);
        for dir in [1.0, -1.0] {
            let v = 0.2 * dir;
            let low = sliding(dir, fc, cfp, cfv, v, 1e5);
            let high = sliding(dir, fc, cfp, cfv, v, -3e5);
            assert_eq!(low, dir * (22.0 + 30.0 + 15.0));
            assert!(dir * high > dir * low);
        }
    }

    #[test]
    fn breakaway_never_below_the_kinetic_friction_at_rest() {
        for (fs, fc) in [(10.0, 22.0), (22.0, 22.0), (40.0, 22.0)] {
            for dp in [-4e5, 0.0, 2e5] {
                let at_rest = breakaway(static_part(fs, fc), 30e-5, dp);
                assert!(at_rest >= sliding(1.0, fc, 30e-5, 75.0, 0.0, dp));
                assert_eq!(at_rest, fs.max(fc) + 30e-5 * f64::abs(dp));
            }
        }
    }
}
