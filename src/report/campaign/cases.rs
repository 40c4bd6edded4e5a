//! What the sections draw from: the cases that ran, column by column, and the nominal case
//! rerun; the ratios of the tether pairs are inputs of both.

use super::error::ReportError;
use super::page::floats;
use crate::campaign::runner::simulate_case;
use crate::campaign::sampling::nominal_inputs;
use crate::campaign::spec::Campaign;
use crate::campaign::Tables;
use crate::physics::metrics::Metrics;
use crate::physics::recorder::{MemoryRecorder, Sample};
use crate::physics::sim::Unwatched;
use crate::trace::history_fields;
use polars::prelude::*;

/// Sampling of the nominal rerun's history.
pub const NOMINAL_INTERVAL_S: f64 = 10.0;
const CASES_SQL: &str = "SELECT * FROM cases WHERE status = 'ok' ORDER BY case_id";

/// The cases that ran (status ok), column by column.
pub(super) struct Cases {
    pub(super) ids: Vec<u64>,
    /// The inputs that vary from case to case, with the ratios of the tether pairs.
    pub(super) inputs: Vec<(String, Vec<f64>)>,
    /// The inputs that are the same in every case (a bias fixed at 0): nothing to analyse.
    pub(super) constant: Vec<String>,
    pub(super) metrics: Vec<Vec<f64>>,
    pub(super) failed: Vec<bool>,
}

impl Cases {
    pub(super) fn read(tables: &Tables) -> Result<Self, ReportError> {
        let df = tables.query(CASES_SQL)?;
        let ids = df.column("case_id")?.cast(&DataType::UInt64)?;
        let ids = ids.u64()?.iter().map(|v| v.unwrap_or(0)).collect();
        let mut inputs: Vec<(String, Vec<f64>)> = tables
            .inputs
            .iter()
            .map(|n| Ok((n.clone(), floats(&df, n)?)))
            .collect::<PolarsResult<_>>()?;
        for (a, b, name) in tether_ratios(&tables.inputs) {
            let ratio = inputs[a].1.iter().zip(&inputs[b].1).map(|(x, y)| x / y);
            let ratio = ratio.collect();
            inputs.push((name, ratio));
        }
        let (inputs, constant): (Vec<_>, Vec<_>) = inputs.into_iter().partition(|(_, x)| {
            let mut finite = x.iter().filter(|v| v.is_finite());
            let first = finite.next();
            finite.any(|v| Some(v) != first)
        });
        let constant = constant.into_iter().map(|(name, _)| name).collect();
        let metrics = Metrics::NAMES
            .iter()
            .map(|n| floats(&df, n))
            .collect::<PolarsResult<_>>()?;
        let failed = floats(&df, "failed")?.iter().map(|&f| f == 1.0).collect();
        Ok(Cases {
            ids,
            inputs,
            constant,
            metrics,
            failed,
        })
    }

    pub(super) fn metric(&self, name: &str) -> &[f64] {
        let j = Metrics::NAMES.iter().position(|n| *n == name);
        &self.metrics[j.unwrap_or_else(|| panic!("{name} is not a metric"))]
    }

    pub(super) fn len(&self) -> usize {
        self.ids.len()
    }

    pub(super) fn failures(&self) -> usize {
        self.failed.iter().filter(|&&f| f).count()
    }
}

/// The nominal case rerun: its inputs, metrics and history (`None` when it errors).
pub(super) struct NominalRun {
    /// The nominal value of every input (by name), the tether ratios among them.
    pub(super) inputs: Vec<(String, f64)>,
    pub(super) run: Result<(Metrics, Vec<Sample>), String>,
}

impl NominalRun {
    pub(super) fn simulate(c: &Campaign) -> Self {
        let ci = nominal_inputs(c);
        let names = c.input_names();
        let mut inputs: Vec<(String, f64)> = names.iter().cloned().zip(ci.values.clone()).collect();
        for (a, b, name) in tether_ratios(&names) {
            inputs.push((name, inputs[a].1 / inputs[b].1));
        }
        let mut rec = MemoryRecorder::every(NOMINAL_INTERVAL_S);
        let run = simulate_case(c, ci, &mut rec, &Unwatched)
            .map(|(r, _)| (r.metrics, rec.samples))
            .map_err(|(_, message)| message);
        NominalRun { inputs, run }
    }

    /// The nominal value of the input `name` (NaN for one the campaign does not have).
    pub(super) fn input(&self, name: &str) -> f64 {
        self.inputs
            .iter()
            .find(|(n, _)| n == name)
            .map_or(f64::NAN, |(_, v)| *v)
    }

    pub(super) fn metric(&self, name: &str) -> Option<f64> {
        let (m, _) = self.run.as_ref().ok()?;
        m.columns().find(|(n, _)| *n == name)?.1
    }

    /// The nominal history of a `series` column: (t_s, value).
    pub(super) fn history(&self, column: &str) -> Vec<(f64, f64)> {
        let Ok((_, samples)) = &self.run else {
            return Vec::new();
        };
        samples
            .iter()
            .filter_map(|s| {
                let fields = history_fields(s);
                let v = fields.iter().find(|(n, _)| *n == column)?.1;
                Some((s.t_s, v))
            })
            .collect()
    }
}

/// The same property of both tethers, as parameter names: where both are dispersed, their
/// ratio is an input of the driver analysis too. What one tether has that the other has not
/// moves m2 along the line (EA1 5 % above EA2 alone sets it oscillating and, in
/// station-keeping, holds it off the C.M.), which neither value shows alone.
const TETHER_PAIRS: [(&str, &str); 4] = [
    ("ea1_n", "ea2_n"),
    ("reel_speed_factor1", "reel_speed_factor2"),
    ("damper_k1_n_per_m", "damper_k2_n_per_m"),
    ("damper_b1_n_s_per_m", "damper_b2_n_s_per_m"),
];

/// The ratios of [`TETHER_PAIRS`] among the inputs `names`: (index of tether 1's, index of
/// tether 2's, the ratio's name `a/b`).
pub(super) fn tether_ratios(names: &[String]) -> Vec<(usize, usize, String)> {
    let at = |name: &str| names.iter().position(|n| n == name);
    TETHER_PAIRS
        .iter()
        .filter_map(|(a, b)| Some((at(a)?, at(b)?, format!("{a}/{b}"))))
        .collect()
}
