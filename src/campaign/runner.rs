//! Runs a campaign: cases in parallel on a rayon pool, rows streamed by a writer thread into
//! crash-safe part files ([`super::store::parts`]), then joined in case order into the tables, with
//! the summary, the traces of the nominal, failed and worst cases and a manifest.
//!
//! Case i depends on (campaign, i) alone (see [`super::sampling`]), so the rows are the same
//! at any thread count, in any shard, before or after a resume, and [`run_case`] re-runs any
//! case exactly. (The one exception is a case that hits its wall-clock budget, which depends
//! on the machine by nature.)

use super::case::{CaseRow, Flags, Status};
use super::error::{polars_at, RunError, TableError};
use super::flags::evaluate;
use super::inspect::foreign_entry;
use super::layout::{
    is_trace_name, nominal_trace_path, trace_path, write_atomic, write_text, CAMPAIGN_FILE,
    CASES_FILE, MANIFEST_FILE, PARTS_DIR, REJECTED_DIR, REPORT_FILE, SERIES_FILE, SHARDS_DIR,
    SHARD_SERIES_DIR, STATE_FILE, SUMMARY_FILE, TRACES_DIR,
};
use super::lock::{lock, lock_shards, take_switch_over};
use super::manifest::{listed_traces, Manifest, RunReport, RunState};
use super::query::failed_expr;
use super::query::failures_worst_first;
use super::sampling::{nominal_inputs, CaseInputs, Sampler};
use super::shard::{shards_in, Shard};
use super::spec::{Campaign, SensorSpec};
use super::store::ledger::{FileDigest, UntrustedPart};
use super::store::parquet::{concat, scan};
use super::store::parts::{keep_series_parts, missing, resume_parts, scan_parts, PartWriter};
use super::store::schema::{case_schema, series_schema};
use super::store::summary::write_summary;
use super::usage::{peak_rss_mib, pool_cpu_s, thread_cpu_s, Start};
use crate::physics::dynamics::Model;
use crate::physics::metrics::Metrics;
use crate::physics::params::Params;
use crate::physics::recorder::{MemoryRecorder, NullRecorder, Recorder, Sample};
use crate::physics::scenario::{equilibrium_problem, initial_condition};
use crate::physics::sim::{simulate_from, PerfectSensor, RunResult, Sensor, SimError, Watchdog};
use crate::trace::{McapRecorder, RunInfo, Tee, CASE_METADATA};
use polars::prelude::*;
use rayon::prelude::*;
use std::cell::Cell;
use std::collections::BTreeMap;
use std::ops::Range;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::sync_channel;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Cases per chunk: the unit of parallel work handed to the writer.
pub const CHUNK_CASES: u64 = 512;
/// Finished chunks that may wait for the writer while the pool runs the next: with one, the
/// pool stood idle whenever the writer, sharing the two cores, fell a chunk behind (9.6 % of
/// the wall time of 10,000 deployments on 2 threads, speed-up 1.82); with three, 4.0-4.9 %
/// and 1.85-1.87, for at most three chunks more in memory (about 9 MB each with the
/// deployments' 100-s series; the peak for 100,000 station-keeping cases stays 58-62 MiB).
pub const WRITER_QUEUE_CHUNKS: usize = 3;
/// A part file closes after this many cases (one chunk: small parts are written while the
/// next chunk runs; a 4,096-case part stalls the pool while it is encoded, 7 % of the wall time
/// in `benches/faults.rs` against 1.5 %) ...
pub const PART_MAX_CASES: usize = CHUNK_CASES as usize;
/// ... or this many seconds, whichever comes first.
pub const PART_MAX_S: f64 = 10.0;
/// Where and how to run.
#[derive(Debug, Clone)]
pub struct RunSettings {
    /// The campaign directory (a shard runs in `out_dir/shards/I-of-N/`).
    pub out_dir: PathBuf,
    /// Worker threads; 0 lets rayon choose (one per core).
    pub threads: usize,
    pub progress: bool,
    /// Run only this shard of the cases.
    pub shard: Option<Shard>,
    /// Continue the interrupted run in the directory (a fresh start when there is none).
    pub resume: bool,
    /// A part file closes after this many cases or seconds.
    pub part_max_cases: usize,
    pub part_max_s: f64,
    /// Set (by a signal handler) to stop: running cases are abandoned, finished ones kept.
    pub cancel: Arc<AtomicBool>,
}

