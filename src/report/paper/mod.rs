//! The paper reproduced (`tethermc paper`): the two nominal scenarios rerun, the figures
//! equivalent to Figs. 4a-f (station-keeping) and 5a-f (deployment) with the paper's axes and
//! units, and a table of every figure the paper states next to the value tethermc computes.
//! Everything in the table comes from the code and the two runs, so [`readme`] is
//! deterministic: a test regenerates it and compares it with the committed
//! `reports/paper/README.md`.

mod claim;
mod claims;
mod figures;
mod readme;
mod runs;

pub use self::claim::Claim;
pub use self::claims::claims;
pub use self::figures::{PaperFigure, FIGURES};
pub use self::readme::{readme, write};
pub use self::runs::{
    Nominal, PaperError, PaperRuns, CONVERGED_RTOL, PHASE_ONE_SETTLE_S, SAMPLE_INTERVAL_S,
    TENSION_COMPARE_FROM_S,
};
