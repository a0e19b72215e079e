//! floor-master: the minimal compiled master the sweep benchmark (scripts/bench/sweep.py)
//! and the instruction check (scripts/bench/instructions.py) measure. It loads the two FMU
//! binaries with dlopen, instantiates them once and runs the closed loop `--runs` times,
//! each run `fmi2Reset` (after the first), the parameters, the initialisation exchange
//! and `--steps` Jacobi steps, recording only what the metrics read (piston.x, piston.v,
//! piston.stuck) into arrays allocated once. Nothing is generic: one get call per type and
//! FMU, the connections as fixed index lists.
//!
//! ```text
//! floor-master --plant LIB GUID RESOURCES --controller LIB GUID RESOURCES --step H --steps N
//!     [--runs R] [--param plant|controller:real|int|bool:VR=VALUE]...
//!     --plant-reals X,V,F1,F2,... --plant-stuck VR --feedback VR,...   (controller inputs <- F1,F2,...)
//!     --controller-valves VR,VR --plant-valves VR,VR
//! floor-master --plant LIB GUID RESOURCES --step H --steps N --replay VALVES_FILE [the plant options]
//! ```
//!
//! `--runner`: the same run through the library's generic [`native_master::runner::Runner`]
//! (what the Python native master calls) instead of the fixed loop, to measure what its
//! generality costs.
//!
//! `--replay`: the plant alone, its valve inputs from a file of "v1 v2" lines
//! (plant-fmu/benches/data/exp12_valves.txt). Output: `median-ns-per-run`, `min-ns-per-run`
//! (wall time), `median-cpu-ns-per-run` (the thread's CPU time, which a busy machine's waits
//! for a core do not count) and `final-x` (the last recorded piston.x as 16 hex digits of its
//! IEEE 754 bits).

use std::path::Path;
use std::process::exit;
use std::time::Instant;

use fmu::ffi::{fmi2CallbackFunctions, fmi2Component, fmi2ValueReference};
use fmu_testing::host::Host;
use native_master::api::Functions;
use native_master::library::Library;
use native_master::runner::{Batch, Coupling, Kind, Parameters, Record, Runner, Side};

type Instantiate =
    unsafe extern "C" fn(*const u8, i32, *const u8, *const u8, *const fmi2CallbackFunctions, i32, i32) -> fmi2Component;

struct Fmu {
    f: Functions,
    c: fmi2Component,
    params: Vec<(char, fmi2ValueReference, f64)>,
}

/// CPU time of this thread (clock_gettime(CLOCK_THREAD_CPUTIME_ID)), ns.
fn thread_cpu_ns() -> f64 {
    #[repr(C)]
    struct Timespec {
        sec: i64,
        nsec: i64,
    }
    extern "C" {
        fn clock_gettime(clock: i32, t: *mut Timespec) -> i32;
    }
    const CLOCK_THREAD_CPUTIME_ID: i32 = 3;
    let mut t = Timespec { sec: 0, nsec: 0 };
    // SAFETY: a valid clock id and a timespec to fill.
    unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut t) };
    t.sec as f64 * 1e9 + t.nsec as f64
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn fail(what: &str) -> ! {
    eprintln!("floor-master: {what}");
    exit(2)
}

fn ok(status: i32, what: &str) {
    if !(0..=1).contains(&status) {
        fail(&format!("{what} returned status {status}"));
    }
}

fn load(lib: &str, guid: &str, resources: &str, name: &str, host: &Host) -> Fmu {
    let library = Library::open(Path::new(lib)).unwrap_or_else(|e| fail(&e));
    let f = library.api().unwrap_or_else(|e| fail(&e)).complete().unwrap();
    let instantiate = library.symbol("fmi2Instantiate");
    if instantiate.is_null() {
        fail("fmi2Instantiate is not exported");
    }
    // SAFETY: the standard's signature of fmi2Instantiate.
    let instantiate: Instantiate = unsafe { std::mem::transmute(instantiate) };
    let z = |s: &str| format!("{s}\0");
    let (n, g, r) = (z(name), z(guid), z(resources));
    // SAFETY: NUL-terminated strings, callbacks that outlive the instance.
    let c = unsafe { instantiate(n.as_ptr(), 1, g.as_ptr(), r.as_ptr(), host.functions(), 0, 0) };
    if c.is_null() {
        fail(&format!("fmi2Instantiate of {lib} returned NULL"));
    }
    std::mem::forget(library); // the instance uses it until the process ends
    Fmu { f, c, params: Vec::new() }
}

