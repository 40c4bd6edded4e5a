//! The `tethermc` command line. Each subcommand lives in `src/cli/`; this file only prints the
//! error, with its hint, and exits with the code [`cli::exit::exit_code`] gives it.

mod cli;

use clap::Parser;
use cli::{Cli, Command};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

fn main() -> ExitCode {
    let args = match Cli::try_parse() {
        Ok(args) => args,
        Err(err) => {
            // Help and version go to stdout with code 0, usage errors to stderr with code 2.
            let _ = err.print();
            return ExitCode::from(err.exit_code() as u8);
        }
    };
    cli::hints::set_program(invoked_as());
    let campaign_job = matches!(args.command, Command::Run(_) | Command::Merge(_));
    if !campaign_job {
        quit_when_the_reader_does();
    }
    match run(args.command) {
        Ok(code) => code,
        Err(err) => {
            let hint = cli::hints::hint(&err).unwrap_or_default();
            eprintln!("error: {err:#}{hint}");
            ExitCode::from(cli::exit::exit_code(&err, campaign_job))
        }
    }
}

/// How the commands in messages call this binary again from here: as it was called (argv[0]:
/// a name found on the PATH, or a path, shown relative to the working directory when under it,
/// as `target/debug/tethermc` after `cargo run`, or `./tethermc`), quoted when it holds a
/// space.
fn invoked_as() -> String {
    let called = std::env::args_os()
        .next()
        .map(PathBuf::from)
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or_else(|| PathBuf::from("tethermc"));
    let shown = match std::env::current_dir()
        .ok()
        .and_then(|cwd| called.strip_prefix(cwd).ok().map(Path::to_path_buf))
    {
        // The binary in the working directory: `./tethermc`, not a name the PATH resolves.
        Some(relative) if relative.parent() == Some(Path::new("")) => Path::new(".").join(relative),
        Some(relative) => relative,
        None => called,
    }
    .display()
    .to_string();
    if shown.contains(char::is_whitespace) {
        format!("'{shown}'")
    } else {
        shown
    }
}

/// Output piped into a reader that stops early (`tethermc failures DIR | head`) ends the
/// process quietly, as it does a C tool's, rather than a panic of `println!`. Not for `run`
/// and `merge`, which must not be killed in the middle of their files by a closed pipe.
fn quit_when_the_reader_does() {
    // SAFETY: restoring the default disposition of SIGPIPE, before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

/// Runs the subcommand: exit code 0 on success, 2 for bad input (arguments, parameter values),
/// 1 when the work itself fails (simulation, files), 3 when `run` or `merge` cannot finish.
fn run(command: Command) -> anyhow::Result<ExitCode> {
    match command {
        Command::Sim(a) => cli::sim::run(&a)?,
        Command::Params(a) => cli::params::run(&a)?,
        Command::Columns(a) => cli::columns::run(&a)?,
        Command::Query(a) => cli::query::run(&a)?,
        Command::Failures(a) => cli::failures::run(&a)?,
        Command::Reliability(a) => cli::reliability::run(&a)?,
        Command::Report(a) => cli::report::run(&a)?,
        Command::Paper(a) => cli::paper::run(&a)?,
        Command::Environment(a) => cli::paper::run_environment(&a)?,
        Command::VariableG(a) => cli::paper::run_variable_g(&a)?,
        Command::Run(a) => return cli::run::run(&a),
        Command::Merge(a) => return cli::run::merge_shards(&a),
        Command::Replay(a) => return cli::replay::run(&a),
    }
    Ok(ExitCode::SUCCESS)
}
