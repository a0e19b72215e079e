//! `documentation/index.html`: the variable table a user reads before wiring the FMU,
//! written from the same [`ModelInfo`] as the XML. The page is self-contained: it links
//! only to files the packer puts next to it in `documentation/` (the licence texts).

use crate::platform::LibraryInfo;
use crate::variable::{Causality, Doc, ModelInfo, Value, Variable};
use crate::version::FmiVersion;
use crate::xml::{format_real, variability_text};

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

fn variable_row(v: &Variable, version: FmiVersion) -> Vec<String> {
    let unit = v.quantity.map_or(String::new(), |q| match q.display_unit() {
        Some(d) => format!("{} ({d})", q.unit_name()),
        None => q.unit_name().to_string(),
    });
    let range = if v.range.is_bounded() { v.range_text() } else { String::new() };
    let kind = version.type_name(v.value_type);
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

fn metadata(html: &mut String, info: &ModelInfo, version: FmiVersion) {
    let p = &info.publisher;
    let licences: Vec<String> =
        p.license_files.iter().map(|(file, _)| format!("<a href=\"{0}\">{0}</a>", escape(file))).collect();
    let (token_name, token) = version.token(info);
    let mut facts = vec![
        ("FMI", format!("{} Co-Simulation", version.number())),
        ("model identifier", format!("<code>{}</code>", escape(&info.model_identifier))),
        (token_name, format!("<code>{token}</code>")),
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

/// The page for an archive of FMI version `version` holding the libraries `platforms`
/// describes.
pub fn documentation_html(info: &ModelInfo, version: FmiVersion, platforms: &[LibraryInfo]) -> String {
    let mut html = String::new();
    html.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head><meta charset=\"utf-8\">");
    html.push_str(&format!("<title>{}</title>\n", escape(&info.model_name)));
    html.push_str("<style>body{font-family:sans-serif;max-width:72em;margin:auto}table{border-collapse:collapse;margin:0.5em 0}td,th{border:1px solid #999;padding:2px 6px;text-align:left;vertical-align:top}caption{text-align:left;font-style:italic}</style>\n");
    html.push_str("</head>\n<body>\n");
    html.push_str(&format!("<h1>{}</h1>\n<p>{}</p>\n", escape(&info.model_name), escape(&info.description)));
    metadata(&mut html, info, version);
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
    html.push_str(&platforms_section(info, version, platforms));
    html.push_str(&versions_section(info));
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
        table(&mut html, &header, rows.into_iter().map(|v| variable_row(v, version)));
    }
    html.push_str("</body>\n</html>\n");
    html
}

/// Which binaries the archive holds and what a machine needs to load each, as read from
/// the libraries' own headers.
fn platforms_section(info: &ModelInfo, version: FmiVersion, platforms: &[LibraryInfo]) -> String {
    let mut html =
        String::from("<h2>Platforms</h2>\n<table>\n<tr><th>platform</th><th>binary</th><th>needs</th></tr>\n");
    for library in platforms {
        let platform = library.platform;
        html.push_str(&format!(
            "<tr><td>{}</td><td><code>binaries/{}/{}.{}</code></td><td>{}</td></tr>\n",
            platform.folder(),
            version.binaries_folder(platform),
            escape(&info.model_identifier),
            platform.extension(),
            escape(&library.requirement())
        ));
    }
    html.push_str("</table>\n");
    html
}

/// Which version of the standard to use, and what differs between the two FMUs.
fn versions_section(info: &ModelInfo) -> String {
    let id = escape(&info.model_identifier);
    let time = info.independent_value_reference();
    let paragraphs = [
        format!("This model is published as two FMUs from the same source and the same variable table: FMI 2.0 Co-Simulation (<code>{id}.fmu</code>) and FMI 3.0 Co-Simulation (<code>fmi3/{id}.fmu</code>). Both run the same model code and give bitwise the same results; the variables have the same names and value references in both."),
        "Use FMI 3.0 where the importer supports it (current OpenModelica and OMSimulator, Dymola, Simulink, fmpy, fmusim, ecos): it is the current standard. Use FMI 2.0 for importers that read only FMI 2.0 (libcosim, older tools) and where an existing system is built on it.".to_string(),
        format!("What differs in FMI 3.0: Real and Integer variables are Float64 and Int32 (fmi3GetFloat64, fmi3SetInt32, ...); the independent variable <code>time</code> (value reference {time}) is declared; the instantiationToken takes the place of the GUID; fmi3EnterInitializationMode takes the start and stop time that fmi2SetupExperiment took, and outputs can also be read in the Instantiated state; fmi3DoStep reports lastSuccessfulTime and never returns early or asks for event handling (no Event Mode, no clocks: the controller keeps its own sample clock); after a call that returns fmi3Error the instance is in the Terminated state, as FMI 3.0's state machine prescribes (read values, get or set an FMU state, reset or free), where FMI 2.0's keeps a refused call's instance in its state; the binaries are in <code>binaries/x86_64-linux</code> and <code>binaries/x86_64-windows</code> instead of <code>linux64</code> and <code>win64</code>."),
    ];
    let mut html = String::from("<h2>FMI 2.0 or FMI 3.0</h2>\n");
    for p in paragraphs {
        html.push_str(&format!("<p>{p}</p>\n"));
    }
    html
}