fn list(text: &str) -> Vec<fmi2ValueReference> {
    text.split(',').map(|v| v.parse().unwrap_or_else(|_| fail(&format!("bad value reference list {text}")))).collect()
}

impl Fmu {
    /// Reset (unless first), parameters, fmi2SetupExperiment, fmi2EnterInitializationMode.
    unsafe fn start(&self, reset: bool) {
        unsafe {
            if reset {
                ok((self.f.reset)(self.c), "fmi2Reset");
            }
            for &(kind, vr, value) in &self.params {
                let status = match kind {
                    'r' => (self.f.set_real)(self.c, &vr, 1, &value),
                    'i' => (self.f.set_integer)(self.c, &vr, 1, &(value as i32)),
                    _ => (self.f.set_boolean)(self.c, &vr, 1, &i32::from(value != 0.0)),
                };
                ok(status, "setting a parameter");
            }
            ok((self.f.setup_experiment)(self.c, 0, 0.0, 0.0, 0, 0.0), "fmi2SetupExperiment");
            ok((self.f.enter_initialization_mode)(self.c), "fmi2EnterInitializationMode");
        }
    }
}

#[derive(Default)]
struct Wiring {
    plant_reals: Vec<fmi2ValueReference>,
    plant_stuck: Vec<fmi2ValueReference>,
    feedback: Vec<fmi2ValueReference>,
    controller_valves: Vec<fmi2ValueReference>,
    plant_valves: Vec<fmi2ValueReference>,
}

/// The loop's values: plant reals (x, v, then the feedback signals), stuck, valves.
struct Signals {
    reals: Vec<f64>,
    stuck: [i32; 1],
    valves: [i32; 2],
}

/// One run; returns the last piston.x. `replay`: the plant alone with these valves.
unsafe fn run(
    plant: &Fmu,
    controller: Option<&Fmu>,
    w: &Wiring,
    s: &mut Signals,
    rec: &mut [Vec<f64>; 3],
    steps: usize,
    h: f64,
    reset: bool,
    replay: &[[i32; 2]],
) -> f64 {
    let h_ns = (h * 1e9).round() as i64;
    let (pf, pc) = (&plant.f, plant.c);
    let n_reals = w.plant_reals.len();
    unsafe {
        let read_plant = |s: &mut Signals| {
            ok((pf.get_real)(pc, w.plant_reals.as_ptr(), n_reals, s.reals.as_mut_ptr()), "fmi2GetReal");
            ok((pf.get_boolean)(pc, w.plant_stuck.as_ptr(), 1, s.stuck.as_mut_ptr()), "fmi2GetBoolean");
        };
        plant.start(reset);
        let Some(ctrl) = controller else {
            ok((pf.exit_initialization_mode)(pc), "fmi2ExitInitializationMode");
            for (k, valves) in replay.iter().take(steps).enumerate() {
                ok((pf.set_boolean)(pc, w.plant_valves.as_ptr(), 2, valves.as_ptr()), "fmi2SetBoolean");
                ok((pf.do_step)(pc, (k as i64 * h_ns) as f64 / 1e9, h, 1), "fmi2DoStep");
                read_plant(s);
                rec[0][k] = s.reals[0];
                rec[1][k] = s.reals[1];
                rec[2][k] = f64::from(s.stuck[0]);
            }
            return s.reals[0];
        };
        let (cf, cc) = (&ctrl.f, ctrl.c);
        let feed = |s: &Signals| {
            ok((cf.set_real)(cc, w.feedback.as_ptr(), w.feedback.len(), s.reals[2..].as_ptr()), "fmi2SetReal");
        };
        let valves_in = |s: &Signals| {
            ok((pf.set_boolean)(pc, w.plant_valves.as_ptr(), 2, s.valves.as_ptr()), "fmi2SetBoolean");
        };
        let read_ctrl = |s: &mut Signals| {
            ok((cf.get_boolean)(cc, w.controller_valves.as_ptr(), 2, s.valves.as_mut_ptr()), "fmi2GetBoolean");
        };
        ctrl.start(reset);
        // the initialisation exchange of the fmpy master: two rounds, then exit with a third
        read_plant(s);
        read_ctrl(s);
        valves_in(s);
        read_plant(s);
        feed(s);
        read_ctrl(s);
        valves_in(s);
        ok((pf.exit_initialization_mode)(pc), "fmi2ExitInitializationMode");
        read_plant(s);
        feed(s);
        ok((cf.exit_initialization_mode)(cc), "fmi2ExitInitializationMode");
        read_ctrl(s);
        for k in 0..steps {
            let t = (k as i64 * h_ns) as f64 / 1e9;
            valves_in(s);
            ok((pf.do_step)(pc, t, h, 1), "fmi2DoStep");
            feed(s);
            ok((cf.do_step)(cc, t, h, 1), "fmi2DoStep");
            read_plant(s);
            read_ctrl(s);
            rec[0][k] = s.reals[0];
            rec[1][k] = s.reals[1];
            rec[2][k] = f64::from(s.stuck[0]);
        }
        s.reals[0]
    }
}

