//! What a directory holds: a finished run, an unfinished one (and how far it got), shards
//! (finished or not), or someone else's files. Read without touching anything: a run may still
//! be writing.

use super::error::ShardsLeft;
use super::layout::{CAMPAIGN_FILE, MANIFEST_FILE, PARTS_DIR, STATE_FILE};
use super::lock::writer_of;
use super::manifest::{names_a_version, Manifest, ManifestFigures, RunState, ShardOf};
use super::shard::{shards_in, Shard};
use super::spec::{Campaign, RESOLVED_HEADER};
use super::store::ledger::UntrustedPart;
use super::store::parts::read_parts;
use std::path::{Path, PathBuf};

/// What the unfinished run of a directory has finished: its complete parts, read without
/// touching anything (a run may still be writing).
pub struct UnfinishedRun {
    pub state: RunState,
    /// The complete case parts, in case order.
    pub cases: Vec<PathBuf>,
    /// The series parts of those cases that have one (the series part lands first).
    pub series: Vec<PathBuf>,
    /// Cases in those parts.
    pub done: u64,
    /// The parts left out because they fail their checks ([`super::store::parts::check_part`]).
    pub untrusted: Vec<UntrustedPart>,
}

impl UnfinishedRun {
    /// Cases the run (or its shard) is to do.
    pub fn total(&self) -> u64 {
        let range = self.state.shard.cases(self.state.campaign_cases);
        range.end - range.start
    }
}

/// The unfinished run of `dir`, or `None` if `dir` holds none. A run is unfinished from its
/// first part until its manifest is written: after its tables (while it writes the traces)
/// too, so a run killed then is not taken for a finished one.
pub fn unfinished_run(dir: &Path) -> Option<UnfinishedRun> {
    if dir.join(MANIFEST_FILE).is_file() {
        return None;
    }
    let parts_dir = dir.join(PARTS_DIR);
    let state = RunState::read(&parts_dir).ok()?;
    let range = state.shard.cases(state.campaign_cases);
    let (parts, untrusted) = read_parts(&parts_dir, (&range, &state.campaign_hash)).ok()?;
    Some(UnfinishedRun {
        state,
        done: parts.iter().map(|p| p.rows).sum(),
        cases: parts.iter().map(|p| p.cases.clone()).collect(),
        series: parts.into_iter().filter_map(|p| p.series).collect(),
        untrusted,
    })
}

/// How far the unfinished run of `dir` got: `(cases done, cases in the run)`, or `None` if
/// `dir` holds no unfinished run ([`unfinished_run`]).
pub fn unfinished_progress(dir: &Path) -> Option<(u64, u64)> {
    unfinished_run(dir).map(|u| (u.done, u.total()))
}

/// The shards of `dir` that finished, in the order of [`shards_in`]: each has its manifest,
/// the manifest names the shard its directory does (a shard directory copied under another
/// name does not count) and the campaign of `dir/campaign.toml` (a shard of another
/// campaign does not either).
pub fn finished_shards(dir: &Path) -> Vec<Shard> {
    let campaign = Campaign::load(&dir.join(CAMPAIGN_FILE)).map(|c| c.hash());
    shards_in(dir)
        .into_iter()
        .filter(|s| {
            ShardOf::read(&s.dir(dir)).is_some_and(|m| {
                m.shard == *s && campaign.as_ref().is_ok_and(|hash| m.campaign_hash == *hash)
            })
        })
        .collect()
}

/// The shards of `dir` that began but have not finished, with what they finished so far
/// (their part files, read without touching anything), in the order of [`shards_in`]: only
/// those of the campaign of `dir/campaign.toml`, each in its own directory.
pub fn unfinished_shard_runs(dir: &Path) -> Vec<(Shard, UnfinishedRun)> {
    let Ok(campaign) = Campaign::load(&dir.join(CAMPAIGN_FILE)) else {
        return Vec::new();
    };
    let hash = campaign.hash();
    shards_in(dir)
        .into_iter()
        .filter_map(|s| {
            let run = unfinished_run(&s.dir(dir))?;
            (run.state.shard == s && run.state.campaign_hash == hash).then_some((s, run))
        })
        .collect()
}

/// The shards of `top`'s N-way split that have not finished: those being written right now,
/// and those left to run or continue.
pub fn unfinished_shards(top: &Path, count: u64) -> ShardsLeft {
    let finished = finished_shards(top);
    let (running, left): (Vec<u64>, Vec<u64>) = (0..count)
        .filter(|&index| !finished.contains(&Shard { index, count }))
        .partition(|&index| writer_of(&Shard { index, count }.dir(top)).is_some());
    ShardsLeft {
        top: top.to_path_buf(),
        count,
        running,
        left,
    }
}