impl RunSettings {
    /// A whole run into `out_dir`, defaults otherwise.
    pub fn new(out_dir: &Path) -> RunSettings {
        RunSettings {
            out_dir: out_dir.to_path_buf(),
            threads: 0,
            progress: false,
            shard: None,
            resume: false,
            part_max_cases: PART_MAX_CASES,
            part_max_s: PART_MAX_S,
            cancel: Arc::new(AtomicBool::new(false)),
        }
    }

    /// The directory this run writes: the campaign directory or the shard's.
    pub fn run_dir(&self) -> PathBuf {
        match self.shard {
            Some(s) => s.dir(&self.out_dir),
            None => self.out_dir.clone(),
        }
    }
}

/// The result of one case: its row and, when it ran, the simulation's result.
pub struct CaseRun {
    pub row: CaseRow,
    pub result: Option<RunResult>,
}

/// The per-case budget and the stop request, checked while a case integrates.
pub struct CaseWatch<'a> {
    deadline: Option<Instant>,
    budget_s: f64,
    cancel: &'a AtomicBool,
    cancelled: Cell<bool>,
}

impl<'a> CaseWatch<'a> {
    /// Starts the clock of a case with a budget of `budget_s` seconds (infinite: none).
    pub fn start(budget_s: f64, cancel: &'a AtomicBool) -> CaseWatch<'a> {
        CaseWatch {
            deadline: Duration::try_from_secs_f64(budget_s)
                .ok()
                .and_then(|d| Instant::now().checked_add(d)),
            budget_s,
            cancel,
            cancelled: Cell::new(false),
        }
    }

    /// The case was abandoned because the run is stopping (its row is not kept).
    pub fn cancelled(&self) -> bool {
        self.cancelled.get()
    }
}

impl Watchdog for CaseWatch<'_> {
    fn check(&self) -> Option<String> {
        if self.cancel.load(Ordering::Relaxed) {
            self.cancelled.set(true);
            return Some("the run is stopping".into());
        }
        match self.deadline {
            Some(d) if Instant::now() >= d => Some(format!(
                "wall-clock budget of {:?} s per case exhausted",
                self.budget_s
            )),
            _ => None,
        }
    }
}

