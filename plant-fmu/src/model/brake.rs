//! The friction brake of section 5.7: rubber blocks clamped on the piston rod (figure 5.1).
//!
//! One brake, whatever its clamp force: every force of the brake is its sliding force F_C
//! (the clamp force times the rubber's sliding coefficient, the "brake force" of section
//! 5.7) times a material constant, so EXP22, EXP23 and EXP24 differ only in F_C.
//! [`BrakeMaterial`] holds the constants the three cases share; docs/brake.md sets out
//! where each comes from and what each does to the thesis's cases.
//!
//! * **Static friction and its growth at rest** (dwell-time stiction, Rabinowicz 1951, Kato
//!   et al. 1972, in the form of Armstrong-Helouvry's seven-parameter model, 1991): the
//!   contact breaks away at
//!   F_ba(t_rest) = F_held + (F_s - F_held) (1 - exp(-t_rest / tau_d)),
//!   F_s = `static_ratio` F_C after a long rest, F_held the force the contact carried when
//!   it last came to rest (F_C, or the Stribeck peak of the slip before), tau_d the dwell
//!   time constant. tau_d = 0: the full F_s at once.
//! * **Stribeck weakening** (Stribeck 1902; the Gaussian form of Armstrong-Helouvry et al.
//!   1994): while slipping, F = F_C + (F_peak - F_C) exp(-(v / v_S)^2) + C_V v, F_peak the
//!   break-away force of this slip, v_S the Stribeck velocity. v_S = 0: straight to F_C.
//! * **Velocity strengthening**: C_V = F_C / v_V, v_V the sliding speed at which the
//!   viscous part adds another F_C (0: none); with a strengthening velocity v_L > 0 the part
//!   grows with the logarithm of the speed above v_L, F_C (v_L / v_V) ln(1 + v / v_L) (the
//!   log-velocity rise of rubber friction, Grosch 1963; the direct effect a ln v of
//!   rate-and-state friction, Dieterich 1979, Ruina 1983), linear below it.
//! * **Pre-sliding compliance** (Dahl 1968; the elasto-plastic limit of the LuGre model,
//!   Canudas de Wit et al. 1995, Dupont et al. 2002): while the contact holds, the blocks
//!   are a spring and a damper between the rod and the anchor point where they last
//!   stuck, F = k (x - x_anchor) + c v, with k = F_C / z_C (z_C the deflection at F_C) and c
//!   = k tau_b (tau_b the relaxation time of the rubber). The contact slips once |k (x -
//!   x_anchor)| reaches F_ba, and holds again, with its anchor where the force it carried
//!   is continuous, when the rod stops. The deflection is x - x_anchor, so no state is
//!   added to the integrator: the transitions are state events, as the rigid brake's are.
//!   z_C = 0: a rigid brake (Karnopp's stick state of the whole piston).
//!
//! Plain data, no FMI: the plant reads it through [`Brake`] and [`Contact`].

use serde::{Deserialize, Serialize};

/// The material constants of the brake, shared by every clamp force.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BrakeMaterial {
    /// F_s / F_C after a long rest, >= 1.
    pub static_ratio: f64,
    /// Time constant tau_d of the growth of static friction at rest, s (0: at once).
    pub dwell_time: f64,
    /// Stribeck velocity v_S, m/s (0: no Stribeck curve).
    pub stribeck_velocity: f64,
    /// v_V, m/s: C_V = F_C / v_V (0: no viscous part).
    pub viscous_velocity: f64,
    /// v_L, m/s: the viscous part turns logarithmic above it (0: linear throughout).
    pub strengthening_velocity: f64,
    /// z_C, m: deflection of the blocks at F_C, k = F_C / z_C (0: rigid).
    pub presliding_length: f64,
    /// tau_b, s: damping of the deflection, c = k tau_b.
    pub damping_time: f64,
}

