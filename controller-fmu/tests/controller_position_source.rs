//! Position from the integrated tachometer (section 3.4.3, 5.2).

use controller_fmu::controller::{Controller, ControllerInputs, ControllerParams, PositionSource};

fn integrated() -> ControllerParams {
    ControllerParams { position_source: PositionSource::IntegratedVelocity, ..ControllerParams::default() }
}

#[test]
fn start_latched_at_first_sample_then_velocity_integrated() {
    // constant acceleration 2 m/s^2 from 30 mm (the motion section 4.3.1 assumes): the
    // trapezoidal rule is exact, through the 200 Hz mode-1 intervals and the 1 kHz ones
    // after the switch
    let a = 2.0;
    let x_true = |t: f64| 0.03 + 0.5 * a * t * t;
    let mut c = Controller::new(integrated(), 0.0).unwrap();
    let mut modes = Vec::new();
    for n in 0..400 {
        let t = n as f64 * 1e-3;
        // the position input is only right at the first sample; afterwards it is garbage
        let x_in = if n == 0 { x_true(0.0) } else { 0.5 };
        let u = ControllerInputs { target_x: 0.2, x: x_in, v: a * t, p1: 5e5, p2: 5e5 };
        let r = c.step(t, 1e-3, &u).unwrap();
        if r.samples == 1 {
            let x = c.position().unwrap();
            assert!((x - x_true(t)).abs() < 1e-12, "t = {t}: {x} vs {}", x_true(t));
        }
        modes.push(c.outputs().mode);
    }
    // both sample rates were exercised
    assert!(modes.contains(&1) && modes.contains(&2));
    // the mode-1 error output is computed from the estimate, not the garbage input
    let mut c = Controller::new(integrated(), 0.0).unwrap();
    c.step(0.0, 5e-3, &ControllerInputs { target_x: 0.2, x: 0.03, v: 0.0, p1: 5e5, p2: 5e5 }).unwrap();
    c.step(0.005, 5e-3, &ControllerInputs { target_x: 0.2, x: 0.9, v: 0.2, p1: 5e5, p2: 5e5 }).unwrap();
    // x = 0.03 + (0 + 0.2) / 2 * 5 ms = 0.0305
    assert!((c.position().unwrap() - 0.0305).abs() < 1e-15);
    assert!((c.outputs().error - (0.2 - 0.0305)).abs() < 1e-15);
}

#[test]
fn tracks_a_sinusoidal_trajectory() {
    // x = 0.15 + 0.05 sin(2 pi t), v its derivative, 2 s at 1 ms steps
    let w = 2.0 * std::f64::consts::PI;
    let mut c = Controller::new(integrated(), 0.0).unwrap();
    let mut worst: f64 = 0.0;
    for n in 0..2000 {
        let t = n as f64 * 1e-3;
        let u = ControllerInputs {
            target_x: 0.15,
            x: if n == 0 { 0.15 } else { -1.0 },
            v: 0.05 * w * (w * t).cos(),
            p1: 5e5,
            p2: 5e5,
        };
        if c.step(t, 1e-3, &u).unwrap().samples == 1 {
            worst = worst.max((c.position().unwrap() - (0.15 + 0.05 * (w * t).sin())).abs());
        }
    }
    // trapezoid error ~ T dt^2 A w^3 / 12: ~1e-6 m at 5 ms, ~1e-7 m at 1 ms
    assert!(worst < 2e-6, "worst {worst}");
    assert!(worst > 0.0);
}

#[test]
fn measured_source_uses_the_input() {
    let mut c = Controller::new(ControllerParams::default(), 0.0).unwrap();
    c.step(0.0, 1e-3, &ControllerInputs { target_x: 0.2, x: 0.03, v: 1.0, p1: 5e5, p2: 5e5 }).unwrap();
    c.step(0.005, 1e-3, &ControllerInputs { target_x: 0.2, x: 0.04, v: 1.0, p1: 5e5, p2: 5e5 }).unwrap();
    assert_eq!(c.position(), Some(0.04));
}
