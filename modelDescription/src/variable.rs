//! A model's variable table: the one source for value references, types, causality,
//! start values, units and ranges. The FMI layer checks calls against it and the XML
//! writer describes it, so the two cannot disagree.

use crate::range::{Bound, Range};
use crate::units::Quantity;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
    Independent,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ValueType {
    Real,
    Integer,
    Boolean,
    String,
}

/// A value of any FMI 2.0 scalar type.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
}

impl Value {
    pub fn value_type(&self) -> ValueType {
        match self {
            Value::Real(_) => ValueType::Real,
            Value::Integer(_) => ValueType::Integer,
            Value::Boolean(_) => ValueType::Boolean,
            Value::String(_) => ValueType::String,
        }
    }
}

/// One scalar variable. Built with the constructors and chained setters below, e.g.
/// `Variable::real(3, "load.m", "inertia load m").parameter().start_real(37.0).quantity(Quantity::Mass)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Variable {
    pub value_reference: u32,
    pub name: String,
    pub description: String,
    pub causality: Causality,
    pub variability: Variability,
    pub start: Option<Value>,
    pub value_type: ValueType,
    pub quantity: Option<Quantity>,
    /// Allowed values; the XML's `min` and `max` are its ends.
    pub range: Range,
    /// What an output depends on (its entries in ModelStructure); unused for the others.
    pub dependencies: Dependencies,
}

/// The knowns an output depends on, as FMI 2.0's ModelStructure states them (section
/// 2.2.8). At a communication point the knowns are the inputs: an output that depends on
/// none changes only through fmi2DoStep. In Initialization Mode the knowns are the inputs
/// and the variables with `initial = "exact"` (every parameter of these FMUs).
#[derive(Clone, Debug, PartialEq)]
pub struct Dependencies {
    /// Inputs whose value set at a communication point reaches the output at that same
    /// point (direct feedthrough); they are its dependencies in `Outputs`, and also in
    /// `InitialUnknowns`.
    pub feedthrough: Vec<String>,
    /// Further inputs the output is computed from in Initialization Mode only.
    pub initial_inputs: Vec<String>,
    /// Whether the value after initialization is computed from the parameters; false for
    /// an output that starts at one value whatever they are.
    pub initial_parameters: bool,
}

impl Default for Dependencies {
    /// No feedthrough; after initialization computed from the parameters only.
    fn default() -> Self {
        Dependencies { feedthrough: Vec::new(), initial_inputs: Vec::new(), initial_parameters: true }
    }
}

impl Variable {
    fn new(value_type: ValueType, value_reference: u32, name: &str, description: &str) -> Self {
        Variable {
            value_reference,
            name: name.to_string(),
            description: description.to_string(),
            causality: Causality::Local,
            variability: if value_type == ValueType::Real { Variability::Continuous } else { Variability::Discrete },
            start: None,
            value_type,
            quantity: None,
            range: Range::ANY,
            dependencies: Dependencies::default(),
        }
    }

    pub fn real(value_reference: u32, name: &str, description: &str) -> Self {
        Self::new(ValueType::Real, value_reference, name, description)
    }
    pub fn integer(value_reference: u32, name: &str, description: &str) -> Self {
        Self::new(ValueType::Integer, value_reference, name, description)
    }
    pub fn boolean(value_reference: u32, name: &str, description: &str) -> Self {
        Self::new(ValueType::Boolean, value_reference, name, description)
    }
    pub fn string(value_reference: u32, name: &str, description: &str) -> Self {
        Self::new(ValueType::String, value_reference, name, description)
    }

