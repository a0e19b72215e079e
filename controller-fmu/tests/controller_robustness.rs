//! Refusals (non-finite inputs, bad parameters) and a property test over random use.

use controller_fmu::controller::{
    Controller, ControllerInputs, ControllerOutputs, ControllerParams, PositionSource, Scheme,
};
use proptest::prelude::*;

fn snapshot(c: &Controller) -> String {
    format!("{c:?}")
}

fn running_controller() -> Controller {
    let mut c = Controller::new(ControllerParams::default(), 0.0).unwrap();
    for n in 0..50 {
        let t = n as f64 * 1e-3;
        let u = ControllerInputs { target_x: 0.13, x: 0.03 + 0.3 * t, v: 0.3, p1: 5e5, p2: 4e5 };
        c.step(t, 1e-3, &u).unwrap();
    }
    c
}

#[test]
fn non_finite_inputs_are_refused_and_state_is_unchanged() {
    let good = ControllerInputs { target_x: 0.13, x: 0.05, v: 0.3, p1: 5e5, p2: 4e5 };
    let cases: [(&str, ControllerInputs); 6] = [
        ("target.x", ControllerInputs { target_x: f64::NAN, ..good }),
        ("piston.x", ControllerInputs { x: f64::INFINITY, ..good }),
        ("piston.v", ControllerInputs { v: f64::NAN, ..good }),
        ("chamber1.p", ControllerInputs { p1: f64::NEG_INFINITY, ..good }),
        ("chamber2.p", ControllerInputs { p2: f64::NAN, ..good }),
        // first offending input in the order target, x, v, p1, p2
        ("piston.x", ControllerInputs { x: f64::NAN, p2: f64::NAN, ..good }),
    ];
    for (name, bad) in cases {
        let mut c = running_controller();
        let before = snapshot(&c);
        let out_before = c.outputs();
        let err = c.step(0.05, 1e-3, &bad).unwrap_err();
        assert_eq!(err.name, name);
        assert_eq!(snapshot(&c), before);
        assert_eq!(c.outputs(), out_before);
        let msg = err.to_string();
        assert!(msg.starts_with(&format!("{name} = ")), "{msg}");
        assert!(msg.contains("must be finite"), "{msg}");
        // the next good call proceeds exactly as if the bad one had not happened
        let mut fresh = running_controller();
        c.step(0.05, 1e-3, &good).unwrap();
        fresh.step(0.05, 1e-3, &good).unwrap();
        assert_eq!(snapshot(&c), snapshot(&fresh));
    }
    // also with the integrated-velocity source, where piston.x is not used after the
    // start: still refused (a non-finite input never produces a command)
    let params =
        ControllerParams { position_source: PositionSource::IntegratedVelocity, ..ControllerParams::default() };
    let mut c = Controller::new(params, 0.0).unwrap();
    let err = c.step(0.0, 1e-3, &ControllerInputs { x: f64::NAN, ..good }).unwrap_err();
    assert_eq!(err.name, "piston.x");
    assert_eq!(c.outputs(), ControllerOutputs::IDLE);
    assert_eq!(c.position(), None);
}

#[test]
fn bad_time_and_step_are_refused() {
    let u = ControllerInputs { target_x: 0.13, x: 0.05, v: 0.3, p1: 5e5, p2: 4e5 };
    let mut c = running_controller();
    let before = snapshot(&c);
    let e = c.step(f64::NAN, 1e-3, &u).unwrap_err();
    assert_eq!(e.name, "time");
    let e = c.step(0.05, -1e-3, &u).unwrap_err();
    assert_eq!(e.name, "stepSize");
    assert_eq!(e.to_string(), "stepSize = -0.001: must be finite and >= 0");
    let e = c.step(0.05, f64::INFINITY, &u).unwrap_err();
    assert_eq!(e.name, "stepSize");
    // 1e5 s at 1 kHz is 1e8 samples in one call: refused instead of looping
    let e = c.step(0.05, 1e5, &u).unwrap_err();
    assert_eq!(e.name, "stepSize");
    assert!(e.to_string().contains("spans more than"), "{e}");
    let e = c.step(1e300, 1e-3, &u).unwrap_err();
    assert_eq!(e.name, "time");
    assert_eq!(snapshot(&c), before);
}

