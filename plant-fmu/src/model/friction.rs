//! Friction of actuator and load, and of the optional brake where it acts as rigid Coulomb
//! friction (its own model, with stiction growth, Stribeck curve and compliance, is
//! `brake.rs`). The sliding force and the break-away force without the brake and the
//! acceleration term are [`pneumatics::friction`]'s.
//!
//! While sliding in direction s = sign(v) (eq 12, 13 and 16 of sections 3.3.3 and
//! 3.6.1, plus the brake of section 5.7):
//!
//! F_f = s (F_C + F_C,brake + C_FP |p1 - p2|) + (C_FV + C_V,brake) v + s C_FA |a|
//!
//! (the viscous part is written as C v, equal to s C |v| while sliding, so the
//! force stays smooth when a trial integration stage looks just past v = 0; the
//! event logic never lets the accepted motion continue past a zero of v).
//!
//! The acceleration term would make m a = F_drive - F_f an algebraic loop. It is
//! solved in closed form: with G = F_drive - s F_0 - C v,
//! m a + s C_FA |a| = G. For C_FA < m the left side is strictly increasing in a,
//! so a has the sign of G and a = G / (m + s C_FA sign(G)) (case a >= 0 and case
//! a < 0 of the equation; no iteration).
//!
//! C_FV switches from its first-stroke value to its "reversed" value at the first
//! reversal of the motion (section 3.6.1: 75 N s/m for the first stroke "followed
//! by a change ... to 375 N s/m for all subsequent motion", SIM12, Table 4.2). The
//! flag is latched: it never clears during a run, as in the thesis, where the high
//! value models the seal/load behaviour during the rapid switching of point to
//! point positioning. A new plant instance starts with the first-stroke value.
//! Optionally (`decay_rate` > 0, not in the thesis's model) the high value relaxes back:
//! C_FV(t) = C_FV + (C_FV,reversed - C_FV) exp(-rate (t - t_r)), t_r the time of the
//! latest reversal, so it is high for a while after each reversal and low after a long
//! smooth stroke. With the default rate 0 the switch is the latched step above.
//!
//! At rest (Karnopp-type stick state) the piston stays stuck while the driving
//! force is at most the break-away force
//! F_break = max(F_static, F_C) + max(F_static,brake, F_C,brake) + C_FP |p1 - p2|:
//! each static value is at least its own Coulomb value so that the kinetic friction
//! at v = 0 can never exceed the break-away force (which would chatter), and the
//! pressure-dependent seal friction applies at rest as in motion.

use pneumatics::friction;
use serde::{Deserialize, Serialize};

/// Friction coefficients, copied from the plant parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrictionCoefficients {
    pub coulomb: f64,
    pub viscous: f64,
    pub viscous_reversed: f64,
    pub acceleration: f64,
    pub pressure: f64,
    pub static_friction: f64,
    pub brake_coulomb: f64,
    pub brake_static: f64,
    pub brake_viscous: f64,
    /// Rate of relaxation of C_FV after a reversal, 1/s (0: latched step).
    pub viscous_decay_rate: f64,
}

/// Discrete friction state: has the motion reversed yet, and the last direction.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FrictionState {
    /// Latched after the first reversal of motion (C_FV -> C_FV_reversed).
    pub reversed: bool,
    /// Direction of the last motion, 0 before any motion.
    pub last_direction: i8,
    /// Time of the latest reversal of motion, s (0 before the first).
    pub reversal_time: f64,
}

impl FrictionState {
    /// Record the start of sliding in direction `dir` (+1 / -1) at time `t`.
    pub fn start_motion(&mut self, dir: i8, t: f64) {
        if self.last_direction != 0 && dir != self.last_direction {
            self.reversed = true;
            self.reversal_time = t;
        }
        self.last_direction = dir;
    }
}

impl FrictionCoefficients {
    /// Break-away force magnitude at rest, N.
    pub fn breakaway(&self, dp: f64) -> f64 {
        self.breakaway_with(friction::static_part(self.brake_static, self.brake_coulomb), dp)
    }

    /// As [`FrictionCoefficients::breakaway`] with the brake's share given (N): its static
    /// force after the time at rest, or 0 for blocks that hold the rod by their deflection.
    #[inline]
    pub fn breakaway_with(&self, brake: f64, dp: f64) -> f64 {
        friction::breakaway(friction::static_part(self.static_friction, self.coulomb) + brake, self.pressure, dp)
    }
}

