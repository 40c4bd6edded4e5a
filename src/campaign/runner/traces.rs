//! The traces of a run: which cases get one (read off the finished `cases` table), the
//! traced re-runs, and where a case's trace is.

use super::case::{run_case, simulate_case, CaseFailure, CaseWatch};
use crate::campaign::case::{CaseRow, Flags, Status};
use crate::campaign::error::{polars_at, RunError, TableError};
use crate::campaign::layout::{
    nominal_trace_path, trace_path, write_atomic, CASES_FILE, SHARDS_DIR,
};
use crate::campaign::query::failures_worst_first;
use crate::campaign::sampling::{nominal_inputs, Sampler};
use crate::campaign::spec::{Campaign, SensorSpec};
use crate::campaign::store::parquet::scan;
use crate::campaign::usage::thread_cpu_s;
use crate::physics::metrics::Metrics;
use crate::physics::params::Params;
use crate::physics::recorder::Recorder;
use crate::trace::{McapRecorder, RunInfo, CASE_METADATA};
use polars::prelude::*;
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

/// The trace of case `case_id` in a campaign directory or, before a merge, in one of its
/// shards; `None` when there is none.
pub fn find_trace(dir: &Path, case_id: u64) -> Option<PathBuf> {
    let direct = trace_path(dir, case_id);
    if direct.is_file() {
        return Some(direct);
    }
    let shards = std::fs::read_dir(dir.join(SHARDS_DIR)).ok()?;
    shards
        .flatten()
        .map(|shard| trace_path(&shard.path(), case_id))
        .find(|p| p.is_file())
}

