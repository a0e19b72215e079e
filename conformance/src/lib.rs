//! Run-time conformance tests of the two built FMUs through an importer that shares no
//! code with them: rust-fmi (`fmi` 0.8) unpacks the `.fmu`, parses `modelDescription.xml`
//! with its own schema (fmi-schema), checks the GUID, dlopens the shared library and
//! calls the C API with a C variadic logger. Both FMUs are loaded into one process, which
//! the FMU crates' own tests cannot do (their rlibs export the same `fmi2*` symbols).
//!
//! [`fmus`] builds the release libraries (`cargo build --release -p plant-fmu -p
//! controller-fmu`, a no-op when they are up to date), packs them with the crates' own
//! pack binaries into a temporary directory and imports them, so the tests always see the
//! current sources. `CONFORMANCE_FMU_DIR=dist` uses ready `.fmu` files instead.
//!
//! [`Loop`] couples a plant and a controller instance at a fixed communication step:
//! read the plant's measured outputs, set the controller's inputs, step the controller,
//! pass its valve commands to the plant, step the plant.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::{Mutex, OnceLock};

pub use fmi;
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::traits::FmiImport;

// ---------------------------------------------------------------------------------------
// Locating, building and importing the FMUs

/// The two imported FMUs.
pub struct Fmus {
    pub plant: Fmi2Import,
    pub controller: Fmi2Import,
    /// Where the `.fmu` files came from.
    pub source: String,
}

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap().to_path_buf()
}

fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR").map(PathBuf::from).unwrap_or_else(|| workspace_root().join("target"))
}

/// Directories rust-fmi unpacked the FMUs into. Its `TempDir`s live in a static that is
/// never dropped, so they are removed when the process exits.
static UNPACKED: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

extern "C" {
    fn atexit(callback: extern "C" fn()) -> std::os::raw::c_int;
}

extern "C" fn remove_unpacked() {
    for dir in UNPACKED.lock().unwrap_or_else(|p| p.into_inner()).drain(..) {
        let _ = std::fs::remove_dir_all(dir);
    }
}

fn import(path: &Path) -> Fmi2Import {
    static CLEANUP: OnceLock<()> = OnceLock::new();
    CLEANUP.get_or_init(|| unsafe {
        atexit(remove_unpacked);
    });
    let imported = fmi::import::from_path::<Fmi2Import>(path)
        .unwrap_or_else(|e| panic!("rust-fmi cannot import {}: {e}", path.display()));
    UNPACKED.lock().unwrap_or_else(|p| p.into_inner()).push(imported.archive_path().to_path_buf());
    imported
}

/// Builds (if needed), packs and imports both FMUs, once per process.
pub fn fmus() -> &'static Fmus {
    static FMUS: OnceLock<Fmus> = OnceLock::new();
    FMUS.get_or_init(|| {
        init_logging();
        if let Some(dir) = std::env::var_os("CONFORMANCE_FMU_DIR") {
            let dir = workspace_root().join(dir);
            return Fmus {
                plant: import(&dir.join("PneumaticActuator.fmu")),
                controller: import(&dir.join("DualModeController.fmu")),
                source: dir.display().to_string(),
            };
        }
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        let status = Command::new(&cargo)
            .args(["build", "--release", "--quiet"])
            .args(["-p", "plant-fmu", "-p", "controller-fmu", "-p", "pneumatic-actuator", "-p", "dual-mode-controller"])
            .current_dir(workspace_root())
            .status();
        let release = target_dir().join("release");
        let built = status.map(|s| s.success()).unwrap_or(false);
        if !built {
            let dist = workspace_root().join("dist");
            eprintln!("conformance: cargo build failed; using {}", dist.display());
            return Fmus {
                plant: import(&dist.join("PneumaticActuator.fmu")),
                controller: import(&dist.join("DualModeController.fmu")),
                source: dist.display().to_string(),
            };
        }
        let out = std::env::temp_dir().join(format!("conformance-fmus-{}", std::process::id()));
        std::fs::create_dir_all(&out).unwrap();
        for (pack, lib) in [
            ("pack-pneumatic-actuator", "libpneumatic_actuator.so"),
            ("pack-dual-mode-controller", "libdual_mode_controller.so"),
        ] {
            let status = Command::new(release.join(pack))
                .arg(release.join(lib))
                .arg(&out)
                .status()
                .expect("run the pack binary");
            assert!(status.success(), "{pack} failed");
        }
        let fmus = Fmus {
            plant: import(&out.join("PneumaticActuator.fmu")),
            controller: import(&out.join("DualModeController.fmu")),
            source: format!("{} (packed from {})", out.display(), release.display()),
        };
        // the importer unpacked them into its own temporary directories
        let _ = std::fs::remove_dir_all(&out);
        fmus
    })
}

