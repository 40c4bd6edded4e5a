//! Part files: how a running campaign reaches the disk so that a crash, a kill or a full disk
//! never loses a finished part nor leaves a truncated file that looks complete.
//!
//! Rows go to `RUN_DIR/parts/` in parts of contiguous case ids, closed after a bounded number of
//! cases or seconds. A part is written under a temporary name (`*.tmp`) and renamed when its
//! footer is on disk: first `series-F-N.parquet`, then `cases-F-N.parquet` (cases F..F+N), so
//! a part is complete exactly when its `cases-` file exists. Each rename is preceded by a line
//! in the ledger ([`super::ledger`]) with the file's checksum. `parts/run.json` says which
//! campaign, tool version and shard the parts belong to; [`resume_parts`] lists the parts of an
//! interrupted run that pass their checks (removing the debris of an unfinished one and moving
//! the untrusted aside), and [`concat`] streams them, in case order, into the final tables.

use super::ledger::{append, FileDigest, Ledger, Untrusted, LEDGER_FILE};
use super::shard::Shard;
use super::spec::Campaign;
use super::table::{
    case_frame, parquet_metadata_value, write_parquet, FileRole, FrameWriter, SeriesColumns,
    TableError,
};
use super::CaseRow;
use crate::physics::recorder::Sample;
use polars::prelude::*;
use std::fs::File;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The part directory inside a run directory.
pub const PARTS_DIR: &str = "parts";
/// The run state inside the part directory.
pub const STATE_FILE: &str = "run.json";
/// The manifest of a finished run directory: written last, so its presence means complete.
pub const MANIFEST_FILE: &str = "manifest.json";
/// Where a resumed run moves the part files that fail their checks, beside `parts/`: they
/// outlive the run, for the user to look at.
pub const REJECTED_DIR: &str = "parts-rejected";
/// Rows read at a time when parts are joined: bounds the memory of [`concat`].
pub const CONCAT_SLICE_ROWS: usize = 16_384;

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
    pub fn mismatch(&self, now: &RunState) -> Option<String> {
        if self.tethermc_version != now.tethermc_version {
            Some(format!(
                "it was started by tethermc {}, this is tethermc {}",
                self.tethermc_version, now.tethermc_version
            ))
        } else if self.campaign_hash != now.campaign_hash {
            Some(format!(
                "it was started from another campaign (`{}`, resolved hash {}; the file now \
                 gives `{}`, hash {})",
                self.campaign, self.campaign_hash, now.campaign, now.campaign_hash
            ))
        } else if self.shard != now.shard {
            Some(format!(
                "it ran shard {} and this run asks for shard {}",
                self.shard, now.shard
            ))
        } else {
            None
        }
    }
}

/// One complete part: cases `first..first + rows`.
#[derive(Debug, Clone, PartialEq)]
pub struct Part {
    pub first: u64,
    pub rows: u64,
    pub cases: PathBuf,
    /// `None` when the campaign keeps no series.
    pub series: Option<PathBuf>,
}

impl Part {
    pub fn ids(&self) -> Range<u64> {
        self.first..self.first + self.rows
    }
}

fn part_name(kind: &str, first: u64, rows: u64) -> String {
    format!("{kind}-{first:012}-{rows:06}.parquet")
}

/// `(first, rows)` of a name written by [`part_name`].
fn parse_part_name(name: &str, kind: &str) -> Option<(u64, u64)> {
    let rest = name.strip_prefix(kind)?.strip_prefix('-')?;
    let rest = rest.strip_suffix(".parquet")?;
    let (first, rows) = rest.split_once('-')?;
    let part = (first.parse().ok()?, rows.parse().ok()?);
    (part_name(kind, part.0, part.1) == name).then_some(part)
}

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
    /// The parts left out because they fail their checks ([`check_part`]).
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
    let text = std::fs::read_to_string(parts_dir.join(STATE_FILE)).ok()?;
    let state: RunState = serde_json::from_str(&text).ok()?;
    // The parts first, then the ledger: every part listed has its line by then.
    let parts = list_parts(&parts_dir, has_series(&parts_dir)).ok()?.0;
    let ledger = Ledger::read(&parts_dir).ok()?;
    let range = state.shard.cases(state.campaign_cases);
    let mut run = UnfinishedRun {
        state,
        cases: Vec::new(),
        series: Vec::new(),
        done: 0,
        untrusted: Vec::new(),
    };
    for part in parts {
        match check_part(&part, &ledger, &range, &run.state.campaign_hash) {
            None => {
                run.done += part.rows;
                run.cases.push(part.cases);
                run.series.extend(part.series);
            }
            Some(reason) => run.untrusted.push(UntrustedPart {
                path: part.cases,
                reason,
                moved_to: None,
            }),
        }
    }
    Some(run)
}

