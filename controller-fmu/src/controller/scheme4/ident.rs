//! Identification of the moving mass and the sliding friction during the transport phase
//! of a move, so that the braking and correction plans of scheme 4 use the load actually
//! driven rather than the nominal one.
//!
//! While the piston slides in the direction of the move, eq 12/16 give
//! `m a = A dp - C_FP |dp| - F - C v`, i.e. with regressors `phi = (A dp - C_FP |dp|, -1, -v)`
//! the acceleration is `a = phi . theta` with `theta = (1/m, F/m, C/m)`. The acceleration
//! is the central difference of the velocity reading over [`WINDOW`] samples (the reading
//! is quantised to 0.5 mm/s, Table 3.1, so one sample would be far too noisy), paired with
//! the mean pressure difference and velocity over the same window. Least squares over all
//! the pairs of the move: the 3x3 normal equations `(sum phi phi^T) theta = sum phi a`,
//! in nalgebra's fixed-size types (on the stack, no allocation).

use model_description::range::FmtValue;
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use super::model::ModelParams;
use super::tuning::{IDENTIFICATION_PAIRS, IDENTIFIED_COULOMB, IDENTIFIED_MASS};

/// Samples spanned by one acceleration estimate.
pub const WINDOW: usize = 10;

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LoadIdentifier {
    /// Recent (velocity, driving term, velocity) history: ring of WINDOW + 1 samples.
    v: [f64; WINDOW + 1],
    drive: [f64; WINDOW + 1],
    head: usize,
    filled: usize,
    /// Normal equations: sum of phi phi^T, sum of phi a.
    ata: Matrix3<f64>,
    atb: Vector3<f64>,
    pairs: u32,
}

impl Default for LoadIdentifier {
    fn default() -> Self {
        LoadIdentifier {
            v: [0.0; WINDOW + 1],
            drive: [0.0; WINDOW + 1],
            head: 0,
            filled: 0,
            ata: Matrix3::zeros(),
            atb: Vector3::zeros(),
            pairs: 0,
        }
    }
}

impl LoadIdentifier {
    /// Checks an identifier restored from an FMU state: its ring indices inside the ring
    /// and every number finite.
    pub fn check_restored(&self) -> Result<(), String> {
        if self.head > WINDOW {
            return Err(format!(
                "its load identifier's ring head {} is outside the allowed range [0, {WINDOW}]",
                self.head
            ));
        }
        if self.filled > WINDOW + 1 {
            return Err(format!(
                "its load identifier's ring holds {} samples, outside the allowed range [0, {}]",
                self.filled,
                WINDOW + 1
            ));
        }
        let numbers = self.v.iter().chain(&self.drive).chain(self.ata.iter()).chain(self.atb.iter());
        if let Some(x) = numbers.into_iter().find(|x| !x.is_finite()) {
            return Err(format!("its load identifier holds {x}, not a finite number"));
        }
        Ok(())
    }
}

/// An estimate of the load.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoadEstimate {
    pub mass: f64,
    /// Velocity-independent sliding friction (Coulomb part), N.
    pub coulomb: f64,
    /// Velocity friction, N s/m.
    pub viscous: f64,
}

impl LoadIdentifier {
    /// One transport sample: velocity reading `v`, chamber pressures `p1, p2`, in a move of
    /// direction `dir`. Returns the model parameters refined by the estimate once it is in
    /// and plausible (mass within [`IDENTIFIED_MASS`] of the nominal one, Coulomb friction
    /// within [`IDENTIFIED_COULOMB`], static friction moved with it), else `None`.
    pub fn sample(
        &mut self,
        nominal: &ModelParams,
        dir: f64,
        v: f64,
        p1: f64,
        p2: f64,
        period: f64,
    ) -> Option<ModelParams> {
        let dp = p1 - p2;
        let drive = dir * (nominal.area * dp) - nominal.pressure_friction * dp.abs();
        let sliding = v * dir > 0.02;
        if !sliding {
            self.break_sequence();
            return None;
        }
        self.add(v * dir, drive, period);
        let e = self.estimate(IDENTIFICATION_PAIRS)?;
        let mass_ok = e.mass > IDENTIFIED_MASS.0 * nominal.mass && e.mass < IDENTIFIED_MASS.1 * nominal.mass;
        (mass_ok && e.coulomb >= IDENTIFIED_COULOMB.0 && e.coulomb < IDENTIFIED_COULOMB.1).then_some(ModelParams {
            mass: e.mass,
            static_friction: nominal.static_friction - nominal.coulomb + e.coulomb,
            coulomb: e.coulomb,
            ..*nominal
        })
    }

    /// Checks the mass and Coulomb friction of a restored model `p` against what
    /// [`LoadIdentifier::sample`] accepts: the nominal value, or an estimate within
    /// [`IDENTIFIED_MASS`] and [`IDENTIFIED_COULOMB`].
    pub fn check_identified(p: &ModelParams, nominal: &ModelParams) -> Result<(), String> {
        let names = &ModelParams::NAMES;
        let (lo, hi) = (IDENTIFIED_MASS.0 * nominal.mass, IDENTIFIED_MASS.1 * nominal.mass);
        if p.mass != nominal.mass && !(p.mass > lo && p.mass < hi) {
            return Err(format!(
                "its model's identified {} = {} kg is outside the allowed range ({}, {}) kg ({} to {} times the parameter)",
                names.mass,
                FmtValue(p.mass),
                FmtValue(lo),
                FmtValue(hi),
                IDENTIFIED_MASS.0,
                IDENTIFIED_MASS.1
            ));
        }
        let (lo, hi) = IDENTIFIED_COULOMB;
        if p.coulomb != nominal.coulomb && !(p.coulomb >= lo && p.coulomb < hi) {
            return Err(format!(
                "its model's identified {} = {} N is outside the allowed range [{lo}, {}) N",
                names.coulomb,
                FmtValue(p.coulomb),
                FmtValue(hi)
            ));
        }
        Ok(())
    }

