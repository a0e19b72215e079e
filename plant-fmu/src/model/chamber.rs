//! Cylinder chamber gas dynamics (section 3.3.1, eqs 1-7, with the polytropic
//! exponent n of section 3.5.1 in place of gamma and a constant gas temperature).
//!
//! Geometry (DESIGN.md section 3): x = 0 at the bump stop where chamber 1 is
//! smallest, so V1 = V1,dead + A x and V2 = V2,dead + A (L - x).
//!
//! Rearranging eq 6/7 for the pressure rate gives
//! dp/dt = (n / V) (mdot R T - p dV/dt), mdot = net mass flow into the chamber.
//! With n = 1 this is exactly d(pV)/dt = R T mdot, i.e. the gas mass p V / (R T)
//! changes only by the valve flow (the mass-balance test relies on that).

/// Chamber volumes [V1, V2] (m^3) at piston position `x`.
pub fn volumes(x: f64, area: f64, stroke: f64, dead1: f64, dead2: f64) -> [f64; 2] {
    // A trial integration stage may look slightly past an end stop; never let a volume
    // drop below a small fraction of its dead volume (a positive volume keeps the
    // pressure equation finite).
    let v1 = (dead1 + area * x).max(1e-3 * dead1);
    let v2 = (dead2 + area * (stroke - x)).max(1e-3 * dead2);
    [v1, v2]
}

/// Volume rates [dV1/dt, dV2/dt] (m^3/s) for piston velocity `v`.
pub fn volume_rates(v: f64, area: f64) -> [f64; 2] {
    [area * v, -area * v]
}

/// Polytropic pressure rate dp/dt (Pa/s) of one chamber.
///
/// `p` is clamped at zero: the true solution never reaches zero (the expansion term is
/// proportional to p and the valve always refills towards p_e or p_s), so the clamp only
/// guards trial stages of the integrator.
pub fn pressure_rate(n: f64, r_gas: f64, temp: f64, volume: f64, p: f64, mdot: f64, dv_dt: f64) -> f64 {
    let p = p.max(0.0);
    n / volume * (mdot * r_gas * temp - p * dv_dt)
}

/// Gas mass in a chamber, p V / (R T) (eq 5).
pub fn gas_mass(p: f64, volume: f64, r_gas: f64, temp: f64) -> f64 {
    p * volume / (r_gas * temp)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn volumes_add_up() {
        let [v1, v2] = volumes(0.1, 2.9e-3, 0.3, 1e-5, 2e-5);
        assert!((v1 + v2 - (3e-5 + 2.9e-3 * 0.3)).abs() < 1e-15);
        assert!(v1 < v2);
    }

    #[test]
    fn isothermal_rate_is_mass_balance() {
        // n = 1: d(pV)/dt = p dV/dt + V dp/dt = R T mdot.
        let (p, v, dv, mdot) = (5e5, 2e-4, 1e-3, 2e-3);
        let dp = pressure_rate(1.0, 287.0, 293.0, v, p, mdot, dv);
        assert!(((p * dv + v * dp) - 287.0 * 293.0 * mdot).abs() < 1e-6);
    }

    #[test]
    fn compression_raises_pressure() {
        assert!(pressure_rate(1.27, 287.0, 293.0, 1e-4, 5e5, 0.0, -1e-3) > 0.0);
        assert!(pressure_rate(1.27, 287.0, 293.0, 1e-4, 5e5, 0.0, 1e-3) < 0.0);
    }
}
