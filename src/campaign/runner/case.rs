//! One case: its sampled inputs simulated under its budget, as a row of `cases.parquet`.
//! Impossible inputs are a `rejected` row, an exhausted budget a `timeout` row, divergence,
//! NaN or a panic an `error` row.

use crate::campaign::case::{CaseRow, Flags, Status};
use crate::campaign::flags::evaluate;
use crate::campaign::margins::Margins;
use crate::campaign::sampling::{CaseInputs, Sampler};
use crate::campaign::spec::Campaign;
use crate::physics::recorder::{MemoryRecorder, NullRecorder, Recorder, Sample};
use crate::physics::scenario::equilibrium_problem;
use crate::physics::sim::{
    CaseSeed, Initial, PerfectSensor, RunResult, Sensor, SimError, Simulation, Watchdog,
};
use std::cell::Cell;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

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
    run_case_at(c, sampler, (case_id, None), rec, watch)
}

/// [`run_case`] of case `case_id`, at the standard normal point `at` when it is given (a
/// subset simulation's case: [`Sampler::case_at`]).
pub fn run_case_at(
    c: &Campaign,
    sampler: &Sampler,
    (case_id, at): (u64, Option<&[f64]>),
    rec: &mut dyn Recorder,
    watch: &dyn Watchdog,
) -> CaseRun {
    let started = Instant::now();
    let inputs = match at {
        Some(z) => sampler.case_at(case_id, z),
        None => sampler.case(case_id),
    };
    let (inputs, outcome) = match inputs {
        Ok(ci) => {
            let values = ci.values.clone();
            (values, simulate_case(c, ci, rec, watch))
        }
        Err(reason) => (
            // The sampled values still show which one was impossible.
            match at {
                Some(z) => Ok(sampler.values_at(z)),
                None => sampler.values(case_id),
            }
            .unwrap_or_else(|_| vec![f64::NAN; c.input_names().len()]),
            Err((Status::Rejected, reason.to_string())),
        ),
    };
    let wall_ms = started.elapsed().as_secs_f64() * 1e3;
    let row = |metrics, margins, flags, status, error| CaseRow {
        case_id,
        inputs: inputs.clone(),
        metrics,
        margins,
        flags,
        status,
        error,
        wall_ms,
        chain: None,
    };
    match outcome {
        Ok((result, flags)) => CaseRun {
            row: row(
                Some(result.metrics.clone()),
                Some(Margins::of(&c.criteria, &result.metrics, result.final_t_s)),
                flags,
                Status::Ok,
                None,
            ),
            result: Some(result),
        },
        Err((status, message)) => CaseRun {
            row: row(None, None, Flags::default(), status, Some(message)),
            result: None,
        },
    }
}

/// Runs case `case_id` keeping its coarse history for `series.parquet`; `None` when the run
/// is stopping and the case was abandoned.
pub(crate) fn run_with_history(
    c: &Campaign,
    sampler: &Sampler,
    case_id: u64,
    at: Option<&[f64]>,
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
        let row = run_case_at(c, sampler, (case_id, at), &mut rec, &watch).row;
        (row, rec.samples)
    } else {
        let row = run_case_at(c, sampler, (case_id, at), &mut NullRecorder, &watch).row;
        (row, Vec::new())
    };
    (!watch.cancelled()).then_some((row, history))
}

/// How a case that did not run to the end ended, and why.
pub type CaseFailure = (Status, String);

/// Simulates prepared inputs and judges the run by the campaign's criteria.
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
    let opts = c.sim_options();
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        let mut perfect = PerfectSensor;
        let mut noisy = ci.sensor;
        let sensor: &mut dyn Sensor = match noisy.as_mut() {
            Some(s) => s,
            None => &mut perfect,
        };
        Simulation {
            params: &ci.params,
            initial: Initial::Scenario(c.scenario),
            options: opts,
            sensor,
            recorder: rec,
            watchdog: watch,
            case: CaseSeed {
                seed: c.seed,
                case_id: ci.noise_id,
            },
            slack_grace_s: c.criteria.slack_grace_s,
        }
        .run()
    }));
    match outcome {
        Ok(Ok(result)) => {
            let (flags, _) = evaluate(&c.criteria, &result.metrics, result.final_t_s);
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
