//! Parameter-space sweep of the coupled FMUs through rust-fmi: masses 1-200 kg, supply
//! 2-10 bar abs, strokes 20 mm - 1 m, communication steps 10 us - 1 s (full factorial,
//! 6 x 6 x 6 x 6 = 1296 closed-loop runs): every step accepted, every Real output and the
//! controller's error finite. Physically meaningless parameters are refused at
//! initialization (or when set) with a message naming them, never mid-run; the corners
//! of the plant's declared parameter ranges run without an integrator failure.

use conformance::fmi::fmi2::instance::Common;
use conformance::{fmus, take_messages, Loop, Setup};

const MASSES: [f64; 6] = [1.0, 5.0, 20.0, 37.0, 100.0, 200.0];
const SUPPLIES_BAR: [f64; 6] = [2.0, 3.0, 4.5, 6.5, 8.0, 10.0];
const STROKES: [f64; 6] = [0.02, 0.05, 0.1, 0.3, 0.6, 1.0];
const STEPS: [f64; 6] = [1e-5, 1e-4, 1e-3, 1e-2, 0.1, 1.0];

/// Plant outputs checked after every step.
const REALS: [&str; 15] = [
    "piston.x",
    "piston.v",
    "piston.a",
    "chamber1.p",
    "chamber2.p",
    "dp",
    "piston.F_friction",
    "chamber1.mdot",
    "chamber2.mdot",
    "supply.p",
    "sensor.x",
    "sensor.v",
    "sensor.p1",
    "sensor.p2",
    "external.F",
];

fn setup(m: f64, ps_bar: f64, stroke: f64) -> Setup {
    let mut s = Setup::exp12();
    let ps = ps_bar * 1e5;
    s.plant = vec![
        ("load.m".into(), m),
        ("source.p0".into(), ps),
        ("initial.p1".into(), ps),
        ("initial.p2".into(), ps),
        ("cylinder.L".into(), stroke),
        ("initial.x".into(), 0.1 * stroke),
    ];
    s.controller_real.retain(|(n, _)| n != "target.x");
    s.controller_real.push(("target.x".into(), 0.7 * stroke));
    s
}

/// Runs one configuration for `duration`; Err names the step that failed or the output
/// that was not finite.
fn run(setup: &Setup, h: f64, duration: f64, name: &str) -> Result<(), String> {
    let f = fmus();
    let mut l = Loop::new(f, name, setup, 0.0, h)?;
    let vrs: Vec<u32> = REALS.iter().map(|n| l.plant.vr(n)).collect();
    let error_vr = [l.controller.vr("error")];
    let mut y = vec![0.0f64; vrs.len()];
    let mut e = [0.0f64];
    let n = (duration / h).round() as usize;
    for k in 0..n {
        l.step()?;
        l.plant.inst.get_real(&vrs, &mut y).map_err(|e| format!("get at step {k}: {e:?}"))?;
        l.controller.inst.get_real(&error_vr, &mut e).map_err(|e| format!("get at step {k}: {e:?}"))?;
        if let Some(i) = y.iter().position(|v| !v.is_finite()) {
            return Err(format!("step {k}: {} = {}", REALS[i], y[i]));
        }
        if !e[0].is_finite() {
            return Err(format!("step {k}: controller error = {}", e[0]));
        }
    }
    let errors: Vec<_> = take_messages(name).into_iter().filter(|m| m.level == log::Level::Error).collect();
    if !errors.is_empty() {
        return Err(format!("{errors:?}"));
    }
    Ok(())
}

#[test]
fn grid_sweep() {
    let started = std::time::Instant::now();
    let mut failures = Vec::new();
    let mut runs = 0;
    let mut steps = 0u64;
    for &h in &STEPS {
        // 2 s per run (the full move); 0.5 s at 10 us (50 000 steps)
        let duration = if h < 1e-4 { 0.5 } else { 2.0 };
        for &m in &MASSES {
            for &ps in &SUPPLIES_BAR {
                for &stroke in &STROKES {
                    let name = format!("sweep.m{m}.p{ps}.L{stroke}.h{h}");
                    runs += 1;
                    steps += (duration / h).round() as u64;
                    if let Err(e) = run(&setup(m, ps, stroke), h, duration, &name) {
                        failures.push(format!("m = {m} kg, supply = {ps} bar, L = {stroke} m, h = {h} s: {e}"));
                    }
                }
            }
        }
    }
    eprintln!(
        "sweep: {runs} closed-loop runs, {steps} coupled steps, {} failures, {:.1?}",
        failures.len(),
        started.elapsed()
    );
    assert!(failures.is_empty(), "{} of {runs} runs failed:\n{}", failures.len(), failures.join("\n"));
}