/// Runs `run` with an MCAP recorder at `path` for a case with parameters `params`; `run`
/// returns its result and the metrics to store in the trace (when the case ran), and `case`
/// makes of the result the trace's [`CASE_METADATA`] record.
pub fn traced<T>(
    c: &Campaign,
    params: &Params,
    path: &Path,
    run: impl FnOnce(&mut dyn Recorder) -> (T, Option<Metrics>),
    case: impl FnOnce(&T) -> BTreeMap<String, String>,
) -> Result<T, RunError> {
    let err = |source| RunError::Trace {
        path: path.to_path_buf(),
        source,
    };
    let options = c.sim_options();
    let info = RunInfo {
        scenario: c.scenario,
        params,
        options: &options,
    };
    // Written atomically: a trace cut short (a kill, a full disk) never stands under its
    // final name.
    let write = |tmp: &Path| {
        let mut rec = McapRecorder::create(tmp, 1.0 / c.traces.rate_hz, &info).map_err(err)?;
        let (out, metrics) = run(&mut rec);
        rec.add_metadata(CASE_METADATA, case(&out));
        rec.finish(metrics.as_ref()).map_err(err)?;
        Ok(out)
    };
    write_atomic(path, write, |source| RunError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Re-runs case `case_id` (None: the nominal case) with its trace at `path`; the row when it
/// is a campaign case.
pub fn trace_case(
    c: &Campaign,
    sampler: &Sampler,
    case_id: Option<u64>,
    path: &Path,
) -> Result<Option<CaseRow>, RunError> {
    match case_id {
        Some(id) => {
            let params = sampler
                .case(id)
                .map_or_else(|_| c.base.clone(), |ci| ci.params);
            let run = |rec: &mut dyn Recorder| {
                let never = AtomicBool::new(false);
                let watch = CaseWatch::start(c.max_case_wall_s, &never);
                let run = run_case(c, sampler, id, rec, &watch);
                let metrics = run.result.map(|r| r.metrics);
                (Some(run.row), metrics)
            };
            traced(c, &params, path, run, |row| {
                let row = row.as_ref().expect("a campaign case has a row");
                let (lengths, sensor) = (c.sk_lengths.name(), c.sensor.as_ref());
                let mut m = case_metadata(c, &id.to_string(), &row.inputs, lengths, sensor);
                m.extend(ending(row.status, row.error.as_deref(), &row.flags));
                m
            })
        }
        None => {
            let inputs = nominal_inputs(c);
            let params = inputs.params.clone();
            let values = inputs.values.clone();
            let run = |rec: &mut dyn Recorder| {
                let never = AtomicBool::new(false);
                let watch = CaseWatch::start(c.max_case_wall_s, &never);
                match simulate_case(c, inputs, rec, &watch) {
                    Ok((r, flags)) => (Ok(flags), Some(r.metrics)),
                    Err(failure) => (Err(failure), None),
                }
            };
            // The nominal case runs with perfect sensors and, trimmed or not, the design
            // lengths (the masses are known exactly).
            let case = |outcome: &Result<Flags, CaseFailure>| {
                let mut m = case_metadata(c, "nominal", &values, "design", None);
                m.extend(match outcome {
                    Ok(flags) => ending(Status::Ok, None, flags),
                    Err((status, error)) => ending(*status, Some(error), &Flags::default()),
                });
                m
            };
            traced(c, &params, path, run, case).map(|_| None)
        }
    }
}

/// How a traced case ended, for its [`CASE_METADATA`] record.
fn ending(status: Status, error: Option<&str>, flags: &Flags) -> [(String, String); 4] {
    // As in the `cases` table: a case that did not run to its end has no flags, and `failed`
    // is empty there (null in the table), its status says what happened.
    let failed = if status == Status::Ok {
        flags.failed().to_string()
    } else {
        String::new()
    };
    [
        ("status", status.name().to_string()),
        ("error", error.unwrap_or_default().to_string()),
        ("flags_raised", flags.raised()),
        ("failed", failed),
    ]
    .map(|(k, v)| (k.to_string(), v))
}

/// The identity of a traced case for its [`CASE_METADATA`] record: the campaign, the case
/// (`case`: its id, or "nominal"), its sampled `inputs` by name (the sensors' biases and the
/// mass estimate errors among them), and the station-keeping `lengths` and `sensor` it ran
/// with, all as strings.
fn case_metadata(
    c: &Campaign,
    case: &str,
    inputs: &[f64],
    lengths: &str,
    sensor: Option<&SensorSpec>,
) -> BTreeMap<String, String> {
    let mut m: BTreeMap<String, String> = c
        .input_names()
        .into_iter()
        .zip(inputs)
        .map(|(name, v)| (format!("input.{name}"), v.to_string()))
        .collect();
    m.extend(
        [
            ("campaign", c.name.clone()),
            ("campaign_hash", c.hash()),
            ("seed", c.seed.to_string()),
            ("case", case.to_string()),
            ("stationkeeping_lengths", lengths.to_string()),
            (
                "sensor",
                if sensor.is_some() {
                    "sampled"
                } else {
                    "perfect"
                }
                .to_string(),
            ),
        ]
        .map(|(k, v)| (k.to_string(), v)),
    );
    if let Some(s) = sensor {
        m.insert("sensor.rate_hz".into(), s.rate_hz.to_string());
        for (name, sd) in s.noise_sds() {
            m.insert(format!("sensor.{name}"), sd.to_string());
        }
    }
    m
}

/// The cases worth a trace, read off the finished `cases` table: the first `failed_max`
/// failed cases worst first ([`failures_worst_first`]), and the `worst` highest by residual
/// micro-g and by settling time (never settled counts as infinite; ties: lower case id first).
pub(crate) fn chosen_traces(c: &Campaign, cases: &Path) -> Result<Vec<u64>, TableError> {
    let (lf, _) = scan(cases, false)?;
    let polars_at = |source| polars_at(cases)(source);
    let ok = col("status").eq(lit(Status::Ok.name()));
    let worst = |key: Expr, n: usize| {
        lf.clone()
            .filter(ok.clone().and(key.clone().is_not_null()))
            .sort_by_exprs(
                [key, col("case_id")],
                SortMultipleOptions::default().with_order_descending_multi([true, false]),
            )
            .limit(n as IdxSize)
    };
    let settling = col("settling_time_s").fill_null(lit(f64::INFINITY));
    // A rejected case never ran: it has nothing to trace.
    let ran = col("status").neq(lit(Status::Rejected.name()));
    let queries = [
        failures_worst_first(lf.clone().filter(ran)).limit(c.traces.failed_max as IdxSize),
        worst(col("residual_accel_rms_g"), c.traces.worst),
        worst(settling, c.traces.worst),
    ];
    let mut ids = Vec::new();
    for q in queries {
        let df = q.select([col("case_id")]).collect().map_err(polars_at)?;
        let column = df.column("case_id").map_err(polars_at)?;
        ids.extend(column.u64().map_err(polars_at)?.into_no_null_iter());
    }
    ids.sort_unstable();
    ids.dedup();
    Ok(ids)
}

pub(crate) fn write_traces(
    c: &Campaign,
    chosen: &[u64],
    dir: &Path,
    pool: &rayon::ThreadPool,
) -> Result<(Vec<PathBuf>, f64), RunError> {
    let sampler = super::subset::sampler_of(c, &dir.join(CASES_FILE))?;
    let mut jobs: Vec<(PathBuf, Option<u64>)> = chosen
        .iter()
        .map(|&id| (trace_path(dir, id), Some(id)))
        .collect();
    if c.traces.nominal {
        jobs.push((nominal_trace_path(dir), None));
    }
    // Each trace's CPU seconds on the worker that wrote it.
    let written: Vec<(PathBuf, f64)> = pool.install(|| {
        jobs.par_iter()
            .map(|(path, id)| {
                let cpu0_s = thread_cpu_s();
                trace_case(c, &sampler, *id, path)?;
                Ok((path.clone(), thread_cpu_s() - cpu0_s))
            })
            .collect::<Result<_, RunError>>()
    })?;
    let cpu_s = written.iter().map(|(_, s)| s).sum();
    Ok((written.into_iter().map(|(p, _)| p).collect(), cpu_s))
}
