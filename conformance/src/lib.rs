//! Run-time conformance tests of the two built FMUs through an importer that shares no
//! code with them: rust-fmi (`fmi` 0.8) unpacks the `.fmu`, parses `modelDescription.xml`
//! with its own schema (fmi-schema), checks the GUID, dlopens the shared library and
//! calls the C API with a C variadic logger (FMI 2.0), or the FMI 3.0 `.fmu` with its FMI
//! 3.0 schema and functions ([`fmus3`], [`Fmu3`]). Both FMUs are loaded into one process.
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
use fmi::fmi3::import::Fmi3Import;
use fmi::fmi3::instance::InstanceCS as InstanceCS3;
use fmi::fmi3::{CoSimulation as CoSimulation3, Common as Common3, Fmi3Model, GetSet};
use fmi::traits::FmiImport;

mod logging;
pub use logging::{init_logging, take_messages, Message};

// ---------------------------------------------------------------------------------------
// Locating, building and importing the FMUs

/// The two imported FMUs.
pub struct Fmus {
    pub plant: Fmi2Import,
    pub controller: Fmi2Import,
    /// Where the `.fmu` files came from.
    pub source: String,
    /// The directory of the FMI 2.0 pair (the FMI 3.0 pair is in `fmi3/` below it).
    dir: String,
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

fn import<I: FmiImport>(path: &Path) -> I {
    static CLEANUP: OnceLock<()> = OnceLock::new();
    CLEANUP.get_or_init(|| unsafe {
        atexit(remove_unpacked);
    });
    let imported =
        fmi::import::from_path::<I>(path).unwrap_or_else(|e| panic!("rust-fmi cannot import {}: {e}", path.display()));
    UNPACKED.lock().unwrap_or_else(|p| p.into_inner()).push(imported.archive_path().to_path_buf());
    imported
}

/// The two FMI 3.0 FMUs, imported by rust-fmi's FMI 3.0 importer.
pub struct Fmus3 {
    pub plant: Fmi3Import,
    pub controller: Fmi3Import,
}

/// The FMI 3.0 pair beside the FMI 2.0 pair [`fmus`] packs or reads (`fmi3/`), imported
/// once per process.
///
/// rust-fmi 0.8's FMI 3.0 schema (strict about attributes) departs from fmi3*.xsd in two
/// places the FMUs' valid descriptions meet: it spells `BaseUnit`'s `A` and `K` in lower
/// case, refusing the kelvin's `K="1"`, and its `Float64` variable has no `unit` and
/// `displayUnit` (fmi3Variable.xsd has both). So it imports a copy whose
/// modelDescription.xml has those two respelled and the variables' units left to their
/// declared types (which carry the same unit), all else (the binaries, every other line
/// of the description) as packed.
pub fn fmus3() -> &'static Fmus3 {
    static FMUS: OnceLock<Fmus3> = OnceLock::new();
    FMUS.get_or_init(|| {
        let dir = PathBuf::from(&fmus().dir).join("fmi3");
        let copy = |name: &str| {
            let respelled = std::env::temp_dir().join(format!("conformance-fmi3-{}-{name}", std::process::id()));
            respell_base_units(&dir.join(name), &respelled);
            let imported = import(&respelled);
            let _ = std::fs::remove_file(&respelled);
            imported
        };
        Fmus3 { plant: copy("PneumaticActuator.fmu"), controller: copy("DualModeController.fmu") }
    })
}

/// Writes `to`, a copy of the archive `from` whose modelDescription.xml is as rust-fmi's
/// FMI 3.0 schema expects it (see [`fmus3`]).
fn respell_base_units(from: &Path, to: &Path) {
    use std::io::{Read, Write};
    let mut archive = zip::ZipArchive::new(std::fs::File::open(from).unwrap()).unwrap();
    let mut out = zip::ZipWriter::new(std::fs::File::create(to).unwrap());
    for i in 0..archive.len() {
        let mut entry = archive.by_index(i).unwrap();
        let name = entry.name().to_string();
        let mut bytes = Vec::new();
        entry.read_to_end(&mut bytes).unwrap();
        if name == "modelDescription.xml" {
            let xml = String::from_utf8(bytes).unwrap();
            let respelled: Vec<String> = xml
                .lines()
                .map(|l| {
                    let t = l.trim_start();
                    if t.starts_with("<BaseUnit") {
                        l.replace(" K=", " k=").replace(" A=", " a=")
                    } else if t.starts_with("<Float64 ") {
                        without_attributes(l, &["unit", "displayUnit"])
                    } else {
                        l.to_string()
                    }
                })
                .collect();
            bytes = (respelled.join("\n") + "\n").into_bytes();
        }
        out.start_file(name, zip::write::SimpleFileOptions::default()).unwrap();
        out.write_all(&bytes).unwrap();
    }
    out.finish().unwrap();
}