/// Runs case `case_id` of `c`, recording into `rec` (a trace, or nothing). Impossible sampled
/// inputs are a `rejected` row, an exhausted budget a `timeout` row, divergence, NaN or a panic
/// an `error` row.
pub fn run_case(
    c: &Campaign,
    sampler: &Sampler,
    case_id: u64,
    rec: &mut dyn Recorder,
    watch: &dyn Watchdog,
) -> CaseRun {
    let started = Instant::now();
    let (inputs, outcome) = match sampler.case(case_id) {
        Ok(ci) => {
            let values = ci.values.clone();
            (values, simulate_case(c, ci, rec, watch))
        }
        Err(reason) => (
            // The sampled values still show which one was impossible.
            sampler
                .values(case_id)
                .unwrap_or_else(|_| vec![f64::NAN; c.input_names().len()]),
            Err((Status::Rejected, reason.to_string())),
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
        Err((status, message)) => CaseRun {
            row: row(None, Flags::default(), status, Some(message)),
            result: None,
        },
    }
}

/// Runs case `case_id` keeping its coarse history for `series.parquet`; `None` when the run
/// is stopping and the case was abandoned.
fn run_with_history(
    c: &Campaign,
    sampler: &Sampler,
    case_id: u64,
    cancel: &AtomicBool,
) -> Option<(CaseRow, Vec<Sample>)> {
    if cancel.load(Ordering::Relaxed) {
        return None;
    }
    let watch = CaseWatch::start(c.max_case_wall_s, cancel);
    let interval = c.traces.series_interval_s;
    let (row, history) = if interval > 0.0 {
        let mut rec = MemoryRecorder::every(interval);
        rec.samples.reserve((c.duration_s / interval) as usize + 2);
        let row = run_case(c, sampler, case_id, &mut rec, &watch).row;
        (row, rec.samples)
    } else {
        let row = run_case(c, sampler, case_id, &mut NullRecorder, &watch).row;
        (row, Vec::new())
    };
    (!watch.cancelled()).then_some((row, history))
}

/// How a case that did not run to the end ended, and why.
pub type CaseFailure = (Status, String);

/// Simulates prepared inputs; the event list feeds the slack flag.
pub fn simulate_case(
    c: &Campaign,
    ci: CaseInputs,
    rec: &mut dyn Recorder,
    watch: &dyn Watchdog,
) -> Result<(RunResult, Flags), CaseFailure> {
    if let Err(e) = ci.params.validate() {
        return Err((Status::Rejected, e.to_string()));
    }
    if let Some(reason) = equilibrium_problem(&ci.params, c.scenario) {
        return Err((Status::Rejected, reason));
    }
    let mut events = MemoryRecorder::events_only();
    let opts = c.sim_options();
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        let model = Model::new(&ci.params);
        let ic = initial_condition(&ci.params, c.scenario, &model);
        let mut perfect = PerfectSensor;
        let mut noisy = ci.sensor;
        let sensor: &mut dyn Sensor = match noisy.as_mut() {
            Some(s) => s,
            None => &mut perfect,
        };
        let mut tee = Tee::new(vec![&mut events, rec]);
        simulate_from(&ci.params, &model, ic, &opts, sensor, &mut tee, watch)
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
        Ok(Err(e @ (SimError::Budget { .. } | SimError::Stopped { .. }))) => {
            Err((Status::Timeout, e.to_string()))
        }
        Ok(Err(e)) => Err((Status::Error, e.to_string())),
        Err(panic) => Err((
            Status::Error,
            format!("panicked: {}", panic_message(&panic)),
        )),
    }
}

fn panic_message(p: &Box<dyn std::any::Any + Send>) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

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

