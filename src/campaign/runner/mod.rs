//! Runs a campaign: cases in parallel on a rayon pool, rows streamed by a writer thread into
//! crash-safe part files ([`super::store::parts`]), then joined in case order into the tables,
//! with the summary, the traces of the nominal, failed and worst cases and a manifest
//! ([`finish`]). One case is [`case`]; the traces are [`traces`]; what an earlier run left is
//! cleared by [`clear`].
//!
//! Case i depends on (campaign, i) alone (see [`super::sampling`]), so the rows are the same
//! at any thread count, in any shard, before or after a resume, and [`run_case`] re-runs any
//! case exactly. (The one exception is a case that hits its wall-clock budget, which depends
//! on the machine by nature.)

mod case;
mod clear;
mod finish;
mod output;
mod subset;
mod traces;

pub use self::case::{run_case, simulate_case, CaseFailure, CaseRun, CaseWatch};
pub(crate) use self::clear::{clear_outputs, mkdir};
pub(crate) use self::finish::Finish;
pub(crate) use self::subset::{sampler_of, with_chain};
pub use self::traces::{find_trace, trace_case, traced};

use self::case::run_with_history;
use self::clear::remove_if_there;
use self::output::Output;
use super::case::CaseRow;
use super::error::{Changes, ResumeRefusal, RunError, ShardsError, TableError};
use super::inspect::foreign_entry;
use super::layout::{
    write_text, CAMPAIGN_FILE, CASES_FILE, MANIFEST_FILE, PARTS_DIR, REJECTED_DIR,
    RELIABILITY_FILE, REPORT_FILE, SENSITIVITY_FILE, SERIES_FILE, SHARDS_DIR, SHARD_SERIES_DIR,
    STATE_FILE, SUMMARY_FILE,
};
use super::lock::{lock, lock_shards, take_switch_over, writer_of, DirLock};
use super::manifest::{Manifest, RunReport, RunState};
use super::sampling::Sampler;
use super::shard::{shards_in, Shard};
use super::spec::{Campaign, ReliabilitySpec};
use super::store::ledger::UntrustedPart;
use super::store::parts::{missing, resume_parts, scan_parts, Part, PartWriter};
use super::usage::{pool_cpu_s, Start};
use crate::physics::recorder::Sample;
use crate::uq::subset::{SubsetError, SubsetResult};
use rayon::prelude::*;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::sync_channel;
use std::sync::Arc;
use std::time::Duration;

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

/// Runs the campaign (or the shard of it that `settings` names) into its directory:
/// continuing an interrupted run when `settings.resume`, refusing to mix runs otherwise.
/// The steps: [`Run::preflight`], [`Run::resume`], [`Run::execute`], [`Run::finish`].
pub fn run_campaign(c: &Campaign, settings: &RunSettings) -> Result<RunReport, RunError> {
    let started = Start::now();
    let run = Run::new(c, settings);
    let _locks = run.preflight()?;
    let others_in_traces = match run.resume()? {
        Earlier::Finished(report) => return Ok(*report),
        Earlier::Continued(others_in_traces) => others_in_traces,
    };
    let done = run.execute()?;
    let mut report = run.finish(started, &done)?;
    report.others_in_traces = others_in_traces;
    Ok(report)
}

/// What the steps of [`run_campaign`] share: the campaign, where it runs and which cases.
struct Run<'a> {
    c: &'a Campaign,
    settings: &'a RunSettings,
    shard: Shard,
    /// The campaign directory and the one this run writes (a shard's, or the same).
    top: &'a Path,
    dir: PathBuf,
    parts_dir: PathBuf,
    range: Range<u64>,
    total: u64,
    series: bool,
    state: RunState,
}

/// The locks a run holds until it ends: those of the shards a whole run replaces, and its
/// directory's (released in that order).
struct Locks {
    _shards: Vec<Option<DirLock>>,
    _dir: Option<DirLock>,
}

/// What [`Run::resume`] found.
enum Earlier {
    /// The same run finished there: its report.
    Finished(Box<RunReport>),
    /// The run goes on (or starts afresh); what `traces/` kept ([`clear_outputs`]).
    Continued(Vec<String>),
}

