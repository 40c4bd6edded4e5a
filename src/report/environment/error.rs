//! What can go wrong writing `reports/environment/`.

use crate::physics::sim::SimError;
use crate::report::plot::PlotError;
use std::path::PathBuf;

/// A run that failed, a figure that could not be drawn, a file that could not be written.
#[derive(Debug, thiserror::Error)]
pub enum EnvironmentError {
    #[error("{what}")]
    Sim {
        what: &'static str,
        source: SimError,
    },
    #[error(transparent)]
    Plot(#[from] PlotError),
    #[error("writing {}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
}
