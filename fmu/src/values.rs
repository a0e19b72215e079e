//! Current values of all variables, indexed by value reference. The model binding reads
//! parameters and inputs and writes outputs here; the FMI layer does all checking of
//! what the importer sends before a value lands here.

use model_description::range::FmtValue;
use model_description::{ModelInfo, Value, ValueSink, ValueSource, Variability};
use serde::{Deserialize, Serialize};

/// Value references are the positions in the variable table (checked when the layer
/// first sees a model), so a lookup is an index.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Values {
    slots: Vec<Value>,
}

impl Values {
    /// Start values; variables without one (calculated outputs) start at zero/false/"".
    pub fn from_start(info: &ModelInfo) -> Self {
        let slots = info
            .variables
            .iter()
            .map(|v| {
                v.start.clone().unwrap_or(match v.value_type {
                    model_description::ValueType::Real => Value::Real(0.0),
                    model_description::ValueType::Integer => Value::Integer(0),
                    model_description::ValueType::Boolean => Value::Boolean(false),
                    model_description::ValueType::String => Value::String(String::new()),
                })
            })
            .collect();
        Values { slots }
    }

    pub fn len(&self) -> usize {
        self.slots.len()
    }

    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }

    /// Checks a value store decoded from a serialized FMU state (untrusted bytes) against
    /// the variable table, as fmi2Set* would have checked each value: one slot per
    /// variable, of the variable's type; every Real a finite number; every number within
    /// the declared `[min, max]`; constants at their start value. The first slot that
    /// fails is named.
    pub fn check_restored(&self, info: &ModelInfo) -> Result<(), String> {
        if self.slots.len() != info.variables.len() {
            return Err(format!(
                "it holds {} values, this FMU has {} variables",
                self.slots.len(),
                info.variables.len()
            ));
        }
        for (slot, v) in self.slots.iter().zip(&info.variables) {
            if slot.value_type() != v.value_type {
                return Err(format!(
                    "{} holds a {:?} value, but is of type {:?}",
                    v.name,
                    slot.value_type(),
                    v.value_type
                ));
            }
            let number = match slot {
                Value::Real(x) => Some(*x),
                Value::Integer(i) => Some(f64::from(*i)),
                _ => None,
            };
            if let Some(x) = number {
                if !x.is_finite() {
                    return Err(format!("{} = {} is not a finite number", v.name, FmtValue(x)));
                }
                if !v.range.within_declared(x) {
                    return Err(format!(
                        "{} = {} is outside the allowed range {}",
                        v.name,
                        FmtValue(x),
                        v.range_text()
                    ));
                }
            }
            if v.variability == Variability::Constant && v.start.as_ref() != Some(slot) {
                return Err(format!("{} is a constant, but holds {slot:?} instead of its start value", v.name));
            }
        }
        Ok(())
    }

    pub fn get(&self, vr: u32) -> Option<&Value> {
        self.slots.get(vr as usize)
    }

    /// Numbers are written into the slot's payload: replacing the whole enum costs a
    /// 32-byte copy (and a drop check) per value on the path of every fmi2Set* call.
    #[inline]
    pub(crate) fn put(&mut self, vr: u32, value: Value) {
        match (self.slots.get_mut(vr as usize), value) {
            (Some(Value::Real(slot)), Value::Real(x)) => *slot = x,
            (Some(Value::Integer(slot)), Value::Integer(i)) => *slot = i,
            (Some(Value::Boolean(slot)), Value::Boolean(b)) => *slot = b,
            (Some(slot), value) => *slot = value,
            (None, _) => {}
        }
    }

    pub fn real(&self, vr: u32) -> f64 {
        match self.get(vr) {
            Some(Value::Real(x)) => *x,
            _ => f64::NAN,
        }
    }

    pub fn integer(&self, vr: u32) -> i32 {
        match self.get(vr) {
            Some(Value::Integer(i)) => *i,
            _ => 0,
        }
    }

    pub fn boolean(&self, vr: u32) -> bool {
        matches!(self.get(vr), Some(Value::Boolean(true)))
    }

    pub fn string(&self, vr: u32) -> &str {
        match self.get(vr) {
            Some(Value::String(s)) => s,
            _ => "",
        }
    }

    /// Writes keep the slot's type: a binding that writes the wrong type to a value
    /// reference changes nothing (and its tests will show it).
    pub fn set_real(&mut self, vr: u32, x: f64) {
        if let Some(Value::Real(slot)) = self.slots.get_mut(vr as usize) {
            *slot = x;
        }
    }

    pub fn set_integer(&mut self, vr: u32, i: i32) {
        if let Some(Value::Integer(slot)) = self.slots.get_mut(vr as usize) {
            *slot = i;
        }
    }

    pub fn set_boolean(&mut self, vr: u32, b: bool) {
        if let Some(Value::Boolean(slot)) = self.slots.get_mut(vr as usize) {
            *slot = b;
        }
    }
}

impl ValueSource for Values {
    #[inline]
    fn real(&self, vr: u32) -> f64 {
        Values::real(self, vr)
    }
    #[inline]
    fn integer(&self, vr: u32) -> i32 {
        Values::integer(self, vr)
    }
    #[inline]
    fn boolean(&self, vr: u32) -> bool {
        Values::boolean(self, vr)
    }
    fn string(&self, vr: u32) -> &str {
        Values::string(self, vr)
    }
}

impl ValueSink for Values {
    #[inline]
    fn set_real(&mut self, vr: u32, x: f64) {
        Values::set_real(self, vr, x)
    }
    #[inline]
    fn set_integer(&mut self, vr: u32, i: i32) {
        Values::set_integer(self, vr, i)
    }
    #[inline]
    fn set_boolean(&mut self, vr: u32, b: bool) {
        Values::set_boolean(self, vr, b)
    }
    fn set_string(&mut self, vr: u32, s: &str) {
        if let Some(Value::String(slot)) = self.slots.get_mut(vr as usize) {
            slot.clear();
            slot.push_str(s);
        }
    }
}
