//! What the FMI 2.0 and FMI 3.0 standards prescribe, transcribed from their text
//! independently of the layer's code, so that the harness checks the layer against the
//! standards rather than against itself.

use fmu::{Function, State};
use model_description::{FmiVersion, ValueType};

/// The FMI 2.0 Co-Simulation state table (section 4.2.4), transcribed from the standard
/// independently of the layer: columns in the order of [`State::ALL`] (Instantiated,
/// InitializationMode, StepComplete, StepInProgress, StepFailed, StepCanceled, Terminated,
/// Error, Fatal).
pub fn standard_table(f: Function) -> [u8; 9] {
    use Function::*;
    match f {
        SetDebugLogging => [1, 1, 1, 1, 1, 1, 1, 1, 0],
        FreeInstance | Reset => [1, 1, 1, 0, 1, 1, 1, 1, 0],
        SetupExperiment | EnterInitializationMode => [1, 0, 0, 0, 0, 0, 0, 0, 0],
        ExitInitializationMode => [0, 1, 0, 0, 0, 0, 0, 0, 0],
        Terminate => [0, 0, 1, 0, 1, 0, 0, 0, 0],
        GetReal | GetInteger | GetBoolean | GetString | GetDirectionalDerivative => [0, 1, 1, 0, 1, 1, 1, 1, 0],
        SetReal | SetInteger | SetBoolean | SetString | SetRealInputDerivatives => [1, 1, 1, 0, 0, 0, 0, 0, 0],
        GetFMUstate | SetFMUstate | FreeFMUstate | SerializedFMUstateSize | SerializeFMUstate | DeSerializeFMUstate => {
            [1, 1, 1, 0, 1, 1, 1, 1, 0]
        }
        GetRealOutputDerivatives => [0, 0, 1, 0, 1, 1, 1, 1, 0],
        DoStep => [0, 0, 1, 0, 0, 0, 0, 0, 0],
        CancelStep => [0, 0, 0, 1, 0, 0, 0, 0, 0],
        GetStatus | GetRealStatus | GetIntegerStatus | GetBooleanStatus | GetStringStatus => {
            [0, 0, 1, 1, 1, 0, 1, 0, 0]
        }
    }
}

/// Whether the standard allows `f` in `state`.
pub fn standard_allows(f: Function, state: State) -> bool {
    let i = State::ALL.iter().position(|s| *s == state).unwrap();
    standard_table(f)[i] == 1
}

/// The FMI 3.0 Co-Simulation state machine (sections 2.3 and 4.2) for an FMU instantiated
/// with `eventModeUsed = false` that declares no clocks and no structural parameters,
/// transcribed from the standard: columns in the order of [`State::ALL`], Instantiated,
/// Initialization Mode, Step Mode (the shared `StepComplete`) and Terminated being FMI
/// 3.0's states (the FMI 2.0 columns, and Error and Fatal, are all 0).
pub fn standard3_table(f: fmu::fmi3::Function) -> [u8; 9] {
    use fmu::fmi3::Function::*;
    match f {
        // super state FMU State Settable: any state until the instance is freed
        SetDebugLogging
        | FreeInstance
        | Reset
        | GetFMUState
        | SetFMUState
        | FreeFMUState
        | SerializedFMUStateSize
        | SerializeFMUState
        | DeserializeFMUState => [1, 1, 1, 0, 0, 0, 1, 0, 0],
        // the dependencies functions are common functions without a state restriction
        GetNumberOfVariableDependencies | GetVariableDependencies => [1, 1, 1, 0, 0, 0, 1, 0, 0],
        EnterInitializationMode => [1, 0, 0, 0, 0, 0, 0, 0, 0],
        ExitInitializationMode => [0, 1, 0, 0, 0, 0, 0, 0, 0],
        // super state Initialized (Step Mode; Event Mode is never entered)
        Terminate => [0, 0, 1, 0, 0, 0, 0, 0, 0],
        // Instantiated gives the start values; Terminated the final values
        GetFloat32 | GetFloat64 | GetInt8 | GetUInt8 | GetInt16 | GetUInt16 | GetInt32 | GetUInt32 | GetInt64
        | GetUInt64 | GetBoolean | GetString | GetBinary => [1, 1, 1, 0, 0, 0, 1, 0, 0],
        SetFloat32 | SetFloat64 | SetInt8 | SetUInt8 | SetInt16 | SetUInt16 | SetInt32 | SetUInt32 | SetInt64
        | SetUInt64 | SetBoolean | SetString | SetBinary => [1, 1, 1, 0, 0, 0, 0, 0, 0],
        GetDirectionalDerivative | GetAdjointDerivative => [0, 1, 1, 0, 0, 0, 1, 0, 0],
        GetOutputDerivatives => [0, 0, 1, 0, 0, 0, 1, 0, 0],
        // the intervals and shifts of clocks in Initialization Mode (Event Mode never)
        GetIntervalDecimal | GetIntervalFraction | GetShiftDecimal | GetShiftFraction | SetIntervalDecimal
        | SetIntervalFraction | SetShiftDecimal | SetShiftFraction => [0, 1, 0, 0, 0, 0, 0, 0, 0],
        DoStep => [0, 0, 1, 0, 0, 0, 0, 0, 0],
        // Event Mode's functions (not with eventModeUsed = false), Configuration Mode's
        // (not without structural parameters), Model Exchange's and Scheduled Execution's
        EnterEventMode
        | GetClock
        | SetClock
        | EvaluateDiscreteStates
        | UpdateDiscreteStates
        | EnterStepMode
        | EnterConfigurationMode
        | ExitConfigurationMode
        | EnterContinuousTimeMode
        | CompletedIntegratorStep
        | SetTime
        | SetContinuousStates
        | GetContinuousStateDerivatives
        | GetEventIndicators
        | GetContinuousStates
        | GetNominalsOfContinuousStates
        | GetNumberOfEventIndicators
        | GetNumberOfContinuousStates
        | ActivateModelPartition => [0; 9],
    }
}

