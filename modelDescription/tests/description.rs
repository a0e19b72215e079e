//! Schema-relevant structure of the generated modelDescription.xml, GUID stability,
//! and the variable-table checks.

use model_description::*;

mod common;
use common::{attr, elements, sample};

#[test]
fn root_and_capabilities() {
    let xml = model_description_xml(&sample());
    assert!(xml.starts_with("<?xml version=\"1.0\" encoding=\"UTF-8\"?>"));
    let els = elements(&xml);
    let root = &els[0];
    assert_eq!(root.0, "fmiModelDescription");
    assert_eq!(attr(root, "fmiVersion"), Some("2.0"));
    assert_eq!(attr(root, "variableNamingConvention"), Some("structured"));
    assert_eq!(attr(root, "guid"), Some(guid(&sample()).as_str()));
    let cs = els.iter().find(|e| e.0 == "CoSimulation").expect("CoSimulation element");
    assert_eq!(attr(cs, "modelIdentifier"), Some("Sample"));
    assert_eq!(attr(cs, "canHandleVariableCommunicationStepSize"), Some("true"));
    assert_eq!(attr(cs, "canGetAndSetFMUstate"), Some("true"));
    assert_eq!(attr(cs, "canSerializeFMUstate"), Some("true"));
    assert_eq!(attr(cs, "canNotUseMemoryManagementFunctions"), Some("true"));
    assert_eq!(attr(cs, "providesDirectionalDerivative"), Some("false"));
    assert!(els.iter().all(|e| e.0 != "ModelExchange"));
    let order: Vec<&str> = els
        .iter()
        .map(|e| e.0.as_str())
        .filter(|n| {
            [
                "CoSimulation",
                "UnitDefinitions",
                "TypeDefinitions",
                "LogCategories",
                "DefaultExperiment",
                "ModelVariables",
                "ModelStructure",
            ]
            .contains(n)
        })
        .collect();
    assert_eq!(
        order,
        [
            "CoSimulation",
            "UnitDefinitions",
            "TypeDefinitions",
            "LogCategories",
            "DefaultExperiment",
            "ModelVariables",
            "ModelStructure"
        ]
    );
    let de = els.iter().find(|e| e.0 == "DefaultExperiment").unwrap();
    assert_eq!(attr(de, "stepSize"), Some("0.001"));
}

#[test]
fn units_types_and_display_units() {
    let els = elements(&model_description_xml(&sample()));
    let units: Vec<&str> = els.iter().filter(|e| e.0 == "Unit").map(|e| attr(e, "name").unwrap()).collect();
    assert_eq!(units.len(), 3, "only the units variables use: {units:?}");
    for u in ["m", "Pa", "kg"] {
        assert!(units.contains(&u), "{u} missing");
    }
    let pa = els.iter().position(|e| e.0 == "Unit" && attr(e, "name") == Some("Pa")).unwrap();
    assert_eq!(els[pa + 1].0, "BaseUnit");
    assert_eq!(
        (attr(&els[pa + 1], "kg"), attr(&els[pa + 1], "m"), attr(&els[pa + 1], "s")),
        (Some("1"), Some("-1"), Some("-2"))
    );
    assert_eq!(els[pa + 2].0, "DisplayUnit");
    assert_eq!(attr(&els[pa + 2], "name"), Some("bar"));
    assert_eq!(attr(&els[pa + 2], "factor").unwrap().parse::<f64>().unwrap(), 1e-5);
    // every declaredType and unit used by a variable is defined
    let types: Vec<&str> = els.iter().filter(|e| e.0 == "SimpleType").map(|e| attr(e, "name").unwrap()).collect();
    for e in els.iter().filter(|e| e.0 == "Real") {
        if let Some(t) = attr(e, "declaredType") {
            assert!(types.contains(&t), "declaredType {t} undefined");
        }
        if let Some(u) = attr(e, "unit") {
            assert!(units.contains(&u), "unit {u} undefined");
        }
    }
}

