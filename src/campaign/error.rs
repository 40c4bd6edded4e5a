//! The errors of the campaign layer: [`TableError`] for reading and writing the tables,
//! [`RunError`] for runs and merges, [`ShardsError`] for the shards of a directory. Each holds
//! what went wrong and where, as data; the underlying error is the `source`, which `{:#}`
//! prints after the message. Each has a [`kind`](TableError::kind), which the command line
//! turns into an exit code. The command line also adds the commands that would help.

use super::layout::{CAMPAIGN_FILE, CASES_FILE, MANIFEST_FILE, PARTS_DIR, SHARDS_DIR, STATE_FILE};
use super::manifest::{JsonError, Mismatch};
use super::query_check::Refusal;
use super::shard::{index_ranges, Shard};
use super::spec::CampaignError;
use super::store::ledger::{Untrusted, UntrustedPart};
pub use crate::error_kind::ErrorKind;
use crate::trace::TraceError;
use polars::prelude::PolarsError;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// What went wrong with a table, and where.
#[derive(Debug, thiserror::Error)]
pub enum TableError {
    #[error("{}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{}", path.display())]
    Polars { path: PathBuf, source: PolarsError },
    #[error("{}: {what} not found", path.display())]
    NotFound { path: PathBuf, what: &'static str },
    #[error("{} is a file, not a campaign directory", path.display())]
    NotADirectory { path: PathBuf },
    #[error("{}: {message}", path.display())]
    Corrupt { path: PathBuf, message: String },
    #[error(
        "{} holds an unfinished run that has no case done yet (of {total}): nothing to read{}",
        dir.display(),
        match writer {
            Some(pid) => format!(
                "; it is being written right now{}, and its cases come with its first part",
                if pid.is_empty() { String::new() } else { format!(" by pid {pid}") }
            ),
            None => String::new(),
        }
    )]
    Unfinished {
        dir: PathBuf,
        total: u64,
        /// The pid of the process writing it right now (empty when unrecorded), if any.
        writer: Option<String>,
    },
    #[error(
        "{} holds a merge that did not finish (tables, but no manifest.json)",
        dir.display()
    )]
    UnfinishedMerge { dir: PathBuf },
    #[error(
        "{} holds tables but no manifest.json, which a run writes last: a later run began to \
         replace them and stopped (or is replacing them now)",
        dir.display()
    )]
    NoManifest { dir: PathBuf },
    #[error(
        "{} is a sharded run none of whose shards has finished, so it has no tables yet{}",
        dir.display(),
        shards.facts().map_or(String::new(), |f| format!(": {f}"))
    )]
    NoShardFinished { dir: PathBuf, shards: ShardsLeft },
    #[error("SQL query `{}`: {message}", quoted(sql))]
    Query {
        sql: String,
        /// What went wrong, in SQL's terms ([`sql_message`]), and why a table it names is
        /// missing.
        message: String,
    },
    #[error("SQL query `{}`: {refusal}", quoted(sql))]
    Refused { sql: String, refusal: Refusal },
    #[error(
        "SQL query `{}`: stopped after {seconds_s} s, its time budget",
        quoted(sql)
    )]
    TimedOut { sql: String, seconds_s: f64 },
}

/// Longest query that a message repeats whole; a longer one is cut, with its length said.
const QUOTED_SQL_CHARS: usize = 240;

/// `sql` as a message repeats it: whole when short, else its start and its length (a refused
/// 64-KiB query would otherwise fill the terminal).
fn quoted(sql: &str) -> String {
    match sql.char_indices().nth(QUOTED_SQL_CHARS) {
        None => sql.to_string(),
        Some((cut, _)) => format!("{} ... ({} bytes in all)", &sql[..cut], sql.len()),
    }
}

impl TableError {
    /// Bad input when the error is in what the user asked for (a missing directory or table,
    /// a bad query), failed when carrying it out went wrong.
    pub fn kind(&self) -> ErrorKind {
        match self {
            TableError::NotFound { .. }
            | TableError::NotADirectory { .. }
            | TableError::Unfinished { .. }
            | TableError::UnfinishedMerge { .. }
            | TableError::NoManifest { .. }
            | TableError::NoShardFinished { .. }
            | TableError::Query { .. }
            | TableError::Refused { .. } => ErrorKind::BadInput,
            TableError::Io { .. }
            | TableError::Polars { .. }
            | TableError::Corrupt { .. }
            | TableError::TimedOut { .. } => ErrorKind::Failed,
        }
    }
}

/// The shards of an N-way split that have not finished: those being written now, and those
/// left to run or continue.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ShardsLeft {
    /// The campaign directory they split.
    pub top: PathBuf,
    pub count: u64,
    pub running: Vec<u64>,
    pub left: Vec<u64>,
}