/// Whether FMI 3.0 allows `f` in `state` (for the FMU of [`standard3_table`]).
pub fn standard3_allows(f: fmu::fmi3::Function, state: State) -> bool {
    let i = State::ALL.iter().position(|s| *s == state).unwrap();
    standard3_table(f)[i] == 1
}

/// The state an instance is in after a call that returned an error because it was made in
/// a state that does not allow it or with an argument the FMU refuses: FMI 2.0 leaves the
/// state to the FMU, and this project's FMUs keep it (so the importer can correct the
/// call); FMI 3.0: "If any function called in super state FMU State Settable returns
/// fmi3Error, the FMU enters state Terminated" (section 2.3.1).
pub fn after_refusal(version: FmiVersion, state: State) -> State {
    match version {
        FmiVersion::Fmi2 => state,
        FmiVersion::Fmi3 => State::Terminated,
    }
}

/// One variable as the FMU's `modelDescription.xml` declares it: what a master relies on,
/// read from the XML text rather than from the layer's table types.
#[derive(Clone, Debug, PartialEq)]
pub struct Declared {
    pub name: String,
    pub value_reference: u32,
    pub value_type: ValueType,
    /// The attributes as written, with the standard's defaults for absent ones
    /// (causality `local`, variability `continuous`, initial from section 2.2.7).
    pub causality: String,
    pub variability: String,
    pub initial: Option<String>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub start: Option<String>,
}

impl Declared {
    /// Whether the standard (section 4.2.4, conditions 1, 3 and 6 of the Co-Simulation
    /// state table) lets a master call fmi2Set* on this variable in `state`.
    pub fn settable_in(&self, state: State) -> bool {
        let non_constant = self.variability != "constant";
        let initial = self.initial.as_deref();
        match state {
            State::Instantiated => non_constant && matches!(initial, Some("exact") | Some("approx")),
            State::InitializationMode => (non_constant && initial == Some("exact")) || self.causality == "input",
            State::StepComplete => {
                self.causality == "input" || (self.causality == "parameter" && self.variability == "tunable")
            }
            _ => false,
        }
    }

    /// Whether a number lies inside `[min, max]` (the XML's bounds are inclusive).
    pub fn within_bounds(&self, x: f64) -> bool {
        !x.is_nan() && !self.min.is_some_and(|m| x < m) && !self.max.is_some_and(|m| x > m)
    }

    /// The start value as a number, if it is one.
    pub fn start_number(&self) -> Option<f64> {
        self.start.as_deref().and_then(|s| s.parse().ok())
    }
}

