//! The names of a run directory's files and folders, the temporary names they are written
//! under, and the one atomic write: temporary, fsync, rename. Depends on nothing else in
//! `campaign`.
//!
//! A run directory holds `campaign.toml`, the tables, `manifest.json` (written last), `traces/`,
//! `report.html` and the lock files; while it runs, `parts/` with `run.json`, the ledger and the
//! part files; a sharded run, `shards/I-of-N/`, each a run directory of its own.

use std::path::{Path, PathBuf};

/// The campaign as resolved, written into a run directory before its first case: what
/// `replay`, `report`, `merge` and `--resume` read back.
pub const CAMPAIGN_FILE: &str = "campaign.toml";
pub const CASES_FILE: &str = "cases.parquet";
pub const SUMMARY_FILE: &str = "summary.parquet";
pub const SERIES_FILE: &str = "series.parquet";
/// A subset simulation's estimate, levels and design point.
pub const RELIABILITY_FILE: &str = "reliability.json";
/// The Sobol' indices of a campaign with a `[sensitivity]` section.
pub const SENSITIVITY_FILE: &str = "sensitivity.parquet";
/// Where a finished shard keeps its series: the part files as written, which `tethermc merge`
/// joins with the other shards' (a shard does not join them itself: that would write the
/// largest table twice).
pub const SHARD_SERIES_DIR: &str = "series";
/// The part directory inside a run directory.
pub const PARTS_DIR: &str = "parts";
/// The run state inside the part directory.
pub const STATE_FILE: &str = "run.json";
/// The manifest of a finished run directory: written last, so its presence means complete.
pub const MANIFEST_FILE: &str = "manifest.json";
/// Where a resumed run moves the part files that fail their checks, beside `parts/`: they
/// outlive the run, for the user to look at.
pub const REJECTED_DIR: &str = "parts-rejected";
/// The ledger inside the part directory.
pub const LEDGER_FILE: &str = "ledger.jsonl";
/// Where the shards of a campaign directory live.
pub const SHARDS_DIR: &str = "shards";
/// The file a run or a merge locks in the directory it writes. It stays when they end (taking
/// it away could let two processes lock two files of one name); only the lock goes.
pub const LOCK_FILE: &str = ".tethermc.lock";
/// The file that keeps readers and a writer's switch-overs apart: readers hold it shared, a
/// run or a merge holds it exclusive only while it replaces one state of the directory by
/// another (clearing an earlier run, publishing its manifest and removing its parts).
pub const READ_LOCK_FILE: &str = ".tethermc.read.lock";
/// The report `tethermc report` writes into a run directory; a fresh run removes it.
pub const REPORT_FILE: &str = "report.html";
/// The directory of a run's traces.
pub const TRACES_DIR: &str = "traces";
/// The trace of the nominal case in `traces/`.
pub const NOMINAL_TRACE: &str = "nominal.mcap";

/// Trace file of case `case_id` inside a campaign directory.
pub fn trace_path(dir: &Path, case_id: u64) -> PathBuf {
    dir.join(TRACES_DIR).join(format!("case-{case_id:06}.mcap"))
}

/// The trace of the nominal case inside a campaign directory.
pub fn nominal_trace_path(dir: &Path) -> PathBuf {
    dir.join(TRACES_DIR).join(NOMINAL_TRACE)
}

/// A name tethermc gives its traces: `nominal.mcap`, `case-NNNNNN.mcap`, or the `.PID.tmp`
/// temporary of one ([`temp_path`]). The name suffices: a trace cut short by a kill is not a
/// valid MCAP file, and must go as well.
pub fn is_trace_name(name: &str) -> bool {
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    let Some((stem, rest)) = name.split_once(".mcap") else {
        return false;
    };
    let case = stem
        .strip_prefix("case-")
        .is_some_and(|id| id.len() >= 6 && digits(id));
    let temporary = rest
        .strip_prefix('.')
        .and_then(|r| r.strip_suffix(".tmp"))
        .is_some_and(digits);
    (stem == "nominal" || case) && (rest.is_empty() || temporary)
}

