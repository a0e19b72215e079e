//! The FMI 2.0 `modelDescription.xml` as serde types, filled from a [`ModelInfo`] and
//! written with quick-xml. Only the elements and attributes this project uses exist here.

use serde::Serialize;
use sha2::{Digest, Sha256};

use crate::units::{Quantity, UNITS};
use crate::variable::{Causality, Initial, ModelInfo, Value, ValueType, Variability, Variable, LOG_CATEGORIES};

/// Tool name written into `generationTool`.
pub const GENERATION_TOOL: &str = concat!("pneumatic-fmu model-description ", env!("CARGO_PKG_VERSION"));

#[derive(Serialize)]
struct FmiModelDescription {
    #[serde(rename = "@fmiVersion")]
    fmi_version: &'static str,
    #[serde(rename = "@modelName")]
    model_name: String,
    #[serde(rename = "@guid")]
    guid: String,
    #[serde(rename = "@description")]
    description: String,
    #[serde(rename = "@author")]
    author: String,
    #[serde(rename = "@version")]
    version: String,
    #[serde(rename = "@copyright")]
    copyright: &'static str,
    #[serde(rename = "@license")]
    license: &'static str,
    #[serde(rename = "@generationTool")]
    generation_tool: &'static str,
    #[serde(rename = "@generationDateAndTime", skip_serializing_if = "Option::is_none")]
    generation_date_and_time: Option<String>,
    #[serde(rename = "@variableNamingConvention")]
    variable_naming_convention: &'static str,
    #[serde(rename = "@numberOfEventIndicators")]
    number_of_event_indicators: u32,
    #[serde(rename = "CoSimulation")]
    co_simulation: CoSimulation,
    #[serde(rename = "UnitDefinitions")]
    unit_definitions: UnitDefinitions,
    #[serde(rename = "TypeDefinitions")]
    type_definitions: TypeDefinitions,
    #[serde(rename = "LogCategories")]
    log_categories: LogCategories,
    #[serde(rename = "DefaultExperiment")]
    default_experiment: DefaultExperimentXml,
    #[serde(rename = "ModelVariables")]
    model_variables: ModelVariables,
    #[serde(rename = "ModelStructure")]
    model_structure: ModelStructure,
}

/// The capability flags say exactly what the `fmu` layer implements.
#[derive(Serialize)]
struct CoSimulation {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: String,
    #[serde(rename = "@needsExecutionTool")]
    needs_execution_tool: bool,
    #[serde(rename = "@canHandleVariableCommunicationStepSize")]
    can_handle_variable_communication_step_size: bool,
    #[serde(rename = "@canInterpolateInputs")]
    can_interpolate_inputs: bool,
    #[serde(rename = "@maxOutputDerivativeOrder")]
    max_output_derivative_order: u32,
    #[serde(rename = "@canRunAsynchronuously")]
    can_run_asynchronuously: bool,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess")]
    can_be_instantiated_only_once_per_process: bool,
    #[serde(rename = "@canNotUseMemoryManagementFunctions")]
    can_not_use_memory_management_functions: bool,
    #[serde(rename = "@canGetAndSetFMUstate")]
    can_get_and_set_fmu_state: bool,
    #[serde(rename = "@canSerializeFMUstate")]
    can_serialize_fmu_state: bool,
    #[serde(rename = "@providesDirectionalDerivative")]
    provides_directional_derivative: bool,
}

#[derive(Serialize)]
pub(crate) struct UnitDefinitions {
    #[serde(rename = "Unit")]
    units: Vec<UnitXml>,
}

#[derive(Serialize)]
pub(crate) struct UnitXml {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "BaseUnit")]
    base_unit: BaseUnitXml,
    #[serde(rename = "DisplayUnit", skip_serializing_if = "Option::is_none")]
    display_unit: Option<DisplayUnitXml>,
}