/// The brake's constants at one clamp force.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Brake {
    /// Sliding force F_C, N (0: no brake).
    pub coulomb: f64,
    /// Static force after a long rest F_s = max(static_ratio F_C, F_C), N.
    pub static_force: f64,
    /// Viscous coefficient C_V of a linear viscous part, N s/m (0 if it is logarithmic).
    pub viscous: f64,
    /// F_C v_L / v_V, N, and 1 / v_L, s/m, of a logarithmic one (0, 0 if linear).
    log_strengthening: [f64; 2],
    dwell_time: f64,
    /// 1 / v_S, s/m (0: no Stribeck curve).
    inv_stribeck_velocity: f64,
    /// k, N/m (0: rigid).
    stiffness: f64,
    /// c, N s/m.
    damping: f64,
}

impl Brake {
    /// The brake of sliding force `coulomb` made of `m`; without a sliding force (0) no
    /// part of it acts, whatever `m`.
    pub fn new(coulomb: f64, m: &BrakeMaterial) -> Brake {
        let present = coulomb > 0.0;
        let per = |scale: f64, v: f64| if present && v > 0.0 { scale / v } else { 0.0 };
        let stiffness = per(coulomb, m.presliding_length);
        let c_v = per(coulomb, m.viscous_velocity);
        let saturates = c_v > 0.0 && m.strengthening_velocity > 0.0;
        Brake {
            coulomb,
            static_force: (m.static_ratio * coulomb).max(coulomb),
            viscous: if saturates { 0.0 } else { c_v },
            log_strengthening: if saturates {
                [c_v * m.strengthening_velocity, 1.0 / m.strengthening_velocity]
            } else {
                [0.0; 2]
            },
            dwell_time: if present { m.dwell_time } else { 0.0 },
            inv_stribeck_velocity: per(1.0, m.stribeck_velocity),
            stiffness,
            damping: stiffness * m.damping_time,
        }
    }

    /// Is there a brake at all (F_C > 0)?
    #[inline(always)]
    pub fn present(&self) -> bool {
        self.coulomb > 0.0
    }

    /// Do the blocks deflect before they slip (z_C > 0)?
    #[inline(always)]
    pub fn compliant(&self) -> bool {
        self.stiffness > 0.0
    }

    /// Does the sliding force fall from the break-away force along a Stribeck curve?
    #[inline(always)]
    pub fn stribeck(&self) -> bool {
        self.inv_stribeck_velocity > 0.0
    }

    /// Is the velocity strengthening logarithmic (not folded into a viscous coefficient)?
    #[inline(always)]
    pub fn log_strengthens(&self) -> bool {
        self.log_strengthening[1] > 0.0
    }

    /// What the sliding force exceeds F_C by at `speed` (m/s, >= 0) in a slip that broke
    /// away at `peak` (N), beyond the linear viscous part: the Stribeck part and a
    /// logarithmic strengthening.
    #[inline]
    pub fn sliding_excess(&self, peak: f64, speed: f64) -> f64 {
        let [gain, inv_v] = self.log_strengthening;
        let log_part = if self.log_strengthens() { gain * (speed * inv_v).ln_1p() } else { 0.0 };
        self.stribeck_excess(peak, speed) + log_part
    }

    /// Does the static force grow with the time at rest?
    #[inline(always)]
    pub fn ages(&self) -> bool {
        self.dwell_time > 0.0
    }

    /// Break-away force of a contact that came to rest carrying `held` (N) and has rested
    /// `rest` seconds since.
    #[inline]
    pub fn breakaway(&self, held: f64, rest: f64) -> f64 {
        if !self.ages() {
            return self.static_force;
        }
        self.static_force - (self.static_force - held) * (-rest.max(0.0) / self.dwell_time).exp()
    }

    /// What the sliding force exceeds F_C by at `speed` (m/s, >= 0) in a slip that broke
    /// away at `peak` (N): the Stribeck part, 0 without a Stribeck curve.
    #[inline]
    pub fn stribeck_excess(&self, peak: f64, speed: f64) -> f64 {
        if !self.stribeck() {
            return 0.0;
        }
        let r = speed * self.inv_stribeck_velocity;
        (peak - self.coulomb) * (-r * r).exp()
    }

