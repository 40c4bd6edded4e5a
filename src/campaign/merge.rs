//! `tethermc merge`: joins the shards of a campaign directory (`DIR/shards/I-of-N/`, see
//! [`super::shard`]) into the tables, summary, traces and manifest that one unsharded run of
//! the campaign writes, after checking that every shard is complete and that together they
//! hold every case exactly once.

use super::error::{polars_at, RunError, ShardsError, TableError};
use super::inspect::unfinished_progress;
use super::layout::{
    CAMPAIGN_FILE, CASES_FILE, MANIFEST_FILE, REPORT_FILE, SHARDS_DIR, SHARD_SERIES_DIR,
};
use super::lock::{lock, lock_shards};
use super::manifest::{Manifest, RunReport, RunState};
use super::runner::{clear_outputs, provenance, Finish};
use super::shard::{shards_in, Shard};
use super::spec::Campaign;
use super::store::parquet::{parquet_rows, scan};
use super::store::parts::kept_series_parts;
use super::usage::Start;
use polars::prelude::*;
use std::path::{Path, PathBuf};

/// The finished manifests of the shards of `dir`, in shard order, after checking that they
/// are the N shards of one split of the campaign `c`, all complete.
pub fn complete_shards(dir: &Path, c: &Campaign) -> Result<Vec<(Shard, Manifest)>, RunError> {
    let fail = |error| shards_error(dir, error);
    let shards = shards_in(dir);
    let Some(count) = shards.first().map(|s| s.count) else {
        // Not sharded: a whole run, finished or not, has nothing to merge.
        return Err(fail(if dir.join(MANIFEST_FILE).is_file() {
            ShardsError::WholeRunFinished
        } else if let Some((done, total)) = unfinished_progress(dir) {
            ShardsError::WholeRunUnfinished { done, total }
        } else {
            ShardsError::NoShards
        }));
    };
    if let Some(other) = shards.iter().find(|s| s.count != count) {
        return Err(fail(ShardsError::TwoSplits {
            a: shards[0],
            b: *other,
        }));
    }
    let mut manifests = Vec::new();
    let mut unfinished = Vec::new();
    for index in 0..count {
        let shard = Shard { index, count };
        if !shard.dir(dir).join(MANIFEST_FILE).is_file() {
            unfinished.push(index);
            continue;
        }
        let manifest =
            Manifest::read(&shard.dir(dir)).map_err(|e| fail(ShardsError::Manifest(e)))?;
        let here = RunState::of(c, shard);
        if let Some(reason) = manifest.state.mismatch(&here) {
            return Err(fail(ShardsError::Mismatch { shard, reason }));
        }
        manifests.push((shard, manifest));
    }
    if !unfinished.is_empty() {
        // The merge holds every shard's lock, so none of them is being written: each is to
        // run or continue.
        return Err(fail(ShardsError::Unfinished {
            count,
            missing: unfinished,
        }));
    }
    Ok(manifests)
}

/// `error` about the shards of `dir`.
fn shards_error(dir: &Path, error: ShardsError) -> RunError {
    RunError::Shards {
        dir: dir.to_path_buf(),
        error: Box::new(error),
    }
}

/// Checks that the files the merge reads from each shard (its `cases.parquet`, and its kept
/// series parts when `series`) are those its manifest records, by size and checksum: a file
/// changed after its shard finished (copied over, cut short, bytes flipped) is refused.
fn check_shard_files(
    dir: &Path,
    shards: &[(Shard, Manifest)],
    series: bool,
) -> Result<(), RunError> {
    let fail = |error| shards_error(dir, error);
    for &(shard, ref manifest) in shards {
        let shard_dir = shard.dir(dir);
        if !manifest.files.contains_key(CASES_FILE) {
            return Err(fail(ShardsError::Unrecorded {
                path: shard_dir.join(MANIFEST_FILE),
                shard,
            }));
        }
        let kept_dir = shard_dir.join(SHARD_SERIES_DIR);
        if series && !kept_dir.is_dir() {
            return Err(fail(ShardsError::KeptSeriesMissing {
                path: kept_dir,
                shard,
            }));
        }
        let kept = if series {
            kept_series_parts(&kept_dir)?
        } else {
            Vec::new()
        };
        for path in kept {
            let name = path.strip_prefix(&shard_dir).unwrap_or(&path);
            if !manifest.files.contains_key(&*name.to_string_lossy()) {
                return Err(fail(ShardsError::UnrecordedKeptPart { path, shard }));
            }
        }
        for (name, digest) in &manifest.files {
            let path = shard_dir.join(name);
            if let Some(reason) = digest.check(&path) {
                return Err(fail(ShardsError::Changed {
                    path,
                    reason,
                    shard,
                }));
            }
        }
    }
    Ok(())
}