/// Friction while sliding (eq 16 with the brake of section 5.7), with the parameter-only
/// parts precomputed (no division: the two possible denominators m +- C_FA of the closed
/// form in the module docs are inverted once).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlidingFriction {
    /// F_C + F_C,brake, N.
    base: f64,
    pressure: f64,
    /// Viscous coefficient before / after the first reversal (incl. brake), N s/m.
    viscous: [f64; 2],
    acceleration: f64,
    /// 1 / (m + C_FA), 1 / (m - C_FA).
    inv_mass: [f64; 2],
    /// Relaxation rate of C_FV after a reversal, 1/s (0: latched).
    decay_rate: f64,
}

impl SlidingFriction {
    pub fn new(c: &FrictionCoefficients, mass: f64) -> Self {
        SlidingFriction {
            base: c.coulomb + c.brake_coulomb,
            pressure: c.pressure,
            viscous: [c.viscous + c.brake_viscous, c.viscous_reversed + c.brake_viscous],
            acceleration: c.acceleration,
            inv_mass: [1.0 / (mass + c.acceleration), 1.0 / (mass - c.acceleration)],
            decay_rate: c.viscous_decay_rate,
        }
    }

    /// Does C_FV relax after a reversal (else it is the latched step)?
    #[inline]
    pub fn decays(&self) -> bool {
        self.decay_rate > 0.0
    }

    /// The viscous coefficient (incl. brake) `since_reversal` seconds after the latest
    /// reversal, with C_FV relaxing at the decay rate (see the module docs).
    #[inline]
    pub fn relaxed_viscous(&self, reversed: bool, since_reversal: f64) -> f64 {
        if !reversed {
            return self.viscous[0];
        }
        let [low, high] = self.viscous;
        low + (high - low) * (-self.decay_rate * since_reversal.max(0.0)).exp()
    }

    /// Acceleration and signed friction force while sliding in `dir` (+1 / -1) with
    /// velocity `v`, driving force `drive` (N, +x), pressure difference `dp` and the C_FV
    /// latch `reversed`. Returns `(a, friction)` with `mass * a = drive - friction`:
    /// F_0 = s (F_C + F_C,brake + C_FP |dp|) + C v, G = drive - F_0,
    /// a = G / (m + s C_FA sign(G)), friction = F_0 + s C_FA |a|.
    #[inline]
    pub fn sliding(&self, reversed: bool, drive: f64, dir: i8, v: f64, dp: f64) -> (f64, f64) {
        self.sliding_with_viscous(self.viscous[reversed as usize], drive, dir, v, dp)
    }

