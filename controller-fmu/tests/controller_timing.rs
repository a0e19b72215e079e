//! The controller's sample clock is independent of how the caller chops time.

use controller_fmu::controller::{Controller, ControllerInputs, ControllerOutputs, ControllerParams};

/// A synthetic, open-loop trajectory given as a function of time: a damped approach from
/// 30 mm to 130 mm that overshoots and oscillates, with a differential pressure that
/// changes sign, so mode 1 ends on the curve and mode 2 switches many times before the
/// motion dies out inside the in-position bands.
fn trajectory(t: f64) -> ControllerInputs {
    let a = (-3.0 * t).exp();
    // plus a 3 mm ripple at 40 rad/s, decaying more slowly
    let r = 3e-3 * (-1.5 * t).exp();
    let x = 0.13 - 0.1 * a * (8.0 * t).cos() + r * (40.0 * t).sin();
    let v = 0.1 * a * (3.0 * (8.0 * t).cos() + 8.0 * (8.0 * t).sin())
        + r * (40.0 * (40.0 * t).cos() - 1.5 * (40.0 * t).sin());
    let dp = 1.5e5 * a * (8.0 * t + 1.0).cos();
    ControllerInputs { target_x: 0.13, x, v, p1: 4.0e5 + dp, p2: 4.0e5 }
}

/// Drive with step `h` (t = i * h, no accumulation) for `t_end`; record the outputs after
/// each call, keyed by the call's start index, and the per-call sample counts.
fn run(params: &ControllerParams, h: f64, t_end: f64) -> (Vec<ControllerOutputs>, Vec<u32>) {
    let mut c = Controller::new(params.clone(), 0.0).unwrap();
    let n = (t_end / h).round() as usize;
    let mut outs = Vec::with_capacity(n);
    let mut samples = Vec::with_capacity(n);
    for i in 0..n {
        let t = i as f64 * h;
        let r = c.step(t, h, &trajectory(t)).unwrap();
        outs.push(c.outputs());
        samples.push(r.samples);
    }
    (outs, samples)
}

fn command_changes(outs: &[ControllerOutputs]) -> usize {
    outs.windows(2).filter(|w| w[0].command != w[1].command).count()
}

#[test]
fn one_ms_and_quarter_ms_steps_give_identical_sequences() {
    for hold in [false, true] {
        let params = ControllerParams { hold_on_arrival: hold, ..ControllerParams::default() };
        let (o1, s1) = run(&params, 1e-3, 3.0);
        let (o4, s4) = run(&params, 0.25e-3, 3.0);
        assert!(s1.iter().all(|&s| s <= 1));
        assert!(s4.iter().all(|&s| s <= 1));
        // nontrivial: mode 1, then mode 2 with many relay switchings, then in position
        assert_eq!(o1[0].mode, 1);
        assert!(o1.iter().any(|o| o.mode == 2));
        // (with hold_on_arrival the switching stops once in position, after ~0.9 s here)
        let least = if hold { 4 } else { 8 };
        assert!(command_changes(&o1) >= least, "{}", command_changes(&o1));
        assert!(o1.last().unwrap().in_position);
        if hold {
            assert_eq!(o1.last().unwrap().mode, 3);
        }
        // the call starting at i ms is call 4 i of the quarter-ms run: everything equal
        for (i, o) in o1.iter().enumerate() {
            assert_eq!(*o, o4[4 * i], "hold_on_arrival = {hold}, t = {} ms", i);
        }
        // total number of samples agrees
        let n1: u32 = s1.iter().sum();
        let n4: u32 = s4.iter().sum();
        assert_eq!(n1, n4);
    }
}

/// With 5 ms steps the four 1 kHz samples after each communication point see the inputs
/// held from that point. What must still agree with the 1 ms run, at every 5 ms
/// communication point: the whole mode-1 phase (its 200 Hz samples all lie on those
/// points), the switch instant, and, because mode 2 with measured position has no memory,
/// the command, valves, mode and error after each call (the last held sample decides as
/// the sample at the communication point would). `inPosition` may differ: its timer starts
/// at a sample that sees held inputs.
#[test]
fn five_ms_steps_agree_where_they_must_and_report_multiple_samples() {
    let params = ControllerParams::default();
    let (o1, _) = run(&params, 1e-3, 3.0);
    let (o5, s5) = run(&params, 5e-3, 3.0);
    let mut multi = 0;
    for (j, o) in o5.iter().enumerate() {
        let r = o1[5 * j];
        assert_eq!(
            (o.command, o.mode, o.valve1_to_exhaust, o.valve2_to_exhaust, o.error),
            (r.command, r.mode, r.valve1_to_exhaust, r.valve2_to_exhaust, r.error),
            "t = {} ms",
            5 * j
        );
        // one sample per call in mode 1, five per call once in mode 2
        if o.mode == 1 {
            assert_eq!(s5[j], 1);
        } else {
            assert_eq!(s5[j], 5);
            multi += 1;
        }
    }
    assert!(multi > 100);
    // ... but the 1 ms run does react between the 5 ms points
    let between = (0..o5.len()).filter(|&j| (1..5).any(|k| o1[5 * j + k].command != o1[5 * j].command)).count();
    assert!(between > 0);
}

