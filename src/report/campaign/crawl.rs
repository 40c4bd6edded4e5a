//! The crawl panel, for campaigns whose cases have the crawler on (`trim = 1`): the nominal
//! case's along-tether acceleration at the lab against the g-control's target and the
//! crawler's position, and the distribution of the crawler's columns over the cases.

use super::cases::{NominalRun, NOMINAL_INTERVAL_S};
use super::error::ReportError;
use super::page::{query_table, show};
use crate::campaign::sampling::nominal_inputs;
use crate::campaign::spec::Campaign;
use crate::campaign::Tables;
use crate::report::html::Page;
use crate::report::number;
use crate::report::variable_g::figures::{acceleration_figure, position_figure};

/// The crawler's columns in the summary, as `tethermc query` gives them.
pub const CRAWL_SQL: &str = "SELECT name, count, mean, min, p05, p50, p95, max FROM summary \
     WHERE kind = 'metric' AND name IN ('g_reach_1pct_s', 'g_overshoot_frac', \
     'g_level_error_g', 'trim_residual_g', 'crawl_theta_max_deg')";

/// The section, when the nominal case has the g-control on.
pub(super) fn crawl(
    page: &mut Page,
    c: &Campaign,
    tables: &Tables,
    nominal: &NominalRun,
) -> Result<(), ReportError> {
    if !nominal_inputs(c).params.crawler.trim {
        return Ok(());
    }
    page.section("crawl", "The crawler: variable g and trim");
    match &nominal.run {
        Ok((_, samples)) => {
            page.paragraph(&nominal_figures(nominal));
            let who = "nominal case, true value";
            show(
                page,
                &acceleration_figure(samples, who),
                "The lab's true along-tether acceleration (positive toward the Station) \
                 against the g-control's target.",
            )?;
            show(
                page,
                &position_figure(samples, "nominal case"),
                "The crawler's displacement from where the run started.",
            )?;
        }
        Err(e) => page.paragraph(&format!(
            "The nominal case is not drawn: it failed to run, {e}."
        )),
    }
    page.paragraph(
        "Over the cases that ran: the slowest change of target to come within 1 % of its step, \
         the largest overshoot past a target (a fraction of its step), the largest error of a \
         hold's mean level, the trim's last averaged error and the peak libration while the \
         crawler moves (`tethermc columns --table cases` says more).",
    );
    query_table(page, tables, "crawl", CRAWL_SQL)
}

/// What the nominal rerun did, in words.
fn nominal_figures(nominal: &NominalRun) -> String {
    let m = |name: &str, unit: &str| {
        let v = nominal.metric(name);
        v.map_or("—".to_string(), |v| {
            format!("{} {unit}", number(v)).trim_end().to_string()
        })
    };
    let missed = nominal.metric("g_targets_missed").unwrap_or(0.0);
    let targets = if nominal.metric("g_reach_1pct_s").is_none() && missed == 0.0 {
        "no change of target (the trim alone)".to_string()
    } else {
        format!(
            "every change of target that came within 1 % did so after at most {} ({} never \
             did; 5 %: {}), overshoot {} of the step, hold level within {} of its target",
            m("g_reach_1pct_s", "s"),
            number(missed),
            m("g_reach_5pct_s", "s"),
            m("g_overshoot_frac", ""),
            m("g_level_error_g", "g"),
        )
    };
    format!(
        "The nominal case (rerun, sampled every {} s): {targets}; the trim's last error {} after \
         {} moves; the crawler travels {}, libration peaks at {} and the tensions fall to {} \
         while it moves.",
        number(NOMINAL_INTERVAL_S),
        m("trim_residual_g", "g"),
        m("trim_moves", ""),
        m("crawl_travel_m", "m"),
        m("crawl_theta_max_deg", "deg"),
        m("crawl_tension_min_n", "N"),
    )
}