#[test]
fn variables_and_model_structure() {
    let info = sample();
    let els = elements(&model_description_xml(&info));
    let vars: Vec<_> = els.iter().filter(|e| e.0 == "ScalarVariable").collect();
    assert_eq!(vars.len(), info.variables.len());
    assert_eq!(attr(vars[0], "causality"), Some("parameter"));
    assert_eq!(attr(vars[0], "variability"), Some("fixed"));
    assert_eq!(attr(vars[0], "initial"), Some("exact"));
    assert_eq!(attr(vars[1], "causality"), Some("input"));
    assert_eq!(attr(vars[1], "initial"), None, "inputs carry no initial attribute");
    assert_eq!(attr(vars[2], "initial"), Some("calculated"));
    assert!(vars.iter().all(|v| attr(v, "description").is_some_and(|d| !d.is_empty())));
    let start = els.iter().find(|e| e.0 == "Real" && attr(e, "start").is_some()).unwrap();
    assert_eq!(attr(start, "start"), Some("37"));
    // Outputs and InitialUnknowns list the outputs by 1-based index
    let structure = els.iter().position(|e| e.0 == "ModelStructure").unwrap();
    let outputs = els.iter().position(|e| e.0 == "Outputs").unwrap();
    let initial = els.iter().position(|e| e.0 == "InitialUnknowns").unwrap();
    assert!(structure < outputs && outputs < initial);
    let idx = |from: usize, to: usize| -> Vec<usize> {
        els[from..to].iter().filter(|e| e.0 == "Unknown").map(|e| attr(e, "index").unwrap().parse().unwrap()).collect()
    };
    assert_eq!(idx(outputs, initial), vec![3, 4, 5]);
    assert_eq!(idx(initial, els.len()), vec![3, 4, 5]);
}

/// The Unknowns of ModelStructure with their dependency lists: (section, index, deps, kinds).
fn unknowns(xml: &str) -> Vec<(String, usize, String, String)> {
    let els = elements(xml);
    let mut section = String::new();
    let mut out = Vec::new();
    for e in &els {
        match e.0.as_str() {
            "Outputs" | "InitialUnknowns" => section = e.0.clone(),
            "Unknown" => out.push((
                section.clone(),
                attr(e, "index").unwrap().parse().unwrap(),
                attr(e, "dependencies").expect("dependencies declared").to_string(),
                attr(e, "dependenciesKind").expect("dependenciesKind declared").to_string(),
            )),
            _ => {}
        }
    }
    out
}

#[test]
fn dependencies_follow_the_declarations() {
    let mut info = sample();
    // chamber1.p (index 5) follows the valve input (index 2) within a step; mode (4) is
    // fixed at the start; piston.x (3) depends on no input and, at the start, on the
    // parameter load.m (1)
    info.variables[4] = info.variables[4].clone().feedthrough("valve1.toExhaust");
    info.variables[3].dependencies.initial_parameters = false;
    info.variables[2].dependencies.initial_inputs.push("valve1.toExhaust".into());
    assert_eq!(info.check(), Ok(()));
    let u = unknowns(&model_description_xml(&info));
    let row = |section: &str, index: usize| {
        let r = u.iter().find(|r| r.0 == section && r.1 == index).unwrap();
        (r.2.as_str(), r.3.as_str())
    };
    assert_eq!(row("Outputs", 3), ("", ""));
    assert_eq!(row("Outputs", 4), ("", ""));
    assert_eq!(row("Outputs", 5), ("2", "dependent"));
    assert_eq!(row("InitialUnknowns", 3), ("1 2", "dependent dependent"));
    assert_eq!(row("InitialUnknowns", 4), ("", ""));
    assert_eq!(row("InitialUnknowns", 5), ("1 2", "dependent dependent"));
    // a dependency must name an input of the model
    let mut wrong = sample();
    wrong.variables[2] = wrong.variables[2].clone().feedthrough("load.m");
    assert!(wrong.check().unwrap_err().contains("not an input"), "{:?}", wrong.check());
    let mut wrong = sample();
    wrong.variables[0] = wrong.variables[0].clone().feedthrough("valve1.toExhaust");
    assert!(wrong.check().unwrap_err().contains("only outputs"));
}

