//! The FMUs as an independent importer (rust-fmi with its own XML schema) sees them:
//! the archives unpack and their modelDescription.xml parses, the capability flags match
//! what the binaries do, the GUID checks out at instantiation (and a wrong one is
//! refused), every Real output is finite at initialization, and the calls report the
//! FMI 2.0 version and types platform. (fmi-schema parses strictly: an unknown attribute
//! or element in modelDescription.xml fails the import.)

use std::ffi::CString;
use std::ptr;

use conformance::fmi::fmi2::binding;
use conformance::fmi::fmi2::instance::{CoSimulation, Common};
use conformance::fmi::fmi2::schema::{Causality, ScalarVariableElement};
use conformance::fmi::fmi2::CallbackFunctions;
use conformance::fmi::traits::FmiImport;
use conformance::{fmus, take_messages, Fmu};

#[test]
fn model_descriptions_parse_and_match_the_binaries() {
    let f = fmus();
    eprintln!("FMUs from {}", f.source);
    for (import, id, outputs) in [(&f.plant, "PneumaticActuator", 17usize), (&f.controller, "DualModeController", 6)] {
        let md = import.model_description();
        assert_eq!(md.fmi_version, "2.0");
        assert!(md.guid.starts_with('{') && md.guid.len() == 38, "GUID {}", md.guid);
        let cs = md.co_simulation.as_ref().expect("a Co-Simulation FMU");
        assert_eq!(cs.model_identifier, id);
        assert!(md.model_exchange.is_none());
        assert_eq!(cs.can_get_and_set_fmu_state, Some(true));
        assert_eq!(cs.can_serialize_fmu_state, Some(true));
        assert_ne!(cs.can_handle_variable_communication_step_size, Some(false));
        assert_ne!(cs.provides_directional_derivative, Some(true));
        let vars = &md.model_variables.variables;
        let n_out = vars.iter().filter(|v| v.causality == Causality::Output).count();
        assert_eq!(n_out, outputs, "{id} outputs");
        // value references are unique
        let mut vrs: Vec<u32> = vars.iter().map(|v| v.value_reference).collect();
        vrs.sort();
        vrs.dedup();
        assert_eq!(vrs.len(), vars.len(), "{id}: duplicate value references");
        // ModelStructure lists every output
        assert_eq!(md.model_structure.outputs.unknowns.len(), n_out, "{id}: ModelStructure/Outputs");

        let mut fmu = Fmu::new(import, &format!("importer.{id}"));
        assert_eq!(fmu.inst.get_version(), "2.0");
        assert_eq!(fmu.inst.get_types_platform(), "default");
        fmu.initialize(0.0).unwrap();
        for v in
            vars.iter().filter(|v| v.causality == Causality::Output && matches!(v.elem, ScalarVariableElement::Real(_)))
        {
            let x = fmu.real(&v.name);
            assert!(x.is_finite(), "{id}: {} = {x} after initialization", v.name);
        }
        let _ = take_messages(&format!("importer.{id}"));
        fmu.step(0.0, 1e-3).unwrap();
        assert!((fmu.inst.last_successful_time().unwrap() - 1e-3).abs() < 1e-15);
        assert!(!fmu.inst.terminated().unwrap());
    }
}

#[test]
fn wrong_interface_or_guid_is_refused_through_the_importer() {
    // rust-fmi instantiates with the GUID of the parsed XML; a Model Exchange instance is
    // not offered by the XML and is refused by the importer before the binary is called.
    let f = fmus();
    assert!(f.plant.instantiate_me("importer.me", false, false).is_err());
    assert!(f.controller.instantiate_me("importer.me", false, false).is_err());
    // Through rust-fmi's raw bindings: each binary refuses the other's GUID, a made-up one
    // and Model Exchange, each with a message through rust-fmi's C variadic logger.
    let callbacks = CallbackFunctions::default();
    for (import, other) in [(&f.plant, &f.controller), (&f.controller, &f.plant)] {
        let id = &import.model_description().co_simulation.as_ref().unwrap().model_identifier;
        let lib = import.archive_path().join(import.shared_lib_path(id).unwrap());
        let binding = unsafe { binding::Fmi2Binding::new(&lib) }.expect("dlopen");
        let name = CString::new(format!("importer.raw.{id}")).unwrap();
        let own = CString::new(import.model_description().guid.as_str()).unwrap();
        let foreign = CString::new(other.model_description().guid.as_str()).unwrap();
        let made_up = CString::new("{12345678-1234-1234-1234-123456789abc}").unwrap();
        for (guid, kind, needle) in [
            (&foreign, binding::fmi2Type_fmi2CoSimulation, "does not match"),
            (&made_up, binding::fmi2Type_fmi2CoSimulation, "does not match"),
            (&own, binding::fmi2Type_fmi2ModelExchange, "Co-Simulation FMU only"),
        ] {
            let c = unsafe {
                binding.fmi2Instantiate(
                    name.as_ptr(),
                    kind,
                    guid.as_ptr(),
                    ptr::null(),
                    &callbacks as *const CallbackFunctions as *const _,
                    0,
                    0,
                )
            };
            assert!(c.is_null(), "{id} accepted {guid:?} / type {kind}");
            let log = take_messages(name.to_str().unwrap());
            assert!(log.iter().any(|m| m.level == log::Level::Error && m.text.contains(needle)), "{id}: {log:?}");
        }
        let c = unsafe {
            binding.fmi2Instantiate(
                name.as_ptr(),
                binding::fmi2Type_fmi2CoSimulation,
                own.as_ptr(),
                ptr::null(),
                &callbacks as *const CallbackFunctions as *const _,
                0,
                0,
            )
        };
        assert!(!c.is_null(), "{id} refused its own GUID");
        unsafe { binding.fmi2FreeInstance(c) };
    }
}
