//! The run state (`parts/run.json`: which run the parts belong to) and the manifest
//! (`manifest.json`: which run, and what it reported), typed; the only code that reads or
//! writes them. A manifest is written last: a run directory with one is complete.

use super::layout::{write_text, MANIFEST_FILE, STATE_FILE};
use super::shard::Shard;
use super::spec::Campaign;
use super::store::ledger::{FileDigest, UntrustedPart};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Which run the parts of a directory belong to: `--resume` refuses to mix runs.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct RunState {
    pub tethermc_version: String,
    pub campaign: String,
    pub campaign_hash: String,
    /// Cases in the whole campaign (the shard runs a part of them).
    pub campaign_cases: u64,
    pub shard: Shard,
}

impl RunState {
    pub fn of(c: &Campaign, shard: Shard) -> RunState {
        RunState {
            tethermc_version: env!("CARGO_PKG_VERSION").to_string(),
            campaign: c.name.clone(),
            campaign_hash: c.hash(),
            campaign_cases: c.cases,
            shard,
        }
    }

    /// Why parts written under `self` cannot be continued by a run of `now` (`None`: they can).
    pub fn mismatch(&self, now: &RunState) -> Option<Mismatch> {
        if self.tethermc_version != now.tethermc_version {
            Some(Mismatch::Version {
                then: self.tethermc_version.clone(),
                now: now.tethermc_version.clone(),
            })
        } else if self.campaign_hash != now.campaign_hash {
            Some(Mismatch::Campaign {
                then: (self.campaign.clone(), self.campaign_hash.clone()),
                now: (now.campaign.clone(), now.campaign_hash.clone()),
            })
        } else if self.shard != now.shard {
            Some(Mismatch::Shard {
                then: self.shard,
                now: now.shard,
            })
        } else {
            None
        }
    }

    /// The run state in the part directory `parts_dir`.
    pub fn read(parts_dir: &Path) -> Result<RunState, JsonError> {
        read_json(&parts_dir.join(STATE_FILE))
    }

    /// Writes the run state into the part directory `parts_dir`, atomically.
    pub fn write(&self, parts_dir: &Path) -> std::io::Result<()> {
        let json = serde_json::to_string_pretty(self).expect("the run state serialises") + "\n";
        write_text(&parts_dir.join(STATE_FILE), &json)
    }
}

/// What a finished run directory reports (also stored in its `manifest.json`).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RunReport {
    pub out_dir: PathBuf,
    /// Rows in the directory's tables (a shard: its cases).
    pub cases: u64,
    pub ok: u64,
    pub errors: u64,
    pub timeouts: u64,
    pub rejected: u64,
    /// Any flag raised or status not ok.
    pub failed: u64,
    /// Rows kept from an earlier, interrupted run of the same campaign (`--resume`).
    pub resumed: u64,
    pub threads: usize,
    pub wall_s: f64,
    /// Wall seconds in which writing held the run up: the main pass waiting for the writer,
    /// then joining the parts into the tables and the summary. The series join and the summary
    /// run beside the traced re-runs, so part of this overlaps `traces_s`.
    pub writing_s: f64,
    /// Wall seconds spent re-running the traced cases (a fixed cost: at most `failed_max + 2
    /// worst + 1` runs, whatever the number of cases), beside the series join and summary.
    pub traces_s: f64,
    /// CPU seconds of the whole process during the run, every thread counted.
    #[serde(default)]
    pub cpu_s: f64,
    /// CPU seconds the worker threads spent on the cases (sampling, simulating, building rows).
    #[serde(default)]
    pub simulation_cpu_s: f64,
    /// CPU seconds of the traced re-runs (simulation and MCAP writing).
    #[serde(default)]
    pub traces_cpu_s: f64,
    /// CPU seconds of everything else: writing parts and tables (polars' threads included),
    /// the summary, setup. `cpu_s - simulation_cpu_s - traces_cpu_s`.
    #[serde(default)]
    pub writing_cpu_s: f64,
    pub traces: Vec<PathBuf>,
    /// What `traces/` holds that tethermc did not write (names, a directory's with a trailing
    /// `/`), left in place when the run cleared the earlier traces. Not in the manifest.
    #[serde(skip)]
    pub others_in_traces: Vec<String>,
    /// Part files of the interrupted run that failed their checks on `--resume`: moved aside,
    /// their cases run again.
    #[serde(default)]
    pub untrusted_parts: Vec<UntrustedPart>,
    /// Peak resident memory of the process so far, in MiB (Linux `VmHWM`; `None` elsewhere).
    pub peak_rss_mib: Option<f64>,
}

impl RunReport {
    /// Rows whose status is not ok.
    pub fn not_ok(&self) -> u64 {
        self.errors + self.timeouts + self.rejected
    }
}

