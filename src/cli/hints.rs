//! What to do next, as commands and flags: the hints the command line adds after the
//! library's errors and warnings, and the program name they call.
//!
//! The library's errors state facts; the hint for one is the end of its message, so it is
//! printed right after the error chain. Each hint begins with its separator (`": "`, `"; "`).

use std::path::Path;
use std::sync::OnceLock;
use tethermc::campaign::layout::{CAMPAIGN_FILE, PARTS_DIR, SHARDS_DIR};
use tethermc::campaign::replay::ReplayError;
use tethermc::campaign::shard::{as_shard_dir, index_ranges};
use tethermc::campaign::{RunError, ShardsError, ShardsLeft, TableError};

/// How to go on after a run is stopped by a signal.
pub const CONTINUE: &str = "; continue with the same command (with --resume)";

static PROGRAM: OnceLock<String> = OnceLock::new();

/// Sets how the commands in tethermc's messages call the binary (main sets it once, to the
/// name it was called by: `target/debug/tethermc` after `cargo run`).
pub fn set_program(name: String) {
    // Set once per process; a second call keeps the first name.
    let _ = PROGRAM.set(name);
}

/// How the commands in messages call the binary: as set, else `tethermc`.
pub fn program() -> &'static str {
    PROGRAM.get().map_or("tethermc", String::as_str)
}

/// The hint that ends the message of `err`: that of the first error in its chain that has one.
pub fn hint(err: &anyhow::Error) -> Option<String> {
    err.chain().find_map(|cause| {
        if let Some(e) = cause.downcast_ref::<TableError>() {
            table_hint(e)
        } else if let Some(e) = cause.downcast_ref::<RunError>() {
            run_hint(e)
        } else {
            cause.downcast_ref::<ReplayError>().and_then(replay_hint)
        }
    })
}

fn table_hint(e: &TableError) -> Option<String> {
    match e {
        TableError::Unfinished {
            dir, writer: None, ..
        } => Some(format!(
            "; continue it with `{}` (its campaign as resolved, or the file it was started from)",
            rerun_command(dir, true)
        )),
        TableError::UnfinishedMerge { dir } => {
            Some(format!(": run `{}` again", merge_command(dir)))
        }
        TableError::NoManifest { dir } => Some(format!(
            "; run the campaign into it again (`{}`)",
            rerun_command(dir, false)
        )),
        TableError::NoShardFinished { shards, .. } => {
            let commands = shards_commands(&shards.top, shards.count, &shards.left)?;
            let sep = if shards.facts().is_some() { "; " } else { ": " };
            Some(format!("{sep}{commands}"))
        }
        _ => None,
    }
}

fn run_hint(e: &RunError) -> Option<String> {
    let parts = |dir: &Path| format!("{}/{PARTS_DIR}", dir.display());
    match e {
        RunError::Table(t) => table_hint(t),
        RunError::Unfinished { dir, .. } => Some(format!(
            ": continue it with --resume, or delete {} to start over",
            parts(dir)
        )),
        RunError::Occupied { dir, .. } => Some(format!(
            ": delete {} to start over, or choose another --out",
            parts(dir)
        )),
        RunError::Interrupted { .. } => Some(CONTINUE.to_string()),
        RunError::Busy { .. } => Some(
            ": wait for it to finish (a run stopped with Ctrl-C continues with --resume)"
                .to_string(),
        ),
        RunError::Foreign { .. } => Some("; choose a new or empty directory for --out".into()),
        RunError::Shards { dir, error } => shards_hint(dir, error),
        _ => None,
    }
}

/// The hint for `error` about the shards of `dir`.
fn shards_hint(dir: &Path, error: &ShardsError) -> Option<String> {
    let again = |shard| format!("run shard {shard} again (or restore the file)");
    match error {
        ShardsError::WholeRunUnfinished { .. } => Some(format!(
            "; continue it with `{}`",
            resume_command(dir, None)
        )),
        ShardsError::NoShards => Some(format!(
            " (run `{}` for each I)",
            run_command("CAMPAIGN.toml", dir, Some("I/N"), false)
        )),
        ShardsError::Unfinished { count, missing } => Some(format!(
            ": {}, then merge",
            shards_commands(dir, *count, missing)?
        )),
        ShardsError::Unrecorded { shard, .. } | ShardsError::Changed { shard, .. } => {
            Some(format!(": {}", again(shard)))
        }
        ShardsError::KeptSeriesMissing { shard, .. } => Some(format!("; {}", again(shard))),
        ShardsError::UnrecordedKeptPart { shard, .. } => {
            Some(format!(": remove it or {}", again(shard)))
        }
        ShardsError::AnotherSplit { .. } => Some(format!(
            ": remove {SHARDS_DIR}/ (after a merge the directory's own tables stand without \
             it) or choose another --out"
        )),
        ShardsError::AnotherCampaign { .. } => Some(" (choose another --out)".to_string()),
        _ => None,
    }
}

fn replay_hint(e: &ReplayError) -> Option<String> {
    match e {
        ReplayError::Table(t) => table_hint(t),
        ReplayError::Run(r) => run_hint(r),
        ReplayError::ShardNotRun { dir, shard, .. } => Some(format!(
            " (`{}`)",
            resume_command(dir, Some(&shard.to_string()))
        )),
        ReplayError::NotRunYet { dir, .. } => {
            Some(format!("; continue it with `{}`", rerun_command(dir, true)))
        }
        _ => None,
    }
}

