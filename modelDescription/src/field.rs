//! What a declared field is: the Rust types a field may have ([`FieldType`], with
//! [`integer_enum!`](crate::integer_enum) for enums), the facts of its variable ([`Spec`]),
//! what a declared struct is ([`VariableGroup`]) and where it reads and writes its values
//! ([`ValueSource`], [`ValueSink`], [`ValueVec`]). [`variables!`](crate::variables)
//! (`declare.rs`) writes these for each struct from its rows.

use crate::range::{Bound, ParamError, Range};
use crate::units::Quantity;
use crate::variable::{Causality, Dependencies, Value, ValueType, Variability, Variable};

/// Where a group reads its fields from: an FMU's current values by value reference.
pub trait ValueSource {
    fn real(&self, vr: u32) -> f64;
    fn integer(&self, vr: u32) -> i32;
    fn boolean(&self, vr: u32) -> bool;
    fn string(&self, vr: u32) -> &str;
}

/// Where a group writes its fields to.
pub trait ValueSink {
    fn set_real(&mut self, vr: u32, x: f64);
    fn set_integer(&mut self, vr: u32, i: i32);
    fn set_boolean(&mut self, vr: u32, b: bool);
    fn set_string(&mut self, vr: u32, s: &str);
}

/// A plain value store, one [`Value`] per value reference from 0: what a model's tests
/// use to read and write its declared structs the way the FMU's value store does.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ValueVec(pub Vec<Value>);

impl ValueVec {
    /// The start values of a group that has one for every field (parameters, inputs).
    pub fn starts<G: VariableGroup>() -> ValueVec {
        ValueVec(G::start_values().into_iter().map(|v| v.expect("every field has a start value")).collect())
    }
}

impl ValueSource for ValueVec {
    fn real(&self, vr: u32) -> f64 {
        match self.0.get(vr as usize) {
            Some(Value::Real(x)) => *x,
            _ => f64::NAN,
        }
    }
    fn integer(&self, vr: u32) -> i32 {
        match self.0.get(vr as usize) {
            Some(Value::Integer(i)) => *i,
            _ => i32::MIN,
        }
    }
    fn boolean(&self, vr: u32) -> bool {
        matches!(self.0.get(vr as usize), Some(Value::Boolean(true)))
    }
    fn string(&self, vr: u32) -> &str {
        match self.0.get(vr as usize) {
            Some(Value::String(s)) => s,
            _ => "",
        }
    }
}

impl ValueSink for ValueVec {
    fn set_real(&mut self, vr: u32, x: f64) {
        self.0[vr as usize] = Value::Real(x);
    }
    fn set_integer(&mut self, vr: u32, i: i32) {
        self.0[vr as usize] = Value::Integer(i);
    }
    fn set_boolean(&mut self, vr: u32, b: bool) {
        self.0[vr as usize] = Value::Boolean(b);
    }
    fn set_string(&mut self, vr: u32, s: &str) {
        self.0[vr as usize] = Value::String(s.to_string());
    }
}

/// A Rust type that can be the type of a declared field.
pub trait FieldType: Sized + PartialEq {
    /// The FMI type of the variable.
    const VALUE_TYPE: ValueType;
    /// The values the type itself allows: any number, or an enum's discriminants.
    const RANGE: Range = Range::ANY;
    fn to_value(&self) -> Value;
    /// Reads the field; `Err` carries a number the type cannot represent (an integer
    /// that is no variant of an enum).
    fn read<S: ValueSource + ?Sized>(source: &S, vr: u32) -> Result<Self, f64>;
    fn write<S: ValueSink + ?Sized>(&self, sink: &mut S, vr: u32);
    /// The value as a number for the range check; `None` for booleans and strings.
    fn number(&self) -> Option<f64>;
}

impl FieldType for f64 {
    const VALUE_TYPE: ValueType = ValueType::Real;
    fn to_value(&self) -> Value {
        Value::Real(*self)
    }
    #[inline]
    fn read<S: ValueSource + ?Sized>(source: &S, vr: u32) -> Result<Self, f64> {
        Ok(source.real(vr))
    }
    #[inline]
    fn write<S: ValueSink + ?Sized>(&self, sink: &mut S, vr: u32) {
        sink.set_real(vr, *self);
    }
    #[inline]
    fn number(&self) -> Option<f64> {
        Some(*self)
    }
}

impl FieldType for i32 {
    const VALUE_TYPE: ValueType = ValueType::Integer;
    fn to_value(&self) -> Value {
        Value::Integer(*self)
    }
    #[inline]
    fn read<S: ValueSource + ?Sized>(source: &S, vr: u32) -> Result<Self, f64> {
        Ok(source.integer(vr))
    }
    #[inline]
    fn write<S: ValueSink + ?Sized>(&self, sink: &mut S, vr: u32) {
        sink.set_integer(vr, *self);
    }
    #[inline]
    fn number(&self) -> Option<f64> {
        Some(f64::from(*self))
    }
}