/// What [`Run::execute`] leaves for [`Run::finish`].
struct Executed {
    subset: Option<SubsetResult>,
    pool: rayon::ThreadPool,
    metadata: Vec<(String, String)>,
    simulation_cpu_s: f64,
    waited_s: f64,
    resumed: u64,
    untrusted: Vec<UntrustedPart>,
}

impl<'a> Run<'a> {
    fn new(c: &'a Campaign, settings: &'a RunSettings) -> Run<'a> {
        let shard = settings.shard.unwrap_or(Shard::WHOLE);
        let dir = settings.run_dir();
        let range = match c.reliability.as_ref().and_then(|r| r.layout(c.cases)) {
            Some(layout) => 0..layout.max_runs(),
            None => shard.cases(c.cases),
        };
        Run {
            c,
            settings,
            shard,
            top: &settings.out_dir,
            parts_dir: dir.join(PARTS_DIR),
            dir,
            total: range.end - range.start,
            range,
            series: c.traces.series_interval_s > 0.0,
            state: RunState::of(c, shard),
        }
    }

    /// Checks what is in the way before anything is written, then makes the directories and
    /// takes the locks.
    fn preflight(&self) -> Result<Locks, RunError> {
        let (top, dir) = (self.top, &self.dir);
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
        if let Some(shard) = self.settings.shard {
            if self.c.chained() {
                return Err(RunError::SubsetShards {
                    dir: top.to_path_buf(),
                });
            }
            self.shard_preflight(shard)?;
        }
        mkdir(dir)?;
        let lock = lock(dir)?;
        // A whole run replaces the shards it finds: none may be being written.
        let shard_locks = match self.settings.shard {
            Some(_) => Vec::new(),
            None => lock_shards(top)?,
        };
        Ok(Locks {
            _shards: shard_locks,
            _dir: lock,
        })
    }

    /// The checks of a shard run on the campaign directory it shares.
    fn shard_preflight(&self, shard: Shard) -> Result<(), RunError> {
        let top = self.top;
        // A whole run or a merge holds the campaign directory: it replaces or reads the
        // shards, so none may start meanwhile (the whole run locks those it finds).
        if let Some(pid) = writer_of(top) {
            return Err(RunError::Busy {
                dir: top.to_path_buf(),
                pid,
            });
        }
        shared_campaign_file(self.c, top)?;
        if let Some(other) = shards_in(top).into_iter().find(|s| s.count != shard.count) {
            return Err(RunError::Shards {
                dir: top.to_path_buf(),
                error: Box::new(ShardsError::AnotherSplit { example: other }),
            });
        }
        Ok(())
    }

    /// Takes up what an earlier run left: continues it, reports it finished, refuses it, or
    /// clears it for a fresh start; then records the campaign run.
    fn resume(&self) -> Result<Earlier, RunError> {
        let (c, dir, state) = (self.c, &self.dir, &self.state);
        let resume = self.settings.resume;
        let mut others_in_traces = Vec::new();
        if self.parts_dir.join(STATE_FILE).is_file() {
            let cannot = |reason| RunError::CannotResume {
                dir: dir.clone(),
                reason: Box::new(reason),
            };
            let old = RunState::read(&self.parts_dir).map_err(|e| cannot(e.into()))?;
            if let Some(mismatch) = old.mismatch(state) {
                let changes = changes(&old, state, c, dir);
                return Err(if resume {
                    cannot(ResumeRefusal::Parts { mismatch, changes })
                } else {
                    RunError::Occupied {
                        dir: dir.clone(),
                        reason: Box::new(mismatch),
                        changes,
                    }
                });
            }
            if !resume {
                let parts = scan_parts(&self.parts_dir, self.series)?;
                return Err(RunError::Unfinished {
                    dir: dir.clone(),
                    done: parts.iter().map(|p| p.rows).sum(),
                    total: self.total,
                });
            }
        } else {
            if resume {
                if let Some(report) = finished_run(c, dir, state)? {
                    return Ok(Earlier::Finished(Box::new(report)));
                }
            }
            refuse_stateless_parts(dir)?;
            others_in_traces = start_fresh(dir, state)?;
        }
        write_file(&dir.join(CAMPAIGN_FILE), &c.to_toml())?;
        // A report made while the run was unfinished shows part of it: gone when it goes on.
        remove_if_there(&dir.join(REPORT_FILE))?;
        Ok(Earlier::Continued(others_in_traces))
    }

    /// Runs the cases the earlier parts do not hold on the pool, the writer thread streaming
    /// their rows into part files; an interrupted run stops here.
    fn execute(&self) -> Result<Executed, RunError> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(self.settings.threads)
            .build()?;
        let metadata = provenance(self.c, pool.current_num_threads());
        let pool_cpu0_s = pool_cpu_s(&pool);
        let (earlier, untrusted) = resume_parts(
            &self.parts_dir,
            self.series,
            (&self.range, &self.state.campaign_hash),
            &self.dir.join(REJECTED_DIR),
        )?;
        let resumed: u64 = earlier.iter().map(|p| p.rows).sum();
        let (written, waited_s, subset) = match &self.c.reliability {
            None => {
                let todo = missing(self.range.clone(), &earlier);
                let (written, waited_s) = self.simulate(&pool, &todo, resumed, &metadata)?;
                (written, waited_s, None)
            }
            Some(spec) => self.simulate_subset(&pool, spec, &earlier, &metadata)?,
        };
        let simulation_cpu_s = pool_cpu_s(&pool) - pool_cpu0_s;
        // A signal that came once every case was in finds nothing to stop: the run finishes.
        let unfinished = match (&self.c.reliability, &subset) {
            (None, _) => resumed + written < self.total,
            (Some(_), result) => result.is_none(),
        };
        if self.settings.cancel.load(Ordering::Relaxed) && unfinished {
            return Err(RunError::Interrupted {
                dir: self.dir.clone(),
                done: resumed + written,
                total: self.total,
                untrusted,
            });
        }
        Ok(Executed {
            subset,
            pool,
            metadata,
            simulation_cpu_s,
            waited_s,
            resumed,
            untrusted,
        })
    }

    /// Simulates the cases of `todo` chunk by chunk on `pool` while the writer thread takes
    /// each finished chunk; the cases written and the seconds the pool waited for the writer.
    fn simulate(
        &self,
        pool: &rayon::ThreadPool,
        todo: &[Range<u64>],
        resumed: u64,
        metadata: &[(String, String)],
    ) -> Result<(u64, f64), RunError> {
        let c = self.c;
        let sampler = Sampler::new(c);
        let cancel = &*self.settings.cancel;
        self.with_writer(resumed, metadata, |out| {
            for ids in todo.iter().flat_map(|gap| chunks(gap.clone())) {
                if cancel.load(Ordering::Relaxed) {
                    break;
                }
                let done: Vec<(CaseRow, Vec<Sample>)> = pool.install(|| {
                    ids.into_par_iter()
                        .filter_map(|id| {
                            let run = run_with_history(c, &sampler, id, None, cancel)?;
                            out.ran(&run.0);
                            Some(run)
                        })
                        .collect()
                });
                if !out.send(done) {
                    break; // The writer stopped on an error, which with_writer reports.
                }
            }
        })
        .map(|(written, waited_s, ())| (written, waited_s))
    }

    /// Runs the levels of the subset simulation of `spec`, the cases in `earlier` taken as
    /// they are; the rows written, the seconds waited for the writer, and the result (`None`
    /// when the run was stopped).
    fn simulate_subset(
        &self,
        pool: &rayon::ThreadPool,
        spec: &ReliabilitySpec,
        earlier: &[Part],
        metadata: &[(String, String)],
    ) -> Result<(u64, f64, Option<SubsetResult>), RunError> {
        let known = subset::known_limit_states(&self.dir, earlier)?;
        let resumed = known.len() as u64;
        let cancel = &*self.settings.cancel;
        let (written, waited_s, result) = self.with_writer(resumed, metadata, |out| {
            subset::run_levels(self.c, spec, (pool, cancel), out, known)
        })?;
        match result {
            Ok(r) => Ok((written, waited_s, Some(r))),
            Err(SubsetError::Model(subset::Stopped)) => Ok((written, waited_s, None)),
            Err(SubsetError::Degenerate { level, rank, value }) => Err(RunError::Degenerate {
                dir: self.dir.clone(),
                level,
                rank,
                value,
            }),
        }
    }

    /// Runs `produce` with a writer thread streaming the rows it sends into part files; the
    /// rows written, the seconds `produce` waited for the writer, and what it returned.
    fn with_writer<T>(
        &self,
        resumed: u64,
        metadata: &[(String, String)],
        produce: impl FnOnce(&mut Output) -> T,
    ) -> Result<(u64, f64, T), RunError> {
        let (c, settings) = (self.c, self.settings);
        let progress = progress_bar(self.total, settings.progress);
        progress.set_position(resumed);
        let mut writer = PartWriter::new(
            &self.parts_dir,
            c,
            metadata,
            settings.part_max_cases,
            Duration::try_from_secs_f64(settings.part_max_s).unwrap_or(Duration::MAX),
        );
        // The writer thread takes each chunk while the pool simulates the next one.
        let (send, receive) = sync_channel::<Vec<(CaseRow, Vec<Sample>)>>(WRITER_QUEUE_CHUNKS);
        let result = std::thread::scope(|scope| -> Result<(u64, f64, T), RunError> {
            let writing = scope.spawn(move || -> Result<u64, TableError> {
                for chunk in receive {
                    for (row, history) in chunk {
                        writer.push(row, &history)?;
                    }
                }
                writer.flush()?;
                Ok(writer.written)
            });
            let mut out = Output::new(send, &progress);
            let produced = produce(&mut out);
            let waited_s = out.waited_s;
            drop(out);
            let written = writing.join().expect("writer thread panicked")?;
            Ok((written, waited_s, produced))
        })?;
        progress.finish_and_clear();
        Ok(result)
    }

    /// Checks that the parts hold every case and joins them into the tables, the summary, the
    /// traces and the manifest ([`Finish`]).
    fn finish(&self, started: Start, done: &Executed) -> Result<RunReport, RunError> {
        let parts = scan_parts(&self.parts_dir, self.series)?;
        // The cases run: the range, or the runs a subset simulation's levels took.
        let ran = done
            .subset
            .as_ref()
            .map_or(self.range.clone(), |r| 0..r.runs);
        let left = missing(ran, &parts);
        if !left.is_empty() {
            return Err(RunError::Io {
                path: self.parts_dir.clone(),
                source: std::io::Error::other(format!("cases {left:?} are missing from the parts")),
            });
        }
        let case_files: Vec<PathBuf> = parts.iter().map(|p| p.cases.clone()).collect();
        let series_files: Vec<PathBuf> = parts.iter().filter_map(|p| p.series.clone()).collect();
        Finish {
            c: self.c,
            dir: &self.dir,
            shard: self.shard,
            metadata: &done.metadata,
            pool: &done.pool,
            started,
            simulation_cpu_s: done.simulation_cpu_s,
            waited_s: done.waited_s,
            resumed: done.resumed,
            untrusted: &done.untrusted,
            merged_shards: None,
            shard_run: self.settings.shard.is_some(),
            parts_dir: Some(&self.parts_dir),
            subset: done.subset.as_ref(),
        }
        .write(&case_files, &series_files)
    }
}