/// Checks that the shard tables hold every case id of the campaign exactly once.
fn check_case_ids(dir: &Path, c: &Campaign, files: &[PathBuf]) -> Result<(), RunError> {
    let fail = |error| shards_error(dir, error);
    let glob = dir.join(SHARDS_DIR).join("*").join(CASES_FILE);
    let polars_at = |source| polars_at(&glob)(source);
    let mut rows = 0;
    for (file, shard) in files.iter().zip(0..) {
        let shard = Shard {
            index: shard,
            count: files.len() as u64,
        };
        let expect = shard.cases(c.cases);
        let (lf, _) = scan(file, false)?;
        let df = lf
            .select([
                len().alias("rows"),
                col("case_id").n_unique().alias("unique"),
                col("case_id").min().alias("min"),
                col("case_id").max().alias("max"),
            ])
            .collect()
            .map_err(polars_at)?;
        let get = |name: &str| -> Result<Option<u64>, TableError> {
            let column = df
                .column(name)
                .and_then(|c| c.cast(&DataType::UInt64))
                .map_err(polars_at)?;
            Ok(column.u64().map_err(polars_at)?.get(0))
        };
        let n = get("rows")?.unwrap_or(0);
        let unique = get("unique")?.unwrap_or(0);
        let span = (get("min")?, get("max")?);
        let wanted = (expect.end > expect.start).then(|| (expect.start, expect.end - 1));
        let got = match span {
            (Some(a), Some(b)) => Some((a, b)),
            _ => None,
        };
        if n != expect.end - expect.start || unique != n || got != wanted {
            return Err(fail(ShardsError::CaseIds {
                file: file.clone(),
                rows: n,
                unique,
                span: got,
                shard,
                expect,
            }));
        }
        rows += n;
    }
    if rows != c.cases {
        return Err(fail(ShardsError::CaseCount {
            rows,
            cases: c.cases,
        }));
    }
    Ok(())
}

/// Merges the shards of the campaign directory `dir` (whose `campaign.toml` the shards wrote)
/// into `dir/cases.parquet`, `summary.parquet`, `series.parquet`, `traces/` and
/// `manifest.json`, exactly what an unsharded run writes (but for `wall_ms` and the
/// provenance). The shards stay as they are.
pub fn merge(dir: &Path, threads: usize) -> Result<RunReport, RunError> {
    let started = Start::now();
    if !dir.is_dir() {
        return Err(RunError::Table(TableError::NotFound {
            path: dir.to_path_buf(),
            what: "campaign directory",
        }));
    }
    // The directory and every shard's, so that no run writes a shard while it is read.
    let _lock = lock(dir)?;
    let _shard_locks = lock_shards(dir)?;
    let campaign_file = dir.join(CAMPAIGN_FILE);
    let c = Campaign::load(&campaign_file).map_err(|source| RunError::ShardsCampaign {
        dir: dir.to_path_buf(),
        source,
    })?;
    let shards = complete_shards(dir, &c)?;
    let case_files: Vec<PathBuf> = shards
        .iter()
        .map(|(s, _)| s.dir(dir).join(CASES_FILE))
        .collect();
    check_shard_files(dir, &shards, c.traces.series_interval_s > 0.0)?;
    check_case_ids(dir, &c, &case_files)?;
    let mut series_files: Vec<PathBuf> = Vec::new();
    if c.traces.series_interval_s > 0.0 {
        for (s, _) in &shards {
            series_files.extend(kept_series_parts(&s.dir(dir).join(SHARD_SERIES_DIR))?);
        }
    }
    for f in &series_files {
        parquet_rows(f)?;
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    // Of an earlier merge and of what came before it: the manifest first (a merge is
    // complete once it is back), traces written before (a replay's: the merge writes those
    // an unsharded run would) and a report of the shards, which does not describe the
    // merged tables.
    let others_in_traces = clear_outputs(dir, &[], &[REPORT_FILE])?;
    let mut metadata = provenance(&c, pool.current_num_threads());
    metadata.push(("merged_shards".into(), shards.len().to_string()));
    Finish {
        c: &c,
        dir,
        shard: Shard::WHOLE,
        metadata: &metadata,
        pool: &pool,
        started,
        simulation_cpu_s: 0.0,
        waited_s: 0.0,
        resumed: 0,
        untrusted: &[],
        merged_shards: Some(shards.len() as u64),
        shard_run: false,
        parts_dir: None,
        subset: None,
    }
    .write(&case_files, &series_files)
    .map(|report| RunReport {
        others_in_traces,
        ..report
    })
}