/// Runs the campaign (or the shard of it that `settings` names) into its directory:
/// continuing an interrupted run when `settings.resume`, refusing to mix runs otherwise.
pub fn run_campaign(c: &Campaign, settings: &RunSettings) -> Result<RunReport, RunError> {
    let started = Start::now();
    let shard = settings.shard.unwrap_or(Shard::WHOLE);
    let top = &settings.out_dir;
    let dir = settings.run_dir();
    let range = shard.cases(c.cases);
    let total = range.end - range.start;
    let series = c.traces.series_interval_s > 0.0;
    // A file where one of the run's directories must be (the one given, or its shards/ and
    // shard directory) is the user's to fix, not a run that could not finish: said before
    // anything is written.
    let in_the_way = dir
        .ancestors()
        .take_while(|p| p.starts_with(top))
        .find(|p| p.exists() && !p.is_dir());
    if let Some(path) = in_the_way {
        return Err(RunError::Table(TableError::NotADirectory {
            path: path.to_path_buf(),
        }));
    }
    if let Some(example) = foreign_entry(top) {
        return Err(RunError::Foreign {
            dir: top.to_path_buf(),
            example,
        });
    }
    mkdir(top)?;
    if let Some(shard) = settings.shard {
        shared_campaign_file(c, top)?;
        if let Some(other) = shards_in(top).into_iter().find(|s| s.count != shard.count) {
            return Err(RunError::Shards {
                dir: top.to_path_buf(),
                message: format!(
                    "{SHARDS_DIR}/ holds another split, {}-way (shard {} and others); the \
                     shards of one directory split it one way: remove {SHARDS_DIR}/ (after a \
                     merge the directory's own tables stand without it) or choose another --out",
                    other.count,
                    other.dir_name()
                ),
            });
        }
    }
    mkdir(&dir)?;
    let _lock = lock(&dir)?;
    // A whole run replaces the shards it finds: none may be being written.
    let _shard_locks = match settings.shard {
        Some(_) => Vec::new(),
        None => lock_shards(top)?,
    };
    let state = RunState::of(c, shard);
    let mut others_in_traces = Vec::new();
    let parts_dir = dir.join(PARTS_DIR);
    let state_path = parts_dir.join(STATE_FILE);
    if state_path.is_file() {
        let cannot = |reason| RunError::CannotResume {
            dir: dir.clone(),
            reason,
        };
        let old = RunState::read(&parts_dir).map_err(cannot)?;
        if let Some(reason) = old.mismatch(&state) {
            let reason = with_changes(reason, &old, &state, c, &dir);
            return Err(if settings.resume {
                cannot(reason)
            } else {
                RunError::Occupied {
                    dir: dir.clone(),
                    reason,
                }
            });
        }
        if !settings.resume {
            let parts = scan_parts(&parts_dir, series)?;
            return Err(RunError::Unfinished {
                dir: dir.clone(),
                done: parts.iter().map(|p| p.rows).sum(),
                total,
            });
        }
    } else {
        if settings.resume {
            if let Some(report) = finished_run(c, &dir, &state)? {
                return Ok(report);
            }
        }
        refuse_stateless_parts(&dir)?;
        others_in_traces = start_fresh(&dir, &state)?;
    }
    write_file(&dir.join(CAMPAIGN_FILE), &c.to_toml())?;
    // A report made while the run was unfinished shows part of it: gone when it goes on.
    remove_if_there(&dir.join(REPORT_FILE))?;

    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(settings.threads)
        .build()?;
    let metadata = provenance(c, pool.current_num_threads());
    let pool_cpu0_s = pool_cpu_s(&pool);
    let (earlier, untrusted) = resume_parts(&parts_dir, series, &range, &dir.join(REJECTED_DIR))?;
    let resumed: u64 = earlier.iter().map(|p| p.rows).sum();
    let todo = missing(range.clone(), &earlier);

    let sampler = Sampler::new(c);
    let progress = progress_bar(total, settings.progress);
    progress.set_position(resumed);
    let failures = AtomicU64::new(0);
    let cancel = &*settings.cancel;
    let mut waited_s = 0.0;
    let mut writer = PartWriter::new(
        &parts_dir,
        c,
        &metadata,
        settings.part_max_cases,
        Duration::try_from_secs_f64(settings.part_max_s).unwrap_or(Duration::MAX),
    );
    // The writer thread takes each chunk while the pool simulates the next one.
    let (send, receive) = sync_channel::<Vec<(CaseRow, Vec<Sample>)>>(WRITER_QUEUE_CHUNKS);
    let written = std::thread::scope(|scope| -> Result<u64, RunError> {
        let writing = scope.spawn(move || -> Result<u64, TableError> {
            for chunk in receive {
                for (row, history) in chunk {
                    writer.push(row, &history)?;
                }
            }
            writer.flush()?;
            Ok(writer.written)
        });
        'chunks: for ids in todo.iter().flat_map(|gap| chunks(gap.clone())) {
            if cancel.load(Ordering::Relaxed) {
                break;
            }
            let done: Vec<(CaseRow, Vec<Sample>)> = pool.install(|| {
                ids.into_par_iter()
                    .filter_map(|id| {
                        let run = run_with_history(c, &sampler, id, cancel)?;
                        if run.0.failed() {
                            failures.fetch_add(1, Ordering::Relaxed);
                        }
                        progress.inc(1);
                        Some(run)
                    })
                    .collect()
            });
            progress.set_message(format!("{} failing", failures.load(Ordering::Relaxed)));
            let t = Instant::now();
            if send.send(done).is_err() {
                break 'chunks; // The writer stopped on an error, which join() reports.
            }
            waited_s += t.elapsed().as_secs_f64();
        }
        drop(send);
        Ok(writing.join().expect("writer thread panicked")?)
    })?;
    progress.finish_and_clear();
    let simulation_cpu_s = pool_cpu_s(&pool) - pool_cpu0_s;
    // A signal that came once every case was in finds nothing to stop: the run finishes.
    if cancel.load(Ordering::Relaxed) && resumed + written < total {
        return Err(RunError::Interrupted {
            dir: dir.clone(),
            done: resumed + written,
            total,
            untrusted,
        });
    }

    let parts = scan_parts(&parts_dir, series)?;
    let left = missing(range, &parts);
    if !left.is_empty() {
        return Err(RunError::Io {
            path: parts_dir,
            source: std::io::Error::other(format!("cases {left:?} are missing from the parts")),
        });
    }
    let case_files: Vec<PathBuf> = parts.iter().map(|p| p.cases.clone()).collect();
    let series_files: Vec<PathBuf> = parts.iter().filter_map(|p| p.series.clone()).collect();
    let mut report = Finish {
        c,
        dir: &dir,
        shard,
        metadata: &metadata,
        pool: &pool,
        started,
        simulation_cpu_s,
        waited_s,
        resumed,
        untrusted: &untrusted,
        merged_shards: None,
        shard_run: settings.shard.is_some(),
        parts_dir: Some(&parts_dir),
    }
    .write(&case_files, &series_files)?;
    report.others_in_traces = others_in_traces;
    Ok(report)
}

