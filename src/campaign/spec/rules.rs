//! The pieces validation is made of: the problems found so far, the rules numbers obey, and
//! the parameter names a `[set]` or `[dispersions]` key may use.

use super::diagnostics::{CampaignError, Cx};
use super::validated::find_spec;
use crate::physics::params::{shown, ParamSpec};
use crate::physics::sim::MIN_RTOL;
use toml::Spanned;

/// The problems found so far.
///
/// Validation goes on past the first, so that a file with several mistakes is mended in one
/// round. A section that needs another one resolved is checked only when it was: the
/// dispersions need `[set]`.
#[derive(Default)]
pub(super) struct Problems(pub(super) Vec<CampaignError>);

impl Problems {
    /// The value, or `None` with its error kept.
    pub(super) fn take<T>(&mut self, r: Result<T, CampaignError>) -> Option<T> {
        r.map_err(|e| self.0.push(e)).ok()
    }

    /// The value, or `fallback` with the error kept.
    ///
    /// So the rest of a section is checked too.
    pub(super) fn or<T>(&mut self, r: Result<T, CampaignError>, fallback: T) -> T {
        self.take(r).unwrap_or(fallback)
    }

    /// `value` when no problem was found since there were `before`.
    pub(super) fn unless_since<T>(&self, before: usize, value: T) -> Option<T> {
        (self.0.len() == before).then_some(value)
    }

    /// Ok when nothing was found; else the one error, or all of them in file order.
    pub(super) fn finish(mut self) -> Result<(), CampaignError> {
        self.0.sort_by_key(CampaignError::position);
        match self.0.len() {
            0 => Ok(()),
            1 => Err(self.0.remove(0)),
            _ => Err(CampaignError::Several(self.0)),
        }
    }
}

/// A requirement on a number: a test and how it reads in an error message.
#[derive(Clone, Copy)]
pub(super) struct Rule {
    ok: fn(f64) -> bool,
    reads: &'static str,
}

pub(super) const NON_NEGATIVE: Rule = Rule {
    ok: |x| x.is_finite() && x >= 0.0,
    reads: ">= 0 and finite",
};
pub(super) const POSITIVE: Rule = Rule {
    ok: |x| x.is_finite() && x > 0.0,
    reads: "> 0 and finite",
};
pub(super) const POSITIVE_OR_INF: Rule = Rule {
    ok: |x| x > 0.0,
    reads: "> 0 (inf for no limit)",
};
pub(super) const RTOL: Rule = Rule {
    ok: |x| (MIN_RTOL..1.0).contains(&x),
    // MIN_RTOL as `shown` writes it (a test holds them together).
    reads: "in [2.5e-14, 1) (below about 100 machine epsilons the error estimate is rounding \
            noise and the step shrinks to nothing)",
};

/// `v` checked against `rule` (NaN never passes), else an error naming `path`.
pub(super) fn check(
    cx: &Cx,
    v: &Spanned<f64>,
    path: &str,
    rule: Rule,
) -> Result<f64, CampaignError> {
    let x = *v.get_ref();
    if x.is_nan() || !(rule.ok)(x) {
        let key = path.rsplit('.').next().unwrap_or(path);
        return Err(cx.err(
            v.span(),
            path,
            format!("{key} must be {}, got {}", rule.reads, shown(x)),
        ));
    }
    Ok(x)
}

/// An optional number: checked when given, `default` otherwise.
pub(super) fn opt(
    cx: &Cx,
    v: &Option<Spanned<f64>>,
    default: f64,
    path: &str,
    rule: Rule,
) -> Result<f64, CampaignError> {
    match v {
        Some(v) => check(cx, v, path, rule),
        None => Ok(default),
    }
}

fn unknown_parameter(name: &str) -> String {
    crate::physics::params::unknown(name).to_string()
}

/// A `[set]` or `[dispersions]` key: a `Params::table()` name.
///
/// It may not overlap one already `seen`, as `ea_n` overlaps `ea1_n`.
pub(super) fn known_param(
    cx: &Cx,
    key: &Spanned<String>,
    path: &str,
    seen: &[&'static ParamSpec],
    verb: &str,
) -> Result<&'static ParamSpec, CampaignError> {
    let name = key.get_ref().as_str();
    let spec = find_spec(name).ok_or_else(|| cx.err(key.span(), path, unknown_parameter(name)))?;
    if let Some(other) = seen.iter().find(|o| o.overlaps(spec)) {
        return Err(cx.err(
            key.span(),
            path,
            format!(
                "{name} and {} {verb} the same parameter; give only one",
                other.name
            ),
        ));
    }
    Ok(spec)
}