#[derive(Serialize)]
pub(crate) struct BaseUnitXml {
    #[serde(rename = "@kg", skip_serializing_if = "is_zero")]
    kg: i32,
    #[serde(rename = "@m", skip_serializing_if = "is_zero")]
    m: i32,
    #[serde(rename = "@s", skip_serializing_if = "is_zero")]
    s: i32,
    #[serde(rename = "@K", skip_serializing_if = "is_zero")]
    k: i32,
}

fn is_zero(x: &i32) -> bool {
    *x == 0
}

#[derive(Serialize)]
pub(crate) struct DisplayUnitXml {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@factor")]
    factor: String,
}

#[derive(Serialize)]
struct TypeDefinitions {
    #[serde(rename = "SimpleType")]
    types: Vec<SimpleType>,
}

#[derive(Serialize)]
struct SimpleType {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "Real")]
    real: SimpleReal,
}

#[derive(Serialize)]
struct SimpleReal {
    #[serde(rename = "@quantity")]
    quantity: &'static str,
    #[serde(rename = "@unit")]
    unit: &'static str,
    #[serde(rename = "@displayUnit", skip_serializing_if = "Option::is_none")]
    display_unit: Option<&'static str>,
}

#[derive(Serialize)]
pub(crate) struct LogCategories {
    #[serde(rename = "Category")]
    categories: Vec<Category>,
}

#[derive(Serialize)]
pub(crate) struct Category {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@description")]
    description: String,
}

#[derive(Serialize)]
pub(crate) struct DefaultExperimentXml {
    #[serde(rename = "@startTime")]
    start_time: String,
    #[serde(rename = "@stopTime")]
    stop_time: String,
    #[serde(rename = "@stepSize")]
    step_size: String,
}

#[derive(Serialize)]
struct ModelVariables {
    #[serde(rename = "ScalarVariable")]
    variables: Vec<ScalarVariable>,
}

#[derive(Serialize)]
struct ScalarVariable {
    #[serde(rename = "@name")]
    name: String,
    #[serde(rename = "@valueReference")]
    value_reference: u32,
    #[serde(rename = "@description")]
    description: String,
    #[serde(rename = "@causality")]
    causality: &'static str,
    #[serde(rename = "@variability")]
    variability: &'static str,
    #[serde(rename = "@initial", skip_serializing_if = "Option::is_none")]
    initial: Option<&'static str>,
    #[serde(rename = "$value")]
    value: TypeElement,
}

#[derive(Serialize)]
enum TypeElement {
    Real(RealXml),
    Integer(IntegerXml),
    Boolean(StartOnly),
    String(StartOnly),
}

#[derive(Serialize)]
struct RealXml {
    #[serde(rename = "@declaredType", skip_serializing_if = "Option::is_none")]
    declared_type: Option<&'static str>,
    #[serde(rename = "@unit", skip_serializing_if = "Option::is_none")]
    unit: Option<&'static str>,
    #[serde(rename = "@displayUnit", skip_serializing_if = "Option::is_none")]
    display_unit: Option<&'static str>,
    #[serde(rename = "@min", skip_serializing_if = "Option::is_none")]
    min: Option<String>,
    #[serde(rename = "@max", skip_serializing_if = "Option::is_none")]
    max: Option<String>,
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    start: Option<String>,
}

#[derive(Serialize)]
struct IntegerXml {
    #[serde(rename = "@min", skip_serializing_if = "Option::is_none")]
    min: Option<String>,
    #[serde(rename = "@max", skip_serializing_if = "Option::is_none")]
    max: Option<String>,
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    start: Option<String>,
}

#[derive(Serialize)]
struct StartOnly {
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    start: Option<String>,
}

#[derive(Serialize)]
struct ModelStructure {
    #[serde(rename = "Outputs", skip_serializing_if = "Option::is_none")]
    outputs: Option<Unknowns>,
    #[serde(rename = "InitialUnknowns", skip_serializing_if = "Option::is_none")]
    initial_unknowns: Option<Unknowns>,
}

