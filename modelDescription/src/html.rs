//! `documentation/index.html`: the variable table a user reads before wiring the FMU,
//! written from the same [`ModelInfo`] as the XML.

use crate::platform::LibraryInfo;
use crate::variable::{Causality, ModelInfo, Value, ValueType};
use crate::xml::{format_real, guid};

fn escape(text: &str) -> String {
    text.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

fn causality_heading(c: Causality) -> &'static str {
    match c {
        Causality::Input => "Inputs",
        Causality::Output => "Outputs",
        Causality::Parameter => "Parameters",
        Causality::CalculatedParameter => "Calculated parameters",
        Causality::Local => "Locals",
        Causality::Independent => "Independent",
    }
}

fn start_text(start: &Option<Value>) -> String {
    match start {
        None => String::new(),
        Some(Value::Real(x)) => format_real(*x),
        Some(Value::Integer(i)) => i.to_string(),
        Some(Value::Boolean(b)) => b.to_string(),
        Some(Value::String(s)) => s.clone(),
    }
}

/// The page for an archive holding the libraries `platforms` describes.
pub fn documentation_html(info: &ModelInfo, platforms: &[LibraryInfo]) -> String {
    let mut html = String::new();
    html.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head><meta charset=\"utf-8\">");
    html.push_str(&format!("<title>{}</title>\n", escape(&info.model_name)));
    html.push_str("<style>body{font-family:sans-serif;max-width:72em;margin:auto}table{border-collapse:collapse}td,th{border:1px solid #999;padding:2px 6px;text-align:left;vertical-align:top}</style>\n");
    html.push_str("</head>\n<body>\n");
    html.push_str(&format!("<h1>{}</h1>\n<p>{}</p>\n", escape(&info.model_name), escape(&info.description)));
    html.push_str(&format!(
        "<p>FMI 2.0 Co-Simulation, model identifier <code>{}</code>, GUID <code>{}</code>, version {}.</p>\n",
        escape(&info.model_identifier),
        guid(info),
        escape(&info.version)
    ));
    for paragraph in &info.documentation {
        html.push_str(&format!("<p>{}</p>\n", escape(paragraph)));
    }
    html.push_str(&platforms_section(info, platforms));
    for causality in [Causality::Input, Causality::Output, Causality::Parameter] {
        let rows: Vec<_> = info.variables.iter().filter(|v| v.causality == causality).collect();
        if rows.is_empty() {
            continue;
        }
        html.push_str(&format!("<h2>{}</h2>\n<table>\n", causality_heading(causality)));
        html.push_str("<tr><th>name</th><th>vr</th><th>type</th><th>unit (display)</th><th>default</th><th>range</th><th>description and source</th></tr>\n");
        for v in rows {
            let unit = v.quantity.map_or(String::new(), |q| match q.display_unit() {
                Some(d) => format!("{} ({d})", q.unit_name()),
                None => q.unit_name().to_string(),
            });
            let range = if v.range.is_bounded() { v.range_text() } else { String::new() };
            let kind = match v.value_type {
                ValueType::Real => "Real",
                ValueType::Integer => "Integer",
                ValueType::Boolean => "Boolean",
                ValueType::String => "String",
            };
            html.push_str(&format!(
                "<tr><td><code>{}</code></td><td>{}</td><td>{kind}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
                escape(&v.name),
                v.value_reference,
                escape(&unit),
                escape(&start_text(&v.start)),
                escape(&range),
                escape(&v.description)
            ));
        }
        html.push_str("</table>\n");
    }
    html.push_str("</body>\n</html>\n");
    html
}

/// Which binaries the archive holds and what a machine needs to load each, as read from
/// the libraries' own headers.
fn platforms_section(info: &ModelInfo, platforms: &[LibraryInfo]) -> String {
    let mut html =
        String::from("<h2>Platforms</h2>\n<table>\n<tr><th>platform</th><th>binary</th><th>needs</th></tr>\n");
    for library in platforms {
        let platform = library.platform;
        html.push_str(&format!(
            "<tr><td>{}</td><td><code>binaries/{}/{}.{}</code></td><td>{}</td></tr>\n",
            platform.folder(),
            platform.folder(),
            escape(&info.model_identifier),
            platform.extension(),
            escape(&library.requirement())
        ));
    }
    html.push_str("</table>\n");
    html
}