/// The ids of `gap` in chunks of at most [`CHUNK_CASES`].
fn chunks(gap: Range<u64>) -> impl Iterator<Item = Range<u64>> {
    let end = gap.end;
    gap.step_by(CHUNK_CASES as usize)
        .map(move |a| a..(a + CHUNK_CASES).min(end))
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
            error: Box::new(ShardsError::AnotherCampaign {
                path,
                changes: Changes(changes),
            }),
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
        reason: Box::new(reason),
    };
    let manifest = Manifest::read(dir).map_err(|e| cannot(e.into()))?;
    match manifest.state.mismatch(state) {
        Some(mismatch) => {
            let changes = changes(&manifest.state, state, c, dir);
            Err(cannot(ResumeRefusal::Finished { mismatch, changes }))
        }
        None => Ok(Some(manifest.report)),
    }
}

/// The settings that changed since the run in `dir`, when the campaigns differ and the earlier
/// run's resolved `campaign.toml` is there to compare.
fn changes(old: &RunState, now: &RunState, c: &Campaign, dir: &Path) -> Changes {
    if old.campaign_hash == now.campaign_hash {
        return Changes::default();
    }
    let Ok(text) = std::fs::read_to_string(dir.join(CAMPAIGN_FILE)) else {
        return Changes::default();
    };
    Changes(c.changes_since(&text))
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
        &[
            REPORT_FILE,
            CASES_FILE,
            SUMMARY_FILE,
            SERIES_FILE,
            RELIABILITY_FILE,
            SENSITIVITY_FILE,
        ],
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
