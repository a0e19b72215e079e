//! Parameter ranges and the error both models return for a value outside one, so a
//! refusal reads the same whichever FMU gives it: `load.m = -1: allowed range (0, inf)`.

use std::fmt;

/// One end of an allowed range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bound {
    Open(f64),
    Closed(f64),
    Unbounded,
}

/// A refused parameter value.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamError {
    /// The FMU variable name of the parameter.
    pub name: &'static str,
    /// What would have been accepted, e.g. `range [0, inf)` or `values {1, 2, 3}`.
    pub allowed: String,
    /// The refused value (integers as f64).
    pub value: f64,
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} = {}: allowed {}", self.name, FmtValue(self.value), self.allowed)
    }
}

impl std::error::Error for ParamError {}

/// Numbers as people write them: `-1`, `0.032`, `9.2e-8`, `NaN`.
pub struct FmtValue(pub f64);

impl fmt::Display for FmtValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = self.0;
        if !v.is_finite() || v == 0.0 || (1e-4..1e15).contains(&v.abs()) {
            write!(f, "{v}")
        } else {
            write!(f, "{v:?}")
        }
    }
}

/// `range (0, inf)`, `range [0, 1)`, ...
pub fn range_text(lo: Bound, hi: Bound) -> String {
    let lo = match lo {
        Bound::Open(l) => format!("({}", FmtValue(l)),
        Bound::Closed(l) => format!("[{}", FmtValue(l)),
        Bound::Unbounded => "(-inf".to_string(),
    };
    let hi = match hi {
        Bound::Open(h) => format!("{})", FmtValue(h)),
        Bound::Closed(h) => format!("{}]", FmtValue(h)),
        Bound::Unbounded => "inf)".to_string(),
    };
    format!("range {lo}, {hi}")
}

/// Accepts a finite `value` inside the range, else names the parameter and the range.
pub fn check(name: &'static str, value: f64, lo: Bound, hi: Bound) -> Result<(), ParamError> {
    let above = match lo {
        Bound::Open(l) => value > l,
        Bound::Closed(l) => value >= l,
        Bound::Unbounded => true,
    };
    let below = match hi {
        Bound::Open(h) => value < h,
        Bound::Closed(h) => value <= h,
        Bound::Unbounded => true,
    };
    if value.is_finite() && above && below {
        Ok(())
    } else {
        Err(ParamError { name, allowed: range_text(lo, hi), value })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_the_parameter_and_range() {
        let e = check("load.m", -1.0, Bound::Open(0.0), Bound::Unbounded).unwrap_err();
        assert_eq!(e.to_string(), "load.m = -1: allowed range (0, inf)");
        let e = check("valve.b", 1.0, Bound::Closed(0.0), Bound::Open(1.0)).unwrap_err();
        assert_eq!(e.to_string(), "valve.b = 1: allowed range [0, 1)");
        assert!(check("x", f64::NAN, Bound::Unbounded, Bound::Unbounded).is_err());
        assert!(check("x", 0.0, Bound::Closed(0.0), Bound::Closed(0.0)).is_ok());
        assert_eq!(FmtValue(92e-9).to_string(), "9.2e-8");
    }
}
