//! A subset simulation's run: the levels of [`crate::uq::subset`] with the campaign's cases
//! as the model, each batch of chain steps run on the pool and streamed to the part files.
//!
//! A resumed run replays the levels from the limit-state values its parts hold and runs only
//! the cases they miss: the proposals depend on (seed, id) and on earlier values alone.

use super::case::run_with_history;
use super::output::Output;
use crate::campaign::case::{CaseRow, ChainStep, Status};
use crate::campaign::error::{polars_at, RunError};
use crate::campaign::sampling::Sampler;
use crate::campaign::spec::{Campaign, ReliabilitySpec};
use crate::campaign::store::parquet::scan_files;
use crate::campaign::store::parts::Part;
use crate::physics::recorder::Sample;
use crate::uq::subset::{self, LimitState, SubsetError, SubsetResult};
use polars::prelude::*;
use rayon::prelude::*;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

/// g of a row: the smallest margin / scale of `spec`'s limit state; NaN for a case that did
/// not run to the end (it counts as failing).
///
/// A margin that is null (a flag that cannot be judged, and is not raised: libration before
/// a transition) does not count; a margin of -inf (a figure that cannot be computed) fails.
pub fn limit_state(spec: &ReliabilitySpec, row: &CaseRow) -> f64 {
    let Some(m) = row.margins.as_ref().filter(|_| row.status == Status::Ok) else {
        return f64::NAN;
    };
    spec.limit_state
        .iter()
        .filter_map(|(name, scale)| m.get(name).map(|v| v / scale))
        .fold(f64::INFINITY, f64::min)
}

/// The campaign as a limit state: runs the cases a batch misses, sends their rows on.
struct CampaignModel<'a, 'o> {
    c: &'a Campaign,
    sampler: Sampler,
    pool: &'a rayon::ThreadPool,
    cancel: &'a AtomicBool,
    out: &'a mut Output<'o>,
    /// The limit-state values of the cases the earlier parts hold.
    known: HashMap<u64, f64>,
}

/// The run stopped: a signal, or the writer failed (which the writer thread reports).
#[derive(Debug)]
pub(super) struct Stopped;

impl LimitState for CampaignModel<'_, '_> {
    type Error = Stopped;

    fn evaluate(&mut self, first: u64, points: &[Vec<f64>]) -> Result<Vec<f64>, Stopped> {
        let ids = first..first + points.len() as u64;
        let todo: Vec<u64> = ids
            .clone()
            .filter(|id| !self.known.contains_key(id))
            .collect();
        let (c, sampler, cancel, out) = (self.c, &self.sampler, self.cancel, &*self.out);
        let done: Vec<Option<(CaseRow, Vec<Sample>)>> = self.pool.install(|| {
            todo.par_iter()
                .map(|&id| {
                    let z = &points[(id - first) as usize];
                    let (row, history) = run_with_history(c, sampler, id, Some(z), cancel)?;
                    let row = with_chain(c, row);
                    out.ran(&row);
                    Some((row, history))
                })
                .collect()
        });
        let done: Vec<(CaseRow, Vec<Sample>)> =
            done.into_iter().collect::<Option<_>>().ok_or(Stopped)?;
        for (row, _) in &done {
            let g = row.chain.map_or(f64::NAN, |s| s.limit_state);
            self.known.insert(row.case_id, g);
        }
        if !done.is_empty() && !self.out.send(done) {
            return Err(Stopped);
        }
        if cancel.load(Ordering::Relaxed) {
            return Err(Stopped);
        }
        Ok(ids.map(|id| self.known[&id]).collect())
    }
}

/// `row` with its chain columns (its place in the levels and its limit-state value) when
/// `c` is a subset simulation.
pub(crate) fn with_chain(c: &Campaign, mut row: CaseRow) -> CaseRow {
    let Some(spec) = c.reliability.as_ref() else {
        return row;
    };
    let at = spec.layout(c.cases).and_then(|l| l.locate(row.case_id));
    row.chain = at.map(|at| ChainStep {
        level: at.level,
        chain: at.chain,
        step: at.step,
        limit_state: limit_state(spec, &row),
    });
    row
}