// ---------------------------------------------------------------------------------------
// Log capture (rust-fmi's C logger forwards every FMU message to the `log` crate with
// module path "logger" and the instance name as target)

/// One message an FMU sent through the importer's logger.
#[derive(Clone, Debug)]
pub struct Message {
    pub instance: String,
    pub level: log::Level,
    pub text: String,
}

static MESSAGES: Mutex<Vec<Message>> = Mutex::new(Vec::new());

struct Capture;

impl log::Log for Capture {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }
    fn log(&self, record: &log::Record) {
        if record.module_path() == Some("logger") {
            MESSAGES.lock().unwrap_or_else(|p| p.into_inner()).push(Message {
                instance: record.target().to_string(),
                level: record.level(),
                text: record.args().to_string(),
            });
        }
    }
    fn flush(&self) {}
}

pub fn init_logging() {
    static ONCE: OnceLock<()> = OnceLock::new();
    ONCE.get_or_init(|| {
        if log::set_logger(&Capture).is_ok() {
            log::set_max_level(log::LevelFilter::Trace);
        }
    });
}

/// Removes and returns the messages of the instances whose name starts with `prefix`.
pub fn take_messages(prefix: &str) -> Vec<Message> {
    let mut all = MESSAGES.lock().unwrap_or_else(|p| p.into_inner());
    let (mine, rest): (Vec<_>, Vec<_>) = all.drain(..).partition(|m| m.instance.starts_with(prefix));
    *all = rest;
    mine
}

// ---------------------------------------------------------------------------------------
// Instances addressed by variable name

/// A Co-Simulation instance with name -> value reference lookup from the importer's own
/// parse of modelDescription.xml.
pub struct Fmu {
    pub name: String,
    pub inst: InstanceCS,
    vrs: HashMap<String, u32>,
}

impl Fmu {
    pub fn new(import: &Fmi2Import, name: &str) -> Fmu {
        let inst = import
            .instantiate_cs(name, false, false)
            .unwrap_or_else(|e| panic!("instantiate {name}: {e} {:?}", take_messages(name)));
        let vrs = import
            .model_description()
            .model_variables
            .variables
            .iter()
            .map(|v| (v.name.clone(), v.value_reference))
            .collect();
        Fmu { name: name.to_string(), inst, vrs }
    }

    pub fn vr(&self, name: &str) -> u32 {
        *self.vrs.get(name).unwrap_or_else(|| panic!("{}: no variable {name}", self.name))
    }

    /// Names of all variables.
    pub fn names(&self) -> Vec<String> {
        let mut names: Vec<_> = self.vrs.keys().cloned().collect();
        names.sort();
        names
    }

    fn check<T>(&self, what: &str, r: Result<T, fmi::fmi2::Fmi2Error>) -> T {
        r.unwrap_or_else(|e| panic!("{}: {what}: {e:?} {:?}", self.name, take_messages(&self.name)))
    }

    pub fn set_real(&mut self, name: &str, v: f64) -> Result<(), fmi::fmi2::Fmi2Error> {
        let vr = self.vr(name);
        self.inst.set_real(&[vr], &[v]).map(|_| ())
    }

    pub fn set_integer(&mut self, name: &str, v: i32) -> Result<(), fmi::fmi2::Fmi2Error> {
        let vr = self.vr(name);
        self.inst.set_integer(&[vr], &[v]).map(|_| ())
    }

    pub fn set_boolean(&mut self, name: &str, v: bool) -> Result<(), fmi::fmi2::Fmi2Error> {
        let vr = self.vr(name);
        self.inst.set_boolean(&[vr], &[v as i32]).map(|_| ())
    }

    pub fn real(&mut self, name: &str) -> f64 {
        let vr = self.vr(name);
        let mut v = [f64::NAN];
        let r = self.inst.get_real(&[vr], &mut v);
        self.check(name, r);
        v[0]
    }

    pub fn integer(&mut self, name: &str) -> i32 {
        let vr = self.vr(name);
        let mut v = [0];
        let r = self.inst.get_integer(&[vr], &mut v);
        self.check(name, r);
        v[0]
    }

    pub fn boolean(&mut self, name: &str) -> bool {
        let vr = self.vr(name);
        let mut v = [0];
        let r = self.inst.get_boolean(&[vr], &mut v);
        self.check(name, r);
        v[0] != 0
    }

    /// Setup + enter + exit initialization at `start`.
    pub fn initialize(&mut self, start: f64) -> Result<(), fmi::fmi2::Fmi2Error> {
        Common::setup_experiment(&mut self.inst, None, start, None)?;
        Common::enter_initialization_mode(&mut self.inst)?;
        Common::exit_initialization_mode(&mut self.inst).map(|_| ())
    }