/// The parts of `parts_dir` have series parts: a reader, which has no campaign, tells from
/// the files (a run with series writes each series part before its case part).
fn has_series(parts_dir: &Path) -> bool {
    std::fs::read_dir(parts_dir).is_ok_and(|entries| {
        entries.flatten().any(|e| {
            let name = e.file_name();
            parse_part_name(&name.to_string_lossy(), "series").is_some()
        })
    })
}

/// How far the unfinished run of `dir` got: `(cases done, cases in the run)`, or `None` if
/// `dir` holds no unfinished run ([`unfinished_run`]).
pub fn unfinished_progress(dir: &Path) -> Option<(u64, u64)> {
    unfinished_run(dir).map(|u| (u.done, u.total()))
}

fn io_at(path: &Path) -> impl FnOnce(std::io::Error) -> TableError + '_ {
    move |source| TableError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// A part file that failed its checks ([`check_part`]), and where it was moved (`None`: it
/// was left in place, by a reader).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct UntrustedPart {
    pub path: PathBuf,
    pub reason: Untrusted,
    pub moved_to: Option<PathBuf>,
}

/// The complete parts in `parts_dir` (each case part with its series twin when `series`), in
/// case order, and the series part files found; touches nothing.
fn list_parts(parts_dir: &Path, series: bool) -> Result<(Vec<Part>, Vec<PathBuf>), TableError> {
    let mut parts = Vec::new();
    let mut series_files = Vec::new();
    let entries = std::fs::read_dir(parts_dir).map_err(io_at(parts_dir))?;
    for entry in entries {
        let path = entry.map_err(io_at(parts_dir))?.path();
        let name = path.file_name().unwrap_or_default().to_string_lossy();
        if let Some((first, rows)) = parse_part_name(&name, "cases") {
            parts.push(Part {
                first,
                rows,
                series: series.then(|| parts_dir.join(part_name("series", first, rows))),
                cases: path,
            });
        } else if parse_part_name(&name, "series").is_some() {
            series_files.push(path);
        }
    }
    parts.sort_by_key(|p| p.first);
    Ok((parts, series_files))
}

/// The complete parts in `parts_dir`, in case order. Removes what an interrupted writer left
/// behind (temporary files, a series part whose case part never landed). Fails when two parts
/// overlap: such a directory was not written by tethermc.
pub fn scan_parts(parts_dir: &Path, series: bool) -> Result<Vec<Part>, TableError> {
    let entries = std::fs::read_dir(parts_dir).map_err(io_at(parts_dir))?;
    for entry in entries {
        let path = entry.map_err(io_at(parts_dir))?.path();
        if path.to_string_lossy().ends_with(".tmp") {
            std::fs::remove_file(&path).map_err(io_at(&path))?;
        }
    }
    let (parts, series_files) = list_parts(parts_dir, series)?;
    for path in series_files {
        if !parts.iter().any(|p| p.series.as_ref() == Some(&path)) {
            std::fs::remove_file(&path).map_err(io_at(&path))?;
        }
    }
    for pair in parts.windows(2) {
        if pair[1].first < pair[0].ids().end {
            return Err(TableError::Corrupt {
                path: pair[1].cases.clone(),
                message: format!(
                    "overlaps {} (cases {:?} and {:?})",
                    pair[0].cases.display(),
                    pair[0].ids(),
                    pair[1].ids()
                ),
            });
        }
    }
    Ok(parts)
}

/// The parts of the interrupted run in `parts_dir` that pass their checks ([`check_part`]),
/// in case order, and those that fail, each moved (with its series twin) into `rejected_dir`
/// under its own name so that its cases run again. `range`: the run's cases.
pub fn resume_parts(
    parts_dir: &Path,
    series: bool,
    (range, campaign_hash): (&Range<u64>, &str),
    rejected_dir: &Path,
) -> Result<(Vec<Part>, Vec<UntrustedPart>), TableError> {
    // Checked before the overlaps: a part copied under another name is untrusted, not a
    // directory that tethermc did not write.
    let (parts, _) = list_parts(parts_dir, series)?;
    let ledger_path = parts_dir.join(super::ledger::LEDGER_FILE);
    let ledger = Ledger::read(parts_dir).map_err(io_at(&ledger_path))?;
    let mut untrusted = Vec::new();
    for part in parts {
        let Some(reason) = check_part(&part, &ledger, range, campaign_hash) else {
            continue;
        };
        let moved_to = move_aside(&part.cases, rejected_dir)?;
        if let Some(s) = part.series.as_ref().filter(|s| s.is_file()) {
            move_aside(s, rejected_dir)?;
        }
        untrusted.push(UntrustedPart {
            path: part.cases,
            reason,
            moved_to: Some(moved_to),
        });
    }
    Ok((scan_parts(parts_dir, series)?, untrusted))
}

