//! DualModeController as an integrator's tool sees it, through the C API: its ModelStructure
//! (no output follows an input or a parameter within a communication point or at the
//! start), a gain tuned mid-run that acts from the next sample on and not before, the
//! refusals of tunable sets that change nothing, and the warning for a communication step
//! longer than the largest safe one.

use controller_fmu::LARGEST_SAFE_STEP;
use fmu::ffi::*;
use fmu::model_description::Value;
use fmu_testing::dependencies::knowns;
use fmu_testing::standard::declared_model_structure;
use fmu_testing::{check_declared_dependencies, Harness, Instance, Script};

fn harness() -> Harness {
    Harness::new(fmu_testing::exports!(controller_fmu))
}

/// A synthetic plant, a function of time only: the piston runs from 30 mm toward the
/// 130 mm target in 0.3 s, then oscillates slightly around it, the pressures swinging.
fn plant(h: &Harness) -> impl Fn(f64) -> Vec<(u32, Value)> + Sync {
    let (xd, x, v, p1, p2) =
        (h.vr("target.x"), h.vr("piston.x"), h.vr("piston.v"), h.vr("chamber1.p"), h.vr("chamber2.p"));
    move |t| {
        let s = (t / 0.3).min(1.0);
        let wobble = if s >= 1.0 { 5e-4 * (40.0 * t).sin() } else { 0.0 };
        let pos = 0.03 + 0.1 * (3.0 * s * s - 2.0 * s * s * s) + wobble;
        let vel = if s < 1.0 { 0.1 * 6.0 * s * (1.0 - s) / 0.3 } else { 0.02 * (40.0 * t).cos() };
        vec![
            (xd, Value::Real(0.13)),
            (x, Value::Real(pos)),
            (v, Value::Real(vel)),
            (p1, Value::Real(4.5e5 + 2e5 * (7.0 * t).sin())),
            (p2, Value::Real(4.0e5)),
        ]
    }
}

/// Sets the plant's values for communication point k and steps [t_k, t_k + step).
fn step(i: &Instance, inputs: &dyn Fn(f64) -> Vec<(u32, Value)>, k: usize, h: f64) -> fmi2Status {
    let t = k as f64 * h;
    for (vr, v) in inputs(t) {
        assert_eq!(i.set_value(vr, &v), fmi2Status::fmi2OK);
    }
    i.do_step(t, h)
}

#[test]
fn no_output_depends_on_an_input_or_a_tunable_parameter_within_a_step() {
    let h = harness();
    let xml = fmu::model_description::model_description_xml(h.info());
    let structure = declared_model_structure(&xml);
    assert_eq!(structure.outputs.len(), 6);
    for u in structure.outputs.iter().chain(&structure.initial_unknowns) {
        assert_eq!(u.dependencies.as_deref(), Some(&[][..]), "{} declares dependencies", u.name);
    }
    let plant = plant(&h);
    let inputs = |k: usize| plant(k as f64 * 1e-3);
    let script = Script { start: 0.0, step: 1e-3, steps: 0, parameters: vec![], inputs: &inputs };
    // in mode 1 (100 ms) and in mode 2 (450 ms): every input and tunable parameter perturbed,
    // every output unchanged until the next step; at the start every output is idle
    for at in [100, 450] {
        let observed = check_declared_dependencies(&h, &script, at, &|_| None);
        // every input and tunable parameter at the step, every input and parameter at the start
        let (initial, step) = knowns(&xml);
        assert_eq!((observed.step.len(), observed.initial.len()), (step.len(), initial.len()), "{observed:?}");
        assert_eq!(step.len(), 5 + 6);
        assert!(observed.step.iter().chain(&observed.initial).all(|(_, changed)| changed.is_empty()));
    }
}

#[test]
fn a_gain_tuned_mid_run_acts_from_the_next_sample_on() {
    let h = harness();
    let plant = plant(&h);
    let (error, mode) = (h.vr("error"), h.vr("mode"));
    let step_size = 0.25e-3; // four communication steps per 1 kHz sample
    let a = h.initialized("untouched", 0.0);
    let b = h.initialized("tuned", 0.0);
    // run both into mode 2 and on to a communication point between two samples: the step
    // that follows takes no sample (the untouched error does not change over it)
    let mut k = 0;
    let mut errors = vec![a.real(error)];
    loop {
        assert_eq!(step(&a, &plant, k, step_size), fmi2Status::fmi2OK);
        assert_eq!(step(&b, &plant, k, step_size), fmi2Status::fmi2OK);
        errors.push(a.real(error));
        k += 1;
        let sampled_last = errors[k] != errors[k - 1];
        if k > 1600 && a.integer(mode) == 2 && sampled_last {
            break; // a sample was taken in step k - 1; the next lies 4 steps later
        }
        assert!(k < 4000, "no mode-2 sample found");
    }
    assert_eq!(a.bits(), b.bits(), "same inputs, same history");
    k += 1;
    assert_eq!(
        (step(&a, &plant, k - 1, step_size), step(&b, &plant, k - 1, step_size)),
        (fmi2Status::fmi2OK, fmi2Status::fmi2OK)
    );
    // t_k = k * 0.25 ms lies half a sample period after the last sample: tune tau_c now
    let tau_c = h.vr("tau_c");
    assert_eq!(b.set_real(tau_c, 0.064), fmi2Status::fmi2OK, "{:?}", h.host.take());
    assert_eq!(b.real(tau_c), 0.064);
    assert_eq!(a.bits()[..11], b.bits()[..11], "no output changes at the set");
    let mut first_difference = None;
    for j in k..k + 8 {
        assert_eq!(step(&a, &plant, j, step_size), fmi2Status::fmi2OK);
        assert_eq!(step(&b, &plant, j, step_size), fmi2Status::fmi2OK);
        if first_difference.is_none() && a.real(error) != b.real(error) {
            first_difference = Some(j);
        }
    }
    // the next sample lies in the step [t_{k+2}, t_{k+3}), half a period after the set
    assert_eq!(first_difference, Some(k + 2), "the tuned gain acts at the next sample, not before");
}