#[test]
fn naming_rule_and_tunable_parameters_are_checked() {
    let mut clash = sample();
    clash.variables.push(Variable::real(5, "mode.rate", "rate").parameter().start_real(1.0));
    assert_eq!(clash.check(), Err("mode is a variable and the prefix of mode.rate".into()));
    let mut mixed = sample();
    mixed.variables.push(Variable::real(5, "piston.x0", "start").parameter().start_real(0.0));
    assert!(mixed.check().unwrap_err().starts_with("prefix piston. mixes causalities"));
    let mut tunable = sample();
    tunable.variables[0] = tunable.variables[0].clone().tunable();
    assert_eq!(tunable.check(), Ok(()));
    let els = elements(&model_description_xml(&tunable));
    let first = els.iter().find(|e| e.0 == "ScalarVariable").unwrap();
    assert_eq!((attr(first, "variability"), attr(first, "initial")), (Some("tunable"), Some("exact")));
    assert!(tunable.variables[0].settable_in_step_mode());
    let mut tunable_output = sample();
    tunable_output.variables[2].variability = Variability::Tunable;
    assert!(tunable_output.check().unwrap_err().contains("only parameters can be tunable"));
}

#[test]
fn metadata_and_generation_date() {
    let mut info = sample();
    let root = |info: &ModelInfo| elements(&model_description_xml(info)).swap_remove(0);
    let undated = root(&info);
    assert_eq!(attr(&undated, "author"), Some(PROJECT.author));
    assert!(attr(&undated, "copyright").unwrap().starts_with("Copyright (c) 2026"));
    assert!(attr(&undated, "license").unwrap().starts_with("MIT OR Apache-2.0"));
    assert_eq!(attr(&undated, "generationDateAndTime"), None);
    info.generation_date_and_time = package::date_time_of_epoch("1797354557");
    let dated = root(&info);
    assert_eq!(attr(&dated, "generationDateAndTime"), Some("2026-12-15T17:09:17Z"));
    assert_eq!(attr(&dated, "guid"), attr(&undated, "guid"), "the date is not part of the GUID");
    for (epoch, date) in [
        ("0", "1970-01-01T00:00:00Z"),
        ("951782400", "2000-02-29T00:00:00Z"),
        ("4107542399", "2100-02-28T23:59:59Z"),
        (" 86400\n", "1970-01-02T00:00:00Z"),
    ] {
        assert_eq!(package::date_time_of_epoch(epoch).as_deref(), Some(date), "{epoch}");
    }
    for bad in ["", "-1", "1.5", "yesterday"] {
        assert_eq!(package::date_time_of_epoch(bad), None, "{bad}");
    }
}

#[test]
fn guid_is_stable_and_tracks_content() {
    let a = guid(&sample());
    assert_eq!(a, guid(&sample()), "same content, same GUID");
    assert_eq!(a.len(), 38);
    assert!(a.starts_with('{') && a.ends_with('}'));
    let mut changed = sample();
    changed.variables[0].start = Some(Value::Real(38.0));
    assert_ne!(a, guid(&changed), "a changed start value changes the GUID");
    let mut renamed = sample();
    renamed.variables[2].name = "piston.y".into();
    assert_ne!(a, guid(&renamed));
}

#[test]
fn table_check_finds_mistakes() {
    assert_eq!(sample().check(), Ok(()));
    let mut dup = sample();
    dup.variables[1].value_reference = 0;
    assert!(dup.check().unwrap_err().contains("share value reference"));
    let mut no_start = sample();
    no_start.variables[0].start = None;
    assert!(no_start.check().unwrap_err().contains("needs a start"));
    let mut out_of_range = sample();
    out_of_range.variables[0].start = Some(Value::Real(-1.0));
    assert!(out_of_range.check().unwrap_err().contains("outside"));
    let mut undocumented = sample();
    undocumented.variables[3].description.clear();
    assert!(undocumented.check().is_err());
}

