//! What kind of failure an error is, as the command line sorts them into exit codes.
//!
//! The library's errors say what went wrong; their `kind()` says whose it is to fix.

/// Whose failure an error is: the user's request, another process, or the work itself.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorKind {
    /// What the user asked for cannot be done as asked (a missing table, a bad query, the
    /// wrong run to resume).
    BadInput,
    /// Another process writes the directory now: worth a retry later.
    Busy,
    /// A run or merge that could not finish (a full disk, an unwritable directory).
    Incomplete,
    /// A run stopped by a signal; its finished cases are kept.
    Interrupted,
    /// Doing it failed (a simulation, an unreadable file).
    Failed,
}
