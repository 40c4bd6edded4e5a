//! The report's failure section: the probability of each flag with its Wilson interval.

use super::error::ReportError;
use super::page::{floats, query_table, show};
use crate::campaign::spec::Campaign;
use crate::campaign::Tables;
use crate::report::html::Page;
use crate::report::number;
use crate::report::plot::{Axis, Figure, Shape, BLUE, DARK};

/// The flag rows of the summary, as the report prints them.
pub const FLAG_SQL: &str = "SELECT name, failures, count, probability, wilson_low, wilson_high \
                            FROM summary WHERE kind = 'flag'";

/// Writes the section: what each flag means under the campaign's criteria, a bar per flag with
/// its 95 % interval, and the summary's flag rows.
pub(super) fn failures(page: &mut Page, c: &Campaign, tables: &Tables) -> Result<(), ReportError> {
    page.section("failures", "Failure probability per flag");
    let k = &c.criteria;
    let longer = if k.slack_max_duration_s > 0.0 {
        format!(" for longer than {} s", number(k.slack_max_duration_s))
    } else {
        String::new()
    };
    page.paragraph(&format!(
        "A case raises flag_slack when a tether goes slack after {} s{longer}; \
         flag_overtension when a tension exceeds {} N; flag_libration when |theta| exceeds {} \
         deg after the transition (station-keeping: over the whole run); flag_microg when the \
         residual acceleration (RMS over the end window) exceeds {} g; flag_unsettled when it \
         never settles. With the crawler's g-control (trim = 1; never raised without it): \
         flag_g_target when a change of target never comes within 1 % of its step, \
         flag_crawl_slack when a tether goes slack while the crawler moves, flag_trim when the \
         trim's last check is outside its dead band. failed: any flag raised. Intervals are \
         95 % Wilson score intervals over the cases that ran.",
        number(k.slack_grace_s),
        number(k.overtension_n),
        number(k.libration_deg),
        number(k.microg_g)
    ));
    let df = tables.query(FLAG_SQL)?;
    let names: Vec<String> = df
        .column("name")?
        .str()?
        .iter()
        .map(|s| {
            s.unwrap_or_default()
                .trim_start_matches("flag_")
                .to_string()
        })
        .collect();
    let p = floats(&df, "probability")?;
    let (lo, hi) = (floats(&df, "wilson_low")?, floats(&df, "wilson_high")?);
    let x = |i: usize| i as f64;
    let bars = (0..p.len())
        .map(|i| (x(i) - 0.35, x(i) + 0.35, p[i]))
        .collect();
    let whiskers = (0..p.len()).map(|i| (x(i), lo[i], hi[i])).collect();
    let fig = Figure::new(
        "Failure probability per flag, with its 95 % Wilson interval",
        Axis::categorical("flag", names),
        Axis::linear("probability of failure"),
    )
    .layer(Shape::Bars(bars), BLUE, "probability")
    .layer(Shape::ErrorBars(whiskers), DARK, "95 % interval");
    show(
        page,
        &fig,
        "Fraction of the cases that raise each flag; whiskers: 95 % Wilson interval.",
    )?;
    query_table(page, tables, "flags", FLAG_SQL)
}