/// Moves `path` into `dir` (made if need be) under its own name, or with `.2`, `.3`, ...
/// appended when a file of that name is there already; returns where it went.
fn move_aside(path: &Path, dir: &Path) -> Result<PathBuf, TableError> {
    std::fs::create_dir_all(dir).map_err(io_at(dir))?;
    let name = path.file_name().unwrap_or_default().to_string_lossy();
    let to = (1..)
        .map(|n| match n {
            1 => dir.join(&*name),
            n => dir.join(format!("{name}.{n}")),
        })
        .find(|p| !p.exists())
        .expect("some name is free");
    std::fs::rename(path, &to).map_err(io_at(path))?;
    Ok(to)
}

/// Why `part` is not to be trusted (`None`: it is): its files must be those the ledger
/// records, written by the run's campaign (`campaign_hash`, in their Parquet metadata), its
/// cases within the run's `range`, and its case ids exactly those its name promises, in order.
pub fn check_part(
    part: &Part,
    ledger: &Ledger,
    range: &Range<u64>,
    campaign_hash: &str,
) -> Option<Untrusted> {
    let recorded = |kind, path: &Path| match ledger.get(kind, part.first, part.rows) {
        None => Some(Untrusted::Unrecorded),
        Some(digest) => digest.check(path),
    };
    if let Some(reason) = recorded("cases", &part.cases) {
        return Some(reason);
    }
    if let Some(reason) = other_campaign(&part.cases, campaign_hash) {
        return Some(reason);
    }
    let ids = part.ids();
    if ids.start < range.start || ids.end > range.end {
        return Some(Untrusted::OutOfRange {
            ids,
            range: range.clone(),
        });
    }
    if let Some(reason) = case_ids_problem(&part.cases, ids) {
        return Some(reason);
    }
    let series = part.series.as_ref()?;
    if !series.is_file() {
        return Some(Untrusted::MissingSeries {
            path: series.clone(),
        });
    }
    let reason = recorded("series", series).or_else(|| other_campaign(series, campaign_hash))?;
    Some(Untrusted::Series {
        path: series.clone(),
        reason: Box::new(reason),
    })
}

/// Why the Parquet file `path` is not of the campaign `campaign_hash` (`None`: its metadata
/// says it is). A part with its ledger line copied from another run passes the checksum, not
/// this.
fn other_campaign(path: &Path, campaign_hash: &str) -> Option<Untrusted> {
    let found = parquet_metadata_value(path, "campaign_hash").unwrap_or_default();
    (found != campaign_hash).then(|| Untrusted::OtherCampaign {
        found,
        expected: campaign_hash.to_string(),
    })
}

/// Why the `case_id` column of the Parquet file `path` is not `expected`, in order (`None`:
/// it is). Reads that column only.
fn case_ids_problem(path: &Path, expected: Range<u64>) -> Option<Untrusted> {
    let read = || -> PolarsResult<Vec<Option<u64>>> {
        let file = File::open(path).map_err(|e| polars_err!(ComputeError: "{e}"))?;
        let df = ParquetReader::new(file)
            .with_columns(Some(vec!["case_id".into()]))
            .finish()?;
        let ids = df.column("case_id")?.cast(&DataType::UInt64)?;
        Ok(ids.u64()?.iter().collect())
    };
    let ids = match read() {
        Ok(ids) => ids,
        Err(e) => {
            return Some(Untrusted::Unreadable {
                message: e.to_string(),
            })
        }
    };
    let wrong = ids
        .iter()
        .zip(expected.clone())
        .position(|(id, want)| *id != Some(want));
    if ids.len() as u64 == expected.end - expected.start && wrong.is_none() {
        return None;
    }
    let found = match wrong {
        Some(i) => format!("row {i} holds case {:?}", ids[i]),
        None => format!("{} rows", ids.len()),
    };
    Some(Untrusted::CaseIds { expected, found })
}