#[derive(Serialize)]
struct Unknowns {
    #[serde(rename = "Unknown")]
    unknowns: Vec<Unknown>,
}

#[derive(Serialize)]
struct Unknown {
    #[serde(rename = "@index")]
    index: usize,
    /// Indices of the knowns it depends on, ascending, space-separated ("" = none).
    #[serde(rename = "@dependencies")]
    dependencies: String,
    /// One kind per dependency; always "dependent" (no structure is claimed).
    #[serde(rename = "@dependenciesKind")]
    dependencies_kind: String,
}

/// Shortest text that reads back as the same f64 (Rust's `Display` round-trips).
pub fn format_real(x: f64) -> String {
    format!("{x}")
}

pub(crate) fn causality_text(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::CalculatedParameter => "calculatedParameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Local => "local",
        Causality::Independent => "independent",
    }
}

/// The XML's spelling of a variability.
pub fn variability_text(v: Variability) -> &'static str {
    match v {
        Variability::Constant => "constant",
        Variability::Fixed => "fixed",
        Variability::Tunable => "tunable",
        Variability::Discrete => "discrete",
        Variability::Continuous => "continuous",
    }
}

pub(crate) fn initial_text(i: Initial) -> &'static str {
    match i {
        Initial::Exact => "exact",
        Initial::Approx => "approx",
        Initial::Calculated => "calculated",
    }
}

pub(crate) fn start_text(start: &Option<Value>) -> Option<String> {
    start.as_ref().map(|s| match s {
        Value::Real(x) => format_real(*x),
        Value::Integer(i) => i.to_string(),
        Value::Boolean(b) => b.to_string(),
        Value::String(s) => s.clone(),
    })
}

/// The quantities the variables use, sorted, each once.
pub(crate) fn quantities(info: &ModelInfo) -> Vec<Quantity> {
    let mut quantities: Vec<Quantity> = info.variables.iter().filter_map(|v| v.quantity).collect();
    quantities.sort();
    quantities.dedup();
    quantities
}

/// The units of those quantities, each once, in the order of [`UNITS`].
pub(crate) fn units(quantities: &[Quantity]) -> Vec<&'static crate::units::Unit> {
    let mut unit_names: Vec<&'static str> = quantities.iter().map(|q| q.unit_name()).collect();
    unit_names.sort();
    unit_names.dedup();
    UNITS.iter().filter(|u| unit_names.contains(&u.name)).collect()
}

/// UnitDefinitions of those quantities' units: the same element in FMI 2.0 and 3.0.
pub(crate) fn unit_definitions(quantities: &[Quantity]) -> UnitDefinitions {
    let units = units(quantities)
        .into_iter()
        .map(|u| UnitXml {
            name: u.name,
            base_unit: BaseUnitXml { kg: u.base.kg, m: u.base.m, s: u.base.s, k: u.base.k },
            display_unit: u.display.map(|(name, factor)| DisplayUnitXml { name, factor: format_real(factor) }),
        })
        .collect();
    UnitDefinitions { units }
}

/// LogCategories, their descriptions naming the statuses of the standard `prefix` is the
/// function prefix of (`fmi2`, `fmi3`; the categories' texts are written with `fmi2`).
pub(crate) fn log_categories(prefix: &str) -> LogCategories {
    LogCategories {
        categories: LOG_CATEGORIES
            .iter()
            .map(|(name, description)| Category { name, description: description.replace("fmi2", prefix) })
            .collect(),
    }
}

/// DefaultExperiment: the same element in FMI 2.0 and 3.0.
pub(crate) fn default_experiment(info: &ModelInfo) -> DefaultExperimentXml {
    DefaultExperimentXml {
        start_time: format_real(info.default_experiment.start_time),
        stop_time: format_real(info.default_experiment.stop_time),
        step_size: format_real(info.default_experiment.step_size),
    }
}

