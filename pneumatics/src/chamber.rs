//! Cylinder chamber gas dynamics (section 3.3.1, eqs 1-7, with the polytropic
//! exponent n of section 3.5.1 in place of gamma and a constant gas temperature).
//!
//! Geometry: x = 0 at the bump stop where chamber 1 is smallest, so
//! V1 = V1,dead + A x and V2 = V2,dead + A (L - x).
//!
//! Rearranging eq 6/7 for the pressure rate gives
//! dp/dt = (n / V) (mdot R T - p dV/dt), mdot = net mass flow into the chamber.
//! With n = 1 this is exactly d(pV)/dt = R T mdot, i.e. the gas mass p V / (R T)
//! changes only by the valve flow (the mass-balance test relies on that).

/// Chamber volumes [V1, V2] (m^3) at piston position `x`.
#[inline]
pub fn volumes(x: f64, area: f64, stroke: f64, dead1: f64, dead2: f64) -> [f64; 2] {
    // A trial integration stage may look slightly past an end stop; never let a volume
    // drop below a small fraction of its dead volume (a positive volume keeps the
    // pressure equation finite).
    let v1 = (dead1 + area * x).max(1e-3 * dead1);
    let v2 = (dead2 + area * (stroke - x)).max(1e-3 * dead2);
    [v1, v2]
}

/// Volume rates [dV1/dt, dV2/dt] (m^3/s) for piston velocity `v`.
#[inline]
pub fn volume_rates(v: f64, area: f64) -> [f64; 2] {
    [area * v, -area * v]
}

/// Polytropic pressure rates [dp1/dt, dp2/dt] (Pa/s) of both chambers (eqs 6-7):
/// dp_i/dt = (n / V_i) (mdot_i R T - p_i dV_i/dt), written as
/// (n R T mdot_i - n p_i dV_i/dt) / V_i with one division for both chambers
/// (1 / V1 = V2 / (V1 V2)): a division costs as much as the rest of the formula.
///
/// `n_rt` is n R T; `p` are the chamber pressures, clamped at zero by the caller: the true
/// solution never reaches zero (the expansion term is proportional to p and the valve
/// always refills towards p_e or p_s), so the clamp only guards trial stages of the
/// integrator.
#[inline(always)]
pub fn pressure_rates(n: f64, n_rt: f64, volume: [f64; 2], p: [f64; 2], mdot: [f64; 2], dv_dt: [f64; 2]) -> [f64; 2] {
    let inv_v1_v2 = 1.0 / (volume[0] * volume[1]);
    [
        inv_v1_v2 * volume[1] * (n_rt * mdot[0] - n * p[0] * dv_dt[0]),
        inv_v1_v2 * volume[0] * (n_rt * mdot[1] - n * p[1] * dv_dt[1]),
    ]
}

/// Gas mass in a chamber, p V / (R T) (eq 5).
#[inline]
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

    /// Eq 6/7 as printed, one chamber: the oracle for [`pressure_rates`].
    fn pressure_rate(n: f64, r_gas: f64, temp: f64, volume: f64, p: f64, mdot: f64, dv_dt: f64) -> f64 {
        n / volume * (mdot * r_gas * temp - p * dv_dt)
    }

    fn rates(n: f64, volume: [f64; 2], p: [f64; 2], mdot: [f64; 2], dv_dt: [f64; 2]) -> [f64; 2] {
        pressure_rates(n, n * 287.0 * 293.0, volume, p, mdot, dv_dt)
    }

    #[test]
    fn both_chambers_follow_the_equation() {
        let (volume, p, mdot, dv_dt) = ([2e-4, 7e-4], [5e5, 2e5], [2e-3, -1e-3], [1e-3, -1e-3]);
        let fast = rates(1.27, volume, p, mdot, dv_dt);
        for i in 0..2 {
            let oracle = pressure_rate(1.27, 287.0, 293.0, volume[i], p[i], mdot[i], dv_dt[i]);
            assert!((fast[i] - oracle).abs() <= 1e-12 * oracle.abs(), "chamber {}: {} {oracle}", i + 1, fast[i]);
        }
    }

    #[test]
    fn isothermal_rate_is_mass_balance() {
        // n = 1: d(pV)/dt = p dV/dt + V dp/dt = R T mdot.
        let (p, v, dv, mdot) = (5e5, 2e-4, 1e-3, 2e-3);
        let dp = rates(1.0, [v, 3e-4], [p, p], [mdot, 0.0], [dv, -dv])[0];
        assert!(((p * dv + v * dp) - 287.0 * 293.0 * mdot).abs() < 1e-6);
    }

    #[test]
    fn compression_raises_pressure() {
        let [compressed, expanded] = rates(1.27, [1e-4, 1e-4], [5e5, 5e5], [0.0, 0.0], [-1e-3, 1e-3]);
        assert!(compressed > 0.0 && expanded < 0.0);
    }
}
