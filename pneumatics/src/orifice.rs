//! Sanville's orifice flow (eqs 10-11) with a laminar band next to equal pressures.
//!
//! Its ellipse has an infinite slope at r = 1; as ISO 6358 does, the last `laminar_band`
//! of the ratio (r in [1 - band, 1]) is replaced by the straight line from f(1 - band) to
//! 0, which is continuous at the band edge, monotone, and makes mdot linear in the
//! pressure difference near equalisation.

/// Ratio of specific heats of air used in the orifice flow constant K of eq 10.
/// Orifice flow is a fast, nearly isentropic expansion, so it uses gamma = 1.4 even
/// though the chambers use the polytropic n of section 3.5.1.
pub const GAMMA_AIR: f64 = 1.4;

/// Sanville flow constant K_gamma of eq 10, sqrt(kg K / J).
pub fn flow_constant(gas_constant: f64) -> f64 {
    let g = GAMMA_AIR;
    (g / gas_constant * (2.0 / (g + 1.0)).powf((g + 1.0) / (g - 1.0))).sqrt()
}

/// One orifice (a valve's supply or exhaust path) of effective area A: Sanville's flow
/// (eqs 10-11) from the upstream pressure p_up to the downstream p_down,
///
/// ```text
/// mdot = K A p_up f(r) / sqrt(T),     r = p_down / p_up,
/// f(r) = 1                                   r <= b         (choked)
///      = sqrt(1 - ((r - b) / (1 - b))^2)     b < r < r_lam  (the Sanville ellipse)
///      = f(r_lam) (1 - r) / band             r_lam <= r     (the laminar line)
/// ```
///
/// with r_lam = 1 - band. The parameter-only factors are computed once, here.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Orifice {
    b: f64,
    /// 1 / (1 - b), so the flow's dependency chain has no division.
    inv_one_minus_b: f64,
    r_lam: f64,
    /// f(r_lam) / band: the laminar line is f = slope (1 - r).
    laminar_slope: f64,
    /// K A / sqrt(T), kg / (s Pa).
    gain: f64,
}

impl Orifice {
    /// Orifice of effective `area` with the critical pressure ratio `b` and the laminar
    /// band `band` of its flow, for a gas of constant `gas_constant` at `temperature`.
    pub fn new(area: f64, b: f64, band: f64, gas_constant: f64, temperature: f64) -> Self {
        let r_lam = 1.0 - band;
        let s = (r_lam - b) / (1.0 - b);
        let gain = if area > 0.0 { flow_constant(gas_constant) / temperature.sqrt() * area } else { 0.0 };
        Orifice {
            b,
            inv_one_minus_b: 1.0 / (1.0 - b),
            r_lam,
            laminar_slope: (1.0 - s * s).max(0.0).sqrt() / band,
            gain,
        }
    }