/// What a master reads from a model description: its variables and log categories.
pub struct ModelDescription(pub Vec<Declared>, pub Vec<String>);

impl ModelDescription {
    pub fn parse(xml: &str) -> Self {
        ModelDescription(declared_variables(xml), declared_log_categories(xml))
    }
}

/// The default `initial` of FMI 2.0 section 2.2.7 (FMI 3.0 table 22 gives the same for
/// these causalities) where the attribute is absent.
fn default_initial(causality: &str, variability: &str) -> Option<&'static str> {
    match (causality, variability) {
        (_, "constant") | ("input", _) | ("independent", _) => None,
        ("parameter", _) => Some("exact"),
        _ => Some("calculated"),
    }
}

/// The value type of an FMI 3.0 variable element this harness knows (the types of these FMUs).
fn fmi3_type(element: &str) -> Option<&'static str> {
    match element {
        "Float64" => Some("Real"),
        "Int32" => Some("Integer"),
        "Boolean" => Some("Boolean"),
        "String" => Some("String"),
        _ => None,
    }
}

/// Every variable of a model description, in document order: FMI 2.0's `ScalarVariable`
/// elements with their type element, or FMI 3.0's typed elements (`Float64`, `Int32`,
/// `Boolean`, `String`, a String's start in its `Start` child) under `ModelVariables`.
pub fn declared_variables(xml: &str) -> Vec<Declared> {
    use quick_xml::events::Event;
    let mut reader = quick_xml::Reader::from_str(xml);
    let mut out = Vec::new();
    let mut current: Option<Vec<(String, String)>> = None;
    let mut in_variables = false;
    // an FMI 3.0 String with a <Start> child still to read
    let mut pending3: Option<Vec<(String, String)>> = None;
    loop {
        let event = reader.read_event().expect("the model description is well-formed XML");
        let empty = matches!(event, Event::Empty(_));
        match event {
            Event::Start(e) | Event::Empty(e) => {
                let attributes: Vec<(String, String)> = e
                    .attributes()
                    .map(|a| {
                        let a = a.expect("well-formed attribute");
                        (String::from_utf8_lossy(a.key.as_ref()).into_owned(), a.unescape_value().unwrap().into_owned())
                    })
                    .collect();
                let element = String::from_utf8_lossy(e.name().as_ref()).into_owned();
                if element == "ModelVariables" {
                    in_variables = !empty;
                } else if element == "ScalarVariable" {
                    current = Some(attributes);
                } else if let Some(variable) = current.take() {
                    out.push(declared(variable, &element, attributes));
                } else if let (true, Some(kind)) = (in_variables, fmi3_type(&element)) {
                    if empty {
                        out.push(declared(attributes.clone(), kind, attributes));
                    } else {
                        pending3 = Some(attributes);
                    }
                } else if element == "Start" {
                    if let Some(attributes) = pending3.take() {
                        let mut with_start = attributes.clone();
                        with_start.extend(start_value(&e));
                        out.push(declared(attributes, "String", with_start));
                    }
                }
            }
            Event::End(e) => {
                let element = String::from_utf8_lossy(e.name().as_ref()).into_owned();
                if element == "ModelVariables" {
                    in_variables = false;
                } else if let Some(attributes) = pending3.take() {
                    // a typed element with children but no Start (none of these FMUs' cases)
                    let kind = fmi3_type(&element).unwrap_or("String");
                    out.push(declared(attributes.clone(), kind, attributes));
                }
            }
            Event::Eof => break,
            _ => {}
        }
    }
    out
}

/// A `Start value="..."` element's value as the `start` attribute of its variable.
fn start_value(start: &quick_xml::events::BytesStart) -> Option<(String, String)> {
    start
        .attributes()
        .filter_map(Result::ok)
        .find(|a| a.key.as_ref() == b"value")
        .map(|a| ("start".to_string(), a.unescape_value().unwrap().into_owned()))
}

