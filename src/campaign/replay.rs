//! Re-runs one case of a finished campaign from its stored `campaign.toml` and checks that the
//! new row equals the stored one, column by column, bit for bit (all but `wall_ms`).

use super::case::CaseRow;
use super::error::{ErrorKind, RunError, TableError};
use super::guard::{Output, OutputError, OutputKind};
use super::inspect::unfinished_run;
use super::layout::{trace_path, CAMPAIGN_FILE, CASES_FILE, MANIFEST_FILE};
use super::query::query;
use super::runner::{mkdir, run_case, sampler_of, trace_case, with_chain, CaseWatch};
use super::shard::{shards_in, Shard};
use super::spec::{Campaign, CampaignError};
use super::store::schema::case_frame;
use crate::physics::recorder::NullRecorder;
use polars::prelude::DataFrame;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    #[error(transparent)]
    Campaign(#[from] CampaignError),
    #[error(transparent)]
    Table(#[from] TableError),
    #[error(transparent)]
    Run(#[from] RunError),
    #[error(transparent)]
    Output(#[from] OutputError),
    #[error("case {case_id} is not in {dir} (the campaign has cases 0 to {})", cases - 1)]
    NoSuchCase {
        case_id: u64,
        cases: u64,
        dir: PathBuf,
    },
    #[error(
        "case {case_id} is not in the tables of {} yet: it belongs to shard {shard}, which has \
         not finished there",
        dir.display()
    )]
    ShardNotRun {
        case_id: u64,
        shard: Shard,
        dir: PathBuf,
    },
    #[error(
        "case {case_id} is not done yet: {} holds an unfinished run ({done} of {total} cases \
         done)",
        dir.display()
    )]
    NotRunYet {
        case_id: u64,
        done: u64,
        total: u64,
        dir: PathBuf,
    },
    #[error("building the replayed row: {0}")]
    Frame(#[from] polars::error::PolarsError),
}

impl ReplayError {
    /// Bad input when the directory or the case asked for does not hold what replay needs;
    /// failed when the work went wrong. A replay that could not write its trace failed: it is
    /// not a run left to finish.
    pub fn kind(&self) -> ErrorKind {
        match self {
            ReplayError::Campaign(_)
            | ReplayError::NoSuchCase { .. }
            | ReplayError::NotRunYet { .. }
            | ReplayError::ShardNotRun { .. } => ErrorKind::BadInput,
            ReplayError::Table(t) => t.kind(),
            ReplayError::Run(r) => match r.kind() {
                ErrorKind::Incomplete => ErrorKind::Failed,
                kind => kind,
            },
            ReplayError::Output(o) => o.kind(),
            ReplayError::Frame(_) => ErrorKind::Failed,
        }
    }
}

/// One column whose replayed value differs from the stored one.
#[derive(Debug, Clone, PartialEq)]
pub struct Difference {
    pub column: String,
    pub stored: String,
    pub replayed: String,
}

#[derive(Debug, Clone)]
pub struct Replay {
    pub row: CaseRow,
    /// Columns compared (every column but `wall_ms`).
    pub compared: usize,
    pub differences: Vec<Difference>,
    /// The trace written; `None` for a case rejected before it ran.
    pub trace: Option<PathBuf>,
}

/// Where a replayed case's trace goes by default: `dir`, or before a merge the shard of `dir`
/// that holds the case (a merge rewrites `dir/traces/`; it leaves the shards' as they are).
fn trace_home(dir: &Path, cases: u64, case_id: u64) -> PathBuf {
    let merged = dir.join(MANIFEST_FILE).is_file();
    let shard = shards_in(dir)
        .into_iter()
        .find(|s| s.cases(cases).contains(&case_id));
    match shard {
        Some(s) if !merged => s.dir(dir),
        _ => dir.to_path_buf(),
    }
}

/// Replays case `case_id` of the campaign in `dir`, writing its trace to `trace` (default
/// `dir/traces/case-NNNNNN.mcap`, or before a merge the same in the case's shard). A `trace`
/// given is checked as [`Output::check`] does (`force`: replace a file that is not a trace).
pub fn replay(
    dir: &Path,
    case_id: u64,
    trace: Option<&Path>,
    force: bool,
) -> Result<Replay, ReplayError> {
    let c = Campaign::load(&dir.join(CAMPAIGN_FILE))?;
    let cases = campaign_cases(dir, &c)?;
    if case_id >= cases {
        return Err(ReplayError::NoSuchCase {
            case_id,
            cases,
            dir: dir.to_path_buf(),
        });
    }
    let stored = query(
        dir,
        &format!("SELECT * FROM cases WHERE case_id = {case_id}"),
    )?;
    if stored.height() != 1 {
        return Err(not_in_tables(dir, &c, case_id));
    }
    let (row, trace) = rerun(dir, &c, case_id, (trace, force))?;
    let fresh = case_frame(std::slice::from_ref(&row), &c.input_names(), c.chained())?;
    let (compared, differences) = compare(&stored, &fresh)?;
    Ok(Replay {
        row,
        compared,
        differences,
        trace,
    })
}