#[test]
fn accumulated_caller_time_does_not_shift_samples() {
    // t += 1e-4 (not representable) for 20 s: exactly one sample every 10 calls, in the
    // same calls as with t = i * 1e-4
    let params = ControllerParams::default();
    let u = ControllerInputs { target_x: 0.1, x: 0.1, v: 0.0, p1: 4e5, p2: 4e5 };
    let mut a = Controller::new(params.clone(), 0.0).unwrap();
    let mut b = Controller::new(params, 0.0).unwrap();
    let mut t = 0.0f64;
    let h = 1e-4;
    for i in 0..200_000u32 {
        let ra = a.step(t, h, &u).unwrap();
        let rb = b.step(i as f64 * h, h, &u).unwrap();
        assert_eq!(ra.samples, rb.samples, "call {i}");
        assert_eq!(ra.samples, u32::from(i % 10 == 0), "call {i}");
        t += h;
    }
    assert_eq!(a.samples_processed(), 20_000);
    // the grid itself has not drifted: next instant is exactly 20 s
    assert_eq!(a.next_sample_time(), 20.0);
}

#[test]
fn long_accumulated_run_at_one_ms() {
    let params = ControllerParams::default();
    let u = ControllerInputs { target_x: 0.1, x: 0.1, v: 0.0, p1: 4e5, p2: 4e5 };
    let mut c = Controller::new(params, 0.0).unwrap();
    let mut t = 0.0f64;
    for i in 0..1_000_000u32 {
        let r = c.step(t, 1e-3, &u).unwrap();
        assert_eq!(r.samples, 1, "call {i} at t = {t}");
        t += 1e-3;
    }
    assert_eq!(c.samples_processed(), 1_000_000);
}

#[test]
fn grid_is_anchored_at_the_start_time() {
    let start = 0.0123;
    let mut c = Controller::new(ControllerParams::default(), start).unwrap();
    let u = ControllerInputs { target_x: 0.13, x: 0.03, v: 0.0, p1: 5e5, p2: 5e5 };
    // caller steps of 0.7 ms from the start time
    let mut hits = Vec::new();
    for i in 0..30 {
        let t = start + i as f64 * 0.7e-3;
        if c.step(t, 0.7e-3, &u).unwrap().samples == 1 {
            hits.push(i);
        }
    }
    // mode 1 instants at start + 0, 5, 10, 15, 20 ms fall in the calls covering
    // [0.7 i, 0.7 (i + 1)) ms: 0, 7 (4.9-5.6), 14 (9.8-10.5), 21, 28
    assert_eq!(hits, vec![0, 7, 14, 21, 28]);
}

#[test]
fn a_jump_in_caller_time_drops_missed_samples() {
    let mut c = Controller::new(ControllerParams::default(), 0.0).unwrap();
    let u = ControllerInputs { target_x: 0.1, x: 0.1, v: 0.0, p1: 4e5, p2: 4e5 };
    c.step(0.0, 1e-3, &u).unwrap();
    // the caller skips to 0.5003 s: instants 1..500 ms are dropped, 500 ms (0.3 ms late,
    // less than half a period) is processed now, 501 ms is in the next call
    let r = c.step(0.5003, 0.5e-3, &u).unwrap();
    assert_eq!(r.samples, 1);
    assert!((c.next_sample_time() - 0.501).abs() < 1e-12);
    assert_eq!(c.samples_processed(), 2);
}

#[test]
fn one_second_step_processes_every_instant() {
    let mut c = Controller::new(ControllerParams::default(), 0.0).unwrap();
    let u = ControllerInputs { target_x: 0.1, x: 0.1, v: 0.0, p1: 4e5, p2: 4e5 };
    let r = c.step(0.0, 1.0, &u).unwrap();
    assert_eq!(r.samples, 1000);
    assert!(c.outputs().in_position);
}