    /// As [`SlidingFriction::sliding`] with the viscous coefficient (incl. brake) given.
    #[inline(always)]
    pub fn sliding_with_viscous(&self, viscous: f64, drive: f64, dir: i8, v: f64, dp: f64) -> (f64, f64) {
        let s = f64::from(dir);
        let f0 = friction::sliding(s, self.base, self.pressure, viscous, v, dp);
        let g = drive - f0;
        // m + s C_FA sign(g): the + case when s and g have the same sign.
        let a = if g == 0.0 { 0.0 } else { g * self.inv_mass[((s > 0.0) != (g > 0.0)) as usize] };
        (a, f0 + s * self.acceleration * a.abs())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Eq 16 solved as the module docs do it, with divisions: the oracle for
    /// [`SlidingFriction::sliding`].
    fn sliding(
        c: &FrictionCoefficients,
        reversed: bool,
        mass: f64,
        drive: f64,
        dir: i8,
        v: f64,
        dp: f64,
    ) -> (f64, f64) {
        let s = f64::from(dir);
        let viscous = if reversed { c.viscous_reversed } else { c.viscous } + c.brake_viscous;
        let f0 = s * (c.coulomb + c.brake_coulomb + c.pressure * dp.abs()) + viscous * v;
        let g = drive - f0;
        let a = if g == 0.0 { 0.0 } else { g / (mass + s * c.acceleration * g.signum()) };
        (a, f0 + s * c.acceleration * a.abs())
    }

    fn coeffs(c_fa: f64) -> FrictionCoefficients {
        FrictionCoefficients {
            coulomb: 22.0,
            viscous: 75.0,
            viscous_reversed: 375.0,
            acceleration: c_fa,
            pressure: 30e-5,
            static_friction: 22.0,
            brake_coulomb: 250.0,
            brake_static: 300.0,
            brake_viscous: 10.0,
            viscous_decay_rate: 0.0,
        }
    }

    #[test]
    fn closed_form_satisfies_implicit_equation() {
        for &c_fa in &[0.0, 10.0, 36.0] {
            let c = SlidingFriction::new(&coeffs(c_fa), 37.0);
            for &dir in &[1i8, -1] {
                for &drive in &[-2000.0, -300.0, 0.0, 150.0, 900.0, 3000.0] {
                    for &v in &[0.0, 0.05 * f64::from(dir), 0.6 * f64::from(dir)] {
                        let dp = 1.2e5;
                        let (a, fr) = c.sliding(false, drive, dir, v, dp);
                        // m a = drive - F_f with F_f = s(F0 + C_FV|v| + C_FA|a| + C_FP|dp|).
                        let s = f64::from(dir);
                        let ff = s * (22.0 + 250.0 + (75.0 + 10.0) * v.abs() + c_fa * a.abs() + 30e-5 * dp);
                        assert!((fr - ff).abs() < 1e-9, "{fr} {ff}");
                        assert!((37.0 * a - (drive - ff)).abs() < 1e-9);
                    }
                }
            }
        }
    }

    #[test]
    fn precomputed_sliding_matches() {
        for &c_fa in &[0.0, 10.0, 36.0] {
            let c = coeffs(c_fa);
            let fast = SlidingFriction::new(&c, 37.0);
            for reversed in [false, true] {
                for &dir in &[1i8, -1] {
                    for &drive in &[-2000.0, -300.0, 0.0, 150.0, 272.5, 900.0, 3000.0] {
                        for &v in &[0.0, 0.05, -0.05, 0.6] {
                            for dp in [-1.2e5, 0.0, 3e5] {
                                let (a, fr) = sliding(&c, reversed, 37.0, drive, dir, v, dp);
                                let (a2, fr2) = fast.sliding(reversed, drive, dir, v, dp);
                                assert!((a - a2).abs() <= 1e-12 * a.abs().max(1.0), "{a} {a2}");
                                assert!((fr - fr2).abs() <= 1e-12 * fr.abs().max(1.0), "{fr} {fr2}");
                            }
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn reversal_latches() {
        let mut s = FrictionState::default();
        let c = SlidingFriction::new(&coeffs(0.0), 37.0);
        // The viscous coefficient in effect, from the force at v = 1 with no other friction.
        let viscous = |s: &FrictionState| {
            let (_, fr0) = c.sliding(s.reversed, 0.0, 1, 0.0, 0.0);
            let (_, fr1) = c.sliding(s.reversed, 0.0, 1, 1.0, 0.0);
            fr1 - fr0
        };
        s.start_motion(1, 0.0);
        assert!(!s.reversed);
        s.start_motion(1, 0.0);
        assert!(!s.reversed);
        assert_eq!(viscous(&s), 85.0);
        s.start_motion(-1, 0.5);
        assert!(s.reversed);
        s.start_motion(1, 0.0);
        assert!(s.reversed);
        assert_eq!(viscous(&s), 385.0);
    }

    #[test]
    fn viscous_relaxes_after_each_reversal() {
        let latched = SlidingFriction::new(&coeffs(0.0), 37.0);
        assert!(!latched.decays());
        let c = SlidingFriction::new(&FrictionCoefficients { viscous_decay_rate: 5.0, ..coeffs(0.0) }, 37.0);
        assert!(c.decays());
        assert_eq!(c.relaxed_viscous(false, 1.0), 85.0);
        assert_eq!(c.relaxed_viscous(true, 0.0), 385.0);
        // One time constant (0.2 s) after the reversal: 1/e of the excess is left.
        let mid = c.relaxed_viscous(true, 0.2);
        assert!((mid - (85.0 + 300.0 / std::f64::consts::E)).abs() < 1e-9, "{mid}");
        assert!((c.relaxed_viscous(true, 10.0) - 85.0).abs() < 1e-9);
        // The given coefficient is the one used.
        let (_, f_mid) = c.sliding_with_viscous(mid, 0.0, 1, 1.0, 0.0);
        let (_, f_rest) = c.sliding_with_viscous(mid, 0.0, 1, 0.0, 0.0);
        assert!((f_mid - f_rest - mid).abs() < 1e-9);
        // Every reversal re-arms the high value.
        let mut s = FrictionState::default();
        s.start_motion(1, 0.1);
        s.start_motion(-1, 0.7);
        assert_eq!((s.reversed, s.reversal_time), (true, 0.7));
        s.start_motion(-1, 0.9);
        assert_eq!(s.reversal_time, 0.7);
        s.start_motion(1, 1.3);
        assert_eq!(s.reversal_time, 1.3);
    }

    #[test]
    fn breakaway_never_below_kinetic() {
        let mut c = coeffs(0.0);
        c.static_friction = 0.0;
        c.brake_static = 0.0;
        for dp in [0.0, 1e5, -3e5] {
            assert!(c.breakaway(dp) >= c.coulomb + c.brake_coulomb + c.pressure * dp.abs());
        }
        assert_eq!(coeffs(0.0).breakaway(0.0), 322.0);
    }
}
