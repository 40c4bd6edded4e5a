//! Argument definitions and the subcommands of the `tethermc` binary. The library does the
//! work; these modules parse, validate and print, suggest what to do next ([`hints`]) and
//! decide the exit code ([`exit`]).

pub mod columns;
pub mod exit;
pub mod failures;
pub mod hints;
pub mod paper;
pub mod params;
pub mod query;
pub mod reliability;
pub mod replay;
pub mod report;
pub mod run;
mod sensitivity;
pub mod sim;
mod table;

use tethermc::campaign::guard::OutputError;
use tethermc::campaign::RunRecord;
use tethermc::physics::params::ParamError;

/// Dispersion campaigns for the three-mass tethered micro-g laboratory.
#[derive(Debug, clap::Parser)]
#[command(name = "tethermc", version, about)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands: one run (`sim`, `params`), campaigns (`run`), their queries (`query`,
/// `failures`), `replay` and `report`, the paper's figures (`paper`), the environment's page
/// (`environment`) and the crawler's (`variable-g`).
#[derive(Debug, clap::Subcommand)]
pub enum Command {
    /// Simulate one scenario and print its metrics
    Sim(sim::SimArgs),
    /// List every parameter that `sim --set` accepts
    Params(params::ParamsArgs),
    /// What every column of a campaign's tables (cases, summary, series, sensitivity) means
    Columns(columns::ColumnsArgs),
    /// SQL over a campaign's tables `cases`, `summary`, `series` and `sensitivity` (when there)
    Query(query::QueryArgs),
    /// The failed cases of a campaign, worst first
    Failures(failures::FailuresArgs),
    /// A campaign's failure probability: subset simulation's estimate, levels and design point,
    /// or each flag's proportion (a one-sided bound when none failed)
    Reliability(reliability::ReliabilityArgs),
    /// Run a dispersion campaign (or one shard of it) from a campaign file
    Run(run::RunArgs),
    /// Join the finished shards of a campaign directory into its tables and traces
    Merge(run::MergeArgs),
    /// Re-run one case of a finished campaign exactly and write its trace
    Replay(replay::ReplayArgs),
    /// Write DIR/report.html: one self-contained page on a finished campaign
    Report(report::ReportArgs),
    /// Rerun the paper's nominal scenarios: Figs. 4 and 5 and its stated figures
    Paper(paper::PaperArgs),
    /// The real environment's micro-g budget and the Station-to-lab transmissibility
    Environment(paper::EnvironmentArgs),
    /// The crawler's default variable-g profile and the shipped crawl campaigns
    VariableG(paper::VariableGArgs),
}

/// A request that cannot be carried out as given (exit code 2).
#[derive(Debug, thiserror::Error)]
pub enum UsageError {
    #[error("--set {arg}")]
    Set { arg: String, source: ParamError },
    #[error(transparent)]
    Params(#[from] ParamError),
    #[error(transparent)]
    Campaign(#[from] tethermc::campaign::spec::CampaignError),
    #[error("{0}")]
    Option(String),
}

/// A refused output file (given with `option`) as the user's error: one of a campaign's
/// files, or a file that only `--force` replaces. One that cannot be checked as it is.
pub fn refused_output(option: &str, err: OutputError) -> anyhow::Error {
    match err {
        OutputError::InCampaign { .. } => {
            UsageError::Option(format!("{option} {err}; write elsewhere")).into()
        }
        OutputError::NotOurs { .. } => {
            UsageError::Option(format!("{option} {err}; give --force to replace it")).into()
        }
        OutputError::Io { .. } => err.into(),
    }
}

/// Says on stderr when `dir` is a sharded run, not merged, whose shards have not all
/// finished, or an unfinished run: its tables then hold only the finished cases.
pub fn warn_if_partial(dir: &std::path::Path) {
    use tethermc::campaign::{unfinished_shards, writer_of};
    let Some(record) = RunRecord::of(dir) else {
        return;
    };
    for part in &record.untrusted {
        eprintln!(
            "warning: {} is left out of the tables: {}",
            part.path.display(),
            part.reason
        );
    }
    if let Some((done, count)) = record.partial_shards() {
        let begun = record.cases_in_unfinished_shards();
        let cases = if begun > 0 {
            format!("their cases and the {begun} the others have finished so far")
        } else {
            "only their cases".to_string()
        };
        eprintln!(
            "warning: {} is a sharded run with {done} of {count} shards finished: the tables \
             hold {cases} ({})",
            dir.display(),
            hints::shards_left(&unfinished_shards(dir, count))
        );
    } else if let Some((done, total)) = record.partial_run().filter(|&(done, _)| done > 0) {
        let going_on = match writer_of(dir) {
            Some(pid) if pid.is_empty() => "it is being written right now".to_string(),
            Some(pid) => format!("it is being written right now, by pid {pid}"),
            None => hints::continue_run(dir),
        };
        eprintln!(
            "warning: {} holds an unfinished run ({done} of {total} cases done): the tables hold \
             only those cases, and its traces come when it finishes ({going_on})",
            dir.display(),
        );
    }
}
