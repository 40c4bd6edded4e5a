//! `tethermc run`: a campaign file in, Parquet tables, traces and a manifest out; and
//! `tethermc merge`, which joins the shards of a campaign directory.

use super::exit::{self, FAILED_EXIT};
use super::hints::{self, CONTINUE};
use super::sensitivity;
use super::UsageError;
use anyhow::Context;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use tethermc::campaign::layout::{
    CAMPAIGN_FILE, MANIFEST_FILE, SENSITIVITY_FILE, SERIES_FILE, TRACES_DIR,
};
use tethermc::campaign::runner::{run_campaign, RunSettings, PART_MAX_CASES, PART_MAX_S};
use tethermc::campaign::spec::{Campaign, Sampling};
use tethermc::campaign::store::ledger::UntrustedPart;
use tethermc::campaign::{merge, ErrorKind, RunError, RunReport, Shard};

#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// The campaign file (see campaigns/)
    campaign: PathBuf,
    /// Output directory [default: reports/<campaign name>/, with --cases
    /// reports/<campaign name>-<N>-cases/]
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Run N cases instead of the file's `cases`: under Monte Carlo sampling the file's first
    /// N, case for case (a Latin hypercube is drawn anew for N)
    #[arg(long, value_name = "N")]
    cases: Option<u64>,
    /// Worker threads, at most 1024 (0: one per core) [default: one per core]
    #[arg(long, value_name = "N", value_parser = thread_count)]
    threads: Option<usize>,
    /// Run only shard I of N (0 <= I < N), into DIR/shards/I-of-N/; `tethermc merge DIR` joins them
    #[arg(long, value_name = "I/N")]
    shard: Option<Shard>,
    /// Continue an interrupted run in DIR: keep its finished parts, run only the missing cases
    #[arg(long)]
    resume: bool,
    /// Close a part file (a checkpoint) after this many cases
    #[arg(long, value_name = "N", default_value_t = PART_MAX_CASES)]
    part_cases: usize,
    /// ... or after this many seconds
    #[arg(long, value_name = "S", default_value_t = PART_MAX_S)]
    part_seconds: f64,
    /// No progress bar and no summary
    #[arg(long)]
    quiet: bool,
}

#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// A campaign directory whose shards/ all finished
    dir: PathBuf,
    /// Threads for the traces, at most 1024 [default: one per core]
    #[arg(long, value_name = "N", value_parser = thread_count)]
    threads: Option<usize>,
    /// No summary
    #[arg(long)]
    quiet: bool,
}

/// Most threads `--threads` starts: beyond, a typo (100000) would spend minutes and gigabytes
/// starting threads before the first case.
const MAX_THREADS: usize = 1024;

fn thread_count(arg: &str) -> Result<usize, String> {
    let n: usize = arg.parse().map_err(|e| format!("{e}"))?;
    if n > MAX_THREADS {
        return Err(format!("at most {MAX_THREADS} threads"));
    }
    Ok(n)
}

/// SIGINT and SIGTERM (Ctrl-C, a scheduler's time limit) set the returned flag, which stops the
/// run cleanly; a second one ends the process at once, saying so and how to go on.
fn stop_on_signals() -> anyhow::Result<Arc<AtomicBool>> {
    let flag = Arc::new(AtomicBool::new(false));
    let message =
        format!("\nstopped at once by a second signal: the finished cases are kept{CONTINUE}\n");
    let code = i32::from(exit::code(ErrorKind::Interrupted));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        let stopping = Arc::clone(&flag);
        let message = message.clone().into_bytes();
        // Runs before the flag is set below, so it finds the flag set from the second signal.
        // SAFETY: the action loads an atomic, writes and exits: async-signal-safe calls only.
        unsafe {
            signal_hook::low_level::register(signal, move || {
                if stopping.load(std::sync::atomic::Ordering::SeqCst) {
                    libc::write(2, message.as_ptr().cast(), message.len());
                    libc::_exit(code);
                }
            })
        }
        .context("installing the signal handler")?;
        signal_hook::flag::register(signal, Arc::clone(&flag))
            .context("installing the signal handler")?;
    }
    Ok(flag)
}