#[test]
fn parameter_validation_names_the_variable() {
    let d = ControllerParams::default;
    let cases: Vec<(&str, ControllerParams)> = vec![
        ("Ksw", ControllerParams { k_sw: -0.1, ..d() }),
        ("Ksw", ControllerParams { k_sw: f64::NAN, ..d() }),
        ("tau_c", ControllerParams { tau_c: -1.0, ..d() }),
        ("Kp", ControllerParams { k_p: -1e-9, ..d() }),
        ("Kp", ControllerParams { k_p: f64::INFINITY, ..d() }),
        ("mode1.rate", ControllerParams { mode1_rate: 0.0, ..d() }),
        ("mode1.rate", ControllerParams { mode1_rate: f64::INFINITY, ..d() }),
        ("mode2.rate", ControllerParams { mode2_rate: -1000.0, ..d() }),
        ("mode2.rate", ControllerParams { mode2_rate: 1e7, ..d() }),
        ("arrival.xTolerance", ControllerParams { x_tolerance: 0.0, ..d() }),
        ("arrival.vTolerance", ControllerParams { v_tolerance: -5e-3, ..d() }),
        ("arrival.holdTime", ControllerParams { hold_time: -0.1, ..d() }),
        ("arrival.holdTime", ControllerParams { hold_time: f64::NAN, ..d() }),
        ("targetChange.threshold", ControllerParams { target_tolerance: 0.0, ..d() }),
    ];
    for (name, p) in cases {
        let e = p.validate().unwrap_err();
        assert_eq!(e.name, name);
        assert!(e.to_string().starts_with(&format!("{name} = ")), "{e}");
        let e2 = Controller::new(p, 0.0).unwrap_err();
        assert_eq!(e2.name, name);
    }
    let e = ControllerParams { tau_c: -1.0, ..d() }.validate().unwrap_err();
    assert_eq!(e.to_string(), "tau_c = -1: allowed range [0, 10]");
    let e = ControllerParams { k_p: -9.2e-8, ..d() }.validate().unwrap_err();
    assert_eq!(e.to_string(), "Kp = -9.2e-8: allowed range [0, 1e-5]");
    let e = ControllerParams { x_tolerance: 0.0, ..d() }.validate().unwrap_err();
    assert_eq!(e.to_string(), "arrival.xTolerance = 0: allowed range (0, 10]");
    let e = ControllerParams { mode1_rate: 1e-300, ..d() }.validate().unwrap_err();
    assert_eq!(e.to_string(), "mode1.rate = 1e-300: allowed range [10, 100000]");
    // zero gains are legal (scheme 1 is tau_c = K_p = 0; K_sw = 0 means "mode 1 to the target")
    assert!(ControllerParams { k_sw: 0.0, tau_c: 0.0, k_p: 0.0, hold_time: 0.0, ..d() }.validate().is_ok());
    assert!(d().validate().is_ok());
}

#[test]
fn enum_integers() {
    assert_eq!(ControllerParams::scheme_from_int(1), Some(Scheme::Position));
    assert_eq!(ControllerParams::scheme_from_int(3), Some(Scheme::PositionVelocityPressure));
    assert_eq!(ControllerParams::scheme_from_int(4), Some(Scheme::Precision));
    assert_eq!(ControllerParams::scheme_from_int(0), None);
    assert_eq!(ControllerParams::scheme_from_int(5), None);
    assert_eq!(ControllerParams::position_source_from_int(1), Some(PositionSource::IntegratedVelocity));
    assert_eq!(ControllerParams::position_source_from_int(2), None);
    let e = Scheme::try_from(5).unwrap_err();
    assert_eq!(e.to_string(), "scheme = 5: allowed values {1, 2, 3, 4}");
    let e = PositionSource::try_from(-1).unwrap_err();
    assert_eq!(e.name, "positionSource");
    assert_eq!(Scheme::PositionVelocity as i32, 2);
    assert_eq!(PositionSource::Measured as i32, 0);
}

