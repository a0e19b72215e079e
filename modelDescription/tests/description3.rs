//! The FMI 3.0 modelDescription.xml written from the same table as the FMI 2.0 one:
//! element per type, Float64Type definitions, the independent variable, ModelStructure by
//! value reference, and an instantiationToken of its own.

use model_description::*;

mod common;
use common::{attr, elements, sample};

type Element = (String, Vec<(String, String)>);

fn named<'a>(els: &'a [Element], name: &str) -> &'a Element {
    els.iter().find(|e| attr(e, "name") == Some(name)).unwrap_or_else(|| panic!("no element named {name}"))
}

#[test]
fn root_token_and_capabilities() {
    let info = sample();
    let xml = model_description_xml3(&info);
    assert!(xml.starts_with("<?xml version=\"1.0\" encoding=\"UTF-8\"?>"));
    let els = elements(&xml);
    let root = &els[0];
    assert_eq!(root.0, "fmiModelDescription");
    assert_eq!(attr(root, "fmiVersion"), Some("3.0"));
    assert_eq!(attr(root, "guid"), None, "FMI 3.0 has no guid attribute");
    let token = attr(root, "instantiationToken").expect("instantiationToken");
    assert_eq!(token, instantiation_token(&info));
    assert_ne!(token, guid(&info), "an FMI 2.0 GUID must not pass for the FMI 3.0 token");
    assert_eq!(attr(root, "variableNamingConvention"), Some("structured"));
    assert_eq!(attr(root, "author"), Some(PROJECT.author));
    assert!(attr(root, "license").unwrap().starts_with("MIT OR Apache-2.0"));

    let cs = els.iter().find(|e| e.0 == "CoSimulation").expect("CoSimulation element");
    assert_eq!(attr(cs, "modelIdentifier"), Some("Sample"));
    for (key, value) in [
        ("canGetAndSetFMUState", "true"),
        ("canSerializeFMUState", "true"),
        ("canHandleVariableCommunicationStepSize", "true"),
        ("hasEventMode", "false"),
        ("mightReturnEarlyFromDoStep", "false"),
        ("providesIntermediateUpdate", "false"),
        ("providesDirectionalDerivatives", "false"),
    ] {
        assert_eq!(attr(cs, key), Some(value), "CoSimulation {key}");
    }
    // FMI 2.0 spellings must not leak into the FMI 3.0 description
    for fmi2_only in ["canGetAndSetFMUstate", "canSerializeFMUstate", "canNotUseMemoryManagementFunctions"] {
        assert_eq!(attr(cs, fmi2_only), None, "{fmi2_only}");
    }
    assert!(els.iter().all(|e| !["ModelExchange", "ScalarVariable", "Real", "Integer"].contains(&e.0.as_str())));
    let de = els.iter().find(|e| e.0 == "DefaultExperiment").unwrap();
    assert_eq!((attr(de, "stopTime"), attr(de, "stepSize")), (Some("2"), Some("0.001")));
    // the log categories name FMI 3.0's statuses
    let categories: Vec<&str> =
        els.iter().filter(|e| e.0 == "Category").map(|e| attr(e, "description").unwrap()).collect();
    assert!(categories.iter().any(|d| d.contains("fmi3Error")), "{categories:?}");
    assert!(categories.iter().all(|d| !d.contains("fmi2")), "{categories:?}");
}

#[test]
fn the_token_follows_the_content_not_the_date() {
    let mut info = sample();
    let token = instantiation_token(&info);
    info.generation_date_and_time = package::date_time_of_epoch("1797354557");
    assert_eq!(instantiation_token(&info), token, "the date is not part of the token");
    let root = elements(&model_description_xml3(&info)).swap_remove(0);
    assert_eq!(attr(&root, "generationDateAndTime"), Some("2026-12-15T17:09:17Z"));
    info.variables[0] = info.variables[0].clone().start_real(38.0);
    assert_ne!(instantiation_token(&info), token, "a changed start value changes the token");
}

#[test]
fn variables_by_type_with_the_independent_time() {
    let info = sample();
    let els = elements(&model_description_xml3(&info));
    let mass = named(&els, "load.m");
    assert_eq!(mass.0, "Float64");
    assert_eq!(
        (attr(mass, "causality"), attr(mass, "variability"), attr(mass, "initial")),
        (Some("parameter"), Some("fixed"), Some("exact"))
    );
    assert_eq!((attr(mass, "start"), attr(mass, "min"), attr(mass, "unit")), (Some("37"), Some("0"), Some("kg")));
    let valve = named(&els, "valve1.toExhaust");
    assert_eq!(valve.0, "Boolean");
    assert_eq!((attr(valve, "causality"), attr(valve, "start")), (Some("input"), Some("false")));
    assert_eq!(attr(valve, "initial"), None, "inputs carry no initial attribute");
    assert_eq!(named(&els, "mode").0, "Int32");
    let x = named(&els, "piston.x");
    assert_eq!(
        (x.0.as_str(), attr(x, "declaredType"), attr(x, "displayUnit")),
        ("Float64", Some("Position"), Some("mm"))
    );
    // value references are the table's, and time comes after them
    let vrs: Vec<(&str, u32)> = els
        .iter()
        .filter(|e| ["Float64", "Boolean", "Int32"].contains(&e.0.as_str()) && attr(e, "valueReference").is_some())
        .map(|e| (attr(e, "name").unwrap(), attr(e, "valueReference").unwrap().parse().unwrap()))
        .collect();
    let mut expected: Vec<(&str, u32)> = info.variables.iter().map(|v| (v.name.as_str(), v.value_reference)).collect();
    expected.push(("time", info.independent_value_reference()));
    assert_eq!(vrs, expected);
    let time = named(&els, "time");
    assert_eq!((attr(time, "causality"), attr(time, "unit")), (Some("independent"), Some("s")));
    assert_eq!(attr(time, "start"), None, "the independent variable has no start value");
    assert_eq!(els.iter().filter(|e| attr(e, "causality") == Some("independent")).count(), 1);
}

