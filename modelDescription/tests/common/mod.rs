//! The sample model both descriptions' tests write, and reading the XML back.
#![allow(dead_code)]

use model_description::*;
use quick_xml::events::Event;
use quick_xml::Reader;

pub fn sample() -> ModelInfo {
    ModelInfo {
        model_name: "Sample".into(),
        model_identifier: "Sample".into(),
        description: "a sample".into(),
        version: "1".into(),
        publisher: PROJECT,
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
        generation_date_and_time: None,
    }
}

/// (element name, attributes) in document order.
pub fn elements(xml: &str) -> Vec<(String, Vec<(String, String)>)> {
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

pub fn attr<'a>(e: &'a (String, Vec<(String, String)>), key: &str) -> Option<&'a str> {
    e.1.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str())
}