#[test]
fn defaults_are_exp12() {
    let p = ControllerParams::default();
    assert_eq!(p.scheme, Scheme::PositionVelocityPressure);
    assert_eq!((p.k_sw, p.tau_c, p.k_p), (0.16, 0.032, 92e-9));
    assert_eq!((p.mode1_rate, p.mode2_rate), (200.0, 1000.0));
    assert_eq!((p.x_tolerance, p.v_tolerance, p.hold_time), (1e-3, 5e-3, 0.1));
    assert!(!p.hold_on_arrival);
    assert_eq!(p.position_source, PositionSource::Measured);
    assert_eq!(p.target_tolerance, 1e-6);
}

fn legal(o: &ControllerOutputs) -> bool {
    matches!(
        (o.command, o.valve1_to_exhaust, o.valve2_to_exhaust),
        (1, false, true) | (-1, true, false) | (0, false, false) | (2, true, true)
    )
}

fn any_value() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => -1.0f64..1.0,
        4 => 0.0f64..1e6,
        1 => prop::num::f64::NORMAL,
        1 => Just(0.0),
        1 => prop::num::f64::ANY, // includes NaN and infinities
    ]
}

fn params() -> impl Strategy<Value = ControllerParams> {
    (
        1i32..=4,
        0.0f64..3.0,
        0.0f64..1.0,
        0.0f64..1e-6,
        10.0f64..2000.0,
        10.0f64..5000.0,
        (1e-5f64..1e-2, 1e-4f64..1e-1, 0.0f64..0.3, any::<bool>(), any::<bool>(), 1e-9f64..1e-2),
    )
        .prop_map(|(s, k_sw, tau_c, k_p, r1, r2, (xt, vt, ht, hold, integ, tt))| ControllerParams {
            scheme: Scheme::try_from(s).unwrap(),
            k_sw,
            tau_c,
            k_p,
            mode1_rate: r1,
            mode2_rate: r2,
            x_tolerance: xt,
            v_tolerance: vt,
            hold_time: ht,
            hold_on_arrival: hold,
            position_source: if integ { PositionSource::IntegratedVelocity } else { PositionSource::Measured },
            target_tolerance: tt,
            ..ControllerParams::default()
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn random_use_never_panics_and_outputs_are_legal(
        p in params(),
        start in -10.0f64..10.0,
        calls in prop::collection::vec(
            (1e-5f64..0.02, any_value(), any_value(), any_value(), any_value(), any_value()),
            1..150,
        ),
    ) {
        let hold = p.hold_on_arrival;
        let precision = p.scheme == Scheme::Precision;
        let fastest = p.mode1_rate.max(p.mode2_rate);
        let mut c = Controller::new(p, start).unwrap();
        prop_assert_eq!(c.outputs(), ControllerOutputs::IDLE);
        let mut t = start;
        for (h, xd, x, v, p1, p2) in calls {
            let u = ControllerInputs { target_x: xd, x, v, p1, p2 };
            let before = format!("{c:?}");
            match c.step(t, h, &u) {
                Ok(r) => {
                    prop_assert!([xd, x, v, p1, p2].iter().all(|z| z.is_finite()));
                    prop_assert!(f64::from(r.samples) <= h * fastest + 2.0);
                    t += h;
                }
                Err(e) => {
                    prop_assert!(["target.x", "piston.x", "piston.v", "chamber1.p", "chamber2.p"].contains(&e.name));
                    prop_assert_eq!(format!("{c:?}"), before);
                }
            }
            let o = c.outputs();
            prop_assert!(legal(&o), "{:?}", o);
            prop_assert!(o.error.is_finite());
            if precision {
                // scheme 4: transport, settling, holding, landing, correcting
                prop_assert!((0..=5).contains(&o.mode));
            } else {
                prop_assert!((0..=3).contains(&o.mode));
                prop_assert!(o.command != 2);
                if o.mode == 3 { prop_assert!(hold); prop_assert_eq!(o.command, 0); }
            }
            if o.mode == 0 { prop_assert_eq!(o, ControllerOutputs::IDLE); }
            if c.samples_processed() > 0 { prop_assert!(o.mode != 0); }
        }
    }
}