fn declared(variable: Vec<(String, String)>, element: &str, type_attributes: Vec<(String, String)>) -> Declared {
    let get = |list: &[(String, String)], key: &str| list.iter().find(|(k, _)| k == key).map(|(_, v)| v.clone());
    let causality = get(&variable, "causality").unwrap_or_else(|| "local".into());
    let variability = get(&variable, "variability").unwrap_or_else(|| "continuous".into());
    let initial = get(&variable, "initial").or_else(|| default_initial(&causality, &variability).map(String::from));
    let number = |key: &str| get(&type_attributes, key).map(|v| v.parse::<f64>().expect("a number"));
    Declared {
        name: get(&variable, "name").expect("a name"),
        value_reference: get(&variable, "valueReference").expect("a value reference").parse().expect("a number"),
        value_type: match element {
            "Real" => ValueType::Real,
            "Integer" => ValueType::Integer,
            "Boolean" => ValueType::Boolean,
            "String" => ValueType::String,
            other => panic!("unexpected type element {other}"),
        },
        causality,
        variability,
        initial,
        min: number("min"),
        max: number("max"),
        start: get(&type_attributes, "start"),
    }
}

/// One `Unknown` of `ModelStructure` as the XML declares it, with names for indices.
#[derive(Clone, Debug, PartialEq)]
pub struct DeclaredUnknown {
    pub name: String,
    /// The knowns it depends on; `None` when the attribute is absent, which FMI 2.0
    /// (section 2.2.8) reads as "depends on all knowns".
    pub dependencies: Option<Vec<String>>,
}

/// `ModelStructure/Outputs` and `ModelStructure/InitialUnknowns` of a model description.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DeclaredStructure {
    pub outputs: Vec<DeclaredUnknown>,
    pub initial_unknowns: Vec<DeclaredUnknown>,
}

impl DeclaredUnknown {
    /// Whether the declaration allows this unknown to change when `known` changes.
    pub fn may_depend_on(&self, known: &str) -> bool {
        self.dependencies.as_ref().is_none_or(|list| list.iter().any(|d| d == known))
    }
}

/// The ModelStructure of a model description, with variable names for FMI 2.0's indices
/// (1-based positions in ModelVariables, `Outputs/Unknown`, `InitialUnknowns/Unknown`)
/// and FMI 3.0's value references (`Output`, `InitialUnknown`).
pub fn declared_model_structure(xml: &str) -> DeclaredStructure {
    use quick_xml::events::Event;
    let variables = declared_variables(xml);
    let name_at = |index: &str| -> String {
        let i: usize = index.parse().expect("an index");
        variables
            .get(i - 1)
            .map(|v| v.name.clone())
            .unwrap_or_else(|| panic!("ModelStructure index {i} is no variable"))
    };
    let name_of = |vr: &str| -> String {
        let vr: u32 = vr.parse().expect("a value reference");
        variables
            .iter()
            .find(|v| v.value_reference == vr)
            .map(|v| v.name.clone())
            .unwrap_or_else(|| panic!("ModelStructure value reference {vr} is no variable"))
    };
    let mut reader = quick_xml::Reader::from_str(xml);
    let mut out = DeclaredStructure::default();
    let mut section = String::new();
    loop {
        match reader.read_event().expect("the model description is well-formed XML") {
            Event::Start(e) | Event::Empty(e) => {
                let element = String::from_utf8_lossy(e.name().as_ref()).into_owned();
                let attribute = |key: &[u8]| {
                    e.attributes()
                        .filter_map(Result::ok)
                        .find(|a| a.key.as_ref() == key)
                        .map(|a| a.unescape_value().unwrap().into_owned())
                };
                let unknown = |resolve: &dyn Fn(&str) -> String, key: &[u8]| DeclaredUnknown {
                    name: resolve(&attribute(key).expect("an index or value reference")),
                    dependencies: attribute(b"dependencies").map(|list| list.split_whitespace().map(resolve).collect()),
                };
                match element.as_str() {
                    "Outputs" | "Derivatives" | "InitialUnknowns" => section = element,
                    "Unknown" => match section.as_str() {
                        "Outputs" => out.outputs.push(unknown(&name_at, b"index")),
                        "InitialUnknowns" => out.initial_unknowns.push(unknown(&name_at, b"index")),
                        _ => {}
                    },
                    "Output" => out.outputs.push(unknown(&name_of, b"valueReference")),
                    "InitialUnknown" => out.initial_unknowns.push(unknown(&name_of, b"valueReference")),
                    _ => {}
                }
            }
            Event::Eof => break,
            _ => {}
        }
    }
    out
}