/// The unfinished shards of a split as a warning names them: which are being written, and the
/// command that runs or continues the others.
pub fn shards_left(shards: &ShardsLeft) -> String {
    let commands = shards_commands(&shards.top, shards.count, &shards.left);
    match (shards.facts(), commands) {
        (Some(facts), Some(commands)) => format!("{facts}; {commands}"),
        (Some(text), None) | (None, Some(text)) => text,
        (None, None) => String::new(),
    }
}

/// How to continue the unfinished run of `dir`, as a warning says it.
pub fn continue_run(dir: &Path) -> String {
    format!("continue it with `{}`", rerun_command(dir, true))
}

/// `tethermc merge TOP`.
pub fn merge_command(top: &Path) -> String {
    format!("{} merge {}", program(), top.display())
}

/// The command that runs the campaign of the directory `top` into it, or its `shard` ("3/8",
/// or "I/8" as a placeholder), continuing what an interrupted run left (`--resume` starts
/// afresh when there is nothing to continue).
fn resume_command(top: &Path, shard: Option<&str>) -> String {
    let campaign = top.join(CAMPAIGN_FILE).display().to_string();
    run_command(&campaign, top, shard, true)
}

/// `tethermc run CAMPAIGN --out TOP [--shard S] [--resume]`.
fn run_command(campaign: &str, top: &Path, shard: Option<&str>, resume: bool) -> String {
    format!(
        "{} run {campaign} --out {}{}{}",
        program(),
        top.display(),
        shard.map_or(String::new(), |s| format!(" --shard {s}")),
        if resume { " --resume" } else { "" }
    )
}

/// The command that runs into `dir` again, a campaign directory or a shard's
/// (`TOP/shards/I-of-N/`, run as `--out TOP --shard I/N`): with `resume`, the campaign the
/// directory holds, continued; without, a fresh run of the campaign the user means (the
/// placeholder `CAMPAIGN.toml`).
fn rerun_command(dir: &Path, resume: bool) -> String {
    let (top, shard) = match as_shard_dir(dir) {
        Some((top, shard)) => (top, Some(shard.to_string())),
        None => (dir, None),
    };
    let campaign = if resume {
        top.join(CAMPAIGN_FILE).display().to_string()
    } else {
        "CAMPAIGN.toml".to_string()
    };
    run_command(&campaign, top, shard.as_deref(), resume)
}

/// How to complete an N-way split of `top`: the shards `left` to run or continue, and the
/// command for each; `None` when none is left. The indices read as ranges: a thousand shards
/// make one short line.
fn shards_commands(top: &Path, count: u64, left: &[u64]) -> Option<String> {
    match left {
        [] => None,
        [one] => Some(format!(
            "run or continue shard {one} of {count} with `{}`",
            resume_command(top, Some(&format!("{one}/{count}")))
        )),
        _ => Some(format!(
            "run or continue shards {} of {count} with `{}`",
            index_ranges(left),
            resume_command(top, Some(&format!("I/{count}")))
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    #[test]
    fn a_hint_ends_the_message_with_the_command() {
        let err = anyhow::Error::new(TableError::UnfinishedMerge {
            dir: PathBuf::from("/r/c"),
        })
        .context("reading /r/c");
        assert_eq!(
            format!("{err:#}{}", hint(&err).unwrap()),
            "reading /r/c: /r/c holds a merge that did not finish (tables, but no \
             manifest.json): run `tethermc merge /r/c` again"
        );
        let shards = RunError::Shards {
            dir: PathBuf::from("/r/c"),
            error: Box::new(ShardsError::Unfinished {
                count: 4,
                missing: vec![0, 1, 3],
            }),
        };
        let err = anyhow::Error::new(shards);
        assert_eq!(
            format!("{err:#}{}", hint(&err).unwrap()),
            "/r/c: 3 of 4 shards missing or unfinished (no manifest.json): run or continue \
             shards 0-1, 3 of 4 with `tethermc run /r/c/campaign.toml --out /r/c --shard I/4 \
             --resume`, then merge"
        );
        assert!(hint(&anyhow::anyhow!("no hint")).is_none());
    }

    #[test]
    fn shards_being_written_come_before_the_command_for_the_others() {
        let shards = ShardsLeft {
            top: PathBuf::from("/r/c"),
            count: 4,
            running: vec![1],
            left: vec![0, 2, 3],
        };
        assert_eq!(
            shards_left(&shards),
            "shard 1 of 4 is being written now; run or continue shards 0, 2-3 of 4 with \
             `tethermc run /r/c/campaign.toml --out /r/c --shard I/4 --resume`"
        );
        let err = anyhow::Error::new(TableError::NoShardFinished {
            dir: PathBuf::from("/r/c"),
            shards: ShardsLeft {
                running: Vec::new(),
                left: vec![2],
                ..shards
            },
        });
        assert_eq!(
            format!("{err:#}{}", hint(&err).unwrap()),
            "/r/c is a sharded run none of whose shards has finished, so it has no tables yet: \
             run or continue shard 2 of 4 with `tethermc run /r/c/campaign.toml --out /r/c \
             --shard 2/4 --resume`"
        );
    }

    #[test]
    fn a_shard_directory_is_run_again_as_its_shard() {
        assert_eq!(
            rerun_command(Path::new("/r/c/shards/2-of-4"), true),
            "tethermc run /r/c/campaign.toml --out /r/c --shard 2/4 --resume"
        );
        assert_eq!(
            rerun_command(Path::new("/r/c"), false),
            "tethermc run CAMPAIGN.toml --out /r/c"
        );
    }
}
