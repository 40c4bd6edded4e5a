//! `tethermc replay`: re-runs one case of a finished campaign exactly, compares it with the
//! stored row and writes its trace.

use std::path::PathBuf;
use std::process::ExitCode;
use tethermc::campaign::replay::{replay, ReplayError};
use tethermc::campaign::Status;

#[derive(Debug, clap::Args)]
pub struct ReplayArgs {
    /// A campaign output directory (holds campaign.toml and cases.parquet)
    dir: PathBuf,
    /// The case to re-run
    #[arg(long, value_name = "N")]
    case: u64,
    /// Where to write the trace [default: DIR/traces/case-NNNNNN.mcap]
    #[arg(long, value_name = "FILE.mcap")]
    trace: Option<PathBuf>,
    /// Replaces a --trace FILE that is not a tethermc trace (never a campaign's file)
    #[arg(long, requires = "trace")]
    force: bool,
}

/// Exit code 0 when every stored value is reproduced bit for bit, 1 otherwise.
pub fn run(args: &ReplayArgs) -> anyhow::Result<ExitCode> {
    super::warn_if_partial(&args.dir);
    let r =
        replay(&args.dir, args.case, args.trace.as_deref(), args.force).map_err(|e| match e {
            ReplayError::Output(refused) => super::refused_output("--trace", refused),
            e => anyhow::Error::new(e).context(format!(
                "replaying case {} of {}",
                args.case,
                args.dir.display()
            )),
        })?;
    // As the table has it: flags for a case that ran to its end, the status otherwise.
    let outcome = if r.row.status == Status::Ok {
        format!(
            "flags raised: {}{}",
            r.row.flags.raised(),
            if r.row.failed() { " (failed)" } else { "" }
        )
    } else {
        "it did not run to its end".to_string()
    };
    let trace = r.trace.as_ref().map_or_else(
        || "no trace (rejected before it ran)".to_string(),
        |t| format!("trace {}", t.display()),
    );
    println!(
        "case {}: status {}, {outcome}, {trace}",
        args.case,
        r.row.status.name(),
    );
    if let Some(e) = &r.row.error {
        println!("  error: {e}");
    }
    if r.differences.is_empty() {
        println!("  all {} stored values reproduced bit for bit", r.compared);
        return Ok(ExitCode::SUCCESS);
    }
    println!("  {} of {} values differ:", r.differences.len(), r.compared);
    for d in &r.differences {
        println!(
            "    {:<32} stored {:<24} replayed {}",
            d.column, d.stored, d.replayed
        );
    }
    Ok(ExitCode::from(super::exit::FAILED_EXIT))
}
