//! What can stop a campaign report.

use crate::campaign::spec::CampaignError;
use crate::campaign::TableError;
use crate::report::plot::PlotError;
use polars::prelude::PolarsError;
use std::path::PathBuf;

/// Why the report could not be made, with the file or table it concerns.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error(transparent)]
    Campaign(#[from] CampaignError),
    /// Not transparent, so that the exit code sees a bad-input `TableError` in the chain.
    #[error("reading the campaign tables")]
    Table(#[from] TableError),
    #[error("processing the campaign tables")]
    Polars(#[from] PolarsError),
    #[error("{}: {message}", path.display())]
    Manifest { path: PathBuf, message: String },
    #[error(transparent)]
    Plot(#[from] PlotError),
    #[error("writing {}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
}
