//! `tethermc report DIR`: the campaign report, one self-contained `DIR/report.html`.

use std::path::PathBuf;
use tethermc::report::campaign::write_report;

#[derive(Debug, clap::Args)]
pub struct ReportArgs {
    /// The campaign directory that `tethermc run` wrote
    dir: PathBuf,
}

pub fn run(args: &ReportArgs) -> anyhow::Result<()> {
    super::warn_if_partial(&args.dir);
    let path = write_report(&args.dir)?;
    println!("{}", path.display());
    Ok(())
}