/// The units and simple types of the quantities the variables use.
fn units_and_types(info: &ModelInfo) -> (UnitDefinitions, TypeDefinitions) {
    let quantities = quantities(info);
    let types = quantities
        .iter()
        .map(|q| {
            let (name, quantity, unit) = q.spec();
            SimpleType { name, real: SimpleReal { quantity, unit, display_unit: q.display_unit() } }
        })
        .collect();
    (unit_definitions(&quantities), TypeDefinitions { types })
}

fn scalar_variable(v: &Variable) -> ScalarVariable {
    let start = start_text(&v.start);
    let value = match v.value_type {
        ValueType::Real => TypeElement::Real(RealXml {
            declared_type: v.quantity.map(|q| q.type_name()),
            unit: v.quantity.map(|q| q.unit_name()),
            display_unit: v.quantity.and_then(|q| q.display_unit()),
            min: v.range.min().map(format_real),
            max: v.range.max().map(format_real),
            start,
        }),
        ValueType::Integer => TypeElement::Integer(IntegerXml {
            min: v.range.min().map(|m| format!("{}", m as i64)),
            max: v.range.max().map(|m| format!("{}", m as i64)),
            start,
        }),
        ValueType::Boolean => TypeElement::Boolean(StartOnly { start }),
        ValueType::String => TypeElement::String(StartOnly { start }),
    };
    ScalarVariable {
        name: v.name.clone(),
        value_reference: v.value_reference,
        description: v.description.clone(),
        causality: causality_text(v.causality),
        variability: variability_text(v.variability),
        initial: v.initial().map(initial_text),
        value,
    }
}

/// One Unknown of ModelStructure: the output at 1-based `index` and the 1-based indices
/// of the knowns it depends on.
fn unknown(index: usize, knowns: Vec<usize>) -> Unknown {
    let list = |item: &dyn Fn(usize) -> String| knowns.iter().map(|&k| item(k)).collect::<Vec<_>>().join(" ");
    Unknown { index, dependencies: list(&|k| k.to_string()), dependencies_kind: list(&|_| "dependent".to_string()) }
}

/// The unknowns of ModelStructure by position in the variable table (0-based), each with
/// the positions of the knowns it depends on, ascending; both versions of the model
/// description write these (FMI 2.0 section 2.2.8, FMI 3.0 section 2.4.8).
///
/// * `outputs`: every output, depending on the inputs it declares as feedthrough (the
///   knowns at a communication point are the inputs).
/// * `initial_unknowns`: the outputs with `initial` approx or calculated, and the
///   calculated parameters (this Co-Simulation FMU exposes no states or derivatives), in
///   table order. The knowns of Initialization Mode are the inputs and the variables with
///   `initial="exact"`: an output depends on its feedthrough and initial-feedthrough
///   inputs and, unless it starts at one value whatever they are, on every exact variable
///   that is not an output (the parameters).
pub(crate) struct Structure {
    pub outputs: Vec<(usize, Vec<usize>)>,
    pub initial_unknowns: Vec<(usize, Vec<usize>)>,
}

pub(crate) fn structure(info: &ModelInfo) -> Structure {
    let position = |name: &str| info.variables.iter().position(|v| v.name == name);
    let inputs = |names: &[String]| -> Vec<usize> { names.iter().filter_map(|n| position(n)).collect() };
    let exact_knowns: Vec<usize> = info
        .variables
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality != Causality::Output && v.initial() == Some(Initial::Exact))
        .map(|(i, _)| i)
        .collect();
    let sorted = |mut knowns: Vec<usize>| {
        knowns.sort_unstable();
        knowns.dedup();
        knowns
    };
    let outputs = info
        .variables
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
        .map(|(i, v)| (i, sorted(inputs(&v.dependencies.feedthrough))))
        .collect();
    let initial_unknowns = info
        .variables
        .iter()
        .enumerate()
        .filter(|(_, v)| {
            (v.causality == Causality::Output
                && matches!(v.initial(), Some(Initial::Approx) | Some(Initial::Calculated)))
                || v.causality == Causality::CalculatedParameter
        })
        .map(|(i, v)| {
            let d = &v.dependencies;
            let mut knowns = inputs(&d.feedthrough);
            knowns.extend(inputs(&d.initial_inputs));
            if d.initial_parameters {
                knowns.extend(&exact_knowns);
            }
            (i, sorted(knowns))
        })
        .collect();
    Structure { outputs, initial_unknowns }
}