/// The ids of `gap` in chunks of at most [`CHUNK_CASES`].
fn chunks(gap: Range<u64>) -> impl Iterator<Item = Range<u64>> {
    let end = gap.end;
    gap.step_by(CHUNK_CASES as usize)
        .map(move |a| a..(a + CHUNK_CASES).min(end))
}

pub(crate) fn mkdir(path: &Path) -> Result<(), RunError> {
    std::fs::create_dir_all(path).map_err(|source| RunError::OutputDir {
        path: path.to_path_buf(),
        source,
    })
}

/// The campaign file that the shards of a campaign directory share; the shards of one
/// directory must all run the same campaign.
fn shared_campaign_file(c: &Campaign, top: &Path) -> Result<(), RunError> {
    let path = top.join(CAMPAIGN_FILE);
    if path.is_file() {
        let there = Campaign::load(&path).map(|o| o.hash());
        if there.as_deref().ok() == Some(c.hash().as_str()) {
            return Ok(());
        }
        let changes = std::fs::read_to_string(&path)
            .map(|text| c.changes_since(&text))
            .unwrap_or_default();
        return Err(RunError::Shards {
            dir: top.to_path_buf(),
            message: format!(
                "{} holds another campaign; the shards of one directory run one campaign \
                 (choose another --out){}",
                path.display(),
                listed_changes(&changes)
            ),
        });
    }
    // Shards may start at once: each writes its own temporary, and all write the same text.
    write_file(&path, &c.to_toml())
}

