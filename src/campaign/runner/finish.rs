//! The end of a run or a merge: the parts (or shards) joined into the tables, the summary, the
//! traces and the manifest, which is written last.

use super::clear::{mkdir, remove_if_there, remove_orphaned_temporaries};
use super::traces::{chosen_traces, write_traces};
use crate::campaign::case::Status;
use crate::campaign::error::{polars_at, RunError, TableError};
use crate::campaign::layout::RELIABILITY_FILE;
use crate::campaign::layout::{
    CASES_FILE, MANIFEST_FILE, REPORT_FILE, SENSITIVITY_FILE, SERIES_FILE, SHARD_SERIES_DIR,
    SUMMARY_FILE, TRACES_DIR,
};
use crate::campaign::lock::take_switch_over;
use crate::campaign::manifest::{Manifest, RunReport, RunState};
use crate::campaign::query::failed_expr;
use crate::campaign::reliability::ReliabilityReport;
use crate::campaign::shard::Shard;
use crate::campaign::spec::Campaign;
use crate::campaign::store::ledger::{FileDigest, UntrustedPart};
use crate::campaign::store::parquet::{concat, scan};
use crate::campaign::store::parts::keep_series_parts;
use crate::campaign::store::schema::{case_schema, series_schema};
use crate::campaign::store::sensitivity::write_sensitivity;
use crate::campaign::store::summary::write_summary;
use crate::campaign::usage::{peak_rss_mib, Start};
use crate::uq::subset::SubsetResult;
use polars::prelude::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Joins the parts (or shards) of a run into the final tables of `dir`, then the summary,
/// the traces and the manifest, which is written last.
pub(crate) struct Finish<'a> {
    pub c: &'a Campaign,
    pub dir: &'a Path,
    pub shard: Shard,
    pub metadata: &'a [(String, String)],
    pub pool: &'a rayon::ThreadPool,
    pub started: Start,
    /// CPU seconds the pool spent on the cases before the tables are joined.
    pub simulation_cpu_s: f64,
    pub waited_s: f64,
    pub resumed: u64,
    /// The parts that failed their checks and were set aside ([`RunReport::untrusted_parts`]).
    pub untrusted: &'a [UntrustedPart],
    pub merged_shards: Option<u64>,
    /// A shard run: its series parts are kept for the merge, unjoined, and it writes no
    /// summary (the tables of an unmerged directory compute theirs from all the shards).
    pub shard_run: bool,
    /// The part directory the tables were joined from, removed once the manifest is written.
    pub parts_dir: Option<&'a Path>,
    /// A subset simulation's result, written into `reliability.json`.
    pub subset: Option<&'a SubsetResult>,
}

