//! The crawler's variable-g capability (`tethermc variable-g`): the default profile of the
//! crawl scenario under exact gravity (the lab's along-tether acceleration against the target,
//! the crawler's position, libration, tensions, and its crawler figures) and the results of
//! the shipped crawl campaigns. Like [`super::environment`], everything on the page comes from
//! the code and its runs, so a test regenerates the README and compares it with the committed
//! `reports/variable-g/`.

mod campaigns;
pub mod figures;
mod readme;

pub use self::campaigns::{speeds_sql, CampaignResult, TextTable, CRAWL_METRICS_SQL, SHIPPED};
pub use self::readme::{readme, write, VariableGRuns};

/// What can go wrong writing `reports/variable-g/`.
pub type VariableGError = crate::report::reference::PageError;