    /// The force the sliding contact carries the moment the rod stops, N (F_held of the
    /// next rest).
    #[inline]
    pub fn force_at_stop(&self, peak: f64) -> f64 {
        self.coulomb + self.stribeck_excess(peak, 0.0)
    }

    /// Force of the deflected blocks on the rod, signed like the piston's friction (> 0
    /// resists motion toward +x): k (x - x_anchor) + c v.
    #[inline(always)]
    pub fn elastic_force(&self, deflection: f64, v: f64) -> f64 {
        self.stiffness * deflection + self.damping * v
    }

    /// The spring part of [`Brake::elastic_force`], which the break-away force bounds.
    #[inline(always)]
    pub fn spring_force(&self, deflection: f64) -> f64 {
        self.stiffness * deflection
    }

    /// The anchor that makes the blocks carry `force` (signed) with the rod at `x`.
    #[inline]
    pub fn anchor_for(&self, x: f64, force: f64) -> f64 {
        if self.compliant() {
            x - force / self.stiffness
        } else {
            x
        }
    }
}

/// The state of the contact between blocks and rod, as the sliding equations read it.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub enum Contact {
    /// The blocks hold the rod (deflected by x - `anchor` if compliant).
    Holding { anchor: f64 },
    /// The rod slides through the blocks; `peak` (N) is the force at which it broke away.
    Slipping { peak: f64 },
}

/// Bitwise equality: the contact is part of the key of the integrator's derivative cache.
impl PartialEq for Contact {
    #[inline]
    fn eq(&self, other: &Self) -> bool {
        match (*self, *other) {
            (Contact::Holding { anchor: a }, Contact::Holding { anchor: b }) => a.to_bits() == b.to_bits(),
            (Contact::Slipping { peak: a }, Contact::Slipping { peak: b }) => a.to_bits() == b.to_bits(),
            _ => false,
        }
    }
}

/// When the blocks last came to hold the rod, s, and the force they carried then, N: the
/// static force grows from it with the time at rest (only the break-away test reads it).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Rest {
    pub since: f64,
    pub held: f64,
}

impl Rest {
    /// Blocks that have held the rod long, from `since` on: the full static force (the rig
    /// stood still before each test).
    pub fn long(brake: &Brake, since: f64) -> Rest {
        Rest { since, held: brake.static_force }
    }

