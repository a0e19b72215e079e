//! The FMI 3.0 `modelDescription.xml` as serde types, filled from the same [`ModelInfo`]
//! as the FMI 2.0 one ([`crate::xml`]) and written with quick-xml. What differs from FMI
//! 2.0 (FMI 3.0 sections 2.4 and 4.4): one element per type (`Float64`, `Int32`,
//! `Boolean`, `String`) instead of `ScalarVariable`, `Float64Type` type definitions, an
//! `instantiationToken` instead of the GUID, the independent variable `time` (FMI 3.0
//! requires one), and ModelStructure entries that name value references instead of
//! indices. The FMI 2.0 Integer variables are `Int32`: the same 32-bit values, read and
//! written with fmi3GetInt32 / fmi3SetInt32.

use serde::Serialize;

use crate::units::Quantity;
use crate::variable::{Causality, ModelInfo, Value, ValueType, Variable};
use crate::xml::{
    causality_text, default_experiment, digest_token, format_real, initial_text, log_categories, quantities, render,
    start_text, structure, unit_definitions, variability_text, DefaultExperimentXml, LogCategories, UnitDefinitions,
    GENERATION_TOOL,
};

/// The name and description of the independent variable of the FMI 3.0 description; its
/// value reference is the one after the model's own variables
/// ([`ModelInfo::independent_value_reference`]).
pub const TIME_NAME: &str = "time";
pub const TIME_DESCRIPTION: &str = "Simulation time (the independent variable)";