impl ShardsLeft {
    /// What is known of them without a command to suggest: which are being written, or, when
    /// none is and none is left, that their tables do not read as this campaign's.
    pub fn facts(&self) -> Option<String> {
        let count = self.count;
        match (self.running.as_slice(), self.left.is_empty()) {
            ([], true) => Some(format!(
                "every shard of {count} has its manifest, but their tables cannot be read as \
                 this campaign's (does {} still hold the campaign they ran?)",
                self.top.join(CAMPAIGN_FILE).display()
            )),
            ([], false) => None,
            ([one], _) => Some(format!("shard {one} of {count} is being written now")),
            (running, _) => Some(format!(
                "shards {} of {count} are being written now",
                index_ranges(running)
            )),
        }
    }
}

/// A polars error at `path`.
pub(crate) fn polars_at(path: &Path) -> impl FnOnce(PolarsError) -> TableError + '_ {
    move |source| TableError::Polars {
        path: path.to_path_buf(),
        source,
    }
}

/// An I/O error at `path`.
pub(crate) fn io_at(path: &Path) -> impl FnOnce(std::io::Error) -> TableError + '_ {
    move |source| TableError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// What went wrong with a run or a merge.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error("cannot create output directory {path}")]
    OutputDir {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error(transparent)]
    Table(#[from] TableError),
    #[error("trace {path}")]
    Trace { path: PathBuf, source: TraceError },
    #[error("writing {path}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("thread pool: {0}")]
    Pool(#[from] rayon::ThreadPoolBuildError),
    #[error(
        "{} holds an interrupted run ({done} of {total} cases done)",
        dir.display()
    )]
    Unfinished { dir: PathBuf, done: u64, total: u64 },
    #[error("cannot resume the run in {}: {reason}", dir.display())]
    CannotResume {
        dir: PathBuf,
        reason: Box<ResumeRefusal>,
    },
    #[error(
        "{} holds an interrupted run of something else ({reason}{changes})",
        dir.display()
    )]
    Occupied {
        dir: PathBuf,
        reason: Box<Mismatch>,
        changes: Changes,
    },
    #[error(
        "interrupted: {done} of {total} cases are safe in {}",
        dir.display()
    )]
    Interrupted {
        dir: PathBuf,
        done: u64,
        total: u64,
        /// The parts this resume set aside before it was stopped.
        untrusted: Vec<UntrustedPart>,
    },
    #[error("{}: {error}", dir.display())]
    Shards {
        dir: PathBuf,
        error: Box<ShardsError>,
    },
    /// The campaign file of a directory to merge does not load.
    #[error("{}", dir.display())]
    ShardsCampaign { dir: PathBuf, source: CampaignError },
    #[error(
        "{} holds {files} part files but no run state ({PARTS_DIR}/{STATE_FILE}): which run they \
         belong to is unknown, so they are neither continued nor deleted; move or delete {} to \
         start over", dir.display(), dir.join(PARTS_DIR).display()
    )]
    Stateless { dir: PathBuf, files: usize },
    #[error(
        "{} is being written by another tethermc process{} right now", dir.display(),
        if pid.is_empty() { String::new() } else { format!(" (pid {pid})") }
    )]
    Busy { dir: PathBuf, pid: String },
    #[error(
        "{} is not empty and holds no tethermc run (it has {example}): a run writes there, and \
         clears what an earlier run left (traces/, cases.parquet, ...)", dir.display()
    )]
    Foreign { dir: PathBuf, example: String },
    /// A subset simulation's level whose p0-quantile ties two different cases: a margin with
    /// plateaus.
    #[error(
        "subset simulation in {} stopped at level {level}: its {rank}th and next smallest \
         limit-state values are two cases with the same value {value}, so no threshold leaves \
         p0 of the cases beyond it; the limit state needs a margin that varies continuously",
        dir.display()
    )]
    Degenerate {
        dir: PathBuf,
        level: u32,
        rank: u64,
        value: f64,
    },
    /// Subset simulation runs its levels one after another, each from the one before.
    #[error(
        "{} is a subset simulation: its levels run one after another, each from the cases of \
         the one before, so it cannot be split into shards; run it whole (its chains are \
         spread over the threads)", dir.display()
    )]
    SubsetShards { dir: PathBuf },
}