/// The name of an entry of `dir` when `dir` holds someone else's files: it shows no sign of a
/// tethermc run (below) and has an entry a run would not have put there before it starts.
/// `None` for a run directory, an empty or a missing one.
///
/// A run is recognised by what only tethermc writes ([`is_run_dir`]). Before any of it exists
/// a directory may hold hidden files, the Slurm script's `slurm/`, logs (`*.log`, `*.out`: a
/// redirected run, `nohup.out`, Slurm's `slurm-%j.out`), a volume's `lost+found`, and the
/// temporaries of shards starting at the same moment (`campaign.toml.*.tmp`). The directory is
/// listed once, so a shard that starts while another writes its first files sees either their
/// temporaries or the finished ones.
pub fn foreign_entry(dir: &Path) -> Option<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .ok()?
        .filter_map(Result::ok)
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    if is_run_dir(dir) {
        return None;
    }
    // A first run stopped between making parts/ and renaming its run.json into it.
    let parts_begun = || {
        std::fs::read_dir(dir.join(PARTS_DIR)).is_ok_and(|entries| {
            entries
                .filter_map(Result::ok)
                .all(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        })
    };
    let before_a_run = |name: &str| {
        name.starts_with('.')
            || ["slurm", "lost+found"].contains(&name)
            || (name == PARTS_DIR && parts_begun())
            || name.ends_with(".log")
            || name.ends_with(".out")
            || (name.starts_with(&format!("{CAMPAIGN_FILE}.")) && name.ends_with(".tmp"))
    };
    names.into_iter().find(|name| !before_a_run(name))
}

/// `dir` holds a tethermc run, finished or not: the resolved `campaign.toml` (its first line),
/// `parts/run.json`, a `manifest.json` naming the tethermc version, or `shards/I-of-N/`.
pub fn is_run_dir(dir: &Path) -> bool {
    std::fs::read_to_string(dir.join(CAMPAIGN_FILE))
        .unwrap_or_default()
        .starts_with(RESOLVED_HEADER)
        || dir.join(PARTS_DIR).join(STATE_FILE).is_file()
        || names_a_version(dir)
        || !shards_in(dir).is_empty()
}

/// How far the run of a campaign directory got, as its manifest says or, before it has one,
/// its unfinished run or its shards.
#[derive(Debug, Clone, PartialEq)]
pub enum Progress {
    /// It ran whole or was merged: its own manifest.
    Finished,
    /// A run of the whole campaign, unfinished.
    Unfinished { done: u64, total: u64 },
    /// A sharded run, not merged: `finished` of `count` shards have their manifest, and the
    /// others hold `cases_in_unfinished` cases so far.
    Sharded {
        finished: u64,
        count: u64,
        cases_in_unfinished: u64,
    },
}

/// What the manifest of a campaign directory says, for reports: its own when it ran whole or
/// was merged; while its run is unfinished, how far it got (no wall time or threads yet); else
/// what its shards say (the finished ones' wall time summed, the version and threads of the
/// first, and the cases the unfinished ones hold so far).
#[derive(Debug, Clone, PartialEq)]
pub struct RunRecord {
    pub figures: ManifestFigures,
    pub progress: Progress,
    /// The part files that the tables of an unfinished run (or shard) leave out because they
    /// fail their checks.
    pub untrusted: Vec<UntrustedPart>,
}

impl RunRecord {
    /// The record of `dir`; `None` when it has no readable manifest, no unfinished run and no
    /// shard that finished or did some of its cases.
    pub fn of(dir: &Path) -> Option<RunRecord> {
        if dir.join(MANIFEST_FILE).is_file() {
            return Some(RunRecord {
                figures: ManifestFigures::read(dir)?,
                progress: Progress::Finished,
                untrusted: Vec::new(),
            });
        }
        if let Some(run) = unfinished_run(dir) {
            // The run's own figures come with its manifest; until then, how far it got.
            return Some(RunRecord {
                figures: ManifestFigures {
                    tethermc_version: Some(run.state.tethermc_version.clone()),
                    threads: None,
                    wall_s: None,
                },
                progress: Progress::Unfinished {
                    done: run.done,
                    total: run.total(),
                },
                untrusted: run.untrusted,
            });
        }
        Self::of_shards(dir)
    }

