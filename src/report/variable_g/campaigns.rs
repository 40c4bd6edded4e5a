//! The shipped crawl campaigns on the page: each one in `campaigns/` run whole into a
//! temporary directory, and what its tables say of the flags, the crawler's columns and, when
//! the crawl speed is dispersed, the speeds of the cases that passed and of those that raised
//! each flag.

use crate::campaign::runner::{run_campaign, RunSettings};
use crate::campaign::spec::Campaign;
use crate::campaign::{open_tables, Tables};
use crate::report::campaign::{frame_cells, FLAG_SQL};
use crate::report::reference::PageError;
use std::path::{Path, PathBuf};

/// The shipped crawl campaigns, as files of `campaigns/`.
pub const SHIPPED: [&str; 2] = ["variable-g.toml", "crawl-speed.toml"];

/// The crawler's columns (and the residual micro-g) over the cases, from the summary.
pub const CRAWL_METRICS_SQL: &str = "SELECT name, count, p05, p50, p95, max FROM summary \
     WHERE kind = 'metric' AND name IN ('g_reach_1pct_s', 'g_reach_5pct_s', \
     'g_overshoot_frac', 'g_level_error_g', 'trim_residual_g', 'crawl_theta_max_deg', \
     'crawl_tension_min_n', 'crawl_slack_events', 'residual_accel_rms_g')";

/// The crawl speeds of the cases that passed and of those that raised each of `flags` (a
/// flag column's name, or `failed`), as one query.
pub fn speeds_sql(flags: &[String]) -> String {
    let select = |label: &str, filter: &str| {
        format!(
            "SELECT '{label}' AS cases_with, count(*) AS cases, min(crawl_speed_m_s) AS \
             slowest_m_s, max(crawl_speed_m_s) AS fastest_m_s FROM cases WHERE {filter}"
        )
    };
    std::iter::once(select("passed", "status = 'ok' AND NOT failed"))
        .chain(flags.iter().map(|f| select(f, f)))
        .collect::<Vec<_>>()
        .join(" UNION ALL ")
}

/// A query's result as text: its header and cells (numbers as the reports print them).
#[derive(Debug, Clone, PartialEq)]
pub struct TextTable {
    pub sql: String,
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

/// What one shipped campaign found.
#[derive(Debug, Clone, PartialEq)]
pub struct CampaignResult {
    pub name: String,
    pub cases: u64,
    pub seed: u64,
    pub flags: TextTable,
    pub metrics: TextTable,
    /// When `crawl_speed_m_s` is one of its inputs.
    pub speeds: Option<TextTable>,
}

/// Why a campaign of the page could not be run or read.
type Failure = Box<dyn std::error::Error + Send + Sync>;

/// Each of [`SHIPPED`] with what it found, `None` for a file that is not in `dir`.
pub fn run_shipped(dir: &Path) -> Result<Vec<(&'static str, Option<CampaignResult>)>, PageError> {
    SHIPPED
        .iter()
        .map(|file| {
            let path = dir.join(file);
            let result = path.exists().then(|| run_one(&path)).transpose()?;
            Ok((*file, result))
        })
        .collect()
}

/// Runs the campaign at `path` whole, in a temporary directory removed afterwards.
fn run_one(path: &Path) -> Result<CampaignResult, PageError> {
    let fail = |source: Failure| PageError::Campaign {
        path: path.to_path_buf(),
        source,
    };
    let c = Campaign::load(path).map_err(|e| fail(e.into()))?;
    let out = scratch_dir(&c.name);
    let _ = std::fs::remove_dir_all(&out);
    let result = run_campaign(&c, &RunSettings::new(&out))
        .map_err(|e| fail(e.into()))
        .and_then(|_| {
            let tables = open_tables(&out).map_err(|e| fail(e.into()))?;
            summarise(&c, &tables).map_err(fail)
        });
    let _ = std::fs::remove_dir_all(&out);
    result
}

/// Where the page runs the campaign `name`: the system's temporary directory, one a process.
fn scratch_dir(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("tethermc-variable-g-{}-{name}", std::process::id()))
}

fn summarise(c: &Campaign, tables: &Tables) -> Result<CampaignResult, Failure> {
    let table = |sql: &str| -> Result<TextTable, Failure> {
        let df = tables.query(sql)?;
        Ok(TextTable {
            sql: sql.to_string(),
            header: df.columns().iter().map(|c| c.name().to_string()).collect(),
            rows: frame_cells(&df)?,
        })
    };
    let flags = table(FLAG_SQL)?;
    let names: Vec<String> = flags.rows.iter().map(|r| r[0].clone()).collect();
    let speeds = if tables.inputs.iter().any(|n| n == "crawl_speed_m_s") {
        Some(table(&speeds_sql(&names))?)
    } else {
        None
    };
    Ok(CampaignResult {
        name: c.name.clone(),
        cases: c.cases,
        seed: c.seed,
        flags,
        metrics: table(CRAWL_METRICS_SQL)?,
        speeds,
    })
}