/// `I-of-N`: the directory name of shard `index` of `count`.
pub fn shard_dir_name(index: u64, count: u64) -> String {
    format!("{index}-of-{count}")
}

/// `(index, count)` of a name written by [`shard_dir_name`].
pub fn parse_shard_dir_name(name: &str) -> Option<(u64, u64)> {
    let (i, n) = name.split_once("-of-")?;
    let (index, count) = (i.parse().ok()?, n.parse().ok()?);
    (shard_dir_name(index, count) == name).then_some((index, count))
}

/// The name of part `kind` (`cases` or `series`) of cases `first..first + rows`.
pub fn part_name(kind: &str, first: u64, rows: u64) -> String {
    format!("{kind}-{first:012}-{rows:06}.parquet")
}

/// `(first, rows)` of a name written by [`part_name`].
pub fn parse_part_name(name: &str, kind: &str) -> Option<(u64, u64)> {
    let rest = name.strip_prefix(kind)?.strip_prefix('-')?;
    let rest = rest.strip_suffix(".parquet")?;
    let (first, rows) = rest.split_once('-')?;
    let part = (first.parse().ok()?, rows.parse().ok()?);
    (part_name(kind, part.0, part.1) == name).then_some(part)
}

/// `path` + `.PID.tmp`: where a file is written before it is renamed into place. The pid
/// keeps two processes that write one file (a replay beside the run that traces the same
/// case) off each other's temporary.
pub fn temp_path(path: &Path) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(format!(".{}.tmp", std::process::id()));
    PathBuf::from(name)
}

/// The temporaries ([`temp_path`]) in `dir` and its `traces/` whose process has ended: what a
/// writer killed before its rename left behind. One whose process still runs (a replay beside
/// the run) is not listed.
pub fn orphaned_temporaries(dir: &Path) -> Vec<PathBuf> {
    let orphaned = |path: &PathBuf| {
        let name = path.file_name().unwrap_or_default().to_string_lossy();
        let pid = name
            .strip_suffix(".tmp")
            .and_then(|rest| rest.rsplit_once('.'))
            .and_then(|(_, pid)| pid.parse::<libc::pid_t>().ok());
        // kill(pid, 0) fails with ESRCH only for a process that does not exist.
        pid.is_some_and(|pid| {
            pid > 0
                && unsafe { libc::kill(pid, 0) } == -1
                && std::io::Error::last_os_error().raw_os_error() == Some(libc::ESRCH)
        })
    };
    [dir.to_path_buf(), dir.join(TRACES_DIR)]
        .iter()
        .filter_map(|d| std::fs::read_dir(d).ok())
        .flat_map(|entries| entries.flatten().map(|e| e.path()))
        .filter(|p| p.is_file() && orphaned(p))
        .collect()
}

/// A file written under its temporary name and synced, not yet in place.
#[must_use = "the file is in place only once renamed"]
pub struct Written {
    temp: PathBuf,
    path: PathBuf,
}

impl Written {
    /// The temporary, complete on disk.
    pub fn temp(&self) -> &Path {
        &self.temp
    }

    /// Puts the temporary in place under its final name.
    pub fn rename(self) -> std::io::Result<()> {
        std::fs::rename(&self.temp, &self.path)
    }
}

/// Writes the temporary of `path` ([`temp_path`]) with `write`, then syncs it to disk; removes
/// it when either fails. `io` makes the caller's error of a failed sync.
pub fn write_temp<T, E>(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<T, E>,
    io: impl FnOnce(std::io::Error) -> E,
) -> Result<(Written, T), E> {
    let temp = temp_path(path);
    let synced = write(&temp).and_then(|out| {
        let sync = std::fs::File::open(&temp).and_then(|f| f.sync_all());
        sync.map(|()| out).map_err(io)
    });
    match synced {
        Ok(out) => Ok((
            Written {
                temp,
                path: path.to_path_buf(),
            },
            out,
        )),
        Err(e) => {
            let _ = std::fs::remove_file(&temp);
            Err(e)
        }
    }
}

