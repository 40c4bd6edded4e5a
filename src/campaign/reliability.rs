//! `reliability.json`: a subset simulation's estimate, levels and design point in the units
//! of the campaign's inputs, as `tethermc reliability` shows them.

use super::layout::RELIABILITY_FILE;
use super::sampling::Sampler;
use super::spec::{Campaign, ReliabilitySpec};
use crate::uq::estimate::Estimate;
use crate::uq::subset::{Level, SubsetResult};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// What `reliability.json` holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReliabilityReport {
    /// The limit state: (margin column, scale) pairs, g = min margin / scale.
    pub limit_state: Vec<(String, f64)>,
    pub p0: f64,
    pub cases_per_level: u64,
    /// The estimate; `null` when no level reached failure (then `upper_bound` holds).
    pub probability: Option<f64>,
    /// The coefficient of variation with the chains' correlation (Au & Beck 2001), summed
    /// over levels as if they were independent.
    pub cov: Option<f64>,
    /// The log-normal 95 % interval.
    pub interval_95: Option<(f64, f64)>,
    /// p0^levels when no level reached failure: the probability is below it.
    pub upper_bound: Option<f64>,
    /// Model runs, every level's.
    pub runs: u64,
    /// Runs that did not finish, counted as failing.
    pub errored: u64,
    pub levels: Vec<LevelRow>,
    pub design_point: Option<DesignPoint>,
}

/// One level.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LevelRow {
    pub level: u32,
    /// `null` when not finite (an errored run's -inf).
    pub threshold: Option<f64>,
    pub p_conditional: f64,
    pub gamma: f64,
    /// `null` when infinite (a level without one sample beyond its threshold).
    pub cov: Option<f64>,
    pub acceptance: Option<f64>,
    pub lambda: Option<f64>,
    pub runs: u64,
}

/// The failing case closest to the origin of standard normal space: the most probable
/// failing inputs (or, when none failed, the case closest to failing).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DesignPoint {
    pub case_id: u64,
    pub failed: bool,
    /// `null` for a case that did not finish.
    pub limit_state: Option<f64>,
    /// Its distance from the origin, ||u||: Phi(-beta) is the first-order probability.
    pub beta: f64,
    /// (input column, value in its units, standard normal u).
    pub inputs: Vec<(String, f64, f64)>,
}

impl ReliabilityReport {
    /// The report of `result` for campaign `c`.
    pub fn of(c: &Campaign, spec: &ReliabilitySpec, result: &SubsetResult) -> ReliabilityReport {
        let (probability, cov, interval_95, upper_bound) = match result.estimate {
            Estimate::Value {
                probability,
                cov,
                low,
                high,
            } => (Some(probability), Some(cov), Some((low, high)), None),
            Estimate::Below { upper } => (None, None, None, Some(upper)),
        };
        ReliabilityReport {
            limit_state: spec.limit_state.clone(),
            p0: spec.p0,
            cases_per_level: c.cases,
            probability,
            cov,
            interval_95,
            upper_bound,
            runs: result.runs,
            errored: result.errored,
            levels: result.levels.iter().map(LevelRow::of).collect(),
            design_point: result.design_point.as_ref().map(|(id, u, g)| {
                let values = Sampler::new(c).values_at(u);
                DesignPoint {
                    case_id: *id,
                    failed: g.is_nan() || *g <= 0.0,
                    limit_state: finite(*g),
                    beta: u.iter().map(|x| x * x).sum::<f64>().sqrt(),
                    inputs: c
                        .input_names()
                        .into_iter()
                        .zip(values)
                        .zip(u)
                        .map(|((n, v), &u)| (n, v, u))
                        .collect(),
                }
            }),
        }
    }

    /// The limit state as `min(margin / scale, ...)`.
    pub fn limit_state_text(&self) -> String {
        let terms: Vec<String> = self
            .limit_state
            .iter()
            .map(|(m, s)| format!("{m} / {s}"))
            .collect();
        format!("min({})", terms.join(", "))
    }

    /// What the run shows: the estimate with its interval, or the bound (`None` when the
    /// file holds neither).
    pub fn estimate(&self) -> Option<Estimate> {
        match (
            self.probability,
            self.cov,
            self.interval_95,
            self.upper_bound,
        ) {
            (Some(probability), Some(cov), Some((low, high)), _) => Some(Estimate::Value {
                probability,
                cov,
                low,
                high,
            }),
            (_, _, _, Some(upper)) => Some(Estimate::Below { upper }),
            _ => None,
        }
    }

    /// Writes `dir/reliability.json`.
    pub fn write(&self, dir: &Path) -> std::io::Result<()> {
        let json = serde_json::to_string_pretty(self).map_err(std::io::Error::other)?;
        super::layout::write_text(&dir.join(RELIABILITY_FILE), &(json + "\n"))
    }

    /// Reads `dir/reliability.json`.
    pub fn read(dir: &Path) -> std::io::Result<ReliabilityReport> {
        let text = std::fs::read_to_string(dir.join(RELIABILITY_FILE))?;
        serde_json::from_str(&text).map_err(std::io::Error::other)
    }
}

impl LevelRow {
    fn of(l: &Level) -> LevelRow {
        LevelRow {
            level: l.level,
            threshold: finite(l.threshold),
            p_conditional: l.p_conditional,
            gamma: l.gamma,
            cov: finite(l.cov),
            acceptance: l.acceptance,
            lambda: l.lambda,
            runs: l.runs,
        }
    }
}

/// `x` when finite: JSON has no NaN or infinity.
fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}
