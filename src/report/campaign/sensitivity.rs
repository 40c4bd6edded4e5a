//! The Sobol' indices of a `[sensitivity]` campaign: the design in words and the table of
//! `sensitivity.parquet`, each metric's inputs by total index.

use super::error::ReportError;
use super::page::query_table;
use crate::campaign::spec::Campaign;
use crate::campaign::Tables;
use crate::report::html::Page;
use crate::uq::sensitivity::BOOTSTRAP_RESAMPLES;

/// The indices as `tethermc query` gives them, each metric's most important input first.
pub const SENSITIVITY_SQL: &str = "SELECT metric, input, first_order, first_order_low, \
     first_order_high, total, total_low, total_high, complete_rows, incomplete_rows FROM \
     sensitivity ORDER BY metric, total DESC";

/// The section, when the campaign has a `[sensitivity]` section and its table is there.
pub(super) fn sensitivity(
    page: &mut Page,
    c: &Campaign,
    tables: &Tables,
) -> Result<(), ReportError> {
    let (Some(design), Some(s)) = (c.saltelli_design(), &c.sensitivity) else {
        return Ok(());
    };
    page.section("sensitivity", "Sobol' indices");
    if tables.sensitivity.is_none() {
        page.paragraph(
            "The indices are computed when the run (or the merge of its shards) finishes: \
             there is no sensitivity.parquet yet.",
        );
        return Ok(());
    }
    page.paragraph(&format!(
        "A Saltelli design of {} base rows ({} sampling) over the {} varied inputs: each row \
         runs A, B and A with one input from B, {} cases in all. first_order is the share of \
         a metric's variance an input explains alone (Saltelli 2010), total the share it has \
         a part in, interactions included (Jansen 1999); an input whose total is near 0 can \
         be fixed at any value in its range. The intervals are the 2.5 and 97.5 % \
         percentiles of {BOOTSTRAP_RESAMPLES} bootstrap resamples of the complete base rows \
         (with Sobol' points they are conservative). Base rows with a case that did not run \
         are left out (incomplete_rows).",
        s.base_samples,
        c.sampling.name(),
        design.inputs,
        design.runs(),
    ));
    query_table(page, tables, "sensitivity", SENSITIVITY_SQL)
}