    pub fn step(&mut self, t: f64, h: f64) -> Result<(), fmi::fmi2::Fmi2Error> {
        self.inst.do_step(t, h, true).map(|_| ())
    }
}

// ---------------------------------------------------------------------------------------
// The closed loop

/// Plant and controller parameters of one closed-loop run (names as in the model
/// descriptions); applied in the Instantiated state.
#[derive(Clone, Debug, Default)]
pub struct Setup {
    pub plant: Vec<(String, f64)>,
    pub controller_real: Vec<(String, f64)>,
    pub controller_integer: Vec<(String, i32)>,
    pub controller_boolean: Vec<(String, bool)>,
}

impl Setup {
    /// EXP12 of Table 5.1: the defaults (Table 4.2 plant, scheme 3, tau_c 32 ms,
    /// K_p 92e-9) without hold, 30 -> 130 mm.
    pub fn exp12() -> Setup {
        Setup {
            plant: vec![],
            controller_real: vec![
                ("Ksw".into(), 0.16),
                ("tau_c".into(), 0.032),
                ("Kp".into(), 92e-9),
                ("target.x".into(), 0.13),
            ],
            controller_integer: vec![("scheme".into(), 3)],
            controller_boolean: vec![("holdOnArrival".into(), false)],
        }
    }
}

/// Value references used every step.
struct Wiring {
    plant_out: [u32; 4],
    controller_in: [u32; 4],
    controller_valves: [u32; 2],
    plant_valves: [u32; 2],
    target: u32,
}

/// One plant and one controller coupled at step `h`.
pub struct Loop {
    pub plant: Fmu,
    pub controller: Fmu,
    pub h: f64,
    pub k: u64,
    pub start: f64,
    wiring: Wiring,
}

/// What a closed-loop step exposes, for traces and checks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    pub x: f64,
    pub v: f64,
    pub p1: f64,
    pub p2: f64,
    pub mode: i32,
    pub in_position: bool,
    pub valves: [bool; 2],
}

/// Reals of the plant recorded in a trace (bitwise comparisons).
pub const PLANT_TRACE: [&str; 12] = [
    "piston.x",
    "piston.v",
    "piston.a",
    "chamber1.p",
    "chamber2.p",
    "piston.F_friction",
    "chamber1.mdot",
    "chamber2.mdot",
    "supply.p",
    "sensor.x",
    "sensor.v",
    "sensor.p1",
];

impl Loop {
    /// Instantiates both FMUs under `name`, applies `setup` and initializes at `start`.
    pub fn new(fmus: &Fmus, name: &str, setup: &Setup, start: f64, h: f64) -> Result<Loop, String> {
        let plant = Fmu::new(&fmus.plant, &format!("{name}.plant"));
        let controller = Fmu::new(&fmus.controller, &format!("{name}.controller"));
        let wiring = Wiring {
            plant_out: ["sensor.x", "sensor.v", "sensor.p1", "sensor.p2"].map(|n| plant.vr(n)),
            controller_in: ["piston.x", "piston.v", "chamber1.p", "chamber2.p"].map(|n| controller.vr(n)),
            controller_valves: ["valve1.toExhaust", "valve2.toExhaust"].map(|n| controller.vr(n)),
            plant_valves: ["valve1.toExhaust", "valve2.toExhaust"].map(|n| plant.vr(n)),
            target: controller.vr("target.x"),
        };
        let mut l = Loop { plant, controller, h, k: 0, start, wiring };
        l.initialize(setup, start)?;
        Ok(l)
    }

    /// Applies `setup` (Instantiated state) and initializes both at `start`; an error
    /// names the refused parameter with the FMU's own message.
    pub fn initialize(&mut self, setup: &Setup, start: f64) -> Result<(), String> {
        let refuse = |who: &Fmu, what: &str| {
            format!("{what}: {:?}", take_messages(&who.name).into_iter().map(|m| m.text).collect::<Vec<_>>())
        };
        for (n, v) in &setup.plant {
            self.plant.set_real(n, *v).map_err(|_| refuse(&self.plant, &format!("plant {n} = {v}")))?;
        }
        for (n, v) in &setup.controller_real {
            self.controller.set_real(n, *v).map_err(|_| refuse(&self.controller, &format!("controller {n} = {v}")))?;
        }
        for (n, v) in &setup.controller_integer {
            self.controller
                .set_integer(n, *v)
                .map_err(|_| refuse(&self.controller, &format!("controller {n} = {v}")))?;
        }
        for (n, v) in &setup.controller_boolean {
            self.controller
                .set_boolean(n, *v)
                .map_err(|_| refuse(&self.controller, &format!("controller {n} = {v}")))?;
        }
        self.plant.initialize(start).map_err(|_| refuse(&self.plant, "plant initialization"))?;
        self.controller.initialize(start).map_err(|_| refuse(&self.controller, "controller initialization"))?;
        self.k = 0;
        self.start = start;
        Ok(())
    }

