//! The exit codes of `tethermc`, decided in one place from the kind of the error.
//!
//! 0 success; 1 the work failed, or some cases of a run did; 2 bad input; 3 a `run` or `merge`
//! that could not finish; 4 another process writes the directory; 130 stopped by a signal.

use super::UsageError;
use tethermc::campaign::guard::OutputError;
use tethermc::campaign::replay::ReplayError;
use tethermc::campaign::{ErrorKind, RunError, TableError};
use tethermc::physics::sim::SimError;

/// The work failed (a simulation, a file), or some cases of a run did not run to their end.
pub const FAILED_EXIT: u8 = 1;
/// What the user asked for cannot be done as asked.
pub const BAD_INPUT_EXIT: u8 = 2;
/// A `run` or `merge` that could not finish (I/O: a full disk, an unwritable or missing
/// directory); the cases finished are kept in their parts.
pub const INCOMPLETE_EXIT: u8 = 3;
/// A `run` or `merge` refused because another process writes its directory now (a scheduler
/// may retry it later; bad input, 2, it should not).
pub const BUSY_EXIT: u8 = 4;
/// A run stopped by SIGINT or SIGTERM (128 + SIGINT, as shells report it).
pub const INTERRUPTED_EXIT: u8 = 130;

/// The exit code of an error of `kind`.
pub fn code(kind: ErrorKind) -> u8 {
    match kind {
        ErrorKind::BadInput => BAD_INPUT_EXIT,
        ErrorKind::Busy => BUSY_EXIT,
        ErrorKind::Incomplete => INCOMPLETE_EXIT,
        ErrorKind::Interrupted => INTERRUPTED_EXIT,
        ErrorKind::Failed => FAILED_EXIT,
    }
}

/// The exit code of `err`, from the kinds of the errors in its chain: busy before bad input
/// before the others. In a `campaign_job` (`run`, `merge`) a failure, or an error of no kind,
/// is a run that could not finish: it must not look like one whose cases partly errored
/// (exit 1, a complete result).
pub fn exit_code(err: &anyhow::Error, campaign_job: bool) -> u8 {
    let kinds: Vec<ErrorKind> = err.chain().filter_map(kind_of).collect();
    let first = [
        ErrorKind::Busy,
        ErrorKind::BadInput,
        ErrorKind::Interrupted,
        ErrorKind::Incomplete,
        ErrorKind::Failed,
    ]
    .into_iter()
    .find(|kind| kinds.contains(kind));
    match first {
        Some(ErrorKind::Failed) | None if campaign_job => INCOMPLETE_EXIT,
        Some(kind) => code(kind),
        None => FAILED_EXIT,
    }
}

/// The kind of one error of a chain, if it has one.
fn kind_of(cause: &(dyn std::error::Error + 'static)) -> Option<ErrorKind> {
    if cause.is::<UsageError>() {
        Some(ErrorKind::BadInput)
    } else if let Some(e) = cause.downcast_ref::<TableError>() {
        Some(e.kind())
    } else if let Some(e) = cause.downcast_ref::<RunError>() {
        Some(e.kind())
    } else if let Some(e) = cause.downcast_ref::<ReplayError>() {
        Some(e.kind())
    } else if let Some(e) = cause.downcast_ref::<OutputError>() {
        Some(e.kind())
    } else {
        cause.downcast_ref::<SimError>().map(SimError::kind)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn io() -> std::io::Error {
        std::io::Error::other("disk full")
    }

    #[test]
    fn each_kind_has_its_exit_code() {
        let dir = PathBuf::from("/r/c");
        let busy = RunError::Busy {
            dir: dir.clone(),
            pid: String::new(),
        };
        let missing = TableError::NotFound {
            path: dir.clone(),
            what: "campaign directory",
        };
        let unwritable = RunError::Io {
            path: dir.clone(),
            source: io(),
        };
        let interrupted = RunError::Interrupted {
            dir: dir.clone(),
            done: 1,
            total: 2,
            untrusted: Vec::new(),
        };
        let unreadable = TableError::Io {
            path: dir.clone(),
            source: io(),
        };
        let usage = UsageError::Option("--out".into());
        for (err, job, expect) in [
            (anyhow::Error::new(busy), true, 4),
            (anyhow::Error::new(missing).context("reading"), false, 2),
            (anyhow::Error::new(unwritable), true, 3),
            (anyhow::Error::new(interrupted), true, 130),
            (anyhow::Error::new(unreadable), false, 1),
            (anyhow::Error::new(usage), true, 2),
            (anyhow::anyhow!("of no kind"), false, 1),
            (anyhow::anyhow!("of no kind"), true, 3),
        ] {
            assert_eq!(
                exit_code(&err, job),
                expect,
                "{err:#} (run or merge: {job})"
            );
        }
        let codes = [
            ErrorKind::BadInput,
            ErrorKind::Busy,
            ErrorKind::Incomplete,
            ErrorKind::Interrupted,
            ErrorKind::Failed,
        ]
        .map(code);
        assert_eq!(codes, [2, 4, 3, 130, 1]);
    }
}
