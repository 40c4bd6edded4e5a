//! What the reference pages kept in `reports/` share (`tethermc paper`, `tethermc
//! environment`, `tethermc variable-g`): their errors, and writing their files.

use crate::physics::sim::SimError;
use crate::report::plot::PlotError;
use std::path::{Path, PathBuf};

/// A run that failed, a figure that could not be drawn, a file that could not be written.
#[derive(Debug, thiserror::Error)]
pub enum PageError {
    /// `what` names the run: "the nominal deployment run".
    #[error("{what}")]
    Sim { what: String, source: SimError },
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// A campaign the page runs (`reports/variable-g/`): it could not be read, run or queried.
    #[error("the campaign {}", path.display())]
    Campaign {
        path: PathBuf,
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    #[error("writing {}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
}

/// Writes each (file name, contents) of `files` into `dir`, created if need be; returns the
/// paths written, in order.
pub fn write_files(dir: &Path, files: Vec<(String, Vec<u8>)>) -> Result<Vec<PathBuf>, PageError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| PageError::Io { path, source }
    };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    files
        .into_iter()
        .map(|(name, bytes)| {
            let path = dir.join(name);
            std::fs::write(&path, bytes).map_err(io(&path))?;
            Ok(path)
        })
        .collect()
}