impl RunError {
    /// Bad input when the user asked for the wrong thing (resume the wrong run, merge what is
    /// not there), busy when another process writes the directory, incomplete when the run or
    /// merge could not finish, interrupted when a signal stopped it.
    pub fn kind(&self) -> ErrorKind {
        match self {
            RunError::Unfinished { .. }
            | RunError::CannotResume { .. }
            | RunError::Occupied { .. }
            | RunError::Shards { .. }
            | RunError::ShardsCampaign { .. }
            | RunError::Foreign { .. }
            | RunError::Stateless { .. }
            | RunError::Degenerate { .. }
            | RunError::SubsetShards { .. } => ErrorKind::BadInput,
            RunError::Busy { .. } => ErrorKind::Busy,
            RunError::Interrupted { .. } => ErrorKind::Interrupted,
            RunError::Table(t) if t.kind() == ErrorKind::BadInput => ErrorKind::BadInput,
            RunError::Table(_)
            | RunError::OutputDir { .. }
            | RunError::Trace { .. }
            | RunError::Io { .. }
            | RunError::Pool(_) => ErrorKind::Incomplete,
        }
    }
}

/// Why a run cannot be resumed.
#[derive(Debug, thiserror::Error)]
pub enum ResumeRefusal {
    /// Its run state or manifest does not read.
    #[error(transparent)]
    Unreadable(#[from] JsonError),
    /// Its parts are another run's.
    #[error("{mismatch}{changes}")]
    Parts {
        mismatch: Mismatch,
        changes: Changes,
    },
    /// The run there finished, and is another run.
    #[error("its finished run does not match: {mismatch}{changes}")]
    Finished {
        mismatch: Mismatch,
        changes: Changes,
    },
}

/// The settings that changed between two campaigns ([`super::spec::Campaign::changes_since`]),
/// shown as "; what changed: a; b; ..." (the first few), or nothing when there are none.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Changes(pub Vec<String>);

impl std::fmt::Display for Changes {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        const SHOWN: usize = 8;
        let changes = &self.0;
        if changes.is_empty() {
            return Ok(());
        }
        write!(
            f,
            "; what changed: {}",
            changes[..changes.len().min(SHOWN)].join("; ")
        )?;
        if changes.len() > SHOWN {
            write!(f, "; and {} more", changes.len() - SHOWN)?;
        }
        Ok(())
    }
}

/// Why the shards of a directory cannot be merged, or run there.
#[derive(Debug, thiserror::Error)]
pub enum ShardsError {
    #[error(
        "a finished run of the whole campaign, not shards: nothing to merge (its tables are \
         complete)"
    )]
    WholeRunFinished,
    #[error(
        "an unfinished run of the whole campaign ({done} of {total} cases done), not shards: \
         nothing to merge"
    )]
    WholeRunUnfinished { done: u64, total: u64 },
    #[error("no shards in {SHARDS_DIR}/")]
    NoShards,
    #[error(
        "shards of two splits: {} and {} (keep one split; remove the other from {SHARDS_DIR}/)",
        a.dir_name(), b.dir_name()
    )]
    TwoSplits { a: Shard, b: Shard },
    #[error(
        "{} of {count} shards missing or unfinished (no {MANIFEST_FILE})",
        missing.len()
    )]
    Unfinished { count: u64, missing: Vec<u64> },
    #[error(transparent)]
    Manifest(JsonError),
    #[error("shard {}: {reason}", shard.dir_name())]
    Mismatch { shard: Shard, reason: Mismatch },
    /// `path` is the shard's manifest.
    #[error(
        "{} records no checksum of its {CASES_FILE} (an earlier tethermc wrote it)",
        path.display()
    )]
    Unrecorded { path: PathBuf, shard: Shard },
    #[error(
        "{} is missing: the shard keeps its series parts there for the merge",
        path.display()
    )]
    KeptSeriesMissing { path: PathBuf, shard: Shard },
    #[error("{} is not among the files its shard recorded", path.display())]
    UnrecordedKeptPart { path: PathBuf, shard: Shard },
    #[error("{} is not the file its shard wrote ({reason})", path.display())]
    Changed {
        path: PathBuf,
        reason: Untrusted,
        shard: Shard,
    },
    /// A shard's table does not hold the cases `expect` once each.
    #[error(
        "{} holds {rows} rows ({unique} distinct case ids, span {span:?}); shard {} of {} must \
         hold cases {expect:?} once each", file.display(), shard.index, shard.count
    )]
    CaseIds {
        file: PathBuf,
        rows: u64,
        unique: u64,
        span: Option<(u64, u64)>,
        shard: Shard,
        expect: Range<u64>,
    },
    #[error("the shards hold {rows} cases, the campaign has {cases}")]
    CaseCount { rows: u64, cases: u64 },
    #[error(
        "{SHARDS_DIR}/ holds another split, {}-way (shard {} and others); the shards of one \
         directory split it one way", example.count, example.dir_name()
    )]
    AnotherSplit { example: Shard },
    #[error(
        "{} holds another campaign; the shards of one directory run one campaign{changes}",
        path.display()
    )]
    AnotherCampaign { path: PathBuf, changes: Changes },
}