#[test]
fn refused_tunable_sets_change_nothing() {
    let h = harness();
    let plant = plant(&h);
    let a = h.initialized("untouched", 0.0);
    let b = h.initialized("refused", 0.0);
    for k in 0..200 {
        assert_eq!(step(&a, &plant, k, 1e-3), fmi2Status::fmi2OK);
        assert_eq!(step(&b, &plant, k, 1e-3), fmi2Status::fmi2OK);
    }
    h.host.take();
    // within the declared min/max, but the open end the controller refuses
    let (x_tol, kp, scheme) = (h.vr("arrival.xTolerance"), h.vr("Kp"), h.vr("scheme"));
    let (vrs, values) = ([kp, x_tol], [1e-7, 0.0]);
    // SAFETY: both arrays hold two elements; `b.c` is a live instance of this FMU.
    let status = unsafe { (h.x.set_real)(b.c, vrs.as_ptr(), 2, values.as_ptr()) };
    assert_eq!(status, fmi2Status::fmi2Error);
    assert!(h.host.logged("arrival.xTolerance = 0: allowed range (0, 10]"));
    assert_eq!((b.real(kp), b.real(x_tol)), (92e-9, 1e-3), "neither value was taken");
    assert_eq!(b.state(), Some(fmu::State::StepComplete));
    // a fixed parameter is not settable between steps
    assert_eq!(b.set_integer(scheme, 2), fmi2Status::fmi2Error);
    assert!(h.host.logged("scheme (Fixed Parameter) cannot be set in state StepComplete"));
    for k in 200..600 {
        assert_eq!(step(&a, &plant, k, 1e-3), fmi2Status::fmi2OK);
        assert_eq!(step(&b, &plant, k, 1e-3), fmi2Status::fmi2OK);
        assert_eq!(a.bits(), b.bits(), "step {k}: the refused sets changed the run");
    }
}

#[test]
fn a_step_longer_than_the_largest_safe_step_is_warned_about_once() {
    let h = harness();
    let plant = plant(&h);
    let warnings = |h: &Harness| {
        h.host.take().into_iter().filter(|r| r.status == fmi2Status::fmi2Warning as i32).collect::<Vec<_>>()
    };
    // at the safe step: no warning, fmi2OK, also once mode 2 holds several samples per step
    let safe = h.initialized("safe", 0.0);
    h.host.take();
    for k in 0..300 {
        assert_eq!(step(&safe, &plant, k, LARGEST_SAFE_STEP), fmi2Status::fmi2OK, "step {k}");
    }
    assert_eq!(safe.integer(h.vr("mode")), 2);
    assert_eq!(warnings(&h), vec![]);
    // longer: the first step returns fmi2Warning with the message, the next ones fmi2OK
    let long = h.initialized("long", 0.0);
    h.host.take();
    let h_long = 4e-3;
    assert_eq!(step(&long, &plant, 0, h_long), fmi2Status::fmi2Warning);
    let w = warnings(&h);
    assert_eq!(w.len(), 1, "{w:?}");
    assert_eq!(w[0].category, "logStatusWarning");
    assert!(w[0].message.contains("0.004 s is longer than the largest safe step 0.0035 s"), "{}", w[0].message);
    for k in 1..100 {
        assert_eq!(step(&long, &plant, k, h_long), fmi2Status::fmi2OK);
    }
    assert_eq!(warnings(&h), vec![]);
}

#[test]
fn the_page_states_the_step_the_warning_uses() {
    let html = fmu::model_description::html::documentation_html(
        harness().info(),
        fmu::model_description::FmiVersion::Fmi2,
        &[],
    );
    let stated = format!("Largest safe communication step: {} ms.", LARGEST_SAFE_STEP * 1e3);
    assert!(html.contains(&stated), "documentation/index.html does not say {stated:?}");
    assert!(html.contains(&format!("<td>{} ms (largest safe)</td>", LARGEST_SAFE_STEP * 1e3)));
}