/// [`write_text`] of `text` to `path`, an I/O error naming it.
fn write_file(path: &Path, text: &str) -> Result<(), RunError> {
    write_text(path, text).map_err(|source| RunError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// The report of a finished run of the same campaign in `dir`, if there is one.
fn finished_run(c: &Campaign, dir: &Path, state: &RunState) -> Result<Option<RunReport>, RunError> {
    let path = dir.join(MANIFEST_FILE);
    if !path.is_file() {
        return Ok(None);
    }
    let cannot = |reason| RunError::CannotResume {
        dir: dir.to_path_buf(),
        reason,
    };
    let manifest = Manifest::read(dir).map_err(cannot)?;
    match manifest.state.mismatch(state) {
        Some(reason) => {
            let reason = with_changes(reason, &manifest.state, state, c, dir);
            Err(cannot(format!("its finished run does not match: {reason}")))
        }
        None => Ok(Some(manifest.report)),
    }
}

/// `reason` (why the run in `dir` cannot be continued), followed by the settings that changed
/// when the campaigns differ and the earlier run's resolved `campaign.toml` is there to compare.
fn with_changes(
    reason: String,
    old: &RunState,
    now: &RunState,
    c: &Campaign,
    dir: &Path,
) -> String {
    if old.campaign_hash == now.campaign_hash {
        return reason;
    }
    let Ok(text) = std::fs::read_to_string(dir.join(CAMPAIGN_FILE)) else {
        return reason;
    };
    format!("{reason}{}", listed_changes(&c.changes_since(&text)))
}

/// "; what changed: a; b; ..." for [`Campaign::changes_since`], the first few of them; empty
/// when there are none.
fn listed_changes(changes: &[String]) -> String {
    const SHOWN: usize = 8;
    if changes.is_empty() {
        return String::new();
    }
    let mut list = changes[..changes.len().min(SHOWN)].join("; ");
    if changes.len() > SHOWN {
        list += &format!("; and {} more", changes.len() - SHOWN);
    }
    format!("; what changed: {list}")
}

/// Clears the outputs of an earlier run in `dir` (its report too, which would describe the
/// old results) and records which run the new parts belong to; returns what `traces/` keeps
/// ([`clear_outputs`]). The manifest goes first, so that the old run no longer passes for
/// complete, and the tables last: a directory that cannot be cleared (an unwritable
/// `traces/`) keeps them.
fn start_fresh(dir: &Path, state: &RunState) -> Result<Vec<String>, RunError> {
    // Readers see the earlier run or the new one begun, never a half-cleared directory.
    let _switch = take_switch_over(dir)?;
    // The shards of an earlier sharded run too: a whole run replaces it (a shard directory
    // has none).
    let kept = clear_outputs(
        dir,
        &[PARTS_DIR, SHARD_SERIES_DIR, SHARDS_DIR],
        &[REPORT_FILE, CASES_FILE, SUMMARY_FILE, SERIES_FILE],
    )?;
    let parts = dir.join(PARTS_DIR);
    mkdir(&parts)?;
    state.write(&parts).map_err(|source| RunError::Io {
        path: parts.join(STATE_FILE),
        source,
    })?;
    Ok(kept)
}

/// Refuses a `dir` whose `parts/` holds part files (or their ledger) but no run state, unless
/// the run there finished (its manifest is written before its parts are removed): without the
/// state, nothing says which campaign, shard or version wrote them.
fn refuse_stateless_parts(dir: &Path) -> Result<(), RunError> {
    if dir.join(MANIFEST_FILE).is_file() {
        return Ok(());
    }
    let files = std::fs::read_dir(dir.join(PARTS_DIR))
        .into_iter()
        .flatten()
        .flatten()
        .filter(|e| !e.file_name().to_string_lossy().ends_with(".tmp"))
        .count();
    if files == 0 {
        return Ok(());
    }
    Err(RunError::Stateless {
        dir: dir.to_path_buf(),
        files,
    })
}

/// Removes the file `path` if there is one.
fn remove_if_there(path: &Path) -> Result<(), RunError> {
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(RunError::Io {
            path: path.to_path_buf(),
            source: e,
        }),
        _ => Ok(()),
    }
}

/// Removes from `dir`, those that exist, in this order: the manifest (so that what stays no
/// longer passes for complete), the traces tethermc wrote ([`clear_traces`]), the directories
/// `subdirs`, the files `files`. Returns what `traces/` keeps: the entries it did not write.
pub(crate) fn clear_outputs(
    dir: &Path,
    subdirs: &[&str],
    files: &[&str],
) -> Result<Vec<String>, RunError> {
    let remove_file = |name: &str| remove_if_there(&dir.join(name));
    let listed: Vec<std::ffi::OsString> = listed_traces(dir)
        .iter()
        .filter_map(|p| Some(p.file_name()?.to_owned()))
        .collect();
    remove_file(MANIFEST_FILE)?;
    let kept = clear_traces(&dir.join(TRACES_DIR), &listed)?;
    for sub in subdirs {
        let path = dir.join(sub);
        if path.is_dir() {
            std::fs::remove_dir_all(&path).map_err(|source| RunError::Io { path, source })?;
        }
    }
    files.iter().try_for_each(|name| remove_file(name))?;
    Ok(kept)
}

/// Removes from the directory `traces` the files tethermc wrote there: those `listed` by
/// name, and those named as its traces are ([`is_trace_name`]), so that no trace of an
/// earlier run stays to pass for one of the next. Anything else stays (a user's notes, a
/// Foxglove layout, a subfolder); their names are returned, sorted, a directory's with a
/// trailing `/`. An emptied `traces/` goes too.
fn clear_traces(traces: &Path, listed: &[std::ffi::OsString]) -> Result<Vec<String>, RunError> {
    let io = |source| RunError::Io {
        path: traces.to_path_buf(),
        source,
    };
    // A file in its place stays for the run to report where it writes the traces.
    if !traces.is_dir() {
        return Ok(Vec::new());
    }
    let entries = std::fs::read_dir(traces).map_err(io)?;
    let mut kept = Vec::new();
    for entry in entries {
        let entry = entry.map_err(io)?;
        let name = entry.file_name();
        let is_dir = entry.file_type().map_err(io)?.is_dir();
        if !is_dir && (listed.contains(&name) || is_trace_name(&name.to_string_lossy())) {
            remove_if_there(&entry.path())?;
        } else {
            kept.push(format!(
                "{}{}",
                name.to_string_lossy(),
                if is_dir { "/" } else { "" }
            ));
        }
    }
    kept.sort();
    if kept.is_empty() {
        std::fs::remove_dir(traces).map_err(io)?;
    }
    Ok(kept)
}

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
}

