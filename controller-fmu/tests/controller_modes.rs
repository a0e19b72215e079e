//! Mode 1 / mode 2 decisions on hand-made inputs (section 4.3.1, 4.3.2, 4.4).

use controller_fmu::controller::{
    law, Controller, ControllerInputs, ControllerOutputs, ControllerParams, Mode, Scheme,
};

fn inputs(target_x: f64, x: f64, v: f64, p1: f64, p2: f64) -> ControllerInputs {
    ControllerInputs { target_x, x, v, p1, p2 }
}

fn legal(o: &ControllerOutputs) -> bool {
    matches!(
        (o.command, o.valve1_to_exhaust, o.valve2_to_exhaust),
        (1, false, true) | (-1, true, false) | (0, false, false)
    )
}

/// Constant-velocity approach: x = 0.03 + 0.4 t toward x_d = 0.13, K_sw = 0.16 s^2/m, so
/// K_sw v^2 = 25.6 mm and the trajectory meets the curve at t = 0.186 s, between the
/// 200 Hz samples at 0.185 s (26 mm to go: outside) and 0.190 s (24 mm: inside).
/// p1 - p2 = 2 bar makes scheme 3's e negative at the switch, so the switch sample's
/// command (-1) shows that mode 2 decides already at that sample.
fn constant_velocity_run(h: f64, t_end: f64) -> Vec<(f64, ControllerOutputs, u32)> {
    let mut c = Controller::new(ControllerParams::default(), 0.0).unwrap();
    let n = (t_end / h).round() as usize;
    let mut rec = Vec::new();
    for i in 0..n {
        let t = i as f64 * h;
        let u = inputs(0.13, 0.03 + 0.4 * t, 0.4, 6.0e5, 4.0e5);
        let r = c.step(t, h, &u).unwrap();
        rec.push((t, c.outputs(), r.samples));
    }
    rec
}

#[test]
fn mode1_switches_at_first_200hz_sample_past_the_curve() {
    for &h in &[1e-3, 1e-4] {
        let rec = constant_velocity_run(h, 0.2);
        // first call whose output is mode 2
        let (t_switch, o, _) = rec.iter().find(|(_, o, _)| o.mode == 2).copied().unwrap();
        assert!((t_switch - 0.190).abs() < 1e-9, "h = {h}: switch seen after the call at {t_switch}");
        // the switch sample's command is mode 2's: e = 0.024 - 0.032*0.4 - 92e-9*2e5 < 0
        assert_eq!(o.command, -1);
        let e = 0.13 - (0.03 + 0.4 * 0.19 + 0.032 * 0.4 + 92e-9 * 2.0e5);
        assert!((o.error - e).abs() < 1e-12, "{} vs {e}", o.error);
        for (t, o, _) in &rec {
            assert!(legal(o));
            if *t < 0.190 - 1e-9 {
                assert_eq!(o.mode, 1, "t = {t}");
                assert_eq!(o.command, 1, "t = {t}");
                assert!(!o.valve1_to_exhaust && o.valve2_to_exhaust);
            }
        }
        // mode 1 error output is x_d - x of its last sample: after the call at 0.185
        let o185 = rec.iter().find(|(t, _, _)| (t - 0.185).abs() < 1e-9).unwrap().1;
        assert!((o185.error - (0.13 - (0.03 + 0.4 * 0.185))).abs() < 1e-12);
        // between 0.186 and 0.189 the curve is already crossed but there is no mode-1
        // sample: still mode 1
        let o188 = rec.iter().find(|(t, _, _)| (t - 0.188).abs() < 1e-9).unwrap().1;
        assert_eq!(o188.mode, 1);
    }
}

#[test]
fn mode1_samples_at_200hz_then_mode2_at_1khz_reanchored_at_switch() {
    let mut c = Controller::new(ControllerParams::default(), 0.0).unwrap();
    let mut samples_at = Vec::new();
    for i in 0..200 {
        let t = i as f64 * 1e-3;
        let u = inputs(0.13, 0.03 + 0.4 * t, 0.4, 6.0e5, 4.0e5);
        let r = c.step(t, 1e-3, &u).unwrap();
        if r.samples == 1 {
            samples_at.push(i);
        }
        assert!(r.samples <= 1);
        if i == 190 {
            assert_eq!(c.mode(), Mode::Feedback);
            assert!((c.next_sample_time() - 0.191).abs() < 1e-12);
            assert!((c.sample_period() - 1e-3).abs() < 1e-18);
        }
    }
    let expected: Vec<usize> = (0..=190).step_by(5).chain(191..200).collect();
    assert_eq!(samples_at, expected);
}