impl FieldType for bool {
    const VALUE_TYPE: ValueType = ValueType::Boolean;
    fn to_value(&self) -> Value {
        Value::Boolean(*self)
    }
    #[inline]
    fn read<S: ValueSource + ?Sized>(source: &S, vr: u32) -> Result<Self, f64> {
        Ok(source.boolean(vr))
    }
    #[inline]
    fn write<S: ValueSink + ?Sized>(&self, sink: &mut S, vr: u32) {
        sink.set_boolean(vr, *self);
    }
    #[inline]
    fn number(&self) -> Option<f64> {
        None
    }
}

impl FieldType for String {
    const VALUE_TYPE: ValueType = ValueType::String;
    fn to_value(&self) -> Value {
        Value::String(self.clone())
    }
    fn read<S: ValueSource + ?Sized>(source: &S, vr: u32) -> Result<Self, f64> {
        Ok(source.string(vr).to_string())
    }
    fn write<S: ValueSink + ?Sized>(&self, sink: &mut S, vr: u32) {
        sink.set_string(vr, self);
    }
    fn number(&self) -> Option<f64> {
        None
    }
}

/// Makes a fieldless enum with integer discriminants a [`FieldType`] (an FMI Integer whose
/// range is the smallest to the largest discriminant):
/// `integer_enum!(Scheme { Position = 1, PositionVelocity = 2 });`
#[macro_export]
macro_rules! integer_enum {
    ($type:ident { $($variant:ident = $value:literal),+ $(,)? }) => {
        impl $type {
            /// The variant with discriminant `i`, if any.
            pub fn from_int(i: i32) -> Option<$type> {
                match i {
                    $($value => Some($type::$variant),)+
                    _ => None,
                }
            }
        }

        impl $crate::FieldType for $type {
            const VALUE_TYPE: $crate::ValueType = $crate::ValueType::Integer;
            const RANGE: $crate::range::Range = $crate::field::discriminant_range(&[$($value),+]);
            fn to_value(&self) -> $crate::Value {
                $crate::Value::Integer(*self as i32)
            }
            fn read<S: $crate::ValueSource + ?Sized>(source: &S, vr: u32) -> Result<Self, f64> {
                let i = source.integer(vr);
                $type::from_int(i).ok_or(f64::from(i))
            }
            fn write<S: $crate::ValueSink + ?Sized>(&self, sink: &mut S, vr: u32) {
                sink.set_integer(vr, *self as i32);
            }
            fn number(&self) -> Option<f64> {
                Some(f64::from(*self as i32))
            }
        }
    };
}

/// `[min, max]` of an enum's discriminants, for [`integer_enum!`](crate::integer_enum).
pub const fn discriminant_range(values: &[i32]) -> Range {
    let (mut lo, mut hi) = (values[0], values[0]);
    let mut i = 1;
    while i < values.len() {
        if values[i] < lo {
            lo = values[i];
        }
        if values[i] > hi {
            hi = values[i];
        }
        i += 1;
    }
    Range::closed(lo as f64, hi as f64)
}

/// The declared facts of one variable except its value reference, causality and start
/// value, which its place in the model and its struct's defaults give. Built in a `const`
/// by the row of [`variables!`](crate::variables): `Spec::of::<f64>(name, description)`
/// followed by the row's properties (`.quantity(Mass).min(0.0)`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spec {
    pub name: &'static str,
    pub description: &'static str,
    pub value_type: ValueType,
    pub quantity: Option<Quantity>,
    pub range: Range,
    /// `None`: what the causality implies (fixed parameters, continuous Reals, discrete others).
    pub variability: Option<Variability>,
    /// Outputs: the inputs that reach it within one communication point.
    pub feedthrough: &'static [&'static str],
    /// Outputs: further inputs it is computed from in Initialization Mode.
    pub initial_feedthrough: &'static [&'static str],
    /// Outputs: starts at one value whatever the parameters and inputs.
    pub constant_at_start: bool,
}

impl Spec {
    pub const fn of<T: FieldType>(name: &'static str, description: &'static str) -> Spec {
        Spec {
            name,
            description,
            value_type: T::VALUE_TYPE,
            quantity: None,
            range: T::RANGE,
            variability: None,
            feedthrough: &[],
            initial_feedthrough: &[],
            constant_at_start: false,
        }
    }

