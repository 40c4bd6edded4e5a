//! The error of the trace writers.

/// Why a trace could not be written. Recorder methods return nothing, so a recorder keeps the
/// first error and its `finish` returns it.
#[derive(Debug, thiserror::Error)]
pub enum TraceError {
    #[error(transparent)]
    Io(#[from] std::io::Error),
    #[error(transparent)]
    Mcap(#[from] ::mcap::McapError),
    #[error(transparent)]
    Json(#[from] serde_json::Error),
}
