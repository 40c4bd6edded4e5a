//! The real environment's effect on micro-g (`tethermc environment`): the micro-g budget of
//! the nominal station-keeping case under each perturbation alone and all together, and the
//! transmissibility from the Station to the lab, measured against the chain's closed form.
//! Like [`super::paper`], everything on the page comes from the code and its runs, so a test
//! regenerates the README and compares it with the committed `reports/environment/`.

mod budget;
mod readme;
mod transmission;

pub use self::budget::{Budget, Line, Perturbation, Window, PERTURBATIONS};
pub use self::readme::{readme, transmission_figure, write, EnvironmentRuns};
pub use self::transmission::{measure, Point, BANDS_HZ};

use crate::physics::sim::SimError;
use crate::report::plot::PlotError;
use std::path::PathBuf;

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