/// (what, plant parameters) that make no physical sense, and the parameter the refusal
/// must name.
type Case = (&'static str, Vec<(&'static str, f64)>, &'static str);

fn meaningless() -> Vec<Case> {
    vec![
        ("no mass", vec![("load.m", 0.0)], "load.m"),
        ("negative mass", vec![("load.m", -37.0)], "load.m"),
        ("start beyond the stroke", vec![("cylinder.L", 0.1), ("initial.x", 0.2)], "initial.x"),
        ("negative start position", vec![("initial.x", -0.01)], "initial.x"),
        ("no piston area", vec![("cylinder.A", 0.0)], "cylinder.A"),
        ("no stroke", vec![("cylinder.L", 0.0)], "cylinder.L"),
        ("acceleration friction not below the mass", vec![("load.m", 1.0), ("friction.C_FA", 2.0)], "friction.C_FA"),
        ("critical pressure ratio 1", vec![("valve.b", 1.0)], "valve.b"),
        ("laminar band beyond 1 - b", vec![("valve.b", 0.5), ("valve.laminarBand", 0.6)], "valve.laminarBand"),
        ("no exhaust pressure", vec![("exhaust.p", 0.0)], "exhaust.p"),
        ("negative supply pressure", vec![("source.p0", -1e5)], "source.p0"),
        ("negative chamber pressure", vec![("initial.p1", -1.0)], "initial.p1"),
        ("no dead volume", vec![("cylinder.V_dead2", 0.0)], "cylinder.V_dead2"),
        ("absolute zero", vec![("gas.T", 0.0)], "gas.T"),
        ("polytropic exponent below 1", vec![("gas.n", 0.9)], "gas.n"),
        ("negative friction", vec![("friction.F_C", -1.0)], "friction.F_C"),
        ("negative delay", vec![("valve.switchDelay", -0.01)], "valve.switchDelay"),
        ("zero tolerance", vec![("solver.tolerance", 0.0)], "solver.tolerance"),
        ("1000 t", vec![("load.m", 1e6)], "load.m"),
        ("10 000 bar", vec![("source.p0", 1e9)], "source.p0"),
        ("1e-300 m^3 dead volume", vec![("cylinder.V_dead1", 1e-300)], "cylinder.V_dead1"),
    ]
}

#[test]
fn meaningless_parameters_are_refused_before_stepping() {
    let f = fmus();
    for (i, (what, params, name)) in meaningless().into_iter().enumerate() {
        let mut s = Setup::exp12();
        s.plant = params.iter().map(|(n, v)| (n.to_string(), *v)).collect();
        let tag = format!("meaningless{i}");
        match Loop::new(f, &tag, &s, 0.0, 1e-3) {
            Ok(_) => panic!("{what} ({params:?}) was accepted"),
            Err(message) => assert!(message.contains(name), "{what}: the refusal does not name {name}: {message}"),
        }
    }
    // the controller, too
    for (i, (n, v)) in
        [("mode1.rate", 0.0), ("mode2.rate", -1.0), ("arrival.xTolerance", 0.0), ("Ksw", -0.1)].into_iter().enumerate()
    {
        let mut s = Setup::exp12();
        s.controller_real.push((n.into(), v));
        match Loop::new(f, &format!("meaningless.c{i}"), &s, 0.0, 1e-3) {
            Ok(_) => panic!("controller {n} = {v} was accepted"),
            Err(message) => assert!(message.contains(n), "{n}: {message}"),
        }
    }
}

/// Combinations at the corners of the declared ranges: the lightest and heaviest loads
/// with the largest and smallest pistons, supply pressures and strokes.
#[test]
fn corners_of_the_declared_ranges_run_without_failure() {
    let mut failures = Vec::new();
    let mut n = 0;
    for m in [1e-3, 1e5] {
        for a in [1e-6, 1.0] {
            for ps in [1.5e5, 1e8] {
                for stroke in [1e-3, 10.0] {
                    let mut s = setup(37.0, 1.0, stroke);
                    s.plant = vec![
                        ("load.m".into(), m),
                        ("cylinder.A".into(), a),
                        ("source.p0".into(), ps),
                        ("initial.p1".into(), ps),
                        ("initial.p2".into(), ps),
                        ("cylinder.L".into(), stroke),
                        ("initial.x".into(), 0.1 * stroke),
                    ];
                    n += 1;
                    if let Err(e) = run(&s, 1e-3, 1.0, &format!("corner{n}")) {
                        failures.push(format!("m = {m} kg, A = {a} m^2, supply = {ps} Pa, L = {stroke} m: {e}"));
                    }
                }
            }
        }
    }
    assert!(failures.is_empty(), "{} of {n} corners failed:\n{}", failures.len(), failures.join("\n"));
}
