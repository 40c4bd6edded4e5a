//! TEMPORARY stand-in until the margins branch lands.

use super::case::CaseRow;

/// Why `name` cannot define subset levels, if it cannot.
pub fn unfit_for_levels(name: &str) -> Option<String> {
    (name != "margin_overtension_n").then(|| format!("{name}: not a margin"))
}

/// The margin `name` of `row`.
pub fn of_row(row: &CaseRow, name: &str) -> Option<f64> {
    let _ = name;
    row.metrics
        .as_ref()
        .map(|m| 2000.0 - m.tension_max_1_n.max(m.tension_max_2_n))
}
