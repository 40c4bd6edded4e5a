//! The campaign report, `DIR/report.html`: the campaign at a glance, failure probabilities,
//! metric histograms, the nominal case's micro-g budget, the crawler's panel, what drives the
//! failures, a subset simulation's estimate, a `[sensitivity]` campaign's Sobol' indices and
//! the time histories, read from a campaign directory (`campaign.toml`, `manifest.json`,
//! `reliability.json`, the `cases`, `summary`, `series` and `sensitivity` tables) and reruns
//! of the nominal
//! case. The tables are printed from the same SQL that `tethermc query` runs, formatted with
//! [`number`], so the page and a query agree digit for digit.
//!
//! One file a section ([`glance`], [`failures`], [`histograms`], [`budget`], [`crawl`],
//! [`drivers`], [`reliability`], [`sensitivity`], [`histories`]), above what they draw from ([`cases`]) and the page helpers
//! ([`page`]); this file puts them in order and writes the page.

mod budget;
mod cases;
mod crawl;
mod drivers;
mod error;
mod failures;
mod glance;
mod histograms;
mod histories;
mod page;
mod reliability;
mod sensitivity;

pub use self::cases::NOMINAL_INTERVAL_S;
pub use self::crawl::CRAWL_SQL;
pub use self::error::ReportError;
pub use self::failures::FLAG_SQL;
pub use self::glance::STATUS_SQL;
pub use self::histograms::HISTOGRAM_BINS;
pub use self::histories::WORST_CASES;
pub(crate) use self::page::frame_cells;
pub use self::sensitivity::SENSITIVITY_SQL;
pub use crate::campaign::layout::REPORT_FILE;

use self::cases::{Cases, NominalRun};
use crate::campaign::layout::{write_atomic, CAMPAIGN_FILE};
use crate::campaign::spec::Campaign;
use crate::campaign::{hold, open_tables, RunRecord};
use crate::report::html::Page;
use std::path::{Path, PathBuf};

/// Writes `dir/report.html` and returns its path.
pub fn write_report(dir: &Path) -> Result<PathBuf, ReportError> {
    // Held until the page is written: a run that finishes meanwhile waits, then removes a
    // page made of its unfinished tables, so a partial page never outlives its inputs.
    let _held = hold(dir)?;
    let html = render(dir)?;
    let path = dir.join(REPORT_FILE);
    // Through a temporary and a rename: two reports at once do not interleave, and a link
    // standing in the page's place is replaced, not followed to the file it names.
    let io = |source| ReportError::Io {
        path: path.clone(),
        source,
    };
    write_atomic(&path, |tmp| std::fs::write(tmp, &html).map_err(io), io)?;
    Ok(path)
}

/// The report of the campaign in `dir`, as one HTML document.
pub fn render(dir: &Path) -> Result<String, ReportError> {
    // The tables first: a directory that is not there is the user's mistake (exit code 2).
    let tables = open_tables(dir)?;
    let campaign = Campaign::load(&dir.join(CAMPAIGN_FILE))?;
    let manifest = read_manifest(dir)?;
    let cases = Cases::read(&tables)?;
    let nominal = NominalRun::simulate(&campaign);
    let mut page = Page::new(&format!("Campaign report: {}", campaign.name));
    glance::glance(&mut page, &campaign, &manifest, &tables)?;
    failures::failures(&mut page, &campaign, &tables)?;
    histograms::histograms(&mut page, &campaign, &cases, &nominal)?;
    budget::budget(&mut page, &campaign)?;
    crawl::crawl(&mut page, &campaign, &tables, &nominal)?;
    drivers::drivers(&mut page, &cases, &nominal)?;
    reliability::reliability(&mut page, &campaign, dir)?;
    sensitivity::sensitivity(&mut page, &campaign, &tables)?;
    histories::histories(&mut page, &campaign, &tables, &cases, &nominal)?;
    Ok(page.finish())
}

/// The directory's manifest, or before a merge the one made from its finished shards.
fn read_manifest(dir: &Path) -> Result<RunRecord, ReportError> {
    RunRecord::of(dir).ok_or_else(|| ReportError::Manifest {
        path: dir.join("manifest.json"),
        message: "missing or unreadable (and no finished shards)".into(),
    })
}
