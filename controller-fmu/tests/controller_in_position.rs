//! inPosition timing (section 4.2 j) and hold_on_arrival.

use controller_fmu::controller::{Controller, ControllerInputs, ControllerParams, Mode};

fn u(target_x: f64, x: f64, v: f64) -> ControllerInputs {
    ControllerInputs { target_x, x, v, p1: 4.0e5, p2: 4.0e5 }
}

#[test]
fn in_position_after_hold_time_and_dropped_at_once() {
    let mut c = Controller::new(ControllerParams::default(), 0.0).unwrap();
    let mut flags = Vec::new();
    for n in 0..460 {
        let t = n as f64 * 1e-3;
        let inp = match n {
            150 => u(0.1, 0.1, 0.006),    // a velocity reading above 5 mm/s, the piston still
            200 => u(0.1, 0.1011, 0.0),   // position band (1 mm) violated
            350.. => u(0.1005, 0.1, 0.0), // setpoint change by 0.5 mm (> 1 um)
            _ => u(0.1, 0.1, 0.0),
        };
        c.step(t, 1e-3, &inp).unwrap();
        flags.push(c.outputs().in_position);
        // inside the band from the start: mode 2 straight away, exact equilibrium: c = 0
        assert_eq!(c.outputs().mode, 2);
    }
    // the band holds from the sample at 0: true from the sample at 0.100 s
    assert!(!flags[99]);
    assert!(flags[100]);
    // the velocity test is on the position's drift over the window, not on one reading
    assert!(flags[150] && flags[199]);
    assert!(!flags[200]);
    // timer restarts at 201
    assert!(!flags[250]);
    assert!(!flags[300]);
    assert!(flags[301]);
    assert!(flags[349]);
    // setpoint change at 350 (new target still inside the band): false at once, timer
    // restarts at the sample of the change
    assert!(!flags[350]);
    assert!(!flags[449]);
    assert!(flags[450]);
    assert_eq!(c.latched_target(), Some(0.1005));
}

#[test]
fn a_creep_through_the_band_is_not_in_position_a_limit_cycle_is() {
    // 8 mm/s through the 1 mm band with a quiet velocity reading: never in position
    let mut c = Controller::new(ControllerParams::default(), 0.0).unwrap();
    for n in 0..240 {
        let x = 0.0991 + 8e-3 * n as f64 * 1e-3;
        c.step(n as f64 * 1e-3, 1e-3, &u(0.1, x, 0.004)).unwrap();
        assert!(!c.outputs().in_position, "n = {n}");
    }
    // a 0.3 mm peak-to-peak cycle at 40 Hz whose velocity reading reaches 38 mm/s:
    // in position after the hold time
    let mut c = Controller::new(ControllerParams::default(), 0.0).unwrap();
    let w = 2.0 * std::f64::consts::PI * 40.0;
    let mut flags = Vec::new();
    for n in 0..300 {
        let t = n as f64 * 1e-3;
        c.step(t, 1e-3, &u(0.1, 0.1 + 1.5e-4 * (w * t).sin(), 1.5e-4 * w * (w * t).cos())).unwrap();
        flags.push(c.outputs().in_position);
    }
    assert!(!flags[99] && flags[100..].iter().all(|&f| f));
}

#[test]
fn hold_time_parameter_is_respected() {
    // inside both bands (0.2 mm, 4 mm/s) with a 20 ms hold time
    let params = ControllerParams { hold_time: 0.02, ..ControllerParams::default() };
    let mut c = Controller::new(params, 0.0).unwrap();
    for n in 0..19 {
        c.step(n as f64 * 1e-3, 1e-3, &u(0.1, 0.1002, 0.004)).unwrap();
        assert!(!c.outputs().in_position);
    }
    c.step(0.019, 1e-3, &u(0.1, 0.1002, 0.004)).unwrap();
    assert!(!c.outputs().in_position);
    c.step(0.020, 1e-3, &u(0.1, 0.1002, 0.004)).unwrap();
    assert!(c.outputs().in_position);
}

#[test]
fn thesis_behaviour_keeps_regulating_after_arrival() {
    let mut c = Controller::new(ControllerParams::default(), 0.0).unwrap();
    for n in 0..200 {
        c.step(n as f64 * 1e-3, 1e-3, &u(0.1, 0.1003, 0.0)).unwrap();
    }
    let o = c.outputs();
    assert!(o.in_position);
    assert_eq!((o.mode, o.command), (2, -1));
}

#[test]
fn hold_on_arrival_goes_to_mode3_until_setpoint_changes() {
    let params = ControllerParams { hold_on_arrival: true, ..ControllerParams::default() };
    let mut c = Controller::new(params, 0.0).unwrap();
    for n in 0..100 {
        c.step(n as f64 * 1e-3, 1e-3, &u(0.1, 0.1003, 0.0)).unwrap();
        let o = c.outputs();
        assert_eq!((o.mode, o.command, o.in_position), (2, -1, false), "n = {n}");
    }
    // in position at 0.100 s: holding at that same sample, closed mode
    c.step(0.100, 1e-3, &u(0.1, 0.1003, 0.0)).unwrap();
    let o = c.outputs();
    assert_eq!((o.mode, o.command, o.in_position), (3, 0, true));
    assert_eq!((o.valve1_to_exhaust, o.valve2_to_exhaust), (false, false));
    assert!((o.error - (-0.0003)).abs() < 1e-12);
    assert_eq!(c.mode(), Mode::Holding);
    // drifting out of the band: inPosition drops, the hold stays (the lock holds)
    for n in 101..150 {
        c.step(n as f64 * 1e-3, 1e-3, &u(0.1, 0.103, 0.0)).unwrap();
        let o = c.outputs();
        assert_eq!((o.mode, o.command, o.in_position), (3, 0, false));
    }
    // a new setpoint: mode 1 toward it, 200 Hz
    c.step(0.150, 1e-3, &u(0.2, 0.103, 0.0)).unwrap();
    let o = c.outputs();
    assert_eq!((o.mode, o.command, o.in_position), (1, 1, false));
    assert!((c.sample_period() - 5e-3).abs() < 1e-15);
}

#[test]
fn zero_hold_time_is_immediate() {
    let params = ControllerParams { hold_time: 0.0, hold_on_arrival: true, ..ControllerParams::default() };
    let mut c = Controller::new(params, 0.0).unwrap();
    c.step(0.0, 1e-3, &u(0.1, 0.1, 0.0)).unwrap();
    let o = c.outputs();
    assert_eq!((o.mode, o.in_position), (3, true));
}
