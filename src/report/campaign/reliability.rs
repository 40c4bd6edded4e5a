//! A subset simulation's estimate in the campaign report: the probability with its interval,
//! the levels and the design point, from `reliability.json` (what `tethermc reliability`
//! prints).

use super::error::ReportError;
use crate::campaign::reliability::ReliabilityReport;
use crate::campaign::spec::Campaign;
use crate::report::html::{Page, Row};
use crate::report::number;
use crate::uq::estimate::Estimate;
use std::path::Path;

/// The section, when the campaign is a subset simulation and its estimate is there.
pub(super) fn reliability(page: &mut Page, c: &Campaign, dir: &Path) -> Result<(), ReportError> {
    if c.reliability.is_none() {
        return Ok(());
    }
    page.section("reliability", "Failure probability (subset simulation)");
    let Ok(r) = ReliabilityReport::read(dir) else {
        page.paragraph(
            "The estimate is written when the run finishes: there is no reliability.json yet.",
        );
        return Ok(());
    };
    page.paragraph(&estimate_text(&r));
    let opt = |x: Option<f64>| x.map_or("—".to_string(), number);
    let rows: Vec<Row> = r
        .levels
        .iter()
        .map(|l| {
            Row::new(vec![
                l.level.to_string(),
                opt(l.threshold),
                number(l.p_conditional),
                number(l.gamma),
                opt(l.cov),
                opt(l.acceptance),
                l.runs.to_string(),
            ])
        })
        .collect();
    let header = [
        "level",
        "threshold",
        "P(next | this)",
        "gamma",
        "CoV",
        "acceptance",
        "runs",
    ];
    page.table("levels", &header, &rows);
    if let Some(d) = &r.design_point {
        page.paragraph(&format!(
            "Design point: case {}, {} (g = {}), beta = ||u|| = {}: the inputs below, each with \
             its standard normal coordinate u.",
            d.case_id,
            if d.failed {
                "the failing case nearest the origin of standard normal space"
            } else {
                "no case failed; the one closest to failing"
            },
            opt(d.limit_state),
            number(d.beta)
        ));
        let rows: Vec<Row> = d
            .inputs
            .iter()
            .map(|(name, value, u)| Row::new(vec![name.clone(), number(*value), number(*u)]))
            .collect();
        page.table("design-point", &["input", "value", "u"], &rows);
    }
    Ok(())
}

/// The estimate in one sentence, or the bound when no level reached failure.
fn estimate_text(r: &ReliabilityReport) -> String {
    let of = format!(
        "g = {}, p0 = {}, {} cases per level, {} runs ({} did not finish, counted as failing)",
        r.limit_state_text(),
        r.p0,
        r.cases_per_level,
        r.runs,
        r.errored
    );
    match r.estimate() {
        Some(Estimate::Value {
            probability: p,
            cov,
            low: lo,
            high: hi,
        }) => format!(
            "P(g <= 0) = {}, coefficient of variation {} (with the chains' correlation; the \
             levels' correlation, left out, makes the true spread larger), 95 % interval [{}, {}]; {of}.",
            number(p),
            number(cov),
            number(lo),
            number(hi)
        ),
        Some(Estimate::Below { upper: bound }) => format!(
            "No level reached failure: P(g <= 0) < {} (p0^levels), a bound, not an estimate; {of}.",
            number(bound)
        ),
        None => format!("No estimate; {of}."),
    }
}