/// Writes `path` atomically: its temporary with `write`, synced, then renamed into place, so
/// that readers see all of it or none and a link in its place is replaced, not followed. The
/// temporary is removed when a step fails; `io` makes the caller's error of a failed sync or
/// rename.
pub fn write_atomic<T, E>(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<T, E>,
    io: impl Fn(std::io::Error) -> E,
) -> Result<T, E> {
    let (written, out) = write_temp(path, write, &io)?;
    let temp = written.temp.clone();
    written.rename().map_err(|e| {
        let _ = std::fs::remove_file(&temp);
        io(e)
    })?;
    Ok(out)
}

/// [`write_atomic`] of `text`.
pub fn write_text(path: &Path, text: &str) -> std::io::Result<()> {
    write_atomic(path, |temp| std::fs::write(temp, text), |e| e)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn part_names_round_trip() {
        let name = part_name("cases", 1024, 512);
        assert_eq!(name, "cases-000000001024-000512.parquet");
        assert_eq!(parse_part_name(&name, "cases"), Some((1024, 512)));
        assert_eq!(parse_part_name(&name, "series"), None);
        assert_eq!(parse_part_name("cases-1024-512.parquet", "cases"), None);
        assert_eq!(parse_part_name(&(name + ".tmp"), "cases"), None);
    }

    #[test]
    fn trace_names_are_those_tethermc_gives() {
        for name in [
            "nominal.mcap",
            "case-000003.mcap",
            "case-1234567.mcap",
            "case-000003.mcap.4242.tmp",
            "nominal.mcap.7.tmp",
        ] {
            assert!(is_trace_name(name), "{name}");
        }
        for name in [
            "notes.txt",
            "case-3.mcap",
            "case-00000x.mcap",
            "nominal.mcap.tmp",
            "nominal.mcap.bak",
            "mine.mcap",
            "layout.json",
        ] {
            assert!(!is_trace_name(name), "{name}");
        }
    }

    #[test]
    fn orphaned_temporaries_are_those_of_ended_processes() {
        let tmp = tempfile::tempdir().unwrap();
        std::fs::create_dir(tmp.path().join(TRACES_DIR)).unwrap();
        // Above any pid_max Linux allows (4194304): no such process.
        let dead = tmp.path().join("series.parquet.99999999.tmp");
        let dead_trace = tmp
            .path()
            .join(TRACES_DIR)
            .join("case-000001.mcap.99999999.tmp");
        let alive = temp_path(&tmp.path().join(CASES_FILE));
        for path in [&dead, &dead_trace, &alive] {
            std::fs::write(path, "").unwrap();
        }
        std::fs::write(tmp.path().join("notes.tmp"), "").unwrap();
        std::fs::write(tmp.path().join("x.1a.tmp"), "").unwrap();
        let mut found = orphaned_temporaries(tmp.path());
        found.sort();
        assert_eq!(found, [dead, dead_trace]);
    }

    #[test]
    fn shard_dir_names_round_trip() {
        assert_eq!(shard_dir_name(3, 8), "3-of-8");
        assert_eq!(parse_shard_dir_name("3-of-8"), Some((3, 8)));
        assert_eq!(parse_shard_dir_name("03-of-8"), None);
    }

    #[test]
    fn an_atomic_write_leaves_no_temporary() {
        let tmp = tempfile::tempdir().unwrap();
        let path = tmp.path().join("a.txt");
        write_text(&path, "one").unwrap();
        write_text(&path, "two").unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "two");
        let failed: Result<(), std::io::Error> = write_atomic(
            &path,
            |temp| {
                std::fs::write(temp, "half")?;
                Err(std::io::Error::other("full"))
            },
            |e| e,
        );
        assert!(failed.is_err());
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "two");
        assert_eq!(std::fs::read_dir(tmp.path()).unwrap().count(), 1);
    }
}
