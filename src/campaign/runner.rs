//! Runs a campaign: cases in parallel on a rayon pool, rows streamed to `cases.parquet` in
//! case order by a writer thread, then the summary, the traces of the nominal, failed and worst
//! cases, the resolved campaign and a manifest.
//!
//! Case i depends on (campaign, i) alone (see [`super::sampling`]), so the rows are the same
//! at any thread count, and [`run_case`] re-runs any case exactly.

use super::flags::evaluate;
use super::sampling::{nominal_inputs, CaseInputs, Sampler};
use super::spec::Campaign;
use super::table::{series_frame, write_summary, CaseTableWriter, FrameWriter, TableError};
use super::{CaseRow, Flags, Status};
use crate::physics::dynamics::Model;
use crate::physics::metrics::Metrics;
use crate::physics::params::Params;
use crate::physics::recorder::{MemoryRecorder, NullRecorder, Recorder, Sample};
use crate::physics::scenario::initial_condition;
use crate::physics::sim::{simulate_from, PerfectSensor, RunResult, Sensor, SimError};
use crate::trace::{McapRecorder, RunInfo, Tee, TraceError};
use rayon::prelude::*;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::sync_channel;
use std::time::Instant;

/// Cases per chunk: the unit of parallel work handed to the writer (one Parquet row group).
pub const CHUNK_CASES: u64 = 512;

#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error("cannot create output directory {path}: {source}")]
    OutputDir {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error(transparent)]
    Table(#[from] TableError),
    #[error("trace {path}: {source}")]
    Trace { path: PathBuf, source: TraceError },
    #[error("writing {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("thread pool: {0}")]
    Pool(#[from] rayon::ThreadPoolBuildError),
}

/// Where and how to run.
#[derive(Debug, Clone)]
pub struct RunSettings {
    pub out_dir: PathBuf,
    /// Worker threads; 0 lets rayon choose (one per core).
    pub threads: usize,
    pub progress: bool,
}

/// What a finished campaign reports.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RunReport {
    pub out_dir: PathBuf,
    pub cases: u64,
    pub ok: u64,
    pub errors: u64,
    pub failed: u64,
    pub threads: usize,
    pub wall_s: f64,
    /// Seconds the main pass waited for the Parquet writer, and the time to close the tables
    /// and write the summary afterwards: the writing that is not simulation.
    pub writing_s: f64,
    /// Seconds spent re-running the traced cases (a fixed cost: at most `failed_max + 2 worst
    /// + 1` runs, whatever the number of cases).
    pub traces_s: f64,
    pub traces: Vec<PathBuf>,
}

/// The result of one case: its row and, when it ran, the simulation's result.
pub struct CaseRun {
    pub row: CaseRow,
    pub result: Option<RunResult>,
}

/// Runs case `case_id` of `c`, recording into `rec` (a trace, or nothing). Divergence, NaN, an
/// exhausted budget, a panic or impossible sampled inputs become an error row.
pub fn run_case(c: &Campaign, sampler: &Sampler, case_id: u64, rec: &mut dyn Recorder) -> CaseRun {
    let started = Instant::now();
    let (inputs, outcome) = match sampler.case(case_id) {
        Ok(ci) => {
            let values = ci.values.clone();
            (values, simulate_case(c, ci, rec))
        }
        Err(reason) => (
            // The sampled values still show which one was impossible.
            sampler
                .values(case_id)
                .unwrap_or_else(|_| vec![f64::NAN; c.input_names().len()]),
            Err(format!("rejected before running: {reason}")),
        ),
    };
    let wall_ms = started.elapsed().as_secs_f64() * 1e3;
    let row = |metrics, flags, status, error| CaseRow {
        case_id,
        inputs: inputs.clone(),
        metrics,
        flags,
        status,
        error,
        wall_ms,
    };
    match outcome {
        Ok((result, flags)) => CaseRun {
            row: row(Some(result.metrics.clone()), flags, Status::Ok, None),
            result: Some(result),
        },
        Err(message) => CaseRun {
            row: row(None, Flags::default(), Status::Error, Some(message)),
            result: None,
        },
    }
}