impl Finish<'_> {
    pub fn write(
        &self,
        case_files: &[PathBuf],
        series_files: &[PathBuf],
    ) -> Result<RunReport, RunError> {
        let (c, dir) = (self.c, self.dir);
        let joining = Instant::now();
        let cases_path = dir.join(CASES_FILE);
        let schema = case_schema(&c.input_names()).map_err(polars_at(&cases_path))?;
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
            let mut join = || -> Result<(Counts, f64), RunError> {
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
                if !self.shard_run {
                    write_summary(&cases_path, &dir.join(SUMMARY_FILE), self.metadata)?;
                }
                Ok((Counts::of(&cases_path)?, started.elapsed().as_secs_f64()))
            };
            let joined = join();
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
        Ok(report)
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

/// The cases worth a trace, read off the finished `cases` table: the first `failed_max`
/// failed cases worst first ([`failures_worst_first`]), and the `worst` highest by residual
/// micro-g and by settling time (never settled counts as infinite; ties: lower case id first).
fn chosen_traces(c: &Campaign, cases: &Path) -> Result<Vec<u64>, TableError> {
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

fn write_traces(
    c: &Campaign,
    chosen: &[u64],
    dir: &Path,
    pool: &rayon::ThreadPool,
) -> Result<(Vec<PathBuf>, f64), RunError> {
    let sampler = Sampler::new(c);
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

/// Key-value provenance stored in the Parquet files.
pub(crate) fn provenance(c: &Campaign, threads: usize) -> Vec<(String, String)> {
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

fn progress_bar(cases: u64, visible: bool) -> indicatif::ProgressBar {
    if !visible {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(cases);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:30} {pos}/{len} cases  {rate}  ETA {eta}  {msg}",
        )
        .expect("valid template")
        // Cases per second to two or three figures ({per_sec} prints four decimals).
        .with_key(
            "rate",
            |state: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                let rate = state.per_sec();
                let _ = if rate < 10.0 {
                    write!(w, "{rate:.1}/s")
                } else {
                    write!(w, "{rate:.0}/s")
                };
            },
        ),
    );
    bar
}
