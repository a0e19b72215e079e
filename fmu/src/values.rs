//! Current values of all variables, indexed by value reference. The model binding reads
//! parameters and inputs and writes outputs here; the FMI layer does all checking of
//! what the importer sends before a value lands here.

use model_description::{ModelInfo, Value, ValueSink, ValueSource};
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