    /// A fixed parameter: set before initialisation, constant afterwards.
    pub fn parameter(mut self) -> Self {
        self.causality = Causality::Parameter;
        self.variability = Variability::Fixed;
        self
    }
    pub fn input(mut self) -> Self {
        self.causality = Causality::Input;
        self
    }
    pub fn output(mut self) -> Self {
        self.causality = Causality::Output;
        self
    }
    pub fn constant(mut self) -> Self {
        self.causality = Causality::Output;
        self.variability = Variability::Constant;
        self
    }
    pub fn discrete(mut self) -> Self {
        self.variability = Variability::Discrete;
        self
    }
    pub fn start(mut self, value: Value) -> Self {
        self.start = Some(value);
        self
    }
    pub fn start_real(self, value: f64) -> Self {
        self.start(Value::Real(value))
    }
    pub fn start_integer(self, value: i32) -> Self {
        self.start(Value::Integer(value))
    }
    pub fn start_boolean(self, value: bool) -> Self {
        self.start(Value::Boolean(value))
    }
    pub fn quantity(mut self, quantity: Quantity) -> Self {
        self.quantity = Some(quantity);
        self
    }
    pub fn min(mut self, min: f64) -> Self {
        self.range.lo = Bound::Closed(min);
        self
    }
    pub fn max(mut self, max: f64) -> Self {
        self.range.hi = Bound::Closed(max);
        self
    }
    pub fn range(self, min: f64, max: f64) -> Self {
        self.min(min).max(max)
    }
    /// A tunable parameter: settable between communication steps too.
    pub fn tunable(mut self) -> Self {
        self.variability = Variability::Tunable;
        self
    }
    /// An output that follows `input` within a communication point.
    pub fn feedthrough(mut self, input: &str) -> Self {
        self.dependencies.feedthrough.push(input.to_string());
        self
    }

    /// The `initial` attribute FMI 2.0 requires for this causality/variability, derived
    /// rather than declared: variables with a start value are `exact`, outputs without
    /// one are `calculated` (FMI 2.0 section 2.2.7, table of allowed combinations).
    pub fn initial(&self) -> Option<Initial> {
        match (self.causality, self.variability) {
            (_, Variability::Constant) => None,
            (Causality::Input, _) | (Causality::Independent, _) => None,
            (Causality::Parameter, _) => Some(Initial::Exact),
            (Causality::CalculatedParameter, _) => Some(Initial::Calculated),
            (Causality::Output, _) | (Causality::Local, _) => {
                Some(if self.start.is_some() { Initial::Exact } else { Initial::Calculated })
            }
        }
    }

    /// Whether the value may be written with fmi2Set* before initialisation ends.
    pub fn settable_before_step_mode(&self) -> bool {
        self.variability != Variability::Constant
            && (self.causality == Causality::Input
                || matches!(self.initial(), Some(Initial::Exact) | Some(Initial::Approx)))
            && self.causality != Causality::Output
            && self.causality != Causality::CalculatedParameter
    }

    /// Whether the value may be written with fmi2Set* in step mode.
    pub fn settable_in_step_mode(&self) -> bool {
        self.causality == Causality::Input
            || (self.causality == Causality::Parameter && self.variability == Variability::Tunable)
    }

    /// The declared interval `[min, max]` as text, e.g. `[0, 0.3]` or `[0, inf)`.
    pub fn range_text(&self) -> String {
        self.range.declared_text()
    }
}

/// Static facts about a model that its description and its FMU share.
#[derive(Clone, Debug)]
pub struct ModelInfo {
    pub model_name: String,
    pub model_identifier: String,
    pub description: String,
    pub version: String,
    /// Author, copyright and licence.
    pub publisher: Publisher,
    pub variables: Vec<Variable>,
    pub default_experiment: DefaultExperiment,
    /// Blocks of documentation/index.html after its generated header.
    pub documentation: Vec<Doc>,
    /// `generationDateAndTime` (ISO 8601, UTC), set by the packer from the commit time;
    /// not part of the GUID, so the GUID of an unchanged model stays the same.
    pub generation_date_and_time: Option<String>,
}

/// Who publishes a model and under which terms: the description's `author`,
/// `copyright` and `license`, and the licence texts the packer puts into the FMU's
/// `documentation/` folder, where index.html links them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Publisher {
    pub author: &'static str,
    pub copyright: &'static str,
    pub license: &'static str,
    /// (file name inside `documentation/`, text).
    pub license_files: &'static [(&'static str, &'static str)],
}

