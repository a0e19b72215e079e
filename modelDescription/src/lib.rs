//! FMI 2.0 and FMI 3.0 model descriptions generated from a model's own variable table, the
//! documentation page written from the same table, and `.fmu` packaging.

pub mod declare;
pub mod field;
pub mod html;
pub mod naming;
pub mod package;
pub mod platform;
pub mod publisher;
pub mod range;
pub mod units;
pub mod variable;
pub mod version;
pub mod xml;
pub mod xml3;

pub use field::{FieldType, Spec, ValueSink, ValueSource, ValueVec, VariableGroup};
pub use publisher::PROJECT;
pub use range::{Bound, ParamError, Range};
pub use units::Quantity;
pub use variable::{
    Causality, DefaultExperiment, Dependencies, Doc, Initial, ModelInfo, Publisher, Value, ValueType, Variability,
    Variable, LOG_CATEGORIES,
};
pub use version::FmiVersion;
pub use xml::{guid, model_description_xml};
pub use xml3::{instantiation_token, model_description_xml3};