/// The names of the `LogCategories` a model description declares.
pub fn declared_log_categories(xml: &str) -> Vec<String> {
    use quick_xml::events::Event;
    let mut reader = quick_xml::Reader::from_str(xml);
    let mut out = Vec::new();
    loop {
        match reader.read_event().expect("the model description is well-formed XML") {
            Event::Start(e) | Event::Empty(e) if e.name().as_ref() == b"Category" => {
                let name = e.attributes().filter_map(Result::ok).find(|a| a.key.as_ref() == b"name");
                out.extend(name.map(|a| a.unescape_value().unwrap().into_owned()));
            }
            Event::Eof => break,
            _ => {}
        }
    }
    out
}

/// What the standard and any usable FMU imply for a call's outcome.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    Accept,
    Refuse,
    /// Either answer is acceptable (the standard leaves it to the FMU).
    Either,
}

/// How fmi2DoStep must treat `current_communication_point` `t` against the instance's
/// `time` (the end of the last step, FMI 2.0 section 4.2.2). A master computes the point
/// by adding step sizes in floating point, so an FMU that works with real masters accepts
/// a difference of round-off size (a few ulps), and refuses a point that lies clearly
/// elsewhere (a millionth of the time, or of a second, away); in between either.
pub fn communication_point(t: f64, time: f64) -> Verdict {
    if !t.is_finite() {
        return Verdict::Refuse;
    }
    let difference = (t - time).abs();
    let scale = time.abs().max(t.abs()).max(1.0);
    if difference <= 16.0 * f64::EPSILON * scale {
        Verdict::Accept
    } else if difference > 1e-6 * scale {
        Verdict::Refuse
    } else {
        Verdict::Either
    }
}

/// Whether a step ending at `end` must be refused for passing the `stopTime` given in
/// fmi2SetupExperiment: not if it ends at or before it, certainly if it ends clearly
/// after it; within round-off either.
pub fn passes_stop_time(end: f64, stop: f64) -> Verdict {
    if end <= stop {
        Verdict::Accept
    } else if end - stop > 1e-6 * stop.abs().max(1.0) {
        Verdict::Refuse
    } else {
        Verdict::Either
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn communication_points() {
        assert_eq!(communication_point(0.0, 0.0), Verdict::Accept);
        assert_eq!(communication_point(f64::from_bits(1.0f64.to_bits() + 3), 1.0), Verdict::Accept);
        assert_eq!(communication_point(1.0 + 1e-9, 1.0), Verdict::Either);
        assert_eq!(communication_point(1.001, 1.0), Verdict::Refuse);
        assert_eq!(communication_point(f64::NAN, 1.0), Verdict::Refuse);
        assert_eq!(passes_stop_time(1.0, 1.0), Verdict::Accept);
        assert_eq!(passes_stop_time(1.1, 1.0), Verdict::Refuse);
    }

    #[test]
    fn reads_the_declared_attributes() {
        let xml = r#"<?xml version="1.0"?><fmiModelDescription><ModelVariables>
            <ScalarVariable name="p" valueReference="3" causality="parameter" variability="fixed" initial="exact">
              <Real min="0" max="1e3" start="2.5"/></ScalarVariable>
            <ScalarVariable name="u" valueReference="4" causality="input"><Boolean start="false"/></ScalarVariable>
            <ScalarVariable name="y" valueReference="5" causality="output"><Integer/></ScalarVariable>
            </ModelVariables></fmiModelDescription>"#;
        let v = declared_variables(xml);
        assert_eq!(v.len(), 3);
        assert_eq!(
            (v[0].value_reference, v[0].min, v[0].max, v[0].start_number()),
            (3, Some(0.0), Some(1e3), Some(2.5))
        );
        assert_eq!(
            (v[1].value_type, v[1].variability.as_str(), v[1].initial.clone()),
            (ValueType::Boolean, "continuous", None)
        );
        assert_eq!(v[2].initial.as_deref(), Some("calculated"));
        assert!(v[0].settable_in(State::Instantiated) && !v[0].settable_in(State::StepComplete));
        assert!(!v[1].settable_in(State::Instantiated) && v[1].settable_in(State::StepComplete));
        assert!(!v[2].settable_in(State::InitializationMode));
    }
}
