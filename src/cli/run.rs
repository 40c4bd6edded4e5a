//! `tethermc run`: a campaign file in, Parquet tables, traces and a manifest out.

use super::UsageError;
use anyhow::Context;
use std::path::PathBuf;
use std::process::ExitCode;
use tethermc::campaign::runner::{run_campaign, RunSettings};
use tethermc::campaign::spec::Campaign;

#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// The campaign file (see campaigns/)
    campaign: PathBuf,
    /// Output directory [default: reports/<campaign name>/]
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Worker threads [default: one per core]
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
    /// No progress bar and no summary
    #[arg(long)]
    quiet: bool,
}

/// Exit code 0 when every case ran, 1 when some errored (they are rows with status "error").
pub fn run(args: &RunArgs) -> anyhow::Result<ExitCode> {
    let campaign = Campaign::load(&args.campaign).map_err(UsageError::Campaign)?;
    let out_dir = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("reports").join(&campaign.name));
    let settings = RunSettings {
        out_dir: out_dir.clone(),
        threads: args.threads.unwrap_or(0),
        progress: !args.quiet,
    };
    let report = run_campaign(&campaign, &settings)
        .with_context(|| format!("campaign {} into {}", campaign.name, out_dir.display()))?;
    if !args.quiet {
        println!(
            "{}: {} {} cases in {:.2} s on {} threads ({:.0} cases/s)",
            campaign.name,
            report.cases,
            campaign.scenario,
            report.wall_s,
            report.threads,
            report.cases as f64 / report.wall_s
        );
        println!(
            "  {} ok, {} errors; {} failed (any flag or error); {} traces",
            report.ok,
            report.errors,
            report.failed,
            report.traces.len()
        );
        let dir = out_dir.display();
        println!("  results in {dir}/ (cases.parquet, summary.parquet, traces/)");
        println!(
            "  next: tethermc failures {dir}    tethermc query {dir} \"SELECT * FROM summary\""
        );
    }
    Ok(if report.errors == 0 {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