/// Links the series part files into `dir` (emptied first) under their own names, and
/// returns the new paths in the order given. Links, not moves: until the run's manifest is
/// written the parts stay complete, so a run stopped here resumes as before.
pub fn keep_series_parts(parts: &[PathBuf], dir: &Path) -> Result<Vec<PathBuf>, TableError> {
    if dir.exists() {
        std::fs::remove_dir_all(dir).map_err(io_at(dir))?;
    }
    std::fs::create_dir_all(dir).map_err(io_at(dir))?;
    parts
        .iter()
        .map(|part| {
            let kept = dir.join(part.file_name().unwrap_or_default());
            // A file system without hard links gets a copy.
            std::fs::hard_link(part, &kept)
                .or_else(|_| std::fs::copy(part, &kept).map(|_| ()))
                .map_err(io_at(&kept))?;
            Ok(kept)
        })
        .collect()
}

/// The series part files that [`keep_series_parts`] left in `dir`, in case order.
pub fn kept_series_parts(dir: &Path) -> Result<Vec<PathBuf>, TableError> {
    let mut found = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(io_at(dir))? {
        let path = entry.map_err(io_at(dir))?.path();
        let name = path.file_name().unwrap_or_default().to_string_lossy();
        if let Some((first, _)) = parse_part_name(&name, "series") {
            found.push((first, path));
        }
    }
    found.sort();
    Ok(found.into_iter().map(|(_, path)| path).collect())
}

/// The ids of `range` that no part holds, as contiguous ranges.
pub fn missing(range: Range<u64>, parts: &[Part]) -> Vec<Range<u64>> {
    let mut gaps = Vec::new();
    let mut next = range.start;
    for p in parts {
        let ids = p.ids();
        if ids.start > next {
            gaps.push(next..ids.start.min(range.end));
        }
        next = next.max(ids.end);
    }
    if next < range.end {
        gaps.push(next..range.end);
    }
    gaps.retain(|g| !g.is_empty());
    gaps
}

/// Rows in the footer of a Parquet file.
pub fn parquet_rows(path: &Path) -> Result<u64, TableError> {
    let file = File::open(path).map_err(io_at(path))?;
    let rows = ParquetReader::new(file)
        .num_rows()
        .map_err(|source| TableError::Polars {
            path: path.to_path_buf(),
            source,
        })?;
    Ok(rows as u64)
}

/// Writes rows to part files as they come (in case order within a part).
pub struct PartWriter {
    dir: PathBuf,
    input_names: Vec<String>,
    metadata: Vec<(String, String)>,
    series: bool,
    max_cases: usize,
    max_age: Duration,
    rows: Vec<CaseRow>,
    series_columns: SeriesColumns,
    opened: Instant,
    /// Rows written in complete parts.
    pub written: u64,
}

impl PartWriter {
    /// Parts go to `dir`; each closes after `max_cases` cases or `max_age`, whichever first.
    pub fn new(
        dir: &Path,
        c: &Campaign,
        metadata: &[(String, String)],
        max_cases: usize,
        max_age: Duration,
    ) -> PartWriter {
        PartWriter {
            dir: dir.to_path_buf(),
            input_names: c.input_names(),
            metadata: metadata.to_vec(),
            series: c.traces.series_interval_s > 0.0,
            max_cases: max_cases.max(1),
            max_age,
            rows: Vec::new(),
            series_columns: SeriesColumns::default(),
            opened: Instant::now(),
            written: 0,
        }
    }

    /// Adds a finished case; a case that does not follow the last one starts a new part.
    pub fn push(&mut self, row: CaseRow, history: &[Sample]) -> Result<(), TableError> {
        if self
            .rows
            .last()
            .is_some_and(|last| last.case_id + 1 != row.case_id)
        {
            self.flush()?;
        }
        if self.rows.is_empty() {
            self.opened = Instant::now();
        }
        self.series_columns.push(row.case_id, history);
        self.rows.push(row);
        if self.rows.len() >= self.max_cases || self.opened.elapsed() >= self.max_age {
            self.flush()?;
        }
        Ok(())
    }