/// Exit code 0 when every case ran, 1 when some did not (rows with status error, timeout or
/// rejected), 130 when stopped by a signal.
pub fn run(args: &RunArgs) -> anyhow::Result<ExitCode> {
    let campaign = load_campaign(args)?;
    if !args.quiet {
        sensitivity::print_design(&campaign);
    }
    check_parts(args)?;
    let out_dir = out_dir(args, &campaign);
    let settings = settings(args, &out_dir)?;
    note_empty_shard(args, &campaign);
    let run_dir = settings.run_dir();
    let finished = run_dir.join(MANIFEST_FILE).is_file();
    // A resume of a run that has finished has nothing to do: it reports the run as it was.
    let finished_before = args.resume && finished;
    if finished && !args.resume && args.shard.is_none() {
        note_replaced(&campaign, &run_dir);
    }
    let what = match args.shard {
        Some(s) => format!("shard {s} of campaign {}", campaign.name),
        None => format!("campaign {}", campaign.name),
    };
    let report = match run_campaign(&campaign, &settings) {
        Ok(report) => report,
        Err(e) => {
            let RunError::Interrupted { untrusted, .. } = &e else {
                return Err(e).with_context(|| format!("{what} into {}", out_dir.display()));
            };
            warn_untrusted(untrusted);
            eprintln!("{e}{CONTINUE}");
            return Ok(ExitCode::from(exit::code(e.kind())));
        }
    };
    warn_of_others_in_traces(&report);
    warn_untrusted(&report.untrusted_parts);
    if settings.cancel.load(std::sync::atomic::Ordering::Relaxed) {
        // The signal came after the last case: the tables and traces were finished instead.
        eprintln!("interrupt received while the results were being written; the run is complete");
    }
    if finished_before && !args.quiet {
        println!(
            "{what}: already complete in {} (nothing to resume); as it finished:",
            run_dir.display()
        );
    }
    if !args.quiet {
        print_summary(&report, &campaign, &what, &out_dir, args.shard.is_some());
        if campaign.sensitivity.is_some() && args.shard.is_none() {
            sensitivity::print_indices(&run_dir)?;
        }
        if campaign.chained() {
            super::reliability::print_estimate(&run_dir, &out_dir);
        }
    }
    Ok(exit_code(&report))
}

/// The campaign file with `--cases` applied; its warnings and a note on a new hypercube go to
/// stderr.
fn load_campaign(args: &RunArgs) -> anyhow::Result<Campaign> {
    let campaign = Campaign::load(&args.campaign).map_err(UsageError::Campaign)?;
    let text = std::fs::read_to_string(&args.campaign).unwrap_or_default();
    for warning in campaign.warnings_at(&args.campaign.display().to_string(), &text) {
        eprintln!("warning: {warning}");
    }
    match args.cases {
        Some(n) => {
            if campaign.sampling == Sampling::LatinHypercube && n != campaign.cases {
                eprintln!(
                    "note: --cases {n} draws a new Latin hypercube of {n} cases: they are not \
                     the first {n} of the file's {}",
                    campaign.cases
                );
            }
            campaign
                .with_cases(n)
                .map_err(|problem| UsageError::Option(format!("--cases {n}: {problem}")).into())
        }
        None => Ok(campaign),
    }
}

/// `--part-cases` and `--part-seconds` as a part can hold them.
fn check_parts(args: &RunArgs) -> anyhow::Result<()> {
    if args.part_cases == 0 {
        return Err(
            UsageError::Option("--part-cases 0: a part holds at least 1 case".into()).into(),
        );
    }
    if args.part_seconds.is_nan() || args.part_seconds <= 0.0 {
        return Err(UsageError::Option(format!(
            "--part-seconds {} must be positive",
            args.part_seconds
        ))
        .into());
    }
    Ok(())
}

/// `--out`, or a directory under reports/ named after the campaign and `--cases`.
fn out_dir(args: &RunArgs, campaign: &Campaign) -> PathBuf {
    args.out.clone().unwrap_or_else(|| {
        // Not the full campaign's directory, which a run of fewer cases would replace.
        let name = match args.cases {
            Some(n) => format!("{}-{n}-cases", campaign.name),
            None => campaign.name.clone(),
        };
        PathBuf::from("reports").join(name)
    })
}

/// The run's settings from the options; a signal stops it.
fn settings(args: &RunArgs, out_dir: &Path) -> anyhow::Result<RunSettings> {
    Ok(RunSettings {
        threads: args.threads.unwrap_or(0),
        progress: !args.quiet,
        shard: args.shard,
        resume: args.resume,
        part_max_cases: args.part_cases,
        part_max_s: args.part_seconds,
        cancel: stop_on_signals()?,
        ..RunSettings::new(out_dir)
    })
}

/// A note when `--shard` holds none of the cases.
fn note_empty_shard(args: &RunArgs, campaign: &Campaign) {
    if let Some(shard) = args.shard {
        if shard.cases(campaign.cases).is_empty() {
            eprintln!(
                "note: shard {shard} holds none of the {} cases (more shards than cases); it \
                 finishes empty",
                campaign.cases
            );
        }
    }
}