#[derive(Serialize)]
struct FmiModelDescription {
    #[serde(rename = "@fmiVersion")]
    fmi_version: &'static str,
    #[serde(rename = "@modelName")]
    model_name: String,
    #[serde(rename = "@instantiationToken")]
    instantiation_token: String,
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

/// The capability flags say exactly what the `fmu` layer implements for FMI 3.0: no Event
/// Mode, no early return, no intermediate update, FMU states with serialization.
#[derive(Serialize)]
struct CoSimulation {
    #[serde(rename = "@modelIdentifier")]
    model_identifier: String,
    #[serde(rename = "@needsExecutionTool")]
    needs_execution_tool: bool,
    #[serde(rename = "@canBeInstantiatedOnlyOncePerProcess")]
    can_be_instantiated_only_once_per_process: bool,
    #[serde(rename = "@canGetAndSetFMUState")]
    can_get_and_set_fmu_state: bool,
    #[serde(rename = "@canSerializeFMUState")]
    can_serialize_fmu_state: bool,
    #[serde(rename = "@providesDirectionalDerivatives")]
    provides_directional_derivatives: bool,
    #[serde(rename = "@providesAdjointDerivatives")]
    provides_adjoint_derivatives: bool,
    #[serde(rename = "@canHandleVariableCommunicationStepSize")]
    can_handle_variable_communication_step_size: bool,
    #[serde(rename = "@maxOutputDerivativeOrder")]
    max_output_derivative_order: u32,
    #[serde(rename = "@providesIntermediateUpdate")]
    provides_intermediate_update: bool,
    #[serde(rename = "@mightReturnEarlyFromDoStep")]
    might_return_early_from_do_step: bool,
    #[serde(rename = "@hasEventMode")]
    has_event_mode: bool,
}

#[derive(Serialize)]
struct TypeDefinitions {
    #[serde(rename = "Float64Type")]
    types: Vec<Float64Type>,
}

#[derive(Serialize)]
struct Float64Type {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@quantity")]
    quantity: &'static str,
    #[serde(rename = "@unit")]
    unit: &'static str,
    #[serde(rename = "@displayUnit", skip_serializing_if = "Option::is_none")]
    display_unit: Option<&'static str>,
}

#[derive(Serialize)]
struct ModelVariables {
    #[serde(rename = "$value")]
    variables: Vec<VariableXml>,
}

/// The attributes every variable element has.
#[derive(Serialize)]
struct Common {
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
}

#[derive(Serialize)]
enum VariableXml {
    Float64(Float64Xml),
    Int32(Int32Xml),
    Boolean(BooleanXml),
    String(StringXml),
}

#[derive(Serialize)]
struct Float64Xml {
    #[serde(flatten)]
    common: Common,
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
struct Int32Xml {
    #[serde(flatten)]
    common: Common,
    #[serde(rename = "@min", skip_serializing_if = "Option::is_none")]
    min: Option<String>,
    #[serde(rename = "@max", skip_serializing_if = "Option::is_none")]
    max: Option<String>,
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    start: Option<String>,
}

#[derive(Serialize)]
struct BooleanXml {
    #[serde(flatten)]
    common: Common,
    #[serde(rename = "@start", skip_serializing_if = "Option::is_none")]
    start: Option<String>,
}

/// FMI 3.0 gives a String's start value as a `Start` child element.
#[derive(Serialize)]
struct StringXml {
    #[serde(flatten)]
    common: Common,
    #[serde(rename = "Start", skip_serializing_if = "Option::is_none")]
    start: Option<StringStart>,
}

#[derive(Serialize)]
struct StringStart {
    #[serde(rename = "@value")]
    value: String,
}

#[derive(Serialize)]
struct ModelStructure {
    #[serde(rename = "Output")]
    outputs: Vec<Unknown>,
    #[serde(rename = "InitialUnknown")]
    initial_unknowns: Vec<Unknown>,
}

#[derive(Serialize)]
struct Unknown {
    #[serde(rename = "@valueReference")]
    value_reference: u32,
    /// Value references of the knowns it depends on, ascending ("" = none).
    #[serde(rename = "@dependencies")]
    dependencies: String,
    /// One kind per dependency; always "dependent" (no structure is claimed).
    #[serde(rename = "@dependenciesKind")]
    dependencies_kind: String,
}

fn common(v: &Variable) -> Common {
    Common {
        name: v.name.clone(),
        value_reference: v.value_reference,
        description: v.description.clone(),
        causality: causality_text(v.causality),
        variability: variability_text(v.variability),
        initial: v.initial().map(initial_text),
    }
}

fn variable_xml(v: &Variable) -> VariableXml {
    let start = start_text(&v.start);
    match v.value_type {
        ValueType::Real => VariableXml::Float64(Float64Xml {
            common: common(v),
            declared_type: v.quantity.map(|q| q.type_name()),
            unit: v.quantity.map(|q| q.unit_name()),
            display_unit: v.quantity.and_then(|q| q.display_unit()),
            min: v.range.min().map(format_real),
            max: v.range.max().map(format_real),
            start,
        }),
        ValueType::Integer => VariableXml::Int32(Int32Xml {
            common: common(v),
            min: v.range.min().map(|m| format!("{}", m as i64)),
            max: v.range.max().map(|m| format!("{}", m as i64)),
            start,
        }),
        ValueType::Boolean => VariableXml::Boolean(BooleanXml { common: common(v), start }),
        ValueType::String => VariableXml::String(StringXml {
            common: common(v),
            start: match &v.start {
                Some(Value::String(s)) => Some(StringStart { value: s.clone() }),
                _ => None,
            },
        }),
    }
}

/// The independent variable FMI 3.0 requires: time in seconds, after the model's own
/// variables.
pub fn time_variable(info: &ModelInfo) -> Variable {
    let mut time = Variable::real(info.independent_value_reference(), TIME_NAME, TIME_DESCRIPTION);
    time.causality = Causality::Independent;
    time
}

/// One Unknown per table position, with the value references (the positions) of its knowns.
fn unknown((i, knowns): (usize, Vec<usize>)) -> Unknown {
    let list = |item: &dyn Fn(usize) -> String| knowns.iter().map(|&k| item(k)).collect::<Vec<_>>().join(" ");
    Unknown {
        value_reference: i as u32,
        dependencies: list(&|k| k.to_string()),
        dependencies_kind: list(&|_| "dependent".to_string()),
    }
}

fn build(info: &ModelInfo, instantiation_token: String) -> FmiModelDescription {
    // The unit of time, "s", is declared even where no variable of the model has it.
    let mut quantities = quantities(info);
    if !quantities.contains(&Quantity::Time) {
        quantities.push(Quantity::Time);
        quantities.sort();
    }
    let unit_definitions = unit_definitions(&quantities);
    let type_definitions = TypeDefinitions {
        types: quantities
            .iter()
            .map(|q| {
                let (name, quantity, unit) = q.spec();
                Float64Type { name, quantity, unit, display_unit: q.display_unit() }
            })
            .collect(),
    };
    let mut variables: Vec<VariableXml> = info.variables.iter().map(variable_xml).collect();
    let time = time_variable(info);
    variables.push(VariableXml::Float64(Float64Xml {
        common: common(&time),
        declared_type: None,
        unit: Some(Quantity::Time.unit_name()),
        display_unit: None,
        min: None,
        max: None,
        start: None,
    }));
    let structure = structure(info);
    FmiModelDescription {
        fmi_version: "3.0",
        model_name: info.model_name.clone(),
        instantiation_token,
        description: info.description.clone(),
        author: info.publisher.author.to_string(),
        version: info.version.clone(),
        copyright: info.publisher.copyright,
        license: info.publisher.license,
        generation_tool: GENERATION_TOOL,
        generation_date_and_time: info.generation_date_and_time.clone(),
        variable_naming_convention: "structured",
        co_simulation: CoSimulation {
            model_identifier: info.model_identifier.clone(),
            needs_execution_tool: false,
            can_be_instantiated_only_once_per_process: false,
            can_get_and_set_fmu_state: true,
            can_serialize_fmu_state: true,
            provides_directional_derivatives: false,
            provides_adjoint_derivatives: false,
            can_handle_variable_communication_step_size: true,
            max_output_derivative_order: 0,
            provides_intermediate_update: false,
            might_return_early_from_do_step: false,
            has_event_mode: false,
        },
        unit_definitions,
        type_definitions,
        log_categories: log_categories("fmi3"),
        default_experiment: default_experiment(info),
        model_variables: ModelVariables { variables },
        model_structure: ModelStructure {
            outputs: structure.outputs.into_iter().map(unknown).collect(),
            initial_unknowns: structure.initial_unknowns.into_iter().map(unknown).collect(),
        },
    }
}

/// The instantiationToken: a digest of the FMI 3.0 description written with an empty
/// token and without `generationDateAndTime`, as the FMI 2.0 GUID is of its description
/// ([`crate::xml::guid`]); the two differ, so neither version's FMU states or instances
/// are taken for the other's.
pub fn instantiation_token(info: &ModelInfo) -> String {
    let mut undated = build(info, String::new());
    undated.generation_date_and_time = None;
    digest_token(&render("fmiModelDescription", &undated))
}

/// The complete FMI 3.0 `modelDescription.xml` text, instantiationToken included.
pub fn model_description_xml3(info: &ModelInfo) -> String {
    render("fmiModelDescription", &build(info, instantiation_token(info)))
}
