//! Allowed ranges of variables: one [`Range`] per declared variable serves the XML
//! (`min` / `max`), the FMI layer's check when a value is set, the model's own check of
//! its parameters, and the error message, so they cannot drift apart. A refusal reads the
//! same whichever FMU gives it: `load.m = -1: allowed range [0.001, 100000]`.

use std::fmt;

/// One end of an allowed range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bound {
    /// The end value itself is excluded (`(0, ...`).
    Open(f64),
    /// The end value itself is allowed (`[0, ...`).
    Closed(f64),
    Unbounded,
}

impl Bound {
    /// The end value, as the XML's inclusive `min` / `max` attribute states it.
    pub const fn value(self) -> Option<f64> {
        match self {
            Bound::Open(x) | Bound::Closed(x) => Some(x),
            Bound::Unbounded => None,
        }
    }
}

/// The values a variable accepts: finite numbers between `lo` and `hi`.
///
/// FMI 2.0's `min` and `max` are inclusive, so an open end is declared in the XML with
/// its end value; the FMI layer refuses values outside `[min, max]` when they are set
/// ([`Range::within_declared`]), and the model refuses an open end value itself when it
/// checks its parameters at initialisation ([`Range::check`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    pub lo: Bound,
    pub hi: Bound,
}

impl Range {
    /// Any finite number.
    pub const ANY: Range = Range { lo: Bound::Unbounded, hi: Bound::Unbounded };

    /// `[lo, hi]`.
    pub const fn closed(lo: f64, hi: f64) -> Range {
        Range { lo: Bound::Closed(lo), hi: Bound::Closed(hi) }
    }

    /// The XML's `min` attribute.
    pub const fn min(&self) -> Option<f64> {
        self.lo.value()
    }

    /// The XML's `max` attribute.
    pub const fn max(&self) -> Option<f64> {
        self.hi.value()
    }

    /// Whether the range has an end at all (an unbounded one only asks for a finite number).
    pub const fn is_bounded(&self) -> bool {
        self.min().is_some() || self.max().is_some()
    }

    /// Whether `value` is a finite number inside the range, open ends excluded. Two
    /// comparisons: NaN fails both, and an infinity fails the one with its end, or on an
    /// unbounded side the one with that infinity itself (ends are finite numbers).
    #[inline]
    pub fn contains(&self, value: f64) -> bool {
        let above = match self.lo {
            Bound::Open(l) => value > l,
            Bound::Closed(l) => value >= l,
            Bound::Unbounded => value > f64::NEG_INFINITY,
        };
        let below = match self.hi {
            Bound::Open(h) => value < h,
            Bound::Closed(h) => value <= h,
            Bound::Unbounded => value < f64::INFINITY,
        };
        above && below
    }

    /// Whether `value` lies in `[min, max]` as the XML declares it (ends included). NaN is
    /// outside; infinities are outside a bounded side.
    pub fn within_declared(&self, value: f64) -> bool {
        !value.is_nan() && !self.min().is_some_and(|m| value < m) && !self.max().is_some_and(|m| value > m)
    }

    /// `[0, 0.3]`, `[0, inf)`, `(-inf, 10]`: the declared interval of the XML, for the FMI
    /// layer's messages and the documentation page.
    pub fn declared_text(&self) -> String {
        let lo = self.min().map_or("(-inf".to_string(), |v| format!("[{v}"));
        let hi = self.max().map_or("inf)".to_string(), |v| format!("{v}]"));
        format!("{lo}, {hi}")
    }

    /// `range (0, inf)`, `range [0, 1)`, ...: the exact range, open ends shown open.
    pub fn text(&self) -> String {
        let lo = match self.lo {
            Bound::Open(l) => format!("({}", FmtValue(l)),
            Bound::Closed(l) => format!("[{}", FmtValue(l)),
            Bound::Unbounded => "(-inf".to_string(),
        };
        let hi = match self.hi {
            Bound::Open(h) => format!("{})", FmtValue(h)),
            Bound::Closed(h) => format!("{}]", FmtValue(h)),
            Bound::Unbounded => "inf)".to_string(),
        };
        format!("range {lo}, {hi}")
    }

    /// Accepts a finite `value` inside the range, else names the variable and the range.
    /// Inlined, with the message built out of line: a range known at compile time (a
    /// declared one) then costs its comparisons only.
    #[inline]
    pub fn check(&self, name: &'static str, value: f64) -> Result<(), ParamError> {
        if self.contains(value) {
            Ok(())
        } else {
            Err(self.refusal(name, value))
        }
    }

    #[cold]
    #[inline(never)]
    fn refusal(&self, name: &'static str, value: f64) -> ParamError {
        ParamError { name, allowed: self.text(), value }
    }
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

/// A rule that spans several parameters: `value` of `name` must lie between `lo` and
/// `hi`, which the caller computes from the other parameters.
pub fn check(name: &'static str, value: f64, lo: Bound, hi: Bound) -> Result<(), ParamError> {
    Range { lo, hi }.check(name, value)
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
        assert!(check("x", f64::INFINITY, Bound::Unbounded, Bound::Unbounded).is_err());
        assert!(check("x", 0.0, Bound::Closed(0.0), Bound::Closed(0.0)).is_ok());
        assert_eq!(FmtValue(92e-9).to_string(), "9.2e-8");
    }

    #[test]
    fn declared_interval_includes_open_ends() {
        let r = Range { lo: Bound::Open(0.0), hi: Bound::Closed(1e8) };
        assert_eq!((r.min(), r.max()), (Some(0.0), Some(1e8)));
        assert!(r.within_declared(0.0) && !r.contains(0.0));
        assert!(!r.within_declared(-1.0) && !r.within_declared(f64::NAN) && !r.within_declared(2e8));
        assert_eq!(r.declared_text(), "[0, 100000000]");
        assert_eq!(r.text(), "range (0, 100000000]");
        assert!(Range::ANY.within_declared(f64::INFINITY) && !Range::ANY.contains(f64::INFINITY));
        assert_eq!(Range::ANY.declared_text(), "(-inf, inf)");
    }
}
