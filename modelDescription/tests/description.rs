//! Schema-relevant structure of the generated modelDescription.xml, GUID stability,
//! and the variable-table checks.

use model_description::*;
use quick_xml::events::Event;
use quick_xml::Reader;

fn sample() -> ModelInfo {
    ModelInfo {
        model_name: "Sample".into(),
        model_identifier: "Sample".into(),
        description: "a sample".into(),
        version: "1".into(),
        author: "tests".into(),
        variables: vec![
            Variable::real(0, "load.m", "mass m (Table 4.2)")
                .parameter()
                .start_real(37.0)
                .quantity(Quantity::Mass)
                .min(0.0),
            Variable::boolean(1, "valve1.toExhaust", "valve 1 command").input().discrete().start_boolean(false),
            Variable::real(2, "piston.x", "position x").output().quantity(Quantity::Position),
            Variable::integer(3, "mode", "controller mode").output(),
            Variable::real(4, "chamber1.p", "pressure p1").output().quantity(Quantity::Pressure),
        ],
        default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 2.0, step_size: 1e-3 },
        documentation: vec![],
    }
}

/// (element name, attributes) in document order.
fn elements(xml: &str) -> Vec<(String, Vec<(String, String)>)> {
    let mut reader = Reader::from_str(xml);
    let mut out = Vec::new();
    loop {
        match reader.read_event().expect("well-formed XML") {
            Event::Start(e) | Event::Empty(e) => {
                let name = String::from_utf8(e.name().as_ref().to_vec()).unwrap();
                let attrs = e
                    .attributes()
                    .map(|a| {
                        let a = a.unwrap();
                        (String::from_utf8(a.key.as_ref().to_vec()).unwrap(), a.unescape_value().unwrap().into_owned())
                    })
                    .collect();
                out.push((name, attrs));
            }
            Event::Eof => break,
            _ => {}
        }
    }
    out
}

fn attr<'a>(e: &'a (String, Vec<(String, String)>), key: &str) -> Option<&'a str> {
    e.1.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str())
}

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
    let html = html::documentation_html(&sample(), &[]);
    for v in &sample().variables {
        assert!(html.contains(&format!("<code>{}</code>", v.name)), "{} missing", v.name);
    }
    assert!(html.contains("kg"));
}

#[test]
fn fmu_archive_layout() {
    let dir = std::env::temp_dir().join(format!("md-pack-test-{}", std::process::id()));
    // This test program is an x86-64 ELF shared object (a PIE) like an FMU's linux64 library.
    let lib = std::env::current_exe().unwrap();
    std::fs::create_dir_all(&dir).unwrap();
    let path = package::write_fmu(&sample(), &[lib.as_path()], &dir).unwrap();
    let mut archive = zip::ZipArchive::new(std::fs::File::open(&path).unwrap()).unwrap();
    let names: Vec<String> = (0..archive.len()).map(|i| archive.by_index(i).unwrap().name().to_string()).collect();
    assert_eq!(names, ["modelDescription.xml", "binaries/linux64/Sample.so", "documentation/index.html"]);
    assert!(names.iter().all(|n| !n.starts_with("./") && !n.contains('\\')));
    std::fs::remove_dir_all(&dir).unwrap();
}
