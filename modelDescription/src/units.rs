//! The physical quantities the project's variables use, each mapped to an SI unit
//! (with its SI base-unit exponents) and, where engineers read another one, a display unit.

/// SI base-unit exponents and factor of a unit, as FMI 2.0's `BaseUnit` element.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct BaseUnit {
    pub kg: i32,
    pub m: i32,
    pub s: i32,
    pub k: i32,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unit {
    pub name: &'static str,
    pub base: BaseUnit,
    /// Display unit name and factor in FMI 2.0's convention: value_in_display = factor * value_in_unit.
    pub display: Option<(&'static str, f64)>,
}

const fn unit(name: &'static str, kg: i32, m: i32, s: i32, k: i32, display: Option<(&'static str, f64)>) -> Unit {
    Unit { name, base: BaseUnit { kg, m, s, k }, display }
}

pub const UNITS: &[Unit] = &[
    unit("m", 0, 1, 0, 0, Some(("mm", 1e3))),
    unit("Pa", 1, -1, -2, 0, Some(("bar", 1e-5))),
    unit("s", 0, 0, 1, 0, Some(("ms", 1e3))),
    unit("kg", 1, 0, 0, 0, None),
    unit("N", 1, 1, -2, 0, None),
    unit("m/s", 0, 1, -1, 0, Some(("mm/s", 1e3))),
    unit("m/s2", 0, 1, -2, 0, None),
    unit("kg/s", 1, 0, -1, 0, Some(("g/s", 1e3))),
    unit("m2", 0, 2, 0, 0, Some(("mm2", 1e6))),
    unit("m3", 0, 3, 0, 0, Some(("cm3", 1e6))),
    unit("N.s/m", 1, 0, -1, 0, None),
    unit("N.s2/m", 1, 0, 0, 0, None),
    unit("m3/N", -1, 4, 2, 0, None),
    unit("K", 0, 0, 0, 1, None),
    unit("Pa/s", 1, -1, -3, 0, Some(("bar/s", 1e-5))),
    unit("J/(kg.K)", 0, 2, -2, -1, None),
    unit("Hz", 0, 0, -1, 0, None),
    unit("s2/m", 0, -1, 2, 0, None),
    unit("1", 0, 0, 0, 0, None),
];

/// A physical quantity: one `SimpleType` in the description, referenced by `declaredType`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Quantity {
    Position,
    Velocity,
    Acceleration,
    Pressure,
    PressureRate,
    Time,
    Mass,
    Force,
    MassFlowRate,
    Area,
    Volume,
    ViscousDamping,
    AccelerationFriction,
    Compliance,
    Temperature,
    GasConstant,
    Frequency,
    SwitchingGain,
    Ratio,
}

impl Quantity {
    /// (type name, FMI quantity attribute, unit name)
    pub fn spec(self) -> (&'static str, &'static str, &'static str) {
        use Quantity::*;
        match self {
            Position => ("Position", "Length", "m"),
            Velocity => ("Velocity", "Velocity", "m/s"),
            Acceleration => ("Acceleration", "Acceleration", "m/s2"),
            Pressure => ("Pressure", "Pressure", "Pa"),
            PressureRate => ("PressureRate", "PressureRate", "Pa/s"),
            Time => ("Time", "Time", "s"),
            Mass => ("Mass", "Mass", "kg"),
            Force => ("Force", "Force", "N"),
            MassFlowRate => ("MassFlowRate", "MassFlowRate", "kg/s"),
            Area => ("Area", "Area", "m2"),
            Volume => ("Volume", "Volume", "m3"),
            ViscousDamping => ("ViscousFrictionCoefficient", "TranslationalDampingConstant", "N.s/m"),
            AccelerationFriction => ("AccelerationFrictionCoefficient", "Mass", "N.s2/m"),
            Compliance => ("PressureFeedbackGain", "VolumePerForce", "m3/N"),
            Temperature => ("Temperature", "ThermodynamicTemperature", "K"),
            GasConstant => ("SpecificGasConstant", "SpecificHeatCapacity", "J/(kg.K)"),
            Frequency => ("Frequency", "Frequency", "Hz"),
            SwitchingGain => ("SwitchingCurveGain", "SwitchingCurveGain", "s2/m"),
            Ratio => ("Ratio", "Ratio", "1"),
        }
    }

    pub fn type_name(self) -> &'static str {
        self.spec().0
    }
    pub fn unit_name(self) -> &'static str {
        self.spec().2
    }
    pub fn unit(self) -> &'static Unit {
        let name = self.unit_name();
        UNITS.iter().find(|u| u.name == name).expect("every quantity's unit is in UNITS")
    }
    pub fn display_unit(self) -> Option<&'static str> {
        self.unit().display.map(|(name, _)| name)
    }
}