    /// The physical quantity: unit, display unit and declared type of the XML.
    pub const fn quantity(mut self, quantity: Quantity) -> Spec {
        self.quantity = Some(quantity);
        self
    }
    /// `[lo, hi]`.
    pub const fn range(self, lo: f64, hi: f64) -> Spec {
        self.min(lo).max(hi)
    }
    /// At least `lo`.
    pub const fn min(mut self, lo: f64) -> Spec {
        self.range.lo = Bound::Closed(lo);
        self
    }
    /// Greater than `lo` (the XML declares `min = lo`; the model refuses `lo` itself).
    pub const fn above(mut self, lo: f64) -> Spec {
        self.range.lo = Bound::Open(lo);
        self
    }
    /// At most `hi`.
    pub const fn max(mut self, hi: f64) -> Spec {
        self.range.hi = Bound::Closed(hi);
        self
    }
    /// Less than `hi` (the XML declares `max = hi`; the model refuses `hi` itself).
    pub const fn below(mut self, hi: f64) -> Spec {
        self.range.hi = Bound::Open(hi);
        self
    }
    /// Changes only at events (communication points).
    pub const fn discrete(mut self) -> Spec {
        self.variability = Some(Variability::Discrete);
        self
    }
    /// Never changes (its start value is its value).
    pub const fn constant(mut self) -> Spec {
        self.variability = Some(Variability::Constant);
        self
    }
    /// A parameter a master may also set between communication steps (FMI 2.0
    /// `variability="tunable"`); the model takes the new value from its next step on.
    pub const fn tunable(mut self) -> Spec {
        self.variability = Some(Variability::Tunable);
        self
    }
    /// An output that follows these inputs within one communication point (direct
    /// feedthrough: a new input value changes it before the next fmi2DoStep). Without this
    /// property an output depends on no input at a communication point.
    pub const fn feedthrough(mut self, inputs: &'static [&'static str]) -> Spec {
        self.feedthrough = inputs;
        self
    }
    /// An output computed from these inputs in Initialization Mode (where the FMU computes
    /// its outputs from the parameters and inputs set so far), while at communication
    /// points it changes only through fmi2DoStep.
    pub const fn initial_feedthrough(mut self, inputs: &'static [&'static str]) -> Spec {
        self.initial_feedthrough = inputs;
        self
    }
    /// An output whose value after initialization is the same whatever the parameters and
    /// inputs (an idle command, a piston at rest); by default it depends on the parameters.
    pub const fn constant_at_start(mut self) -> Spec {
        self.constant_at_start = true;
        self
    }

    /// The table entry at value reference `vr`.
    pub fn variable(&self, vr: u32, causality: Causality, start: Option<Value>) -> Variable {
        let variability = self.variability.unwrap_or(match (causality, self.value_type) {
            (Causality::Parameter, _) => Variability::Fixed,
            (_, ValueType::Real) => Variability::Continuous,
            _ => Variability::Discrete,
        });
        Variable {
            value_reference: vr,
            name: self.name.to_string(),
            description: self.description.to_string(),
            causality,
            variability,
            start,
            value_type: self.value_type,
            quantity: self.quantity,
            range: self.range,
            dependencies: Dependencies {
                feedthrough: self.feedthrough.iter().map(|n| n.to_string()).collect(),
                initial_inputs: self.initial_feedthrough.iter().map(|n| n.to_string()).collect(),
                initial_parameters: !self.constant_at_start,
            },
        }
    }

    /// The error for a number its field's type cannot hold (an enum value that does not exist).
    pub fn unrepresentable(&self, value: f64) -> ParamError {
        ParamError { name: self.name, allowed: self.range.text(), value }
    }
}

/// A struct declared with [`variables!`](crate::variables): one FMU variable per field.
pub trait VariableGroup: Sized {
    /// What every field of the struct is to the FMU.
    const CAUSALITY: Causality;
    /// The fields in declaration order.
    const SPECS: &'static [Spec];

    /// The start value of each field (the struct's defaults), in declaration order.
    fn start_values() -> Vec<Option<Value>>;

    /// Reads every field from `source`, the field in position i at value reference
    /// `first + i`.
    fn read<S: ValueSource + ?Sized>(source: &S, first: u32) -> Result<Self, ParamError>;

    /// Writes every field to `sink`, as [`VariableGroup::read`] reads them.
    fn write<S: ValueSink + ?Sized>(&self, sink: &mut S, first: u32);

    /// Checks every number against its declared range (open ends excluded, non-finite
    /// values refused); the first field outside is reported.
    fn check_ranges(&self) -> Result<(), ParamError>;

    /// Refuses `new` if a field that is not tunable differs from `self` (the first one, in
    /// declaration order): what a model checks when it takes new tunable values.
    fn check_fixed_unchanged(&self, new: &Self) -> Result<(), ParamError>;

    /// The table entries, value references from `first`.
    fn variables(first: u32) -> Vec<Variable> {
        Self::SPECS
            .iter()
            .zip(Self::start_values())
            .zip(first..)
            .map(|((spec, start), vr)| spec.variable(vr, Self::CAUSALITY, start))
            .collect()
    }

    /// Position of the field whose variable is called `name`.
    fn index_of(name: &str) -> Option<usize> {
        Self::SPECS.iter().position(|s| s.name == name)
    }
}
