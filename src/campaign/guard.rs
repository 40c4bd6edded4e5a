//! The check before tethermc writes a file the user names (`query --out`, `sim --trace` and
//! `--csv`, `replay --trace`): it must not replace a file of a campaign directory, and it
//! replaces an existing file only when that is tethermc's own output of the same kind (or
//! when forced).
//!
//! Files are compared by identity (device and inode, links followed), not by how their paths
//! are spelled: a symbolic link to `DIR/cases.parquet`, or `DIR/./cases.parquet`, is that table.

use super::inspect::is_run_dir;
use super::layout::{
    CAMPAIGN_FILE, CASES_FILE, LOCK_FILE, MANIFEST_FILE, PARTS_DIR, READ_LOCK_FILE, REJECTED_DIR,
    REPORT_FILE, SENSITIVITY_FILE, SERIES_FILE, SHARDS_DIR, SHARD_SERIES_DIR, SUMMARY_FILE,
};
use super::store::parquet::parquet_metadata_value;
use crate::error_kind::ErrorKind;
use crate::trace::{CSV_HEADER, RUN_METADATA};
use std::io::Read;
use std::os::unix::fs::MetadataExt;
use std::path::{Component, Path, PathBuf};

/// The entries of a campaign directory that its runs, merges and replays write: nothing else
/// may write there.
const CAMPAIGN_ENTRIES: [&str; 14] = [
    CASES_FILE,
    SUMMARY_FILE,
    SERIES_FILE,
    SENSITIVITY_FILE,
    CAMPAIGN_FILE,
    MANIFEST_FILE,
    REPORT_FILE,
    LOCK_FILE,
    READ_LOCK_FILE,
    "traces",
    PARTS_DIR,
    REJECTED_DIR,
    SHARDS_DIR,
    SHARD_SERIES_DIR,
];

/// How much of an existing file is read to tell whether tethermc wrote it: an MCAP trace's
/// run metadata comes right after its header.
const PROBE_BYTES: u64 = 1 << 20;

/// What is about to be written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputKind {
    /// A Parquet file of `query --out` (its metadata holds `tethermc_version` and `query`).
    QueryResult,
    /// An MCAP trace (its `run` metadata record holds `tethermc_version`).
    Trace,
    /// A CSV history of `sim --csv` (its first line is [`CSV_HEADER`]).
    CsvHistory,
}

impl OutputKind {
    /// What a file of this kind is, for messages.
    pub fn name(self) -> &'static str {
        match self {
            OutputKind::QueryResult => "a query result of tethermc (Parquet)",
            OutputKind::Trace => "a trace of tethermc (MCAP)",
            OutputKind::CsvHistory => "a history of tethermc (CSV)",
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// Never allowed, forced or not: the campaign would lose or mix up its results.
    #[error(
        "{} is {} of the campaign directory {}, which only its runs write",
        path.display(), entry.display(), campaign.display()
    )]
    InCampaign {
        path: PathBuf,
        campaign: PathBuf,
        /// The path inside the campaign directory (`cases.parquet`, `traces/case-000003.mcap`).
        entry: PathBuf,
    },
    /// Allowed when forced.
    #[error("{} exists and is not {}", path.display(), kind.name())]
    NotOurs { path: PathBuf, kind: OutputKind },
    #[error("cannot check {}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
}

impl OutputError {
    /// Bad input: the path refused is the user's to change; failed when it cannot be checked.
    pub fn kind(&self) -> ErrorKind {
        match self {
            OutputError::InCampaign { .. } | OutputError::NotOurs { .. } => ErrorKind::BadInput,
            OutputError::Io { .. } => ErrorKind::Failed,
        }
    }
}

/// A file a command is about to write where the user said.
#[derive(Debug, Clone, Copy)]
pub struct Output<'a> {
    pub path: &'a Path,
    pub kind: OutputKind,
    /// Replace an existing file that is not tethermc's output of this kind.
    pub force: bool,
    /// A file the command owns and may replace wherever it lies (a replay's trace of its case
    /// in its campaign's `traces/`).
    pub owned: Option<&'a Path>,
    /// A campaign directory the command reads, guarded even when it shows no sign of a run.
    pub source: Option<&'a Path>,
}

impl Output<'_> {
    /// The file to write, links followed (write it there, through a temporary renamed into
    /// place: a link then keeps pointing to the new file), or why it may not be written.
    pub fn check(&self) -> Result<PathBuf, OutputError> {
        let io = |source| OutputError::Io {
            path: self.path.to_path_buf(),
            source,
        };
        let target = resolve(self.path).map_err(io)?;
        if let Some(owned) = self.owned {
            if same_file(&target, &resolve(owned).map_err(io)?) {
                return Ok(target);
            }
        }
        if let Some((campaign, entry)) = self.campaign_entry(&target) {
            return Err(OutputError::InCampaign {
                path: self.path.to_path_buf(),
                campaign,
                entry,
            });
        }
        if !self.force && target.exists() && !looks_like(self.kind, &target) {
            return Err(OutputError::NotOurs {
                path: self.path.to_path_buf(),
                kind: self.kind,
            });
        }
        Ok(target)
    }

    /// The campaign directory (nearest first) whose own entry `target` is, and that entry.
    fn campaign_entry(&self, target: &Path) -> Option<(PathBuf, PathBuf)> {
        let source = self.source.and_then(identity);
        target.ancestors().skip(1).find_map(|dir| {
            let entry = target.strip_prefix(dir).ok()?;
            let first = entry.components().next()?.as_os_str();
            let campaign = CAMPAIGN_ENTRIES.iter().any(|name| first == *name)
                && (is_run_dir(dir) || (source.is_some() && identity(dir) == source));
            campaign.then(|| (dir.to_path_buf(), entry.to_path_buf()))
        })
    }
}