impl Finish<'_> {
    pub fn write(
        &self,
        case_files: &[PathBuf],
        series_files: &[PathBuf],
    ) -> Result<RunReport, RunError> {
        let (c, dir) = (self.c, self.dir);
        remove_orphaned_temporaries(dir)?;
        let joining = Instant::now();
        let cases_path = dir.join(CASES_FILE);
        let schema = case_schema(&c.input_names(), c.chained()).map_err(polars_at(&cases_path))?;
        concat(case_files, &cases_path, &schema, self.metadata)?;
        let mut files = BTreeMap::from([(CASES_FILE.to_string(), digest(&cases_path)?)]);
        let chosen = chosen_traces(c, &cases_path)?;
        let cases_s = joining.elapsed().as_secs_f64();
        // The traced re-runs need only the case table: they run on the pool while this
        // thread joins the series (the larger table) and computes the summary.
        let (joined, traced) = std::thread::scope(|scope| {
            let traced = scope.spawn(|| {
                let started = Instant::now();
                mkdir(&dir.join(TRACES_DIR))?;
                let (traces, cpu_s) = write_traces(c, &chosen, dir, self.pool)?;
                Ok::<_, RunError>((traces, started.elapsed().as_secs_f64(), cpu_s))
            });
            let joined = self.join_series_and_summary(&cases_path, series_files, &mut files);
            (
                joined,
                traced.join().expect("the trace thread does not panic"),
            )
        });
        let (counts, series_s) = joined?;
        let (traces, traces_s, traces_cpu_s) = traced?;
        let writing_s = self.waited_s + cases_s + series_s;
        let cpu_s = self.started.cpu_s();

        let report = RunReport {
            out_dir: dir.to_path_buf(),
            cases: counts.rows,
            ok: counts.status[0],
            errors: counts.status[1],
            timeouts: counts.status[2],
            rejected: counts.status[3],
            failed: counts.failed,
            resumed: self.resumed,
            threads: self.pool.current_num_threads(),
            wall_s: self.started.wall_s(),
            writing_s,
            traces_s,
            cpu_s,
            simulation_cpu_s: self.simulation_cpu_s,
            traces_cpu_s,
            writing_cpu_s: cpu_s - self.simulation_cpu_s - traces_cpu_s,
            traces,
            others_in_traces: Vec::new(),
            untrusted_parts: self.untrusted.to_vec(),
            peak_rss_mib: peak_rss_mib(),
        };
        let manifest = Manifest {
            state: RunState::of(c, self.shard),
            scenario: c.scenario.name().to_string(),
            seed: c.seed,
            rows_per_status: Status::ALL
                .iter()
                .zip(counts.status)
                .map(|(s, n)| (s.name().to_string(), n))
                .collect(),
            merged_shards: self.merged_shards,
            files,
            report: report.clone(),
        };
        self.publish(&manifest)?;
        Ok(report)
    }

    /// Joins the series parts into `series.parquet` (a shard keeps them, recording each in
    /// `files`) and writes the summary of `cases_path` and a `[sensitivity]` campaign's
    /// indices (a shard writes neither), recording them in `files`; returns the
    /// counts of the case table and the seconds it took.
    fn join_series_and_summary(
        &self,
        cases_path: &Path,
        series_files: &[PathBuf],
        files: &mut BTreeMap<String, FileDigest>,
    ) -> Result<(Counts, f64), RunError> {
        let (c, dir) = (self.c, self.dir);
        let started = Instant::now();
        let series = c.traces.series_interval_s > 0.0;
        if series && self.shard_run {
            for kept in keep_series_parts(series_files, &dir.join(SHARD_SERIES_DIR))? {
                let name = kept.strip_prefix(dir).unwrap_or(&kept);
                files.insert(name.to_string_lossy().into_owned(), digest(&kept)?);
            }
        } else if series {
            let path = dir.join(SERIES_FILE);
            let schema = series_schema().map_err(polars_at(&path))?;
            concat(series_files, &path, &schema, self.metadata)?;
        }
        if let (Some(result), Some(spec)) = (self.subset, &c.reliability) {
            let path = dir.join(RELIABILITY_FILE);
            ReliabilityReport::of(c, spec, result)
                .write(dir)
                .map_err(|source| RunError::Io {
                    path: path.clone(),
                    source,
                })?;
            files.insert(RELIABILITY_FILE.to_string(), digest(&path)?);
        }
        if !self.shard_run {
            write_summary(cases_path, &dir.join(SUMMARY_FILE), self.metadata)?;
            for name in [SUMMARY_FILE, SERIES_FILE].iter().take(1 + series as usize) {
                files.insert(name.to_string(), digest(&dir.join(name))?);
            }
            if c.sensitivity.is_some() {
                let path = dir.join(SENSITIVITY_FILE);
                write_sensitivity(c, cases_path, &path, self.metadata)?;
                files.insert(SENSITIVITY_FILE.to_string(), digest(&path)?);
            }
        }
        Ok((Counts::of(cases_path)?, started.elapsed().as_secs_f64()))
    }

    /// Writes the manifest, which completes the directory, then removes the parts.
    fn publish(&self, manifest: &Manifest) -> Result<(), RunError> {
        let dir = self.dir;
        // Readers see the unfinished run or the finished one: none reads the parts while they
        // go, and a report made while the run went on (it shows part of it) is gone.
        let _switch = take_switch_over(dir)?;
        remove_if_there(&dir.join(REPORT_FILE))?;
        manifest.write(dir).map_err(|source| RunError::Io {
            path: dir.join(MANIFEST_FILE),
            source,
        })?;
        if let Some(parts) = self.parts_dir {
            std::fs::remove_dir_all(parts).map_err(|source| RunError::Io {
                path: parts.to_path_buf(),
                source,
            })?;
        }
        Ok(())
    }
}

/// [`FileDigest::of`] `path`, an I/O error naming it.
pub(crate) fn digest(path: &Path) -> Result<FileDigest, RunError> {
    FileDigest::of(path).map_err(|source| RunError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Rows per status and failed rows of a `cases` table.
struct Counts {
    rows: u64,
    /// In the order of [`Status::ALL`].
    status: [u64; 4],
    failed: u64,
}

impl Counts {
    fn of(cases: &Path) -> Result<Counts, TableError> {
        let (lf, _) = scan(cases, false)?;
        let polars_at = |source| polars_at(cases)(source);
        let mut exprs = vec![len().alias("rows"), failed_expr().sum().alias("failed")];
        for s in Status::ALL {
            exprs.push(col("status").eq(lit(s.name())).sum().alias(s.name()));
        }
        let df = lf.select(exprs).collect().map_err(polars_at)?;
        let get = |name: &str| -> Result<u64, TableError> {
            let c = df
                .column(name)
                .and_then(|c| c.cast(&DataType::UInt64))
                .map_err(polars_at)?;
            Ok(c.u64().map_err(polars_at)?.get(0).unwrap_or(0))
        };
        let mut status = [0; 4];
        for (n, s) in status.iter_mut().zip(Status::ALL) {
            *n = get(s.name())?;
        }
        Ok(Counts {
            rows: get("rows")?,
            status,
            failed: get("failed")?,
        })
    }
}