    /// fmi2Reset of both, then `initialize` again.
    pub fn reset(&mut self, setup: &Setup) -> Result<(), String> {
        Common::reset(&mut self.plant.inst).map_err(|e| format!("plant reset: {e:?}"))?;
        Common::reset(&mut self.controller.inst).map_err(|e| format!("controller reset: {e:?}"))?;
        self.initialize(setup, self.start)
    }

    pub fn time(&self) -> f64 {
        self.start + self.k as f64 * self.h
    }

    pub fn set_target(&mut self, x: f64) -> Result<(), String> {
        self.controller
            .inst
            .set_real(&[self.wiring.target], &[x])
            .map(|_| ())
            .map_err(|e| format!("target.x = {x}: {e:?}"))
    }

    /// One communication step; returns the plant's valve inputs after it.
    pub fn step(&mut self) -> Result<(), String> {
        let t = self.time();
        let w = &self.wiring;
        let mut y = [0.0; 4];
        self.plant.inst.get_real(&w.plant_out, &mut y).map_err(|e| format!("plant get at t = {t}: {e:?}"))?;
        self.controller
            .inst
            .set_real(&w.controller_in, &y)
            .map_err(|e| format!("controller set {y:?} at t = {t}: {e:?}"))?;
        self.controller
            .inst
            .do_step(t, self.h, true)
            .map_err(|e| format!("controller doStep at t = {t}: {e:?} {:?}", take_messages(&self.controller.name)))?;
        let mut valves = [0; 2];
        self.controller
            .inst
            .get_boolean(&w.controller_valves, &mut valves)
            .map_err(|e| format!("controller get at t = {t}: {e:?}"))?;
        self.plant
            .inst
            .set_boolean(&w.plant_valves, &valves)
            .map_err(|e| format!("plant set valves at t = {t}: {e:?}"))?;
        self.plant
            .inst
            .do_step(t, self.h, true)
            .map_err(|e| format!("plant doStep at t = {t}: {e:?} {:?}", take_messages(&self.plant.name)))?;
        self.k += 1;
        Ok(())
    }

    pub fn sample(&mut self) -> Sample {
        Sample {
            x: self.plant.real("piston.x"),
            v: self.plant.real("piston.v"),
            p1: self.plant.real("chamber1.p"),
            p2: self.plant.real("chamber2.p"),
            mode: self.controller.integer("mode"),
            in_position: self.controller.boolean("inPosition"),
            valves: [self.plant.boolean("valve1.toExhaust"), self.plant.boolean("valve2.toExhaust")],
        }
    }

    /// Bits of the traced plant reals and the controller's outputs.
    pub fn bits(&mut self) -> Vec<u64> {
        let mut out: Vec<u64> = PLANT_TRACE.iter().map(|n| self.plant.real(n).to_bits()).collect();
        out.push(self.controller.real("error").to_bits());
        out.push(self.controller.integer("mode") as u64);
        out.push(self.controller.integer("command") as u64);
        out.push(self.controller.boolean("inPosition") as u64);
        out.push(self.controller.boolean("valve1.toExhaust") as u64);
        out.push(self.controller.boolean("valve2.toExhaust") as u64);
        out
    }

    /// `n` steps, recording [`Loop::bits`] after each.
    pub fn run(&mut self, n: usize) -> Result<Vec<Vec<u64>>, String> {
        let mut trace = Vec::with_capacity(n);
        for _ in 0..n {
            self.step()?;
            trace.push(self.bits());
        }
        Ok(trace)
    }
}

/// Resident set size of this process in bytes (/proc/self/statm).
pub fn rss_bytes() -> u64 {
    let statm = std::fs::read_to_string("/proc/self/statm").unwrap_or_default();
    let pages: u64 = statm.split_whitespace().nth(1).and_then(|s| s.parse().ok()).unwrap_or(0);
    pages * 4096
}

/// Index of the first differing entry of two traces.
pub fn first_difference(a: &[Vec<u64>], b: &[Vec<u64>]) -> Option<(usize, usize)> {
    if a.len() != b.len() {
        return Some((a.len().min(b.len()), 0));
    }
    a.iter()
        .zip(b)
        .enumerate()
        .find_map(|(k, (x, y))| (x != y).then(|| (k, x.iter().zip(y).position(|(p, q)| p != q).unwrap_or(0))))
}
