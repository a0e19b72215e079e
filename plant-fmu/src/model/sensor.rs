//! Transducer quantisation with the resolutions of Table 3.1.
//!
//! The readings are the true values rounded to the nearest multiple of the
//! resolution (round half away from zero, deterministic). Pressures are quantised
//! as absolute values; the table's transducers read gauge pressure, which only
//! shifts the quantisation grid by a fraction of a step. No range saturation is
//! applied (the table's ranges cover every state this plant reaches with its
//! default parameters except pressures above 6 bar gauge).

/// Position resolution, m (LVDT, Table 3.1).
pub const POSITION_RESOLUTION: f64 = 80e-6;
/// Velocity resolution, m/s (DC tachometer, Table 3.1).
pub const VELOCITY_RESOLUTION: f64 = 0.5e-3;
/// Pressure resolution, Pa (1.5e-3 bar, Table 3.1).
pub const PRESSURE_RESOLUTION: f64 = 1.5e-3 * 1.0e5;

/// `value` rounded to the nearest multiple of `resolution`.
pub fn quantise(value: f64, resolution: f64) -> f64 {
    (value / resolution).round() * resolution
}

/// Quantised readings of position, velocity and the two chamber pressures.
pub fn readings(x: f64, v: f64, p1: f64, p2: f64) -> [f64; 4] {
    [
        quantise(x, POSITION_RESOLUTION),
        quantise(v, VELOCITY_RESOLUTION),
        quantise(p1, PRESSURE_RESOLUTION),
        quantise(p2, PRESSURE_RESOLUTION),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounds_to_grid() {
        assert_eq!(quantise(0.0, POSITION_RESOLUTION), 0.0);
        let q = quantise(0.123456, POSITION_RESOLUTION);
        assert!((q - 0.123440).abs() < 1e-12);
        assert!((q - 0.123456).abs() <= POSITION_RESOLUTION / 2.0);
        let v = quantise(-0.01234, VELOCITY_RESOLUTION);
        assert!((v + 0.0125).abs() < 1e-12);
        let [_, _, p1, _] = readings(0.0, 0.0, 6.5e5 + 80.0, 0.0);
        assert!((p1 - (6.5e5 + 80.0)).abs() <= PRESSURE_RESOLUTION / 2.0);
        let steps = p1 / PRESSURE_RESOLUTION;
        assert!((steps - steps.round()).abs() < 1e-9);
    }
}
