//! What a parameter is: its range, its table entry and the errors of setting it. The table
//! itself is in `param_table.rs`; reading and setting by name in `params.rs`.

use super::nominal::Params;

/// Allowed range of a parameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Range {
    /// Strictly positive.
    Positive,
    /// Zero or more.
    NonNegative,
    /// Any finite number.
    Finite,
    /// 0 or 1.
    Flag,
    /// Strictly between the two values.
    Open(f64, f64),
}

impl Range {
    /// Whether the finite value `v` lies in the range.
    pub(super) fn admits(self, v: f64) -> bool {
        v.is_finite()
            && match self {
                Range::Positive => v > 0.0,
                Range::NonNegative => v >= 0.0,
                Range::Finite => true,
                Range::Flag => v == 0.0 || v == 1.0,
                Range::Open(lo, hi) => v > lo && v < hi,
            }
    }

    /// Whether some value of the closed interval [lo, hi] lies in the range.
    pub fn meets(self, lo: f64, hi: f64) -> bool {
        lo <= hi
            && match self {
                Range::Positive => hi > 0.0,
                Range::NonNegative => hi >= 0.0,
                Range::Finite => true,
                Range::Flag => lo <= 1.0 && hi >= 0.0,
                Range::Open(a, b) => lo < b && hi > a,
            }
    }

    pub fn describe(self) -> String {
        match self {
            Range::Positive => "> 0".into(),
            Range::NonNegative => ">= 0".into(),
            Range::Finite => "finite".into(),
            Range::Flag => "0 or 1".into(),
            Range::Open(lo, hi) => format!("in ({lo}, {hi})"),
        }
    }
}

/// One settable parameter: its name, unit, meaning, range and accessors.
pub struct ParamSpec {
    pub name: &'static str,
    pub unit: &'static str,
    pub doc: &'static str,
    pub range: Range,
    pub get: fn(&Params) -> f64,
    pub set: fn(&mut Params, f64),
}

/// A value as a person writes it: plain, or in exponent form when it is huge or tiny (1e308
/// rather than 309 digits).
pub fn shown(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-6..1e9).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamError {
    #[error(
        "unknown parameter '{name}'{}; valid parameters: {valid}",
        meant.map_or(String::new(), |m| format!(" (did you mean {m}?)"))
    )]
    Unknown {
        name: String,
        /// The parameter the name most likely means ([`likely_meant`]).
        meant: Option<&'static str>,
        valid: String,
    },
    #[error("parameter {name} = {} is not physical: it must be {range}", shown(*value))]
    OutOfRange {
        name: String,
        value: f64,
        range: String,
    },
    #[error("inconsistent parameters: {0}")]
    Inconsistent(String),
    #[error("true/false is for flags; {name} takes a number ({unit})")]
    NotAFlag { name: String, unit: &'static str },
}