#[test]
fn mode1_ends_when_the_target_is_passed() {
    // K_sw = 0: the curve degenerates to the target itself.
    let params = ControllerParams { k_sw: 0.0, ..ControllerParams::default() };
    let mut c = Controller::new(params, 0.0).unwrap();
    let mut first_mode2 = None;
    for i in 0..300 {
        let t = i as f64 * 1e-3;
        let u = inputs(0.1312, 0.03 + 0.4 * t, 0.4, 5.0e5, 5.0e5);
        c.step(t, 1e-3, &u).unwrap();
        if c.outputs().mode == 2 && first_mode2.is_none() {
            first_mode2 = Some(i);
            // passed by 0.8 mm at 0.255 s, moving on at 0.4 m/s: e < 0
            assert_eq!(c.outputs().command, -1);
        }
    }
    // target passed at t = 0.253 s; next 200 Hz sample is 0.255 s
    assert_eq!(first_mode2, Some(255));
}

#[test]
fn mode1_ignores_the_curve_while_moving_away() {
    let mut c = Controller::new(ControllerParams::default(), 0.0).unwrap();
    // 30 mm to go, 0.5 m/s away: |d| = 30 mm <= 0.16 * 0.25 = 40 mm, but moving away
    for i in 0..20 {
        let t = i as f64 * 5e-3;
        c.step(t, 5e-3, &inputs(0.13, 0.10, -0.5, 5.0e5, 5.0e5)).unwrap();
        assert_eq!(c.outputs().mode, 1);
        assert_eq!(c.outputs().command, 1);
    }
    // now moving toward the target at the same speed: switch at the next sample
    c.step(0.1, 5e-3, &inputs(0.13, 0.10, 0.5, 5.0e5, 5.0e5)).unwrap();
    assert_eq!(c.outputs().mode, 2);
}

#[test]
fn mode1_negative_direction() {
    let mut c = Controller::new(ControllerParams::default(), 0.0).unwrap();
    c.step(0.0, 1e-3, &inputs(0.03, 0.13, 0.0, 5.0e5, 5.0e5)).unwrap();
    let o = c.outputs();
    assert_eq!((o.mode, o.command, o.valve1_to_exhaust, o.valve2_to_exhaust), (1, -1, true, false));
    assert!((o.error - (-0.10)).abs() < 1e-15);
    // 20 mm to go at -0.5 m/s: inside the curve
    c.step(0.005, 1e-3, &inputs(0.03, 0.05, -0.5, 5.0e5, 5.0e5)).unwrap();
    assert_eq!(c.outputs().mode, 2);
}

/// Start inside the 1 mm band: straight to mode 2, one command per scheme.
fn mode2_command(scheme: Scheme, u: ControllerInputs) -> ControllerOutputs {
    let params = ControllerParams { scheme, ..ControllerParams::default() };
    let mut c = Controller::new(params, 0.0).unwrap();
    c.step(0.0, 1e-3, &u).unwrap();
    assert_eq!(c.outputs().mode, 2);
    c.outputs()
}

#[test]
fn scheme_signs_on_hand_made_inputs() {
    use Scheme::*;
    // 0.5 mm short of the target, moving toward it at 10 mm/s
    let u = inputs(0.13, 0.1295, 0.01, 4.0e5, 3.9e5); // dp = +0.1 bar
    let s1 = mode2_command(Position, u);
    let s2 = mode2_command(PositionVelocity, u);
    let s3 = mode2_command(PositionVelocityPressure, u);
    // scheme 1: e = 0.5 mm
    assert_eq!(s1.command, 1);
    assert!((s1.error - 0.0005).abs() < 1e-12);
    // scheme 2: e = 0.5 mm - 0.32 mm = 0.18 mm > 0
    assert_eq!(s2.command, 1);
    assert!((s2.error - 0.00018).abs() < 1e-12);
    // scheme 3: e = 0.18 mm - 92e-9 * 1e4 = 0.18 - 0.92 mm < 0: the pressure term flips it
    assert_eq!(s3.command, -1);
    assert!((s3.error - (0.00018 - 0.00092)).abs() < 1e-12);
    assert!(s3.valve1_to_exhaust && !s3.valve2_to_exhaust);
    // reversed pressure difference: scheme 3 agrees with scheme 2 again
    let u_neg = inputs(0.13, 0.1295, 0.01, 3.9e5, 4.0e5);
    assert_eq!(mode2_command(PositionVelocityPressure, u_neg).command, 1);
    // scheme 2: velocity term flips scheme 1's sign
    let u_fast = inputs(0.13, 0.1295, 0.05, 4.0e5, 4.0e5);
    assert_eq!(mode2_command(Position, u_fast).command, 1);
    assert_eq!(mode2_command(PositionVelocity, u_fast).command, -1);
    // exact equilibrium: sign(0) = 0, closed mode
    let u_eq = inputs(0.125, 0.125, 0.0, 4.0e5, 4.0e5);
    for s in [Position, PositionVelocity, PositionVelocityPressure] {
        let o = mode2_command(s, u_eq);
        assert_eq!((o.command, o.valve1_to_exhaust, o.valve2_to_exhaust), (0, false, false));
    }
}