    /// The record of the shards of `dir`, before a merge.
    fn of_shards(dir: &Path) -> Option<RunRecord> {
        let manifests: Vec<Manifest> = finished_shards(dir)
            .iter()
            .filter_map(|s| Manifest::read(&s.dir(dir)).ok())
            .collect();
        let unfinished = unfinished_shard_runs(dir);
        let begun: u64 = unfinished.iter().map(|(_, run)| run.done).sum();
        let (version, count) = match (manifests.first(), unfinished.first()) {
            (Some(m), _) => (m.state.tethermc_version.clone(), m.state.shard.count),
            (None, Some((s, run))) if begun > 0 => (run.state.tethermc_version.clone(), s.count),
            _ => return None,
        };
        let wall_s: f64 = manifests.iter().map(|m| m.report.wall_s).sum();
        Some(RunRecord {
            figures: ManifestFigures {
                tethermc_version: Some(version),
                threads: manifests.first().map(|m| m.report.threads),
                wall_s: (!manifests.is_empty()).then_some(wall_s),
            },
            progress: Progress::Sharded {
                finished: manifests.len() as u64,
                count,
                cases_in_unfinished: begun,
            },
            untrusted: unfinished
                .into_iter()
                .flat_map(|(_, run)| run.untrusted)
                .collect(),
        })
    }

    /// `(finished, count)` of the shards when this is a sharded run, not merged, whose shards
    /// have not all finished.
    pub fn partial_shards(&self) -> Option<(u64, u64)> {
        match self.progress {
            Progress::Sharded {
                finished, count, ..
            } => (finished < count).then_some((finished, count)),
            _ => None,
        }
    }

    /// The cases that the unfinished shards of a sharded run hold so far.
    pub fn cases_in_unfinished_shards(&self) -> u64 {
        match self.progress {
            Progress::Sharded {
                cases_in_unfinished,
                ..
            } => cases_in_unfinished,
            _ => 0,
        }
    }

    /// `(cases done, cases to do)` when this is an unfinished run.
    pub fn partial_run(&self) -> Option<(u64, u64)> {
        match self.progress {
            Progress::Unfinished { done, total } => Some((done, total)),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn what_counts_as_a_run_directory() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let write = |name: &str, text: &str| std::fs::write(dir.join(name), text).unwrap();
        assert_eq!(foreign_entry(&dir.join("missing")), None);
        assert_eq!(foreign_entry(dir), None, "empty");
        // What may be there before a run's first file.
        for name in [".gitkeep", "run.log", "nohup.out", "campaign.toml.4242.tmp"] {
            write(name, "");
        }
        std::fs::create_dir_all(dir.join("slurm")).unwrap();
        std::fs::create_dir_all(dir.join("lost+found")).unwrap();
        assert_eq!(foreign_entry(dir), None);
        // Names a run clears, without a sign that a run wrote them: someone else's.
        std::fs::create_dir_all(dir.join("traces")).unwrap();
        assert_eq!(foreign_entry(dir).as_deref(), Some("traces"));
        // A campaign file of the user's is not the resolved one a run writes.
        write(CAMPAIGN_FILE, "name = \"mine\"\n");
        assert!(foreign_entry(dir).is_some());
        write(CAMPAIGN_FILE, &format!("{RESOLVED_HEADER}\nname = \"c\"\n"));
        assert_eq!(foreign_entry(dir), None);
        std::fs::remove_file(dir.join(CAMPAIGN_FILE)).unwrap();
        std::fs::remove_dir(dir.join("traces")).unwrap();
        // Generic names count only with tethermc's content; a parts/ that a first run began
        // (empty, or its run.json not yet renamed into place) is its own.
        std::fs::create_dir_all(dir.join(PARTS_DIR)).unwrap();
        assert_eq!(foreign_entry(dir), None);
        write(&format!("{PARTS_DIR}/{STATE_FILE}.tmp"), "{");
        assert_eq!(foreign_entry(dir), None);
        write(&format!("{PARTS_DIR}/mine.txt"), "");
        assert_eq!(foreign_entry(dir).as_deref(), Some(PARTS_DIR));
        std::fs::remove_file(dir.join(PARTS_DIR).join("mine.txt")).unwrap();
        write(MANIFEST_FILE, "{}");
        assert_eq!(foreign_entry(dir).as_deref(), Some(MANIFEST_FILE));
        write(MANIFEST_FILE, "{\"tethermc_version\": \"0.5.0\"}");
        assert_eq!(foreign_entry(dir), None);
        std::fs::remove_file(dir.join(MANIFEST_FILE)).unwrap();
        write(&format!("{PARTS_DIR}/{STATE_FILE}"), "{}");
        assert_eq!(foreign_entry(dir), None);
    }
}
