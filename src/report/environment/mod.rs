//! The real environment's effect on micro-g (`tethermc environment`): the micro-g budget of
//! the nominal station-keeping case under each perturbation alone and all together, and the
//! transmissibility from the Station to the lab, measured against the chain's closed form.
//! Like [`super::paper`], everything on the page comes from the code and its runs, so a test
//! regenerates the README and compares it with the committed `reports/environment/`.

mod budget;
mod readme;
mod transmission;

pub use self::budget::{among_all, Budget, Line, Perturbation, Window, PERTURBATIONS};
pub use self::readme::{readme, spectrum_figure, transmission_figure, write, EnvironmentRuns};
pub use self::transmission::{measure, Point, BANDS_HZ};

/// What can go wrong writing `reports/environment/`.
pub type EnvironmentError = crate::report::reference::PageError;