#[test]
fn law_functions_match_the_formulas() {
    let e3 = law::switching_function(Scheme::PositionVelocityPressure, 0.032, 92e-9, 0.13, 0.12, 0.2, 5e5, 4e5);
    assert!((e3 - (0.13 - (0.12 + 0.032 * 0.2 + 92e-9 * 1e5))).abs() < 1e-15);
    assert_eq!(law::valves(1), (false, true));
    assert_eq!(law::valves(-1), (true, false));
    assert_eq!(law::valves(0), (false, false));
}

#[test]
fn before_any_step_closed_mode_idle() {
    let c = Controller::new(ControllerParams::default(), 0.0).unwrap();
    let o = c.outputs();
    assert_eq!(o, ControllerOutputs::IDLE);
    assert_eq!(
        (o.command, o.mode, o.valve1_to_exhaust, o.valve2_to_exhaust, o.in_position),
        (0, 0, false, false, false)
    );
    assert_eq!(c.position(), None);
    // a step that ends before the start time processes nothing
    let mut c = Controller::new(ControllerParams::default(), 1.0).unwrap();
    let r = c.step(0.0, 0.5, &inputs(0.13, 0.03, 0.0, 1e5, 1e5)).unwrap();
    assert_eq!(r.samples, 0);
    assert_eq!(c.outputs(), ControllerOutputs::IDLE);
    // h = 0 processes nothing
    let r = c.step(1.0, 0.0, &inputs(0.13, 0.03, 0.0, 1e5, 1e5)).unwrap();
    assert_eq!(r.samples, 0);
    let r = c.step(1.0, 1e-3, &inputs(0.13, 0.03, 0.0, 1e5, 1e5)).unwrap();
    assert_eq!(r.samples, 1);
    assert_eq!(c.outputs().mode, 1);
}

#[test]
fn setpoint_change_restarts_a_move() {
    let mut c = Controller::new(ControllerParams::default(), 0.0).unwrap();
    let rest = |xd: f64| inputs(xd, 0.03, 0.0, 5e5, 5e5);
    // at the target: mode 2, command 0
    for i in 0..12 {
        c.step(i as f64 * 1e-3, 1e-3, &rest(0.03)).unwrap();
        assert_eq!(c.outputs().mode, 2);
    }
    // step to 0.13 at t = 12 ms: mode 1 toward +x, 200 Hz grid re-anchored at 12 ms
    c.step(0.012, 1e-3, &rest(0.13)).unwrap();
    assert_eq!((c.outputs().mode, c.outputs().command), (1, 1));
    assert!((c.next_sample_time() - 0.017).abs() < 1e-12);
    assert_eq!(c.latched_target(), Some(0.13));
    // a change below targetChange.threshold (1 um) is no new move
    for i in 13..17 {
        c.step(i as f64 * 1e-3, 1e-3, &rest(0.13 + 0.5e-6)).unwrap();
    }
    c.step(0.017, 1e-3, &rest(0.13 + 0.5e-6)).unwrap();
    assert_eq!(c.latched_target(), Some(0.13));
    assert!((c.next_sample_time() - 0.022).abs() < 1e-12);
    // a new target in the other direction during mode 1: restart, direction -1
    c.step(0.018, 1e-3, &rest(0.03)).unwrap(); // no sample at 18 ms
    assert_eq!(c.outputs().command, 1);
    for i in 19..23 {
        c.step(i as f64 * 1e-3, 1e-3, &inputs(0.0, 0.03, 0.0, 5e5, 5e5)).unwrap();
    }
    // sample at 22 ms sees target 0.0
    assert_eq!((c.outputs().mode, c.outputs().command), (1, -1));
    assert_eq!(c.latched_target(), Some(0.0));
    assert!((c.next_sample_time() - 0.027).abs() < 1e-12);
}