#[test]
fn units_and_float64_types() {
    let els = elements(&model_description_xml3(&sample()));
    let units: Vec<&str> = els.iter().filter(|e| e.0 == "Unit").map(|e| attr(e, "name").unwrap()).collect();
    assert_eq!(units, ["m", "Pa", "s", "kg"], "the model's units and the unit of time");
    let pa = els.iter().position(|e| e.0 == "Unit" && attr(e, "name") == Some("Pa")).unwrap();
    assert_eq!(els[pa + 1].0, "BaseUnit");
    assert_eq!(
        (attr(&els[pa + 1], "kg"), attr(&els[pa + 1], "m"), attr(&els[pa + 1], "s")),
        (Some("1"), Some("-1"), Some("-2"))
    );
    assert_eq!(els[pa + 2].0, "DisplayUnit");
    assert_eq!(attr(&els[pa + 2], "factor").unwrap().parse::<f64>().unwrap(), 1e-5);
    let types: Vec<&str> = els.iter().filter(|e| e.0 == "Float64Type").map(|e| attr(e, "name").unwrap()).collect();
    assert!(els.iter().all(|e| e.0 != "SimpleType"), "FMI 2.0's SimpleType is gone");
    for e in els.iter().filter(|e| e.0 == "Float64") {
        if let Some(t) = attr(e, "declaredType") {
            assert!(types.contains(&t), "declaredType {t} undefined");
        }
        if let Some(u) = attr(e, "unit") {
            assert!(units.contains(&u), "unit {u} undefined");
        }
    }
}

/// (element, valueReference, dependencies, dependenciesKind) of ModelStructure.
fn structure(xml: &str) -> Vec<(String, u32, String, String)> {
    let els = elements(xml);
    let start = els.iter().position(|e| e.0 == "ModelStructure").unwrap();
    els[start + 1..]
        .iter()
        .map(|e| {
            (
                e.0.clone(),
                attr(e, "valueReference").unwrap().parse().unwrap(),
                attr(e, "dependencies").expect("dependencies declared").to_string(),
                attr(e, "dependenciesKind").expect("dependenciesKind declared").to_string(),
            )
        })
        .collect()
}

#[test]
fn model_structure_by_value_reference_with_dependencies() {
    let mut info = sample();
    // as in the FMI 2.0 test: chamber1.p (vr 4) follows the valve input (vr 1) within a
    // step; mode (vr 3) is fixed at the start; piston.x (vr 2) depends at the start on the
    // parameter load.m (vr 0) and the valve
    info.variables[4] = info.variables[4].clone().feedthrough("valve1.toExhaust");
    info.variables[3].dependencies.initial_parameters = false;
    info.variables[2].dependencies.initial_inputs.push("valve1.toExhaust".into());
    assert_eq!(info.check(), Ok(()));
    let rows = structure(&model_description_xml3(&info));
    let row = |element: &str, vr: u32| {
        let r = rows.iter().find(|r| r.0 == element && r.1 == vr).unwrap_or_else(|| panic!("{element} {vr}"));
        (r.2.as_str(), r.3.as_str())
    };
    let elements: Vec<(&str, u32)> = rows.iter().map(|r| (r.0.as_str(), r.1)).collect();
    assert_eq!(
        elements,
        [
            ("Output", 2),
            ("Output", 3),
            ("Output", 4),
            ("InitialUnknown", 2),
            ("InitialUnknown", 3),
            ("InitialUnknown", 4)
        ],
        "Outputs before InitialUnknowns, by value reference, not FMI 2.0's 1-based index"
    );
    assert_eq!(row("Output", 2), ("", ""));
    assert_eq!(row("Output", 3), ("", ""));
    assert_eq!(row("Output", 4), ("1", "dependent"));
    assert_eq!(row("InitialUnknown", 2), ("0 1", "dependent dependent"));
    assert_eq!(row("InitialUnknown", 3), ("", ""));
    assert_eq!(row("InitialUnknown", 4), ("0 1", "dependent dependent"));
}

#[test]
fn tunable_parameters() {
    let mut info = sample();
    info.variables[0] = info.variables[0].clone().tunable();
    let els = elements(&model_description_xml3(&info));
    let mass = named(&els, "load.m");
    assert_eq!(
        (attr(mass, "causality"), attr(mass, "variability"), attr(mass, "initial")),
        (Some("parameter"), Some("tunable"), Some("exact"))
    );
}