/// Runs case `case_id` keeping its coarse history for `series.parquet`.
fn run_with_history(c: &Campaign, sampler: &Sampler, case_id: u64) -> (CaseRow, Vec<Sample>) {
    let interval = c.traces.series_interval_s;
    if interval > 0.0 {
        let mut rec = MemoryRecorder::every(interval);
        let row = run_case(c, sampler, case_id, &mut rec).row;
        (row, rec.samples)
    } else {
        (
            run_case(c, sampler, case_id, &mut NullRecorder).row,
            Vec::new(),
        )
    }
}

/// Simulates prepared inputs; the event list feeds the slack flag.
pub fn simulate_case(
    c: &Campaign,
    ci: CaseInputs,
    rec: &mut dyn Recorder,
) -> Result<(RunResult, Flags), String> {
    let mut events = MemoryRecorder::events_only();
    let opts = c.sim_options();
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        ci.params.validate().map_err(SimError::from)?;
        let model = Model::new(&ci.params);
        let ic = initial_condition(&ci.params, c.scenario, &model);
        let mut perfect = PerfectSensor;
        let mut noisy = ci.sensor;
        let sensor: &mut dyn Sensor = match noisy.as_mut() {
            Some(s) => s,
            None => &mut perfect,
        };
        let mut tee = Tee::new(vec![&mut events, rec]);
        simulate_from(&ci.params, &model, ic, &opts, sensor, &mut tee)
    }));
    match outcome {
        Ok(Ok(result)) => {
            let flags = evaluate(
                &c.criteria,
                &result.metrics,
                &events.events,
                result.final_t_s,
            );
            Ok((result, flags))
        }
        Ok(Err(e)) => Err(e.to_string()),
        Err(panic) => Err(format!("panicked: {}", panic_message(&panic))),
    }
}

fn panic_message(p: &Box<dyn std::any::Any + Send>) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

/// The cases worth a trace, chosen while the rows stream past.
#[derive(Debug, Default)]
struct TraceChoice {
    failed: Vec<u64>,
    /// (residual_accel_rms_g, case) and (settling time, never = infinity, case), worst first.
    worst_microg: Vec<(f64, u64)>,
    worst_settling: Vec<(f64, u64)>,
}

impl TraceChoice {
    fn offer(&mut self, c: &Campaign, row: &CaseRow) {
        let failed = row.status == Status::Error || row.flags.failed();
        if failed && self.failed.len() < c.traces.failed_max {
            self.failed.push(row.case_id);
        }
        if let Some(m) = &row.metrics {
            let n = c.traces.worst;
            keep_worst(
                &mut self.worst_microg,
                (m.residual_accel_rms_g, row.case_id),
                n,
            );
            let settle = m.settling_time_s.unwrap_or(f64::INFINITY);
            keep_worst(&mut self.worst_settling, (settle, row.case_id), n);
        }
    }

    fn cases(&self) -> Vec<u64> {
        let mut ids: Vec<u64> = self
            .failed
            .iter()
            .copied()
            .chain(self.worst_microg.iter().map(|w| w.1))
            .chain(self.worst_settling.iter().map(|w| w.1))
            .collect();
        ids.sort_unstable();
        ids.dedup();
        ids
    }
}

/// Keeps the `n` largest values (ties: lower case id first), largest first.
fn keep_worst(list: &mut Vec<(f64, u64)>, item: (f64, u64), n: usize) {
    if n == 0 || item.0.is_nan() {
        return;
    }
    list.push(item);
    list.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
    list.truncate(n);
}

/// Trace file of case `id` inside a campaign directory.
pub fn trace_path(dir: &Path, case_id: u64) -> PathBuf {
    dir.join("traces").join(format!("case-{case_id:06}.mcap"))
}