/// `manifest.json`: which run, and what it reported. Written last: a run directory with a
/// manifest is complete.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Manifest {
    #[serde(flatten)]
    pub state: RunState,
    pub scenario: String,
    pub seed: u64,
    pub rows_per_status: BTreeMap<String, u64>,
    /// The number of shards joined by `tethermc merge`, when it wrote this directory.
    pub merged_shards: Option<u64>,
    /// The size and checksum of the tables, by path in the directory: `cases.parquet` and, in
    /// a shard, its kept series parts (which a merge checks), else `summary.parquet` and
    /// `series.parquet` too (which readers check).
    #[serde(default)]
    pub files: BTreeMap<String, FileDigest>,
    #[serde(flatten)]
    pub report: RunReport,
}

impl Manifest {
    /// The manifest of `dir`.
    pub fn read(dir: &Path) -> Result<Manifest, JsonError> {
        read_json(&dir.join(MANIFEST_FILE))
    }

    /// Writes the manifest of `dir`, atomically.
    pub fn write(&self, dir: &Path) -> std::io::Result<()> {
        let json = serde_json::to_string_pretty(self).expect("the manifest serialises");
        write_text(&dir.join(MANIFEST_FILE), &(json + "\n"))
    }
}

/// Which shard of which campaign a manifest says it ran: all a reader needs to count a shard
/// as finished.
#[derive(Debug, Clone, PartialEq, Eq, serde::Deserialize)]
pub struct ShardOf {
    pub shard: Shard,
    pub campaign_hash: String,
}

impl ShardOf {
    /// What the manifest of `dir` says, if it has a readable one that says it.
    pub fn read(dir: &Path) -> Option<ShardOf> {
        read_json(&dir.join(MANIFEST_FILE)).ok()
    }
}

/// The figures of the manifest of `dir` that a report shows, each when it is there.
#[derive(Debug, Clone, Default, PartialEq, serde::Deserialize)]
pub struct ManifestFigures {
    pub tethermc_version: Option<String>,
    pub threads: Option<usize>,
    pub wall_s: Option<f64>,
}

impl ManifestFigures {
    /// The figures of the manifest of `dir`; `None` without a readable one.
    pub fn read(dir: &Path) -> Option<ManifestFigures> {
        read_json(&dir.join(MANIFEST_FILE)).ok()
    }
}

/// The manifest of `dir` names a tethermc version: tethermc wrote it.
pub fn names_a_version(dir: &Path) -> bool {
    std::fs::read_to_string(dir.join(MANIFEST_FILE))
        .unwrap_or_default()
        .contains("\"tethermc_version\"")
}

/// The traces that the manifest of `dir` lists; none without a readable manifest.
pub fn listed_traces(dir: &Path) -> Vec<PathBuf> {
    #[derive(serde::Deserialize)]
    struct Listed {
        #[serde(default)]
        traces: Vec<serde_json::Value>,
    }
    let listed: Option<Listed> = read_json(&dir.join(MANIFEST_FILE)).ok();
    let traces = listed.map(|l| l.traces).unwrap_or_default();
    traces
        .iter()
        .filter_map(|p| Some(PathBuf::from(p.as_str()?)))
        .collect()
}

/// The sizes and checksums of the tables the manifest of `dir` records ([`Manifest::files`]);
/// none without a readable manifest, or one written before tethermc recorded them.
pub fn recorded_files(dir: &Path) -> BTreeMap<String, FileDigest> {
    #[derive(serde::Deserialize)]
    struct Recorded {
        #[serde(default)]
        files: BTreeMap<String, FileDigest>,
    }
    let recorded: Option<Recorded> = read_json(&dir.join(MANIFEST_FILE)).ok();
    recorded.map(|r| r.files).unwrap_or_default()
}

/// Why the run state or a manifest cannot be read: the file, and the reading or parsing error.
///
/// The error is part of the message, not its `source`: it is one line inside another error's.
#[derive(Debug, thiserror::Error)]
pub enum JsonError {
    #[error("{}: {error}", path.display())]
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
    #[error("{}: {error}", path.display())]
    Parse {
        path: PathBuf,
        error: serde_json::Error,
    },
}

/// Why parts or a manifest written by one run cannot be taken up by another.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum Mismatch {
    #[error("it was started by tethermc {then}, this is tethermc {now}")]
    Version { then: String, now: String },
    /// `(name, resolved hash)` of the campaign then and now.
    #[error(
        "it was started from another campaign (`{}`, resolved hash {}; the file now gives `{}`, \
         hash {})", then.0, then.1, now.0, now.1
    )]
    Campaign {
        then: (String, String),
        now: (String, String),
    },
    #[error("it ran shard {then} and this run asks for shard {now}")]
    Shard { then: Shard, now: Shard },
}

fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, JsonError> {
    let text = std::fs::read_to_string(path).map_err(|error| JsonError::Io {
        path: path.to_path_buf(),
        error,
    })?;
    serde_json::from_str(&text).map_err(|error| JsonError::Parse {
        path: path.to_path_buf(),
        error,
    })
}
