//! One row of the table of claims and how its cells are worded.

use crate::physics::recorder::Sample;
use crate::report::number;

#[derive(Debug, Clone, PartialEq)]
pub struct Claim {
    pub what: &'static str,
    pub paper: String,
    pub computed: String,
    pub difference: String,
    pub how: String,
}

pub(super) fn with_unit(v: f64, unit: &str) -> String {
    if unit.is_empty() {
        number(v)
    } else {
        format!("{} {unit}", number(v))
    }
}

fn signed(v: f64, unit: &str) -> String {
    let s = with_unit(v, unit);
    if v > 0.0 {
        format!("+{s}")
    } else {
        s
    }
}

/// tethermc's `computed` against the paper's `reference` (stated as `paper`): the difference
/// absolute and relative, "0" below a relative 1e-9 (rounding of the last bit).
pub(super) fn versus(
    what: &'static str,
    paper: String,
    reference: f64,
    computed: f64,
    unit: &str,
    how: &str,
) -> Claim {
    let d = computed - reference;
    let difference = if d.abs() <= 1e-9 * reference.abs() {
        "0".to_string()
    } else {
        format!(
            "{} ({} %)",
            signed(d, unit),
            signed(100.0 * d / reference, "")
        )
    };
    Claim {
        what,
        paper,
        computed: with_unit(computed, unit),
        difference,
        how: how.to_string(),
    }
}

/// A number the paper prints, exactly as printed, against tethermc's.
pub(super) fn compare(
    what: &'static str,
    paper: &str,
    computed: f64,
    unit: &str,
    how: &str,
) -> Claim {
    let reference = paper.parse().expect("the paper's numbers are numbers");
    let printed = if unit.is_empty() {
        paper.to_string()
    } else {
        format!("{paper} {unit}")
    };
    versus(what, printed, reference, computed, unit, how)
}

/// A statement without a number ("very close"): what tethermc measures, as the difference too.
pub(super) fn measured(
    what: &'static str,
    paper: &str,
    measure: &str,
    value: String,
    how: &str,
) -> Claim {
    Claim {
        what,
        paper: paper.to_string(),
        computed: format!("{measure} = {value}"),
        difference: value,
        how: how.to_string(),
    }
}

/// Times of the upward zero crossings of `f`, by linear interpolation between samples.
pub(super) fn upward_crossings(samples: &[Sample], f: impl Fn(&Sample) -> f64) -> Vec<f64> {
    samples
        .windows(2)
        .filter_map(|w| {
            let (a, b) = (f(&w[0]), f(&w[1]));
            (a < 0.0 && b >= 0.0).then(|| w[0].t_s + (w[1].t_s - w[0].t_s) * a / (a - b))
        })
        .collect()
}