/// `line` without the attributes `names` (` name="..."`).
fn without_attributes(line: &str, names: &[&str]) -> String {
    let mut out = line.to_string();
    for name in names {
        let key = format!(" {name}=\"");
        if let Some(at) = out.find(&key) {
            let end = out[at + key.len()..].find('"').expect("a closing quote") + at + key.len() + 1;
            out.replace_range(at..end, "");
        }
    }
    out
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
                dir: dir.display().to_string(),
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
                dir: dist.display().to_string(),
            };
        }
        let out = std::env::temp_dir().join(format!("conformance-fmus-{}", std::process::id()));
        std::fs::create_dir_all(&out).unwrap();
        for (pack, lib) in [
            ("pack-pneumatic-actuator", "libpneumatic_actuator.so"),
            ("pack-dual-mode-controller", "libdual_mode_controller.so"),
        ] {
            for (version, dir) in [("2", out.clone()), ("3", out.join("fmi3"))] {
                let status = Command::new(release.join(pack))
                    .args(["--fmi-version", version])
                    .arg(release.join(lib))
                    .arg(&dir)
                    .status()
                    .expect("run the pack binary");
                assert!(status.success(), "{pack} --fmi-version {version} failed");
            }
        }
        // the FMI 3.0 pair is imported (unpacked) when first asked for ([`fmus3`]); the
        // directory goes at exit with the importer's unpacked copies
        UNPACKED.lock().unwrap_or_else(|p| p.into_inner()).push(out.clone());
        Fmus {
            plant: import(&out.join("PneumaticActuator.fmu")),
            controller: import(&out.join("DualModeController.fmu")),
            source: format!("{} (packed from {})", out.display(), release.display()),
            dir: out.display().to_string(),
        }
    })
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

/// What the closed loop needs of an instance, through FMI 2.0's functions ([`Fmu`]) or
/// FMI 3.0's ([`Fmu3`]); errors carry the FMU's messages.
pub trait Slave {
    fn name(&self) -> &str;
    fn vr(&self, name: &str) -> u32;
    fn set_real(&mut self, name: &str, v: f64) -> Result<(), String>;
    fn set_integer(&mut self, name: &str, v: i32) -> Result<(), String>;
    fn set_boolean(&mut self, name: &str, v: bool) -> Result<(), String>;
    fn real(&mut self, name: &str) -> f64;
    fn integer(&mut self, name: &str) -> i32;
    fn boolean(&mut self, name: &str) -> bool;
    fn set_reals(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), String>;
    fn get_reals(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), String>;
    fn set_booleans(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), String>;
    fn get_booleans(&mut self, vrs: &[u32], values: &mut [bool]) -> Result<(), String>;
    /// Into initialization mode at `start`, and out of it.
    fn initialize(&mut self, start: f64) -> Result<(), String>;
    fn step(&mut self, t: f64, h: f64) -> Result<(), String>;
    fn reset(&mut self) -> Result<(), String>;
}

fn failed<E: std::fmt::Debug>(name: &str, what: &str, e: E) -> String {
    format!("{name}: {what}: {e:?} {:?}", take_messages(name).into_iter().map(|m| m.text).collect::<Vec<_>>())
}

impl Slave for Fmu {
    fn name(&self) -> &str {
        &self.name
    }
    fn vr(&self, name: &str) -> u32 {
        Fmu::vr(self, name)
    }
    fn set_real(&mut self, name: &str, v: f64) -> Result<(), String> {
        Fmu::set_real(self, name, v).map_err(|e| failed(&self.name, name, e))
    }
    fn set_integer(&mut self, name: &str, v: i32) -> Result<(), String> {
        Fmu::set_integer(self, name, v).map_err(|e| failed(&self.name, name, e))
    }
    fn set_boolean(&mut self, name: &str, v: bool) -> Result<(), String> {
        Fmu::set_boolean(self, name, v).map_err(|e| failed(&self.name, name, e))
    }
    fn real(&mut self, name: &str) -> f64 {
        Fmu::real(self, name)
    }
    fn integer(&mut self, name: &str) -> i32 {
        Fmu::integer(self, name)
    }
    fn boolean(&mut self, name: &str) -> bool {
        Fmu::boolean(self, name)
    }
    fn set_reals(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), String> {
        self.inst.set_real(vrs, values).map(|_| ()).map_err(|e| failed(&self.name, "set", e))
    }
    fn get_reals(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), String> {
        self.inst.get_real(vrs, values).map(|_| ()).map_err(|e| failed(&self.name, "get", e))
    }
    fn set_booleans(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), String> {
        let ints: Vec<i32> = values.iter().map(|b| *b as i32).collect();
        self.inst.set_boolean(vrs, &ints).map(|_| ()).map_err(|e| failed(&self.name, "set", e))
    }
    fn get_booleans(&mut self, vrs: &[u32], values: &mut [bool]) -> Result<(), String> {
        let mut ints = vec![0; values.len()];
        self.inst.get_boolean(vrs, &mut ints).map_err(|e| failed(&self.name, "get", e))?;
        values.iter_mut().zip(ints).for_each(|(b, i)| *b = i != 0);
        Ok(())
    }
    fn initialize(&mut self, start: f64) -> Result<(), String> {
        Fmu::initialize(self, start).map_err(|e| failed(&self.name, "initialization", e))
    }
    fn step(&mut self, t: f64, h: f64) -> Result<(), String> {
        Fmu::step(self, t, h).map_err(|e| failed(&self.name, &format!("doStep at t = {t}"), e))
    }
    fn reset(&mut self) -> Result<(), String> {
        Common::reset(&mut self.inst).map(|_| ()).map_err(|e| failed(&self.name, "reset", e))
    }
}

