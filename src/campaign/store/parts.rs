//! Part files: how a running campaign reaches the disk so that a crash, a kill or a full disk
//! never loses a finished part nor leaves a truncated file that looks complete.
//!
//! Rows go to `RUN_DIR/parts/` in parts of contiguous case ids, closed after a bounded number of
//! cases or seconds. A part is written under a temporary name (`*.tmp`) and renamed when its
//! footer is synced: first `series-F-N.parquet`, then `cases-F-N.parquet` (cases F..F+N), so
//! a part is complete exactly when its `cases-` file exists. Each rename is preceded by a line
//! in the ledger ([`super::ledger`]) with the file's checksum. `parts/run.json` says which
//! campaign, tool version and shard the parts belong to. [`resume_parts`] lists the parts of an
//! interrupted run that pass their checks (removing the debris of an unfinished one and moving
//! the untrusted aside); [`super::parquet::concat`] streams them, in case order, into the final
//! tables.

use super::ledger::{append, FileDigest, Ledger, Untrusted, UntrustedPart};
use super::parquet::{parquet_metadata_value, write_parquet, FileRole};
use super::schema::{case_frame, SeriesColumns};
use crate::campaign::case::CaseRow;
use crate::campaign::error::{io_at, polars_at, TableError};
use crate::campaign::layout::{parse_part_name, part_name, write_temp, Written, LEDGER_FILE};
use crate::campaign::spec::Campaign;
use crate::physics::recorder::Sample;
use polars::prelude::*;
use std::fs::File;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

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

/// The complete parts of `parts_dir` that pass their checks ([`check_part`]) for a run of the
/// cases `range` of the campaign `campaign_hash`, in case order, and those that fail, left in place; touches nothing (a run may
/// still be writing). The parts are listed before the ledger is read: every part listed has
/// its line by then.
pub fn read_parts(
    parts_dir: &Path,
    (range, campaign_hash): (&Range<u64>, &str),
) -> Result<(Vec<Part>, Vec<UntrustedPart>), TableError> {
    let parts = list_parts(parts_dir, has_series(parts_dir))?.0;
    let ledger = read_ledger(parts_dir)?;
    let mut trusted = Vec::new();
    let mut untrusted = Vec::new();
    for part in parts {
        match check_part(&part, &ledger, range, campaign_hash) {
            None => trusted.push(part),
            Some(reason) => untrusted.push(UntrustedPart {
                path: part.cases,
                reason,
                moved_to: None,
            }),
        }
    }
    Ok((trusted, untrusted))
}

/// [`Ledger::read`] of `parts_dir`, an error naming the ledger.
fn read_ledger(parts_dir: &Path) -> Result<Ledger, TableError> {
    Ledger::read(parts_dir).map_err(io_at(&parts_dir.join(LEDGER_FILE)))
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
    let ledger = read_ledger(parts_dir)?;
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

/// Writes rows to part files as they come (in case order within a part).
pub struct PartWriter {
    dir: PathBuf,
    input_names: Vec<String>,
    chained: bool,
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
            chained: c.chained(),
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
        let mut landed = Vec::new();
        if self.series {
            let path = self.dir.join(part_name("series", first, n));
            let df = self.series_columns.take_frame().map_err(polars_at(&path))?;
            landed.push(("series", self.to_temp(&df, &path)?, path));
        }
        let path = self.dir.join(part_name("cases", first, n));
        let df =
            case_frame(&self.rows, &self.input_names, self.chained).map_err(polars_at(&path))?;
        landed.push(("cases", self.to_temp(&df, &path)?, path));
        let ledger = self.dir.join(LEDGER_FILE);
        // The ledger line before the rename: a file under a part's name always has its line,
        // so a reader never finds a live run's part unrecorded (a line whose rename never came
        // is harmless: no file answers to it, and a later line of the name wins).
        for (kind, written, path) in landed {
            let tmp = written.temp();
            let digest = FileDigest::of(tmp).map_err(io_at(tmp))?;
            append(&self.dir, kind, first, n, &digest).map_err(io_at(&ledger))?;
            written.rename().map_err(io_at(&path))?;
        }
        self.written += n;
        self.rows.clear();
        Ok(())
    }

    /// Writes `df` to the synced temporary of the part file `path`, not yet renamed.
    fn to_temp(&self, df: &DataFrame, path: &Path) -> Result<Written, TableError> {
        let write = |tmp: &Path| write_parquet(df, tmp, &self.metadata, FileRole::Part);
        Ok(write_temp(path, write, |e| io_at(path)(e))?.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
