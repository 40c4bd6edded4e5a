//! The ledger of a part directory: one line per part file that landed, with its size and
//! checksum, so that a part is trusted on resume (or by a reader) only when its bytes are the
//! ones the run wrote.
//!
//! `parts/ledger.jsonl` is append-only: [`append`] adds a line, synced, just before each
//! rename into place, so a file under a part's name has its line from the moment it is there.
//! A part without a line (it came from elsewhere) or whose bytes differ from its line is
//! untrusted ([`Untrusted`]). A torn last line is no line (its rename never came), and the
//! next append starts a new line.

use crate::campaign::layout::LEDGER_FILE;
use std::collections::HashMap;
use std::fs::{File, OpenOptions};
use std::io::{Read, Seek, SeekFrom, Write};
use std::ops::Range;
use std::path::{Path, PathBuf};

/// The size and BLAKE3 checksum of a file's bytes.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct FileDigest {
    pub bytes: u64,
    pub blake3: String,
}

impl FileDigest {
    /// Reads `path` through BLAKE3.
    pub fn of(path: &Path) -> std::io::Result<FileDigest> {
        let mut hasher = blake3::Hasher::new();
        let bytes = std::io::copy(&mut File::open(path)?, &mut hasher)?;
        Ok(FileDigest {
            bytes,
            blake3: hasher.finalize().to_hex().to_string(),
        })
    }

    /// Why the file at `path` is not the one `self` describes (`None`: it is). The size is
    /// compared first, from the file system, so a truncated file is not read.
    pub fn check(&self, path: &Path) -> Option<Untrusted> {
        if let Some(reason) = self.check_size(path) {
            return Some(reason);
        }
        match FileDigest::of(path) {
            Err(e) => Some(Untrusted::Unreadable {
                message: e.to_string(),
            }),
            Ok(found) if found.blake3 != self.blake3 => Some(Untrusted::Checksum {
                found: found.blake3,
                recorded: self.blake3.clone(),
            }),
            Ok(_) => None,
        }
    }

    /// Why the file at `path` has not the size `self` records (`None`: it has), from the file
    /// system alone.
    pub fn check_size(&self, path: &Path) -> Option<Untrusted> {
        let bytes = match std::fs::metadata(path) {
            Ok(m) => m.len(),
            Err(e) => {
                return Some(Untrusted::Unreadable {
                    message: e.to_string(),
                })
            }
        };
        (bytes != self.bytes).then_some(Untrusted::Size {
            bytes,
            recorded: self.bytes,
        })
    }
}

/// Why a part file is not trusted.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize, thiserror::Error)]
pub enum Untrusted {
    #[error("the ledger has no line for it (it was not written there by this run)")]
    Unrecorded,
    #[error("it holds {bytes} bytes, {recorded} were recorded")]
    Size { bytes: u64, recorded: u64 },
    #[error("its BLAKE3 checksum is {found}, {recorded} was recorded")]
    Checksum { found: String, recorded: String },
    #[error("its case ids are not {expected:?} once each, in order ({found})")]
    CaseIds { expected: Range<u64>, found: String },
    #[error("its cases {ids:?} are not all in the run's {range:?}")]
    OutOfRange { ids: Range<u64>, range: Range<u64> },
    #[error(
        "it was written by another campaign (resolved hash {found}; this run's is {expected})"
    )]
    OtherCampaign { found: String, expected: String },
    #[error("its series part {} is missing", path.display())]
    MissingSeries { path: PathBuf },
    #[error("its series part {}: {reason}", path.display())]
    Series {
        path: PathBuf,
        reason: Box<Untrusted>,
    },
    #[error("it cannot be read: {message}")]
    Unreadable { message: String },
}

/// One line of the ledger.
#[derive(serde::Serialize, serde::Deserialize)]
struct Line {
    kind: String,
    first: u64,
    rows: u64,
    #[serde(flatten)]
    digest: FileDigest,
}

/// What the ledger of a part directory records, by `(kind, first, rows)`; the last line of a
/// key wins (a part rejected and run again lands under its old name).
#[derive(Debug, Default)]
pub struct Ledger {
    lines: HashMap<(String, u64, u64), FileDigest>,
}