/// An FMI 3.0 Co-Simulation instance (rust-fmi's FMI 3.0 importer) with name -> value
/// reference lookup from its own parse of modelDescription.xml.
pub struct Fmu3 {
    pub name: String,
    pub inst: InstanceCS3,
    vrs: HashMap<String, u32>,
}

impl Fmu3 {
    pub fn new(import: &Fmi3Import, name: &str) -> Fmu3 {
        let inst = import
            .instantiate_cs(name, false, true, false, false, &[])
            .unwrap_or_else(|e| panic!("instantiate {name}: {e} {:?}", take_messages(name)));
        let vrs = import
            .model_description()
            .model_variables
            .iter_abstract()
            .map(|v| (v.name().to_string(), v.value_reference()))
            .collect();
        let mut fmu = Fmu3 { name: name.to_string(), inst, vrs };
        // FMI 3.0 logs nothing while logging is off: the errors only (what FMI 2.0 sends)
        fmu.inst.set_debug_logging(false, &[]).ok().expect("logging off");
        fmu.inst.set_debug_logging(true, &["logStatusError", "logStatusFatal"]).ok().expect("errors on");
        fmu
    }
}

impl Slave for Fmu3 {
    fn name(&self) -> &str {
        &self.name
    }
    fn vr(&self, name: &str) -> u32 {
        *self.vrs.get(name).unwrap_or_else(|| panic!("{}: no variable {name}", self.name))
    }
    fn set_real(&mut self, name: &str, v: f64) -> Result<(), String> {
        let vr = self.vr(name);
        self.set_reals(&[vr], &[v])
    }
    fn set_integer(&mut self, name: &str, v: i32) -> Result<(), String> {
        let vr = self.vr(name);
        self.inst.set_int32(&[vr], &[v]).map(|_| ()).map_err(|e| failed(&self.name, name, e))
    }
    fn set_boolean(&mut self, name: &str, v: bool) -> Result<(), String> {
        let vr = self.vr(name);
        self.set_booleans(&[vr], &[v])
    }
    fn real(&mut self, name: &str) -> f64 {
        let mut v = [f64::NAN];
        let vr = self.vr(name);
        self.get_reals(&[vr], &mut v).unwrap_or_else(|e| panic!("{e}"));
        v[0]
    }
    fn integer(&mut self, name: &str) -> i32 {
        let mut v = [0];
        let vr = self.vr(name);
        self.inst.get_int32(&[vr], &mut v).map_err(|e| failed(&self.name, name, e)).unwrap_or_else(|e| panic!("{e}"));
        v[0]
    }
    fn boolean(&mut self, name: &str) -> bool {
        let mut v = [false];
        let vr = self.vr(name);
        self.get_booleans(&[vr], &mut v).unwrap_or_else(|e| panic!("{e}"));
        v[0]
    }
    fn set_reals(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), String> {
        self.inst.set_float64(vrs, values).map(|_| ()).map_err(|e| failed(&self.name, "set", e))
    }
    fn get_reals(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), String> {
        self.inst.get_float64(vrs, values).map(|_| ()).map_err(|e| failed(&self.name, "get", e))
    }
    fn set_booleans(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), String> {
        self.inst.set_boolean(vrs, values).map(|_| ()).map_err(|e| failed(&self.name, "set", e))
    }
    fn get_booleans(&mut self, vrs: &[u32], values: &mut [bool]) -> Result<(), String> {
        self.inst.get_boolean(vrs, values).map(|_| ()).map_err(|e| failed(&self.name, "get", e))
    }
    fn initialize(&mut self, start: f64) -> Result<(), String> {
        Common3::enter_initialization_mode(&mut self.inst, None, start, None)
            .map_err(|e| failed(&self.name, "enter initialization", e))?;
        Common3::exit_initialization_mode(&mut self.inst).map(|_| ()).map_err(|e| failed(&self.name, "exit", e))
    }
    fn step(&mut self, t: f64, h: f64) -> Result<(), String> {
        let (mut event, mut terminate, mut early, mut reached) = (true, true, true, f64::NAN);
        CoSimulation3::do_step(&mut self.inst, t, h, true, &mut event, &mut terminate, &mut early, &mut reached)
            .map_err(|e| failed(&self.name, &format!("doStep at t = {t}"), e))?;
        if event || terminate || early || reached != t + h {
            return Err(format!(
                "{}: doStep(t = {t}, h = {h}) reported eventHandlingNeeded {event}, terminateSimulation {terminate}, earlyReturn {early}, lastSuccessfulTime {reached}",
                self.name
            ));
        }
        Ok(())
    }
    fn reset(&mut self) -> Result<(), String> {
        Common3::reset(&mut self.inst).map(|_| ()).map_err(|e| failed(&self.name, "reset", e))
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

/// One plant and one controller coupled at step `h`, through FMI 2.0 ([`Fmu`], the
/// default) or FMI 3.0 ([`Fmu3`]).
pub struct Loop<S: Slave = Fmu> {
    pub plant: S,
    pub controller: S,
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

impl Loop<Fmu> {
    /// Instantiates both FMUs under `name`, applies `setup` and initializes at `start`.
    pub fn new(fmus: &Fmus, name: &str, setup: &Setup, start: f64, h: f64) -> Result<Loop, String> {
        let plant = Fmu::new(&fmus.plant, &format!("{name}.plant"));
        let controller = Fmu::new(&fmus.controller, &format!("{name}.controller"));
        Loop::of(plant, controller, setup, start, h)
    }
}

impl Loop<Fmu3> {
    /// As [`Loop::new`], for the FMI 3.0 pair.
    pub fn new3(fmus: &Fmus3, name: &str, setup: &Setup, start: f64, h: f64) -> Result<Loop<Fmu3>, String> {
        let plant = Fmu3::new(&fmus.plant, &format!("{name}.plant"));
        let controller = Fmu3::new(&fmus.controller, &format!("{name}.controller"));
        Loop::of(plant, controller, setup, start, h)
    }
}

impl<S: Slave> Loop<S> {
    fn of(plant: S, controller: S, setup: &Setup, start: f64, h: f64) -> Result<Loop<S>, String> {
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
        for (n, v) in &setup.plant {
            self.plant.set_real(n, *v).map_err(|e| format!("plant {n} = {v}: {e}"))?;
        }
        for (n, v) in &setup.controller_real {
            self.controller.set_real(n, *v).map_err(|e| format!("controller {n} = {v}: {e}"))?;
        }
        for (n, v) in &setup.controller_integer {
            self.controller.set_integer(n, *v).map_err(|e| format!("controller {n} = {v}: {e}"))?;
        }
        for (n, v) in &setup.controller_boolean {
            self.controller.set_boolean(n, *v).map_err(|e| format!("controller {n} = {v}: {e}"))?;
        }
        self.plant.initialize(start)?;
        self.controller.initialize(start)?;
        self.k = 0;
        self.start = start;
        Ok(())
    }

    /// Reset of both (fmi2Reset, fmi3Reset), then `initialize` again.
    pub fn reset(&mut self, setup: &Setup) -> Result<(), String> {
        self.plant.reset()?;
        self.controller.reset()?;
        self.initialize(setup, self.start)
    }

    pub fn time(&self) -> f64 {
        self.start + self.k as f64 * self.h
    }

    pub fn set_target(&mut self, x: f64) -> Result<(), String> {
        let target = self.wiring.target;
        self.controller.set_reals(&[target], &[x])
    }

    /// One communication step; returns the plant's valve inputs after it.
    pub fn step(&mut self) -> Result<(), String> {
        let t = self.time();
        let w = &self.wiring;
        let mut y = [0.0; 4];
        self.plant.get_reals(&w.plant_out, &mut y)?;
        self.controller.set_reals(&w.controller_in, &y)?;
        self.controller.step(t, self.h)?;
        let mut valves = [false; 2];
        self.controller.get_booleans(&w.controller_valves, &mut valves)?;
        self.plant.set_booleans(&w.plant_valves, &valves)?;
        self.plant.step(t, self.h)?;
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