#[test]
fn documentation_lists_every_variable() {
    let html = html::documentation_html(&sample(), FmiVersion::Fmi2, &[]);
    for v in &sample().variables {
        assert!(html.contains(&format!("<code>{}</code>", v.name)), "{} missing", v.name);
    }
    assert!(html.contains("kg"));
}

/// A stand-in for an FMU's linux64 library built from `info`: this test program (an x86-64
/// ELF shared object, a PIE) with the description's GUID appended, as a library built
/// from the same declaration holds it.
fn library_of(info: &ModelInfo, dir: &std::path::Path) -> std::path::PathBuf {
    let mut bytes = std::fs::read(std::env::current_exe().unwrap()).unwrap();
    bytes.extend_from_slice(model_description::guid(info).as_bytes());
    std::fs::create_dir_all(dir).unwrap();
    let lib = dir.join("library.so");
    std::fs::write(&lib, bytes).unwrap();
    lib
}

fn pack(info: &ModelInfo, dir: &std::path::Path) -> Vec<u8> {
    let lib = library_of(info, dir);
    let path = package::write_fmu(info, FmiVersion::Fmi2, &[lib.as_path()], dir).unwrap();
    std::fs::read(path).unwrap()
}

#[test]
fn a_library_of_another_model_is_not_packed() {
    let dir = std::env::temp_dir().join(format!("md-pack-other-{}", std::process::id()));
    let mut other = sample();
    other.variables[0].description.push_str(" (changed)");
    let lib = library_of(&other, &dir);
    let e = package::write_fmu(&sample(), FmiVersion::Fmi2, &[lib.as_path()], &dir).unwrap_err();
    assert!(e.contains("was not built from this model") && e.contains(&model_description::guid(&sample())), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn fmu_archive_layout() {
    let dir = std::env::temp_dir().join(format!("md-pack-test-{}", std::process::id()));
    let bytes = pack(&sample(), &dir);
    let mut archive = zip::ZipArchive::new(std::io::Cursor::new(bytes)).unwrap();
    let names: Vec<String> = (0..archive.len()).map(|i| archive.by_index(i).unwrap().name().to_string()).collect();
    assert_eq!(
        names,
        [
            "modelDescription.xml",
            "binaries/linux64/Sample.so",
            "documentation/index.html",
            "documentation/LICENSE-MIT.txt",
            "documentation/LICENSE-APACHE.txt"
        ]
    );
    assert!(names.iter().all(|n| !n.starts_with("./") && !n.contains('\\')));
    // the page links only files next to it in documentation/
    let mut html = String::new();
    std::io::Read::read_to_string(&mut archive.by_name("documentation/index.html").unwrap(), &mut html).unwrap();
    let links: Vec<&str> = html.split("href=\"").skip(1).map(|rest| &rest[..rest.find('"').unwrap()]).collect();
    assert_eq!(links, ["LICENSE-MIT.txt", "LICENSE-APACHE.txt"]);
    for link in links {
        assert!(names.contains(&format!("documentation/{link}")), "{link} is not in the FMU");
    }
    assert!(!html.contains("src=") && !html.contains(".md"), "the page refers to nothing outside the FMU");
    let mut mit = String::new();
    std::io::Read::read_to_string(&mut archive.by_name("documentation/LICENSE-MIT.txt").unwrap(), &mut mit).unwrap();
    assert!(mit.contains("Permission is hereby granted"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn two_packs_of_one_commit_are_byte_identical() {
    let dir = std::env::temp_dir().join(format!("md-repro-test-{}", std::process::id()));
    let mut info = sample();
    info.generation_date_and_time = package::date_time_of_epoch("1797362957");
    let first = pack(&info, &dir.join("a"));
    std::thread::sleep(std::time::Duration::from_millis(1100)); // a wall-clock second later
    let second = pack(&info, &dir.join("b"));
    assert!(first == second, "two packs of the same inputs differ");
    info.generation_date_and_time = package::date_time_of_epoch("1797362958");
    assert!(pack(&info, &dir.join("c")) != first, "the commit time is in the archive");
    std::fs::remove_dir_all(&dir).unwrap();
}