/// Runs `run` with an MCAP recorder at `path` for a case with parameters `params`; `run`
/// returns its result and the metrics to store in the trace (when the case ran).
pub fn traced<T>(
    c: &Campaign,
    params: &Params,
    path: &Path,
    run: impl FnOnce(&mut dyn Recorder) -> (T, Option<Metrics>),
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
    let mut rec = McapRecorder::create(path, 1.0 / c.traces.rate_hz, &info).map_err(err)?;
    let (out, metrics) = run(&mut rec);
    rec.finish(metrics.as_ref()).map_err(err)?;
    Ok(out)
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
            traced(c, &params, path, |rec| {
                let run = run_case(c, sampler, id, rec);
                let metrics = run.result.map(|r| r.metrics);
                (Some(run.row), metrics)
            })
        }
        None => {
            let inputs = nominal_inputs(c);
            let params = inputs.params.clone();
            traced(c, &params, path, |rec| {
                let metrics = simulate_case(c, inputs, rec).ok().map(|(r, _)| r.metrics);
                (None, metrics)
            })
        }
    }
}

/// Runs the whole campaign into `settings.out_dir`.
pub fn run_campaign(c: &Campaign, settings: &RunSettings) -> Result<RunReport, RunError> {
    let started = Instant::now();
    let dir = &settings.out_dir;
    let mkdir = |path: PathBuf| {
        std::fs::create_dir_all(&path).map_err(|source| RunError::OutputDir { path, source })
    };
    mkdir(dir.clone())?;
    mkdir(dir.join("traces"))?;
    let write_file = |name: &str, text: &str| {
        let path = dir.join(name);
        std::fs::write(&path, text).map_err(|source| RunError::Io { path, source })
    };
    write_file("campaign.toml", &c.to_toml())?;

    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(settings.threads)
        .build()?;
    let threads = pool.current_num_threads();
    let sampler = Sampler::new(c);
    let metadata = provenance(c, threads);
    let cases_tmp = dir.join("cases.parquet.partial");
    let mut writer = CaseTableWriter::create(&cases_tmp, &c.input_names(), &metadata)?;
    let series_tmp = dir.join("series.parquet.partial");
    let mut series_writer = if c.traces.series_interval_s > 0.0 {
        let schema = series_frame(&[])
            .map_err(|source| TableError::Polars {
                path: series_tmp.clone(),
                source,
            })?
            .schema()
            .as_ref()
            .clone();
        Some(FrameWriter::create(&series_tmp, &schema, &metadata)?)
    } else {
        None
    };

    let progress = progress_bar(c.cases, settings.progress);
    let failures = AtomicU64::new(0);
    let mut choice = TraceChoice::default();
    let (mut ok, mut errors, mut failed) = (0, 0, 0);
    let mut waited_s = 0.0;
    // The writer thread takes each chunk while the pool simulates the next one.
    let (send, receive) = sync_channel::<(Vec<CaseRow>, Vec<(u64, Sample)>)>(1);
    std::thread::scope(|scope| -> Result<(), RunError> {
        let series_path = series_tmp.clone();
        let writing = scope.spawn(move || -> Result<_, TableError> {
            for (rows, series) in receive {
                writer.write(&rows)?;
                if let Some(w) = series_writer.as_mut() {
                    let df = series_frame(&series).map_err(|source| TableError::Polars {
                        path: series_path.clone(),
                        source,
                    })?;
                    w.write(&df)?;
                }
            }
            Ok((writer, series_writer))
        });
        let mut start = 0;
        while start < c.cases {
            let end = (start + CHUNK_CASES).min(c.cases);
            let (rows, histories): (Vec<CaseRow>, Vec<Vec<Sample>>) = pool.install(|| {
                (start..end)
                    .into_par_iter()
                    .map(|id| {
                        let (row, history) = run_with_history(c, &sampler, id);
                        if row.status == Status::Error || row.flags.failed() {
                            failures.fetch_add(1, Ordering::Relaxed);
                        }
                        progress.inc(1);
                        (row, history)
                    })
                    .unzip()
            });
            progress.set_message(format!("{} failing", failures.load(Ordering::Relaxed)));
            for row in &rows {
                match row.status {
                    Status::Ok => ok += 1,
                    Status::Error => errors += 1,
                }
                failed += u64::from(row.status == Status::Error || row.flags.failed());
                choice.offer(c, row);
            }
            let series: Vec<(u64, Sample)> = rows
                .iter()
                .zip(histories)
                .flat_map(|(row, h)| h.into_iter().map(move |s| (row.case_id, s)))
                .collect();
            let t = Instant::now();
            if send.send((rows, series)).is_err() {
                break; // The writer stopped on an error, which join() reports.
            }
            waited_s += t.elapsed().as_secs_f64();
            start = end;
        }
        drop(send);
        let (writer, series_writer) = writing.join().expect("writer thread panicked")?;
        writer.finish()?;
        if let Some(w) = series_writer {
            w.finish()?;
        }
        Ok(())
    })?;
    progress.finish_and_clear();

    let outside_started = Instant::now();
    let cases_path = dir.join("cases.parquet");
    let rename = |from: &Path, to: &Path| {
        std::fs::rename(from, to).map_err(|source| RunError::Io {
            path: to.to_path_buf(),
            source,
        })
    };
    rename(&cases_tmp, &cases_path)?;
    if c.traces.series_interval_s > 0.0 {
        rename(&series_tmp, &dir.join("series.parquet"))?;
    }
    write_summary(&cases_path, &dir.join("summary.parquet"), &metadata)?;
    let writing_s = waited_s + outside_started.elapsed().as_secs_f64();
    let traces_started = Instant::now();
    let traces = write_traces(c, &sampler, &choice, dir, &pool)?;
    let traces_s = traces_started.elapsed().as_secs_f64();
    let report = RunReport {
        out_dir: dir.clone(),
        cases: c.cases,
        ok,
        errors,
        failed,
        threads,
        wall_s: started.elapsed().as_secs_f64(),
        writing_s,
        traces_s,
        traces,
    };
    write_file("manifest.json", &manifest(c, &report))?;
    Ok(report)
}