    /// Writes the open part, if any: temporary files, then the renames that complete it.
    pub fn flush(&mut self) -> Result<(), TableError> {
        let Some(first) = self.rows.first().map(|r| r.case_id) else {
            return Ok(());
        };
        let n = self.rows.len() as u64;
        let polars_at = |path: &Path| {
            let path = path.to_path_buf();
            move |source| TableError::Polars { path, source }
        };
        let mut landed = Vec::new();
        if self.series {
            let path = self.dir.join(part_name("series", first, n));
            let df = self.series_columns.take_frame().map_err(polars_at(&path))?;
            landed.push(("series", df_to_temp(&df, &path, &self.metadata)?, path));
        }
        let path = self.dir.join(part_name("cases", first, n));
        let df = case_frame(&self.rows, &self.input_names).map_err(polars_at(&path))?;
        landed.push(("cases", df_to_temp(&df, &path, &self.metadata)?, path));
        let ledger = self.dir.join(LEDGER_FILE);
        // The ledger line before the rename: a file under a part's name always has its line,
        // so a reader never finds a live run's part unrecorded (a line whose rename never came
        // is harmless: no file answers to it, and a later line of the name wins).
        for (kind, tmp, path) in landed {
            let digest = FileDigest::of(&tmp).map_err(io_at(&tmp))?;
            append(&self.dir, kind, first, n, &digest).map_err(io_at(&ledger))?;
            std::fs::rename(&tmp, &path).map_err(io_at(&path))?;
        }
        self.written += n;
        self.rows.clear();
        Ok(())
    }
}

/// Writes `df` to its temporary ([`temp_path`]), removing it again when the write fails;
/// returns the temporary.
fn df_to_temp(
    df: &DataFrame,
    path: &Path,
    metadata: &[(String, String)],
) -> Result<PathBuf, TableError> {
    let tmp = temp_path(path);
    write_parquet(df, &tmp, metadata, FileRole::Part).inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })?;
    Ok(tmp)
}

/// `path` + `.PID.tmp`: where a file is written before it is renamed into place. The pid
/// keeps two processes that write one file (a replay beside the run that traces the same
/// case) off each other's temporary.
pub fn temp_path(path: &Path) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(format!(".{}.tmp", std::process::id()));
    PathBuf::from(name)
}

/// Streams the Parquet files `inputs`, in order, into one file at `output` with `schema`
/// (written to a temporary and renamed when complete); returns the rows written. The output
/// has row groups of exactly [`CONCAT_SLICE_ROWS`] rows (the last one fewer), whatever the
/// inputs, so the same rows give the same file, and the same summary statistics to the last
/// bit, however the parts or shards fell; memory holds at most two such groups.
pub fn concat(
    inputs: &[PathBuf],
    output: &Path,
    schema: &Schema,
    metadata: &[(String, String)],
) -> Result<u64, TableError> {
    let tmp = temp_path(output);
    let write = || -> Result<u64, TableError> {
        let mut writer = FrameWriter::create(&tmp, schema, metadata, FileRole::Table)?;
        let polars_at = |path: &Path| {
            let path = path.to_path_buf();
            move |source| TableError::Polars { path, source }
        };
        let mut pending: Option<DataFrame> = None;
        for input in inputs {
            let total = parquet_rows(input)? as usize;
            let mut offset = 0;
            while offset < total {
                let file = File::open(input).map_err(io_at(input))?;
                let df = ParquetReader::new(file)
                    .with_slice(Some((offset, CONCAT_SLICE_ROWS)))
                    .finish()
                    .map_err(polars_at(input))?;
                offset += df.height().max(1);
                let mut all = match pending.take() {
                    Some(mut p) => {
                        p.vstack_mut(&df).map_err(polars_at(input))?;
                        p
                    }
                    None => df,
                };
                while all.height() >= CONCAT_SLICE_ROWS {
                    let rest = all.slice(CONCAT_SLICE_ROWS as i64, usize::MAX);
                    write_group(all.slice(0, CONCAT_SLICE_ROWS), &mut writer)?;
                    all = rest;
                }
                pending = Some(all);
            }
        }
        if let Some(rest) = pending {
            write_group(rest, &mut writer)?;
        }
        writer.finish()
    };
    let rows = write().inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })?;
    std::fs::rename(&tmp, output).map_err(io_at(output))?;
    Ok(rows)
}

/// Writes `df` as one row group.
fn write_group(mut df: DataFrame, writer: &mut FrameWriter) -> Result<(), TableError> {
    df.rechunk_mut();
    writer.write(&df)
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
    fn missing_ranges_are_the_gaps_between_parts() {
        let part = |first, rows| Part {
            first,
            rows,
            cases: PathBuf::new(),
            series: None,
        };
        assert_eq!(missing(0..10, &[]), vec![0..10]);
        assert_eq!(missing(0..10, &[part(0, 10)]), Vec::<Range<u64>>::new());
        assert_eq!(
            missing(5..20, &[part(5, 3), part(10, 2), part(15, 5)]),
            vec![8..10, 12..15]
        );
        assert_eq!(missing(0..4, &[part(2, 2)]), vec![0..2]);
    }
}