/// The line that says what ran, in how long and how fast, then the outcome.
fn print_summary(report: &RunReport, campaign: &Campaign, what: &str, out_dir: &Path, shard: bool) {
    let ran = report.cases - report.resumed;
    let cases = counted(report.cases, &format!("{} case", campaign.scenario));
    // After a resume the time and the rate are this run's: of the cases it ran.
    let which = if report.resumed > 0 {
        format!(
            "{ran} of {cases} run ({} kept from the interrupted run)",
            report.resumed
        )
    } else {
        cases
    };
    println!(
        "{what}: {which} in {:.2} s on {}{}",
        report.wall_s,
        counted(report.threads as u64, "thread"),
        // A resume that found every case done ran none: no rate to speak of.
        if ran > 0 {
            format!(" ({:.0} cases/s)", ran as f64 / report.wall_s)
        } else {
            String::new()
        },
    );
    print_outcome(report, out_dir, shard);
}

/// Says on stderr which parts a resume set aside, why, and where they went.
fn warn_untrusted(parts: &[UntrustedPart]) {
    for part in parts {
        let moved = part
            .moved_to
            .as_ref()
            .map(|to| format!("moved to {}", to.display()))
            .unwrap_or_default();
        eprintln!(
            "warning: {} is not trusted ({}): {moved}; its cases run again",
            part.path.display(),
            part.reason
        );
    }
}

/// Says on stderr when a fresh run replaces the finished run of another campaign in `dir`
/// (the same campaign run again is no news), and what changed.
fn note_replaced(campaign: &Campaign, dir: &Path) {
    let Ok(old) = std::fs::read_to_string(dir.join(CAMPAIGN_FILE)) else {
        return;
    };
    let changes = campaign.changes_since(&old);
    if !changes.is_empty() {
        eprintln!(
            "note: replacing the finished run of another campaign in {} (what changed: {})",
            dir.display(),
            changes.join("; ")
        );
    }
}

/// Says on stderr what the run or merge left in `traces/` that tethermc did not write.
fn warn_of_others_in_traces(report: &RunReport) {
    let others = &report.others_in_traces;
    if !others.is_empty() {
        eprintln!(
            "warning: {}/ keeps {} tethermc did not write: {}",
            report.out_dir.join(TRACES_DIR).display(),
            counted(others.len() as u64, "file"),
            others.join(", ")
        );
    }
}

/// "1 trace", "2 traces".
fn counted(n: u64, noun: &str) -> String {
    format!("{n} {noun}{}", if n == 1 { "" } else { "s" })
}

fn print_outcome(report: &RunReport, out_dir: &Path, shard: bool) {
    println!(
        "  {} ok, {}, {}, {} rejected; {} failed (any flag or not ok); {}",
        report.ok,
        counted(report.errors, "error"),
        counted(report.timeouts, "timeout"),
        report.rejected,
        report.failed,
        counted(report.traces.len() as u64, "trace")
    );
    let dir = out_dir.display();
    // series.parquet only where the campaign keeps a series.
    let series = if report.out_dir.join(SERIES_FILE).is_file() {
        "series.parquet, "
    } else {
        ""
    };
    let series = if report.out_dir.join(SENSITIVITY_FILE).is_file() {
        format!("{series}sensitivity.parquet, ")
    } else {
        series.to_string()
    };
    println!(
        "  results in {}/ ({})",
        report.out_dir.display(),
        if shard {
            "cases.parquet, traces/; the summary comes with the merge".to_string()
        } else {
            format!("cases.parquet, summary.parquet, {series}traces/")
        }
    );
    if shard {
        println!(
            "  when every shard has run: {}",
            hints::merge_command(out_dir)
        );
    } else {
        // One command a line, so that the lines paste into a shell as they are.
        let me = hints::program();
        println!("  next:");
        println!("    {me} failures {dir}");
        println!("    {me} report {dir}");
        println!("    {me} query {dir} \"SELECT * FROM summary\"");
    }
}

fn exit_code(report: &RunReport) -> ExitCode {
    if report.not_ok() == 0 {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(FAILED_EXIT)
    }
}

/// Exit code as `run`'s: 0 when every case ran, 1 when some did not.
pub fn merge_shards(args: &MergeArgs) -> anyhow::Result<ExitCode> {
    let report = merge(&args.dir, args.threads.unwrap_or(0))
        .with_context(|| format!("merging the shards of {}", args.dir.display()))?;
    warn_of_others_in_traces(&report);
    if !args.quiet {
        println!("merged {} cases in {:.2} s", report.cases, report.wall_s);
        print_outcome(&report, &args.dir, false);
        if args.dir.join(SENSITIVITY_FILE).is_file() {
            sensitivity::print_indices(&args.dir)?;
        }
    }
    Ok(exit_code(&report))
}
