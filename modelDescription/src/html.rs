//! `documentation/index.html`: the variable table a user reads before wiring the FMU,
//! written from the same [`ModelInfo`] as the XML. The page is self-contained: it links
//! only to files the packer puts next to it in `documentation/` (the licence texts).

use crate::platform::LibraryInfo;
use crate::variable::{Causality, Doc, ModelInfo, Value, ValueType, Variable};
use crate::xml::{format_real, guid, variability_text};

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

/// What an output depends on, in words: at communication points, and after initialization.
fn dependencies_text(v: &Variable) -> String {
    let d = &v.dependencies;
    let step = if d.feedthrough.is_empty() { "no input".to_string() } else { d.feedthrough.join(", ") };
    let mut start: Vec<String> = d.feedthrough.iter().chain(&d.initial_inputs).cloned().collect();
    if d.initial_parameters {
        start.insert(0, "the parameters".into());
    }
    let start = if start.is_empty() { "nothing (fixed start value)".to_string() } else { start.join(", ") };
    format!("step: {step}; start: {start}")
}

fn table(html: &mut String, header: &[&str], rows: impl Iterator<Item = Vec<String>>) {
    html.push_str("<table>\n<tr>");
    for h in header {
        html.push_str(&format!("<th>{}</th>", escape(h)));
    }
    html.push_str("</tr>\n");
    for row in rows {
        html.push_str("<tr>");
        for cell in row {
            html.push_str(&format!("<td>{cell}</td>"));
        }
        html.push_str("</tr>\n");
    }
    html.push_str("</table>\n");
}

fn variable_row(v: &Variable) -> Vec<String> {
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
    let mut row = vec![
        format!("<code>{}</code>", escape(&v.name)),
        v.value_reference.to_string(),
        kind.to_string(),
        escape(&unit),
        escape(&start_text(&v.start)),
        escape(&range),
        variability_text(v.variability).to_string(),
    ];
    if v.causality == Causality::Output {
        row.push(escape(&dependencies_text(v)));
    }
    row.push(escape(&v.description));
    row
}

fn metadata(html: &mut String, info: &ModelInfo) {
    let p = &info.publisher;
    let licences: Vec<String> =
        p.license_files.iter().map(|(file, _)| format!("<a href=\"{0}\">{0}</a>", escape(file))).collect();
    let mut facts = vec![
        ("FMI", "2.0 Co-Simulation".to_string()),
        ("model identifier", format!("<code>{}</code>", escape(&info.model_identifier))),
        ("GUID", format!("<code>{}</code>", guid(info))),
        ("version", escape(&info.version)),
        ("author", escape(p.author)),
        ("copyright", escape(p.copyright)),
        ("licence", format!("{} {}", escape(p.license), licences.join(" "))),
    ];
    if let Some(date) = &info.generation_date_and_time {
        facts.push(("generated", format!("{} (the commit time of the sources)", escape(date))));
    }
    table(html, &["", ""], facts.into_iter().map(|(k, v)| vec![escape(k), v]));
}

/// The page for an archive holding the libraries `platforms` describes.
pub fn documentation_html(info: &ModelInfo, platforms: &[LibraryInfo]) -> String {
    let mut html = String::new();
    html.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head><meta charset=\"utf-8\">");
    html.push_str(&format!("<title>{}</title>\n", escape(&info.model_name)));
    html.push_str("<style>body{font-family:sans-serif;max-width:72em;margin:auto}table{border-collapse:collapse;margin:0.5em 0}td,th{border:1px solid #999;padding:2px 6px;text-align:left;vertical-align:top}caption{text-align:left;font-style:italic}</style>\n");
    html.push_str("</head>\n<body>\n");
    html.push_str(&format!("<h1>{}</h1>\n<p>{}</p>\n", escape(&info.model_name), escape(&info.description)));
    metadata(&mut html, info);
    for block in &info.documentation {
        match block {
            Doc::Heading(text) => html.push_str(&format!("<h2>{}</h2>\n", escape(text))),
            Doc::Paragraph(text) => html.push_str(&format!("<p>{}</p>\n", escape(text))),
            Doc::Table { caption, header, rows } => {
                html.push_str(&format!("<p><em>{}</em></p>\n", escape(caption)));
                table(&mut html, header, rows.iter().map(|r| r.iter().map(|c| escape(c)).collect()));
            }
        }
    }
    html.push_str(&platforms_section(info, platforms));
    for causality in [Causality::Input, Causality::Output, Causality::Parameter] {
        let rows: Vec<_> = info.variables.iter().filter(|v| v.causality == causality).collect();
        if rows.is_empty() {
            continue;
        }
        html.push_str(&format!("<h2>{}</h2>\n", causality_heading(causality)));
        if causality == Causality::Output {
            html.push_str("<p>Dependencies as ModelStructure declares them: <em>step</em>, the inputs a value set at a communication point reaches before the next fmi2DoStep (direct feedthrough); <em>start</em>, what the value after initialization is computed from.</p>\n");
        }
        let mut header = vec!["name", "vr", "type", "unit (display)", "default", "range", "variability"];
        if causality == Causality::Output {
            header.push("depends on");
        }
        header.push("description and source");
        table(&mut html, &header, rows.into_iter().map(variable_row));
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