/// Outputs and initial unknowns with 1-based indices into ModelVariables (FMI 2.0).
fn model_structure(info: &ModelInfo) -> ModelStructure {
    let one_based = |(i, knowns): (usize, Vec<usize>)| unknown(i + 1, knowns.into_iter().map(|k| k + 1).collect());
    let listed = |unknowns: Vec<Unknown>| (!unknowns.is_empty()).then_some(Unknowns { unknowns });
    let structure = structure(info);
    ModelStructure {
        outputs: listed(structure.outputs.into_iter().map(one_based).collect()),
        initial_unknowns: listed(structure.initial_unknowns.into_iter().map(one_based).collect()),
    }
}

fn build(info: &ModelInfo, guid: String) -> FmiModelDescription {
    let (unit_definitions, type_definitions) = units_and_types(info);
    FmiModelDescription {
        fmi_version: "2.0",
        model_name: info.model_name.clone(),
        guid,
        description: info.description.clone(),
        author: info.publisher.author.to_string(),
        version: info.version.clone(),
        copyright: info.publisher.copyright,
        license: info.publisher.license,
        generation_tool: GENERATION_TOOL,
        generation_date_and_time: info.generation_date_and_time.clone(),
        variable_naming_convention: "structured",
        number_of_event_indicators: 0,
        co_simulation: CoSimulation {
            model_identifier: info.model_identifier.clone(),
            needs_execution_tool: false,
            can_handle_variable_communication_step_size: true,
            can_interpolate_inputs: false,
            max_output_derivative_order: 0,
            can_run_asynchronuously: false,
            can_be_instantiated_only_once_per_process: false,
            can_not_use_memory_management_functions: true,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            provides_directional_derivative: false,
        },
        unit_definitions,
        type_definitions,
        log_categories: log_categories("fmi2"),
        default_experiment: default_experiment(info),
        model_variables: ModelVariables { variables: info.variables.iter().map(scalar_variable).collect() },
        model_structure: model_structure(info),
    }
}

/// The XML text of a serde description: an XML declaration, then `root` indented by two.
pub(crate) fn render<T: Serialize>(root: &str, description: &T) -> String {
    let mut body = String::new();
    let mut serializer =
        quick_xml::se::Serializer::with_root(&mut body, Some(root)).expect("the root name is a valid XML name");
    serializer.indent(' ', 2);
    description.serialize(serializer).expect("the model description consists of strings, numbers and booleans only");
    format!("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n{body}\n")
}

/// A token of a description's text: the first 128 bits of its SHA-256, written as a GUID
/// in braces.
pub(crate) fn digest_token(text: &str) -> String {
    let digest = Sha256::digest(text.as_bytes());
    let hex: String = digest.iter().take(16).map(|b| format!("{b:02x}")).collect();
    format!("{{{}-{}-{}-{}-{}}}", &hex[0..8], &hex[8..12], &hex[12..16], &hex[16..20], &hex[20..32])
}

/// The GUID is a digest of the description written with an empty GUID and without
/// `generationDateAndTime`, so it changes exactly when anything an importer could rely on
/// changes, and never otherwise (not with the commit time of an unchanged model).
pub fn guid(info: &ModelInfo) -> String {
    let mut undated = build(info, String::new());
    undated.generation_date_and_time = None;
    digest_token(&render("fmiModelDescription", &undated))
}

/// The complete `modelDescription.xml` text, GUID included.
pub fn model_description_xml(info: &ModelInfo) -> String {
    render("fmiModelDescription", &build(info, guid(info)))
}