    /// Mass flow (kg/s) from the port at `p_port` into the chamber at `p_chamber`,
    /// negative when the chamber discharges: the flow runs from the higher to the lower
    /// pressure whatever the valve position, so a chamber above supply pressure blows
    /// back into the supply.
    ///
    /// f(r) p_up is evaluated without dividing by p_up (a division or square root on the
    /// flow's dependency chain costs ~15 cycles, and the flow is evaluated several times
    /// per integration step): p_up when choked, sqrt(p_up^2 - ((p_down - b p_up) / (1 - b))^2)
    /// on the ellipse, slope (p_up - p_down) on the laminar line.
    #[inline]
    pub fn mass_flow_into_chamber(&self, p_port: f64, p_chamber: f64) -> f64 {
        let p_port = p_port.max(0.0);
        let p_chamber = p_chamber.max(0.0);
        let (up, down, sign) = if p_port >= p_chamber { (p_port, p_chamber, 1.0) } else { (p_chamber, p_port, -1.0) };
        if up <= 0.0 || self.gain <= 0.0 {
            return 0.0;
        }
        let f_times_up = if down <= self.b * up {
            up
        } else if down < self.r_lam * up {
            let q = (down - self.b * up) * self.inv_one_minus_b;
            (up * up - q * q).max(0.0).sqrt()
        } else {
            self.laminar_slope * (up - down)
        };
        sign * self.gain * f_times_up
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The orifice characteristics and gas of the tests.
    struct Gas {
        b: f64,
        laminar_band: f64,
        gas_constant: f64,
        temperature: f64,
    }
    const GAS: Gas = Gas { b: 0.3, laminar_band: 1e-3, gas_constant: 287.0, temperature: 293.0 };

    /// Eqs 10-11 as printed (with the laminar line): the oracle for [`Orifice`].
    fn flow_function(r: f64, b: f64, laminar_band: f64) -> f64 {
        let sanville = |r: f64| (1.0 - ((r - b) / (1.0 - b)).powi(2)).max(0.0).sqrt();
        let r_lam = 1.0 - laminar_band;
        if r <= b {
            1.0
        } else if r < r_lam {
            sanville(r)
        } else {
            sanville(r_lam) * (1.0 - r) / laminar_band
        }
    }

    fn reference_mass_flow(p_port: f64, p_chamber: f64, area: f64) -> f64 {
        let (up, down, sign) = if p_port >= p_chamber { (p_port, p_chamber, 1.0) } else { (p_chamber, p_port, -1.0) };
        if up <= 0.0 {
            return 0.0;
        }
        let f = flow_function(down / up, GAS.b, GAS.laminar_band);
        sign * flow_constant(GAS.gas_constant) * area * up * f / GAS.temperature.sqrt()
    }

    fn flow(area: f64, p_port: f64, p_chamber: f64) -> f64 {
        Orifice::new(area, GAS.b, GAS.laminar_band, GAS.gas_constant, GAS.temperature)
            .mass_flow_into_chamber(p_port, p_chamber)
    }

    #[test]
    fn orifice_follows_the_printed_equations() {
        for area in [0.0, 3.1e-6, 4.6e-6] {
            for i in 0..=20_000 {
                let pc = 7e5 * i as f64 / 20_000.0;
                for port in [0.0, 1e5, 6.5e5] {
                    let (m, oracle) = (flow(area, port, pc), reference_mass_flow(port, pc, area));
                    assert!((m - oracle).abs() <= 1e-12 * oracle.abs() + 1e-18, "{area} {port} {pc}: {m} {oracle}");
                }
            }
        }
    }

    #[test]
    fn flow_shape_over_the_pressure_ratio() {
        let (a, pu) = (4.6e-6, 6e5);
        let choked = flow(a, pu, 0.0);
        assert_eq!(flow(a, pu, GAS.b * pu), choked);
        assert_eq!(flow(a, pu, pu), 0.0);
        // Monotone non-increasing on a fine grid that straddles the band.
        let mut prev = f64::INFINITY;
        for i in 0..=200_000 {
            let m = flow(a, pu, pu * i as f64 / 200_000.0);
            assert!(m <= prev * (1.0 + 1e-15) && m >= 0.0, "r = {}", i as f64 / 200_000.0);
            prev = m;
        }
    }

    #[test]
    fn flow_zero_at_equal_pressures_and_reverses() {
        let a = 3.1e-6;
        assert_eq!(flow(a, 5e5, 5e5), 0.0);
        let into = flow(a, 6e5, 4e5);
        let out = flow(a, 4e5, 6e5);
        assert!(into > 0.0 && out < 0.0);
        // Same pressures swapped: same magnitude.
        assert!((into + out).abs() < 1e-15);
    }

    #[test]
    fn flow_continuous_and_monotone_across_band_edge() {
        let a = 4.6e-6;
        let pu = 6e5;
        let edge = pu * (1.0 - GAS.laminar_band);
        let m_lo = flow(a, pu, edge - 1e-6);
        let m_hi = flow(a, pu, edge + 1e-6);
        // No jump: the change over the 2e-6 Pa straddling the edge is of the order of the
        // local slope times 2e-6 Pa (the band's mean slope is m_edge / (pu - edge)).
        let band_slope = m_lo / (pu - edge);
        assert!(m_lo > m_hi && (m_lo - m_hi) < 4.0 * band_slope * 2e-6, "{m_lo} {m_hi}");
        let mut prev = f64::INFINITY;
        for i in 0..=10_000 {
            // Chamber pressure from 0.99 pu up to pu: flow into the chamber decreases.
            let pc = pu * (0.99 + 0.01 * i as f64 / 10_000.0);
            let m = flow(a, pu, pc);
            assert!(m <= prev && m >= 0.0);
            prev = m;
        }
        // Finite slope at equalisation: mdot / dp bounded and equal on both sides.
        let s1 = flow(a, pu + 1.0, pu);
        let s2 = flow(a, pu + 2.0, pu);
        assert!((s2 / s1 - 2.0).abs() < 1e-3);
    }

    #[test]
    fn choked_flow_independent_of_downstream_pressure() {
        let a = 4.6e-6;
        let pc = 6e5;
        let m1 = flow(a, 1e5, pc); // ratio 0.167 < b
        let m2 = flow(a, 1.7e5, pc); // ratio 0.283 < b
        let m3 = flow(a, 0.0, pc);
        assert_eq!(m1, m2);
        assert_eq!(m1, m3);
        // ... and lower once the ratio exceeds b.
        assert!(flow(a, 2.5e5, pc).abs() < m1.abs());
        // Choked magnitude is K A p / sqrt(T).
        let expected = flow_constant(287.0) * a * pc / 293f64.sqrt();
        assert!((m1.abs() - expected).abs() < 1e-12);
    }
}
