//! The commands tethermc's messages suggest for a campaign directory (run, resume, merge),
//! built in one place so that they agree, and how a shard directory names its campaign
//! directory.

use super::layout::{CAMPAIGN_FILE, SHARDS_DIR};
use super::shard::Shard;
use std::path::Path;
use std::sync::OnceLock;

static PROGRAM: OnceLock<String> = OnceLock::new();

/// Sets how the commands in tethermc's messages call the binary (the command line sets it
/// once, to the name it was called by: `target/debug/tethermc` after `cargo run`).
pub fn set_program(name: String) {
    // Set once per process; a second call keeps the first name.
    let _ = PROGRAM.set(name);
}

/// How the commands in messages call the binary: as set, else `tethermc`.
pub fn program() -> &'static str {
    PROGRAM.get().map_or("tethermc", String::as_str)
}

/// `tethermc merge TOP`.
pub fn merge_command(top: &Path) -> String {
    format!("{} merge {}", program(), top.display())
}

/// The command that runs the campaign of the directory `top` into it, or its `shard` ("3/8",
/// or "I/8" as a placeholder), continuing what an interrupted run left (`--resume` starts
/// afresh when there is nothing to continue).
pub fn resume_command(top: &Path, shard: Option<&str>) -> String {
    let campaign = top.join(CAMPAIGN_FILE).display().to_string();
    run_command(&campaign, top, shard, true)
}

/// `tethermc run CAMPAIGN --out TOP [--shard S] [--resume]`.
pub fn run_command(campaign: &str, top: &Path, shard: Option<&str>, resume: bool) -> String {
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
pub fn rerun_command(dir: &Path, resume: bool) -> String {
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
/// command for each.
pub fn shards_hint(top: &Path, count: u64, left: &[u64]) -> String {
    match left {
        [] => format!(
            "every shard of {count} has its manifest, but their tables cannot be read as this \
             campaign's (does {} still hold the campaign they ran?)",
            top.join(CAMPAIGN_FILE).display()
        ),
        [one] => format!(
            "run or continue shard {one} of {count} with `{}`",
            resume_command(top, Some(&format!("{one}/{count}")))
        ),
        _ => format!(
            "run or continue shards {} of {count} with `{}`",
            index_ranges(left),
            resume_command(top, Some(&format!("I/{count}")))
        ),
    }
}

/// The shard of `dir` when it is a shard directory `TOP/shards/I-of-N/`, with TOP.
pub fn as_shard_dir(dir: &Path) -> Option<(&Path, Shard)> {
    let shard = Shard::from_dir_name(&dir.file_name()?.to_string_lossy())?;
    let shards = dir.parent()?;
    (shards.file_name()? == SHARDS_DIR).then_some((shards.parent()?, shard))
}

/// Sorted indices as ranges: "0-3, 5, 7-9".
pub(crate) fn index_ranges(indices: &[u64]) -> String {
    let mut ranges: Vec<(u64, u64)> = Vec::new();
    for &i in indices {
        match ranges.last_mut() {
            Some((_, end)) if *end + 1 == i => *end = i,
            _ => ranges.push((i, i)),
        }
    }
    let shown: Vec<String> = ranges
        .iter()
        .map(|&(a, b)| {
            if a == b {
                a.to_string()
            } else {
                format!("{a}-{b}")
            }
        })
        .collect();
    shown.join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indices_read_as_ranges() {
        assert_eq!(index_ranges(&[0, 1, 2, 3, 5, 7, 8, 9]), "0-3, 5, 7-9");
        assert_eq!(index_ranges(&[4]), "4");
        let many: Vec<u64> = (0..998).chain([999]).collect();
        assert_eq!(index_ranges(&many), "0-997, 999");
    }

    #[test]
    fn a_shard_directory_names_its_campaign_directory() {
        let (top, shard) = as_shard_dir(Path::new("/r/c/shards/2-of-4")).unwrap();
        assert_eq!(
            (top, shard),
            (Path::new("/r/c"), Shard { index: 2, count: 4 })
        );
        assert!(as_shard_dir(Path::new("/r/c/other/2-of-4")).is_none());
        assert!(as_shard_dir(Path::new("/r/c")).is_none());
    }
}