/// The run of [`run`] as a generic [`Runner`]: plant values x, v, the feedback signals,
/// stuck; controller values the two valves.
fn generic(plant: &Fmu, controller: &Fmu, w: &Wiring) -> Runner {
    let n = w.plant_reals.len();
    let plant_side = Side::new(
        plant.f,
        plant.c,
        n + 1,
        vec![
            Batch::new(Kind::Real, w.plant_reals.clone(), (0..n).collect()),
            Batch::new(Kind::Boolean, w.plant_stuck.clone(), vec![n]),
        ],
        vec![Batch::new(Kind::Boolean, w.plant_valves.clone(), vec![0, 1])],
    );
    let controller_side = Side::new(
        controller.f,
        controller.c,
        2,
        vec![Batch::new(Kind::Boolean, w.controller_valves.clone(), vec![0, 1])],
        vec![Batch::new(Kind::Real, w.feedback.clone(), (2..2 + w.feedback.len()).collect())],
    );
    Runner::new([plant_side, controller_side], Coupling::Jacobi, vec![(0, 0), (0, 1), (0, n)])
        .unwrap_or_else(|e| fail(&e))
}

fn parameters(grouped: &[(Kind, Vec<u32>, Vec<f64>)]) -> Vec<Parameters<'_>> {
    grouped.iter().map(|(kind, vrs, values)| Parameters { kind: *kind, vrs, values }).collect()
}