/// One block of documentation/index.html; text is HTML-escaped by the writer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Doc {
    Heading(&'static str),
    Paragraph(&'static str),
    Table { caption: &'static str, header: &'static [&'static str], rows: &'static [&'static [&'static str]] },
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DefaultExperiment {
    pub start_time: f64,
    pub stop_time: f64,
    pub step_size: f64,
}

/// Log categories every FMU of this project declares; the FMI layer filters on them.
pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    ("logEvents", "Mode changes, valve switches and other discrete events"),
    ("logStatusWarning", "Messages logged with status fmi2Warning"),
    ("logStatusDiscard", "Messages logged with status fmi2Discard"),
    ("logStatusError", "Messages logged with status fmi2Error (always passed to the logger)"),
    ("logStatusFatal", "Messages logged with status fmi2Fatal (always passed to the logger)"),
    ("logAll", "Every message"),
];

impl ModelInfo {
    pub fn variable(&self, value_reference: u32) -> Option<&Variable> {
        self.variables.iter().find(|v| v.value_reference == value_reference)
    }

    pub fn variable_by_name(&self, name: &str) -> Option<&Variable> {
        self.variables.iter().find(|v| v.name == name)
    }

    /// The value reference of the independent variable (time) that FMI 3.0 requires: the
    /// one after the model's own variables, so that theirs are the same in both versions.
    pub fn independent_value_reference(&self) -> u32 {
        self.variables.len() as u32
    }

    /// Checks the table itself: unique value references and names, start values of
    /// the declared type, starts within range, parameters and inputs having starts.
    pub fn check(&self) -> Result<(), String> {
        for (i, v) in self.variables.iter().enumerate() {
            for w in &self.variables[..i] {
                if w.value_reference == v.value_reference {
                    return Err(format!("{} and {} share value reference {}", w.name, v.name, v.value_reference));
                }
                if w.name == v.name {
                    return Err(format!("variable name {} appears twice", v.name));
                }
            }
            if let Some(start) = &v.start {
                if start.value_type() != v.value_type {
                    return Err(format!("{}: start value of the wrong type", v.name));
                }
                if let Value::Real(x) = start {
                    if !x.is_finite() || !v.range.within_declared(*x) {
                        return Err(format!("{}: start {x} outside {}", v.name, v.range_text()));
                    }
                }
                if let Value::Integer(x) = start {
                    let x = *x as f64;
                    if !v.range.within_declared(x) {
                        return Err(format!("{}: start {x} outside {}", v.name, v.range_text()));
                    }
                }
            }
            let needs_start = matches!(v.causality, Causality::Parameter | Causality::Input)
                || v.variability == Variability::Constant;
            if needs_start && v.start.is_none() {
                return Err(format!("{} needs a start value", v.name));
            }
            if v.quantity.is_some() && v.value_type != ValueType::Real {
                return Err(format!("{}: only Real variables carry units", v.name));
            }
            if v.variability == Variability::Continuous && v.value_type != ValueType::Real {
                return Err(format!("{}: only Real variables can be continuous", v.name));
            }
            if v.description.trim().is_empty() {
                return Err(format!("{} has no description", v.name));
            }
            if v.variability == Variability::Tunable && v.causality != Causality::Parameter {
                return Err(format!("{}: only parameters can be tunable", v.name));
            }
            self.check_dependencies(v)?;
        }
        crate::naming::check_naming(&self.variables)
    }

    /// Dependencies name inputs of this model, and only outputs have any.
    fn check_dependencies(&self, v: &Variable) -> Result<(), String> {
        let d = &v.dependencies;
        if v.causality != Causality::Output {
            if !d.feedthrough.is_empty() || !d.initial_inputs.is_empty() || !d.initial_parameters {
                return Err(format!("{}: only outputs declare dependencies", v.name));
            }
            return Ok(());
        }
        for name in d.feedthrough.iter().chain(&d.initial_inputs) {
            match self.variable_by_name(name) {
                Some(input) if input.causality == Causality::Input => {}
                _ => return Err(format!("{}: depends on {name}, which is not an input of this model", v.name)),
            }
        }
        if v.variability == Variability::Constant && !d.feedthrough.is_empty() {
            return Err(format!("{}: a constant cannot follow an input", v.name));
        }
        Ok(())
    }
}