/// Runs the levels of the subset simulation of `spec` on `pool` (stopping when `cancel` is
/// set), the rows to `out`; the cases in `known` (id and limit-state value) are not run again.
pub(super) fn run_levels(
    c: &Campaign,
    spec: &ReliabilitySpec,
    (pool, cancel): (&rayon::ThreadPool, &AtomicBool),
    out: &mut Output,
    known: HashMap<u64, f64>,
) -> Result<SubsetResult, SubsetError<Stopped>> {
    let layout = spec
        .layout(c.cases)
        .expect("a validated [reliability] has a layout");
    let sampler = Sampler::new(c);
    let dim = sampler.dimension();
    let mut model = CampaignModel {
        c,
        sampler,
        pool,
        cancel,
        out,
        known,
    };
    subset::run(&spec.settings(c.cases, c.seed), &layout, dim, &mut model)
}

/// The limit-state values of the cases of `parts` (null: NaN).
pub(super) fn known_limit_states(
    dir: &Path,
    parts: &[Part],
) -> Result<HashMap<u64, f64>, RunError> {
    let paths: Vec<PathBuf> = parts.iter().map(|p| p.cases.clone()).collect();
    limit_states(dir, &paths)
}

/// The limit-state values of the cases in the `cases` files `paths` (null: NaN); errors
/// name `dir`.
fn limit_states(dir: &Path, paths: &[PathBuf]) -> Result<HashMap<u64, f64>, RunError> {
    if paths.is_empty() {
        return Ok(HashMap::new());
    }
    let (lf, _) = scan_files(dir, paths)?;
    let df = lf
        .select([col("case_id"), col("limit_state")])
        .collect()
        .map_err(polars_at(dir))?;
    let ids = df
        .column("case_id")
        .and_then(|c| c.u64().cloned())
        .map_err(polars_at(dir))?;
    let g = df
        .column("limit_state")
        .and_then(|c| c.f64().cloned())
        .map_err(polars_at(dir))?;
    Ok(ids
        .iter()
        .zip(g.iter())
        .filter_map(|(id, g)| Some((id?, g.unwrap_or(f64::NAN))))
        .collect())
}

/// The sampler of campaign `c` whose `cases` table is `cases`: for a subset simulation, with
/// the point of every case, the levels replayed from the table's limit-state values (the
/// proposals depend on (seed, id) and those values alone).
pub(crate) fn sampler_of(c: &Campaign, cases: &Path) -> Result<Sampler, RunError> {
    let sampler = Sampler::new(c);
    let Some(spec) = c.reliability.as_ref() else {
        return Ok(sampler);
    };
    let known = limit_states(cases, &[cases.to_path_buf()])?;
    let layout = spec
        .layout(c.cases)
        .expect("a validated [reliability] has a layout");
    let mut replayed = Replayed {
        known: &known,
        points: HashMap::new(),
    };
    let dim = sampler.dimension();
    match subset::run(&spec.settings(c.cases, c.seed), &layout, dim, &mut replayed) {
        Ok(_) | Err(SubsetError::Model(_)) => Ok(sampler.with_points(replayed.points)),
        Err(SubsetError::Degenerate { level, rank, value }) => Err(RunError::Degenerate {
            dir: cases.to_path_buf(),
            level,
            rank,
            value,
        }),
    }
}

/// The levels again from the limit-state values a table holds, keeping each case's point.
struct Replayed<'a> {
    known: &'a HashMap<u64, f64>,
    points: HashMap<u64, Vec<f64>>,
}

/// The first case the table lacks: where the replay stops.
struct Missing;

impl LimitState for Replayed<'_> {
    type Error = Missing;

    fn evaluate(&mut self, first: u64, points: &[Vec<f64>]) -> Result<Vec<f64>, Missing> {
        let mut g = Vec::with_capacity(points.len());
        for (id, point) in (first..).zip(points) {
            g.push(*self.known.get(&id).ok_or(Missing)?);
            self.points.insert(id, point.clone());
        }
        Ok(g)
    }
}