    /// Forget everything (a new move).
    pub fn reset(&mut self) {
        *self = LoadIdentifier::default();
    }

    /// Forget the velocity history only (a sample that must not be paired with the next).
    pub fn break_sequence(&mut self) {
        self.filled = 0;
    }

    /// One sample of a sliding piston: velocity reading `v` (m/s, in the direction of the
    /// move made positive by `dir`), driving term `A dp - C_FP |dp|` in the direction of
    /// the move (N), sample period `h`.
    pub fn add(&mut self, v: f64, drive: f64, h: f64) {
        self.head = (self.head + 1) % (WINDOW + 1);
        self.v[self.head] = v;
        self.drive[self.head] = drive;
        self.filled = (self.filled + 1).min(WINDOW + 1);
        if self.filled <= WINDOW {
            return;
        }
        let oldest = (self.head + 1) % (WINDOW + 1);
        let a = (self.v[self.head] - self.v[oldest]) / (WINDOW as f64 * h);
        let (mut d, mut vm) = (0.0, 0.0);
        for i in 0..=WINDOW {
            // trapezoid over the window: half weight at both ends
            let w = if i == self.head || i == oldest { 0.5 } else { 1.0 };
            d += w * self.drive[i];
            vm += w * self.v[i];
        }
        d /= WINDOW as f64;
        vm /= WINDOW as f64;
        let phi = Vector3::new(d, -1.0, -vm);
        self.ata += phi * phi.transpose();
        self.atb += phi * a;
        // saturating: a restored count cannot overflow it
        self.pairs = self.pairs.saturating_add(1);
    }

    /// The least-squares estimate once at least `min_pairs` pairs are in and the
    /// equations are well conditioned; `None` otherwise.
    pub fn estimate(&self, min_pairs: u32) -> Option<LoadEstimate> {
        if self.pairs < min_pairs {
            return None;
        }
        let theta = solve3(&self.ata, &self.atb)?;
        // NaN-safe: a non-positive or NaN 1/m is no estimate
        if theta[0].partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) || !theta.iter().all(|x| x.is_finite()) {
            return None;
        }
        let mass = 1.0 / theta[0];
        Some(LoadEstimate { mass, coulomb: theta[1] * mass, viscous: theta[2] * mass })
    }
}

/// Solves the 3x3 system by Cramer's rule (four closed-form determinants: no pivoting,
/// no branches, fewer operations than a factorization of a 3x3); `None` if it is (nearly)
/// singular, its determinant below 1e-12 of the product of its diagonal's magnitudes.
fn solve3(a: &Matrix3<f64>, b: &Vector3<f64>) -> Option<Vector3<f64>> {
    let d = a.determinant();
    let scale = a.diagonal().abs().product();
    if d.abs().partial_cmp(&(1e-12 * scale)) != Some(std::cmp::Ordering::Greater) {
        return None;
    }
    Some(Vector3::from_fn(|k, _| {
        let mut m = *a;
        m.set_column(k, b);
        m.determinant() / d
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_mass_and_friction_of_a_simulated_load() {
        // m a = drive - F - C v with a varying drive
        let (m, f, c, h) = (37.0, 122.0, 75.0, 1e-3);
        let mut id = LoadIdentifier::default();
        let mut v: f64 = 0.0;
        for k in 0..400 {
            let t = k as f64 * h;
            let drive = 900.0 + 500.0 * (20.0 * t).sin();
            id.add((v / 0.5e-3).round() * 0.5e-3, drive, h);
            v += h * (drive - f - c * v) / m;
        }
        let e = id.estimate(50).unwrap();
        assert!((e.mass - m).abs() < 0.05 * m, "{e:?}");
        assert!((e.coulomb - f).abs() < 15.0, "{e:?}");
    }

    #[test]
    fn a_restored_identifier_outside_its_ring_or_not_finite_is_refused() {
        let mut id = LoadIdentifier::default();
        for k in 0..30 {
            id.add(0.01 * k as f64, 900.0, 1e-3);
        }
        id.check_restored().expect("an identifier add made");
        type Edit = fn(&mut LoadIdentifier);
        let edits: [(Edit, &str); 4] = [
            (|i| i.head = WINDOW + 1, "ring head 11 is outside the allowed range [0, 10]"),
            (|i| i.filled = usize::MAX, "outside the allowed range [0, 11]"),
            (|i| i.ata[(2, 1)] = f64::INFINITY, "holds inf, not a finite number"),
            (|i| i.v[3] = f64::NAN, "holds NaN"),
        ];
        for (edit, needle) in edits {
            let mut c = id;
            edit(&mut c);
            let e = c.check_restored().unwrap_err();
            assert!(e.contains(needle), "{needle:?} not in {e}");
        }
        // the pair count saturates instead of overflowing
        let mut c = id;
        c.pairs = u32::MAX;
        c.add(1.0, 900.0, 1e-3);
        assert_eq!(c.pairs, u32::MAX);
    }
}
