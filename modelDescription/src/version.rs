//! The two versions of the standard an FMU of this project is published in: the same
//! variable table, written as an FMI 2.0 or an FMI 3.0 Co-Simulation FMU. What a version
//! changes in the archive is here; its model description is [`crate::xml`] or
//! [`crate::xml3`].

use crate::platform::Platform;
use crate::variable::{ModelInfo, ValueType};

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum FmiVersion {
    Fmi2,
    Fmi3,
}

impl FmiVersion {
    pub const ALL: [FmiVersion; 2] = [FmiVersion::Fmi2, FmiVersion::Fmi3];

    /// `fmiVersion` of the description.
    pub fn number(self) -> &'static str {
        match self {
            FmiVersion::Fmi2 => "2.0",
            FmiVersion::Fmi3 => "3.0",
        }
    }

    /// The folder of `binaries/` that holds a platform's library: FMI 2.0's `linux64` and
    /// `win64`, FMI 3.0's platform tuples (section 2.5.1.1) `x86_64-linux` and
    /// `x86_64-windows`.
    pub fn binaries_folder(self, platform: Platform) -> &'static str {
        match (self, platform) {
            (FmiVersion::Fmi2, Platform::Linux64) => "linux64",
            (FmiVersion::Fmi2, Platform::Win64) => "win64",
            (FmiVersion::Fmi3, Platform::Linux64) => "x86_64-linux",
            (FmiVersion::Fmi3, Platform::Win64) => "x86_64-windows",
        }
    }

    /// The text of `modelDescription.xml`.
    pub fn model_description_xml(self, info: &ModelInfo) -> String {
        match self {
            FmiVersion::Fmi2 => crate::xml::model_description_xml(info),
            FmiVersion::Fmi3 => crate::xml3::model_description_xml3(info),
        }
    }

    /// What an importer passes to instantiate the FMU: FMI 2.0's GUID or FMI 3.0's
    /// instantiationToken, with the name the standard gives it.
    pub fn token(self, info: &ModelInfo) -> (&'static str, String) {
        match self {
            FmiVersion::Fmi2 => ("GUID", crate::xml::guid(info)),
            FmiVersion::Fmi3 => ("instantiationToken", crate::xml3::instantiation_token(info)),
        }
    }

    /// The name of a value type in this version (FMI 2.0's Real and Integer are FMI 3.0's
    /// Float64 and Int32).
    pub fn type_name(self, value_type: ValueType) -> &'static str {
        match (self, value_type) {
            (FmiVersion::Fmi2, ValueType::Real) => "Real",
            (FmiVersion::Fmi2, ValueType::Integer) => "Integer",
            (FmiVersion::Fmi3, ValueType::Real) => "Float64",
            (FmiVersion::Fmi3, ValueType::Integer) => "Int32",
            (_, ValueType::Boolean) => "Boolean",
            (_, ValueType::String) => "String",
        }
    }
}