/// The number of cases of `c`: its `cases`, or the rows of a subset simulation, which runs
/// as many as its levels need (`cases` is per level).
fn campaign_cases(dir: &Path, c: &Campaign) -> Result<u64, ReplayError> {
    if !c.chained() {
        return Ok(c.cases);
    }
    let rows = query(dir, "SELECT count(*) AS n FROM cases")?;
    let n = rows.column("n").ok().and_then(|n| n.u32().ok()?.get(0));
    Ok(n.map_or(0, u64::from))
}

/// Why case `case_id` of `c`, within its range, is not in the tables of `dir`: an unfinished
/// run has not done it, its shard has not finished, or it is not there at all.
fn not_in_tables(dir: &Path, c: &Campaign, case_id: u64) -> ReplayError {
    // Not done yet by the unfinished run of this directory (a shard's: if it is one of
    // its cases).
    let unfinished = unfinished_run(dir).filter(|run| {
        let range = run.state.shard.cases(run.state.campaign_cases);
        range.contains(&case_id)
    });
    if let Some(run) = unfinished {
        return ReplayError::NotRunYet {
            case_id,
            done: run.done,
            total: run.total(),
            dir: dir.to_path_buf(),
        };
    }
    // Before a merge the tables are those of the finished shards.
    let split = shards_in(dir).first().map(|s| s.count);
    if let Some(count) = split {
        let shard = (0..count)
            .map(|index| Shard { index, count })
            .find(|s| s.cases(c.cases).contains(&case_id))
            .expect("the shards of a split tile the campaign");
        return ReplayError::ShardNotRun {
            case_id,
            shard,
            dir: dir.to_path_buf(),
        };
    }
    ReplayError::NoSuchCase {
        case_id,
        cases: c.cases,
        dir: dir.to_path_buf(),
    }
}

/// Runs case `case_id` of `c` again: its row, and the trace written (`trace` as given, with
/// `force`, or its default home in `dir`); no trace for a case rejected before it ran.
fn rerun(
    dir: &Path,
    c: &Campaign,
    case_id: u64,
    (trace, force): (Option<&Path>, bool),
) -> Result<(CaseRow, Option<PathBuf>), ReplayError> {
    let sampler = sampler_of(c, &dir.join(CASES_FILE))?;
    if sampler.case(case_id).is_err() {
        // Rejected before it ran: its row again, and nothing to trace.
        let never = AtomicBool::new(false);
        let watch = CaseWatch::start(c.max_case_wall_s, &never);
        let run = run_case(c, &sampler, case_id, &mut NullRecorder, &watch);
        return Ok((with_chain(c, run.row), None));
    }
    let own = trace_path(&trace_home(dir, c.cases, case_id), case_id);
    // Written where the links lead; reported as given.
    let (shown, target) = match trace {
        Some(path) => {
            let output = Output {
                path,
                kind: OutputKind::Trace,
                force,
                owned: Some(&own),
                source: Some(dir),
            };
            (path.to_path_buf(), output.check()?)
        }
        None => (own.clone(), own),
    };
    if let Some(parent) = target.parent() {
        mkdir(parent)?;
    }
    let row = trace_case(c, &sampler, Some(case_id), &target)?.expect("a campaign case has a row");
    Ok((with_chain(c, row), Some(shown)))
}

/// The columns compared (all of `stored`'s but `wall_ms`) and those whose one value differs
/// between `stored` and `fresh`, bit for bit.
fn compare(stored: &DataFrame, fresh: &DataFrame) -> Result<(usize, Vec<Difference>), ReplayError> {
    let mut differences = Vec::new();
    let mut compared = 0;
    for column in stored.columns() {
        let name = column.name().as_str();
        if name == "wall_ms" {
            continue;
        }
        compared += 1;
        let replayed = fresh.column(name)?;
        if !column
            .as_materialized_series()
            .equals_missing(replayed.as_materialized_series())
        {
            differences.push(Difference {
                column: name.to_string(),
                stored: format!("{}", column.get(0)?),
                replayed: format!("{}", replayed.get(0)?),
            });
        }
    }
    Ok((compared, differences))
}
