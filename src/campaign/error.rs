//! The errors of the campaign layer: [`TableError`] for reading and writing the tables,
//! [`RunError`] for runs and merges. Each says what went wrong and where; the underlying error
//! is the `source`, which `{:#}` prints after the message.

use super::layout::{PARTS_DIR, STATE_FILE};
use super::outdir::{merge_command, rerun_command};
use super::query_check::Refusal;
use super::store::ledger::UntrustedPart;
use crate::trace::TraceError;
use polars::prelude::PolarsError;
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
        "{} holds an unfinished run that has no case done yet (of {total}): nothing to read; {}",
        dir.display(),
        match writer {
            Some(pid) => format!(
                "it is being written right now{}, and its cases come with its first part",
                if pid.is_empty() { String::new() } else { format!(" by pid {pid}") }
            ),
            None => format!(
                "continue it with `{}` (its campaign as resolved, or the file it was started from)",
                rerun_command(dir, true)
            ),
        }
    )]
    Unfinished {
        dir: PathBuf,
        total: u64,
        /// The pid of the process writing it right now (empty when unrecorded), if any.
        writer: Option<String>,
    },
    #[error(
        "{} holds a merge that did not finish (tables, but no manifest.json): run `{}` again",
        dir.display(),
        merge_command(dir)
    )]
    UnfinishedMerge { dir: PathBuf },
    #[error(
        "{} holds tables but no manifest.json, which a run writes last: a later run began to \
         replace them and stopped (or is replacing them now); run the campaign into it again \
         (`{}`)",
        dir.display(),
        rerun_command(dir, false)
    )]
    NoManifest { dir: PathBuf },
    #[error(
        "{} is a sharded run none of whose shards has finished, so it has no tables yet: {hint}",
        dir.display()
    )]
    NoShardFinished { dir: PathBuf, hint: String },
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
    /// The error is in what the user asked for (a missing directory or table, a bad query),
    /// not in carrying it out.
    pub fn is_bad_input(&self) -> bool {
        matches!(
            self,
            TableError::NotFound { .. }
                | TableError::NotADirectory { .. }
                | TableError::Unfinished { .. }
                | TableError::UnfinishedMerge { .. }
                | TableError::NoManifest { .. }
                | TableError::NoShardFinished { .. }
                | TableError::Query { .. }
                | TableError::Refused { .. }
        )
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
        "{} holds an interrupted run ({done} of {total} cases done): continue it with \
         --resume, or delete {}/{PARTS_DIR} to start over", dir.display(), dir.display()
    )]
    Unfinished { dir: PathBuf, done: u64, total: u64 },
    #[error("cannot resume the run in {}: {reason}", dir.display())]
    CannotResume { dir: PathBuf, reason: String },
    #[error(
        "{} holds an interrupted run of something else ({reason}): delete {}/{PARTS_DIR} to \
         start over, or choose another --out", dir.display(), dir.display()
    )]
    Occupied { dir: PathBuf, reason: String },
    #[error(
        "interrupted: {done} of {total} cases are safe in {}; continue with the same command \
         (with --resume)", dir.display()
    )]
    Interrupted {
        dir: PathBuf,
        done: u64,
        total: u64,
        /// The parts this resume set aside before it was stopped.
        untrusted: Vec<UntrustedPart>,
    },
    #[error("{}: {message}", dir.display())]
    Shards { dir: PathBuf, message: String },
    #[error(
        "{} holds {files} part files but no run state ({PARTS_DIR}/{STATE_FILE}): which run they \
         belong to is unknown, so they are neither continued nor deleted; move or delete {} to \
         start over", dir.display(), dir.join(PARTS_DIR).display()
    )]
    Stateless { dir: PathBuf, files: usize },
    #[error(
        "{} is being written by another tethermc process{} right now: wait for it to finish \
         (a run stopped with Ctrl-C continues with --resume)", dir.display(),
        if pid.is_empty() { String::new() } else { format!(" (pid {pid})") }
    )]
    Busy { dir: PathBuf, pid: String },
    #[error(
        "{} is not empty and holds no tethermc run (it has {example}): a run writes there, and \
         clears what an earlier run left (traces/, cases.parquet, ...); choose a new or empty \
         directory for --out", dir.display()
    )]
    Foreign { dir: PathBuf, example: String },
}

impl RunError {
    /// The error is in what the user asked for (resume the wrong run, merge what is not
    /// there), not in carrying it out.
    pub fn is_bad_input(&self) -> bool {
        match self {
            RunError::Unfinished { .. }
            | RunError::CannotResume { .. }
            | RunError::Occupied { .. } => true,
            RunError::Shards { .. } | RunError::Foreign { .. } | RunError::Stateless { .. } => true,
            RunError::Table(t) => t.is_bad_input(),
            _ => false,
        }
    }
}