/// One run on the generic runner; returns the last piston.x.
fn run_generic(
    runner: &mut Runner,
    plant: &Fmu,
    controller: &Fmu,
    data: &mut [f64],
    steps: usize,
    h: f64,
    reset: bool,
) -> f64 {
    let grouped = |fmu: &Fmu| -> Vec<(Kind, Vec<u32>, Vec<f64>)> {
        let mut out: Vec<(Kind, Vec<u32>, Vec<f64>)> = Vec::new();
        for &(kind, vr, value) in &fmu.params {
            let kind = match kind {
                'r' => Kind::Real,
                'i' => Kind::Integer,
                _ => Kind::Boolean,
            };
            match out.iter_mut().find(|(k, _, _)| *k == kind) {
                Some((_, vrs, values)) => {
                    vrs.push(vr);
                    values.push(value);
                }
                None => out.push((kind, vec![vr], vec![value])),
            }
        }
        out
    };
    let (p, c) = (grouped(plant), grouped(controller));
    let (pp, cp) = (parameters(&p), parameters(&c));
    let h_ns = (h * 1e9).round() as i64;
    let mut record = Record { data, rows: steps + 1 };
    // SAFETY: live instances of the loaded libraries, in the states these calls need.
    unsafe {
        runner.init([&pp, &cp], reset, Some(&mut record)).unwrap_or_else(|e| fail(&format!("{e:?}")));
        runner.steps(0, steps as i64, h, h_ns, Some(&mut record)).unwrap_or_else(|e| fail(&format!("{e:?}")));
    }
    record.data[steps]
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let host = Host::new();
    let (mut plant, mut controller) = (None, None);
    let (mut step, mut steps, mut runs) = (0.0, 0usize, 1usize);
    let mut w = Wiring::default();
    let mut replay: Vec<[i32; 2]> = Vec::new();
    let mut through_runner = false;
    let mut params: Vec<(String, char, fmi2ValueReference, f64)> = Vec::new();
    let mut i = 0;
    let next = |i: &mut usize| -> String {
        *i += 1;
        args.get(*i).cloned().unwrap_or_else(|| fail(&format!("{} needs a value", args[*i - 1])))
    };
    while i < args.len() {
        match args[i].as_str() {
            "--plant" => plant = Some(load(&next(&mut i), &next(&mut i), &next(&mut i), "plant", &host)),
            "--controller" => controller = Some(load(&next(&mut i), &next(&mut i), &next(&mut i), "controller", &host)),
            "--step" => step = next(&mut i).parse().unwrap_or_else(|_| fail("bad --step")),
            "--steps" => steps = next(&mut i).parse().unwrap_or_else(|_| fail("bad --steps")),
            "--runs" => runs = next(&mut i).parse().unwrap_or_else(|_| fail("bad --runs")),
            "--plant-reals" => w.plant_reals = list(&next(&mut i)),
            "--plant-stuck" => w.plant_stuck = list(&next(&mut i)),
            "--feedback" => w.feedback = list(&next(&mut i)),
            "--controller-valves" => w.controller_valves = list(&next(&mut i)),
            "--plant-valves" => w.plant_valves = list(&next(&mut i)),
            "--runner" => through_runner = true,
            "--replay" => {
                let text = std::fs::read_to_string(next(&mut i)).unwrap_or_else(|e| fail(&e.to_string()));
                replay = text
                    .lines()
                    .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
                    .map(|l| {
                        let mut it = l.split_whitespace().map(|v| i32::from(v == "1"));
                        [it.next().unwrap_or(0), it.next().unwrap_or(0)]
                    })
                    .collect();
            }
            "--param" => {
                let text = next(&mut i);
                let (target, value) = text.split_once('=').unwrap_or_else(|| fail(&format!("bad --param {text}")));
                let mut parts = target.split(':');
                let (side, kind, vr) = (parts.next(), parts.next(), parts.next());
                let (Some(side), Some(kind), Some(vr)) = (side, kind, vr) else { fail(&format!("bad --param {text}")) };
                let vr = vr.parse().unwrap_or_else(|_| fail(&format!("bad --param {text}")));
                let value = if value == "true" {
                    1.0
                } else if value == "false" {
                    0.0
                } else {
                    value.parse().unwrap_or_else(|_| fail(&format!("bad --param {text}")))
                };
                params.push((side.to_string(), kind.chars().next().unwrap_or('r'), vr, value));
            }
            other => fail(&format!("unknown option {other}")),
        }
        i += 1;
    }
    let mut plant = plant.unwrap_or_else(|| fail("--plant is required"));
    for (side, kind, vr, value) in params {
        let fmu = if side == "plant" {
            &mut plant
        } else {
            controller.as_mut().unwrap_or_else(|| fail("a controller parameter without --controller"))
        };
        fmu.params.push((kind, vr, value));
    }
    if w.plant_reals.len() < 2 + w.feedback.len() || w.plant_stuck.len() != 1 || w.plant_valves.len() != 2 {
        fail("--plant-reals needs x, v and the feedback signals, --plant-stuck one reference, --plant-valves two");
    }
    if controller.is_some() && w.controller_valves.len() != 2 {
        fail("--controller-valves needs two references");
    }
    if controller.is_none() && replay.len() < steps {
        fail("the plant alone needs --replay with at least --steps lines");
    }
    let mut s = Signals { reals: vec![0.0; w.plant_reals.len()], stuck: [0], valves: [0, 0] };
    let mut rec = [vec![0.0; steps], vec![0.0; steps], vec![0.0; steps]];
    let (mut times, mut cpu) = (Vec::with_capacity(runs), Vec::with_capacity(runs));
    let mut final_x = 0.0;
    let mut runner = match (&controller, through_runner) {
        (Some(c), true) => Some(generic(&plant, c, &w)),
        (None, true) => fail("--runner needs --controller"),
        _ => None,
    };
    let mut data = vec![0.0; 3 * (steps + 1)];
    for r in 0..runs {
        let (t0, c0) = (Instant::now(), thread_cpu_ns());
        final_x = match (runner.as_mut(), controller.as_ref()) {
            (Some(runner), Some(c)) => run_generic(runner, &plant, c, &mut data, steps, step, r > 0),
            // SAFETY: live instances of the loaded libraries, in the states these calls need.
            _ => unsafe { run(&plant, controller.as_ref(), &w, &mut s, &mut rec, steps, step, r > 0, &replay) },
        };
        times.push(t0.elapsed().as_nanos() as f64);
        cpu.push(thread_cpu_ns() - c0);
    }
    let fastest = times.iter().copied().fold(f64::INFINITY, f64::min);
    println!("median-ns-per-run {:.0}", median(times));
    println!("min-ns-per-run {fastest:.0}");
    println!("median-cpu-ns-per-run {:.0}", median(cpu));
    println!("final-x {:016x}", final_x.to_bits());
}