fn write_traces(
    c: &Campaign,
    sampler: &Sampler,
    choice: &TraceChoice,
    dir: &Path,
    pool: &rayon::ThreadPool,
) -> Result<Vec<PathBuf>, RunError> {
    let mut jobs: Vec<(PathBuf, Option<u64>)> = choice
        .cases()
        .into_iter()
        .map(|id| (trace_path(dir, id), Some(id)))
        .collect();
    if c.traces.nominal {
        jobs.push((dir.join("traces").join("nominal.mcap"), None));
    }
    pool.install(|| {
        jobs.par_iter()
            .map(|(path, id)| trace_case(c, sampler, *id, path).map(|_| path.clone()))
            .collect()
    })
}

/// Key-value provenance stored in the Parquet files.
fn provenance(c: &Campaign, threads: usize) -> Vec<(String, String)> {
    let created = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    [
        ("tethermc_version", env!("CARGO_PKG_VERSION").to_string()),
        ("campaign", c.name.clone()),
        ("campaign_hash", c.hash()),
        ("scenario", c.scenario.name().to_string()),
        ("seed", c.seed.to_string()),
        ("cases", c.cases.to_string()),
        ("threads", threads.to_string()),
        ("created_unix_s", created.to_string()),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect()
}

fn manifest(c: &Campaign, r: &RunReport) -> String {
    let json = serde_json::json!({
        "tethermc_version": env!("CARGO_PKG_VERSION"),
        "campaign": c.name,
        "campaign_hash": c.hash(),
        "scenario": c.scenario.name(),
        "seed": c.seed,
        "cases": c.cases,
        "threads": r.threads,
        "wall_s": r.wall_s,
        "rows_per_status": { Status::Ok.name(): r.ok, Status::Error.name(): r.errors },
        "failed": r.failed,
        "traces": r.traces.iter().map(|p| p.file_name().unwrap_or_default().to_string_lossy()).collect::<Vec<_>>(),
    });
    serde_json::to_string_pretty(&json).expect("manifest serialises") + "\n"
}

fn progress_bar(cases: u64, visible: bool) -> indicatif::ProgressBar {
    if !visible {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(cases);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:30} {pos}/{len} cases  {per_sec}  ETA {eta}  {msg}",
        )
        .expect("valid template"),
    );
    bar
}