    /// Break-away force of the holding blocks at `t`, N.
    #[inline]
    pub fn breakaway(&self, brake: &Brake, t: f64) -> f64 {
        brake.breakaway(self.held, t - self.since)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn material() -> BrakeMaterial {
        BrakeMaterial {
            static_ratio: 1.2,
            dwell_time: 0.5,
            stribeck_velocity: 0.01,
            viscous_velocity: 0.1,
            strengthening_velocity: 0.0,
            presliding_length: 0.002,
            damping_time: 0.004,
        }
    }

    #[test]
    fn every_force_scales_with_the_clamp_force() {
        let (a, b) = (Brake::new(100.0, &material()), Brake::new(300.0, &material()));
        for (x, y) in [
            (a.static_force, b.static_force),
            (a.viscous, b.viscous),
            (a.stiffness, b.stiffness),
            (a.damping, b.damping),
            (a.breakaway(100.0, 0.3), b.breakaway(300.0, 0.3)),
            (a.stribeck_excess(110.0, 0.004), b.stribeck_excess(330.0, 0.004)),
            (a.elastic_force(0.001, 0.02), b.elastic_force(0.001, 0.02)),
        ] {
            assert!((3.0 * x - y).abs() <= 1e-12 * y.abs(), "{x} {y}");
        }
        assert_eq!((b.static_force, b.viscous, b.stiffness), (360.0, 3000.0, 150_000.0));
        assert!((b.damping - 600.0).abs() < 1e-9);
        let rigid = Brake::new(300.0, &BrakeMaterial { presliding_length: 0.0, ..material() });
        assert!(!rigid.compliant() && rigid.anchor_for(0.1, 50.0) == 0.1);
        let off = Brake::new(0.0, &material());
        assert!(!off.present() && !off.compliant() && !off.stribeck() && !off.ages());
        assert_eq!((off.static_force, off.viscous, off.breakaway(0.0, 1.0)), (0.0, 0.0, 0.0));
    }

    #[test]
    fn static_friction_grows_with_the_time_at_rest() {
        let b = Brake::new(300.0, &material());
        assert_eq!(b.breakaway(300.0, 0.0), 300.0);
        // one time constant: 1 - 1/e of the way from the held force to F_s
        let one = b.breakaway(300.0, 0.5);
        assert!((one - (360.0 - 60.0 / std::f64::consts::E)).abs() < 1e-9, "{one}");
        assert!((b.breakaway(300.0, 50.0) - 360.0).abs() < 1e-9);
        assert_eq!(b.breakaway(330.0, 0.0), 330.0);
        let instant = Brake::new(300.0, &BrakeMaterial { dwell_time: 0.0, ..material() });
        assert_eq!(instant.breakaway(300.0, 0.0), 360.0);
        // a static ratio below 1 acts as 1
        assert_eq!(Brake::new(300.0, &BrakeMaterial { static_ratio: 0.5, ..material() }).static_force, 300.0);
    }

    #[test]
    fn the_stribeck_curve_falls_from_the_break_away_force_to_coulomb() {
        let b = Brake::new(300.0, &material());
        assert_eq!(b.stribeck_excess(340.0, 0.0), 40.0);
        assert_eq!(b.force_at_stop(340.0), 340.0);
        assert!((b.stribeck_excess(340.0, 0.01) - 40.0 / std::f64::consts::E).abs() < 1e-12);
        assert!(b.stribeck_excess(340.0, 0.1) < 1e-30);
        let flat = Brake::new(300.0, &BrakeMaterial { stribeck_velocity: 0.0, ..material() });
        assert_eq!((flat.stribeck_excess(340.0, 0.0), flat.force_at_stop(340.0)), (0.0, 300.0));
    }

    #[test]
    fn the_strengthening_is_linear_then_logarithmic() {
        let linear = Brake::new(300.0, &material());
        assert!(!linear.log_strengthens());
        assert_eq!(linear.sliding_excess(300.0, 0.2), linear.stribeck_excess(300.0, 0.2));
        let log =
            Brake::new(300.0, &BrakeMaterial { strengthening_velocity: 0.01, stribeck_velocity: 0.0, ..material() });
        assert!(log.log_strengthens() && log.viscous == 0.0);
        // slope F_C / v_V at low speed, F_C (v_L / v_V) ln(1 + v / v_L) above
        assert!((log.sliding_excess(300.0, 1e-6) / 1e-6 - 3000.0).abs() < 1.0);
        assert!((log.sliding_excess(300.0, 0.2) - 30.0 * 21f64.ln()).abs() < 1e-9);
        assert_eq!(log.sliding_excess(300.0, 0.0), 0.0);
    }

    #[test]
    fn the_anchor_carries_the_force_at_the_stop() {
        let b = Brake::new(300.0, &material());
        let anchor = b.anchor_for(0.12, -310.0);
        assert!((b.spring_force(0.12 - anchor) + 310.0).abs() < 1e-9);
        assert_eq!(b.elastic_force(0.0, 0.01), 6.0);
        assert_eq!(Rest { since: 1.0, held: 310.0 }.breakaway(&b, 1.0), 310.0);
        assert_eq!(Rest::long(&b, 0.0).breakaway(&b, 0.0), 360.0);
        assert_ne!(Contact::Slipping { peak: 0.0 }, Contact::Slipping { peak: -0.0 });
        assert_ne!(Contact::Slipping { peak: 1.0 }, Contact::Holding { anchor: 1.0 });
        assert_eq!(Contact::Holding { anchor: 0.25 }, Contact::Holding { anchor: 0.25 });
    }
}