/// `path` made absolute with every link followed: the file it names when that exists (a
/// dangling link: the file the link would create), else its nearest existing ancestor,
/// canonicalised, with the rest of the path (the path as it is when none is).
fn resolve(path: &Path) -> std::io::Result<PathBuf> {
    let mut path = std::path::absolute(path)?;
    // A chain of links (at most as many as the system follows).
    for _ in 0..40 {
        match std::fs::read_link(&path) {
            Ok(to) => path = path.parent().unwrap_or(Path::new("/")).join(to),
            Err(_) => break,
        }
    }
    let mut rest = Vec::new();
    let mut base = path.as_path();
    loop {
        // Missing, or under a file (which the write will report): one level up.
        if let Ok(mut real) = base.canonicalize() {
            real.extend(rest.iter().rev());
            return Ok(real);
        }
        match (base.parent(), base.components().next_back()) {
            (Some(parent), Some(Component::Normal(name))) => {
                rest.push(name.to_owned());
                base = parent;
            }
            _ => return Ok(path),
        }
    }
}

/// (device, inode) of the file at `path`, links followed.
fn identity(path: &Path) -> Option<(u64, u64)> {
    std::fs::metadata(path).ok().map(|m| (m.dev(), m.ino()))
}

/// Two resolved paths name one file: the same inode, or one name in the same directory.
fn same_file(a: &Path, b: &Path) -> bool {
    let same_inode = identity(a).is_some() && identity(a) == identity(b);
    let same_place = a.file_name() == b.file_name()
        && match (a.parent(), b.parent()) {
            (Some(x), Some(y)) => identity(x).is_some() && identity(x) == identity(y),
            _ => false,
        };
    same_inode || same_place
}

/// The existing file at `path` is one tethermc wrote as `kind`.
fn looks_like(kind: OutputKind, path: &Path) -> bool {
    match kind {
        OutputKind::QueryResult => query_result(path),
        OutputKind::Trace => head(path).is_some_and(|h| tethermc_trace(&h)),
        OutputKind::CsvHistory => head(path).is_some_and(|h| {
            h.split(|&b| b == b'\n')
                .next()
                .is_some_and(|line| line == CSV_HEADER.as_bytes())
        }),
    }
}

/// The first [`PROBE_BYTES`] of the file at `path`.
fn head(path: &Path) -> Option<Vec<u8>> {
    let mut head = Vec::new();
    let file = std::fs::File::open(path).ok()?;
    file.take(PROBE_BYTES).read_to_end(&mut head).ok()?;
    Some(head)
}

/// A Parquet file whose key-value metadata holds `tethermc_version` and `query`.
fn query_result(path: &Path) -> bool {
    let has = |key: &str| parquet_metadata_value(path, key).is_some();
    has("tethermc_version") && has("query")
}

/// An MCAP file that starts with tethermc's run metadata record (written before anything
/// else, so a trace cut short has it too).
fn tethermc_trace(head: &[u8]) -> bool {
    use mcap::records::Record;
    let options = mcap::read::Options::IgnoreEndMagic.into();
    let Ok(records) = mcap::read::LinearReader::new_with_options(head, options) else {
        return false;
    };
    records
        .take(4)
        .map_while(Result::ok)
        .any(|record| match record {
            Record::Metadata(m) => {
                m.name == RUN_METADATA && m.metadata.contains_key("tethermc_version")
            }
            _ => false,
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::fs::symlink;

    #[test]
    fn a_path_resolves_through_links_to_the_file_it_would_write() {
        let tmp = tempfile::tempdir().unwrap();
        let real = tmp.path().canonicalize().unwrap();
        let dir = real.join("d");
        std::fs::create_dir(&dir).unwrap();
        // A dangling link writes the file it names; a missing directory comes with the rest.
        symlink(dir.join("new.parquet"), real.join("link")).unwrap();
        assert_eq!(
            resolve(&real.join("link")).unwrap(),
            dir.join("new.parquet")
        );
        let missing = real.join("d/../d/a/b.csv");
        assert_eq!(resolve(&missing).unwrap(), dir.join("a/b.csv"));
        assert!(same_file(
            &dir.join("x"),
            &resolve(&real.join("d/./x")).unwrap()
        ));
        assert!(!same_file(&dir.join("x"), &dir.join("y")));
    }

    #[test]
    fn a_dangling_link_into_a_campaign_is_refused() {
        let tmp = tempfile::tempdir().unwrap();
        let campaign = tmp.path().join("c");
        std::fs::create_dir_all(campaign.join("traces")).unwrap();
        std::fs::write(
            campaign.join(MANIFEST_FILE),
            r#"{"tethermc_version": "0.5.0"}"#,
        )
        .unwrap();
        let link = tmp.path().join("t.mcap");
        symlink(campaign.join("traces/new.mcap"), &link).unwrap();
        let output = Output {
            path: &link,
            kind: OutputKind::Trace,
            force: true,
            owned: None,
            source: None,
        };
        let Err(OutputError::InCampaign { entry, .. }) = output.check() else {
            panic!("not refused")
        };
        assert_eq!(entry, Path::new("traces/new.mcap"));
        // Beside the campaign's entries, a file of the user's may be written.
        let beside = campaign.join("picked.mcap");
        assert!(Output {
            path: &beside,
            ..output
        }
        .check()
        .is_ok());
    }
}