impl Ledger {
    /// The ledger of `parts_dir`: empty when it has none; lines that do not parse (a torn
    /// last one, bytes written over one) are left out, each on its own. A ledger that cannot
    /// be read (a directory, no permission) is an error: no part can be trusted or refused.
    pub fn read(parts_dir: &Path) -> std::io::Result<Ledger> {
        let bytes = match std::fs::read(parts_dir.join(LEDGER_FILE)) {
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Vec::new(),
            other => other?,
        };
        let lines = bytes
            .split(|&b| b == b'\n')
            .filter_map(|l| serde_json::from_slice::<Line>(l).ok())
            .map(|l| ((l.kind, l.first, l.rows), l.digest))
            .collect();
        Ok(Ledger { lines })
    }

    /// The digest recorded for part `kind` of cases `first..first + rows`.
    pub fn get(&self, kind: &str, first: u64, rows: u64) -> Option<&FileDigest> {
        self.lines.get(&(kind.to_string(), first, rows))
    }
}

/// Appends the line of part `kind` of cases `first..first + rows` to the ledger of
/// `parts_dir`, and syncs it. A torn last line is ended first, so it stays one bad line.
pub fn append(
    parts_dir: &Path,
    kind: &str,
    first: u64,
    rows: u64,
    digest: &FileDigest,
) -> std::io::Result<()> {
    let mut file = OpenOptions::new()
        .read(true)
        .append(true)
        .create(true)
        .open(parts_dir.join(LEDGER_FILE))?;
    let mut text = String::new();
    if file.seek(SeekFrom::End(0))? > 0 {
        file.seek(SeekFrom::End(-1))?;
        let mut last = [0u8];
        file.read_exact(&mut last)?;
        if last[0] != b'\n' {
            text.push('\n');
        }
    }
    let line = Line {
        kind: kind.to_string(),
        first,
        rows,
        digest: digest.clone(),
    };
    text += &serde_json::to_string(&line).expect("a ledger line serialises");
    text.push('\n');
    file.write_all(text.as_bytes())?;
    file.sync_data()
}

/// A part file that failed its checks ([`super::parts::check_part`]), and where it was moved.
/// `moved_to` is `None` when a reader left it in place.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct UntrustedPart {
    pub path: PathBuf,
    pub reason: Untrusted,
    pub moved_to: Option<PathBuf>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_last_line_of_a_part_wins_and_a_torn_line_is_none() {
        let dir = tempfile::tempdir().unwrap();
        let digest = |n: u64| FileDigest {
            bytes: n,
            blake3: format!("{n:064x}"),
        };
        append(dir.path(), "cases", 0, 10, &digest(1)).unwrap();
        append(dir.path(), "cases", 0, 10, &digest(2)).unwrap();
        // A run killed in the middle of a line.
        let path = dir.path().join(LEDGER_FILE);
        let mut text = std::fs::read_to_string(&path).unwrap();
        text += r#"{"kind":"cases","first":10,"rows":5,"byt"#;
        std::fs::write(&path, text).unwrap();
        assert_eq!(Ledger::read(dir.path()).unwrap().get("cases", 10, 5), None);
        append(dir.path(), "series", 10, 5, &digest(3)).unwrap();
        let ledger = Ledger::read(dir.path()).unwrap();
        assert_eq!(ledger.get("cases", 0, 10), Some(&digest(2)));
        assert_eq!(ledger.get("cases", 10, 5), None);
        assert_eq!(ledger.get("series", 10, 5), Some(&digest(3)));
        assert_eq!(ledger.get("series", 0, 10), None);
    }

    #[test]
    fn a_digest_tells_a_changed_file_from_the_same() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("f");
        std::fs::write(&path, b"twelve bytes").unwrap();
        let digest = FileDigest::of(&path).unwrap();
        assert_eq!(digest.bytes, 12);
        assert_eq!(digest.check(&path), None);
        std::fs::write(&path, b"twelve bytez").unwrap();
        assert!(matches!(
            digest.check(&path),
            Some(Untrusted::Checksum { .. })
        ));
        std::fs::write(&path, b"twelve").unwrap();
        assert_eq!(
            digest.check(&path),
            Some(Untrusted::Size {
                bytes: 6,
                recorded: 12
            })
        );
    }
}
